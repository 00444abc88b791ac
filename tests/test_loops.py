"""Closed loops: wiring, what the three loops share, short runs, determinism."""

import dataclasses
import math

import control as ct
import numpy as np
import pytest

from amsv_blocks.simulate import SimulationDiverged, simulate
from amsv_blocks.systems.loops import COMMON_BLOCKS, EXTERNAL_INPUTS, GUIDANCE_BLOCKS, GUIDANCE_LAWS, build_loop
from amsv_blocks.systems.run import input_signals, run_scenario, scenario_initial_state
from amsv_blocks.systems.scenario import PAPER_SCENARIO

STRAIGHT = ((0.0, 0.0, 0.0, 0.0), (3000.0, 0.0, 0.0, 0.0))
# Spiral (peak curvature 4.9e-3 1/m) - straight - spiral, 3.1 km.
CURVED = ((0.0, 0.0, 0.0, 0.0), (3000.0, 800.0, math.radians(30.0), 0.0))
# Baselines with a shorter look-ahead so that a 400 s run shows convergence;
# gamma = 1 / (2 Delta^2) keeps the ALOS damping of the block's default.
SHORT_BASELINES = dict(Delta_alos=150.0, gamma_alos=1.0 / (2 * 150.0**2), Delta_ilos=150.0)


def _scenario(poses, t_final, **kw):
    return dataclasses.replace(PAPER_SCENARIO, poses=poses, t_final_s=t_final, steady_start_s=t_final / 2, **kw)


def _connections(loop):
    """Set of ``(dest_block.input, src_block.output)`` read from the connect map."""
    ins, outs = [], []
    for sub in loop.syslist:
        ins += [f"{sub.name}.{lab}" for lab in sub.input_labels]
        outs += [f"{sub.name}.{lab}" for lab in sub.output_labels]
    C = np.asarray(loop.connect_map)
    return {(ins[i], outs[j]) for i, j in zip(*np.nonzero(C))}


def _rename_guidance(pairs, guidance):
    names = set(GUIDANCE_BLOCKS[guidance])
    def ren(sig):
        block, lab = sig.split(".", 1)
        return f"GUIDANCE.{lab}" if block in names else sig
    return {(ren(a), ren(b)) for a, b in pairs}


@pytest.fixture(scope="module")
def loops():
    path = PAPER_SCENARIO.path()
    return {g: build_loop(g, path, PAPER_SCENARIO.block_params(g)) for g in GUIDANCE_LAWS}


@pytest.mark.parametrize("guidance", GUIDANCE_LAWS)
def test_interface_and_blocks(loops, guidance):
    loop = loops[guidance]
    assert list(loop.input_labels) == [name for name, _ in EXTERNAL_INPUTS]
    for name in ("x", "y", "psi", "y_e", "x_e", "beta", "beta_hat", "psi_los", "psi_d", "tau_u", "tau_r",
                 "tau1_hat", "tau3_hat", "tau_w[0]", "tau_w[2]"):  # fmt: skip
        assert name in loop.output_labels, name
    assert {s.name for s in loop.syslist} == set(COMMON_BLOCKS) | set(GUIDANCE_BLOCKS[guidance])
    # interconnect pushes the union of the blocks' parameters to every block:
    # a key shared by several blocks must carry one value, or one would be
    # silently overridden at simulation time.
    seen = {}
    for sub in loop.syslist:
        for key, value in sub.params.items():
            assert seen.setdefault(key, value) == value, key
    # Every block input is driven by exactly one signal (nothing left open).
    n_external = np.asarray(loop.input_map).sum(axis=1)
    n_internal = np.asarray(loop.connect_map).sum(axis=1)
    assert np.all(n_external + n_internal == 1)


