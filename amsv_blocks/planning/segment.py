"""Path segments: polynomial-curvature spirals and straight lines (Section 3.1, (8)-(9)).

A spiral of order ``n`` starting at ``(x0, y0, theta0)`` is (8)::

    kappa(s) = sum_i a_i s^i
    theta(s) = theta0 + sum_i a_i s^(i+1) / (i+1)
    x(s) = x0 + int_0^s cos(theta),   y(s) = y0 + int_0^s sin(theta)

``Segment`` holds one (or a straight line) and evaluates it: heading and
curvature in closed form, positions by Gauss-Legendre quadrature, the peak
curvature and sharpness from the roots of its polynomials, the cost
``J = 1/2 int kappa^2 ds`` (9) in closed form (``spiral_cost``). The
boundary-value problem that finds the spiral joining two states is
``amsv_blocks.planning.spiral``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from amsv_blocks.checks import check_real

__all__ = ["Segment", "straight_segment", "spiral_cost", "gauss_legendre_01", "horner"]

# Gauss-Legendre rules on [0, 1].
_GL_CACHE: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def gauss_legendre_01(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``n``-point Gauss-Legendre rule on ``[0, 1]`` (cached): ``int_0^1 f ~ sum w f(t)``.

    Parameters
    ----------
    n : int
        Number of nodes, ``>= 1`` (exact for polynomials of degree ``2 n - 1``).

    Returns
    -------
    (ndarray, ndarray)
        Nodes ``t`` in ``(0, 1)`` and weights ``w`` (summing to 1); shared, do not modify.
    """
    rule = _GL_CACHE.get(n)
    if rule is None:
        t, w = np.polynomial.legendre.leggauss(n)
        rule = (0.5 * (t + 1.0), 0.5 * w)
        _GL_CACHE[n] = rule
    return rule


def horner(coeffs, s):
    """``sum_i coeffs[i] s^i`` for a scalar or an array ``s`` (Horner's scheme).

    Parameters
    ----------
    coeffs : sequence of float
        Coefficients, lowest power first.
    s : float or ndarray
        Where to evaluate.

    Returns
    -------
    float or ndarray
        The polynomial's value, of the shape of ``s``.
    """
    acc = 0.0 * s
    for c in reversed(coeffs):
        acc = acc * s + c
    return acc


