"""The wear metrics in every table: one metrics function, against closed forms and in the studies' outputs."""

import math

import numpy as np
import pytest

from amsv_blocks.actuator import SUPPLY_TAU_R_MAX, SUPPLY_TAU_U_MAX
from amsv_blocks.analysis.studies import monte_carlo as mc
from amsv_blocks.analysis.studies.tables import tables_markdown
from amsv_blocks.systems.batch import FILTER_CASES, FILTER_RUNS, RUNS, run_all
from amsv_blocks.systems.metrics import WEAR_KEYS, actuator_limits, loop_metrics, wear_metrics
from amsv_blocks.systems.tables import FILTER_KEYS, filter_tables, tables_from_runs, wear_markdown
from amsv_blocks.systems.run import RunResult
from amsv_blocks.systems.scenario import quick_scenario

DT = 0.05
T_FINAL = 200.0  # steady window [100, 200] s (quick_scenario: half the run)
F_R = 0.1  # Hz, inside the wave band 0.05-0.3 Hz, 10 whole periods in the window
A_R = 2.0e7  # N m: beyond the supply vessel's 7.8e6 N m rating
F_U = 2.5  # Hz, above 2 Hz
A_U = 1.0e5  # N
U0, R0 = 3.0, 0.01  # m/s, rad/s


def _run(sc=None, mass_scale=1.0, guidance="ft-eso-los"):
    sc = sc or quick_scenario(T_FINAL)
    t = np.arange(int(round(T_FINAL / DT)) + 1) * DT
    signals = {
        "y_e": 30.0 * np.exp(-t / 10.0), "x_e": 0.01 * np.sin(0.3 * t), "s": 3.0 * t,
        "beta": np.full_like(t, 0.04), "beta_hat": np.full_like(t, 0.04),
        "tau_r": A_R * np.sin(2 * math.pi * F_R * t + 0.1),
        "tau_u": A_U * np.sin(2 * math.pi * F_U * t + 0.1),
        "u": np.full_like(t, U0), "r": np.full_like(t, R0),
    }  # fmt: skip
    return RunResult(guidance, sc, mass_scale, DT, t, signals, 1.0)


def test_wear_metrics_of_two_sines_against_closed_forms():
    m = loop_metrics(_run())["actuators"]
    assert set(m) == {k for k, _l, _s in WEAR_KEYS} | {"tau_u_max_N", "tau_r_max_Nm"}
    # Limits off (the paper's regime): measured against the supply vessel's ratings.
    assert (m["tau_u_max_N"], m["tau_r_max_Nm"]) == (SUPPLY_TAU_U_MAX, SUPPLY_TAU_R_MAX)
    assert m["tau_r_rms"] == pytest.approx(A_R / math.sqrt(2), rel=2e-3)
    assert m["tau_r_peak"] == pytest.approx(A_R, rel=1e-3)
    # A sine of amplitude A spends 1 - (2/pi) asin(0.99 c / A) of its time at or beyond c.
    at = 1.0 - (2.0 / math.pi) * math.asin(0.99 * SUPPLY_TAU_R_MAX / A_R)
    assert m["tau_r_at_limit_frac"] == pytest.approx(at, abs=2e-3)
    assert m["tau_u_at_limit_frac"] == 0.0  # 1e5 N of 9e5 N
    # Two reversals per period; total variation per second 4 A f.
    assert m["tau_r_sign_changes_per_min"] == pytest.approx(120.0 * F_R, rel=1e-9)
    assert m["tau_r_rate_mean"] == pytest.approx(4.0 * A_R * F_R, rel=2e-3)
    assert m["tau_u_sign_changes_per_min"] == pytest.approx(120.0 * F_U, rel=1e-9)
    # Power: the yaw moment's in the wave band, the surge force's above 2 Hz (the window's end
    # sample is one past whole periods: under 1e-3 of leakage).
    assert m["tau_r_power_band_frac"] == pytest.approx(1.0, abs=1e-3)
    assert m["tau_r_power_above_f_high_frac"] == pytest.approx(0.0, abs=1e-3)
    assert m["tau_u_power_above_f_high_frac"] == pytest.approx(1.0, abs=1e-3)
    # Work: int |tau_u| u + |tau_r| r dt = (2/pi) (A_u u + A_r r) T over whole periods.
    work = (2.0 / math.pi) * (A_U * U0 + A_R * R0) * 100.0
    # (the trapezoid cuts the kinks of |tau_u| at 8 samples a period: 1 % low)
    assert m["work_J"] == pytest.approx(work, rel=0.02)


def test_limits_on_use_the_scenarios_limits():
    sc = quick_scenario(T_FINAL, actuator_limits=True, kappa_max=math.inf)  # the paper's route, unbounded
    assert actuator_limits(sc) == (SUPPLY_TAU_U_MAX, SUPPLY_TAU_R_MAX)  # unset: the ratings
    m = wear_metrics(_run(sc))
    assert m["tau_r_max_Nm"] == SUPPLY_TAU_R_MAX


