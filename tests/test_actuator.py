"""Actuator block: saturation, lag, rate limit, identity when off; anti-windup on toy loops."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks import actuator as act
from amsv_blocks.simulate import simulate

finite = st.floats(min_value=-1e9, max_value=1e9, allow_nan=False)
limits = st.floats(min_value=1e-3, max_value=1e9, allow_nan=False)


# --- the block -------------------------------------------------------------


def test_defaults_give_the_static_identity_without_states():
    blk = act.actuator_block()
    assert blk.nstates == 0 and blk.spec is act.SPEC
    # rows: tau_u, tau_r, tau_r_sat; columns: tau_u_c, tau_r_c
    assert blk.spec.feedthrough_matrix().tolist() == [[True, False], [False, True], [False, True]]


@settings(max_examples=200, deadline=None)
@given(finite, finite)
def test_identity_when_off_is_exact(a, b):
    blk = act.actuator_block()
    y = blk.output(0.0, np.zeros(0), np.array([a, b]))
    assert y[0] == a and y[1] == b and y[2] == b  # bit for bit, not approximately


@settings(max_examples=200, deadline=None)
@given(finite, finite, limits, limits)
def test_saturation_holds_and_is_a_clip(a, b, lu, lr):
    blk = act.actuator_block({"tau_u_max": lu, "tau_r_max": lr})
    y = blk.output(0.0, np.zeros(0), np.array([a, b]))
    assert abs(y[0]) <= lu and abs(y[1]) <= lr
    assert y[0] == float(np.clip(a, -lu, lu)) and y[1] == float(np.clip(b, -lr, lr))


def test_supply_limits_match_the_controllers_constants_and_source():
    from amsv_blocks.heading import SUPPLY_TAU_R_MAX
    from amsv_blocks.surge import SUPPLY_TAU_U_MAX

    assert act.SUPPLY_TAU_U_MAX == SUPPLY_TAU_U_MAX and act.SUPPLY_TAU_R_MAX == SUPPLY_TAU_R_MAX
    # supply.py: K = diag(2.4, 2.4, 17.6, 17.6), n_max = (250, 250, 160, 160), yaw arms 30 and 22 m
    assert act.SUPPLY_TAU_U_MAX == pytest.approx(9.0112e5)
    assert act.SUPPLY_TAU_R_MAX == pytest.approx(7.8e6)


def _step(blk, T, cmd):
    return simulate(blk, T, U={"tau_u_c": cmd[0], "tau_r_c": cmd[1]}, X0=0.0)


def test_lag_step_response_is_one_minus_exp():
    T_u, T_r = 1.0, 2.5
    blk = act.actuator_block({"T_u_act": T_u, "T_r_act": T_r})
    assert blk.nstates == 2 and blk.spec is act.SPEC_LAG
    T = np.arange(0.0, 10.0 + 1e-9, 0.01)
    resp = _step(blk, T, (3.0e5, -2.0e6))
    np.testing.assert_allclose(resp.outputs["tau_u"], 3.0e5 * (1 - np.exp(-T / T_u)), rtol=1e-8, atol=1e-3)
    np.testing.assert_allclose(resp.outputs["tau_r"], -2.0e6 * (1 - np.exp(-T / T_r)), rtol=1e-8, atol=1e-2)


def test_the_saturated_command_passes_straight_through_the_lag():
    """``tau_r_sat = sat(tau_r_c)`` at once, while ``tau_r`` lags: the anti-windup sees saturation only."""
    lim = 7.8e6
    blk = act.actuator_block({"T_u_act": 1.0, "T_r_act": 1.0, "tau_r_max": lim})
    assert blk.spec.feedthrough_matrix().tolist() == [[False, False], [False, False], [False, True]]
    T = np.arange(0.0, 5.0 + 1e-9, 0.01)
    below, above = _step(blk, T, (0.0, 0.5 * lim)), _step(blk, T, (0.0, 3.0 * lim))
    np.testing.assert_array_equal(below.outputs["tau_r_sat"], 0.5 * lim)  # no saturation: no excess
    np.testing.assert_array_equal(above.outputs["tau_r_sat"], lim)
    assert below.outputs["tau_r"][1] < 0.01 * lim  # the applied moment is still lagging
    from amsv_blocks.ilos import ilos_aw_update, ilos_update

    # unsaturated, lagging: the ILOS integrator runs as the plain law (gate 1)
    u = np.array([12.0, 0.0, 2.25, 0.5 * lim, 0.5 * lim])
    assert ilos_aw_update(0.0, np.array([0.3]), u, 80.0, 4.0, 381.0, 0.0) == ilos_update(0.0, np.array([0.3]), u[:3], 80.0, 4.0, 381.0, 0.0)


def test_lag_saturates_the_command_before_lagging():
    lim = act.SUPPLY_TAU_R_MAX
    blk = act.actuator_block({"T_u_act": 1.0, "T_r_act": 1.0, **act.SUPPLY_LIMITS})
    T = np.arange(0.0, 20.0 + 1e-9, 0.02)
    resp = _step(blk, T, (1e9, -1e12))
    assert np.all(np.abs(resp.outputs["tau_r"]) <= lim)
    np.testing.assert_allclose(resp.outputs["tau_r"], -lim * (1 - np.exp(-T)), rtol=1e-7, atol=1e-3)
    assert resp.outputs["tau_u"][-1] == pytest.approx(act.SUPPLY_TAU_U_MAX, rel=1e-8)


def test_rate_limit_gives_a_ramp_then_the_lag():
    rate, T_lag, target = 1.0e6, 1.0, 5.0e6
    blk = act.actuator_block({"T_u_act": T_lag, "T_r_act": T_lag, "rate_r_max": rate})
    T = np.arange(0.0, 10.0 + 1e-9, 0.01)
    y = _step(blk, T, (0.0, target)).outputs["tau_r"]
    # Ramp at `rate` until the lag's own rate (target - tau)/T falls below it:
    # tau = target - rate T at t1 = (target - rate T) / rate, then exponential.
    t1 = (target - rate * T_lag) / rate
    ramp = T <= t1
    np.testing.assert_allclose(y[ramp], rate * T[ramp], rtol=1e-9, atol=1e-3)
    after = T > t1 + 0.05
    expected = target - rate * T_lag * np.exp(-(T[after] - t1) / T_lag)
    np.testing.assert_allclose(y[after], expected, rtol=2e-4)


@pytest.mark.parametrize(
    "params, match",
    [
        ({"tau_r_max": 0.0}, "tau_r_max"),
        ({"tau_u_max": -1.0}, "tau_u_max"),
        ({"tau_u_max": float("nan")}, "tau_u_max"),
        ({"T_u_act": -1.0}, "T_u_act"),
        ({"T_u_act": 1.0}, "T_r_act"),  # a lag on one channel only
        ({"rate_r_max": 1e6}, "T_u_act"),  # a rate limit without a lag
        ({"tau_u_c": 1.0}, "unknown"),
    ],
)
def test_bad_parameters_raise_naming_them(params, match):
    with pytest.raises(ValueError, match=match):
        act.actuator_block(params)


def test_static_block_refuses_a_lag_at_simulation_time():
    blk = act.actuator_block()
    with pytest.raises(ValueError, match="T_r_act"):
        blk.validated_params({"T_r_act": 1.0})
    lagged = act.actuator_block({"T_u_act": 1.0, "T_r_act": 1.0})
    with pytest.raises(ValueError, match="T_u_act"):
        lagged.validated_params({"T_u_act": 0.0})


def test_block_pickles():
    import pickle

    blk = act.actuator_block({"T_u_act": 1.0, "T_r_act": 1.0})
    again = pickle.loads(pickle.dumps(blk))
    x, u = np.array([1.0, 2.0]), np.array([3.0, 4.0])
    assert np.array_equal(again.dynamics(0.0, x, u), blk.dynamics(0.0, x, u))


# --- the loop: identity when off, bit for bit; the limits hold when on ------


def test_supply_limits_are_off_by_default_and_set_by_the_option():
    from amsv_blocks.systems.loops import actuator_params

    assert actuator_params() == {}
    on = actuator_params(actuator_limits=True)
    assert on == {**act.SUPPLY_LIMITS, "T_u_act": act.SUPPLY_T_THRUSTER, "T_r_act": act.SUPPLY_T_THRUSTER}
    # a key given to the loop wins over the option's value
    assert actuator_params({"T_r_act": 0.2}, actuator_limits=True)["T_r_act"] == 0.2


@pytest.mark.parametrize("guidance", ["ft-eso-los", "ilos"])
def test_loop_with_actuator_off_reproduces_the_unlimited_loop_bit_for_bit(guidance):
    """``actuator_limits=False`` (static identity) against ``actuator_limits=True``
    with limits no command of this run reaches (1e20, no lag): the clip is exact below its
    limit, so every output and state agrees bit for bit; the state vector has
    no actuator states. (The stored pre-actuator run is in test_loops.)"""
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.start import input_signals, scenario_initial_state
    from amsv_blocks.systems.scenario import quick_scenario

    sc = quick_scenario(t_final_s=40.0)
    params = sc.block_params(guidance)
    T = np.arange(0.0, 40.0 + 1e-9, sc.dt_s)
    U = input_signals(sc, T, seed=1)
    off = build_loop(guidance, sc.path(), params, actuator_limits=False)
    # the option on, its limits and lag overridden by keys: far limits, no lag
    unreached = {"tau_u_max": 1e20, "tau_r_max": 1e20, "T_u_act": 0.0, "T_r_act": 0.0}
    far = build_loop(guidance, sc.path(), {**params, **unreached}, actuator_limits=True, heading="paper")
    assert {s.name: s for s in far.syslist}["actuator"].params["tau_r_max"] == 1e20
    assert not any(n.startswith("actuator_") for n in off.state_labels)
    assert off.state_labels == far.state_labels
    a = simulate(off, T, U=U, X0=scenario_initial_state(off, sc))
    b = simulate(far, T, U=U, X0=scenario_initial_state(far, sc))
    for name in ("y_e", "psi", "tau_r", "tau_u", "tau_r_c", "tau3_hat", "beta_hat"):
        assert np.array_equal(a.outputs[name], b.outputs[name]), name
    assert np.array_equal(a.outputs["tau_r"], a.outputs["tau_r_c"])  # identity: applied == commanded
    assert np.array_equal(a.states, b.states)


def _straight_step(guidance, actuator_lag, t_final=150.0, step_deg=10.0, speed=2.0):
    """A loop on a straight line in a calm sea, started ``step_deg`` off the path
    heading: at t = 0 the heading law asks for 25 times the thrusters' moment, then 1e3 times."""
    from amsv_blocks.analysis.trim import straight_path
    from amsv_blocks.parameter_sets import PAPER_SECTION6
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.start import initial_state, input_signals
    from amsv_blocks.systems.scenario import quick_scenario

    path = straight_path(3000.0)
    sc = quick_scenario(t_final, u_cruise=speed, hs_m=0.01)
    T = np.arange(0.0, t_final + 1e-9, sc.dt_s)
    params = {"hs": 0.01} if actuator_lag else {"hs": 0.01, "T_u_act": 0.0, "T_r_act": 0.0}
    # the loop these bounds were measured on: the paper's literal look-ahead, a 0.5 rad/s command filter
    params["omega_f"] = 0.5
    if guidance == "ft-eso-los":
        params["Delta"] = PAPER_SECTION6["Delta"]
    # the paper's heading law in saturation (the thrusters' own loop: tests/test_heading_lag.py)
    loop = build_loop(guidance, path, params, actuator_limits=True, heading="paper")
    X0 = initial_state(loop, path, s0=100.0, psi_offset=math.radians(step_deg), u0=speed)
    return T, simulate(loop, T, U=input_signals(sc, T, seed=1), X0=X0).outputs


