"""Exports: CSV round trip, JSON, ROS JointTrajectory YAML (the V+ program: test_vplus.py)."""

from __future__ import annotations

import dataclasses
import json
import math
import re

import numpy as np
import pytest
import yaml

from scara_traj.config import JOINT_NAMES
from scara_traj.cycle import time_cycle
from scara_traj.errors import ExportError, ParameterError
from scara_traj.export import (
    CSV_COLUMNS,
    CSV_UNITS,
    GOAL_POSITION_TOLERANCE,
    PATH_POSITION_TOLERANCE,
    magnet_switches,
    metadata,
    to_csv,
    to_json,
    to_ros,
    to_ros_goal,
)
from scara_traj.reading import read_csv, read_csv_with_metadata
from scara_traj.trajectory import Event
from scara_traj.validation import limit_set

MOVES = (5, 1, 9, 3, 7)


@pytest.fixture(scope="module")
def limits(work):
    return limit_set(work)


@pytest.fixture(scope="module")
def timed(work, limits):
    """One seed-timed game and sort of :data:`MOVES`, timed once for the module."""
    return time_cycle(work, MOVES, "seed", limits)


@pytest.fixture(scope="module")
def traj(timed):
    return timed.part("both")


@pytest.fixture(scope="module")
def meta(traj, work, limits):
    return metadata(traj, work, limits)


# --------------------------------------------------------------------------- CSV


def test_csv_round_trip_equals_uniform_samples(traj, meta):
    text = to_csv(traj, 1000, meta)
    back = read_csv(text)
    ref = traj.sample_uniform(1000)
    assert back.t.shape == ref.t.shape
    for field in ("t", "q", "qd", "qdd"):
        np.testing.assert_allclose(getattr(back, field), getattr(ref, field), rtol=1e-12, atol=0)
    np.testing.assert_array_equal(back.magnet, ref.magnet)
    # The magnet is on for part of the cycle and off for part of it.
    assert back.magnet.any() and not back.magnet.all()


def test_csv_header_metadata_and_last_time(traj, meta):
    text = to_csv(traj, 1000, meta)
    lines = text.splitlines()
    comments = [ln for ln in lines if ln.startswith("#")]
    body = [ln for ln in lines if not ln.startswith("#")]
    # The column names come first (numpy and pandas take the names from the first line),
    # then the comment lines, then the rows.
    assert lines[0].split(",") == list(CSV_COLUMNS)
    assert lines[1 : 1 + len(comments)] == comments
    assert body[0] == lines[0]
    assert len(body) - 1 == len(traj.sample_uniform(1000).t)
    parsed = {}
    for ln in comments:
        m = re.fullmatch(r"# ([A-Za-z_]+): (.*)", ln)
        assert m, ln
        parsed[m.group(1)] = json.loads(m.group(2))
    assert parsed["robot"] == meta["robot"]
    assert parsed["cell"] == meta["cell"]
    assert parsed["method"] == "seed"
    assert parsed["duration_s"] == traj.duration_s
    assert parsed["limits"]["velocity"] == meta["limits"]["velocity"]
    assert "events" not in parsed
    last_t = float(body[-1].split(",")[0])
    assert last_t == traj.duration_s
    assert float(body[1].split(",")[0]) == 0.0


def test_csv_units_cover_every_column(traj, meta):
    assert list(CSV_UNITS) == list(CSV_COLUMNS)
    assert meta["units"] == dict(CSV_UNITS)
    assert CSV_UNITS["q3"] == "m" and CSV_UNITS["qd3"] == "m/s" and CSV_UNITS["qdd3"] == "m/s^2"
    assert CSV_UNITS["q1"] == "rad" and CSV_UNITS["qd4"] == "rad/s"
    for text in (to_csv(traj, 50, meta), to_csv(traj, 50)):  # with and without metadata
        _, back = read_csv_with_metadata(text)
        assert back["units"] == dict(CSV_UNITS)


