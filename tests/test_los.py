"""Finite-time LOS guidance (34): hand values, signs, wrap, finite-time convergence."""

import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from amsv_blocks.los import DEFAULT_PARAMS, los_block, los_heading
from amsv_blocks.parameter_sets import PAPER_SECTION6
from amsv_blocks.simulate import simulate

# The hand values below are the paper's look-ahead 5 L = 381 m (the block's default is 15).
DELTA, RHO2 = PAPER_SECTION6["Delta"], DEFAULT_PARAMS["rho2"]
PAPER = {"Delta": DELTA}


def test_signals_and_sizes():
    sys = los_block()
    assert sys.name == "los" and sys.nstates == 0
    assert sys.input_labels == ["y_e", "gamma_p", "beta_hat"]
    assert sys.output_labels == ["psi_los"]


def test_hand_calculation():
    # 10^0.45 = 2.8183829, atan(2.8183829 / 381) = 0.0073972
    assert los_heading(10.0, 0.3, 0.02, DELTA, RHO2) == pytest.approx(0.3 - 0.0073972 - 0.02, abs=1e-7)
    # odd in y_e: left of the path (y_e > 0) turns right, right of it turns left
    assert los_heading(-10.0, 0.3, 0.02, DELTA, RHO2) == pytest.approx(0.3 + 0.0073972 - 0.02, abs=1e-7)
    # 30 m off: 30^0.45 = 4.6206659, atan(4.6206659 / 381) = 0.0121271
    sys = los_block(params=PAPER)
    assert sys.output(0, [], [30.0, 0.0, 0.0])[0] == pytest.approx(-0.0121271, abs=1e-7)
    assert los_heading(0.0, 1.0, 0.0, DELTA, RHO2) == 1.0


def test_output_wrapped():
    out = los_heading(-30.0, math.pi - 0.001, -0.02, DELTA, RHO2)
    assert -math.pi < out <= math.pi
    assert out == pytest.approx(math.pi - 0.001 + 0.0121271 + 0.02 - 2 * math.pi, abs=1e-7)


@settings(max_examples=50, deadline=None)
@given(y_e=st.floats(-500, 500), gamma_p=st.floats(-10, 10), beta_hat=st.floats(-0.3, 0.3))
def test_bounded_and_odd(y_e, gamma_p, beta_hat):
    a = los_heading(y_e, gamma_p, beta_hat, DELTA, RHO2)
    b = los_heading(-y_e, gamma_p, beta_hat, DELTA, RHO2)
    centre = gamma_p - beta_hat
    da = math.remainder(a - centre, 2 * math.pi)
    db = math.remainder(b - centre, 2 * math.pi)
    assert abs(da) < math.pi / 2 and da == pytest.approx(-db, abs=1e-9)
    assert -math.pi < a <= math.pi


def test_finite_time_convergence_against_analytic():
    """Straight path, heading = psi_los, beta_hat = beta: y_e' = U sin(-atan(sig(y_e)/Delta)).

    With atan(x) ~ x (x < 0.013 here) the solution is
    y_e(t)^(1 - rho2) = y_0^(1 - rho2) - (1 - rho2) U t / Delta,
    zero at t_f = y_0^(1 - rho2) Delta / ((1 - rho2) U) = 1499 s for 30 m at 3 m/s.
    """
    beta = math.radians(2.0)

    def kin(t, x, u, p):
        # heading follows the command exactly; the ship crabs by beta
        return [3.0 * math.sin(u[0] - 0.0 + beta)]

    ship = ct.nlsys(kin, lambda t, x, u, p: [x[0]], inputs=["psi"], outputs=["y_e"], states=["y_e"], name="ship")
    sys = ct.interconnect(
        [ship, los_block(params=PAPER)],
        connections=[["ship.psi", "los.psi_los"], ["los.y_e", "ship.y_e"]],
        inplist=["los.gamma_p", "los.beta_hat"],
        inputs=["gamma_p", "beta_hat"],
        outlist=["ship.y_e"],
        outputs=["y_e"],
    )
    T = np.arange(0.0, 1700.0, 0.5)
    r = simulate(sys, T, U={"gamma_p": 0.0, "beta_hat": beta}, X0=[30.0])
    y = r.outputs["y_e"]
    tf = 30.0 ** (1 - RHO2) * DELTA / ((1 - RHO2) * 3.0)
    assert tf == pytest.approx(1499.0, abs=1.0)
    ana = np.clip(30.0 ** (1 - RHO2) - (1 - RHO2) * 3.0 * T / DELTA, 0.0, None) ** (1 / (1 - RHO2))
    assert np.max(np.abs(y - ana)) < 0.05
    # finite time: inside 1 cm shortly after t_f, and no overshoot past the path
    assert np.all(np.abs(y[T >= tf + 20.0]) < 0.01)
    assert y.min() > -0.01
    assert y[T <= 0.9 * tf].min() > 0.1


