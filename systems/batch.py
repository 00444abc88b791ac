"""Many runs and their metrics: the paper's table runs, workers, Table 1-3 numbers.

What the studies share: the ``RunSpec`` of a table run (``job_spec``,
``table_specs``) and two wrappers of ``systems.run.run_many`` that run
them (``run_jobs``: a divergence as its message; ``run_all``: the table
runs by job, a divergence raised), the Table 1-2
metrics of a run (``loop_metrics``, with the scenario's windows), the
Tables 1-3 from the five runs (``tables_from_runs``, with the wave
filters on and off where the filter runs ``FILTER_RUNS`` are given), the paper's own
numbers (``PAPER_TABLES``) and the labels and number format of the
tables. No file is written here.

The metrics are those of ``amsv_blocks.metrics`` with the scenario's
windows: settling band ``settle_fraction * |y_e(0)|`` over the transient
window ``[0, steady_start_s]``; overshoot over the same window; max / RMS
over the steady-state window ``[steady_start_s, t_end]``, where ``t_end`` is
the end of the run or the moment the path point reaches ``end_margin_m / 2``
before the path's end, whichever is first.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Mapping

import numpy as np

from amsv_blocks import metrics

from .loops import library_param_keys
from .run import RunResult, SimulationDiverged, run_many
from .spec import RunSpec
from .scenario import Scenario

__all__ = [
    "PAPER_TABLES",
    "MASS_CASES",
    "RUNS",
    "FILTER_CASES",
    "FILTER_RUNS",
    "FILTER_KEYS",
    "GUIDANCE_LABEL",
    "TABLE12_KEYS",
    "WEAR_KEYS",
    "RunDiverged",
    "job_spec",
    "divergence_message",
    "run_jobs",
    "table_specs",
    "run_all",
    "evaluation_end",
    "actuator_limits",
    "wear_metrics",
    "loop_metrics",
    "metrics_row",
    "wear_cells",
    "tables_from_runs",
    "filter_tables",
    "wear_markdown",
    "fmt",
    "ranking",
    "summary_stats",
    "scenario_gains",
    "run_gains",
]

#: The paper's Tables 1-3 (Han & Sun 2025), in the keys of ``tables_from_runs``.
PAPER_TABLES = {
    "guidance": {
        "alos": {"settling_time_s": 381.0, "overshoot_pct": 15.8, "ye_max_m": 4.7684, "ye_rms_m": 0.6520,
                 "xe_max_m": 0.2587, "xe_rms_m": 0.0266},
        "ilos": {"settling_time_s": 304.0, "overshoot_pct": 29.2, "ye_max_m": 8.7522, "ye_rms_m": 1.2627,
                 "xe_max_m": 0.4267, "xe_rms_m": 0.0440},
        "ft-eso-los": {"settling_time_s": 45.17, "overshoot_pct": 1.12, "ye_max_m": 0.3391, "ye_rms_m": 0.0151,
                       "xe_max_m": 0.1176, "xe_rms_m": 0.0047},
    },
    "mass": {
        "5/6": {"cte_max_m": 0.4326, "cte_rms_m": 0.0876},
        "1": {"cte_max_m": 0.3391, "cte_rms_m": 0.0151},
        "7/6": {"cte_max_m": 0.6912, "cte_rms_m": 0.0978},
    },
}  # fmt: skip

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
#: Tracking metrics of a filter run (with the wear metrics ``WEAR_KEYS``).
FILTER_KEYS = ("settling_time_s", "ye_max_m", "ye_rms_m")

#: Display names of the laws.
GUIDANCE_LABEL = {"ft-eso-los": "FT-ESO-LOS (proposed)", "alos": "ALOS", "ilos": "ILOS"}
#: Table 1-2 metric keys and their labels, in the tables' order.
TABLE12_KEYS = [
    ("settling_time_s", "settling time (s)"),
    ("overshoot_pct", "overshoot (%)"),
    ("ye_max_m", "y_e max (m)"),
    ("ye_rms_m", "y_e RMS (m)"),
    ("xe_max_m", "x_e max (m)"),
    ("xe_rms_m", "x_e RMS (m)"),
]


#: Wear metrics shown in every table (keys of ``amsv_blocks.metrics.actuator_metrics``),
#: their labels and whether the value is a share (a fraction of time or of variance).
WEAR_KEYS = [
    ("tau_r_rms", "tau_r RMS (N m)", False),
    ("tau_r_peak", "tau_r peak (N m)", False),
    ("tau_r_at_limit_frac", "tau_r at limit (share)", True),
    ("tau_r_sign_changes_per_min", "tau_r reversals (1/min)", False),
    ("tau_r_rate_mean", "tau_r mean abs rate (N m/s)", False),
    ("tau_r_power_above_f_high_frac", "tau_r power > 2 Hz (share)", True),
    ("tau_r_power_band_frac", "tau_r power 0.05-0.3 Hz (share)", True),
    ("tau_u_rms", "tau_u RMS (N)", False),
    ("tau_u_peak", "tau_u peak (N)", False),
    ("tau_u_at_limit_frac", "tau_u at limit (share)", True),
    ("tau_u_sign_changes_per_min", "tau_u reversals (1/min)", False),
    ("tau_u_rate_mean", "tau_u mean abs rate (N/s)", False),
    ("tau_u_power_above_f_high_frac", "tau_u power > 2 Hz (share)", True),
    ("tau_u_power_band_frac", "tau_u power 0.05-0.3 Hz (share)", True),
    ("work_J", "work (J)", False),
]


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


def evaluation_end(res: RunResult) -> float:
    """End of the evaluation: the run's end, or when the path point nears the path's end.

    Parameters
    ----------
    res : RunResult
        A run.

    Returns
    -------
    float
        Time (s).
    """
    sc = res.scenario
    near_end = np.nonzero(res["s"] >= sc.path().length - 0.5 * sc.end_margin_m)[0]
    return float(res.t[near_end[0]]) if near_end.size else float(res.t[-1])


def _nan_to_none(v):
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else v


def actuator_limits(scenario: Scenario) -> tuple[float, float]:
    """The limits the time-at-the-limit share is measured against: ``(tau_u_max, tau_r_max)``.

    With the scenario's thruster limits on, the limits of its actuator block
    (its ``tau_u_max`` / ``tau_r_max``, the supply vessel's ratings where
    those are unset); with them off (the paper's regime), the supply
    vessel's ratings (``amsv_blocks.actuator.SUPPLY_TAU_U_MAX``,
    ``SUPPLY_TAU_R_MAX``), so that the share is then the time the command
    is at or beyond what the ship's thrusters can give.

    Parameters
    ----------
    scenario : Scenario
        The scenario.

    Returns
    -------
    tuple of float
        ``(tau_u_max N, tau_r_max N m)``, finite.
    """
    from amsv_blocks.actuator import SUPPLY_TAU_R_MAX, SUPPLY_TAU_U_MAX

    out = []
    for key, rating in (("tau_u_max", SUPPLY_TAU_U_MAX), ("tau_r_max", SUPPLY_TAU_R_MAX)):
        value = math.inf
        if scenario.actuator_limits:
            try:
                value = float(scenario.param_value(key))
            except ValueError:  # no block of the library owns the key
                value = math.inf
        out.append(value if math.isfinite(value) else float(rating))
    return out[0], out[1]


def wear_metrics(res: RunResult, t_start: float | None = None, t_end: float | None = None) -> dict:
    """Actuator effort and wear of one run (``amsv_blocks.metrics.actuator_metrics``).

    Over the steady-state window of ``loop_metrics`` (default), of the
    applied ``tau_u`` and ``tau_r``, against ``actuator_limits``, with
    the metrics' defaults: 1 % limit tolerance, power above 2 Hz and in
    0.05-0.3 Hz (the wave band), no dead band.

    Parameters
    ----------
    res : RunResult
        A run.
    t_start, t_end : float, optional
        Window (s); default ``[min(steady_start_s, t_end), evaluation_end(res)]``.

    Returns
    -------
    dict
        The keys of ``WEAR_KEYS`` (floats) and ``tau_u_max_N``,
        ``tau_r_max_Nm`` (the limits used).
    """
    t_e = evaluation_end(res) if t_end is None else float(t_end)
    t_s = min(res.scenario.steady_start_s, t_e) if t_start is None else float(t_start)
    tu_max, tr_max = actuator_limits(res.scenario)
    m = metrics.actuator_metrics(res.t, res["tau_u"], res["tau_r"], res["u"], res["r"],
                                 tau_u_max=tu_max, tau_r_max=tr_max, t_start=t_s, t_end=t_e)  # fmt: skip
    out = {k: m[k] for k, _label, _share in WEAR_KEYS}
    out["tau_u_max_N"], out["tau_r_max_Nm"] = tu_max, tr_max
    return out


def loop_metrics(res: RunResult) -> dict:
    """Table 1-2 metrics of one run, its wear metrics and the sideslip-estimate convergence time.

    Parameters
    ----------
    res : RunResult
        A run.

    Returns
    -------
    dict
        ``TABLE12_KEYS`` (``settling_time_s`` is ``None`` when ``y_e``
        is still outside the band at the end of the transient window),
        ``beta_within_0p1deg_s``, ``settling_band_m``, ``steady_window_s``
        and ``actuators`` (``wear_metrics`` over the steady window;
        ``None`` for a window of fewer than 4 samples or a run without
        the ``tau_u``, ``tau_r``, ``u``, ``r`` signals).
    """
    sc = res.scenario
    t, ye, xe = res.t, res["y_e"], res["x_e"]
    t_end = evaluation_end(res)
    t_ss = min(sc.steady_start_s, t_end)
    band = metrics.settling_band(ye[0], sc.settle_fraction)
    ts = metrics.settling_time(t, ye, band, t_end=t_ss)
    ye_max, ye_rms = metrics.window_max_rms(t, ye, t_ss, t_end)
    xe_max, xe_rms = metrics.window_max_rms(t, xe, t_ss, t_end)
    return {
        "settling_time_s": None if math.isnan(ts) else ts,
        "overshoot_pct": metrics.overshoot_pct(t, ye, t_end=t_ss),
        "ye_max_m": ye_max,
        "ye_rms_m": ye_rms,
        "xe_max_m": xe_max,
        "xe_rms_m": xe_rms,
        "beta_within_0p1deg_s": _nan_to_none(metrics.sideslip_convergence_time(t, res["beta_hat"], res["beta"])),
        "settling_band_m": band,
        "steady_window_s": [t_ss, t_end],
        "actuators": wear_metrics(res, t_ss, t_end) if _has_wear(res, t_ss, t_end) else None,
    }


def metrics_row(res: RunResult, keys: Iterable[str]) -> dict:
    """One flat row of a run: the ``loop_metrics`` ``keys`` and its wear metrics (none without them).

    Parameters
    ----------
    res : RunResult
        A run.
    keys : iterable of str
        Keys of ``loop_metrics``.

    Returns
    -------
    dict
        ``{key: value}`` then the ``WEAR_KEYS`` of ``wear_metrics`` and the limits used.
    """
    m = loop_metrics(res)
    return {k: m[k] for k in keys} | (m["actuators"] or {})


def _has_wear(res: RunResult, t_start: float, t_end: float) -> bool:
    """A run with the thrusters' signals and at least 4 samples in the window (the spectra need a few)."""
    if not all(k in res.signals for k in ("tau_u", "tau_r", "u", "r")):
        return False
    return int(np.count_nonzero((res.t >= t_start) & (res.t <= t_end))) >= 4


