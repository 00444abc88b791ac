"""The paper's path-following scenario (Section 6), documented in one place.

``Scenario`` is a frozen dataclass: every number of the test case is a
field with its unit, its source (the paper, EQUATIONS.md) or the reason it
was chosen where the paper is silent.

A scenario holds only its own choices (route, planner, ship, speed, sea,
seed, step, durations, metric windows, loop options) and one mapping
``Scenario.params`` of **block-parameter overrides**: the paper's values
that differ from the blocks' defaults (``Delta = 15``, ``omega_f = 1.0``).
Every other gain is the default of the block that owns it, read from that
block's ``DEFAULT_PARAMS`` (``Scenario.param_value``); there is no second
table of gains here. Change a gain with
``PAPER_SCENARIO.with_params(Delta=20.0)`` (``None`` restores the block
default) and a scenario choice with ``dataclasses.replace(PAPER_SCENARIO,
seed=2)``.

What the paper fixes
--------------------
* the five poses of 6.1, planned with Algorithm 1 (``plan_path``); the
  third pose's heading is -90 deg (the extracted text lost the minus sign);
* a ~30 m initial cross-track error;
* Pierson-Moskowitz waves with H_1/3 = 3.8 m;
* the gains of Section 6, all of them the blocks' defaults (lambda1 = 20, lambda2 = 400, rho1 = 0.9,
  rho2 = 0.45, k1 = 0.5, lambda3 = lambda5 = 10, lambda4 = lambda6 = 25,
  rho3 = rho4 = 0.9, a = 5, b = 0.5, p1 = 7, q1 = 9, k2 = 20, k3 = 0.2,
  k4 = 2.5) and the look-ahead "5 L" = 381 m.

What it leaves out, and the choices made here
---------------------------------------------
cruise speed ``u_cruise = 3.0 m/s``
    The supply-vessel model is a low-speed one, stated valid to about
    3 m/s; 3 m/s is its upper end and runs the ~7.5 km path in ~2500 s.
    With it, the plain LOS part of the baselines (look-ahead 381 m) has the
    small-angle dynamics ``y_e' = -U y_e / Delta`` (time constant 127 s),
    which would enter the 5 % band after ``ln(20) Delta / U = 380 s`` (the
    paper's ALOS: 381 s). The full ALOS loop settles much later (1388 s on
    a straight path, with a 16 % overshoot, close to the paper's 15.8 %):
    its adaptive estimate starts at 0 and swings slowly.
FT-LOS look-ahead ``Delta = 15`` (unit m^rho2, the law uses ``sig^rho2(y_e)``)
    (34) with the paper's 381 m cannot give its 45 s settling time: for small
    angles it gives ``y_e' = -U sig^rho2(y_e) / Delta``, which from 30 m needs
    ``(30^0.55 - 1.5^0.55) Delta / (0.55 U) = 3.17 Delta`` s to reach the 5 %
    band (1200 s for 381). ``sig^rho2`` compresses 30 m to 4.6 m^0.45, so a
    look-ahead of 381 asks for an approach angle of 0.7 deg. 15 is the round
    value near the 14 that the same estimate gives for the paper's 45 s; the
    tables' script shows the sensitivity to it (``analysis.tables``).
ALOS / ILOS look-ahead 381 m (``Delta_alos``, ``Delta_ilos``)
    The paper's "5 L", kept for the two linear laws (the plain LOS part
    then has the 380 s time scale above; the ALOS and ILOS loops settle
    more slowly, see ``docs/path_following.md``).
ALOS / ILOS gains ``gamma_alos``, ``sigma_ilos``
    The blocks' documented defaults (MSS ``ALOSpsi.m`` / ``ILOSpsi.m``
    ranges), unless overridden here (``None`` = block default).
heading command filter ``omega_f = 1.0 rad/s``, ``zeta_f`` (block default, 1)
    The paper differentiates ``psi_d`` analytically and has no filter; here a
    second-order filter gives the bounded ``psi_d'``, ``psi_d''`` (50) needs.
    Its bandwidth is the main knob on Table 2: along the whole path the FT
    loop's steady ``y_e`` max / RMS are 2.2 / 0.48 m at 0.5 rad/s (the
    block default), 0.51 / 0.11 m at 1 rad/s and 0.16 / 0.046 m at 2 rad/s,
    and the yaw moment grows with it (no actuator limits, as in the paper;
    ``docs/path_following.md``). 1 rad/s is the compromise: five times
    slower than the TSM surface (a = 5 1/s), twice the default's bandwidth.
heading filter rate feed-forward ``rate_feedforward = False``
    The filter can take the path tangent rate ``gamma_p'`` (the known part of
    the paper's analytic ``psi_d'``) as a feed-forward, which removes its
    lag on turns: FT loop y_e max / RMS 0.21 / 0.077 m instead of
    0.51 / 0.11 m at the same ``omega_f`` (same peak yaw moment after the
    initial turn). Off here, so
    the tables show the plain filter; ``--sensitivity`` reports both.
sensors ``navigation = False``, ``sensor_noise = False``
    Beyond the paper, off here: ``sensor_noise`` adds seeded compass and
    rate-gyro noise (``amsv_blocks.navigation.sensor_noise``, its default
    densities, drawn on the ``noise_dt_s`` grid from a stream of the
    scenario seed apart from the sea's) to the ``psi`` and ``r`` the
    guidance and controllers read; ``navigation`` (which implies the
    noise) passes them through the Kalman-Bucy filter first
    (``docs/navigation.md``). ``gyro_bias_degps = 0`` adds a constant
    rate-gyro bias to that noise.
thrusters ``actuator_limits = False``
    The paper has no thruster limits. The actuator block is in every loop;
    off, it is the identity. On, it holds the supply vessel's limits
    (9.01e5 N, 7.8e6 N m) and its 1 s thrust lag (``docs/actuators.md``);
    block keys in ``params`` (``tau_r_max``, ``T_r_act``...) override them.
heading loop ``heading = None``
    ``"paper"`` is the TSM law (49)-(50) with the paper's gains, ``"actuator"``
    the heading loop designed for the thrusters (``amsv_blocks.heading_lag``:
    a lag-aware PD at 0.1 rad/s that rides the waves, ``docs/actuators.md``);
    None picks ``"actuator"`` with ``actuator_limits`` and the paper's law
    without. With the thrusters' loop the paper's overrides
    (``PAPER_PARAMS``, when ``params`` are exactly those) become
    ``ACTUATOR_PARAMS``: the FT look-ahead 58.7 m^0.45 in place of 15,
    the approach angle at 30 m of a linear LOS at 381 m. Measured (3 km
    straight, 2.25 m/s, 5 m start, calm sea, 400 s): with 15 the FT loop
    limit-cycles at +-18 m with the yaw moment at the limit 24 % of the time
    (+-7 m and 2.2e7 N m with no limit at all: the law (34) is too stiff near
    the path for any heading loop behind a 1 s lag); with 58.7 it holds
    within 1.6 m after 200 s, never at the limit.
wave filtering ``wave_filter = False``, ``track_filter = False``
    Beyond the paper, off here: the heading wave filter (every reader of
    ``psi``, ``r`` reads its low-frequency estimate) and the cross-track
    wave filter (the guidance reads the low-frequency ``y_e``);
    ``docs/wave_filter.md``. ``wave_filter`` with ``navigation`` is refused
    (two observers of the same heading); with ``sensor_noise`` the wave
    filter reads the noisy compass.
``k5``, ``rho5``, ``rho6``
    ``None`` = the blocks' documented defaults (heading, surge).
initial state
    The ship starts at the path point ``s0_m`` (the first pose: the start of
    the first leg), offset ``y_e0_m = +30 m`` along the path normal (to the
    left, ``y_e > 0``), heading along the path tangent, surging at the cruise
    speed with no yaw rate and the steady sway of the mean drift load
    (``v0 = drift_mean_sway / d22 = 0.13 m/s``, a 2.5 deg sideslip at
    3 m/s: a ship that has been sailing in this sea). Observers start from
    the measured values (ESO ``z1 = y_e``, FGO ``uh = U cos(0) = u``,
    ``rh = r``), with zero sideslip estimate and zero disturbance integrals:
    the true sideslip is then the initial estimate error (the paper's
    Figure 6 starts "almost 2 deg" off).
sea
    The wave block's defaults (H_1/3 from here), one noise seed for the
    three loops; the unit white noise is drawn on its own grid
    ``noise_dt_s = 0.1 s`` and held, so that changing the integration step
    does not change the sea (``analysis.step_check``).
planner ``planner = "algorithm1"``, drift loads ``drift_scale = 1``
    Beyond the paper, for ``analysis.low_sideslip``: ``planner = "direct"``
    plans one spiral per pose pair (``plan_path(..., method="direct")``,
    gentler turns), and ``drift_scale`` multiplies the wave block's mean and
    slowly varying drift loads (the block does not tie them to ``hs``).
time step ``dt_s = 0.0125 s``
    RK4 over the whole loop state (``amsv_blocks.simulate``); the ESO pole
    pair (lambda1 = 20, U lambda2 = 1200 1/s^2) and the surge law's
    ``k2 = 20 1/s`` (local gain ``k2 |u_tilde|^(rho5 - 1)``, larger still
    near 0) are the fastest dynamics. 0.0125 s, the largest step at which
    every reported number, the wear metrics included, changes by under 5 %
    (5 points for shares) when the step halves
    (``analysis.studies.step_check``, ``docs/wear.md``): at 0.05 s the
    thrusters chatter at the step's scale (the FT loop's yaw moment reverses
    194 times a minute), at 0.025 s the FT surge force's wave-band share
    still moves 6.4 points at plant mass 5/6 m (0.4 at 0.0125 s).
metrics windows
    Settling band 5 % of the initial error (1.5 m), evaluated over the
    transient window ``[0, steady_start_s]``; steady-state max/RMS over
    ``[steady_start_s, t_final]``, ``steady_start_s = 600 s`` (after the
    slowest baseline has settled). The same windows for all loops.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
from collections.abc import Mapping

import numpy as np

__all__ = ["PAPER_POSES", "PAPER_PARAMS", "ACTUATOR_PARAMS", "HS_MAX_M", "route_hint", "Scenario", "PAPER_SCENARIO",
           "quick_scenario", "plan_scenario_path"]

#: The five poses of Section 6.1: ``(x m, y m, heading rad, curvature 1/m)``.
PAPER_POSES = (
    (0.0, 0.0, 0.0, 0.0),
    (1000.0, 1500.0, math.pi / 2, 0.0),
    (2500.0, 2500.0, 0.0, 0.0),
    (4000.0, 1500.0, -math.pi / 2, 0.0),
    (5000.0, 0.0, 0.0, 0.0),
)

#: The paper scenario's block-parameter overrides: its values that differ
#: from the blocks' defaults (see the module docstring for both choices).
PAPER_PARAMS = (("Delta", 15.0), ("omega_f", 1.0))

#: The scenario's overrides when its loops have the heading loop designed for
#: the thrusters (``heading = "actuator"``, the default with the limits on) and
#: ``Scenario.params`` is the paper's set: the finite-time look-ahead that
#: asks, at the 30 m offset, the approach angle of a linear LOS at the paper's
#: 381 m (``381 * 30^0.45 / 30 = 58.7`` m^0.45). The paper's 15 needs the
#: paper's 5 rad/s heading loop; behind the thrusters' lag no heading loop that
#: rides the waves follows it (``docs/actuators.md``).
ACTUATOR_PARAMS = (("Delta", 381.0 * 30.0**0.45 / 30.0), ("omega_f", 1.0))

#: Wave-block drift loads scaled by ``Scenario.drift_scale``.
_DRIFT_KEYS = tuple(f"drift_{kind}_{ax}" for kind in ("mean", "sigma") for ax in ("surge", "sway", "yaw"))

#: Block keys a scenario sets from its own fields (field, block key); they
#: may not also appear in ``params``.
_FIELD_KEYS = (("hs_m", "hs"), ("mass_scale", "mass_scale"), ("current_speed", "current_speed"),
               ("current_dir", "current_dir"))  # fmt: skip


@functools.lru_cache(maxsize=8)
def plan_scenario_path(poses: tuple, method: str = "algorithm1", kappa_max: float | None = None):
    """The path through ``poses`` planned with ``method`` (cached: planning is deterministic).

    Parameters
    ----------
    poses : tuple
        ``((x, y, heading, curvature), ...)`` in m, m, rad, 1/m.
    method : {"algorithm1", "direct"}
        ``plan_path`` method.
    kappa_max : float, optional
        Curvature bound of the planner (1/m); None or ``inf``: none.

    Returns
    -------
    ReferencePath

    Raises
    ------
    ValueError
        The poses cannot be joined within ``kappa_max`` (the planner names the leg).
    """
    from amsv_blocks.planning import plan_path

    if kappa_max is not None and math.isfinite(kappa_max):
        return plan_path(np.asarray(poses, dtype=float), method=method, kappa_max=kappa_max)

    return plan_path(np.asarray(poses, dtype=float), method=method)


def _frozen_params(params) -> tuple:
    """``params`` (mapping or pairs) as a sorted tuple of ``(key, value)``, ``None`` values dropped."""
    items = params.items() if isinstance(params, Mapping) else params
    out = {}
    for item in items:
        try:
            key, value = item
        except (TypeError, ValueError):
            raise ValueError(f"Scenario.params must be a mapping or (key, value) pairs, got {item!r}") from None
        if not isinstance(key, str):
            raise ValueError(f"Scenario.params: keys are block-parameter names (str), got {key!r}")
        if key in out:
            raise ValueError(f"Scenario.params: key {key!r} given twice")
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ValueError(f"Scenario.params[{key!r}] must be a real number or None, got {value!r}")
        out[key] = value
    return tuple(sorted(out.items()))


#: Largest significant wave height a scenario takes (m): the top of the WMO sea-state code
#: (sea state 9, "phenomenal", is H_1/3 over 14 m). The wave loads are linear in H_1/3 and the
#: supply vessel's model is a low-speed manoeuvring one; beyond this neither means anything.
HS_MAX_M = 14.0


def _check_meaning(sc) -> None:
    """Refuse the physically meaningless (each message says where its bound comes from)."""
    if sc.hs_m > HS_MAX_M:
        raise ValueError(f"Scenario.hs_m = {sc.hs_m!r} m is above {HS_MAX_M:g} m, the top of the WMO sea-state "
                         "code (sea state 9, phenomenal); the linear wave loads and the low-speed vessel "
                         "model are not valid there")
    if not sc.current_speed < sc.u_cruise:
        raise ValueError(f"Scenario.current_speed = {sc.current_speed!r} m/s is not below the ship's speed "
                         f"through the water u_cruise = {sc.u_cruise!r} m/s: against it the ship cannot make "
                         "way over ground, and the path cannot be followed")
    if isinstance(sc.seed, bool) or not isinstance(sc.seed, numbers.Integral) or sc.seed < 0:
        raise ValueError(f"Scenario.seed must be an integer >= 0, got {sc.seed!r}")
    try:
        rows = [tuple(p) for p in sc.poses]
    except TypeError:
        raise ValueError(f"Scenario.poses must be rows (x m, y m, heading rad[, curvature 1/m]), got {sc.poses!r}") from None
    if len(rows) < 2:
        raise ValueError(f"Scenario.poses needs at least two poses, got {len(rows)}")
    for i, row in enumerate(rows):
        if len(row) not in (3, 4) or not all(isinstance(v, numbers.Real) and not isinstance(v, bool)
                                             and math.isfinite(v) for v in row):
            raise ValueError(f"Scenario.poses[{i}] must be 3 or 4 finite numbers (x m, y m, heading rad"
                             f"[, curvature 1/m]), got {row!r}")
        if abs(row[2]) > 2.0 * math.pi:
            raise ValueError(f"Scenario.poses[{i}] heading {row[2]!r} is beyond one turn: headings are in "
                             f"radians here (did you mean math.radians({row[2]!r}) = {math.radians(row[2]):.4f}?)")


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A path-following case; see the module docstring for each choice.

    The dataclass is frozen and hashable: ``params``, the block-parameter
    overrides, is stored as a sorted tuple of ``(key, value)`` pairs (a
    mapping given to the constructor is converted; ``None`` values are
    dropped, meaning "the block's default"). Read it as a dict with
    ``dict(scenario.params)``; change it with ``with_params``. A
    ``params`` given to the constructor replaces the paper's overrides;
    ``with_params`` merges into them.

    Attributes
    ----------
    poses : tuple
        Route: ``((x m, y m, heading rad, curvature 1/m), ...)`` per target.
    planner : {"algorithm1", "direct"}
        ``plan_path`` method.
    vessel_model : str
        A model of ``systems.loops.VESSEL_MODELS`` (``"supply"``: the
        diagonal model (5); ``"supply-full"``: the full-matrix one).
    mass_scale : float
        Plant inertia factor (Table 3); the controllers keep the nominal model.
    actuator_limits : bool
        The supply vessel's thruster limits and lag in the loop's actuator
        block (``build_loop(..., actuator_limits=True)``).
    heading : {"paper", "actuator"} or None
        The heading controller (``build_loop(..., heading=...)``); None:
        ``"actuator"`` (designed for the thrusters) with ``actuator_limits``,
        the paper's (49)-(50) without.
    kappa_max : float or None
        Curvature bound of the route's planner (1/m). None: with
        ``actuator_limits``, the curvature the ship can hold at
        ``u_cruise`` in this sea (``route_kappa_max``); without, none.
        ``inf``: no bound.
    guidance : str
        The law ``run_scenario`` uses when none is named.
    s0_m, y_e0_m : float
        Start point on the path and the initial cross-track offset, left
        positive (m).
    u_cruise : float
        Surge-speed reference and initial surge speed (m/s).
    v0_mps : float or None
        Initial sway (m/s); None: the steady sway of the mean drift load.
    hs_m : float
        Significant wave height H_1/3 (m): the wave block's ``hs``.
    seed : int
        White-noise seed.
    noise_dt_s : float
        Sample time of the white noise (s), a whole multiple of ``dt_s``.
    current_speed, current_dir : float
        Constant current: speed (m/s) and the direction it flows towards (rad).
    drift_scale : float
        Factor on the wave block's drift loads (-).
    dt_s : float
        RK4 step (s).
    t_final_s : float or None
        Simulated time (s); None: to ``end_margin_m`` before the path end.
    end_margin_m : float
        Stop this far before the path end (m).
    ye_guard_m : float
        ``|y_e|`` beyond this stops a run as diverged (m).
    rate_feedforward, navigation, sensor_noise, wave_filter, track_filter : bool
        Loop options of ``build_loop``.
    gyro_bias_degps : float
        Constant rate-gyro bias in the sensor noise (deg/s).
    position : {"ideal", "gnss", "rtk"}
        Position sensing: the true position, or a GNSS receiver of that
        level (``amsv_blocks.gnss.LEVELS``; ``gnss_*`` keys in ``params``
        override its figures) through the position filter; not ``"ideal"``
        implies ``navigation``.
    faults : tuple
        Faults (``amsv_blocks.faults``): ``Fault``
        entries or mappings ``{"kind", "start", "duration", ...}``.
    settle_fraction : float
        Settling band as a fraction of ``|y_e(0)|`` (-).
    steady_start_s : float
        Start of the steady-state metric window (s).
    params : tuple
        Block-parameter overrides, sorted ``((key, value), ...)``.

    Raises
    ------
    ValueError
        A field out of range, or a ``params`` key that no block of the
        library has (the message lists the known keys) or that a scenario
        field sets (``hs``: use ``hs_m``; ``mass_scale``, ``current_speed``,
        ``current_dir``: the fields of those names).
    """

    # --- route (6.1) ------------------------------------------------------------
    poses: tuple = PAPER_POSES  # (x m, y m, heading rad, curvature 1/m) per target
    planner: str = "algorithm1"  # plan_path method: "algorithm1" (the paper's) or "direct"
    # --- ship ---------------------------------------------------------------------
    vessel_model: str = "supply"  # systems.loops.VESSEL_MODELS: "supply" (diagonal (5)), "supply-full"
    mass_scale: float = 1.0  # plant inertia factor (Table 3: 5/6, 1, 7/6); controllers keep the nominal model
    actuator_limits: bool = False  # supply-vessel thruster limits and lag in the actuator block
    heading: str | None = None  # heading controller: "paper", "actuator"; None: "actuator" with the limits on
    kappa_max: float | None = None  # route curvature bound (1/m); None: what the ship holds with the limits on; inf: none
    # --- guidance -------------------------------------------------------------------
    guidance: str = "ft-eso-los"  # the law run_scenario uses when none is named
    # --- initial state --------------------------------------------------------------
    s0_m: float = 0.0  # path parameter of the start point (m)
    y_e0_m: float = 30.0  # initial cross-track offset, left positive (m)
    u_cruise: float = 3.0  # cruise (surge) speed reference and initial surge speed (m/s)
    v0_mps: float | None = None  # initial sway (m/s); None: drift_mean_sway / d22
    # --- sea ------------------------------------------------------------------------
    hs_m: float = 3.8  # significant wave height H_1/3 (m), paper Section 6
    seed: int = 1  # white-noise seed (same sea for every loop)
    noise_dt_s: float = 0.1  # sample time of the white-noise inputs (s)
    current_speed: float = 0.0  # constant current (m/s); the paper's drift comes from waves
    current_dir: float = 0.0  # direction the current flows towards (rad)
    drift_scale: float = 1.0  # factor on the wave block's drift loads, mean and varying (-)
    # --- simulation -----------------------------------------------------------------
    dt_s: float = 0.0125  # RK4 step (s): the largest that passes the step check (docs/wear.md)
    t_final_s: float | None = None  # None: until end_margin_m before the path end at u_cruise
    end_margin_m: float = 250.0  # stop this far before the path end at u_cruise (m)
    ye_guard_m: float = 300.0  # |y_e| beyond this stops the run as diverged (m)
    # --- loop options (beyond the paper; see the module docstring) --------------------
    rate_feedforward: bool = False  # feed gamma_p' forward into the heading filter
    navigation: bool = False  # noisy compass and rate gyro through the navigation filter
    sensor_noise: bool = False  # noisy compass and rate gyro (fed raw unless navigation)
    wave_filter: bool = False  # heading wave filter: psi, r readers read its low-frequency estimate
    track_filter: bool = False  # cross-track wave filter: the guidance reads its low-frequency y_e
    gyro_bias_degps: float = 0.0  # constant rate-gyro bias in that noise (deg/s)
    position: str = "ideal"  # "ideal" (true position), "gnss", "rtk": receiver + position filter (amsv_blocks.gnss)
    faults: tuple = ()  # amsv_blocks.faults.Fault entries (time windows); mappings are converted
    # --- metrics --------------------------------------------------------------------
    settle_fraction: float = 0.05  # settling band, fraction of |y_e(0)| (-)
    steady_start_s: float = 600.0  # start of the steady-state window (s)
    # --- block-parameter overrides (None / absent: the block's default) ---------------
    params: tuple = PAPER_PARAMS  # sorted ((key, value), ...); a mapping is converted

    def __post_init__(self):
        object.__setattr__(self, "params", _frozen_params(self.params))
        self._check_sensing()
        for name in ("u_cruise", "dt_s", "noise_dt_s", "hs_m", "end_margin_m", "ye_guard_m",
                     "settle_fraction", "steady_start_s", "mass_scale"):  # fmt: skip
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"Scenario.{name} must be a positive number, got {value!r}")
        ratio = self.noise_dt_s / self.dt_s
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"Scenario.noise_dt_s ({self.noise_dt_s}) must be a whole multiple of dt_s ({self.dt_s})"
            )
        for name in ("gyro_bias_degps", "current_dir", "s0_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise ValueError(f"Scenario.{name} must be finite, got {value!r}")
        if not (isinstance(self.current_speed, (int, float)) and math.isfinite(self.current_speed)
                and self.current_speed >= 0):  # fmt: skip
            raise ValueError(f"Scenario.current_speed must be a finite number >= 0, got {self.current_speed!r}")
        if self.t_final_s is not None and not (math.isfinite(self.t_final_s) and self.t_final_s > 0):
            raise ValueError(f"Scenario.t_final_s must be positive, got {self.t_final_s!r}")
        if not math.isfinite(self.y_e0_m) or self.y_e0_m == 0.0:
            raise ValueError(f"Scenario.y_e0_m must be a finite non-zero offset, got {self.y_e0_m!r}")
        if self.planner not in ("algorithm1", "direct"):
            raise ValueError(f"Scenario.planner must be 'algorithm1' or 'direct', got {self.planner!r}")
        if not (isinstance(self.drift_scale, (int, float)) and math.isfinite(self.drift_scale) and self.drift_scale >= 0):
            raise ValueError(f"Scenario.drift_scale must be a finite number >= 0, got {self.drift_scale!r}")
        for name in ("actuator_limits", "rate_feedforward", "navigation", "sensor_noise", "wave_filter",
                     "track_filter"):  # fmt: skip
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"Scenario.{name} must be True or False, got {getattr(self, name)!r}")
        from amsv_blocks.guidance import guidance_laws

        from .loops import HEADING_OPTIONS, VESSEL_MODELS, library_param_keys

        if self.guidance not in guidance_laws():
            raise ValueError(f"Scenario.guidance must be one of {guidance_laws()} (a registered law), "
                             f"got {self.guidance!r}")
        if self.navigation and self.wave_filter:
            raise ValueError(
                "Scenario: navigation and wave_filter are both heading observers; choose one "
                "(the wave filter with sensor_noise=True reads the noisy compass)"
            )
        if self.kappa_max is not None and not (isinstance(self.kappa_max, (int, float)) and self.kappa_max > 0):
            raise ValueError(f"Scenario.kappa_max must be a positive curvature (1/m), inf or None, got {self.kappa_max!r}")
        if self.heading is not None and self.heading not in HEADING_OPTIONS:
            raise ValueError(f"Scenario.heading must be one of {HEADING_OPTIONS} or None, got {self.heading!r}")
        if self.vessel_model not in VESSEL_MODELS:
            raise ValueError(f"Scenario.vessel_model must be one of {tuple(VESSEL_MODELS)}, got {self.vessel_model!r}")
        keys = dict(self.params)
        for field, key in _FIELD_KEYS:
            if key in keys:
                raise ValueError(f"Scenario.params: {key!r} is set by the field Scenario.{field}, not by params")
        known = library_param_keys()
        unknown = sorted(set(keys) - set(known))
        if unknown:
            raise ValueError(
                f"Scenario.params: unknown block parameter(s) {unknown}; the blocks' keys are {sorted(known)}"
            )
        _check_meaning(self)

    def _check_sensing(self) -> None:
        """``position`` and ``faults`` (the faults converted to ``Fault`` entries)."""
        from amsv_blocks.faults import check_faults

        if self.position not in SENSING_LEVELS:
            raise ValueError(f"Scenario.position must be one of {SENSING_LEVELS}, got {self.position!r}")
        faults = check_faults(self.faults)
        object.__setattr__(self, "faults", faults)
        if self.wave_filter and self.sensing_options()["sensors"]:
            raise ValueError("Scenario: position sensing and sensor faults run with the navigation filter, "
                             "not the wave filter")

    def sensing_options(self) -> dict:
        """The sensor and fault options of ``build_loop`` this scenario needs.

        Returns
        -------
        dict
            ``navigation``, ``sensors``, ``position_filter``, ``faults`` (bools):
            the position filter for a GNSS level or a GNSS fault, the sensor
            blocks for it or a compass / gyro fault, the fault blocks for a
            thruster fault or a current step.
        """
        from amsv_blocks.faults import needs

        need = needs(self.faults)
        pf = self.position != "ideal" or "position_filter" in need
        sensors = pf or "sensors" in need
        return {"navigation": bool(self.navigation or sensors), "sensors": sensors, "position_filter": pf,
                "faults": bool(need & {"thruster", "current"})}

    # -- parameters ---------------------------------------------------------------
    def with_params(self, **overrides) -> Scenario:
        """A new scenario with block-parameter overrides changed.

        Parameters
        ----------
        **overrides
            ``key=value`` per block parameter; ``key=None`` removes an
            override (the block's default applies again).

        Returns
        -------
        Scenario

        Raises
        ------
        ValueError
            An unknown key or a non-numeric value (range checks happen when
            the loop is built, by the block that owns the key).
        """
        merged = dict(self.params)
        merged.update(overrides)
        return dataclasses.replace(self, params={k: v for k, v in merged.items() if v is not None})

    def param_value(self, key: str):
        """The value a block parameter has in this scenario: the override or the block default.

        Parameters
        ----------
        key : str
            A block-parameter key (``"Delta"``, ``"k4"``, ``"hs"``...).

        Returns
        -------
        float
            ``params[key]`` if given, the field value for the keys a field
            sets (``hs``...), else the default of the block that owns it.

        Raises
        ------
        ValueError
            No block of the library has ``key``.
        """
        from .loops import library_param_keys

        own = self.overrides()
        fields = {key_: getattr(self, field) for field, key_ in _FIELD_KEYS}
        known = library_param_keys()
        if key not in known:
            raise ValueError(f"no block has a parameter {key!r}; the blocks' keys are {sorted(known)}")
        if key in own:
            value = own[key]
        elif key in fields:
            return fields[key]
        else:
            value = known[key]
        return self.drift_scale * value if key in _DRIFT_KEYS else value

    def overrides(self) -> dict:
        """The block-parameter overrides the loops get: ``params``, or ``ACTUATOR_PARAMS``.

        With the thrusters' heading loop (``heading_option`` ``"actuator"``)
        a scenario whose ``params`` are exactly the paper's
        (``PAPER_PARAMS``) gets ``ACTUATOR_PARAMS`` instead; any
        other ``params`` are used as given.

        Returns
        -------
        dict
            ``key -> value``.
        """
        if self.params == PAPER_PARAMS and self.heading_option() == "actuator":
            return dict(ACTUATOR_PARAMS)
        return dict(self.params)

    def block_params(self, guidance: str | None = None) -> dict:
        """Block-parameter overrides of one loop, as ``build_loop`` takes them.

        The overrides of ``params`` that a block of that loop has (a key
        of another law's guidance block, e.g. ``Delta`` for ALOS, is left
        out), plus the keys set by fields: ``hs`` always, ``mass_scale``,
        ``current_speed``, ``current_dir`` when they differ from the plant's
        default, and the drift loads scaled by ``drift_scale`` when it is
        not 1.

        Parameters
        ----------
        guidance : str, optional
            The law (default ``guidance``).

        Returns
        -------
        dict
            ``key -> value``; each value is checked by its block's validator
            when the loop is built.

        Raises
        ------
        ValueError
            Unknown guidance law, or an override no loop of this scenario
            has (a coupling ``m23`` with the diagonal ``vessel_model``).
        """
        from amsv_blocks.guidance import guidance_laws

        from .loops import HEADING_OPTIONS, loop_param_keys

        guidance = self.guidance if guidance is None else guidance
        own = {"vessel": self.vessel_model, "wave_filter": self.wave_filter, "track_filter": self.track_filter,
               "heading": self.heading_option()}
        sensing = self.sensing_options()
        navigation = sensing.pop("navigation")
        keys = set().union(*loop_param_keys(guidance, navigation, **own, **sensing).values())
        # A key of no loop this scenario can build (e.g. m23 with the diagonal
        # vessel) would be dropped silently: refuse it instead.
        every = {"vessel": self.vessel_model, "wave_filter": True, "track_filter": True, "sensors": True,
                 "position_filter": True, "faults": True}
        reachable = set().union(*(set().union(*loop_param_keys(g, True, heading=h, **every).values())
                                  for g in guidance_laws() for h in HEADING_OPTIONS))  # fmt: skip
        stray = sorted(set(dict(self.params)) - reachable)
        if stray:
            raise ValueError(
                f"Scenario.params: {stray} belong to no block of this scenario's loops "
                f"(vessel_model {self.vessel_model!r}); their keys are {sorted(reachable)}"
            )
        params = {k: v for k, v in self.overrides().items() if k in keys}
        params["hs"] = self.hs_m
        for field, key in _FIELD_KEYS[1:]:
            value = getattr(self, field)
            if value != (1.0 if key == "mass_scale" else 0.0):
                params[key] = value
        if self.drift_scale != 1.0:
            for key in _DRIFT_KEYS:
                params[key] = self.param_value(key)
        return params

    # -- derived quantities ---------------------------------------------------------
    def route_kappa_max(self) -> float | None:
        """The planner's curvature bound: ``kappa_max``, or what the ship holds with the limits on.

        With ``actuator_limits`` and no ``kappa_max``:
        ``steady_turn.route_kappa_max(u_cruise, hs_m)``, the largest
        steady turn within the thrusters less the sea's 2-sigma margin and
        with at most 12 deg of sideslip (281 m at 2.25 m/s).

        Returns
        -------
        float or None
            1/m; None (or ``inf``): no bound.
        """
        if self.kappa_max is not None:
            return float(self.kappa_max)
        if not self.actuator_limits:
            return None
        from amsv_blocks.steady_turn import route_kappa_max

        return route_kappa_max(self.u_cruise, self.hs_m)

    def path(self):
        """The ``ReferencePath`` through ``poses``, planned with ``planner`` within ``route_kappa_max``.

        Returns
        -------
        ReferencePath

        Raises
        ------
        ValueError
            The poses cannot be joined within the bound; the message names
            the leg and, for the bound of the limits, the speed that would do.
        """
        poses = tuple(tuple(float(v) for v in p) for p in self.poses)
        kappa = self.route_kappa_max()
        try:
            return plan_scenario_path(poses, self.planner, kappa)
        except ValueError as exc:
            if kappa is None or self.kappa_max is not None:
                raise
            raise ValueError(f"Scenario: {exc}; {route_hint(poses, self.planner, self.u_cruise, self.hs_m)}") from None

    def initial_pose(self) -> tuple[float, float, float]:
        """``(x0, y0, psi0)``: ``y_e0_m`` to the left of the path point ``s0_m``.

        Returns
        -------
        tuple of float
            Position (m) and heading (rad, the path tangent).

        Raises
        ------
        ValueError
            ``s0_m`` outside the path.
        """
        path = self.path()
        if not 0.0 <= self.s0_m < path.length:
            raise ValueError(f"Scenario.s0_m ({self.s0_m}) must lie in [0, path length {path.length:.1f})")
        xp, yp, theta, _kappa = (float(np.asarray(a).ravel()[0]) for a in path.evaluate(np.array([self.s0_m])))
        # y_e = -(x - x_p) sin(theta) + (y - y_p) cos(theta): the left normal.
        return xp - self.y_e0_m * math.sin(theta), yp + self.y_e0_m * math.cos(theta), theta

    def initial_sway(self) -> float:
        """Initial sway ``v0``: given, or the steady sway of the mean sway drift load.

        Returns
        -------
        float
            ``v0_mps``, or ``drift_mean_sway / d22`` with this scenario's
            values of both (m/s).
        """
        if self.v0_mps is not None:
            return float(self.v0_mps)
        return self.param_value("drift_mean_sway") / self.param_value("d22")

    def heading_option(self) -> str:
        """The heading controller of this scenario's loops: ``heading``, or by the thrusters.

        Returns
        -------
        str
            ``"paper"`` or ``"actuator"`` (``systems.loops.heading_option``).
        """
        from .loops import heading_option

        return heading_option(self.heading, bool(self.actuator_limits))

    def loop_options(self) -> dict:
        """Keyword options of ``build_loop`` (beyond block parameters).

        Returns
        -------
        dict
            ``rate_feedforward``, ``vessel``, ``actuator_limits``,
            ``heading``, ``wave_filter``, ``track_filter`` and, with sensors,
            ``navigation`` and ``sensor_noise``.
        """
        opts = {
            "rate_feedforward": bool(self.rate_feedforward),
            "vessel": self.vessel_model,
            "actuator_limits": bool(self.actuator_limits),
            "heading": self.heading_option(),
            "wave_filter": bool(self.wave_filter),
            "track_filter": bool(self.track_filter),
        }
        if self.navigation or self.sensor_noise:
            opts.update(navigation=bool(self.navigation), sensor_noise=True)
        sensing = self.sensing_options()
        if sensing["navigation"]:
            opts.update(sensing, sensor_noise=True)
        elif sensing["faults"]:
            opts["faults"] = True
        return opts

    def t_final(self) -> float:
        """Simulated time: given, or the time to run to ``end_margin_m`` before the end.

        Returns
        -------
        float
            Seconds.

        Raises
        ------
        ValueError
            The path is shorter than ``s0_m + end_margin_m``.
        """
        if self.t_final_s is not None:
            return float(self.t_final_s)
        run = self.path().length - self.s0_m - self.end_margin_m
        if run <= 0:
            raise ValueError("Scenario: the path is shorter than s0_m + end_margin_m")
        return math.floor(run / self.u_cruise)


