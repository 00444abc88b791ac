"""Local replanner: clearance, rejoin, G2 splice, identical prefix; map planning and its errors."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.avoidance.maps import BUILTIN_MAPS, MapScenario, OccupancyMap, load_map
from amsv_blocks.avoidance.obstacles import AvoidanceError, ObstacleSet
from amsv_blocks.avoidance.replan import LocalReplanner, check_targets, path_clearance, plan_on_map
from amsv_blocks.planning import plan_path

SETTINGS = settings(max_examples=15, deadline=None, derandomize=True)


@pytest.fixture(scope="module")
def straight():
    return plan_path(np.array([[0.0, 0.0, 0.0, 0.0], [3000.0, 0.0, 0.0, 0.0]]))


@pytest.fixture(scope="module")
def curved():
    return plan_path(np.array([[0.0, 0.0, 0.0, 0.0], [1500.0, 600.0, math.radians(40), 0.0],
                               [3000.0, 900.0, 0.0, 0.0]]))


def _check_splice(old, res, field, d_safe):
    new = res.path
    # identical up to the splice point: same s, same pose
    s = np.linspace(0.0, res.s_start, 200)
    for a, b in zip(old.evaluate(s), new.evaluate(s)):
        np.testing.assert_allclose(a, b, atol=1e-7)
    # rejoins the old path: the tail is the old tail, shifted in s
    s_tail = np.linspace(res.s_end_old, old.length, 100)
    for a, b in zip(old.evaluate(s_tail), new.evaluate(s_tail - res.s_end_old + res.s_end_new)):
        np.testing.assert_allclose(a, b, atol=1e-6)
    # heading and curvature continuous through both splices (dense sampling)
    for s0 in (res.s_start, res.s_end_new):
        ss = np.array([s0 - 1e-6, s0 + 1e-6])
        _, _, th, ka = new.evaluate(ss)
        assert abs(th[1] - th[0]) < 1e-6 and abs(ka[1] - ka[0]) < 1e-7
    _, c = path_clearance(new, field, step=1.0)
    assert c.min() >= d_safe


def test_replan_around_one_obstacle(straight):
    obs = ObstacleSet.circles([(1000.0, 10.0, 60.0)])
    rp = LocalReplanner()
    res = rp.replan(straight, obs, 400.0, 3.0)
    assert res.s_start >= 400.0 and res.s_end_old > 1000.0 + 60.0 + rp.d_safe
    _check_splice(straight, res, obs, rp.d_safe)
    assert set(res.timings_ms) >= {"lattice", "astar", "qp", "refit", "replan", "splice"}
    # clear path ahead: nothing to do
    assert rp.replan(straight, ObstacleSet.circles([(1000.0, 900.0, 60.0)]), 400.0, 3.0) is None


@SETTINGS
@given(seed=st.integers(0, 10_000), n=st.integers(1, 5), which=st.sampled_from(["straight", "curved"]))
def test_random_fields_safe_detour_or_clear_error(seed, n, which, straight, curved):
    path = straight if which == "straight" else curved
    rng = np.random.default_rng(seed)
    s = rng.uniform(900, 1500, n)
    x, y, th, _ = path.evaluate(s)
    off = rng.uniform(-120, 120, n)
    obs = ObstacleSet.circles(zip(x - off * np.sin(th), y + off * np.cos(th), rng.uniform(10, 70, n)))
    rp = LocalReplanner()
    try:
        res = rp.replan(path, obs, 500.0, 3.0)
    except AvoidanceError as exc:
        assert exc.reason in {"channel_blocked", "target_blocked", "refit_failed"}
        return
    if res is not None:
        _check_splice(path, res, obs, rp.d_safe)


def test_obstacle_on_a_target_pose_is_named():
    poses = [[0, 0, 0, 0], [1500, 0, 0, 0], [3000, 0, 0, 0]]
    obs = ObstacleSet.circles([(1500.0, 20.0, 30.0)])
    with pytest.raises(AvoidanceError, match="target pose 1") as exc:
        check_targets(poses, obs, 50.0)
    assert exc.value.reason == "target_blocked"


def _pocket_map():
    img = np.ones((200, 300), dtype=bool)  # 3 km x 2 km at 10 m/px
    img[60:140, 40] = img[60:140, 80] = img[60, 40:81] = img[139, 40:81] = False
    return OccupancyMap(img, 10.0, (0.0, 0.0), name="pocket")


def test_map_that_encloses_the_start():
    poses = [np.array([600.0, 1000.0, 0.0, 0.0]), np.array([2500.0, 1000.0, 0.0, 0.0])]
    with pytest.raises(AvoidanceError, match="enclosed") as exc:
        plan_on_map(MapScenario("pocket", _pocket_map(), poses))
    assert exc.value.reason == "start_enclosed"


def test_blocked_channel_on_a_map():
    img = np.ones((200, 300), dtype=bool)
    img[:, 150:153] = False  # a wall across the whole map
    occ = OccupancyMap(img, 10.0)
    rp = LocalReplanner()
    path = plan_path(np.array([[200.0, 1000.0, 0.0, 0.0], [2800.0, 1000.0, 0.0, 0.0]]))
    with pytest.raises(AvoidanceError) as exc:
        rp.replan(path, occ, 500.0, 3.0)
    assert exc.value.reason == "channel_blocked"
    with pytest.raises(AvoidanceError, match="start_enclosed"):
        plan_on_map(MapScenario("wall", occ, [np.array([200.0, 1000.0, 0, 0]), np.array([2800.0, 1000.0, 0, 0])]))


@pytest.mark.parametrize("name", sorted(BUILTIN_MAPS))
def test_builtin_maps_plan_start_to_goal_without_touching_land(name):
    sc = load_map(name)
    path, results = plan_on_map(sc)
    d_safe = LocalReplanner().d_safe
    _, c = path_clearance(path, sc.map, step=1.0)
    assert c.min() >= d_safe
    assert len(results) >= 1  # the direct route did meet land
    # still passes through every target pose, in order
    for pose in sc.poses:
        s = path.project(pose[0], pose[1])
        x, y, th, _ = path.evaluate(s)
        assert math.hypot(x - pose[0], y - pose[1]) < 1e-3
        assert abs(math.remainder(th - pose[2], 2 * math.pi)) < 1e-6


def test_heading_spline_refit_agrees_with_the_spiral_chain(straight):
    from amsv_blocks.avoidance.replan import refit_direct, refit_g2

    obs = ObstacleSet.circles([(1000.0, 10.0, 60.0)])
    res = LocalReplanner().replan(straight, obs, 400.0, 3.0)
    sm = res.smooth
    a = straight.evaluate(res.s_start)
    b = straight.evaluate(res.s_end_old)
    k_a = int(np.argmin(np.hypot(sm.x - a[0], sm.y - a[1])))
    k_b = int(np.argmin(np.hypot(sm.x - b[0], sm.y - b[1])))
    px, py = sm.x[k_a:k_b + 1], sm.y[k_a:k_b + 1]
    d1 = refit_direct(px, py, a, b, 80.0)
    d2 = refit_g2(px, py, a, b, 8)
    for d in (d1, d2):
        np.testing.assert_allclose(d.evaluate(0.0), a, atol=1e-7)
        np.testing.assert_allclose(d.evaluate(d.length), b, atol=1e-6)
    # both stay close to the smoothed points, hence to each other
    for d in (d1, d2):
        dist = [math.hypot(*(np.array(d.evaluate(d.project(x, y))[:2]) - (x, y))) for x, y in zip(px, py)]
        assert max(dist) < 3.0


def test_online_replanning_in_the_closed_loop():
    """Obstacle revealed mid-run: one replan, no jump in s or gamma_p, segmented run = one run before it."""
    import dataclasses

    from amsv_blocks.avoidance.replan import run_online
    from amsv_blocks.simulate import simulate
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.run import input_signals, scenario_initial_state
    from amsv_blocks.systems.scenario import PAPER_SCENARIO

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


def test_polygons_convex_and_not(straight):
    from amsv_blocks.avoidance.obstacles import CircleObstacle, PolygonObstacle

    tri = PolygonObstacle([(900, -60), (1050, -40), (980, 70)])
    ell = PolygonObstacle([(1200, -80), (1300, -80), (1300, 40), (1260, 40), (1260, -40), (1200, -40)])
    obs = ObstacleSet([tri, ell, CircleObstacle(1450, 30, 30)])
    assert tri.convex and not ell.convex
    rp = LocalReplanner()
    res = rp.replan(straight, obs, 500.0, 3.0)
    assert res.smooth.max_violation < 1e-6
    _check_splice(straight, res, obs, rp.d_safe)