@pytest.mark.parametrize("guidance", ["ft-eso-los", "alos", "ilos", "eso-los", "los-true-beta"])
def test_saturation_holds_in_every_loop_and_the_step_stays_bounded(guidance):
    """Limits on (no lag), every law: the applied forces never pass the supply
    vessel's limits while the commands do by far; the ship slews at the yaw rate
    the tunnel thrusters hold (``tau_r_max / d33 = 0.020 rad/s``, a little more
    with the Munk moment), stays near the path and leaves saturation."""
    T, o = _straight_step(guidance, actuator_lag=False)
    assert np.all(np.abs(o["tau_r"]) <= act.SUPPLY_TAU_R_MAX)
    assert np.all(np.abs(o["tau_u"]) <= act.SUPPLY_TAU_U_MAX)
    assert np.abs(o["tau_r_c"][:40]).min() > 10 * act.SUPPLY_TAU_R_MAX  # far beyond the thrusters
    assert np.abs(o["tau_r_c"]).max() > 500 * act.SUPPLY_TAU_R_MAX
    sat = np.abs(o["tau_r_c"]) > act.SUPPLY_TAU_R_MAX
    assert np.array_equal(o["tau_r"][~sat], o["tau_r_c"][~sat])  # the identity inside the limits
    assert np.array_equal(np.abs(o["tau_r"][sat]), np.full(sat.sum(), act.SUPPLY_TAU_R_MAX))
    assert np.abs(o["r"]).max() < 0.025
    assert np.abs(o["y_e"]).max() < 25.0
    assert not sat[T > 100.0].any()  # out of saturation, and it stays out


