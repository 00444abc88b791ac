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
    from amsv_blocks.parameter_sets import ACTUATOR_PARAMS

    sc = dataclasses.replace(quick_scenario(1.0), actuator_limits=True, u_cruise=2.25)
    _res, theirs = _spied_run(monkeypatch, law, sc)
    mine = build_loop(law, sc.path(), actuator_limits=True)
    _same_loop(mine, theirs)
    if law == "ft-eso-los":
        assert mine.params["Delta"] == ACTUATOR_PARAMS["Delta"]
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
