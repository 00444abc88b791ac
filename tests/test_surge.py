"""Finite-time surge controller (48) with the FGO on the vessel: hand values, steps, ramps, limits."""

import math

import control as ct
import numpy as np
import pytest

from amsv_blocks.fgo import fgo_block
from amsv_blocks.simulate import simulate
from amsv_blocks.actuator import actuator_block
from amsv_blocks.surge import DEFAULT_PARAMS, SUPPLY_TAU_U_MAX, surge_block, surge_force
from amsv_blocks.vessel import SUPPLY_VESSEL, vessel_block

P = dict(DEFAULT_PARAMS)
M11, M22, D11 = SUPPLY_VESSEL["m11"], SUPPLY_VESSEL["m22"], SUPPLY_VESSEL["d11"]
K2, RHO5 = P["k2"], P["rho5"]
EXT = ["u_ref", "u_ref_dot", "tau_r", "tau_d[0]", "tau_d[1]", "tau_d[2]"]


def _surge_loop(surge_params=None, actuator_params=None):
    """Vessel + FGO + surge controller (48) + actuator; yaw moment an external input.

    The surge law's command goes through the actuator (the identity by
    default); the vessel and the FGO get the applied force, as in ``build_loop``.
    """
    return ct.interconnect(
        [vessel_block(), fgo_block(), surge_block(surge_params), actuator_block(actuator_params)],
        connections=[
            ["fgo.U", "vessel.U"], ["fgo.beta_hat", "vessel.beta"], ["fgo.r", "vessel.r"],
            ["surge.U", "vessel.U"], ["surge.beta_hat", "vessel.beta"], ["surge.r", "vessel.r"],
            ["surge.tau1_hat", "fgo.tau1_hat"], ["actuator.tau_u_c", "surge.tau_u"],
            ["vessel.tau_u", "actuator.tau_u"], ["fgo.tau_u", "actuator.tau_u"],
        ],
        inplist=["surge.u_ref", "surge.u_ref_dot", ["vessel.tau_r", "fgo.tau_r"],
                 "vessel.tau_d[0]", "vessel.tau_d[1]", "vessel.tau_d[2]"],
        inputs=EXT,
        outlist=["vessel.u", "actuator.tau_u", "surge.tau_u", "fgo.tau1_hat"],
        outputs=["u", "tau_u", "tau_u_c", "tau1_hat"],
        check_unused=False,
    )


def test_signals_and_sizes():
    sys = surge_block()
    assert sys.name == "surge" and sys.nstates == 0
    assert sys.input_labels == ["U", "beta_hat", "r", "u_ref", "u_ref_dot", "tau1_hat"]
    assert sys.output_labels == ["tau_u"]
    assert "tau_u_max" not in P  # the limit is the actuator's, in one place


def test_hand_calculation():
    # U = 3, beta_hat = 0.05: u = 2.9962508, v = 0.1499375; r = 0.01; u_ref = 3, u_ref' = 0.01
    # u_tilde = -0.0037492, |u_tilde|^0.9 = 0.0065546; tau1_hat = 1e4
    #   -m22 v r = -17004.7, d11 u = 230806.5, m11 u_ref' = 67644.0,
    #   -m11 k2 sig^0.9 = +886759.8, -k3 sgn = +0.2, -tau1_hat = -1e4   -> 1158205.7 N
    got = surge_force(3.0, 0.05, 0.01, 3.0, 0.01, 1.0e4, **P)
    assert got == pytest.approx(1158205.7, abs=0.2)
    # on the reference with nothing else: only the damping is compensated
    assert surge_force(2.0, 0.0, 0.0, 2.0, 0.0, 0.0, **P) == pytest.approx(D11 * 2.0)
    # no clip of its own: a 1 m/s error asks for more than the thrusters give
    assert surge_force(2.0, 0.0, 0.0, 3.0, 0.0, 0.0, **P) > 10 * SUPPLY_TAU_U_MAX
    assert SUPPLY_TAU_U_MAX == pytest.approx(9.0112e5)


