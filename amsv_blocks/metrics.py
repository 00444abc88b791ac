"""Path-following performance metrics (the paper's Tables 1-3).

Every metric works on sampled signals ``(t, y)`` (1-D arrays of the same
length, ``t`` increasing) and is defined here once, so the tables, the
tests and the docs share one definition.

Definitions
-----------
settling time (``settling_time``)
    The time ``t_s`` after which ``|y|`` stays inside the band ``|y| <= band``
    up to the end of the evaluation window: ``t_s`` is the instant at which
    ``|y|`` last crosses the band on its way in (linearly interpolated between
    the two samples around the crossing). ``0`` if ``y`` is inside the band
    over the whole window, ``nan`` if the last sample of the window is outside
    (the signal has not settled). The band used for Table 1 is a fraction of
    the initial error (``settling_band``).
overshoot (``overshoot_pct``)
    The largest excursion of ``y`` past zero (the path) on the side opposite
    to the initial error, as a percentage of the initial error ``|y(t0)|``:
    ``100 * max(0, max(-sign(y0) * y)) / |y0|``. A signal that never crosses
    the path has 0 % overshoot.
steady-state maximum and RMS (``window_max_rms``)
    ``max |y|`` and ``sqrt(mean(y^2))`` over the samples with
    ``t_start <= t <= t_end`` (uniform sampling assumed, as produced by the
    fixed-step simulator).
first-entry time (``first_entry_time``)
    The first time at which ``|error| <= tol``; used for the time the sideslip
    estimate needs to come within 0.1 deg of the true sideslip
    (``sideslip_convergence_time``).

Actuator effort and wear (``actuator_metrics``; ``tau`` is ``tau_u`` in
N or ``tau_r`` in N m, over the window's samples, uniform sampling)
---------------------------------------------------------------------------
RMS and peak
    ``sqrt(mean(tau^2))`` and ``max |tau|``.
time at the limit (``at_limit``, ``time_at_limit_fraction``)
    **The one definition of "at the limit"**: the applied value at or above
    99 % of the rating, ``|tau| >= (1 - AT_LIMIT_RTOL) tau_max`` with
    ``AT_LIMIT_RTOL`` = 0.01 (a saturated signal compared with its limit
    for equality would miss a thruster held a hair below it by the lag).
    The share is that of the window's samples; 0 without a limit
    (``tau_max = inf``). ``metrics.json``, the tables, the campaign and the
    fair comparison all count it with these two functions.
sign changes per minute (``sign_changes_per_minute``)
    Reversals of ``tau`` per minute of the window: changes of sign between
    consecutive samples outside ``|tau| <= deadband`` (samples inside the
    dead band are skipped, so a signal must cross from ``> deadband`` to
    ``< -deadband`` to count; default ``deadband = 0``, every reversal).
mean absolute rate (``mean_abs_rate``)
    Total variation per second, ``sum |tau[k+1] - tau[k]| / (t_end - t_start)``
    (N/s, N m/s): the wear proxy (actuator travel), the mean of ``|tau'|``
    for a smooth signal.
power shares (``power_fraction``)
    Share of the variance of ``tau`` (mean removed) in a frequency band,
    from the periodogram (``scipy.signal.periodogram``, boxcar window,
    one-sided): ``sum P(f_k), f_low <= f_k < f_high`` over the sum for all
    ``f_k > 0`` (by Parseval the denominator is the variance). Reported
    above ``f_high`` (default 2 Hz: numerical chattering at a 0.05 s step)
    and in the wave band (default 0.05-0.3 Hz).
mechanical work (``mechanical_work``)
    ``int |tau_u u| + |tau_r r| dt`` (J), trapezoidal: the energy the
    thrusters put in without credit for braking.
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
    "ACTUATOR_METRIC_KEYS",
    "AT_LIMIT_RTOL",
    "MIN_WINDOW_S",
    "at_limit",
    "time_at_limit_fraction",
    "sign_changes_per_minute",
    "mean_abs_rate",
    "power_fraction",
    "mechanical_work",
    "channel_metrics",
    "actuator_metrics",
]


#: "At the limit" is ``|tau| >= (1 - AT_LIMIT_RTOL) * tau_max``: 99 % of the rating or more.
AT_LIMIT_RTOL = 0.01

#: Fewest seconds of samples a steady-state metrics window must hold (s): a shorter window
#: (a ``steady_start`` at or past the end of the run) gives numbers from a handful of samples.
MIN_WINDOW_S = 60.0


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

    Returns
    -------
    float
        The band half-width, units of ``y0``.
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

    Parameters
    ----------
    t, y : array_like
        Sampled signal.
    t_start, t_end : float, optional
        Evaluation window (defaults: the whole signal).

    Returns
    -------
    (float, float)
        ``(max |y|, sqrt(mean(y^2)))`` over the window's samples.
    """
    t, y = _as_signal(t, y)
    yw = y[_window(t, t_start, t_end)]
    return float(np.max(np.abs(yw))), float(np.sqrt(np.mean(yw * yw)))