def tables_from_runs(runs: Mapping) -> dict:
    """Tables 1-3 from the five runs.

    Parameters
    ----------
    runs : Mapping
        ``{(guidance, mass_key): RunResult}`` for ``RUNS``.

    Returns
    -------
    dict
        ``guidance`` (law -> ``TABLE12_KEYS``), ``mass`` (mass key ->
        ``cte_max_m``, ``cte_rms_m``), ``details`` (law ->
        ``beta_within_0p1deg_s``, ``settling_band_m``, ``steady_window_s``)
        and ``actuators`` (``guidance`` -> law and ``mass`` -> mass key ->
        ``wear_metrics`` over the steady window); with filter runs
        among ``runs``, ``filters`` (``filter_tables``).
    """
    guidance, extra, wear = {}, {}, {"guidance": {}, "mass": {}}
    for g in ("ft-eso-los", "alos", "ilos"):
        m = loop_metrics(runs[(g, "1")])
        guidance[g] = {k: m[k] for k, _ in TABLE12_KEYS}
        extra[g] = {k: m[k] for k in ("beta_within_0p1deg_s", "settling_band_m", "steady_window_s")}
        wear["guidance"][g] = m["actuators"]
    mass = {}
    for key in MASS_CASES:
        m = loop_metrics(runs[("ft-eso-los", key)])
        mass[key] = {"cte_max_m": m["ye_max_m"], "cte_rms_m": m["ye_rms_m"]}
        wear["mass"][key] = m["actuators"]
    out = {"guidance": guidance, "mass": mass, "details": extra, "actuators": wear}
    if any(len(job) == 3 for job in runs):
        out["filters"] = filter_tables(runs)
    return out


