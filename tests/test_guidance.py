"""Guidance laws as plug-ins: the records, the registry, ``check_guidance`` and a user's own law.

The shipped laws' loops are compared with a snapshot taken from the code path before the
records (parallel dicts in ``systems/wiring.py``): the same blocks, signals, states and, on a
short run, the same trajectory bit for bit. A law written here, outside the package, runs
through ``build_loop``, ``run_scenario`` and the fair protocol.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from amsv_blocks._factory import BlockSpec, make_block
from amsv_blocks.guidance import (
    DAMPING,
    KINDS,
    LOOKAHEAD,
    LOOP_SIGNALS,
    SHIPPED_LAWS,
    Capture,
    Gain,
    GuidanceBlock,
    GuidanceLaw,
    check_guidance,
    guidance_law,
    guidance_laws,
    laws_of_kind,
    register_law,
    unregister_law,
)
from amsv_blocks.utils import check_positive, wrap_s

DATA = pathlib.Path(__file__).resolve().parent / "data" / "guidance_loops.json"

# ----------------------------------------------------------------------------------------------
# a user's law, written here as a user writes it: a LOS with a fixed look-ahead and a first-order
# crab filter on the cross-track error
# ----------------------------------------------------------------------------------------------

CRAB_DEFAULTS = {"Delta_cr": 76.2, "T_cr": 200.0}


def _crab_validate(p):
    for key in CRAB_DEFAULTS:
        p[key] = check_positive(key, p[key])
    return p


def _crab_update(t, x, u, Delta_cr, T_cr):
    return (math.atan(u[0] / Delta_cr) / T_cr,)


def _crab_output(t, x, u, Delta_cr, T_cr):
    return (wrap_s(u[1] - math.atan(u[0] / Delta_cr) - x[0]), x[0])


CRAB_SPEC = BlockSpec(name="crab", states=("c",), inputs=("y_e", "gamma_p"), outputs=("psi_los", "beta_hat"),
                      defaults=CRAB_DEFAULTS, update=_crab_update, output=_crab_output,
                      feedthrough={"psi_los": ("y_e", "gamma_p")}, validate=_crab_validate)


def crab_block(params=None, name="crab"):
    return make_block(CRAB_SPEC, params, name)


def crab_gains(z, speed, length):
    delta = z["delta"] * length
    return {"Delta_cr": delta, "T_cr": 4.0 * z["zeta"] ** 2 * delta / speed}


CRAB = GuidanceLaw(
    name="test-crab",
    blocks={"crab": GuidanceBlock(crab_block, CRAB_DEFAULTS)},
    connections=(("crab.y_e", "reference.y_e"), ("crab.gamma_p", "reference.gamma_p")),
    psi_los="crab.psi_los",
    beta_hat="crab.beta_hat",
    gains=(LOOKAHEAD, DAMPING),
    block_gains=crab_gains,
)


@pytest.fixture
def registered():
    register_law(CRAB, replace=True)
    yield CRAB
    unregister_law(CRAB.name)


# ----------------------------------------------------------------------------------------------
# the registry and the shipped records
# ----------------------------------------------------------------------------------------------


def test_shipped_records_check_and_are_found_by_name():
    from amsv_blocks.systems.loops import GUIDANCE_LAWS

    assert GUIDANCE_LAWS == tuple(SHIPPED_LAWS) == guidance_laws()[: len(SHIPPED_LAWS)]
    for name in GUIDANCE_LAWS:
        law = guidance_law(name)
        check_guidance(law)
        assert law.name == name and guidance_law(law) is law
    assert laws_of_kind("paper", "baseline") == ("ft-eso-los", "alos", "ilos")
    assert laws_of_kind("oracle") == ("los-true-beta",)


def test_unknown_law_lists_the_registered_ones():
    with pytest.raises(ValueError, match=r"guidance must be one of \('ft-eso-los'.*got 'nope'"):
        guidance_law("nope")
    from amsv_blocks.systems import quick_scenario

    with pytest.raises(ValueError, match="Scenario.guidance = .nope.: must be one of .ft-eso-los."):
        quick_scenario(guidance="nope")


def test_register_law_refuses_a_shipped_name_and_a_taken_one(registered):
    with pytest.raises(ValueError, match="'alos' is a shipped law"):
        register_law(dataclasses.replace(CRAB, name="alos"))
    other = dataclasses.replace(CRAB, doc="another record")
    with pytest.raises(ValueError, match="registered already; pass replace=True"):
        register_law(other)
    assert register_law(CRAB) is CRAB  # the same record again: nothing to do
    assert guidance_laws()[-1] == CRAB.name
    with pytest.raises(ValueError, match="is a shipped law"):
        unregister_law("ilos")


def test_the_registry_agrees_with_the_loops_build_loop_builds():
    """Every shipped law's loop, with and without the options, is the one the old tables built.

    ``tests/data/guidance_loops.json`` was written by the code path before the records
    (the parallel dicts of ``systems/wiring.py``): blocks, inputs, outputs, states and a
    20 s python-backend run sampled every 2 s, compared bit for bit.
    """
    from amsv_blocks.systems import build_loop, quick_scenario
    from amsv_blocks.systems.run import run_scenario

    stored = json.loads(DATA.read_text())
    cases = stored["cases"]
    for key, want in stored["loops"].items():
        law, case = key.split("/")
        sc = quick_scenario(t_final_s=20.0, **cases[case])
        loop = build_loop(law, sc.path(), sc.block_params(law), **sc.loop_options())
        rec = guidance_law(law)
        names = [s.name for s in loop.syslist]
        assert names == want["blocks"], key
        assert names[: len(rec.blocks)] == list(rec.blocks)
        assert list(loop.input_labels) == want["inputs"], key
        assert list(loop.output_labels) == want["outputs"], key
        assert list(loop.state_labels) == want["states"], key
        if case != "plain":
            continue  # the trajectories: one run per law keeps the test short
        res = run_scenario(law, sc, backend="python")
        for sig, values in want["signals"].items():
            assert np.asarray(res.signals[sig])[::40].tolist() == values, (key, sig)


def test_the_records_say_what_the_loop_wires():
    """Each law's psi_los, beta_hat and connections are the loop's (read back from its connect map)."""
    from amsv_blocks.systems import PAPER_SCENARIO, build_loop

    path = PAPER_SCENARIO.path()
    for name in guidance_laws():
        rec = guidance_law(name)
        loop = build_loop(name, path, PAPER_SCENARIO.block_params(name))
        ins, outs = [], []
        for sub in loop.syslist:
            ins += [f"{sub.name}.{lab}" for lab in sub.input_labels]
            outs += [f"{sub.name}.{lab}" for lab in sub.output_labels]
        pairs = {(ins[i], outs[j]) for i, j in zip(*np.nonzero(np.asarray(loop.connect_map)))}
        assert set(map(tuple, rec.connections)) <= pairs
        assert ("psi_filter.psi_los", rec.psi_los) in pairs
        assert {("reference.beta_hat", rec.beta_hat), ("fgo.beta_hat", rec.beta_hat)} <= pairs
        assert loop.output_labels[-2 - len(rec.outputs):] == ["psi_los", "beta_hat"] + [n for n, _s in rec.outputs]


# ----------------------------------------------------------------------------------------------
# check_guidance
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("change, message", [
    ({"name": "a+b"}, "name must be letters"),
    ({"name": ""}, "name must be letters"),
    ({"kind": "shipped"}, "kind must be one of"),
    ({"blocks": {}}, "blocks must be a non-empty mapping"),
    ({"blocks": {"vessel": GuidanceBlock(crab_block, CRAB_DEFAULTS)}}, "takes the name of a shared block"),
    ({"blocks": {"crab": (crab_block, CRAB_DEFAULTS)}}, r"blocks\['crab'\] must be a GuidanceBlock"),
    ({"blocks": {"crab": GuidanceBlock(None, CRAB_DEFAULTS)}}, "factory must be callable"),
    ({"blocks": {"crab": GuidanceBlock(crab_block, {"Delta_cr": 1.0, "T_x": 2.0})}}, r"key\(s\) \['T_x'\]"),
    ({"blocks": {"crab": GuidanceBlock(crab_block, CRAB_DEFAULTS, {"anti_windup": True})}}, "failed with its defaults"),
    ({"connections": (("crab.y_e", "reference.y_e"),)}, r"leave input\(s\) \['crab.gamma_p'\] unconnected"),
    ({"connections": (("crab.y_e", "reference.y_e"), ("crab.gamma_p", "reference.gamma"))},
     "not a signal of the loop's 'reference' block"),
    ({"connections": (("crab.y_e", "reference.y_e"), ("crab.gamma_p", "fgo.tau3_hat"))}, "no block 'fgo'"),
    ({"connections": (("crab.y_e", "reference.y_e"), ("crab.y_e", "reference.x_e"))}, "second time"),
    ({"connections": (("crab.y_e", "reference.y_e"), ("crab.U", "vessel.U"))}, "no input of 'crab'"),
    ({"connections": (("crab.y_e", "reference.y_e"), ("crab.gamma_p",))}, "must be a \\(destination, source\\)"),
    ({"psi_los": "reference.gamma_p"}, "psi_los must be an output of a block of the law"),
    ({"psi_los": "crab.psi"}, "does not give"),
    ({"beta_hat": "vessel.beta"}, r"output\(s\) \['crab.beta_hat'\] read by nothing"),
    ({"outputs": (("psi_los", "crab.beta_hat"),)}, "bad or repeated output name"),
    ({"gains": (LOOKAHEAD, LOOKAHEAD)}, "must be a new identifier"),
    ({"gains": (Gain("delta", 2.0, 1.0, 1.5),)}, "needs 0 < low < high"),
    ({"gains": (Gain("delta", 0.1, 10.0, 20.0),)}, r"nominal must lie in \[0.1, 10.0\]"),
    ({"gains": (Gain("delta", 0.1, math.inf, 1.0),)}, "must be finite"),
    ({"gains": (Gain("delta", "0.1", 10.0, 1.0),)}, "must be a number"),
    ({"block_gains": None}, "block_gains must be a function"),
    ({"block_gains": lambda z, s, L: {"Delta_alos": 1.0}}, r"returns key\(s\) \['Delta_alos'\]"),
    ({"block_gains": lambda z, s, L: {"Delta_cr": math.nan}}, "must be finite"),
    ({"block_gains": lambda z, s, L: {"Delta_cr": z["nope"]}}, "failed at the nominal gains"),
    ({"gains": ()}, "is given but the law has no gains"),
    ({"capture": Capture("Delta_cr", "Delta_cr", "T_cr")}, "three distinct keys"),
    ({"capture": ("Delta_cr",)}, "capture must be a Capture"),
])  # fmt: skip
def test_check_guidance_names_the_bad_field(change, message):
    with pytest.raises(ValueError, match=message):
        check_guidance(dataclasses.replace(CRAB, **change))


def test_check_guidance_refuses_what_is_no_record():
    with pytest.raises(ValueError, match="must be a GuidanceLaw record, got dict"):
        check_guidance({"name": "x"})
    from amsv_blocks.systems import PAPER_SCENARIO, build_loop

    with pytest.raises(ValueError, match="guidance must be one of"):
        build_loop(42, PAPER_SCENARIO.path())


_number = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 5), st.just("1"), st.none())


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(low=_number, high=_number, nominal=_number)
def test_check_guidance_gain_boxes(low, high, nominal):
    """A box is accepted exactly when 0 < low < high < inf with the nominal inside; else the message names it."""
    law = dataclasses.replace(CRAB, gains=(Gain("delta", low, high, nominal), DAMPING))
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (low, high, nominal))
    ok = numeric and all(math.isfinite(v) for v in (low, high, nominal)) and 0 < low < high and low <= nominal <= high
    if ok:
        check_guidance(law)
    else:
        with pytest.raises(ValueError, match=r"GuidanceLaw 'test-crab': gains\[0\]"):
            check_guidance(law)


@settings(max_examples=60, deadline=None)
@given(name=st.text(min_size=0, max_size=12))
def test_check_guidance_names(name):
    """A law's name is letters, digits, '_' and '-', not starting with either of the two."""
    law = dataclasses.replace(CRAB, name=name)
    good = bool(name) and name[0].isascii() and name[0].isalnum() and all(
        c.isascii() and (c.isalnum() or c in "_-") for c in name)
    if good:
        check_guidance(law)
    else:
        with pytest.raises(ValueError, match="GuidanceLaw name must be"):
            check_guidance(law)


