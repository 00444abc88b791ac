"""The one runner family: ``RunSpec``, ``run``, ``run_many``, ``time_grid``, the executors."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.simulate import SimulationDiverged, simulate
from amsv_blocks.systems import build_loop, quick_scenario
from amsv_blocks.systems.executor import map_ordered, map_unordered
from amsv_blocks.systems.run import run, run_many
from amsv_blocks.systems.spec import RunSpec, time_grid
from amsv_blocks.systems.start import input_signals, scenario_initial_state

T_RUN = 20.0


def _specs():
    sc = quick_scenario(T_RUN)
    return [
        RunSpec("alos", sc, seed=1),
        RunSpec("alos", sc, seed=2, overrides={"Delta_alos": 60.0}),
        RunSpec("alos", sc, seed=3, start={"y_e0": 5.0}),
        RunSpec("alos", sc, seed=4, mass_scale=7 / 6),
        RunSpec("ilos", sc, seed=1, keep=("y_e", "tau_r"), every=2),
    ]


@pytest.fixture(scope="module")
def alone():
    return [run(s) for s in _specs()]


def test_run_is_the_hand_built_run():
    """``run`` builds, starts and simulates as the steps written out by hand do, bit for bit."""
    sc = quick_scenario(T_RUN)
    res = run(RunSpec("ilos", sc, seed=5, backend="python"))
    loop = build_loop("ilos", sc.path(), sc.block_params("ilos"), **sc.loop_options())
    T = np.arange(int(round(T_RUN / sc.dt_s)) + 1) * sc.dt_s
    U = {k: v for k, v in input_signals(sc, T, 5).items() if k in loop.input_labels}
    ref = simulate(loop, T, U=U, X0=scenario_initial_state(loop, sc), backend="python")
    np.testing.assert_array_equal(res["y_e"], np.asarray(ref.outputs["y_e"]))
    np.testing.assert_array_equal(res.t, T)
    assert res.seed == 5 and res.guidance == "ilos"


def test_batched_runs_are_the_runs_alone(alone):
    """Runs of one loop structure batched in simulate_batch give each run's numbers bit for bit."""
    batched = run_many(_specs(), threads=2)
    for a, b in zip(alone, batched):
        assert set(a.signals) == set(b.signals)
        for k in a.signals:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)
        assert a.mass_scale == b.mass_scale and a.seed == b.seed
    assert set(batched[-1].signals) == {"y_e", "tau_r"} and batched[-1].t.size == alone[0].t.size // 2 + 1


@pytest.mark.parametrize("executor", ["serial", "processes"])
def test_same_seed_same_result_whatever_the_executor(alone, executor):
    res = run_many(_specs(), executor, batch=False, workers=2)
    for a, b in zip(alone, res):
        np.testing.assert_array_equal(a["y_e"], b["y_e"])


@pytest.mark.slow
def test_same_result_on_dask(alone):
    res = run_many(_specs()[:2], "dask", batch=False, workers=1)
    for a, b in zip(alone, res):
        np.testing.assert_array_equal(a["y_e"], b["y_e"])


def test_a_built_loop_runs_with_its_overrides_as_simulate_params():
    sc = quick_scenario(T_RUN)
    loop = build_loop("alos", sc.path(), sc.block_params("alos"), **sc.loop_options())
    by_law = run(RunSpec("alos", sc, seed=2, overrides={"Delta_alos": 60.0}))
    given = run_many([RunSpec(loop, sc, seed=2, overrides={"Delta_alos": 60.0}), RunSpec(loop, sc, seed=3)])
    np.testing.assert_array_equal(given[0]["y_e"], by_law["y_e"])
    assert given[0].guidance == loop.name
    assert not np.array_equal(given[1]["y_e"], given[0]["y_e"])


def test_start_state_keys_are_set_after_the_placement():
    sc = quick_scenario(2.0)
    res = run(RunSpec("ft-eso-los", sc, start={"y_e0": 7.0, "eso.z2": 0.1}, t_final=1.0))
    assert res["y_e"][0] == pytest.approx(7.0)
    assert res["eso_z2"][0] == 0.1


def test_divergence_is_raised_or_returned():
    sc = quick_scenario(T_RUN)
    bad = RunSpec("alos", sc, seed=1, overrides={"Delta_alos": 60.0})
    guard = [bad, bad.replace(seed=2)]
    # a guard at half the start offset: both runs stop at the first sample
    tight = [s.replace(scenario=dataclasses.replace(sc, ye_guard_m=sc.y_e0_m * 0.5)) for s in guard]
    out = run_many(tight, on_diverged="return")
    assert all(isinstance(e, SimulationDiverged) for e in out)
    assert "seed 2" in " ".join(out[1].__notes__)
    with pytest.raises(SimulationDiverged):
        run_many(tight)


