"""Thruster actuators: saturation, first-order lag and rate limit of ``tau_u``, ``tau_r``.

The controllers (48) and (50) compute a *commanded* surge force ``tau_u_c``
and yaw moment ``tau_r_c``; the ship receives what its thrusters can give,
the *applied* ``tau_u``, ``tau_r``. Per channel ``i``::

    static (T_i = 0):   tau_i = sat(tau_i_c, tau_i_max)
    lagged (T_i > 0):   tau_i' = sat((sat(tau_i_c, tau_i_max) - tau_i) / T_i, rate_i_max)

with ``sat(x, L) = min(max(x, -L), L)``. The lagged form is a first-order
thruster lag with an optional rate limit (slew of the thrust), its state is
the applied force, and a step in the command gives ``1 - exp(-t / T_i)``.

Limits of Fossen's supply vessel (Python Vehicle Simulator, ``vehicles/supply.py``,
after Fossen 2021, *Handbook of Marine Craft Hydrodynamics and Motion Control*,
2nd ed., Ch. 11.2): two bow tunnel thrusters (thrust coefficient 2.4 N/rpm^2,
250 rpm, yaw arms 30 m and 22 m) and two main propellers (17.6 N/rpm^2,
160 rpm), thrust ``K n |n|``:

* ``SUPPLY_TAU_U_MAX`` ``= 2 * 17.6 * 160^2 = 9.01e5 N`` of surge thrust;
* ``SUPPLY_TAU_R_MAX`` ``= 2.4 * 250^2 * (30 + 22) = 7.8e6 N m`` of yaw
  moment from the tunnel thrusters alone. The main propellers could add a
  differential yaw moment (arms +-L/2) only by giving up surge thrust, so yaw
  is left to the tunnel thrusters (a conservative allocation). The tunnel
  thrusters' sway force (up to 3.0e5 N) is not modelled: the paper's model
  (5) is underactuated in sway.
* ``SUPPLY_T_THRUSTER`` ``= 1.0 s``: the same source's propeller-revolution
  time constant ``T_n`` (``n' = (n_c - n) / T_n``). For small changes about
  a running thruster, thrust ``K n |n|`` follows ``n`` with the same time
  constant, so a first-order thrust lag of 1 s is its linearisation; from
  standstill the thrust rises more slowly (``(1 - exp(-t/T_n))^2``), which
  this lag does not model. The source has no rate limit; the rate keys are
  there for studies (e.g. a thruster slew of ``tau_max / T`` per second).

Two specs, not one spec with an unused state. With every lag 0 the block is
static (``SPEC``, no states, direct feedthrough) and with the limits at
``inf`` it returns its input unchanged, bit for bit, so a loop with the
actuator reproduces the loop without it exactly, with the same state vector
(same ``X0`` layout, same linearisation, no spurious zero eigenvalue). With a
lag (``SPEC_LAG``) the applied forces are states and have no
feedthrough (the lag breaks the algebraic path controller -> plant); only
the saturated command ``tau_r_sat``, which the baselines' anti-windup
reads, passes straight through.
``actuator_block`` chooses the spec from the parameters; a parameter set
that needs the other spec raises ``ValueError`` naming the key (rebuild the
block instead).

Anti-windup helpers for the integrators of the loop (``aw_clamp_gate``,
``aw_back_calculation``) are documented in ``docs/actuators.md``.
"""

from __future__ import annotations

import math

from ._factory import Block, BlockSpec, compilable, make_block
from .utils import check_limit, check_positive

__all__ = [
    "SUPPLY_TAU_U_MAX",
    "SUPPLY_TAU_R_MAX",
    "SUPPLY_T_THRUSTER",
    "SUPPLY_LIMITS",
    "DEFAULT_PARAMS",
    "SPEC",
    "SPEC_LAG",
    "actuator_block",
    "actuator_output",
    "actuator_lag_update",
    "actuator_lag_output",
    "saturate",
    "aw_clamp_gate",
    "aw_back_calculation",
    "is_lagged",
    "validate_params",
    "validate_lag_params",
]

