"""initial_state: any loop of build_loop, any path; observers start from what they measure."""

import math

import numpy as np
import pytest

from amsv_blocks.planning import plan_path
from amsv_blocks.reference import reference_signals
from amsv_blocks.simulate import SimulationDiverged, simulate
from amsv_blocks.systems import GUIDANCE_LAWS, PAPER_SCENARIO, build_loop, initial_state, quick_scenario
from amsv_blocks.systems.start import input_signals

T_RUN = 60.0
#: A user's own route: three poses, turns both ways, 2.3 km.
USER_POSES = np.array([(0.0, 0.0, math.radians(45.0), 0.0), (600.0, 900.0, math.radians(100.0), 0.0),
                       (400.0, 2000.0, math.radians(60.0), 0.0)])  # fmt: skip
#: Starts (fraction of the path length for s0, y_e0 m, heading offset deg):
#: the largest offsets, either side, heading away from the path, and an
#: on-path start turned 30 deg off; on a straight part and in turns.
STARTS = [(0.0, 50.0, 30.0), (0.4, -50.0, -30.0), (0.7, 0.0, 30.0)]


@pytest.fixture(scope="module")
def paths():
    return {"paper": PAPER_SCENARIO.path(), "user": plan_path(USER_POSES)}


def _inputs(navigation, seed=1):
    sc = quick_scenario(T_RUN, navigation=navigation)
    T = np.arange(int(round(T_RUN / sc.dt_s)) + 1) * sc.dt_s
    return sc, T, input_signals(sc, T, seed)


def _outputs_at_start(loop, X0, U):
    """The loop's outputs at t = 0 from X0, read through the public ``loop.output``."""
    x = np.zeros(loop.nstates)
    for key, value in X0.items():
        x[list(loop.state_labels).index(key.replace(".", "_"))] = value
    u = np.array([np.ravel(U[name])[0] if np.ndim(U[name]) else U[name] for name in loop.input_labels])
    return dict(zip(loop.output_labels, loop.output(0.0, x, u)))


@pytest.mark.parametrize("navigation", [False, True], ids=["sensors-ideal", "navigation"])
@pytest.mark.parametrize("guidance", GUIDANCE_LAWS)
@pytest.mark.parametrize("which", ["paper", "user"])
def test_no_loop_diverges_from_large_starts(paths, which, guidance, navigation):
    path = paths[which]
    sc, T, U = _inputs(navigation)
    loop = build_loop(guidance, path, sc.block_params(guidance), navigation=navigation, sensor_noise=navigation)
    for frac, y_e0, off_deg in STARTS:
        X0 = initial_state(loop, path, s0=frac * path.length, y_e0=y_e0, psi_offset=math.radians(off_deg), u0=3.0)
        res = simulate(loop, T, U=U, X0=X0, divergence={"y_e": 300.0})
        ye = np.asarray(res.outputs["y_e"])
        assert ye[0] == pytest.approx(y_e0, abs=1e-9)
        # Bounded: the baselines (381 m look-ahead) swing out by up to ~48 m
        # before turning back from a 30 deg heading away; the FT loop by ~5 m.
        margin = 10.0 if guidance == "ft-eso-los" else 60.0
        assert np.all(np.isfinite(ye)) and np.max(np.abs(ye)) < abs(y_e0) + margin, (frac, y_e0, off_deg)
        if guidance == "ft-eso-los":  # the paper's ~45 s settling: near the path after 60 s
            assert abs(ye[-1]) < 0.1 * max(abs(y_e0), 10.0), (frac, y_e0, off_deg)


def test_eso_left_at_zero_diverges():
    """The issue's failure, reproduced: the same start with z1 = 0 instead of y_e."""
    path = PAPER_SCENARIO.path()
    sc, T, U = _inputs(False)
    loop = build_loop("ft-eso-los", path, sc.block_params("ft-eso-los"))
    X0 = initial_state(loop, path, y_e0=29.0, u0=3.0)
    assert X0["eso.z1"] == 29.0
    simulate(loop, T, U=U, X0=X0, divergence={"y_e": 300.0})  # converges
    with pytest.raises(SimulationDiverged):
        simulate(loop, T, U=U, X0={**X0, "eso.z1": 0.0}, divergence={"y_e": 300.0})


