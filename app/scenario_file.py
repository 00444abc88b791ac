"""Scenario files: a whole case (route, ship, sea, guidance, run, obstacles) in one TOML file.

A scenario file is read with the standard library's ``tomllib`` and
validated **as a whole** before anything is planned or simulated: an unknown
table or key, a value of the wrong type or out of range is a
``ScenarioFileError`` (a ``ValueError``) naming the file, the key and
the value, and the valid choices where there are some. Angles are in
degrees in the file (keys ending in ``_deg``, and the headings of
``route.poses``) and in radians everywhere inside.

Tables and keys
---------------
One field table, ``amsv_blocks.systems.scenario_fields.SCENARIO_FIELDS``,
describes every setting of a scenario (its file table and key, unit, range,
default and meaning); the schema ``SCHEMA`` adds the keys of the file alone
(planner options, obstacles, the replanner's options). The table of
``docs/scenario_files.md`` is made from them (``docs_table``). Whatever a
file leaves out is the default of that table.

The schema is the dictionary ``SCHEMA``; ``load_scenario`` reads a
file, ``parse_scenario`` a TOML string or a mapping, and
``dump_scenario`` / ``scenario_to_toml`` write one back (a loaded
file round-trips: ``parse_scenario(scenario_to_toml(sf)) == sf``).

This module gathers the names of three, each of one job:
``amsv_blocks.app.scenario_schema`` (the schema, its checks and the
``ScenarioFile``), ``amsv_blocks.app.scenario_toml`` (reading and writing
TOML, the shipped files) and ``amsv_blocks.app.case`` (planning a
file's route and running its case).
"""

from __future__ import annotations

from amsv_blocks.app.scenario_schema import SCHEMA, ScenarioFile, ScenarioFileError, docs_table
from amsv_blocks.app.scenario_toml import (
    builtin_scenario,
    dump_scenario,
    load_scenario,
    parse_scenario,
    scenario_files,
    scenario_hash,
    scenario_to_toml,
)
from amsv_blocks.app.case import CaseCheck, PlannedRoute, check_case, plan_route, run_case

__all__ = [
    "SCHEMA",
    "docs_table",
    "ScenarioFileError",
    "ScenarioFile",
    "load_scenario",
    "parse_scenario",
    "scenario_to_toml",
    "scenario_hash",
    "dump_scenario",
    "PlannedRoute",
    "plan_route",
    "run_case",
    "check_case",
    "CaseCheck",
    "scenario_files",
    "builtin_scenario",
]
