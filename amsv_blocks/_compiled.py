"""The numba backend of ``amsv_blocks.simulate.simulate``.

For a system whose blocks are all factory blocks, the one-pass evaluation of
``LoopEvaluator`` (the same call order, from the
declared feedthrough) and the RK4 loop of the Python backend are written out
as the source of one module, specialised to the loop's *structure*: which
block function is called when, with which state and input entries, which
parameter slots and data arrays. Nothing that changes between runs is in the
source: parameters are a flat float64 vector, data keys (path tables) are
array arguments, inputs, initial states, guards, the kept rows and the
decimation are arrays and integers. So new gains, masses, seeds or starts
reuse the compiled code.

The module holds one function, ``run``: the parameters are read once into
locals, the data arrays are passed once, and every signal, state and stage
derivative is a local, so the compiler keeps them in registers and computes
an expression that several blocks (or a block's output and update) share
only once; a state whose derivative a block declares to be one of its
outputs (``BlockSpec.state_rates``) reads that output instead of calling the
update again, and a block's parameter-only quantities
(``BlockSpec.prepare``) arrive computed, once per run. The block functions
and the helpers they call are compiled without reference counting
(``_nrt=False``: they only read arrays), so passing the path's tables costs
nothing. Records are row-major (one sample a row), of the kept rows only,
every ``every``-th sample.

The module is written to a cache directory (``$AMSV_BLOCKS_CACHE_DIR``,
else ``$XDG_CACHE_HOME/amsv_blocks/kernels``, else
``~/.cache/amsv_blocks/kernels``) under a hash of its source, of this
generator and of ``_factory`` (how helpers are compiled), of the source
files of every block function and of the helpers they call, and of the
Python, numpy and numba versions, then imported; ``run`` is
``numba.njit(cache=True, nogil=True)``, so a new process loads the machine
code from that directory instead of compiling (numba's own cache does not
see changes in called functions: the hash does).

The arithmetic is written in the Python backend's order (RK4 stages, the
sums of held inputs), so both backends give the same numbers up to the
rounding of the compiled block functions (bit for bit on the paper's loops).
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import math
import os
import platform
import sys as _sys
import tempfile
import threading
import types
import weakref
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from numba.extending import register_jitable

from . import _factory
from ._factory import param_keys

__all__ = ["CACHE_ENV", "cache_dir", "NotCompilable", "CompiledLoop", "compiled_loop"]

CACHE_ENV = "AMSV_BLOCKS_CACHE_DIR"
_GENERATOR_VERSION = "2"
_LOCK = threading.RLock()
_MODULES: dict[str, types.ModuleType] = {}
_BY_SYSTEM: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


class NotCompilable(TypeError):
    """A system the numba backend cannot take (the message says which block and why)."""


def cache_dir() -> Path:
    """Directory of the generated modules and numba's cache files.

    Returns
    -------
    pathlib.Path
        ``$AMSV_BLOCKS_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/amsv_blocks/kernels``
        or ``~/.cache/amsv_blocks/kernels``.
    """
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "amsv_blocks" / "kernels"


# ---------------------------------------------------------------------------
# fingerprint of the code a kernel compiles in
# ---------------------------------------------------------------------------
def _code_names(code) -> set:
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _code_names(const)
    return names


def _top(modname: str | None) -> str:
    return (modname or "").partition(".")[0]


def _fingerprint(functions) -> str:
    """Hash of the source files of ``functions`` and of the same-package code they reach."""
    files, seen, todo = set(), set(), list(functions)
    while todo:
        fn = todo.pop()
        fn = getattr(fn, "py_func", fn)  # a numba dispatcher: its Python function
        if not isinstance(fn, types.FunctionType) or fn in seen:
            continue
        seen.add(fn)
        try:
            files.add(inspect.getsourcefile(fn) or "")
        except TypeError:
            continue
        top = _top(fn.__module__)
        g = fn.__globals__
        names = _code_names(fn.__code__)
        for name in names:
            obj = g.get(name)
            if isinstance(obj, types.ModuleType) and _top(obj.__name__) == top:
                if getattr(obj, "__file__", None):
                    files.add(obj.__file__)
                todo.extend(v for k, v in vars(obj).items() if k in names and callable(v))
            elif callable(obj) and _top(getattr(obj, "__module__", None)) == top:
                todo.append(obj)
    h = hashlib.sha256()
    for path in sorted(files):
        h.update(path.encode())
        try:
            h.update(Path(path).read_bytes())
        except OSError:
            h.update(b"?")
    # the functions' own code too: a function without a source file (exec'd, a notebook cell) must not
    # share a key with another one of the same loop shape
    for fn in sorted(seen, key=lambda f: (f.__module__ or "", f.__qualname__)):
        h.update(f"{fn.__module__}.{fn.__qualname__}".encode())
        _hash_code(h, fn.__code__)
    return h.hexdigest()


def _hash_code(h, code) -> None:
    """Feed ``code``'s bytecode, names and constants (nested code objects too) to the hash ``h``."""
    h.update(code.co_code)
    h.update(repr(code.co_names).encode())
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            _hash_code(h, c)
        else:
            h.update(repr(c).encode())


