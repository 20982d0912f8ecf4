"""Arguments and helpers shared by the subcommands (loading configs, writing files)."""

from __future__ import annotations

import argparse
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from scara_traj.cell import Workcell
from scara_traj.config import CONFIG_DIR, load_cell, load_robot
from scara_traj.errors import ScaraTrajError

DEFAULT_ROBOT = CONFIG_DIR / "cobra_s350.yaml"
DEFAULT_CELL = CONFIG_DIR / "tictactoe.yaml"


class OutputError(ScaraTrajError):
    """An output file cannot be written."""


def add_setup_args(p: argparse.ArgumentParser) -> None:
    """``--robot`` and ``--cell``."""
    p.add_argument("--robot", default=str(DEFAULT_ROBOT), help="robot config YAML")
    p.add_argument("--cell", default=str(DEFAULT_CELL), help="cell config YAML")


def add_motion_args(p: argparse.ArgumentParser, speeds: bool = False) -> None:
    """``--speed`` and ``--payload``."""
    if speeds:
        p.add_argument(
            "--speed",
            type=speed_list,
            default=[1.0],
            help="speed factor(s) in (0, 1], comma-separated",
        )
    else:
        p.add_argument("--speed", type=speed_value, default=1.0, help="speed factor in (0, 1]")
    p.add_argument(
        "--payload",
        type=float,
        default=None,
        metavar="KG",
        help="mass carried while the magnet is on [kg] (default: the pawn's)",
    )


def add_cycle_args(p: argparse.ArgumentParser, output_help: str) -> None:
    """``--policy``, ``--order``, ``-o``, ``--robot``, ``--cell``, ``--speed``, ``--payload``:
    what every subcommand that times a game and its sort takes."""
    from scara_traj.cycle import ORDERS

    p.add_argument("--policy", choices=ORDERS, default="seed", help="game slot policy")
    p.add_argument("--order", choices=ORDERS, default="seed", help="sort order")
    p.add_argument("-o", "--output", required=True, help=output_help)
    add_setup_args(p)
    add_motion_args(p)


def positive_float(text: str) -> float:
    """Parse a finite number > 0 (rates, frame rates, resolutions)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0 < v < float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return v


def speed_value(text: str) -> float:
    """Parse one speed factor in (0, 1]."""
    try:
        k = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"speed {text!r} is not a number") from None
    if not 0 < k <= 1:
        raise argparse.ArgumentTypeError(f"speed {text!r} must be in (0, 1]")
    return k


def speed_list(text: str) -> list[float]:
    """Parse comma-separated speed factors."""
    return [speed_value(t) for t in text.split(",") if t.strip()] or [1.0]


def load_work(args: argparse.Namespace) -> Workcell:
    """The workcell of ``--robot`` and ``--cell`` (reachability checked)."""
    return Workcell.build(load_robot(args.robot), load_cell(args.cell))


def write_atomic(path: str | Path, write: Callable[[IO], None], binary: bool = False) -> Path:
    """Write a file atomically: a temporary file in the target folder, then a rename.

    An exception while writing leaves the old file intact (or no file at all). The file gets
    the usual permissions (0666 less the umask), not the temporary file's 0600.

    Raises:
        OutputError: when the path is empty or a folder, the folder is missing or not
            writable, or the disk refuses the write.
    """
    if not str(path).strip():
        raise OutputError("cannot write to an empty file name")
    target = Path(path)
    if target.is_dir():
        raise OutputError(f"cannot write {target}: it is a folder")
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(f"cannot write {target}: folder {folder} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    except OSError as err:
        raise OutputError(f"cannot write {target}: {err.strerror}") from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        with os.fdopen(
            fd, "wb" if binary else "w", **({} if binary else {"encoding": "utf-8", "newline": ""})
        ) as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except OSError as err:
        Path(tmp).unlink(missing_ok=True)
        raise OutputError(f"cannot write {target}: {err.strerror or err}") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target
