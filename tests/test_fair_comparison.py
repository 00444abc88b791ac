"""The fair comparison: the protocol's definitions, the batched runs against run_scenario, the tracking
and capture rows on known signals, the global tuning's determinism, the report's contract, the stored
gains, and (slow) the tuned gains against an independent coarse grid on held-out seas."""

import dataclasses
import json
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.actuator import SUPPLY_TAU_R_MAX
from amsv_blocks.steady_turn import feasible
from amsv_blocks.analysis.studies import fair_campaign as fcamp
from amsv_blocks.analysis.studies import fair_comparison as rep
from amsv_blocks.analysis.studies import fair_protocol as fp
from amsv_blocks.analysis.studies import fair_scoring as fs
from amsv_blocks.planning import plan_path, with_lead_in
from amsv_blocks.planning import PAPER_POSES
from amsv_blocks.systems.scenario import PAPER_SCENARIO

TINY_T = 20.0  # s of simulated time per tiny run
TINY_BUDGET = 29  # the 25-point grid and the smallest Nelder-Mead stage for two gains
TINY_LAWS = ("ft-eso-los", "alos")


@pytest.fixture(scope="module")
def tiny_gains(tmp_path_factory):
    warnings.simplefilter("ignore", UserWarning)
    data = fcamp.tune_regimes(TINY_BUDGET, fp.TRAIN_SEEDS, laws=TINY_LAWS, regimes=("feasible",), t_final=TINY_T)
    path = fp.write_gains(data, tmp_path_factory.mktemp("gains") / "fair_gains.json")
    return data, path


@pytest.fixture(scope="module")
def tiny_stage(tiny_gains, tmp_path_factory):
    _data, path = tiny_gains
    out = tmp_path_factory.mktemp("stage")
    res = rep.make_fair_comparison(out, gains_path=path, seeds=(2001, 2002, 2003), t_final=TINY_T,
                                   regimes=("feasible",))
    return out, res


# ---- the protocol's definitions ----


@settings(max_examples=40, deadline=None)
@given(delta=st.floats(0.1, 10.0), zeta=st.floats(0.1, 10.0), regime=st.sampled_from(fp.REGIMES))
def test_dimensionless_gains_give_the_damping_the_theory_says(delta, zeta, regime):
    """Independent forms of each law's linearised damping (the blocks' docstrings) recover zeta."""
    u = fp.regime_scenario(regime).u_cruise
    d = delta * fp.SHIP_LENGTH_M
    a = fp.block_gains("alos", regime, {"delta": delta, "zeta": zeta})
    assert a["Delta_alos"] == pytest.approx(d) and 1 / (2 * d * math.sqrt(a["gamma_alos"])) == pytest.approx(zeta)
    i = fp.block_gains("ilos", regime, {"delta": delta, "zeta": zeta})
    assert math.sqrt(u / i["sigma_ilos"]) / 2 == pytest.approx(zeta)
    for law in ("ft-eso-los", "eso-los"):  # s^2 + lambda1 s + U lambda2, lambda1 = 20
        e = fp.block_gains(law, regime, {"delta": delta, "zeta": zeta})
        assert 20.0 / (2 * math.sqrt(u * e["lambda2"])) == pytest.approx(zeta)
    # (34)'s Delta (m^0.45) is the linear look-ahead it equals at a 1 m error
    ft = fp.block_gains("ft-eso-los", regime, {"delta": delta, "zeta": zeta})["Delta"]
    assert math.atan(1.0**0.45 / ft) == pytest.approx(math.atan(1.0 / d))
    assert fp.block_gains("los-true-beta", regime, {"delta": delta}) == {"Delta_lin": pytest.approx(d)}


def test_every_law_has_the_same_box_and_bad_points_are_refused():
    for space in fp.GAIN_SPACES.values():
        assert set(space.lower) == {fp.BOX[0]} and set(space.upper) == {fp.BOX[1]}
    with pytest.raises(ValueError, match="zeta"):
        fp.block_gains("alos", "feasible", {"delta": 1.0})
    with pytest.raises(ValueError, match="delta"):
        fp.block_gains("ilos", "feasible", {"delta": -1.0, "zeta": 1.0})


