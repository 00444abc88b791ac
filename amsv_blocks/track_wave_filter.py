"""Cross-track wave filter: the low-frequency cross-track error the guidance should see.

Not in the paper. In a sea the measured cross-track error ``y_e`` carries
the ship's first-order wave motion (sway and the sway that a wave-frequency
heading makes, ``U sin(psi_w)``); a high-bandwidth ESO and a short
look-ahead turn it into wave-frequency heading commands, and the heading
controller then works the thrusters at the wave frequency for nothing
(``docs/wave_filter.md``: in the linearised FT-ESO-LOS loop this path, not
the heading measurement, carries most of the wave band of ``tau_r``).
The heading wave filter (``amsv_blocks.wave_filter``) alone cannot
remove it; this block does the same for ``y_e``, with the cross-track
kinematics (4) as its low-frequency model (Fossen 2011, Sections 8.2.5 and
11.4)::

    xi_y'  = y_w                                     wave model, as waves.py
    y_w'   = -omega0^2 xi_y - 2 lambda omega0 y_w
    y_lf'  = U sin(N) + U cos(N) c - gamma_p' x_e    kinematics (4), N = psi - gamma_p
    c'     = 0                                       slowly varying crab (sideslip) angle
    y_e    = y_lf + y_w                              the measured cross-track error

Observer: the model plus ``K e``, ``e = y_e - y_lf_hat - y_w_hat``; the gain
places ``det(sI - A + K C)`` at ``(s^2 + 2 zeta_n omega0 s + omega0^2)
(s + omega_y)^2`` with ``g = U cos(N)`` (``track_gains``, closed form)::

    k1 = (omega0^4 + d0 (1 - 4 lambda^2) + 2 d1 lambda omega0 - d2 omega0^2) / omega0^4
    k2 = (2 d0 lambda - d1 omega0 + d3 omega0^3 - 2 lambda omega0^4) / omega0^3
    k3 = (d1 omega0 - 2 d0 lambda) / omega0^3
    k4 = d0 / (g omega0^2)

(``s^4 + d3 s^3 + ... + d0`` the desired polynomial). ``g`` is floored at
``twf_u_min`` so the gain stays finite at rest. The heading it reads
should be the low-frequency heading (``wave_filter.psi_hat``): the wave
heading's contribution to ``y_e`` is then part of the wave motion the
notch removes.

Shares ``hs``, ``wf_omega0``, ``wf_lambda``, ``wf_zeta`` with
``amsv_blocks.wave_filter`` (one sea, one wave model); its own poles are
``twf_omega_y``. Default 0.3 rad/s: the gain ``ye_lf / y_e`` is then 0.27
at ``omega0`` and 1 at DC; in the paper's FT-ESO-LOS loop (seed 1, dt
0.025 s, window 600-900 s) 0.1 rad/s let the cross-track RMS grow from
0.11 m to 2.5 m, 0.3 rad/s to 0.47 m, 1.0 rad/s to 0.15 m while keeping
72 % of the yaw moment's power in the wave band (``docs/wave_filter.md``).
"""

from __future__ import annotations

import math

from ._factory import Block, BlockSpec, compilable, make_block
from .utils import check_positive, wrap_s
from .wave_filter import DEFAULT_PARAMS as _WF
from .wave_filter import peak_frequency, validate_wave_model

__all__ = ["DEFAULT_PARAMS", "SPEC", "track_gains", "track_filter_update", "track_filter_output", "track_wave_filter_block", "validate_params"]

DEFAULT_PARAMS = {
    "hs": _WF["hs"],  # the sea's H_1/3 (m): omega0 unless wf_omega0 > 0
    "wf_omega0": _WF["wf_omega0"],  # wave model peak frequency (rad/s); 0 = the PM peak of hs
    "wf_lambda": _WF["wf_lambda"],  # wave model damping (-)
    "wf_zeta": _WF["wf_zeta"],  # notch damping (-), > wf_lambda
    "twf_omega_y": 0.3,  # double low-frequency pole of the cross-track filter (rad/s)
    "twf_u_min": 0.5,  # floor of U cos(N) in the crab-angle gain (m/s)
}


def validate_params(p: dict) -> dict:
    """Check the cross-track filter's parameters in place; raise ``ValueError`` naming a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats.

    Raises
    ------
    ValueError
        ``hs``, ``twf_omega_y``, ``twf_u_min`` not positive, ``wf_omega0``
        negative, ``wf_lambda`` outside (0, 1), ``wf_zeta <= wf_lambda``.
    """
    validate_wave_model(p)  # the heading filter's wave model and its checks
    p["twf_omega_y"] = check_positive("twf_omega_y", p["twf_omega_y"])
    p["twf_u_min"] = check_positive("twf_u_min", p["twf_u_min"])
    return p


