"""A scenario file's case: its route planned (and avoided), its loop built and simulated.

``plan_route`` plans the route of a
``ScenarioFile`` through its poses and,
with obstacles, around them; ``run_case`` builds the file's loop on that
path and simulates it (``systems.run.run`` on the avoided path), with a
progress bar on request. ``check_case`` is every check a run makes
before it starts (``amsv validate`` runs it, and so does ``run_case``):
a file that validates runs.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from amsv_blocks.app.scenario_schema import ScenarioFile, ScenarioFileError
from amsv_blocks.simulate import SimulationDiverged

from amsv_blocks.systems.run import run

from amsv_blocks.systems.spec import RunSpec

__all__ = ["PlannedRoute", "plan_route", "case_spec", "run_case", "CaseCheck", "check_case",
           "route_end_time", "MEMORY_COPIES", "METRIC_SIGNALS"]

#: Peak memory of a run over the bare size of its signals (float64, every sample of every output
#: and state): the simulator's arrays, the result's signals and the table written from them.
#: Measured 2.9 on a 4000 s paper run (320,001 samples x 58 columns: 148 MB of signals, 432 MB peak).
MEMORY_COPIES = 3.0

#: The signals the metrics and figures of ``amsv run`` read.
METRIC_SIGNALS = ("y_e", "x_e", "s", "x", "y", "psi", "u", "v", "r", "beta", "beta_hat", "tau_u", "tau_r")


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
        from amsv_blocks.avoidance.clearance import check_targets
        from amsv_blocks.avoidance.replan import LocalReplanner
        from amsv_blocks.avoidance.route import plan_around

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


@dataclasses.dataclass(frozen=True)
class CaseCheck:
    """What ``check_case`` found: the route, the run's length and window, its size.

    Attributes
    ----------
    route : PlannedRoute
        The route, planned around the obstacles.
    t_final_s : float
        The run's length (s).
    steady_start_s : float
        Start of the steady-state metrics window (s).
    n_samples, n_signals : int
        Samples of the run and signals (outputs and states) kept per sample.
    memory_bytes : float
        Estimated peak memory of the run (``MEMORY_COPIES`` times its signals).
    warnings : tuple of str
        What runs but should not be trusted without a look: with the
        thrusters' limits, a route that turns tighter than the ship holds at
        its speed (``turn_warning``).
    """

    route: PlannedRoute
    t_final_s: float
    steady_start_s: float
    n_samples: int
    n_signals: int
    memory_bytes: float
    warnings: tuple = ()


def _available_memory() -> float:
    """Bytes of memory available (``MemAvailable``; the physical memory where that is unknown)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return math.inf


def _gb(n: float) -> str:
    return f"{n / 1e9:.3g} GB"


