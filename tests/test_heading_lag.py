"""The heading loop designed for the thrusters (``amsv_blocks.heading_lag``) and the ``heading`` option of the loops."""

import math
import warnings

import control as ct
import numpy as np
import pytest

from amsv_blocks import heading_lag
from amsv_blocks.actuator import SUPPLY_TAU_R_MAX
from amsv_blocks.heading_lag import DEFAULT_PARAMS, heading_lag_block, pd_gains
from amsv_blocks.simulate import BackendFallbackWarning
from amsv_blocks.systems.loops import GUIDANCE_LAWS, build_loop
from amsv_blocks.systems.run import run_scenario
from amsv_blocks.parameter_sets import limits_params
from amsv_blocks.systems.scenario import PAPER_SCENARIO, Scenario

M33, D33 = DEFAULT_PARAMS["m33_nom"], DEFAULT_PARAMS["d33_nom"]
INPUTS = ("psi", "r", "U", "beta_hat", "psi_d", "psi_d_dot", "psi_d_ddot", "tau3_hat")


# --- the design ---------------------------------------------------------------------


@pytest.mark.parametrize("omega_h, zeta_h, T_h", [(0.1, 0.8, 1.0), (0.2, 0.7, 1.0), (0.05, 1.0, 0.5), (0.3, 0.8, 0.0)])
def test_pd_gains_place_the_poles_of_the_lagged_yaw_loop(omega_h, zeta_h, T_h):
    """The closed loop psi' = r, m33 r' = -d33 r + tau, T tau' = tau_c - tau with the PD has the designed poles."""
    k_p, k_d = pd_gains(omega_h, zeta_h, T_h, M33, D33)
    pair = [1.0, 2 * zeta_h * omega_h, omega_h**2]
    if T_h > 0:
        A = np.array([[0.0, 1.0, 0.0], [0.0, -D33 / M33, 1.0 / M33], [-k_p / T_h, -k_d / T_h, -1.0 / T_h]])
        p = 1.0 / T_h + D33 / M33 - 2 * zeta_h * omega_h
        want = np.polymul(pair, [1.0, p])
    else:
        A = np.array([[0.0, 1.0], [-k_p / M33, -(D33 + k_d) / M33]])
        want = np.array(pair)
    # characteristic polynomials (a double root makes the eigenvalues ill-conditioned)
    np.testing.assert_allclose(np.poly(A), want, rtol=1e-9, atol=1e-12)


def test_defaults_give_the_documented_gains_and_margins():
    k_p, k_d = pd_gains(0.1, 0.8, 1.0, M33, D33)
    assert k_p == pytest.approx(4.125e7, rel=1e-3) and k_d == pytest.approx(3.197e8, rel=1e-3)
    # the bounded rate error commands a fifth of the thrusters' moment at most
    rate_moment = k_d * DEFAULT_PARAMS["r_h_max"]
    assert rate_moment == pytest.approx(1.6e6, rel=1e-2) and rate_moment < SUPPLY_TAU_R_MAX / 4
    # the PD's corner, where the bounded rate error takes over: 2.2 deg
    assert math.degrees(DEFAULT_PARAMS["r_h_max"] * k_d / k_p) == pytest.approx(2.22, abs=0.01)


def test_a_bandwidth_the_lag_cannot_give_is_refused_naming_it():
    with pytest.raises(ValueError, match="omega_h"):
        heading_lag_block({"omega_h": 0.7})  # 2 zeta omega = 1.12 > 1/T + d33/m33
    for key, bad in (("omega_d", 0.0), ("zeta_h", -1.0), ("T_h", -0.1), ("r_h_max", 0.0)):
        with pytest.raises(ValueError, match=key):
            heading_lag_block({key: bad})
    heading_lag_block({"T_h": 0.0, "omega_h": 2.0})  # no lag: any bandwidth


def _linear_block(**params):
    blk = heading_lag_block(params or None)
    return ct.linearize(blk, np.zeros(blk.nstates), np.array([0.0, 0.0, 2.25, 0.0, 0.0, 0.0, 0.0, 0.0]))


def _gain(lin, inp, omega):
    i = INPUTS.index(inp)
    return complex(ct.ss(lin.A, lin.B[:, [i]], lin.C[[0], :], lin.D[[0], [i]])(1j * omega))