# ---------------------------------------------------------------------------
# Python's own math where it is not the C library's
# ---------------------------------------------------------------------------
@register_jitable
def _split(a):
    """Veltkamp's split of ``a`` into two 26-bit halves."""
    t = 134217729.0 * a
    hi = t - (t - a)
    return hi, a - hi

@register_jitable
def _exact_square(a):
    """``(a*a, error)``: the exact square as a double-length number (Dekker)."""
    p = a * a
    hi, lo = _split(a)
    err = ((hi * hi - p) + 2.0 * hi * lo) + lo * lo
    return p, err

@register_jitable
def py_hypot(a, b):
    """``math.hypot(a, b)`` as CPython computes it (its ``vector_norm``), compilable.

    CPython's ``math.hypot`` is its own algorithm (scaled exact squares, a
    compensated sum and one differential correction), not the C library's
    ``hypot`` that numba calls; the two differ in the last bit in about one
    call in 200, which the finite-time ``sgn`` terms amplify. This is the
    same algorithm with Dekker's exact product in place of ``fma``
    (the same numbers for normal inputs), so both backends agree bit for bit.
    """
    a = abs(a)
    b = abs(b)
    if math.isinf(a) or math.isinf(b):
        return math.inf
    if math.isnan(a) or math.isnan(b):
        return math.nan
    big = a if a > b else b
    if big == 0.0:
        return big
    e = math.frexp(big)[1]
    factor = 1.0
    if e < -1023:  # subnormal: lift both to normal numbers first
        a = a / 2.2250738585072014e-308
        b = b / 2.2250738585072014e-308
        big = big / 2.2250738585072014e-308
        factor = 2.2250738585072014e-308
        e = math.frexp(big)[1]
    scale = math.ldexp(1.0, -e)
    csum = 1.0
    f1 = 0.0
    f2 = 0.0
    for v in (a, b):
        x = v * scale
        ph, pl = _exact_square(x)
        s = csum + ph
        f2 += (csum - s) + ph
        csum = s
        f1 += pl
    h = math.sqrt(csum - 1.0 + (f1 + f2))
    ph, pl = _exact_square(h)
    ph = -ph
    pl = -pl
    s = csum + ph
    f2 += (csum - s) + ph
    csum = s
    f1 += pl
    x = csum - 1.0 + (f1 + f2)
    h += x / (2.0 * h)
    return factor * (h / scale)


_PY_MATH = types.ModuleType("math")
_PY_MATH.__dict__.update({k: v for k, v in vars(math).items() if not k.startswith("__")})
_PY_MATH.hypot = py_hypot


def _python_math(fn):
    """``fn`` with ``math.hypot`` (module or imported name) computed as CPython does."""
    g = fn.__globals__
    names = _code_names(fn.__code__)
    swap = {n: _PY_MATH for n in names if g.get(n) is math}
    swap.update({n: py_hypot for n in names if g.get(n) is math.hypot})
    if not swap:
        return fn
    return types.FunctionType(fn.__code__, {**g, **swap}, fn.__name__, fn.__defaults__, fn.__closure__)


