"""Algorithm 1 (plan_path) and replanning (Section 3.2)."""

import math
import pathlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from amsv_blocks.planning import (
    PAPER_POSES,
    DEFAULT_K,
    ReferencePath,
    assign_headings,
    needs_replan,
    plan_path,
    rejoin_path,
    replan_from_pose,
)



@pytest.fixture(scope="module")
def paper_path():
    return plan_path(PAPER_POSES)


def assert_hits_targets(path, poses, tol_pos=1e-6, tol_th=1e-8):
    ts = path.targets_s
    assert len(ts) == len(poses)
    for s, pose in zip(ts, poses):
        x, y, th, ka = path.evaluate(s)
        assert math.hypot(x - pose[0], y - pose[1]) < tol_pos
        assert abs(math.remainder(th - pose[2], 2 * math.pi)) < tol_th
        k_target = pose[3] if len(pose) > 3 else 0.0
        assert abs(ka - k_target) < 1e-10


def assert_g2(path, ds=0.05):
    """No jumps: neighbouring samples differ by at most what the local slope allows."""
    s, x, y, th, ka = path.sample(ds)
    h = s[1] - s[0]
    assert np.all(np.isfinite(x)) and np.all(np.isfinite(th)) and np.all(np.isfinite(ka))
    step = np.hypot(np.diff(x), np.diff(y))
    assert np.all(step <= h * (1 + 1e-9) + 1e-6)  # junction gaps are within the solver tolerance
    # |d theta| <= h max|kappa|, |d kappa| <= h max|kappa'| (mean value theorem);
    # 1 % slack for maxima between samples. A jump at a joint breaks these.
    kmax = np.max(np.abs(ka))
    assert np.max(np.abs(np.diff(th))) <= 1.01 * kmax * h + 1e-12
    dk = path.dkappa(s)
    assert np.max(np.abs(np.diff(ka))) <= 1.01 * np.max(np.abs(dk)) * h + 1e-14


def test_paper_path_hits_every_pose(paper_path):
    assert_hits_targets(paper_path, PAPER_POSES)
    assert len(paper_path.legs) == 4
    kinds = [sg.kind for sg in paper_path.segments]
    assert kinds == ["spiral", "straight", "spiral"] * 4


def test_paper_path_is_g2(paper_path):
    assert_g2(paper_path)


def test_paper_path_independent_integration(paper_path):
    """Integrate theta' = kappa(s), x' = cos theta, y' = sin theta from the start pose only."""
    path = paper_path

    def rhs(s, z):
        return [math.cos(z[2]), math.sin(z[2]), path.evaluate(s)[3]]

    # One solve per segment (kappa' jumps at the joints), carrying the state across.
    z = [0.0, 0.0, 0.0]
    states = {0.0: z}
    breaks = [j.s for j in path.joints]
    for a, b in zip(breaks[:-1], breaks[1:]):
        sol = solve_ivp(rhs, (a, b), z, method="DOP853", rtol=1e-12, atol=1e-10)
        z = sol.y[:, -1]
        states[b] = z
    for s, pose in zip(path.targets_s, PAPER_POSES):
        x, y, th = states[s]
        assert math.hypot(x - pose[0], y - pose[1]) < 1e-6
        assert abs(th - path.evaluate(s)[2]) < 1e-8
        assert abs(math.remainder(th - pose[2], 2 * math.pi)) < 1e-8


def test_joints_follow_algorithm_1(paper_path):
    """Joint points lie on the chord at K |heading change| from the poses (steps 7, 9)."""
    joints = [j for j in paper_path.joints if j.kind == "joint"]
    assert len(joints) == 8
    for k in range(4):
        p0, p1 = PAPER_POSES[k], PAPER_POSES[k + 1]
        tk = math.atan2(p1[1] - p0[1], p1[0] - p0[0])
        j1, j2 = joints[2 * k], joints[2 * k + 1]
        d1 = DEFAULT_K * abs(math.remainder(p0[2] - tk, 2 * math.pi))
        d2 = DEFAULT_K * abs(math.remainder(p1[2] - tk, 2 * math.pi))
        assert math.hypot(j1.x - p0[0], j1.y - p0[1]) == pytest.approx(d1, abs=1e-6)
        assert math.hypot(j2.x - p1[0], j2.y - p1[1]) == pytest.approx(d2, abs=1e-6)
        for j in (j1, j2):
            assert abs(math.remainder(j.theta - tk, 2 * math.pi)) < 1e-12
            assert j.kappa == 0.0


def test_headings_unwrapped_around_a_circle():
    """Poses counter-clockwise on a circle: the heading grows past pi with no 2 pi jumps."""
    R = 2000.0
    ang = np.radians(np.arange(0, 420, 60))
    poses = np.column_stack([R * np.cos(ang), R * np.sin(ang), ang + math.pi / 2, np.zeros_like(ang)])
    path = plan_path(poses)
    s, x, y, th, ka = path.sample(1.0)
    assert th[-1] - th[0] == pytest.approx(2 * math.pi, abs=1e-8)  # one full turn, unwrapped
    assert np.max(np.abs(np.diff(th))) < 0.01
    assert_hits_targets(path, poses)


