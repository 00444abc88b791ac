"""The paper's Lyapunov functions along simulated closed-loop runs.

* ``L1 = theta^T E0 theta`` (16), ``theta = [sig^rho1(e1), e2]``,
  ``e1 = y_e - z1``, ``e2 = beta - beta_hat`` (true sideslip from the
  vessel), ``E0`` from (18) (``analysis.stability``);
* ``L_su = u_tilde^2 / 2`` (51) with the true surge speed
  ``u_tilde = u - u_ref``;
* ``L_s_psi = s_psi^2 / 2`` (52).

Along a run of the closed loop in waves, :func:`decrease_profile` reports
the fraction of time each function decreases, overall and per decade of its
value, and the level below which it stops decreasing reliably (the bounded
region the theorems leave: waves keep exciting the errors there).

Convergence times against the theorems' bounds, on the inner loop (vessel +
FGO + controllers, no waves) after a step (:func:`step_convergence`):

* surge (Theorem 4, (51)): ``u_tilde' = -k2 sig^rho5(u_tilde)`` reaches 0
  at ``|u_tilde0|^(1 - rho5) / (k2 (1 - rho5))``;
* heading (52): ``s_psi' = -k4 sig^rho6(s_psi)`` reaches 0 at
  ``|s0|^(1 - rho6) / (k4 (1 - rho6))``, then ``psi_tilde`` slides to 0 in
  the time after (49) (``analysis.stability.tsm_reaching_time``).

Run ``python -m amsv_blocks.analysis.lyapunov --out results/``.
"""

from __future__ import annotations

import argparse
import math
import pathlib

import numpy as np

from amsv_blocks.utils import sig

from . import linearise as lz
from . import stability as st

__all__ = ["lyapunov_signals", "decrease_profile", "step_convergence", "eso_transient", "run_lyapunov"]


def lyapunov_signals(res, E0=None, lambda1=20.0, lambda2=400.0, rho1=0.9):
    """``L1``, ``L_su``, ``L_s_psi`` (and the errors) along a run (``systems.run.RunResult``).

    ``L1`` needs the ESO (FT loop only: ``None`` otherwise). ``E0``
    defaults to the solution of (18) at ``mu1 = 1/rho1``, ``mu2`` = the
    run's median ``U``.
    """
    t = np.asarray(res.t)
    out = {"t": t}
    u_ref = res.scenario.u_cruise
    u_t = np.asarray(res["u"]) - u_ref
    out["u_tilde"] = u_t
    out["L_su"] = 0.5 * u_t**2
    out["s_psi"] = np.asarray(res["s_psi"])
    out["L_s_psi"] = 0.5 * out["s_psi"] ** 2
    if "ye_hat" in res.signals:
        e1 = np.asarray(res["y_e"]) - np.asarray(res["ye_hat"])
        e2 = np.asarray(res["beta"]) - np.asarray(res["beta_hat"])
        if E0 is None:
            mu2 = float(np.median(res["U"]))
            E0 = st.solve_lyapunov_18(st.eso_A0(lambda1, lambda2, rho1, 1.0 / rho1, mu2))["E0"]
        th1 = sig(e1, rho1)
        out["e1"], out["e2"] = e1, e2
        out["L1"] = E0[0, 0] * th1**2 + 2.0 * E0[0, 1] * th1 * e2 + E0[1, 1] * e2**2
        out["E0"] = E0
    return out


