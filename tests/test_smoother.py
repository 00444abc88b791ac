"""QP smoother: constraints to tolerance, cost below the rough path's, closed form without obstacles."""

import numpy as np
import pytest
import scipy.sparse as sp

from amsv_blocks.avoidance.maps import OccupancyMap
from amsv_blocks.avoidance.obstacles import AvoidanceError, ObstacleSet
from amsv_blocks.avoidance.smoother import DEFAULT_PARAMS, PathSmoother, resample_polyline, smoothing_cost

D_SAFE = 50.0


def _zigzag():
    # a rough lattice-like path: 30 m stations, 10 m lateral steps around a circle at (500, 0)
    x = np.arange(0.0, 1001.0, 30.0)
    y = np.clip(110 - np.abs(x - 500) * 0.5, 0, None)
    y = np.round(y / 10) * 10
    y[:2] = 0
    y[-2:] = 0
    return x, y


def test_resample_keeps_ends_and_spacing():
    x, y = _zigzag()
    xs, ys = resample_polyline(x, y, 10.0)
    assert (xs[0], ys[0], xs[-1], ys[-1]) == (x[0], y[0], x[-1], y[-1])
    d = np.hypot(np.diff(xs), np.diff(ys))
    assert d.max() <= 10.0 + 1e-9


def test_qp_keeps_clearance_and_lowers_the_cost():
    obs = ObstacleSet.circles([(500, -20, 40), (300, -90, 20)])
    x, y = _zigzag()
    assert obs.clearance(*resample_polyline(x, y, 10.0)).min() >= D_SAFE + DEFAULT_PARAMS["qp_margin"]
    res = PathSmoother().smooth(x, y, obs, D_SAFE)
    assert res.max_violation <= 1e-6
    assert obs.clearance(res.x, res.y).min() >= D_SAFE + DEFAULT_PARAMS["qp_margin"] - 1e-5
    # the rough path is feasible, so the optimum is no worse; here much better
    assert res.cost <= res.rough_cost
    assert res.cost < 0.9 * res.rough_cost
    assert res.cost == pytest.approx(smoothing_cost(res.x, res.y, res.rx, res.ry))
    k = DEFAULT_PARAMS["qp_fixed_ends"]
    np.testing.assert_allclose(res.x[:k], res.rx[:k], atol=1e-9)
    np.testing.assert_allclose(res.y[-k:], res.ry[-k:], atol=1e-9)


def test_without_obstacles_the_qp_is_the_linear_solve():
    x, y = _zigzag()
    res = PathSmoother({"qp_box_max": 1e4}).smooth(x, y, ObstacleSet(), D_SAFE)
    rx, ry = res.rx, res.ry
    n = rx.size
    p = DEFAULT_PARAMS
    D2 = sp.diags([1.0, -2.0, 1.0], [0, 1, 2], shape=(n - 2, n)).toarray()
    D1 = sp.diags([-1.0, 1.0], [0, 1], shape=(n - 1, n)).toarray()
    H = p["w_smooth"] * D2.T @ D2 + p["w_dev"] * np.eye(n) + p["w_len"] * D1.T @ D1
    k = p["qp_fixed_ends"]
    free = np.arange(k, n - k)
    for r, got in ((rx, res.x), (ry, res.y)):
        # minimise (r + d)' Q (r + d) + w_dev d'd with the end offsets fixed at 0
        Q = H - p["w_dev"] * np.eye(n)
        d = np.zeros(n)
        d[free] = np.linalg.solve(H[np.ix_(free, free)], -(Q @ r)[free])
        np.testing.assert_allclose(got, r + d, atol=1e-4)


def test_warm_start_reuses_the_problem():
    obs = ObstacleSet.circles([(500, -20, 40)])
    x, y = _zigzag()
    sm = PathSmoother()
    first = sm.smooth(x, y, obs, D_SAFE)
    second = sm.smooth(x, y, obs, D_SAFE)
    assert len(sm._problems) == 1
    assert second.iterations <= first.iterations
    np.testing.assert_allclose(second.x, first.x, atol=1e-5)


def test_map_constraints_are_boxes_that_keep_clearance():
    img = np.ones((100, 120), dtype=bool)
    img[75:100, 45:60] = False  # land south of the path (image rows from the top)
    occ = OccupancyMap(img, 10.0, (-100.0, -300.0))
    x, y = _zigzag()
    res = PathSmoother().smooth(x, y, occ, D_SAFE)
    c_rough = occ.clearance(res.rx, res.ry)
    c = occ.clearance(res.x, res.y)
    ok = c_rough >= D_SAFE + DEFAULT_PARAMS["qp_margin"]
    # where the box is open the point keeps D' (Lipschitz); elsewhere it stays on the rough point
    assert (c[ok] >= D_SAFE + DEFAULT_PARAMS["qp_margin"] - 1e-5).all()
    np.testing.assert_allclose(res.x[~ok], res.rx[~ok], atol=1e-5)


def test_solver_failure_is_an_error_not_a_path():
    x, y = _zigzag()
    with pytest.raises(AvoidanceError, match="smoother_failed"):
        PathSmoother({"osqp_max_iter": 1}).smooth(x, y, ObstacleSet.circles([(500, -20, 40)]), D_SAFE)


@pytest.mark.parametrize("bad", [{"w_dev": 0.0}, {"qp_spacing": -1.0}, {"w_smooth": float("nan")}, {"nope": 1}])
def test_bad_weights(bad):
    with pytest.raises(ValueError):
        PathSmoother(bad)
