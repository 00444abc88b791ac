"""The analysis stage of the reproduction report: linearisation, stability, Lyapunov, frequency.

``make_analysis(out_dir, quick=False)`` runs its four sections, in order,
through their entry functions (``run_linearise``, ``run_lyapunov``,
``run_stability``, ``run_frequency``: the sections' public interface, the
way ``reproduce`` runs its stages; every number comes from the library
``amsv_blocks.analysis``):

1. ``analysis.studies.linearise``: trim and linearise the three loops (straight
   line and steady turn), the smoothing-width and ``eps`` sweeps;
2. ``analysis.studies.lyapunov``: the scenario runs, ``L1``, ``L_su``, ``L_s_psi``
   along them, step experiments against the finite-time bounds;
3. ``analysis.studies.stability``: ``A0`` Hurwitz over the ``mu1``, ``mu2`` range
   of the FT run, (18) with ``control.lyap``, the bound (27), the gain map;
4. ``analysis.studies.frequency``: heading and surge margins, Bode plots, the wave
   sensitivity of ``y_e``, the ESO bandwidth;

and returns ``{"files", "data", "markdown"}``. ``data`` holds, per loop
(``"ft-eso-los"``, ``"alos"``, ``"ilos"``): ``max_real_eig`` (straight-line
operating point, symmetry mode and the exogenous wave modes excluded),
``max_real_eig_turn``, ``heading_gm_db``, ``heading_pm_deg``,
``surge_gm_db``, ``surge_pm_deg``, the delay margins
``heading_delay_margin_s``, ``surge_delay_margin_s``, and ``a0_hurwitz`` (``None`` for the
loops without the ESO), plus the sections ``linearise``, ``stability``,
``lyapunov``, ``frequency`` with everything else shown.

``python -m amsv_blocks.analysis.studies.stability_report --out results/ [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

from . import frequency, linearise, lyapunov, stability
from .report_io import jsonable

__all__ = ["make_analysis", "main"]


def make_analysis(out_dir, quick=False):
    """Run the four analyses and write their figures into ``out_dir``.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Output folder (created).
    quick : bool
        Shortened runs (CI).

    Returns
    -------
    dict
        ``files`` (paths written), ``data`` (JSON numbers, see the module
        docstring), ``markdown`` (the report section), ``timings``.
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    timings = {}
    t0 = time.perf_counter()
    lin = linearise.run_linearise(out, quick=quick)
    timings["linearise_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    lya = lyapunov.run_lyapunov(out, quick=quick)
    timings["lyapunov_s"] = time.perf_counter() - t0
    ft = lya["data"].get("ft-eso-los", {})
    t0 = time.perf_counter()
    stab = stability.run_stability(out, mu=ft.get("mu"), beta2=ft.get("beta2"), quick=quick)
    timings["stability_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    freq = frequency.run_frequency(out, lin["loops"], quick=quick)
    timings["frequency_s"] = time.perf_counter() - t0

    data = {}
    for g in lin["loops"]:
        fd = freq["data"][g]
        data[g] = {
            "max_real_eig": lin["data"][g]["straight"]["max_real_eig"],
            "max_real_eig_turn": lin["data"][g]["turn"]["max_real_eig"],
            "heading_gm_db": fd["heading_gm_db"],
            "heading_pm_deg": fd["heading_pm_deg"],
            "surge_gm_db": fd["surge_gm_db"],
            "surge_pm_deg": fd["surge_pm_deg"],
            "heading_delay_margin_s": fd["heading_delay_margin_s"],
            "surge_delay_margin_s": fd["surge_delay_margin_s"],
            "a0_hurwitz": stab["data"]["a0"]["hurwitz"] if g == "ft-eso-los" else None,
        }
    data["linearise"] = jsonable(lin["data"])
    data["stability"] = jsonable(stab["data"])
    data["lyapunov"] = jsonable(lya["data"])
    data["frequency"] = jsonable(freq["data"])

    summary = [
        "| loop | max Re eig, straight (1/s) | max Re eig, turn (1/s) | heading GM (dB) | heading PM (deg) | "
        "surge GM (dB) | surge PM (deg) | A0 Hurwitz |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for g in lin["loops"]:
        d = data[g]
        a0 = "n/a (no ESO)" if d["a0_hurwitz"] is None else str(d["a0_hurwitz"])
        summary.append(f"| {g} | {d['max_real_eig']:.4g} | {d['max_real_eig_turn']:.4g} | {d['heading_gm_db']:.3g} | "
                       f"{d['heading_pm_deg']:.4g} | {d['surge_gm_db']:.3g} | {d['surge_pm_deg']:.4g} | {a0} |")  # fmt: skip
    summary += ["", "Gain margins are negative: the loops (integral action of the FGO around a double integrator) are "
                "conditionally stable, the margin is the gain *reduction* that destabilises them; there is no "
                "upper gain limit in the linear model. See docs/analysis.md."]  # fmt: skip
    md = "\n".join(
        ["### Summary", "", *summary, "", "### Linearisation", "", lin["markdown"], "", "### Stability of the ESO and the subsystems", "",
         stab["markdown"], "", "### Lyapunov functions along the runs", "", lya["markdown"], "", "### Frequency response", "",
         freq["markdown"]]  # fmt: skip
    )
    files = lin["files"] + lya["files"] + stab["files"] + freq["files"]
    return {"files": files, "data": data, "markdown": md, "timings": timings}


def main(argv=None):
    """Command line of the study (``--help`` lists the options).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).
    """
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.studies.stability_report", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    res = make_analysis(args.out, quick=args.quick)
    out = pathlib.Path(args.out)
    (out / "analysis.md").write_text(res["markdown"] + "\n")
    (out / "analysis.json").write_text(json.dumps(res["data"], indent=1, allow_nan=True))
    print(f"wrote {len(res['files']) + 2} files to {out}/ (analysis.md, analysis.json); timings {res['timings']}")


if __name__ == "__main__":
    main()
