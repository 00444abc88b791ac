"""Closed path-following loops: FT-ESO-LOS (the paper's), ALOS and ILOS.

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

* ``psi_filter`` -- second-order command filter giving ``psi_d`` and its two
  derivatives for (50);
* ``fgo``        -- finite-time disturbance observer (45)-(46);
* ``surge``, ``heading`` -- finite-time surge control (48) and the terminal
  sliding-mode heading control (49)-(50);
* ``vessel``     -- the ship: the 3-DOF supply vessel (2), (5) by default,
  another model of :data:`VESSEL_MODELS`, or any block of the user's with
  the vessel signal contract (:data:`VESSEL_INPUTS`, :data:`VESSEL_OUTPUTS`;
  ``build_loop(..., vessel=block)``, ``docs/own_ship.md``);
* ``waves``      -- Pierson-Moskowitz wave forces plus drift loads;
* ``nav``        -- optional (``navigation=True``): the heading / yaw-rate
  Kalman-Bucy filter of ``amsv_blocks.navigation``; the guidance and the
  controllers then see its ``psi_hat``, ``r_hat`` instead of the vessel's
  ``psi``, ``r``.

The external inputs are the surge-speed reference ``u_ref``, ``u_ref_dot`` and
the unit white noise ``w[0..5]`` of the wave block (plus the compass and
rate-gyro noise ``n_psi``, ``n_r`` when the loop has sensor noise or the
navigation filter, :data:`SENSOR_INPUTS`). The outputs are the
signals of :data:`COMMON_OUTPUTS` (plus ``ye_hat`` in the FT loop), read by
name from a simulation result.

Parameters are dispatched by key: every key of ``params`` goes to each block
whose module's ``DEFAULT_PARAMS`` has it (a user's vessel: its ``params``),
so ``rho2`` reaches both the reference block (35) and the LOS law (34), and
the nominal model ``m11_nom``... reaches FGO, surge and heading; the block
factories validate them. Which block owns a key is read from the blocks
only (:func:`loop_param_keys`, :func:`library_param_keys`). A key that no
block of the loop knows is a ``ValueError`` listing the loop's keys; a key
two blocks hold with different values is refused too (``interconnect``
merges the blocks' parameters into one dict).
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import warnings

import control as ct
import numpy as np

__all__ = [
    "GUIDANCE_LAWS",
    "EXTERNAL_INPUTS",
    "SENSOR_INPUTS",
    "NAV_BLOCK",
    "COMMON_OUTPUTS",
    "COMMON_BLOCKS",
    "GUIDANCE_BLOCKS",
    "build_loop",
    "build_ft_eso_los_loop",
    "build_alos_loop",
    "build_ilos_loop",
    "loop_param_keys",
    "library_param_keys",
    "VESSEL_MODELS",
    "VESSEL_INPUTS",
    "VESSEL_OUTPUTS",
    "check_vessel",
]

GUIDANCE_LAWS = ("ft-eso-los", "alos", "ilos")

#: Block name -> (module, factory) for the blocks every loop shares.
COMMON_BLOCKS = {
    "reference": ("amsv_blocks.reference", "reference_block"),
    "psi_filter": ("amsv_blocks.command_filter", "command_filter_block"),
    "fgo": ("amsv_blocks.fgo", "fgo_block"),
    "surge": ("amsv_blocks.surge", "surge_block"),
    "heading": ("amsv_blocks.heading", "heading_block"),
    "vessel": ("amsv_blocks.vessel", "vessel_block"),
    "waves": ("amsv_blocks.waves", "wave_block"),
}

#: Vessel model name -> (module, factory): the ships the library has.
VESSEL_MODELS = {
    "supply": ("amsv_blocks.vessel", "vessel_block"),  # diagonal model (5)
    "supply-full": ("amsv_blocks.vessel_full", "vessel_full_block"),  # MSS supply.m full matrices
}

#: The vessel signal contract (``build_loop(vessel=...)``): its inputs, in
#: the units of ``amsv_blocks.vessel``, and the outputs the loop reads.
VESSEL_INPUTS = ("tau_u", "tau_r", "tau_d[0]", "tau_d[1]", "tau_d[2]")
VESSEL_OUTPUTS = ("x", "y", "psi", "u", "v", "r", "U", "beta")

#: Guidance law -> its blocks, in the same (module, factory) form.
GUIDANCE_BLOCKS = {
    "ft-eso-los": {
        "eso": ("amsv_blocks.eso", "eso_block"),
        "los": ("amsv_blocks.los", "los_block"),
    },
    "alos": {"alos": ("amsv_blocks.alos", "alos_block")},
    "ilos": {"ilos": ("amsv_blocks.ilos", "ilos_block")},
}

#: Where each guidance law's ``psi_los`` and ``beta_hat`` come from.
_GUIDANCE_SOURCES = {
    "ft-eso-los": {"psi_los": "los.psi_los", "beta_hat": "eso.beta_hat"},
    "alos": {"psi_los": "alos.psi_los", "beta_hat": "alos.beta_hat"},
    "ilos": {"psi_los": "ilos.psi_los", "beta_hat": "ilos.beta_hat"},
}

#: The guidance blocks' own inputs (destination, source).
_GUIDANCE_CONNECTIONS = {
    "ft-eso-los": [
        ("eso.y_e", "reference.y_e"),
        ("eso.x_e", "reference.x_e"),
        ("eso.U", "vessel.U"),
        ("eso.psi", "vessel.psi"),
        ("eso.gamma_p", "reference.gamma_p"),
        ("eso.gamma_p_dot", "reference.gamma_p_dot"),
        ("los.y_e", "reference.y_e"),
        ("los.gamma_p", "reference.gamma_p"),
        ("los.beta_hat", "eso.beta_hat"),
    ],
    "alos": [
        ("alos.y_e", "reference.y_e"),
        ("alos.gamma_p", "reference.gamma_p"),
        ("alos.U", "vessel.U"),
    ],
    "ilos": [
        ("ilos.y_e", "reference.y_e"),
        ("ilos.gamma_p", "reference.gamma_p"),
        ("ilos.U", "vessel.U"),
    ],
}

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
_NAV_SIGNALS = {"vessel.psi": ("nav.psi_m", "nav.psi_hat"), "vessel.r": ("nav.r_m", "nav.r_hat")}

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
    ("tau_u", "surge.tau_u"),
    ("tau_r", "heading.tau_r"),
    ("s_psi", "heading.s_psi"),
    ("tau1_hat", "fgo.tau1_hat"),
    ("tau3_hat", "fgo.tau3_hat"),
    ("tau_w[0]", "waves.tau_w[0]"),
    ("tau_w[1]", "waves.tau_w[1]"),
    ("tau_w[2]", "waves.tau_w[2]"),
]

#: Extra outputs of a guidance law beyond ``psi_los`` / ``beta_hat``.
_GUIDANCE_OUTPUTS = {
    "ft-eso-los": [("ye_hat", "eso.ye_hat")],
    "alos": [],
    "ilos": [],
}


def _common_connections(beta_hat_src: str, psi_los_src: str) -> list[tuple[str, str]]:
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
        ("fgo.tau_u", "surge.tau_u"),
        ("fgo.tau_r", "heading.tau_r"),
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
        # plant: control forces and the sea
        ("vessel.tau_u", "surge.tau_u"),
        ("vessel.tau_r", "heading.tau_r"),
        ("vessel.tau_d[0]", "waves.tau_w[0]"),
        ("vessel.tau_d[1]", "waves.tau_w[1]"),
        ("vessel.tau_d[2]", "waves.tau_w[2]"),
    ]


def _check_guidance(guidance: str) -> str:
    if guidance not in GUIDANCE_LAWS:
        raise ValueError(f"guidance must be one of {GUIDANCE_LAWS}, got {guidance!r}")
    return guidance


def _module_keys(module: str) -> dict:
    """``DEFAULT_PARAMS`` of a block module (the one place of its defaults)."""
    return dict(importlib.import_module(module).DEFAULT_PARAMS)


def _vessel_model(model: str) -> tuple[str, str]:
    if model not in VESSEL_MODELS:
        raise ValueError(f"vessel model must be one of {tuple(VESSEL_MODELS)} or a block, got {model!r}")
    module, factory = VESSEL_MODELS[model]
    if importlib.util.find_spec(module) is None:
        raise ValueError(f"vessel model {model!r} needs the module {module}, which this installation lacks")
    return module, factory


def _vessel_keys(vessel) -> dict:
    """Parameter keys (with their values) of the loop's vessel: a model name or a block."""
    if vessel is None or isinstance(vessel, str):
        return _module_keys(_vessel_model(vessel or "supply")[0])
    return dict(getattr(vessel, "params", None) or {})


