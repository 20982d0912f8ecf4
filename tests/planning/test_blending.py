"""The blend below clearance height: J1, J2 start before the rise ends, within the drift bound."""

from __future__ import annotations

import numpy as np
import pytest
from independent import assert_valid

from scara_traj.kinematics import forward
from scara_traj.planner import make_leg, station_of
from scara_traj.timing import time_leg
from scara_traj.timing.paths import leg_path
from scara_traj.validation import limit_set

PAIRS = [("s1,1", "c5"), ("s2,5", "c1"), ("s1,5", "c3"), ("s2,1", "c9")]


@pytest.fixture(scope="module")
def lim(work):
    return limit_set(work)


def _drift_below_clearance(work, traj, src, dst):
    s = traj.dense_samples(4000.0)
    pose = forward(work.robot.geometry, s.q)
    low = pose[:, 2] < work.cell.clear_z_m - 1e-9
    ends = np.array([work.robot_xy(src), work.robot_xy(dst)])
    d = np.hypot(pose[low, 0, None] - ends[None, :, 0], pose[low, 1, None] - ends[None, :, 1])
    moving = np.abs(s.qd[low, :2]).max(axis=1) > 1e-6
    return d.min(axis=1), moving


@pytest.mark.parametrize("method", ["toppra", "ruckig"])
@pytest.mark.parametrize(("src", "dst"), PAIRS)
def test_arm_moves_below_clearance_within_drift(work, lim, method, src, dst):
    leg = make_leg(
        station_of(work, src), station_of(work, dst), src_down=True, dst_down=True, carrying=True
    )
    traj = time_leg(leg, work, method, lim)
    assert_valid(traj, work, lim)
    drift, moving = _drift_below_clearance(work, traj, src, dst)
    # The blend is real: J1/J2 move while the tool is still below clearance height ...
    assert moving.any()
    # ... and the tool's x/y never leaves the vertical-drift disc there.
    assert drift.max() <= work.cell.vertical_drift_m * (1 + 1e-6)
    assert drift[moving].max() > 0.25 * work.cell.vertical_drift_m


@pytest.mark.parametrize("method", ["toppra", "ruckig"])
def test_blend_shortens_the_leg(work, lim, method):
    """On a short move the blend saves over 10 % against the stop-and-go baseline."""
    leg = make_leg(
        station_of(work, "s1,1"),
        station_of(work, "c5"),
        src_down=True,
        dst_down=True,
        carrying=False,
    )
    base = "seed" if method == "toppra" else "seed-scurve"
    assert (
        time_leg(leg, work, method, lim).duration_s
        < 0.9 * time_leg(leg, work, base, lim).duration_s
    )


def test_blended_path_starts_below_clearance(work):
    leg = make_leg(
        station_of(work, "s1,1"),
        station_of(work, "c9"),
        src_down=True,
        dst_down=True,
        carrying=True,
    )
    j3_clear = leg.waypoints[1, 2]
    plain = leg_path(leg, 0.06)
    blended = leg_path(leg, 0.06, 0.0, work.robot.geometry, 0.00045)
    t_plain = next(p for p in plain.pieces if p.kind == "transit")
    t_blend = next(p for p in blended.pieces if p.kind == "transit")
    assert t_plain.a[2] == pytest.approx(j3_clear)
    assert t_blend.a[2] > j3_clear + 1e-4  # J3 positive is downward: below clearance
    assert t_blend.b[2] > j3_clear + 1e-4
    # Where the blended transit crosses clearance height, the tool has drifted ≤ 0.45 mm.
    s = np.linspace(t_blend.s0, t_blend.s1, 20001)
    q = blended(s)
    low = q[:, 2] > j3_clear
    xy0 = forward(work.robot.geometry, leg.waypoints[0])[:2]
    xy1 = forward(work.robot.geometry, leg.waypoints[-1])[:2]
    p = forward(work.robot.geometry, q[low])[:, :2]
    drift = np.minimum(np.hypot(*(p - xy0).T), np.hypot(*(p - xy1).T))
    assert drift.max() <= 0.00045 + 1e-9
    # C1 at the junctions.
    for sj in blended.junctions:
        left, right = blended(np.array([sj - 1e-9]), 1), blended(np.array([sj]), 1)
        np.testing.assert_allclose(left, right, atol=1e-6)