@compilable
def track_gains(omega0, lam, zeta, omega_y, g):
    """Closed-form gains ``k1 .. k4`` of the cross-track filter (module docstring).

    Parameters
    ----------
    omega0 : float
        Wave model peak frequency (rad/s), ``> 0``.
    lam : float
        Wave model damping, ``0 < lam < 1``.
    zeta : float
        Notch damping (-).
    omega_y : float
        Double low-frequency pole (rad/s).
    g : float
        ``U cos(N)`` (m/s), nonzero.

    Returns
    -------
    tuple of float
        ``(k1, k2, k3, k4)``: on the innovation of ``xi_y`` (s), ``y_w``
        (-), ``y_lf`` (1/s), ``c`` (rad / (m s)).
    """
    w, w2 = omega0, omega0 * omega0
    q1, q0 = 2.0 * zeta * w, w2
    # (s^2 + q1 s + q0)(s^2 + 2 omega_y s + omega_y^2)
    c1, c0 = 2.0 * omega_y, omega_y * omega_y
    d3 = q1 + c1
    d2 = q0 + q1 * c1 + c0
    d1 = q0 * c1 + q1 * c0
    d0 = q0 * c0
    k1 = (w2 * w2 + d0 * (1.0 - 4.0 * lam * lam) + 2.0 * d1 * lam * w - d2 * w2) / (w2 * w2)
    k2 = (2.0 * d0 * lam - d1 * w + d3 * w2 * w - 2.0 * lam * w2 * w2) / (w2 * w)
    k3 = (d1 * w - 2.0 * d0 * lam) / (w2 * w)
    k4 = d0 / (g * w2)
    return (k1, k2, k3, k4)


@compilable
def track_filter_update(t, x, u, hs, wf_omega0, wf_lambda, wf_zeta, twf_omega_y, twf_u_min):
    """Right-hand side of the cross-track filter.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[xi_y, y_w, y_lf, c]`` (m s, m, m, rad).
    u : array_like
        ``[y_e, x_e, U, psi, gamma_p, gamma_p_dot]``.
    hs, wf_omega0, wf_lambda, wf_zeta, twf_omega_y, twf_u_min : float
        See ``DEFAULT_PARAMS``.

    Returns
    -------
    tuple of float
    """
    w0 = peak_frequency(hs, wf_omega0)
    n_ang = wrap_s(u[3] - u[4])
    speed = u[2]
    g = speed * math.cos(n_ang)
    g_gain = max(g, twf_u_min)  # the crab-angle gain stays finite at rest
    k1, k2, k3, k4 = track_gains(w0, wf_lambda, wf_zeta, twf_omega_y, g_gain)
    e = u[0] - x[2] - x[1]
    return (
        x[1] + k1 * e,
        -w0 * w0 * x[0] - 2.0 * wf_lambda * w0 * x[1] + k2 * e,
        speed * math.sin(n_ang) + g * x[3] - u[5] * u[1] + k3 * e,
        k4 * e,
    )


@compilable
def track_filter_output(t, x, u):
    """Outputs ``(ye_lf, ye_w_hat, crab_hat)``: states only.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        The four states.
    u : array_like
        Inputs, unused.

    Returns
    -------
    tuple of float
    """
    return (x[2], x[1], x[3])


SPEC = BlockSpec(
    name="track_wave_filter",
    states=("xi_y", "ye_w_hat", "ye_lf", "crab_hat"),
    inputs=("y_e", "x_e", "U", "psi", "gamma_p", "gamma_p_dot"),
    outputs=("ye_lf", "ye_w_hat", "crab_hat"),
    defaults=DEFAULT_PARAMS,
    update=track_filter_update,
    output=track_filter_output,
    feedthrough={},
    validate=validate_params,
)


def track_wave_filter_block(params: dict | None = None, name: str = "track_wave_filter") -> Block:
    """Cross-track wave filter as a ``control.NonlinearIOSystem`` (module docstring).

    States
    ------
    xi_y : integral of the wave cross-track motion (m s)
    ye_w_hat : wave-frequency cross-track motion (m)
    ye_lf : low-frequency cross-track error (m)
    crab_hat : slowly varying crab (sideslip) angle (rad)

    Inputs
    ------
    y_e, x_e : measured cross- and along-track errors (m)
    U : speed over ground (m/s)
    psi : heading (rad), the low-frequency one where a heading filter runs
    gamma_p : path tangent angle (rad)
    gamma_p_dot : path tangent rate (rad/s)

    Outputs
    -------
    ye_lf : low-frequency cross-track error (m): what the ESO and the LOS law read
    ye_w_hat : wave-frequency cross-track motion (m)
    crab_hat : the filter's own crab-angle estimate (rad)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``; all may be overridden at
        simulation time.
    name : str
        System name.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        A bad value or an unknown key (named).
    """
    return make_block(SPEC, params, name)
