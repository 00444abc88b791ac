"""The fair comparison's protocol: laws, regimes, the runs' starts, gain spaces, the cost.

One protocol for every law (``docs/fair_comparison.md``). This module holds
its definitions and nothing that runs; ``.fair_scoring`` runs and scores,
``.fair_campaign`` tunes and writes the gains file, ``.fair_comparison``
is the report stage.

Laws (``LAWS``): the shipped laws of the registry
(``amsv_blocks.guidance``), ordered by their ``kind``: ``ft-eso-los`` (the
paper's), the ablation ``eso-los`` (the ESO feeding a plain linear LOS),
``alos``, ``ilos`` (the paper's baselines) and the oracle ``los-true-beta``
(a linear LOS fed the *true* sideslip: an upper bound, not realisable)
last. Each law with a capture option in its record (``LINEAR_LAWS``: all
but ``ft-eso-los``) is also scored with it (``capture_params``), as the
variant ``<law>+capture``. Every function below also takes a user's law
(a registered name or a ``GuidanceLaw`` record, ``docs/own_law.md``):
its gains, boxes and scaling are its record's.

Regimes (``REGIMES``): ``paper`` (the paper's path, 3 m/s, no limits, the
paper's heading loop), ``feasible`` (the thrusters' limits on, 2.25 m/s, 300 m
turns after a 1.5 km straight lead-in, ``FEASIBLE``) and
``feasible-filtered`` (the same with the wave filters, ``FILTERS``).

Two kinds of run (``run_scenario_of``):

tracking
    Started ``TRACK_Y0_M`` off the path, ``TRACK_WARMUP_S`` before
    the first turn (the lead-in's last 675 m in the feasible regimes, the
    path's start in the paper's); scored after the warm-up only: the turns
    and the straights between them. Tuning and the headline table.
capture
    Started ``CAPTURE_OFFSETS_M`` off the path at its start, for
    ``CAPTURE_T_S`` on the straight lead-in, limits on (the regimes with
    actuator limits only): settling time, overshoot and whether the path
    was lost (left the ``CORRIDOR_M`` corridor or broke constraint (10)).

Gain spaces (``GAIN_SPACES``, ``gain_space``): every law's free parameters
in the dimensionless form its theory scales (its record's ``gains``), each
box the same range ``[0.1, 10]`` around the same centre 1 (``block_gains``
maps them to the blocks' parameters with the record's ``block_gains``):

* ``delta``: the look-ahead over the ship length ``L = 76.2 m``; for the
  finite-time law (34), whose ``Delta`` is in m^0.45, the equivalent linear
  look-ahead at a 1 m cross-track error (``Delta_eq(y) = Delta |y|^0.55``);
* ``zeta``: the damping ratio of the law's crab-angle estimate, linearised
  about the path (the blocks' docstrings): ALOS ``gamma = 1 / (4 zeta^2
  Delta^2)`` (its update carries ``U``: MSS's ``gamma_h = gamma U``, so
  ``gamma_h = U / (4 zeta^2 Delta^2)``), ILOS ``sigma = U / (4 zeta^2)``,
  the ESO's ``lambda2 = lambda1^2 / (4 zeta^2 U)`` (polynomial
  ``s^2 + lambda1 s + U lambda2``, ``lambda1`` at the paper's 20).

The cost (``FAIR_COST``, on the tracking window)::

    J = RMS(y_e) + w RMS(tau_r)/tau_r_max + w_rate mean|tau_r'|/tau_r_max
        + w_sat (share of time at the limit) + 100 f_10,   diverged: 1e4

``w = 1``, ``w_rate = 1 s``, ``w_sat = 10`` (metres).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import pathlib
from collections.abc import Mapping

import numpy as np

from amsv_blocks.actuator import SUPPLY_TAU_R_MAX
from amsv_blocks.analysis import tuning
from amsv_blocks.guidance import DAMPING, LOOKAHEAD, SHIPPED_LAWS, guidance_law, guidance_laws
from amsv_blocks.systems.batch import FILTER_CASES
from amsv_blocks.vessel import SUPPLY_VESSEL

__all__ = [
    "LAWS", "ORACLE", "LINEAR_LAWS", "REGIMES", "FILTERS", "TRAIN_SEEDS", "HELDOUT_SEEDS", "QUICK_SEEDS",
    "FEASIBLE", "FeasibleChoice", "SHIP_LENGTH_M", "FAIR_COST", "GAIN_SPACES", "BOX", "NOMINAL", "gain_space",
    "TRACK_Y0_M", "TRACK_WARMUP_S", "CAPTURE_OFFSETS_M", "CAPTURE_T_S", "CAPTURE_BAND_MIN_M", "CORRIDOR_M",
    "STRAIGHT_KAPPA", "CAPTURE_FAR_M", "GAINS_FILE", "regime_path", "regime_scenario", "run_scenario_of",
    "has_limits", "law_available", "actuator_model", "heading_of", "block_gains", "capture_params", "variant_params",
    "variants", "load_gains", "write_gains",
]

#: The order of the laws' kinds in the comparison: the paper's law, the ablations, the baselines, a user's, the oracle.
_KIND_ORDER = ("paper", "ablation", "baseline", "user", "oracle")
#: Every law compared: the shipped laws of the registry, by kind (the oracle last).
LAWS = tuple(sorted(SHIPPED_LAWS, key=lambda law: _KIND_ORDER.index(guidance_law(law).kind)))
#: Fed the true sideslip: an upper bound, not a realisable law.
ORACLE = next(law for law in LAWS if guidance_law(law).kind == "oracle")
#: The laws with a constant look-ahead and so the capture option: law -> its record's ``Capture`` keys.
LINEAR_LAWS = {law: guidance_law(law).capture for law in LAWS if guidance_law(law).capture is not None}
REGIMES = ("paper", "feasible", "feasible-filtered")
#: Loop options of the filtered regime: the tables' heading + cross-track case (the filters' own defaults).
FILTERS = dict(FILTER_CASES["heading+track"])
#: Wave seeds of the tuning (the same for every law and regime).
TRAIN_SEEDS = (1001, 1002)
#: Held-out wave seeds, never used in tuning.
HELDOUT_SEEDS = tuple(range(2001, 2017))
#: The quick report's held-out seeds.
QUICK_SEEDS = (2001, 2002, 2003)
#: The supply vessel's length (m): the unit of the dimensionless look-ahead.
SHIP_LENGTH_M = float(SUPPLY_VESSEL["L"])

#: Tracking runs: start offset (m) and warm-up before the scored window (s).
TRACK_Y0_M = 0.5
TRACK_WARMUP_S = 300.0
#: Capture runs: start offsets (m), length (s), the settling band's floor (m), the corridor (m).
CAPTURE_OFFSETS_M = (5.0, 30.0, 100.0)
CAPTURE_T_S = 600.0
CAPTURE_BAND_MIN_M = 1.0
CORRIDOR_M = 300.0
#: A sample is on a straight when the path's |kappa_p| is below this (1/m; a 10 km radius).
STRAIGHT_KAPPA = 1.0e-4
#: The capture option's look-ahead far from the path (m): the paper's 5 L.
CAPTURE_FAR_M = 381.0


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


#: 2.25 m/s and 300 m turns (Algorithm 1 cannot keep 350 m between poses 1 and 2): inside the thrusters
#: with the 2-sigma sea margin (docs/fair_comparison.md); 1.5 km of straight before the first turn,
#: on which the capture runs sail.
FEASIBLE = FeasibleChoice()

#: The cost of every law (analysis.tuning.CostSpec), on the tracking window.
FAIR_COST = tuning.CostSpec(w=1.0, tau_r_scale=SUPPLY_TAU_R_MAX, w_rate=1.0, w_sat=10.0, t_start=TRACK_WARMUP_S)

#: The shipped laws' dimensionless box (``amsv_blocks.guidance.LOOKAHEAD``, ``DAMPING``) and the value a
#: flat (unidentified) parameter is held at.
BOX = (LOOKAHEAD.low, LOOKAHEAD.high)
NOMINAL = {g.name: g.nominal for g in (LOOKAHEAD, DAMPING)}


def gain_space(law) -> tuning.GainSpace:
    """A law's dimensionless gain space: its record's gains, boxes and nominal values.

    Parameters
    ----------
    law : str or GuidanceLaw
        A registered law's name or a record.

    Returns
    -------
    analysis.tuning.GainSpace

    Raises
    ------
    ValueError
        An unknown law, or one with no tunable gains.
    """
    rec = guidance_law(law)
    if not rec.gains:
        raise ValueError(f"law {rec.name!r} has no tunable gains (its record's gains are empty)")
    return tuning.GainSpace(tuple(g.name for g in rec.gains), tuple(float(g.low) for g in rec.gains),
                            tuple(float(g.high) for g in rec.gains), tuple(float(g.nominal) for g in rec.gains))


#: Every compared law's gain space.
GAIN_SPACES = {law: gain_space(law) for law in LAWS}

#: The stored tuned gains.
GAINS_FILE = pathlib.Path(__file__).resolve().parents[2] / "amsv_blocks" / "data" / "fair_gains.json"
if not GAINS_FILE.parent.is_dir():  # installed layout: analysis/ sits beside amsv_blocks/ only in the source tree
    import amsv_blocks as _pkg

    GAINS_FILE = pathlib.Path(_pkg.__file__).resolve().parent / "data" / "fair_gains.json"


# ----------------------------------------------------------------------------------------------
# the regimes and their runs
# ----------------------------------------------------------------------------------------------


def _check_regime(regime: str) -> None:
    if regime not in REGIMES:
        raise ValueError(f"regime must be one of {REGIMES}, got {regime!r}")


@functools.lru_cache(maxsize=4)
def regime_path(regime: str):
    """The path of a regime (cached; the two feasible regimes share one object).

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
    from amsv_blocks.planning import PAPER_POSES
    from amsv_blocks.systems.scenario import PAPER_SCENARIO

    _check_regime(regime)
    if regime == "paper":
        return PAPER_SCENARIO.path()
    if regime == "feasible-filtered":
        return regime_path("feasible")
    return plan_path(with_lead_in(np.asarray(PAPER_POSES), FEASIBLE.lead_in_m), kappa_max=FEASIBLE.kappa_max)


