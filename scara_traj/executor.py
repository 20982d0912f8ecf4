"""One map for every sweep, on any :class:`concurrent.futures.Executor` (docs/layout.md).

:func:`map_ordered` is ``[fn(x) for x in items]`` computed in pieces (chunks of items) on an
executor: the local process pool by default, this process (:class:`SerialExecutor`), any
``concurrent.futures`` executor, or a Dask ``distributed.Client`` (or its
``get_executor()``), so that a sweep runs unchanged on many machines. The results come back
in input order and are the numbers the serial list comprehension gives: every piece is a pure
function of its items (and of the per-process state ``initializer`` builds), whichever
process computes it.

An interrupted sweep (Ctrl-C, SIGTERM, or any exception unwinding through it) stops at once
rather than waiting for the pieces under way: the pending pieces are cancelled and the pool's
worker processes killed (:func:`stop_pool`; on Dask the futures are cancelled), so that the
command ends within about a second (docs/user-guide.md, conventions).

Per-process state that is costly to build (a workcell, a move-time matrix) goes through
``initializer(*initargs)``: run once in every worker process of the pool :func:`map_ordered`
makes itself (:class:`LocalPool`), once per process before its first piece on any other
executor, and once in this process on the serial path, so that every path sees the same
state. ``progress(items_done, items_total)`` (:data:`Progress`; :func:`progress_steps` adapts
a :class:`~scara_traj.progress.Progress`'s ``update``) is told as pieces complete.

Each piece also brings back what the reports of its process counted while it ran (a leg
store's rejected entries, its failed writes: :func:`scara_traj.progress.take_reports`), merged
into this process's, so that the command tells them whichever process met them.

Lost pieces are recomputed, not lost: on Dask the scheduler reruns the tasks of a worker that
died (``retries=`` on submission, for tasks that raise); on the local pool a
:class:`~concurrent.futures.process.BrokenProcessPool` (a worker killed by the OOM killer,
``os._exit`` in a native library …) makes the missing pieces run again in a fresh pool, at
most ``retries`` times.

:func:`executor_from_args` turns the command-line choice (``--scheduler ADDRESS``,
``--workers N``) into an executor, as a context manager that shuts it down afterwards.
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import pickle
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import (
    CancelledError,
    Executor,
    Future,
    ProcessPoolExecutor,
    as_completed,
)
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from typing import Any, TypeVar

from scara_traj.errors import SchedulerError, SweepError
from scara_traj.progress import merge_reports, take_reports

T = TypeVar("T")
R = TypeVar("R")

STOP_TIMEOUT_S = 1.0
"""How long :func:`stop_pool` waits for a terminated worker process to end before it kills it
[s]."""

CONNECT_TIMEOUT_S = 5.0
"""How long :func:`executor_from_args` waits for a Dask scheduler to answer [s]."""

DEFAULT_RETRIES = 2
"""How many times a lost piece is recomputed before the sweep gives up."""

Progress = Callable[[int, int], None]
"""``progress(items_done, items_total)``, called as pieces complete."""


def default_workers() -> int:
    """Worker processes by default: ``os.cpu_count()`` (1 if unknown)."""
    return os.cpu_count() or 1


class SerialExecutor(Executor):
    """An executor that runs every task at once, in this process (``--workers 1``).

    A task's exception is delivered through its future; a ``KeyboardInterrupt`` (or another
    exception that is not an :class:`Exception`) propagates from :meth:`submit` at once."""

    def submit(self, fn: Callable[..., R], /, *args: Any, **kwargs: Any) -> Future:  # type: ignore[override]
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as err:  # noqa: BLE001 (delivered through the future)
            future.set_exception(err)
        # KeyboardInterrupt (Ctrl-C, SIGTERM in the CLI) stops the sweep here and now: kept
        # in a future, the pieces after it would all run first.
        return future


_UNSTOPPABLE = 0
"""Depth of :func:`finish_before_stop` sections this worker process is in."""
_STOP_PENDING = False
"""Whether a SIGTERM arrived inside such a section (the process ends at its end)."""


def _on_worker_sigterm(signum: int, frame: object) -> None:
    global _STOP_PENDING
    if _UNSTOPPABLE:
        _STOP_PENDING = True
        return
    os._exit(128 + signum)


def _quiet_worker() -> None:
    """Worker processes leave Ctrl-C and SIGTERM to the parent: SIGINT ignored (the parent
    stops the sweep), SIGTERM ends the process at once, quietly — but only once a
    :func:`finish_before_stop` section is over."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _on_worker_sigterm)


