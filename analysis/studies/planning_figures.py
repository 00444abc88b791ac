"""The paper's planned path (Figure 1a) and its heading and curvature (Figure 4).

The five target poses of Section 6.1 are planned with Algorithm 1
(``amsv_blocks.planning.plan_path``, default joint distance ``K``) and
drawn like the paper: the path in green, the targets as red circles with
blue heading arrows; the joint points of steps 7 and 9 as grey dots. The
second figure shows the heading (deg) and the curvature (1/m) along the arc
length with the targets marked: both are continuous (G2).

Writes ``planning_fig1a.png``, ``planning_fig4.png``,
``planning_methods.png`` (Algorithm 1 against one spiral per leg,
``method="direct"``: path and curvature) and ``planning_figures.json`` (path
length, peak curvature, the worst target miss, planning time; the same for
spiral orders 4 and 5 and for the direct method).

Run ``python -m amsv_blocks.analysis.studies.planning_figures --out results/``.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import time

import numpy as np

from amsv_blocks.planning import DEFAULT_K, PAPER_POSES, plan_path

__all__ = ["make_planning_figures", "path_numbers"]


def path_numbers(path, poses) -> dict:
    """Length, curvature extremes, cost and the worst miss of the target poses.

    Parameters
    ----------
    path : ReferencePath
        The planned path.
    poses : ndarray
        Its target poses.

    Returns
    -------
    dict
        Length, cost, curvature and pose errors.
    """
    miss_pos, miss_th = 0.0, 0.0
    for s, pose in zip(path.targets_s, poses):
        x, y, th, _ = path.evaluate(s)
        miss_pos = max(miss_pos, math.hypot(x - pose[0], y - pose[1]))
        miss_th = max(miss_th, abs(math.remainder(th - pose[2], 2.0 * math.pi)))
    kmax = path.max_abs_kappa()
    straight = sum(sg.length for sg in path.segments if sg.kind == "straight")
    return {
        "length_m": path.length,
        "straight_length_m": straight,
        "max_abs_kappa_per_m": kmax,
        "min_turn_radius_m": 1.0 / kmax if kmax > 0 else math.inf,
        "cost_J_per_m": path.cost(),
        "n_segments": len(path.segments),
        "max_target_miss_m": miss_pos,
        "max_target_heading_miss_rad": miss_th,
    }


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def make_planning_figures(out_dir, K: float = DEFAULT_K, repeats: int = 7) -> dict:
    """Plan the paper's poses and write Figures 1a and 4.

    Parameters
    ----------
    out_dir : str or path
        Output folder (created if missing).
    K : float
        Joint distance per radian (m/rad).
    repeats : int
        Timing repeats of the planner (median reported).

    Returns
    -------
    dict
        ``figure_1a``, ``figure_4``, ``figure_methods``, ``json`` (file
        paths) and the numbers: ``length_m``, ``straight_length_m``,
        ``max_abs_kappa_per_m``, ``min_turn_radius_m``, ``cost_J_per_m``,
        ``max_target_miss_m``, ``plan_time_ms``, ``K_m_per_rad``, and the same
        per spiral order (``orders["4"]``, ``orders["5"]``) and for
        ``direct``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    poses = np.array(PAPER_POSES)
    path = plan_path(poses, K)
    result = {"K_m_per_rad": K, **path_numbers(path, poses)}
    result["plan_time_ms"] = 1e3 * _median_time(lambda: plan_path(poses, K), repeats)
    result["orders"] = {}
    for order in (4, 5):
        p_n = plan_path(poses, K, order=order)
        nums = path_numbers(p_n, poses)
        nums["plan_time_ms"] = 1e3 * _median_time(lambda: plan_path(poses, K, order=order), max(1, repeats // 3))
        result["orders"][str(order)] = nums
    direct = plan_path(poses, method="direct")
    result["direct"] = path_numbers(direct, poses)
    result["direct"]["plan_time_ms"] = 1e3 * _median_time(lambda: plan_path(poses, method="direct"), repeats)

    # Figure 1a: the path through the targets.
    fig, ax = plt.subplots(figsize=(8, 5.5))
    path.plot(ax=ax, ds=2.0)
    names = ["start", "point 1", "point 2", "point 3", "end"]
    for (x, y, *_), name in zip(poses, names):
        ax.annotate(name, (x, y), textcoords="offset points", xytext=(8, -14), fontsize=9)
    ax.set_title(f"Planned path through the five targets (Algorithm 1, K = {K:g} m/rad, "
                 f"length {path.length:.0f} m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower center", fontsize=8)
    f1 = out / "planning_fig1a.png"
    fig.tight_layout()
    fig.savefig(f1, dpi=150)
    plt.close(fig)

    # Figure 4: heading and curvature along the path.
    s, _, _, th, ka = path.sample(1.0)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    a1.plot(s, np.degrees(th), color="tab:green")
    a1.set_ylabel("heading gamma_p (deg)")
    a2.plot(s, ka, color="tab:purple")
    a2.set_ylabel("curvature kappa_p (1/m)")
    a2.set_xlabel("arc length s (m)")
    for axis in (a1, a2):
        for st in path.targets_s:
            axis.axvline(st, color="tab:red", lw=0.8, ls="--")
        axis.grid(True, alpha=0.3)
    for st, pose in zip(path.targets_s, poses):
        a1.plot(st, math.degrees(path.evaluate(st)[2]), "o", mfc="none", mec="tab:red")
        a2.plot(st, pose[3], "o", mfc="none", mec="tab:red")
    a1.set_title("Heading and curvature along the planned path (targets dashed)")
    f4 = out / "planning_fig4.png"
    fig.tight_layout()
    fig.savefig(f4, dpi=150)
    plt.close(fig)

    # Algorithm 1 against one spiral per leg.
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [1.3, 1]})
    path.plot(ax=a1, ds=2.0, label="Algorithm 1")
    direct.plot(ax=a1, ds=2.0, show_joints=False, color="tab:orange", ls="--", label='one spiral per leg ("direct")')
    a1.legend(loc="lower center", fontsize=8)
    a1.grid(True, alpha=0.3)
    for p_, lab, col in ((path, "Algorithm 1", "tab:green"), (direct, "direct", "tab:orange")):
        s_, _, _, _, k_ = p_.sample(2.0)
        a2.plot(s_ / p_.length, k_, color=col,
                label=f"{lab}: min radius {1 / p_.max_abs_kappa():.0f} m, J = {p_.cost():.4f} 1/m")
    a2.set_xlabel("s / length")
    a2.set_ylabel("curvature (1/m)")
    a2.grid(True, alpha=0.3)
    a2.legend(fontsize=8)
    fig.suptitle("Chord joints (Algorithm 1) make S-bends; one spiral per leg turns less")
    fm = out / "planning_methods.png"
    fig.tight_layout()
    fig.savefig(fm, dpi=130)
    plt.close(fig)

    fj = out / "planning_figures.json"
    result.update({"figure_1a": str(f1), "figure_4": str(f4), "figure_methods": str(fm), "json": str(fj)})
    fj.write_text(json.dumps(result, indent=2))
    return result


