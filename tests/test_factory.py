"""Every block of the package through the one factory: pickling, declared feedthrough,
run-time parameters, unknown keys, and the spec's own checks."""

from __future__ import annotations

import dataclasses
import math
import pickle

import numpy as np
import pytest

from amsv_blocks import alos, command_filter, eso, fgo, heading, ilos, los, navigation, reference, surge, vessel, vessel_full, waves
from amsv_blocks._factory import Block, BlockSpec, bind, compilable, make_block, param_keys, prepared_params
from amsv_blocks.planning import PAPER_POSES, plan_path
from amsv_blocks.simulate import simulate


@pytest.fixture(scope="module")
def path():
    return plan_path(PAPER_POSES)


def _point(spec, path):
    """A generic state and input of a block (away from kinks, saturations and wraps)."""
    rng = np.random.default_rng(abs(hash(spec.name + str(len(spec.inputs)))) % 2**32)
    x = 0.2 + 0.3 * rng.random(len(spec.states))
    u = 0.2 + 0.3 * rng.random(len(spec.inputs))
    if spec.name == "reference":  # on a curved part of the path, the ship near it
        s = 200.0
        xp, yp, th, kp = path.evaluate(s)
        assert abs(kp) > 1e-4
        x = np.array([s])
        u = np.array([xp - 7.0 * math.sin(th) + 3.0, yp + 7.0 * math.cos(th), th + 0.1, 3.0, 0.02])
    if spec.name == "fgo":
        u[3:] = [1e5, 1e6]  # forces of the scale of the ship
    return x, u


def _blocks(path):
    """(label, block) for every block the package makes, both filter variants included."""
    return [
        ("eso", eso.eso_block()),
        ("los", los.los_block()),
        ("psi_filter", command_filter.command_filter_block()),
        ("psi_filter_ff", command_filter.command_filter_block(rate_feedforward=True)),
        ("fgo", fgo.fgo_block()),
        ("surge", surge.surge_block()),
        ("heading", heading.heading_block()),
        ("alos", alos.alos_block()),
        ("ilos", ilos.ilos_block()),
        ("vessel", vessel.vessel_block()),
        ("vessel_full", vessel_full.vessel_full_block()),
        ("waves", waves.wave_block()),
        ("nav", navigation.nav_filter_block()),
        ("reference", reference.reference_block(path)),
    ]


LABELS = ["eso", "los", "psi_filter", "psi_filter_ff", "fgo", "surge", "heading", "alos", "ilos",
          "vessel", "vessel_full", "waves", "nav", "reference"]  # fmt: skip


@pytest.fixture(scope="module")
def blocks(path):
    return dict(_blocks(path))


def test_every_block_is_a_factory_block(blocks):
    assert sorted(blocks) == sorted(LABELS)
    for label, blk in blocks.items():
        assert isinstance(blk, Block), label
        spec = blk.spec
        assert tuple(blk.input_labels) == spec.inputs and tuple(blk.output_labels) == spec.outputs, label
        assert tuple(blk.state_labels) == spec.states, label
        # the binding is read from the signature: every key read is a parameter of the block
        for fn in (spec.output, spec.update):
            if fn is not None:
                assert set(param_keys(fn)) <= set(blk.params) | set(spec.prepared), (label, fn.__name__)
        assert not set(spec.prepared) & set(blk.params), label  # derived, never stored as parameters
        assert set(spec.smoothing) <= set(blk.params) and all(blk.params[k] == 0.0 for k in spec.smoothing), label


@pytest.mark.parametrize("label", LABELS)
def test_block_pickles_and_round_trips(blocks, path, label):
    blk = blocks[label]
    clone = pickle.loads(pickle.dumps(blk))
    assert clone.spec == blk.spec and clone.name == blk.name
    x, u = _point(blk.spec, path)
    np.testing.assert_array_equal(clone.output(0.0, x, u), blk.output(0.0, x, u))
    if blk.nstates:
        np.testing.assert_array_equal(clone.dynamics(0.0, x, u), blk.dynamics(0.0, x, u))


def _probe(blk, x, u):
    """Numerical dependence ``dep[j, i]`` of output j on input i at (x, u)."""
    y0 = np.asarray(blk.output(0.0, x, u), dtype=float)
    dep = np.zeros((blk.noutputs, blk.ninputs), dtype=bool)
    for i in range(blk.ninputs):
        u1 = np.array(u, dtype=float)
        u1[i] += 1e-3 * (1.0 + abs(u1[i]))
        dep[:, i] = np.asarray(blk.output(0.0, x, u1), dtype=float) != y0
    return dep