#: Position sensing levels of ``Scenario.position``.
SENSING_LEVELS = ("ideal", "gnss", "rtk")
def route_hint(poses: tuple, planner: str, u_cruise: float, hs: float) -> str:
    """What would let a route be planned within the ship's turns: a lower speed, or a ``kappa_max``.

    The largest speed (in 0.01 m/s steps, down to 0.5 m/s) at which
    ``steady_turn.route_kappa_max`` joins the poses.

    Parameters
    ----------
    poses : tuple
        The route's poses.
    planner : str
        ``plan_path`` method.
    u_cruise, hs : float
        The run's speed (m/s) and significant wave height (m).

    Returns
    -------
    str
        A sentence for an error message.
    """
    from amsv_blocks.steady_turn import route_kappa_max

    def plans(U):
        try:
            plan_scenario_path(poses, planner, route_kappa_max(U, hs))
        except ValueError:
            return False
        return True

    bound = route_kappa_max(u_cruise, hs)
    lo, hi = 0.5, float(u_cruise)
    if not plans(lo):
        return (f"the ship holds turns of radius >= {1 / bound:.0f} m at {u_cruise:g} m/s (thrusters, sea margin "
                f"at H1/3 = {hs:g} m, 12 deg sideslip), and not even 0.5 m/s joins these poses: move them apart, "
                f"or set kappa_max")
    while hi - lo > 0.01:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if plans(mid) else (lo, mid)
    return (f"the ship holds turns of radius >= {1 / bound:.0f} m at {u_cruise:g} m/s (thrusters, sea margin at "
            f"H1/3 = {hs:g} m, 12 deg sideslip); a speed of {math.floor(lo * 100) / 100:.2f} m/s "
            f"(radius >= {1 / route_kappa_max(lo, hs):.0f} m) would join them, or set kappa_max")


#: The paper's scenario with this project's documented choices.
PAPER_SCENARIO = Scenario()


def quick_scenario(t_final_s: float = 300.0, **changes) -> Scenario:
    """A shortened scenario (the first ``t_final_s`` seconds) for CI and tests.

    The steady-state window starts at half the run so every metric exists.

    Parameters
    ----------
    t_final_s : float
        Simulated time (s).
    **changes
        Other fields of ``Scenario``.

    Returns
    -------
    Scenario
    """
    changes.setdefault("steady_start_s", 0.5 * t_final_s)
    return dataclasses.replace(PAPER_SCENARIO, t_final_s=t_final_s, **changes)
