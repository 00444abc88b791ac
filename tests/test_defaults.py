"""One set of defaults: ``build_loop(law, path)`` with nothing else is the loop ``run_scenario`` runs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from amsv_blocks.simulate import simulate
from amsv_blocks.systems import run as run_module
from amsv_blocks.systems.loops import GUIDANCE_LAWS, build_loop
from amsv_blocks.systems.scenario import quick_scenario

T_RUN = 4.0  # s: a short run, enough for every state to move


def _spied_run(monkeypatch, law, sc):
    """``run_scenario``'s result and the loop it built (the loop is caught on its way to the simulator)."""
    built = []

    def spy(*args, **kwargs):
        loop = build_loop(*args, **kwargs)
        built.append(loop)
        return loop

    monkeypatch.setattr(run_module, "build_loop", spy)
    res = run_module.run_scenario(law, sc, backend="python")
    assert len(built) == 1
    return res, built[0]


def _same_params(a: dict, b: dict) -> None:
    assert set(a) == set(b)
    different = [k for k in a if not np.array_equal(np.asarray(a[k]), np.asarray(b[k]))]
    assert not different, {k: (a[k], b[k]) for k in different}


def _same_loop(mine, theirs):
    _same_params(mine.params, theirs.params)
    assert (mine.state_labels, mine.input_labels, mine.output_labels) == (
        theirs.state_labels, theirs.input_labels, theirs.output_labels)
    assert [s.name for s in mine.syslist] == [s.name for s in theirs.syslist]
    for a, b in zip(mine.syslist, theirs.syslist):
        _same_params(a.params, b.params)


@pytest.mark.parametrize("law", GUIDANCE_LAWS)
def test_build_loop_with_nothing_else_is_run_scenario_s_loop(monkeypatch, law):
    sc = quick_scenario(T_RUN)
    res, theirs = _spied_run(monkeypatch, law, sc)
    path = sc.path()
    mine = build_loop(law, path)
    _same_loop(mine, theirs)
    # the same trajectory: the scenario's sea and start, simulated on the bare loop
    T = res.t
    U = run_module.input_signals(sc, T, sc.seed)
    X0 = run_module.scenario_initial_state(mine, sc, path)
    resp = simulate(mine, T, U=U, X0=X0, backend="python")
    for name in ("y_e", "psi", "tau_r", "beta_hat"):
        np.testing.assert_array_equal(np.asarray(resp.outputs[name]), res[name])


@pytest.mark.parametrize("law", ["ft-eso-los", "alos"])
def test_the_limits_on_loop_gets_actuator_params_in_both(monkeypatch, law):
    from amsv_blocks.parameter_sets import limits_params

    sc = dataclasses.replace(quick_scenario(1.0), actuator_limits=True, u_cruise=2.25)
    _res, theirs = _spied_run(monkeypatch, law, sc)
    mine = build_loop(law, sc.path(), actuator_limits=True)
    _same_loop(mine, theirs)
    if law == "ft-eso-los":
        assert mine.params["Delta"] == limits_params(law)["Delta"]
        # a Delta given wins over the set
        assert build_loop(law, sc.path(), {"Delta": 20.0}, actuator_limits=True).params["Delta"] == 20.0
    else:
        assert "Delta" not in mine.params  # not a key of that loop: not pushed in


def test_paper_section6_builds_the_paper_s_literal_loop():
    from amsv_blocks.parameter_sets import PAPER_SECTION6

    path = quick_scenario(1.0).path()
    loop = build_loop("ft-eso-los", path, PAPER_SECTION6)
    assert loop.params["Delta"] == 381.0
    assert all(loop.params[k] == v for k, v in PAPER_SECTION6.items())
    # the same set given to a scenario reaches every law's loop by the keys it has
    sc = quick_scenario(1.0).with_params(**PAPER_SECTION6)
    assert build_loop("alos", path, sc.block_params("alos")).params["k4"] == PAPER_SECTION6["k4"]


@pytest.mark.parametrize("law", ["ft-eso-los", "eso-los", "alos", "ilos", "los-true-beta"])
def test_the_limits_on_defaults_are_the_fair_comparisons_tuned_gains(law):
    """The limits-on loop's guidance gains are those the fair comparison stored (its ``gains``, computed by the
    tuner), rebuilt from the stored dimensionless point by the law's record at the regime's speed."""
    import json

    from amsv_blocks.analysis.studies import fair_protocol as fp
    from amsv_blocks.parameter_sets import TUNED_GAINS_FILE, TUNED_REGIME, TUNED_SPEED_MPS, tuned_params

    assert TUNED_GAINS_FILE == fp.GAINS_FILE.resolve() and fp.regime_scenario(TUNED_REGIME).u_cruise == TUNED_SPEED_MPS
    stored = json.loads(TUNED_GAINS_FILE.read_text())["regimes"][TUNED_REGIME][law]["gains"]
    got = tuned_params(law)
    assert set(got) == set(stored)
    for key, value in stored.items():
        assert got[key] == pytest.approx(value, rel=1e-12)
    loop = build_loop(law, quick_scenario(1.0).path(), actuator_limits=True)
    for key, value in stored.items():
        assert loop.params[key] == pytest.approx(value, rel=1e-12)
    # without the limits the blocks' own defaults stay
    free = build_loop(law, quick_scenario(1.0).path())
    assert any(free.params[key] != pytest.approx(value) for key, value in stored.items())


def test_tuned_gains_follow_the_cruise_speed_and_skip_a_law_the_tuning_lacks():
    from amsv_blocks import ilos
    from amsv_blocks.guidance import GuidanceLaw
    from amsv_blocks.parameter_sets import tuned_params

    # ILOS's integral gain is U / (4 zeta^2): twice the speed, twice the gain; the look-ahead stays
    slow, fast = tuned_params("ilos", 1.5), tuned_params("ilos", 3.0)
    assert fast["sigma_ilos"] == pytest.approx(2.0 * slow["sigma_ilos"]) and fast["Delta_ilos"] == slow["Delta_ilos"]
    assert tuned_params(dataclasses.replace(ilos.ILOS, name="my-ilos")) == {}  # not in the stored tuning
    assert isinstance(ilos.ILOS, GuidanceLaw)
    for bad in (0.0, -1.0, float("nan"), True, "2"):
        with pytest.raises(ValueError, match="speed"):
            tuned_params("ilos", bad)


@pytest.mark.parametrize("law", ["alos", "ilos"])
def test_the_shipped_feasible_scenario_keeps_the_path_with_the_defaults(law):
    """The realistic configuration as shipped (limits on, 2.25 m/s, H1/3 = 3.8 m, the file's 0.05 s step):
    at their block defaults ALOS and ILOS drifted 24-25 m RMS off the path; with the tuned defaults every law
    keeps within the fair comparison's 1.8-2.1 m (its held-out RMS, ``docs/fair_comparison.md``)."""
    from importlib.resources import files

    from amsv_blocks.app.case import plan_route, run_case
    from amsv_blocks.app.scenario_file import load_scenario
    from amsv_blocks.systems.metrics import run_metrics

    sf = load_scenario(files("amsv_blocks") / "data" / "scenarios" / "feasible.toml")
    sf = dataclasses.replace(sf, scenario=dataclasses.replace(sf.scenario, guidance=law))
    route = plan_route(sf)
    res = run_case(sf, route)
    m = run_metrics(res, path=route.path, steady_start_s=sf.scenario.steady_start_s)
    assert m["ye_rms_m"] < 2.5 and m["ye_max_m"] < 8.0
