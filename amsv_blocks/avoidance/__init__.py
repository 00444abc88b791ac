"""Obstacle avoidance: path-sampled lattice A*, OSQP smoothing, G2 refit, local replanning.

Modules
-------
obstacles
    Circles, polygons, ``ObstacleSet`` clearance queries, ``AvoidanceError``.
maps
    Occupancy maps from images (white water, black land) and the built-in
    ``coast``, ``island``, ``reef`` scenarios.
lattice, astar
    Algorithm 2: stations along the reference path, lateral offsets, A*.
grid_astar
    The grid A* baseline of the benchmark.
smoother
    The QP of Section 3.2 in offsets from the rough path, solved with OSQP.
refit
    The G2 refit of the smoothed points (heading spline, or spiral chain).
replan
    The local replanner: lattice + A* + QP + refit, spliced into the path.
route
    ``plan_around`` (every conflict of a whole path) and ``plan_on_map``.
clearance
    Clearance of a planned path, of a simulated track, and of the target poses.

The closed loop with online replanning is ``amsv_blocks.systems.online.run_online``
(it builds and simulates loops); ``run_online`` and ``OnlineResult`` are also
reachable here, imported on first use.
"""

from amsv_blocks.avoidance.astar import AStarResult, lattice_astar
from amsv_blocks.avoidance.clearance import TrackClearance, check_targets, path_clearance, track_clearance
from amsv_blocks.avoidance.grid_astar import GridAStarResult, grid_astar
from amsv_blocks.avoidance.lattice import Lattice, build_lattice, end_station, find_conflicts, station_spacing
from amsv_blocks.avoidance.maps import BUILTIN_MAPS, MapScenario, OccupancyMap, load_map
from amsv_blocks.avoidance.obstacles import AvoidanceError, CircleObstacle, ObstacleSet, PolygonObstacle
from amsv_blocks.avoidance.refit import refit_direct, refit_g2
from amsv_blocks.avoidance.replan import DEFAULT_PARAMS, LocalReplanner, ReplanResult, splice, validate_params
from amsv_blocks.avoidance.route import plan_around, plan_on_map
from amsv_blocks.avoidance.smoother import PathSmoother, SmoothResult

__all__ = [
    "AvoidanceError",
    "CircleObstacle",
    "PolygonObstacle",
    "ObstacleSet",
    "OccupancyMap",
    "MapScenario",
    "BUILTIN_MAPS",
    "load_map",
    "Lattice",
    "build_lattice",
    "end_station",
    "find_conflicts",
    "station_spacing",
    "AStarResult",
    "lattice_astar",
    "GridAStarResult",
    "grid_astar",
    "PathSmoother",
    "SmoothResult",
    "refit_direct",
    "refit_g2",
    "DEFAULT_PARAMS",
    "validate_params",
    "LocalReplanner",
    "ReplanResult",
    "plan_around",
    "plan_on_map",
    "splice",
    "path_clearance",
    "track_clearance",
    "TrackClearance",
    "check_targets",
]

