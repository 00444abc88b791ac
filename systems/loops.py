"""Closed path-following loops: FT-ESO-LOS (the paper's), ALOS, ILOS and two ablations.

Each builder composes the same plant and controllers with
``control.interconnect``, with every connection spelled out and
``check_unused`` on:

* ``reference``  -- the planned path and the path-point law (35), outputs
  ``x_e, y_e, gamma_p, gamma_p_dot, ...``;
* guidance       -- the only part that differs between the loops, always
  giving ``psi_los`` and ``beta_hat``:

  - ``ft-eso-los``: finite-time ESO (14) (``beta_hat``) + finite-time LOS (34);
  - ``alos``: adaptive LOS (Fossen, Pettersen & Galeazzi 2015), its
    adaptive crab-angle estimate is the ``beta_hat``;
  - ``ilos``: integral LOS (Borhaug, Pavlov & Pettersen 2008), its integral
    action's equivalent crab angle is the ``beta_hat``;
  - ``eso-los``: the ESO (14) feeding a plain linear LOS law
    (``amsv_blocks.linear_los``, look-ahead ``Delta_lin``): the ablation that
    separates the observer from the finite-time law (34);
  - ``los-true-beta``: the same linear LOS fed the ship's true sideslip
    ``vessel.beta`` (which is then the ``beta_hat`` of the whole loop): an
    oracle, **not realisable**, the bound of what a sideslip estimate gives;
  - a user's law: any ``GuidanceLaw`` record (``amsv_blocks.guidance``,
    ``docs/own_law.md``). Each shipped law is such a record, declared
    beside its blocks; its blocks, connections, ``psi_los`` and
    ``beta_hat`` sources and extra outputs are all the builder reads of it;

* ``psi_filter`` -- second-order command filter giving ``psi_d`` and its two
  derivatives for (50);
* ``fgo``        -- finite-time disturbance observer (45)-(46);
* ``surge``, ``heading`` -- finite-time surge control (48) and the terminal
  sliding-mode heading control (49)-(50): the *commanded* ``tau_u_c``,
  ``tau_r_c``;
* ``actuator``   -- the thrusters (``amsv_blocks.actuator``), always in the
  loop between the controllers and everything that uses the force (vessel,
  FGO, wave filter, the baselines' anti-windup): the *applied* ``tau_u``,
  ``tau_r``. With ``actuator_limits=False`` (default) and no actuator keys it
  is the static identity, so the loop is the paper's bit for bit;
* ``vessel``     -- the ship: the 3-DOF supply vessel (2), (5) by default,
  another model of ``VESSEL_MODELS``, or any block of the user's with
  the vessel signal contract (``VESSEL_INPUTS``, ``VESSEL_OUTPUTS``;
  ``build_loop(..., vessel=block)``, ``docs/own_ship.md``);
* ``waves``      -- Pierson-Moskowitz wave forces plus drift loads;
* ``nav``        -- optional (``navigation=True``): the heading / yaw-rate
  Kalman-Bucy filter of ``amsv_blocks.navigation``; the guidance and the
  controllers then see its ``psi_hat``, ``r_hat`` instead of the vessel's
  ``psi``, ``r``;
* ``wave_filter`` -- optional (``wave_filter=True``): the heading wave filter
  of ``amsv_blocks.wave_filter`` (``docs/wave_filter.md``); every reader of
  the vessel's ``psi`` / ``r`` reads its low-frequency ``psi_hat`` /
  ``r_hat``;
* ``track_wave_filter`` -- optional (``track_filter=True``): the cross-track
  wave filter of ``amsv_blocks.track_wave_filter``; the guidance blocks read
  its low-frequency ``ye_lf`` instead of ``y_e``.

The external inputs are the surge-speed reference ``u_ref``, ``u_ref_dot`` and
the unit white noise ``w[0..5]`` of the wave block (plus the compass and
rate-gyro noise ``n_psi``, ``n_r`` when the loop has sensor noise or the
navigation filter, ``SENSOR_INPUTS``). The outputs are the
signals of ``COMMON_OUTPUTS`` (plus ``ye_hat`` in the ESO loops), read by
name from a simulation result.

Parameters are dispatched by key: every key of ``params`` goes to each block
whose module's ``DEFAULT_PARAMS`` has it (a user's vessel: its ``params``),
so ``rho2`` reaches both the reference block (35) and the LOS law (34), and
the nominal model ``m11_nom``... reaches FGO, surge and heading; the block
factories validate them. Which block owns a key is read from the blocks
only (``loop_param_keys``, ``library_param_keys``). A key that no
block of the loop knows is a ``ValueError`` listing the loop's keys; a key
two blocks hold with different values is refused too (``interconnect``
merges the blocks' parameters into one dict).

The module has the builders, the options' rewiring and the parameter
dispatch; the tables they read are in ``amsv_blocks.systems.wiring`` (which
blocks, which connections, inputs and outputs, which block owns which key)
and the vessel signal contract in ``amsv_blocks.systems.vessel_contract``.
Every public name of the two is importable from here too.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Mapping

import control as ct
import numpy as np

from amsv_blocks.guidance import GuidanceBlock, guidance_law
from amsv_blocks.parameter_sets import limits_params

from .vessel_contract import VESSEL_INPUTS, VESSEL_MODELS, VESSEL_OUTPUTS, loop_vessel, check_vessel
from .wiring import (
    NAV_SIGNALS,
    POSITION_CONNECTIONS,
    POSITION_SIGNALS,
    SENSOR_CONNECTIONS,
    WAVE_FILTER_SIGNALS,
    COMMON_BLOCKS,
    COMMON_OUTPUTS,
    EXTERNAL_INPUTS,
    FAULT_INPUTS,
    FAULT_OUTPUTS,
    GOVERNOR_CONNECTIONS,
    GOVERNOR_OUTPUTS,
    GNSS_INPUTS,
    HEADING_BLOCKS,
    HEADING_OPTIONS,
    GUIDANCE_LAWS,
    NAV_BLOCK,
    POSITION_OUTPUTS,
    SENSOR_BLOCK_INPUTS,
    SENSOR_OUTPUTS,
    SENSOR_INPUTS,
    WAVE_FILTER_BLOCKS,
    common_connections,
    loop_blocks,
    library_param_keys,
    loop_param_keys,
)

__all__ = [
    "GUIDANCE_LAWS",
    "EXTERNAL_INPUTS",
    "SENSOR_INPUTS",
    "NAV_BLOCK",
    "WAVE_FILTER_BLOCKS",
    "COMMON_OUTPUTS",
    "COMMON_BLOCKS",
    "HEADING_BLOCKS",
    "HEADING_OPTIONS",
    "build_loop",
    "heading_option",
    "build_ft_eso_los_loop",
    "build_alos_loop",
    "build_ilos_loop",
    "loop_param_keys",
    "library_param_keys",
    "actuator_params",
    "VESSEL_MODELS",
    "VESSEL_INPUTS",
    "VESSEL_OUTPUTS",
    "check_vessel",
]


def _check_options(navigation: bool, wave_filter: bool, track_filter: bool) -> None:
    for name, value in (("navigation", navigation), ("wave_filter", wave_filter), ("track_filter", track_filter)):
        if not isinstance(value, bool):
            raise ValueError(f"build_loop: {name} must be True or False, got {value!r}")
    if navigation and wave_filter:
        raise ValueError(
            "build_loop: navigation=True and wave_filter=True are both heading observers of the same "
            "signals (psi_hat, r_hat); choose one: the wave filter with sensor_noise=True reads the noisy compass"
        )


def _check_sensor_options(navigation: bool, sensors: bool, position_filter: bool) -> None:
    for name, value in (("sensors", sensors), ("position_filter", position_filter)):
        if not isinstance(value, bool):
            raise ValueError(f"build_loop: {name} must be True or False, got {value!r}")
    if (sensors or position_filter) and not navigation:
        raise ValueError("build_loop: sensors=True and position_filter=True feed the navigation filter; "
                         "they need navigation=True")


def _sensor_wiring(pairs, external, position_filter: bool):
    """Rewire a navigation loop onto the sensor blocks (and the position filter).

    The navigation filter reads the compass and gyro blocks instead of the
    vessel plus noise; with ``position_filter`` every reader of the vessel's
    ``x``, ``y``, ``U`` reads the filter's ``x_hat``, ``y_hat``, ``U_hat``.

    Returns
    -------
    pairs, external, extra_outputs, output_map
        The new connections, external inputs and outputs, and the outputs
        whose source changes (``x_e``, ``y_e``: the true errors).
    """
    raw = {("nav.psi_m", "vessel.psi"), ("nav.r_m", "vessel.r")}
    pairs = [pair for pair in pairs if pair not in raw] + list(SENSOR_CONNECTIONS)
    moved = {"n_psi": ["compass.n_psi"], "n_r": ["gyro.n_r"]}
    external = [(n, moved.get(n, dests)) for n, dests in external]
    external += [(n, [dest]) for n, dest in SENSOR_BLOCK_INPUTS]
    extra = list(SENSOR_OUTPUTS)
    output_map = {}
    if position_filter:
        pairs = [(d, POSITION_SIGNALS.get(s, s)) for d, s in pairs] + list(POSITION_CONNECTIONS)
        external += [(n, [dest]) for n, dest in GNSS_INPUTS]
        extra += POSITION_OUTPUTS + [("x_e_nav", "reference.x_e"), ("y_e_nav", "reference.y_e")]
        output_map = {"x_e": "track_error.x_e", "y_e": "track_error.y_e"}
    return pairs, external, extra, output_map


def _fault_wiring(pairs, external):
    """Put the thruster fault block before the actuator and the current block before the vessel."""
    pairs = [(d, "thruster_fault.tau_r" if d == "actuator.tau_r_c" else s) for d, s in pairs]
    pairs = [(d, f"current_fault.tau_d[{d[-2]}]" if d.startswith("vessel.tau_d[") else s) for d, s in pairs]
    pairs += [("thruster_fault.tau_r_c", "heading.tau_r"), ("current_fault.psi", "vessel.psi")]
    pairs += [(f"current_fault.tau_w[{i}]", f"waves.tau_w[{i}]") for i in range(3)]
    return pairs, external + [(n, [dest]) for n, dest in FAULT_INPUTS], list(FAULT_OUTPUTS)


def _governor_wiring(pairs, external):
    """Put the speed governor between the loop's ``u_ref``, ``u_ref_dot`` and the surge controller."""
    moved = {"u_ref": ["governor.u_ref_c"], "u_ref_dot": ["governor.u_ref_dot_c"]}
    return pairs + list(GOVERNOR_CONNECTIONS), [(n, moved.get(n, d)) for n, d in external], list(GOVERNOR_OUTPUTS)


