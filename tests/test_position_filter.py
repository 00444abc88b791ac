"""Position filter: the discrete twin against filterpy, the block's outage covariance against
dead reckoning (filterpy's predict), its error against its covariance, and the loop wiring."""

import math

import numpy as np
import pytest

from amsv_blocks.gnss import LEVELS, gnss_inputs
from amsv_blocks.navigation import van_loan
from amsv_blocks.position_filter import (
    _IDX,
    DEFAULT_PARAMS,
    P_KEYS,
    cd_filter,
    dead_reckoning_covariance,
    discrete_position_filter,
    initial_covariance,
    pf_model,
    position_filter_block,
)
from amsv_blocks.simulate import simulate


def _P(states, k=-1):
    P = np.zeros((4, 4))
    for key, (i, j) in zip(P_KEYS, _IDX):
        P[i, j] = P[j, i] = states[key][k]
    return P


def _P0():
    p = initial_covariance()
    return np.array([[p[P_KEYS[_IDX.index((min(i, j), max(i, j)))]] for j in range(4)] for i in range(4)])


def test_cd_filter_matches_filterpy_on_the_same_fixes():
    rng = np.random.default_rng(0)
    n = 400
    psi = 0.3 + 0.01 * np.arange(n) + 0.02 * rng.standard_normal(n)
    age = 0.2 + 0.05 * rng.random(n)
    ok = np.ones(n)
    ok[100:130] = 0  # a 30 s outage at 1 Hz
    fixes = np.column_stack((2.0 * np.arange(n), 0.5 * np.arange(n))) + 1.5 * rng.standard_normal((n, 2))
    x0 = np.array([0.0, 0.0, 2.0, 0.1])
    P0 = _P0()
    xs, Ps = cd_filter(x0, P0, fixes, psi, age, ok)
    kf = discrete_position_filter(x0, P0)
    Ts = 1.0 / DEFAULT_PARAMS["pf_rate_hz"]
    for k in range(n):
        A, GQG, H, _R, _Rc = pf_model(psi[k], age[k])
        kf.F, kf.Q = van_loan(A, GQG, Ts)
        kf.predict()
        if ok[k]:
            kf.update(fixes[k].reshape(2, 1), H=H)
        np.testing.assert_allclose(kf.x.ravel(), xs[k], rtol=0, atol=1e-9 * max(1.0, np.abs(xs[k]).max()))
        np.testing.assert_allclose(kf.P, Ps[k], rtol=1e-9, atol=1e-9 * np.abs(Ps[k]).max())
    # the outage's covariance grows, and the first fix after it brings it back
    pos = Ps[:, 0, 0] + Ps[:, 1, 1]
    assert np.all(np.diff(pos[100:130]) > 0) and pos[130] < 0.2 * pos[129]


def test_block_outage_is_dead_reckoning_exactly():
    # No fix for 30 s on a constant heading: the block's estimate runs on
    # along it and its covariance is filterpy's prediction F P F^T + Q.
    dt, t_out, psi = 0.0125, 30.0, 0.4
    T = np.arange(0.0, t_out + dt / 2, dt)
    P0 = _P0()
    P0[0, 2] = P0[2, 0] = 0.01
    X0 = {"x_hat": 10.0, "y_hat": -5.0, "u_hat": 2.25, "v_hat": 0.13}
    X0.update({k: P0[i, j] for k, (i, j) in zip(P_KEYS, _IDX)})
    res = simulate(position_filter_block(), T, U={"gnss_ok": 0.0, "psi_hat": psi}, X0=X0)
    kf = discrete_position_filter([10.0, -5.0, 2.25, 0.13], P0)
    A, GQG, *_ = pf_model(psi)
    kf.F, kf.Q = van_loan(A, GQG, t_out)
    kf.predict()
    Pb = _P(res.states)
    np.testing.assert_allclose(Pb, kf.P, rtol=1e-9, atol=1e-9 * np.abs(kf.P).max())
    xb = np.array([res.states[k][-1] for k in ("x_hat", "y_hat", "u_hat", "v_hat")])
    np.testing.assert_allclose(xb, kf.x.ravel(), rtol=0, atol=1e-9)
    np.testing.assert_allclose(Pb, dead_reckoning_covariance(P0, psi, t_out), rtol=1e-9, atol=1e-12 * np.abs(Pb).max())
    # the velocity random walk's t^3: P_xx(t) = P_xx + 2 t P_xu c + t^2 (c^2 P_uu + s^2 P_vv) + q t^3 / 3 (c^2 + s^2)
    c, s = math.cos(psi), math.sin(psi)
    q = DEFAULT_PARAMS["pf_q_u"]
    t = t_out
    expected = P0[0, 0] + 2 * t * c * P0[0, 2] + t**2 * (c * c * P0[2, 2] + s * s * P0[3, 3]) + q * t**3 / 3
    assert Pb[0, 0] == pytest.approx(expected, rel=1e-9)


