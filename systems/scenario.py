"""The paper's path-following scenario (Section 6), documented in one place.

``Scenario`` is a frozen dataclass made from the one field table
``amsv_blocks.systems.scenario_fields.SCENARIO_FIELDS`` (name, file key,
unit, range, default, meaning of every field; the scenario file's schema,
reader, writer and docs table are made from it too). This docstring gives
the source of each number (the paper, EQUATIONS.md) or the reason it was
chosen where the paper is silent.

A scenario holds only its own choices (route, planner, ship, speed, sea,
seed, step, durations, metric windows, loop options) and one mapping
``Scenario.params`` of **block-parameter overrides**, empty by default:
every gain is the default of the block that owns it, read from that block's
``DEFAULT_PARAMS`` (``Scenario.param_value``), and the blocks' defaults are
the values documented here (``Delta = 15``, ``omega_f = 1``), so
``build_loop(law, path)`` builds the loop ``run_scenario`` runs. There is
no second table of gains here; the paper's literal Section 6 set is
``amsv_blocks.parameter_sets.PAPER_SECTION6``
(``PAPER_SCENARIO.with_params(**PAPER_SECTION6)``). Change a gain with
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
  k4 = 2.5), and the look-ahead "5 L" = 381 m, which is not (below; the
  whole set is ``PAPER_SECTION6``).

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
FT-LOS look-ahead ``Delta = 15`` (unit m^rho2, the law uses ``sig^rho2(y_e)``; the LOS block's default)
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
heading command filter ``omega_f = 1.0 rad/s``, ``zeta_f = 1`` (the filter block's defaults)
    The paper differentiates ``psi_d`` analytically and has no filter; here a
    second-order filter gives the bounded ``psi_d'``, ``psi_d''`` (50) needs.
    Its bandwidth is the main knob on Table 2: along the whole path the FT
    loop's steady ``y_e`` max / RMS are 2.2 / 0.48 m at 0.5 rad/s,
    0.51 / 0.11 m at 1 rad/s and 0.16 / 0.046 m at 2 rad/s,
    and the yaw moment grows with it (no actuator limits, as in the paper;
    ``docs/path_following.md``). 1 rad/s is the compromise: five times
    slower than the TSM surface (a = 5 1/s), twice the bandwidth of 0.5.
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
    without. With the thrusters' loop the FT look-ahead is
    ``amsv_blocks.parameter_sets.ACTUATOR_PARAMS`` (``build_loop`` puts it
    under the ``params`` given, so a ``Delta`` given wins): 58.7 m^0.45 in
    place of 15, the approach angle at 30 m of a linear LOS at 381 m. Measured (3 km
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

from amsv_blocks.parameter_sets import limits_params

from .scenario_fields import FIELDS_BY_NAME, SCENARIO_FIELDS, scenario_dataclass

__all__ = ["route_hint", "Scenario", "PAPER_SCENARIO", "quick_scenario", "plan_scenario_path"]

#: Wave-block drift loads scaled by ``Scenario.drift_scale``.
_DRIFT_KEYS = tuple(f"drift_{kind}_{ax}" for kind in ("mean", "sigma") for ax in ("surge", "sway", "yaw"))

#: Block keys a scenario sets from its own fields (field, block key); they
#: may not also appear in ``params``.
_FIELD_KEYS = tuple((f.name, f.block_key) for f in SCENARIO_FIELDS if f.block_key)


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


def _check_meaning(sc) -> None:
    """Refuse the physically meaningless across fields (each message says where its bound comes from)."""
    if not sc.current_speed < sc.u_cruise:
        raise ValueError(f"Scenario.current_speed = {sc.current_speed!r} m/s is not below the ship's speed "
                         f"through the water u_cruise = {sc.u_cruise!r} m/s: against it the ship cannot make "
                         "way over ground, and the path cannot be followed")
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


@scenario_dataclass
class Scenario:
    """A path-following case; see the module docstring for each choice.

    The fields, their defaults and ranges are ``SCENARIO_FIELDS``
    (``amsv_blocks.systems.scenario_fields``). The dataclass is frozen and
    hashable: ``params``, the block-parameter overrides, is stored as a
    sorted tuple of ``(key, value)`` pairs (a mapping given to the
    constructor is converted; ``None`` values are dropped, meaning "the
    block's default"). Read it as a dict with ``dict(scenario.params)``;
    change it with ``with_params``, which merges into it.

    {attributes}

    Raises
    ------
    ValueError
        A field out of range, or a ``params`` key that no block of the
        library has (the message lists the known keys) or that a scenario
        field sets (``hs``: use ``hs_m``; ``mass_scale``, ``current_speed``,
        ``current_dir``: the fields of those names).
    """

    def __post_init__(self):
        object.__setattr__(self, "params", _frozen_params(self.params))
        self._check_sensing()
        for field in SCENARIO_FIELDS:
            if field.kind not in ("poses", "faults", "params"):
                field.check(getattr(self, field.name))
        ratio = self.noise_dt_s / self.dt_s
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"Scenario.noise_dt_s ({self.noise_dt_s}) must be a whole multiple of dt_s ({self.dt_s})"
            )
        from .loops import library_param_keys

        if self.navigation and self.wave_filter:
            raise ValueError(
                "Scenario: navigation and wave_filter are both heading observers; choose one "
                "(the wave filter with sensor_noise=True reads the noisy compass)"
            )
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

        FIELDS_BY_NAME["position"].check(self.position)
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

    def overrides(self, guidance: str | None = None) -> dict:
        """The block-parameter overrides the loops get: ``params``, over the limits-on defaults with the thrusters' loop.

        With the thrusters' heading loop (``heading_option`` ``"actuator"``)
        the limits-on set ``amsv_blocks.parameter_sets.limits_params(law,
        u_cruise)`` (``ACTUATOR_PARAMS`` and the law's tuned gains at this
        cruise speed) comes first and ``params`` over it, as ``build_loop``
        does it.

        Parameters
        ----------
        guidance : str, optional
            The law (default ``guidance``).

        Returns
        -------
        dict
            ``key -> value``.
        """
        law = guidance or self.guidance
        base = limits_params(law, self.u_cruise) if self.heading_option() == "actuator" else {}
        return {**base, **dict(self.params)}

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
        own["speed_governor"] = bool(self.speed_governor and sensing["faults"])
        navigation = sensing.pop("navigation")
        keys = set().union(*loop_param_keys(guidance, navigation, **own, **sensing).values())
        # A key of no loop this scenario can build (e.g. m23 with the diagonal
        # vessel) would be dropped silently: refuse it instead.
        every = {"vessel": self.vessel_model, "wave_filter": True, "track_filter": True, "sensors": True,
                 "position_filter": True, "faults": True, "speed_governor": True}
        reachable = set().union(*(set().union(*loop_param_keys(g, True, heading=h, **every).values())
                                  for g in guidance_laws() for h in HEADING_OPTIONS))  # fmt: skip
        stray = sorted(set(dict(self.params)) - reachable)
        if stray:
            raise ValueError(
                f"Scenario.params: {stray} belong to no block of this scenario's loops "
                f"(vessel_model {self.vessel_model!r}); their keys are {sorted(reachable)}"
            )
        params = {k: v for k, v in self.overrides(guidance).items() if k in keys}
        # hs always; the other field keys when they differ from the default (the plant's own)
        for field, key in _FIELD_KEYS:
            value = getattr(self, field)
            if key == "hs" or value != FIELDS_BY_NAME[field].default:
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
            ``navigation`` and ``sensor_noise``; with the fault blocks
            ``faults`` and ``speed_governor``.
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
        if sensing["faults"]:
            opts["speed_governor"] = bool(self.speed_governor)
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
