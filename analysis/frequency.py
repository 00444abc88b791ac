"""Frequency response of the linearised loops: margins, wave sensitivity, ESO band.

* Heading and surge loops: each closed loop is opened at the yaw moment
  (``vessel.tau_r``) or the surge force (``vessel.tau_u``) with
  ``analysis.opening.open_at``; the FGO keeps seeing the commanded
  force (it belongs to the controller side). ``L(s) = -G_{d -> tau_c}`` in
  the negative-feedback convention. The inner loop alone (vessel + FGO +
  surge + heading, ``psi_d`` held) gives the controller's own margins; the
  full loops add the guidance around it.
* A hand-built ``control.ss`` of the inner yaw and surge loops
  (``hand_built_yaw_loop``, ``hand_built_surge_loop``), from the
  equations of (5), (45)-(46), (48)-(50) with the local slopes of the
  smoothed terms, cross-checks the margins of the linearised interconnection.
* Sensitivity of the cross-track error to the wave loads: the loops with a
  disturbance added at ``vessel.tau_d[1]`` (sway force) and
  ``vessel.tau_d[2]`` (yaw moment), ``|y_e / tau|`` over the
  Pierson-Moskowitz band (peak ``pm_peak_frequency(3.8) = 0.64 rad/s``),
  and the variance of ``y_e`` the linear model predicts from the
  first-order wave filters against a simulated run.
* The ESO's bandwidth: ``beta_hat / beta = U lambda2 g / (s^2 + lambda1 g s
  + U lambda2 g)`` with ``g`` the describing-function gain of
  ``sig^rho1`` at the error amplitude (``control.describing_function``).

Margins are read from the frequency response on a dense logarithmic grid
(``control.stability_margins`` of an FRD); the hand-built systems are small
enough for ``control.margin`` on their transfer functions too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import control as ct
import numpy as np

from amsv_blocks.utils import sig

from .inner import inner_loop, trim_inner
from .opening import open_at, opened_op, loop_transfer
from .smoothing import op_params, smoothing_params
from .trim import loop_block_params

__all__ = [
    "OMEGA",
    "margins",
    "inner_margins",
    "loop_margins",
    "hand_built_yaw_loop",
    "hand_built_surge_loop",
    "wave_sensitivity",
    "predicted_ye_rms",
    "eso_bandwidth",
]

#: Frequency grid of the margins and plots (rad/s).
OMEGA = np.logspace(-5, 3, 4000)

#: Scales of the loop-opening inputs (see ``opening.open_at``).
SCALE = {"vessel.tau_r": 1e6, "vessel.tau_u": 1e4, "vessel.tau_d[1]": 1e4, "vessel.tau_d[2]": 1e6}


def margins(L, omega: np.ndarray = OMEGA) -> dict:
    """Gain margin (dB), phase margin (deg) and their frequencies from ``L(j omega)``.

    Parameters
    ----------
    L : control.LTI
        Loop transfer function (negative-feedback convention).
    omega : ndarray
        Frequency grid (rad/s) of the response the margins are read from.

    Returns
    -------
    dict
        ``gm_db`` (``inf`` without a phase crossover; negative when the
        loop is conditionally stable and the margin is a gain *reduction*),
        ``pm_deg``, ``wg`` (phase-crossover), ``wc`` (gain-crossover), in
        rad/s, and ``delay_margin_s = PM / wc``, the pure delay the loop
        tolerates at the actuator.
    """
    frd = ct.frd(L, omega)
    gm, pm, _sm, wpc, wgc, _wms = ct.stability_margins(frd)
    gm_db = 20.0 * math.log10(gm) if np.isfinite(gm) and gm > 0 else math.inf
    dm = math.radians(pm) / wgc if np.isfinite(pm) and wgc > 0 else math.inf
    return {"gm_db": float(gm_db), "pm_deg": float(pm), "wg": float(wpc), "wc": float(wgc), "delay_margin_s": float(dm)}


def _slope(width: float, a: float) -> float:
    """Slope at 0 of the smoothed ``x (x^2 + w^2)^((a-1)/2)``: ``w^(a - 1)``."""
    return width ** (a - 1.0)


def _block_widths(loop, smoothing) -> dict[str, float]:
    """Block name -> its smoothing width (``smoothing`` a factor, or ``{key: width}``)."""
    given = dict(smoothing) if isinstance(smoothing, Mapping) else smoothing_params(loop, smoothing)
    out = {}
    for sub in loop.syslist:
        keys = list(getattr(getattr(sub, "spec", None), "smoothing", None) or {})
        if keys:
            out[sub.name] = float(given.get(keys[0], 0.0))
    return out


def inner_margins(drift: bool = True, params: Mapping | None = None, smoothing: float | Mapping = 1.0) -> dict:
    """Margins of the inner heading and surge loops (straight line, smoothed terms).

    Parameters
    ----------
    drift : bool
        Trim with the mean drift loads.
    params : Mapping, optional
        Overrides of the inner loop's blocks.
    smoothing : float or Mapping
        Factor on the declared widths, or ``{key: width}``.

    Returns
    -------
    dict
        ``heading``, ``surge`` (``margins``), ``L_heading``, ``L_surge``, ``op``.
    """
    sys = inner_loop(params)
    op = trim_inner(sys, drift=drift, smoothing=smoothing)
    Lr = loop_transfer(sys, op, "vessel.tau_r", "tau_r", SCALE["vessel.tau_r"])
    Lu = loop_transfer(sys, op, "vessel.tau_u", "tau_u", SCALE["vessel.tau_u"])
    return {"heading": margins(Lr), "surge": margins(Lu), "L_heading": Lr, "L_surge": Lu, "op": op}


def loop_margins(sys, op: Mapping) -> dict:
    """Heading and surge margins of a full closed loop at its operating point.

    Parameters
    ----------
    sys : control.InterconnectedSystem
        The loop.
    op : Mapping
        Its ``operating_point``.

    Returns
    -------
    dict
        ``heading``, ``surge`` (``margins``), ``L_heading``, ``L_surge``.
    """
    Lr = loop_transfer(sys, op, "vessel.tau_r", "tau_r", SCALE["vessel.tau_r"])
    Lu = loop_transfer(sys, op, "vessel.tau_u", "tau_u", SCALE["vessel.tau_u"])
    return {"heading": margins(Lr), "surge": margins(Lu), "L_heading": Lr, "L_surge": Lu}


def _inner_model(params, smoothing):
    sys = inner_loop(params)
    bp = loop_block_params(sys)
    p = {**bp["fgo"], **bp["surge"], **bp["heading"]}
    return p, bp["vessel"], _block_widths(sys, smoothing)


def hand_built_yaw_loop(u0: float = 3.0, params: Mapping | None = None, smoothing: float | Mapping = 1.0) -> ct.StateSpace:
    """The inner yaw loop as ``control.ss`` from the equations (no drift, ``beta_hat = 0``).

    States ``psi, v, r, rh, I3``; input the applied yaw moment ``tau`` (N m);
    output the commanded moment ``tau_c``; returns ``L = -tau_c / tau``.
    With ``v = r = 0``, ``beta_hat = 0`` and the nominal model equal to the
    plant, linearising (5), (45)-(46) and (49)-(50) gives::

        psi' = r
        v'   = -(m11 u0 / m22) r - (d22 / m22) v
        r'   = ((m11 - m22) u0 v - d33 r + tau) / m33
        rh'  = -c1 r - k4 g6 (r + c1 psi)            (tau_c substituted)
        I3'  = g4 (r - rh)
        tau_c = d33 r - m33 c1 r - m33 k4 g6 (r + c1 psi) - m33 (lambda5 g4 (r - rh) + lambda6 I3)

    with ``c1 = a + b l1`` (``l1`` the slope of the bounded TSM term at 0),
    ``g4``, ``g6`` the slopes of the smoothed ``sig^rho4``, ``sig^rho6``;
    the switching term ``k5 sgn`` is left out (switch it off with ``k5``
    tiny to compare). Gains and the hull are those of the inner loop's
    blocks (``params`` applied).

    Parameters
    ----------
    u0 : float
        Surge speed (m/s).
    params : Mapping, optional
        Overrides of the inner loop's blocks.
    smoothing : float or Mapping
        Factor on the declared widths, or ``{key: width}``.

    Returns
    -------
    control.StateSpace
        ``L``.
    """
    p, V, w = _inner_model(params, smoothing)
    m11, m22, m33, d22, d33 = V["m11"], V["m22"], V["m33"], V["d22"], V["d33"]
    alpha = p["p1"] / p["q1"]
    l1 = (2.0 - alpha) * p["eps_tsm"] ** (alpha - 1.0)
    c1 = p["a_tsm"] + p["b_tsm"] * l1
    g4, g6 = _slope(w["fgo"], p["rho4"]), _slope(w["heading"], p["rho6"])
    k4, l5, l6 = p["k4"], p["lambda5"], p["lambda6"]
    A = np.array([
        [0.0, 0.0, 1.0, 0.0, 0.0],
        [0.0, -d22 / m22, -m11 * u0 / m22, 0.0, 0.0],
        [0.0, (m11 - m22) * u0 / m33, -d33 / m33, 0.0, 0.0],
        [-k4 * g6 * c1, 0.0, -c1 - k4 * g6, 0.0, 0.0],
        [0.0, 0.0, g4, -g4, 0.0],
    ])  # fmt: skip
    B = np.array([[0.0], [0.0], [1.0 / m33], [0.0], [0.0]])
    C = np.array([[-m33 * k4 * g6 * c1, 0.0, d33 - m33 * c1 - m33 * k4 * g6 - m33 * l5 * g4, m33 * l5 * g4, -m33 * l6]])
    G = ct.ss(A, B, C, [[0.0]], states=["psi", "v", "r", "rh", "I3"], inputs=["tau"], outputs=["tau_c"])
    return -G


def hand_built_surge_loop(u0: float = 3.0, params: Mapping | None = None, smoothing: float | Mapping = 1.0) -> ct.StateSpace:
    """The inner surge loop as ``control.ss`` (no drift, ``beta_hat = 0``, ``r = 0``).

    States ``u, uh, I1``; ``L = -tau_c / tau``::

        u'   = (-d11 u + tau) / m11
        uh'  = -k2 g5 u                                (tau_c substituted)
        I1'  = g3 (u - uh)
        tau_c = d11 u - m11 k2 g5 u - m11 (lambda3 g3 (u - uh) + lambda4 I1)

    Parameters
    ----------
    u0 : float
        Surge speed (m/s) (the surge loop does not depend on it).
    params : Mapping, optional
        Overrides of the inner loop's blocks.
    smoothing : float or Mapping
        Factor on the declared widths, or ``{key: width}``.

    Returns
    -------
    control.StateSpace
        ``L``.
    """
    p, V, w = _inner_model(params, smoothing)
    m11, d11 = V["m11"], V["d11"]
    g3, g5 = _slope(w["fgo"], p["rho3"]), _slope(w["surge"], p["rho5"])
    k2, l3, l4 = p["k2"], p["lambda3"], p["lambda4"]
    A = np.array([[-d11 / m11, 0.0, 0.0], [-k2 * g5, 0.0, 0.0], [g3, -g3, 0.0]])
    B = np.array([[1.0 / m11], [0.0], [0.0]])
    C = np.array([[d11 - m11 * k2 * g5 - m11 * l3 * g3, m11 * l3 * g3, -m11 * l4]])
    G = ct.ss(A, B, C, [[0.0]], states=["u", "uh", "I1"], inputs=["tau"], outputs=["tau_c"])
    return -G


def wave_sensitivity(sys, op: Mapping, omega: np.ndarray = OMEGA) -> dict:
    """``|y_e / tau_d[1]|`` (m/N) and ``|y_e / tau_d[2]|`` (m/(N m)) of a closed loop, and ``y_e`` per unit noise.

    Parameters
    ----------
    sys : control.InterconnectedSystem
        The loop (inputs ``w[0..5]``, output ``y_e``).
    op : Mapping
        Its operating point (with the smoothing ``params``).
    omega : ndarray
        Frequencies (rad/s).

    Returns
    -------
    dict
        ``sway`` and ``yaw``: magnitude arrays over ``omega``; ``noise``:
        the linearised ``w[i] -> y_e`` systems (``i = 0..5``).
    """
    out = {}
    params = op_params(sys, op)
    for key, dest in (("sway", "vessel.tau_d[1]"), ("yaw", "vessel.tau_d[2]")):
        opened = open_at(sys, dest, scale=SCALE[dest], cut=False)
        oop = opened_op(opened, op)
        lin = ct.linearize(opened, oop["x"], oop["u"], params=params, copy_names=True)
        k_in, k_out = lin.input_labels.index("brk_d"), lin.output_labels.index("y_e")
        G = ct.ss(lin.A, lin.B[:, [k_in]], lin.C[[k_out], :], lin.D[[k_out]][:, [k_in]]) * (1.0 / SCALE[dest])
        out[key] = np.abs(G(1j * omega)).ravel()
    lin = ct.linearize(sys, op["x"], op["u"], params=params, copy_names=True)
    k_out = lin.output_labels.index("y_e")
    out["noise"] = [ct.ss(lin.A, lin.B[:, [lin.input_labels.index(f"w[{i}]")]], lin.C[[k_out], :], 0.0) for i in range(6)]
    return out


def predicted_ye_rms(noise_systems, channels=(0, 1, 2), omega: np.ndarray | None = None) -> float:
    """RMS of ``y_e`` the linear loop predicts for unit-intensity white noise (m).

    ``var = (1/pi) int_0^inf sum_i |G_i(j omega)|^2 d omega`` (two-sided
    PSD 1, ``amsv_blocks.waves.white_noise``); the first-order wave
    channels by default (the drift channels 3..5 are slow and their
    variance needs a run much longer than their 200 s correlation time).

    Parameters
    ----------
    noise_systems : sequence of control.StateSpace
        ``w[i] -> y_e`` (``wave_sensitivity``).
    channels : sequence of int
        Channels summed.
    omega : ndarray, optional
        Integration grid (rad/s).

    Returns
    -------
    float
        RMS (m).
    """
    omega = np.logspace(-4, 2, 20000) if omega is None else omega
    S = sum(np.abs(noise_systems[i](1j * omega)).ravel() ** 2 for i in channels)
    return float(math.sqrt(np.trapezoid(S, omega) / math.pi))


def eso_bandwidth(amplitude: float, speed: float, lambda1: float, lambda2: float, rho1: float) -> tuple:
    """-3 dB bandwidth (rad/s) of ``beta_hat / beta`` at an error amplitude (m).

    The gain of ``sig^rho1`` is its describing function at ``amplitude``
    (``control.describing_function``).

    Parameters
    ----------
    amplitude : float
        Amplitude of ``e1 = y_e - z1`` (m).
    speed : float
        ``U`` (m/s).
    lambda1, lambda2, rho1 : float
        The ESO's gains (14).

    Returns
    -------
    tuple
        ``(bandwidth, describing-function gain, transfer function)``.
    """
    g = float(np.real(np.ravel(ct.describing_function(lambda x: sig(x, rho1), amplitude))[0]))
    T = ct.tf([speed * lambda2 * g], [1.0, lambda1 * g, speed * lambda2 * g])
    return float(ct.bandwidth(T)), g, T
