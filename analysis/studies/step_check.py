"""Numerical honesty: halving the RK4 step changes no reported number by 5 % or more.

``python -m amsv_blocks.analysis.studies.step_check --out results/ [--quick] [--dt 0.025] [--quarter] [--fair] [--studies]``

Runs the five table runs (``amsv_blocks.systems.batch.RUNS``) and the
wave-filter runs (``FILTER_RUNS``: the three laws with the heading filter,
and with the heading and cross-track filters) at the step ``dt``
(default the scenario's ``dt_s``) and at ``dt / 2`` (``--quarter``: and at
``dt / 4``) with the *same* sea: the white noise is drawn on the scenario's
own grid (``noise_dt_s``) and held, so every run integrates the same
differential equation with the same inputs. Checked, per pair of
consecutive steps:

* every Table 1-3 entry (``amsv_blocks.systems.tables.tables_from_runs``);
* every wear metric of every run (``actuators``: both thrusters' RMS, peak,
  time at the limit, reversals per minute, mean absolute rate, power above
  2 Hz and in the wave band, and the mechanical work;
  ``amsv_blocks.systems.metrics.wear_metrics`` over the steady window);
* every filter run's settling time, ``y_e`` max and RMS and wear metrics
  (``filters``);
* with ``--fair``: every held-out number of the fair comparison
  (``fair_scoring.score_run``: tracking, ``tau_r`` wear, the cost and the
  surge force's) for every law and regime with the stored tuned gains, on
  held-out seed 2001 (``fair``);
* with ``--studies``: the other studies' own loops (``studies``): the
  navigation study's four noisy-sensor cases (FT-ESO-LOS, raw and filtered,
  with and without gyro bias) and the low-sideslip study's two variants
  (direct path at 3 m/s and at 1.5 m/s in a calm sea) for the three laws;
  their Table 1-2 metrics and wear metrics. (The Monte Carlo study runs the
  table loops on other seas.)

The rule (``compare_entries``):

relative entries
    ``|a(dt/2) - a(dt)| / |a(dt/2)| < 5 %``.
shares (a fraction of time or of variance, ``*_frac``)
    in absolute points: ``|a(dt/2) - a(dt)| < 0.05`` (5 percentage points),
    since a relative change of a share near 0 says nothing (0.16 % against
    0.15 % of the power above 2 Hz is a 5 % ratio and no difference).
resolution-limited (labelled, not hidden)
    a length below ``FLOOR_M`` = 1 mm at both steps, and a reversal
    rate below ``FLOOR_PER_MIN`` = 1 per minute at both steps (a handful
    of sign changes in the window: a count, not a rate). The FT loop's
    along-track error ``x_e`` is the length case: the path-point law (35)
    drives it with ``k1 sig^rho2(x_e)``, whose slope is infinite at 0, so a
    fixed step leaves a chatter whose size scales like ``dt^1.8`` (RMS 0.10
    mm at 0.05 s, 0.03 mm at 0.025 s). Such an entry is printed with its
    change and counted as "resolution-limited"; it does not fail the check.

A settling time that does not exist at either step ("not settled") counts as
unchanged when it is missing at both steps, and as a failure otherwise.

Writes ``step_check.json`` (``steps``, ``rows``: per entry ``label``,
``group`` (``table`` / ``wear`` / ``filters`` / ``fair`` / ``studies``), ``run``, ``key``, ``kind`` (``relative`` /
``share``), ``values`` (one per step), per consecutive pair ``change`` and
``ok``, ``below_floor``, ``tolerance``, ``ok``; ``passed``) and
``step_check.md``; the command exits with status 1 if an entry fails.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys
import time

from amsv_blocks.systems.batch import FILTER_RUNS, RUNS, run_all, run_jobs
from amsv_blocks.systems.metrics import TABLE12_KEYS, WEAR_KEYS, metrics_row
from amsv_blocks.systems.tables import FILTER_KEYS, GUIDANCE_LABEL, fmt, tables_from_runs
from amsv_blocks.systems.scenario import PAPER_SCENARIO, quick_scenario

__all__ = ["TOLERANCE", "SHARE_TOLERANCE", "FLOOR_M", "FLOOR_PER_MIN", "FAIR_SEEDS", "FAIR_KEYS", "entries",
           "compare_entries", "compare_tables", "fair_rows", "study_jobs", "study_rows", "step_check", "step_check_markdown", "main"]  # fmt: skip

#: Largest relative change allowed by the issue.
TOLERANCE = 0.05
#: Largest change of a share allowed, in absolute points (0.05 = 5 percentage points).
SHARE_TOLERANCE = 0.05
#: Lengths below this at both steps are resolution-limited (m).
FLOOR_M = 1e-3
#: Reversal rates below this at both steps are resolution-limited (1/min).
FLOOR_PER_MIN = 1.0

#: Held-out seeds of the fair comparison's step check.
FAIR_SEEDS = (2001,)
#: The fair comparison's per-run numbers checked (``fair_scoring.score_run`` keys).
FAIR_KEYS = ("ye_rms_m", "ye_max_m", "settling_time_s", "overshoot_pct", "tau_r_rms_Nm", "tau_r_rate_mean_Nmps",
             "tau_r_at_limit_frac", "tau_r_sign_changes_per_min", "tau_r_power_band_frac",
             "tau_r_power_above_f_high_frac", "tau_u_rms_N", "tau_u_rate_mean_Nps", "tau_u_at_limit_frac", "work_J",
             "cost")  # fmt: skip

_SHARE = {k for k, _label, share in WEAR_KEYS if share}


def entries(tables: dict) -> list[tuple]:
    """Every checked number of ``tables_from_runs``'s result.

    Parameters
    ----------
    tables : dict
        ``amsv_blocks.systems.tables.tables_from_runs``.

    Returns
    -------
    list of tuple
        ``(label, group, run, key, value)``: the Table 1-3 entries
        (``group = "table"``), then the wear metrics of every run
        (``"wear"``; ``run`` is ``"<law> mass <key>"``), the filter runs
        (``"filters"``, ``run`` ``"<law> filters <case>"``) and the fair
        comparison's runs (``"fair"``, ``run`` ``"<law> <regime> seed <s>"``)
        where ``tables`` has them.
    """
    out = []
    for g, row in tables["guidance"].items():
        for key, v in row.items():
            out.append((f"{g}.{key}", "table", f"{g} mass 1", key, v))
    for m, row in tables["mass"].items():
        for key, v in row.items():
            out.append((f"mass {m}.{key}", "table", f"ft-eso-los mass {m}", key, v))
    wear = tables["actuators"]
    runs = [(f"{g} mass 1", w) for g, w in wear["guidance"].items()]
    runs += [(f"ft-eso-los mass {m}", w) for m, w in wear["mass"].items() if m != "1"]
    for run, w in runs:
        for key, _label, _share in WEAR_KEYS:
            out.append((f"{run}.{key}", "wear", run, key, None if w is None else w[key]))
    for case, by_law in tables.get("filters", {}).items():
        if case == "off":  # the plain runs, checked above
            continue
        for g, m in by_law.items():
            run = f"{g} filters {case}"
            for key in FILTER_KEYS + tuple(k for k, _label, _share in WEAR_KEYS):
                out.append((f"{run}.{key}", "filters", run, key, m[key]))
    for run, row in tables.get("studies", {}).items():
        for key in tuple(k for k, _ in TABLE12_KEYS) + tuple(k for k, _label, _share in WEAR_KEYS):
            out.append((f"{run}.{key}", "studies", run, key, None if row is None else row[key]))
    for run, row in tables.get("fair", {}).items():
        for key in FAIR_KEYS:
            v = row.get(key)
            out.append((f"{run}.{key}", "fair", run, key, None if v is None or not math.isfinite(v) else float(v)))
    return out


def _change(a, b, share: bool) -> float:
    """The change from ``a`` (coarse) to ``b`` (fine): absolute for a share, else relative to ``b``."""
    if a is None or b is None:
        return 0.0 if a is None and b is None else math.inf
    if share:
        return abs(a - b)
    if b == 0.0:
        return 0.0 if a == 0.0 else math.inf
    return abs(a - b) / abs(b)


def _below_floor(key: str, values) -> bool:
    if any(v is None for v in values):
        return False
    if key.endswith("_m"):
        return max(abs(v) for v in values) < FLOOR_M
    if key.endswith("_sign_changes_per_min"):
        return max(abs(v) for v in values) < FLOOR_PER_MIN
    return False


def compare_entries(per_step: list[dict]) -> list[dict]:
    """Per entry: the values at each step, the change between consecutive steps, pass / fail.

    Parameters
    ----------
    per_step : list of dict
        ``tables_from_runs`` results, coarsest step first (each next step
        half the previous).

    Returns
    -------
    list of dict
        Per entry: ``label``, ``group``, ``run``, ``key``, ``kind``
        (``"relative"`` or ``"share"``), ``tolerance``, ``values``,
        ``changes`` (one per consecutive pair: relative, or absolute for a
        share), ``pair_ok``, ``below_floor`` (at the two finest steps) and
        ``ok`` (the finest pair within the tolerance, or resolution-limited).
        The finest pair decides: a coarser pair that fails shows why the
        step was halved.

    Raises
    ------
    ValueError
        Fewer than two steps.
    """
    if len(per_step) < 2:
        raise ValueError(f"compare_entries needs at least two steps, got {len(per_step)}")
    columns = [entries(t) for t in per_step]
    rows = []
    for k, (label, group, run, key, _v) in enumerate(columns[0]):
        values = [col[k][4] for col in columns]
        share = key in _SHARE
        tol = SHARE_TOLERANCE if share else TOLERANCE
        changes = [_change(a, b, share) for a, b in zip(values, values[1:])]
        pair_ok = [c < tol for c in changes]
        floor = _below_floor(key, values[-2:])
        rows.append({"label": label, "group": group, "run": run, "key": key,
                     "kind": "share" if share else "relative", "tolerance": tol, "values": values,
                     "changes": changes, "pair_ok": pair_ok, "below_floor": floor,
                     "ok": pair_ok[-1] or floor})  # fmt: skip
    return rows


def compare_tables(coarse: dict, fine: dict) -> list[dict]:
    """Table 1-3 entries only, at two steps: ``label``, ``coarse``, ``fine``, ``rel_change``, ``below_floor``, ``ok``.

    Parameters
    ----------
    coarse, fine : dict
        ``guidance`` and ``mass`` sections of ``tables_from_runs`` at
        ``dt`` and ``dt / 2``.

    Returns
    -------
    list of dict
        Per entry, the rule of ``compare_entries`` (these entries are
        not shares).
    """
    def table_entries(tables):
        for g, row in tables["guidance"].items():
            for key, v in row.items():
                yield f"{g}.{key}", key, v
        for m, row in tables["mass"].items():
            for key, v in row.items():
                yield f"mass {m}.{key}", key, v

    fine_d = {label: v for label, _key, v in table_entries(fine)}
    rows = []
    for label, key, a in table_entries(coarse):
        b = fine_d[label]
        rel = _change(a, b, share=False)
        floor = _below_floor(key, (a, b))
        rows.append({"label": label, "coarse": a, "fine": b, "rel_change": rel, "below_floor": floor,
                     "ok": rel < TOLERANCE or floor})  # fmt: skip
    return rows


def _score_job(job: tuple) -> dict:
    """``fair_scoring.score_run(*job)``: one fair-comparison run (a module-level worker: it pickles)."""
    from .fair_scoring import score_run

    return score_run(*job)


def fair_rows(step: float, quick: bool = False, seeds=FAIR_SEEDS, workers: int | None = None,
              gains_path=None) -> dict:
    """The fair comparison's held-out rows at one step, with the stored tuned gains.

    Parameters
    ----------
    step : float
        RK4 step (s).
    quick : bool
        150 s runs.
    seeds : sequence of int
        Held-out seeds.
    workers : int, optional
        Processes (default two).
    gains_path : str or Path, optional
        The tuned gains (default the stored ``fair_gains.json``).

    Returns
    -------
    dict
        ``"<law> <regime> seed <s>" -> fair_scoring.score_run`` row, for
        every available law and regime of the gains file.
    """
    from amsv_blocks.systems.executor import map_ordered

    from . import fair_protocol as fp

    gains = fp.load_gains(fp.GAINS_FILE if gains_path is None else gains_path)
    jobs = [(law, regime, int(seed), entry["gains"], 150.0 if quick else None, step)
            for regime in fp.REGIMES for law, entry in gains["regimes"].get(regime, {}).items()
            if entry.get("available") for seed in seeds]  # fmt: skip
    rows = map_ordered(_score_job, jobs, executor="processes", workers=workers or 2)
    return {f"{law} {regime} seed {seed}": row for (law, regime, seed, *_r), row in zip(jobs, rows)}


def study_jobs(quick: bool = False) -> dict:
    """The other studies' loops: ``label -> (guidance, Scenario)``.

    Parameters
    ----------
    quick : bool
        The studies' quick scenarios.

    Returns
    -------
    dict
        The navigation study's cases but ``perfect`` (the table run) and the
        low-sideslip study's variants but the tables' scenario, for each of
        its laws.
    """
    from .low_sideslip import GUIDANCES, variant_scenarios
    from .navigation import navigation_cases

    base = quick_scenario() if quick else PAPER_SCENARIO
    out = {f"navigation {name}": ("ft-eso-los", sc) for name, sc in navigation_cases(base).items() if name != "perfect"}
    for name, (_desc, sc) in variant_scenarios(quick).items():
        if sc.planner == PAPER_SCENARIO.planner and sc.u_cruise == PAPER_SCENARIO.u_cruise:
            continue  # the tables' own scenario
        out.update({f"low-sideslip {name} {g}": (g, sc) for g in GUIDANCES})
    return out


def study_rows(step: float, quick: bool = False, workers: int | None = None) -> dict:
    """``study_jobs`` at one step: ``label -> loop_metrics`` (Table 1-2 keys and wear), ``None`` if diverged.

    Parameters
    ----------
    step : float
        RK4 step (s).
    quick : bool
        The studies' quick scenarios.
    workers : int, optional
        Processes (default two).

    Returns
    -------
    dict
        ``label -> {TABLE12_KEYS..., WEAR_KEYS...}`` or ``None``.
    """
    jobs = study_jobs(quick)
    results = run_jobs([(g, "1", sc, step) for g, sc in jobs.values()], workers=workers)
    out = {}
    for label, res in zip(jobs, results):
        if isinstance(res, str):
            out[label] = None
            continue
        out[label] = metrics_row(res, (k for k, _ in TABLE12_KEYS))
    return out


def step_check(dt: float | None = None, quick: bool = False, levels: int = 2, workers: int | None = None,
               fair: bool = False, studies: bool = False) -> dict:
    """Run the five runs and the filter runs at ``dt``, ``dt / 2`` (... ``dt / 2^(levels-1)``) and compare.

    Parameters
    ----------
    dt : float, optional
        Coarsest step (s), default the scenario's ``dt_s``.
    quick : bool
        The first 150 s only (CI).
    levels : int
        Number of steps, ``>= 2`` (3 adds ``dt / 4``).
    workers : int, optional
        Processes (default two).
    fair : bool
        Also the fair comparison's runs (``fair_rows``).
    studies : bool
        Also the other studies' loops (``study_rows``).

    Returns
    -------
    dict
        ``steps`` (s), ``scenario`` (``dt_s``, ``noise_dt_s``, windows),
        ``rows`` (``compare_entries``), ``passed``, ``worst`` (the held
        entry with the largest change relative to its tolerance) and
        ``wall_s`` per step.

    Raises
    ------
    ValueError
        A step that is not positive, or ``levels < 2``.
    """
    scenario = quick_scenario(150.0) if quick else PAPER_SCENARIO
    dt = scenario.dt_s if dt is None else float(dt)
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be a positive step (s), got {dt!r}")
    if int(levels) != levels or levels < 2:
        raise ValueError(f"levels must be an integer >= 2, got {levels!r}")
    steps = [dt / 2**k for k in range(int(levels))]
    per_step, walls = [], []
    for step in steps:
        t0 = time.perf_counter()
        print(f"table and filter runs at dt = {step} s", flush=True)
        tables = tables_from_runs(run_all(scenario, dt=step, workers=workers, jobs=RUNS + FILTER_RUNS,
                                          progress=print))  # fmt: skip
        if fair:
            print(f"fair comparison runs at dt = {step} s", flush=True)
            tables["fair"] = fair_rows(step, quick, workers=workers)
        if studies:
            print(f"study runs at dt = {step} s", flush=True)
            tables["studies"] = study_rows(step, quick, workers=workers)
        per_step.append(tables)
        walls.append(time.perf_counter() - t0)
        print(f"  {walls[-1]:.1f} s wall", flush=True)
    rows = compare_entries(per_step)
    held = [r for r in rows if not r["below_floor"]]
    worst = max(held, key=lambda r: r["changes"][-1] / r["tolerance"]) if held else None
    return {
        "steps": steps,
        "scenario": {"dt_s": scenario.dt_s, "noise_dt_s": scenario.noise_dt_s, "t_final_s": scenario.t_final(),
                     "steady_start_s": scenario.steady_start_s},  # fmt: skip
        "tolerance": TOLERANCE, "share_tolerance": SHARE_TOLERANCE,
        "floor_m": FLOOR_M, "floor_per_min": FLOOR_PER_MIN,
        "rows": rows,
        "passed": all(r["ok"] for r in rows),
        "worst": None if worst is None else {"label": worst["label"], "change": worst["changes"][-1],
                                             "kind": worst["kind"]},  # fmt: skip
        "wall_s": walls,
    }  # fmt: skip


def _change_cell(r: dict, c: float) -> str:
    if math.isinf(c):
        return "missing at one step"
    return f"{100 * c:.2f} pt" if r["kind"] == "share" else f"{100 * c:.3f} %"


def step_check_markdown(result: dict) -> str:
    """The check as Markdown: one row per entry, values at each step, changes, verdict.

    Parameters
    ----------
    result : dict
        ``step_check``.

    Returns
    -------
    str
        The tables (Tables 1-3 entries, then the wear metrics) and the verdict.
    """
    steps = result["steps"]
    head = ("| entry | " + " | ".join(f"dt = {s:g} s" for s in steps) + " | "
            + " | ".join(f"change {a:g} -> {b:g}" for a, b in zip(steps, steps[1:])) + " | verdict |")  # fmt: skip
    rule = "|---|" + "---|" * (2 * len(steps))
    lines = [f"Steps {', '.join(f'{s:g}' for s in steps)} s, the same sea (noise held on its "
             f"{result['scenario']['noise_dt_s']:g} s grid). Relative change for values, absolute points (pt) "
             f"for shares; tolerance {100 * result['tolerance']:.0f} % / {100 * result['share_tolerance']:.0f} pt "
             "on the finest pair. Resolution-limited: lengths under 1 mm and reversal rates under 1/min at "
             "both finest steps.", ""]  # fmt: skip
    groups = (("table", "**Tables 1-3**"), ("wear", "**Wear metrics** (steady window)"),
              ("filters", "**Wave-filter runs** (steady window)"),
              ("fair", "**Fair comparison** (stored tuned gains, held-out seed)"),
              ("studies", "**Study runs** (navigation and low-sideslip loops, steady window)"))  # fmt: skip
    for group, title in groups:
        if not any(r["group"] == group for r in result["rows"]):
            continue
        lines += [title, "", head, rule]
        for r in (r for r in result["rows"] if r["group"] == group):
            label = r["label"]
            if group == "wear":
                g, _, rest = r["run"].partition(" mass ")
                label = f"{GUIDANCE_LABEL[g]}{'' if rest == '1' else f', mass {rest} m'}: {r['key']}"
            elif group == "filters":
                g, _, case = r["run"].partition(" filters ")
                label = f"{GUIDANCE_LABEL[g]}, {case}: {r['key']}"
            elif group in ("fair", "studies"):
                label = f"{r['run']}: {r['key']}"
            vals = [fmt(v, 5) for v in r["values"]]
            ch = [_change_cell(r, c) for c in r["changes"]]
            verdict = "resolution-limited" if r["below_floor"] and not r["pair_ok"][-1] else (
                "ok" if r["ok"] else "FAIL")
            lines.append(f"| {label} | " + " | ".join(vals + ch) + f" | {verdict} |")
        lines.append("")
    n_fail = sum(not r["ok"] for r in result["rows"])
    floored = [r["label"] for r in result["rows"] if r["below_floor"] and not r["pair_ok"][-1]]
    w = result["worst"]
    worst = "every entry resolution-limited" if w is None else (
        f"largest held change {_change_cell(w, w['change'])} ({w['label']})")
    lines.append(f"{len(result['rows'])} entries; {n_fail} fail{'s' if n_fail == 1 else ''}; {worst}.")
    if floored:
        lines.append(f"Resolution-limited (beyond the tolerance but under the floor): {', '.join(floored)}.")
    lines.append(f"Verdict: {'PASS' if result['passed'] else 'FAIL'}.")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    """Command line of the study (``--help`` lists the options).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).

    Returns
    -------
    int
        Exit status: 1 if an entry fails.
    """
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.studies.step_check", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", help="output folder (default: results/)")
    ap.add_argument("--dt", type=float, default=None, help="coarsest RK4 step (s), default the scenario's")
    ap.add_argument("--quick", action="store_true", help="the first 150 s only")
    ap.add_argument("--quarter", action="store_true", help="also run dt / 4")
    ap.add_argument("--fair", action="store_true", help="also the fair comparison's runs (stored tuned gains)")
    ap.add_argument("--studies", action="store_true", help="also the navigation and low-sideslip studies' loops")
    args = ap.parse_args(argv)
    result = step_check(args.dt, args.quick, levels=3 if args.quarter else 2, fair=args.fair, studies=args.studies)
    md = step_check_markdown(result)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "step_check.json").write_text(json.dumps(result, indent=2, allow_nan=True))
    (out / "step_check.md").write_text("# Step check\n\n" + md)
    print(md)
    return 0 if result["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
