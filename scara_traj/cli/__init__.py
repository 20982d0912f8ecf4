"""Command-line interface: ``scara-traj SUBCOMMAND ...``.

The CLI is the only place that reads files or prints. Every subcommand lives in its own
module of this package with ``add_parser(subparsers)`` and ``run(args) -> int``. Any
:class:`~scara_traj.errors.ScaraTrajError` (and any bad argument) becomes one line on stderr
and exit code 2, never a traceback. SIGINT (Ctrl-C) and SIGTERM (``timeout``, service managers)
stop the command the same way — a half-written output's temporary file is removed — with one
line on stderr and exit code 130 or 143 (128 + the signal's number).
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading
from collections.abc import Sequence

from scara_traj.errors import ScaraTrajError

SUBCOMMANDS: tuple[str, ...] = (
    "info",
    "urdf",
    "play",
    "export",
    "sort",
    "bench",
    "plot",
    "animate",
    "check",
    "layout",
)


class UsageError(ScaraTrajError):
    """A bad command-line argument."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and exit code 2."""

    def _get_values(self, action, arg_strings):  # type: ignore[no-untyped-def]
        # Python 3.11 turns ``--flag=--`` into an empty list; keep it the literal "--".
        if action.nargs is None and arg_strings == ["--"]:
            return self._get_value(action, "--")
        return super()._get_values(action, arg_strings)

    def error(self, message: str) -> None:  # type: ignore[override]
        sub = self.prog.removeprefix("scara-traj").strip()
        raise UsageError(f"{sub}: {message}" if sub else message)


def _available() -> list[tuple[str, object]]:
    mods = []
    for name in SUBCOMMANDS:
        try:
            mods.append((name, importlib.import_module(f"scara_traj.cli.{name}")))
        except ModuleNotFoundError as err:
            if err.name != f"scara_traj.cli.{name}":
                raise
    return mods


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available subcommand."""
    parser = _Parser(
        prog="scara-traj",
        description="Plan, time, check and export SCARA pick-and-place motions.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for _, mod in _available():
        mod.add_parser(sub)  # type: ignore[attr-defined]
    return parser


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived: unwinds like Ctrl-C (``finally`` blocks and the cleanup of
    :func:`~scara_traj.cli.common.write_atomic` run)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _on_signal(signum: int, frame: object) -> None:
    # The first signal stops the command; later ones must not interrupt its cleanup.
    for sig in _STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    raise Interrupted(signum)


def _install_handlers() -> dict[int, object]:
    """Route SIGINT and SIGTERM to :class:`Interrupted`; the previous handlers, to restore
    (none when not on the main thread, where Python cannot set handlers)."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    return {sig: signal.signal(sig, _on_signal) for sig in _STOP_SIGNALS}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 success, 2 bad input, 130 SIGINT, 143 SIGTERM)."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    previous = _install_handlers()
    try:
        args = build_parser().parse_args(argv)
        return int(args.run(args))
    except ScaraTrajError as err:
        msg = " ".join(str(err).splitlines())  # one line, whatever separators it holds
        print(f"scara-traj: error: {msg}", file=sys.stderr)
        return 2
    except SystemExit as exit_:  # --help and --version exit through argparse
        return exit_.code if isinstance(exit_.code, int) else 0
    except KeyboardInterrupt as stop:
        signum = getattr(stop, "signum", signal.SIGINT)
        word = "terminated" if signum == signal.SIGTERM else "interrupted"
        print(f"scara-traj: {word}", file=sys.stderr)
        return 128 + int(signum)
    except BrokenPipeError:
        return 0
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
