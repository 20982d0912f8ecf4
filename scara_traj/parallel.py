"""Run a function over many items in worker processes, results in input order.

A thin layer over the standard library's :class:`concurrent.futures.ProcessPoolExecutor` for
the long benchmark sweeps (every board, every move, every speed factor): the items are sent in
chunks, the results come back in input order, and the result equals ``[fn(x) for x in items]``
— with ``workers=1`` (or a single item) it *is* that list comprehension, in this process.

``fn``, the items and the results must be picklable: ``fn`` a module-level function, items
plain values (names, numbers, strings), not objects holding ``MappingProxyType`` such as a
:class:`~scara_traj.cell.Workcell`. Per-process state that is costly to build (a workcell, a
move-time matrix) goes through ``initializer``, which runs once in every worker — and once
here on the serial path, so that both paths see the same state. The workers ignore Ctrl-C
(the parent stops the pool, killing them, :func:`scara_traj.executor.stop_pool`), and what
their reports count (:func:`scara_traj.progress.take_reports`) comes back with the results.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing.context import BaseContext
from typing import Any, TypeVar

from scara_traj.executor import _quiet_worker, stop_pool
from scara_traj.progress import merge_reports, take_reports

T = TypeVar("T")
R = TypeVar("R")


def default_workers() -> int:
    """Number of worker processes by default: ``os.cpu_count()`` (1 if unknown)."""
    return os.cpu_count() or 1


def chunk_size(n_items: int, workers: int, per_worker: int = 4) -> int:
    """Items per chunk: about ``per_worker`` chunks per worker, at least 1."""
    if n_items <= 0 or workers <= 0:
        return 1
    return max(1, math.ceil(n_items / (workers * per_worker)))


def parallel_map(
    fn: Callable[[T], R],
    items: Iterable[T],
    workers: int | None = None,
    chunksize: int | None = None,
    initializer: Callable[..., Any] | None = None,
    initargs: tuple = (),
    mp_context: BaseContext | None = None,
    executor: Any | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[R]:
    """``[fn(x) for x in items]``, computed by a pool of worker processes.

    Args:
        fn: A picklable (module-level) function of one item.
        items: The items; consumed once.
        workers: Worker processes (default :func:`default_workers`); 1 runs serially in this
            process. Never more workers than items.
        chunksize: Items sent to a worker at a time (default :func:`chunk_size`).
        initializer: Called as ``initializer(*initargs)`` once per worker before any item
            (and once in this process on the serial path).
        initargs: Its arguments (picklable).
        mp_context: A :mod:`multiprocessing` context (default: the platform's).
        executor: Run the chunks on this :class:`~concurrent.futures.Executor` or Dask
            ``distributed.Client`` instead of a new pool (:func:`scara_traj.executor.map_ordered`;
            ``workers`` and ``mp_context`` are then unused).
        progress: Called with 1 as each result arrives, in input order (with ``executor``,
            with their number at the end), e.g. a :class:`~scara_traj.progress.Progress`'s
            ``update``.

    Returns:
        The results in input order.

    Raises:
        ValueError: for ``workers`` or ``chunksize`` < 1.
        Exception: whatever ``fn`` raised for the first failing item (in input order); the
            remaining work is cancelled and the items under way stopped with their worker
            processes, as on Ctrl-C (:func:`scara_traj.executor.stop_pool`).
    """
    if executor is not None:
        from scara_traj.executor import map_ordered

        results = map_ordered(
            fn,
            items,
            executor,
            chunksize=chunksize,
            initializer=initializer,
            initargs=initargs,
        )
        if progress is not None:
            progress(len(results))
        return results
    items = list(items)
    n = default_workers() if workers is None else int(workers)
    if n < 1:
        raise ValueError(f"workers must be >= 1 (got {workers})")
    if chunksize is not None and chunksize < 1:
        raise ValueError(f"chunksize must be >= 1 (got {chunksize})")
    n = min(n, max(len(items), 1))
    if n == 1:
        if initializer is not None:
            initializer(*initargs)
        if progress is None:
            return [fn(x) for x in items]
        out = []
        for x in items:
            out.append(fn(x))
            progress(1)
        return out
    size = chunksize or chunk_size(len(items), n)
    pool = ProcessPoolExecutor(
        max_workers=n,
        mp_context=mp_context,
        initializer=_init_worker,
        initargs=(initializer, initargs),
    )
    try:
        out = []
        for r, reports in pool.map(functools.partial(_reported, fn), items, chunksize=size):
            out.append(r)
            merge_reports(reports)
            if progress is not None:
                progress(1)
    except BaseException:
        # A failing item, Ctrl-C or SIGTERM: stop now, the items under way killed with their
        # workers, rather than wait for them (docs/user-guide.md, conventions).
        stop_pool(pool)
        raise
    pool.shutdown(wait=True)
    return out


def _reported(fn: Callable[[T], R], item: T) -> tuple[R, dict[str, Any]]:
    """``fn(item)``, and what this worker's reports counted meanwhile
    (:func:`scara_traj.progress.take_reports`), merged by the caller."""
    result = fn(item)
    return result, take_reports()


def _init_worker(initializer: Callable[..., Any] | None, initargs: tuple) -> None:
    """A worker's start: Ctrl-C left to the parent (which stops the pool), then the caller's
    ``initializer(*initargs)``."""
    _quiet_worker()
    if initializer is not None:
        initializer(*initargs)


__all__ = ["chunk_size", "default_workers", "parallel_map"]