@pytest.mark.parametrize("label", LABELS)
def test_declared_feedthrough_equals_a_probe(blocks, path, label):
    # At a generic point (on a curve, off every kink) the declaration is exact:
    # each declared input moves its output and no other input does.
    blk = blocks[label]
    x, u = _point(blk.spec, path)
    declared = blk.spec.feedthrough_matrix()
    assert blk.spec.feedthrough is not None, "every package block declares its feedthrough"
    probed = _probe(blk, x, u)
    bad = [(blk.output_labels[j], blk.input_labels[i]) for j, i in zip(*np.nonzero(declared != probed))]
    assert not bad, f"{label}: declared and probed differ at {bad}"


def test_declared_feedthrough_is_a_superset_where_the_probe_sees_less(path):
    # On a straight part kappa_p = 0, so gamma_p_dot = kappa_p s_dot reads nothing
    # numerically; the declaration keeps the inputs it reads on a curve (a superset).
    blk = reference.reference_block(path)
    s = 1000.0  # on the first straight segment
    xp, yp, th, kp = path.evaluate(s)
    assert kp == 0.0
    probed = _probe(blk, np.array([s]), np.array([xp + 1.0, yp + 2.0, th, 3.0, 0.01]))
    declared = blk.spec.feedthrough_matrix()
    assert np.all(declared >= probed)
    j = blk.output_labels.index("gamma_p_dot")
    assert declared[j].any() and not probed[j].any()


# (block label, key, new value, constant input, initial state)
RUNTIME = [
    ("eso", "lambda1", 5.0, [1.0, 0.0, 3.0, 0.1, 0.0, 0.0], [0.0, 0.0]),
    ("los", "Delta", 50.0, [10.0, 0.3, 0.0], None),
    ("psi_filter", "omega_f", 1.5, [0.5], [0.0, 0.0]),
    ("psi_filter_ff", "zeta_f", 0.4, [0.5, 0.01], [0.0, 0.0]),
    ("fgo", "lambda5", 3.0, [3.0, 0.05, 0.01, 2e5, 1e6], [3.0, 0.0, 0.0, 0.0]),
    ("surge", "k2", 5.0, [3.0, 0.05, 0.01, 2.5, 0.0, 0.0], None),
    ("heading", "a_tsm", 2.0, [0.3, 0.01, 3.0, 0.0, 0.1, 0.0, 0.0, 0.0], None),
    ("alos", "gamma_alos", 1e-4, [30.0, 0.2, 3.0], [0.0]),
    ("ilos", "sigma_ilos", 0.5, [30.0, 0.2, 3.0], [0.0]),
    ("vessel", "mass_scale", 7 / 6, [2e5, 1e6, 0.0, 0.0, 0.0], [0, 0, 0, 2.0, 0.0, 0.0]),
    ("vessel_full", "m23", 0.0, [2e5, 1e6, 0.0, 0.0, 0.0], [0, 0, 0, 2.0, 0.0, 0.0]),
    ("waves", "hs", 2.0, [1.0, -1.0, 0.5, 0.0, 0.0, 0.0], None),
    ("nav", "nav_q_r", 1e-3, [0.3, 0.01], None),
    ("reference", "k1", 2.0, [150.0, 40.0, 0.9, 3.0, 0.02], [200.0]),
]


@pytest.mark.parametrize("label,key,value,u,x0", RUNTIME, ids=[r[0] for r in RUNTIME])
def test_parameter_given_at_simulation_time_takes_effect(blocks, path, label, key, value, u, x0):
    blk = blocks[label]
    T = np.linspace(0.0, 5.0, 51)
    rebuilt = dict(_blocks_with(path, label, {key: value}))[label]
    X0 = 0.0 if x0 is None else x0
    pushed = simulate(blk, T, U=u, X0=X0, params={key: value})
    built = simulate(rebuilt, T, U=u, X0=X0)
    default = simulate(blk, T, U=u, X0=X0)
    np.testing.assert_array_equal(pushed.outputs, built.outputs)
    assert np.max(np.abs(pushed.outputs - default.outputs)) > 0.0, "the parameter changed nothing"
    # and python-control's own call path reads the run-time value too (nav: the gain is derived
    # by the validator, which only the package's entries run)
    if label != "nav":
        x = np.asarray(X0 if x0 is not None else np.zeros(blk.nstates), dtype=float)
        np.testing.assert_array_equal(blk.output(0.0, x, u, params={key: value}), rebuilt.output(0.0, x, u))


