"""How a loop uses its yaw thrusters: time at the limit on straights and in turns, and the wave-band share.

The measure of the heading loop's fitness for the thrusters
(``docs/actuators.md``): of the *applied* yaw moment ``tau_r`` of a run,

* the share of time at the limit, ``|tau_r| >= (1 - rtol) tau_r_max``
  (``amsv_blocks.metrics.time_at_limit_fraction``, 1 % tolerance), over
  the whole run, on the straight parts of the path (``|kappa_p| <=``
  ``STRAIGHT_KAPPA``: the lead-in and the legs between the turns) and in
  the turns;
* the share of its variance in the 0.05-0.3 Hz wave band
  (``amsv_blocks.metrics.power_fraction``): a loop that cancels the
  sea's first-order yaw moment puts most of its effort there;
* its RMS and reversals per minute.

``thruster_use`` measures one run; ``compare_heading_loops`` runs the
given scenario (e.g. the fair comparison's ``feasible`` regime: limits and
1 s lag, paper sea) for each law, heading loop (``"paper"``, ``"actuator"``), gain set and sea.
Functions only; the figure and the table are written by
``analysis.studies.heading_limits``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from amsv_blocks import metrics

__all__ = ["STRAIGHT_KAPPA", "WAVE_BAND_HZ", "LIMIT_RTOL", "thruster_use", "heading_run", "compare_heading_loops"]

#: Curvature below which a path point counts as straight (1/m): a radius above 100 km.
STRAIGHT_KAPPA = 1e-5
#: The wave band of the share (Hz), as in the wear metrics.
WAVE_BAND_HZ = (0.05, 0.3)
#: "At the limit": ``|tau_r| >= (1 - LIMIT_RTOL) tau_r_max``, on the applied value.
LIMIT_RTOL = 0.01


def thruster_use(t, tau_r, kappa_p, tau_r_max: float, t_start: float | None = None) -> dict:
    """Yaw-thruster use of one run: time at the limit (all, straight, turn), wave-band share, RMS, reversals.

    Parameters
    ----------
    t : array_like
        Uniform time grid (s).
    tau_r : array_like
        Applied yaw moment (N m).
    kappa_p : array_like
        Path curvature at the path point (1/m): ``|kappa_p| <= STRAIGHT_KAPPA`` is straight.
    tau_r_max : float
        The thrusters' yaw limit (N m).
    t_start : float, optional
        Start of the window (s); default the whole run.

    Returns
    -------
    dict
        ``at_limit``, ``at_limit_straight``, ``at_limit_turn`` (shares; NaN
        when the window has no straight / turn sample), ``straight_frac``
        (share of the window on straights), ``band_frac`` (variance share in
        ``WAVE_BAND_HZ``), ``rms_Nm``, ``sign_changes_per_min``.

    Raises
    ------
    ValueError
        Signals of different lengths, a bad window or limit (named).
    """
    t = np.asarray(t, dtype=float)
    tau = np.asarray(tau_r, dtype=float)
    kappa = np.asarray(kappa_p, dtype=float)
    if not (t.shape == tau.shape == kappa.shape):
        raise ValueError(f"thruster_use: t, tau_r, kappa_p must have one shape, got {t.shape}, {tau.shape}, {kappa.shape}")
    w = np.ones(t.shape, dtype=bool) if t_start is None else t >= float(t_start)
    at = np.abs(tau) >= (1.0 - LIMIT_RTOL) * float(tau_r_max)
    straight = np.abs(kappa) <= STRAIGHT_KAPPA

    def share(mask):
        return float(np.mean(at[mask])) if np.any(mask) else math.nan

    return {
        "at_limit": metrics.time_at_limit_fraction(t, tau, tau_r_max, rtol=LIMIT_RTOL, t_start=t_start),
        "at_limit_straight": share(w & straight),
        "at_limit_turn": share(w & ~straight),
        "straight_frac": float(np.mean(straight[w])),
        "band_frac": metrics.power_fraction(t, tau, *WAVE_BAND_HZ, t_start=t_start),
        "rms_Nm": float(np.sqrt(np.mean(tau[w] ** 2))),
        "sign_changes_per_min": metrics.sign_changes_per_minute(t, tau, t_start=t_start),
    }


def heading_run(law: str, heading: str, seed: int, gains: Mapping | None, scenario, *, path=None,
                t_final: float | None = None):
    """One run of a law with a heading loop (``systems.run.run``), or the divergence.

    Parameters
    ----------
    law : str
        A guidance law of ``systems.loops.GUIDANCE_LAWS``.
    heading : {"paper", "actuator"}
        The heading loop.
    seed : int
        Wave seed.
    gains : Mapping or None
        Block-parameter overrides (e.g. the fair comparison's tuned gains);
        None: the scenario's defaults.
    scenario : Scenario
        The case (e.g. the fair comparison's ``feasible`` regime); its
        ``heading`` is replaced.
    path : ReferencePath, optional
        The path to follow; default ``scenario.path()``.
    t_final : float, optional
        Simulated time (s); default the scenario's.

    Returns
    -------
    RunResult or SimulationDiverged
        The run, or the exception of a run that diverged.
    """
    import dataclasses

    from amsv_blocks.simulate import SimulationDiverged
    from amsv_blocks.systems.run import run
    from amsv_blocks.systems.spec import RunSpec

    sc = dataclasses.replace(scenario, heading=heading)
    try:
        return run(RunSpec(law, sc, seed=int(seed), t_final=t_final, path=path,
                           overrides={k: float(v) for k, v in (gains or {}).items()}))
    except SimulationDiverged as exc:
        return exc


def compare_heading_loops(laws: Sequence[str], seeds: Sequence[int], gain_sets: Mapping[str, Mapping], scenario,
                          headings: Sequence[str] = ("paper", "actuator"), *, path=None,
                          tau_r_max: float | None = None, t_final: float | None = None, keep=None) -> list[dict]:
    """Thruster use of every law, heading loop, gain set and sea: rows of a table.

    Parameters
    ----------
    laws : sequence of str
        Guidance laws.
    seeds : sequence of int
        Wave seeds.
    gain_sets : Mapping
        ``name -> {law -> gains}`` (e.g. ``{"tuned": ..., "default": {}}``; a
        law missing from a set runs at the scenario's defaults).
    scenario : Scenario
        The case, as ``heading_run``.
    headings : sequence of str
        Heading loops compared.
    path : ReferencePath, optional
        As ``heading_run``.
    tau_r_max : float, optional
        Yaw limit of the share (default the supply vessel's 7.8e6 N m).
    t_final : float, optional
        Simulated time (s).
    keep : callable, optional
        ``keep(row, res)`` is called with each row and its run (e.g. to keep
        the signals of one sea for a figure).

    Returns
    -------
    list of dict
        One row per run: ``law``, ``heading``, ``gains``, ``seed``,
        ``diverged`` (and its ``reason``), the keys of ``thruster_use``,
        ``ye_rms_steady_m`` (after the scenario's ``steady_start_s``).
    """
    from amsv_blocks.actuator import SUPPLY_TAU_R_MAX

    limit = SUPPLY_TAU_R_MAX if tau_r_max is None else float(tau_r_max)
    rows = []
    for set_name, gains in gain_sets.items():
        for law in laws:
            for heading in headings:
                for seed in seeds:
                    res = heading_run(law, heading, seed, gains.get(law), scenario, path=path, t_final=t_final)
                    row = {"law": law, "heading": heading, "gains": set_name, "seed": int(seed)}
                    if isinstance(res, Exception):
                        row.update(diverged=True, reason=" ".join(str(res).split())[:200])
                        rows.append(row)
                        continue
                    row.update(diverged=False, reason="", **thruster_use(res.t, res["tau_r"], res["kappa_p"], limit))
                    steady = res.t >= min(res.scenario.steady_start_s, 0.5 * res.t[-1])
                    row["ye_rms_steady_m"] = float(np.sqrt(np.mean(res["y_e"][steady] ** 2)))
                    if keep is not None:
                        keep(row, res)
                    rows.append(row)
    return rows
