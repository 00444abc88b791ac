"""Faults: their schedule, the thruster limits derived from the actuator's figures, and a loop under each."""

import dataclasses
import math

import numpy as np
import pytest

from amsv_blocks.actuator import SUPPLY_TAU_R_MAX
from amsv_blocks.current_fault import current_fault_block
from amsv_blocks.faults import (
    FAULT_KINDS,
    TUNNEL_ARMS_M,
    TUNNEL_THRUST_N,
    apply_faults,
    check_faults,
    fault_log,
    make_fault,
    needs,
    remaining_yaw_moment,
    thruster_fault_block,
)
from amsv_blocks.vessel import DEFAULT_PARAMS as VESSEL


def test_remaining_moment_from_the_actuators_figures():
    assert TUNNEL_THRUST_N * sum(TUNNEL_ARMS_M) == pytest.approx(SUPPLY_TAU_R_MAX, rel=1e-15)
    assert remaining_yaw_moment(30.0) == pytest.approx(1.5e5 * 22.0)
    assert remaining_yaw_moment(22.0) == pytest.approx(1.5e5 * 30.0)
    with pytest.raises(ValueError, match="arm_lost"):
        remaining_yaw_moment(25.0)


def test_fault_entries_are_checked_and_named():
    f = make_fault("gnss_jump", 10.0, 5.0)
    assert f["jump_m"] == 10.0 and f.end == 15.0
    with pytest.raises(ValueError, match="kind"):
        make_fault("gps_loss", 0.0, 1.0)
    with pytest.raises(ValueError, match="duration"):
        make_fault("gnss_outage", 0.0, 0.0)
    with pytest.raises(ValueError, match="magnitude|unknown key"):
        make_fault("gnss_outage", 0.0, 1.0, magnitude=3.0)
    with pytest.raises(ValueError, match="arm_m"):
        make_fault("thruster_lost", 0.0, 1.0, arm_m=10.0)
    with pytest.raises(ValueError, match="at most one"):
        check_faults([{"kind": "thruster_lost", "start": 0, "duration": 1}, {"kind": "thruster_stuck", "start": 5, "duration": 1}])
    with pytest.raises(ValueError, match="start"):
        check_faults([{"kind": "gnss_outage", "duration": 1}])
    assert needs([f, make_fault("thruster_lost", 0, 1)]) == {"position_filter", "thruster"}
    assert set(FAULT_KINDS) == {"gnss_outage", "gnss_jump", "compass_freeze", "gyro_bias_step", "thruster_lost",
                                "thruster_stuck", "current_step"}


def test_windows_written_into_the_inputs():
    T = np.arange(0.0, 20.0, 0.5)
    base = {k: np.zeros_like(T) for k in ("gnss_out", "n_x", "n_y", "compass_frz", "b_r", "thr_lost")}
    faults = [dict(kind="gnss_outage", start=2.0, duration=3.0), dict(kind="gnss_jump", start=6.0, duration=1.0, jump_dir_deg=0.0),
              dict(kind="gyro_bias_step", start=10.0, duration=5.0, bias_degps=1.0), dict(kind="thruster_lost", start=1.0, duration=1.0)]  # fmt: skip
    out = apply_faults(faults, T, base)
    w = (T >= 2.0) & (T < 5.0)
    assert np.array_equal(out["gnss_out"], w.astype(float))
    assert np.array_equal(out["n_x"], 10.0 * ((T >= 6.0) & (T < 7.0)))
    np.testing.assert_allclose(out["n_y"], 0.0, atol=1e-12)
    np.testing.assert_allclose(out["b_r"], math.radians(1.0) * ((T >= 10.0) & (T < 15.0)))
    assert np.all(base["gnss_out"] == 0)  # not changed in place
    log = fault_log(faults, T)
    assert np.array_equal(log["gnss_outage"], out["gnss_out"])
    with pytest.raises(ValueError, match="cur_on"):
        apply_faults([dict(kind="current_step", start=0, duration=1)], T, base)