@contextmanager
def finish_before_stop() -> Iterator[None]:
    """A short section (a file's write and rename) that a worker process being stopped
    (:func:`stop_pool`) completes first: a SIGTERM inside it ends the process at its end, so
    that no half-written file is left behind. Outside the pools' worker processes (in the
    CLI's, where a signal unwinds as an exception) it changes nothing."""
    global _UNSTOPPABLE
    _UNSTOPPABLE += 1
    try:
        yield
    finally:
        _UNSTOPPABLE -= 1
        if not _UNSTOPPABLE and _STOP_PENDING:
            os._exit(143)  # 128 + SIGTERM


def stop_pool(pool: ProcessPoolExecutor, timeout_s: float = STOP_TIMEOUT_S) -> None:
    """Stop ``pool`` now: cancel its pending work and end its worker processes, the running
    work with them (SIGTERM, then SIGKILL for a process still alive after ``timeout_s`` [s];
    a worker of :class:`LocalPool` ends on SIGTERM at once, outside :func:`finish_before_stop`).

    :meth:`~concurrent.futures.Executor.shutdown` waits for the running work to finish, which
    for a long sweep is a minute of an interrupted command; this does not wait for it. The
    pool cannot be used afterwards; its futures not done are cancelled or failed
    (:class:`~concurrent.futures.process.BrokenProcessPool`).
    """
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        if p.is_alive():
            p.terminate()
    deadline = time.monotonic() + timeout_s
    for p in processes:
        p.join(max(0.0, deadline - time.monotonic()))
        if p.is_alive():
            p.kill()
            p.join(timeout_s)


class LocalPool(Executor):
    """A process pool that can replace itself after a worker died (:meth:`renew`).

    Leaving its ``with`` block through an exception (Ctrl-C included) stops it at once
    (:meth:`terminate`) instead of waiting for the running pieces.

    Args:
        workers: Worker processes (default :func:`default_workers`).
        initializer: Called as ``initializer(*initargs)`` once in every worker process (of
            this pool and of its renewals) before any task.
        initargs: Its arguments (picklable).
    """

    def __init__(
        self,
        workers: int | None = None,
        initializer: Callable[..., Any] | None = None,
        initargs: tuple = (),
    ) -> None:
        self.workers = default_workers() if workers is None else int(workers)
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1 (got {workers})")
        self._initializer = initializer
        self._initargs = initargs
        self._pool = self._new_pool()

    def _new_pool(self) -> ProcessPoolExecutor:
        if self._initializer is None:
            return ProcessPoolExecutor(max_workers=self.workers, initializer=_quiet_worker)
        return ProcessPoolExecutor(
            max_workers=self.workers,
            initializer=_init_worker,
            initargs=(self._initializer, self._initargs),
        )

    def submit(self, fn: Callable[..., R], /, *args: Any, **kwargs: Any) -> Future:  # type: ignore[override]
        return self._pool.submit(fn, *args, **kwargs)

    def renew(self) -> None:
        """Replace a broken pool by a fresh one (same size)."""
        self._pool.shutdown(wait=False, cancel_futures=True)
        self._pool = self._new_pool()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._pool.shutdown(wait=wait, cancel_futures=cancel_futures)

    def terminate(self) -> None:
        """Stop now: cancel the pending pieces and end the worker processes
        (:func:`stop_pool`)."""
        stop_pool(self._pool)

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:  # type: ignore[override]
        if exc_type is None:
            self.shutdown(wait=True)
        else:
            self.terminate()


