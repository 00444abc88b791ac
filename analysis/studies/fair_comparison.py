"""The fair comparison of the guidance laws: the report stage and the command line.

Tracking and capture scored apart, every law at its best by one protocol,
held-out seas (``docs/fair_comparison.md``). The protocol's definitions are
in ``.fair_protocol``, the runs and their scores in ``.fair_scoring``,
the tuning and the held-out campaign in ``.fair_campaign``. This module
scores the stored gains (it does not tune), summarises the table per regime
and law, tests the laws pairwise and draws the figures.

Per regime and variant (a law, or ``<law>+capture`` with its capture option):
``tracking{metric{mean, std, ci95}}`` over the held-out seeds, ``capture
{offset_m{settling_time_s, overshoot_pct, lost}}``, ``at_limit{straight,
overall}`` (share of the tracking window with ``|tau_r| >= 0.99 tau_r_max``,
the applied moment), ``gains_at_bound``, ``flat``; per regime the paired
Wilcoxon signed-rank tests on the tracking metrics (Holm over the pairs).

Commands::

    python -m amsv_blocks.analysis.studies.fair_comparison --tune [--regime feasible] [--budget 36]
        tunes and writes amsv_blocks/data/fair_gains.json (other regimes' gains carried, marked)
    python -m amsv_blocks.analysis.studies.fair_comparison --campaign --out results/
        the held-out campaign: fair_comparison_runs.parquet, fair_comparison.json/.md, the figures
    python -m amsv_blocks.analysis.studies.reproduce --stage fair_comparison
        the report stage (the same as --campaign)
"""

from __future__ import annotations

import argparse
import math
import pathlib
import time
from collections.abc import Mapping, Sequence

import numpy as np

from amsv_blocks.analysis import stats

from . import fair_campaign as fcamp
from . import fair_protocol as fp
from . import fair_scoring as fs

__all__ = ["QUICK_T_FINAL", "WILCOXON_METRICS", "summarise", "ranking", "make_fair_comparison", "main"]

#: The quick report's run length (s).
QUICK_T_FINAL = 900.0
#: Tracking metrics tested pairwise.
WILCOXON_METRICS = ("ye_rms_m", "ye_max_m", "cost")
_AT_LIMIT_OK = {"straight": 0.05, "overall": 0.10}


def _summary(values) -> dict:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not v.size:
        return {"mean": None, "std": None, "ci95": [None, None], "n": 0}
    s = stats.summarize(v)
    return {"mean": s["mean"], "std": s["std"], "ci95": list(s["ci95"]), "n": s["n"]}


def _regime_meta(regime: str) -> dict:
    sc = fp.regime_scenario(regime)
    path = fp.regime_path(regime)
    s = np.linspace(0.0, path.length, 20001)
    return {
        "actuator_limits": bool(sc.actuator_limits),
        "actuator_model": fp.actuator_model() if sc.actuator_limits else "none",
        "heading": fp.heading_of(regime),
        "u_cruise_mps": float(sc.u_cruise),
        "kappa_max_1pm": None if regime == "paper" else fp.FEASIBLE.kappa_max,
        "filters": dict(fp.FILTERS) if regime == "feasible-filtered" else {},
        "path_peak_kappa_1pm": float(np.max(np.abs(np.asarray(path.evaluate(s)[3])))),
        "path_length_m": float(path.length),
        "tracking_run": {"s0_m": fp.run_scenario_of(regime).s0_m, "t_final_s": fp.run_scenario_of(regime).t_final_s,
                         "window_s": [fp.TRACK_WARMUP_S, fp.run_scenario_of(regime).t_final_s]},
        "lead_in_m": 0.0 if regime == "paper" else fp.FEASIBLE.lead_in_m,
    }


