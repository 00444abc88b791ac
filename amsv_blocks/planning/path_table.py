"""The position table of a reference path, and the evaluators that read it.

Everything the closed loop asks of a ``ReferencePath`` on every
right-hand-side call (``evaluate`` at one ``s``) is precomputed here, once
per path:

* heading and curvature of each segment are closed-form polynomials
  (their coefficients, one row per segment);
* positions come from a table of knots spaced at most ``h_max`` (10 m) and
  ``dtheta_max / |kappa|`` apart, built with an accurate composite
  Gauss-Legendre rule, plus a three-node Gauss-Legendre correction from the
  knot below ``s``; knots are added until that correction agrees with the
  table to ``tol_table`` (1e-10 m) over every whole interval (see
  ``tests/test_reference_path.py``).

``PathTable`` holds the table and evaluates it (one ``s``, an array, the
curvature's derivative); ``evaluate_flat`` is the same scalar evaluation on
plain arrays (``PathTable.as_arrays``), for the compiled right-hand sides.
The path's geometry (segments, joints, legs, projection, cutting and
joining) is ``amsv_blocks.planning.path``.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from typing import Sequence

import numpy as np

from amsv_blocks._factory import compilable
from amsv_blocks.planning.segment import Segment, gauss_legendre_01

__all__ = ["PathTable", "evaluate_flat"]

# Three-node Gauss-Legendre rule on [0, 1] (exact to degree 5).
_T0 = 0.5 - 0.5 * math.sqrt(0.6)
_T1 = 0.5
_T2 = 0.5 + 0.5 * math.sqrt(0.6)
_W0 = 5.0 / 18.0
_W1 = 8.0 / 18.0
_W2 = 5.0 / 18.0


def _poly(coeffs, u):
    acc = 0.0
    for c in reversed(coeffs):
        acc = acc * u + c
    return acc


class PathTable:
    """The position table and closed-form heading and curvature of a chain of segments.

    Parameters
    ----------
    segments : sequence of Segment
        Consecutive segments of positive length, headings unwrapped.
    h_max : float
        Largest knot spacing (m).
    dtheta_max : float
        Largest heading change between knots (rad).
    tol_table : float
        Knots are added until the three-node correction agrees with the
        accurate table over every whole knot interval to this (m).

    Attributes
    ----------
    length : float
        Total arc length (m).
    nseg : int
        Number of segments.
    starts : list of float
        Arc length at the start of each segment (m).
    seg_s0, theta0, h : ndarray
        Per segment: start arc length (m), start heading (rad), knot spacing (m).
    nint, koff : ndarray of int
        Per segment: knot intervals, offset of its first knot.
    theta_coef, kappa_coef, dkappa_coef : ndarray, 2-D
        Per segment (row): coefficients of ``theta - theta0``, ``kappa`` and
        ``d kappa / ds`` in powers of the local arc length.
    knot_s, knot_x, knot_y : ndarray
        Every knot's arc length and position (m).
    gl3_t, gl3_w : ndarray
        The three-node Gauss-Legendre rule on ``[0, 1]``.
    """

    def __init__(self, segments: Sequence[Segment], h_max: float, dtheta_max: float, tol_table: float):
        segments = tuple(segments)
        self.nseg = len(segments)
        starts = [0.0]
        for sg in segments:
            starts.append(starts[-1] + sg.length)
        self.length = float(starts[-1])
        self.starts = starts[:-1]
        tq, wq = gauss_legendre_01(8)
        data = []
        ks, kx, ky, koff, hs, nints = [], [], [], [], [], []
        thcoef = []
        kcoef = []
        order = max(len(sg.a) for sg in segments)
        off = 0
        for i, sg in enumerate(segments):
            kmax = sg.max_abs_kappa()
            nint = max(1, math.ceil(sg.length / h_max), math.ceil(sg.length * kmax / dtheta_max))
            if sg.kind != "straight":
                nint = max(nint, 4)
            # Positions at the knots (8-node rule per interval, accumulated);
            # refine until the 3-node correction of evaluate() agrees with
            # them to 1e-10 m over every whole interval.
            for _ in range(12):
                h, X, Y, err = _knot_table(sg, nint, tq, wq)
                if err <= tol_table:
                    break
                nint *= 2
            nint = len(X) - 1
            edges = np.arange(nint + 1) * h
            thc = tuple(sg.theta_coeffs[1:])  # theta - theta0 = u * poly(thc, u)
            dk = tuple(j * aj for j, aj in enumerate(sg.a))[1:] or (0.0,)
            # Up to cubic curvature the scalar path uses unrolled Horner on
            # exactly four coefficients (zero-padded); higher orders loop.
            short = len(sg.a) <= 4
            data.append(
                (sg.kind == "straight", sg.x0, sg.y0, sg.theta0, math.cos(sg.theta0),
                 math.sin(sg.theta0), thc + (0.0,) * (4 - len(thc)) if short else thc,
                 tuple(sg.a) + (0.0,) * (4 - len(sg.a)) if short else tuple(sg.a), dk, h, 1.0 / h, nint,
                 X.tolist(), Y.tolist(), short)
            )
            ks.append(self.starts[i] + edges)
            kx.append(X)
            ky.append(Y)
            koff.append(off)
            off += nint + 1
            hs.append(h)
            nints.append(nint)
            thcoef.append(list(sg.theta_coeffs) + [0.0] * (order + 1 - len(sg.theta_coeffs)))
            kcoef.append(list(sg.a) + [0.0] * (order - len(sg.a)))
        self._data = data  # per segment, the scalar evaluator's tuple
        self.knot_s = np.concatenate(ks)
        self.knot_x = np.concatenate(kx)
        self.knot_y = np.concatenate(ky)
        self.koff = np.array(koff)
        self.h = np.array(hs)
        self.nint = np.array(nints)
        self.seg_s0 = np.array(self.starts)
        self.theta0 = np.array([sg.theta0 for sg in segments])
        self.theta_coef = np.array(thcoef)  # (nseg, order + 1): theta - theta0
        self.kappa_coef = np.array(kcoef)  # (nseg, order)
        self.dkappa_coef = self.kappa_coef[:, 1:] * np.arange(1, order)[None, :] if order > 1 else np.zeros((self.nseg, 1))
        tgl, wgl = gauss_legendre_01(3)
        self.gl3_t, self.gl3_w = tgl, wgl

    def evaluate_scalar(self, s: float) -> tuple:
        """Pose and curvature at one arc length (clamped to ``[0, length]``), no checks.

        Parameters
        ----------
        s : float
            Arc length (m).

        Returns
        -------
        tuple of float
            ``(x, y, theta, kappa)``.
        """
        L = self.length
        if s <= 0.0:
            s = 0.0
        elif s >= L:
            s = L
        i = bisect_right(self.starts, s) - 1
        (straight, x0, y0, th0, c0, s0_, thc, a, _dk, h, inv_h, nint, X, Y, short) = self._data[i]
        u = s - self.starts[i]
        if straight:
            return x0 + u * c0, y0 + u * s0_, th0, a[0]
        j = int(u * inv_h)
        if j >= nint:
            j = nint - 1
        uj = j * h
        d = u - uj
        ua = uj + _T0 * d
        ub = uj + _T1 * d
        uc = uj + _T2 * d
        if short:
            # theta - theta0 = u (c0 + u (c1 + u (c2 + u c3))), kappa likewise.
            q0, q1, q2, q3 = thc
            ta = th0 + ua * (q0 + ua * (q1 + ua * (q2 + ua * q3)))
            tb = th0 + ub * (q0 + ub * (q1 + ub * (q2 + ub * q3)))
            tc = th0 + uc * (q0 + uc * (q1 + uc * (q2 + uc * q3)))
            x = X[j] + d * (_W0 * math.cos(ta) + _W1 * math.cos(tb) + _W2 * math.cos(tc))
            y = Y[j] + d * (_W0 * math.sin(ta) + _W1 * math.sin(tb) + _W2 * math.sin(tc))
            k0, k1, k2, k3 = a
            return (x, y, th0 + u * (q0 + u * (q1 + u * (q2 + u * q3))),
                    k0 + u * (k1 + u * (k2 + u * k3)))
        ta = th0 + ua * _poly(thc, ua)
        tb = th0 + ub * _poly(thc, ub)
        tc = th0 + uc * _poly(thc, uc)
        x = X[j] + d * (_W0 * math.cos(ta) + _W1 * math.cos(tb) + _W2 * math.cos(tc))
        y = Y[j] + d * (_W0 * math.sin(ta) + _W1 * math.sin(tb) + _W2 * math.sin(tc))
        return x, y, th0 + u * _poly(thc, u), _poly(a, u)

    def locate(self, s: np.ndarray) -> tuple:
        """Clamped arc lengths, their segments and the local arc lengths.

        Parameters
        ----------
        s : ndarray
            Arc lengths (m).

        Returns
        -------
        tuple of ndarray
            ``(s, segment index, s - segment start)``.
        """
        s = np.clip(s, 0.0, self.length)
        i = np.clip(np.searchsorted(self.seg_s0, s, side="right") - 1, 0, self.nseg - 1)
        return s, i, s - self.seg_s0[i]

    def evaluate_array(self, s: np.ndarray) -> tuple:
        """Pose and curvature at an array of arc lengths (clamped), no checks.

        Parameters
        ----------
        s : ndarray
            Arc lengths (m), any shape.

        Returns
        -------
        tuple of ndarray
            ``(x, y, theta, kappa)``, each of the shape of ``s``.
        """
        shape = s.shape
        s, i, u = self.locate(s.ravel())
        h = self.h[i]
        j = np.minimum(np.floor(u / h).astype(int), self.nint[i] - 1)
        uj = j * h
        d = u - uj
        k = self.koff[i] + j
        coef = self.theta_coef[i]  # (N, order+1)
        nodes = uj[:, None] + d[:, None] * self.gl3_t[None, :]
        thn = self.theta0[i][:, None] + _horner_rows(coef, nodes)
        x = self.knot_x[k] + d * (np.cos(thn) @ self.gl3_w)
        y = self.knot_y[k] + d * (np.sin(thn) @ self.gl3_w)
        theta = self.theta0[i] + _horner_rows(coef, u[:, None])[:, 0]
        kappa = _horner_rows(self.kappa_coef[i], u[:, None])[:, 0]
        return x.reshape(shape), y.reshape(shape), theta.reshape(shape), kappa.reshape(shape)

    def dkappa(self, s: np.ndarray):
        """``d kappa / ds`` (1/m^2) at arc lengths (clamped), no checks.

        Parameters
        ----------
        s : ndarray
            Arc lengths (m); a 0-d array gives a float.

        Returns
        -------
        float or ndarray
        """
        if s.ndim == 0:
            s = min(max(float(s), 0.0), self.length)
            i = bisect_right(self.starts, s) - 1
            return _poly(self._data[i][8], s - self.starts[i])
        _, i, u = self.locate(s.ravel())
        return _horner_rows(self.dkappa_coef[i], u[:, None])[:, 0].reshape(s.shape)

    def segment_end(self, k: int) -> tuple[float, float]:
        """End position of segment ``k`` from the accurate knot table.

        Parameters
        ----------
        k : int
            Segment index.

        Returns
        -------
        tuple of float
            ``(x, y)`` (m).
        """
        X, Y = self._data[k][12], self._data[k][13]
        return X[-1], Y[-1]

    def as_arrays(self) -> tuple:
        """The table as plain arrays, the arguments of ``evaluate_flat`` after ``s``.

        Returns
        -------
        tuple
            ``(length, seg_s0, theta0, h, nint, koff, theta_coef, kappa_coef,
            knot_x, knot_y)`` (copies).
        """
        return (
            self.length,
            self.seg_s0.copy(),
            self.theta0.copy(),
            self.h.copy(),
            self.nint.astype(np.int64),
            self.koff.astype(np.int64),
            self.theta_coef.copy(),
            self.kappa_coef.copy(),
            self.knot_x.copy(),
            self.knot_y.copy(),
        )


def _knot_table(sg, nint, tq, wq):
    """Knot spacing, knot positions and the worst 3-node-rule error on one interval."""
    h = sg.length / nint
    edges = np.arange(nint + 1) * h
    u = edges[:-1, None] + h * tq[None, :]
    th = sg.theta(u)
    dx = h * (np.cos(th) @ wq)
    dy = h * (np.sin(th) @ wq)
    t3, w3 = gauss_legendre_01(3)
    th3 = sg.theta(edges[:-1, None] + h * t3[None, :])
    err = max(np.max(np.abs(h * (np.cos(th3) @ w3) - dx)), np.max(np.abs(h * (np.sin(th3) @ w3) - dy)))
    X = sg.x0 + np.concatenate([[0.0], np.cumsum(dx)])
    Y = sg.y0 + np.concatenate([[0.0], np.cumsum(dy)])
    return h, X, Y, float(err)


@compilable
def evaluate_flat(s, length, seg_s0, theta0, h, nint, koff, theta_coef, kappa_coef, knot_x, knot_y):
    """``ReferencePath.evaluate`` at one ``s`` from the arrays of ``as_arrays()``.

    Plain loops, indexing and ``math`` only (no Python objects), the same
    scheme as the scalar fast path: bisection for the segment, the knot
    below ``s``, a three-node Gauss-Legendre correction. No input checks
    (it runs compiled, inside the loop's right-hand side).

    Parameters
    ----------
    s : float
        Arc length (m), clamped to ``[0, length]``.
    length : float
        Path length (m).
    seg_s0, theta0, h : ndarray
        Per segment: start arc length (m), start heading (rad), knot spacing (m).
    nint, koff : ndarray of int
        Per segment: knot intervals, offset of its first knot in ``knot_x``.
    theta_coef, kappa_coef : ndarray, 2-D
        Per segment (row): coefficients of ``theta - theta0`` and of ``kappa``
        in powers of the local arc length.
    knot_x, knot_y : ndarray
        Knot positions (m). All as returned by ``ReferencePath.as_arrays``.

    Returns
    -------
    tuple of float
        ``(x, y, theta, kappa)``.
    """
    if s <= 0.0:
        s = 0.0
    elif s >= length:
        s = length
    lo, hi = 0, seg_s0.shape[0] - 1
    while lo < hi:  # last segment with seg_s0 <= s
        mid = (lo + hi + 1) // 2
        if seg_s0[mid] <= s:
            lo = mid
        else:
            hi = mid - 1
    i = lo
    # Scalars read once as plain floats and rows taken once: in Python, numpy
    # scalar arithmetic is several times slower (the values are the same).
    u = s - float(seg_s0[i])
    hi_ = float(h[i])
    j = int(u / hi_)
    ni = int(nint[i])
    if j >= ni:
        j = ni - 1
    uj = j * hi_
    d = u - uj
    m = theta_coef.shape[1]
    th0 = float(theta0[i])
    tc = theta_coef[i]
    cx = 0.0
    cy = 0.0
    for q in range(3):
        if q == 0:
            tq, wq = _T0, _W0
        elif q == 1:
            tq, wq = _T1, _W1
        else:
            tq, wq = _T2, _W2
        v = uj + tq * d
        acc = 0.0
        for p in range(m - 1, -1, -1):
            acc = acc * v + float(tc[p])
        th = th0 + acc
        cx += wq * math.cos(th)
        cy += wq * math.sin(th)
    k = int(koff[i]) + j
    acc = 0.0
    for p in range(m - 1, -1, -1):
        acc = acc * u + float(tc[p])
    kc = kappa_coef[i]
    ka = 0.0
    for p in range(kappa_coef.shape[1] - 1, -1, -1):
        ka = ka * u + float(kc[p])
    return float(knot_x[k]) + d * cx, float(knot_y[k]) + d * cy, th0 + acc, ka


def _horner_rows(coef, u):
    """Row-wise polynomials: ``sum_p coef[r, p] u[r, :]^p``."""
    acc = np.zeros_like(u)
    for p in range(coef.shape[1] - 1, -1, -1):
        acc = acc * u + coef[:, p : p + 1]
    return acc
