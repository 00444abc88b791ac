"""Multi-waypoint spiral path generator: Algorithm 1 of the paper.

For target poses ``p_0 .. p_n`` (``p_0`` the vessel's current pose) each leg
``k`` is

    spiral p_k -> joint1_k,  straight joint1_k -> joint2_k,  spiral joint2_k -> p_{k+1}

with the chord heading ``theta_k = atan2(y_{k+1} - y_k, x_{k+1} - x_k)``
(step 3), ``joint1_k = p_k + K |p_k[theta] - theta_k| [cos theta_k, sin theta_k]``
(step 7) and ``joint2_k = p_{k+1} - K |theta_k - p_{k+1}[theta]| [cos theta_k, sin theta_k]``
(step 9), both with heading ``theta_k`` and curvature 0. The spirals are the
boundary-value solutions of ``solve_spiral``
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

Curvature bound
---------------
``kappa_max`` (1/m) and ``sharpness_max`` (1/m^2) bound ``|kappa|`` and
``|d kappa / ds|`` of the planned path by what the ship can hold (a steady
turn within its thrusters, a rate its rudder or thrusters can follow). The
straight parts meet both. Each joint spiral whose exact peak exceeds a
bound has its joint distance ``d`` grown (a larger ``K`` for that turn
only) by ``f = max(peak kappa / kappa_max, sqrt(peak sharpness /
sharpness_max))``: a spiral between zero-curvature states at a fixed
heading change is self-similar in ``d``, so its curvature scales as
``1/d`` and its sharpness as ``1/d^2`` and one step meets the bound; with
a curved pose it is repeated. If the grown distances no longer fit in the
chord (or a pose's own curvature exceeds ``kappa_max``) a ``ValueError``
names the leg and the distance the turn needs.
"""

from __future__ import annotations

import math

import numpy as np

from amsv_blocks.checks import check_choice, check_real
from amsv_blocks.planning.path import Joint, Leg, ReferencePath
from amsv_blocks.planning.segment import straight_segment
from amsv_blocks.planning.spiral import SpiralError, check_order, solve_spiral
from amsv_blocks.utils import wrap_angle

__all__ = ["plan_path", "assign_headings", "validate_poses", "with_lead_in", "DEFAULT_K", "PAPER_POSES"]

DEFAULT_K = 800.0  # m/rad, joint distance per radian of heading change
MIN_LEG = 1e-6  # m, consecutive poses closer than this are "identical"
BOUND_GROWTH = 1.0 + 1e-6  # -, margin on the growth factor so a grown spiral lands inside the bound
BOUND_ITER = 30  # -, growth steps per spiral (one suffices between zero-curvature states)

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

    Parameters
    ----------
    poses : array_like, shape (n, 4) or (n, 3)
        ``[x (m), y (m), heading (rad), curvature (1/m)]`` per row.
    name : str
        Used in the messages.

    Returns
    -------
    ndarray, shape (n, 4)
        A missing curvature column filled with 0.

    Raises
    ------
    ValueError
        Naming the problem: wrong shape, fewer than two poses, non-numeric
        or non-finite entries, identical consecutive positions.
    """
    raw = np.asarray(poses, dtype=object) if not isinstance(poses, np.ndarray) else poses
    if raw.dtype == object and any(isinstance(v, (str, bytes, bool)) for v in np.ravel(raw)):
        raise ValueError(f"{name} must be numeric (numbers only), got {poses!r}")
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

    The first and last headings follow the first and last chords; an
    interior one bisects its two chords.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Waypoint positions (m).

    Returns
    -------
    ndarray, shape (n, 4)
        Poses with zero curvature.

    Raises
    ------
    ValueError
        Wrong shape, non-finite or identical consecutive points.
    """
    try:
        P = np.array(points, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"points must be a numeric (n, 2) array, got {points!r}") from None
    if P.ndim != 2 or P.shape[1] != 2:
        raise ValueError(f"points must have shape (n, 2), got {P.shape}")
    P = validate_poses(np.hstack([P, np.zeros((len(P), 1))]), "points")
    chord = np.arctan2(np.diff(P[:, 1]), np.diff(P[:, 0]))
    head = np.empty(len(P))
    head[0], head[-1] = chord[0], chord[-1]
    head[1:-1] = chord[:-1] + 0.5 * wrap_angle(chord[1:] - chord[:-1])
    P[:, 2] = head
    return P


