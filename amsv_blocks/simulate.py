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
  bound stops the run with :class:`SimulationDiverged`, naming the time and
  the signal.

The result is a ``control.TimeResponseData``, read by signal name just as
the result of ``input_output_response``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import control as ct
import numpy as np

__all__ = ["SimulationDiverged", "LoopEvaluator", "simulate"]


class SimulationDiverged(RuntimeError):
    """A simulation stopped because a signal became non-finite or ran away.

    Attributes
    ----------
    time : float
        Simulation time (s) at which the problem was seen.
    signal : str
        Name of the offending state or output.
    value : float
        Its value there.
    """

    def __init__(self, time: float, signal: str, value: float, reason: str):
        self.time, self.signal, self.value, self.reason = float(time), signal, float(value), reason
        super().__init__(f"simulation diverged at t = {time:.3f} s: {signal} = {value:.6g} ({reason})")

    def __reduce__(self):
        # Picklable (process pools), notes included.
        return (type(self), (self.time, self.signal, self.value, self.reason), {"__notes__": getattr(self, "__notes__", [])})


def _subsystems(sys):
    """The blocks of ``sys`` (itself when it is a single block)."""
    return list(sys.syslist) if isinstance(sys, ct.InterconnectedSystem) else [sys]


def _block_functions(sub):
    """Plain ``(t, x, u, params)`` update and output functions of a block."""
    if isinstance(sub, ct.NonlinearIOSystem):
        upd = sub.updfcn
        out = sub.outfcn if sub.outfcn is not None else (lambda t, x, u, p: x)
        return upd, out
    if isinstance(sub, ct.StateSpace):
        A, B, C, D = (np.asarray(m, dtype=float) for m in (sub.A, sub.B, sub.C, sub.D))
        return (lambda t, x, u, p: A @ x + B @ u), (lambda t, x, u, p: C @ x + D @ u)
    raise TypeError(f"block {sub.name!r} of type {type(sub).__name__} cannot be simulated")


def _probe_dependence(out, nstates, ninputs, noutputs, params, seed=12345):
    """Boolean matrix ``dep[j, i]``: does output j depend on input i?

    Probed numerically from two random base points; a block whose output
    function fails on the probe is taken as depending on every input.
    """
    dep = np.zeros((noutputs, ninputs), dtype=bool)
    if ninputs == 0 or noutputs == 0:
        return dep
    rng = np.random.default_rng(seed)
    try:
        for _ in range(2):
            x0 = 0.3 + rng.random(nstates)
            u0 = 0.3 + rng.random(ninputs)
            y0 = np.asarray(out(0.0, x0, u0, params), dtype=float).reshape(-1)
            for i in range(ninputs):
                u1 = u0.copy()
                u1[i] += 0.37 * (1.0 + abs(u0[i]))
                y1 = np.asarray(out(0.0, x0, u1, params), dtype=float).reshape(-1)
                dep[:, i] |= ~np.isclose(y1, y0, rtol=1e-12, atol=1e-300) | ~np.isfinite(y1)
    except Exception:  # noqa: BLE001 - a probe failure only costs speed
        dep[:] = True
    return dep