@functools.lru_cache(maxsize=4)
def regime_scenario(regime: str):
    """The ``Scenario`` of a regime (speed, limits, sea, step, loop options).

    Parameters
    ----------
    regime : {"paper", "feasible", "feasible-filtered"}
        The regime.

    Returns
    -------
    Scenario
        ``steady_start_s`` is the lead-in's end (feasible) or 600 s (paper);
        ``heading`` the paper's loop (49)-(50) in the paper regime, the one
        designed for the thrusters (``build_loop(heading="actuator")``) in
        the feasible ones.
    """
    from amsv_blocks.planning import with_lead_in
    from amsv_blocks.planning import PAPER_POSES
    from amsv_blocks.systems.scenario import PAPER_SCENARIO

    _check_regime(regime)
    if regime == "paper":  # the reproduction: the paper's heading loop (49)-(50)
        return dataclasses.replace(PAPER_SCENARIO, heading="paper")
    poses = tuple(tuple(float(c) for c in p) for p in with_lead_in(np.asarray(PAPER_POSES), FEASIBLE.lead_in_m))
    sc = dataclasses.replace(PAPER_SCENARIO, poses=poses, u_cruise=FEASIBLE.u_cruise, actuator_limits=True,
                             heading="actuator", kappa_max=FEASIBLE.kappa_max,
                             steady_start_s=FEASIBLE.lead_in_m / FEASIBLE.u_cruise)
    if regime == "feasible-filtered":
        sc = dataclasses.replace(sc, **FILTERS)
    return sc


