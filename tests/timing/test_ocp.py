"""``ocp`` and ``ocp-jerk`` (scara_traj.bound.ocp): the minimum-time collocation motion as a
timing method — valid by an independent check, within 1 % of the bound, never slower than the
warm start (toppra, ruckig), and reachable from every CLI command that takes ``--method``."""

from __future__ import annotations

import json
import random
from dataclasses import replace

import numpy as np
import pytest
from independent import assert_valid

import scara_traj.bound.ocp as ocp_mod
from scara_traj.bound import minimum_time_bound
from scara_traj.bound.ocp import collocated
from scara_traj.errors import InfeasibleError
from scara_traj.planner import make_leg, station_of
from scara_traj.timing import LegCache, get_method, time_leg
from scara_traj.timing.common import leg_trajectory
from scara_traj.trajectory import PolySegment
from scara_traj.validation import limit_set, validate

WARM = {"ocp": "toppra", "ocp-jerk": "ruckig"}
SEED = 20240707


@pytest.fixture(scope="module")
def limits(work):
    return limit_set(work)


def sample_legs(work, n: int, seed: int = SEED):
    """``n`` seeded legs of the cell: carrying slot → circle, empty circle → slot and circle →
    circle, in turn."""
    rng = random.Random(seed)
    circles = [f"c{i}" for i in range(1, 10)]
    slots = [f"s{p},{k}" for p in (1, 2) for k in range(1, work.cell.slots_per_player + 1)]
    legs = []
    for i in range(n):
        kind = i % 3
        if kind == 0:
            a, b, carrying = rng.choice(slots), rng.choice(circles), True
        elif kind == 1:
            a, b, carrying = rng.choice(circles), rng.choice(slots), False
        else:
            a, b = rng.sample(circles, 2)
            carrying = False
        legs.append(
            make_leg(
                station_of(work, a),
                station_of(work, b),
                src_down=True,
                dst_down=True,
                carrying=carrying,
            )
        )
    return legs


def check_leg(work, limits, leg, method):
    """One ocp leg against the independent check, its bound and its warm start."""
    entry = get_method(method)
    traj = time_leg(leg, work, method, limits)
    warm = time_leg(leg, work, WARM[method], limits)
    assert traj.method == method and traj.jerk_limited is entry.jerk_limited
    assert_valid(traj, work, limits)
    assert traj.duration_s <= warm.duration_s  # never slower than its warm start
    bound = minimum_time_bound(leg, work, limits, jerk=entry.jerk_limited)
    assert traj.duration_s <= 1.01 * bound.duration_s, (leg.label, traj.duration_s, bound)
    for info in traj.info:
        assert (info.src, info.dst, info.carrying) == (leg.src.name, leg.dst.name, leg.carrying)
        assert info.is_leg
    return traj, warm, bound


@pytest.mark.parametrize("method", ["ocp", "ocp-jerk"])
def test_one_carrying_leg(work, limits, method):
    (leg,) = sample_legs(work, 1)
    traj, warm, _ = check_leg(work, limits, leg, method)
    # The collocated motion itself: one exact polynomial segment per phase.
    assert traj.duration_s < warm.duration_s
    assert all(isinstance(s, PolySegment) for s in traj.segments)
    assert [i.kind for i in traj.info] == list(leg.kinds)
    assert [e.kind for e in traj.events] == ["magnet_on", "magnet_off"]


@pytest.mark.slow
@pytest.mark.parametrize("method", ["ocp", "ocp-jerk"])
def test_seeded_sample_of_legs(work, limits, method):
    gains = []
    for leg in sample_legs(work, 6, seed=SEED + 1):
        traj, warm, bound = check_leg(work, limits, leg, method)
        gains.append(warm.duration_s / traj.duration_s)
    assert min(gains) >= 1.0 and max(gains) > 1.02  # it beats its warm start somewhere


def test_a_pure_vertical_depart_is_the_exact_one_dimensional_optimum(work, limits):
    """J3 alone, rest to rest: the stop-and-go trapezoid (S-curve) is time-optimal, and the
    collocation on its grid cannot beat it; ocp keeps the faster one."""
    c = station_of(work, "c1")
    leg = make_leg(c, c, src_down=True, dst_down=False, carrying=False)
    for method, base in (("ocp", "seed"), ("ocp-jerk", "seed-scurve")):
        traj = time_leg(leg, work, method, limits)
        assert traj.method == method
        assert traj.duration_s == pytest.approx(time_leg(leg, work, base, limits).duration_s)
        assert_valid(traj, work, limits)