def heading_option(heading: str | None, actuator_limits: bool) -> str:
    """The heading controller a loop gets: the one asked for, else by the thrusters.

    Parameters
    ----------
    heading : {"paper", "actuator"} or None
        Asked for; None: ``"actuator"`` with the thruster limits on, the
        paper's law (49)-(50) without them.
    actuator_limits : bool
        The loop's ``actuator_limits``.

    Returns
    -------
    str
        A key of ``HEADING_BLOCKS``.

    Raises
    ------
    ValueError
        Any other value (named).
    """
    if heading is None:
        return "actuator" if actuator_limits else "paper"
    if heading not in HEADING_OPTIONS:
        raise ValueError(f"build_loop: heading must be one of {HEADING_OPTIONS} or None, got {heading!r}")
    return heading


def _dispatch(guidance, params: dict | None, navigation: bool = False, vessel=None, **filters) -> dict[str, dict]:
    """Split ``params`` into per-block overrides by the blocks' known keys."""
    # None means "the block's default", as in Scenario.params.
    params = {k: v for k, v in (params or {}).items() if v is not None}
    keys = loop_param_keys(guidance, navigation, vessel=vessel, **filters)
    per_block = {name: {k: v for k, v in params.items() if k in known} for name, known in keys.items()}
    every = set().union(*keys.values())
    unknown = sorted(set(params) - every)
    if unknown:
        raise ValueError(
            f"{guidance_law(guidance).name} loop: unknown parameter(s) {unknown}; no block of the loop has them. "
            f"The loop's keys are {sorted(every)}"
        )
    return per_block