def test_capture_option_follows_one_rule_for_every_linear_law():
    assert fp.variants() == ["ft-eso-los", "eso-los", "eso-los+capture", "alos", "alos+capture", "ilos",
                             "ilos+capture", "los-true-beta", "los-true-beta+capture"]
    law, p = fp.variant_params("alos+capture", {"Delta_alos": 20.0, "gamma_alos": 1e-3})
    assert law == "alos" and p == {"Delta_alos": 20.0, "gamma_alos": 1e-3, "Delta_far_alos": 381.0,
                                   "k_alos": 1 / 400.0}
    assert fp.capture_params("eso-los", {"Delta_lin": 500.0})["Delta_far_lin"] == 500.0  # never below Delta
    assert fp.variant_params("ilos", {"Delta_ilos": 20.0}) == ("ilos", {"Delta_ilos": 20.0})
    with pytest.raises(ValueError, match="linear laws"):
        fp.capture_params("ft-eso-los", {"Delta": 50.0})


def test_runs_start_where_the_protocol_says():
    tr = fp.run_scenario_of("feasible", "tracking")
    assert tr.y_e0_m == fp.TRACK_Y0_M and tr.s0_m + fp.TRACK_WARMUP_S * tr.u_cruise == fp.FEASIBLE.lead_in_m
    assert tr.s0_m + tr.u_cruise * tr.t_final_s <= fp.regime_path("feasible").length - tr.end_margin_m + 1e-6
    assert fp.run_scenario_of("paper", "tracking").s0_m == 0.0
    cap = fp.run_scenario_of("feasible", "capture", 100.0)
    assert cap.y_e0_m == 100.0 and cap.s0_m == 0.0 and cap.ye_guard_m == fp.CORRIDOR_M
    assert cap.u_cruise * cap.t_final_s < fp.FEASIBLE.lead_in_m  # on the straight lead-in
    with pytest.raises(ValueError, match="no"):
        fp.run_scenario_of("paper", "capture", 30.0)
    with pytest.raises(ValueError, match="kind"):
        fp.run_scenario_of("feasible", "sprint")
    with pytest.raises(ValueError, match="regime"):
        fp.regime_path("nowhere")
    with pytest.raises(ValueError, match="overlap"):
        fcamp.protocol((1, 2), (2, 3))


# ---- the runs and their rows ----


def test_a_batch_is_run_scenario_bit_for_bit():
    from amsv_blocks.systems.run import run_scenario

    g = fp.block_gains("ilos", "feasible", {"delta": 0.5, "zeta": 0.7})
    out = fs.run_batch("ilos", "feasible", "capture", [(2001, g, 30.0), (2002, g, 5.0)], t_final=10.0, threads=2)
    for sig, seed, off in zip(out, (2001, 2002), (30.0, 5.0)):
        sc = dataclasses.replace(fp.run_scenario_of("feasible", "capture", off), t_final_s=10.0)
        ref = run_scenario("ilos", sc, seed=seed, params=g, path=fp.regime_path("feasible"))
        for k in fs.KEEP:
            np.testing.assert_array_equal(sig[k], ref[k])
    assert out[0]["y_e"][0] == pytest.approx(30.0, abs=1e-6)


def _signals(t, y_e, tau_r, kappa, psi=None):
    z = np.zeros_like(t)
    return {"t": t, "y_e": y_e, "tau_r": tau_r, "tau_u": z + 1e5, "u": z + 2.25, "r": z, "kappa_p": kappa,
            "psi": z if psi is None else psi, "gamma_p": z}


def test_tracking_row_counts_the_limit_on_the_straights_and_overall():
    t = np.arange(0.0, 1000.0 + 1e-9, 0.5)
    kappa = np.where((t > 600) & (t < 800), 1 / 300.0, 0.0)  # a turn inside the window [300, 1000]
    tau = np.where(t > 600, 0.995 * SUPPLY_TAU_R_MAX, 0.2 * SUPPLY_TAU_R_MAX)  # at the limit from 600 s
    row = fs.tracking_row(_signals(t, 0.3 * np.sin(0.01 * t), tau, kappa))
    win = t >= 300
    assert row["tau_r_at_limit_frac"] == pytest.approx(np.mean(t[win] > 600))
    straight = win & (kappa == 0)
    assert row["tau_r_at_limit_straight_frac"] == pytest.approx(np.mean(t[straight] > 600))
    assert row["ye_rms_m"] == pytest.approx(np.sqrt(np.mean((0.3 * np.sin(0.01 * t[win])) ** 2)))
    assert not row["lost"]


