"""Guidance laws as plug-ins: the ``GuidanceLaw`` record, its check and the registry.

A guidance law is the part of a path-following loop that differs between
the loops (``amsv_blocks.systems.loops.build_loop``): one or more blocks
that read signals of the loop's shared blocks (the reference block's
``y_e``, ``gamma_p``..., the vessel's ``U``, ``psi``..., the commanded and
saturated yaw moments) and give the loop its heading command ``psi_los``
and its sideslip estimate ``beta_hat``. A ``GuidanceLaw`` says all of it in
one frozen record:

* its **blocks** (``GuidanceBlock``: a factory, its default parameters and
  extra factory options);
* its **connections**, ``(destination, source)`` pairs feeding the blocks'
  inputs, each source a block of the law or a signal of ``LOOP_SIGNALS``;
* where ``psi_los`` and ``beta_hat`` come from, and its extra loop outputs;
* its **tunable gains** (``Gain``: a dimensionless name, the box, the
  nominal value) and the scaling that maps a point of that space to the
  blocks' parameters at a cruise speed and a ship length
  (``block_gains(z, speed, length)``), as the fair comparison tunes them;
* its **options**: the capture look-ahead (``Capture``: the parameter keys
  of the cross-track-dependent look-ahead), and its ``kind`` (the paper's
  law, a baseline, an ablation, an oracle or a user's law).

Each shipped law's record is declared beside its block(s)
(``amsv_blocks.los.FT_ESO_LOS``, ``amsv_blocks.linear_los.ESO_LOS`` and
``LOS_TRUE_BETA``, ``amsv_blocks.alos.ALOS``, ``amsv_blocks.ilos.ILOS``) and
found by name through ``SHIPPED_LAWS`` (module and attribute, read when
first asked for, so this module imports no block). A user's record is
checked (``check_guidance``) and registered (``register_law``); from then on
its name works wherever a law's name does (``build_loop``, ``Scenario``,
``run_scenario``, the fair protocol). ``build_loop`` also takes the record
itself. ``docs/own_law.md`` walks through one.

Laws of other packages and files reach every process without a call
(``load_plugins``, run when the registry is first read): the entry points
of the group ``PLUGIN_GROUP`` that installed packages declare (each names a
``GuidanceLaw`` record, under the law's name), and the modules or ``.py``
files listed in the environment variable ``LAW_MODULES_ENV`` (os.pathsep
between them), imported to register their laws. ``load_law_module`` imports
one now and adds it to that variable, so worker processes started after it
(``run_many(executor="processes")``, a local Dask cluster) load it too;
``amsv ... --law-module FILE`` calls it.

The gains' standard dimensionless forms (``LOOKAHEAD``, ``DAMPING``) are
those of the fair protocol: the look-ahead over the ship length and the
damping ratio of the law's crab-angle estimate, each in ``[0.1, 10]``.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import re
from collections.abc import Callable, Mapping

import control as ct
import numpy as np

__all__ = [
    "Gain",
    "Capture",
    "GuidanceBlock",
    "GuidanceLaw",
    "KINDS",
    "LOOKAHEAD",
    "DAMPING",
    "LOOP_SIGNALS",
    "SHIPPED_LAWS",
    "check_guidance",
    "register_law",
    "unregister_law",
    "guidance_laws",
    "guidance_law",
    "laws_of_kind",
    "PLUGIN_GROUP",
    "LAW_MODULES_ENV",
    "load_plugins",
    "load_law_module",
]

#: What a law is: the paper's proposed law, one of its baselines, an ablation, an oracle (fed something no
#: sensor measures: a bound, not realisable) or a user's law.
KINDS = ("paper", "baseline", "ablation", "oracle", "user")

#: The shipped laws: name -> (module, attribute) of the record declared beside the law's block(s).
SHIPPED_LAWS = {
    "ft-eso-los": ("amsv_blocks.los", "FT_ESO_LOS"),
    "alos": ("amsv_blocks.alos", "ALOS"),
    "ilos": ("amsv_blocks.ilos", "ILOS"),
    "eso-los": ("amsv_blocks.linear_los", "ESO_LOS"),
    "los-true-beta": ("amsv_blocks.linear_los", "LOS_TRUE_BETA"),
}

#: The signals of the loop's shared blocks a law's blocks may read (block -> outputs): the reference
#: block's (35), the vessel contract's, the heading controller's commanded yaw moment and the actuator's
#: applied and saturated moments (the baselines' anti-windup reads ``heading.tau_r`` and ``actuator.tau_r_sat``).
LOOP_SIGNALS = {
    "reference": ("s", "x_p", "y_p", "gamma_p", "kappa_p", "gamma_p_dot", "s_dot", "x_e", "y_e"),
    "vessel": ("x", "y", "psi", "u", "v", "r", "U", "beta"),
    "heading": ("tau_r",),
    "actuator": ("tau_u", "tau_r", "tau_r_sat"),
}

_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\[[0-9]+\])?")


@dataclasses.dataclass(frozen=True)
class Gain:
    """One tunable, dimensionless gain of a law and its box.

    Parameters
    ----------
    name : str
        The gain's name in the law's gain space, e.g. ``"delta"``.
    low, high : float
        The box, ``0 < low < high < inf`` (the tuner works in log-gains).
    nominal : float
        The value a flat (unidentified) direction is held at, in the box.
    doc : str
        What it is, with its unit or scaling.
    """

    name: str
    low: float
    high: float
    nominal: float
    doc: str = ""


@dataclasses.dataclass(frozen=True)
class Capture:
    """The capture look-ahead option of a law: the keys of ``Delta(y_e) = (Delta - Delta_far) exp(-k y_e^2) + Delta_far``.

    Parameters
    ----------
    lookahead : str
        The on-path look-ahead's key (m), e.g. ``"Delta_lin"``.
    far : str
        The look-ahead far from the path (m), e.g. ``"Delta_far_lin"``.
    width : str
        The inverse square width (1/m^2; 0 = off), e.g. ``"k_lin"``.
    """

    lookahead: str
    far: str
    width: str


@dataclasses.dataclass(frozen=True)
class GuidanceBlock:
    """One block of a guidance law: how to make it and its parameters.

    Parameters
    ----------
    factory : callable
        ``factory(params=None, name=..., **options)`` returning a
        continuous-time ``control.InputOutputSystem`` (a block of
        ``amsv_blocks._factory.make_block`` runs on the compiled backend).
    defaults : Mapping
        Its parameter keys with their defaults (the block module's
        ``DEFAULT_PARAMS``): ``build_loop`` gives the block every loop
        parameter with one of these keys.
    options : Mapping
        Extra keyword arguments of the factory (e.g. ``{"anti_windup": True}``).
    """

    factory: Callable
    defaults: Mapping
    options: Mapping = dataclasses.field(default_factory=dict)


@dataclasses.dataclass(frozen=True)
class GuidanceLaw:
    """A guidance law: its blocks, their wiring into the loop, its gains and options.

    Parameters
    ----------
    name : str
        The law's name (letters, digits, ``_``, ``-``; no ``+``, which
        marks the fair protocol's variants).
    blocks : Mapping
        Block name -> ``GuidanceBlock``, in the loop's order. The names
        must differ from the loop's shared blocks'.
    connections : tuple of (str, str)
        ``(destination, source)`` pairs, ``"block.signal"`` each: every
        input of every block of the law exactly once; a source is an
        output of a block of the law or a signal of ``LOOP_SIGNALS``.
    psi_los : str
        The source of the heading command (an output of a block of the law).
    beta_hat : str
        The source of the loop's sideslip estimate (the reference block,
        the FGO and the controllers read it): an output of a block of the
        law, or a signal of ``LOOP_SIGNALS`` (the oracle's ``vessel.beta``).
    outputs : tuple of (str, str)
        Extra loop outputs ``(name, source)`` (e.g. ``("ye_hat", "eso.ye_hat")``).
    gains : tuple of Gain
        The tunable dimensionless gains (empty: the law is not tuned).
    block_gains : callable, optional
        ``block_gains(z, speed, length) -> dict``: the blocks' parameters
        at the point ``z`` (gain name -> value) of the gain space, for the
        cruise speed ``speed`` (m/s) and the ship length ``length`` (m);
        required with ``gains``. A module-level function (it pickles).
    capture : Capture, optional
        The capture look-ahead option's keys (the fair protocol's
        ``<law>+capture`` variant); None: no such option.
    kind : str
        One of ``KINDS`` (default ``"user"``).
    doc : str
        One line on what the law is.
    """

    name: str
    blocks: Mapping
    connections: tuple
    psi_los: str
    beta_hat: str
    outputs: tuple = ()
    gains: tuple = ()
    block_gains: Callable | None = None
    capture: Capture | None = None
    kind: str = "user"
    doc: str = ""

    def param_keys(self) -> set:
        """Every parameter key of the law's blocks.

        Returns
        -------
        set of str
        """
        return {k for b in self.blocks.values() for k in b.defaults}


#: The look-ahead over the ship length (the finite-time law (34): its equivalent linear look-ahead at 1 m).
LOOKAHEAD = Gain("delta", 0.1, 10.0, 1.0, "look-ahead over the ship length L (-)")
#: The damping ratio of the law's crab-angle estimate, linearised about the path.
DAMPING = Gain("zeta", 0.1, 10.0, 1.0 / math.sqrt(2.0), "damping ratio of the crab-angle estimate (-)")


# ----------------------------------------------------------------------------------------------
# the check
# ----------------------------------------------------------------------------------------------


def _fail(law_name, field: str, msg: str):
    raise ValueError(f"GuidanceLaw {law_name!r}: {field} {msg}")


def _signal(law_name, field: str, ref) -> tuple[str, str]:
    if not isinstance(ref, str) or ref.count(".") != 1 or not all(ref.split(".")):
        _fail(law_name, field, f"must be a 'block.signal' string, got {ref!r}")
    block, sig = ref.split(".")
    return block, sig


def _number(law_name, field: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        _fail(law_name, field, f"must be a number, got {value!r}")
    if not math.isfinite(float(value)):
        _fail(law_name, field, f"must be finite, got {value!r}")
    return float(value)


def _check_blocks(law) -> dict:
    """The law's blocks, made with their defaults: name -> system."""
    name = law.name
    if not isinstance(law.blocks, Mapping) or not law.blocks:
        _fail(name, "blocks", f"must be a non-empty mapping of block name -> GuidanceBlock, got {law.blocks!r}")
    made = {}
    for bname, gb in law.blocks.items():
        where = f"blocks[{bname!r}]"
        if not isinstance(bname, str) or not _IDENT.fullmatch(bname) or "[" in bname:
            _fail(name, "blocks", f"has a bad block name {bname!r} (a Python identifier)")
        if bname in LOOP_SIGNALS:
            _fail(name, where, f"takes the name of a shared block of the loop ({sorted(LOOP_SIGNALS)})")
        if not isinstance(gb, GuidanceBlock):
            _fail(name, where, f"must be a GuidanceBlock, got {type(gb).__name__}")
        if not callable(gb.factory):
            _fail(name, f"{where}.factory", f"must be callable, got {gb.factory!r}")
        if not isinstance(gb.defaults, Mapping) or not all(isinstance(k, str) for k in gb.defaults):
            _fail(name, f"{where}.defaults", f"must be a mapping of parameter key -> default, got {gb.defaults!r}")
        if not isinstance(gb.options, Mapping):
            _fail(name, f"{where}.options", f"must be a mapping of factory keyword arguments, got {gb.options!r}")
        try:
            sys = gb.factory(params=None, name=bname, **gb.options)
        except Exception as exc:  # name the block whose factory broke
            _fail(name, f"{where}.factory", f"failed with its defaults: {exc!r}")
        if not isinstance(sys, ct.InputOutputSystem) or not sys.isctime():
            _fail(name, f"{where}.factory", f"must return a continuous-time control.InputOutputSystem, got {sys!r}")
        if sys.name != bname:
            _fail(name, f"{where}.factory", f"must name the block as asked ({bname!r}), got {sys.name!r}")
        missing = sorted(set(gb.defaults) - set(sys.params or {}))
        if missing:
            _fail(name, f"{where}.defaults", f"has key(s) {missing} the block's params lack ({sorted(sys.params or {})})")
        made[bname] = sys
    return made


