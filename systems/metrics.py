"""The metrics of a run: the windows, the limits, the Table 1-2 numbers, the wear, ``metrics.json``.

The one place where a run (``RunResult``, or a ``RunData`` read back from
its folder) becomes numbers: the definitions are those of
``amsv_blocks.metrics`` (sampled signals), applied here with the
scenario's windows and one rule for the actuator limits, so that the
report's tables, the Monte Carlo, the campaign and ``amsv run``'s
``metrics.json`` give the same numbers for the same run.

Windows
-------
The transient window is ``[0, t_ss]`` and the steady-state window
``[t_ss, t_end]``, where ``t_end`` (``evaluation_end``) is the end of the run
or the moment the path point reaches ``end_margin_m / 2`` before the path's
end, whichever is first, and ``t_ss = min(steady_start_s, t_end)``
(``metrics_window``). Settling band ``settle_fraction * |y_e(0)|`` over the
transient window; overshoot over the same window; max / RMS of ``y_e`` and
``x_e`` and the wear metrics over the steady-state window.

Limits (``actuator_limits``)
----------------------------
"Time at the limit" is measured against the limits of the loop's actuator
block (``tau_u_max`` / ``tau_r_max``: the supply vessel's ratings with
``Scenario.actuator_limits``, or a scenario's own values), and where the
loop has none (``inf``: the paper's regime, the static identity actuator),
against the supply vessel's ratings ``SUPPLY_TAU_U_MAX`` /
``SUPPLY_TAU_R_MAX``: the share of time the command is at or beyond what
the ship's thrusters can give. The limits used are returned with the
metrics (``tau_u_max_N``, ``tau_r_max_Nm``), and a run read back takes them
from its stored metrics.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from amsv_blocks import metrics
from amsv_blocks.actuator import SUPPLY_TAU_R_MAX, SUPPLY_TAU_U_MAX

__all__ = [
    "TABLE12_KEYS",
    "WEAR_KEYS",
    "actuator_limits",
    "run_limits",
    "evaluation_end",
    "metrics_window",
    "wear_metrics",
    "loop_metrics",
    "metrics_row",
    "run_metrics",
]

#: Table 1-2 metric keys and their labels, in the tables' order.
TABLE12_KEYS = [
    ("settling_time_s", "settling time (s)"),
    ("overshoot_pct", "overshoot (%)"),
    ("ye_max_m", "y_e max (m)"),
    ("ye_rms_m", "y_e RMS (m)"),
    ("xe_max_m", "x_e max (m)"),
    ("xe_rms_m", "x_e RMS (m)"),
]

#: Wear metrics shown in every table (keys of ``amsv_blocks.metrics.actuator_metrics``),
#: their labels and whether the value is a share (a fraction of time or of variance).
WEAR_KEYS = [
    ("tau_r_rms", "tau_r RMS (N m)", False),
    ("tau_r_peak", "tau_r peak (N m)", False),
    ("tau_r_at_limit_frac", "tau_r at limit (share)", True),
    ("tau_r_sign_changes_per_min", "tau_r reversals (1/min)", False),
    ("tau_r_rate_mean", "tau_r mean abs rate (N m/s)", False),
    ("tau_r_power_above_f_high_frac", "tau_r power > 2 Hz (share)", True),
    ("tau_r_power_band_frac", "tau_r power 0.05-0.3 Hz (share)", True),
    ("tau_u_rms", "tau_u RMS (N)", False),
    ("tau_u_peak", "tau_u peak (N)", False),
    ("tau_u_at_limit_frac", "tau_u at limit (share)", True),
    ("tau_u_sign_changes_per_min", "tau_u reversals (1/min)", False),
    ("tau_u_rate_mean", "tau_u mean abs rate (N/s)", False),
    ("tau_u_power_above_f_high_frac", "tau_u power > 2 Hz (share)", True),
    ("tau_u_power_band_frac", "tau_u power 0.05-0.3 Hz (share)", True),
    ("work_J", "work (J)", False),
]

#: The ratings "at the limit" falls back to where the loop has no limit.
_RATINGS = {"tau_u_max": SUPPLY_TAU_U_MAX, "tau_r_max": SUPPLY_TAU_R_MAX}


def actuator_limits(scenario) -> tuple[float, float]:
    """The limits the time-at-the-limit share is measured against: ``(tau_u_max, tau_r_max)``.

    The loop's actuator limits (``Scenario.param_value``: the scenario's
    override, else the block's ``inf``; ``build_loop(actuator_limits=True)``
    fills an unset one with the rating), and where those are ``inf``, the
    supply vessel's ratings (``amsv_blocks.actuator.SUPPLY_TAU_U_MAX``,
    ``SUPPLY_TAU_R_MAX``; module docstring).

    Parameters
    ----------
    scenario : Scenario or None
        The scenario (``None``: no loop limits known, the ratings).

    Returns
    -------
    tuple of float
        ``(tau_u_max N, tau_r_max N m)``, finite.
    """
    out = []
    for key, rating in _RATINGS.items():
        value = math.inf if scenario is None else float(scenario.param_value(key))
        out.append(value if math.isfinite(value) else float(rating))
    return out[0], out[1]


def run_limits(res) -> tuple[float, float]:
    """``actuator_limits`` of a run: of its scenario, or those stored with a run read back.

    Parameters
    ----------
    res : RunResult or RunData
        A run.

    Returns
    -------
    tuple of float
        ``(tau_u_max N, tau_r_max N m)``.
    """
    sc = getattr(res, "scenario", None)
    if sc is not None:
        return actuator_limits(sc)
    stored = getattr(res, "metrics", None) or {}
    tu, tr = actuator_limits(None)
    return float(stored.get("tau_u_max_N") or tu), float(stored.get("tau_r_max_Nm") or tr)


def evaluation_end(res, path=None) -> float:
    """End of the evaluation: the run's end, or when the path point nears the path's end.

    Parameters
    ----------
    res : RunResult or RunData
        A run (its ``s`` signal; a run without it ends with its samples).
    path : ReferencePath, optional
        The path the run followed (default the scenario's; an avoided route
        is not the scenario's path: pass it). Without either, the run's end.

    Returns
    -------
    float
        Time (s): the first sample with ``s >= length - end_margin_m / 2``, or the last.
    """
    t = np.asarray(res.t, dtype=float)
    sc = getattr(res, "scenario", None)
    if path is None and sc is not None:
        path = sc.path()
    if path is None or "s" not in res.signals:
        return float(t[-1])
    margin = 0.5 * (sc.end_margin_m if sc is not None else 0.0)
    near_end = np.nonzero(np.asarray(res["s"]) >= float(path.length) - margin)[0]
    return float(t[near_end[0]]) if near_end.size else float(t[-1])


def metrics_window(res, path=None, steady_start_s: float | None = None) -> tuple[float, float]:
    """The steady-state window ``[t_ss, t_end]`` of a run (module docstring).

    Parameters
    ----------
    res : RunResult or RunData
        A run.
    path : ReferencePath, optional
        The path it followed (``evaluation_end``).
    steady_start_s : float, optional
        Start of the window (s); default the scenario's (half the run for a
        run without one).

    Returns
    -------
    tuple of float
        ``(t_ss, t_end)`` with ``t_ss = min(steady_start_s, t_end)``.
    """
    t_end = evaluation_end(res, path)
    if steady_start_s is None:
        sc = getattr(res, "scenario", None)
        steady_start_s = sc.steady_start_s if sc is not None else 0.5 * float(res.t[-1])
    return min(float(steady_start_s), t_end), t_end


def _has_samples(res, t_start: float, t_end: float, n: int = 4) -> bool:
    """At least ``n`` samples in the window (the spectra need a few)."""
    t = np.asarray(res.t)
    return int(np.count_nonzero((t >= t_start) & (t <= t_end))) >= n


def wear_metrics(res, t_start: float | None = None, t_end: float | None = None) -> dict:
    """Actuator effort and wear of one run (``amsv_blocks.metrics.channel_metrics`` of each thruster).

    Over the steady-state window (default ``metrics_window``), of the
    applied ``tau_u`` and ``tau_r``, against ``run_limits``, with the
    metrics' defaults: 1 % limit tolerance, power above 2 Hz and in
    0.05-0.3 Hz (the wave band), no dead band; the work where the run has
    the speeds ``u`` and ``r``.

    Parameters
    ----------
    res : RunResult or RunData
        A run with at least one of the signals ``tau_u``, ``tau_r``.
    t_start, t_end : float, optional
        Window (s); default ``metrics_window(res)``.

    Returns
    -------
    dict
        The keys of ``WEAR_KEYS`` of the thrusters the run has (``work_J``
        with ``tau_u``, ``tau_r``, ``u``, ``r``), and ``tau_u_max_N``,
        ``tau_r_max_Nm`` (the limits used).

    Raises
    ------
    KeyError
        A run without ``tau_u`` or ``tau_r``.
    ValueError
        A window of fewer than 4 samples.
    """
    # The default window only when one is missing: it replans the scenario's path, which is not the path an
    # avoided route or a file's own [route] options gave the run.
    t_ss, t_e = metrics_window(res) if t_start is None or t_end is None else (t_start, t_end)
    t_e = t_e if t_end is None else float(t_end)
    t_ss = min(t_ss, t_e) if t_start is None else float(t_start)
    present = [sig for sig in ("tau_u", "tau_r") if sig in res.signals]
    if not present:
        raise KeyError(f"wear_metrics: no signal 'tau_u' or 'tau_r'; signals are {sorted(res.signals)}")
    limits = dict(zip(("tau_u", "tau_r"), run_limits(res)))
    wanted = {k for k, _label, _share in WEAR_KEYS}
    out = {}
    for sig in present:
        m = metrics.channel_metrics(res.t, res[sig], limits[sig], t_start=t_ss, t_end=t_e)
        out.update({f"{sig}_{k}": v for k, v in m.items() if f"{sig}_{k}" in wanted})
    if all(k in res.signals for k in ("tau_u", "tau_r", "u", "r")):
        out["work_J"] = metrics.mechanical_work(res.t, res["tau_u"], res["tau_r"], res["u"], res["r"], t_ss, t_e)
    out = {k: out[k] for k, _label, _share in WEAR_KEYS if k in out}  # the tables' order
    out["tau_u_max_N"], out["tau_r_max_Nm"] = limits["tau_u"], limits["tau_r"]
    return out


def _none_if_nan(v):
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else v


def loop_metrics(res, path=None, steady_start_s: float | None = None) -> dict:
    """Table 1-2 metrics of one run, its wear metrics and the sideslip-estimate convergence time.

    Parameters
    ----------
    res : RunResult or RunData
        A run (signals ``y_e``, ``x_e``; ``beta_hat``, ``beta`` and the
        thrusters' where it has them).
    path : ReferencePath, optional
        The path it followed (``evaluation_end``; default the scenario's).
    steady_start_s : float, optional
        Start of the steady-state window (default the scenario's).

    Returns
    -------
    dict
        ``TABLE12_KEYS`` (``settling_time_s`` is ``None`` when ``y_e`` is
        still outside the band at the end of the transient window; it and
        ``overshoot_pct`` are ``None`` for a run started on the path,
        ``y_e(0) = 0``), ``beta_within_0p1deg_s`` (``None`` if never, or
        without the sideslip signals), ``settling_band_m``,
        ``steady_window_s`` and ``actuators`` (``wear_metrics`` over the
        steady window; ``None`` for a window of fewer than 4 samples or a
        run without the ``tau_u``, ``tau_r``, ``u``, ``r`` signals).
    """
    sc = getattr(res, "scenario", None)
    t, ye, xe = np.asarray(res.t, dtype=float), np.asarray(res["y_e"]), np.asarray(res["x_e"])
    t_ss, t_end = metrics_window(res, path, steady_start_s)
    if ye[0] != 0:
        band = metrics.settling_band(ye[0], sc.settle_fraction if sc is not None else 0.05)
        ts = _none_if_nan(metrics.settling_time(t, ye, band, t_end=t_ss))
        overshoot = metrics.overshoot_pct(t, ye, t_end=t_ss)
    else:  # started on the path: no transient to measure (overshoot is undefined), only the window
        band, ts, overshoot = 0.0, None, None
    ye_max, ye_rms = metrics.window_max_rms(t, ye, t_ss, t_end)
    xe_max, xe_rms = metrics.window_max_rms(t, xe, t_ss, t_end)
    beta = None
    if "beta_hat" in res.signals and "beta" in res.signals:
        beta = _none_if_nan(metrics.sideslip_convergence_time(t, res["beta_hat"], res["beta"]))
    wear = all(k in res.signals for k in ("tau_u", "tau_r", "u", "r")) and _has_samples(res, t_ss, t_end)
    return {
        "settling_time_s": ts,
        "overshoot_pct": overshoot,
        "ye_max_m": ye_max,
        "ye_rms_m": ye_rms,
        "xe_max_m": xe_max,
        "xe_rms_m": xe_rms,
        "beta_within_0p1deg_s": beta,
        "settling_band_m": band,
        "steady_window_s": [t_ss, t_end],
        "actuators": wear_metrics(res, t_ss, t_end) if wear else None,
    }


def metrics_row(res, keys: Iterable[str]) -> dict:
    """One flat row of a run: the ``loop_metrics`` ``keys`` and its wear metrics (none without them).

    Parameters
    ----------
    res : RunResult
        A run.
    keys : iterable of str
        Keys of ``loop_metrics``.

    Returns
    -------
    dict
        ``{key: value}`` then the ``WEAR_KEYS`` of ``wear_metrics`` and the limits used.
    """
    m = loop_metrics(res)
    return {k: m[k] for k in keys} | (m["actuators"] or {})


def run_metrics(res, *, path=None, field=None, steady_start_s: float | None = None,
                min_window_s: float = metrics.MIN_WINDOW_S) -> dict:
    """The flat metrics of one run (``metrics.json``, a campaign's row): ``loop_metrics`` and more.

    The Table 1-2 numbers and the wear metrics are ``loop_metrics``' (the
    report's), over the same windows and against the same limits; added:
    the largest ``|y_e|`` over the whole run, the peak and RMS of each
    thruster over the whole run, and with obstacles the track's least
    clearance.

    Parameters
    ----------
    res : RunResult or RunData
        The run (signals ``y_e``, ``x_e``; ``beta_hat``, ``beta``, ``tau_u``,
        ``tau_r``, ``u``, ``r``, ``s``, ``x``, ``y`` where it has them).
    path : ReferencePath, optional
        The path it followed (an avoided route: ``evaluation_end``); default
        the scenario's.
    field : ObstacleSet or OccupancyMap, optional
        Obstacles: adds the track's least clearance ``min_clearance_m``
        and its time ``min_clearance_t_s``.
    steady_start_s : float, optional
        Start of the steady-state window (s); default the scenario's (half
        the run for a run without one).
    min_window_s : float
        Fewest seconds the steady-state window must span (default
        ``amsv_blocks.metrics.MIN_WINDOW_S``, 60 s).

    Returns
    -------
    dict
        ``TABLE12_KEYS``, ``ye_max_all_m``, ``settling_band_m``,
        ``steady_window_s``, ``beta_within_0p1deg_s`` (with the sideslip
        signals), ``tau_u_peak_N``, ``tau_u_rms_N``, ``tau_r_peak_Nm``,
        ``tau_r_rms_Nm`` (over the whole run), the ``WEAR_KEYS`` of
        ``wear_metrics`` over the steady window with the limits used
        (``tau_u_max_N``, ``tau_r_max_Nm``) and, with obstacles,
        ``min_clearance_m`` and ``min_clearance_t_s``.

    Raises
    ------
    ValueError
        A steady-state window, from ``steady_start`` to the run's end (the
        rule ``amsv validate`` applies), shorter than ``min_window_s``, or one
        with fewer than 4 samples before the path's end (it names
        ``steady_start`` and the window's end).
    """
    t = np.asarray(res.t, dtype=float)
    t_ss, t_end = metrics_window(res, path, steady_start_s)
    if steady_start_s is not None and float(steady_start_s) > t_end:
        t_ss = float(steady_start_s)  # report the window asked for, refused below
    # The refusal is validate's rule (the run's own end, ``app.case.check_case``): the path point may reach
    # the end margin a few samples before the run ends, which shortens the window measured, not the run.
    run_end = float(t[-1])
    span = run_end - t_ss
    if not span >= float(min_window_s) or np.count_nonzero((t >= t_ss) & (t <= t_end)) < 4:
        raise ValueError(
            f"the steady-state metrics window [steady_start = {t_ss:g} s, end {min(t_end, run_end):g} s] spans "
            f"{max(min(t_end, run_end) - t_ss, 0.0):g} s, fewer than {float(min_window_s):g} s: start it earlier "
            f"([run] steady_start) or run longer ([run] duration)")
    m = loop_metrics(res, path, t_ss)
    out = {k: (None if m[k] is None else float(m[k])) for k, _label in TABLE12_KEYS}
    out["ye_max_all_m"] = float(np.max(np.abs(np.asarray(res["y_e"]))))
    out["settling_band_m"] = float(m["settling_band_m"])
    out["steady_window_s"] = list(m["steady_window_s"])
    if "beta_hat" in res.signals and "beta" in res.signals:
        out["beta_within_0p1deg_s"] = m["beta_within_0p1deg_s"]
    for sig, unit in (("tau_u", "N"), ("tau_r", "Nm")):
        if sig in res.signals:
            peak, rms = metrics.window_max_rms(t, res[sig])
            out[f"{sig}_peak_{unit}"], out[f"{sig}_rms_{unit}"] = peak, rms
    if ("tau_u" in res.signals or "tau_r" in res.signals) and _has_samples(res, t_ss, t_end):
        out.update(wear_metrics(res, t_ss, t_end))
    if field is not None:
        c = np.asarray(field.clearance(np.asarray(res["x"]), np.asarray(res["y"])), dtype=float)
        k = int(np.argmin(c))
        out["min_clearance_m"] = float(c[k])
        out["min_clearance_t_s"] = float(t[k])
    return out
