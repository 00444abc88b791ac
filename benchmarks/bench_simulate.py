"""Benchmark: the simulation backends on the paper's FT-ESO-LOS loop.

Measured in one process (plus two short subprocesses for the compile times)
on ``amsv_blocks.systems.scenario.PAPER_SCENARIO`` over the full path at its
``dt_s`` (0.0125 s):

0. the generated kernel (``simulate(..., backend="numba")``) against the
   hand-fused kernel of the same loop (``benchmarks/hand_fused.py``: the same
   parameters and operation order, every quantity computed once per stage),
   first checked to give the same trajectory bit for bit, then timed in
   turns (generated, hand-fused, generated, ...; ``--pairs``, default 7),
   medians of the wall and the thread's CPU time per step and their ratio,
   on a line naming 'hand-fused' (the machine is shared: the CPU time is
   what a quiet core would take, the pairs in turns cancel slow drifts);
   ``--kernel-only`` stops there;
1. one right-hand side: ``LoopEvaluator.rhs`` against the interconnected
   system's ``dynamics`` (python-control's sweeps);
2. the full run: the python backend's wall time, the numba backend's warm
   wall time (median of three), and ``input_output_response`` (RK45, rtol
   1e-6) on a short run scaled to the full length; their ratios and
   real-time factors;
3. the numba backend's compile time cold (a subprocess with an empty cache
   directory) and from the cache (a second subprocess);
4. a batch of seeds (``simulate_batch``, default 64 on 2 threads) against
   the same runs one after the other on one thread.

Run ``python -m benchmarks.bench_simulate [--t-final S] [--batch 64]``; it
prints times and ratios and asserts nothing about them. While a block of the
loop is not a factory block the numba parts are skipped with the reason.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
import warnings

import control as ct
import numpy as np

from amsv_blocks.simulate import LoopEvaluator, _as_input_array, _as_state_vector, _not_compilable, simulate, simulate_batch
from benchmarks.timing import median_time

_COMPILE_SCRIPT = textwrap.dedent(
    """
    import json, time, warnings
    import numpy as np
    warnings.simplefilter("ignore", UserWarning)
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.start import scenario_initial_state
    from amsv_blocks.systems.scenario import PAPER_SCENARIO as sc
    from amsv_blocks.simulate import simulate
    from amsv_blocks._compiled import compiled_loop
    loop = build_loop("ft-eso-los", sc.path(), sc.block_params("ft-eso-los"), **sc.loop_options())
    X0 = scenario_initial_state(loop, sc)
    t0, c0 = time.perf_counter(), time.process_time()
    simulate(loop, np.arange(0.0, 1.0, sc.dt_s), {"u_ref": sc.u_cruise}, X0, backend="numba")
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    print(json.dumps({"wall": wall, "cpu": cpu, "compiled": compiled_loop(loop).compilations()}))
    """
)


def _compile_subprocess(cache: str) -> dict:
    env = dict(os.environ, AMSV_BLOCKS_CACHE_DIR=cache)
    out = subprocess.run([sys.executable, "-c", _COMPILE_SCRIPT], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _wall(fn):
    """``(wall s, cpu s, result)`` of ``fn()``: the CPU time shows what a busy machine hides."""
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - t0, time.process_time() - c0, out


def _per_step(fn, steps):
    """``(wall, thread cpu)`` seconds per step of ``fn()``."""
    t0, c0 = time.perf_counter(), time.thread_time()
    fn()
    return (time.perf_counter() - t0) / steps, (time.thread_time() - c0) / steps


def hand_fused_comparison(loop, T, U, X0, pairs=7):
    """Generated against hand-fused on one run: the check and the timing, printed; returns the ratios.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        The FT-ESO-LOS loop with the scenario's options.
    T, U, X0 :
        The run (one RK4 step per interval of ``T``).
    pairs : int
        Timed pairs, in turns.

    Returns
    -------
    dict
        Medians per step (s) and their ratios.
    """
    from amsv_blocks._compiled import compiled_loop
    from amsv_blocks.simulate import resolve_params
    from benchmarks.hand_fused import hand_fused

    x0 = _as_state_vector(loop, X0)
    steps = T.size - 1
    kern = compiled_loop(loop)
    h = float(T[1] - T[0])

    def generated():
        # what hand_fused does too: resolve and pack the parameters, allocate the records, run
        return kern.run(T, U, x0, resolve_params(loop), h, 1, [])

    r = simulate(loop, T, U, X0, backend="numba")  # compiles or loads both first
    Xh, Yh, stop = hand_fused(loop, T, U, x0)
    same = stop == -1 and np.array_equal(Yh.T, np.asarray(r.outputs)) and np.array_equal(Xh.T, np.asarray(r.states))
    gen, hand, full = [], [], []
    for _ in range(pairs):
        gen.append(_per_step(generated, steps))
        hand.append(_per_step(lambda: hand_fused(loop, T, U, x0), steps))
    for _ in range(3):
        full.append(_per_step(lambda: simulate(loop, T, U, X0, backend="numba"), steps))
    g_wall, g_cpu = (statistics.median(v) for v in zip(*gen))
    h_wall, h_cpu = (statistics.median(v) for v in zip(*hand))
    s_wall, s_cpu = (statistics.median(v) for v in zip(*full))
    print(f"generated vs hand-fused kernel, {steps} RK4 steps, {pairs} pairs in turns, medians: "
          f"generated {g_wall * 1e6:.2f} us/step wall ({g_cpu * 1e6:.2f} cpu), hand-fused {h_wall * 1e6:.2f} us/step wall "
          f"({h_cpu * 1e6:.2f} cpu); ratio {g_wall / h_wall:.2f} wall, {g_cpu / h_cpu:.2f} cpu; "
          f"same trajectory bit for bit: {same}")
    print(f"simulate(backend='numba') with its result object (median of 3): {s_wall * 1e6:.2f} us/step wall "
          f"({s_cpu * 1e6:.2f} cpu), real-time factor {h / s_wall:.0f}")
    return {"generated_wall": g_wall, "generated_cpu": g_cpu, "hand_wall": h_wall, "hand_cpu": h_cpu,
            "ratio_wall": g_wall / h_wall, "ratio_cpu": g_cpu / h_cpu, "same": same, "simulate_wall": s_wall}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-final", type=float, default=None, help="simulated time of the full run (s); default the whole path")
    ap.add_argument("--short", type=float, default=20.0, help="simulated time of the input_output_response run (s)")
    ap.add_argument("--batch", type=int, default=64, help="seeds in the batch comparison")
    ap.add_argument("--batch-t-final", type=float, default=300.0, help="simulated time of each batch case (s)")
    ap.add_argument("--threads", type=int, default=2, help="threads of the batch")
    ap.add_argument("--pairs", type=int, default=7, help="timed pairs of the generated / hand-fused comparison")
    ap.add_argument("--kernel-only", action="store_true", help="only the generated / hand-fused comparison")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore", UserWarning)
    from amsv_blocks.systems.loops import build_loop
    from amsv_blocks.systems.start import input_signals, scenario_initial_state
    from amsv_blocks.systems.scenario import PAPER_SCENARIO as sc

    loop = build_loop("ft-eso-los", sc.path(), sc.block_params("ft-eso-los"), **sc.loop_options())
    X0 = scenario_initial_state(loop, sc)
    dt = sc.dt_s
    t_full = sc.t_final() if args.t_final is None else args.t_final
    T = np.arange(0.0, t_full + 0.5 * dt, dt)
    U = _as_input_array(loop, input_signals(sc, T, sc.seed), T.size)
    print(f"loop ft-eso-los: {loop.nstates} states, {len(loop.syslist)} blocks; {t_full:.0f} s at dt = {dt} s ({T.size - 1} steps)")
    if _not_compilable(loop) is None:
        hand_fused_comparison(loop, T, U, X0, args.pairs)
    if args.kernel_only:
        return

    ev = LoopEvaluator(loop)
    x = _as_state_vector(loop, X0)
    t_one = median_time(lambda: ev.rhs(0.0, x, U[:, 0]), 7, 300)
    t_ct = median_time(lambda: loop.dynamics(0.0, x, U[:, 0]), 7, 30)
    print(f"rhs evaluation: one-pass {t_one * 1e6:.1f} us, interconnect {t_ct * 1e6:.1f} us, ratio {t_ct / t_one:.1f}x")

    w_py, c_py, r_py = _wall(lambda: simulate(loop, T, U, X0, backend="python"))
    print(f"python backend: {w_py:.2f} s wall ({c_py:.2f} s cpu), real-time factor {t_full / w_py:.0f}")

    Ts = T[T <= args.short + 1e-9]
    w_io, c_io, _ = _wall(lambda: ct.input_output_response(
        loop, Ts, U[:, : Ts.size], x, solve_ivp_method="RK45", solve_ivp_kwargs={"rtol": 1e-6, "atol": 1e-8, "max_step": dt}))
    w_io_full = w_io * t_full / Ts[-1]
    print(f"input_output_response: {w_io:.2f} s wall ({c_io:.2f} s cpu) for {Ts[-1]:.0f} s, scaled to {t_full:.0f} s: {w_io_full:.0f} s "
          f"(real-time factor {Ts[-1] / w_io:.1f}); python backend {w_io_full / w_py:.0f}x faster")

    reason = _not_compilable(loop)
    if reason is not None:
        print(f"numba backend: skipped ({reason})")
        return

    with tempfile.TemporaryDirectory() as cache:
        cold = _compile_subprocess(cache)
        warm = _compile_subprocess(cache)
    print(f"numba compile (new process, 1 s run): cold {cold['wall']:.2f} s wall ({cold['cpu']:.2f} s cpu, "
          f"{cold['compiled']} compiled), from the cache {warm['wall']:.2f} s wall ({warm['cpu']:.2f} s cpu, {warm['compiled']} compiled)")

    simulate(loop, T[:3], U[:, :3], X0, backend="numba")  # compile or load in this process
    walls, cpus = [], []
    for _ in range(3):
        w, c, r_nb = _wall(lambda: simulate(loop, T, U, X0, backend="numba"))
        walls.append(w)
        cpus.append(c)
    w_nb, c_nb = statistics.median(walls), statistics.median(cpus)
    worst = max(float(np.max(np.abs(np.asarray(r_nb.outputs[s]) - np.asarray(r_py.outputs[s])))
                     / max(1e-12, float(np.max(np.abs(np.asarray(r_py.outputs[s])))))) for s in loop.output_labels)
    print(f"numba backend (warm, median of 3): {w_nb:.3f} s wall ({c_nb:.3f} s cpu), real-time factor {t_full / w_nb:.0f} "
          f"({t_full / c_nb:.0f} per cpu s); "
          f"{w_py / w_nb:.0f}x the python backend, {w_io_full / w_nb:.0f}x input_output_response; "
          f"largest relative output difference to python {worst:.2g}")

    n, tb = args.batch, args.batch_t_final
    Tb = T[T <= tb + 1e-9]
    seeds = list(range(1, n + 1))
    Ub = [input_signals(sc, Tb, s) for s in seeds]
    # Warm both paths first: the first batch call pays page faults on its result arrays.
    simulate_batch(loop, Tb, Ub[:2], X0, threads=args.threads)
    w_single, _c, singles = _wall(lambda: [simulate(loop, Tb, u, X0, backend="numba") for u in Ub])
    w_one, _c, _b = _wall(lambda: simulate_batch(loop, Tb, Ub, X0, threads=1))
    w_batch, _c, batch = _wall(lambda: simulate_batch(loop, Tb, Ub, X0, threads=args.threads))
    same = all(np.array_equal(batch.outputs["y_e"][i], np.asarray(singles[i].outputs["y_e"])) for i in range(n))
    print(f"batch of {n} seeds x {tb:.0f} s: {n} single runs {w_single:.2f} s, simulate_batch on 1 thread {w_one:.2f} s, "
          f"on {args.threads} threads {w_batch:.2f} s: {w_single / w_batch:.2f}x the single runs' throughput, "
          f"{w_one / w_batch:.2f}x one thread's ({n * tb / w_batch:.0f} simulated s per s); "
          f"cases equal to single runs: {same}")


if __name__ == "__main__":
    main()
