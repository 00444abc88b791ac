"""The scenario file's schema and its validation: tables, keys, types, ranges, and the parsed case.

``SCHEMA`` lists every table and key of the format as ``Field`` records:
the scenario's own fields come from the one field table
``amsv_blocks.systems.scenario_fields.SCENARIO_FIELDS`` (their ``table`` and
``key``); the keys of the file alone (the top level's free text, bare
waypoints and the planner's options, the receiver's figures, the obstacles,
the replanner's options) are added here. ``check_value`` checks a value
against its ``Field`` and raises a ``ScenarioFileError`` naming the file,
the key and the value; ``doc_rows`` gives the rows of the docs table
(``docs/scenario_files.md``, ``markdown_table``). ``ScenarioFile`` is the
validated case that ``amsv_blocks.app.scenario_toml`` reads and writes.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
from collections.abc import Mapping
from typing import Any

import numpy as np

from amsv_blocks.systems.scenario_fields import SCENARIO_FIELDS, Field, markdown_table

__all__ = ["SCHEMA", "ScenarioFileError", "ScenarioFile", "doc_rows", "docs_table", "file_key"]


class ScenarioFileError(ValueError):
    """A scenario file that cannot be used; the message names the file, the key and the value."""


# ----------------------------------------------------------------------------------------------
# the schema
# ----------------------------------------------------------------------------------------------


def _key(key: str, kind: str, doc: str, unit: str = "", **kw) -> Field:
    """A key of the file alone (no ``Scenario`` field)."""
    return Field(None, kind, doc=doc, unit=unit, key=key, **kw)


def _planner_defaults() -> dict:
    import inspect

    from amsv_blocks.planning import plan_path

    return {k: v.default for k, v in inspect.signature(plan_path).parameters.items()
            if v.default is not inspect.Parameter.empty}


_PLAN = _planner_defaults()

#: Keys of the file alone, per table: (keys before the table's scenario fields, keys after them).
_FILE_ONLY: dict[str, tuple[tuple[Field, ...], tuple[Field, ...]]] = {
    "": ((_key("name", "str", "free text, used in titles", default_doc="none"),
          _key("description", "str", "free text", default_doc="none")), ()),
    "route": (
        (_key("waypoints", "points", "bare waypoints; headings by step 1 of Algorithm 1 (`assign_headings`: the "
              "bisector of the two legs)", "m", min_rows=2, default_doc="one of `waypoints` / `poses`"),),
        (_key("K", "float", "joint distance per radian of heading change (`plan_path`)", "m/rad", low=0.0,
              open_low=True, default=_PLAN["K"]),
         _key("order", "int", "order of the joint spirals", low=3, high=7, default=_PLAN["order"]),
         _key("min_shrink", "float", "smallest shrink factor of a joint", low=0.0, high=1.0, open_low=True,
              default=_PLAN["min_shrink"]),
         _key("straight_margin", "float", "share of a leg kept straight", low=0.0, high=1.0, open_high=True,
              default=_PLAN["straight_margin"]),
         _key("kappa_max", "float", "curvature bound the ship can hold (`plan_path`)", "1/m", low=0.0,
              open_low=True, default_doc="with `[ship] actuator_limits`, what the ship holds at `[run] speed`; "
                                         "without, none"),
         _key("sharpness_max", "float", "bound on the curvature's rate along the path", "1/m^2", low=0.0,
              open_low=True, default_doc="none")),
    ),
    "sensors": ((), (
        _key("gnss_sigma_m", "float", "the receiver's white error per fix and axis", "m", low=0.0, high=100.0,
             default_doc="the `position` level's"),
        _key("gnss_rate_hz", "float", "the receiver's fix rate", "Hz", low=0.0, high=100.0, open_low=True,
             default_doc="the `position` level's"),
        _key("gnss_latency_s", "float", "age of a fix when it is reported", "s", low=0.0, high=10.0,
             default_doc="the `position` level's"),
    )),
    "obstacles": ((
        _key("circle", "row", "a circle `[x, y, r]`", "m", columns=(3,), default_doc="none"),
        _key("polygon", "points", "a simple polygon", "m", min_rows=3),
        _key("map", "choice", "a built-in map", choices=lambda: _builtin_maps()),
        _key("image", "str", "a PNG beside the file (white water, black land), with `resolution` and `origin`"),
        _key("resolution", "float", "an image's metres per pixel", "m/px", low=0.0, open_low=True),
        _key("origin", "row", "an image's lower-left corner `[x, y]`", "m", columns=(2,)),
        _key("name", "str", "text, used in messages"),
    ), ()),
}

#: The tables of the file in order.
TABLES = ("", "route", "ship", "sea", "guidance", "run", "sensors", "faults", "avoidance", "obstacles")
#: The tables of plain keys (checked by ``check_table``; ``[guidance]`` also takes block parameters).
PLAIN_TABLES = ("route", "ship", "sea", "run", "sensors")
#: ``[route]`` keys that are ``plan_path`` options, and ``[sensors]`` keys that are receiver parameters.
PLANNER_KEYS = tuple(f.key for f in _FILE_ONLY["route"][1])
GNSS_FILE_KEYS = tuple(f.key for f in _FILE_ONLY["sensors"][1])


def _schema() -> dict[str, dict[str, Field]]:
    out = {}
    for table in TABLES:
        before, after = _FILE_ONLY.get(table, ((), ()))
        own = tuple(f for f in SCENARIO_FIELDS if f.table == table and f.key is not None)
        out[table] = {f.key: f for f in (*before, *own, *after)}
    return out


#: Table -> key -> ``Field``. ``guidance`` also takes any block parameter of its loop;
#: ``faults`` and ``obstacles`` are arrays of tables; ``avoidance`` is filled from the
#: replanner's ``DEFAULT_PARAMS`` (``avoidance_keys``).
SCHEMA: dict[str, dict[str, Field]] = _schema()


def file_key(name: str) -> str:
    """Where the file sets a ``Scenario`` field: ``"[run] dt"``.

    Parameters
    ----------
    name : str
        A ``Scenario`` field.

    Returns
    -------
    str
        ``[table] key`` (``[[faults]]``, ``[guidance]`` for the gains); the
        field's name for one the file does not hold.
    """
    f = next((f for f in SCENARIO_FIELDS if f.name == name), None)
    if f is None or f.table is None:
        return name
    if f.table == "faults":
        return "[[faults]]"
    return f"[{f.table}] {f.key}" if f.key else f"[{f.table}]"


def doc_rows() -> list[tuple[str, str, Field]]:
    """The rows of the docs' key table: ``(table, key cell, field)`` for every key of the file.

    Returns
    -------
    list of (str, str, Field)
        In the file's order; ``[guidance]`` ends with the block parameters,
        ``[[faults]]`` and ``[avoidance]`` are one row each.
    """
    rows = []
    for table in TABLES:
        if table == "faults":
            rows.append((table, "(array of tables)", _key("", "faults", "one table per fault: `kind`, `start`, "
                                                          "`duration` (s) and the kind's magnitudes (`docs/faults.md`)",
                                                          default_doc="none")))
        elif table == "avoidance":
            rows.append((table, "the replanner's options", _key(
                "", "float", "`D_safe` (m), `lateral_max` (m), ..., `delta_max_deg` (deg); > 0",
                default_doc="`amsv_blocks.avoidance.replan.DEFAULT_PARAMS`")))
        else:
            rows.extend((table, f"`{f.key}`", f) for f in SCHEMA[table].values())
        if table == "guidance":
            rows.append((table, "any block parameter of that loop",
                         next(f for f in SCENARIO_FIELDS if f.kind == "params")))
    return rows


def docs_table() -> str:
    """The Markdown key table of ``docs/scenario_files.md`` (a test compares the page with it).

    Returns
    -------
    str
    """
    return markdown_table(doc_rows())


def check_fault_tables(where: FileLocation, value: Any) -> tuple:
    """The ``[[faults]]`` array: each ``kind``, ``start``, ``duration`` (s) and the kind's magnitude keys.

    Parameters
    ----------
    where : FileLocation
        The file, for messages.
    value : Any
        The parsed array.

    Returns
    -------
    tuple of Fault
        ``amsv_blocks.faults.Fault`` entries.

    Raises
    ------
    ScenarioFileError
        Not an array of tables, or a bad entry (named with its index).
    """
    from amsv_blocks.faults import check_faults

    if not isinstance(value, list) or not all(isinstance(f, dict) for f in value):
        raise where.error("faults", value, "must be an array of tables: [[faults]] kind = ..., start = ..., duration = ...")
    for i, f in enumerate(value):
        try:
            check_faults([f])
        except ValueError as exc:
            raise where.error(f"faults[{i}]", f, str(exc)) from None
    try:
        return check_faults(value)
    except ValueError as exc:
        raise where.error("faults", "[...]", str(exc)) from None


def _builtin_maps() -> tuple[str, ...]:
    from amsv_blocks.avoidance.maps import BUILTIN_MAPS

    return tuple(sorted(BUILTIN_MAPS))


def avoidance_keys() -> dict[str, Field]:
    """The ``[avoidance]`` keys: the replanner's parameters, radians shown in degrees."""
    from amsv_blocks.avoidance.replan import DEFAULT_PARAMS

    keys = {}
    for k, v in DEFAULT_PARAMS.items():
        if k == "delta_max":
            keys["delta_max_deg"] = _key("delta_max_deg", "float", "", "deg", low=0.0, high=90.0, open_low=True)
        elif isinstance(v, int):
            keys[k] = _key(k, "int", "", low=0)
        else:
            keys[k] = _key(k, "float", "", low=0.0)
    return keys