#: Surge thrust of the two main propellers at 160 rpm, ``2 * 17.6 * 160^2`` (N).
SUPPLY_TAU_U_MAX = 2 * 17.6 * 160.0**2
#: Yaw moment of the two bow tunnel thrusters at 250 rpm, ``2.4 * 250^2 * (30 + 22)`` (N m).
SUPPLY_TAU_R_MAX = 2.4 * 250.0**2 * (30.0 + 22.0)
#: Propeller-revolution time constant ``T_n`` of ``supply.py`` (s).
SUPPLY_T_THRUSTER = 1.0

#: The supply vessel's limits as actuator parameters (limits on, lag off).
SUPPLY_LIMITS = {"tau_u_max": SUPPLY_TAU_U_MAX, "tau_r_max": SUPPLY_TAU_R_MAX}

DEFAULT_PARAMS = {
    "tau_u_max": math.inf,  # surge force limit, inf = off (N); supply vessel: SUPPLY_TAU_U_MAX
    "tau_r_max": math.inf,  # yaw moment limit, inf = off (N m); supply vessel: SUPPLY_TAU_R_MAX
    "T_u_act": 0.0,  # surge thrust lag time constant, 0 = no lag (s); supply vessel: SUPPLY_T_THRUSTER
    "T_r_act": 0.0,  # yaw moment lag time constant, 0 = no lag (s); supply vessel: SUPPLY_T_THRUSTER
    "rate_u_max": math.inf,  # surge thrust rate limit, inf = off (N/s); needs T_u_act > 0
    "rate_r_max": math.inf,  # yaw moment rate limit, inf = off (N m/s); needs T_r_act > 0
}

_LAG_KEYS = ("T_u_act", "T_r_act")
_RATE_KEYS = ("rate_u_max", "rate_r_max")


def _check_common(p: dict) -> dict:
    p["tau_u_max"] = check_limit("tau_u_max", p["tau_u_max"])
    p["tau_r_max"] = check_limit("tau_r_max", p["tau_r_max"])
    for key in _LAG_KEYS:
        p[key] = check_positive(key, p[key], allow_zero=True)
    for key in _RATE_KEYS:
        p[key] = check_limit(key, p[key])
    return p


def is_lagged(params: dict | None = None) -> bool:
    """Does this parameter set need the lagged actuator (states)?

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    bool
        True when a lag time constant is positive or a rate limit is finite.

    Raises
    ------
    ValueError
        A bad value (negative time constant, non-positive limit), naming it.
    """
    p = _check_common({**DEFAULT_PARAMS, **(params or {})})
    return any(p[k] > 0.0 for k in _LAG_KEYS) or any(math.isfinite(p[k]) for k in _RATE_KEYS)


def validate_params(p: dict) -> dict:
    """Check the static actuator's parameters; raise ``ValueError`` naming a bad one.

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
        A non-positive limit, or a lag / rate limit set on the static block
        (it has no states: rebuild with ``actuator_block``).
    """
    p = _check_common(p)
    for key in _LAG_KEYS:
        if p[key] != 0.0:
            raise ValueError(
                f"actuator: parameter {key!r} = {p[key]!r} needs the lagged actuator; "
                f"rebuild it with actuator_block(params={{{key!r}: ...}})"
            )
    for key in _RATE_KEYS:
        if math.isfinite(p[key]):
            raise ValueError(
                f"actuator: parameter {key!r} = {p[key]!r} needs the lagged actuator "
                f"(a rate limit needs a lag T_u_act, T_r_act > 0)"
            )
    return p