def summarise(df, gains: Mapping, regimes: Sequence[str] = fp.REGIMES) -> dict:
    """Per regime and variant: gains, tracking, capture, time at the limit; the pairwise tests.

    Parameters
    ----------
    df : pandas.DataFrame
        From ``fair_campaign.run_heldout``.
    gains : Mapping
        The gains file's content.
    regimes : sequence of str
        Regimes to summarise.

    Returns
    -------
    dict
        ``regime -> {..., laws: {variant: {...}}, wilcoxon, ranking}``.
    """
    out = {}
    for regime in regimes:
        entry = _regime_meta(regime) | {"laws": {}}
        entries = gains["regimes"].get(regime, {})
        sub = df[df["regime"] == regime] if len(df) else df
        samples = {m: {} for m in WILCOXON_METRICS}
        for law in fp.LAWS:
            g = entries.get(law, {"available": False, "reason": "not tuned"})
            if not g.get("available"):
                entry["laws"][law] = {"available": False, "reason": g.get("reason", ""), "oracle": law == fp.ORACLE}
                continue
            for variant in fp.variants([law]):
                rows = sub[sub["variant"] == variant] if len(sub) else sub
                if variant != law and not len(rows):
                    continue
                entry["laws"][variant] = _variant_summary(variant, g, rows)
                if variant == law:
                    tr = rows[(rows["kind"] == "tracking") & (~rows["lost"].astype(bool))]
                    for m in WILCOXON_METRICS:
                        samples[m][law] = dict(zip(tr["seed"].astype(int), tr[m].astype(float)))
        entry["wilcoxon"] = _pairwise(samples)
        entry["ranking"] = ranking(entry["laws"])
        out[regime] = entry
    return out


def _variant_summary(variant: str, g: Mapping, rows) -> dict:
    law = variant.partition("+")[0]
    tr = rows[rows["kind"] == "tracking"] if len(rows) else rows
    ok = tr[~tr["lost"].astype(bool)] if len(tr) else tr
    v = {
        "available": True, "oracle": law == fp.ORACLE,
        "label": f"{variant} (oracle: true sideslip, not realisable)" if law == fp.ORACLE else variant,
        "capture_option": variant != law,
        "gains": dict(g["gains"]), "dimensionless": g.get("dimensionless"),
        "params": fp.variant_params(variant, g["gains"])[1],
        "train_cost": g.get("train_cost"), "protocol_version": g.get("protocol_version", 1),
        "carried": bool(g.get("carried", False)), "heading_tuned": g.get("heading", "paper"),
        "gains_at_bound": list(g.get("gains_at_bound", [])), "flat": list(g.get("flat", [])),
        "n_heldout": int(len(tr)), "lost": int(tr["lost"].astype(bool).sum()) if len(tr) else 0,
        "lost_seeds": [int(s) for s in tr[tr["lost"].astype(bool)]["seed"]] if len(tr) else [],
        "tracking": {m: _summary(ok[m]) if len(ok) else _summary([]) for m in fs.TRACKING_METRICS},
    }
    v["at_limit"] = {"straight": v["tracking"]["tau_r_at_limit_straight_frac"],
                     "overall": v["tracking"]["tau_r_at_limit_frac"]}
    cap = rows[rows["kind"] == "capture"] if len(rows) else rows
    v["capture"] = {}
    for off in sorted(set(cap["offset_m"])) if len(cap) else []:
        c = cap[cap["offset_m"] == off]
        settled = c[np.isfinite(c["settling_time_s"].astype(float))]
        v["capture"][f"{off:g}"] = {
            "settling_time_s": _summary(settled["settling_time_s"]) | {"n_settled": int(len(settled))},
            "overshoot_pct": _summary(c[~c["lost"].astype(bool)]["overshoot_pct"]),
            "lost": {"n": int(c["lost"].astype(bool).sum()), "of": int(len(c)),
                     "seeds": [int(s) for s in c[c["lost"].astype(bool)]["seed"]]},
            "at_limit": _summary(c[~c["lost"].astype(bool)]["tau_r_at_limit_frac"]),
        }
    return v