def has_limits(regime: str) -> bool:
    """Whether the regime's loops have the thrusters' limits (and so capture runs).

    Parameters
    ----------
    regime : str
        The regime.

    Returns
    -------
    bool
    """
    return bool(regime_scenario(regime).actuator_limits)


def run_scenario_of(regime: str, kind: str = "tracking", offset_m: float | None = None,
                    heading: str | None = None):
    """The scenario of one kind of run: its start, length and scored window.

    Parameters
    ----------
    regime : str
        The regime.
    kind : {"tracking", "capture"}
        The run.
    offset_m : float, optional
        Capture: the start offset (m, left positive); required.
    heading : {"paper", "actuator"}, optional
        Another heading loop than the regime's (the before/after study).

    Returns
    -------
    Scenario
        With ``s0_m``, ``y_e0_m``, ``t_final_s`` and ``steady_start_s`` (the
        scored window's start) set.

    Raises
    ------
    ValueError
        An unknown kind, a capture run without an offset or in a regime
        without limits.
    """
    sc = regime_scenario(regime)
    if heading is not None:
        sc = dataclasses.replace(sc, heading=heading)
    path = regime_path(regime)
    nd = sc.noise_dt_s
    if kind == "tracking":
        lead = FEASIBLE.lead_in_m if sc.actuator_limits else 0.0
        s0 = max(0.0, lead - TRACK_WARMUP_S * sc.u_cruise)
        t_final = math.floor((path.length - s0 - sc.end_margin_m) / sc.u_cruise / nd) * nd
        return dataclasses.replace(sc, s0_m=s0, y_e0_m=TRACK_Y0_M, t_final_s=round(t_final, 9),
                                   steady_start_s=TRACK_WARMUP_S)
    if kind == "capture":
        if offset_m is None or not math.isfinite(float(offset_m)):
            raise ValueError(f"a capture run needs a finite start offset, got {offset_m!r}")
        if not sc.actuator_limits:
            raise ValueError(f"capture runs are under the limits; regime {regime!r} has none")
        return dataclasses.replace(sc, s0_m=0.0, y_e0_m=float(offset_m), t_final_s=CAPTURE_T_S,
                                   ye_guard_m=CORRIDOR_M)
    raise ValueError(f"kind must be 'tracking' or 'capture', got {kind!r}")


