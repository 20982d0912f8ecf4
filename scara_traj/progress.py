"""Progress of long work on stderr: a live bar on a terminal, a few plain lines otherwise.

Library code never prints: a long computation takes an optional callback (for example
:func:`scara_traj.bench_games.game_distribution`'s ``progress``, called with the number of
games just finished), and the CLI or a benchmark script hands it the ``update`` of a
:class:`Progress` made here. On a terminal the bar is `tqdm <https://tqdm.github.io>`_'s;
when stderr is a file or a pipe (a log, CI), at most :data:`PLAIN_LINES` lines per task, each
ending in a newline and none joined by carriage returns::

    all games: 10 % (153101/1531008), 00:03 elapsed, about 00:27 left
    ...
    all games: 100 % (1531008/1531008), 00:30 elapsed

(the elapsed time and the estimate are tqdm's own format, :data:`TIMING` matches them).

A disabled progress (``scara-traj --quiet``, or ``enabled=False``) writes nothing.

What library code has to tell once a command is over (the leg store's rejected entries, a
store that cannot be written) it records in a *report* registered here
(:func:`register_report`): an object that keeps counts in this process and words them as
lines (:meth:`Report.lines`). The CLI clears the reports when a command starts
(:func:`reset_reports`) and writes their lines at its end (:func:`report_lines`), unless
``--quiet``. Work done in worker processes is counted there: the sweeps of
:func:`scara_traj.executor.map_ordered` send each worker's counts back with its results
(:func:`take_reports` there, :func:`merge_reports` here).
"""

from __future__ import annotations

import importlib
import re
import sys
import time
from collections.abc import Iterable, Iterator
from typing import IO, Any, Protocol, TypeVar

T = TypeVar("T")

PLAIN_LINES = 10
"""Most lines a task writes when its stream is not a terminal (one per tenth of the work)."""
TIMING = re.compile(r", [0-9:]+ elapsed(, about [0-9:]+ left)?$")
"""The end of a plain line: the time since the task began, and an estimate of what is left."""


def _is_tty(stream: IO[str]) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


class Progress:
    """Progress of one task of ``total`` steps, written to ``stream`` (default: stderr).

    Use as a context manager, or call :meth:`close` at the end; :meth:`update` is the callback
    to hand to library code.

    Args:
        total: Number of steps of the task (> 0 for a percentage; 0 or None when unknown: the
            plain form then writes one line at the end).
        desc: What the task is, the start of every line (``all games``).
        enabled: False writes nothing.
        stream: Where to write (default: ``sys.stderr`` at creation).
        lines: Most plain lines of the task (when ``stream`` is not a terminal).
    """

    def __init__(
        self,
        total: int | None,
        desc: str,
        enabled: bool = True,
        stream: IO[str] | None = None,
        lines: int = PLAIN_LINES,
    ) -> None:
        self.total = int(total) if total else 0
        self.desc = desc
        self.done = 0
        self.enabled = bool(enabled)
        self._stream = sys.stderr if stream is None else stream
        self._lines = max(1, int(lines))
        self._written = 0  # plain lines written
        self._closed = False
        self._t0 = time.monotonic()
        self._bar = None
        if self.enabled and _is_tty(self._stream):
            from tqdm import tqdm

            self._bar = tqdm(
                total=self.total or None,
                desc=desc,
                file=self._stream,
                leave=False,
                dynamic_ncols=True,
                unit_scale=self.total >= 10_000,
            )

    def start(self, total: int) -> None:
        """Set the number of steps once it is known (after the object was made)."""
        self.total = max(0, int(total))
        if self._bar is not None:
            self._bar.total = self.total or None
            self._bar.refresh()

    def update(self, steps: int = 1) -> None:
        """Count ``steps`` more steps done."""
        if not self.enabled or self._closed:
            return
        self.done += int(steps)
        if self._bar is not None:
            self._bar.update(int(steps))
            return
        if not self.total:
            return
        # One line each time another 1/lines of the work is done, the last at 100 %.
        due = min(self._lines, self._lines * self.done // self.total)
        if due > self._written:
            self._written = due
            self._line()

    def _line(self) -> None:
        from tqdm import tqdm

        elapsed = time.monotonic() - self._t0
        when = f", {tqdm.format_interval(elapsed)} elapsed"
        if self.total:
            pct = 100 * min(self.done, self.total) // self.total
            text = f"{self.desc}: {pct} % ({self.done}/{self.total}){when}"
            if 0 < self.done < self.total:
                left = elapsed * (self.total - self.done) / self.done
                text += f", about {tqdm.format_interval(left)} left"
        else:
            text = f"{self.desc}: done ({self.done}){when}"
        self._stream.write(text + "\n")
        self._stream.flush()

    def close(self) -> None:
        """End the task: remove the bar, or write the last plain line if it is not written."""
        if self._closed:
            return
        self._closed = True
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.close()
        elif (self.total and self._written < self._lines) or (not self.total and self.done):
            self._line()  # (a task that found nothing to do writes nothing)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def progress(
    iterable: Iterable[T],
    total: int | None = None,
    desc: str = "",
    enabled: bool = True,
    stream: IO[str] | None = None,
) -> Iterator[T]:
    """The items of ``iterable``, counting each one as a step of a :class:`Progress`.

    Args:
        iterable: The work items.
        total: Their number (default: ``len(iterable)`` when it has one).
        desc: What the task is.
        enabled: False: the items, and nothing written.
        stream: Where to write (default: stderr).
    """
    if total is None:
        try:
            total = len(iterable)  # type: ignore[arg-type]
        except TypeError:
            total = None
    with Progress(total, desc, enabled, stream) as bar:
        for item in iterable:
            yield item
            bar.update()