class LoopEvaluator:
    """One-pass right-hand side and output of a (possibly interconnected) system.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        A single block or the result of ``control.interconnect``.
    params : dict, optional
        Parameter overrides, merged as ``input_output_response`` does: each
        block's own parameters, then the interconnected system's, then these.

    Notes
    -----
    The evaluation order is found once: a block's outputs are computed as
    soon as the inputs they depend on are known, so a block may be called
    twice per evaluation (once for its state-only outputs, once more for the
    rest). A true algebraic loop raises ``ValueError``.
    """

    def __init__(self, sys, params: Mapping | None = None):
        self.sys = sys
        self.subs = _subsystems(sys)
        self.nstates, self.ninputs, self.noutputs = sys.nstates, sys.ninputs, sys.noutputs
        nsub = len(self.subs)
        self._fns = [_block_functions(s) for s in self.subs]
        if params:
            known = set(sys.params).union(*(s.params for s in self.subs))
            unknown = sorted(set(params) - known)
            if unknown:
                raise ValueError(f"{sys.name}: unknown parameter(s) {unknown}; known: {sorted(known)}")
        self._params = []
        for s in self.subs:
            local = dict(s.params)
            if s is not sys:
                local.update(sys.params)
            if params:
                local.update(params)
            if hasattr(s, "validated_params"):  # a factory block checks its values (and derives any)
                local = s.validated_params(local)
            self._params.append(local)

        self._xsl, self._usl, self._ysl = [], [], []
        xo = uo = yo = 0
        for s in self.subs:
            self._xsl.append(slice(xo, xo + s.nstates))
            self._usl.append(slice(uo, uo + s.ninputs))
            self._ysl.append(slice(yo, yo + s.noutputs))
            xo, uo, yo = xo + s.nstates, uo + s.ninputs, yo + s.noutputs
        self._ntot_in, self._ntot_out = uo, yo

        if isinstance(sys, ct.InterconnectedSystem):
            C = np.asarray(sys.connect_map, dtype=float)
            B = np.asarray(sys.input_map, dtype=float)
            self._out_map = np.asarray(sys.output_map, dtype=float)
        else:
            C = np.zeros((uo, yo))
            B = np.eye(uo, self.ninputs)
            self._out_map = np.eye(self.noutputs, yo + uo)
        self._C, self._B = C, B
        # Signal vector S = [all block outputs, external inputs]; each block
        # input is one entry of S (unit gain) or a linear combination.
        self._feeds = [self._make_feed(np.hstack((C[sl], B[sl]))) for sl in self._usl]
        self._aslist = [self._accepts_lists(k) for k in range(nsub)]
        self._schedule = self._make_schedule(nsub)
        self._with_states = [k for k, s in enumerate(self.subs) if s.nstates]

    # -- building -------------------------------------------------------
    @staticmethod
    def _make_feed(rows):
        """Index list (unit-gain single sources) or ``(index, gain)`` lists."""
        single = [np.flatnonzero(r) for r in rows]
        if all(len(nz) == 1 and r[nz[0]] == 1.0 for nz, r in zip(single, rows)):
            return ("index", [int(nz[0]) for nz in single])
        return ("combo", [[(int(j), float(r[j])) for j in nz] for nz, r in zip(single, rows)])

    def _accepts_lists(self, k):
        """Whether block k gives the same numbers for list and array arguments.

        Lists are cheaper to build and index than arrays; a block doing
        array arithmetic on its arguments is given arrays instead.
        """
        s, (upd, out), p = self.subs[k], self._fns[k], self._params[k]
        rng = np.random.default_rng(7)
        x, u = 0.3 + rng.random(s.nstates), 0.3 + rng.random(s.ninputs)
        try:
            pairs = [(out(0.0, x, u, p), out(0.0, x, list(u), p))]
            if s.nstates:
                pairs.append((upd(0.0, x, u, p), upd(0.0, x, list(u), p)))
            return all(np.array_equal(np.asarray(a, float).ravel(), np.asarray(b, float).ravel()) for a, b in pairs)
        except Exception:  # noqa: BLE001 - arrays are always safe
            return False

    def _make_schedule(self, nsub):
        """Order of output-function calls: whole blocks first, partial calls only when stuck."""
        deps = []
        for k, s in enumerate(self.subs):
            spec = getattr(s, "spec", None)  # a factory block declares its feedthrough
            if spec is not None:
                deps.append(spec.feedthrough_matrix())
            else:  # a user's foreign block: probe it
                deps.append(_probe_dependence(self._fns[k][1], s.nstates, s.ninputs, s.noutputs, self._params[k]))
        nout = self._ntot_out
        known = np.zeros(nout + self.ninputs, dtype=bool)
        known[nout:] = True  # external inputs

        def computable(k):
            kind, feed = self._feeds[k]
            srcs = [[i] for i in feed] if kind == "index" else [[j for j, _ in f] for f in feed]
            in_known = np.array([known[idx].all() for idx in srcs], dtype=bool)
            return np.array([in_known[deps[k][j]].all() for j in range(self.subs[k].noutputs)], dtype=bool)

        schedule = []
        while not known[:nout].all():
            todo = [k for k in range(nsub) if not known[self._ysl[k]].all()]
            full = [k for k in todo if computable(k).all()]
            if full:
                for k in full:
                    schedule.append(k)
                    known[self._ysl[k]] = True
                continue
            partial = [(int((computable(k) & ~known[self._ysl[k]]).sum()), k) for k in todo]
            gain, k = max(partial)
            if gain == 0:
                stuck = [self.subs[k].name for k in todo]
                raise ValueError(f"algebraic loop through block(s) {stuck}: no evaluation order exists")
            schedule.append(k)
            known[self._ysl[k]] |= computable(k)
        return schedule

    # -- evaluation -----------------------------------------------------
    def _gather(self, k, S):
        kind, feed = self._feeds[k]
        if kind == "index":
            uk = [S[i] for i in feed]
        else:
            uk = [sum(g * S[j] for j, g in f) for f in feed]
        return uk if self._aslist[k] else np.array(uk, dtype=float)

    def _signals(self, t, x, u):
        """Signal list ``S``: every block output, then the external inputs."""
        S = [0.0] * self._ntot_out + [float(v) for v in u]
        for k in self._schedule:
            ysl = self._ysl[k]
            S[ysl] = self._fns[k][1](t, x[self._xsl[k]], self._gather(k, S), self._params[k])
        return S

    def _derivative(self, t, x, S):
        parts = []
        for k in self._with_states:
            parts.extend(self._fns[k][0](t, x[self._xsl[k]], self._gather(k, S), self._params[k]))
        return np.array(parts, dtype=float)

    def _outputs(self, S, u):
        S = np.asarray(S, dtype=float)
        Y = S[: self._ntot_out]
        Uin = self._C @ Y + self._B @ np.asarray(u, dtype=float)
        return self._out_map @ np.concatenate((Y, Uin))

    def rhs(self, t, x, u):
        """State derivative of the whole system at ``(t, x, u)``."""
        return self._derivative(t, x, self._signals(t, x, u))

    def output(self, t, x, u):
        """System outputs at ``(t, x, u)`` (the ``outlist`` of ``interconnect``)."""
        return self._outputs(self._signals(t, x, u), u)

    def output_and_rhs(self, t, x, u):
        """``(output, rhs)`` at ``(t, x, u)`` from one evaluation of the signals."""
        S = self._signals(t, x, u)
        return self._outputs(S, u), self._derivative(t, x, S)


