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

__all__ = ["STAGES", "reproduce", "main"]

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
]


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


def reproduce(out_dir="results", quick=False, stages=None, progress=True):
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

    Returns
    -------
    dict
        The content of ``report.json``; its ``files`` lists every file written.
    """
    from tqdm import tqdm

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    chosen = [s for s in STAGES if stages is None or s[0] in stages]
    if stages is not None:
        unknown = sorted(set(stages) - {s[0] for s in STAGES})
        if unknown:
            raise ValueError(f"unknown stage(s) {unknown}; stages are {[s[0] for s in STAGES]}")
    report = {"quick": bool(quick), "timings": {}, "files": []}
    sections = []
    bar = tqdm(chosen, desc="reproduce", unit="stage", disable=not progress, file=sys.stderr)
    t_all, c_all = time.perf_counter(), _cpu_s()
    for key, title, module, func in bar:
        bar.set_postfix_str(key)
        t0, c0, k0 = time.perf_counter(), _cpu_s(), _kernels()
        fn = getattr(importlib.import_module(module), func)
        kwargs = {"quick": quick} if "quick" in inspect.signature(fn).parameters else {}
        files, data, markdown, timings = _normalise(fn(out, **kwargs))
        wall = time.perf_counter() - t0
        report[key] = jsonable(data)
        report["timings"][key] = {"wall_s": wall, "cpu_s": _cpu_s() - c0, "kernels_compiled": _kernels() - k0,
                                  **jsonable(timings)}
        report["files"].extend(files)
        sections.append(f"## {title}\n\n{markdown.strip()}\n\n*Stage wall time: {wall:.1f} s.*\n")
    report["timings"]["total_wall_s"] = time.perf_counter() - t_all
    report["timings"]["total_cpu_s"] = _cpu_s() - c_all

    lines = [
        "# amsv-blocks: reproduction of Han & Sun, Electronics 2025, 14(5), 896",
        "",
        f"Mode: {'quick (shortened runs)' if quick else 'full'}. "
        f"Total wall time: {report['timings']['total_wall_s']:.1f} s.",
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
    args = ap.parse_args(argv)
    rep = reproduce(args.out, quick=args.quick, stages=args.stages)
    print(f"wrote {len(rep['files'])} files to {args.out}/ in {rep['timings']['total_wall_s']:.1f} s; see report.md")


if __name__ == "__main__":
    main()
