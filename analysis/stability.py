"""Stability of the ESO (Theorem 1) and of each subsystem's error dynamics.

What this module checks, with the paper's numbering (EQUATIONS.md):

* the ESO matrix ``A0`` of (17),
  ``A0 = [[-rho1 mu1 lambda1, rho1 mu1 mu2], [-lambda2, 0]]`` with
  ``mu1 = |e1|^(rho1 - 1)`` and ``mu2 = U cos(N)``, is Hurwitz over the range
  of ``mu1``, ``mu2`` that occurs (:func:`a0_hurwitz_check`). Its
  characteristic polynomial is ``s^2 + rho1 mu1 lambda1 s + rho1 mu1 mu2 lambda2``,
  so it is Hurwitz exactly when ``lambda1 mu1 > 0`` and ``lambda2 mu2 > 0``:
  for positive gains, whenever the ship moves forward along the path
  (``|N| < 90 deg``). The gain map (:func:`gain_map`) shows the region;
* the Lyapunov equation (18) ``A0^T E0 + E0 A0 = -P_d`` solved with
  ``control.lyap`` and its residual (:func:`solve_lyapunov_18`), and whether
  the one ``E0`` the proof uses is a *common* Lyapunov matrix for the whole
  family ``A0(mu1, mu2)`` (:func:`common_lyapunov_check`): the proof needs
  it, the paper does not show it;
* the finite-time bound (27) on the time ``t1`` to leave Case 1
  (:func:`finite_time_bound_27`), and the ultimate bound (32);
* the eigenvalues of each subsystem's error dynamics linearised with a
  local slope ``g`` of ``sig^rho`` (:func:`error_dynamics_eigenvalues`).

Reconstruction of (19)-(27) (the extracted text lost its symbols): with
``theta = [sig^rho1(e1), e2]`` and ``|beta'| <= beta2``,
``L1' <= -sigma_min(P_d) |theta|^2 + 2 beta2 |B0^T E0| |theta|`` (19) (the
paper drops the 2 of the cross term; it is kept here). ``A0 = A1 A2``
with ``A1 = diag(rho1 mu1, 1)``, ``A2 = [[-lambda1, mu2], [-lambda2, 0]]``
(21). The case boundary is ``rho1 mu1 = 1``, i.e.
``|e1| = e1_star = rho1^(1/(1 - rho1))`` (0.349 m for ``rho1 = 0.9``).
In Case 1 (``|e1| >= e1_star``) the paper takes
``sigma_min(P_d) >= 2 rho1 mu1 sigma_min(A2) sigma_min(E0)`` (23) and
``rho1 mu1 |theta| >= rho1 |e1|^(2 rho1 - 1) >= v1 = rho1^(rho1/(1 - rho1))``
(25), so ``L1' <= -rho_bar1 |theta|`` with
``rho_bar1 = 2 v1 sigma_min(A2) sigma_min(E0) - 2 beta2 |B0^T E0|`` and
``L1' <= -Gamma1 L1^(1/2)``, ``Gamma1 = rho_bar1 / sqrt(sigma_max(E0))`` (26),
hence ``t1 <= 2 L1(t0)^(1/2) / Gamma1`` (27). Case 2 ends in the ball
``|theta| <= v2 = 2 beta2 |B0^T E0| / (2 sigma_min(A2) sigma_min(E0))`` (32).

Run ``python -m amsv_blocks.analysis.stability --out results/`` for the figure and the
numbers.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib

import control as ct
import numpy as np

from amsv_blocks import alos as alos_mod
from amsv_blocks import command_filter as cf_mod
from amsv_blocks import eso as eso_mod
from amsv_blocks import fgo as fgo_mod
from amsv_blocks import heading as heading_mod
from amsv_blocks import ilos as ilos_mod
from amsv_blocks import los as los_mod
from amsv_blocks import surge as surge_mod
from amsv_blocks.utils import check_in_interval, check_positive, sig

__all__ = [
    "B0",
    "eso_A0",
    "eso_A2",
    "mu_range",
    "a0_hurwitz_check",
    "solve_lyapunov_18",
    "common_lyapunov_check",
    "cqlf_exists",
    "max_mu1_ratio",
    "cqlf_kappa_threshold",
    "find_common_lyapunov",
    "case_boundary",
    "finite_time_bound_27",
    "simulate_eso_error",
    "tsm_reaching_time",
    "surge_convergence_time",
    "gain_map",
    "plot_gain_map",
    "error_dynamics_eigenvalues",
    "run_stability",
]

#: ``B0`` of (17): the unknown ``h = beta'`` enters the second error state.
B0 = np.array([[0.0], [1.0]])


def eso_A0(lambda1, lambda2, rho1, mu1, mu2):
    """The matrix ``A0`` of (17) (2 x 2)."""
    return np.array([[-rho1 * mu1 * lambda1, rho1 * mu1 * mu2], [-lambda2, 0.0]], dtype=float)


def eso_A2(lambda1, lambda2, mu2):
    """The factor ``A2`` of (21), ``A0 = diag(rho1 mu1, 1) A2``."""
    return np.array([[-lambda1, mu2], [-lambda2, 0.0]], dtype=float)


def mu_range(rho1, e1_abs, speed, n_ang):
    """Range of ``mu1 = |e1|^(rho1 - 1)`` and ``mu2 = U cos(N)`` over samples.

    Parameters
    ----------
    rho1 : float
        ESO exponent, ``0.5 < rho1 < 1``.
    e1_abs : array_like
        Samples of ``|e1| = |y_e - z1|`` (m); zeros are replaced by the
        smallest non-zero sample (``mu1`` is infinite at 0).
    speed, n_ang : array_like
        Samples of ``U`` (m/s) and ``N = psi - gamma_p`` (rad).

    Returns
    -------
    dict
        ``mu1_min, mu1_max, mu2_min, mu2_max``.
    """
    rho1 = check_in_interval("rho1", rho1, 0.5, 1.0)
    e = np.abs(np.asarray(e1_abs, dtype=float).ravel())
    nz = e[e > 0]
    if nz.size == 0:
        raise ValueError("e1_abs: every sample is zero, mu1 = |e1|^(rho1-1) is unbounded")
    mu1 = nz ** (rho1 - 1.0)
    mu2 = np.asarray(speed, dtype=float).ravel() * np.cos(np.asarray(n_ang, dtype=float).ravel())
    return {
        "mu1_min": float(mu1.min()),
        "mu1_max": float(mu1.max()),
        "mu2_min": float(mu2.min()),
        "mu2_max": float(mu2.max()),
    }


def _grid(lo, hi, n, log=False):
    if lo == hi:
        return np.array([lo])
    return np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)


def a0_hurwitz_check(lambda1, lambda2, rho1, mu1_range, mu2_range, n=41):
    """Is ``A0`` Hurwitz over a grid of the ``mu1`` x ``mu2`` box?

    Parameters
    ----------
    lambda1, lambda2, rho1 : float
        ESO gains and exponent.
    mu1_range, mu2_range : (float, float)
        Bounds of ``mu1`` (> 0) and ``mu2``.
    n : int
        Grid points per axis (``mu1`` on a log grid).

    Returns
    -------
    dict
        ``hurwitz`` (bool), ``max_real_eig`` (worst over the box), the
        ``mu1``/``mu2`` where it occurs, and ``min_damping``.
    """
    mu1s = _grid(float(mu1_range[0]), float(mu1_range[1]), n, log=True)
    mu2s = _grid(float(mu2_range[0]), float(mu2_range[1]), n)
    worst, arg, zmin = -math.inf, (None, None), math.inf
    for m1 in mu1s:
        for m2 in mu2s:
            ev = np.linalg.eigvals(eso_A0(lambda1, lambda2, rho1, m1, m2))
            mr = float(ev.real.max())
            if mr > worst:
                worst, arg = mr, (float(m1), float(m2))
            mag = np.abs(ev)
            zeta = float(np.min(-ev.real / np.where(mag > 0, mag, 1.0)))
            zmin = min(zmin, zeta)
    return {
        "hurwitz": bool(worst < 0.0),
        "max_real_eig": worst,
        "worst_mu1": arg[0],
        "worst_mu2": arg[1],
        "min_damping": zmin,
        "mu1_range": [float(mu1_range[0]), float(mu1_range[1])],
        "mu2_range": [float(mu2_range[0]), float(mu2_range[1])],
    }


def solve_lyapunov_18(A0, Pd=None):
    """Solve (18) ``A0^T E0 + E0 A0 = -P_d`` with ``control.lyap``.

    ``control.lyap(A, Q)`` solves ``A X + X A^T + Q = 0``; (18) is that
    equation for ``A = A0^T``.

    Returns
    -------
    dict
        ``E0``, its eigenvalues, ``positive_definite``, the relative
        residual ``|A0^T E0 + E0 A0 + P_d| / |P_d|``.
    """
    A0 = np.asarray(A0, dtype=float)
    Pd = np.eye(A0.shape[0]) if Pd is None else np.asarray(Pd, dtype=float)
    E0 = np.asarray(ct.lyap(A0.T, Pd), dtype=float)
    E0 = 0.5 * (E0 + E0.T)
    res = A0.T @ E0 + E0 @ A0 + Pd
    ev = np.linalg.eigvalsh(E0)
    return {
        "E0": E0,
        "E0_eigs": ev,
        "positive_definite": bool(ev.min() > 0),
        "residual": float(np.linalg.norm(res) / np.linalg.norm(Pd)),
    }


def common_lyapunov_check(E0, lambda1, lambda2, rho1, mu1_range, mu2_range, n=41):
    """Does one ``E0`` make ``A0(mu1, mu2)^T E0 + E0 A0(mu1, mu2) < 0`` on the whole box?

    The proof of Theorem 1 uses a single ``E0`` while ``mu1`` changes with
    ``e1``; this is what it needs. ``A0`` is affine in ``mu1`` for fixed
    ``mu2`` (and the condition is an LMI in ``A0``), so checking the grid
    is conservative only between the grid lines.

    Returns
    -------
    dict
        ``common`` (bool), ``max_eig`` of the symmetric part over the box
        (negative when ``E0`` is common), and where it occurs.
    """
    E0 = np.asarray(E0, dtype=float)
    worst, arg = -math.inf, (None, None)
    for m1 in _grid(float(mu1_range[0]), float(mu1_range[1]), n, log=True):
        for m2 in _grid(float(mu2_range[0]), float(mu2_range[1]), n):
            A0 = eso_A0(lambda1, lambda2, rho1, m1, m2)
            w = float(np.linalg.eigvalsh(A0.T @ E0 + E0 @ A0).max())
            if w > worst:
                worst, arg = w, (float(m1), float(m2))
    return {"common": bool(worst < 0.0), "max_eig": worst, "worst_mu1": arg[0], "worst_mu2": arg[1]}


def cqlf_exists(A, B):
    """Shorten-Narendra test: do two Hurwitz 2 x 2 matrices share a quadratic Lyapunov function?

    For Hurwitz ``A, B`` in R^{2x2} a common ``E > 0`` with ``A^T E + E A < 0``
    and ``B^T E + E B < 0`` exists if and only if neither ``A B`` nor
    ``A B^-1`` has a negative real eigenvalue (Shorten & Narendra 2003,
    "On common quadratic Lyapunov functions for pairs of stable LTI
    systems whose system matrices are in companion form", IEEE TAC 48(4)).
    """
    def neg_real(M):
        ev = np.linalg.eigvals(M)
        scale = max(float(np.abs(ev).max()), 1e-300)
        return bool(np.any((np.abs(ev.imag) <= 1e-9 * scale) & (ev.real < 0)))

    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    return not (neg_real(A @ B) or neg_real(A @ np.linalg.inv(B)))


def max_mu1_ratio(lambda1, lambda2, rho1, mu2, hi=1e4):
    """Largest ``mu1_max / mu1_min`` for which ``A0(mu1_min)``, ``A0(mu1_max)`` share a CQLF.

    ``A0`` is affine in ``mu1`` (for fixed ``mu2``), so a common Lyapunov
    matrix of the two end points is one of the whole segment. Bisection on
    the ratio with :func:`cqlf_exists`; the answer does not depend on
    ``mu1_min`` (``A0(c mu1)`` is ``A0(mu1)`` rescaled in time and state).
    """
    A = eso_A0(lambda1, lambda2, rho1, 1.0, mu2)
    if cqlf_exists(A, eso_A0(lambda1, lambda2, rho1, hi, mu2)):
        return math.inf
    lo, up = 1.0, hi
    for _ in range(60):
        mid = math.sqrt(lo * up)
        if cqlf_exists(A, eso_A0(lambda1, lambda2, rho1, mid, mu2)):
            lo = mid
        else:
            up = mid
    return lo


def cqlf_kappa_threshold(rho1, mu2=3.0, hi=1e4):
    """Smallest ``kappa = lambda1^2 / (lambda2 mu2)`` for which a CQLF exists over ``mu1_max / mu1_min = hi``.

    :func:`max_mu1_ratio` depends on the gains only through ``kappa``
    (``A0`` scales with ``lambda1`` in time and with ``lambda2 / lambda1``
    in its second state); above this ``kappa`` the quadratic function (16)
    serves any range of ``|e1|``.
    """
    lo, up = 1e-3, 1e3
    for _ in range(60):
        mid = math.sqrt(lo * up)
        lam1 = math.sqrt(mid * mu2 * 400.0)
        if math.isinf(max_mu1_ratio(lam1, 400.0, rho1, mu2, hi=hi)):
            up = mid
        else:
            lo = mid
    return up


def find_common_lyapunov(mats, seed=0, n_starts=12):
    """Search ``E = L L^T`` (trace 1) minimising ``max eig(A^T E + E A)`` over ``mats``.

    Returns ``(E, worst)``; ``worst < 0`` means ``E`` is a common quadratic
    Lyapunov matrix of every matrix in ``mats``.
    """
    from scipy.optimize import minimize

    n = mats[0].shape[0]
    idx = np.tril_indices(n)

    def unpack(q):
        L = np.zeros((n, n))
        L[idx] = q
        E = L @ L.T + 1e-12 * np.eye(n)
        return E / np.trace(E)

    def cost(q):
        E = unpack(q)
        return max(float(np.linalg.eigvalsh(A.T @ E + E @ A).max()) for A in mats)

    rng = np.random.default_rng(seed)
    best = min((minimize(cost, x0, method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 4000})
                for x0 in rng.normal(size=(n_starts, len(idx[0])))), key=lambda r: r.fun)  # fmt: skip
    return unpack(best.x), float(best.fun)


def case_boundary(rho1):
    """``e1_star = rho1^(1/(1-rho1))``: ``rho1 mu1 = 1`` there (the Case 1/2 boundary, m)."""
    rho1 = check_in_interval("rho1", rho1, 0.5, 1.0)
    return rho1 ** (1.0 / (1.0 - rho1))


def finite_time_bound_27(lambda1, lambda2, rho1, mu2, beta2, e1_0, e2_0, Pd=None, mu1_lyap=None):
    """The finite-time bound (27) and the ultimate bound (32) of Theorem 1.

    Parameters
    ----------
    lambda1, lambda2, rho1 : float
        ESO gains and exponent.
    mu2 : float
        ``U cos(N)`` (m/s), the worst (smallest) value of the run.
    beta2 : float
        Bound on ``|beta'|`` (rad/s).
    e1_0, e2_0 : float
        Initial errors ``y_e - z1`` (m) and ``beta - z2`` (rad).
    Pd : ndarray, optional
        Right-hand side of (18) (default identity).
    mu1_lyap : float, optional
        ``mu1`` at which (18) is solved for ``E0`` (default ``1/rho1``, the
        case boundary, where ``A1 = I``).

    Returns
    -------
    dict
        ``E0`` and its singular values, ``sigma_min_A2``, ``v1``,
        ``rho_bar1``, ``Gamma1``, ``L1_0``, ``t1_bound`` (s; ``inf`` when
        ``rho_bar1 <= 0``, i.e. when (26) fails), ``v2`` (the ball of (32)),
        ``e1_star`` and ``theta_star`` (case boundary), and the check of
        the paper's step (23) over the Case-1 range of ``mu1``.
    """
    lambda1 = check_positive("lambda1", lambda1)
    lambda2 = check_positive("lambda2", lambda2)
    rho1 = check_in_interval("rho1", rho1, 0.5, 1.0)
    beta2 = check_positive("beta2", beta2, allow_zero=True)
    mu1_lyap = 1.0 / rho1 if mu1_lyap is None else check_positive("mu1_lyap", mu1_lyap)
    Pd = np.eye(2) if Pd is None else np.asarray(Pd, dtype=float)
    A0 = eso_A0(lambda1, lambda2, rho1, mu1_lyap, mu2)
    ly = solve_lyapunov_18(A0, Pd)
    E0 = ly["E0"]
    sv_E0 = np.linalg.svd(E0, compute_uv=False)
    s_min_E0, s_max_E0 = float(sv_E0.min()), float(sv_E0.max())
    s_min_A2 = float(np.linalg.svd(eso_A2(lambda1, lambda2, mu2), compute_uv=False).min())
    b0e0 = float(np.linalg.norm(B0.T @ E0))
    v1 = rho1 ** (rho1 / (1.0 - rho1))
    rho_bar1 = 2.0 * v1 * s_min_A2 * s_min_E0 - 2.0 * beta2 * b0e0
    gamma1 = rho_bar1 / math.sqrt(s_max_E0)
    theta0 = np.array([sig(e1_0, rho1), e2_0])
    L1_0 = float(theta0 @ E0 @ theta0)
    t1 = 2.0 * math.sqrt(L1_0) / gamma1 if gamma1 > 0 else math.inf
    e1s = case_boundary(rho1)
    # The paper's step (23): sigma_min(P_d) >= 2 rho1 mu1 sigma_min(A2) sigma_min(E0),
    # with P_d(mu1) = -(A0(mu1)^T E0 + E0 A0(mu1)) for the fixed E0, over Case 1
    # (|e1| from e1_star to 100 m: mu1 from 1/rho1 down to 100^(rho1 - 1)).
    worst_ratio = math.inf
    for m1 in np.geomspace(100.0 ** (rho1 - 1.0), 1.0 / rho1, 25):
        A = eso_A0(lambda1, lambda2, rho1, m1, mu2)
        lam_min = float(np.linalg.eigvalsh(-(A.T @ E0 + E0 @ A)).min())
        claim = 2.0 * rho1 * m1 * s_min_A2 * s_min_E0
        worst_ratio = min(worst_ratio, lam_min / claim)
    return {
        "E0": E0,
        "lyap_residual": ly["residual"],
        "sigma_min_E0": s_min_E0,
        "sigma_max_E0": s_max_E0,
        "sigma_min_A2": s_min_A2,
        "B0T_E0_norm": b0e0,
        "v1": v1,
        "rho_bar1": rho_bar1,
        "Gamma1": gamma1,
        "L1_0": L1_0,
        "t1_bound": t1,
        "v2": (beta2 * b0e0) / (s_min_A2 * s_min_E0),
        "e1_star": e1s,
        "theta_star": e1s**rho1,
        "step23_ratio_min": worst_ratio,
        "step23_holds": bool(worst_ratio >= 1.0),
    }


def simulate_eso_error(lambda1, lambda2, rho1, mu2, e1_0, e2_0, t_final=5.0, dt=1e-4, h=0.0):
    """Integrate the error dynamics (15) with constant ``mu2`` and ``beta' = h`` (RK4).

    Returns
    -------
    t, e1, e2 : ndarray
        Time (s) and the two errors (m, rad).
    """

    def f(e):
        c = sig(e[0], rho1)
        return np.array([mu2 * e[1] - lambda1 * c, -lambda2 * c + h])

    n = int(round(t_final / dt))
    out = np.empty((n + 1, 2))
    e = np.array([e1_0, e2_0], dtype=float)
    out[0] = e
    for k in range(n):
        k1 = f(e)
        k2 = f(e + 0.5 * dt * k1)
        k3 = f(e + 0.5 * dt * k2)
        k4 = f(e + dt * k3)
        e = e + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[k + 1] = e
    return np.arange(n + 1) * dt, out[:, 0], out[:, 1]


def tsm_reaching_time(psi_tilde0, a, b, p1, q1):
    """Time to reach ``psi_tilde = 0`` on ``s_psi = 0`` (the bound after (49), s).

    ``psi_tilde' = -a psi_tilde - b psi_tilde^(p1/q1)`` reaches 0 at
    ``q1 / (a (q1 - p1)) ln((a |psi_tilde0|^((q1 - p1)/q1) + b) / b)``.
    """
    x = abs(float(psi_tilde0)) ** ((q1 - p1) / q1)
    return q1 / (a * (q1 - p1)) * math.log((a * x + b) / b)


def surge_convergence_time(u_tilde0, k2, rho5):
    """Finite time of ``u_tilde' = -k2 sig^rho5(u_tilde)`` (Theorem 4, (51)), s.

    ``L_su = u_tilde^2 / 2`` obeys ``L_su' = -k2 2^((1+rho5)/2) L_su^((1+rho5)/2)``,
    which reaches 0 at ``|u_tilde0|^(1-rho5) / (k2 (1 - rho5))``.
    """
    return abs(float(u_tilde0)) ** (1.0 - rho5) / (k2 * (1.0 - rho5))


def gain_map(lambda1s, lambda2s, rho1, mu1_range, mu2_range, n=9):
    """Worst ``max Re eig(A0)`` over the ``mu`` box on a ``(lambda1, lambda2)`` grid.

    Returns
    -------
    ndarray
        ``(len(lambda2s), len(lambda1s))``; negative where ``A0`` is Hurwitz
        for every ``mu1, mu2`` of the box.
    """
    Z = np.empty((len(lambda2s), len(lambda1s)))
    for j, l2 in enumerate(lambda2s):
        for i, l1 in enumerate(lambda1s):
            Z[j, i] = a0_hurwitz_check(l1, l2, rho1, mu1_range, mu2_range, n=n)["max_real_eig"]
    return Z


def plot_gain_map(path, rho1, mu1_range, mu2_range, paper=(20.0, 400.0), n_grid=61):
    """Figure: where ``A0`` is Hurwitz in the ``(lambda1, lambda2)`` plane.

    Two panels: the ship moving forward (``mu2`` of the run) and the same
    gains with ``mu2`` extended to negative values (heading more than
    90 deg off the path tangent), where ``A0`` loses the Hurwitz property.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    l1s = np.linspace(-10.0, 50.0, n_grid)
    l2s = np.linspace(-200.0, 1000.0, n_grid)
    panels = [
        (f"Hurwitz: mu2 in [{mu2_range[0]:.2f}, {mu2_range[1]:.2f}] m/s (the run)", mu2_range),
        ("Hurwitz: mu2 in [-0.5, 3.1] m/s (incl. |N| > 90 deg)", (-0.5, max(3.1, mu2_range[1]))),
    ]
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.6), constrained_layout=True)
    for ax, (title, m2r) in zip(axes[:2], panels):
        Z = gain_map(l1s, l2s, rho1, mu1_range, m2r, n=7)
        lim = np.nanmax(np.abs(Z))
        pc = ax.pcolormesh(l1s, l2s, np.sign(Z) * np.log10(1 + np.abs(Z)), cmap="RdBu_r", shading="auto",
                           vmin=-math.log10(1 + lim), vmax=math.log10(1 + lim))  # fmt: skip
        ax.contour(l1s, l2s, Z, levels=[0.0], colors="k", linewidths=1.5)
        ax.plot(*paper, "k*", ms=12, label=f"paper ({paper[0]:g}, {paper[1]:g})")
        ax.set_xlabel("lambda1")
        ax.set_ylabel("lambda2")
        ax.set_title(title, fontsize=9)
        ax.legend(loc="upper left", fontsize=8)
    fig.colorbar(pc, ax=axes[:2], label="sign * log10(1 + |max Re eig A0|) (blue: Hurwitz)", shrink=0.9)
    # Third panel: where one quadratic Lyapunov function (16) covers the mu1 range.
    m2 = float(mu2_range[0])
    kap = np.geomspace(1e-3, 1e2, 121)
    ratios = np.array([max_mu1_ratio(math.sqrt(k * m2 * 400.0), 400.0, rho1, m2) for k in kap])
    logr = np.log10(np.where(np.isfinite(ratios), ratios, 1e4))
    L1p, L2p = np.meshgrid(np.linspace(0.5, 50.0, n_grid), np.linspace(10.0, 1000.0, n_grid))
    R = np.interp(np.log10(L1p**2 / (L2p * m2)), np.log10(kap), logr)
    ax = axes[2]
    pc3 = ax.pcolormesh(L1p, L2p, R, cmap="viridis", shading="auto", vmin=0, vmax=4)
    run_ratio = float(mu1_range[1]) / float(mu1_range[0])
    full_ratio = 30.0 ** (1.0 - rho1) / 1e-6 ** (1.0 - rho1)
    cs = ax.contour(L1p, L2p, R, levels=sorted({math.log10(run_ratio), math.log10(full_ratio)}), colors=["w", "r"])
    ax.clabel(cs, fmt={cs.levels[0]: "run's mu1 range", **({cs.levels[1]: "|e1| 1e-6..30 m"} if len(cs.levels) > 1 else {})},
              fontsize=7)  # fmt: skip
    ax.plot(*paper, "k*", ms=12)
    ax.set_xlabel("lambda1")
    ax.set_ylabel("lambda2")
    ax.set_title(f"log10 of the largest mu1_max/mu1_min with a common E0 (mu2 = {m2:.2f});\n"
                 "a common quadratic L1 exists to the right of a line", fontsize=9)  # fmt: skip
    fig.colorbar(pc3, ax=axes[2], label="log10 max mu1 ratio (4 = unbounded)")
    fig.suptitle(f"A0 of (17), worst case over mu1 in [{mu1_range[0]:.2f}, {mu1_range[1]:.2f}], rho1 = {rho1}")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def error_dynamics_eigenvalues(speed=3.0, slope=None, params=None):
    """Eigenvalues of each subsystem's linearised error dynamics.

    ``sig^rho(x)`` has no slope at 0; each term is replaced by ``g x`` with
    the local slope ``g`` given per exponent key (``slope`` maps ``"rho1"``
    ... ``"rho6"`` to ``g``; default 1, i.e. exponents set to 1). The
    error dynamics (derivations in the blocks' docstrings):

    * ESO (15): ``s^2 + rho1 g1 lambda1 s + rho1 g1 U lambda2`` ... written
      as ``A0`` with ``mu1 = g1``, ``mu2 = U``;
    * FT-LOS + path law (34)-(35): ``y_e' = -U g2 y_e / Delta``,
      ``x_e' = -k1 g2 x_e``;
    * FGO (47): ``s^2 + lambda3 g3 s + lambda4 g3`` (surge), the same with
      ``lambda5, lambda6, g4`` (yaw);
    * surge (48): ``u_tilde' = -k2 g5 u_tilde``;
    * heading (49)-(50): ``s_psi' = -k4 g6 s_psi`` and, on ``s_psi = 0``,
      ``psi_tilde' = -(a + b l1) psi_tilde`` (``l1`` the slope of the
      bounded TSM term at 0);
    * command filter: ``(s + omega_f)^2`` for ``zeta_f = 1``;
    * ALOS: ``s^2 + (U/Delta) s + gamma U^2``; ILOS:
      ``s^2 + (U/Delta) s + U sigma / Delta^2``.

    Returns
    -------
    dict
        Subsystem -> list of complex eigenvalues (1/s).
    """
    from amsv_blocks.systems.scenario import PAPER_SCENARIO

    p = {}
    for mod in (eso_mod, los_mod, fgo_mod, surge_mod, heading_mod, cf_mod, alos_mod, ilos_mod):
        p.update(mod.DEFAULT_PARAMS)
    # The scenario's values (Delta, omega_f, k1, ...), as in the simulated loops.
    for guidance in ("ft-eso-los", "alos", "ilos"):
        p.update(PAPER_SCENARIO.block_params(guidance))
    if params:
        p.update(params)
    g = {f"rho{i}": 1.0 for i in range(1, 7)}
    if slope:
        g.update(slope)
    U = float(speed)
    alpha = p["p1"] / p["q1"]
    l1 = (2.0 - alpha) * p["eps_tsm"] ** (alpha - 1.0)

    def roots(*c):
        return [complex(z) for z in np.roots(c)]

    return {
        "eso": [complex(z) for z in np.linalg.eigvals(eso_A0(p["lambda1"], p["lambda2"], p["rho1"], g["rho1"], U))],
        "los_cross_track": [complex(-U * g["rho2"] / p["Delta"])],
        "path_point_along_track": [complex(-p["k1"] * g["rho2"])],
        "fgo_surge": roots(1.0, p["lambda3"] * g["rho3"], p["lambda4"] * g["rho3"]),
        "fgo_yaw": roots(1.0, p["lambda5"] * g["rho4"], p["lambda6"] * g["rho4"]),
        "surge": [complex(-p["k2"] * g["rho5"])],
        "heading_surface": [complex(-p["k4"] * g["rho6"])],
        "heading_on_surface": [complex(-(p["a_tsm"] + p["b_tsm"] * l1))],
        "command_filter": roots(1.0, 2.0 * p["zeta_f"] * p["omega_f"], p["omega_f"] ** 2),
        "alos": roots(1.0, U / p["Delta_alos"], p["gamma_alos"] * U * U),
        "ilos": roots(1.0, U / p["Delta_ilos"], U * p["sigma_ilos"] / p["Delta_ilos"] ** 2),
    }


