"""Stability of the ESO (Theorem 1) and of each subsystem's error dynamics.

What this module checks, with the paper's numbering (EQUATIONS.md):

* the ESO matrix ``A0`` of (17),
  ``A0 = [[-rho1 mu1 lambda1, rho1 mu1 mu2], [-lambda2, 0]]`` with
  ``mu1 = |e1|^(rho1 - 1)`` and ``mu2 = U cos(N)``, is Hurwitz over the range
  of ``mu1``, ``mu2`` that occurs (``a0_hurwitz_check``). Its
  characteristic polynomial is ``s^2 + rho1 mu1 lambda1 s + rho1 mu1 mu2 lambda2``,
  so it is Hurwitz exactly when ``lambda1 mu1 > 0`` and ``lambda2 mu2 > 0``:
  for positive gains, whenever the ship moves forward along the path
  (``|N| < 90 deg``). The gain map (``gain_map``) shows the region;
* the Lyapunov equation (18) ``A0^T E0 + E0 A0 = -P_d`` solved with
  ``control.lyap`` and its residual (``solve_lyapunov_18``), and whether
  the one ``E0`` the proof uses is a *common* Lyapunov matrix for the whole
  family ``A0(mu1, mu2)`` (``analysis.common_lyapunov``): the proof needs
  it, the paper does not show it;
* the finite-time bound (27) on the time ``t1`` to leave Case 1
  (``finite_time_bound_27``), and the ultimate bound (32);
* the ``A0`` gain map (``gain_map``).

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

The study ``python -m amsv_blocks.analysis.studies.stability_report`` shows
these checks with the scenario's gains; the subsystems' error dynamics are
in ``analysis.error_dynamics``.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np

from amsv_blocks.utils import check_in_interval, check_positive, sig

__all__ = [
    "B0",
    "eso_A0",
    "eso_A2",
    "mu_range",
    "a0_hurwitz_check",
    "solve_lyapunov_18",
    "case_boundary",
    "finite_time_bound_27",
    "simulate_eso_error",
    "gain_map",
]

#: ``B0`` of (17): the unknown ``h = beta'`` enters the second error state.
B0 = np.array([[0.0], [1.0]])


def eso_A0(lambda1: float, lambda2: float, rho1: float, mu1: float, mu2: float) -> np.ndarray:
    """The matrix ``A0`` of (17) (2 x 2).

    Parameters
    ----------
    lambda1, lambda2, rho1 : float
        ESO gains and exponent of (14).
    mu1, mu2 : float
        ``|e1|^(rho1 - 1)`` and ``U cos(N)`` (m/s).

    Returns
    -------
    ndarray
        ``[[-rho1 mu1 lambda1, rho1 mu1 mu2], [-lambda2, 0]]``.
    """
    return np.array([[-rho1 * mu1 * lambda1, rho1 * mu1 * mu2], [-lambda2, 0.0]], dtype=float)


def eso_A2(lambda1: float, lambda2: float, mu2: float) -> np.ndarray:
    """The factor ``A2`` of (21), ``A0 = diag(rho1 mu1, 1) A2``.

    Parameters
    ----------
    lambda1, lambda2 : float
        ESO gains.
    mu2 : float
        ``U cos(N)`` (m/s).

    Returns
    -------
    ndarray
        ``[[-lambda1, mu2], [-lambda2, 0]]``.
    """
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


def parameter_grid(lo, hi, n, log=False):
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
    mu1s = parameter_grid(float(mu1_range[0]), float(mu1_range[1]), n, log=True)
    mu2s = parameter_grid(float(mu2_range[0]), float(mu2_range[1]), n)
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


def solve_lyapunov_18(A0: np.ndarray, Pd: np.ndarray | None = None) -> dict:
    """Solve (18) ``A0^T E0 + E0 A0 = -P_d`` with ``control.lyap``.

    ``control.lyap(A, Q)`` solves ``A X + X A^T + Q = 0``; (18) is that
    equation for ``A = A0^T``.

    Parameters
    ----------
    A0 : ndarray
        The matrix of (17).
    Pd : ndarray, optional
        Right-hand side (default identity).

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


def case_boundary(rho1: float) -> float:
    """``e1_star = rho1^(1/(1-rho1))``: ``rho1 mu1 = 1`` there (the Case 1/2 boundary, m).

    Parameters
    ----------
    rho1 : float
        ESO exponent, ``0.5 < rho1 < 1``.

    Returns
    -------
    float
        ``e1_star`` (m).
    """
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


def simulate_eso_error(lambda1, lambda2, rho1, mu2, e1_0, e2_0, t_final=5.0, dt=1e-4, h=0.0) -> tuple:
    """Integrate the error dynamics (15) with constant ``mu2`` and ``beta' = h`` (RK4).

    Parameters
    ----------
    lambda1, lambda2, rho1 : float
        ESO gains and exponent of (14).
    mu2 : float
        ``U cos(N)`` (m/s).
    e1_0, e2_0 : float
        Initial errors (m, rad).
    t_final, dt : float
        Run length and step (s).
    h : float
        Constant ``beta'`` (rad/s).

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


def gain_map(lambda1s, lambda2s, rho1, mu1_range, mu2_range, n: int = 9) -> np.ndarray:
    """Worst ``max Re eig(A0)`` over the ``mu`` box on a ``(lambda1, lambda2)`` grid.

    Parameters
    ----------
    lambda1s, lambda2s : array_like
        Grid of the gains.
    rho1 : float
        ESO exponent.
    mu1_range, mu2_range : (float, float)
        The box.
    n : int
        Grid points per axis of the box.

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
