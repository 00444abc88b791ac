"""The reference path: a G2 chain of spirals and straight lines, its targets and legs.

``ReferencePath`` is immutable: its segments, the joints between them (the
target poses among them) and the legs between targets; evaluation at an arc
length (pose and curvature), projection of a point onto the path, cutting
(``truncated``) and joining (``concatenate``), drawing. What the closed loop
asks on every right-hand-side call is precomputed once per path in its
position table (``amsv_blocks.planning.path_table``: closed-form heading and
curvature, positions from knots plus a three-node Gauss-Legendre correction,
1e-10 m).

Arc lengths outside ``[0, length]`` are clamped to the nearest end.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import numpy as np

from amsv_blocks.checks import check_real
from amsv_blocks.planning.path_table import PathTable
from amsv_blocks.planning.segment import Segment

__all__ = ["ReferencePath", "Joint", "Leg", "concatenate"]

TOL_POS = 1e-6  # m, junction position tolerance
TOL_THETA = 1e-8  # rad, junction heading tolerance
TOL_KAPPA = 1e-8  # 1/m, junction curvature tolerance
_ARG_PROJECT = "project: argument"


class Joint(NamedTuple):
    """A point of interest on the path.

    ``kind`` is ``"target"`` (a pose given to the planner, or an end of a
    path built from bare segments), ``"joint"`` (a junction of two segments)
    or ``"end"`` (an end made by ``ReferencePath.truncated`` that is not a
    target).

    Attributes
    ----------
    s : float
        Arc length (m).
    x, y : float
        Position (m).
    theta : float
        Heading (rad, unwrapped along the path).
    kappa : float
        Curvature (1/m).
    kind : str
        ``"target"``, ``"joint"`` or ``"end"``.
    """

    s: float
    x: float
    y: float
    theta: float
    kappa: float
    kind: str


class Leg(NamedTuple):
    """The part of the path between two consecutive target poses.

    Attributes
    ----------
    index : int
        Leg number, from 0.
    s_start, s_end : float
        Its arc-length range (m).
    """

    index: int
    s_start: float
    s_end: float


class ReferencePath:
    """A path parameterised by arc length ``s`` in ``[0, length]``.

    Build one with ``amsv_blocks.planning.plan_path``,
    ``from_segments`` or ``concatenate``.

    Parameters
    ----------
    segments : sequence of Segment
        Consecutive segments; zero-length ones are dropped. Junctions must
        be G2 within ``TOL_POS``, ``TOL_THETA``, ``TOL_KAPPA``; headings
        differing by whole turns are unwrapped.
    joints : sequence of Joint, optional
        Junctions and target poses (default: every junction, ends as targets).
    legs : sequence of Leg, optional
        Legs between targets (default: one leg).
    h_max : float
        Largest knot spacing of the position table (m).
    dtheta_max : float
        Largest heading change between knots (rad).
    tol_table : float
        Knots are added until the three-node correction of ``evaluate``
        agrees with the accurate table over every whole knot interval to
        this (m).

    Attributes
    ----------
    length : float
        Total arc length (m).
    segments : tuple of Segment
    joints : tuple of Joint
    legs : tuple of Leg
    """

    def __init__(
        self,
        segments: Sequence[Segment],
        joints: Sequence[Joint] | None = None,
        legs: Sequence[Leg] | None = None,
        *,
        h_max: float = 10.0,
        dtheta_max: float = 0.1,
        tol_table: float = 1e-10,
    ):
        arg = "ReferencePath: option"
        h_max = check_real("h_max", h_max, low=0.0, low_open=True, label=arg)
        dtheta_max = check_real("dtheta_max", dtheta_max, low=0.0, low_open=True, label=arg)
        tol_table = check_real("tol_table", tol_table, low=0.0, low_open=True, label=arg)
        segs = [sg for sg in segments if sg.length > 0.0]
        if not segs:
            raise ValueError("segments: a path needs at least one segment of positive length")
        for k, sg in enumerate(segs):
            vals = [sg.x0, sg.y0, sg.theta0, sg.length, *sg.a]
            if not all(math.isfinite(v) for v in vals):
                raise ValueError(f"segments[{k}] has non-finite values: {sg!r}")
        segs = _unwrap_headings(segs)
        self.segments = tuple(segs)
        self._table = PathTable(segs, h_max, dtheta_max, tol_table)
        self._evaluate_scalar = self._table.evaluate_scalar  # bound once: the scalar call stays cheap
        self.length = self._table.length
        self._check_junctions()
        if joints is None:
            joints = [self._joint(0.0, "target")]
            joints += [self._joint(s, "joint") for s in self._table.starts[1:]]
            joints.append(self._joint(self.length, "target"))
        if legs is None:
            legs = [Leg(0, 0.0, self.length)]
        self.joints = tuple(joints)
        self.legs = tuple(legs)

    # ------------------------------------------------------------------
    # construction helpers
    # ------------------------------------------------------------------
    @classmethod
    def from_segments(cls, segments: Sequence[Segment]) -> "ReferencePath":
        """A path from consecutive segments (checked for G2 continuity).

        Parameters
        ----------
        segments : sequence of Segment
            Consecutive segments.

        Returns
        -------
        ReferencePath
            Junctions as ``"joint"``, both ends as ``"target"``, one leg.
        """
        return cls(list(segments))

    def _joint(self, s, kind):
        x, y, th, ka = self.evaluate(s)
        return Joint(float(s), x, y, th, ka, kind)

    def _check_junctions(self):
        """G2 at every junction; end positions from the accurate knot table."""
        for k in range(1, len(self.segments)):
            prev, sg = self.segments[k - 1], self.segments[k]
            end = (*self._table.segment_end(k - 1), prev.theta(prev.length), prev.kappa(prev.length))
            msg, _ = _junction_error(end, sg.start_state(), TOL_POS, TOL_THETA, TOL_KAPPA)
            if msg:
                raise ValueError(f"segment junction {k - 1} -> {k} at ({end[0]:.6g}, {end[1]:.6g}) is not G2: {msg}")

    # ------------------------------------------------------------------
    # evaluation
    # ------------------------------------------------------------------
    def evaluate(self, s):
        """Pose and curvature at arc length ``s`` (scalar or array).

        Parameters
        ----------
        s : float or array_like
            Arc length (m); values outside ``[0, length]`` are clamped.

        Returns
        -------
        x, y : float or ndarray
            Position (m).
        theta : float or ndarray
            Tangent angle ``gamma_p`` (rad, unwrapped along the path).
        kappa : float or ndarray
            Curvature ``kappa_p`` (1/m).

        Raises
        ------
        ValueError
            If ``s`` is not numeric or holds NaN or infinity (the value is named).
        """
        if isinstance(s, float):  # the closed loop's call (also numpy float64): keep it cheap
            if s - s != 0.0:  # NaN for NaN and for +-inf
                raise ValueError(f"evaluate: s must be finite, got {s!r}")
            return self._evaluate_scalar(float(s))
        if isinstance(s, int) and not isinstance(s, bool):
            return self._evaluate_scalar(float(s))
        arr = _finite_array("evaluate: s", s)
        if arr.ndim == 0:
            return self._evaluate_scalar(float(arr))
        return self._table.evaluate_array(arr)

    def dkappa(self, s):
        """Derivative of curvature ``d kappa / ds`` (1/m^2) at ``s``.

        Parameters
        ----------
        s : float or array_like
            Arc length (m), clamped to ``[0, length]``.

        Returns
        -------
        float or ndarray

        Raises
        ------
        ValueError
            If ``s`` is not numeric or not finite.
        """
        return self._table.dkappa(_finite_array("dkappa: s", s))

    def sample(self, ds: float = 1.0):
        """``s`` on a grid of spacing at most ``ds`` (with both ends) and ``evaluate(s)``.

        Parameters
        ----------
        ds : float
            Largest spacing (m), ``> 0``.

        Returns
        -------
        s, x, y, theta, kappa : ndarray

        Raises
        ------
        ValueError
            If ``ds`` is not a positive finite number.
        """
        ds = check_real("ds", ds, low=0.0, low_open=True, label="sample: argument")
        n = max(2, math.ceil(self.length / ds) + 1)
        s = np.linspace(0.0, self.length, n)
        return (s, *self.evaluate(s))

    def max_abs_kappa(self) -> float:
        """Largest ``|kappa|`` along the path (1/m), sampled 65 times per segment.

        Returns
        -------
        float
            At most ``peak_abs_kappa`` (the exact value).
        """
        return max(sg.max_abs_kappa() for sg in self.segments)

    def peak_abs_kappa(self) -> float:
        """Largest ``|kappa|`` along the path (1/m), exact per segment.

        Returns
        -------
        float
            At least ``max_abs_kappa`` (which samples each segment).
        """
        return max(sg.peak_abs_kappa() for sg in self.segments)

    def max_abs_dkappa(self) -> float:
        """Largest ``|d kappa / ds|`` along the path (1/m^2), exact per segment.

        Returns
        -------
        float
            The sharpness the path asks of the ship.
        """
        return max(sg.peak_abs_dkappa() for sg in self.segments)

    def cost(self) -> float:
        """``J = 1/2 int kappa^2 ds`` over the whole path (9).

        Returns
        -------
        float
            The cost (1/m), in closed form per segment.
        """
        return float(sum(sg.cost() for sg in self.segments))

    @property
    def targets_s(self) -> tuple:
        """Arc lengths of the target poses."""
        return tuple(j.s for j in self.joints if j.kind == "target")

    # ------------------------------------------------------------------
    # projection
    # ------------------------------------------------------------------
    def project(self, x: float, y: float, s_guess: float | None = None, window: float = 50.0) -> float:
        """Arc length of the path point nearest to ``(x, y)``.

        Without ``s_guess``: the nearest knots of the position table (spacing
        <= 10 m) pick candidates, each refined by Newton on
        ``d/ds |P(s) - q|^2 / 2 = 0``. With ``s_guess``: a local Newton /
        golden-section search in ``[s_guess - window, s_guess + window]``,
        cheap enough for every time step.

        Parameters
        ----------
        x, y : float
            The point (m).
        s_guess : float, optional
            Arc length to search around (m), clamped to ``[0, length]``.
        window : float
            Half-width of the local search (m), ``> 0``.

        Returns
        -------
        float
            Arc length (m) in ``[0, length]``.

        Raises
        ------
        ValueError
            If the point, ``s_guess`` or ``window`` is not finite (named in the message).
        """
        x = check_real("x", x, label=_ARG_PROJECT)
        y = check_real("y", y, label=_ARG_PROJECT)
        if s_guess is not None:
            s_guess = check_real("s_guess", s_guess, label=_ARG_PROJECT)
            window = check_real("window", window, low=0.0, low_open=True, label=_ARG_PROJECT)
            s_guess = min(max(s_guess, 0.0), self.length)
            lo = max(0.0, s_guess - window)
            hi = min(self.length, s_guess + window)
            return self._refine(x, y, s_guess, lo, hi)
        knot_s = self._table.knot_s
        d2 = (self._table.knot_x - x) ** 2 + (self._table.knot_y - y) ** 2
        n = d2.size
        left = np.concatenate([[np.inf], d2[:-1]])
        right = np.concatenate([d2[1:], [np.inf]])
        cand = np.flatnonzero((d2 <= left) & (d2 <= right))
        cand = cand[np.argsort(d2[cand])][:4]
        best_s, best_d = 0.0, math.inf
        for c in cand:
            lo = knot_s[max(c - 2, 0)]
            hi = knot_s[min(c + 2, n - 1)]
            s = self._refine(x, y, float(knot_s[c]), float(lo), float(hi))
            px, py, _, _ = self._evaluate_scalar(s)
            dd = (px - x) ** 2 + (py - y) ** 2
            if dd < best_d:
                best_s, best_d = s, dd
        return best_s

    def _refine(self, x, y, s, lo, hi):
        for _ in range(30):
            px, py, th, ka = self._evaluate_scalar(s)
            c, sn = math.cos(th), math.sin(th)
            ex, ey = px - x, py - y
            f = ex * c + ey * sn
            fp = 1.0 + ka * (ey * c - ex * sn)
            if fp < 0.2:
                return self._golden(x, y, lo, hi)
            s_new = min(max(s - f / fp, lo), hi)
            if abs(s_new - s) < 1e-10:
                return s_new
            s = s_new
        return self._golden(x, y, lo, hi)

    def _golden(self, x, y, lo, hi):
        g = 0.5 * (math.sqrt(5.0) - 1.0)

        def dist2(s):
            px, py, _, _ = self._evaluate_scalar(s)
            return (px - x) ** 2 + (py - y) ** 2

        a, b = lo, hi
        c, d = b - g * (b - a), a + g * (b - a)
        fc, fd = dist2(c), dist2(d)
        while b - a > 1e-9 * max(1.0, self.length):
            if fc < fd:
                b, d, fd = d, c, fc
                c = b - g * (b - a)
                fc = dist2(c)
            else:
                a, c, fc = c, d, fd
                d = a + g * (b - a)
                fd = dist2(d)
        cands = [(dist2(lo), lo), (dist2(hi), hi), (dist2(0.5 * (a + b)), 0.5 * (a + b))]
        return min(cands)[1]

    # ------------------------------------------------------------------
    # editing
    # ------------------------------------------------------------------
    def truncated(self, s0: float, s1: float) -> "ReferencePath":
        """The sub-path from ``s0`` to ``s1``, re-origined so it starts at ``s = 0``.

        Joints inside are kept; a cut that is not at an existing joint becomes
        a joint of kind ``"end"``. Legs are clipped to the range.

        Parameters
        ----------
        s0, s1 : float
            The range (m), ``0 <= s0 < s1 <= length``.

        Returns
        -------
        ReferencePath

        Raises
        ------
        ValueError
            A non-finite or out-of-order range.
        """
        s0 = float(s0)
        s1 = float(s1)
        if not (math.isfinite(s0) and math.isfinite(s1)):
            raise ValueError(f"truncated: s0, s1 must be finite, got {s0!r}, {s1!r}")
        if not (0.0 <= s0 < s1 <= self.length):
            raise ValueError(
                f"truncated: need 0 <= s0 < s1 <= length={self.length:.6g}, got s0={s0!r}, s1={s1!r}"
            )
        # A joint within rounding of a cut is that joint (arc lengths are sums of segment
        # lengths): the cut moves onto it, so no sliver of a segment or leg is left beside it.
        eps = 1e-9 * max(1.0, self.length)
        first = [j for j in self.joints if abs(j.s - s0) <= eps]
        last = [j for j in self.joints if abs(j.s - s1) <= eps]
        s0 = first[0].s if first else s0
        s1 = last[0].s if last else s1
        segs = []
        for i, sg in enumerate(self.segments):
            a_ = self._table.starts[i]
            b_ = a_ + sg.length
            lo, hi = max(s0, a_), min(s1, b_)
            if hi - lo <= 0.0 or (hi - lo <= eps and (lo > a_ or hi < b_)):
                continue  # outside the range, or a sliver of a segment that a cut grazes
            px, py, _, _ = self._evaluate_scalar(lo) if lo > a_ else (sg.x0, sg.y0, 0, 0)
            segs.append(sg.shifted(lo - a_, hi - a_, px, py) if (lo > a_ or hi < b_) else sg)
        joints = [(first[0] if first else self._joint_at(s0, "end"))._replace(s=0.0)]
        joints += [j._replace(s=j.s - s0) for j in self.joints if s0 + eps < j.s < s1 - eps]
        joints.append((last[0] if last else self._joint_at(s1, "end"))._replace(s=s1 - s0))
        legs = []
        for lg in self.legs:
            lo, hi = max(s0, lg.s_start), min(s1, lg.s_end)
            if hi - lo > eps:
                legs.append(Leg(len(legs), lo - s0, hi - s0))
        return ReferencePath(segs, joints, legs)

    def _joint_at(self, s, kind):
        x, y, th, ka = self._evaluate_scalar(s)
        return Joint(float(s), x, y, th, ka, kind)

    # ------------------------------------------------------------------
    # flat form (for compiled or fused right-hand sides)
    # ------------------------------------------------------------------
    def as_arrays(self) -> tuple:
        """The path as plain arrays, the arguments of ``path_table.evaluate_flat`` after ``s``.

        Returns
        -------
        tuple
            ``(length, seg_s0, theta0, h, nint, koff, theta_coef, kappa_coef,
            knot_x, knot_y)``: floats, 1-D float/int arrays and two 2-D
            coefficient arrays (row = segment, column = power of the local
            arc length). Nothing but numbers, so a compiler (e.g. numba) can
            take ``evaluate_flat`` as it is.
        """
        return self._table.as_arrays()

    # ------------------------------------------------------------------
    # drawing
    # ------------------------------------------------------------------
    def plot(self, ax=None, ds: float = 2.0, show_joints: bool = True, **kwargs):
        """Draw the path (x east, y north) on ``ax`` (a new axes if None).

        Targets are drawn as circles with heading arrows, segment junctions
        as small dots.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw.
        ds : float
            Sampling step (m).
        show_joints : bool
            Draw targets and junctions.
        **kwargs
            Passed to ``ax.plot`` for the path line.

        Returns
        -------
        matplotlib.axes.Axes
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        _, x, y, _, _ = self.sample(ds)
        kwargs.setdefault("color", "tab:green")
        kwargs.setdefault("label", "planned path")
        ax.plot(x, y, **kwargs)
        if show_joints:
            tj = [j for j in self.joints if j.kind == "target"]
            jj = [j for j in self.joints if j.kind != "target"]
            if jj:
                ax.plot([j.x for j in jj], [j.y for j in jj], ".", color="0.4", ms=4, label="joints")
            arrow = 0.04 * max(np.ptp(x), np.ptp(y), 1.0)
            ax.plot([j.x for j in tj], [j.y for j in tj], "o", mfc="none", mec="tab:red", ms=9, label="targets")
            ax.quiver(
                [j.x for j in tj], [j.y for j in tj],
                [arrow * math.cos(j.theta) for j in tj], [arrow * math.sin(j.theta) for j in tj],
                angles="xy", scale_units="xy", scale=1.0, color="tab:blue", width=0.004,
            )
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        return ax

    def __repr__(self):
        kinds = ",".join(sg.kind[0] for sg in self.segments)
        return (f"ReferencePath(length={self.length:.6g} m, segments={len(self.segments)} [{kinds}], "
                f"legs={len(self.legs)})")


