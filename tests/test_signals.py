"""SIGINT and SIGTERM stop the CLI cleanly: one line on stderr, exit 130 / 143, no traceback,
and no file left at or beside the output path (docs/errors.md, output files).

The CLI runs in a subprocess. To signal it while an output's temporary file exists, a wrapper
makes ``urdf``'s writer announce that it has written and then block, so the signal lands
mid-write; the other test signals a real long command (a sort speed sweep with ``--json``).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

OLD = "old content\n"

# `scara-traj urdf`, its writer blocked after the first bytes: "WRITING" on stdout says when.
WRAPPER = """
import sys, threading
import scara_traj.cli.common as common

real = common.write_atomic

def write_atomic(path, write, binary=False):
    def blocked(f):
        write(f)
        f.flush()
        print("WRITING", flush=True)
        threading.Event().wait()  # until a signal
    return real(path, blocked, binary)

common.write_atomic = write_atomic  # write_output (urdf's writer) calls it
from scara_traj.cli import main
sys.exit(main(sys.argv[1:]))
"""

EXPECTED = {signal.SIGINT: (130, "interrupted"), signal.SIGTERM: (143, "terminated")}


def _start(argv: list[str], cwd: Path) -> subprocess.Popen:
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(
        argv, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _check_stopped(proc: subprocess.Popen, sig: int, err: str) -> None:
    code, word = EXPECTED[sig]
    assert proc.returncode == code, err
    assert "Traceback" not in err
    assert err.endswith(f"scara-traj: {word}\n")  # after any progress line


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
@pytest.mark.parametrize("existing", [False, True], ids=["new-file", "old-file"])
def test_signal_mid_write_removes_the_temporary_file(
    tmp_path: Path, sig: int, existing: bool
) -> None:
    target = tmp_path / "robot.urdf"
    if existing:
        target.write_text(OLD)
    proc = _start([sys.executable, "-c", WRAPPER, "urdf", "-o", str(target)], tmp_path)
    try:
        assert proc.stdout.readline() == "WRITING\n"
        temporary = [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
        assert len(temporary) == 1  # the signal lands mid-write indeed
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    _check_stopped(proc, sig, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == (["robot.urdf"] if existing else [])
    if existing:
        assert target.read_text() == OLD


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_signal_stops_a_long_command(tmp_path: Path, sig: int) -> None:
    """A sort speed sweep over 19 speed factors (about 20 s, with progress lines), signalled
    once it reports progress; its JSON output must not appear."""
    out = tmp_path / "out"
    out.mkdir()
    cli = "import sys; from scara_traj.cli import main; sys.exit(main())"
    speeds = ",".join(f"{k / 20:g}" for k in range(2, 21))
    argv = ["sort", "--board", "XOX.O.X..", "--method", "toppra", "--no-cache"]
    argv += ["--speed", speeds, "--json", str(out / "sort.json")]
    proc = _start([sys.executable, "-c", cli, *argv], tmp_path)
    err: list[str] = []
    progress = threading.Event()

    def read() -> None:
        while chunk := proc.stderr.read(1):
            err.append(chunk)
            if "sweep" in "".join(err[-6:]):
                progress.set()
        progress.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        assert progress.wait(timeout=600)
        assert proc.poll() is None, "".join(err)  # still running: the signal stops it
        proc.send_signal(sig)
        proc.wait(timeout=120)
        reader.join(timeout=60)
    finally:
        proc.kill()
    _check_stopped(proc, sig, "".join(err))
    assert list(out.iterdir()) == []
