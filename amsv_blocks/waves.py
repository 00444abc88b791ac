"""Wave disturbance: Pierson-Moskowitz spectrum, Fossen's shaping filter, drift.

The paper (Section 6) drives the ship with waves of the Pierson-Moskowitz
spectrum at significant wave height ``H_1/3 = 3.8 m`` (its Figure 3) and
states that the drift forces give a sideslip angle under 5 deg (Section 2).
This module provides

- ``pierson_moskowitz_spectrum`` and ``pm_peak_frequency``: the
  modified Pierson-Moskowitz (ITTC) spectrum written with ``H_1/3`` only;
- ``fit_wave_filter``: Fossen's linear second-order wave model
  ``H(s) = K_w s / (s^2 + 2 lam omega0 s + omega0^2)`` fitted to it;
- ``wave_block``: a ``control.NonlinearIOSystem`` with one shaping filter
  per axis (surge, sway, yaw) driven by unit-intensity white noise, times a
  force/moment gain per axis, plus a slowly varying mean drift load per axis
  (a first-order Gauss-Markov bias around a nonzero mean);
- ``white_noise``: the seeded noise input array for a simulation grid.

See ``docs/waves.md`` for the derivations, the gains and measured numbers.

References
----------
T. I. Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*,
Wiley 2011: Section 8.1 (wave spectra, eqs. 8.48-8.50 for the modified PM
spectrum), Section 8.2.5 (linear state-space wave model and its fit),
Section 10.2 (wave drift as a slowly varying bias).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares

from ._factory import Block, BlockSpec, compilable, make_block
from .utils import check_finite, check_positive

__all__ = [
    "G",
    "AXES",
    "PM_A_COEFF",
    "PM_B_COEFF",
    "DEFAULT_PARAMS",
    "PM_FILTER_LAMBDA",
    "SPEC",
    "pierson_moskowitz_spectrum",
    "pm_peak_frequency",
    "pm_spectral_moment0",
    "fit_wave_filter",
    "wave_filter_response",
    "wave_elevation",
    "wave_block",
    "wave_filter_coefficients",
    "wave_update",
    "wave_prepare",
    "wave_output",
    "validate_params",
    "white_noise",
]

G = 9.81
"""Acceleration of gravity used by the spectrum (m/s^2)."""

PM_A_COEFF = 8.1e-3
"""Phillips constant: ``A = 8.1e-3 g^2`` (Fossen 2011, eq. 8.49)."""

PM_B_COEFF = 3.11
"""``B = 3.11 / H_1/3^2`` (m^2 / s^4 per m^2 of Hs; Fossen 2011, eq. 8.50)."""

AXES = ("surge", "sway", "yaw")
"""Order of the three load channels (body axes)."""

DEFAULT_PARAMS = {
    # Sea state (paper, Section 6).
    "hs": 3.8,  # significant wave height H_1/3 (m)
    # First-order wave loads: force (moment) per metre of the shaping
    # filter's output; chosen for a visible but bounded wave-frequency
    # motion of the supply vessel (docs/waves.md, "Gains").
    "wave_gain_surge": 7.5e4,  # N/m
    "wave_gain_sway": 1.9e5,  # N/m
    "wave_gain_yaw": 2.8e6,  # N m/m
    # Mean wave-drift loads (body axes): sway drift sets the sideslip,
    # atan(drift_mean_sway / d22 / u) = 3.0 deg at u = 2.5 m/s.
    "drift_mean_surge": -2.0e4,  # N (added resistance, about 10 % of d11 u at 2.5 m/s)
    "drift_mean_sway": 3.3e4,  # N
    "drift_mean_yaw": 1.25e5,  # N m (sway drift with a 3.8 m = 0.05 L lever arm)
    # Slowly varying part: b' = -b / drift_T + drift_sigma * w (Gauss-Markov).
    "drift_T": 200.0,  # correlation time of the drift loads (s)
    "drift_sigma_surge": 3.0e2,  # N / sqrt(s): stationary std 3.0e3 N (15 % of the mean)
    "drift_sigma_sway": 5.0e2,  # N / sqrt(s): stationary std 5.0e3 N (15 % of the mean)
    "drift_sigma_yaw": 1.9e3,  # N m / sqrt(s): stationary std 1.9e4 N m (15 % of the mean)
}

#: Fit band of ``lam`` in multiples of ``omega0`` (the PM spectrum is below
#: 1e-6 of its peak under 0.5 omega0, and holds 1.5 % of m0 above 3 omega0).
FIT_BAND = (0.0, 3.0)

PM_FILTER_LAMBDA = 0.2582138786498536
"""Relative damping ``lam`` of the fitted wave filter over ``FIT_BAND`` (-).

