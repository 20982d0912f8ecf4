"""``scara-traj export`` and the atomic writer it uses."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import yaml
from cli_run import run_cli

from scara_traj.cli.common import write_atomic
from scara_traj.errors import OutputError
from scara_traj.export import CSV_COLUMNS, CSV_UNITS
from scara_traj.reading import read_csv

MOVES = "5 1 9 3 7"
BASE = ["export", "--method", "seed", "--moves", MOVES]


def _duration(path) -> float:
    return float(read_csv(path).t[-1])


def _meta(path) -> dict:
    meta = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("# "):
            key, _, value = line[2:].partition(": ")
            meta[key] = json.loads(value)
    return meta


@pytest.fixture(scope="module")
def both_csv(tmp_path_factory):
    """The default export (``--part both``, speed 1) of the module's game, made once."""
    path = tmp_path_factory.mktemp("export") / "a.csv"
    assert run_cli(*BASE, "-o", str(path)).code == 0
    return path


def test_export_csv_rereads(both_csv):
    s = read_csv(both_csv)
    assert len(s.t) > 1000
    assert s.t[0] == 0.0
    assert s.magnet.any()
    meta = _meta(both_csv)
    assert meta["method"] == "seed"
    assert meta["part"] == "both"
    assert meta["moves"] == ["c5", "c1", "c9", "c3", "c7"]
    assert meta["duration_s"] == s.t[-1]
    assert meta["speed"] == 1.0
    assert meta["units"] == dict(CSV_UNITS)


def test_export_prints_one_summary_line(tmp_path, cli):
    code, out, err = cli(*BASE, "--part", "game", "-o", str(tmp_path / "g.csv"))
    assert code == 0
    assert err == ""
    assert len(out.strip().splitlines()) == 1
    assert "g.csv" in out and "seed" in out


def _check_format(path, fmt: str) -> None:
    if fmt == "rosbag":
        assert sorted(p.suffix for p in path.iterdir()) == [".mcap", ".yaml"]
        return
    text = path.read_text(encoding="utf-8")
    if fmt == "csv":
        assert text.splitlines()[0] == ",".join(CSV_COLUMNS)
        assert len(read_csv(path).t) > 10
        table = np.genfromtxt(path, delimiter=",", names=True)
        assert table.dtype.names == CSV_COLUMNS
        assert len(table) == len(read_csv(path).t)
    elif fmt == "json":
        doc = json.loads(text)
        assert doc["method"] == "seed"
        assert len(doc["samples"]["t"]) == len(doc["samples"]["q"]) > 10
    elif fmt == "ros":
        doc = yaml.safe_load(text)
        assert doc["joint_names"] == ["J1", "J2", "J3", "J4"]
        assert len(doc["points"]) > 10
        assert len(doc["magnet_events"]) == 2 * 2 * 5  # on and off, 5 pawns each way
    elif fmt == "ros-goal":
        doc = yaml.safe_load(text)
        assert doc["trajectory"]["joint_names"] == ["J1", "J2", "J3", "J4"]
        assert len(doc["trajectory"]["points"]) > 10
        assert [x["name"] for x in doc["goal_tolerance"]] == ["J1", "J2", "J3", "J4"]
        assert text.count("# magnet: ") == 2 * 2 * 5
    else:
        assert text.startswith(".PROGRAM game()")
        assert ".PROGRAM sort()" in text
        assert text.count(".END") == 2
        assert text.count("SIGNAL 97") == 2 * 5  # game picks 5 pawns, the sort 5 back


@pytest.mark.parametrize("name", ["x.png", "x.SVG", "x.gif", "x.urdf"])
def test_an_image_or_model_name_is_refused_without_format(tmp_path, cli, name):
    """``-o x.png`` was written as CSV without a word; now refused in one line, nothing written
    (``--format csv`` still writes CSV under any name)."""
    code, out, err = cli(*BASE, "-o", tmp_path / name)
    assert code == 2 and not out and err.count("\n") == 1 and "not an export" in err
    assert list(tmp_path.iterdir()) == []
    code, out, err = cli(*BASE, "--format", "csv", "-o", tmp_path / name)
    assert code == 0 and "(csv)" in out, err


