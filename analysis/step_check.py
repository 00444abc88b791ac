"""Numerical honesty: halving the RK4 step changes no table entry by 5 % or more.

``python -m analysis.step_check [--quick] [--dt 0.05]``

Runs the five table runs (``analysis.tables.RUNS``) at the step ``dt`` and at
``dt / 2`` with the *same* sea: the white noise is drawn on the scenario's
own grid (``noise_dt_s``) and held, so both runs integrate the same
differential equation with the same inputs. Prints every Table 1-3 entry at
both steps and the relative change ``|a(dt/2) - a(dt)| / |a(dt/2)|``, and
exits with status 1 if any change reaches 5 %.

A settling time that does not exist at either step ("not settled") counts as
unchanged when it is missing at both steps, and as a failure otherwise.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from analysis.tables import run_all, tables_from_runs
from systems.scenario import PAPER_SCENARIO, quick_scenario

__all__ = ["compare_tables", "step_check", "main"]

#: Largest relative change allowed by the issue.
TOLERANCE = 0.05


def _entries(tables: dict):
    """``(label, value)`` of every Table 1-3 entry."""
    for g, row in tables["guidance"].items():
        for key, v in row.items():
            yield f"{g}.{key}", v
    for m, row in tables["mass"].items():
        for key, v in row.items():
            yield f"mass {m}.{key}", v


def compare_tables(coarse: dict, fine: dict) -> list[dict]:
    """Per entry: ``label``, ``coarse``, ``fine``, ``rel_change`` (``nan`` if undefined)."""
    fine_d = dict(_entries(fine))
    rows = []
    for label, a in _entries(coarse):
        b = fine_d[label]
        if a is None or b is None:
            rel = 0.0 if a is None and b is None else math.inf
        elif b == 0.0:
            rel = 0.0 if a == 0.0 else math.inf
        else:
            rel = abs(a - b) / abs(b)
        rows.append({"label": label, "coarse": a, "fine": b, "rel_change": rel})
    return rows


def step_check(dt: float | None = None, quick: bool = False, workers: int | None = None) -> list[dict]:
    """Run the five runs at ``dt`` and ``dt / 2``; return :func:`compare_tables` rows."""
    scenario = quick_scenario(150.0) if quick else PAPER_SCENARIO
    dt = scenario.dt_s if dt is None else float(dt)
    tables = {}
    for step in (dt, dt / 2):
        t0 = time.perf_counter()
        print(f"five runs at dt = {step} s", flush=True)
        tables[step] = tables_from_runs(run_all(scenario, dt=step, workers=workers))
        print(f"  {time.perf_counter() - t0:.1f} s wall", flush=True)
    return compare_tables(tables[dt], tables[dt / 2])


def _fmt(v):
    return "not settled" if v is None else f"{v:.6g}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.step_check", description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, default=None, help="coarse RK4 step (s), default the scenario's")
    ap.add_argument("--quick", action="store_true", help="the first 150 s only")
    args = ap.parse_args(argv)
    rows = step_check(args.dt, args.quick)
    dt = args.dt or PAPER_SCENARIO.dt_s
    print(f"\n| entry | dt = {dt} s | dt = {dt / 2} s | relative change |")
    print("|---|---|---|---|")
    for r in rows:
        flag = "" if r["rel_change"] < TOLERANCE else "  <-- >= 5 %"
        print(f"| {r['label']} | {_fmt(r['coarse'])} | {_fmt(r['fine'])} | {100 * r['rel_change']:.3f} %{flag} |")
    worst = max(rows, key=lambda r: r["rel_change"])
    ok = worst["rel_change"] < TOLERANCE
    print(f"\nlargest relative change: {100 * worst['rel_change']:.3f} % ({worst['label']}): "
          f"{'below' if ok else 'NOT below'} {100 * TOLERANCE:.0f} %")  # fmt: skip
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