def check_case(sf: ScenarioFile, route: PlannedRoute | None = None, *, available_bytes: float | None = None) -> CaseCheck:
    """Every check a run of the case makes before it starts, without running it.

    The route is planned around the obstacles (an obstacle on a pose or an
    unreadable image is refused here), the loop is built (the blocks'
    validators check the gains), the start offset against the divergence
    guard ``ye_guard_m``, the start point and the run's length are
    checked against the route (a run that would sail past the route's end is
    refused, with the time the route takes), the steady-state window against
    ``amsv_blocks.metrics.MIN_WINDOW_S``, and the run's memory against
    what the machine has.

    Parameters
    ----------
    sf : ScenarioFile
        The case.
    route : PlannedRoute, optional
        From ``plan_route`` (planned here if not given).
    available_bytes : float, optional
        Memory the run may use (default: the machine's available memory).

    Returns
    -------
    CaseCheck

    Raises
    ------
    ScenarioFileError
        The first problem found, naming the file, the key and the value.
    """
    from amsv_blocks.metrics import MIN_WINDOW_S
    from amsv_blocks.app.scenario_schema import FileLocation

    from amsv_blocks.systems.loops import build_loop

    where = FileLocation(sf.source)
    sc = sf.scenario
    try:
        loop = build_loop(sf.guidance, sf.global_path(), sf.loop_params(), **sc.loop_options())
    except ScenarioFileError:
        raise
    except ValueError as exc:
        key = "[ship] model" if "vessel model" in str(exc) else "[guidance]"
        raise ScenarioFileError(f"{sf.source}: {key}: the loop cannot be built: {exc}") from None
    if not abs(sc.y_e0_m) < sc.ye_guard_m:
        raise where.error("[run] y_e0", sc.y_e0_m, f"starts at or beyond the divergence guard of {sc.ye_guard_m:g} m "
                          "(|y_e| past it stops a run as diverged)")
    route = plan_route(sf) if route is None else route
    length = float(route.path.length)
    if not sc.s0_m < length:
        raise where.error("[run] s0", sc.s0_m, f"lies at or past the end of the route ({length:.0f} m)")
    if sc.t_final_s is None:
        run = length - sc.s0_m - sc.end_margin_m
        if run <= 10.0 * sc.dt_s * sc.u_cruise:
            raise where.error("[run] end_margin", sc.end_margin_m,
                              f"the route ({length:.0f} m) is too short for s0 = {sc.s0_m:g} m and "
                              f"end_margin = {sc.end_margin_m:g} m")
        t_final = round(math.floor(run / sc.u_cruise / sc.noise_dt_s) * sc.noise_dt_s, 9)
    else:
        t_final = float(sc.t_final_s)
        t_route = (length - sc.s0_m) / sc.u_cruise
        if t_final > t_route:
            raise where.error("[run] duration", sc.t_final_s,
                              f"longer than the route: its {length:.0f} m from s0 = {sc.s0_m:g} m take "
                              f"{t_route:.0f} s at [run] speed = {sc.u_cruise:g} m/s, and the ship would sail on "
                              f"past its end; give at most {math.floor(t_route):.0f} s, or leave duration out "
                              f"(the run then ends end_margin = {sc.end_margin_m:g} m before the end)")
    steady = sf.steady_start(t_final)
    if t_final - steady < MIN_WINDOW_S:
        key, value = (("[run] steady_start", steady) if not sf.steady_start_auto else ("[run] duration", t_final))
        raise where.error(key, value, f"the steady-state metrics window [{steady:g}, {t_final:g}] s spans "
                          f"{max(t_final - steady, 0.0):g} s, fewer than {MIN_WINDOW_S:g} s: start it earlier "
                          "(steady_start) or run longer (duration)")
    n_signals = len(set(loop.output_labels) | set(loop.state_labels)) + 1  # + t
    n_samples = int(round(t_final / sc.dt_s)) + 1
    need = float(n_samples) * n_signals * 8.0 * MEMORY_COPIES
    avail = _available_memory() if available_bytes is None else float(available_bytes)
    if need > 0.75 * avail:
        fits = 0.75 * avail / (n_signals * 8.0 * MEMORY_COPIES) * sc.dt_s
        keep = float(n_samples) * (len(METRIC_SIGNALS) + 1) * 8.0 * MEMORY_COPIES
        fit_keep = "would fit" if keep <= 0.75 * avail else "would not fit either"
        raise where.error("[run] duration", t_final,
                          f"the run would keep {n_signals} signals x {n_samples:,} samples, about {_gb(need)} in "
                          f"memory, and {_gb(avail)} are available: give at most {math.floor(fits):.0f} s (or "
                          f"a larger dt); keeping only the {len(METRIC_SIGNALS)} signals the metrics and figures "
                          f"read (keep = {list(METRIC_SIGNALS)}) would need {_gb(keep)}, which {fit_keep}")
    warning = turn_warning(sf, route)
    return CaseCheck(route, t_final, steady, n_samples, n_signals, need, () if warning is None else (warning,))


