"""The seed strategy (docs/models.md): stop-and-go, joint-interpolated, time-synchronised pieces."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from independent import assert_valid
from legs import place_leg

from scara_traj.cell import Workcell
from scara_traj.planner import plan_jobs
from scara_traj.tasks import Job
from scara_traj.timing import time_leg, time_plan
from scara_traj.trajectory import PolySegment
from scara_traj.validation import dynamic_ratios, limit_set, validate

GAME = [
    Job("s1,1", "c5", 1),
    Job("s2,1", "c1", 2),
    Job("s1,2", "c9", 1),
    Job("s2,2", "c3", 2),
    Job("s1,3", "c7", 1),
]


def trapezoid_time(distance: float, v: float, a: float) -> float:
    """Rest-to-rest time-optimal trapezoid (or triangle) over ``distance``."""
    if distance < v * v / a:
        return 2.0 * math.sqrt(distance / a)
    return distance / v + v / a


def line_time(q0, q1, v_max, a_max) -> float:
    """All joints on one joint-space line, the unit path bounded by the most restrictive
    joint in velocity and, separately, in acceleration (V+'s synchronised MOVE)."""
    d = np.abs(np.asarray(q1, dtype=float) - np.asarray(q0, dtype=float))
    moving = d > 1e-15
    vs = np.min(np.asarray(v_max)[moving] / d[moving])
    as_ = np.min(np.asarray(a_max)[moving] / d[moving])
    return trapezoid_time(1.0, vs, as_)


def leg(work, src, dst, src_down, dst_down, carrying=False):
    return place_leg(work, src, dst, carrying, src_down, dst_down)


@pytest.fixture(scope="module")
def game_plan(work):
    return plan_jobs(work, GAME)


# --------------------------------------------------------------------------------------------
# analytic durations


def test_rise_only_is_a_triangle(work):
    lim = limit_set(work)
    rise = leg(work, "s1,1", "s1,1", True, False)
    assert rise.kinds == ("rise",)
    traj = time_leg(rise, work, "seed", lim)
    assert traj.duration_s == pytest.approx(2 * math.sqrt(0.020 / 20.0), rel=1e-12)
    assert traj.duration_s == pytest.approx(0.06325, abs=1e-5)


SPEEDS = [1.0, 0.5, 0.3]


@pytest.mark.parametrize("k", range(1, 21))
def test_rise_time_exact_at_every_speed(work, k):
    # A trapezoid built exactly at its limits must not be slowed down by rounding.
    speed = k / 20
    rise = leg(work, "s1,1", "s1,1", True, False)
    traj = time_leg(rise, work, "seed", limit_set(work, speed))
    expected = trapezoid_time(0.020, 1.1 * speed, 20.0 * speed)
    assert traj.duration_s == pytest.approx(expected, rel=1e-9)


LEGS = [
    ("s1,1", "s1,1", True, False),  # rise
    ("c5", "c5", False, True),  # descend
    ("c5", "s1,1", False, False),  # transit only
    ("s1,5", "c1", False, False),
    ("s2,3", "c9", False, False),
    ("s1,1", "c5", True, True),  # rise, transit, descend
    ("c7", "s2,5", True, False),
]


@pytest.mark.parametrize("speed", SPEEDS)
@pytest.mark.parametrize("spec", LEGS)
def test_seed_pieces_match_analytic_trapezoids(work, spec, speed):
    lim = limit_set(work, speed)
    the_leg = leg(work, *spec)
    traj = time_leg(the_leg, work, "seed", lim)
    assert traj.method == "seed"
    assert not traj.jerk_limited
    v_max = work.robot.limits.velocity * speed
    a_max = work.robot.limits.acceleration * speed
    expected = [
        line_time(the_leg.waypoints[i], the_leg.waypoints[i + 1], v_max, a_max)
        for i in range(len(the_leg.kinds))
    ]
    got = [seg.duration_s for seg in traj.segments]
    assert got == pytest.approx(expected, rel=1e-9)
    assert traj.duration_s == pytest.approx(sum(expected), rel=1e-9)
    # At least as slow as the slowest joint alone would be.
    for i, seg in enumerate(traj.segments):
        d = np.abs(the_leg.waypoints[i + 1] - the_leg.waypoints[i])
        per_joint = max(trapezoid_time(d[j], v_max[j], a_max[j]) for j in range(4) if d[j] > 0)
        assert seg.duration_s >= per_joint - 1e-12


def test_seed_pieces_are_rest_to_rest_lines(work):
    lim = limit_set(work)
    the_leg = leg(work, "s2,4", "c6", True, True)
    traj = time_leg(the_leg, work, "seed", lim)
    assert len(traj.segments) == 3
    assert [i.kind for i in traj.info] == ["rise", "transit", "descend"]
    for i, seg in enumerate(traj.segments):
        q0, q1 = the_leg.waypoints[i], the_leg.waypoints[i + 1]
        t = np.linspace(0, seg.duration_s, 101)
        q, qd, _, _ = seg.sample(t)
        np.testing.assert_allclose(q[0], q0, atol=1e-12)
        np.testing.assert_allclose(q[-1], q1, atol=1e-9)
        np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=1e-9)
        # Joint-interpolated: every sample on the straight line q0 → q1.
        d = q1 - q0
        s = (q - q0) @ d / (d @ d)
        np.testing.assert_allclose(q, q0 + np.outer(s, d), atol=1e-12)
        assert np.all(np.diff(s) >= -1e-12)
    # The most restrictive joint reaches its bound (time-optimal trapezoid).
    assert_valid(traj, work, lim)
    rep = validate(traj, work, lim)
    assert max(rep.ratios[f"acceleration J{j}"].ratio for j in range(1, 5)) == pytest.approx(1.0)


