"""Every file the CLI writes is written atomically.

``write_atomic`` writes a temporary file in the target's folder and renames it over the
target: an exception while writing (or while renaming) leaves the old file as it was — or no
file at all — and no temporary file behind. The same is checked end to end for an export
interrupted mid-write (the disk fills up after some bytes of a huge CSV, or the rename fails)
and for ``urdf -o``.
"""

from __future__ import annotations

import contextlib
import errno
import io
import json
import os
import stat
from pathlib import Path

import pytest

import scara_traj.cli.common as common
import scara_traj.cli.export as cli_export
from scara_traj.cli import main
from scara_traj.cli.common import OutputError, write_atomic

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

        monkeypatch.setattr(common.os, "fdopen", fdopen)
        return opened

    return install


def _fail_replace(monkeypatch: pytest.MonkeyPatch) -> list[tuple]:
    calls: list[tuple] = []

    def replace(src, dst):
        calls.append((src, dst))
        assert Path(src).exists()  # the new content was complete and on disk
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(common.os, "replace", replace)
    return calls


def _run(argv: list[str]) -> tuple[int | None, str, BaseException | None]:
    """``main(argv)``: exit code (None if it raised), stderr, and what it raised."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            return main(argv), err.getvalue(), None
        except Exception as exc:  # noqa: BLE001 - reported by the caller
            return None, err.getvalue(), exc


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


def test_read_only_folder_is_an_output_error(tmp_path: Path) -> None:
    folder = tmp_path / "ro"
    folder.mkdir()
    (folder / "out.csv").write_text(OLD)
    folder.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        if os.access(folder, os.W_OK):
            pytest.skip("running as a user who can write anywhere (root)")
        with pytest.raises(OutputError, match="cannot write"):
            write_atomic(folder / "out.csv", lambda f: f.write("new"))
        assert (folder / "out.csv").read_text() == OLD
    finally:
        folder.chmod(stat.S_IRWXU)


def test_written_file_follows_the_umask(tmp_path: Path) -> None:
    umask = os.umask(0o022)
    os.umask(umask)
    target = tmp_path / "out.csv"
    write_atomic(target, lambda f: f.write("x"))
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask


# --- interrupted exports, end to end -------------------------------------------------------


EXPORT = ["export", "--method", "seed", "--moves", "5", "--part", "game"]


@pytest.fixture
def huge_csv(monkeypatch: pytest.MonkeyPatch) -> str:
    text = "t,q1,q2,q3,q4\n" + "0.000,1.0,2.0,3.0,4.0\n" * 200_000  # ~4.6 MB
    monkeypatch.setattr(cli_export, "to_csv", lambda *args, **kwargs: text)
    return text


def test_export_interrupted_by_a_full_disk(tmp_path: Path, huge_csv: str, disk_full) -> None:
    target = tmp_path / "traj.csv"
    target.write_text(OLD)
    opened = disk_full(1 << 20)
    rc, err, exc = _run([*EXPORT, "-o", str(target)])
    assert opened and opened[0].written_before_failure == 1 << 20
    assert target.read_text() == OLD
    assert _listing(tmp_path) == ["traj.csv"]
    # How the CLI reports it is test_full_disk_is_exit_2's business.
    assert rc == 2 or isinstance(exc, OSError), (rc, err, exc)


def test_export_with_a_failing_rename(tmp_path: Path, huge_csv: str, monkeypatch) -> None:
    target = tmp_path / "traj.csv"
    target.write_text(OLD)
    calls = _fail_replace(monkeypatch)
    rc, err, exc = _run([*EXPORT, "-o", str(target)])
    assert len(calls) == 1
    assert target.read_text() == OLD
    assert _listing(tmp_path) == ["traj.csv"]
    assert rc == 2 or isinstance(exc, OSError), (rc, err, exc)


def test_export_to_a_new_file_interrupted_leaves_nothing(
    tmp_path: Path, huge_csv: str, disk_full
) -> None:
    disk_full(1000)
    _run([*EXPORT, "-o", str(tmp_path / "traj.csv")])
    assert _listing(tmp_path) == []


def test_export_writes_the_whole_file_otherwise(tmp_path: Path, huge_csv: str) -> None:
    target = tmp_path / "traj.csv"
    target.write_text(OLD)
    rc, err, exc = _run([*EXPORT, "-o", str(target)])
    assert (rc, exc) == (0, None), err
    assert target.read_text() == huge_csv
    assert _listing(tmp_path) == ["traj.csv"]


def test_urdf_interrupted_by_a_full_disk(tmp_path: Path, disk_full) -> None:
    target = tmp_path / "robot.urdf"
    target.write_text(OLD)
    opened = disk_full(200)
    rc, err, exc = _run(["urdf", "-o", str(target)])
    assert opened and opened[0].written_before_failure == 200
    assert target.read_text() == OLD
    assert _listing(tmp_path) == ["robot.urdf"]
    assert rc == 2 or isinstance(exc, OSError), (rc, err, exc)


def test_urdf_with_a_failing_rename(tmp_path: Path, monkeypatch) -> None:
    target = tmp_path / "robot.urdf"
    target.write_text(OLD)
    calls = _fail_replace(monkeypatch)
    rc, err, exc = _run(["urdf", "-o", str(target)])
    assert len(calls) == 1
    assert target.read_text() == OLD
    assert _listing(tmp_path) == ["robot.urdf"]
    assert rc == 2 or isinstance(exc, OSError), (rc, err, exc)


def test_urdf_success_replaces_the_old_file(tmp_path: Path) -> None:
    target = tmp_path / "robot.urdf"
    target.write_text(OLD)
    rc, err, exc = _run(["urdf", "-o", str(target)])
    assert (rc, exc) == (0, None), err
    assert target.read_text().startswith("<?xml")
    assert _listing(tmp_path) == ["robot.urdf"]


@pytest.mark.parametrize("failure", ["disk full", "rename"])
def test_full_disk_is_exit_2(tmp_path: Path, disk_full, monkeypatch, failure: str) -> None:
    if failure == "disk full":
        disk_full(100)
    else:
        _fail_replace(monkeypatch)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(["urdf", "-o", str(tmp_path / "robot.urdf")])
    assert rc == 2 and err.getvalue().count("\n") == 1
