"""The fair comparison's campaigns: the tuning (the gains file) and the held-out runs (the table).

Tuning (``tune_regimes``, ``--tune``): every law, in each regime asked,
by ``analysis.tuning.tune_global`` over its dimensionless gain space
(``fair_protocol.GAIN_SPACES``): a 25-point log grid over the box, then
Nelder-Mead from the best grid point, ``DEFAULT_BUDGET`` evaluations in
all, each one whole tracking run per training seed (``TRAIN_T_S``: the
warm-up and every turn, as the held-out runs are scored), batched (``fair_scoring.run_batch``: the
grid's 50 runs share one compiled kernel). The file records per regime the
protocol its gains were tuned under: a regime tuned under an earlier
protocol is carried, marked, until it is tuned again.

One law in one call (``score_law``): a user's law (a ``GuidanceLaw``
record or a registered name), tuned by the same procedure and scored on the
same held-out seas, beside the shipped laws at their stored gains.

Held-out runs (``run_heldout``): every tuned law, each regime, the
held-out seeds: one tracking run each and, under the limits, one capture
run per start offset; the linear laws' capture variants
(``fair_protocol.variants``) the capture runs only (the option acts off the
path: within a metre of it the look-ahead changes by under 3 % for any
look-ahead above 24 m); batched
per variant. The table has one row per run: ``regime``, ``variant``,
``law``, ``kind`` (``tracking`` / ``capture``), ``seed``, ``offset_m``,
``gains`` (JSON) and the scores.
"""

from __future__ import annotations

import functools
import json
import time
from collections.abc import Mapping, Sequence

from amsv_blocks.analysis import tuning

from . import fair_protocol as fp
from . import fair_scoring as fs

__all__ = ["PROTOCOL_VERSION", "DEFAULT_BUDGET", "GRID_SIZE", "TRAIN_T_S", "protocol", "train_terms",
           "tune_regimes", "merge_gains", "heldout_cases", "run_heldout", "score_law", "SCORE_METRICS"]

#: Version of the protocol below (1: Nelder-Mead from a fixed start on the whole run, absolute boxes;
#: 2: this one on 1800 s training runs, whose laws then lost the path on later turns of held-out seas).
PROTOCOL_VERSION = 3
#: Evaluations per law and regime, the grid's included.
DEFAULT_BUDGET = 36
#: Points of the global stage's log grid (5 x 5 for two gains, 25 along one).
GRID_SIZE = 25
#: Training runs' length (s; None: the whole tracking run, every turn of the path).
TRAIN_T_S = None


def protocol(train_seeds=fp.TRAIN_SEEDS, heldout_seeds=fp.HELDOUT_SEEDS, budget: int = DEFAULT_BUDGET,
             grid_size: int = GRID_SIZE, train_t_s: float | None = TRAIN_T_S) -> dict:
    """The protocol as the gains file and the report state it.

    Parameters
    ----------
    train_seeds, heldout_seeds : sequence of int
        Seeds (disjoint).
    budget, grid_size : int
        Evaluations per law, the grid's points among them.
    train_t_s : float or None
        Training runs' length (s; None: the whole tracking run).

    Returns
    -------
    dict

    Raises
    ------
    ValueError
        Overlapping seeds.
    """
    from amsv_blocks.systems.scenario import PAPER_SCENARIO

    if not tuning.seeds_disjoint(train_seeds, heldout_seeds):
        raise ValueError(f"held-out seeds {list(heldout_seeds)} overlap the training seeds {list(train_seeds)}")
    c = fp.FAIR_COST
    return {
        "version": PROTOCOL_VERSION,
        "train_seeds": [int(s) for s in train_seeds],
        "heldout_seeds": [int(s) for s in heldout_seeds],
        "optimizer": (f"log grid of {grid_size} points over each law's dimensionless box, then Nelder-Mead in "
                      f"log-gains from the best grid point; {int(budget)} evaluations per law in all, "
                      f"x {len(train_seeds)} training seeds; flat directions held at their nominal value"),
        "evaluations_per_law": int(budget),
        "grid_size": int(grid_size),
        "train_t_s": train_t_s,
        "step_s": float(PAPER_SCENARIO.dt_s),
        "filters": dict(fp.FILTERS),
        "tracking": {"start_offset_m": fp.TRACK_Y0_M, "warmup_s": fp.TRACK_WARMUP_S},
        "capture": {"offsets_m": list(fp.CAPTURE_OFFSETS_M), "run_s": fp.CAPTURE_T_S,
                    "band": f"max(5 % of the offset, {fp.CAPTURE_BAND_MIN_M} m)", "corridor_m": fp.CORRIDOR_M,
                    "option": (f"Delta(y_e) = (Delta - Delta_far) exp(-k y_e^2) + Delta_far, "
                               f"Delta_far = max({fp.CAPTURE_FAR_M} m, Delta), k = 1/Delta^2")},
        "cost": {
            "formula": "RMS(y_e) + w RMS(tau_r)/tau_r_scale + w_rate mean|dtau_r/dt|/tau_r_scale + w_sat f_sat "
                       "+ penalty_10 f_10 (tracking window); diverged: penalty_diverged",
            "w": c.w, "w_rate_s": c.w_rate, "w_sat": c.w_sat, "tau_r_scale_Nm": c.tau_r_scale,
            "delta_10_rad": c.delta_10, "penalty_10": c.penalty_10, "penalty_diverged": c.penalty_diverged,
            "t_start_s": c.t_start,
        },
        "gain_spaces": {law: {"names": list(s.names), "lower": list(s.lower), "upper": list(s.upper),
                              "nominal": list(s.start)} for law, s in fp.GAIN_SPACES.items()},
    }