def turn_warning(sf: ScenarioFile, route: PlannedRoute) -> str | None:
    """A warning when the route turns tighter than the ship holds with its thrusters, else None.

    With ``actuator_limits`` and the supply vessel, the route's sharpest
    turn against ``steady_turn.route_kappa_max(speed, hs)``: the largest
    steady turn within the thrusters less the sea's 2-sigma margin (the
    bound a route gets when it sets no ``[route] kappa_max``). A file's own
    ``kappa_max`` may ask for more; the loop then runs with the yaw moment
    at its limit in the turns and may lose the path there.

    Parameters
    ----------
    sf : ScenarioFile
        The case.
    route : PlannedRoute
        Its planned route.

    Returns
    -------
    str or None
    """
    sc = sf.scenario
    if not sc.actuator_limits or sc.vessel_model not in ("supply", "supply-full") or sc.mass_scale != 1.0:
        return None
    from amsv_blocks.steady_turn import route_kappa_max

    hold = route_kappa_max(sc.u_cruise, sc.hs_m)
    kappa = float(route.path.max_abs_kappa())
    if kappa <= hold * (1.0 + 1e-6):
        return None
    held = f"{1.0 / hold:.0f} m" if hold > 0.0 else "no turn at all"
    return (f"{sf.source}: [route]: the route turns at a radius of {1.0 / kappa:.0f} m, tighter than the ship holds "
            f"at [run] speed = {sc.u_cruise:g} m/s with its thrusters and the sea's margin at H1/3 = {sc.hs_m:g} m "
            f"({held}, amsv_blocks.steady_turn.route_kappa_max): expect the yaw moment at its limit and the path "
            "lost in the turns; slow down, or relax [route] kappa_max")


def route_end_time(result, path) -> float | None:
    """When a run's path parameter reached the route's end (it stops there), or ``None``.

    Parameters
    ----------
    result : RunResult
        The run (its ``s`` signal).
    path : ReferencePath
        The route it followed.

    Returns
    -------
    float or None
        The first time (s) with ``s`` within 1 mm of the path's length.
    """
    s = np.asarray(result["s"], dtype=float)
    at_end = np.nonzero(s >= float(path.length) - 1e-3)[0]
    return float(result.t[at_end[0]]) if at_end.size else None


def case_spec(sf: ScenarioFile, route: PlannedRoute | None = None, *, seed: int | None = None, vessel=None,
              params: Mapping | None = None) -> RunSpec:
    """The ``RunSpec`` of a scenario file's case on its planned route, checked.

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

    Returns
    -------
    RunSpec
        The file's law and scenario (with the run's own window), on the
        route's path, for the checked duration (the file's thruster limits
        are the scenario's).

    Raises
    ------
    ScenarioFileError
        A case ``check_case`` refuses (a route too short for its start
        point and end margin, a duration past the route's end, ...).
    """
    check = check_case(sf, route)
    route, t_final = check.route, check.t_final_s
    # the run's own window (an automatic one is known only now the route is)
    sc = dataclasses.replace(sf.scenario, steady_start_s=check.steady_start_s)
    # the file's thruster limits reach the loop through the scenario (build_loop sets them)
    return RunSpec(sc.guidance, sc, t_final=t_final, seed=seed, overrides=dict(params or {}),
                   path=route.path, vessel=vessel)


def run_case(sf: ScenarioFile, route: PlannedRoute | None = None, *, seed: int | None = None, vessel=None,
             params: Mapping | None = None, progress: bool = False):
    """``systems.run.run(case_spec(...))``: a scenario file's case simulated on its planned route.

    Parameters
    ----------
    sf : ScenarioFile
        The case.
    route : PlannedRoute, optional
        From ``plan_route`` (planned here if not given).
    seed : int, optional
        Noise seed instead of the file's (as ``case_spec``).
    vessel : control.InputOutputSystem, optional
        A ship of your own (as ``case_spec``).
    params : dict, optional
        Further block-parameter overrides (as ``case_spec``).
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
        The run went non-finite or ``|y_e|`` passed the guard (a note names the file).
    ScenarioFileError
        A case ``check_case`` refuses.
    """
    spec = case_spec(sf, route, seed=seed, vessel=vessel, params=params)
    try:
        return run(spec, progress=progress)
    except SimulationDiverged as exc:
        exc.add_note(f"{sf.source}")
        raise