def first_entry_time(t, error, tol, t_start=None, t_end=None):
    """First time at which ``|error| <= tol`` (``nan`` if never in the window).

    Parameters
    ----------
    t, error : array_like
        Sampled signal.
    tol : float
        Tolerance, ``> 0``, units of ``error``.
    t_start, t_end : float, optional
        Evaluation window (defaults: the whole signal).

    Returns
    -------
    float
        The first sample time inside the tolerance, or ``nan``.
    """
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

    Parameters
    ----------
    t : array_like
        Time (s).
    beta_hat, beta : array_like
        Estimated and true sideslip (rad).
    tol_deg : float
        Tolerance (deg), ``> 0``.

    Returns
    -------
    float
        The time (s), or ``nan`` if the estimate never comes within ``tol_deg``.
    """
    err = wrap_angle(np.asarray(beta_hat, dtype=float) - np.asarray(beta, dtype=float))
    return first_entry_time(t, err, math.radians(check_positive("tol_deg", tol_deg)))


def _window_signal(t, y, t_start, t_end, min_samples=2):
    """The window's samples of a validated signal (at least ``min_samples``)."""
    t, y = _as_signal(t, y)
    mask = _window(t, t_start, t_end)
    tw, yw = t[mask], y[mask]
    if tw.size < min_samples:
        raise ValueError(f"the window [{t_start}, {t_end}] holds {tw.size} sample(s); need at least {min_samples}")
    return tw, yw


def _check_limit(name, value):
    """A positive limit, ``inf`` allowed (no limit)."""
    v = float(value)
    if math.isnan(v) or v <= 0.0:
        raise ValueError(f"{name} must be > 0 (inf for no limit), got {value!r}")
    return v


def at_limit(y, limit, rtol=AT_LIMIT_RTOL):
    """Which samples are at the limit: ``|y| >= (1 - rtol) * limit`` (module docstring).

    Parameters
    ----------
    y : array_like
        Applied values (N, N m).
    limit : float
        The actuator's rating, ``> 0``; ``inf`` for none (no sample is at it).
    rtol : float
        Relative tolerance, ``0 <= rtol < 1`` (default ``AT_LIMIT_RTOL``, 1 %).

    Returns
    -------
    ndarray of bool
        One flag per sample.

    Raises
    ------
    ValueError
        A bad limit or tolerance (named).
    """
    limit = _check_limit("limit", limit)
    rtol = check_positive("rtol", rtol, allow_zero=True)
    if not rtol < 1.0:
        raise ValueError(f"rtol must be < 1, got {rtol!r}")
    y = np.abs(np.asarray(y, dtype=float))
    if math.isinf(limit):
        return np.zeros(y.shape, dtype=bool)
    return y >= (1.0 - rtol) * limit


def time_at_limit_fraction(t, y, limit, rtol=AT_LIMIT_RTOL, t_start=None, t_end=None):
    """Share of the window's samples at the limit: ``|y| >= (1 - rtol) limit``.

    Parameters
    ----------
    t, y : array_like
        Sampled signal (uniform sampling: a share of samples is a share of time).
    limit : float
        The actuator's limit, ``> 0``; ``inf`` for none (the share is 0).
    rtol : float
        Relative tolerance, ``0 <= rtol < 1``.
    t_start, t_end : float, optional
        Evaluation window (defaults: the whole signal).

    Returns
    -------
    float
        A share in ``[0, 1]``.

    Raises
    ------
    ValueError
        A bad signal, window, limit or tolerance (named).
    """
    _tw, yw = _window_signal(t, y, t_start, t_end, min_samples=1)
    return float(np.mean(at_limit(yw, limit, rtol)))


def sign_changes_per_minute(t, y, deadband=0.0, t_start=None, t_end=None):
    """Reversals of ``y`` per minute: sign changes between samples outside the dead band.

    Parameters
    ----------
    t, y : array_like
        Sampled signal.
    deadband : float
        Half-width of the dead band, ``>= 0``, units of ``y``; samples with
        ``|y| <= deadband`` are skipped (a hysteresis of ``2 deadband``).
    t_start, t_end : float, optional
        Evaluation window (defaults: the whole signal).

    Returns
    -------
    float
        ``60 * changes / (t_end - t_start)`` (1/min).

    Raises
    ------
    ValueError
        A bad signal or window (fewer than 2 samples), or a negative dead band.
    """
    tw, yw = _window_signal(t, y, t_start, t_end)
    deadband = check_positive("deadband", deadband, allow_zero=True)
    signs = np.sign(yw[np.abs(yw) > deadband])
    changes = int(np.count_nonzero(signs[1:] != signs[:-1])) if signs.size > 1 else 0
    return 60.0 * changes / float(tw[-1] - tw[0])


