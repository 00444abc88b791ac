"""GNSS receiver, compass and rate gyro: their stated statistics, rate, latency and faults."""

import math

import numpy as np
import pytest

from amsv_blocks.compass import compass_block
from amsv_blocks.gnss import DEFAULT_PARAMS, LEVELS, gnss_block, gnss_inputs, level_params
from amsv_blocks.gyro import gyro_block, gyro_drift
from amsv_blocks.navigation import DEFAULT_PARAMS as NAV
from amsv_blocks.navigation import sensor_noise
from amsv_blocks.simulate import simulate


def _fixes(params, t_end=20000.0, seed=3):
    T = np.arange(0.0, t_end, 1.0 / params["gnss_rate_hz"])
    return gnss_inputs(T, seed, params)["fix_e"]


def test_white_error_variance_and_independence():
    p = {**DEFAULT_PARAMS, "gnss_gm_sigma_m": 0.0}
    e = _fixes(p)
    assert np.var(e[0]) == pytest.approx(p["gnss_sigma_m"] ** 2, rel=0.03)
    assert np.var(e[1]) == pytest.approx(p["gnss_sigma_m"] ** 2, rel=0.03)
    lag1 = np.corrcoef(e[0, :-1], e[0, 1:])[0, 1]
    assert abs(lag1) < 4.0 / math.sqrt(e.shape[1])
    assert abs(np.corrcoef(e[0], e[1])[0, 1]) < 4.0 / math.sqrt(e.shape[1])


def test_gauss_markov_variance_and_correlation_time():
    p = {**DEFAULT_PARAMS, "gnss_sigma_m": 0.0, "gnss_gm_tau_s": 20.0, "gnss_rate_hz": 2.0}
    e = _fixes(p, t_end=200000.0)
    assert np.var(e) == pytest.approx(p["gnss_gm_sigma_m"] ** 2, rel=0.05)
    # AR(1) at the fix rate: lag-1 correlation exp(-T_s / tau); the time from it is tau.
    a = np.mean([np.corrcoef(x[:-1], x[1:])[0, 1] for x in e])
    tau = -1.0 / (p["gnss_rate_hz"] * math.log(a))
    assert tau == pytest.approx(p["gnss_gm_tau_s"], rel=0.05)
    # The autocorrelation at one correlation time is 1/e.
    k = int(p["gnss_gm_tau_s"] * p["gnss_rate_hz"])
    assert np.mean([np.corrcoef(x[:-k], x[k:])[0, 1] for x in e]) == pytest.approx(math.exp(-1.0), abs=0.03)


@pytest.mark.parametrize("level", ["gnss", "rtk"])
def test_rate_latency_hold_and_quantisation(level):
    p = LEVELS[level]
    dt = 0.0125
    T = np.arange(0.0, 5.0 + dt / 2, dt)
    g = gnss_inputs(T, 1, {**p, "gnss_sigma_m": 0.0, "gnss_gm_sigma_m": 0.0})
    # one new fix every 1/rate seconds, held in between
    fix_times = np.unique(g["t_fix"])
    np.testing.assert_allclose(np.diff(fix_times), 1.0 / p["gnss_rate_hz"], atol=1e-12)
    # A ship at 2.25 m/s on a straight heading 30 deg: the block reports the
    # position of t_fix - latency, quantised, and holds it between fixes.
    psi, u, v = math.radians(30.0), 2.25, 0.2
    xdot, ydot = u * math.cos(psi) - v * math.sin(psi), u * math.sin(psi) + v * math.cos(psi)
    blk = gnss_block(p)
    out = np.array([blk.output(t, [], [100 + xdot * t, 50 + ydot * t, psi, u, v, tf, 0.0, 0.0, 0.0])
                    for t, tf in zip(T, g["t_fix"])])  # fmt: skip
    tm = g["t_fix"] - p["gnss_latency_s"]
    q = p["gnss_quant_m"]
    np.testing.assert_allclose(out[:, 0], 100 + xdot * tm, atol=q / 2 + 1e-9)
    np.testing.assert_allclose(out[:, 1], 50 + ydot * tm, atol=q / 2 + 1e-9)
    np.testing.assert_allclose(np.round(out[:, 0] / q) * q, out[:, 0], atol=1e-9)
    np.testing.assert_allclose(out[:, 2], T - g["t_fix"] + p["gnss_latency_s"], atol=1e-12)
    assert np.all(out[:, 3] == 1.0)
    # an outage flag clears gnss_ok
    assert blk.output(0.0, [], [0, 0, 0, 0, 0, 0, 0, 0, 1.0])[3] == 0.0


def test_levels_overrides_and_bad_values():
    assert level_params("rtk")["gnss_sigma_m"] < 0.05 < level_params("gnss")["gnss_sigma_m"]
    assert level_params("gnss", gnss_sigma_m=3.0, gnss_rate_hz=None)["gnss_sigma_m"] == 3.0
    with pytest.raises(ValueError, match="level"):
        level_params("dgps")
    with pytest.raises(ValueError, match="gnss_rate_hz"):
        gnss_block({"gnss_rate_hz": 0.0})
    with pytest.raises(ValueError, match="gnss_latency_s"):
        level_params("gnss", gnss_latency_s=-0.1)
    with pytest.raises(ValueError, match="seed"):
        gnss_inputs(np.arange(3.0), None)
    a, b = gnss_inputs(np.arange(100.0), 7), gnss_inputs(np.arange(100.0), 7)
    np.testing.assert_array_equal(a["n_x"], b["n_x"])


def test_compass_noise_bias_and_freeze():
    dt = 0.05
    T = np.arange(0.0, 60.0 + dt / 2, dt)
    r0 = 0.01
    bias = math.radians(0.5)
    n = sensor_noise(T, seed=2)
    frz = ((T >= 20.0) & (T < 30.0)).astype(float)
    blk = compass_block({"compass_bias": bias})
    # the true heading is a ramp at r0; h starts at psi(0)
    res = simulate(blk, T, U={"psi": 0.2 + r0 * T, "r": r0, "n_psi": n["psi"], "compass_frz": frz}, X0={"h": 0.2})
    err = res.outputs["psi_m"] - (0.2 + r0 * T)
    ok = frz == 0
    assert np.mean(err[ok]) == pytest.approx(bias, abs=3 * NAV["nav_sigma_psi"] / math.sqrt(dt * ok.sum()))
    assert np.std(err[ok]) == pytest.approx(NAV["nav_sigma_psi"] / math.sqrt(dt), rel=0.1)
    held = res.outputs["psi_m"][frz == 1]
    # frozen: the heading of the freeze's start (h integrated r exactly), plus the bias
    np.testing.assert_allclose(held, 0.2 + r0 * 20.0 + bias, atol=1e-9)
    assert np.array_equal(res.outputs["frozen"], frz)


def test_gyro_bias_and_drift_variance():
    T = np.arange(0.0, 3600.0 + 0.5, 1.0)
    ends = np.array([gyro_drift(T, seed)[-1] for seed in range(400)])
    rw = 1.0e-5
    assert np.var(ends) == pytest.approx(rw**2 * 3600.0, rel=0.15)
    blk = gyro_block({"gyro_bias": 0.002})
    assert blk.output(0.0, [], [0.01, 1e-4, 3e-4])[0] == pytest.approx(0.01 + 0.002 + 3e-4 + 1e-4, rel=1e-15)
    with pytest.raises(ValueError, match="gyro_bias_rw"):
        gyro_drift(T, 0, {"gyro_bias_rw": -1.0})