def test_capture_row_settling_overshoot_and_loss():
    from amsv_blocks.simulate import SimulationDiverged

    t = np.arange(0.0, 600.0 + 1e-9, 0.5)
    y = 30.0 * np.exp(-t / 50.0) * np.cos(t / 60.0)  # crosses the path, overshoots, settles
    row = fs.capture_row(_signals(t, y, 0 * t, 0 * t), 30.0)
    band = max(0.05 * 30.0, fp.CAPTURE_BAND_MIN_M)
    outside = np.flatnonzero(np.abs(y) > band)
    assert row["settling_time_s"] == pytest.approx(t[outside[-1] + 1], abs=0.5)
    assert row["overshoot_pct"] == pytest.approx(100 * -y.min() / 30.0, rel=1e-3) and not row["lost"]
    steep = fs.capture_row(_signals(t, y, 0 * t, 0 * t, psi=np.where(t < 20, 1.2, 0.0)), 30.0)  # 69 deg off
    assert steep["lost"] and math.isnan(steep["settling_time_s"]) and "(10)" in steep["lost_reason"]
    gone = fs.capture_row(SimulationDiverged(80.0, "y_e", 301.0, "exceeded the bound 300"), 30.0)
    assert gone["lost"] and "y_e" in gone["lost_reason"]


# ---- tuning and the report ----


def test_tuning_is_deterministic_and_reports_its_stages(tiny_gains, tmp_path):
    data, path = tiny_gains
    again = fcamp.tune_regimes(TINY_BUDGET, fp.TRAIN_SEEDS, laws=TINY_LAWS, regimes=("feasible",), t_final=TINY_T)
    assert fp.write_gains(again, tmp_path / "again.json").read_bytes() == path.read_bytes()
    for law in TINY_LAWS:
        e = data["regimes"]["feasible"][law]
        assert e["n_grid"] == fcamp.GRID_SIZE and e["n_evaluations"] == TINY_BUDGET
        assert e["gains"] == fp.block_gains(law, "feasible", e["dimensionless"])
        grid_best = min(h["cost"] for h in e["history"][:fcamp.GRID_SIZE])
        assert e["train_cost"] <= grid_best  # the local stage starts at the grid's best
        assert isinstance(e["flat"], list) and isinstance(e["gains_at_bound"], list)


def test_command_line_tune_writes_the_same_file(tiny_gains, tmp_path):
    data, _path = tiny_gains
    out = tmp_path / "cli.json"
    rep.main(["--tune", "--budget", str(TINY_BUDGET), "--regime", "feasible", "--law", "alos",
              "--t-final", str(TINY_T), "--gains", str(out)])
    got = json.loads(out.read_text())
    assert got["regimes"]["feasible"]["alos"]["gains"] == data["regimes"]["feasible"]["alos"]["gains"]


def test_older_gains_are_carried_and_marked():
    old = {"protocol": {"train_seeds": [1001, 1002]}, "regimes": {
        "paper": {"alos": {"available": True, "gains": {"Delta_alos": 19.0, "gamma_alos": 2.8e-5}}},
        "feasible": {"alos": {"available": True, "gains": {"Delta_alos": 99.0, "gamma_alos": 1e-6}}}}}
    new = {"protocol": {"version": 2}, "regimes": {"feasible": {"alos": {"available": True, "protocol_version": 2,
                                                                          "gains": {"Delta_alos": 20.0}}}}}
    m = fcamp.merge_gains(old, new)
    assert m["regimes"]["feasible"]["alos"]["gains"] == {"Delta_alos": 20.0}  # the new tuning wins
    assert m["regimes"]["paper"]["alos"]["carried"] is True and m["regimes"]["paper"]["alos"]["protocol_version"] == 1
    assert m["carried_protocol"] == old["protocol"]
    # once every regime is re-tuned nothing is carried, and the old protocol's record goes
    full = {"protocol": {"version": 2}, "regimes": {r: {"alos": {"available": True, "protocol_version": 2,
                                                                 "gains": {"Delta_alos": 20.0}}}
                                                    for r in ("paper", "feasible")}}
    again = fcamp.merge_gains(m, full)
    assert "carried_protocol" not in again and not any(
        e.get("carried") for laws in again["regimes"].values() for e in laws.values())