def _as_state_vector(sys, X0):
    if isinstance(X0, Mapping):
        x = np.zeros(sys.nstates)
        for key, val in X0.items():
            name = key.replace(".", "_")
            if name not in sys.state_labels:
                raise ValueError(f"X0: unknown state {key!r}; states are {sys.state_labels}")
            x[sys.state_labels.index(name)] = val
        return x
    if np.isscalar(X0):
        return np.full(sys.nstates, float(X0))
    parts = [np.atleast_1d(np.asarray(p, dtype=float)).ravel() for p in X0] if isinstance(X0, Sequence) else [np.asarray(X0, dtype=float).ravel()]
    x = np.concatenate(parts) if parts else np.zeros(0)
    if x.size != sys.nstates:
        raise ValueError(f"X0 has {x.size} entries, the system has {sys.nstates} states")
    return x


def _as_input_array(sys, U, n):
    m = sys.ninputs
    if isinstance(U, Mapping):
        arr = np.zeros((m, n))
        for key, val in U.items():
            if key not in sys.input_labels:
                raise ValueError(f"U: unknown input {key!r}; inputs are {sys.input_labels}")
            arr[sys.input_labels.index(key)] = np.broadcast_to(np.asarray(val, dtype=float), (n,))
        return arr
    U = np.asarray(U, dtype=float)
    if U.ndim == 0:
        return np.full((m, n), float(U))
    if U.ndim == 1 and U.size == m and (n != m or m == 1 and n == 1):
        return np.repeat(U[:, None], n, axis=1)
    if U.ndim == 1 and m == 1 and U.size == n:
        return U[None, :]
    if U.ndim == 2 and U.shape == (m, n):
        return U
    raise ValueError(f"U has shape {U.shape}; expected a scalar, ({m},) or ({m}, {n})")


