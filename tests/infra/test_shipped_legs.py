"""The legs shipped with the package (scara_traj.timing.shipped): current, intact, used only
where the store has nothing, checked like any store entry, and enough for a first bench."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from scara_traj._version import __version__
from scara_traj.planner import make_leg, station_of
from scara_traj.timing import LegCache, LegStore, time_leg
from scara_traj.timing.shipped import (
    ENV_VAR,
    ShippedLegs,
    archive_path,
    enabled,
    pack,
    read_archive,
    shipped_legs,
)
from scara_traj.timing.store import FORMAT, payload_checksum, source_fingerprint
from scara_traj.timing.store_report import REPORT
from scara_traj.validation import limit_set, validate

REGENERATE = "run `python benchmarks/ship_legs.py` after a change to the timing code"


@pytest.fixture(scope="module")
def archive() -> ShippedLegs:
    return read_archive(archive_path())


@pytest.fixture(scope="module")
def reference_legs(work):
    """Legs bench asks for: carrying legs of (slot, circle) jobs, empty legs back."""
    p = {n: station_of(work, n) for n in ("s1,1", "s2,3", "c5", "c9")}
    return limit_set(work), (
        make_leg(p["s1,1"], p["c5"], src_down=True, dst_down=True, carrying=True),
        make_leg(p["s2,3"], p["c9"], src_down=True, dst_down=True, carrying=True),
    )


def test_the_archive_is_made_by_this_version_and_timing_code(archive) -> None:
    m = archive.manifest
    assert m["format"] == FORMAT, REGENERATE
    assert m["package"] == __version__, REGENERATE
    assert m["code"] == source_fingerprint(), REGENERATE
    assert m["entries"] == len(archive.entries) == sum(m["methods"].values())
    assert set(m["methods"]) == {"seed", "seed-scurve", "toppra", "ruckig", "ocp", "ocp-jerk"}


def test_every_entry_is_whole_and_keyed_by_its_header(archive) -> None:
    for key, data in archive.entries.items():
        head, _, body = data.partition(b"\n")
        header = json.loads(head)
        assert header["key"] == key and len(key) == 64
        assert header["checksum"] == payload_checksum(body)
        assert header["package"] == __version__ and header["format"] == FORMAT


def test_a_bench_leg_comes_from_the_archive_identical_to_timing_it(
    work, reference_legs, tmp_path
) -> None:
    limits, legs = reference_legs
    leg = next(g for g in legs if g.carrying)
    store = LegStore(tmp_path / "empty")
    got = store.load(leg, work, limits, "ruckig")
    assert got is not None and store.stats.hits == store.stats.shipped == 1
    assert not store.entry_files()  # the archive is read, never copied
    now = time_leg(leg, work, "ruckig", limits)
    assert got.to_dict() == now.to_dict()
    assert validate(got, work, limits).ok


def test_turned_off_or_not_asked_for_it_is_a_miss(work, reference_legs, tmp_path, monkeypatch):
    limits, legs = reference_legs
    leg = legs[0]
    off = LegStore(tmp_path / "a", use_shipped=False)
    assert off.load(leg, work, limits, "ruckig") is None and off.stats.misses == 1
    monkeypatch.setenv(ENV_VAR, "0")
    assert not enabled() and shipped_legs() is None
    env_off = LegStore(tmp_path / "b")
    assert env_off.load(leg, work, limits, "ruckig") is None and env_off.stats.misses == 1
    assert LegCache(work, "ruckig", limits, store=False).leg_store is None  # --no-cache


def test_the_store_folder_comes_first(work, reference_legs, tmp_path) -> None:
    limits, legs = reference_legs
    leg = next(g for g in legs if g.carrying)
    store = LegStore(tmp_path / "s")
    traj = time_leg(leg, work, "ruckig", limits)
    assert store.save(leg, work, limits, "ruckig", traj)
    assert store.load(leg, work, limits, "ruckig") is not None
    assert store.stats.hits == 1 and store.stats.shipped == 0


def test_a_tampered_shipped_entry_is_rejected_and_the_leg_timed(
    work, reference_legs, tmp_path, monkeypatch, archive
) -> None:
    """A shipped entry is checked as a stored one: a changed number fails its checksum."""
    import scara_traj.timing.store as store_mod

    limits, legs = reference_legs
    leg = next(g for g in legs if g.carrying)
    key = LegStore(tmp_path).key(leg, work, limits, "ruckig")
    head, _, body = archive.entries[key].partition(b"\n")
    bad = body.replace(b"0.", b"0.9", 1)
    assert bad != body
    fake = ShippedLegs(Path("fake.jsonl.xz"), archive.manifest, {key: head + b"\n" + bad})
    monkeypatch.setattr(store_mod, "shipped_legs", lambda: fake)
    before = REPORT.take()
    try:
        cache = LegCache(work, "ruckig", limits, store=tmp_path / "s")
        cache.leg(leg)
        assert cache.computed == 1 and cache.leg_store.stats.rejected == 1
        taken = REPORT.take()
        assert set(taken) == {"fake.jsonl.xz", str(tmp_path / "s")}
        assert set(taken["fake.jsonl.xz"].rejected) == {"corrupt"}
    finally:
        REPORT.merge(before)


def test_pack_round_trips_and_a_broken_archive_ships_nothing(tmp_path, archive) -> None:
    some = list(archive.entries.values())[:3]
    out = tmp_path / "legs.jsonl.xz"
    pack(some, {"format": FORMAT, "entries": 3}, out)
    again = read_archive(out)
    assert sorted(again.entries.values()) == sorted(some)
    out.write_bytes(b"not xz")
    with pytest.raises(ValueError, match="legs.jsonl.xz"):
        read_archive(out)


def test_bench_on_an_empty_store_times_no_leg(cli, tmp_path, monkeypatch) -> None:
    """The first run on a new machine: everything bench asks for is shipped."""
    store = tmp_path / "first"
    monkeypatch.setenv("SCARA_TRAJ_CACHE", str(store))
    code, out, err = cli("bench", "--methods", "ocp,ocp-jerk", "--json", tmp_path / "b.json")
    assert code == 0, err
    assert not LegStore(store).entry_files(), "bench timed legs the shipped archive lacks"
    assert "a first run" not in err
