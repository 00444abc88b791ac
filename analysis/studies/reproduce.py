"""Reproduce the paper in one command: figures, tables, avoidance, analysis.

``python -m amsv_blocks.analysis.studies.reproduce [--out DIR] [--quick]`` runs every stage
below in order, shows a progress bar, and writes into ``DIR`` (default
``results/``):

* each stage's figures and data files;
* ``report.md``: every section, the figures, the tables beside the paper's
  numbers, and the wall time of each stage;
* ``report.json``: every number the report shows, with the keys ``tables``,
  ``analysis``, ``avoidance``, ``timings`` (wall seconds and real-time factor
  per stage) and one key per other stage.

``--quick`` runs shortened versions of the long stages (the CI check).

A stage is a function ``make_<stage>(out_dir, quick) -> dict`` returning
``files`` (paths written), ``data`` (JSON-ready numbers) and ``markdown``
(its section of the report); ``timings`` (per-run wall time and real-time
factor) is optional.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import json
import os
import pathlib
import sys
import time

import numpy as np

from .report_io import jsonable

__all__ = ["STAGES", "LONG_STAGES", "DEFAULT_JOBS", "reproduce", "main"]

#: (report key, title, module, function) in the order they run.
STAGES = [
    ("waves", "Pierson-Moskowitz waves (Figure 3)", "amsv_blocks.analysis.studies.wave_figure", "make_wave_figure"),
    ("open_loop", "Open-loop vessel in waves", "amsv_blocks.analysis.studies.open_loop", "make_open_loop"),
    ("planning", "Multi-waypoint spiral path (Algorithm 1, Figures 1a and 4)", "amsv_blocks.analysis.studies.planning_figures", "make_planning_figures"),
    ("tables", "Path following: Tables 1-3 and Figures 5-9", "amsv_blocks.analysis.studies.tables", "make_tables"),
    ("monte_carlo", "Tables 1-2 across wave seeds", "amsv_blocks.analysis.studies.monte_carlo", "make_monte_carlo"),
    ("low_sideslip", "Tables 1-2 with the sideslip under 5 deg", "amsv_blocks.analysis.studies.low_sideslip", "make_low_sideslip"),
    ("navigation", "Sensor noise and the navigation filter", "amsv_blocks.analysis.studies.navigation", "make_navigation"),
    ("avoidance", "Obstacle avoidance (Figures 10 and 11)", "amsv_blocks.analysis.studies.avoidance", "make_avoidance"),
    ("analysis", "Linearisation, stability, Lyapunov and frequency checks", "amsv_blocks.analysis.studies.stability_report", "make_analysis"),
    ("fair_comparison", "Fair comparison of the guidance laws: one protocol, held-out seas, paper and feasible regimes", "amsv_blocks.analysis.studies.fair_comparison", "make_fair_comparison"),
    ("faults", "Faults and sensing: every law x ideal / GNSS / RTK position x each fault, held-out seas", "amsv_blocks.analysis.studies.faults", "make_faults"),
]


#: Stages run at once by default: one. Two workers on the shared 2-core machine (no idle core)
#: made the quick report slower, 181 s of wall time and 104 s of CPU against 152 s and 74 s (each
#: worker imports the libraries and loads the kernels it runs again); use ``--jobs 2`` where two
#: cores are idle.
DEFAULT_JOBS = 1

#: Stages that start first when stages run at once (``reproduce(jobs=...)``), longest first (CPU
#: seconds from an empty kernel cache: 437, 219, 86, 79; every other stage under 20).
LONG_STAGES = ("fair_comparison", "tables", "analysis", "navigation")


def _flatten(data, prefix=""):
    """``(key.path, value)`` pairs of the scalar numbers in a nested dict."""
    for k, v in data.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            yield from _flatten(v, key + ".")
        elif isinstance(v, (int, float, np.generic)) and not isinstance(v, bool):
            yield key, v


def _normalise(res):
    """A stage's result as ``files, data, markdown, timings``.

    Stages may return the full form, or their numbers with a ``files`` key:
    then the section lists the numbers and shows the figures.
    """
    res = dict(res)
    files = [str(f) for f in res.pop("files", [])]
    timings = res.pop("timings", {})
    markdown = res.pop("markdown", None)
    data = res.pop("data", res)
    if markdown is None:
        rows = [f"| {k} | {v:.6g} |" for k, v in _flatten(jsonable(data))]
        figs = [f"![{pathlib.Path(f).stem}]({pathlib.Path(f).name})" for f in files if f.endswith(".png")]
        markdown = "\n".join((["| quantity | value |", "|---|---|"] + rows if rows else []) + [""] + figs)
    return files, data, markdown, timings


def _cpu_s() -> float:
    """CPU seconds of this process (every thread) and of its finished child processes."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _kernels() -> int:
    """Compiled loop structures in the kernel cache (one generated module each)."""
    from amsv_blocks._compiled import cache_dir

    try:
        return sum(1 for _ in cache_dir().glob("amsv_kernel_*.py"))
    except OSError:
        return 0


def _run_stage(key: str, module: str, func: str, out_dir: str, quick: bool) -> dict:
    """Run one stage; its files, numbers (JSON-ready), section text and timings.

    Module-level so a worker process runs it; the numbers come back
    JSON-ready (``jsonable``), as ``report.json`` stores them.
    """
    t0, c0, k0 = time.perf_counter(), _cpu_s(), _kernels()
    fn = getattr(importlib.import_module(module), func)
    kwargs = {"quick": quick} if "quick" in inspect.signature(fn).parameters else {}
    files, data, markdown, timings = _normalise(fn(pathlib.Path(out_dir), **kwargs))
    wall = time.perf_counter() - t0
    return {"key": key, "files": files, "data": jsonable(data), "markdown": markdown,
            "timings": {"wall_s": wall, "cpu_s": _cpu_s() - c0, "kernels_compiled": _kernels() - k0,
                        **jsonable(timings)}}


