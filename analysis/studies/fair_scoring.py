"""The fair comparison's runs and their scores: batched simulation, the tracking row, the capture row.

Every run of one law in one regime and of one kind (``.fair_protocol``:
tracking or capture) shares one loop structure: the cases (a sea, the
gains, a start offset) are ``RunSpec``s (``case_specs``) that
``systems.run.run_many`` runs together in one compiled kernel over threads
(``run_batch``), bit for bit the run ``systems.run.run`` gives each alone
(tested).

* ``tracking_row``: on the tracking window (after the warm-up), ``y_e``
  RMS and max, the yaw moment's RMS and wear (``metrics.actuator_metrics``),
  the share of time at the limit (``|tau_r| >= 0.99 tau_r_max``, the applied
  moment) over the window and over its straights, the cost terms
  (``fair_protocol.FAIR_COST``), and whether the run was lost.
* ``capture_row``: settling time to the band ``max(5 % |y_e(0)|, 1 m)``
  (NaN when it does not settle within the run), overshoot past the path in %
  of the offset, and ``lost``: the run left the 300 m corridor or broke
  constraint (10) (``|psi - gamma_p| > 60 deg``) at any sample.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np

from amsv_blocks import metrics
from amsv_blocks.actuator import SUPPLY_TAU_R_MAX, SUPPLY_TAU_U_MAX
from amsv_blocks.analysis import tuning
from . import fair_protocol as fp

__all__ = ["KEEP", "TRACKING_METRICS", "CAPTURE_METRICS", "case_specs", "run_batch", "tracking_row", "capture_row",
           "score_run", "CHUNK"]

#: Signals a batch keeps (the rest live in per-thread scratch).
KEEP = ("y_e", "tau_r", "tau_u", "psi", "gamma_p", "kappa_p", "u", "r")
#: Cases per simulate_batch call (memory: one run keeps ~19 MB per hour simulated).
CHUNK = 16
#: Per-run tracking metrics summarised in the report.
TRACKING_METRICS = ("ye_rms_m", "ye_max_m", "tau_r_rms_Nm", "tau_r_rate_mean_Nmps", "tau_r_at_limit_frac",
                    "tau_r_at_limit_straight_frac", "tau_r_sign_changes_per_min", "tau_r_power_band_frac", "cost")
CAPTURE_METRICS = ("settling_time_s", "overshoot_pct", "lost", "ye_max_m", "tau_r_at_limit_frac")
_TRACK_NAN = TRACKING_METRICS + ("cost_ye_rms_m", "cost_effort", "cost_rate_r", "cost_f_sat", "cost_f_10",
                                 "tau_r_power_above_f_high_frac", "tau_u_rms_N", "tau_u_rate_mean_Nps",
                                 "tau_u_at_limit_frac", "work_J")


def case_specs(law: str, regime: str, kind: str, cases: Sequence, *, dt: float | None = None,
               t_final: float | None = None, heading: str | None = None) -> list:
    """The ``RunSpec`` of each case of one law, regime and kind.

    Parameters
    ----------
    law : str
        A law of ``fair_protocol.LAWS``.
    regime : str
        The regime.
    kind : {"tracking", "capture"}
        The run (``fair_protocol.run_scenario_of``).
    cases : sequence of (seed, params, offset_m)
        The sea, the block-parameter overrides (gains, capture option) and,
        for capture, the start offset (m; ignored for tracking).
    dt : float, optional
        RK4 step (s); default the scenario's.
    t_final : float, optional
        Shorter runs (s; tests); default the kind's.
    heading : {"paper", "actuator"}, optional
        Another heading loop than the regime's.

    Returns
    -------
    list of RunSpec
        On the regime's path, keeping ``KEEP``.
    """
    from amsv_blocks.systems.spec import RunSpec

    path = fp.regime_path(regime)
    out = []
    for seed, params, off in cases:
        sc = fp.run_scenario_of(regime, kind, off if kind == "capture" else None, heading)
        out.append(RunSpec(law, sc, overrides={k: float(v) for k, v in params.items()}, path=path, seed=int(seed),
                           step=dt, t_final=sc.t_final_s if t_final is None else float(t_final), keep=KEEP))
    return out


def run_batch(law: str, regime: str, kind: str, cases: Sequence, *, dt: float | None = None,
              t_final: float | None = None, threads: int | None = None, heading: str | None = None) -> list:
    """``run_many`` of the ``case_specs``: each case's signals or its divergence.

    The cases share one loop structure, so they run together in
    ``simulate_batch`` (``CHUNK`` at a time) over ``threads``.

    Parameters
    ----------
    law : str
        A law of ``fair_protocol.LAWS``.
    regime : str
        The regime.
    kind : {"tracking", "capture"}
        The run.
    cases : sequence of (seed, params, offset_m)
        As ``case_specs``.
    dt : float, optional
        RK4 step (s); default the scenario's.
    t_final : float, optional
        Shorter runs (s); default the kind's.
    threads : int, optional
        ``simulate_batch``'s threads (default the machine's cores).
    heading : {"paper", "actuator"}, optional
        Another heading loop than the regime's.

    Returns
    -------
    list of dict or SimulationDiverged
        Per case: ``t`` and the ``KEEP`` signals, or the divergence
        (its note names the law, regime, seed and parameters).
    """
    from amsv_blocks.systems.run import run_many

    specs = case_specs(law, regime, kind, cases, dt=dt, t_final=t_final, heading=heading)
    out = []
    for (seed, p, off), res in zip(cases, run_many(specs, threads=threads, chunk=CHUNK, on_diverged="return")):
        if isinstance(res, Exception):
            res.add_note(f"law {law!r}, regime {regime!r}, {kind} run, seed {seed}, offset {off}, params {dict(p)}")
            out.append(res)
        else:
            out.append({"t": res.t, **{k: res[k] for k in KEEP}})
    return out


def tracking_row(sig, warmup_s: float = fp.TRACK_WARMUP_S) -> dict:
    """One tracking run's row (module docstring); a divergence is a lost run with NaN metrics.

    Parameters
    ----------
    sig : dict or SimulationDiverged
        From ``run_batch``.
    warmup_s : float
        Start of the scored window (s); short runs score their second half.

    Returns
    -------
    dict
        ``TRACKING_METRICS``, the cost terms ``cost_*``, the surge-force
        metrics, ``work_J``, ``lost`` and ``lost_reason``.
    """
    if isinstance(sig, Exception):
        row = {k: math.nan for k in _TRACK_NAN}
        row["cost"] = fp.FAIR_COST.penalty_diverged
        row.update(lost=True, lost_reason=" ".join(str(sig).split())[:300])
        return row
    t = sig["t"]
    t0 = min(warmup_s, 0.5 * t[-1])
    spec = fp.FAIR_COST if t0 == fp.FAIR_COST.t_start else dataclasses.replace(fp.FAIR_COST, t_start=t0)
    terms = tuning.cost_terms(sig, spec)
    ye_max, ye_rms = metrics.window_max_rms(t, sig["y_e"], t_start=t0)
    act = metrics.actuator_metrics(t, sig["tau_u"], sig["tau_r"], sig["u"], sig["r"], tau_u_max=SUPPLY_TAU_U_MAX,
                                   tau_r_max=SUPPLY_TAU_R_MAX, t_start=t0)
    win = t >= t0
    straight = win & (np.abs(sig["kappa_p"]) < fp.STRAIGHT_KAPPA)
    at_lim = metrics.at_limit(sig["tau_r"], SUPPLY_TAU_R_MAX)  # the one definition: >= 99 % of the rating
    row = {
        "ye_rms_m": ye_rms, "ye_max_m": ye_max, "tau_r_rms_Nm": act["tau_r_rms"],
        "tau_r_rate_mean_Nmps": act["tau_r_rate_mean"], "tau_r_at_limit_frac": act["tau_r_at_limit_frac"],
        "tau_r_at_limit_straight_frac": float(np.mean(at_lim[straight])) if straight.any() else math.nan,
        "tau_r_sign_changes_per_min": act["tau_r_sign_changes_per_min"],
        "tau_r_power_band_frac": act["tau_r_power_band_frac"], "cost": terms["cost"],
        "tau_r_power_above_f_high_frac": act["tau_r_power_above_f_high_frac"], "tau_u_rms_N": act["tau_u_rms"],
        "tau_u_rate_mean_Nps": act["tau_u_rate_mean"], "tau_u_at_limit_frac": act["tau_u_at_limit_frac"],
        "work_J": act["work_J"],
    }  # fmt: skip
    row.update({f"cost_{k}": float(v) for k, v in terms.items() if k not in ("cost", "diverged")})
    row.update(lost=bool(terms["diverged"]), lost_reason="non-finite signals" if terms["diverged"] else "")
    return row


def capture_row(sig, offset_m: float) -> dict:
    """One capture run's row (module docstring).

    Parameters
    ----------
    sig : dict or SimulationDiverged
        From ``run_batch``.
    offset_m : float
        The start offset (m).

    Returns
    -------
    dict
        ``CAPTURE_METRICS``, ``f_10`` and ``lost_reason``.
    """
    if isinstance(sig, Exception):
        return {"settling_time_s": math.nan, "overshoot_pct": math.nan, "ye_max_m": math.nan,
                "tau_r_at_limit_frac": math.nan, "f_10": math.nan, "lost": True,
                "lost_reason": " ".join(str(sig).split())[:300]}  # fmt: skip
    t, ye = sig["t"], sig["y_e"]
    gap = np.angle(np.exp(1j * (sig["psi"] - sig["gamma_p"])))
    f10 = float(np.mean(np.abs(gap) > fp.FAIR_COST.delta_10))
    band = metrics.settling_band(offset_m, 0.05, minimum=fp.CAPTURE_BAND_MIN_M)
    lost = f10 > 0.0
    return {
        "settling_time_s": math.nan if lost else metrics.settling_time(t, ye, band),
        "overshoot_pct": metrics.overshoot_pct(t, ye),
        "ye_max_m": float(np.max(np.abs(ye))),
        "tau_r_at_limit_frac": float(np.mean(np.abs(sig["tau_r"]) >= 0.99 * SUPPLY_TAU_R_MAX)),
        "f_10": f10, "lost": bool(lost), "lost_reason": "broke constraint (10)" if lost else "",
    }  # fmt: skip


def score_run(law: str, regime: str, seed: int, gains: Mapping, t_final: float | None = None,
              dt: float | None = None) -> dict:
    """One law's held-out numbers on one sea: its tracking row and, under limits, its 30 m capture.

    The step check's row (``step_check --fair``): the same runs as the report's, alone.

    Parameters
    ----------
    law, regime : str
        The law and the regime.
    seed : int
        Wave seed.
    gains : Mapping
        The law's block gains.
    t_final : float, optional
        Shorter runs (s).
    dt : float, optional
        RK4 step (s).

    Returns
    -------
    dict
        ``tracking_row``'s keys, ``settling_time_s`` and ``overshoot_pct``
        of the 30 m capture (NaN without limits), ``diverged`` (the tracking
        run was lost).
    """
    params = {k: float(v) for k, v in gains.items()}
    (sig,) = run_batch(law, regime, "tracking", [(int(seed), params, None)], dt=dt, t_final=t_final, threads=1)
    row = tracking_row(sig)
    row["diverged"] = row["lost"]
    row["settling_time_s"] = row["overshoot_pct"] = math.nan
    if fp.has_limits(regime):
        t_cap = None if t_final is None else min(float(t_final), fp.CAPTURE_T_S)
        (cap,) = run_batch(law, regime, "capture", [(int(seed), params, 30.0)], dt=dt, t_final=t_cap, threads=1)
        c = capture_row(cap, 30.0)
        row["settling_time_s"], row["overshoot_pct"] = c["settling_time_s"], c["overshoot_pct"]
    return row