def _call(f, *args):
    return tuple(float(v) for v in f(*args))


def test_thruster_block_lost_and_stuck():
    blk = thruster_fault_block()
    other = remaining_yaw_moment(30.0)
    # lost: the command is limited to the other thruster's moment
    assert _call(blk.output, 0.0, [0.0], [7.0e6, 1.0, 0.0])[:2] == (pytest.approx(other), 1.0)
    assert _call(blk.output, 0.0, [0.0], [-1.0e6, 1.0, 0.0])[0] == -1.0e6
    # no fault: unchanged, the full moment available
    assert _call(blk.output, 0.0, [0.0], [7.0e6, 0.0, 0.0]) == (7.0e6, 0.0, pytest.approx(SUPPLY_TAU_R_MAX))
    # stuck holding h: h plus what the other can add
    h = 2.0e6
    assert _call(blk.output, 0.0, [h], [-7.0e6, 0.0, 1.0])[0] == pytest.approx(h - other)
    assert _call(blk.output, 0.0, [h], [3.0e6, 0.0, 1.0])[0] == pytest.approx(3.0e6)
    # h tracks the 30 m thruster's share (30/52) with the lag, and stops when stuck
    assert _call(blk.dynamics, 0.0, [0.0], [5.2e6, 0.0, 0.0])[0] == pytest.approx(3.0e6 / 1.0)
    assert _call(blk.dynamics, 0.0, [0.0], [5.2e6, 0.0, 1.0])[0] == 0.0


def test_current_block_is_the_damping_of_the_current():
    blk = current_fault_block({"cur_speed": 0.5, "cur_dir": math.pi / 2})
    # heading north, current east: all sway, d22 * 0.5
    out = _call(blk.output, 0.0, [], [1.0, 2.0, 3.0, 0.0, 1.0])
    assert out == (pytest.approx(1.0, abs=1e-6), pytest.approx(2.0 + VESSEL["d22"] * 0.5), 3.0, 1.0)
    assert _call(blk.output, 0.0, [], [1.0, 2.0, 3.0, 0.0, 0.0]) == (1.0, 2.0, 3.0, 0.0)


@pytest.fixture(scope="module")
def runs():
    """One short ALOS run on the feasible regime's straight, standard GNSS, per fault, and one without."""
    from amsv_blocks.analysis.studies import fair_protocol as fp
    from amsv_blocks.analysis.studies.faults import law_gains
    from amsv_blocks.systems.run import run_scenario

    gains = law_gains(fp.load_gains()["regimes"]["feasible"]["alos"], "alos")
    sc0 = dataclasses.replace(fp.regime_scenario("feasible"), position="gnss", y_e0_m=2.0, t_final_s=160.0)
    path = fp.regime_path("feasible")
    faults = {"none": (), "gnss_outage": (dict(kind="gnss_outage", start=60.0, duration=30.0),),
              "thruster_lost": (dict(kind="thruster_lost", start=60.0, duration=60.0),)}
    return {k: run_scenario("alos", dataclasses.replace(sc0, faults=f), params=gains, path=path) for k, f in faults.items()}


def test_loop_under_an_outage_dead_reckons_and_logs_it(runs):
    r = runs["gnss_outage"]
    t = r.t
    w = (t >= 60.0) & (t < 90.0)
    assert np.array_equal(r["gnss_ok"], (~w).astype(float))
    std = r["pos_std"]
    assert np.all(np.diff(std[w]) > 0)  # dead reckoning: the covariance grows through the outage
    assert std[np.searchsorted(t, 100.0)] < 0.5 * std[np.searchsorted(t, 89.9)]  # and falls with the fixes
    # before the outage the two runs are the same run
    k = np.searchsorted(t, 59.9)
    np.testing.assert_array_equal(r["y_e"][:k], runs["none"]["y_e"][:k])


