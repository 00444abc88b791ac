"""Small helpers shared by every block.

One place each: the fractional power ``sig``, the angle wrap, and the
parameter checks and merges the block factories use. The strict checks of
the planners' and the avoidance code's options (no conversion of anything
but real numbers, bounds from a schema) are ``amsv_blocks.checks``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ._factory import compilable

__all__ = [
    "sig",
    "sig_s",
    "wrap_s",
    "wrap_angle",
    "merge_params",
    "check_positive",
    "check_finite",
    "check_in_interval",
    "check_limit",
]


_TWO_PI = 2.0 * math.pi


@compilable
def sig_s(x, a, w):
    """Scalar ``sig^a(x)``, exact (``w = 0``) or smoothed over a width ``w > 0``.

    Exact: ``|x|^a sign(x)``, 0 at 0 for any ``a >= 0`` (``a = 0`` is ``sgn``).
    Smoothed: ``x (x^2 + w^2)^((a - 1)/2)``, which equals ``sig^a(x)`` for
    ``|x| >> w`` and is differentiable at 0 (slope ``w^(a-1)``); this is how
    the blocks linearise their non-smooth terms (``smoothing`` widths).
    Compilable: block functions call it in both backends.

    Parameters
    ----------
    x : float
        Argument.
    a : float
        Exponent, ``a >= 0``.
    w : float
        Smoothing width in the units of ``x`` (0 = exact).

    Returns
    -------
    float
    """
    if w > 0.0:
        return x * (x * x + w * w) ** (0.5 * (a - 1.0))
    if x == 0.0:
        return 0.0
    return math.copysign(abs(x) ** a, x)


@compilable
def wrap_s(angle):
    """Scalar angle wrap to ``(-pi, pi]`` (compilable; see ``wrap_angle``).

    Parameters
    ----------
    angle : float
        Angle (rad).

    Returns
    -------
    float
    """
    w = angle - _TWO_PI * math.floor((angle + math.pi) / _TWO_PI)
    if w <= -math.pi:
        return w + _TWO_PI
    if w > math.pi:
        return w - _TWO_PI
    return w


def sig(x, a, w=0.0):
    """Fractional power ``sig^a(x) = |x|^a sign(x)``, vectorised.

    Safe at 0 for any ``a > 0`` (returns 0, never NaN). Scalars go through
    ``sig_s`` (the blocks' form), arrays through numpy.

    Parameters
    ----------
    x : float or array_like
        Argument.
    a : float
        Exponent, ``a > 0``.
    w : float, optional
        Smoothing width (0 = exact); see ``sig_s``.

    Returns
    -------
    float or ndarray
        ``|x|^a sign(x)``.
    """
    if isinstance(x, (float, int)) or np.ndim(x) == 0:  # scalar fast path first
        return sig_s(float(x), a, w)
    x = np.asarray(x, dtype=float)
    if w > 0.0:
        return x * (x * x + w * w) ** (0.5 * (a - 1.0))
    return np.sign(x) * np.abs(x) ** a


def wrap_angle(angle):
    """Wrap an angle (or an angle difference) to ``(-pi, pi]``.

    Parameters
    ----------
    angle : float or array_like
        Angle in radians.

    Returns
    -------
    float or ndarray
        The equivalent angle in ``(-pi, pi]``.
    """
    if isinstance(angle, (float, int)) or np.ndim(angle) == 0:
        return wrap_s(float(angle))
    a = np.asarray(angle, dtype=float)
    w = np.remainder(a + np.pi, 2.0 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


def merge_params(defaults: Mapping, overrides: Mapping | None, block: str) -> dict:
    """Merge user overrides into a block's defaults, rejecting unknown keys.

    Parameters
    ----------
    defaults : Mapping
        The block's ``DEFAULT_PARAMS``.
    overrides : Mapping or None
        User values; every key must exist in ``defaults``.
    block : str
        Block name, used in the error message.

    Returns
    -------
    dict
        A new dictionary (the defaults are never mutated).
    """
    merged = dict(defaults)
    if overrides:
        unknown = sorted(set(overrides) - set(defaults))
        if unknown:
            raise ValueError(
                f"{block}: unknown parameter(s) {unknown}; known: {sorted(defaults)}"
            )
        merged.update(overrides)
    return merged


def check_finite(name: str, value) -> float:
    """Return ``value`` as float, or raise ``ValueError`` naming it if not finite.

    Parameters
    ----------
    name : str
        Parameter name used in the message.
    value : float
        The value to check.

    Returns
    -------
    float
        ``value`` as a finite float.

    Raises
    ------
    ValueError
        ``value`` is not a real number, or is NaN or infinite.
    """
    if isinstance(value, (str, bytes, bool)):  # "10" or True is a mistake, not a number
        raise ValueError(f"parameter {name!r} must be a real number, got {value!r} ({type(value).__name__})")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"parameter {name!r} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"parameter {name!r} must be finite, got {value!r}")
    return v


def check_positive(name: str, value, allow_zero: bool = False) -> float:
    """Return ``value`` as float, or raise ``ValueError`` naming it if not positive.

    Parameters
    ----------
    name : str
        Parameter name used in the message.
    value : float
        The value to check.
    allow_zero : bool
        Accept ``0`` too.

    Returns
    -------
    float
        ``value`` as a finite float, ``> 0`` (``>= 0`` with ``allow_zero``).

    Raises
    ------
    ValueError
        ``value`` is not finite, or not positive.
    """
    v = check_finite(name, value)
    if v < 0 or (v == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"parameter {name!r} must be {bound}, got {value!r}")
    return v


def check_in_interval(name: str, value, low: float, high: float) -> float:
    """Return ``value`` as float, or raise ``ValueError`` unless ``low < value < high``.

    Parameters
    ----------
    name : str
        Parameter name used in the message.
    value : float
        The value to check.
    low, high : float
        The open interval's ends.

    Returns
    -------
    float
        ``value`` as a float inside ``(low, high)``.

    Raises
    ------
    ValueError
        ``value`` is not finite or lies outside the open interval.
    """
    v = check_finite(name, value)
    if not (low < v < high):
        raise ValueError(f"parameter {name!r} must lie in ({low}, {high}), got {value!r}")
    return v


def check_limit(name: str, value) -> float:
    """Return a positive bound as float; ``inf`` is allowed and means "no limit".

    Parameters
    ----------
    name : str
        Parameter name used in the message.
    value : float
        The bound; ``inf`` for none.

    Returns
    -------
    float
        ``value`` as a float ``> 0`` (possibly ``inf``).

    Raises
    ------
    ValueError
        NaN, zero, negative or non-numeric values; the message names the parameter.
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"parameter {name!r} must be a real number, got {value!r}") from None
    if math.isnan(v) or v <= 0:
        raise ValueError(f"parameter {name!r} must be > 0 (inf = no limit), got {value!r}")
    return v
