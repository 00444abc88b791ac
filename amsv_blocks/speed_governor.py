"""Speed governor: on a thruster fault, slow the surge reference to a speed the turn can be held at.

On the supply vessel the steady-turn yaw moment of a turn of curvature
``kappa`` sailed at surge speed ``u`` is (``amsv_blocks.steady_turn``, the
yaw row of (5))::

    tau_r(u) = r (d33 + (m11 - m22) m11 u^2 / d22),   r = U kappa,
    U = u / sqrt(1 - (m11 kappa u / d22)^2)                        (sway: tan(beta) = -m11 r / d22)

The bracket changes sign at ``u_0 = sqrt(d33 d22 / ((m22 - m11) m11))``
(1.78 m/s): faster, the Munk moment exceeds the yaw damping and the
thrusters hold the ship *out* of the turn; at ``u_0`` a steady turn of any
curvature needs no yaw moment at all. Slowing from the 2.25 m/s cruise to
``u_0`` therefore frees the whole remaining moment for the sea.

``fault_speed`` gives the reduced speed: the fastest surge speed (at most
``u_max``, at least the floor ``u_min``) at which the path's sharpest turn
``kappa_max`` is held with the remaining moment less the sea's margin
(``steady_turn.sea_load``, the ``n_sigma`` of the feasible region); when no
speed holds it with that margin, the speed that leaves the largest margin
(``u_0`` when it lies in ``[u_min, u_max]``).

The block (``speed_governor_block``) sits between the cruise reference and
the surge controller. While the available yaw moment ``tau_r_avail`` (the
thruster fault block's ``tau_r_max``) is below the full limit
``gov_tau_full``, the reference goes to ``min(u_ref_c, gov_u_fault)``
through a critically damped second-order transition of time constant
``gov_T`` (two first-order lags of ``gov_T`` in series), and back to the
cruise reference the same way once the fault ends::

    e'  = e_dot
    e_dot' = (e* - e) / gov_T^2 - 2 e_dot / gov_T,
    e* = min(gov_u_fault - u_ref_c, 0) while tau_r_avail < gov_tau_full, else 0
    u_ref = u_ref_c + e,   u_ref_dot = u_ref_dot_c + e_dot

``u_ref_dot`` is a state (continuous), the exact derivative of ``u_ref``
for a cruise reference whose ``u_ref_dot_c`` is its derivative: the surge
law (48) gets a differentiable reference. Without a fault ``e* = 0``, the
states stay exactly 0 and the outputs are the cruise reference bit for bit.

The time constant: the step response ``1 - (1 + t/T) e^(-t/T)`` decelerates
at most ``Delta / (e T)``; for the 0.47 m/s step from 2.25 to 1.78 m/s the
surge force ``d11 u - m22 v r + m11 u'`` stays positive (no reverse thrust
of the main propellers) for ``T`` above about 7 s, so ``gov_T = 10`` s:
90 % of the step in 39 s, within the first eighth of a 300 s fault window.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from scipy.optimize import brentq

from ._factory import Block, BlockSpec, compilable, make_block
from .actuator import SUPPLY_TAU_R_MAX
from .steady_turn import DEFAULT_N_SIGMA, VesselModel, sea_load, steady_turn_diagonal
from .utils import check_finite, check_positive

__all__ = [
    "DEFAULT_PARAMS",
    "U_FLOOR",
    "zero_moment_speed",
    "turn_moment",
    "fault_speed",
    "speed_governor_block",
    "speed_governor_update",
    "speed_governor_output",
]

#: The lowest reduced speed ``fault_speed`` gives (m/s): below it the ship answers its rudder-less
#: heading loop slowly and the path point runs away from it.
U_FLOOR = 1.0


def _diagonal(params: Mapping | None):
    model = VesselModel.from_params(params)
    return model.M[0, 0], model.M[1, 1], model.D[1, 1], model.D[2, 2]


def zero_moment_speed(params: Mapping | None = None) -> float:
    """The surge speed at which a steady turn of any curvature needs no yaw moment (m/s).

    ``u_0 = sqrt(d33 d22 / ((m22 - m11) m11))``, where the yaw bracket of
    ``turn_moment`` changes sign (1.78 m/s for the supply vessel).

    Parameters
    ----------
    params : Mapping, optional
        Vessel parameters (``amsv_blocks.vessel.DEFAULT_PARAMS`` keys).

    Returns
    -------
    float
        ``u_0`` (m/s); ``inf`` when ``m22 <= m11`` (the bracket never changes sign).
    """
    m11, m22, d22, d33 = _diagonal(params)
    if m22 <= m11:
        return math.inf
    return math.sqrt(d33 * d22 / ((m22 - m11) * m11))


def turn_moment(u, kappa, params: Mapping | None = None) -> np.ndarray:
    """The yaw moment a steady turn of curvature ``kappa`` needs at surge speed ``u`` (N m), closed form.

    ``tau_r = U kappa (d33 + (m11 - m22) m11 u^2 / d22)`` with
    ``U = u / sqrt(1 - (m11 kappa u / d22)^2)`` (the diagonal model (5):
    ``u = U cos(beta)``, ``tan(beta) = -m11 U kappa / d22``). No steady
    turn exists for ``m11 |kappa| u >= d22``: ``nan`` there.

    Parameters
    ----------
    u : float or array_like
        Surge speed (m/s), ``> 0``.
    kappa : float or array_like
        Curvature (1/m), broadcast against ``u``.
    params : Mapping, optional
        Vessel parameters.

    Returns
    -------
    ndarray
        ``tau_r`` (N m), the sign of ``steady_turn.steady_turn_diagonal``'s.

    Raises
    ------
    ValueError
        A non-positive or non-finite speed, a non-finite curvature.
    """
    u = np.asarray(u, dtype=float)
    if not (np.all(np.isfinite(u)) and np.all(u > 0)):
        raise ValueError(f"turn_moment: u must be positive and finite, got {u!r}")
    u, kappa = np.broadcast_arrays(u, np.asarray(kappa, dtype=float))
    m11, _m22, d22, _d33 = _diagonal(params)
    with np.errstate(invalid="ignore"):
        a2 = (m11 * kappa * u / d22) ** 2
    ok = a2 < 1.0
    # the speed over ground of that surge speed, then the steady turn's own closed form (a non-finite
    # kappa is refused there)
    U = np.where(ok, u / np.sqrt(np.where(ok, 1.0 - a2, 1.0)), u)
    return np.where(ok, steady_turn_diagonal(U, kappa, params)["tau_r"], np.nan)


def fault_speed(
    kappa_max: float,
    tau_r_avail: float,
    *,
    u_max: float,
    u_min: float = U_FLOOR,
    n_sigma: float = DEFAULT_N_SIGMA,
    wave_params: Mapping | None = None,
    params: Mapping | None = None,
    n_scan: int = 2001,
) -> float:
    """The reduced speed of a thruster fault: the fastest at which the sharpest turn is held with the sea's margin.

    The margin left of a steady turn at surge speed ``u`` is
    ``g(u) = tau_r_avail - margin_r - |turn_moment(u, kappa_max)|`` with
    ``margin_r = sea_load("yaw", wave_params).margin(n_sigma)``. The result
    is ``u_max`` when ``g(u_max) >= 0``; else the largest ``u`` in
    ``[u_min, u_max]`` with ``g(u) >= 0`` (a scan of ``n_scan`` points
    refined by a root search); else, when no speed holds the turn with
    that margin, the speed of ``[u_min, u_max]`` that leaves the largest
    margin: ``zero_moment_speed`` when it lies inside, otherwise the end
    with the smaller moment (the faster one on a tie).

    Parameters
    ----------
    kappa_max : float
        The path's sharpest curvature (1/m); its sign is ignored.
    tau_r_avail : float
        The yaw moment the thrusters can still give (N m), ``> 0``
        (``faults.remaining_yaw_moment``).
    u_max : float
        The cruise speed (m/s): the governor never speeds up.
    u_min : float
        The floor (m/s), ``0 < u_min <= u_max``.
    n_sigma : float
        Standard deviations of the sea's yaw load kept free.
    wave_params : Mapping, optional
        Wave-block parameters of the sea margin (``hs``...).
    params : Mapping, optional
        Vessel parameters (diagonal model (5)).
    n_scan : int
        Scan points, ``>= 2``.

    Returns
    -------
    float
        The surge speed (m/s).

    Raises
    ------
    ValueError
        A bad value (named).
    """
    kappa = abs(check_finite("kappa_max", kappa_max))
    avail = check_positive("tau_r_avail", tau_r_avail)
    u_max = check_positive("u_max", u_max)
    u_min = check_positive("u_min", u_min)
    if u_min > u_max:
        raise ValueError(f"fault_speed: u_min ({u_min}) must not exceed u_max ({u_max})")
    if int(n_scan) < 2:
        raise ValueError(f"fault_speed: n_scan must be >= 2, got {n_scan!r}")
    free = avail - sea_load("yaw", wave_params).margin(n_sigma)

    def g(u):
        m = np.abs(turn_moment(u, kappa, params))
        return np.where(np.isfinite(m), free - m, -np.inf)

    if float(g(u_max)) >= 0.0:
        return float(u_max)
    us = np.linspace(u_min, u_max, int(n_scan))
    ok = np.flatnonzero(g(us) >= 0.0)
    if ok.size:
        j = ok[-1]  # < n_scan - 1: g(u_max) < 0
        return float(brentq(lambda u: float(g(u)), us[j], us[j + 1], xtol=1e-12))
    candidates = [u_max, u_min]
    u0 = zero_moment_speed(params)
    if u_min <= u0 <= u_max and kappa > 0.0:
        candidates.insert(0, u0)
    margins = [float(g(u)) for u in candidates]
    return float(candidates[int(np.argmax(margins))])


# ----------------------------------------------------------------------------------------------
# the block
# ----------------------------------------------------------------------------------------------

DEFAULT_PARAMS = {
    # the supply vessel's zero-moment speed: with the 30 m tunnel thruster lost (3.3e6 N m left) no speed
    # holds a turn with the 2-sigma sea margin (3.36e6 N m), so fault_speed gives the largest margin's speed
    "gov_u_fault": zero_moment_speed(),  # reduced surge speed while a thruster fault acts (m/s)
    "gov_T": 10.0,  # time constant of each of the transition's two lags (s)
    "gov_tau_full": SUPPLY_TAU_R_MAX,  # the thrusters' full yaw moment: less than it is a fault (N m)
}


def _validate(p: dict) -> dict:
    for key in DEFAULT_PARAMS:
        p[key] = check_positive(key, p[key])
    return p


@compilable
def _target(u_ref_c, tau_r_avail, gov_u_fault, gov_tau_full):
    """The offset ``e*`` the transition goes to (m/s): ``min(u_fault - u_ref_c, 0)`` in a fault, else 0."""
    if tau_r_avail < gov_tau_full * (1.0 - 1e-9):
        return min(gov_u_fault - u_ref_c, 0.0)
    return 0.0


def speed_governor_update(t, x, u, gov_u_fault, gov_T, gov_tau_full):
    """Right-hand side of the transition ``(e', e_dot')``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[e, e_dot]``: the offset from the cruise reference (m/s) and its rate (m/s^2).
    u : array_like
        ``[u_ref_c, u_ref_dot_c, tau_r_avail]``.
    gov_u_fault, gov_T, gov_tau_full : float
        See ``DEFAULT_PARAMS``.

    Returns
    -------
    tuple of float
    """
    target = _target(u[0], u[2], gov_u_fault, gov_tau_full)
    return (x[1], (target - x[0]) / (gov_T * gov_T) - 2.0 * x[1] / gov_T)


def speed_governor_output(t, x, u, gov_u_fault, gov_tau_full):
    """The governed reference ``(u_ref, u_ref_dot, active)``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[e, e_dot]``.
    u : array_like
        ``[u_ref_c, u_ref_dot_c, tau_r_avail]``.
    gov_u_fault, gov_tau_full : float
        See ``DEFAULT_PARAMS``.

    Returns
    -------
    tuple of float
        ``u_ref_c + e``, ``u_ref_dot_c + e_dot`` and 1 while the governor
        slows the ship (a fault with ``u_ref_c > gov_u_fault``).
    """
    active = 1.0 if _target(u[0], u[2], gov_u_fault, gov_tau_full) < 0.0 else 0.0
    return (u[0] + x[0], u[1] + x[1], active)


_SPEC = BlockSpec(
    name="governor",
    states=("e", "e_dot"),
    inputs=("u_ref_c", "u_ref_dot_c", "tau_r_avail"),
    outputs=("u_ref", "u_ref_dot", "active"),
    defaults=DEFAULT_PARAMS,
    update=speed_governor_update,
    output=speed_governor_output,
    feedthrough={"u_ref": ("u_ref_c",), "u_ref_dot": ("u_ref_dot_c",), "active": ("u_ref_c", "tau_r_avail")},
    validate=_validate,
)


def speed_governor_block(params: dict | None = None, name: str = "governor") -> Block:
    """The speed governor between the cruise reference and the surge controller.

    States
    ------
    e : offset of the governed reference from the cruise one (m/s), 0 without a fault
    e_dot : its rate (m/s^2)

    Inputs
    ------
    u_ref_c : cruise surge-speed reference (m/s)
    u_ref_dot_c : its derivative (m/s^2)
    tau_r_avail : the yaw moment the thrusters can give now (N m), the thruster fault block's ``tau_r_max``

    Outputs
    -------
    u_ref : governed surge-speed reference (m/s), to the surge controller (48)
    u_ref_dot : its derivative (m/s^2)
    active : 1 while a fault slows the reference

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.
    name : str
        System name.

    Returns
    -------
    Block
    """
    return make_block(_SPEC, params, name)
