"""Obstacle avoidance study: replanning times, the Figure 10 scenario, the three maps (Figure 11).

* **Replanning time** (``measure_replanning``): lattice + A* + QP + G2
  refit for a 1 km window of a straight reference around one obstacle and
  around five, median and worst of ``n_runs`` warm runs (the first, cold run
  is reported apart), and the grid A* baseline at the same clearance,
  resolution and cost over the same window: vertices expanded and time as
  ratios grid / lattice, measured in the same run.
* **Figure 10** (``avoidance_scenario``): a straight reference crossed
  by a circular obstacle; the sensor (range 500 m) reveals it at about
  70 s; the three guidance laws follow the reference, the replanner splices
  the detour in ahead of the ship, the loop continues on the new path.
  Reported per law: minimum clearance of the track to the obstacle, largest
  ``|y_e|`` after the switch and the resettling time (the time after the
  switch until ``|y_e|`` stays below ``RESETTLE_BAND_M``; NaN if it never
  does before the end of the run).
* **Figure 11** (``map_runs``): each built-in map planned start to
  goal (global spiral path, then avoidance), followed by the FT-ESO-LOS loop.

``python -m amsv_blocks.analysis.studies.avoidance --out results/ [--quick]``; ``make_avoidance``
is the reproduce stage and returns the report's ``avoidance`` entry.
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import json
import math
import pathlib
import time

import numpy as np

from amsv_blocks.avoidance.grid_astar import grid_astar
from amsv_blocks.avoidance.lattice import build_lattice
from amsv_blocks.avoidance.astar import lattice_astar
from amsv_blocks.avoidance.maps import BUILTIN_MAPS, load_map
from amsv_blocks.avoidance.obstacles import ObstacleSet
from amsv_blocks.avoidance.clearance import path_clearance
from amsv_blocks.avoidance.replan import LocalReplanner
from amsv_blocks.avoidance.route import plan_on_map
from amsv_blocks.systems.run import run

__all__ = [
    "ONE_OBSTACLE",
    "FIVE_OBSTACLES",
    "FIG10_OBSTACLE",
    "RESETTLE_BAND_M",
    "measure_replanning",
    "avoidance_scenario",
    "map_runs",
    "make_avoidance",
    "main",
]

GUIDANCE_LAWS = ("ft-eso-los", "alos", "ilos")
#: Benchmark windows: a straight 3 km reference, the 1 km window [500, 1500] m.
WINDOW = (500.0, 1500.0)
ONE_OBSTACLE = ((1000.0, 10.0, 60.0),)
FIVE_OBSTACLES = ((800.0, 5.0, 40.0), (950.0, -80.0, 40.0), (1050.0, 60.0, 50.0), (1200.0, -20.0, 40.0),
                  (1300.0, 100.0, 40.0))
#: Figure 10: obstacle (x, y, radius) on a straight reference along +x; revealed ~70 s at 3 m/s, 500 m range.
FIG10_OBSTACLE = (770.0, 10.0, 60.0)
FIG10_SENSOR_RANGE_M = 500.0
FIG10_YE0_M = 2.0
RESETTLE_BAND_M = 2.0
COLOURS = {"ft-eso-los": "tab:red", "alos": "saddlebrown", "ilos": "gold"}
#: line styles: the two baselines often run almost the same course, so ILOS is dashed over ALOS
STYLES = {"ft-eso-los": {"lw": 1.2}, "alos": {"lw": 2.2}, "ilos": {"lw": 1.2, "ls": "--"}}


def _straight(length=3000.0):
    from amsv_blocks.planning import plan_path

    return plan_path(np.array([[0.0, 0.0, 0.0, 0.0], [length, 0.0, 0.0, 0.0]]))


def measure_replanning(n_runs: int = 50, n_grid_runs: int = 10, speed: float = 3.0, params=None) -> dict:
    """Replanning time over the 1 km window around one and five obstacles, and the grid A* ratio.

    Parameters
    ----------
    n_runs : int
        Replanning repetitions (median and worst).
    n_grid_runs : int
        Repetitions of the grid A* comparison.
    speed : float
        Ship speed of the replanner (m/s).
    params : dict, optional
        Replanner options.

    Returns
    -------
    dict
        Per case (``"one"``, ``"five"``): ``replan_ms_median``,
        ``replan_ms_worst`` (lattice + A* + QP + refit, wall clock),
        ``replan_cpu_ms_median`` (the whole replan incl. splice, process CPU
        time: less sensitive to a shared machine),
        ``replan_ms_median_gc_frozen``, ``replan_ms_worst_gc_frozen`` (the
        same after ``gc.freeze()``), ``cold_ms`` (first
        run, OSQP set up), ``splice_ms_median``, ``stage_ms_median`` (per
        stage), ``lattice_vertices``, ``lattice_expanded``,
        ``grid_cells``, ``grid_expanded``, ``lattice_search_ms``,
        ``grid_search_ms`` (building + search, medians), and the ratios
        ``grid_expanded_ratio``, ``grid_time_ratio``.
    """
    path = _straight()
    out = {}
    for case, spec in (("one", ONE_OBSTACLE), ("five", FIVE_OBSTACLES)):
        obs = ObstacleSet.circles(spec)
        rp = LocalReplanner(params)
        t0 = time.perf_counter()
        cold = rp.replan(path, obs, WINDOW[0], speed, s_end=WINDOW[1])
        cold_ms = (time.perf_counter() - t0) * 1e3
        runs, cpu = [], []
        for _ in range(n_runs):
            c0 = time.process_time()
            runs.append(rp.replan(path, obs, WINDOW[0], speed, s_end=WINDOW[1]))
            cpu.append((time.process_time() - c0) * 1e3)
        rep = np.array([r.timings_ms["replan"] for r in runs])
        # the worst cases above are garbage-collector pauses over every object of the
        # process; gc.freeze() (what a real-time loop would call after setup) removes them
        gc.collect()
        gc.freeze()
        try:
            frozen = np.array([rp.replan(path, obs, WINDOW[0], speed, s_end=WINDOW[1]).timings_ms["replan"]
                               for _ in range(n_runs)])
        finally:
            gc.unfreeze()
        stages = {k: float(np.median([r.timings_ms[k] for r in runs])) for k in ("lattice", "astar", "qp", "refit")}
        lat_p = rp.lattice_params
        lat_t, grid_t = [], []
        for _ in range(n_grid_runs):
            t0 = time.perf_counter()
            lat = build_lattice(path, obs, WINDOW[0], WINDOW[1], speed, lat_p)
            ra = lattice_astar(lat)
            t1 = time.perf_counter()
            g = grid_astar(obs, (WINDOW[0], 0.0), (WINDOW[1], 0.0),
                           (WINDOW[0], WINDOW[1], -lat_p["lateral_max"], lat_p["lateral_max"]),
                           lat_p["lateral_step"], lat_p["D_safe"], lat_p["w_obs"], lat_p["D_buffer"])
            t2 = time.perf_counter()
            lat_t.append((t1 - t0) * 1e3)
            grid_t.append((t2 - t1) * 1e3)
        out[case] = {
            "n_obstacles": len(spec),
            "n_runs": n_runs,
            "replan_ms_median": float(np.median(rep)),
            "replan_ms_worst": float(rep.max()),
            "replan_cpu_ms_median": float(np.median(cpu)),
            "replan_ms_median_gc_frozen": float(np.median(frozen)),
            "replan_ms_worst_gc_frozen": float(frozen.max()),
            "cold_ms": float(cold_ms),
            "splice_ms_median": float(np.median([r.timings_ms["splice"] for r in runs])),
            "stage_ms_median": stages,
            "min_clearance_m": float(cold.min_clearance),
            "max_kappa_per_m": float(cold.max_kappa),
            "lattice_vertices": int(lat.n_vertices),
            "lattice_expanded": int(ra.expanded),
            "grid_cells": int(g.n_cells),
            "grid_expanded": int(g.expanded),
            "lattice_search_ms": float(np.median(lat_t)),
            "grid_search_ms": float(np.median(grid_t)),
            "grid_expanded_ratio": g.expanded / ra.expanded,
            "grid_time_ratio": float(np.median(grid_t) / np.median(lat_t)),
        }
    return out


def _spec(guidance, poses, path, t_final, y_e0):
    """The run of ``guidance`` on ``path`` (starting at ``poses[0]``): the paper's scenario, shortened."""
    from amsv_blocks.systems.spec import RunSpec
    from amsv_blocks.systems.scenario import PAPER_SCENARIO

    sc = dataclasses.replace(PAPER_SCENARIO, poses=tuple(tuple(float(v) for v in p) for p in poses),
                             y_e0_m=y_e0, t_final_s=float(t_final), steady_start_s=0.5 * float(t_final))
    return RunSpec(guidance, sc, path=path)


