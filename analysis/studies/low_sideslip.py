"""Tables 1-2 where the ship's sideslip stays under 5 deg, as the paper states.

``python -m amsv_blocks.analysis.studies.low_sideslip --out results/ [--quick]``

On the paper's scenario (``systems.scenario.PAPER_SCENARIO``) the
supply vessel crabs by up to ~22 deg: in a steady turn the sway balance
``m11 u r + d22 v = 0`` with ``r = u kappa`` gives ``beta = -m11 u kappa /
d22``, 21 deg at 3 m/s in the 213 m-radius S-bends of the Algorithm-1 path,
on top of the mean wave drift (``drift_mean_sway / d22 / u`` = 2.5 deg) and
the wave-frequency sway (about +-2.5 deg at H1/3 = 3.8 m). The paper says
its sideslip stays under 5 deg. This study reruns the three loops (same
controllers and gains as the tables: ALOS / ILOS at their block defaults
with the 381 m look-ahead, FT-LOS at the scenario's ``Delta``) on

``direct-3mps``
    the ``method="direct"`` path through the same five poses (one spiral per
    pose pair, smallest radius 729 m, 8485 m long) at the paper's 3 m/s in
    the paper's sea: the turn part of the sideslip falls to 6.3 deg, and the
    drift and the waves still come on top;
``direct-1p5mps-calm``
    the same path at 1.5 m/s in a calmer sea, H1/3 = 1 m with the drift
    loads scaled as ``H1/3^2`` (``drift_scale = (1 / 3.8)^2``, the usual
    scaling of mean drift forces; the initial sway is the steady sway of
    that drift). Turn part 3.1 deg; this is the variant that stays under
    the bound. The time windows of the metrics are stretched by
    ``3 / 1.5`` (the LOS transients are set in metres travelled, so the same
    distance takes twice the time).

Under 5 deg on these five poses needs both: at 3 m/s the turn part of the
gentlest planner alone is above 5 deg, and on the Algorithm-1 path at a
lower speed the turn part falls as ``u`` while the drift part grows as
``1 / u`` (their sum is at least ~14 deg at any speed).

The true sideslip (the plant's ``beta`` output) is measured after the
initial transient: from ``BETA_FROM_M / u_cruise`` (the approach to the
path, set in metres by the look-ahead, and the sway's ``m22 / d22 = 45 s``
lag; 100 s at 3 m/s, 200 s at 1.5 m/s) to the end; the Table 1-2 metrics are
``amsv_blocks.systems.metrics.loop_metrics`` of each run (same code as the tables),
and the main scenario's three loops are rerun beside them.

Writes ``low_sideslip.json`` (the ``data`` below), ``low_sideslip.md`` and
``low_sideslip_ye.png`` (y_e of the three laws, one panel per scenario).
``--quick`` runs the first ``QUICK_DISTANCE_M`` = 600 m of each scenario
(200 s at 3 m/s, 400 s at 1.5 m/s; CI).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import pathlib
import time

import numpy as np

from amsv_blocks import vessel, waves
from amsv_blocks.analysis.studies.report_io import write_stage_files
from amsv_blocks.systems.batch import divergence_message, job_spec
from amsv_blocks.systems.metrics import TABLE12_KEYS, loop_metrics
from amsv_blocks.systems.run import run_many
from amsv_blocks.systems.tables import GUIDANCE_LABEL, PAPER_TABLES, fmt, ranking, wear_markdown
from amsv_blocks.systems.scenario import PAPER_SCENARIO, Scenario

__all__ = [
    "BETA_BOUND_DEG",
    "BETA_FROM_M",
    "beta_from_s",
    "GUIDANCES",
    "QUICK_DISTANCE_M",
    "CALM_HS_M",
    "variant_scenarios",
    "sideslip_stats",
    "untracked_sideslip",
    "run_variants",
    "low_sideslip_markdown",
    "make_figure",
    "make_low_sideslip",
    "main",
]

#: The paper's sideslip bound (deg).
BETA_BOUND_DEG = 5.0
#: Start of the sideslip window, in metres sailed (100 s at 3 m/s): after the
#: initial approach to the path, whose length the look-ahead sets in metres.
BETA_FROM_M = 300.0
#: The three loops, in the tables' order.
GUIDANCES = ("ft-eso-los", "alos", "ilos")
#: Length of the quick runs, in metres sailed (200 s at 3 m/s).
QUICK_DISTANCE_M = 600.0
#: Significant wave height of the calm variant (m).
CALM_HS_M = 1.0
#: Cruise speed of the calm variant (m/s).
CALM_U_MPS = 1.5

_MAIN = "main"


def variant_scenarios(quick: bool = False) -> dict:
    """``name -> (description, Scenario)``: the main scenario and the two variants.

    Each variant is ``dataclasses.replace(PAPER_SCENARIO, ...)`` with only
    the fields named in its description changed. In quick mode every
    scenario is cut to the time it takes to sail ``QUICK_DISTANCE_M``,
    with the steady window from half of it.

    Parameters
    ----------
    quick : bool
        Shortened runs (CI).

    Returns
    -------
    dict
        ``name -> (description, Scenario)``.
    """
    drift_scale = (CALM_HS_M / PAPER_SCENARIO.hs_m) ** 2
    # The ship has been sailing in that sea: the steady sway of its mean drift.
    v0 = drift_scale * waves.DEFAULT_PARAMS["drift_mean_sway"] / vessel.DEFAULT_PARAMS["d22"]
    stretch = PAPER_SCENARIO.u_cruise / CALM_U_MPS
    out = {
        _MAIN: ("the tables' scenario: Algorithm-1 path, 3 m/s, H1/3 = 3.8 m", PAPER_SCENARIO),
        "direct-3mps": (
            "direct path (planner='direct'), 3 m/s, the paper's sea",
            dataclasses.replace(PAPER_SCENARIO, planner="direct"),
        ),
        "direct-1p5mps-calm": (
            f"direct path, {CALM_U_MPS} m/s, H1/3 = {CALM_HS_M} m, drift loads x (H1/3 / 3.8)^2 = {drift_scale:.4f}, "
            f"initial sway {v0:.4f} m/s, metric windows x {stretch:g}",
            dataclasses.replace(
                PAPER_SCENARIO, planner="direct", u_cruise=CALM_U_MPS, hs_m=CALM_HS_M, drift_scale=drift_scale,
                v0_mps=v0, steady_start_s=stretch * PAPER_SCENARIO.steady_start_s,
            ),
        ),
    }  # fmt: skip
    if quick:
        out = {
            k: (d, dataclasses.replace(sc, t_final_s=_quick_t(sc), steady_start_s=0.5 * _quick_t(sc)))
            for k, (d, sc) in out.items()
        }
    return out


def _quick_t(sc: Scenario) -> float:
    return float(math.ceil(QUICK_DISTANCE_M / sc.u_cruise))


def beta_from_s(sc: Scenario) -> float:
    """Start of the sideslip window of a scenario (s): ``BETA_FROM_M`` sailed at ``u_cruise``.

    Parameters
    ----------
    sc : Scenario
        The scenario.

    Returns
    -------
    float
        Time (s).
    """
    return BETA_FROM_M / sc.u_cruise


def sideslip_stats(t: np.ndarray, beta: np.ndarray, t_from: float) -> dict:
    """``max_abs_deg``, ``max_deg``, ``min_deg``, ``rms_deg`` of ``beta`` (rad) over ``t >= t_from``.

    Parameters
    ----------
    t : ndarray
        Time (s).
    beta : ndarray
        Sideslip (rad).
    t_from : float
        Start of the window (s).

    Returns
    -------
    dict
        Sideslip statistics (deg) over ``t >= t_from``.
    """
    t, beta = np.asarray(t, float), np.asarray(beta, float)
    if t.shape != beta.shape or t.size == 0:
        raise ValueError(f"t and beta must be non-empty arrays of one shape, got {t.shape} and {beta.shape}")
    sel = t >= t_from
    if not sel.any():
        raise ValueError(f"t_from ({t_from}) is after the last time ({t[-1]})")
    b = np.degrees(beta[sel])
    return {
        "max_abs_deg": float(np.max(np.abs(b))),
        "max_deg": float(np.max(b)),
        "min_deg": float(np.min(b)),
        "rms_deg": float(np.sqrt(np.mean(b * b))),
    }


def untracked_sideslip(res, guidance: str, window) -> dict:
    """The sideslip the guidance law does not cancel, over the steady window.

    ``beta_error_max_deg`` / ``beta_error_rms_deg`` of ``beta - beta_hat``.
    For ALOS and ILOS also ``ye_quasi_static_max_m``: the largest
    ``|Delta tan(beta - beta_hat)|``, the cross-track error at which the
    course ``psi + beta`` equals the path tangent when the law commands
    ``psi_d = gamma_p - beta_hat - atan(y_e / Delta)`` (the quasi-static
    balance of the linear LOS part).

    Parameters
    ----------
    res : RunResult
        The run.
    guidance : str
        Its law.
    window : (float, float)
        Steady window (s).

    Returns
    -------
    dict
        ``beta - beta_hat`` max and RMS (deg); for ALOS / ILOS the quasi-static ``Delta tan(.)`` cross-track error (m).
    """
    t0, t1 = window
    sel = (res.t >= t0) & (res.t <= t1)
    if not sel.any():
        return {}
    err = res["beta"][sel] - res["beta_hat"][sel]
    out = {
        "beta_error_max_deg": float(np.degrees(np.max(np.abs(err)))),
        "beta_error_rms_deg": float(np.degrees(np.sqrt(np.mean(err * err)))),
    }
    delta = {"alos": "Delta_alos", "ilos": "Delta_ilos"}.get(guidance)
    delta = None if delta is None else res.scenario.param_value(delta)
    if delta is not None:
        out["ye_quasi_static_max_m"] = float(delta * np.max(np.abs(np.tan(err))))
    return out


def run_variants(scenarios: dict, workers: int | None = None, verbose: bool = True):
    """Run the three loops on every scenario, two at a time; metrics, sideslip, y_e traces.

    Parameters
    ----------
    scenarios : dict
        ``variant_scenarios``.
    workers : int, optional
        Processes (default two).
    verbose : bool
        Print one line per run.

    Returns
    -------
    (dict, dict)
        ``results`` (``name -> guidance -> {"metrics", "beta", "trace"}``,
        ``trace`` = decimated ``t``, ``y_e`` for the figure; ``None`` for a
        diverged run, its message under ``"diverged"``) and ``timings``.
    """
    # Longest runs first, so the two processes finish together.
    order = sorted(scenarios, key=lambda k: -scenarios[k][1].t_final())
    jobs = [(g, "1", scenarios[k][1], None) for k in order for g in GUIDANCES]
    keys = [(k, g) for k in order for g in GUIDANCES]
    results = {k: {} for k in scenarios}
    timings = {}
    runs = run_many([job_spec(j) for j in jobs], "processes", workers=workers, on_diverged="return")
    for (k, g), res in zip(keys, map(divergence_message, runs)):
        if isinstance(res, str):
            results[k][g] = {"diverged": res}
            if verbose:
                print(f"  {k} {g}: diverged: {res}", flush=True)
            continue
        m = loop_metrics(res)
        beta = sideslip_stats(res.t, res["beta"], beta_from_s(res.scenario))
        beta.update(untracked_sideslip(res, g, m["steady_window_s"]))
        step = max(1, int(round(1.0 / res.dt)))  # 1 s is plenty for the figure
        results[k][g] = {
            "metrics": {key: m[key] for key, _ in TABLE12_KEYS},
            "actuators": m["actuators"],
            "beta": beta,
            "trace": (res.t[::step], res["y_e"][::step]),
        }
        timings[f"{k} {g}"] = {"sim_s": float(res.t[-1]), "wall_s": res.wall_s, "rtf": res.rtf}
        if verbose:
            print(f"  {k:>18s} {g:>10s}: {res.t[-1]:6.0f} s simulated in {res.wall_s:5.1f} s wall; "
                  f"max|beta| {beta['max_abs_deg']:.2f} deg, y_e max {m['ye_max_m']:.3g} m", flush=True)  # fmt: skip
    return results, timings


def _data(scenarios: dict, results: dict) -> dict:
    """The JSON content: per scenario its changes, sideslip, metrics and rankings."""
    base = dataclasses.asdict(PAPER_SCENARIO)
    data = {"beta_bound_deg": BETA_BOUND_DEG, "beta_from_m": BETA_FROM_M, "paper": PAPER_TABLES["guidance"],
            "scenarios": {}}  # fmt: skip
    for k, (desc, sc) in scenarios.items():
        changes = {f: v for f, v in dataclasses.asdict(sc).items() if v != base[f]}
        res = results[k]
        ok = {g: r for g, r in res.items() if "metrics" in r}
        beta_max = max((r["beta"]["max_abs_deg"] for r in ok.values()), default=math.nan)
        entry = {
            "description": desc,
            "changes": changes,
            "beta_from_s": beta_from_s(sc),
            "path_length_m": sc.path().length,
            "min_radius_m": _min_radius(sc),
            "max_abs_beta_deg": beta_max,
            "within_bound": bool(beta_max < BETA_BOUND_DEG),
            "beta": {g: r["beta"] for g, r in ok.items()},
            "guidance": {g: r["metrics"] for g, r in ok.items()},
            "actuators": {g: r["actuators"] for g, r in ok.items()},
            "rankings": {key: ranking({g: ok[g]["metrics"][key] if g in ok else None for g in GUIDANCES})
                         for key, _ in TABLE12_KEYS},  # fmt: skip
        }
        diverged = {g: r["diverged"] for g, r in res.items() if "diverged" in r}
        if diverged:
            entry["diverged"] = diverged
        data["scenarios"][k] = entry
    data["paper_rankings"] = {key: ranking({g: PAPER_TABLES["guidance"][g][key] for g in GUIDANCES})
                              for key, _ in TABLE12_KEYS}  # fmt: skip
    return data


def _min_radius(sc: Scenario) -> float:
    path = sc.path()
    kappa = path.evaluate(np.linspace(0.0, path.length, 20001))[3]
    kmax = float(np.max(np.abs(kappa)))
    return 1.0 / kmax if kmax > 0 else math.inf


def low_sideslip_markdown(data: dict) -> str:
    """The study as Markdown: sideslip per scenario, Tables 1-2 beside the paper's and the main run's.

    Parameters
    ----------
    data : dict
        The study's numbers.

    Returns
    -------
    str
        The report section.
    """
    names = list(data["scenarios"])
    sc = data["scenarios"]
    lines = [
        f"True sideslip `beta` after the initial transient (from {data['beta_from_m']:g} m sailed to the end), "
        f"largest of the three loops; the paper's bound is {data['beta_bound_deg']:g} deg.",
        "",
        "| scenario | what changes | path (m) | smallest radius (m) | beta from (s) | max abs(beta) (deg) "
        "| under the bound |",
        "|---|---|---|---|---|---|---|",
    ]
    for k in names:
        e = sc[k]
        lines.append(f"| {k} | {e['description']} | {e['path_length_m']:.0f} | {e['min_radius_m']:.0f} | "
                     f"{e['beta_from_s']:.0f} | {e['max_abs_beta_deg']:.2f} | {'yes' if e['within_bound'] else 'no'} |")  # fmt: skip
    lines += [
        "",
        "**Tables 1-2** (settling and overshoot over the transient window, max / RMS over the steady window):",
        "",
        "| law | quantity | paper | " + " | ".join(names) + " |",
        "|---|---|---|" + "---|" * len(names),
    ]
    for g in ("alos", "ilos", "ft-eso-los"):
        for key, label in TABLE12_KEYS:
            cells = [fmt(sc[k]["guidance"][g][key]) if g in sc[k]["guidance"] else "diverged" for k in names]
            lines.append(f"| {GUIDANCE_LABEL[g]} | {label} | {fmt(data['paper'][g][key])} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "**Untracked sideslip** over the steady window: max / RMS of beta - beta_hat (deg); for ALOS and ILOS "
        "also the quasi-static cross-track error max |Delta tan(beta - beta_hat)| (m) beside the measured y_e max:",
        "",
        "| law | " + " | ".join(names) + " |",
        "|---|" + "---|" * len(names),
    ]
    for g in ("alos", "ilos", "ft-eso-los"):
        cells = []
        for k in names:
            b = sc[k]["beta"].get(g, {})
            if "beta_error_max_deg" not in b:
                cells.append("-")
                continue
            cell = f"{b['beta_error_max_deg']:.3g} / {b['beta_error_rms_deg']:.3g}"
            if "ye_quasi_static_max_m" in b:
                cell += f"; {b['ye_quasi_static_max_m']:.3g} m vs {fmt(sc[k]['guidance'][g]['ye_max_m'])} m"
            cells.append(cell)
        lines.append(f"| {GUIDANCE_LABEL[g]} | " + " | ".join(cells) + " |")
    lines += ["", "**Thruster wear** over the steady window (systems.metrics.wear_metrics; time at the limit "
              "against the supply vessel's ratings when the limits are off):", ""]
    lines.append(wear_markdown({f"{k}: {GUIDANCE_LABEL[g]}": sc[k]["actuators"].get(g) for k in names
                                for g in ("alos", "ilos", "ft-eso-los")}, "scenario: law").rstrip("\n"))  # fmt: skip
    lines += ["", "**Rankings** (best first):", "", "| quantity | paper | " + " | ".join(names) + " |",
              "|---|---|" + "---|" * len(names)]  # fmt: skip
    for key, label in TABLE12_KEYS:
        lines.append(f"| {label} | {data['paper_rankings'][key]} | " + " | ".join(sc[k]["rankings"][key] for k in names) + " |")
    return "\n".join(lines) + "\n"


def make_figure(results: dict, data: dict, out_dir) -> str:
    """``low_sideslip_ye.png``: y_e of the three laws, one panel per scenario.

    Parameters
    ----------
    results : dict
        The runs' traces.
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

    names = list(results)
    fig, axes = plt.subplots(len(names), 1, figsize=(9, 2.8 * len(names)), squeeze=False)
    for ax, k in zip(axes[:, 0], names):
        for g, style in (("alos", "--"), ("ilos", ":"), ("ft-eso-los", "-")):
            r = results[k].get(g, {})
            if "trace" in r:
                ax.plot(*r["trace"], style, lw=0.9, label=GUIDANCE_LABEL[g])
        e = data["scenarios"][k]
        ax.set_title(f"{k}: max |beta| {e['max_abs_beta_deg']:.1f} deg", fontsize=9)
        ax.set_ylabel("y_e (m)")
        ax.set_yscale("symlog", linthresh=1.0)  # FT errors (cm) and baselines (tens of m) on one axis
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("t (s)")
    fig.tight_layout()
    path = pathlib.Path(out_dir) / "low_sideslip_ye.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def make_low_sideslip(out_dir, quick: bool = False, workers: int | None = None) -> dict:
    """Run the study; write ``low_sideslip.json``, ``low_sideslip.md`` and the figure.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Output folder (created).
    quick : bool
        The first ``QUICK_DISTANCE_M`` metres of each scenario (CI).
    workers : int, optional
        Parallel processes (default 2).

    Returns
    -------
    dict
        ``files``, ``data``, ``markdown`` and ``timings``: the stage contract
        of ``analysis.studies.reproduce``.
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scenarios = variant_scenarios(quick)
    print(f"Low-sideslip study: {3 * len(scenarios)} runs{' (quick)' if quick else ''}", flush=True)
    t0 = time.perf_counter()
    results, timings = run_variants(scenarios, workers=workers)
    timings["total_wall_s"] = time.perf_counter() - t0
    data = _data(scenarios, results)
    md = low_sideslip_markdown(data)
    md += f"\n{3 * len(scenarios)} runs in {timings['total_wall_s']:.1f} s wall (two processes).\n"
    fig = make_figure(results, data, out)
    json_path, md_path = write_stage_files(
        out, "low_sideslip", "Tables 1-2 with the sideslip under 5 deg", {**data, "timings": timings}, md, fig
    )
    return {"files": [str(md_path), str(json_path), fig], "data": data, "markdown": md, "timings": timings}


def main(argv=None):
    """Command line of the study (``--help`` lists the options).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).
    """
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.studies.low_sideslip", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", help="output folder (default: results/)")
    ap.add_argument("--quick", action="store_true", help=f"the first {QUICK_DISTANCE_M:g} m of each scenario (CI)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    res = make_low_sideslip(args.out, quick=args.quick)
    print(res["markdown"])
    print(f"wrote {len(res['files'])} files to {args.out}/ in {time.perf_counter() - t0:.1f} s wall")


if __name__ == "__main__":
    main()
