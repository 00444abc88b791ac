"""Tables 1-2 over several wave seeds: how much of the comparison is the sea.

``python -m amsv_blocks.analysis.studies.monte_carlo --out results/ [--quick] [--seeds 1 2 3 4]``

The paper (and ``analysis.studies.tables``) reports Tables 1-2 from one sea. This
study reruns the paper's three loops ``"ft-eso-los", "alos", "ilos"`` (``GUIDANCES``: the
registered laws of kind ``paper`` and ``baseline``) of
``systems.scenario.PAPER_SCENARIO`` with the white-noise seed changed
(``dataclasses.replace(PAPER_SCENARIO, seed=k)``; everything else, the path,
the initial state, the gains and the windows, stays), two runs at a time in
separate processes, and reports per law and per Table 1-2 metric the mean,
sample standard deviation, minimum and maximum across the seeds, and
whether the ranking of the laws on that metric is the same in every seed.
The FT loop's sideslip-estimate convergence time (within 0.1 deg) is
aggregated the same way.

The metrics are those of the tables, computed by the same function
(``amsv_blocks.systems.metrics.loop_metrics``, same windows); the runs go through
the same runner (``amsv_blocks.systems.run.run_many`` of ``systems.batch.job_spec``).

Writes ``monte_carlo.json`` (the ``data`` below), ``monte_carlo.md`` and
``monte_carlo_seeds.png`` (y_e RMS and settling time per law, one dot per
seed, with a box over them).

Missing values: a settling time that does not exist inside the transient
window ("not settled") and every metric of a diverged run are ``None``; the
statistics are taken over the values that exist (``n`` of them), and in a
ranking a missing value counts as the worst (``inf``: not settled is worse
than any settling time), equal to other missing ones.

``--quick`` runs the first 150 s of the scenario (as ``analysis.studies.tables
--quick``) on seeds 1 and 2 (CI); the full default is seeds 1-4 over the
whole path (12 runs, about 3 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import dataclasses
import numbers
import pathlib
import time

import numpy as np

from amsv_blocks.analysis.studies.report_io import write_stage_files
from amsv_blocks.guidance import laws_of_kind
from amsv_blocks.systems.batch import divergence_message, job_spec
from amsv_blocks.systems.metrics import TABLE12_KEYS, WEAR_KEYS, metrics_row
from amsv_blocks.systems.run import run_many
from amsv_blocks.systems.tables import GUIDANCE_LABEL, PAPER_TABLES, fmt, ranking, summary_stats
from amsv_blocks.systems.scenario import PAPER_SCENARIO, Scenario, quick_scenario

__all__ = [
    "GUIDANCES",
    "PAPER_LAW",
    "METRICS",
    "BETA_METRIC",
    "WEAR_METRICS",
    "WEAR_RANKED",
    "DEFAULT_SEEDS",
    "QUICK_SEEDS",
    "QUICK_T_FINAL_S",
    "check_seeds",
    "aggregate",
    "run_seeds",
    "monte_carlo_markdown",
    "make_figure",
    "make_monte_carlo",
    "main",
]

#: The paper's three loops (its law and its baselines, ``amsv_blocks.guidance.laws_of_kind``), in the tables' order.
GUIDANCES = laws_of_kind("paper", "baseline")
#: The paper's law, the one with the sideslip estimate ``BETA_METRIC`` reports.
PAPER_LAW = laws_of_kind("paper")[0]
#: The Table 1-2 metrics (keys of ``systems.metrics.loop_metrics``); lower is better for each.
METRICS = tuple(k for k, _label in TABLE12_KEYS)
#: The FT loop's sideslip-estimate convergence time (s), aggregated but not ranked.
BETA_METRIC = "beta_within_0p1deg_s"
#: The wear metrics (``systems.metrics.wear_metrics`` over the steady window), aggregated like the others.
WEAR_METRICS = tuple(k for k, _label, _share in WEAR_KEYS)
#: The wear metrics ranked across the laws (lower is better): reversals, time at the limit, travel, work.
WEAR_RANKED = ("tau_r_sign_changes_per_min", "tau_r_at_limit_frac", "tau_r_rate_mean", "work_J")
#: Seeds of the full study (seed 1 is the tables' sea).
DEFAULT_SEEDS = (1, 2, 3, 4)
#: Seeds of the quick study.
QUICK_SEEDS = (1, 2)
#: Simulated time of the quick study (s): the one ``analysis.studies.tables --quick`` uses.
QUICK_T_FINAL_S = 150.0

_LABELS = dict(TABLE12_KEYS)
_LABELS[BETA_METRIC] = "beta_hat within 0.1 deg (s)"
_LABELS.update({k: label for k, label, _share in WEAR_KEYS})


def check_seeds(seeds) -> tuple:
    """Validate wave seeds: a non-empty sequence of distinct non-negative integers.

    Parameters
    ----------
    seeds : sequence of int
        Wave seeds.

    Returns
    -------
    tuple of int

    Raises
    ------
    ValueError
        Naming the bad value: empty, not an integer, negative or repeated.
    """
    if isinstance(seeds, (str, bytes)) or not hasattr(seeds, "__iter__"):
        raise ValueError(f"seeds must be a sequence of integers, got {seeds!r}")
    given, seeds = seeds, list(seeds)
    if not seeds:
        raise ValueError(f"seeds must not be empty, got {given!r}")
    out = []
    for s in seeds:
        if isinstance(s, bool) or not isinstance(s, numbers.Integral):
            raise ValueError(f"seeds must be integers, got {s!r}")
        if s < 0:
            raise ValueError(f"seeds must be non-negative, got {s!r}")
        if int(s) in out:
            raise ValueError(f"seeds must be distinct, got {int(s)!r} twice in {seeds!r}")
        out.append(int(s))
    return tuple(out)


def aggregate(per_seed: dict) -> dict:
    """The study's numbers from the per-seed metrics (pure: no runs, no files).

    Parameters
    ----------
    per_seed : dict
        ``seed -> guidance -> metric -> value`` (``None`` for a missing
        value), or ``seed -> guidance -> None`` for a diverged run. Every seed
        has the same laws.

    Returns
    -------
    dict
        ``seeds`` (in the input's order); per law ``guidance -> metric ->
        {mean, std, min, max, n, values}`` for the ``METRICS`` present in
        the input (and ``BETA_METRIC`` for the FT loop, if present);
        ``rankings`` (``metric -> seed -> ranking string``),
        ``ranking_consistent`` (``metric -> bool``: the same ranking in every
        seed) and ``diverged`` (``guidance -> [seeds]``). The
        ``WEAR_METRICS`` present are aggregated per law the same way,
        and the ``WEAR_RANKED`` ones ranked in ``wear_rankings`` and
        ``wear_ranking_consistent``.
    """
    if not per_seed:
        raise ValueError("per_seed must not be empty")
    seeds = list(per_seed)
    laws = list(per_seed[seeds[0]])
    for s in seeds:
        if list(per_seed[s]) != laws:
            raise ValueError(f"seed {s!r} has laws {list(per_seed[s])}, seed {seeds[0]!r} has {laws}")
    present = {m for s in seeds for g in laws if per_seed[s][g] for m in per_seed[s][g]}
    metrics_here = [m for m in METRICS if m in present]
    wear_here = [m for m in WEAR_METRICS if m in present]

    def value(s, g, m):
        row = per_seed[s][g]
        return None if row is None else row.get(m)

    data = {"seeds": seeds}
    for g in laws:
        keys = metrics_here + ([BETA_METRIC] if g == PAPER_LAW and BETA_METRIC in present else []) + wear_here
        data[g] = {m: summary_stats([value(s, g, m) for s in seeds]) for m in keys}
    rankings = {m: {s: ranking({g: value(s, g, m) for g in laws}) for s in seeds} for m in metrics_here}
    data["rankings"] = rankings
    data["ranking_consistent"] = {m: len(set(r.values())) == 1 for m, r in rankings.items()}
    wear_rank = {m: {s: ranking({g: value(s, g, m) for g in laws}) for s in seeds} for m in WEAR_RANKED if m in wear_here}
    data["wear_rankings"] = wear_rank
    data["wear_ranking_consistent"] = {m: len(set(r.values())) == 1 for m, r in wear_rank.items()}
    data["diverged"] = {g: [s for s in seeds if per_seed[s][g] is None] for g in laws}
    return data


def _scenarios(quick: bool, seeds) -> dict:
    base = quick_scenario(QUICK_T_FINAL_S) if quick else PAPER_SCENARIO
    return {s: dataclasses.replace(base, seed=s) for s in seeds}


def run_seeds(scenarios: dict, workers: int | None = None, verbose: bool = True):
    """Run the three loops for every ``seed -> Scenario``; per-seed metrics and timings.

    Parameters
    ----------
    scenarios : dict
        ``seed -> Scenario``.
    workers : int, optional
        Processes (default two).
    verbose : bool
        Print one line per run.

    Returns
    -------
    (dict, dict, dict)
        ``per_seed`` (``seed -> guidance -> loop_metrics subset`` or ``None``
        if diverged), ``timings`` (``"<law> seed <k>" -> {sim_s, wall_s,
        rtf}``) and ``diverged`` (``"<law> seed <k>" -> message``).
    """
    jobs = [(g, "1", sc, None) for s, sc in scenarios.items() for g in GUIDANCES]
    keys = [(s, g) for s in scenarios for g in GUIDANCES]
    per_seed = {s: {} for s in scenarios}
    timings, diverged = {}, {}
    wanted = METRICS + (BETA_METRIC,)
    runs = run_many([job_spec(j) for j in jobs], "processes", workers=workers, on_diverged="return")
    for (s, g), res in zip(keys, map(divergence_message, runs)):
        name = f"{g} seed {s}"
        if isinstance(res, str):
            per_seed[s][g] = None
            diverged[name] = res
            if verbose:
                print(f"  {name}: diverged: {res}", flush=True)
            continue
        per_seed[s][g] = m = metrics_row(res, wanted)
        timings[name] = {"sim_s": float(res.t[-1]), "wall_s": res.wall_s, "rtf": res.rtf}
        if verbose:
            ts = m["settling_time_s"]
            print(f"  {g:>10s}  seed {s:>3d}: {res.t[-1]:6.0f} s simulated in {res.wall_s:5.1f} s wall "
                  f"({res.rtf:4.0f}x); y_e RMS {m['ye_rms_m']:.4g} m, "
                  f"settling {fmt(ts)}{'' if ts is None else ' s'}", flush=True)  # fmt: skip
    return per_seed, timings, diverged


def _cell(v, digits=4):
    return "-" if v is None else fmt(v, digits)


def monte_carlo_markdown(data: dict, scenario: Scenario) -> str:
    """The study as Markdown: statistics per law and metric, rankings, the paper's single sea.

    Parameters
    ----------
    data : dict
        The study's numbers.
    scenario : Scenario
        The base scenario.

    Returns
    -------
    str
        The report section.
    """
    seeds = data["seeds"]
    sc = scenario
    lines = [
        f"Wave seeds {', '.join(str(s) for s in seeds)} (seed {PAPER_SCENARIO.seed} is the tables' sea); "
        f"otherwise the tables' scenario: H1/3 = {sc.hs_m} m, cruise {sc.u_cruise} m/s, "
        f"initial y_e = {sc.y_e0_m} m, dt = {sc.dt_s} s, "
        + ("the first " + f"{sc.t_final():.0f} s (quick). " if sc.t_final_s is not None else "the whole path. ")
        + f"Settling band {100 * sc.settle_fraction:.0f} % of |y_e(0)| inside the transient window; "
        f"steady state from {sc.steady_start_s:.0f} s (analysis.studies.tables).",
        "",
        "Mean, sample standard deviation, min and max across seeds; n = seeds with a value "
        "(a settling time that does not exist is not counted); paper = its single sea.",
        "",
        "| law | quantity | mean | std | min | max | n | paper | per seed |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for g in GUIDANCES:
        if g not in data:
            continue
        for m, st in data[g].items():
            paper = PAPER_TABLES["guidance"][g].get(m, 0.2 if m == BETA_METRIC and g == PAPER_LAW else None)
            per = ", ".join("not settled" if v is None else fmt(v) for v in st["values"])
            lines.append(
                f"| {GUIDANCE_LABEL[g]} | {_LABELS[m]} | {_cell(st['mean'])} | {_cell(st['std'], 2)} | "
                f"{_cell(st['min'])} | {_cell(st['max'])} | {st['n']} | {_cell(paper)} | {per} |"
            )
    lines += ["", "Ranking of the laws (best first; 'not settled' counts as the worst) and whether it holds in every seed:",
              "", "| quantity | same in every seed | rankings (per seed) |", "|---|---|---|"]  # fmt: skip
    for m, per in list(data["rankings"].items()) + list(data.get("wear_rankings", {}).items()):
        distinct = list(dict.fromkeys(per.values()))
        text = "; ".join(f"{r} (seed{'s' if sum(v == r for v in per.values()) > 1 else ''} "
                         f"{', '.join(str(s) for s, v in per.items() if v == r)})" for r in distinct)  # fmt: skip
        same = data["ranking_consistent"][m] if m in data["ranking_consistent"] else data["wear_ranking_consistent"][m]
        lines.append(f"| {_LABELS[m]} | {'yes' if same else 'no'} | {text} |")
    bad = {g: s for g, s in data["diverged"].items() if s}
    if bad:
        lines += ["", "Diverged runs: " + "; ".join(f"{g}: seeds {s}" for g, s in bad.items()) + "."]
    return "\n".join(lines) + "\n"


def make_figure(data: dict, out_dir) -> str:
    """Strip plot with boxes: y_e RMS and settling time per law, one dot per seed.

    Log scales (the laws differ by orders of magnitude); each law's mean and
    standard deviation are written under its dots, the paper's single-sea
    value is a cross.

    Parameters
    ----------
    data : dict
        The study's numbers.
    out_dir : str or pathlib.Path
        Output folder (created).

    Returns
    -------
    str
        The figure's path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    laws = [g for g in GUIDANCES if g in data]
    n_seeds = len(data["seeds"])
    for ax, m in ((axes[0], "ye_rms_m"), (axes[1], "settling_time_s")):
        for i, g in enumerate(laws):
            st = data[g][m]
            vals = [v for v in st["values"] if v is not None]
            if vals:
                ax.boxplot([vals], positions=[i], widths=0.5, showfliers=False)
                jitter = np.linspace(-0.12, 0.12, len(vals)) if len(vals) > 1 else np.zeros(1)
                ax.plot(i + jitter, vals, "o", ms=5, alpha=0.8, color=f"C{i}")
                spread = "" if st["std"] is None else f" +- {st['std']:.2g}"
                ax.annotate(f"{st['mean']:.4g}{spread}", (i, st["min"]), xytext=(0, -14),
                            textcoords="offset points", ha="center", fontsize=8)  # fmt: skip
            if st["n"] < n_seeds:
                ax.annotate(f"not settled\nin {n_seeds - st['n']} of {n_seeds} seeds", (i, 0.1),
                            xycoords=("data", "axes fraction"), ha="center", fontsize=8)  # fmt: skip
            paper = PAPER_TABLES["guidance"][g][m]
            ax.plot(i + 0.3, paper, "x", color="r", ms=7, label="paper (one sea)" if i == 0 else None)
        ax.set_xticks(range(len(laws)), [GUIDANCE_LABEL[g] for g in laws], fontsize=8)
        ax.set_xlim(-0.6, len(laws) - 0.3)
        ax.set_yscale("log")
        ax.margins(y=0.12)
        ax.set_ylabel(_LABELS[m])
        ax.grid(True, axis="y", which="both", alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    fig.suptitle(f"Tables 1-2 across wave seeds {', '.join(str(s) for s in data['seeds'])} "
                 "(one dot per seed; mean +- std below)")  # fmt: skip
    fig.tight_layout()
    path = pathlib.Path(out_dir) / "monte_carlo_seeds.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def make_monte_carlo(out_dir, quick: bool = False, seeds=None, workers: int | None = None) -> dict:
    """Run the study and write ``monte_carlo.json``, ``monte_carlo.md`` and the figure.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Output folder (created).
    quick : bool
        The first 150 s of the scenario, seeds ``QUICK_SEEDS`` by default (CI).
    seeds : sequence of int, optional
        Wave seeds (default ``DEFAULT_SEEDS``, or ``QUICK_SEEDS`` in quick mode).
    workers : int, optional
        Parallel processes (default 2).

    Returns
    -------
    dict
        ``files``, ``data`` (``aggregate``'s result), ``markdown`` and
        ``timings`` (per run and ``total_wall_s``): the stage contract of
        ``analysis.studies.reproduce``.
    """
    seeds = check_seeds((QUICK_SEEDS if quick else DEFAULT_SEEDS) if seeds is None else seeds)
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scenarios = _scenarios(quick, seeds)
    print(f"Monte Carlo over wave seeds {list(seeds)}: {3 * len(seeds)} runs{' (quick)' if quick else ''}",
          flush=True)  # fmt: skip
    t0 = time.perf_counter()
    per_seed, timings, diverged = run_seeds(scenarios, workers=workers)
    timings["total_wall_s"] = time.perf_counter() - t0
    data = aggregate(per_seed)
    if diverged:
        data["diverged_messages"] = diverged
    md = monte_carlo_markdown(data, scenarios[seeds[0]])
    md += f"\n{3 * len(seeds)} runs in {timings['total_wall_s']:.1f} s wall (two processes).\n"
    fig = make_figure(data, out)
    json_path, md_path = write_stage_files(
        out, "monte_carlo", "Tables 1-2 across wave seeds", {**data, "timings": timings}, md, fig
    )
    return {"files": [str(md_path), str(json_path), fig], "data": data, "markdown": md, "timings": timings}


def main(argv=None):
    """Command line of the study (``--help`` lists the options).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).
    """
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.studies.monte_carlo", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", help="output folder (default: results/)")
    ap.add_argument("--quick", action="store_true", help="the first 150 s, seeds 1 2 (CI)")
    ap.add_argument("--seeds", type=int, nargs="+", default=None, help="wave seeds (default 1 2 3 4; quick: 1 2)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    res = make_monte_carlo(args.out, quick=args.quick, seeds=args.seeds)
    print(res["markdown"])
    print(f"wrote {len(res['files'])} files to {args.out}/ in {time.perf_counter() - t0:.1f} s wall")


if __name__ == "__main__":
    main()
