"""Tests of scara_traj.timing: every method on a full game and its sort, payloads, method
comparisons, the known pitfalls of toppra and ruckig, and the speed factor.

Leg timings are shared through one :class:`LegCache` per (method, speed, payload), so each
distinct leg is timed once per module.
"""

from __future__ import annotations

import math
from dataclasses import replace

import matplotlib
import numpy as np
import pytest
from legs import place_leg
from tiers import SLOW_METHODS

from scara_traj.cell import Workcell
from scara_traj.errors import InfeasibleError
from scara_traj.game import replay
from scara_traj.kinematics import forward
from scara_traj.planner import Leg, Plan, plan_pairs, station_of
from scara_traj.timing import LegCache, time_leg, time_plan
from scara_traj.timing import toppra_ as toppra_mod
from scara_traj.timing.common import leg_trajectory
from scara_traj.timing.registry import get_method, method_names
from scara_traj.trajectory import SegmentInfo, Trajectory
from scara_traj.validation import LimitSet, limit_set, validate

GAME = (1, 5, 9, 2, 8, 7, 3, 6, 4)
"""A full nine-move draw."""
SPEEDS = (0.25, 0.5, 1.0)
CYCLES = ("game", "sort")
SLOTS = tuple(f"s{p},{k}" for p in (1, 2) for k in range(1, 6))
CIRCLES = tuple(f"c{m}" for m in range(1, 10))
TOL = 1e-9
HEAVY_KG = 5.0
"""Payload at which toppra's torque limit binds (at 2 kg it never does, see below)."""


# --------------------------------------------------------------------------- fixtures


def _game_pairs(work: Workcell) -> list[tuple[str, str]]:
    next_slot = {1: 1, 2: 1}
    pairs = []
    for i, circle in enumerate(GAME):
        player = 1 + i % 2
        pairs.append((f"s{player},{next_slot[player]}", f"c{circle}"))
        next_slot[player] += 1
    return pairs


def _sort_pairs(work: Workcell) -> list[tuple[str, str]]:
    board = replay(GAME).final
    next_slot = {1: 1, 2: 1}
    pairs = []
    for m, owner in enumerate(board.cells, start=1):
        assert owner in (1, 2)
        pairs.append((f"c{m}", f"s{owner},{next_slot[owner]}"))
        next_slot[owner] += 1
    return pairs


@pytest.fixture(scope="module")
def names(work: Workcell) -> dict[str, list[tuple[str, str]]]:
    return {"game": _game_pairs(work), "sort": _sort_pairs(work)}


@pytest.fixture(scope="module")
def plans(work: Workcell, names) -> dict[str, Plan]:
    dwell = work.cell.dwell_s
    game = plan_pairs(
        [(station_of(work, a), station_of(work, b)) for a, b in names["game"]],
        station_of(work, work.cell.start),
        dwell,
    )
    last_circle = names["game"][-1][1]
    sort = plan_pairs(
        [(station_of(work, a), station_of(work, b)) for a, b in names["sort"]],
        station_of(work, last_circle),
        dwell,
    )
    return {"game": game, "sort": sort}


