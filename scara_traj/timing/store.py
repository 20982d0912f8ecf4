"""A persistent store of timed legs: a slow leg is solved once per machine.

A :class:`~scara_traj.timing.LegCache` whose method is flagged ``persist`` in the registry
(every built-in one; ``ocp`` and ``ocp-jerk`` spend some 25–40 ms of ipopt a leg, the others
a few milliseconds of timing and validation) looks every leg up here before timing it
and stores what it computes. One file per leg, ``<root>/<key[:2]>/<key>.json``, where the key
is the SHA-256 of a canonical serialisation of everything the timing depends on
(:func:`leg_key`): the robot's and the cell's config values, the limit set (scaled joint
limits, speed, payload, retention bound), the method, the leg (its places, via-points, flags),
the package version, the store's format and a fingerprint of the timing code
(:data:`SOURCES`) — a new release, or an edited timing module, recomputes.

The root is, in order: the folder given (``--cache DIR``), ``$SCARA_TRAJ_CACHE``, the user's
cache folder (``$XDG_CACHE_HOME/scara-traj``, by default ``~/.cache/scara-traj``; on macOS
``~/Library/Caches/scara-traj``, on Windows ``%LOCALAPPDATA%\\scara-traj\\Cache``).

A file is written atomically (a temporary file in the same folder, flushed, then
``os.replace``), so two processes filling the store at once each replace the entry with a
whole one and a reader never sees half a file. A leg is validated once, by its timing method,
before it is stored; a store hit checks the entry's integrity, not the limits again: it is
trusted only if everything checks — the format, the key and the version in its header, the
SHA-256 of its payload, the shapes and finiteness of every array, the places and flags of the
leg. Anything else — a truncated, tampered or foreign file — counts as a miss: the leg is
recomputed and the entry overwritten. (The checksum guards against corruption, not against
someone who rewrites an entry with its checksum; whatever a command returns or exports is
validated densely again as a whole, :mod:`scara_traj.validation`.)
A store that cannot be written (a read-only folder, a full disk) only costs the recomputation.

A leg the folder has no entry for is looked up next in the legs shipped with the package
(:mod:`scara_traj.timing.shipped`: every leg ``scara-traj bench`` asks for on the bundled robot
and cell, by every method that persists), checked the same way; a first run on a new machine
then starts at once. They are never written to: a leg they do not hold is timed and stored in
the folder.

Neither passes unsaid: every store of the process counts, in :data:`REPORT`, the entries it
rejected (by reason) and the writes that failed, in worker processes too (their counts come
back with their results, :mod:`scara_traj.progress`), and the CLI says so in a line at the end
of the command (docs/user-guide.md, conventions): ``leg store: 3 entries rejected (failed
validation) and recomputed``, ``leg store: DIR cannot be written (PermissionError): legs are
not kept, every run recomputes them``.

Every segment the timing methods make can be stored: a
:class:`~scara_traj.trajectory.PolySegment` as its breaks and coefficients, a toppra
:class:`~scara_traj.trajectory.PathSegment` as its grid, path velocities and times with the
pieces of its :class:`~scara_traj.timing.paths.LegPath`. A trajectory with any other segment
(:meth:`Trajectory.to_dict` returns None) is not stored, only recomputed.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import os
import re
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from scara_traj._version import __version__
from scara_traj.atomic import write_file
from scara_traj.cell import Workcell
from scara_traj.errors import RejectedEntryError, StoreError
from scara_traj.planner import Leg
from scara_traj.timing.shipped import shipped_legs
from scara_traj.timing.store_report import (
    CORRUPT,
    FOREIGN,
    REPORT,
    UNREADABLE,
    StoreStats,
)
from scara_traj.trajectory import (
    Trajectory,
)
from scara_traj.validation import LimitSet


def payload_checksum(payload_text: str | bytes) -> str:
    """SHA-256 (hex) of an entry's payload line, as written."""
    data = payload_text.encode() if isinstance(payload_text, str) else payload_text
    return hashlib.sha256(data).hexdigest()