def test_slowed_down_only_as_validation_requires(work, limits):
    """Where the raw collocated motion breaks torque or retention between knots, the kept
    slow-down is no larger than validate_solution's (bisected back towards 1)."""
    from scara_traj.bound import build_bound_problem, solve_bound, start_from, validate_solution
    from scara_traj.bound.ocp import OCP_NODES, WARM_PUSHES, exact_slow_down, solver_options

    leg = make_leg(
        station_of(work, "s1,3"),
        station_of(work, "c4"),
        src_down=True,
        dst_down=True,
        carrying=True,
    )
    warm = time_leg(leg, work, "ruckig", limits)
    problem = build_bound_problem(leg, work, limits, True, OCP_NODES[True])
    solution = solve_bound(
        problem, [start_from(warm, p) for p in WARM_PUSHES], options=solver_options(True)
    )
    checked = validate_solution(solution, method="ocp-jerk")
    traj = collocated(leg, work, limits, True, "ocp-jerk", warm)
    assert traj is not None
    assert_valid(traj, work, limits)
    assert solution.duration_s <= traj.duration_s <= checked.trajectory.duration_s
    if not checked.raw_valid:
        assert traj.duration_s < checked.trajectory.duration_s
        # the exact factor: one validation, and tight (halfway back to the raw is invalid)
        raw = solution.trajectory("ocp-jerk")
        exact = exact_slow_down(leg, raw, work, limits, "ocp-jerk", True)
        assert exact is not None and exact.duration_s == traj.duration_s
        assert_valid(exact, work, limits)
        factor = (raw.duration_s / exact.duration_s + 1.0) / 2
        kinds = [i.kind for i in raw.info]
        faster = [s.time_scaled(factor) for s in raw.segments]
        assert not validate(leg_trajectory(leg, faster, kinds, "ocp-jerk", True), work, limits).ok


@pytest.mark.parametrize("method", ["ocp", "ocp-jerk"])
def test_solver_failure_falls_back_to_the_warm_start(work, limits, method, monkeypatch):
    def fail(problem, restarts, max_iter=0, options=None):
        raise InfeasibleError("ipopt: Maximum_Iterations_Exceeded")

    monkeypatch.setattr(ocp_mod, "solve_bound", fail)
    (leg,) = sample_legs(work, 1)
    traj = time_leg(leg, work, method, limits)
    warm = time_leg(leg, work, WARM[method], limits)
    assert traj.method == method
    assert traj.duration_s == warm.duration_s
    assert [i.kind for i in traj.info] == [i.kind for i in warm.info]


@pytest.mark.slow
def test_an_infeasible_leg_is_infeasible_error(work, limits):
    """Gravity alone over the J3 force limit: no timing exists, and ocp says so."""
    effort = np.array(limits.joints.effort)
    effort[2] = 1e-3  # [N]: J3 cannot even hold the quill up
    weak = replace(limits, joints=replace(limits.joints, effort=effort))
    (leg,) = sample_legs(work, 1)
    with pytest.raises(InfeasibleError):
        time_leg(leg, work, "ocp", weak)


# --------------------------------------------------------------------------- CLI


@pytest.mark.slow
def test_cli_export_plot_animate_take_ocp(tmp_path, cli):
    cache = tmp_path / "cache"
    common = ["--moves", "5 1", "--policy", "seed", "--order", "seed", "--cache", str(cache)]
    csv = tmp_path / "g.csv"
    assert cli("export", "--method", "ocp-jerk", *common, "-o", str(csv)).code == 0
    header = csv.read_text().splitlines()[0]
    assert "t" in header.split(",")[0]
    n_entries = len(list(cache.glob("*/*.json")))
    assert n_entries > 0
    png = tmp_path / "p.png"
    assert cli("plot", "--method", "ocp-jerk", *common, "-o", str(png)).code == 0
    assert png.stat().st_size > 0
    assert len(list(cache.glob("*/*.json"))) == n_entries  # every leg served from the cache


