"""Path planning: polynomial-curvature spirals and Algorithm 1 (Section 3.1).

Public API
----------
plan_path(poses, K=DEFAULT_K, **options) -> ReferencePath
    Algorithm 1: a G2 spiral-straight-spiral path through every pose;
    ``kappa_max`` / ``sharpness_max`` bound its curvature.
with_lead_in(poses, length)
    The poses with a straight lead-in before pose 0.
ReferencePath, concatenate(paths)
    The path: ``evaluate``, ``dkappa``, ``project``, ``truncated``, ...
solve_spiral(start, end, order=3, ...) -> Segment
    One spiral boundary-value problem (9).
replan_from_pose(pose, targets, **options), rejoin_path(...), needs_replan(...)
    Replanning from the vessel's pose (Section 3.2).
"""

from amsv_blocks.planning.path import Joint, Leg, ReferencePath, concatenate
from amsv_blocks.planning.path_table import evaluate_flat
from amsv_blocks.planning.planner import (
    DEFAULT_K,
    PAPER_POSES,
    assign_headings,
    plan_path,
    validate_poses,
    with_lead_in,
)
from amsv_blocks.planning.replan import needs_replan, rejoin_path, replan_from_pose
from amsv_blocks.planning.segment import Segment, straight_segment
from amsv_blocks.planning.spiral import SpiralError, solve_spiral

__all__ = [
    "plan_path",
    "assign_headings",
    "validate_poses",
    "with_lead_in",
    "DEFAULT_K",
    "PAPER_POSES",
    "ReferencePath",
    "Joint",
    "Leg",
    "concatenate",
    "evaluate_flat",
    "Segment",
    "SpiralError",
    "solve_spiral",
    "straight_segment",
    "replan_from_pose",
    "rejoin_path",
    "needs_replan",
]
