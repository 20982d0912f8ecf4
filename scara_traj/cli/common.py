"""Arguments and helpers shared by the subcommands (loading configs, writing files)."""

from __future__ import annotations

import argparse
import hashlib
import os
import re
import stat
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager, redirect_stdout
from pathlib import Path
from typing import IO, TYPE_CHECKING

from scara_traj.atomic import default_mode, write_file
from scara_traj.cell import Workcell
from scara_traj.cli.args import given
from scara_traj.cli.store_fill import StoreFill
from scara_traj.config import MIN_SPEED, load_cell, load_robot
from scara_traj.data import BUNDLED, bundled_path
from scara_traj.errors import OutputError, TranscriptFileError, UsageError

if TYPE_CHECKING:
    from scara_traj.timing import LegCache, StoreChoice
    from scara_traj.validation import LimitSet

DEFAULT_ROBOT = bundled_path("cobra_s350.yaml")
DEFAULT_CELL = bundled_path("tictactoe.yaml")
NAME_MAX = 255
"""Longest file name most file systems take [bytes] (when ``os.pathconf`` cannot tell)."""
_TMP_EXTRA = len(".") + len(".") + 8 + len(".tmp")
"""What the temporary name adds to its stem: a dot, a dot, 8 random characters, ``.tmp``."""


STDOUT = "-"
"""The output name that means standard output (``-o -``, ``--json -``)."""


def config_file(text: str) -> str:
    """A config file argument: a path, or the name of a bundled config.

    ``cobra_s600`` (or ``cobra_s600.yaml``) names the bundled file when no file of that name
    exists in the working directory; anything else is returned as given, for the loader to
    read (and to report if it cannot).
    """
    if text and os.sep not in text and not os.path.exists(text):
        name = text if text.endswith(".yaml") else f"{text}.yaml"
        if name in BUNDLED:
            return str(bundled_path(name))
    return text


def add_setup_args(p: argparse.ArgumentParser) -> None:
    """``--robot`` and ``--cell``: a path, or a bundled config's name (:func:`config_file`)."""
    p.add_argument(
        "--robot",
        type=config_file,
        default=str(DEFAULT_ROBOT),
        help="robot config YAML, or a bundled one: cobra_s350 (default), cobra_s600",
    )
    p.add_argument(
        "--cell",
        type=config_file,
        default=str(DEFAULT_CELL),
        help="cell config YAML, or a bundled one: tictactoe (default), grid4x4, grid5x5",
    )


def add_motion_args(p: argparse.ArgumentParser, speeds: bool = False) -> None:
    """``--speed`` and ``--payload``."""
    if speeds:
        p.add_argument(
            "--speed",
            "--speeds",
            type=speed_list,
            default=[1.0],
            metavar="K,K,...",
            help="speed factor(s) in 0.01..1 (1 %% to 100 %%), comma-separated (--speeds: the "
            "same, the name plot's sweep takes)",
        )
    else:
        p.add_argument(
            "--speed",
            type=speed_value,
            default=1.0,
            metavar="K",
            help="speed factor in 0.01..1 (1 %% to 100 %%)",
        )
    p.add_argument(
        "--payload",
        type=float,
        default=None,
        metavar="KG",
        help="mass carried while the magnet is on [kg] (default: the pawn's)",
    )
    add_cache_args(p)


def add_cache_args(p: argparse.ArgumentParser) -> None:
    """``--cache DIR`` and ``--no-cache``: where the persistent leg store of the methods that
    persist lives, or none (:mod:`scara_traj.timing.store`)."""
    group = p.add_mutually_exclusive_group()
    group.add_argument(
        "--cache",
        default=None,
        metavar="DIR",
        help="folder of the persistent leg store (every built-in method keeps its legs there; "
        "default: $SCARA_TRAJ_CACHE, else the user's cache folder, ~/.cache/scara-traj; see "
        "scara-traj cache)",
    )
    group.add_argument(
        "--no-cache",
        action="store_true",
        help="neither read nor write the persistent leg store (time every leg again)",
    )


def leg_store(args: argparse.Namespace) -> StoreChoice:
    """The persistent leg store ``--cache`` / ``--no-cache`` ask for, as
    :class:`~scara_traj.timing.LegCache` takes it (True: the default one).

    Raises:
        StoreError: when ``--cache`` names a file.
    """
    from scara_traj.timing import LegStore

    if getattr(args, "no_cache", False):
        return False
    folder = getattr(args, "cache", None)
    return LegStore(Path(folder)) if folder else True


