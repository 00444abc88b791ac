"""A scenario file's case: its route planned (and avoided), its loop built and simulated.

``plan_route`` plans the route of a
``ScenarioFile`` through its poses and,
with obstacles, around them; ``run_case`` builds the file's loop on that
path and simulates it (``run_scenario`` on the avoided path), with a
progress bar on request.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from amsv_blocks.scenario_schema import ScenarioFile, ScenarioFileError
from amsv_blocks.simulate import SimulationDiverged

from .run import run_scenario

__all__ = ["PlannedRoute", "plan_route", "actuator_limits", "run_case"]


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
    obstacle, then ``plan_around`` replans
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
        (``amsv_blocks.surge.SUPPLY_TAU_U_MAX``,
        ``amsv_blocks.heading.SUPPLY_TAU_R_MAX``) with ``actuator_limits``,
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
        From ``plan_route`` (planned here if not given).
    seed : int, optional
        Noise seed instead of the file's.
    vessel : control.InputOutputSystem, optional
        A ship of your own instead of ``[ship] model`` (the vessel signal
        contract of ``build_loop``, docs/own_ship.md).
    params : dict, optional
        Further block-parameter overrides (e.g. the controllers' nominal
        model ``m11_nom``... of your ship), applied last.
    progress : bool
        Show a progress bar over the simulated time (``simulate``'s own:
        the same run, bit for bit).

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
    try:
        return run_scenario(sc.guidance, sc, t_final=t_final, seed=seed, params={**limits, **dict(params or {})},
                            path=route.path, vessel=vessel, progress=progress)
    except SimulationDiverged as exc:
        exc.add_note(f"{sf.source}")
        raise
