"""Where the wave band enters: the transfer from the wave loads to the actuators.

Functions of a *linearised* closed loop (a ``control.StateSpace`` with
named inputs and outputs, e.g. ``ct.linearize(loop, x0, u0,
copy_names=True)``); no simulation, no I/O.

The first-order wave loads of ``amsv_blocks.waves.wave_block`` enter
the ship as ``tau_w[1]`` (sway force, N) and ``tau_w[2]`` (yaw moment,
N m). The transfer ``T(s) = tau_r / tau_w[i]`` says how much of the sea's
moment the controller answers: ``|T| ~ 1`` in the wave band means the
thrusters cancel the waves' moment (wear with no use for path following),
``|T| << 1`` that they let the ship ride them.

A loop need not expose the loads as inputs: its inputs are the wave
block's unit noises ``w[i]``, and ``w[i]`` reaches the ship only through
``tau_w[i]`` (one shaping filter per axis), so

    T(j omega) = G_{tau_r <- w[i]}(j omega) / G_{tau_w[i] <- w[i]}(j omega),

exact wherever the shaping filter's gain is not zero (every ``omega > 0``).
``disturbance_response`` uses the direct input when the system has one
(e.g. a loop opened at ``vessel.tau_d[2]``), the ratio otherwise.

``wave_band_gains`` reports, per channel, the gain at the
Pierson-Moskowitz peak ``omega0`` of the sea's ``hs``, the largest gain over
the wave band and where it is, and the gain weighted by the spectrum over
the band, ``sqrt(int |T|^2 S domega / int S domega)``: the RMS
amplification of a load with the PM spectrum's shape.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import control as ct
import numpy as np

from .utils import check_positive
from .waves import pierson_moskowitz_spectrum, pm_peak_frequency

__all__ = [
    "WAVE_CHANNELS",
    "LOAD_UNITS",
    "disturbance_response",
    "wave_band_gains",
    "noise_output_variance",
]

#: Wave channels: name -> (load signal, the unit noise that drives it).
WAVE_CHANNELS = {"sway": ("tau_w[1]", "w[1]"), "yaw": ("tau_w[2]", "w[2]")}

#: Units of the loads, for the reported gains' units.
LOAD_UNITS = {"tau_w[0]": "N", "tau_w[1]": "N", "tau_w[2]": "N m", "tau_d[0]": "N", "tau_d[1]": "N", "tau_d[2]": "N m"}


def _siso(lin: ct.StateSpace, output: str, input_: str) -> ct.StateSpace:
    """The ``input_ -> output`` channel of a named state-space system."""
    if output not in lin.output_labels:
        raise ValueError(f"output {output!r} is not an output of the system; outputs: {list(lin.output_labels)}")
    if input_ not in lin.input_labels:
        raise ValueError(f"input {input_!r} is not an input of the system; inputs: {list(lin.input_labels)}")
    i, j = lin.input_labels.index(input_), lin.output_labels.index(output)
    return ct.ss(lin.A, lin.B[:, [i]], lin.C[[j], :], lin.D[[j]][:, [i]])


def _response(sys: ct.StateSpace, omega: np.ndarray) -> np.ndarray:
    """``G(j omega)`` of a SISO system, in the order of ``omega``."""
    return np.asarray(sys(1j * np.asarray(omega, dtype=float)), dtype=complex).reshape(-1)


def disturbance_response(
    lin: ct.StateSpace,
    omega,
    output: str = "tau_r",
    disturbance: str = "tau_w[2]",
    source: str | None = "w[2]",
) -> np.ndarray:
    """Frequency response ``output / disturbance`` of a linearised closed loop.

    Parameters
    ----------
    lin : control.StateSpace
        The linearised loop, with named inputs and outputs.
    omega : array_like
        Frequencies (rad/s), ``> 0``.
    output : str
        The output (e.g. ``tau_r``).
    disturbance : str
        The disturbance: an input of ``lin`` (used directly) or an output
        driven by ``source`` alone (then the ratio of the module docstring).
    source : str or None
        The input that drives ``disturbance`` when it is not an input.

    Returns
    -------
    ndarray of complex
        ``T(j omega)``, in the order of ``omega``.

    Raises
    ------
    ValueError
        A name the system does not have, a non-positive frequency, or a
        source that does not reach the disturbance (zero gain).
    """
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    if omega.ndim != 1 or not np.all(np.isfinite(omega)) or np.any(omega <= 0.0):
        raise ValueError("omega must be a 1-D array of finite frequencies > 0 (rad/s)")
    if disturbance in lin.input_labels:
        return _response(_siso(lin, output, disturbance), omega)
    if source is None:
        raise ValueError(f"{disturbance!r} is not an input of the system and no source input is given")
    num = _response(_siso(lin, output, source), omega)
    den = _response(_siso(lin, disturbance, source), omega)
    if np.any(np.abs(den) == 0.0):
        raise ValueError(f"input {source!r} does not reach {disturbance!r} at every frequency (zero gain)")
    return num / den


def wave_band_gains(
    lin: ct.StateSpace,
    hs: float = 3.8,
    output: str = "tau_r",
    band_hz=(0.05, 0.3),
    channels: Mapping | None = None,
    n_points: int = 400,
) -> dict:
    """Gains from the wave loads to ``output``: at the PM peak and over the wave band.

    Parameters
    ----------
    lin : control.StateSpace
        The linearised loop, with named inputs and outputs.
    hs : float
        Significant wave height of the sea (m); ``omega0 = pm_peak_frequency(hs)``.
    output : str
        The output (default ``tau_r``).
    band_hz : tuple of float
        The wave band (Hz), ``0 < low < high``.
    channels : Mapping, optional
        Channel name -> ``(disturbance, source)`` as in
        ``disturbance_response`` (default ``WAVE_CHANNELS``).
    n_points : int
        Grid points over the band (uniform in ``omega``), ``>= 10``.

    Returns
    -------
    dict
        ``omega0_rad_s`` and, per channel, a dict with ``gain_at_peak``
        (``|T(j omega0)|``), ``gain_max_band`` and ``f_max_band_hz`` (the
        largest ``|T|`` over the band and its frequency), ``gain_pm_rms``
        (``sqrt(int |T|^2 S / int S)`` over the band) and ``units``
        (output units per load unit, e.g. ``N m / N m``).

    Raises
    ------
    ValueError
        A bad ``hs``, band or grid, or a name the system does not have.
    """
    hs = check_positive("hs", hs)
    lo, hi = (check_positive("band_hz", f) for f in band_hz)
    if not hi > lo:
        raise ValueError(f"band_hz must satisfy low < high, got {tuple(band_hz)!r}")
    if int(n_points) < 10:
        raise ValueError(f"n_points must be >= 10, got {n_points!r}")
    channels = WAVE_CHANNELS if channels is None else channels
    omega0 = pm_peak_frequency(hs)
    w = np.linspace(2.0 * math.pi * lo, 2.0 * math.pi * hi, int(n_points))
    S = pierson_moskowitz_spectrum(w, hs)
    out = {"omega0_rad_s": omega0}
    for name, (dist, src) in channels.items():
        T = np.abs(disturbance_response(lin, np.r_[omega0, w], output, dist, src))
        t0, tb = float(T[0]), T[1:]
        k = int(np.argmax(tb))
        unit_in = LOAD_UNITS.get(dist, f"unit of {dist}")
        out[name] = {
            "gain_at_peak": t0,
            "gain_max_band": float(tb[k]),
            "f_max_band_hz": float(w[k] / (2.0 * math.pi)),
            "gain_pm_rms": float(math.sqrt(np.trapezoid(tb**2 * S, w) / np.trapezoid(S, w))),
            "units": f"{output} per {unit_in}",
        }
    return out


def noise_output_variance(lin: ct.StateSpace, output: str, sources, band=None, omega=None) -> float:
    """Variance of ``output`` the linear loop predicts for unit-intensity white noise inputs.

    ``var = (1/pi) int sum_i |G_i(j omega)|^2 d omega`` over ``omega > 0``
    (two-sided PSD 1 per source, ``amsv_blocks.waves.white_noise``),
    restricted to ``band`` (rad/s) when given: the share of the output's
    variance in the wave band is ``noise_output_variance(..., band=b) /
    noise_output_variance(...)``.

    Parameters
    ----------
    lin : control.StateSpace
        The linearised loop, with named inputs and outputs.
    output : str
        The output.
    sources : sequence of str
        Unit-intensity noise inputs (e.g. ``["w[1]", "w[2]"]``).
    band : tuple of float, optional
        Integration band (rad/s), ``0 < low < high``.
    omega : array_like, optional
        Integration grid (rad/s, increasing); default 20000 points
        logarithmic over 1e-4..1e2 (clipped to ``band``).

    Returns
    -------
    float
        Variance (output units squared).

    Raises
    ------
    ValueError
        A name the system does not have or a bad band.
    """
    if omega is None:
        omega = np.logspace(-4, 2, 20000)
        if band is not None:
            omega = np.geomspace(check_positive("band[0]", band[0]), check_positive("band[1]", band[1]), 4000)
    omega = np.asarray(omega, dtype=float)
    if band is not None:
        lo, hi = float(band[0]), float(band[1])
        if not 0.0 < lo < hi:
            raise ValueError(f"band must satisfy 0 < low < high (rad/s), got {tuple(band)!r}")
        omega = omega[(omega >= lo) & (omega <= hi)]
    total = np.zeros(omega.size)
    for src in sources:
        total += np.abs(_response(_siso(lin, output, src), omega)) ** 2
    return float(np.trapezoid(total, omega) / math.pi)