FORMAT = 1
"""Version of the entry format (part of the key and of every header)."""
ENV_VAR = "SCARA_TRAJ_CACHE"
"""Environment variable naming the store's folder."""
APP_NAME = "scara-traj"
"""Folder name under the user's cache folder."""


def user_cache_dir(environ: Mapping[str, str] | None = None) -> Path:
    """The user's cache folder for scara-traj (the platform's rule, no folder created).

    Linux and other Unix: ``$XDG_CACHE_HOME/scara-traj`` when that variable holds an absolute
    path, else ``~/.cache/scara-traj`` (the XDG base directory rule); macOS:
    ``~/Library/Caches/scara-traj``; Windows: ``%LOCALAPPDATA%\\scara-traj\\Cache``.
    """
    env = os.environ if environ is None else environ
    if sys.platform == "win32":
        base = env.get("LOCALAPPDATA") or str(Path.home() / "AppData" / "Local")
        return Path(base) / APP_NAME / "Cache"
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches" / APP_NAME
    xdg = env.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if xdg and os.path.isabs(xdg) else Path.home() / ".cache"
    return base / APP_NAME


def default_root(environ: Mapping[str, str] | None = None) -> Path:
    """``$SCARA_TRAJ_CACHE`` when set and not empty, else :func:`user_cache_dir`."""
    env = os.environ if environ is None else environ
    given = env.get(ENV_VAR, "")
    return Path(given).expanduser() if given else user_cache_dir(env)


def _canonical(value: Any) -> Any:
    """``value`` as plain JSON values (dataclasses as dicts, arrays as lists, in order)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {
            f.name: _canonical(getattr(value, f.name))
            for f in dataclasses.fields(value)
            if f.compare and f.init  # a config's source file name does not change a timing
        }
    if isinstance(value, np.ndarray):
        return [_canonical(v) for v in value.tolist()]
    if isinstance(value, Mapping):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_canonical(v) for v in value]
    if isinstance(value, bool | int | str) or value is None:
        return value
    if isinstance(value, float | np.floating):
        return float(value).hex()  # exact, and the same text on every platform
    if isinstance(value, np.integer | np.bool_):
        return value.item()
    raise TypeError(f"cannot key a {type(value).__name__}")


def _dumps(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _place(place) -> dict:
    return {
        "name": place.name,
        "x_m": place.x_m,
        "y_m": place.y_m,
        "q_pick": place.q_pick,
        "q_clear": place.q_clear,
    }


SOURCES: tuple[str, ...] = (
    "timing",
    "bound",
    "budget.py",
    "cell.py",
    "config",
    "dynamics.py",
    "kinematics.py",
    "friction.py",
    "planner.py",
    "trajectory",
    "validation",
)
"""The package's modules a timed leg depends on (folders: every ``.py`` in them), hashed into
every key: changing the code of a timing method recomputes its legs, even within a version."""


@functools.lru_cache(maxsize=1)
def source_fingerprint() -> str:
    """SHA-256 (hex) of the :data:`SOURCES` files' names and contents (once per process)."""
    root = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256()
    for name in SOURCES:
        path = root / name
        for file in sorted(path.rglob("*.py")) if path.is_dir() else [path]:
            if file.is_file():
                digest.update(file.relative_to(root).as_posix().encode() + b"\0")
                digest.update(file.read_bytes() + b"\0")
    return digest.hexdigest()


def context_material(work: Workcell, limits: LimitSet, method: str) -> dict:
    """What every leg's timing of one cache depends on, as plain JSON values: the store's
    format, the package version and :func:`source_fingerprint`, the method, the robot's and
    the cell's config values and the limit set."""

    return _canonical(
        {
            "format": FORMAT,
            "package": __version__,
            "code": source_fingerprint(),
            "method": method,
            "robot": work.robot,
            "cell": work.cell,
            "limits": limits,
        }
    )


