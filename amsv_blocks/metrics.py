"""Path-following performance metrics (the paper's Tables 1-3).

Every metric works on sampled signals ``(t, y)`` (1-D arrays of the same
length, ``t`` increasing) and is defined here once, so the tables, the
tests and the docs share one definition.

Definitions
-----------
settling time (:func:`settling_time`)
    The time ``t_s`` after which ``|y|`` stays inside the band ``|y| <= band``
    up to the end of the evaluation window: ``t_s`` is the instant at which
    ``|y|`` last crosses the band on its way in (linearly interpolated between
    the two samples around the crossing). ``0`` if ``y`` is inside the band
    over the whole window, ``nan`` if the last sample of the window is outside
    (the signal has not settled). The band used for Table 1 is a fraction of
    the initial error (:func:`settling_band`).
overshoot (:func:`overshoot_pct`)
    The largest excursion of ``y`` past zero (the path) on the side opposite
    to the initial error, as a percentage of the initial error ``|y(t0)|``:
    ``100 * max(0, max(-sign(y0) * y)) / |y0|``. A signal that never crosses
    the path has 0 % overshoot.
steady-state maximum and RMS (:func:`window_max_rms`)
    ``max |y|`` and ``sqrt(mean(y^2))`` over the samples with
    ``t_start <= t <= t_end`` (uniform sampling assumed, as produced by the
    fixed-step simulator).
first-entry time (:func:`first_entry_time`)
    The first time at which ``|error| <= tol``; used for the time the sideslip
    estimate needs to come within 0.1 deg of the true sideslip
    (:func:`sideslip_convergence_time`).
"""

from __future__ import annotations

import math

import numpy as np

from amsv_blocks.utils import check_finite, check_positive, wrap_angle

__all__ = [
    "settling_band",
    "settling_time",
    "overshoot_pct",
    "window_max_rms",
    "first_entry_time",
    "sideslip_convergence_time",
]


def _as_signal(t, y):
    """Validate a sampled signal and return float arrays ``(t, y)``."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.shape != t.shape:
        raise ValueError(
            f"t and y must be 1-D arrays of the same length, got shapes {t.shape} and {y.shape}"
        )
    if t.size == 0:
        raise ValueError("t and y must not be empty")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("t and y must be finite (a diverged run has no metrics)")
    if t.size > 1 and np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    return t, y


def _window(t, t_start, t_end):
    """Boolean mask of the samples with ``t_start <= t <= t_end``."""
    lo = -math.inf if t_start is None else check_finite("t_start", t_start)
    hi = math.inf if t_end is None else check_finite("t_end", t_end)
    if hi < lo:
        raise ValueError(f"t_end ({t_end}) must not be before t_start ({t_start})")
    mask = (t >= lo) & (t <= hi)
    if not np.any(mask):
        raise ValueError(f"no samples in the window [{t_start}, {t_end}]")
    return mask


def settling_band(y0, fraction=0.05, minimum=0.0):
    """Band half-width for the settling time: ``max(fraction * |y0|, minimum)``.

    Parameters
    ----------
    y0 : float
        Initial error.
    fraction : float
        Fraction of the initial error (0.05 = the 5 % band).
    minimum : float
        Lower bound of the band, same unit as ``y0``.
    """
    check_positive("fraction", fraction)
    check_positive("minimum", minimum, allow_zero=True)
    return max(fraction * abs(check_finite("y0", y0)), minimum)


def settling_time(t, y, band, t_start=None, t_end=None):
    """Time after which ``|y| <= band`` holds up to the end of the window.

    Parameters
    ----------
    t, y : array_like
        Sampled signal.
    band : float
        Half-width of the band, ``> 0``.
    t_start, t_end : float, optional
        Evaluation window (defaults: the whole signal). The settling time is
        measured from ``t = 0`` of the signal's time axis, not from ``t_start``.

    Returns
    -------
    float
        The settling time; ``t_start`` (the window's first sample time) if
        the signal is inside the band over the whole window; ``nan`` if the
        last sample of the window is outside the band.
    """
    t, y = _as_signal(t, y)
    band = check_positive("band", band)
    mask = _window(t, t_start, t_end)
    tw, yw = t[mask], np.abs(y[mask])
    outside = np.nonzero(yw > band)[0]
    if outside.size == 0:
        return float(tw[0])
    k = int(outside[-1])
    if k == tw.size - 1:
        return math.nan
    # Linear interpolation of the crossing between samples k (out) and k+1 (in).
    y_out, y_in = yw[k], yw[k + 1]
    frac = (y_out - band) / (y_out - y_in) if y_out != y_in else 1.0
    return float(tw[k] + frac * (tw[k + 1] - tw[k]))


def overshoot_pct(t, y, t_start=None, t_end=None):
    """Largest excursion past zero opposite to the initial error, in % of it.

    Parameters
    ----------
    t, y : array_like
        Sampled signal; the initial error is the window's first sample.
    t_start, t_end : float, optional
        Evaluation window (defaults: the whole signal).

    Returns
    -------
    float
        ``100 * max(0, max(-sign(y0) * y)) / |y0|``.

    Raises
    ------
    ValueError
        If the initial error is zero (overshoot is undefined).
    """
    t, y = _as_signal(t, y)
    yw = y[_window(t, t_start, t_end)]
    y0 = float(yw[0])
    if y0 == 0.0:
        raise ValueError("overshoot is undefined for a zero initial error y0")
    past = -math.copysign(1.0, y0) * yw
    return 100.0 * max(0.0, float(np.max(past))) / abs(y0)


def window_max_rms(t, y, t_start=None, t_end=None):
    """Maximum of ``|y|`` and RMS of ``y`` over ``t_start <= t <= t_end``.

    Returns
    -------
    (float, float)
        ``(max |y|, sqrt(mean(y^2)))`` over the window's samples.
    """
    t, y = _as_signal(t, y)
    yw = y[_window(t, t_start, t_end)]
    return float(np.max(np.abs(yw))), float(np.sqrt(np.mean(yw * yw)))


def first_entry_time(t, error, tol, t_start=None, t_end=None):
    """First time at which ``|error| <= tol`` (``nan`` if never in the window)."""
    t, e = _as_signal(t, error)
    tol = check_positive("tol", tol)
    mask = _window(t, t_start, t_end)
    inside = np.nonzero(np.abs(e[mask]) <= tol)[0]
    if inside.size == 0:
        return math.nan
    return float(t[mask][inside[0]])


def sideslip_convergence_time(t, beta_hat, beta, tol_deg=0.1):
    """Time for the sideslip estimate to come within ``tol_deg`` of the truth.

    The error ``beta_hat - beta`` is wrapped to ``(-pi, pi]``; the result is
    the first sample time with ``|error| <= tol_deg`` (degrees at the edge,
    radians inside).
    """
    err = wrap_angle(np.asarray(beta_hat, dtype=float) - np.asarray(beta, dtype=float))
    return first_entry_time(t, err, math.radians(check_positive("tol_deg", tol_deg)))