def _resettle(t, ye, t_switch, band):
    after = t >= t_switch
    out = np.flatnonzero(after & (np.abs(ye) > band))
    if out.size == 0:
        return 0.0
    if out[-1] == t.size - 1:
        return math.nan
    return float(t[out[-1] + 1] - t_switch)


def avoidance_scenario(quick: bool = False, replanner: LocalReplanner | None = None) -> dict:
    """The Figure 10 scenario for the three guidance laws.

    Parameters
    ----------
    quick : bool
        Shortened runs (CI).
    replanner : LocalReplanner, optional
        The replanner (default its defaults).

    Returns
    -------
    dict
        ``reference``, ``obstacles``, and per law ``run`` (OnlineResult) and
        the numbers ``t_switch_s``, ``min_clearance_m``, ``ye_after_switch_max_m``,
        ``resettle_time_s``, ``gamma_p_jump_rad``.
    """
    ref = _straight()
    obs = ObstacleSet.circles([FIG10_OBSTACLE])
    t_final = 300.0 if quick else 450.0
    out = {"reference": ref, "obstacles": obs, "laws": {}}
    for g in GUIDANCE_LAWS:
        spec = _spec(g, ((0, 0, 0, 0), (3000, 0, 0, 0)), ref, t_final, FIG10_YE0_M)
        online = run(spec.replace(obstacles=obs, online={"sensor_range": FIG10_SENSOR_RANGE_M, "replanner": replanner}))
        ev = [e for e in online.events if e["result"] is not None]
        t_sw = ev[0]["t"] if ev else math.nan
        ye = online["y_e"]
        after = online.t >= t_sw
        out["laws"][g] = {
            "run": online,
            "t_switch_s": t_sw,
            "min_clearance_m": float(obs.clearance(online["x"], online["y"]).min()),
            "ye_after_switch_max_m": float(np.abs(ye[after]).max()) if ev else math.nan,
            "resettle_time_s": _resettle(online.t, ye, t_sw, RESETTLE_BAND_M) if ev else math.nan,
            "gamma_p_jump_rad": float(ev[0]["gamma_p_jump"]) if ev else math.nan,
            "replan_ms": float(ev[0]["result"].timings_ms["replan"]) if ev else math.nan,
        }
    return out


