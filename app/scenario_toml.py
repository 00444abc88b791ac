"""Scenario files as TOML: read and validate (``load_scenario``, ``parse_scenario``), write back.

Reading checks the whole file against ``SCHEMA`` (made from the scenario's
field table, ``amsv_blocks.systems.scenario_fields``) before anything is
built, turns degrees into radians and bare waypoints into poses (step 1 of
Algorithm 1), and gives a ``ScenarioFile``: every field the file holds is
read by its ``Field`` (``from_file``) and written back by it (``to_file``);
``scenario_to_toml``
and ``dump_scenario`` write one with every setting spelt out, so that a
loaded file round-trips (``parse_scenario(scenario_to_toml(sf)) == sf``).
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import tomllib
from collections.abc import Mapping

import numpy as np

from amsv_blocks.app.scenario_schema import (
    GNSS_FILE_KEYS,
    PLAIN_TABLES,
    PLANNER_KEYS,
    SCHEMA,
    ScenarioFile,
    ScenarioFileError,
    avoidance_keys,
    check_guidance_name,
    check_obstacle,
    check_table,
    check_fault_tables,
    check_value,
    FileLocation,
    file_key,
)
from amsv_blocks.systems.scenario_fields import FIELDS_BY_NAME, file_fields

__all__ = ["load_scenario", "parse_scenario", "scenario_to_toml", "scenario_hash", "dump_scenario", "scenario_files",
           "builtin_scenario"]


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
    where = FileLocation(source)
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
            top[key] = check_value(where, key, value, SCHEMA[""][key])
        elif key not in SCHEMA:
            raise where.error(key, value if not isinstance(value, dict) else "{...}",
                              f"unknown table or key; tables are {', '.join(tables)}, keys name, description")
        elif key == "obstacles":
            if not isinstance(value, list) or not all(isinstance(o, dict) for o in value):
                raise where.error("obstacles", value, "must be an array of tables: [[obstacles]]")
        elif key == "faults":
            pass  # checked below (check_fault_tables)
        elif not isinstance(value, dict):
            raise where.error(key, value, f"must be a table: [{key}]")

    section = {}
    for table in PLAIN_TABLES:
        section[table] = check_table(where, table, doc.get(table, {}), SCHEMA[table])
    section["avoidance"] = check_table(where, "avoidance", doc.get("avoidance", {}), avoidance_keys())
    section["faults"] = check_fault_tables(where, doc.get("faults", []))
    guidance, gains = check_guidance_name(where, doc.get("guidance", {}))
    obstacles = tuple(check_obstacle(where, i, ob) for i, ob in enumerate(doc.get("obstacles", [])))
    if len(obstacles) > 1 and any("map" in o or "image" in o for o in obstacles):
        raise where.error("obstacles", "[...]", "a map or image cannot be combined with other obstacles")

    return _assemble(where, top, section, guidance, gains, obstacles, source, base_dir)



def _assemble(where, top, section, guidance, gains, obstacles, source, base_dir) -> ScenarioFile:
    """Turn the checked tables into a ``ScenarioFile`` (degrees -> radians here)."""
    from amsv_blocks.planning import assign_headings

    route, run, sensors = (section[t] for t in ("route", "run", "sensors"))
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
    planner_options = {k: route[k] for k in PLANNER_KEYS if k in route}
    avoidance = dict(section["avoidance"])
    if "delta_max_deg" in avoidance:
        avoidance["delta_max"] = math.radians(avoidance.pop("delta_max_deg"))
    if avoidance:
        from amsv_blocks.avoidance.replan import LocalReplanner

        try:
            LocalReplanner(avoidance)
        except (TypeError, ValueError) as exc:
            raise where.error("[avoidance]", avoidance, str(exc)) from None

    # Every field the file holds, from the field table (degrees -> radians in from_file).
    given = {table: section[table] for table in PLAIN_TABLES}
    given["guidance"] = {"law": guidance, **{k: gains.pop(k) for k in list(gains) if k in SCHEMA["guidance"]}}
    fields = {"poses": poses, "faults": section["faults"] or None}
    for table, values in given.items():
        fields.update({f.name: f.from_file(values[f.key]) for f in file_fields(table) if f.key in values})
    if "steady_start" not in run and run.get("duration") is not None:
        from amsv_blocks.systems.scenario import PAPER_SCENARIO

        fields["steady_start_s"] = min(PAPER_SCENARIO.steady_start_s, 0.5 * run["duration"])
    gains.update({k: sensors[k] for k in GNSS_FILE_KEYS if k in sensors})
    scenario = _make_scenario(where, {k: v for k, v in fields.items() if v is not None}, gains)
    return ScenarioFile(
        steady_start_auto="steady_start" not in run and run.get("duration") is None,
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


def _make_scenario(where: FileLocation, fields: dict, gains: dict):
    """The Scenario of the paper with the file's fields and gains (``params``) replaced."""
    import re

    from amsv_blocks.systems.scenario import PAPER_SCENARIO

    try:
        scenario = dataclasses.replace(PAPER_SCENARIO, **fields)
        if gains:
            scenario = scenario.with_params(**gains)
    except ValueError as exc:
        text = str(exc)
        named = [f for f, spec in FIELDS_BY_NAME.items() if spec.table and re.search(rf"\b{f}\b", text)]
        given = [f for f in named if f in fields] or named
        if given:
            raise where.error(file_key(given[0]), fields.get(given[0]), text) from None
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
        The case, e.g. from ``load_scenario`` or ``ScenarioFile`` built in Python.

    Returns
    -------
    str
        TOML that ``parse_scenario`` reads back to an equal ``ScenarioFile``.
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
    def own(name):
        """The table's fields as (key, file value); an automatic window start (no steady_start, no
        duration) stays automatic: min(600 s, half the run)."""
        return [(f.key, None if f.name == "steady_start_s" and sf.steady_start_auto else f.to_file(getattr(sc, f.name)))
                for f in file_fields(name)]

    table("route", route + own("route") + list(dict(sf.planner_options).items()))
    table("ship", own("ship"))
    table("sea", own("sea"))
    # the gains of this law's loop (another law's keys, e.g. Delta for ALOS, would be refused)
    from amsv_blocks.systems.loops import loop_param_keys

    known = set().union(*loop_param_keys(sf.guidance, True, heading=sc.heading_option()).values())
    gains = sorted((k, v) for k, v in dict(sc.params).items() if k in known)
    table("guidance", own("guidance") + gains)
    table("run", own("run"))
    params = dict(sc.params)
    table("sensors", own("sensors") + [(k, float(params[k])) for k in GNSS_FILE_KEYS if k in params])
    faults = [f.as_dict() for f in sc.faults]
    avoid = dict(sf.avoidance)
    if "delta_max" in avoid:
        avoid["delta_max_deg"] = math.degrees(avoid.pop("delta_max"))
    table("avoidance", sorted(avoid.items()))
    for ob in sf.obstacles:
        lines.extend(["", "[[obstacles]]"] + [f"{k} = {_toml_value(v)}" for k, v in ob.items()])
    for f in faults:
        lines.extend(["", "[[faults]]"] + [f"{k} = {_toml_value(v)}" for k, v in f.items()])
    return "\n".join(lines).lstrip("\n") + "\n"


def scenario_hash(sf: ScenarioFile, *, ignore_seed: bool = False) -> str:
    """The scenario's content hash: SHA-256 of its normalised TOML and of its obstacle images.

    The normalised TOML is ``scenario_to_toml`` of the case (every default
    written out, so a file and its written-out form hash alike) without the
    free-text ``name`` and ``description``; an image obstacle adds the bytes
    of its image.

    Parameters
    ----------
    sf : ScenarioFile
        The case.
    ignore_seed : bool
        Hash with the ``[sea] seed`` left out (a campaign sets the seed per row).

    Returns
    -------
    str
        64 hex digits.
    """
    import hashlib

    sc = dataclasses.replace(sf.scenario, seed=0) if ignore_seed else sf.scenario
    text = scenario_to_toml(dataclasses.replace(sf, scenario=sc, name="", description=""))
    h = hashlib.sha256(text.encode("utf-8"))
    for ob in sf.obstacles:
        if "image" in ob:
            img = pathlib.Path(sf.base_dir) / ob["image"]
            h.update(img.read_bytes() if img.is_file() else b"<missing image>")
    return h.hexdigest()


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
        One of ``scenario_files``.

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