def _pairwise(samples) -> dict:
    """Paired Wilcoxon tests per metric over the seeds every law finished."""
    out = {}
    for m, by_law in samples.items():
        laws = [law for law in by_law if by_law[law]]
        if len(laws) < 2:
            continue
        common = sorted(set.intersection(*(set(s for s, v in by_law[law].items() if math.isfinite(v))
                                          for law in laws)))
        if len(common) < 2:
            out[m] = {"n_common_seeds": len(common), "pairs": []}
            continue
        paired = {law: [by_law[law][s] for s in common] for law in laws}
        out[m] = {"n_common_seeds": len(common), "pairs": stats.pairwise_wilcoxon(paired)}
    return out


def ranking(laws: Mapping, metric: str = "ye_rms_m") -> list[str]:
    """Variants by their held-out mean of a tracking metric, best first (lost runs last).

    Parameters
    ----------
    laws : Mapping
        A regime's ``laws`` summary.
    metric : str
        The tracking metric.

    Returns
    -------
    list of str
    """
    def key(name):
        e = laws[name]
        m = e["tracking"][metric]["mean"]
        return (e["lost"] > 0, math.inf if m is None else m)

    return sorted((n for n, e in laws.items() if e.get("available") and e.get("n_heldout")), key=key)


# ----------------------------------------------------------------------------------------------
# figures and markdown
# ----------------------------------------------------------------------------------------------


def _figure_boxes(out: pathlib.Path, df, regime: str) -> pathlib.Path:
    import matplotlib.pyplot as plt

    sub = df[(df["regime"] == regime) & (df["kind"] == "tracking") & (~df["lost"].astype(bool))] if len(df) else df
    names = [v for v in fp.variants() if len(sub) and (sub["variant"] == v).any()]
    fig, axes = plt.subplots(2, 4, figsize=(16, 6.5))
    shown = [m for m in fs.TRACKING_METRICS if m != "tau_r_sign_changes_per_min"]
    for ax, m in zip(axes.ravel(), shown):
        data = [sub[sub["variant"] == v][m].dropna().to_numpy(dtype=float) for v in names]
        ax.boxplot([d if d.size else [np.nan] for d in data])
        ax.set_xticks(range(1, len(names) + 1), [v.replace("+", "+\n").replace("-", "-\n", 1) for v in names],
                      fontsize=6)
        ax.set_title(m, fontsize=9)
    fig.suptitle(f"Tracking, held-out seeds, regime {regime!r} (tuned gains; {fp.ORACLE}: oracle, not realisable)")
    fig.tight_layout()
    path = out / f"fair_boxes_{regime}.png"
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def _figure_capture(out: pathlib.Path, df, regime: str) -> pathlib.Path | None:
    import matplotlib.pyplot as plt

    sub = df[(df["regime"] == regime) & (df["kind"] == "capture")] if len(df) else df
    if not len(sub):
        return None
    names = [v for v in fp.variants() if (sub["variant"] == v).any()]
    offs = sorted(set(sub["offset_m"]))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(14, 4.5))
    w = 0.8 / len(offs)
    for j, off in enumerate(offs):
        c = sub[sub["offset_m"] == off]
        settle = [_finite_mean(c[c["variant"] == v]["settling_time_s"]) for v in names]
        lost = [c[c["variant"] == v]["lost"].astype(bool).mean() for v in names]
        x = np.arange(len(names)) + (j - (len(offs) - 1) / 2) * w
        a1.bar(x, settle, w, label=f"{off:g} m")
        a2.bar(x, lost, w, label=f"{off:g} m")
    for ax, lab in ((a1, "mean settling time of the settled runs (s)"), (a2, "share of runs lost")):
        ax.set_xticks(range(len(names)), [v.replace("+", "+\n") for v in names], fontsize=7)
        ax.set_ylabel(lab)
        ax.legend(fontsize=7, title="start offset")
    fig.suptitle(f"Capture under the limits, held-out seeds, regime {regime!r}")
    fig.tight_layout()
    path = out / f"fair_capture_{regime}.png"
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def _figure_pareto(out: pathlib.Path, gains: Mapping, regime: str) -> pathlib.Path:
    import matplotlib.pyplot as plt

    from amsv_blocks.analysis import tuning

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.5))
    for law, entry in gains["regimes"].get(regime, {}).items():
        hist = [h for h in entry.get("history", []) if h.get("n_diverged", 0) == 0 and h.get("ye_rms_m") is not None]
        if not entry.get("available") or not hist:
            continue
        ye = np.array([h["ye_rms_m"] for h in hist])
        for ax, key in ((a1, "effort"), (a2, "rate_r")):
            x = np.array([h[key] for h in hist])
            idx = tuning.pareto_front(ye, x)
            (line,) = ax.plot(x[idx], ye[idx], "-o", ms=3, label=law)
            ax.plot(x, ye, ".", color=line.get_color(), alpha=0.3)
    a1.set_xlabel("RMS tau_r / tau_r_max (-)")
    a2.set_xlabel("mean |d tau_r/dt| / tau_r_max (1/s): wear")
    for ax in (a1, a2):
        ax.set_ylabel("tracking RMS y_e, training seeds (m)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.legend(fontsize=7)
    fig.suptitle(f"Every evaluated gain set (line: non-dominated), regime {regime!r}")
    fig.tight_layout()
    path = out / f"fair_pareto_{regime}.png"
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def _finite_mean(values) -> float:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float(v.mean()) if v.size else math.nan


def _figure_region(out: pathlib.Path) -> pathlib.Path:
    import matplotlib.pyplot as plt

    from amsv_blocks.steady_turn import plot_feasible_region

    fig = plot_feasible_region(points={"paper (3 m/s, 213 m)": (3.0, 1.0 / 213.0),
                                       f"feasible ({fp.FEASIBLE.u_cruise} m/s, {1 / fp.FEASIBLE.kappa_max:.0f} m)":
                                           (fp.FEASIBLE.u_cruise, fp.FEASIBLE.kappa_max)})
    path = out / "fair_feasible_region.png"
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)
    return path


