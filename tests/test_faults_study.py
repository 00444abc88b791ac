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


def test_summary_shares_and_intervals():
    s = study.summarise(_rows())
    mean, half, n = s["tracking"]["alos"]["gnss"]
    assert (mean, n) == (3.5, 2) and half > 0
    c = s["faults"]["gnss_outage"]["alos"]["gnss"]
    assert c["survived_frac"] == 0.5 and c["n"] == 2
    assert c["ye_max_after_m"][0] == 7.5 and c["recovery_s"] == (10.0, math.nan)
    md = study._markdown(s, (1, 2), "fair_gains.json")
    assert "| alos | gnss | 1/2 |" in md and "## gnss_outage" in md and "| alos | - | 3.50 ±" in md
