"""Scenario files: a whole case (route, ship, sea, guidance, run, obstacles) in one TOML file.

A scenario file is read with the standard library's :mod:`tomllib` and
validated **as a whole** before anything is planned or simulated: an unknown
table or key, a value of the wrong type or out of range is a
:class:`ScenarioFileError` (a ``ValueError``) naming the file, the key and
the value, and the valid choices where there are some. Angles are in
degrees in the file (keys ending in ``_deg``, and the headings of
``route.poses``) and in radians everywhere inside.

Tables and keys (units; default)
--------------------------------
``name``, ``description`` (top level, optional)
    Free text, used in titles.
``[route]``
    ``waypoints = [[x, y], ...]`` (m) **or** ``poses = [[x, y, heading_deg], ...]``
    (optionally a fourth column, the curvature in 1/m); at least two.
    Bare waypoints get headings by step 1 of Algorithm 1
    (:func:`~amsv_blocks.planning.assign_headings`): the first and last
    along the first and last legs, every interior one along the bisector of
    its two legs. ``planner`` (``"algorithm1"`` or ``"direct"``; the
    paper's ``"algorithm1"``) and its options ``K`` (m/rad), ``order``,
    ``min_shrink``, ``straight_margin``, ``kappa_max`` (1/m) and
    ``sharpness_max`` (1/m^2), the curvature bounds the ship can hold
    (:func:`~amsv_blocks.planning.plan_path`).
``[ship]``
    ``model`` (the vessels the library has), ``mass_scale`` (plant inertia
    factor, 1), ``actuator_limits`` (the supply vessel's thruster limits on
    the surge force and yaw moment; false, as in the paper).
``[sea]``
    ``hs`` (significant wave height, m; 3.8), ``seed`` (noise seed; 1),
    ``current_speed`` (m/s; 0), ``current_dir_deg`` (the direction the
    current flows towards, deg; 0), ``drift_scale`` (factor on the wave
    drift loads; 1).
``[guidance]``
    ``law`` (``"ft-eso-los"``, ``"alos"`` or ``"ilos"``), ``rate_feedforward``
    (bool), and any block parameter of that loop beside them (``Delta = 20``):
    it overrides the block's default and is checked by the block's own
    validator.
``[run]``
    ``speed`` (cruise speed, m/s; 3), ``duration`` (s; default: to
    ``end_margin`` before the end of the route), ``dt`` (RK4 step, s; 0.05,
    must divide the 0.1 s noise grid), ``y_e0`` (initial cross-track offset,
    left positive, m; 30), ``s0`` (start point along the path, m; 0),
    ``steady_start`` (start of the steady-state window, s; 600 or half the
    duration if shorter), ``end_margin`` (m; 250).
``[sensors]``
    ``navigation`` (bool), ``noise`` (bool), ``gyro_bias_degps`` (deg/s).
``[avoidance]``
    The replanner's options (``D_safe`` in m, ... ``delta_max_deg`` in deg;
    :data:`amsv_blocks.avoidance.replan.DEFAULT_PARAMS`).
``[[obstacles]]``
    One table per obstacle, with exactly one of ``circle = [x, y, r]`` (m),
    ``polygon = [[x, y], ...]`` (m, at least three vertices), ``map =
    "coast"`` (a built-in map: ``coast``, ``island``, ``reef``) or ``image =
    "file.png"`` (white water, black land; relative to the scenario file) with
    ``resolution`` (m per pixel) and ``origin = [x, y]`` (m); and an optional
    ``name``. A map cannot be combined with other obstacles.

The schema is the dictionary :data:`SCHEMA`; :func:`load_scenario` reads a
file, :func:`parse_scenario` a TOML string or a mapping, and
:func:`dump_scenario` / :func:`scenario_to_toml` write one back (a loaded
file round-trips: ``parse_scenario(scenario_to_toml(sf)) == sf``).
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import tomllib
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = [
    "SCHEMA",
    "Key",
    "ScenarioFileError",
    "ScenarioFile",
    "load_scenario",
    "parse_scenario",
    "scenario_to_toml",
    "dump_scenario",
    "PlannedRoute",
    "plan_route",
    "run_case",
    "actuator_limits",
    "vessel_models",
    "guidance_laws",
    "scenario_files",
    "builtin_scenario",
]


class ScenarioFileError(ValueError):
    """A scenario file that cannot be used; the message names the file, the key and the value."""


def vessel_models() -> tuple[str, ...]:
    """The vessel models a scenario file's ``[ship] model`` may name.

    Returns
    -------
    tuple of str
        The library's vessel models.
    """
    from amsv_blocks.systems.loops import VESSEL_MODELS

    return tuple(VESSEL_MODELS)


def guidance_laws() -> tuple[str, ...]:
    """The guidance laws a scenario file's ``[guidance] law`` may name.

    Returns
    -------
    tuple of str
        The loops ``build_loop`` builds.
    """
    from amsv_blocks.systems.loops import GUIDANCE_LAWS

    return tuple(GUIDANCE_LAWS)


# ----------------------------------------------------------------------------------------------
# the schema
# ----------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Key:
    """One key of the file format.

    Attributes
    ----------
    kind : str
        ``"float"``, ``"int"``, ``"bool"``, ``"str"``, ``"choice"``, ``"points"`` (rows of
        numbers) or ``"row"`` (one row).
    low, high : float
        Allowed range (``None``: unbounded).
    open_low, open_high : bool
        Exclude the low / high end from the range.
    choices : callable or tuple
        The valid strings of a ``"choice"`` (a callable is asked at check time).
    columns : tuple of int
        Allowed row lengths of a ``"points"`` array or a ``"row"``.
    min_rows : int
        Fewest rows of a ``"points"`` array.
    unit : str
        The unit in the file (documentation and messages).
    """

    kind: str
    low: float | None = None
    high: float | None = None
    open_low: bool = False
    open_high: bool = False
    choices: Any = ()
    columns: tuple = (2,)
    min_rows: int = 1
    unit: str = ""


def _f(low=None, high=None, open_low=False, open_high=False, unit=""):
    return Key("float", low, high, open_low, open_high, unit=unit)


#: Table -> key -> :class:`Key`. ``guidance`` also takes any block parameter of its loop;
#: ``obstacles`` is an array of tables.
SCHEMA: dict[str, dict[str, Key]] = {
    "": {"name": Key("str"), "description": Key("str")},
    "route": {
        "waypoints": Key("points", columns=(2,), min_rows=2, unit="m"),
        "poses": Key("points", columns=(3, 4), min_rows=2, unit="m, m, deg[, 1/m]"),
        "planner": Key("choice", choices=("algorithm1", "direct")),
        "K": _f(0.0, None, open_low=True, unit="m/rad"),
        "order": Key("int", 3, 7),
        "min_shrink": _f(0.0, 1.0, open_low=True),
        "straight_margin": _f(0.0, 1.0, open_high=True),
        "kappa_max": _f(0.0, None, open_low=True, unit="1/m"),
        "sharpness_max": _f(0.0, None, open_low=True, unit="1/m^2"),
    },
    "ship": {
        "model": Key("choice", choices=vessel_models),
        "mass_scale": _f(0.0, 10.0, open_low=True),
        "actuator_limits": Key("bool"),
    },
    "sea": {
        "hs": _f(0.0, 20.0, open_low=True, unit="m"),
        "seed": Key("int", 0, 2**32 - 1),
        "current_speed": _f(0.0, 5.0, unit="m/s"),
        "current_dir_deg": _f(-360.0, 360.0, unit="deg"),
        "drift_scale": _f(0.0, 100.0),
    },
    "guidance": {
        "law": Key("choice", choices=guidance_laws),
        "rate_feedforward": Key("bool"),
    },
    "run": {
        "speed": _f(0.0, 15.0, open_low=True, unit="m/s"),
        "duration": _f(0.0, 1e6, open_low=True, unit="s"),
        "dt": _f(0.0, 0.1, open_low=True, unit="s"),
        "y_e0": _f(-1000.0, 1000.0, unit="m"),
        "s0": _f(0.0, None, unit="m"),
        "steady_start": _f(0.0, None, open_low=True, unit="s"),
        "end_margin": _f(0.0, None, open_low=True, unit="m"),
    },
    "sensors": {
        "navigation": Key("bool"),
        "noise": Key("bool"),
        "gyro_bias_degps": _f(-10.0, 10.0, unit="deg/s"),
    },
    "avoidance": {},  # filled from the replanner's DEFAULT_PARAMS (see _avoidance_keys)
    "obstacles": {
        "circle": Key("row", columns=(3,), unit="m"),
        "polygon": Key("points", columns=(2,), min_rows=3, unit="m"),
        "map": Key("choice", choices=lambda: _builtin_maps()),
        "image": Key("str"),
        "resolution": _f(0.0, None, open_low=True, unit="m/px"),
        "origin": Key("row", columns=(2,), unit="m"),
        "name": Key("str"),
    },
}


def _builtin_maps() -> tuple[str, ...]:
    from amsv_blocks.avoidance.maps import BUILTIN_MAPS

    return tuple(sorted(BUILTIN_MAPS))


def _avoidance_keys() -> dict[str, Key]:
    """The ``[avoidance]`` keys: the replanner's parameters, radians shown in degrees."""
    from amsv_blocks.avoidance.replan import DEFAULT_PARAMS

    keys = {}
    for k, v in DEFAULT_PARAMS.items():
        if k == "delta_max":
            keys["delta_max_deg"] = _f(0.0, 90.0, open_low=True, unit="deg")
        elif isinstance(v, int):
            keys[k] = Key("int", 0, None)
        else:
            keys[k] = _f(0.0, None)
    return keys