def library_param_keys() -> dict:
    """Every block-parameter key a loop of the library can have, with its default.

    Read from the blocks' ``DEFAULT_PARAMS`` (every guidance law, the shared
    blocks, the navigation filter and every installed vessel model); a key
    shared by several blocks has one default.

    Returns
    -------
    dict
        ``key -> default value``.
    """
    return dict(_library_keys())


@functools.lru_cache(maxsize=1)
def _library_keys() -> tuple:
    # Cached: every Scenario checks its overrides against these keys.
    modules = [m for m, _f in COMMON_BLOCKS.values()] + [m for m, _f in NAV_BLOCK.values()]
    modules += [m for blocks in GUIDANCE_BLOCKS.values() for m, _f in blocks.values()]
    modules += [m for m, _f in VESSEL_MODELS.values() if importlib.util.find_spec(m) is not None]
    keys = {}
    for module in modules:
        for key, value in _module_keys(module).items():
            keys.setdefault(key, value)
    return tuple(keys.items())


def _loop_blocks(guidance: str, navigation: bool = False) -> dict:
    """Block name -> (module, factory) of one loop, guidance blocks first."""
    return {**GUIDANCE_BLOCKS[guidance], **COMMON_BLOCKS, **(NAV_BLOCK if navigation else {})}