@dataclass(frozen=True)
class Segment:
    """One piece of a path: a polynomial-curvature spiral or a straight line.

    Attributes
    ----------
    x0, y0 : float
        Start position (m).
    theta0 : float
        Start heading (rad, unwrapped along the path it belongs to).
    a : tuple of float
        Curvature coefficients, ``kappa(s) = sum_i a[i] s^i`` (``a[i]`` in
        ``1/m^(i+1)``), ``s`` the arc length from the segment start.
    length : float
        Arc length ``sf`` (m), ``>= 0``.
    kind : str
        ``"spiral"`` or ``"straight"``.
    """

    x0: float
    y0: float
    theta0: float
    a: tuple
    length: float
    kind: str = "spiral"

    @property
    def order(self) -> int:
        """Degree of the curvature polynomial."""
        return len(self.a) - 1

    @cached_property
    def theta_coeffs(self) -> tuple:
        """Coefficients of ``theta(s) - theta0`` (index = power of ``s``)."""
        return (0.0,) + tuple(ai / (i + 1) for i, ai in enumerate(self.a))

    def kappa(self, s):
        """Curvature (1/m) at arc length ``s`` from the segment start.

        Parameters
        ----------
        s : float or ndarray
            Arc length from the segment start (m).

        Returns
        -------
        float or ndarray
        """
        return horner(self.a, s)

    def dkappa(self, s):
        """Derivative ``d kappa / ds`` (1/m^2).

        Parameters
        ----------
        s : float or ndarray
            Arc length from the segment start (m).

        Returns
        -------
        float or ndarray
        """
        return horner(tuple(i * ai for i, ai in enumerate(self.a))[1:] or (0.0,), s)

    def theta(self, s):
        """Heading (rad, unwrapped) at arc length ``s``.

        Parameters
        ----------
        s : float or ndarray
            Arc length from the segment start (m).

        Returns
        -------
        float or ndarray
        """
        return self.theta0 + horner(self.theta_coeffs, s)

    def xy(self, s, panels: int | None = None):
        """Position at arc length(s) ``s`` by composite Gauss-Legendre quadrature.

        Accurate (about 1e-12 relative) for every ``s`` in ``[0, length]``;
        used to build tables and to check end states, not in hot loops.

        Parameters
        ----------
        s : float or array_like
            Arc length(s) from the segment start (m).
        panels : int, optional
            Panels of the composite rule (default from length and curvature).

        Returns
        -------
        x, y : float or ndarray
            Position (m).
        """
        s_arr = np.atleast_1d(np.asarray(s, dtype=float))
        tq, wq = gauss_legendre_01(12)
        if panels is None:
            kmax = self.max_abs_kappa()
            panels = max(1, int(math.ceil(max(self.length / 50.0, self.length * kmax / 0.5))))
        # Integrate each s over [0, s] with ``panels`` equal panels.
        edges = np.linspace(0.0, 1.0, panels + 1)
        u = (edges[:-1, None] + np.diff(edges)[:, None] * tq[None, :]).ravel()  # in [0, 1]
        w = (np.diff(edges)[:, None] * wq[None, :]).ravel()
        pts = s_arr[:, None] * u[None, :]
        th = self.theta(pts)
        x = self.x0 + s_arr * (np.cos(th) @ w)
        y = self.y0 + s_arr * (np.sin(th) @ w)
        if np.ndim(s) == 0:
            return float(x[0]), float(y[0])
        return x, y

    def max_abs_kappa(self) -> float:
        """Largest ``|kappa|`` on the segment, sampled at 65 points (computed once).

        Returns
        -------
        float
            At most ``peak_abs_kappa`` (the exact value).
        """
        return self._kmax

    @cached_property
    def _kmax(self) -> float:
        if len(self.a) == 1 or self.length == 0.0:
            return abs(self.a[0])
        s = np.linspace(0.0, self.length, 65)
        return float(np.max(np.abs(self.kappa(s))))

    def peak_abs_kappa(self) -> float:
        """Largest ``|kappa|`` on the segment, exact (ends and the roots of ``dkappa``).

        ``max_abs_kappa`` samples 65 points and sets the position table's
        knots; this one is for bounds that must hold (the planner's ``kappa_max``).

        Returns
        -------
        float
            ``max |kappa(s)|`` over ``[0, length]`` (1/m).
        """
        return _abs_max(self.a, self.length)

    def peak_abs_dkappa(self) -> float:
        """Largest ``|d kappa / ds|`` on the segment (1/m^2), exact.

        Returns
        -------
        float
            The sharpness bound the segment needs.
        """
        return _abs_max(tuple(i * ai for i, ai in enumerate(self.a))[1:] or (0.0,), self.length)

    def start_state(self) -> np.ndarray:
        """``[x, y, theta, kappa]`` at ``s = 0``.

        Returns
        -------
        ndarray, shape (4,)
        """
        return np.array([self.x0, self.y0, self.theta0, self.a[0]], dtype=float)

    def end_state(self) -> np.ndarray:
        """``[x, y, theta, kappa]`` at ``s = length``.

        Returns
        -------
        ndarray, shape (4,)
        """
        x, y = self.xy(self.length)
        return np.array([x, y, self.theta(self.length), self.kappa(self.length)], dtype=float)

    def cost(self) -> float:
        """``J = 1/2 int_0^sf kappa^2 ds`` (9), in closed form.

        Returns
        -------
        float
            The cost (1/m).
        """
        return spiral_cost(self.a, self.length)

    def shifted(self, u0: float, u1: float, x0: float, y0: float) -> "Segment":
        """The part ``[u0, u1]`` of this segment as a new segment.

        ``x0, y0`` is the position at ``u0`` (computed by the caller, who
        usually has it more cheaply and consistently from its own table).

        Parameters
        ----------
        u0, u1 : float
            The part, in arc length from this segment's start (m).
        x0, y0 : float
            Position at ``u0`` (m).

        Returns
        -------
        Segment
        """
        n = len(self.a)
        # Re-expand kappa(u0 + v) in powers of v (binomial theorem).
        b = [0.0] * n
        for i, ai in enumerate(self.a):
            for j in range(i + 1):
                b[j] += ai * math.comb(i, j) * u0 ** (i - j)
        return Segment(float(x0), float(y0), float(self.theta(u0)), tuple(b), float(u1 - u0), self.kind)


def _abs_max(coeffs, length: float) -> float:
    """``max |sum_i c_i s^i|`` over ``[0, length]``: the ends and the real roots of the derivative."""
    c = np.asarray(coeffs, dtype=float)
    cand = [0.0, float(length)]
    if c.size > 2:
        roots = np.polynomial.polynomial.polyroots(np.polynomial.polynomial.polyder(c))
        cand += [float(r.real) for r in np.atleast_1d(roots)
                 if abs(r.imag) <= 1e-9 * max(1.0, abs(r.real)) and 0.0 < r.real < length]
    return float(np.max(np.abs(np.polynomial.polynomial.polyval(np.array(cand), c))))


def spiral_cost(a, length: float) -> float:
    """``1/2 int_0^length (sum_i a_i s^i)^2 ds`` in closed form (the cost (9)).

    Parameters
    ----------
    a : sequence of float
        Curvature coefficients (``a[i]`` in ``1/m^(i+1)``).
    length : float
        Arc length (m).

    Returns
    -------
    float
        The cost (1/m).
    """
    n = len(a)
    total = 0.0
    for i in range(n):
        for j in range(n):
            total += a[i] * a[j] * length ** (i + j + 1) / (i + j + 1)
    return 0.5 * total


def straight_segment(x0: float, y0: float, theta0: float, length: float) -> Segment:
    """A straight line of ``length`` metres from ``(x0, y0)`` along ``theta0``.

    Parameters
    ----------
    x0, y0 : float
        Start (m).
    theta0 : float
        Heading (rad).
    length : float
        Length (m), ``>= 0``.

    Returns
    -------
    Segment
        ``kind="straight"``.

    Raises
    ------
    ValueError
        A non-finite value or a negative length (named).
    """
    arg = "straight_segment: argument"
    return Segment(check_real("x0", x0, label=arg), check_real("y0", y0, label=arg),
                   check_real("theta0", theta0, label=arg), (0.0,), check_real("length", length, low=0.0, label=arg),
                   "straight")
