"""Closed loops: wiring, what the three loops share, short runs, determinism."""

import dataclasses
import math
import re
from pathlib import Path

import control as ct
import numpy as np
import pytest

from amsv_blocks.simulate import SimulationDiverged, simulate
from amsv_blocks.guidance import guidance_law
from amsv_blocks.systems.loops import COMMON_BLOCKS, EXTERNAL_INPUTS, GUIDANCE_LAWS, build_loop
from amsv_blocks.systems.run import run_scenario
from amsv_blocks.systems.start import input_signals, scenario_initial_state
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
    names = set(guidance_law(guidance).blocks)
    def ren(sig):
        block, lab = sig.split(".", 1)
        return f"GUIDANCE.{lab}" if block in names else sig
    return {(ren(a), ren(b)) for a, b in pairs}


@pytest.fixture(scope="module")
def loops():
    path = PAPER_SCENARIO.path()
    return {g: build_loop(g, path, PAPER_SCENARIO.block_params(g)) for g in GUIDANCE_LAWS}


def _same(a, b):
    """Equal values; arrays (the reference block's path data) element by element."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(a, b)
    return a == b


def _same_params(p, q):
    return p.keys() == q.keys() and all(_same(p[k], q[k]) for k in p)


@pytest.mark.parametrize("guidance", GUIDANCE_LAWS)
def test_interface_and_blocks(loops, guidance):
    loop = loops[guidance]
    assert list(loop.input_labels) == [name for name, _ in EXTERNAL_INPUTS]
    for name in ("x", "y", "psi", "y_e", "x_e", "beta", "beta_hat", "psi_los", "psi_d", "tau_u", "tau_r",
                 "tau1_hat", "tau3_hat", "tau_w[0]", "tau_w[2]"):  # fmt: skip
        assert name in loop.output_labels, name
    assert {s.name for s in loop.syslist} == set(COMMON_BLOCKS) | set(guidance_law(guidance).blocks)
    # interconnect pushes the union of the blocks' parameters to every block:
    # a key shared by several blocks must carry one value, or one would be
    # silently overridden at simulation time.
    seen = {}
    for sub in loop.syslist:
        for key, value in sub.params.items():
            assert _same(seen.setdefault(key, value), value), key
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
            assert _same_params(sa.params, so.params), name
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
    # A 2 m/s cross current against a 3 m/s ship: ALOS's crab estimate adapts slowly, so the
    # ship is set past a 20 m guard from a 10 m start (about 5 m/2 m/s after the start).
    sc = dataclasses.replace(_scenario(STRAIGHT, 60.0), ye_guard_m=20.0, y_e0_m=10.0, current_speed=2.0,
                             current_dir=math.pi / 2)
    with pytest.raises(SimulationDiverged, match="y_e") as info:
        run_scenario("alos", sc)
    assert 2.5 < info.value.time < 10.0 and info.value.signal == "y_e" and abs(info.value.value) > 20.0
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

    from amsv_blocks.analysis.studies.tables import make_tables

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
    from amsv_blocks.analysis.studies.step_check import compare_tables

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
        assert _same_params(subs[name].params, subs_n[name].params)  # controllers keep the nominal model
        assert "mass_scale" not in subs[name].params


@pytest.mark.parametrize("guidance", GUIDANCE_LAWS)
def test_rate_feedforward_option_feeds_the_path_tangent_rate(guidance):
    path = PAPER_SCENARIO.path()
    loop = build_loop(guidance, path, PAPER_SCENARIO.block_params(guidance), rate_feedforward=True)
    pairs = _connections(loop)
    assert ("psi_filter.psi_rate_ff", "reference.gamma_p_dot") in pairs
    plain = _connections(build_loop(guidance, path, PAPER_SCENARIO.block_params(guidance)))
    assert pairs - plain == {("psi_filter.psi_rate_ff", "reference.gamma_p_dot")}


# --- your own ship: the vessel signal contract ---------------------------------------

OWN_SHIP_DOC = Path(__file__).resolve().parents[1] / "docs" / "own_ship.md"


def _docs_script() -> str:
    text = OWN_SHIP_DOC.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 1, "docs/own_ship.md holds one complete script"
    return blocks[0]


@pytest.fixture(scope="module")
def own_ship_run():
    namespace = {"__name__": "own_ship_example"}
    exec(compile(_docs_script(), str(OWN_SHIP_DOC), "exec"), namespace)  # noqa: S102 - the docs' own script
    return namespace


def test_docs_own_ship_example_runs(own_ship_run, capsys):
    ns = own_ship_run
    ye, T = ns["ye"], ns["T"]
    assert ye[0] == pytest.approx(20.0, abs=1e-9)
    assert np.max(np.abs(ye[T >= 60.0])) < 1.0  # converged to the path on the user's route
    vessel = {s.name: s for s in ns["loop"].syslist}["vessel"]
    assert vessel.params["ship_m11"] == pytest.approx(0.6**3 * ns["SUPPLY_VESSEL"]["m11"])
    assert ns["ship"].name == "my_ship"  # the user's object is not renamed
    # The printed line of the docs is the one the script prints.
    m = re.search(r"max \|y_e\| ([0-9.]+) m", OWN_SHIP_DOC.read_text().split("It prints", 1)[1])
    assert float(m.group(1)) == pytest.approx(np.max(np.abs(ye[T >= 60.0])), abs=0.006)


def test_own_ship_matrix_form_reproduces_the_library_vessel(own_ship_run):
    """Second formulation: the docs' matrix-form ship with the supply vessel's matrices."""
    ns = own_ship_run
    from amsv_blocks.vessel import SUPPLY_VESSEL

    same = ct.nlsys(ns["ship_update"], ns["ship_output"], name="matrix_ship",
                    params={f"ship_{k}": SUPPLY_VESSEL[k] for k in ("m11", "m22", "m33", "d11", "d22", "d33")},
                    states=ns["ship"].state_labels, inputs=ns["ship"].input_labels,
                    outputs=ns["ship"].output_labels)  # fmt: skip
    sc = _scenario(CURVED, 60.0)
    path, params = sc.path(), sc.block_params("ft-eso-los")
    T = np.arange(int(round(60.0 / sc.dt_s)) + 1) * sc.dt_s
    U = input_signals(sc, T, sc.seed)
    runs = {}
    for label, vessel in (("library", None), ("matrix", same)):
        loop = build_loop("ft-eso-los", path, params, vessel=vessel)
        runs[label] = simulate(loop, T, U=U, X0=scenario_initial_state(loop, sc))
    for name, tol in (("y_e", 1e-6), ("psi", 1e-9), ("beta", 1e-9)):
        err = np.max(np.abs(runs["library"].outputs[name] - runs["matrix"].outputs[name]))
        assert err < tol, (name, err)
    assert np.max(np.abs(runs["library"].outputs["y_e"])) > 29.0  # a real transient was compared


def _ship(outputs=("x", "y", "psi", "u", "v", "r", "U", "beta"), inputs=None, dt=0, params=None):
    from amsv_blocks import vessel

    inputs = list(inputs or ["tau_u", "tau_r", "tau_d[0]", "tau_d[1]", "tau_d[2]"])
    base = vessel.vessel_block()
    n_in = len(inputs)

    def upd(t, x, u, p):
        return base.dynamics(t, x, np.asarray(u)[:5]) if n_in >= 5 else np.zeros(6)

    def out(t, x, u, p):
        full = base.output(t, x, np.zeros(5))
        return [full[list(base.output_labels).index(o)] if o in base.output_labels else 0.0 for o in outputs]

    return ct.nlsys(upd, out, states=list(base.state_labels), inputs=inputs, outputs=list(outputs),
                    name="their_ship", params=params or {}, dt=dt)  # fmt: skip


@pytest.mark.parametrize(
    "ship, match",
    [
        (lambda: _ship(outputs=("x", "y", "psi", "u", "v", "r", "U")), r"outputs \['beta'\]"),
        (lambda: _ship(inputs=["tau_u", "tau_r", "tau_d[0]", "tau_d[1]"]), r"inputs \['tau_d\[2\]'\]"),
        (lambda: _ship(inputs=["tau_u", "tau_r", "tau_d[0]", "tau_d[1]", "tau_d[2]", "wind"]), "wind"),
        (lambda: _ship(dt=0.1), "continuous-time"),
        (lambda: _ship(params={"k1": 3.0}), "k1"),  # collides with the reference block's k1 = 0.5
        (lambda: "tanker", "vessel model"),
        (lambda: ct.tf([1], [1, 1]), "signal"),
    ],
    ids=["no-beta", "no-tau_d2", "extra-input", "discrete", "key-collision", "unknown-model", "transfer-function"],
)
def test_vessel_contract_is_checked_naming_the_signal(ship, match):
    with pytest.raises(ValueError, match=match):
        build_loop("alos", PAPER_SCENARIO.path(), vessel=ship())


def test_own_vessel_with_extra_outputs_and_its_parameters():
    ship = _ship(outputs=("x", "y", "psi", "u", "v", "r", "U", "beta", "speed_knots"), params={"ship_gain": 1.0})
    loop = build_loop("ilos", PAPER_SCENARIO.path(), {"ship_gain": 2.0}, vessel=ship)
    subs = {s.name: s for s in loop.syslist}
    assert subs["vessel"].params == {"ship_gain": 2.0} and ship.params == {"ship_gain": 1.0}
    assert "speed_knots" not in loop.output_labels
    assert [lab for lab in loop.state_labels if lab.startswith("vessel_")] == [f"vessel_{s}" for s in "x y psi u v r".split()]
    with pytest.raises(ValueError, match="ship_gain"):
        build_loop("ilos", PAPER_SCENARIO.path(), {"ship_gain": math.nan}, vessel=ship)
    assert {s.name: s for s in build_loop("ilos", PAPER_SCENARIO.path(), {"ship_gain": None, "k4": None},
                                          vessel=ship).syslist}["vessel"].params == {"ship_gain": 1.0}
    with pytest.raises(ValueError, match="ship_gian") as err:
        build_loop("ilos", PAPER_SCENARIO.path(), {"ship_gian": 2.0}, vessel=ship)
    assert "ship_gain" in str(err.value) and "Delta_ilos" in str(err.value)  # the loop's keys listed


def test_vessel_model_names():
    from amsv_blocks.systems.loops import VESSEL_MODELS

    assert VESSEL_MODELS["supply"] == ("amsv_blocks.vessel", "vessel_block")
    by_name = build_loop("alos", PAPER_SCENARIO.path(), vessel="supply")
    default = build_loop("alos", PAPER_SCENARIO.path())
    assert {s.name: s.params for s in by_name.syslist}["vessel"] == {s.name: s.params for s in default.syslist}["vessel"]


@pytest.mark.parametrize(
    "params, match",
    [({"Delta_alos": -3.0}, "Delta_alos"), ({"Delta_alos": math.nan}, "Delta_alos"), ({"gamma_alos": -1.0}, "gamma_alos"),
     ({"k4": -1.0}, "k4"), ({"omega_f": 0.0}, "omega_f"), ({"hs": -1.0}, "hs")],  # fmt: skip
)
def test_bad_values_are_refused_by_the_blocks_validators(params, match):
    with pytest.raises(ValueError, match=match):
        build_loop("alos", PAPER_SCENARIO.path(), params)
    with pytest.raises(ValueError, match=match):
        run_scenario("alos", _scenario(STRAIGHT, 1.0), params=params)


def test_run_scenario_unknown_key_lists_the_loop_keys():
    with pytest.raises(ValueError, match="Delta_ilos") as err:
        run_scenario("ilos", _scenario(STRAIGHT, 1.0), params={"Delta_ilo": 100.0})
    assert "Delta_ilo'" in str(err.value) and "sigma_ilos" in str(err.value)
    # The scenario's own law and mass scale are the defaults.
    res = run_scenario(scenario=dataclasses.replace(_scenario(STRAIGHT, 1.0), guidance="ilos", mass_scale=7 / 6))
    assert (res.guidance, res.mass_scale) == ("ilos", 7 / 6)


def test_full_matrix_vessel_in_the_loops():
    """vessel_model "supply-full": without its couplings it is the diagonal loop, bit for bit."""
    from amsv_blocks.vessel_full import vessel_full_block

    path = PAPER_SCENARIO.path()
    by_name = build_loop("ft-eso-los", path, vessel="supply-full")
    by_block = build_loop("ft-eso-los", path, vessel=vessel_full_block(name="tanker"))
    for loop in (by_name, by_block):
        assert _same_params({s.name: s for s in loop.syslist}["vessel"].params, vessel_full_block().params)
    sc = dataclasses.replace(_scenario(CURVED, 60.0), vessel_model="supply-full")
    diagonal = run_scenario("ilos", _scenario(CURVED, 60.0))
    uncoupled = run_scenario("ilos", sc.with_params(m23=0.0, d23=0.0, d32=0.0))
    coupled = run_scenario("ilos", sc)
    np.testing.assert_array_equal(uncoupled["y_e"], diagonal["y_e"])
    assert np.max(np.abs(coupled["y_e"] - diagonal["y_e"])) > 0.1  # the couplings matter
    with pytest.raises(ValueError, match="m23"):
        build_loop("alos", path, {"m23": 1e12}, vessel="supply-full")  # M not positive definite
    with pytest.raises(ValueError, match="m23"):
        build_loop("alos", path, {"m23": 0.0})  # the diagonal vessel has no coupling


def test_a_users_script_from_route_to_eigenvalues():
    """Plan one's own poses, build, start 20 m off, simulate 120 s, trim on a straight part, linearise."""
    from amsv_blocks.analysis import linearize_loop, loop_eigenvalues, operating_point
    from amsv_blocks.systems import initial_state
    from amsv_blocks.planning import plan_path
    from amsv_blocks.waves import white_noise

    poses = np.array([(0, 0, 0, 0), (1200, 0, 0, 0), (2000, 700, math.radians(90), 0)], dtype=float)
    path = plan_path(poses)
    loop = build_loop("ft-eso-los", path, {"Delta": 15.0, "omega_f": 1.0})
    T = np.arange(2401) * 0.05
    W = white_noise(T, n_channels=6, seed=3)
    U = {"u_ref": 3.0, "u_ref_dot": 0.0, **{f"w[{i}]": W[i] for i in range(6)}}
    ye = np.asarray(simulate(loop, T, U=U, X0=initial_state(loop, path, y_e0=20.0, u0=3.0)).outputs["y_e"])
    assert ye[0] == pytest.approx(20.0) and np.max(np.abs(ye[T > 60.0])) < 0.5
    op = operating_point(loop, path, 500.0, 3.0)  # on the 1.2 km straight lead-in
    eig = loop_eigenvalues(linearize_loop(loop, op), op)
    assert eig["max_real_eig"] < 0.0 and abs(eig["symmetry_eig"]) < 1e-6
    for bad, name in (({"Deltaa": 15.0}, "Deltaa"), ({"Delta": -15.0}, "Delta")):
        with pytest.raises(ValueError, match=name):
            build_loop("ft-eso-los", path, bad)


