"""Navigation filter: filterpy against a textbook KF, discrete -> continuous gain,
the Kalman-Bucy block against its Riccati covariance, bias removal, validation."""

import math

import numpy as np
import pytest
import scipy.linalg
from filterpy.common import van_loan_discretization
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.navigation import (
    DEFAULT_PARAMS,
    continuous_gain,
    discrete_nav_filter,
    nav_filter_block,
    nav_model,
    sensor_noise,
    van_loan,
)
from amsv_blocks.simulate import simulate


def _truth(T, seed, params=None, b0=0.0):
    """A heading, yaw rate and bias drawn from the filter's own model (exact sampling)."""
    _A, _G, _C, Qc, _Rc = nav_model(params)
    h = T[1] - T[0]
    rng = np.random.default_rng(seed)
    n = T.size
    # r and b are random walks; (psi, r) is sampled exactly over a step with
    # the integrated random walk's covariance q_r [[h^3/3, h^2/2], [h^2/2, h]].
    cov = Qc[0, 0] * np.array([[h**3 / 3, h**2 / 2], [h**2 / 2, h]])
    Lc = np.linalg.cholesky(cov)
    dpr = rng.standard_normal((n - 1, 2)) @ Lc.T
    db = rng.standard_normal(n - 1) * math.sqrt(Qc[1, 1] * h)
    psi, r, b = np.zeros(n), np.zeros(n), np.zeros(n)
    psi[0], r[0], b[0] = 0.3, 0.01, b0
    for k in range(n - 1):
        psi[k + 1] = psi[k] + h * r[k] + dpr[k, 0]
        r[k + 1] = r[k] + dpr[k, 1]
        b[k + 1] = b[k] + db[k]
    return psi, r, b


def _textbook_kf(x, P, F, Q, H, R, zs):
    """x, P, F, Q, H, R as in the textbook: predict, then update with P = (I - K H) P."""
    xs, Ps = [], []
    I = np.eye(F.shape[0])
    for z in zs:
        x = F @ x
        P = F @ P @ F.T + Q
        S = H @ P @ H.T + R
        K = P @ H.T @ np.linalg.inv(S)
        x = x + K @ (z.reshape(-1, 1) - H @ x)
        P = (I - K @ H) @ P
        P = 0.5 * (P + P.T)
        xs.append(x.ravel().copy())
        Ps.append(P.copy())
    return np.array(xs), np.array(Ps)


def test_filterpy_and_textbook_kf_agree():
    dt = 0.1
    T = np.arange(601) * dt
    psi, r, b = _truth(T, seed=3, b0=0.002)
    noise = sensor_noise(T, seed=4)
    zs = np.column_stack((psi + noise["psi"], r + b + noise["r"]))[1:]
    kf = discrete_nav_filter(dt)
    kf.P = np.diag([1e-2, 1e-4, 1e-6])  # start away from steady state: P evolves
    x0, P0 = kf.x.copy(), kf.P.copy()
    xs_f, Ps_f = [], []
    for z in zs:
        kf.predict()
        kf.update(z)
        xs_f.append(kf.x.ravel().copy())
        Ps_f.append(kf.P.copy())
    xs_t, Ps_t = _textbook_kf(x0, P0, kf.F, kf.Q, kf.H, kf.R, zs)
    np.testing.assert_allclose(np.array(xs_f), xs_t, rtol=0, atol=1e-12)
    for Pf, Pt in zip(Ps_f, Ps_t):
        np.testing.assert_allclose(Pf, Pt, rtol=1e-12, atol=1e-12 * np.abs(Pt).max())
    # The estimate tracks: heading error well inside the raw compass noise.
    err = np.array(xs_f)[200:, 0] - psi[201:]
    assert np.std(err) < 0.3 * np.std(noise["psi"])