def _init_worker(initializer: Callable[..., Any], initargs: tuple) -> None:
    """A :class:`LocalPool` worker's start: Ctrl-C and SIGTERM left to the parent
    (:func:`_quiet_worker`), then the caller's ``initializer(*initargs)``."""
    _quiet_worker()
    initializer(*initargs)


def is_dask_client(executor: object) -> bool:
    """Whether ``executor`` is a ``distributed.Client`` (not its ``get_executor()``)."""
    cls = type(executor)
    return cls.__module__.split(".")[0] == "distributed" and cls.__name__ == "Client"


def executor_name(executor: object | None) -> str:
    """A short description for reports: ``local pool (2 workers)``, ``dask tcp://…`` …"""
    if executor is None:
        return f"local pool ({default_workers()} workers)"
    if isinstance(executor, SerialExecutor):
        return "serial"
    if isinstance(executor, LocalPool):
        return f"local pool ({executor.workers} workers)"
    if is_dask_client(executor):
        return f"dask {executor.scheduler.address}"  # type: ignore[attr-defined]
    return type(executor).__name__


def executor_workers(executor: object | None) -> int:
    """How many pieces the executor runs at once (Dask: its workers' threads), at least 1."""
    if executor is None:
        return default_workers()
    if isinstance(executor, SerialExecutor):
        return 1
    if isinstance(executor, LocalPool):
        return executor.workers
    if is_dask_client(executor):
        try:
            return max(1, sum(executor.nthreads().values()))  # type: ignore[attr-defined]
        except Exception:  # noqa: BLE001 (a count for chunking only)
            return 1
    return max(1, int(getattr(executor, "_max_workers", 1) or 1))


_READY: set[tuple[str, str, str]] = set()
"""Initialisers already run in this process: (module, name, digest of the arguments)."""


def _init_key(initializer: Callable[..., Any], initargs: tuple) -> tuple[str, str, str]:
    digest = hashlib.sha256(pickle.dumps(initargs)).hexdigest()
    name = getattr(initializer, "__qualname__", repr(initializer))
    return getattr(initializer, "__module__", ""), name, digest


def run_piece(
    fn: Callable[[T], R],
    initializer: Callable[..., Any] | None,
    initargs: tuple,
    piece: list[T],
) -> list[R]:
    """``[fn(x) for x in piece]``, after ``initializer(*initargs)`` if this process has not
    run it with those arguments yet (what one task of :func:`map_ordered` runs)."""
    if initializer is not None:
        key = _init_key(initializer, initargs)
        if key not in _READY:
            initializer(*initargs)
            _READY.add(key)
    return [fn(x) for x in piece]


def _reported_piece(
    fn: Callable[[T], R],
    initializer: Callable[..., Any] | None,
    initargs: tuple,
    piece: list[T],
) -> tuple[list[R], dict[str, Any]]:
    """:func:`run_piece`, and what this process's reports counted meanwhile
    (:func:`scara_traj.progress.take_reports`), for the caller to merge: a leg store's
    rejected entries or failed writes in a worker process are told by the command too."""
    results = run_piece(fn, initializer, initargs, piece)
    return results, take_reports()


def piece_size(n_items: int, workers: int, per_worker: int = 4) -> int:
    """Items per piece: about ``per_worker`` pieces per worker, at least 1."""
    if n_items <= 0 or workers <= 0:
        return 1
    return max(1, math.ceil(n_items / (workers * per_worker)))


def progress_steps(update: Callable[[int], Any]) -> Progress:
    """A :data:`Progress` callback that tells ``update`` the number of items done since its
    last call (``update(steps)``, e.g. a :class:`~scara_traj.progress.Progress`'s)."""
    seen = [0]

    def progress(done: int, _total: int) -> None:
        update(done - seen[0])
        seen[0] = done

    return progress


