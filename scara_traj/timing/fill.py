"""Timing the missing legs of one or several :class:`~scara_traj.timing.legs.LegCache` s at
once, in worker processes (:func:`fill_caches`, :func:`fill_cache`), each worker storing what
it times as it goes."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from scara_traj.planner import Leg
from scara_traj.timing.legs import LegCache
from scara_traj.trajectory import Trajectory


def fill_caches(
    jobs: Iterable[tuple[LegCache, Iterable[Leg]]],
    workers: int | None = None,
    executor: Any | None = None,
    progress: Any | None = None,
) -> int:
    """Time the legs of several caches at once in one pool of worker processes.

    For each (cache, legs): the legs in memory are skipped, those in its store are loaded
    (:meth:`LegCache.missing`), and the rest are timed by worker processes
    (:func:`scara_traj.executor.map_ordered`, one leg at a time, ``workers`` default: the CPU
    count), each worker storing what it times as it goes (an interrupted prefill keeps what
    was done), then added to the cache. A leg a worker cannot time (infeasible) is left
    for :meth:`LegCache.leg` to time, and report, in this process. The caches must share one
    workcell (robot and cell). ``executor`` (any :class:`~concurrent.futures.Executor` or a
    Dask ``distributed.Client``) runs the legs there instead of a new pool, with the same
    results. ``progress`` (a
    :class:`~scara_traj.progress.Progress`, or anything with ``start(total)`` and
    ``update(steps)``) is told how many legs are to be timed and counts each one done.

    Returns:
        The number of legs timed by the workers.

    Raises:
        ValueError: for caches of different robots or cells.
    """
    from scara_traj.executor import map_ordered, progress_steps
    from scara_traj.timing import worker

    jobs = list(jobs)
    if not jobs:
        return 0
    work = jobs[0][0].work
    if any(c.work.robot != work.robot or c.work.cell != work.cell for c, _ in jobs):
        raise ValueError("prefill: the caches belong to different robots or cells")
    todo = [(i, leg) for i, (cache, legs) in enumerate(jobs) for leg in cache.missing(legs)]
    if not todo:
        return 0
    specs = [(c.method, c.limits, c.leg_store.root if c.leg_store else None) for c, _ in jobs]
    if progress is not None:
        progress.start(len(todo))
    results = map_ordered(
        worker.time_item,
        todo,
        executor,
        workers=workers,
        chunksize=1,
        initializer=worker.init,
        initargs=(work.robot, work.cell, specs),
        progress=None if progress is None else progress_steps(progress.update),
    )
    done = 0
    for (i, leg), payload in zip(todo, results, strict=True):
        if payload is not None:
            jobs[i][0].add(leg, Trajectory.from_dict(payload), save=False)
            done += 1
    return done


def fill_cache(
    cache: LegCache,
    legs: Iterable[Leg],
    workers: int | None = None,
    executor: Any | None = None,
    progress: Any | None = None,
) -> int:
    """Time every leg of ``legs`` that ``cache`` does not know yet, in ``workers`` processes
    (or on ``executor``): :func:`fill_caches` for one cache. Returns the number of legs timed.
    """
    return fill_caches([(cache, legs)], workers, executor, progress)
