"""The comparison campaign on Dask: one run per row of a tidy table, resumable.

A campaign is a list of ``Task`` (law, regime, seed, gains); every task
is one call of a *run function*

    run_fn(law: str, regime: str, seed: int, gains: Mapping[str, float]) -> Mapping[str, scalar]

returning flat scalars (cost terms, metrics, ``diverged``), so the Python
loop, the compiled backend or a toy plug in alike. A run that raises
``SimulationDiverged`` becomes a row with ``diverged = True`` and the reason;
any other exception is a bug and stops the campaign (the rows done so far
are kept).

``run_campaign`` runs the pending tasks on a Dask cluster through the
package's one executor (``systems.executor.map_unordered``:
``distributed.LocalCluster`` of worker *processes* by default, or the
running scheduler at ``scheduler=ADDRESS``; serially with ``in_process``), with a progress bar, and writes
the table after every ``checkpoint_every`` finished rows, atomically (a
temporary file renamed over the old one), as Parquet (pyarrow) or CSV by the
file's suffix. A rerun reads the table and runs only the tasks whose
``key`` is not in it, so an interrupted campaign resumes where it stopped.
Rows are ordered by the task list, not by completion, and every number in a
row comes from its seed only, so the same tasks give the same table
(``wall_time_s`` aside, the one column measured rather than computed).

Rows are keyed by **content** when the tasks carry it (``Task.of``'s
``scenario``, ``step`` and ``version``: the scenario's normalised content
hash, the RK4 step and the package version): the key is then the law, the
scenario hash, the seed, the gains, the step and the version, so a resumed
campaign whose scenario was edited runs the changed rows afresh instead of
reusing the old ones, and a moved file keeps its rows. Without them the key
is the law, the regime label, the seed and the gains. ``run_campaign``
says how many rows it reused (``DataFrame.attrs["reused"]``) and, with
``keep_other_rows=False``, how many rows of other tasks it dropped
(``attrs["discarded"]``). The table's metadata (``metadata=``: Parquet
schema metadata, or a ``.json`` beside a CSV, as
``amsv_blocks.app.results.write_table`` stores it) records what it came
from, e.g. the scenario's hash and TOML text, and its ``status``:
``interrupted`` while rows are pending, ``ok`` or ``diverged`` at the end.

Columns: ``key``, ``law``, ``regime``, ``seed``, ``gains`` (JSON, sorted
keys), one ``gain_<name>`` per gain (NaN where a law has no such gain),
with content keys ``scenario``, ``step``, ``package_version``; the run
function's keys, ``diverged``, ``status`` (``ok``, ``diverged`` or
``invalid``: a run that finished but does not mean what it claims, e.g. it
reached the route's end), ``diverged_reason`` (the reason of either),
``wall_time_s``.
"""

from __future__ import annotations

import dataclasses
import functools
import io
import json
import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np

from amsv_blocks.systems.executor import map_unordered

__all__ = [
    "Task",
    "make_tasks",
    "run_task",
    "run_campaign",
    "read_table",
    "write_table",
    "read_metadata",
    "toy_run",
    "compare_tables",
    "client_map",
    "MEASURED_COLUMNS",
]

#: Columns measured, not computed from the seed: left out of table comparisons.
MEASURED_COLUMNS = ("wall_time_s",)