class FileLocation:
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


def check_value(where: FileLocation, name: str, v: Any, spec: Field) -> Any:
    """Type- and range-check one value against its ``Field``; return it in its Python form (file units)."""
    why = spec.problem(v)
    if why is not None:
        raise where.error(name, v, why)
    if spec.kind == "float":
        return float(v)
    if spec.kind in ("points", "poses"):
        row = dataclasses.replace(spec, kind="row")
        return [check_value(where, f"{name}[{i}]", r, row) for i, r in enumerate(v)]
    if spec.kind == "row":
        return [float(c) for c in v]
    return v


def check_table(where: FileLocation, table: str, values: Mapping, keys: Mapping[str, Field]) -> dict:
    out = {}
    for key, value in values.items():
        spec = keys.get(key)
        if spec is None:
            valid = ", ".join(keys) or "none"
            raise where.error(f"[{table}] {key}", value, f"unknown key; [{table}] keys are {valid}")
        out[key] = check_value(where, f"[{table}] {key}", value, spec)
    return out


def check_guidance_name(where: FileLocation, values: Mapping) -> tuple[str, dict]:
    """``law``, ``rate_feedforward``, ``heading`` and the block gains of that law's loop (either heading loop's)."""
    from amsv_blocks.systems.loops import HEADING_OPTIONS, loop_param_keys

    fixed = SCHEMA["guidance"]
    law = check_value(where, "[guidance] law", values.get("law", fixed["law"].default), fixed["law"])
    known = set().union(*(set().union(*loop_param_keys(law, True, heading=h).values()) for h in HEADING_OPTIONS))
    gains = {}
    for key, value in values.items():
        if key in fixed:
            if key != "law":
                gains[key] = check_value(where, f"[guidance] {key}", value, fixed[key])
            continue
        if key in _SET_ELSEWHERE:
            raise where.error(f"[guidance] {key}", value, f"is set by {_SET_ELSEWHERE[key]}, not in [guidance]")
        if key not in known:
            close = sorted(k for k in known if k.lower() == key.lower() or k.lower().startswith(key.lower()[:3]))
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            raise where.error(f"[guidance] {key}", value, f"unknown key: no block of the {law} loop has it{hint}; "
                              f"keys are {', '.join(fixed)} and the loop's block parameters")
        if not (_is_number(value) or isinstance(value, bool)) or (_is_number(value) and not math.isfinite(value)):
            raise where.error(f"[guidance] {key}", value, "must be a finite number")
        gains[key] = value
    return law, gains