class _Where:
    """The place of a value in the file, for messages: ``route.toml: [run] dt``."""

    def __init__(self, source: str):
        self.source = source

    def error(self, key: str, value: Any, why: str) -> ScenarioFileError:
        return ScenarioFileError(f"{self.source}: {key} = {_show(value)}: {why}")


def _show(value: Any) -> str:
    text = repr(value) if not isinstance(value, str) else f'"{value}"'
    return text if len(text) <= 60 else text[:57] + "..."


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_range(where: _Where, name: str, v: float, spec: Key):
    if not math.isfinite(v):
        raise where.error(name, v, "must be finite")
    lo_bad = spec.low is not None and (v < spec.low or (spec.open_low and v == spec.low))
    hi_bad = spec.high is not None and (v > spec.high or (spec.open_high and v == spec.high))
    if lo_bad or hi_bad:
        lo = "-inf" if spec.low is None else f"{spec.low:g}"
        hi = "inf" if spec.high is None else f"{spec.high:g}"
        br = ("(" if spec.open_low else "[") + f"{lo}, {hi}" + (")" if spec.open_high or spec.high is None else "]")
        unit = f" {spec.unit}" if spec.unit else ""
        raise where.error(name, v, f"out of range, must lie in {br}{unit}")


def _check_value(where: _Where, name: str, v: Any, spec: Key) -> Any:
    """Type- and range-check one value; return it in its Python form."""
    if spec.kind == "float":
        if not _is_number(v):
            raise where.error(name, v, f"must be a number ({spec.unit or 'dimensionless'})")
        _check_range(where, name, float(v), spec)
        return float(v)
    if spec.kind == "int":
        if not (isinstance(v, int) and not isinstance(v, bool)):
            raise where.error(name, v, "must be an integer")
        _check_range(where, name, v, spec)
        return int(v)
    if spec.kind == "bool":
        if not isinstance(v, bool):
            raise where.error(name, v, "must be true or false")
        return v
    if spec.kind == "str":
        if not isinstance(v, str) or not v:
            raise where.error(name, v, "must be a non-empty string")
        return v
    if spec.kind == "choice":
        choices = spec.choices() if callable(spec.choices) else spec.choices
        if v not in choices:
            raise where.error(name, v, f"must be one of {', '.join(repr(c) for c in choices)}")
        return v
    if spec.kind in ("points", "row"):
        return _check_points(where, name, v, spec)
    raise AssertionError(spec.kind)  # pragma: no cover - schema error