def _blocks_with(path, label, params):
    makers = {
        "eso": lambda: eso.eso_block(params),
        "los": lambda: los.los_block(params),
        "psi_filter": lambda: command_filter.command_filter_block(params),
        "psi_filter_ff": lambda: command_filter.command_filter_block(params, rate_feedforward=True),
        "fgo": lambda: fgo.fgo_block(params),
        "surge": lambda: surge.surge_block(params),
        "heading": lambda: heading.heading_block(params),
        "alos": lambda: alos.alos_block(params),
        "ilos": lambda: ilos.ilos_block(params),
        "vessel": lambda: vessel.vessel_block(params),
        "vessel_full": lambda: vessel_full.vessel_full_block(params),
        "waves": lambda: waves.wave_block(params),
        "nav": lambda: navigation.nav_filter_block(params),
        "reference": lambda: reference.reference_block(path, params),
    }
    return [(label, makers[label]())]


def test_a_new_path_is_new_data(path):
    # The same block, another path pushed at simulation time, equals the block built on it.
    from amsv_blocks.planning.path import ReferencePath
    from amsv_blocks.planning.segment import Segment

    arc = ReferencePath.from_segments([Segment(0.0, 0.0, 0.0, (1.0 / 300.0,), 600.0, "spiral")])
    T = np.linspace(0.0, 10.0, 101)
    u = [50.0, 10.0, 0.2, 3.0, 0.0]
    pushed = simulate(reference.reference_block(path), T, U=u, X0=[40.0], params=reference.path_params(arc))
    built = simulate(reference.reference_block(arc), T, U=u, X0=[40.0])
    np.testing.assert_array_equal(pushed.outputs, built.outputs)


@pytest.mark.parametrize("label", LABELS)
def test_unknown_key_at_build_time_is_named(path, label):
    with pytest.raises(ValueError, match="no_such_gain"):
        _blocks_with(path, label, {"no_such_gain": 1.0})


def test_unknown_key_at_simulation_time_is_named(blocks):
    with pytest.raises(ValueError, match="lambda_1"):
        simulate(blocks["eso"], np.linspace(0.0, 1.0, 11), U=0.0, params={"lambda_1": 3.0})
    with pytest.raises(ValueError, match="rho1"):
        simulate(blocks["eso"], np.linspace(0.0, 1.0, 11), U=0.0, params={"rho1": 1.5})


@compilable
def _reads_a_typo(t, x, u, lambda1, lamda2):
    return (x[0] * lambda1 + lamda2,)


@compilable
def _reads_gain(t, x, u, lambda1):
    return (lambda1 * u[0],)


def test_spec_refuses_functions_reading_unknown_keys():
    with pytest.raises(TypeError, match="lamda2"):
        BlockSpec("bad", ("z",), ("a",), ("y",), {"lambda1": 1.0}, output=_reads_a_typo, update=_reads_a_typo)
    with pytest.raises(TypeError, match="unknown signals"):
        BlockSpec("bad", (), ("a",), ("y",), {"lambda1": 1.0}, output=_reads_gain, feedthrough={"y": ("b",)})
    with pytest.raises(TypeError, match="smoothing"):
        BlockSpec("bad", (), ("a",), ("y",), {"lambda1": 1.0}, output=_reads_gain, smoothing={"eps_bad": 0.1})
    with pytest.raises(TypeError, match="update function"):
        BlockSpec("bad", ("z",), ("a",), ("y",), {"lambda1": 1.0}, output=_reads_gain)
    # a correct spec builds, pickles and binds by name
    spec = BlockSpec("gain", (), ("a",), ("y",), {"lambda1": 2.0}, output=_reads_gain, feedthrough={"y": ("a",)})
    blk = make_block(spec, {"lambda1": 3.0})
    assert blk.output(0.0, [], [2.0])[0] == 6.0
    assert pickle.loads(pickle.dumps(blk)).output(0.0, [], [2.0])[0] == 6.0
    assert bind(_reads_gain)(0.0, [], [2.0], {"lambda1": 4.0, "other": 1.0})[0] == 8.0
    with pytest.raises(ValueError, match="lambda9"):
        make_block(spec, {"lambda9": 1.0})
    assert dataclasses.replace(spec, name="g2").name == "g2"


def test_block_functions_compile_with_numba(blocks, path):
    # The compiled backend compiles each block's functions unchanged: check
    # that numba does, and that the compiled value is the Python one.
    numba = pytest.importorskip("numba")
    for label, blk in blocks.items():
        spec = blk.spec
        x, u = _point(spec, path)
        for fn in (spec.output, spec.update):
            if fn is None:
                continue
            full = prepared_params(spec, dict(blk.params))
            args = [full[k] for k in param_keys(fn)]
            args = [v if isinstance(v, np.ndarray) else float(v) for v in args]
            got = numba.njit(fn)(0.0, x, u, *args)
            np.testing.assert_allclose(np.asarray(got, float), np.asarray(fn(0.0, x, u, *args), float), rtol=1e-13, atol=0,
                                       err_msg=f"{label}.{fn.__name__}")  # fmt: skip