@pytest.mark.parametrize("omega", [0.02, 0.31, 0.64, 1.9])
def test_the_disturbance_estimate_and_the_reference_moment_reach_the_thrusters_low_passed(omega):
    """tau3_hat -> tau_r is -omega_d/(s + omega_d); psi_d'' -> tau_r is m33 omega_ff^2/(s + omega_ff)^2."""
    lin = _linear_block()
    wd, wf = DEFAULT_PARAMS["omega_d"], DEFAULT_PARAMS["omega_ff"]
    s = 1j * omega
    assert _gain(lin, "tau3_hat", omega) == pytest.approx(-wd / (s + wd), rel=1e-5)
    assert _gain(lin, "psi_d_ddot", omega) == pytest.approx(M33 * wf**2 / (s + wf) ** 2, rel=1e-5)
    if omega >= 0.31:  # the wave band: the sea's moment is ridden, not cancelled
        assert abs(_gain(lin, "tau3_hat", omega)) < 0.16


def test_the_command_is_the_pd_plus_the_munk_feed_forward_and_bounded_in_large_errors():
    blk = heading_lag_block()
    k_p, k_d = pd_gains(0.1, 0.8, 1.0, M33, D33)
    beta, U = math.radians(3.0), 2.25
    munk = (DEFAULT_PARAMS["m11_nom"] - DEFAULT_PARAMS["m22_nom"]) * U**2 * math.cos(beta) * math.sin(beta)
    x0 = np.zeros(3)
    small = blk.output(0.0, x0, np.array([0.01, 0.001, U, beta, 0.0, 0.0, 0.0, 0.0]))
    assert small[0] == pytest.approx(-munk - k_p * 0.01 - k_d * 0.001, rel=1e-12)
    for err in (0.5, -2.0):  # a large heading error: the rate error it commands is r_h_max
        big = blk.output(0.0, x0, np.array([err, 0.0, U, beta, 0.0, 0.0, 0.0, 0.0]))
        assert big[0] == pytest.approx(-munk - math.copysign(k_d * DEFAULT_PARAMS["r_h_max"], err), rel=1e-12)
    assert heading_lag.SPEC.feedthrough["tau_r"] == ("psi", "r", "U", "beta_hat", "psi_d", "psi_d_dot")


# --- the option ---------------------------------------------------------------------------


def test_the_heading_option_follows_the_limits_and_can_be_chosen(straight):
    def heading_spec(**kw):
        loop = build_loop("alos", straight, **kw)
        return next(s for s in loop.syslist if s.name == "heading").spec

    from amsv_blocks import heading as paper

    assert heading_spec() is paper.SPEC
    assert heading_spec(actuator_limits=True) is heading_lag.SPEC
    assert heading_spec(actuator_limits=True, heading="paper") is paper.SPEC
    assert heading_spec(heading="actuator") is heading_lag.SPEC
    with pytest.raises(ValueError, match="heading"):
        build_loop("alos", straight, heading="fast")
    with pytest.raises(ValueError, match="k4"):  # the paper law's key is no key of the other loop
        build_loop("alos", straight, {"k4": 0.25}, actuator_limits=True)
    with pytest.raises(ValueError, match="heading"):
        Scenario(heading="lagged")
    # the scenario: the thrusters' heading loop takes the FT look-ahead it can follow
    sc = Scenario(actuator_limits=True)
    assert sc.loop_options()["heading"] == "actuator"
    assert sc.param_value("Delta") == limits_params("ft-eso-los", sc.u_cruise)["Delta"]
    assert PAPER_SCENARIO.param_value("Delta") == 15.0
    assert Scenario(actuator_limits=True, heading="paper").param_value("Delta") == 15.0
    assert Scenario(actuator_limits=True).with_params(Delta=20.0).param_value("Delta") == 20.0


@pytest.fixture(scope="module")
def straight():
    from amsv_blocks.planning import plan_path

    return plan_path(np.array([(0.0, 0.0, 0.0, 0.0), (3000.0, 0.0, 0.0, 0.0)]))


# --- every law holds a straight with the limits on, every gain at its default --------------

T_STRAIGHT = 400.0


#: The limits-on defaults' ALOS and ILOS (the fair comparison's 15.6 m look-ahead, tuned for tracking in a
#: 3.8 m sea) ring from a 5 m start: the yaw moment at the limit 23-24 % of the first 400 s, alternating,
#: decaying (none after 600 s; ``docs/fair_comparison.md``), the command peaking at 5.4x the limit.
#: Measured bounds, not the ideal: law -> (share of the time at the limit, command peak over the limit).
RINGING = {"alos": (0.30, 7.0), "ilos": (0.30, 7.0)}