@pytest.mark.parametrize("with_meta", [True, False])
def test_csv_loads_in_numpy_with_named_columns(tmp_path, traj, meta, with_meta):
    path = tmp_path / "run.csv"
    path.write_text(to_csv(traj, 200, meta if with_meta else None), encoding="utf-8")
    a = np.genfromtxt(path, delimiter=",", names=True)
    assert a.dtype.names == CSV_COLUMNS
    ref = traj.sample_uniform(200)
    assert a.shape == ref.t.shape
    np.testing.assert_allclose(a["t"], ref.t, rtol=1e-12, atol=0)
    np.testing.assert_allclose(a["q3"], ref.q[:, 2], rtol=1e-12, atol=0)
    np.testing.assert_allclose(a["qdd2"], ref.qdd[:, 1], rtol=1e-12, atol=0)
    np.testing.assert_array_equal(a["magnet"] == 1, ref.magnet)


def test_read_csv_from_path_file_object_and_text(tmp_path, traj, meta):
    text = to_csv(traj, 100, meta)
    path = tmp_path / "run.csv"
    path.write_text(text, encoding="utf-8")
    ref = traj.sample_uniform(100)
    with open(path, encoding="utf-8") as f:
        from_file = read_csv_with_metadata(f)
    for samples, back in (
        read_csv_with_metadata(path),
        read_csv_with_metadata(str(path)),
        from_file,
        read_csv_with_metadata(text),
    ):
        np.testing.assert_allclose(samples.q, ref.q, rtol=1e-12, atol=0)
        np.testing.assert_array_equal(samples.magnet, ref.magnet)
        for key in ("robot", "method", "duration_s", "limits", "joint_names", "units"):
            assert back[key] == meta[key], key
    assert read_csv(path).t[-1] == traj.duration_s


def test_read_csv_errors_name_the_file(tmp_path, traj):
    wrong = tmp_path / "other.csv"
    wrong.write_text("a,b,c\n1,2,3\n", encoding="utf-8")
    with pytest.raises(ExportError, match=r"other\.csv.*not a scara-traj CSV"):
        read_csv(wrong)
    with pytest.raises(ExportError, match="missing.csv does not exist"):
        read_csv(tmp_path / "missing.csv")
    with pytest.raises(ExportError, match="folder|cannot be read"):
        read_csv(tmp_path)
    ragged = tmp_path / "ragged.csv"
    ragged.write_text(to_csv(traj, 20) + "1.0,2.0\n", encoding="utf-8")
    with pytest.raises(
        ExportError, match=r"ragged\.csv is not a scara-traj CSV: line \d+ is not 14 numbers"
    ):
        read_csv(ragged)
    binary = tmp_path / "bin.csv"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ExportError, match="bin.csv cannot be read"):
        read_csv(binary)
    with open(wrong, "rb") as f, pytest.raises(ExportError, match="text mode"):
        read_csv(f)  # type: ignore[arg-type]
    for err in (ExportError("x", "y"),):
        assert str(err) == "x y"


def test_csv_without_metadata_starts_with_header(traj):
    text = to_csv(traj, 200)
    assert text.splitlines()[0] == ",".join(CSV_COLUMNS)
    s = read_csv(text)
    assert s.t[-1] == traj.duration_s
    assert np.all(np.diff(s.t) > 0)
    assert np.max(np.diff(s.t)) <= 1 / 200 + 1e-12


def test_read_csv_rejects_other_headers():
    with pytest.raises(ExportError, match="not a scara-traj CSV"):
        read_csv("a,b,c\n1,2,3\n")
    with pytest.raises(ExportError, match="file name is empty"):
        read_csv("")
    with pytest.raises(ExportError, match="no t,q1"):
        read_csv("# only: 1\n\n")


@pytest.mark.parametrize("value", ["0.5", "7", "nan", "-1"])
def test_read_csv_refuses_a_magnet_that_is_not_0_or_1(tmp_path, traj, value):
    lines = to_csv(traj, 20).splitlines()
    cells = lines[3].split(",")  # the header, the units line, then samples 1, 2 ...
    cells[-1] = value
    lines[3] = ",".join(cells)
    text = "\n".join(lines) + "\n"
    path = tmp_path / "mag.csv"
    path.write_text(text, encoding="utf-8")
    want = f"line 4 (sample 2) has a magnet of '{value}': it must be 0 (off) or 1 (on)"
    with open(path, encoding="utf-8") as f:
        for source, name in ((path, str(path)), (text, "<CSV text>"), (f, str(path))):
            with pytest.raises(ExportError, match=re.escape(f"{name} {want}")):
                read_csv(source)


