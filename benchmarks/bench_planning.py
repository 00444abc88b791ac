"""Benchmark: the spiral planner and the path queries of the closed loop.

Measured in one process, every time a median over repeats:

1. baseline: one cubic-spiral boundary-value solve (Newton), the first
   joint spiral of the paper's path;
2. one quartic solve (constrained minimum of J) of the same ends;
3. ``plan_path`` on the paper's five poses (Section 6.1) and on a 20-pose
   survey (lawnmower) pattern, orders 3 and 4;
4. ``ReferencePath.evaluate`` at one ``s`` (the call made inside every
   right-hand side of the closed loop), on 10,000 points at once,
   ``project`` without and with a guess, and one reference-block update.

Targets: the paper's path under 20 ms, one cubic solve under 1 ms.
Run ``python -m benchmarks.bench_planning``; it prints medians and ratios to
the baseline, it asserts nothing about time.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from amsv_blocks.planning import DEFAULT_K, PAPER_POSES, assign_headings, plan_path, solve_spiral
from amsv_blocks.reference import reference_block
from benchmarks.timing import median_time


def survey_poses(lines: int = 10, length: float = 2500.0, spacing: float = 1000.0) -> np.ndarray:
    """A lawnmower pattern: ``2 lines`` waypoints, headings by step 1 of Algorithm 1."""
    pts = []
    for i in range(lines):
        xs = (0.0, length) if i % 2 == 0 else (length, 0.0)
        pts += [(x, spacing * i) for x in xs]
    return assign_headings(pts)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15, help="repeats per measurement (median reported)")
    args = ap.parse_args(argv)
    r = max(3, args.repeat)

    paper = plan_path(PAPER_POSES)
    first = paper.segments[0]
    start, end = first.start_state(), first.end_state()
    survey = survey_poses()
    survey_path = plan_path(survey)

    rows = []
    t_base = median_time(lambda: solve_spiral(start, end, wrap=False), r, 20)
    rows.append(("cubic spiral solve (baseline)", t_base))
    cases = [
        ("quartic spiral solve (min J)", lambda: solve_spiral(start, end, order=4, wrap=False), r, 3),
        ("plan_path, paper's 5 poses", lambda: plan_path(PAPER_POSES), r, 3),
        ("plan_path, paper's 5 poses, order 4", lambda: plan_path(PAPER_POSES, order=4), r, 1),
        ("plan_path, 20-pose survey", lambda: plan_path(survey), r, 1),
        ("plan_path, 20-pose survey, order 4", lambda: plan_path(survey, order=4), max(3, r // 3), 1),
    ]
    rows += [(name, median_time(fn, rep, num)) for name, fn, rep, num in cases]

    rng = np.random.default_rng(0)
    s_pts = rng.uniform(0.0, paper.length, 10_000)
    s_list = s_pts.tolist()
    it = iter(range(10**9))

    def one_eval():
        paper.evaluate(s_list[next(it) % 10_000])

    rows.append(("evaluate(s), one scalar", median_time(one_eval, r, 2000)))
    rows.append(("evaluate(s), 10,000 points", median_time(lambda: paper.evaluate(s_pts), r, 3)))
    x, y, _, _ = paper.evaluate(2300.0)
    qx, qy = x + 20.0, y - 15.0
    rows.append(("project(x, y), global", median_time(lambda: paper.project(qx, qy), r, 20)))
    rows.append(("project(x, y, s_guess)", median_time(lambda: paper.project(qx, qy, s_guess=2290.0), r, 200)))
    blk = reference_block(paper)
    xs = np.array([2300.0])
    u = np.array([x + 20.0, y - 15.0, 0.5, 3.0, 0.01])
    rows.append(("reference block update (35)", median_time(lambda: blk.updfcn(0.0, xs, u, blk.params), r, 2000)))

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"spiral planner benchmark (median of {r} repeats; K = {DEFAULT_K:g} m/rad; "
          f"1-min load average {load:.2f} on {os.cpu_count()} cores)")
    print(f"paper path: {paper.length:.1f} m, {len(paper.segments)} segments; "
          f"survey path: {survey_path.length:.1f} m, {len(survey_path.segments)} segments")
    print(f"{'measurement':42s} {'median':>12s} {'x cubic solve':>14s}")
    for name, t in rows:
        unit = f"{t * 1e3:9.3f} ms" if t >= 1e-4 else f"{t * 1e6:9.2f} us"
        print(f"{name:42s} {unit:>12s} {t / t_base:14.3g}")
    t_paper = rows[2][1]
    print(f"targets: paper path {t_paper * 1e3:.2f} ms (< 20 ms: {'yes' if t_paper < 0.02 else 'no'}), "
          f"cubic solve {t_base * 1e3:.3f} ms (< 1 ms: {'yes' if t_base < 1e-3 else 'no'})")


if __name__ == "__main__":
    main()