def main(argv=None):
    ap = argparse.ArgumentParser(description="The paper's planned path (Figure 1a) and heading/curvature (Figure 4).")
    ap.add_argument("--out", default="results", help="output folder (default: results)")
    ap.add_argument("--K", type=float, default=DEFAULT_K,
                    help=f"joint distance per radian, m/rad (default {DEFAULT_K:g})")
    args = ap.parse_args(argv)
    res = make_planning_figures(args.out, K=args.K)
    print(f"path length {res['length_m']:.1f} m ({res['straight_length_m']:.1f} m straight), "
          f"peak curvature {res['max_abs_kappa_per_m']:.5f} 1/m (radius {res['min_turn_radius_m']:.0f} m), "
          f"worst target miss {res['max_target_miss_m']:.2e} m, planned in {res['plan_time_ms']:.2f} ms")
    for order, nums in res["orders"].items():
        print(f"  order {order}: length {nums['length_m']:.1f} m, J {nums['cost_J_per_m']:.5f} 1/m "
              f"(cubic {res['cost_J_per_m']:.5f}), radius {nums['min_turn_radius_m']:.0f} m, "
              f"{nums['plan_time_ms']:.1f} ms")
    d = res["direct"]
    print(f"  one spiral per leg: length {d['length_m']:.1f} m, J {d['cost_J_per_m']:.5f} 1/m, "
          f"radius {d['min_turn_radius_m']:.0f} m, {d['plan_time_ms']:.2f} ms")
    print(f"wrote {res['figure_1a']}, {res['figure_4']}, {res['figure_methods']}, {res['json']}")


if __name__ == "__main__":
    main()