def law_available(law) -> str:
    """Why a law cannot be tuned and scored in this build ("" when it can).

    Parameters
    ----------
    law : str or GuidanceLaw
        A law's name (``LAWS``, or a user's registered one) or a record.

    Returns
    -------
    str
        Empty, or the reason: not registered, a bad record, no tunable gains.
    """
    try:
        rec = guidance_law(law)
    except ValueError as exc:
        return f"no guidance law {law!r} ({exc}; laws: {', '.join(guidance_laws())})"
    if not rec.gains:
        return f"law {rec.name!r} has no tunable gains"
    return ""


def actuator_model() -> str:
    """How the limits enter (recorded in the gains file: another model makes its gains stale).

    Returns
    -------
    str
    """
    return "build_loop(actuator_limits=True): saturation 9.0e5 N / 7.8e6 N m and 1 s thruster lag"


def heading_of(regime: str) -> str:
    """The heading loop of a regime's runs (recorded per tuned law: another one makes its gains stale).

    Parameters
    ----------
    regime : str
        The regime.

    Returns
    -------
    str
        ``"paper"`` or ``"actuator"``.
    """
    return regime_scenario(regime).heading_option()


# ----------------------------------------------------------------------------------------------
# gains
# ----------------------------------------------------------------------------------------------


def block_gains(law, regime: str, z: Mapping[str, float]) -> dict:
    """The blocks' parameters of a point of the law's dimensionless gain space.

    The law's record's ``block_gains(z, U, SHIP_LENGTH_M)`` at the regime's
    cruise speed ``U``.

    Parameters
    ----------
    law : str or GuidanceLaw
        A law of ``LAWS``, a user's registered one, or a record.
    regime : str
        The regime (its cruise speed ``U`` enters ``zeta``).
    z : Mapping
        ``delta`` and (but the oracle) ``zeta``.

    Returns
    -------
    dict
        Block-parameter overrides, e.g. ``{"Delta_alos": ..., "gamma_alos": ...}``.

    Raises
    ------
    ValueError
        A missing or non-positive parameter, or an unknown law.
    """
    try:
        rec = guidance_law(law)
    except ValueError:
        raise ValueError(f"law must be one of {guidance_laws()} or a GuidanceLaw record, got {law!r}") from None
    names = gain_space(rec).names
    for n in names:
        if n not in z or not (math.isfinite(float(z[n])) and float(z[n]) > 0.0):
            raise ValueError(f"block_gains: {rec.name!r} needs a positive {n!r}, got {z.get(n)!r}")
    u = float(regime_scenario(regime).u_cruise)
    return dict(rec.block_gains({n: float(z[n]) for n in names}, u, SHIP_LENGTH_M))


