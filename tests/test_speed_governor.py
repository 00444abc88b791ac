"""The speed governor: its reduced speed against the steady-turn closed form, its transition, its loop."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.actuator import SUPPLY_TAU_R_MAX
from amsv_blocks.faults import remaining_yaw_moment
from amsv_blocks.speed_governor import (
    DEFAULT_PARAMS,
    fault_speed,
    speed_governor_block,
    turn_moment,
    zero_moment_speed,
)
from amsv_blocks.steady_turn import VesselModel, sea_load, steady_turn, steady_turn_diagonal
from amsv_blocks.vessel import DEFAULT_PARAMS as VESSEL

KAPPA = 1.0 / 300.0  # the fault study's turn (1/m)
MARGIN = sea_load("yaw").margin(2.0)  # the sea's 2-sigma yaw margin at H1/3 = 3.8 m (N m)


def _u0():
    m11, m22, d22, d33 = VESSEL["m11"], VESSEL["m22"], VESSEL["d22"], VESSEL["d33"]
    return math.sqrt(d33 * d22 / ((m22 - m11) * m11))


def _U_of_u(u, kappa):
    # u = U cos(beta), tan(beta) = -m11 U kappa / d22  =>  U^2 = u^2 / (1 - (m11 kappa u / d22)^2)
    a = VESSEL["m11"] * kappa / VESSEL["d22"]
    return u / math.sqrt(1.0 - (a * u) ** 2)


# ---------------------------------------------------------------------------------------------
# the reduced speed
# ---------------------------------------------------------------------------------------------


def test_turn_moment_is_the_steady_turn_s_at_the_same_surge_speed():
    for u in (0.8, 1.5, 2.0, 2.25, 2.8):
        U = _U_of_u(u, KAPPA)
        turn = steady_turn_diagonal(U, KAPPA)
        assert float(turn["u"]) == pytest.approx(u, rel=1e-12)
        assert float(turn_moment(u, KAPPA)) == pytest.approx(float(turn["tau_r"]), rel=1e-10)
        # and the general model's root search, on the diagonal model
        assert float(turn_moment(u, KAPPA)) == pytest.approx(steady_turn(U, KAPPA, VesselModel.from_params()).tau_r,
                                                           rel=1e-8)
    assert np.isnan(turn_moment(3.0, 0.02))  # m11 kappa u > d22: no steady turn


def test_zero_moment_speed_is_the_closed_form_and_needs_no_moment():
    assert zero_moment_speed() == pytest.approx(_u0(), rel=1e-15)
    assert zero_moment_speed() == pytest.approx(1.7787, abs=1e-4)
    for kappa in (1e-3, KAPPA, 0.01):
        assert abs(float(turn_moment(zero_moment_speed(), kappa))) < 1e-6 * SUPPLY_TAU_R_MAX


def test_one_thruster_lost_no_speed_keeps_the_sea_margin_so_the_largest_margin_s_speed():
    # 30 m thruster lost: 3.3e6 N m left, less than the sea's 3.36e6 alone
    avail = remaining_yaw_moment(30.0)
    assert avail < MARGIN
    u = fault_speed(KAPPA, avail, u_max=2.25)
    assert u == pytest.approx(_u0(), rel=1e-12)
    assert DEFAULT_PARAMS["gov_u_fault"] == pytest.approx(u, rel=1e-12)  # the block's default is this case


def test_22m_thruster_lost_the_fastest_holdable_speed():
    avail = remaining_yaw_moment(22.0)  # 4.5e6 N m
    free = avail - MARGIN
    assert abs(float(turn_moment(2.25, KAPPA))) > free  # the cruise does not hold it
    u = fault_speed(KAPPA, avail, u_max=2.25)
    assert _u0() < u < 2.25
    # on the boundary: the steady turn's moment (closed form of steady_turn_diagonal) is what is left
    U = _U_of_u(u, KAPPA)
    assert abs(float(steady_turn_diagonal(U, KAPPA)["tau_r"])) == pytest.approx(free, rel=1e-9)
    assert abs(float(turn_moment(u + 1e-3, KAPPA))) > free  # faster is not holdable


def test_full_thrusters_keep_the_cruise_and_the_floor_holds():
    assert fault_speed(KAPPA, SUPPLY_TAU_R_MAX, u_max=2.25) == 2.25
    # above the zero-moment speed the floor is the best there is
    assert fault_speed(KAPPA, 1e6, u_max=2.25, u_min=2.0) == 2.0
    # a straight path: slowing does not help, keep the cruise
    assert fault_speed(0.0, 1e6, u_max=2.25) == 2.25


@pytest.mark.parametrize("kwargs, name", [
    (dict(kappa_max=math.nan, tau_r_avail=1e6, u_max=2.0), "kappa_max"),
    (dict(kappa_max=KAPPA, tau_r_avail=-1.0, u_max=2.0), "tau_r_avail"),
    (dict(kappa_max=KAPPA, tau_r_avail=1e6, u_max=0.0), "u_max"),
    (dict(kappa_max=KAPPA, tau_r_avail=1e6, u_max=2.0, u_min=0.0), "u_min"),
    (dict(kappa_max=KAPPA, tau_r_avail=1e6, u_max=2.0, u_min=2.5), "u_min"),
    (dict(kappa_max=KAPPA, tau_r_avail=1e6, u_max=2.0, n_scan=1), "n_scan"),
])
def test_bad_values_are_named(kwargs, name):
    kappa = kwargs.pop("kappa_max")
    avail = kwargs.pop("tau_r_avail")
    with pytest.raises(ValueError, match=name):
        fault_speed(kappa, avail, **kwargs)


@settings(max_examples=40, deadline=None)
@given(kappa=st.floats(0.0, 0.01), avail=st.floats(5e5, 8e6), u_max=st.floats(1.2, 3.0))
def test_fault_speed_is_the_fastest_holdable_or_the_best_margin(kappa, avail, u_max):
    u = fault_speed(kappa, avail, u_max=u_max)
    assert 1.0 - 1e-12 <= u <= u_max
    free = avail - MARGIN

    def g(v):
        m = np.abs(turn_moment(v, kappa))
        return np.where(np.isfinite(m), free - m, -np.inf)

    faster = np.linspace(u, u_max, 200)[1:]
    if float(g(u)) >= -1e-6 * SUPPLY_TAU_R_MAX:  # holdable: nothing faster is
        assert not np.any(g(faster[faster > u + 1e-6]) >= 0.0)
    else:  # nothing holdable: no speed leaves more margin
        assert float(g(u)) >= float(np.max(g(np.linspace(1.0, u_max, 400)))) - 1e-6 * SUPPLY_TAU_R_MAX


# ---------------------------------------------------------------------------------------------
# the block
# ---------------------------------------------------------------------------------------------


def _run_block(blk, t, u_c, avail, dt):
    """RK4 of the block alone on the grid ``t`` (inputs held per step); outputs per step."""
    x = np.zeros(2)
    out = []
    for k, tk in enumerate(t):
        uk = np.array([u_c, 0.0, avail[k]])
        out.append(np.asarray(blk.output(tk, x, uk), float))
        f = lambda xx: np.asarray(blk.dynamics(tk, xx, uk), float)  # noqa: E731
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.array(out)


def test_block_reaches_the_reduced_speed_with_its_time_constant_and_returns():
    T, u_c, u_f = 10.0, 2.25, 1.8
    blk = speed_governor_block({"gov_T": T, "gov_u_fault": u_f})
    dt = 0.01
    t = np.arange(0.0, 300.0, dt)
    t0, t1 = 20.0, 150.0
    avail = np.where((t >= t0) & (t < t1), remaining_yaw_moment(30.0), SUPPLY_TAU_R_MAX)
    y = _run_block(blk, t, u_c, avail, dt)
    u_ref, u_dot, active = y[:, 0], y[:, 1], y[:, 2]

    def step(tau):  # two lags of T in series: 1 - (1 + tau/T) e^(-tau/T)
        tau = np.maximum(tau, 0.0)
        return 1.0 - (1.0 + tau / T) * np.exp(-tau / T)

    w = (t >= t0) & (t < t1)
    np.testing.assert_allclose(u_ref[w], u_c - (u_c - u_f) * step(t[w] - t0), atol=1e-6)
    assert u_ref[np.searchsorted(t, t0 + 3.89 * T)] == pytest.approx(u_c - 0.9 * (u_c - u_f), abs=1e-3)
    # back to the cruise speed the same way, from where it was at the fault's end
    k1 = np.searchsorted(t, t1)
    e1 = u_ref[k1] - u_c  # settled: its rate is e^-13 of the step's
    a = t >= t1
    np.testing.assert_allclose(u_ref[a], u_c + e1 * (1.0 - step(t[a] - t1)), atol=1e-5)
    assert u_ref[-1] == pytest.approx(u_c, abs=1e-5)  # 15 T after: 16 e^-15 of the step
    np.testing.assert_array_equal(u_ref[t < t0], u_c)  # nothing before the fault
    np.testing.assert_array_equal(active, w.astype(float))
    # smooth: u_ref_dot is continuous (no jump at either switch) and the derivative of u_ref
    assert np.max(np.abs(np.diff(u_dot))) < 2 * dt * (u_c - u_f) / T**2
    # (trapezoid of the rate against the step of u_ref: second order away from the switches, where the
    # second derivative jumps by (u_c - u_f) / T^2)
    np.testing.assert_allclose(np.diff(u_ref) / dt, 0.5 * (u_dot[1:] + u_dot[:-1]), atol=dt * (u_c - u_f) / T**2)
    assert np.min(u_dot) == pytest.approx(-(u_c - u_f) / (math.e * T), rel=1e-3)  # its largest rate


def test_block_never_speeds_up_and_validates():
    blk = speed_governor_block({"gov_u_fault": 2.5})
    # cruise slower than the reduced speed: the fault changes nothing
    assert np.allclose(blk.dynamics(0.0, np.zeros(2), np.array([2.0, 0.0, 1e6])), 0.0)
    assert tuple(blk.output(0.0, np.zeros(2), np.array([2.0, 0.1, 1e6]))) == (2.0, 0.1, 0.0)
    for key in DEFAULT_PARAMS:
        with pytest.raises(ValueError, match=key):
            speed_governor_block({key: -1.0})


def test_block_functions_compile_without_the_allocator():
    numba = pytest.importorskip("numba")
    from amsv_blocks._factory import param_keys, prepared_params

    blk = speed_governor_block()
    spec = blk.spec
    x = np.array([-0.2, -0.01])
    for avail in (3.3e6, SUPPLY_TAU_R_MAX):
        u = np.array([2.25, 0.0, avail])
        for fn in (spec.output, spec.update):
            full = prepared_params(spec, dict(blk.params))
            args = [float(full[k]) for k in param_keys(fn)]
            got = numba.njit(fn, _nrt=False)(0.0, x, u, *args)
            np.testing.assert_array_equal(np.asarray(got, float), np.asarray(fn(0.0, x, u, *args), float))


# ---------------------------------------------------------------------------------------------
# in the loop
# ---------------------------------------------------------------------------------------------


def _scenario(start: float, t_final: float = 12.0, governor: bool = True):
    from amsv_blocks.analysis.studies import fair_protocol as fp

    return dataclasses.replace(fp.regime_scenario("feasible"), y_e0_m=2.0, t_final_s=t_final, speed_governor=governor,
                               faults=(dict(kind="thruster_lost", start=start, duration=60.0),))


def test_the_loop_without_a_fault_is_bit_identical_and_with_one_slows():
    from amsv_blocks.systems.run import run_scenario

    idle_gov = run_scenario("ft-eso-los", _scenario(start=100.0), backend="python")  # the fault after the run
    idle = run_scenario("ft-eso-los", _scenario(start=100.0, governor=False), backend="python")
    assert "u_ref_gov" in idle_gov.signals and "u_ref_gov" not in idle.signals
    for name in idle.signals:  # every output and state of the loop without the governor
        np.testing.assert_array_equal(idle_gov[name], idle[name], err_msg=name)
    np.testing.assert_array_equal(idle_gov["u_ref_gov"], 2.25)
    acting = run_scenario("ft-eso-los", _scenario(start=2.0), backend="python")
    t = acting.t
    assert np.all(acting["u_ref_gov"][t < 2.0] == 2.25)
    tau, T = t[-1] - 2.0, DEFAULT_PARAMS["gov_T"]
    expected = 2.25 - (2.25 - DEFAULT_PARAMS["gov_u_fault"]) * (1.0 - (1.0 + tau / T) * math.exp(-tau / T))
    assert acting["u_ref_gov"][-1] == pytest.approx(expected, abs=1e-6)
    assert acting["u"][-1] < idle["u"][-1]


def test_the_option_needs_the_fault_blocks():
    from amsv_blocks.analysis.studies import fair_protocol as fp
    from amsv_blocks.systems.loops import build_loop

    with pytest.raises(ValueError, match="speed_governor"):
        build_loop("alos", fp.regime_path("feasible"), speed_governor=True)
    with pytest.raises(ValueError, match="speed_governor"):
        build_loop("alos", fp.regime_path("feasible"), faults=True, speed_governor=1)


def test_on_by_default_with_the_fault_blocks_only():
    from amsv_blocks.analysis.studies import fair_protocol as fp
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.scenario import Scenario

    path = fp.regime_path("feasible")
    assert "u_ref_gov" in build_loop("alos", path, faults=True).output_labels
    assert "u_ref_gov" not in build_loop("alos", path, faults=True, speed_governor=False).output_labels
    assert "u_ref_gov" not in build_loop("alos", path).output_labels
    assert Scenario().speed_governor and "speed_governor" not in Scenario().loop_options()
    off = dataclasses.replace(_scenario(start=100.0), speed_governor=False)
    assert off.loop_options()["speed_governor"] is False and _scenario(start=100.0).loop_options()["speed_governor"]


def test_the_scenario_s_reduced_speed_from_its_path_and_thruster():
    from amsv_blocks.systems.start import governed_speed, sensing_params

    sc = _scenario(start=100.0)
    assert sensing_params(sc)["gov_u_fault"] == pytest.approx(_u0(), rel=1e-12)
    assert governed_speed(sc, 22.0) == pytest.approx(fault_speed(sc.path().peak_abs_kappa(), 4.5e6, u_max=2.25))
    assert "gov_u_fault" not in sensing_params(dataclasses.replace(sc, speed_governor=False))
    assert sensing_params(sc.with_params(gov_u_fault=2.0))["thr_arm_m"] == 30.0
    assert "gov_u_fault" not in sensing_params(sc.with_params(gov_u_fault=2.0))  # the given value stays


def test_a_scenario_file_turns_it_on_and_round_trips():
    from amsv_blocks.app.scenario_file import ScenarioFileError, parse_scenario, scenario_to_toml

    text = ('[route]\nwaypoints = [[0, 0], [1000, 0]]\n[guidance]\nspeed_governor = true\n'
            '[[faults]]\nkind = "thruster_lost"\nstart = 10\nduration = 20\n')
    sf = parse_scenario(text, source="case.toml")
    assert sf.scenario.speed_governor and sf.scenario.loop_options()["speed_governor"]
    assert parse_scenario(scenario_to_toml(sf), source="again.toml").scenario.speed_governor
    with pytest.raises(ScenarioFileError, match="speed_governor"):
        parse_scenario(text.replace("= true", "= 1"), source="case.toml")


@pytest.mark.slow
def test_compiled_loop_is_the_python_loop():
    from amsv_blocks.systems.run import run_scenario

    sc = _scenario(start=2.0, t_final=20.0)
    a = run_scenario("alos", sc, backend="python")
    b = run_scenario("alos", sc, backend="numba")
    for name in ("u_ref_gov", "u", "y_e", "tau_r", "governor_active"):
        np.testing.assert_allclose(b[name], a[name], rtol=1e-12, atol=1e-12, err_msg=name)