def filter_tables(runs: Mapping) -> dict:
    """The Table 1-2 laws with the wave filters on and off: tracking and wear per case.

    Parameters
    ----------
    runs : Mapping
        ``{job: RunResult}`` with the plain runs ``(g, "1")`` (the case
        ``"off"``) and filter runs ``(g, "1", case)``.

    Returns
    -------
    dict
        ``case -> law -> {FILTER_KEYS..., WEAR_KEYS...}`` for every case of
        ``FILTER_CASES`` with runs, in that order (``settling_time_s``
        ``None`` when not settled).
    """
    filtered = {job[0] for job in runs if len(job) == 3}  # laws with filter runs: their plain run is "off"
    found = {}
    for job, res in runs.items():
        if job[1] == "1" and job[0] in filtered:
            found.setdefault(job[2] if len(job) == 3 else "off", {})[job[0]] = metrics_row(res, FILTER_KEYS)
    return {case: found[case] for case in FILTER_CASES if case in found}


def wear_markdown(rows: Mapping, title: str = "case") -> str:
    """A Markdown table of wear metrics: one row per case, one column per ``WEAR_KEYS`` entry.

    Parameters
    ----------
    rows : Mapping
        Case label -> ``wear_metrics`` (``None`` for a diverged run).
    title : str
        Header of the first column.

    Returns
    -------
    str
        The table (shares in %), ending in a newline.
    """
    lines = [f"| {title} | " + " | ".join(label.replace("(share)", "(%)") for _k, label, _s in WEAR_KEYS) + " |",
             "|---|" + "---|" * len(WEAR_KEYS)]  # fmt: skip
    for case, m in rows.items():
        if m is None:
            lines.append(f"| {case} | diverged |" + " |" * (len(WEAR_KEYS) - 1))
            continue
        lines.append(f"| {case} | " + " | ".join(wear_cells(m)) + " |")
    return "\n".join(lines) + "\n"


