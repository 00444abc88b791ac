"""Benchmark: the one-pass RK4 simulator against python-control's own paths.

Measured in one process on the paper's FT-ESO-LOS loop (14 blocks' worth of
states through ``interconnect``):

1. one right-hand-side evaluation: ``LoopEvaluator.rhs`` against the
   interconnected system's ``_rhs`` (python-control's sweeps);
2. a short closed-loop run: ``simulate`` (RK4, dt = 0.05 s) against
   ``control.input_output_response`` on the same system and inputs (RK45,
   rtol 1e-6), with the largest difference in ``y_e`` between them;
3. the real-time factor of ``simulate`` over that run.

Run ``python -m benchmarks.bench_simulate [--t-final 30]``; it prints
medians and ratios, it asserts nothing about time.
"""

from __future__ import annotations

import argparse
import time
import warnings

import control as ct
import numpy as np

from benchmarks.timing import median_time
from amsv_blocks.simulate import LoopEvaluator, _as_input_array, _as_state_vector, simulate


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-final", type=float, default=30.0, help="simulated time of the run comparison (s)")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore", UserWarning)
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.run import input_signals, scenario_initial_state
    from amsv_blocks.systems.scenario import PAPER_SCENARIO as sc

    loop = build_loop("ft-eso-los", sc.path(), sc.block_params("ft-eso-los"))
    ev = LoopEvaluator(loop)
    x = _as_state_vector(loop, scenario_initial_state(loop, sc))
    u = np.zeros(loop.ninputs)
    u[loop.input_labels.index("u_ref")] = sc.u_cruise

    t_one = median_time(lambda: ev.rhs(0.0, x, u), 7, 300)
    t_ct = median_time(lambda: loop._rhs(0.0, x, u), 7, 30)
    print(f"rhs evaluation: one-pass {t_one * 1e6:.1f} us, interconnect {t_ct * 1e6:.1f} us, ratio {t_ct / t_one:.1f}x")

    dt = sc.dt_s
    T = np.arange(0.0, args.t_final + 0.5 * dt, dt)
    U = _as_input_array(loop, input_signals(sc, T, sc.seed), T.size)
    X0 = scenario_initial_state(loop, sc)
    t0 = time.perf_counter()
    ours = simulate(loop, T, U, X0)
    w_ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    ref = ct.input_output_response(
        loop, T, U, _as_state_vector(loop, X0), solve_ivp_method="RK45", solve_ivp_kwargs={"rtol": 1e-6, "atol": 1e-8, "max_step": dt}
    )
    w_ref = time.perf_counter() - t0
    diff = np.max(np.abs(np.asarray(ours.outputs["y_e"]) - np.asarray(ref.outputs["y_e"])))
    print(
        f"{args.t_final:.0f} s run: simulate {w_ours:.2f} s (real-time factor {args.t_final / w_ours:.0f}), "
        f"input_output_response {w_ref:.2f} s (real-time factor {args.t_final / w_ref:.1f}), ratio {w_ref / w_ours:.1f}x"
    )
    print(f"largest |y_e| difference between the two: {diff:.3g} m (inputs held vs interpolated, and solver error)")


if __name__ == "__main__":
    main()
