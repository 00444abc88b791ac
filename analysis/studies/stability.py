"""Report section: the ESO's Theorem 1 and the subsystems' error dynamics, with the scenario's gains.

Computed by ``amsv_blocks.analysis.stability`` (``A0`` Hurwitz over the
``mu`` box of the FT run, (18) with ``control.lyap``, common Lyapunov
functions, the bound (27), the ``A0`` gain map) and
``amsv_blocks.analysis.error_dynamics``; this module writes the gain map
and the section. The gains are the scenario's (its overrides of the blocks'
defaults), read with ``amsv_blocks.systems.batch.scenario_gains``.

``python -m amsv_blocks.analysis.studies.stability --out results/ [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib

import numpy as np

from amsv_blocks.analysis.error_dynamics import error_dynamics_eigenvalues, surge_convergence_time, tsm_reaching_time
from amsv_blocks.analysis.common_lyapunov import (
    common_lyapunov_check,
    cqlf_exists,
    cqlf_kappa_threshold,
    find_common_lyapunov,
    max_mu1_ratio,
)
from amsv_blocks.analysis.stability import a0_hurwitz_check, eso_A0, finite_time_bound_27, gain_map, simulate_eso_error
from amsv_blocks.systems.batch import scenario_gains
from amsv_blocks.systems.scenario import PAPER_SCENARIO

__all__ = ["plot_gain_map", "run_stability", "main"]


def plot_gain_map(path, rho1, mu1_range, mu2_range, paper, n_grid=61):
    """Figure: where ``A0`` is Hurwitz in the ``(lambda1, lambda2)`` plane.

    Two panels: the ship moving forward (``mu2`` of the run) and the same
    gains with ``mu2`` extended to negative values (heading more than
    90 deg off the path tangent), where ``A0`` loses the Hurwitz property.

    Parameters
    ----------
    path : str or pathlib.Path
        Figure file.
    rho1 : float
        ESO exponent.
    mu1_range : (float, float)
        Range of ``mu1``.
    mu2_range : (float, float)
        Range of ``mu2`` (m/s).
    paper : (float, float)
        The scenario's ``(lambda1, lambda2)`` (marked; ``lambda2`` held in the third panel).
    n_grid : int
        Grid points per axis.

    Returns
    -------
    pathlib.Path
        The figure's path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    l1s = np.linspace(-10.0, 50.0, n_grid)
    l2s = np.linspace(-200.0, 1000.0, n_grid)
    panels = [
        (f"Hurwitz: mu2 in [{mu2_range[0]:.2f}, {mu2_range[1]:.2f}] m/s (the run)", mu2_range),
        ("Hurwitz: mu2 in [-0.5, 3.1] m/s (incl. |N| > 90 deg)", (-0.5, max(3.1, mu2_range[1]))),
    ]
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.6), constrained_layout=True)
    for ax, (title, m2r) in zip(axes[:2], panels):
        Z = gain_map(l1s, l2s, rho1, mu1_range, m2r, n=7)
        lim = np.nanmax(np.abs(Z))
        pc = ax.pcolormesh(l1s, l2s, np.sign(Z) * np.log10(1 + np.abs(Z)), cmap="RdBu_r", shading="auto",
                           vmin=-math.log10(1 + lim), vmax=math.log10(1 + lim))  # fmt: skip
        ax.contour(l1s, l2s, Z, levels=[0.0], colors="k", linewidths=1.5)
        ax.plot(*paper, "k*", ms=12, label=f"paper ({paper[0]:g}, {paper[1]:g})")
        ax.set_xlabel("lambda1")
        ax.set_ylabel("lambda2")
        ax.set_title(title, fontsize=9)
        ax.legend(loc="upper left", fontsize=8)
    fig.colorbar(pc, ax=axes[:2], label="sign * log10(1 + |max Re eig A0|) (blue: Hurwitz)", shrink=0.9)
    # Third panel: where one quadratic Lyapunov function (16) covers the mu1 range.
    m2 = float(mu2_range[0])
    kap = np.geomspace(1e-3, 1e2, 121)
    l2 = paper[1]  # the ratio depends on kappa only: lambda2 held at the scenario's
    ratios = np.array([max_mu1_ratio(math.sqrt(k * m2 * l2), l2, rho1, m2) for k in kap])
    logr = np.log10(np.where(np.isfinite(ratios), ratios, 1e4))
    L1p, L2p = np.meshgrid(np.linspace(0.5, 50.0, n_grid), np.linspace(10.0, 1000.0, n_grid))
    R = np.interp(np.log10(L1p**2 / (L2p * m2)), np.log10(kap), logr)
    ax = axes[2]
    pc3 = ax.pcolormesh(L1p, L2p, R, cmap="viridis", shading="auto", vmin=0, vmax=4)
    run_ratio = float(mu1_range[1]) / float(mu1_range[0])
    full_ratio = 30.0 ** (1.0 - rho1) / 1e-6 ** (1.0 - rho1)
    cs = ax.contour(L1p, L2p, R, levels=sorted({math.log10(run_ratio), math.log10(full_ratio)}), colors=["w", "r"])
    ax.clabel(cs, fmt={cs.levels[0]: "run's mu1 range", **({cs.levels[1]: "|e1| 1e-6..30 m"} if len(cs.levels) > 1 else {})},
              fontsize=7)  # fmt: skip
    ax.plot(*paper, "k*", ms=12)
    ax.set_xlabel("lambda1")
    ax.set_ylabel("lambda2")
    ax.set_title(f"log10 of the largest mu1_max/mu1_min with a common E0 (mu2 = {m2:.2f});\n"
                 "a common quadratic L1 exists to the right of a line", fontsize=9)  # fmt: skip
    fig.colorbar(pc3, ax=axes[2], label="log10 max mu1 ratio (4 = unbounded)")
    fig.suptitle(f"A0 of (17), worst case over mu1 in [{mu1_range[0]:.2f}, {mu1_range[1]:.2f}], rho1 = {rho1}")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _c(z):
    return [float(z.real), float(z.imag)]


