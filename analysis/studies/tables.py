"""The paper's Tables 1-3 and Figures 5-9 from five closed-loop runs.

``python -m amsv_blocks.analysis.studies.tables --out results/ [--quick] [--sensitivity]``

Runs (each over the whole planned path of ``systems.scenario.PAPER_SCENARIO``,
the same sea for all):

1. FT-ESO-LOS, plant mass m (shared by Tables 1-2 and Table 3);
2. ALOS, mass m;
3. ILOS, mass m;
4. FT-ESO-LOS, plant mass 5/6 m (controllers nominal);
5. FT-ESO-LOS, plant mass 7/6 m (controllers nominal);

and the wave-filter runs (``systems.batch.FILTER_RUNS``): FT-ESO-LOS, ALOS
and ILOS at mass m with the heading wave filter, and with the heading and
cross-track filters (``docs/wave_filter.md``), beside runs 1-3 as "off".

Two runs at a time in separate processes; each prints its wall time and
real-time factor. Writes ``tables.md`` (our values beside the paper's),
``tables.json`` (keys ``guidance -> {settling_time_s, overshoot_pct,
ye_max_m, ye_rms_m, xe_max_m, xe_rms_m}`` for the paper's loops
``PAPER_LAWS``, ``"ft-eso-los", "alos", "ilos"``, and
``mass -> {"5/6", "1", "7/6"} -> {cte_max_m, cte_rms_m}``; a
settling time that does not exist inside the transient window is ``null``;
``actuators -> {guidance -> law, mass -> key} -> wear metrics`` of
``systems.metrics.wear_metrics`` over the steady-state window;
``filters -> {"off", "heading", "heading+track"} -> law -> {settling_time_s,
ye_max_m, ye_rms_m, wear metrics}``)
and the figures ``fig5_disturbance.png`` ... ``fig9_mass.png``.

``--quick`` runs the first 150 s only (CI); ``--sensitivity`` adds the FT-LOS
look-ahead study on a straight path (``lookahead_sensitivity``), the
whole-path runs with other baseline look-aheads and heading-filter
bandwidths (``path_sensitivity``) and the baselines' transient on a
straight path (``baseline_straight``).

The metrics are those of ``amsv_blocks.metrics`` with the scenario's
windows: settling band ``settle_fraction * |y_e(0)|`` over the transient
window ``[0, steady_start_s]``; overshoot over the same window; max / RMS
over the steady-state window ``[steady_start_s, t_end]``, where ``t_end`` is
the end of the run or the moment the path point reaches ``end_margin_m / 2``
before the path's end, whichever is first.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import pathlib
import time

import numpy as np

from amsv_blocks import metrics
from amsv_blocks.guidance import laws_of_kind
from amsv_blocks.parameter_sets import PAPER_SECTION6
from amsv_blocks.systems.batch import FILTER_RUNS, RUNS, MASS_CASES, run_all, run_jobs
from amsv_blocks.systems.metrics import TABLE12_KEYS, WEAR_KEYS, loop_metrics
from amsv_blocks.systems.tables import GUIDANCE_LABEL, PAPER_TABLES, fmt, tables_from_runs, wear_cells, wear_markdown
from amsv_blocks.systems.scenario import PAPER_SCENARIO, Scenario, quick_scenario

__all__ = [
    "PAPER_LAWS",
    "TABLE_LAWS",
    "PAPER_LAW",
    "tables_markdown",
    "make_figures",
    "lookahead_sensitivity",
    "path_sensitivity",
    "baseline_straight",
    "make_tables",
    "main",
]

#: The paper's three loops, its law first (``amsv_blocks.guidance.laws_of_kind``): the runs' and figures' order.
PAPER_LAWS = laws_of_kind("paper", "baseline")
#: The same in the paper's tables' column order: the baselines, then its law.
TABLE_LAWS = laws_of_kind("baseline") + laws_of_kind("paper")
#: The paper's law (Table 3's mass runs, the wear table's ratings, Figures 5, 6 and 9).
PAPER_LAW = laws_of_kind("paper")[0]

def _print(line: str) -> None:
    print(line, flush=True)


def tables_markdown(tables: dict, scenario: Scenario, timings: dict | None = None) -> str:
    """Tables 1-3 as Markdown, ours beside the paper's.

    Parameters
    ----------
    tables : dict
        ``tables_from_runs``.
    scenario : Scenario
        The scenario run.
    timings : dict, optional
        Per-run timings.

    Returns
    -------
    str
        The tables as Markdown.
    """
    sc = scenario
    win = tables["details"][PAPER_LAW]["steady_window_s"]
    lines = [
        f"Scenario: cruise {sc.u_cruise} m/s, initial y_e = {sc.y_e0_m} m, H1/3 = {sc.hs_m} m, seed {sc.seed}, "
        f"dt = {sc.dt_s} s; FT-LOS Delta = {sc.param_value('Delta')}, ALOS/ILOS Delta = "
        f"{sc.param_value('Delta_alos')} / {sc.param_value('Delta_ilos')} m.",
        f"Settling band {100 * sc.settle_fraction:.0f} % of |y_e(0)| inside [0, {win[0]:.0f}] s; "
        f"steady-state window [{win[0]:.0f}, {win[1]:.0f}] s.",
        "",
        "**Table 1** (transient) and **Table 2** (steady state): ours / paper",
        "",
        "| quantity | " + " | ".join(f"{GUIDANCE_LABEL[g]} ours | paper" for g in TABLE_LAWS) + " |",
        "|---|" + "---|---|" * 3,
    ]
    for key, label in TABLE12_KEYS:
        cells = []
        for g in TABLE_LAWS:
            cells += [fmt(tables["guidance"][g][key]), fmt(PAPER_TABLES["guidance"][g][key])]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    tiny = [GUIDANCE_LABEL[g] for g in TABLE_LAWS
            if tables["guidance"][g]["xe_max_m"] < 1e-3]  # fmt: skip
    if tiny:
        lines += ["", f"x_e of {', '.join(tiny)} stays below 1 mm: at that size it is the fixed step's chatter "
                      "of the path-point law (35) and shrinks with the step (see analysis.studies.step_check)."]  # fmt: skip
    lines += [
        "",
        "Time for beta_hat to come within 0.1 deg of the true sideslip: "
        + ", ".join(f"{GUIDANCE_LABEL[g]} {fmt(tables['details'][g]['beta_within_0p1deg_s'])} s"
                    for g in PAPER_LAWS)
        + " (paper, FT-ESO: 0.2 s).",
        "",
        "**Table 3** (FT-ESO-LOS, plant mass changed, controllers nominal): cross-track error",
        "",
        "| plant mass | max ours (m) | max paper (m) | RMS ours (m) | RMS paper (m) |",
        "|---|---|---|---|---|",
    ]  # fmt: skip
    for key in MASS_CASES:
        o, p = tables["mass"][key], PAPER_TABLES["mass"][key]
        label = "m" if key == "1" else f"{key} m"
        lines.append(f"| {label} | {fmt(o['cte_max_m'])} | {fmt(p['cte_max_m'])} | "
                     f"{fmt(o['cte_rms_m'])} | {fmt(p['cte_rms_m'])} |")  # fmt: skip
    if "actuators" in tables:
        wear = tables["actuators"]
        lines += ["", "**Thruster wear** over the steady-state window (`systems.metrics.wear_metrics`; applied "
                      "`tau_r`, `tau_u`; time at the limit against "
                      f"{fmt(wear['guidance'][PAPER_LAW]['tau_r_max_Nm'], 3)} N m / "
                      f"{fmt(wear['guidance'][PAPER_LAW]['tau_u_max_N'], 3)} N, the supply vessel's ratings "
                      "unless the scenario's limits are on; shares in %):", ""]  # fmt: skip
        rows = {GUIDANCE_LABEL[g]: wear["guidance"][g] for g in TABLE_LAWS}
        rows.update({f"FT-ESO-LOS, plant mass {key} m": wear["mass"][key] for key in MASS_CASES if key != "1"})
        lines.append(wear_markdown(rows, "run").rstrip("\n"))
    if "filters" in tables:
        lines += ["", "**Wave filters on and off** (mass m; heading: the heading wave filter, `wave_filter=True`; "
                      "+ track: also the cross-track filter, `track_filter=True`; tracking and `tau_r` wear "
                      "over the steady-state window, shares in %):", "",
                  "| law | filters | y_e max (m) | y_e RMS (m) | settling (s) | "
                  + " | ".join(label.replace("(share)", "(%)") for k, label, _ in WEAR_KEYS if k.startswith("tau_r"))
                  + " |", "|---|---|---|---|---|" + "---|" * sum(k.startswith("tau_r") for k, _l, _s in WEAR_KEYS)]
        for g in PAPER_LAWS:
            for case, by_law in tables["filters"].items():
                m = by_law.get(g)
                if m is None:
                    continue
                cells = wear_cells(m, [w for w in WEAR_KEYS if w[0].startswith("tau_r")])
                lines.append(f"| {GUIDANCE_LABEL[g]} | {case} | {fmt(m['ye_max_m'], 3)} | {fmt(m['ye_rms_m'], 3)} | "
                             f"{fmt(m['settling_time_s'], 3)} | " + " | ".join(cells) + " |")
    if timings:
        lines += ["", "| run | simulated (s) | wall (s) | real-time factor |", "|---|---|---|---|"]
        for name, tm in timings.items():
            if isinstance(tm, dict) and "rtf" in tm:
                lines.append(f"| {name} | {tm['sim_s']:.0f} | {tm['wall_s']:.1f} | {tm['rtf']:.0f}x |")
    return "\n".join(lines) + "\n"


def make_figures(runs: dict, out_dir: pathlib.Path) -> list[str]:
    """Figures like the paper's 5-9; returns the files written.

    Parameters
    ----------
    runs : dict
        The five runs.
    out_dir : str or pathlib.Path
        Output folder (created).

    Returns
    -------
    list of str
        The files written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = pathlib.Path(out_dir)
    files = []
    ft = runs[(PAPER_LAW, "1")]
    t = ft.t

    def save(fig, name):
        path = out_dir / name
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(str(path))

    # Figure 5: disturbance and its FGO estimate.
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for ax, (true, est, unit, label) in zip(
        axes, [("tau_w[0]", "tau1_hat", "kN", "surge"), ("tau_w[2]", "tau3_hat", "kN m", "yaw")]
    ):
        ax.plot(t, ft[true] / 1e3, lw=0.6, label=f"d ({label}, waves + drift)")
        ax.plot(t, ft[est] / 1e3, lw=0.6, label="d_hat (FGO)")
        ax.plot(t, (ft[true] - ft[est]) / 1e3, lw=0.6, label="d_tilde")
        ax.set_ylabel(unit)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t (s)")
    axes[0].set_title("Figure 5: external disturbance and its estimate (FT-ESO-LOS, mass m)")
    save(fig, "fig5_disturbance.png")

    # Figure 6: sideslip estimate (whole run and the first 5 s) and surge speed.
    fig, axes = plt.subplots(3, 1, figsize=(9, 8))
    axes[0].plot(t, np.degrees(ft["beta"]), lw=0.7, label="beta (true)")
    axes[0].plot(t, np.degrees(ft["beta_hat"]), lw=0.7, label="beta_hat (ESO)")
    axes[0].set_ylabel("deg")
    axes[0].legend(fontsize=8)
    first = t <= min(5.0, t[-1])
    axes[1].plot(t[first], np.degrees(ft["beta"][first]), label="beta")
    axes[1].plot(t[first], np.degrees(ft["beta_hat"][first]), label="beta_hat")
    axes[1].set_ylabel("deg (first 5 s)")
    axes[1].legend(fontsize=8)
    axes[2].plot(t, ft["u"], lw=0.7, label="u")
    axes[2].plot(t, ft["U"] * np.cos(ft["beta_hat"]), lw=0.7, label="U cos(beta_hat)")
    axes[2].set_ylabel("m/s")
    axes[2].set_xlabel("t (s)")
    axes[2].legend(fontsize=8)
    axes[0].set_title("Figure 6: sideslip estimate and surge speed")
    save(fig, "fig6_sideslip.png")

    # Figure 7: the three tracks on the planned path.
    path = ft.scenario.path()
    s = np.linspace(0.0, path.length, 3000)
    px, py, _, _ = path.evaluate(s)
    fig, ax = plt.subplots(figsize=(9, 6))
    ax.plot(px, py, "k", lw=1.5, label="planned path")
    for g, style in zip(PAPER_LAWS, ("-", "--", ":")):
        r = runs[(g, "1")]
        ax.plot(r["x"], r["y"], style, lw=1.0, label=GUIDANCE_LABEL[g])
    for x, y, *_ in ft.scenario.poses:
        ax.plot(x, y, "o", mfc="none", color="r")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.legend(fontsize=8)
    ax.set_title("Figure 7: path following with the three guidance laws")
    save(fig, "fig7_tracks.png")

    # Figure 8: x_e and y_e.
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for g in TABLE_LAWS:
        r = runs[(g, "1")]
        axes[0].plot(r.t, r["x_e"], lw=0.7, label=GUIDANCE_LABEL[g])
        axes[1].plot(r.t, r["y_e"], lw=0.7, label=GUIDANCE_LABEL[g])
    axes[0].set_ylabel("x_e (m)")
    axes[1].set_ylabel("y_e (m)")
    axes[1].set_xlabel("t (s)")
    axes[0].legend(fontsize=8)
    axes[0].set_title("Figure 8: along-track and cross-track errors")
    save(fig, "fig8_errors.png")

    # Figure 9: mass variation.
    fig, ax = plt.subplots(figsize=(9, 4))
    for key in MASS_CASES:
        r = runs[(PAPER_LAW, key)]
        ax.plot(r.t, r["y_e"], lw=0.7, label=f"plant mass {'m' if key == '1' else key + ' m'}")
    ax.set_ylabel("y_e (m)")
    ax.set_xlabel("t (s)")
    ax.set_ylim(-3, 3)
    ax.legend(fontsize=8)
    ax.set_title("Figure 9: FT-ESO-LOS with plant mass variation (controllers nominal; y_e clipped to +-3 m)")
    save(fig, "fig9_mass.png")
    return files


