"""The fair comparison (issue 11): the stage's contract, the tuning's determinism,
the feasible path's curvature bound, divergence reported with its reason."""

import json
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.analysis.steady_turn import feasible
from amsv_blocks.analysis.studies import fair_comparison as fc
from amsv_blocks.planning import plan_path, with_lead_in
from amsv_blocks.systems.scenario import PAPER_POSES, PAPER_SCENARIO

TINY_T = 20.0  # s of simulated time per tiny run
TINY_BUDGET = 4  # the smallest Nelder-Mead budget for two gains
TINY_LAWS = ("ft-eso-los", "alos")


@pytest.fixture(scope="module")
def tiny_gains(tmp_path_factory):
    warnings.simplefilter("ignore", UserWarning)
    data = fc.tune_regimes(TINY_BUDGET, fc.TRAIN_SEEDS, laws=TINY_LAWS,
                           t_final=TINY_T)
    path = fc.write_gains(data, tmp_path_factory.mktemp("gains") / "fair_gains.json")
    return data, path


@pytest.fixture(scope="module")
def tiny_stage(tiny_gains, tmp_path_factory):
    _data, path = tiny_gains
    out = tmp_path_factory.mktemp("stage")
    res = fc.make_fair_comparison(out, gains_path=path, seeds=(2001, 2002, 2003), t_final=TINY_T, workers=0)
    return out, res


def test_stage_writes_the_contracted_keys(tiny_stage):
    out, res = tiny_stage
    rep = json.loads(json.dumps(res["data"], default=float))  # JSON-ready
    for key in ("train_seeds", "heldout_seeds", "optimizer", "evaluations_per_law", "cost", "step_s", "filters"):
        assert key in rep["protocol"]
    assert rep["protocol"]["step_s"] == PAPER_SCENARIO.dt_s  # every run at the scenario's step
    assert rep["protocol"]["evaluations_per_law"] == TINY_BUDGET
    assert not set(rep["protocol"]["train_seeds"]) & set(rep["protocol"]["heldout_seeds"])
    assert set(rep["regimes"]) == {"paper", "feasible", "feasible-filtered"}
    assert rep["regimes"]["feasible-filtered"]["filters"] == fc.FILTERS and rep["regimes"]["feasible"]["filters"] == {}
    assert rep["regimes"]["feasible-filtered"]["kappa_max_1pm"] == fc.FEASIBLE.kappa_max
    assert rep["regimes"]["paper"]["actuator_limits"] is False
    assert rep["regimes"]["feasible"]["actuator_limits"] is True
    assert rep["regimes"]["feasible"]["u_cruise_mps"] == fc.FEASIBLE.u_cruise
    assert rep["regimes"]["feasible"]["kappa_max_1pm"] == fc.FEASIBLE.kappa_max
    for regime in fc.REGIMES:
        laws = rep["regimes"][regime]["laws"]
        assert set(laws) == set(fc.LAWS)  # every law is listed, available or with its reason
        for law in TINY_LAWS:
            entry = laws[law]
            assert set(entry["gains"]) == set(fc.GAIN_SPACES[law].names)
            assert math.isfinite(entry["train_cost"])
            assert entry["n_heldout"] == 3 and 0 <= entry["diverged"] <= 3
            for m in ("ye_rms_m", "ye_max_m", "tau_r_rms_Nm", "settling_time_s", "overshoot_pct",
                      "tau_r_rate_mean_Nmps", "tau_r_at_limit_frac"):
                s = entry["heldout"][m]
                assert set(s) >= {"mean", "std", "ci95"}
                if s["mean"] is not None:
                    assert s["ci95"][0] <= s["mean"] <= s["ci95"][1]
        for law in set(fc.LAWS) - set(TINY_LAWS):
            assert laws[law]["available"] is False and laws[law]["reason"]
    # the table: one row per (law, regime, seed), the tidy columns
    import pandas as pd

    df = pd.read_parquet(out / "fair_comparison_runs.parquet")
    assert len(df) == len(fc.REGIMES) * len(TINY_LAWS) * 3
    for col in ("law", "regime", "seed", "gains", "cost", "cost_ye_rms_m", "ye_rms_m", "diverged", "wall_time_s"):
        assert col in df.columns
    for f in res["files"]:
        assert (out / f.split("/")[-1]).exists()


def test_stage_summary_matches_the_table(tiny_stage):
    """The report's mean and CI are those of the table's rows (scipy's t interval)."""
    from scipy import stats as sps
    import pandas as pd

    out, res = tiny_stage
    df = pd.read_parquet(out / "fair_comparison_runs.parquet")
    rows = df[(df.law == "alos") & (df.regime == "paper") & (~df.diverged)]
    x = rows["ye_rms_m"].to_numpy()
    s = res["data"]["regimes"]["paper"]["laws"]["alos"]["heldout"]["ye_rms_m"]
    lo, hi = sps.t.interval(0.95, x.size - 1, loc=x.mean(), scale=sps.sem(x))
    assert s["mean"] == pytest.approx(x.mean(), rel=1e-12)
    assert s["ci95"] == pytest.approx([lo, hi], rel=1e-9)