def test_stage_writes_the_contracted_keys(tiny_stage):
    out, res = tiny_stage
    rep_data = json.loads(json.dumps(res["data"], default=float))
    for key in ("train_seeds", "heldout_seeds", "optimizer", "evaluations_per_law", "cost", "step_s", "capture",
                "tracking", "gain_spaces"):
        assert key in rep_data["protocol"]
    e = rep_data["regimes"]["feasible"]
    assert e["actuator_limits"] is True and e["u_cruise_mps"] == fp.FEASIBLE.u_cruise
    assert set(e["laws"]) >= set(fp.LAWS) | {"alos+capture"}
    for name in ("ft-eso-los", "alos", "alos+capture"):
        le = e["laws"][name]
        for m in ("ye_rms_m", "ye_max_m", "cost", "tau_r_at_limit_frac"):
            assert set(le["tracking"][m]) >= {"mean", "std", "ci95"}
        assert set(le["capture"]) == {"5", "30", "100"}
        for c in le["capture"].values():
            assert set(c) >= {"settling_time_s", "overshoot_pct", "lost"}
        assert set(le["at_limit"]) == {"straight", "overall"} and "gains_at_bound" in le
    assert e["laws"]["ilos"]["available"] is False  # not tuned in this file: listed with its reason
    assert {r["a"] for r in e["wilcoxon"]["ye_rms_m"]["pairs"]} <= set(TINY_LAWS)
    assert e["ranking"][0] in e["laws"]
    assert (out / "fair_comparison_runs.parquet").exists() and (out / "fair_capture_feasible.png").exists()
    assert "Tracking" in res["markdown"] and "Capture" in res["markdown"] and "Cost with wear" in res["markdown"]


def test_stage_summary_matches_the_table(tiny_stage):
    import pandas as pd

    out, res = tiny_stage
    df = pd.read_parquet(out / "fair_comparison_runs.parquet")
    tr = df[(df["variant"] == "alos") & (df["kind"] == "tracking")]
    s = res["data"]["regimes"]["feasible"]["laws"]["alos"]["tracking"]["ye_rms_m"]
    assert s["mean"] == pytest.approx(tr["ye_rms_m"].mean()) and s["n"] == 3
    c = df[(df["variant"] == "alos") & (df["kind"] == "capture") & (df["offset_m"] == 30.0)]
    assert res["data"]["regimes"]["feasible"]["laws"]["alos"]["capture"]["30"]["lost"]["n"] == int(c["lost"].sum())


def test_stored_gains_follow_the_protocol():
    """Every regime tuned under this protocol holds its own record; the rest are marked as carried."""
    stored = fp.load_gains()
    for regime in fp.REGIMES:
        for law, entry in stored["regimes"][regime].items():
            if not entry["available"]:
                continue
            if entry.get("protocol_version") == fcamp.PROTOCOL_VERSION:
                assert stored["protocol"]["version"] == fcamp.PROTOCOL_VERSION
                z = entry["dimensionless"]
                assert all(fp.BOX[0] <= v <= fp.BOX[1] for v in z.values())
                assert entry["gains"] == pytest.approx(fp.block_gains(law, regime, z), rel=1e-12)
                assert entry["n_evaluations"] == stored["protocol"]["evaluations_per_law"]
                best = min(h["cost"] for h in entry["history"] if set(h["dimensionless"]) == set(z))
                assert entry["train_cost"] == pytest.approx(best, rel=1e-12)
            else:
                assert entry.get("carried") is True