def wear_cells(m: Mapping, keys: Iterable[tuple] = WEAR_KEYS) -> list[str]:
    """Table cells of wear metrics: shares in %, the rest with three digits.

    Parameters
    ----------
    m : Mapping
        ``wear_metrics``.
    keys : iterable of tuple
        ``(key, label, share)`` entries of ``WEAR_KEYS``.

    Returns
    -------
    list of str
    """
    return [f"{100 * m[k]:.3g}" if share else fmt(m[k], 3) for k, _label, share in keys]


def fmt(v, digits: int = 4) -> str:
    """A table number: ``digits`` significant digits, "not settled" for ``None``, "n/a" for NaN.

    Parameters
    ----------
    v : float or None
        The value.
    digits : int
        Significant digits.

    Returns
    -------
    str
        The formatted number.
    """
    if v is None:
        return "not settled"
    if isinstance(v, float) and math.isnan(v):
        return "n/a"
    return f"{v:.{digits}g}"


def ranking(values: Mapping) -> str:
    """The laws ordered best (lowest) first, e.g. ``"ft-eso-los < alos = ilos"``.

    Parameters
    ----------
    values : Mapping
        Law -> value; ``None`` (or NaN) is the worst (``inf``).

    Returns
    -------
    str
        Equal values joined by ``=``, ties in the order of ``values``.
    """
    keyed = [(math.inf if v is None or math.isnan(v) else float(v), g) for g, v in values.items()]
    order = sorted(range(len(keyed)), key=lambda i: keyed[i][0])
    parts = [keyed[order[0]][1]]
    for prev, cur in zip(order, order[1:]):
        parts.append(("= " if keyed[cur][0] == keyed[prev][0] else "< ") + keyed[cur][1])
    return " ".join(parts)


def summary_stats(values: Iterable) -> dict:
    """Mean, sample standard deviation, min and max of the values that exist.

    Parameters
    ----------
    values : iterable of float or None
        One value per run; ``None`` (or NaN) = missing (not settled, diverged).

    Returns
    -------
    dict
        ``mean, std, min, max`` (``None`` if no value exists; ``std`` with
        ``ddof = 1``, ``None`` for fewer than two values), ``n`` (values that
        exist) and ``values`` (the input, NaN as ``None``).
    """
    vals = [None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v) for v in values]
    present = np.array([v for v in vals if v is not None], dtype=float)
    n = int(present.size)
    return {
        "mean": float(np.mean(present)) if n else None,
        "std": float(np.std(present, ddof=1)) if n >= 2 else None,
        "min": float(np.min(present)) if n else None,
        "max": float(np.max(present)) if n else None,
        "n": n,
        "values": vals,
    }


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