class Timings:
    """Limit sets, leg caches and timed cycles, shared by the whole module."""

    def __init__(self, work: Workcell, plans: dict[str, Plan], seed_store=None) -> None:
        self.work = work
        self.plans = plans
        self._seed_store = seed_store
        self._limits: dict[tuple[float, float | None], LimitSet] = {}
        self._caches: dict[tuple, LegCache] = {}
        self._cycles: dict[tuple, Trajectory] = {}

    def limits(self, speed: float = 1.0, payload: float | None = None) -> LimitSet:
        key = (speed, payload)
        if key not in self._limits:
            self._limits[key] = limit_set(self.work, speed, payload)
        return self._limits[key]

    def cache(self, method: str, speed: float = 1.0, payload: float | None = None) -> LegCache:
        key = (method, speed, payload)
        if key not in self._caches:
            self._caches[key] = LegCache(self.work, method, self.limits(speed, payload))
        return self._caches[key]

    def _seed_minimum_time_legs(self) -> None:
        """The first time a minimum-time method is asked for: its legs of both cycles at full
        speed, timed into the run's leg store on every core (once per run; the reduced speeds
        are `deep`, timed when asked)."""
        seed, self._seed_store = self._seed_store, None
        jobs = [
            (self.cache(m, k), self.plans[c].legs)
            for m in method_names()
            if m in SLOW_METHODS
            for k in (1.0,)
            for c in CYCLES
        ]
        seed("test_timing", jobs)

    def leg(self, leg: Leg, method: str, speed: float = 1.0, payload=None) -> Trajectory:
        return self.cache(method, speed, payload).leg(leg)

    def cycle(self, cycle: str, method: str, speed: float = 1.0, payload=None) -> Trajectory:
        key = (cycle, method, speed, payload)
        if method in SLOW_METHODS and self._seed_store is not None:
            self._seed_minimum_time_legs()
        if key not in self._cycles:
            cache = self.cache(method, speed, payload)
            self._cycles[key] = time_plan(
                self.plans[cycle], self.work, method, cache.limits, cache=cache
            )
        return self._cycles[key]


@pytest.fixture(scope="module")
def timings(work: Workcell, plans, seed_leg_store) -> Timings:
    return Timings(work, plans, seed_leg_store)


def _leg(work: Workcell, a: str, b: str, carrying: bool, src_down: bool = True) -> Leg:
    return place_leg(work, a, b, carrying, src_down)


def _with_joints(limits: LimitSet, **arrays) -> LimitSet:
    return replace(limits, joints=replace(limits.joints, **arrays))


# --------------------------------------------------------------------------- the jobs


def test_game_is_a_legal_full_draw(names) -> None:
    game = replay(GAME)
    assert game.is_over and game.is_draw and len(game.moves) == 9
    assert len(names["game"]) == 9 and len(names["sort"]) == 9
    # Every slot is emptied by the game and refilled by the sort, in ascending order.
    assert sorted(a for a, _ in names["game"]) == sorted(b for _, b in names["sort"])
    assert [a for a, _ in names["game"] if a.startswith("s1")] == [f"s1,{k}" for k in range(1, 6)]
    assert [b for _, b in names["sort"] if b.startswith("s2")] == [f"s2,{k}" for k in range(1, 5)]


def test_plans_start_at_clearance(work: Workcell, plans, names) -> None:
    game, sort = plans["game"], plans["sort"]
    assert game.start.name == work.cell.start and sort.start.name == names["game"][-1][1]
    assert game.end.name == sort.start.name
    first = game.legs[0]
    assert not first.src_down and first.kinds == ("transit", "descend")
    np.testing.assert_array_equal(first.waypoints[0], work.q_clear[work.cell.start])
    assert len(game.legs) == len(sort.legs) == 2 * 9 + 1
    assert sort.legs[-1].kinds == ("rise",)