def test_zero_heading_change_legs_are_straight():
    poses = [[0, 0, 0], [100, 0, 0], [300, 0, 0]]
    path = plan_path(poses)
    assert [sg.kind for sg in path.segments] == ["straight", "straight"]
    assert path.length == pytest.approx(300.0, abs=1e-12)
    assert_hits_targets(path, np.array(poses, float))


def test_curvature_column_is_optional_and_curved_poses_are_met():
    P3 = PAPER_POSES[:, :3]
    np.testing.assert_allclose(plan_path(P3).length, plan_path(PAPER_POSES).length)
    poses = PAPER_POSES.copy()
    poses[2, 3] = 1.0 / 1500.0
    path = plan_path(poses)
    assert_hits_targets(path, poses)
    assert_g2(path, ds=0.2)


def test_higher_order_path_cost_not_above_cubic(paper_path):
    path4 = plan_path(PAPER_POSES, order=4)
    assert path4.cost() <= paper_path.cost() * (1 + 1e-12)
    assert_hits_targets(path4, PAPER_POSES)


def test_direct_method_one_spiral_per_leg(paper_path):
    direct = plan_path(PAPER_POSES, method="direct")
    assert [sg.kind for sg in direct.segments] == ["spiral"] * 4
    assert_hits_targets(direct, PAPER_POSES)
    assert_g2(direct)
    # No S-bends at chord joints: much less curvature than Algorithm 1.
    assert direct.cost() < 0.5 * paper_path.cost()
    assert direct.max_abs_kappa() < paper_path.max_abs_kappa()
    with pytest.raises(ValueError, match="method"):
        plan_path(PAPER_POSES, method="shortest")


def test_short_leg_shrinks_then_fails_naming_the_leg():
    # Leg 1 needs 2 * K * pi/2 ~ 2500 m of joints but is 1000 m long: shrink factor 0.4 is allowed.
    poses = [[0, 0, 0], [2000, 0, 0], [2000, 1000, 0], [4000, 1000, 0]]
    path = plan_path(poses)
    assert_hits_targets(path, np.array(poses, float))
    assert_g2(path, ds=0.2)
    with pytest.raises(ValueError, match=r"leg 1 \(pose 1 -> pose 2\).*too short"):
        plan_path(poses, min_shrink=0.5)


def test_assign_headings_bisects_chords():
    P = assign_headings([[0, 0], [100, 0], [100, 100]])
    np.testing.assert_allclose(P[:, 2], [0.0, math.pi / 4, math.pi / 2])
    assert P.shape == (3, 4)


@pytest.mark.parametrize(
    "poses,match",
    [
        ([[0, 0, 0, 0]], "at least two poses"),
        ([[0, 0, 0, 0], [1, math.nan, 0, 0]], r"poses\[1, 1\] is not finite"),
        ([[0, 0, 0, 0], [1, 1, math.inf, 0]], r"poses\[1, 2\] is not finite"),
        ([[0, 0, 0, 0], [0, 0, 1, 0]], "poses 0 and 1 have identical positions"),
        ([[0, 0, 0, 0], [5, 0, 0, 0], [5, 0, 1, 0]], "poses 1 and 2 have identical positions"),
        ([[0, 0, 0, 0, 0], [1, 1, 0, 0, 0]], "shape"),
        ([0, 0, 0, 0], "shape"),
        ([["a", 0, 0], [1, 1, 0]], "numeric"),
    ],
)
def test_bad_poses(poses, match):
    with pytest.raises(ValueError, match=match):
        plan_path(poses)


@pytest.mark.parametrize(
    "kwargs,match",
    [({"K": 0.0}, "'K'"), ({"K": math.nan}, "'K'"), ({"min_shrink": 0.0}, "min_shrink"),
     ({"straight_margin": 1.0}, "straight_margin"), ({"order": 2}, "order"),
     ({"order": 2, "method": "direct"}, "order")],
)
def test_bad_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        plan_path(PAPER_POSES, **kwargs)


@st.composite
def pose_sets(draw):
    n = draw(st.integers(2, 6))
    pts = [(0.0, 0.0)]
    for _ in range(n - 1):
        r = draw(st.floats(50.0, 3000.0))
        a = draw(st.floats(-math.pi, math.pi))
        pts.append((pts[-1][0] + r * math.cos(a), pts[-1][1] + r * math.sin(a)))
    heads = [draw(st.floats(-math.pi, math.pi)) for _ in range(n)]
    kap = [draw(st.sampled_from([0.0, 0.0, 1e-3, -2e-3])) for _ in range(n)]
    return np.array([[x, y, h, k] for (x, y), h, k in zip(pts, heads, kap)])