def cycle_cache(
    args: argparse.Namespace,
    work: Workcell,
    moves: Sequence[int],
    method: str,
    limits: LimitSet,
    policy: str = "seed",
    order: str = "seed",
) -> LegCache:
    """The leg cache a command times a game and its sort with: the store of ``--cache`` /
    ``--no-cache``, and, for a method that persists, the legs the cycle will ask for timed
    beforehand in worker processes (:func:`scara_traj.cycle_legs.fill_cycle`).

    Raises:
        StoreError: when ``--cache`` names a file.
        InvalidMoveError: for an illegal transcript.
        ParameterError: for an unknown method, policy or order.
    """
    from scara_traj.cycle_legs import fill_cycle
    from scara_traj.timing import LegCache

    store = leg_store(args)
    cache = LegCache(work, method, limits, store=store)
    with StoreFill(args, store, f"{method} legs") as bar:
        fill_cycle(cache, moves, policy, order, progress=bar)
    return cache


def add_method_arg(
    p: argparse.ArgumentParser, default: str = "toppra", what: str = "timing method"
) -> None:
    """``--method``: the choices and their one-line descriptions from the timing registry
    (:mod:`scara_traj.timing.registry`), as registered when the parser is built."""
    from scara_traj.timing import methods

    entries = methods()
    listing = "; ".join(f"{m.name}: {m.description}" for m in entries).replace("%", "%%")
    p.add_argument(
        "--method",
        choices=[m.name for m in entries],
        default=default,
        help=f"{what} (default: {default}). {listing}",
    )


def add_cycle_args(p: argparse.ArgumentParser, output_help: str) -> None:
    """``--plan``, ``--policy``, ``--order``, ``-o``, ``--robot``, ``--cell``, ``--speed``,
    ``--payload``: what every subcommand that times a game and its sort takes."""
    add_plan_args(p)
    p.add_argument("-o", "--output", required=True, metavar="FILE", help=output_help)
    add_setup_args(p)
    add_motion_args(p)


def add_plan_args(p: argparse.ArgumentParser) -> None:
    """``--plan``, ``--policy``, ``--order`` (read back by :func:`cycle_plan`)."""
    from scara_traj.cycle import ORDERS, PLANS, POLICIES

    p.add_argument(
        "--plan",
        choices=PLANS,
        default=None,
        help="slot policy and sort order together: seed (the report's) or optimal; default: "
        "the method's own (seed for the stop-and-go baselines, optimal for the others, as bench)",
    )
    p.add_argument(
        "--policy", choices=POLICIES, default=None, help="game slot policy (overrides --plan)"
    )
    p.add_argument(
        "--order",
        choices=ORDERS,
        default=None,
        help="sort order: optimal (the MILP, docs/sequencing.md) or seed (the report's c1 … c9); "
        "overrides --plan",
    )


def cycle_plan(args: argparse.Namespace) -> tuple[str, str]:
    """The (slot policy, sort order) of a timed command: ``--policy``/``--order`` where given,
    else ``--plan``'s, else the method's own plan (:func:`scara_traj.cycle.own_plan`, the
    default ``bench`` uses too)."""
    from scara_traj.cycle import plan_choice

    return plan_choice(
        args.method,
        getattr(args, "plan", None),
        getattr(args, "policy", None),
        getattr(args, "order", None),
    )


