"""The scenario file's schema and its validation: tables, keys, types, ranges, and the parsed case.

``SCHEMA`` lists every table and key of the format
(``amsv_blocks.app.scenario_file`` describes them with their units and
defaults); the ``_check_*`` functions type- and range-check a value against
its ``Key`` and raise a ``ScenarioFileError`` naming the file, the
key and the value. ``ScenarioFile`` is the validated case that
``amsv_blocks.app.scenario_toml`` reads and writes.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["SCHEMA", "Key", "ScenarioFileError", "ScenarioFile", "vessel_models", "guidance_laws"]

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
    why : str
        Where the range comes from (added to an out-of-range message).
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
    why: str = ""


def _f(low=None, high=None, open_low=False, open_high=False, unit="", why=""):
    return Key("float", low, high, open_low, open_high, unit=unit, why=why)


#: Table -> key -> ``Key``. ``guidance`` also takes any block parameter of its loop;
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
        "hs": _f(0.0, 14.0, open_low=True, unit="m",
                 why="the top of the WMO sea-state code, sea state 9 'phenomenal': the linear wave loads and "
                     "the low-speed vessel model mean nothing beyond it"),
        "seed": Key("int", 0, 2**32 - 1),
        "current_speed": _f(0.0, 5.0, unit="m/s", why="and below [run] speed"),
        "current_dir_deg": _f(-360.0, 360.0, unit="deg"),
        "drift_scale": _f(0.0, 100.0),
    },
    "guidance": {
        "law": Key("choice", choices=guidance_laws),
        "rate_feedforward": Key("bool"),
        "heading": Key("choice", choices=("paper", "actuator")),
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
        "position": Key("choice", choices=("ideal", "gnss", "rtk")),
        "gnss_sigma_m": _f(0.0, 100.0, unit="m"),
        "gnss_rate_hz": _f(0.0, 100.0, open_low=True, unit="Hz"),
        "gnss_latency_s": _f(0.0, 10.0, unit="s"),
    },
    "faults": {},  # an array of tables [[faults]]: check_fault_tables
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


def check_fault_tables(where: _Where, value: Any) -> tuple:
    """The ``[[faults]]`` array: each ``kind``, ``start``, ``duration`` (s) and the kind's magnitude keys.

    Parameters
    ----------
    where : _Where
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
        why = f" ({spec.why})" if spec.why else ""
        raise where.error(name, v, f"out of range, must lie in {br}{unit}{why}")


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
    """``law``, ``rate_feedforward``, ``heading`` and the block gains of that law's loop (either heading loop's)."""
    from amsv_blocks.systems.loops import HEADING_OPTIONS, loop_param_keys

    fixed = SCHEMA["guidance"]
    law = _check_value(where, "[guidance] law", values.get("law", "ft-eso-los"), fixed["law"])
    known = set().union(*(set().union(*loop_param_keys(law, True, heading=h).values()) for h in HEADING_OPTIONS))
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
                              f"keys are law, rate_feedforward, heading and the loop's block parameters")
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
