"""Faults and sensing: every law x position sensing level x fault, on held-out seas (beyond the paper).

``amsv campaign --faults --out results/faults [--seeds 2001-2004] [--quick]``, or
``python -m amsv_blocks.analysis.studies.faults --out results/faults [--quick] [--seeds 2001 2002]``;
the report's stage ``faults``.

The fair comparison's feasible regime (``analysis.studies.fair_protocol``:
2.25 m/s, 300 m turns after a 1.5 km straight lead-in, the supply vessel's
thrusters, H1/3 = 3.8 m), each realisable law with its stored tuned gains
(``amsv_blocks/data/fair_gains.json``, read as it is when the study runs),
the heading through the navigation filter (compass and rate gyro), and the
position

* ``ideal``: the true position;
* ``gnss``: the standard receiver of ``amsv_blocks.gnss`` (1.5 m white +
  1.0 m wander, 1 Hz, 0.2 s) through the position filter;
* ``rtk``: the RTK receiver (2 cm, 10 Hz, 0.1 s) through the filter.

Fault runs last ``T_FINAL`` s from ``Y0_M`` off the path at its start. The
faults (``FAULTS``, ``amsv_blocks.faults``) start on the straight at
``T_STRAIGHT`` s or, for the thrusters, where the first 300 m turn begins.
The GNSS faults are not run with the ideal position. Per run
(``amsv_blocks.faults.fault_metrics``): survived or lost (``|y_e|`` past
``LOST_M`` after the fault starts, or the 300 m guard), the largest
``|y_e|`` during and after the window, the recovery time to the steady band
(the same law, level and sea without the fault: 1.25 times its largest
``|y_e|`` after ``T_STRAIGHT``, at least 1 m) and the yaw moment's mean
rate (thruster wear, a fraction of 7.8e6 N m per second).

The tracking table is the fair comparison's (``fair_scoring.tracking_row``
on its tracking runs: 0.5 m off, the whole path after the 300 s warm-up)
with each position level, the heading through the navigation filter in all
three (the fair comparison's own table reads the true heading); mean and
95 % interval over the seas (``analysis.stats.summarize``).

Every run of one law and one level is one loop (the blocks of every fault
of the level, idle where a case has no fault) run in
``amsv_blocks.simulate.simulate_batch``: eight loop structures (four laws,
with and without the receiver).

Writes ``faults.csv``, ``tracking.csv``, ``faults.md``, ``faults.json``, a
figure per fault ``faults_<fault>.png`` and ``faults_tracking.png``.
``make_faults`` returns ``{"files", "data", "markdown", "timings"}`` (the
stage contract of ``analysis.studies.reproduce``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import pathlib
import time
from collections.abc import Sequence

import numpy as np

from amsv_blocks.actuator import SUPPLY_TAU_R_MAX
from amsv_blocks.analysis import stats
from amsv_blocks.faults import fault_metrics, make_fault
from . import fair_protocol as fp

__all__ = ["LAWS", "LEVELS", "FAULTS", "T_FINAL", "T_STRAIGHT", "LOST_M", "Y0_M", "SEEDS", "QUICK_SEEDS",
           "QUICK_TRACK_T_S", "fault_schedule", "law_gains", "turn_entry_time", "case_scenario", "run_batch",
           "run_case", "run_cases", "tracking_rows", "observer_sweep", "summarise", "make_faults", "main"]

#: The realisable laws of the fair comparison (every law but the oracle).
LAWS = tuple(law for law in fp.LAWS if law != fp.ORACLE)
#: Position sensing levels (``Scenario.position``).
LEVELS = ("ideal", "gnss", "rtk")
#: Each fault run's length (s): the straight, the first turn and 300 s after the longest window.
T_FINAL = 1300.0
#: Start of the faults on the straight (s), and of the fault runs' scored window.
T_STRAIGHT = 400.0
#: The path is lost where |y_e| passes this after a fault starts (m).
LOST_M = 25.0
#: The fault runs' start: this far off the path at its start (m; the fair comparison's tracking start).
Y0_M = fp.TRACK_Y0_M
#: Held-out seas of the campaign: the fair comparison's first ones (the stage's budget, ``docs/faults.md``).
SEEDS = fp.HELDOUT_SEEDS[:2]
#: The quick report's sea.
QUICK_SEEDS = fp.HELDOUT_SEEDS[:1]
#: The quick report's tracking runs (s).
QUICK_TRACK_T_S = 900.0
#: Signals a batch keeps.
KEEP = ("y_e", "tau_r", "tau_u", "psi", "gamma_p", "kappa_p", "u", "r")

#: Fault name -> (kind, on the turn?, duration s, magnitudes).
FAULTS = {
    "gnss_outage": ("gnss_outage", False, 30.0, {}),
    "gnss_jump": ("gnss_jump", False, 5.0, {"jump_m": 10.0, "jump_dir_deg": 90.0}),
    "compass_freeze": ("compass_freeze", False, 30.0, {}),
    "gyro_bias_step": ("gyro_bias_step", False, 300.0, {"bias_degps": 0.5}),
    "thruster_lost": ("thruster_lost", True, 300.0, {"arm_m": 30.0}),
    "thruster_stuck": ("thruster_stuck", True, 60.0, {"arm_m": 30.0}),
    "current_step": ("current_step", False, 300.0, {"speed_mps": 0.5, "dir_deg": 90.0}),
}


def law_gains(entry: dict, law: str) -> dict:
    """A law's block gains from its entry in the gains file: ``gains``, or its point ``z`` of the gain space.

    Parameters
    ----------
    entry : dict
        ``load_gains()["regimes"]["feasible"][law]``.
    law : str
        The law.

    Returns
    -------
    dict
        Block-parameter overrides.
    """
    if "gains" in entry and entry["gains"]:
        return {k: float(v) for k, v in entry["gains"].items()}
    return fp.block_gains(law, "feasible", entry["z"])


def turn_entry_time(path=None, speed: float | None = None) -> float:
    """When the ship reaches the first curved segment at the cruise speed (s, whole seconds).

    Parameters
    ----------
    path : ReferencePath, optional
        Default the feasible regime's.
    speed : float, optional
        Default the regime's cruise speed.

    Returns
    -------
    float
    """
    path = fp.regime_path("feasible") if path is None else path
    speed = fp.regime_scenario("feasible").u_cruise if speed is None else speed
    s = np.linspace(0.0, path.length, 20001)
    kappa = np.asarray(path.evaluate(s)[3])
    return float(round(s[np.flatnonzero(np.abs(kappa) > 1e-5)[0]] / speed))


def fault_schedule(name: str):
    """The ``Fault`` of a study fault (``"none"``: ``None``).

    Parameters
    ----------
    name : str
        A key of ``FAULTS`` or ``"none"``.

    Returns
    -------
    Fault or None
    """
    if name == "none":
        return None
    if name not in FAULTS:
        raise ValueError(f"fault must be 'none' or one of {sorted(FAULTS)}, got {name!r}")
    kind, on_turn, duration, values = FAULTS[name]
    return make_fault(kind, turn_entry_time() if on_turn else T_STRAIGHT, duration, **values)


def _level_faults(level: str) -> tuple:
    """The study faults a level runs (no GNSS fault without a receiver)."""
    return tuple(f for f in FAULTS if level != "ideal" or not FAULTS[f][0].startswith("gnss"))


def case_scenario(level: str, fault: str = "none", kind: str = "fault"):
    """The scenario of one run: the feasible regime, the sensing level, the fault.

    Parameters
    ----------
    level : {"ideal", "gnss", "rtk"}
        Position sensing.
    fault : str
        A key of ``FAULTS`` or ``"none"``.
    kind : {"fault", "tracking"}
        A fault run (``T_FINAL`` s from ``Y0_M`` off the path's start) or the
        fair comparison's tracking run (``fair_protocol.run_scenario_of``).

    Returns
    -------
    Scenario
        With ``navigation = True``.

    Raises
    ------
    ValueError
        An unknown level, fault or kind.
    """
    if level not in LEVELS:
        raise ValueError(f"level must be one of {LEVELS}, got {level!r}")
    f = fault_schedule(fault)
    if kind == "fault":
        sc = dataclasses.replace(fp.regime_scenario("feasible"), s0_m=0.0, y_e0_m=Y0_M, t_final_s=T_FINAL)
    elif kind == "tracking":
        sc = fp.run_scenario_of("feasible", "tracking")
    else:
        raise ValueError(f"kind must be 'fault' or 'tracking', got {kind!r}")
    return dataclasses.replace(sc, navigation=True, position=level, faults=(f,) if f else ())


def _structure(level: str, kind: str):
    """The scenario whose loop carries the blocks of every fault the level runs."""
    from amsv_blocks.faults import needs

    sc = case_scenario(level, "none", kind)
    chosen, covered = [], set()
    for name in _level_faults(level):  # one fault of each loop part (a run holds one thruster fault)
        f = fault_schedule(name)
        if not needs([f]) <= covered:
            chosen.append(f)
            covered |= needs([f])
    return dataclasses.replace(sc, faults=tuple(chosen))


def run_batch(law: str, level: str, cases: Sequence, gains: dict, *, kind: str = "fault",
              t_final: float | None = None, threads: int | None = None, limit_observer: bool = True,
              governor: bool = True) -> list:
    """Run cases of one law and level in one loop; each case's signals or its divergence.

    Parameters
    ----------
    law : str
        A law of ``LAWS``.
    level : str
        A level of ``LEVELS``.
    cases : sequence of (fault, seed)
        The fault (a key of ``FAULTS`` the level runs, or ``"none"``) and the sea.
    gains : dict
        The law's tuned gains (block-parameter overrides).
    kind : {"fault", "tracking"}
        The run (``case_scenario``).
    t_final : float, optional
        Shorter runs (s); default the kind's length.
    threads : int, optional
        ``simulate_batch``'s threads (default the machine's cores).
    limit_observer : bool
        Slow the ESO to the receiver's error as ``run_scenario`` does
        (``systems.start.sensed_observer_gains``); ``False``: the gains as given.
    governor : bool
        With the speed governor (``Scenario.speed_governor``, on by default,
        ``amsv_blocks.speed_governor``): on a thruster fault the surge
        reference slows to ``systems.start.governed_speed``. False: the
        cruise speed through the fault.

    Returns
    -------
    list of dict or SimulationDiverged
        Per case ``t`` and the ``KEEP`` signals (``beta_hat`` too where the
        law has it), or the divergence, with a note naming the case.
    """
    from amsv_blocks.simulate import simulate_batch
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.spec import time_grid
    from amsv_blocks.systems.start import (initial_state, input_signals, sensed_observer_gains, sensing_params,
                                         sensor_inputs)

    path = fp.regime_path("feasible")
    for fault, _seed in cases:
        if fault != "none" and fault not in _level_faults(level):
            raise ValueError(f"run_batch: level {level!r} does not run fault {fault!r}")
    struct = dataclasses.replace(_structure(level, kind), speed_governor=bool(governor))
    # The receiver's, the filter's and the gyro's keys shape the drawn errors too: into the scenario.
    drawn = {k: v for k, v in gains.items() if k.startswith(("gnss_", "pf_", "gyro_"))}
    if drawn:
        struct = struct.with_params(**drawn)
    sensing = struct.sensing_options()
    base = {**struct.block_params(law), **sensing_params(struct)}
    loop = build_loop(law, path, {**base, **gains}, **struct.loop_options())
    limited = sensed_observer_gains(loop) if limit_observer else {}
    if limited:  # the ESO slowed to the receiver's error (as the runner does)
        gains = {**gains, **limited}
        loop = build_loop(law, path, {**base, **gains}, **struct.loop_options())
    keep = list(KEEP) + [k for k in ("beta_hat", "beta", "y_e_nav", "pos_std") if k in loop.output_labels]
    step = struct.dt_s
    T = time_grid(struct.t_final() if t_final is None else float(t_final), step)
    out = []
    for lo in range(0, len(cases), _chunk()):
        chunk = list(cases[lo:lo + _chunk()])
        U, params = [], []
        for fault, seed in chunk:
            f = fault_schedule(fault)
            sc = dataclasses.replace(struct, faults=(f,) if f else ())
            p = {**base, **sensing_params(sc), **gains}
            nav = {k: v for k, v in p.items() if k.startswith("nav_")}
            u = input_signals(dataclasses.replace(sc, faults=()), T, int(seed), nav or None)
            u.update(sensor_inputs(sc, T, int(seed), sensing))
            U.append({k: v for k, v in u.items() if k in loop.input_labels})
            params.append(p)
        X0 = initial_state(loop, path, s0=struct.s0_m, y_e0=struct.y_e0_m, u0=struct.u_cruise,
                           v0=struct.initial_sway())
        res = simulate_batch(loop, T, U=U, X0=X0, params=params, dt=step, divergence={"y_e": struct.ye_guard_m},
                             threads=threads, keep=keep)
        for i, (fault, seed) in enumerate(chunk):
            if res.errors[i] is not None:
                err = res.errors[i]
                err.add_note(f"law {law!r}, position {level!r}, fault {fault!r}, seed {seed}")
                out.append(err)
            else:
                sig = {"t": res.time}
                sig.update({k: np.asarray(res.outputs[k][i]) for k in keep})
                out.append(sig)
    return out


def _chunk() -> int:
    """Cases per ``simulate_batch`` call (the fair comparison's ``CHUNK``: memory)."""
    from .fair_scoring import CHUNK

    return CHUNK


def run_case(law: str, level: str, fault: str, seed: int, gains: dict, t_final: float = T_FINAL) -> dict:
    """One fault run: ``{"t", "y_e", "tau_r", ...}`` arrays, or ``{"diverged": message, "t_div": time}``.

    Parameters
    ----------
    law : str
        A law of ``LAWS``.
    level : str
        A level of ``LEVELS``.
    fault : str
        A key of ``FAULTS`` or ``"none"``.
    seed : int
        The sea.
    gains : dict
        The law's tuned gains.
    t_final : float
        Length (s).

    Returns
    -------
    dict
    """
    (sig,) = run_batch(law, level, [(fault, seed)], gains, t_final=t_final, threads=1)
    if isinstance(sig, Exception):
        return {"diverged": str(sig), "t_div": getattr(sig, "time", math.nan)}
    return sig


def _row(law, level, fault, seed, run, base):
    row = {"law": law, "level": level, "fault": fault, "seed": int(seed)}
    if isinstance(run, Exception) or "diverged" in run:
        row.update(survived=False, ye_max_during_m=math.nan, ye_max_after_m=math.nan, recovery_s=math.nan,
                   diverged=True)
        return row
    t, ye = run["t"], run["y_e"]
    keep = t >= T_STRAIGHT
    row["ye_rms_m"] = float(np.sqrt(np.mean(ye[keep] ** 2)))
    row["ye_max_m"] = float(np.max(np.abs(ye[keep])))
    row["diverged"] = False
    f = fault_schedule(fault)
    if f is None:
        return row
    if base is None or isinstance(base, Exception) or "diverged" in base:
        band = LOST_M
    else:
        band = max(1.0, 1.25 * float(np.max(np.abs(base["y_e"][base["t"] >= T_STRAIGHT]))))
    row["band_m"] = band
    row.update(fault_metrics(t, ye, f, band_m=band, lost_m=LOST_M, tau_r=run["tau_r"], tau_r_max=SUPPLY_TAU_R_MAX))
    return row


def _gains_all(gains_path=None) -> dict:
    g = fp.load_gains(gains_path) if gains_path else fp.load_gains()
    return g["regimes"]["feasible"]


def run_cases(laws: Sequence[str] = LAWS, levels: Sequence[str] = LEVELS, faults: Sequence[str] = tuple(FAULTS),
              seeds: Sequence[int] = SEEDS, gains_path=None, t_final: float = T_FINAL, threads: int | None = None,
              progress=None, governor: bool = True):
    """Every law x level x (no fault, each fault) x seed; one metrics row per run.

    Parameters
    ----------
    laws, levels, faults, seeds : sequence
        The grid (GNSS faults are skipped at the ideal level).
    gains_path : path, optional
        The gains file (default the fair comparison's).
    t_final : float
        Length of each run (s).
    threads : int, optional
        ``simulate_batch``'s threads.
    progress : callable, optional
        Called with a line per batch.
    governor : bool
        With the speed governor (``run_batch``).

    Returns
    -------
    list of dict
    """
    gains_all = _gains_all(gains_path)
    rows = []
    for law in laws:
        gains = law_gains(gains_all[law], law)
        for level in levels:
            t0 = time.perf_counter()
            names = ["none"] + [f for f in faults if f in _level_faults(level)]
            cases = [(f, s) for s in seeds for f in names]
            runs = dict(zip(cases, run_batch(law, level, cases, gains, t_final=t_final, threads=threads,
                                             governor=governor)))
            for (fault, seed), run in runs.items():
                rows.append(_row(law, level, fault, seed, run, runs[("none", seed)]))
            if progress:
                lost = sum(1 for r in rows[-len(cases):] if r["fault"] != "none" and not r["survived"])
                progress(f"{law:10s} {level:5s} {len(cases)} runs, {lost} lost ({time.perf_counter() - t0:.1f} s)")
    return rows


def tracking_rows(laws: Sequence[str] = LAWS, levels: Sequence[str] = LEVELS, seeds: Sequence[int] = SEEDS,
                  gains_path=None, t_final: float | None = None, threads: int | None = None, progress=None):
    """The fair comparison's tracking runs with each position sensing level; one ``tracking_row`` per run.

    Parameters
    ----------
    laws, levels, seeds : sequence
        The grid; every level with the heading through the navigation
        filter, ``gnss`` / ``rtk`` with the receiver and the position filter
        (the loops of the fault runs, idle fault blocks).
    gains_path : path, optional
        The gains file.
    t_final : float, optional
        Shorter runs (s); default the fair comparison's.
    threads : int, optional
        ``simulate_batch``'s threads.
    progress : callable, optional
        Called with a line per batch.

    Returns
    -------
    list of dict
        ``fair_scoring.tracking_row`` with ``law``, ``level``, ``seed``.
    """
    from . import fair_scoring as fs

    gains_all = _gains_all(gains_path)
    rows = []
    for law in laws:
        gains = law_gains(gains_all[law], law)
        for level in levels:
            t0 = time.perf_counter()
            sigs = run_batch(law, level, [("none", s) for s in seeds], gains, kind="tracking", t_final=t_final,
                             threads=threads)
            for seed, sig in zip(seeds, sigs):
                rows.append({"law": law, "level": level, "seed": int(seed), **fs.tracking_row(sig)})
            if progress:
                progress(f"{law:10s} {level:5s} tracking {len(seeds)} runs ({time.perf_counter() - t0:.1f} s)")
    return rows


def observer_sweep(law: str, level: str, factors: Sequence[float], seeds: Sequence[int] = SEEDS,
                   threads: int | None = None) -> list:
    """The ESO law's fault-free runs with its observer slowed by each factor ``k`` (``lambda1 / k``, ``lambda2 / k^2``).

    The rule of ``amsv_blocks.eso.noise_limited_gains`` off: the factors
    as given. Per factor and sea: ``y_e`` RMS and max after ``T_STRAIGHT``
    (m), the sideslip estimate's RMS error (deg), the position estimate's
    cross-track RMS error (m), or the time the run was lost.

    Parameters
    ----------
    law : {"ft-eso-los", "eso-los"}
        A law with the ESO.
    level : str
        A level of ``LEVELS``.
    factors : sequence of float
        The slowing factors ``k >= 1``.
    seeds : sequence of int
        The seas.
    threads : int, optional
        ``simulate_batch``'s threads.

    Returns
    -------
    list of dict
        ``k``, ``lambda1``, ``lambda2``, ``seed`` and the figures above.
    """
    gains = law_gains(_gains_all()[law], law)
    l1, l2 = gains.get("lambda1", 20.0), gains["lambda2"]
    rows = []
    for k in factors:
        g = {**gains, "lambda1": l1 / float(k), "lambda2": l2 / float(k) ** 2}
        sigs = run_batch(law, level, [("none", s) for s in seeds], g, threads=threads, limit_observer=False)
        for seed, sig in zip(seeds, sigs):
            row = {"k": float(k), "lambda1": g["lambda1"], "lambda2": g["lambda2"], "seed": int(seed)}
            if isinstance(sig, Exception):
                row["lost_at_s"] = float(getattr(sig, "time", math.nan))
            else:
                w = sig["t"] >= T_STRAIGHT
                row.update(ye_rms_m=float(np.sqrt(np.mean(sig["y_e"][w] ** 2))), ye_max_m=float(np.abs(sig["y_e"][w]).max()),
                           beta_err_rms_deg=float(np.degrees(np.sqrt(np.mean((sig["beta_hat"][w] - sig["beta"][w]) ** 2)))))
                if "y_e_nav" in sig:
                    row["nav_err_rms_m"] = float(np.sqrt(np.mean((sig["y_e_nav"][w] - sig["y_e"][w]) ** 2)))
            rows.append(row)
    return rows


def _ci(values):
    """``(mean, 95 % half-width)`` of the finite values (half-width NaN for fewer than two)."""
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if v.size == 0:
        return math.nan, math.nan
    s = stats.summarize(v)
    return s["mean"], (s["ci95_half"] if v.size > 1 else math.nan)


def summarise(rows: Sequence[dict], track: Sequence[dict] = ()) -> dict:
    """Per law, level and fault: the share survived, max ``|y_e|`` during / after, recovery; the tracking table.

    Parameters
    ----------
    rows : sequence of dict
        ``run_cases`` rows.
    track : sequence of dict
        ``tracking_rows`` rows.

    Returns
    -------
    dict
        ``{"tracking": {law: {level: {"ye_rms_m": (mean, ci95_half), "n", "lost"}}},
        "faults": {fault: {law: {level: {...}}}}}``.
    """
    out = {"tracking": {}, "faults": {}}
    groups = {}
    for r in track:
        groups.setdefault((r["law"], r["level"]), []).append(r)
    for (law, level), rs in groups.items():
        out["tracking"].setdefault(law, {})[level] = {
            "ye_rms_m": _ci([x["ye_rms_m"] for x in rs if not x["lost"]]),
            "ye_max_m": _ci([x["ye_max_m"] for x in rs if not x["lost"]]),
            "tau_r_rate_mean_Nmps": _ci([x["tau_r_rate_mean_Nmps"] for x in rs if not x["lost"]]),
            "n": len(rs), "lost": int(sum(bool(x["lost"]) for x in rs)),
        }  # fmt: skip
    groups = {}
    for r in rows:
        if r["fault"] != "none":
            groups.setdefault((r["fault"], r["law"], r["level"]), []).append(r)
    for (fault, law, level), rs in groups.items():
        rec = [x["recovery_s"] for x in rs if x["survived"]]
        cell = {
            "n": len(rs),
            "survived_frac": float(np.mean([x["survived"] for x in rs])),
            "ye_max_during_m": _ci([x["ye_max_during_m"] for x in rs]),
            "ye_max_after_m": _ci([x["ye_max_after_m"] for x in rs]),
            "recovery_s": _ci(rec),
            "recovered_frac": float(np.mean([np.isfinite(x) for x in rec])) if rec else 0.0,
            "tau_r_rate_frac_per_s": _ci([x.get("tau_r_rate_frac_per_s", math.nan) for x in rs]),
        }
        out["faults"].setdefault(fault, {}).setdefault(law, {})[level] = cell
    return out


def _fmt(mc, digits=2):
    m, c = mc[0], mc[1]
    if not np.isfinite(m):
        return "-"
    return f"{m:.{digits}f}" + (f" ± {c:.{digits}f}" if np.isfinite(c) else "")


def _track_cell(c) -> str:
    if c is None:
        return "-"
    lost = f" ({c['lost']}/{c['n']} lost)" if c["lost"] else ""
    return _fmt(c["ye_rms_m"]) + lost


def _markdown(summary: dict, seeds, gains_note: str, track_t: float | None = None, governor: bool = True) -> str:
    gov = "" if governor else " Without the speed governor: the cruise speed through the thruster faults."
    lines = ["# Faults and sensing", "",
             f"Feasible regime, tuned gains ({gains_note}), held-out seas {list(seeds)}; "
             f"mean ± 95 % interval over the seas.{gov}", ""]
    if summary["tracking"]:
        span = f"{fp.TRACK_WARMUP_S:.0f} s to the run's end" + (f" ({track_t:.0f} s)" if track_t else "")
        lines += [f"## Tracking: the fair comparison's y_e RMS (m), {span}, with each position", "",
                  "The heading through the navigation filter at every level; gnss, rtk: the receiver through "
                  "the position filter. A lost run is left out of the mean and counted.", "",
                  "| law | " + " | ".join(LEVELS) + " |", "|---|" + "---|" * len(LEVELS)]
        for law, d in summary["tracking"].items():
            lines.append(f"| {law} | " + " | ".join(_track_cell(d.get(lv)) for lv in LEVELS) + " |")
    for fault, d in summary["faults"].items():
        kind, on_turn, duration, values = FAULTS[fault]
        where = "turn entry" if on_turn else f"t = {T_STRAIGHT:.0f} s on the straight"
        mags = ", ".join(f"{k} = {v:g}" for k, v in values.items())
        lines += ["", f"## {fault}: {duration:.0f} s at the {where}" + (f" ({mags})" if mags else ""), "",
                  f"Runs of {T_FINAL:.0f} s from {Y0_M:g} m off the path's start. Lost: |y_e| > {LOST_M:.0f} m "
                  "after the fault starts.", "",
                  "| law | level | survived | max |y_e| during (m) | max |y_e| after (m) | recovery (s) | "
                  "mean abs dtau_r/dt (1/s of 7.8e6) |",
                  "|---|---|---|---|---|---|---|"]
        for law, byl in d.items():
            for level in LEVELS:
                if level not in byl:
                    continue
                c = byl[level]
                rec = _fmt(c["recovery_s"], 0)
                if c["recovered_frac"] < 1.0 and c["survived_frac"] > 0:
                    rec += f" ({c['recovered_frac'] * 100:.0f} % settle)"
                lines.append(f"| {law} | {level} | {c['survived_frac'] * c['n']:.0f}/{c['n']} | "
                             f"{_fmt(c['ye_max_during_m'])} | {_fmt(c['ye_max_after_m'])} | {rec} | "
                             f"{_fmt(c['tau_r_rate_frac_per_s'], 3)} |")
    return "\n".join(lines) + "\n"


def _figures(out: pathlib.Path, summary: dict) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = []
    for fault, d in summary["faults"].items():
        laws = list(d)
        levels = [lv for lv in LEVELS if any(lv in d[law] for law in laws)]
        width = 0.8 / len(levels)
        fig, ax = plt.subplots(figsize=(7, 3.5))
        for j, level in enumerate(levels):
            vals = [d[law].get(level, {}).get("ye_max_after_m", (math.nan,))[0] for law in laws]
            during = [d[law].get(level, {}).get("ye_max_during_m", (math.nan,))[0] for law in laws]
            x = np.arange(len(laws)) + (j - (len(levels) - 1) / 2) * width
            ax.bar(x, np.fmax(vals, during), width, label=level)
            for xi, law in zip(x, laws):
                c = d[law].get(level)
                if c is not None and c["survived_frac"] < 1.0:
                    ax.text(xi, 0.02, f"{c['survived_frac'] * 100:.0f}%", ha="center", va="bottom", fontsize=7,
                            rotation=90, transform=ax.get_xaxis_transform())
        ax.axhline(LOST_M, color="k", lw=0.8, ls="--")
        ax.set_xticks(np.arange(len(laws)), laws)
        ax.set_ylabel("largest |y_e| from the fault on (m)")
        ax.set_yscale("log")
        ax.set_title(f"{fault} (dashed: lost; labels: share survived when not all)", fontsize=9)
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = out / f"faults_{fault}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)
    if summary["tracking"]:
        laws = list(summary["tracking"])
        levels = [lv for lv in LEVELS if any(lv in summary["tracking"][law] for law in laws)]
        width = 0.8 / len(levels)
        fig, ax = plt.subplots(figsize=(7, 3.5))
        for j, level in enumerate(levels):
            cells = [summary["tracking"][law].get(level) for law in laws]
            m = [c["ye_rms_m"][0] if c else math.nan for c in cells]
            h = [c["ye_rms_m"][1] if c else math.nan for c in cells]
            x = np.arange(len(laws)) + (j - (len(levels) - 1) / 2) * width
            ax.bar(x, m, width, yerr=np.nan_to_num(h), capsize=2, label=level)
            for xi, c in zip(x, cells):
                if c and c["lost"]:
                    ax.text(xi, 0.02, f"{c['lost']}/{c['n']} lost", ha="center", va="bottom", fontsize=7,
                            rotation=90, transform=ax.get_xaxis_transform())
        ax.set_xticks(np.arange(len(laws)), laws)
        ax.set_ylim(bottom=0.0)
        ax.set_ylabel("tracking y_e RMS (m)")
        ax.set_title("the fair comparison's tracking runs with each position (95 % intervals)", fontsize=9)
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = out / "faults_tracking.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)
    return files


def make_faults(out_dir, quick: bool = False, *, seeds: Sequence[int] | None = None, laws: Sequence[str] = LAWS,
                faults: Sequence[str] = tuple(FAULTS), levels: Sequence[str] = LEVELS, tracking: bool = True,
                threads: int | None = None, progress=None, governor: bool = True) -> dict:
    """Run the campaign and write its files.

    Parameters
    ----------
    out_dir : path
        Output folder (created).
    quick : bool
        One sea (``QUICK_SEEDS``) and tracking runs of ``QUICK_TRACK_T_S``.
    seeds : sequence of int, optional
        The seas (default ``SEEDS``, or ``QUICK_SEEDS`` with ``quick``).
    laws, faults, levels : sequence of str
        Subsets of ``LAWS``, ``FAULTS``, ``LEVELS``.
    tracking : bool
        Also the tracking table.
    threads : int, optional
        ``simulate_batch``'s threads (default the machine's cores).
    progress : callable, optional
        Called with a line per batch.
    governor : bool
        The fault runs with the speed governor (``run_batch``).

    Returns
    -------
    dict
        ``files``, ``data`` (the summary), ``markdown``, ``timings``.
    """
    import pandas as pd

    bad = sorted(set(laws) - set(LAWS)) + sorted(set(faults) - set(FAULTS)) + sorted(set(levels) - set(LEVELS))
    if bad:
        raise ValueError(f"unknown law(s), fault(s) or level(s) {bad}; laws are {list(LAWS)}, faults "
                         f"{list(FAULTS)}, levels {list(LEVELS)}")
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    seeds = tuple(int(s) for s in seeds) if seeds else (QUICK_SEEDS if quick else SEEDS)
    track_t = QUICK_TRACK_T_S if quick else None
    timings = {}
    t0 = time.perf_counter()
    rows = run_cases(laws, levels, faults, seeds, threads=threads, progress=progress, governor=governor)
    timings["fault_runs_s"] = time.perf_counter() - t0
    track = []
    if tracking:
        t0 = time.perf_counter()
        track = tracking_rows(laws, levels, seeds, t_final=track_t, threads=threads, progress=progress)
        timings["tracking_runs_s"] = time.perf_counter() - t0
    summary = summarise(rows, track)
    md = _markdown(summary, seeds, fp.GAINS_FILE.name, track_t, governor)
    files = []
    for name, table in (("faults.csv", rows), ("tracking.csv", track)):
        if table:
            pd.DataFrame(table).to_csv(out / name, index=False)
            files.append(out / name)
    (out / "faults.md").write_text(md)
    files.append(out / "faults.md")
    (out / "faults.json").write_text(json.dumps({"seeds": list(seeds), "rows": rows, "tracking_rows": track,
                                                 "summary": summary}, indent=1, default=float))
    files.append(out / "faults.json")
    files += _figures(out, summary)
    return {"files": [str(f) for f in files], "data": summary, "markdown": md, "timings": timings}


def main(argv=None) -> None:
    """Command line: ``--out DIR [--quick] [--seeds ...] [--laws ...] [--faults ...] [--levels ...] [--no-tracking] [--no-governor]``.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (default ``sys.argv[1:]``).
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/faults")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--seeds", type=int, nargs="*")
    ap.add_argument("--laws", nargs="*", default=list(LAWS))
    ap.add_argument("--faults", nargs="*", default=list(FAULTS))
    ap.add_argument("--levels", nargs="*", default=list(LEVELS))
    ap.add_argument("--no-tracking", action="store_true")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--no-governor", action="store_true",
                    help="the fault runs without the speed governor (the cruise speed through a thruster fault)")
    ap.add_argument("--observer-sweep", nargs=3, metavar=("LAW", "LEVEL", "K,K,..."),
                    help="only the ESO slowed by each factor: fault-free runs, one line per factor and sea")
    a = ap.parse_args(argv)
    if a.observer_sweep:
        law, level, ks = a.observer_sweep
        for row in observer_sweep(law, level, [float(k) for k in ks.split(",")], a.seeds or SEEDS, a.threads):
            print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()))
        return
    res = make_faults(a.out, a.quick, seeds=a.seeds, laws=a.laws, faults=a.faults, levels=a.levels,
                      tracking=not a.no_tracking, threads=a.threads, progress=lambda s: print(s, flush=True),
                      governor=not a.no_governor)
    print(res["markdown"])
    print({k: round(v, 1) for k, v in res["timings"].items()})


if __name__ == "__main__":
    main()