def test_alos_and_ilos_share_everything_but_guidance(loops):
    a, i, f = loops["alos"], loops["ilos"], loops["ft-eso-los"]
    common = set(COMMON_BLOCKS)
    for other in (i, f):
        subs_a = {s.name: s for s in a.syslist}
        subs_o = {s.name: s for s in other.syslist}
        for name in common:
            sa, so = subs_a[name], subs_o[name]
            assert type(sa) is type(so)
            assert sa.params == so.params, name
            assert list(sa.state_labels) == list(so.state_labels), name
            assert list(sa.input_labels) == list(so.input_labels), name
    # ALOS and ILOS: the same wiring once the guidance block is renamed.
    assert _rename_guidance(_connections(a), "alos") == _rename_guidance(_connections(i), "ilos")
    # Same initial state outside the guidance block, same sea.
    x_a, x_i = scenario_initial_state(a, PAPER_SCENARIO), scenario_initial_state(i, PAPER_SCENARIO)
    assert x_a == x_i
    T = np.arange(0, 20.0, 0.05)
    u1, u2 = input_signals(PAPER_SCENARIO, T, 3), input_signals(PAPER_SCENARIO, T, 3)
    assert all(np.array_equal(u1[k], u2[k]) for k in u1)


def test_unknown_parameter_and_law_rejected():
    path = PAPER_SCENARIO.path()
    with pytest.raises(ValueError, match="Delta_alos"):
        build_loop("ilos", path, {"Delta_alos": 100.0})
    with pytest.raises(ValueError, match="guidance"):
        build_loop("pid", path)
    with pytest.raises(ValueError, match="rho1"):
        build_loop("ft-eso-los", path, {"rho1": 1.5})


@pytest.mark.parametrize("guidance", GUIDANCE_LAWS)
@pytest.mark.parametrize("poses", [STRAIGHT, CURVED], ids=["straight", "curved"])
def test_short_run_bounded_and_converges(guidance, poses):
    sc = _scenario(poses, 400.0).with_params(**SHORT_BASELINES)
    res = run_scenario(guidance, sc)
    ye = res["y_e"]
    assert np.all(np.isfinite(ye))
    assert np.max(np.abs(ye)) <= 1.1 * abs(sc.y_e0_m)  # bounded by the initial offset
    tail = res.t >= 320.0
    limit = 1.0 if guidance == "ft-eso-los" else 3.0
    assert np.max(np.abs(ye[tail])) < limit  # converged to the path (waves keep it moving)
    assert np.max(np.abs(res["x_e"][tail])) < limit
    # The speed loop holds the cruise speed.
    assert np.max(np.abs(res["u"][tail] - sc.u_cruise)) < 0.1


def test_same_seed_same_result_other_seed_differs():
    sc = _scenario(CURVED, 20.0)
    r1, r2 = run_scenario("ft-eso-los", sc), run_scenario("ft-eso-los", sc)
    for name in r1.signals:
        assert np.array_equal(r1[name], r2[name]), name
    r3 = run_scenario("ft-eso-los", sc, seed=sc.seed + 1)
    assert not np.array_equal(r1["tau_w[1]"], r3["tau_w[1]"])


def test_divergence_names_time_and_signal():
    sc = dataclasses.replace(_scenario(STRAIGHT, 10.0), ye_guard_m=20.0)
    with pytest.raises(SimulationDiverged, match="y_e") as info:
        run_scenario("alos", sc)
    assert info.value.time == 0.0 and info.value.signal == "y_e"
    assert any("alos" in note for note in getattr(info.value, "__notes__", []))


def test_simulate_agrees_with_input_output_response_on_the_loop():
    # A calm sea (noise zero) so both integrators see the same smooth inputs;
    # the first 4 s of the FT loop, reference solution by RK45 at tight tolerance.
    sc = _scenario(CURVED, 4.0)
    loop = build_loop("ft-eso-los", sc.path(), sc.block_params("ft-eso-los"))
    T = np.arange(0.0, 4.0 + 1e-9, 0.01)
    U = {name: np.zeros_like(T) for name, _ in EXTERNAL_INPUTS}
    U["u_ref"] = np.full_like(T, sc.u_cruise)
    X0 = scenario_initial_state(loop, sc)
    ours = simulate(loop, T, U=U, X0=X0)
    x0 = np.zeros(loop.nstates)
    for k, v in X0.items():
        x0[list(loop.state_labels).index(k.replace(".", "_"))] = v
    Uarr = np.vstack([U[name] for name, _ in EXTERNAL_INPUTS])
    ref = ct.input_output_response(loop, T, Uarr, x0, solve_ivp_method="RK45",
                                   solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-9})  # fmt: skip
    # beta_hat: the ESO's sig^0.9 correction is not smooth at e1 = 0, where
    # RK4 loses its order (so do the FGO sig^0.9 and the surge sgn terms);
    # 1e-4 rad is 0.006 deg, 3e-5 m/s of a 3 m/s surge.
    for name, tol in (("y_e", 1e-5), ("psi", 1e-6), ("beta_hat", 1e-4), ("u", 3e-5)):
        err = np.max(np.abs(ours.outputs[name] - ref.outputs[name]))
        assert err < tol, (name, err)


