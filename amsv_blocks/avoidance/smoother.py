"""The QP smoother of Section 3.2, solved with OSQP in offsets from the rough path.

The rough A* path is resampled every ``qp_spacing`` metres into points
``r_0 .. r_N``; the smoothed points are ``p_i = r_i + d_i`` and the QP is
solved for the offsets ``d_i`` (so OSQP's absolute tolerance is metres of
*offset*, not of coordinates around several kilometres)::

    cost1 = sum_{i=0}^{N-2} |p_i + p_{i+2} - 2 p_{i+1}|^2     smoothness
    cost2 = sum_{i=0}^{N}   |p_i - r_i|^2 = |d_i|^2           stay near the rough path
    cost3 = sum_{i=1}^{N}   |p_i - p_{i-1}|^2                 length / energy
    J     = w_smooth cost1 + w_dev cost2 + w_len cost3

Weights (the paper writes unit weights, which at a 10 m spacing smooth over
barely one point): ``w_smooth = 200`` makes the smoothing length about
``(w_smooth / w_dev)^(1/4) h ~ 38 m`` at ``h = 10 m``, enough to round the
10 m lateral steps of the lattice into turns the ship can follow;
``w_len = 2`` pulls the path taut without cutting towards obstacles (the
constraints stop it).

Clearance constraints, per point, with ``D' = D_safe + qp_margin``:

* for each of the ``qp_halfplanes`` nearest *convex* obstacles, the
  half-plane ``n . p_i >= n . c + D'`` (``c`` the obstacle's point nearest to
  ``r_i``, ``n`` the unit normal from ``c`` to ``r_i``): the obstacle lies
  behind its tangent line, so the half-plane keeps ``D'`` from it;
* a box ``|d_x|, |d_y| <= b_i``, ``b_i = min(qp_box_max, (c_res - D') / sqrt(2))``,
  ``c_res`` the clearance of ``r_i`` to every other obstacle (land of a map,
  non-convex polygons, farther circles): the box fits in the disc of radius
  ``c_res - D'`` around ``r_i``, and a distance field is 1-Lipschitz, so the
  box keeps ``D'`` from them. Where ``c_res < D'`` the box is zero and the
  point stays on the rough path, which A* kept at least ``D_safe`` away.
* the first and last ``qp_fixed_ends`` points are fixed (``d = 0``): they
  lie on the global reference path, where the new path must rejoin it.

``P`` depends only on ``N`` and the weights, and the constraint matrix has a
fixed sparsity pattern, so one OSQP problem is set up per ``N`` and later
solves only update ``q``, ``A``'s values, ``l`` and ``u``; OSQP then warm
starts from the previous solution. A status other than ``solved`` raises
``AvoidanceError``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sp

from amsv_blocks.avoidance.obstacles import AvoidanceError
from amsv_blocks.checks import check_params, check_real
from amsv_blocks.utils import merge_params

__all__ = ["DEFAULT_PARAMS", "SCHEMA", "validate_params", "SmoothResult", "PathSmoother", "resample_polyline", "smoothing_cost"]

DEFAULT_PARAMS = {
    "w_smooth": 200.0,  # -, weight of cost1 (second differences)
    "w_dev": 1.0,  # -, weight of cost2 (deviation from the rough path)
    "w_len": 2.0,  # -, weight of cost3 (first differences, length)
    "qp_spacing": 10.0,  # m, resampling step of the rough path
    "qp_margin": 2.0,  # m, extra clearance kept by the QP above D_safe (room for the refit)
    "qp_halfplanes": 2,  # -, half-planes per point (nearest convex obstacles)
    "qp_box_max": 200.0,  # m, largest offset of a point from the rough path
    "qp_fixed_ends": 3,  # -, points held on the reference path at each end
    "osqp_eps": 1e-6,  # -, OSQP absolute and relative tolerance (offsets in m)
    "osqp_max_iter": 20000,  # -, OSQP iteration limit
}


#: Type and range of each option: ("real", low, high, low_open, high_open) or ("int", low, high).
SCHEMA = {
    "w_smooth": ("real", 0.0, None, False, False),
    "w_dev": ("real", 0.0, None, True, False),  # > 0: it makes the QP strictly convex
    "w_len": ("real", 0.0, None, False, False),
    "qp_spacing": ("real", 0.0, None, True, False),
    "qp_margin": ("real", 0.0, None, False, False),
    "qp_halfplanes": ("int", 0, None),
    "qp_box_max": ("real", 0.0, None, True, False),
    "qp_fixed_ends": ("int", 1, None),
    "osqp_eps": ("real", 0.0, None, True, False),
    "osqp_max_iter": ("int", 1, None),
}


def _params(params):
    return check_params(merge_params(DEFAULT_PARAMS, params, "smoother"), SCHEMA, "smoother")


def validate_params(params=None) -> dict:
    """The smoother options merged with ``DEFAULT_PARAMS`` and checked.

    Parameters
    ----------
    params : dict, optional
        Overrides.

    Returns
    -------
    dict
        Every option, as float or int.

    Raises
    ------
    ValueError
        An unknown option (the known ones listed) or a bad value (the option named).
    """
    return _params(params)


def _polyline(x, y, who, n_min=2):
    try:
        x = np.asarray(x, float).ravel()
        y = np.asarray(y, float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"{who}: x and y must be numeric arrays") from None
    if x.shape != y.shape or x.size < n_min:
        raise ValueError(f"{who}: x and y must have the same length >= {n_min}, got {x.size} and {y.size}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError(f"{who}: x and y must be finite")
    return x, y


def resample_polyline(x, y, spacing: float):
    """Resample a polyline at (nearly) uniform arc length, keeping both ends.

    Parameters
    ----------
    x, y : array_like
        Polyline vertices (m), at least two, finite.
    spacing : float
        Target spacing (m), ``> 0``.

    Returns
    -------
    xs, ys : ndarray
        ``N + 1`` points, ``N = max(4, ceil(length / spacing))``.

    Raises
    ------
    ValueError
        Bad points or spacing.
    """
    spacing = check_real("spacing", spacing, low=0.0, low_open=True, label="resample_polyline: argument")
    x, y = _polyline(x, y, "resample_polyline")
    seg = np.hypot(np.diff(x), np.diff(y))
    s = np.r_[0.0, np.cumsum(seg)]
    n = max(4, int(math.ceil(s[-1] / spacing - 1e-9)))
    si = np.linspace(0.0, s[-1], n + 1)
    return np.interp(si, s, x), np.interp(si, s, y)


def _diff_matrix(n_pts: int, order: int) -> sp.csc_matrix:
    if order == 1:
        return sp.diags([-np.ones(n_pts - 1), np.ones(n_pts - 1)], [0, 1], shape=(n_pts - 1, n_pts), format="csc")
    return sp.diags([np.ones(n_pts - 2), -2.0 * np.ones(n_pts - 2), np.ones(n_pts - 2)], [0, 1, 2],
                    shape=(n_pts - 2, n_pts), format="csc")


def smoothing_cost(px, py, rx, ry, params=None) -> float:
    """``J = w_smooth cost1 + w_dev cost2 + w_len cost3`` of points ``p`` against rough points ``r``.

    Parameters
    ----------
    px, py : array_like
        Points (m).
    rx, ry : array_like
        Rough points (m), same length.
    params : dict, optional
        Smoother options (the weights).

    Returns
    -------
    float
    """
    p = _params(params)
    px, py, rx, ry = (np.asarray(a, float) for a in (px, py, rx, ry))
    c1 = np.sum((px[:-2] + px[2:] - 2 * px[1:-1]) ** 2 + (py[:-2] + py[2:] - 2 * py[1:-1]) ** 2)
    c2 = np.sum((px - rx) ** 2 + (py - ry) ** 2)
    c3 = np.sum(np.diff(px) ** 2 + np.diff(py) ** 2)
    return float(p["w_smooth"] * c1 + p["w_dev"] * c2 + p["w_len"] * c3)


@dataclass
class SmoothResult:
    """Smoothed points and solver information.

    Attributes
    ----------
    x, y : ndarray
        Smoothed points ``p_0 .. p_N`` (m).
    rx, ry : ndarray
        The resampled rough points ``r_0 .. r_N`` (m).
    cost, rough_cost : float
        ``J`` of the smoothed points and of the rough points.
    iterations : int
        OSQP iterations.
    solve_ms : float
        OSQP solve time (ms).
    max_violation : float
        Largest constraint violation (m), after the solve.
    """

    x: np.ndarray
    y: np.ndarray
    rx: np.ndarray
    ry: np.ndarray
    cost: float
    rough_cost: float
    iterations: int
    solve_ms: float
    max_violation: float


class _Problem:
    """One OSQP problem for ``N + 1`` points, reused across solves."""

    def __init__(self, n_pts: int, p: dict):
        self.n_pts = n_pts
        self.k = int(p["qp_halfplanes"])
        D2 = _diff_matrix(n_pts, 2)
        D1 = _diff_matrix(n_pts, 1)
        self.Q = (p["w_smooth"] * (D2.T @ D2) + p["w_len"] * (D1.T @ D1)).tocsc()
        H = (self.Q + p["w_dev"] * sp.identity(n_pts, format="csc")).tocsc()
        # variables interleaved [dx_0, dy_0, dx_1, ...]: P is banded
        P = sp.triu(sp.kron(2.0 * H, sp.identity(2), format="csc"), format="csc")
        k, n = self.k, n_pts
        rows_per = k + 2
        n_rows = n * rows_per
        # CSC by hand: column 2i (dx_i) has the k half-plane rows of point i then its x-box row,
        # column 2i+1 (dy_i) the same half-plane rows then its y-box row
        base = np.arange(n) * rows_per
        hp = base[:, None] + np.arange(k)[None, :]
        rows_x = np.c_[hp, base + k]
        rows_y = np.c_[hp, base + k + 1]
        indices = np.stack([rows_x, rows_y], axis=1).reshape(-1)
        indptr = np.arange(2 * n + 1) * (k + 1)
        data = self._a_values(np.zeros((n, k, 2)) + np.array([1.0, 0.0]))
        A = sp.csc_matrix((data, indices, indptr), shape=(n_rows, 2 * n))
        self.solver = osqp.OSQP()
        self.solver.setup(P=P, q=np.zeros(2 * n), A=A, l=np.full(n_rows, -np.inf), u=np.full(n_rows, np.inf),
                          verbose=False, eps_abs=p["osqp_eps"], eps_rel=p["osqp_eps"], max_iter=int(p["osqp_max_iter"]),
                          polishing=True, warm_starting=True)
        self.A_shape = (n_rows, 2 * n)
        self.indices = indices
        self.indptr = indptr

    def _a_values(self, normals: np.ndarray) -> np.ndarray:
        n = normals.shape[0]
        ones = np.ones((n, 1))
        col_x = np.c_[normals[:, :, 0], ones]
        col_y = np.c_[normals[:, :, 1], ones]
        return np.stack([col_x, col_y], axis=1).reshape(-1)


class PathSmoother:
    """The QP smoother, keeping one OSQP problem per number of points.

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.
    """

    def __init__(self, params=None):
        self.params = _params(params)
        self._problems: dict[int, _Problem] = {}

    def smooth(self, rough_x, rough_y, field, d_safe: float) -> SmoothResult:
        """Smooth a rough obstacle-free polyline.

        Parameters
        ----------
        rough_x, rough_y : array_like
            The rough path (A* vertices), first and last on the reference path.
        field : obstacle field
            With ``constraint_data(x, y, k)``.
        d_safe : float
            Safe distance (m).

        Returns
        -------
        SmoothResult

        Raises
        ------
        AvoidanceError
            ``smoother_failed`` if OSQP does not return ``solved``.
        """
        p = self.params
        d_safe = check_real("d_safe", d_safe, low=0.0, low_open=True, label="smooth: argument")
        rough_x, rough_y = _polyline(rough_x, rough_y, "smooth")
        if not callable(getattr(field, "constraint_data", None)):
            raise ValueError(f"smooth: the obstacle field needs constraint_data(x, y, k), got {type(field).__name__}")
        rx, ry = resample_polyline(rough_x, rough_y, p["qp_spacing"])
        n = rx.size
        prob = self._problems.get(n)
        if prob is None:
            prob = self._problems[n] = _Problem(n, p)
        k = prob.k
        d_req = d_safe + p["qp_margin"]
        normals, anchors, residual = field.constraint_data(rx, ry, k)
        fixed = int(p["qp_fixed_ends"])
        # half-planes: n . d >= a + D' - n . r  (unused or fixed points: inactive)
        lo_hp = anchors + d_req - (normals[:, :, 0] * rx[:, None] + normals[:, :, 1] * ry[:, None])
        inactive = ~np.isfinite(anchors)
        inactive[:fixed] = True
        inactive[-fixed:] = True
        lo_hp[inactive] = -np.inf
        nrm = np.where(inactive[:, :, None], np.array([1.0, 0.0]), normals)
        box = np.minimum(p["qp_box_max"], np.maximum(0.0, residual - d_req) / math.sqrt(2.0))
        box[:fixed] = 0.0
        box[-fixed:] = 0.0
        lo = np.c_[lo_hp, -box, -box].reshape(-1)
        up = np.c_[np.full((n, k), np.inf), box, box].reshape(-1)
        qx = 2.0 * (prob.Q @ rx)
        qy = 2.0 * (prob.Q @ ry)
        q = np.c_[qx, qy].reshape(-1)
        prob.solver.update(q=q, Ax=prob._a_values(nrm), l=lo, u=up)
        t0 = time.perf_counter()
        res = prob.solver.solve(raise_error=False)
        solve_ms = (time.perf_counter() - t0) * 1e3
        if res.info.status_val != osqp.SolverStatus.OSQP_SOLVED:
            raise AvoidanceError("smoother_failed", f"OSQP returned {res.info.status!r} after {res.info.iter} iterations "
                                 f"({n} points, D_safe = {d_safe} m)")
        d = np.asarray(res.x).reshape(n, 2)
        px, py = rx + d[:, 0], ry + d[:, 1]
        A = sp.csc_matrix((prob._a_values(nrm), prob.indices, prob.indptr), shape=prob.A_shape)
        Az = A @ res.x
        viol = float(max(0.0, np.max(lo - Az), np.max(Az - up)))
        return SmoothResult(x=px, y=py, rx=rx, ry=ry, cost=smoothing_cost(px, py, rx, ry, p),
                            rough_cost=smoothing_cost(rx, ry, rx, ry, p), iterations=int(res.info.iter),
                            solve_ms=solve_ms, max_violation=viol)
