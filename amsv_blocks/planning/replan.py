"""Replanning from the vessel's current pose (Section 3.2).

When the cross-track error exceeds its bound ``y_e_max`` or the heading
condition (10) ``|psi - gamma_p| <= delta < pi/2`` fails, the paper replans a
smooth path that starts at the vessel's current position and heading, with
the same generator (Algorithm 1). ``needs_replan`` is that trigger test,
``replan_from_pose`` the new plan through the remaining targets, and
``rejoin_path`` a variant that steers back onto an existing path at a
chosen arc length and then follows the rest of it.
"""

from __future__ import annotations

import math

import numpy as np

from amsv_blocks.checks import check_real
from amsv_blocks.planning.path import ReferencePath, concatenate
from amsv_blocks.planning.planner import DEFAULT_K, plan_path, validate_poses
from amsv_blocks.planning.spiral import as_state
from amsv_blocks.utils import wrap_angle

__all__ = ["needs_replan", "replan_from_pose", "rejoin_path"]


def needs_replan(y_e: float, psi: float, gamma_p: float, y_e_max: float, delta: float) -> bool:
    """Trigger test of Section 3.2: ``|y_e| > y_e_max`` or (10) fails.

    Parameters
    ----------
    y_e : float
        Cross-track error (m).
    psi : float
        Vessel heading (rad).
    gamma_p : float
        Path tangent angle at the path point (rad); the difference is wrapped.
    y_e_max : float
        Cross-track bound ``y_bar_e`` (m), ``> 0``.
    delta : float
        Bound of (10) on ``|psi - gamma_p|`` (rad), in ``(0, pi/2)``.

    Returns
    -------
    bool
        True when the path should be replanned.
    """
    arg = "needs_replan: argument"
    y_e = check_real("y_e", y_e, label=arg)
    psi = check_real("psi", psi, label=arg)
    gamma_p = check_real("gamma_p", gamma_p, label=arg)
    y_e_max = check_real("y_e_max", y_e_max, low=0.0, low_open=True, label=arg)
    delta = check_real("delta", delta, label=arg)
    if not 0.0 < delta < 0.5 * math.pi:
        raise ValueError(f"parameter 'delta' must lie in (0, pi/2) as (10) requires, got {delta!r}")
    return abs(y_e) > y_e_max or abs(wrap_angle(psi - gamma_p)) > delta


def replan_from_pose(
    pose,
    targets,
    K: float = DEFAULT_K,
    *,
    skip_infeasible: bool = False,
    **options,
) -> ReferencePath:
    """A new Algorithm-1 path from the vessel's pose through the remaining targets.

    Parameters
    ----------
    pose : array_like
        Current ``[x, y, psi]`` or ``[x, y, psi, kappa]`` of the vessel (m, m,
        rad, 1/m). Pass the course ``psi + beta`` instead of ``psi`` to start
        the path along the velocity.
    targets : array_like, shape (m, 4) or (m, 3)
        The targets still to visit, in order.
    K : float
        Joint distance per radian (m/rad), as in ``plan_path``.
    skip_infeasible : bool
        If true, a first target that cannot be reached from the pose (too
        close for the turn, or at the pose) is dropped and the next one tried,
        as long as one target remains. If false such a target raises.
    **options
        Passed to ``plan_path`` (``order``, ``min_shrink``, ...).

    Returns
    -------
    ReferencePath
        Starting at ``pose``; its first target is the vessel's pose.

    Raises
    ------
    ValueError
        Bad pose or targets, or no feasible plan.
    """
    start = as_state("pose", pose)
    if not isinstance(skip_infeasible, bool):
        raise ValueError(f"option 'skip_infeasible' must be True or False, got {skip_infeasible!r}")
    try:
        T = np.asarray(targets, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"targets must be a numeric (m, 4) or (m, 3) array, got {targets!r}") from None
    if T.ndim == 1:
        T = T[None, :]
    if T.ndim != 2 or T.shape[1] not in (3, 4) or T.shape[0] < 1:
        raise ValueError(f"targets must have shape (m, 4) or (m, 3) with m >= 1, got {np.shape(targets)}")
    if T.shape[1] == 3:
        T = np.hstack([T, np.zeros((T.shape[0], 1))])
    if not np.all(np.isfinite(T)):
        r, c = np.argwhere(~np.isfinite(T))[0]
        raise ValueError(f"targets[{r}, {c}] is not finite ({T[r, c]!r})")
    first_error = None
    while True:
        try:
            return plan_path(np.vstack([start, T]), K, **options)
        except ValueError as exc:
            leg0 = str(exc).startswith("leg 0") or "poses 0 and 1" in str(exc)
            if not (skip_infeasible and leg0 and T.shape[0] > 1):
                if first_error is not None:
                    raise ValueError(
                        f"replan_from_pose: no feasible plan ({exc}); first failure: {first_error}"
                    ) from exc
                raise
            first_error = first_error or str(exc)
            T = T[1:]


def rejoin_path(pose, path: ReferencePath, s_join: float, K: float = DEFAULT_K, **options) -> ReferencePath:
    """Steer from ``pose`` back onto ``path`` at ``s_join``, then follow the rest of it.

    The joining part is Algorithm 1 from the pose to the path's pose *and
    curvature* at ``s_join``, so the junction is G2; the result is
    ``concatenate([join, path.truncated(s_join, path.length)])``: its
    targets are the pose and the targets of ``path`` after ``s_join`` (the
    rejoin point is a joint, not a target).

    Parameters
    ----------
    pose : array_like
        ``[x, y, psi]`` or ``[x, y, psi, kappa]`` (m, m, rad, 1/m).
    path : ReferencePath
        The path to rejoin.
    s_join : float
        Where to rejoin it (m), in ``[0, path.length)``.
    K : float
        Joint distance per radian (m/rad).
    **options
        Passed to ``plan_path``.

    Returns
    -------
    ReferencePath

    Raises
    ------
    ValueError
        Bad arguments, or no feasible join.
    """
    if not isinstance(path, ReferencePath):
        raise ValueError(f"path must be a ReferencePath, got {type(path).__name__}")
    start = as_state("pose", pose)
    s_join = check_real("s_join", s_join, label="rejoin_path: argument")
    if not 0.0 <= s_join < path.length:
        raise ValueError(f"s_join must lie in [0, {path.length:.6g}), got {s_join!r}")
    target = np.array(path.evaluate(s_join), dtype=float)
    join = plan_path(np.vstack([start, target]), K, **options)
    return concatenate([join, path.truncated(s_join, path.length)])