def decrease_profile(t, L, skip=0.0, min_share=0.9):
    """Where a Lyapunov function decreases along a sampled run.

    Parameters
    ----------
    t, L : array_like
        Time (s) and the function's values.
    skip : float
        Initial time left out (s).
    min_share : float
        Share of decreasing samples that counts as "decreases".

    Returns
    -------
    dict
        ``share_decreasing`` (all samples), ``bins`` (decade lower edge ->
        share decreasing, count), ``level`` (the smallest decade edge
        above which every bin decreases in at least ``min_share`` of its
        samples; ``inf`` if none) and ``final_max`` (largest ``L`` over the
        last half of the run).
    """
    t, L = np.asarray(t, dtype=float), np.asarray(L, dtype=float)
    m = t >= skip
    t, L = t[m], L[m]
    dL = np.gradient(L, t)
    dec = dL < 0
    pos = L > 0
    bins = {}
    if np.any(pos):
        lo = math.floor(math.log10(L[pos].min()))
        hi = math.ceil(math.log10(L[pos].max()))
        for k in range(lo, hi):
            sel = (L >= 10.0**k) & (L < 10.0 ** (k + 1))
            if sel.sum() >= 5:
                bins[k] = (float(dec[sel].mean()), int(sel.sum()))
    level = math.inf
    for k in sorted(bins, reverse=True):
        if bins[k][0] >= min_share:
            level = 10.0**k
        else:
            break
    half = t >= 0.5 * (t[0] + t[-1])
    return {
        "share_decreasing": float(dec.mean()),
        "bins": {f"1e{k}": {"share": v[0], "n": v[1]} for k, v in bins.items()},
        "level": level,
        "final_max": float(L[half].max()),
    }


def step_convergence(kind, size, t_final=20.0, dt=1e-3):
    """Measured convergence after a step on the inner loop against the theorems' bounds.

    Parameters
    ----------
    kind : {"surge", "heading"}
        ``surge``: ``u_ref`` steps from 3 m/s by ``size`` (m/s);
        ``heading``: ``psi_d`` steps by ``size`` (rad).

    Returns
    -------
    dict
        Initial error, the measured times to reach 1 % and 0.1 % of it (and
        for the heading the reaching time of ``|s_psi| < 1e-3 |s0|``), the
        bounds.
    """
    from amsv_blocks import heading as hd
    from amsv_blocks import surge as sg
    from amsv_blocks.simulate import simulate

    sys = lz.inner_loop()
    op = lz.trim_inner(sys, drift=False)
    T = np.arange(0.0, t_final + 0.5 * dt, dt)
    U = np.repeat(op["u"][:, None], T.size, axis=1)
    if kind == "surge":
        U[sys.input_labels.index("u_ref")] += size
    elif kind == "heading":
        U[sys.input_labels.index("psi_d")] += size
    else:
        raise ValueError(f"kind must be 'surge' or 'heading', got {kind!r}")
    resp = simulate(sys, T, U, op["x"])

    def first_below(x, tol):
        idx = np.nonzero(np.abs(x) < tol)[0]
        return float(T[idx[0]]) if idx.size else math.inf

    def share_dec(L, t_end):
        sel = (T > 0.0) & (T <= t_end)
        return float((np.gradient(L, T)[sel] < 0).mean()) if sel.sum() > 2 else math.nan

    if kind == "surge":
        e = np.asarray(resp.outputs["u"]) - (3.0 + size)
        p = sg.DEFAULT_PARAMS
        bound = st.surge_convergence_time(e[0], p["k2"], p["rho5"])
        t3 = first_below(e, 1e-3 * abs(e[0]))
        return {"e0": float(e[0]), "t_1pct": first_below(e, 0.01 * abs(e[0])), "t_0.1pct": t3, "bound": bound,
                "L_share_decreasing": share_dec(0.5 * e**2, t3)}  # fmt: skip
    e = np.asarray(resp.outputs["psi"]) - size
    s = np.asarray(resp.outputs["s_psi"])
    p = hd.DEFAULT_PARAMS
    t_reach_bound = abs(s[0]) ** (1.0 - p["rho6"]) / (p["k4"] * (1.0 - p["rho6"]))
    t_slide = st.tsm_reaching_time(e[0], p["a_tsm"], p["b_tsm"], p["p1"], p["q1"])
    t_reach = first_below(s, 1e-3 * abs(s[0]))
    return {"e0": float(e[0]), "s0": float(s[0]), "t_reach_s": t_reach,
            "t_1pct": first_below(e, 0.01 * abs(e[0])), "t_0.1pct": first_below(e, 1e-3 * abs(e[0])),
            "bound_reach": t_reach_bound, "bound_slide": t_slide, "bound": t_reach_bound + t_slide,
            "L_share_decreasing": share_dec(0.5 * s**2, t_reach)}  # fmt: skip