# ---------------------------------------------------------------------------
# source generation
# ---------------------------------------------------------------------------
def _kind(value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "b"
    if isinstance(value, (int, np.integer)):
        return "i"
    return "f"


class _Layout:
    """Parameter slots and data arguments of every block function of a loop.

    A scalar key is one slot of the flat vector ``p`` (read once per run
    into a local ``P<i>``); a data key is an array argument ``d<i>``;
    ``prepared`` keys (``BlockSpec.prepare``) are slots like parameters.
    """

    def __init__(self, subs):
        self.slots: list[tuple[int, str]] = []  # (block, key) -> index in p
        self.kinds: list[str] = []
        self.data: list[tuple[int, str]] = []  # (block, key) -> d<i>
        self.args: dict[tuple[int, str], list[str]] = {}
        for k, sub in enumerate(subs):
            spec = sub.spec
            for role, fn in (("u", spec.update), ("o", spec.output)):
                if fn is None:
                    continue
                exprs = []
                for key in param_keys(fn):
                    if key in spec.data:
                        if (k, key) not in self.data:
                            self.data.append((k, key))
                        exprs.append(f"d{self.data.index((k, key))}")
                        continue
                    if (k, key) not in self.slots:
                        self.slots.append((k, key))
                        self.kinds.append(_kind(spec.defaults[key]) if key in spec.defaults else "f")
                    exprs.append(f"P{self.slots.index((k, key))}")
                self.args[(k, role)] = exprs

    def pack(self, subs, block_params):
        """``(p, data)`` for one run from the blocks' resolved parameters."""
        p = np.empty(len(self.slots))
        for i, (k, key) in enumerate(self.slots):
            value = block_params[k][key]
            try:
                p[i] = float(value)
            except (TypeError, ValueError):
                raise NotCompilable(
                    f"numba backend: parameter {key!r} of block {subs[k].name!r} must be a number, got {value!r}"
                ) from None
        data = []
        for k, key in self.data:
            arr = np.ascontiguousarray(block_params[k][key])
            if arr.dtype.kind not in "fiub":
                raise NotCompilable(f"numba backend: data {key!r} of block {subs[k].name!r} must be a numeric array")
            data.append(arr)
        return p, tuple(data)


def _sources(feed) -> list[int]:
    """Indices of ``S`` a block's inputs read."""
    kind, entries = feed
    if kind == "index":
        return list(entries)
    return [j for combo in entries for j, _g in combo]


class _Plan:
    """What one evaluation of the loop computes, in order (from a LoopEvaluator).

    ``calls``: ``(block, complete)`` in the evaluator's schedule, complete
    when every input the block reads already has its final value of the
    evaluation (then its outputs there are the ones its update sees).
    ``rates``: per block with states, per state the signal index of the
    output that is its derivative (``BlockSpec.state_rates``) or None.
    """

    def __init__(self, ev):
        ny = ev._ntot_out
        last = {k: c for c, k in enumerate(ev._schedule)}  # a block's last call
        owner = {}
        for k, sl in enumerate(ev._ysl):
            for j in range(sl.start, sl.stop):
                owner[j] = k
        self.calls = []
        for c, k in enumerate(ev._schedule):
            done = all(j >= ny or last[owner[j]] < c for j in _sources(ev._feeds[k]))
            self.calls.append((k, done))
        self.rates = {}
        for k in ev._with_states:
            sub = ev.subs[k]
            rates = dict(sub.spec.state_rates)
            complete = self.calls[last[k]][1]
            self.rates[k] = [
                (ev._ysl[k].start + sub.spec.outputs.index(rates[name])) if complete and name in rates else None
                for name in sub.spec.states
            ]


def _tuple(items) -> str:
    if not items:
        return "()"
    if len(items) == 1:
        return f"({items[0]},)"
    return "(" + ", ".join(items) + ")"


def _generate(ev, layout) -> str:
    """Source of the kernel module of the loop ``ev`` (a LoopEvaluator).

    One function ``run``: the parameters read once into locals, the data
    arrays passed once, every signal, state and stage derivative a local
    (so the compiler keeps them in registers, and computes an expression
    that several blocks or the output and update of one block share only
    once), the update of a state with a declared rate replaced by the
    output it equals; records row-major, decimated and only the kept rows.
    """
    ny, nu, nx, nout = ev._ntot_out, ev.ninputs, ev.nstates, ev.noutputs
    plan = _Plan(ev)
    dargs = "".join(f", d{i}" for i in range(len(layout.data)))
    I = " " * 4

    def feed(fd, assigned):
        kind, entries = fd

        def sig(j):
            if j >= ny:
                return f"u{j - ny}"
            return f"s{j}" if j in assigned else "0.0"

        if kind == "index":
            return [sig(j) for j in entries]
        # Python's sum(g * S[j] ...) starts from 0: the same order of additions.
        return ["(0.0" + "".join(f" + {g!r} * {sig(j)}" for j, g in combo) + ")" for combo in entries]

    def stage(ind, tv, xv, dv):
        """Lines of one evaluation at time ``tv``, states ``xv[i]``; derivatives into ``dv[i]`` (None: none)."""
        out, assigned = [], set()
        for c, (k, _done) in enumerate(plan.calls):
            xs = _tuple([xv[i] for i in range(ev._xsl[k].start, ev._xsl[k].stop)])
            us = _tuple(feed(ev._feeds[k], assigned))
            extra = "".join(", " + a for a in layout.args[(k, "o")])
            y0, m = ev._ysl[k].start, ev.subs[k].noutputs
            names = [f"s{y0 + j}" for j in range(m)]
            out.append(f"{ind}{_tuple(names)[1:-1] if m > 1 else names[0] + ','} = _o{k}({tv}, {xs}, {us}{extra})")
            assigned.update(range(y0, y0 + m))
        if dv is not None:
            for k in ev._with_states:
                x0, m = ev._xsl[k].start, ev.subs[k].nstates
                rates = plan.rates[k]
                if any(r is None for r in rates):
                    xs = _tuple([xv[i] for i in range(x0, x0 + m)])
                    us = _tuple(feed(ev._feeds[k], assigned))
                    extra = "".join(", " + a for a in layout.args[(k, "u")])
                    names = [f"q{x0 + j}" for j in range(m)]
                    out.append(f"{ind}{_tuple(names)[1:-1] if m > 1 else names[0] + ','} = _u{k}({tv}, {xs}, {us}{extra})")
                for j in range(m):
                    out.append(f"{ind}{dv[x0 + j]} = " + (f"s{rates[j]}" if rates[j] is not None else f"q{x0 + j}"))
        return out, assigned

    xa = [f"x{i}" for i in range(nx)]
    L = [
        f'"""RK4 kernel of one loop structure (amsv_blocks._compiled, generator {_GENERATOR_VERSION}); generated, do not edit."""',
        "import numpy as np",
        "from numba import njit",
        "",
        "",
        "@njit(cache=True, nogil=True)",
        f"def run(T, U, kstart, kstop, x, p, hs, nsub, gidx, gbound, every, kx, ky, X, Y, yv, info{dargs}):",
        "    # T (n,), U (n, ninputs) row-major; X, Y (records, kept rows): sample k is record k // every when k % every == 0;",
        "    # yv <- the outputs of the last sample evaluated (a stop's value)",
        "    # info <- (status, sample, index): 0 ran, 1 non-finite output, 2 guard, 3 non-finite state",
        "    n = T.shape[0]",
    ]
    for i, kind in enumerate(layout.kinds):
        L.append(f"    P{i} = " + ("p[%d]" % i if kind == "f" else (f"np.int64(p[{i}])" if kind == "i" else f"(p[{i}] != 0.0)")))
    for i in range(nx):
        L.append(f"    x{i} = x[{i}]")
    L += [
        f"    xv = np.empty({max(nx, 1)})",
        "    nkx = kx.shape[0]",
        "    nky = ky.shape[0]",
        "    info[0] = 0",
        "    for k in range(kstart, kstop):",
        "        t = T[k]",
    ]
    for i in range(nu):
        L.append(f"        u{i} = U[k, {i}]")
    L += ["        for i in range(nsub):", "            ti = t + i * hs"]
    body, assigned = stage(" " * 12, "ti", xa, [f"a{i}" for i in range(nx)])
    # the recorded outputs and checks come from the first stage's signals (before its derivatives)
    nsig = sum(1 for ln in body if " = _o" in ln)
    L += body[:nsig]
    L.append("            if i == 0:")
    J = " " * 16

    def stop(ind, status, sample, index):
        """Lines that record a stop in ``info``, write the state back and return."""
        return [f"{ind}info[0] = {status}", f"{ind}info[1] = {sample}", f"{ind}info[2] = {index}"] + [
            f"{ind}x[{m}] = x{m}" for m in range(nx)
        ] + [f"{ind}return"]

    for j, e in enumerate(feed(ev._out_feed, assigned)):
        L.append(f"{J}yv[{j}] = {e}")
    L += [f"{J}for j in range({nout}):", f"{J}    if not np.isfinite(yv[j]):"] + stop(J + " " * 8, 1, "k", "j")
    L += [f"{J}for g in range(gidx.shape[0]):", f"{J}    if abs(yv[gidx[g]]) > gbound[g]:"] + stop(J + " " * 8, 2, "k", "g")
    L += [
        f"{J}if k % every == 0:",
        f"{J}    kk = k // every",
        f"{J}    for j in range(nky):",
        f"{J}        Y[kk, j] = yv[ky[j]]",
    ]
    L += [f"{J}    xv[{m}] = x{m}" for m in range(nx)]
    L += [
        f"{J}    for j in range(nkx):",
        f"{J}        X[kk, j] = xv[kx[j]]",
        f"{J}if k == n - 1:",
    ]
    L += [f"{J}    x[{m}] = x{m}" for m in range(nx)]
    L.append(f"{J}    return")
    L += body[nsig:]
    for stg, (tv, w, dv) in enumerate((("ti + 0.5 * hs", "0.5 * hs", "b"), ("ti + 0.5 * hs", "0.5 * hs", "c"), ("ti + hs", "hs", "e"))):
        src = "abc"[stg]
        for m in range(nx):
            L.append(f"            z{m} = x{m} + {w} * {src}{m}")
        body, _ = stage(" " * 12, tv, [f"z{m}" for m in range(nx)], [f"{dv}{m}" for m in range(nx)])
        L += body
    for m in range(nx):
        L.append(f"            x{m} = x{m} + (hs / 6.0) * (a{m} + 2.0 * b{m} + 2.0 * c{m} + e{m})")
    for m in range(nx):
        L += [f"        if not np.isfinite(x{m}):"] + stop(" " * 12, 3, "k + 1", m)
    L += [f"    x[{m}] = x{m}" for m in range(nx)]
    L.append("")
    return "\n".join(L)


def _load(key: str, source: str, functions: dict) -> types.ModuleType:
    """Write (once) and import the kernel module ``key``, its block functions injected."""
    with _LOCK:
        mod = _MODULES.get(key)
        if mod is not None:
            return mod
        import numba

        folder = cache_dir()
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"amsv_kernel_{key}.py"
        if not path.exists() or path.read_text() != source:
            # Atomic, and only when new: numba's cache is keyed by the file's time stamp.
            fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
            with os.fdopen(fd, "w") as fh:
                fh.write(source)
            os.replace(tmp, path)
        name = f"_amsv_kernel_{key}"
        spec = importlib.util.spec_from_file_location(name, path)
        mod = importlib.util.module_from_spec(spec)
        for fname, fn in functions.items():
            setattr(mod, fname, numba.njit(_python_math(fn), nogil=True, _nrt=False))
        _sys.modules[name] = mod
        spec.loader.exec_module(mod)
        _MODULES[key] = mod
        return mod


class CompiledLoop:
    """The compiled RK4 of one system (built by ``compiled_loop``).

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        Every block a factory block (``.spec``).

    Attributes
    ----------
    key : str
        Hash naming the generated module (the structure and the code it calls).
    module : module
        The generated module; ``module.run`` is the numba dispatcher.
    """

    def __init__(self, sys):
        from ._evaluator import LoopEvaluator, leaf_subsystems

        subs = leaf_subsystems(sys)
        for sub in subs:
            if getattr(sub, "spec", None) is None:
                raise NotCompilable(f"numba backend: block {sub.name!r} is not a factory block")
        ev = LoopEvaluator(sys)
        self.subs = subs
        self.nstates, self.noutputs = ev.nstates, ev.noutputs
        self.layout = _Layout(subs)
        source = _generate(ev, self.layout)
        functions = {}
        for k, sub in enumerate(subs):
            functions[f"_o{k}"] = sub.spec.output
            if sub.spec.update is not None:
                functions[f"_u{k}"] = sub.spec.update
        import numba

        h = hashlib.sha256()
        own = Path(__file__).read_text()  # the generator and py_hypot are part of the kernel
        own += Path(_factory.__file__).read_text()  # and how the helpers are compiled (compilable)
        for part in (source, own, _fingerprint(functions.values()), _sys.version, np.__version__, numba.__version__, platform.machine()):
            h.update(part.encode())
        self.key = h.hexdigest()[:24]
        self.source = source
        self.module = _load(self.key, source, functions)

    def compilations(self) -> int:
        """How many type signatures of the kernel this process compiled (not loaded from cache).

        Returns
        -------
        int
        """
        return int(sum(self.module.run.stats.cache_misses.values()))

    def ready(self) -> bool:
        """Whether a run needs no compiling: compiled in this process, or in numba's disk cache.

        Returns
        -------
        bool
        """
        if self.module.run.signatures:
            return True
        cached = Path(self.module.__file__).parent / "__pycache__"
        return any(cached.glob(f"amsv_kernel_{self.key}.run-*.nbi"))

    def _guard_arrays(self, guards):
        gidx = np.array([j for j, _n, _b in guards], dtype=np.int64)
        gbound = np.array([b for _j, _n, b in guards], dtype=float)
        return gidx, gbound

    def _rows(self, keep_x, keep_y):
        kx = np.arange(self.nstates, dtype=np.int64) if keep_x is None else np.asarray(keep_x, dtype=np.int64).reshape(-1)
        ky = np.arange(self.noutputs, dtype=np.int64) if keep_y is None else np.asarray(keep_y, dtype=np.int64).reshape(-1)
        return kx, ky

    def run(self, T, U, x0, block_params, hs, nsub, guards, bar=None, keep_x=None, keep_y=None, every=1):
        """One run; returns ``(X, Y, None)`` or ``(X, Y, (status, k, j, x))`` as the Python backend.

        Parameters
        ----------
        T : ndarray
            Time grid.
        U : ndarray
            ``(ninputs, len(T))`` inputs.
        x0 : ndarray
            Initial state.
        block_params : list of dict
            Resolved parameters per block.
        hs : float
            Inner step (s).
        nsub : int
            Inner steps per interval.
        guards : list
            ``(output index, name, bound)``.
        bar : tqdm or None
            Progress bar (the run goes in chunks when given).
        keep_x, keep_y : sequence of int, optional
            State and output rows to record (default all).
        every : int
            Record every ``every``-th sample of ``T`` (from the first).

        Returns
        -------
        tuple
            ``X`` ``(records, len(keep_x))`` and ``Y`` ``(records, len(keep_y))``,
            row-major (one record a row), and None or the stop
            ``(status, k, j, x, y)`` with the state and the outputs there.
        """
        p, data = self.layout.pack(self.subs, block_params)
        gidx, gbound = self._guard_arrays(guards)
        kx, ky = self._rows(keep_x, keep_y)
        n = T.size
        nrec = (n - 1) // every + 1
        X = np.empty((nrec, kx.size))
        Y = np.empty((nrec, ky.size))
        x = np.array(x0, dtype=float)
        info = np.zeros(3, dtype=np.int64)
        yv = np.zeros(max(self.noutputs, 1))
        U = np.ascontiguousarray(np.asarray(U, dtype=float).T)
        T = np.ascontiguousarray(T, dtype=float)
        chunk = n if bar is None else max(1, n // 100)
        for k0 in range(0, n, chunk):
            k1 = min(n, k0 + chunk)
            self.module.run(T, U, k0, k1, x, p, float(hs), int(nsub), gidx, gbound, int(every), kx, ky, X, Y, yv, info, *data)
            if info[0]:
                return X, Y, (int(info[0]), int(info[1]), int(info[2]), x, yv)
            if bar is not None:
                bar.update(min(k1, n - 1) - min(k0, n - 1))
        return X, Y, None

    def run_batch(self, T, U, X0, block_params, hs, nsub, guards, threads, bar=None, keep_x=None, keep_y=None, every=1):
        """Many cases over ``threads`` threads (the kernel releases the GIL).

        Parameters
        ----------
        T : ndarray
            Time grid.
        U : ndarray
            ``(ncases, ninputs, len(T))``.
        X0 : ndarray
            ``(ncases, nstates)``.
        block_params : list of list of dict
            Resolved parameters per case and block.
        hs, nsub, guards :
            As ``run``.
        threads : int
            Worker threads.
        bar : tqdm or None
            Progress bar over the cases.
        keep_x, keep_y : sequence of int, optional
            State and output rows to record (default all): memory follows
            what is kept.
        every : int
            Record every ``every``-th sample.

        Returns
        -------
        tuple
            ``(X, Y, bads)``: ``(ncases, records, len(keep_x))``,
            ``(ncases, records, len(keep_y))`` and per case None or
            ``(status, k, j, value)``.
        """
        n_cases, n = U.shape[0], T.size
        packed = [self.layout.pack(self.subs, bp) for bp in block_params]
        data0 = packed[0][1] if packed else ()
        for c, (_p, data) in enumerate(packed):
            if any(a.shape != b.shape or not np.array_equal(a, b) for a, b in zip(data, data0)):
                names = [key for _k, key in self.layout.data]
                raise ValueError(f"simulate_batch: case {c} changes a data key {names}; run it in its own batch")
        gidx, gbound = self._guard_arrays(guards)
        kx, ky = self._rows(keep_x, keep_y)
        T = np.ascontiguousarray(T, dtype=float)
        nrec = (n - 1) // every + 1
        X = np.empty((n_cases, nrec, kx.size))
        Y = np.empty((n_cases, nrec, ky.size))
        xs = np.array(X0, dtype=float)
        infos = np.zeros((n_cases, 3), dtype=np.int64)
        yvs = np.zeros((n_cases, max(self.noutputs, 1)))  # each case's outputs at its last sample (a stop's value)
        bads = [None] * n_cases
        run = self.module.run

        def one(c):
            info = infos[c]
            Uc = np.ascontiguousarray(np.asarray(U[c], dtype=float).T)
            run(T, Uc, 0, n, xs[c], packed[c][0], float(hs), int(nsub), gidx, gbound, int(every), kx, ky, X[c], Y[c], yvs[c], info, *data0)
            status, k, j = int(info[0]), int(info[1]), int(info[2])
            if status:
                value = xs[c, j] if status == 3 else yvs[c, j if status == 1 else gidx[j]]
                bads[c] = (status, k, j, float(value))
            return c

        first = 0
        if n_cases and not run.signatures:
            one(0)  # compiles (or loads) once, before the threads share it; a kernel run before needs not
            first = 1
            if bar is not None:
                bar.update(1)
        with ThreadPoolExecutor(max_workers=max(1, int(threads))) as pool:
            for _c in pool.map(one, range(first, n_cases)):
                if bar is not None:
                    bar.update(1)
        return X, Y, bads

def compiled_loop(sys) -> CompiledLoop:
    """The ``CompiledLoop`` of ``sys``, built once per system object.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        Every block a factory block.

    Returns
    -------
    CompiledLoop

    Raises
    ------
    TypeError
        A block that is not a factory block (named).
    """
    with _LOCK:
        try:
            hit = _BY_SYSTEM.get(sys)
        except TypeError:  # not weak-referenceable
            hit = None
        if hit is None:
            hit = CompiledLoop(sys)
            try:
                _BY_SYSTEM[sys] = hit
            except TypeError:
                pass
        return hit