@settings(max_examples=40, deadline=None)
@given(src=st.sampled_from([f"{b}.{s}" for b, sigs in LOOP_SIGNALS.items() for s in sigs]
                           + ["reference.nope", "vessel.tau_u", "heading.s_psi", "waves.tau_w[0]", "crab.c",
                              "noblock", "a.b.c"]))
def test_check_guidance_sources(src):
    """A law may read exactly the loop's shared signals of LOOP_SIGNALS (and its own blocks' outputs)."""
    law = dataclasses.replace(CRAB, connections=(("crab.y_e", src), ("crab.gamma_p", "reference.gamma_p")))
    block, _, sig = src.partition(".")
    if sig in LOOP_SIGNALS.get(block, ()):
        check_guidance(law)
    else:
        with pytest.raises(ValueError, match=r"connections\[0\]"):
            check_guidance(law)


def test_kinds_are_the_protocols_order():
    from amsv_blocks.analysis.studies import fair_protocol as fp

    assert set(KINDS) == {guidance_law(n).kind for n in guidance_laws()} | {"user"}
    assert fp.LAWS == ("ft-eso-los", "eso-los", "alos", "ilos", "los-true-beta")
    assert fp.ORACLE == "los-true-beta"
    assert {law: c.lookahead for law, c in fp.LINEAR_LAWS.items()} == {
        "eso-los": "Delta_lin", "alos": "Delta_alos", "ilos": "Delta_ilos", "los-true-beta": "Delta_lin"}


