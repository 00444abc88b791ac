"""The one runner: a ``RunSpec`` says what to run, ``run`` runs it, ``run_many`` runs many.

A ``RunSpec`` (``systems.spec``) names a guidance law (or a loop built by the caller), a
``Scenario``, block-parameter overrides, a path, a seed, a start, the RK4
step, the length, the signals to keep and the decimation. ``run(spec)``
builds the loop (``systems.loops.build_loop``), sets its initial state
(``systems.start.initial_state``), draws the inputs on the one time grid
(``time_grid``, ``systems.start.input_signals``), simulates with the
fixed-step RK4 engine ``amsv_blocks.simulate.simulate`` and returns a
``RunResult`` read by name (``res["y_e"]``). A spec with ``obstacles``
runs with online replanning (``systems.online.run_online``) and returns its
``OnlineResult``.

``run_many(specs, executor=...)`` runs specs of one loop structure
(same law, options, path, grid and kept signals; gains, seeds, masses and
starts free) together in ``amsv_blocks.simulate.simulate_batch``: one
compiled kernel over threads, bit for bit the numbers ``run`` gives each
alone. The other specs run on the executor (``systems.executor``:
``"serial"``, ``"processes"``, ``"dask"``); the same seed gives the same
result whatever the executor.

Divergence: a non-finite state or output, or ``|y_e|`` beyond the scenario's
``ye_guard_m``, stops the run with ``amsv_blocks.simulate.SimulationDiverged``
whose message names the time, the signal and whose note names the loop, the
mass scale, the step and the seed.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence

import control as ct
import numpy as np

from amsv_blocks.simulate import SimulationDiverged, simulate

from .executor import EXECUTORS, map_unordered
from .loops import build_loop
from .scenario import PAPER_SCENARIO, Scenario
from .spec import START_KEYS, RunSpec, time_grid
from .start import input_signals, scenario_initial_state, initial_state, sensing_params

__all__ = ["RunResult", "run", "run_many", "run_scenario", "SimulationDiverged"]

#: Cases per ``simulate_batch`` call in ``run_many`` (memory: one full run keeps ~19 MB per hour simulated).
BATCH_CHUNK = 16


@dataclasses.dataclass
class RunResult:
    """One simulated run, its signals by name.

    Attributes
    ----------
    guidance : str
        The guidance law (the loop's name for a loop built by the caller).
    scenario : Scenario
        The scenario run.
    mass_scale : float
        Plant inertia factor.
    dt : float
        RK4 step (s).
    t : ndarray
        Time grid (s), the recorded samples.
    signals : dict
        Output name -> array over ``t`` (the loop's outputs), plus every
        state as ``<block>_<state>`` (the kept ones with ``RunSpec.keep``).
    wall_s : float
        Wall time of the simulation (s), building the loop included (a
        batch's wall time shared equally among its runs).
    seed : int, optional
        The sea's seed.
    """

    guidance: str
    scenario: Scenario
    mass_scale: float
    dt: float
    t: np.ndarray
    signals: dict
    wall_s: float
    seed: int | None = None

    @property
    def rtf(self) -> float:
        """Real-time factor: simulated seconds per wall second."""
        return float(self.t[-1] - self.t[0]) / self.wall_s if self.wall_s > 0 else math.inf

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no signal {name!r}; signals are {sorted(self.signals)}") from None


@dataclasses.dataclass
class _Prepared:
    """A spec made concrete: the loop, the grid, the inputs, the start."""

    spec: RunSpec
    guidance: str
    sc: Scenario
    step: float
    seed: int
    loop: object
    built: bool  # built here from a law (its block params are ``params``) or given by the caller
    params: dict
    T: np.ndarray
    U: dict
    X0: dict
    guard: dict
    t_start: float
    nav_params: dict | None
    options: dict | None  # build_loop's keywords (None: a loop given by the caller)
    path: object


def _law_name(law) -> str:
    if isinstance(law, str):
        return law
    return str(getattr(law, "name", type(law).__name__))


def _prepare(spec: RunSpec, path_cache: dict | None = None, inputs: bool = True) -> _Prepared:
    """Resolve the spec's defaults against its scenario, build the loop, the grid, the start (and the inputs).

    ``inputs=False`` leaves ``U`` to ``_draw_inputs`` (a batch draws them chunk by chunk: memory).
    """
    t0 = time.perf_counter()
    sc = PAPER_SCENARIO if spec.scenario is None else spec.scenario
    law = sc.guidance if spec.law is None else spec.law
    step = sc.dt_s if spec.step is None else float(spec.step)
    ratio = sc.noise_dt_s / step
    if abs(ratio - round(ratio)) > 1e-9:
        raise ValueError(f"dt ({step}) must divide the noise sample time noise_dt_s ({sc.noise_dt_s})")
    t_end = sc.t_final() if spec.t_final is None else float(spec.t_final)
    seed = sc.seed if spec.seed is None else int(spec.seed)
    if spec.mass_scale is not None:
        sc = dataclasses.replace(sc, mass_scale=float(spec.mass_scale))
    overrides = spec.overrides
    # The receiver's, the filter's and the gyro's keys shape the drawn sensor
    # errors too (sensing_params, sensor_inputs read the scenario): fold them in.
    sensing = {k: v for k, v in overrides.items() if k.startswith(("gnss_", "pf_", "gyro_"))}
    if sensing:
        sc = sc.with_params(**sensing)
    path = spec.path
    if path is None:
        if path_cache is None:
            path = sc.path()
        else:  # one planned path (one object, the same data) per route of a run_many
            key = (tuple(tuple(p) for p in sc.poses), repr(sc.planner), sc.route_kappa_max())
            path = path_cache.get(key)
            if path is None:
                path = path_cache[key] = sc.path()
    T = time_grid(t_end, step)
    if isinstance(law, ct.InputOutputSystem):
        loop, built, params, options = law, False, dict(overrides), None
        nav_params = {k: v for k, v in dict(sc.params).items() if k.startswith("nav_")}
        guidance = str(loop.name)
    else:
        params = {**sc.block_params(law), **sensing_params(sc), **overrides}
        # The nav_* densities shape the sensor noise even without the filter block.
        nav_params = {k: v for k, v in {**dict(sc.params), **params}.items() if k.startswith("nav_")}
        options = sc.loop_options()
        if not options.get("navigation"):
            params = {k: v for k, v in params.items() if not k.startswith("nav_")}
        if spec.vessel is not None:
            options["vessel"] = spec.vessel
        loop, built, guidance = build_loop(law, path, params, **options), True, _law_name(law)
    place = {k: v for k, v in (spec.start or {}).items() if k in START_KEYS}
    if place:
        kw = {"s0": sc.s0_m, "y_e0": sc.y_e0_m, "u0": sc.u_cruise, "v0": sc.initial_sway(), **place}
        X0 = initial_state(loop, path, **kw)
    else:
        X0 = scenario_initial_state(loop, sc, path)
    for k, v in (spec.start or {}).items():
        if k not in START_KEYS:
            X0[k] = float(v)
    p = _Prepared(spec, guidance, sc, step, seed, loop, built, params, T, None, X0, {"y_e": sc.ye_guard_m}, t0,
                  nav_params or None, options, path)  # fmt: skip
    if inputs:
        _draw_inputs(p)
    return p


def _draw_inputs(p: _Prepared) -> None:
    """The prepared run's inputs on its grid (``input_signals``), those its loop has."""
    U = input_signals(p.sc, p.T, p.seed, p.nav_params)
    # A loop without a rate-gyro reader (the wave filter) has no input n_r.
    p.U = {k: v for k, v in U.items() if k in p.loop.input_labels}


def _note(exc: SimulationDiverged, p: _Prepared) -> SimulationDiverged:
    exc.add_note(f"loop {p.guidance!r}, mass_scale {p.sc.mass_scale}, dt {p.step} s, seed {p.seed}")
    return exc


def _signals(loop, outputs: Mapping, states: Mapping) -> dict:
    signals = {name: np.asarray(outputs[name], dtype=float) for name in loop.output_labels if name in outputs}
    for name in loop.state_labels:
        if name in states:
            signals.setdefault(name, np.asarray(states[name], dtype=float))
    return signals


def run(spec: RunSpec | None = None, *, progress: bool = False, **fields):
    """Run one spec: build, start, simulate; its signals by name.

    Parameters
    ----------
    spec : RunSpec, optional
        The run; default ``RunSpec(**fields)``.
    progress : bool
        A progress bar over the simulated time (``simulate``'s own: the
        same run, bit for bit).
    **fields
        ``RunSpec`` fields, without ``spec`` (``run(law="alos", seed=3)``)
        or changing ``spec``'s.

    Returns
    -------
    RunResult or OnlineResult
        An ``OnlineResult`` for a spec with ``obstacles``.

    Raises
    ------
    SimulationDiverged
        The run went non-finite or ``|y_e|`` passed ``scenario.ye_guard_m``.
    ValueError
        Bad scenario, step or parameter: an unknown key (the message lists
        the loop's keys) or a value its block's validator refuses (named).
    """
    spec = RunSpec(**fields) if spec is None else (spec.replace(**fields) if fields else spec)
    if not isinstance(spec, RunSpec):
        raise ValueError(f"run: spec must be a RunSpec, got {type(spec).__name__}")
    if spec.obstacles is not None:
        return _run_online(spec)
    p = _prepare(spec)
    try:
        resp = simulate(p.loop, p.T, U=p.U, X0=p.X0, params=None if p.built else (p.params or None),
                        divergence=p.guard, backend=spec.backend, progress=progress,
                        keep=None if spec.keep is None else list(spec.keep), every=spec.every)  # fmt: skip
    except SimulationDiverged as exc:
        raise _note(exc, p) from None
    wall = time.perf_counter() - p.t_start
    return RunResult(p.guidance, p.sc, float(p.sc.mass_scale), p.step, np.asarray(resp.time, dtype=float),
                     _signals(p.loop, {n: resp.outputs[n] for n in resp.output_labels or ()},
                              {n: resp.states[n] for n in resp.state_labels or ()}), wall, p.seed)  # fmt: skip


def _run_online(spec: RunSpec):
    """A spec with obstacles: ``run_online`` on the spec's loop, grid, inputs and start."""
    from .online import run_online

    if isinstance(spec.law, ct.InputOutputSystem):
        raise ValueError("run: a spec with obstacles needs a law (the loop is rebuilt on each spliced path)")
    p = _prepare(spec)
    law = p.sc.guidance if spec.law is None else spec.law

    def build(path):
        return build_loop(law, path, p.params, **p.options)

    try:
        return run_online(build, p.path, spec.obstacles, p.T, p.U, p.X0, speed=p.sc.u_cruise,
                          divergence=p.guard, **dict(spec.online or {}))  # fmt: skip
    except SimulationDiverged as exc:
        raise _note(exc, p) from None


def _caught(spec: RunSpec):
    """``run(spec)``, a divergence returned (a module-level worker: it pickles)."""
    try:
        return run(spec)
    except SimulationDiverged as exc:
        return exc


def _same_params(a: list, b: list) -> bool:
    """Two ``resolve_params`` results equal, block by block and key by key."""
    if len(a) != len(b):
        return False
    for da, db in zip(a, b):
        if da.keys() != db.keys():
            return False
        for k in da:
            va, vb = da[k], db[k]
            if va is vb:
                continue
            if isinstance(va, np.ndarray) or isinstance(vb, np.ndarray):
                if not np.array_equal(np.asarray(va), np.asarray(vb), equal_nan=True):
                    return False
            elif not (va == vb or (va != va and vb != vb)):
                return False
    return True


def _structure(loop):
    """What the compiled kernel of a loop is made from: its blocks' specs, its wiring, its signals.

    None when a block is not a factory block (no kernel: the run goes alone,
    ``simulate`` falls back or reports). Two loops with the same structure
    run on one kernel.
    """
    subs = list(loop.syslist)
    if any(getattr(sub, "spec", None) is None for sub in subs):
        return None
    maps = tuple((m.shape, m.tobytes()) for m in (loop.connect_map, loop.input_map, loop.output_map))
    return (tuple((sub.name, id(sub.spec)) for sub in subs), maps, tuple(loop.state_labels),
            tuple(loop.input_labels), tuple(loop.output_labels))  # fmt: skip


def _batch_groups(prepared: list[_Prepared]) -> tuple[list[list[int]], list[int]]:
    """Indices of the specs that run together (one kernel, same data, same grid) and the rest."""
    from amsv_blocks.simulate import resolve_params

    groups: dict = {}
    for i, p in enumerate(prepared):
        key = None if (p is None or p.spec.backend == "python") else _structure(p.loop)
        if key is None:
            continue
        ref = p.loop if not p.built else None
        spec = p.spec
        gkey = (key, p.T.size, p.step, spec.keep, spec.every, tuple(sorted(p.guard.items())),
                id(ref), frozenset(p.params) if p.built else None)
        groups.setdefault(gkey, []).append(i)
    batched, alone = [], []
    for members in groups.values():
        # Same kernel: the cases must also share the data (path tables) and give,
        # with their parameters on the first one's loop, the parameters of their own.
        subgroups: list[list[int]] = []
        for i in members:
            p = prepared[i]
            for sg in subgroups:
                q = prepared[sg[0]]
                if not p.built:
                    sg.append(i)
                    break
                try:
                    same = _same_params(resolve_params(q.loop, p.params), resolve_params(p.loop))
                except ValueError:
                    same = False
                if same:
                    sg.append(i)
                    break
            else:
                subgroups.append([i])
        for sg in subgroups:
            (batched.append(sg) if len(sg) > 1 else alone.extend(sg))
    return batched, alone


def _run_batch(prepared: list[_Prepared], threads: int | None) -> list:
    """One group of ``_batch_groups`` in ``simulate_batch``: RunResults, or the divergences."""
    from amsv_blocks.simulate import simulate_batch

    q = prepared[0]
    t0 = time.perf_counter()
    for p in prepared:
        _draw_inputs(p)
    res = simulate_batch(q.loop, q.T, U=[p.U for p in prepared], X0=[p.X0 for p in prepared],
                         params=[p.params or None for p in prepared], dt=q.step, divergence=q.guard,
                         threads=threads, keep=None if q.spec.keep is None else list(q.spec.keep),
                         every=q.spec.every)  # fmt: skip
    wall = (time.perf_counter() - t0) / len(prepared)
    out = []
    for i, p in enumerate(prepared):
        p.U = None  # the chunk's inputs are not kept
        if res.errors[i] is not None:
            out.append(_note(res.errors[i], p))
            continue
        outputs = {k: v[i] for k, v in res.outputs.items()}
        states = {k: v[i] for k, v in res.states.items()}
        out.append(RunResult(p.guidance, p.sc, float(p.sc.mass_scale), p.step, np.asarray(res.time, dtype=float),
                             _signals(p.loop, outputs, states), wall, p.seed))  # fmt: skip
    return out


def run_many(
    specs: Sequence[RunSpec],
    executor: str = "serial",
    *,
    workers: int | None = None,
    threads: int | None = None,
    batch: bool = True,
    chunk: int = BATCH_CHUNK,
    progress: bool | Callable | None = None,
    on_diverged: str = "raise",
    scheduler: str | None = None,
) -> list:
    """Run many specs; results in the specs' order.

    Specs of one loop structure (``run_many``'s module docstring) run in
    ``simulate_batch``, ``chunk`` at a time over ``threads``, in this
    process; the rest run on ``executor``, one ``run`` per spec.

    Parameters
    ----------
    specs : sequence of RunSpec
        The runs.
    executor : {"serial", "processes", "dask"}
        Where the specs that do not batch run (``systems.executor``).
    workers : int, optional
        Processes of the pool or the local Dask cluster (default 2, at most
        the cores and the specs).
    threads : int, optional
        ``simulate_batch``'s threads (default the machine's cores).
    batch : bool
        Batch the specs that allow it (default). ``False``: every spec on
        the executor (the same numbers).
    chunk : int
        Cases per ``simulate_batch`` call (memory).
    progress : bool or callable, optional
        ``True``: a progress bar over the specs; a callable:
        ``progress(index, spec, result)`` as each run finishes.
    on_diverged : {"raise", "return"}
        A divergence raises ``SimulationDiverged`` (the first one met), or
        stands in the results in the run's place.
    scheduler : str, optional
        Address of a running Dask scheduler (``executor="dask"``).

    Returns
    -------
    list of RunResult (or OnlineResult, or SimulationDiverged with ``on_diverged="return"``)

    Raises
    ------
    SimulationDiverged
        With ``on_diverged="raise"``, a run diverged.
    ValueError
        Not a sequence of RunSpec, an unknown executor or ``on_diverged``.
    """
    specs = list(specs)
    bad = [i for i, s in enumerate(specs) if not isinstance(s, RunSpec)]
    if bad:
        raise ValueError(f"run_many: specs must be RunSpec objects; item {bad[0]} is {type(specs[bad[0]]).__name__}")
    if executor not in EXECUTORS:
        raise ValueError(f"run_many: executor must be one of {EXECUTORS}, got {executor!r}")
    if on_diverged not in ("raise", "return"):
        raise ValueError(f"run_many: on_diverged must be 'raise' or 'return', got {on_diverged!r}")
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 2:
        raise ValueError(f"run_many: chunk must be an integer >= 2, got {chunk!r}")
    out: list = [None] * len(specs)
    bar = None
    if progress is True:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(specs), desc="runs", unit="run")

    def done(i, res):
        if isinstance(res, SimulationDiverged) and on_diverged == "raise":
            raise res
        out[i] = res
        if bar is not None:
            bar.update(1)
        elif callable(progress):
            progress(i, specs[i], res)

    try:
        alone = list(range(len(specs)))
        if batch and len(specs) > 1:
            cache: dict = {}
            prepared = [None if s.obstacles is not None else _prepare(s, cache, inputs=False) for s in specs]
            groups, alone = _batch_groups(prepared)
            for members in groups:
                for lo in range(0, len(members), chunk):
                    part = members[lo:lo + chunk]
                    if len(part) == 1:
                        alone.append(part[0])
                        continue
                    try:
                        results = _run_batch([prepared[i] for i in part], threads)
                    except Exception:  # e.g. a block numba cannot type: each alone (simulate falls back or reports)
                        alone.extend(part)
                        continue
                    for i, res in zip(part, results):
                        done(i, res)
            alone.sort()
        for k, res in map_unordered(_caught, [specs[i] for i in alone], executor=executor, workers=workers,
                                    scheduler=scheduler):  # fmt: skip
            done(alone[k], res)
    finally:
        if bar is not None:
            bar.close()
    return out


def run_scenario(guidance=None, scenario=None, **fields) -> RunResult:
    """``run(RunSpec(law=guidance, scenario=scenario, ...))``: the runner with the old keywords.

    Wraps ``run``; ``dt``, ``params`` and ``progress`` are ``RunSpec``'s
    ``step``, ``overrides`` and ``run``'s ``progress``, the other keywords
    ``RunSpec``'s fields.

    Parameters
    ----------
    guidance : str, optional
        The law (``RunSpec.law``).
    scenario : Scenario, optional
        The case.
    **fields
        ``mass_scale``, ``dt``, ``t_final``, ``seed``, ``params``, ``path``,
        ``vessel``, ``backend``, ``progress``.

    Returns
    -------
    RunResult
    """
    progress = bool(fields.pop("progress", False))
    ren = {"dt": "step", "params": "overrides"}
    return run(RunSpec(law=guidance, scenario=scenario, **{ren.get(k, k): v for k, v in fields.items()}),
               progress=progress)
