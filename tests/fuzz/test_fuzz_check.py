"""Fuzzing ``scara-traj check``: mutated exports and random bytes.

A valid export (CSV or JSON) is mutated — a cell replaced by junk, lines deleted, duplicated,
swapped or inserted, the text truncated, the header changed, JSON keys dropped or retyped — or
replaced by random bytes. ``check`` must exit 0 or 1 with its summary line last, or 2 with one
stderr line; never a traceback, and never a file written beside the input.
"""

from __future__ import annotations

import contextlib
import json
import tempfile
from pathlib import Path

import pytest
from cli_run import CliResult, run_cli
from hyp import examples
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from scara_traj.cell import Workcell
from scara_traj.config import load_cell, load_robot
from scara_traj.cycle import time_cycle
from scara_traj.data import bundled_path
from scara_traj.export import metadata, to_csv, to_json
from scara_traj.validation import limit_set

JUNK = ["", " ", "nan", "inf", "-inf", "1e999", "-0", "1e-300", "1e300", "abc", "☃", "0x10", "1,2"]
FUZZ = settings(
    max_examples=examples(60),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def _export(fmt: str) -> str:
    work = Workcell.build(
        load_robot(bundled_path("cobra_s350.yaml")), load_cell(bundled_path("tictactoe.yaml"))
    )
    limits = limit_set(work, 1.0)
    traj = time_cycle(work, (5,), "ruckig", limits).part("game")
    meta = metadata(traj, work, limits)
    return to_csv(traj, 1000.0, meta) if fmt == "csv" else to_json(traj, meta, 1000.0)


TEXTS = {fmt: _export(fmt) for fmt in ("csv", "json")}


@st.composite
def mutated_csv(draw: st.DrawFn) -> str:
    lines = TEXTS["csv"].splitlines()
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["cell", "delete", "duplicate", "swap", "insert", "truncate"]))
        i = draw(st.integers(0, len(lines) - 1))
        event(f"csv {op}")
        if op == "cell":
            cells = lines[i].split(",")
            cells[draw(st.integers(0, len(cells) - 1))] = draw(st.sampled_from(JUNK))
            lines[i] = ",".join(cells)
        elif op == "delete" and len(lines) > 1:
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "insert":
            lines.insert(i, draw(st.text(max_size=40)))
        elif op == "truncate":
            text = "\n".join(lines)
            return text[: draw(st.integers(0, len(text)))]
    return "\n".join(lines) + "\n"


@st.composite
def mutated_json(draw: st.DrawFn) -> str:
    doc = json.loads(TEXTS["json"])
    samples = doc["samples"]
    op = draw(st.sampled_from(["drop", "retype", "shorten", "junk", "top"]))
    key = draw(st.sampled_from(["t", "q", "qd", "qdd", "magnet"]))
    event(f"json {op}")
    if op == "drop":
        del samples[key]
    elif op == "retype":
        samples[key] = draw(st.sampled_from([None, "x", 1, {"a": 1}, [[1, 2]], [None]]))
    elif op == "shorten":
        samples[key] = samples[key][: draw(st.integers(0, len(samples[key])))]
    elif op == "junk":
        i = draw(st.integers(0, len(samples[key]) - 1))
        value = draw(st.sampled_from([None, "1", True, 1e308, -1e308, [0, 0]]))
        if isinstance(samples[key][i], list):
            samples[key][i][draw(st.integers(0, 3))] = value
        else:
            samples[key][i] = value
    else:
        doc = draw(st.sampled_from([[], 1, "x", None, {"samples": []}]))
    return json.dumps(doc)


def _run_check(name: str, content: bytes) -> CliResult:
    """``scara-traj check NAME`` (:func:`run_cli`) on ``content`` alone in a fresh folder."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / name).write_bytes(content)
        with contextlib.chdir(folder):
            result = run_cli("check", name)
        assert sorted(p.name for p in folder.iterdir()) == [name]  # nothing written beside it
    return result


def _assert_clean(code: int, out: str, err: str) -> None:
    assert code in (0, 1, 2), (code, out, err)
    assert "Traceback" not in err + out
    event(f"exit {code}")
    if code == 2:
        assert out == "" and err.startswith("scara-traj: error: ") and err.count("\n") == 1, err
    else:
        assert err == "", err
        last = out.splitlines()[-1]
        assert last.startswith(
            ("valid: ", "valid at its samples: ") if code == 0 else "invalid: "
        ), out


@FUZZ
@given(mutated_csv())
def test_a_mutated_csv_is_checked_or_refused_in_one_line(text: str) -> None:
    _assert_clean(*_run_check("run.csv", text.encode("utf-8")))


@FUZZ
@given(mutated_json())
def test_a_mutated_json_is_checked_or_refused_in_one_line(text: str) -> None:
    _assert_clean(*_run_check("run.json", text.encode("utf-8")))


@settings(FUZZ, max_examples=examples(40))
@given(st.binary(max_size=200), st.sampled_from(["x.csv", "x.json", "x"]))
def test_random_bytes_are_refused_in_one_line(content: bytes, name: str) -> None:
    code, out, err = _run_check(name, content)
    _assert_clean(code, out, err)
    assert code == 2


@pytest.mark.parametrize("fmt", ["csv", "json"])
def test_the_unmutated_export_is_valid(fmt: str) -> None:
    code, out, err = _run_check(f"run.{fmt}", TEXTS[fmt].encode())
    assert code == 0 and out.startswith("valid: "), out + err


@settings(FUZZ, max_examples=examples(40))
@given(
    st.floats(allow_nan=True, allow_infinity=True).filter(lambda v: v not in (0.0, 1.0)),
    st.integers(0, 10**6),
)
def test_a_magnet_that_is_not_0_or_1_is_refused_in_csv_as_in_json(value: float, k: int) -> None:
    """Any magnet value but 0 and 1, in any row: the CSV reader refuses it as the JSON one
    does (it was read as on above 0.5)."""
    lines = TEXTS["csv"].splitlines()
    rows = [i for i, line in enumerate(lines) if line[:1].isdigit()]
    i = rows[k % len(rows)]
    lines[i] = lines[i].rsplit(",", 1)[0] + f",{value!r}"
    code, out, err = _run_check("run.csv", ("\n".join(lines) + "\n").encode())
    _assert_clean(code, out, err)
    assert code == 2
    assert f"run.csv line {i + 1} (sample {rows.index(i) + 1}) has a magnet of " in err, err
    doc = json.loads(TEXTS["json"])
    doc["samples"]["magnet"][rows.index(i)] = value
    code, out, err = _run_check("run.json", json.dumps(doc).encode())
    _assert_clean(code, out, err)
    assert "run.json has samples.magnet that are not all true/false (or 0/1)" in err, err