def _fmt(s, fmt=".3g", pct=False):
    if s is None or s.get("mean") is None:
        return "n/a"
    k = 100.0 if pct else 1.0
    lo, hi = s["ci95"]
    return f"{k * s['mean']:{fmt}} [{k * lo:{fmt}}, {k * hi:{fmt}}]"


def _markdown(report: Mapping) -> str:
    p = report["protocol"]
    lines = [f"Protocol v{p['version']}: {p['optimizer']}; training seeds {p['train_seeds']}, "
             f"{len(p['heldout_seeds'])} held-out seeds. Gains: {report['gains_source']}. "
             f"Mean [95 % CI] over the held-out seeds.", ""]
    for regime, e in report["regimes"].items():
        laws = e["laws"]
        carried = sorted({n for n, le in laws.items() if le.get("carried")})
        stale = sorted({n for n, le in laws.items() if le.get("available") and le["heading_tuned"] != e["heading"]})
        note = (f" Gains carried from protocol v1 for {', '.join(carried)}." if carried else "") + (
            f" Gains tuned with the {laws[stale[0]]['heading_tuned']!r} heading loop for {', '.join(stale)}: "
            f"stale, re-run --tune --regime {regime}." if stale else "")
        lines += [f"### Regime `{regime}` (limits {'on' if e['actuator_limits'] else 'off'}, "
                  f"U = {e['u_cruise_mps']} m/s, heading loop {e['heading']!r})", "", *([note.strip(), ""] if note else []),
                  "Tracking (on-path start, after the warm-up), best first:", "",
                  "| rank | law | gains | lost | y_e RMS (m) | y_e max (m) | at limit, straight (%) | "
                  "at limit, overall (%) | gains at a bound | flat |", "|---|---|---|---|---|---|---|---|---|---|"]
        for i, n in enumerate(e["ranking"], 1):
            le = laws[n]
            t = le["tracking"]
            g = ", ".join(f"{k} = {v:.4g}" for k, v in le["params"].items())
            lines.append(f"| {i} | {le['label']} | {g} | {le['lost']}/{le['n_heldout']} | {_fmt(t['ye_rms_m'])} | "
                         f"{_fmt(t['ye_max_m'])} | {_fmt(le['at_limit']['straight'], '.2g', True)} | "
                         f"{_fmt(le['at_limit']['overall'], '.2g', True)} | "
                         f"{', '.join(le['gains_at_bound']) or '-'} | {', '.join(le['flat']) or '-'} |")
        if any(le.get("capture") for le in laws.values() if le.get("available")):
            offs = sorted({o for le in laws.values() if le.get("available") for o in le.get("capture", {})},
                          key=float)
            lines += ["", "Capture under the limits (settling time of the settled runs; lost of all runs):", "",
                      "| law | " + " | ".join(f"{o} m: settling (s), settled, overshoot (%), lost" for o in offs) + " |",
                      "|---|" + "---|" * len(offs)]
            for n, le in laws.items():
                if not le.get("available") or not le.get("capture"):
                    continue
                cells = []
                for o in offs:
                    c = le["capture"].get(o)
                    cells.append("n/a" if c is None else
                                 f"{_fmt(c['settling_time_s'], '.3g')}, {c['settling_time_s']['n_settled']}/"
                                 f"{c['lost']['of']}, {_fmt(c['overshoot_pct'], '.2g')}, "
                                 f"{c['lost']['n']}/{c['lost']['of']}")
                lines.append(f"| {le['label']} | " + " | ".join(cells) + " |")
        lines += ["", "Cost with wear (tracking window):", "",
                  "| law | cost | tau_r RMS (N m) | travel (N m/s) | reversals (1/min) | wave band (%) |",
                  "|---|---|---|---|---|---|"]
        for n in sorted(e["ranking"], key=lambda n: laws[n]["tracking"]["cost"]["mean"] or math.inf):
            t = laws[n]["tracking"]
            lines.append(f"| {laws[n]['label']} | {_fmt(t['cost'])} | {_fmt(t['tau_r_rms_Nm'])} | "
                         f"{_fmt(t['tau_r_rate_mean_Nmps'])} | {_fmt(t['tau_r_sign_changes_per_min'])} | "
                         f"{_fmt(t['tau_r_power_band_frac'], '.2g', True)} |")
        w = e["wilcoxon"].get("ye_rms_m")
        if w and w["pairs"]:
            lines += ["", f"Paired Wilcoxon on tracking y_e RMS ({w['n_common_seeds']} seeds, Holm):", "",
                      "| a | b | median a - b (m) | p (Holm) | better |", "|---|---|---|---|---|"]
            for r in w["pairs"]:
                lines.append(f"| {r['a']} | {r['b']} | {r['median_difference']:.3g} | {r['pvalue_holm']:.2g} | "
                             f"{r['better'] or '-'} |")
        lines.append("")
    return "\n".join(lines)


