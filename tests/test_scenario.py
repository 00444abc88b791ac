"""The paper's scenario: poses, initial state, gains and parameter plumbing."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.reference import reference_signals
from amsv_blocks.systems.loops import GUIDANCE_LAWS, library_param_keys, loop_param_keys
from amsv_blocks.planning import PAPER_POSES
from amsv_blocks.systems.scenario import PAPER_SCENARIO, Scenario, quick_scenario


def test_paper_poses_of_section_6_1():
    # EQUATIONS.md: the third target heads -90 deg (the extracted text lost the sign).
    expected = [(0, 0, 0), (1000, 1500, 90), (2500, 2500, 0), (4000, 1500, -90), (5000, 0, 0)]
    got = [(x, y, round(math.degrees(h))) for x, y, h, _k in PAPER_POSES]
    assert got == expected


def test_path_passes_through_every_pose():
    path = PAPER_SCENARIO.path()
    s_targets = np.asarray(path.targets_s)
    x, y, theta, _kappa = path.evaluate(s_targets)
    for k, (px, py, ph, _) in enumerate(PAPER_POSES):
        assert math.hypot(x[k] - px, y[k] - py) < 1e-6
        assert abs(math.remainder(theta[k] - ph, 2 * math.pi)) < 1e-8


def test_paper_gains_of_section_6():
    sc = PAPER_SCENARIO
    # Section 6's values (paper), against what the scenario's loops get.
    paper = dict(lambda1=20, lambda2=400, rho1=0.9, rho2=0.45, k1=0.5, lambda3=10, lambda5=10,
                 lambda4=25, lambda6=25, rho3=0.9, rho4=0.9, a_tsm=5, b_tsm=0.5, p1=7, q1=9,
                 k2=20, k3=0.2, k4=2.5, hs=3.8)  # fmt: skip
    for key, value in paper.items():
        assert sc.param_value(key) == value, key
    # The baselines keep the paper's 5 L look-ahead; the two documented choices.
    assert sc.param_value("Delta_alos") == sc.param_value("Delta_ilos") == pytest.approx(5 * 76.2)
    assert (sc.param_value("Delta"), sc.param_value("omega_f")) == (15.0, 1.0)


def test_the_scenario_overrides_nothing_the_blocks_carry_the_documented_values():
    from amsv_blocks import command_filter, los

    assert PAPER_SCENARIO.params == ()
    assert (los.DEFAULT_PARAMS["Delta"], command_filter.DEFAULT_PARAMS["omega_f"]) == (15.0, 1.0)


def test_paper_section6_is_the_paper_s_literal_set():
    from amsv_blocks.parameter_sets import PAPER_SECTION6

    # EQUATIONS.md "Simulation parameters (Section 6)", written out independently
    paper = dict(Delta=381.0, lambda1=20, lambda2=400, rho1=0.9, rho2=0.45, k1=0.5, lambda3=10, lambda5=10,
                 lambda4=25, lambda6=25, rho3=0.9, rho4=0.9, a_tsm=5, b_tsm=0.5, p1=7, q1=9, k2=20, k3=0.2, k4=2.5)
    assert dict(PAPER_SECTION6) == paper
    # the blocks' defaults differ from it in the FT look-ahead alone
    assert {k for k, v in PAPER_SECTION6.items() if PAPER_SCENARIO.param_value(k) != v} == {"Delta"}
    literal = PAPER_SCENARIO.with_params(**PAPER_SECTION6)
    assert literal.block_params("ft-eso-los")["Delta"] == 381.0
    assert "Delta" not in literal.block_params("alos")  # ALOS has its own look-ahead


def test_the_thrusters_loop_gets_actuator_params_under_the_given_ones():
    from amsv_blocks.parameter_sets import ACTUATOR_PARAMS, limits_params

    limits = Scenario(actuator_limits=True)
    tuned = limits_params("ft-eso-los", limits.u_cruise)["Delta"]
    assert limits.param_value("Delta") == tuned != ACTUATOR_PARAMS["Delta"]  # the tuned look-ahead wins
    assert ACTUATOR_PARAMS["Delta"] == pytest.approx(381 * 30**0.45 / 30)
    assert limits.with_params(k4=3.0).param_value("Delta") == tuned  # any other override
    assert limits.with_params(Delta=20.0).param_value("Delta") == 20.0  # a given Delta wins
    assert dataclasses.replace(limits, heading="paper").param_value("Delta") == 15.0


def test_with_params_merges_and_none_restores_the_default():
    from amsv_blocks import los

    sc = PAPER_SCENARIO.with_params(Delta=20.0, k4=3.0)
    assert dict(sc.params) == {"Delta": 20.0, "k4": 3.0}
    assert PAPER_SCENARIO.param_value("Delta") == 15.0  # frozen: the original is unchanged
    back = sc.with_params(Delta=None)
    assert back.param_value("Delta") == los.DEFAULT_PARAMS["Delta"]
    assert "Delta" not in dict(back.params)
    # Hashable and equal by value, whatever order the overrides came in.
    a = Scenario(params={"k4": 3.0, "Delta": 20.0})
    assert a == sc and hash(a) == hash(sc)
    assert len({PAPER_SCENARIO, Scenario(), a}) == 2


@pytest.mark.parametrize(
    "params, match",
    [
        ({"Deltaa": 15.0}, "Deltaa"),  # misspelt: the message lists the keys
        ({"hs": 2.0}, "hs_m"),  # set by a field
        ({"mass_scale": 1.1}, "mass_scale"),
        ({"k4": "2.5"}, "k4"),
        ({"k4": [1.0]}, "k4"),
    ],
)
def test_bad_params_raise_naming_the_key(params, match):
    with pytest.raises(ValueError, match=match):
        Scenario(params=params)
    with pytest.raises(ValueError, match=match):
        PAPER_SCENARIO.with_params(**params)


def test_unknown_key_message_lists_the_blocks_keys():
    with pytest.raises(ValueError, match="lambda1") as err:
        PAPER_SCENARIO.with_params(lamda1=20.0)
    assert "Delta_alos" in str(err.value)


@pytest.mark.parametrize("guidance", GUIDANCE_LAWS)
def test_out_of_range_override_fails_when_the_loop_is_built(guidance):
    from amsv_blocks.systems import run_scenario

    sc = quick_scenario(10.0).with_params(rho2=1.5)  # (34)/(35): 0 < rho2 < 1
    with pytest.raises(ValueError, match="rho2"):
        run_scenario(guidance, sc)


def test_new_fields_defaults_and_checks():
    sc = PAPER_SCENARIO
    assert (sc.vessel_model, sc.mass_scale, sc.actuator_limits, sc.guidance) == ("supply", 1.0, False, "ft-eso-los")
    assert (sc.current_speed, sc.current_dir) == (0.0, 0.0)
    for changes, field in [
        (dict(vessel_model="tanker"), "vessel_model"),
        (dict(guidance="pid"), "guidance"),
        (dict(mass_scale=0.0), "mass_scale"),
        (dict(current_speed=-0.5), "current_speed"),
        (dict(current_dir=math.inf), "current_dir"),
        (dict(actuator_limits=1), "actuator_limits"),
        (dict(wave_filter="yes"), "wave_filter"),
        (dict(track_filter=1), "track_filter"),
        (dict(navigation=True, wave_filter=True), "navigation and wave_filter"),
    ]:
        with pytest.raises(ValueError, match=field):
            dataclasses.replace(sc, **changes)


def test_loop_options_carry_the_actuator_and_filter_fields():
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.run import run_scenario

    assert PAPER_SCENARIO.loop_options() == {
        "rate_feedforward": False, "vessel": "supply", "actuator_limits": False, "heading": "paper",
        "wave_filter": False, "track_filter": False,
    }  # fmt: skip
    # the paper's route at 3 m/s is beyond the turns the ship holds with its limits: no bound here
    sc = quick_scenario(60.0, actuator_limits=True, wave_filter=True, track_filter=True, sensor_noise=True,
                        kappa_max=math.inf)
    opts = sc.loop_options()
    assert (opts["actuator_limits"], opts["wave_filter"], opts["track_filter"], opts["sensor_noise"]) == (True,) * 4
    assert opts["heading"] == "actuator"  # the limits on: the heading loop designed for them
    assert dataclasses.replace(sc, heading="paper").loop_options()["heading"] == "paper"
    loop = build_loop("alos", sc.path(), sc.block_params("alos"), **opts)
    subs = {s.name: s for s in loop.syslist}
    assert {"wave_filter", "track_wave_filter"} <= set(subs)
    assert subs["actuator"].params["tau_r_max"] == pytest.approx(7.8e6) and subs["actuator"].nstates == 2
    # a filter key reaches the loops that have the filter, and is refused by none
    tuned = sc.with_params(wf_omega_c=0.3, twf_omega_y=0.1, T_r_act=0.2, T_u_act=0.2)
    p = tuned.block_params("alos")
    assert (p["wf_omega_c"], p["twf_omega_y"], p["T_r_act"]) == (0.3, 0.1, 0.2)
    assert "wf_omega_c" not in PAPER_SCENARIO.with_params(wf_omega_c=0.3).block_params("alos")
    res = run_scenario("alos", tuned)
    assert np.abs(res["tau_r"]).max() <= 7.8e6 + 1e-6


def test_fields_reach_the_plant():
    sc = dataclasses.replace(PAPER_SCENARIO, mass_scale=7 / 6, current_speed=0.5, current_dir=1.0)
    p = sc.block_params("ilos")
    assert (p["mass_scale"], p["current_speed"], p["current_dir"], p["hs"]) == (7 / 6, 0.5, 1.0, 3.8)
    assert "mass_scale" not in PAPER_SCENARIO.block_params("ilos")  # default: the plant's own


def test_initial_state_is_30_m_left_of_the_path_on_its_heading():
    sc = PAPER_SCENARIO
    x0, y0, psi0 = sc.initial_pose()
    path = sc.path()
    # Independent: the reference block's error formula (3) at s0.
    _s, _xp, _yp, gp, _kp, _gpd, _sd, x_e, y_e = reference_signals(path, sc.s0_m, x0, y0, psi0, 3.0, 0.0, 0.5, 0.45)
    assert y_e == pytest.approx(30.0, abs=1e-9)
    assert x_e == pytest.approx(0.0, abs=1e-9)
    assert psi0 == pytest.approx(gp)
    assert sc.u_cruise <= 3.0  # the supply-vessel model's validity


@settings(max_examples=30, deadline=None)
@given(s0=st.floats(0.0, 7000.0), offset=st.floats(-50.0, 50.0).filter(lambda v: abs(v) > 1e-3))
def test_initial_pose_offset_along_the_normal_anywhere(s0, offset):
    sc = dataclasses.replace(PAPER_SCENARIO, s0_m=s0, y_e0_m=offset)
    x0, y0, psi0 = sc.initial_pose()
    out = reference_signals(sc.path(), s0, x0, y0, psi0, 3.0, 0.0, 0.5, 0.45)
    assert out[8] == pytest.approx(offset, abs=1e-7)
    assert out[7] == pytest.approx(0.0, abs=1e-7)


def test_run_time_covers_the_path_at_cruise_speed():
    sc = PAPER_SCENARIO
    length = sc.path().length
    assert 7000 < length < 8000
    t = sc.t_final()
    assert sc.s0_m + t * sc.u_cruise <= length - sc.end_margin_m
    assert sc.s0_m + (t + 1) * sc.u_cruise > length - sc.end_margin_m
    assert sc.steady_start_s < t
    assert quick_scenario(120.0).t_final() == 120.0


@pytest.mark.parametrize("guidance", GUIDANCE_LAWS)
def test_block_params_are_known_to_the_loop(guidance):
    params = PAPER_SCENARIO.with_params(Delta=20.0).block_params(guidance)
    known = set().union(*loop_param_keys(guidance).values())
    assert set(params) <= known
    assert params["hs"] == 3.8
    # Delta is the FT-LOS look-ahead: only the FT loop takes it.
    assert ("Delta" in params) == (guidance == "ft-eso-los")


def test_alos_and_ilos_params_differ_only_in_guidance_keys():
    a = PAPER_SCENARIO.block_params("alos")
    i = PAPER_SCENARIO.block_params("ilos")
    common = set(a) & set(i)
    assert {k: a[k] for k in common} == {k: i[k] for k in common}
    assert set(a) ^ set(i) <= {"Delta_alos", "gamma_alos", "Delta_ilos", "sigma_ilos"}


@pytest.mark.parametrize(
    "changes, field",
    [
        (dict(u_cruise=-1.0), "u_cruise"),
        (dict(dt_s=0.03), "noise_dt_s"),
        (dict(y_e0_m=0.0), "y_e0_m"),
        (dict(hs_m=float("nan")), "hs_m"),
        (dict(t_final_s=-5.0), "t_final_s"),
    ],
)
def test_bad_scenario_values_raise_naming_the_field(changes, field):
    with pytest.raises(ValueError, match=field):
        Scenario(**changes)


def test_start_outside_the_path_raises():
    with pytest.raises(ValueError, match="s0_m"):
        dataclasses.replace(PAPER_SCENARIO, s0_m=1e5).initial_pose()
    with pytest.raises(ValueError, match="guidance"):
        PAPER_SCENARIO.block_params("pid")


def test_initial_sway_balances_the_mean_drift_load():
    # Independent check through the vessel's own equations (5): at v0 with
    # r = 0 the mean sway drift load and the sway damping cancel (v' = 0).
    from amsv_blocks import vessel, waves

    v0 = PAPER_SCENARIO.initial_sway()
    assert v0 == pytest.approx(waves.DEFAULT_PARAMS["drift_mean_sway"] / vessel.DEFAULT_PARAMS["d22"], rel=1e-15)
    x = [0.0, 0.0, 0.0, PAPER_SCENARIO.u_cruise, v0, 0.0]
    u = [0.0, 0.0, 0.0, waves.DEFAULT_PARAMS["drift_mean_sway"], 0.0]
    assert vessel.vessel_rhs(0.0, x, u, vessel.DEFAULT_PARAMS)[4] == pytest.approx(0.0, abs=1e-12)
    beta0 = math.degrees(math.atan2(v0, PAPER_SCENARIO.u_cruise))
    assert 1.0 < beta0 < 5.0  # "a few degrees", the paper's < 5 deg
    assert dataclasses.replace(PAPER_SCENARIO, v0_mps=0.0).initial_sway() == 0.0


_KNOWN = sorted(library_param_keys())


@settings(max_examples=60, deadline=None)
@given(
    chosen=st.dictionaries(st.sampled_from([k for k in _KNOWN if k not in ("hs", "mass_scale", "current_speed",
                                                                                 "current_dir")]),
                           st.floats(0.1, 10.0), max_size=6),
    bogus=st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=12),
)
def test_params_validation_and_order_free_storage(chosen, bogus):
    sc = Scenario(params=chosen)
    assert dict(sc.params) == chosen
    assert Scenario(params=dict(reversed(list(chosen.items())))) == sc  # order does not matter
    assert hash(sc) == hash(Scenario(params=list(chosen.items())))
    for key, value in chosen.items():
        assert sc.param_value(key) == value
    if bogus not in _KNOWN:
        with pytest.raises(ValueError, match=bogus):
            sc.with_params(**{bogus: 1.0})


def test_override_of_no_loop_of_the_scenario_is_refused():
    sc = PAPER_SCENARIO.with_params(m23=0.0)  # a key of the full-matrix vessel only
    with pytest.raises(ValueError, match="m23"):
        sc.block_params("ft-eso-los")
    assert dataclasses.replace(sc, vessel_model="supply-full").block_params("ft-eso-los")["m23"] == 0.0


def test_sensor_noise_densities_reach_the_noise_without_the_filter():
    from amsv_blocks import navigation
    from amsv_blocks.systems import run_scenario

    sc = dataclasses.replace(quick_scenario(2.0), sensor_noise=True)
    base = run_scenario("alos", sc)
    same = run_scenario("alos", sc.with_params(nav_sigma_psi=navigation.DEFAULT_PARAMS["nav_sigma_psi"]))
    louder = run_scenario("alos", sc.with_params(nav_sigma_psi=0.01))
    np.testing.assert_array_equal(same["tau_r"], base["tau_r"])  # the default, given explicitly
    assert not np.array_equal(louder["tau_r"], base["tau_r"])  # the compass noise the heading loop reads
    assert not any(name.startswith("nav_") for name in louder.signals)  # no filter block was added


@pytest.mark.parametrize(
    "changes, named",
    [
        (dict(hs_m=1000.0), r"hs_m = 1000.0 m: out of range, must lie in \(0, 14\] m \(the top of the WMO sea-state code"),
        (dict(hs_m=14.5), r"hs_m = 14.5"),
        (dict(current_speed=50.0), r"current_speed = 50.0 m/s: out of range, must lie in \[0, 5\] m/s"),
        (dict(current_speed=4.0), r"current_speed = 4.0 m/s is not below the ship's speed .* u_cruise = 3.0"),
        (dict(current_speed=3.0), r"current_speed = 3.0"),  # equal to the ship's speed: no way over ground
        (dict(seed=-1), r"seed = -1: out of range, must lie in \[0, inf\)"),
        (dict(seed=1.5), r"seed = 1.5: must be an integer"),
        (dict(seed=True), r"seed = True: must be an integer"),
        (dict(poses=((0.0, 0.0, 0.0), (1000.0, 0.0, 90.0))), r"poses\[1\] heading 90.0 is beyond one turn: .*radians"),
        (dict(poses=((0.0, 0.0, 0.0),)), r"at least two poses"),
        (dict(poses=((0.0, 0.0), (1.0, 1.0))), r"poses\[0\] must be 3 or 4 finite numbers"),
        (dict(poses=((0.0, 0.0, float("nan")), (1.0, 1.0, 0.0))), r"poses\[0\] must be 3 or 4 finite numbers"),
        (dict(t_final_s=float("nan")), r"t_final_s"),
    ],
)
def test_meaningless_values_are_refused_at_construction(changes, named):
    # each was accepted before and failed later (or ran): refused now, saying why
    with pytest.raises(ValueError, match=named):
        Scenario(**changes)


def test_the_bounds_leave_the_meaningful_cases_alone():
    from amsv_blocks.systems.scenario_fields import HS_MAX_M

    assert Scenario(hs_m=HS_MAX_M).hs_m == 14.0
    assert Scenario(current_speed=2.9).current_speed == 2.9  # below the 3 m/s cruise speed
    assert Scenario(seed=2**40).seed == 2**40
    # a heading of up to a turn is a heading in radians
    sc = Scenario(poses=((0.0, 0.0, -2.0 * math.pi), (1000.0, 0.0, 0.5 * math.pi)))
    assert sc.poses[1][2] == 0.5 * math.pi