def test_with_the_supply_lag_the_loop_stays_bounded():
    """``actuator_limits=True`` as it comes (limits and the 1 s lag): with the
    paper's heading gains the loop chatters at the limit (docs/actuators.md),
    bounded, and the lagged actuator starts at its steady thrust."""
    T, o = _straight_step("ft-eso-los", actuator_lag=True)
    assert np.all(np.abs(o["tau_r"]) <= act.SUPPLY_TAU_R_MAX)
    assert np.all(np.abs(o["tau_u"]) <= act.SUPPLY_TAU_U_MAX)
    assert np.all(np.isfinite(o["psi"])) and np.abs(o["r"]).max() < 0.025
    assert np.abs(o["y_e"]).max() < 25.0
    assert np.abs(o["u"] - 2.0).max() < 0.05  # the surge speed held throughout


# --- the TSM heading law in saturation, and why the FGO must see the applied moment


def _yaw_loop(fgo_sees_applied: bool, limit: float, lag: float = 0.0, k4=None):
    """Vessel at rest + TSM heading control (50) + FGO + actuator, psi_d an input."""
    from amsv_blocks.fgo import fgo_block
    from amsv_blocks.heading import heading_block
    from amsv_blocks.vessel import vessel_block

    ap = {"tau_r_max": limit} if lag == 0.0 else {"tau_r_max": limit, "T_u_act": lag, "T_r_act": lag}
    # the heading law has no clip of its own: the actuator holds the one limit
    heading = heading_block({"k4": k4} if k4 is not None else None)
    blocks = [vessel_block(name="vessel"), heading, fgo_block(name="fgo"), act.actuator_block(ap)]
    fgo_tau_r = "actuator.tau_r" if fgo_sees_applied else "heading.tau_r"
    conns = [
        ["heading.psi", "vessel.psi"], ["heading.r", "vessel.r"], ["heading.U", "vessel.U"],
        ["heading.beta_hat", "vessel.beta"], ["heading.tau3_hat", "fgo.tau3_hat"],
        ["fgo.U", "vessel.U"], ["fgo.beta_hat", "vessel.beta"], ["fgo.r", "vessel.r"],
        ["fgo.tau_u", "actuator.tau_u"], ["fgo.tau_r", fgo_tau_r],
        ["actuator.tau_r_c", "heading.tau_r"],
        ["vessel.tau_u", "actuator.tau_u"], ["vessel.tau_r", "actuator.tau_r"],
    ]
    return ct.interconnect(
        blocks,
        connections=conns,
        inplist=[["heading.psi_d"], ["heading.psi_d_dot"], ["heading.psi_d_ddot"], ["actuator.tau_u_c"],
                 ["vessel.tau_d[0]"], ["vessel.tau_d[1]"], ["vessel.tau_d[2]"]],
        inputs=["psi_d", "psi_d_dot", "psi_d_ddot", "tau_u_c", "d0", "d1", "d2"],
        outlist=["vessel.psi", "vessel.r", "actuator.tau_r", "heading.tau_r", "fgo.tau3_hat", "heading.s_psi"],
        outputs=["psi", "r", "tau_r", "tau_r_c", "tau3_hat", "s_psi"],
        check_unused=False,  # the pose and surge outputs are not needed here
    )


