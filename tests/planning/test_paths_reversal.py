"""A leg whose source and target share their x/y (a circle on a storage slot, or two places
very close): the blended path turns J3 round at clearance height without a velocity jump,
and toppra times it as a motion that could really happen (docs/timing.md, toppra).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from scara_traj.planner import free_station, make_leg, plan_pairs, station_of
from scara_traj.timing import time_leg, time_plan
from scara_traj.timing.paths import leg_grid, leg_path
from scara_traj.trajectory import PathSegment, SegmentInfo, Trajectory
from scara_traj.trajectory.paths import LegPath, PathPiece
from scara_traj.validation import limit_set, validate


@pytest.fixture(scope="module")
def lim(work):
    return limit_set(work)


def _coincident_leg(work, carrying: bool = True, offset_m: float = 0.0):
    """s1,3 to a place at its x/y (+ ``offset_m`` along x), both down."""
    src = station_of(work, "s1,3")
    dst = free_station(work, src.x_m + offset_m, src.y_m, "on s1,3")
    return make_leg(src, dst, src_down=True, dst_down=True, carrying=carrying)


def _j3_turn_time_s(work, lim) -> float:
    """Fastest J3 motion up to clearance height and back down, rest to rest: two bang-bang
    moves of the clearance (velocity zero at the top whatever the path)."""
    d = work.cell.clearance_m
    a, v = lim.joints.acceleration[2], lim.joints.velocity[2]
    one = 2 * math.sqrt(d / a) if v * v / a >= d else d / v + v / a
    return 2 * one


def test_coincident_leg_is_rise_and_descend(work):
    leg = _coincident_leg(work)
    assert leg.kinds == ("rise", "descend")


def test_coincident_path_turns_with_zero_slope(work):
    leg = _coincident_leg(work)
    path = leg_path(leg, 0.06, 0.0, work.robot.geometry, 0.00045)
    (sj,) = path.junctions
    eps = 1e-9
    left, right = np.array([sj - eps]), np.array([sj + eps])
    # At the turn: the clearance pose, dq/ds zero from both sides, d²q/ds² equal.
    np.testing.assert_allclose(path(np.array([sj]))[0], leg.waypoints[1], atol=1e-12)
    np.testing.assert_allclose(path(left, 1)[0], 0.0, atol=1e-6)
    np.testing.assert_allclose(path(right, 1)[0], 0.0, atol=1e-6)
    np.testing.assert_allclose(path(left, 2)[0], path(right, 2)[0], rtol=1e-6)
    assert path(right, 2)[0][2] > 0  # J3 (positive down) decelerates up, accelerates down
    # Vertical throughout, J3 between the pick and the clearance height.
    s = np.linspace(0.0, path.length, 401)
    q = path(s)
    np.testing.assert_allclose(q[:, [0, 1, 3]] - q[0, [0, 1, 3]], 0.0, atol=1e-12)
    assert np.all(q[:, 2] <= leg.waypoints[0, 2] + 1e-12)
    assert np.all(q[:, 2] >= leg.waypoints[1, 2] - 1e-12)
    # Derivatives agree with finite differences away from the ends.
    h = 1e-6
    inner = np.concatenate(
        [np.linspace(0.01, sj - 0.01, 9), np.linspace(sj + 0.01, path.length - 0.01, 9)]
    )
    for order in range(2):
        fd = (path(inner + h, order) - path(inner - h, order)) / (2 * h)
        np.testing.assert_allclose(fd, path(inner, order + 1), atol=1e-6)


def test_unturned_reversal_is_what_the_validator_rejects(work, lim):
    """The old path — two plain lines meeting head on — timed with ṡ > 0 at the turn: the
    J3 velocity flips sign there, and the validator names it."""
    leg = _coincident_leg(work)
    a, b = leg.waypoints[0], leg.waypoints[1]
    path = LegPath(
        (PathPiece(0.0, 1.0, "line", a, b, 0.0), PathPiece(1.0, 2.0, "line", b, a, 0.0)),
        2.0,
        (1.0,),
    )
    grid = leg_grid(path, 60, 8)
    sd = 3.0 * np.sin(np.pi * grid / 2.0)  # rest at both ends, moving at the turn
    seg = PathSegment.from_velocities(path, grid, sd)
    traj = Trajectory(
        (seg,), (SegmentInfo("leg", "s1,3", "on s1,3"),), (), "toppra", False, leg_places(leg)
    )
    report = validate(traj, work, lim)
    cont = [v for v in report.violations if v.rule == "continuity"]
    assert [v.joint for v in cont] == ["J3"]
    assert cont[0].value == pytest.approx(2 * 3.0 * 0.02, rel=1e-3)  # ±q′ṡ at the turn


def leg_places(leg):
    return ((leg.src.name, leg.src.x_m, leg.src.y_m), (leg.dst.name, leg.dst.x_m, leg.dst.y_m))


@pytest.mark.parametrize("carrying", [True, False])
def test_toppra_coincident_leg_is_continuous_and_physical(work, lim, carrying):
    traj = time_leg(_coincident_leg(work, carrying), work, "toppra", lim)
    s = traj.sample_uniform(4000.0)
    h = s.t[1] - s.t[0]
    a3 = lim.joints.acceleration[2]
    # No velocity jump: J3 velocity changes at most A·h per 0.25 ms step, and agrees with
    # np.gradient of the positions within A·h/2 (the old leg flipped by 1.77 m/s).
    assert np.max(np.abs(np.diff(s.qd[:, 2]))) <= a3 * h * (1 + 1e-6)
    grad = np.gradient(s.q[:, 2], s.t)
    assert np.max(np.abs(grad - s.qd[:, 2])) <= a3 * h / 2 * (1 + 1e-6) + 1e-9
    # Up to clearance height and back: no faster than the J3 bang-bang, the old leg's 0.090 s.
    assert traj.duration_s >= _j3_turn_time_s(work, lim) * (1 - 1e-6)
    assert traj.duration_s <= 1.1 * _j3_turn_time_s(work, lim)
    assert np.min(s.q[:, 2]) == pytest.approx(
        traj.segments[0].path(np.array([1.0]))[0, 2], abs=1e-3
    )


@pytest.mark.parametrize("offset_m", [1e-9, 1e-6, 1e-4, 1e-3])
def test_toppra_nearby_places_are_continuous(work, lim, offset_m):
    leg = _coincident_leg(work, True, offset_m)
    assert "transit" in leg.kinds
    traj = time_leg(leg, work, "toppra", lim)
    s = traj.sample_uniform(4000.0)
    h = s.t[1] - s.t[0]
    bound = lim.joints.acceleration * h * (1 + 1e-6) + 1e-9
    assert np.all(np.abs(np.diff(s.qd, axis=0)) <= bound)
    assert traj.duration_s >= _j3_turn_time_s(work, lim) * (1 - 1e-6)


def test_cycle_onto_a_coincident_place_every_method(work, lim):
    """Pick s1,3, set down at its x/y: a whole cycle per method, J3 continuous throughout."""
    leg = _coincident_leg(work)
    plan = plan_pairs([(leg.src, leg.dst)], station_of(work, "c5"), work.cell.dwell_s)
    for method in ("seed", "seed-scurve", "toppra", "ruckig"):
        traj = time_plan(plan, work, method, lim)
        s = traj.sample_uniform(4000.0)
        h = s.t[1] - s.t[0]
        jumps = np.abs(np.diff(s.qd, axis=0)) / (lim.joints.acceleration * h)
        assert np.max(jumps) <= 1 + 1e-6, method
