"""The persistent leg store (scara_traj.timing.store) and the LegCache that reads and fills it.

The store's mechanics do not depend on the method, so most tests use a test-only method that
persists (ruckig's timing under another name, milliseconds a leg) instead of ipopt's.
"""

from __future__ import annotations

import json
import multiprocessing
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from scara_traj.cli import main
from scara_traj.planner import make_leg, station_of
from scara_traj.timing import (
    LegCache,
    LegStore,
    StoreError,
    TimingMethod,
    register,
    resolve_store,
    time_leg,
    unregister,
)
from scara_traj.timing.fill import fill_cache
from scara_traj.timing.ruckig_ import time_leg_ruckig
from scara_traj.timing.store import ENV_VAR, default_root, leg_key, user_cache_dir
from scara_traj.trajectory import PathSegment, PolySegment, Trajectory
from scara_traj.validation import limit_set, validate

STORED = "toy-stored"


def _stored_time_leg(leg, work, limits, context):
    """ruckig's timing, labelled with the test method's name."""
    return replace(time_leg_ruckig(leg, work, limits, context), method=STORED)


@pytest.fixture(scope="module", autouse=True)
def stored_method():
    entry = register(
        TimingMethod(STORED, _stored_time_leg, True, "seed-scurve", "test-only", persist=True)
    )
    yield entry
    unregister(STORED)


@pytest.fixture(scope="module")
def limits(work):
    return limit_set(work)


@pytest.fixture(scope="module")
def legs(work):
    p = {n: station_of(work, n) for n in ("s1,1", "s2,3", "c5", "c1", "c9")}
    return (
        make_leg(p["s1,1"], p["c5"], src_down=True, dst_down=True, carrying=True),
        make_leg(p["c5"], p["s2,3"], src_down=True, dst_down=True, carrying=False),
        make_leg(p["c9"], p["c1"], src_down=True, dst_down=True, carrying=False),
        make_leg(p["c1"], p["c1"], src_down=True, dst_down=False, carrying=False),
    )


def _arrays(traj):
    out = []
    for seg in traj.segments:
        if isinstance(seg, PolySegment):
            out += [seg.breaks, seg.coeffs]
        else:
            out += [seg.grid, seg.sd, seg.times, seg.sdd]
    return out


def assert_identical(a, b):
    """Bit for bit: every array, every info, event and place."""
    assert type(a.segments) is type(b.segments) and len(a.segments) == len(b.segments)
    for x, y in zip(_arrays(a), _arrays(b), strict=True):
        assert x.dtype == y.dtype and np.array_equal(x, y)
    assert a.info == b.info and a.events == b.events and a.places == b.places
    assert a.method == b.method and a.jerk_limited == b.jerk_limited
    assert a.duration_s == b.duration_s


def _fill(work, limits, legs, root):
    cache = LegCache(work, STORED, limits, store=root)
    return cache, [cache.leg(leg) for leg in legs]


# --------------------------------------------------------------------------- served from the store


def test_second_run_is_served_from_the_store_bit_identical(work, limits, legs, tmp_path):
    first, timed = _fill(work, limits, legs, tmp_path)
    assert first.computed == len(legs)
    assert first.leg_store.stats.writes == len(legs) and first.leg_store.stats.hits == 0
    assert len(list(tmp_path.glob("*/*.json"))) == len(legs)
    second, again = _fill(work, limits, legs, tmp_path)
    assert second.computed == 0
    assert second.leg_store.stats.hits == len(legs) and second.leg_store.stats.writes == 0
    for a, b in zip(timed, again, strict=True):
        assert_identical(a, b)


def test_the_key_changes_with_what_the_timing_depends_on(work, limits, legs, tmp_path):
    leg = legs[0]
    key = leg_key(leg, work, limits, STORED)
    assert key == leg_key(leg, work, limit_set(work), STORED)  # same values, same key
    assert len(key) == 64 and int(key, 16) >= 0
    others = {
        leg_key(legs[1], work, limits, STORED),
        leg_key(leg, work, limit_set(work, 0.5), STORED),
        leg_key(leg, work, limit_set(work, 1.0, 0.5), STORED),
        leg_key(leg, work, limits, "ocp"),
        leg_key(replace(leg, carrying=False), work, limits, STORED),
    }
    assert key not in others and len(others) == 5
    _fill(work, limits, [leg], tmp_path)
    slower = LegCache(work, STORED, limit_set(work, 0.5), store=tmp_path)
    slower.leg(leg)
    assert slower.computed == 1 and slower.leg_store.stats.misses == 1


