"""Fixed-step simulation of interconnected systems, one pass per evaluation.

``control.input_output_response`` evaluates an ``interconnect``-ed system by
sweeping every block's output function until the signals stop changing, and
its adaptive solvers stall on the paper's non-smooth ``sig^a`` / ``sgn``
terms. This module simulates the *same* system object with

* a one-pass evaluator: each block's output function is called in an order
  found once from the signal-level dependency graph (which outputs of a block
  depend on which of its inputs, probed numerically when the evaluator is
  built), so every right-hand side costs one call per block instead of
  several sweeps;
* classic fourth-order Runge-Kutta over the *whole* state vector (never per
  block: that is first-order across the coupling), with the inputs held
  constant over each interval of the time grid and an optional finer inner
  step;
* divergence detection: a non-finite state or a guarded output beyond its
  bound stops the run with ``SimulationDiverged``, naming the time and
  the signal.

The result is a ``control.TimeResponseData``, read by signal name just as
the result of ``input_output_response``.

Two backends run this scheme: ``"python"`` (``LoopEvaluator`` of
``amsv_blocks._evaluator``, the reference) and ``"numba"`` (the same step
generated as source for the loop's structure and compiled,
``amsv_blocks._compiled``), for systems whose blocks are all factory blocks
(``amsv_blocks._factory``). ``simulate_batch``
runs many cases of one loop (gains, masses, seeds, starts) in compiled code
over several threads.
"""

from __future__ import annotations

import dataclasses
import math
import os
import warnings
from collections.abc import Mapping, Sequence

import control as ct
import numpy as np

from ._evaluator import (
    LoopEvaluator,
    as_input_array,
    as_state_vector,
    leaf_subsystems,
    resolve_params,
    system_param_keys,
)

__all__ = [
    "SimulationDiverged",
    "AUTO_COMPILE_STEPS",
    "BackendFallbackWarning",
    "LoopEvaluator",
    "BatchResult",
    "simulate",
    "simulate_batch",
    "system_param_keys",
    "resolve_params",
]

BACKENDS = ("auto", "python", "numba")
#: ``backend="auto"`` compiles a loop only where compiling pays. A new loop structure takes
#: 5-15 s to compile on a 2-core machine; the Python backend runs the paper's loop at about
#: 0.15 ms per RK4 step, so runs of a structure that add up to fewer steps than this (about
#: 3 s in Python) finish sooner there, unless its kernel is already compiled or on disk.
#: (Paying for the compile once the Python steps reach it costs at most twice the best choice.)
AUTO_COMPILE_STEPS = 20_000
_PYTHON_STEPS: dict = {}  # kernel key -> RK4 steps this process ran on the Python backend


class SimulationDiverged(RuntimeError):
    """A simulation stopped because a signal became non-finite or ran away.

    Parameters
    ----------
    time : float
        Simulation time (s) at which the problem was seen.
    signal : str
        Name of the offending state or output.
    value : float
        Its value there.
    reason : str
        What was seen ("non-finite state", "|y_e| exceeded 500", ...).
    """

    def __init__(self, time: float, signal: str, value: float, reason: str):
        self.time, self.signal, self.value, self.reason = float(time), signal, float(value), reason
        super().__init__(f"simulation diverged at t = {time:.3f} s: {signal} = {value:.6g} ({reason})")

    def __reduce__(self):
        # Picklable (process pools), notes included.
        return (type(self), (self.time, self.signal, self.value, self.reason), {"__notes__": getattr(self, "__notes__", [])})


class BackendFallbackWarning(UserWarning):
    """``backend="auto"`` ran the Python backend: a block cannot be compiled."""


def _time_grid(T, dt):
    """``(T, hs, nsub)``: the checked grid, the inner step and steps per interval."""
    T = np.asarray(T, dtype=float).ravel()
    if T.size < 2 or not np.all(np.isfinite(T)):
        raise ValueError("simulate: T needs at least two finite times")
    steps = np.diff(T)
    h = steps[0]
    if h <= 0 or not np.allclose(steps, h, rtol=1e-9, atol=1e-12 * max(1.0, abs(T[-1]))):
        raise ValueError("simulate: T must be uniform and increasing")
    if dt is not None and not (math.isfinite(float(dt)) and float(dt) > 0):
        raise ValueError(f"simulate: dt must be a positive number, got {dt!r}")
    nsub = 1 if dt is None else max(1, math.ceil(h / float(dt) - 1e-9))
    return T, h / nsub, nsub