def _check_wiring(law, made: dict) -> None:
    name = law.name
    if not isinstance(law.connections, (tuple, list)):
        _fail(name, "connections", f"must be a sequence of (destination, source) pairs, got {law.connections!r}")
    fed: dict = {}
    read = set()

    def source(field, ref):
        block, sig = _signal(name, field, ref)
        if block in made:
            if sig not in made[block].output_labels:
                _fail(name, field, f"reads {ref!r}, which block {block!r} does not give "
                                   f"(outputs {list(made[block].output_labels)})")
            read.add(ref)
        elif block in LOOP_SIGNALS:
            if sig not in LOOP_SIGNALS[block]:
                _fail(name, field, f"reads {ref!r}, not a signal of the loop's {block!r} block "
                                   f"({list(LOOP_SIGNALS[block])})")
        else:
            _fail(name, field, f"reads {ref!r}: no block {block!r} in the law ({list(made)}) or the loop "
                               f"({list(LOOP_SIGNALS)})")

    for i, pair in enumerate(law.connections):
        field = f"connections[{i}]"
        if not (isinstance(pair, (tuple, list)) and len(pair) == 2):
            _fail(name, field, f"must be a (destination, source) pair, got {pair!r}")
        dest, src = pair
        block, sig = _signal(name, field, dest)
        if block not in made:
            _fail(name, field, f"feeds {dest!r}: the destination must be a block of the law ({list(made)})")
        if sig not in made[block].input_labels:
            _fail(name, field, f"feeds {dest!r}, which is no input of {block!r} (inputs {list(made[block].input_labels)})")
        if dest in fed:
            _fail(name, field, f"feeds {dest!r} a second time (first from {fed[dest]!r})")
        fed[dest] = src
        source(field, src)
    unfed = [f"{b}.{s}" for b, sys in made.items() for s in sys.input_labels if f"{b}.{s}" not in fed]
    if unfed:
        _fail(name, "connections", f"leave input(s) {unfed} unconnected")
    block, _sig = _signal(name, "psi_los", law.psi_los)
    if block not in made:
        _fail(name, "psi_los", f"must be an output of a block of the law ({list(made)}), got {law.psi_los!r}")
    source("psi_los", law.psi_los)
    source("beta_hat", law.beta_hat)
    if not isinstance(law.outputs, (tuple, list)):
        _fail(name, "outputs", f"must be a sequence of (name, source) pairs, got {law.outputs!r}")
    names = set()
    for i, pair in enumerate(law.outputs):
        field = f"outputs[{i}]"
        if not (isinstance(pair, (tuple, list)) and len(pair) == 2 and isinstance(pair[0], str)):
            _fail(name, field, f"must be a (name, source) pair, got {pair!r}")
        if not _IDENT.fullmatch(pair[0]) or pair[0] in ("psi_los", "beta_hat") or pair[0] in names:
            _fail(name, field, f"has a bad or repeated output name {pair[0]!r}")
        names.add(pair[0])
        if _signal(name, field, pair[1])[0] not in made:
            _fail(name, field, f"must read a block of the law ({list(made)}), got {pair[1]!r}")
        source(field, pair[1])
    unread = [f"{b}.{s}" for b, sys in made.items() for s in sys.output_labels if f"{b}.{s}" not in read]
    if unread:
        _fail(name, "outputs", f"leave the output(s) {unread} read by nothing: connect them or add them to outputs")