def eso_transient(error_deg=2.0, t_final=5.0, dt=0.01, lambda1=20.0, lambda2=400.0, rho1=0.9):
    """The FT loop of the scenario (waves on) with the sideslip estimate started ``error_deg`` below the true one.

    The paper's text: the estimate is within 0.2 s of the true sideslip
    after an initial 2 deg error. Returns the times at which ``|e2|``
    falls below 10 % and 1 % of the initial error, ``L1`` along the
    transient (its share of decreasing samples until the 1 % time), and the
    bound (27) from the same start with the run's ``mu2`` and ``|beta'|``.
    """
    from amsv_blocks.simulate import simulate
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.run import initial_state, input_signals
    from amsv_blocks.systems.scenario import PAPER_SCENARIO as sc

    loop = build_loop("ft-eso-los", sc.path(), sc.block_params("ft-eso-los"))
    T = np.arange(0.0, t_final + 0.5 * dt, dt)
    X0 = initial_state(loop, "ft-eso-los", sc)
    beta0 = math.atan2(X0.get("vessel.v", 0.0), X0["vessel.u"])
    X0["eso.z2"] = beta0 - math.radians(error_deg)
    resp = simulate(loop, T, U=input_signals(sc, T, sc.seed), X0=X0)
    e1 = np.asarray(resp.outputs["y_e"]) - np.asarray(resp.outputs["ye_hat"])
    e2 = np.asarray(resp.outputs["beta"]) - np.asarray(resp.outputs["beta_hat"])
    mu2 = float(np.min(np.asarray(resp.outputs["U"]) * np.cos(np.asarray(resp.outputs["psi"]) - np.asarray(resp.outputs["gamma_p"]))))
    E0 = st.solve_lyapunov_18(st.eso_A0(lambda1, lambda2, rho1, 1.0 / rho1, mu2))["E0"]
    th1 = sig(e1, rho1)
    L1 = E0[0, 0] * th1**2 + 2.0 * E0[0, 1] * th1 * e2 + E0[1, 1] * e2**2

    def first_below(frac):
        idx = np.nonzero(np.abs(e2) < frac * abs(e2[0]))[0]
        return float(T[idx[0]]) if idx.size else math.inf

    t1pct = first_below(0.01)
    sel = T <= t1pct
    beta2 = float(np.max(np.abs(np.gradient(np.asarray(resp.outputs["beta"]), T))))
    b = st.finite_time_bound_27(lambda1, lambda2, rho1, mu2, beta2, e1[0], e2[0])
    return {"e2_0_deg": float(np.degrees(e2[0])), "t_10pct": first_below(0.1), "t_1pct": t1pct,
            "L1_share_decreasing": float((np.gradient(L1, T)[sel] < 0).mean()) if sel.sum() > 2 else math.nan,
            "e1_max": float(np.max(np.abs(e1))), "case1_entered": bool(np.max(np.abs(e1)) >= b["e1_star"]),
            "bound_t1": b["t1_bound"], "ball_v2": b["v2"], "beta2": beta2, "mu2": mu2}  # fmt: skip


