"""The ``scara-traj`` command's entry point: Ctrl-C and SIGTERM handled from the first import.

Importing :mod:`scara_traj` (numpy, Pinocchio …) and the subcommands (CasADi, toppra …) takes
about half a second, and :func:`scara_traj.cli.main` can only install its signal handlers
once :mod:`scara_traj.cli` is imported: a Ctrl-C in that time would end in a
``KeyboardInterrupt`` traceback. This module lies outside the package, so that importing it
imports nothing heavy. :func:`main` takes SIGINT and SIGTERM first and imports the CLI and
its subcommands; a signal during these imports is held until they are done (an exception
raised inside an extension module's initialisation may come out as an ``ImportError``), then
the command ends as any other: one line on stderr, exit 130 or 143 (docs/user-guide.md,
conventions). A second signal does not wait.
"""

from __future__ import annotations

import os
import signal
import sys
import threading

_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
_WORDS = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated"}

_held: int | None = None
"""The signal that arrived during the imports (None: none yet)."""


class Stopped(KeyboardInterrupt):
    """SIGINT or SIGTERM before :func:`scara_traj.cli.main` took over their handling: a
    second one during the imports (they are not waited for), or one between the imports and
    the command.

    Attributes:
        signum: The (first) signal's number.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _on_signal_importing(signum: int, frame: object) -> None:
    global _held
    if _held is None:
        _held = signum  # ends the command once the imports are done
        return
    for sig in _STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    raise Stopped(_held)


def _on_signal_running(signum: int, frame: object) -> None:
    for sig in _STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    raise Stopped(signum)


def _on_late_signal(signum: int, frame: object) -> None:
    # The command is over, the interpreter exiting: no exception (it would surface in the
    # exit's clean-up as a traceback), the outputs flushed, the one line, exit 128 + signum.
    for sig in _STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except Exception:  # noqa: BLE001 (a closed or busy stream: nothing more to save)
            pass
    os.write(2, f"scara-traj: {_WORDS.get(signum, 'interrupted')}\n".encode())
    os._exit(128 + signum)


def _stopped(signum: int) -> int:
    """The one line on stderr and the exit code (128 + the signal's number) of a stop."""
    print(f"scara-traj: {_WORDS.get(signum, 'interrupted')}", file=sys.stderr)
    return 128 + signum


def main() -> int:
    """Run ``scara-traj`` with ``sys.argv``; returns the exit code of
    :func:`scara_traj.cli.main` (130 or 143 for a signal during the imports)."""
    on_main = threading.current_thread() is threading.main_thread()
    if on_main:
        for sig in _STOP_SIGNALS:
            signal.signal(sig, _on_signal_importing)
    try:
        try:
            from scara_traj import cli

            cli.preload()
        except BaseException as err:
            if _held is None and not isinstance(err, KeyboardInterrupt):
                raise  # a broken installation: its traceback is the message
            return _stopped(getattr(err, "signum", None) or _held or signal.SIGINT)
        if on_main:
            for sig in _STOP_SIGNALS:
                signal.signal(sig, _on_signal_running)
        if _held is not None:
            return _stopped(_held)
        return cli.main()  # installs its own handlers at once
    except KeyboardInterrupt as stop:  # a signal before cli.main took over
        return _stopped(int(getattr(stop, "signum", signal.SIGINT)))
    finally:
        if on_main:
            # The command is over: a signal while the interpreter exits ends it the same way.
            for sig in _STOP_SIGNALS:
                signal.signal(sig, _on_late_signal)


__all__ = ["Stopped", "main"]