def _check_gains(law) -> None:
    name = law.name
    if not isinstance(law.gains, (tuple, list)):
        _fail(name, "gains", f"must be a tuple of Gain, got {law.gains!r}")
    seen = set()
    for i, g in enumerate(law.gains):
        field = f"gains[{i}]"
        if not isinstance(g, Gain):
            _fail(name, field, f"must be a Gain, got {type(g).__name__}")
        if not isinstance(g.name, str) or not _IDENT.fullmatch(g.name) or g.name in seen:
            _fail(name, f"{field}.name", f"must be a new identifier, got {g.name!r}")
        seen.add(g.name)
        lo, hi, x0 = (_number(name, f"{field}.{f}", getattr(g, f)) for f in ("low", "high", "nominal"))
        if not 0.0 < lo < hi:
            _fail(name, field, f"needs 0 < low < high, got low {lo!r}, high {hi!r}")
        if not lo <= x0 <= hi:
            _fail(name, f"{field}.nominal", f"must lie in [{lo}, {hi}], got {x0!r}")
    if law.gains and not callable(law.block_gains):
        _fail(name, "block_gains", f"must be a function (z, speed, length) -> block parameters, got {law.block_gains!r}")
    if law.gains:
        try:
            params = law.block_gains({g.name: float(g.nominal) for g in law.gains}, 2.0, 76.2)
        except Exception as exc:
            _fail(name, "block_gains", f"failed at the nominal gains: {exc!r}")
        if not isinstance(params, Mapping) or not params:
            _fail(name, "block_gains", f"must return a non-empty mapping of block parameters, got {params!r}")
        stray = sorted(set(params) - law.param_keys())
        if stray:
            _fail(name, "block_gains", f"returns key(s) {stray} no block of the law has ({sorted(law.param_keys())})")
        for k, v in params.items():
            _number(name, f"block_gains()[{k!r}]", v)
    elif law.block_gains is not None:
        _fail(name, "block_gains", "is given but the law has no gains")