def _c(z):
    return [float(z.real), float(z.imag)]


def run_stability(out_dir, mu=None, beta2=None, quick=False):
    """All the checks of this module with the paper's gains; writes the gain map.

    Parameters
    ----------
    out_dir : path
        Output folder.
    mu : dict, optional
        ``mu_range`` of a simulated run (default: ``|e1|`` from 1e-6 m to
        30 m, ``U`` 2.5-3.1 m/s, ``|N| <= 30 deg``).
    beta2 : float, optional
        Bound on ``|beta'|`` of the run (rad/s; default 1e-3).
    quick : bool
        Coarser gain map.

    Returns
    -------
    dict
        ``files``, ``data``, ``markdown`` (as a report stage).
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    p = eso_mod.DEFAULT_PARAMS
    l1, l2, rho1 = p["lambda1"], p["lambda2"], p["rho1"]
    if mu is None:
        mu = {"mu1_min": 30.0 ** (rho1 - 1.0), "mu1_max": 1e-6 ** (rho1 - 1.0),
              "mu2_min": 2.5 * math.cos(math.radians(30.0)), "mu2_max": 3.1}  # fmt: skip
    beta2 = 1e-3 if beta2 is None else float(beta2)
    m1r, m2r = (mu["mu1_min"], mu["mu1_max"]), (mu["mu2_min"], mu["mu2_max"])
    hw = a0_hurwitz_check(l1, l2, rho1, m1r, m2r)
    ft = finite_time_bound_27(l1, l2, rho1, m2r[0], beta2, e1_0=5.0, e2_0=math.radians(2.0))
    com = common_lyapunov_check(ft["E0"], l1, l2, rho1, m1r, m2r)
    verts = [eso_A0(l1, l2, rho1, a, b) for a in m1r for b in m2r]
    cq = {
        "exists_shorten_narendra": bool(all(cqlf_exists(verts[0 + j], verts[2 + j]) for j in (0, 1))),
        "max_mu1_ratio": {f"{m2:.3g}": max_mu1_ratio(l1, l2, rho1, m2) for m2 in m2r},
        "mu1_ratio_of_box": m1r[1] / m1r[0],
    }
    _E, cq["best_search_max_eig"] = find_common_lyapunov(verts, n_starts=4 if quick else 12)
    cq["kappa_paper"] = l1**2 / (l2 * m2r[0])
    cq["kappa_threshold"] = cqlf_kappa_threshold(rho1, m2r[0])
    # Measured time to leave Case 1 from the same start (beta' = 0 in the run).
    t, e1, e2 = simulate_eso_error(l1, l2, rho1, m2r[0], 5.0, math.radians(2.0), t_final=2.0 if quick else 5.0)
    th = np.hypot(np.sign(e1) * np.abs(e1) ** rho1, e2)
    inside = np.nonzero(th < ft["theta_star"])[0]
    t1_meas = float(t[inside[0]]) if inside.size else math.inf
    below = {tol: (float(t[np.argmax(th < tol)]) if np.any(th < tol) else math.inf) for tol in (1e-3, 1e-6)}
    ft0 = finite_time_bound_27(l1, l2, rho1, m2r[0], 0.0, e1_0=5.0, e2_0=math.radians(2.0))
    fig = plot_gain_map(out / "a0_gain_map.png", rho1, m1r, m2r, n_grid=31 if quick else 61)
    eig = error_dynamics_eigenvalues(speed=m2r[1])
    data = {
        "a0": {k: v for k, v in hw.items()},
        "lyap_18": {"E0": ft["E0"].tolist(), "residual": ft["lyap_residual"], "E0_eigs": np.linalg.eigvalsh(ft["E0"]).tolist()},
        "common_lyapunov": com,
        "cqlf": cq,
        "bound_27": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in ft.items() if k != "E0"},
        "bound_27_beta2_0": {"t1_bound": ft0["t1_bound"], "rho_bar1": ft0["rho_bar1"]},
        "beta2": beta2,
        "eso_error_run": {"e1_0": 5.0, "e2_0_deg": 2.0, "t1_measured": t1_meas,
                          "t_theta_below_1e-3": below[1e-3], "t_theta_below_1e-6": below[1e-6]},  # fmt: skip
        "error_dynamics_eigs": {k: [_c(z) for z in v] for k, v in eig.items()},
        "tsm_reaching_time_10deg": tsm_reaching_time(math.radians(10.0), 5.0, 0.5, 7, 9),
        "surge_time_0p5": surge_convergence_time(0.5, 20.0, 0.9),
    }
    md = [
        f"ESO gains lambda1 = {l1:g}, lambda2 = {l2:g}, rho1 = {rho1:g}; mu1 in [{m1r[0]:.3g}, {m1r[1]:.3g}], "
        f"mu2 = U cos N in [{m2r[0]:.3g}, {m2r[1]:.3g}] m/s.",
        "",
        f"* A0 of (17) Hurwitz over that box: **{hw['hurwitz']}** (worst max Re eig {hw['max_real_eig']:.3g} 1/s "
        f"at mu1 = {hw['worst_mu1']:.3g}, mu2 = {hw['worst_mu2']:.3g}; least damping {hw['min_damping']:.3f}).",
        f"* Lyapunov equation (18) with P_d = I at mu1 = 1/rho1: E0 eigenvalues "
        f"{', '.join(f'{v:.4g}' for v in np.linalg.eigvalsh(ft['E0']))}, relative residual {ft['lyap_residual']:.1e}.",
        f"* The same E0 for the whole mu box (what the proof needs): max eig of A0^T E0 + E0 A0 = "
        f"{com['max_eig']:.3g} -> common Lyapunov matrix: **{com['common']}**.",
        f"* Does *any* common quadratic Lyapunov matrix exist on that box? Shorten-Narendra test: "
        f"**{cq['exists_shorten_narendra']}**; it exists only while mu1_max / mu1_min < "
        f"{min(cq['max_mu1_ratio'].values()):.3g} (the box has {cq['mu1_ratio_of_box']:.3g}, i.e. |e1| over "
        f"{cq['mu1_ratio_of_box'] ** (1 / (1 - rho1)):.2g}x); numerical search: best max eig {cq['best_search_max_eig']:.3g} "
        f"(trace-1 E). The ratio depends on the gains only through kappa = lambda1^2 / (lambda2 mu2) "
        f"(paper: {cq['kappa_paper']:.3g}); from kappa = {cq['kappa_threshold']:.3g} on, (16) serves any |e1| range.",
        f"* Paper's step (23) over Case 1: min ratio lambda_min(P_d(mu1)) / (2 rho1 mu1 sigma_min(A2) sigma_min(E0)) = "
        f"{ft['step23_ratio_min']:.3g} (holds: {ft['step23_holds']}).",
        f"* Bound (27) from e1 = 5 m, e2 = 2 deg, beta2 = {beta2:g} rad/s: v1 = {ft['v1']:.3f}, "
        f"rho_bar1 = {ft['rho_bar1']:.3g}, Gamma1 = {ft['Gamma1']:.3g}, t1 <= {ft['t1_bound']:.3g} s "
        f"(beta2 = 0: {ft0['t1_bound']:.3g} s); measured time to |theta| < {ft['theta_star']:.3f} "
        f"(Case 2, |e1| < {ft['e1_star']:.3f} m): {t1_meas:.3g} s; |theta| < 1e-6 after {below[1e-6]:.3g} s.",
        f"* Ultimate ball (32): |theta| <= v2 = {ft['v2']:.3g}.",
        "",
        "Subsystem error dynamics, exponents set to 1 (eigenvalues, 1/s):",
        "",
        "| subsystem | eigenvalues |",
        "|---|---|",
    ]
    md += [f"| {k} | {', '.join(f'{z.real:.4g}{z.imag:+.4g}j' for z in v)} |" for k, v in eig.items()]
    md += ["", f"![A0 gain map]({fig.name})"]
    return {"files": [str(fig)], "data": data, "markdown": "\n".join(md)}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.stability", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    res = run_stability(args.out, quick=args.quick)
    print(res["markdown"])
    print(json.dumps(res["data"]["a0"], indent=1))


if __name__ == "__main__":
    main()
