"""The one place that runs many picklable calls: serially, on a process pool or on Dask.

``map_unordered(fn, items, executor=...)`` yields ``(index, fn(item))`` as
each call finishes; ``map_ordered`` returns the results in the items' order.
``systems.run.run_many`` runs its specs through it, the campaign table
(``amsv_blocks.app.campaign.run_campaign``) its tasks, the step check its
scored runs. ``fn`` and the items must pickle for ``"processes"`` and
``"dask"`` (module-level functions and plain data: every block here is).
Every worker first runs ``amsv_blocks.guidance.load_plugins`` with the
caller's ``LAW_MODULES_ENV``, so a user's guidance law loaded by
``load_law_module`` (or an installed plug-in) is known there.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator, Sequence

from amsv_blocks.guidance import LAW_MODULES_ENV, load_plugins

__all__ = ["EXECUTORS", "map_unordered", "map_ordered", "default_workers"]

#: The executors: in this process, a ``concurrent.futures`` process pool, a Dask cluster.
EXECUTORS = ("serial", "processes", "dask")


def default_workers(n_items: int | None = None) -> int:
    """Worker processes when none are asked for: 2, at most the cores and the items.

    Parameters
    ----------
    n_items : int, optional
        Number of calls (no more workers than calls).

    Returns
    -------
    int
    """
    n = min(2, os.cpu_count() or 1)
    return max(1, min(n, n_items)) if n_items is not None else n


def _check(executor, workers):
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {EXECUTORS}, got {executor!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers must be a positive integer, got {workers!r}")


def map_unordered(fn: Callable, items: Iterable, *, executor: str = "serial", workers: int | None = None,
                  scheduler: str | None = None, threads_per_worker: int = 1) -> Iterator[tuple[int, object]]:
    """Call ``fn`` on every item; yield ``(index, result)`` as the calls finish.

    Parameters
    ----------
    fn : callable
        One argument; module-level (pickled) for the pool and Dask.
    items : iterable
        The arguments.
    executor : {"serial", "processes", "dask"}
        ``"serial"``: in this process, in order. ``"processes"``: a
        ``concurrent.futures.ProcessPoolExecutor`` of ``workers``.
        ``"dask"``: the cluster at ``scheduler``, or a local cluster of
        ``workers`` processes with ``threads_per_worker`` threads each.
    workers : int, optional
        Processes (default ``default_workers``).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``).
    threads_per_worker : int
        Threads of each local Dask worker.

    Yields
    ------
    tuple
        ``(index, result)``; an exception of ``fn`` propagates.

    Raises
    ------
    ValueError
        An unknown executor or a bad worker count.
    """
    _check(executor, workers)
    items = list(items)
    if not items:
        return
    if executor == "serial":
        for i, item in enumerate(items):
            yield i, fn(item)
        return
    if executor == "processes":
        import concurrent.futures as cf

        # every worker registers the user's guidance laws before it unpickles a task that names one
        with cf.ProcessPoolExecutor(max_workers=workers or default_workers(len(items)), initializer=load_plugins,
                                    initargs=(os.environ.get(LAW_MODULES_ENV, ""),)) as pool:
            futures = {pool.submit(fn, item): i for i, item in enumerate(items)}
            try:
                for fut in cf.as_completed(futures):
                    yield futures[fut], fut.result()
            finally:
                for fut in futures:
                    fut.cancel()
        return
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=workers or default_workers(len(items)), threads_per_worker=int(threads_per_worker),
                               processes=True, dashboard_address=":0", silence_logs=40)  # fmt: skip
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        client.run(load_plugins, os.environ.get(LAW_MODULES_ENV, ""))  # the user's guidance laws, on every worker
        futures = [client.submit(fn, item, pure=False) for item in items]
        index = {fut.key: i for i, fut in enumerate(futures)}
        for fut in as_completed(futures):
            yield index[fut.key], fut.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def map_ordered(fn: Callable, items: Sequence, **how) -> list:
    """``fn`` on every item, results in the items' order (``map_unordered``'s keywords).

    Parameters
    ----------
    fn : callable
        One argument.
    items : sequence
        The arguments.
    **how
        ``executor``, ``workers``, ``scheduler``, ``threads_per_worker``.

    Returns
    -------
    list
    """
    items = list(items)
    out: list = [None] * len(items)
    for i, res in map_unordered(fn, items, **how):
        out[i] = res
    return out