def train_terms(law: str, regime: str, cases: Sequence, t_final: float | None = None,
                threads: int | None = None) -> list[dict]:
    """``tuning.tune_global``'s terms function: ``[(dimensionless gains, seed), ...] -> cost terms``, batched.

    Parameters
    ----------
    law, regime : str
        The law and the regime.
    cases : sequence of (dict, int)
        Dimensionless gains and a training seed.
    t_final : float, optional
        Run length (s); default the tracking run's.
    threads : int, optional
        Batch threads.

    Returns
    -------
    list of dict
        ``analysis.tuning.cost_terms`` per case (a divergence: ``diverged_terms``).
    """
    runs = [(int(seed), fp.block_gains(law, regime, z), None) for z, seed in cases]
    out = []
    for sig in fs.run_batch(law, regime, "tracking", runs, t_final=t_final, threads=threads):
        row = fs.tracking_row(sig)
        if row["lost"]:
            out.append(tuning.diverged_terms(fp.FAIR_COST))
        else:
            out.append({k: row[f"cost_{k}"] for k in ("ye_rms_m", "effort", "rate_r", "f_sat", "f_10")}
                       | {"diverged": False, "cost": row["cost"]})
    return out


def tune_regimes(budget: int = DEFAULT_BUDGET, train_seeds: Sequence[int] = fp.TRAIN_SEEDS, *,
                 regimes: Sequence[str] = fp.REGIMES, laws: Sequence[str] = fp.LAWS,
                 t_final: float | None = TRAIN_T_S, grid_size: int = GRID_SIZE, threads: int | None = None,
                 log=None) -> dict:
    """Tune every available law in every regime asked by the one protocol.

    Parameters
    ----------
    budget : int
        Evaluations per law and regime, the grid's included.
    train_seeds : sequence of int
        Training seeds.
    regimes, laws : sequence of str
        What to tune (laws by name: ``fair_protocol.LAWS`` or a user's registered ones).
    t_final : float, optional
        Training runs' length (s; tests use a few seconds).
    grid_size : int
        Grid points.
    threads : int, optional
        Batch threads.
    log : callable, optional
        ``log(str)`` progress lines.

    Returns
    -------
    dict
        The gains file's content (``fair_protocol.write_gains``).
    """
    out = {"protocol": protocol(train_seeds, fp.HELDOUT_SEEDS, budget, grid_size, t_final),
           "actuator_model": fp.actuator_model(), "regimes": {}}
    for regime in regimes:
        laws_out = {}
        for law in laws:
            reason = fp.law_available(law)
            if reason:
                laws_out[law] = {"available": False, "reason": reason}
                continue
            t0 = time.perf_counter()
            space = fp.gain_space(law)
            res = tuning.tune_global(None, space, train_seeds, fp.FAIR_COST, budget, grid_size=grid_size,
                                     nominal=dict(zip(space.names, space.start)),
                                     terms_fn=functools.partial(train_terms, law, regime, t_final=t_final,
                                                                threads=threads))
            laws_out[law] = {
                "available": True,
                "protocol_version": PROTOCOL_VERSION,
                "heading": fp.heading_of(regime),
                "dimensionless": res.gains,
                "gains": fp.block_gains(law, regime, res.gains),
                "train_cost": res.cost,
                "n_evaluations": res.n_evaluations,
                "n_grid": res.n_grid,
                "flat": list(res.flat),
                "fixed": res.fixed,
                "gains_at_bound": list(res.at_bound),
                "train_terms": [dict(t) for t in res.terms],
                "history": [{"dimensionless": g, "gains": fp.block_gains(law, regime, g), **terms}
                            for (g, _c), terms in zip(res.history, res.history_terms)],
            }
            if log is not None:
                e = laws_out[law]
                log(f"{regime} {law}: {e['dimensionless']} -> {e['gains']}, cost {e['train_cost']:.4g}, "
                    f"flat {e['flat']}, at bound {e['gains_at_bound']}, {time.perf_counter() - t0:.0f} s")
        out["regimes"][regime] = laws_out
    return out