def test_van_loan_matches_filterpy_and_closed_form():
    A, G, _C, Qc, _Rc = nav_model()
    dt = 0.5
    F, Q = van_loan(A, G @ Qc @ G.T, dt)
    F2, Q2 = van_loan_discretization(A, G @ np.sqrt(Qc), dt)
    np.testing.assert_allclose(F, F2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(Q, Q2, rtol=1e-10, atol=1e-22)
    # Integrated random walk: Q = q_r [[dt^3/3, dt^2/2], [dt^2/2, dt]], bias q_b dt.
    q_r, q_b = Qc[0, 0], Qc[1, 1]
    expected = np.array([[dt**3 / 3, dt**2 / 2, 0], [dt**2 / 2, dt, 0], [0, 0, 0]]) * q_r
    expected[2, 2] = q_b * dt
    np.testing.assert_allclose(Q, expected, rtol=1e-12, atol=1e-24)
    np.testing.assert_allclose(F, np.array([[1, dt, 0], [0, 1, 0], [0, 0, 1]]), atol=1e-15)


def _discrete_steady_gain(dt):
    kf = discrete_nav_filter(dt)
    P = scipy.linalg.solve_discrete_are(kf.F.T, kf.H.T, kf.Q, kf.R)  # prior covariance
    return P @ kf.H.T @ np.linalg.inv(kf.H @ P @ kf.H.T + kf.R), kf


def test_discrete_gain_tends_to_continuous_first_order():
    L, P = continuous_gain()
    # The Riccati solution is one: the residual vanishes.
    A, G, C, Qc, Rc = nav_model()
    res = A @ P + P @ A.T - P @ C.T @ np.linalg.solve(Rc, C @ P) + G @ Qc @ G.T
    assert np.abs(res).max() < 1e-9 * np.abs(G @ Qc @ G.T).max()
    errs = {}
    for dt in (0.004, 0.002):
        K, _kf = _discrete_steady_gain(dt)
        errs[dt] = np.abs((K / dt - L) / L).max()  # every entry, relative
    # About (fastest pole) * dt / 2 = 18.1 * 0.002 / 2 at dt = 0.002 s.
    assert errs[0.002] < 0.025
    # First order: halving dt halves the error.
    assert errs[0.004] / errs[0.002] == pytest.approx(2.0, rel=0.1)


def test_filterpy_iteration_reaches_the_dare_gain():
    dt = 0.5
    K, kf = _discrete_steady_gain(dt)
    for _ in range(2000):
        kf.predict()
        kf.update(np.zeros(2))
    np.testing.assert_allclose(kf.K, K, rtol=1e-6, atol=1e-12)


def test_block_error_variance_matches_riccati_and_removes_bias():
    # Finer sensor sampling than the loops' 10 Hz so that the hold (of the
    # noise and of the true rate) does not add to the error inside the
    # filter's 18 rad/s rate bandwidth (at 0.02 s: +18 % on the rate variance).
    dt, b0 = 0.01, math.radians(0.3)
    T = np.arange(int(800 / dt) + 1) * dt
    psi, r, b = _truth(T, seed=11, b0=b0)
    noise = sensor_noise(T, seed=12)
    nav = nav_filter_block()
    resp = simulate(nav, T, U={"psi_m": psi + noise["psi"], "r_m": r + b + noise["r"]}, X0={"psi_hat": psi[0]})
    L, P = continuous_gain()
    keep = T > 200.0  # after the bias transient (slowest pole 0.073 1/s)
    e_psi = resp.outputs["psi_hat"][keep] - psi[keep]
    e_r = resp.outputs["r_hat"][keep] - r[keep]
    e_b = resp.states["b_hat"][keep] - b[keep]
    # Error variances within sampling tolerance of the Riccati P (the
    # heading error is correlated over ~1/0.073 s, so ~40 independent samples).
    assert np.var(e_psi) == pytest.approx(P[0, 0], rel=0.35)
    assert np.var(e_r) == pytest.approx(P[1, 1], rel=0.15)
    assert np.var(e_b) == pytest.approx(P[2, 2], rel=0.5)
    # The constant 0.3 deg/s bias is removed: the bias estimate converges to
    # it and the rate error has no mean beyond a few standard errors.
    assert abs(np.mean(resp.states["b_hat"][keep]) - np.mean(b[keep])) < 0.05 * b0
    assert abs(np.mean(e_r)) < 0.05 * b0
    # Without the filter, the raw gyro carries the whole bias.
    assert abs(np.mean((r + b + noise["r"])[keep] - r[keep])) > 0.9 * b0


def test_heading_innovation_is_wrapped():
    nav = nav_filter_block()
    # Estimate just below +pi, compass just above -pi: a small positive error.
    d = nav.dynamics(0.0, np.array([math.pi - 0.01, 0.0, 0.0]), np.array([-math.pi + 0.01, 0.0]))
    L, _P = continuous_gain()
    assert d[0] == pytest.approx(L[0, 0] * 0.02, rel=1e-9)


def test_names_sizes_and_derived_gain():
    nav = nav_filter_block(name="nav")
    assert nav.name == "nav"
    assert list(nav.state_labels) == ["psi_hat", "r_hat", "b_hat"]
    assert list(nav.input_labels) == ["psi_m", "r_m"]
    assert list(nav.output_labels) == ["psi_hat", "r_hat"]
    assert set(DEFAULT_PARAMS) <= set(nav.params)
    with pytest.raises(ValueError, match="nav_L00"):
        nav_filter_block({"nav_L00": 1.0})
    kf = discrete_nav_filter(0.1)
    assert (kf.dim_x, kf.dim_z) == (3, 2)
    n = sensor_noise(np.arange(11) * 0.1, seed=0)
    assert set(n) == {"psi", "r"} and n["psi"].shape == (11,)


def test_intensity_changed_at_simulation_time_takes_effect():
    # the gain is not frozen at build time: the default filter run with new
    # intensities is the filter built with them (and another filter)
    new = {"nav_q_r": 4.0e-5, "nav_sigma_psi": 0.2 * math.pi / 180.0}
    T = np.arange(0.0, 20.0 + 0.025, 0.05)
    rng = np.random.default_rng(4)
    U = {"psi_m": 0.3 + 0.01 * rng.standard_normal(T.size), "r_m": 0.01 + 1e-3 * rng.standard_normal(T.size)}
    built = simulate(nav_filter_block(new), T, U=U)
    pushed = simulate(nav_filter_block(), T, U=U, params=new)
    default = simulate(nav_filter_block(), T, U=U)
    np.testing.assert_array_equal(pushed.states, built.states)
    assert np.max(np.abs(pushed.states[1] - default.states[1])) > 1e-4
    L_new, _P = continuous_gain(new)
    assert nav_filter_block(new).params["nav_L10"] == pytest.approx(L_new[1, 0], rel=1e-12)
    with pytest.raises(ValueError, match="nav_q_b"):
        simulate(nav_filter_block(), T, U=U, params={"nav_q_b": -1.0})


def test_sensor_noise_variance_scales_with_sample_time():
    for dt in (0.1, 0.5):
        n = sensor_noise(np.arange(20001) * dt, seed=5)
        assert np.var(n["psi"]) * dt == pytest.approx(DEFAULT_PARAMS["nav_sigma_psi"] ** 2, rel=0.05)
        assert np.var(n["r"]) * dt == pytest.approx(DEFAULT_PARAMS["nav_sigma_r"] ** 2, rel=0.05)
    a, b = sensor_noise(np.arange(5.0), seed=9), sensor_noise(np.arange(5.0), seed=9)
    np.testing.assert_array_equal(a["psi"], b["psi"])
    with pytest.raises(ValueError, match="seed"):
        sensor_noise(np.arange(5.0), seed=None)


@settings(max_examples=30, deadline=None)
@given(
    key=st.sampled_from(sorted(DEFAULT_PARAMS)),
    value=st.sampled_from([0.0, -1.0, math.nan, math.inf, "x"]),
)
def test_bad_parameters_raise_naming_them(key, value):
    for make in (lambda: nav_filter_block({key: value}), lambda: discrete_nav_filter(0.1, {key: value}),
                 lambda: sensor_noise(np.arange(3.0), 0, {key: value})):  # fmt: skip
        with pytest.raises(ValueError, match=key):
            make()


def test_unknown_key_and_bad_dt():
    with pytest.raises(ValueError, match="nav_sigma_x"):
        nav_filter_block({"nav_sigma_x": 1.0})
    with pytest.raises(ValueError, match="dt"):
        discrete_nav_filter(0.0)


# --- the optional wiring in the closed loops ---------------------------------------


def _short(**kw):
    from amsv_blocks.systems.scenario import quick_scenario

    return quick_scenario(60.0, **kw)


@pytest.mark.parametrize("guidance", ["ft-eso-los", "alos"])
def test_loop_wiring_with_navigation(guidance):
    from amsv_blocks.systems.loops import EXTERNAL_INPUTS, build_loop

    sc = _short()
    plain = build_loop(guidance, sc.path(), sc.block_params(guidance))
    nav = build_loop(guidance, sc.path(), sc.block_params(guidance), navigation=True)
    raw = build_loop(guidance, sc.path(), sc.block_params(guidance), sensor_noise=True)
    base = [n for n, _ in EXTERNAL_INPUTS]
    assert list(plain.input_labels) == base
    assert list(nav.input_labels) == list(raw.input_labels) == base + ["n_psi", "n_r"]
    assert {"psi_hat", "r_hat"} <= set(nav.output_labels)
    assert "nav" in {s.name for s in nav.syslist} and "nav" not in {s.name for s in raw.syslist}

    def sources(loop):
        ins, outs = [], []
        for sub in loop.syslist:
            ins += [f"{sub.name}.{lab}" for lab in sub.input_labels]
            outs += [f"{sub.name}.{lab}" for lab in sub.output_labels]
        C = np.asarray(loop.connect_map)
        return {ins[i]: outs[j] for i, j in zip(*np.nonzero(C))}

    sp, sn = sources(plain), sources(nav)
    readers = {d: s for d, s in sp.items() if s in ("vessel.psi", "vessel.r")}
    assert len(readers) >= 5
    for dest, src in readers.items():
        assert sn[dest] == {"vessel.psi": "nav.psi_hat", "vessel.r": "nav.r_hat"}[src], dest
    assert sn["nav.psi_m"] == "vessel.psi" and sn["nav.r_m"] == "vessel.r"
    # The raw loop adds n_psi / n_r at every reader of psi / r.
    B = np.asarray(raw.input_map)
    ins = [f"{s.name}.{lab}" for s in raw.syslist for lab in s.input_labels]
    fed = {ins[i] for i in np.flatnonzero(B[:, raw.input_labels.index("n_psi")])}
    assert fed == {d for d, s in readers.items() if s == "vessel.psi"}


def test_noise_free_sensors_raw_equal_default_and_filter_follows():
    import dataclasses

    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.start import input_signals, scenario_initial_state

    sc = _short()
    g = "ft-eso-los"
    T = np.arange(int(60.0 / sc.dt_s) + 1) * sc.dt_s
    runs = {}
    for label, kw in (("plain", {}), ("raw", {"sensor_noise": True}), ("nav", {"navigation": True})):
        s2 = dataclasses.replace(sc, **kw)
        loop = build_loop(g, s2.path(), s2.block_params(g), **s2.loop_options())
        U = input_signals(s2, T, s2.seed)
        if kw:
            # The sea is unchanged by the sensor noise (its own stream) ...
            np.testing.assert_array_equal(U["w[2]"], input_signals(sc, T, sc.seed)["w[2]"])
            assert np.std(U["n_psi"]) > 0
            U["n_psi"], U["n_r"] = np.zeros_like(T), np.zeros_like(T)  # ... and switched off here.
        runs[label] = simulate(loop, T, U=U, X0=scenario_initial_state(loop, s2))
    # Zero noise fed raw: the default loop, to the last bit.
    np.testing.assert_array_equal(runs["raw"].outputs["y_e"], runs["plain"].outputs["y_e"])
    # Perfect sensors through the filter: close to the default loop.
    nav, plain = runs["nav"].outputs, runs["plain"].outputs
    assert np.max(np.abs(nav["y_e"] - plain["y_e"])) < 0.05 * abs(sc.y_e0_m)
    assert np.max(np.abs(nav["psi_hat"] - nav["psi"])) < math.radians(0.5)


def test_navigation_study_quick(tmp_path):
    from amsv_blocks.analysis.studies.navigation import make_navigation

    res = make_navigation(tmp_path, quick=True)
    assert {"files", "data", "markdown"} <= set(res)
    for f in res["files"]:
        assert (tmp_path / f.split("/")[-1]).exists()
    d = res["data"]
    assert set(d) == {"perfect", "raw", "filtered", "raw_bias", "filtered_bias"}
    # The raw compass error is the drawn noise: sigma / sqrt(noise_dt) (0.32 deg).
    expected = math.degrees(DEFAULT_PARAMS["nav_sigma_psi"]) / math.sqrt(0.1)
    assert d["raw"]["heading_read_err_rms_deg"] == pytest.approx(expected, rel=0.1)
    assert d["perfect"]["heading_read_err_rms_deg"] == 0.0
    # The filter reads the heading far better than the raw compass, and the
    # controllers' yaw moment in the steady state is smaller with it.
    assert d["filtered"]["heading_read_err_rms_deg"] < 0.3 * d["raw"]["heading_read_err_rms_deg"]
    assert d["filtered"]["tau_r_rms_steady_Nm"] < 0.5 * d["raw"]["tau_r_rms_steady_Nm"]
    # A constant gyro bias reaches the controllers raw and is removed by the filter.
    bias = 0.3
    assert d["raw_bias"]["rate_read_err_mean_degps"] == pytest.approx(bias, abs=0.01)
    assert abs(d["filtered_bias"]["rate_read_err_mean_degps"]) < 0.02 * bias
    assert abs(d["filtered_bias"]["heading_track_mean_deg"]) < 0.2 * abs(d["raw_bias"]["heading_track_mean_deg"])