# ----------------------------------------------------------------------------------------------
# a user's law through the package, unchanged
# ----------------------------------------------------------------------------------------------


def test_user_law_builds_from_the_record_or_its_name(registered):
    from amsv_blocks.systems import PAPER_SCENARIO, build_loop
    from amsv_blocks.systems.loops import loop_param_keys

    path = PAPER_SCENARIO.path()
    by_record = build_loop(CRAB, path, {"Delta_cr": 50.0})
    by_name = build_loop("test-crab", path, {"Delta_cr": 50.0})
    assert by_record.name == by_name.name == "loop_test-crab"
    assert [s.name for s in by_record.syslist][0] == "crab"
    assert list(by_record.output_labels) == list(by_name.output_labels)
    assert by_record.output_labels[-2:] == ["psi_los", "beta_hat"]
    assert loop_param_keys(CRAB)["crab"] == set(CRAB_DEFAULTS)
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['Delta_lin'\]"):
        build_loop(CRAB, path, {"Delta_lin": 50.0})
    with pytest.raises(ValueError, match="'T_cr' must be > 0"):
        build_loop(CRAB, path, {"T_cr": -1.0})
    clash = dataclasses.replace(CRAB, blocks={"fgo": GuidanceBlock(crab_block, CRAB_DEFAULTS)},
                                connections=(("fgo.y_e", "reference.y_e"), ("fgo.gamma_p", "reference.gamma_p")),
                                psi_los="fgo.psi_los", beta_hat="fgo.beta_hat")
    with pytest.raises(ValueError, match=r"block name\(s\) \['fgo'\] are blocks of the loop"):
        build_loop(clash, path)