def loop_param_keys(guidance: str, navigation: bool = False, *, vessel=None) -> dict[str, set]:
    """Block name -> the parameter keys that block of the loop has.

    Parameters
    ----------
    guidance : {"ft-eso-los", "alos", "ilos"}
        The law.
    navigation : bool
        With the navigation filter ``nav``.
    vessel : str or control.NonlinearIOSystem, optional
        The vessel as :func:`build_loop` takes it (default the diagonal
        supply vessel): a model of :data:`VESSEL_MODELS` or a block, whose
        ``params`` are its keys.

    Returns
    -------
    dict
        ``block name -> set of keys``, read from the blocks' ``DEFAULT_PARAMS``.

    Raises
    ------
    ValueError
        Unknown guidance law or vessel model.
    """
    keys = {}
    for name, (module, _factory) in _loop_blocks(_check_guidance(guidance), navigation).items():
        keys[name] = set(_vessel_keys(vessel)) if name == "vessel" else set(_module_keys(module))
    return keys


def _dispatch(guidance: str, params: dict | None, navigation: bool = False, vessel=None) -> dict[str, dict]:
    """Split ``params`` into per-block overrides by the blocks' known keys."""
    # None means "the block's default", as in Scenario.params.
    params = {k: v for k, v in (params or {}).items() if v is not None}
    keys = loop_param_keys(guidance, navigation, vessel=vessel)
    per_block = {name: {k: v for k, v in params.items() if k in known} for name, known in keys.items()}
    every = set().union(*keys.values())
    unknown = sorted(set(params) - every)
    if unknown:
        raise ValueError(
            f"{guidance} loop: unknown parameter(s) {unknown}; no block of the loop has them. "
            f"The loop's keys are {sorted(every)}"
        )
    return per_block


