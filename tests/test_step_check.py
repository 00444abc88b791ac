"""The step check: its rules (relative, shares in absolute points, resolution floors) and its json."""

import json
import math

import numpy as np
import pytest

from amsv_blocks.analysis.studies import step_check as sc_mod
from amsv_blocks.systems.batch import FILTER_RUNS, RUNS
from amsv_blocks.systems.metrics import TABLE12_KEYS, WEAR_KEYS
from amsv_blocks.systems.tables import FILTER_KEYS
from amsv_blocks.systems.run import RunResult
from amsv_blocks.systems.scenario import quick_scenario

T_FINAL = 150.0  # the quick step check's length; steady window [75, 150] s


def _tables(wear_ft=None, ye_max=0.5):
    """Hand-made tables: Table 1-3 entries and the wear metrics of the five runs."""
    row = {k: 1.0 for k, _ in TABLE12_KEYS}
    row["ye_max_m"] = ye_max
    wear = {k: 10.0 for k, _l, _s in WEAR_KEYS}
    wear.update({k: 0.4 for k, _l, share in WEAR_KEYS if share})
    ft = dict(wear, **(wear_ft or {}))
    return {
        "guidance": {"ft-eso-los": dict(row), "alos": dict(row), "ilos": dict(row)},
        "mass": {m: {"cte_max_m": 1.0, "cte_rms_m": 1.0} for m in ("5/6", "1", "7/6")},
        "actuators": {"guidance": {"ft-eso-los": ft, "alos": dict(wear), "ilos": dict(wear)},
                      "mass": {"5/6": dict(wear), "1": ft, "7/6": dict(wear)}},
    }  # fmt: skip


def test_shares_are_checked_in_absolute_points_and_values_relative():
    coarse = _tables({"tau_r_power_band_frac": 0.40, "tau_u_power_band_frac": 0.10, "tau_r_rms": 10.0})
    fine = _tables({"tau_r_power_band_frac": 0.44, "tau_u_power_band_frac": 0.16, "tau_r_rms": 10.6})
    rows = {r["label"]: r for r in sc_mod.compare_entries([coarse, fine])}
    band_r = rows["ft-eso-los mass 1.tau_r_power_band_frac"]
    # 0.40 -> 0.44: 9 % relative, 4 points absolute: passes as a share.
    assert band_r["kind"] == "share" and band_r["changes"][0] == pytest.approx(0.04) and band_r["ok"]
    assert not rows["ft-eso-los mass 1.tau_u_power_band_frac"]["ok"]  # 6 points
    rms = rows["ft-eso-los mass 1.tau_r_rms"]
    assert rms["kind"] == "relative" and rms["changes"][0] == pytest.approx(0.6 / 10.6) and not rms["ok"]
    assert rows["alos mass 1.tau_r_rms"]["ok"] and rows["alos mass 1.tau_r_rms"]["changes"] == [0.0]


def test_resolution_floors_are_labelled_not_failed():
    coarse = _tables({"tau_u_sign_changes_per_min": 0.8, "tau_r_sign_changes_per_min": 3.0}, ye_max=4e-4)
    fine = _tables({"tau_u_sign_changes_per_min": 0.2, "tau_r_sign_changes_per_min": 1.5}, ye_max=1e-4)
    rows = {r["label"]: r for r in sc_mod.compare_entries([coarse, fine])}
    under = rows["ft-eso-los mass 1.tau_u_sign_changes_per_min"]
    assert under["below_floor"] and under["ok"] and not under["pair_ok"][0]  # 0.8 -> 0.2 per minute
    assert not rows["ft-eso-los mass 1.tau_r_sign_changes_per_min"]["ok"]  # above the floor: fails
    assert rows["alos.ye_max_m"]["below_floor"] and rows["alos.ye_max_m"]["ok"]  # under 1 mm


def test_the_finest_pair_decides_and_missing_values_fail():
    a = _tables({"tau_r_rms": 20.0})
    b = _tables({"tau_r_rms": 11.0})
    c = _tables({"tau_r_rms": 10.9})
    row = {r["label"]: r for r in sc_mod.compare_entries([a, b, c])}["ft-eso-los mass 1.tau_r_rms"]
    assert row["pair_ok"] == [False, True] and row["ok"]
    b["guidance"]["ilos"]["settling_time_s"] = None
    rows = {r["label"]: r for r in sc_mod.compare_entries([a, b])}
    assert not rows["ilos.settling_time_s"]["ok"] and math.isinf(rows["ilos.settling_time_s"]["changes"][0])
    with pytest.raises(ValueError, match="at least two steps"):
        sc_mod.compare_entries([a])