# --- the options: off reproduces the stored runs; actuator and filters wired -------

#: y_e and tau_r (every 10th sample) of quick_scenario(120) for the three laws, the
#: navigation filter off and on, recorded before the actuator block and the filter
#: options existed (systems.run.run_scenario, dt 0.05 s, seed 1).
BASELINE = Path(__file__).parent / "data" / "loops_baseline_120s.npz"


# Stored runs are compared to a tolerance, not bit for bit: numba compiles for the host CPU
# and its libm, so another machine rounds differently. Measured on these 120 s runs: a
# 1-ulp change of m33_nom moves y_e by <= 2e-14 and tau_r by <= 7e-11 of their peak (the
# sliding-mode terms amplify it); the bounds are 50x those.
STORED_RTOL = {"y_e": 1e-12, "tau_r": 5e-9}


def test_options_off_reproduce_the_stored_runs():
    from amsv_blocks.systems.scenario import quick_scenario

    stored = np.load(BASELINE)
    for nav in (False, True):
        sc = quick_scenario(120.0, navigation=nav, dt_s=0.05)  # stored at the former step
        for guidance in ("ft-eso-los", "alos", "ilos"):
            res = run_scenario(guidance, sc)
            for sig in ("y_e", "tau_r"):
                ref = stored[f"{guidance}|nav{int(nav)}|{sig}"]
                err = np.max(np.abs(res[sig][::10] - ref)) / np.max(np.abs(ref))
                assert err <= STORED_RTOL[sig], (guidance, nav, sig, err)
            assert np.array_equal(res["tau_r"], res["tau_r_c"]) and np.array_equal(res["tau_u"], res["tau_u_c"])