def check_vessel(vessel) -> None:
    """Check that a block honours the vessel's signal contract.

    Parameters
    ----------
    vessel : control.InputOutputSystem
        A continuous-time system with the inputs :data:`VESSEL_INPUTS`
        (exactly those, any order) and at least the outputs
        :data:`VESSEL_OUTPUTS`.

    Raises
    ------
    ValueError
        Not a continuous-time input/output system, a missing input or
        output (named), or an input the loop would leave unconnected.
    """
    if not isinstance(vessel, ct.InputOutputSystem):
        raise ValueError(f"vessel must be a control.InputOutputSystem or a model name, got {type(vessel).__name__}")
    if not vessel.isctime():
        raise ValueError(f"vessel {vessel.name!r} must be a continuous-time system (dt = 0), got dt = {vessel.dt}")
    inputs, outputs = list(vessel.input_labels), list(vessel.output_labels)
    missing_in = [s for s in VESSEL_INPUTS if s not in inputs]
    missing_out = [s for s in VESSEL_OUTPUTS if s not in outputs]
    extra_in = [s for s in inputs if s not in VESSEL_INPUTS]
    if missing_in or missing_out:
        raise ValueError(
            f"vessel {vessel.name!r} lacks the signal(s) inputs {missing_in}, outputs {missing_out} of the "
            f"vessel contract (inputs {list(VESSEL_INPUTS)}, outputs {list(VESSEL_OUTPUTS)})"
        )
    if extra_in:
        raise ValueError(
            f"vessel {vessel.name!r} has input(s) {extra_in} that the loop would leave unconnected; "
            f"the contract's inputs are {list(VESSEL_INPUTS)}"
        )