def _fake_run_all(scenario, dt=None, workers=None, progress=None, jobs=None):
    """The jobs as closed-form signals; ILOS's cross-track error scales with the step (a failure), and
    so does the filtered ALOS yaw moment's reversal rate."""
    t = np.arange(int(round(T_FINAL / dt)) + 1) * dt
    out = {}
    for job in RUNS if jobs is None else jobs:
        g = job[0]
        filtered_alos = g == "alos" and len(job) == 3
        ye = 30.0 * np.exp(-t / 10.0) + (0.2 * dt / 0.05 if g == "ilos" and len(job) == 2 else 0.1)
        f_r = 0.1 * (1.0 + dt / 0.05) if filtered_alos else 0.1
        signals = {
            "y_e": ye, "x_e": 0.01 * np.sin(0.3 * t), "s": 3.0 * t,
            "beta": np.full_like(t, 0.04), "beta_hat": np.full_like(t, 0.04),
            "tau_r": 2e6 * np.sin(2 * math.pi * f_r * t + 0.1), "tau_u": 1e5 * np.sin(2 * math.pi * 0.05 * t + 0.1),
            "u": np.full_like(t, 3.0), "r": np.full_like(t, 0.01),
        }  # fmt: skip
        out[tuple(job)] = RunResult(g, scenario, 1.0, dt, t, signals, 1.0)
    return out


def test_json_has_every_entry_and_metric_with_its_verdict(tmp_path, monkeypatch):
    monkeypatch.setattr(sc_mod, "run_all", _fake_run_all)
    status = sc_mod.main(["--quick", "--dt", "0.05", "--out", str(tmp_path)])
    data = json.loads((tmp_path / "step_check.json").read_text())
    assert data["steps"] == [0.05, 0.025]
    assert data["scenario"]["t_final_s"] == pytest.approx(quick_scenario(T_FINAL).t_final())
    labels = {r["label"] for r in data["rows"]}
    want = {f"{g}.{k}" for g in ("ft-eso-los", "alos", "ilos") for k, _ in TABLE12_KEYS}
    want |= {f"mass {m}.{k}" for m in ("5/6", "1", "7/6") for k in ("cte_max_m", "cte_rms_m")}
    want |= {f"{g} mass {m}.{k}" for g, m in RUNS for k, _l, _s in WEAR_KEYS}
    want |= {f"{g} filters {c}.{k}" for g, _m, c in FILTER_RUNS for k in FILTER_KEYS + tuple(k for k, _l, _s in WEAR_KEYS)}
    assert labels == want
    for r in data["rows"]:
        assert len(r["values"]) == 2 and len(r["changes"]) == 1 and isinstance(r["ok"], bool)
        assert r["tolerance"] == (0.05 if r["kind"] == "share" else sc_mod.TOLERANCE)
    failed = {r["label"] for r in data["rows"] if not r["ok"]}
    # ILOS's steady y_e: 0.2 m at 0.05 s, 0.1 m at 0.025 s; the filtered ALOS yaw moment reverses at
    # 0.2 Hz against 0.15 Hz (its reversals and its travel change); every other number is step-free.
    assert failed == {"ilos.ye_max_m", "ilos.ye_rms_m"} | {
        f"alos filters {c}.tau_r_{k}" for c in ("heading", "heading+track") for k in ("sign_changes_per_min", "rate_mean")}
    assert data["passed"] is False and status == 1
    md = (tmp_path / "step_check.md").read_text()
    assert "FAIL" in md and "**Wear metrics**" in md and "ILOS: tau_r_sign_changes_per_min" in md
    assert "**Wave-filter runs**" in md and "ALOS, heading+track: tau_r_sign_changes_per_min" in md
    assert "**Fair comparison**" not in md


def test_fair_rows_enter_with_not_finite_values_as_missing(tmp_path, monkeypatch):
    def fake_fair(step, quick=False, seeds=sc_mod.FAIR_SEEDS, workers=None):
        row = {k: 1.0 for k in sc_mod.FAIR_KEYS}
        row.update(settling_time_s=math.nan, tau_r_at_limit_frac=0.10 + step, cost=2.0 + 20.0 * step)
        return {"ilos feasible seed 2001": row}

    monkeypatch.setattr(sc_mod, "run_all", _fake_run_all)
    monkeypatch.setattr(sc_mod, "fair_rows", fake_fair)
    sc_mod.main(["--quick", "--dt", "0.05", "--fair", "--out", str(tmp_path)])
    rows = {r["label"]: r for r in json.loads((tmp_path / "step_check.json").read_text())["rows"]}
    fair = {k: r for k, r in rows.items() if r["group"] == "fair"}
    assert set(fair) == {f"ilos feasible seed 2001.{k}" for k in sc_mod.FAIR_KEYS}
    settle = fair["ilos feasible seed 2001.settling_time_s"]
    assert settle["values"] == [None, None] and settle["ok"]  # not settled at both steps: unchanged
    lim = fair["ilos feasible seed 2001.tau_r_at_limit_frac"]
    assert lim["kind"] == "share" and lim["changes"][0] == pytest.approx(0.025) and lim["ok"]
    cost = fair["ilos feasible seed 2001.cost"]  # 3.0 -> 2.5: 20 % relative
    assert cost["changes"][0] == pytest.approx(0.2) and not cost["ok"]
    assert "**Fair comparison**" in (tmp_path / "step_check.md").read_text()


