"""Obstacle avoidance: path-sampled lattice A*, OSQP smoothing, G2 refit, online replanning.

Modules
-------
obstacles
    Circles, polygons, :class:`ObstacleSet` clearance queries, :class:`AvoidanceError`.
maps
    Occupancy maps from images (white water, black land) and the built-in
    ``coast``, ``island``, ``reef`` scenarios.
lattice, astar
    Algorithm 2: stations along the reference path, lateral offsets, A*.
grid_astar
    The grid A* baseline of the benchmark.
smoother
    The QP of Section 3.2 in offsets from the rough path, solved with OSQP.
replan
    The local replanner (lattice + A* + QP + refit) and the online loop.
"""

from amsv_blocks.avoidance.maps import BUILTIN_MAPS, MapScenario, OccupancyMap, load_map
from amsv_blocks.avoidance.obstacles import AvoidanceError, CircleObstacle, ObstacleSet, PolygonObstacle

__all__ = [
    "AvoidanceError",
    "CircleObstacle",
    "PolygonObstacle",
    "ObstacleSet",
    "OccupancyMap",
    "MapScenario",
    "BUILTIN_MAPS",
    "load_map",
]