def _yaw_step(loop, T, step_deg=90.0, d_yaw=5.0e5):
    return simulate(loop, T, U={"psi_d": math.radians(step_deg), "d2": d_yaw}, X0=0.0, dt=0.05)


def test_tsm_in_saturation_stays_bounded_and_reaches_the_heading():
    """A 90 deg step in psi_d, far beyond what 7.8e6 N m can follow at once.

    In saturation the applied moment sits at the limit (bang-bang), the
    heading slews and then converges; the controller has no state of its
    own to wind up.
    """
    lim = act.SUPPLY_TAU_R_MAX
    T = np.arange(0.0, 400.0 + 1e-9, 0.1)
    r = _yaw_step(_yaw_loop(True, lim), T)
    tau, tau_c, psi = r.outputs["tau_r"], r.outputs["tau_r_c"], r.outputs["psi"]
    assert np.all(np.abs(tau) <= lim)
    sat = np.abs(tau_c) > lim
    assert sat[:20].all()  # the command exceeds the limit at first
    assert np.abs(tau_c).max() > 10 * lim
    assert abs(math.degrees(psi[-1]) - 90.0) < 0.05
    assert np.abs(r.outputs["r"]).max() < 0.1  # bounded yaw rate
    # the FGO fed the applied moment estimates the true yaw disturbance
    assert r.outputs["tau3_hat"][-1] == pytest.approx(5.0e5, rel=2e-2)