def merge_gains(old: Mapping, new: Mapping) -> dict:
    """The new tuning's regimes and laws over an older gains file's; the rest carried, marked.

    An older file's entries keep their gains; those tuned under another
    protocol version get ``protocol_version`` 1 (when unmarked) and
    ``carried: true``, and the file keeps that protocol as
    ``carried_protocol``.

    Parameters
    ----------
    old, new : Mapping
        Gains files' contents.

    Returns
    -------
    dict
    """
    out = json.loads(json.dumps(new))
    carried_protocol = old.get("carried_protocol")
    for regime, laws in old.get("regimes", {}).items():
        for law, entry in laws.items():
            if law in out["regimes"].get(regime, {}):
                continue
            e = dict(entry)
            if e.get("available"):
                e.setdefault("protocol_version", old.get("protocol", {}).get("version", 1))
                e.setdefault("heading", "paper")  # tuned before the loops had another
                if e["protocol_version"] != PROTOCOL_VERSION:
                    e["carried"] = True
                    carried_protocol = carried_protocol or old.get("protocol")
            out["regimes"].setdefault(regime, {})[law] = e
    still = any(e.get("carried") for laws in out["regimes"].values() for e in laws.values())
    if carried_protocol is not None and still:  # kept while an entry still carries it
        out["carried_protocol"] = carried_protocol
    return out


def heldout_cases(gains: Mapping, seeds: Sequence[int] = fp.HELDOUT_SEEDS, regimes: Sequence[str] = fp.REGIMES,
                  capture_variants: bool = True, laws: Sequence[str] = fp.LAWS) -> list[dict]:
    """The held-out runs: per regime, tuned variant and seed, the tracking run and the capture runs.

    Parameters
    ----------
    gains : Mapping
        The gains file's content.
    seeds : sequence of int
        Held-out seeds.
    regimes : sequence of str
        Regimes.
    capture_variants : bool
        Also the ``<law>+capture`` variants (in the regimes with limits).
    laws : sequence of str
        The laws, in the table's order (those tuned in ``gains``).

    Returns
    -------
    list of dict
        ``regime, variant, law, kind, seed, offset_m, params, gains``.
    """
    out = []
    for regime in regimes:
        limits = fp.has_limits(regime)
        entries = gains["regimes"].get(regime, {})
        tuned = [law for law in laws if entries.get(law, {}).get("available")]
        names = fp.variants(tuned) if (capture_variants and limits) else tuned
        for variant in names:
            law, params = fp.variant_params(variant, entries[variant.partition("+")[0]]["gains"])
            # the capture option acts off the path: its variants run the capture runs only
            runs = ([] if variant != law else [("tracking", None)]) + (
                [("capture", off) for off in fp.CAPTURE_OFFSETS_M] if limits else [])
            for kind, off in runs:
                for seed in seeds:
                    out.append({"regime": regime, "variant": variant, "law": law, "kind": kind, "seed": int(seed),
                                "offset_m": off, "params": params,
                                "gains": json.dumps(entries[law]["gains"], sort_keys=True)})
    return out