def test_actuator_sits_between_the_controllers_and_everything_that_uses_the_force(loops):
    for guidance, loop in loops.items():
        pairs = _connections(loop)
        for dest in ("vessel.tau_u", "fgo.tau_u"):
            assert (dest, "actuator.tau_u") in pairs, (guidance, dest)
        for dest in ("vessel.tau_r", "fgo.tau_r"):
            assert (dest, "actuator.tau_r") in pairs, (guidance, dest)
        assert ("actuator.tau_u_c", "surge.tau_u") in pairs and ("actuator.tau_r_c", "heading.tau_r") in pairs
        assert not any(src in ("surge.tau_u", "heading.tau_r") and not d.startswith("actuator.")
                       and not d.endswith(".tau_r_c") for d, src in pairs)  # fmt: skip
        if guidance in ("alos", "ilos"):  # the anti-windup reads the command and its saturation, not the lag
            assert (f"{guidance}.tau_r_c", "heading.tau_r") in pairs
            assert (f"{guidance}.tau_r", "actuator.tau_r_sat") in pairs
        assert {"tau_u_c", "tau_r_c"} <= set(loop.output_labels)


def _heading_reads(loop):
    return {d: s for d, s in _connections(loop) if s.split(".", 1)[1] in ("psi", "r", "psi_hat", "r_hat")}


