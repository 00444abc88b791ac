"""Vessel block against energy conservation, steady states and time constants."""

import math

import control as ct
import numpy as np
import pytest

from amsv_blocks.simulate import simulate
from amsv_blocks.vessel import DEFAULT_PARAMS, SUPPLY_VESSEL, kinetic_energy, nominal_params, vessel_block, vessel_rhs


def test_signal_names_and_sizes():
    sys = vessel_block()
    assert isinstance(sys, ct.NonlinearIOSystem)
    assert sys.state_labels == ["x", "y", "psi", "u", "v", "r"]
    assert sys.input_labels == ["tau_u", "tau_r", "tau_d[0]", "tau_d[1]", "tau_d[2]"]
    assert sys.output_labels == ["x", "y", "psi", "u", "v", "r", "U", "beta"]


def test_si_values_from_bis_scaling():
    # Independent arithmetic of the Bis system: M = m diag(1,1,L^2) Mbis, D = m sqrt(g/L) diag(1,1,L^2) Dbis.
    L, m, g = 76.2, 6.0e6, 9.8
    assert SUPPLY_VESSEL["m11"] == pytest.approx(m * 1.1274)
    assert SUPPLY_VESSEL["m33"] == pytest.approx(m * L**2 * 0.1278)
    assert SUPPLY_VESSEL["d22"] == pytest.approx(m * math.sqrt(g / L) * 0.1183)
    assert SUPPLY_VESSEL["d33"] == pytest.approx(m * L**2 * math.sqrt(g / L) * 0.0308)


def test_energy_conserved_without_damping():
    p = {"d11": 0.0, "d22": 0.0, "d33": 0.0}
    sys = vessel_block(p)
    T = np.linspace(0.0, 200.0, 2001)
    x0 = [0, 0, 0.3, 2.0, 0.4, 0.01]
    res = simulate(sys, T, 0.0, x0)
    e = kinetic_energy(res.states["u"], res.states["v"], res.states["r"], p)
    assert np.max(np.abs(e / e[0] - 1.0)) < 1e-8


def test_steady_surge_speed_is_tau_over_d11():
    tau = 2.0e5
    sys = vessel_block()
    T = np.linspace(0.0, 2000.0, 2001)
    res = simulate(sys, T, [tau, 0, 0, 0, 0], 0.0)
    assert res.outputs["u"][-1] == pytest.approx(tau / DEFAULT_PARAMS["d11"], rel=1e-6)


@pytest.mark.parametrize("state,m,d", [("u", "m11", "d11"), ("r", "m33", "d33")])
def test_free_decay_time_constant(state, m, d):
    sys = vessel_block()
    tc = DEFAULT_PARAMS[m] / DEFAULT_PARAMS[d]
    x0 = {"u": 0.0, "r": 0.0}
    x0[state] = 1.0 if state == "u" else 0.01
    T = np.linspace(0.0, 3 * tc, 3001)
    res = simulate(sys, T, 0.0, [0, 0, 0, x0["u"], 0, x0["r"]])
    sig = res.states[state]
    # Exactly one time constant later the signal is 1/e of its start (only that axis moves).
    k = np.searchsorted(T, tc)
    assert sig[k] / sig[0] == pytest.approx(math.exp(-T[k] / tc), rel=1e-6)


@pytest.mark.parametrize("psi", [0.0, math.pi / 2, -2.5, 3.0])
def test_kinematics_rotate_body_velocity(psi):
    u, v = 2.0, 0.5
    dx = vessel_rhs(0.0, [0, 0, psi, u, v, 0.0], [0] * 5, DEFAULT_PARAMS)
    assert dx[0] == pytest.approx(u * math.cos(psi) - v * math.sin(psi))
    assert dx[1] == pytest.approx(u * math.sin(psi) + v * math.cos(psi))
    world_speed = math.hypot(dx[0], dx[1])
    assert world_speed == pytest.approx(math.hypot(u, v))


def test_outputs_speed_and_sideslip():
    sys = vessel_block()
    y = sys.output(0.0, [1, 2, 0.1, 3.0, 0.2, 0.0], [0] * 5)
    assert y[6] == pytest.approx(math.hypot(3.0, 0.2))
    assert y[7] == pytest.approx(math.atan2(0.2, 3.0))


def test_current_adds_to_world_velocity():
    sys = vessel_block({"current_speed": 0.5, "current_dir": math.pi / 2})
    dx = sys.dynamics(0.0, [0, 0, 0.0, 2.0, 0.0, 0.0], [0] * 5)
    assert dx[0] == pytest.approx(2.0) and dx[1] == pytest.approx(0.5)
    y = sys.output(0.0, [0, 0, 0.0, 2.0, 0.0, 0.0], [0] * 5)
    assert y[7] == pytest.approx(math.atan2(0.5, 2.0))


def test_mass_scale_changes_plant_only():
    x = [0, 0, 0, 0, 0, 0]
    tau = [1e6, 0, 0, 0, 0]
    a = vessel_rhs(0, x, tau, DEFAULT_PARAMS)
    b = vessel_rhs(0, x, tau, {**DEFAULT_PARAMS, "mass_scale": 7 / 6})
    assert b[3] == pytest.approx(a[3] * 6 / 7)
    assert nominal_params()["m11_nom"] == DEFAULT_PARAMS["m11"]