@dataclasses.dataclass(frozen=True)
class Task:
    """One run of the campaign.

    Parameters
    ----------
    law : str
        Guidance law, e.g. ``"ft-eso-los"``.
    regime : str
        ``"paper"`` or ``"feasible"`` (any label).
    seed : int
        Wave seed.
    gains : tuple of (str, float)
        The law's parameters, sorted by name (hashable; see ``gains_dict``).
    scenario : str
        The scenario's content hash (empty: the row is keyed by the regime label).
    step : float or None
        The RK4 step (s), part of the key when given.
    version : str
        The package version, part of the key when given.
    """

    law: str
    regime: str
    seed: int
    gains: tuple = ()
    scenario: str = ""
    step: float | None = None
    version: str = ""

    @classmethod
    def of(cls, law: str, regime: str, seed: int, gains: Mapping | None = None, *, scenario: str = "",
           step: float | None = None, version: str = "") -> "Task":
        """A task with its gains given as a mapping.

        Parameters
        ----------
        law, regime : str
            Labels.
        seed : int
            Wave seed.
        gains : Mapping, optional
            Gain name -> value.
        scenario : str
            The scenario's content hash (``amsv_blocks.app.scenario_toml.scenario_hash``):
            with it the row is keyed by content, not by the regime label.
        step : float, optional
            The RK4 step (s), part of the key.
        version : str
            The package version, part of the key.

        Returns
        -------
        Task
        """
        items = tuple(sorted((str(k), float(v)) for k, v in (gains or {}).items()))
        for k, v in items:
            if not math.isfinite(v):
                raise ValueError(f"Task: gain {k!r} must be finite, got {v!r}")
        if step is not None and not (math.isfinite(float(step)) and float(step) > 0):
            raise ValueError(f"Task: step must be a positive number (s), got {step!r}")
        return cls(str(law), str(regime), int(seed), items, str(scenario), None if step is None else float(step),
                   str(version))

    def gains_dict(self) -> dict:
        """The gains as a dict.

        Returns
        -------
        dict
            Gain name -> value.
        """
        return dict(self.gains)

    @property
    def key(self) -> str:
        """Identity of the row: law, regime (or the scenario's hash), seed, gains, step and version.

        Floats as exact hex; with a scenario hash the regime label is left out
        (the content names the case, not where its file lies).
        """
        g = json.dumps({k: float.hex(v) for k, v in self.gains}, sort_keys=True)
        if not (self.scenario or self.step is not None or self.version):
            return f"{self.law}|{self.regime}|{self.seed}|{g}"
        where = f"scenario={self.scenario}" if self.scenario else self.regime
        step = "" if self.step is None else float.hex(self.step)
        return f"{self.law}|{where}|{self.seed}|{g}|dt={step}|v={self.version}"

    def content_columns(self) -> dict:
        """The row's content columns (``scenario``, ``step``, ``package_version``) that the task sets.

        Returns
        -------
        dict
        """
        out = {}
        if self.scenario:
            out["scenario"] = self.scenario
        if self.step is not None:
            out["step"] = self.step
        if self.version:
            out["package_version"] = self.version
        return out


def make_tasks(
    laws: Sequence[str],
    regimes: Sequence[str],
    seeds: Iterable[int],
    gains: Mapping | None = None,
    **content,
) -> list[Task]:
    """The full factorial task list, in a fixed order (regime, law, seed).

    Parameters
    ----------
    laws, regimes : sequence of str
        Labels.
    seeds : iterable of int
        Wave seeds.
    gains : Mapping, optional
        ``{(law, regime): gains}`` or ``{law: gains}`` (gains a mapping).
    **content
        ``scenario``, ``step``, ``version`` of ``Task.of`` (the same for every task).

    Returns
    -------
    list of Task

    Raises
    ------
    ValueError
        Duplicate seeds.
    """
    seeds = [int(s) for s in seeds]
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"make_tasks: duplicate seeds in {seeds}")
    gains = gains or {}
    out = []
    for regime in regimes:
        for law in laws:
            g = gains.get((law, regime), gains.get(law, {}))
            out.extend(Task.of(law, regime, s, g, **content) for s in seeds)
    return out


def run_task(run_fn: Callable, task: Task) -> dict:
    """Run one task and make its row (a divergence is a row, not an error).

    Parameters
    ----------
    run_fn : callable
        ``run_fn(law, regime, seed, gains) -> Mapping`` of scalars.
    task : Task
        The run.

    Returns
    -------
    dict
        The row (module docstring).
    """
    from amsv_blocks.simulate import SimulationDiverged

    t0 = time.perf_counter()
    try:
        result = dict(run_fn(task.law, task.regime, task.seed, task.gains_dict()))
        reason = str(result.pop("diverged_reason", "")) if result.get("diverged") else ""
    except SimulationDiverged as exc:
        notes = " ".join(getattr(exc, "__notes__", []))
        result, reason = {"diverged": True}, " ".join(f"{exc} {notes}".split())
    status = str(result.pop("status", "")) or ("diverged" if result.get("diverged") else "ok")
    if status not in ("ok", "diverged", "invalid"):
        raise ValueError(f"run_task: status must be 'ok', 'diverged' or 'invalid', got {status!r}")
    if status == "invalid":
        reason = str(result.pop("diverged_reason", "")) or "invalid"
    row = {"key": task.key, "law": task.law, "regime": task.regime, "seed": task.seed,
           "gains": json.dumps(task.gains_dict(), sort_keys=True), **task.content_columns()}
    row.update({f"gain_{k}": v for k, v in task.gains})
    for k, v in result.items():
        if k in row:
            raise ValueError(f"run_task: the run function returned the reserved column {k!r}")
        row[k] = v
    row["diverged"] = bool(result.get("diverged", False))
    row["status"] = status
    row["diverged_reason"] = reason
    row["wall_time_s"] = time.perf_counter() - t0
    return row


