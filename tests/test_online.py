"""The closed loop with online replanning (amsv_blocks.systems.online)."""

import dataclasses

import numpy as np
import pytest

from amsv_blocks.avoidance import ObstacleSet
from amsv_blocks.simulate import simulate
from amsv_blocks.systems.loops import build_loop
from amsv_blocks.systems.online import run_online
from amsv_blocks.systems.start import input_signals, scenario_initial_state
from amsv_blocks.systems.scenario import PAPER_SCENARIO


def test_online_replanning_in_the_closed_loop():
    """Obstacle revealed mid-run: one replan, no jump in s or gamma_p, segmented run = one run before it."""

    sc = dataclasses.replace(PAPER_SCENARIO, poses=((0, 0, 0, 0), (2000, 0, 0, 0)), y_e0_m=2.0, t_final_s=230.0,
                             steady_start_s=100.0)
    ref = sc.path()
    params = sc.block_params("ft-eso-los")

    def build(p):
        return build_loop("ft-eso-los", p, params)

    T = np.arange(int(round(sc.t_final() / sc.dt_s)) + 1) * sc.dt_s
    U = input_signals(sc, T, sc.seed)
    X0 = scenario_initial_state(build(ref), sc)
    # the second obstacle is revealed later, while the ship is on (or past) the first detour
    obs = ObstacleSet.circles([(450.0, 10.0, 40.0), (950.0, -20.0, 40.0)])
    run = run_online(build, ref, obs, T, U, X0, speed=sc.u_cruise, sensor_range=300.0, check_every_s=5.0)
    events = [e for e in run.events if e["result"] is not None]
    assert len(events) == 2
    assert [e["revealed"] for e in events] == [[obs.obstacles[0].name], [obs.obstacles[1].name]]
    for e in events:
        assert e["result"].s_start > e["s_ship"] and e["gamma_p_jump"] < 1e-9
    ev = events[0]
    assert 20.0 <= ev["t"] <= 60.0
    # s and gamma_p continuous across the switch (steps no bigger than elsewhere)
    k = int(np.searchsorted(run.t, ev["t"]))
    ds = np.diff(run["s"])
    assert abs(ds[k - 1] - ds[k - 2]) < 1e-3 and abs(ds[k] - ds[k - 1]) < 1e-3
    assert abs(run["gamma_p"][k + 1] - run["gamma_p"][k - 1]) < 1e-4
    # before the switch the segmented run is the one-piece run
    one = simulate(build(ref), T[: k + 1], U={n: (v[: k + 1] if np.ndim(v) else v) for n, v in U.items()}, X0=X0)
    np.testing.assert_allclose(run["y_e"][: k + 1], np.asarray(one.outputs["y_e"]), atol=1e-9)
    # the ship follows the detour around the obstacle
    assert run.path.length > ref.length
    assert obs.clearance(run["x"], run["y"]).min() > 40.0
