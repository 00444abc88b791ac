"""Local replanner: clearance, rejoin, G2 splice, identical prefix; map planning and its errors."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.avoidance.lattice import DEFAULT_PARAMS as DEFAULT_PARAMS_LAT
from amsv_blocks.avoidance.maps import BUILTIN_MAPS, MapScenario, OccupancyMap, load_map
from amsv_blocks.avoidance.obstacles import AvoidanceError, ObstacleSet
from amsv_blocks.avoidance import LocalReplanner, check_targets, path_clearance, plan_on_map
from amsv_blocks.planning import plan_path

SETTINGS = settings(max_examples=15, deadline=None)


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
    from amsv_blocks.avoidance import refit_direct, refit_g2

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


# --- targets and legs through splices -------------------------------------------------------


def _assert_targets_are_the_poses(path, poses, tol_pos=1e-6, tol_theta=1e-8):
    """One target per pose, on it to the planner's tolerance; one leg per pair of poses."""
    assert len(path.targets_s) == len(poses)
    assert len(path.legs) == len(poses) - 1
    for k, (s, pose) in enumerate(zip(path.targets_s, poses)):
        x, y, th, _ = path.evaluate(s)
        assert math.hypot(x - pose[0], y - pose[1]) < tol_pos, f"target {k}"
        assert abs(math.remainder(th - pose[2], 2 * math.pi)) < tol_theta, f"target {k}"
    for k, lg in enumerate(path.legs):
        assert lg.index == k
        assert lg.s_start == pytest.approx(path.targets_s[k], abs=1e-9)
        assert lg.s_end == pytest.approx(path.targets_s[k + 1], abs=1e-9)


@pytest.mark.parametrize("name", sorted(BUILTIN_MAPS))
def test_plan_on_map_keeps_one_target_per_pose(name):
    sc = load_map(name)
    path, results = plan_on_map(sc)
    assert results
    _assert_targets_are_the_poses(path, sc.poses)


def test_plan_around_the_paper_path_keeps_its_five_targets_and_four_legs():
    from amsv_blocks.avoidance import plan_around
    from amsv_blocks.planning import PAPER_POSES

    path = plan_path(PAPER_POSES)
    mids = [0.5 * (a + b) for a, b in zip(path.targets_s[:-1], path.targets_s[1:])]
    x, y, _, _ = path.evaluate(np.array(mids))
    obs = ObstacleSet.circles([(xi + 15.0, yi, 40.0) for xi, yi in zip(x, y)])
    new, results = plan_around(path, obs, 3.0)
    assert len(results) == 4
    _assert_targets_are_the_poses(new, PAPER_POSES)
    _, c = path_clearance(new, obs, step=1.0)
    assert c.min() >= LocalReplanner().d_safe


def test_splice_junctions_are_joints_not_targets(straight):
    from amsv_blocks.avoidance import splice

    obs = ObstacleSet.circles([(1000.0, 10.0, 60.0)])
    res = LocalReplanner().replan(straight, obs, 400.0, 3.0)
    new = splice(straight, res.detour, res.s_start, res.s_end_old)
    assert new.targets_s == pytest.approx((0.0, new.length))
    assert len(new.legs) == 1 and new.legs[0].s_end == pytest.approx(new.length)
    kinds = {round(j.s, 6): j.kind for j in new.joints}
    assert kinds[round(res.s_start, 6)] == "joint" and kinds[round(res.s_end_new, 6)] == "joint"
    with pytest.raises(ValueError, match="s_start < s_end"):
        splice(straight, res.detour, 500.0, 400.0)


# --- channel_blocked says which window and what to change -----------------------------------


def test_channel_blocked_names_the_window_and_what_to_change():
    img = np.ones((200, 300), dtype=bool)
    img[:, 150:153] = False
    occ = OccupancyMap(img, 10.0)
    path = plan_path(np.array([[200.0, 1000.0, 0.0, 0.0], [2800.0, 1000.0, 0.0, 0.0]]))
    with pytest.raises(AvoidanceError) as exc:
        LocalReplanner().replan(path, occ, 500.0, 3.0)
    msg = str(exc.value)
    assert exc.value.reason == "channel_blocked"
    assert "window [500.0," in msg and "lateral_max = 300 m" in msg and "D_safe" in msg


