"""Draw the built-in occupancy maps (coast, island, reef) into PNG files.

White pixels are navigable water, black pixels land. Image size, metres per
pixel and origin come from ``amsv_blocks.avoidance.maps.BUILTIN_MAPS``;
the land shapes are defined here as shapely geometries in metres and
rasterised at the pixel centres. Run from the repository root::

    python -m amsv_blocks.analysis.studies.make_maps [--out amsv_blocks/data/maps]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import shapely
from PIL import Image

from amsv_blocks.avoidance.maps import BUILTIN_MAPS

DEFAULT_OUT = Path(__file__).resolve().parents[1] / "amsv_blocks" / "data" / "maps"


def _blob(cx, cy, r, rng, n=24, wobble=0.25):
    """A rounded irregular polygon around (cx, cy) of mean radius r (m)."""
    ang = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    # a few low harmonics keep the outline natural and free of spikes
    rad = np.ones(n)
    for k in (2, 3, 5):
        rad += wobble / k * math.cos(rng.uniform(0, 2 * math.pi)) * np.cos(k * ang + rng.uniform(0, 2 * math.pi))
    return shapely.Polygon(np.c_[cx + r * rad * np.cos(ang), cy + r * rad * np.sin(ang)]).buffer(0)


def land_coast():
    """A coastline along the north edge with a headland reaching south across the route."""
    xs = np.linspace(-50, 5050, 120)
    coast_y = 2250 + 180 * np.sin(xs / 700.0) + 60 * np.sin(xs / 230.0 + 1.0)
    north = shapely.Polygon(np.r_[np.c_[xs, coast_y], [[5050, 3100], [-50, 3100]]])
    headland = shapely.Polygon([[2250, 2400], [2350, 1400], [2480, 1000], [2600, 950], [2700, 1150], [2850, 2400]])
    rock = shapely.Point(3950, 1900).buffer(120)
    return shapely.union_all([north, headland.buffer(40), rock])


def land_island():
    """Two islands whose shores the direct route cuts."""
    rng = np.random.default_rng(11)
    big = _blob(1950, 1350, 420, rng)
    small = _blob(3250, 1150, 260, rng)
    islet = _blob(4200, 2300, 150, rng)
    return shapely.union_all([big, small, islet])


def land_reef():
    """A field of small reefs scattered along the route (seeded, reproducible)."""
    rng = np.random.default_rng(7)
    reefs = []
    for x in np.linspace(900, 4200, 11):
        y = 1500 + rng.uniform(-350, 350)
        reefs.append(_blob(x + rng.uniform(-120, 120), y, rng.uniform(50, 110), rng, n=16, wobble=0.3))
    reefs.append(_blob(2600, 2500, 300, rng))  # a larger shoal to the north
    reefs.append(_blob(1800, 500, 250, rng))  # and one to the south
    return shapely.union_all(reefs)


LAND = {"coast": land_coast, "island": land_island, "reef": land_reef}


def rasterise(name: str) -> np.ndarray:
    """The map as a uint8 image (255 water, 0 land), row 0 = north edge."""
    spec = BUILTIN_MAPS[name]
    width, height = spec["size_px"]
    res = spec["resolution"]
    x0, y0 = spec["origin"]
    xc = x0 + (np.arange(width) + 0.5) * res
    yc = y0 + (np.arange(height)[::-1] + 0.5) * res  # row 0 is the north edge
    X, Y = np.meshgrid(xc, yc)
    land = shapely.contains_xy(LAND[name](), X, Y)
    return np.where(land, 0, 255).astype(np.uint8)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for name in LAND:
        path = args.out / f"{name}.png"
        # 1-bit PNG: a few kB per map
        Image.fromarray(rasterise(name)).convert("1").save(path, optimize=True)
        print(f"{path}: {path.stat().st_size} bytes")


if __name__ == "__main__":
    main()
