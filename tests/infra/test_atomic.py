"""Every file the CLI writes is written atomically.

``write_atomic`` writes a temporary file in the target's folder and renames it over the
target: an exception while writing (or while renaming) leaves the old file as it was — or no
file at all — and no temporary file behind. The same is checked end to end for an export
interrupted mid-write (the disk fills up after some bytes of a huge CSV, or the rename fails)
and for ``urdf -o``.
"""

from __future__ import annotations

import errno
import json
import os
import socket
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from cli_run import run_cli

import scara_traj.atomic as atomic
import scara_traj.cli.export as cli_export
from scara_traj.cli.common import write_atomic
from scara_traj.errors import ExportError, OutputError

OLD = "old content\n"


def _listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


class _DiskFull:
    """A file object that fails with ENOSPC once ``limit`` characters have been written."""

    def __init__(self, f, limit: int) -> None:
        self._f = f
        self._left = limit
        self.written_before_failure = -1

    def write(self, data):
        if len(data) > self._left:
            self._f.write(data[: self._left])
            self._f.flush()
            self.written_before_failure = os.fstat(self._f.fileno()).st_size
            self._left = 0
            raise OSError(errno.ENOSPC, "No space left on device")
        self._left -= len(data)
        return self._f.write(data)

    def __getattr__(self, name):
        return getattr(self._f, name)

    def __enter__(self):
        self._f.__enter__()
        return self

    def __exit__(self, *exc):
        return self._f.__exit__(*exc)


@pytest.fixture
def disk_full(monkeypatch: pytest.MonkeyPatch):
    """Make every write_atomic temporary file fail after ``limit`` characters."""
    opened: list[_DiskFull] = []
    real_fdopen = os.fdopen

    def install(limit: int) -> list[_DiskFull]:
        def fdopen(fd, *args, **kwargs):
            f = _DiskFull(real_fdopen(fd, *args, **kwargs), limit)
            opened.append(f)
            return f

        monkeypatch.setattr(atomic.os, "fdopen", fdopen)
        return opened

    return install


def _fail_replace(monkeypatch: pytest.MonkeyPatch) -> list[tuple]:
    calls: list[tuple] = []

    def replace(src, dst):
        calls.append((src, dst))
        assert Path(src).exists()  # the new content was complete and on disk
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(atomic.os, "replace", replace)
    return calls


def _run_interrupted(*argv: str) -> tuple[int | None, str, BaseException | None]:
    """:func:`run_cli` of a run that may raise: exit code (None if it raised), stderr, and what
    it raised."""
    try:
        code, _, err = run_cli(*argv)
    except Exception as exc:  # noqa: BLE001 - reported by the caller
        return None, "", exc
    return code, err, None


# --- the primitives of scara_traj.atomic ----------------------------------------------------


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt(), OSError(28, "full")])
def test_write_file_raising_keeps_the_target_and_no_temporary(
    tmp_path: Path, exc: BaseException
) -> None:
    """Any exception inside the write, ``KeyboardInterrupt`` too, propagates as it is (no
    CLI message at this level), removes the temporary file and leaves the target untouched."""
    target = tmp_path / "out.csv"
    target.write_text(OLD)
    seen: list[str] = []

    def writer(f) -> None:
        seen.extend(_listing(tmp_path))
        f.write("half of the new" * 10_000)
        f.flush()
        raise exc

    with pytest.raises(type(exc)):
        atomic.write_file(target, writer)
    assert len(seen) == 2 and any(n.startswith(".out.csv.") and n.endswith(".tmp") for n in seen)
    assert target.read_text() == OLD
    assert _listing(tmp_path) == ["out.csv"]


