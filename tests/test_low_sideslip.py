"""The low-sideslip study: its variants, its sideslip bound, its files."""

import dataclasses
import json
import math

import numpy as np
import pytest

from amsv_blocks import vessel, waves
from amsv_blocks.planning import plan_path
from amsv_blocks.analysis.studies.low_sideslip import (
    BETA_BOUND_DEG,
    GUIDANCES,
    beta_from_s,
    make_low_sideslip,
    sideslip_stats,
    untracked_sideslip,
    variant_scenarios,
)
from amsv_blocks.systems.run import RunResult
from amsv_blocks.systems.scenario import PAPER_SCENARIO, Scenario

CALM = "direct-1p5mps-calm"

#: The fields each scenario is meant to change (quick mode adds the run length).
INTENDED = {
    "main": set(),
    "direct-3mps": {"planner"},
    CALM: {"planner", "u_cruise", "hs_m", "drift_scale", "v0_mps", "steady_start_s"},
}


def _changed(sc):
    return {f.name for f in dataclasses.fields(Scenario) if getattr(sc, f.name) != getattr(PAPER_SCENARIO, f.name)}


@pytest.mark.parametrize("quick", [False, True])
def test_variants_change_only_the_intended_fields(quick):
    scenarios = variant_scenarios(quick)
    assert set(scenarios) == set(INTENDED)
    extra = {"t_final_s", "steady_start_s"} if quick else set()
    for name, (_desc, sc) in scenarios.items():
        assert _changed(sc) - extra == INTENDED[name] - extra, name


def test_calm_variant_sea_and_initial_sway():
    _d, sc = variant_scenarios()[CALM]
    # Mean drift loads scale as H1/3^2; the ship starts in the steady sway of that drift.
    assert sc.drift_scale == pytest.approx((sc.hs_m / PAPER_SCENARIO.hs_m) ** 2)
    params = sc.block_params("alos")
    assert params["drift_mean_sway"] == pytest.approx(sc.drift_scale * waves.DEFAULT_PARAMS["drift_mean_sway"])
    assert sc.initial_sway() == pytest.approx(params["drift_mean_sway"] / vessel.DEFAULT_PARAMS["d22"])
    # The metric windows cover the same distance as the main scenario's.
    assert sc.steady_start_s * sc.u_cruise == pytest.approx(PAPER_SCENARIO.steady_start_s * PAPER_SCENARIO.u_cruise)
    assert beta_from_s(sc) * sc.u_cruise == pytest.approx(beta_from_s(PAPER_SCENARIO) * PAPER_SCENARIO.u_cruise)


def test_steady_turn_sideslip_explains_the_choice():
    """Steady-turn sway balance m11 u r + d22 v = 0, r = u kappa: beta = -m11 u kappa / d22."""
    p = vessel.DEFAULT_PARAMS

    def turn_beta_deg(sc):
        path = sc.path()
        kmax = np.max(np.abs(path.evaluate(np.linspace(0.0, path.length, 20001))[3]))
        return math.degrees(math.atan(p["m11"] * sc.u_cruise * kmax / p["d22"]))

    scenarios = variant_scenarios()
    assert turn_beta_deg(scenarios["main"][1]) > 15.0  # the finding: ~21 deg
    assert turn_beta_deg(scenarios["direct-3mps"][1]) > BETA_BOUND_DEG  # path alone is not enough at 3 m/s
    assert turn_beta_deg(scenarios[CALM][1]) < 0.7 * BETA_BOUND_DEG  # leaves room for drift and waves


def test_planner_field_default_and_cache():
    assert PAPER_SCENARIO.planner == "algorithm1"
    ref = plan_path(np.asarray(PAPER_SCENARIO.poses))
    assert PAPER_SCENARIO.path().length == pytest.approx(ref.length)
    direct = dataclasses.replace(PAPER_SCENARIO, planner="direct").path()
    assert direct.length == pytest.approx(plan_path(np.asarray(PAPER_SCENARIO.poses), method="direct").length)
    assert direct.length > 1.05 * ref.length  # a different path, not the cached one
    assert PAPER_SCENARIO.path().length == pytest.approx(ref.length)  # cache keyed by the planner too
    assert "drift_mean_sway" not in PAPER_SCENARIO.block_params("ft-eso-los")  # default: the block's drift


@pytest.mark.parametrize("field, value", [("planner", "spline"), ("drift_scale", -0.1), ("drift_scale", math.nan)])
def test_bad_new_fields_raise(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(PAPER_SCENARIO, **{field: value})


def test_sideslip_stats_against_a_sine():
    t = np.linspace(0.0, 100.0, 100001)
    amp = math.radians(3.0)
    beta = np.where(t < 10.0, 1.0, amp * np.sin(2.0 * math.pi * t / 10.0))  # a 57 deg "transient" first
    s = sideslip_stats(t, beta, 10.0)
    assert s["max_abs_deg"] == pytest.approx(3.0, rel=1e-6)
    assert s["min_deg"] == pytest.approx(-3.0, rel=1e-6)
    assert s["rms_deg"] == pytest.approx(3.0 / math.sqrt(2.0), rel=1e-3)
    with pytest.raises(ValueError, match="t_from"):
        sideslip_stats(t, beta, 200.0)
    with pytest.raises(ValueError, match="shape"):
        sideslip_stats(t, beta[:-1], 0.0)


def test_untracked_sideslip_quasi_static_balance():
    """A constant error beta - beta_hat = e balances at y_e = Delta tan(e) (course = path tangent)."""
    t = np.linspace(0.0, 100.0, 1001)
    beta = np.where(t < 50.0, 0.5, 0.05)  # the error outside the window must not count
    signals = {"beta": beta, "beta_hat": np.full_like(t, 0.02)}
    sc = PAPER_SCENARIO.with_params(Delta_alos=200.0)  # the scenario's look-ahead, not the block default
    res = RunResult("alos", sc, 1.0, 0.1, t, signals, 1.0)
    out = untracked_sideslip(res, "alos", (50.0, 100.0))
    assert out["beta_error_max_deg"] == pytest.approx(math.degrees(0.03))
    assert out["beta_error_rms_deg"] == pytest.approx(math.degrees(0.03))
    assert out["ye_quasi_static_max_m"] == pytest.approx(200.0 * math.tan(0.03))
    assert "ye_quasi_static_max_m" not in untracked_sideslip(res, "ft-eso-los", (50.0, 100.0))


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("low_sideslip")
    return out, make_low_sideslip(out, quick=True)


def test_quick_mode_writes_its_files(quick):
    out, res = quick
    names = sorted(p.split("/")[-1] for p in res["files"])
    assert names == ["low_sideslip.json", "low_sideslip.md", "low_sideslip_ye.png"]
    for f in res["files"]:
        assert (out / f.split("/")[-1]).stat().st_size > 0
    data = json.loads((out / "low_sideslip.json").read_text())
    assert set(data["scenarios"]) == set(INTENDED)
    for entry in data["scenarios"].values():
        assert set(entry["guidance"]) == set(GUIDANCES)
    assert CALM in res["markdown"] and "paper" in res["markdown"]


def test_quick_mode_calm_variant_under_the_bound(quick):
    _out, res = quick
    calm = res["data"]["scenarios"][CALM]
    assert calm["within_bound"]
    for g in GUIDANCES:
        assert calm["beta"][g]["max_abs_deg"] < BETA_BOUND_DEG, g
    # And the main scenario is not (the finding this study answers).
    assert res["data"]["scenarios"]["main"]["max_abs_beta_deg"] > 2 * BETA_BOUND_DEG
