"""The spiral boundary-value problem (Section 3.1): the spiral that joins two states.

A spiral of order ``n`` starting at ``(x0, y0, theta0)`` is (8) (``amsv_blocks.planning.segment``)::

    kappa(s) = sum_i a_i s^i
    theta(s) = theta0 + sum_i a_i s^(i+1) / (i+1)
    x(s) = x0 + int_0^s cos(theta),   y(s) = y0 + int_0^s sin(theta)

and the planner asks for the one that joins a start state
``p_start = [x, y, theta, kappa]`` to an end state ``p_end`` while minimising
``J = 1/2 int_0^sf kappa^2 ds`` (9).

Solution method
---------------
Write the arc length as ``s = sf t`` with ``t`` in ``[0, 1]`` and use the
scaled coefficients ``c_i = a_i sf^(i+1)`` (radians). Then
``theta(t) = theta0 + sum_i c_i t^(i+1)/(i+1)`` and

* ``c_0 = kappa_start sf`` (start curvature),
* ``sum_i c_i / (i+1) = dtheta`` (end heading),
* ``sum_i c_i = kappa_end sf`` (end curvature),

are *linear* in ``c`` for a given ``sf``: their general solution is
``c = g + sf h + Z p`` with ``Z`` an orthonormal basis of the null space
(``n - 2`` free parameters ``p``). Only the two position conditions

    F(p, sf) = sf [int_0^1 cos theta dt, int_0^1 sin theta dt] - [dx, dy] = 0

remain nonlinear. For ``n = 3`` there is one ``p``: ``(p, sf)`` solve the
square system ``F = 0`` by damped Newton with the analytic Jacobian and
Gauss-Legendre quadrature (this is the 4x4 system ``a1, a2, a3, sf`` with
its linear rows eliminated exactly). For ``n > 3`` the remaining freedom
minimises ``J(p, sf) = c^T H c / (2 sf)`` (``H_ij = 1/(i+j+1)``) subject to
``F = 0``: Newton on the KKT system with exact Hessians (``theta`` is linear
in ``(p, sf)``, so they are cheap) and an l1 merit function, started from
the cubic solution; SLSQP is the fallback; minimum-norm Newton steps on
``F`` polish the result.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize

from amsv_blocks.checks import check_int, check_real
from amsv_blocks.planning.segment import Segment, gauss_legendre_01, horner
from amsv_blocks.utils import wrap_angle

__all__ = ["SpiralError", "solve_spiral"]


class SpiralError(ValueError):
    """A spiral boundary-value problem that has no (acceptable) solution.

    Subclass of ``ValueError`` so callers can treat it as bad input.
    """


# ---------------------------------------------------------------------------
# The boundary-value problem
# ---------------------------------------------------------------------------

_BASIS_CACHE: dict[int, tuple] = {}


def _basis(n: int):
    """Matrices of the linear end conditions for order ``n``.

    Returns ``(Apinv, Z, H, m)``: pseudo-inverse of the 2 x n matrix of the
    heading/curvature rows acting on ``c_1..c_n``, an orthonormal null-space
    basis ``Z`` (n x (n-2)), the cost Gram matrix ``H`` ((n+1) x (n+1)) and
    the row ``m_i = 1/((i+1)(i+2))`` of the linearised lateral condition.
    """
    cached = _BASIS_CACHE.get(n)
    if cached is not None:
        return cached
    idx = np.arange(1, n + 1)
    A = np.vstack([1.0 / (idx + 1.0), np.ones(n)])
    Apinv = np.linalg.pinv(A)
    _, _, vt = np.linalg.svd(A)
    Z = vt[2:].T
    i = np.arange(n + 1)
    H = 1.0 / (i[:, None] + i[None, :] + 1.0)
    m = 1.0 / ((i + 1.0) * (i + 2.0))
    cached = (Apinv, Z, H, m)
    _BASIS_CACHE[n] = cached
    return cached


_QUAD_CACHE: dict[tuple[int, int], tuple] = {}


def _quadrature_matrices(n: int, nquad: int):
    """Weights, ``Phi[q, i] = t_q^(i+1)/(i+1)`` and ``Phi Zf`` for order ``n``."""
    key = (n, nquad)
    cached = _QUAD_CACHE.get(key)
    if cached is None:
        t, w = gauss_legendre_01(nquad)
        powers = np.arange(1, n + 2)
        Phi = t[:, None] ** powers[None, :] / powers[None, :]
        Z = _basis(n)[1]
        Zf = np.vstack([np.zeros((1, n - 2)), Z])
        cached = (w, Phi, Phi @ Zf)
        _QUAD_CACHE[key] = cached
    return cached


class _Problem:
    """The scaled BVP for one start/end pair (see the module docstring)."""

    def __init__(self, start, end, dtheta, n, nquad):
        self.n = n
        self.x0, self.y0, self.th0, self.k0 = (float(v) for v in start)
        self.k1 = float(end[3])
        self.dx = float(end[0]) - self.x0
        self.dy = float(end[1]) - self.y0
        self.dtheta = float(dtheta)
        self.chord = math.hypot(self.dx, self.dy)
        Apinv, Z, H, m = _basis(n)
        self.H = H
        self.m = m
        # c = g + sf h + Zf p  (length n+1, c_0 first)
        self.g = np.concatenate([[0.0], Apinv @ np.array([self.dtheta, 0.0])])
        self.h = np.concatenate([[self.k0], Apinv @ np.array([-self.k0, self.k1 - self.k0])])
        self.Zf = np.vstack([np.zeros((1, n - 2)), Z])
        self.set_quadrature(nquad)

    def set_quadrature(self, nquad):
        self.w, self.Phi, self.PhiZ = _quadrature_matrices(self.n, nquad)
        self.Phih = self.Phi @ self.h

    def coeffs(self, p, sf):
        return self.g + sf * self.h + self.Zf @ p

    def residual(self, p, sf, jac=False):
        c = self.coeffs(p, sf)
        th = self.th0 + self.Phi @ c
        cs, sn = np.cos(th), np.sin(th)
        C, S = self.w @ cs, self.w @ sn
        F = np.array([sf * C - self.dx, sf * S - self.dy])
        if not jac:
            return F
        wsn, wcs = self.w * sn, self.w * cs
        J = np.empty((2, p.size + 1))
        J[0, :-1] = -sf * (wsn @ self.PhiZ)
        J[1, :-1] = sf * (wcs @ self.PhiZ)
        J[0, -1] = C - sf * (wsn @ self.Phih)
        J[1, -1] = S + sf * (wcs @ self.Phih)
        return F, J

    def cost(self, p, sf):
        c = self.coeffs(p, sf)
        return 0.5 * float(c @ self.H @ c) / sf

    def cost_grad(self, p, sf):
        c = self.coeffs(p, sf)
        Hc = self.H @ c
        J = 0.5 * float(c @ Hc) / sf
        gp = (self.Zf.T @ Hc) / sf
        gs = -J / sf + float(self.h @ Hc) / sf
        return J, np.concatenate([gp, [gs]])

    def second_order(self, z):
        """``J, grad J, hess J, F, dF/dz, d2F_x/dz2, d2F_y/dz2`` at ``z = [p, sf]``.

        ``theta`` is linear in ``z`` (``dtheta/dz_a = Psi_a(t)``), so the
        second derivatives of ``F`` need no second derivatives of ``theta``.
        """
        p, sf = z[:-1], float(z[-1])
        c = self.coeffs(p, sf)
        C = np.column_stack([self.Zf, self.h])  # dc/dz
        Hc = self.H @ c
        q = 0.5 * float(c @ Hc)
        qz = C.T @ Hc
        qzz = C.T @ self.H @ C
        J = q / sf
        gJ = qz / sf
        gJ[-1] -= q / sf**2
        HJ = qzz / sf
        HJ[-1, :] -= qz / sf**2
        HJ[:, -1] -= qz / sf**2
        HJ[-1, -1] += 2.0 * q / sf**3
        th = self.th0 + self.Phi @ c
        wc, ws = self.w * np.cos(th), self.w * np.sin(th)
        Psi = np.column_stack([self.PhiZ, self.Phih])
        C0, S0 = float(wc.sum()), float(ws.sum())
        gs, gc = Psi.T @ ws, Psi.T @ wc
        F = np.array([sf * C0 - self.dx, sf * S0 - self.dy])
        A = np.vstack([-sf * gs, sf * gc])
        A[0, -1] += C0
        A[1, -1] += S0
        Hx = -sf * (Psi.T * wc) @ Psi
        Hy = -sf * (Psi.T * ws) @ Psi
        Hx[-1, :] -= gs
        Hx[:, -1] -= gs
        Hy[-1, :] += gc
        Hy[:, -1] += gc
        return J, gJ, HJ, F, A, Hx, Hy

    def initial_guess(self):
        """Small-angle estimate: zero mean lateral heading, then the length."""
        phi = math.atan2(self.dy, self.dx)
        rel0 = wrap_angle(self.th0 - phi)
        mZ = self.m @ self.Zf
        sf = self.chord
        p = np.zeros(self.n - 2)
        for _ in range(2):
            # Minimum-norm p that makes int_0^1 (theta - phi) dt = 0.
            resid = rel0 + self.m @ (self.g + sf * self.h)
            p = -mZ * resid / float(mZ @ mZ)
            c = self.coeffs(p, sf)
            mean_cos = float(self.w @ np.cos(rel0 + self.Phi @ c))
            sf = self.chord / mean_cos if mean_cos > 0.2 else 2.0 * self.chord
        return p, sf

    def newton(self, p, sf, tol, max_iter=60):
        """Damped Newton (minimum-norm step when under-determined)."""
        F, J = self.residual(p, sf, jac=True)
        nF = float(np.hypot(F[0], F[1]))
        for _ in range(max_iter):
            if nF <= tol:
                return p, sf, nF, True
            if J.shape[1] == 2:
                try:
                    step = np.linalg.solve(J, -F)
                except np.linalg.LinAlgError:
                    return p, sf, nF, False
            else:
                step = np.linalg.lstsq(J, -F, rcond=None)[0]
            alpha = 1.0
            # Keep sf positive: never shrink it by more than 80 % in one step.
            if sf + step[-1] < 0.2 * sf:
                alpha = 0.8 * sf / -step[-1]
            while alpha > 1e-6:
                p_new = p + alpha * step[:-1]
                sf_new = sf + alpha * step[-1]
                F_new = self.residual(p_new, sf_new)
                n_new = float(np.hypot(F_new[0], F_new[1]))
                if n_new < (1.0 - 1e-4 * alpha) * nF:
                    break
                alpha *= 0.5
            else:
                return p, sf, nF, False
            p, sf = p_new, sf_new
            F, J = self.residual(p, sf, jac=True)
            nF = float(np.hypot(F[0], F[1]))
        return p, sf, nF, nF <= tol


def _fmt_state(s) -> str:
    return "[" + ", ".join(f"{float(v):.6g}" for v in s) + "]"


def check_order(order) -> int:
    """``order`` as an int, or ``ValueError`` unless it is an integer >= 3."""
    try:
        ok = int(order) == order and order >= 3 and not isinstance(order, bool)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"order must be an integer >= 3, got {order!r}")
    return int(order)


def as_state(name, value) -> np.ndarray:
    """``[x, y, theta, kappa]`` as 4 floats (kappa defaults to 0); ``ValueError`` naming ``name`` otherwise."""
    try:
        arr = np.asarray(value, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numeric [x, y, theta, kappa], got {value!r}") from None
    if arr.size == 3:
        arr = np.append(arr, 0.0)
    if arr.size != 4:
        raise ValueError(f"{name} must be [x, y, theta, kappa] (or [x, y, theta]), got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr


def solve_spiral(
    start,
    end,
    order: int = 3,
    *,
    wrap: bool = True,
    tol: float = 1e-10,
    nquad: int = 32,
    max_turn: float | None = None,
    label: str = "",
) -> Segment:
    """Polynomial-curvature spiral from ``start`` to ``end`` (9).

    Parameters
    ----------
    start, end : array_like
        States ``[x, y, theta, kappa]`` (m, m, rad, 1/m); ``kappa`` may be
        omitted (taken as 0).
    order : int
        Degree ``n >= 3`` of the curvature polynomial. ``n = 3`` is the square
        system (Newton); ``n > 3`` minimises ``J`` under the end conditions.
    wrap : bool
        If true the heading change is ``wrap(theta_end - theta_start)``
        (shortest turn); if false ``theta_end - theta_start`` exactly.
    tol : float
        Relative end-position tolerance (times ``max(chord, 1 m)``); the
        default gives about 1e-7 m at 1 km. Heading and curvature conditions
        hold to rounding by construction.
    nquad : int
        Gauss-Legendre nodes of the solver's quadrature on ``[0, 1]``. The
        result is re-checked with a rule twice as fine.
    max_turn : float, optional
        Reject solutions whose heading range ``max theta - min theta`` exceeds
        this (rad); default ``|dtheta| + pi``, which excludes loops.
    label : str
        Prefix for error messages (the planner names the leg here).

    Returns
    -------
    Segment
        ``kind="spiral"``, ``theta0`` = the start heading as given.

    Raises
    ------
    SpiralError
        If Newton / the optimiser does not converge, or the solution loops.
        The message names the start and end states.
    """
    start = as_state("start", start)
    end = as_state("end", end)
    order = check_order(order)
    arg = "solve_spiral: argument"
    if not isinstance(wrap, bool):
        raise ValueError(f"{arg} 'wrap' must be True or False, got {wrap!r}")
    tol = check_real("tol", tol, low=0.0, low_open=True, label=arg)
    nquad = check_int("nquad", nquad, low=4, label=arg)
    if max_turn is not None:
        max_turn = check_real("max_turn", max_turn, low=0.0, low_open=True, label=arg)
    if not isinstance(label, str):
        raise ValueError(f"{arg} 'label' must be a string, got {label!r}")
    dtheta = wrap_angle(end[2] - start[2]) if wrap else float(end[2] - start[2])
    where = f"{label}: " if label else ""
    desc = f"spiral from {_fmt_state(start)} to {_fmt_state(end)}"
    chord = math.hypot(end[0] - start[0], end[1] - start[1])
    if chord < 1e-9:
        raise SpiralError(f"{where}{desc}: start and end positions coincide")
    abs_tol = tol * max(chord, 1.0)
    max_range = abs(dtheta) + math.pi if max_turn is None else float(max_turn)

    prob = _Problem(start, end, dtheta, 3, nquad)
    p0, sf0 = prob.initial_guess()
    guesses = [(p0, sf0)] + [(np.zeros(1), f * chord) for f in (1.05, 1.3, 1.8, 2.6)]
    sol = None
    for p, sf in guesses:
        p, sf, nF, ok = prob.newton(p, sf, abs_tol)
        if ok and sf > 0:
            # Re-check with a finer rule; refine there if the coarse one was not enough.
            prob.set_quadrature(2 * nquad)
            if float(np.hypot(*prob.residual(p, sf))) > abs_tol:
                p, sf, nF, ok = prob.newton(p, sf, abs_tol)
            prob.set_quadrature(nquad)
            if ok and _heading_range(prob.coeffs(p, sf)) <= max_range:
                sol = (p, sf)
                break
    if sol is None:
        raise SpiralError(f"{where}{desc}: Newton did not converge to a loop-free cubic spiral")
    p, sf = sol
    c = prob.coeffs(p, sf)

    if order > 3:
        c, sf = _minimise_cost(start, end, dtheta, order, c, sf, abs_tol, nquad, max_range)

    sf = float(sf)
    a = tuple(float(ci) / sf ** (i + 1) for i, ci in enumerate(c))
    # theta0 as given; the end heading is start + dtheta (unwrapped).
    return Segment(float(start[0]), float(start[1]), float(start[2]), a, float(sf), "spiral")


def _heading_range(c) -> float:
    """``max theta - min theta`` over the spiral of scaled coefficients ``c`` (sampled).

    A loop needs a heading range of about ``2 pi``; an S-bend or a turn of
    ``dtheta`` needs less than ``|dtheta| + pi``.
    """
    t = np.linspace(0.0, 1.0, 129)
    th = t * horner(tuple(ci / (i + 1) for i, ci in enumerate(c)), t)
    return float(np.max(th) - np.min(th))


def _minimise_cost(start, end, dtheta, order, c3, sf3, abs_tol, nquad, max_range):
    """Order > 3: minimise J subject to the end position, from the cubic."""
    prob = _Problem(start, end, dtheta, order, nquad)
    _, Z, _, _ = _basis(order)
    c_init = np.zeros(order + 1)
    c_init[:4] = c3
    p_init = Z.T @ (c_init[1:] - (prob.g + sf3 * prob.h)[1:])
    J3 = prob.cost(p_init, sf3)
    L = prob.chord
    z_kkt = _kkt_newton(prob, np.concatenate([p_init, [sf3]]))
    if z_kkt is not None:
        p, sf = z_kkt[:-1], float(z_kkt[-1])
    else:
        p, sf = _slsqp(prob, p_init, sf3, L)
    p, sf, nF, ok = prob.newton(p, sf, abs_tol)
    if ok:
        prob.set_quadrature(2 * nquad)
        ok = float(np.hypot(*prob.residual(p, sf))) <= abs_tol
        prob.set_quadrature(nquad)
    c = prob.coeffs(p, sf)
    if not ok or prob.cost(p, sf) > J3 or _heading_range(c) > max_range:
        # The cubic is feasible for every order: never return anything worse.
        return c_init, sf3
    return c, sf


def _kkt_newton(prob, z0, max_iter: int = 40, tol_kkt: float = 1e-10):
    """Newton on the KKT system of ``min J s.t. F = 0`` (an SQP with exact Hessians).

    Variables scaled to ``zeta = [p, sf / chord]``, objective ``J chord``
    and constraints ``F / chord`` (all O(1)); an l1 merit function with
    backtracking globalises the step. Returns ``z = [p, sf]`` at a point
    with a positive definite reduced Hessian (a local minimum), or None
    (the caller then falls back to SLSQP).
    """
    L = prob.chord
    D = np.ones(z0.size)
    D[-1] = L
    DD = D[:, None] * D[None, :]

    def derivs(zeta):
        J, gJ, HJ, F, A, Hx, Hy = prob.second_order(zeta * D)
        return J * L, L * D * gJ, L * HJ * DD, F / L, A * D[None, :] / L, Hx * DD / L, Hy * DD / L

    m = z0.size
    zeta = z0 / D
    f, g, H, c, A, Hx, Hy = derivs(zeta)
    lam = -np.linalg.lstsq(A.T, g, rcond=None)[0]
    K = np.zeros((m + 2, m + 2))
    for _ in range(max_iter):
        W = H + lam[0] * Hx + lam[1] * Hy
        K[:m, :m] = W
        K[:m, m:] = A.T
        K[m:, :m] = A
        try:
            sol = np.linalg.solve(K, -np.concatenate([g + A.T @ lam, c]))
        except np.linalg.LinAlgError:
            return None
        dz, dlam = sol[:m], sol[m:]
        lam_new = lam + dlam
        mu = 2.0 * max(float(np.max(np.abs(lam_new))), 1e-3)
        phi0 = f + mu * float(np.abs(c).sum())
        slope = float(g @ dz) - mu * float(np.abs(c).sum())
        alpha = 1.0
        while True:
            zn = zeta + alpha * dz
            if zn[-1] > 0.0:
                fn, gn, Hn, cn, An, Hxn, Hyn = derivs(zn)
                if fn + mu * float(np.abs(cn).sum()) <= phi0 + 1e-4 * alpha * min(slope, 0.0) + 1e-15:
                    break
            alpha *= 0.5
            if alpha < 1e-6:
                return None
        zeta, lam = zn, lam + alpha * dlam
        f, g, H, c, A, Hx, Hy = fn, gn, Hn, cn, An, Hxn, Hyn
        if float(np.max(np.abs(g + A.T @ lam))) < tol_kkt and float(np.max(np.abs(c))) < tol_kkt:
            # A minimum, not a saddle: the Hessian of the Lagrangian is
            # positive definite on the tangent space of the constraints.
            W = H + lam[0] * Hx + lam[1] * Hy
            N = np.linalg.svd(A)[2][2:].T
            if N.shape[1] and np.min(np.linalg.eigvalsh(N.T @ W @ N)) <= 0.0:
                return None
            return zeta * D
    return None


def _slsqp(prob, p_init, sf_init, L):
    """SLSQP on ``z = [p, sf / L]`` with objective ``J L``: the fallback of ``_kkt_newton``."""

    def fun(z):
        J, g = prob.cost_grad(z[:-1], z[-1] * L)
        g = g.copy()
        g[-1] *= L
        return J * L, g * L

    def cons(z):
        return prob.residual(z[:-1], z[-1] * L) / L

    def cons_jac(z):
        _, J = prob.residual(z[:-1], z[-1] * L, jac=True)
        J = J.copy()
        J[:, -1] *= L
        return J / L

    n_p = p_init.size
    res = minimize(
        fun,
        np.concatenate([p_init, [sf_init / L]]),
        jac=True,
        method="SLSQP",
        constraints=[{"type": "eq", "fun": cons, "jac": cons_jac}],
        bounds=[(None, None)] * n_p + [(0.3 * sf_init / L, 5.0 * sf_init / L)],
        options={"ftol": 1e-14, "maxiter": 200},
    )
    return res.x[:-1], res.x[-1] * L