def mean_abs_rate(t, y, t_start=None, t_end=None):
    """Total variation per second, ``sum |y[k+1] - y[k]| / (t_end - t_start)``.

    Parameters
    ----------
    t, y : array_like
        Sampled signal.
    t_start, t_end : float, optional
        Evaluation window (defaults: the whole signal).

    Returns
    -------
    float
        Units of ``y`` per second; ``mean |y'|`` for a smooth signal.

    Raises
    ------
    ValueError
        A bad signal or window (fewer than 2 samples).
    """
    tw, yw = _window_signal(t, y, t_start, t_end)
    return float(np.sum(np.abs(np.diff(yw)))) / float(tw[-1] - tw[0])


def power_fraction(t, y, f_low, f_high=math.inf, t_start=None, t_end=None):
    """Share of the variance of ``y`` in ``f_low <= f < f_high`` (Hz), from the periodogram.

    One-sided periodogram (``scipy.signal.periodogram``, boxcar window,
    mean removed) of the window's samples; the share is the sum over the
    band's bins over the sum over every bin ``f > 0``.

    Parameters
    ----------
    t, y : array_like
        Uniformly sampled signal.
    f_low : float
        Lower band edge (Hz), ``>= 0``.
    f_high : float
        Upper band edge (Hz), ``> f_low``; ``inf`` for "everything above ``f_low``".
    t_start, t_end : float, optional
        Evaluation window (defaults: the whole signal).

    Returns
    -------
    float
        A share in ``[0, 1]``; 0 for a constant signal (no variance).

    Raises
    ------
    ValueError
        A bad signal or window (fewer than 4 samples), a non-uniform grid,
        or a bad band (named).
    """
    from scipy.signal import periodogram

    tw, yw = _window_signal(t, y, t_start, t_end, min_samples=4)
    f_low = check_positive("f_low", f_low, allow_zero=True)
    f_high = float(f_high)
    if math.isnan(f_high) or not f_high > f_low:
        raise ValueError(f"f_high must exceed f_low = {f_low!r}, got {f_high!r}")
    steps = np.diff(tw)
    dt = float(tw[-1] - tw[0]) / (tw.size - 1)
    if np.max(np.abs(steps - dt)) > 1e-6 * dt:
        raise ValueError("power_fraction needs a uniform time grid (the periodogram assumes one)")
    f, pxx = periodogram(yw, fs=1.0 / dt, window="boxcar", detrend="constant", scaling="spectrum")
    total = float(np.sum(pxx[f > 0.0]))
    if total == 0.0:
        return 0.0
    inband = (f >= f_low) & (f < f_high) & (f > 0.0)
    return float(np.sum(pxx[inband])) / total


def mechanical_work(t, tau_u, tau_r, u, r, t_start=None, t_end=None):
    """The actuators' mechanical work ``int |tau_u u| + |tau_r r| dt`` (trapezoidal).

    Parameters
    ----------
    t : array_like
        Time (s).
    tau_u, tau_r : array_like
        Surge force (N) and yaw moment (N m).
    u, r : array_like
        Surge speed (m/s) and yaw rate (rad/s).
    t_start, t_end : float, optional
        Evaluation window (defaults: the whole signal).

    Returns
    -------
    float
        Work (J).

    Raises
    ------
    ValueError
        Signals of different lengths, not finite, or a bad window.
    """
    tw, pu = _window_signal(t, np.abs(np.asarray(tau_u, dtype=float) * np.asarray(u, dtype=float)), t_start, t_end)
    _tw, pr = _window_signal(t, np.abs(np.asarray(tau_r, dtype=float) * np.asarray(r, dtype=float)), t_start, t_end)
    return float(np.trapezoid(pu + pr, tw))


#: Keys of ``actuator_metrics`` and their units (``{a}`` is ``tau_u`` / ``tau_r``).
ACTUATOR_METRIC_KEYS = {
    "{a}_rms": "N (tau_u), N m (tau_r)",
    "{a}_peak": "N, N m",
    "{a}_at_limit_frac": "share of time at |tau| >= (1 - limit_rtol) tau_max (-)",
    "{a}_sign_changes_per_min": "1/min",
    "{a}_rate_mean": "total variation per second: N/s, N m/s",
    "{a}_power_above_f_high_frac": "share of the variance above f_high (-)",
    "{a}_power_band_frac": "share of the variance in the band (-)",
    "work_J": "int |tau_u u| + |tau_r r| dt (J)",
}


