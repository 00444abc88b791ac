"""Lattice and A*: optimality against dynamic programming, clearance, turning limit, clear errors."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.avoidance.astar import lattice_astar
from amsv_blocks.avoidance.grid_astar import grid_astar
from amsv_blocks.avoidance.lattice import DEFAULT_PARAMS, build_lattice, end_station, station_spacing
from amsv_blocks.avoidance.obstacles import AvoidanceError, ObstacleSet
from reference_paths import Arc, Straight

SETTINGS = settings(max_examples=30, deadline=None)
D_SAFE = DEFAULT_PARAMS["D_safe"]


def _dp_cost(lat):
    """Independent optimum: forward dynamic programming over the station-layered DAG."""
    n_st, n_off = lat.x.shape
    g = np.full(n_off, np.inf)
    g[lat.j0] = 0.0
    for i in range(n_st - 1):
        nxt = np.full(n_off, np.inf)
        for j in range(n_off):
            if not np.isfinite(g[j]):
                continue
            for m in range(2 * lat.max_step + 1):
                k = j + m - lat.max_step
                if lat.edge_ok[i, j, m]:
                    nxt[k] = min(nxt[k], g[j] + lat.edge_len[i, j, m] + lat.cost[i + 1, k])
        g = nxt
    return g[lat.j0]


def _polyline_clearance(obs, x, y, step=1.0):
    xs, ys = [], []
    for a, b, c, d in zip(x[:-1], y[:-1], x[1:], y[1:]):
        n = max(2, int(math.hypot(c - a, d - b) / step) + 1)
        t = np.linspace(0, 1, n)
        xs.append(a + t * (c - a))
        ys.append(b + t * (d - b))
    return obs.clearance(np.concatenate(xs), np.concatenate(ys)).min()


def test_station_spacing_grows_with_speed_between_limits():
    sp = [station_spacing(u) for u in (0.0, 1.0, 3.0, 5.0, 20.0)]
    assert sp == sorted(sp)
    assert sp[0] == DEFAULT_PARAMS["L_min"] and sp[-1] == DEFAULT_PARAMS["L_max"]


def test_end_vertex_lies_beyond_the_obstacles():
    obs = ObstacleSet.circles([(600, 10, 40), (800, -20, 40)])
    s_end = end_station(Straight(), obs, 0.0, 2000.0, 3.0)
    assert s_end >= 800 + 40 + D_SAFE
    assert end_station(Straight(), ObstacleSet.circles([(600, 500, 40)]), 0.0, 2000.0, 3.0) is None


@pytest.mark.parametrize("path", [Straight(), Arc()], ids=["straight", "arc"])
def test_astar_is_optimal_safe_and_turn_limited(path):
    x, y, th, _ = path.evaluate(np.array([700.0, 900.0]))
    obs = ObstacleSet.circles([(x[0], y[0] + 5, 50), (x[1] - 30 * np.sin(th[1]), y[1] + 30 * np.cos(th[1]), 40)])
    lat = build_lattice(path, obs, 300.0, 1300.0, 3.0)
    res = lattice_astar(lat)
    assert res.cost == pytest.approx(_dp_cost(lat), rel=1e-12)
    assert res.expanded < lat.n_vertices
    assert _polyline_clearance(obs, res.x, res.y) >= D_SAFE - 1e-9
    assert res.offsets[0] == 0 and res.offsets[-1] == 0
    steps = np.abs(np.diff(res.offsets))
    assert steps.max() <= lat.spacing * math.tan(DEFAULT_PARAMS["delta_max"]) + 1e-9


def test_blocked_channel_is_a_clear_error():
    wall = ObstacleSet.circles([(800, y, 30) for y in np.arange(-400, 401, 40)])
    lat = build_lattice(Straight(), wall, 300.0, 1300.0, 3.0)
    with pytest.raises(AvoidanceError, match="channel_blocked") as exc:
        lattice_astar(lat)
    assert exc.value.reason == "channel_blocked"


def test_obstacle_on_the_end_or_start_vertex_is_named():
    obs = ObstacleSet.circles([(1300, 0, 20)])
    with pytest.raises(AvoidanceError) as exc:
        build_lattice(Straight(), obs, 300.0, 1300.0, 3.0)
    assert exc.value.reason == "target_blocked" and "circle(1300" in str(exc.value)
    with pytest.raises(AvoidanceError) as exc:
        build_lattice(Straight(), ObstacleSet.circles([(300, 0, 20)]), 300.0, 1300.0, 3.0)
    assert exc.value.reason == "start_blocked"


@pytest.mark.parametrize(
    "change", [{"L_min": -1.0}, {"L_min": 80.0}, {"delta_max": 2.0}, {"lateral_step": 0.0}, {"bogus": 1}]
)
def test_bad_lattice_parameters(change):
    with pytest.raises(ValueError):
        build_lattice(Straight(), ObstacleSet(), 0.0, 500.0, 3.0, change)


@SETTINGS
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(1, 8),
    curved=st.booleans(),
)
def test_random_fields_give_a_safe_path_or_the_clear_error(seed, n, curved):
    rng = np.random.default_rng(seed)
    path = Arc() if curved else Straight()
    s = rng.uniform(500, 1100, n)
    x, y, th, _ = path.evaluate(s)
    off = rng.uniform(-150, 150, n)
    obs = ObstacleSet.circles(
        zip(x - off * np.sin(th), y + off * np.cos(th), rng.uniform(10, 80, n))
    )
    try:
        lat = build_lattice(path, obs, 300.0, 1400.0, 3.0)
        res = lattice_astar(lat)
    except AvoidanceError as exc:
        assert exc.reason in {"channel_blocked", "start_blocked", "target_blocked"}
        return
    assert _polyline_clearance(obs, res.x, res.y) >= D_SAFE - 1e-9


def test_grid_astar_baseline_is_safe_and_expands_more():
    obs = ObstacleSet.circles([(700, 5, 50), (900, -60, 40)])
    lat = build_lattice(Straight(), obs, 300.0, 1300.0, 3.0)
    res = lattice_astar(lat)
    g = grid_astar(obs, (300.0, 0.0), (1300.0, 0.0), (300.0, 1300.0, -300.0, 300.0), 10.0, D_SAFE)
    assert obs.clearance(g.x, g.y).min() >= D_SAFE
    # the 8-connected grid path is no shorter than the straight line and ends where asked
    assert g.cost >= 1000.0 and (g.x[-1], g.y[-1]) == (1300.0, 0.0)
    assert g.expanded > res.expanded
    with pytest.raises(AvoidanceError, match="channel_blocked"):
        wall = ObstacleSet.circles([(800, y, 30) for y in np.arange(-400, 401, 40)])
        grid_astar(wall, (300.0, 0.0), (1300.0, 0.0), (300.0, 1300.0, -300.0, 300.0), 10.0, D_SAFE)
