"""ReferencePath: evaluation, projection, editing."""

import math

import matplotlib
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from amsv_blocks.planning import (
    PAPER_POSES,
    ReferencePath,
    Segment,
    concatenate,
    evaluate_flat,
    plan_path,
    solve_spiral,
    straight_segment,
)

matplotlib.use("Agg")



@pytest.fixture(scope="module")
def path():
    return plan_path(PAPER_POSES)


def test_evaluate_matches_independent_integration(path):
    """Positions from the table + correction vs an ODE integration of kappa(s) per segment."""
    worst = 0.0
    s0 = 0.0
    for sg in path.segments:
        s_local = np.linspace(0.0, sg.length, 23)
        sol = solve_ivp(lambda s, z: [math.cos(z[2]), math.sin(z[2]), sg.kappa(s)], (0, sg.length),
                        [sg.x0, sg.y0, sg.theta0], method="DOP853", rtol=1e-12, atol=1e-10, t_eval=s_local)
        x, y, th, ka = path.evaluate(s0 + s_local)
        worst = max(worst, np.max(np.hypot(x - sol.y[0], y - sol.y[1])))
        np.testing.assert_allclose(th, sol.y[2], atol=1e-9)
        np.testing.assert_allclose(ka, sg.kappa(s_local), atol=1e-14)
        s0 += sg.length
    assert worst < 1e-7


def test_scalar_and_array_paths_agree(path):
    rng = np.random.default_rng(0)
    s = np.concatenate([rng.uniform(0, path.length, 500), [0.0, path.length], [j.s for j in path.joints]])
    xa, ya, ta, ka = path.evaluate(s)
    for k, sk in enumerate(s):
        out = path.evaluate(float(sk))
        assert all(type(v) is float for v in out)
        assert out == pytest.approx((xa[k], ya[k], ta[k], ka[k]), abs=1e-9)


def test_array_shape_preserved_and_ends_clamped(path):
    s = np.linspace(-10, path.length + 10, 12).reshape(3, 4)
    x, y, th, ka = path.evaluate(s)
    assert x.shape == (3, 4)
    assert path.evaluate(-5.0) == path.evaluate(0.0)
    assert path.evaluate(path.length + 5.0) == path.evaluate(path.length)


def test_dkappa_is_the_derivative(path):
    s = np.linspace(1.0, path.length - 1.0, 777)
    h = 1e-3
    fd = (path.evaluate(s + h)[3] - path.evaluate(s - h)[3]) / (2 * h)
    # Skip samples within h of a joint (kappa' jumps there).
    joints = np.array([j.s for j in path.joints])
    far = np.min(np.abs(s[:, None] - joints[None, :]), axis=1) > 2 * h
    np.testing.assert_allclose(path.dkappa(s)[far], fd[far], atol=1e-11)
    assert path.dkappa(float(s[5])) == pytest.approx(path.dkappa(s)[5], abs=1e-16)


def brute_force_nearest(path, x, y, ds=0.01):
    s = np.arange(0.0, path.length, ds)
    px, py, _, _ = path.evaluate(s)
    d = np.hypot(px - x, py - y)
    k = int(np.argmin(d))
    return s[k], d[k]


@pytest.mark.parametrize("q", [(300.0, 200.0), (950.0, 1560.0), (2500.0, 2460.0), (3100.0, 2500.0), (5100.0, -80.0)])
def test_project_matches_brute_force(path, q):
    s = path.project(*q)
    s_bf, d_bf = brute_force_nearest(path, *q)
    px, py, _, _ = path.evaluate(s)
    assert math.hypot(px - q[0], py - q[1]) <= d_bf + 1e-9
    assert abs(s - s_bf) < 0.05 or q == (5100.0, -80.0)  # the end point may tie
    # Local search from a nearby guess gives the same answer, cheaply.
    assert path.project(*q, s_guess=s + 15.0) == pytest.approx(s, abs=1e-6)


@settings(max_examples=30, deadline=None)
@given(u=st.floats(0.0, 1.0), offset=st.floats(-150.0, 150.0))
def test_project_random_points_near_the_path(path, u, offset):
    s_true = u * path.length
    x, y, th, _ = path.evaluate(s_true)
    qx, qy = x - offset * math.sin(th), y + offset * math.cos(th)
    s = path.project(qx, qy)
    px, py, _, _ = path.evaluate(s)
    assert math.hypot(px - qx, py - qy) <= abs(offset) + 1e-6


@settings(max_examples=40, deadline=None)
@given(qx=st.floats(-600.0, 5600.0), qy=st.floats(-600.0, 3100.0))
def test_project_is_global_for_any_point(path, qx, qy):
    """No point of a 0.5 m grid along the path is nearer than the projection."""
    s_grid = np.arange(0.0, path.length, 0.5)
    gx, gy, _, _ = path.evaluate(s_grid)
    d_grid = float(np.min(np.hypot(gx - qx, gy - qy)))
    px, py, _, _ = path.evaluate(path.project(qx, qy))
    assert math.hypot(px - qx, py - qy) <= d_grid + 1e-9


