"""Clearance of paths and of simulated tracks from obstacles, and the target check.

``path_clearance``
    A planned ``ReferencePath`` sampled along its
    arc length (what the replanner checks against ``D_safe``).
``track_clearance``
    A simulated track (the ship's ``x``, ``y`` over time): the smallest
    distance of its points *and of the straight segments between them* to
    the obstacles, and where it occurs. For circles and polygons of an
    ``ObstacleSet`` the segment
    distance is exact; for any other field (an occupancy map) each segment
    is sampled at a spacing ``step``, and the result is the smallest sampled
    clearance (a distance field is 1-Lipschitz, so the true minimum lies
    within ``step / 2`` below it).
``check_targets``
    Every pose at least ``D_safe`` from every obstacle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from amsv_blocks.avoidance.obstacles import AvoidanceError, CircleObstacle, ObstacleSet
from amsv_blocks.checks import check_real

__all__ = ["path_clearance", "track_clearance", "TrackClearance", "check_targets"]


def _field(field, who):
    if not callable(getattr(field, "clearance", None)):
        raise ValueError(f"{who}: the obstacle field must have a clearance(x, y) method "
                         f"(an ObstacleSet or an OccupancyMap), got {type(field).__name__}")
    return field


def path_clearance(path, field, s0: float = 0.0, s1: float | None = None, step: float = 2.0):
    """Clearance of a path sampled every ``step`` metres of arc length.

    Parameters
    ----------
    path : ReferencePath
        The path (anything with ``length`` and a vectorised ``evaluate``).
    field : ObstacleSet or OccupancyMap
        The obstacles.
    s0, s1 : float
        Arc-length range (m), ``0 <= s0 < s1 <= path.length``; ``s1`` defaults
        to the path's length.
    step : float
        Sampling step (m), ``> 0``.

    Returns
    -------
    s : ndarray
        Sample arc lengths (m), both ends included.
    clearance : ndarray
        Signed clearance at each sample (m), negative inside an obstacle.

    Raises
    ------
    ValueError
        A bad range or step, or a field without ``clearance``.
    """
    who = "path_clearance"
    _field(field, who)
    length = float(path.length)
    s0 = check_real("s0", s0, low=0.0, high=length, label=f"{who}: argument")
    s1 = length if s1 is None else check_real("s1", s1, low=0.0, high=length, label=f"{who}: argument")
    if not s1 > s0:
        raise ValueError(f"{who}: need s0 < s1, got s0={s0!r}, s1={s1!r}")
    step = check_real("step", step, low=0.0, low_open=True, label=f"{who}: argument")
    n = max(2, int(math.ceil((s1 - s0) / step)) + 1)
    s = np.linspace(s0, s1, n)
    x, y, _, _ = path.evaluate(s)
    return s, field.clearance(np.asarray(x), np.asarray(y))


@dataclass(frozen=True)
class TrackClearance:
    """The smallest clearance of a simulated track and where it occurs.

    Attributes
    ----------
    clearance : float
        Smallest signed distance (m) of the track (points and the segments
        between them) to any obstacle; negative when the track enters one.
    x, y : float
        The track point where it occurs (m): on segment ``index``, at
        fraction ``t`` from point ``index`` to point ``index + 1``.
    index : int
        Segment index (``0 .. n - 2``; ``0`` for a one-point track).
    t : float
        Fraction along that segment, in ``[0, 1]``.
    obstacle : str or None
        Name of the nearest obstacle (``None`` for a map or an empty set).
    point_clearance : ndarray
        Signed clearance of every track point (m).
    """

    clearance: float
    x: float
    y: float
    index: int
    t: float
    obstacle: str | None
    point_clearance: np.ndarray

    @property
    def points_min(self) -> float:
        """Smallest clearance of the track's points alone (m), ``>= clearance``."""
        return float(np.min(self.point_clearance))


def _segment_circle(ax, ay, bx, by, cx, cy, r):
    """Signed distance of segments ``a -> b`` to a circle, and the parameter of the nearest point."""
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    safe = np.where(L2 > 0.0, L2, 1.0)
    t = np.where(L2 > 0.0, np.clip(((cx - ax) * dx + (cy - ay) * dy) / safe, 0.0, 1.0), 0.0)
    return np.hypot(ax + t * dx - cx, ay + t * dy - cy) - r, t


def _segment_polygon(ob, ax, ay, bx, by):
    """Distance of segments to a polygon and the parameter of the nearest point.

    Exact outside. A segment that reaches into the polygon gets
    ``min(0, signed distance of its ends)``: zero where it crosses the
    boundary, the depth of an end that lies inside.
    """
    lines = shapely.linestrings(np.stack([np.c_[ax, ay], np.c_[bx, by]], axis=1))
    poly = ob.geometry
    d = shapely.distance(poly.boundary, lines)
    near = shapely.get_coordinates(shapely.shortest_line(lines, poly.boundary)).reshape(-1, 2, 2)[:, 0]
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    safe = np.where(L2 > 0.0, L2, 1.0)
    t = np.where(L2 > 0.0, np.clip(((near[:, 0] - ax) * dx + (near[:, 1] - ay) * dy) / safe, 0.0, 1.0), 0.0)
    enters = shapely.intersects(poly, lines)
    da, db = ob.signed_distance(ax, ay), ob.signed_distance(bx, by)
    deep = np.minimum(da, db)
    signed = np.where(enters, np.minimum(deep, 0.0), d)
    t = np.where(enters & (deep < 0.0), np.where(da <= db, 0.0, 1.0), t)
    return signed, t


