"""Obstacles (circles and polygons) and the clearance queries the planners use.

Every obstacle field in ``amsv_blocks.avoidance`` (an ``ObstacleSet``
here, an ``OccupancyMap`` from an image)
offers the same two vectorised queries:

``clearance(x, y)``
    Signed distance (m) from each point to the nearest non-navigable point:
    positive in free water, negative inside an obstacle.
``constraint_data(x, y, k)``
    What the QP smoother (``smoother``) needs to
    keep a point away from the obstacles: up to ``k`` half-planes
    ``n . p >= a + D_safe`` per point (one per nearby *convex* obstacle,
    ``n`` the unit normal from the obstacle's nearest point towards the
    point, ``a = n . c`` with ``c`` that nearest point; the convex obstacle
    lies entirely in ``n . p <= a``, so the half-plane is safe), and the
    residual clearance to every obstacle not covered by a half-plane (a box
    of half-width ``(residual - D_safe) / sqrt(2)`` around the point is safe
    because a distance function is 1-Lipschitz).

Geometry goes through shapely 2 (vectorised ``distance``, ``contains_xy``,
``shortest_line``); circles are done in numpy, which is exact and faster.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
import shapely

from amsv_blocks.checks import check_int, check_real

__all__ = ["AvoidanceError", "CircleObstacle", "PolygonObstacle", "ObstacleSet"]


class AvoidanceError(ValueError):
    """No safe path could be planned; ``reason`` says why.

    Reasons: ``"start_blocked"`` (the start lies within ``D_safe`` of an
    obstacle), ``"target_blocked"`` (an obstacle sits on a target pose or the
    goal), ``"start_enclosed"`` (the start's water region does not reach the
    goal), ``"channel_blocked"`` (no obstacle-free path inside the lattice),
    ``"smoother_failed"`` (OSQP did not solve the QP), ``"refit_failed"``
    (the G2 refit came closer than ``D_safe``).

    Parameters
    ----------
    reason : str
        One of the reasons above.
    message : str
        What happened and what to change.
    """

    def __init__(self, reason: str, message: str):
        super().__init__(f"{reason}: {message}")
        self.reason = reason


class CircleObstacle:
    """A circular obstacle.

    Parameters
    ----------
    x, y : float
        Centre (m).
    radius : float
        Radius (m), > 0.
    name : str, optional
        Used in error messages.
    """

    convex = True

    def __init__(self, x: float, y: float, radius: float, name: str | None = None):
        arg = "CircleObstacle: argument"
        self.x = check_real("x", x, label=arg)
        self.y = check_real("y", y, label=arg)
        self.radius = check_real("radius", radius, low=0.0, low_open=True, label=arg)
        self.name = name or f"circle({self.x:g}, {self.y:g}, r={self.radius:g})"

    @property
    def geometry(self):
        """The shapely polygon (64-gon) of the circle, for plotting and unions."""
        return shapely.Point(self.x, self.y).buffer(self.radius, quad_segs=16)

    def signed_distance(self, x, y) -> np.ndarray:
        """Signed distance (m) of points to the circle (negative inside).

        Parameters
        ----------
        x, y : float or array_like
            Points (m).

        Returns
        -------
        ndarray
        """
        return np.hypot(np.asarray(x, float) - self.x, np.asarray(y, float) - self.y) - self.radius

    def nearest_points(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Nearest points of the circle's boundary to the given points.

        Parameters
        ----------
        x, y : float or array_like
            Points (m); the centre itself maps to the boundary point on +x.

        Returns
        -------
        x, y : ndarray
        """
        dx = np.asarray(x, float) - self.x
        dy = np.asarray(y, float) - self.y
        rho = np.hypot(dx, dy)
        safe = np.where(rho > 0.0, rho, 1.0)
        # the centre itself has no unique nearest point: pick +x
        ux = np.where(rho > 0.0, dx / safe, 1.0)
        uy = np.where(rho > 0.0, dy / safe, 0.0)
        return self.x + self.radius * ux, self.y + self.radius * uy

    def __repr__(self) -> str:
        return f"CircleObstacle({self.x!r}, {self.y!r}, {self.radius!r})"