def map_ordered(
    fn: Callable[[T], R],
    items: Iterable[T],
    executor: Executor | Any | None = None,
    *,
    workers: int | None = None,
    chunksize: int | None = None,
    initializer: Callable[..., Any] | None = None,
    initargs: tuple = (),
    retries: int = DEFAULT_RETRIES,
    progress: Progress | None = None,
) -> list[R]:
    """``[fn(x) for x in items]``, computed in pieces on ``executor``, in input order.

    Args:
        fn: A picklable (module-level) function of one item.
        items: The items (consumed once); they and the results must be picklable.
        executor: Where the pieces run: ``None`` (a local process pool of ``workers``,
            created and shut down here; serial in this process for ``workers=1`` or a
            single item), any :class:`~concurrent.futures.Executor`, or a Dask
            ``distributed.Client``.
        workers: Pool size when ``executor`` is ``None`` (default :func:`default_workers`);
            never more workers than items.
        chunksize: Items per piece (default :func:`piece_size` of the executor's width).
        initializer: Called as ``initializer(*initargs)`` once per process before its first
            piece (once per worker of the pool made here, at its start; once in this process
            on the serial path): costly per-process state.
        initargs: Its arguments (picklable).
        retries: How many times pieces lost with a dead worker are recomputed.
        progress: ``progress(items_done, items_total)`` as pieces complete (:data:`Progress`;
            :func:`progress_steps` for an ``update(steps)``).

    Returns:
        The results in input order.

    Raises:
        ValueError: for ``workers`` or ``chunksize`` < 1, or ``retries`` < 0.
        SweepError: when pieces are still lost after ``retries`` recomputations.
        Exception: whatever ``fn`` raised for the first failing piece (in input order); the
            pending pieces are cancelled and, on the pool made here, the pieces under way
            stopped with their worker processes (:func:`stop_pool`), as on Ctrl-C.
    """
    items = list(items)
    if chunksize is not None and chunksize < 1:
        raise ValueError(f"chunksize must be >= 1 (got {chunksize})")
    if retries < 0:
        raise ValueError(f"retries must be >= 0 (got {retries})")
    if executor is None:
        n = default_workers() if workers is None else int(workers)
        if n < 1:
            raise ValueError(f"workers must be >= 1 (got {workers})")
        n = min(n, max(len(items), 1))
        if n == 1:
            if initializer is not None:
                initializer(*initargs)
            out = []
            for k, x in enumerate(items, start=1):
                out.append(fn(x))
                if progress is not None:
                    progress(k, len(items))
            return out
        # The pool's workers run the initializer once, at their start (not sent with every
        # piece); leaving the block through an exception stops them at once.
        with LocalPool(n, initializer, initargs) as pool:
            return map_ordered(
                fn, items, pool, chunksize=chunksize, retries=retries, progress=progress
            )
    size = chunksize or piece_size(len(items), executor_workers(executor))
    pieces = [items[i : i + size] for i in range(0, len(items), size)]
    task = functools.partial(_reported_piece, fn, initializer, initargs)
    if is_dask_client(executor):
        results = _dask_map(executor, task, pieces, retries, progress, len(items))
    else:
        results = _executor_map(executor, task, pieces, retries, progress, len(items))
    for _, reports in results:
        merge_reports(reports)
    return [r for piece, _ in results for r in piece]


def _dask_map(client: Any, task, pieces, retries, progress, total) -> list[list]:
    from distributed import as_completed as dask_completed

    futures = client.map(task, pieces, retries=retries, pure=False)
    try:
        # Wait here, not in gather: a Ctrl-C inside gather leaves its tasks on the client's
        # event loop to fail once the futures are cancelled, each printing a traceback.
        index = {f.key: i for i, f in enumerate(futures)}
        done = 0
        for f in dask_completed(futures, loop=client.loop):
            if f.status == "error":
                break  # gather raises it (the first failing piece in input order)
            done += len(pieces[index[f.key]])
            if progress is not None:
                progress(done, total)
        return client.gather(futures)
    finally:
        # Done, failed or interrupted: the cluster drops the tasks still pending or running.
        client.cancel(futures)


def _executor_map(executor: Any, task, pieces, retries, progress, total) -> list[list]:
    fresh: list[LocalPool] = []  # pools made here for lost pieces, stopped here
    try:
        results = _resubmitting_map(executor, task, pieces, retries, progress, total, fresh)
    except BaseException:
        for pool in fresh:
            pool.terminate()
        raise
    for pool in fresh:
        pool.shutdown()
    return results