def _format(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix == ".parquet":
        return "parquet"
    if suffix == ".csv":
        return "csv"
    raise ValueError(f"campaign table must end in .parquet or .csv, got {str(path)!r}")


def read_table(path) -> "pandas.DataFrame":
    """The campaign table at ``path`` (an empty table when it does not exist).

    Parameters
    ----------
    path : str or Path
        ``*.parquet`` or ``*.csv``.

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    path = Path(path)
    fmt = _format(path)
    if not path.exists():
        return pd.DataFrame()
    if fmt == "parquet":
        # One read of the bytes: a writer may replace the file between two opens of it (a
        # resumed campaign's reader beside a running one), which pyarrow's reader would see torn.
        return pd.read_parquet(io.BytesIO(path.read_bytes()))
    return pd.read_csv(path, keep_default_na=True, dtype={"diverged_reason": str}).fillna({"diverged_reason": ""})


def write_table(df, path, metadata: Mapping | None = None) -> None:
    """Write the table atomically (temporary file, then rename).

    Parameters
    ----------
    df : pandas.DataFrame
        The table.
    path : str or Path
        ``*.parquet`` (pyarrow) or ``*.csv``.
    metadata : Mapping, optional
        JSON-able description stored with the table (``amsv_blocks.app.results.write_table``).
    """
    from amsv_blocks.app import results

    path = Path(path)
    fmt = _format(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    results.write_table(df, path, fmt=fmt, metadata=metadata)


def read_metadata(path) -> dict:
    """The description stored with a campaign table (``{}`` when it has none or does not exist).

    Parameters
    ----------
    path : str or Path
        ``*.parquet`` or ``*.csv``.

    Returns
    -------
    dict
    """
    from amsv_blocks.app import results

    path = Path(path)
    _format(path)
    if not path.exists():
        return {}
    return results.read_table(path, with_metadata=True)[1]


def _ordered(rows: list, tasks: Sequence[Task]):
    import pandas as pd

    order = {t.key: i for i, t in enumerate(tasks)}
    rows = sorted(rows, key=lambda r: (order.get(r["key"], len(order)), r["key"]))
    df = pd.DataFrame(rows)
    if "diverged_reason" in df:
        df["diverged_reason"] = df["diverged_reason"].fillna("").astype(str)
    return df


def _finished_status(rows: list) -> str:
    return "diverged" if any(r.get("status", "diverged" if r.get("diverged") else "ok") != "ok" for r in rows) else "ok"


def run_campaign(
    run_fn: Callable,
    tasks: Sequence[Task],
    path,
    *,
    scheduler: str | None = None,
    n_workers: int = 2,
    threads_per_worker: int = 1,
    progress: bool = True,
    checkpoint_every: int = 1,
    in_process: bool = False,
    keep_other_rows: bool = True,
    metadata: Mapping | None = None,
) -> "pandas.DataFrame":
    """Run the tasks not yet in the table at ``path`` on Dask; return the whole table.

    Parameters
    ----------
    run_fn : callable
        ``run_fn(law, regime, seed, gains) -> Mapping`` of scalars; a
        module-level function (it is pickled to the workers).
    tasks : sequence of Task
        The campaign (``make_tasks``); keys must be unique.
    path : str or Path
        The table, ``*.parquet`` or ``*.csv``; read first, rewritten as rows finish.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); default a
        ``distributed.LocalCluster`` of ``n_workers`` processes.
    n_workers, threads_per_worker : int
        Size of the local cluster (ignored with ``scheduler``).
    progress : bool
        Show a progress bar (tqdm) over the pending rows.
    checkpoint_every : int
        Rows between writes of the table.
    in_process : bool
        Run the pending tasks one after the other in this process (no Dask);
        the same rows, resumable the same way.
    keep_other_rows : bool
        Keep the rows of the table that belong to no task (after the tasks'
        rows); ``False`` drops them (a table of exactly these tasks).
    metadata : Mapping, optional
        Stored with the table, with ``status`` (``interrupted`` while rows
        are pending, then ``ok`` or ``diverged``) and ``rows``.

    Returns
    -------
    pandas.DataFrame
        Every row of the table, in task order; ``attrs["reused"]`` is the
        number of rows read back instead of run, ``attrs["discarded"]`` the
        rows of other tasks dropped.

    Raises
    ------
    ValueError
        Duplicate task keys, a bad suffix, ``n_workers < 1``.
    """
    from tqdm.auto import tqdm

    path = Path(path)
    _format(path)
    keys = [t.key for t in tasks]
    if len(set(keys)) != len(keys):
        raise ValueError("run_campaign: duplicate tasks (same law, regime, seed and gains)")
    if int(n_workers) < 1 or int(checkpoint_every) < 1:
        raise ValueError(f"n_workers and checkpoint_every must be >= 1, got {n_workers}, {checkpoint_every}")
    old = read_table(path)
    rows = old.to_dict("records") if len(old) else []
    wanted = set(keys)
    discarded = 0
    if not keep_other_rows:
        discarded = sum(r["key"] not in wanted for r in rows)
        rows = [r for r in rows if r["key"] in wanted]
    done = {r["key"] for r in rows}
    reused = len(done & wanted)
    pending = [t for t in tasks if t.key not in done]

    def write(status: str):
        df = _ordered(rows, tasks)
        write_table(df, path, metadata={**dict(metadata or {}), "status": status, "rows": len(df)})
        return df

    def finish():
        df = write(_finished_status(rows) if not pending_left() else "interrupted")
        df.attrs.update(reused=reused, discarded=discarded)
        return df

    finished = set()

    def pending_left() -> bool:
        return any(t.key not in finished for t in pending)

    if not pending:
        return finish()
    since = 0
    work = functools.partial(run_task, run_fn)
    how = {"executor": "serial"} if in_process else {"executor": "dask", "workers": int(n_workers),
                                                     "scheduler": scheduler, "threads_per_worker": int(threads_per_worker)}
    with tqdm(total=len(pending), desc="campaign", unit="run", disable=not progress) as bar:
        for _i, row in map_unordered(work, pending, **how):
            rows.append(row)
            finished.add(row["key"])
            bar.update(1)
            since += 1
            if since >= checkpoint_every:
                write("interrupted" if pending_left() else _finished_status(rows))
                since = 0
    return finish()


def client_map(client) -> Callable:
    """A ``map``-like evaluator on a Dask client (for ``analysis.tuning``'s ``map_fn``).

    Parameters
    ----------
    client : distributed.Client
        A connected client.

    Returns
    -------
    callable
        ``f(fn, items) -> list``: ``fn`` on every item on the cluster, results in order.
    """

    def _map(fn, items):
        return client.gather(client.map(fn, list(items), pure=False))

    return _map


def compare_tables(a, b, ignore: Sequence[str] = MEASURED_COLUMNS) -> bool:
    """Are two campaign tables the same, measured columns aside?

    Parameters
    ----------
    a, b : pandas.DataFrame
        Tables.
    ignore : sequence of str
        Columns left out (default the wall time).

    Returns
    -------
    bool
    """
    import pandas as pd

    cols_a = [c for c in a.columns if c not in ignore]
    cols_b = [c for c in b.columns if c not in ignore]
    if cols_a != cols_b or len(a) != len(b):
        return False
    try:
        pd.testing.assert_frame_equal(a[cols_a].reset_index(drop=True), b[cols_b].reset_index(drop=True),
                                      check_exact=True, check_dtype=False)
    except AssertionError:
        return False
    return True


def toy_run(law: str, regime: str, seed: int, gains: Mapping, delay_s: float = 0.0) -> dict:
    """A cheap, deterministic stand-in for a closed-loop run (tests, demos, timing).

    A seeded first-order "cross-track error" ``y' = -k y + noise`` over
    2000 steps, scored like a run: ``ye_rms_m``, ``tau_rms`` and ``cost``;
    ``diverged`` when ``k <= 0``. ``delay_s`` adds CPU work of about that
    many seconds (a busy loop, so that workers in parallel really overlap).

    Parameters
    ----------
    law, regime : str
        Labels (mixed into the seed, so each law sees its own noise stream).
    seed : int
        Seed.
    gains : Mapping
        ``k`` (default 1.0) and ``w`` (default 0.1).
    delay_s : float
        Extra CPU time per run (s).

    Returns
    -------
    dict
    """
    k, w = float(gains.get("k", 1.0)), float(gains.get("w", 0.1))
    if k <= 0.0:
        return {"ye_rms_m": float("nan"), "tau_rms": float("nan"), "cost": 1e4, "diverged": True,
                "diverged_reason": f"k = {k} <= 0"}
    rng = np.random.default_rng([int(seed), sum(map(ord, law)), sum(map(ord, regime))])
    noise = rng.normal(size=2000)
    y, ys, h = 0.0, np.empty(2000), 0.05
    for i in range(2000):
        y += h * (-k * y) + math.sqrt(h) * noise[i]
        ys[i] = y
    t_end = time.perf_counter() + float(delay_s)
    while time.perf_counter() < t_end:  # CPU-bound on purpose
        pass
    ye = float(np.sqrt(np.mean(ys**2)))
    tau = float(k * ye)
    return {"ye_rms_m": ye, "tau_rms": tau, "cost": ye + w * tau, "diverged": False}