class PolygonObstacle:
    """A polygonal obstacle (convex or not).

    Parameters
    ----------
    vertices : sequence of (x, y)
        At least three vertices (m), in either orientation.
    name : str, optional
        Used in error messages.
    """

    def __init__(self, vertices: Sequence[Sequence[float]], name: str | None = None):
        if any(isinstance(v, (str, bytes)) for v in np.ravel(np.asarray(vertices, dtype=object))):
            raise ValueError(f"vertices must be numbers, got {vertices!r}")
        try:
            pts = np.asarray(vertices, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"vertices must be a sequence of >= 3 (x, y) pairs, got {vertices!r}") from None
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
            raise ValueError(f"vertices must be a sequence of >= 3 (x, y) pairs, got shape {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise ValueError("vertices must be finite")
        poly = shapely.Polygon(pts)
        if not poly.is_valid or poly.area <= 0.0:
            raise ValueError("vertices do not form a valid simple polygon with positive area")
        self._poly = poly
        self._boundary = poly.boundary
        shapely.prepare(poly)
        # convex when it fills its own hull (to rounding)
        self.convex = bool(abs(poly.convex_hull.area - poly.area) <= 1e-9 * poly.area)
        c = poly.centroid
        self.name = name or f"polygon(centroid {c.x:.0f}, {c.y:.0f})"

    @property
    def geometry(self):
        """The shapely polygon."""
        return self._poly

    def signed_distance(self, x, y) -> np.ndarray:
        """Signed distance (m) of points to the polygon (negative inside).

        Parameters
        ----------
        x, y : float or array_like
            Points (m).

        Returns
        -------
        ndarray
        """
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        pts = shapely.points(x, y)
        d = shapely.distance(self._boundary, pts)
        inside = shapely.contains_xy(self._poly, x, y)
        return np.where(inside, -d, d)

    def nearest_points(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Nearest points of the polygon's boundary to the given points.

        Parameters
        ----------
        x, y : float or array_like
            Points (m).

        Returns
        -------
        x, y : ndarray
        """
        pts = shapely.points(np.asarray(x, float), np.asarray(y, float))
        lines = shapely.shortest_line(self._boundary, pts)
        coords = shapely.get_coordinates(lines).reshape(-1, 2, 2)
        return coords[:, 0, 0].reshape(np.shape(x)), coords[:, 0, 1].reshape(np.shape(x))

    def __repr__(self) -> str:
        return f"PolygonObstacle({shapely.get_coordinates(self._poly.exterior)[:-1].tolist()!r})"


def _query_points(x, y, who):
    """Query points as flat float arrays; a NaN point would give a NaN clearance, so refuse it."""
    try:
        x = np.atleast_1d(np.asarray(x, float)).ravel()
        y = np.atleast_1d(np.asarray(y, float)).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"{who}: query points must be numeric") from None
    if x.shape != y.shape:
        raise ValueError(f"{who}: x and y must have the same size, got {x.size} and {y.size}")
    bad = ~(np.isfinite(x) & np.isfinite(y))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{who}: query point {k} is not finite ({x[k]!r}, {y[k]!r})")
    return x, y


class ObstacleSet:
    """A collection of circles and polygons with vectorised clearance queries.

    Parameters
    ----------
    obstacles : iterable of CircleObstacle or PolygonObstacle
        May be empty (open water: clearance is ``+inf``).
    """

    def __init__(self, obstacles: Iterable = ()):
        self.obstacles = list(obstacles)
        for ob in self.obstacles:
            if not isinstance(ob, (CircleObstacle, PolygonObstacle)):
                raise ValueError(f"obstacle {ob!r} is neither a CircleObstacle nor a PolygonObstacle")
        circles = [ob for ob in self.obstacles if isinstance(ob, CircleObstacle)]
        self._circle_idx = np.array(
            [i for i, ob in enumerate(self.obstacles) if isinstance(ob, CircleObstacle)], dtype=int
        )
        self._cx = np.array([c.x for c in circles], float)
        self._cy = np.array([c.y for c in circles], float)
        self._cr = np.array([c.radius for c in circles], float)
        self._poly_idx = np.array(
            [i for i, ob in enumerate(self.obstacles) if isinstance(ob, PolygonObstacle)], dtype=int
        )
        self._convex = np.array([ob.convex for ob in self.obstacles], dtype=bool)

    @classmethod
    def circles(cls, centres_radii: Iterable[Sequence[float]]) -> ObstacleSet:
        """Build a set of circles from ``(x, y, radius)`` triples.

        Parameters
        ----------
        centres_radii : iterable of (float, float, float)
            Centre ``x``, ``y`` and radius (m) of each circle.

        Returns
        -------
        ObstacleSet
        """
        return cls(CircleObstacle(*c) for c in centres_radii)

    def __len__(self) -> int:
        return len(self.obstacles)

    def __iter__(self):
        return iter(self.obstacles)

    # -- queries --------------------------------------------------------
    def distances(self, x, y) -> np.ndarray:
        """Signed distance of every point to every obstacle.

        Parameters
        ----------
        x, y : float or array_like
            Query points (m), same size, finite.

        Returns
        -------
        ndarray, shape (n, m)
            ``n`` points, ``m`` obstacles; negative inside.

        Raises
        ------
        ValueError
            Points of different sizes, non-numeric or non-finite.
        """
        x, y = _query_points(x, y, "ObstacleSet")
        out = np.empty((x.size, len(self.obstacles)))
        if self._cx.size:
            out[:, self._circle_idx] = (
                np.hypot(x[:, None] - self._cx[None, :], y[:, None] - self._cy[None, :]) - self._cr
            )
        for j in self._poly_idx:
            out[:, j] = self.obstacles[j].signed_distance(x, y)
        return out

    def clearance(self, x, y) -> np.ndarray:
        """Signed clearance (m): distance to the nearest obstacle, negative inside one.

        Parameters
        ----------
        x, y : float or array_like
            Query points (m), same shape.

        Returns
        -------
        ndarray
            Same shape as ``x``; ``+inf`` when the set is empty.
        """
        shape = np.shape(x)
        if not self.obstacles:
            _query_points(x, y, "ObstacleSet")
            return np.full(shape, np.inf)
        return self.distances(x, y).min(axis=1).reshape(shape)

    def nearest_obstacle(self, x: float, y: float) -> tuple[object, float]:
        """The obstacle nearest to one point and its signed distance (m).

        Parameters
        ----------
        x, y : float
            The point (m).

        Returns
        -------
        obstacle : CircleObstacle or PolygonObstacle or None
            None for an empty set.
        distance : float
            Signed distance (m), ``inf`` for an empty set.
        """
        if not self.obstacles:
            return None, math.inf
        d = self.distances([x], [y])[0]
        j = int(np.argmin(d))
        return self.obstacles[j], float(d[j])

    def constraint_data(self, x, y, k: int = 2):
        """Half-planes of the ``k`` nearest convex obstacles and the residual clearance.

        Parameters
        ----------
        x, y : array_like
            Points (m), shape ``(n,)``.
        k : int
            Half-planes per point (>= 0).

        Returns
        -------
        normals : ndarray, shape (n, k, 2)
            Unit normals ``n`` (zero rows where no obstacle is assigned).
        anchors : ndarray, shape (n, k)
            ``a = n . c`` so that the obstacle lies in ``n . p <= a``
            (``-inf`` where unused).
        residual : ndarray, shape (n,)
            Clearance to every obstacle without a half-plane (``+inf`` if none).
        """
        x, y = _query_points(x, y, "ObstacleSet")
        k = check_int("k", k, low=0, label="constraint_data: argument")
        n, m = x.size, len(self.obstacles)
        normals = np.zeros((n, k, 2))
        anchors = np.full((n, k), -np.inf)
        residual = np.full(n, np.inf)
        if m == 0:
            return normals, anchors, residual
        dist = self.distances(x, y)
        # rank convex obstacles first by distance; non-convex ones never get a half-plane
        key = np.where(self._convex[None, :] & (dist > 0.0), dist, np.inf)
        order = np.argsort(key, axis=1)
        kk = min(k, m)
        chosen = order[:, :kk]
        rows = np.arange(n)
        used = np.zeros((n, m), dtype=bool)
        for slot in range(kk):
            j_of = chosen[:, slot]
            ok = np.isfinite(key[rows, j_of])
            for j in np.unique(j_of[ok]):
                sel = ok & (j_of == j)
                cx, cy = self.obstacles[j].nearest_points(x[sel], y[sel])
                dx, dy = x[sel] - cx, y[sel] - cy
                rho = np.hypot(dx, dy)
                good = rho > 0.0
                idx = np.flatnonzero(sel)[good]
                nx, ny = dx[good] / rho[good], dy[good] / rho[good]
                normals[idx, slot, 0] = nx
                normals[idx, slot, 1] = ny
                anchors[idx, slot] = nx * cx[good] + ny * cy[good]
                used[idx, j] = True
        rest = np.where(used, np.inf, dist)
        residual = rest.min(axis=1)
        return normals, anchors, residual

    def within(self, x: float, y: float, radius: float) -> ObstacleSet:
        """The obstacles whose nearest point lies within ``radius`` of ``(x, y)``.

        This is the sensor model of the online replanner: an obstacle is
        revealed once any part of it comes within sensor range.

        Parameters
        ----------
        x, y : float
            The sensor's position (m).
        radius : float
            Sensor range (m), ``> 0``.

        Returns
        -------
        ObstacleSet
        """
        radius = check_real("radius", radius, low=0.0, low_open=True, label="within: argument")
        x = check_real("x", x, label="within: argument")
        y = check_real("y", y, label="within: argument")
        if not self.obstacles:
            return ObstacleSet()
        d = self.distances([x], [y])[0]
        return ObstacleSet(ob for ob, dj in zip(self.obstacles, d) if dj <= radius)

    def union(self, other: ObstacleSet) -> ObstacleSet:
        """A new set with the obstacles of both (no duplicates by identity).

        Parameters
        ----------
        other : ObstacleSet
            The obstacles to add.

        Returns
        -------
        ObstacleSet
        """
        seen = {id(o) for o in self.obstacles}
        return ObstacleSet(self.obstacles + [o for o in other.obstacles if id(o) not in seen])

    def geometries(self) -> list:
        """Shapely geometries of the obstacles, for plotting.

        Returns
        -------
        list of shapely.Polygon
        """
        return [ob.geometry for ob in self.obstacles]
