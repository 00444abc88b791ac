"""TSM heading controller (49)-(50) with the FGO on the vessel: hand values, the bounded
singular term, finite-time reaching, steps and ramps, the command filter in the loop."""

import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.actuator import actuator_block
from amsv_blocks.command_filter import command_filter_block
from amsv_blocks.fgo import fgo_block
from amsv_blocks.heading import (
    DEFAULT_PARAMS,
    SUPPLY_TAU_R_MAX,
    heading_block,
    heading_control,
    tsm_phi,
)
from amsv_blocks.simulate import simulate
from amsv_blocks.surge import surge_block
from amsv_blocks.utils import sig
from amsv_blocks.vessel import SUPPLY_VESSEL, vessel_block

P = dict(DEFAULT_PARAMS)
M11, M22, M33, D33 = (SUPPLY_VESSEL[k] for k in ("m11", "m22", "m33", "d33"))
ALPHA, EPS = 7 / 9, P["eps_tsm"]
CMD = ["psi_d", "psi_d_dot", "psi_d_ddot"]
DIST = ["tau_d[0]", "tau_d[1]", "tau_d[2]"]


def _loop(with_filter=False, heading_params=None, actuator_params=None):
    """Vessel + FGO + surge (48) + heading (50) + actuator; the heading command either
    external (``psi_d, psi_d_dot, psi_d_ddot``) or from the command filter (``psi_los``).
    The vessel and the FGO get the actuator's applied forces (identity by default)."""
    blocks = [vessel_block(), fgo_block(), surge_block(), heading_block(heading_params), actuator_block(actuator_params)]
    conn = [
        ["fgo.U", "vessel.U"], ["fgo.beta_hat", "vessel.beta"], ["fgo.r", "vessel.r"],
        ["surge.U", "vessel.U"], ["surge.beta_hat", "vessel.beta"], ["surge.r", "vessel.r"],
        ["surge.tau1_hat", "fgo.tau1_hat"],
        ["heading.psi", "vessel.psi"], ["heading.r", "vessel.r"], ["heading.U", "vessel.U"],
        ["heading.beta_hat", "vessel.beta"], ["heading.tau3_hat", "fgo.tau3_hat"],
        ["actuator.tau_u_c", "surge.tau_u"], ["actuator.tau_r_c", "heading.tau_r"],
        ["vessel.tau_u", "actuator.tau_u"], ["fgo.tau_u", "actuator.tau_u"],
        ["vessel.tau_r", "actuator.tau_r"], ["fgo.tau_r", "actuator.tau_r"],
    ]
    if with_filter:
        blocks.append(command_filter_block())
        conn += [[f"heading.{s}", f"psi_filter.{s}"] for s in CMD]
        cmd_in, cmd_names = ["psi_filter.psi_los"], ["psi_los"]
    else:
        cmd_in, cmd_names = [f"heading.{s}" for s in CMD], list(CMD)
    outs = ["vessel.psi", "vessel.r", "vessel.u", "actuator.tau_r", "heading.tau_r", "heading.s_psi", "fgo.tau3_hat"]
    names = ["psi", "r", "u", "tau_r", "tau_r_c", "s_psi", "tau3_hat"]
    if with_filter:
        outs, names = outs + ["psi_filter.psi_d"], names + ["psi_d"]
    return ct.interconnect(
        blocks,
        connections=conn,
        inplist=["surge.u_ref", "surge.u_ref_dot"] + cmd_in + [f"vessel.{s}" for s in DIST],
        inputs=["u_ref", "u_ref_dot"] + cmd_names + DIST,
        outlist=outs,
        outputs=names,
        check_unused=False,
    )


def _inputs(**kw):
    base = {"u_ref": 3.0, "u_ref_dot": 0.0, "tau_d[0]": 0.0, "tau_d[1]": 0.0, "tau_d[2]": 0.0}
    base.update(kw)
    return base


X0 = {"vessel_u": 3.0, "fgo_uh": 3.0}


def test_signals_and_sizes():
    sys = heading_block()
    assert sys.name == "heading" and sys.nstates == 0
    assert sys.input_labels == ["psi", "r", "U", "beta_hat", "psi_d", "psi_d_dot", "psi_d_ddot", "tau3_hat"]
    assert sys.output_labels == ["tau_r", "s_psi"]
    assert "tau_r_max" not in P  # the limit is the actuator's, in one place


def test_hand_calculation_outside_band():
    # psi = 0.2, psi_d = 0.1: psi_tilde = 0.1, 0.1^(7/9) = 0.1668101, slope (7/9) 0.1^(-2/9) = 1.2974115
    # r = 0.01, psi_d' = 0.004: r_tilde = 0.006; s = 0.006 + 0.5 + 0.0834050 = 0.5894050
    # U = 3, beta_hat = 0: v = 0, no Coriolis term; psi_d'' = 0.001; tau3_hat = 1e6
    tau, s = heading_control(0.2, 0.01, 3.0, 0.0, 0.1, 0.004, 0.001, 1.0e6, **P)
    assert s == pytest.approx(0.5894050, abs=1e-7)
    expected = (D33 * 0.01 + M33 * 0.001 - M33 * (5 * 0.006 + 0.5 * 1.2974115 * 0.006)
                - M33 * 2.5 * 0.5894050**0.9 - 0.2 - 1.0e6)
    assert tau == pytest.approx(expected, rel=1e-4)
    assert tau == pytest.approx(-7.0604e9, rel=1e-4)