def _assert_cycle(traj: Trajectory, plan: Plan, pairs, work: Workcell, limits: LimitSet) -> None:
    report = validate(traj, work, limits)
    assert report.ok, report.violations
    assert report.samples >= traj.duration_s * 1000

    # Duration: the sum of the segments and of the plan's leg and dwell durations.
    assert traj.duration_s == pytest.approx(sum(s.duration_s for s in traj.segments), abs=TOL)
    starts = traj.segment_times()
    assert np.all(np.diff(starts) >= 0)

    # One magnet_on per pick, one magnet_off per place, alternating, at the right places.
    kinds = [e.kind for e in traj.events]
    assert kinds == ["magnet_on", "magnet_off"] * len(pairs)
    assert [e.location for e in traj.events] == [n for pair in pairs for n in pair]
    times = [e.time_s for e in traj.events]
    assert times == sorted(times) and times[0] > 0
    geo = work.robot.geometry
    for ev in traj.events:
        assert ev.dwell_s == work.cell.dwell_s
        i = int(np.searchsorted(starts, ev.time_s + 1e-12, side="right")) - 1
        dwell = SegmentInfo("dwell", ev.location, ev.location, ev.kind == "magnet_on")
        assert traj.info[i] == dwell
        assert traj.segments[i].duration_s == pytest.approx(ev.dwell_s)
        at = traj.sample(np.linspace(ev.time_s, ev.time_s + ev.dwell_s, 5))
        tip = forward(geo, at.q)
        x, y = work.robot_xy(ev.location)
        assert np.max(np.hypot(tip[:, 0] - x, tip[:, 1] - y)) <= 1e-4
        assert np.max(np.abs(tip[:, 2] - work.cell.pick_z_m)) <= 1e-4
        assert np.max(np.abs(at.qd)) <= 1e-9
        np.testing.assert_allclose(at.q[0], work.q_pick[ev.location], atol=1e-7)
    # The magnet is on exactly between each pick and its place.
    mid = [
        (a.time_s + b.time_s) / 2 for a, b in zip(traj.events[::2], traj.events[1::2], strict=True)
    ]
    assert np.all(traj.magnet_on(np.array(mid)))
    gaps = [
        (b.time_s + a.time_s) / 2
        for a, b in zip(traj.events[1:-1:2], traj.events[2::2], strict=True)
    ]
    assert not np.any(traj.magnet_on(np.array(gaps)))

    # From rest above the start place to rest above the end place, at clearance height.
    ends = traj.sample([0.0, traj.duration_s])
    np.testing.assert_allclose(ends.q[0], plan.start.q_clear, atol=1e-9)
    np.testing.assert_allclose(ends.q[1], plan.end.q_clear, atol=1e-7)
    assert np.max(np.abs(ends.qd)) <= 1e-9


@pytest.mark.parametrize("cycle", CYCLES)
@pytest.mark.parametrize("speed", SPEEDS)
@pytest.mark.parametrize("method", method_names())
def test_cycle_is_valid(work, timings, plans, names, method, speed, cycle) -> None:
    traj = timings.cycle(cycle, method, speed)
    limits = timings.limits(speed)
    assert traj.method == method and traj.jerk_limited == get_method(method).jerk_limited
    _assert_cycle(traj, plans[cycle], names[cycle], work, limits)
    cache = timings.cache(method, speed)
    legs = sum(cache.leg_duration(leg) for leg in plans[cycle].legs)
    assert traj.duration_s == pytest.approx(legs + 18 * work.cell.dwell_s, abs=1e-9)


LIFT_BUG = (
    "library bug: toppra_.LIFT_M = 0.06 is a fixed transit lift (120 mm of extra J3 travel "
    "per leg); at low speed factors and on short legs it makes toppra slower than the seed "
    "stop-and-go (game at k=0.25: 15.26 s vs 14.17 s); a ~20 mm lift beats seed on every leg tried"
)


@pytest.mark.parametrize("cycle", CYCLES)
@pytest.mark.parametrize(
    "speed",
    [
        0.25,
        0.5,
        1.0,
    ],
)
def test_toppra_cycle_beats_seed(timings, cycle, speed) -> None:
    toppra = timings.cycle(cycle, "toppra", speed).duration_s
    seed = timings.cycle(cycle, "seed", speed).duration_s
    assert toppra <= seed + TOL, (toppra, seed)


@pytest.mark.parametrize("cycle", CYCLES)
def test_stop_and_go_orders_at_every_speed(timings, cycle) -> None:
    """ruckig beats the S-curve stop-and-go, and the trapezoid beats the S-curve."""
    for speed in SPEEDS:
        d = {
            m: timings.cycle(cycle, m, speed).duration_s for m in ("seed", "seed-scurve", "ruckig")
        }
        assert d["ruckig"] <= d["seed-scurve"] + TOL, d
        assert d["seed"] <= d["seed-scurve"] + TOL, d


@pytest.mark.parametrize(
    "method",
    [pytest.param(m, marks=pytest.mark.deep if m in SLOW_METHODS else ()) for m in method_names()],
)
@pytest.mark.parametrize("cycle", CYCLES)
def test_durations_never_grow_with_the_speed(timings, cycle, method) -> None:
    d = [timings.cycle(cycle, method, k).duration_s for k in SPEEDS]
    assert d[0] >= d[1] >= d[2], (method, d)