def map_runs(quick: bool = False, guidance: str = "ft-eso-los") -> dict:
    """Plan each built-in map and follow the planned path (Figure 11).

    Parameters
    ----------
    quick : bool
        Shortened runs (CI).
    guidance : str
        The guidance law.

    Returns
    -------
    dict
        Map name -> its path, windows, track and clearances.
    """
    out = {}
    for name in sorted(BUILTIN_MAPS):
        sc_map = load_map(name)
        t0 = time.perf_counter()
        path, results = plan_on_map(sc_map)
        plan_ms = (time.perf_counter() - t0) * 1e3
        _, c = path_clearance(path, sc_map.map, step=1.0)
        t_final = 300.0 if quick else math.floor((path.length - 150.0) / 3.0)
        res = run(_spec(guidance, sc_map.poses, path, t_final, FIG10_YE0_M))
        x, y = res["x"], res["y"]
        out[name] = {
            "scenario": sc_map,
            "path": path,
            "windows": results,
            "t": res.t,
            "x": x,
            "y": y,
            "psi": res["psi"],
            "y_e": res["y_e"],
            "min_clearance_m": float(c.min()),
            "track_min_clearance_m": float(sc_map.map.clearance(x, y).min()),
            "path_length_m": float(path.length),
            "plan_ms": plan_ms,
            "n_windows": len(results),
        }
    return out