def test_fgo_fed_the_commanded_moment_winds_up():
    """Fed tau_r_c instead of the applied tau_r, the FGO sees (tau_c - tau) as a
    disturbance and the controller subtracts it again: positive feedback of the
    unapplied part, the classic windup. The estimate runs away from the true
    5e5 N m and the heading does not settle like the applied-fed loop."""
    lim = act.SUPPLY_TAU_R_MAX
    T = np.arange(0.0, 400.0 + 1e-9, 0.1)
    good = _yaw_step(_yaw_loop(True, lim), T)
    try:
        bad = _yaw_step(_yaw_loop(False, lim), T)
    except Exception:  # diverged outright: windup shown
        return
    err_good = abs(good.outputs["tau3_hat"][-1] - 5.0e5)
    err_bad = np.abs(bad.outputs["tau3_hat"] - 5.0e5).max()
    assert err_bad > 10 * lim and err_bad > 1e3 * max(err_good, 1.0)


def test_tsm_with_a_short_lag_converges():
    lim = act.SUPPLY_TAU_R_MAX
    T = np.arange(0.0, 400.0 + 1e-9, 0.1)
    r = _yaw_step(_yaw_loop(True, lim, lag=0.2), T)
    assert np.all(np.abs(r.outputs["tau_r"]) <= lim)
    assert abs(math.degrees(r.outputs["psi"][-1]) - 90.0) < 1e-3


def test_tsm_with_the_supply_lag_limit_cycles_but_stays_bounded():
    """With the 1 s thruster lag the paper's yaw gains (bandwidth ~5 rad/s)
    lose their phase margin: saturated, the loop settles into a bang-bang limit
    cycle of under a degree around psi_d (docs/actuators.md); bounded, not
    converged. (Without the limit the same loop diverges.)"""
    lim = act.SUPPLY_TAU_R_MAX
    T = np.arange(0.0, 600.0 + 1e-9, 0.1)
    r = _yaw_step(_yaw_loop(True, lim, lag=act.SUPPLY_T_THRUSTER), T)
    assert np.all(np.abs(r.outputs["tau_r"]) <= lim)
    late = np.degrees(r.outputs["psi"][T > 300.0]) - 90.0
    assert np.abs(late).max() < 2.0
    assert np.ptp(late) > 0.1  # a limit cycle, not a fixed point


