"""Faults and sensing: every law x position sensing level x fault, on held-out seas (beyond the paper).

``python -m amsv_blocks.analysis.studies.faults --out results/faults [--quick] [--seeds 2001 2002]``

The fair comparison's feasible regime (``analysis.studies.fair_protocol``:
2.25 m/s, 300 m turns after a 1.5 km straight lead-in, the supply vessel's
thrusters, H1/3 = 3.8 m), each law with its stored tuned gains
(``amsv_blocks/data/fair_gains.json``, read as it is when the study runs),
the heading through the navigation filter, and the position

* ``ideal``: the true position;
* ``gnss``: the standard receiver of ``amsv_blocks.gnss`` (1.5 m white +
  1.0 m wander, 1 Hz, 0.2 s) through the position filter;
* ``rtk``: the RTK receiver (2 cm, 10 Hz, 0.1 s) through the filter.

Each run lasts ``T_FINAL`` s from a 30 m offset (captured on the
straight). The faults (``FAULTS``, ``amsv_blocks.faults``) start on
the straight at ``T_STRAIGHT`` s, once the ship is on the path, or,
for the thrusters, where the first 300 m turn begins. The GNSS faults are
not run with the ideal position. Per run (``amsv_blocks.faults.fault_metrics``):
survived or lost (``|y_e|`` past ``LOST_M`` after the fault starts, or
the 300 m guard), the largest ``|y_e|`` during and after the window, the
recovery time to the steady band (the same law, level and sea without the
fault: 1.25 times its largest ``|y_e|`` after ``T_STRAIGHT``, at least
1 m) and the yaw moment's RMS and mean rate (fractions of 7.8e6 N m).

The fault-free runs give the tracking table: ``y_e`` RMS over
``[T_STRAIGHT, T_FINAL]`` (the straight and the first turn) with each
sensing level, mean and 95 % interval over the seas.

Writes ``faults.csv``, ``faults.md``, ``faults.json`` and a figure per fault
``faults_<kind>.png``. ``make_faults`` returns ``{"files", "data",
"markdown", "timings"}`` (the stage contract of ``analysis.studies.reproduce``).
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
from amsv_blocks.faults import fault_metrics, make_fault

__all__ = ["LAWS", "LEVELS", "FAULTS", "T_FINAL", "T_STRAIGHT", "LOST_M", "fault_schedule", "law_gains", "run_case",
           "run_cases", "summarise", "make_faults", "main"]

#: The realisable laws of the fair comparison.
LAWS = ("ft-eso-los", "eso-los", "alos", "ilos")
#: Position sensing levels (``Scenario.position``).
LEVELS = ("ideal", "gnss", "rtk")
#: Each run's length (s): the straight, the first turn and 300 s after the longest window.
T_FINAL = 1300.0
#: Start of the faults on the straight (s), and of the tracking window.
T_STRAIGHT = 400.0
#: The path is lost where |y_e| passes this after a fault starts (m).
LOST_M = 25.0
#: Held-out seas (the fair comparison's first ones).
SEEDS = (2001, 2002, 2003, 2004)
QUICK_SEEDS = (2001,)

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


def _regime():
    from . import fair_protocol as fp

    return fp.regime_scenario("feasible"), fp.regime_path("feasible")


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
    from . import fair_protocol as fp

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
    sc, p = _regime()
    path = p if path is None else path
    speed = sc.u_cruise if speed is None else speed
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
    kind, on_turn, duration, values = FAULTS[name]
    return make_fault(kind, turn_entry_time() if on_turn else T_STRAIGHT, duration, **values)


def run_case(law: str, level: str, fault: str, seed: int, gains: dict, t_final: float = T_FINAL) -> dict:
    """One run: ``{"t", "y_e", "tau_r", ...}`` arrays, or ``{"diverged": message}``.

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
    from amsv_blocks.systems.run import SimulationDiverged, run
    from amsv_blocks.systems.spec import RunSpec

    sc, path = _regime()
    f = fault_schedule(fault)
    sc = dataclasses.replace(sc, navigation=True, position=level, faults=(f,) if f else ())
    try:
        r = run(RunSpec(law, sc, t_final=t_final, seed=int(seed), overrides={k: float(v) for k, v in gains.items()},
                        path=path))
    except SimulationDiverged as exc:
        return {"diverged": str(exc), "t_div": exc.time}
    out = {"t": r.t, "y_e": r["y_e"], "tau_r": r["tau_r"]}
    for name in ("pos_std", "gnss_ok", "x_hat", "y_hat", "x", "y"):
        if name in r.signals:
            out[name] = r[name]
    return out


