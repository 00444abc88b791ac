"""The one way to make a block.

Every block of amsv-blocks is a ``Block`` (a ``control.NonlinearIOSystem``)
made by ``make_block`` from a ``BlockSpec``:

* the update and output functions are **module-level pure functions** with
  the signature ``f(t, x, u, key1, key2, ...)``: the state and input arrays
  (indexed ``x[0]``, ``u[3]``), then the block's parameters as positional
  arguments, named exactly as the keys of the block's ``DEFAULT_PARAMS``.
  Their argument names *are* the parameter binding: nothing can drift apart.
  They return a tuple of floats, use ``math`` on scalars only and call only
  helpers marked ``compilable`` (``utils.sig_s``, ``utils.wrap_s``,
  ``planning.path_table.evaluate_flat``), so the compiled backend can compile them
  unchanged and the Python backend calls them as they are;
* parameters are scalars, or float arrays for a block's data (the path's
  tables): both are ``params`` of the system, overridable at simulation time
  (``simulate(..., params=...)``, ``ct.input_output_response(..., params=...)``),
  and checked by the spec's validator wherever they enter;
* each output **declares** the inputs it reads directly (``feedthrough``); the
  simulators order the evaluation from the declarations instead of probing;
* a block may declare what the compiled backend can share: ``prepare``
  (the parameter-only part of its functions, computed once per run from
  the validated parameters into ``prepared`` keys that the functions read
  like parameters) and ``state_rates`` (a state whose derivative *is* one of
  the block's outputs, so the update need not be evaluated again);
* the block pickles (process pools, Dask): the bound functions are
  module-level objects.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable, Mapping

import control as ct
import numpy as np

__all__ = ["compilable", "BlockSpec", "Block", "make_block", "param_keys", "bind", "validate_block_params", "prepared_params"]

try:  # numba compiles these helpers when they are called from compiled code
    from numba.extending import register_jitable as _register_jitable
except ImportError:  # pragma: no cover - the Python backend needs no numba
    _register_jitable = None


def compilable(fn: Callable) -> Callable:
    """Mark a scalar helper as callable from compiled block code.

    Returns ``fn`` itself, so Python calls cost nothing extra; with numba
    installed it is also registered (``numba.extending.register_jitable``)
    so that the compiled backend can inline it.

    Parameters
    ----------
    fn : callable
        A function of scalars and arrays using ``math`` only.

    Returns
    -------
    callable
        ``fn``, unchanged.
    """
    if _register_jitable is not None:
        return _register_jitable(_nrt=False)(fn)
    return fn


def param_keys(fn: Callable) -> tuple[str, ...]:
    """Parameter keys a block function reads: its arguments after ``t, x, u``.

    Parameters
    ----------
    fn : callable
        An update or output function ``f(t, x, u, key1, ...)``.

    Returns
    -------
    tuple of str
        ``(key1, ...)``.
    """
    names = list(inspect.signature(fn).parameters)
    if names[:3] != ["t", "x", "u"]:
        raise TypeError(f"block function {fn.__qualname__} must start with (t, x, u), got {names[:3]}")
    return tuple(names[3:])


def bind(fn: Callable, prepare: Callable | None = None) -> Callable:
    """A block function in python-control's ``(t, x, u, params)`` form (picklable).

    ``bind(f)(t, x, u, params)`` calls ``f(t, x, u, params[key1], ...)``
    with the keys of ``param_keys``; extra keys of ``params`` are
    ignored. This is what ``make_block`` gives python-control.

    Parameters
    ----------
    fn : callable
        An update or output function ``f(t, x, u, key1, ...)``.
    prepare : callable, optional
        The block's ``BlockSpec.prepare``: when ``params`` lacks a key that
        ``fn`` reads, ``prepare(params)`` supplies it (so python-control's
        own simulators, which pass the raw parameters, see the values
        derived from *those* parameters, never stale ones).

    Returns
    -------
    callable
        ``g(t, x, u, params)``.
    """
    return _Bound(fn, param_keys(fn), prepare)


class _Bound:
    """``(t, x, u, params)`` adapter of a block function (picklable)."""

    __slots__ = ("fn", "keys", "prepare")

    def __init__(self, fn, keys, prepare=None):
        self.fn, self.keys, self.prepare = fn, keys, prepare

    def __call__(self, t, x, u, params):
        if self.prepare is not None and any(k not in params for k in self.keys):
            params = {**params, **self.prepare(params)}
        return self.fn(t, x, u, *[params[k] for k in self.keys])

    def __reduce__(self):
        return (_Bound, (self.fn, self.keys, self.prepare))


@dataclasses.dataclass(frozen=True)
class BlockSpec:
    """What a block is: its signals, parameters and pure functions.

    Parameters
    ----------
    name : str
        Default system name.
    states, inputs, outputs : tuple of str
        Signal names, in the order of ``x``, ``u`` and the returned outputs.
    defaults : Mapping
        The block's ``DEFAULT_PARAMS`` (the one place of its defaults).
    output : callable
        ``output(t, x, u, *params) -> tuple`` of ``len(outputs)`` floats.
    update : callable or None
        ``update(t, x, u, *params) -> tuple`` of ``len(states)`` floats
        (None for a static block).
    feedthrough : Mapping or None
        Output name -> the input names it reads directly; an output not
        listed reads no input (states only). None: every output reads every
        input.
    validate : callable or None
        ``validate(p) -> p``: check and coerce a full parameter dict, raise
        ``ValueError`` naming a bad value.
    data : tuple of str
        Keys whose values are arrays (data, not gains): float, or int64 for
        integer index tables.
    smoothing : Mapping
        Smoothing-width key -> its width for linearisation (the block's
        own units): the keys that smooth the block's ``sig`` / ``sgn`` terms
        (``utils.sig_s``). Their defaults in ``defaults`` are 0 (exact, for
        simulation); ``analysis.linearize_loop`` sets them to
        ``smoothing * width``.
    prepare : callable or None
        ``prepare(p) -> dict``: the parameter-only quantities of the block's
        functions (say, filter coefficients from a wave height), computed
        once per run from the validated parameters ``p`` under the keys
        ``prepared``; the update and output functions read them as
        arguments like parameters. Not user keys: they are always derived.
    prepared : tuple of str
        The keys ``prepare`` returns (scalars).
    state_rates : Mapping
        State name -> output name: the state's derivative equals that
        output, bit for bit, whenever the output is evaluated with the
        block's complete inputs (e.g. the path parameter's ``s'`` is the
        output ``s_dot``). The compiled backend then reads the output
        instead of calling the update again (``tests/test_factory.py``
        checks every declaration against the update function).
    """

    name: str
    states: tuple
    inputs: tuple
    outputs: tuple
    defaults: Mapping
    output: Callable
    update: Callable | None = None
    feedthrough: Mapping | None = None
    validate: Callable | None = None
    data: tuple = ()
    smoothing: Mapping = dataclasses.field(default_factory=dict)
    prepare: Callable | None = None
    prepared: tuple = ()
    state_rates: Mapping = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        if bool(self.prepared) != (self.prepare is not None):
            raise TypeError(f"{self.name}: a block has a prepare function exactly when it names prepared keys")
        clash = sorted(set(self.prepared) & set(self.defaults))
        if clash:
            raise TypeError(f"{self.name}: prepared keys {clash} are also parameters")
        for fn in (self.output, self.update):
            if fn is not None:
                missing = sorted(set(param_keys(fn)) - set(self.defaults) - set(self.prepared))
                if missing:
                    raise TypeError(f"{self.name}: {fn.__qualname__} reads keys {missing} not in DEFAULT_PARAMS")
        bad = sorted(set(self.state_rates) - set(self.states)) + sorted(set(self.state_rates.values()) - set(self.outputs))
        if bad:
            raise TypeError(f"{self.name}: state_rates names unknown signals {bad}")
        if self.feedthrough is not None:
            bad = sorted(set(self.feedthrough) - set(self.outputs))
            bad += sorted({i for ins in self.feedthrough.values() for i in ins} - set(self.inputs))
            if bad:
                raise TypeError(f"{self.name}: feedthrough names unknown signals {bad}")
        if not set(self.smoothing) <= set(self.defaults):
            raise TypeError(f"{self.name}: smoothing keys {sorted(set(self.smoothing) - set(self.defaults))} not in DEFAULT_PARAMS")
        if bool(self.states) != (self.update is not None):
            raise TypeError(f"{self.name}: a block has an update function exactly when it has states")

    def feedthrough_matrix(self) -> np.ndarray:
        """Boolean ``(noutputs, ninputs)``: does output j read input i directly?

        Returns
        -------
        ndarray of bool
        """
        if self.feedthrough is None:
            return np.ones((len(self.outputs), len(self.inputs)), dtype=bool)
        dep = np.zeros((len(self.outputs), len(self.inputs)), dtype=bool)
        for out, ins in self.feedthrough.items():
            j = self.outputs.index(out)
            for name in ins:
                dep[j, self.inputs.index(name)] = True
        return dep


class Block(ct.NonlinearIOSystem):
    """A ``control.NonlinearIOSystem`` that carries its ``BlockSpec``.

    Made by ``make_block``; ``spec`` is what the simulators and the
    parameter validation read.
    """

    spec: BlockSpec

    def validated_params(self, overrides: Mapping | None = None) -> dict:
        """The block's parameters with ``overrides`` (other blocks' keys ignored), validated.

        Parameters
        ----------
        overrides : Mapping, optional
            Values for any keys; those of this block replace its own.

        Returns
        -------
        dict
            The block's full, validated parameter dict.
        """
        p = dict(self.params)
        if overrides:
            p.update({k: v for k, v in overrides.items() if k in self.spec.defaults})
        return validate_block_params(self.spec, p)


def validate_block_params(spec: BlockSpec, p: dict) -> dict:
    """Validate a full parameter dict of one block with its spec's validator.

    Parameters
    ----------
    spec : BlockSpec
        The block.
    p : dict
        Values for every key of ``spec.defaults``.

    Returns
    -------
    dict
        ``p``, checked and coerced (floats; data keys as contiguous float
        arrays, or int64 arrays when given as integers).
    """
    for key in spec.data:
        a = np.asarray(p[key])
        # index tables stay integers (the path's knot offsets), the rest floats
        p[key] = np.ascontiguousarray(a, dtype=np.int64 if np.issubdtype(a.dtype, np.integer) else float)
    return spec.validate(p) if spec.validate is not None else p


def prepared_params(spec: BlockSpec, p: dict) -> dict:
    """A block's validated parameters with its ``prepare`` keys added (once per run).

    Parameters
    ----------
    spec : BlockSpec
        The block.
    p : dict
        Its validated parameters (``Block.validated_params``).

    Returns
    -------
    dict
        ``p`` itself when the block prepares nothing, else a new dict with
        the keys of ``spec.prepared`` as well.

    Raises
    ------
    TypeError
        ``prepare`` did not return exactly the declared keys.
    """
    if spec.prepare is None:
        return p
    extra = dict(spec.prepare(p))
    if set(extra) != set(spec.prepared):
        raise TypeError(f"{spec.name}: prepare returned keys {sorted(extra)}, declared {sorted(spec.prepared)}")
    return {**p, **extra}


def _no_update(t, x, u, params):
    """State derivative of a block without states (picklable)."""
    return np.zeros(0)


def make_block(spec: BlockSpec, params: Mapping | None = None, name: str | None = None) -> Block:
    """Build a block from its spec: the one factory of the package.

    Parameters
    ----------
    spec : BlockSpec
        The block's signals, defaults and pure functions.
    params : Mapping, optional
        Overrides of ``spec.defaults``; every key must be one of them.
    name : str, optional
        System name (default ``spec.name``).

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        An unknown key (the message lists the known ones) or a bad value
        (from the validator, naming it).
    """
    merged = dict(spec.defaults)
    if params:
        unknown = sorted(set(params) - set(spec.defaults))
        if unknown:
            raise ValueError(f"{spec.name}: unknown parameter(s) {unknown}; known: {sorted(spec.defaults)}")
        merged.update(params)
    merged = validate_block_params(spec, merged)
    # A static block gets a module-level no-op update (python-control would
    # store a lambda, which does not pickle).
    upd = _Bound(spec.update, param_keys(spec.update), spec.prepare) if spec.update is not None else _no_update
    out = _Bound(spec.output, param_keys(spec.output), spec.prepare)
    block = Block(
        upd,
        out,
        inputs=list(spec.inputs),
        outputs=list(spec.outputs),
        states=list(spec.states),
        name=name or spec.name,
        params=merged,
    )
    block.spec = spec
    return block
