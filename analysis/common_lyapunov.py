"""Common quadratic Lyapunov functions of the ESO's family ``A0(mu1, mu2)`` (17).

The proof of Theorem 1 uses one ``E0`` while ``mu1 = |e1|^(rho1 - 1)``
changes with the error. These functions check whether a given ``E0`` is
common to the whole box (``common_lyapunov_check``), whether *any*
common quadratic Lyapunov function exists (the Shorten-Narendra test for
2 x 2 pairs, ``cqlf_exists``, ``max_mu1_ratio``,
``cqlf_kappa_threshold``) and search one numerically
(``find_common_lyapunov``).
"""

from __future__ import annotations

import math

import numpy as np

from .stability import parameter_grid, eso_A0

__all__ = ["common_lyapunov_check", "cqlf_exists", "max_mu1_ratio", "cqlf_kappa_threshold", "find_common_lyapunov"]


def common_lyapunov_check(E0, lambda1, lambda2, rho1, mu1_range, mu2_range, n: int = 41) -> dict:
    """Does one ``E0`` make ``A0(mu1, mu2)^T E0 + E0 A0(mu1, mu2) < 0`` on the whole box?

    The proof of Theorem 1 uses a single ``E0`` while ``mu1`` changes with
    ``e1``; this is what it needs. ``A0`` is affine in ``mu1`` for fixed
    ``mu2`` (and the condition is an LMI in ``A0``), so checking the grid
    is conservative only between the grid lines.

    Parameters
    ----------
    E0 : ndarray
        Candidate Lyapunov matrix.
    lambda1, lambda2, rho1 : float
        ESO gains and exponent of (14).
    mu1_range, mu2_range : (float, float)
        The box.
    n : int
        Grid points per axis.

    Returns
    -------
    dict
        ``common`` (bool), ``max_eig`` of the symmetric part over the box
        (negative when ``E0`` is common), and where it occurs.
    """
    E0 = np.asarray(E0, dtype=float)
    worst, arg = -math.inf, (None, None)
    for m1 in parameter_grid(float(mu1_range[0]), float(mu1_range[1]), n, log=True):
        for m2 in parameter_grid(float(mu2_range[0]), float(mu2_range[1]), n):
            A0 = eso_A0(lambda1, lambda2, rho1, m1, m2)
            w = float(np.linalg.eigvalsh(A0.T @ E0 + E0 @ A0).max())
            if w > worst:
                worst, arg = w, (float(m1), float(m2))
    return {"common": bool(worst < 0.0), "max_eig": worst, "worst_mu1": arg[0], "worst_mu2": arg[1]}


def cqlf_exists(A: np.ndarray, B: np.ndarray) -> bool:
    """Shorten-Narendra test: do two Hurwitz 2 x 2 matrices share a quadratic Lyapunov function?

    For Hurwitz ``A, B`` in R^{2x2} a common ``E > 0`` with ``A^T E + E A < 0``
    and ``B^T E + E B < 0`` exists if and only if neither ``A B`` nor
    ``A B^-1`` has a negative real eigenvalue (Shorten & Narendra 2003,
    "On common quadratic Lyapunov functions for pairs of stable LTI
    systems whose system matrices are in companion form", IEEE TAC 48(4)).

    Parameters
    ----------
    A, B : ndarray
        Hurwitz 2 x 2 matrices.

    Returns
    -------
    bool
        Whether a common quadratic Lyapunov function exists.
    """
    def neg_real(M):
        ev = np.linalg.eigvals(M)
        scale = max(float(np.abs(ev).max()), 1e-300)
        return bool(np.any((np.abs(ev.imag) <= 1e-9 * scale) & (ev.real < 0)))

    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    return not (neg_real(A @ B) or neg_real(A @ np.linalg.inv(B)))


def max_mu1_ratio(lambda1: float, lambda2: float, rho1: float, mu2: float, hi: float = 1e4) -> float:
    """Largest ``mu1_max / mu1_min`` for which ``A0(mu1_min)``, ``A0(mu1_max)`` share a CQLF.

    ``A0`` is affine in ``mu1`` (for fixed ``mu2``), so a common Lyapunov
    matrix of the two end points is one of the whole segment. Bisection on
    the ratio with ``cqlf_exists``; the answer does not depend on
    ``mu1_min`` (``A0(c mu1)`` is ``A0(mu1)`` rescaled in time and state).

    Parameters
    ----------
    lambda1, lambda2, rho1 : float
        ESO gains and exponent of (14).
    mu2 : float
        ``U cos(N)`` (m/s).
    hi : float
        Largest ratio tried.

    Returns
    -------
    float
        The ratio (``inf`` when even ``hi`` shares one).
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


def cqlf_kappa_threshold(rho1: float, lambda2: float, mu2: float = 3.0, hi: float = 1e4) -> float:
    """Smallest ``kappa = lambda1^2 / (lambda2 mu2)`` for which a CQLF exists over ``mu1_max / mu1_min = hi``.

    ``max_mu1_ratio`` depends on the gains only through ``kappa``
    (``A0`` scales with ``lambda1`` in time and with ``lambda2 / lambda1``
    in its second state); above this ``kappa`` the quadratic function (16)
    serves any range of ``|e1|``.

    Parameters
    ----------
    rho1 : float
        ESO exponent.
    lambda2 : float
        The ESO's ``lambda2``, held while ``lambda1`` moves ``kappa`` (the
        answer does not depend on it).
    mu2 : float
        ``U cos(N)`` (m/s).
    hi : float
        ``mu1`` ratio to cover.

    Returns
    -------
    float
        The threshold ``kappa``.
    """
    lo, up = 1e-3, 1e3
    for _ in range(60):
        mid = math.sqrt(lo * up)
        lam1 = math.sqrt(mid * mu2 * lambda2)
        if math.isinf(max_mu1_ratio(lam1, lambda2, rho1, mu2, hi=hi)):
            up = mid
        else:
            lo = mid
    return up


def find_common_lyapunov(mats, seed: int = 0, n_starts: int = 12) -> tuple:
    """Search ``E = L L^T`` (trace 1) minimising ``max eig(A^T E + E A)`` over ``mats``.

    Parameters
    ----------
    mats : sequence of ndarray
        Square matrices of one size.
    seed : int
        Seed of the random starts.
    n_starts : int
        Nelder-Mead starts.

    Returns
    -------
    tuple
        ``(E, worst)``; ``worst < 0`` means ``E`` is a common quadratic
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
