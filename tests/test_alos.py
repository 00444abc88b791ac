"""ALOS guidance (Fossen, Pettersen & Galeazzi 2015): hand values, adaptation on a crabbing ship."""

import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from amsv_blocks._factory import bind
from amsv_blocks.alos import DEFAULT_PARAMS, SPEC, SPEC_AW, alos_aw_update, alos_block, alos_update

alos_rhs = bind(alos_update)
from amsv_blocks.simulate import simulate

P = dict(DEFAULT_PARAMS)
DELTA, GAMMA = P["Delta_alos"], P["gamma_alos"]
SPEED, BETA = 3.0, math.radians(2.0)


def crabbing_ship_loop(guidance):
    """Straight path (gamma_p = 0), the heading follows ``psi_los`` of ``guidance`` exactly,
    and the ship crabs by BETA: ``y_e' = U sin(psi_los + BETA)``. Shared with test_ilos."""

    def kin(t, x, u, p):
        return [SPEED * math.sin(u[0] + BETA)]

    ship = ct.nlsys(kin, lambda t, x, u, p: [x[0], SPEED], inputs=["psi"], outputs=["y_e", "U"],
                    states=["y_e"], name="ship")
    g = guidance.name
    return ct.interconnect(
        [ship, guidance],
        connections=[["ship.psi", f"{g}.psi_los"], [f"{g}.y_e", "ship.y_e"], [f"{g}.U", "ship.U"]],
        inplist=[f"{g}.gamma_p"], inputs=["gamma_p"],
        outlist=["ship.y_e", f"{g}.beta_hat", f"{g}.psi_los"], outputs=["y_e", "beta_hat", "psi_los"],
    )


def test_signals_and_sizes():
    sys = alos_block()
    assert sys.name == "alos"
    assert sys.state_labels == ["beta_hat_alos"]
    assert sys.input_labels == ["y_e", "gamma_p", "U"]
    assert sys.output_labels == ["psi_los", "beta_hat"]


def test_hand_calculation():
    sys = alos_block()
    # y_e = 30, gamma_p = 0.5, beta_hat = 0.01: psi = 0.5 - 0.01 - atan(30/381) = 0.4113392
    psi_los, beta_hat = sys.output(0, [0.01], [30.0, 0.5, 3.0])
    assert psi_los == pytest.approx(0.5 - 0.01 - 0.0785780, abs=1e-7)
    assert beta_hat == 0.01
    # beta_hat' = gamma U Delta y_e / sqrt(Delta^2 + y_e^2) = 3.5e-6 * 3 * 381 * 30 / 382.1792
    assert alos_rhs(0, [0.01], [30.0, 0.5, 3.0], P)[0] == pytest.approx(3.1403e-4, rel=1e-4)
    assert alos_rhs(0, [0.0], [-30.0, 0.0, 3.0], P)[0] == pytest.approx(-3.1403e-4, rel=1e-4)
    assert alos_rhs(0, [0.0], [0.0, 0.0, 3.0], P)[0] == 0.0
    # wrapped output
    psi_los, _ = sys.output(0, [-0.02], [-30.0, math.pi - 0.01, 3.0])
    assert -math.pi < psi_los <= math.pi
    assert psi_los == pytest.approx(math.pi - 0.01 + 0.02 + 0.0785780 - 2 * math.pi, abs=1e-7)


def test_damping_formula_of_the_default_gain():
    zeta = 1.0 / (2.0 * DELTA * math.sqrt(GAMMA))
    assert zeta == pytest.approx(0.70, abs=0.01)


def test_adapts_to_crab_angle_and_matches_linear_model():
    """30 m off, 2 deg crab, beta_hat(0) = 0: y_e -> 0 and beta_hat -> beta; the trajectory
    follows the linearisation y'' + (U/Delta) y' + gamma U^2 y = 0 of the documented design."""
    T = np.arange(0.0, 3000.0, 0.5)
    r = simulate(crabbing_ship_loop(alos_block()), T, U=0.0, X0=[30.0, 0.0])
    y, bh = r.outputs["y_e"], r.outputs["beta_hat"]
    # linear model in (y_e, beta - beta_hat)
    A = np.array([[-SPEED / DELTA, SPEED], [-GAMMA * SPEED, 0.0]])
    lin = np.array([expm(A * t) @ [30.0, BETA] for t in T[::20]])
    assert np.max(np.abs(y[::20] - lin[:, 0])) < 0.3  # m, 1 % of the initial error
    assert np.max(np.abs((BETA - bh[::20]) - lin[:, 1])) < math.radians(0.02)
    assert np.all(np.abs(y[T >= 2000.0]) < 0.1)
    assert abs(math.degrees(bh[-1] - BETA)) < 0.01
    # zeta = 0.7: overshoot past the path of a few percent of the initial error
    assert -0.1 * 30.0 < y.min() < 0.0


@pytest.mark.parametrize(
    "key, value", [("Delta_alos", 0.0), ("Delta_alos", -1.0), ("gamma_alos", 0.0), ("gamma_alos", math.nan)]
)
def test_bad_gains_raise(key, value):
    with pytest.raises(ValueError, match=key):
        alos_block({key: value})


# --- anti-windup (the loop's variant, SPEC_AW) -----------------------------------

alos_aw_rhs = bind(alos_aw_update)


def test_anti_windup_variant_adds_the_moment_inputs_to_the_update_only():
    blk = alos_block(anti_windup=True)
    assert blk.spec is SPEC_AW and alos_block().spec is SPEC
    assert blk.input_labels == ["y_e", "gamma_p", "U", "tau_r_c", "tau_r"]
    # the outputs read no moment: no new algebraic path through the actuator
    dep = SPEC_AW.feedthrough_matrix()
    assert not dep[:, 3:].any() and (dep[:, :3] == SPEC.feedthrough_matrix()).all()


@settings(max_examples=200, deadline=None)
@given(st.floats(-300, 300), st.floats(-0.3, 0.3), st.floats(0.1, 5.0), st.floats(-1e10, 1e10))
def test_unsaturated_the_gated_law_is_the_plain_one_bit_for_bit(y_e, bh, U, tau):
    plain = alos_rhs(0.0, [bh], [y_e, 0.2, U], DEFAULT_PARAMS)[0]
    assert alos_aw_rhs(0.0, [bh], [y_e, 0.2, U, tau, tau], DEFAULT_PARAMS)[0] == plain


@settings(max_examples=200, deadline=None)
@given(st.floats(-300, 300).filter(lambda v: abs(v) > 1e-3), st.floats(1.0, 5.0), st.floats(1e3, 1e9))
def test_saturated_it_stops_only_when_integrating_would_push_further(y_e, U, excess):
    """``d tau_r_c / d beta_hat < 0``: with the command above the limit (excess > 0) an
    increasing beta_hat (y_e > 0) would lower it, so it integrates; a decreasing one stops."""
    rate = alos_rhs(0.0, [0.0], [y_e, 0.0, U], DEFAULT_PARAMS)[0]
    for sign in (1.0, -1.0):  # command above +limit, below -limit
        got = alos_aw_rhs(0.0, [0.0], [y_e, 0.0, U, sign * (7.8e6 + excess), sign * 7.8e6], DEFAULT_PARAMS)[0]
        winds_up = sign * (-rate) > 0.0
        assert got == (0.0 if winds_up else rate)
