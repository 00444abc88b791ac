"""The metrics of a run (``systems.metrics``): hand computations, one rule for the limits, and
``amsv run``'s ``metrics.json`` equal to the report's metrics of the same run."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from amsv_blocks import metrics
from amsv_blocks.actuator import SUPPLY_TAU_R_MAX, SUPPLY_TAU_U_MAX
from amsv_blocks.app import results
from amsv_blocks.avoidance import CircleObstacle, ObstacleSet
from amsv_blocks.systems.metrics import (
    TABLE12_KEYS,
    WEAR_KEYS,
    actuator_limits,
    evaluation_end,
    loop_metrics,
    run_limits,
    run_metrics,
    wear_metrics,
)
from amsv_blocks.systems.run import RunResult
from amsv_blocks.systems.scenario import Scenario, quick_scenario


def _synthetic(t, ye, scenario=None, **extra):
    n = len(t)
    sig = {"y_e": ye, "x_e": np.zeros(n), "x": t * 3.0, "y": np.full(n, 5.0), "tau_u": np.sin(t),
           "tau_r": 2.0 * np.ones(n), **extra}
    if scenario is None:
        return results.RunData(t, sig, {}, {})
    return RunResult("ft-eso-los", scenario, 1.0, float(t[1] - t[0]), t, sig, 1.0)


def test_metrics_against_hand_computation():
    t = np.linspace(0.0, 200.0, 2001)
    ye = 10.0 * np.exp(-t / 5.0)  # no overshoot, crosses the 0.5 m band at 5 ln 20
    sc = Scenario().with_params(tau_u_max=0.5)  # the loop's own surge limit, no yaw limit: the rating
    m = run_metrics(_synthetic(t, ye, sc), steady_start_s=100.0)
    assert m["settling_time_s"] == pytest.approx(5.0 * math.log(20.0), abs=1e-3)
    assert m["overshoot_pct"] == 0.0
    tail = ye[t >= 100.0]
    assert m["ye_max_m"] == pytest.approx(np.max(np.abs(tail)))
    assert m["ye_rms_m"] == pytest.approx(np.sqrt(np.mean(tail**2)))
    assert m["steady_window_s"] == [100.0, 200.0]
    assert m["tau_u_peak_N"] == pytest.approx(1.0, abs=1e-4)  # over the whole run
    assert m["tau_u_rms_N"] == pytest.approx(np.sqrt(np.mean(np.sin(t) ** 2)))
    # at the limit: |sin t| >= 99 % of 0.5 for 1 - (2/pi) asin(0.495) of the time
    assert (m["tau_u_max_N"], m["tau_r_max_Nm"]) == (0.5, SUPPLY_TAU_R_MAX)
    assert m["tau_u_at_limit_frac"] == pytest.approx(1.0 - 2.0 / math.pi * math.asin(0.495), abs=0.01)
    assert m["tau_r_at_limit_frac"] == 0.0  # 2 N m of 7.8e6
    assert "work_J" not in m  # no speeds u, r in this run


def test_a_thruster_held_just_below_its_rating_is_at_the_limit():
    # a lagged thruster sits a hair under its rating, never on it: 99 % or more counts (metrics.at_limit)
    t = np.arange(0.0, 200.0 + 1e-9, 0.5)
    tau_r = np.where((t >= 100.0) & (t < 140.0), 0.995 * 7.8e6, 1.0e6)  # 40 of the 100 s window
    run = _synthetic(t, np.exp(-t), tau_r=tau_r)  # read back: no scenario, the ratings
    m = run_metrics(run, steady_start_s=100.0)
    hand = 80 / 201  # samples t = 100, 100.5, ..., 139.5 of the 201 in [100, 200]
    assert m["tau_r_max_Nm"] == SUPPLY_TAU_R_MAX == 7.8e6
    assert m["tau_r_at_limit_frac"] == pytest.approx(hand, abs=1e-12)
    assert metrics.AT_LIMIT_RTOL == 0.01
    assert metrics.at_limit([0.99 * 7.8e6, 0.9899 * 7.8e6, -7.8e6], 7.8e6).tolist() == [True, False, True]
    assert not metrics.at_limit([1e9], math.inf).any()


@pytest.mark.parametrize("start", [150.0, 200.0, 250.0])
def test_a_steady_window_under_a_minute_is_refused_by_name(start):
    t = np.linspace(0.0, 200.0, 401)
    with pytest.raises(ValueError, match=r"steady_start = .* fewer than 60 s"):
        run_metrics(_synthetic(t, np.exp(-t)), steady_start_s=start)


def test_clearance_metric_is_the_track_distance():
    t = np.linspace(0.0, 200.0, 401)
    field = ObstacleSet([CircleObstacle(150.0, 45.0, 10.0)])
    m = run_metrics(_synthetic(t, np.exp(-t)), field=field, steady_start_s=100.0)
    # the track y = 5 passes 40 m below the centre, 30 m from the rim, at x = 150 (t = 50 s)
    assert m["min_clearance_m"] == pytest.approx(30.0)
    assert m["min_clearance_t_s"] == pytest.approx(50.0)


def test_a_run_started_on_the_path_has_no_transient():
    t = np.linspace(0.0, 200.0, 401)
    m = run_metrics(_synthetic(t, np.sin(t)), steady_start_s=100.0)
    assert m["settling_time_s"] is None and m["overshoot_pct"] is None and m["settling_band_m"] == 0.0
    assert m["ye_max_m"] == pytest.approx(np.max(np.abs(np.sin(t[t >= 100.0]))))


def test_one_rule_for_the_limits():
    # the loop's limits where it has them, the supply vessel's ratings where it has none
    ratings = (SUPPLY_TAU_U_MAX, SUPPLY_TAU_R_MAX)
    assert actuator_limits(Scenario()) == ratings  # the paper's regime: no limits in the loop
    assert actuator_limits(Scenario(actuator_limits=True)) == ratings  # build_loop fills in the ratings
    assert actuator_limits(Scenario(actuator_limits=True).with_params(tau_r_max=5e6)) == (SUPPLY_TAU_U_MAX, 5e6)
    assert actuator_limits(Scenario().with_params(tau_u_max=4e5)) == (4e5, SUPPLY_TAU_R_MAX)  # own limit, off
    assert actuator_limits(None) == ratings
    # a run read back takes the limits stored with its metrics
    t = np.linspace(0.0, 200.0, 401)
    back = results.RunData(t, {}, {"tau_u_max_N": 1.0, "tau_r_max_Nm": 2.0}, {})
    assert run_limits(back) == (1.0, 2.0)


def test_evaluation_end_uses_the_path_followed():
    sc = quick_scenario(150.0)
    t = np.arange(0.0, 150.0 + 1e-9, 0.5)
    run = _synthetic(t, np.exp(-t), sc, s=2.0 * t)

    class Short:
        length = 250.0

    assert evaluation_end(run) == 150.0  # the scenario's path is long
    # s >= 250 - end_margin / 2 first at t = (250 - 125) / 2 s
    assert evaluation_end(run, Short()) == pytest.approx((250.0 - 0.5 * sc.end_margin_m) / 2.0)
    assert evaluation_end(_synthetic(t, np.exp(-t))) == 150.0  # no path known: the run's end


SMALL = """\
name = "straight"
[route]
waypoints = [[0, 0], [1500, 0]]
[sea]
hs = 2.0
[run]
speed = 2.5
duration = 200
y_e0 = 10
"""


@pytest.mark.parametrize("limits", [False, True])
def test_amsv_run_and_the_report_measure_the_same_run_alike(tmp_path, limits):
    # amsv run's metrics.json against the report's loop_metrics of the same run (same limits, same numbers)
    from amsv_blocks.app.cli import main
    from amsv_blocks.app.scenario_file import load_scenario, plan_route, run_case

    f = tmp_path / "straight.toml"
    f.write_text(SMALL + ("[ship]\nactuator_limits = true\n" if limits else ""))
    assert main(["run", str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    stored = json.loads((tmp_path / "out" / "metrics.json").read_text())["metrics"]
    sf = load_scenario(f)
    route = plan_route(sf)
    res = run_case(sf, route)
    report = loop_metrics(res, route.path)
    for k, _label in TABLE12_KEYS:
        assert stored[k] == report[k], k
    wear = report["actuators"]
    assert set(wear) == {k for k, _l, _s in WEAR_KEYS} | {"tau_u_max_N", "tau_r_max_Nm"}
    for k, v in wear.items():
        assert stored[k] == v, k
    assert (stored["tau_u_max_N"], stored["tau_r_max_Nm"]) == (SUPPLY_TAU_U_MAX, SUPPLY_TAU_R_MAX)
    assert stored["steady_window_s"] == report["steady_window_s"]
    # and the run read back from its folder gives the same numbers again
    again = run_metrics(results.read_run(tmp_path / "out"), steady_start_s=stored["steady_window_s"][0])
    assert again["tau_r_at_limit_frac"] == stored["tau_r_at_limit_frac"]
    assert again["ye_rms_m"] == pytest.approx(stored["ye_rms_m"], rel=1e-12)
    assert wear_metrics(res, *report["steady_window_s"]) == wear



def test_wear_metrics_with_a_window_never_replans_the_scenario():
    """A given window is used as it is: the scenario's own path (which a file's [route] options or an avoided
    route need not give, and which may not plan at all) is not planned again."""

    class NoPath:
        def __init__(self, sc):
            self._sc = sc

        def __getattr__(self, name):
            if name == "path":
                raise AssertionError("wear_metrics planned the scenario's path although a window was given")
            return getattr(self._sc, name)

    t = np.linspace(0.0, 100.0, 1001)
    res = _synthetic(t, np.zeros_like(t), quick_scenario())
    want = wear_metrics(res, 10.0, 90.0)
    res.scenario = NoPath(quick_scenario())
    assert wear_metrics(res, 10.0, 90.0) == want