def test_write_file_failing_fsync_or_rename_leaves_no_file(tmp_path: Path, monkeypatch) -> None:
    calls = _fail_replace(monkeypatch)
    with pytest.raises(OSError, match="Input/output error"):
        atomic.write_file(tmp_path / "new.bin", lambda f: f.write(b"x"), binary=True)
    assert len(calls) == 1 and _listing(tmp_path) == []

    def fsync(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(atomic.os, "fsync", fsync)
    with pytest.raises(KeyboardInterrupt):
        atomic.write_file(tmp_path / "new.bin", lambda f: f.write(b"x"), binary=True)
    assert _listing(tmp_path) == []


def test_write_file_mode_prefix_and_text(tmp_path: Path, monkeypatch) -> None:
    names = _temporary_names(monkeypatch)
    target = tmp_path / "leg.json"
    atomic.write_file(target, lambda f: f.write("a\r\nb\n"), mode=0o640, prefix=".leg.")
    assert target.read_bytes() == b"a\r\nb\n"  # verbatim
    assert stat.S_IMODE(target.stat().st_mode) == 0o640
    assert names[0].startswith(".leg.") and names[0].endswith(".tmp")
    atomic.write_file(target, lambda f: f.write("x"))
    assert stat.S_IMODE(target.stat().st_mode) == 0o600  # mkstemp's own, as the leg store's
    assert names[1].startswith(".leg.json.") and _listing(tmp_path) == ["leg.json"]


def test_store_write_leaves_no_temporary(tmp_path: Path, monkeypatch) -> None:
    """The leg store writes through the primitive (inside ``finish_before_stop``)."""
    from scara_traj.timing import store

    path = tmp_path / "ab" / "abcdef.json"
    store._write_atomic(path, "head\nbody\n")
    assert path.read_text() == "head\nbody\n" and _listing(path.parent) == ["abcdef.json"]
    _fail_replace(monkeypatch)
    with pytest.raises(OSError):
        store._write_atomic(path, "other\n")
    assert path.read_text() == "head\nbody\n" and _listing(path.parent) == ["abcdef.json"]


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt()])
def test_write_folder_failing_leaves_no_folder(tmp_path: Path, exc: BaseException) -> None:
    def fill(inner: Path) -> None:
        inner.mkdir()
        (inner / "half.mcap").write_bytes(b"x" * 1000)
        raise exc

    with pytest.raises(type(exc)):
        atomic.write_folder(tmp_path / "bag", fill)
    assert _listing(tmp_path) == []


def test_write_folder_failing_rename_is_an_export_error(tmp_path: Path, monkeypatch) -> None:
    _fail_replace(monkeypatch)
    with pytest.raises(ExportError, match="cannot be written: Input/output error"):
        atomic.write_folder(tmp_path / "bag", lambda inner: inner.mkdir())
    assert _listing(tmp_path) == []


def test_write_folder_success(tmp_path: Path) -> None:
    def fill(inner: Path) -> None:
        inner.mkdir()
        (inner / "metadata.yaml").write_text("x")

    assert atomic.write_folder(f"{tmp_path / 'bag'}/", fill) == tmp_path / "bag"
    assert _listing(tmp_path) == ["bag"] and _listing(tmp_path / "bag") == ["metadata.yaml"]
    assert stat.S_IMODE((tmp_path / "bag").stat().st_mode) == atomic.default_mode(0o777)


# --- write_atomic itself ---------------------------------------------------------------------


def test_success_replaces_the_content(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    target.write_text(OLD)
    assert write_atomic(target, lambda f: f.write("new\n")) == target
    assert target.read_text() == "new\n"
    assert _listing(tmp_path) == ["out.txt"]


def test_binary_mode(tmp_path: Path) -> None:
    target = tmp_path / "out.bin"
    write_atomic(target, lambda f: f.write(b"\x00\xff"), binary=True)
    assert target.read_bytes() == b"\x00\xff"


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt(), OSError(28, "full")])
def test_writer_raising_mid_write_keeps_the_old_file(tmp_path: Path, exc: BaseException) -> None:
    target = tmp_path / "out.csv"
    target.write_text(OLD)

    def writer(f) -> None:
        f.write("half of the new" * 10_000)
        f.flush()
        raise exc

    # An OSError (disk full ...) becomes the CLI's OutputError; anything else propagates.
    with pytest.raises(OutputError if isinstance(exc, OSError) else type(exc)):
        write_atomic(target, writer)
    assert target.read_text() == OLD
    assert _listing(tmp_path) == ["out.csv"]


