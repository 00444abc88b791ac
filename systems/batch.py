"""Many runs: the paper's table runs and the run specs and wrappers that run them.

What the studies share: the table runs (``RUNS``, ``MASS_CASES``, the
wave-filter runs ``FILTER_RUNS`` with their ``FILTER_CASES``), the
``RunSpec`` of a table run (``job_spec``, ``table_specs``), two wrappers of
``systems.run.run_many`` that run them (``run_jobs``: a divergence as its
message; ``run_all``: the table runs by job, a divergence raised) and the
block parameters a run used (``scenario_gains``, ``run_gains``). The metrics
of a run are ``amsv_blocks.systems.metrics``'s; the Tables 1-3 built from the
runs, ``amsv_blocks.systems.tables``'s. No file is written here.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable

from .loops import library_param_keys
from .run import RunResult, SimulationDiverged, run_many
from .spec import RunSpec
from .scenario import Scenario

__all__ = [
    "MASS_CASES",
    "RUNS",
    "FILTER_CASES",
    "FILTER_RUNS",
    "RunDiverged",
    "job_spec",
    "divergence_message",
    "run_jobs",
    "table_specs",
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


def job_spec(job: tuple) -> RunSpec:
    """The ``RunSpec`` of a table job ``(guidance, mass_key, scenario, dt)``.

    Parameters
    ----------
    job : tuple
        The law, a key of ``MASS_CASES``, the ``Scenario`` (filters
        included) and the RK4 step (``None`` = the scenario's).

    Returns
    -------
    RunSpec
    """
    guidance, mass_key, scenario, dt = job
    return RunSpec(guidance, scenario, mass_scale=MASS_CASES[mass_key], step=dt)


def divergence_message(res):
    """A divergence as its message with its notes (a string); a run as it is.

    Parameters
    ----------
    res : RunResult or SimulationDiverged
        One result of ``run_many(..., on_diverged="return")``.

    Returns
    -------
    RunResult or str
    """
    if isinstance(res, SimulationDiverged):
        return f"{res} [{'; '.join(getattr(res, '__notes__', []))}]"
    return res


def _executor(workers: int | None) -> str:
    """One worker: in this process; more: a process pool."""
    return "serial" if workers == 1 else "processes"


def run_jobs(jobs: Iterable[tuple], workers: int | None = None) -> list:
    """``run_many`` of each job's ``job_spec`` (processes; one worker: here), a divergence as its message.

    Parameters
    ----------
    jobs : iterable of tuple
        ``(guidance, mass_key, scenario, dt)``.
    workers : int, optional
        Processes (default 2, at most the cores).

    Returns
    -------
    list
        ``RunResult`` or the divergence message, per job.
    """
    runs = run_many([job_spec(j) for j in jobs], _executor(workers), workers=workers, on_diverged="return")
    return [divergence_message(r) for r in runs]


def table_specs(scenario: Scenario, dt: float | None = None, jobs: Iterable[tuple] | None = None) -> dict:
    """The ``RunSpec`` of each ``(guidance, mass_key[, filter_case])`` job (default ``RUNS``) on one scenario.

    Parameters
    ----------
    scenario : Scenario
        The scenario of every run.
    dt : float, optional
        RK4 step (default the scenario's).
    jobs : iterable of tuple, optional
        ``(guidance, mass_key)`` pairs, or triples with a key of
        ``FILTER_CASES`` (the scenario with those filters on).

    Returns
    -------
    dict
        ``{job: RunSpec}`` in the jobs' order.

    Raises
    ------
    ValueError
        An unknown filter case.
    """
    out = {}
    for j in (tuple(j) for j in (RUNS if jobs is None else jobs)):
        if len(j) == 3 and j[2] not in FILTER_CASES:
            raise ValueError(f"run_all: unknown filter case {j[2]!r} in job {j}; cases: {list(FILTER_CASES)}")
        sc = dataclasses.replace(scenario, **FILTER_CASES[j[2]]) if len(j) == 3 else scenario
        out[j] = job_spec((j[0], j[1], sc, dt))
    return out


def run_all(
    scenario: Scenario, dt: float | None = None, workers: int | None = None, jobs: Iterable[tuple] | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict:  # fmt: skip
    """``run_many`` of the ``table_specs`` (processes; in this process with one worker): ``{job: RunResult}``.

    Parameters
    ----------
    scenario : Scenario
        The scenario of every run.
    dt : float, optional
        RK4 step (default the scenario's).
    workers : int, optional
        Processes (default 2; 1: in this process).
    jobs : iterable of tuple, optional
        ``(guidance, mass_key)`` pairs, or triples with a key of
        ``FILTER_CASES`` (as ``table_specs``).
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
    specs = table_specs(scenario, dt, jobs)
    keys = list(specs)

    def line(i, _spec, res):
        guidance, mass_key = keys[i][:2]
        case = f", filters {keys[i][2]}" if len(keys[i]) == 3 else ""
        if isinstance(res, SimulationDiverged):
            raise RunDiverged(f"{guidance} (mass {mass_key}{case}): {divergence_message(res)}")
        if progress is not None:
            sim = res.t[-1] - res.t[0]
            progress(f"  {guidance:>10s}  mass {mass_key:>3s} m{case}: {sim:7.0f} s simulated in "
                     f"{res.wall_s:6.1f} s wall, real-time factor {res.rtf:6.0f}x (dt = {res.dt} s)")  # fmt: skip

    runs = run_many(list(specs.values()), _executor(workers), workers=workers, progress=line, on_diverged="return")
    return dict(zip(keys, runs))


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