def channel_metrics(
    t,
    tau,
    tau_max=math.inf,
    f_high=2.0,
    band=(0.05, 0.3),
    limit_rtol=AT_LIMIT_RTOL,
    deadband=0.0,
    t_start=None,
    t_end=None,
) -> dict:
    """Effort and wear of one actuator over a window (module docstring).

    Parameters
    ----------
    t : array_like
        Uniform time grid (s).
    tau : array_like
        The applied force (N) or moment (N m).
    tau_max : float
        The actuator's limit (N, N m); ``inf`` = none (time at the limit 0).
    f_high : float
        Frequency (Hz) above which the power share is reported (default 2 Hz).
    band : tuple of float
        Frequency band (Hz) of the second power share (default 0.05-0.3 Hz,
        the wave band).
    limit_rtol : float
        Relative tolerance of "at the limit" (default ``AT_LIMIT_RTOL``, 1 %).
    deadband : float
        Dead band of the sign-change count (units of ``tau``; default 0).
    t_start, t_end : float, optional
        Evaluation window (defaults: the whole signal).

    Returns
    -------
    dict
        ``rms``, ``peak``, ``at_limit_frac``, ``sign_changes_per_min``,
        ``rate_mean``, ``power_above_f_high_frac``, ``power_band_frac``
        (the keys of ``ACTUATOR_METRIC_KEYS`` without the ``{a}_`` prefix); floats.

    Raises
    ------
    ValueError
        A signal not finite, a non-uniform grid, a bad window, limit, band
        or tolerance (named).
    """
    f_high = check_positive("f_high", f_high)
    if len(band) != 2:
        raise ValueError(f"band must be (f_low, f_high) in Hz, got {band!r}")
    peak, rms = window_max_rms(t, tau, t_start, t_end)
    return {
        "rms": rms,
        "peak": peak,
        "at_limit_frac": time_at_limit_fraction(t, tau, tau_max, limit_rtol, t_start, t_end),
        "sign_changes_per_min": sign_changes_per_minute(t, tau, deadband, t_start, t_end),
        "rate_mean": mean_abs_rate(t, tau, t_start, t_end),
        "power_above_f_high_frac": power_fraction(t, tau, f_high, math.inf, t_start, t_end),
        "power_band_frac": power_fraction(t, tau, band[0], band[1], t_start, t_end),
    }


def actuator_metrics(
    t,
    tau_u,
    tau_r,
    u,
    r,
    tau_u_max=math.inf,
    tau_r_max=math.inf,
    f_high=2.0,
    band=(0.05, 0.3),
    limit_rtol=AT_LIMIT_RTOL,
    deadband_u=0.0,
    deadband_r=0.0,
    t_start=None,
    t_end=None,
) -> dict:
    """Effort and wear of both actuators over a window: ``channel_metrics`` of each, and the work.

    Parameters
    ----------
    t : array_like
        Uniform time grid (s).
    tau_u, tau_r : array_like
        Surge force (N) and yaw moment (N m), as applied.
    u, r : array_like
        Surge speed (m/s) and yaw rate (rad/s), for the work.
    tau_u_max, tau_r_max : float
        Actuator limits (N, N m); ``inf`` = none (time at the limit 0).
    f_high : float
        Frequency (Hz) above which the power share is reported (default
        2 Hz).
    band : tuple of float
        Frequency band (Hz) of the second power share (default 0.05-0.3 Hz,
        the wave band).
    limit_rtol : float
        Relative tolerance of "at the limit" (default ``AT_LIMIT_RTOL``, 1 %).
    deadband_u, deadband_r : float
        Dead bands of the sign-change count (N, N m; default 0).
    t_start, t_end : float, optional
        Evaluation window (defaults: the whole signal).

    Returns
    -------
    dict
        ``tau_u_*`` and ``tau_r_*`` for each key of
        ``ACTUATOR_METRIC_KEYS``, and ``work_J``; floats.

    Raises
    ------
    ValueError
        Signals of different lengths, not finite, a non-uniform grid, a bad
        window, limit, band or tolerance (named).
    """
    out = {}
    for name, sig, lim, db in (("tau_u", tau_u, tau_u_max, deadband_u), ("tau_r", tau_r, tau_r_max, deadband_r)):
        m = channel_metrics(t, sig, lim, f_high, band, limit_rtol, db, t_start, t_end)
        out.update({f"{name}_{k}": v for k, v in m.items()})
    out["work_J"] = mechanical_work(t, tau_u, tau_r, u, r, t_start, t_end)
    return out
