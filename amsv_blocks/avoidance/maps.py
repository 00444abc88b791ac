"""Occupancy maps from images and the built-in coast, island and reef scenarios.

An image is read as in the paper's Figure 11: white is navigable water,
black is land (not navigable). Pixel ``(row, col)`` of the image covers the
square of side ``resolution`` metres whose lower-left corner is
``origin + (col, n_rows - 1 - row) * resolution`` (image row 0 is the north
edge). Everything outside the image is treated as land.

Clearance queries use a signed distance field computed once with
``scipy.ndimage.distance_transform_edt`` (positive in water, negative on
land, in metres) and read by bilinear interpolation, so a query costs a few
array operations whatever the map size. The field is exact to about half a
pixel: the land boundary is placed half-way between a water pixel's centre
and its land neighbour's.

The built-in maps (``BUILTIN_MAPS``) are small PNG files in
``amsv_blocks/data/maps/`` written by ``analysis/make_maps.py`` from the
land polygons given there; each comes with a start pose, intermediate target
poses and a goal pose ``[x, y, theta, kappa]`` (m, m, rad, 1/m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources

import numpy as np
from scipy import ndimage

from amsv_blocks.checks import check_real

__all__ = [
    "OccupancyMap",
    "MapScenario",
    "BUILTIN_MAPS",
    "load_map",
    "map_image_path",
]


class OccupancyMap:
    """Navigable / non-navigable raster with a precomputed signed distance field.

    Parameters
    ----------
    free : array_like of bool, shape (n_rows, n_cols)
        ``True`` where navigable, in image order (row 0 = north edge).
    resolution : float
        Metres per pixel, > 0.
    origin : (float, float)
        World coordinates (m) of the lower-left (south-west) corner of the image.
    name : str
        Used in messages and plots.
    """

    def __init__(self, free, resolution: float, origin=(0.0, 0.0), name: str = "map"):
        free = np.asarray(free, dtype=bool)
        if free.ndim != 2 or min(free.shape) < 2:
            raise ValueError(f"free must be a 2-D boolean image of at least 2x2 pixels, got shape {free.shape}")
        arg = "OccupancyMap: argument"
        self.resolution = check_real("resolution", resolution, low=0.0, low_open=True, label=arg)
        if len(origin) != 2:
            raise ValueError(f"OccupancyMap: origin must be (x, y), got {origin!r}")
        self.origin = (check_real("origin[0]", origin[0], label=arg), check_real("origin[1]", origin[1], label=arg))
        self.name = name
        # store with row index growing northwards, so (i, j) ~ (y, x)
        self.free = np.ascontiguousarray(free[::-1, :])
        n_rows, n_cols = self.free.shape
        self.shape = (n_rows, n_cols)
        # pad with a ring of land: outside the image is not navigable
        padded = np.zeros((n_rows + 2, n_cols + 2), dtype=bool)
        padded[1:-1, 1:-1] = self.free
        d_water = ndimage.distance_transform_edt(padded)
        d_land = ndimage.distance_transform_edt(~padded)
        sdf = np.where(padded, d_water - 0.5, -(d_land - 0.5)) * self.resolution
        self.sdf = sdf[1:-1, 1:-1]

    # -- construction ---------------------------------------------------
    @classmethod
    def from_image(cls, path, resolution: float, origin=(0.0, 0.0), threshold: float = 0.5, name=None):
        """Read a PNG (or any image matplotlib reads): white navigable, black not.

        Parameters
        ----------
        path : str or path-like
            Image file.
        resolution : float
            Metres per pixel.
        origin : (float, float)
            World coordinates (m) of the image's lower-left corner.
        threshold : float
            Grey level in (0, 1) above which a pixel is navigable.
        name : str, optional
            Default: the file name.

        Returns
        -------
        OccupancyMap
        """
        import matplotlib.image as mpimg

        threshold = check_real("threshold", threshold, low=0.0, high=1.0, low_open=True, high_open=True,
                               label="from_image: argument")
        img = np.asarray(mpimg.imread(path), dtype=float)
        if img.dtype.kind in "iu" or img.max() > 1.0:
            img = img / 255.0
        if img.ndim == 3:
            img = img[..., :3].mean(axis=2)
        return cls(img > threshold, resolution, origin, name=name or str(path))

    # -- geometry -------------------------------------------------------
    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` of the map (m), as ``imshow`` wants it."""
        n_rows, n_cols = self.shape
        x0, y0 = self.origin
        return (x0, x0 + n_cols * self.resolution, y0, y0 + n_rows * self.resolution)

    def image(self) -> np.ndarray:
        """The navigable mask in image order (row 0 north), for ``imshow(origin='upper')``.

        Returns
        -------
        ndarray of bool
        """
        return self.free[::-1, :]

    def _fractional_index(self, x, y):
        x0, y0 = self.origin
        fj = (np.asarray(x, float) - x0) / self.resolution - 0.5
        fi = (np.asarray(y, float) - y0) / self.resolution - 0.5
        return fi, fj

    def clearance(self, x, y) -> np.ndarray:
        """Signed clearance (m) to the nearest land, bilinear in the distance field.

        Points outside the map get the field at the nearest edge minus their
        distance outside it (negative: outside counts as land).

        Parameters
        ----------
        x, y : float or array_like
            Query points (m), finite.

        Returns
        -------
        ndarray
            Same shape as ``x``.

        Raises
        ------
        ValueError
            A non-finite query point.
        """
        shape = np.shape(x)
        xa, ya = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
        bad = ~(np.isfinite(xa) & np.isfinite(ya))
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise ValueError(f"OccupancyMap {self.name!r}: query point {k} is not finite ({xa[k]!r}, {ya[k]!r})")
        fi, fj = self._fractional_index(xa, ya)
        n_rows, n_cols = self.shape
        fi_c = np.clip(fi, 0.0, n_rows - 1.0)
        fj_c = np.clip(fj, 0.0, n_cols - 1.0)
        i0 = np.minimum(fi_c.astype(int), n_rows - 2)
        j0 = np.minimum(fj_c.astype(int), n_cols - 2)
        ti = fi_c - i0
        tj = fj_c - j0
        s = self.sdf
        val = (
            (1 - ti) * (1 - tj) * s[i0, j0]
            + (1 - ti) * tj * s[i0, j0 + 1]
            + ti * (1 - tj) * s[i0 + 1, j0]
            + ti * tj * s[i0 + 1, j0 + 1]
        )
        outside = np.hypot(fi - fi_c, fj - fj_c) * self.resolution
        val = np.where(outside > 0.0, np.minimum(val, 0.0) - outside, val)
        return val.reshape(shape)

    def constraint_data(self, x, y, k: int = 2):
        """Smoother constraints: land is not convex, so no half-planes, only the residual box.

        Parameters
        ----------
        x, y : array_like
            Points (m).
        k : int
            Half-plane slots per point (all unused here).

        Returns
        -------
        normals, anchors, residual : ndarray
            Same layout as ``ObstacleSet.constraint_data``.
        """
        x = np.asarray(x, float).ravel()
        n = x.size
        return np.zeros((n, k, 2)), np.full((n, k), -np.inf), self.clearance(x, np.ravel(y))

    def connected(self, p, q, d_safe: float) -> bool:
        """Whether ``p`` and ``q`` lie in one region of water with clearance >= ``d_safe``.

        8-connected components of the pixels whose clearance is at least
        ``d_safe``; a point outside every such region is connected to nothing.

        Parameters
        ----------
        p, q : array_like
            Points ``[x, y, ...]`` (m).
        d_safe : float
            Clearance (m), ``>= 0``.

        Returns
        -------
        bool
        """
        d_safe = check_real("d_safe", d_safe, low=0.0, label="connected: argument")
        labels, _ = ndimage.label(self.sdf >= d_safe, structure=np.ones((3, 3), dtype=int))
        n_rows, n_cols = self.shape

        def label_of(pt):
            fi, fj = self._fractional_index(pt[0], pt[1])
            i, j = int(round(float(fi))), int(round(float(fj)))
            if not (0 <= i < n_rows and 0 <= j < n_cols):
                return 0
            return int(labels[i, j])

        lp, lq = label_of(p), label_of(q)
        return lp != 0 and lp == lq