def capture_params(law: str, gains: Mapping[str, float]) -> dict:
    """The capture option of a linear law at its tuned gains (the same rule for every law).

    ``Delta(y_e) = (Delta - Delta_far) exp(-k y_e^2) + Delta_far`` with the
    tuned ``Delta`` on the path, ``Delta_far = max(381 m, Delta)`` (the
    paper's look-ahead, whose approach angle is 4.5 deg at 30 m and 15 deg at
    100 m) and ``k = 1 / Delta^2`` (the change over one look-ahead); the
    keys are the law's record's ``capture``.

    Parameters
    ----------
    law : str or GuidanceLaw
        A law with the option (``LINEAR_LAWS``, or a user's whose record has a ``capture``).
    gains : Mapping
        Its block gains (the look-ahead key).

    Returns
    -------
    dict
        The far look-ahead and width keys, e.g. ``Delta_far_lin``, ``k_lin``.

    Raises
    ------
    ValueError
        A law without the option.
    """
    rec = guidance_law(law)
    if rec.capture is None:
        raise ValueError(f"the capture option is for the linear laws {tuple(LINEAR_LAWS)} and the laws whose "
                         f"record has a capture, got {rec.name!r}")
    delta = float(gains[rec.capture.lookahead])
    return {rec.capture.far: max(CAPTURE_FAR_M, delta), rec.capture.width: 1.0 / delta**2}


def variants(laws=LAWS) -> list[str]:
    """Every scored variant: each law, and ``<law>+capture`` for each linear law.

    Parameters
    ----------
    laws : sequence of str
        Laws.

    Returns
    -------
    list of str
    """
    return [v for law in laws for v in ((law, f"{law}+capture") if guidance_law(law).capture else (law,))]


def variant_params(variant: str, gains: Mapping[str, float]) -> tuple[str, dict]:
    """The loop and block parameters of a variant.

    Parameters
    ----------
    variant : str
        A law or ``<law>+capture``.
    gains : Mapping
        The law's tuned block gains.

    Returns
    -------
    (str, dict)
        The law and its parameters.
    """
    law, _, opt = variant.partition("+")
    params = {k: float(v) for k, v in gains.items()}
    if opt == "capture":
        params.update(capture_params(law, params))
    elif opt:
        raise ValueError(f"unknown variant option {opt!r} in {variant!r}")
    return law, params


def write_gains(data: Mapping, path=GAINS_FILE) -> pathlib.Path:
    """Write the tuned gains as JSON (sorted keys, NaN as null: byte-identical for equal data).

    Parameters
    ----------
    data : Mapping
        From ``fair_campaign.tune_regimes``.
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
