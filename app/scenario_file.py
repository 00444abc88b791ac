"""Scenario files: a whole case (route, ship, sea, guidance, run, obstacles) in one TOML file.

A scenario file is read with the standard library's ``tomllib`` and
validated **as a whole** before anything is planned or simulated: an unknown
table or key, a value of the wrong type or out of range is a
``ScenarioFileError`` (a ``ValueError``) naming the file, the key and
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
    (``assign_headings``): the first and last
    along the first and last legs, every interior one along the bisector of
    its two legs. ``planner`` (``"algorithm1"`` or ``"direct"``; the
    paper's ``"algorithm1"``) and its options ``K`` (m/rad), ``order``,
    ``min_shrink``, ``straight_margin``, ``kappa_max`` (1/m) and
    ``sharpness_max`` (1/m^2), the curvature bounds the ship can hold
    (``plan_path``).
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
    ``amsv_blocks.avoidance.replan.DEFAULT_PARAMS``).
``[[obstacles]]``
    One table per obstacle, with exactly one of ``circle = [x, y, r]`` (m),
    ``polygon = [[x, y], ...]`` (m, at least three vertices), ``map =
    "coast"`` (a built-in map: ``coast``, ``island``, ``reef``) or ``image =
    "file.png"`` (white water, black land; relative to the scenario file) with
    ``resolution`` (m per pixel) and ``origin = [x, y]`` (m); and an optional
    ``name``. A map cannot be combined with other obstacles.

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

from amsv_blocks.app.scenario_schema import SCHEMA, Key, ScenarioFile, ScenarioFileError, guidance_laws, vessel_models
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
    "Key",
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
    "vessel_models",
    "guidance_laws",
    "scenario_files",
    "builtin_scenario",
]