def with_lead_in(poses, length: float) -> np.ndarray:
    """The poses with a straight lead-in: a new first pose ``length`` metres behind pose 0.

    The new pose lies on pose 0's heading line, with its heading and zero
    curvature, so Algorithm 1 makes the first leg a straight line (no heading
    change, no joint spirals). A transient from an initial offset can then
    settle on a straight part before the first turn, and settling and
    overshoot measure the guidance law, not turn tracking.

    Parameters
    ----------
    poses : array_like, shape (n, 4) or (n, 3)
        Target poses, as for ``plan_path``.
    length : float
        Lead-in length (m), ``> 0``.

    Returns
    -------
    ndarray, shape (n + 1, 4)

    Raises
    ------
    ValueError
        Bad poses, a bad length, or a pose 0 with non-zero curvature (a
        straight cannot join it G2).
    """
    P = validate_poses(poses)
    length = check_real("length", length, low=0.0, low_open=True, label="with_lead_in: argument")
    x0, y0, th0, k0 = P[0]
    if k0 != 0.0:
        raise ValueError(f"with_lead_in: pose 0 has curvature {k0!r}; a straight lead-in needs a zero-curvature start")
    start = [x0 - length * math.cos(th0), y0 - length * math.sin(th0), th0, 0.0]
    return np.vstack([start, P])


