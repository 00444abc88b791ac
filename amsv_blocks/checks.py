"""Strict option checks: the planners', the avoidance code's and the online replanner's options.

Unlike a bare ``float(value)``, these refuse strings, booleans, ``None``
and anything else that is not a real number (``"10"`` is a typo for ``10``,
not a number to coerce), so a bad option is reported where it is given,
naming the option, instead of failing later inside numpy with a message that
names nothing. ``check_params`` checks a merged option set against a schema
of bounds in one call.

The blocks' parameters go through ``amsv_blocks.utils``' checks instead
(``check_finite``, ``check_positive``, ``check_in_interval``,
``check_limit``): those convert anything ``float`` accepts but strings and
booleans, and ``check_limit`` takes ``inf`` as "no limit", as a block's
parameter set does.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["check_real", "check_int", "check_choice", "check_params"]


def _describe(value) -> str:
    return f"{value!r} ({type(value).__name__})"


def check_real(
    name: str,
    value,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    label: str = "option",
) -> float:
    """``value`` as a finite float within optional bounds, or ``ValueError`` naming ``name``.

    Parameters
    ----------
    name : str
        The option's name, quoted in the message.
    value : object
        A real number (Python or numpy); strings, booleans and ``None`` are refused.
    low, high : float, optional
        Bounds (``None``: unbounded).
    low_open, high_open : bool
        Exclude the bound itself.
    label : str
        What ``name`` is, for the message (``"option"``, ``"project: argument"``).

    Returns
    -------
    float

    Raises
    ------
    ValueError
        Not a real number, not finite, or out of range.
    """
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value.item()
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{label} {name!r} must be a real number, got {_describe(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{label} {name!r} must be finite, got {value!r}")
    below = low is not None and (v <= low if low_open else v < low)
    above = high is not None and (v >= high if high_open else v > high)
    if below or above:
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        interval = f"{'(' if low_open or low is None else '['}{lo}, {hi}{')' if high_open or high is None else ']'}"
        raise ValueError(f"{label} {name!r} must lie in {interval}, got {value!r}")
    return v


def check_int(name: str, value, *, low: int | None = None, high: int | None = None, label: str = "option") -> int:
    """``value`` as an int within optional bounds, or ``ValueError`` naming ``name``.

    Integral floats such as ``3.0`` are accepted; ``2.5``, strings and booleans are not.

    Parameters
    ----------
    name : str
        The option's name.
    value : object
        An integer.
    low, high : int, optional
        Inclusive bounds.
    label : str
        What ``name`` is, for the message.

    Returns
    -------
    int

    Raises
    ------
    ValueError
        Not an integer or out of range.
    """
    ok = not isinstance(value, bool) and isinstance(value, numbers.Real)
    if ok and not isinstance(value, numbers.Integral):
        ok = math.isfinite(float(value)) and float(value).is_integer()
    if not ok:
        raise ValueError(f"{label} {name!r} must be an integer, got {_describe(value)}")
    v = int(value)
    if (low is not None and v < low) or (high is not None and v > high):
        lo = "-inf" if low is None else str(low)
        hi = "inf" if high is None else str(high)
        raise ValueError(f"{label} {name!r} must be an integer in [{lo}, {hi}], got {value!r}")
    return v


def check_choice(name: str, value, choices) -> object:
    """``value`` if it is one of ``choices``, else ``ValueError`` listing them.

    Parameters
    ----------
    name : str
        The option's name.
    value : object
        The value given.
    choices : sequence
        Allowed values.

    Returns
    -------
    object
        ``value``.

    Raises
    ------
    ValueError
        ``value`` is not among ``choices``.
    """
    if value not in tuple(choices):
        raise ValueError(f"option {name!r} must be one of {list(choices)!r}, got {value!r}")
    return value


def check_params(params: dict, schema: dict, owner: str) -> dict:
    """Check every option of ``params`` against ``schema``; return the converted copy.

    Parameters
    ----------
    params : dict
        Merged options (every key of ``schema`` present).
    schema : dict
        ``key -> ("real", low, high, low_open, high_open)`` or
        ``key -> ("int", low, high)``.
    owner : str
        Who the options belong to, for the message.

    Returns
    -------
    dict
        ``params`` with floats and ints in place of the given numbers.

    Raises
    ------
    ValueError
        The first bad option, named, with ``owner`` in the message.
    """
    out = dict(params)
    for key, rule in schema.items():
        try:
            if rule[0] == "real":
                _, lo, hi, lo_open, hi_open = rule
                out[key] = check_real(key, params[key], low=lo, high=hi, low_open=lo_open, high_open=hi_open)
            else:
                _, lo, hi = rule
                out[key] = check_int(key, params[key], low=lo, high=hi)
        except ValueError as exc:
            raise ValueError(f"{owner}: {exc}") from None
    return out