def _row(law, level, fault, seed, run, base):
    row = {"law": law, "level": level, "fault": fault, "seed": int(seed)}
    if "diverged" in run:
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
    if base is None or "diverged" in base:
        band = LOST_M
    else:
        band = max(1.0, 1.25 * float(np.max(np.abs(base["y_e"][base["t"] >= T_STRAIGHT]))))
    row["band_m"] = band
    row.update(fault_metrics(t, ye, f, band_m=band, lost_m=LOST_M, tau_r=run["tau_r"], tau_r_max=SUPPLY_TAU_R_MAX))
    return row


def run_cases(laws: Sequence[str] = LAWS, levels: Sequence[str] = LEVELS, faults: Sequence[str] = tuple(FAULTS),
              seeds: Sequence[int] = SEEDS, gains_path=None, t_final: float = T_FINAL, keep_runs: bool = False,
              progress=None):
    """Every law x level x (no fault, each fault) x seed; one metrics row per run.

    Parameters
    ----------
    laws, levels, faults, seeds : sequence
        The grid (GNSS faults are skipped at the ideal level).
    gains_path : path, optional
        The gains file (default the fair comparison's).
    t_final : float
        Length of each run (s).
    keep_runs : bool
        Also return the runs' signals, keyed ``(law, level, fault, seed)``.
    progress : callable, optional
        Called with a line per run.

    Returns
    -------
    rows : list of dict
    runs : dict
        Empty unless ``keep_runs``.
    """
    from . import fair_protocol as fp

    gains_all = fp.load_gains(gains_path) if gains_path else fp.load_gains()
    rows, runs = [], {}
    for law in laws:
        gains = law_gains(gains_all["regimes"]["feasible"][law], law)
        for level in levels:
            for seed in seeds:
                base = run_case(law, level, "none", seed, gains, t_final)
                rows.append(_row(law, level, "none", seed, base, None))
                if keep_runs:
                    runs[(law, level, "none", seed)] = base
                for fault in faults:
                    if level == "ideal" and FAULTS[fault][0].startswith("gnss"):
                        continue
                    t0 = time.perf_counter()
                    run = run_case(law, level, fault, seed, gains, t_final)
                    rows.append(_row(law, level, fault, seed, run, base))
                    if keep_runs:
                        runs[(law, level, fault, seed)] = run
                    if progress:
                        r = rows[-1]
                        progress(f"{law:10s} {level:5s} {fault:15s} {seed} survived={r['survived']} "
                                 f"max_after={r.get('ye_max_after_m', math.nan):.2f} ({time.perf_counter() - t0:.1f} s)")
    return rows, runs


def _ci(values):
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if v.size == 0:
        return math.nan, math.nan
    if v.size == 1:
        return float(v[0]), math.nan
    from scipy import stats

    half = stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size)
    return float(v.mean()), float(half)


def summarise(rows: Sequence[dict]) -> dict:
    """Per law, level and fault: the share survived, mean max ``|y_e|`` during / after, recovery; the tracking RMS.

    Parameters
    ----------
    rows : sequence of dict
        ``run_cases`` rows.

    Returns
    -------
    dict
        ``{"tracking": {law: {level: (mean, ci95)}}, "faults": {fault: {law: {level: {...}}}}}``.
    """
    out = {"tracking": {}, "faults": {}}
    for r in rows:
        if r["fault"] == "none":
            out["tracking"].setdefault(r["law"], {}).setdefault(r["level"], []).append(r.get("ye_rms_m", math.nan))
    out["tracking"] = {law: {lv: _ci(v) + (len(v),) for lv, v in d.items()} for law, d in out["tracking"].items()}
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


