"""The scenario's one field table: name, file table and key, unit, range, default and meaning of each field.

``SCENARIO_FIELDS`` is the only description of a scenario's settings.
Everything else is derived from it:

* the ``Scenario`` dataclass's fields, defaults and per-field checks
  (``scenario_dataclass``, ``Field.check``) and its ``Attributes`` docs;
* the scenario file's schema and checks (``amsv_blocks.app.scenario_schema.SCHEMA``:
  one ``Field`` per key, the same ranges), its reader and writer
  (``amsv_blocks.app.scenario_toml``: ``Field.from_file``, ``Field.to_file``);
* the key table of ``docs/scenario_files.md`` (``markdown_table``; a test
  compares the page with it).

Adding a scenario setting is one ``Field`` row here: with ``table`` and
``key`` the file reads and writes it and the docs table lists it. The
cross-field rules (a current slower than the ship, the noise grid a multiple
of the step, the block-parameter overrides) stay in ``Scenario.__post_init__``.

Ranges are given in the file's units (degrees for ``deg`` fields); a
``Scenario`` built in Python is checked against the same range, its value
converted to the file's unit first.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Any

from amsv_blocks.guidance import guidance_laws
from amsv_blocks.planning import PAPER_POSES

from .vessel_contract import VESSEL_MODELS
from .wiring import HEADING_OPTIONS

__all__ = ["Field", "SCENARIO_FIELDS", "FIELDS_BY_NAME", "file_fields", "scenario_dataclass", "attributes_doc",
           "markdown_table", "HS_MAX_M", "SENSING_LEVELS"]

#: Largest significant wave height a scenario takes (m): the top of the WMO sea-state code
#: (sea state 9, "phenomenal", is H_1/3 over 14 m). The wave loads are linear in H_1/3 and the
#: supply vessel's model is a low-speed manoeuvring one; beyond this neither means anything.
HS_MAX_M = 14.0

#: Position sensing levels of ``Scenario.position``.
SENSING_LEVELS = ("ideal", "gnss", "rtk")

_KINDS = ("float", "int", "bool", "str", "choice", "points", "row", "poses", "faults", "params")


@dataclasses.dataclass(frozen=True)
class Field:
    """One setting: a ``Scenario`` field, a key of the scenario file, or both.

    Attributes
    ----------
    name : str or None
        The ``Scenario`` attribute; None for a key of the file only (a
        planner option, an obstacle's key).
    kind : str
        ``"float"``, ``"int"``, ``"bool"``, ``"str"``, ``"choice"``,
        ``"points"`` (rows of numbers), ``"row"`` (one row), and the
        structured ``"poses"``, ``"faults"``, ``"params"``.
    default : Any
        The default, inside units (radians).
    doc : str
        What it is (one phrase; the docs table and the ``Attributes`` docs).
    unit : str
        Unit in the file (and inside, except for ``deg`` fields: radians).
    low, high : float or None
        Allowed range in the file's unit (None: unbounded).
    open_low, open_high : bool
        Exclude the low / high end.
    optional : bool
        None is a value (``none`` says what it means).
    none : str
        What None means, for the docs.
    nonzero : bool
        Zero is refused.
    choices : tuple or callable
        Valid strings of a ``"choice"`` (a callable is asked at check time).
    columns : tuple of int
        Row lengths of ``"points"`` / ``"row"``.
    min_rows : int
        Fewest rows of ``"points"``.
    table, key : str or None
        Where the file holds it (``"run"``, ``"dt"``); None: not in the file.
    deg : bool
        Degrees in the file, radians inside.
    block_key : str or None
        The block parameter the field sets (``hs_m`` -> ``hs``): refused in
        ``Scenario.params`` and in ``[guidance]``.
    why : str
        Where the range comes from (added to an out-of-range message).
    default_doc : str
        The default as the docs table states it, where it is a rule rather
        than a value.
    allow_inf : bool
        ``inf`` is a value (``kappa_max``: no bound).
    """

    name: str | None
    kind: str
    default: Any = None
    doc: str = ""
    unit: str = ""
    low: float | None = None
    high: float | None = None
    open_low: bool = False
    open_high: bool = False
    optional: bool = False
    none: str = ""
    nonzero: bool = False
    choices: Any = ()
    columns: tuple = (2,)
    min_rows: int = 1
    table: str | None = None
    key: str | None = None
    deg: bool = False
    block_key: str | None = None
    why: str = ""
    default_doc: str = ""
    allow_inf: bool = False

    def __post_init__(self):
        if self.kind not in _KINDS:
            raise ValueError(f"Field {self.name or self.key!r}: kind must be one of {_KINDS}, got {self.kind!r}")

    # -- the range -------------------------------------------------------------------
    def valid_choices(self) -> tuple:
        """The valid strings of a ``"choice"`` field.

        Returns
        -------
        tuple of str
        """
        return tuple(self.choices() if callable(self.choices) else self.choices)

    def range_text(self) -> str:
        """The range in interval notation with the unit: ``(0, 14] m``.

        Returns
        -------
        str
            Empty when unbounded.
        """
        if self.low is None and self.high is None:
            return ""
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        text = ("(" if self.open_low or self.low is None else "[") + f"{lo}, {hi}"
        text += ")" if self.open_high or self.high is None else "]"
        return text + (f" {self.unit}" if self.unit else "")

    def problem(self, value: Any) -> str | None:
        """What is wrong with a value in the file's units, or None.

        Parameters
        ----------
        value : Any
            The value as the file gives it (degrees for ``deg`` fields).

        Returns
        -------
        str or None
            The reason, to follow ``key = value: `` in a message.
        """
        if value is None:
            return None if self.optional else "must be given"
        kind = self.kind
        if kind in ("float", "int"):
            if kind == "int" and not (isinstance(value, numbers.Integral) and not isinstance(value, bool)):
                floor = f" >= {self.low:g}" if self.low is not None and self.high is None else ""
                return "must be an integer" + floor
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                return f"must be a number ({self.unit or 'dimensionless'})"
            if not math.isfinite(value) and not (self.allow_inf and value == math.inf):
                return "must be finite"
            lo_bad = self.low is not None and (value < self.low or (self.open_low and value == self.low))
            hi_bad = self.high is not None and (value > self.high or (self.open_high and value == self.high))
            if lo_bad or hi_bad:
                why = f" ({self.why})" if self.why else ""
                return f"out of range, must lie in {self.range_text()}{why}"
            if self.nonzero and value == 0:
                return "must not be zero"
            return None
        if kind == "bool":
            return None if isinstance(value, bool) else "must be true or false"
        if kind == "str":
            return None if isinstance(value, str) and value else "must be a non-empty string"
        if kind == "choice":
            choices = self.valid_choices()
            return None if value in choices else f"must be one of {', '.join(repr(c) for c in choices)}"
        if kind in ("points", "row", "poses"):
            return self._points_problem(value)
        return None  # faults, params: checked by their own functions

    def _points_problem(self, value: Any) -> str | None:
        what = " or ".join(str(n) for n in self.columns)
        if self.kind == "row":
            if not isinstance(value, (list, tuple)) or len(value) not in self.columns or not all(
                    isinstance(c, numbers.Real) and not isinstance(c, bool) for c in value):
                return f"must be a list of {what} numbers ({self.unit})"
            return None if all(math.isfinite(c) for c in value) else "must be finite"
        if not isinstance(value, (list, tuple)) or not value or not all(isinstance(r, (list, tuple)) for r in value):
            return f"must be a list of rows, each of {what} numbers ({self.unit})"
        if len(value) < self.min_rows:
            return f"needs at least {self.min_rows} rows, got {len(value)}"
        return None

    def to_file(self, value: Any) -> Any:
        """An inside value in the file's units and type (None stays None).

        Parameters
        ----------
        value : Any
            The ``Scenario`` attribute.

        Returns
        -------
        Any
            Degrees for ``deg`` fields; ``float`` / ``int`` / ``bool`` for those kinds.
        """
        if value is None:
            return None
        if self.kind == "float":
            return math.degrees(value) if self.deg else float(value)
        if self.kind == "int":
            return int(value)
        if self.kind == "bool":
            return bool(value)
        return value

    def from_file(self, value: Any) -> Any:
        """A checked file value in inside units (radians for ``deg`` fields).

        Parameters
        ----------
        value : Any
            The value as the file gives it.

        Returns
        -------
        Any
        """
        if self.kind == "float" and value is not None:
            return math.radians(value) if self.deg else float(value)
        if self.kind == "int" and value is not None:
            return int(value)
        return value

    def check(self, value: Any) -> None:
        """Refuse an inside value this field does not take (``Scenario`` construction).

        Parameters
        ----------
        value : Any
            The attribute's value (radians for ``deg`` fields).

        Raises
        ------
        ValueError
            ``Scenario.<name> = <value>: <reason>``.
        """
        shown = value
        if self.kind == "float" and self.deg and isinstance(value, numbers.Real) and not isinstance(value, bool):
            value = math.degrees(value)
        why = self.problem(value)
        if why is not None:
            unit = f" {self.unit}" if self.unit and not self.deg and self.kind == "float" else ""
            raise ValueError(f"Scenario.{self.name} = {shown!r}{unit}: {why}")

    def type_text(self) -> str:
        """The type and range as the docs table gives them.

        Returns
        -------
        str
        """
        kind = self.kind
        if kind == "float":
            rng = self.range_text()
            text = rng if rng else ("number" + (f" ({self.unit})" if self.unit else ""))
            text = text if self.unit or not rng else text + " (-)"
        elif kind == "int":
            rng = self.range_text()
            text = "integer" + (f" in {rng}" if rng else "")
        elif kind == "bool":
            text = "`true` / `false`"
        elif kind == "str":
            text = "text"
        elif kind == "choice":
            choices = self.valid_choices()
            text = ", ".join(f'`"{c}"`' for c in choices)
        elif kind == "points":
            text = f"`[[x, y], ...]`, at least {self.min_rows} ({self.unit})"
        elif kind == "row":
            n = self.columns[0]
            text = f"a list of {n} numbers ({self.unit})"
        elif kind == "poses":
            text = f"`[[x, y, heading_deg], ...]`, at least {self.min_rows}, a 4th column the curvature ({self.unit})"
        elif kind == "faults":
            text = "an array of tables (`amsv_blocks.faults`)"
        else:
            text = "numbers"
        if self.nonzero:
            text += ", not 0"
        return text

    def default_text(self) -> str:
        """The default as the docs table gives it.

        Returns
        -------
        str
        """
        if self.default_doc:
            return self.default_doc
        value = self.to_file(self.default)
        if value is None:
            return self.none or "none"
        if isinstance(value, bool):
            return "true" if value else "false"
        if isinstance(value, str):
            return f'`"{value}"`'
        if isinstance(value, float):
            return f"{value:g}"
        if isinstance(value, int):
            return str(value)
        return "none" if value in ((), []) else str(value)


def _f(name, default, doc, unit="", table=None, key=None, **kw) -> Field:
    return Field(name, "float", default, doc, unit, table=table, key=key, **kw)


def _b(name, default, doc, table=None, key=None) -> Field:
    return Field(name, "bool", default, doc, table=table, key=key)


#: The scenario's fields, in the order of the file's tables.
SCENARIO_FIELDS: tuple[Field, ...] = (
    # --- route (6.1) --------------------------------------------------------------------
    Field("poses", "poses", tuple(tuple(float(v) for v in row) for row in PAPER_POSES),
          "the route: (x m, y m, heading, curvature 1/m) per target; headings in radians inside", "m, m, deg[, 1/m]",
          table="route", key="poses", columns=(3, 4), min_rows=2,
          default_doc="the paper's five poses (6.1); with `waypoints`, one of the two"),
    Field("planner", "choice", "algorithm1", "the planner (`plan_path` method): Algorithm 1 (the paper's) or one "
          "spiral per pose pair", choices=("algorithm1", "direct"), table="route", key="planner"),
    _f("kappa_max", None, "curvature bound of the route's planner in Python (the file's `[route] kappa_max` is a "
       "planner option)", "1/m", low=0.0, open_low=True, optional=True, allow_inf=True,
       none="with `actuator_limits`, what the ship holds at `u_cruise` in this sea; without, none (inf: none)"),
    # --- ship ---------------------------------------------------------------------------
    Field("vessel_model", "choice", "supply", "the ship model (`systems.loops.VESSEL_MODELS`: `\"supply\"` the "
          "diagonal model (5), `\"supply-full\"` the full-matrix one)", choices=lambda: tuple(VESSEL_MODELS),
          table="ship", key="model"),
    _f("mass_scale", 1.0, "plant inertia factor (Table 3: 5/6, 1, 7/6); the controllers keep the nominal model", "",
       table="ship", key="mass_scale", low=0.0, high=10.0, open_low=True, block_key="mass_scale"),
    _b("actuator_limits", False, "the supply vessel's thruster limits (0.9 MN, 7.8 MN m) and 1 s lag in the "
       "actuator block", table="ship", key="actuator_limits"),
    # --- sea ----------------------------------------------------------------------------
    _f("hs_m", 3.8, "significant wave height H_1/3 (paper Section 6): the wave block's `hs`", "m", table="sea",
       key="hs", low=0.0, high=HS_MAX_M, open_low=True, block_key="hs",
       why="the top of the WMO sea-state code, sea state 9 'phenomenal': the linear wave loads and the low-speed "
           "vessel model mean nothing beyond it"),
    Field("seed", "int", 1, "the sea's white-noise seed (the same sea for every loop)", table="sea", key="seed",
          low=0),
    _f("current_speed", 0.0, "constant current; below the ship's speed `u_cruise` (against a current as fast as "
       "the ship it makes no way over ground)", "m/s", table="sea", key="current_speed", low=0.0, high=5.0,
       block_key="current_speed"),
    _f("current_dir", 0.0, "direction the current flows towards", "deg", table="sea",
       key="current_dir_deg", low=-360.0, high=360.0, deg=True, block_key="current_dir"),
    _f("drift_scale", 1.0, "factor on the wave block's drift loads, mean and varying", "", table="sea",
       key="drift_scale", low=0.0, high=100.0),
    _f("noise_dt_s", 0.1, "sample time of the white-noise inputs, a whole multiple of `dt_s`", "s", low=0.0,
       open_low=True),
    # --- guidance -----------------------------------------------------------------------
    Field("guidance", "choice", "ft-eso-los", "the guidance law (`run_scenario` uses it when none is named)",
          choices=guidance_laws, table="guidance", key="law"),  # the registry's: the shipped laws and any registered
    _b("rate_feedforward", False, "feed the path's tangent rate into the heading command filter", table="guidance",
       key="rate_feedforward"),
    Field("heading", "choice", None, "the heading controller (`build_loop(heading=...)`)",
          choices=lambda: tuple(HEADING_OPTIONS), optional=True, table="guidance", key="heading",
          none="by the thrusters: the lag-aware one with `actuator_limits`, the paper's (49)-(50) without"),
    _b("speed_governor", True, "with a thruster fault: slow the surge reference to the speed at which the "
       "sharpest turn is held with the moment left (`amsv_blocks.speed_governor`); only in loops with the fault "
       "blocks", table="guidance", key="speed_governor"),
    # --- run: initial state, step, length ------------------------------------------------
    _f("u_cruise", 3.0, "cruise (surge) speed reference and initial surge speed", "m/s", table="run", key="speed",
       low=0.0, high=15.0, open_low=True),
    _f("t_final_s", None, "simulated time; at most what the (avoided) route takes from `s0` at `speed`", "s",
       table="run", key="duration", low=0.0, high=1e6, open_low=True, optional=True,
       none="to `end_margin` before the end of the (avoided) path"),
    _f("dt_s", 0.0125, "RK4 step, a divisor of the 0.1 s noise grid: the largest that passes the step check "
       "(docs/wear.md)", "s", table="run", key="dt", low=0.0, high=0.1, open_low=True),
    _f("y_e0_m", 30.0, "initial cross-track offset, left positive; inside the 300 m divergence guard "
       "(`ye_guard_m`) for a file", "m", table="run", key="y_e0", low=-1000.0, high=1000.0, nonzero=True),
    _f("s0_m", 0.0, "start point along the path", "m", table="run", key="s0", low=0.0),
    _f("steady_start_s", 600.0, "start of the steady-state metrics window, which must span at least 60 s "
       "(`amsv_blocks.metrics.MIN_WINDOW_S`)", "s", table="run", key="steady_start", low=0.0, open_low=True,
       default_doc="600, or half a shorter run (with neither `steady_start` nor `duration`: `min(600, half the run)` "
                   "once the route is planned)"),
    _f("end_margin_m", 250.0, "stop this far before the path end", "m", table="run", key="end_margin", low=0.0,
       open_low=True),
    _f("v0_mps", None, "initial sway", "m/s", optional=True, none="the steady sway of the mean drift load, "
       "`drift_mean_sway / d22`"),
    _f("ye_guard_m", 300.0, "`|y_e|` beyond this stops a run as diverged", "m", low=0.0, open_low=True),
    _f("settle_fraction", 0.05, "settling band, a fraction of `|y_e(0)|`", "", low=0.0, open_low=True),
    # --- sensors and loop options (beyond the paper) -----------------------------------------
    _b("navigation", False, "compass and rate gyro through the navigation filter", table="sensors", key="navigation"),
    _b("sensor_noise", False, "seeded compass and rate-gyro noise (fed raw unless `navigation`)", table="sensors",
       key="noise"),
    _f("gyro_bias_degps", 0.0, "constant rate-gyro bias in the sensor noise", "deg/s", table="sensors",
       key="gyro_bias_degps", low=-10.0, high=10.0),
    Field("position", "choice", "ideal", "position sensing: the true position, or a GNSS receiver of that level "
          "through the position filter (implies `navigation`)", choices=SENSING_LEVELS, table="sensors",
          key="position"),
    _b("wave_filter", False, "heading wave filter: every reader of `psi`, `r` reads its low-frequency estimate"),
    _b("track_filter", False, "cross-track wave filter: the guidance reads its low-frequency `y_e`"),
    Field("faults", "faults", (), "faults in time windows (`amsv_blocks.faults`: a lost thruster, a frozen "
          "compass, ...)", table="faults"),
    # --- metrics --------------------------------------------------------------------------
    # --- block-parameter overrides ---------------------------------------------------------
    Field("params", "params", (), "block-parameter overrides (`Delta = 20`, `k4 = 3`), each checked by its "
          "block's validator; a `Scenario` stores them sorted, `((key, value), ...)`", table="guidance",
          default_doc="none: the blocks' `DEFAULT_PARAMS` (under the thrusters' heading loop "
                      "`limits_params(law, speed)`: the law's tuned gains and `ACTUATOR_PARAMS`)"),
)

#: ``name -> Field`` of the Scenario fields.
FIELDS_BY_NAME = {f.name: f for f in SCENARIO_FIELDS}


def file_fields(table: str) -> tuple[Field, ...]:
    """The scalar fields the file holds in ``table``, in order (``poses``, ``faults``, ``params`` left out).

    Parameters
    ----------
    table : str
        A file table (``"run"``).

    Returns
    -------
    tuple of Field
    """
    return tuple(f for f in SCENARIO_FIELDS if f.table == table and f.key is not None and f.kind != "poses")


def _annotation(f: Field) -> str:
    base = {"float": "float", "int": "int", "bool": "bool", "choice": "str", "str": "str"}.get(f.kind, "tuple")
    return f"{base} | None" if f.optional else base


def attributes_doc(fields=None) -> str:
    """The numpydoc ``Attributes`` section of the fields.

    Parameters
    ----------
    fields : sequence of Field, optional
        The table (default ``SCENARIO_FIELDS``).

    Returns
    -------
    str
        Indented for a class docstring.
    """
    import textwrap

    fields = SCENARIO_FIELDS if fields is None else fields
    lines = ["    Attributes", "    ----------"]
    for f in fields:
        unit = "rad" if f.deg else "" if f.kind == "poses" else f.unit
        lines.append(f"    {f.name} : {_annotation(f)}")
        text = f.doc[0].upper() + f.doc[1:]
        text += f" ({unit})." if unit else "."
        if f.optional and f.none:
            text += f" None: {f.none}."
        if f.table == "faults":
            text += " File: `[[faults]]`."
        elif f.key:
            text += f" File: `[{f.table}] {f.key}`."
        elif f.table:
            text += f" File: `[{f.table}]`."
        text = text.replace("`", "``")
        lines.extend(textwrap.wrap(text, 100, initial_indent=" " * 8, subsequent_indent=" " * 8,
                                   break_on_hyphens=False, break_long_words=False))
    return "\n".join(lines)


def scenario_dataclass(target=None, *, fields=None):
    """Make ``target`` a frozen dataclass whose fields and defaults are ``fields``.

    The class body holds only methods; ``{attributes}`` in its docstring is
    replaced with the generated ``Attributes`` section.

    Parameters
    ----------
    target : type, optional
        The class (the decorator's argument).
    fields : sequence of Field, optional
        The table (default ``SCENARIO_FIELDS``, read when the class is made).

    Returns
    -------
    type
        The dataclass.
    """

    def wrap(klass, fields=fields):
        fields = SCENARIO_FIELDS if fields is None else fields
        klass.__annotations__ = {f.name: _annotation(f) for f in fields}
        for f in fields:
            setattr(klass, f.name, f.default)
        if klass.__doc__ and "{attributes}" in klass.__doc__:
            klass.__doc__ = klass.__doc__.replace("    {attributes}", attributes_doc(fields))
        return dataclasses.dataclass(frozen=True)(klass)

    return wrap if target is None else wrap(target)


def markdown_table(rows) -> str:
    """The docs table of file keys: table, key, meaning, type and range (unit), default.

    Parameters
    ----------
    rows : sequence of (str, str, Field)
        ``(table, key cell, field)`` per row, in order
        (``amsv_blocks.app.scenario_schema.doc_rows``).

    Returns
    -------
    str
        A Markdown table; a table's name is given on its first row only.
    """
    out = ["| table | key | meaning | type, range (unit) | default |", "|---|---|---|---|---|"]
    last = None
    for table, key, f in rows:
        shown = "" if table == last else "(top)" if table == "" else f"`[[{table}]]`" if table in (
            "obstacles", "faults") else f"`[{table}]`"
        last = table
        cells = [shown, key, f.doc, f.type_text() + (f" ({f.why})" if f.why else ""), f.default_text()]
        out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(out)
