"""Improved A* on the path-sampled lattice (Algorithm 2, steps 4-13).

Search state: a vertex ``(i, j)`` (station, offset) of a
``Lattice``. From ``(i, j)`` the
neighbours (GetNeighborVertexs) are the usable vertices ``(i + 1, k)`` with
``|k - j| <= max_step`` whose edge keeps ``D_safe``. Costs::

    g(v)  = sum of edge lengths from the start vertex           (m)
    o(v)  = sum of the obstacle costs of the vertices entered     (m)
    h(v)  = |p_v - p_E|  (straight-line distance to the end vertex E)
    f(v)  = g(v) + h(v) + o(v)

``h`` is admissible (never above the true remaining cost) because every
edge costs at least its straight-line length and obstacle costs are >= 0, so
the first time E is taken off the open list its path is optimal on the
lattice. No grid map is built: the lattice has ``n_stations x n_offsets``
vertices laid along the path, and A* typically expands a fraction of them.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from amsv_blocks.avoidance.lattice import Lattice
from amsv_blocks.avoidance.obstacles import AvoidanceError

__all__ = ["AStarResult", "lattice_astar"]


@dataclass
class AStarResult:
    """The rough path and search statistics.

    Attributes
    ----------
    x, y : ndarray
        Rough path vertices ``r_0 .. r_N`` (m), one per station.
    offsets : ndarray
        Lateral offset of each vertex (m).
    cost : float
        ``g + o`` of the end vertex (m).
    expanded : int
        Vertices taken off the open list.
    """

    x: np.ndarray
    y: np.ndarray
    offsets: np.ndarray
    cost: float
    expanded: int


def lattice_astar(lat: Lattice) -> AStarResult:
    """Search the lattice from ``(0, j0)`` to the end vertex ``(n_st - 1, j0)``.

    Parameters
    ----------
    lat : Lattice
        From ``build_lattice``.

    Returns
    -------
    AStarResult
        The optimal rough path on the lattice.

    Raises
    ------
    AvoidanceError
        ``channel_blocked`` when no obstacle-free path exists inside the lattice.
    """
    if not isinstance(lat, Lattice):
        raise ValueError(f"lattice_astar: lat must be a Lattice (from build_lattice), got {type(lat).__name__}")
    n_st, n_off = lat.x.shape
    m_max = lat.max_step
    n_m = 2 * m_max + 1
    j0 = lat.j0
    xe, ye = float(lat.x[-1, j0]), float(lat.y[-1, j0])
    # step cost of every move: edge length + obstacle cost of the vertex entered (inf = no move);
    # plain Python lists, because element access in the loop is much cheaper than numpy's
    k_of = np.arange(n_off)[:, None] + np.arange(n_m)[None, :] - m_max
    k_cl = np.clip(k_of, 0, n_off - 1)
    entered = lat.cost[1:][:, k_cl]  # (n_st - 1, n_off, n_m)
    step = np.where(lat.edge_ok, lat.edge_len + entered, np.inf).tolist()
    h = np.hypot(lat.x - xe, lat.y - ye).tolist()
    inf = math.inf
    g = [[inf] * n_off for _ in range(n_st)]
    parent = [[-1] * n_off for _ in range(n_st)]
    closed = [[False] * n_off for _ in range(n_st)]
    g[0][j0] = 0.0
    open_heap = [(h[0][j0], 0.0, 0, j0)]
    expanded = 0
    last = n_st - 1
    push, pop = heapq.heappush, heapq.heappop
    found = False
    moves = range(n_m)
    while open_heap:
        f, gc, i, j = pop(open_heap)
        if closed[i][j] or gc > g[i][j]:
            continue
        closed[i][j] = True
        expanded += 1
        if i == last:
            if j == j0:
                found = True
                break
            continue
        i1 = i + 1
        step_ij = step[i][j]
        g_next = g[i1]
        h_next = h[i1]
        closed_next = closed[i1]
        for m in moves:
            w = step_ij[m]
            if w == inf:
                continue
            k = j + m - m_max
            if closed_next[k]:
                continue
            ng = gc + w
            if ng < g_next[k]:
                g_next[k] = ng
                parent[i1][k] = j
                push(open_heap, (ng + h_next[k], ng, i1, k))
    if not found:
        raise AvoidanceError(
            "channel_blocked",
            f"no obstacle-free path inside the lattice between s = {lat.s[0]:.1f} m and s = {lat.s[-1]:.1f} m "
            f"(offsets up to +-{lat.offsets[-1]:.0f} m, D_safe = {lat.d_safe} m); {expanded} vertices expanded",
        )
    js = [j0]
    for i in range(last, 0, -1):
        js.append(parent[i][js[-1]])
    js.reverse()
    js = np.array(js, dtype=int)
    rows = np.arange(n_st)
    return AStarResult(x=lat.x[rows, js], y=lat.y[rows, js], offsets=lat.offsets[js],
                       cost=float(g[last][j0]), expanded=expanded)
