"""What the leg store did during a command, for the CLI to tell once at its end: hits and
misses (:class:`StoreStats`), entries rejected by reason, writes that failed
(:class:`StoreReport`, one per process: :data:`REPORT`)."""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class StoreStats:
    """What a :class:`LegStore` did since it was made.

    Attributes:
        hits: Entries loaded and trusted (from the store's folder or the shipped legs).
        shipped: Of the hits, those from the legs shipped with the package.
        misses: Lookups that found no entry.
        rejected: Entries found but not trusted (truncated, tampered, foreign).
        writes: Entries written.
        write_errors: Entries that could not be written (the leg was still timed).
    """

    hits: int = 0
    shipped: int = 0
    misses: int = 0
    rejected: int = 0
    writes: int = 0
    write_errors: int = 0


UNREADABLE = "unreadable"
"""A reason of rejection: the entry's file cannot be read."""
CORRUPT = "corrupt"
"""A reason of rejection: truncated, not JSON, a wrong checksum, wrong shapes or numbers."""
FOREIGN = "foreign"
"""A reason of rejection: another key, package version, format, method or leg."""
REASONS: tuple[str, ...] = (CORRUPT, FOREIGN, UNREADABLE)
"""Every reason an entry is rejected for, in the order the report words them."""


def _error_name(err: OSError) -> str:
    """``PermissionError``, or for a plain OSError its message (``No space left on device``)."""
    if type(err) is not OSError:
        return type(err).__name__
    return f"OSError: {err.strerror}" if err.strerror else "OSError"


@dataclass
class _RootCounts:
    rejected: dict[str, set[str]] = field(default_factory=dict)  # reason -> keys
    writes: int = 0
    write_errors: int = 0
    error: str = ""  # the first write error's name

    def empty(self) -> bool:
        return not self.rejected and not self.writes and not self.write_errors


class StoreReport:
    """What the leg stores of this process did worth telling, per store folder: the entries
    rejected (each counted once, by reason, however many processes read it) and the writes
    done and failed (with the first error's name). Thread-safe; registered with
    :func:`scara_traj.progress.register_report` (the CLI writes :meth:`lines` at the end of a
    command). The one instance is :data:`REPORT`."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._roots: dict[str, _RootCounts] = {}

    def _counts(self, root: Path) -> _RootCounts:
        return self._roots.setdefault(str(root), _RootCounts())

    def rejected(self, root: Path, key: str, reason: str) -> None:
        """The entry of ``key`` in ``root`` was not trusted, for ``reason``."""
        with self._lock:
            self._counts(root).rejected.setdefault(reason, set()).add(key)

    def written(self, root: Path) -> None:
        """An entry was written to ``root``."""
        with self._lock:
            self._counts(root).writes += 1

    def write_failed(self, root: Path, err: OSError) -> None:
        """An entry could not be written to ``root``."""
        with self._lock:
            counts = self._counts(root)
            counts.write_errors += 1
            counts.error = counts.error or _error_name(err)

    def entries_rejected(self) -> int:
        """Entries rejected, over every folder."""
        with self._lock:
            return sum(len(set().union(*c.rejected.values())) for c in self._roots.values())

    def take(self) -> dict | None:
        """Everything counted, leaving the report empty (None when there is nothing)."""
        with self._lock:
            roots = {root: c for root, c in self._roots.items() if not c.empty()}
            self._roots = {}
        return roots or None

    def merge(self, taken: dict | None) -> None:
        """Add what :meth:`take` returned, here or in another process."""
        with self._lock:
            for root, other in (taken or {}).items():
                mine = self._roots.setdefault(root, _RootCounts())
                for reason, keys in other.rejected.items():
                    mine.rejected.setdefault(reason, set()).update(keys)
                mine.writes += other.writes
                mine.write_errors += other.write_errors
                mine.error = mine.error or other.error

    def clear(self) -> None:
        """Forget everything counted."""
        with self._lock:
            self._roots = {}

    def lines(self) -> list[str]:
        """The report's lines (no newline), in folder order: entries rejected and recomputed,
        a folder that cannot be written."""
        with self._lock:
            roots = {root: c for root, c in self._roots.items() if not c.empty()}
            out = []
            for root, c in roots.items():
                where = f"leg store {root}" if len(roots) > 1 else "leg store"
                if c.rejected:
                    keys: set[str] = set().union(*c.rejected.values())
                    reasons = [r for r in REASONS if r in c.rejected]
                    reasons += sorted(set(c.rejected) - set(REASONS))
                    if len(reasons) == 1:
                        why = reasons[0]
                    else:
                        why = ", ".join(f"{len(c.rejected[r])} {r}" for r in reasons)
                    noun = "entry" if len(keys) == 1 else "entries"
                    out.append(f"{where}: {len(keys)} {noun} rejected ({why}) and recomputed")
                if c.write_errors and not c.writes:
                    out.append(
                        f"leg store: {root} cannot be written ({c.error}): legs are not kept, "
                        "every run recomputes them"
                    )
                elif c.write_errors:
                    out.append(
                        f"leg store: {c.write_errors} of {c.writes + c.write_errors} legs could "
                        f"not be written to {root} ({c.error}): those are recomputed next run"
                    )
        return out


REPORT = StoreReport()
"""What every :class:`LegStore` of this process reports (see :class:`StoreReport`)."""


def _register_report() -> None:
    from scara_traj.progress import register_report

    register_report(f"{__name__}:REPORT", REPORT)


_register_report()