def _resubmitting_map(
    executor: Any, task, pieces, retries, progress, total, fresh: list[LocalPool]
) -> list[list]:
    results: list[list | None] = [None] * len(pieces)
    todo = list(range(len(pieces)))
    done = 0
    for attempt in range(retries + 1):
        futures = {executor.submit(task, pieces[i]): i for i in todo}
        lost: list[int] = []
        failed: dict[int, BaseException] = {}
        seen: set[int] = set()
        try:
            for f in as_completed(futures):
                i = futures[f]
                seen.add(i)
                try:
                    results[i] = f.result()
                except BrokenProcessPool:
                    lost.append(i)
                except CancelledError:
                    pass
                except Exception as err:  # noqa: BLE001 (re-raised below, in input order)
                    failed[i] = err
                    for other in futures:
                        other.cancel()
                else:
                    done += len(pieces[i])
                    if progress is not None:
                        progress(done, total)
                if failed and all(j in seen for j in todo if j < min(failed)):
                    # The first failing piece in input order is known: raise it now, not
                    # once the later pieces under way end (the pool's owner stops them).
                    break
        except BaseException:
            # Interrupted (Ctrl-C, SIGTERM) or a failing progress callback: nothing pending
            # runs any more; the owner of the pool ends the running pieces (LocalPool).
            for f in futures:
                f.cancel()
            raise
        if failed:
            raise failed[min(failed)]
        if not lost:
            return results  # type: ignore[return-value]
        todo = sorted(lost)
        if attempt < retries:
            if isinstance(executor, LocalPool):
                executor.renew()
            else:  # a fresh local pool, stopped by _executor_map
                executor = LocalPool(executor_workers(executor))
                fresh.append(executor)
    raise SweepError(
        f"{len(todo)} of {len(pieces)} sweep pieces lost: their worker process died "
        f"{retries + 1} times"
    )


@contextmanager
def executor_from_args(
    scheduler: str | None = None,
    workers: int | None = None,
    timeout_s: float = CONNECT_TIMEOUT_S,
) -> Iterator[Executor | Any]:
    """The executor of a command line: a Dask client, this process, or a local pool.

    Args:
        scheduler: A Dask scheduler address (``tcp://host:8786`` or ``host:8786``); needs the
            ``distributed`` extra (``pip install scara-traj[distributed]``).
        workers: Local worker processes when no scheduler is given (1: this process; default
            :func:`default_workers`).
        timeout_s: How long to wait for the scheduler [s].

    Yields:
        A ``distributed.Client``, a :class:`SerialExecutor` or a :class:`LocalPool`, shut down
        when the block ends; a block left through an exception (Ctrl-C) stops the local pool
        at once, its running pieces killed (:meth:`LocalPool.terminate`).

    Raises:
        SchedulerError: when ``distributed`` is missing or the scheduler does not answer.
        ValueError: for ``workers`` < 1.
    """
    if scheduler is None:
        n = default_workers() if workers is None else int(workers)
        if n < 1:
            raise ValueError(f"workers must be >= 1 (got {workers})")
        pool: Executor = SerialExecutor() if n == 1 else LocalPool(n)
        with pool:
            yield pool
        return
    try:
        from distributed import Client
    except ImportError:
        raise SchedulerError(
            scheduler, "needs dask's distributed: pip install 'scara-traj[distributed]'"
        ) from None
    try:
        client = Client(scheduler, timeout=f"{timeout_s}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as err:
        raise SchedulerError(
            scheduler, f"no Dask scheduler answered within {timeout_s:g} s ({type(err).__name__})"
        ) from None
    try:
        yield client
    finally:
        client.close()


__all__ = [
    "CONNECT_TIMEOUT_S",
    "DEFAULT_RETRIES",
    "LocalPool",
    "Progress",
    "STOP_TIMEOUT_S",
    "SerialExecutor",
    "default_workers",
    "executor_from_args",
    "executor_name",
    "executor_workers",
    "finish_before_stop",
    "is_dask_client",
    "map_ordered",
    "piece_size",
    "progress_steps",
    "run_piece",
    "stop_pool",
]
