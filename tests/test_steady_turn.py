"""Steady-turn analysis against a long simulation, the closed form and the wave block."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks import steady_turn as stt
from amsv_blocks.simulate import simulate
from amsv_blocks.vessel import DEFAULT_PARAMS as VP
from amsv_blocks.vessel import vessel_block


def _pi_update(t, x, u, p):
    # u = [U, r, U_d, r_d]; integral states of the speed and yaw-rate errors
    return [u[0] - u[2], u[1] - u[3]]


def _pi_output(t, x, u, p):
    e_u, e_r = u[0] - u[2], u[1] - u[3]
    tau_u = -VP["m11"] * (0.2 * e_u + 0.01 * x[0])
    tau_r = -VP["m33"] * (1.0 * e_r + 0.2 * x[1])
    return [tau_u, tau_r]


def _turning_ship(U_d: float, r_d: float):
    """Vessel block + PI control of speed over ground and yaw rate (no model inside)."""
    ctrl = ct.nlsys(_pi_update, _pi_output, inputs=["U", "r", "U_d", "r_d"], outputs=["tau_u", "tau_r"],
                    states=["iu", "ir"], name="ctrl")
    loop = ct.interconnect(
        [vessel_block(name="vessel"), ctrl],
        connections=[["ctrl.U", "vessel.U"], ["ctrl.r", "vessel.r"],
                     ["vessel.tau_u", "ctrl.tau_u"], ["vessel.tau_r", "ctrl.tau_r"]],
        inplist=[["ctrl.U_d"], ["ctrl.r_d"], ["vessel.tau_d[0]"], ["vessel.tau_d[1]"], ["vessel.tau_d[2]"]],
        inputs=["U_d", "r_d", "d0", "d1", "d2"],
        outlist=["vessel.x", "vessel.y", "vessel.u", "vessel.v", "vessel.r", "vessel.U", "vessel.beta",
                 "ctrl.tau_u", "ctrl.tau_r"],
        outputs=["x", "y", "u", "v", "r", "U", "beta", "tau_u", "tau_r"],
        check_unused=False,
    )
    return loop


@pytest.mark.parametrize("U, radius", [(2.5, 400.0), (3.0, 213.0)])
def test_steady_turn_matches_a_long_simulation(U, radius):
    """Sail a circle by feedback only; the steady state is the analysis' (1 %)."""
    kappa = 1.0 / radius
    loop = _turning_ship(U, U * kappa)
    T = np.arange(0.0, 3000.0 + 1e-9, 0.25)
    resp = simulate(loop, T, U={"U_d": U, "r_d": U * kappa}, X0={"vessel.u": U})
    y = {k: resp.outputs[k][-1] for k in ("u", "v", "r", "U", "beta", "tau_u", "tau_r")}
    ref = stt.steady_turn(U, kappa)
    assert y["U"] == pytest.approx(U, rel=1e-6)
    assert y["v"] == pytest.approx(ref.v, rel=1e-2)
    assert y["beta"] == pytest.approx(ref.beta, rel=1e-2)
    assert y["tau_r"] == pytest.approx(ref.tau_r, rel=1e-2)
    assert y["tau_u"] == pytest.approx(ref.tau_u, rel=1e-2)
    # and the ship's track is the circle: curvature from the last lap's positions
    x, yy = resp.outputs["x"][-400:], resp.outputs["y"][-400:]
    dx, dy = np.gradient(x, 0.25), np.gradient(yy, 0.25)
    ddx, ddy = np.gradient(dx, 0.25), np.gradient(dy, 0.25)
    k_track = (dx * ddy - dy * ddx) / np.hypot(dx, dy) ** 3
    assert np.median(k_track) == pytest.approx(kappa, rel=1e-3)