def _check_points(where: _Where, name: str, v: Any, spec: Key) -> list:
    """A list of rows of numbers (``"points"``) or one row (``"row"``)."""
    what = " or ".join(str(n) for n in spec.columns)
    if spec.kind == "row":
        if not isinstance(v, list) or len(v) not in spec.columns or not all(_is_number(c) for c in v):
            raise where.error(name, v, f"must be a list of {what} numbers ({spec.unit})")
        if not all(math.isfinite(c) for c in v):
            raise where.error(name, v, "must be finite")
        return [float(c) for c in v]
    if not isinstance(v, list) or not v or not all(isinstance(r, list) for r in v):
        raise where.error(name, v, f"must be a list of rows, each of {what} numbers ({spec.unit})")
    if len(v) < spec.min_rows:
        raise where.error(name, v, f"needs at least {spec.min_rows} rows, got {len(v)}")
    return [_check_points(where, f"{name}[{i}]", row, dataclasses.replace(spec, kind="row"))
            for i, row in enumerate(v)]


# ----------------------------------------------------------------------------------------------
# the parsed file
# ----------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class ScenarioFile:
    """A validated scenario file: the :class:`~amsv_blocks.systems.scenario.Scenario` and the rest.

    Attributes
    ----------
    scenario : Scenario
        The scenario: poses in radians, ship, sea, guidance law, run settings
        and the ``[guidance]`` gains in its ``params``.
    planner_options : dict
        ``plan_path`` options of ``[route]`` (``K``, ``order``, ...).
    avoidance : dict
        Replanner options (internal units: radians).
    obstacles : tuple of dict
        The ``[[obstacles]]`` tables as read (file units: metres).
    waypoints : tuple or None
        The bare waypoints the poses were made from, if the route gave waypoints.
    name, description : str
        Free text.
    source : str
        The file name (or ``"<string>"``).
    base_dir : str
        Directory that relative image names are read from.
    """

    scenario: Any
    planner_options: Mapping = dataclasses.field(default_factory=dict)
    avoidance: Mapping = dataclasses.field(default_factory=dict)
    obstacles: tuple = ()
    waypoints: tuple | None = None
    name: str = ""
    description: str = ""
    source: str = dataclasses.field(default="<string>", compare=False)
    base_dir: str = dataclasses.field(default=".", compare=False)

    @property
    def guidance(self) -> str:
        """The guidance law (``scenario.guidance``)."""
        return self.scenario.guidance

    @property
    def mass_scale(self) -> float:
        """The plant inertia factor (``scenario.mass_scale``)."""
        return float(self.scenario.mass_scale)

    @property
    def actuator_limits(self) -> bool:
        """Whether the thruster limits are on (``scenario.actuator_limits``)."""
        return bool(self.scenario.actuator_limits)

    @property
    def vessel_model(self) -> str:
        """The vessel model (``scenario.vessel_model``)."""
        return self.scenario.vessel_model

    # -- derived ---------------------------------------------------------------------
    def global_path(self):
        """The path through the route's poses, planned with the route's planner and options.

        Returns
        -------
        ReferencePath
            The planned path (obstacles not yet avoided).

        Raises
        ------
        ScenarioFileError
            The planner cannot plan the route; the message names the file.
        """
        from amsv_blocks.planning import plan_path

        try:
            return plan_path(np.asarray(self.scenario.poses, dtype=float), method=self.scenario.planner,
                             **dict(self.planner_options))
        except ValueError as exc:
            raise ScenarioFileError(f"{self.source}: [route] cannot be planned: {exc}") from None

    def obstacle_field(self):
        """The obstacles as one field for the replanner, or ``None`` without obstacles.

        Returns
        -------
        ObstacleSet or OccupancyMap or None
            Circles and polygons as an ``ObstacleSet``; a map as its ``OccupancyMap``.
        """
        from amsv_blocks.avoidance import CircleObstacle, ObstacleSet, OccupancyMap, PolygonObstacle, load_map

        if not self.obstacles:
            return None
        first = self.obstacles[0]
        if "map" in first:
            return load_map(first["map"]).map
        if "image" in first:
            img = pathlib.Path(self.base_dir) / first["image"]
            return OccupancyMap.from_image(img, first["resolution"], tuple(first.get("origin", (0.0, 0.0))),
                                           name=first.get("name", img.stem))
        items = []
        for ob in self.obstacles:
            if "circle" in ob:
                x, y, r = ob["circle"]
                items.append(CircleObstacle(x, y, r, name=ob.get("name")))
            else:
                items.append(PolygonObstacle(ob["polygon"], name=ob.get("name")))
        return ObstacleSet(items)

    def loop_params(self) -> dict:
        """The block-parameter overrides of the run (``scenario.block_params()``).

        Returns
        -------
        dict
            Keys of the loop's blocks.
        """
        return self.scenario.block_params()