def test_coriolis_term_and_wrap():
    # with sideslip: -(m11 - m22) u v enters; psi_tilde wraps across +-pi
    tau, s = heading_control(math.pi - 0.01, 0.0, 3.0, 0.1, -math.pi + 0.01, 0.0, 0.0, 0.0, **dict(P, k4=1e-12))
    psi_t = -0.02
    s_exp = 5 * psi_t + 0.5 * sig(psi_t, ALPHA)
    assert s == pytest.approx(s_exp, rel=1e-9)
    u, v = 3 * math.cos(0.1), 3 * math.sin(0.1)
    assert tau == pytest.approx(-(M11 - M22) * u * v - 0.2 * math.copysign(1, s_exp), rel=1e-6)


def test_tau_r_finite_at_zero_heading_error():
    """The singular power |psi_tilde|^((p1-q1)/q1) would be infinite here; the bounded
    surface keeps tau_r finite, and equal to the band formula with slope l1."""
    l1 = (2 - ALPHA) * EPS ** (ALPHA - 1)
    assert l1 == pytest.approx(5.6731, abs=1e-4)
    tau, s = heading_control(0.3, 0.01, 3.0, 0.0, 0.3, 0.0, 0.0, 0.0, **P)
    assert math.isfinite(tau) and s == pytest.approx(0.01)
    expected = D33 * 0.01 - M33 * (5 + 0.5 * l1) * 0.01 - M33 * 2.5 * 0.01**0.9 - 0.2
    assert tau == pytest.approx(expected, rel=1e-9)
    # and tau_r is continuous across the band edge |psi_tilde| = eps
    lo = heading_control(EPS * (1 - 1e-9), 0.01, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, **P)[0]
    hi = heading_control(EPS * (1 + 1e-9), 0.01, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, **P)[0]
    assert lo == pytest.approx(hi, rel=1e-6)


@settings(max_examples=50, deadline=None)
@given(x=st.floats(-3.0, 3.0), eps=st.floats(1e-4, 0.1))
def test_bounded_surface_properties(x, eps):
    phi, dphi = tsm_phi(x, ALPHA, eps)
    phi_m, dphi_m = tsm_phi(-x, ALPHA, eps)
    assert phi == pytest.approx(-phi_m, abs=1e-15) and dphi == pytest.approx(dphi_m)
    l1 = (2 - ALPHA) * eps ** (ALPHA - 1)
    assert 0 < dphi <= l1 * (1 + 1e-12)
    if abs(x) >= eps:
        assert phi == pytest.approx(sig(x, ALPHA), rel=1e-12)
    else:
        assert abs(phi - sig(x, ALPHA)) <= eps**ALPHA
    # the slope is the derivative of phi (central difference)
    h = 1e-7 * max(eps, abs(x))
    if abs(abs(x) - eps) > 2 * h:
        num = (tsm_phi(x + h, ALPHA, eps)[0] - tsm_phi(x - h, ALPHA, eps)[0]) / (2 * h)
        assert num == pytest.approx(dphi, rel=1e-5)


def test_step_finite_time_reaching_and_sliding():
    """No disturbance: s' = -k4 sig^rho6(s) exactly (k5 / m33 ~ 4.5e-11), i.e.
    |s|^(1-rho6) = |s0|^(1-rho6) - (1-rho6) k4 t, zero at |s0|^0.1 / 0.25 = 4.0 s;
    then on s = 0 the heading error goes into the eps band in finite time."""
    step = math.radians(10.0)
    T = np.arange(0.0, 12.0, 0.01)
    r = simulate(_loop(), T, U=_inputs(psi_d=step, psi_d_dot=0.0, psi_d_ddot=0.0), X0=X0)
    s = r.outputs["s_psi"]
    s0 = 5 * -step + 0.5 * sig(-step, ALPHA)
    assert s[0] == pytest.approx(s0)
    ana = -np.clip(abs(s0) ** 0.1 - 0.25 * T, 0.0, None) ** 10
    assert np.max(np.abs(s - ana)) < 1e-6
    assert np.all(np.diff(s**2) <= 1e-15)  # the Lyapunov function s^2 / 2 never grows
    e = np.abs(r.outputs["psi"] - step)
    assert np.all(e[T >= 3.0] < EPS)  # inside the 0.06 deg band by 3 s
    assert np.all(e[T >= 5.0] < 1e-8)
    assert e.max() <= step * (1 + 1e-9)  # no overshoot


