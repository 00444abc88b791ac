"""Report section: the paper's Lyapunov functions along the scenario runs, step experiments, the ESO transient.

Computed by ``amsv_blocks.analysis.lyapunov`` (``L1``, ``L_su``,
``L_s_psi`` along runs, their decrease profile, the step experiments on the
inner loop against the finite-time bounds, the ESO transient with (27));
this module runs the scenario, writes the figure and the section.

``python -m amsv_blocks.analysis.studies.lyapunov --out results/ [--quick]``.
"""

from __future__ import annotations

import argparse
import math
import pathlib

import numpy as np

from amsv_blocks.analysis.lyapunov import decrease_profile, eso_transient, lyapunov_signals, step_convergence
from amsv_blocks.analysis.stability import case_boundary, mu_range
from amsv_blocks.systems.batch import run_gains
from amsv_blocks.utils import sig

__all__ = ["run_lyapunov", "main"]


def run_lyapunov(out_dir, quick=False, runs=None):
    """Lyapunov functions along the scenario runs and the step experiments; writes a figure.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Output folder (created).
    quick : bool
        Shortened runs (CI).
    runs : dict, optional
        ``guidance -> RunResult`` already simulated (default: simulated here;
        ``quick`` runs 300 s, else the whole scenario).

    Returns
    -------
    dict
        ``files``, ``data``, ``markdown``, ``runs``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from amsv_blocks.systems.loops import GUIDANCE_LAWS
    from amsv_blocks.systems.run import run_many
    from amsv_blocks.systems.spec import RunSpec
    from amsv_blocks.systems.scenario import PAPER_SCENARIO, quick_scenario

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sc = quick_scenario(300.0) if quick else PAPER_SCENARIO
    if runs is None:
        laws = GUIDANCE_LAWS[:1] if quick else GUIDANCE_LAWS
        runs = dict(zip(laws, run_many([RunSpec(g, sc) for g in laws])))
    data, sigs = {}, {}
    for g, res in runs.items():
        gains = run_gains(res)
        ls = lyapunov_signals(res, gains=gains)
        sigs[g] = ls
        d = {}
        for name in ("L1", "L_su", "L_s_psi"):
            if name in ls:
                d[name] = decrease_profile(ls["t"], ls[name], skip=1.0)
        kap = np.abs(np.asarray(res["kappa_p"]))
        for name in ("L1", "L_su"):
            if name in ls:
                d[f"{name}_median_straight"] = float(np.median(ls[name][kap < 1e-6])) if np.any(kap < 1e-6) else math.nan
                d[f"{name}_median_curved"] = float(np.median(ls[name][kap >= 1e-6])) if np.any(kap >= 1e-6) else math.nan
        if "e1" in ls:
            d["mu"] = mu_range(gains["rho1"], np.abs(ls["e1"]), res["U"], np.asarray(res["psi"]) - np.asarray(res["gamma_p"]))
            d["beta2"] = float(np.max(np.abs(np.gradient(res["beta"], res.t))))
            d["theta_max_late"] = float(np.max(np.hypot(sig(ls["e1"], gains["rho1"]), ls["e2"])[res.t > 0.5 * res.t[-1]]))
        ye = np.asarray(res["y_e"])
        ye0 = float(ye[0])
        band = np.nonzero(np.abs(ye) < res.scenario.settle_fraction * abs(ye0))[0]
        cross = np.nonzero(np.sign(ye) != np.sign(ye0))[0]
        d["ye_first_in_band_s"] = float(res.t[band[0]]) if band.size else math.inf
        d["ye_first_zero_s"] = float(res.t[cross[0]]) if cross.size else math.inf
        if g == "ft-eso-los":
            # Small-angle finite time of (34): y_e' = -U sig^rho2(y_e) / Delta.
            r2, dl, u = gains["rho2"], gains["Delta"], res.scenario.u_cruise
            d["ye_finite_time_estimate_s"] = abs(ye0) ** (1 - r2) * dl / ((1 - r2) * u)
            d["ye_band_time_estimate_s"] = (abs(ye0) ** (1 - r2) - (res.scenario.settle_fraction * abs(ye0)) ** (1 - r2)) * dl / ((1 - r2) * u)
        data[g] = d
    steps = {
        "surge_step_0p5": step_convergence("surge", 0.5, t_final=10.0 if quick else 20.0),
        "heading_step_10deg": step_convergence("heading", math.radians(10.0), t_final=10.0 if quick else 20.0),
    }
    data["steps"] = steps
    et = eso_transient(sc, t_final=3.0 if quick else 5.0)
    data["eso_transient"] = {k: v for k, v in et.items() if k not in ("E0", "gains")}

    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True, constrained_layout=True)
    for g, ls in sigs.items():
        for ax, name in zip(axes, ("L1", "L_su", "L_s_psi")):
            if name in ls:
                ax.semilogy(ls["t"], np.maximum(ls[name], 1e-30), lw=0.7, label=g)
    for ax, name in zip(axes, ("L1 (16)", "L_su (51)", "L_s_psi (52)")):
        ax.set_ylabel(name)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1].set_xlabel("t (s)")
    fpath = out / "lyapunov_runs.png"
    fig.savefig(fpath, dpi=110)
    plt.close(fig)

    md = [f"Runs: the scenario ({sc.t_final():.0f} s, waves H1/3 = {sc.hs_m} m, seed {sc.seed}); share of samples where "
          "dL/dt < 0, and the level above which L decreases in >= 90 % of the samples of every decade:", "",
          "| loop | function | share decreasing | decreases above | max over the second half |", "|---|---|---|---|---|"]  # fmt: skip
    for g, d in data.items():
        if g not in runs:
            continue
        for name in ("L1", "L_su", "L_s_psi"):
            if name in d:
                x = d[name]
                md.append(f"| {g} | {name} | {x['share_decreasing']:.2f} | {x['level']:.2g} | {x['final_max']:.2g} |")
    md += ["", "Median over the straight / curved parts of the path: " + "; ".join(
        f"{g} {name} {d[name + '_median_straight']:.2g} / {d[name + '_median_curved']:.2g}"
        for g, d in data.items() if g in runs for name in ("L1", "L_su") if name + "_median_straight" in d)
        + " (the errors grow where the path bends: beta' and the heading lag of the turns)."]  # fmt: skip
    md += ["", "Cross-track convergence from the initial offset: "
           + "; ".join(f"{g}: 5 % band after {d['ye_first_in_band_s']:.4g} s, first zero crossing {d['ye_first_zero_s']:.4g} s"
                       for g, d in data.items() if g in runs)]  # fmt: skip
    if "ft-eso-los" in data and "ye_finite_time_estimate_s" in data["ft-eso-los"]:
        d = data["ft-eso-los"]
        md[-1] += (f". FT-LOS small-angle estimate of (34) (Delta = {sc.param_value('Delta'):g}): 5 % band after "
                   f"{d['ye_band_time_estimate_s']:.3g} s, y_e = 0 after {d['ye_finite_time_estimate_s']:.3g} s.")
    if "ft-eso-los" in data and "mu" in data["ft-eso-los"]:
        d = data["ft-eso-los"]
        md += ["", f"FT-ESO-LOS run: mu1 in [{d['mu']['mu1_min']:.3g}, {d['mu']['mu1_max']:.3g}], "
               f"mu2 in [{d['mu']['mu2_min']:.3g}, {d['mu']['mu2_max']:.3g}] m/s, max |beta'| = {d['beta2']:.3g} rad/s, "
               f"|theta| over the second half <= {d['theta_max_late']:.3g}."]  # fmt: skip
    s, h = steps["surge_step_0p5"], steps["heading_step_10deg"]
    rho1 = et["gains"]["rho1"]
    et = data["eso_transient"]
    md += ["", f"ESO in the loop (waves on), sideslip estimate started {et['e2_0_deg']:.2f} deg off: |beta - beta_hat| "
           f"below 10 % after {et['t_10pct']:.3g} s, below 1 % after {et['t_1pct']:.3g} s (paper: within 0.2 s); "
           f"L1 decreases in {100 * et['L1_share_decreasing']:.0f} % of the samples until then; |e1| stays below "
           f"{et['e1_max']:.2g} m, so Case 1 of the proof (|e1| >= {case_boundary(rho1):.3f} m) is "
           f"{'entered' if et['case1_entered'] else 'never entered'} and (27) bounds nothing here "
           f"(t1 = 0); the ultimate ball (32) with the run's |beta'| <= {et['beta2']:.3g} rad/s is "
           f"|theta| <= {et['ball_v2']:.3g}."]  # fmt: skip
    md += [
        "",
        "Step experiments on the inner loop (no waves) against the theorems' finite-time bounds:",
        "",
        f"* surge step 0.5 m/s: |u_tilde| < 1 % after {s['t_1pct']:.3g} s, < 0.1 % after {s['t_0.1pct']:.3g} s; "
        f"bound from (51): {s['bound']:.3g} s; L_su decreases in {100 * s['L_share_decreasing']:.0f} % of the samples until then.",
        f"* heading step 10 deg: s_psi(0) = {h['s0']:.3g} rad/s reaches 0.1 % after {h['t_reach_s']:.3g} s "
        f"(bound from (52): {h['bound_reach']:.3g} s); psi_tilde < 1 % after {h['t_1pct']:.3g} s, < 0.1 % after "
        f"{h['t_0.1pct']:.3g} s; bound reach + slide (after (49)): {h['bound']:.3g} s; L_s_psi decreases in "
        f"{100 * h['L_share_decreasing']:.0f} % of the samples of the reaching phase.",
        "",
        f"![Lyapunov functions]({fpath.name})",
    ]
    return {"files": [str(fpath)], "data": data, "markdown": "\n".join(md), "runs": runs}


def main(argv=None):
    """Command line of the study (``--help`` lists the options).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).
    """
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.studies.lyapunov", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    print(run_lyapunov(args.out, quick=args.quick)["markdown"])


if __name__ == "__main__":
    main()