@dataclasses.dataclass(frozen=True)
class PlannedRoute:
    """The route of a scenario file, planned and (with obstacles) avoided.

    Attributes
    ----------
    path : ReferencePath
        The path to follow (obstacles avoided).
    global_path : ReferencePath
        The path through the poses before avoidance.
    field : ObstacleSet or OccupancyMap or None
        The obstacles.
    replans : list
        One ``ReplanResult`` per avoidance window.
    d_safe : float or None
        Safe distance of the avoidance (m); ``None`` without obstacles.
    """

    path: Any
    global_path: Any
    field: Any = None
    replans: list = dataclasses.field(default_factory=list)
    d_safe: float | None = None


def plan_route(sf: ScenarioFile) -> PlannedRoute:
    """Plan a scenario file's route and, with obstacles, plan around them before any run.

    The route's poses are first checked to keep ``D_safe`` from every
    obstacle, then :func:`~amsv_blocks.avoidance.replan.plan_around` replans
    each conflict window by window (never across a pose).

    Parameters
    ----------
    sf : ScenarioFile
        The case.

    Returns
    -------
    PlannedRoute
        The path to follow and what it was made from.

    Raises
    ------
    ScenarioFileError
        The route cannot be planned, or not around the obstacles (the
        message names the file and the avoidance's reason).
    """
    try:  # the avoidance package's own names (older layouts keep them in its replan module)
        from amsv_blocks.avoidance import LocalReplanner, check_targets, plan_around
    except ImportError:
        from amsv_blocks.avoidance.replan import LocalReplanner, check_targets, plan_around

    global_path = sf.global_path()
    field = sf.obstacle_field()
    if field is None:
        return PlannedRoute(global_path, global_path)
    rp = LocalReplanner(dict(sf.avoidance))
    try:
        check_targets([np.asarray(p) for p in sf.scenario.poses], field, rp.d_safe)
        path, replans = plan_around(global_path, field, sf.scenario.u_cruise, replanner=rp)
    except ValueError as exc:
        reason = getattr(exc, "reason", "")
        raise ScenarioFileError(f"{sf.source}: [[obstacles]] cannot be avoided"
                                f"{' (' + reason + ')' if reason else ''}: {exc}") from None
    return PlannedRoute(path, global_path, field, list(replans), rp.d_safe)


def actuator_limits(sf: ScenarioFile) -> dict:
    """The surge-force and yaw-moment limits of a case (``inf`` when off).

    Parameters
    ----------
    sf : ScenarioFile
        The case.

    Returns
    -------
    dict
        ``{"tau_u_max": N, "tau_r_max": N m}``: the supply vessel's thrusters
        (:data:`amsv_blocks.surge.SUPPLY_TAU_U_MAX`,
        :data:`amsv_blocks.heading.SUPPLY_TAU_R_MAX`) with ``actuator_limits``,
        else the file's own values or ``inf``.
    """
    from amsv_blocks.heading import SUPPLY_TAU_R_MAX
    from amsv_blocks.surge import SUPPLY_TAU_U_MAX

    params = sf.loop_params()
    on = bool(sf.actuator_limits)
    return {"tau_u_max": float(params.get("tau_u_max", SUPPLY_TAU_U_MAX if on else math.inf)),
            "tau_r_max": float(params.get("tau_r_max", SUPPLY_TAU_R_MAX if on else math.inf))}


def run_case(sf: ScenarioFile, route: PlannedRoute | None = None, *, seed: int | None = None, vessel=None,
             params: Mapping | None = None, progress: bool = False):
    """Simulate a scenario file's case on its planned route.

    Parameters
    ----------
    sf : ScenarioFile
        The case.
    route : PlannedRoute, optional
        From :func:`plan_route` (planned here if not given).
    seed : int, optional
        Noise seed instead of the file's.
    vessel : control.InputOutputSystem, optional
        A ship of your own instead of ``[ship] model`` (the vessel signal
        contract of ``build_loop``, docs/own_ship.md).
    params : dict, optional
        Further block-parameter overrides (e.g. the controllers' nominal
        model ``m11_nom``... of your ship), applied last.
    progress : bool
        Show a progress bar over the simulated time (the run is then made in
        pieces, each starting from the last one's state: the same run, bit
        for bit).

    Returns
    -------
    RunResult
        The run, its signals by name.

    Raises
    ------
    SimulationDiverged
        The run went non-finite or ``|y_e|`` passed the guard.
    ScenarioFileError
        A route too short for its start point and end margin.
    """

    route = plan_route(sf) if route is None else route
    sc = sf.scenario
    if sc.t_final_s is None:
        run = route.path.length - sc.s0_m - sc.end_margin_m
        if run <= 10.0 * sc.dt_s * sc.u_cruise:
            raise ScenarioFileError(f"{sf.source}: the route ({route.path.length:.0f} m) is too short for "
                                    f"[run] s0 = {sc.s0_m:g} m and end_margin = {sc.end_margin_m:g} m")
        t_final = round(math.floor(run / sc.u_cruise / sc.noise_dt_s) * sc.noise_dt_s, 9)
    else:
        t_final = sc.t_final_s
    limits = {k: v for k, v in actuator_limits(sf).items() if math.isfinite(v)}
    return _run_on_path(sf, route.path, t_final=t_final, seed=seed, params={**limits, **dict(params or {})},
                        vessel=vessel, progress=progress)