@pytest.mark.parametrize("law", GUIDANCE_LAWS)
def test_every_law_holds_a_straight_with_the_limits_on_at_its_defaults(law):
    """3 km straight, 2.25 m/s, 5 m start, calm sea and H1/3 = 2 m: held, never sitting at the limit.

    With the paper's heading loop the same runs lose the path (FT-ESO-LOS) or sit
    at the limit 37-38 % of the time (ALOS, ILOS) (``docs/actuators.md``). With the
    tuned defaults ALOS and ILOS ring at the limit while they capture (``RINGING``),
    and it dies out.
    """
    for hs in (0.01, 2.0):
        sc = Scenario(poses=((0.0, 0.0, 0.0, 0.0), (3000.0, 0.0, 0.0, 0.0)), u_cruise=2.25, actuator_limits=True,
                      y_e0_m=5.0, hs_m=hs, t_final_s=T_STRAIGHT, seed=3)
        with warnings.catch_warnings():
            warnings.simplefilter("error", BackendFallbackWarning)  # the new block compiles
            res = run_scenario(law, sc)
        t, ye, tau = res.t, res["y_e"], res["tau_r"]
        limited = np.abs(tau) >= 0.99 * SUPPLY_TAU_R_MAX
        at_limit = float(np.mean(limited))
        late = t >= T_STRAIGHT - 100.0
        share, peak = RINGING.get(law, (0.01, 3.0))
        assert at_limit <= share, (law, hs, at_limit)
        if law in RINGING:  # the ringing dies out: a fraction of it in the last 100 s, the swing smaller
            assert float(np.mean(limited[late])) <= 0.1 and np.max(np.abs(ye[late])) < np.max(np.abs(ye)), (law, hs)
        assert np.max(np.abs(ye)) < 20.0, (law, hs)  # inside the 5 m start's corridor
        assert np.max(np.abs(ye[late])) < 15.0, (law, hs)
        # the slow baselines (ALOS, ILOS at 381 m) drift out on the sea's mean sideslip and come back
        assert abs(ye[-1]) < np.max(np.abs(ye)) or np.max(np.abs(ye)) < 8.0, (law, hs)
        assert np.max(np.abs(res["tau_r_c"])) < peak * SUPPLY_TAU_R_MAX, (law, hs)


# --- routes planned within the turns the ship holds -----------------------------------------

ROUTE = ((0.0, 0.0, 0.0, 0.0), (1500.0, 0.0, 0.0, 0.0), (2700.0, 1200.0, math.pi / 2, 0.0))


def test_with_the_limits_on_a_route_is_planned_within_the_turns_the_ship_holds():
    import dataclasses

    from amsv_blocks.steady_turn import route_kappa_max

    free = Scenario(poses=ROUTE, u_cruise=2.25)
    held = dataclasses.replace(free, actuator_limits=True)
    bound = route_kappa_max(2.25, held.hs_m)
    assert held.route_kappa_max() == bound and free.route_kappa_max() is None
    assert free.path().max_abs_kappa() > bound  # the planner alone turns tighter than the ship holds
    assert held.path().max_abs_kappa() <= bound * (1 + 1e-9)
    own = dataclasses.replace(held, kappa_max=1.0 / 250.0)  # the scenario's own bound wins, looser too
    assert own.route_kappa_max() == 1.0 / 250.0 and own.path().max_abs_kappa() <= 1.0 / 250.0 * (1 + 1e-9)
    assert dataclasses.replace(held, kappa_max=math.inf).path().length == free.path().length
    with pytest.raises(ValueError, match="kappa_max"):
        dataclasses.replace(held, kappa_max=-1.0)


def test_poses_the_ship_cannot_join_name_the_leg_and_a_speed_that_would():
    import dataclasses

    tight = Scenario(poses=((0.0, 0.0, 0.0, 0.0), (1000.0, 0.0, 0.0, 0.0), (1500.0, 400.0, math.pi / 2, 0.0)),
                     u_cruise=2.25, actuator_limits=True)
    with pytest.raises(ValueError, match=r"leg 1 .*a speed of (\d\.\d\d) m/s") as err:
        tight.path()
    speed = float(err.value.args[0].split("a speed of ")[1].split(" m/s")[0])
    dataclasses.replace(tight, u_cruise=speed).path()  # that speed joins them
    with pytest.raises(ValueError):
        dataclasses.replace(tight, u_cruise=speed + 0.05).path()


def test_amsv_validate_says_which_leg_and_what_speed(tmp_path, capsys):
    from amsv_blocks.app.cli import main

    f = tmp_path / "tight.toml"
    f.write_text('[route]\nposes = [[0, 0, 0], [1000, 0, 0], [1500, 400, 90]]\n'
                 '[ship]\nactuator_limits = true\n[run]\nspeed = 2.25\n')
    assert main(["validate", str(f)]) == 2
    err = capsys.readouterr().err
    assert "leg 1" in err and "a speed of" in err and "[route] kappa_max" in err
    f.write_text('[route]\nposes = [[0, 0, 0], [1000, 0, 0], [1500, 400, 90]]\nkappa_max = 0.01\n'
                 '[ship]\nactuator_limits = true\n[run]\nspeed = 2.25\n')
    assert main(["validate", str(f)]) == 0  # the file's own bound: planned as asked