@dataclass(frozen=True)
class MapScenario:
    """A built-in map with its target poses.

    Attributes
    ----------
    name : str
    map : OccupancyMap
    poses : list of ndarray
        ``[x, y, theta, kappa]`` (m, m, rad, 1/m): start, intermediate targets, goal.
    description : str
    """

    name: str
    map: OccupancyMap
    poses: list = field(default_factory=list)
    description: str = ""

    @property
    def start(self) -> np.ndarray:
        """The start pose."""
        return self.poses[0]

    @property
    def goal(self) -> np.ndarray:
        """The goal pose."""
        return self.poses[-1]

    @property
    def targets(self) -> list:
        """The intermediate target poses (may be empty)."""
        return self.poses[1:-1]


def _pose(x, y, theta_deg, kappa=0.0):
    return [float(x), float(y), math.radians(theta_deg), float(kappa)]


#: Built-in maps: image size (pixels), metres per pixel, origin and target poses.
#: The land itself is drawn by ``analysis/make_maps.py`` into the PNG files.
BUILTIN_MAPS = {
    "coast": {
        "size_px": (500, 300),  # (width, height) pixels
        "resolution": 10.0,  # m per pixel
        "origin": (0.0, 0.0),  # m, lower-left corner
        "poses": [_pose(300, 700, 0), _pose(1500, 1050, 20), _pose(3400, 1000, -10), _pose(4700, 1300, 20)],
        "description": "a coastline along the north with a headland reaching across the route",
    },
    "island": {
        "size_px": (500, 300),
        "resolution": 10.0,
        "origin": (0.0, 0.0),
        "poses": [_pose(300, 1300, 0), _pose(1800, 600, 0), _pose(3300, 1500, 30), _pose(4700, 1500, 0)],
        "description": "islands in open water, the direct route cutting the shore of the second",
    },
    "reef": {
        "size_px": (500, 300),
        "resolution": 10.0,
        "origin": (0.0, 0.0),
        "poses": [_pose(300, 1500, 0), _pose(2300, 1950, 10), _pose(4700, 1400, 0)],
        "description": "a field of small reefs scattered along the route",
    },
}