def _run_on_path(sf, path, *, t_final, seed, params, vessel=None, progress=False):
    """``run_scenario``'s steps on a given path (the avoided one); the same result on the route's own."""
    import time

    from amsv_blocks.simulate import SimulationDiverged, simulate
    from amsv_blocks.systems import run as _run
    from amsv_blocks.systems.loops import build_loop

    sc = sf.scenario
    seed = sc.seed if seed is None else int(seed)
    t0 = time.perf_counter()
    block_params = {**sc.block_params(), **params}
    options = sc.loop_options()
    if vessel is not None:
        options["vessel"] = vessel
    loop = build_loop(sc.guidance, path, block_params, **options)
    T = np.arange(int(round(t_final / sc.dt_s)) + 1) * sc.dt_s
    U = _run.input_signals(sc, T, seed, {k: v for k, v in block_params.items() if k.startswith("nav_")} or None)
    X0 = _run.initial_state(loop, path, s0=sc.s0_m, y_e0=sc.y_e0_m, u0=sc.u_cruise, v0=sc.initial_sway())
    try:
        if progress:
            time_s, outputs, states = _simulate_in_pieces(simulate, loop, T, U, X0, sc.ye_guard_m, sf.source)
        else:
            resp = simulate(loop, T, U=U, X0=X0, divergence={"y_e": sc.ye_guard_m})
            time_s = np.asarray(resp.time, dtype=float)
            outputs = {n: np.asarray(resp.outputs[n], dtype=float) for n in loop.output_labels}
            states = {n: np.asarray(resp.states[n], dtype=float) for n in loop.state_labels}
    except SimulationDiverged as exc:
        exc.add_note(f"{sf.source}: loop {sc.guidance!r}, seed {seed}")
        raise
    signals = dict(outputs)
    for name, values in states.items():
        signals.setdefault(name, values)
    return _run.RunResult(sc.guidance, sc, sc.mass_scale, sc.dt_s, time_s, signals, time.perf_counter() - t0)


def _simulate_in_pieces(simulate, loop, T, U, X0, guard, label, pieces: int = 40):
    """The same fixed-step run as one ``simulate`` call, in pieces under a progress bar.

    Each piece starts from the state the last one ended in, with the inputs
    of its own samples, at a sample where the grid's step is bitwise its
    first: the RK4 steps are those of one call, and the result is the same
    bit for bit (tested).
    """
    from tqdm.auto import tqdm

    n = len(T)
    # a piece may start only where the grid's step is bitwise the first one: simulate takes
    # a piece's step from its first interval, and k * 0.05 has steps that differ in the last bit
    exact = np.flatnonzero(np.diff(T) == T[1] - T[0])
    wanted = np.linspace(0, n - 1, min(pieces, n - 1) + 1).round().astype(int)[1:-1]
    inner = exact[np.minimum(np.searchsorted(exact, wanted), len(exact) - 1)] if len(exact) else []
    edges = np.unique(np.concatenate([[0], inner, [n - 1]])).astype(int)
    out = {name: [] for name in loop.output_labels}
    st = {name: [] for name in loop.state_labels}
    x = X0
    with tqdm(total=float(T[-1]), desc=f"simulating {pathlib.Path(label).stem}", unit="s",
              bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} s [{elapsed}<{remaining}]") as bar:
        for i, (a, b) in enumerate(zip(edges[:-1], edges[1:])):
            Ui = {k: (v[a:b + 1] if np.ndim(v) else v) for k, v in U.items()}
            resp = simulate(loop, T[a:b + 1], U=Ui, X0=x, divergence={"y_e": guard})
            keep = slice(0 if i == 0 else 1, None)  # the first sample repeats the last piece's
            for name in out:
                out[name].append(np.asarray(resp.outputs[name], dtype=float)[keep])
            for name in st:
                st[name].append(np.asarray(resp.states[name], dtype=float)[keep])
            x = np.asarray(resp.states)[:, -1]
            bar.update(float(T[b] - T[a]))
    cat = {k: np.concatenate(v) for k, v in {**out, **st}.items()}
    return np.asarray(T, dtype=float), {k: cat[k] for k in out}, {k: cat[k] for k in st}


# ----------------------------------------------------------------------------------------------
# reading
# ----------------------------------------------------------------------------------------------