def _plot_fig10(fig10, path_png):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(12, 8))
    ax = fig.add_subplot(2, 1, 1)
    ref = fig10["reference"]
    s = np.linspace(0, 1800, 900)
    x, y, _, _ = ref.evaluate(s)
    ax.plot(x, y, "k-", lw=1.2, label="reference path")
    ob = fig10["obstacles"].obstacles[0]
    d_safe = LocalReplanner().d_safe
    ax.add_patch(plt.Circle((ob.x, ob.y), ob.radius, color="tab:blue", alpha=0.8, label="obstacle"))
    ax.add_patch(plt.Circle((ob.x, ob.y), ob.radius + d_safe, fill=False, ls="--", color="tab:blue",
                            label="D_safe"))
    first = fig10["laws"]["ft-eso-los"]["run"]
    xp, yp, _, _ = first.path.evaluate(np.linspace(0, 1800, 1800))
    ax.plot(xp, yp, color="limegreen", lw=4.0, alpha=0.5, label="avoidance path")
    for g, d in fig10["laws"].items():
        r = d["run"]
        ax.plot(r["x"], r["y"], color=COLOURS[g], label=f"{g} track", **STYLES[g])
    ax.set_xlim(0, 1500)
    ax.set_ylim(-250, 250)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(fontsize=7, ncol=3, loc="lower left")
    ax.set_title("Online obstacle avoidance (cf. the paper's Figure 10)")
    for k, sig in enumerate(("y_e", "x_e")):
        a = fig.add_subplot(2, 2, 3 + k)
        for g, d in fig10["laws"].items():
            a.plot(d["run"].t, d["run"][sig], color=COLOURS[g], label=g, **STYLES[g])
            a.axvline(d["t_switch_s"], color=COLOURS[g], ls=":", lw=0.8)
        a.set_xlabel("t (s)")
        a.set_ylabel(f"{sig} (m)")
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path_png, dpi=110)
    plt.close(fig)


def _plot_fig11(maps, path_png):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(maps), 1, figsize=(9, 5 * len(maps)))
    for ax, (name, d) in zip(np.atleast_1d(axes), maps.items()):
        occ = d["scenario"].map
        ax.imshow(occ.image(), cmap="gray", extent=occ.extent, origin="upper", vmin=0, vmax=1)
        s = np.linspace(0, d["path"].length, 3000)
        x, y, _, _ = d["path"].evaluate(s)
        ax.plot(x, y, color="limegreen", lw=4.0, alpha=0.5, label="planned path")
        ax.plot(d["x"], d["y"], color="tab:red", lw=1.0, label="track (FT-ESO-LOS)")
        k = np.linspace(0, d["x"].size - 1, 25).astype(int)
        ax.quiver(d["x"][k], d["y"][k], np.cos(d["psi"][k]), np.sin(d["psi"][k]), color="tab:blue",
                  angles="xy", scale=30, width=0.004, label="heading")
        P = np.array(d["scenario"].poses)
        ax.plot(P[:, 0], P[:, 1], "o", mfc="none", mec="orange", ms=9, label="target poses")
        ax.set_title(f"{name}: path {d['path_length_m']:.0f} m, min clearance {d['min_clearance_m']:.1f} m")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path_png, dpi=90)
    plt.close(fig)


