"""Many runs: the paper's table runs and the workers and pools that run them.

What the studies share: the table runs (``RUNS``, ``MASS_CASES``, the
wave-filter runs ``FILTER_RUNS`` with their ``FILTER_CASES``), a picklable
worker (``run_one``) that runs one loop over a scenario and returns a
divergence as its message, the pools that run many of them (``run_jobs``,
``run_all``) and the block parameters a run used (``scenario_gains``,
``run_gains``). The metrics of a run are ``amsv_blocks.systems.metrics``'s;
the Tables 1-3 built from the runs, ``amsv_blocks.systems.tables``'s. No
file is written here.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import os
from collections.abc import Callable, Iterable

from .loops import library_param_keys
from .run import RunResult, SimulationDiverged, run_scenario
from .scenario import Scenario

__all__ = [
    "MASS_CASES",
    "RUNS",
    "FILTER_CASES",
    "FILTER_RUNS",
    "RunDiverged",
    "run_one",
    "run_jobs",
    "run_all",
    "scenario_gains",
    "run_gains",
]

#: Table 3's plant mass factors (controllers keep the nominal model).
MASS_CASES = {"5/6": 5.0 / 6.0, "1": 1.0, "7/6": 7.0 / 6.0}

#: The five table runs: (guidance, mass key). The FT run at m serves Tables 1-3.
RUNS = [("ft-eso-los", "1"), ("alos", "1"), ("ilos", "1"), ("ft-eso-los", "5/6"), ("ft-eso-los", "7/6")]

#: Wave-filter cases of the tables: loop options (``docs/wave_filter.md``; the filters' default bandwidths).
FILTER_CASES = {
    "off": {},
    "heading": {"wave_filter": True},
    "heading+track": {"wave_filter": True, "track_filter": True},
}
#: The filter runs: ``(guidance, mass_key, case)``, each Table 1-2 law with each filter on
#: (the plain runs of ``RUNS`` are the case ``"off"``).
FILTER_RUNS = [(g, "1", case) for case in ("heading", "heading+track") for g in ("ft-eso-los", "alos", "ilos")]


class RunDiverged(RuntimeError):
    """A batch run diverged (the worker's ``SimulationDiverged``, as text)."""


def run_one(job: tuple) -> tuple:
    """Worker: one run; a divergence comes back as its message (picklable).

    Parameters
    ----------
    job : tuple
        ``(guidance, mass_key, scenario, dt)``: the law, a key of
        ``MASS_CASES``, the ``Scenario`` (filters included) and
        the RK4 step (``None`` = the scenario's).

    Returns
    -------
    tuple
        ``(guidance, mass_key, RunResult or str)``; a string is the message
        of a diverged run.
    """
    guidance, mass_key, scenario, dt = job
    try:
        res = run_scenario(guidance, scenario, mass_scale=MASS_CASES[mass_key], dt=dt)
    except SimulationDiverged as exc:
        notes = "; ".join(getattr(exc, "__notes__", []))
        return guidance, mass_key, f"{exc} [{notes}]"
    return guidance, mass_key, res


def run_jobs(jobs: Iterable[tuple], workers: int | None = None) -> list:
    """Run ``run_one`` jobs in a process pool; results in the jobs' order.

    Parameters
    ----------
    jobs : iterable of tuple
        ``run_one`` jobs.
    workers : int, optional
        Processes (default 2, at most the cores).

    Returns
    -------
    list
        ``RunResult`` or the divergence message, per job.
    """
    workers = workers or min(2, os.cpu_count() or 1)
    with cf.ProcessPoolExecutor(max_workers=workers) as pool:
        return [res for _g, _m, res in pool.map(run_one, list(jobs))]


def run_all(
    scenario: Scenario, dt: float | None = None, workers: int | None = None, jobs: Iterable[tuple] | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict:  # fmt: skip
    """Run ``(guidance, mass_key[, filter_case])`` jobs (default ``RUNS``) on one scenario, in parallel.

    Parameters
    ----------
    scenario : Scenario
        The scenario of every run.
    dt : float, optional
        RK4 step (default the scenario's).
    workers : int, optional
        Processes (default 2).
    jobs : iterable of tuple, optional
        ``(guidance, mass_key)`` pairs, or triples with a key of
        ``FILTER_CASES`` (the scenario with those filters on).
    progress : callable, optional
        Called with one line per finished run (wall time, real-time factor).

    Returns
    -------
    dict
        ``{job: RunResult}`` in the jobs' order.

    Raises
    ------
    RunDiverged
        A run diverged (the message names it).
    ValueError
        An unknown filter case.
    """
    jobs = [tuple(j) for j in (RUNS if jobs is None else jobs)]
    for j in jobs:
        if len(j) == 3 and j[2] not in FILTER_CASES:
            raise ValueError(f"run_all: unknown filter case {j[2]!r} in job {j}; cases: {list(FILTER_CASES)}")
    workers = workers or min(2, os.cpu_count() or 1, len(jobs))
    todo = [(j[0], j[1], dataclasses.replace(scenario, **FILTER_CASES[j[2]]) if len(j) == 3 else scenario, dt)
            for j in jobs]  # fmt: skip
    out = {}
    if workers <= 1:
        done = ((k, run_one(t)) for k, t in enumerate(todo))
    else:
        pool = cf.ProcessPoolExecutor(max_workers=workers)
        futures = {pool.submit(run_one, t): k for k, t in enumerate(todo)}
        done = ((futures[f], f.result()) for f in cf.as_completed(futures))
    try:
        for k, (guidance, mass_key, res) in done:
            case = f", filters {jobs[k][2]}" if len(jobs[k]) == 3 else ""
            if isinstance(res, str):
                raise RunDiverged(f"{guidance} (mass {mass_key}{case}): {res}")
            out[jobs[k]] = res
            if progress is not None:
                sim = res.t[-1] - res.t[0]
                progress(f"  {guidance:>10s}  mass {mass_key:>3s} m{case}: {sim:7.0f} s simulated in "
                         f"{res.wall_s:6.1f} s wall, real-time factor {res.rtf:6.0f}x (dt = {res.dt} s)")  # fmt: skip
    finally:
        if workers > 1:
            pool.shutdown()
    return {job: out[job] for job in jobs}


def scenario_gains(scenario: Scenario) -> dict:
    """Every block parameter's value in a scenario: its override, or the owning block's default.

    Parameters
    ----------
    scenario : Scenario
        The scenario.

    Returns
    -------
    dict
        Key -> value (``Scenario.param_value``) for every key of the library's blocks.
    """
    return {k: scenario.param_value(k) for k in library_param_keys()}


def run_gains(res: RunResult) -> dict:
    """The block parameters a run used: ``scenario_gains`` of its scenario, its mass scale.

    Parameters
    ----------
    res : RunResult
        A run.

    Returns
    -------
    dict
        Key -> value.
    """
    g = scenario_gains(res.scenario)
    g["mass_scale"] = res.mass_scale
    return g
