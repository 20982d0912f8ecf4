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
import time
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
# In make test-deep only: make test stops the layout search (SIGINT) and the writes (both).
@pytest.mark.parametrize(
    "sig",
    [pytest.param(s, marks=pytest.mark.deep) for s in (signal.SIGTERM, signal.SIGINT)],
    ids=["SIGTERM", "SIGINT"],
)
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


# --------------------------------------------------------------------------- a sweep stops at once


def _children(pid: int) -> list[int]:
    """The child processes of ``pid`` (Linux: /proc; elsewhere none are known)."""
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(c) for c in text.split()]


def _running(pid: int) -> bool:
    """Is process ``pid`` still there (a zombie waiting for its parent does not count)?"""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return not any(line.startswith("State:\tZ") for line in status.splitlines())


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize(
    "sig",
    [signal.SIGINT, pytest.param(signal.SIGTERM, marks=pytest.mark.deep)],
    ids=["SIGINT", "SIGTERM"],
)
def test_signal_stops_a_layout_search_and_its_workers_at_once(tmp_path: Path, sig: int) -> None:
    """``layout`` with a budget far beyond the test, signalled while its two pool workers
    evaluate the first generation (each evaluation takes seconds, the generation a minute):
    the pieces under way are not awaited, the workers are killed, the command ends at once."""
    cli = "import sys; from scara_traj.cli import main; sys.exit(main())"
    argv = ["layout", "--workers", "2", "--evaluations", "100000", "-q"]
    proc = _start([sys.executable, "-c", cli, *argv], tmp_path)
    try:
        deadline = time.monotonic() + 120
        while len(_children(proc.pid)) < 2 and proc.poll() is None:
            assert time.monotonic() < deadline, "no pool workers started"
            time.sleep(0.05)
        workers = _children(proc.pid)
        time.sleep(3.0)  # the workers are evaluating (the first piece alone takes longer)
        assert proc.poll() is None, proc.stderr.read()
        sent = time.monotonic()
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
        stop_s = time.monotonic() - sent
    finally:
        proc.kill()
    _check_stopped(proc, sig, err)
    assert err == f"scara-traj: {EXPECTED[sig][1]}\n"
    # Awaiting the running evaluations took 40 to 100 s; stopping them, well under a second.
    assert stop_s < 20, f"{stop_s:.1f} s to stop"
    time.sleep(0.5)
    assert not [pid for pid in workers if _running(pid)]  # no worker left behind


# --------------------------------------------------------------------------- during the imports


def _entry_code(value: str | None = None) -> str:
    """What the ``scara-traj`` console script runs for entry point ``value``, by default the
    installed one."""
    if value is None:
        from importlib.metadata import entry_points

        (entry,) = entry_points(group="console_scripts", name="scara-traj")
        value = entry.value
    module, _, attr = value.partition(":")
    return f"import sys; from {module} import {attr}; sys.exit({attr}())"


# Run before the console script's code: reports where SIGINT and SIGTERM go the moment the
# package's import begins, and ends the process there.
SPY = """
import os, signal, sys

class Spy:
    def find_spec(self, name, path=None, target=None):
        if name == "scara_traj":
            handlers = [signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)]
            print(" ".join(getattr(h, "__module__", None) or repr(h) for h in handlers))
            sys.stdout.flush()
            os._exit(0)

sys.meta_path.insert(0, Spy())
"""


def test_the_entry_point_takes_the_signals_before_importing_the_package() -> None:
    """The console script's entry point (as installed; a stale install of an older one fails
    here: ``pip install -e . --no-deps``) routes SIGINT and SIGTERM to its own handlers before
    the package's import begins: a signal during the imports is handled."""
    import tomllib

    pyproject = tomllib.loads((Path(__file__).resolve().parents[2] / "pyproject.toml").read_text())
    declared = pyproject["project"]["scripts"]["scara-traj"]
    assert _entry_code() == _entry_code(declared)
    done = subprocess.run(
        [sys.executable, "-c", SPY + _entry_code(), "info"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    module = declared.partition(":")[0]
    assert done.stdout.split() == [module, module]


def _handlers_installed(pid: int) -> bool:
    """Does ``pid`` catch SIGTERM yet (only the entry point's handlers do; the interpreter
    itself catches SIGINT from its start)? True where /proc cannot tell."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return True
    for line in status.splitlines():
        if line.startswith("SigCgt:"):
            return bool(int(line.split()[1], 16) >> (signal.SIGTERM - 1) & 1)
    return True


@pytest.mark.parametrize("delay_s", [0.05, 0.15, 0.25, 0.35])
def test_sigint_during_the_imports_is_one_line(tmp_path: Path, delay_s: float) -> None:
    """``scara-traj info`` signalled 0.05 to 0.35 s after its start, while it imports
    the package (about 0.4 s): one line and exit 130, no ``KeyboardInterrupt``
    traceback. The delay counts from the start, but never from before the entry point's
    handlers are in place: nothing can handle a signal in the interpreter's own start-up."""
    started = time.monotonic()
    proc = _start([sys.executable, "-c", _entry_code(), "info"], tmp_path)
    try:
        while not _handlers_installed(proc.pid) and proc.poll() is None:
            assert time.monotonic() - started < 30, "the entry point never took the signals"
            time.sleep(0.002)
        time.sleep(max(0.0, started + delay_s - time.monotonic()))
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert "Traceback" not in err
    if proc.returncode in (0, -signal.SIGINT) and not err and "tictactoe" in out:
        # A fast machine: info was done, the signal met the interpreter's own exit.
        pytest.skip(f"info ended within {delay_s} s: nothing left to interrupt")
    _check_stopped(proc, signal.SIGINT, err)
    assert err == "scara-traj: interrupted\n"