# Formats are exported at 20 Hz: PyYAML takes seconds for a 1 kHz cycle.
@pytest.mark.parametrize(
    ("name", "fmt"),
    [
        ("a.csv", "csv"),
        ("a.json", "json"),
        ("a.yaml", "ros"),
        ("a.yml", "ros"),
        ("a.v2", "vplus"),
        ("a.pg", "vplus"),
        ("a.txt", "csv"),
        ("noext", "csv"),
        ("bag/", "rosbag"),
    ],
)
def test_format_by_extension(tmp_path, cli, name, fmt):
    path = tmp_path / name
    rate = () if fmt == "vplus" else ("--rate", "20")  # V+ takes no rate: refused
    code, out, err = cli(*BASE, *rate, "-o", f"{tmp_path}/{name}")
    assert code == 0, err
    assert f"({fmt})" in out
    _check_format(path, fmt)


@pytest.mark.parametrize("fmt", ["csv", "json", "ros", "ros-goal", "rosbag", "vplus"])
def test_format_option_overrides_extension(tmp_path, cli, fmt):
    path = tmp_path / "out.dat.json"  # the extension says json; --format wins
    rate = () if fmt == "vplus" else ("--rate", "20")  # V+ takes no rate: refused
    code, out, err = cli(*BASE, *rate, "--format", fmt, "-o", str(path))
    assert code == 0, err
    _check_format(path, fmt)
    assert [p.name for p in tmp_path.iterdir()] == ["out.dat.json"]


def test_part_game_shorter_than_both(tmp_path, cli, both_csv):
    game, sort = tmp_path / "g.csv", tmp_path / "s.csv"
    assert cli(*BASE, "--part", "game", "-o", str(game)).code == 0
    assert cli(*BASE, "--part", "sort", "-o", str(sort)).code == 0
    g, s, b = _duration(game), _duration(sort), _duration(both_csv)
    assert 0 < g < b
    assert 0 < s < b
    assert g + s == pytest.approx(b, rel=1e-12)
    assert _meta(game)["part"] == "game"


def test_half_speed_longer(tmp_path, cli, both_csv):
    slow = tmp_path / "slow.csv"
    assert cli(*BASE, "--speed", "0.5", "-o", str(slow)).code == 0
    assert _meta(slow)["speed"] == 0.5
    assert _duration(slow) > 1.2 * _duration(both_csv)


def test_payload(tmp_path, cli, both_csv):
    heavy = tmp_path / "heavy.json"
    code, _, err = cli(*BASE, "--payload", "2", "-o", str(heavy))
    assert code == 0, err
    doc = json.loads(heavy.read_text(encoding="utf-8"))
    assert doc["payload_kg"] == 2.0
    assert doc["duration_s"] >= _duration(both_csv) - 1e-9


def test_policy_and_order_options(tmp_path, cli, both_csv):
    path = tmp_path / "opt.csv"
    assert cli(*BASE, "--policy", "optimal", "--order", "optimal", "-o", str(path)).code == 0
    assert _duration(path) <= _duration(both_csv) + 1e-9


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--method", "foo"], "foo"),
        (["--moves", "5 5"], "circle 5"),
        (["--moves", "5 x"], "'x'"),
        (["--speed", "0"], "speed"),
        (["--speed", "2"], "speed"),
        (["--speed", "fast"], "speed"),
        (["--rate", "0"], "rate"),
        (["--rate", "nan"], "rate"),
        (["--payload", "-1"], "payload"),
        (["--part", "all"], "part"),
        (["--format", "xml"], "format"),
        (["--moves", ""], "empty"),  # part both of an empty board: no sort
    ],
)
def test_bad_arguments_exit_2_with_one_line(tmp_path, cli, monkeypatch, args, needle):
    monkeypatch.chdir(tmp_path)
    out_file = tmp_path / "a.csv"
    code, out, err = cli(*BASE, "-o", str(out_file), *args)
    assert code == 2
    assert "Traceback" not in err and "Traceback" not in out
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("scara-traj: error:")
    assert needle in lines[0]
    assert list(tmp_path.iterdir()) == []