def test_user_law_runs_through_the_scenario_and_the_runner(registered):
    """run_scenario by name, with Scenario.params holding the law's keys; it steers towards the path."""
    from amsv_blocks.systems import quick_scenario
    from amsv_blocks.systems.run import run_scenario

    sc = quick_scenario(t_final_s=40.0, guidance="test-crab").with_params(Delta_cr=60.0, T_cr=150.0)
    res = run_scenario(scenario=sc, backend="python")
    assert res.guidance == "test-crab"
    ye = np.asarray(res.signals["y_e"])
    assert np.all(np.isfinite(ye)) and abs(ye[-1]) < 0.5 * abs(ye[0])
    c = np.asarray(res.signals["beta_hat"])  # the crab state is the loop's beta_hat
    np.testing.assert_array_equal(c, np.asarray(res.signals["crab_c"]))


def test_a_record_written_outside_the_package_is_the_shipped_law_bit_for_bit():
    """The library's ESO and linear LOS blocks declared in a record here give eso-los's run exactly."""
    from amsv_blocks import eso, linear_los
    from amsv_blocks.systems import quick_scenario
    from amsv_blocks.systems.run import run_scenario

    mine = GuidanceLaw(
        name="my-eso-los",
        blocks={"eso": GuidanceBlock(eso.eso_block, eso.DEFAULT_PARAMS),
                "linear_los": GuidanceBlock(linear_los.linear_los_block, linear_los.DEFAULT_PARAMS)},
        connections=eso.ESO_CONNECTIONS + (("linear_los.y_e", "reference.y_e"),
                                           ("linear_los.gamma_p", "reference.gamma_p"),
                                           ("linear_los.beta_hat", "eso.beta_hat")),
        psi_los="linear_los.psi_los", beta_hat="eso.beta_hat", outputs=(("ye_hat", "eso.ye_hat"),))
    register_law(mine)
    try:
        sc = quick_scenario(t_final_s=30.0)
        a = run_scenario("my-eso-los", sc, backend="python")
        b = run_scenario("eso-los", sc, backend="python")
    finally:
        unregister_law("my-eso-los")
    for sig in ("y_e", "psi", "beta_hat", "tau_r", "ye_hat"):
        np.testing.assert_array_equal(a.signals[sig], b.signals[sig])