def plan_path(
    poses,
    K: float = DEFAULT_K,
    *,
    order: int = 3,
    min_shrink: float = 0.25,
    straight_margin: float = 0.0,
    method: str = "algorithm1",
    kappa_max: float | None = None,
    sharpness_max: float | None = None,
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
    kappa_max : float, optional
        Largest ``|kappa|`` the ship can hold (1/m), ``> 0``; the turn radius
        is at least ``1 / kappa_max``. Spirals that exceed it get a longer
        joint distance (see the module docstring). ``None``: no bound.
    sharpness_max : float, optional
        Largest ``|d kappa / ds|`` (1/m^2), ``> 0``, handled the same way.

    Returns
    -------
    ReferencePath
        With ``joints`` (targets and joint points) and one ``Leg`` per pair
        of consecutive poses. Headings are unwrapped along the path.

    Raises
    ------
    ValueError
        Bad poses or options (the option named), or a leg that cannot be
        planned or cannot meet the curvature bound (the message names the
        leg and the reason).
    """
    P = validate_poses(poses).tolist()
    K = check_real("K", K, low=0.0, low_open=True)
    order = check_order(order)
    min_shrink = check_real("min_shrink", min_shrink, low=0.0, high=1.0, low_open=True)
    straight_margin = check_real("straight_margin", straight_margin, low=0.0, high=1.0, high_open=True)
    method = check_choice("method", method, ("algorithm1", "direct"))
    bound = _Bound(kappa_max, sharpness_max)
    for k, pose in enumerate(P):
        if abs(pose[3]) > bound.kappa_max:
            raise ValueError(f"pose {k} has curvature {pose[3]:.6g} 1/m, above kappa_max = {bound.kappa_max:.6g} "
                             f"1/m: no path through it can meet the bound")
    if method == "direct":
        return _plan_direct(P, order, bound)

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
        s_leg = s
        leg = f"leg {k} (pose {k} -> pose {k + 1})"

        def first(d, k=k, x0=x0, y0=y0, th0=theta_k, kap0=kap0, tk=tk, ct=ct, st=st):
            return solve_spiral([x0, y0, th0, kap0], [x0 + d * ct, y0 + d * st, tk, 0.0], order, wrap=False,
                                label=f"leg {k} (pose {k} -> joint 1)")

        def second(d, k=k, x1=x1, y1=y1, th1=th1, kap1=kap1, tk=tk, ct=ct, st=st):
            return solve_spiral([x1 - d * ct, y1 - d * st, tk, 0.0], [x1, y1, th1, kap1], order, wrap=False,
                                label=f"leg {k} (joint 2 -> pose {k + 1})")

        try:
            sp1 = first(d1) if d1 > MIN_LEG else None
            sp2 = second(d2) if d2 > MIN_LEG else None
            if bound.active:
                sp1, d1, sp2, d2 = bound.grow(leg, k, sp1, d1, first, sp2, d2, second, room, chord)
        except SpiralError as exc:
            raise ValueError(f"{leg} cannot be planned: {exc}") from exc
        j1 = (x0 + d1 * ct, y0 + d1 * st)
        leg_segs = [sp1] if sp1 is not None else []
        straight = chord - d1 - d2
        if straight > MIN_LEG:
            leg_segs.append(straight_segment(j1[0], j1[1], tk, straight))
        if sp2 is not None:
            leg_segs.append(sp2)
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


class _Bound:
    """The curvature / sharpness bound of ``plan_path`` and how a spiral is grown to meet it."""

    def __init__(self, kappa_max, sharpness_max):
        self.kappa_max = math.inf if kappa_max is None else check_real("kappa_max", kappa_max, low=0.0, low_open=True)
        self.sharpness_max = (math.inf if sharpness_max is None
                              else check_real("sharpness_max", sharpness_max, low=0.0, low_open=True))
        self.active = math.isfinite(self.kappa_max) or math.isfinite(self.sharpness_max)

    def factor(self, seg) -> float:
        """How much longer the spiral must be (``> 1``: it breaks the bound)."""
        if seg is None:
            return 0.0
        return max(seg.peak_abs_kappa() / self.kappa_max, math.sqrt(seg.peak_abs_dkappa() / self.sharpness_max))

    def describe(self) -> str:
        parts = []
        if math.isfinite(self.kappa_max):
            parts.append(f"|kappa| <= kappa_max = {self.kappa_max:.6g} 1/m (radius >= {1.0 / self.kappa_max:.6g} m)")
        if math.isfinite(self.sharpness_max):
            parts.append(f"|dkappa/ds| <= sharpness_max = {self.sharpness_max:.6g} 1/m^2")
        return " and ".join(parts)

    def grow(self, leg, k, sp1, d1, first, sp2, d2, second, room, chord):
        """Grow the joint distances of the leg's two spirals until both meet the bound."""
        for _ in range(BOUND_ITER):
            f1, f2 = self.factor(sp1), self.factor(sp2)
            if f1 <= 1.0 and f2 <= 1.0:
                return sp1, d1, sp2, d2
            if f1 > 1.0:
                d1 *= f1 * BOUND_GROWTH
            if f2 > 1.0:
                d2 *= f2 * BOUND_GROWTH
            if d1 + d2 > room:
                raise ValueError(
                    f"{leg}: the turns need joint distances of at least {d1:.6g} m (at pose {k}) + {d2:.6g} m "
                    f"(at pose {k + 1}) to keep {self.describe()}, but the chord is {chord:.6g} m "
                    f"({room:.6g} m usable); move the poses apart, reduce the heading changes, or relax the bound"
                )
            sp1 = first(d1) if f1 > 1.0 else sp1
            sp2 = second(d2) if f2 > 1.0 else sp2
        raise ValueError(f"{leg}: no joint distance met {self.describe()} in {BOUND_ITER} steps "
                         f"(reached {d1:.6g} + {d2:.6g} m)")


def _plan_direct(P, order, bound) -> ReferencePath:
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
        if bound.active and bound.factor(seg) > 1.0:
            raise ValueError(
                f"leg {k} (pose {k} -> pose {k + 1}): the direct spiral peaks at |kappa| = {seg.peak_abs_kappa():.6g} "
                f"1/m, |dkappa/ds| = {seg.peak_abs_dkappa():.6g} 1/m^2, breaking {bound.describe()}; "
                f"method='direct' has no joint distance to grow: use method='algorithm1' or move the poses apart"
            )
        segments.append(seg)
        legs.append(Leg(k, s, s + seg.length))
        s += seg.length
        joints.append(Joint(s, x1, y1, th1, kap1, "target"))
        theta_k = th1
    return ReferencePath(segments, joints, legs)
