"""Where the bundled files are: this package's folder, or a temporary copy of them."""

from __future__ import annotations

import atexit
import contextlib
import tempfile
from importlib import resources
from pathlib import Path

BUNDLED: tuple[str, ...] = (
    "cobra_s350.yaml",
    "cobra_s600.yaml",
    "tictactoe.yaml",
    "grid4x4.yaml",
    "grid5x5.yaml",
    "reference_game.txt",
    "legs.jsonl.xz",
)
"""Every bundled file, by name (the last, the legs shipped with the package:
:mod:`scara_traj.timing.shipped`)."""

_extracted = contextlib.ExitStack()
atexit.register(_extracted.close)
_copy: Path | None = None


def bundled_dir() -> Path:
    """The folder holding the bundled files.

    The package's own folder when the package lives on the file system (any pip install); a
    temporary copy, removed at exit, when it is imported from a zip archive.
    """
    global _copy
    root = resources.files(__package__)
    if isinstance(root, Path):
        return root
    if _copy is None:
        tmp = Path(_extracted.enter_context(tempfile.TemporaryDirectory(prefix="scara-traj-")))
        for name in BUNDLED:
            (tmp / name).write_bytes(root.joinpath(name).read_bytes())
        _copy = tmp
    return _copy


def bundled_path(name: str) -> Path:
    """The path of the bundled file ``name`` (e.g. ``"cobra_s350.yaml"``).

    Raises:
        FileNotFoundError: when ``name`` is not one of :data:`BUNDLED`.
    """
    if name not in BUNDLED:
        raise FileNotFoundError(f"{name!r} is not a bundled file (one of {', '.join(BUNDLED)})")
    return bundled_dir() / name


__all__ = ["BUNDLED", "bundled_dir", "bundled_path"]