@pytest.mark.parametrize("label", [lb for lb in LABELS if lb in ("reference", "psi_filter", "psi_filter_ff")])
def test_declared_state_rates_are_the_update(blocks, path, label):
    # A state whose rate is declared to be an output: the update returns that
    # output bit for bit (the compiled backend reads the output instead).
    blk = blocks[label]
    spec = blk.spec
    assert spec.state_rates, label
    rng = np.random.default_rng(5)
    x, u = _point(spec, path)
    full = prepared_params(spec, dict(blk.params))
    for trial in range(200):
        xt = x * (1.0 + 0.5 * rng.standard_normal(x.size)) if trial else x
        ut = u + (rng.standard_normal(u.size) * np.maximum(1.0, np.abs(u)) * 0.2 if trial else 0.0)
        if label == "reference":
            xt = np.array([rng.uniform(-50.0, path.length + 50.0) if trial else x[0]])  # both ends included
        y = spec.output(0.0, xt, ut, *[full[k] for k in param_keys(spec.output)])
        dx = spec.update(0.0, xt, ut, *[full[k] for k in param_keys(spec.update)])
        for i, name in enumerate(spec.states):
            if name in spec.state_rates:
                assert dx[i] == y[spec.outputs.index(spec.state_rates[name])], (label, name, trial)


def test_prepare_is_computed_from_the_run_parameters():
    # The wave filter's coefficients, derived once per run: from the value of hs
    # the run uses, on the package's simulators and on python-control's own path.
    blk = waves.wave_block()
    spec = blk.spec
    assert spec.prepared == ("wave_omega0", "wave_K_w")
    w0, kw = waves.wave_filter_coefficients(2.0)
    assert w0 == pytest.approx(waves.pm_peak_frequency(2.0), rel=1e-12)
    full = prepared_params(spec, blk.validated_params({"hs": 2.0}))
    assert (full["wave_omega0"], full["wave_K_w"]) == (w0, kw)
    x = np.linspace(0.1, 0.9, 9)
    u = [1.0, -1.0, 0.5, 0.2, 0.1, -0.3]
    got = blk.dynamics(0.0, x, u, params={"hs": 2.0})  # python-control's path: prepare from these params
    assert got[3] == -w0 * w0 * x[0] - 2.0 * waves.PM_FILTER_LAMBDA * w0 * x[3] + kw * u[0]
    assert not np.array_equal(got, blk.dynamics(0.0, x, u))  # the default hs gives other coefficients
    T = np.linspace(0.0, 5.0, 51)
    for backend in ("python", "numba"):
        a = simulate(blk, T, U=u, params={"hs": 2.0}, backend=backend)
        b = simulate(waves.wave_block({"hs": 2.0}), T, U=u, backend=backend)
        np.testing.assert_array_equal(a.outputs, b.outputs)


def _prep(p):
    return {"g2": 2.0 * p["lambda1"]}


@compilable
def _reads_prepared(t, x, u, g2):
    return (g2 * u[0],)


def test_spec_checks_prepare_and_state_rates():
    with pytest.raises(TypeError, match="prepare function"):
        BlockSpec("bad", (), ("a",), ("y",), {"lambda1": 1.0}, output=_reads_prepared, prepared=("g2",))
    with pytest.raises(TypeError, match="g2"):
        BlockSpec("bad", (), ("a",), ("y",), {"lambda1": 1.0}, output=_reads_prepared)
    with pytest.raises(TypeError, match="also parameters"):
        BlockSpec("bad", (), ("a",), ("y",), {"lambda1": 1.0, "g2": 1.0}, output=_reads_prepared, prepare=_prep, prepared=("g2",))
    with pytest.raises(TypeError, match="state_rates"):
        BlockSpec("bad", (), ("a",), ("y",), {"lambda1": 1.0}, output=_reads_gain, state_rates={"z": "y"})
    spec = BlockSpec("prep", (), ("a",), ("y",), {"lambda1": 1.5}, output=_reads_prepared, prepare=_prep, prepared=("g2",),
                     feedthrough={"y": ("a",)})
    blk = make_block(spec)
    assert "g2" not in blk.params and blk.output(0.0, [], [2.0])[0] == 6.0
    assert blk.output(0.0, [], [2.0], params={"lambda1": 4.0})[0] == 16.0
    assert pickle.loads(pickle.dumps(blk)).output(0.0, [], [2.0])[0] == 6.0
    for backend in ("python", "numba"):
        r = simulate(blk, [0.0, 1.0], U=2.0, params={"lambda1": 4.0}, backend=backend)
        assert r.outputs["y"][0] == 16.0
    liar = BlockSpec("liar", (), ("a",), ("y",), {"lambda1": 1.5}, output=_reads_gain, prepare=_prep, prepared=("g3",))
    with pytest.raises(TypeError, match="declared"):
        prepared_params(liar, {"lambda1": 1.0})