def _finite_array(name, s):
    """``s`` as a float array, or ``ValueError`` naming the first non-finite value."""
    raw = np.asarray(s)
    if raw.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be a real number or an array of them, got {s!r}")
    arr = raw.astype(float, copy=False)
    if not np.all(np.isfinite(arr)):
        bad = arr.ravel()[~np.isfinite(arr.ravel())][0]
        where = "" if arr.ndim == 0 else f" (first bad value {bad!r})"
        raise ValueError(f"{name} must be finite, got {s!r}{where}" if arr.size < 8 else
                         f"{name} must be finite: {int(np.sum(~np.isfinite(arr)))} non-finite value(s){where}")
    return arr


def _junction_error(end, start, tol_pos, tol_theta, tol_kappa):
    """Return ``(message, turns)``; message is None when the junction is G2."""
    gap = math.hypot(end[0] - start[0], end[1] - start[1])
    dth = start[2] - end[2]
    turns = round(dth / (2.0 * math.pi))
    dth_res = dth - 2.0 * math.pi * turns
    dk = start[3] - end[3]
    problems = []
    if not gap <= tol_pos:
        problems.append(f"position gap {gap:.3g} m > {tol_pos:g}")
    if not abs(dth_res) <= tol_theta:
        problems.append(f"heading jump {dth_res:.3g} rad > {tol_theta:g}")
    if not abs(dk) <= tol_kappa:
        problems.append(f"curvature jump {dk:.3g} 1/m > {tol_kappa:g}")
    return ("; ".join(problems) or None), turns


