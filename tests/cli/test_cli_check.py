"""``scara-traj check FILE``: any trajectory file against the validator's rules.

Every export (CSV and JSON, every built-in method) checks valid; hand-broken files get exit 1
naming the broken rule, joint and time, or exit 2 with one line when they are not trajectory
files; metadata is used unless overridden; a file another tool wrote (no metadata) is checked
with the defaults (docs/errors.md, "Checking a trajectory file").
"""

from __future__ import annotations

import itertools
import json
import math
import os
import re
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from cli_run import run_cli

from scara_traj.cell import Workcell
from scara_traj.check import MAX_STEP_S, read_trajectory_file, sampled_jerk
from scara_traj.config import load_cell, load_robot
from scara_traj.cycle import time_cycle
from scara_traj.data import bundled_path
from scara_traj.export import CSV_COLUMNS, metadata, to_csv, to_json
from scara_traj.kinematics import forward
from scara_traj.reading import read_csv_with_metadata
from scara_traj.trajectory import Samples
from scara_traj.validation import limit_set

METHODS = ("seed", "seed-scurve", "toppra", "ruckig")
"""The built-in timing methods (docs/timing.md)."""
MOVES = (5, 1)
LINE = re.compile(
    r"^(?P<rule>[a-z-]+) (?P<joint>J[1-4]|-) t=(?P<t>-?[0-9.]+) s value=(?P<value>\S+) "
    r"bound=(?P<bound>\S+) .+$"
)
DOC = Path(__file__).resolve().parents[2] / "docs" / "errors.md"


@pytest.fixture(scope="module")
def work() -> Workcell:
    return Workcell.build(
        load_robot(bundled_path("cobra_s350.yaml")), load_cell(bundled_path("tictactoe.yaml"))
    )


@pytest.fixture(scope="module")
def exports(work) -> dict[str, tuple[object, dict]]:
    """method → (trajectory of the game and its sort, its metadata), timed once."""
    limits = limit_set(work, 1.0)
    out = {}
    for method in METHODS:
        traj = time_cycle(work, MOVES, method, limits).part("both")
        out[method] = (traj, metadata(traj, work, limits))
    return out


def _check(*args: str) -> tuple[int, list[str], str]:
    """``scara-traj check ARGS`` (:func:`run_cli`): exit code, stdout lines, stderr."""
    code, out, err = run_cli("check", *args)
    return code, out.splitlines(), err


def _violations(lines: list[str]) -> list[dict]:
    """The parsed violation lines (every line but the summary must be one)."""
    assert lines and lines[-1].startswith("invalid: "), lines
    parsed = []
    for line in lines[:-1]:
        if line.startswith("... and "):
            continue
        m = LINE.match(line)
        assert m, line
        parsed.append(m.groupdict())
    return parsed


def write_csv(path: Path, s: Samples, meta: dict | None = None) -> Path:
    """A CSV in the toolkit's columns, written here (not by :func:`to_csv`)."""
    lines = [",".join(CSV_COLUMNS)]
    lines += [f"# {k}: {json.dumps(v)}" for k, v in (meta or {}).items() if k != "events"]
    data = np.column_stack([s.t, s.q, s.qd, s.qdd])
    lines += [
        ",".join(map(repr, map(float, row))) + f",{int(m)}"
        for row, m in zip(data, s.magnet, strict=True)
    ]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _samples(exports, method: str, rate_hz: float = 1000.0) -> tuple[Samples, dict]:
    traj, meta = exports[method]
    s = traj.sample_uniform(rate_hz)
    copy = Samples(*(np.array(getattr(s, f)) for f in Samples.__dataclass_fields__))
    return copy, meta


def _tool(work, s: Samples) -> np.ndarray:
    return forward(work.robot.geometry, s.q)


# --------------------------------------------------------------------------- valid files


@pytest.mark.parametrize("fmt", ["csv", "json"])
@pytest.mark.parametrize("method", METHODS)
def test_every_export_checks_valid(tmp_path, exports, method, fmt) -> None:
    traj, meta = exports[method]
    path = tmp_path / f"run.{fmt}"
    text = to_csv(traj, 1000.0, meta) if fmt == "csv" else to_json(traj, meta, 1000.0)
    path.write_text(text, encoding="utf-8")
    code, lines, err = _check(path)
    assert (code, err) == (0, ""), lines
    n = len(traj.sample_uniform(1000.0).t)
    jerk = "checked" if method in ("seed-scurve", "ruckig") else "not checked"
    assert lines == [
        f"valid: {n} samples, {traj.duration_s:.4f} s, method {method} (jerk {jerk}), speed 1, "
        "payload 0.02 kg, robot cobra_s350, cell tictactoe"
    ]
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]  # check writes nothing