def load_scenario(path) -> ScenarioFile:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file.

    Returns
    -------
    ScenarioFile
        The validated case.

    Raises
    ------
    ScenarioFileError
        The file is missing, is not TOML, or has a bad table, key or value
        (the message names the file, the key and the value).
    """
    p = pathlib.Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioFileError(f"{p}: cannot read the scenario file ({exc.strerror or exc})") from None
    return parse_scenario(text, source=str(p), base_dir=str(p.parent))


def parse_scenario(data: str | Mapping, source: str = "<string>", base_dir: str = ".") -> ScenarioFile:
    """Validate a scenario given as TOML text or as the mapping ``tomllib`` gives.

    Parameters
    ----------
    data : str or Mapping
        TOML text, or the parsed tables.
    source : str
        Name used in messages (the file name).
    base_dir : str
        Directory relative ``image`` names are read from.

    Returns
    -------
    ScenarioFile
        The validated case.

    Raises
    ------
    ScenarioFileError
        A bad table, key or value; the message names the file, the key and the value.
    """
    where = _Where(source)
    if isinstance(data, str):
        try:
            doc = tomllib.loads(data)
        except tomllib.TOMLDecodeError as exc:
            raise ScenarioFileError(f"{source}: not valid TOML: {exc}") from None
    elif isinstance(data, Mapping):
        doc = dict(data)
    else:
        raise ScenarioFileError(f"{source}: a scenario is TOML text or a mapping, got {type(data).__name__}")

    tables = [t for t in SCHEMA if t]
    top = {}
    for key, value in doc.items():
        if key in SCHEMA[""]:
            top[key] = _check_value(where, key, value, SCHEMA[""][key])
        elif key not in SCHEMA:
            raise where.error(key, value if not isinstance(value, dict) else "{...}",
                              f"unknown table or key; tables are {', '.join(tables)}, keys name, description")
        elif key == "obstacles":
            if not isinstance(value, list) or not all(isinstance(o, dict) for o in value):
                raise where.error("obstacles", value, "must be an array of tables: [[obstacles]]")
        elif not isinstance(value, dict):
            raise where.error(key, value, f"must be a table: [{key}]")

    section = {}
    for table in ("route", "ship", "sea", "run", "sensors"):
        section[table] = _check_table(where, table, doc.get(table, {}), SCHEMA[table])
    section["avoidance"] = _check_table(where, "avoidance", doc.get("avoidance", {}), _avoidance_keys())
    guidance, gains = _check_guidance(where, doc.get("guidance", {}))
    obstacles = tuple(_check_obstacle(where, i, ob) for i, ob in enumerate(doc.get("obstacles", [])))
    if len(obstacles) > 1 and any("map" in o or "image" in o for o in obstacles):
        raise where.error("obstacles", "[...]", "a map or image cannot be combined with other obstacles")

    return _assemble(where, top, section, guidance, gains, obstacles, source, base_dir)


def _check_table(where: _Where, table: str, values: Mapping, keys: Mapping[str, Key]) -> dict:
    out = {}
    for key, value in values.items():
        spec = keys.get(key)
        if spec is None:
            valid = ", ".join(keys) or "none"
            raise where.error(f"[{table}] {key}", value, f"unknown key; [{table}] keys are {valid}")
        out[key] = _check_value(where, f"[{table}] {key}", value, spec)
    return out


def _check_guidance(where: _Where, values: Mapping) -> tuple[str, dict]:
    """``law``, ``rate_feedforward`` and the block gains of that law's loop."""
    from amsv_blocks.systems.loops import loop_param_keys

    fixed = SCHEMA["guidance"]
    law = _check_value(where, "[guidance] law", values.get("law", "ft-eso-los"), fixed["law"])
    known = set().union(*loop_param_keys(law, True).values())
    gains = {}
    for key, value in values.items():
        if key in fixed:
            if key != "law":
                gains[key] = _check_value(where, f"[guidance] {key}", value, fixed[key])
            continue
        if key in _SET_ELSEWHERE:
            raise where.error(f"[guidance] {key}", value, f"is set by {_SET_ELSEWHERE[key]}, not in [guidance]")
        if key not in known:
            close = sorted(k for k in known if k.lower() == key.lower() or k.lower().startswith(key.lower()[:3]))
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            raise where.error(f"[guidance] {key}", value, f"unknown key: no block of the {law} loop has it{hint}; "
                              f"keys are law, rate_feedforward and the loop's block parameters")
        if not (_is_number(value) or isinstance(value, bool)) or (_is_number(value) and not math.isfinite(value)):
            raise where.error(f"[guidance] {key}", value, "must be a finite number")
        gains[key] = value
    return law, gains


#: Block keys that have their own place in the file.
_SET_ELSEWHERE = {"hs": "[sea] hs", "current_speed": "[sea] current_speed", "current_dir": "[sea] current_dir_deg",
                  "mass_scale": "[ship] mass_scale"}


def _check_obstacle(where: _Where, i: int, ob: Mapping) -> dict:
    name = f"[[obstacles]] #{i + 1}"
    shapes = [k for k in ("circle", "polygon", "map", "image") if k in ob]
    if len(shapes) != 1:
        raise where.error(name, ob, "needs exactly one of circle = [x, y, r], polygon = [[x, y], ...], "
                          "map = \"<built-in map>\" or image = \"<file.png>\"")
    out = {}
    for key, value in ob.items():
        spec = SCHEMA["obstacles"].get(key)
        if spec is None:
            raise where.error(f"{name} {key}", value,
                              f"unknown key; obstacle keys are {', '.join(SCHEMA['obstacles'])}")
        out[key] = _check_value(where, f"{name} {key}", value, spec)
    kind = shapes[0]
    extra = {"resolution", "origin"} & set(out)
    if kind != "image" and extra:
        raise where.error(f"{name} {sorted(extra)[0]}", out[sorted(extra)[0]], "only an image obstacle takes it")
    if kind == "image" and "resolution" not in out:
        raise where.error(f"{name} image", out["image"], "an image needs resolution = <m per pixel>")
    if kind == "circle" and out["circle"][2] <= 0:
        raise where.error(f"{name} circle", ob["circle"], "the radius (third number) must be > 0")
    if kind == "polygon":
        from amsv_blocks.avoidance import PolygonObstacle

        try:
            PolygonObstacle(out["polygon"])
        except ValueError as exc:
            raise where.error(f"{name} polygon", ob["polygon"], str(exc)) from None
    return out