def positive_float(text: str) -> float:
    """Parse a finite number > 0 (rates, frame rates, resolutions)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0 < v < float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return v


DPI_RANGE = (10.0, 600.0)
"""Resolutions ``--dpi`` accepts [dpi]: a 6.4 in figure at 600 dpi is 3840 pixels wide."""


def dpi_value(text: str) -> float:
    """Parse a figure resolution in :data:`DPI_RANGE` [dpi] (matplotlib fails or exhausts
    memory far above it)."""
    v = positive_float(text)
    lo, hi = DPI_RANGE
    if not lo <= v <= hi:
        raise argparse.ArgumentTypeError(f"{text!r} must be in {lo:g}..{hi:g} dpi")
    return v


def rate_value(text: str) -> float:
    """Parse a sampling rate in :data:`scara_traj.export.RATE_RANGE_HZ` [Hz]."""
    from scara_traj.export import RATE_RANGE_HZ

    v = positive_float(text)
    lo, hi = RATE_RANGE_HZ
    if not lo <= v <= hi:
        raise argparse.ArgumentTypeError(f"{text!r} must be in {lo:g}..{hi:g} Hz")
    return v


def speed_value(text: str) -> float:
    """Parse one speed factor in [MIN_SPEED, 1] (1 % to 100 %, V+ ``SPEED 1`` to ``100``)."""
    try:
        k = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"speed {text!r} is not a number") from None
    if not MIN_SPEED <= k <= 1:
        raise argparse.ArgumentTypeError(
            f"speed {text!r} must be in {MIN_SPEED:g}..1 (1 % to 100 %, V+ SPEED 1 to 100)"
        )
    return k


def speed_list(text: str) -> list[float]:
    """Parse comma-separated speed factors."""
    return [speed_value(t) for t in text.split(",") if t.strip()] or [1.0]


def config_provenance(args: argparse.Namespace) -> dict[str, str]:
    """Where the robot and the cell of a command came from, for an export's metadata:
    ``robot_file``/``cell_file`` (absolute paths) and ``robot_sha256``/``cell_sha256`` (of their
    bytes), so that ``check`` finds the very configs again (docs/errors.md, ``check``)."""
    out: dict[str, str] = {}
    for key in ("robot", "cell"):
        path = Path(getattr(args, key)).resolve()
        digest = file_sha256(path)
        if digest is None:  # loaded a moment ago; gone now: no provenance to give
            continue
        out[f"{key}_file"] = str(path)
        out[f"{key}_sha256"] = digest
    return out


def file_sha256(path: Path) -> str | None:
    """SHA-256 (hex) of the file's bytes; None when it cannot be read."""
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


def load_work(args: argparse.Namespace) -> Workcell:
    """The workcell of ``--robot`` and ``--cell`` (reachability checked). A ``--payload`` over
    the robot's rated payload (within its maximum, which the limits check) gets a note on
    stderr, unless ``--quiet``."""
    work = Workcell.build(load_robot(args.robot), load_cell(args.cell))
    payload = getattr(args, "payload", None)
    rated = work.robot.payload_rated_kg
    over = isinstance(payload, float) and rated < payload <= work.robot.payload_max_kg
    if over and not getattr(args, "quiet", False):  # above the maximum is an error, later
        print(
            f"note: --payload {payload:g} kg is over {work.robot.name}'s rated {rated:g} kg "
            f"(allowed up to its maximum {work.robot.payload_max_kg:g} kg)",
            file=sys.stderr,
        )
    return work


def _name_max(folder: Path) -> int:
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return NAME_MAX


def _short(name: str, keep: int = 100) -> str:
    """``name``, its middle cut out when it is longer than ``keep`` (one-line messages)."""
    return name if len(name) <= keep else f"{name[: keep - 30]}…{name[-29:]}"


def _tmp_prefix(name: str, name_max: int) -> str:
    """The temporary file's prefix, ``.<name>.``, its name cut so that the whole temporary
    name (prefix, 8 random characters, ``.tmp``) fits in ``name_max`` bytes."""
    stem = name
    while stem and len(os.fsencode(stem)) > name_max - _TMP_EXTRA:
        stem = stem[:-1]
    return f".{stem}."


def _is_folder_name(text: str) -> bool:
    """Does the argument itself name a folder (``out/``, ``out/.``, ``..``)?"""
    return text.endswith(("/", os.sep)) or os.path.basename(text) in ("", ".", "..")


def _open_mode(binary: bool) -> tuple[str, dict]:
    return ("wb", {}) if binary else ("w", {"encoding": "utf-8", "newline": ""})