def test_missing_output_folder(tmp_path, cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    target = tmp_path / "missing" / "a.csv"
    code, out, err = cli(*BASE, "-o", str(target))
    assert code == 2
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert "missing" in lines[0]
    assert out == ""
    assert list(tmp_path.iterdir()) == []  # no folder created, no temp file left
    assert not target.parent.exists()


def test_missing_moves_is_a_usage_error(tmp_path, cli):
    code, _, err = cli("export", "-o", str(tmp_path / "a.csv"))
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert "--moves" in err


# --------------------------------------------------------------------------- write_atomic


def test_write_atomic_failure_keeps_old_file(tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("old content\n", encoding="utf-8")

    def boom(f):
        f.write("new partial content" * 1000)
        f.flush()
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError, match="disk on fire"):
        write_atomic(target, boom)
    assert target.read_text(encoding="utf-8") == "old content\n"
    assert sorted(os.listdir(tmp_path)) == ["out.csv"]


def test_write_atomic_failure_without_old_file(tmp_path):
    target = tmp_path / "new.json"

    def boom(f):
        f.write("{")
        raise ValueError("half way")

    with pytest.raises(ValueError):
        write_atomic(target, boom)
    assert os.listdir(tmp_path) == []


def test_write_atomic_keyboard_interrupt_cleans_up(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("keep", encoding="utf-8")

    def interrupted(f):
        f.write("x")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_atomic(target, interrupted)
    assert target.read_text(encoding="utf-8") == "keep"
    assert sorted(os.listdir(tmp_path)) == ["out.txt"]


def test_write_atomic_success_replaces(tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("old\n", encoding="utf-8")
    result = write_atomic(target, lambda f: f.write("new\nlines\n"))
    assert result == target
    assert target.read_text(encoding="utf-8") == "new\nlines\n"
    assert sorted(os.listdir(tmp_path)) == ["out.csv"]
    write_atomic(str(target), lambda f: f.write(b"\x00\x01bin"), binary=True)
    assert target.read_bytes() == b"\x00\x01bin"
    assert sorted(os.listdir(tmp_path)) == ["out.csv"]


def test_write_atomic_newlines_verbatim(tmp_path):
    target = tmp_path / "crlf.txt"
    write_atomic(target, lambda f: f.write("a\r\nb\n"))
    assert target.read_bytes() == b"a\r\nb\n"


def test_write_atomic_missing_folder(tmp_path):
    with pytest.raises(OutputError):
        write_atomic(tmp_path / "nope" / "x.csv", lambda f: f.write("x"))
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize(
    "argv",
    [
        ["-o", "/nonexistent/x.csv"],
        ["-o", "{tmp}/" + "a" * 300 + ".csv"],
        ["--rate", "0", "-o", "{tmp}/x.csv"],
        ["--rate", "-5", "-o", "{tmp}/x.csv"],
    ],
)
def test_bad_output_or_rate_is_refused_before_the_timing(tmp_path, cli, monkeypatch, argv):
    """A bad -o or --rate costs no timing: the command stops before time_cycle runs."""
    import scara_traj.cli.export as export_cli

    def boom(*_args, **_kwargs):
        raise AssertionError("time_cycle ran before the bad argument was refused")

    monkeypatch.setattr(export_cli, "time_cycle", boom)
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    rc, _, err = cli("export", "--moves", "5 1 9", *argv)
    assert rc == 2 and err.count("\n") == 1, err
    assert list(tmp_path.iterdir()) == []


def test_a_payload_over_the_rated_one_gets_a_note(tmp_path, cli):
    """Over the rated 2 kg (within the 5 kg maximum) the export is made, with a note."""
    out_csv = tmp_path / "p.csv"
    code, _, err = cli(*BASE, "--payload", "3", "-o", out_csv)
    assert code == 0 and err == "note: --payload 3 kg is over cobra_s350's rated 2 kg " \
        "(allowed up to its maximum 5 kg)\n"  # fmt: skip
    for extra in (["--payload", "2"], ["--payload", "3", "-q"]):
        code, _, err = cli(*BASE, *extra, "-o", out_csv)
        assert code == 0 and "note:" not in err