def _run_block(level="gnss", t_end=600.0, seed=4, turn=0.0):
    p = {**LEVELS[level], "gnss_gm_sigma_m": 0.0}
    dt = 0.0125
    T = np.arange(0.0, t_end + dt / 2, dt)
    u, v = 2.25, 0.13
    psi = 0.2 + turn * T
    if turn:
        x = (u * np.sin(psi) + v * np.cos(psi)) / turn
        y = (-u * np.cos(psi) + v * np.sin(psi)) / turn
        x, y = x - x[0], y - y[0]
    else:
        x = (u * math.cos(0.2) - v * math.sin(0.2)) * T
        y = (u * math.sin(0.2) + v * math.cos(0.2)) * T
    g = gnss_inputs(T, seed, p)
    L = p["gnss_latency_s"]
    tm = g["t_fix"] - L
    k = np.clip(np.round(tm / dt).astype(int), 0, T.size - 1)
    xm = np.where(tm >= 0, x[k], x[0]) + g["n_x"]
    ym = np.where(tm >= 0, y[k], y[0]) + g["n_y"]
    pf = {"pf_sigma_m": p["gnss_sigma_m"], "pf_rate_hz": p["gnss_rate_hz"]}
    X0 = {"x_hat": 0.0, "y_hat": 0.0, "u_hat": u, "v_hat": v, **initial_covariance(pf)}
    res = simulate(position_filter_block(pf), T, X0=X0,
                   U={"x_m": xm, "y_m": ym, "age": T - g["t_fix"] + L, "gnss_ok": 1.0, "psi_hat": psi})
    return T, x, y, g, res


@pytest.mark.parametrize("turn", [0.0, 2.25 / 300.0])
def test_block_error_within_its_covariance_and_below_the_raw_fix(turn):
    # White fix error only: the filter's assumed model.
    T, x, y, g, res = _run_block(turn=turn)
    keep = T > 100.0
    err = np.hypot(res.outputs["x_hat"] - x, res.outputs["y_hat"] - y)[keep] / math.sqrt(2)
    rms = math.sqrt(np.mean(err**2))
    std = np.mean(res.outputs["pos_std"][keep])
    # The held fix (the same error for 1 s) is less informative than white
    # noise of density sigma^2 T_s would be, but the hold also smooths: the
    # error sits inside the covariance's 1-sigma, and far below the raw 1.8 m.
    assert 0.5 * std < rms < 1.15 * std
    raw = math.sqrt(np.mean(g["n_x"] ** 2))
    assert rms < 0.6 * raw
    # no bias from the hold and the latency (the age is compensated)
    assert abs(np.mean((res.outputs["x_hat"] - x)[keep])) < 0.35


def test_bad_keys_are_named():
    with pytest.raises(ValueError, match="pf_sigma_m"):
        position_filter_block({"pf_sigma_m": 0.0})
    with pytest.raises(ValueError, match="pf_gate"):
        position_filter_block({"pf_gate": -1.0})


def test_loop_reads_the_estimates_and_outputs_the_true_error():
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.scenario import quick_scenario

    sc = quick_scenario(60.0)
    loop = build_loop("alos", sc.path(), sc.block_params("alos"), navigation=True, position_filter=True)
    ins, outs = [], []
    for sub in loop.syslist:
        ins += [f"{sub.name}.{lab}" for lab in sub.input_labels]
        outs += [f"{sub.name}.{lab}" for lab in sub.output_labels]
    C = np.asarray(loop.connect_map)
    src = {ins[i]: outs[j] for i, j in zip(*np.nonzero(C))}
    assert src["reference.x"] == "pf.x_hat" and src["reference.y"] == "pf.y_hat"
    assert src["reference.psi"] == "nav.psi_hat" and src["nav.psi_m"] == "compass.psi_m"
    assert src["gnss.x"] == "vessel.x" and src["track_error.x"] == "vessel.x"
    assert src["alos.U"] == "vessel.U"  # a speed log
    O = np.asarray(loop.output_map)
    named = {loop.output_labels[i]: outs[j] for i, j in zip(*np.nonzero(O))}
    assert named["y_e"] == "track_error.y_e" and named["y_e_nav"] == "reference.y_e"
    with pytest.raises(ValueError, match="navigation"):
        build_loop("alos", sc.path(), sc.block_params("alos"), position_filter=True)


@pytest.mark.slow  # two loop structures to compile (about 2 min on a shared 2-core machine)
def test_receiver_keys_given_to_the_run_shape_the_drawn_errors():
    import dataclasses

    from amsv_blocks.systems.run import run_scenario
    from amsv_blocks.systems.scenario import quick_scenario

    sc = dataclasses.replace(quick_scenario(20.0), position="gnss", navigation=True)
    exact = run_scenario("alos", sc, params={"gnss_sigma_m": 0.0, "gnss_gm_sigma_m": 0.0, "gnss_quant_m": 0.0,
                                             "gnss_latency_s": 0.0, "gnss_rate_hz": 80.0})
    # 80 Hz at the 0.0125 s step, no latency, no error: the fix is the ship's position
    np.testing.assert_allclose(exact["x_m"], exact["x"], atol=1e-9)
    noisy = run_scenario("alos", sc)
    assert np.std(noisy["x_m"] - noisy["x"]) > 0.5
