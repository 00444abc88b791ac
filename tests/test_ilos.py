"""ILOS guidance (Borhaug, Pavlov & Pettersen 2008): hand values, integral action on a crabbing ship."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from amsv_blocks._factory import bind
from amsv_blocks.ilos import DEFAULT_PARAMS, SPEC, SPEC_AW, ilos_aw_update, ilos_block, ilos_update
from amsv_blocks.simulate import simulate
from amsv_blocks.utils import wrap_angle
from test_alos import BETA, SPEED, crabbing_ship_loop

ilos_rhs = bind(ilos_update)

P = dict(DEFAULT_PARAMS)
DELTA, SIGMA = P["Delta_ilos"], P["sigma_ilos"]


def test_signals_and_sizes():
    sys = ilos_block()
    assert sys.name == "ilos"
    assert sys.state_labels == ["y_int"]
    assert sys.input_labels == ["y_e", "gamma_p", "U"]
    assert sys.output_labels == ["psi_los", "beta_hat"]


def test_hand_calculation():
    sys = ilos_block()
    # y_e = 30, y_int = 10: y_e + sigma y_int = 45, atan(45/381) = 0.1175656, atan(30/381) = 0.0785780
    psi_los, beta_hat = sys.output(0, [10.0], [30.0, 0.5, 3.0])
    assert psi_los == pytest.approx(0.5 - 0.1175656, abs=1e-7)
    assert beta_hat == pytest.approx(0.1175656 - 0.0785780, abs=1e-7)
    # y_int' = 381 * 30 / (381^2 + 45^2) = 11430 / 147186 = 0.0776568
    assert ilos_rhs(0, [10.0], [30.0, 0.5, 3.0], P)[0] == pytest.approx(0.0776568, rel=1e-6)
    assert ilos_rhs(0, [10.0], [0.0, 0.5, 3.0], P)[0] == 0.0
    # the speed input does not enter the 2008 law
    assert sys.output(0, [10.0], [30.0, 0.5, 7.0]) == pytest.approx([psi_los, beta_hat])


@settings(max_examples=50, deadline=None)
@given(y_e=st.floats(-500, 500), y_int=st.floats(-500, 500), gamma_p=st.floats(-7, 7))
def test_equivalent_crab_angle_identity(y_e, y_int, gamma_p):
    """psi_los = gamma_p - atan(y_e / Delta) - beta_hat, the form of (34) and ALOS."""
    psi_los, beta_hat = ilos_block().output(0, [y_int], [y_e, gamma_p, 3.0])
    assert -math.pi < psi_los <= math.pi
    other = wrap_angle(gamma_p - math.atan(y_e / DELTA) - beta_hat)
    assert abs(math.remainder(psi_los - other, 2 * math.pi)) < 1e-9
    assert abs(beta_hat) < math.pi


def test_damping_formula_of_the_default_gain():
    zeta = math.sqrt(SPEED / SIGMA) / 2.0
    assert zeta == pytest.approx(1 / math.sqrt(2), abs=1e-9)


def test_integral_action_removes_crab_and_matches_linear_model():
    """30 m off, 2 deg crab: y_e -> 0 and the equivalent crab angle -> beta; the trajectory
    follows the linearisation y' = U (beta - (y + sigma y_int) / Delta), y_int' = y / Delta."""
    T = np.arange(0.0, 3000.0, 0.5)
    r = simulate(crabbing_ship_loop(ilos_block()), T, U=0.0, X0=[30.0, 0.0])
    y, bh = r.outputs["y_e"], r.outputs["beta_hat"]
    A = np.array([[-SPEED / DELTA, -SPEED * SIGMA / DELTA], [1.0 / DELTA, 0.0]])
    # shift to the equilibrium (0, beta Delta / sigma) of the linear model
    x_eq = np.array([0.0, BETA * DELTA / SIGMA])
    lin = np.array([x_eq + expm(A * t) @ (np.array([30.0, 0.0]) - x_eq) for t in T[::20]])
    assert np.max(np.abs(y[::20] - lin[:, 0])) < 0.3  # m, 1 % of the initial error
    assert np.all(np.abs(y[T >= 2000.0]) < 0.1)
    assert abs(math.degrees(bh[-1] - BETA)) < 0.01
    assert -0.1 * 30.0 < y.min() < 0.0


@pytest.mark.parametrize(
    "key, value", [("Delta_ilos", 0.0), ("Delta_ilos", -1.0), ("sigma_ilos", 0.0), ("sigma_ilos", -1.5)]
)
def test_bad_gains_raise(key, value):
    with pytest.raises(ValueError, match=key):
        ilos_block({key: value})


# --- anti-windup (the loop's variant, SPEC_AW) -----------------------------------

ilos_aw_rhs = bind(ilos_aw_update)


def test_anti_windup_variant_adds_the_moment_inputs_to_the_update_only():
    blk = ilos_block(anti_windup=True)
    assert blk.spec is SPEC_AW and ilos_block().spec is SPEC
    assert blk.input_labels == ["y_e", "gamma_p", "U", "tau_r_c", "tau_r"]
    dep = SPEC_AW.feedthrough_matrix()
    assert not dep[:, 3:].any() and (dep[:, :3] == SPEC.feedthrough_matrix()).all()


@settings(max_examples=200, deadline=None)
@given(st.floats(-300, 300), st.floats(-200, 200), st.floats(-1e10, 1e10))
def test_unsaturated_the_gated_law_is_the_plain_one_bit_for_bit(y_e, y_int, tau):
    plain = ilos_rhs(0.0, [y_int], [y_e, 0.2, 3.0], DEFAULT_PARAMS)[0]
    assert ilos_aw_rhs(0.0, [y_int], [y_e, 0.2, 3.0, tau, tau], DEFAULT_PARAMS)[0] == plain


@settings(max_examples=200, deadline=None)
@given(st.floats(-300, 300).filter(lambda v: abs(v) > 1e-3), st.floats(-200, 200), st.floats(1e3, 1e9))
def test_saturated_it_stops_only_when_integrating_would_push_further(y_e, y_int, excess):
    """``d tau_r_c / d y_int < 0``: the drive is ``-y_int'``; the gate closes when it has
    the sign of the excess (the command beyond the limit)."""
    rate = ilos_rhs(0.0, [y_int], [y_e, 0.0, 3.0], DEFAULT_PARAMS)[0]
    for sign in (1.0, -1.0):
        got = ilos_aw_rhs(0.0, [y_int], [y_e, 0.0, 3.0, sign * (7.8e6 + excess), sign * 7.8e6], DEFAULT_PARAMS)[0]
        assert got == (0.0 if sign * (-rate) > 0.0 else rate)