def test_writer_raising_leaves_no_file_when_there_was_none(tmp_path: Path) -> None:
    def writer(f) -> None:
        f.write("partial")
        raise ValueError("no")

    with pytest.raises(ValueError):
        write_atomic(tmp_path / "new.json", writer)
    assert _listing(tmp_path) == []


def test_json_dump_failing_halfway(tmp_path: Path) -> None:
    """``json.dump`` writes in pieces; an unserialisable value fails after some of them."""
    target = tmp_path / "result.json"
    target.write_text('{"old": true}')
    data = {"a": list(range(5000)), "b": object()}
    with pytest.raises(TypeError):
        write_atomic(target, lambda f: json.dump(data, f))
    assert json.loads(target.read_text()) == {"old": True}
    assert _listing(tmp_path) == ["result.json"]


def test_disk_full_mid_write_keeps_the_old_file(tmp_path: Path, disk_full) -> None:
    target = tmp_path / "out.csv"
    target.write_text(OLD)
    opened = disk_full(4096)
    with pytest.raises(OutputError, match="No space left"):
        write_atomic(target, lambda f: f.write("x" * 1_000_000))
    assert opened[0].written_before_failure == 4096  # interrupted mid-write indeed
    assert target.read_text() == OLD
    assert _listing(tmp_path) == ["out.csv"]


def test_failing_rename_keeps_the_old_file(tmp_path: Path, monkeypatch) -> None:
    target = tmp_path / "out.csv"
    target.write_text(OLD)
    calls = _fail_replace(monkeypatch)
    with pytest.raises(OutputError):
        write_atomic(target, lambda f: f.write("new"))
    assert len(calls) == 1 and Path(calls[0][1]) == target
    assert target.read_text() == OLD
    assert _listing(tmp_path) == ["out.csv"]


def test_missing_folder_is_an_output_error(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match="does not exist"):
        write_atomic(tmp_path / "no" / "out.csv", lambda f: f.write("x"))
    assert _listing(tmp_path) == []