def _leg_fields(leg: Leg) -> dict:
    """What a leg's key holds of it: its places, flags, via-points and pieces."""
    return {
        "src": _place(leg.src),
        "dst": _place(leg.dst),
        "src_down": leg.src_down,
        "dst_down": leg.dst_down,
        "carrying": leg.carrying,
        "waypoints": leg.waypoints,
        "kinds": leg.kinds,
    }


def leg_material(leg: Leg) -> dict:
    """The leg as plain JSON values: its places, flags, via-points and pieces."""
    return _canonical(_leg_fields(leg))


def key_material(leg: Leg, work: Workcell, limits: LimitSet, method: str) -> dict:
    """Everything a leg's timing depends on (:func:`context_material` and
    :func:`leg_material`), as plain JSON values."""
    return {"context": context_material(work, limits, method), "leg": leg_material(leg)}


def _ident(value: Any) -> Any:
    """``value`` (what :func:`_leg_fields` returns) as a hashable value that tells apart
    exactly what :func:`_canonical` does: arrays by their shape and bytes, floats by their
    bits (-0.0 is not 0.0 in a key)."""
    if isinstance(value, dict):
        return tuple((k, _ident(v)) for k, v in value.items())
    if isinstance(value, np.ndarray):
        return (value.shape, value.dtype.str, value.tobytes())
    if isinstance(value, list | tuple):
        return tuple(_ident(v) for v in value)
    if isinstance(value, float | np.floating):
        return float(value).hex()
    return value


_LEG_TEXTS: dict[tuple, str] = {}
_LEG_TEXTS_KEPT = 4096


def _leg_material_text(leg: Leg) -> str:
    """The canonical JSON text of :func:`leg_material`, made once per distinct leg (a leg
    is keyed for every method that persists)."""
    fields = _leg_fields(leg)
    ident = _ident(fields)
    text = _LEG_TEXTS.get(ident)
    if text is None:
        if len(_LEG_TEXTS) >= _LEG_TEXTS_KEPT:
            _LEG_TEXTS.clear()
        text = _LEG_TEXTS[ident] = _dumps(_canonical(fields))
    return text


def _key(context_text: str, leg: Leg) -> str:
    text = f"{context_text}\n{_leg_material_text(leg)}"
    return hashlib.sha256(text.encode()).hexdigest()


def leg_key(leg: Leg, work: Workcell, limits: LimitSet, method: str) -> str:
    """The store's key of a leg: SHA-256 (hex) of the canonical JSON text of
    :func:`context_material`, a newline, and that of :func:`leg_material`."""
    return _key(_dumps(context_material(work, limits, method)), leg)


def _matches_leg(traj: Trajectory, leg: Leg, method: str) -> bool:
    """Does the stored trajectory claim to be this leg, by this method?"""
    if traj.method != method or not traj.info:
        return False
    ends = {(i.src, i.dst, i.carrying) for i in traj.info}
    return ends == {(leg.src.name, leg.dst.name, leg.carrying)} and all(
        i.is_leg or i.kind == "settle" for i in traj.info
    )


_HEX = re.compile(r"[0-9a-f]{2}")
_KEY = re.compile(r"[0-9a-f]{64}")


@dataclass(frozen=True)
class StoreSummary:
    """What a leg store holds.

    Attributes:
        root: Its folder.
        entries: How many entries.
        size_bytes: Their size on disk [bytes].
        by_method: Entries per timing method.
    """

    root: Path
    entries: int
    size_bytes: int
    by_method: Mapping[str, int]