def test_read_csv_bounds_what_it_reads(tmp_path, traj, monkeypatch):
    import io

    from scara_traj.reading import MAX_LINE_CHARS, open_bounded

    long_line = "# " + "x" * MAX_LINE_CHARS + "\n"
    with pytest.raises(ExportError, match="line 2 is longer than 65,536 characters"):
        read_csv(io.StringIO(to_csv(traj, 20).replace("\n", "\n" + long_line, 1)))
    with pytest.raises(ExportError, match="is not a regular file"):
        read_csv("/dev/zero")
    monkeypatch.setattr("scara_traj.reading.MAX_SAMPLES", 5)
    with pytest.raises(ExportError, match="holds more than 5 samples"):
        read_csv(to_csv(traj, 20))
    path = tmp_path / "run.csv"
    path.write_text(to_csv(traj, 20), encoding="utf-8")
    with open_bounded(str(path)) as f:  # the reader takes an opened bounded file too
        assert f.head().startswith("t,q1")
        with pytest.raises(ExportError, match="holds more than 5 samples"):
            read_csv(f)


@pytest.mark.parametrize("rate", [0.0, math.nan, -5.0, math.inf])
def test_bad_rate_raises(traj, meta, rate):
    with pytest.raises(ParameterError):
        to_csv(traj, rate)
    with pytest.raises(ParameterError):
        to_json(traj, meta, rate)
    with pytest.raises(ParameterError):
        to_ros(traj, rate)
    with pytest.raises(ParameterError):
        to_ros_goal(traj, rate)


# --------------------------------------------------------------------------- JSON


def test_json_export(traj, meta, work, limits):
    doc = json.loads(to_json(traj, meta, 500))
    for key in ("robot", "cell", "method", "speed", "payload_kg", "limits", "events", "duration_s"):
        assert key in doc, key
    assert doc["robot"] == work.robot.name
    assert doc["cell"] == work.cell.name
    assert doc["method"] == "seed"
    assert doc["speed"] == limits.speed
    assert doc["payload_kg"] == limits.payload_kg
    assert doc["duration_s"] == traj.duration_s
    assert doc["joint_names"] == list(JOINT_NAMES)
    for key in ("position_min", "position_max", "velocity", "acceleration", "jerk", "effort"):
        assert len(doc["limits"][key]) == 4, key
    assert len(doc["events"]) == len(traj.events)
    assert [e["kind"] for e in doc["events"]] == [e.kind for e in traj.events]
    assert [e["time_s"] for e in doc["events"]] == [e.time_s for e in traj.events]
    s = doc["samples"]
    n = len(s["t"])
    assert n == len(traj.sample_uniform(500).t)
    assert len(s["q"]) == len(s["qd"]) == len(s["qdd"]) == len(s["magnet"]) == n
    assert all(len(row) == 4 for key in ("q", "qd", "qdd") for row in s[key])
    assert s["t"][0] == 0.0 and s["t"][-1] == traj.duration_s
    ref = traj.sample_uniform(500)
    np.testing.assert_allclose(np.array(s["q"]), ref.q, rtol=1e-12, atol=0)
    assert s["magnet"] == ref.magnet.tolist()


# --------------------------------------------------------------------------- ROS


# (1 kHz works too but yaml.safe_dump takes ~10 s for this 8 s cycle: kept out of the suite.)
@pytest.mark.parametrize("rate", [100.0, 37.0])
def test_ros_yaml(traj, rate):
    doc = yaml.safe_load(to_ros(traj, rate))
    assert doc["joint_names"] == ["J1", "J2", "J3", "J4"]
    pts = doc["points"]
    assert len(pts) == len(traj.sample_uniform(rate).t)
    times = []
    for p in pts:
        tfs = p["time_from_start"]
        assert isinstance(tfs["sec"], int) and isinstance(tfs["nanosec"], int)
        assert 0 <= tfs["nanosec"] < 1_000_000_000
        assert len(p["positions"]) == len(p["velocities"]) == len(p["accelerations"]) == 4
        times.append(tfs["sec"] + tfs["nanosec"] * 1e-9)
    assert times[0] == 0.0
    assert all(b > a for a, b in zip(times, times[1:], strict=False))
    assert abs(times[-1] - traj.duration_s) <= 1e-9
    ref = traj.sample_uniform(rate)
    np.testing.assert_allclose(np.array([p["positions"] for p in pts]), ref.q, rtol=1e-12)