def test_tsm_with_a_detuned_reaching_gain_tolerates_the_lag():
    """k4 = 0.25 (a tenth of the paper's) converges with the 1 s lag, limited or not."""
    T = np.arange(0.0, 400.0 + 1e-9, 0.1)
    for lim in (act.SUPPLY_TAU_R_MAX, math.inf):
        r = _yaw_step(_yaw_loop(True, lim, lag=act.SUPPLY_T_THRUSTER, k4=0.25), T)
        late = np.degrees(r.outputs["psi"][T > 300.0]) - 90.0
        assert np.abs(late).max() < 1e-3


# --- anti-windup helpers on a toy PI loop -----------------------------------


def _pi_loop(mode: str, lim: float, kp=2.0, ki=0.5, k_aw=0.0):
    """x' = -x + tau, tau = sat(kp e + ki I), e = x_ref - x; I' per ``mode``."""

    def upd(t, x, u, p):
        xs, integ = x
        e = u[0] - xs
        tau_c = kp * e + ki * integ
        tau = act.saturate(tau_c, lim)
        if mode == "none":
            di = e
        elif mode == "clamp":
            di = act.aw_clamp_gate(tau_c - tau, e) * e  # d tau_c / d I = ki > 0
        else:
            di = act.aw_back_calculation(e, tau_c - tau, k_aw)
        return [-xs + tau, di]

    def out(t, x, u, p):
        e = u[0] - x[0]
        return [x[0], x[1], act.saturate(kp * e + ki * x[1], lim)]

    return ct.nlsys(upd, out, inputs=["x_ref"], outputs=["x", "I", "tau"], states=["x", "I"], name=f"pi_{mode}")


def test_clamping_freezes_the_integral_while_saturated_and_cuts_overshoot():
    T = np.arange(0.0, 60.0 + 1e-9, 0.01)
    lim = 1.5
    r_none = simulate(_pi_loop("none", lim), T, U=1.0)
    r_clamp = simulate(_pi_loop("clamp", lim), T, U=1.0)
    # the same loop without the limit: the gate is then identically 1
    r_free = simulate(_pi_loop("clamp", math.inf), T, U=1.0)
    r_free0 = simulate(_pi_loop("none", math.inf), T, U=1.0)
    assert np.array_equal(r_free.states, r_free0.states)
    for r in (r_none, r_clamp):
        assert np.all(np.abs(r.outputs["tau"]) <= lim)
        assert r.outputs["x"][-1] == pytest.approx(1.0, abs=1e-4)  # both reach the set-point
    over_none = r_none.outputs["x"].max() - 1.0
    over_clamp = r_clamp.outputs["x"].max() - 1.0
    assert over_clamp < 0.5 * over_none
    # while saturated with e > 0 the clamped integral does not move
    sat = r_clamp.outputs["tau"] >= lim
    i_sat = r_clamp.outputs["I"][sat]
    assert i_sat.size > 10 and np.ptp(i_sat) < 1e-12


def test_back_calculation_tracks_the_limit_at_its_analytic_equilibrium():
    """With an unreachable set-point the saturation is permanent; the
    back-calculated integral settles where ``e - k_aw (kp e + ki I - lim) = 0``."""
    kp, ki, k_aw, lim, ref = 2.0, 0.5, 0.8, 1.0, 5.0
    T = np.arange(0.0, 200.0 + 1e-9, 0.02)
    r = simulate(_pi_loop("back", lim, kp, ki, k_aw), T, U=ref)
    e = ref - lim  # x -> lim (the plant's steady state under tau = lim)
    i_star = (e * (1.0 - k_aw * kp) + k_aw * lim) / (k_aw * ki)
    assert r.outputs["I"][-1] == pytest.approx(i_star, rel=1e-6)
    r0 = simulate(_pi_loop("none", lim, kp, ki), T, U=ref)
    assert r0.outputs["I"][-1] > 100 * abs(i_star)  # without it: grows like e t