def run_heldout(cases: Sequence[Mapping], *, t_final: float | None = None, threads: int | None = None,
                heading: str | None = None, log=None):
    """Run the held-out cases, batched per regime, variant and kind; the tidy table.

    Parameters
    ----------
    cases : sequence of dict
        From ``heldout_cases``.
    t_final : float, optional
        Shorter runs (s; tests, the quick report): tracking runs this long,
        capture runs at most this long.
    threads : int, optional
        Batch threads.
    heading : {"paper", "actuator"}, optional
        Another heading loop than the regimes' (the before/after study).
    log : callable, optional
        ``log(str)`` per batch.

    Returns
    -------
    pandas.DataFrame
        One row per case, in the order of ``cases``.
    """
    import pandas as pd

    groups: dict = {}
    for i, c in enumerate(cases):
        groups.setdefault((c["regime"], c["variant"], c["kind"]), []).append(i)
    rows: list = [None] * len(cases)
    for (regime, variant, kind), idx in groups.items():
        t0 = time.perf_counter()
        law = cases[idx[0]]["law"]
        tf = t_final if (t_final is None or kind == "tracking") else min(float(t_final), fp.CAPTURE_T_S)
        sigs = fs.run_batch(law, regime, kind, [(cases[i]["seed"], cases[i]["params"], cases[i]["offset_m"])
                                                for i in idx], t_final=tf, threads=threads, heading=heading)
        wall = (time.perf_counter() - t0) / len(idx)
        for i, sig in zip(idx, sigs):
            c = cases[i]
            row = fs.tracking_row(sig) if kind == "tracking" else fs.capture_row(sig, c["offset_m"])
            rows[i] = {k: c[k] for k in ("regime", "variant", "law", "kind", "seed", "gains")} | {
                "offset_m": float("nan") if c["offset_m"] is None else float(c["offset_m"]), **row,
                "wall_time_s": wall}
        if log is not None:
            log(f"{regime} {variant} {kind}: {len(idx)} runs, {wall * len(idx):.0f} s")
    return pd.DataFrame(rows)


#: The held-out metrics ``score_law`` summarises: tracking, then capture.
SCORE_METRICS = {"tracking": ("ye_rms_m", "ye_max_m", "cost", "tau_r_at_limit_frac"),
                 "capture": ("settling_time_s", "overshoot_pct")}


def _score_summary(df) -> dict:
    """Per variant: tracking means over the seeds, capture means per offset, lost runs."""
    import numpy as np

    out: dict = {}
    for variant, rows in df.groupby("variant", sort=False):
        entry = {"law": str(rows["law"].iloc[0])}
        for kind, metrics_ in SCORE_METRICS.items():
            sub = rows[rows["kind"] == kind]
            if not len(sub):
                continue
            lost = sub["lost"].astype(bool)
            ok = sub[~lost]
            if kind == "tracking":
                entry[kind] = {"n": int(len(sub)), "lost": int(lost.sum())} | {
                    m: float(np.mean(ok[m])) if len(ok) else float("nan") for m in metrics_}
            else:
                entry[kind] = {}
                for off, at in sub.groupby("offset_m", sort=True):
                    good = at[~at["lost"].astype(bool)]
                    entry[kind][float(off)] = {"n": int(len(at)), "lost": int(at["lost"].astype(bool).sum())} | {
                        m: float(np.nanmean(good[m])) if len(good) and np.isfinite(good[m]).any() else float("nan")
                        for m in metrics_}
        out[str(variant)] = entry
    return out


def _score_markdown(summary: Mapping, regime: str, n_seeds: int) -> str:
    lines = [f"Held-out tracking, regime {regime!r}, {n_seeds} seed(s) (means over the runs not lost):", "",
             "| variant | RMS y_e (m) | max y_e (m) | cost | time at limit | lost |", "|---|---|---|---|---|---|"]
    for variant, e in summary.items():
        t = e.get("tracking")
        if t:
            lines.append(f"| {variant} | {t['ye_rms_m']:.3g} | {t['ye_max_m']:.3g} | {t['cost']:.4g} | "
                         f"{100 * t['tau_r_at_limit_frac']:.2g} % | {t['lost']}/{t['n']} |")
    return "\n".join(lines) + "\n"