@pytest.mark.parametrize("guidance", GUIDANCE_LAWS)
def test_wave_filter_replaces_the_heading_and_rate_readings(guidance):
    path = PAPER_SCENARIO.path()
    loop = build_loop(guidance, path, PAPER_SCENARIO.block_params(guidance), wave_filter=True, track_filter=True)
    reads = _heading_reads(loop)
    # only the filters read the vessel's heading (the compass) ...
    assert {d for d, s in reads.items() if s == "vessel.psi"} == {"wave_filter.psi_m"}
    assert not any(s == "vessel.r" for s in reads.values())
    # ... and every other block reads its low-frequency estimate
    assert reads["heading.psi"] == "wave_filter.psi_hat" and reads["heading.r"] == "wave_filter.r_hat"
    assert reads["track_wave_filter.psi"] == "wave_filter.psi_hat"
    pairs = _connections(loop)
    assert ("wave_filter.tau_r", "actuator.tau_r") in pairs
    guidance_y_e = {d for d, s in pairs if s == "track_wave_filter.ye_lf"}
    assert guidance_y_e == {f"{b}.y_e" for b in guidance_law(guidance).blocks}
    assert ("track_wave_filter.y_e", "reference.y_e") in pairs
    assert {"psi_hat", "r_hat", "psi_w_hat", "b_hat", "ye_lf", "ye_w_hat", "crab_hat"} <= set(loop.output_labels)
    n_external = np.asarray(loop.input_map).sum(axis=1)
    n_internal = np.asarray(loop.connect_map).sum(axis=1)
    assert np.all(n_external + n_internal == 1)