# ----------------------------------------------------------------------------------------------
# the report stage
# ----------------------------------------------------------------------------------------------


def make_fair_comparison(out_dir, quick: bool = False, *, gains_path=fp.GAINS_FILE,
                         seeds: Sequence[int] | None = None, t_final: float | None = None,
                         regimes: Sequence[str] = fp.REGIMES, threads: int | None = None, log=None) -> dict:
    """The report stage: score the stored tuned gains on the held-out seeds (no tuning).

    Parameters
    ----------
    out_dir : str or Path
        Output folder.
    quick : bool
        3 held-out seeds, 900 s tracking runs.
    gains_path : str or Path
        The tuned gains.
    seeds : sequence of int, optional
        Held-out seeds (default ``fair_protocol.HELDOUT_SEEDS``, quick ``QUICK_SEEDS``).
    t_final : float, optional
        Shorter runs (s).
    regimes : sequence of str
        Regimes.
    threads : int, optional
        Batch threads (default the machine's cores).
    log : callable, optional
        ``log(str)`` per batch.

    Returns
    -------
    dict
        ``files``, ``data`` (``protocol``, ``regimes``, ...), ``markdown`` and ``timings``.
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    gains = fp.load_gains(gains_path)
    seeds = tuple(seeds) if seeds is not None else (fp.QUICK_SEEDS if quick else fp.HELDOUT_SEEDS)
    if t_final is None and quick:
        t_final = QUICK_T_FINAL
    p = gains["protocol"]
    prot = fcamp.protocol(p["train_seeds"], seeds, p["evaluations_per_law"], p.get("grid_size", fcamp.GRID_SIZE),
                          p.get("train_t_s"))
    t0 = time.perf_counter()
    cases = fcamp.heldout_cases(gains, seeds, regimes)
    df = fcamp.run_heldout(cases, t_final=t_final, threads=threads, log=log)
    wall = time.perf_counter() - t0
    table = out / "fair_comparison_runs.parquet"
    df.to_parquet(table, index=False)
    files = [str(table), str(_figure_region(out))]
    for regime in regimes:
        files.append(str(_figure_boxes(out, df, regime)))
        files.append(str(_figure_pareto(out, gains, regime)))
        cap = _figure_capture(out, df, regime)
        if cap is not None:
            files.append(str(cap))
    report = {
        "protocol": prot,
        "carried_protocol": gains.get("carried_protocol"),
        "gains_source": (f"stored tuned gains {pathlib.Path(gains_path).name}, reproduced by "
                         f"`python -m amsv_blocks.analysis.studies.fair_comparison --tune` from the same seeds"),
        "quick": bool(quick),
        "t_final_s": t_final,
        "gains_actuator_model": gains.get("actuator_model"),
        "gains_stale": gains.get("actuator_model") != fp.actuator_model(),
        "n_runs": int(len(df)),
        "campaign_wall_s": wall,
        "regimes": summarise(df, gains, regimes),
    }
    return {"files": files, "data": report, "markdown": _markdown(report),
            "timings": {"campaign_wall_s": wall, "wall_per_run_s": wall / max(1, len(df))}}


def main(argv=None) -> None:
    """Command line (``--help`` lists the options).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).
    """
    import json

    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.studies.fair_comparison",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--tune", action="store_true", help="tune; write the gains file (other regimes carried)")
    ap.add_argument("--budget", type=int, default=fcamp.DEFAULT_BUDGET, help="evaluations per law (%(default)s)")
    ap.add_argument("--law", action="append", dest="laws", choices=fp.LAWS, help="tune only this law (repeatable)")
    ap.add_argument("--regime", action="append", dest="regimes", choices=fp.REGIMES,
                    help="only this regime (repeatable)")
    ap.add_argument("--gains", default=str(fp.GAINS_FILE), help="gains file (default: the stored one)")
    ap.add_argument("--campaign", action="store_true", help="the held-out campaign and the report files")
    ap.add_argument("--out", default="results", help="output folder of the campaign")
    ap.add_argument("--threads", type=int, default=None, help="batch threads (default: the machine's cores)")
    ap.add_argument("--t-final", type=float, default=None, help="run length (s); default the protocol's")
    args = ap.parse_args(argv)

    def log(msg):
        print(time.strftime("%H:%M:%S"), msg, flush=True)

    if args.tune:
        t0 = time.perf_counter()
        data = fcamp.tune_regimes(args.budget, laws=args.laws or fp.LAWS, regimes=args.regimes or fp.REGIMES,
                                  t_final=args.t_final if args.t_final else fcamp.TRAIN_T_S, threads=args.threads, log=log)
        if pathlib.Path(args.gains).exists():
            data = fcamp.merge_gains(fp.load_gains(args.gains), data)
        path = fp.write_gains(data, args.gains)
        log(f"tuned in {time.perf_counter() - t0:.0f} s; wrote {path}")
    if args.campaign:
        out = pathlib.Path(args.out)
        res = make_fair_comparison(out, gains_path=args.gains, t_final=args.t_final,
                                   regimes=args.regimes or fp.REGIMES, threads=args.threads, log=log)
        from .report_io import jsonable

        (out / "fair_comparison.json").write_text(json.dumps(jsonable(res["data"]), indent=1))
        (out / "fair_comparison.md").write_text(res["markdown"])
        print(res["markdown"])
        log(f"campaign: {res['data']['n_runs']} runs in {res['timings']['campaign_wall_s']:.0f} s")
    if not (args.tune or args.campaign):
        ap.print_help()


if __name__ == "__main__":
    main()