#: Look-ahead values of the FT-LOS sensitivity study (m^rho2): up to the paper's literal 5 L.
SENSITIVITY_DELTAS = (5.0, 10.0, 15.0, 30.0, 60.0, 120.0, PAPER_SECTION6["Delta"])
#: Look-ahead values of the ALOS / ILOS study on the whole path (m).
BASELINE_DELTAS = (60.0, 150.0, 381.0)
#: Heading command filter bandwidths of the FT study on the whole path (rad/s).
FILTER_OMEGAS = (0.5, 1.0, 2.0)


def lookahead_sensitivity(deltas=SENSITIVITY_DELTAS, scenario: Scenario = PAPER_SCENARIO, workers=None):
    """Settling time and overshoot of the FT loop against its look-ahead ``Delta``.

    On a straight 10 km path (same ship, sea, speed and initial offset), so
    that only the guidance law shapes the transient. Each run lasts 2.5 times
    the small-angle estimate ``(|y0|^(1-rho2) - band^(1-rho2)) Delta /
    ((1 - rho2) U)`` of the time to reach the band, at least 300 s and at
    most 3000 s.

    Parameters
    ----------
    deltas : sequence of float
        Look-aheads (m^rho2).
    scenario : Scenario
        The base scenario.
    workers : int, optional
        Processes (default two).

    Returns
    -------
    list of dict
        Per ``Delta``: ``Delta``, ``estimate_s``, ``settling_time_s``,
        ``overshoot_pct``, ``ye_rms_m`` (over the last third of the run).
    """
    base = dataclasses.replace(
        scenario, poses=((0.0, 0.0, 0.0, 0.0), (10000.0, 0.0, 0.0, 0.0)), s0_m=0.0, end_margin_m=100.0
    )
    a = 1.0 - base.param_value("rho2")
    band = metrics.settling_band(base.y_e0_m, base.settle_fraction)
    cases = []
    for d in deltas:
        est = (abs(base.y_e0_m) ** a - band**a) * d / (a * base.u_cruise)
        t_final = float(min(3000, max(300, 10 * math.ceil(2.5 * est / 10))))
        cases.append((d, est, dataclasses.replace(base.with_params(Delta=float(d)), t_final_s=t_final, steady_start_s=t_final)))
    results = run_jobs([(PAPER_LAW, "1", sc, None) for _d, _e, sc in cases], workers)
    rows = []
    for (d, est, _sc), res in zip(cases, results):
        if isinstance(res, str):
            rows.append({"Delta": d, "estimate_s": est, "settling_time_s": None, "overshoot_pct": None,
                         "ye_rms_m": None, "diverged": res})  # fmt: skip
            print(f"  FT Delta = {d:6.1f}: diverged: {res}", flush=True)
            continue
        t, ye = res.t, res["y_e"]
        ts = metrics.settling_time(t, ye, band)
        rows.append({
            "Delta": d,
            "estimate_s": est,
            "settling_time_s": None if math.isnan(ts) else ts,
            "overshoot_pct": metrics.overshoot_pct(t, ye),
            "ye_rms_m": metrics.window_max_rms(t, ye, 2.0 * t[-1] / 3.0)[1],
            "t_final_s": float(t[-1]),
        })  # fmt: skip
        print(f"  FT Delta = {d:6.1f}: settling {fmt(rows[-1]['settling_time_s'])} s "
              f"(estimate {est:.0f} s), overshoot {rows[-1]['overshoot_pct']:.2f} %, "
              f"wall {res.wall_s:.1f} s", flush=True)  # fmt: skip
    return rows


