"""The numba backend and batched runs against the Python backend (the reference).

Synthetic factory blocks cover what the paper's blocks use: states, static
feedthrough, a partial call (a block whose state-only output is needed
before its inputs are known), ``sig_s`` terms, an integer and a boolean
parameter, and float data arrays (a table).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap
import warnings

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks._compiled import cache_dir, compiled_loop
from amsv_blocks._factory import BlockSpec, compilable, make_block
from amsv_blocks.simulate import (
    AUTO_COMPILE_STEPS,
    BackendFallbackWarning,
    SimulationDiverged,
    _not_compilable,
    simulate,
    simulate_batch,
)
from amsv_blocks.utils import check_positive, sig_s


# -- synthetic factory blocks ------------------------------------------------
PLANT_PARAMS = {"m_pl": 2.0, "c_pl": 0.4}  # mass (kg), damping (N s/m)


@compilable
def plant_update(t, x, u, m_pl, c_pl):
    return (x[1], (u[0] - c_pl * x[1]) / m_pl)


@compilable
def plant_output(t, x, u):
    return (x[0], x[1])


def _validate_plant(p):
    p["m_pl"] = check_positive("m_pl", p["m_pl"])
    p["c_pl"] = check_positive("c_pl", p["c_pl"], allow_zero=True)
    return p


PLANT = BlockSpec("plant", ("p", "v"), ("f",), ("p", "v"), PLANT_PARAMS, plant_output, plant_update,
                  feedthrough={}, validate=_validate_plant)

CTRL_PARAMS = {"kp": 3.0, "kd": 2.0, "a_ct": 0.7, "eps_ct": 0.0, "n_pow": 1, "use_sig": True}


@compilable
def ctrl_output(t, x, u, kp, kd, a_ct, eps_ct, n_pow, use_sig):
    e = u[0] - u[2]
    f = -kd * u[1] - kp * e
    if use_sig:
        f -= kp * sig_s(e, a_ct, eps_ct) ** n_pow
    return (f,)


CTRL = BlockSpec("ctrl", (), ("p", "v", "r"), ("f",), CTRL_PARAMS, ctrl_output,
                 feedthrough={"f": ("p", "v", "r")})

TABLE_PARAMS = {"tab_t": np.array([0.0, 5.0, 10.0, 1e9]), "tab_r": np.array([0.0, 1.0, -0.5, -0.5])}


@compilable
def table_output(t, x, u, tab_t, tab_r):
    i = 0
    while i < tab_t.shape[0] - 2 and tab_t[i + 1] <= t:
        i += 1
    w = (t - tab_t[i]) / (tab_t[i + 1] - tab_t[i])
    return (tab_r[i] + w * (tab_r[i + 1] - tab_r[i]),)


TABLE = BlockSpec("table", (), (), ("r",), TABLE_PARAMS, table_output, feedthrough={}, data=("tab_t", "tab_r"))

# A filter whose first output reads its state only and second its input: the
# evaluator calls it twice (state-only output first).
FILT_PARAMS = {"w_f": 4.0, "g_f": 0.5}


@compilable
def filt_update(t, x, u, w_f):
    return (w_f * (u[0] - x[0]),)


@compilable
def filt_output(t, x, u, g_f):
    return (x[0], g_f * u[0])


FILT = BlockSpec("filt", ("z",), ("i",), ("zs", "zf"), FILT_PARAMS, filt_output, filt_update,
                 feedthrough={"zf": ("i",)})
GAIN = BlockSpec("gain", (), ("a",), ("b",), {"k_g": -0.8}, compilable(lambda t, x, u, k_g: (k_g * u[0],)),
                 feedthrough={"b": ("a",)})


def _loop(extra=None):
    blocks = [make_block(TABLE), make_block(CTRL), make_block(PLANT), make_block(FILT), make_block(GAIN)]
    blocks += list(extra or [])
    conns = [
        ["ctrl.r", "table.r"], ["ctrl.p", "plant.p"], ["ctrl.v", "plant.v"],
        ["filt.i", "gain.b"], ["gain.a", "filt.zs"],
    ]
    if extra:
        conns.append(["plant.f", "user.y"])
        conns.append(["user.a", "ctrl.f"])
        conns.append(["user.b", "filt.zf"])
        inplist = ["user.d"]
    else:
        conns.append(["plant.f", "ctrl.f", "filt.zf"])  # a sum: a combination feed
        inplist = ["filt.i"]
    return ct.interconnect(
        blocks, connections=conns, inplist=inplist, inputs=["d"],
        outlist=["plant.p", "plant.v", "ctrl.f", "filt.zf", "table.r"], outputs=["p", "v", "f", "zf", "r"],
        name="toy",
    )


def _user_block():
    return ct.nlsys(None, lambda t, x, u, p: [u[0] + u[1] + 0.1 * u[2]], inputs=["a", "b", "d"], outputs=["y"], name="user")


T = np.linspace(0.0, 20.0, 401)
U = 0.3 * np.sin(1.7 * T)
X0 = {"plant.p": 0.5, "filt.z": 0.2}


def _assert_same(r_a, r_b, rtol=1e-9):
    for name in r_a.output_labels:
        a, b = np.asarray(r_a.outputs[name]), np.asarray(r_b.outputs[name])
        scale = max(1e-300, float(np.max(np.abs(b))))
        assert np.max(np.abs(a - b)) <= rtol * scale, name


def test_backends_agree_on_every_output():
    loop = _loop()
    ev_order = compiled_loop(loop)
    assert "r" in ev_order.source  # the kernel of this loop was generated
    r_nb = simulate(loop, T, U, X0, backend="numba", dt=0.01)
    r_py = simulate(loop, T, U, X0, backend="python", dt=0.01)
    _assert_same(r_nb, r_py)
    np.testing.assert_allclose(r_nb.states, r_py.states, rtol=1e-9, atol=1e-12)
    # Something happened: the table reference was followed.
    assert np.max(np.abs(r_py.outputs["p"])) > 0.4 and abs(r_py.outputs["r"][-1] + 0.5) < 1e-12


def test_auto_picks_numba_for_factory_blocks_silently():
    loop = _loop()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = simulate(loop, T, U, X0)
    _assert_same(r, simulate(loop, T, U, X0, backend="python"))


def test_partial_call_and_combination_feed_in_the_kernel():
    src = compiled_loop(_loop()).source
    assert src.count("_o3(") == 2 * 4  # the filter: state-only output first, then all; in each RK4 stage
    assert " + 1.0 * s" in src  # plant.f = ctrl.f + filt.zf


def test_user_lambda_block_falls_back_with_a_warning():
    loop = _loop([_user_block()])
    with pytest.warns(BackendFallbackWarning, match="'user'"):
        r = simulate(loop, T, U, X0)
    with pytest.raises(TypeError, match="'user'"):
        simulate(loop, T, U, X0, backend="numba")
    # The python backend ran it: the user block summed ctrl.f and filt.zf.
    ref = simulate(loop, T, U, X0, backend="python")
    np.testing.assert_array_equal(r.outputs["p"], ref.outputs["p"])


def test_parameter_change_gives_new_answer_without_recompiling():
    loop = _loop()
    kern = compiled_loop(loop)
    r1 = simulate(loop, T, U, X0, backend="numba")
    n_compiled, n_sigs = kern.compilations(), len(kern.module.run.signatures)
    new = {"kp": 7.0, "m_pl": 3.0, "tab_r": np.array([0.0, 2.0, 1.0, 1.0]), "n_pow": 3, "use_sig": False}
    r2 = simulate(loop, T, U, X0, params=new, backend="numba")
    assert kern.compilations() == n_compiled and len(kern.module.run.signatures) == n_sigs
    assert compiled_loop(loop) is kern
    assert np.max(np.abs(r2.outputs["p"] - r1.outputs["p"])) > 0.1
    _assert_same(r2, simulate(loop, T, U, X0, params=new, backend="python"))
    # A new system object of the same structure reuses the module.
    assert compiled_loop(_loop()).module is kern.module


def test_parameters_validated_by_the_blocks():
    loop = _loop()
    for backend in ("python", "numba"):
        with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['kq'\].*'kp'"):
            simulate(loop, T, U, X0, params={"kq": 1.0}, backend=backend)
        with pytest.raises(ValueError, match="'m_pl' must be > 0"):
            simulate(loop, T, U, X0, params={"m_pl": -2.0}, backend=backend)
    # A foreign block's own keys are known keys too.
    user = ct.nlsys(None, lambda t, x, u, p: [p["g_u"] * u[0]], inputs=["a"], outputs=["y"], name="u1", params={"g_u": 2.0})
    r = simulate(user, [0.0, 1.0], U=1.5, params={"g_u": 3.0}, backend="python")
    assert r.outputs["y"][0] == 4.5
    with pytest.raises(ValueError, match="'g_u'"):
        simulate(user, [0.0, 1.0], U=1.5, params={"g_v": 3.0})


def test_divergence_same_time_and_signal_in_both_backends():
    loop = _loop()
    bad = {"kd": -6.0}  # negative damping: the loop runs away
    errs = {}
    for backend in ("python", "numba"):
        with pytest.raises(SimulationDiverged) as info:
            simulate(loop, T, U, X0, params=bad, backend=backend, divergence={"v": 50.0})
        errs[backend] = info.value
    assert errs["python"].signal == errs["numba"].signal == "v"
    assert errs["python"].time == errs["numba"].time > 0.5
    assert errs["python"].value == pytest.approx(errs["numba"].value, rel=1e-9)
    # Unguarded, it runs to a non-finite value, named alike in both.
    Tl = np.linspace(0.0, 1000.0, 5001)
    nonfin = {}
    for backend in ("python", "numba"):
        with pytest.raises(SimulationDiverged) as info:
            with np.errstate(all="ignore"):
                simulate(loop, Tl, 0.0, X0, params=bad, backend=backend)
        nonfin[backend] = info.value
    assert (nonfin["python"].time, nonfin["python"].signal) == (nonfin["numba"].time, nonfin["numba"].signal)
    assert "non-finite" in nonfin["numba"].reason


def test_batch_equals_single_runs_case_by_case():
    loop = _loop()
    gains = [{"kp": k, "m_pl": m} for k, m in ((1.0, 1.0), (3.0, 2.0), (9.0, 0.5), (2.0, 4.0))]
    starts = [{"plant.p": s} for s in (0.0, 0.5, -1.0, 2.0)]
    inputs = [a * np.sin(1.7 * T) for a in (0.0, 0.3, 1.0, -0.2)]
    batch = simulate_batch(loop, T, inputs, starts, gains, dt=0.025, threads=2)
    assert len(batch) == 4 and batch.ok.all()
    for c in range(4):
        one = simulate(loop, T, inputs[c], starts[c], gains[c], dt=0.025, backend="python")
        for name in loop.output_labels:
            np.testing.assert_allclose(batch.outputs[name][c], one.outputs[name], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(batch.case(c).states, one.states, rtol=1e-9, atol=1e-12)
    assert batch.inputs["d"].shape == (4, T.size)


def test_diverging_case_in_a_batch_reports_its_own_time_and_signal():
    loop = _loop()
    params = [{"kd": 2.0}, {"kd": -6.0}, {"kd": 1.0}]
    batch = simulate_batch(loop, T, U, X0, params, divergence={"v": 50.0}, threads=2)
    assert list(batch.ok) == [True, False, True]
    with pytest.raises(SimulationDiverged) as info:
        simulate(loop, T, U, X0, params[1], backend="python", divergence={"v": 50.0})
    err = batch.errors[1]
    assert (err.time, err.signal) == (info.value.time, info.value.signal)
    k = int(np.searchsorted(T, err.time))
    assert np.isnan(batch.outputs["p"][1, k:]).all() and np.isfinite(batch.outputs["p"][1, :k]).all()
    assert batch.case(1).time[-1] < err.time
    ok = simulate(loop, T, U, X0, params[2], backend="python")
    np.testing.assert_allclose(batch.outputs["p"][2], ok.outputs["p"], rtol=1e-9, atol=1e-12)


def test_batch_rejects_mismatched_cases():
    loop = _loop()
    with pytest.raises(ValueError, match="different lengths"):
        simulate_batch(loop, T, [U, U], [X0, X0, X0])
    with pytest.raises(ValueError, match="case 1.*'m_pl'"):
        simulate_batch(loop, T, U, X0, [{}, {"m_pl": 0.0}])
    with pytest.raises(ValueError, match="data key"):
        simulate_batch(loop, T, U, X0, [{}, {"tab_r": np.ones(4)}])
    with pytest.raises(TypeError, match="'user'"):
        simulate_batch(_loop([_user_block()]), T, U, X0)


def test_progress_bar_same_numbers(capsys):
    loop = _loop()
    quiet = simulate(loop, T, U, X0, backend="numba")
    for backend in ("numba", "python"):
        shown = simulate(loop, T, U, X0, backend=backend, progress=True)
        np.testing.assert_array_equal(shown.outputs["p"], quiet.outputs["p"])
    assert "step" in capsys.readouterr().err


def test_bad_backend_name():
    with pytest.raises(ValueError, match="backend"):
        simulate(_loop(), T, U, X0, backend="jax")


@pytest.mark.slow
def test_kernel_cache_loads_in_a_new_process(tmp_path):
    script = textwrap.dedent(
        """
        import numpy as np
        from amsv_blocks.eso import eso_block
        from amsv_blocks.simulate import simulate
        from amsv_blocks._compiled import compiled_loop
        b = eso_block()
        r = simulate(b, np.linspace(0, 5, 51), {"y_e": 2.0, "U": 3.0}, [0.0, 0.0], backend="numba")
        st = compiled_loop(b).module.run.stats
        print(sum(st.cache_misses.values()), sum(st.cache_hits.values()), repr(float(r.outputs["beta_hat"][-1])))
        """
    )
    env = dict(os.environ, AMSV_BLOCKS_CACHE_DIR=str(tmp_path))
    runs = [subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True).stdout.split()
            for _ in range(2)]
    assert runs[0][:2] == ["1", "0"]  # compiled
    assert runs[1][:2] == ["0", "1"]  # loaded from the cache
    assert runs[0][2] == runs[1][2]
    assert any(tmp_path.glob("amsv_kernel_*.py")) and cache_dir() != tmp_path  # the variable moved it


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("navigation", [False, True])
@pytest.mark.parametrize("guidance", ["ft-eso-los", "alos", "ilos"])
def test_paper_loops_backends_agree(guidance, navigation):
    """300 s of each closed loop: numba equals python to 1e-9 (or auto says why not)."""
    import dataclasses

    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.start import input_signals, scenario_initial_state
    from amsv_blocks.systems.scenario import PAPER_SCENARIO

    sc = dataclasses.replace(PAPER_SCENARIO, navigation=navigation)
    loop = build_loop(guidance, sc.path(), sc.block_params(guidance), **sc.loop_options())
    reason = _not_compilable(loop)
    if reason is not None:  # a block not yet through the factory: auto must say which
        name = reason.split("'")[1]
        assert name in [s.name for s in loop.syslist]
        with pytest.warns(BackendFallbackWarning, match=f"'{name}'"):
            simulate(loop, [0.0, sc.dt_s], 0.0, scenario_initial_state(loop, sc))
        with pytest.raises(TypeError, match=f"'{name}'"):
            simulate(loop, [0.0, sc.dt_s], 0.0, scenario_initial_state(loop, sc), backend="numba")
        return
    T300 = np.arange(0.0, 300.0 + 0.5 * sc.dt_s, sc.dt_s)
    U300 = input_signals(sc, T300, sc.seed)
    X0p = scenario_initial_state(loop, sc)
    r_nb = simulate(loop, T300, U300, X0p, backend="numba", divergence={"y_e": sc.ye_guard_m})
    r_py = simulate(loop, T300, U300, X0p, backend="python", divergence={"y_e": sc.ye_guard_m})
    for name in loop.output_labels:
        a, b = np.asarray(r_nb.outputs[name]), np.asarray(r_py.outputs[name])
        scale = max(1e-12, float(np.max(np.abs(b))))
        assert np.max(np.abs(a - b)) <= 1e-9 * scale, (name, np.max(np.abs(a - b)) / scale)
    assert math.isfinite(float(r_nb.outputs["y_e"][-1]))


def odd_output(t, x, u, g_odd):
    # float.hex: fine in Python, unknown to numba.
    return (g_odd * len(u[0].hex()),)


ODD = BlockSpec("odd", (), ("a",), ("y",), {"g_odd": 2.0}, odd_output, feedthrough={"y": ("a",)})


def test_block_numba_cannot_compile_falls_back_under_auto():
    blk = make_block(ODD)
    with pytest.warns(BackendFallbackWarning, match="numba could not compile"):  # long enough to compile
        r = simulate(blk, [0.0, 1.0], U=1.5, dt=1.0 / AUTO_COMPILE_STEPS)
    assert r.outputs["y"][0] == 2.0 * len((1.5).hex())
    with pytest.raises(TypeError, match="numba backend cannot run"):
        simulate(blk, [0.0, 1.0], U=1.5, backend="numba")


def test_compiled_hypot_is_cpythons():
    import numba

    from amsv_blocks._compiled import py_hypot

    @numba.njit
    def many(a, b, out):
        for i in range(a.size):
            out[i] = py_hypot(a[i], b[i])

    rng = np.random.default_rng(11)
    n = 100_000
    a = rng.normal(size=n) * 10.0 ** rng.integers(-8, 9, n)
    b = rng.normal(size=n) * 10.0 ** rng.integers(-8, 9, n)
    special = [0.0, -0.0, 5e-324, 1e-310, 1e308, math.inf, -math.inf, 3.0]
    a = np.concatenate((a, np.repeat(special, len(special))))
    b = np.concatenate((b, np.tile(special, len(special))))
    out = np.empty(a.size)
    many(a, b, out)
    ref = np.array([math.hypot(x, y) for x, y in zip(a, b)])
    assert np.array_equal(out, ref)
    # ... where the C library's hypot (numba's math.hypot) is not.
    libm = numba.njit(lambda x, y: math.hypot(x, y))
    assert sum(libm(x, y) != r for x, y, r in zip(a[:20000], b[:20000], ref[:20000])) > 0
    assert math.isnan(py_hypot(math.nan, 1.0)) and py_hypot(math.nan, math.inf) == math.inf


def test_batch_keeps_only_the_named_signals():
    loop = _loop()
    params = [{"kd": 2.0}, {"kd": -6.0}, {"kp": 5.0}]
    full = simulate_batch(loop, T, U, X0, params, divergence={"v": 50.0}, threads=2)
    part = simulate_batch(loop, T, U, X0, params, divergence={"v": 50.0}, threads=2, keep=["p", "plant.v"])
    assert list(part.outputs) == ["p"] and list(part.states) == ["plant_v"]
    np.testing.assert_array_equal(part.outputs["p"], full.outputs["p"])
    np.testing.assert_array_equal(part.states["plant_v"], full.states["plant_v"])
    assert [(e.time, e.signal, e.value) if e else None for e in part.errors] == \
        [(e.time, e.signal, e.value) if e else None for e in full.errors]
    with pytest.raises(ValueError, match="keep names unknown"):
        simulate_batch(loop, T, U, X0, keep=["q"])



@settings(max_examples=25, deadline=None)
@given(
    kp=st.floats(0.1, 10.0), kd=st.floats(0.1, 5.0), m_pl=st.floats(0.5, 5.0), a_ct=st.floats(0.3, 0.99),
    n_pow=st.sampled_from([1, 2, 3]), use_sig=st.booleans(), p0=st.floats(-3.0, 3.0),
)
def test_any_valid_parameters_same_answer_in_both_backends(kp, kd, m_pl, a_ct, n_pow, use_sig, p0):
    loop = _loop()
    Ts = T[:101]
    params = {"kp": kp, "kd": kd, "m_pl": m_pl, "a_ct": a_ct, "n_pow": n_pow, "use_sig": use_sig}
    X0s = {"plant.p": p0}
    out = {}
    for backend in ("numba", "python"):
        try:
            out[backend] = simulate(loop, Ts, U[:101], X0s, params, backend=backend, divergence={"p": 1e6})
        except SimulationDiverged as exc:  # some valid gains (an even n_pow) destabilise the loop
            out[backend] = (exc.time, exc.signal, exc.value)
    if isinstance(out["python"], tuple):
        assert out["numba"][:2] == out["python"][:2]
        assert out["numba"][2] == pytest.approx(out["python"][2], rel=1e-9)
    else:
        _assert_same(out["numba"], out["python"])


@settings(max_examples=25, deadline=None)
@given(m_pl=st.one_of(st.floats(max_value=0.0), st.just(float("nan")), st.just("heavy")))
def test_any_bad_mass_refused_by_name_in_both_backends(m_pl):
    loop = _loop()
    for backend in ("python", "numba"):
        with pytest.raises(ValueError, match="'m_pl'"):
            simulate(loop, T[:3], U[:3], X0, {"m_pl": m_pl}, backend=backend)


@pytest.mark.parametrize("backend", ["python", "numba"])
def test_keep_and_every_record_the_full_runs_samples(backend):
    loop = _loop()
    full = simulate(loop, T, U, X0, backend=backend, dt=0.01)
    part = simulate(loop, T, U, X0, backend=backend, dt=0.01, keep=["f", "plant.v", "filt_z"], every=3)
    np.testing.assert_array_equal(part.time, T[::3])
    assert list(part.output_labels) == ["f"] and list(part.state_labels) == ["plant_v", "filt_z"]
    np.testing.assert_array_equal(part.outputs["f"], full.outputs["f"][::3])
    np.testing.assert_array_equal(part.states["plant_v"], full.states["plant_v"][::3])
    np.testing.assert_array_equal(part.inputs, np.asarray(full.inputs)[..., ::3])
    only_outputs = simulate(loop, T, U, X0, backend=backend, dt=0.01, keep=["p"], every=400)  # T[0], T[400]: both ends
    assert only_outputs.states.shape == (0, 2)
    np.testing.assert_array_equal(only_outputs.outputs["p"], full.outputs["p"][[0, 400]])
    # a stop between two records is reported at its own sample, as in the full run
    bad = {"kd": -6.0}
    errs = []
    for ev in (1, 7):
        with pytest.raises(SimulationDiverged) as info:
            simulate(loop, T, U, X0, params=bad, backend=backend, divergence={"v": 50.0}, every=ev, keep=["p"])
        errs.append((info.value.time, info.value.signal, info.value.value))
    assert errs[0] == errs[1]


def test_keep_and_every_refuse_bad_values():
    loop = _loop()
    for every in (0, -2, 1.5, True, "3"):
        for run in (simulate, simulate_batch):
            with pytest.raises(ValueError, match="every must be a positive integer"):
                run(loop, T, U, X0, every=every)
    with pytest.raises(ValueError, match="keep names unknown signal.*'q'"):
        simulate(loop, T, U, X0, keep=["p", "q"])
    with pytest.raises(ValueError, match="list of signal names"):
        simulate(loop, T, U, X0, keep="p")


def test_batch_every_equals_the_full_batch_decimated():
    loop = _loop()
    params = [{"kd": 2.0}, {"kd": -6.0}, {"kp": 5.0}]
    full = simulate_batch(loop, T, U, X0, params, divergence={"v": 50.0}, threads=2)
    part = simulate_batch(loop, T, U, X0, params, divergence={"v": 50.0}, threads=2, keep=["p", "plant.v"], every=4)
    np.testing.assert_array_equal(part.time, T[::4])
    np.testing.assert_array_equal(part.outputs["p"], full.outputs["p"][:, ::4])
    np.testing.assert_array_equal(part.states["plant_v"], full.states["plant_v"][:, ::4])
    assert [(e.time, e.signal, e.value) if e else None for e in part.errors] == \
        [(e.time, e.signal, e.value) if e else None for e in full.errors]
    assert part.case(1).time[-1] < part.errors[1].time


def test_kernel_records_row_major_and_shares_the_path_lookup():
    # One kernel function; the reference block's update is its output s_dot (one path
    # lookup per stage), the wave filter's coefficients prepared once per run.
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.scenario import PAPER_SCENARIO as sc

    loop = build_loop("ft-eso-los", sc.path(), sc.block_params("ft-eso-los"), **sc.loop_options())
    kern = compiled_loop(loop)
    src = kern.source
    ref = [s.name for s in loop.syslist].index("reference")
    wav = [s.name for s in loop.syslist].index("waves")
    assert src.count(f"_o{ref}(") == 4 and f"_u{ref}(" not in src  # no second lookup
    assert src.count("def ") == 1 and "Y[kk, j]" in src
    assert "wave_omega0" in [key for _k, key in kern.layout.slots] and f"_u{wav}(" in src


def test_hand_fused_reference_kernel_gives_the_same_trajectory():
    # benchmarks/hand_fused.py is the yardstick of the generated kernel: the same loop
    # written by hand (each quantity once per stage). Same numbers bit for bit.
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.start import input_signals, scenario_initial_state
    from amsv_blocks.systems.scenario import PAPER_SCENARIO as sc
    from amsv_blocks.simulate import as_input_array, as_state_vector
    from benchmarks.hand_fused import hand_fused

    loop = build_loop("ft-eso-los", sc.path(), sc.block_params("ft-eso-los"), **sc.loop_options())
    Ts = np.arange(0.0, 30.0 + 0.5 * sc.dt_s, sc.dt_s)
    Us = as_input_array(loop, input_signals(sc, Ts, sc.seed), Ts.size)
    X0p = scenario_initial_state(loop, sc)
    r = simulate(loop, Ts, Us, X0p, backend="numba")
    Xh, Yh, stop = hand_fused(loop, Ts, Us, as_state_vector(loop, X0p))
    assert stop == -1
    np.testing.assert_array_equal(Yh.T, r.outputs)
    np.testing.assert_array_equal(Xh.T, r.states)
    assert abs(r.outputs["y_e"][-1]) < abs(r.outputs["y_e"][0])  # the 30 m start is being captured


def test_kernel_key_sees_code_without_a_source_file():
    """Two functions exec'd from strings (no source file) with one name and different bodies get different
    fingerprints; the same body gets the same one (the key stays stable across processes)."""
    from amsv_blocks._compiled import _fingerprint

    def make(body):
        ns = {}
        exec(f"def f(x):\n    return {body}\n", ns)  # noqa: S102
        return ns["f"]

    assert _fingerprint([make("x + 1.0")]) != _fingerprint([make("x + 2.0")])
    assert _fingerprint([make("x * 3.0")]) == _fingerprint([make("x * 3.0")])