def check_guidance(law) -> None:
    """Check a guidance law's record the way ``check_vessel`` checks a ship.

    Builds each block with its defaults and checks the record against
    them: every field's type, the names, every block input fed exactly
    once from a block of the law or a signal of ``LOOP_SIGNALS``, every
    block output read, ``psi_los`` from the law, the gains' boxes and the
    keys their scaling returns, the capture option's keys.

    Parameters
    ----------
    law : GuidanceLaw
        The record.

    Raises
    ------
    ValueError
        The first problem found, naming the law, the field and the bad value.
    """
    if not isinstance(law, GuidanceLaw):
        raise ValueError(f"a guidance law must be a GuidanceLaw record, got {type(law).__name__}")
    if not isinstance(law.name, str) or not _NAME.fullmatch(law.name):
        raise ValueError(f"GuidanceLaw name must be letters, digits, '_' or '-' (no '+'), got {law.name!r}")
    name = law.name
    if law.kind not in KINDS:
        _fail(name, "kind", f"must be one of {KINDS}, got {law.kind!r}")
    if not isinstance(law.doc, str):
        _fail(name, "doc", f"must be a string, got {law.doc!r}")
    made = _check_blocks(law)
    _check_wiring(law, made)
    _check_gains(law)
    if law.capture is not None:
        if not isinstance(law.capture, Capture):
            _fail(name, "capture", f"must be a Capture or None, got {type(law.capture).__name__}")
        keys = (law.capture.lookahead, law.capture.far, law.capture.width)
        missing = [k for k in keys if k not in law.param_keys()]
        if missing or len(set(keys)) != 3:
            _fail(name, "capture", f"needs three distinct keys of the law's blocks ({sorted(law.param_keys())}), "
                                   f"got {keys}")