def test_fixed_step_agrees_with_input_output_response():
    """A heading step with a yaw disturbance through control.input_output_response."""
    T = np.arange(0.0, 3.0, 0.01)
    loop = _loop()
    U = _inputs(psi_d=math.radians(10.0), psi_d_dot=0.0, psi_d_ddot=0.0, **{"tau_d[2]": 1.0e7})
    u = np.array([U[k] for k in loop.input_labels], dtype=float)[:, None] * np.ones((1, T.size))
    x0 = np.zeros(loop.nstates)
    for key, value in X0.items():
        x0[loop.state_labels.index(key)] = value
    ref = ct.input_output_response(
        loop, T, u, x0, solve_ivp_method="RK45",
        solve_ivp_kwargs={"max_step": 0.01, "rtol": 1e-8, "atol": 1e-10},
    )
    r = simulate(loop, T, U=U, X0=X0)
    assert np.max(np.abs(ref.outputs["psi"] - r.outputs["psi"])) < 1e-6
    assert np.max(np.abs(ref.outputs["s_psi"] - r.outputs["s_psi"])) < 1e-5


def test_ramp_with_disturbance():
    """Heading ramp 1 deg/s under a constant plus sinusoidal yaw moment."""
    c = math.radians(1.0)
    T = np.arange(0.0, 30.0, 0.01)
    tau3 = 1.0e7 + 5.0e6 * np.sin(0.5 * T)
    r = simulate(_loop(), T, U=_inputs(psi_d=c * T, psi_d_dot=c, psi_d_ddot=0.0, **{"tau_d[2]": tau3}), X0=X0)
    e = np.abs(r.outputs["psi"] - c * T)
    assert np.all(e[T >= 5.0] < math.radians(0.01))
    assert np.all(np.abs(r.outputs["r"][T >= 5.0] - c) < 1e-4)
    assert np.all(np.abs(r.outputs["u"][T >= 5.0] - 3.0) < 1e-3)  # the surge loop holds speed meanwhile
    late = T >= 5.0
    assert np.max(np.abs(r.outputs["tau3_hat"][late] - tau3[late])) < 0.01 * 1.5e7


def test_with_command_filter_in_the_loop():
    """A 30 deg step of psi_los through the command filter: the ship follows the filtered
    command closely all the way and settles on psi_los."""
    step = math.radians(30.0)
    T = np.arange(0.0, 40.0, 0.01)
    r = simulate(_loop(with_filter=True), T, U=_inputs(psi_los=step, **{"tau_d[2]": 1.0e7}), X0=X0)
    follow = np.abs(r.outputs["psi"] - r.outputs["psi_d"])
    assert np.all(follow[T >= 3.0] < math.radians(0.05))
    assert np.all(np.abs(r.outputs["psi"][T >= 25.0] - step) < math.radians(0.1))
    assert r.outputs["psi"].max() < step + math.radians(0.05)


def test_limited_moment_is_respected():
    T = np.arange(0.0, 200.0, 0.05)
    step = math.radians(20.0)
    r = simulate(
        _loop(actuator_params={"tau_r_max": SUPPLY_TAU_R_MAX}), T,
        U=_inputs(psi_d=step, psi_d_dot=0.0, psi_d_ddot=0.0), X0=X0,
    )
    assert SUPPLY_TAU_R_MAX == pytest.approx(7.8e6)
    assert np.max(np.abs(r.outputs["tau_r"])) <= SUPPLY_TAU_R_MAX
    assert np.max(np.abs(r.outputs["tau_r_c"])) > 10 * SUPPLY_TAU_R_MAX  # the command is not clipped
    assert np.all(np.isfinite(r.outputs["psi"]))
    # the limited moment turns the ship far more slowly, but it gets there
    assert abs(r.outputs["psi"][T.searchsorted(10.0)] - step) > math.radians(5.0)
    assert abs(r.outputs["psi"][-1] - step) < math.radians(1.0)


@pytest.mark.parametrize(
    "params, name",
    [({"p1": 8}, "p1"), ({"q1": 10}, "q1"), ({"p1": 9, "q1": 7}, "p1"), ({"p1": 9, "q1": 9}, "p1"),
     ({"p1": 7.5}, "p1"), ({"p1": -7}, "p1"), ({"a_tsm": 0.0}, "a_tsm"), ({"b_tsm": -0.5}, "b_tsm"),
     ({"k4": 0.0}, "k4"), ({"k5": -1.0}, "k5"), ({"rho6": 1.0}, "rho6"), ({"rho6": 0.0}, "rho6"),
     ({"eps_tsm": 0.0}, "eps_tsm"), ({"tau_r_max": 7.8e6}, "tau_r_max"), ({"m33_nom": 0.0}, "m33_nom")],
)
def test_bad_gains_raise(params, name):
    with pytest.raises(ValueError, match=name):
        heading_block(params)


@settings(max_examples=50, deadline=None)
@given(p1=st.integers(-3, 25), q1=st.integers(-3, 25))
def test_p1_q1_odd_and_ordered(p1, q1):
    ok = p1 > 0 and q1 > 0 and p1 % 2 == 1 and q1 % 2 == 1 and p1 < q1
    if ok:
        assert heading_block({"p1": p1, "q1": q1}).params["p1"] == p1
    else:
        with pytest.raises(ValueError, match="p1|q1"):
            heading_block({"p1": p1, "q1": q1})
