"""Report section: operating points and linearisations of the three loops.

The loops (FT-ESO-LOS, ALOS, ILOS with the scenario's parameters) are
trimmed with ``amsv_blocks.analysis.operating_point`` on a straight line
(path point 1000 m) and in a steady turn of the planned path's largest
curvature (the arc point where the tangent points along +y), linearised
with ``amsv_blocks.analysis.linearize_loop`` (the blocks' smoothing
widths, factor 1) and read with ``amsv_blocks.analysis.loop_eigenvalues``.
Then the consequences of the smoothing: the eigenvalues against the factor
on the widths, the exact loop against the forward-difference step, and the
switching terms' share of the Jacobian.

``run_linearise(out_dir, quick)`` returns ``files``, ``data``, ``markdown``
and ``loops`` (guidance -> {kind: (loop, op, lin)}, for the frequency section);
``python -m amsv_blocks.analysis.studies.linearise --out results/`` writes
``linearise.json`` and the sweep figure.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib

from amsv_blocks.analysis import (
    arc_path,
    eps_sweep,
    linearize_loop,
    loop_eigenvalues,
    operating_point,
    smoothing_params,
    straight_path,
    width_sweep,
)
from amsv_blocks.analysis.inner import sgn_contribution
from amsv_blocks.systems.loops import GUIDANCE_LAWS, build_loop
from amsv_blocks.systems.scenario import PAPER_SCENARIO

__all__ = ["STRAIGHT_S_M", "trim_points", "run_linearise", "main"]

#: Path point of the straight-line operating point (m).
STRAIGHT_S_M = 1000.0


def trim_points(kappa: float) -> dict:
    """``kind -> (path, s)``: the straight line and the arc of curvature ``kappa``.

    Parameters
    ----------
    kappa : float
        Curvature of the turn (1/m).

    Returns
    -------
    dict
        ``{"straight": (path, s), "turn": (path, s)}``.
    """
    return {"straight": (straight_path(), STRAIGHT_S_M), "turn": (arc_path(kappa), 0.5 * math.pi / kappa)}


def _cplx(z):
    return [float(z.real), float(z.imag)]


def run_linearise(out_dir, quick=False, scenario=None):
    """Trim and linearise the three loops (straight and turn); the sweeps; the figure.

    Parameters
    ----------
    out_dir : path
        Output folder.
    quick : bool
        Fewer sweep points.
    scenario : Scenario, optional
        Default ``PAPER_SCENARIO``.

    Returns
    -------
    dict
        ``files``, ``data``, ``markdown``, ``loops``.
    """
    sc = PAPER_SCENARIO if scenario is None else scenario
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    u_c = sc.u_cruise
    kappa = float(sc.path().max_abs_kappa())
    points = trim_points(kappa)
    data, loops = {}, {}
    widths = None
    rows = []
    for g in GUIDANCE_LAWS:
        loops[g], data[g] = {}, {}
        for kind, (path, s) in points.items():
            sys = build_loop(g, path, sc.block_params(g))
            widths = widths or smoothing_params(sys, 1.0)
            op = operating_point(sys, path, s, u_c)
            lin = linearize_loop(sys, op)
            ev = loop_eigenvalues(lin, op)
            loops[g][kind] = (sys, op, lin)
            data[g][kind] = {
                "trim_residual": op["residual"],
                "y_e": op["outputs"]["y_e"],
                "beta_deg": math.degrees(op["outputs"]["beta"]),
                "beta_hat_deg": math.degrees(op["outputs"]["beta_hat"]),
                "max_real_eig": ev["max_real_eig"],
                "symmetry_eig": _cplx(ev["symmetry_eig"]),
                "max_real_mode": _cplx(ev["max_real_mode"]),
                "max_real_mode_state": ev["max_real_mode_state"],
                "fastest": _cplx(ev["fastest"]),
                "eigs": [_cplx(z) for z in sorted(ev["eigs"], key=lambda z: z.real)],
                "states": list(lin.state_labels),
            }
            m = ev["max_real_mode"]
            rows.append(
                f"| {g} | {kind} | {op['residual']:.1e} | {abs(ev['symmetry_eig']):.1e} | {ev['max_real_eig']:.4g} | "
                f"{m.real:.3g}{m.imag:+.3g}j, {ev['max_real_mode_state']} | {abs(ev['fastest']):.3g} |"
            )
    md = [
        f"Operating points: straight line at u_ref = {u_c:g} m/s with the mean drift loads, and a steady turn "
        f"of the planned path's largest curvature kappa = {kappa:.4g} 1/m (radius {1 / kappa:.0f} m). "
        f"Smoothing widths (block parameters, factor 1) {widths} (see the treatment of the non-smooth terms).",
        "",
        "| loop | point | trim residual | symmetry eig | max Re eig (others) | least-damped mode, main state | fastest |",
        "|---|---|---|---|---|---|---|",
        *rows,
    ]
    factors = (1e-2, 1.0) if quick else (1e-3, 1e-2, 1e-1, 1.0, 10.0)
    line, s_line = points["straight"]
    sweep = {g: width_sweep(build_loop(g, line, sc.block_params(g)), line, s_line, u_c, factors)
             for g in (GUIDANCE_LAWS[:1] if quick else GUIDANCE_LAWS)}  # fmt: skip
    ft = build_loop("ft-eso-los", line, sc.block_params("ft-eso-los"))
    exact = operating_point(ft, line, s_line, u_c, smoothing=0.0)
    eps_rows = eps_sweep(ft, exact, (1e-4, 1e-6) if quick else (1e-4, 1e-6, 1e-8))
    sgn_rel = sgn_contribution(u_c)
    data["width_sweep"] = {g: [{k: (_cplx(v) if isinstance(v, complex) else v) for k, v in r.items()} for r in rows_]
                           for g, rows_ in sweep.items()}  # fmt: skip
    data["eps_sweep_exact"] = [{k: (_cplx(v) if isinstance(v, complex) else v) for k, v in r.items()} for r in eps_rows]
    data["sgn_relative_jacobian_change"] = sgn_rel
    md += ["", "Consequence of the smoothing width (common factor on all widths), straight line:", "",
           "| loop | factor | max Re eig | fastest |eig| |", "|---|---|---|---|"]  # fmt: skip
    for g, rows_ in sweep.items():
        md += [f"| {g} | {r['factor']:g} | {r['max_real_eig']:.4g} | {abs(r['fastest']):.4g} |" for r in rows_]
    md += ["", "Exact terms (smoothing 0), FT-ESO-LOS loop, against the forward-difference step of `linearize`:", "",
           "| eps | max Re eig | fastest |eig| |", "|---|---|---|"]  # fmt: skip
    md += [f"| {r['eps']:g} | {r['max_real_eig']:.4g} | {abs(r['fastest']):.4g} |" for r in eps_rows]
    md += ["", f"Switching terms k3 sgn, k5 sgn: removing them changes the inner loop's A by {sgn_rel:.1e} (relative)."]
    fig = _plot_sweep(out / "linearise_width_sweep.png", sweep)
    md += ["", f"![eigenvalues vs smoothing width]({fig.name})"]
    return {"files": [str(fig)], "data": data, "markdown": "\n".join(md), "loops": loops}


def _plot_sweep(path, sweep):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
    for g, rows in sweep.items():
        f = [r["factor"] for r in rows]
        axes[0].semilogx(f, [r["max_real_eig"] for r in rows], "o-", label=g)
        axes[1].loglog(f, [abs(r["fastest"]) for r in rows], "o-", label=g)
    axes[0].set_ylabel("max Re eig, symmetry mode excluded (1/s)")
    axes[1].set_ylabel("|fastest eigenvalue| (1/s)")
    for ax in axes:
        ax.set_xlabel("factor on the smoothing widths")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv=None):
    """Command line: ``--out DIR [--quick]``.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).
    """
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.studies.linearise", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    res = run_linearise(args.out, quick=args.quick)
    print(res["markdown"])
    pathlib.Path(args.out, "linearise.json").write_text(json.dumps(res["data"], indent=1, default=str))


if __name__ == "__main__":
    main()
