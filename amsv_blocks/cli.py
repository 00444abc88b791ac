"""The ``amsv`` command line: run, plan and validate scenario files; the report; seed campaigns.

::

    amsv run FILE --out DIR [--animate] [--frames N | --stride K] [--format parquet|csv] [--seed S]
    amsv plan FILE --out DIR
    amsv validate FILE
    amsv report [--quick] --out DIR [--stage NAME ...]
    amsv campaign FILE --seeds 1 2 3 | 1-20 --out DIR [--scheduler ADDRESS]

``run`` plans the route (``plan_route``:
Algorithm 1, then around the obstacles), simulates the case
(``run_case``), and writes into ``DIR``:
``track.png`` (the track over the obstacles, the planned path, the ship's
outline), ``timeseries.png`` (errors and actuator use against the limits),
``timeseries.parquet`` (every signal by name; ``amsv_blocks.results``),
``metrics.json``, ``path.json``, ``scenario.toml`` (the case as validated,
every default written out) and, with ``--animate``, ``animation.gif``
(``.mp4`` with ``--mp4`` when ffmpeg is present).

A user's mistake (a bad file, key or value, an unknown option, an
unplannable route) ends with exit status 2 and one line on stderr naming
it; a run that diverges ends with status 1. Success is 0.
"""

from __future__ import annotations

import argparse
import functools
import importlib
import json
import math
import pathlib
import sys
import time
from collections.abc import Sequence

import numpy as np

__all__ = ["main", "build_parser", "parse_seeds", "path_summary", "campaign_run"]

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


def parse_seeds(items: Sequence[str]) -> list[int]:
    """Seeds from the command line: integers and inclusive ranges ``a-b``.

    Parameters
    ----------
    items : sequence of str
        E.g. ``["1", "2", "10-12"]``.

    Returns
    -------
    list of int
        The seeds, in order, without repeats.

    Raises
    ------
    ValueError
        A token that is neither a non-negative integer nor a range.
    """
    seeds: list[int] = []
    for item in items:
        for tok in str(item).replace(",", " ").split():
            lo, sep, hi = tok.partition("-")
            try:
                a = int(lo)
                b = int(hi) if sep else a
            except ValueError:
                raise ValueError(f"--seeds: {tok!r} is not a seed (an integer >= 0) or a range a-b") from None
            if a < 0 or b < a:
                raise ValueError(f"--seeds: {tok!r} must be an integer >= 0 or a range a-b with a <= b")
            seeds.extend(s for s in range(a, b + 1) if s not in seeds)
    if not seeds:
        raise ValueError("--seeds: give at least one seed")
    return seeds


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def path_summary(route, ds: float = 5.0) -> dict:
    """The JSON content of ``path.json``: the path sampled, its targets and the avoidance windows.

    Parameters
    ----------
    route : PlannedRoute
        From ``plan_route``.
    ds : float
        Sampling step (m).

    Returns
    -------
    dict
        ``length_m``, ``max_abs_kappa_1pm``, ``targets`` (x, y, heading deg),
        ``samples`` (s, x, y, heading deg, curvature), ``avoidance``.
    """
    path = route.path
    s, x, y, theta, kappa = path.sample(ds)
    targets = [{"s_m": j.s, "x_m": j.x, "y_m": j.y, "heading_deg": math.degrees(j.theta)}
               for j in path.joints if j.kind == "target"]
    windows = [{"s_start_m": float(r.s_start), "s_end_m": float(r.s_end_new),
                "replan_ms": float(r.timings_ms.get("replan", float("nan")))}
               for r in route.replans if hasattr(r, "s_start")]
    return {
        "length_m": float(path.length),
        "length_before_avoidance_m": float(route.global_path.length),
        "max_abs_kappa_1pm": float(path.max_abs_kappa()),
        "min_radius_m": float(1.0 / path.max_abs_kappa()) if path.max_abs_kappa() > 0 else None,
        "targets": targets,
        "d_safe_m": route.d_safe,
        "avoidance": windows,
        "samples": {"s_m": s.tolist(), "x_m": x.tolist(), "y_m": y.tolist(),
                    "heading_deg": np.degrees(theta).tolist(), "kappa_1pm": kappa.tolist()},
    }


def _title(sf) -> str:
    name = sf.name or pathlib.Path(sf.source).stem
    sc = sf.scenario
    cur = f", current {sc.current_speed:g} m/s" if sc.current_speed else ""
    return f"{name}: {sf.guidance} at {sc.u_cruise:g} m/s, Hs {sc.hs_m:g} m{cur}"


# ----------------------------------------------------------------------------------------------
# commands
# ----------------------------------------------------------------------------------------------


