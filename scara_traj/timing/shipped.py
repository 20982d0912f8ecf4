"""The legs shipped with the package: a read-only leg store for the bundled robot and cell.

A first run on a new machine would otherwise time every leg of ``scara-traj bench`` by every
method (about 1,200 legs, tens of seconds of ipopt and toppra on two cores). The package
carries them, made by ``benchmarks/ship_legs.py`` (a ``bench`` into an empty store, its
entries packed): ``scara_traj/data/legs.jsonl.xz``, xz-compressed JSON lines.

* Its first line is a manifest: the store's format, the package version and the
  :func:`~scara_traj.timing.store.source_fingerprint` it was made with, and its entry count.
* Every other pair of lines is one store entry exactly as a file of the user's store holds it
  (a header with its key and the SHA-256 of its payload, then the payload).

:class:`~scara_traj.timing.store.LegStore` looks a leg up here when its own folder has no entry
for it, and checks what it finds exactly as it checks its own entries (format, key, version,
checksum, shapes, the leg's places and flags): a shipped leg is trusted no more than a stored
one. Its keys hash the timing code and the package version like any key, so after an edit of
the timing code or a new version the shipped legs simply stop matching (and
``tests/infra/test_shipped_legs.py`` fails until ``benchmarks/ship_legs.py`` is run again).

``SCARA_TRAJ_SHIPPED_LEGS=0`` turns it off (a first run as if nothing were shipped, what
``benchmarks/bench_speed.py`` measures as *from nothing*).
"""

from __future__ import annotations

import functools
import json
import lzma
import os
from dataclasses import dataclass
from pathlib import Path

ARCHIVE = "legs.jsonl.xz"
"""The archive's file name in ``scara_traj.data``."""
ENV_VAR = "SCARA_TRAJ_SHIPPED_LEGS"
"""Environment variable: ``0`` (or ``off``, ``no``, ``false``) leaves the shipped legs unused."""
_OFF = {"0", "off", "no", "false"}


@dataclass(frozen=True)
class ShippedLegs:
    """The shipped archive, read into memory.

    Attributes:
        path: The archive's file.
        manifest: Its first line: ``format``, ``package``, ``code`` (the timing code's
            fingerprint), ``entries``, ``methods`` (entries per method).
        entries: Each entry's bytes (header line, newline, payload line) by its key.
    """

    path: Path
    manifest: dict
    entries: dict[str, bytes]

    def entry(self, key: str) -> bytes | None:
        """The entry of ``key`` (header and payload lines), or None."""
        return self.entries.get(key)

    def current(self, package: str, code: str, fmt: int) -> bool:
        """Whether it was made by this package version, timing code and store format (else
        none of its keys can match a leg's)."""
        m = self.manifest
        return m.get("package") == package and m.get("code") == code and m.get("format") == fmt


@functools.lru_cache(maxsize=1)
def archive_path() -> Path:
    """Where the archive is (:func:`scara_traj.data.bundled_path`; found once per process)."""
    from scara_traj.data import bundled_path

    return bundled_path(ARCHIVE)


def enabled(environ: dict[str, str] | None = None) -> bool:
    """Whether the shipped legs are used (``$SCARA_TRAJ_SHIPPED_LEGS`` not ``0``)."""
    env = os.environ if environ is None else environ
    return env.get(ENV_VAR, "").strip().lower() not in _OFF


def read_archive(path: Path) -> ShippedLegs:
    """The archive at ``path``.

    Raises:
        OSError: for a missing or unreadable archive. ValueError: for a malformed one.
    """
    try:
        lines = lzma.decompress(path.read_bytes()).split(b"\n")
    except lzma.LZMAError as err:
        raise ValueError(f"{path}: {err}") from err
    manifest = json.loads(lines[0])
    if not isinstance(manifest, dict):
        raise ValueError(f"{path}: the first line is not a manifest")
    entries: dict[str, bytes] = {}
    body = [line for line in lines[1:] if line]
    if len(body) % 2:
        raise ValueError(f"{path}: an entry without its payload")
    for head, payload in zip(body[::2], body[1::2], strict=True):
        key = json.loads(head).get("key")
        if isinstance(key, str):
            entries[key] = head + b"\n" + payload
    return ShippedLegs(path, manifest, entries)


@functools.lru_cache(maxsize=1)
def _load(path: str) -> ShippedLegs | None:
    try:
        return read_archive(Path(path))
    except (OSError, ValueError, AttributeError):
        return None  # no archive (a source tree without it) or a broken one: nothing shipped


def shipped_legs() -> ShippedLegs | None:
    """The shipped legs (read once per process), or None when turned off or missing."""
    if not enabled():
        return None
    return _load(str(archive_path()))


def pack(entries: list[bytes], manifest: dict, path: Path) -> int:
    """Write ``entries`` (each a store entry file's bytes: header line and payload line)
    behind ``manifest`` into the archive ``path``, sorted by key, atomically; the size
    written [bytes]."""
    from scara_traj.atomic import write_file

    def key(entry: bytes) -> str:
        return json.loads(entry.partition(b"\n")[0])["key"]

    text = json.dumps(manifest, sort_keys=True).encode() + b"\n"
    text += b"".join(e.rstrip(b"\n") + b"\n" for e in sorted(entries, key=key))
    data = lzma.compress(text, preset=9 | lzma.PRESET_EXTREME)
    write_file(path, lambda f: f.write(data), binary=True, mode=0o644)
    _load.cache_clear()
    return len(data)


__all__ = [
    "ARCHIVE",
    "ENV_VAR",
    "ShippedLegs",
    "archive_path",
    "enabled",
    "pack",
    "read_archive",
    "shipped_legs",
]