# --------------------------------------------------------------------------- payload


@pytest.mark.parametrize(
    "method",
    [
        pytest.param(m, marks=pytest.mark.deep if m in SLOW_METHODS else pytest.mark.slow)
        for m in method_names()
    ],
)
def test_two_kilogram_payload_is_valid(work, timings, plans, names, method) -> None:
    limits = timings.limits(1.0, 2.0)
    assert limits.payload_kg == 2.0
    for cycle in CYCLES:
        traj = timings.cycle(cycle, method, 1.0, 2.0)
        _assert_cycle(traj, plans[cycle], names[cycle], work, limits)
        light = timings.cycle(cycle, method, 1.0)
        assert traj.duration_s >= light.duration_s - TOL


def _torque_ratio(work, traj: Trajectory, limits: LimitSet) -> float:
    r = validate(traj, work, limits).ratios
    return max(r[f"torque J{j}"].ratio for j in (1, 2, 3))


def test_two_kilogram_torque_is_capped_by_other_limits(work, timings, plans) -> None:
    """At 2 kg toppra never reaches a torque bound on the game's carrying legs: J3's force
    m (g + a) is capped by the J3 acceleration limit (≈ 0.84 of the bound) and J1/J2 by the
    payload-retention limit, which is what binds instead."""
    limits = timings.limits(1.0, 2.0)
    ratios, retention = [], []
    for leg in plans["game"].legs:
        if not leg.carrying:
            continue
        traj = timings.leg(leg, "toppra", 1.0, 2.0)
        report = validate(traj, work, limits)
        ratios.append(max(report.ratios[f"torque J{j}"].ratio for j in (1, 2, 3)))
        retention.append(report.ratios["retention"].ratio)
    assert 0.5 < max(ratios) < 0.98
    assert max(retention) >= 0.98


def test_toppra_torque_limit_active_with_heavy_payload(work, timings, plans) -> None:
    limits = timings.limits(1.0, HEAVY_KG)
    active, worst = [], 0.0
    for leg in plans["game"].legs:
        traj = timings.leg(leg, "toppra", 1.0, HEAVY_KG)
        report = validate(traj, work, limits)
        assert report.ok, (leg.label, report.violations)
        if leg.carrying:
            worst = max(worst, _torque_ratio(work, traj, limits))
            if "torque" in report.active():
                active.append(leg.label)
    assert worst >= 0.98
    assert active, "toppra never reaches a torque bound at 5 kg"


MAGNET_EDGE_BUG = (
    "library bug: Trajectory.dense_samples (trajectory.py:287) marks the magnet on at the "
    "left-side sample of the segment that ends at a magnet_on event (magnet_on uses "
    "t >= event time, line 253), so the empty descent's final deceleration is checked with "
    "the payload: at 5 kg time_plan raises LimitViolation 'torque J3 -156.5 N (bound 80 N)' "
    "for trapezoid (seed) and toppra profiles, whose acceleration does not vanish at rest"
)


@pytest.mark.parametrize(
    "method",
    [pytest.param(m, marks=pytest.mark.deep if m in SLOW_METHODS else ()) for m in method_names()],
)
def test_heavy_payload_cycle_valid_and_slower(work, timings, plans, names, method) -> None:
    limits = timings.limits(1.0, HEAVY_KG)
    traj = timings.cycle("game", method, 1.0, HEAVY_KG)
    _assert_cycle(traj, plans["game"], names["game"], work, limits)
    assert traj.duration_s > timings.cycle("game", method, 1.0, 2.0).duration_s


# --------------------------------------------------------------------------- comparisons


def _carry_legs(work) -> list[Leg]:
    return [_leg(work, s, c, True) for s in SLOTS for c in CIRCLES]


def _empty_legs(work) -> list[Leg]:
    return [_leg(work, c, s, False) for s in SLOTS for c in CIRCLES]