def test_the_key_changes_with_the_timing_code(work, limits, legs, monkeypatch):
    from scara_traj.timing import store as store_mod

    assert store_mod.context_material(work, limits, STORED)["code"] == (
        store_mod.source_fingerprint()
    )
    key = leg_key(legs[0], work, limits, STORED)
    monkeypatch.setattr(store_mod, "source_fingerprint", lambda: "0" * 64)
    assert leg_key(legs[0], work, limits, STORED) != key
    assert LegStore(Path("unused")).key(legs[0], work, limits, STORED) != key


def test_methods_that_do_not_persist_never_touch_the_store(work, limits, legs, tmp_path):
    volatile = "toy-volatile"
    register(TimingMethod(volatile, _stored_time_leg, True, "seed-scurve", "test-only"))
    try:
        cache = LegCache(work, volatile, limits, store=tmp_path)
        assert cache.leg_store is None
        cache.leg(legs[0])
        assert not any(tmp_path.iterdir())
    finally:
        unregister(volatile)


# --------------------------------------------------------------------------- never trusted blindly


def _entry(work, limits, leg, root) -> Path:
    return LegStore(root).path(leg_key(leg, work, limits, STORED))


def _recomputed(work, limits, leg, root):
    cache = LegCache(work, STORED, limits, store=root)
    traj = cache.leg(leg)
    return cache, traj