def test_project_rejects_nan(path):
    with pytest.raises(ValueError, match="finite"):
        path.project(math.nan, 0.0)


def test_truncated_is_the_same_curve(path):
    sub = path.truncated(1234.5, 4321.0)
    assert sub.length == pytest.approx(4321.0 - 1234.5, abs=1e-9)
    u = np.linspace(0, sub.length, 401)
    np.testing.assert_allclose(np.array(sub.evaluate(u)), np.array(path.evaluate(1234.5 + u)), atol=1e-7)
    assert sub.joints[0].s == 0.0 and sub.joints[-1].s == pytest.approx(sub.length)
    assert all(0 <= j.s <= sub.length for j in sub.joints)
    for bad in ((-1.0, 10.0), (10.0, 10.0), (0.0, path.length + 1.0), (math.nan, 1.0)):
        with pytest.raises(ValueError, match="truncated"):
            path.truncated(*bad)


@settings(max_examples=25, deadline=None)
@given(cuts=st.lists(st.floats(0.01, 0.99), min_size=1, max_size=4, unique=True))
def test_truncate_and_concatenate_restore_the_path(path, cuts):
    """Cutting the path anywhere and joining the pieces gives the same curve."""
    s_cut = [0.0] + sorted(c * path.length for c in cuts) + [path.length]
    if min(np.diff(s_cut)) < 1e-3:
        return
    pieces = [path.truncated(a, b) for a, b in zip(s_cut[:-1], s_cut[1:])]
    whole = concatenate(pieces)
    assert whole.length == pytest.approx(path.length, abs=1e-9)
    s = np.linspace(0.0, path.length, 501)
    np.testing.assert_allclose(np.array(whole.evaluate(s)), np.array(path.evaluate(s)), atol=1e-7)
    assert whole.targets_s == pytest.approx(path.targets_s, abs=1e-9)


def test_concatenate_round_trip_and_unwrap(path):
    a = path.truncated(0.0, 2000.0)
    b = path.truncated(2000.0, path.length)
    whole = concatenate([a, b])
    s = np.linspace(0, path.length, 999)
    np.testing.assert_allclose(np.array(whole.evaluate(s)), np.array(path.evaluate(s)), atol=1e-7)
    assert whole.targets_s == pytest.approx(path.targets_s)
    # A second part whose headings are one full turn off is unwrapped onto the first.
    b_turned = ReferencePath([Segment(sg.x0, sg.y0, sg.theta0 + 2 * math.pi, sg.a, sg.length, sg.kind)
                              for sg in b.segments])
    whole2 = concatenate([a, b_turned])
    np.testing.assert_allclose(whole2.evaluate(s)[2], path.evaluate(s)[2], atol=1e-9)


@pytest.mark.parametrize(
    "second,match",
    [
        (lambda: ReferencePath([straight_segment(101.0, 0.0, 0.0, 50.0)]), "junction 0.*position gap"),
        (lambda: ReferencePath([straight_segment(100.0, 0.0, 0.1, 50.0)]), "junction 0.*heading jump"),
        (lambda: ReferencePath([Segment(100.0, 0.0, 0.0, (0.01,), 50.0)]), "junction 0.*curvature jump"),
    ],
)
def test_concatenate_rejects_non_g2_junctions(second, match):
    first = ReferencePath([straight_segment(0.0, 0.0, 0.0, 100.0)])
    with pytest.raises(ValueError, match=match):
        concatenate([first, second()])


def test_from_segments_checks_continuity():
    seg = solve_spiral([0, 0, 0, 0], [200, 50, 0.5, 0.0])
    end = seg.end_state()
    line = straight_segment(end[0], end[1], end[2], 100.0)
    p = ReferencePath.from_segments([seg, line])
    assert p.length == pytest.approx(seg.length + 100.0)
    assert [j.kind for j in p.joints] == ["target", "joint", "target"]
    with pytest.raises(ValueError, match="segment junction 0 -> 1"):
        ReferencePath.from_segments([seg, straight_segment(end[0] + 1.0, end[1], end[2], 100.0)])
    with pytest.raises(ValueError, match="at least one segment"):
        ReferencePath.from_segments([straight_segment(0, 0, 0, 0.0)])


def test_tiny_fast_spiral_is_evaluated_accurately():
    """A 6 m spiral with a quickly varying curvature: the table refines itself."""
    p = plan_path([[0, 0, 0, 0], [50, 0, 0.0625, 0]], 100.0)
    sg = p.segments[-1]
    s0 = p.length - sg.length
    for u in np.linspace(0, sg.length, 37):
        x, y, _, _ = p.evaluate(s0 + u)
        ex, ey = sg.xy(u)
        assert math.hypot(x - ex, y - ey) < 1e-9