def actuator_params(overrides: dict | None = None, actuator_limits: bool = False) -> dict:
    """The actuator block's parameters in a loop: the supply vessel's limits and lag, or none.

    Parameters
    ----------
    overrides : dict, optional
        Actuator keys given to the loop (``tau_r_max``, ``T_r_act``...);
        they win over the limits.
    actuator_limits : bool
        Start from the supply vessel's thrusters: ``SUPPLY_LIMITS``
        (9.01e5 N, 7.8e6 N m) and the thrust lag ``SUPPLY_T_THRUSTER``
        (1 s) on both channels (``amsv_blocks.actuator``). False: from the
        block's defaults (no limit, no lag: the static identity).

    Returns
    -------
    dict
        Overrides of ``amsv_blocks.actuator.DEFAULT_PARAMS``.
    """
    from amsv_blocks.actuator import SUPPLY_LIMITS, SUPPLY_T_THRUSTER

    base = {**SUPPLY_LIMITS, "T_u_act": SUPPLY_T_THRUSTER, "T_r_act": SUPPLY_T_THRUSTER} if actuator_limits else {}
    return {**base, **(overrides or {})}


def _check_shared_values(syslist) -> None:
    """A key held by several blocks must have one value: interconnect merges them."""
    seen = {}
    for sub in syslist:
        for key, value in (sub.params or {}).items():
            if key in seen:
                other, first = seen[key]
                same = np.array_equal(np.asarray(first), np.asarray(value))
                if not same:
                    raise ValueError(
                        f"parameter {key!r} is {first!r} in block {other!r} and {value!r} in block "
                        f"{sub.name!r}; interconnect would give both one value: rename it in one block"
                    )
            else:
                seen[key] = (sub.name, value)


