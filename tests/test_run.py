"""The runner: stored results of the paper scenario, inputs, defaults and refusals."""

import dataclasses

import numpy as np
import pytest

from amsv_blocks.systems import PAPER_SCENARIO, RunResult, quick_scenario, run_scenario
from amsv_blocks.systems.start import input_signals

#: 120 s quick runs of the paper scenario (seed 1, dt = 0.05 s), stored when
#: the scenario became "own choices + block overrides": y_e at 30, 60, 120 s
#: (m), whole-run RMS y_e (m) and peak |tau_r| (N m). The arithmetic of the
#: loop is deterministic; a change beyond 1e-9 (relative, and 1e-9 m
#: absolute for the small late errors) means the runs changed.
STORED = {
    "ft-eso-los": ((5.985044808424702, 0.17453084634033433, 0.011834112697170707), 10.327248221941968, 1330462023.2254295),
    "alos": ((26.890537777641335, 11.206383592351173, -32.46931120321616), 21.657166713875068, 349859107.96514815),
    "ilos": ((26.89523831012729, 11.225321221734013, -32.421276273983125), 21.648658655053413, 349859107.96514815),
}  # fmt: skip


@pytest.fixture(scope="module")
def quick_runs():
    # Stored at the scenario's former step, 0.05 s (now 0.0125 s: docs/wear.md).
    return {g: run_scenario(g, quick_scenario(120.0, dt_s=0.05)) for g in STORED}


@pytest.mark.parametrize("guidance", list(STORED))
def test_paper_scenario_runs_match_the_stored_results(quick_runs, guidance):
    res = quick_runs[guidance]
    (y30, y60, y120), rms, tau_peak = STORED[guidance]
    idx = [int(round(t / res.dt)) for t in (30.0, 60.0, 120.0)]
    assert res.t[idx].tolist() == [30.0, 60.0, 120.0]
    assert res["y_e"][idx] == pytest.approx([y30, y60, y120], rel=1e-9, abs=1e-9)
    assert np.sqrt(np.mean(res["y_e"] ** 2)) == pytest.approx(rms, rel=1e-9)
    assert np.max(np.abs(res["tau_r"])) == pytest.approx(tau_peak, rel=1e-9)


def test_result_reads_signals_and_states_by_name(quick_runs):
    res = quick_runs["alos"]
    assert isinstance(res, RunResult) and res.guidance == "alos" and res.mass_scale == 1.0
    assert res["vessel_x"][0] == pytest.approx(res["x"][0])  # a state, beside the outputs
    assert res["reference_s"][0] == PAPER_SCENARIO.s0_m and res["s"][-1] > 300.0
    assert res.rtf == pytest.approx(120.0 / res.wall_s)
    with pytest.raises(KeyError, match="y_e"):
        res["ye"]


def test_the_sea_does_not_depend_on_the_step():
    """The noise is held on the scenario's own grid: halving dt sees the same sea."""
    sc = quick_scenario(20.0)
    coarse, fine = np.arange(401) * 0.05, np.arange(801) * 0.025
    a, b = input_signals(sc, coarse, 4), input_signals(sc, fine, 4)
    for i in range(6):
        np.testing.assert_array_equal(a[f"w[{i}]"], b[f"w[{i}]"][::2])
        # held: constant over each noise sample (0.1 s = 4 fine steps)
        w = b[f"w[{i}]"][:-1].reshape(-1, 4)
        assert np.all(w == w[:, :1])
    assert a["u_ref"] == sc.u_cruise and "n_psi" not in a
    nav = input_signals(dataclasses.replace(sc, navigation=True), coarse, 4)
    np.testing.assert_array_equal(nav["w[3]"], a["w[3]"])  # sensor noise from its own stream
    assert np.std(nav["n_psi"]) > 0


def test_mass_scale_keyword_overrides_the_scenario():
    sc = dataclasses.replace(quick_scenario(5.0), mass_scale=5 / 6)
    assert run_scenario("ilos", sc).mass_scale == 5 / 6
    res = run_scenario("ilos", sc, mass_scale=7 / 6)
    assert res.mass_scale == 7 / 6 and res.scenario.mass_scale == 7 / 6


