"""The Python backend of ``amsv_blocks.simulate.simulate``: a one-pass evaluator.

``LoopEvaluator`` evaluates an ``interconnect``-ed system's right-hand
side and outputs with one call per block (twice for a block whose
state-only outputs are needed before its inputs are known), in an order
found once from the signal-level dependency graph: a factory block declares
which outputs read which inputs (``BlockSpec.feedthrough``), a user's
foreign block is probed numerically. It is the reference the compiled
backend (``amsv_blocks._compiled``) is generated from and tested against.

``resolve_params`` merges and validates each block's parameters for a
run; ``system_param_keys`` lists the keys a system knows.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import control as ct
import numpy as np

from ._factory import prepared_params

__all__ = ["LoopEvaluator", "resolve_params", "system_param_keys"]


def leaf_subsystems(sys):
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


def system_param_keys(sys) -> list[str]:
    """Every parameter key a system knows: its own and its blocks'.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        A block or an ``interconnect``-ed system.

    Returns
    -------
    list of str
        Sorted keys.
    """
    keys = set(sys.params)
    for sub in leaf_subsystems(sys):
        keys |= set(sub.params)
        spec = getattr(sub, "spec", None)
        if spec is not None:
            keys |= set(spec.defaults)
    return sorted(keys)


def resolve_params(sys, params: Mapping | None = None) -> list[dict]:
    """Each block's parameters for a run, merged and validated.

    Merged as ``input_output_response`` does (each block's own parameters,
    then the interconnected system's, then ``params``); a factory block's
    values then go through its own validator (``Block.validated_params``)
    and its ``prepare`` (``_factory.prepared_params``: the parameter-only
    quantities of its functions, computed here once per run).

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        A block or an ``interconnect``-ed system.
    params : Mapping, optional
        Overrides for any block's keys.

    Returns
    -------
    list of dict
        One dict per block, in the order of ``sys.syslist``.

    Raises
    ------
    ValueError
        A key no block of ``sys`` has (the message lists the system's keys),
        or a value its block's validator refuses (the message names it).
    """
    params = dict(params or {})
    if params:
        known = system_param_keys(sys)
        unknown = sorted(set(params) - set(known))
        if unknown:
            raise ValueError(f"simulate: unknown parameter(s) {unknown}; the system's keys are {known}")
    out = []
    for sub in leaf_subsystems(sys):
        over = {} if sub is sys else dict(sys.params)
        over.update(params)
        if getattr(sub, "spec", None) is not None:
            out.append(prepared_params(sub.spec, sub.validated_params(over)))
        else:
            local = dict(sub.params)
            local.update(over)
            out.append(local)
    return out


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
        self.subs = leaf_subsystems(sys)
        self.nstates, self.ninputs, self.noutputs = sys.nstates, sys.ninputs, sys.noutputs
        nsub = len(self.subs)
        self._fns = [_block_functions(s) for s in self.subs]
        self._params = resolve_params(sys, params)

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
        # System outputs as combinations of S = [block outputs, external inputs]:
        # a unit-gain selection gives exactly the dense product's numbers, and
        # a non-finite signal is reported under its own name.
        lift = np.vstack((np.hstack((np.eye(yo), np.zeros((yo, self.ninputs)))), np.hstack((C, B))))
        self._out_feed = self._make_feed(self._out_map @ lift)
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
        kind, feed = self._out_feed
        if kind == "index":
            return np.array([S[i] for i in feed], dtype=float)
        return np.array([sum(g * S[j] for j, g in f) for f in feed], dtype=float)

    def rhs(self, t, x, u):
        """State derivative of the whole system at ``(t, x, u)``.

        Parameters
        ----------
        t : float
            Time (s).
        x : ndarray
            Whole state vector.
        u : ndarray
            External inputs.

        Returns
        -------
        ndarray
            ``x'``.
        """
        return self._derivative(t, x, self._signals(t, x, u))

    def output(self, t, x, u):
        """System outputs at ``(t, x, u)`` (the ``outlist`` of ``interconnect``).

        Parameters
        ----------
        t : float
            Time (s).
        x : ndarray
            Whole state vector.
        u : ndarray
            External inputs.

        Returns
        -------
        ndarray
            The system's outputs.
        """
        return self._outputs(self._signals(t, x, u), u)

    def output_and_rhs(self, t, x, u):
        """``(output, rhs)`` at ``(t, x, u)`` from one evaluation of the signals.

        Parameters
        ----------
        t : float
            Time (s).
        x : ndarray
            Whole state vector.
        u : ndarray
            External inputs.

        Returns
        -------
        tuple of ndarray
            The outputs and ``x'``.
        """
        S = self._signals(t, x, u)
        return self._outputs(S, u), self._derivative(t, x, S)


def as_state_vector(sys, X0):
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


def as_input_array(sys, U, n):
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
