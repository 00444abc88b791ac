"""Grid A*: the common approach the lattice search improves on (the benchmark's baseline).

A local occupancy grid is built over a rectangle (cells of side
``resolution``): every cell centre's clearance is evaluated, cells closer
than ``D_safe`` are blocked, the others get the same obstacle cost as the
lattice (``lattice``), then an 8-connected A* with
the straight-line heuristic runs from the start cell to the goal cell. Same
clearance, same resolution, same cost shape as the lattice search, so the
comparison measures only the search space.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from amsv_blocks.avoidance.obstacles import AvoidanceError
from amsv_blocks.checks import check_real

__all__ = ["GridAStarResult", "grid_astar"]

_SQ2 = math.sqrt(2.0)
_MOVES = [(-1, -1, _SQ2), (-1, 0, 1.0), (-1, 1, _SQ2), (0, -1, 1.0), (0, 1, 1.0), (1, -1, _SQ2), (1, 0, 1.0), (1, 1, _SQ2)]


@dataclass
class GridAStarResult:
    """Grid A* path and statistics.

    Attributes
    ----------
    x, y : ndarray
        Cell centres along the path (m).
    cost : float
        Path length plus obstacle cost (m).
    expanded : int
        Cells taken off the open list.
    n_cells : int
        Cells in the grid.
    """

    x: np.ndarray
    y: np.ndarray
    cost: float
    expanded: int
    n_cells: int


def grid_astar(field, start, goal, bounds, resolution: float, d_safe: float,
               w_obs: float = 2.0, d_buffer: float = 40.0) -> GridAStarResult:
    """8-connected A* over a local grid.

    Parameters
    ----------
    field : obstacle field with ``clearance(x, y)``
    start, goal : (float, float)
        Points (m); snapped to the nearest cell centre.
    bounds : (x_min, x_max, y_min, y_max)
        The rectangle to grid (m).
    resolution : float
        Cell side (m).
    d_safe : float
        Safe distance (m).
    w_obs, d_buffer : float
        Obstacle cost ``w_obs * resolution * max(0, 1 - (c - d_safe)/d_buffer)^2`` per cell entered.

    Returns
    -------
    GridAStarResult

    Raises
    ------
    AvoidanceError
        ``start_blocked``, ``target_blocked`` or ``channel_blocked``.
    """
    arg = "grid_astar: argument"
    res = check_real("resolution", resolution, low=0.0, low_open=True, label=arg)
    d_safe = check_real("d_safe", d_safe, low=0.0, low_open=True, label=arg)
    w_obs = check_real("w_obs", w_obs, low=0.0, label=arg)
    d_buffer = check_real("d_buffer", d_buffer, low=0.0, low_open=True, label=arg)
    if len(bounds) != 4:
        raise ValueError(f"grid_astar: bounds must be (x_min, x_max, y_min, y_max), got {bounds!r}")
    x_min, x_max, y_min, y_max = (check_real(f"bounds[{k}]", b, label=arg) for k, b in enumerate(bounds))
    for name, pt in (("start", start), ("goal", goal)):
        if len(pt) != 2:
            raise ValueError(f"grid_astar: {name} must be a point (x, y), got {pt!r}")
        for k, v in enumerate(pt):
            check_real(f"{name}[{k}]", v, label=arg)
    if not (x_max > x_min and y_max > y_min):
        raise ValueError(f"bounds must be (x_min, x_max, y_min, y_max) with positive extent, got {bounds!r}")
    nx = int(math.ceil((x_max - x_min) / res)) + 1
    ny = int(math.ceil((y_max - y_min) / res)) + 1
    xs = x_min + np.arange(nx) * res
    ys = y_min + np.arange(ny) * res
    XX, YY = np.meshgrid(xs, ys)  # [iy, ix]
    clear = field.clearance(XX, YY)
    fade = np.clip(1.0 - (clear - d_safe) / d_buffer, 0.0, 1.0)
    cost_arr = np.where(clear < d_safe, np.inf, w_obs * res * fade**2)

    def cell(pt):
        ix = int(round((pt[0] - x_min) / res))
        iy = int(round((pt[1] - y_min) / res))
        if not (0 <= ix < nx and 0 <= iy < ny):
            raise ValueError(f"point {pt!r} lies outside the grid bounds {bounds!r}")
        return iy, ix

    si, sj = cell(start)
    gi, gj = cell(goal)
    if not np.isfinite(cost_arr[si, sj]):
        raise AvoidanceError("start_blocked", f"start cell {start!r} is closer than D_safe = {d_safe} m to an obstacle")
    if not np.isfinite(cost_arr[gi, gj]):
        raise AvoidanceError("target_blocked", f"goal cell {goal!r} is closer than D_safe = {d_safe} m to an obstacle")
    cost = cost_arr.tolist()
    inf = math.inf
    g = [[inf] * nx for _ in range(ny)]
    parent = {}
    closed = [[False] * nx for _ in range(ny)]
    g[si][sj] = 0.0
    hyp = math.hypot
    heap = [(res * hyp(gi - si, gj - sj), 0.0, si, sj)]
    expanded = 0
    found = False
    while heap:
        f, gc, i, j = heapq.heappop(heap)
        if closed[i][j] or gc > g[i][j]:
            continue
        closed[i][j] = True
        expanded += 1
        if i == gi and j == gj:
            found = True
            break
        for di, dj, step in _MOVES:
            a, b = i + di, j + dj
            if a < 0 or b < 0 or a >= ny or b >= nx or closed[a][b]:
                continue
            c = cost[a][b]
            if c == inf:
                continue
            ng = gc + res * step + c
            if ng < g[a][b]:
                g[a][b] = ng
                parent[(a, b)] = (i, j)
                heapq.heappush(heap, (ng + res * hyp(gi - a, gj - b), ng, a, b))
    if not found:
        raise AvoidanceError("channel_blocked", f"no obstacle-free path on the grid ({expanded} cells expanded)")
    cells = [(gi, gj)]
    while cells[-1] != (si, sj):
        cells.append(parent[cells[-1]])
    cells.reverse()
    ii = np.array([c[0] for c in cells])
    jj = np.array([c[1] for c in cells])
    return GridAStarResult(x=xs[jj], y=ys[ii], cost=float(g[gi][gj]), expanded=expanded, n_cells=nx * ny)