def _seconds(d) -> float:
    assert isinstance(d["sec"], int) and isinstance(d["nanosec"], int)
    assert 0 <= d["nanosec"] < 1_000_000_000
    return d["sec"] + d["nanosec"] * 1e-9


def test_ros_yaml_magnet_events(traj):
    doc = yaml.safe_load(to_ros(traj, 20.0))
    events = doc["magnet_events"]
    assert len(events) == len(traj.events) > 0
    for got, ev in zip(events, traj.events, strict=True):
        assert abs(_seconds(got["time_from_start"]) - ev.time_s) <= 1e-9
        assert got["magnet_on"] is (ev.kind == "magnet_on")
        assert got["location"] == ev.location
    assert [e["magnet_on"] for e in events[:2]] == [True, False]


def test_magnet_switches_skip_held_events(traj):
    on, off = traj.events[0], traj.events[1]
    assert (on.kind, off.kind) == ("magnet_on", "magnet_off")
    held = Event(0.5 * (on.time_s + off.time_s), "magnet_held", on.location, 0.0)
    with_held = dataclasses.replace(traj, events=(on, held, off, *traj.events[2:]))
    switches = magnet_switches(with_held)
    assert switches == magnet_switches(traj)
    assert [(s.time_s, s.on, s.location) for s in switches] == [
        (e.time_s, e.kind == "magnet_on", e.location) for e in traj.events
    ]
    doc = yaml.safe_load(to_ros(with_held, 20.0))
    assert len(doc["magnet_events"]) == len(traj.events)


def test_ros_goal(traj):
    text = to_ros_goal(traj, 20.0, goal_time_tolerance_s=0.25)
    doc = yaml.safe_load(text)
    # Only fields of control_msgs/action/FollowJointTrajectory's goal.
    assert set(doc) == {"trajectory", "path_tolerance", "goal_tolerance", "goal_time_tolerance"}
    ros = yaml.safe_load(to_ros(traj, 20.0))
    del ros["magnet_events"]
    assert doc["trajectory"] == ros
    assert _seconds(doc["goal_time_tolerance"]) == pytest.approx(0.25, abs=1e-9)
    for key, ref in (
        ("goal_tolerance", GOAL_POSITION_TOLERANCE),
        ("path_tolerance", PATH_POSITION_TOLERANCE),
    ):
        tol = doc[key]
        assert [x["name"] for x in tol] == list(JOINT_NAMES)
        assert [x["position"] for x in tol] == list(ref)
        assert set(tol[0]) == {"name", "position", "velocity", "acceleration"}
    # The magnet events are comment lines, in order, with their times.
    lines = [ln for ln in text.splitlines() if ln.startswith("# magnet: ")]
    got = [json.loads(ln[len("# magnet: ") :]) for ln in lines]
    assert [(g["time_s"], g["magnet_on"], g["location"]) for g in got] == [
        (e.time_s, e.kind == "magnet_on", e.location) for e in traj.events
    ]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"goal_position_tolerance": (0.1, 0.1, 0.1)},
        {"path_position_tolerance": (0.1, -0.1, 0.1, 0.1)},
        {"goal_position_tolerance": (0.1, math.nan, 0.1, 0.1)},
        {"goal_time_tolerance_s": -1.0},
        {"goal_time_tolerance_s": math.inf},
    ],
)
def test_ros_goal_bad_tolerances(traj, kwargs):
    with pytest.raises(ParameterError, match="tolerance"):
        to_ros_goal(traj, 20.0, **kwargs)


def test_ros_empty_game_times_strictly_increasing(work, limits):
    game = time_cycle(work, (), "seed", limits).part("game")
    assert game.duration_s == 0.0
    try:
        doc = yaml.safe_load(to_ros(game))
    except ParameterError:
        return  # refusing to export an empty trajectory is fine too
    times = [
        p["time_from_start"]["sec"] + p["time_from_start"]["nanosec"] * 1e-9 for p in doc["points"]
    ]
    assert all(b > a for a, b in zip(times, times[1:], strict=False))
