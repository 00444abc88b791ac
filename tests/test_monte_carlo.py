"""The wave-seed study: files, agreement with the tables, statistics, seed checks."""

import dataclasses
import json
import math
import pathlib

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.analysis.studies import monte_carlo as mc
from amsv_blocks.systems.batch import run_all
from amsv_blocks.systems.metrics import loop_metrics
from amsv_blocks.systems.scenario import quick_scenario


@pytest.fixture(scope="module")
def quick_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("mc")
    return out, mc.make_monte_carlo(out, quick=True, seeds=[1, 2])


def test_quick_writes_its_files(quick_study):
    out, res = quick_study
    names = {pathlib.Path(f).name for f in res["files"]}
    assert names == {"monte_carlo.json", "monte_carlo.md", "monte_carlo_seeds.png"}
    for f in res["files"]:
        assert pathlib.Path(f).is_file() and pathlib.Path(f).stat().st_size > 0, f
    data = json.loads((out / "monte_carlo.json").read_text())
    assert data["seeds"] == [1, 2]
    for g in mc.GUIDANCES:
        assert set(mc.METRICS) <= set(data[g])
        assert set(data[g]["ye_rms_m"]) >= {"mean", "std", "min", "max", "values"}
    assert mc.BETA_METRIC in data["ft-eso-los"]
    assert set(data["ranking_consistent"]) == set(mc.METRICS)
    assert "Ranking" in res["markdown"]


def test_per_seed_values_equal_the_tables_for_that_seed(quick_study):
    # The tables' own path (run_all + loop_metrics) on seed 2's sea, in this process.
    _out, res = quick_study
    sc = dataclasses.replace(quick_scenario(mc.QUICK_T_FINAL_S), seed=2)
    runs = run_all(sc, workers=1, jobs=[(g, "1") for g in mc.GUIDANCES])
    for g in mc.GUIDANCES:
        ref = loop_metrics(runs[(g, "1")])
        for m in mc.METRICS:
            got = res["data"][g][m]["values"][1]
            if ref[m] is None:
                assert got is None, (g, m)
            else:
                assert got == pytest.approx(ref[m], rel=1e-12, abs=0.0), (g, m)
    ref_beta = loop_metrics(runs[("ft-eso-los", "1")])[mc.BETA_METRIC]
    assert res["data"]["ft-eso-los"][mc.BETA_METRIC]["values"][1] == pytest.approx(ref_beta)
    # A different sea gives different numbers (the seed really reached the waves).
    assert res["data"]["ft-eso-los"]["ye_rms_m"]["values"][0] != res["data"]["ft-eso-los"]["ye_rms_m"]["values"][1]


def test_aggregate_statistics_on_hand_made_input():
    # Values per seed chosen so the answers are known: ft 1, 2, 3, 4 -> mean 2.5,
    # sample std sqrt(5/3); alos constant 10 -> std 0; ilos settling missing in seed 3.
    per_seed = {}
    for i, s in enumerate([5, 6, 7, 8]):
        ilos_ts = None if s == 7 else 20.0 + i
        per_seed[s] = {
            "ft-eso-los": {"settling_time_s": 1.0 + i, "ye_rms_m": 0.1 * (1 + i), mc.BETA_METRIC: 0.5},
            "alos": {"settling_time_s": 10.0, "ye_rms_m": 5.0 - i},
            "ilos": {"settling_time_s": ilos_ts, "ye_rms_m": 6.0},
        }
    data = mc.aggregate(per_seed)
    assert data["seeds"] == [5, 6, 7, 8]
    ft = data["ft-eso-los"]["settling_time_s"]
    assert ft["mean"] == pytest.approx(2.5)
    assert ft["std"] == pytest.approx(math.sqrt(5.0 / 3.0))
    assert (ft["min"], ft["max"], ft["n"]) == (1.0, 4.0, 4)
    assert ft["values"] == [1.0, 2.0, 3.0, 4.0]
    assert data["alos"]["settling_time_s"]["std"] == 0.0
    il = data["ilos"]["settling_time_s"]
    assert il["n"] == 3 and il["values"][2] is None
    assert il["mean"] == pytest.approx((20.0 + 21.0 + 23.0) / 3.0)
    assert data["ft-eso-los"][mc.BETA_METRIC]["mean"] == pytest.approx(0.5)
    assert mc.BETA_METRIC not in data["alos"]
    # settling: ft < alos < ilos, except seed 7 where ilos is missing (still worst): consistent.
    assert data["ranking_consistent"]["settling_time_s"] is True
    assert set(data["rankings"]["settling_time_s"].values()) == {"ft-eso-los < alos < ilos"}
    # y_e RMS: ft 0.1-0.4 < alos 5, 4, 3, 2 < ilos 6 in every seed; then alos passes ilos in seed 8.
    assert data["ranking_consistent"]["ye_rms_m"] is True
    per_seed[8]["alos"]["ye_rms_m"] = 7.0
    flipped = mc.aggregate(per_seed)
    assert flipped["ranking_consistent"]["ye_rms_m"] is False
    assert flipped["rankings"]["ye_rms_m"][8] == "ft-eso-los < ilos < alos"
    assert set(flipped["ranking_consistent"]) == {"settling_time_s", "ye_rms_m"}


def test_aggregate_diverged_run_and_single_seed():
    per_seed = {3: {"ft-eso-los": {"ye_rms_m": 0.2}, "alos": None, "ilos": {"ye_rms_m": 0.2}}}
    data = mc.aggregate(per_seed)
    assert data["diverged"] == {"ft-eso-los": [], "alos": [3], "ilos": []}
    assert data["alos"]["ye_rms_m"] == {"mean": None, "std": None, "min": None, "max": None, "n": 0, "values": [None]}
    assert data["ft-eso-los"]["ye_rms_m"]["std"] is None  # one value: no sample std
    assert data["rankings"]["ye_rms_m"][3] == "ft-eso-los = ilos < alos"


@pytest.mark.parametrize(
    "seeds, word",
    [([1, -2], "-2"), ([3, 1, 3], "3"), ([], r"\[\]"), ((), r"\(\)"), ([1, 2.5], "2.5"), ([True], "True"), ("12", "12")],
)
def test_bad_seeds_raise_naming_the_value(seeds, word):
    with pytest.raises(ValueError, match=word):
        mc.check_seeds(seeds)


def test_make_monte_carlo_checks_seeds_before_running(tmp_path):
    with pytest.raises(ValueError, match="-1"):
        mc.make_monte_carlo(tmp_path, quick=True, seeds=[-1])
    with pytest.raises(ValueError, match="twice"):
        mc.make_monte_carlo(tmp_path, quick=True, seeds=[4, 4])
    assert not list(tmp_path.iterdir())


@settings(max_examples=50, deadline=None)
@given(st.lists(st.integers(min_value=-(2**40), max_value=2**40), min_size=1, max_size=8))
def test_check_seeds_accepts_exactly_distinct_non_negative(seeds):
    ok = all(s >= 0 for s in seeds) and len(set(seeds)) == len(seeds)
    if ok:
        assert mc.check_seeds(seeds) == tuple(seeds)
    else:
        with pytest.raises(ValueError, match="non-negative|distinct"):
            mc.check_seeds(seeds)