def build_loop(
    guidance,
    path,
    params: dict | None = None,
    *,
    vessel=None,
    navigation: bool = False,
    sensor_noise: bool = False,
    rate_feedforward: bool = False,
    actuator_limits: bool = False,
    heading: str | None = None,
    wave_filter: bool = False,
    track_filter: bool = False,
    sensors: bool = False,
    position_filter: bool = False,
    faults: bool = False,
    speed_governor: bool | None = None,
    speed: float | None = None,
    name: str | None = None,
):
    """Build one closed path-following loop.

    Parameters
    ----------
    guidance : str or GuidanceLaw
        The guidance law: a registered name
        (``amsv_blocks.guidance.guidance_laws()``: the shipped
        ``GUIDANCE_LAWS`` ``"ft-eso-los"``, ``"alos"``, ``"ilos"``,
        ``"eso-los"``, ``"los-true-beta"``, and any ``register_law`` added)
        or a ``GuidanceLaw`` record (checked by ``check_guidance``; its
        blocks, connections, ``psi_los`` and ``beta_hat`` sources and extra
        outputs make the law's part of the loop, ``docs/own_law.md``);
        everything else (ship, sea, path, controllers, thrusters) is the same
        in every loop.
    path : ReferencePath
        The planned path (``amsv_blocks.planning.plan_path``), any path.
    params : dict, optional
        Block-parameter overrides, dispatched by key to every block of the
        loop whose ``DEFAULT_PARAMS`` has the key (the vessel's: its
        ``params``) and checked there by the block's own validator (a
        foreign vessel's values: finite numbers). ``None`` values mean the
        block's default. Nothing given: the blocks' ``DEFAULT_PARAMS``, the
        values the documentation runs (``run_scenario``'s loop on the same
        path); with the thrusters' heading loop (``heading="actuator"``)
        ``amsv_blocks.parameter_sets.limits_params(guidance, speed)`` under
        ``params``: ``ACTUATOR_PARAMS`` and the law's gains tuned by the fair
        comparison with the limits on.
        The paper's literal Section 6 gains are ``PAPER_SECTION6`` there.
    vessel : str or control.InputOutputSystem, optional
        The ship. A model name of ``VESSEL_MODELS`` (default
        ``"supply"``: the diagonal supply vessel (5); ``"supply-full"``:
        the full-matrix one), or any continuous-time block with the
        **vessel signal contract**:

        * inputs exactly ``tau_u`` (N), ``tau_r`` (N m) and the sea's
          ``tau_d[0]``, ``tau_d[1]``, ``tau_d[2]`` (N, N, N m, body axes);
        * outputs at least ``x, y`` (m, world frame, x east / y north as
          the path, headings counter-clockwise from x), ``psi`` (rad, not wrapped), ``u, v`` (m/s, body-axis
          velocities over ground), ``r`` (rad/s), ``U`` (m/s, speed over
          ground) and ``beta`` (rad, ``atan2(v, u)``); further outputs are
          allowed (left out of the loop's outputs);
        * states named ``x, y, psi, u, v, r`` are set by
          ``initial_state``; other states start at 0.

        The block is copied under the name ``vessel`` (its states are
        ``vessel_<state>`` in the loop); ``params`` keys of its ``params``
        reach it. The controllers keep their nominal model (``*_nom``
        keys): set those to the new ship's values for a fair test.
    navigation : bool
        Add the navigation filter ``nav`` (``amsv_blocks.navigation``) fed
        with ``vessel.psi + n_psi`` and ``vessel.r + n_r``; every block
        that reads the vessel's ``psi`` or ``r`` (reference, guidance,
        FGO, surge, heading) reads ``nav.psi_hat`` / ``nav.r_hat`` instead.
        Adds the inputs ``n_psi, n_r`` and the outputs ``psi_hat, r_hat``.
        Default off. Not with ``wave_filter`` (``ValueError``).
    sensor_noise : bool
        Without ``navigation``: add the inputs ``n_psi, n_r`` to every
        reading of the vessel's ``psi`` / ``r`` (noisy sensors fed raw to
        the guidance and the controllers; with ``wave_filter``: the compass
        noise to the wave filter, and no input ``n_r``, since that filter
        reads no rate gyro). Default off.
    rate_feedforward : bool
        Build the heading command filter with its rate feed-forward input
        ``psi_rate_ff`` and feed it the path tangent rate
        ``reference.gamma_p_dot`` (the known part of ``psi_d'``; see
        ``amsv_blocks.command_filter``). Default off.
    actuator_limits : bool
        The thrusters of the supply vessel in the ``actuator`` block:
        ``SUPPLY_LIMITS`` (9.01e5 N, 7.8e6 N m) and the 1 s thrust lag
        ``SUPPLY_T_THRUSTER`` (``actuator_params``); actuator keys in
        ``params`` win over them. Default off: the actuator is the static
        identity (no states) unless ``params`` give it limits or a lag.
        The actuator is always in the loop: the controllers' commands are
        the outputs ``tau_u_c``, ``tau_r_c``, and the vessel, the FGO, the
        wave filter and the outputs ``tau_u``, ``tau_r`` see the applied
        forces. ALOS and ILOS integrate conditionally (anti-windup) on
        ``tau_r_c - tau_r``.
    heading : {"paper", "actuator"}, optional
        The heading controller (block ``heading``): ``"paper"``, the TSM
        law (49)-(50) with the paper's gains (``amsv_blocks.heading``);
        ``"actuator"``, the lag-aware PD with the FGO's estimate low-passed
        below the wave band, designed for the thrusters' 1 s lag and
        7.8e6 N m (``amsv_blocks.heading_lag``, ``docs/actuators.md``).
        Default (None): ``"actuator"`` when ``actuator_limits`` is on,
        ``"paper"`` otherwise. Each has its own parameter keys (``a_tsm``,
        ``k4``... or ``omega_h``, ``omega_d``...); a key of the other one is
        an unknown parameter.
    wave_filter : bool
        Add the heading wave filter ``wave_filter``
        (``amsv_blocks.wave_filter``, ``docs/wave_filter.md``), fed with
        the compass ``vessel.psi`` (``+ n_psi`` with ``sensor_noise``), the
        applied ``actuator.tau_r``, ``vessel.U`` and the law's ``beta_hat``;
        every block that reads the vessel's ``psi`` / ``r`` reads its
        ``psi_hat`` / ``r_hat``. Adds the outputs ``psi_hat, r_hat,
        psi_w_hat, b_hat``. Default off.
    track_filter : bool
        Add the cross-track wave filter ``track_wave_filter``
        (``amsv_blocks.track_wave_filter``) on ``reference.y_e``, with the
        heading the loop's blocks read (the wave filter's ``psi_hat`` when
        it is there); the guidance blocks read its ``ye_lf`` instead of
        ``y_e`` (the reference block, the outputs and the metrics keep the
        true ``y_e``). Adds the outputs ``ye_lf, ye_w_hat, crab_hat``.
        Default off.
    sensors : bool
        With ``navigation``: the navigation filter reads the compass and
        rate-gyro blocks ``compass``, ``gyro`` (``amsv_blocks.compass``,
        ``amsv_blocks.gyro``: biases, a bias drift, a frozen compass)
        instead of ``vessel.psi + n_psi``, ``vessel.r + n_r``. Adds the
        inputs ``b_r`` (gyro bias drift, rad/s) and ``compass_frz`` (1 =
        frozen) and the outputs ``psi_m``, ``compass_frozen``, ``r_m``.
        With zero drift and no freeze the numbers are those of
        ``navigation`` alone. Default off.
    position_filter : bool
        With ``navigation`` (implies ``sensors``): the GNSS receiver
        ``gnss`` (``amsv_blocks.gnss``) and the position filter ``pf``
        (``amsv_blocks.position_filter``); every block reading the vessel's
        ``x``, ``y`` (the reference block) reads ``pf.x_hat``, ``pf.y_hat``,
        so the reference block's ``y_e`` (which the guidance reads) is that
        of the estimate. The speed ``U`` stays the vessel's (a speed log):
        through the filter's lag the surge loop rings. The outputs ``x_e``, ``y_e`` stay
        the true errors (block ``track_error``); the estimated ones are
        ``x_e_nav``, ``y_e_nav``. Adds the inputs ``t_fix, n_x, n_y,
        gnss_out`` (``amsv_blocks.gnss.gnss_inputs``) and the outputs
        ``x_hat, y_hat, u_hat, v_hat, U_hat, pos_std, x_m, y_m, gnss_ok``.
        Default off.
    faults : bool
        Add the fault blocks of ``amsv_blocks.faults``: ``thruster_fault``
        between the heading controller and the actuator (a lost or stuck
        tunnel thruster, inputs ``thr_lost``, ``thr_stuck``) and
        ``current_fault`` between the sea and the ship (a current step,
        input ``cur_on``). With the inputs 0 the numbers are those of the
        loop without them. Adds the outputs ``thruster_fault``,
        ``tau_r_avail``, ``current_on``. Default off.
    speed_governor : bool, optional
        With ``faults``: the speed governor ``governor``
        (``amsv_blocks.speed_governor``) between the loop's ``u_ref``,
        ``u_ref_dot`` and the surge controller; while the thruster fault
        block's ``tau_r_max`` is below the full limit it slows the
        reference to ``gov_u_fault`` (``docs/faults.md``). Without a fault
        the numbers are those of the loop without it. Adds the outputs
        ``u_ref_gov``, ``governor_active``. Default (None): on with
        ``faults`` (measured to help every law, ``docs/faults.md``), off
        without.
    speed : float, optional
        Cruise speed (m/s) the limits-on defaults' tuned gains are set for
        (``parameter_sets.tuned_params``); default the 2.25 m/s they were
        tuned at. Only the thrusters' heading loop reads it; ``u_ref`` is
        still the loop's input.
    name : str, optional
        System name (default ``"loop_<law name>"``).

    Returns
    -------
    control.InterconnectedSystem
        Inputs ``u_ref, u_ref_dot, w[0..5]`` (then ``n_psi, n_r`` with
        ``navigation`` or ``sensor_noise``); outputs ``COMMON_OUTPUTS``
        plus ``psi_los``, ``beta_hat`` and the law's extra outputs
        (``ye_hat`` for the ESO loops; and the filters' outputs above).
        State names are ``<block>_<state>``, e.g. ``vessel_x``, ``eso_z2``
        (``actuator_tau_u``, ``actuator_tau_r`` with a thruster lag).

    Raises
    ------
    ValueError
        Unknown guidance law (the message lists the registered ones), a bad
        law record (``check_guidance``, naming the field), an unknown
        parameter key (the message lists the loop's keys), a bad value (from the block's validator, naming it), a vessel
        that breaks the signal contract (naming the missing signal), a key
        two blocks hold with different values, or ``navigation`` together
        with ``wave_filter``.
    """
    law = guidance_law(guidance)
    _check_options(navigation, wave_filter, track_filter)
    if params is not None and not isinstance(params, Mapping):
        raise ValueError(f"build_loop: params must be a mapping of block-parameter overrides (key -> value), "
                         f"got {type(params).__name__}")
    _check_sensor_options(navigation, sensors, position_filter)
    sensors = sensors or position_filter
    if not isinstance(faults, bool):
        raise ValueError(f"build_loop: faults must be True or False, got {faults!r}")
    speed_governor = faults if speed_governor is None else speed_governor
    if not isinstance(speed_governor, bool) or (speed_governor and not faults):
        raise ValueError(f"build_loop: speed_governor must be True or False and needs faults=True (it reads the "
                         f"thruster fault block's tau_r_max), got speed_governor={speed_governor!r}, faults={faults!r}")
    filters = {"wave_filter": wave_filter, "track_filter": track_filter, "sensors": sensors,
               "position_filter": position_filter, "faults": faults, "speed_governor": speed_governor,
               "heading": heading_option(heading, bool(actuator_limits))}
    if filters["heading"] == "actuator":
        # The limits-on loop's defaults, under the params given.
        keys = set().union(*loop_param_keys(law, navigation, vessel=vessel, **filters).values())
        params = {**{k: v for k, v in limits_params(law, speed).items() if k in keys}, **(params or {})}
    per_block = _dispatch(law, params, navigation, vessel, **filters)
    per_block["actuator"] = actuator_params(per_block["actuator"], bool(actuator_limits))
    syslist = []
    for block, spec in loop_blocks(law, navigation, **filters).items():
        if block == "vessel":
            syslist.append(loop_vessel(vessel, per_block[block]))
            continue
        if isinstance(spec, GuidanceBlock):  # the law's own
            syslist.append(spec.factory(params=per_block[block] or None, name=block, **spec.options))
            continue
        make = getattr(importlib.import_module(spec[0]), spec[1])
        if block == "reference":
            syslist.append(make(path, params=per_block[block] or None, name=block))
        elif block == "psi_filter" and rate_feedforward:
            syslist.append(make(params=per_block[block] or None, name=block, rate_feedforward=True))
        else:
            syslist.append(make(params=per_block[block] or None, name=block))
    _check_shared_values(syslist)

    pairs = list(law.connections) + common_connections(law.beta_hat, law.psi_los)
    if rate_feedforward:
        pairs.append(("psi_filter.psi_rate_ff", "reference.gamma_p_dot"))
    extra_outputs = []
    if track_filter:
        # The guidance reads the low-frequency cross-track error; the filter
        # reads the heading the other blocks read (rewired below with them).
        guidance_blocks = set(law.blocks)
        pairs = [(d, "track_wave_filter.ye_lf" if s == "reference.y_e" and d.split(".")[0] in guidance_blocks else s)
                 for d, s in pairs]  # fmt: skip
        pairs += [(f"track_wave_filter.{n}", f"reference.{n}") for n in ("y_e", "x_e", "gamma_p", "gamma_p_dot")]
        pairs += [("track_wave_filter.U", "vessel.U"), ("track_wave_filter.psi", "vessel.psi")]
        extra_outputs += [(n, f"track_wave_filter.{n}") for n in ("ye_lf", "ye_w_hat", "crab_hat")]
    external = [(name_, [dest]) for name_, dest in EXTERNAL_INPUTS]
    if navigation or sensor_noise:
        # Who measures psi and r: every block reading the vessel's psi or r.
        readers = {meas: [d for d, s in pairs if s == meas] for _n, meas in SENSOR_INPUTS}
    if wave_filter:
        pairs = [(d, WAVE_FILTER_SIGNALS.get(s, s)) for d, s in pairs]
        pairs += [("wave_filter.psi_m", "vessel.psi"), ("wave_filter.tau_r", "actuator.tau_r"),
                  ("wave_filter.U", "vessel.U"), ("wave_filter.beta_hat", law.beta_hat)]  # fmt: skip
        if sensor_noise:
            # the compass noise reaches the filter; it reads no rate gyro
            external.append(("n_psi", ["wave_filter.psi_m"]))
        extra_outputs += [(n, f"wave_filter.{n}") for n in ("psi_hat", "r_hat", "psi_w_hat", "b_hat")]
    elif navigation:
        pairs = [(d, NAV_SIGNALS[s][1] if s in NAV_SIGNALS else s) for d, s in pairs]
        pairs += [(nav_in, meas) for meas, (nav_in, _out) in NAV_SIGNALS.items()]
        external += [(n, [NAV_SIGNALS[meas][0]]) for n, meas in SENSOR_INPUTS]
        extra_outputs += [("psi_hat", "nav.psi_hat"), ("r_hat", "nav.r_hat")]
    elif sensor_noise:
        external += [(n, readers[meas]) for n, meas in SENSOR_INPUTS]
    output_map = {}
    if sensors:
        pairs, external, more, output_map = _sensor_wiring(pairs, external, position_filter)
        extra_outputs += more
    if faults:
        pairs, external, more = _fault_wiring(pairs, external)
        extra_outputs += more
    if speed_governor:
        pairs, external, more = _governor_wiring(pairs, external)
        extra_outputs += more
    connections = [[dest, source] for dest, source in pairs]
    common = [(n, output_map.get(n, source)) for n, source in COMMON_OUTPUTS]
    outputs = common + [("psi_los", law.psi_los), ("beta_hat", law.beta_hat)]
    outputs = outputs + [tuple(o) for o in law.outputs] + extra_outputs
    taken = sorted({n for n, _s in outputs if [m for m, _s2 in outputs].count(n) > 1})
    if taken:
        raise ValueError(f"guidance law {law.name!r}: output name(s) {taken} are outputs of the loop already; "
                         f"rename them in the law's outputs")
    # A user's vessel may have outputs beyond the contract: declared unused.
    vessel_sys = next(s for s in syslist if s.name == "vessel")
    spare = [f"vessel.{o}" for o in vessel_sys.output_labels if o not in VESSEL_OUTPUTS]
    # The saturated command is read by the baselines' anti-windup only.
    if not any(source == "actuator.tau_r_sat" for _dest, source in pairs):
        spare.append("actuator.tau_r_sat")

    with warnings.catch_warnings():
        # An unused signal is a wiring mistake here, not a warning to skim past.
        warnings.simplefilter("error", UserWarning)
        return ct.interconnect(
            syslist,
            connections=connections,
            inplist=[dests for _name, dests in external],
            inputs=[name_ for name_, _dests in external],
            outlist=[source for _name, source in outputs],
            outputs=[name_ for name_, _source in outputs],
            check_unused=True,
            ignore_outputs=spare or None,
            name=name or f"loop_{law.name}",
        )