@pytest.mark.parametrize(
    "bad",
    [{"m11": -1.0}, {"m22": 0.0}, {"mass_scale": 0.0}, {"d11": -5.0}, {"m33": float("nan")}, {"current_speed": -1.0}],
)
def test_bad_parameters_name_the_parameter(bad):
    (key,) = bad
    with pytest.raises(ValueError, match=key):
        vessel_block(bad)


def test_unknown_parameter_rejected():
    with pytest.raises(ValueError, match="unknown"):
        vessel_block({"mass": 1.0})


# --- the full-matrix vessel (MSS supply.m with its sway-yaw couplings) -------------

from amsv_blocks import vessel_full  # noqa: E402

NO_COUPLING = {"m23": 0.0, "d23": 0.0, "d32": 0.0}


def test_full_matrices_from_bis_scaling():
    # Independent: supply.m's matrix form M = m Tinv^2 (T Mbis Tinv), D likewise with sqrt(g/L).
    L, m, g = 76.2, 6.0e6, 9.8
    T, Ti = np.diag([1, 1, 1 / L]), np.diag([1, 1, L])
    Mbis = np.array([[1.1274, 0, 0], [0, 1.8902, -0.0744], [0, -0.0744, 0.1278]])
    Dbis = np.array([[0.0358, 0, 0], [0, 0.1183, -0.0124], [0, -0.0041, 0.0308]])
    np.testing.assert_allclose(vessel_full.mass_matrix(), m * Ti @ Ti @ (T @ Mbis @ Ti), rtol=1e-12)
    np.testing.assert_allclose(vessel_full.damping_matrix(), m * Ti @ Ti @ (math.sqrt(g / L) * T @ Dbis @ Ti), rtol=1e-12)


def test_full_vessel_without_coupling_is_the_diagonal_vessel():
    full = vessel_full.vessel_full_block(NO_COUPLING)
    diag = vessel_block()
    assert full.state_labels == diag.state_labels and full.input_labels == diag.input_labels
    assert full.output_labels == diag.output_labels
    T = np.linspace(0.0, 200.0, 801)
    rng = np.random.default_rng(11)
    U = np.vstack([2e5 + 5e4 * rng.standard_normal(T.size), 1e6 * rng.standard_normal(T.size),
                   1e4 * rng.standard_normal((3, T.size))])  # fmt: skip
    x0 = [10.0, -5.0, 0.4, 2.5, 0.3, 0.01]
    for extra in ({}, {"mass_scale": 7 / 6, "current_speed": 0.4, "current_dir": 1.0}):
        a = simulate(vessel_full.vessel_full_block({**NO_COUPLING, **extra}), T, U, x0)
        b = simulate(vessel_block(extra or None), T, U, x0)
        np.testing.assert_array_equal(a.states, b.states)
        np.testing.assert_array_equal(a.outputs, b.outputs)


def test_full_vessel_energy_conserved_without_forces_and_damping():
    # C(nu) skew-symmetric: d/dt (1/2 nu^T M nu) = -nu^T D nu + nu^T tau = 0 here.
    p = {"d11": 0.0, "d22": 0.0, "d33": 0.0, "d23": 0.0, "d32": 0.0}
    T = np.linspace(0.0, 200.0, 4001)
    res = simulate(vessel_full.vessel_full_block(p), T, 0.0, [0, 0, 0.3, 2.0, 0.4, 0.02])
    e = vessel_full.kinetic_energy(res.states["u"], res.states["v"], res.states["r"], p)
    assert np.max(np.abs(e / e[0] - 1.0)) < 1e-8
    # the coupling really moves energy between the axes (not a trivial check)
    assert np.ptp(res.states["u"]) > 0.1


def test_full_vessel_steady_yaw_response_is_the_linear_dc_gain():
    # A small constant moment from rest: steady (v, r) = D^-1 (0, N); the Coriolis
    # terms are second order in the velocities and vanish at this amplitude.
    N = 1.0e5
    res = simulate(vessel_full.vessel_full_block(), np.linspace(0.0, 2000.0, 4001), [0.0, N, 0, 0, 0], 0.0)
    D = vessel_full.damping_matrix()
    v_ss, r_ss = np.linalg.solve(D[1:, 1:], [0.0, N])
    assert res.states["r"][-1] == pytest.approx(r_ss, rel=1e-3)
    assert res.states["v"][-1] == pytest.approx(v_ss, rel=1e-2)
    # and the coupling matters: the diagonal vessel's r = N / d33 differs
    assert abs(r_ss - N / DEFAULT_PARAMS["d33"]) > 1e-3 * abs(r_ss)


@pytest.mark.parametrize("bad", [{"m23": 1e9}, {"d23": float("nan")}, {"m22": 0.0}, {"coupling": 1.0}])
def test_full_vessel_bad_parameters_named(bad):
    (key,) = bad
    with pytest.raises(ValueError, match=key):
        vessel_full.vessel_full_block(bad)