def _slower(timings, legs, fast: str, slow: str) -> list[tuple[str, float, float]]:
    out = []
    for leg in legs:
        df = timings.leg(leg, fast).duration_s
        ds = timings.leg(leg, slow).duration_s
        if df > ds + TOL:
            out.append((leg.label, df, ds))
    return out


@pytest.mark.slow
def test_optimal_methods_beat_stop_and_go_on_carrying_legs(work, timings) -> None:
    legs = _carry_legs(work)
    assert len(legs) == 90
    assert _slower(timings, legs, "toppra", "seed") == []
    assert _slower(timings, legs, "ruckig", "seed-scurve") == []


def test_ruckig_beats_seed_scurve_on_empty_legs(work, timings) -> None:
    legs = _empty_legs(work)
    assert len(legs) == 90
    assert _slower(timings, legs, "ruckig", "seed-scurve") == []


@pytest.mark.slow
def test_toppra_beats_seed_on_empty_legs(work, timings) -> None:
    assert _slower(timings, _empty_legs(work), "toppra", "seed") == []


# --------------------------------------------------------------------------- pitfalls


def test_toppra_overshoot_between_grid_points_is_caught(work, timings) -> None:
    limits = timings.limits()
    legs = [
        _leg(work, "s1,1", "c3", True),
        _leg(work, "s1,1", "c5", True),
        _leg(work, "s2,5", "c1", True),
        _leg(work, "c9", "s1,1", False),
        _leg(work, "c7", "s2,3", False),
    ]
    raw_invalid = []
    for leg in legs:
        seg = toppra_mod.parametrize(leg, work, limits, n_transit=10)
        raw = leg_trajectory(leg, [seg], ["leg"], "toppra", False)
        report = validate(raw, work, limits)
        if not report.ok:
            raw_invalid.append(leg.label)
            assert {v.rule for v in report.violations} <= {
                "velocity",
                "acceleration",
                "torque",
                "retention",
            }
        timed = time_leg(leg, work, "toppra", limits)
        assert validate(timed, work, limits).ok
    assert raw_invalid, "the coarse toppra grid never overshot: pitfall not exercised"


@pytest.mark.parametrize("method", method_names())
def test_torque_below_gravity_is_infeasible(work, timings, method) -> None:
    limits = timings.limits()
    effort = limits.joints.effort.copy()
    effort[2] = 0.1  # J3 cannot even hold the quill against gravity
    weak = _with_joints(limits, effort=effort)
    for carrying in (True, False):
        leg = _leg(work, "s1,1", "c5", carrying) if carrying else _leg(work, "c5", "s1,1", False)
        with pytest.raises(InfeasibleError) as info:
            time_leg(leg, work, method, weak)
        assert type(info.value) is InfeasibleError
        assert info.value.reason


def test_toppra_none_becomes_infeasible_error(work, timings) -> None:
    limits = timings.limits()
    effort = limits.joints.effort.copy()
    effort[2] = 0.1
    weak = _with_joints(limits, effort=effort)
    with pytest.raises(InfeasibleError, match="toppra"):
        toppra_mod.parametrize(_leg(work, "s1,1", "c5", True), work, weak)


def _j3_floor_limits(work, limits: LimitSet) -> LimitSet:
    pmin = limits.joints.position_min.copy()
    pmin[2] = work.q_clear["c5"][2] - 0.005
    return _with_joints(limits, position_min=pmin)


@pytest.mark.parametrize(
    "pair", [("s1,1", "c5", True), ("s2,5", "c1", True), ("c9", "s1,1", False)]
)
def test_ruckig_keeps_j3_inside_its_range(work, timings, pair) -> None:
    """ruckig ignores position limits; the transit's J3 lift must still respect them."""
    limits = timings.limits()
    tight = _j3_floor_limits(work, limits)
    assert np.all(work.q_clear[pair[0]][2] >= tight.joints.position_min[2])
    leg = _leg(work, *pair)
    free = time_leg(leg, work, "ruckig", limits)
    assert free.dense_samples(4000).q[:, 2].min() < tight.joints.position_min[2]  # would lift
    traj = time_leg(leg, work, "ruckig", tight)
    assert validate(traj, work, tight).ok
    q = traj.dense_samples(4000).q
    assert np.all(q[:, 2] >= tight.joints.position_min[2] - 1e-9)
    assert traj.duration_s >= free.duration_s - TOL


