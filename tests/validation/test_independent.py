"""The independent check of tests/independent.py: it passes what every method returns and
catches each fault it is there to catch (so tests relying on it can fail)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from independent import problems

from scara_traj.cycle import time_cycle
from scara_traj.trajectory import Event, PolySegment
from scara_traj.validation import limit_set

GAME = [5, 1, 9, 3, 7]


@pytest.fixture(scope="module")
def cycles(work):
    lim = limit_set(work)
    return lim, {m: time_cycle(work, GAME, m, lim).part("both") for m in ("seed", "ruckig")}


@pytest.mark.parametrize("method", ["seed", "ruckig"])
def test_every_method_passes(cycles, work, method):
    lim, trajs = cycles
    assert problems(trajs[method], work, lim) == []


def _with_segment(traj, i, seg):
    segs = list(traj.segments)
    segs[i] = seg
    return replace(traj, segments=tuple(segs))


def test_catches_a_position_step_between_segments(cycles, work):
    lim, trajs = cycles
    traj = trajs["seed"]
    i = next(k for k, inf in enumerate(traj.info) if inf.kind == "dwell")
    seg = traj.segments[i]
    coeffs = np.array(seg.coeffs)
    coeffs[:, 2, 0] += 0.010  # J3 10 mm lower through the dwell
    found = problems(_with_segment(traj, i, PolySegment(seg.breaks, coeffs)), work, lim)
    assert any("position jumps" in p for p in found)


def test_catches_a_velocity_jump(cycles, work):
    lim, trajs = cycles
    traj = trajs["seed"]
    i = next(k for k, inf in enumerate(traj.info) if inf.kind == "rise")
    seg = traj.segments[i]
    coeffs = np.array(seg.coeffs)
    coeffs[0, :, 1] += 0.5  # starts moving at once
    found = problems(_with_segment(traj, i, PolySegment(seg.breaks, coeffs)), work, lim)
    assert any("velocity jumps" in p for p in found)
    assert any("disagree" in p for p in found)


def test_catches_a_start_in_motion(cycles, work):
    lim, trajs = cycles
    traj = trajs["seed"]
    seg = traj.segments[0]
    coeffs = np.array(seg.coeffs)
    coeffs[0, 0, 1] = 0.1
    found = problems(_with_segment(traj, 0, PolySegment(seg.breaks, coeffs)), work, lim)
    assert any("starts moving" in p for p in found)


def test_catches_an_acceleration_jump_when_jerk_limited(cycles, work):
    lim, trajs = cycles
    traj = trajs["ruckig"]
    i = next(k for k, inf in enumerate(traj.info) if inf.kind == "dwell")
    seg = traj.segments[i]
    coeffs = np.array(seg.coeffs)
    coeffs[:, 0, 2] = 1.0  # J1 accelerates from rest in a jump
    found = problems(_with_segment(traj, i, PolySegment(seg.breaks, coeffs)), work, lim)
    assert any("acceleration jumps" in p for p in found)


def test_catches_a_magnet_event_away_from_its_location(cycles, work):
    lim, trajs = cycles
    traj = trajs["seed"]
    ev = traj.events[0]
    other = "c9" if ev.location != "c9" else "c1"
    moved = replace(traj, events=(Event(ev.time_s, ev.kind, other, ev.dwell_s), *traj.events[1:]))
    assert any(f"from {other}" in p for p in problems(moved, work, lim))


def test_catches_a_torque_beyond_the_effort_limit(cycles, work):
    lim, trajs = cycles
    weak = replace(lim, joints=replace(lim.joints, effort=lim.joints.effort * 0.05))
    assert any("torque" in p for p in problems(trajs["seed"], work, weak))