def test_loop_with_a_lost_thruster_stays_inside_the_remaining_moment(runs):
    r = runs["thruster_lost"]
    t = r.t
    settled = (t >= 65.0) & (t < 120.0)  # 5 thruster time constants after the loss
    assert np.max(np.abs(r["tau_r"][settled])) <= remaining_yaw_moment(30.0) * (1 + 1e-6) + 0.01 * SUPPLY_TAU_R_MAX
    assert np.array_equal(r["thruster_fault"], ((t >= 60.0) & (t < 120.0)).astype(float))
    np.testing.assert_allclose(r["tau_r_avail"][settled], remaining_yaw_moment(30.0))


def test_fault_metrics_on_a_known_transient():
    from amsv_blocks.faults import fault_metrics

    t = np.arange(0.0, 200.0, 0.1)
    f = make_fault("gnss_outage", 50.0, 30.0)
    # |y_e| 1 m, a 10 m bump peaking at 90 s that decays by 120 s, then 1 m again
    ye = np.ones_like(t) + 9.0 * np.clip(1.0 - np.abs(t - 90.0) / 30.0, 0.0, None)
    m = fault_metrics(t, ye, f, band_m=2.0, lost_m=25.0, tau_r=np.zeros_like(t), tau_r_max=7.8e6)
    assert m["survived"] and m["ye_max_after_m"] == pytest.approx(10.0) and m["ye_max_during_m"] < 10.0
    # outside the 2 m band until |bump| < 1 m: 90 + 30 * (1 - 1/9) = 116.67 s, 36.67 s after the window
    assert m["recovery_s"] == pytest.approx(36.67, abs=0.11)
    assert fault_metrics(t, 30.0 * ye, f, band_m=2.0)["survived"] is False
    assert math.isnan(fault_metrics(t, 3.0 + 0 * t, f, band_m=2.0)["recovery_s"])  # never settles


def test_scenario_file_with_sensors_and_faults_round_trips():
    from amsv_blocks.app.scenario_toml import parse_scenario, scenario_to_toml
    from amsv_blocks.app.scenario_schema import ScenarioFileError

    text = """
[route]
poses = [[0, 0, 0], [2000, 0, 0]]
[guidance]
law = "alos"
[sensors]
position = "rtk"
gnss_rate_hz = 5.0
[[faults]]
kind = "gnss_outage"
start = 100
duration = 30
[[faults]]
kind = "thruster_lost"
start = 200
duration = 60
arm_m = 22
"""
    sf = parse_scenario(text)
    sc = sf.scenario
    assert sc.position == "rtk" and dict(sc.params)["gnss_rate_hz"] == 5.0
    assert [f.kind for f in sc.faults] == ["gnss_outage", "thruster_lost"] and sc.faults[1]["arm_m"] == 22.0
    assert sc.sensing_options() == {"navigation": True, "sensors": True, "position_filter": True, "faults": True}
    assert parse_scenario(scenario_to_toml(sf)).scenario == sc
    with pytest.raises(ScenarioFileError, match=r"faults\[0\].*gps_loss"):
        parse_scenario(text.replace('"gnss_outage"', '"gps_loss"'))
    with pytest.raises(ScenarioFileError, match="position"):
        parse_scenario(text.replace('"rtk"', '"dgps"'))
    with pytest.raises(ScenarioFileError, match="duration"):
        parse_scenario(text.replace("duration = 30\n", ""))


