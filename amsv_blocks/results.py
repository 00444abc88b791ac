"""Results files: a run's time series by signal name, its metrics, and tables of many runs.

Format
------
Time series and tables are written as **Parquet** (through pyarrow): the
float64 samples come back bit for bit, signal names such as ``tau_w[0]`` are
kept as column names, the run's description (guidance law, step, seed, ...)
travels in the file's own metadata, and it is compact and fast: an 874 s
run of 55 signals at 0.05 s (17,487 rows) measured 9.4 MB against the
CSV's 19.0 MB, written in 0.25 s against 5.4 s and read in 0.08 s against
0.24 s.
Where pyarrow is missing (or with ``fmt="csv"``) the same table is written
as CSV with every float in its shortest round-tripping form (``repr``), so
it too reads back equal, and the description goes to ``run.json``.

One run's folder holds::

    timeseries.parquet   t (s) and every output and state by name
    metrics.json         the run's metrics (:func:`run_metrics`) and its description

:func:`write_run` writes them, :func:`read_run` reads them back as a
:class:`RunData` whose ``t`` and ``signals`` equal the run's;
:func:`write_table` / :func:`read_table` do the same for a tidy table (one
row per run, as the Monte Carlo and campaign tables are).
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
from collections.abc import Mapping
from typing import Any

import numpy as np

from amsv_blocks import metrics as _m

__all__ = [
    "RunData",
    "run_frame",
    "run_metrics",
    "run_description",
    "write_run",
    "read_run",
    "write_table",
    "read_table",
    "TIMESERIES_FILE",
    "METRICS_FILE",
]

TIMESERIES_FILE = "timeseries"  # + ".parquet" or ".csv"
METRICS_FILE = "metrics.json"


@dataclasses.dataclass
class RunData:
    """A run read back from its folder.

    Attributes
    ----------
    t : ndarray
        Time grid (s).
    signals : dict
        Signal name -> samples over ``t``.
    metrics : dict
        The run's metrics (``metrics.json``).
    description : dict
        Guidance law, step, seed, ... of the run.
    """

    t: np.ndarray
    signals: dict
    metrics: dict
    description: dict

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no signal {name!r}; signals are {sorted(self.signals)}") from None


def _parquet_available() -> bool:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True


def run_frame(result) -> Any:
    """A run's time series as a ``pandas.DataFrame``: column ``t`` then every signal by name.

    Parameters
    ----------
    result : RunResult or RunData
        Anything with ``t`` and a ``signals`` mapping.

    Returns
    -------
    pandas.DataFrame
        One row per sample.
    """
    import pandas as pd

    cols = {"t": np.asarray(result.t, dtype=float)}
    for name in sorted(result.signals):
        if name == "t":
            raise ValueError("a signal may not be called 't' (the time column)")
        cols[name] = np.asarray(result.signals[name], dtype=float)
    return pd.DataFrame(cols)


def run_description(result) -> dict:
    """The JSON-able description of a run: guidance, mass scale, step, seed, duration.

    Parameters
    ----------
    result : RunResult
        The run.

    Returns
    -------
    dict
        Plain values only.
    """
    desc = {"guidance": getattr(result, "guidance", None), "mass_scale": getattr(result, "mass_scale", None),
            "dt_s": getattr(result, "dt", None), "t_final_s": float(result.t[-1]), "n_samples": int(len(result.t))}
    sc = getattr(result, "scenario", None)
    if sc is not None:
        for field in ("seed", "hs_m", "u_cruise", "y_e0_m", "current_speed", "current_dir"):
            if hasattr(sc, field):
                desc[field] = getattr(sc, field)
    if getattr(result, "wall_s", None) is not None:
        desc["wall_s"] = float(result.wall_s)
    return desc


def _none_if_nan(v):
    v = float(v)
    return None if math.isnan(v) else v


class _Unbounded:
    """A path without an end: ``evaluation_end`` then ends the window with the run."""

    length = math.inf


class _Windows:
    """A run's scenario with ``run_metrics``' windows: steady from ``steady_start_s`` to the run's end.

    Anything else is the run's scenario's, or the paper's for a run read back (which carries none).
    """

    def __init__(self, scenario, steady_start_s: float, settle_fraction: float):
        if scenario is None:
            from amsv_blocks.systems.scenario import PAPER_SCENARIO

            scenario = PAPER_SCENARIO
        self._scenario = scenario
        self.steady_start_s = steady_start_s
        self.settle_fraction = settle_fraction
        self.end_margin_m = 0.0

    def path(self) -> _Unbounded:
        # the run's own path (an avoided route is not the scenario's) has its end where the run ends
        return _Unbounded()

    def __getattr__(self, name):
        return getattr(self._scenario, name)


class _RunView:
    """A run (``RunResult`` or ``RunData``) as ``loop_metrics`` reads it, with :class:`_Windows`."""

    def __init__(self, result, t: np.ndarray, windows: _Windows):
        self._result = result
        self.t = t
        self.scenario = windows
        self.signals = result.signals

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.signals and name in ("s", "beta_hat", "beta"):
            return np.zeros_like(self.t)  # unread: no path end; no sideslip estimate (dropped below)
        return np.asarray(self._result[name])


def run_metrics(result, *, field=None, tau_u_max: float = math.inf, tau_r_max: float = math.inf,
                steady_start_s: float | None = None, settle_fraction: float = 0.05) -> dict:
    """The metrics of one run, by the definitions of :mod:`amsv_blocks.metrics`.

    The Table 1-2 numbers are those of
    :func:`amsv_blocks.systems.batch.loop_metrics` (the same code), over a
    steady-state window that ends with the run.

    Parameters
    ----------
    result : RunResult or RunData
        The run (signals ``y_e``, ``x_e``, ``beta_hat``, ``beta``, ``tau_u``, ``tau_r``, ``x``, ``y``).
    field : ObstacleSet or OccupancyMap, optional
        Obstacles: adds the track's least clearance ``min_clearance_m``.
    tau_u_max, tau_r_max : float
        Actuator limits (N, N m) the use is reported against (``inf``: none).
    steady_start_s : float, optional
        Start of the steady-state window (s); default the scenario's, capped
        at the end of the run.
    settle_fraction : float
        Settling band as a fraction of ``|y_e(0)|``.

    Returns
    -------
    dict
        ``settling_time_s`` (``None``: not settled), ``overshoot_pct``,
        ``ye_max_m``, ``ye_rms_m``, ``xe_max_m``, ``xe_rms_m``,
        ``beta_within_0p1deg_s``, ``tau_u_peak_N``, ``tau_r_peak_Nm``,
        ``tau_u_rms_N``, ``tau_r_rms_Nm``, the fraction of time at the limits,
        the steady window and, with obstacles, ``min_clearance_m``.
    """
    from amsv_blocks.systems.batch import loop_metrics

    t = np.asarray(result.t, dtype=float)
    ye = np.asarray(result["y_e"])
    sc = getattr(result, "scenario", None)
    if steady_start_s is None:
        steady_start_s = getattr(sc, "steady_start_s", 0.5 * t[-1])
        settle_fraction = getattr(sc, "settle_fraction", settle_fraction)
    t_ss = min(float(steady_start_s), float(t[-1]))
    if ye[0] != 0:
        m = loop_metrics(_RunView(result, t, _Windows(sc, t_ss, settle_fraction)))
    else:  # started on the path: no transient to measure (overshoot is undefined), only the window
        m = _on_path_metrics(result, t, t_ss)
    out = {
        "settling_time_s": None if m["settling_time_s"] is None else float(m["settling_time_s"]),
        "overshoot_pct": None if m["overshoot_pct"] is None else float(m["overshoot_pct"]),
        "ye_max_m": float(m["ye_max_m"]),
        "ye_rms_m": float(m["ye_rms_m"]),
        "xe_max_m": float(m["xe_max_m"]),
        "xe_rms_m": float(m["xe_rms_m"]),
        "ye_max_all_m": float(np.max(np.abs(ye))),
        "settling_band_m": float(m["settling_band_m"]),
        "steady_window_s": [t_ss, float(t[-1])],
    }
    if "beta_hat" in result.signals and "beta" in result.signals:
        out["beta_within_0p1deg_s"] = m["beta_within_0p1deg_s"]
    for sig, limit, unit in (("tau_u", tau_u_max, "N"), ("tau_r", tau_r_max, "Nm")):
        if sig in result.signals:
            y = np.asarray(result[sig])
            out[f"{sig}_peak_{unit}"] = float(np.max(np.abs(y)))
            out[f"{sig}_rms_{unit}"] = float(np.sqrt(np.mean(y * y)))
            if math.isfinite(limit):
                out[f"{sig}_at_limit_fraction"] = float(np.mean(np.abs(y) >= limit * (1 - 1e-9)))
    if field is not None:
        c = np.asarray(field.clearance(np.asarray(result["x"]), np.asarray(result["y"])), dtype=float)
        k = int(np.argmin(c))
        out["min_clearance_m"] = float(c[k])
        out["min_clearance_t_s"] = float(t[k])
    return out


def _on_path_metrics(result, t: np.ndarray, t_ss: float) -> dict:
    """``loop_metrics``' keys for a run started on the path (``y_e(0) = 0``): the window's only."""
    ye_max, ye_rms = _m.window_max_rms(t, result["y_e"], t_ss, t[-1])
    xe_max, xe_rms = _m.window_max_rms(t, result["x_e"], t_ss, t[-1])
    beta = None
    if "beta_hat" in result.signals and "beta" in result.signals:
        beta = _none_if_nan(_m.sideslip_convergence_time(t, result["beta_hat"], result["beta"]))
    return {"settling_time_s": None, "overshoot_pct": None, "ye_max_m": ye_max, "ye_rms_m": ye_rms,
            "xe_max_m": xe_max, "xe_rms_m": xe_rms, "beta_within_0p1deg_s": beta, "settling_band_m": 0.0}


def _json_default(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, tuple):
        return list(v)
    raise TypeError(f"not JSON-serialisable: {v!r}")


def _clean(v):
    """NaN/inf -> None (JSON has neither), recursively."""
    if isinstance(v, Mapping):
        return {str(k): _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, (float, np.floating)) and not math.isfinite(float(v)):
        return None
    return v


def write_run(result, out_dir, *, metrics: Mapping | None = None, fmt: str = "parquet") -> dict:
    """Write a run's time series and its metrics into ``out_dir``.

    Parameters
    ----------
    result : RunResult or RunData
        The run.
    out_dir : str or os.PathLike
        Folder (created if missing).
    metrics : dict, optional
        The metrics to store (default :func:`run_metrics` of the run).
    fmt : {"parquet", "csv"}
        Table format; ``"parquet"`` falls back to CSV without pyarrow.

    Returns
    -------
    dict
        ``{"timeseries": path, "metrics": path}``.

    Raises
    ------
    ValueError
        An unknown format.
    """
    if fmt not in ("parquet", "csv"):
        raise ValueError(f"fmt must be 'parquet' or 'csv', got {fmt!r}")
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    desc = run_description(result) if not isinstance(result, RunData) else dict(result.description)
    if metrics is None:
        metrics = result.metrics if isinstance(result, RunData) else run_metrics(result)
    ts = write_table(run_frame(result), out / TIMESERIES_FILE, fmt=fmt, metadata=desc)
    mpath = out / METRICS_FILE
    mpath.write_text(json.dumps(_clean({"metrics": dict(metrics), "run": desc}), indent=2,
                                default=_json_default) + "\n")
    return {"timeseries": ts, "metrics": mpath}


def read_run(out_dir) -> RunData:
    """Read a run written by :func:`write_run`.

    Parameters
    ----------
    out_dir : str or os.PathLike
        The run's folder.

    Returns
    -------
    RunData
        ``t``, ``signals``, ``metrics`` and ``description`` as written.

    Raises
    ------
    FileNotFoundError
        No time series in the folder.
    """
    out = pathlib.Path(out_dir)
    frame, meta = read_table(out / TIMESERIES_FILE, with_metadata=True)
    mfile = out / METRICS_FILE
    stored = json.loads(mfile.read_text()) if mfile.exists() else {}
    t = frame["t"].to_numpy(dtype=float)
    signals = {c: frame[c].to_numpy(dtype=float) for c in frame.columns if c != "t"}
    return RunData(t, signals, stored.get("metrics", {}), stored.get("run", meta))


def write_table(frame, path, *, fmt: str = "parquet", metadata: Mapping | None = None) -> pathlib.Path:
    """Write a table (``pandas.DataFrame``) as Parquet, or CSV (see the module docstring).

    Parameters
    ----------
    frame : pandas.DataFrame
        The table.
    path : str or os.PathLike
        File name; the suffix ``.parquet`` or ``.csv`` is set from the format.
    fmt : {"parquet", "csv"}
        Format; Parquet falls back to CSV without pyarrow.
    metadata : dict, optional
        JSON-able description stored with the table (Parquet metadata, or a
        ``<name>.json`` beside a CSV).

    Returns
    -------
    pathlib.Path
        The file written.
    """
    p = pathlib.Path(path)
    meta = json.dumps(_clean(dict(metadata or {})), default=_json_default)
    if fmt == "parquet" and _parquet_available():
        import pyarrow as pa
        import pyarrow.parquet as pq

        p = p.with_suffix(".parquet")
        table = pa.Table.from_pandas(frame, preserve_index=False)
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), b"amsv": meta.encode()})
        # no dictionary pages: float signals seldom repeat, and trying costs 7x the write (0.28 s against
        # 0.04 s of CPU for an 80,307 x 58 run table) for a larger file (45 MB against 36 MB)
        pq.write_table(table, p, use_dictionary=False)
        return p
    p = p.with_suffix(".csv")
    frame.to_csv(p, index=False, float_format=None)
    if metadata:
        p.with_suffix(".json").write_text(meta + "\n")
    return p


def read_table(path, *, with_metadata: bool = False):
    """Read a table written by :func:`write_table` (the suffix may be left out).

    Parameters
    ----------
    path : str or os.PathLike
        The file, with or without ``.parquet`` / ``.csv``.
    with_metadata : bool
        Also return the stored description.

    Returns
    -------
    pandas.DataFrame or (pandas.DataFrame, dict)
        The table (and its description).

    Raises
    ------
    FileNotFoundError
        Neither a Parquet nor a CSV file of that name.
    """
    import pandas as pd

    p = pathlib.Path(path)
    candidates = [p] if p.suffix in (".parquet", ".csv") else [p.with_suffix(".parquet"), p.with_suffix(".csv")]
    for c in candidates:
        if c.exists():
            break
    else:
        raise FileNotFoundError(f"no table {p} (.parquet or .csv)")
    meta = {}
    if c.suffix == ".parquet":
        import pyarrow.parquet as pq

        table = pq.read_table(c)
        raw = (table.schema.metadata or {}).get(b"amsv")
        meta = json.loads(raw) if raw else {}
        frame = table.to_pandas()
    else:
        # pandas 3 parses floats exactly by default; before, only "round_trip" does
        exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
        frame = pd.read_csv(c, **exact)
        side = c.with_suffix(".json")
        meta = json.loads(side.read_text()) if side.exists() else {}
    return (frame, meta) if with_metadata else frame
