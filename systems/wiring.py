"""The loops' wiring: which blocks make each loop, how they connect, and which block owns which key.

The tables below are the one description of a loop's structure that
``build_loop`` (``amsv_blocks.systems.loops``) composes with
``control.interconnect``:

* the block registry, ``block name -> (module, factory)``:
  ``COMMON_BLOCKS`` (every loop), the optional ``NAV_BLOCK`` and
  ``WAVE_FILTER_BLOCKS``; the block ``vessel`` is the one the loop is
  given (``amsv_blocks.systems.vessel_contract``); the guidance law's
  blocks are its record's (``amsv_blocks.guidance.GuidanceLaw``: a
  registered name of ``guidance_laws()`` or a record);
* the connections, ``(destination, source)`` pairs: the law's own (its
  record's ``connections``), then those of the shared blocks
  (``common_connections``), with the law's ``psi_los`` and ``beta_hat``
  source;
* the loop's external inputs (``EXTERNAL_INPUTS``, plus
  ``SENSOR_INPUTS`` with sensor noise or the navigation filter) and
  outputs (``COMMON_OUTPUTS``, plus ``psi_los``, ``beta_hat`` and the
  law's extra ``outputs``), ``(name, signal)`` pairs from which both the
  ``interconnect`` lists and the signal names are built;
* the signal maps the options rewire with: what the navigation filter and
  the heading wave filter give in place of the vessel's ``psi`` and ``r``.

Which block owns a parameter key is read from the registered blocks'
``DEFAULT_PARAMS`` (a law's blocks: their record's ``defaults``) only
(``loop_param_keys``, ``library_param_keys``).
"""

from __future__ import annotations

import functools
import importlib
import importlib.util

from amsv_blocks.guidance import SHIPPED_LAWS, GuidanceBlock, guidance_law, guidance_laws

from .vessel_contract import VESSEL_MODELS, contract_vessel_model

__all__ = [
    "GUIDANCE_LAWS",
    "COMMON_BLOCKS",
    "NAV_BLOCK",
    "WAVE_FILTER_BLOCKS",
    "HEADING_BLOCKS",
    "HEADING_OPTIONS",
    "EXTERNAL_INPUTS",
    "SENSOR_INPUTS",
    "SENSOR_BLOCKS",
    "POSITION_BLOCKS",
    "SENSOR_BLOCK_INPUTS",
    "GNSS_INPUTS",
    "FAULT_BLOCKS",
    "FAULT_INPUTS",
    "GOVERNOR_BLOCK",
    "GOVERNOR_CONNECTIONS",
    "GOVERNOR_OUTPUTS",
    "COMMON_OUTPUTS",
    "loop_param_keys",
    "library_param_keys",
]

#: The shipped guidance laws (``amsv_blocks.guidance.SHIPPED_LAWS``); a user's registered law is
#: one of ``amsv_blocks.guidance.guidance_laws()``.
GUIDANCE_LAWS = tuple(SHIPPED_LAWS)

#: Block name -> (module, factory) for the blocks every loop shares.
COMMON_BLOCKS = {
    "reference": ("amsv_blocks.reference", "reference_block"),
    "psi_filter": ("amsv_blocks.command_filter", "command_filter_block"),
    "fgo": ("amsv_blocks.fgo", "fgo_block"),
    "surge": ("amsv_blocks.surge", "surge_block"),
    "heading": ("amsv_blocks.heading", "heading_block"),
    "actuator": ("amsv_blocks.actuator", "actuator_block"),
    "vessel": ("amsv_blocks.vessel", "vessel_block"),
    "waves": ("amsv_blocks.waves", "wave_block"),
}

#: The heading controller of a loop (``build_loop(..., heading=...)``), in the
#: same form: ``"paper"`` is the TSM law (49)-(50) as published (the block
#: ``heading`` of ``COMMON_BLOCKS``); ``"actuator"`` the lag-aware PD with a
#: low-passed disturbance estimate designed for the thrusters (``docs/actuators.md``).
HEADING_BLOCKS = {
    "paper": COMMON_BLOCKS["heading"],
    "actuator": ("amsv_blocks.heading_lag", "heading_lag_block"),
}
HEADING_OPTIONS = tuple(HEADING_BLOCKS)

