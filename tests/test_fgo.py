"""FGO (45)-(46), per unit inertia: hand values, recovery of constant and sinusoidal disturbances."""

import math

import control as ct
import numpy as np
import pytest

from amsv_blocks._factory import bind
from amsv_blocks.fgo import DEFAULT_PARAMS, fgo_block, fgo_update
from amsv_blocks.simulate import simulate
from amsv_blocks.vessel import SUPPLY_VESSEL, nominal_params, vessel_block

P = dict(DEFAULT_PARAMS)
fgo_rhs = bind(fgo_update)
M11, M22, M33 = SUPPLY_VESSEL["m11"], SUPPLY_VESSEL["m22"], SUPPLY_VESSEL["m33"]
D11, D33 = SUPPLY_VESSEL["d11"], SUPPLY_VESSEL["d33"]
TAU_D = ["tau_d[0]", "tau_d[1]", "tau_d[2]"]


def _observed_vessel(vessel_params=None):
    """Vessel + FGO; the FGO sees the true sideslip (``beta_hat = beta``)."""
    ves, fgo = vessel_block(vessel_params), fgo_block()
    return ct.interconnect(
        [ves, fgo],
        connections=[["fgo.U", "vessel.U"], ["fgo.beta_hat", "vessel.beta"], ["fgo.r", "vessel.r"]],
        inplist=[["vessel.tau_u", "fgo.tau_u"], ["vessel.tau_r", "fgo.tau_r"]] + [f"vessel.{s}" for s in TAU_D],
        inputs=["tau_u", "tau_r"] + TAU_D,
        outlist=["fgo.tau1_hat", "fgo.tau3_hat", "vessel.u", "vessel.v", "vessel.r"],
        outputs=["tau1_hat", "tau3_hat", "u", "v", "r"],
        check_unused=False,
    )


def test_signals_and_sizes():
    sys = fgo_block()
    assert sys.name == "fgo"
    assert sys.state_labels == ["uh", "rh", "I1", "I3"]
    assert sys.input_labels == ["U", "beta_hat", "r", "tau_u", "tau_r"]
    assert sys.output_labels == ["tau1_hat", "tau3_hat"]
    for key, value in nominal_params().items():
        assert P[key] == value


def test_hand_calculation():
    # U = 2, beta_hat = 0: u = 2, v = 0; uh = 1.9: e_u = 0.1, sig^0.9(0.1) = 0.1258925
    # r = 0.01, rh = 0.0: e_r = 0.01, sig^0.9(0.01) = 0.0158489
    x = [1.9, 0.0, 0.002, -0.001]
    u = [2.0, 0.0, 0.01, 1.0e5, 2.0e6]
    d1_hat = 10 * 0.1258925 + 25 * 0.002
    d3_hat = 10 * 0.0158489 + 25 * -0.001
    duh, drh, di1, di3 = fgo_rhs(0.0, x, u, P)
    assert di1 == pytest.approx(0.1258925, rel=1e-6)
    assert di3 == pytest.approx(0.0158489, rel=1e-5)
    assert duh == pytest.approx((-D11 * 2.0 + 1.0e5) / M11 + d1_hat, rel=1e-6)
    assert drh == pytest.approx((-D33 * 0.01 + 2.0e6) / M33 + d3_hat, rel=1e-5)
    out = fgo_block().output(0, x, u)
    assert out[0] == pytest.approx(M11 * d1_hat, rel=1e-6)
    assert out[1] == pytest.approx(M33 * d3_hat, rel=1e-5)
    # with sideslip the coupling terms enter: v = 2 sin 0.1
    uu, vv = 2 * math.cos(0.1), 2 * math.sin(0.1)
    duh2 = fgo_rhs(0.0, [uu, 0.0, 0.0, 0.0], [2.0, 0.1, 0.01, 0.0, 0.0], P)[0]
    assert duh2 == pytest.approx((M22 * vv * 0.01 - D11 * uu) / M11, rel=1e-9)
    drh2 = fgo_rhs(0.0, [uu, 0.01, 0.0, 0.0], [2.0, 0.1, 0.01, 0.0, 0.0], P)[1]
    assert drh2 == pytest.approx(((M11 - M22) * uu * vv - D33 * 0.01) / M33, rel=1e-9)


def test_recovers_constant_and_sinusoidal_disturbance():
    """Surge: constant 1e5 N; yaw: 1e7 sin(0.2 t) N m, with sway-yaw coupling active."""
    T = np.arange(0.0, 30.0, 0.01)
    tau3 = 1.0e7 * np.sin(0.2 * T)
    U = {"tau_u": D11 * 3.0, "tau_r": 0.0, "tau_d[0]": 1.0e5, "tau_d[1]": 0.0, "tau_d[2]": tau3}
    r = simulate(_observed_vessel(), T, U=U, X0={"vessel_u": 3.0, "fgo_uh": 3.0})
    late = T >= 5.0
    assert np.max(np.abs(r.outputs["tau1_hat"][late] - 1.0e5)) < 1.0  # N
    # linearised, the tracking error of a sine is |s^2 / (s^2 + 10 s + 25)| = 0.16 %
    # at 0.2 rad/s; allow twice that for the fractional power
    assert np.max(np.abs(r.outputs["tau3_hat"][late] - tau3[late])) < 0.0032 * 1.0e7
    assert np.max(np.abs(r.outputs["tau3_hat"][late] - tau3[late])) > 0.0005 * 1.0e7
    # the coupling terms were active (the FGO would be biased had they been wrong)
    assert np.max(np.abs(r.outputs["v"])) > 0.1
    # finite-time convergence of the constant channel: settled within a few seconds
    err1 = np.abs(r.outputs["tau1_hat"] - 1.0e5)
    assert err1[0] == pytest.approx(1.0e5)
    assert np.all(err1[T >= 3.0] < 0.01 * 1.0e5)


def test_estimates_model_error_with_nominal_masses():
    """Plant 7/6 heavier than the nominal model: the estimate is the total disturbance
    as the nominal model sees it, tau1_tot = m11_nom u' - (m22_nom v r - d11 u + tau_u)."""
    T = np.arange(0.0, 20.0, 0.01)
    tau_u = 3.0e5 * np.ones_like(T)
    U = {"tau_u": tau_u, "tau_r": 0.0, "tau_d[0]": 5.0e4, "tau_d[1]": 0.0, "tau_d[2]": 0.0}
    r = simulate(_observed_vessel({"mass_scale": 7 / 6}), T, U=U, X0={"vessel_u": 2.0, "fgo_uh": 2.0})
    u = r.outputs["u"]
    du = np.gradient(u, T)
    total = M11 * du - (-D11 * u + tau_u)  # v = r = 0 here
    late = (T >= 5.0) & (T <= 19.0)
    assert np.max(np.abs(r.outputs["tau1_hat"][late] - total[late])) < 0.002 * np.max(np.abs(total))
    # and it differs from the external disturbance alone: the mass error is included
    assert abs(total[late].mean() - 5.0e4) > 1.0e4


@pytest.mark.parametrize(
    "key, value",
    [("lambda3", 0.0), ("lambda4", -1.0), ("lambda5", 0.0), ("lambda6", -25.0),
     ("rho3", 1.0), ("rho3", 0.0), ("rho4", 1.5), ("m11_nom", 0.0), ("m33_nom", -1.0)],
)
def test_bad_gains_raise(key, value):
    with pytest.raises(ValueError, match=key):
        fgo_block({key: value})
