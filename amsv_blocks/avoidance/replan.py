"""The local replanner: lattice + A* + QP + G2 refit, spliced into the reference path.

One replan (:meth:`LocalReplanner.replan`) of a window ``[s_start, s_end]``
of the current reference path:

1. GetEndPoint (:func:`~amsv_blocks.avoidance.lattice.end_station`): the end
   vertex on the path beyond the obstacles;
2. the lattice and its obstacle costs
   (:func:`~amsv_blocks.avoidance.lattice.build_lattice`);
3. A* (:func:`~amsv_blocks.avoidance.astar.lattice_astar`): the rough path;
4. the QP smoother (:class:`~amsv_blocks.avoidance.smoother.PathSmoother`);
5. the refit (:func:`refit_direct`): a heading spline ``theta(sigma)``
   fitted to the smoothed points with the start and end states as exact
   constraints, cut into polynomial-curvature segments, so the detour is
   G2 by construction; if that fit fails, :func:`refit_g2` joins knots
   every ``refit_spacing`` metres (position, heading and curvature estimated
   from the smoothed points) by cubic spirals
   (:func:`~amsv_blocks.planning.solve_spiral`). Either way the first and
   last states are the reference path's own states where the detour
   leaves and rejoins it, so
6. the splice ``path[0, s_start] + detour + path[s_end, L]`` is G2 at both
   junctions (checked by :func:`~amsv_blocks.planning.concatenate`) and is
   *identical* to the old path up to ``s_start``: a ship at ``s < s_start``
   keeps its path parameter, and ``gamma_p`` does not jump at the switch.
7. the spliced detour is checked densely against ``D_safe``; if the refit
   cut a corner the knots are halved and the refit repeated, then
   ``refit_failed`` is raised.

:func:`plan_around` applies the replanner to every conflict of a whole
path (the built-in maps); :func:`run_online` is the segmented closed-loop
simulation with obstacles revealed by a sensor range.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from amsv_blocks.avoidance import lattice as _lattice
from amsv_blocks.avoidance import smoother as _smoother
from amsv_blocks.avoidance.astar import AStarResult, lattice_astar
from amsv_blocks.avoidance.obstacles import AvoidanceError
from amsv_blocks.utils import check_positive, merge_params

__all__ = [
    "DEFAULT_PARAMS",
    "ReplanResult",
    "LocalReplanner",
    "refit_direct",
    "refit_g2",
    "splice",
    "path_clearance",
    "check_targets",
    "plan_around",
    "plan_on_map",
    "OnlineResult",
    "run_online",
]

#: Replanner parameters: the lattice's, the smoother's and the refit's.
DEFAULT_PARAMS = {
    **_lattice.DEFAULT_PARAMS,
    **_smoother.DEFAULT_PARAMS,
    "refit_spacing": 120.0,  # m, knot spacing of the heading-spline refit (halved while the check fails)
    "refit_check_step": 2.0,  # m, sampling step of the final clearance check
    "refit_margin_stations": 3,  # -, stations kept in the refit before / after the offsets leave 0
    "approach_length": 250.0,  # m, a window starts this far before the first conflict (at least)
    "t_approach": 60.0,  # s, ... or U t_approach if longer
}


def _split(params):
    p = merge_params(DEFAULT_PARAMS, params, "replan")
    lat = {k: p[k] for k in _lattice.DEFAULT_PARAMS}
    smo = {k: p[k] for k in _smoother.DEFAULT_PARAMS}
    check_positive("refit_spacing", p["refit_spacing"])
    check_positive("refit_check_step", p["refit_check_step"])
    check_positive("approach_length", p["approach_length"])
    check_positive("t_approach", p["t_approach"], allow_zero=True)
    return p, lat, smo


@dataclass
class ReplanResult:
    """One replan.

    Attributes
    ----------
    path : ReferencePath
        The spliced path (same as the old one on ``[0, s_start]``).
    s_start : float
        Splice point (m), where the detour leaves the old path (at or after
        the window's start: the refit covers only the stations where the
        rough path leaves the reference, plus ``refit_margin_stations``).
    s_end_old : float
        Where the detour rejoins the old path, in the old path's arc length (m).
    s_end_new : float
        The same point in the new path's arc length (m).
    detour : ReferencePath
        The detour alone.
    rough : AStarResult
    smooth : SmoothResult
    n_vertices : int
        Lattice vertices.
    min_clearance : float
        Smallest clearance of the detour (m), sampled every ``refit_check_step``.
    max_kappa : float
        Largest ``|kappa|`` of the detour (1/m): the turn the ship must make.
    timings_ms : dict
        ``lattice``, ``astar``, ``qp``, ``refit``; ``replan`` (their sum),
        ``splice`` (building the spliced ReferencePath) and ``total`` (ms).
    """

    path: object
    s_start: float
    s_end_old: float
    s_end_new: float
    detour: object
    rough: AStarResult
    smooth: object
    n_vertices: int
    min_clearance: float
    max_kappa: float
    timings_ms: dict = field(default_factory=dict)


def _knot_states(x, y, every: int):
    """Heading and curvature at every ``every``-th smoothed point (interior knots)."""
    ds = np.hypot(np.diff(x), np.diff(y))
    s = np.r_[0.0, np.cumsum(ds)]
    th = np.unwrap(np.arctan2(np.gradient(y, s), np.gradient(x, s)))
    kap = np.gradient(th, s)
    # light three-point average: curvature from second differences is the noisiest estimate
    kap = np.convolve(np.r_[kap[0], kap, kap[-1]], [0.25, 0.5, 0.25], mode="valid")
    n = x.size
    m = max(1, (n - 1) // max(1, int(round((n - 1) / every))))
    idx = list(range(m, n - 1 - m // 2, m))
    return [(float(x[i]), float(y[i]), float(th[i]), float(kap[i])) for i in idx]


def refit_g2(x, y, start_state, end_state, knot_every: int):
    """Join smoothed points by cubic spirals through knots: a G2 ReferencePath.

    Parameters
    ----------
    x, y : array_like
        Smoothed points, ``x[0], y[0]`` at the start state, the last at the end state.
    start_state, end_state : array_like
        ``[x, y, theta, kappa]`` of the reference path at the two ends; used
        as the first and last knots exactly (heading unwrapped onto the detour).
    knot_every : int
        Knot spacing in points.

    Raises
    ------
    AvoidanceError
        ``refit_failed`` if a spiral between knots has no solution.
    """
    from amsv_blocks.planning import ReferencePath, SpiralError, solve_spiral

    x = np.asarray(x, float)
    y = np.asarray(y, float)
    interior = _knot_states(x, y, knot_every)
    start = [float(v) for v in start_state]
    end = [float(v) for v in end_state]
    knots = [start] + [list(k) for k in interior] + [end]
    # unwrap headings along the knots so each spiral turns the short way
    for a, b in zip(knots[:-1], knots[1:]):
        b[2] = a[2] + math.remainder(b[2] - a[2], 2.0 * math.pi)
    segs = []
    for k, (a, b) in enumerate(zip(knots[:-1], knots[1:])):
        try:
            segs.append(solve_spiral(a, b, wrap=False, label=f"refit knot {k}"))
        except SpiralError as exc:
            raise AvoidanceError("refit_failed", str(exc)) from exc
    return ReferencePath.from_segments(segs)


def refit_direct(x, y, start_state, end_state, knot_spacing: float, tol: float = 1e-9, max_iter: int = 10):
    """G2 refit without a boundary-value solve per piece: a constrained heading spline.

    The heading along the smoothed points is fitted by a quartic B-spline
    ``theta(sigma)`` (knots every ``knot_spacing`` metres of arc length) in
    least squares, subject to ``theta`` and ``theta' = kappa`` equal to the
    start and end states (linear constraints) and to the end position
    ``int_0^L [cos theta, sin theta] dsigma = p_end - p_start`` (two
    nonlinear constraints, enforced by Gauss-Newton on their linearisation
    with Gauss-Legendre quadrature, to ``tol`` metres). Between knots the
    curvature ``theta'`` is a cubic polynomial: each knot interval is one
    cubic spiral :class:`~amsv_blocks.planning.Segment` (``kappa(s) = a0 +
    a1 s + a2 s^2 + a3 s^3``, the form (8) of the planner)
    chained from the previous segment's end, so positions, headings and
    curvatures are continuous by construction, and the chain ends at the
    end state.

    Returns
    -------
    ReferencePath

    Raises
    ------
    AvoidanceError
        ``refit_failed`` if the constraints cannot be met to tolerance.
    """
    from scipy.interpolate import BSpline, PPoly

    from amsv_blocks.planning import ReferencePath, Segment

    x = np.asarray(x, float)
    y = np.asarray(y, float)
    xa, ya, tha, ka = (float(v) for v in start_state)
    xb, yb, thb, kb = (float(v) for v in end_state)
    sig = np.r_[0.0, np.cumsum(np.hypot(np.diff(x), np.diff(y)))]
    L = float(sig[-1])
    th = np.unwrap(np.arctan2(np.gradient(y, sig), np.gradient(x, sig)))
    th += 2.0 * math.pi * round((tha - th[0]) / (2.0 * math.pi))
    thb = th[-1] + math.remainder(thb - th[-1], 2.0 * math.pi)
    n_int = max(4, int(math.ceil(L / knot_spacing)))
    kn = np.linspace(0.0, L, n_int + 1)
    # quartic heading spline: the curvature is a cubic polynomial on each
    # knot interval, i.e. every piece is a cubic spiral as in (8)
    deg = 4
    t = np.r_[[0.0] * deg, kn, [L] * deg]
    n = t.size - deg - 1
    basis = BSpline(t, np.eye(n), deg)
    dbasis = basis.derivative()
    M = basis(sig)
    C_lin = np.vstack([basis(np.array([0.0, L])), dbasis(np.array([0.0, L]))])
    d_lin = np.array([tha, thb, ka, kb])
    gq, gw = np.polynomial.legendre.leggauss(8)
    a_, b_ = kn[:-1, None], kn[1:, None]
    q = (0.5 * (a_ + b_) + 0.5 * (b_ - a_) * gq[None, :]).ravel()
    w = (0.5 * (b_ - a_) * gw[None, :]).ravel()
    Nq = basis(q)
    H = M.T @ M
    rhs = M.T @ th

    def kkt(C, d):
        m = C.shape[0]
        K = np.zeros((n + m, n + m))
        K[:n, :n] = 2.0 * H
        K[:n, n:] = C.T
        K[n:, :n] = C
        sol = np.linalg.solve(K, np.r_[2.0 * rhs, d])
        return sol[:n]

    c = kkt(C_lin, d_lin)
    gap = math.inf
    for _ in range(max_iter):
        thq = Nq @ c
        gx = float(w @ np.cos(thq)) - (xb - xa)
        gy = float(w @ np.sin(thq)) - (yb - ya)
        gap = math.hypot(gx, gy)
        if gap < tol:
            break
        Jx = -(w * np.sin(thq)) @ Nq
        Jy = (w * np.cos(thq)) @ Nq
        C = np.vstack([C_lin, Jx, Jy])
        d = np.r_[d_lin, Jx @ c - gx, Jy @ c - gy]
        try:
            c = kkt(C, d)
        except np.linalg.LinAlgError as exc:
            raise AvoidanceError("refit_failed", f"heading-spline refit is singular: {exc}") from exc
    if not gap < tol:
        raise AvoidanceError("refit_failed", f"heading-spline refit misses the rejoin point by {gap:.3g} m")
    spline = BSpline(t, c, deg)
    pp = PPoly.from_spline(spline.derivative())
    # knot positions by the same Gauss-Legendre rule (exact to ~1e-12 m on these smooth pieces)
    thq = (Nq @ c).reshape(n_int, -1)
    wq = w.reshape(n_int, -1)
    kx = xa + np.r_[0.0, np.cumsum((wq * np.cos(thq)).sum(axis=1))]
    ky = ya + np.r_[0.0, np.cumsum((wq * np.sin(thq)).sum(axis=1))]
    kth = spline(kn)
    kth[0] = tha
    segs = []
    for k in range(pp.x.size - 1):
        lo, hi = float(pp.x[k]), float(pp.x[k + 1])
        if hi - lo <= 0.0:
            continue
        i = len(segs)
        a = tuple(float(v) for v in pp.c[::-1, k])  # kappa = a0 + a1 u + a2 u^2 + a3 u^3
        segs.append(Segment(float(kx[i]), float(ky[i]), float(kth[i]), a, hi - lo, "spiral"))
    end_gap = math.hypot(kx[-1] - xb, ky[-1] - yb)
    if end_gap > 1e-7:
        raise AvoidanceError("refit_failed", f"heading-spline chain ends {end_gap:.3g} m from the rejoin point")
    return ReferencePath.from_segments(segs)


def splice(path, detour, s_start: float, s_end: float):
    """``path[0, s_start] + detour + path[s_end, L]`` as one ReferencePath (G2 checked)."""
    from amsv_blocks.planning import concatenate

    parts = []
    if s_start > 1e-9:
        parts.append(path.truncated(0.0, s_start))
    parts.append(detour)
    if s_end < path.length - 1e-9:
        parts.append(path.truncated(s_end, path.length))
    return concatenate(parts) if len(parts) > 1 else detour


def path_clearance(path, field, s0: float = 0.0, s1: float | None = None, step: float = 2.0):
    """Clearance (m) of a path sampled every ``step`` m on ``[s0, s1]``: ``(s, clearance)``."""
    s1 = path.length if s1 is None else s1
    n = max(2, int(math.ceil((s1 - s0) / step)) + 1)
    s = np.linspace(s0, s1, n)
    x, y, _, _ = path.evaluate(s)
    return s, field.clearance(np.asarray(x), np.asarray(y))


def check_targets(poses, field, d_safe: float):
    """Raise ``target_blocked`` / ``start_blocked`` if a pose lies closer than ``d_safe`` to an obstacle."""
    for k, pose in enumerate(poses):
        c = float(field.clearance(np.array([pose[0]]), np.array([pose[1]]))[0])
        if c < d_safe:
            which = "start" if k == 0 else ("goal" if k == len(poses) - 1 else f"target pose {k}")
            reason = "start_blocked" if k == 0 else "target_blocked"
            raise AvoidanceError(reason, f"{which} ({pose[0]:.1f}, {pose[1]:.1f}) is {c:.1f} m from an obstacle, "
                                 f"less than D_safe = {d_safe} m")


class LocalReplanner:
    """Lattice + A* + QP + refit, with one OSQP problem kept per window size.

    Parameters
    ----------
    params : dict, optional
        Overrides of :data:`DEFAULT_PARAMS`.
    """

    def __init__(self, params=None):
        self.params, self._lat_p, self._smo_p = _split(params)
        self.smoother = _smoother.PathSmoother(self._smo_p)

    @property
    def lattice_params(self) -> dict:
        """The lattice / A* part of the parameters (a copy)."""
        return dict(self._lat_p)

    @property
    def d_safe(self) -> float:
        """Safe distance (m)."""
        return float(self.params["D_safe"])

    def end_of_window(self, path, field, s_start: float, speed: float, s_limit: float | None = None):
        """GetEndPoint from ``s_start`` up to ``s_limit`` (default: the path's end), or None."""
        s_limit = path.length if s_limit is None else min(s_limit, path.length)
        return _lattice.end_station(path, field, s_start, s_limit, speed, self._lat_p)

    def replan(self, path, field, s_start: float, speed: float, s_end: float | None = None,
               s_limit: float | None = None) -> ReplanResult | None:
        """Replan the window starting at ``s_start``.

        Parameters
        ----------
        path : ReferencePath
            The current reference.
        field : obstacle field
            The obstacles known now (``clearance``, ``constraint_data``).
        s_start : float
            Splice point (m): the detour leaves the path here.
        speed : float
            Ship speed (m/s): station spacing and rejoin distance.
        s_end : float, optional
            End vertex (m); default GetEndPoint, moved on by the rejoin
            distance (up to ``s_limit``) while A* finds no path.
        s_limit : float, optional
            The end vertex may not lie beyond this (m), e.g. the next target pose.

        Returns
        -------
        ReplanResult or None
            None when the path is already clear from ``s_start`` on.
        """
        t0 = time.perf_counter()
        limit = path.length if s_limit is None else min(float(s_limit), path.length)
        extend = s_end is None
        if s_end is None:
            s_end = self.end_of_window(path, field, s_start, speed, limit)
            if s_end is None:
                return None
            s_end = min(s_end, limit)
        rejoin = max(self.params["rejoin_length"], speed * self.params["t_rejoin"])
        while True:
            lat = _lattice.build_lattice(path, field, s_start, s_end, speed, self._lat_p)
            t1 = time.perf_counter()
            try:
                rough = lattice_astar(lat)
                break
            except AvoidanceError:
                # a wide detour may need more room to rejoin: move the end vertex on
                if not extend or s_end >= limit - 1e-9:
                    raise
                s_end = min(s_end + rejoin, limit)
        t2 = time.perf_counter()
        sm = self.smoother.smooth(rough.x, rough.y, field, self.d_safe)
        t3 = time.perf_counter()
        # refit only where the detour leaves the reference (plus a margin of
        # stations for the smoothing to fade out); elsewhere the old path stays
        off = np.flatnonzero(rough.offsets != 0.0)
        margin = int(self.params["refit_margin_stations"])
        i_a = max(int(off[0]) - margin, 0) if off.size else 0
        i_b = min(int(off[-1]) + margin, lat.s.size - 1) if off.size else lat.s.size - 1
        s_a, s_b = float(lat.s[i_a]), float(lat.s[i_b])
        # smoothed points between the two stations, by arc length along the rough polyline
        seg = np.hypot(np.diff(sm.rx), np.diff(sm.ry))
        u = np.r_[0.0, np.cumsum(seg)]
        st = np.r_[0.0, np.cumsum(np.hypot(np.diff(rough.x), np.diff(rough.y)))]
        k_a = int(np.searchsorted(u, st[i_a] - 1e-9))
        k_b = int(np.searchsorted(u, st[i_b] + 1e-9, side="right")) - 1
        px, py = sm.x[k_a:k_b + 1], sm.y[k_a:k_b + 1]
        a_state = tuple(float(v) for v in path.evaluate(s_a))
        b_state = tuple(float(v) for v in path.evaluate(s_b))
        spacing = float(self.params["refit_spacing"])
        while True:
            try:
                detour = refit_direct(px, py, a_state, b_state, spacing)
            except AvoidanceError:
                # the spiral chain: one boundary-value problem per knot interval (slower, robust)
                every = max(2, int(round(spacing / self.params["qp_spacing"])))
                detour = refit_g2(px, py, a_state, b_state, every)
            _, c = path_clearance(detour, field, step=self.params["refit_check_step"])
            c_min = float(c.min())
            if c_min >= self.d_safe or spacing <= 2.0 * self.params["qp_spacing"]:
                break
            spacing = max(2.0 * self.params["qp_spacing"], 0.5 * spacing)
        if c_min < self.d_safe:
            raise AvoidanceError("refit_failed", f"the G2 refit of the detour comes {c_min:.2f} m from an obstacle, "
                                 f"less than D_safe = {self.d_safe} m")
        t4 = time.perf_counter()
        new_path = splice(path, detour, s_a, s_b)
        t5 = time.perf_counter()
        ms = lambda a, b: (b - a) * 1e3  # noqa: E731
        return ReplanResult(
            path=new_path, s_start=s_a, s_end_old=s_b, s_end_new=float(s_a + detour.length),
            detour=detour, rough=rough, smooth=sm, n_vertices=lat.n_vertices, min_clearance=c_min,
            max_kappa=float(detour.max_abs_kappa()),
            timings_ms={"lattice": ms(t0, t1), "astar": ms(t1, t2), "qp": ms(t2, t3), "refit": ms(t3, t4),
                        "replan": ms(t0, t4), "splice": ms(t4, t5), "total": ms(t0, t5)},
        )


def plan_around(path, field, speed: float, params=None, targets_s=None, replanner: LocalReplanner | None = None):
    """Replan every conflict of a whole path, window by window, never across a target pose.

    Parameters
    ----------
    path : ReferencePath
        The global path (e.g. from :func:`~amsv_blocks.planning.plan_path`).
    field : obstacle field
    speed : float
        Ship speed (m/s).
    params : dict, optional
        Replanner parameters (ignored when ``replanner`` is given).
    targets_s : sequence of float, optional
        Arc lengths of the target poses (default ``path.targets_s``): windows
        end at them, so the path still passes through every target pose.

    Returns
    -------
    path : ReferencePath
        The obstacle-free path.
    results : list of ReplanResult
    """
    rp = replanner or LocalReplanner(params)
    p = rp.params
    targets = sorted(getattr(path, "targets_s", ()) if targets_s is None else targets_s)
    approach = max(p["approach_length"], speed * p["t_approach"])
    results = []
    cursor = 0.0
    for _ in range(200):
        conflicts = _lattice.find_conflicts(path, field, cursor, path.length, rp.d_safe, 0.5 * p["lateral_step"])
        if conflicts.size == 0:
            return path, results
        s_c = float(conflicts[0])
        before = [t for t in targets if t <= s_c + 1e-9]
        s_start = max(cursor, s_c - approach, before[-1] if before else 0.0)
        after = [t for t in targets if t > s_start + 1e-6]
        s_limit = after[0] if after else path.length
        res = rp.replan(path, field, s_start, speed, s_limit=s_limit)
        if res is None:  # conflict beyond the limit only; move on
            cursor = s_limit
            continue
        shift = res.s_end_new - res.s_end_old
        targets = [t + shift if t >= res.s_end_old - 1e-9 else t for t in targets]
        path = res.path
        results.append(res)
        cursor = res.s_end_new
    raise AvoidanceError("channel_blocked", "more than 200 avoidance windows: the path keeps meeting obstacles")


def plan_on_map(scenario, speed: float = 3.0, params=None, K: float | None = None):
    """Plan a built-in map scenario: global spiral path through the poses, then avoidance.

    Checks first that no pose is closer than ``D_safe`` to land
    (``start_blocked`` / ``target_blocked``) and that the goal is reachable
    through water with that clearance (``start_enclosed``).

    Returns
    -------
    path : ReferencePath
    results : list of ReplanResult
    """
    from amsv_blocks.planning import plan_path

    rp = LocalReplanner(params)
    occ = scenario.map
    check_targets(scenario.poses, occ, rp.d_safe)
    connected = getattr(occ, "connected", None)
    if connected is not None:
        for k, pose in enumerate(scenario.poses[1:], start=1):
            if not connected(scenario.start, pose, rp.d_safe):
                raise AvoidanceError("start_enclosed", f"the start ({scenario.start[0]:.0f}, {scenario.start[1]:.0f}) "
                                     f"is enclosed: pose {k} cannot be reached with clearance D_safe = {rp.d_safe} m")
    global_path = plan_path(np.array(scenario.poses)) if K is None else plan_path(np.array(scenario.poses), K=K)
    return plan_around(global_path, occ, speed, replanner=rp)


@dataclass
class OnlineResult:
    """A segmented closed-loop run with online replanning.

    Attributes
    ----------
    t : ndarray
        Time grid (s).
    signals : dict
        Output name -> array over ``t``, segments joined.
    path : ReferencePath
        The reference at the end of the run (every splice applied).
    events : list of dict
        One per replan: ``t`` (s), ``s_ship`` (m), ``revealed`` (obstacle
        names), ``result`` (:class:`ReplanResult`), ``gamma_p_jump`` (rad,
        the change of ``gamma_p`` at the ship's ``s`` across the switch).
    known : ObstacleSet
        Obstacles revealed by the end.
    """

    t: np.ndarray
    signals: dict
    path: object
    events: list
    known: object

    def __getitem__(self, name):
        return self.signals[name]


def run_online(build, path, obstacles, T, U, X0, *, speed: float, sensor_range: float = 500.0,
               check_every_s: float = 5.0, lead_length: float = 60.0, t_lead: float = 20.0,
               replanner: LocalReplanner | None = None, divergence=None) -> OnlineResult:
    """Simulate a closed loop in segments, revealing obstacles and replanning on the way.

    The run is cut every ``check_every_s`` seconds (on the grid ``T``). At
    each cut the obstacles whose nearest point is within ``sensor_range`` of
    the ship are revealed; when that adds one, the path is replanned around
    every known obstacle from the splice point ``s_ship + max(lead_length,
    U t_lead)`` ahead of the ship, the loop is rebuilt with the spliced path
    and the simulation continues from the final state. The spliced path is
    identical to the old one up to the splice point, so the reference
    state ``s`` carries over and ``gamma_p`` does not jump. A fixed-step
    RK4 run cut into segments on the same grid is the same run.

    Parameters
    ----------
    build : callable
        ``build(path) -> control.InterconnectedSystem``, a closed loop with
        outputs ``x``, ``y``, ``s``, ``gamma_p`` (e.g. ``lambda p:
        systems.loops.build_loop("ft-eso-los", p, params)``).
    path : ReferencePath
        The global reference at the start.
    obstacles : ObstacleSet
        All obstacles (the sensor reveals them).
    T : array_like
        Uniform time grid (s).
    U : dict
        Inputs by name, each a scalar or an array over ``T``.
    X0 : dict or array_like
        Initial state.
    speed : float
        Ship speed used by the replanner (m/s).
    divergence : dict, optional
        Passed to :func:`amsv_blocks.simulate.simulate`.

    Raises
    ------
    AvoidanceError
        A replan found no safe path (the run stops there).
    """
    from amsv_blocks.avoidance.obstacles import ObstacleSet
    from amsv_blocks.simulate import simulate

    check_positive("sensor_range", sensor_range)
    check_positive("check_every_s", check_every_s)
    T = np.asarray(T, dtype=float)
    if T.ndim != 1 or T.size < 2:
        raise ValueError("T must be a 1-D time grid with at least two points")
    dt = float(T[1] - T[0])
    every = max(1, int(round(check_every_s / dt)))
    rp = replanner or LocalReplanner()
    lead = max(lead_length, speed * t_lead)
    known = ObstacleSet()
    loop = build(path)
    x0 = X0
    chunks: dict[str, list] = {}
    events = []
    k0 = 0
    n = T.size
    while k0 < n - 1:
        k1 = min(k0 + every, n - 1)
        Uk = {key: (val[k0:k1 + 1] if np.ndim(val) else val) for key, val in U.items()}
        resp = simulate(loop, T[k0:k1 + 1], U=Uk, X0=x0, divergence=divergence)
        first = 0 if k0 == 0 else 1  # the boundary sample belongs to the previous segment
        for name in loop.output_labels:
            chunks.setdefault(name, []).append(np.asarray(resp.outputs[name], dtype=float)[first:])
        x0 = np.asarray(resp.states, dtype=float).reshape(loop.nstates, -1)[:, -1]
        k0 = k1
        if k0 >= n - 1:
            break
        xs = float(chunks["x"][-1][-1])
        ys = float(chunks["y"][-1][-1])
        s_ship = float(chunks["s"][-1][-1])
        seen = obstacles.within(xs, ys, sensor_range)
        new = [ob for ob in seen if all(ob is not o for o in known)]
        if not new:
            continue
        known = known.union(ObstacleSet(new))
        s_splice = s_ship + lead
        if s_splice >= path.length - 1.0:
            continue
        res = rp.replan(path, known, s_splice, speed)
        event = {"t": float(T[k0]), "s_ship": s_ship, "revealed": [ob.name for ob in new], "result": res}
        if res is not None:
            g_old = float(path.evaluate(s_ship)[2])
            path = res.path
            event["gamma_p_jump"] = abs(float(path.evaluate(s_ship)[2]) - g_old)
            loop = build(path)
        events.append(event)
    signals = {name: np.concatenate(parts) for name, parts in chunks.items()}
    return OnlineResult(t=T[: next(iter(signals.values())).size], signals=signals, path=path, events=events,
                        known=known)