def validate_lag_params(p: dict) -> dict:
    """Check the lagged actuator's parameters; raise ``ValueError`` naming a bad one.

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
        A non-positive limit or a time constant that is not positive (both
        channels need a lag once the block has states; a pure rate limiter
        without a lag would switch at the step's scale).
    """
    p = _check_common(p)
    for key in _LAG_KEYS:
        if not p[key] > 0.0:
            raise ValueError(
                f"actuator: parameter {key!r} must be > 0 in the lagged actuator, got {p[key]!r} "
                f"(a rate limit needs a lag; e.g. SUPPLY_T_THRUSTER = {SUPPLY_T_THRUSTER} s)"
            )
    return p


@compilable
def saturate(x, lim):
    """Symmetric saturation ``min(max(x, -lim), lim)``; exactly ``x`` when ``|x| <= lim``.

    Parameters
    ----------
    x : float
        Value.
    lim : float
        Positive bound (``inf`` = none).

    Returns
    -------
    float
    """
    if x > lim:
        return lim
    if x < -lim:
        return -lim
    return x


@compilable
def actuator_output(t, x, u, tau_u_max, tau_r_max):
    """Static actuator: ``(sat(tau_u_c), sat(tau_r_c), sat(tau_r_c))``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        No states.
    u : array_like
        ``[tau_u_c, tau_r_c]`` (N, N m).
    tau_u_max, tau_r_max : float
        Limits (N, N m), ``inf`` = off.

    Returns
    -------
    tuple of float
        ``(tau_u, tau_r, tau_r_sat)``: without a lag the applied moment is
        the saturated command.
    """
    tau_r = saturate(u[1], tau_r_max)
    return (saturate(u[0], tau_u_max), tau_r, tau_r)


@compilable
def actuator_lag_update(t, x, u, tau_u_max, tau_r_max, T_u_act, T_r_act, rate_u_max, rate_r_max):
    """Lagged actuator: ``tau' = sat((sat(tau_c) - tau) / T, rate_max)`` per channel.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[tau_u, tau_r]``: applied force and moment (N, N m).
    u : array_like
        ``[tau_u_c, tau_r_c]`` (N, N m).
    tau_u_max, tau_r_max : float
        Limits (N, N m), ``inf`` = off.
    T_u_act, T_r_act : float
        Lag time constants (s), ``> 0``.
    rate_u_max, rate_r_max : float
        Rate limits (N/s, N m/s), ``inf`` = off.

    Returns
    -------
    tuple of float
        ``(tau_u', tau_r')``.
    """
    du = (saturate(u[0], tau_u_max) - x[0]) / T_u_act
    dr = (saturate(u[1], tau_r_max) - x[1]) / T_r_act
    return (saturate(du, rate_u_max), saturate(dr, rate_r_max))


@compilable
def actuator_lag_output(t, x, u, tau_u_max, tau_r_max):
    """Lagged actuator outputs: the states, saturated (a guard; the lag keeps them inside), and the saturated command.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[tau_u, tau_r]``.
    u : array_like
        ``[tau_u_c, tau_r_c]``: only ``tau_r_sat`` reads it.
    tau_u_max, tau_r_max : float
        Limits (N, N m).

    Returns
    -------
    tuple of float
        ``(tau_u, tau_r, tau_r_sat)``; ``tau_r_sat = sat(tau_r_c)`` is what
        the lag is heading for, so ``tau_r_c - tau_r_sat`` is the excess of
        the saturation alone, not the lag's tracking error (the
        anti-windup of ALOS and ILOS reads it).
    """
    return (saturate(x[0], tau_u_max), saturate(x[1], tau_r_max), saturate(u[1], tau_r_max))