def _checked_inputs(sys, U, n):
    Uarr = as_input_array(sys, 0.0 if U is None else U, n)
    if not np.all(np.isfinite(Uarr)):
        bad = int(np.argwhere(~np.isfinite(Uarr))[0][0])
        raise ValueError(f"simulate: input {sys.input_labels[bad]!r} has non-finite values")
    return np.ascontiguousarray(Uarr, dtype=float)


def _guards(sys, divergence):
    """``[(output index, name, bound)]`` of the guarded outputs."""
    guards = []
    for name, bound in (divergence or {}).items():
        if name not in sys.output_labels:
            raise ValueError(f"divergence: unknown output {name!r}; outputs are {sys.output_labels}")
        b = float(bound)
        if math.isnan(b) or b <= 0:
            raise ValueError(f"divergence: bound of {name!r} must be > 0, got {bound!r}")
        guards.append((sys.output_labels.index(name), name, b))
    return guards


def _not_compilable(sys):
    """Name of the first block the numba backend cannot take, or None."""
    for sub in leaf_subsystems(sys):
        if getattr(sub, "spec", None) is None:
            return f"block {sub.name!r} ({type(sub).__name__}) is not a factory block"
    return None


def _choose_backend(sys, backend, steps=None):
    """``"python"`` or ``"numba"`` for ``backend``, warning or raising as documented.

    ``steps`` (the run's RK4 steps) lets ``"auto"`` skip compiling a short run.
    """
    if backend not in BACKENDS:
        raise ValueError(f"simulate: backend must be one of {BACKENDS}, got {backend!r}")
    if backend == "python":
        return "python"
    reason = _not_compilable(sys)
    if reason is None:
        try:
            import numba  # noqa: F401
        except ImportError:  # pragma: no cover - numba is a dependency
            reason = "numba is not installed"
    if reason is None:
        if backend == "auto" and steps is not None and steps < AUTO_COMPILE_STEPS:
            from ._compiled import compiled_loop

            try:
                kern = compiled_loop(sys)
            except Exception:  # the numba path reports (or falls back) as usual
                return "numba"
            done = _PYTHON_STEPS.get(kern.key, 0)
            if not kern.ready() and done + steps < AUTO_COMPILE_STEPS:
                _PYTHON_STEPS[kern.key] = done + steps
                return "python"
        return "numba"
    if backend == "numba":
        raise TypeError(f"simulate: the numba backend cannot run {sys.name!r}: {reason}")
    warnings.warn(f"simulate: running {sys.name!r} on the python backend: {reason}", BackendFallbackWarning, stacklevel=3)
    return "python"


def _progress_bar(progress, total, desc):
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="step", leave=False)


def _bad_value(status, j, x, y, guards):
    """The offending value of a stop (1 output, 2 guard, 3 state) from the state and outputs there."""
    if status == 3:
        return x[j]
    return y[j if status == 1 else guards[j][0]]


def _keep_rows(sys, keep, who):
    """``(output names, state names, output rows, state rows)`` that ``keep`` names (None: all)."""
    y_names, x_names = list(sys.output_labels), list(sys.state_labels)
    if keep is None:
        return y_names, x_names, list(range(len(y_names))), list(range(len(x_names)))
    if isinstance(keep, str):
        raise ValueError(f"{who}: keep must be a list of signal names, got the string {keep!r}")
    keep = [str(k) if str(k) in y_names else str(k).replace(".", "_") for k in keep]
    unknown = [k for k in keep if k not in y_names and k not in x_names]
    if unknown:
        raise ValueError(f"{who}: keep names unknown signal(s) {unknown}; outputs {y_names}, states {x_names}")
    ys = [k for k in y_names if k in keep]
    xs = [k for k in x_names if k in keep and k not in ys]
    return ys, xs, [sys.output_labels.index(k) for k in ys], [sys.state_labels.index(k) for k in xs]


def _check_every(every, who):
    """``every`` as a positive int (a record every ``every`` samples of ``T``)."""
    if isinstance(every, (bool, np.bool_)) or not isinstance(every, (int, np.integer)) or every < 1:
        raise ValueError(f"{who}: every must be a positive integer, got {every!r}")
    return int(every)