def run_lyapunov(out_dir, quick=False, runs=None):
    """Lyapunov functions along the scenario runs and the step experiments; writes a figure.

    Parameters
    ----------
    runs : dict, optional
        ``guidance -> RunResult`` already simulated (default: simulated here;
        ``quick`` runs 300 s, else the whole scenario).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from amsv_blocks.systems.loops import GUIDANCE_LAWS
    from amsv_blocks.systems.run import run_scenario
    from amsv_blocks.systems.scenario import PAPER_SCENARIO, quick_scenario

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sc = quick_scenario(300.0) if quick else PAPER_SCENARIO
    if runs is None:
        runs = {g: run_scenario(g, sc) for g in (GUIDANCE_LAWS[:1] if quick else GUIDANCE_LAWS)}
    data, sigs = {}, {}
    for g, res in runs.items():
        ls = lyapunov_signals(res)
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
            d["mu"] = st.mu_range(0.9, np.abs(ls["e1"]), res["U"], np.asarray(res["psi"]) - np.asarray(res["gamma_p"]))
            d["beta2"] = float(np.max(np.abs(np.gradient(res["beta"], res.t))))
            d["theta_max_late"] = float(np.max(np.hypot(sig(ls["e1"], 0.9), ls["e2"])[res.t > 0.5 * res.t[-1]]))
        ye = np.asarray(res["y_e"])
        ye0 = float(ye[0])
        band = np.nonzero(np.abs(ye) < res.scenario.settle_fraction * abs(ye0))[0]
        cross = np.nonzero(np.sign(ye) != np.sign(ye0))[0]
        d["ye_first_in_band_s"] = float(res.t[band[0]]) if band.size else math.inf
        d["ye_first_zero_s"] = float(res.t[cross[0]]) if cross.size else math.inf
        if g == "ft-eso-los":
            # Small-angle finite time of (34): y_e' = -U sig^rho2(y_e) / Delta.
            r2, dl, u = res.scenario.rho2, res.scenario.Delta, res.scenario.u_cruise
            d["ye_finite_time_estimate_s"] = abs(ye0) ** (1 - r2) * dl / ((1 - r2) * u)
            d["ye_band_time_estimate_s"] = (abs(ye0) ** (1 - r2) - (res.scenario.settle_fraction * abs(ye0)) ** (1 - r2)) * dl / ((1 - r2) * u)
        data[g] = d
    steps = {
        "surge_step_0p5": step_convergence("surge", 0.5, t_final=10.0 if quick else 20.0),
        "heading_step_10deg": step_convergence("heading", math.radians(10.0), t_final=10.0 if quick else 20.0),
    }
    data["steps"] = steps
    data["eso_transient"] = eso_transient(t_final=3.0 if quick else 5.0)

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
        md[-1] += (f". FT-LOS small-angle estimate of (34) (Delta = {sc.Delta:g}): 5 % band after "
                   f"{d['ye_band_time_estimate_s']:.3g} s, y_e = 0 after {d['ye_finite_time_estimate_s']:.3g} s.")
    if "ft-eso-los" in data and "mu" in data["ft-eso-los"]:
        d = data["ft-eso-los"]
        md += ["", f"FT-ESO-LOS run: mu1 in [{d['mu']['mu1_min']:.3g}, {d['mu']['mu1_max']:.3g}], "
               f"mu2 in [{d['mu']['mu2_min']:.3g}, {d['mu']['mu2_max']:.3g}] m/s, max |beta'| = {d['beta2']:.3g} rad/s, "
               f"|theta| over the second half <= {d['theta_max_late']:.3g}."]  # fmt: skip
    s, h = steps["surge_step_0p5"], steps["heading_step_10deg"]
    et = data["eso_transient"]
    md += ["", f"ESO in the loop (waves on), sideslip estimate started {et['e2_0_deg']:.2f} deg off: |beta - beta_hat| "
           f"below 10 % after {et['t_10pct']:.3g} s, below 1 % after {et['t_1pct']:.3g} s (paper: within 0.2 s); "
           f"L1 decreases in {100 * et['L1_share_decreasing']:.0f} % of the samples until then; |e1| stays below "
           f"{et['e1_max']:.2g} m, so Case 1 of the proof (|e1| >= 0.349 m) is "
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
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.lyapunov", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    print(run_lyapunov(args.out, quick=args.quick)["markdown"])


if __name__ == "__main__":
    main()
