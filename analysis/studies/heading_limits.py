"""Before / after: the yaw thrusters under the paper's heading loop and under the one designed for them.

For every law of the fair comparison, in its ``feasible`` regime (thruster
limits and 1 s lag, H1/3 = 3.8 m, 2.25 m/s), with its stored tuned gains
(``amsv_blocks/data/fair_gains.json``) and with the scenario's defaults,
heading loop ``"paper"`` (before) and ``"actuator"`` (after), on a few held-out
seas: the time at the limit (straight, turn, all), the wave-band share of the
yaw moment's variance and the steady tracking (``analysis.heading_limits``).
Writes ``heading_limits.md``, ``heading_limits.json`` and the figure
``heading_limits_tau_r.png`` (``tau_r`` of FT-ESO-LOS and ALOS on one sea,
before and after)::

    python -m amsv_blocks.analysis.studies.heading_limits --out out/ [--seeds 2001 2002 2003]
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib

import numpy as np

from amsv_blocks.actuator import SUPPLY_TAU_R_MAX
from amsv_blocks.analysis.heading_limits import compare_heading_loops
from amsv_blocks.analysis.studies import fair_protocol as fc
from amsv_blocks.analysis.studies.faults import law_gains

__all__ = ["FIGURE_LAWS", "FIGURE_SEED", "make_heading_limits", "main"]

#: Laws and sea of the time-series figure.
FIGURE_LAWS = ("ft-eso-los", "alos")
FIGURE_SEED = 2001
#: Window of the figure (s): the end of the lead-in, the first turn and the leg after it.
FIGURE_WINDOW = (400.0, 1400.0)


def _fmt(v, pct=False):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{100 * v:.1f}" if pct else f"{v:.3g}"


def _markdown(rows) -> str:
    head = ("| law | gains | heading | seas | diverged | at limit, straight (%) | at limit, turn (%) | at limit, all (%) "
            "| wave-band share (%) | tau_r RMS (N m) | y_e RMS steady (m) |")
    lines = [head, "|" + "---|" * 11]
    keys = sorted({(r["law"], r["gains"], r["heading"]) for r in rows},
                  key=lambda k: (fc.LAWS.index(k[0]), k[1], k[2] != "paper"))
    for law, gains, heading in keys:
        runs = [r for r in rows if (r["law"], r["gains"], r["heading"]) == (law, gains, heading)]
        ok = [r for r in runs if not r["diverged"]]

        def mean(key, ok=ok):
            vals = [r[key] for r in ok if not math.isnan(r[key])]
            return float(np.mean(vals)) if vals else math.nan

        def worst(key, ok=ok):
            vals = [r[key] for r in ok if not math.isnan(r[key])]
            return float(np.max(vals)) if vals else math.nan

        cells = [law, gains, heading, str(len(runs)), str(len(runs) - len(ok)),
                 f"{_fmt(mean('at_limit_straight'), True)} (max {_fmt(worst('at_limit_straight'), True)})",
                 _fmt(mean("at_limit_turn"), True),
                 f"{_fmt(mean('at_limit'), True)} (max {_fmt(worst('at_limit'), True)})",
                 _fmt(mean("band_frac"), True), _fmt(mean("rms_Nm")), _fmt(mean("ye_rms_steady_m"))]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _figure(out: pathlib.Path, kept: dict) -> pathlib.Path:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(FIGURE_LAWS), 1, figsize=(10, 3.2 * len(FIGURE_LAWS)), sharex=True)
    for ax, law in zip(np.atleast_1d(axes), FIGURE_LAWS):
        for heading, colour in (("paper", "tab:red"), ("actuator", "tab:blue")):
            sig = kept.get((law, heading))
            if sig is None:
                continue
            t, tau, kappa = sig
            w = (t >= FIGURE_WINDOW[0]) & (t <= FIGURE_WINDOW[1])
            label = {"paper": "paper heading loop (49)-(50)", "actuator": "heading loop for the thrusters"}[heading]
            ax.plot(t[w], tau[w] / 1e6, color=colour, lw=0.7, label=label)
        if (law, "actuator") in kept:
            t, _tau, kappa = kept[(law, "actuator")]
            w = (t >= FIGURE_WINDOW[0]) & (t <= FIGURE_WINDOW[1])
            ax.fill_between(t[w], -9, 9, where=np.abs(kappa[w]) > 1e-5, color="0.9", step="mid", label="turn")
        for lim in (-SUPPLY_TAU_R_MAX, SUPPLY_TAU_R_MAX):
            ax.axhline(lim / 1e6, color="k", ls="--", lw=0.8)
        ax.set_ylim(-9, 9)
        ax.set_ylabel(r"applied $\tau_r$ (MN m)")
        ax.set_title(f"{law}, feasible regime, tuned gains, seed {FIGURE_SEED}")
        ax.legend(loc="upper right", fontsize=8)
    np.atleast_1d(axes)[-1].set_xlabel("t (s)")
    fig.tight_layout()
    path = out / "heading_limits_tau_r.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def make_heading_limits(out_dir, seeds=(2001, 2002, 2003), laws=fc.LAWS) -> dict:
    """Run the comparison, write the table, the json and the figure; return the rows.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created).
    seeds : sequence of int
        Held-out wave seeds (the first is the figure's when it is
        ``FIGURE_SEED``).
    laws : sequence of str
        Laws.

    Returns
    -------
    dict
        ``{"rows": [...], "files": [...]}``.
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stored = fc.load_gains()["regimes"]["feasible"]
    gain_sets = {"tuned": {law: law_gains(stored[law], law) for law in laws if stored.get(law, {}).get("available", True)
                           and (stored.get(law, {}).get("gains") or stored.get(law, {}).get("z"))},
                 "default": {}}
    kept = {}

    def keep(row, res):
        if row["gains"] == "tuned" and row["seed"] == FIGURE_SEED and row["law"] in FIGURE_LAWS:
            kept[(row["law"], row["heading"])] = (res.t, np.asarray(res["tau_r"]), np.asarray(res["kappa_p"]))

    rows = compare_heading_loops(laws, seeds, gain_sets, fc.regime_scenario("feasible"),
                                 path=fc.regime_path("feasible"), keep=keep)
    md = out / "heading_limits.md"
    md.write_text(_markdown(rows))
    js = out / "heading_limits.json"
    js.write_text(json.dumps({"seeds": list(seeds), "rows": rows}, indent=1, allow_nan=True))
    files = [md, js]
    if kept:
        files.append(_figure(out, kept))
    return {"rows": rows, "files": [str(f) for f in files]}


def main(argv=None) -> None:
    """Command line: ``--out DIR``, ``--seeds ...``, ``--law ...``.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv``).
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/heading_limits")
    ap.add_argument("--seeds", type=int, nargs="+", default=[2001, 2002, 2003])
    ap.add_argument("--law", action="append", dest="laws", choices=fc.LAWS)
    args = ap.parse_args(argv)
    res = make_heading_limits(args.out, tuple(args.seeds), tuple(args.laws or fc.LAWS))
    print(pathlib.Path(res["files"][0]).read_text())
    print("\n".join(res["files"]))


if __name__ == "__main__":
    main()