def baseline_straight(scenario: Scenario = PAPER_SCENARIO, t_final_s: float = 1500.0, workers=None):
    """Settling time and overshoot of ALOS and ILOS on a straight path (30 m off).

    The baselines' transient without the path's turns, to compare with the
    paper's Table 1 (ALOS 381 s / 15.8 %, ILOS 304 s / 29.2 %).

    Parameters
    ----------
    scenario : Scenario
        The base scenario.
    t_final_s : float
        Run length (s).
    workers : int, optional
        Processes (default two).

    Returns
    -------
    list of dict
        Per law: settling time and overshoot.
    """
    sc = dataclasses.replace(scenario, poses=((0.0, 0.0, 0.0, 0.0), (10000.0, 0.0, 0.0, 0.0)), s0_m=0.0,
                             t_final_s=t_final_s, steady_start_s=t_final_s)  # fmt: skip
    band = metrics.settling_band(sc.y_e0_m, sc.settle_fraction)
    rows = []
    baselines = laws_of_kind("baseline")
    for g, res in zip(baselines, run_jobs([(g, "1", sc, None) for g in baselines], workers)):
        if isinstance(res, str):
            rows.append({"guidance": g, "settling_time_s": None, "overshoot_pct": None, "diverged": res})
            continue
        ts = metrics.settling_time(res.t, res["y_e"], band)
        rows.append({"guidance": g, "settling_time_s": None if math.isnan(ts) else ts,
                     "overshoot_pct": metrics.overshoot_pct(res.t, res["y_e"])})  # fmt: skip
        print(f"  {g} on a straight path: settling {fmt(rows[-1]['settling_time_s'])} s, "
              f"overshoot {rows[-1]['overshoot_pct']:.2f} %, wall {res.wall_s:.1f} s", flush=True)  # fmt: skip
    return rows