def _check_loop(sf, path) -> None:
    """Build the case's loop once: the blocks' validators check the gains (a ValueError naming the key)."""
    from amsv_blocks.systems.loops import build_loop

    try:
        build_loop(sf.guidance, path, sf.loop_params(), **sf.scenario.loop_options())
    except ValueError as exc:
        where = "[ship] model" if "vessel model" in str(exc) else "[guidance]"
        raise ValueError(f"{sf.source}: {where}: the loop cannot be built: {exc}") from None


def _cmd_validate(args) -> int:
    from amsv_blocks.scenario_file import load_scenario

    sf = load_scenario(args.file)
    path = sf.global_path()
    _check_loop(sf, path)
    obs = f", {len(sf.obstacles)} obstacle(s)" if sf.obstacles else ""
    print(f"{sf.source}: ok ({sf.guidance}, {len(sf.scenario.poses)} poses, path {path.length:.0f} m{obs})")
    return EXIT_OK


def _write_plan(sf, route, out: pathlib.Path) -> list[pathlib.Path]:
    import matplotlib.pyplot as plt

    from amsv_blocks.plotting import plot_obstacles

    out.mkdir(parents=True, exist_ok=True)
    files = [out / "path.json"]
    files[0].write_text(json.dumps(path_summary(route), indent=1) + "\n")
    fig, ax = plt.subplots(figsize=(10, 6.2), layout="constrained")
    plot_obstacles(ax, route.field, route.d_safe)
    if route.path is not route.global_path:
        _, gx, gy, _, _ = route.global_path.sample(2.0)
        ax.plot(gx, gy, color="0.5", lw=0.9, ls=":", label="route before avoidance")
    route.path.plot(ax=ax)
    ax.legend(loc="best", fontsize=8)
    ax.grid(True, lw=0.3, alpha=0.6)
    ax.set_title(f"{sf.name or pathlib.Path(sf.source).stem}: {route.path.length:.0f} m, "
                 f"smallest radius {1 / max(route.path.max_abs_kappa(), 1e-12):.0f} m")
    files.append(out / "path.png")
    fig.savefig(files[-1], dpi=120)
    plt.close(fig)
    return files


def _cmd_plan(args) -> int:
    from amsv_blocks.scenario_file import load_scenario, plan_route

    sf = load_scenario(args.file)
    route = plan_route(sf)
    files = _write_plan(sf, route, pathlib.Path(args.out))
    print(f"planned {route.path.length:.0f} m ({len(route.replans)} avoidance window(s)); wrote "
          + ", ".join(str(f) for f in files))
    return EXIT_OK