def test_with_the_eso_and_a_varying_sideslip():
    """Guidance subsystem (14) + (34) on a kinematic ship whose heading follows psi_los:
    with the ESO's estimate the cross-track error follows the known-sideslip
    finite-time solution (here Delta = 15, t_f = 30^0.55 15 / (0.55 U) = 59 s)."""
    from amsv_blocks.eso import eso_block


    def kin(t, x, u, p):
        return [3.0 * math.sin(u[0] + u[1])]

    ship = ct.nlsys(kin, lambda t, x, u, p: [x[0], 3.0], inputs=["psi", "beta"], outputs=["y_e", "U"],
                    states=["y_e"], name="ship")
    sys = ct.interconnect(
        [ship, eso_block(), los_block({"Delta": 15.0})],
        connections=[
            ["ship.psi", "los.psi_los"], ["los.y_e", "ship.y_e"], ["los.beta_hat", "eso.beta_hat"],
            ["eso.y_e", "ship.y_e"], ["eso.U", "ship.U"], ["eso.psi", "los.psi_los"],
        ],
        inplist=["ship.beta", ["los.gamma_p", "eso.gamma_p"], "eso.gamma_p_dot", "eso.x_e"],
        inputs=["beta", "gamma_p", "gamma_p_dot", "x_e"],
        outlist=["ship.y_e", "eso.beta_hat", "eso.ye_hat"], outputs=["y_e", "beta_hat", "ye_hat"],
    )
    T = np.arange(0.0, 100.0, 0.005)
    beta = math.radians(2.0) + math.radians(1.0) * np.sin(0.05 * T)
    r = simulate(sys, T, U={"beta": beta, "gamma_p": 0.0, "gamma_p_dot": 0.0, "x_e": 0.0},
                 X0=[30.0, 30.0, 0.0])
    y = r.outputs["y_e"]
    tf = 30.0 ** (1 - RHO2) * 15.0 / ((1 - RHO2) * 3.0)
    assert tf == pytest.approx(59.0, abs=0.5)
    # known sideslip: y' = -U sin(atan(y^rho2 / Delta)); in w = y^(1 - rho2) it is the smooth
    # w' = -(1 - rho2) U / (Delta sqrt(1 + y^(2 rho2) / Delta^2)), solved by an adaptive solver
    def w_rhs(t, w):
        yy = max(w[0], 0.0) ** (1 / (1 - RHO2))
        return [-(1 - RHO2) * 3.0 / (15.0 * math.sqrt(1 + yy ** (2 * RHO2) / 225.0))]

    def hit(t, w):
        return w[0]

    hit.terminal = True
    sol = solve_ivp(w_rhs, (0.0, T[-1]), [30.0 ** (1 - RHO2)], events=hit, dense_output=True, rtol=1e-10, atol=1e-12)
    t_hit = sol.t_events[0][0]
    known = np.where(T < t_hit, np.clip(sol.sol(np.minimum(T, t_hit))[0], 0.0, None) ** (1 / (1 - RHO2)), 0.0)
    assert t_hit == pytest.approx(tf, rel=0.05)  # the small-angle estimate is close
    # the ESO's 2 deg initial error costs a few cm in the first fraction of a second
    assert np.max(np.abs(y - known)) < 0.05
    assert np.all(np.abs(y[T >= tf + 10.0]) < 0.01)
    assert y.min() > -0.01
    # beta_hat: within the small-angle model's bias (0.011 deg at N = -0.3 rad) early, exact on the path
    err = np.abs(r.outputs["beta_hat"] - beta)
    assert np.max(err[T >= 1.0]) < math.radians(0.03)
    assert np.max(err[T >= tf + 10.0]) < math.radians(0.002)  # the lag behind beta' = 8.7e-4 rad/s


@pytest.mark.parametrize(
    "key, value", [("rho2", 0.5), ("rho2", 0.0), ("rho2", 0.7), ("Delta", 0.0), ("Delta", -381.0)]
)
def test_bad_gains_raise(key, value):
    with pytest.raises(ValueError, match=key):
        los_block({key: value})


@settings(max_examples=50, deadline=None)
@given(rho2=st.floats(-2.0, 2.0, allow_nan=False))
def test_rho2_interval(rho2):
    if 0.0 < rho2 < 0.5:
        assert los_block({"rho2": rho2}).params["rho2"] == rho2
    else:
        with pytest.raises(ValueError, match="rho2"):
            los_block({"rho2": rho2})
