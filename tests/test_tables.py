"""Tables 1-3: the stored quick-report numbers (regression) and the metrics of a run against closed forms."""

import json
import math
import pathlib

import numpy as np
import pytest

from amsv_blocks.systems.batch import RUNS, run_all
from amsv_blocks.systems.metrics import loop_metrics
from amsv_blocks.systems.tables import GUIDANCE_LABEL, fmt, ranking, summary_stats, tables_from_runs
from amsv_blocks.systems.run import RunResult
from amsv_blocks.systems.scenario import PAPER_SCENARIO, quick_scenario

#: The quick report's Tables 1-3, computed once (see its "_about").
STORED = json.loads((pathlib.Path(__file__).parent / "data" / "quick_tables.json").read_text())
#: Relative tolerance: the arithmetic of the five runs is unchanged, so only the last bits may move.
REL_TOL = 1e-6


def _leaves(d, prefix=""):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _leaves(v, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}", v


@pytest.fixture(scope="module")
def quick_tables():
    # The stored numbers were computed at the scenario's former step, 0.05 s.
    return tables_from_runs(run_all(quick_scenario(150.0, dt_s=0.05)))


def test_quick_tables_match_the_stored_numbers(quick_tables):
    stored = dict(_leaves({k: STORED[k] for k in ("guidance", "mass", "details")}))
    now = dict(_leaves({k: quick_tables[k] for k in ("guidance", "mass", "details")}))  # the wear metrics: test_wear_tables
    assert set(now) == set(stored)
    for key, ref in stored.items():
        val = now[key]
        if ref is None or isinstance(ref, list):
            assert val == pytest.approx(ref, rel=REL_TOL), key
        else:
            assert val == pytest.approx(ref, rel=REL_TOL, abs=0.0), key
    # Table 3's nominal row is the Table 1-2 run.
    assert now["mass.1.cte_max_m"] == now["guidance.ft-eso-los.ye_max_m"]


def _synthetic_run(tau=10.0, y0=30.0, t_final=200.0, dt=0.05):
    sc = quick_scenario(t_final)  # steady window from t_final / 2
    t = np.arange(int(round(t_final / dt)) + 1) * dt
    ye = y0 * np.exp(-t / tau)
    xe = 0.01 * np.sin(2 * math.pi * t / 20.0)
    beta = np.full_like(t, 0.04)
    beta_hat = beta - 0.01 * np.exp(-t)  # within 0.1 deg after ln(0.01 / radians(0.1)) s
    signals = {"y_e": ye, "x_e": xe, "s": 3.0 * t, "beta": beta, "beta_hat": beta_hat}
    return RunResult("ft-eso-los", sc, 1.0, dt, t, signals, 1.0)


def test_loop_metrics_of_an_exponential_approach_against_closed_forms():
    res = _synthetic_run()
    m = loop_metrics(res)
    # Band 5 % of 30 m: reached at tau ln(20) (linear interpolation between samples: ~1e-5 s off).
    assert m["settling_band_m"] == pytest.approx(1.5)
    assert m["settling_time_s"] == pytest.approx(10.0 * math.log(20.0), abs=1e-3)
    assert m["overshoot_pct"] == 0.0
    assert m["steady_window_s"] == [100.0, 200.0]
    # Steady window [100, 200]: max 30 e^-10, RMS^2 = (1/100) int 900 e^(-t/5) dt.
    assert m["ye_max_m"] == pytest.approx(30.0 * math.exp(-10.0), rel=1e-9)
    rms = math.sqrt(900.0 * 5.0 * (math.exp(-20.0) - math.exp(-40.0)) / 100.0)
    assert m["ye_rms_m"] == pytest.approx(rms, rel=6e-3)  # sample mean vs integral: dt / (2 tau / 2)
    assert m["xe_max_m"] == pytest.approx(0.01, rel=1e-6)
    assert m["xe_rms_m"] == pytest.approx(0.01 / math.sqrt(2.0), rel=1e-3)
    assert m["beta_within_0p1deg_s"] == pytest.approx(math.log(0.01 / math.radians(0.1)), abs=0.05)


def test_unsettled_run_reports_none():
    m = loop_metrics(_synthetic_run(tau=1e6))
    assert m["settling_time_s"] is None
    assert fmt(m["settling_time_s"]) == "not settled"


def test_ranking_summary_and_format_helpers():
    assert ranking({"a": 2.0, "b": 1.0, "c": 2.0}) == "b < a = c"
    assert ranking({"a": None, "b": 1.0}) == "b < a"
    s = summary_stats([1.0, None, 3.0, float("nan")])
    assert (s["mean"], s["min"], s["max"], s["n"]) == (2.0, 1.0, 3.0, 2)
    assert s["std"] == pytest.approx(math.sqrt(2.0))
    assert summary_stats([None])["mean"] is None
    assert fmt(0.123456) == "0.1235" and fmt(float("nan")) == "n/a"
    assert set(GUIDANCE_LABEL) == {g for g, _m in RUNS}


def test_table_markdown_shows_the_scenarios_lookaheads():
    from amsv_blocks.analysis.studies.tables import tables_markdown

    tables = {k: STORED[k] for k in ("guidance", "mass", "details")}
    md = tables_markdown(tables, PAPER_SCENARIO.with_params(Delta=12.0))
    assert "FT-LOS Delta = 12.0" in md
    assert fmt(STORED["guidance"]["alos"]["ye_rms_m"]) in md