# ----------------------------------------------------------------------------------------------
# the registry
# ----------------------------------------------------------------------------------------------

_USER: dict = {}  # name -> GuidanceLaw, in registration order
_SHIPPED: dict = {}  # name -> GuidanceLaw, read from SHIPPED_LAWS when first asked for


def _shipped(name: str) -> GuidanceLaw:
    law = _SHIPPED.get(name)
    if law is None:
        module, attr = SHIPPED_LAWS[name]
        law = getattr(importlib.import_module(module), attr)
        if not isinstance(law, GuidanceLaw) or law.name != name:
            raise RuntimeError(f"{module}.{attr} must be the GuidanceLaw {name!r}, got {law!r}")
        _SHIPPED[name] = law
    return law


def register_law(law: GuidanceLaw, *, replace: bool = False) -> GuidanceLaw:
    """Check a law's record and register it under its name.

    From then on ``guidance_law(law.name)`` returns it and its name works
    wherever a law's name does (``build_loop``, ``Scenario.guidance``,
    ``run_scenario``, the fair protocol) in this process.

    Parameters
    ----------
    law : GuidanceLaw
        The record (``check_guidance``).
    replace : bool
        Replace a user's law registered under the same name (default: an
        error). A shipped law is never replaced.

    Returns
    -------
    GuidanceLaw
        ``law``.

    Raises
    ------
    ValueError
        A bad record (``check_guidance``), a shipped law's name, or a name
        taken by another record without ``replace``.
    """
    check_guidance(law)
    if law.name in SHIPPED_LAWS:
        raise ValueError(f"register_law: {law.name!r} is a shipped law; give yours another name")
    if law.name in _USER and _USER[law.name] is not law and not replace:
        raise ValueError(f"register_law: a law {law.name!r} is registered already; pass replace=True to replace it")
    _USER[law.name] = law
    return law


