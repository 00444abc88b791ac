"""The paper's Lyapunov functions along simulated closed-loop runs.

* ``L1 = theta^T E0 theta`` (16), ``theta = [sig^rho1(e1), e2]``,
  ``e1 = y_e - z1``, ``e2 = beta - beta_hat`` (true sideslip from the
  vessel), ``E0`` from (18) (``analysis.stability``);
* ``L_su = u_tilde^2 / 2`` (51) with the true surge speed
  ``u_tilde = u - u_ref``;
* ``L_s_psi = s_psi^2 / 2`` (52).

Along a run of the closed loop in waves, ``decrease_profile`` reports
the fraction of time each function decreases, overall and per decade of its
value, and the level below which it stops decreasing reliably (the bounded
region the theorems leave: waves keep exciting the errors there).

Convergence times against the theorems' bounds, on the inner loop (vessel +
FGO + controllers, no waves) after a step (``step_convergence``):

* surge (Theorem 4, (51)): ``u_tilde' = -k2 sig^rho5(u_tilde)`` reaches 0
  at ``|u_tilde0|^(1 - rho5) / (k2 (1 - rho5))``;
* heading (52): ``s_psi' = -k4 sig^rho6(s_psi)`` reaches 0 at
  ``|s0|^(1 - rho6) / (k4 (1 - rho6))``, then ``psi_tilde`` slides to 0 in
  the time after (49) (``analysis.stability.tsm_reaching_time``).

The gains are read from the blocks of the loop that ran (their
``DEFAULT_PARAMS`` and the scenario's overrides). The study
``python -m amsv_blocks.analysis.studies.stability_report`` shows them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from amsv_blocks.utils import sig

from . import stability as st
from .error_dynamics import surge_convergence_time, tsm_reaching_time
from .inner import inner_loop, trim_inner
from .trim import loop_block_params

__all__ = ["lyapunov_signals", "decrease_profile", "step_convergence", "eso_transient"]


def lyapunov_signals(res, E0: np.ndarray | None = None, gains: Mapping | None = None) -> dict:
    """``L1``, ``L_su``, ``L_s_psi`` (and the errors) along a run (``systems.run.RunResult``).

    Parameters
    ----------
    res : RunResult
        A run; ``L1`` needs the ESO (FT loop only: absent otherwise).
    E0 : ndarray, optional
        Lyapunov matrix of (16); default the solution of (18) at
        ``mu1 = 1/rho1``, ``mu2`` = the run's median ``U``.
    gains : Mapping, optional
        ``lambda1``, ``lambda2``, ``rho1``; default the run's (its
        scenario's overrides of the ESO defaults).

    Returns
    -------
    dict
        ``t``, ``u_tilde``, ``L_su``, ``s_psi``, ``L_s_psi`` and, with the
        ESO, ``e1``, ``e2``, ``L1``, ``E0``.
    """
    from amsv_blocks.systems.batch import run_gains

    g = run_gains(res) if gains is None else gains
    lambda1, lambda2, rho1 = g["lambda1"], g["lambda2"], g["rho1"]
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


def step_convergence(kind: str, size: float, t_final: float = 20.0, dt: float = 1e-3, u_cruise: float = 3.0,
                     params: Mapping | None = None) -> dict:  # fmt: skip
    """Measured convergence after a step on the inner loop against the theorems' bounds.

    The exact loop (no smoothing, no waves) from its straight-line trim;
    the bounds use the gains of the loop's own surge and heading blocks.

    Parameters
    ----------
    kind : {"surge", "heading"}
        ``surge``: ``u_ref`` steps from ``u_cruise`` by ``size`` (m/s);
        ``heading``: ``psi_d`` steps by ``size`` (rad).
    size : float
        Step size.
    t_final, dt : float
        Run length and RK4 step (s).
    u_cruise : float
        Surge speed of the trim (m/s).
    params : Mapping, optional
        Parameter overrides of the inner loop (``analysis.inner.inner_loop``).

    Returns
    -------
    dict
        Initial error, the measured times to reach 1 % and 0.1 % of it (and
        for the heading the reaching time of ``|s_psi| < 1e-3 |s0|``), the
        bounds.

    Raises
    ------
    ValueError
        ``kind`` not ``"surge"`` or ``"heading"``.
    """
    from amsv_blocks.simulate import simulate
    from amsv_blocks.systems.spec import time_grid

    if kind not in ("surge", "heading"):
        raise ValueError(f"kind must be 'surge' or 'heading', got {kind!r}")
    sys = inner_loop(params)
    bp = loop_block_params(sys)
    op = trim_inner(sys, u_cruise, drift=False, smoothing=0.0)
    T = time_grid(t_final, dt)
    U = np.repeat(op["u"][:, None], T.size, axis=1)
    U[sys.input_labels.index("u_ref" if kind == "surge" else "psi_d")] += size
    resp = simulate(sys, T, U, op["x"])

    def first_below(x, tol):
        idx = np.nonzero(np.abs(x) < tol)[0]
        return float(T[idx[0]]) if idx.size else math.inf

    def share_dec(L, t_end):
        sel = (T > 0.0) & (T <= t_end)
        return float((np.gradient(L, T)[sel] < 0).mean()) if sel.sum() > 2 else math.nan

    if kind == "surge":
        e = np.asarray(resp.outputs["u"]) - (u_cruise + size)
        p = bp["surge"]
        bound = surge_convergence_time(e[0], p["k2"], p["rho5"])
        t3 = first_below(e, 1e-3 * abs(e[0]))
        return {"e0": float(e[0]), "t_1pct": first_below(e, 0.01 * abs(e[0])), "t_0.1pct": t3, "bound": bound,
                "L_share_decreasing": share_dec(0.5 * e**2, t3)}  # fmt: skip
    e = np.asarray(resp.outputs["psi"]) - size
    s = np.asarray(resp.outputs["s_psi"])
    p = bp["heading"]
    t_reach_bound = abs(s[0]) ** (1.0 - p["rho6"]) / (p["k4"] * (1.0 - p["rho6"]))
    t_slide = tsm_reaching_time(e[0], p["a_tsm"], p["b_tsm"], p["p1"], p["q1"])
    t_reach = first_below(s, 1e-3 * abs(s[0]))
    return {"e0": float(e[0]), "s0": float(s[0]), "t_reach_s": t_reach,
            "t_1pct": first_below(e, 0.01 * abs(e[0])), "t_0.1pct": first_below(e, 1e-3 * abs(e[0])),
            "bound_reach": t_reach_bound, "bound_slide": t_slide, "bound": t_reach_bound + t_slide,
            "L_share_decreasing": share_dec(0.5 * s**2, t_reach)}  # fmt: skip


def eso_transient(scenario=None, error_deg: float = 2.0, t_final: float = 5.0, dt: float = 0.01) -> dict:
    """The FT loop of a scenario (waves on) with the sideslip estimate started ``error_deg`` below the true one.

    The paper's text: the estimate is within 0.2 s of the true sideslip
    after an initial 2 deg error. ``E0`` of (18), ``L1`` and the bound (27)
    use the gains of the loop that ran (the scenario's ESO gains).

    Parameters
    ----------
    scenario : Scenario, optional
        Default ``PAPER_SCENARIO``.
    error_deg : float
        Initial error of the sideslip estimate (deg).
    t_final, dt : float
        Run length and RK4 step (s).

    Returns
    -------
    dict
        The times at which ``|e2|`` falls below 10 % and 1 % of the initial
        error, ``L1``'s share of decreasing samples until the 1 % time, the
        largest ``|e1|`` and whether Case 1 of the proof is entered, the
        bound (27) and the ball (32) from the same start with the run's
        ``mu2`` and ``|beta'|``, and the gains and ``E0`` used.
    """
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.run import run
    from amsv_blocks.systems.spec import RunSpec
    from amsv_blocks.systems.scenario import PAPER_SCENARIO

    sc = PAPER_SCENARIO if scenario is None else scenario
    loop = build_loop("ft-eso-los", sc.path(), sc.block_params("ft-eso-los"), **sc.loop_options())
    eso = loop_block_params(loop)["eso"]
    lambda1, lambda2, rho1 = eso["lambda1"], eso["lambda2"], eso["rho1"]
    beta0 = math.atan2(sc.initial_sway(), sc.u_cruise)  # the ship's start: u_cruise, the scenario's sway
    resp = run(RunSpec("ft-eso-los", sc, step=dt, t_final=t_final,
                       start={"eso.z2": beta0 - math.radians(error_deg)}))
    T = resp.t
    e1 = np.asarray(resp["y_e"]) - np.asarray(resp["ye_hat"])
    e2 = np.asarray(resp["beta"]) - np.asarray(resp["beta_hat"])
    mu2 = float(np.min(np.asarray(resp["U"]) * np.cos(np.asarray(resp["psi"]) - np.asarray(resp["gamma_p"]))))
    E0 = st.solve_lyapunov_18(st.eso_A0(lambda1, lambda2, rho1, 1.0 / rho1, mu2))["E0"]
    th1 = sig(e1, rho1)
    L1 = E0[0, 0] * th1**2 + 2.0 * E0[0, 1] * th1 * e2 + E0[1, 1] * e2**2

    def first_below(frac):
        idx = np.nonzero(np.abs(e2) < frac * abs(e2[0]))[0]
        return float(T[idx[0]]) if idx.size else math.inf

    t1pct = first_below(0.01)
    sel = T <= t1pct
    beta2 = float(np.max(np.abs(np.gradient(np.asarray(resp["beta"]), T))))
    b = st.finite_time_bound_27(lambda1, lambda2, rho1, mu2, beta2, e1[0], e2[0])
    return {"e2_0_deg": float(np.degrees(e2[0])), "t_10pct": first_below(0.1), "t_1pct": t1pct,
            "L1_share_decreasing": float((np.gradient(L1, T)[sel] < 0).mean()) if sel.sum() > 2 else math.nan,
            "e1_max": float(np.max(np.abs(e1))), "case1_entered": bool(np.max(np.abs(e1)) >= b["e1_star"]),
            "bound_t1": b["t1_bound"], "ball_v2": b["v2"], "beta2": beta2, "mu2": mu2,
            "gains": {"lambda1": lambda1, "lambda2": lambda2, "rho1": rho1}, "E0": E0}  # fmt: skip
