"""Multi-waypoint spiral path generator: Algorithm 1 of the paper.

For target poses ``p_0 .. p_n`` (``p_0`` the vessel's current pose) each leg
``k`` is

    spiral p_k -> joint1_k,  straight joint1_k -> joint2_k,  spiral joint2_k -> p_{k+1}

with the chord heading ``theta_k = atan2(y_{k+1} - y_k, x_{k+1} - x_k)``
(step 3), ``joint1_k = p_k + K |p_k[theta] - theta_k| [cos theta_k, sin theta_k]``
(step 7) and ``joint2_k = p_{k+1} - K |theta_k - p_{k+1}[theta]| [cos theta_k, sin theta_k]``
(step 9), both with heading ``theta_k`` and curvature 0. The spirals are the
boundary-value solutions of :func:`~amsv_blocks.planning.spiral.solve_spiral`
(steps 8 and 10), so the path is G2 and passes exactly through every pose.

Joint distance
--------------
``K`` (m/rad) sets the mean turning radius of the joint spirals: a heading
change ``dtheta`` is taken over ``K |dtheta|`` metres, so the mean curvature
is ``1/K``. On the S-shaped joint spirals of Algorithm 1 (the joint lies on
the chord, so the spiral must cross over and come back) the peak curvature
is about ``3.8 / K``. The default ``K = 800 m/rad`` gives a smallest turning
radius of about 210 m (2.8 lengths of the 76.2 m supply vessel) on the
paper's path, and still leaves a straight part on each of its 1.8 km legs.
A pose with non-zero curvature ``kappa`` adds ``K min(1, K |kappa| / 2)`` so
the spiral has room to unwind it even without a heading change.

Shrink rule: if the two joint distances of a leg add up to more than
``(1 - straight_margin)`` of its chord, both are scaled by the same factor
``f`` so they fit; if ``f < min_shrink`` (default 0.25, i.e. turns tighter
than a quarter of the nominal radius) the leg is rejected with a
``ValueError`` naming it.
"""

from __future__ import annotations

import math

import numpy as np

from amsv_blocks.planning.path import Joint, Leg, ReferencePath
from amsv_blocks.planning.spiral import SpiralError, check_order, solve_spiral, straight_segment
from amsv_blocks.utils import check_finite, check_positive, wrap_angle

__all__ = ["plan_path", "assign_headings", "validate_poses", "DEFAULT_K", "PAPER_POSES"]

DEFAULT_K = 800.0  # m/rad, joint distance per radian of heading change
MIN_LEG = 1e-6  # m, consecutive poses closer than this are "identical"

#: The paper's five target poses (Section 6.1) as [x (m), y (m), heading (rad), curvature (1/m)].
#: The extracted text prints "90" for point 3; EQUATIONS.md restores the sign: -90 deg.
PAPER_POSES = np.array(
    [
        [0.0, 0.0, 0.0, 0.0],
        [1000.0, 1500.0, math.radians(90.0), 0.0],
        [2500.0, 2500.0, 0.0, 0.0],
        [4000.0, 1500.0, math.radians(-90.0), 0.0],
        [5000.0, 0.0, 0.0, 0.0],
    ]
)
PAPER_POSES.flags.writeable = False