def score_law(law, regime: str = "feasible", *, against: Sequence[str] = (), budget: int = DEFAULT_BUDGET,
              grid_size: int = GRID_SIZE, train_seeds: Sequence[int] = fp.TRAIN_SEEDS,
              heldout_seeds: Sequence[int] = fp.HELDOUT_SEEDS, capture: bool = True, t_final: float | None = None,
              gains_path=fp.GAINS_FILE, threads: int | None = None, log=None) -> dict:
    """Tune one law by the fair protocol and score it on the held-out seas, in one call.

    The same procedure as the shipped laws' (``tune_regimes``: the law's
    record's dimensionless gain space, the log grid, then Nelder-Mead, on
    the training seeds), then the held-out runs (``heldout_cases``,
    ``run_heldout``: tracking, and under the limits the capture runs from
    every offset, with the ``<law>+capture`` variant when the record has a
    capture option). The laws of ``against`` are scored on the same seas and
    run length at their stored tuned gains (``fair_protocol.GAINS_FILE``),
    not re-tuned. A record not yet registered is registered (the runs look
    the law up by name).

    Parameters
    ----------
    law : str or GuidanceLaw
        The law: a ``GuidanceLaw`` record or a registered name.
    regime : str
        A regime of ``fair_protocol.REGIMES``.
    against : sequence of str
        Shipped laws to score beside it at their stored gains (e.g. ``fair_protocol.LAWS``).
    budget, grid_size : int
        Evaluations of the tuning, the grid's points among them (the protocol's by default).
    train_seeds, heldout_seeds : sequence of int
        The seas (the protocol's by default; disjoint).
    capture : bool
        Also the capture runs (the regimes with limits only).
    t_final : float, optional
        Shorter runs (s; a quick look, tests): training and tracking runs
        this long, capture runs at most this long. Default the protocol's.
    gains_path : str or Path
        The stored gains of ``against``.
    threads : int, optional
        Batch threads.
    log : callable, optional
        ``log(str)`` progress lines.

    Returns
    -------
    dict
        ``law`` (its name), ``regime``, ``tuned`` (the gains entry, as in
        the gains file: ``dimensionless``, ``gains``, ``train_cost``...),
        ``runs`` (the held-out table, ``run_heldout``), ``summary``
        (variant -> tracking means and lost runs, capture per offset) and
        ``table`` (the tracking summary in Markdown).

    Raises
    ------
    ValueError
        A bad record (``check_guidance``), an unknown law or regime, a law
        with no tunable gains, a law of ``against`` without stored gains
        for the regime, or overlapping seeds.
    """
    from amsv_blocks.guidance import GuidanceLaw, guidance_law, guidance_laws, register_law

    if isinstance(law, GuidanceLaw):
        if law.name not in guidance_laws() or guidance_law(law.name) is not law:
            register_law(law)
        name = law.name
    else:
        name = guidance_law(law).name
    reason = fp.law_available(name)
    if reason:
        raise ValueError(f"score_law: {reason}")
    fp.regime_scenario(regime)  # an unknown regime: the protocol's error
    if not tuning.seeds_disjoint(train_seeds, heldout_seeds):
        raise ValueError(f"held-out seeds {list(heldout_seeds)} overlap the training seeds {list(train_seeds)}")
    stored = {}
    if against:
        entries = fp.load_gains(gains_path)["regimes"].get(regime, {})
        for other in against:
            if not entries.get(other, {}).get("available"):
                raise ValueError(f"score_law: no stored gains for {other!r} in regime {regime!r} ({gains_path})")
            stored[other] = entries[other]
    tuned = tune_regimes(budget, train_seeds, regimes=(regime,), laws=(name,), t_final=t_final, grid_size=grid_size,
                         threads=threads, log=log)
    entry = tuned["regimes"][regime][name]
    gains = {"regimes": {regime: {**stored, name: entry}}}
    cases = heldout_cases(gains, heldout_seeds, (regime,), capture_variants=capture, laws=(*against, name))
    if not capture:
        cases = [c for c in cases if c["kind"] == "tracking"]
    runs = run_heldout(cases, t_final=t_final, threads=threads, log=log)
    summary = _score_summary(runs)
    return {"law": name, "regime": regime, "tuned": entry, "runs": runs, "summary": summary,
            "table": _score_markdown(summary, regime, len(heldout_seeds))}
