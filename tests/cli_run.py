"""The one way the tests run the command line in-process: :func:`run_cli` (and the ``cli``
fixture of conftest.py)."""

from __future__ import annotations

import contextlib
import io
import sys
from dataclasses import dataclass

from scara_traj.cli.main import main


@dataclass(frozen=True)
class CliResult:
    """What ``scara-traj ARGV`` did: its exit code, its stdout and its stderr."""

    code: int
    out: str
    err: str

    def __iter__(self):  # noqa: ANN204 - unpack as ``code, out, err = cli(...)``
        return iter((self.code, self.out, self.err))


def run_cli(*argv: str, stdin: str | None = None) -> CliResult:
    """Run ``scara-traj *argv`` in this process (``main``), stdin from ``stdin`` if given."""
    out, err = io.StringIO(), io.StringIO()
    old_stdin = sys.stdin
    try:
        if stdin is not None:
            sys.stdin = io.StringIO(stdin)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main([str(a) for a in argv])
    finally:
        sys.stdin = old_stdin
    return CliResult(code, out.getvalue(), err.getvalue())