#: Block keys that have their own place in the file (a field's ``block_key``).
_SET_ELSEWHERE = {f.block_key: file_key(f.name) for f in SCENARIO_FIELDS if f.block_key}


def check_obstacle(where: FileLocation, i: int, ob: Mapping) -> dict:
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
        out[key] = check_value(where, f"{name} {key}", value, spec)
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


# ----------------------------------------------------------------------------------------------
# the parsed file
# ----------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class ScenarioFile:
    """A validated scenario file: the ``Scenario`` and the rest.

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
    steady_start_auto : bool
        The file gave neither ``[run] steady_start`` nor ``duration``: the
        steady-state window then starts at ``min(600 s, half the run)`` once
        the route, and so the run's length, is known (``steady_start``).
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
    steady_start_auto: bool = False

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

    def steady_start(self, t_final: float) -> float:
        """Start of the steady-state metrics window of a run ``t_final`` seconds long.

        Parameters
        ----------
        t_final : float
            The run's length (s).

        Returns
        -------
        float
            ``[run] steady_start`` as given (or set from ``duration``), or
            with ``steady_start_auto`` ``min(600 s, t_final / 2)``.
        """
        if self.steady_start_auto:
            from amsv_blocks.systems.scenario import PAPER_SCENARIO

            return min(PAPER_SCENARIO.steady_start_s, 0.5 * float(t_final))
        return float(self.scenario.steady_start_s)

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

        opts = dict(self.planner_options)
        # With the thrusters' limits and no [route] kappa_max: the turns the ship can hold at the run's speed.
        auto = "kappa_max" not in opts and self.scenario.actuator_limits
        if auto:
            opts["kappa_max"] = self.scenario.route_kappa_max()
        try:
            return plan_path(np.asarray(self.scenario.poses, dtype=float), method=self.scenario.planner, **opts)
        except ValueError as exc:
            hint = ""
            if auto:
                from amsv_blocks.systems.scenario import route_hint

                sc = self.scenario
                hint = "; [ship] actuator_limits: " + route_hint(tuple(map(tuple, sc.poses)), sc.planner, sc.u_cruise,
                                                                  sc.hs_m).replace("set kappa_max", "set [route] kappa_max")
            raise ScenarioFileError(f"{self.source}: [route] cannot be planned: {exc}{hint}") from None

    def obstacle_field(self):
        """The obstacles as one field for the replanner, or ``None`` without obstacles.

        Returns
        -------
        ObstacleSet or OccupancyMap or None
            Circles and polygons as an ``ObstacleSet``; a map as its ``OccupancyMap``.

        Raises
        ------
        ScenarioFileError
            An image that is missing or cannot be read as an image.
        """
        from amsv_blocks.avoidance import CircleObstacle, ObstacleSet, OccupancyMap, PolygonObstacle, load_map

        if not self.obstacles:
            return None
        first = self.obstacles[0]
        if "map" in first:
            return load_map(first["map"]).map
        if "image" in first:
            img = pathlib.Path(self.base_dir) / first["image"]
            try:
                return OccupancyMap.from_image(img, first["resolution"], tuple(first.get("origin", (0.0, 0.0))),
                                               name=first.get("name", img.stem))
            except FileNotFoundError:
                raise ScenarioFileError(f'{self.source}: [[obstacles]] #1 image = "{first["image"]}": '
                                        f"no such file ({img})") from None
            except (OSError, SyntaxError, ValueError) as exc:  # PIL: unreadable, not an image, ...
                raise ScenarioFileError(f'{self.source}: [[obstacles]] #1 image = "{first["image"]}": '
                                        f"cannot be read as an image ({type(exc).__name__}: {exc})") from None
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