def track_clearance(x, y, obstacles, *, step: float | None = None) -> TrackClearance:
    """Smallest clearance of a simulated track from the obstacles, with where it occurs.

    Checks the track as a polyline: every point and every straight segment
    between consecutive points, so a ship that cuts a corner of an obstacle
    between two samples is caught.

    Parameters
    ----------
    x, y : array_like
        Track positions (m), same length ``n >= 1``, finite (e.g. the
        ``x``, ``y`` outputs of a run).
    obstacles : ObstacleSet or OccupancyMap
        An ``ObstacleSet`` (exact
        segment distances) or any field with ``clearance(x, y)`` (segments
        sampled).
    step : float, optional
        Sampling step along each segment (m) for fields other than an
        ``ObstacleSet``; default the map's ``resolution`` / 2 (or 1 m).

    Returns
    -------
    TrackClearance
        ``+inf`` clearance for an empty obstacle set.

    Raises
    ------
    ValueError
        Track arrays of different lengths, empty or not finite; a bad
        ``step``; a field without ``clearance``.
    """
    who = "track_clearance"
    _field(obstacles, who)
    try:
        xa = np.asarray(x, dtype=float).ravel()
        ya = np.asarray(y, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"{who}: x and y must be numeric arrays") from None
    if xa.shape != ya.shape or xa.size == 0:
        raise ValueError(f"{who}: x and y must have the same length >= 1, got {xa.size} and {ya.size}")
    bad = np.flatnonzero(~(np.isfinite(xa) & np.isfinite(ya)))
    if bad.size:
        k = int(bad[0])
        raise ValueError(f"{who}: track point {k} is not finite ({xa[k]!r}, {ya[k]!r})")
    pc = np.asarray(obstacles.clearance(xa, ya), dtype=float)
    if xa.size == 1:
        return TrackClearance(float(pc[0]), float(xa[0]), float(ya[0]), 0, 0.0, _nearest_name(obstacles, xa[0], ya[0]),
                              pc)
    ax, ay, bx, by = xa[:-1], ya[:-1], xa[1:], ya[1:]
    if isinstance(obstacles, ObstacleSet):
        if len(obstacles) == 0:
            return TrackClearance(math.inf, float(xa[0]), float(ya[0]), 0, 0.0, None, pc)
        best = (math.inf, 0, 0.0, None)
        for ob in obstacles:
            if isinstance(ob, CircleObstacle):
                d, t = _segment_circle(ax, ay, bx, by, ob.x, ob.y, ob.radius)
            else:
                d, t = _segment_polygon(ob, ax, ay, bx, by)
            k = int(np.argmin(d))
            if d[k] < best[0]:
                best = (float(d[k]), k, float(t[k]), ob.name)
        c, k, t, name = best
    else:
        if step is None:
            step = 0.5 * float(getattr(obstacles, "resolution", 2.0))
        step = check_real("step", step, low=0.0, low_open=True, label=f"{who}: argument")
        seg = np.hypot(bx - ax, by - ay)
        m = max(2, int(math.ceil(float(seg.max()) / step)) + 1)
        u = np.linspace(0.0, 1.0, m)
        sx = ax[:, None] + u[None, :] * (bx - ax)[:, None]
        sy = ay[:, None] + u[None, :] * (by - ay)[:, None]
        cs = np.asarray(obstacles.clearance(sx, sy), dtype=float)
        k, j = np.unravel_index(int(np.argmin(cs)), cs.shape)
        c, k, t, name = float(cs[k, j]), int(k), float(u[j]), None
    px = float(ax[k] + t * (bx[k] - ax[k]))
    py = float(ay[k] + t * (by[k] - ay[k]))
    return TrackClearance(c, px, py, k, t, name, pc)


def _nearest_name(field, x, y):
    nearest = getattr(field, "nearest_obstacle", None)
    if nearest is None:
        return None
    ob, _ = nearest(float(x), float(y))
    return None if ob is None else ob.name


def check_targets(poses, field, d_safe: float) -> None:
    """Raise unless every pose lies at least ``d_safe`` from every obstacle.

    Parameters
    ----------
    poses : sequence of array_like
        Poses ``[x, y, ...]`` (m); row 0 is the start, the last the goal.
    field : ObstacleSet or OccupancyMap
        The obstacles.
    d_safe : float
        Safe distance (m), ``> 0``.

    Raises
    ------
    AvoidanceError
        ``start_blocked`` (pose 0) or ``target_blocked`` (any other pose),
        naming the pose and its clearance.
    ValueError
        A bad ``d_safe`` or a non-finite pose.
    """
    d_safe = check_real("d_safe", d_safe, low=0.0, low_open=True, label="check_targets: argument")
    _field(field, "check_targets")
    for k, pose in enumerate(poses):
        px = check_real(f"poses[{k}][0]", pose[0], label="check_targets: argument")
        py = check_real(f"poses[{k}][1]", pose[1], label="check_targets: argument")
        c = float(field.clearance(np.array([px]), np.array([py]))[0])
        if c < d_safe:
            which = "start" if k == 0 else ("goal" if k == len(poses) - 1 else f"target pose {k}")
            reason = "start_blocked" if k == 0 else "target_blocked"
            raise AvoidanceError(reason, f"{which} ({px:.1f}, {py:.1f}) is {c:.1f} m from an obstacle, "
                                 f"less than D_safe = {d_safe} m; move the pose or lower D_safe")