def test_rerun_resumes_and_gives_the_same_table(tiny_gains, tiny_stage):
    import pandas as pd

    from amsv_blocks.systems.campaign import compare_tables

    out, _res = tiny_stage
    before = pd.read_parquet(out / "fair_comparison_runs.parquet")
    _data, path = tiny_gains
    tasks = fc.heldout_tasks(fc.load_gains(path), (2001, 2002, 2003))
    again = fc.run_heldout(tasks, out / "fair_comparison_runs.parquet", workers=0, t_final=TINY_T)
    assert compare_tables(before, again, ignore=())  # nothing re-run: wall times too


def test_tuning_is_deterministic(tiny_gains, tmp_path):
    """``--tune`` at a tiny budget, twice from the same seeds: the same file, byte for byte."""
    data, path = tiny_gains
    again = fc.tune_regimes(TINY_BUDGET, fc.TRAIN_SEEDS, laws=TINY_LAWS, t_final=TINY_T)
    other = fc.write_gains(again, tmp_path / "again.json")
    assert other.read_bytes() == path.read_bytes()
    assert data["protocol"]["train_seeds"] == list(fc.TRAIN_SEEDS)


def test_command_line_tune_writes_the_same_file(tiny_gains, tmp_path):
    _data, path = tiny_gains
    target = tmp_path / "cli.json"
    warnings.simplefilter("ignore", UserWarning)
    laws = [a for law in TINY_LAWS for a in ("--law", law)]
    fc.main(["--tune", "--budget", str(TINY_BUDGET), "--t-final", str(TINY_T), "--gains", str(target), *laws])
    cli, lib = json.loads(target.read_text()), json.loads(path.read_text())
    for regime in fc.REGIMES:
        for law in TINY_LAWS:
            assert cli["regimes"][regime][law] == lib["regimes"][regime][law]


def test_stored_gains_follow_the_protocol():
    """The stored file is what ``--tune`` writes: the same seeds, budget, cost and spaces."""
    stored = fc.load_gains()
    prot = fc.protocol(fc.TRAIN_SEEDS, fc.HELDOUT_SEEDS, stored["protocol"]["evaluations_per_law"])
    assert json.loads(json.dumps(prot)) == stored["protocol"]
    assert stored["t_final_s"] is None  # tuned on the whole path
    for regime in fc.REGIMES:
        for law, entry in stored["regimes"][regime].items():
            if entry["available"]:
                space = fc.GAIN_SPACES[law]
                assert entry["n_evaluations"] <= stored["protocol"]["evaluations_per_law"]
                for name, lo, hi in zip(space.names, space.lower, space.upper):
                    assert lo <= entry["gains"][name] <= hi
                # the best of the history is the stored gain set
                best = min(entry["history"], key=lambda h: h["cost"])
                assert best["cost"] == pytest.approx(entry["train_cost"], rel=1e-12)


def test_feasible_path_holds_the_curvature_bound():
    path = fc.regime_path("feasible")
    s = np.linspace(0.0, path.length, 40001)
    kappa = np.abs(np.asarray(path.evaluate(s)[3]))
    assert kappa.max() <= fc.FEASIBLE.kappa_max * (1 + 1e-6)
    # the lead-in is straight for its whole length, then the turns start
    lead = s <= fc.FEASIBLE.lead_in_m - 1.0
    assert np.all(kappa[lead] < 1e-9)
    # the chosen turn is inside the steady-turn feasible region with the sea margin
    assert bool(feasible(fc.FEASIBLE.u_cruise, fc.FEASIBLE.kappa_max))
    assert not bool(feasible(3.0, 1.0 / 100.0))  # and the region is not everything


def test_feasible_scenario_file_is_the_regime():
    from importlib.resources import files

    from amsv_blocks.scenario_file import load_scenario

    sf = load_scenario(files("amsv_blocks") / "data" / "scenarios" / "feasible.toml")
    assert sf.scenario.actuator_limits is True
    assert sf.scenario.u_cruise == fc.FEASIBLE.u_cruise
    assert dict(sf.planner_options)["kappa_max"] == fc.FEASIBLE.kappa_max
    p, q = sf.global_path(), fc.regime_path("feasible")
    s = np.linspace(0.0, q.length, 2001)
    assert p.length == pytest.approx(q.length, rel=1e-12)
    for a, b in zip(p.evaluate(s), q.evaluate(s)):
        np.testing.assert_allclose(a, b, atol=1e-9)


@settings(max_examples=15, deadline=None)
@given(radius=st.floats(150.0, 300.0), lead=st.floats(100.0, 3000.0))
def test_planner_bound_holds_on_lead_in_paths(radius, lead):
    path = plan_path(with_lead_in(np.asarray(PAPER_POSES), lead), kappa_max=1.0 / radius)
    s = np.linspace(0.0, path.length, 20001)
    assert np.max(np.abs(np.asarray(path.evaluate(s)[3]))) <= (1.0 / radius) * (1 + 1e-6)