def _assemble(where, top, section, guidance, gains, obstacles, source, base_dir) -> ScenarioFile:
    """Turn the checked tables into a :class:`ScenarioFile` (degrees -> radians here)."""
    from amsv_blocks.planning import assign_headings

    route, ship, sea, run, sensors = (section[t] for t in ("route", "ship", "sea", "run", "sensors"))
    if ("waypoints" in route) == ("poses" in route):
        raise where.error("[route]", "{...}", "needs exactly one of waypoints = [[x, y], ...] or "
                          "poses = [[x, y, heading_deg], ...]")
    waypoints = None
    try:
        if "waypoints" in route:
            waypoints = tuple(tuple(p) for p in route["waypoints"])
            P = assign_headings(np.array(route["waypoints"]))
        else:
            rows = [list(r) + [0.0] * (4 - len(r)) for r in route["poses"]]
            P = np.array(rows, dtype=float)
            P[:, 2] = np.radians(P[:, 2])
            from amsv_blocks.planning import validate_poses

            P = validate_poses(P, "poses")
    except ValueError as exc:
        key = "waypoints" if "waypoints" in route else "poses"
        raise where.error(f"[route] {key}", route[key], str(exc)) from None
    poses = tuple(tuple(float(c) for c in row) for row in P)
    planner_options = {k: route[k] for k in ("K", "order", "min_shrink", "straight_margin", "kappa_max", "sharpness_max")
                       if k in route}
    avoidance = dict(section["avoidance"])
    if "delta_max_deg" in avoidance:
        avoidance["delta_max"] = math.radians(avoidance.pop("delta_max_deg"))
    if avoidance:
        from amsv_blocks.avoidance.replan import LocalReplanner

        try:
            LocalReplanner(avoidance)
        except (TypeError, ValueError) as exc:
            raise where.error("[avoidance]", avoidance, str(exc)) from None

    fields = {
        "poses": poses,
        "planner": route.get("planner", "algorithm1"),
        "hs_m": sea.get("hs"),
        "seed": sea.get("seed"),
        "current_speed": sea.get("current_speed"),
        "current_dir": None if "current_dir_deg" not in sea else math.radians(sea["current_dir_deg"]),
        "drift_scale": sea.get("drift_scale"),
        "u_cruise": run.get("speed"),
        "t_final_s": run.get("duration"),
        "dt_s": run.get("dt"),
        "y_e0_m": run.get("y_e0"),
        "s0_m": run.get("s0"),
        "end_margin_m": run.get("end_margin"),
        "steady_start_s": run.get("steady_start"),
        "navigation": sensors.get("navigation"),
        "sensor_noise": sensors.get("noise"),
        "gyro_bias_degps": sensors.get("gyro_bias_degps"),
        "rate_feedforward": gains.pop("rate_feedforward", None),
        "guidance": guidance,
        "mass_scale": ship.get("mass_scale"),
        "actuator_limits": ship.get("actuator_limits"),
        "vessel_model": ship.get("model"),
    }
    if "steady_start" not in run and run.get("duration") is not None:
        from amsv_blocks.systems.scenario import PAPER_SCENARIO

        fields["steady_start_s"] = min(PAPER_SCENARIO.steady_start_s, 0.5 * run["duration"])
    scenario = _make_scenario(where, {k: v for k, v in fields.items() if v is not None}, gains)
    return ScenarioFile(
        scenario=scenario,
        planner_options=planner_options,
        avoidance=avoidance,
        obstacles=obstacles,
        waypoints=waypoints,
        name=top.get("name", ""),
        description=top.get("description", ""),
        source=source,
        base_dir=base_dir,
    )


#: Scenario field -> the file key it comes from (for messages).
_FIELD_KEYS = {
    "poses": "[route] poses", "planner": "[route] planner", "hs_m": "[sea] hs", "seed": "[sea] seed",
    "current_speed": "[sea] current_speed", "current_dir": "[sea] current_dir_deg",
    "drift_scale": "[sea] drift_scale", "u_cruise": "[run] speed", "t_final_s": "[run] duration",
    "dt_s": "[run] dt", "y_e0_m": "[run] y_e0", "s0_m": "[run] s0", "end_margin_m": "[run] end_margin",
    "steady_start_s": "[run] steady_start", "navigation": "[sensors] navigation",
    "sensor_noise": "[sensors] noise", "gyro_bias_degps": "[sensors] gyro_bias_degps",
    "rate_feedforward": "[guidance] rate_feedforward", "mass_scale": "[ship] mass_scale",
    "actuator_limits": "[ship] actuator_limits", "vessel_model": "[ship] model", "guidance": "[guidance] law",
}  # fmt: skip


