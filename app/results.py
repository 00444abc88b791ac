"""Results files: a run's time series by signal name, its metrics, and tables of many runs.

This module reads and writes files; the numbers it stores come from
``amsv_blocks.systems.metrics`` (``run_metrics``), the one place a run's
metrics are computed.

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
    metrics.json         the run's metrics (``amsv_blocks.systems.metrics.run_metrics``) and its description
    manifest.json        every file of the folder with its SHA-256, the run's status and reason

``write_run`` writes them, ``read_run`` reads them back as a
``RunData`` whose ``t`` and ``signals`` equal the run's;
``write_table`` / ``read_table`` do the same for a tidy table (one
row per run, as the Monte Carlo and campaign tables are).

A folder is one unit
--------------------
A run folder is written as a whole (``run_folder``): every file goes
into a temporary folder beside it (``.<name>.partial-<pid>``, marked
``interrupted`` in its manifest until it is complete), and the finished
folder then takes the place of the old one in one step (Linux
``renameat2(RENAME_EXCHANGE)``; elsewhere two renames). A folder is thus
either the old complete run or the new one, never a mix; a run killed
half-way leaves its ``.partial`` folder marked ``interrupted`` (the next run
into the same place removes it). An existing folder is **replaced whole**
when everything in it is a run's (the files its manifest lists, or the
names the project writes, ``RUN_FILES``); a folder holding anything
else is refused (``RunFolderError``) and nothing in it is deleted.

``manifest.json`` lists the files with their SHA-256 and size, the
scenario's content hash, the package version, and the status: ``ok``,
``diverged`` (the run stopped: the reason says where), ``interrupted`` (not
finished) or ``invalid`` (it finished but its numbers do not mean what
they claim, e.g. the ship reached the route's end). ``read_run`` reads
only a folder whose files agree with its manifest and whose status is ``ok``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime
import hashlib
import json
import math
import os
import pathlib
import shutil
import sys
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = [
    "RunData",
    "run_columns",
    "run_frame",
    "run_description",
    "write_run",
    "read_run",
    "write_table",
    "read_table",
    "TIMESERIES_FILE",
    "METRICS_FILE",
    "MANIFEST_FILE",
    "RUN_FILES",
    "STATUSES",
    "RunFolderError",
    "run_folder",
    "StagedFolder",
    "write_manifest",
    "read_manifest",
    "check_folder",
    "file_sha256",
]

TIMESERIES_FILE = "timeseries"  # + ".parquet" or ".csv"
METRICS_FILE = "metrics.json"
MANIFEST_FILE = "manifest.json"

#: A run's status in its manifest.
STATUSES = ("ok", "diverged", "interrupted", "invalid")

#: The names the project writes into a run folder (``amsv run``, ``amsv plan``, ``write_run``):
#: a folder holding only these (and the files its manifest lists) may be replaced.
RUN_FILES = frozenset({
    MANIFEST_FILE, METRICS_FILE, "timeseries.parquet", "timeseries.csv", "timeseries.json", "timeseries.png",
    "track.png", "path.json", "path.png", "scenario.toml", "animation.gif", "animation.mp4",
})  # fmt: skip

_FORMAT = "amsv-run/1"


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
    manifest : dict
        The folder's ``manifest.json`` (empty for a run not read from a folder).
    """

    t: np.ndarray
    signals: dict
    metrics: dict
    description: dict
    manifest: dict = dataclasses.field(default_factory=dict)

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


def run_columns(result) -> dict[str, np.ndarray]:
    """A run's time series as columns: ``t`` then every signal by name (sorted), float64.

    Parameters
    ----------
    result : RunResult or RunData
        Anything with ``t`` and a ``signals`` mapping.

    Returns
    -------
    dict of str to ndarray
        One array per column, one entry per sample (the run's own arrays where they are float64 already).
    """
    cols = {"t": np.asarray(result.t, dtype=float)}
    for name in sorted(result.signals):
        if name == "t":
            raise ValueError("a signal may not be called 't' (the time column)")
        cols[name] = np.asarray(result.signals[name], dtype=float)
    return cols