def path_sensitivity(scenario: Scenario = PAPER_SCENARIO, workers=None):
    """Whole-path Table 1-2 metrics for other baseline look-aheads and filter settings.

    ALOS and ILOS with ``Delta`` in ``BASELINE_DELTAS`` (ALOS gain scaled
    as ``1 / (2 Delta^2)``, the block default's damping rule), the FT loop
    with ``omega_f`` in ``FILTER_OMEGAS``, and the FT and ALOS loops with
    the heading filter's rate feed-forward switched (``rate_feedforward``);
    the scenario's own values are the Table 1-2 runs and are not repeated.

    Parameters
    ----------
    scenario : Scenario
        The base scenario.
    workers : int, optional
        Processes (default two).

    Returns
    -------
    list of dict
        Per case: its Table 1-2 metrics and peak yaw moment.
    """
    cases = []
    for d in BASELINE_DELTAS:
        if d != scenario.param_value("Delta_alos"):
            cases.append((f"alos Delta={d:g}", "alos",
                          scenario.with_params(Delta_alos=d, gamma_alos=1.0 / (2.0 * d * d))))
        if d != scenario.param_value("Delta_ilos"):
            cases.append((f"ilos Delta={d:g}", "ilos", scenario.with_params(Delta_ilos=d)))
    for w in FILTER_OMEGAS:
        if w != scenario.param_value("omega_f"):
            cases.append((f"ft-eso-los omega_f={w:g}", "ft-eso-los", scenario.with_params(omega_f=w)))
    # The heading filter's rate feed-forward of gamma_p' (the known part of psi_d').
    for g in ("ft-eso-los", "alos"):
        flip = not scenario.rate_feedforward
        cases.append((f"{g} rate_feedforward={flip}", g, dataclasses.replace(scenario, rate_feedforward=flip)))
    results = run_jobs([(g, "1", sc, None) for _l, g, sc in cases], workers)
    rows = []
    for (label, _g, _sc), res in zip(cases, results):
        if isinstance(res, str):
            rows.append({"case": label, **{k: None for k, _ in TABLE12_KEYS}, "tau_r_peak_Nm": None, "diverged": res})
            print(f"  {label}: diverged: {res}", flush=True)
            continue
        m = loop_metrics(res)
        row = {"case": label, **{k: m[k] for k, _ in TABLE12_KEYS}, "tau_r_peak_Nm": float(np.max(np.abs(res["tau_r"]))),
               "actuators": m["actuators"]}  # fmt: skip
        rows.append(row)
        print(f"  {label}: y_e max {row['ye_max_m']:.3f} m, RMS {row['ye_rms_m']:.3f} m, "
              f"wall {res.wall_s:.1f} s", flush=True)  # fmt: skip
    return rows


