"""The local replanner: lattice + A* + QP + G2 refit, spliced into the reference path.

One replan (``LocalReplanner.replan``) of a window ``[s_start, s_end]``
of the current reference path:

1. GetEndPoint (``end_station``): the end
   vertex on the path beyond the obstacles;
2. the lattice and its obstacle costs
   (``build_lattice``);
3. A* (``lattice_astar``): the rough path;
4. the QP smoother (``PathSmoother``);
5. the refit (``refit_direct``): a heading spline ``theta(sigma)``
   fitted to the smoothed points with the start and end states as exact
   constraints, cut into polynomial-curvature segments, so the detour is
   G2 by construction; if that fit fails,
   ``refit_g2`` joins knots
   every ``refit_spacing`` metres (position, heading and curvature estimated
   from the smoothed points) by cubic spirals
   (``solve_spiral``). Either way the first and
   last states are the reference path's own states where the detour
   leaves and rejoins it, so
6. the splice ``path[0, s_start] + detour + path[s_end, L]`` is G2 at both
   junctions (checked by ``concatenate``) and is
   *identical* to the old path up to ``s_start``: a ship at ``s < s_start``
   keeps its path parameter, and ``gamma_p`` does not jump at the switch.
7. the spliced detour is checked densely against ``D_safe``; if the refit
   cut a corner the knots are halved and the refit repeated, then
   ``refit_failed`` is raised.

The whole-route planners (``plan_around``, ``plan_on_map``) live in
``route``, the refit in
``refit``, the clearance checks in
``clearance``, and the closed loop with online
replanning (``run_online``) in ``amsv_blocks.systems.online``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from amsv_blocks.avoidance import lattice as _lattice
from amsv_blocks.avoidance import smoother as _smoother
from amsv_blocks.avoidance.astar import AStarResult, lattice_astar
from amsv_blocks.avoidance.clearance import path_clearance
from amsv_blocks.avoidance.obstacles import AvoidanceError
from amsv_blocks.avoidance.refit import refit_direct, refit_g2
from amsv_blocks.planning import ReferencePath, concatenate
from amsv_blocks.checks import check_params, check_real
from amsv_blocks.utils import merge_params

__all__ = [
    "DEFAULT_PARAMS",
    "SCHEMA",
    "validate_params",
    "ReplanResult",
    "LocalReplanner",
    "splice",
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


#: Type and range of the replanner's own options (the lattice's and the smoother's have theirs).
SCHEMA = {
    "refit_spacing": ("real", 0.0, None, True, False),
    "refit_check_step": ("real", 0.0, None, True, False),
    "refit_margin_stations": ("int", 0, None),
    "approach_length": ("real", 0.0, None, True, False),
    "t_approach": ("real", 0.0, None, False, False),
}


def _split(params):
    p = merge_params(DEFAULT_PARAMS, params, "replan")
    try:
        lat = _lattice.validate_params({k: p[k] for k in _lattice.DEFAULT_PARAMS})
        smo = _smoother.validate_params({k: p[k] for k in _smoother.DEFAULT_PARAMS})
    except ValueError as exc:
        raise ValueError(f"replan: {exc}") from None
    p = check_params(p, SCHEMA, "replan")
    p.update(lat)
    p.update(smo)
    return p, lat, smo


def validate_params(params=None) -> dict:
    """The replanner's options (lattice, smoother, refit) merged with the defaults and checked.

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        Every option, as float or int.

    Raises
    ------
    ValueError
        An unknown option (the known ones listed) or a bad value: the message
        names the option, its allowed range and the value given.
    """
    return _split(params)[0]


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


def splice(path, detour, s_start: float, s_end: float):
    """``path[0, s_start] + detour + path[s_end, L]`` as one ReferencePath (G2 checked).

    The targets and legs stay those of ``path``: the junctions are plain
    joints (see ``concatenate``), and the leg the
    detour lies on runs on through it.

    Parameters
    ----------
    path : ReferencePath
        The current reference.
    detour : ReferencePath
        Starts at ``path``'s state at ``s_start`` and ends at its state at ``s_end``.
    s_start, s_end : float
        Where the detour leaves and rejoins ``path`` (m), ``0 <= s_start < s_end <= path.length``.

    Returns
    -------
    ReferencePath

    Raises
    ------
    ValueError
        A bad range, or a junction that is not G2.
    """
    for name, p in (("path", path), ("detour", detour)):
        if not isinstance(p, ReferencePath):
            raise ValueError(f"splice: {name} must be a ReferencePath, got {type(p).__name__}")
    s_start = check_real("s_start", s_start, low=0.0, label="splice: argument")
    s_end = check_real("s_end", s_end, high=path.length, label="splice: argument")
    if not s_start < s_end:
        raise ValueError(f"splice: need s_start < s_end, got {s_start!r} and {s_end!r}")
    parts = []
    if s_start > 1e-9:
        parts.append(path.truncated(0.0, s_start))
    parts.append(detour)
    if s_end < path.length - 1e-9:
        parts.append(path.truncated(s_end, path.length))
    return concatenate(parts) if len(parts) > 1 else detour


class LocalReplanner:
    """Lattice + A* + QP + refit, with one OSQP problem kept per window size.

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.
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
        """GetEndPoint from ``s_start`` up to ``s_limit`` (default: the path's end), or None.

        Parameters
        ----------
        path : ReferencePath
            The current reference.
        field : ObstacleSet or OccupancyMap
            The obstacles.
        s_start : float
            Start of the window (m).
        speed : float
            Ship speed (m/s), ``>= 0``.
        s_limit : float, optional
            Search no further than this (m).

        Returns
        -------
        float or None
            The end vertex's arc length (m), None when nothing is in the way.
        """
        s_start, speed, s_limit = self._window_args(path, field, s_start, speed, s_limit)
        return _lattice.end_station(path, field, s_start, s_limit, speed, self._lat_p)

    @staticmethod
    def _window_args(path, field, s_start, speed, s_limit):
        arg = "replan: argument"
        if not isinstance(path, ReferencePath):
            raise ValueError(f"replan: path must be a ReferencePath, got {type(path).__name__}")
        if not callable(getattr(field, "clearance", None)):
            raise ValueError(f"replan: the obstacle field must have clearance(x, y), got {type(field).__name__}")
        s_start = check_real("s_start", s_start, low=0.0, high=path.length, high_open=True, label=arg)
        speed = check_real("speed", speed, low=0.0, label=arg)
        if s_limit is None:
            s_limit = path.length
        else:
            s_limit = min(check_real("s_limit", s_limit, low=s_start, low_open=True, label=arg), path.length)
        return s_start, speed, s_limit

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

        Raises
        ------
        AvoidanceError
            ``channel_blocked`` (the message gives the window, how far it
            could be moved on, and what to change), ``start_blocked``,
            ``target_blocked``, ``smoother_failed`` or ``refit_failed``.
        ValueError
            Bad arguments (named).
        """
        t0 = time.perf_counter()
        s_start, speed, limit = self._window_args(path, field, s_start, speed, s_limit)
        extend = s_end is None
        if s_end is None:
            s_end = _lattice.end_station(path, field, s_start, limit, speed, self._lat_p)
            if s_end is None:
                return None
            s_end = min(s_end, limit)
        else:
            s_end = check_real("s_end", s_end, low=s_start, low_open=True, high=path.length, label="replan: argument")
        rejoin = max(self.params["rejoin_length"], speed * self.params["t_rejoin"])
        while True:
            lat = _lattice.build_lattice(path, field, s_start, s_end, speed, self._lat_p)
            t1 = time.perf_counter()
            try:
                rough = lattice_astar(lat)
                break
            except AvoidanceError as exc:
                # a wide detour may need more room to rejoin: move the end vertex on
                if extend and s_end < limit - 1e-9:
                    s_end = min(s_end + rejoin, limit)
                    continue
                if exc.reason != "channel_blocked":
                    raise
                p = self.params
                if extend and limit < path.length - 1e-9:
                    why = (f"the window was moved on to s_limit = {limit:.1f} m and may not pass it "
                           f"(in plan_around that is the next target pose: a window never passes a waypoint, "
                           f"so the path still goes through every pose)")
                elif extend:
                    why = "the window was moved on to the end of the path"
                else:
                    why = "the window's end was given (s_end)"
                raise AvoidanceError(
                    "channel_blocked",
                    f"window [{s_start:.1f}, {s_end:.1f}] m: {exc.args[0].split(': ', 1)[1]}; {why}. "
                    f"To fix: widen the lattice (lateral_max = {p['lateral_max']:g} m), lower D_safe "
                    f"(= {p['D_safe']:g} m) or delta_max (edges up to {math.degrees(p['delta_max']):.0f} deg), "
                    f"start the window earlier, or move the next waypoint away from the obstacle",
                ) from exc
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

