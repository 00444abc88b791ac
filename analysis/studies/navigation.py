"""Sensor noise and the navigation filter in the FT-ESO-LOS loop (beyond the paper).

``python -m amsv_blocks.analysis.studies.navigation --out results/ [--quick]``

Five runs of the paper's loop over the paper scenario (``--quick``: the
first 300 s, ``systems.scenario.quick_scenario``), the same sea:

1. ``perfect``: the guidance and controllers read the vessel's true ``psi``
   and ``r`` (the paper's assumption, the tables' loop);
2. ``raw``: a gyro compass and a rate gyro with the default noise of
   ``amsv_blocks.navigation`` (``Scenario.sensor_noise``), fed raw;
3. ``filtered``: the same readings through the Kalman-Bucy filter
   ``nav_filter_block`` (``Scenario.navigation``);
4. ``raw_bias``, ``filtered_bias``: as 2 and 3 with a constant rate-gyro
   bias of ``GYRO_BIAS_DEGPS`` (``Scenario.gyro_bias_degps``).

Reported per run: ``y_e`` max / RMS over the steady-state window (the
tables' metric code, ``amsv_blocks.systems.metrics.loop_metrics``), the yaw moment's
peak over the whole run and its peak / RMS over the steady-state window,
the heading-tracking error ``wrap(psi - psi_d)`` RMS, and the error of the
heading and yaw rate the controllers read (zero, the raw noise, or the
filter's error) as RMS over the same window, and its mean, and the wear
metrics of both thrusters over that window (``actuators``,
``systems.metrics.wear_metrics``). Writes ``navigation.md``,
``navigation.json`` and ``navigation.png``.

Stage contract of ``analysis.studies.reproduce``: ``make_navigation`` returns
``{"files", "data", "markdown", "timings"}``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import pathlib
import time

import numpy as np

from amsv_blocks import metrics
from amsv_blocks.utils import wrap_angle
from amsv_blocks.systems.start import input_signals
from amsv_blocks.systems.scenario import PAPER_SCENARIO, Scenario, quick_scenario

from .report_io import write_stage_files
from amsv_blocks.systems.batch import run_jobs
from amsv_blocks.systems.metrics import loop_metrics
from amsv_blocks.systems.tables import wear_markdown

__all__ = ["GYRO_BIAS_DEGPS", "CASES", "navigation_cases", "case_metrics", "make_navigation", "main"]

#: Constant rate-gyro bias of the bias cases (deg/s): a MEMS gyro's turn-on bias.
GYRO_BIAS_DEGPS = 0.3

#: Case -> the scenario switches that make it.
CASES = {
    "perfect": {},
    "raw": {"sensor_noise": True},
    "filtered": {"navigation": True},
    "raw_bias": {"sensor_noise": True, "gyro_bias_degps": GYRO_BIAS_DEGPS},
    "filtered_bias": {"navigation": True, "gyro_bias_degps": GYRO_BIAS_DEGPS},
}

_LABELS = {
    "perfect": "perfect sensors (paper)",
    "raw": "noisy sensors, raw",
    "filtered": "noisy sensors, navigation filter",
    "raw_bias": f"raw, gyro bias {GYRO_BIAS_DEGPS} deg/s",
    "filtered_bias": f"filter, gyro bias {GYRO_BIAS_DEGPS} deg/s",
}


def navigation_cases(scenario: Scenario) -> dict:
    """Case name -> its scenario (the same sea and seed in all).

    Parameters
    ----------
    scenario : Scenario
        The base scenario.

    Returns
    -------
    dict
        Case name -> Scenario.
    """
    return {name: dataclasses.replace(scenario, **changes) for name, changes in CASES.items()}


def case_metrics(res) -> dict:
    """The numbers of one run (see the module docstring).

    Parameters
    ----------
    res : RunResult
        One run.

    Returns
    -------
    dict
        Its numbers (see the module docstring).
    """
    sc = res.scenario
    m = loop_metrics(res)
    t = res.t
    t0, t1 = m["steady_window_s"]
    win = (t >= t0) & (t <= t1)
    tau_peak_ss, tau_rms_ss = metrics.window_max_rms(t, res["tau_r"], t0, t1)
    e_track = wrap_angle(res["psi"] - res["psi_d"])
    if sc.navigation:
        e_psi, e_r = wrap_angle(res["psi_hat"] - res["psi"]), res["r_hat"] - res["r"]
    elif sc.sensor_noise:
        U = input_signals(sc, t, sc.seed)
        e_psi, e_r = U["n_psi"], U["n_r"]  # the bias included
    else:
        e_psi, e_r = np.zeros_like(t), np.zeros_like(t)
    rms = lambda y: float(np.sqrt(np.mean(np.asarray(y)[win] ** 2)))  # noqa: E731
    return {
        "ye_max_m": m["ye_max_m"],
        "ye_rms_m": m["ye_rms_m"],
        "settling_time_s": m["settling_time_s"],
        "tau_r_peak_Nm": float(np.max(np.abs(res["tau_r"]))),
        "tau_r_peak_steady_Nm": tau_peak_ss,
        "tau_r_rms_steady_Nm": tau_rms_ss,
        "heading_track_rms_deg": math.degrees(rms(e_track)),
        "heading_track_mean_deg": math.degrees(float(np.mean(e_track[win]))),
        "heading_read_err_rms_deg": math.degrees(rms(e_psi)),
        "rate_read_err_rms_degps": math.degrees(rms(e_r)),
        "rate_read_err_mean_degps": math.degrees(float(np.mean(np.asarray(e_r)[win]))),
        "steady_window_s": [t0, t1],
        "actuators": m["actuators"],
        "wall_s": res.wall_s,
        "rtf": res.rtf,
    }


def _markdown(rows: dict, scenario: Scenario, wall: float) -> str:
    head = (
        "| case | y_e max (m) | y_e RMS (m) | peak tau_r, whole run (N m) | peak / RMS tau_r, steady (N m) "
        "| heading tracking RMS / mean (deg) | heading read error RMS (deg) | rate read error RMS / mean (deg/s) |"
    )
    lines = [head, "|" + "---|" * 8]
    for name, r in rows.items():
        if "diverged" in r:
            lines.append(f"| {_LABELS[name]} | diverged: {r['diverged']} |" + " |" * 6)
            continue
        lines.append(
            f"| {_LABELS[name]} | {r['ye_max_m']:.3f} | {r['ye_rms_m']:.4f} | {r['tau_r_peak_Nm']:.3g} "
            f"| {r['tau_r_peak_steady_Nm']:.3g} / {r['tau_r_rms_steady_Nm']:.3g} | {r['heading_track_rms_deg']:.3g} / {r['heading_track_mean_deg']:.2g} "
            f"| {r['heading_read_err_rms_deg']:.3g} | {r['rate_read_err_rms_degps']:.3g} / {r['rate_read_err_mean_degps']:.2g} |"
        )
    win = next((r["steady_window_s"] for r in rows.values() if "steady_window_s" in r), None)
    span = f"[{win[0]:.0f}, {win[1]:.0f}] s" if win else "n/a"
    return (
        f"FT-ESO-LOS loop, same sea (seed {scenario.seed}); steady-state window {span}; "
        f"five runs in {wall:.1f} s wall.\n\n" + "\n".join(lines) + "\n\n"
        "Thruster wear over the steady window (systems.metrics.wear_metrics):\n\n"
        + wear_markdown({_LABELS[n]: r.get("actuators") for n, r in rows.items()})
    )


def _figure(runs: dict, out: pathlib.Path) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for name, res in runs.items():
        if isinstance(res, str):
            continue
        t = res.t
        axes[0].plot(t, res["y_e"], lw=0.6, label=_LABELS[name])
        axes[1].plot(t, res["tau_r"] / 1e6, lw=0.5, label=_LABELS[name])
        if name.endswith("bias"):
            continue  # the table has them; the figure shows the noise-only cases
        if name == "filtered":
            axes[2].plot(t, np.degrees(wrap_angle(res["psi_hat"] - res["psi"])), lw=0.5, label="psi_hat - psi (filter)")
        elif name == "raw":
            axes[2].plot(t, np.degrees(input_signals(res.scenario, t, res.scenario.seed)["n_psi"]), lw=0.3,
                         alpha=0.6, label="psi_m - psi (raw compass)")  # fmt: skip
    t0 = next(r.scenario.steady_start_s for r in runs.values() if not isinstance(r, str))
    axes[0].set_ylim(-2.0, 2.0)
    axes[0].axvline(t0, color="k", lw=0.5, ls=":")
    axes[0].set_ylabel("y_e (m)")
    axes[1].set_ylabel("tau_r (MN m)")
    axes[2].set_ylabel("heading read error (deg)")
    axes[2].set_xlabel("t (s)")
    for ax in axes:
        ax.legend(loc="upper right", fontsize=8)
    axes[0].set_title("FT-ESO-LOS with perfect, raw noisy and filtered heading / yaw-rate sensors")
    path = out / "navigation.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def make_navigation(out_dir, quick: bool = False, workers: int | None = None) -> dict:
    """Run the five cases and write the table, JSON and figure.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created).
    quick : bool
        The first 300 s only (``quick_scenario()``), for CI.
    workers : int, optional
        Processes (default two).

    Returns
    -------
    dict
        ``files``, ``data`` (case -> metrics), ``markdown`` and ``timings``.
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scenario = quick_scenario() if quick else PAPER_SCENARIO
    cases = navigation_cases(scenario)
    print(f"Navigation: five runs{' (quick)' if quick else ''}", flush=True)
    t0 = time.perf_counter()
    results = run_jobs([("ft-eso-los", "1", sc, None) for sc in cases.values()], workers=workers)
    wall = time.perf_counter() - t0
    runs = dict(zip(cases, results))
    rows = {}
    for name, res in runs.items():
        rows[name] = {"diverged": res} if isinstance(res, str) else case_metrics(res)
        if not isinstance(res, str):
            print(f"  {name:>8s}: {res.t[-1]:6.0f} s simulated in {res.wall_s:5.1f} s wall ({res.rtf:4.0f}x)", flush=True)
    md = _markdown(rows, scenario, wall)
    fig = _figure(runs, out)
    json_path, md_path = write_stage_files(out, "navigation", "Sensor noise and the navigation filter", rows, md, fig)
    timings = {name: {"sim_s": float(r.t[-1]), "wall_s": r.wall_s, "rtf": r.rtf} for name, r in runs.items()
               if not isinstance(r, str)}  # fmt: skip
    timings["five_runs_wall_s"] = wall
    return {"files": [str(md_path), str(json_path), fig], "data": rows, "markdown": md, "timings": timings}


def main(argv=None):
    """Command line of the study (``--help`` lists the options).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).
    """
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.studies.navigation", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", help="output folder (default: results/)")
    ap.add_argument("--quick", action="store_true", help="the first 300 s only (CI)")
    args = ap.parse_args(argv)
    res = make_navigation(args.out, quick=args.quick)
    print(res["markdown"])
    print(f"wrote {len(res['files'])} files to {args.out}/")


if __name__ == "__main__":
    main()