_N_NOISE = 6

#: External inputs of every loop: (name, destination). ``inplist`` and the
#: input names are both built from this one list.
EXTERNAL_INPUTS = [
    ("u_ref", "surge.u_ref"),
    ("u_ref_dot", "surge.u_ref_dot"),
] + [(f"w[{i}]", f"waves.w[{i}]") for i in range(_N_NOISE)]

#: The optional navigation filter block, in the (module, factory) form.
NAV_BLOCK = {"nav": ("amsv_blocks.navigation", "nav_filter_block")}

#: Sensor-noise inputs (name, measured vessel signal) of a loop with
#: ``sensor_noise`` or ``navigation``: compass and rate-gyro noise, added to
#: the vessel's ``psi`` and ``r`` where they are measured.
SENSOR_INPUTS = [("n_psi", "vessel.psi"), ("n_r", "vessel.r")]

#: Measured vessel signal -> the navigation filter's input and output.
NAV_SIGNALS = {"vessel.psi": ("nav.psi_m", "nav.psi_hat"), "vessel.r": ("nav.r_m", "nav.r_hat")}

#: The sensor blocks of ``sensors=True`` (compass and rate gyro feeding ``nav``).
SENSOR_BLOCKS = {
    "compass": ("amsv_blocks.compass", "compass_block"),
    "gyro": ("amsv_blocks.gyro", "gyro_block"),
}

#: The position blocks of ``position_filter=True``: receiver, filter, true errors.
POSITION_BLOCKS = {
    "gnss": ("amsv_blocks.gnss", "gnss_block"),
    "pf": ("amsv_blocks.position_filter", "position_filter_block"),
    "track_error": ("amsv_blocks.track_error", "track_error_block"),
}

#: The fault blocks of ``faults=True``: a lost / stuck thruster, a current step.
FAULT_BLOCKS = {
    "thruster_fault": ("amsv_blocks.faults", "thruster_fault_block"),
    "current_fault": ("amsv_blocks.current_fault", "current_fault_block"),
}

#: Inputs of the fault blocks (name, destination): the fault windows.
FAULT_INPUTS = [("thr_lost", "thruster_fault.thr_lost"), ("thr_stuck", "thruster_fault.thr_stuck"),
                ("cur_on", "current_fault.cur_on")]

#: Outputs of the fault blocks (name, source): their logs and the moment available.
FAULT_OUTPUTS = [("thruster_fault", "thruster_fault.fault"), ("tau_r_avail", "thruster_fault.tau_r_max"),
                 ("current_on", "current_fault.on")]

#: The speed governor of ``speed_governor=True`` (with the fault blocks): the surge reference slowed on a
#: thruster fault (``amsv_blocks.speed_governor``).
GOVERNOR_BLOCK = {"governor": ("amsv_blocks.speed_governor", "speed_governor_block")}

#: Its connections (destination, source): it reads the moment left and feeds the surge controller,
#: the loop's ``u_ref``, ``u_ref_dot`` go to it instead.
GOVERNOR_CONNECTIONS = [("governor.tau_r_avail", "thruster_fault.tau_r_max"), ("surge.u_ref", "governor.u_ref"),
                        ("surge.u_ref_dot", "governor.u_ref_dot")]

#: Its outputs (name, source): the governed reference and its log.
GOVERNOR_OUTPUTS = [("u_ref_gov", "governor.u_ref"), ("governor_active", "governor.active")]

#: Inputs of the sensor blocks (name, destination), beyond ``n_psi``, ``n_r``:
#: the gyro's bias drift and the compass's freeze flag (``amsv_blocks.faults``).
SENSOR_BLOCK_INPUTS = [("b_r", "gyro.b_r"), ("compass_frz", "compass.compass_frz")]

#: Inputs of the receiver (name, destination): fix time, fix errors, outage flag.
GNSS_INPUTS = [("t_fix", "gnss.t_fix"), ("n_x", "gnss.n_x"), ("n_y", "gnss.n_y"), ("gnss_out", "gnss.gnss_out")]