def test_user_law_through_the_fair_protocol(registered):
    """The protocol's functions take the user's law: its gain space, its block gains, the one-call scoring."""
    from amsv_blocks.analysis.studies import fair_campaign as fc
    from amsv_blocks.analysis.studies import fair_protocol as fp

    space = fp.gain_space("test-crab")
    assert space.names == ("delta", "zeta") and space.lower == (0.1, 0.1)
    assert fp.law_available("test-crab") == "" and "no guidance law" in fp.law_available("other")
    g = fp.block_gains(CRAB, "feasible", {"delta": 0.5, "zeta": 0.6})
    assert g == pytest.approx({"Delta_cr": 38.1, "T_cr": 4 * 0.36 * 38.1 / 2.25})
    assert fp.variants(["test-crab"]) == ["test-crab"]  # no capture option in the record
    with pytest.raises(ValueError, match="capture option"):
        fp.capture_params("test-crab", g)
    out = fc.score_law(CRAB, "feasible", budget=8, grid_size=4, train_seeds=(1001,), heldout_seeds=(2001,),
                       t_final=20.0, capture=False)
    assert out["law"] == "test-crab" and out["tuned"]["n_evaluations"] == 8
    assert set(out["tuned"]["gains"]) == {"Delta_cr", "T_cr"}
    assert fp.block_gains(CRAB, "feasible", out["tuned"]["dimensionless"]) == out["tuned"]["gains"]
    runs = out["runs"]
    assert list(runs["variant"]) == ["test-crab"] and list(runs["kind"]) == ["tracking"]
    assert out["summary"]["test-crab"]["tracking"]["n"] == 1
    assert "| test-crab |" in out["table"]


def test_user_law_runs_through_run_many(registered):
    """run_many takes the record or its name: one batch on the compiled kernel, as two runs alone."""
    from amsv_blocks.systems import RunSpec, quick_scenario, run_many

    sc = quick_scenario(t_final_s=30.0, guidance="test-crab")
    gains = {"Delta_cr": 60.0, "T_cr": 150.0}
    specs = [RunSpec(law=CRAB, scenario=sc, overrides=gains, seed=3),
             RunSpec(law="test-crab", scenario=sc, overrides=gains, seed=4)]
    batched = run_many(specs)
    alone = [run_many([s], batch=False)[0] for s in specs]
    for a, b in zip(batched, alone):
        np.testing.assert_array_equal(a.signals["y_e"], b.signals["y_e"])
    assert not np.array_equal(batched[0].signals["y_e"], batched[1].signals["y_e"])  # two seas