def unregister_law(name: str) -> None:
    """Remove a user's law from the registry.

    Parameters
    ----------
    name : str
        Its name.

    Raises
    ------
    ValueError
        A shipped law or a name not registered.
    """
    if name in SHIPPED_LAWS:
        raise ValueError(f"unregister_law: {name!r} is a shipped law")
    if name not in _USER:
        raise ValueError(f"unregister_law: no user's law {name!r} (registered: {list(_USER)})")
    del _USER[name]


#: Entry-point group of installed guidance-law plug-ins: ``name = "package.module:RECORD"``.
PLUGIN_GROUP = "amsv_blocks.guidance_laws"
#: Environment variable of modules (dotted names or ``.py`` paths, os.pathsep between them) that register laws.
LAW_MODULES_ENV = "AMSV_BLOCKS_LAW_MODULES"
_LOADED: set = set()  # entry points and modules loaded in this process ("ep:<name>", "mod:<spec>")
# whether this process has scanned the entry points, and the LAW_MODULES_ENV value it last loaded: the
# registry is read often (every Scenario checks its law's name), a scan of the installed packages is not cheap
_SEEN: dict = {"scanned": False, "env": None}


def _autoload() -> None:
    """``load_plugins`` unless this process has scanned already and the variable has not changed since."""
    import os

    if not _SEEN["scanned"] or os.environ.get(LAW_MODULES_ENV, "") != _SEEN["env"]:
        load_plugins()


def _import_law_module(spec: str):
    """Import a dotted module name, or a ``.py`` file by its path, once per process."""
    import importlib.util
    import os
    import sys

    if spec.endswith(".py") or os.sep in spec or (os.altsep and os.altsep in spec):
        path = os.path.abspath(spec)
        if not os.path.isfile(path):
            raise ValueError(f"law module {spec!r}: no such file ({path})")
        name = "amsv_law_" + re.sub(r"\W", "_", os.path.splitext(os.path.basename(path))[0])
        if name in sys.modules and getattr(sys.modules[name], "__file__", None) == path:
            return sys.modules[name]
        loader = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(loader)
        sys.modules[name] = module  # before exec: dataclasses and pickling look the module up
        try:
            loader.loader.exec_module(module)
        except BaseException:
            del sys.modules[name]
            raise
        return module
    try:
        return importlib.import_module(spec)
    except ModuleNotFoundError as exc:
        raise ValueError(f"law module {spec!r} cannot be imported: {exc}") from None


def load_plugins(modules: str | None = None) -> tuple[str, ...]:
    """Register the laws that installed packages and ``LAW_MODULES_ENV`` bring (each once per process).

    ``guidance_laws`` and ``guidance_law`` run it the first time and when
    the variable changes; call it after installing a package.

    Parameters
    ----------
    modules : str, optional
        A value for ``LAW_MODULES_ENV``, merged into this process's (a
        worker of another machine's scheduler: ``systems.executor`` sends
        the caller's).

    Returns
    -------
    tuple of str
        The names of the laws this call registered.

    Raises
    ------
    ValueError
        An entry point that cannot be loaded, is not a ``GuidanceLaw``, or
        whose name is not its record's; a module that cannot be imported
        (each message names it); a record ``register_law`` refuses.
    """
    import os
    from importlib.metadata import entry_points

    if modules:
        _add_law_modules(modules.split(os.pathsep))
    before = set(_USER)
    _SEEN["scanned"] = True
    _SEEN["env"] = os.environ.get(LAW_MODULES_ENV, "")
    for ep in entry_points(group=PLUGIN_GROUP):
        key = f"ep:{ep.name}={ep.value}"
        if key in _LOADED:
            continue
        _LOADED.add(key)
        try:
            law = ep.load()
        except Exception as exc:
            raise ValueError(f"guidance plug-in {ep.name!r} ({ep.value}, entry point group {PLUGIN_GROUP!r}) "
                             f"cannot be loaded: {exc}") from exc
        if not isinstance(law, GuidanceLaw) or law.name != ep.name:
            raise ValueError(f"guidance plug-in {ep.name!r} ({ep.value}) must name a GuidanceLaw called "
                             f"{ep.name!r}, got {law!r}")
        if _USER.get(law.name) is not law:
            register_law(law)
    for spec in filter(None, os.environ.get(LAW_MODULES_ENV, "").split(os.pathsep)):
        key = f"mod:{os.path.abspath(spec) if spec.endswith('.py') else spec}"
        if key not in _LOADED:
            _LOADED.add(key)
            _import_law_module(spec)
    return tuple(name for name in _USER if name not in before)