def test_a_window_may_not_pass_the_next_waypoint():
    """An obstacle just before a target: the detour cannot rejoin before it, and the message says so."""
    from amsv_blocks.avoidance import plan_around

    path = plan_path(np.array([[0.0, 0.0, 0.0, 0.0], [1500.0, 0.0, 0.0, 0.0], [3000.0, 0.0, 0.0, 0.0]]))
    obs = ObstacleSet.circles([(1300.0, 0.0, 100.0)])
    with pytest.raises(AvoidanceError) as exc:
        plan_around(path, obs, 3.0)
    msg = str(exc.value)
    assert exc.value.reason == "channel_blocked"
    assert "avoidance window 0" in msg and "leg 0" in msg
    assert "may not pass" in msg and "waypoint" in msg and "s_limit = 1500.0 m" in msg
    # the same obstacle with the target moved on is avoided
    far = plan_path(np.array([[0.0, 0.0, 0.0, 0.0], [2000.0, 0.0, 0.0, 0.0], [3000.0, 0.0, 0.0, 0.0]]))
    new, _ = plan_around(far, obs, 3.0)
    assert len(new.targets_s) == 3


# --- option checks --------------------------------------------------------------------------


def test_string_option_is_refused_where_it_is_given():
    with pytest.raises(ValueError, match="'D_safe' must be a real number, got '10'"):
        LocalReplanner({"D_safe": "10"})


def _bad_value(rule):
    bad = [st.just("10"), st.just(None), st.just(False), st.just(math.nan), st.just(-math.inf), st.just((1,))]
    if rule[0] == "real":
        _, lo, hi, lo_open, _ = rule
        if lo is not None:
            bad.append(st.floats(-1e6, lo, exclude_max=not lo_open, allow_nan=False))
        if hi is not None:
            bad.append(st.floats(hi, 1e6, allow_nan=False))
    else:
        bad += [st.just(1.5), st.integers(-100, rule[1] - 1)]
    return st.one_of(*bad)


def _all_schemas():
    from amsv_blocks.avoidance import lattice, replan, smoother

    return {**lattice.SCHEMA, **smoother.SCHEMA, **replan.SCHEMA}


@SETTINGS
@given(data=st.data())
def test_every_replanner_option_is_checked_by_name(data):
    schema = _all_schemas()
    key = data.draw(st.sampled_from(sorted(schema)))
    value = data.draw(_bad_value(schema[key]))
    with pytest.raises(ValueError, match=f"'{key}'"):
        LocalReplanner({key: value})


@SETTINGS
@given(data=st.data())
def test_valid_replanner_options_are_stored_as_numbers(data):
    schema = _all_schemas()
    key = data.draw(st.sampled_from(sorted(schema)))
    rule = schema[key]
    if rule[0] == "int":
        value = data.draw(st.integers(max(rule[1], 2 if key == "edge_samples" else rule[1]), 50))
    else:
        _, lo, hi, lo_open, hi_open = rule
        lo_v = 0.0 if lo is None else lo
        hi_v = 1e4 if hi is None else hi
        value = data.draw(st.floats(lo_v, hi_v, exclude_min=lo_open, exclude_max=hi_open))
    if key == "lateral_step":
        value = min(value, DEFAULT_PARAMS_LAT["lateral_max"])
    if key == "lateral_max":
        value = max(value, DEFAULT_PARAMS_LAT["lateral_step"])
    if key == "L_min":
        value = min(value, DEFAULT_PARAMS_LAT["L_max"])
    if key == "L_max":
        value = max(value, DEFAULT_PARAMS_LAT["L_min"])
    rp = LocalReplanner({key: value})
    assert rp.params[key] == value and type(rp.params[key]) is (int if rule[0] == "int" else float)