def test_a_run_without_thruster_signals_or_window_has_no_wear_metrics():
    res = _run()
    for k in ("tau_u", "tau_r"):
        del res.signals[k]
    assert loop_metrics(res)["actuators"] is None
    with pytest.raises(KeyError, match="tau_u"):
        wear_metrics(res)


def test_tables_carry_the_wear_metrics_of_every_run():
    runs = {(g, m): _run(guidance=g, mass_scale={"5/6": 5 / 6, "1": 1.0, "7/6": 7 / 6}[m]) for g, m in RUNS}
    tables = tables_from_runs(runs)
    wear = tables["actuators"]
    assert set(wear["guidance"]) == {"ft-eso-los", "alos", "ilos"}
    assert set(wear["mass"]) == {"5/6", "1", "7/6"}
    # One metrics function: the tables' numbers are loop_metrics' numbers.
    assert wear["guidance"]["alos"] == loop_metrics(runs[("alos", "1")])["actuators"]
    md = tables_markdown(tables, quick_scenario(T_FINAL))
    assert "**Thruster wear**" in md
    for _k, label, _s in WEAR_KEYS:
        assert label.replace("(share)", "(%)") in md
    # 120 F_R = 12 reversals a minute in every row of the wear table: three laws, two more masses.
    wear_table = md.split("**Thruster wear**")[1]
    rows = [line for line in wear_table.splitlines() if line.startswith(("| ALOS |", "| ILOS |", "| FT-ESO-LOS"))]
    assert len(rows) == 5 and all("| 12 |" in r for r in rows)


def test_wear_markdown_marks_a_diverged_run():
    md = wear_markdown({"a": wear_metrics(_run()), "b": None})
    lines = md.strip().splitlines()
    assert len(lines) == 4 and "diverged" in lines[3]
    assert lines[0].count("|") == lines[2].count("|") == lines[3].count("|") == len(WEAR_KEYS) + 2


def test_monte_carlo_aggregates_and_ranks_the_wear_metrics():
    wear = {"ft-eso-los": 300.0, "alos": 10.0, "ilos": 20.0}
    per_seed = {s: {g: {"ye_rms_m": 1.0, "tau_r_sign_changes_per_min": w + s, "work_J": 5.0}
                    for g, w in wear.items()} for s in (1, 2)}  # fmt: skip
    data = mc.aggregate(per_seed)
    assert data["ft-eso-los"]["tau_r_sign_changes_per_min"]["mean"] == pytest.approx(301.5)
    assert data["wear_rankings"]["tau_r_sign_changes_per_min"] == {1: "alos < ilos < ft-eso-los",
                                                                   2: "alos < ilos < ft-eso-los"}  # fmt: skip
    assert data["wear_ranking_consistent"] == {"tau_r_sign_changes_per_min": True, "work_J": True}
    assert set(data["ranking_consistent"]) == {"ye_rms_m"}  # the Table 1-2 rankings stay apart


def test_filter_runs_enter_the_tables_beside_the_plain_runs():
    runs = {(g, m): _run(guidance=g) for g, m in RUNS}
    assert "filters" not in tables_from_runs(runs)  # no filter runs, no filter table
    runs.update({job: _run(guidance=job[0]) for job in FILTER_RUNS})
    tables = tables_from_runs(runs)
    assert list(tables["filters"]) == list(FILTER_CASES)  # off, heading, heading+track
    for case, by_law in tables["filters"].items():
        assert set(by_law) == {"ft-eso-los", "alos", "ilos"}
        for g, row in by_law.items():
            job = (g, "1") if case == "off" else (g, "1", case)
            m = loop_metrics(runs[job])
            assert row == {**{k: m[k] for k in FILTER_KEYS}, **m["actuators"]}
    assert filter_tables(runs) == tables["filters"]
    md = tables_markdown(tables, quick_scenario(T_FINAL))
    section = md.split("**Wave filters on and off**")[1]
    assert sum(line.startswith("| ALOS | ") for line in section.splitlines()) == 3
    assert "| ILOS | heading+track |" in section


def test_run_all_puts_the_filters_in_the_loop_and_refuses_an_unknown_case():
    sc = quick_scenario(30.0)
    runs = run_all(sc, jobs=[("alos", "1"), ("alos", "1", "heading")], workers=1)
    plain, filt = runs[("alos", "1")], runs[("alos", "1", "heading")]
    assert not plain.scenario.wave_filter and filt.scenario.wave_filter
    # the same sea: the filter changes the yaw moment, not the time grid
    assert np.array_equal(plain.t, filt.t) and not np.allclose(plain["tau_r"], filt["tau_r"])
    with pytest.raises(ValueError, match="unknown filter case 'notch'"):
        run_all(sc, jobs=[("alos", "1", "notch")], workers=1)