def validate_poses(poses, name: str = "poses") -> np.ndarray:
    """Check a pose array and return it as ``(n, 4)`` floats.

    Raises ``ValueError`` naming the problem: wrong shape, fewer than two
    poses, non-finite entries, identical consecutive positions.
    """
    try:
        P = np.array(poses, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a numeric (n, 4) array of [x, y, heading, curvature]") from None
    if P.ndim != 2 or P.shape[1] not in (3, 4):
        raise ValueError(
            f"{name} must have shape (n, 4) [x, y, heading_rad, curvature] or (n, 3), got shape {P.shape}"
        )
    if P.shape[0] < 2:
        raise ValueError(f"{name}: need at least two poses, got {P.shape[0]}")
    bad = np.argwhere(~np.isfinite(P))
    if bad.size:
        r, c = bad[0]
        raise ValueError(f"{name}[{r}, {c}] is not finite ({P[r, c]!r}): NaN or infinite values are not allowed")
    if P.shape[1] == 3:
        P = np.hstack([P, np.zeros((P.shape[0], 1))])
    d = np.hypot(np.diff(P[:, 0]), np.diff(P[:, 1]))
    same = np.flatnonzero(d < MIN_LEG)
    if same.size:
        k = int(same[0])
        raise ValueError(f"{name}: poses {k} and {k + 1} have identical positions ({P[k, 0]:.6g}, {P[k, 1]:.6g})")
    return P


def assign_headings(points) -> np.ndarray:
    """Step 1 of Algorithm 1: headings for bare waypoints.

    ``points`` is ``(n, 2)`` positions. The first and last headings follow
    the first and last chords; an interior one bisects its two chords.
    Returns ``(n, 4)`` poses with zero curvature.
    """
    P = np.array(points, dtype=float)
    if P.ndim != 2 or P.shape[1] != 2:
        raise ValueError(f"points must have shape (n, 2), got {P.shape}")
    P = validate_poses(np.hstack([P, np.zeros((len(P), 1))]), "points")
    chord = np.arctan2(np.diff(P[:, 1]), np.diff(P[:, 0]))
    head = np.empty(len(P))
    head[0], head[-1] = chord[0], chord[-1]
    head[1:-1] = chord[:-1] + 0.5 * wrap_angle(chord[1:] - chord[:-1])
    P[:, 2] = head
    return P


def plan_path(
    poses,
    K: float = DEFAULT_K,
    *,
    order: int = 3,
    min_shrink: float = 0.25,
    straight_margin: float = 0.0,
    method: str = "algorithm1",
) -> ReferencePath:
    """Plan a G2 path through every pose (Algorithm 1).

    Parameters
    ----------
    poses : array_like, shape (n, 4) or (n, 3)
        Target poses ``[x (m), y (m), heading (rad), curvature (1/m)]``; row 0
        is the vessel's current pose. A missing curvature column means 0.
    K : float
        Joint distance per radian of heading change (m/rad), steps 7 and 9.
    order : int
        Order of the joint spirals (3: Newton on the square system; > 3:
        minimum ``J``).
    min_shrink : float
        Smallest factor the joint distances of a leg may be scaled by when
        the leg is too short for its turns, in ``(0, 1]``.
    straight_margin : float
        Fraction of each chord kept for the straight part, in ``[0, 1)``.
    method : {"algorithm1", "direct"}
        ``"algorithm1"``: the paper's spiral -> straight -> spiral legs.
        ``"direct"``: one spiral of ``order`` per leg, pose to pose (no joint
        points; ``K``, ``min_shrink`` and ``straight_margin`` are unused). It
        avoids the S-bends of the chord joints: on the paper's poses the
        smallest radius grows from 213 m to 729 m and ``J`` falls sixfold, for
        an 11 % longer path.

    Returns
    -------
    ReferencePath
        With ``joints`` (targets and joint points) and one ``Leg`` per pair
        of consecutive poses. Headings are unwrapped along the path.

    Raises
    ------
    ValueError
        Bad poses or options, or a leg that cannot be planned (the message
        names the leg and the reason).
    """
    P = validate_poses(poses).tolist()
    K = check_positive("K", K)
    order = check_order(order)
    min_shrink = check_finite("min_shrink", min_shrink)
    if not 0.0 < min_shrink <= 1.0:
        raise ValueError(f"parameter 'min_shrink' must lie in (0, 1], got {min_shrink!r}")
    straight_margin = check_finite("straight_margin", straight_margin)
    if not 0.0 <= straight_margin < 1.0:
        raise ValueError(f"parameter 'straight_margin' must lie in [0, 1), got {straight_margin!r}")
    if method == "direct":
        return _plan_direct(P, order)
    if method != "algorithm1":
        raise ValueError(f"parameter 'method' must be 'algorithm1' or 'direct', got {method!r}")

    segments = []
    joints = [Joint(0.0, *P[0], "target")]
    legs = []
    s = 0.0
    theta_k = P[0][2]  # unwrapped heading at the current pose
    for k in range(len(P) - 1):
        x0, y0, _, kap0 = P[k]
        x1, y1, th1_raw, kap1 = P[k + 1]
        dx, dy = x1 - x0, y1 - y0
        chord = math.hypot(dx, dy)
        # Step 3: chord heading, unwrapped next to the current heading.
        tk = theta_k + wrap_angle(math.atan2(dy, dx) - theta_k)
        th1 = tk + wrap_angle(th1_raw - tk)
        ct, st = math.cos(tk), math.sin(tk)
        # Steps 7 and 9: joint distances.
        d1 = K * abs(theta_k - tk) + K * min(1.0, 0.5 * K * abs(kap0))
        d2 = K * abs(th1 - tk) + K * min(1.0, 0.5 * K * abs(kap1))
        room = (1.0 - straight_margin) * chord
        if d1 + d2 > room:
            f = room / (d1 + d2)
            if f < min_shrink:
                raise ValueError(
                    f"leg {k} (pose {k} -> pose {k + 1}): chord {chord:.6g} m is too short for its turns "
                    f"(joint distances {d1:.6g} + {d2:.6g} m with K={K:g} m/rad; shrinking by {f:.3g} "
                    f"< min_shrink={min_shrink:g}); move the poses apart, reduce K, or lower min_shrink"
                )
            d1 *= f
            d2 *= f
        j1 = (x0 + d1 * ct, y0 + d1 * st)
        j2 = (x1 - d2 * ct, y1 - d2 * st)
        s_leg = s
        leg_segs = []
        try:
            if d1 > MIN_LEG:
                leg_segs.append(
                    solve_spiral([x0, y0, theta_k, kap0], [j1[0], j1[1], tk, 0.0], order, wrap=False,
                                 label=f"leg {k} (pose {k} -> joint 1)")
                )
            straight = chord - d1 - d2
            if straight > MIN_LEG:
                leg_segs.append(straight_segment(j1[0], j1[1], tk, straight))
            if d2 > MIN_LEG:
                leg_segs.append(
                    solve_spiral([j2[0], j2[1], tk, 0.0], [x1, y1, th1, kap1], order, wrap=False,
                                 label=f"leg {k} (joint 2 -> pose {k + 1})")
                )
        except SpiralError as exc:
            raise ValueError(f"leg {k} (pose {k} -> pose {k + 1}) cannot be planned: {exc}") from exc
        for sg_ in leg_segs:
            if s > s_leg:
                kind = "joint"
                joints.append(Joint(s, sg_.x0, sg_.y0, sg_.theta0, sg_.a[0], kind))
            segments.append(sg_)
            s += sg_.length
        if not leg_segs:
            raise ValueError(f"leg {k} (pose {k} -> pose {k + 1}) has zero length")
        joints.append(Joint(s, x1, y1, th1, kap1, "target"))
        legs.append(Leg(k, s_leg, s))
        theta_k = th1
    return ReferencePath(segments, joints, legs)


def _plan_direct(P, order) -> ReferencePath:
    """One spiral per leg, pose to pose (``method="direct"``)."""
    segments = []
    joints = [Joint(0.0, *P[0], "target")]
    legs = []
    s = 0.0
    theta_k = P[0][2]
    for k in range(len(P) - 1):
        x1, y1, th1_raw, kap1 = P[k + 1]
        # Shortest turn from the current (unwrapped) heading.
        th1 = theta_k + wrap_angle(th1_raw - theta_k)
        try:
            seg = solve_spiral([P[k][0], P[k][1], theta_k, P[k][3]], [x1, y1, th1, kap1], order, wrap=False,
                               label=f"leg {k} (pose {k} -> pose {k + 1})")
        except SpiralError as exc:
            raise ValueError(f"leg {k} (pose {k} -> pose {k + 1}) cannot be planned: {exc}") from exc
        segments.append(seg)
        legs.append(Leg(k, s, s + seg.length))
        s += seg.length
        joints.append(Joint(s, x1, y1, th1, kap1, "target"))
        theta_k = th1
    return ReferencePath(segments, joints, legs)
