"""The path-sampled lattice of Algorithm 2: vertex geometry, costs, edges, end vertex, options."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.avoidance.lattice import (
    DEFAULT_PARAMS,
    SCHEMA,
    build_lattice,
    end_station,
    find_conflicts,
    station_spacing,
    validate_params,
)
from amsv_blocks.avoidance.obstacles import ObstacleSet
from reference_paths import Arc, Straight

SETTINGS = settings(max_examples=30, deadline=None)
D_SAFE = DEFAULT_PARAMS["D_safe"]


def _segment_circle_distance(ax, ay, bx, by, cx, cy, r):
    """Exact distance from a segment to a circle (outside), by projecting the centre."""
    dx, dy = bx - ax, by - ay
    t = np.clip(((cx - ax) * dx + (cy - ay) * dy) / (dx * dx + dy * dy), 0.0, 1.0)
    return np.hypot(ax + t * dx - cx, ay + t * dy - cy) - r


@SETTINGS
@given(u=st.floats(0.0, 30.0))
def test_station_spacing_is_the_clipped_product(u):
    p = DEFAULT_PARAMS
    assert station_spacing(u) == pytest.approx(min(max(u * p["t_station"], p["L_min"]), p["L_max"]), rel=1e-15)


def test_vertices_on_an_arc_lie_on_concentric_circles():
    """A vertex offset d to the left of a left turn of radius R is R - d from the centre."""
    arc = Arc(900.0)
    lat = build_lattice(arc, ObstacleSet(), 100.0, 1500.0, 3.0)
    rho = np.hypot(lat.x - 0.0, lat.y - arc.R)
    np.testing.assert_allclose(rho, arc.R - lat.offsets[None, :] + 0 * rho, atol=1e-9)
    # stations evenly spaced in arc length, spacing from the speed
    np.testing.assert_allclose(np.diff(lat.s), lat.spacing)
    assert lat.spacing <= station_spacing(3.0) + 1e-9
    assert lat.offsets[lat.j0] == 0.0 and lat.offsets[-1] == DEFAULT_PARAMS["lateral_max"]


def test_obstacle_cost_is_the_documented_fade_plus_the_lateral_term():
    obs = ObstacleSet.circles([(1000.0, 150.0, 40.0)])
    lat = build_lattice(Straight(3000.0), obs, 400.0, 1600.0, 3.0)
    p = DEFAULT_PARAMS
    L = lat.spacing
    i = int(np.argmin(np.abs(lat.s - 1000.0)))
    for j in range(lat.offsets.size):
        c = math.hypot(lat.x[i, j] - 1000.0, lat.y[i, j] - 150.0) - 40.0
        if c < D_SAFE:
            assert lat.cost[i, j] == math.inf
            continue
        fade = max(0.0, 1.0 - (c - D_SAFE) / p["D_buffer"])
        expected = p["w_obs"] * L * fade**2 + p["w_lat"] * L * abs(lat.offsets[j]) / p["lateral_max"]
        assert lat.cost[i, j] == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_turn_limit_sets_the_largest_lateral_step():
    lat = build_lattice(Straight(3000.0), ObstacleSet(), 0.0, 900.0, 3.0)
    p = DEFAULT_PARAMS
    assert lat.max_step == math.floor(lat.spacing * math.tan(p["delta_max"]) / p["lateral_step"] + 1e-9)
    # every edge kept makes at most delta_max with the path
    i, j, m = np.nonzero(lat.edge_ok)
    dj = m - lat.max_step
    angle = np.arctan2(np.abs(dj) * p["lateral_step"], lat.spacing)
    assert angle.max() <= p["delta_max"] + 1e-12


@SETTINGS
@given(seed=st.integers(0, 10_000), n=st.integers(1, 6), curved=st.booleans())
def test_edges_are_safe_and_every_clearly_safe_edge_is_kept(seed, n, curved):
    """edge_ok against the exact segment-to-circle distance."""
    rng = np.random.default_rng(seed)
    path = Arc() if curved else Straight(3000.0)
    s = rng.uniform(500, 1100, n)
    x, y, th, _ = path.evaluate(s)
    off = rng.uniform(-200, 200, n)
    circles = list(zip(x - off * np.sin(th), y + off * np.cos(th), rng.uniform(10, 60, n)))
    obs = ObstacleSet.circles(circles)
    try:
        lat = build_lattice(path, obs, 300.0, 1300.0, 3.0)
    except ValueError:
        return  # the window's ends are blocked: named elsewhere
    n_st, n_off = lat.x.shape
    for m in range(2 * lat.max_step + 1):
        dj = m - lat.max_step
        ja = np.arange(max(0, -dj), min(n_off, n_off - dj))
        jb = ja + dj
        ax, ay, bx, by = lat.x[:-1, ja], lat.y[:-1, ja], lat.x[1:, jb], lat.y[1:, jb]
        exact = np.min([_segment_circle_distance(ax, ay, bx, by, cx, cy, r) for cx, cy, r in circles], axis=0)
        ok = lat.edge_ok[:, ja, m]
        assert np.all(exact[ok] >= D_SAFE - 1e-9)
        usable = np.isfinite(lat.cost[:-1, ja]) & np.isfinite(lat.cost[1:, jb])
        ell = np.hypot(bx - ax, by - ay)
        clearly = usable & (np.minimum(lat.clearance[:-1, ja], lat.clearance[1:, jb]) - 0.5 * ell >= D_SAFE)
        assert np.all(ok[clearly])


def test_end_vertex_is_the_last_conflict_plus_the_rejoin_distance():
    """A circle of radius 60 on the path: the reference is within D_safe for |x - 1000| <= 110."""
    obs = ObstacleSet.circles([(1000.0, 0.0, 60.0)])
    step = 0.5 * DEFAULT_PARAMS["lateral_step"]
    conf = find_conflicts(Straight(3000.0), obs, 0.0, 3000.0, D_SAFE, step)
    assert conf.min() == pytest.approx(890.0, abs=step) and conf.max() == pytest.approx(1110.0, abs=step)
    rejoin = max(DEFAULT_PARAMS["rejoin_length"], 3.0 * DEFAULT_PARAMS["t_rejoin"])
    s_end = end_station(Straight(3000.0), obs, 0.0, 3000.0, 3.0)
    assert s_end == pytest.approx(1110.0 + rejoin, abs=step)
    # two obstacles in a row: the rejoin point of the first lies in the second's conflict, so walk on
    obs2 = ObstacleSet.circles([(1000.0, 0.0, 60.0), (1300.0, 0.0, 60.0)])
    assert end_station(Straight(3000.0), obs2, 0.0, 3000.0, 3.0) == pytest.approx(1410.0 + rejoin, abs=step)


def _bad_values(rule):
    bad = [st.just("10"), st.just(None), st.just(True), st.just(math.nan), st.just(math.inf), st.just([1.0])]
    if rule[0] == "real":
        _, lo, hi, lo_open, _ = rule
        if lo is not None:
            bad.append(st.floats(-1e6, lo, exclude_max=not lo_open, allow_nan=False))
        if hi is not None:
            bad.append(st.floats(hi, 1e6, exclude_min=False, allow_nan=False))
    else:
        bad.append(st.just(2.5))
        bad.append(st.integers(-1000, rule[1] - 1))
    return st.one_of(*bad)


@SETTINGS
@given(data=st.data())
def test_every_option_is_type_and_range_checked_by_name(data):
    key = data.draw(st.sampled_from(sorted(SCHEMA)))
    value = data.draw(_bad_values(SCHEMA[key]))
    with pytest.raises(ValueError, match=f"'{key}'"):
        validate_params({key: value})
    with pytest.raises(ValueError, match=f"'{key}'"):
        build_lattice(Straight(3000.0), ObstacleSet(), 0.0, 500.0, 3.0, {key: value})


@SETTINGS
@given(d_safe=st.floats(1.0, 200.0), delta=st.floats(0.05, 1.5), samples=st.integers(2, 20))
def test_valid_options_are_kept_as_numbers(d_safe, delta, samples):
    p = validate_params({"D_safe": d_safe, "delta_max": delta, "edge_samples": samples})
    assert p["D_safe"] == d_safe and p["delta_max"] == delta and p["edge_samples"] == samples
    assert isinstance(p["edge_samples"], int) and isinstance(p["D_safe"], float)


def test_cross_checks_and_unknown_keys():
    with pytest.raises(ValueError, match="'L_min'.*'L_max'"):
        validate_params({"L_min": 80.0})
    with pytest.raises(ValueError, match="'lateral_step'.*'lateral_max'"):
        validate_params({"lateral_step": 400.0})
    with pytest.raises(ValueError, match="unknown parameter.*bogus"):
        validate_params({"bogus": 1})
    with pytest.raises(ValueError, match="'speed'"):
        build_lattice(Straight(3000.0), ObstacleSet(), 0.0, 500.0, "3")
    with pytest.raises(ValueError, match="'s_start'"):
        build_lattice(Straight(3000.0), ObstacleSet(), math.nan, 500.0, 3.0)