#: Vessel signal -> what its readers read with the position filter. The speed
#: ``U`` stays the vessel's (a speed log): read through the filter's 5 s lag
#: the surge controller and the FGO ring (surge 0.4-3.4 m/s every 50 s).
POSITION_SIGNALS = {"vessel.x": "pf.x_hat", "vessel.y": "pf.y_hat"}

#: The sensor and position blocks' own connections (destination, source).
SENSOR_CONNECTIONS = [
    ("compass.psi", "vessel.psi"),
    ("compass.r", "vessel.r"),
    ("gyro.r", "vessel.r"),
    ("nav.psi_m", "compass.psi_m"),
    ("nav.r_m", "gyro.r_m"),
]
POSITION_CONNECTIONS = [
    ("gnss.x", "vessel.x"),
    ("gnss.y", "vessel.y"),
    ("gnss.psi", "vessel.psi"),
    ("gnss.u", "vessel.u"),
    ("gnss.v", "vessel.v"),
    ("pf.x_m", "gnss.x_m"),
    ("pf.y_m", "gnss.y_m"),
    ("pf.age", "gnss.age"),
    ("pf.gnss_ok", "gnss.gnss_ok"),
    ("pf.psi_hat", "nav.psi_hat"),
    ("track_error.x", "vessel.x"),
    ("track_error.y", "vessel.y"),
    ("track_error.x_p", "reference.x_p"),
    ("track_error.y_p", "reference.y_p"),
    ("track_error.gamma_p", "reference.gamma_p"),
]

#: Extra outputs of the sensor and position blocks (name, source).
SENSOR_OUTPUTS = [("psi_m", "compass.psi_m"), ("compass_frozen", "compass.frozen"), ("r_m", "gyro.r_m")]
POSITION_OUTPUTS = [
    ("x_hat", "pf.x_hat"), ("y_hat", "pf.y_hat"), ("u_hat", "pf.u_hat"), ("v_hat", "pf.v_hat"),
    ("U_hat", "pf.U_hat"), ("pos_std", "pf.pos_std"), ("x_m", "gnss.x_m"), ("y_m", "gnss.y_m"),
    ("gnss_ok", "gnss.gnss_ok"),
]

#: The optional wave filters (``wave_filter=True``, ``track_filter=True``).
WAVE_FILTER_BLOCKS = {
    "wave_filter": ("amsv_blocks.wave_filter", "wave_filter_block"),
    "track_wave_filter": ("amsv_blocks.track_wave_filter", "track_wave_filter_block"),
}

#: Vessel signal -> what its readers read with the heading wave filter.
WAVE_FILTER_SIGNALS = {"vessel.psi": "wave_filter.psi_hat", "vessel.r": "wave_filter.r_hat"}

#: Outputs of every loop: (name, source). ``outlist`` and the output names
#: are both built from this one list (``beta_hat``/``psi_los`` added per law).
COMMON_OUTPUTS = [
    ("x", "vessel.x"),
    ("y", "vessel.y"),
    ("psi", "vessel.psi"),
    ("u", "vessel.u"),
    ("v", "vessel.v"),
    ("r", "vessel.r"),
    ("U", "vessel.U"),
    ("beta", "vessel.beta"),
    ("s", "reference.s"),
    ("x_p", "reference.x_p"),
    ("y_p", "reference.y_p"),
    ("gamma_p", "reference.gamma_p"),
    ("kappa_p", "reference.kappa_p"),
    ("gamma_p_dot", "reference.gamma_p_dot"),
    ("s_dot", "reference.s_dot"),
    ("x_e", "reference.x_e"),
    ("y_e", "reference.y_e"),
    ("psi_d", "psi_filter.psi_d"),
    ("psi_d_dot", "psi_filter.psi_d_dot"),
    ("psi_d_ddot", "psi_filter.psi_d_ddot"),
    ("tau_u", "actuator.tau_u"),  # applied (what the ship gets)
    ("tau_r", "actuator.tau_r"),
    ("tau_u_c", "surge.tau_u"),  # commanded (the controllers' output)
    ("tau_r_c", "heading.tau_r"),
    ("s_psi", "heading.s_psi"),
    ("tau1_hat", "fgo.tau1_hat"),
    ("tau3_hat", "fgo.tau3_hat"),
    ("tau_w[0]", "waves.tau_w[0]"),
    ("tau_w[1]", "waves.tau_w[1]"),
    ("tau_w[2]", "waves.tau_w[2]"),
]