def test_progress_callable_sees_every_run():
    seen = []
    run_many(_specs()[:3], progress=lambda i, spec, res: seen.append((i, spec.seed)))
    assert sorted(seen) == [(0, 1), (1, 2), (2, 3)]


@pytest.mark.parametrize(
    "fields, named",
    [(dict(step=-0.1), r"step must be a positive finite number \(s\), got -0.1"),
     (dict(t_final="9"), r"t_final must be a number, got '9'"),
     (dict(seed=-3), r"seed must be an integer >= 0, got -3"),
     (dict(start={"y0": 1.0}), r"unknown start key\(s\) \['y0'\]"),
     (dict(keep="y_e"), r"keep must be a sequence of signal names, got the string 'y_e'"),
     (dict(every=0), r"every must be a positive integer, got 0"),
     (dict(overrides=[1]), r"overrides must be a mapping"),
     (dict(online={"sensor_range": 9.0}), r"online options need obstacles")],
)  # fmt: skip
def test_runspec_names_the_bad_field(fields, named):
    with pytest.raises(ValueError, match=named):
        RunSpec("alos", **fields)


def test_run_many_refuses_bad_arguments():
    with pytest.raises(ValueError, match=r"executor must be one of .* got 'threads'"):
        run_many([RunSpec("alos")], "threads")
    with pytest.raises(ValueError, match=r"item 1 is dict"):
        run_many([RunSpec("alos"), {}])
    with pytest.raises(ValueError, match=r"on_diverged must be 'raise' or 'return', got 'skip'"):
        run_many([RunSpec("alos")], on_diverged="skip")


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 100_000), step=st.sampled_from([0.0125, 0.025, 0.05, 0.1, 0.2, 1.0]))
def test_time_grid_is_whole_steps(n, step):
    T = time_grid(n * step, step)
    assert T.size == n + 1 and T[0] == 0.0
    np.testing.assert_array_equal(T, np.arange(n + 1) * step)


@settings(max_examples=30, deadline=None)
@given(t=st.one_of(st.floats(allow_nan=True, allow_infinity=True).filter(lambda v: not (v > 0 and math.isfinite(v))),
                   st.just("5")))
def test_time_grid_refuses_a_bad_length(t):
    with pytest.raises(ValueError, match="t_final"):
        time_grid(t, 0.05)


def _square(x):
    return x * x


@pytest.mark.parametrize("executor", ["serial", "processes"])
def test_map_keeps_the_order_and_names_bad_arguments(executor):
    assert map_ordered(_square, range(7), executor=executor, workers=2) == [x * x for x in range(7)]
    assert sorted(i for i, _r in map_unordered(_square, [3, 4], executor=executor)) == [0, 1]
    with pytest.raises(ValueError, match=r"workers must be a positive integer, got 0"):
        map_ordered(_square, [1], executor=executor, workers=0)


def test_a_spec_with_obstacles_runs_online_and_far_obstacles_change_nothing():
    """``run`` dispatches to ``run_online``; with no obstacle in sensor range the segmented run is the plain run."""
    from amsv_blocks.avoidance.obstacles import ObstacleSet
    from amsv_blocks.systems.online import OnlineResult

    sc = quick_scenario(T_RUN)
    spec = RunSpec("alos", sc, seed=2)
    far = ObstacleSet.circles([(1.0e5, 1.0e5, 10.0)])
    online = run(spec.replace(obstacles=far, online={"sensor_range": 50.0, "check_every_s": 4.0}))
    plain = run(spec)
    assert isinstance(online, OnlineResult) and online.events == []
    np.testing.assert_allclose(online["y_e"], plain["y_e"], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(online.t, plain.t)


def test_specs_whose_parameters_change_the_loop_structure_are_not_batched_together():
    """A thruster lag adds actuator states: the lagged and the static loops run on their own kernels."""
    import amsv_blocks.systems.run as runner

    sc = quick_scenario(T_RUN)
    lag = {"T_r_act": 1.0, "T_u_act": 1.0}
    specs = [RunSpec("alos", sc, seed=1), RunSpec("alos", sc, seed=2, overrides=lag),
             RunSpec("alos", sc, seed=3), RunSpec("alos", sc, seed=4, overrides=lag)]
    prepared = [runner._prepare(s, {}, inputs=False) for s in specs]
    groups, alone = runner._batch_groups(prepared)
    assert sorted(map(sorted, groups)) == [[0, 2], [1, 3]] and alone == []
    for a, b in zip(run_many(specs), [run(s) for s in specs]):
        np.testing.assert_array_equal(a["y_e"], b["y_e"])
    assert "actuator_tau_r" in run_many(specs[1:2])[0].signals