def _loop_vessel(vessel, overrides: dict):
    """The loop's vessel, named ``vessel``, with its parameter overrides."""
    if vessel is None or isinstance(vessel, str):
        module, factory = _vessel_model(vessel or "supply")
        return getattr(importlib.import_module(module), factory)(params=overrides or None, name="vessel")
    check_vessel(vessel)
    own = vessel.copy(name="vessel")
    if overrides:
        if hasattr(vessel, "validated_params"):  # a block of the factory: its own validator
            own.params = vessel.validated_params(overrides)
        else:  # a foreign block has no validator: at least finite numbers
            for key, value in overrides.items():
                arr = np.asarray(value)
                if arr.dtype.kind not in "biuf" or not np.all(np.isfinite(arr)):
                    raise ValueError(f"vessel {vessel.name!r}: parameter {key!r} must be a finite number, got {value!r}")
            own.params = {**vessel.params, **overrides}
    return own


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
    guidance: str,
    path,
    params: dict | None = None,
    *,
    vessel=None,
    navigation: bool = False,
    sensor_noise: bool = False,
    rate_feedforward: bool = False,
    name: str | None = None,
):
    """Build one closed path-following loop.

    Parameters
    ----------
    guidance : {"ft-eso-los", "alos", "ilos"}
        The guidance law; everything else (ship, sea, path, controllers) is
        the same in the three loops.
    path : ReferencePath
        The planned path (``amsv_blocks.planning.plan_path``), any path.
    params : dict, optional
        Block-parameter overrides, dispatched by key to every block of the
        loop whose ``DEFAULT_PARAMS`` has the key (the vessel's: its
        ``params``) and checked there by the block's own validator (a
        foreign vessel's values: finite numbers). ``None`` values mean the
        block's default.
    vessel : str or control.InputOutputSystem, optional
        The ship. A model name of :data:`VESSEL_MODELS` (default
        ``"supply"``: the diagonal supply vessel (5); ``"supply-full"``:
        the full-matrix one), or any continuous-time block with the
        **vessel signal contract**:

        * inputs exactly ``tau_u`` (N), ``tau_r`` (N m) and the sea's
          ``tau_d[0]``, ``tau_d[1]``, ``tau_d[2]`` (N, N, N m, body axes);
        * outputs at least ``x, y`` (m, world frame, x north / y east as
          the path), ``psi`` (rad, not wrapped), ``u, v`` (m/s, body-axis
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
        Default off.
    sensor_noise : bool
        Without ``navigation``: add the inputs ``n_psi, n_r`` to every
        reading of the vessel's ``psi`` / ``r`` (noisy sensors fed raw to
        the guidance and the controllers). Default off.
    rate_feedforward : bool
        Build the heading command filter with its rate feed-forward input
        ``psi_rate_ff`` and feed it the path tangent rate
        ``reference.gamma_p_dot`` (the known part of ``psi_d'``; see
        ``amsv_blocks.command_filter``). Default off.
    name : str, optional
        System name (default ``"loop_<guidance>"``).

    Returns
    -------
    control.InterconnectedSystem
        Inputs ``u_ref, u_ref_dot, w[0..5]`` (then ``n_psi, n_r`` with
        ``navigation`` or ``sensor_noise``); outputs :data:`COMMON_OUTPUTS`
        plus ``psi_los``, ``beta_hat`` (and ``ye_hat`` for the FT loop; and
        ``psi_hat``, ``r_hat`` with ``navigation``).
        State names are ``<block>_<state>``, e.g. ``vessel_x``, ``eso_z2``.

    Raises
    ------
    ValueError
        Unknown guidance law or parameter key (the message lists the loop's
        keys), a bad value (from the block's validator, naming it), a vessel
        that breaks the signal contract (naming the missing signal), or a
        key two blocks hold with different values.
    """
    _check_guidance(guidance)
    per_block = _dispatch(guidance, params, navigation, vessel)
    syslist = []
    for block, (module, factory) in _loop_blocks(guidance, navigation).items():
        if block == "vessel":
            syslist.append(_loop_vessel(vessel, per_block[block]))
            continue
        make = getattr(importlib.import_module(module), factory)
        if block == "reference":
            syslist.append(make(path, params=per_block[block] or None, name=block))
        elif block == "psi_filter" and rate_feedforward:
            syslist.append(make(params=per_block[block] or None, name=block, rate_feedforward=True))
        else:
            syslist.append(make(params=per_block[block] or None, name=block))
    _check_shared_values(syslist)

    src = _GUIDANCE_SOURCES[guidance]
    pairs = _GUIDANCE_CONNECTIONS[guidance] + _common_connections(src["beta_hat"], src["psi_los"])
    if rate_feedforward:
        pairs.append(("psi_filter.psi_rate_ff", "reference.gamma_p_dot"))
    external = [(name_, [dest]) for name_, dest in EXTERNAL_INPUTS]
    extra_outputs = []
    if navigation or sensor_noise:
        # Who measures psi and r: every block reading the vessel's psi or r.
        readers = {meas: [d for d, s in pairs if s == meas] for _n, meas in SENSOR_INPUTS}
        if navigation:
            pairs = [(d, _NAV_SIGNALS[s][1] if s in _NAV_SIGNALS else s) for d, s in pairs]
            pairs += [(nav_in, meas) for meas, (nav_in, _out) in _NAV_SIGNALS.items()]
            external += [(n, [_NAV_SIGNALS[meas][0]]) for n, meas in SENSOR_INPUTS]
            extra_outputs = [("psi_hat", "nav.psi_hat"), ("r_hat", "nav.r_hat")]
        else:
            external += [(n, readers[meas]) for n, meas in SENSOR_INPUTS]
    connections = [[dest, source] for dest, source in pairs]
    outputs = COMMON_OUTPUTS + [("psi_los", src["psi_los"]), ("beta_hat", src["beta_hat"])]
    outputs = outputs + _GUIDANCE_OUTPUTS[guidance] + extra_outputs
    # A user's vessel may have outputs beyond the contract: declared unused.
    vessel_sys = next(s for s in syslist if s.name == "vessel")
    spare = [f"vessel.{o}" for o in vessel_sys.output_labels if o not in VESSEL_OUTPUTS]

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
            name=name or f"loop_{guidance}",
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
    surge and heading controllers. See :func:`build_loop`.

    Parameters
    ----------
    path : ReferencePath
        The planned path.
    params : dict, optional
        Block-parameter overrides (see :func:`build_loop`).
    name : str
        System name.

    Returns
    -------
    control.InterconnectedSystem
        The loop of :func:`build_loop`.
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
    block replaces ESO + LOS. See :func:`build_loop`.

    Parameters
    ----------
    path : ReferencePath
        The planned path.
    params : dict, optional
        Block-parameter overrides (see :func:`build_loop`).
    name : str
        System name.

    Returns
    -------
    control.InterconnectedSystem
        The loop of :func:`build_loop`.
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
    block replaces ESO + LOS. See :func:`build_loop`.

    Parameters
    ----------
    path : ReferencePath
        The planned path.
    params : dict, optional
        Block-parameter overrides (see :func:`build_loop`).
    name : str
        System name.

    Returns
    -------
    control.InterconnectedSystem
        The loop of :func:`build_loop`.
    """
    return build_loop("ilos", path, params, name=name)