class Report(Protocol):
    """What a report registered with :func:`register_report` does."""

    def take(self) -> Any:
        """Everything counted so far, as a picklable value, leaving the report empty (None
        when there is nothing)."""

    def merge(self, taken: Any) -> None:
        """Add what :meth:`take` returned (in this or another process)."""

    def clear(self) -> None:
        """Forget everything counted."""

    def lines(self) -> list[str]:
        """One line per thing to tell (no newline), none when there is nothing."""


_REPORTS: dict[str, Report] = {}
"""The reports of this process by name, ``module:attribute`` (where the report lives)."""


def register_report(name: str, report: Report) -> None:
    """Register ``report`` as ``name``, ``"module:attribute"`` naming where it lives (so that
    a process that has not imported the module yet can still merge its counts)."""
    _REPORTS[name] = report


def _report(name: str) -> Report:
    known = _REPORTS.get(name)
    if known is None:
        module, _, attr = name.partition(":")
        known = getattr(importlib.import_module(module), attr)
        _REPORTS[name] = known
    return known


def take_reports() -> dict[str, Any]:
    """What every report of this process counted (the non-empty ones), leaving them empty:
    what a worker process sends back with its results."""
    taken = {}
    for name, report in list(_REPORTS.items()):
        value = report.take()
        if value is not None:
            taken[name] = value
    return taken


def merge_reports(taken: dict[str, Any]) -> None:
    """Add the counts of :func:`take_reports` (from a worker process, or from this one) to
    this process's reports."""
    for name, value in taken.items():
        _report(name).merge(value)


def reset_reports() -> None:
    """Forget what every report counted (a command starts)."""
    for report in list(_REPORTS.values()):
        report.clear()


def report_lines() -> list[str]:
    """The lines of every report, in registration order (a command ends)."""
    return [line for report in list(_REPORTS.values()) for line in report.lines()]


__all__ = [
    "PLAIN_LINES",
    "Progress",
    "Report",
    "merge_reports",
    "progress",
    "register_report",
    "report_lines",
    "reset_reports",
    "take_reports",
]