def test_step_matches_finite_time_solution():
    """No disturbance, FGO started consistent: u_tilde' = -k2 sig^rho5(u_tilde) exactly
    (up to k3 / m11 = 3e-8 m/s^2), so u_tilde^(1-rho5) = u0^(1-rho5) - (1-rho5) k2 t,
    zero at t_f = 1 / (0.1 * 20) = 0.5 s for a 1 m/s step."""
    T = np.arange(0.0, 3.0, 1e-3)
    U = {"u_ref": 3.0, "u_ref_dot": 0.0, "tau_r": 0.0, "tau_d[0]": 0.0, "tau_d[1]": 0.0, "tau_d[2]": 0.0}
    r = simulate(_surge_loop(), T, U=U, X0={"vessel_u": 2.0, "fgo_uh": 2.0})
    ut = 3.0 - r.outputs["u"]
    tf = 1.0 / ((1 - RHO5) * K2)
    ana = np.clip(1.0 - (1 - RHO5) * K2 * T, 0.0, None) ** (1 / (1 - RHO5))
    assert np.max(np.abs(ut - ana)) < 1e-3
    assert np.all(np.abs(ut[T >= tf + 0.05]) < 1e-6)
    assert np.all(ut[T <= 0.8 * tf] > 1e-9)  # not merely exponential: zero at a finite time
    assert np.max(np.abs(r.outputs["tau1_hat"])) < 1.0


def test_step_and_ramp_with_disturbance():
    """Constant surge disturbance plus waves; a step then a ramp of the reference."""
    T = np.arange(0.0, 40.0, 0.01)
    u_ref = np.where(T < 20.0, 3.0, 3.0 + 0.02 * (T - 20.0))
    u_ref_dot = np.where(T < 20.0, 0.0, 0.02)
    tau1 = 1.0e5 + 5.0e4 * np.sin(0.6 * T)
    U = {"u_ref": u_ref, "u_ref_dot": u_ref_dot, "tau_r": 0.0,
         "tau_d[0]": tau1, "tau_d[1]": 0.0, "tau_d[2]": 0.0}
    r = simulate(_surge_loop(), T, U=U, X0={"vessel_u": 2.0, "fgo_uh": 2.0})
    err = np.abs(r.outputs["u"] - u_ref)
    # error inside a 1 cm/s band by 3 s and kept there, through the ramp's start
    assert np.all(err[T >= 3.0] < 0.01)
    assert np.all(err[(T >= 25.0)] < 2e-3)
    assert np.all(np.isfinite(r.outputs["tau_u"]))
    late = T >= 5.0
    assert np.max(np.abs(r.outputs["tau1_hat"][late] - tau1[late])) < 0.01 * 1.5e5


def test_limited_thrust_is_respected_and_converges():
    T = np.arange(0.0, 120.0, 0.05)
    U = {"u_ref": 3.0, "u_ref_dot": 0.0, "tau_r": 0.0, "tau_d[0]": 0.0, "tau_d[1]": 0.0, "tau_d[2]": 0.0}
    r = simulate(_surge_loop(actuator_params={"tau_u_max": SUPPLY_TAU_U_MAX}), T, U=U,
                 X0={"vessel_u": 2.0, "fgo_uh": 2.0})  # fmt: skip
    assert np.max(np.abs(r.outputs["tau_u"])) <= SUPPLY_TAU_U_MAX
    assert r.outputs["tau_u_c"].max() > 10 * SUPPLY_TAU_U_MAX  # saturated at first
    # saturated acceleration (tau_max - d11 u) / m11 ~ 0.1 m/s^2: about 10-15 s to go 1 m/s
    assert 2.5 < r.outputs["u"][T.searchsorted(5.0)] < 2.8
    assert np.all(np.abs(r.outputs["u"][T >= 60.0] - 3.0) < 0.01)


@pytest.mark.parametrize(
    "key, value",
    [("k2", 0.0), ("k3", -0.2), ("rho5", 1.0), ("rho5", 0.0), ("tau_u_max", 9.0e5), ("m11_nom", 0.0)],
)
def test_bad_gains_raise(key, value):
    with pytest.raises(ValueError, match=key):
        surge_block({key: value})
