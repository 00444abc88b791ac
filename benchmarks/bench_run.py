"""Benchmark: where ``amsv run`` spends its time, on every shipped scenario file.

Each scenario of ``amsv_blocks/data/scenarios`` is run with the ``amsv``
command in a new process (``--quiet``), ``--repeat`` times after one warm-up
run that fills the kernel cache, and the phases its ``manifest.json``
records are read back (``startup``: the interpreter and the command line's
own imports; ``imports``: python-control, numba, matplotlib, pyarrow and the
package; ``plan``: the route and the case's checks; ``plan files``:
``path.json``, ``path.png``, ``scenario.toml``; ``simulate``: the loop built
and run, the cached kernel loaded; ``metrics``; ``write``: the time series
and ``metrics.json``; ``figures``: ``track.png`` and ``timeseries.png``).
The process's own wall time is measured around it, so the interpreter's
exit is counted too (``exit``).

It prints, per scenario, the median over the repeats of each phase's wall
and CPU seconds and the simulation's share of the process's wall time (the
target: at least 75 %, i.e. at most 25 % outside the simulation). Before it
starts, the package's modules are byte-compiled (``compileall``), as a
regular install does: with ``PYTHONDONTWRITEBYTECODE`` set and no
``__pycache__``, every run would compile the package's sources again.

Run ``python -m benchmarks.bench_run [--repeat 3] [--scenario NAME ...]``;
it asserts nothing about time. On a machine other processes share, read the
CPU columns: wall times grow with the load, CPU times much less.
"""

from __future__ import annotations

import argparse
import compileall
import json
import os
import pathlib
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "amsv_blocks" / "data" / "scenarios"
PHASES = ("startup", "imports", "plan", "plan files", "simulate", "metrics", "write", "figures")


def _command() -> list[str]:
    exe = shutil.which("amsv", path=os.pathsep.join([str(pathlib.Path(sys.executable).parent),
                                                     os.environ.get("PATH", "")]))
    return [exe] if exe else [sys.executable, "-m", "amsv_blocks.app.cli"]


def run_once(scenario: pathlib.Path, out: pathlib.Path) -> dict:
    """One ``amsv run`` in a new process: its manifest's phases, and the process's wall and CPU time."""
    t0 = time.perf_counter()
    before = os.times()
    proc = subprocess.run(_command() + ["run", str(scenario), "--out", str(out), "--quiet"],
                          capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = os.times()
    if proc.returncode != 0:
        raise RuntimeError(f"amsv run {scenario.name} failed ({proc.returncode}): {proc.stderr.strip()}")
    phases = json.loads((out / "manifest.json").read_text())["phases"]
    cpu = (after.children_user - before.children_user) + (after.children_system - before.children_system)
    phases["exit"] = {"wall_s": max(wall - phases["total"]["wall_s"], 0.0),
                      "cpu_s": max(cpu - phases["total"]["cpu_s"], 0.0)}
    phases["process"] = {"wall_s": wall, "cpu_s": cpu}
    return phases


def _median(rows: list[dict], name: str, key: str) -> float:
    return statistics.median(r.get(name, {}).get(key, 0.0) for r in rows)


def main(argv=None) -> None:
    """Run the benchmark (``--help`` lists the options).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).
    """
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench_run", description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per scenario (default 3), after a warm-up")
    ap.add_argument("--scenario", action="append", dest="scenarios",
                    help="only this scenario (its file name without .toml; repeatable)")
    args = ap.parse_args(argv)
    for folder in ("amsv_blocks", "systems", "analysis", "app"):
        compileall.compile_dir(str(ROOT / folder), quiet=1)
    files = sorted(SCENARIOS.glob("*.toml"))
    if args.scenarios:
        files = [f for f in files if f.stem in args.scenarios]
        if not files:
            raise SystemExit(f"no scenario named {args.scenarios} in {SCENARIOS}")
    print(f"amsv run, median of {args.repeat} run(s) per scenario after a warm-up; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores at the start")
    head = f"{'scenario':<10} {'process wall (cpu) s':>21} {'simulate wall (cpu) s':>22} {'share wall (cpu)':>17}"
    lines, details = [head], []
    with tempfile.TemporaryDirectory(prefix="bench_run_") as tmp:
        for f in files:
            out = pathlib.Path(tmp) / f.stem
            run_once(f, out)  # warm-up: the kernel cache, the byte code
            rows = [run_once(f, out) for _ in range(args.repeat)]
            pw, pc = _median(rows, "process", "wall_s"), _median(rows, "process", "cpu_s")
            sw, sc = _median(rows, "simulate", "wall_s"), _median(rows, "simulate", "cpu_s")
            lines.append(f"{f.stem:<10} {pw:12.2f} ({pc:5.2f}) {sw:13.2f} ({sc:5.2f}) "
                         f"{sw / pw:9.1%} ({sc / pc:5.1%})")
            details.append(f.stem + ": " + ", ".join(
                f"{p} {_median(rows, p, 'wall_s'):.2f} ({_median(rows, p, 'cpu_s'):.2f})"
                for p in (*PHASES, "exit")))
            print(lines[-1], flush=True)
    print()
    print("\n".join(lines))
    print("\nphases, wall (cpu) s:")
    print("\n".join(details))


if __name__ == "__main__":
    main()