def test_closed_form_of_the_yaw_moment_and_design_numbers():
    """DESIGN.md: tau_r = r (d33 + (m11 - m22) m11 u^2 / d22) with v = -m11 u r / d22.

    DESIGN quotes about 1.0e7, 4.4e6, 0.95e6 N m at 3, 2.5, 2 m/s on a 213 m
    turn with ``u = U`` (sideslip neglected in u); with ``u = U cos(beta)``
    (exact) the moments are smaller (8.1e6, 3.6e6, 0.69e6)."""
    m11, m22, d22, d33 = VP["m11"], VP["m22"], VP["d22"], VP["d33"]
    for U, quoted in [(3.0, 1.0e7), (2.5, 4.4e6), (2.0, 0.95e6)]:
        r = U / 213.0
        t = stt.steady_turn(U, 1 / 213.0)
        assert t.tau_r == pytest.approx(r * (d33 + (m11 - m22) * m11 * t.u**2 / d22), rel=1e-12)
        assert t.v == pytest.approx(-m11 * t.u * r / d22, rel=1e-12)
        with_u_eq_U = r * (d33 + (m11 - m22) * m11 * U**2 / d22)
        assert abs(with_u_eq_U) == pytest.approx(quoted, rel=0.06)
        assert abs(t.tau_r) < abs(with_u_eq_U)
    # the bracket changes sign at u = sqrt(d33 d22 / ((m22 - m11) m11)) = 1.78 m/s
    u0 = math.sqrt(d33 * d22 / ((m22 - m11) * m11))
    assert u0 == pytest.approx(1.78, abs=0.01)
    t = stt.steady_turn_diagonal(np.array([u0 * 0.9, u0 * 1.1]), 1e-6)
    assert t["tau_r"][0] > 0 > t["tau_r"][1]


@settings(max_examples=60, deadline=None)
@given(st.floats(0.2, 6.0), st.floats(-0.03, 0.03))
def test_general_solver_equals_the_closed_form_for_the_diagonal_model(U, kappa):
    g = stt.steady_turn(U, kappa)
    d = stt.steady_turn_diagonal(U, kappa)
    for key in ("u", "v", "beta"):
        assert getattr(g, key) == pytest.approx(float(d[key]), rel=1e-9, abs=1e-12)
    assert g.tau_r == pytest.approx(float(d["tau_r"]), rel=1e-9, abs=1e-3)
    assert g.tau_u == pytest.approx(float(d["tau_u"]), rel=1e-9, abs=1e-3)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.5, 5.0), st.floats(-0.02, 0.02))
def test_coupled_model_sway_row_balances_and_matches_its_sinusoid_form(U, kappa):
    """Sway row m11 u r + d22 v + d23 r = 0: a cos(beta) + b sin(beta) = c in closed form."""
    model = stt.VesselModel.supply_vessel(coupled=True)
    t = stt.steady_turn(U, kappa, model)
    a, b, c = model.M[0, 0] * U * kappa, model.D[1, 1], -model.D[1, 2] * kappa
    beta = math.asin(c / math.hypot(a, b)) - math.atan2(a, b)
    assert t.beta == pytest.approx(beta, abs=1e-10)
    nu = np.array([t.u, t.v, t.r])
    resid = stt.coriolis_times_nu(model.M, nu) + model.D @ nu - np.array([t.tau_u, 0.0, t.tau_r])
    assert np.abs(resid).max() < 1e-6


def test_coriolis_terms_do_no_work():
    rng = np.random.default_rng(3)
    model = stt.VesselModel.supply_vessel(coupled=True)
    for _ in range(20):
        nu = rng.normal(size=3)
        assert abs(nu @ stt.coriolis_times_nu(model.M, nu)) < 1e-6 * np.abs(model.M).max()


def test_sea_load_matches_a_simulated_wave_block():
    from amsv_blocks.waves import wave_block, white_noise

    load = stt.sea_load("yaw")
    assert load.std_wave == pytest.approx(1.62e6, rel=0.01)  # DESIGN.md: 1.6e6 N m RMS
    T = np.arange(0.0, 6000.0 + 1e-9, 0.1)
    W = white_noise(T, seed=7)
    resp = simulate(wave_block(), T, U=W, X0=0.0)
    tau = resp.outputs["tau_w[2]"][T > 500.0]
    assert tau.mean() == pytest.approx(load.mean, abs=0.05 * load.std)
    assert tau.std() == pytest.approx(load.std, rel=0.05)


