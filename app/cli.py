"""The ``amsv`` command line: run, plan and validate scenario files; the report; seed campaigns.

::

    amsv run FILE --out DIR [--animate] [--frames N | --stride K] [--format parquet|csv] [--seed S]
    amsv plan FILE --out DIR
    amsv validate FILE
    amsv report [--quick] --out DIR [--stage NAME ...] [--jobs N]
    amsv campaign FILE --seeds 1 2 3 | 1-20 --out DIR [--scheduler ADDRESS]
    amsv campaign --faults --out DIR [--seeds 2001-2004] [--quick]

``run`` plans the route (``plan_route``:
Algorithm 1, then around the obstacles), simulates the case
(``run_case``), and writes into ``DIR``:
``track.png`` (the track over the obstacles, the planned path, the ship's
outline), ``timeseries.png`` (errors and actuator use against the limits),
``timeseries.parquet`` (every signal by name; ``amsv_blocks.app.results``),
``metrics.json``, ``path.json``, ``scenario.toml`` (the case as validated,
every default written out) and, with ``--animate``, ``animation.gif``
(``.mp4`` with ``--mp4`` when ffmpeg is present).

The folder is written as one unit (``amsv_blocks.app.results.run_folder``):
a temporary folder beside ``DIR``, moved into place when complete, with a
``manifest.json`` (files and checksums, the scenario's content hash, the
package version, the status ``ok``, ``diverged`` or ``invalid`` and its
reason). An existing ``DIR`` that holds a run is replaced whole; one that
holds anything else is refused, and nothing in it is deleted.

Every command keeps one error contract (``EXIT_CODES``): 0 success; 1 a
run that diverged, lost the path or is invalid (its reason on one line of
stderr; ``campaign``: any seed that did, with the count); 2 bad input (a
bad file, key or value, an unknown option, a bad ``--out``, an unplannable
route), one line on stderr naming it; 130 interrupted (Ctrl-C, SIGTERM).
No traceback unless ``--debug``.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import functools
import importlib
import json
import math
import os
import pathlib
import signal
import sys
import threading
import time
import traceback
from collections.abc import Sequence

import numpy as np

__all__ = ["main", "entry", "build_parser", "parse_seeds", "path_summary", "campaign_run", "EXIT_CODES", "RunFailed"]

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130

#: The exit statuses of every command.
EXIT_CODES = {EXIT_OK: "success", EXIT_FAILED: "a run diverged, lost the path or is invalid (reason on stderr)",
              EXIT_USAGE: "bad input: the file, key, value or option is named", EXIT_INTERNAL: "internal error",
              EXIT_INTERRUPTED: "interrupted (Ctrl-C, SIGTERM)"}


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


class RunFailed(Exception):
    """A run that finished writing its folder but diverged or is invalid (exit status 1)."""


def _one_line(text) -> str:
    return " ".join(str(text).split())


class _Phases:
    """Wall and CPU time of a command's phases, for its manifest (``phases``) and ``--timings``.

    ``startup`` is what the process spent before the command began (the
    interpreter, the command line's own imports); each ``with phases("name")``
    block adds its wall time (``time.perf_counter``) and the process's CPU
    time (``time.process_time``, every thread) to ``name``.
    """

    def __init__(self):
        self.times: dict[str, dict[str, float]] = {}
        self._t0, self._c0 = time.perf_counter(), time.process_time()
        started = _process_age_s()
        if started is not None:
            self.times["startup"] = {"wall_s": started, "cpu_s": self._c0}

    @contextlib.contextmanager
    def __call__(self, name: str):
        w, c = time.perf_counter(), time.process_time()
        try:
            yield
        finally:
            row = self.times.setdefault(name, {"wall_s": 0.0, "cpu_s": 0.0})
            row["wall_s"] += time.perf_counter() - w
            row["cpu_s"] += time.process_time() - c

    def record(self) -> dict:
        """The phases and the whole command so far (``total``), in seconds."""
        total_wall = time.perf_counter() - self._t0 + self.times.get("startup", {}).get("wall_s", 0.0)
        rows = {k: dict(v) for k, v in self.times.items()}
        rows["total"] = {"wall_s": total_wall, "cpu_s": time.process_time()}
        return rows


def _process_age_s() -> float | None:
    """Wall seconds since this process started (Linux ``/proc``; ``None`` elsewhere)."""
    try:
        with open("/proc/self/stat") as f:
            start_ticks = float(f.read().rsplit(")", 1)[1].split()[19])
        with open("/proc/uptime") as f:
            uptime = float(f.read().split()[0])
        return max(uptime - start_ticks / os.sysconf("SC_CLK_TCK"), 0.0)
    except (OSError, ValueError, IndexError, AttributeError):
        return None


def _cmd_validate(args) -> int:
    from amsv_blocks.app.scenario_file import check_case, load_scenario

    sf = load_scenario(args.file)
    chk = check_case(sf)
    for warning in chk.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    obs = f", {len(sf.obstacles)} obstacle(s)" if sf.obstacles else ""
    print(f"{sf.source}: ok ({sf.guidance}, {len(sf.scenario.poses)} poses, path {chk.route.path.length:.0f} m{obs}; "
          f"{chk.t_final_s:.0f} s, steady window from {chk.steady_start_s:.0f} s; {chk.n_signals} signals x "
          f"{chk.n_samples:,} samples, about {chk.memory_bytes / 1e6:.0f} MB in memory)")
    return EXIT_OK


def _write_plan(sf, route, out: pathlib.Path) -> list[pathlib.Path]:
    import matplotlib.pyplot as plt

    from amsv_blocks.app.plotting import fixed_margins, plot_obstacles

    out.mkdir(parents=True, exist_ok=True)
    files = [out / "path.json"]
    files[0].write_text(json.dumps(path_summary(route), indent=1) + "\n")
    fig, ax = plt.subplots(figsize=(10, 6.2))
    fixed_margins(fig)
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
    from amsv_blocks.app import results
    from amsv_blocks.app.scenario_file import load_scenario, plan_route, scenario_hash

    sf = load_scenario(args.file)
    out = pathlib.Path(args.out)
    results.check_target(out)  # refuse a bad --out before planning
    route = plan_route(sf)
    with results.run_folder(out) as stage:
        files = _write_plan(sf, route, stage.path)
        stage.finish("ok", scenario_hash=scenario_hash(sf), extra={"command": "plan", "source": sf.source})
    print(f"planned {route.path.length:.0f} m ({len(route.replans)} avoidance window(s)); wrote "
          + ", ".join(str(out / f.name) for f in files))
    return EXIT_OK


def _cmd_run(args) -> int:
    phases = _Phases()
    with phases("imports"):
        import matplotlib.pyplot as plt
        from tqdm.auto import tqdm

        from amsv_blocks.app import results
        from amsv_blocks.app.plotting import plot_time_series, plot_track
        from amsv_blocks.app.scenario_file import (
            check_case,
            dump_scenario,
            load_scenario,
            run_case,
            scenario_hash,
        )
        from amsv_blocks.simulate import SimulationDiverged
        from amsv_blocks.systems.metrics import actuator_limits, run_metrics
        from amsv_blocks.app.case import route_end_time

    with phases("plan"):
        sf = load_scenario(args.file)
        if args.seed is not None:
            sf = dataclasses.replace(sf, scenario=dataclasses.replace(sf.scenario, seed=args.seed))
        out = pathlib.Path(args.out)
        results.check_target(out)  # refuse a bad --out before any work
        chk = check_case(sf)  # everything validate checks, before anything is written
        route = chk.route
        for warning in chk.warnings:
            print(f"warning: {warning}", file=sys.stderr)
        digest = scenario_hash(sf)
    stages = ["plan", "simulate", "results", "figures"] + (["animation"] if args.animate else [])
    bar = tqdm(total=len(stages), desc="amsv run", unit="stage", disable=args.quiet)
    info = {"command": "run", "source": sf.source, "seed": int(sf.scenario.seed), "guidance": sf.guidance,
            "warnings": list(chk.warnings)}

    def finish(status, reason=""):
        stage.finish(status, reason, scenario_hash=digest, extra={**info, "phases": phases.record()})

    with results.run_folder(out) as stage:
        folder = stage.path
        with phases("plan files"):
            files = _write_plan(sf, route, folder)
            files.append(dump_scenario(sf, folder / "scenario.toml"))
        bar.update(1)

        bar.set_postfix_str(f"simulating {sf.guidance}")
        t0 = time.perf_counter()
        try:
            with phases("simulate"):
                res = run_case(sf, route, progress=not args.quiet)
        except SimulationDiverged as exc:
            bar.close()
            reason = _one_line(f"{exc} {' '.join(getattr(exc, '__notes__', []))}")
            finish("diverged", reason)
            status, failure = "diverged", f"the run diverged: {reason}"
        else:
            status, failure = "ok", None
        if failure is None:
            wall = time.perf_counter() - t0
            bar.update(1)

            bar.set_postfix_str("metrics, results")
            with phases("metrics"):
                metrics = run_metrics(res, path=route.path, field=route.field, steady_start_s=chk.steady_start_s)
                metrics["path_length_m"] = float(route.path.length)
                metrics["real_time_factor"] = float(res.t[-1] / wall) if wall > 0 else None
                end = route_end_time(res, route.path)
            with phases("write"):
                files += results.write_run_files(res, folder, metrics, args.format).values()
            bar.update(1)

            bar.set_postfix_str("figures")
            with phases("figures"):
                waypoints = [p[:2] for p in sf.scenario.poses]
                fig = plot_track(res, route.path, route.field, global_path=route.global_path, d_safe=route.d_safe,
                                 waypoints=waypoints, title=_title(sf))
                files.append(folder / "track.png")
                fig.savefig(files[-1], dpi=130)
                plt.close(fig)
                tau_u_max, tau_r_max = actuator_limits(res.scenario)  # the limits the metrics measure against
                fig = plot_time_series(res, title=_title(sf), tau_u_max=tau_u_max, tau_r_max=tau_r_max)
                files.append(folder / "timeseries.png")
                fig.savefig(files[-1], dpi=110)
                plt.close(fig)
            bar.update(1)

            if args.animate:
                with phases("animation"):
                    from amsv_blocks.app.animation import animate_run, save_animation

                    bar.set_postfix_str("animation")
                    frames = args.frames if (args.frames or args.stride) else 150
                    anim = animate_run(res, route.path, route.field, d_safe=route.d_safe, frames=frames,
                                       stride=args.stride, fps=args.fps, title=_title(sf))
                    files.append(save_animation(anim, folder / ("animation.mp4" if args.mp4 else "animation.gif"),
                                                progress=not args.quiet))
                bar.update(1)
            bar.close()
            if end is not None:
                reason = (f"the ship reached the route's end at t = {end:.1f} s of {res.t[-1]:.0f} s (the path "
                          f"parameter stops there; x_e max {metrics['xe_max_m']:.0f} m): the metrics are not "
                          "those of path following; shorten [run] duration")
                finish("invalid", reason)
                status, failure = "invalid", f"the run is invalid: {reason}"
            else:
                finish("ok")
    names = sorted({pathlib.Path(f).name for f in files} | {results.MANIFEST_FILE})
    if failure is not None:
        print(f"wrote {len(names)} files to {out}/ (status {status}): " + ", ".join(names))
        raise RunFailed(failure)
    settle = metrics.get("settling_time_s")
    clear = f", least clearance {metrics['min_clearance_m']:.1f} m" if "min_clearance_m" in metrics else ""
    print(f"{sf.source}: {res.t[-1]:.0f} s simulated ({metrics['real_time_factor']:.0f}x real time); "
          f"settling {'not settled' if settle is None else f'{settle:.1f} s'}, steady |y_e| max "
          f"{metrics['ye_max_m']:.2f} m / RMS {metrics['ye_rms_m']:.2f} m{clear}")
    print(f"wrote {len(names)} files to {out}/: " + ", ".join(names))
    if args.timings:
        print(_phase_table(phases.record()))
    return EXIT_OK


def _phase_table(rows: dict) -> str:
    """The phases of a command as lines of text: wall and CPU seconds, and each phase's share of the wall time."""
    total = rows.get("total", {}).get("wall_s") or float("nan")
    lines = [f"{'phase':<12} {'wall s':>8} {'cpu s':>8} {'share':>6}"]
    for name, row in rows.items():
        lines.append(f"{name:<12} {row['wall_s']:8.2f} {row['cpu_s']:8.2f} {row['wall_s'] / total:6.1%}")
    return "\n".join(lines)


def _check_out_dir(out: pathlib.Path) -> None:
    """``--out`` must be a folder or a path a folder can be made at (a ValueError naming it)."""
    for parent in [out, *out.parents]:
        if parent.exists() and not parent.is_dir():
            where = "is a file" if parent == out else f"lies under a file ({parent})"
            raise ValueError(f"--out {out} {where}, not a folder")


def _cmd_report(args) -> int:
    _check_out_dir(pathlib.Path(args.out))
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
    if args.jobs is not None:
        argv += ["--jobs", str(args.jobs)]
    module.main(argv)
    return EXIT_OK


@functools.lru_cache(maxsize=4)
def _case_and_route(file: str, digest: str | None = None):
    """A scenario file and its planned route, once per process and content (a Dask worker plans it once).

    With ``digest`` the file's content hash (seed aside) must be it: a file
    edited under a running campaign is refused, not run.
    """
    from amsv_blocks.app.scenario_file import load_scenario, plan_route, scenario_hash

    sf = load_scenario(file)
    if digest is not None and scenario_hash(sf, ignore_seed=True) != digest:
        raise ValueError(f"{file} changed while the campaign ran (its content hash is not {digest[:12]}...)")
    return sf, plan_route(sf)


def campaign_run(law: str, regime: str, seed: int, gains, scenario_hash: str | None = None) -> dict:
    """One campaign row: the scenario file ``regime`` run with noise seed ``seed``.

    The run function of ``amsv_blocks.app.campaign.run_campaign``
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
    scenario_hash : str, optional
        The content hash the file must have (``scenario_hash(sf, ignore_seed=True)``):
        a file edited while the campaign runs is refused, not run.

    Returns
    -------
    dict
        The scalar metrics of ``amsv_blocks.systems.metrics.run_metrics``
        (``None`` as NaN), ``diverged = False`` and ``status`` (``ok``, or
        ``invalid`` with its ``diverged_reason`` when the ship reached the
        route's end).

    Raises
    ------
    ValueError
        ``law`` is not the file's guidance law, or the file's content changed.
    """
    from amsv_blocks.app.scenario_file import run_case
    from amsv_blocks.app.case import route_end_time
    from amsv_blocks.systems.metrics import run_metrics

    sf, route = _case_and_route(regime, scenario_hash)
    if law != sf.guidance:
        raise ValueError(f"campaign_run: {regime} runs {sf.guidance!r}, not {law!r}")
    res = run_case(sf, route, seed=int(seed), params=dict(gains or {}) or None)
    metrics = run_metrics(res, path=route.path, field=route.field)
    row = {k: (math.nan if v is None else v) for k, v in metrics.items() if not isinstance(v, list)}
    row["diverged"] = False
    end = route_end_time(res, route.path)
    if end is not None:
        row["status"] = "invalid"
        row["diverged_reason"] = f"the ship reached the route's end at t = {end:.1f} s"
    return row


def _cmd_faults_campaign(args) -> int:
    """``amsv campaign --faults``: every law x position sensing x fault on held-out seas (``docs/faults.md``)."""
    from amsv_blocks.analysis.studies import faults as study

    if args.file is not None:
        raise ValueError(f"campaign --faults runs the fault campaign's own cases; drop the file {args.file!r}")
    out = pathlib.Path(args.out)
    _check_out_dir(out)
    seeds = parse_seeds(args.seeds) if args.seeds else None
    res = study.make_faults(out, args.quick, seeds=seeds, progress=None if args.quiet else
                            (lambda line: print(line, file=sys.stderr, flush=True)))
    print(res["markdown"])
    print(f"wrote {out / 'faults.md'} ({', '.join(f'{k} {v:.0f} s' for k, v in res['timings'].items())})")
    return EXIT_OK


def _cmd_campaign(args) -> int:
    from amsv_blocks import __version__
    from amsv_blocks.app.scenario_file import check_case, load_scenario, scenario_hash, scenario_to_toml
    from amsv_blocks.app import campaign

    if args.faults:
        return _cmd_faults_campaign(args)
    if args.file is None:
        raise ValueError("campaign: give a scenario file (or --faults for the fault campaign)")
    if not args.seeds:
        raise ValueError("--seeds: give at least one seed")
    sf = load_scenario(args.file)
    seeds = parse_seeds(args.seeds)
    out = pathlib.Path(args.out)
    _check_out_dir(out)
    file = str(pathlib.Path(args.file).resolve())
    check_case(sf)  # plan (and refuse an unplannable or unrunnable case) before any worker starts
    digest = scenario_hash(sf, ignore_seed=True)
    _case_and_route(file, digest)
    tasks = campaign.make_tasks([sf.guidance], [file], seeds, scenario=digest, step=float(sf.scenario.dt_s),
                                version=__version__)
    out.mkdir(parents=True, exist_ok=True)
    table = out / f"campaign{'.parquet' if args.format == 'parquet' else '.csv'}"
    metadata = {"scenario_sha256": digest, "scenario_toml": scenario_to_toml(sf), "source": file, "seeds": seeds,
                "guidance": sf.guidance, "package_version": __version__}
    frame = campaign.run_campaign(functools.partial(campaign_run, scenario_hash=digest), tasks, table,
                                  scheduler=args.scheduler, in_process=args.in_process, keep_other_rows=False,
                                  metadata=metadata, progress=not args.quiet)
    cols = [c for c in ("seed", "status", "settling_time_s", "ye_max_m", "ye_rms_m", "tau_r_peak_Nm",
                        "min_clearance_m") if c in frame.columns]
    print(frame[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    reused, dropped = frame.attrs.get("reused", 0), frame.attrs.get("discarded", 0)
    if reused or dropped:
        stale = f"; {dropped} row(s) of another scenario, step or version dropped" if dropped else ""
        print(f"reused {reused} of {len(frame)} row(s) from {table}{stale}")
    status = frame["status"] if "status" in frame else frame["diverged"].map({True: "diverged", False: "ok"})
    n_div, n_inv = int((status == "diverged").sum()), int((status == "invalid").sum())
    summary = f"wrote {table} ({len(frame)} runs, {n_div} diverged" + (f", {n_inv} invalid)" if n_inv else ")")
    if n_div or n_inv:
        reasons = frame.loc[status != "ok", "diverged_reason"].astype(str)
        print(f"first failure (seed {int(frame.loc[status != 'ok', 'seed'].iloc[0])}): {_one_line(reasons.iloc[0])}",
              file=sys.stderr)
        print(summary)
        raise RunFailed(f"{n_div + n_inv} of {len(frame)} seed(s) failed ({n_div} diverged"
                        + (f", {n_inv} invalid)" if n_inv else ")"))
    print(summary)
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
    ap.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="show the traceback of an error")
    common.add_argument("--law-module", action="append", default=[], metavar="FILE_OR_MODULE",
                        help="a .py file or module that registers your guidance law(s) (register_law); repeatable. "
                             "Installed plug-ins (entry points 'amsv_blocks.guidance_laws') load without it")

    p = sub.add_parser("run", parents=[common], help="plan, avoid, simulate; write metrics, figures, results",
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
    p.add_argument("--timings", action="store_true",
                   help="print the wall and CPU time of each phase (always recorded in manifest.json)")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("plan", parents=[common], help="plan the route (and around obstacles); write path.json and path.png",
                       description="Plan the route with its planner and around its obstacles.")
    p.add_argument("file", help="scenario file (TOML)")
    p.add_argument("--out", required=True, help="output folder")
    p.set_defaults(func=_cmd_plan)

    p = sub.add_parser("validate", parents=[common], help="check a scenario file without running it",
                       description="Check every table, key and value, plan the route and build the loop.")
    p.add_argument("file", help="scenario file (TOML)")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("report", parents=[common], help="the paper's reproduction (figures, tables, report.md)",
                       description="Run the whole reproduction report.")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quick", action="store_true", help="shortened runs (about a minute)")
    p.add_argument("--stage", action="append", dest="stages", help="only this stage (repeatable)")
    p.add_argument("--jobs", type=_positive_int, default=None,
                   help="stages run at once, each in a worker process (default 1: one after the other)")
    p.set_defaults(func=_cmd_report)

    p = sub.add_parser("campaign", parents=[common], help="Monte Carlo over noise seeds: one row of metrics per seed",
                       description="Run the file's case once per seed and write the tidy table campaign.parquet.")
    p.add_argument("file", nargs="?", default=None, help="scenario file (TOML); none with --faults")
    p.add_argument("--seeds", nargs="+", default=None,
                   help="seeds: integers and ranges a-b, e.g. 1 2 10-20 (with --faults: held-out seas, "
                   "default 2001-2002)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--faults", action="store_true", help="the fault and sensing campaign instead of a file's case: "
                   "every law x ideal / GNSS / RTK position x each fault (docs/faults.md)")
    p.add_argument("--quick", action="store_true", help="with --faults: one sea, short tracking runs")
    p.add_argument("--scheduler", default=None,
                   help="address of a running Dask scheduler (default: a local cluster of 2 worker processes)")
    p.add_argument("--in-process", action="store_true", help="run the seeds one after the other in this process "
                   "instead of on a Dask cluster (the same table)")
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
        Exit status (``EXIT_CODES``): 0 success, 1 a run that diverged,
        lost the path or is invalid (its reason on one line of stderr), 2 bad
        input (the file, key or option named), 130 interrupted (Ctrl-C or
        SIGTERM); 3 an internal error (a bug: ``--debug`` shows its traceback).
    """
    args = build_parser().parse_args(argv)
    debug = bool(getattr(args, "debug", False))
    cmd = f"amsv {args.command}"
    previous = _terminate_as_interrupt()
    try:
        for spec in getattr(args, "law_module", []):
            _load_law_module(spec)
        return int(args.func(args) or EXIT_OK)
    except KeyboardInterrupt:
        _report(cmd, "interrupted", debug)
        return EXIT_INTERRUPTED
    except RunFailed as exc:
        _report(cmd, str(exc), debug)
        return EXIT_FAILED
    except MemoryError:
        _report(cmd, "error: out of memory: shorten [run] duration or enlarge [run] dt", debug)
        return EXIT_USAGE
    except (ValueError, OSError) as exc:  # ScenarioFileError, RunFolderError, a bad --out, a missing file, ...
        from amsv_blocks.app.results import RunFolderError

        text = str(exc) if not isinstance(exc, OSError) or not exc.filename else \
            f"{exc.filename}: {exc.strerror or exc}"
        if isinstance(exc, RunFolderError) and not text.startswith("--out"):
            text = f"--out {text}"
        _report(cmd, f"error: {text}", debug)
        return EXIT_USAGE
    except Exception as exc:  # a bug: one line, the traceback with --debug
        if _diverged(exc):
            _report(cmd, f"the run diverged: {exc}", debug)
            return EXIT_FAILED
        _report(cmd, f"internal error: {type(exc).__name__}: {exc} (amsv --debug {args.command} ... shows the "
                "traceback)", debug)
        return EXIT_INTERNAL
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _load_law_module(spec: str) -> None:
    """``--law-module``: register a user's laws; any failure of their code is bad input naming the module."""
    from amsv_blocks.guidance import load_law_module

    try:
        load_law_module(spec)
    except ValueError as exc:
        raise ValueError(f"--law-module {spec}: {exc}") from exc
    except Exception as exc:  # the user's code: its own error, named
        raise ValueError(f"--law-module {spec}: importing it raised {type(exc).__name__}: {exc}") from exc


#: The commands whose process ends without the interpreter's teardown (``entry``).
FAST_EXIT_COMMANDS = ("run", "plan", "validate")


def entry() -> None:
    """The ``amsv`` console script: ``main`` and its exit status.

    After ``run``, ``plan`` or ``validate`` has written and flushed
    everything, the process leaves with ``os._exit`` when no other thread or
    child process is left: the interpreter's teardown (unloading the
    python-control, scipy, matplotlib and numba modules, freeing the run's
    arrays) took about 1.1 s of CPU after an ``amsv run`` of the paper's
    scenario, 15 % of the command's CPU time, and does nothing a finished
    command needs. Other commands (``report``, ``campaign``: pools, clusters)
    and a process with threads or children still running exit as usual.
    """
    argv = sys.argv[1:]
    code = main(argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    if command in FAST_EXIT_COMMANDS and _nothing_running():
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(code)
    sys.exit(code)


def _nothing_running() -> bool:
    """No thread but the main one and daemons, and no child process, is alive."""
    others = [t for t in threading.enumerate() if t is not threading.main_thread() and not t.daemon]
    mp = sys.modules.get("multiprocessing")
    return not others and not (mp is not None and mp.active_children())


def _diverged(exc: BaseException) -> bool:
    """Whether ``exc`` is a ``SimulationDiverged`` (the simulator is not imported for a command that never ran it)."""
    sim = sys.modules.get("amsv_blocks.simulate")
    return sim is not None and isinstance(exc, sim.SimulationDiverged)


def _report(cmd: str, text: str, debug: bool) -> None:
    if debug:
        traceback.print_exc()
    print(f"{cmd}: {_one_line(text)}", file=sys.stderr)


def _terminate_as_interrupt():
    """SIGTERM ends a command as Ctrl-C does (its temporary files cleaned up, exit 130)."""
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        raise KeyboardInterrupt

    try:
        return signal.signal(signal.SIGTERM, handler)
    except (ValueError, OSError):
        return None


if __name__ == "__main__":
    entry()
