"""Obstacles: signed distances against analytic geometry, the QP half-planes' safety."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.avoidance.obstacles import AvoidanceError, CircleObstacle, ObstacleSet, PolygonObstacle

SETTINGS = settings(max_examples=40, deadline=None)


def test_circle_signed_distance_is_analytic():
    c = CircleObstacle(10.0, -5.0, 3.0)
    x = np.array([10.0, 13.0, 20.0, 10.0])
    y = np.array([-5.0, -5.0, -5.0, 5.0])
    np.testing.assert_allclose(c.signed_distance(x, y), [-3.0, 0.0, 7.0, 7.0])


def test_square_polygon_distance_inside_and_outside():
    sq = PolygonObstacle([(0, 0), (10, 0), (10, 10), (0, 10)])
    assert sq.convex
    d = sq.signed_distance(np.array([5.0, 15.0, 13.0, 2.0]), np.array([5.0, 5.0, 14.0, 5.0]))
    np.testing.assert_allclose(d, [-5.0, 5.0, 5.0, -2.0])
    l_shape = PolygonObstacle([(0, 0), (10, 0), (10, 3), (3, 3), (3, 10), (0, 10)])
    assert not l_shape.convex


def test_set_clearance_is_min_over_obstacles_and_empty_is_inf():
    obs = ObstacleSet([CircleObstacle(0, 0, 1), PolygonObstacle([(5, -1), (7, -1), (7, 1), (5, 1)])])
    np.testing.assert_allclose(obs.clearance(np.array([3.0, 8.0]), np.array([0.0, 0.0])), [2.0, 1.0])
    assert np.isinf(ObstacleSet().clearance(np.zeros(3), np.zeros(3))).all()
    ob, d = obs.nearest_obstacle(7.5, 0.0)
    assert isinstance(ob, PolygonObstacle) and d == pytest.approx(0.5)


def test_within_reveals_by_sensor_range():
    obs = ObstacleSet.circles([(100, 0, 10), (500, 0, 10)])
    seen = obs.within(0.0, 0.0, 200.0)
    assert len(seen) == 1 and seen.obstacles[0] is obs.obstacles[0]
    assert len(seen.union(obs)) == 2


@pytest.mark.parametrize(
    "bad",
    [lambda: CircleObstacle(0, 0, -1), lambda: CircleObstacle(0, math.nan, 1), lambda: PolygonObstacle([(0, 0), (1, 1)]),
     lambda: PolygonObstacle([(0, 0), (1, 1), (0, 1), (1, 0)]), lambda: ObstacleSet(["rock"])],
)
def test_bad_obstacles_raise_value_error(bad):
    with pytest.raises(ValueError):
        bad()


def test_avoidance_error_is_a_value_error_with_reason():
    err = AvoidanceError("channel_blocked", "no way through")
    assert isinstance(err, ValueError) and err.reason == "channel_blocked" and "channel_blocked" in str(err)


@SETTINGS
@given(
    cx=st.floats(-50, 50), cy=st.floats(-50, 50), r=st.floats(1, 30),
    px=st.floats(-200, 200), py=st.floats(-200, 200), step=st.floats(0, 100), ang=st.floats(-math.pi, math.pi),
)
def test_halfplane_points_keep_the_distance(cx, cy, r, px, py, step, ang):
    """Any point of the half-plane n.p >= a + D lies at least D from the (convex) obstacle."""
    D = 20.0
    for ob in (CircleObstacle(cx, cy, r), PolygonObstacle([(cx - r, cy - r), (cx + r, cy - r), (cx, cy + r)])):
        obs = ObstacleSet([ob])
        if obs.clearance(np.array([px]), np.array([py]))[0] <= 0.0:
            continue
        normals, anchors, residual = obs.constraint_data(np.array([px]), np.array([py]), 1)
        n = normals[0, 0]
        assert np.isinf(residual[0])
        # a point on the boundary line moved along it, then pushed further out by `step`
        t = np.array([-n[1], n[0]])
        q = n * (anchors[0, 0] + D + step) + 300.0 * math.sin(ang) * t
        assert obs.clearance(np.array([q[0]]), np.array([q[1]]))[0] >= D - 1e-6


def test_constraint_data_nonconvex_goes_to_residual():
    l_shape = PolygonObstacle([(0, 0), (10, 0), (10, 3), (3, 3), (3, 10), (0, 10)])
    obs = ObstacleSet([l_shape, CircleObstacle(50, 0, 5)])
    normals, anchors, residual = obs.constraint_data(np.array([20.0]), np.array([20.0]), 2)
    # one half-plane (the circle), the L shape is in the residual
    assert np.isfinite(anchors[0, 0]) and np.isinf(anchors[0, 1])
    assert residual[0] == pytest.approx(l_shape.signed_distance(np.array([20.0]), np.array([20.0]))[0])