@compilable
def aw_clamp_gate(excess, drive):
    """Conditional-integration (clamping) anti-windup gate, 0 or 1.

    An integrator ``xi' = g(...)`` of the loop is run as ``xi' = gate * g``:
    it stops (gate 0) while the actuator saturates, ``excess = tau_c - tau``
    not 0, *and* integrating would push the command further into the limit,
    ``drive = sign(d tau_c / d xi) * g`` of the same sign as ``excess``.
    Otherwise (unsaturated, or integrating back out) the gate is 1, so with
    the limits off the integrator is exactly the original one.

    Parameters
    ----------
    excess : float
        Commanded minus applied force (N or N m); 0 when not saturated.
    drive : float
        The integrator's rate times the sign of the command's sensitivity
        to it (e.g. ``-y_int'`` for ILOS, ``-beta_hat'`` for ALOS: a larger
        state lowers ``psi_los`` and with it ``tau_r``).

    Returns
    -------
    float
        0.0 or 1.0.
    """
    if excess * drive > 0.0:
        return 0.0
    return 1.0


@compilable
def aw_back_calculation(rate, excess, k_aw):
    """Back-calculation (tracking) anti-windup: ``xi' = rate - k_aw * excess``.

    With ``k_aw = 1 / (T_t * d tau_c / d xi)`` the integrator is pulled back
    until the command meets the limit, with tracking time ``T_t``
    (Astrom & Hagglund's rule: ``T_t`` between the loop's derivative and
    integral times). 0 excess (no saturation) leaves ``rate`` unchanged.

    Parameters
    ----------
    rate : float
        The integrator's own rate.
    excess : float
        Commanded minus applied force (N or N m).
    k_aw : float
        Tracking gain (state units per force unit per second), sign included.

    Returns
    -------
    float
    """
    return rate - k_aw * excess


SPEC = BlockSpec(
    name="actuator",
    states=(),
    inputs=("tau_u_c", "tau_r_c"),
    outputs=("tau_u", "tau_r", "tau_r_sat"),
    defaults=DEFAULT_PARAMS,
    output=actuator_output,
    feedthrough={"tau_u": ("tau_u_c",), "tau_r": ("tau_r_c",), "tau_r_sat": ("tau_r_c",)},
    validate=validate_params,
)

SPEC_LAG = BlockSpec(
    name="actuator",
    states=("tau_u", "tau_r"),
    inputs=("tau_u_c", "tau_r_c"),
    outputs=("tau_u", "tau_r", "tau_r_sat"),
    defaults=DEFAULT_PARAMS,
    output=actuator_lag_output,
    update=actuator_lag_update,
    feedthrough={"tau_r_sat": ("tau_r_c",)},
    validate=validate_lag_params,
)


def actuator_block(params: dict | None = None, name: str = "actuator") -> Block:
    """Thruster actuator (saturation, lag, rate limit) as a ``control.NonlinearIOSystem``.

    Static (``SPEC``) when both lags are 0 and no rate limit is set,
    lagged (``SPEC_LAG``) otherwise. With the defaults (limits ``inf``,
    lags 0) it is the identity, exactly.

    States
    ------
    tau_u : applied surge force (N), lagged actuator only
    tau_r : applied yaw moment (N m), lagged actuator only

    Inputs
    ------
    tau_u_c : commanded surge force (N), from the surge controller (48)
    tau_r_c : commanded yaw moment (N m), from the heading controller (50)

    Outputs
    -------
    tau_u : applied surge force (N): to the vessel and the FGO
    tau_r : applied yaw moment (N m): to the vessel and the FGO
    tau_r_sat : saturated command ``sat(tau_r_c)`` (N m): to the baselines'
        anti-windup (equal to ``tau_r`` without a lag)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``: ``tau_u_max``, ``tau_r_max``
        (``inf`` = off; ``SUPPLY_LIMITS`` for the supply vessel),
        ``T_u_act``, ``T_r_act`` (0 = no lag; ``SUPPLY_T_THRUSTER``),
        ``rate_u_max``, ``rate_r_max`` (``inf`` = off).
    name : str
        System name.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        A non-positive limit, a negative time constant, a lag on one channel
        only, a rate limit without a lag, or an unknown key; the message
        names the parameter.
    """
    spec = SPEC_LAG if is_lagged(params) else SPEC
    return make_block(spec, params, name)