@pytest.mark.slow
def test_feasible_region_and_boundary():
    # the paper's 213 m turns at 3 m/s need more than the tunnel thrusters give
    assert not stt.feasible(3.0, 1 / 213.0, sea=False)
    assert stt.feasible(2.0, 1 / 213.0)
    Us = np.array([1.5, 2.0, 2.5, 3.0, 3.5])
    kmax = stt.feasible_boundary(Us)
    for U, k in zip(Us, kmax):
        assert 0.0 < k <= stt.DEFAULT_KAPPA_CAP
        below = np.linspace(0.0, k, 50)[:-1]
        assert stt.feasible(U, below).all()
        assert not stt.feasible(U, k * 1.001)
        m = stt.turn_margins(U, k)
        assert min(m["slack_r"], m["slack_u"]) == pytest.approx(0.0, abs=1.0)
    # a sideslip bound can only shrink the region
    k5 = stt.feasible_boundary(Us, beta_max=math.radians(5.0))
    assert np.all(k5 <= kmax + 1e-12)
    assert stt.steady_turn_diagonal(2.0, k5[1])["beta"] == pytest.approx(-math.radians(5.0), rel=1e-6)


def test_bad_input_raises():
    with pytest.raises(ValueError, match="U"):
        stt.steady_turn(0.0, 0.01)
    with pytest.raises(ValueError, match="kappa"):
        stt.steady_turn(2.0, float("nan"))
    with pytest.raises(ValueError, match="axis"):
        stt.sea_load("heave")
    with pytest.raises(ValueError, match="M and D"):
        stt.VesselModel(np.eye(2), np.eye(3))


def test_plot_returns_a_figure():
    import matplotlib

    matplotlib.use("Agg")
    fig = stt.plot_feasible_region(points={"paper": (3.0, 1 / 213.0)}, n=31)
    assert fig.axes and fig.axes[0].get_xlabel().startswith("speed")
    import matplotlib.pyplot as plt

    plt.close(fig)


# --- the route bound with the limits on ---------------------------------------------------


def test_route_bound_is_the_sideslip_bound_at_low_speed_and_the_thrusters_at_high():
    """At 2.25 m/s the bound is where the steady sideslip reaches 12 deg; at 3 m/s where the yaw moment meets the limit less the sea margin."""
    k = stt.route_kappa_max(2.25, 3.8)
    assert 1.0 / k == pytest.approx(281.3, abs=0.5)
    assert abs(stt.steady_turn_diagonal(2.25, k)["beta"]) == pytest.approx(stt.ROUTE_BETA_MAX, rel=1e-6)
    # the fair comparison's 300 m turns at 2.25 m/s are inside it
    assert stt.route_kappa_max(2.25, 3.8) > 1.0 / 300.0
    k3 = stt.route_kappa_max(3.0, 3.8)
    m = stt.turn_margins(3.0, k3, wave_params={"hs": 3.8})
    assert m["slack_r"] == pytest.approx(0.0, abs=1e3)  # the thrusters bind (N m)
    assert stt.route_kappa_max(3.0, 0.01) > k3  # a calmer sea leaves more of them for the turn
    # the largest speed for a curvature: the bound there is the curvature
    U = stt.route_speed(1.0 / 208.0, 3.8)
    assert 1.6 < U < 1.7 and stt.route_kappa_max(U, 3.8) >= 1.0 / 208.0 > stt.route_kappa_max(U + 0.02, 3.8)
    assert stt.route_speed(1.0 / 1000.0, 3.8) == 3.0 and stt.route_speed(1.0, 3.8) is None