def simulate(
    sys,
    T,
    U=0.0,
    X0=0.0,
    params: Mapping | None = None,
    *,
    dt: float | None = None,
    divergence: Mapping[str, float] | None = None,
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
        Inputs are held constant over each interval of ``T``.
    X0 : float, array_like or dict, optional
        Initial state: a scalar, a full vector, a list of per-block pieces,
        or a mapping from state name (``"vessel.x"`` or ``"vessel_x"``) to
        value, the rest zero.
    params : dict, optional
        Parameter overrides for every block.
    dt : float, optional
        Inner RK4 step (s); each interval of ``T`` is split into
        ``ceil(dT / dt)`` equal steps. Default: the grid step.
    divergence : dict, optional
        ``{output_name: bound}``: stop when ``|output| > bound``.

    Returns
    -------
    control.TimeResponseData
        With ``outputs``, ``states`` and ``inputs`` addressable by name.

    Raises
    ------
    SimulationDiverged
        A state became NaN/inf or a guarded output passed its bound; the
        message names the time and the signal.
    ValueError
        A bad time grid, input or initial state.
    """
    if not sys.isctime():
        raise ValueError("simulate: the system must be continuous-time")
    T = np.asarray(T, dtype=float).ravel()
    if T.size < 2 or not np.all(np.isfinite(T)):
        raise ValueError("simulate: T needs at least two finite times")
    steps = np.diff(T)
    h = steps[0]
    if h <= 0 or not np.allclose(steps, h, rtol=1e-9, atol=1e-12 * max(1.0, abs(T[-1]))):
        raise ValueError("simulate: T must be uniform and increasing")
    nsub = 1 if dt is None else max(1, math.ceil(h / float(dt) - 1e-9))
    hs = h / nsub

    n = T.size
    Uarr = _as_input_array(sys, U, n)
    if not np.all(np.isfinite(Uarr)):
        bad = int(np.argwhere(~np.isfinite(Uarr))[0][0])
        raise ValueError(f"simulate: input {sys.input_labels[bad]!r} has non-finite values")
    x = _as_state_vector(sys, X0)
    ev = LoopEvaluator(sys, params)
    guards = []
    for name, bound in (divergence or {}).items():
        if name not in sys.output_labels:
            raise ValueError(f"divergence: unknown output {name!r}; outputs are {sys.output_labels}")
        guards.append((sys.output_labels.index(name), name, float(bound)))

    X = np.empty((sys.nstates, n))
    Y = np.empty((sys.noutputs, n))
    f = ev.rhs
    for k in range(n):
        t = T[k]
        u = Uarr[:, k]
        X[:, k] = x
        # The recorded output and the first RK4 stage share one signal evaluation.
        y, k1 = ev.output_and_rhs(t, x, u)
        Y[:, k] = y
        if not np.all(np.isfinite(y)):
            j = int(np.argwhere(~np.isfinite(y))[0][0])
            raise SimulationDiverged(t, sys.output_labels[j], y[j], "non-finite output")
        for j, name, bound in guards:
            if abs(y[j]) > bound:
                raise SimulationDiverged(t, name, y[j], f"|{name}| exceeded {bound:g}")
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
            j = int(np.argwhere(~np.isfinite(x))[0][0])
            raise SimulationDiverged(T[k + 1], sys.state_labels[j], x[j], "non-finite state")

    return ct.TimeResponseData(
        T,
        Y,
        X,
        Uarr,
        output_labels=list(sys.output_labels),
        state_labels=list(sys.state_labels),
        input_labels=list(sys.input_labels),
        sysname=sys.name,
        params=dict(params or {}),
        return_x=True,
        transpose=False,
        issiso=False,
        squeeze=False,
    )
