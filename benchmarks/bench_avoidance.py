"""Benchmark: local replanning time and the grid A* baseline, measured in the same run.

Replanning = lattice + A* + QP + G2 refit for the 1 km window [500, 1500] m
of a straight reference, around one obstacle and around five
(``analysis.studies.avoidance.ONE_OBSTACLE``, ``FIVE_OBSTACLES``): median and worst
of N warm runs (the cold first run, which sets up OSQP, is printed apart),
the median per stage, and the splice into the full path apart. The
baseline is an 8-connected grid A* over the same window at the same
clearance (D_safe), resolution (the lattice's lateral step) and obstacle
cost: vertices expanded and time (building + search) as ratios grid / lattice.

Run from the repository root::

    python -m benchmarks.bench_avoidance [--runs 50] [--grid-runs 10]
"""

from __future__ import annotations

import argparse
import os
import time

from amsv_blocks.analysis.studies.avoidance import measure_replanning


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=50, help="timed replans per case")
    ap.add_argument("--grid-runs", type=int, default=10, help="timed lattice / grid searches per case")
    args = ap.parse_args(argv)
    t_cpu = time.process_time()
    t_wall = time.perf_counter()
    res = measure_replanning(n_runs=args.runs, n_grid_runs=args.grid_runs)
    cpu = time.process_time() - t_cpu
    wall = time.perf_counter() - t_wall
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; "
          f"benchmark CPU/wall = {cpu / wall:.2f} (below 1: the machine was shared)")
    print("case  obstacles  replan median  worst  cold  | lattice  A*   QP  refit (ms) | splice (ms)")
    for case, r in res.items():
        st = r["stage_ms_median"]
        print(f"{case:5s} {r['n_obstacles']:9d}  {r['replan_ms_median']:13.2f} {r['replan_ms_worst']:6.2f} "
              f"{r['cold_ms']:5.1f} | {st['lattice']:7.2f} {st['astar']:5.2f} {st['qp']:4.2f} {st['refit']:6.2f} "
              f"| {r['splice_ms_median']:6.2f}")
    print()
    print("case  lattice: vertices expanded  ms | grid: cells expanded  ms | ratio expanded  time")
    for case, r in res.items():
        print(f"{case:5s} {r['lattice_vertices']:17d} {r['lattice_expanded']:8d} {r['lattice_search_ms']:4.1f} | "
              f"{r['grid_cells']:10d} {r['grid_expanded']:8d} {r['grid_search_ms']:4.1f} | "
              f"{r['grid_expanded_ratio']:14.1f} {r['grid_time_ratio']:5.1f}")
    print()
    print("detour: " + ", ".join(f"{c} min clearance {r['min_clearance_m']:.1f} m, max |kappa| "
                                 f"{r['max_kappa_per_m']:.4f} 1/m" for c, r in res.items()))
    print("after gc.freeze(): " + ", ".join(f"{c} median {r['replan_ms_median_gc_frozen']:.2f} ms, worst "
                                           f"{r['replan_ms_worst_gc_frozen']:.2f} ms" for c, r in res.items()))
    print("CPU time per replan (splice included), median: "
          + ", ".join(f"{c} {r['replan_cpu_ms_median']:.1f} ms" for c, r in res.items()))
    print(f"paper: avoidance path in < 100 ms; target: median < 10 ms "
          f"(one obstacle {res['one']['replan_ms_median']:.1f} ms, five {res['five']['replan_ms_median']:.1f} ms)")


if __name__ == "__main__":
    main()
