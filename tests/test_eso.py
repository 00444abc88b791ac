"""Finite-time sideslip ESO (14): hand values, error dynamics (15), recovery of the sideslip."""

import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.eso import DEFAULT_PARAMS, eso_block, eso_update
from amsv_blocks.simulate import simulate

P = dict(DEFAULT_PARAMS)
KIN_INPUTS = ["U", "psi", "gamma_p", "beta", "beta_dot", "gamma_p_dot", "x_e"]


def _kinematics(small_angle: bool):
    """Cross-track kinematics (4) driven by a known sideslip ``beta`` (an input).

    ``small_angle=True`` uses the ESO's own model (12), so the error
    dynamics (15) hold exactly; ``False`` is the exact ``U sin(N + beta)``.
    """

    def rhs(t, x, u, p):
        speed, psi, gp, beta, _, gpd, x_e = u
        n_ang = psi - gp
        if small_angle:
            lat = speed * math.sin(n_ang) + speed * math.cos(n_ang) * beta
        else:
            lat = speed * math.sin(n_ang + beta)
        return [lat - gpd * x_e]

    return ct.nlsys(
        rhs, lambda t, x, u, p: [x[0]], inputs=KIN_INPUTS, outputs=["y_e"], states=["y_e"], name="kin"
    )


def _loop(small_angle: bool):
    return ct.interconnect(
        [_kinematics(small_angle), eso_block()],
        inplist=KIN_INPUTS,
        inputs=KIN_INPUTS,
        outlist=["y_e", "beta_hat", "ye_hat"],
        outputs=["y_e", "beta_hat", "ye_hat"],
    )


def _sig(x, a):
    return np.sign(x) * np.abs(x) ** a


def test_signals_and_sizes():
    sys = eso_block()
    assert sys.name == "eso"
    assert sys.state_labels == ["z1", "z2"]
    assert sys.input_labels == ["y_e", "x_e", "U", "psi", "gamma_p", "gamma_p_dot"]
    assert sys.output_labels == ["beta_hat", "ye_hat"]
    assert eso_block(name="other").name == "other"
    assert sys.output(0, [1.5, 0.03], np.zeros(6)).tolist() == [0.03, 1.5]


def eso_rhs(t, x, u):
    return eso_update(t, x, u, P["lambda1"], P["lambda2"], P["rho1"], P["eps_eso"])


def test_hand_calculation():
    # y_e = 12, z1 = 10: e1 = 2, sig^0.9(2) = 2^0.9 = 1.866066
    # N = 0.2 - 0.1 = 0.1; U = 3; z2 = 0.05; gamma_p' x_e = 0.01 * 4 = 0.04
    # z1' = 3 sin 0.1 + 3 cos 0.1 * 0.05 - 0.04 + 20 * 1.866066
    dz1, dz2 = eso_rhs(0.0, [10.0, 0.05], [12.0, 4.0, 3.0, 0.2, 0.1, 0.01])
    assert dz1 == pytest.approx(0.2995002 + 0.1492507 - 0.04 + 37.321319, rel=1e-6)
    assert dz2 == pytest.approx(400 * 1.866066, rel=1e-6)
    # negative error, odd power: sig^0.9(-2) = -1.866066; the angle difference is wrapped
    # N = wrap(2 pi - 0.1) = -0.1: z1' = 2 sin(-0.1) - 20 * 1.866066
    dz1, dz2 = eso_rhs(0.0, [0.0, 0.0], [-2.0, 0.0, 2.0, math.pi - 0.05, -math.pi + 0.05, 0.0])
    assert dz2 == pytest.approx(-746.4264, rel=1e-6)
    assert dz1 == pytest.approx(-0.1996668 - 37.321319, rel=1e-6)
    # zero error: no correction, only the model terms
    assert eso_rhs(0.0, [1.0, 0.0], [1.0, 0.0, 2.0, 0.0, 0.0, 0.0]) == (0.0, 0.0)


@settings(max_examples=50, deadline=None)
@given(
    e1=st.floats(-50, 50),
    e2=st.floats(-0.2, 0.2),
    beta=st.floats(-0.2, 0.2),
    beta_dot=st.floats(-0.01, 0.01),
    n_ang=st.floats(-1.2, 1.2),
    speed=st.floats(0.0, 8.0),
    gpd=st.floats(-0.02, 0.02),
    x_e=st.floats(-20, 20),
)
def test_error_dynamics_identity(e1, e2, beta, beta_dot, n_ang, speed, gpd, x_e):
    """(15) follows from (14) and the small-angle model (12), pointwise."""
    y_e = 7.0
    z1, z2 = y_e - e1, beta - e2
    dz1, dz2 = eso_rhs(0.0, [z1, z2], [y_e, x_e, speed, n_ang, 0.0, gpd])
    dy_e = speed * math.sin(n_ang) + speed * math.cos(n_ang) * beta - gpd * x_e
    de1 = dy_e - dz1
    de2 = beta_dot - dz2
    s = _sig(e1, P["rho1"])
    assert de1 == pytest.approx(speed * math.cos(n_ang) * e2 - P["lambda1"] * s, abs=1e-9 * (1 + abs(dz1)))
    assert de2 == pytest.approx(-P["lambda2"] * s + beta_dot, abs=1e-9 * (1 + abs(dz2)))


