"""A scenario file's case: its route planned (and avoided), its loop built and simulated.

:func:`plan_route` plans the route of a
:class:`~amsv_blocks.scenario_schema.ScenarioFile` through its poses and,
with obstacles, around them; :func:`run_case` builds the file's loop on that
path and simulates it (``run_scenario``'s steps on the avoided path), with a
progress bar on request.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
from collections.abc import Mapping
from typing import Any

import numpy as np

from amsv_blocks.scenario_schema import ScenarioFile, ScenarioFileError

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
    # as run_scenario: the nav_* densities shape the sensor noise even without the filter block
    nav_params = {k: v for k, v in {**dict(sc.params), **block_params}.items() if k.startswith("nav_")}
    options = sc.loop_options()
    if not options.get("navigation"):
        block_params = {k: v for k, v in block_params.items() if not k.startswith("nav_")}
    if vessel is not None:
        options["vessel"] = vessel
    loop = build_loop(sc.guidance, path, block_params, **options)
    T = np.arange(int(round(t_final / sc.dt_s)) + 1) * sc.dt_s
    U = _run.input_signals(sc, T, seed, nav_params or None)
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