def _make_scenario(where: _Where, fields: dict, gains: dict):
    """The Scenario of the paper with the file's fields and gains (``params``) replaced."""
    import re

    from amsv_blocks.systems.scenario import PAPER_SCENARIO

    try:
        scenario = dataclasses.replace(PAPER_SCENARIO, **fields)
        if gains:
            scenario = scenario.with_params(**gains)
    except ValueError as exc:
        text = str(exc)
        named = [f for f in _FIELD_KEYS if re.search(rf"\b{f}\b", text)]
        given = [f for f in named if f in fields] or named
        if given:
            raise where.error(_FIELD_KEYS[given[0]], fields.get(given[0]), text) from None
        raise ScenarioFileError(f"{where.source}: [guidance] {text}") from None
    return scenario


# ----------------------------------------------------------------------------------------------
# writing
# ----------------------------------------------------------------------------------------------


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return "inf" if v > 0 else ("-inf" if v < 0 else "nan")
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} to TOML")


def scenario_to_toml(sf: ScenarioFile) -> str:
    """The TOML text of a scenario file (every setting written out, angles in degrees).

    Parameters
    ----------
    sf : ScenarioFile
        The case, e.g. from :func:`load_scenario` or :meth:`ScenarioFile` built in Python.

    Returns
    -------
    str
        TOML that :func:`parse_scenario` reads back to an equal ``ScenarioFile``.
    """
    sc = sf.scenario
    lines = []
    if sf.name:
        lines.append(f"name = {_toml_value(sf.name)}")
    if sf.description:
        lines.append(f"description = {_toml_value(sf.description)}")

    def table(title, items):
        items = [(k, v) for k, v in items if v is not None]
        if items:
            lines.extend(["", f"[{title}]"] + [f"{k} = {_toml_value(v)}" for k, v in items])

    if sf.waypoints is not None:
        route = [("waypoints", [list(p) for p in sf.waypoints])]
    else:
        route = [("poses", [[p[0], p[1], math.degrees(p[2])] + ([p[3]] if p[3] else []) for p in sc.poses])]
    table("route", route + [("planner", sc.planner)] + list(dict(sf.planner_options).items()))
    table("ship", [("model", sf.vessel_model), ("mass_scale", float(sf.mass_scale)),
                   ("actuator_limits", bool(sf.actuator_limits))])
    table("sea", [("hs", float(sc.hs_m)), ("seed", int(sc.seed)), ("current_speed", float(sc.current_speed)),
                  ("current_dir_deg", math.degrees(sc.current_dir)), ("drift_scale", float(sc.drift_scale))])
    # the gains of this law's loop (another law's keys, e.g. Delta for ALOS, would be refused)
    from amsv_blocks.systems.loops import loop_param_keys

    known = set().union(*loop_param_keys(sf.guidance, True).values())
    gains = sorted((k, v) for k, v in dict(sc.params).items() if k in known)
    table("guidance", [("law", sf.guidance), ("rate_feedforward", bool(sc.rate_feedforward))] + gains)
    table("run", [("speed", float(sc.u_cruise)), ("duration", sc.t_final_s), ("dt", float(sc.dt_s)),
                  ("y_e0", float(sc.y_e0_m)), ("s0", float(sc.s0_m)), ("steady_start", float(sc.steady_start_s)),
                  ("end_margin", float(sc.end_margin_m))])
    table("sensors", [("navigation", bool(sc.navigation)), ("noise", bool(sc.sensor_noise)),
                      ("gyro_bias_degps", float(sc.gyro_bias_degps))])
    avoid = dict(sf.avoidance)
    if "delta_max" in avoid:
        avoid["delta_max_deg"] = math.degrees(avoid.pop("delta_max"))
    table("avoidance", sorted(avoid.items()))
    for ob in sf.obstacles:
        lines.extend(["", "[[obstacles]]"] + [f"{k} = {_toml_value(v)}" for k, v in ob.items()])
    return "\n".join(lines).lstrip("\n") + "\n"


def dump_scenario(sf: ScenarioFile, path) -> pathlib.Path:
    """Write a scenario file.

    Parameters
    ----------
    sf : ScenarioFile
        The case.
    path : str or os.PathLike
        The TOML file to write.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    p = pathlib.Path(path)
    p.write_text(scenario_to_toml(sf), encoding="utf-8")
    return p


# ----------------------------------------------------------------------------------------------
# the shipped files
# ----------------------------------------------------------------------------------------------


def scenario_files() -> dict[str, pathlib.Path]:
    """The scenario files shipped with the package, by name (``paper``, ``avoidance``, ``coast``, ...).

    Returns
    -------
    dict
        Name -> path of the file inside the installed package.
    """
    from importlib import resources

    root = resources.files("amsv_blocks") / "data" / "scenarios"
    return {p.name[:-5]: pathlib.Path(str(p)) for p in sorted(root.iterdir(), key=lambda q: q.name)
            if p.name.endswith(".toml")}


def builtin_scenario(name: str) -> ScenarioFile:
    """Load a shipped scenario file by name.

    Parameters
    ----------
    name : str
        One of :func:`scenario_files`.

    Returns
    -------
    ScenarioFile
        The validated case.

    Raises
    ------
    ValueError
        An unknown name (the message lists the shipped ones).
    """
    files = scenario_files()
    if name not in files:
        raise ValueError(f"unknown scenario {name!r}; shipped scenarios: {', '.join(files)}")
    return load_scenario(files[name])