@pytest.mark.parametrize("method", method_names())
def test_j1_range_end_is_respected(work, timings, method) -> None:
    """J1's range shrunk to exactly the leg's J1 span: no overshoot past either end."""
    limits = timings.limits()
    leg = _leg(work, "s1,1", "c9", True)
    q1 = leg.waypoints[:, 0]
    pmin, pmax = limits.joints.position_min.copy(), limits.joints.position_max.copy()
    pmin[0], pmax[0] = q1.min() - 1e-9, q1.max() + 1e-9
    tight = _with_joints(limits, position_min=pmin, position_max=pmax)
    traj = time_leg(leg, work, method, tight)
    assert validate(traj, work, tight).ok
    q = traj.dense_samples(4000).q[:, 0]
    assert np.all((q >= pmin[0] - 1e-9) & (q <= pmax[0] + 1e-9))


def test_toppra_keeps_j3_inside_its_range(work, timings) -> None:
    tight = _j3_floor_limits(work, timings.limits())
    leg = _leg(work, "s1,1", "c5", True)
    assert validate(time_leg(leg, work, "seed", tight), work, tight).ok  # a valid timing exists
    traj = time_leg(leg, work, "toppra", tight)
    assert validate(traj, work, tight).ok
    assert np.all(traj.dense_samples(4000).q[:, 2] >= tight.joints.position_min[2] - 1e-9)


def test_toppra_imports_with_non_interactive_backend() -> None:
    import toppra  # noqa: F401

    assert matplotlib.get_backend().lower() == "agg"


# --------------------------------------------------------------------------- speed factor

SPEED_LEGS = (
    ("s1,1", "c9", True, True),
    ("s2,5", "c1", True, True),
    ("c5", "s1,3", False, True),
    ("c9", "s2,1", False, True),
    ("c5", "s1,1", False, False),  # the cycle's first leg: transit and descent only
)


@pytest.mark.parametrize("method", method_names())
def test_durations_non_increasing_in_speed(work, timings, method) -> None:
    for a, b, carrying, src_down in SPEED_LEGS:
        leg = _leg(work, a, b, carrying, src_down)
        d = [timings.leg(leg, method, k).duration_s for k in SPEEDS]
        assert d[0] >= d[1] - TOL and d[1] >= d[2] - TOL, (leg.label, d)
        # The k = 1 timing slowed down by 1/k is feasible at k: an optimal method does no worse.
        for k, dk in zip(SPEEDS, d, strict=True):
            assert dk <= d[-1] / k * (1 + 1e-6), (leg.label, k, d)


@pytest.mark.parametrize(("method", "power"), [("seed", 1 / 2), ("seed-scurve", 1 / 3)])
def test_seed_speed_scaling_bounds(work, timings, method, power) -> None:
    """With velocity, acceleration (and jerk) all scaled by k and no torque slow-down, each
    rest-to-rest piece lasts between T/k^power (pure acceleration, or jerk, limited) and
    T/k (pure cruise)."""
    limits = timings.limits()
    for a, b, carrying, src_down in SPEED_LEGS:
        if carrying:
            continue  # retention does not scale: k = 1 may be slowed down for it
        leg = _leg(work, a, b, carrying, src_down)
        t1 = timings.leg(leg, method, 1.0)
        report = validate(t1, work, limits)
        assert max(report.ratios[f"torque J{j}"].ratio for j in (1, 2, 3, 4)) < 0.99
        for k in SPEEDS[:-1]:
            tk = timings.leg(leg, method, k).duration_s
            ratio = tk / t1.duration_s
            assert k**-power * (1 - 1e-9) <= ratio <= (1 / k) * (1 + 1e-9), (leg.label, k)
            assert not math.isclose(ratio, 1.0)