def map_image_path(name: str):
    """Path of a built-in map's PNG inside the installed package.

    Parameters
    ----------
    name : str
        A key of ``BUILTIN_MAPS``.

    Returns
    -------
    importlib.resources.abc.Traversable
        The PNG (use ``importlib.resources.as_file`` for a file-system path).

    Raises
    ------
    ValueError
        An unknown name.
    """
    if name not in BUILTIN_MAPS:
        raise ValueError(f"unknown map {name!r}; built-in maps: {sorted(BUILTIN_MAPS)}")
    return resources.files("amsv_blocks") / "data" / "maps" / f"{name}.png"


def load_map(name: str) -> MapScenario:
    """Load a built-in map (``"coast"``, ``"island"`` or ``"reef"``) with its poses.

    Parameters
    ----------
    name : str
        A key of ``BUILTIN_MAPS``.

    Returns
    -------
    MapScenario

    Raises
    ------
    ValueError
        An unknown name (the built-in ones listed).
    """
    spec = BUILTIN_MAPS.get(name)
    if spec is None:
        raise ValueError(f"unknown map {name!r}; built-in maps: {sorted(BUILTIN_MAPS)}")
    path = map_image_path(name)
    with resources.as_file(path) as p:
        occ = OccupancyMap.from_image(p, spec["resolution"], spec["origin"], name=name)
    width, height = spec["size_px"]
    if occ.shape != (height, width):
        raise ValueError(f"map {name!r}: image is {occ.shape[1]}x{occ.shape[0]} px, expected {width}x{height}")
    poses = [np.array(p, dtype=float) for p in spec["poses"]]
    return MapScenario(name=name, map=occ, poses=poses, description=spec["description"])