def run_frame(result) -> Any:
    """A run's time series as a ``pandas.DataFrame``: column ``t`` then every signal by name.

    Parameters
    ----------
    result : RunResult or RunData
        Anything with ``t`` and a ``signals`` mapping.

    Returns
    -------
    pandas.DataFrame
        One row per sample (the columns of ``run_columns``).
    """
    import pandas as pd

    return pd.DataFrame(run_columns(result))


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


class RunFolderError(ValueError):
    """A results folder that cannot be written, replaced or read (the message names it and why)."""


def file_sha256(path) -> str:
    """The SHA-256 of a file's bytes, as hex.

    Parameters
    ----------
    path : str or os.PathLike
        The file.

    Returns
    -------
    str
        64 hex digits.
    """
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _atomic_write_text(path: pathlib.Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def write_manifest(folder, *, status: str, reason: str = "", scenario_hash: str | None = None,
                   extra: Mapping | None = None) -> pathlib.Path:
    """Write ``manifest.json``: every file of ``folder`` with its checksum, and the run's status.

    Parameters
    ----------
    folder : str or os.PathLike
        The run's folder (its files are listed as they are now).
    status : {"ok", "diverged", "interrupted", "invalid"}
        The run's status (module docstring).
    reason : str
        Why, for any status but ``ok`` (one line).
    scenario_hash : str, optional
        The scenario's content hash (``amsv_blocks.app.scenario_toml.scenario_hash``).
    extra : Mapping, optional
        More JSON-able entries (the command, the seed, ...).

    Returns
    -------
    pathlib.Path
        The manifest, written atomically.

    Raises
    ------
    ValueError
        An unknown status, or a status other than ``ok`` without a reason.
    """
    if status not in STATUSES:
        raise ValueError(f"status must be one of {STATUSES}, got {status!r}")
    if status != "ok" and not str(reason).strip():
        raise ValueError(f"a run with status {status!r} needs its reason")
    from amsv_blocks import __version__

    folder = pathlib.Path(folder)
    files = {}
    for f in sorted(folder.iterdir(), key=lambda q: q.name):
        if f.is_file() and f.name != MANIFEST_FILE and not f.name.startswith("."):
            files[f.name] = {"sha256": file_sha256(f), "bytes": f.stat().st_size}
    doc = {"format": _FORMAT, "package": "amsv-blocks", "package_version": __version__, "status": status,
           "reason": " ".join(str(reason).split()), "scenario_sha256": scenario_hash,
           "written_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
           "files": files, **_clean(dict(extra or {}))}
    path = folder / MANIFEST_FILE
    _atomic_write_text(path, json.dumps(doc, indent=1, default=_json_default) + "\n")
    return path


def read_manifest(folder) -> dict:
    """The ``manifest.json`` of a run folder.

    Parameters
    ----------
    folder : str or os.PathLike
        The folder.

    Returns
    -------
    dict
        The manifest as written by ``write_manifest``.

    Raises
    ------
    RunFolderError
        No manifest, or one that is not this project's.
    """
    path = pathlib.Path(folder) / MANIFEST_FILE
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RunFolderError(f"{folder}: no {MANIFEST_FILE} (not a complete run folder)") from None
    except (OSError, ValueError) as exc:
        raise RunFolderError(f"{path}: unreadable manifest ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != _FORMAT or not isinstance(doc.get("files"), dict):
        raise RunFolderError(f"{path}: not a manifest of an amsv run")
    return doc


def check_folder(folder, *, require_ok: bool = True) -> dict:
    """Check that a run folder's files are those of its manifest (names, sizes, checksums).

    Parameters
    ----------
    folder : str or os.PathLike
        The run's folder.
    require_ok : bool
        Also refuse a run whose status is not ``ok``.

    Returns
    -------
    dict
        The manifest.

    Raises
    ------
    RunFolderError
        A missing or changed file, a time series or metrics file the manifest does not list, or
        (with ``require_ok``) a run that diverged, was interrupted or is invalid.
    """
    folder = pathlib.Path(folder)
    doc = read_manifest(folder)
    for name, info in doc["files"].items():
        f = folder / name
        if not f.is_file():
            raise RunFolderError(f"{folder}: {name} is listed in {MANIFEST_FILE} but missing")
        if f.stat().st_size != info.get("bytes") or file_sha256(f) != info.get("sha256"):
            raise RunFolderError(f"{folder}: {name} differs from the file {MANIFEST_FILE} lists "
                                 "(changed or written by another run)")
    # a time series or metrics the manifest does not list comes from another run (figures added later are harmless)
    stray = sorted(f.name for f in folder.iterdir() if f.name not in doc["files"]
                   and (f.name == METRICS_FILE or f.name.startswith(TIMESERIES_FILE + ".")) and f.suffix != ".png")
    if stray:
        raise RunFolderError(f"{folder}: {', '.join(stray)} not listed in {MANIFEST_FILE} (left by another run)")
    if require_ok and doc.get("status") != "ok":
        raise RunFolderError(f"{folder}: the run's status is {doc.get('status')!r}: {doc.get('reason') or '?'}")
    return doc


def _foreign(folder: pathlib.Path) -> list[str]:
    """What in an existing folder is not a run's (never deleted)."""
    listed = set()
    if (folder / MANIFEST_FILE).is_file():
        with contextlib.suppress(RunFolderError):
            listed = set(read_manifest(folder)["files"])
    return sorted(f.name + ("/" if f.is_dir() else "") for f in folder.iterdir()
                  if f.is_dir() or not (f.name in RUN_FILES or f.name in listed))


def check_target(out: pathlib.Path) -> None:
    for parent in out.parents:
        if parent.exists() and not parent.is_dir():
            raise RunFolderError(f"{out}: {parent} is a file, not a folder")
    if out.exists() or out.is_symlink():
        if not out.is_dir() or out.is_symlink():
            raise RunFolderError(f"{out} exists and is not a folder")
        foreign = _foreign(out)
        if foreign:
            shown = ", ".join(foreign[:5]) + (", ..." if len(foreign) > 5 else "")
            raise RunFolderError(f"{out} holds {len(foreign)} file(s) that are not an amsv run's ({shown}); "
                                 "a run replaces a whole folder and never deletes those: choose another "
                                 "folder or move them")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def _remove_run(folder: pathlib.Path) -> None:
    """Delete a replaced run folder: only a run's files, then the folder if it is empty."""
    listed = set()
    with contextlib.suppress(RunFolderError):
        listed = set(read_manifest(folder)["files"])
    for f in folder.iterdir():
        if f.is_file() and (f.name in RUN_FILES or f.name in listed or f.name.startswith(".")):
            f.unlink()
    try:
        folder.rmdir()
    except OSError:
        warnings.warn(f"{folder}: kept (it holds files that are not a run's)", stacklevel=3)


def _clean_stale(out: pathlib.Path) -> None:
    """Remove the ``.partial`` folders that dead runs into ``out`` left (they are this project's)."""
    prefix = f".{out.name}.partial-"
    for d in out.parent.glob(prefix + "*"):
        pid = d.name[len(prefix):]
        if not (d.is_dir() and pid.isdigit()) or (int(pid) != os.getpid() and _pid_alive(int(pid))):
            continue
        try:
            status = read_manifest(d).get("status")
        except RunFolderError:
            continue
        if status == "interrupted" and not _foreign(d):
            _remove_run(d)


def _exchange(a: pathlib.Path, b: pathlib.Path) -> bool:
    """Swap two paths in one step (Linux ``renameat2(RENAME_EXCHANGE)``); False where unavailable."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    at_fdcwd, rename_exchange = -100, 2
    return fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0


class StagedFolder:
    """A run folder being written (``run_folder``): write into ``path``, then ``finish``.

    Attributes
    ----------
    path : pathlib.Path
        The temporary folder beside the target.
    target : pathlib.Path
        Where the folder goes when complete.
    """

    def __init__(self, path: pathlib.Path, target: pathlib.Path):
        self.path, self.target, self.manifest = path, target, None

    def finish(self, status: str = "ok", reason: str = "", scenario_hash: str | None = None,
               extra: Mapping | None = None) -> pathlib.Path:
        """Write the final manifest (the folder moves into place when the ``with`` block ends).

        Parameters
        ----------
        status : {"ok", "diverged", "interrupted", "invalid"}
            The run's status.
        reason : str
            Why, for any status but ``ok``.
        scenario_hash : str, optional
            The scenario's content hash.
        extra : Mapping, optional
            More JSON-able entries of the manifest.

        Returns
        -------
        pathlib.Path
            The manifest.
        """
        self.manifest = write_manifest(self.path, status=status, reason=reason, scenario_hash=scenario_hash,
                                       extra=extra)
        return self.manifest


@contextlib.contextmanager
def run_folder(out):
    """Write a run folder as one unit (module docstring): a temporary folder, moved into place.

    Parameters
    ----------
    out : str or os.PathLike
        The folder the run goes to; an existing one is replaced whole if
        everything in it is a run's.

    Yields
    ------
    StagedFolder
        Write into ``.path``; call ``.finish(status, reason, ...)`` before
        the block ends (a block left without it is finished ``ok``). A block
        left by an exception removes the temporary folder: ``out`` stays as it was.

    Raises
    ------
    RunFolderError
        ``out`` is a file, lies under a file, or holds files that are not a run's.
    """
    out = pathlib.Path(out)
    check_target(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise RunFolderError(f"{out}: a part of its path is a file, not a folder") from None
    _clean_stale(out)
    tmp = out.parent / f".{out.name}.partial-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    stage = StagedFolder(tmp, out)
    try:
        write_manifest(tmp, status="interrupted", reason=f"the run (process {os.getpid()}) did not finish")
        yield stage
        if stage.manifest is None:
            stage.finish("ok")
        check_target(out)
        if not out.exists():
            os.rename(tmp, out)
        elif _exchange(tmp, out):
            _remove_run(tmp)  # now the old run
        else:
            old = out.parent / f".{out.name}.old-{os.getpid()}"
            os.rename(out, old)
            os.rename(tmp, out)
            _remove_run(old)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def write_run_files(result, folder: pathlib.Path, metrics, fmt: str) -> dict:
    if fmt not in ("parquet", "csv"):
        raise ValueError(f"fmt must be 'parquet' or 'csv', got {fmt!r}")
    desc = run_description(result) if not isinstance(result, RunData) else dict(result.description)
    if metrics is None and isinstance(result, RunData):
        metrics = result.metrics
    elif metrics is None:
        from amsv_blocks.systems.metrics import run_metrics

        metrics = run_metrics(result)
    # the columns go to pyarrow as they are: no DataFrame (pandas' import and a copy of every column) on the way
    ts = write_table(run_columns(result), folder / TIMESERIES_FILE, fmt=fmt, metadata=desc)
    mpath = folder / METRICS_FILE
    _atomic_write_text(mpath, json.dumps(_clean({"metrics": dict(metrics), "run": desc}), indent=2,
                                         default=_json_default) + "\n")
    return {"timeseries": ts, "metrics": mpath}


def write_run(result, out_dir, *, metrics: Mapping | None = None, fmt: str = "parquet",
              scenario_hash: str | None = None) -> dict:
    """Write a run's time series, its metrics and the manifest as one folder (``run_folder``).

    Parameters
    ----------
    result : RunResult or RunData
        The run.
    out_dir : str or os.PathLike
        The folder (created, or replaced whole when it holds a run).
    metrics : dict, optional
        The metrics to store (default ``amsv_blocks.systems.metrics.run_metrics``
        of the run; a ``RunData``'s own stored metrics).
    fmt : {"parquet", "csv"}
        Table format; ``"parquet"`` falls back to CSV without pyarrow.
    scenario_hash : str, optional
        The scenario's content hash, recorded in the manifest.

    Returns
    -------
    dict
        ``{"timeseries": path, "metrics": path, "manifest": path}``.

    Raises
    ------
    ValueError
        An unknown format.
    RunFolderError
        ``out_dir`` cannot hold the run (a file, or a folder with files that are not a run's).
    """
    if fmt not in ("parquet", "csv"):
        raise ValueError(f"fmt must be 'parquet' or 'csv', got {fmt!r}")
    out = pathlib.Path(out_dir)
    with run_folder(out) as stage:
        files = write_run_files(result, stage.path, metrics, fmt)
        stage.finish("ok", scenario_hash=scenario_hash)
    return {k: out / v.name for k, v in {**files, "manifest": stage.manifest}.items()}


def read_run(out_dir) -> RunData:
    """Read a run written by ``write_run`` (or ``amsv run``), checked against its manifest.

    Parameters
    ----------
    out_dir : str or os.PathLike
        The run's folder.

    Returns
    -------
    RunData
        ``t``, ``signals``, ``metrics``, ``description`` and ``manifest`` as written.

    Raises
    ------
    RunFolderError
        Files that disagree with the manifest, or a run whose status is not
        ``ok`` (the message names the status and its reason).
    FileNotFoundError
        No time series in the folder.
    """
    out = pathlib.Path(out_dir)
    manifest = {}
    if (out / MANIFEST_FILE).exists():
        manifest = check_folder(out)
        names = [n for n in manifest["files"] if n.startswith(TIMESERIES_FILE + ".") and n[-4:] in (".csv", "quet")]
        if not names:
            raise RunFolderError(f"{out}: the manifest lists no time series (status {manifest['status']!r})")
        ts = out / names[0]
    else:  # a folder of an older version: no checks possible
        ts = out / TIMESERIES_FILE
    frame, meta = read_table(ts, with_metadata=True)
    mfile = out / METRICS_FILE
    stored = json.loads(mfile.read_text()) if mfile.exists() else {}
    t = frame["t"].to_numpy(dtype=float)
    signals = {c: frame[c].to_numpy(dtype=float) for c in frame.columns if c != "t"}
    return RunData(t, signals, stored.get("metrics", {}), stored.get("run", meta), manifest)


def write_table(frame, path, *, fmt: str = "parquet", metadata: Mapping | None = None) -> pathlib.Path:
    """Write a table (``pandas.DataFrame``, or columns by name) as Parquet, or CSV (see the module docstring).

    Parameters
    ----------
    frame : pandas.DataFrame or Mapping of str to array_like
        The table: a frame, or its columns in order (``run_columns``), all of one length.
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
        The file written (atomically: a temporary name, then renamed).
    """
    p = pathlib.Path(path)
    meta = json.dumps(_clean(dict(metadata or {})), default=_json_default)
    if fmt == "parquet" and _parquet_available():
        import pyarrow as pa
        import pyarrow.parquet as pq

        p = p.with_suffix(".parquet")
        if isinstance(frame, Mapping):
            table = pa.Table.from_arrays([_arrow_column(pa, v) for v in frame.values()],
                                         names=[str(k) for k in frame])
        else:
            table = pa.Table.from_pandas(frame, preserve_index=False)
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), b"amsv": meta.encode()})
        # no dictionary pages: float signals seldom repeat, and trying costs 7x the write (0.28 s against
        # 0.04 s of CPU for an 80,307 x 58 run table) for a larger file (45 MB against 36 MB)
        tmp = p.with_name(f".{p.name}.{os.getpid()}.tmp")
        pq.write_table(table, tmp, use_dictionary=False)
        os.replace(tmp, p)
        return p
    p = p.with_suffix(".csv")
    if metadata:
        _atomic_write_text(p.with_suffix(".json"), meta + "\n")
    if isinstance(frame, Mapping):
        import pandas as pd

        frame = pd.DataFrame(dict(frame))
    tmp = p.with_name(f".{p.name}.{os.getpid()}.tmp")
    frame.to_csv(tmp, index=False, float_format=None)
    os.replace(tmp, p)
    return p


def _arrow_column(pa, values):
    """One column as a pyarrow array; float64 columns from their buffer.

    ``pyarrow.array`` of a numpy array imports pandas to check whether it is
    a pandas object (0.6 s of CPU, the largest part of writing a run), so a
    1-D float64 column is handed over as its buffer (contiguous, copied
    only if it was a strided view): the same values, NaN kept as a value.
    """
    v = np.asarray(values)
    if v.ndim == 1 and v.dtype == np.float64:
        v = np.ascontiguousarray(v)
        return pa.Array.from_buffers(pa.float64(), len(v), [None, pa.py_buffer(v)])
    return pa.array(v)


def read_table(path, *, with_metadata: bool = False):
    """Read a table written by ``write_table`` (the suffix may be left out).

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
