"""The fault and sensing study's bookkeeping: schedule, summary and tables (no simulation)."""

import math

import pytest

from amsv_blocks.analysis.studies import faults as study


def test_schedule_places_faults_on_the_straight_and_at_the_turn():
    t_turn = study.turn_entry_time()
    # the feasible regime: a 1.5 km straight lead-in at 2.25 m/s
    assert t_turn == pytest.approx(1500.0 / 2.25, abs=2.0)
    assert study.fault_schedule("gnss_outage").start == study.T_STRAIGHT
    lost = study.fault_schedule("thruster_lost")
    assert lost.start == t_turn and lost.end + 300.0 <= study.T_FINAL + 1.0
    assert study.fault_schedule("none") is None


def _rows():
    rows = []
    for seed, ok in ((1, True), (2, False)):
        rows.append({"law": "alos", "level": "gnss", "fault": "none", "seed": seed, "ye_rms_m": 2.0 + seed})
        rows.append({"law": "alos", "level": "gnss", "fault": "gnss_outage", "seed": seed, "survived": ok,
                     "ye_max_during_m": 3.0, "ye_max_after_m": 5.0 * seed, "recovery_s": 10.0 if ok else math.nan,
                     "tau_r_rate_frac_per_s": 0.1})
    return rows


def _track():
    rows = [{"law": "alos", "level": lv, "seed": s, "ye_rms_m": v, "ye_max_m": 2 * v, "tau_r_rate_mean_Nmps": 1.0,
             "lost": False} for lv, s, v in (("ideal", 1, 2.0), ("ideal", 2, 4.0), ("gnss", 1, 3.0), ("gnss", 2, 5.0))]
    rows.append({"law": "alos", "level": "gnss", "seed": 3, "ye_rms_m": math.nan, "ye_max_m": math.nan,
                 "tau_r_rate_mean_Nmps": math.nan, "lost": True})
    return rows


def test_summary_shares_and_intervals():
    from scipy import stats

    s = study.summarise(_rows(), _track())
    ideal, gnss = s["tracking"]["alos"]["ideal"], s["tracking"]["alos"]["gnss"]
    # Student's t interval of the two seas: 3 +- t(0.975, 1) * sqrt(2) / sqrt(2)
    assert ideal["ye_rms_m"] == pytest.approx((3.0, stats.t.ppf(0.975, 1)))
    assert (gnss["ye_rms_m"][0], gnss["n"], gnss["lost"]) == (4.0, 3, 1)  # the lost run counted, not averaged
    c = s["faults"]["gnss_outage"]["alos"]["gnss"]
    assert c["survived_frac"] == 0.5 and c["n"] == 2
    assert c["ye_max_after_m"][0] == 7.5 and c["recovery_s"][0] == 10.0 and math.isnan(c["recovery_s"][1])
    md = study._markdown(s, (1, 2), "fair_gains.json")
    assert "| alos | gnss | 1/2 |" in md and "## gnss_outage" in md
    assert "| alos | 3.00 ± 12.71 | 4.00 ± 12.71 (1/3 lost) | - |" in md


def test_a_level_runs_only_its_faults():
    with pytest.raises(ValueError, match="gnss_outage"):
        study.run_batch("alos", "ideal", [("gnss_outage", 2001)], {})
    with pytest.raises(ValueError, match="level"):
        study.case_scenario("dgps")
    with pytest.raises(ValueError, match="fault"):
        study.fault_schedule("rudder_jam")
    sc = study.case_scenario("rtk", "thruster_lost")
    assert sc.position == "rtk" and sc.navigation and sc.faults[0].kind == "thruster_lost"
    assert (sc.s0_m, sc.y_e0_m, sc.t_final()) == (0.0, study.Y0_M, study.T_FINAL)


@pytest.mark.slow
def test_a_batch_is_the_runs_run_scenario_gives():
    # One loop for every fault of a level: a case with the fault is the run of
    # its own scenario, and a case without it the same loop with idle inputs.
    import numpy as np

    from amsv_blocks.analysis.studies import fair_protocol as fp
    from amsv_blocks.systems.run import run_scenario

    gains = study.law_gains(fp.load_gains()["regimes"]["feasible"]["alos"], "alos")
    t_end = 700.0  # through the thruster fault's start at the turn entry
    batch = study.run_batch("alos", "gnss", [("thruster_lost", 2001), ("none", 2001)], gains, t_final=t_end)
    alone = run_scenario("alos", study.case_scenario("gnss", "thruster_lost"), t_final=t_end, seed=2001, params=gains,
                         path=fp.regime_path("feasible"))
    for name in ("y_e", "tau_r"):
        np.testing.assert_allclose(batch[0][name], alone[name], rtol=0, atol=1e-9 * np.abs(alone[name]).max())
    late = batch[0]["t"] > 680.0
    assert np.abs(batch[0]["tau_r"][late]).max() <= 1.5e5 * 22.0 * (1 + 1e-9)  # the 30 m thruster's moment gone
    assert np.abs(batch[1]["tau_r"][late] - batch[0]["tau_r"][late]).max() > 1e4  # the idle case is not the fault's


def test_make_faults_writes_its_tables_and_figures(tmp_path, monkeypatch):
    import json

    calls = {}

    def fake_cases(laws, levels, faults, seeds, **kw):
        calls["cases"] = (tuple(laws), tuple(levels), tuple(faults), tuple(seeds))
        return _rows()

    def fake_track(laws, levels, seeds, **kw):
        calls["track_t"] = kw["t_final"]
        return _track()

    monkeypatch.setattr(study, "run_cases", fake_cases)
    monkeypatch.setattr(study, "tracking_rows", fake_track)
    res = study.make_faults(tmp_path, quick=True, laws=["alos"], levels=["gnss"])
    assert calls["cases"] == (("alos",), ("gnss",), tuple(study.FAULTS), study.QUICK_SEEDS)
    assert calls["track_t"] == study.QUICK_TRACK_T_S
    names = {p.rsplit("/", 1)[-1] for p in res["files"]}
    assert names == {"faults.csv", "tracking.csv", "faults.md", "faults.json", "faults_gnss_outage.png",
                     "faults_tracking.png"}
    stored = json.loads((tmp_path / "faults.json").read_text())
    assert stored["seeds"] == list(study.QUICK_SEEDS) and len(stored["rows"]) == 4
    assert (tmp_path / "faults.md").read_text() == res["markdown"]
    with pytest.raises(ValueError, match="dgps"):
        study.make_faults(tmp_path, levels=["dgps"])