def test_plot_draws_path_and_targets(path):
    import matplotlib.pyplot as plt

    ax = path.plot()
    assert len(ax.lines) >= 2
    plt.close(ax.figure)
    assert "ReferencePath" in repr(path)


def test_flat_evaluator_matches(path):
    """The object-free evaluator (for compiled loops) equals evaluate()."""
    arrs = path.as_arrays()
    rng = np.random.default_rng(1)
    s_all = np.concatenate([rng.uniform(-5, path.length + 5, 300), [j.s for j in path.joints]])
    for s in s_all:
        assert evaluate_flat(float(s), *arrs) == pytest.approx(path.evaluate(float(s)), abs=1e-11)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, np.float64("nan"), "10", None])
def test_evaluate_refuses_non_finite_or_non_numeric_s(path, bad):
    with pytest.raises(ValueError, match="evaluate: s must be"):
        path.evaluate(bad)
    with pytest.raises(ValueError, match="dkappa: s must be"):
        path.dkappa(bad)


def test_evaluate_refuses_arrays_with_a_non_finite_value(path):
    s = np.linspace(0.0, path.length, 20)
    s[7] = math.nan
    with pytest.raises(ValueError, match="non-finite"):
        path.evaluate(s)
    with pytest.raises(ValueError, match="first bad value"):
        path.evaluate([1.0, math.inf])


@pytest.mark.parametrize(
    "kwargs,name",
    [({"x": math.inf}, "'x'"), ({"y": "0"}, "'y'"), ({"s_guess": math.nan}, "'s_guess'"),
     ({"s_guess": 10.0, "window": 0.0}, "'window'")],
)
def test_project_names_the_bad_argument(path, kwargs, name):
    args = {"x": 100.0, "y": 0.0, **kwargs}
    with pytest.raises(ValueError, match=name):
        path.project(**args)


def test_peak_curvature_and_sharpness_are_the_dense_maxima(path):
    """Exact per-segment extrema against a fine sampling (independent of the root finding)."""
    s = np.linspace(0.0, path.length, 400_001)
    _, _, _, ka = path.evaluate(s)
    dense_k = np.max(np.abs(ka))
    dense_dk = np.max(np.abs(path.dkappa(s)))
    assert dense_k <= path.peak_abs_kappa() <= dense_k * (1 + 1e-8)
    assert dense_dk <= path.max_abs_dkappa() <= dense_dk * (1 + 1e-8)
    assert path.max_abs_kappa() <= path.peak_abs_kappa()


def test_concatenated_plans_share_their_common_pose(path):
    a = plan_path(PAPER_POSES[:3])
    b = plan_path(PAPER_POSES[2:])
    whole = concatenate([a, b])
    assert whole.targets_s == pytest.approx(path.targets_s, abs=1e-6)
    np.testing.assert_allclose(np.array(whole.legs, dtype=float), np.array(path.legs, dtype=float), atol=1e-6)


@settings(max_examples=20, deadline=None)
@given(cuts=st.lists(st.floats(0.01, 0.99), min_size=1, max_size=4, unique=True))
def test_cuts_do_not_add_targets_or_legs(path, cuts):
    s_cut = [0.0] + sorted(c * path.length for c in cuts) + [path.length]
    if min(np.diff(s_cut)) < 1e-3:
        return
    whole = concatenate([path.truncated(a, b) for a, b in zip(s_cut[:-1], s_cut[1:])])
    assert len(whole.targets_s) == len(path.targets_s)
    np.testing.assert_allclose(np.array(whole.legs, dtype=float), np.array(path.legs, dtype=float), atol=1e-9)
    assert all(j.kind in ("target", "joint") for j in whole.joints)


def test_a_cut_at_a_leg_junction_adds_no_leg(path):
    """Regression: half the paper path's length is 1 ulp past the middle target's arc length;
    the cut there once left an empty leg [3823.3, 3823.3] and concatenate returned 5 legs."""
    half = 0.5 * path.length
    assert half != path.targets_s[2] and abs(half - path.targets_s[2]) < 1e-9
    parts = [path.truncated(0.0, half), path.truncated(half, path.length)]
    assert [len(p.legs) for p in parts] == [2, 2]
    whole = concatenate(parts)
    assert len(whole.legs) == 4 and len(whole.targets_s) == 5
    np.testing.assert_allclose(np.array(whole.legs, dtype=float), np.array(path.legs, dtype=float), atol=1e-9)
    for s in np.linspace(0.0, path.length, 41):  # the spliced path is the same curve
        np.testing.assert_allclose(whole.evaluate(s), path.evaluate(s), atol=1e-6)


def test_concatenate_checks_its_tolerances(path):
    with pytest.raises(ValueError, match="'tol_pos'"):
        concatenate([path], tol_pos=0.0)
    with pytest.raises(ValueError, match="'tol_kappa'"):
        concatenate([path], tol_kappa="1e-8")
