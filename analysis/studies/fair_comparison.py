"""The fair, physically feasible comparison of the guidance laws (issue 11).

One protocol for every law, two regimes, held-out seas, on Dask.

Laws (:data:`LAWS`): ``ft-eso-los`` (the paper's), ``alos``, ``ilos`` (its
baselines), the ablation ``eso-los`` (the ESO feeding a plain linear LOS) and
the oracle ``los-true-beta`` (a linear LOS fed the *true* sideslip: an upper
bound, not realisable). A law the loops of this build do not have is
reported as unavailable, with the reason, and left out of the tests.

Regimes (:data:`REGIMES`):

``paper``
    The paper's path (Algorithm 1 through the five poses), 3 m/s, no
    actuator limits; transient (settling, overshoot) on ``[0, 600 s]`` and
    turn tracking after it, the windows of the paper's tables.
``feasible``
    The thrusters' limits on (7.8e6 N m, 9.0e5 N), a cruise speed and a
    curvature bound the ship can hold with a margin for the sea's yaw
    moment (:data:`FEASIBLE`, from ``analysis.steady_turn``), the five poses
    planned with ``plan_path(..., kappa_max=...)`` after a straight lead-in
    (``with_lead_in``) on which the 30 m offset converges before the first
    turn; transient on the lead-in, turn tracking on the rest.
``feasible-filtered``
    The feasible regime with wave filtering in every loop (:data:`FILTERS`:
    the heading wave filter, ``wave_filter=True``, and the cross-track
    filter the ESO and the LOS read, ``track_filter=True``; their default
    bandwidths, ``docs/wave_filter.md``), each law tuned again with the
    filters on: the filter on/off comparison under one protocol.

Every run integrates at the scenario's step (``Scenario.dt_s``, the step
the step check passes at); ``step_check --fair`` re-scores the tuned gains at
half the step.

The protocol (:data:`FAIR_COST`, :data:`GAIN_SPACES`, :data:`TRAIN_SEEDS`,
:data:`HELDOUT_SEEDS`): every law tunes its look-ahead and its own gain (the
crab-angle estimator's: ESO ``lambda2``, ALOS ``gamma_alos``, ILOS
``sigma_ilos``; the oracle has none) with ``analysis.tuning.tune`` (Nelder-Mead
in log-gains, the same budget of evaluations), on the same training seeds,
for the same cost::

    J = RMS(y_e) + w RMS(tau_r)/tau_r_max + w_rate mean|tau_r'|/tau_r_max
        + w_sat (share of time at the limit) + 100 f_10,   diverged: 1e4

with ``w = 1``, ``w_rate = 1 s``, ``w_sat = 10`` (metres: a loop that sweeps
its whole yaw-moment range every second pays 1 m, one that sits at the limit
all the time 10 m). The tuned gains are scored on 16 held-out seeds never
used in tuning: mean, standard deviation, 95 % CI per metric, paired
Wilcoxon signed-rank tests (Holm) for each pair of laws.

Commands::

    python -m amsv_blocks.analysis.studies.fair_comparison --tune [--budget 24]
        tunes every law in both regimes and writes amsv_blocks/data/fair_gains.json
    python -m amsv_blocks.analysis.studies.fair_comparison --campaign [--scheduler ADDR]
        the full held-out campaign on Dask: fair_comparison_runs.parquet, the report
        section, the figures, and the 1- and 2-worker throughput
    python -m amsv_blocks.analysis.studies.reproduce --stage fair_comparison
        the report stage: scores the stored gains (no tuning)
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import math
import pathlib
import time
from collections.abc import Mapping, Sequence

import numpy as np

from amsv_blocks import metrics
from amsv_blocks.actuator import SUPPLY_TAU_R_MAX, SUPPLY_TAU_U_MAX
from amsv_blocks.analysis import stats, tuning
from amsv_blocks.simulate import SimulationDiverged
from amsv_blocks.systems.batch import FILTER_CASES

__all__ = [
    "FILTERS",
    "LAWS",
    "ORACLE",
    "REGIMES",
    "TRAIN_SEEDS",
    "HELDOUT_SEEDS",
    "FAIR_COST",
    "GAIN_SPACES",
    "FEASIBLE",
    "FeasibleChoice",
    "HELDOUT_METRICS",
    "GAINS_FILE",
    "regime_scenario",
    "regime_path",
    "law_available",
    "run_signals",
    "score_run",
    "tune_regimes",
    "write_gains",
    "load_gains",
    "heldout_tasks",
    "run_heldout",
    "summarise_table",
    "make_fair_comparison",
    "main",
]

#: Every law compared; the oracle last.
LAWS = ("ft-eso-los", "eso-los", "alos", "ilos", "los-true-beta")
#: Fed the true sideslip: an upper bound, not a realisable law.
ORACLE = "los-true-beta"
REGIMES = ("paper", "feasible", "feasible-filtered")
#: Loop options of the filtered regime: the tables' heading + cross-track case (the filters' own defaults).
FILTERS = dict(FILTER_CASES["heading+track"])
#: Wave seeds of the tuning (the same for every law and regime).
TRAIN_SEEDS = (1001, 1002)
#: Held-out wave seeds, never used in tuning.
HELDOUT_SEEDS = tuple(range(2001, 2017))
#: The quick report's held-out seeds and run length (s).
QUICK_SEEDS = (2001, 2002, 2003)
QUICK_T_FINAL = 400.0

#: The cost of every law (analysis.tuning.CostSpec; module docstring for the weights).
FAIR_COST = tuning.CostSpec(w=1.0, tau_r_scale=SUPPLY_TAU_R_MAX, w_rate=1.0, w_sat=10.0)
#: Evaluations per law and regime in the stored tuning.
DEFAULT_BUDGET = 24

#: Free parameters per law: look-ahead and the law's own gain (bounds, start).
#: Every look-ahead starts where its law asks the same approach angle at the
#: 30 m offset as a linear LOS at the paper's 381 m: ``atan(30 / 381)``; the
#: finite-time law (34) divides ``sig^0.45(30) = 4.63`` by its ``Delta``, so
#: its start is ``381 * 30^0.45 / 30 = 58.8`` (in m^0.45). The bounds span the
#: same factor of about 100 on each side of the start's order, down to 10 m
#: (an eighth of the ship) for the linear laws. The estimators' gains start at
#: the blocks' defaults.
_DELTA_FT_START = 381.0 * 30.0**0.45 / 30.0
GAIN_SPACES = {
    # Delta in m^rho2 (sig^0.45 law), lambda2 the ESO's sideslip gain
    "ft-eso-los": tuning.GainSpace(("Delta", "lambda2"), (1.0, 40.0), (400.0, 4000.0), (_DELTA_FT_START, 400.0)),
    "eso-los": tuning.GainSpace(("Delta_lin", "lambda2"), (10.0, 40.0), (2000.0, 4000.0), (381.0, 400.0)),
    "alos": tuning.GainSpace(("Delta_alos", "gamma_alos"), (10.0, 1e-7), (2000.0, 1e-4), (381.0, 3.5e-6)),
    "ilos": tuning.GainSpace(("Delta_ilos", "sigma_ilos"), (10.0, 0.05), (2000.0, 20.0), (381.0, 1.5)),
    "los-true-beta": tuning.GainSpace(("Delta_lin",), (10.0,), (2000.0,), (381.0,)),
}

#: Held-out metrics (per run) summarised in the report.
HELDOUT_METRICS = ("ye_rms_m", "ye_max_m", "tau_r_rms_Nm", "settling_time_s", "overshoot_pct",
                   "tau_r_rate_mean_Nmps", "tau_r_at_limit_frac", "tau_r_sign_changes_per_min",
                   "tau_r_power_band_frac", "cost")

#: The stored tuned gains (written by ``--tune``).
GAINS_FILE = pathlib.Path(__file__).resolve().parents[2] / "amsv_blocks" / "data" / "fair_gains.json"
if not GAINS_FILE.parent.is_dir():  # installed layout: analysis/ sits beside amsv_blocks/ only in the source tree
    import amsv_blocks as _pkg

    GAINS_FILE = pathlib.Path(_pkg.__file__).resolve().parent / "data" / "fair_gains.json"


@dataclasses.dataclass(frozen=True)
class FeasibleChoice:
    """The feasible regime's speed, turn bound and lead-in.

    Parameters
    ----------
    u_cruise : float
        Cruise speed (m/s).
    kappa_max : float
        Curvature bound of the planner (1/m).
    lead_in_m : float
        Straight lead-in before the first pose (m).
    """

    u_cruise: float = 2.25
    kappa_max: float = 1.0 / 300.0
    lead_in_m: float = 1500.0


#: 2.25 m/s and 300 m turns (Algorithm 1 cannot keep 350 m between poses 1 and 2): inside the thrusters with the 2-sigma sea margin
#: (docs/fair_comparison.md has the margins); 1.5 km of straight (11 min at
#: 2.25 m/s, about four LOS time constants at Delta = 381 m) before the first turn.
FEASIBLE = FeasibleChoice()


# ----------------------------------------------------------------------------------------------
# the regimes
# ----------------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=4)
def regime_path(regime: str):
    """The path of a regime (cached).

    Parameters
    ----------
    regime : {"paper", "feasible", "feasible-filtered"}
        The regime.

    Returns
    -------
    ReferencePath

    Raises
    ------
    ValueError
        An unknown regime.
    """
    from amsv_blocks.planning import plan_path, with_lead_in
    from amsv_blocks.systems.scenario import PAPER_POSES, PAPER_SCENARIO

    if regime == "paper":
        return PAPER_SCENARIO.path()
    if regime == "feasible-filtered":  # the same path (and the same object)
        return regime_path("feasible")
    if regime == "feasible":
        return plan_path(with_lead_in(np.asarray(PAPER_POSES), FEASIBLE.lead_in_m), kappa_max=FEASIBLE.kappa_max)
    raise ValueError(f"regime must be one of {REGIMES}, got {regime!r}")


@functools.lru_cache(maxsize=4)
def regime_scenario(regime: str):
    """The :class:`~amsv_blocks.systems.scenario.Scenario` of a regime and its windows.

    ``Scenario`` has no curvature bound yet: the path is :func:`regime_path`,
    and the scenario carries the rest (speed, limits flag, sea, start,
    step). ``steady_start_s`` is where turn tracking starts: 600 s in the
    paper regime, the end of the lead-in in the feasible ones.

    Parameters
    ----------
    regime : {"paper", "feasible", "feasible-filtered"}
        The regime.

    Returns
    -------
    Scenario
        With ``t_final_s`` set to the run to 250 m before the path's end.
    """
    from amsv_blocks.planning import with_lead_in
    from amsv_blocks.systems.scenario import PAPER_POSES, PAPER_SCENARIO

    path = regime_path(regime)
    if regime == "paper":
        sc = PAPER_SCENARIO
    else:
        poses = tuple(tuple(float(c) for c in p) for p in with_lead_in(np.asarray(PAPER_POSES), FEASIBLE.lead_in_m))
        sc = dataclasses.replace(PAPER_SCENARIO, poses=poses, u_cruise=FEASIBLE.u_cruise, actuator_limits=True,
                                 kappa_max=FEASIBLE.kappa_max,
                                 steady_start_s=FEASIBLE.lead_in_m / FEASIBLE.u_cruise)
        if regime == "feasible-filtered":
            sc = dataclasses.replace(sc, **FILTERS)
    t_final = math.floor((path.length - sc.s0_m - sc.end_margin_m) / sc.u_cruise / sc.noise_dt_s) * sc.noise_dt_s
    return dataclasses.replace(sc, t_final_s=round(t_final, 9))


def law_available(law: str) -> str:
    """Why a law cannot run in this build ("" when it can).

    Parameters
    ----------
    law : str
        A law of :data:`LAWS`.

    Returns
    -------
    str
        Empty, or the reason (no such loop, or a free parameter its loop lacks).
    """
    from amsv_blocks.systems.loops import GUIDANCE_LAWS, loop_param_keys

    if law not in GUIDANCE_LAWS:
        return f"no loop {law!r} in systems.loops (laws: {', '.join(GUIDANCE_LAWS)})"
    keys = set().union(*loop_param_keys(law).values())
    missing = [k for k in GAIN_SPACES[law].names if k not in keys]
    if missing:
        return f"the {law!r} loop has no parameter(s) {missing}"
    return ""


def actuator_model() -> str:
    """How the limits enter the loops (recorded in the gains file: other limits make its gains stale).

    Returns
    -------
    str
        The actuator block of ``build_loop(..., actuator_limits=True)``.
    """
    return "build_loop(actuator_limits=True): saturation 9.0e5 N / 7.8e6 N m and 1 s thruster lag"


def run_signals(law: str, regime: str, seed: int, gains: Mapping, t_final: float | None = None,
                dt: float | None = None) -> dict:
    """Simulate one law in one regime on one sea (``run_scenario`` on the regime's path); its signals.

    Parameters
    ----------
    law : str
        A law of :data:`LAWS`.
    regime : {"paper", "feasible", "feasible-filtered"}
        The regime.
    seed : int
        Wave seed.
    gains : Mapping
        The law's free parameters (block-parameter overrides).
    t_final : float, optional
        Simulated time (s); default the regime's whole path.
    dt : float, optional
        RK4 step (s); default the scenario's (the step check halves it).

    Returns
    -------
    dict
        ``t``, ``y_e``, ``tau_r``, ``tau_u``, ``psi``, ``gamma_p``, ``u``, ``r`` (arrays).

    Raises
    ------
    SimulationDiverged
        The run went non-finite or ``|y_e|`` passed the 300 m guard.
    ValueError
        An unavailable law (the reason), a bad gain.
    """
    from amsv_blocks.systems.run import run_scenario

    reason = law_available(law)
    if reason:
        raise ValueError(f"run_signals: law {law!r} unavailable: {reason}")
    sc = regime_scenario(regime)
    try:
        res = run_scenario(law, sc, dt=dt, t_final=t_final, seed=int(seed),
                           params={k: float(v) for k, v in gains.items()},
                           path=regime_path(regime))
    except SimulationDiverged as exc:
        exc.add_note(f"law {law!r}, regime {regime!r}, seed {seed}, gains {dict(gains)}")
        raise
    out = {"t": res.t}
    for name in ("y_e", "tau_r", "tau_u", "psi", "gamma_p", "u", "r"):
        out[name] = res[name]
    return out


def _train_signals(law, gains, seed, regime, t_final):
    """``analysis.tuning``'s run function: ``(law, gains, seed) -> signals``."""
    return run_signals(law, regime, seed, gains, t_final)


# ----------------------------------------------------------------------------------------------
# one run's row
# ----------------------------------------------------------------------------------------------

_NAN_ROW_KEYS = HELDOUT_METRICS + ("cost_ye_rms_m", "cost_effort", "cost_rate_r", "cost_f_sat", "cost_f_10",
                                   "tau_r_power_above_f_high_frac", "tau_u_rms_N", "tau_u_rate_mean_Nps",
                                   "tau_u_at_limit_frac", "work_J")


def score_run(law: str, regime: str, seed: int, gains: Mapping, t_final: float | None = None,
              dt: float | None = None) -> dict:
    """One held-out run as a row of the campaign table (a divergence is a row).

    Turn tracking (``ye_rms_m``, ``ye_max_m``, ``tau_r_rms_Nm`` and the wear
    metrics) is measured after the regime's ``steady_start_s`` (the lead-in's
    end or 600 s), the transient (``settling_time_s`` to the 5 % band of the
    30 m offset, ``overshoot_pct``) before it; the cost terms over the whole run.

    Parameters
    ----------
    law, regime : str
        The law and the regime.
    seed : int
        Wave seed.
    gains : Mapping
        The law's tuned parameters.
    t_final : float, optional
        Simulated time (s); default the whole path.
    dt : float, optional
        RK4 step (s); default the scenario's.

    Returns
    -------
    dict
        Flat scalars: :data:`HELDOUT_METRICS`, the cost terms (``cost_*``),
        the surge-force metrics, ``work_J``, ``diverged`` and ``diverged_reason``.
    """
    sc = regime_scenario(regime)
    try:
        sig = run_signals(law, regime, seed, gains, t_final, dt)
    except SimulationDiverged as exc:
        row = {k: math.nan for k in _NAN_ROW_KEYS}
        row["cost"] = FAIR_COST.penalty_diverged
        row.update(diverged=True, diverged_reason=" ".join(str(exc).split())[:300])
        return row
    t, ye = sig["t"], sig["y_e"]
    t_turn = min(sc.steady_start_s, 0.5 * t[-1])  # short (quick) runs: the second half
    terms = tuning.cost_terms(sig, FAIR_COST)
    ye_max, ye_rms = metrics.window_max_rms(t, ye, t_start=t_turn)
    band = metrics.settling_band(ye[0], sc.settle_fraction)
    act = metrics.actuator_metrics(t, sig["tau_u"], sig["tau_r"], sig["u"], sig["r"], tau_u_max=SUPPLY_TAU_U_MAX,
                                   tau_r_max=SUPPLY_TAU_R_MAX, t_start=t_turn)
    row = {
        "ye_rms_m": ye_rms,
        "ye_max_m": ye_max,
        "tau_r_rms_Nm": act["tau_r_rms"],
        "settling_time_s": metrics.settling_time(t, ye, band, t_start=0.0, t_end=t_turn),
        "overshoot_pct": metrics.overshoot_pct(t, ye, t_start=0.0, t_end=t_turn),
        "tau_r_rate_mean_Nmps": act["tau_r_rate_mean"],
        "tau_r_at_limit_frac": act["tau_r_at_limit_frac"],
        "tau_r_sign_changes_per_min": act["tau_r_sign_changes_per_min"],
        "tau_r_power_band_frac": act["tau_r_power_band_frac"],
        "cost": terms["cost"],
        "tau_r_power_above_f_high_frac": act["tau_r_power_above_f_high_frac"],
        "tau_u_rms_N": act["tau_u_rms"],
        "tau_u_rate_mean_Nps": act["tau_u_rate_mean"],
        "tau_u_at_limit_frac": act["tau_u_at_limit_frac"],
        "work_J": act["work_J"],
    }
    row.update({f"cost_{k}": float(v) for k, v in terms.items() if k not in ("cost", "diverged")})
    row.update(diverged=bool(terms["diverged"]), diverged_reason="non-finite signals" if terms["diverged"] else "")
    return row


def _campaign_row(law, regime, seed, gains, t_final=None):
    """``systems.campaign``'s run function: ``(law, regime, seed, gains) -> row``."""
    return score_run(law, regime, seed, gains, t_final)


# ----------------------------------------------------------------------------------------------
# tuning
# ----------------------------------------------------------------------------------------------


def protocol(train_seeds=TRAIN_SEEDS, heldout_seeds=HELDOUT_SEEDS, budget: int = DEFAULT_BUDGET) -> dict:
    """The protocol as the report states it.

    Parameters
    ----------
    train_seeds, heldout_seeds : sequence of int
        Seeds.
    budget : int
        Evaluations per law.

    Returns
    -------
    dict
        ``train_seeds``, ``heldout_seeds``, ``optimizer``, ``evaluations_per_law``, ``step_s`` (the
        RK4 step of every run), ``filters`` (the filtered regime's loop options), ``cost``, ``gain_spaces``.
    """
    from amsv_blocks.systems.scenario import PAPER_SCENARIO

    if not tuning.seeds_disjoint(train_seeds, heldout_seeds):
        raise ValueError(f"held-out seeds {list(heldout_seeds)} overlap the training seeds {list(train_seeds)}")
    c = FAIR_COST
    return {
        "train_seeds": [int(s) for s in train_seeds],
        "heldout_seeds": [int(s) for s in heldout_seeds],
        "optimizer": (f"scipy.optimize.minimize Nelder-Mead in log-gains, box bounds, initial step log 2, "
                      f"hard budget of {int(budget)} cost evaluations x {len(train_seeds)} training seeds"),
        "evaluations_per_law": int(budget),
        "step_s": float(PAPER_SCENARIO.dt_s),
        "filters": dict(FILTERS),
        "cost": {
            "formula": "RMS(y_e) + w RMS(tau_r)/tau_r_scale + w_rate mean|dtau_r/dt|/tau_r_scale + w_sat f_sat "
                       "+ penalty_10 f_10 (whole run); diverged: penalty_diverged",
            "w": c.w, "w_rate_s": c.w_rate, "w_sat": c.w_sat, "tau_r_scale_Nm": c.tau_r_scale,
            "delta_10_rad": c.delta_10, "penalty_10": c.penalty_10, "penalty_diverged": c.penalty_diverged,
        },
        "gain_spaces": {law: {"names": list(s.names), "lower": list(s.lower), "upper": list(s.upper),
                              "start": list(s.start)} for law, s in GAIN_SPACES.items()},
    }


def tune_regimes(budget: int = DEFAULT_BUDGET, train_seeds: Sequence[int] = TRAIN_SEEDS, *,
                 regimes: Sequence[str] = REGIMES, laws: Sequence[str] = LAWS, t_final: float | None = None,
                 map_fn=map) -> dict:
    """Tune every available law in every regime by the one protocol.

    Parameters
    ----------
    budget : int
        Cost evaluations per law and regime.
    train_seeds : sequence of int
        Training seeds.
    regimes, laws : sequence of str
        What to tune.
    t_final : float, optional
        Run length (s; default the whole path; tests use a few seconds).
    map_fn : callable
        ``map``-like evaluator of the seeds (``systems.campaign.client_map`` for Dask).

    Returns
    -------
    dict
        The content of the gains file (:func:`write_gains`).
    """
    out = {"protocol": protocol(train_seeds, HELDOUT_SEEDS, budget), "t_final_s": t_final,
           "actuator_model": actuator_model(), "regimes": {}}
    for regime in regimes:
        laws_out = {}
        for law in laws:
            reason = law_available(law)
            if reason:
                laws_out[law] = {"available": False, "reason": reason}
                continue
            run_fn = functools.partial(_train_signals, regime=regime, t_final=t_final)
            res = tuning.tune(functools.partial(_law_run, run_fn, law), GAIN_SPACES[law], train_seeds,
                              FAIR_COST, budget, map_fn=map_fn)
            laws_out[law] = {
                "available": True,
                "gains": res.gains,
                "train_cost": res.cost,
                "n_evaluations": res.n_evaluations,
                "train_terms": [{k: v for k, v in t.items()} for t in res.terms],
                "history": [{"gains": g, **terms} for (g, _c), terms in zip(res.history, res.history_terms)],
            }
        out["regimes"][regime] = laws_out
    return out


def _law_run(run_fn, law, gains, seed):
    return run_fn(law, gains, seed)


def write_gains(data: Mapping, path=GAINS_FILE) -> pathlib.Path:
    """Write the tuned gains as JSON (sorted keys, NaN as null: byte-identical for equal data).

    Parameters
    ----------
    data : Mapping
        From :func:`tune_regimes`.
    path : str or Path
        Target file.

    Returns
    -------
    Path
    """
    from .report_io import jsonable

    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_nan_to_none(jsonable(data)), indent=1, sort_keys=True, allow_nan=False) + "\n")
    return path