def _cmd_run(args) -> int:
    import matplotlib.pyplot as plt
    from tqdm.auto import tqdm

    from amsv_blocks import results
    from amsv_blocks.plotting import plot_time_series, plot_track
    from amsv_blocks.scenario_file import actuator_limits, dump_scenario, load_scenario, plan_route, run_case

    sf = load_scenario(args.file)
    _check_loop(sf, sf.global_path())  # refuse bad gains before planning around obstacles
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stages = ["plan", "simulate", "results", "figures"] + (["animation"] if args.animate else [])
    bar = tqdm(total=len(stages), desc="amsv run", unit="stage", disable=args.quiet)
    files = []

    bar.set_postfix_str("planning")
    route = plan_route(sf)
    files += _write_plan(sf, route, out)
    bar.update(1)

    bar.set_postfix_str(f"simulating {sf.guidance}")
    t0 = time.perf_counter()
    res = run_case(sf, route, seed=args.seed, progress=not args.quiet)
    wall = time.perf_counter() - t0
    bar.update(1)

    bar.set_postfix_str("metrics, results")
    limits = actuator_limits(sf)
    metrics = results.run_metrics(res, field=route.field, **limits)
    metrics["path_length_m"] = float(route.path.length)
    metrics["real_time_factor"] = float(res.t[-1] / wall) if wall > 0 else None
    files += results.write_run(res, out, metrics=metrics, fmt=args.format).values()
    files.append(dump_scenario(sf, out / "scenario.toml"))
    bar.update(1)

    bar.set_postfix_str("figures")
    waypoints = [p[:2] for p in sf.scenario.poses]
    fig = plot_track(res, route.path, route.field, global_path=route.global_path, d_safe=route.d_safe,
                     waypoints=waypoints, title=_title(sf))
    files.append(out / "track.png")
    fig.savefig(files[-1], dpi=130)
    plt.close(fig)
    fig = plot_time_series(res, title=_title(sf), **limits)
    files.append(out / "timeseries.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    bar.update(1)

    if args.animate:
        from amsv_blocks.animation import animate_run, save_animation

        bar.set_postfix_str("animation")
        frames = args.frames if (args.frames or args.stride) else 150
        anim = animate_run(res, route.path, route.field, d_safe=route.d_safe, frames=frames,
                           stride=args.stride, fps=args.fps, title=_title(sf))
        files.append(save_animation(anim, out / ("animation.mp4" if args.mp4 else "animation.gif"),
                                    progress=not args.quiet))
        bar.update(1)
    bar.close()

    settle = metrics.get("settling_time_s")
    clear = f", least clearance {metrics['min_clearance_m']:.1f} m" if "min_clearance_m" in metrics else ""
    print(f"{sf.source}: {res.t[-1]:.0f} s simulated ({metrics['real_time_factor']:.0f}x real time); "
          f"settling {'not settled' if settle is None else f'{settle:.1f} s'}, steady |y_e| max "
          f"{metrics['ye_max_m']:.2f} m / RMS {metrics['ye_rms_m']:.2f} m{clear}")
    print(f"wrote {len(files)} files to {out}/: " + ", ".join(sorted(p.name for p in map(pathlib.Path, files))))
    return EXIT_OK


def _cmd_report(args) -> int:
    module = None
    for name in ("amsv_blocks.analysis.studies.reproduce", "amsv_blocks.analysis.reproduce"):
        try:
            module = importlib.import_module(name)
            break
        except ModuleNotFoundError as exc:
            if exc.name not in (name, name.rsplit(".", 1)[0]):
                raise
    if module is None:
        raise ValueError("no report module found (amsv_blocks.analysis.studies.reproduce)")
    argv = ["--out", args.out] + (["--quick"] if args.quick else [])
    for stage in args.stages or ():
        argv += ["--stage", stage]
    module.main(argv)
    return EXIT_OK


@functools.lru_cache(maxsize=4)
def _case_and_route(file: str):
    """A scenario file and its planned route, once per process (a Dask worker plans it once)."""
    from amsv_blocks.scenario_file import load_scenario, plan_route

    sf = load_scenario(file)
    return sf, plan_route(sf)


def campaign_run(law: str, regime: str, seed: int, gains) -> dict:
    """One campaign row: the scenario file ``regime`` run with noise seed ``seed``.

    The run function of ``amsv_blocks.systems.campaign.run_campaign``
    for ``amsv campaign``: the task's *regime* label is the scenario file's
    path, its *law* the file's guidance law.

    Parameters
    ----------
    law : str
        The guidance law (must be the file's).
    regime : str
        Path of the scenario file.
    seed : int
        Noise seed.
    gains : Mapping
        Block-parameter overrides on top of the file's (may be empty).

    Returns
    -------
    dict
        The scalar metrics of ``amsv_blocks.results.run_metrics``
        (``None`` as NaN) and ``diverged = False``.

    Raises
    ------
    ValueError
        ``law`` is not the file's guidance law.
    """
    from amsv_blocks import results
    from amsv_blocks.scenario_file import actuator_limits, run_case

    sf, route = _case_and_route(regime)
    if law != sf.guidance:
        raise ValueError(f"campaign_run: {regime} runs {sf.guidance!r}, not {law!r}")
    res = run_case(sf, route, seed=int(seed), params=dict(gains or {}) or None)
    metrics = results.run_metrics(res, field=route.field, **actuator_limits(sf))
    row = {k: (math.nan if v is None else v) for k, v in metrics.items() if not isinstance(v, list)}
    row["diverged"] = False
    return row


def _cmd_campaign(args) -> int:
    import pandas as pd
    from tqdm.auto import tqdm

    from amsv_blocks import results
    from amsv_blocks.scenario_file import load_scenario
    from amsv_blocks.simulate import SimulationDiverged

    sf = load_scenario(args.file)
    seeds = parse_seeds(args.seeds)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    file = str(pathlib.Path(args.file).resolve())
    _case_and_route(file)  # plan (and refuse an unplannable route) before any worker starts
    try:
        campaign = importlib.import_module("amsv_blocks.systems.campaign")
    except ModuleNotFoundError:
        campaign = None
    if campaign is None and (args.scheduler or not args.in_process):
        if args.scheduler:
            raise ValueError("--scheduler needs amsv_blocks.systems.campaign (Dask), which this install lacks")
        args.in_process = True
    suffix = ".parquet" if args.format == "parquet" else ".csv"
    if not args.in_process:
        tasks = campaign.make_tasks([sf.guidance], [file], seeds)
        frame = campaign.run_campaign(campaign_run, tasks, out / f"campaign{suffix}", scheduler=args.scheduler,
                                      progress=not args.quiet)
        table = out / f"campaign{suffix}"
    else:
        rows = []
        for seed in tqdm(seeds, desc=f"campaign {pathlib.Path(file).stem}", unit="seed", disable=args.quiet):
            row = {"law": sf.guidance, "regime": file, "seed": seed}
            try:
                row.update(campaign_run(sf.guidance, file, seed, {}))
                row["diverged_reason"] = ""
            except SimulationDiverged as exc:
                row.update(diverged=True, diverged_reason=str(exc))
            rows.append(row)
        frame = pd.DataFrame(rows)
        table = results.write_table(frame, out / "campaign", fmt=args.format,
                                    metadata={"scenario": file, "seeds": seeds, "guidance": sf.guidance})
    cols = [c for c in ("seed", "diverged", "settling_time_s", "ye_max_m", "ye_rms_m", "tau_r_peak_Nm",
                        "min_clearance_m") if c in frame.columns]
    print(frame[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    print(f"wrote {table} ({len(frame)} runs, {int(frame['diverged'].sum())} diverged)")
    return EXIT_OK


# ----------------------------------------------------------------------------------------------
# the parser
# ----------------------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """The ``amsv`` argument parser (one sub-command per job).

    Returns
    -------
    argparse.ArgumentParser
        With the sub-commands ``run``, ``plan``, ``validate``, ``report``, ``campaign``.
    """
    ap = argparse.ArgumentParser(prog="amsv", description="Plan, avoid, simulate and report marine path "
                                 "following cases described by scenario files (TOML).")
    ap.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("run", help="plan, avoid, simulate; write metrics, figures, results",
                       description="Plan the route (around the obstacles), simulate the case and write "
                       "track.png, timeseries.png, timeseries.parquet, metrics.json, path.json, scenario.toml.")
    p.add_argument("file", help="scenario file (TOML)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--animate", action="store_true", help="also write animation.gif")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--frames", type=_positive_int, default=None,
                   help="animation frames, spread over the run (default 150)")
    g.add_argument("--stride", type=_positive_int, default=None, help="animate every STRIDE-th sample instead")
    p.add_argument("--fps", type=_positive_int, default=20, help="animation frames per second (default 20)")
    p.add_argument("--mp4", action="store_true", help="write animation.mp4 (needs ffmpeg; GIF otherwise)")
    p.add_argument("--seed", type=int, default=None, help="noise seed instead of the file's [sea] seed")
    p.add_argument("--format", choices=("parquet", "csv"), default="parquet", help="time-series table format")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("plan", help="plan the route (and around obstacles); write path.json and path.png",
                       description="Plan the route with its planner and around its obstacles.")
    p.add_argument("file", help="scenario file (TOML)")
    p.add_argument("--out", required=True, help="output folder")
    p.set_defaults(func=_cmd_plan)

    p = sub.add_parser("validate", help="check a scenario file without running it",
                       description="Check every table, key and value, plan the route and build the loop.")
    p.add_argument("file", help="scenario file (TOML)")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("report", help="the paper's reproduction (figures, tables, report.md)",
                       description="Run the whole reproduction report.")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quick", action="store_true", help="shortened runs (about a minute)")
    p.add_argument("--stage", action="append", dest="stages", help="only this stage (repeatable)")
    p.set_defaults(func=_cmd_report)

    p = sub.add_parser("campaign", help="Monte Carlo over noise seeds: one row of metrics per seed",
                       description="Run the file's case once per seed and write the tidy table campaign.parquet.")
    p.add_argument("file", help="scenario file (TOML)")
    p.add_argument("--seeds", nargs="+", required=True, help="seeds: integers and ranges a-b, e.g. 1 2 10-20")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--scheduler", default=None,
                   help="address of a running Dask scheduler (default: a local cluster of 2 worker processes)")
    p.add_argument("--in-process", action="store_true", help="run the seeds one after the other in this process")
    p.add_argument("--format", choices=("parquet", "csv"), default="parquet", help="table format")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=_cmd_campaign)
    return ap


def _version() -> str:
    from amsv_blocks import __version__

    return __version__


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``amsv`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 success, 1 a run that failed (diverged), 2 bad input.
    """
    args = build_parser().parse_args(argv)
    from amsv_blocks.simulate import SimulationDiverged

    try:
        return int(args.func(args) or EXIT_OK)
    except SimulationDiverged as exc:
        print(f"amsv {args.command}: the run diverged: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except (ValueError, FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        print(f"amsv {args.command}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"amsv {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
