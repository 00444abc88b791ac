"""The one-pass RK4 simulator against input_output_response and analytic solutions."""

import math

import control as ct
import numpy as np
import pytest

from amsv_blocks.simulate import LoopEvaluator, SimulationDiverged, simulate
from amsv_blocks.vessel import vessel_block


def _loop():
    """Vessel, an error block (pure feedthrough) and a controller with state."""
    err = ct.nlsys(
        None,
        lambda t, x, u, p: [u[0] - u[1], u[2] - u[3]],
        inputs=["psi_ref", "psi", "u_ref", "u"],
        outputs=["e_psi", "e_u"],
        name="err",
    )
    ctl = ct.nlsys(
        lambda t, x, u, p: [u[1]],
        lambda t, x, u, p: [2e5 * u[1] + 1e3 * x[0], 5e8 * u[0] - 3e9 * u[2]],
        inputs=["e_psi", "e_u", "r"],
        outputs=["tau_u", "tau_r"],
        states=["i"],
        name="ctl",
    )
    return ct.interconnect(
        [vessel_block(), err, ctl],
        connections=[
            ["err.psi", "vessel.psi"],
            ["err.u", "vessel.u"],
            ["ctl.e_psi", "err.e_psi"],
            ["ctl.e_u", "err.e_u"],
            ["ctl.r", "vessel.r"],
            ["vessel.tau_u", "ctl.tau_u"],
            ["vessel.tau_r", "ctl.tau_r"],
        ],
        inplist=["err.psi_ref", "err.u_ref", "vessel.tau_d[0]", "vessel.tau_d[1]", "vessel.tau_d[2]"],
        inputs=["psi_ref", "u_ref", "d0", "d1", "d2"],
        outlist=["vessel.x", "vessel.y", "vessel.psi", "vessel.u", "ctl.tau_r"],
        outputs=["x", "y", "psi", "u", "tau_r"],
    )


def test_matches_input_output_response():
    cl = _loop()
    T = np.linspace(0, 120, 1201)
    U = [0.3, 2.0, 1e4, 2e4, 0.0]
    x0 = [0, 0, 0, 1.0, 0, 0, 0]
    ours = simulate(cl, T, U, x0)
    ref = ct.input_output_response(cl, T, U, x0, solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-9})
    for name in ("x", "y", "psi", "u", "tau_r"):
        scale = max(1.0, np.max(np.abs(ref.outputs[name])))
        assert np.max(np.abs(ours.outputs[name] - ref.outputs[name])) < 1e-6 * scale, name