def make_avoidance(out_dir, quick: bool = False) -> dict:
    """Run the study, write the figures and ``avoidance.json``; return the report's ``avoidance`` entry.

    Keys: ``d_safe_m``, ``replan_ms_median``, ``replan_ms_worst`` (five
    obstacles; ``..._one_obstacle`` for one), ``grid_astar_ratio`` (time,
    grid / lattice) and ``grid_astar_expanded_ratio``; one dict per guidance
    law (``"ft-eso-los"``, ``"alos"``, ``"ilos"``: ``min_clearance_m``,
    ``resettle_time_s``, ``ye_after_switch_max_m``, ``t_switch_s``,
    ``gamma_p_jump_rad``, ``replan_ms``) and per map (``"coast"``,
    ``"island"``, ``"reef"``: ``min_clearance_m``, ``path_length_m``,
    ``track_min_clearance_m``, ``plan_ms``, ``n_windows``); ``benchmark``
    (everything ``measure_replanning`` measured); and, for the reproduce
    stage, ``files``, ``markdown``, ``timings``.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Output folder (created).
    quick : bool
        Shortened runs (CI).

    Returns
    -------
    dict
        ``files``, ``data``, ``markdown`` (the report section) and, where measured, ``timings``.
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    bench = measure_replanning(n_runs=10 if quick else 50, n_grid_runs=3 if quick else 10)
    t1 = time.perf_counter()
    fig10 = avoidance_scenario(quick=quick)
    t2 = time.perf_counter()
    maps = map_runs(quick=quick)
    t3 = time.perf_counter()
    f10 = out / "avoidance_fig10.png"
    f11 = out / "avoidance_maps_fig11.png"
    _plot_fig10(fig10, f10)
    _plot_fig11(maps, f11)
    entry = {
        "d_safe_m": LocalReplanner().d_safe,
        "replan_ms_median": bench["five"]["replan_ms_median"],
        "replan_ms_worst": bench["five"]["replan_ms_worst"],
        "replan_ms_median_one_obstacle": bench["one"]["replan_ms_median"],
        "replan_ms_worst_one_obstacle": bench["one"]["replan_ms_worst"],
        "grid_astar_ratio": bench["five"]["grid_time_ratio"],
        "grid_astar_expanded_ratio": bench["five"]["grid_expanded_ratio"],
        "benchmark": bench,
        # one entry per guidance law and per map, by name
        **{g: {k: v for k, v in d.items() if k != "run"} for g, d in fig10["laws"].items()},
        **{n: {k: d[k] for k in ("min_clearance_m", "track_min_clearance_m", "path_length_m", "plan_ms",
                                 "n_windows")} for n, d in maps.items()},
    }
    json_path = out / "avoidance.json"
    json_path.write_text(json.dumps(entry, indent=2, default=float))
    md = [
        f"D_safe = {entry['d_safe_m']:.0f} m. Replanning (lattice + A* + QP + G2 refit) of a 1 km window, "
        f"median / worst of {bench['five']['n_runs']} warm runs: one obstacle "
        f"{bench['one']['replan_ms_median']:.1f} / {bench['one']['replan_ms_worst']:.1f} ms, five obstacles "
        f"{bench['five']['replan_ms_median']:.1f} / {bench['five']['replan_ms_worst']:.1f} ms (paper: < 100 ms). "
        f"Grid A* at the same clearance and resolution over the same window: "
        f"{bench['five']['grid_expanded_ratio']:.1f}x the vertices expanded, "
        f"{bench['five']['grid_time_ratio']:.1f}x the time (five obstacles).",
        "",
        "| guidance | switch (s) | min clearance (m) | max abs y_e after switch (m) | resettle (s) |",
        "|---|---|---|---|---|",
    ]
    for g in GUIDANCE_LAWS:
        d = entry[g]
        md.append(f"| {g} | {d['t_switch_s']:.0f} | {d['min_clearance_m']:.1f} | {d['ye_after_switch_max_m']:.2f} | "
                  f"{d['resettle_time_s']:.0f} |")
    md += ["", "| map | path length (m) | min clearance, path (m) | min clearance, track (m) | windows |",
           "|---|---|---|---|---|"]
    for n in maps:
        d = entry[n]
        md.append(f"| {n} | {d['path_length_m']:.0f} | {d['min_clearance_m']:.1f} | "
                  f"{d['track_min_clearance_m']:.1f} | {d['n_windows']} |")
    md += ["", f"![avoidance]({f10.name})", "", f"![maps]({f11.name})"]
    return {
        **entry,
        "files": [str(f10), str(f11), str(json_path)],
        "markdown": "\n".join(md),
        "timings": {"benchmark_s": t1 - t0, "fig10_s": t2 - t1, "maps_s": t3 - t2},
    }


def main(argv=None):
    """Command line of the study (``--help`` lists the options).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).
    """
    ap = argparse.ArgumentParser(description="Obstacle avoidance study (Figures 10 and 11, replanning times).")
    ap.add_argument("--out", default="results", help="output folder")
    ap.add_argument("--quick", action="store_true", help="shortened runs")
    args = ap.parse_args(argv)
    res = make_avoidance(args.out, quick=args.quick)
    print(res["markdown"])


if __name__ == "__main__":
    main()