@pytest.mark.parametrize(
    "kw, match",
    [(dict(dt=0.03), "noise_dt_s"), (dict(dt=-0.05), "step"), (dict(t_final=1.02), "whole multiple"),
     (dict(params={"Delta": 10.0}), "Delta")],  # fmt: skip
)
def test_bad_run_arguments_raise(kw, match):
    # Delta belongs to the FT loop only: given to an ALOS run it is unknown.
    with pytest.raises(ValueError, match=match):
        run_scenario("alos", quick_scenario(2.0), **kw)


def test_default_scenario_is_the_paper_one():
    res = run_scenario("ft-eso-los", t_final=1.0)
    assert res.scenario is PAPER_SCENARIO and res["y_e"][0] == pytest.approx(PAPER_SCENARIO.y_e0_m)


def test_a_path_of_your_own_is_followed_as_the_scenario_path_would_be():
    """``path=`` runs the same steps on another path: a hand-built loop on that path gives the same run."""
    from amsv_blocks.planning import plan_path
    from amsv_blocks.simulate import simulate
    from amsv_blocks.systems import build_loop, initial_state

    sc = quick_scenario(20.0)
    path = plan_path([(0.0, 0.0, 0.3, 0.0), (1500.0, 600.0, 0.5, 0.0)])
    res = run_scenario("alos", sc, path=path, backend="python")
    loop = build_loop("alos", path, sc.block_params("alos"), **sc.loop_options())
    T = np.arange(int(round(20.0 / sc.dt_s)) + 1) * sc.dt_s
    U = {k: v for k, v in input_signals(sc, T, sc.seed).items() if k in loop.input_labels}
    X0 = initial_state(loop, path, s0=sc.s0_m, y_e0=sc.y_e0_m, u0=sc.u_cruise, v0=sc.initial_sway())
    ref = simulate(loop, T, U=U, X0=X0, backend="python")
    np.testing.assert_array_equal(res["y_e"], np.asarray(ref.outputs["y_e"]))
    np.testing.assert_array_equal(res["x"], np.asarray(ref.outputs["x"]))
    # the default path is the scenario's: passing it changes nothing, and the compiled backend agrees
    same = run_scenario("alos", sc, path=sc.path())
    np.testing.assert_allclose(same["y_e"], run_scenario("alos", sc)["y_e"], rtol=0, atol=1e-9)
    assert not np.allclose(same["x"], res["x"])


@pytest.mark.parametrize(
    "kwargs, named",
    [
        (dict(t_final=float("nan")), r"t_final must be a positive finite number \(s\), got nan"),
        (dict(t_final=float("inf")), r"t_final must be a positive finite number"),
        (dict(t_final=-10.0), r"t_final must be a positive finite number"),
        (dict(t_final="60"), r"t_final must be a number, got '60'"),
        (dict(seed=-1), r"seed must be an integer >= 0, got -1"),
        (dict(seed=2.5), r"seed must be an integer >= 0"),
        (dict(params=[("Delta", 20.0)]), r"overrides must be a mapping of block-parameter overrides, got list"),
        (dict(dt=float("nan")), r"step must be a positive finite number"),
        (dict(mass_scale="heavy"), r"mass_scale must be a number"),
    ],
)
def test_run_scenario_refuses_bad_arguments_before_building_anything(kwargs, named):
    # t_final = nan was "cannot convert float NaN to integer"; params = [...] an AttributeError
    with pytest.raises(ValueError, match=named):
        run_scenario("ft-eso-los", quick_scenario(60.0), **kwargs)


def test_build_loop_refuses_params_that_are_not_a_mapping():
    from amsv_blocks.systems.loops import build_loop

    with pytest.raises(ValueError, match=r"build_loop: params must be a mapping .* got list"):
        build_loop("alos", PAPER_SCENARIO.path(), params=[("Delta_alos", 100.0)])