def common_connections(beta_hat_src: str, psi_los_src: str) -> list[tuple[str, str]]:
    """(destination, source) pairs of the blocks every loop shares."""
    return [
        # reference: vessel pose and speed, the sideslip estimate for (35)
        ("reference.x", "vessel.x"),
        ("reference.y", "vessel.y"),
        ("reference.psi", "vessel.psi"),
        ("reference.U", "vessel.U"),
        ("reference.beta_hat", beta_hat_src),
        # heading command filter
        ("psi_filter.psi_los", psi_los_src),
        # FGO (45)-(46): u = U cos(beta_hat), v = U sin(beta_hat) inside
        ("fgo.U", "vessel.U"),
        ("fgo.beta_hat", beta_hat_src),
        ("fgo.r", "vessel.r"),
        ("fgo.tau_u", "actuator.tau_u"),  # the applied force: no windup (docs/actuators.md)
        ("fgo.tau_r", "actuator.tau_r"),
        # surge control (48)
        ("surge.U", "vessel.U"),
        ("surge.beta_hat", beta_hat_src),
        ("surge.r", "vessel.r"),
        ("surge.tau1_hat", "fgo.tau1_hat"),
        # heading control (49)-(50)
        ("heading.psi", "vessel.psi"),
        ("heading.r", "vessel.r"),
        ("heading.U", "vessel.U"),
        ("heading.beta_hat", beta_hat_src),
        ("heading.psi_d", "psi_filter.psi_d"),
        ("heading.psi_d_dot", "psi_filter.psi_d_dot"),
        ("heading.psi_d_ddot", "psi_filter.psi_d_ddot"),
        ("heading.tau3_hat", "fgo.tau3_hat"),
        # thrusters: commanded -> applied
        ("actuator.tau_u_c", "surge.tau_u"),
        ("actuator.tau_r_c", "heading.tau_r"),
        # plant: control forces and the sea
        ("vessel.tau_u", "actuator.tau_u"),
        ("vessel.tau_r", "actuator.tau_r"),
        ("vessel.tau_d[0]", "waves.tau_w[0]"),
        ("vessel.tau_d[1]", "waves.tau_w[1]"),
        ("vessel.tau_d[2]", "waves.tau_w[2]"),
    ]


def _module_keys(module: str) -> dict:
    """``DEFAULT_PARAMS`` of a block module (the one place of its defaults)."""
    return dict(importlib.import_module(module).DEFAULT_PARAMS)


def _vessel_keys(vessel) -> dict:
    """Parameter keys (with their values) of the loop's vessel: a model name or a block."""
    if vessel is None or isinstance(vessel, str):
        return _module_keys(contract_vessel_model(vessel or "supply")[0])
    return dict(getattr(vessel, "params", None) or {})


def library_param_keys() -> dict:
    """Every block-parameter key a loop of the library can have, with its default.

    Read from the blocks' ``DEFAULT_PARAMS`` (every registered guidance
    law's blocks, a user's too, the shared blocks, the navigation and wave
    filters and every installed vessel model); a key shared by several
    blocks has one default.

    Returns
    -------
    dict
        ``key -> default value``.
    """
    laws = tuple((name, id(guidance_law(name))) for name in guidance_laws())
    return dict(_library_keys(laws))


@functools.lru_cache(maxsize=8)
def _library_keys(laws: tuple) -> tuple:
    # Cached per registry state: every Scenario checks its overrides against these keys.
    modules = [m for m, _f in COMMON_BLOCKS.values()] + [m for m, _f in NAV_BLOCK.values()]
    modules += [m for m, _f in HEADING_BLOCKS.values()]
    modules += [m for m, _f in WAVE_FILTER_BLOCKS.values()]
    modules += [m for m, _f in {**SENSOR_BLOCKS, **POSITION_BLOCKS, **FAULT_BLOCKS, **GOVERNOR_BLOCK}.values()]
    vessels = [m for m, _f in VESSEL_MODELS.values() if importlib.util.find_spec(m) is not None]
    defaults = [_module_keys(m) for m in modules]
    defaults += [block.defaults for name, _id in laws for block in guidance_law(name).blocks.values()]
    defaults += [_module_keys(m) for m in vessels]
    keys = {}
    for block_defaults in defaults:
        for key, value in block_defaults.items():
            keys.setdefault(key, value)
    return tuple(keys.items())