# --------------------------------------------------------------------------------------------
# seed-scurve, slow-downs, speeds, settling


def test_scurve_never_faster_than_trapezoid(work, game_plan):
    lim = limit_set(work)
    seed = time_plan(game_plan, work, "seed", lim)
    scurve = time_plan(game_plan, work, "seed-scurve", lim)
    assert scurve.jerk_limited
    assert seed.info == scurve.info
    for lbl, a, b in zip(seed.labels, seed.segments, scurve.segments, strict=True):
        assert b.duration_s >= a.duration_s - 1e-12, lbl
    assert scurve.duration_s > seed.duration_s
    assert_valid(scurve, work, lim)


def test_scurve_piece_limits_jerk(work):
    lim = limit_set(work)
    traj = time_leg(leg(work, "c1", "s2,5", True, True), work, "seed-scurve", lim)
    assert_valid(traj, work, lim)
    rep = validate(traj, work, lim)
    assert "jerk J1" in rep.ratios
    assert max(rep.ratios[f"jerk J{j}"].ratio for j in range(1, 5)) == pytest.approx(1.0)


def test_carrying_piece_slowed_for_retention(work):
    lim = limit_set(work)
    carry = leg(work, "s1,1", "c2", True, True, carrying=True)
    empty = leg(work, "s1,1", "c2", True, True, carrying=False)
    t_carry = time_leg(carry, work, "seed", lim)
    t_empty = time_leg(empty, work, "seed", lim)
    # The empty transit at full speed breaks retention if it were carrying.
    transit_empty = t_empty.segments[1]
    s = t_empty.segment_slice(1, 2).dense_samples(4000.0)
    s = replace(s, magnet=np.ones_like(s.magnet))
    peak = dynamic_ratios(s, work, lim, False)["retention"].ratio
    assert peak > 1.2
    # Only the transit is slowed; rise and descent are vertical (no horizontal acceleration).
    assert t_carry.segments[0].duration_s == pytest.approx(t_empty.segments[0].duration_s)
    assert t_carry.segments[2].duration_s == pytest.approx(t_empty.segments[2].duration_s)
    assert t_carry.segments[1].duration_s > transit_empty.duration_s
    assert t_carry.segments[1].duration_s == pytest.approx(
        transit_empty.duration_s * math.sqrt(peak) / 0.999, rel=2e-3
    )
    assert t_carry.duration_s > t_empty.duration_s
    assert_valid(t_carry, work, lim)
    rep = validate(t_carry, work, lim)
    assert 0.98 <= rep.ratios["retention"].ratio <= 1.0 + 1e-6
    assert [e.kind for e in t_carry.events] == ["magnet_on", "magnet_off"]