def _output_target(text: str) -> tuple[Path, os.stat_result | None, Path | None]:
    """Check an output path without writing: (target, its stat or None, the real file to
    replace, or None for a target written through). See :func:`write_atomic`'s rules.

    Raises:
        OutputError: for the refused paths.
    """
    if not text.strip():
        raise OutputError("cannot write to an empty file name")
    target = Path(text)
    folder_error = OutputError(f"cannot write {_short(text)}: it names a folder; give a file name")
    if _is_folder_name(text):
        raise folder_error
    parent = target.parent
    name_max = _name_max(parent)  # the default when the folder is missing
    size = len(os.fsencode(target.name))
    if size > name_max:
        raise OutputError(
            f"cannot write {_short(target.name)}: its name is {size} bytes, "
            f"over the {name_max} the file system allows"
        )
    try:
        st = os.stat(target)  # follows symbolic links
    except FileNotFoundError:
        st = None
    except OSError as err:  # a loop of links, a parent that is a file ...
        raise OutputError(f"cannot write {_short(text)}: {err.strerror or err}") from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise folder_error
    system = Path(os.path.abspath(target)).parts[1:2] in (("dev",), ("proc",))
    if st is not None and (system or not stat.S_ISREG(st.st_mode)):
        if stat.S_ISBLK(st.st_mode) or stat.S_ISSOCK(st.st_mode):
            kind = "a block device" if stat.S_ISBLK(st.st_mode) else "a socket"
            raise OutputError(f"cannot write {_short(text)}: it is {kind}")
        return target, st, None
    real = Path(os.path.realpath(target))  # a symbolic link's target; the link stays
    folder = real.parent
    if not folder.is_dir():
        shown = folder if target.is_symlink() else (parent if str(parent) else Path("."))
        what = "is not a folder" if folder.exists() else "does not exist"
        raise OutputError(f"cannot write {_short(text)}: folder {shown} {what}")
    return target, st, real


def require_output(path: str | os.PathLike | None) -> None:
    """Refuse a bad output file before any work (the checks of :func:`write_atomic` that need
    no writing); ``None`` and ``-`` (stdout) pass.

    Raises:
        OutputError: for a path :func:`write_atomic` would refuse.
    """
    if path is None or is_stdout(path):
        return
    _output_target(os.fspath(path))


def write_atomic(path: str | Path, write: Callable[[IO], None], binary: bool = False) -> Path:
    """Write a file atomically: a temporary file in the target folder, then a rename.

    An exception while writing leaves the old file intact (or no file at all) and no temporary
    file behind. The output path follows these rules (``docs/errors.md``, output files):

    * a regular file (or a new name) is replaced atomically; a new file gets the usual
      permissions (0666 less the umask), a replaced one keeps its own;
    * a symbolic link is followed: its target is replaced atomically, the link stays;
    * a character device or a FIFO (``/dev/null``, a named pipe), and any existing file under
      ``/dev`` or ``/proc`` (``/dev/stdout``, ``/dev/fd/3``), is written through: opened for
      writing, never replaced; an error mid-write leaves what was already written;
    * a folder (an existing one, or a name ending in ``/``), a block device, a socket, a name
      longer than the file system allows, or a missing parent folder is an
      :class:`OutputError`: the CLI does not create folders.

    The temporary name, ``.<name>.<8 random>.tmp``, is cut to the file system's name limit.

    Returns:
        The path as given.

    Raises:
        OutputError: for the refused paths above, or when the folder is not writable or the
            disk refuses the write.
    """
    text = os.fspath(path)
    target, st, real = _output_target(text)
    if real is None:
        return _write_through(target, text, write, binary)
    mode = stat.S_IMODE(st.st_mode) if st is not None else default_mode(0o666)
    try:
        prefix = _tmp_prefix(real.name, _name_max(real.parent))
        write_file(real, write, binary=binary, mode=mode, prefix=prefix)
    except OSError as err:
        raise OutputError(f"cannot write {_short(text)}: {err.strerror or err}") from None
    return target


_FD_PATH = re.compile(r"/(?:dev/fd|proc/self/fd)/(\d+)")
_STD_PATHS = {"/dev/stdin": 0, "/dev/stdout": 1, "/dev/stderr": 2}


def _inherited_fd(text: str) -> int | None:
    """The descriptor that ``/dev/stdout``, ``/dev/fd/N`` or ``/proc/self/fd/N`` names."""
    path = os.path.abspath(text)
    if path in _STD_PATHS:
        return _STD_PATHS[path]
    match = _FD_PATH.fullmatch(path)
    return int(match.group(1)) if match else None


def _write_through(target: Path, text: str, write: Callable[[IO], None], binary: bool) -> Path:
    """Write into a device, a FIFO or a system file in place (no temporary file, no rename).

    ``/dev/stdout`` and its kind write through this process's own descriptor, at its offset:
    reopening it would truncate a file the shell redirected stdout to.
    """
    mode, kwargs = _open_mode(binary)
    fd = _inherited_fd(text)
    try:
        if fd is None:
            f = open(target, mode, **kwargs)  # closed below
        else:
            sys.stdout.flush()
            sys.stderr.flush()
            f = os.fdopen(os.dup(fd), mode, **kwargs)
        with f:
            write(f)
    except OSError as err:
        raise OutputError(f"cannot write {_short(text)}: {err.strerror or err}") from None
    return target