def test_a_truncated_entry_is_recomputed_and_overwritten(work, limits, legs, tmp_path):
    _, (timed,) = _fill(work, limits, legs[:1], tmp_path)
    path = _entry(work, limits, legs[0], tmp_path)
    text = path.read_text()
    path.write_text(text[: len(text) // 2])
    cache, traj = _recomputed(work, limits, legs[0], tmp_path)
    assert cache.computed == 1 and cache.leg_store.stats.rejected == 1
    assert_identical(traj, timed)
    assert path.read_text() == text  # overwritten by a whole entry
    again, _ = _recomputed(work, limits, legs[0], tmp_path)
    assert again.computed == 0 and again.leg_store.stats.hits == 1


def test_a_tampered_value_fails_the_checksum(work, limits, legs, tmp_path):
    _, (timed,) = _fill(work, limits, legs[:1], tmp_path)
    path = _entry(work, limits, legs[0], tmp_path)
    header, payload = (json.loads(line) for line in path.read_text().splitlines())
    payload["segments"][0]["coeffs"][-1][1][0] += 1e-12  # valid JSON, and a trajectory
    # ... that validates: only the checksum tells
    assert validate(Trajectory.from_dict(payload), work, limits).ok
    path.write_text(f"{json.dumps(header)}\n{json.dumps(payload)}\n")
    cache, traj = _recomputed(work, limits, legs[0], tmp_path)
    assert cache.computed == 1 and cache.leg_store.stats.rejected == 1
    assert_identical(traj, timed)


def test_a_hit_checks_the_entry_not_the_limits_again(work, limits, legs, tmp_path, monkeypatch):
    """A leg is validated once, by its timing, before it is stored: a store hit checks the
    entry's integrity (header, checksum, shapes, leg) and runs no dense validation."""
    import scara_traj.validation as validation
    import scara_traj.validation.validator as validator

    _, timed = _fill(work, limits, legs[:2], tmp_path)

    def refuse(*_args, **_kwargs):
        raise AssertionError("a store hit validated its trajectory again")

    monkeypatch.setattr(validation, "validate", refuse)
    monkeypatch.setattr(validator, "validate", refuse)
    cache = LegCache(work, STORED, limits, store=tmp_path)
    assert cache.missing(legs[:2]) == []
    assert cache.computed == 0 and cache.leg_store.stats.hits == 2
    for leg, traj in zip(legs[:2], timed, strict=True):
        assert_identical(cache.leg(leg), traj)


def test_a_foreign_entry_is_ignored(work, limits, legs, tmp_path):
    """Another leg's entry under this leg's name: its header names another key."""
    _fill(work, limits, legs[:2], tmp_path)
    mine, other = _entry(work, limits, legs[0], tmp_path), _entry(work, limits, legs[1], tmp_path)
    mine.write_text(other.read_text())
    cache, traj = _recomputed(work, limits, legs[0], tmp_path)
    assert cache.computed == 1 and cache.leg_store.stats.rejected == 1
    assert traj.info[0].src == legs[0].src.name


@pytest.mark.parametrize(
    "text", ["", "not json", "[]\n[]", '{"format": 1}\n{}', "\n\n", "\xff\n\xfe"]
)
def test_garbage_is_a_miss_not_an_error(work, limits, legs, tmp_path, text):
    _fill(work, limits, legs[:1], tmp_path)
    _entry(work, limits, legs[0], tmp_path).write_text(text)
    cache, _ = _recomputed(work, limits, legs[0], tmp_path)
    assert cache.computed == 1 and cache.leg_store.stats.rejected == 1


def test_an_unwritable_store_only_costs_the_recomputation(work, limits, legs, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    cache, traj = _recomputed(work, limits, legs[0], blocker / "store")
    assert traj.method == STORED and cache.leg_store.stats.write_errors == 1


# --------------------------------------------------------------------------- concurrent writers


def _writer(root: str, rounds: int) -> None:
    from scara_traj.cell import Workcell
    from scara_traj.config import load_cell, load_robot
    from scara_traj.data import bundled_path

    work = Workcell.build(
        load_robot(bundled_path("cobra_s350.yaml")), load_cell(bundled_path("tictactoe.yaml"))
    )
    limits = limit_set(work)
    leg = make_leg(
        station_of(work, "s1,1"),
        station_of(work, "c5"),
        src_down=True,
        dst_down=True,
        carrying=True,
    )
    traj = _stored_time_leg(leg, work, limits, None)
    store = LegStore(Path(root))
    for _ in range(rounds):
        assert store.save(leg, work, limits, STORED, traj)


@pytest.mark.skipif(sys.platform == "win32", reason="needs the fork start method")
def test_two_concurrent_writers_leave_a_valid_entry(work, limits, legs, tmp_path):
    ctx = multiprocessing.get_context("fork")
    procs = [ctx.Process(target=_writer, args=(str(tmp_path), 40)) for _ in range(2)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
    assert [p.exitcode for p in procs] == [0, 0]
    assert [p.name for p in tmp_path.rglob("*") if p.is_file()] == [
        f"{leg_key(legs[0], work, limits, STORED)}.json"
    ]  # one entry, no temporary file left
    cache, _ = _recomputed(work, limits, legs[0], tmp_path)
    assert cache.computed == 0 and cache.leg_store.stats.hits == 1


@pytest.mark.skipif(sys.platform == "win32", reason="needs the fork start method")
def test_prefill_in_worker_processes_equals_timing_here(work, limits, legs, tmp_path):
    cache = LegCache(work, STORED, limits, store=tmp_path)
    assert fill_cache(cache, legs, workers=2) == len(legs)
    assert fill_cache(cache, legs, workers=2) == 0  # all in memory now
    assert len(list(tmp_path.glob("*/*.json"))) == len(legs)  # stored by the workers
    here = LegCache(work, STORED, limits, store=False)
    for leg in legs:
        assert_identical(cache.leg(leg), here.leg(leg))
    assert cache.computed == len(legs)  # the workers' legs, none timed again here
    loaded = LegCache(work, STORED, limits, store=tmp_path)
    assert fill_cache(loaded, legs, workers=2) == 0 and loaded.leg_store.stats.hits == len(legs)


# --------------------------------------------------------------------------- payloads


def test_payload_round_trip_of_a_toppra_path(work, limits, legs):
    traj = time_leg(legs[0], work, "toppra", limits)
    assert any(isinstance(s, PathSegment) for s in traj.segments)
    back = Trajectory.from_dict(json.loads(json.dumps(traj.to_dict())))
    assert_identical(traj, back)
    t = np.linspace(0.0, traj.duration_s, 301)
    a, b = traj.sample(t), back.sample(t)
    for name in ("q", "qd", "qdd", "qddd"):
        assert np.array_equal(getattr(a, name), getattr(b, name))


def test_a_trajectory_of_unknown_segments_is_not_stored(work, limits, legs, tmp_path):
    class Other:
        duration_s = 1.0

    traj = _stored_time_leg(legs[0], work, limits, None)
    odd = replace(traj, segments=(Other(),) * len(traj.segments))
    assert odd.to_dict() is None
    assert not LegStore(tmp_path).save(legs[0], work, limits, STORED, odd)


# --------------------------------------------------------------------------- where it lives


def test_where_the_store_lives(tmp_path, monkeypatch):
    monkeypatch.setenv(ENV_VAR, str(tmp_path / "mine"))
    assert default_root() == tmp_path / "mine"
    assert resolve_store(True).root == tmp_path / "mine"
    assert resolve_store(False) is None and resolve_store(None) is None
    assert resolve_store(tmp_path).root == tmp_path
    if sys.platform.startswith("linux"):
        env = {"XDG_CACHE_HOME": str(tmp_path / "xdg")}
        assert default_root(env) == tmp_path / "xdg" / "scara-traj"
        relative = user_cache_dir({"XDG_CACHE_HOME": "rel"})  # not absolute: ignored
        assert relative == Path.home() / ".cache" / "scara-traj"
        assert user_cache_dir({}) == Path.home() / ".cache" / "scara-traj"


def test_a_store_on_a_file_is_refused(tmp_path):
    path = tmp_path / "f"
    path.write_text("")
    with pytest.raises(StoreError, match="not a folder"):
        LegStore(path)


def test_cli_cache_on_a_file_exits_2(tmp_path, cli):
    path = tmp_path / "f"
    path.write_text("")
    code, _, err = cli(
        "export", "--moves", "5", "-o", str(tmp_path / "x.csv"), "--cache", str(path)
    )
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "not a folder" in lines[0]


def test_cli_cache_and_no_cache_exclude_each_other(tmp_path, cli):
    args = ["export", "--moves", "5", "-o", str(tmp_path / "x.csv")]
    code, _, err = cli(*args, "--cache", str(tmp_path), "--no-cache")
    assert code == 2
    assert "not allowed with" in err


# --------------------------------------------------------------------------- said, once


def _export(tmp_path: Path, *argv: str) -> tuple[int, str]:
    """``scara-traj [argv…] export`` of a short game with the test method: exit code, CSV."""
    out = tmp_path / "game.csv"
    moves = ["--moves", "5 1 9", "--method", STORED, "-o", str(out)]
    pre = [a for a in argv if a == "-q"]
    code = main([*pre, "export", *moves, *(a for a in argv if a != "-q")])
    return code, out.read_text() if code == 0 else ""


def _store_lines(err: str) -> list[str]:
    """The leg store's end-of-command report lines (not the fill's progress and note)."""
    return [line for line in err.splitlines() if line.startswith("scara-traj: leg store")]


@pytest.fixture
def reference_csv(tmp_path_factory) -> str:
    """The game's CSV timed without any store."""
    code, text = _export(tmp_path_factory.mktemp("reference"), "--no-cache")
    assert code == 0
    return text


@pytest.mark.slow
def test_cli_says_once_that_the_store_cannot_be_written(tmp_path, capsys, reference_csv):
    """The store's folder cannot be made (its parent is a file; chmod does not stop root):
    one line at the end, written by the CLI although the legs were timed, and their writes
    failed, in worker processes; nothing under -q; the results unchanged."""
    blocker = tmp_path / "file"
    blocker.write_text("")
    store = blocker / "store"
    capsys.readouterr()
    code, text = _export(tmp_path, "--cache", str(store))
    assert code == 0 and text == reference_csv
    assert _store_lines(capsys.readouterr().err) == [
        f"scara-traj: leg store: {store} cannot be written (NotADirectoryError): legs are not "
        "kept, every run recomputes them"
    ]
    code, text = _export(tmp_path, "-q", "--cache", str(store))
    assert code == 0 and text == reference_csv
    assert capsys.readouterr().err == ""


def test_cli_says_once_that_the_disk_is_full(tmp_path, capsys, monkeypatch, reference_csv):
    import errno
    import os

    from scara_traj.timing import store as store_mod

    def full(path, text):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(store_mod, "_write_atomic", full)  # the forked workers' too
    capsys.readouterr()
    code, text = _export(tmp_path, "--cache", str(tmp_path / "store"))
    assert code == 0 and text == reference_csv
    assert _store_lines(capsys.readouterr().err) == [
        f"scara-traj: leg store: {tmp_path / 'store'} cannot be written (OSError: "
        f"{os.strerror(errno.ENOSPC)}): legs are not kept, every run recomputes them"
    ]
    assert not list((tmp_path / "store").glob("*/*.json"))


def _make_foreign(path: Path, other: Path) -> None:
    """Put the entry ``other`` (another leg's, whole and consistent) under ``path``'s name."""
    path.write_text(other.read_text())


def _tamper(root: Path) -> list[Path]:
    """One entry truncated, another replaced by a third one's (foreign)."""
    entries = sorted(root.glob("*/*.json"))
    truncated = entries[0]
    text = truncated.read_text()
    truncated.write_text(text[: len(text) // 2])
    _make_foreign(entries[1], entries[2])
    return entries[:3]


@pytest.mark.slow
def test_cli_says_once_how_many_entries_it_rejected(tmp_path, capsys, work, limits, reference_csv):
    """Two tampered entries: rejected by this process and again by the worker that
    recomputes each, counted once each, in one line; the entries are overwritten (the next
    run says nothing) and the results unchanged; nothing under -q."""
    store = tmp_path / "store"
    assert _export(tmp_path, "--cache", str(store)) == (0, reference_csv)
    assert _store_lines(capsys.readouterr().err) == []
    tampered = _tamper(store)
    code, text = _export(tmp_path, "--cache", str(store))
    assert code == 0 and text == reference_csv
    assert _store_lines(capsys.readouterr().err) == [
        "scara-traj: leg store: 2 entries rejected (1 corrupt, 1 foreign) and recomputed"
    ]
    assert _export(tmp_path, "--cache", str(store)) == (0, reference_csv)
    assert _store_lines(capsys.readouterr().err) == []  # overwritten by whole, valid entries
    _make_foreign(tampered[1], tampered[2])
    assert _export(tmp_path, "-q", "--cache", str(store)) == (0, reference_csv)
    assert capsys.readouterr().err == ""


def test_the_report_counts_what_worker_processes_met(work, limits, legs, tmp_path):
    """prefill's workers write (and fail to write) the legs they time: their counts come back
    to this process's report; an entry rejected here and in a worker counts once."""
    from scara_traj.progress import report_lines, reset_reports
    from scara_traj.timing.store_report import REPORT

    blocker = tmp_path / "file"
    blocker.write_text("")
    reset_reports()
    cache = LegCache(work, STORED, limits, store=blocker / "store")
    assert fill_cache(cache, legs, workers=2) == len(legs)
    assert cache.leg_store.stats.write_errors == 0  # every write failed in a worker
    assert report_lines() == [
        f"leg store: {blocker / 'store'} cannot be written (NotADirectoryError): legs are not "
        "kept, every run recomputes them"
    ]
    reset_reports()
    _fill(work, limits, legs, tmp_path / "good")
    entry = _entry(work, limits, legs[0], tmp_path / "good")
    entry.write_text("not json")
    reset_reports()
    again = LegCache(work, STORED, limits, store=tmp_path / "good")
    assert fill_cache(again, legs, workers=2) == 1  # the rejected leg, timed by a worker
    assert again.leg_store.stats.rejected == 1 and REPORT.entries_rejected() == 1
    assert report_lines() == ["leg store: 1 entry rejected (corrupt) and recomputed"]
    reset_reports()
    assert report_lines() == []