@pytest.mark.parametrize(
    "call,name",
    [
        (lambda p, o: LocalReplanner().replan(p, o, math.nan, 3.0), "'s_start'"),
        (lambda p, o: LocalReplanner().replan(p, o, 100.0, -1.0), "'speed'"),
        (lambda p, o: LocalReplanner().replan(p, o, 100.0, 3.0, s_limit=50.0), "'s_limit'"),
        (lambda p, o: LocalReplanner().replan("path", o, 100.0, 3.0), "ReferencePath"),
        (lambda p, o: LocalReplanner().replan(p, [1, 2], 100.0, 3.0), "clearance"),
        (lambda p, o: path_clearance(p, o, step=0.0), "'step'"),
        (lambda p, o: check_targets([[0.0, math.nan]], o, 50.0), r"poses\[0\]\[1\]"),
        (lambda p, o: check_targets([[0.0, 0.0]], o, "50"), "'d_safe'"),
    ],
)
def test_bad_arguments_are_named(straight, call, name):
    with pytest.raises(ValueError, match=name):
        call(straight, ObstacleSet.circles([(1000.0, 10.0, 60.0)]))


# --- track clearance ------------------------------------------------------------------------


def test_track_clearance_of_a_straight_track_past_a_circle():
    """Hand-computed: track y = 0 sampled every 100 m, circle at (550, 80) of radius 30.

    Points: the nearest are x = 500 and 600, sqrt(50^2 + 80^2) - 30 = 64.34 m.
    Segments: the segment 500 -> 600 passes under the centre, 80 - 30 = 50 m at x = 550.
    """
    from amsv_blocks.avoidance import track_clearance

    x = np.arange(0.0, 1001.0, 100.0)
    y = np.zeros_like(x)
    obs = ObstacleSet.circles([(550.0, 80.0, 30.0)])
    tc = track_clearance(x, y, obs)
    assert tc.clearance == pytest.approx(50.0, abs=1e-12)
    assert (tc.x, tc.y) == pytest.approx((550.0, 0.0), abs=1e-12)
    assert tc.index == 5 and tc.t == pytest.approx(0.5)
    assert tc.obstacle == obs.obstacles[0].name
    assert tc.points_min == pytest.approx(math.hypot(50.0, 80.0) - 30.0, abs=1e-12)
    # a track through the circle: negative, at the point nearest the centre
    tc2 = track_clearance(x, y + 70.0, obs)
    assert tc2.clearance == pytest.approx(-20.0, abs=1e-12) and tc2.x == pytest.approx(550.0)


def test_track_clearance_of_a_polygon_and_a_map():
    from amsv_blocks.avoidance import PolygonObstacle, track_clearance

    x = np.array([0.0, 1000.0])
    y = np.array([0.0, 0.0])
    sq = PolygonObstacle([(400, 30), (600, 30), (600, 200), (400, 200)], name="square")
    tc = track_clearance(x, y, ObstacleSet([sq]))
    assert tc.clearance == pytest.approx(30.0, abs=1e-9) and 400.0 <= tc.x <= 600.0 and tc.obstacle == "square"
    assert tc.points_min > 300.0  # the two points alone miss it
    inside = track_clearance(np.array([0.0, 500.0]), np.array([100.0, 100.0]), ObstacleSet([sq]))
    assert inside.clearance == pytest.approx(-70.0, abs=1e-9) and inside.t == 1.0
    # an occupancy map: sampled along the segments, within half a step of the analytic distance
    img = np.ones((100, 200), dtype=bool)  # 2 km x 1 km at 10 m/px
    img[40:60, 90:110] = False  # land block x in [900, 1100], y in [400, 600]
    occ = OccupancyMap(img, 10.0)
    tcm = track_clearance(np.array([300.0, 1700.0]), np.array([300.0, 300.0]), occ)
    assert tcm.clearance == pytest.approx(100.0, abs=10.0) and 900.0 - 10 <= tcm.x <= 1100.0 + 10
    assert tcm.obstacle is None


def test_track_clearance_rejects_bad_tracks():
    from amsv_blocks.avoidance import track_clearance

    obs = ObstacleSet.circles([(550.0, 80.0, 30.0)])
    with pytest.raises(ValueError, match="track point 1"):
        track_clearance([0.0, math.nan], [0.0, 0.0], obs)
    with pytest.raises(ValueError, match="same length"):
        track_clearance([0.0, 1.0], [0.0], obs)
    with pytest.raises(ValueError, match="clearance"):
        track_clearance([0.0], [0.0], "not a field")
    assert track_clearance([0.0, 10.0], [0.0, 0.0], ObstacleSet()).clearance == math.inf
