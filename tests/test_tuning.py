"""Tuning protocol: the cost, divergence and (10) penalties, recovery of known gains on a toy loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm, solve_continuous_lyapunov

from amsv_blocks.analysis import tuning
from amsv_blocks.simulate import SimulationDiverged

H, T_END = 0.02, 80.0
SPEC = tuning.CostSpec(w=1.0, tau_r_scale=1.0)


def toy_run(gains, seed):
    """x'' = u, u = -(kp x + kd x'), x(0) from the seed, sampled exactly (matrix exponential)."""
    kp, kd = gains["kp"], gains["kd"]
    A = np.array([[0.0, 1.0], [-kp, -kd]])
    phi = expm(A * H)
    n = int(round(T_END / H)) + 1
    X = np.empty((n, 2))
    X[0] = [0.5 + np.random.default_rng(seed).uniform(), 0.0]
    for k in range(1, n):
        X[k] = phi @ X[k - 1]
    t = np.arange(n) * H
    return {"t": t, "y_e": X[:, 0], "tau_r": -(kp * X[:, 0] + kd * X[:, 1]),
            "psi": np.zeros(n), "gamma_p": np.zeros(n)}


def analytic_cost(kp, kd, c=1.0):
    """sqrt(int x^2) + c sqrt(int u^2) for x(0) = 1 by Lyapunov equations (T -> inf)."""
    A = np.array([[0.0, 1.0], [-kp, -kd]])
    K = np.array([[kp, kd]])
    px = solve_continuous_lyapunov(A.T, -np.diag([1.0, 0.0]))
    pu = solve_continuous_lyapunov(A.T, -(K.T @ K))
    return math.sqrt(px[0, 0]) + c * math.sqrt(pu[0, 0])


def test_cost_terms_on_a_known_signal():
    t = np.linspace(0.0, 10.0, 10001)
    sig = {"t": t, "y_e": 2.0 * np.sin(t), "tau_r": np.full_like(t, 3.9e6),
           "psi": np.where(t < 2.5, 0.0, 1.2), "gamma_p": np.zeros_like(t)}
    terms = tuning.cost_terms(sig, tuning.CostSpec(w=2.0))
    assert terms["ye_rms_m"] == pytest.approx(math.sqrt(2.0) * math.sqrt(1 - math.sin(20) / 20), rel=1e-3)
    assert terms["effort"] == pytest.approx(0.5)
    assert terms["f_10"] == pytest.approx(0.75, abs=1e-3)  # 1.2 rad > 60 deg from t = 2.5 s
    assert terms["cost"] == pytest.approx(terms["ye_rms_m"] + 2.0 * 0.5 + 100.0 * terms["f_10"])
    # wrapped: psi - gamma_p of 2 pi is no violation
    sig2 = {**sig, "psi": np.full_like(t, 2 * math.pi)}
    assert tuning.cost_terms(sig2)["f_10"] == 0.0


def test_divergence_is_penalised_not_raised():
    def boom(gains, seed):
        raise SimulationDiverged(12.0, "y_e", 1e4, "guard")

    terms = tuning.run_cost(boom, {"kp": 1.0}, 1, SPEC)
    assert terms["diverged"] and terms["cost"] == SPEC.penalty_diverged
    nan_run = tuning.run_cost(lambda g, s: {"t": [0, 1], "y_e": [0, np.nan], "tau_r": [0, 0]}, {}, 1, SPEC)
    assert nan_run["diverged"]


def test_optimizer_recovers_the_known_optimal_gains():
    # independent optimum: minimise the Lyapunov form; it is kp = 1/sqrt(3), kd = sqrt(2 kp) for c = 1
    from scipy.optimize import minimize

    ref = minimize(lambda z: analytic_cost(*np.exp(z)), [0.0, 0.0], method="Nelder-Mead",
                   options={"xatol": 1e-10, "fatol": 1e-14})
    kp_star, kd_star = np.exp(ref.x)
    assert kp_star == pytest.approx(1 / math.sqrt(3), rel=1e-6) and kd_star == pytest.approx(math.sqrt(2 * kp_star), rel=1e-6)

    space = tuning.GainSpace(("kp", "kd"), (0.01, 0.01), (100.0, 100.0), (4.0, 0.3))
    res = tuning.tune(toy_run, space, seeds=[1, 2], spec=SPEC, budget=80)
    assert res.n_evaluations <= 80 and len(res.history) == res.n_evaluations
    assert res.gains["kp"] == pytest.approx(kp_star, rel=0.03)
    assert res.gains["kd"] == pytest.approx(kd_star, rel=0.03)
    # the training cost is the analytic one, scaled by mean |x0| / sqrt(T)
    x0 = np.mean([0.5 + np.random.default_rng(s).uniform() for s in (1, 2)])
    assert res.cost == pytest.approx(x0 * ref.fun / math.sqrt(T_END), rel=0.02)


def test_budget_is_a_hard_limit_and_runs_are_deterministic():
    space = tuning.GainSpace(("kp", "kd"), (0.01, 0.01), (100.0, 100.0), (4.0, 0.3))
    a = tuning.tune(toy_run, space, seeds=[3], spec=SPEC, budget=7)
    b = tuning.tune(toy_run, space, seeds=[3], spec=SPEC, budget=7)
    assert a.n_evaluations == 7 and a.gains == b.gains and a.cost == b.cost
    assert a.cost == min(c for _g, c in a.history)


def test_optimizer_steers_away_from_diverging_gains():
    def fragile(gains, seed):
        if gains["kd"] < 0.5:  # pretend low damping diverges
            raise SimulationDiverged(1.0, "y_e", 1e4, "guard")
        return toy_run(gains, seed)

    space = tuning.GainSpace(("kp", "kd"), (0.01, 0.01), (100.0, 100.0), (1.0, 2.0))
    res = tuning.tune(fragile, space, seeds=[1], spec=SPEC, budget=60)
    assert res.gains["kd"] >= 0.5 and res.cost < SPEC.penalty_diverged


def test_tune_laws_uses_one_protocol():
    def run(law, gains, seed):
        return toy_run({"kp": gains["k"] * (2.0 if law == "b" else 1.0), "kd": gains["d"]}, seed)

    space = tuning.GainSpace(("k", "d"), (0.01, 0.01), (100.0, 100.0), (1.0, 1.0))
    out = tuning.tune_laws(run, {"a": space, "b": space}, seeds=[1], spec=SPEC, budget=40)
    assert set(out) == {"a", "b"} and out["a"].optimizer == out["b"].optimizer
    # law b doubles kp: its tuned k is half of a's, the same loop
    assert out["b"].gains["k"] == pytest.approx(out["a"].gains["k"] / 2, rel=0.1)


def test_validation():
    with pytest.raises(ValueError, match="delta_10"):
        tuning.CostSpec(delta_10=2.0)
    with pytest.raises(ValueError, match="kp"):
        tuning.GainSpace(("kp",), (1.0,), (0.5,), (0.7,))
    space = tuning.GainSpace(("kp", "kd"), (0.01, 0.01), (100.0, 100.0), (4.0, 0.3))
    with pytest.raises(ValueError, match="budget"):
        tuning.tune(toy_run, space, [1], budget=3)
    with pytest.raises(ValueError, match="seed"):
        tuning.tune(toy_run, space, [], budget=10)
    with pytest.raises(ValueError, match="y_e"):
        tuning.cost_terms({"t": [0.0], "tau_r": [0.0]})
    assert tuning.seeds_disjoint([1, 2], [11, 12]) and not tuning.seeds_disjoint([1, 2], [2, 3])


def test_pareto_front_against_brute_force():
    rng = np.random.default_rng(4)
    e, f = rng.uniform(size=60), rng.uniform(size=60)
    e[3] = np.nan
    front = set(tuning.pareto_front(e, f).tolist())
    for i in range(60):
        if not np.isfinite(e[i]):
            assert i not in front
            continue
        dominated = any(np.isfinite(e[j]) and e[j] <= e[i] and f[j] <= f[i] and (e[j] < e[i] or f[j] < f[i])
                        for j in range(60))
        assert (i in front) == (not dominated)
    idx = tuning.pareto_front(e, f)
    assert np.all(np.diff(f[idx]) >= 0) and np.all(np.diff(e[idx]) < 0)


def test_gains_at_a_bound_stay_inside_it():
    """exp(log(b)) misses some bounds by an ulp (1e-4 -> 1.0000000000000009e-4): the gains stay inside."""
    space = tuning.GainSpace(("gamma", "Delta"), (1e-7, 10.0), (1e-4, 2000.0), (3.5e-6, 381.0))
    for z in (np.log([1e-4, 10.0]), np.array([5.0, -5.0]), np.array([-40.0, 40.0])):
        g = space.to_gains(z)
        for name, lo, hi in zip(space.names, space.lower, space.upper):
            assert lo <= g[name] <= hi, (name, g[name])
    assert space.to_gains(np.log([1e-4, 10.0]))["gamma"] == 1e-4  # the upper bound itself, not an ulp above


# ---- the global stage: a log grid, then Nelder-Mead from its best point ----


def test_log_grid_spans_the_box_evenly_in_logs():
    space = tuning.GainSpace(("a", "b"), (0.1, 1.0), (10.0, 100.0), (1.0, 10.0))
    g = tuning.log_grid(space, 25)
    assert len(g) == 25 and g[0] == {"a": pytest.approx(0.1), "b": pytest.approx(1.0)}
    assert g[-1] == {"a": pytest.approx(10.0), "b": pytest.approx(100.0)}
    assert sorted({round(p["a"], 9) for p in g}) == pytest.approx([0.1, 0.1 * 10**0.5, 1.0, 10**0.5, 10.0])
    one = tuning.GainSpace(("a",), (0.1,), (10.0,), (1.0,))
    assert len(tuning.log_grid(one, 25)) == 25  # the same count for a one-gain law
    with pytest.raises(ValueError, match="size"):
        tuning.log_grid(space, 24)


def test_global_stage_finds_the_known_optimum_from_a_far_start():
    """The toy's optimum (kp = 1/sqrt(3), kd = sqrt(2 kp)) from the box's centre, one budget, one grid."""
    space = tuning.GainSpace(("kp", "kd"), (0.01, 0.01), (100.0, 100.0), (50.0, 50.0))
    res = tuning.tune_global(toy_run, space, seeds=[1], spec=SPEC, budget=60, grid_size=25)
    kp_star = 1 / math.sqrt(3)
    assert res.n_grid == 25 and res.n_evaluations == 60 and len(res.history) == 60
    assert res.gains["kp"] == pytest.approx(kp_star, rel=0.05)
    assert res.gains["kd"] == pytest.approx(math.sqrt(2 * kp_star), rel=0.05)
    assert res.flat == () and res.at_bound == ()
    assert res.cost <= min(c for _g, c in res.history[:25])  # at least as good as the grid


def test_flat_direction_is_reported_and_held_and_bounds_are_flagged():
    """A cost that ignores ``junk`` and wants ``kp`` below the box: junk flat (held nominal), kp at the bound."""
    def run(gains, seed):
        return toy_run({"kp": gains["kp"] * 100.0, "kd": 0.7 * 2 * math.sqrt(gains["kp"] * 100.0)}, seed)

    calls = []

    def terms_fn(cases):
        calls.append(len(cases))
        return [tuning.run_cost(lambda g, s: run(g, s), g, s, SPEC) for g, s in cases]

    space = tuning.GainSpace(("kp", "junk"), (0.01, 0.1), (1.0, 10.0), (0.1, 1.0))
    res = tuning.tune_global(None, space, seeds=[1, 2], spec=SPEC, budget=40, grid_size=25,
                             terms_fn=terms_fn, nominal={"kp": 0.1, "junk": 0.7})
    assert calls[0] == 50  # the whole grid x seeds in one batch
    assert res.flat == ("junk",) and res.fixed == {"junk": 0.7} and res.gains["junk"] == 0.7
    assert all(g["junk"] == 0.7 for g, _c in res.history[25:])  # not tuned
    assert res.at_bound == ("kp=lower",)  # the optimum kp = 1/sqrt(3)/100 lies below the box
    with pytest.raises(ValueError, match="local stage"):
        tuning.tune_global(None, space, [1], SPEC, budget=27, grid_size=25, terms_fn=terms_fn)