def _check_heading(heading: str) -> str:
    if heading not in HEADING_BLOCKS:
        raise ValueError(f"heading must be one of {HEADING_OPTIONS}, got {heading!r}")
    return heading


def loop_blocks(law, navigation: bool = False, wave_filter: bool = False, track_filter: bool = False,
                 sensors: bool = False, position_filter: bool = False, faults: bool = False,
                 heading: str = "paper", speed_governor: bool = False) -> dict:
    """Block name -> (module, factory), or the law's ``GuidanceBlock``, of one loop; the law's blocks first."""
    blocks = {**guidance_law(law).blocks}
    shared = {**COMMON_BLOCKS, **(NAV_BLOCK if navigation else {})}
    shared["heading"] = HEADING_BLOCKS[_check_heading(heading)]
    shared.update(_sensor_blocks(sensors, position_filter))
    shared.update(FAULT_BLOCKS if faults else {})
    shared.update(GOVERNOR_BLOCK if faults and speed_governor else {})
    if wave_filter:
        shared["wave_filter"] = WAVE_FILTER_BLOCKS["wave_filter"]
    if track_filter:
        shared["track_wave_filter"] = WAVE_FILTER_BLOCKS["track_wave_filter"]
    clash = sorted(set(blocks) & set(shared))
    if clash:
        raise ValueError(f"guidance law {guidance_law(law).name!r}: block name(s) {clash} are blocks of the loop "
                         f"({sorted(shared)}); rename them in the law")
    return {**blocks, **shared}


def _sensor_blocks(sensors: bool, position_filter: bool) -> dict:
    """The sensor blocks (and the position filter's) of a loop."""
    return {**(SENSOR_BLOCKS if sensors or position_filter else {}), **(POSITION_BLOCKS if position_filter else {})}


def loop_param_keys(
    guidance, navigation: bool = False, *, vessel=None, wave_filter: bool = False, track_filter: bool = False,
    sensors: bool = False, position_filter: bool = False, faults: bool = False, heading: str = "paper",
    speed_governor: bool = False,
) -> dict[str, set]:
    """Block name -> the parameter keys that block of the loop has.

    Parameters
    ----------
    guidance : str or GuidanceLaw
        The law: a name of ``amsv_blocks.guidance.guidance_laws()`` or a
        record.
    navigation : bool
        With the navigation filter ``nav``.
    vessel : str or control.NonlinearIOSystem, optional
        The vessel as ``build_loop`` takes it (default the diagonal
        supply vessel): a model of ``VESSEL_MODELS`` or a block, whose
        ``params`` are its keys.
    wave_filter, track_filter : bool
        With the heading / cross-track wave filters.
    sensors, position_filter : bool
        With the compass and gyro blocks / the GNSS receiver and the
        position filter (``build_loop``).
    faults : bool
        With the thruster and current fault blocks.
    heading : {"paper", "actuator"}
        The heading controller (``HEADING_BLOCKS``).
    speed_governor : bool
        With the speed governor (only with ``faults``).

    Returns
    -------
    dict
        ``block name -> set of keys``, read from the blocks' ``DEFAULT_PARAMS``
        (the law's blocks: their record's ``defaults``).

    Raises
    ------
    ValueError
        Unknown guidance law, heading controller or vessel model, or a
        law's block named as a block of the loop.
    """
    keys = {}
    blocks = loop_blocks(guidance, navigation, wave_filter, track_filter, sensors, position_filter, faults, heading,
                         speed_governor)
    for name, spec in blocks.items():
        if name == "vessel":
            keys[name] = set(_vessel_keys(vessel))
        elif isinstance(spec, GuidanceBlock):
            keys[name] = set(spec.defaults)
        else:
            keys[name] = set(_module_keys(spec[0]))
    return keys