def test_rhs_and_output_equal_interconnect():
    cl = _loop()
    ev = LoopEvaluator(cl)
    rng = np.random.default_rng(1)
    for _ in range(5):
        x, u = rng.normal(size=cl.nstates), rng.normal(size=cl.ninputs)
        np.testing.assert_allclose(ev.rhs(0.0, x, u), cl.dynamics(0.0, x, u), rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(ev.output(0.0, x, u), cl.output(0.0, x, u), rtol=1e-12, atol=1e-9)


def test_rk4_fourth_order_on_linear_system():
    sys = ct.nlsys(lambda t, x, u, p: [x[1], -x[0]], None, inputs=0, states=2, outputs=2, name="osc")
    errs = []
    for n in (101, 201):
        T = np.linspace(0, 10, n)
        r = simulate(sys, T, 0.0, [1.0, 0.0])
        errs.append(abs(r.states[0][-1] - math.cos(10.0)))
    assert 12 < errs[0] / errs[1] < 20  # 2^4 = 16


def test_inner_step_refines():
    sys = ct.nlsys(lambda t, x, u, p: [-5.0 * x[0]], None, inputs=0, states=1, outputs=1, name="decay")
    T = np.linspace(0, 2, 11)
    coarse = simulate(sys, T, 0.0, 1.0)
    fine = simulate(sys, T, 0.0, 1.0, dt=0.01)
    exact = np.exp(-5.0 * T)
    assert np.max(np.abs(fine.outputs[0] - exact)) < 1e-7 < np.max(np.abs(coarse.outputs[0] - exact))


def test_inputs_and_states_by_name():
    sys = vessel_block()
    T = np.linspace(0, 10, 11)
    r = simulate(sys, T, {"tau_u": 1e5}, {"u": 1.0})
    assert r.outputs["u"][0] == 1.0 and r.inputs["tau_u"][3] == 1e5
    with pytest.raises(ValueError, match="unknown state"):
        simulate(sys, T, 0.0, {"w": 1.0})
    with pytest.raises(ValueError, match="unknown input"):
        simulate(sys, T, {"force": 1.0}, 0.0)


def test_divergence_named():
    sys = ct.nlsys(lambda t, x, u, p: [x[0] ** 2], None, inputs=0, states=["z"], outputs=["z"], name="blowup")
    T = np.linspace(0, 2, 201)
    with pytest.raises(SimulationDiverged, match=r"z .*non-finite|z = "):
        simulate(sys, T, 0.0, 1.0)
    with pytest.raises(SimulationDiverged) as info:
        simulate(sys, T, 0.0, 1.0, divergence={"z": 10.0})
    assert info.value.signal == "z" and 0.85 < info.value.time < 0.95  # 1/(1-t) > 10 after t = 0.9


def test_algebraic_loop_rejected():
    a = ct.nlsys(None, lambda t, x, u, p: [u[0] + 1], inputs=["i"], outputs=["o"], name="a")
    b = ct.nlsys(None, lambda t, x, u, p: [0.5 * u[0]], inputs=["i"], outputs=["o"], name="b")
    cl = ct.interconnect([a, b], connections=[["a.i", "b.o"], ["b.i", "a.o"]], inplist=[], outlist=["a.o"])
    with pytest.raises(ValueError, match="algebraic loop"):
        LoopEvaluator(cl)


def test_bad_grid():
    sys = vessel_block()
    with pytest.raises(ValueError, match="uniform"):
        simulate(sys, [0, 1, 3], 0.0, 0.0)
    with pytest.raises(ValueError, match="non-finite"):
        simulate(sys, [0, 1, 2], {"tau_u": [0, np.nan, 0]}, 0.0)


def test_blocks_doing_array_arithmetic_get_arrays():
    # u * 2.0 on a list would repeat it; the evaluator must detect that and pass arrays.
    gain = ct.nlsys(None, lambda t, x, u, p: np.asarray(u) * 0 + u * 2.0 if isinstance(u, np.ndarray) else u * 2,
                    inputs=["a", "b"], outputs=["ya", "yb"], name="gain")
    src = ct.nlsys(lambda t, x, u, p: [-x[0], -2 * x[1]], None, inputs=0, states=["s0", "s1"], outputs=["o0", "o1"], name="src")
    cl = ct.interconnect([src, gain], connections=[["gain.a", "src.o0"], ["gain.b", "src.o1"]], inplist=[], outlist=["gain.ya", "gain.yb"])
    ev = LoopEvaluator(cl)
    assert ev._aslist == [True, False]
    np.testing.assert_allclose(ev.output(0.0, np.array([1.0, 3.0]), np.zeros(0)), [2.0, 6.0])


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("guidance", ["ft-eso-los", "alos", "ilos"])
def test_one_pass_equals_interconnect_on_the_paper_loops(guidance):
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.scenario import PAPER_SCENARIO as sc

    loop = build_loop(guidance, sc.path(), sc.block_params(guidance))
    ev = LoopEvaluator(loop)
    assert len(ev._schedule) <= len(loop.syslist) + 1  # one call per block, at most one partial
    rng = np.random.default_rng(3)
    for _ in range(3):
        x = rng.normal(size=loop.nstates) * 0.1
        x[loop.state_labels.index("reference_s")] = 500.0
        x[loop.state_labels.index("vessel_u")] = 3.0
        u = rng.normal(size=loop.ninputs)
        np.testing.assert_allclose(ev.rhs(0.0, x, u), loop.dynamics(0.0, x, u), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(ev.output(0.0, x, u), loop.output(0.0, x, u), rtol=1e-12, atol=1e-12)


def test_divergence_error_pickles_with_its_notes():
    import pickle

    err = SimulationDiverged(12.5, "y_e", 301.0, "|y_e| exceeded 300")
    err.add_note("loop 'alos'")
    back = pickle.loads(pickle.dumps(err))
    assert (back.time, back.signal, back.value) == (12.5, "y_e", 301.0)
    assert str(back) == str(err) and back.__notes__ == ["loop 'alos'"]


def test_output_and_rhs_equal_the_separate_calls():
    cl = _loop()
    ev = LoopEvaluator(cl)
    rng = np.random.default_rng(5)
    x, u = rng.normal(size=cl.nstates), rng.normal(size=cl.ninputs)
    y, dx = ev.output_and_rhs(0.0, x, u)
    np.testing.assert_array_equal(y, ev.output(0.0, x, u))
    np.testing.assert_array_equal(dx, ev.rhs(0.0, x, u))


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_loop_parameters_validated_by_their_blocks():
    # Issue 9: a bad gain or a misspelt key on a paper loop is refused, not run.
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.scenario import PAPER_SCENARIO as sc

    loop = build_loop("alos", sc.path(), sc.block_params("alos"))
    T = [0.0, 0.05]
    with pytest.raises(ValueError, match="'Delta_alos' must be > 0"):
        simulate(loop, T, params={"Delta_alos": -3})
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['Delta_aloss'\]; the system's keys are \[.*'Delta_alos'"):
        simulate(loop, T, params={"Delta_aloss": 3})
    # A valid override reaches its block: a longer look-ahead changes the first command.
    a = simulate(loop, T, 0.0, {"vessel.y": 30.0, "vessel.u": 3.0}, backend="python")
    b = simulate(loop, T, 0.0, {"vessel.y": 30.0, "vessel.u": 3.0}, params={"Delta_alos": 50.0}, backend="python")
    assert a.outputs["psi"][1] != b.outputs["psi"][1]


def test_defaults_and_bad_arguments():
    sys = ct.nlsys(lambda t, x, u, p: [-x[0] + u[0]], None, inputs=["a"], states=["z"], outputs=["z"], name="lag")
    r = simulate(sys, [0.0, 1.0], backend="python")  # U and X0 default to 0
    assert r.outputs["z"][1] == 0.0
    with pytest.raises(ValueError, match="dt must be a positive"):
        simulate(sys, [0.0, 1.0], dt=-0.1, backend="python")
    with pytest.raises(ValueError, match="bound of 'z'"):
        simulate(sys, [0.0, 1.0], divergence={"z": float("nan")}, backend="python")


def test_internal_non_finite_signal_named_by_its_output():
    # An output equal to a block's non-finite signal is reported under the
    # system output's own name (a sparse selection, not a dense product that
    # would smear the NaN over every output).
    src = ct.nlsys(lambda t, x, u, p: [1.0], lambda t, x, u, p: [x[0], math.nan if x[0] > 0.5 else 0.0],
                   inputs=0, states=["s"], outputs=["a", "b"], name="src")
    cl = ct.interconnect([src], inplist=[], outlist=["src.a", "src.b"], outputs=["a", "b"])
    with pytest.raises(SimulationDiverged) as info:
        simulate(cl, np.linspace(0, 1, 11), backend="python")
    assert info.value.signal == "b" and info.value.time == pytest.approx(0.6)