@pytest.mark.parametrize("navigation", [False, True], ids=["sensors-ideal", "navigation"])
@pytest.mark.parametrize("guidance", GUIDANCE_LAWS)
def test_observers_start_from_what_they_measure(paths, guidance, navigation):
    path = paths["user"]
    sc, _T, U = _inputs(navigation)
    loop = build_loop(guidance, path, sc.block_params(guidance), navigation=navigation, sensor_noise=navigation)
    U = {**U, "n_psi": 0.0, "n_r": 0.0} if navigation else U
    s0, y_e0, off, u0, v0, r0 = 900.0, -17.0, math.radians(12.0), 2.5, 0.1, 0.004
    X0 = initial_state(loop, path, s0=s0, y_e0=y_e0, psi_offset=off, u0=u0, v0=v0, r0=r0)
    out = _outputs_at_start(loop, X0, U)
    # Independent: the reference block's own error formula (3) at the start.
    ref = reference_signals(path, s0, out["x"], out["y"], out["psi"], out["U"], 0.0, 0.5, 0.45)
    assert ref[8] == pytest.approx(y_e0, abs=1e-9) and ref[7] == pytest.approx(0.0, abs=1e-9)
    assert out["y_e"] == pytest.approx(y_e0, abs=1e-9) and out["x_e"] == pytest.approx(0.0, abs=1e-9)
    assert math.remainder(out["psi"] - out["gamma_p"] - off, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    assert (out["u"], out["v"], out["r"]) == pytest.approx((u0, v0, r0), abs=1e-12)
    # No disturbance estimate from a mismatch the observer was started with.
    assert out["tau1_hat"] == pytest.approx(0.0, abs=1e-6)
    assert out["tau3_hat"] == pytest.approx(0.0, abs=1e-6)
    # the estimators start at 0; the oracle reads the ship's true sideslip
    assert out["beta_hat"] == (math.atan2(v0, u0) if guidance == "los-true-beta" else 0.0)
    assert math.remainder(out["psi_d"] - out["psi"], 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    assert out["psi_d_dot"] == pytest.approx(r0)
    if guidance in ("ft-eso-los", "eso-los"):
        assert out["ye_hat"] == pytest.approx(out["y_e"], abs=1e-12)
    if navigation:
        assert (out["psi_hat"], out["r_hat"]) == pytest.approx((out["psi"], out["r"]), abs=1e-12)


def test_default_surge_is_the_cruise_speed_and_states_belong_to_the_loop(paths):
    loop = build_loop("alos", paths["paper"], PAPER_SCENARIO.block_params("alos"))
    X0 = initial_state(loop, paths["paper"], y_e0=5.0)
    assert X0["vessel.u"] == PAPER_SCENARIO.u_cruise
    assert {k.replace(".", "_") for k in X0} <= set(loop.state_labels)
    assert not any(k.startswith(("eso.", "nav.")) for k in X0)


@pytest.mark.parametrize(
    "kw, name",
    [(dict(s0=-1.0), "s0"), (dict(s0=1e6), "s0"), (dict(y_e0=math.nan), "y_e0"),
     (dict(psi_offset=math.inf), "psi_offset"), (dict(u0="3"), "u0")],  # fmt: skip
)
def test_bad_start_raises_naming_it(paths, kw, name):
    loop = build_loop("ilos", paths["paper"])
    with pytest.raises(ValueError, match=name):
        initial_state(loop, paths["paper"], **kw)


@pytest.mark.parametrize("guidance", GUIDANCE_LAWS)
def test_full_matrix_vessel_starts_and_stays_bounded(paths, guidance):
    path = paths["user"]
    sc, T, U = _inputs(False)
    loop = build_loop(guidance, path, sc.block_params(guidance), vessel="supply-full")
    for frac, y_e0, off_deg in STARTS:
        X0 = initial_state(loop, path, s0=frac * path.length, y_e0=y_e0, psi_offset=math.radians(off_deg), u0=3.0)
        ye = np.asarray(simulate(loop, T, U=U, X0=X0, divergence={"y_e": 300.0}).outputs["y_e"])
        margin = 10.0 if guidance == "ft-eso-los" else 60.0
        assert np.max(np.abs(ye)) < abs(y_e0) + margin, (frac, y_e0, off_deg)


def test_a_lagged_actuator_starts_at_the_thrust_that_holds_the_start():
    """With the supply vessel's 1 s thrust lag the applied forces are states: they
    start at the diagonal model's steady balance of (5) at the initial velocities
    (the sea's mean drift load included), saturated, so the ship starts without
    surge or yaw acceleration."""
    from amsv_blocks import actuator
    from amsv_blocks.analysis.trim import straight_path
    from amsv_blocks.vessel import DEFAULT_PARAMS as V
    from amsv_blocks.waves import DEFAULT_PARAMS as W

    path = straight_path(3000.0)
    sc = quick_scenario(20.0, u_cruise=2.0, hs_m=0.01)
    loop = build_loop("ilos", path, {"hs": 0.01}, actuator_limits=True)
    u0, v0, r0 = 2.0, 0.05, 0.002
    X0 = initial_state(loop, path, s0=100.0, u0=u0, v0=v0, r0=r0)
    tau_u = V["d11"] * u0 - V["m22"] * v0 * r0 - W["drift_mean_surge"]
    tau_r = V["d33"] * r0 - (V["m11"] - V["m22"]) * u0 * v0 - W["drift_mean_yaw"]
    assert X0["actuator.tau_u"] == pytest.approx(tau_u, rel=1e-9)
    assert X0["actuator.tau_r"] == pytest.approx(float(np.clip(tau_r, -actuator.SUPPLY_TAU_R_MAX, actuator.SUPPLY_TAU_R_MAX)), rel=1e-9)
    # the loop's own right-hand side at the start: no surge or yaw acceleration
    # (a thrust starting at 0 would decelerate the ship at d11 u0 / m11)
    T = np.arange(0.0, 1.0, sc.dt_s)
    U = {k: np.ravel(v)[0] if np.ndim(v) else v for k, v in input_signals(sc, T, seed=1).items()}
    u = np.array([U[name] for name in loop.input_labels])
    x = np.zeros(loop.nstates)
    for key, value in X0.items():
        x[loop.state_labels.index(key.replace(".", "_"))] = value
    dx = dict(zip(loop.state_labels, loop.dynamics(0.0, x, u)))
    assert abs(dx["vessel_u"]) < 1e-12 and abs(dx["vessel_r"]) < 1e-15
    x[loop.state_labels.index("actuator_tau_u")] = 0.0
    cold = dict(zip(loop.state_labels, loop.dynamics(0.0, x, u)))["vessel_u"]
    assert cold == pytest.approx(-tau_u / V["m11"], rel=1e-9)
    # the static actuator (limits off) has no states to set
    assert not any(k.startswith("actuator.") for k in initial_state(build_loop("ilos", path), path, s0=100.0))


@pytest.mark.parametrize("guidance", ["ft-eso-los", "alos"])
def test_wave_filters_start_at_the_measurement(paths, guidance):
    path = paths["user"]
    sc, _T, U = _inputs(False)
    loop = build_loop(guidance, path, sc.block_params(guidance), wave_filter=True, track_filter=True)
    X0 = initial_state(loop, path, s0=900.0, y_e0=-17.0, psi_offset=math.radians(12.0), u0=2.5, r0=0.004)
    out = _outputs_at_start(loop, X0, U)
    assert (out["psi_hat"], out["r_hat"]) == pytest.approx((out["psi"], out["r"]), abs=1e-12)
    assert out["ye_lf"] == pytest.approx(out["y_e"], abs=1e-9)
    assert out["psi_w_hat"] == 0.0 and out["ye_w_hat"] == 0.0 and out["b_hat"] == 0.0