def test_heavy_payload_slowed_for_torque(work):
    heavy = limit_set(work, payload_kg=5.0)
    light = limit_set(work)
    carry = leg(work, "s1,1", "c5", True, True, carrying=True)
    t_heavy = time_leg(carry, work, "seed", heavy)
    t_light = time_leg(carry, work, "seed", light)
    assert t_heavy.duration_s > t_light.duration_s
    # The rise needs 5.25 kg · (g + a) ≤ 80 N upwards: a ≤ 80/5.25 − g.
    a_ok = 80.0 / (work.robot.quill.mass_kg + work.robot.tool.mass_kg + 5.0) - 9.81
    assert a_ok < 20.0
    assert t_heavy.segments[0].duration_s >= 2 * math.sqrt(0.02 / a_ok) * (1 - 1e-6)
    assert_valid(t_heavy, work, heavy)
    rep = validate(t_heavy, work, heavy)
    assert rep.ratios["torque J3"].ratio == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize("speed", [0.25, 0.5, 1.0])
def test_full_game_valid_at_every_speed(work, game_plan, speed):
    lim = limit_set(work, speed)
    traj = time_plan(game_plan, work, "seed", lim)
    assert_valid(traj, work, lim)
    assert [e.kind for e in traj.events] == ["magnet_on", "magnet_off"] * 5
    assert [e.location for e in traj.events[0::2]] == [j.pick for j in GAME]
    assert [e.location for e in traj.events[1::2]] == [j.place for j in GAME]
    dwells = sum(1 for i in traj.info if i.kind == "dwell")
    assert dwells == 10


def test_lower_speed_is_slower(work, game_plan):
    durations = [
        time_plan(game_plan, work, "seed", limit_set(work, k)).duration_s for k in (1.0, 0.5, 0.25)
    ]
    assert durations[0] < durations[1] < durations[2]


@pytest.mark.parametrize("method", ["seed", "seed-scurve"])
def test_settle_adds_exactly_settle_per_piece(robot, cell, work, game_plan, method):
    settle = 0.125
    slow_cell = Workcell.build(robot, replace(cell, settle_s=settle))
    plan_s = plan_jobs(slow_cell, GAME)
    base = time_plan(game_plan, work, method, limit_set(work))
    settled = time_plan(plan_s, slow_cell, method, limit_set(slow_cell))
    pieces = sum(len(lg.kinds) for lg in game_plan.legs)
    assert settled.duration_s - base.duration_s == pytest.approx(settle * pieces, abs=1e-9)
    assert [i.kind for i in settled.info].count("settle") == pieces
    assert "settle" not in [i.kind for i in base.info]
    for info, seg in zip(settled.info, settled.segments, strict=True):
        if info.kind == "settle":
            assert isinstance(seg, PolySegment)
            assert seg.duration_s == pytest.approx(settle)
            _, qd, _, _ = seg.sample(np.linspace(0, settle, 5))
            np.testing.assert_allclose(qd, 0.0)
    assert_valid(settled, slow_cell, limit_set(slow_cell))


@pytest.mark.parametrize("scurve", [False, True])
def test_stop_and_go_floor_is_the_timing_at_full_speed(work, scurve):
    """The floor equals the stop-and-go duration where no piece is slowed down (an empty leg),
    and stays below it where one is (retention while carrying, torque with 5 kg): a lower
    bound that a faster candidate may rely on to skip the timing."""
    from scara_traj.timing.baseline import stop_and_go_floor_s

    method = "seed-scurve" if scurve else "seed"
    for payload in (None, 5.0):
        lim = limit_set(work, payload_kg=payload)
        for src, dst, carrying in (
            ("s1,1", "c2", False),
            ("s1,1", "c2", True),
            ("c5", "s2,4", True),
            ("c1", "c1", False),
        ):
            one = leg(work, src, dst, True, src != dst, carrying=carrying)
            floor = stop_and_go_floor_s(one, work, lim, scurve=scurve)
            timed = time_leg(one, work, method, lim).duration_s
            assert floor <= timed * (1 + 1e-12), (one.label, payload)
            if not carrying:
                assert floor == pytest.approx(timed, rel=1e-12)
            elif src == "s1,1":
                assert floor < timed * 0.99  # retention slows the transit
