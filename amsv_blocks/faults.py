"""Faults: time-scheduled sensor and thruster failures, as input windows and one block.

Nothing in a block may change by itself, so every fault is a window of time
``[start, start + duration)`` written into the loop's inputs before the run
(``apply_faults``), read by the blocks that suffer it:

==================  ==========================================  ==========================
kind                what happens in the window                   magnitude keys (default)
==================  ==========================================  ==========================
``gnss_outage``     no fix (``gnss_out = 1``): the position       none
                    filter dead-reckons
``gnss_jump``       every fix is off by a step (multipath)       ``jump_m`` (10 m),
                                                                 ``jump_dir_deg`` (90: east)
``compass_freeze``  the compass repeats its last heading         none
                    (``compass_frz = 1``)
``gyro_bias_step``  the rate gyro's bias steps                   ``bias_degps`` (0.5 deg/s)
``thruster_lost``   one bow tunnel thruster gives nothing         ``arm_m`` (30 m: which one)
``thruster_stuck``  one tunnel thruster holds the thrust it had   ``arm_m`` (30 m)
``current_step``    a current starts to flow                     ``speed_mps`` (0.5 m/s),
                                                                 ``dir_deg`` (90: east)
==================  ==========================================  ==========================

Each window is also an output of the loop (``gnss_ok``, ``compass_frozen``,
``thruster_fault``...; ``fault_log`` gives the schedule as arrays), so a
run's record says when each fault acted.

The thrusters (``thruster_fault_block``)
--------------------------------------------
The supply vessel's yaw moment comes from two bow tunnel thrusters of
``TUNNEL_THRUST_N`` ``= 2.4 * 250^2 = 1.5e5 N`` each, at the arms
``TUNNEL_ARMS_M`` ``= (30, 22) m`` (``amsv_blocks.actuator``:
``SUPPLY_TAU_R_MAX = 1.5e5 * (30 + 22) = 7.8e6 N m``). The actuator gives
both the same thrust, ``F = tau_r / (30 + 22)``. With one lost the other
alone gives at most ``1.5e5 * 22 = 3.3e6 N m`` (the 30 m one lost) or
``1.5e5 * 30 = 4.5e6 N m`` (the 22 m one). The block sits between the
heading controller and the actuator and limits the command to what is
left; a stuck thruster adds the moment it held (``F_stuck * arm``, ``F_stuck``
tracked from the command with the thrusters' 1 s lag until it sticks) and
the other covers the rest within its own limit.

The current
-----------
With the supply vessel's linear damping a current of body-axis velocity
``(u_c, v_c)`` acts through the damping of the relative velocity, so it is
the body-axis force ``(d11 u_c, d22 v_c)`` on the ship (the added-mass term
of a turning frame, ``m (r x nu_c)``, is left out: 2 % of it at 0.0075 rad/s).
``amsv_blocks.current_fault`` adds that force to the sea's loads in the window.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np

from ._factory import Block, BlockSpec, make_block
from .actuator import SUPPLY_T_THRUSTER, saturate
from .utils import check_positive

__all__ = [
    "FAULT_KINDS",
    "TUNNEL_THRUST_N",
    "TUNNEL_ARMS_M",
    "Fault",
    "make_fault",
    "check_faults",
    "apply_faults",
    "fault_log",
    "remaining_yaw_moment",
    "fault_metrics",
    "needs",
    "DEFAULT_PARAMS",
    "thruster_fault_block",
    "thruster_fault_output",
    "thruster_fault_update",
]

#: Thrust of one bow tunnel thruster at 250 rpm, ``2.4 * 250^2`` (N) (``actuator``'s figures).
TUNNEL_THRUST_N = 2.4 * 250.0**2
#: Yaw arms of the two tunnel thrusters (m).
TUNNEL_ARMS_M = (30.0, 22.0)

#: Fault kind -> its magnitude keys and their defaults.
FAULT_KINDS = {
    "gnss_outage": {},
    "gnss_jump": {"jump_m": 10.0, "jump_dir_deg": 90.0},
    "compass_freeze": {},
    "gyro_bias_step": {"bias_degps": 0.5},
    "thruster_lost": {"arm_m": 30.0},
    "thruster_stuck": {"arm_m": 30.0},
    "current_step": {"speed_mps": 0.5, "dir_deg": 90.0},
}

#: Which loop parts a kind needs: the position filter, the sensor blocks, the thruster or current block.
_NEEDS = {
    "gnss_outage": "position_filter",
    "gnss_jump": "position_filter",
    "compass_freeze": "sensors",
    "gyro_bias_step": "sensors",
    "thruster_lost": "thruster",
    "thruster_stuck": "thruster",
    "current_step": "current",
}


@dataclasses.dataclass(frozen=True)
class Fault:
    """One fault: a kind, a window and its magnitudes.

    Parameters
    ----------
    kind : str
        One of ``FAULT_KINDS``.
    start : float
        Start (s).
    duration : float
        Length of the window (s), ``> 0``.
    values : tuple
        Sorted ``((key, value), ...)`` of the kind's magnitude keys (all of them).
    """

    kind: str
    start: float
    duration: float
    values: tuple = ()

    @property
    def end(self) -> float:
        """End of the window (s)."""
        return self.start + self.duration

    def __getitem__(self, key: str) -> float:
        return dict(self.values)[key]

    def as_dict(self) -> dict:
        """The fault as a scenario file's ``[[faults]]`` table.

        Returns
        -------
        dict
            ``{"kind": ..., "start": ..., "duration": ..., <magnitudes>}``.
        """
        return {"kind": self.kind, "start": self.start, "duration": self.duration, **dict(self.values)}


def make_fault(kind: str, start: float, duration: float, **values) -> Fault:
    """A checked ``Fault``, magnitudes defaulted from ``FAULT_KINDS``.

    Parameters
    ----------
    kind : str
        One of ``FAULT_KINDS``.
    start : float
        Start time (s), ``>= 0``.
    duration : float
        Length (s), ``> 0``.
    **values
        Magnitude keys of the kind.

    Returns
    -------
    Fault

    Raises
    ------
    ValueError
        An unknown kind or key, or a bad number (named).
    """
    if kind not in FAULT_KINDS:
        raise ValueError(f"fault kind must be one of {sorted(FAULT_KINDS)}, got {kind!r}")
    start = check_positive(f"{kind}.start", start, allow_zero=True)
    duration = check_positive(f"{kind}.duration", duration)
    known = FAULT_KINDS[kind]
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ValueError(f"fault {kind!r}: unknown key(s) {unknown}; its keys are {sorted(known)}")
    merged = {**known, **values}
    for key, value in merged.items():
        if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)):
            raise ValueError(f"fault {kind!r}: {key} must be a finite number, got {value!r}")
        merged[key] = float(value)
    if "arm_m" in merged and merged["arm_m"] not in TUNNEL_ARMS_M:
        raise ValueError(f"fault {kind!r}: arm_m must be one of the tunnel thrusters' arms {TUNNEL_ARMS_M}, "
                         f"got {merged['arm_m']!r}")
    if kind in ("gnss_jump", "current_step"):
        key = "jump_m" if kind == "gnss_jump" else "speed_mps"
        check_positive(f"{kind}.{key}", merged[key], allow_zero=True)
    return Fault(kind, start, duration, tuple(sorted(merged.items())))


def check_faults(faults) -> tuple:
    """Faults as a tuple of ``Fault`` (dicts are converted with ``make_fault``).

    At most one thruster fault and one current step at a time (the block
    holds one window each).

    Parameters
    ----------
    faults : sequence of Fault or Mapping
        ``{"kind": ..., "start": ..., "duration": ..., ...}`` or ``Fault``.

    Returns
    -------
    tuple of Fault

    Raises
    ------
    ValueError
        A bad entry (named), or two thruster faults / current steps.
    """
    out = []
    for f in faults or ():
        if isinstance(f, Fault):
            out.append(make_fault(f.kind, f.start, f.duration, **dict(f.values)))
        elif isinstance(f, Mapping):
            d = dict(f)
            if "kind" not in d:
                raise ValueError(f"a fault needs a kind, got {d!r}")
            for key in ("start", "duration"):
                if key not in d:
                    raise ValueError(f"fault {d['kind']!r}: needs {key} (s)")
            out.append(make_fault(d.pop("kind"), d.pop("start"), d.pop("duration"), **d))
        else:
            raise ValueError(f"a fault must be a Fault or a mapping, got {f!r}")
    for group in (("thruster_lost", "thruster_stuck"), ("current_step",)):
        if sum(f.kind in group for f in out) > 1:
            raise ValueError(f"at most one fault of {group} per run (one window each), got "
                             f"{[f.as_dict() for f in out if f.kind in group]}")
    return tuple(out)


def needs(faults) -> set:
    """The loop parts the faults need: ``{"position_filter", "sensors", "thruster", "current"}``.

    Parameters
    ----------
    faults : sequence of Fault

    Returns
    -------
    set of str
    """
    return {_NEEDS[f.kind] for f in check_faults(faults)}


def _window(T, f: Fault) -> np.ndarray:
    return (T >= f.start - 1e-9) & (T < f.end - 1e-9)


def apply_faults(faults, T, inputs: dict) -> dict:
    """The loop's inputs with the faults' windows written in.

    Parameters
    ----------
    faults : sequence of Fault or Mapping
        The faults.
    T : ndarray
        The simulation grid (s).
    inputs : dict
        Input name -> array over ``T`` (or scalar), as
        ``systems.start.input_signals`` gives it; the sensor inputs it needs
        must be there (``n_x``, ``n_y``, ``gnss_out`` for the GNSS faults,
        ``b_r``, ``compass_frz`` for the compass and gyro).

    Returns
    -------
    dict
        A new dict; the changed inputs are new arrays.

    Raises
    ------
    ValueError
        A fault whose inputs the loop lacks (named).
    """
    T = np.asarray(T, dtype=float)
    out = dict(inputs)

    def arr(name, kind):
        if name not in out:
            raise ValueError(f"fault {kind!r} needs the loop input {name!r}: "
                             f"build it with {_NEEDS[kind].replace('_', ' ')}")
        return np.array(np.broadcast_to(np.asarray(out[name], dtype=float), T.shape))

    for f in check_faults(faults):
        w = _window(T, f)
        if f.kind == "gnss_outage":
            a = arr("gnss_out", f.kind)
            a[w] = 1.0
            out["gnss_out"] = a
        elif f.kind == "gnss_jump":
            ang = math.radians(f["jump_dir_deg"])
            for name, comp in (("n_x", math.cos(ang)), ("n_y", math.sin(ang))):
                a = arr(name, f.kind)
                a[w] += f["jump_m"] * comp
                out[name] = a
        elif f.kind == "compass_freeze":
            a = arr("compass_frz", f.kind)
            a[w] = 1.0
            out["compass_frz"] = a
        elif f.kind == "gyro_bias_step":
            a = arr("b_r", f.kind)
            a[w] += math.radians(f["bias_degps"])
            out["b_r"] = a
        elif f.kind in ("thruster_lost", "thruster_stuck"):
            name = "thr_lost" if f.kind == "thruster_lost" else "thr_stuck"
            a = arr(name, f.kind)
            a[w] = 1.0
            out[name] = a
        elif f.kind == "current_step":
            for name in ("cur_on",):
                a = arr(name, f.kind)
                a[w] = 1.0
                out[name] = a
    return out


def fault_log(faults, T) -> dict:
    """Each fault's window as a 0/1 array over ``T``, keyed ``"<kind>"`` (``"<kind>#2"`` for a second).

    Parameters
    ----------
    faults : sequence of Fault or Mapping
    T : ndarray
        Time grid (s).

    Returns
    -------
    dict
    """
    T = np.asarray(T, dtype=float)
    log = {}
    for f in check_faults(faults):
        key = f.kind
        n = 2
        while key in log:
            key = f"{f.kind}#{n}"
            n += 1
        log[key] = _window(T, f).astype(float)
    return log


def remaining_yaw_moment(arm_lost: float = 30.0) -> float:
    """Largest yaw moment with the tunnel thruster at ``arm_lost`` gone (N m).

    Parameters
    ----------
    arm_lost : float
        Arm of the lost thruster, one of ``TUNNEL_ARMS_M``.

    Returns
    -------
    float
        ``TUNNEL_THRUST_N`` times the other arm: 3.3e6 N m (30 m lost), 4.5e6 N m (22 m lost).
    """
    if arm_lost not in TUNNEL_ARMS_M:
        raise ValueError(f"arm_lost must be one of {TUNNEL_ARMS_M}, got {arm_lost!r}")
    return TUNNEL_THRUST_N * sum(a for a in TUNNEL_ARMS_M if a != arm_lost)


# ----------------------------------------------------------------------------------------------
# the thruster fault block
# ----------------------------------------------------------------------------------------------

DEFAULT_PARAMS = {
    "thr_arm_m": 30.0,  # arm of the failing tunnel thruster (m), one of TUNNEL_ARMS_M
    "thr_other_arm_m": 22.0,  # arm of the other one (m)
    "thr_thrust_n": TUNNEL_THRUST_N,  # thrust of one tunnel thruster (N)
    "thr_T": SUPPLY_T_THRUSTER,  # lag of the tracked thrust a stuck thruster holds (s)
}


def _validate(p: dict) -> dict:
    for key in DEFAULT_PARAMS:
        p[key] = check_positive(key, p[key])
    return p


def thruster_fault_update(t, x, u, thr_arm_m, thr_other_arm_m, thr_thrust_n, thr_T):
    """The failing thruster's moment ``h``: tracks its share of the command, held while stuck.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[h]``: the failing thruster's yaw moment (N m).
    u : array_like
        ``[tau_r_c, thr_lost, thr_stuck]``.
    thr_arm_m, thr_other_arm_m, thr_thrust_n, thr_T : float
        See ``DEFAULT_PARAMS``.

    Returns
    -------
    tuple of float
    """
    if u[2] > 0.5:
        return (0.0,)
    share = thr_arm_m / (thr_arm_m + thr_other_arm_m)
    target = saturate(u[0] * share, thr_thrust_n * thr_arm_m)
    return ((target - x[0]) / thr_T,)


def thruster_fault_output(t, x, u, thr_arm_m, thr_other_arm_m, thr_thrust_n):
    """The yaw-moment command the remaining thrusters can give, and the fault flag.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[h]``.
    u : array_like
        ``[tau_r_c, thr_lost, thr_stuck]``.
    thr_arm_m, thr_other_arm_m, thr_thrust_n : float
        See ``DEFAULT_PARAMS``.

    Returns
    -------
    tuple of float
        ``(tau_r_c, fault, tau_r_max)``: the command passed on (unchanged
        without a fault), 1 while a fault acts, and the largest moment the
        thrusters can give now (both thrusters' ``thr_thrust_n * (thr_arm_m
        + thr_other_arm_m)`` without a fault: the actuator's limit).
    """
    other = thr_thrust_n * thr_other_arm_m
    if u[1] > 0.5:
        return (saturate(u[0], other), 1.0, other)
    if u[2] > 0.5:
        return (x[0] + saturate(u[0] - x[0], other), 1.0, abs(x[0]) + other)
    return (u[0], 0.0, thr_thrust_n * (thr_arm_m + thr_other_arm_m))


_THR_SPEC = BlockSpec(
    name="thruster_fault",
    states=("h",),
    inputs=("tau_r_c", "thr_lost", "thr_stuck"),
    outputs=("tau_r", "fault", "tau_r_max"),
    defaults=DEFAULT_PARAMS,
    update=thruster_fault_update,
    output=thruster_fault_output,
    feedthrough={"tau_r": ("tau_r_c", "thr_lost", "thr_stuck"), "fault": ("thr_lost", "thr_stuck"),
                 "tau_r_max": ("thr_lost", "thr_stuck")},
    validate=_validate,
)


def thruster_fault_block(params: dict | None = None, name: str = "thruster_fault") -> Block:
    """A lost or stuck tunnel thruster between the heading controller and the actuator.

    States
    ------
    h : the failing thruster's yaw moment (N m), tracked with ``thr_T``
        until it sticks; start it at its share of the initial moment

    Inputs
    ------
    tau_r_c : commanded yaw moment (N m)
    thr_lost : 1 while the thruster is lost
    thr_stuck : 1 while it is stuck

    Outputs
    -------
    tau_r : the command the thrusters can follow (N m), to the actuator
    fault : 1 while a fault acts (its log)
    tau_r_max : the yaw moment available now (N m)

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
    return make_block(_THR_SPEC, params, name)