def test_error_dynamics_trajectory_matches_15():
    """Plant (12) + ESO simulated together equal (15) integrated on its own."""
    T = np.arange(0.0, 2.0, 1e-3)
    w, b0, b1 = 0.5, 0.03, 0.01
    beta = b0 + b1 * np.sin(w * T)
    beta_dot = b1 * w * np.cos(w * T)
    n_ang = 0.15
    U = {"U": 3.0, "psi": n_ang, "gamma_p": 0.0, "beta": beta, "beta_dot": beta_dot,
         "gamma_p_dot": 0.004, "x_e": 6.0}
    r = simulate(_loop(True), T, U=U, X0={"kin_y_e": 30.0, "eso_z1": 25.0, "eso_z2": 0.0})
    e1 = r.outputs["y_e"] - r.outputs["ye_hat"]
    e2 = beta - r.outputs["beta_hat"]

    # (15) as its own system, driven by beta'
    def err_rhs(t, x, u, p):
        s = math.copysign(abs(x[0]) ** p["rho1"], x[0]) if x[0] else 0.0
        return [3.0 * math.cos(n_ang) * x[1] - p["lambda1"] * s, -p["lambda2"] * s + u[0]]

    err = ct.nlsys(err_rhs, None, inputs=["beta_dot"], states=["e1", "e2"], outputs=2, params=P, name="err")
    r15 = simulate(err, T, U=beta_dot, X0=[5.0, b0])
    # inputs are held over each step in both runs, so the two agree to RK4 accuracy
    assert np.max(np.abs(e1 - r15.states[0])) < 1e-4
    assert np.max(np.abs(e2 - r15.states[1])) < 1e-4
    assert abs(e1[0] - 5.0) < 1e-12 and abs(e2[-1]) < 1e-3


def _run_kinematic(beta, T, n_ang=0.1, gpd=0.01, x_e=5.0):
    U = {"U": 3.0, "psi": n_ang, "gamma_p": 0.0, "beta": beta, "beta_dot": 0.0,
         "gamma_p_dot": gpd, "x_e": x_e}
    return simulate(_loop(False), T, U=U, X0={"kin_y_e": 30.0, "eso_z1": 30.0, "eso_z2": 0.0})


def test_recovers_constant_sideslip():
    """2 deg initial error gone in well under a second, as the paper reports (0.2 s)."""
    T = np.arange(0.0, 3.0, 1e-3)
    beta, n_ang = math.radians(2.0), 0.1
    r = _run_kinematic(beta, T, n_ang=n_ang)
    # With the exact kinematics the ESO converges to the sideslip its small-angle
    # model (12) sees: (sin(N + beta) - sin(N)) / cos(N) (0.004 deg below beta here).
    beta_model = (math.sin(n_ang + beta) - math.sin(n_ang)) / math.cos(n_ang)
    err = np.degrees(np.abs(r.outputs["beta_hat"] - beta_model))
    assert err[0] == pytest.approx(2.0, abs=0.01)
    assert np.all(err[T >= 0.5] < 1e-4)
    assert np.degrees(abs(r.outputs["beta_hat"][-1] - beta)) < 0.01
    # the known term -gamma_p' x_e is not mistaken for sideslip (it would be 0.96 deg)
    assert math.degrees(0.01 * 5.0 / (3.0 * math.cos(n_ang))) > 0.9


def test_recovers_slowly_varying_sideslip():
    T = np.arange(0.0, 20.0, 2e-3)
    beta = math.radians(2.0) + math.radians(1.0) * np.sin(0.3 * T)
    r = _run_kinematic(beta, T, n_ang=0.0, gpd=-0.005, x_e=-3.0)
    err = np.degrees(np.abs(r.outputs["beta_hat"] - beta))
    assert np.all(err[T >= 1.0] < 0.01)
    assert np.all(np.abs(r.outputs["y_e"] - r.outputs["ye_hat"])[T >= 1.0] < 1e-3)


@pytest.mark.parametrize(
    "key, value",
    [("rho1", 0.5), ("rho1", 1.0), ("rho1", 0.3), ("lambda1", 0.0), ("lambda2", -1.0),
     ("lambda1", float("nan")), ("lambda2", "x")],
)
def test_bad_gains_raise(key, value):
    with pytest.raises(ValueError, match=key):
        eso_block({key: value})


def test_unknown_key_raises():
    with pytest.raises(ValueError, match="lambda9"):
        eso_block({"lambda9": 1.0})


def test_fixed_step_agrees_with_input_output_response():
    """The same loop through control.input_output_response (adaptive RK45, tight tolerance)."""
    T = np.arange(0.0, 1.0, 1e-3)
    loop = _loop(False)
    u = np.array([3.0, 0.1, 0.0, math.radians(2.0), 0.0, 0.01, 5.0])[:, None] * np.ones((1, T.size))
    ref = ct.input_output_response(
        loop, T, u, [30.0, 30.0, 0.0], solve_ivp_method="RK45",
        solve_ivp_kwargs={"max_step": 2e-3, "rtol": 1e-8, "atol": 1e-10},
    )
    r = simulate(loop, T, U=u, X0=[30.0, 30.0, 0.0])
    assert np.max(np.abs(ref.outputs["beta_hat"] - r.outputs["beta_hat"])) < 1e-5
    assert np.max(np.abs(ref.outputs["y_e"] - r.outputs["y_e"])) < 1e-9


@settings(max_examples=50, deadline=None)
@given(rho1=st.floats(-5.0, 5.0, allow_nan=False))
def test_rho1_interval(rho1):
    if 0.5 < rho1 < 1.0:
        assert eso_block({"rho1": rho1}).params["rho1"] == rho1
    else:
        with pytest.raises(ValueError, match="rho1"):
            eso_block({"rho1": rho1})