def _markdown(summary: dict, seeds, gains_note: str) -> str:
    lines = ["# Faults and sensing", "",
             f"Feasible regime, tuned gains ({gains_note}), held-out seas {list(seeds)}, runs of {T_FINAL:.0f} s; "
             f"mean ± 95 % interval over the seas. Lost: |y_e| > {LOST_M:.0f} m after the fault starts.", "",
             f"## Tracking: y_e RMS over [{T_STRAIGHT:.0f}, {T_FINAL:.0f}] s (m), no fault", "",
             "| law | " + " | ".join(LEVELS) + " |", "|---|" + "---|" * len(LEVELS)]
    for law, d in summary["tracking"].items():
        lines.append(f"| {law} | " + " | ".join(_fmt(d.get(lv, (math.nan, math.nan))) for lv in LEVELS) + " |")
    for fault, d in summary["faults"].items():
        kind, on_turn, duration, values = FAULTS[fault]
        where = "turn entry" if on_turn else f"t = {T_STRAIGHT:.0f} s on the straight"
        mags = ", ".join(f"{k} = {v:g}" for k, v in values.items())
        lines += ["", f"## {fault}: {duration:.0f} s at the {where}" + (f" ({mags})" if mags else ""), "",
                  "| law | level | survived | max |y_e| during (m) | max |y_e| after (m) | recovery (s) | mean abs dtau_r/dt (1/s of 7.8e6) |",
                  "|---|---|---|---|---|---|---|"]
        for law, byl in d.items():
            for level in LEVELS:
                if level not in byl:
                    continue
                c = byl[level]
                rec = _fmt(c["recovery_s"], 0)
                if c["recovered_frac"] < 1.0 and c["survived_frac"] > 0:
                    rec += f" ({c['recovered_frac'] * 100:.0f} % settle)"
                lines.append(f"| {law} | {level} | {c['survived_frac'] * c['n']:.0f}/{c['n']} | {_fmt(c['ye_max_during_m'])} | "
                             f"{_fmt(c['ye_max_after_m'])} | {rec} | {_fmt(c['tau_r_rate_frac_per_s'], 3)} |")
    return "\n".join(lines) + "\n"


def _figures(out: pathlib.Path, summary: dict) -> list:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = []
    for fault, d in summary["faults"].items():
        laws = list(d)
        fig, ax = plt.subplots(figsize=(7, 3.5))
        width = 0.8 / len(LEVELS)
        for j, level in enumerate(LEVELS):
            vals = [d[law].get(level, {}).get("ye_max_after_m", (math.nan,))[0] for law in laws]
            during = [d[law].get(level, {}).get("ye_max_during_m", (math.nan,))[0] for law in laws]
            x = np.arange(len(laws)) + (j - (len(LEVELS) - 1) / 2) * width
            ax.bar(x, np.fmax(vals, during), width, label=level)
            for xi, law in zip(x, laws):
                c = d[law].get(level)
                if c is not None and c["survived_frac"] < 1.0:
                    ax.text(xi, 1.0, f"{c['survived_frac'] * 100:.0f}%", ha="center", va="bottom", fontsize=7, rotation=90)
        ax.axhline(LOST_M, color="k", lw=0.8, ls="--")
        ax.set_xticks(np.arange(len(laws)), laws)
        ax.set_ylabel("largest |y_e| from the fault on (m)")
        ax.set_yscale("log")
        ax.set_title(f"{fault} (dashed: lost; labels: share survived when not all)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = out / f"faults_{fault}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)
    return files


def make_faults(out_dir, quick: bool = False, *, seeds: Sequence[int] | None = None, laws: Sequence[str] = LAWS,
                faults: Sequence[str] = tuple(FAULTS), progress=None) -> dict:
    """Run the study and write its files.

    Parameters
    ----------
    out_dir : path
        Output folder (created).
    quick : bool
        One sea (``QUICK_SEEDS``).
    seeds : sequence of int, optional
        The seas (default ``SEEDS``, or ``QUICK_SEEDS`` with ``quick``).
    laws, faults : sequence of str
        Subsets of ``LAWS``, ``FAULTS``.
    progress : callable, optional
        Called with a line per run.

    Returns
    -------
    dict
        ``files``, ``data`` (the summary), ``markdown``, ``timings``.
    """
    import pandas as pd

    from . import fair_protocol as fp

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    seeds = tuple(seeds) if seeds else (QUICK_SEEDS if quick else SEEDS)
    t0 = time.perf_counter()
    rows, _runs = run_cases(laws, LEVELS, faults, seeds, progress=progress)
    wall = time.perf_counter() - t0
    summary = summarise(rows)
    md = _markdown(summary, seeds, f"{fp.GAINS_FILE.name}")
    files = []
    csv = out / "faults.csv"
    pd.DataFrame(rows).to_csv(csv, index=False)
    files.append(csv)
    (out / "faults.md").write_text(md)
    files.append(out / "faults.md")
    (out / "faults.json").write_text(json.dumps({"rows": rows, "summary": summary}, indent=1, default=float))
    files.append(out / "faults.json")
    files += _figures(out, summary)
    return {"files": [str(f) for f in files], "data": summary, "markdown": md, "timings": {"runs_s": wall}}


def main(argv=None) -> None:
    """Command line: ``--out DIR [--quick] [--seeds ...] [--laws ...] [--faults ...]``.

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
    a = ap.parse_args(argv)
    res = make_faults(a.out, a.quick, seeds=a.seeds, laws=a.laws, faults=a.faults, progress=lambda s: print(s, flush=True))
    print(res["markdown"])


if __name__ == "__main__":
    main()