def test_the_cli_export_checks_valid(tmp_path) -> None:
    out = tmp_path / "game.csv"
    assert run_cli("export", "--method", "ruckig", "--moves", "5", "-o", str(out)).code == 0
    code, lines, _ = _check(out)
    assert code == 0 and lines[0].startswith("valid: ") and "method ruckig" in lines[0]


def test_a_coarse_file_is_valid_at_its_samples_with_a_note(tmp_path, exports) -> None:
    """At 200 Hz every sample-based rule still holds (their bounds scale with the step): exit 0,
    a note names the step and the summary, last, says "at its samples", coarser than 1 kHz."""
    traj, meta = exports["toppra"]
    path = tmp_path / "coarse.csv"
    path.write_text(to_csv(traj, 200.0, meta), encoding="utf-8")
    code, lines, _ = _check(path)
    assert code == 0 and len(lines) == 2
    assert lines[1].startswith("valid at its samples: ")
    step = float(np.diff(read_trajectory_file(path).samples.t).max())
    assert 0.004 < step <= 0.005 and step > MAX_STEP_S
    assert lines[0].startswith(f"note: steps up to {step * 1e3:.4g} ms, coarser than the 1 kHz")


def test_a_coarse_file_still_breaks_its_rules(tmp_path, exports) -> None:
    """A coarse file is checked like any other: a raised velocity is a violation (exit 1)."""
    traj, meta = exports["seed"]
    s = to_csv(traj, 200.0, meta).splitlines()
    path = tmp_path / "coarse_bad.csv"
    rows = [i for i, line in enumerate(s) if line and line[0].isdigit()]
    cells = s[rows[len(rows) // 2]].split(",")
    cells[5] = repr(float(cells[5]) + 50.0)  # qd1 far over J1's velocity bound
    s[rows[len(rows) // 2]] = ",".join(cells)
    path.write_text("\n".join(s) + "\n", encoding="utf-8")
    code, lines, _ = _check(path)
    assert code == 1 and any(v["rule"] == "velocity" for v in _violations(lines))


def test_a_file_shifted_in_time_reports_its_own_times(tmp_path, exports) -> None:
    s, meta = _samples(exports, "seed")
    s = Samples(s.t + 10.0, s.q, s.qd, s.qdd, s.qddd, s.magnet)
    assert _check(write_csv(tmp_path / "late.csv", s, meta))[0] == 0
    i = len(s.t) // 2
    s.qd[i, 0] = 3 * 6.7  # over J1's velocity bound
    code, lines, _ = _check(write_csv(tmp_path / "late_bad.csv", s, meta))
    assert code == 1
    hit = [v for v in _violations(lines) if v["rule"] == "velocity"]
    assert hit and float(hit[0]["t"]) == pytest.approx(s.t[i], abs=1e-6)


# --------------------------------------------------------------------------- broken files


def test_a_velocity_spike_breaks_consistency(tmp_path, work, exports) -> None:
    """Half J1's bound on one row in a rest: inside every bound, but the positions around it
    do not move — the file's columns disagree at that row."""
    s, meta = _samples(exports, "toppra")
    rest = np.flatnonzero(np.all(s.qd == 0.0, axis=1))
    i = int(rest[len(rest) // 2])
    s.qd[i, 0] = 0.5 * work.robot.limits.velocity[0]
    code, lines, _ = _check(write_csv(tmp_path / "spike.csv", s, meta))
    assert code == 1
    found = _violations(lines)
    assert {v["rule"] for v in found} <= {"consistency", "magnet-rest"}, found
    hit = [v for v in found if v["rule"] == "consistency"]
    assert {v["joint"] for v in hit} == {"J1"}  # position against velocity, and velocity
    # against acceleration
    assert float(hit[0]["t"]) == pytest.approx(s.t[i], abs=1e-6)


def test_a_j3_position_step_breaks_consistency(tmp_path, work, exports) -> None:
    s, meta = _samples(exports, "ruckig")
    rest = np.flatnonzero(np.all(s.qd == 0.0, axis=1))
    k = int(rest[len(rest) // 3])
    s.q[k:, 2] += 0.002  # 2 mm of the quill from row k on
    code, lines, _ = _check(write_csv(tmp_path / "step.csv", s, meta))
    assert code == 1
    hit = [v for v in _violations(lines) if v["rule"] == "consistency" and v["joint"] == "J3"]
    assert len(hit) == 1 and float(hit[0]["t"]) == pytest.approx(s.t[k], abs=1e-6)
    assert float(hit[0]["value"]) == pytest.approx(0.002, rel=1e-3)


def test_a_magnet_switching_mid_air_breaks_the_magnet_rules(tmp_path, work, exports) -> None:
    s, meta = _samples(exports, "seed")
    z = _tool(work, s)[:, 2]
    moving = np.abs(s.qd[:, 0]) > 0.3 * work.robot.limits.velocity[0]
    up = z > work.cell.clear_z_m - 1e-9
    i = int(np.flatnonzero(moving & up & ~s.magnet)[0])
    s.magnet[i : i + 20] = True
    code, lines, _ = _check(write_csv(tmp_path / "air.csv", s, meta))
    assert code == 1
    found = _violations(lines)
    assert {"magnet-position", "magnet-rest"} <= {v["rule"] for v in found}
    times = {round(float(v["t"]), 6) for v in found if v["rule"] == "magnet-rest"}
    assert round(float(s.t[i]), 6) in times


def test_an_over_speed_row_breaks_velocity(tmp_path, work, exports) -> None:
    s, meta = _samples(exports, "toppra")
    i = len(s.t) // 2
    v_max = work.robot.limits.velocity[1]
    s.qd[i, 1] = 1.5 * v_max
    code, lines, _ = _check(write_csv(tmp_path / "fast.csv", s, meta))
    assert code == 1
    hit = [v for v in _violations(lines) if v["rule"] == "velocity"]
    assert [v["joint"] for v in hit] == ["J2"]
    assert float(hit[0]["value"]) == pytest.approx(1.5 * v_max, rel=1e-5)
    assert float(hit[0]["bound"]) == pytest.approx(v_max, rel=1e-5)
    assert float(hit[0]["t"]) == pytest.approx(s.t[i], abs=1e-6)


def test_half_speed_on_a_full_speed_file_flags_velocity(tmp_path, exports) -> None:
    traj, meta = exports["toppra"]
    path = tmp_path / "full.csv"
    path.write_text(to_csv(traj, 1000.0, meta), encoding="utf-8")
    code, lines, _ = _check(path, "--speed", "0.5")
    assert code == 1 and "speed 0.5" in lines[-1]
    rules = {v["rule"] for v in _violations(lines)}
    assert "velocity" in rules and "acceleration" in rules


def test_a_heavier_payload_flags_torque(tmp_path, exports) -> None:
    traj, meta = exports["seed"]
    path = tmp_path / "seed.json"
    path.write_text(to_json(traj, meta, 1000.0), encoding="utf-8")
    code, lines, _ = _check(path, "--payload", "5")
    assert code == 1
    assert {v["rule"] for v in _violations(lines)} >= {"torque"}


def test_jerk_is_checked_for_jerk_limited_files_only(tmp_path, work, exports) -> None:
    """A ruckig file with its J1 acceleration raised by a tenth of its bound for 5 rows of a
    rest: twice the jerk bound between two rows, which a jerk-limited method breaks; without
    jerk no rule sees it (velocity against acceleration allows 2 A h)."""
    s, meta = _samples(exports, "ruckig")
    rest = np.all(s.qd == 0.0, axis=1)
    runs = [i for i in range(len(rest) - 7) if rest[i : i + 7].all()]
    i = runs[len(runs) // 2] + 1
    bump = 0.1 * work.robot.limits.acceleration[0]
    s.qdd[i : i + 5, 0] += bump
    path = write_csv(tmp_path / "jerky.csv", s, meta)
    code, lines, _ = _check(path)
    assert code == 1
    hit = [v for v in _violations(lines) if v["rule"] == "jerk"]
    assert [v["joint"] for v in hit] == ["J1"]
    h = s.t[i] - s.t[i - 1]
    assert abs(float(hit[0]["value"])) == pytest.approx(bump / h, rel=1e-4)
    assert sampled_jerk(s.t, s.qdd)[i - 1, 0] == pytest.approx(bump / h)
    code, lines, _ = _check(path, "--no-jerk")
    assert code == 0 and "(jerk not checked)" in lines[0], lines


def test_max_violations_cuts_the_list(tmp_path, exports) -> None:
    traj, meta = exports["toppra"]
    path = tmp_path / "full.csv"
    path.write_text(to_csv(traj, 1000.0, meta), encoding="utf-8")
    code, lines, _ = _check(path, "--speed", "0.5", "--max-violations", "2")
    assert code == 1 and len(lines) == 4
    total = int(re.match(r"invalid: (\d+) violation", lines[-1]).group(1))
    assert total > 2 and lines[2] == f"... and {total - 2} more violation(s)"


# --------------------------------------------------------------------------- unreadable files


def _one_error_line(code: int, lines: list[str], err: str) -> str:
    assert code == 2 and lines == [], lines
    assert err.endswith("\n") and err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith("scara-traj: error: ")
    return err.removeprefix("scara-traj: error: ").rstrip("\n")


@pytest.fixture(scope="module")
def good_csv(exports) -> str:
    traj, meta = exports["seed"]
    return to_csv(traj, 1000.0, meta)


def _data_line(text: str, k: int) -> int:
    """Index of the k-th data line of a CSV's lines (0: the first row after the header)."""
    lines = text.splitlines()
    rows = [i for i, ln in enumerate(lines) if ln and not ln.startswith("#")][1:]
    return rows[k]


def _edit(text: str, k: int, new: str) -> str:
    lines = text.splitlines()
    lines[_data_line(text, k)] = new
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    ("case", "pattern"),
    [
        (
            "truncated",
            r"^bad\.csv is not a scara-traj CSV: line \d+ is not 14 numbers \(got '[0-9.]+,",
        ),
        ("text", r"^bad\.csv is not a scara-traj CSV: line 16 is not 14 numbers \(got '0\.00"),
        ("columns", r"^bad\.csv is not a scara-traj CSV: line 1 must be the column names t,q1,"),
        ("empty", r"^bad\.csv is empty$"),
        ("blank", r"^bad\.csv is empty$"),
        ("nan", r"^bad\.csv sample 4 has a qd that is not a finite number$"),
        ("backwards", r"^bad\.csv sample 3 has t=0\.0 s, before the previous sample's t=0\.0009"),
        ("header only", r"^bad\.csv holds 0 sample\(s\): a trajectory needs at least 2$"),
        ("latin1", r"^bad\.csv cannot be read \(UnicodeDecodeError\)$"),
    ],
)
def test_a_file_that_is_not_a_trajectory_is_exit_2(
    tmp_path, monkeypatch, good_csv, case, pattern
) -> None:
    monkeypatch.chdir(tmp_path)
    text = good_csv
    if case == "truncated":
        last = text.splitlines()[-1]
        text = text[: text.rindex(last)] + last[: len(last) // 2] + "\n"
    elif case == "text":
        row = text.splitlines()[_data_line(text, 5)].split(",")
        row[6] = "abc"
        text = _edit(text, 5, ",".join(row))
    elif case == "columns":
        text = text.replace(",qdd4,magnet", ",magnet", 1)
    elif case == "empty":
        text = ""
    elif case == "blank":
        text = "\n  \n"
    elif case == "nan":
        row = text.splitlines()[_data_line(text, 3)].split(",")
        row[6] = "nan"
        text = _edit(text, 3, ",".join(row))
    elif case == "backwards":
        row = text.splitlines()[_data_line(text, 2)].split(",")
        row[0] = "0.0"
        text = _edit(text, 2, ",".join(row))
    elif case == "header only":
        text = "\n".join(ln for ln in text.splitlines() if ln.startswith(("t,", "#"))) + "\n"
    if case == "latin1":
        Path("bad.csv").write_bytes(good_csv.encode() + "é\n".encode("latin-1"))
    else:
        Path("bad.csv").write_text(text, encoding="utf-8")
    msg = _one_error_line(*_check("bad.csv"))
    assert re.match(pattern, msg), msg
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv"]


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        ("[1, 2]", "x.json is JSON but not an object with a samples key"),
        (
            '{"method": "seed"}',
            "x.json has no samples object (of t, q, qd, qdd, magnet)",
        ),
        ('{"samples": {"t": [0, 1]}}', "x.json has no samples.q"),
        (
            '{"samples": {"t": [0, 1], "q": [[0, 0, 0, 0]], "qd": [], "qdd": [], "magnet": []}}',
            "x.json has samples.q that are not n rows of 4 values for the n = 2 times",
        ),
        (
            '{"samples": {"t": [0, "x"], "q": [], "qd": [], "qdd": [], "magnet": []}}',
            "x.json has samples.t that are not all numbers",
        ),
        (
            '{"samples": {"t": [0, 1], "q": [[0, 0, 0, 0], [0, 0, 0, 0]], "qd": [[0, 0, 0, 0], '
            '[0, 0, 0, 0]], "qdd": [[0, 0, 0, 0], [0, 0, 0, 0]], "magnet": [0, 2]}}',
            "x.json has samples.magnet that are not all true/false (or 0/1)",
        ),
        (
            '{"samples": {"t": [0, NaN], "q": [[0, 0, 0, 0], [0, 0, 0, 0]], "qd": [[0, 0, 0, 0], '
            '[0, 0, 0, 0]], "qdd": [[0, 0, 0, 0], [0, 0, 0, 0]], "magnet": [false, true]}}',
            "x.json sample 2 has a t that is not a finite number",
        ),
        (
            "{",
            "x.json is not valid JSON (Expecting property name enclosed in double quotes: "
            "line 1 column 2 (char 1))",
        ),
    ],
)
def test_a_bad_json_file_is_exit_2(tmp_path, monkeypatch, doc, message) -> None:
    monkeypatch.chdir(tmp_path)
    Path("x.json").write_text(doc, encoding="utf-8")
    assert _one_error_line(*_check("x.json")) == message


def test_missing_file_and_bad_metadata_are_exit_2(tmp_path, monkeypatch, exports) -> None:
    monkeypatch.chdir(tmp_path)
    assert _one_error_line(*_check("nope.csv")) == "nope.csv does not exist"
    s, meta = _samples(exports, "seed")
    write_csv(Path("mine.csv"), s, {**meta, "robot": "my_scara"})
    assert _one_error_line(*_check("mine.csv")) == (
        "mine.csv names robot 'my_scara', which is not a bundled config: give --robot FILE"
    )
    assert _check("mine.csv", "--robot", "cobra_s350")[0] == 0
    write_csv(Path("speed.csv"), s, {**meta, "speed": "fast"})
    assert _one_error_line(*_check("speed.csv")) == (
        "speed.csv has a metadata speed that is not a number: 'fast'"
    )
    write_csv(Path("slow.csv"), s, {**meta, "speed": 0.001})
    assert _one_error_line(*_check("slow.csv")) == "speed factor must be in 0.01..1 (got 0.001)"
    msg = _one_error_line(*_check("slow.csv", "--max-violations", "0"))
    assert msg == "check: argument --max-violations: '0' must be >= 1"


# --------------------------------------------------------------------------- other tools


def _another_tool(work) -> Samples:
    """A rest-to-rest J1/J2 swing above c5 at clearance height, a quintic in time, sampled
    at 2 kHz with its exact derivatives: nothing of the toolkit made it."""
    q0 = np.array(work.q_clear["c5"])
    dq = np.array([0.4, -0.3, 0.0, 0.5])
    T = 1.0
    t = np.linspace(0.0, T, 2001)
    u = t / T
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    sd = (30 * u**2 - 60 * u**3 + 30 * u**4) / T
    sdd = (60 * u - 180 * u**2 + 120 * u**3) / T**2
    return Samples(
        t,
        q0 + np.outer(s, dq),
        np.outer(sd, dq),
        np.outer(sdd, dq),
        np.zeros((len(t), 4)),
        np.zeros(len(t), dtype=bool),
    )


def test_a_file_from_another_tool_is_checked_with_the_defaults(tmp_path, work) -> None:
    s = _another_tool(work)
    path = tmp_path / "other.csv"
    data = np.column_stack([s.t, s.q, s.qd, s.qdd, s.magnet.astype(int)])
    np.savetxt(path, data, delimiter=",", header=",".join(CSV_COLUMNS), comments="")
    code, lines, _ = _check(path)
    assert code == 0, lines
    assert lines == [
        "valid: 2001 samples, 1.0000 s, method unknown (jerk not checked), speed 1, payload "
        "0.02 kg, robot cobra_s350, cell tictactoe"
    ]
    # Its velocity column 5 % too high: the positions no longer follow it.
    data[:, 5:9] *= 1.05
    np.savetxt(path, data, delimiter=",", header=",".join(CSV_COLUMNS), comments="")
    code, lines, _ = _check(path)
    assert code == 1
    found = _violations(lines)
    assert {(v["rule"], v["joint"]) for v in found} >= {
        ("consistency", "J1"),
        ("consistency", "J2"),
    }


def test_a_json_file_from_another_tool(tmp_path, work) -> None:
    s = _another_tool(work)
    doc = {
        "samples": {
            "t": s.t.tolist(),
            "q": s.q.tolist(),
            "qd": s.qd.tolist(),
            "qdd": s.qdd.tolist(),
            "magnet": [0] * len(s.t),
        }
    }
    path = tmp_path / "other.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    assert read_trajectory_file(path).meta == {}
    code, lines, _ = _check(path, "--jerk")
    assert code == 0 and "(jerk checked)" in lines[0]
    code, lines, _ = _check(path, "--speed", "0.1")
    assert code == 1
    assert "velocity" in {v["rule"] for v in _violations(lines)}


def test_a_pawn_carried_from_the_first_sample(tmp_path, exports) -> None:
    """A file cut to start while carrying: the first switch is a magnet_off."""
    s, meta = _samples(exports, "seed")
    on = np.flatnonzero(s.magnet)
    i = int(on[len(on) // 4])
    while not s.magnet[i]:
        i += 1
    cut = Samples(*(getattr(s, f)[i:] for f in Samples.__dataclass_fields__))
    code, lines, _ = _check(write_csv(tmp_path / "cut.csv", cut, meta))
    assert code == 0, lines


# --------------------------------------------------------------------------- bounded reading


@pytest.mark.parametrize("value", ["0.5", "7", "-1", "2", "nan", "inf", "1e-9"])
def test_a_magnet_that_is_not_0_or_1_is_exit_2(tmp_path, monkeypatch, good_csv, value) -> None:
    """As the JSON reader refuses a magnet that is not true/false (or 0/1), so does the CSV one:
    the file, the line, the sample and the value named."""
    monkeypatch.chdir(tmp_path)
    row = good_csv.splitlines()[_data_line(good_csv, 2)].split(",")
    row[-1] = value
    Path("bad.csv").write_text(_edit(good_csv, 2, ",".join(row)), encoding="utf-8")
    msg = _one_error_line(*_check("bad.csv"))
    line = _data_line(good_csv, 2) + 1
    want = f"bad.csv line {line} (sample 3) has a magnet of {value!r}: it must be 0 (off) or 1 (on)"
    assert msg == want
    samples, _ = read_csv_with_metadata(good_csv)
    doc = {
        "samples": {
            "t": samples.t.tolist(),
            "q": samples.q.tolist(),
            "qd": samples.qd.tolist(),
            "qdd": samples.qdd.tolist(),
            "magnet": [float(m) for m in samples.magnet],
        }
    }
    doc["samples"]["magnet"][2] = float(value)
    Path("bad.json").write_text(json.dumps(doc), encoding="utf-8")
    msg = _one_error_line(*_check("bad.json"))
    assert msg == "bad.json has samples.magnet that are not all true/false (or 0/1)"


@pytest.mark.parametrize("value", ["0", "1", "0.0", "1.0", "1e0", "-0"])
def test_a_magnet_of_0_or_1_in_any_spelling_is_read(tmp_path, capsys, good_csv, value) -> None:
    text = good_csv
    for k in range(3):
        row = text.splitlines()[_data_line(text, k)].split(",")
        row[-1] = value
        text = _edit(text, k, ",".join(row))
    path = tmp_path / "ok.csv"
    path.write_text(text, encoding="utf-8")
    assert read_trajectory_file(path).samples.magnet[0] == (float(value) == 1.0)


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/null", "/dev/urandom"])
def test_a_device_is_refused_unread(device) -> None:
    if not os.path.exists(device):
        pytest.skip(f"no {device}")
    msg = _one_error_line(*_check(device))
    assert msg == f"{device} is not a regular file (a character device): give a CSV or JSON file"


def test_dev_zero_under_a_memory_limit_is_one_line_not_a_memory_error(tmp_path) -> None:
    """``ulimit -v 2000000; scara-traj check /dev/zero`` was a MemoryError traceback."""
    import resource

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (2_000_000 * 1024, 2_000_000 * 1024))

    run = subprocess.run(
        [sys.executable, "-m", "scara_traj", "check", "/dev/zero"],
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=limit,
        cwd=tmp_path,
    )
    assert run.returncode == 2 and run.stdout == "", run
    assert run.stderr == (
        "scara-traj: error: /dev/zero is not a regular file (a character device): give a CSV "
        "or JSON file\n"
    )
    assert list(tmp_path.iterdir()) == []


def test_a_file_over_the_byte_cap_is_refused_from_its_size(tmp_path) -> None:
    from scara_traj.budget import MAX_FILE_BYTES, MAX_FILE_BYTES_PER_SAMPLE, MAX_SAMPLES

    assert MAX_FILE_BYTES == MAX_SAMPLES * MAX_FILE_BYTES_PER_SAMPLE
    path = tmp_path / "big.csv"
    with open(path, "wb") as f:  # sparse: no disk used, and nothing of it may be read
        f.truncate(MAX_FILE_BYTES + 1_000_000)
    msg = _one_error_line(*_check(path))
    assert msg == (
        f"{path} is 1,025 MB, over the 1,024 MB a trajectory file may have (the sample "
        "budget: 2,000,000 samples of at most 512 bytes)"
    )


def test_rows_over_the_sample_budget_are_refused_as_read(tmp_path, monkeypatch, good_csv) -> None:
    monkeypatch.setattr("scara_traj.reading.MAX_SAMPLES", 100)
    path = tmp_path / "long.csv"
    path.write_text(good_csv, encoding="utf-8")
    first = _data_line(good_csv, 0) + 1
    msg = _one_error_line(*_check(path))
    assert msg == (
        f"{path} holds more than 100 samples, over the sample budget (line {first + 100} is "
        "sample 101)"
    )


def test_a_csv_is_read_a_line_at_a_time(tmp_path, good_csv) -> None:
    """The text is never held whole: the peak is about the samples' arrays (it was 6.7 times
    the file's size)."""
    import tracemalloc

    lines = good_csv.splitlines()
    head = [ln for ln in lines if ln.startswith(("t,", "#"))]
    rows = [ln.split(",") for ln in lines if ln and not ln.startswith(("t,", "#"))]
    body = [",".join([repr(i * 1e-3), *rows[i % len(rows)][1:]]) for i in range(20_000)]
    path = tmp_path / "mem.csv"
    path.write_text("\n".join(head + body) + "\n", encoding="utf-8")
    tracemalloc.start()
    try:
        read_trajectory_file(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 2 * path.stat().st_size, (peak, path.stat().st_size)


def _feed_fifo(path: Path, chunks) -> threading.Thread:
    """A writer thread feeding a named pipe until the chunks end or the reader leaves."""

    def write() -> None:
        try:
            with open(path, "wb") as f:
                for chunk in chunks:
                    f.write(chunk)
        except BrokenPipeError:
            pass

    thread = threading.Thread(target=write, daemon=True)
    thread.start()
    return thread


def _endless(chunk: bytes):
    while True:
        yield chunk


@pytest.mark.parametrize(
    ("feed", "samples", "cap_bytes", "message"),
    [
        ("zeros", 1000, 10**6, "is not a scara-traj CSV: line 1 is longer than 65,536 bytes"),
        (
            "newlines",
            1000,
            10**7,
            "is not a scara-traj CSV: more than 1,000 of its first 1,001 lines are blank, "
            "comments or the header",
        ),
        (
            "comments",
            10**6,
            10**6,
            "holds more than the 1 MB a trajectory file may have (the sample budget: "
            "1,000,000 samples of at most 512 bytes)",
        ),
    ],
)
def test_an_endless_pipe_is_refused_as_read(
    tmp_path, monkeypatch, good_csv, feed, samples, cap_bytes, message
) -> None:
    """A pipe (``<(cmd)``, ``/dev/stdin``) is read, but no further than the budget allows:
    ``<(cat /dev/zero)``, ``<(yes "")``, endless comments (budgets lowered to be quick)."""
    monkeypatch.setattr("scara_traj.reading.MAX_SAMPLES", samples)
    monkeypatch.setattr("scara_traj.reading.MAX_FILE_BYTES", cap_bytes)
    path = tmp_path / "pipe"
    os.mkfifo(path)
    header = good_csv.split("\n", 1)[0].encode() + b"\n"
    chunks = {
        "zeros": _endless(b"\0" * 65536),
        "newlines": _endless(b"\n" * 65536),
        "comments": itertools.chain([header], _endless(b"# a comment line\n" * 1000)),
    }[feed]
    thread = _feed_fifo(path, chunks)
    msg = _one_error_line(*_check(path))
    thread.join(timeout=10)
    assert msg == f"{path} {message}"


def test_a_finite_pipe_is_checked_like_its_file(tmp_path, good_csv) -> None:
    path = tmp_path / "pipe"
    os.mkfifo(path)
    thread = _feed_fifo(path, [good_csv.encode()])
    code, lines, err = _check(path)
    thread.join(timeout=10)
    file = tmp_path / "same.csv"
    file.write_text(good_csv, encoding="utf-8")
    assert (code, err) == (0, "")
    assert lines == _check(file)[1]


# --------------------------------------------------------------------------- the page


DOCUMENTED = (
    "nope.csv does not exist",
    "bad.csv is empty",
    "bad.csv sample 4 has a qd that is not a finite number",
    "x.json has no samples.q",
    "mine.csv names robot 'my_scara', which is not a bundled config: give --robot FILE",
    "/dev/zero is not a regular file (a character device): give a CSV or JSON file",
    "x.json has samples.magnet that are not all true/false (or 0/1)",
)
"""Messages of docs/errors.md's check section, each reproduced by a test above."""


def test_the_check_section_is_documented() -> None:
    text = DOC.read_text(encoding="utf-8")
    assert "## Checking a trajectory file (`check`)" in text
    section = text.split("## Checking a trajectory file (`check`)")[1].split("\n## ")[0]
    for message in DOCUMENTED:
        assert f"`{message}`" in section, message
    for rule in ("at its samples", "consistency", "magnet-position", "magnet-rest"):
        assert rule in section


@pytest.mark.parametrize("fmt", ["ros", "ros-goal", "rosbag"])
@pytest.mark.parametrize(
    ("method", "rate"), [("seed", "100"), pytest.param("toppra", "1000", marks=pytest.mark.deep)]
)
def test_the_ros_exports_are_checked_like_the_csv(cli, tmp_path, fmt, method, rate) -> None:
    """``check`` reads the ROS YAML, the FollowJointTrajectory goal and the rosbag of an
    export (their metadata included) and finds them valid as it finds the CSV of the same run."""
    common = ["--method", method, "--moves", "5 1 9 3 7", "--rate", rate]
    target = tmp_path / ("bag" if fmt == "rosbag" else "r.yaml")
    assert cli("export", *common, "-o", tmp_path / "r.csv").code == 0
    assert cli("export", *common, "--format", fmt, "-o", target).code == 0
    code, csv_out, _ = cli("check", tmp_path / "r.csv")
    assert code == 0
    code, out, err = cli("check", target)
    assert code == 0, out + err
    assert out.splitlines()[-1] == csv_out.splitlines()[-1]  # the same verdict, samples, method


def test_a_folder_that_is_not_a_rosbag_is_one_line(cli, tmp_path) -> None:
    (tmp_path / "x").mkdir()
    code, out, err = cli("check", tmp_path / "x")
    assert code == 2 and not out and "is a folder but not a rosbag" in err
    (tmp_path / "x" / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    code, out, err = cli("check", tmp_path / "x")
    assert code == 2 and not out and err.count("\n") == 1 and "rosbag" in err


def test_a_ros_file_that_is_not_a_trajectory_is_one_line(cli, tmp_path) -> None:
    for text in ("points: []\n", "[1, 2]\n", "a: [\n", "points:\n- {positions: [0, 0, 0, 0]}\n"):
        (tmp_path / "bad.yaml").write_text(text)
        code, out, err = cli("check", tmp_path / "bad.yaml")
        assert code == 2 and err.count("\n") == 1 and "bad.yaml" in err, (text, err)


def test_a_turned_custom_cell_is_found_without_cell(cli, tmp_path) -> None:
    """The export records the cell's file and hash: ``check`` finds a 15°-turned cell itself,
    and refuses (one line, exit 2) when that file changed or is gone rather than guess."""
    cell = tmp_path / "turned.yaml"
    assert cli("config", "write", "tictactoe", "-o", cell).code == 0
    cell.write_text(cell.read_text().replace("yaw_rad: 0.0}", f"yaw_rad: {math.radians(15)}}}"))
    moves = ["--moves", "5 1 9 3 7", "--method", "toppra"]
    assert cli("export", *moves, "--cell", cell, "-o", tmp_path / "t.csv").code == 0
    code, out, err = cli("check", tmp_path / "t.csv")
    assert code == 0 and out.startswith("valid: "), out + err
    cell.write_text(cell.read_text().replace("yaw_rad: 0.26", "yaw_rad: 0.3"))
    code, out, err = cli("check", tmp_path / "t.csv")
    assert code == 2 and "has changed since: give --cell FILE" in err and err.count("\n") == 1
    cell.unlink()
    code, out, err = cli("check", tmp_path / "t.csv")
    assert code == 2 and "which is gone: give --cell FILE" in err and not out


def test_a_violation_names_the_csv_line_of_its_sample(cli, tmp_path) -> None:
    """A CSV row made too fast is named by its line in the file (header and ``#`` lines
    counted), as well as by its time."""
    good = tmp_path / "g.csv"
    assert (
        cli("export", "--method", "seed", "--moves", "5 1 9", "--rate", "100", "-o", good).code == 0
    )
    lines = good.read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if line[:1].isdigit()) + 120  # a data row
    cells = lines[k].split(",")
    cells[5] = str(float(cells[5]) + 50.0)  # qd1 far over its bound
    lines[k] = ",".join(cells)
    bad = tmp_path / "b.csv"
    bad.write_text("\n".join(lines) + "\n")
    code, out, _ = cli("check", bad)
    assert code == 1
    first = out.splitlines()[0]
    assert first.startswith("velocity J1 t=") and first.endswith(f"(line {k + 1})"), first
    assert f"t={float(cells[0]):.6f} s" in first