def build_ft_eso_los_loop(path, params: dict | None = None, name: str = "loop_ft-eso-los"):
    """The paper's loop: finite-time ESO + finite-time LOS guidance.

    ::

        w[0..5] -> waves --tau_w--> +--------+
                                    | vessel |--x,y,psi,U,r--+----------------+
        u_ref --> surge --tau_u---> |        |               |                |
                   ^     heading -> +--------+               v                |
                   |   tau_r ^  ^                      reference (35)         |
                  fgo <------+  | psi_d, psi_d', psi_d''   | y_e,x_e,gamma_p |
                   ^            psi_filter <-- los (34) <--+                  |
                   |                            ^ beta_hat |                  |
                   +------ beta_hat ----------- eso (14) <-+------ U, psi ----+

    ``beta_hat`` (from the ESO) also feeds the reference block (35), the FGO,
    surge and heading controllers. See ``build_loop``.

    Parameters
    ----------
    path : ReferencePath
        The planned path.
    params : dict, optional
        Block-parameter overrides (see ``build_loop``).
    name : str
        System name.

    Returns
    -------
    control.InterconnectedSystem
        The loop of ``build_loop``.
    """
    return build_loop("ft-eso-los", path, params, name=name)


def build_alos_loop(path, params: dict | None = None, name: str = "loop_alos"):
    """Baseline: adaptive LOS (Fossen, Pettersen & Galeazzi 2015).

    ::

        w -> waves -> vessel --x,y,psi,U,r--> reference (35) --y_e,gamma_p--+
                      ^    ^                     ^ beta_hat                  |
               tau_u  |    | tau_r               |                           v
        u_ref -> surge    heading <- psi_filter <- psi_los -- alos (beta_hat adaptive)
                  ^  fgo  ^                                    |
                  +--+----+------------- beta_hat -------------+

    Same ship, sea, path, controllers and filter as the FT loop; the ALOS
    block replaces ESO + LOS. See ``build_loop``.

    Parameters
    ----------
    path : ReferencePath
        The planned path.
    params : dict, optional
        Block-parameter overrides (see ``build_loop``).
    name : str
        System name.

    Returns
    -------
    control.InterconnectedSystem
        The loop of ``build_loop``.
    """
    return build_loop("alos", path, params, name=name)


def build_ilos_loop(path, params: dict | None = None, name: str = "loop_ilos"):
    """Baseline: integral LOS (Borhaug, Pavlov & Pettersen 2008).

    ::

        w -> waves -> vessel --x,y,psi,U,r--> reference (35) --y_e,gamma_p--+
                      ^    ^                     ^ beta_hat                  |
               tau_u  |    | tau_r               |                           v
        u_ref -> surge    heading <- psi_filter <- psi_los -- ilos (integral y_int)
                  ^  fgo  ^                                    |
                  +--+----+---- beta_hat (equivalent crab) ----+

    Same ship, sea, path, controllers and filter as the FT loop; the ILOS
    block replaces ESO + LOS. See ``build_loop``.

    Parameters
    ----------
    path : ReferencePath
        The planned path.
    params : dict, optional
        Block-parameter overrides (see ``build_loop``).
    name : str
        System name.

    Returns
    -------
    control.InterconnectedSystem
        The loop of ``build_loop``.
    """
    return build_loop("ilos", path, params, name=name)