@dataclass
class LegStore:
    """Timed legs on disk, one file per leg (see the module's description).

    An entry is two lines of JSON: a header (format, key, package version, method, the leg's
    label, speed and payload, and the SHA-256 of the second line) and the payload
    (:meth:`Trajectory.to_dict`).

    Attributes:
        root: The store's folder (created on the first write).
        stats: Counters of hits, misses, rejected entries and writes.
        use_shipped: Whether a leg missing from :attr:`root` is looked up in the legs shipped
            with the package (:mod:`scara_traj.timing.shipped`; ``$SCARA_TRAJ_SHIPPED_LEGS=0``
            turns them off everywhere).

    Raises:
        StoreError: if ``root`` exists and is not a folder.
    """

    root: Path
    stats: StoreStats = field(default_factory=StoreStats)
    use_shipped: bool = True
    _contexts: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.root = Path(self.root).expanduser()
        if self.root.exists() and not self.root.is_dir():
            raise StoreError(f"the leg cache {self.root} is not a folder")

    @classmethod
    def default(cls) -> LegStore:
        """The store at :func:`default_root` (``$SCARA_TRAJ_CACHE`` or the user's cache)."""
        return cls(default_root())

    def path(self, key: str) -> Path:
        """The file of ``key``: ``<root>/<key[:2]>/<key>.json``."""
        return self.root / key[:2] / f"{key}.json"

    def key(self, leg: Leg, work: Workcell, limits: LimitSet, method: str) -> str:
        """:func:`leg_key`, the context's part serialised once per (work, limits, method)."""
        ident = (id(work), id(limits), method)
        known = self._contexts.get(ident)
        if known is None:
            # The objects are kept with their text, so that their ids cannot be reused.
            known = (work, limits, _dumps(context_material(work, limits, method)))
            self._contexts[ident] = known
        return _key(known[2], leg)

    def entry_files(self) -> list[Path]:
        """The files of the store's entries (``<root>/<2 hex>/<64 hex>.json``), nothing else."""
        if not self.root.is_dir():
            return []
        return sorted(
            f
            for f in self.root.glob("??/*.json")
            if _HEX.fullmatch(f.parent.name) and _KEY.fullmatch(f.stem) and f.is_file()
        )

    def is_empty(self) -> bool:
        """Whether the store holds no entry yet (a first run on this machine)."""
        return not self.entry_files()

    def summary(self) -> StoreSummary:
        """How many entries the store holds, their size and their methods (from the headers;
        ``?`` for an entry whose header cannot be read)."""
        by_method: dict[str, int] = {}
        size = 0
        files = self.entry_files()
        for f in files:
            try:
                size += f.stat().st_size
                with open(f, "rb") as fh:
                    method = json.loads(fh.readline(4096)).get("method", "?")
            except (OSError, ValueError, AttributeError):
                method = "?"
            key = method if isinstance(method, str) else "?"
            by_method[key] = by_method.get(key, 0) + 1
        return StoreSummary(self.root, len(files), size, dict(sorted(by_method.items())))

    def clear(self) -> StoreSummary:
        """Remove every entry (and the folders they leave empty); what was removed. Files
        that are not entries are left where they are."""
        gone = self.summary()
        for f in self.entry_files():
            with contextlib.suppress(FileNotFoundError):
                f.unlink()
        if self.root.is_dir():
            for folder in self.root.iterdir():
                if folder.is_dir() and _HEX.fullmatch(folder.name):
                    with contextlib.suppress(OSError):
                        folder.rmdir()  # only when empty
        return gone

    def load(self, leg: Leg, work: Workcell, limits: LimitSet, method: str) -> Trajectory | None:
        """The stored timing of ``leg``, its integrity checked (it was validated before it was
        stored); None if there is none or it is not to be trusted (then :attr:`stats` counts
        it as rejected, and :data:`REPORT` why)."""
        key = self.key(leg, work, limits, method)
        try:
            data = self.path(key).read_bytes()
        except (FileNotFoundError, NotADirectoryError):  # no entry (or no folder) there
            return self._load_shipped(key, leg, method)
        except OSError:
            return self._reject(key, UNREADABLE)
        try:
            traj = self._trusted(data, key, leg, method)
        except RejectedEntryError as why:
            return self._reject(key, why.reason)
        self.stats.hits += 1
        return traj

    def _load_shipped(self, key: str, leg: Leg, method: str) -> Trajectory | None:
        """The leg from the package's shipped legs (:mod:`scara_traj.timing.shipped`), checked
        as an entry of this store is; None (a miss) when they do not hold it."""
        shipped = shipped_legs() if self.use_shipped else None
        data = None if shipped is None else shipped.entry(key)
        if data is None:
            self.stats.misses += 1
            return None
        try:
            traj = self._trusted(data, key, leg, method)
        except RejectedEntryError as why:
            return self._reject(key, why.reason, shipped.path)
        self.stats.hits += 1
        self.stats.shipped += 1
        return traj

    def _reject(self, key: str, reason: str, where: Path | None = None) -> None:
        self.stats.rejected += 1
        REPORT.rejected(self.root if where is None else where, key, reason)
        return None

    def _trusted(self, data: bytes, key: str, leg: Leg, method: str) -> Trajectory:
        """The entry's trajectory, once everything checks.

        Raises:
            RejectedEntryError: naming the first check that fails.
        """

        head, sep, body = data.partition(b"\n")
        if not sep:
            raise RejectedEntryError(CORRUPT)
        body = body.removesuffix(b"\n")
        try:
            header = json.loads(head)
            if not isinstance(header, dict):
                raise RejectedEntryError(CORRUPT)
            if (
                header.get("format") != FORMAT
                or header.get("key") != key
                or header.get("package") != __version__
                or header.get("method") != method
            ):
                raise RejectedEntryError(FOREIGN)
            if header.get("checksum") != payload_checksum(body):
                raise RejectedEntryError(CORRUPT)
            traj = Trajectory.from_dict(json.loads(body))
        except (ValueError, TypeError, KeyError, AttributeError, IndexError, RecursionError):
            raise RejectedEntryError(
                CORRUPT
            ) from None  # UnicodeDecodeError, JSONDecodeError: ValueError
        if not _matches_leg(traj, leg, method):
            raise RejectedEntryError(FOREIGN)
        return traj

    def save(
        self, leg: Leg, work: Workcell, limits: LimitSet, method: str, traj: Trajectory
    ) -> bool:
        """Store the timing of ``leg``, atomically; False if it cannot be stored (a segment
        :meth:`Trajectory.to_dict` does not know, a number that is not finite) or written (counted
        in :attr:`stats`)."""

        payload = traj.to_dict()
        if payload is None:
            return False
        try:
            body = json.dumps(payload, separators=(",", ":"), allow_nan=False)
        except ValueError:  # not finite: nothing worth storing
            return False
        key = self.key(leg, work, limits, method)
        header = {
            "format": FORMAT,
            "key": key,
            "package": __version__,
            "method": method,
            "leg": leg.label,
            "speed": limits.speed,
            "payload_kg": limits.payload_kg,
            "checksum": payload_checksum(body),
        }
        try:
            _write_atomic(self.path(key), f"{json.dumps(header)}\n{body}\n")
        except OSError as err:
            self.stats.write_errors += 1
            REPORT.write_failed(self.root, err)
            return False
        self.stats.writes += 1
        REPORT.written(self.root)
        return True


def _write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in its folder and a rename (in a
    worker process being stopped, completed first: no temporary file is left behind). Not
    ``fsync``-ed: an entry a machine crash truncates fails its checksum and is recomputed, and
    the fsync would cost more than timing a fast leg."""
    from scara_traj.executor import finish_before_stop

    path.parent.mkdir(parents=True, exist_ok=True)
    with finish_before_stop():
        write_file(
            path,
            lambda f: f.write(text),
            prefix=f".{path.stem[:16]}.",
            newline=None,
            durable=False,
        )


__all__ = [
    "APP_NAME",
    "ENV_VAR",
    "FORMAT",
    "LegStore",
    "SOURCES",
    "StoreSummary",
    "default_root",
    "context_material",
    "key_material",
    "leg_key",
    "leg_material",
    "source_fingerprint",
    "user_cache_dir",
]