def test_unwritable_folder_is_an_output_error(tmp_path: Path, monkeypatch) -> None:
    """A read-only folder refuses the temporary file (patched: root may write anywhere)."""
    (tmp_path / "out.csv").write_text(OLD)

    def mkstemp(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(atomic.tempfile, "mkstemp", mkstemp)
    with pytest.raises(OutputError, match="cannot write .*out.csv: Permission denied"):
        write_atomic(tmp_path / "out.csv", lambda f: f.write("new"))
    assert (tmp_path / "out.csv").read_text() == OLD
    assert _listing(tmp_path) == ["out.csv"]


def test_written_file_follows_the_umask(tmp_path: Path) -> None:
    umask = os.umask(0o022)
    os.umask(umask)
    target = tmp_path / "out.csv"
    write_atomic(target, lambda f: f.write("x"))
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask


def test_a_replaced_file_keeps_its_permissions(tmp_path: Path) -> None:
    target = tmp_path / "out.csv"
    target.write_text(OLD)
    target.chmod(0o640)
    write_atomic(target, lambda f: f.write("x"))
    assert stat.S_IMODE(target.stat().st_mode) == 0o640


# --- what the output path names (docs/errors.md, output files) ------------------------------


@pytest.mark.parametrize("name", ["out/newdir/", "out/newdir/.", "out/", "out", "out/.."])
def test_a_folder_is_refused(tmp_path: Path, monkeypatch, name: str) -> None:
    """A trailing slash names a folder even when it does not exist: no file ``newdir``."""
    (tmp_path / "out").mkdir()
    monkeypatch.chdir(tmp_path)
    with pytest.raises(OutputError, match="names a folder; give a file name"):
        write_atomic(name, lambda f: f.write("x"))
    assert _listing(tmp_path) == ["out"] and _listing(tmp_path / "out") == []


def _temporary_names(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    names: list[str] = []
    real = atomic.tempfile.mkstemp

    def mkstemp(*args, **kwargs):
        fd, tmp = real(*args, **kwargs)
        names.append(os.path.basename(tmp))
        return fd, tmp

    monkeypatch.setattr(atomic.tempfile, "mkstemp", mkstemp)
    return names


@pytest.mark.parametrize("size", [1, 241, 242, 250, 252, 255])
def test_long_names_up_to_the_limit(tmp_path: Path, monkeypatch, size: int) -> None:
    names = _temporary_names(monkeypatch)
    target = tmp_path / ("n" * size)
    write_atomic(target, lambda f: f.write("x"))
    assert target.read_text() == "x"
    assert _listing(tmp_path) == [target.name]
    assert len(names) == 1 and len(os.fsencode(names[0])) <= 255
    assert names[0].startswith(".n") and names[0].endswith(".tmp")


def test_a_long_name_of_multibyte_characters(tmp_path: Path, monkeypatch) -> None:
    names = _temporary_names(monkeypatch)
    target = tmp_path / ("é" * 127 + "x")  # 255 bytes in UTF-8
    write_atomic(target, lambda f: f.write("x"))
    assert _listing(tmp_path) == [target.name]
    assert len(os.fsencode(names[0])) <= 255
    names[0].encode("utf-8")  # no character cut in half


@pytest.mark.parametrize("name", ["n" * 256, "é" * 128, "n" * 1000])
def test_a_name_over_the_limit_is_an_output_error(tmp_path: Path, name: str) -> None:
    with pytest.raises(OutputError, match=r"its name is \d+ bytes, over the 255") as err:
        write_atomic(tmp_path / name, lambda f: f.write("x"))
    assert "\n" not in str(err.value) and len(str(err.value)) < 200
    assert _listing(tmp_path) == []


def test_a_folder_name_over_the_limit_is_an_output_error(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match="File name too long"):
        write_atomic(tmp_path / ("d" * 300) / "out.csv", lambda f: f.write("x"))


def test_a_missing_folder_is_not_created(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match=r"folder .*no/such does not exist"):
        write_atomic(tmp_path / "no" / "such" / "out.csv", lambda f: f.write("x"))
    assert _listing(tmp_path) == []


def test_a_parent_that_is_a_file_is_an_output_error(tmp_path: Path) -> None:
    (tmp_path / "file").write_text(OLD)
    with pytest.raises(OutputError, match="Not a directory"):
        write_atomic(tmp_path / "file" / "out.csv", lambda f: f.write("x"))
    assert _listing(tmp_path) == ["file"]


def test_a_symlink_is_followed_and_kept(tmp_path: Path) -> None:
    (tmp_path / "real").mkdir()
    real = tmp_path / "real" / "out.csv"
    real.write_text(OLD)
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    write_atomic(link, lambda f: f.write("new"))
    assert link.is_symlink() and Path(os.readlink(link)) == real
    assert real.read_text() == "new"
    assert _listing(tmp_path) == ["link.csv", "real"] and _listing(tmp_path / "real") == ["out.csv"]


def test_a_dangling_symlink_creates_its_target(tmp_path: Path) -> None:
    link = tmp_path / "link.csv"
    link.symlink_to("target.csv")
    write_atomic(link, lambda f: f.write("new"))
    assert link.is_symlink() and (tmp_path / "target.csv").read_text() == "new"


def test_a_symlink_loop_is_an_output_error(tmp_path: Path) -> None:
    (tmp_path / "loop").symlink_to("loop")
    with pytest.raises(OutputError, match="symbolic links"):
        write_atomic(tmp_path / "loop", lambda f: f.write("x"))
    assert _listing(tmp_path) == ["loop"]


def test_a_fifo_is_written_through(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    write_atomic(fifo, lambda f: f.write("through the pipe\n"))
    reader.join(timeout=60)
    assert got == [b"through the pipe\n"]
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert _listing(tmp_path) == ["pipe"]


@pytest.mark.parametrize("binary", [False, True])
def test_dev_null_stays_a_device(binary: bool) -> None:
    before = os.lstat("/dev/null")
    data = b"x" * 100_000 if binary else "x" * 100_000
    assert write_atomic("/dev/null", lambda f: f.write(data), binary=binary) == Path("/dev/null")
    after = os.lstat("/dev/null")
    assert stat.S_ISCHR(after.st_mode) and after.st_ino == before.st_ino
    assert not [n for n in os.listdir("/dev") if n.startswith(".null.")]


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_a_device_refusing_the_write_is_an_output_error() -> None:
    with pytest.raises(OutputError, match="No space left on device"):
        write_atomic("/dev/full", lambda f: f.write("x" * 100_000))
    assert stat.S_ISCHR(os.lstat("/dev/full").st_mode)


def test_a_socket_is_an_output_error(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)  # a short relative name: AF_UNIX paths are limited to ~100 bytes
    with socket.socket(socket.AF_UNIX) as sock:
        sock.bind("sock")
        with pytest.raises(OutputError, match="cannot write sock: it is a socket"):
            write_atomic("sock", lambda f: f.write("x"))
        assert stat.S_ISSOCK(os.lstat("sock").st_mode)
    assert _listing(tmp_path) == ["sock"]


def test_dev_stdout_writes_to_the_process_stdout(tmp_path: Path) -> None:
    """``-o /dev/stdout`` with stdout redirected to a file: appended to the stream, which the
    process keeps writing to (the file is not replaced behind its back)."""
    code = (
        "import sys; from scara_traj.cli.common import write_atomic; "
        "print('before', flush=True); write_atomic('/dev/stdout', lambda f: f.write('data\\n')); "
        "print('after')"
    )
    out = tmp_path / "out.txt"
    with open(out, "w") as fh:
        subprocess.run([sys.executable, "-c", code], stdout=fh, check=True)
    assert out.read_text() == "before\ndata\nafter\n"
    assert _listing(tmp_path) == ["out.txt"]


@pytest.mark.parametrize(
    ("output", "message"),
    [
        ("out/newdir/", "cannot write out/newdir/: it names a folder; give a file name"),
        ("n" * 256, "over the 255 the file system allows"),
        ("no/such/robot.urdf", "cannot write no/such/robot.urdf: folder no/such does not exist"),
    ],
)
def test_cli_refuses_bad_output_paths(tmp_path: Path, monkeypatch, cli, output: str, message: str):
    (tmp_path / "out").mkdir()
    monkeypatch.chdir(tmp_path)
    rc, _, err = cli("urdf", "-o", output)
    assert rc == 2 and err.count("\n") == 1 and message in err, err
    assert _listing(tmp_path) == ["out"] and _listing(tmp_path / "out") == []


def test_cli_writes_to_dev_null(cli) -> None:
    rc, _, err = cli("urdf", "-o", "/dev/null")
    assert rc == 0, err
    assert stat.S_ISCHR(os.lstat("/dev/null").st_mode)


# --- interrupted exports, end to end -------------------------------------------------------


EXPORT = ["export", "--method", "seed", "--moves", "5", "--part", "game", "--no-cache"]
"""An export whose only atomic write is its output (no leg store entries: every method
persists its legs, and the fake disk and rename see every atomic write)."""


@pytest.fixture
def huge_csv(monkeypatch: pytest.MonkeyPatch) -> str:
    text = "t,q1,q2,q3,q4\n" + "0.000,1.0,2.0,3.0,4.0\n" * 200_000  # ~4.6 MB
    monkeypatch.setattr(cli_export, "to_csv", lambda *args, **kwargs: text)
    return text


def test_export_interrupted_by_a_full_disk(tmp_path: Path, huge_csv: str, disk_full) -> None:
    target = tmp_path / "traj.csv"
    target.write_text(OLD)
    opened = disk_full(1 << 20)
    rc, err, exc = _run_interrupted(*EXPORT, "-o", str(target))
    assert opened and opened[0].written_before_failure == 1 << 20
    assert target.read_text() == OLD
    assert _listing(tmp_path) == ["traj.csv"]
    # How the CLI reports it is test_full_disk_is_exit_2's business.
    assert rc == 2 or isinstance(exc, OSError), (rc, err, exc)


def test_export_with_a_failing_rename(tmp_path: Path, huge_csv: str, monkeypatch) -> None:
    target = tmp_path / "traj.csv"
    target.write_text(OLD)
    calls = _fail_replace(monkeypatch)
    rc, err, exc = _run_interrupted(*EXPORT, "-o", str(target))
    assert len(calls) == 1
    assert target.read_text() == OLD
    assert _listing(tmp_path) == ["traj.csv"]
    assert rc == 2 or isinstance(exc, OSError), (rc, err, exc)


def test_export_to_a_new_file_interrupted_leaves_nothing(
    tmp_path: Path, huge_csv: str, disk_full
) -> None:
    disk_full(1000)
    _run_interrupted(*EXPORT, "-o", str(tmp_path / "traj.csv"))
    assert _listing(tmp_path) == []


def test_export_writes_the_whole_file_otherwise(tmp_path: Path, huge_csv: str, cli) -> None:
    target = tmp_path / "traj.csv"
    target.write_text(OLD)
    rc, _, err = cli(*EXPORT, "-o", str(target))
    assert rc == 0, err
    assert target.read_text() == huge_csv
    assert _listing(tmp_path) == ["traj.csv"]


def test_urdf_interrupted_by_a_full_disk(tmp_path: Path, disk_full) -> None:
    target = tmp_path / "robot.urdf"
    target.write_text(OLD)
    opened = disk_full(200)
    rc, err, exc = _run_interrupted("urdf", "-o", str(target))
    assert opened and opened[0].written_before_failure == 200
    assert target.read_text() == OLD
    assert _listing(tmp_path) == ["robot.urdf"]
    assert rc == 2 or isinstance(exc, OSError), (rc, err, exc)


def test_urdf_with_a_failing_rename(tmp_path: Path, monkeypatch) -> None:
    target = tmp_path / "robot.urdf"
    target.write_text(OLD)
    calls = _fail_replace(monkeypatch)
    rc, err, exc = _run_interrupted("urdf", "-o", str(target))
    assert len(calls) == 1
    assert target.read_text() == OLD
    assert _listing(tmp_path) == ["robot.urdf"]
    assert rc == 2 or isinstance(exc, OSError), (rc, err, exc)


def test_urdf_success_replaces_the_old_file(tmp_path: Path, cli) -> None:
    target = tmp_path / "robot.urdf"
    target.write_text(OLD)
    rc, _, err = cli("urdf", "-o", str(target))
    assert rc == 0, err
    assert target.read_text().startswith("<?xml")
    assert _listing(tmp_path) == ["robot.urdf"]


@pytest.mark.parametrize("failure", ["disk full", "rename"])
def test_full_disk_is_exit_2(tmp_path: Path, disk_full, monkeypatch, cli, failure: str) -> None:
    if failure == "disk full":
        disk_full(100)
    else:
        _fail_replace(monkeypatch)
    rc, _, err = cli("urdf", "-o", str(tmp_path / "robot.urdf"))
    assert rc == 2 and err.count("\n") == 1