@settings(max_examples=40, deadline=None, derandomize=True)
@given(poses=pose_sets(), K=st.sampled_from([100.0, 400.0, DEFAULT_K]), method=st.sampled_from(["algorithm1", "direct"]))
def test_random_pose_sets_g2_or_clear_error(poses, K, method):
    try:
        path = plan_path(poses, K, method=method)
    except ValueError as exc:
        assert str(exc).startswith("leg "), str(exc)
        return
    assert isinstance(path, ReferencePath)
    assert_hits_targets(path, poses)
    assert_g2(path, ds=max(0.5, path.length / 20000))


# ---------------------------------------------------------------------------
# replanning
# ---------------------------------------------------------------------------


def test_needs_replan_truth_table():
    assert needs_replan(31.0, 0.0, 0.0, 30.0, 1.0)
    assert needs_replan(-31.0, 0.0, 0.0, 30.0, 1.0)
    assert not needs_replan(29.0, 0.3, 0.0, 30.0, 1.0)
    assert needs_replan(0.0, 1.2, 0.0, 30.0, 1.0)  # (10) fails
    assert not needs_replan(0.0, 2 * math.pi + 0.1, 0.0, 30.0, 1.0)  # wrapped difference
    for bad in ({"delta": math.pi / 2}, {"delta": 0.0}, {"y_e_max": -1.0}, {"y_e": math.nan}):
        args = {"y_e": 0.0, "psi": 0.0, "gamma_p": 0.0, "y_e_max": 30.0, "delta": 1.0} | bad
        with pytest.raises(ValueError, match=list(bad)[0]):
            needs_replan(**args)


def test_replan_from_pose_starts_at_the_vessel(paper_path):
    pose = [300.0, 120.0, 1.9]
    path = replan_from_pose(pose, PAPER_POSES[1:])
    x, y, th, ka = path.evaluate(0.0)
    assert (x, y, th, ka) == pytest.approx((300.0, 120.0, 1.9, 0.0), abs=1e-12)
    assert_hits_targets(path, np.vstack([[*pose, 0.0], PAPER_POSES[1:]]))
    assert_g2(path, ds=0.5)


@settings(max_examples=20, deadline=None, derandomize=True)
@given(u=st.floats(0.02, 0.9), offset=st.floats(-120.0, 120.0), dpsi=st.floats(-1.5, 1.5))
def test_replan_from_random_poses_near_the_path(paper_path, u, offset, dpsi):
    """A vessel off the path (the Section 3.2 situation): a G2 path from its pose, or a clear error."""
    s = u * paper_path.length
    x, y, th, _ = paper_path.evaluate(s)
    pose = [x - offset * math.sin(th), y + offset * math.cos(th), th + dpsi]
    remaining = PAPER_POSES[[k for k, st_ in enumerate(paper_path.targets_s) if st_ > s]]
    try:
        path = replan_from_pose(pose, remaining, skip_infeasible=True)
    except ValueError as exc:
        assert "leg 0" in str(exc), str(exc)
        return
    assert path.evaluate(0.0)[:3] == pytest.approx(tuple(pose), abs=1e-12)
    np.testing.assert_allclose(path.evaluate(path.length)[:2], PAPER_POSES[-1, :2], atol=1e-6)
    assert_g2(path, ds=0.5)


def test_replan_skips_an_unreachable_first_target():
    targets = [[10.0, 0.0, math.pi], [2000.0, 0.0, 0.0], [4000.0, 500.0, 0.0]]
    with pytest.raises(ValueError, match="leg 0"):
        replan_from_pose([0.0, 0.0, 0.0], targets)
    path = replan_from_pose([0.0, 0.0, 0.0], targets, skip_infeasible=True)
    assert len(path.targets_s) == 3
    assert path.evaluate(path.length)[:2] == pytest.approx((4000.0, 500.0), abs=1e-6)


def test_rejoin_path_is_g2_and_ends_like_the_original(paper_path):
    path = rejoin_path([600.0, 700.0, 0.4], paper_path, 2500.0)
    assert_g2(path, ds=0.5)
    np.testing.assert_allclose(path.evaluate(path.length), paper_path.evaluate(paper_path.length), atol=1e-6)
    # After the junction it is the original path.
    s_j = path.length - (paper_path.length - 2500.0)
    for u in (0.0, 100.0, 1500.0):
        np.testing.assert_allclose(path.evaluate(s_j + u), paper_path.evaluate(2500.0 + u), atol=1e-6)


def test_planning_figures_are_written(tmp_path, paper_path):
    """The one-command report calls this: files exist and the numbers are the path's."""
    from amsv_blocks.analysis.studies.planning_figures import make_planning_figures

    res = make_planning_figures(tmp_path, repeats=1)
    for key in ("figure_1a", "figure_4", "figure_methods", "json"):
        assert (tmp_path / pathlib.Path(res[key]).name).stat().st_size > 1000
    assert res["length_m"] == pytest.approx(paper_path.length)
    assert res["max_target_miss_m"] < 1e-6
    assert res["orders"]["4"]["cost_J_per_m"] <= res["cost_J_per_m"]
    assert res["direct"]["min_turn_radius_m"] > res["min_turn_radius_m"]
