"""Atomic output folders: the rosbag of ``export --format rosbag``, the MoveIt files of
``urdf --moveit``.

A folder is filled under a temporary name next to it, then renamed into place, so a reader
never sees half a bag and an interrupted run leaves nothing behind. An existing target is
refused unless it is an empty folder (as ``ros2 bag record`` refuses an existing bag): a
folder cannot be swapped for another atomically.
"""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path

from scara_traj.errors import ExportError


def _folder_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o777 & ~umask


def write_folder(path: str | os.PathLike[str], fill: Callable[[Path], None]) -> Path:
    """Create the folder ``path`` atomically.

    Args:
        path: The folder to create; a trailing ``/`` is allowed. It must not exist, or be an
            empty folder; its parent folder must exist.
        fill: Called with a path that does not exist yet, in the same parent folder: it must
            create that folder and write its files (e.g. ``rosbags``' ``Writer`` does both).
            Any exception it raises leaves no trace.

    Returns:
        The folder's path (trailing ``/`` dropped).

    Raises:
        ExportError: when ``path`` exists and is not an empty folder, its parent folder is
            missing, or the file system refuses the writes.
    """
    text = os.fspath(path)
    if not text.strip():
        raise ExportError("the output folder name", "is empty")
    target = Path(text)
    if target.name in ("", ".", ".."):
        raise ExportError(text, "is not a folder name: give the name of the folder to create")
    parent = target.parent
    if not parent.is_dir():
        what = "is not a folder" if parent.exists() else "does not exist"
        raise ExportError(text, f"cannot be written: folder {parent} {what}")
    try:
        st = os.lstat(target)
    except FileNotFoundError:
        st = None
    except OSError as err:
        raise ExportError(text, f"cannot be written: {err.strerror or err}") from None
    if st is not None and not (stat.S_ISDIR(st.st_mode) and not any(target.iterdir())):
        raise ExportError(
            text, "exists already and is not an empty folder: remove it or choose another name"
        )
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name[:100]}.", suffix=".tmp", dir=parent))
    except OSError as err:
        raise ExportError(text, f"cannot be written: {err.strerror or err}") from None
    try:
        inner = tmp / target.name
        fill(inner)
        os.chmod(inner, _folder_mode())
        os.replace(inner, target)  # onto a missing name or an empty folder
    except OSError as err:
        raise ExportError(text, f"cannot be written: {err.strerror or err}") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return target