def test_cli_no_cache_writes_nothing(tmp_path, monkeypatch, cli):
    monkeypatch.setenv("SCARA_TRAJ_CACHE", str(tmp_path / "env"))
    out = tmp_path / "g.json"
    args = ["export", "--method", "ocp", "--moves", "5", "--policy", "seed", "--order", "seed"]
    assert cli(*args, "--no-cache", "-o", str(out)).code == 0
    assert not (tmp_path / "env").exists()
    assert json.loads(out.read_text())["method"] == "ocp"
    assert cli(*args, "-o", str(out)).code == 0  # the environment variable moves the cache
    assert list((tmp_path / "env").glob("*/*.json"))


@pytest.mark.slow
def test_cli_sort_with_ocp_uses_the_pool_and_the_cache(tmp_path, cli):
    cache = tmp_path / "cache"
    out = tmp_path / "sort.json"
    args = ["sort", "--board", "XO.X.O...", "--method", "ocp", "--cache", str(cache)]
    assert cli(*args, "--json", str(out)).code == 0
    first = json.loads(out.read_text())
    entries = sorted(p.name for p in cache.glob("*/*.json"))
    assert entries
    assert cli(*args, "--json", str(out)).code == 0
    again = json.loads(out.read_text())
    for key in ("order", "slots", "cycle_s", "seed_cycle_s", "move_times"):
        assert again[key] == first[key], key  # the same legs, bit for bit
    assert sorted(p.name for p in cache.glob("*/*.json")) == entries


def test_leg_cache_of_ocp_persists_by_default(work, limits, leg_store_dir):
    """The session's store (tests/conftest.py points $SCARA_TRAJ_CACHE at it)."""
    (leg,) = sample_legs(work, 1)
    first = LegCache(work, "ocp", limits)
    assert first.leg_store is not None and first.leg_store.root == leg_store_dir
    traj = first.leg(leg)
    second = LegCache(work, "ocp", limits)
    again = second.leg(leg)
    assert second.computed == 0
    assert all(
        np.array_equal(a.coeffs, b.coeffs)
        for a, b in zip(traj.segments, again.segments, strict=True)
    )


def test_one_ocp_leg_is_strictly_faster_than_toppra_and_its_own_motion(work, limits) -> None:
    """In the quick set: a carrying slot → circle leg timed by ``ocp`` is shorter than the
    toppra leg it starts from by more than 0.5 %, and made of its own exact polynomial pieces
    (returning the warm start would give toppra's path segments and its duration)."""
    leg = make_leg(
        station_of(work, "s1,1"),
        station_of(work, "c5"),
        src_down=True,
        dst_down=True,
        carrying=True,
    )
    warm = time_leg(leg, work, "toppra", limits)
    traj = time_leg(leg, work, "ocp", limits)
    assert traj.duration_s < warm.duration_s * (1 - 5e-3)
    assert traj.segments and all(isinstance(s, PolySegment) for s in traj.segments)
    assert_valid(traj, work, limits)


@pytest.mark.parametrize("method", ["ocp", "ocp-jerk"])
def test_the_stop_and_go_leg_is_skipped_only_where_it_cannot_win(work, limits, method, monkeypatch):
    """Timing the stop-and-go candidate on every leg (its floor made useless) gives the same
    leg as skipping it where the floor says it cannot be the fastest. On a leg with a transit
    it is skipped; on a pure vertical depart it is timed for ``ocp`` (it wins) and skipped for
    ``ocp-jerk`` (ruckig's leg is the same one-dimensional optimum, already at the floor)."""
    import scara_traj.timing.baseline as baseline

    timed: list[str] = []
    original = baseline.time_leg_seed

    def counting(leg, *args, **kwargs):
        timed.append(leg.label)
        return original(leg, *args, **kwargs)

    monkeypatch.setattr(baseline, "time_leg_seed", counting)
    c = station_of(work, "c1")
    depart = make_leg(c, c, src_down=True, dst_down=False, carrying=False)
    legs = [*sample_legs(work, 2, seed=SEED + 2), depart]
    skipped = [time_leg(leg, work, method, limits) for leg in legs]
    assert timed == ([depart.label] if method == "ocp" else [])
    monkeypatch.setattr(ocp_mod, "stop_and_go_floor_s", lambda *a, **k: -np.inf)
    for leg, fast in zip(legs, skipped, strict=True):
        full = time_leg(leg, work, method, limits)
        assert full.duration_s == fast.duration_s
        assert np.array_equal(full.segments[-1].breaks, fast.segments[-1].breaks)
    assert len(timed) == len(legs) + (method == "ocp")
