"""Whole routes around obstacles: every conflict of a planned path, window by window.

``plan_around`` runs the local replanner
(``LocalReplanner``) on each conflict of
a path in turn. A window starts ``max(approach_length, U t_approach)``
before its first conflict (never before the last target pose) and may not
pass the next target pose, so the route still goes through every pose, and
its ``targets_s`` and ``legs`` stay one per pose and one per pair of poses.
``plan_on_map`` plans a built-in map: the global spiral path through
its poses (Algorithm 1), then ``plan_around``.
"""

from __future__ import annotations

import numpy as np

from amsv_blocks.avoidance import lattice as _lattice
from amsv_blocks.avoidance.clearance import check_targets
from amsv_blocks.avoidance.obstacles import AvoidanceError
from amsv_blocks.avoidance.replan import LocalReplanner
from amsv_blocks.planning import ReferencePath, plan_path
from amsv_blocks.checks import check_real

__all__ = ["plan_around", "plan_on_map"]


def plan_around(path, field, speed: float, params=None, targets_s=None, replanner: LocalReplanner | None = None):
    """Replan every conflict of a whole path, window by window, never across a target pose.

    Parameters
    ----------
    path : ReferencePath
        The global path (e.g. from ``plan_path``).
    field : ObstacleSet or OccupancyMap
        The obstacles.
    speed : float
        Ship speed (m/s).
    params : dict, optional
        Replanner parameters (ignored when ``replanner`` is given).
    targets_s : sequence of float, optional
        Arc lengths of the target poses (default ``path.targets_s``): windows
        end at them, so the path still passes through every target pose.

    replanner : LocalReplanner, optional
        A replanner to reuse (its OSQP problems are kept).

    Returns
    -------
    path : ReferencePath
        The obstacle-free path; its ``targets_s`` and ``legs`` are those of
        the input (one target per pose, one leg per pair of poses), shifted
        by the detours' extra length.
    results : list of ReplanResult

    Raises
    ------
    AvoidanceError
        ``channel_blocked`` naming the window, the leg and what to change;
        the other reasons of ``LocalReplanner.replan``.
    ValueError
        Bad arguments or options (named).
    """
    if replanner is not None and not isinstance(replanner, LocalReplanner):
        raise ValueError(f"plan_around: replanner must be a LocalReplanner, got {type(replanner).__name__}")
    if not isinstance(path, ReferencePath):
        raise ValueError(f"plan_around: path must be a ReferencePath, got {type(path).__name__}")
    speed = check_real("speed", speed, low=0.0, label="plan_around: argument")
    rp = replanner or LocalReplanner(params)
    p = rp.params
    if targets_s is None:
        targets = sorted(path.targets_s)
    else:
        targets = sorted(check_real(f"targets_s[{k}]", v, low=0.0, high=path.length, label="plan_around: argument")
                         for k, v in enumerate(targets_s))
    approach = max(p["approach_length"], speed * p["t_approach"])
    results = []
    cursor = 0.0
    for window in range(200):
        conflicts = _lattice.find_conflicts(path, field, cursor, path.length, rp.d_safe, 0.5 * p["lateral_step"])
        if conflicts.size == 0:
            return path, results
        s_c = float(conflicts[0])
        before = [t for t in targets if t <= s_c + 1e-9]
        s_start = max(cursor, s_c - approach, before[-1] if before else 0.0)
        after = [t for t in targets if t > s_start + 1e-6]
        s_limit = after[0] if after else path.length
        try:
            res = rp.replan(path, field, s_start, speed, s_limit=s_limit)
        except AvoidanceError as exc:
            if exc.reason != "channel_blocked":
                raise
            leg = len(before) - 1
            where = (f"on leg {leg} (target pose {leg} at s = {before[-1]:.1f} m -> pose {leg + 1} at "
                     f"s = {s_limit:.1f} m)" if before and after else "")
            raise AvoidanceError("channel_blocked", f"avoidance window {window} (first conflict at "
                                 f"s = {s_c:.1f} m {where}): {exc.args[0].split(': ', 1)[1]}") from exc
        if res is None:  # conflict beyond the limit only; move on
            cursor = s_limit
            continue
        shift = res.s_end_new - res.s_end_old
        targets = [t + shift if t >= res.s_end_old - 1e-9 else t for t in targets]
        path = res.path
        results.append(res)
        cursor = res.s_end_new
    raise AvoidanceError("channel_blocked", "more than 200 avoidance windows: the path keeps meeting obstacles")


def plan_on_map(scenario, speed: float = 3.0, params=None, K: float | None = None, **plan_options):
    """Plan a built-in map scenario: global spiral path through the poses, then avoidance.

    Checks first that no pose is closer than ``D_safe`` to land
    (``start_blocked`` / ``target_blocked``) and that the goal is reachable
    through water with that clearance (``start_enclosed``).

    Parameters
    ----------
    scenario : MapScenario
        A map with its poses (e.g. ``load_map``).
    speed : float
        Ship speed (m/s), ``>= 0``.
    params : dict, optional
        Replanner options (``DEFAULT_PARAMS``).
    K : float, optional
        Joint distance of the global path (m/rad); default the planner's.
    **plan_options
        Further options of ``plan_path`` (e.g.
        ``kappa_max``).

    Returns
    -------
    path : ReferencePath
        Through every pose of the scenario (``targets_s`` one per pose).
    results : list of ReplanResult

    Raises
    ------
    AvoidanceError
        ``start_blocked``, ``target_blocked``, ``start_enclosed`` or a
        reason of ``plan_around``.
    ValueError
        Bad arguments or options (named).
    """
    if not (hasattr(scenario, "map") and hasattr(scenario, "poses")):
        raise ValueError(f"plan_on_map: scenario must be a MapScenario (map and poses), got {type(scenario).__name__}")
    speed = check_real("speed", speed, low=0.0, label="plan_on_map: argument")
    rp = LocalReplanner(params)
    occ = scenario.map
    check_targets(scenario.poses, occ, rp.d_safe)
    connected = getattr(occ, "connected", None)
    if connected is not None:
        for k, pose in enumerate(scenario.poses[1:], start=1):
            if not connected(scenario.start, pose, rp.d_safe):
                raise AvoidanceError("start_enclosed", f"the start ({scenario.start[0]:.0f}, {scenario.start[1]:.0f}) "
                                     f"is enclosed: pose {k} cannot be reached with clearance D_safe = {rp.d_safe} m")
    if K is not None:
        plan_options["K"] = K
    global_path = plan_path(np.array(scenario.poses), **plan_options)
    return plan_around(global_path, occ, speed, replanner=rp)