def _stage_results(chosen, out, quick, jobs, bar):
    """Each chosen stage's ``_run_stage`` result by key: in this process, or on ``jobs`` worker processes.

    With workers the long stages (``LONG_STAGES``) start first, longest
    first, and the others follow in report order as workers come free; a
    stage's CPU time is then its worker's, and its count of compiled loop
    structures includes those its concurrent stages compiled.
    """
    done = {}
    if jobs <= 1 or len(chosen) <= 1:
        for key, _title, module, func in chosen:
            bar.set_postfix_str(key)
            done[key] = _run_stage(key, module, func, str(out), quick)
            bar.update(1)
        return done
    import concurrent.futures as cf
    import multiprocessing as mp

    rank = {k: i for i, k in enumerate(LONG_STAGES)}
    order = sorted(chosen, key=lambda s: rank.get(s[0], len(rank)))  # stable: the long ones first
    # a new interpreter per worker (no fork of this process's threads and compiled state)
    with cf.ProcessPoolExecutor(max_workers=min(jobs, len(chosen)), mp_context=mp.get_context("spawn")) as pool:
        futures = {pool.submit(_run_stage, key, module, func, str(out), quick): key
                   for key, _title, module, func in order}
        for fut in cf.as_completed(futures):
            key = futures[fut]
            done[key] = fut.result()
            bar.set_postfix_str(f"{key} done")
            bar.update(1)
    return done


def reproduce(out_dir="results", quick=False, stages=None, progress=True, jobs=1):
    """Run the stages and write ``report.md`` and ``report.json``.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Output folder, created if missing.
    quick : bool
        Shortened runs (for CI).
    stages : list of str, optional
        Report keys of the stages to run (default: all of ``STAGES``).
    progress : bool
        Show a progress bar on standard error.
    jobs : int
        Stages run at once, each in its own worker process (1: one after the
        other in this process). The stages are independent (each writes its
        own files), so the report is the same either way; only the stage
        times differ.

    Returns
    -------
    dict
        The content of ``report.json``; its ``files`` lists every file written.
    """
    from tqdm import tqdm

    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    chosen = [s for s in STAGES if stages is None or s[0] in stages]
    if stages is not None:
        unknown = sorted(set(stages) - {s[0] for s in STAGES})
        if unknown:
            raise ValueError(f"unknown stage(s) {unknown}; stages are {[s[0] for s in STAGES]}")
    report = {"quick": bool(quick), "jobs": int(jobs), "timings": {}, "files": []}
    sections = []
    bar = tqdm(total=len(chosen), desc="reproduce", unit="stage", disable=not progress, file=sys.stderr)
    t_all, c_all, k_all = time.perf_counter(), _cpu_s(), _kernels()
    done = _stage_results(chosen, out, quick, jobs, bar)
    bar.close()
    for key, title, _module, _func in chosen:  # the report's order, however the stages ran
        res = done[key]
        wall = res["timings"]["wall_s"]
        report[key] = res["data"]
        report["timings"][key] = res["timings"]
        report["files"].extend(res["files"])
        sections.append(f"## {title}\n\n{res['markdown'].strip()}\n\n*Stage wall time: {wall:.1f} s.*\n")
    report["timings"]["total_wall_s"] = time.perf_counter() - t_all
    report["timings"]["total_cpu_s"] = _cpu_s() - c_all
    report["timings"]["total_kernels_compiled"] = _kernels() - k_all

    lines = [
        "# amsv-blocks: reproduction of Han & Sun, Electronics 2025, 14(5), 896",
        "",
        f"Mode: {'quick (shortened runs)' if quick else 'full'}. "
        f"Total wall time: {report['timings']['total_wall_s']:.1f} s "
        f"({report['timings']['total_cpu_s']:.1f} s of CPU, {jobs} stage(s) at once, "
        f"{report['timings']['total_kernels_compiled']} loop structure(s) compiled).",
        "",
        "| stage | wall time (s) | CPU time (s) | loop structures compiled |",
        "|---|---|---|---|",
    ]
    lines += [f"| {k} | {v['wall_s']:.1f} | {v['cpu_s']:.1f} | {v['kernels_compiled']} |"
              for k, v in report["timings"].items() if isinstance(v, dict)]
    lines.append("")
    md_path, js_path = out / "report.md", out / "report.json"
    report["files"] += [str(md_path), str(js_path)]
    md_path.write_text("\n".join(lines) + "\n" + "\n".join(sections))
    js_path.write_text(json.dumps(jsonable(report), indent=2, allow_nan=True))
    return report


def main(argv=None):
    """Command line of the study (``--help`` lists the options).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).
    """
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.studies.reproduce", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", help="output folder (default: results/)")
    ap.add_argument("--quick", action="store_true", help="shortened runs, as in CI")
    ap.add_argument("--stage", action="append", dest="stages", help="run only this stage (repeatable)")
    ap.add_argument("--jobs", type=int, default=DEFAULT_JOBS,
                    help="stages run at once, each in a worker process (default %(default)s: one after the other in "
                    "this process)")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        ap.error(f"--jobs must be >= 1, got {args.jobs}")
    rep = reproduce(args.out, quick=args.quick, stages=args.stages, jobs=args.jobs)
    print(f"wrote {len(rep['files'])} files to {args.out}/ in {rep['timings']['total_wall_s']:.1f} s; see report.md")


if __name__ == "__main__":
    main()