def load_law_module(spec: str) -> tuple[str, ...]:
    """Import a module or ``.py`` file that registers guidance laws, here and in later worker processes.

    Parameters
    ----------
    spec : str
        A dotted module name (importable) or the path of a ``.py`` file;
        importing it must call ``register_law`` for its laws.

    Returns
    -------
    tuple of str
        The names of the laws it registered.

    Raises
    ------
    ValueError
        A missing file or module, or a module that registers no law.
    """
    import os

    if not isinstance(spec, str) or not spec.strip():
        raise ValueError(f"load_law_module: give a module name or a .py file, got {spec!r}")
    spec = os.path.abspath(spec) if spec.endswith(".py") else spec
    before = set(_USER)
    load_plugins()
    module = _import_law_module(spec)
    _LOADED.add(f"mod:{spec}")
    # a module imported before registered its laws then: find them by the module of their blocks
    added = tuple(n for n, law in _USER.items() if n not in before or _law_module_of(law) == module.__name__)
    if not added:
        raise ValueError(f"load_law_module: {spec!r} registered no guidance law (call register_law in it)")
    _add_law_modules([spec])
    return added


def _add_law_modules(specs) -> None:
    """Append the specs ``LAW_MODULES_ENV`` does not hold yet, in order."""
    import os

    known = [m for m in os.environ.get(LAW_MODULES_ENV, "").split(os.pathsep) if m]
    extra = [m for m in specs if m and m not in known]
    if extra:
        os.environ[LAW_MODULES_ENV] = os.pathsep.join(known + extra)


def _law_module_of(law) -> str | None:
    """The module a law's first block factory comes from."""
    for block in law.blocks.values():
        return getattr(block.factory, "__module__", None)
    return None


def guidance_laws() -> tuple[str, ...]:
    """The registered laws' names: the shipped ones (``SHIPPED_LAWS``' order), then the user's.

    The plug-ins are loaded first (``load_plugins``, once per process and
    again when ``LAW_MODULES_ENV`` changes).

    Returns
    -------
    tuple of str
    """
    _autoload()
    return tuple(SHIPPED_LAWS) + tuple(_USER)


def guidance_law(law) -> GuidanceLaw:
    """The record of a law: a registered name, or a record (checked, not registered).

    Parameters
    ----------
    law : str or GuidanceLaw
        A name of ``guidance_laws()`` or a record.

    Returns
    -------
    GuidanceLaw

    Raises
    ------
    ValueError
        An unknown name (the message lists the registered ones) or a bad record.
    """
    if isinstance(law, GuidanceLaw):
        if law.name in SHIPPED_LAWS and _shipped(law.name) is law:
            return law
        if _USER.get(law.name) is not law:
            check_guidance(law)
        return law
    if isinstance(law, str):
        if law in SHIPPED_LAWS:
            return _shipped(law)
        if law not in _USER:
            _autoload()
        if law in _USER:
            return _USER[law]
    raise ValueError(f"guidance must be one of {guidance_laws()} or a GuidanceLaw record "
                     f"(register_law adds one), got {law!r}")


def laws_of_kind(*kinds: str) -> tuple[str, ...]:
    """The registered laws of some kinds, in ``guidance_laws()``' order.

    ``laws_of_kind("paper", "baseline")`` are the paper's three loops
    (``ft-eso-los``, ``alos``, ``ilos``), the reproduction's tables' laws.

    Parameters
    ----------
    *kinds : str
        Kinds of ``KINDS``.

    Returns
    -------
    tuple of str

    Raises
    ------
    ValueError
        An unknown kind.
    """
    bad = [k for k in kinds if k not in KINDS]
    if bad:
        raise ValueError(f"laws_of_kind: unknown kind(s) {bad}; the kinds are {KINDS}")
    return tuple(name for name in guidance_laws() if guidance_law(name).kind in kinds)