The value ``fit_wave_filter`` returns; it does not depend on ``H_1/3``
(the spectrum's shape scales with ``omega0``: fits at 1 to 8 m agree to
1e-9), so the block takes it as a constant and computes ``omega0`` and
``K_w`` from ``hs`` in closed form (``wave_filter_coefficients``).
"""


def _check_hs(hs) -> float:
    return check_positive("hs", hs)


def pierson_moskowitz_spectrum(omega, hs):
    """Modified Pierson-Moskowitz (ITTC) wave spectrum in terms of ``H_1/3``.

    ``S(omega) = A omega^-5 exp(-B omega^-4)``, ``A = 8.1e-3 g^2``,
    ``B = 3.11 / H_1/3^2`` (Fossen 2011, eqs. 8.48-8.50). One-sided in
    ``omega`` (rad/s): ``int_0^inf S domega = m0 = A / (4 B)``, which is
    ``0.0627 H_1/3^2``, within 0.3 % of the definition ``H_1/3 = 4 sqrt(m0)``.

    Parameters
    ----------
    omega : float or array_like
        Wave frequency (rad/s), ``>= 0``; ``S(0) = 0`` (the limit).
    hs : float
        Significant wave height ``H_1/3`` (m), ``> 0``.

    Returns
    -------
    float or ndarray
        ``S(omega)`` in m^2 s (same shape as ``omega``).

    Raises
    ------
    ValueError
        If ``hs`` is not a positive finite number or any ``omega`` is
        negative or not finite (the message names the value).
    """
    hs = _check_hs(hs)
    w = np.asarray(omega, dtype=float)
    bad = ~np.isfinite(w) | (w < 0)
    if np.any(bad):
        k = int(np.flatnonzero(bad.ravel())[0])
        where = "" if w.ndim == 0 else f" (first at flat index {k})"
        raise ValueError(f"omega must be finite and >= 0, got {float(w.flat[k])!r}{where}")
    A = PM_A_COEFF * G**2
    B = PM_B_COEFF / hs**2
    pos = w > 0
    ws = np.where(pos, w, 1.0)
    S = np.where(pos, A * ws**-5 * np.exp(-B * ws**-4), 0.0)
    return float(S) if S.ndim == 0 else S


def pm_peak_frequency(hs) -> float:
    """Peak (modal) frequency of ``pierson_moskowitz_spectrum``.

    ``dS/domega = 0`` gives ``omega0 = (4 B / 5)^(1/4) = 1.2558 / sqrt(H_1/3)``
    (rad/s), which is Fossen's ``0.4 sqrt(g / H_1/3)`` within 0.25 % (the
    latter rounds the coefficients).

    Parameters
    ----------
    hs : float
        Significant wave height (m), ``> 0``.

    Returns
    -------
    float
        ``omega0`` (rad/s).
    """
    hs = _check_hs(hs)
    return (4.0 * PM_B_COEFF / (5.0 * hs**2)) ** 0.25


def pm_spectral_moment0(hs) -> float:
    """Zeroth spectral moment ``m0 = A / (4 B)`` of the spectrum (m^2), in closed form.

    Parameters
    ----------
    hs : float
        Significant wave height (m), ``> 0``.

    Returns
    -------
    float
        ``m0`` (m^2).
    """
    hs = _check_hs(hs)
    return PM_A_COEFF * G**2 * hs**2 / (4.0 * PM_B_COEFF)


def wave_filter_response(omega, omega0, lam, K_w):
    """``|H(j omega)|^2`` of ``H(s) = K_w s / (s^2 + 2 lam omega0 s + omega0^2)``.

    Parameters
    ----------
    omega : array_like
        Frequency (rad/s).
    omega0, lam, K_w : float
        Peak frequency (rad/s), relative damping (-), gain (m s^-1/2);
        see ``fit_wave_filter``.

    Returns
    -------
    ndarray
        ``K_w^2 omega^2 / ((omega0^2 - omega^2)^2 + 4 lam^2 omega0^2 omega^2)``.
    """
    w = np.asarray(omega, dtype=float)
    return K_w**2 * w**2 / ((omega0**2 - w**2) ** 2 + (2.0 * lam * omega0 * w) ** 2)


def fit_wave_filter(hs, band=FIT_BAND, n_points=2000):
    """Fit Fossen's linear wave model to the PM spectrum.

    ``H(s) = K_w s / (s^2 + 2 lam omega0 s + omega0^2)`` with ``omega0`` the
    spectrum's peak frequency, ``sigma = sqrt(max S) = sqrt(S(omega0))`` and
    ``K_w = 2 lam omega0 sigma`` (so ``|H(j omega0)|^2 = max S`` for any
    ``lam``); ``lam`` minimises ``sum (|H(j omega_i)|^2 - S(omega_i))^2`` on
    a uniform grid of ``band`` (Fossen 2011, Section 8.2.5). The result for
    ``band = (0, 3) omega0`` is ``lam = 0.2582``, independent of ``H_1/3``
    (the spectrum's shape scales with ``omega0``).

    Parameters
    ----------
    hs : float
        Significant wave height (m), ``> 0``.
    band : tuple of float
        Fit band ``(low, high)`` in multiples of ``omega0``, ``0 <= low < high``.
    n_points : int
        Grid points in the band.

    Returns
    -------
    omega0 : float
        Peak frequency (rad/s).
    lam : float
        Relative damping of the filter (-).
    K_w : float
        Filter gain (m s^-1/2 per unit-intensity noise: the output of a
        filter driven by unit-intensity white noise has two-sided PSD
        ``|H|^2`` in m^2 s).
    sigma : float
        ``sqrt(max S)`` (m s^1/2).
    """
    hs = _check_hs(hs)
    low = check_positive("band[0]", band[0], allow_zero=True)
    high = check_positive("band[1]", band[1])
    if not high > low:
        raise ValueError(f"band must satisfy low < high, got {tuple(band)!r}")
    if int(n_points) < 10:
        raise ValueError(f"n_points must be >= 10, got {n_points!r}")
    omega0 = pm_peak_frequency(hs)
    sigma = math.sqrt(pierson_moskowitz_spectrum(omega0, hs))
    w = np.linspace(low * omega0, high * omega0, int(n_points))
    S = pierson_moskowitz_spectrum(w, hs)

    def residual(p):
        lam = p[0]
        return wave_filter_response(w, omega0, lam, 2.0 * lam * omega0 * sigma) - S

    sol = least_squares(residual, x0=[0.2], bounds=([1e-3], [2.0]), xtol=1e-12, ftol=1e-12)
    if not sol.success:  # pragma: no cover - the problem is one smooth scalar
        raise RuntimeError(f"fit of the wave filter failed: {sol.message}")
    lam = float(sol.x[0])
    return omega0, lam, 2.0 * lam * omega0 * sigma, sigma


def wave_elevation(t, hs, n_components=200, seed=0, band=(0.5, 3.0)):
    """Wave elevation from the PM spectrum as a sum of harmonics.

    ``zeta(t) = sum_k sqrt(2 S(omega_k) d_omega) cos(omega_k t + phi_k)``
    with random phases (seeded) on a grid over ``band * omega0``; its
    variance is ``int S domega ~ m0``. For plots (the paper's Figure 3);
    the simulation loop uses ``wave_block`` instead.

    Parameters
    ----------
    t : array_like
        Times (s).
    hs : float
        Significant wave height (m).
    n_components : int
        Number of harmonics.
    seed : int
        Seed of ``numpy.random.default_rng``.
    band : tuple of float
        Frequency band in multiples of ``omega0``.

    Returns
    -------
    ndarray
        Elevation (m), shape of ``t``.
    """
    hs = _check_hs(hs)
    omega0 = pm_peak_frequency(hs)
    edges = np.linspace(band[0] * omega0, band[1] * omega0, int(n_components) + 1)
    wk = 0.5 * (edges[1:] + edges[:-1])
    dw = np.diff(edges)
    amp = np.sqrt(2.0 * pierson_moskowitz_spectrum(wk, hs) * dw)
    phi = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, wk.size)
    t = np.asarray(t, dtype=float)
    return np.cos(np.multiply.outer(t, wk) + phi) @ amp


@compilable
def wave_filter_coefficients(hs):
    """``(omega0, K_w)`` of the fitted filter at ``hs``, in closed form (compilable).

    ``omega0 = (4 B / 5)^(1/4)`` (``pm_peak_frequency``),
    ``sigma = sqrt(S(omega0))`` and ``K_w = 2 lam omega0 sigma`` with
    ``lam = PM_FILTER_LAMBDA``: what ``fit_wave_filter`` returns, computed
    once per run (``wave_prepare``) so that ``hs`` may change at simulation time.

    Parameters
    ----------
    hs : float
        Significant wave height (m), ``> 0``.

    Returns
    -------
    tuple of float
        ``(omega0, K_w)`` (rad/s, m s^-1/2).
    """
    B = PM_B_COEFF / hs**2
    omega0 = (4.0 * PM_B_COEFF / (5.0 * hs**2)) ** 0.25
    sigma = math.sqrt(PM_A_COEFF * G**2 * omega0**-5 * math.exp(-B * omega0**-4))
    return omega0, 2.0 * PM_FILTER_LAMBDA * omega0 * sigma


def validate_params(p: dict) -> dict:
    """Check every parameter of the block in place, raising ``ValueError`` naming it.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats.
    """
    p["hs"] = _check_hs(p["hs"])
    p["drift_T"] = check_positive("drift_T", p["drift_T"])
    for ax in AXES:
        p[f"wave_gain_{ax}"] = check_positive(f"wave_gain_{ax}", p[f"wave_gain_{ax}"], allow_zero=True)
        p[f"drift_mean_{ax}"] = check_finite(f"drift_mean_{ax}", p[f"drift_mean_{ax}"])
        p[f"drift_sigma_{ax}"] = check_positive(f"drift_sigma_{ax}", p[f"drift_sigma_{ax}"], allow_zero=True)
    return p


@compilable
def wave_prepare(p: dict) -> dict:
    """The filter coefficients of ``p["hs"]``, once per run (``BlockSpec.prepare``).

    Parameters
    ----------
    p : dict
        The block's validated parameters.

    Returns
    -------
    dict
        ``{"wave_omega0": omega0, "wave_K_w": K_w}`` (``wave_filter_coefficients``).
    """
    omega0, K_w = wave_filter_coefficients(p["hs"])
    return {"wave_omega0": omega0, "wave_K_w": K_w}


@compilable
def wave_update(t, x, u, wave_omega0, wave_K_w, drift_T, drift_sigma_surge, drift_sigma_sway, drift_sigma_yaw):
    """Right-hand side of the three shaping filters and drift biases.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[xw1[0..2], xw2[0..2], b[0..2]]``.
    u : array_like
        ``w[0..5]``.
    wave_omega0, wave_K_w : float
        ``omega0``, ``K_w`` of ``hs`` (``wave_prepare``).
    drift_T, drift_sigma_surge, drift_sigma_sway, drift_sigma_yaw : float
        See ``DEFAULT_PARAMS``.

    Returns
    -------
    tuple of float
    """
    omega0, K_w = wave_omega0, wave_K_w
    w0sq = omega0 * omega0
    two_lam_w0 = 2.0 * PM_FILTER_LAMBDA * omega0
    inv_T = 1.0 / drift_T
    return (
        x[3],
        x[4],
        x[5],
        -w0sq * x[0] - two_lam_w0 * x[3] + K_w * u[0],
        -w0sq * x[1] - two_lam_w0 * x[4] + K_w * u[1],
        -w0sq * x[2] - two_lam_w0 * x[5] + K_w * u[2],
        -x[6] * inv_T + drift_sigma_surge * u[3],
        -x[7] * inv_T + drift_sigma_sway * u[4],
        -x[8] * inv_T + drift_sigma_yaw * u[5],
    )


@compilable
def wave_output(
    t, x, u, wave_gain_surge, wave_gain_sway, wave_gain_yaw, drift_mean_surge, drift_mean_sway, drift_mean_yaw
):
    """Loads ``tau_w[i] = wave_gain_i xw2[i] + drift_mean_i + b[i]``: states only.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[xw1[0..2], xw2[0..2], b[0..2]]``.
    u : array_like
        Unused.
    wave_gain_surge, wave_gain_sway, wave_gain_yaw : float
        First-order load gains.
    drift_mean_surge, drift_mean_sway, drift_mean_yaw : float
        Mean drift loads.

    Returns
    -------
    tuple of float
    """
    return (
        wave_gain_surge * x[3] + drift_mean_surge + x[6],
        wave_gain_sway * x[4] + drift_mean_sway + x[7],
        wave_gain_yaw * x[5] + drift_mean_yaw + x[8],
    )


SPEC = BlockSpec(
    name="waves",
    states=tuple(f"xw1[{i}]" for i in range(3)) + tuple(f"xw2[{i}]" for i in range(3)) + tuple(f"b[{i}]" for i in range(3)),
    inputs=tuple(f"w[{i}]" for i in range(6)),
    outputs=tuple(f"tau_w[{i}]" for i in range(3)),
    defaults=DEFAULT_PARAMS,
    update=wave_update,
    output=wave_output,
    feedthrough={},
    validate=validate_params,
    prepare=wave_prepare,
    prepared=("wave_omega0", "wave_K_w"),
)


def wave_block(params: dict | None = None, name: str = "waves") -> Block:
    """Wave and wave-drift loads on the three body axes (surge, sway, yaw).

    Per axis ``i`` (Fossen 2011, Sections 8.2.5 and 10.2):

    - first-order wave load: ``xw1' = xw2``,
      ``xw2' = -omega0^2 xw1 - 2 lam omega0 xw2 + K_w w[i]`` (the shaping
      filter ``K_w s / (s^2 + 2 lam omega0 s + omega0^2)`` from ``w[i]`` to
      ``xw2``, fitted to the PM spectrum at ``hs``), times ``wave_gain_*``;
    - drift load: mean ``drift_mean_*`` plus a Gauss-Markov bias
      ``b' = -b / drift_T + drift_sigma_* w[3 + i]``;

    ``tau_w[i] = wave_gain_i xw2[i] + drift_mean_i + b[i]``.

    ``omega0`` and ``K_w`` are computed from ``hs`` once per run
    (``wave_prepare``, the block's ``prepare``), so every parameter,
    ``hs`` included, may be changed at simulation time. The loads are in body axes
    and do not depend on the heading (the paper's ship keeps a sideslip of a
    few degrees along the whole path); the three noise inputs are independent.

    States
    ------
    xw1[0..2] : integral of the shaping filter output (m s), per axis.
    xw2[0..2] : shaping filter output, wave-elevation equivalent (m).
    b[0..2] : slowly varying part of the drift load (N, N, N m).

    Inputs
    ------
    w[0..5] : unit-intensity white noise (``white_noise``): 0..2 drive the
        wave filters of surge, sway, yaw; 3..5 the drift biases.

    Outputs
    -------
    tau_w[0..2] : disturbance force surge (N), sway (N), yaw moment (N m);
        wire to ``vessel.tau_d[0..2]`` (the ``tau_1..3`` of eq. (5)).

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS`` (``hs``, ``wave_gain_{surge,sway,yaw}``,
        ``drift_mean_{...}``, ``drift_T``, ``drift_sigma_{...}``).
    name : str
        System name.

    Returns
    -------
    Block
        The block, 9 states, 6 inputs, 3 outputs.

    Raises
    ------
    ValueError
        A bad or unknown parameter (named).
    """
    return make_block(SPEC, params, name)


def white_noise(T, n_channels=6, seed=0):
    """Seeded unit-intensity white noise on a uniform time grid.

    Independent samples ``N(0, 1/dt)`` per channel and time point, to be held
    over each step (or interpolated) by the simulator: a held sequence with
    variance ``1/dt`` has a two-sided power spectral density of 1 at
    frequencies well below ``1/dt``, so a filter's output variance does not
    depend on ``dt`` (as long as ``dt`` resolves the filter's band).

    Parameters
    ----------
    T : array_like
        Uniform, strictly increasing time grid (s), at least 2 points.
    n_channels : int
        Number of channels (6 for ``wave_block``).
    seed : int or numpy.random.SeedSequence
        Seed of ``numpy.random.default_rng``; the same seed gives the same array.

    Returns
    -------
    ndarray
        Shape ``(n_channels, len(T))``.

    Raises
    ------
    ValueError
        If ``T`` is not 1-D, finite, strictly increasing and uniform, or
        ``n_channels`` is not a positive integer, or ``seed`` is missing.
    """
    T = np.asarray(T, dtype=float)
    if T.ndim != 1 or T.size < 2:
        raise ValueError(f"T must be a 1-D time grid with at least 2 points, got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise ValueError("T must be finite (found NaN or inf)")
    steps = np.diff(T)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise ValueError(f"T must be strictly increasing: T[{k}] = {T[k]!r}, T[{k + 1}] = {T[k + 1]!r}")
    dt = (T[-1] - T[0]) / (T.size - 1)
    dev = np.abs(steps - dt)
    if np.any(dev > 1e-6 * dt + 1e-12):
        k = int(np.argmax(dev))
        raise ValueError(f"T must be uniform: step {k} is {steps[k]!r}, the mean step is {dt!r}")
    if isinstance(n_channels, bool) or int(n_channels) != n_channels or n_channels < 1:
        raise ValueError(f"n_channels must be a positive integer, got {n_channels!r}")
    if seed is None:
        raise ValueError("seed must be given (an int or a SeedSequence) so that runs are reproducible")
    rng = np.random.default_rng(seed)
    return rng.standard_normal((int(n_channels), T.size)) / math.sqrt(dt)