def test_filter_options_combine_with_the_sensors_or_refuse_clearly():
    path = PAPER_SCENARIO.path()
    with pytest.raises(ValueError, match="navigation.*wave_filter"):
        build_loop("alos", path, navigation=True, wave_filter=True)
    with pytest.raises(ValueError, match="wave_filter"):
        build_loop("alos", path, wave_filter=1)
    # the noisy compass feeds the wave filter; no block reads a rate gyro
    noisy = build_loop("alos", path, wave_filter=True, sensor_noise=True)
    assert list(noisy.input_labels) == [n for n, _ in EXTERNAL_INPUTS] + ["n_psi"]
    # the cross-track filter alone reads the heading the loop's blocks read
    nav = build_loop("ilos", path, navigation=True, track_filter=True)
    assert ("track_wave_filter.psi", "nav.psi_hat") in _connections(nav)
    raw = build_loop("ilos", path, sensor_noise=True, track_filter=True)
    n_psi = list(raw.input_labels).index("n_psi")
    ins = [f"{s.name}.{lab}" for s in raw.syslist for lab in s.input_labels]
    assert "track_wave_filter.psi" in {ins[i] for i in np.nonzero(np.asarray(raw.input_map)[:, n_psi])[0]}


def test_filters_in_the_loop_on_a_run():
    """Through run_scenario (scenario fields): the law reads the filters' estimates."""
    from amsv_blocks.linear_los import linear_los_output
    from amsv_blocks.systems.scenario import quick_scenario

    sc = quick_scenario(60.0, wave_filter=True, track_filter=True, sensor_noise=True)
    res = run_scenario("eso-los", sc)
    for k in range(0, res.t.size, 97):
        (psi_los,) = linear_los_output(0.0, [], [res["ye_lf"][k], res["gamma_p"][k], res["beta_hat"][k]], 381.0, 381.0, 0.0)
        assert res["psi_los"][k] == psi_los
    assert not np.array_equal(res["ye_lf"], res["y_e"])
    assert np.abs(res["psi_hat"] - res["psi"]).max() < math.radians(5.0)


@pytest.mark.parametrize("guidance", GUIDANCE_LAWS)
@pytest.mark.parametrize("track", [False, True], ids=["heading", "heading+track"])
def test_loops_with_the_wave_filter_keep_their_feedback_modes_stable(guidance, track):
    from amsv_blocks.analysis import linearize_loop, loop_eigenvalues, operating_point
    from amsv_blocks.analysis.trim import straight_path

    path = straight_path(5000.0)
    loop = build_loop(guidance, path, PAPER_SCENARIO.block_params(guidance), wave_filter=True, track_filter=track)
    op = operating_point(loop, path, 1000.0, 3.0)
    assert op["residual"] < 1e-8
    eig = loop_eigenvalues(linearize_loop(loop, op), op)
    assert eig["max_real_eig"] < 0.0, eig["max_real_mode_state"]
    assert abs(eig["symmetry_eig"]) < 1e-6
    # the filters' own modes are among them: the loop has its states
    assert {"wave_filter_psi_hat", "wave_filter_b_hat"} <= set(loop.state_labels)