def _unwrap_headings(segs):
    """Shift each segment's heading by whole turns onto its predecessor's end heading."""
    out = [segs[0]]
    for sg in segs[1:]:
        prev = out[-1]
        turns = round((sg.theta0 - prev.theta(prev.length)) / (2.0 * math.pi))
        if turns:
            sg = Segment(sg.x0, sg.y0, sg.theta0 - 2.0 * math.pi * turns, sg.a, sg.length, sg.kind)
        out.append(sg)
    return out


def concatenate(
    paths: Sequence[ReferencePath],
    tol_pos: float = TOL_POS,
    tol_theta: float = TOL_THETA,
    tol_kappa: float = TOL_KAPPA,
) -> ReferencePath:
    """Join paths end to start into one ``ReferencePath``.

    Each junction must be G2 within the tolerances (headings may differ by
    whole turns: later paths are unwrapped onto the first). Otherwise a
    ``ValueError`` names the junction and what jumps there.

    Targets and legs stay the user's: a junction is a target only when
    *both* sides have a target there (two planned paths sharing a pose); a
    cut made by ``ReferencePath.truncated``, or the end of a detour
    built from bare segments, is a plain ``"joint"``, and the two legs that
    meet at such a junction are merged into one. So splicing a detour into
    a planned path keeps one target per pose and one leg per pair of
    consecutive poses.

    Parameters
    ----------
    paths : sequence of ReferencePath
        At least one.
    tol_pos, tol_theta, tol_kappa : float
        Junction tolerances (m, rad, 1/m), ``> 0``.

    Returns
    -------
    ReferencePath

    Raises
    ------
    ValueError
        No paths, a non-path, a bad tolerance, or a junction that is not G2.
    """
    paths = list(paths)
    if not paths:
        raise ValueError("concatenate: need at least one path")
    for k, p in enumerate(paths):
        if not isinstance(p, ReferencePath):
            raise ValueError(f"concatenate: paths[{k}] is not a ReferencePath: {type(p).__name__}")
    tol_pos = check_real("tol_pos", tol_pos, low=0.0, low_open=True, label="concatenate: option")
    tol_theta = check_real("tol_theta", tol_theta, low=0.0, low_open=True, label="concatenate: option")
    tol_kappa = check_real("tol_kappa", tol_kappa, low=0.0, low_open=True, label="concatenate: option")
    segs = list(paths[0].segments)
    joints = list(paths[0].joints)
    legs = list(paths[0].legs)
    offset = paths[0].length
    for k in range(1, len(paths)):
        prev_end = segs[-1].end_state()
        nxt = paths[k]
        msg, turns = _junction_error(prev_end, nxt.segments[0].start_state(), tol_pos, tol_theta, tol_kappa)
        if msg:
            raise ValueError(
                f"concatenate: junction {k - 1} (end of path {k - 1} -> start of path {k}) "
                f"at ({prev_end[0]:.6g}, {prev_end[1]:.6g}) is not G2: {msg}"
            )
        shift = -2.0 * math.pi * turns
        for sg in nxt.segments:
            segs.append(Segment(sg.x0, sg.y0, sg.theta0 + shift, sg.a, sg.length, sg.kind))
        at_target = False
        for j in nxt.joints:
            if j.s == 0.0 and joints and abs(joints[-1].s - offset) < 1e-9:
                # One joint for the shared junction: a target only if both sides say so
                # (a cut or a detour's end is not one of the user's poses).
                at_target = joints[-1].kind == "target" and j.kind == "target"
                joints[-1] = joints[-1]._replace(kind="target" if at_target else "joint")
                continue
            joints.append(j._replace(s=j.s + offset, theta=j.theta + shift))
        nxt_legs = [Leg(0, lg.s_start + offset, lg.s_end + offset) for lg in nxt.legs]
        if (not at_target and legs and nxt_legs and abs(legs[-1].s_end - offset) < 1e-9
                and abs(nxt_legs[0].s_start - offset) < 1e-9):
            # the leg goes on through a junction that is not a target: one leg
            legs[-1] = legs[-1]._replace(s_end=nxt_legs.pop(0).s_end)
        for lg in nxt_legs:
            legs.append(Leg(len(legs), lg.s_start, lg.s_end))
        offset += nxt.length
    return ReferencePath(segs, joints, legs)