def add_moves_args(
    p: argparse.ArgumentParser,
    required: bool = False,
    help: str = 'transcript, e.g. "5 1 9 3 7"',
) -> None:
    """``--moves MOVES`` or ``--moves-file FILE`` (one of them; ``-`` reads stdin), read back by
    :func:`read_moves`."""
    g = p.add_mutually_exclusive_group(required=required)
    g.add_argument("--moves", metavar="MOVES", default=None, help=help)
    g.add_argument(
        "--moves-file",
        metavar="FILE",
        default=None,
        help="the transcript from a file (circle numbers, # comments); - reads stdin",
    )


def read_transcript_file(path: str) -> str:
    """The text of a transcript file, ``-`` for stdin.

    Raises:
        TranscriptFileError: when it cannot be read or is not UTF-8 text.
    """
    if path == "-":
        try:
            return sys.stdin.read()
        except (OSError, ValueError) as err:
            raise TranscriptFileError(f"cannot read moves from stdin: {err}") from None
        except UnicodeDecodeError:
            raise TranscriptFileError("cannot read moves from stdin: not UTF-8 text") from None
    try:
        return Path(path).read_text(encoding="utf-8")
    except OSError as err:
        raise TranscriptFileError(f"cannot read moves file {path}: {err.strerror or err}") from None
    except UnicodeDecodeError:
        raise TranscriptFileError(f"cannot read moves file {path}: not UTF-8 text") from None


def read_moves(args: argparse.Namespace) -> str | None:
    """The transcript of ``--moves`` or ``--moves-file`` (:func:`add_moves_args`); None when
    neither is given."""
    path = getattr(args, "moves_file", None)
    return args.moves if path is None else read_transcript_file(path)


def refuse_ignored(args: argparse.Namespace, options: Iterable[str], reason: str) -> None:
    """Refuse the options of ``options`` given on the command line that have no effect
    ``reason`` (``with --kind speed``): a one-line usage error (exit 2), never silently
    dropped.

    Raises:
        UsageError: naming the first such option.
    """
    for opt in options:
        if given(args, opt.lstrip("-").replace("-", "_")):
            where = f"{args.command}: " if getattr(args, "command", None) else ""
            raise UsageError(f"{where}{opt} has no effect {reason}")


def is_stdout(path: str | os.PathLike | None) -> bool:
    """Does the output name mean standard output (``-``)?"""
    return path is not None and os.fspath(path) == STDOUT


def refuse_stdout(path: str | os.PathLike | None, what: str) -> None:
    """Refuse ``-`` as the output of a binary or folder format, before any work.

    Raises:
        OutputError: when ``path`` is ``-``; ``what`` names the format (``a PNG image``).
    """
    if is_stdout(path):
        raise OutputError(f"cannot write {what} to stdout: give a file name, not -")


_data_stream: IO[str] | None = None
"""Standard output as it was when :func:`data_on_stdout` moved the messages to stderr."""


@contextmanager
def data_on_stdout(args: argparse.Namespace) -> Iterator[None]:
    """With ``-o -`` or ``--json -``, stdout holds only the data: everything else printed
    inside (tables, ``wrote …``, notes) goes to stderr, and :func:`write_output` writes the data
    to the real stdout."""
    global _data_stream
    if not any(is_stdout(getattr(args, name, None)) for name in ("output", "json")):
        yield
        return
    _data_stream = sys.stdout
    try:
        with redirect_stdout(sys.stderr):
            yield
    finally:
        _data_stream = None


def write_output(
    path: str | os.PathLike,
    write: Callable[[IO], None],
    binary: bool = False,
    what: str = "binary data",
) -> str:
    """Write an output: to stdout when ``path`` is ``-`` (text only), else atomically with
    :func:`write_atomic`.

    Returns:
        The path as given (``-`` for stdout: every ``wrote …`` line names the output as the
        command line did).

    Raises:
        OutputError: for ``-`` with a binary output (``what`` names it), and as
            :func:`write_atomic`.
    """
    if not is_stdout(path):
        return str(write_atomic(path, write, binary))
    if binary:
        refuse_stdout(path, what)
    stream = _data_stream or sys.stdout
    write(stream)
    stream.flush()
    return str(path)