# ---- the regimes' paths (unchanged) ----


def test_feasible_path_holds_the_curvature_bound():
    path = fp.regime_path("feasible")
    s = np.linspace(0.0, path.length, 40001)
    kappa = np.abs(np.asarray(path.evaluate(s)[3]))
    assert kappa.max() <= fp.FEASIBLE.kappa_max * (1 + 1e-6)
    lead = s <= fp.FEASIBLE.lead_in_m - 1.0
    assert np.all(kappa[lead] < 1e-9)
    assert bool(feasible(fp.FEASIBLE.u_cruise, fp.FEASIBLE.kappa_max))
    assert not bool(feasible(3.0, 1.0 / 100.0))


def test_feasible_scenario_file_is_the_regime():
    from importlib.resources import files

    from amsv_blocks.app.scenario_file import load_scenario

    sf = load_scenario(files("amsv_blocks") / "data" / "scenarios" / "feasible.toml")
    assert sf.scenario.actuator_limits is True
    assert sf.scenario.u_cruise == fp.FEASIBLE.u_cruise
    assert dict(sf.planner_options)["kappa_max"] == fp.FEASIBLE.kappa_max
    p, q = sf.global_path(), fp.regime_path("feasible")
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


def test_filtered_regime_runs_the_filters_at_the_scenario_step():
    plain, filt = fp.regime_scenario("feasible"), fp.regime_scenario("feasible-filtered")
    assert filt.wave_filter and filt.track_filter and not (plain.wave_filter or plain.track_filter)
    assert filt.dt_s == plain.dt_s == PAPER_SCENARIO.dt_s and filt.actuator_limits
    assert fp.regime_path("feasible-filtered") is fp.regime_path("feasible")
    g = fp.block_gains("ft-eso-los", "feasible-filtered", {"delta": 0.77, "zeta": 0.33})
    coarse = fs.run_batch("ft-eso-los", "feasible-filtered", "tracking", [(2001, g, None)], t_final=2.0)[0]
    fine = fs.run_batch("ft-eso-los", "feasible-filtered", "tracking", [(2001, g, None)], t_final=2.0,
                        dt=filt.dt_s / 2)[0]
    assert np.diff(coarse["t"]) == pytest.approx(filt.dt_s) and np.diff(fine["t"]) == pytest.approx(filt.dt_s / 2)
    assert fine["y_e"][::2] == pytest.approx(coarse["y_e"], abs=1e-6)


# ---- the tuned gains against an independent coarse grid ----


@pytest.mark.protocol
@pytest.mark.parametrize("law", fp.LAWS)
def test_tuned_gains_beat_an_independent_coarse_grid_on_held_out_seas(law):
    """A 5 x 3 log grid inside the box, offset from the tuning's grid, on two held-out seas and the whole
    tracking run: no point of it has a lower mean tracking cost than the stored tuned gains (2 % for the
    seas' noise). 32 whole tracking runs a law: 146 s of CPU for the five laws (kernels cached), 15 min of
    wall time on the loaded 2-core machine."""
    stored = fp.load_gains()["regimes"]["feasible"][law]
    assert stored.get("protocol_version") == fcamp.PROTOCOL_VERSION, "feasible not tuned under this protocol"
    space = fp.GAIN_SPACES[law]
    deltas = 10.0 ** np.linspace(-0.8, 0.8, 5)
    zetas = 10.0 ** np.array([-0.5, 0.0, 0.5]) if len(space.names) == 2 else [None]
    points = [{"delta": d} | ({"zeta": z} if z is not None else {}) for d in deltas for z in zetas]
    seeds = fp.HELDOUT_SEEDS[:2]
    t_final = None  # the whole tracking run, as the report scores it

    def mean_cost(z):
        terms = fcamp.train_terms(law, "feasible", [(z, s) for s in seeds], t_final=t_final)
        return float(np.mean([t["cost"] for t in terms]))

    tuned = mean_cost(stored["dimensionless"])
    grid = [mean_cost(z) for z in points]
    assert tuned <= 1.02 * min(grid), (tuned, min(grid), points[int(np.argmin(grid))])
