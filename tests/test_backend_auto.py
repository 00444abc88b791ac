"""``backend="auto"``: a short run of a loop not yet compiled runs on the Python backend,
a long one (or one whose kernel is at hand) on numba; the numbers are the same."""

import numpy as np

from amsv_blocks._compiled import compiled_loop
from amsv_blocks._factory import BlockSpec, compilable, make_block
from amsv_blocks.simulate import AUTO_COMPILE_STEPS, simulate

LAG_PARAMS = {"tau_lag_auto": 2.0}  # s


@compilable
def lag_update(t, x, u, tau_lag_auto):
    return ((u[0] - x[0]) / tau_lag_auto,)


@compilable
def lag_output(t, x, u):
    return (x[0],)


@compilable
def lag2_update(t, x, u, tau_lag_auto):
    return ((u[0] - x[0]) / tau_lag_auto, (x[0] - x[1]) / tau_lag_auto)  # two lags in series


LAG2 = BlockSpec("lag_auto2", ("y1", "y2"), ("u",), ("y",), LAG_PARAMS, lag_output, lag2_update, feedthrough={})
LAG = BlockSpec("lag_auto", ("y",), ("u",), ("y",), LAG_PARAMS, lag_output, lag_update, feedthrough={})


def _compiled(blk):
    return len(compiled_loop(blk).module.run.signatures) > 0


def test_short_run_skips_the_compile_and_a_long_one_pays_it(tmp_path, monkeypatch):
    monkeypatch.setenv("AMSV_BLOCKS_CACHE_DIR", str(tmp_path))  # an empty disk cache
    blk = make_block(LAG, None, name="lag_auto")
    short = np.linspace(0.0, 10.0, 101)  # 100 steps
    res = simulate(blk, short, U=1.0)
    assert not _compiled(blk), "a 100-step run compiled the kernel"
    # the analytic step response of a first-order lag, to RK4's accuracy at h = 0.1, tau = 2
    np.testing.assert_allclose(res.outputs[0], 1.0 - np.exp(-short / 2.0), atol=1e-6)
    long_T = np.linspace(0.0, 10.0, AUTO_COMPILE_STEPS + 1)
    simulate(blk, long_T, U=1.0)
    assert _compiled(blk)
    # many short runs of one structure pay for the compile once their steps reach the bound
    other = make_block(LAG2, None, name="lag_auto2")
    n_runs = AUTO_COMPILE_STEPS // 100
    for _ in range(n_runs - 1):
        simulate(other, short, U=1.0)
    assert not _compiled(other)
    simulate(other, short, U=1.0)
    assert _compiled(other)
    # once compiled, short runs use the kernel, with the Python backend's numbers bit for bit
    again = simulate(blk, short, U=1.0)
    python = simulate(blk, short, U=1.0, backend="python")
    assert np.array_equal(again.outputs, python.outputs) and np.array_equal(again.outputs, res.outputs)
