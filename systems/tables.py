"""The paper's Tables 1-3 from the table runs, the paper's own numbers, and their Markdown.

``tables_from_runs`` turns the five table runs (``batch.RUNS``, and the
wave-filter runs ``batch.FILTER_RUNS`` where given) into Tables 1-3 with
the metrics of ``amsv_blocks.systems.metrics`` (``loop_metrics``);
``PAPER_TABLES`` holds the paper's numbers in the same keys; the rest
formats them (``fmt``, ``wear_markdown``, ``wear_cells``, ``ranking``,
``summary_stats``). No file is written here.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np

from .batch import FILTER_CASES, MASS_CASES
from .metrics import TABLE12_KEYS, WEAR_KEYS, loop_metrics, metrics_row

__all__ = [
    "PAPER_TABLES",
    "GUIDANCE_LABEL",
    "FILTER_KEYS",
    "tables_from_runs",
    "filter_tables",
    "wear_markdown",
    "wear_cells",
    "fmt",
    "ranking",
    "summary_stats",
]

#: The paper's Tables 1-3 (Han & Sun 2025), in the keys of ``tables_from_runs``.
PAPER_TABLES = {
    "guidance": {
        "alos": {"settling_time_s": 381.0, "overshoot_pct": 15.8, "ye_max_m": 4.7684, "ye_rms_m": 0.6520,
                 "xe_max_m": 0.2587, "xe_rms_m": 0.0266},
        "ilos": {"settling_time_s": 304.0, "overshoot_pct": 29.2, "ye_max_m": 8.7522, "ye_rms_m": 1.2627,
                 "xe_max_m": 0.4267, "xe_rms_m": 0.0440},
        "ft-eso-los": {"settling_time_s": 45.17, "overshoot_pct": 1.12, "ye_max_m": 0.3391, "ye_rms_m": 0.0151,
                       "xe_max_m": 0.1176, "xe_rms_m": 0.0047},
    },
    "mass": {
        "5/6": {"cte_max_m": 0.4326, "cte_rms_m": 0.0876},
        "1": {"cte_max_m": 0.3391, "cte_rms_m": 0.0151},
        "7/6": {"cte_max_m": 0.6912, "cte_rms_m": 0.0978},
    },
}  # fmt: skip

#: Display names of the laws.
GUIDANCE_LABEL = {"ft-eso-los": "FT-ESO-LOS (proposed)", "alos": "ALOS", "ilos": "ILOS"}
#: Tracking metrics of a filter run (with the wear metrics ``WEAR_KEYS``).
FILTER_KEYS = ("settling_time_s", "ye_max_m", "ye_rms_m")


def tables_from_runs(runs: Mapping) -> dict:
    """Tables 1-3 from the five runs.

    Parameters
    ----------
    runs : Mapping
        ``{(guidance, mass_key): RunResult}`` for ``RUNS``.

    Returns
    -------
    dict
        ``guidance`` (law -> ``TABLE12_KEYS``), ``mass`` (mass key ->
        ``cte_max_m``, ``cte_rms_m``), ``details`` (law ->
        ``beta_within_0p1deg_s``, ``settling_band_m``, ``steady_window_s``)
        and ``actuators`` (``guidance`` -> law and ``mass`` -> mass key ->
        ``wear_metrics`` over the steady window); with filter runs
        among ``runs``, ``filters`` (``filter_tables``).
    """
    guidance, extra, wear = {}, {}, {"guidance": {}, "mass": {}}
    for g in ("ft-eso-los", "alos", "ilos"):
        m = loop_metrics(runs[(g, "1")])
        guidance[g] = {k: m[k] for k, _ in TABLE12_KEYS}
        extra[g] = {k: m[k] for k in ("beta_within_0p1deg_s", "settling_band_m", "steady_window_s")}
        wear["guidance"][g] = m["actuators"]
    mass = {}
    for key in MASS_CASES:
        m = loop_metrics(runs[("ft-eso-los", key)])
        mass[key] = {"cte_max_m": m["ye_max_m"], "cte_rms_m": m["ye_rms_m"]}
        wear["mass"][key] = m["actuators"]
    out = {"guidance": guidance, "mass": mass, "details": extra, "actuators": wear}
    if any(len(job) == 3 for job in runs):
        out["filters"] = filter_tables(runs)
    return out


def filter_tables(runs: Mapping) -> dict:
    """The Table 1-2 laws with the wave filters on and off: tracking and wear per case.

    Parameters
    ----------
    runs : Mapping
        ``{job: RunResult}`` with the plain runs ``(g, "1")`` (the case
        ``"off"``) and filter runs ``(g, "1", case)``.

    Returns
    -------
    dict
        ``case -> law -> {FILTER_KEYS..., WEAR_KEYS...}`` for every case of
        ``FILTER_CASES`` with runs, in that order (``settling_time_s``
        ``None`` when not settled).
    """
    filtered = {job[0] for job in runs if len(job) == 3}  # laws with filter runs: their plain run is "off"
    found = {}
    for job, res in runs.items():
        if job[1] == "1" and job[0] in filtered:
            found.setdefault(job[2] if len(job) == 3 else "off", {})[job[0]] = metrics_row(res, FILTER_KEYS)
    return {case: found[case] for case in FILTER_CASES if case in found}


def wear_markdown(rows: Mapping, title: str = "case") -> str:
    """A Markdown table of wear metrics: one row per case, one column per ``WEAR_KEYS`` entry.

    Parameters
    ----------
    rows : Mapping
        Case label -> ``wear_metrics`` (``None`` for a diverged run).
    title : str
        Header of the first column.

    Returns
    -------
    str
        The table (shares in %), ending in a newline.
    """
    lines = [f"| {title} | " + " | ".join(label.replace("(share)", "(%)") for _k, label, _s in WEAR_KEYS) + " |",
             "|---|" + "---|" * len(WEAR_KEYS)]  # fmt: skip
    for case, m in rows.items():
        if m is None:
            lines.append(f"| {case} | diverged |" + " |" * (len(WEAR_KEYS) - 1))
            continue
        lines.append(f"| {case} | " + " | ".join(wear_cells(m)) + " |")
    return "\n".join(lines) + "\n"


def wear_cells(m: Mapping, keys: Iterable[tuple] = WEAR_KEYS) -> list[str]:
    """Table cells of wear metrics: shares in %, the rest with three digits.

    Parameters
    ----------
    m : Mapping
        ``wear_metrics``.
    keys : iterable of tuple
        ``(key, label, share)`` entries of ``WEAR_KEYS``.

    Returns
    -------
    list of str
    """
    return [f"{100 * m[k]:.3g}" if share else fmt(m[k], 3) for k, _label, share in keys]


def fmt(v, digits: int = 4) -> str:
    """A table number: ``digits`` significant digits, "not settled" for ``None``, "n/a" for NaN.

    Parameters
    ----------
    v : float or None
        The value.
    digits : int
        Significant digits.

    Returns
    -------
    str
        The formatted number.
    """
    if v is None:
        return "not settled"
    if isinstance(v, float) and math.isnan(v):
        return "n/a"
    return f"{v:.{digits}g}"


def ranking(values: Mapping) -> str:
    """The laws ordered best (lowest) first, e.g. ``"ft-eso-los < alos = ilos"``.

    Parameters
    ----------
    values : Mapping
        Law -> value; ``None`` (or NaN) is the worst (``inf``).

    Returns
    -------
    str
        Equal values joined by ``=``, ties in the order of ``values``.
    """
    keyed = [(math.inf if v is None or math.isnan(v) else float(v), g) for g, v in values.items()]
    order = sorted(range(len(keyed)), key=lambda i: keyed[i][0])
    parts = [keyed[order[0]][1]]
    for prev, cur in zip(order, order[1:]):
        parts.append(("= " if keyed[cur][0] == keyed[prev][0] else "< ") + keyed[cur][1])
    return " ".join(parts)


def summary_stats(values: Iterable) -> dict:
    """Mean, sample standard deviation, min and max of the values that exist.

    Parameters
    ----------
    values : iterable of float or None
        One value per run; ``None`` (or NaN) = missing (not settled, diverged).

    Returns
    -------
    dict
        ``mean, std, min, max`` (``None`` if no value exists; ``std`` with
        ``ddof = 1``, ``None`` for fewer than two values), ``n`` (values that
        exist) and ``values`` (the input, NaN as ``None``).
    """
    vals = [None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v) for v in values]
    present = np.array([v for v in vals if v is not None], dtype=float)
    n = int(present.size)
    return {
        "mean": float(np.mean(present)) if n else None,
        "std": float(np.std(present, ddof=1)) if n >= 2 else None,
        "min": float(np.min(present)) if n else None,
        "max": float(np.max(present)) if n else None,
        "n": n,
        "values": vals,
    }