def run_stability(out_dir, mu=None, beta2=None, quick=False, scenario=None):
    """All the checks of this module with the paper's gains; writes the gain map.

    Parameters
    ----------
    out_dir : path
        Output folder.
    mu : dict, optional
        ``mu_range`` of a simulated run (default: ``|e1|`` from 1e-6 m to
        30 m, ``U`` 2.5-3.1 m/s, ``|N| <= 30 deg``).
    beta2 : float, optional
        Bound on ``|beta'|`` of the run (rad/s; default 1e-3).
    quick : bool
        Coarser gain map.
    scenario : Scenario, optional
        The scenario (default ``PAPER_SCENARIO``).

    Returns
    -------
    dict
        ``files``, ``data``, ``markdown`` (as a report stage).
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    p = scenario_gains(PAPER_SCENARIO if scenario is None else scenario)
    l1, l2, rho1 = p["lambda1"], p["lambda2"], p["rho1"]
    if mu is None:
        mu = {"mu1_min": 30.0 ** (rho1 - 1.0), "mu1_max": 1e-6 ** (rho1 - 1.0),
              "mu2_min": 2.5 * math.cos(math.radians(30.0)), "mu2_max": 3.1}  # fmt: skip
    beta2 = 1e-3 if beta2 is None else float(beta2)
    m1r, m2r = (mu["mu1_min"], mu["mu1_max"]), (mu["mu2_min"], mu["mu2_max"])
    hw = a0_hurwitz_check(l1, l2, rho1, m1r, m2r)
    ft = finite_time_bound_27(l1, l2, rho1, m2r[0], beta2, e1_0=5.0, e2_0=math.radians(2.0))
    com = common_lyapunov_check(ft["E0"], l1, l2, rho1, m1r, m2r)
    verts = [eso_A0(l1, l2, rho1, a, b) for a in m1r for b in m2r]
    cq = {
        "exists_shorten_narendra": bool(all(cqlf_exists(verts[0 + j], verts[2 + j]) for j in (0, 1))),
        "max_mu1_ratio": {f"{m2:.3g}": max_mu1_ratio(l1, l2, rho1, m2) for m2 in m2r},
        "mu1_ratio_of_box": m1r[1] / m1r[0],
    }
    _E, cq["best_search_max_eig"] = find_common_lyapunov(verts, n_starts=4 if quick else 12)
    cq["kappa_paper"] = l1**2 / (l2 * m2r[0])
    cq["kappa_threshold"] = cqlf_kappa_threshold(rho1, l2, m2r[0])
    # Measured time to leave Case 1 from the same start (beta' = 0 in the run).
    t, e1, e2 = simulate_eso_error(l1, l2, rho1, m2r[0], 5.0, math.radians(2.0), t_final=2.0 if quick else 5.0)
    th = np.hypot(np.sign(e1) * np.abs(e1) ** rho1, e2)
    inside = np.nonzero(th < ft["theta_star"])[0]
    t1_meas = float(t[inside[0]]) if inside.size else math.inf
    below = {tol: (float(t[np.argmax(th < tol)]) if np.any(th < tol) else math.inf) for tol in (1e-3, 1e-6)}
    ft0 = finite_time_bound_27(l1, l2, rho1, m2r[0], 0.0, e1_0=5.0, e2_0=math.radians(2.0))
    fig = plot_gain_map(out / "a0_gain_map.png", rho1, m1r, m2r, (l1, l2), n_grid=31 if quick else 61)
    eig = error_dynamics_eigenvalues(p, speed=m2r[1])
    data = {
        "a0": {k: v for k, v in hw.items()},
        "lyap_18": {"E0": ft["E0"].tolist(), "residual": ft["lyap_residual"], "E0_eigs": np.linalg.eigvalsh(ft["E0"]).tolist()},
        "common_lyapunov": com,
        "cqlf": cq,
        "bound_27": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in ft.items() if k != "E0"},
        "bound_27_beta2_0": {"t1_bound": ft0["t1_bound"], "rho_bar1": ft0["rho_bar1"]},
        "beta2": beta2,
        "eso_error_run": {"e1_0": 5.0, "e2_0_deg": 2.0, "t1_measured": t1_meas,
                          "t_theta_below_1e-3": below[1e-3], "t_theta_below_1e-6": below[1e-6]},  # fmt: skip
        "error_dynamics_eigs": {k: [_c(z) for z in v] for k, v in eig.items()},
        "tsm_reaching_time_10deg": tsm_reaching_time(math.radians(10.0), p["a_tsm"], p["b_tsm"], p["p1"], p["q1"]),
        "surge_time_0p5": surge_convergence_time(0.5, p["k2"], p["rho5"]),
    }
    md = [
        f"ESO gains lambda1 = {l1:g}, lambda2 = {l2:g}, rho1 = {rho1:g}; mu1 in [{m1r[0]:.3g}, {m1r[1]:.3g}], "
        f"mu2 = U cos N in [{m2r[0]:.3g}, {m2r[1]:.3g}] m/s.",
        "",
        f"* A0 of (17) Hurwitz over that box: **{hw['hurwitz']}** (worst max Re eig {hw['max_real_eig']:.3g} 1/s "
        f"at mu1 = {hw['worst_mu1']:.3g}, mu2 = {hw['worst_mu2']:.3g}; least damping {hw['min_damping']:.3f}).",
        f"* Lyapunov equation (18) with P_d = I at mu1 = 1/rho1: E0 eigenvalues "
        f"{', '.join(f'{v:.4g}' for v in np.linalg.eigvalsh(ft['E0']))}, relative residual {ft['lyap_residual']:.1e}.",
        f"* The same E0 for the whole mu box (what the proof needs): max eig of A0^T E0 + E0 A0 = "
        f"{com['max_eig']:.3g} -> common Lyapunov matrix: **{com['common']}**.",
        f"* Does *any* common quadratic Lyapunov matrix exist on that box? Shorten-Narendra test: "
        f"**{cq['exists_shorten_narendra']}**; it exists only while mu1_max / mu1_min < "
        f"{min(cq['max_mu1_ratio'].values()):.3g} (the box has {cq['mu1_ratio_of_box']:.3g}, i.e. |e1| over "
        f"{cq['mu1_ratio_of_box'] ** (1 / (1 - rho1)):.2g}x); numerical search: best max eig {cq['best_search_max_eig']:.3g} "
        f"(trace-1 E). The ratio depends on the gains only through kappa = lambda1^2 / (lambda2 mu2) "
        f"(paper: {cq['kappa_paper']:.3g}); from kappa = {cq['kappa_threshold']:.3g} on, (16) serves any |e1| range.",
        f"* Paper's step (23) over Case 1: min ratio lambda_min(P_d(mu1)) / (2 rho1 mu1 sigma_min(A2) sigma_min(E0)) = "
        f"{ft['step23_ratio_min']:.3g} (holds: {ft['step23_holds']}).",
        f"* Bound (27) from e1 = 5 m, e2 = 2 deg, beta2 = {beta2:g} rad/s: v1 = {ft['v1']:.3f}, "
        f"rho_bar1 = {ft['rho_bar1']:.3g}, Gamma1 = {ft['Gamma1']:.3g}, t1 <= {ft['t1_bound']:.3g} s "
        f"(beta2 = 0: {ft0['t1_bound']:.3g} s); measured time to |theta| < {ft['theta_star']:.3f} "
        f"(Case 2, |e1| < {ft['e1_star']:.3f} m): {t1_meas:.3g} s; |theta| < 1e-6 after {below[1e-6]:.3g} s.",
        f"* Ultimate ball (32): |theta| <= v2 = {ft['v2']:.3g}.",
        "",
        "Subsystem error dynamics, exponents set to 1 (eigenvalues, 1/s):",
        "",
        "| subsystem | eigenvalues |",
        "|---|---|",
    ]
    md += [f"| {k} | {', '.join(f'{z.real:.4g}{z.imag:+.4g}j' for z in v)} |" for k, v in eig.items()]
    md += ["", f"![A0 gain map]({fig.name})"]
    return {"files": [str(fig)], "data": data, "markdown": "\n".join(md)}


def main(argv=None):
    """Command line of the study (``--help`` lists the options).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).
    """
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.studies.stability", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    res = run_stability(args.out, quick=args.quick)
    print(res["markdown"])
    print(json.dumps(res["data"]["a0"], indent=1))


if __name__ == "__main__":
    main()