def _nan_to_none(obj):
    """NaN (a diverged seed's terms) as JSON null."""
    if isinstance(obj, dict):
        return {k: _nan_to_none(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_nan_to_none(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def load_gains(path=GAINS_FILE) -> dict:
    """The stored tuned gains.

    Parameters
    ----------
    path : str or Path
        The gains file.

    Returns
    -------
    dict

    Raises
    ------
    ValueError
        A missing file (the message says how to make it).
    """
    path = pathlib.Path(path)
    if not path.exists():
        raise ValueError(f"no tuned gains at {path}: run python -m amsv_blocks.analysis.studies.fair_comparison --tune")
    return json.loads(path.read_text())


# ----------------------------------------------------------------------------------------------
# held-out scoring
# ----------------------------------------------------------------------------------------------


def heldout_tasks(gains: Mapping, seeds: Sequence[int] = HELDOUT_SEEDS, regimes: Sequence[str] = REGIMES) -> list:
    """The held-out campaign: every available tuned law x regime x seed.

    Parameters
    ----------
    gains : Mapping
        The gains file's content.
    seeds : sequence of int
        Held-out seeds.
    regimes : sequence of str
        Regimes.

    Returns
    -------
    list of systems.campaign.Task
    """
    from amsv_blocks.systems.campaign import make_tasks

    tasks = []
    for regime in regimes:
        for law, entry in gains["regimes"].get(regime, {}).items():
            if entry.get("available"):
                tasks += make_tasks([law], [regime], seeds, {law: entry["gains"]})
    return tasks


def run_heldout(tasks: Sequence, path, *, workers: int = 2, scheduler: str | None = None,
                t_final: float | None = None, progress: bool = False):
    """Run the held-out tasks into the tidy table at ``path`` (resumes; same seeds, same table).

    Parameters
    ----------
    tasks : sequence of Task
        From :func:`heldout_tasks`.
    path : str or Path
        ``*.parquet`` or ``*.csv``.
    workers : int
        Dask workers of a local cluster; 0 runs in this process (same rows).
    scheduler : str, optional
        A running Dask scheduler's address.
    t_final : float, optional
        Run length (s).
    progress : bool
        Progress bar.

    Returns
    -------
    pandas.DataFrame
    """
    from amsv_blocks.systems import campaign

    run_fn = functools.partial(_campaign_row, t_final=t_final) if t_final is not None else _campaign_row
    if scheduler is None and int(workers) == 0:
        old = campaign.read_table(path)
        rows = old.to_dict("records") if len(old) else []
        done = {r["key"] for r in rows}
        rows += [campaign.run_task(run_fn, t) for t in tasks if t.key not in done]
        df = campaign._ordered(rows, tasks)
        campaign.write_table(df, path)
        return df
    return campaign.run_campaign(run_fn, tasks, path, scheduler=scheduler, n_workers=max(1, int(workers)),
                                 progress=progress)


def _summary(values) -> dict:
    s = stats.summarize(values)
    return {"mean": s["mean"], "std": s["std"], "ci95": list(s["ci95"]), "n": s["n"]}


def summarise_table(df, gains: Mapping) -> dict:
    """Per regime and law: gains, training cost, divergences, held-out summaries; paired tests.

    Parameters
    ----------
    df : pandas.DataFrame
        The campaign table.
    gains : Mapping
        The gains file's content.

    Returns
    -------
    dict
        ``regime -> {actuator_limits, u_cruise_mps, kappa_max_1pm, laws, wilcoxon}``
        (the report's ``regimes``).
    """
    out = {}
    for regime in REGIMES:
        sc = regime_scenario(regime)
        path = regime_path(regime)
        s = np.linspace(0.0, path.length, 20001)
        kappa_peak = float(np.max(np.abs(np.asarray(path.evaluate(s)[3]))))
        entry = {
            "actuator_limits": bool(sc.actuator_limits),
            "actuator_model": actuator_model() if sc.actuator_limits else "none",
            "u_cruise_mps": float(sc.u_cruise),
            "kappa_max_1pm": None if regime == "paper" else FEASIBLE.kappa_max,
            "filters": dict(FILTERS) if regime == "feasible-filtered" else {},
            "path_peak_kappa_1pm": kappa_peak,
            "path_length_m": float(path.length),
            "transient_window_s": [0.0, float(sc.steady_start_s)],
            "lead_in_m": 0.0 if regime == "paper" else FEASIBLE.lead_in_m,
            "laws": {},
        }
        sub = df[df["regime"] == regime] if len(df) else df
        samples = {m: {} for m in HELDOUT_METRICS}
        for law in LAWS:
            g = gains["regimes"].get(regime, {}).get(law, {"available": False, "reason": "not tuned"})
            if not g.get("available"):
                reason = g.get("reason", "")
                if not law_available(law):  # the loops have it now; the stored gains do not
                    reason = f"not tuned yet (stored: {reason}): run --tune --law {law}"
                entry["laws"][law] = {"available": False, "reason": reason, "oracle": law == ORACLE}
                continue
            rows = sub[sub["law"] == law] if len(sub) else sub
            div = rows[rows["diverged"]] if len(rows) else rows
            ok = rows[~rows["diverged"]] if len(rows) else rows
            law_out = {
                "available": True,
                "oracle": law == ORACLE,
                "label": f"{law} (oracle: true sideslip, not realisable)" if law == ORACLE else law,
                "gains": g["gains"],
                "train_cost": g["train_cost"],
                "n_heldout": int(len(rows)),
                "diverged": int(len(div)),
                "diverged_seeds": [int(x) for x in div["seed"]] if len(div) else [],
                "diverged_reasons": sorted(set(div["diverged_reason"])) if len(div) else [],
                "heldout": {},
            }
            for m in HELDOUT_METRICS:
                vals = ok[m].to_numpy(dtype=float) if len(ok) else np.array([])
                vals = vals[np.isfinite(vals)]
                if vals.size:
                    law_out["heldout"][m] = _summary(vals)
                    law_out["heldout"][m]["n_not_finite"] = int(len(ok) - vals.size)
                else:
                    law_out["heldout"][m] = {"mean": None, "std": None, "ci95": [None, None], "n": 0}
                samples[m][law] = dict(zip(ok["seed"].astype(int), ok[m].astype(float))) if len(ok) else {}
            entry["laws"][law] = law_out
        entry["wilcoxon"] = _pairwise(samples)
        out[regime] = entry
    return out


def _pairwise(samples) -> dict:
    """Paired Wilcoxon tests per metric over the seeds every law finished with a finite value."""
    out = {}
    for m, by_law in samples.items():
        laws = [law for law in by_law if by_law[law]]
        if len(laws) < 2:
            continue
        common = sorted(set.intersection(*(set(s for s, v in by_law[law].items() if math.isfinite(v))
                                          for law in laws)))
        if len(common) < 2:
            out[m] = {"n_common_seeds": len(common), "pairs": []}
            continue
        paired = {law: [by_law[law][s] for s in common] for law in laws}
        out[m] = {"n_common_seeds": len(common), "pairs": stats.pairwise_wilcoxon(paired)}
    return out


# ----------------------------------------------------------------------------------------------
# figures
# ----------------------------------------------------------------------------------------------


def _figure_region(out: pathlib.Path) -> pathlib.Path:
    import matplotlib.pyplot as plt

    from amsv_blocks.analysis.steady_turn import plot_feasible_region

    fig = plot_feasible_region(points={"paper (3 m/s, 213 m)": (3.0, 1.0 / 213.0),
                                       f"feasible ({FEASIBLE.u_cruise} m/s, {1 / FEASIBLE.kappa_max:.0f} m)":
                                           (FEASIBLE.u_cruise, FEASIBLE.kappa_max)})
    path = out / "fair_feasible_region.png"
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)
    return path


def _figure_boxes(out: pathlib.Path, df, regime: str) -> pathlib.Path:
    import matplotlib.pyplot as plt

    sub = df[(df["regime"] == regime) & (~df["diverged"])] if len(df) else df
    shown = HELDOUT_METRICS
    fig, axes = plt.subplots(2, 5, figsize=(17, 6.5))
    for ax, m in zip(axes.ravel(), shown):
        laws = [law for law in LAWS if len(sub) and (sub["law"] == law).any()]
        data = [sub[sub["law"] == law][m].dropna().to_numpy(dtype=float) for law in laws]
        ax.boxplot([d if d.size else [np.nan] for d in data])
        ax.set_xticks(range(1, len(laws) + 1), [law.replace("-", "-\n", 1) for law in laws], fontsize=7)
        ax.set_title(m, fontsize=9)
    fig.suptitle(f"Held-out seeds, regime {regime!r} (tuned gains; {ORACLE}: oracle, not realisable)")
    fig.tight_layout()
    path = out / f"fair_boxes_{regime}.png"
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def _figure_pareto(out: pathlib.Path, gains: Mapping, regime: str) -> pathlib.Path:
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.5))
    for law, entry in gains["regimes"].get(regime, {}).items():
        if not entry.get("available"):
            continue
        hist = [h for h in entry["history"] if h.get("n_diverged", 0) == 0]
        if not hist:
            continue
        ye = np.array([h["ye_rms_m"] for h in hist])
        for ax, key, scale in ((a1, "effort", 1.0), (a2, "rate_r", 1.0)):
            x = np.array([h[key] for h in hist]) * scale
            idx = tuning.pareto_front(ye, x)
            (line,) = ax.plot(x[idx], ye[idx], "-o", ms=3, label=law)
            ax.plot(x, ye, ".", color=line.get_color(), alpha=0.3)
    a1.set_xlabel("RMS tau_r / tau_r_max (-)")
    a2.set_xlabel("mean |d tau_r/dt| / tau_r_max (1/s): wear")
    for ax in (a1, a2):
        ax.set_ylabel("RMS y_e, training seeds (m)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.legend(fontsize=7)
    fig.suptitle(f"Pareto fronts over the weights (every evaluated gain set; line: non-dominated), regime {regime!r}")
    fig.tight_layout()
    path = out / f"fair_pareto_{regime}.png"
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------------------------
# the report stage
# ----------------------------------------------------------------------------------------------


def _markdown(report: Mapping) -> str:
    lines = [f"Protocol: {report['protocol']['optimizer']}; training seeds {report['protocol']['train_seeds']}, "
             f"{len(report['protocol']['heldout_seeds'])} held-out seeds. Gains: {report['gains_source']}.", ""]
    for regime, entry in report["regimes"].items():
        filters = ", ".join(k for k, v in entry.get("filters", {}).items() if v) or "none"
        lines += [f"### Regime `{regime}` (limits {'on' if entry['actuator_limits'] else 'off'}, "
                  f"U = {entry['u_cruise_mps']} m/s, kappa_max = {entry['kappa_max_1pm']}, filters: {filters})", "",
                  "| law | gains | diverged | y_e RMS (m) | y_e max (m) | tau_r RMS (N m) | settling (s) | "
                  "overshoot (%) | tau_r rate (N m/s) | at limit | reversals (1/min) | wave band | cost |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for law, le in entry["laws"].items():
            if not le.get("available"):
                lines.append(f"| {law} | unavailable: {le['reason']} |||||||||||")
                continue
            h = le["heldout"]

            def f(m, fmt=".3g"):
                v = h[m]["mean"]
                return "n/a" if v is None else f"{v:{fmt}} ± {h[m]['std']:{fmt}}"

            g = ", ".join(f"{k} = {v:.4g}" for k, v in le["gains"].items())
            lines.append(f"| {le['label']} | {g} | {le['diverged']}/{le['n_heldout']} | {f('ye_rms_m')} | "
                         f"{f('ye_max_m')} | {f('tau_r_rms_Nm')} | {f('settling_time_s')} | {f('overshoot_pct')} | "
                         f"{f('tau_r_rate_mean_Nmps')} | {f('tau_r_at_limit_frac')} | "
                         f"{f('tau_r_sign_changes_per_min')} | {f('tau_r_power_band_frac')} | {f('cost')} |")
        lines.append("")
    return "\n".join(lines)


def make_fair_comparison(out_dir, quick: bool = False, *, gains_path=GAINS_FILE, seeds: Sequence[int] | None = None,
                         t_final: float | None = None, workers: int = 2, scheduler: str | None = None,
                         progress: bool = False) -> dict:
    """The report stage: score the stored tuned gains on the held-out seeds, in both regimes.

    The stage does not tune (that is ``--tune``, which writes the gains file
    from the training seeds): it runs the campaign table, summarises it and
    draws the figures. ``quick``: 3 held-out seeds, 400 s runs.

    Parameters
    ----------
    out_dir : str or Path
        Output folder.
    quick : bool
        The small size.
    gains_path : str or Path
        The tuned gains.
    seeds : sequence of int, optional
        Held-out seeds (default :data:`HELDOUT_SEEDS`, quick :data:`QUICK_SEEDS`).
    t_final : float, optional
        Run length (s; default the whole path, quick 400 s).
    workers : int
        Dask workers (0: in this process).
    scheduler : str, optional
        A running Dask scheduler.
    progress : bool
        Progress bar.

    Returns
    -------
    dict
        ``files``, ``data`` (``protocol``, ``regimes``, ...) and ``markdown``.
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    gains = load_gains(gains_path)
    seeds = tuple(seeds) if seeds is not None else (QUICK_SEEDS if quick else HELDOUT_SEEDS)
    if t_final is None and quick:
        t_final = QUICK_T_FINAL
    train = gains["protocol"]["train_seeds"]
    prot = protocol(train, seeds, gains["protocol"]["evaluations_per_law"])
    tasks = heldout_tasks(gains, seeds)
    table = out / "fair_comparison_runs.parquet"
    t0 = time.perf_counter()
    df = run_heldout(tasks, table, workers=workers, scheduler=scheduler, t_final=t_final, progress=progress)
    wall = time.perf_counter() - t0
    # The table keeps rows of earlier gains (resumable campaigns); only this gains file's rows count.
    keys = {t.key for t in tasks}
    df = df[df["key"].isin(keys)].reset_index(drop=True) if len(df) else df
    regimes = summarise_table(df, gains)
    files = [str(table), str(_figure_region(out))]
    for regime in REGIMES:
        files.append(str(_figure_boxes(out, df, regime)))
        files.append(str(_figure_pareto(out, gains, regime)))
    report = {
        "protocol": prot,
        "gains_source": (f"stored tuned gains {pathlib.Path(gains_path).name}, reproduced by "
                         f"`python -m amsv_blocks.analysis.studies.fair_comparison --tune` from the same seeds"),
        "quick": bool(quick),
        "t_final_s": t_final,
        "gains_actuator_model": gains.get("actuator_model"),
        # gains tuned with another actuator model than the loops now have: re-run --tune
        "gains_stale": gains.get("actuator_model") != actuator_model(),
        "n_runs": int(len(df)),
        "campaign_wall_s": wall,
        "regimes": regimes,
    }
    return {"files": files, "data": report, "markdown": _markdown(report),
            "timings": {"wall_per_run_s": wall / max(1, len(tasks))}}


# ----------------------------------------------------------------------------------------------
# command line
# ----------------------------------------------------------------------------------------------


def throughput(tasks: Sequence, out: pathlib.Path, t_final: float | None = None) -> dict:
    """Runs per second with 1 and 2 Dask workers on the same tasks, and their ratio.

    Parameters
    ----------
    tasks : sequence of Task
        The runs (each worker count gets a fresh table).
    out : Path
        Folder of the scratch tables.
    t_final : float, optional
        Run length (s).

    Returns
    -------
    dict
        ``runs``, ``wall_1_s``, ``wall_2_s``, ``ratio`` (2-worker over 1-worker throughput).
    """
    walls = {}
    for n in (1, 2):
        path = out / f".throughput_{n}.parquet"
        path.unlink(missing_ok=True)
        t0 = time.perf_counter()
        run_heldout(tasks, path, workers=n, t_final=t_final)
        walls[n] = time.perf_counter() - t0
        path.unlink(missing_ok=True)
    return {"runs": len(tasks), "wall_1_s": walls[1], "wall_2_s": walls[2], "ratio": walls[1] / walls[2]}


def main(argv=None) -> None:
    """Command line (``--help`` lists the options).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).
    """
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.studies.fair_comparison",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--tune", action="store_true", help="tune every law in both regimes; write the gains file")
    ap.add_argument("--budget", type=int, default=DEFAULT_BUDGET, help="evaluations per law (default %(default)s)")
    ap.add_argument("--law", action="append", dest="laws", choices=LAWS,
                    help="with --tune: tune only this law (repeatable), merged into the existing gains file")
    ap.add_argument("--regime", action="append", dest="regimes", choices=REGIMES,
                    help="with --tune: tune only this regime (repeatable), merged into the existing gains file")
    ap.add_argument("--gains", default=str(GAINS_FILE), help="gains file (default: the stored one)")
    ap.add_argument("--campaign", action="store_true", help="the full held-out campaign on Dask")
    ap.add_argument("--out", default="results", help="output folder of the campaign")
    ap.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    ap.add_argument("--workers", type=int, default=2, help="local Dask workers (0: in this process)")
    ap.add_argument("--t-final", type=float, default=None, help="run length (s); default the whole path")
    ap.add_argument("--throughput", action="store_true", help="with --campaign: time 1 and 2 workers")
    args = ap.parse_args(argv)
    if args.tune:
        t0 = time.perf_counter()
        data = tune_regimes(args.budget, t_final=args.t_final, laws=args.laws or LAWS,
                            regimes=args.regimes or REGIMES)
        if (args.laws or args.regimes) and pathlib.Path(args.gains).exists():
            old = load_gains(args.gains)
            if old["protocol"] != json.loads(json.dumps(data["protocol"])) or old["actuator_model"] != data["actuator_model"]:
                raise SystemExit("--law/--regime: the gains file was tuned under another protocol or actuator "
                                 "model; tune all laws and regimes")
            for regime, laws in data["regimes"].items():
                old["regimes"].setdefault(regime, {}).update(laws)
            data = old
        path = write_gains(data, args.gains)
        print(f"tuned in {time.perf_counter() - t0:.0f} s; wrote {path}")
        for regime, laws in data["regimes"].items():
            for law, e in laws.items():
                print(f"  {regime:9s} {law:14s}", e.get("gains", e.get("reason")), e.get("train_cost", ""))
    if args.campaign:
        out = pathlib.Path(args.out)
        res = make_fair_comparison(out, gains_path=args.gains, workers=args.workers, scheduler=args.scheduler,
                                   t_final=args.t_final, progress=True)
        (out / "fair_comparison.json").write_text(json.dumps(res["data"], indent=1, default=float))
        (out / "fair_comparison.md").write_text(res["markdown"])
        print(res["markdown"])
        if args.throughput:
            tasks = heldout_tasks(load_gains(args.gains), HELDOUT_SEEDS[:8], ["feasible"])
            tp = throughput(tasks, out, args.t_final)
            print(f"throughput: {tp['runs']} runs, 1 worker {tp['wall_1_s']:.1f} s, 2 workers {tp['wall_2_s']:.1f} s, "
                  f"ratio {tp['ratio']:.2f}")
    if not (args.tune or args.campaign):
        ap.print_help()


if __name__ == "__main__":
    main()
