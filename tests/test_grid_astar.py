"""Grid A* baseline: optimal against an independent Dijkstra, safe, clear errors."""

import math

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

from amsv_blocks.avoidance.grid_astar import grid_astar
from amsv_blocks.avoidance.obstacles import AvoidanceError, ObstacleSet

SETTINGS = settings(max_examples=15, deadline=None)
BOUNDS = (0.0, 400.0, -200.0, 200.0)
RES = 10.0


def _dijkstra_cost(field, start, goal, bounds, res, d_safe, w_obs=2.0, d_buffer=40.0):
    """The same grid graph, solved by scipy's Dijkstra (edge weight = step length + cost of the cell entered)."""
    x_min, x_max, y_min, y_max = bounds
    nx = int(math.ceil((x_max - x_min) / res)) + 1
    ny = int(math.ceil((y_max - y_min) / res)) + 1
    XX, YY = np.meshgrid(x_min + np.arange(nx) * res, y_min + np.arange(ny) * res)
    c = field.clearance(XX, YY)
    enter = np.where(c < d_safe, np.inf, w_obs * res * np.clip(1.0 - (c - d_safe) / d_buffer, 0.0, 1.0) ** 2)
    idx = np.arange(nx * ny).reshape(ny, nx)
    rows, cols, w = [], [], []
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di == dj == 0:
                continue
            a = idx[max(0, -di):ny - max(0, di), max(0, -dj):nx - max(0, dj)]
            b = idx[max(0, di):ny - max(0, -di) or None, max(0, dj):nx - max(0, -dj) or None]
            wt = res * math.hypot(di, dj) + enter.ravel()[b.ravel()]
            ok = np.isfinite(wt) & np.isfinite(enter.ravel()[a.ravel()])
            rows.append(a.ravel()[ok])
            cols.append(b.ravel()[ok])
            w.append(wt[ok])
    G = sp.csr_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(nx * ny, nx * ny))
    s = idx[int(round((start[1] - y_min) / res)), int(round((start[0] - x_min) / res))]
    g = idx[int(round((goal[1] - y_min) / res)), int(round((goal[0] - x_min) / res))]
    return float(dijkstra(G, indices=s)[g])


def test_open_water_cost_is_the_octile_distance():
    res = grid_astar(ObstacleSet(), (0.0, 0.0), (300.0, 100.0), BOUNDS, RES, 50.0)
    di, dj = 10, 30  # cells
    assert res.cost == pytest.approx(RES * (max(di, dj) + (math.sqrt(2) - 1) * min(di, dj)), rel=1e-12)
    assert (res.x[0], res.y[0]) == (0.0, 0.0) and (res.x[-1], res.y[-1]) == (300.0, 100.0)
    steps = np.hypot(np.diff(res.x), np.diff(res.y))
    assert np.all((np.abs(steps - RES) < 1e-9) | (np.abs(steps - RES * math.sqrt(2)) < 1e-9))


@SETTINGS
@given(seed=st.integers(0, 10_000), n=st.integers(1, 4))
def test_cost_equals_an_independent_dijkstra_and_keeps_d_safe(seed, n):
    rng = np.random.default_rng(seed)
    obs = ObstacleSet.circles(zip(rng.uniform(100, 300, n), rng.uniform(-120, 120, n), rng.uniform(10, 40, n)))
    start, goal = (0.0, 0.0), (400.0, 0.0)
    ref = _dijkstra_cost(obs, start, goal, BOUNDS, RES, 30.0)
    try:
        res = grid_astar(obs, start, goal, BOUNDS, RES, 30.0)
    except AvoidanceError as exc:
        assert exc.reason in {"channel_blocked", "start_blocked", "target_blocked"}
        assert exc.reason != "channel_blocked" or not np.isfinite(ref)
        return
    assert res.cost == pytest.approx(ref, rel=1e-12)
    assert obs.clearance(res.x, res.y).min() >= 30.0


def test_blocked_cells_are_named():
    obs = ObstacleSet.circles([(0.0, 0.0, 20.0)])
    with pytest.raises(AvoidanceError) as exc:
        grid_astar(obs, (0.0, 0.0), (400.0, 0.0), BOUNDS, RES, 30.0)
    assert exc.value.reason == "start_blocked"
    with pytest.raises(AvoidanceError) as exc:
        grid_astar(ObstacleSet.circles([(400.0, 0.0, 20.0)]), (0.0, 0.0), (400.0, 0.0), BOUNDS, RES, 30.0)
    assert exc.value.reason == "target_blocked"


@pytest.mark.parametrize(
    "kwargs,name",
    [({"resolution": 0.0}, "resolution"), ({"resolution": "10"}, "resolution"), ({"d_safe": -1.0}, "d_safe"),
     ({"w_obs": math.nan}, "w_obs"), ({"d_buffer": 0.0}, "d_buffer"), ({"bounds": (0, 1, 2)}, "bounds"),
     ({"bounds": (0.0, math.inf, 0.0, 1.0)}, r"bounds\[1\]"), ({"start": (0.0, "a")}, r"start\[1\]"),
     ({"goal": (1e6, 0.0)}, "outside the grid")],
)
def test_bad_arguments_are_named(kwargs, name):
    args = {"field": ObstacleSet(), "start": (0.0, 0.0), "goal": (400.0, 0.0), "bounds": BOUNDS,
            "resolution": RES, "d_safe": 30.0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        grid_astar(**args)