def test_a_diverging_law_is_reported_with_its_reason():
    """The paper's FT-LOS look-ahead (15) behind a heading loop too fast and unbounded for the thrusters loses the path.

    (With the thrusters' heading loop at its defaults the same look-ahead limit-cycles
    without leaving the corridor: docs/actuators.md.)
    """
    import pandas as pd

    warnings.simplefilter("ignore", UserWarning)
    row = fc.score_run("ft-eso-los", "feasible", 2001, {"Delta": 15.0, "lambda2": 400.0, "omega_h": 0.2, "r_h_max": 1.0})
    assert row["diverged"] is True
    assert "exceeded" in row["diverged_reason"] and "y_e" in row["diverged_reason"]
    assert row["cost"] == fc.FAIR_COST.penalty_diverged and math.isnan(row["ye_rms_m"])
    df = pd.DataFrame([{"law": "ft-eso-los", "regime": "feasible", "seed": 2001, **row}])
    gains = {"regimes": {"feasible": {"ft-eso-los": {"available": True, "gains": {"Delta": 15.0, "lambda2": 400.0},
                                                     "train_cost": 1e4}}}}
    summary = fc.summarise_table(df, gains)["feasible"]["laws"]["ft-eso-los"]
    assert summary["diverged"] == 1 and summary["diverged_seeds"] == [2001]
    assert summary["diverged_reasons"] == [row["diverged_reason"]]
    assert summary["heldout"]["ye_rms_m"]["mean"] is None


def test_unknown_regime_and_overlapping_seeds_are_refused():
    with pytest.raises(ValueError, match="regime"):
        fc.regime_path("nowhere")
    with pytest.raises(ValueError, match="overlap"):
        fc.protocol((1, 2), (2, 3))


def test_filtered_regime_runs_the_filters_at_the_scenario_step():
    """The filtered regime is the feasible one with both wave filters; a ``dt`` halves the step."""
    from amsv_blocks.systems.loops import build_loop

    plain, filt = fc.regime_scenario("feasible"), fc.regime_scenario("feasible-filtered")
    assert filt.wave_filter and filt.track_filter and not (plain.wave_filter or plain.track_filter)
    assert filt.dt_s == plain.dt_s == PAPER_SCENARIO.dt_s and filt.actuator_limits
    assert fc.regime_path("feasible-filtered") is fc.regime_path("feasible")
    loop = build_loop("ft-eso-los", fc.regime_path("feasible"), filt.block_params("ft-eso-los"), **filt.loop_options())
    assert {"wave_filter", "track_wave_filter"} <= {s.name for s in loop.syslist}
    gains = {"Delta": 58.8, "lambda2": 400.0}
    coarse = fc.run_signals("ft-eso-los", "feasible-filtered", 2001, gains, t_final=2.0)
    fine = fc.run_signals("ft-eso-los", "feasible-filtered", 2001, gains, t_final=2.0, dt=filt.dt_s / 2)
    assert np.diff(coarse["t"]) == pytest.approx(filt.dt_s) and np.diff(fine["t"]) == pytest.approx(filt.dt_s / 2)
    # the same sea and start: the two steps agree at the shared instants
    assert fine["y_e"][::2] == pytest.approx(coarse["y_e"], abs=1e-6)
    with pytest.raises(ValueError, match="dt"):
        fc.run_signals("ft-eso-los", "feasible", 2001, gains, t_final=2.0, dt=0.03)


def test_rows_of_earlier_gains_in_a_resumed_table_do_not_count(tiny_gains, tmp_path):
    """Re-tuned gains on the same table: the old rows stay in the file, the summary counts the new ones."""
    import pandas as pd

    data, path = tiny_gains
    out = tmp_path / "stage"
    fc.make_fair_comparison(out, gains_path=path, seeds=(2001, 2002), t_final=TINY_T, workers=0)
    moved = json.loads(path.read_text())
    entry = moved["regimes"]["paper"]["alos"]
    entry["gains"] = {k: v * 1.1 for k, v in entry["gains"].items()}
    other = fc.write_gains(moved, tmp_path / "moved.json")
    res = fc.make_fair_comparison(out, gains_path=other, seeds=(2001, 2002), t_final=TINY_T, workers=0)
    table = pd.read_parquet(out / "fair_comparison_runs.parquet")
    assert len(table[(table.law == "alos") & (table.regime == "paper")]) == 4  # old and new rows kept
    summary = res["data"]["regimes"]["paper"]["laws"]["alos"]
    assert summary["n_heldout"] == 2 and summary["gains"] == entry["gains"]
    assert res["data"]["n_runs"] == len(fc.REGIMES) * len(TINY_LAWS) * 2