@pytest.mark.parametrize("module, factory", [
    ("gnss", "gnss_block"), ("position_filter", "position_filter_block"), ("compass", "compass_block"),
    ("gyro", "gyro_block"), ("faults", "thruster_fault_block"), ("current_fault", "current_fault_block"),
    ("track_error", "track_error_block"),
])
def test_sensor_and_fault_blocks_compile_without_the_allocator(module, factory):
    # The compiled backend runs block functions with numba's allocator off
    # (_nrt=False): an array made inside one fails the whole loop's compile
    # and the run falls back to Python, 100x slower.
    import importlib

    numba = pytest.importorskip("numba")
    from amsv_blocks._factory import param_keys, prepared_params

    blk = getattr(importlib.import_module(f"amsv_blocks.{module}"), factory)()
    spec = blk.spec
    rng = np.random.default_rng(3)
    x = 1.0 + rng.random(len(spec.states))
    u = 0.5 + rng.random(len(spec.inputs))
    for fn in (spec.output, spec.update):
        if fn is None:
            continue
        full = prepared_params(spec, dict(blk.params))
        args = [float(full[k]) for k in param_keys(fn)]
        got = numba.njit(fn, _nrt=False)(0.0, x, u, *args)
        np.testing.assert_allclose(np.asarray(got, float), np.asarray(fn(0.0, x, u, *args), float), rtol=1e-12,
                                   atol=1e-15, err_msg=f"{module}.{fn.__name__}")


def test_observer_limited_to_the_position_error():
    from scipy import signal

    from amsv_blocks.eso import NOISE_BETA_TOL, noise_limited_gains

    l1, l2, speed = 20.0, 187.42, 2.25
    sigma = math.hypot(1.5, 1.0)  # the standard receiver, white and wander
    m1, m2 = noise_limited_gains(l1, l2, sigma)
    # the linearised transfer y_e error -> beta_hat, lambda2 s / (s^2 + lambda1 s + U lambda2):
    # between its roots its gain is lambda2 / lambda1, now sigma of position error gives beta_tol
    w_mid = math.sqrt(speed * m2)
    _, h = signal.freqs([m2, 0.0], [1.0, m1, speed * m2], worN=[w_mid])
    assert abs(h[0]) == pytest.approx(m2 / m1, rel=1e-12)
    assert m2 / m1 * sigma == pytest.approx(NOISE_BETA_TOL, rel=1e-12)
    # the polynomial's damping is kept, its roots slowed by the same factor
    assert m1 / (2 * math.sqrt(speed * m2)) == pytest.approx(l1 / (2 * math.sqrt(speed * l2)), rel=1e-12)
    assert l1 / m1 == pytest.approx(322.0, rel=0.01)
    # a centimetre position or an observer already slow enough is left alone
    assert noise_limited_gains(20.0, 0.4444, sigma) == (20.0, 0.4444)
    assert noise_limited_gains(l1, l2, 0.0) == (l1, l2)
    with pytest.raises(ValueError, match="sigma_m"):
        noise_limited_gains(l1, l2, -1.0)
    with pytest.raises(ValueError, match="lambda2"):
        noise_limited_gains(l1, 0.0, sigma)


def test_a_loop_with_a_receiver_slows_its_observer():
    from amsv_blocks.analysis.studies import fair_protocol as fp
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.start import sensed_observer_gains, sensing_params

    path = fp.regime_path("feasible")
    gains = {"lambda2": 187.42}
    got = {}
    for level in ("ideal", "gnss", "rtk"):
        sc = dataclasses.replace(fp.regime_scenario("feasible"), position=level, navigation=True)
        loop = build_loop("eso-los", path, {**sc.block_params("eso-los"), **sensing_params(sc), **gains},
                          **sc.loop_options())
        got[level] = sensed_observer_gains(loop)
    assert got["ideal"] == {}  # the true position: the tuned observer, unchanged
    assert got["gnss"]["lambda1"] == pytest.approx(20.0 / 322.0, rel=0.01)
    assert got["rtk"]["lambda1"] == pytest.approx(20.0 / 4.0, rel=0.01)
    alos = build_loop("alos", path, sensing_params(dataclasses.replace(fp.regime_scenario("feasible"), position="gnss")),
                      **dataclasses.replace(fp.regime_scenario("feasible"), position="gnss").loop_options())
    assert sensed_observer_gains(alos) == {}