def _sensitivity_markdown(rows, path_rows, straight_rows=()) -> str:
    lines = []
    if straight_rows:
        lines += [
            "**Baselines on a straight path** (30 m initial offset, same ship and sea; paper Table 1 beside):",
            "",
            "| law | settling time (s) | paper | overshoot (%) | paper |",
            "|---|---|---|---|---|",
        ]
        for r in straight_rows:
            p = PAPER_TABLES["guidance"][r["guidance"]]
            ov = "diverged" if r["overshoot_pct"] is None else f"{r['overshoot_pct']:.2f}"
            lines.append(f"| {GUIDANCE_LABEL[r['guidance']]} | {fmt(r['settling_time_s'])} | "
                         f"{p['settling_time_s']:g} | {ov} | {p['overshoot_pct']:g} |")  # fmt: skip
        lines.append("")
    lines += [
        "**FT-LOS look-ahead sensitivity** (straight path, 30 m initial offset, same ship and sea):",
        "",
        "| Delta | small-angle estimate (s) | settling time (s) | overshoot (%) | y_e RMS, last third (m) |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        if "diverged" in r:
            lines.append(f"| {r['Delta']:g} | {r['estimate_s']:.0f} | diverged: {r['diverged']} | | |")
            continue
        lines.append(f"| {r['Delta']:g} | {r['estimate_s']:.0f} | {fmt(r['settling_time_s'])} | "
                     f"{r['overshoot_pct']:.2f} | {r['ye_rms_m']:.3f} |")  # fmt: skip
    lines += [
        "",
        "**Whole-path sensitivity** (other baseline look-aheads, heading-filter bandwidths and rate feed-forward):",
        "",
        "| case | " + " | ".join(label for _k, label in TABLE12_KEYS) + " | peak tau_r (N m, whole run) |",
        "|---|" + "---|" * (len(TABLE12_KEYS) + 1),
    ]
    for r in path_rows:
        if "diverged" in r:
            lines.append(f"| {r['case']} | diverged: {r['diverged']} |" + " |" * len(TABLE12_KEYS))
            continue
        lines.append(f"| {r['case']} | " + " | ".join(fmt(r[k]) for k, _ in TABLE12_KEYS)
                     + f" | {r['tau_r_peak_Nm']:.3g} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def make_tables(out_dir, quick: bool = False, dt: float | None = None, sensitivity: bool = False,
                workers: int | None = None) -> dict:  # fmt: skip
    """Run the five loops, write ``tables.md``, ``tables.json`` and Figures 5-9.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Output folder (created).
    quick : bool
        The first 150 s only (CI): the same code path, shortened.
    dt : float, optional
        RK4 step (default the scenario's).
    sensitivity : bool
        Also run ``lookahead_sensitivity``, ``path_sensitivity`` and
        ``baseline_straight``.
    workers : int, optional
        Parallel processes (default 2).

    Returns
    -------
    dict
        ``files``, ``data`` (the ``tables.json`` content), ``markdown`` and
        ``timings`` (per run: ``sim_s``, ``wall_s``, ``rtf``), the form
        ``analysis.studies.reproduce`` expects.
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scenario = quick_scenario(150.0) if quick else PAPER_SCENARIO
    t0 = time.perf_counter()
    print(f"Tables 1-3: five runs{' (quick)' if quick else ''}", flush=True)
    runs = run_all(scenario, dt=dt, workers=workers, jobs=RUNS + FILTER_RUNS, progress=_print)
    wall_total = time.perf_counter() - t0
    tables = tables_from_runs(runs)
    timings = {
        f"{job[0]} mass {job[1]}" + (f" filters {job[2]}" if len(job) == 3 else ""):
            {"sim_s": float(r.t[-1]), "wall_s": r.wall_s, "rtf": r.rtf} for job, r in runs.items()
    }
    timings["all_runs_wall_s"] = wall_total
    print(f"  {len(runs)} runs: {wall_total:.1f} s wall", flush=True)
    md = tables_markdown(tables, scenario, timings)
    data = {"guidance": tables["guidance"], "mass": tables["mass"], "details": tables["details"],
            "actuators": tables["actuators"], "filters": tables["filters"]}  # fmt: skip
    if sensitivity:
        rows = lookahead_sensitivity(scenario=scenario, workers=workers)
        path_rows = path_sensitivity(scenario=scenario, workers=workers)
        straight_rows = baseline_straight(scenario=scenario, workers=workers)
        md += "\n" + _sensitivity_markdown(rows, path_rows, straight_rows)
        data["lookahead_sensitivity"] = rows
        data["path_sensitivity"] = path_rows
        data["baseline_straight"] = straight_rows
    files = make_figures(runs, out)
    json_path, md_path = out / "tables.json", out / "tables.md"
    json_path.write_text(json.dumps(data, indent=2))
    md_path.write_text("# Tables 1-3\n\n" + md + "\n" + "\n".join(f"![{pathlib.Path(f).stem}]({pathlib.Path(f).name})" for f in files) + "\n")
    files = [str(md_path), str(json_path)] + files
    return {"files": files, "data": data, "markdown": md, "timings": timings}


def main(argv=None):
    """Command line of the study (``--help`` lists the options).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).
    """
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.studies.tables", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", help="output folder (default: results/)")
    ap.add_argument("--quick", action="store_true", help="the first 150 s only (CI)")
    ap.add_argument("--dt", type=float, default=None, help="RK4 step (s), default the scenario's")
    ap.add_argument("--sensitivity", action="store_true", help="add the look-ahead and filter studies")
    args = ap.parse_args(argv)
    res = make_tables(args.out, quick=args.quick, dt=args.dt, sensitivity=args.sensitivity)
    print(res["markdown"])
    print(f"wrote {len(res['files'])} files to {args.out}/")


if __name__ == "__main__":
    main()