def fault_metrics(t, y_e, fault: Fault, *, band_m: float, lost_m: float = 20.0, t_end: float | None = None,
                  tau_r=None, tau_r_max: float | None = None) -> dict:
    """How a run met one fault: survived or lost, the largest ``|y_e|`` during and after, recovery, wear.

    Parameters
    ----------
    t : array_like
        Time (s).
    y_e : array_like
        The true cross-track error (m).
    fault : Fault
        The fault.
    band_m : float
        The steady band (m): recovered once ``|y_e|`` stays inside it.
    lost_m : float
        The path is lost where ``|y_e|`` passes this after the fault starts (m).
    t_end : float, optional
        End of the evaluation (s); default the run's end.
    tau_r : array_like, optional
        Applied yaw moment (N m), for the wear figures.
    tau_r_max : float, optional
        The thrusters' full yaw moment (N m), their scale.

    Returns
    -------
    dict
        ``survived`` (bool), ``ye_max_during_m``, ``ye_max_after_m``,
        ``recovery_s`` (from the window's end; 0 if never outside the band,
        ``nan`` if it never settles), and with ``tau_r``:
        ``tau_r_rms_frac`` and ``tau_r_rate_frac_per_s`` (mean
        ``|dtau_r/dt|``) over the fault and after, as fractions of ``tau_r_max``.
    """
    t = np.asarray(t, dtype=float)
    a = np.abs(np.asarray(y_e, dtype=float))
    t_end = t[-1] if t_end is None else float(t_end)
    during = (t >= fault.start) & (t < fault.end)
    after = (t >= fault.end) & (t <= t_end)
    since = during | after
    out = {
        "survived": bool(a[since].max() < lost_m) if since.any() else True,
        "ye_max_during_m": float(a[during].max()) if during.any() else math.nan,
        "ye_max_after_m": float(a[after].max()) if after.any() else math.nan,
    }
    ta, aa = t[after], a[after]
    outside = np.flatnonzero(aa > band_m)
    if aa.size == 0:
        out["recovery_s"] = math.nan
    elif outside.size == 0:
        out["recovery_s"] = 0.0
    elif outside[-1] == aa.size - 1:
        out["recovery_s"] = math.nan
    else:
        out["recovery_s"] = float(ta[outside[-1] + 1] - fault.end)
    if tau_r is not None:
        tr = np.asarray(tau_r, dtype=float)[since]
        scale = float(tau_r_max) if tau_r_max else 1.0
        ts = t[since]
        out["tau_r_rms_frac"] = float(np.sqrt(np.mean(tr**2)) / scale)
        out["tau_r_rate_frac_per_s"] = float(np.mean(np.abs(np.diff(tr) / np.diff(ts))) / scale) if ts.size > 1 else math.nan
    return out
