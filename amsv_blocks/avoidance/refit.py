"""The G2 refit of a smoothed detour (step 5 of the local replanner).

The QP smoother (``smoother``) returns points; the
ship needs a path with continuous heading and curvature. Two refits turn the
points into a ``ReferencePath`` whose first and
last states are the reference path's own states where the detour leaves and
rejoins it, so the splice is G2 at both junctions:

``refit_direct``
    A quartic heading spline ``theta(sigma)`` fitted in least squares with
    the end states as exact constraints and the end position as a
    Gauss-Newton constraint; each knot interval is one cubic spiral of the
    form (8). One linear solve per Gauss-Newton step, no boundary-value
    problem per piece: the default.
``refit_g2``
    Cubic spirals (``solve_spiral``, the
    boundary-value problem (9)) between knots every few smoothed points,
    with heading and curvature estimated from the points: slower, used when
    the spline's constraints cannot be met.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import BSpline, PPoly

from amsv_blocks.avoidance.obstacles import AvoidanceError
from amsv_blocks.planning import ReferencePath, Segment, SpiralError, solve_spiral
from amsv_blocks.checks import check_int, check_real
from amsv_blocks.planning.spiral import as_state

__all__ = ["refit_direct", "refit_g2"]


def _points(x, y, who):
    """Smoothed points as two float arrays (at least 3 finite points), or ``ValueError``."""
    try:
        x = np.asarray(x, float).ravel()
        y = np.asarray(y, float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"{who}: x and y must be numeric arrays") from None
    if x.shape != y.shape or x.size < 3:
        raise ValueError(f"{who}: x and y must have the same length >= 3, got {x.size} and {y.size}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError(f"{who}: x and y must be finite")
    return x, y


def _state(name, value, who):
    try:
        return as_state(name, value)
    except ValueError as exc:
        raise ValueError(f"{who}: {exc}") from None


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
        Knot spacing in points, ``>= 1``.

    Returns
    -------
    ReferencePath
        Starts at ``start_state`` and ends at ``end_state``.

    Raises
    ------
    AvoidanceError
        ``refit_failed`` if a spiral between knots has no solution.
    ValueError
        Bad points, states or ``knot_every``.
    """
    who = "refit_g2"
    x, y = _points(x, y, who)
    knot_every = check_int("knot_every", knot_every, low=1, label=f"{who}: argument")
    start = [float(v) for v in _state("start_state", start_state, who)]
    end = [float(v) for v in _state("end_state", end_state, who)]
    interior = _knot_states(x, y, knot_every)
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
    cubic spiral ``Segment`` (``kappa(s) = a0 +
    a1 s + a2 s^2 + a3 s^3``, the form (8) of the planner)
    chained from the previous segment's end, so positions, headings and
    curvatures are continuous by construction, and the chain ends at the
    end state.

    Parameters
    ----------
    x, y : array_like
        Smoothed points (m), the first at the start state, the last at the end state.
    start_state, end_state : array_like
        ``[x, y, theta, kappa]`` of the reference path where the detour leaves and rejoins it.
    knot_spacing : float
        Knot spacing of the heading spline (m), ``> 0``.
    tol : float
        End-position tolerance (m), ``> 0``.
    max_iter : int
        Gauss-Newton iterations, ``>= 1``.

    Returns
    -------
    ReferencePath

    Raises
    ------
    AvoidanceError
        ``refit_failed`` if the constraints cannot be met to tolerance.
    ValueError
        Bad points, states or options.
    """
    who = "refit_direct"
    x, y = _points(x, y, who)
    knot_spacing = check_real("knot_spacing", knot_spacing, low=0.0, low_open=True, label=f"{who}: argument")
    tol = check_real("tol", tol, low=0.0, low_open=True, label=f"{who}: argument")
    max_iter = check_int("max_iter", max_iter, low=1, label=f"{who}: argument")
    xa, ya, tha, ka = (float(v) for v in _state("start_state", start_state, who))
    xb, yb, thb, kb = (float(v) for v in _state("end_state", end_state, who))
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