def _diverged(sys, T, status, k, j, value, guards):
    """The ``SimulationDiverged`` of a kernel status (1 output, 2 guard, 3 state)."""
    if status == 1:
        return SimulationDiverged(T[k], sys.output_labels[j], value, "non-finite output")
    if status == 2:
        _idx, name, bound = guards[j]
        return SimulationDiverged(T[k], name, value, f"|{name}| exceeded {bound:g}")
    return SimulationDiverged(T[k], sys.state_labels[j], value, "non-finite state")


def _run_python(ev, T, Uarr, x, hs, nsub, guards, bar, keep_x=None, keep_y=None, every=1):
    """The reference RK4 loop; returns ``(X, Y, None)`` or ``(X, Y, (status, k, j, x, y))``.

    ``X``, ``Y`` are ``(records, kept rows)``: sample ``k`` of ``T`` is record
    ``k // every`` when ``k % every == 0``; ``y`` the outputs at the stop.
    """
    n = T.size
    kx = list(range(ev.nstates)) if keep_x is None else list(keep_x)
    ky = list(range(ev.noutputs)) if keep_y is None else list(keep_y)
    nrec = (n - 1) // every + 1
    X = np.empty((nrec, len(kx)))
    Y = np.empty((nrec, len(ky)))
    f = ev.rhs
    tick = max(1, (n - 1) // 100)
    for k in range(n):
        t = T[k]
        u = Uarr[:, k]
        # The recorded output and the first RK4 stage share one signal evaluation.
        y, k1 = ev.output_and_rhs(t, x, u)
        if not np.all(np.isfinite(y)):
            return X, Y, (1, k, int(np.argwhere(~np.isfinite(y))[0][0]), x, y)
        for g, (j, _name, bound) in enumerate(guards):
            if abs(y[j]) > bound:
                return X, Y, (2, k, g, x, y)
        if k % every == 0:
            X[k // every] = x[kx]
            Y[k // every] = y[ky]
        if k == n - 1:
            break
        for i in range(nsub):
            ti = t + i * hs
            if i:
                k1 = f(ti, x, u)
            k2 = f(ti + 0.5 * hs, x + 0.5 * hs * k1, u)
            k3 = f(ti + 0.5 * hs, x + 0.5 * hs * k2, u)
            k4 = f(ti + hs, x + hs * k3, u)
            x = x + (hs / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if not np.all(np.isfinite(x)):
            return X, Y, (3, k + 1, int(np.argwhere(~np.isfinite(x))[0][0]), x, y)
        if bar is not None and (k + 1) % tick == 0:
            bar.update(tick)
    return X, Y, None


class _CompileFailure(Exception):
    """The numba backend could not compile a block (wraps the reason)."""


def _run_numba(sys, T, Uarr, x, block_params, hs, nsub, guards, bar, keep_x=None, keep_y=None, every=1):
    """The compiled run; a block it cannot compile raises ``_CompileFailure``."""
    from numba.core.errors import NumbaError

    from ._compiled import NotCompilable, compiled_loop

    try:
        return compiled_loop(sys).run(T, Uarr, x, block_params, hs, nsub, guards, bar, keep_x, keep_y, every)
    except NotCompilable as exc:
        raise _CompileFailure(str(exc)) from exc
    except NumbaError as exc:  # a block function numba cannot type
        first = next((ln.strip() for ln in str(exc).splitlines() if ln.strip()), type(exc).__name__)
        raise _CompileFailure(f"numba could not compile it ({first})") from exc


def _response(sys, T, Y, X, Uarr, params, y_names, x_names):
    """The ``TimeResponseData`` of row-major records, without copying them.

    ``TimeResponseData`` copies every array it is given (``np.array``): on the
    paper's full run that is 90 MB, a third of the compiled run's time. It is
    built on the first sample (so its checks of shapes and labels run) and
    then given the whole records: ``t``, ``y``, ``x``, ``u`` (its public
    attributes) become ``T`` and transposed views of ``Y``, ``X``.
    """
    resp = ct.TimeResponseData(
        T[:1],
        Y.T[:, :1],
        X.T[:, :1],
        Uarr[:, :1],
        output_labels=list(y_names),
        state_labels=list(x_names),
        input_labels=list(sys.input_labels),
        sysname=sys.name,
        params=dict(params or {}),
        return_x=True,
        transpose=False,
        issiso=False,
        squeeze=False,
    )
    resp.t, resp.y, resp.x, resp.u = np.asarray(T), Y.T, X.T, np.asarray(Uarr)
    return resp


def simulate(
    sys,
    T,
    U=None,
    X0=None,
    params: Mapping | None = None,
    dt: float | None = None,
    backend: str = "auto",
    divergence: Mapping[str, float] | None = None,
    progress: bool = False,
    keep: Sequence[str] | None = None,
    every: int = 1,
) -> ct.TimeResponseData:
    """Simulate ``sys`` on the time grid ``T`` with fixed-step RK4.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        A block or an ``interconnect``-ed system (continuous time).
    T : array_like
        Uniform, increasing time grid (s); outputs are returned there.
    U : float, array_like or dict, optional
        Inputs: a scalar, one value per input, an ``(ninputs, len(T))``
        array, or a mapping from input name to a scalar or a time series.
        Inputs are held constant over each interval of ``T``. Default 0.
    X0 : float, array_like or dict, optional
        Initial state: a scalar, a full vector, a list of per-block pieces,
        or a mapping from state name (``"vessel.x"`` or ``"vessel_x"``) to
        value, the rest zero. Default 0.
    params : dict, optional
        Parameter overrides for any block, checked by the blocks' own
        validators.
    dt : float, optional
        Inner RK4 step (s); each interval of ``T`` is split into
        ``ceil(dT / dt)`` equal steps. Default: the grid step.
    backend : {"auto", "python", "numba"}
        ``"python"``: the reference evaluator (``LoopEvaluator``).
        ``"numba"``: the same scheme compiled for the loop's structure
        (every block must be a factory block; parameters, inputs and
        initial states are data, so changing them never recompiles; the
        compiled code is cached on disk). ``"auto"``: numba when every block
        is a factory block and compiling pays (the runs of this loop structure in
        this process reach ``AUTO_COMPILE_STEPS`` RK4 steps, or its kernel
        is already compiled or in the disk cache), python for short runs of
        a loop not yet compiled (the same numbers: the backends agree bit
        for bit), and python with a ``BackendFallbackWarning`` naming
        the first block that is not a factory block.
    divergence : dict, optional
        ``{output_name: bound}``: stop when ``|output| > bound``.
    progress : bool
        Show a progress bar (tqdm) over the time grid.
    keep : sequence of str, optional
        Names of the outputs and states to record (an output's name, or a
        state's, ``"vessel.x"`` or ``"vessel_x"``; a name that is both is
        the output). Default: every output and state. Only these are
        stored, so memory follows what is kept; divergence checks still
        see every output.
    every : int
        Record every ``every``-th sample of ``T`` (``T[::every]``, the
        first included; the last only when ``every`` divides
        ``len(T) - 1``). The integration and the checks run on the whole
        grid: the records equal the full run's ``[::every]`` bit for bit.
        Default 1.

    Returns
    -------
    control.TimeResponseData
        With ``outputs``, ``states`` and ``inputs`` addressable by name
        (the kept ones, at the recorded times).

    Raises
    ------
    SimulationDiverged
        A state or output became NaN/inf or a guarded output passed its
        bound; the message names the time and the signal.
    ValueError
        A bad time grid, input, initial state, backend, unknown parameter
        key (the message lists the system's keys) or parameter value (the
        message names it), a ``keep`` name the system lacks, an ``every``
        that is not a positive integer.
    TypeError
        ``backend="numba"`` with a block that is not a factory block (the
        message names it).
    """
    if not sys.isctime():
        raise ValueError("simulate: the system must be continuous-time")
    every = _check_every(every, "simulate")
    y_names, x_names, keep_y, keep_x = _keep_rows(sys, keep, "simulate")
    T, hs, nsub = _time_grid(T, dt)
    n = T.size
    Uarr = _checked_inputs(sys, U, n)
    x = as_state_vector(sys, 0.0 if X0 is None else X0)
    guards = _guards(sys, divergence)
    chosen = _choose_backend(sys, backend, steps=(n - 1) * nsub)
    bar = _progress_bar(progress, n - 1, sys.name)
    try:
        if chosen == "numba":
            try:
                X, Y, bad = _run_numba(sys, T, Uarr, x, resolve_params(sys, params), hs, nsub, guards, bar, keep_x, keep_y, every)
            except _CompileFailure as exc:
                if backend == "numba":
                    raise TypeError(f"simulate: the numba backend cannot run {sys.name!r}: {exc}") from exc
                warnings.warn(f"simulate: running {sys.name!r} on the python backend: {exc}", BackendFallbackWarning, stacklevel=2)
                chosen = "python"
        if chosen == "python":
            X, Y, bad = _run_python(LoopEvaluator(sys, params), T, Uarr, x, hs, nsub, guards, bar, keep_x, keep_y, every)
    finally:
        if bar is not None:
            bar.close()
    if bad is not None:
        status, k, j, xbad, ybad = bad
        raise _diverged(sys, T, status, k, j, _bad_value(status, j, xbad, ybad, guards), guards)
    return _response(sys, T[::every], Y, X, Uarr[:, ::every], params, y_names, x_names)


@dataclasses.dataclass
class BatchResult:
    """The cases of ``simulate_batch``, by case and by signal name.

    Parameters
    ----------
    time : ndarray
        The time grid (s), shared by every case.
    outputs, states : dict of str to ndarray
        ``(ncases, len(time))`` arrays by output / state name; after a
        case's divergence its entries are NaN.
    inputs : dict of str to ndarray
        ``(ncases, len(time))`` arrays by input name.
    errors : list of SimulationDiverged or None
        Per case: what stopped it (its own time and signal), or None.
    """

    time: np.ndarray
    outputs: dict
    states: dict
    inputs: dict
    errors: list

    def __len__(self) -> int:
        """Number of cases."""
        return len(self.errors)

    @property
    def ok(self) -> np.ndarray:
        """Boolean ``(ncases,)``: the cases that ran to the end."""
        return np.array([e is None for e in self.errors], dtype=bool)

    def case(self, i: int) -> ct.TimeResponseData:
        """Case ``i`` as a ``control.TimeResponseData`` (up to its divergence, if any).

        Parameters
        ----------
        i : int
            Case index.

        Returns
        -------
        control.TimeResponseData
        """
        names_y, names_x, names_u = list(self.outputs), list(self.states), list(self.inputs)
        Y = np.array([self.outputs[s][i] for s in names_y]).reshape(len(names_y), -1)
        X = np.array([self.states[s][i] for s in names_x]).reshape(len(names_x), -1)
        Uc = np.array([self.inputs[s][i] for s in names_u]).reshape(len(names_u), -1)
        m = self.time.size
        err = self.errors[i]
        if err is not None:  # the samples recorded before the stop
            m = int(np.searchsorted(self.time, err.time, side="left"))
        return ct.TimeResponseData(
            self.time[:m], Y[:, :m], X[:, :m], Uc[:, :m],
            output_labels=names_y, state_labels=names_x, input_labels=names_u,
            return_x=True, transpose=False, issiso=False, squeeze=False,
        )


_CASE_NDIM = {"U": 3, "X0": 2}  # an array with one more axis than one case's is per case


def _per_case(value, n_cases, what):
    """``value`` as a list of ``n_cases`` items (a list/tuple or a stacked array, else repeated)."""
    if isinstance(value, (list, tuple)):
        return list(value)
    if isinstance(value, np.ndarray) and value.ndim == _CASE_NDIM.get(what, -1):
        return list(value)
    return [value] * n_cases


def simulate_batch(
    sys,
    T,
    U=None,
    X0=None,
    params=None,
    dt: float | None = None,
    divergence: Mapping[str, float] | None = None,
    threads: int | None = None,
    progress: bool = False,
    keep: Sequence[str] | None = None,
    every: int = 1,
) -> BatchResult:
    """Run many cases of one system in compiled code, over several threads.

    A case is a choice of inputs (e.g. a noise seed), initial state and
    parameters (gains, masses); each argument is either one value for every
    case or a list with one value per case. All cases run the numba backend
    of ``simulate`` with the same grid and inner step; a case that
    diverges stops alone and is reported in ``errors`` with its own time
    and signal.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        Every block a factory block.
    T : array_like
        Uniform time grid (s), shared.
    U : list or single value, optional
        Inputs as ``simulate`` takes them, per case (a list, or an
        array of shape ``(ncases, ninputs, len(T))``) or shared (anything
        else: a scalar, a dict, an ``(ninputs,)`` or ``(ninputs, len(T))``
        array). A list is always per case.
    X0 : list or single value, optional
        Initial states as ``simulate`` takes them, per case (a list, or
        an ``(ncases, nstates)`` array) or shared (a scalar, a dict, an
        ``(nstates,)`` array).
    params : list of dict or dict, optional
        Parameter overrides per case (list) or shared. Data keys (path
        tables) must be the same in every case.
    dt : float, optional
        Inner RK4 step (s).
    divergence : dict, optional
        ``{output_name: bound}``, shared.
    threads : int, optional
        Worker threads (default: the machine's cores).
    progress : bool
        A progress bar over the cases.
    keep : sequence of str, optional
        Names of the outputs and states to record, as ``simulate``
        takes them (default: all). Only these are stored: a long batch
        keeps what it reads.
    every : int
        Record every ``every``-th sample of ``T``, as ``simulate``.

    Returns
    -------
    BatchResult
        At the recorded times (``T[::every]``).

    Raises
    ------
    ValueError
        Bad grid, inputs, states or parameters (naming the case), cases
        that disagree on a data key, lists of different lengths, a ``keep``
        name the system lacks or an ``every`` that is not a positive integer.
    TypeError
        A block that is not a factory block.
    """
    if not sys.isctime():
        raise ValueError("simulate_batch: the system must be continuous-time")
    every = _check_every(every, "simulate_batch")
    y_names, x_names, keep_y, keep_x = _keep_rows(sys, keep, "simulate_batch")
    lengths = {len(v) for v in (U, X0, params) if isinstance(v, (list, tuple))}
    for v, what in ((U, "U"), (X0, "X0")):
        if isinstance(v, np.ndarray) and v.ndim == _CASE_NDIM[what]:
            lengths.add(v.shape[0])
    if len(lengths) > 1:
        raise ValueError(f"simulate_batch: per-case lists have different lengths {sorted(lengths)}")
    n_cases = lengths.pop() if lengths else 1
    T, hs, nsub = _time_grid(T, dt)
    n = T.size
    _choose_backend(sys, "numba")
    guards = _guards(sys, divergence)
    Us, Xs, Ps = _per_case(U, n_cases, "U"), _per_case(X0, n_cases, "X0"), _per_case(params, n_cases, "params")
    Uall = np.empty((n_cases, sys.ninputs, n))
    X0all = np.empty((n_cases, sys.nstates))
    resolved = []
    for c in range(n_cases):
        try:
            Uall[c] = _checked_inputs(sys, Us[c], n)
            X0all[c] = as_state_vector(sys, 0.0 if Xs[c] is None else Xs[c])
            resolved.append(resolve_params(sys, Ps[c]))
        except ValueError as exc:
            raise ValueError(f"simulate_batch: case {c}: {exc}") from None
    from ._compiled import compiled_loop

    kern = compiled_loop(sys)
    threads = int(threads or os.cpu_count() or 1)
    bar = _progress_bar(progress, n_cases, f"{sys.name} batch")
    try:
        X, Y, bads = kern.run_batch(T, Uall, X0all, resolved, hs, nsub, guards, threads, bar, keep_x, keep_y, every)
    finally:
        if bar is not None:
            bar.close()
    errors = []
    for c, bad in enumerate(bads):
        if bad is None:
            errors.append(None)
            continue
        status, k, j, value = bad
        errors.append(_diverged(sys, T, status, k, j, value, guards))
        # From the sample where the problem was seen on, the case has no data.
        kr = -(-k // every)  # the first record at or after sample k
        X[c, kr:, :] = np.nan
        Y[c, kr:, :] = np.nan
    return BatchResult(
        time=T[::every],
        outputs={s: Y[:, :, i] for i, s in enumerate(y_names)},
        states={s: X[:, :, i] for i, s in enumerate(x_names)},
        inputs={s: Uall[:, i, ::every] for i, s in enumerate(sys.input_labels)},
        errors=errors,
    )
