"""Algorithm 1 (plan_path) and replanning (Section 3.2)."""

import math
import pathlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from amsv_blocks.checks import check_int, check_real
from amsv_blocks.planning import (
    PAPER_POSES,
    DEFAULT_K,
    ReferencePath,
    assign_headings,
    needs_replan,
    plan_path,
    rejoin_path,
    replan_from_pose,
    with_lead_in,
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
    # max|kappa'| over each interval, not at its ends: a steep spiral (no sharpness bound) can peak between
    dk = path.dkappa(np.linspace(s[0], s[-1], 16 * (len(s) - 1) + 1))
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


@settings(max_examples=40, deadline=None)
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
# curvature bound (kappa_max, sharpness_max)
# ---------------------------------------------------------------------------


def test_joint_spiral_curvature_scales_as_one_over_its_distance():
    """The growth rule's premise: a spiral between zero-curvature states is self-similar in d."""
    from amsv_blocks.planning import solve_spiral

    peaks = []
    for d in (300.0, 600.0, 1200.0):
        sg = solve_spiral([0, 0, 0.9, 0], [d * math.cos(0.2), d * math.sin(0.2), 0.2, 0])
        peaks.append((sg.peak_abs_kappa() * d, sg.peak_abs_dkappa() * d * d))
    np.testing.assert_allclose(peaks, [peaks[0]] * 3, rtol=1e-7)


def test_paper_poses_under_a_radius_bound(paper_path):
    assert 1 / paper_path.peak_abs_kappa() < 300.0  # the K-rule alone breaks it
    bounded = plan_path(PAPER_POSES, kappa_max=1 / 300.0)
    assert bounded.peak_abs_kappa() <= 1 / 300.0
    assert_hits_targets(bounded, PAPER_POSES)
    assert_g2(bounded, ds=0.5)
    assert bounded.length > paper_path.length
    # the default path is unchanged when the bound already holds
    loose = plan_path(PAPER_POSES, kappa_max=1 / 100.0)
    assert [sg.a for sg in loose.segments] == [sg.a for sg in paper_path.segments]
    with pytest.raises(ValueError, match=r"leg 0 \(pose 0 -> pose 1\).*kappa_max.*radius >= 400 m.*chord"):
        plan_path(PAPER_POSES, kappa_max=1 / 400.0)
    with pytest.raises(ValueError, match="leg 0.*direct spiral.*kappa_max"):
        plan_path(PAPER_POSES, method="direct", kappa_max=1 / 800.0)
    assert plan_path(PAPER_POSES, method="direct", kappa_max=1 / 700.0).peak_abs_kappa() <= 1 / 700.0


def test_sharpness_bound(paper_path):
    limit = 0.5 * paper_path.max_abs_dkappa()
    path = plan_path(PAPER_POSES, K=400.0, sharpness_max=limit)
    s = np.linspace(0.0, path.length, 200_001)
    assert np.max(np.abs(path.dkappa(s))) <= limit
    assert_hits_targets(path, PAPER_POSES)


def test_a_curved_pose_beyond_the_bound_is_named():
    poses = [[0, 0, 0, 0], [2000, 0, 0, 0.01], [4000, 0, 0, 0]]
    with pytest.raises(ValueError, match="pose 1 has curvature 0.01"):
        plan_path(poses, kappa_max=1 / 200.0)


@st.composite
def feasible_pose_sets(draw):
    """Legs of 1-3 km with heading changes up to 100 deg: feasible for moderate radii."""
    n = draw(st.integers(2, 5))
    pts, heads = [(0.0, 0.0)], []
    chord = draw(st.floats(-math.pi, math.pi))
    for _ in range(n - 1):
        r = draw(st.floats(1000.0, 3000.0))
        chord += draw(st.floats(-1.0, 1.0))
        pts.append((pts[-1][0] + r * math.cos(chord), pts[-1][1] + r * math.sin(chord)))
    P = np.array(pts)
    ch = np.arctan2(np.diff(P[:, 1]), np.diff(P[:, 0]))
    heads = np.r_[ch[0], ch[:-1] + 0.5 * np.angle(np.exp(1j * (ch[1:] - ch[:-1]))), ch[-1]]
    heads = heads + np.array([draw(st.floats(-0.4, 0.4)) for _ in range(n)])
    kap = [draw(st.sampled_from([0.0, 0.0, 5e-4, -1e-3])) for _ in range(n)]
    return np.c_[P, heads, kap]


@settings(max_examples=40, deadline=None)
@given(poses=feasible_pose_sets(), K=st.sampled_from([200.0, DEFAULT_K, 1500.0]),
       radius=st.floats(120.0, 500.0), sharp=st.one_of(st.none(), st.floats(2e-6, 1e-4)))
def test_planned_paths_respect_the_curvature_bound(poses, K, radius, sharp):
    try:
        path = plan_path(poses, K, kappa_max=1.0 / radius, sharpness_max=sharp)
    except ValueError as exc:
        assert str(exc).startswith("leg ") and ("kappa_max" in str(exc) or "sharpness_max" in str(exc)), str(exc)
        return
    assert path.max_abs_kappa() <= path.peak_abs_kappa() <= 1.0 / radius
    if sharp is not None:
        assert path.max_abs_dkappa() <= sharp
    assert_hits_targets(path, poses)
    assert_g2(path, ds=max(0.5, path.length / 20000))


@pytest.mark.parametrize(
    "kwargs,match",
    [({"kappa_max": 0.0}, "'kappa_max'"), ({"kappa_max": "0.01"}, "'kappa_max'"), ({"kappa_max": math.nan}, "'kappa_max'"),
     ({"sharpness_max": -1e-5}, "'sharpness_max'"), ({"K": "800"}, "'K'"), ({"method": "spline"}, "'method'"),
     ({"min_shrink": True}, "'min_shrink'")],
)
def test_bad_bound_and_option_types(kwargs, match):
    with pytest.raises(ValueError, match=match):
        plan_path(PAPER_POSES, **kwargs)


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


@settings(max_examples=20, deadline=None)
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


# ---------------------------------------------------------------------------
# the option checks shared by planning and avoidance
# ---------------------------------------------------------------------------
NOT_REAL = st.one_of(st.text(max_size=4), st.none(), st.booleans(), st.lists(st.floats(), max_size=2),
                     st.sampled_from([math.nan, math.inf, -math.inf]))


@settings(max_examples=60, deadline=None)
@given(lo=st.floats(-1e3, 1e3), width=st.floats(1e-3, 1e3), u=st.floats(0.0, 1.0),
       lo_open=st.booleans(), hi_open=st.booleans())
def test_check_real_accepts_exactly_the_interval(lo, width, u, lo_open, hi_open):
    hi = lo + width
    v = lo + u * width
    inside = (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if inside:
        assert check_real("opt", v, low=lo, high=hi, low_open=lo_open, high_open=hi_open) == v
    else:
        with pytest.raises(ValueError, match="'opt' must lie in"):
            check_real("opt", v, low=lo, high=hi, low_open=lo_open, high_open=hi_open)
    # just outside either end is refused, whatever the openness
    for out in (lo - 1e-3 * width - 1e-9, hi + 1e-3 * width + 1e-9):
        with pytest.raises(ValueError, match="'opt'"):
            check_real("opt", out, low=lo, high=hi, low_open=lo_open, high_open=hi_open)


@settings(max_examples=60, deadline=None)
@given(bad=NOT_REAL)
def test_check_real_refuses_what_is_not_a_finite_number(bad):
    with pytest.raises(ValueError, match="'opt' must be"):
        check_real("opt", bad)


@settings(max_examples=60, deadline=None)
@given(v=st.one_of(st.integers(-50, 50), st.integers(-50, 50).map(float), st.floats(-50, 50), NOT_REAL))
def test_check_int_accepts_integers_only(v):
    lo = 0
    ok = (not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
          and float(v).is_integer() and v >= lo)
    if ok:
        assert check_int("opt", v, low=lo) == int(v) and type(check_int("opt", v, low=lo)) is int
    else:
        with pytest.raises(ValueError, match="'opt' must be an integer"):
            check_int("opt", v, low=lo)


PLAN_OPTIONS = {
    "K": st.one_of(NOT_REAL, st.floats(-1e4, 0.0)),
    "min_shrink": st.one_of(NOT_REAL, st.floats(-1.0, 0.0), st.floats(1.0, 10.0, exclude_min=True)),
    "straight_margin": st.one_of(NOT_REAL, st.floats(-1.0, 0.0, exclude_max=True), st.floats(1.0, 10.0)),
    "kappa_max": st.one_of(NOT_REAL.filter(lambda v: v is not None), st.floats(-1.0, 0.0)),
    "sharpness_max": st.one_of(NOT_REAL.filter(lambda v: v is not None), st.floats(-1.0, 0.0)),
    "order": st.one_of(st.integers(-5, 2), st.just(3.5), st.just("3"), st.just(True)),
    "method": st.one_of(st.text(max_size=5), st.none()),
}


@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_every_plan_path_option_is_checked_by_name(data):
    key = data.draw(st.sampled_from(sorted(PLAN_OPTIONS)))
    value = data.draw(PLAN_OPTIONS[key])
    with pytest.raises(ValueError, match=key):
        plan_path(PAPER_POSES, **{key: value})


def test_replanning_keeps_the_curvature_bound(paper_path):
    bounded = plan_path(PAPER_POSES, kappa_max=1 / 300.0)
    s = 1900.0
    x, y, th, _ = bounded.evaluate(s)
    new = rejoin_path([x + 40.0, y - 30.0, th + 0.2], bounded, 3500.0, kappa_max=1 / 300.0)
    assert new.peak_abs_kappa() <= 1 / 300.0
    remaining = PAPER_POSES[[k for k, st_ in enumerate(bounded.targets_s) if st_ > s + 500.0]]
    rep = replan_from_pose([x + 40.0, y - 30.0, th + 0.2], remaining, kappa_max=1 / 300.0)
    assert rep.peak_abs_kappa() <= 1 / 300.0
    assert len(rep.targets_s) == len(remaining) + 1


def test_reference_path_options_are_checked():
    from amsv_blocks.planning import straight_segment

    seg = straight_segment(0.0, 0.0, 0.0, 100.0)
    for key in ("h_max", "dtheta_max", "tol_table"):
        with pytest.raises(ValueError, match=f"'{key}'"):
            ReferencePath([seg], **{key: 0.0})
    with pytest.raises(ValueError, match="'length'"):
        straight_segment(0.0, 0.0, 0.0, -1.0)


def test_lead_in_is_a_straight_first_leg():
    poses = with_lead_in(PAPER_POSES, 1500.0)
    assert poses.shape == (6, 4)
    path = plan_path(poses, kappa_max=1 / 300.0)
    lead = path.legs[0]
    assert lead.s_end == pytest.approx(1500.0, abs=1e-9)
    s = np.linspace(0.0, 1500.0, 301)
    x, y, th, ka = path.evaluate(s)
    np.testing.assert_allclose(x, s - 1500.0, atol=1e-9)
    np.testing.assert_allclose(np.c_[y, th, ka], 0.0, atol=1e-12)
    assert_hits_targets(path, poses)
    with pytest.raises(ValueError, match="'length'"):
        with_lead_in(PAPER_POSES, 0.0)
    with pytest.raises(ValueError, match="curvature"):
        with_lead_in([[0, 0, 0, 0.01], [1000, 0, 0, 0]], 100.0)
