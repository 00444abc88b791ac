"""The path-sampled lattice of Algorithm 2 (SamplePoints, ObstacleCostCaculate, GetEndPoint).

Vertices are not cells of a grid: they sit on *stations* along the global
reference path, ``s_i = s_start + i L``, each with lateral offsets
``d_j = j * lateral_step`` along the path's left normal::

    p_ij = r(s_i) + d_j [-sin theta(s_i), cos theta(s_i)]

The station spacing grows with the ship's speed, ``L = clip(U t_station,
L_min, L_max)``: a faster ship looks further between decisions. Each vertex
gets an obstacle cost from its clearance ``c`` against ``D_safe``::

    obstacle_cost = inf                                         if c < D_safe
                  = w_obs L max(0, 1 - (c - D_safe) / D_buffer)^2  otherwise

(zero once the vertex is ``D_buffer`` beyond the safe distance, so free water
does not bend the path), plus ``w_lat L |d_j| / lateral_max`` so that the
path leaves the reference as late and rejoins it as early as the turning
limit allows (the paper's "return to the initial planned path immediately
after avoiding obstacles"). Moves go from station ``i`` to ``i + 1`` only, with
the lateral change limited by the turning ability: the edge may not make
more than ``delta_max`` with the path, ``|d_k - d_j| <= L tan(delta_max)``
(the constraint (10) of the paper, ``|psi - gamma_p| <= delta < pi/2``).
An edge is kept only if its straight segment keeps ``D_safe``: checked with
the 1-Lipschitz bound ``min(c_a, c_b) - length / 2 >= D_safe`` and, where
that bound is not enough, with samples along the edge under the same bound.

The end vertex (GetEndPoint) is the point of the reference path
``rejoin_length`` beyond the last point of the window where the reference
itself comes closer than ``D_safe`` to an obstacle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from amsv_blocks.avoidance.obstacles import AvoidanceError
from amsv_blocks.checks import check_params, check_real
from amsv_blocks.utils import merge_params

__all__ = ["DEFAULT_PARAMS", "SCHEMA", "validate_params", "Lattice", "station_spacing", "find_conflicts", "end_station", "build_lattice"]

DEFAULT_PARAMS = {
    "D_safe": 50.0,  # m, safe distance from the ship's path to any obstacle
    "L_min": 20.0,  # m, shortest station spacing
    "L_max": 60.0,  # m, longest station spacing
    "t_station": 10.0,  # s, station spacing per unit speed (L = U t_station, clipped)
    "lateral_step": 10.0,  # m, spacing of the lateral offsets
    "lateral_max": 300.0,  # m, largest |offset| from the reference path
    "delta_max": math.radians(40.0),  # rad, largest angle of a lattice edge to the path
    "w_obs": 2.0,  # -, obstacle cost weight (per metre of station spacing)
    "D_buffer": 40.0,  # m, clearance beyond D_safe over which the obstacle cost fades to 0
    "w_lat": 0.5,  # -, cost of lateral offset: w_lat L |d| / lateral_max per vertex (leave the path late)
    "rejoin_length": 250.0,  # m, end vertex distance past the last conflict (at least)
    "t_rejoin": 40.0,  # s, ... or U t_rejoin if longer
    "edge_samples": 4,  # -, samples per edge for the clearance check
}


#: Type and range of each option: ("real", low, high, low_open, high_open) or ("int", low, high).
SCHEMA = {
    "D_safe": ("real", 0.0, None, True, False),
    "L_min": ("real", 0.0, None, True, False),
    "L_max": ("real", 0.0, None, True, False),
    "t_station": ("real", 0.0, None, True, False),
    "lateral_step": ("real", 0.0, None, True, False),
    "lateral_max": ("real", 0.0, None, True, False),
    "delta_max": ("real", 0.0, math.pi / 2, True, True),
    "w_obs": ("real", 0.0, None, False, False),
    "D_buffer": ("real", 0.0, None, True, False),
    "w_lat": ("real", 0.0, None, False, False),
    "rejoin_length": ("real", 0.0, None, True, False),
    "t_rejoin": ("real", 0.0, None, False, False),
    "edge_samples": ("int", 2, None),
}


def _params(params):
    p = check_params(merge_params(DEFAULT_PARAMS, params, "lattice"), SCHEMA, "lattice")
    if p["L_min"] > p["L_max"]:
        raise ValueError(f"lattice: option 'L_min' ({p['L_min']}) must not exceed option 'L_max' ({p['L_max']})")
    if p["lateral_step"] > p["lateral_max"]:
        raise ValueError(f"lattice: option 'lateral_step' ({p['lateral_step']}) must not exceed "
                         f"option 'lateral_max' ({p['lateral_max']})")
    return p


def validate_params(params=None) -> dict:
    """The lattice options merged with ``DEFAULT_PARAMS`` and checked.

    Parameters
    ----------
    params : dict, optional
        Overrides.

    Returns
    -------
    dict
        Every option, as float or int.

    Raises
    ------
    ValueError
        An unknown option (the known ones listed) or a bad value (the option named).
    """
    return _params(params)


def station_spacing(speed: float, params=None) -> float:
    """Station spacing ``L = clip(U t_station, L_min, L_max)`` (m) for speed ``U`` (m/s).

    Parameters
    ----------
    speed : float
        Ship speed (m/s), ``>= 0``.
    params : dict, optional
        Lattice options.

    Returns
    -------
    float
    """
    p = _params(params)
    u = check_real("speed", speed, low=0.0, label="station_spacing: argument")
    return float(min(max(u * p["t_station"], p["L_min"]), p["L_max"]))


@dataclass
class Lattice:
    """Vertices, clearances and feasible moves of one avoidance window.

    Attributes
    ----------
    s : ndarray, shape (n_st,)
        Station arc lengths on the reference path (m).
    offsets : ndarray, shape (n_off,)
        Lateral offsets (m), left positive; ``offsets[j0] == 0``.
    x, y : ndarray, shape (n_st, n_off)
        Vertex positions (m).
    clearance : ndarray, shape (n_st, n_off)
        Signed clearance of each vertex (m).
    cost : ndarray, shape (n_st, n_off)
        Obstacle cost (``inf`` = vertex not usable).
    max_step : int
        Largest lateral index change per station.
    edge_ok : ndarray of bool, shape (n_st - 1, n_off, 2 max_step + 1)
        ``edge_ok[i, j, m]``: the move ``(i, j) -> (i + 1, j + m - max_step)`` is safe.
    edge_len : ndarray, same shape
        Its Euclidean length (m).
    j0 : int
        Index of the zero offset.
    spacing : float
        Station spacing (m).
    d_safe : float
        The safe distance used (m).
    """

    s: np.ndarray
    offsets: np.ndarray
    x: np.ndarray
    y: np.ndarray
    clearance: np.ndarray
    cost: np.ndarray
    max_step: int
    edge_ok: np.ndarray
    edge_len: np.ndarray
    j0: int
    spacing: float
    d_safe: float

    @property
    def n_vertices(self) -> int:
        """Number of vertices (all of them, usable or not)."""
        return int(self.x.size)


def _sample_path(path, s):
    x, y, th, k = path.evaluate(np.asarray(s, float))
    return np.asarray(x, float), np.asarray(y, float), np.asarray(th, float), np.asarray(k, float)


def find_conflicts(path, field, s0: float, s1: float, d_safe: float, step: float) -> np.ndarray:
    """Arc lengths in ``[s0, s1]`` (sampled every ``step`` m) where the reference comes closer than ``d_safe``.

    Parameters
    ----------
    path : reference path
        Anything with ``length`` and a vectorised ``evaluate``.
    field : obstacle field
        With ``clearance(x, y)``.
    s0, s1 : float
        Range (m), ``s0 <= s1``.
    d_safe : float
        Safe distance (m), ``> 0``.
    step : float
        Sampling step (m), ``> 0``.

    Returns
    -------
    ndarray
        The sampled arc lengths in conflict (empty when the range is clear).

    Raises
    ------
    ValueError
        A bad range, distance or step (named).
    """
    arg = "find_conflicts: argument"
    s0 = check_real("s0", s0, label=arg)
    s1 = check_real("s1", s1, low=s0, label=arg)
    d_safe = check_real("d_safe", d_safe, low=0.0, low_open=True, label=arg)
    step = check_real("step", step, low=0.0, low_open=True, label=arg)
    n = max(2, int(math.ceil((s1 - s0) / step)) + 1)
    s = np.linspace(s0, s1, n)
    x, y, _, _ = _sample_path(path, s)
    return s[field.clearance(x, y) < d_safe]


def end_station(path, field, s_start: float, s_search_end: float, speed: float, params=None):
    """GetEndPoint: the arc length of the end vertex, or ``None`` when nothing is in the way.

    Parameters
    ----------
    path : reference path
        Anything with ``length`` and a vectorised ``evaluate``.
    field : obstacle field
        With ``clearance(x, y)``.
    s_start : float
        Start of the window (m).
    s_search_end : float
        How far along the path to look for conflicts (m).
    speed : float
        Ship speed (m/s); the rejoin distance is ``max(rejoin_length, U t_rejoin)``.

    params : dict, optional
        Lattice options (``DEFAULT_PARAMS``).

    Returns
    -------
    float or None
        End arc length, clipped to the path's length.

    Raises
    ------
    ValueError
        Bad arguments or options (named).
    """
    p = _params(params)
    check_real("speed", speed, low=0.0, label="end_station: argument")
    s_search_end = min(float(s_search_end), float(path.length))
    conflicts = find_conflicts(path, field, s_start, s_search_end, p["D_safe"], 0.5 * p["lateral_step"])
    if conflicts.size == 0:
        return None
    rejoin = max(p["rejoin_length"], speed * p["t_rejoin"])
    s_end = float(conflicts[-1]) + rejoin
    # keep walking while the rejoin point itself is in conflict (obstacles in a row)
    while s_end < path.length:
        more = find_conflicts(path, field, float(conflicts[-1]), min(s_end, path.length), p["D_safe"],
                              0.5 * p["lateral_step"])
        if more.size == 0 or more[-1] <= conflicts[-1]:
            break
        conflicts = more
        s_end = float(conflicts[-1]) + rejoin
    return float(min(s_end, path.length))


def build_lattice(path, field, s_start: float, s_end: float, speed: float, params=None) -> Lattice:
    """SamplePoints and ObstacleCostCaculate: the lattice of one window.

    Parameters
    ----------
    path : reference path
        Any object with ``length`` and vectorised ``evaluate(s) -> (x, y, theta, kappa)``.
    field : obstacle field
        ``ObstacleSet`` or
        ``OccupancyMap``.
    s_start, s_end : float
        Window on the path (m), ``0 <= s_start < s_end <= path.length``.
    speed : float
        Ship speed (m/s), sets the station spacing.
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    Lattice

    Raises
    ------
    AvoidanceError
        ``start_blocked`` / ``target_blocked`` when the start or end vertex
        (both on the reference path) is closer than ``D_safe`` to an obstacle.
    """
    p = _params(params)
    s_start = check_real("s_start", s_start, label="build_lattice: argument")
    s_end = check_real("s_end", s_end, label="build_lattice: argument")
    check_real("speed", speed, low=0.0, label="build_lattice: argument")
    if not (0.0 <= s_start < s_end <= path.length + 1e-9):
        raise ValueError(f"window [s_start, s_end] = [{s_start}, {s_end}] must satisfy 0 <= s_start < s_end <= {path.length}")
    L = station_spacing(speed, p)
    n_st = max(2, int(math.ceil((s_end - s_start) / L - 1e-9)) + 1)
    s = np.linspace(s_start, s_end, n_st)
    spacing = float(s[1] - s[0])
    n_half = int(math.floor(p["lateral_max"] / p["lateral_step"] + 1e-9))
    offsets = np.arange(-n_half, n_half + 1) * p["lateral_step"]
    j0 = n_half
    xr, yr, th, kap = _sample_path(path, s)
    nx, ny = -np.sin(th), np.cos(th)
    X = xr[:, None] + offsets[None, :] * nx[:, None]
    Y = yr[:, None] + offsets[None, :] * ny[:, None]
    clear = field.clearance(X, Y)
    d_safe = p["D_safe"]
    if clear[0, j0] < d_safe:
        ob = _describe(field, X[0, j0], Y[0, j0])
        raise AvoidanceError("start_blocked", f"the start of the window (s = {s_start:.1f} m) is {clear[0, j0]:.1f} m from {ob}, less than D_safe = {d_safe} m")
    if clear[-1, j0] < d_safe:
        ob = _describe(field, X[-1, j0], Y[-1, j0])
        raise AvoidanceError("target_blocked", f"the end of the window (s = {s_end:.1f} m) on the reference path is {clear[-1, j0]:.1f} m from {ob}, less than D_safe = {d_safe} m")
    fade = np.clip(1.0 - (clear - d_safe) / p["D_buffer"], 0.0, 1.0)
    cost = p["w_obs"] * spacing * fade**2 + p["w_lat"] * spacing * np.abs(offsets)[None, :] / p["lateral_max"]
    # vertices beyond the centre of curvature fold over: unusable
    folded = offsets[None, :] * kap[:, None] >= 0.9
    cost = np.where((clear < d_safe) | folded, np.inf, cost)
    # the first and last edges run along the reference path, so the detour
    # leaves and rejoins it tangentially
    ends = [0, 1, n_st - 2, n_st - 1] if n_st >= 5 else [0, n_st - 1]
    for i in ends:
        keep = cost[i, j0]
        cost[i, :] = np.inf
        cost[i, j0] = keep if i not in (0, n_st - 1) else 0.0
    max_step = max(1, int(math.floor(spacing * math.tan(p["delta_max"]) / p["lateral_step"] + 1e-9)))
    edge_ok, edge_len = _edges(X, Y, clear, cost, max_step, d_safe, field, int(p["edge_samples"]))
    return Lattice(s=s, offsets=offsets, x=X, y=Y, clearance=clear, cost=cost, max_step=max_step,
                   edge_ok=edge_ok, edge_len=edge_len, j0=j0, spacing=spacing, d_safe=d_safe)


def _describe(field, x, y) -> str:
    nearest = getattr(field, "nearest_obstacle", None)
    if nearest is None:
        return f"land on map {getattr(field, 'name', '?')!r}"
    ob, _ = nearest(x, y)
    return getattr(ob, "name", repr(ob))


def _edges(X, Y, clear, cost, max_step, d_safe, field, n_samples):
    """Feasibility and length of every move (i, j) -> (i + 1, j + m - max_step)."""
    n_st, n_off = X.shape
    n_m = 2 * max_step + 1
    ok = np.zeros((n_st - 1, n_off, n_m), dtype=bool)
    length = np.full((n_st - 1, n_off, n_m), np.inf)
    usable = np.isfinite(cost)
    for m in range(n_m):
        dj = m - max_step
        j_lo, j_hi = max(0, -dj), min(n_off, n_off - dj)
        if j_lo >= j_hi:
            continue
        ja = np.arange(j_lo, j_hi)
        jb = ja + dj
        xa, ya, xb, yb = X[:-1, ja], Y[:-1, ja], X[1:, jb], Y[1:, jb]
        ell = np.hypot(xb - xa, yb - ya)
        both = usable[:-1, ja] & usable[1:, jb]
        safe = both & (np.minimum(clear[:-1, ja], clear[1:, jb]) - 0.5 * ell >= d_safe)
        check = both & ~safe
        if check.any():
            ii, jj = np.nonzero(check)
            t = np.linspace(0.0, 1.0, n_samples)
            xs = xa[ii, jj][:, None] + t[None, :] * (xb[ii, jj] - xa[ii, jj])[:, None]
            ys = ya[ii, jj][:, None] + t[None, :] * (yb[ii, jj] - ya[ii, jj])[:, None]
            cs = field.clearance(xs, ys)
            h = ell[ii, jj] / (n_samples - 1)
            seg_ok = (np.minimum(cs[:, :-1], cs[:, 1:]) - 0.5 * h[:, None] >= d_safe).all(axis=1)
            safe[ii, jj] = seg_ok
        ok[:, ja, m] = safe
        length[:, ja, m] = ell
    return ok, length