def test_make_tables_quick_writes_the_contracted_json(tmp_path):
    import json

    from amsv_blocks.analysis.tables import make_tables

    res = make_tables(tmp_path, quick=True)
    data = json.loads((tmp_path / "tables.json").read_text())
    assert set(data["guidance"]) == {"ft-eso-los", "alos", "ilos"}
    for row in data["guidance"].values():
        assert set(row) == {"settling_time_s", "overshoot_pct", "ye_max_m", "ye_rms_m", "xe_max_m", "xe_rms_m"}
    assert set(data["mass"]) == {"5/6", "1", "7/6"}
    for row in data["mass"].values():
        assert set(row) == {"cte_max_m", "cte_rms_m"}
    # Table 3's m row is the same run as Table 2's FT row.
    assert data["mass"]["1"]["cte_max_m"] == data["guidance"]["ft-eso-los"]["ye_max_m"]
    for f in res["files"]:
        assert (tmp_path / f.split("/")[-1]).stat().st_size > 0
    assert "| settling time (s) |" in res["markdown"]
    assert all(tm["rtf"] > 0 for k, tm in res["timings"].items() if isinstance(tm, dict))


def test_step_check_comparison_rules():
    from amsv_blocks.analysis.step_check import compare_tables

    coarse = {"guidance": {"g": {"settling_time_s": None, "ye_max_m": 0.50, "xe_max_m": 1.7e-4, "overshoot_pct": 2.0}},
              "mass": {"1": {"cte_rms_m": 0.2}}}  # fmt: skip
    fine = {"guidance": {"g": {"settling_time_s": None, "ye_max_m": 0.51, "xe_max_m": 0.7e-4, "overshoot_pct": 2.2}},
            "mass": {"1": {"cte_rms_m": 0.2}}}  # fmt: skip
    rows = {r["label"]: r for r in compare_tables(coarse, fine)}
    assert rows["g.settling_time_s"]["ok"] and rows["g.settling_time_s"]["rel_change"] == 0.0
    assert rows["g.ye_max_m"]["rel_change"] == pytest.approx(0.01 / 0.51)
    assert rows["g.xe_max_m"]["below_floor"] and rows["g.xe_max_m"]["ok"]  # sub-millimetre
    assert not rows["g.overshoot_pct"]["ok"]  # 9 % change, not a length
    assert rows["mass 1.cte_rms_m"]["ok"]
    fine["guidance"]["g"]["settling_time_s"] = 40.0
    assert not {r["label"]: r for r in compare_tables(coarse, fine)}["g.settling_time_s"]["ok"]


def test_mass_scale_reaches_the_plant_only():
    path = PAPER_SCENARIO.path()
    loop = build_loop("ft-eso-los", path, {**PAPER_SCENARIO.block_params("ft-eso-los"), "mass_scale": 7 / 6})
    nominal = build_loop("ft-eso-los", path, PAPER_SCENARIO.block_params("ft-eso-los"))
    subs, subs_n = {s.name: s for s in loop.syslist}, {s.name: s for s in nominal.syslist}
    assert subs["vessel"].params["mass_scale"] == pytest.approx(7 / 6)
    for name in ("fgo", "surge", "heading"):
        assert subs[name].params == subs_n[name].params  # controllers keep the nominal model
        assert "mass_scale" not in subs[name].params


@pytest.mark.parametrize("guidance", GUIDANCE_LAWS)
def test_rate_feedforward_option_feeds_the_path_tangent_rate(guidance):
    path = PAPER_SCENARIO.path()
    loop = build_loop(guidance, path, PAPER_SCENARIO.block_params(guidance), rate_feedforward=True)
    pairs = _connections(loop)
    assert ("psi_filter.psi_rate_ff", "reference.gamma_p_dot") in pairs
    plain = _connections(build_loop(guidance, path, PAPER_SCENARIO.block_params(guidance)))
    assert pairs - plain == {("psi_filter.psi_rate_ff", "reference.gamma_p_dot")}