def test_fair_rows_are_the_comparisons_own_scores_at_the_step(tmp_path):
    """One tuned law from a gains file: its row at a step is ``score_run`` at that step."""
    from amsv_blocks.analysis.studies import fair_scoring as fc

    gains = {"alos": {"available": True, "gains": {"Delta_alos": 381.0, "gamma_alos": 3.5e-6}},
             "ilos": {"available": False, "reason": "not tuned"}}  # fmt: skip
    path = tmp_path / "gains.json"
    path.write_text(json.dumps({"regimes": {"paper": gains}}))
    step = quick_scenario(10.0).dt_s * 2
    rows = sc_mod.fair_rows(step, quick=True, workers=1, gains_path=path)
    assert list(rows) == ["alos paper seed 2001"]  # the unavailable law is left out
    ref = fc.score_run("alos", "paper", 2001, gains["alos"]["gains"], 150.0, step)
    row = rows["alos paper seed 2001"]
    assert set(row) == set(ref)
    for k, v in ref.items():  # NaN (not settled) equals NaN here
        assert row[k] == v or (isinstance(v, float) and math.isnan(v) and math.isnan(row[k])), k
    assert set(sc_mod.FAIR_KEYS) <= set(ref)


def test_study_runs_are_the_studies_own_loops_and_enter_the_check(tmp_path, monkeypatch):
    from amsv_blocks.analysis.studies.low_sideslip import variant_scenarios
    from amsv_blocks.analysis.studies.navigation import navigation_cases

    jobs = sc_mod.study_jobs(quick=True)
    nav = navigation_cases(quick_scenario())
    assert jobs["navigation filtered_bias"] == ("ft-eso-los", nav["filtered_bias"])
    assert "navigation perfect" not in jobs  # the table run itself
    direct = variant_scenarios(quick=True)["direct-1p5mps-calm"][1]
    assert {jobs[f"low-sideslip direct-1p5mps-calm {g}"] for g in ("ft-eso-los", "alos", "ilos")} == {
        (g, direct) for g in ("ft-eso-los", "alos", "ilos")}
    assert len(jobs) == 4 + 2 * 3

    def fake_run_jobs(todo, workers=None):
        """Closed-form runs; the calm FT run's yaw moment reverses faster at the coarser step."""
        out = []
        for g, _m, sc, dt in todo:
            t = np.arange(int(round(T_FINAL / dt)) + 1) * dt
            f_r = 0.1 * (1.0 + dt / 0.05) if (g == "ft-eso-los" and sc.u_cruise < 2.0) else 0.1
            signals = {
                "y_e": 30.0 * np.exp(-t / 10.0) + 0.1, "x_e": 0.01 * np.sin(0.3 * t), "s": 3.0 * t,
                "beta": np.full_like(t, 0.04), "beta_hat": np.full_like(t, 0.04),
                "tau_r": 2e6 * np.sin(2 * math.pi * f_r * t + 0.1), "tau_u": 1e5 * np.sin(0.3 * t + 0.1),
                "u": np.full_like(t, 3.0), "r": np.full_like(t, 0.01),
            }  # fmt: skip
            out.append(RunResult(g, quick_scenario(T_FINAL), 1.0, dt, t, signals, 1.0))
        return out

    monkeypatch.setattr(sc_mod, "run_all", _fake_run_all)
    monkeypatch.setattr(sc_mod, "run_jobs", fake_run_jobs)
    sc_mod.main(["--quick", "--dt", "0.05", "--studies", "--out", str(tmp_path)])
    rows = [r for r in json.loads((tmp_path / "step_check.json").read_text())["rows"] if r["group"] == "studies"]
    assert {r["run"] for r in rows} == set(jobs)
    assert {r["key"] for r in rows} == {k for k, _ in TABLE12_KEYS} | {k for k, _l, _s in WEAR_KEYS}
    failed = {r["label"] for r in rows if not r["ok"]}
    assert failed == {f"low-sideslip direct-1p5mps-calm ft-eso-los.tau_r_{k}" for k in ("sign_changes_per_min", "rate_mean")}
    assert "**Study runs**" in (tmp_path / "step_check.md").read_text()
