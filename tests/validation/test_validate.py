"""Dense validation (docs/models.md): a valid cycle passes, and each rule fires on its own."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from scara_traj.cell import Workcell
from scara_traj.errors import ConfigError, LimitViolation
from scara_traj.kinematics import forward, inverse
from scara_traj.planner import plan_pairs, station_of
from scara_traj.timing import time_plan
from scara_traj.timing.common import scurve_line, trapezoid_line
from scara_traj.trajectory import DOF, Event, PolySegment, SegmentInfo, Trajectory
from scara_traj.validation import LimitSet, limit_set, require_valid, validate

# --------------------------------------------------------------------------------------------
# helpers


def traj_of(segments, events=(), jerk=False, method="test", places=()) -> Trajectory:
    info = tuple(SegmentInfo("leg", "a", "b") for _ in segments)
    return Trajectory(tuple(segments), info, tuple(events), method, jerk, tuple(places))


def rules(report) -> set[str]:
    return {v.rule for v in report.violations}


def joints_of(report, rule: str) -> set[str | None]:
    return {v.joint for v in report.violations if v.rule == rule}


def scaled_limits(lim: LimitSet, field: str, joint: int, factor: float) -> LimitSet:
    """``lim`` with one joint's ``field`` (velocity, acceleration, jerk) multiplied."""
    arr = np.array(getattr(lim.joints, field))
    arr[joint] *= factor
    return replace(lim, joints=replace(lim.joints, **{field: arr}))


def huge_rate_limits(lim: LimitSet, payload_kg: float) -> LimitSet:
    """Velocity, acceleration, jerk and retention bounds out of the way (torque stays)."""
    j = lim.joints
    return replace(
        lim,
        joints=replace(
            j, velocity=j.velocity * 1e3, acceleration=j.acceleration * 1e3, jerk=j.jerk * 1e3
        ),
        payload_kg=payload_kg,
        retention_accel_m_s2=1e6,
    )


def with_j3(q, j3: float) -> np.ndarray:
    q = np.array(q, dtype=float)
    q[2] = j3
    return q


def const_velocity(q_mid: np.ndarray, v: np.ndarray, half: float) -> PolySegment:
    """Constant velocity ``v`` through ``q_mid`` at t = ``half`` (duration 2 half)."""
    c = np.zeros((1, DOF, 4))
    c[0, :, 0] = q_mid - v * half
    c[0, :, 1] = v
    return PolySegment(np.array([0.0, 2 * half]), c)


@pytest.fixture(scope="module")
def lim(work) -> LimitSet:
    return limit_set(work)


@pytest.fixture(scope="module")
def seed_plan_traj(work, lim) -> Trajectory:
    plan = plan_pairs(
        [
            (station_of(work, "s1,1"), station_of(work, "c1")),
            (station_of(work, "s2,1"), station_of(work, "c5")),
        ],
        station_of(work, "c5"),
        work.cell.dwell_s,
    )
    return time_plan(plan, work, "seed", lim, validate=False)


# --------------------------------------------------------------------------------------------
# valid trajectories


def test_seed_plan_is_valid(work, lim, seed_plan_traj):
    report = validate(seed_plan_traj, work, lim)
    assert report.ok, report.violations
    assert report.violations == ()
    assert report.samples >= seed_plan_traj.duration_s * 1000
    assert require_valid(seed_plan_traj, work, lim).ok
    report.raise_if_invalid()  # no exception
    # Every ratio within its bound, every key present.
    keys = {f"{r} J{j}" for r in ("velocity", "acceleration", "torque") for j in range(1, 5)}
    assert keys | {"retention"} <= set(report.ratios)
    assert "jerk J1" not in report.ratios  # seed is not jerk-limited
    assert all(r.ratio <= 1 + 1e-6 for r in report.ratios.values())


def test_active_bounds_of_seed_plan(work, lim, seed_plan_traj):
    report = validate(seed_plan_traj, work, lim)
    active = report.active()
    assert "velocity" in active
    assert "acceleration" in active
    assert "jerk" not in active
    # Ordered as documented; a threshold above 1 lists nothing.
    order = ("velocity", "acceleration", "jerk", "torque", "retention")
    assert list(active) == sorted(active, key=order.index)
    assert report.active(threshold=1.5) == ()
    assert report.ratios["velocity J1"].ratio == pytest.approx(1.0, abs=1e-6)


def test_merged_reports_are_those_of_the_joined_trajectory(work, lim, seed_plan_traj):
    """Two halves validated apart and merged: the worst use of each bound, the violations and
    the samples of both, as one validation of the whole (bench's active limits)."""
    k = len(seed_plan_traj.segments) // 2
    first = seed_plan_traj.segment_slice(0, k)
    second = seed_plan_traj.segment_slice(k, len(seed_plan_traj.segments))
    a, b = validate(first, work, lim), validate(second, work, lim)
    both = validate(seed_plan_traj, work, lim)
    merged = a.merged(b)
    assert merged.samples == a.samples + b.samples and merged.ok
    assert set(merged.ratios) == set(both.ratios)
    for key, r in both.ratios.items():
        assert merged.ratios[key].ratio == pytest.approx(r.ratio, rel=1e-9, abs=1e-12), key
    assert merged.active() == both.active()
    slower = validate(seed_plan_traj, work, scaled_limits(lim, "velocity", 0, 0.5))
    assert rules(a.merged(slower)) == rules(slower) == {"velocity"}


def test_validation_at_lower_speed_against_full_speed_limits(work, seed_plan_traj):
    # A trajectory timed at full speed breaks the limits of speed 0.5.
    slow = limit_set(work, 0.5)
    report = validate(seed_plan_traj, work, slow)
    assert {"velocity", "acceleration"} <= rules(report)


# --------------------------------------------------------------------------------------------
# one test per rule


def test_position_rule(work, lim):
    q0 = work.q_pick["c5"]
    j3_max = work.robot.limits.position_max[2]
    seg = trapezoid_line(q0, with_j3(q0, j3_max + 0.005), lim)  # J3 down, past its stroke
    report = validate(traj_of([seg]), work, lim)
    assert rules(report) == {"position"}
    (v,) = report.violations
    assert v.joint == "J3"
    assert v.value == pytest.approx(j3_max + 0.005)
    assert v.bound == pytest.approx(j3_max)
    assert v.time_s == pytest.approx(seg.duration_s, abs=2e-3)


def test_position_rule_lower_bound(work, lim):
    q0 = work.q_clear["c5"]
    seg = trapezoid_line(q0, with_j3(q0, -0.01), lim)  # J3 up, above its top
    report = validate(traj_of([seg]), work, lim)
    assert rules(report) == {"position"}
    assert report.violations[0].joint == "J3"
    assert report.violations[0].bound == pytest.approx(0.0)


def test_velocity_rule(work, lim):
    q0 = work.q_clear["c5"]
    q1 = np.array(q0)
    q1[3] += 6.0  # J4 alone, long enough to cruise
    fast = scaled_limits(lim, "velocity", 3, 1.5)
    seg = trapezoid_line(q0, q1, fast)
    report = validate(traj_of([seg]), work, lim)
    assert rules(report) == {"velocity"}
    (v,) = report.violations
    assert v.joint == "J4"
    assert abs(v.value) == pytest.approx(1.5 * lim.joints.velocity[3], rel=1e-6)
    assert v.bound == pytest.approx(lim.joints.velocity[3])
    # The same motion timed at the real limits passes.
    assert validate(traj_of([trapezoid_line(q0, q1, lim)]), work, lim).ok


def test_acceleration_rule(work, lim):
    q0 = work.q_clear["c5"]
    q1 = with_j3(q0, 0.05)  # J3 up by 0.1 m, above clearance
    fast = scaled_limits(lim, "acceleration", 2, 1.5)
    seg = trapezoid_line(q0, q1, fast)
    report = validate(traj_of([seg]), work, lim)
    assert rules(report) == {"acceleration"}
    (v,) = report.violations
    assert v.joint == "J3"
    assert abs(v.value) == pytest.approx(30.0, rel=1e-6)
    assert validate(traj_of([trapezoid_line(q0, q1, lim)]), work, lim).ok


def test_jerk_rule_only_for_jerk_limited(work, lim):
    q0 = work.q_clear["c5"]
    q1 = np.array(q0)
    q1[3] += 3.0
    jerky = scaled_limits(lim, "jerk", 3, 2.0)
    seg = scurve_line(q0, q1, jerky)
    report = validate(traj_of([seg], jerk=True), work, lim)
    assert rules(report) == {"jerk"}
    (v,) = report.violations
    assert v.joint == "J4"
    assert abs(v.value) == pytest.approx(2.0 * lim.joints.jerk[3], rel=1e-6)
    # Not jerk-limited: jerk is not checked, and nothing else is broken.
    plain = validate(traj_of([seg], jerk=False), work, lim)
    assert "jerk" not in rules(plain)
    assert plain.ok
    assert not any(k.startswith("jerk") for k in plain.ratios)
    # The S-curve at the real jerk limit passes as jerk-limited.
    assert validate(traj_of([scurve_line(q0, q1, lim)], jerk=True), work, lim).ok


def _carry_start(work, name: str, payload_limits: LimitSet):
    """Magnet on at rest at ``name``'s pick pose, then a slow rise to clearance."""
    slow = replace(
        payload_limits, joints=limit_set(work, 0.1).joints
    )  # 2 m/s² on J3: 5 kg stays within the J3 force
    rise = trapezoid_line(work.q_pick[name], work.q_clear[name], slow)
    return rise, Event(0.0, "magnet_on", name, 0.0)


def test_torque_rule_j3_heavy_payload(work):
    heavy = limit_set(work, payload_kg=5.0)
    rise = trapezoid_line(work.q_pick["s1,1"], work.q_clear["s1,1"], heavy)  # 20 m/s² up
    ev = Event(0.0, "magnet_on", "s1,1", 0.0)
    report = validate(traj_of([rise], [ev]), work, heavy)
    assert rules(report) == {"torque"}
    assert joints_of(report, "torque") == {"J3"}
    (v,) = report.violations
    mt = work.robot.quill.mass_kg + work.robot.tool.mass_kg + 5.0
    assert abs(v.value) == pytest.approx(mt * (20.0 + work.robot.gravity_m_s2), rel=1e-6)
    # The same motion with a pawn is fine, and so is the heavy payload with the magnet off.
    assert validate(traj_of([rise], [ev]), work, limit_set(work)).ok
    assert validate(traj_of([rise]), work, heavy).ok


def test_torque_rule_j1_heavy_payload(work, lim):
    """A fast J1 swing with 5 kg while carrying: J1 torque breaks, nothing else does.

    J2 moves against J1 (Δq2 = −M12/M22 Δq1) so that the coupling leaves J2's torque small.
    """
    from scara_traj.dynamics import closed_form_mass_matrix

    big = huge_rate_limits(lim, 5.0)
    rise, ev = _carry_start(work, "s1,1", big)
    q0 = work.q_clear["s1,1"]
    m = closed_form_mass_matrix(work.robot, q0, 5.0)
    q1 = np.array(q0)
    q1[0] += 0.05
    q1[1] -= 0.05 * m[0, 1] / m[1, 1]
    swing_limits = replace(
        big, joints=replace(big.joints, acceleration=np.array([250.0, 1e4, 1e4, 1e4]))
    )
    swing = trapezoid_line(q0, q1, swing_limits)
    report = validate(traj_of([rise, swing], [ev]), work, big)
    assert rules(report) == {"torque"}
    assert joints_of(report, "torque") == {"J1"}
    assert report.violations[0].time_s >= rise.duration_s
    # With the pawn only, the same swing is within the J1 torque limit.
    assert validate(traj_of([rise, swing], [ev]), work, replace(big, payload_kg=0.02)).ok


def test_retention_rule_only_while_carrying(work, lim):
    src, dst = "s1,1", "c2"  # a long swing: 1.4 × the retention bound at full speed
    rise = trapezoid_line(work.q_pick[src], work.q_clear[src], lim)
    transit = trapezoid_line(work.q_clear[src], work.q_clear[dst], lim)  # full speed
    ev = Event(0.0, "magnet_on", src, 0.0)
    carried = validate(traj_of([rise, transit], [ev]), work, lim)
    assert rules(carried) == {"retention"}
    (v,) = carried.violations
    assert v.joint is None
    assert v.value > lim.retention_accel_m_s2
    assert v.bound == lim.retention_accel_m_s2
    assert v.time_s >= rise.duration_s - 1e-9
    # The same motion with the magnet off passes.
    empty = validate(traj_of([rise, transit]), work, lim)
    assert empty.ok
    assert empty.ratios["retention"].ratio == 0.0


def test_magnet_position_rule(work, lim):
    # The tool rests above s1,1 at clearance height while the magnet switches on.
    hold = PolySegment.hold(work.q_clear["s1,1"], 0.2)
    report = validate(traj_of([hold], [Event(0.05, "magnet_on", "s1,1", 0.05)]), work, lim)
    assert rules(report) == {"magnet-position"}
    v = report.violations[0]
    assert v.value == pytest.approx(work.cell.clearance_m, abs=1e-9)
    assert v.time_s == pytest.approx(0.05)
    # Resting on another location than the event names.
    # (A magnet_off, so that no carried pawn is low away from its source.)
    hold = PolySegment.hold(work.q_pick["c5"], 0.2)
    report = validate(traj_of([hold], [Event(0.05, "magnet_off", "c4", 0.05)]), work, lim)
    assert rules(report) == {"magnet-position"}
    assert report.violations[0].value == pytest.approx(work.cell.grid_pitch_m, abs=1e-9)
    # On the right location, it passes.
    assert validate(traj_of([hold], [Event(0.05, "magnet_off", "c5", 0.05)]), work, lim).ok
    assert validate(traj_of([hold], [Event(0.05, "magnet_on", "c5", 0.05)]), work, lim).ok


def test_magnet_rest_rule(work, lim):
    # J3 passes through the pick height of s1,1 at 0.01 m/s when the magnet switches.
    v = np.array([0.0, 0.0, 0.01, 0.0])
    seg = const_velocity(work.q_pick["s1,1"], v, 0.1)
    report = validate(traj_of([seg], [Event(0.1, "magnet_on", "s1,1", 0.0)]), work, lim)
    assert rules(report) == {"magnet-rest"}
    assert report.violations[0].value == pytest.approx(0.01)
    # At rest at the same place it passes.
    hold = PolySegment.hold(work.q_pick["s1,1"], 0.2)
    assert validate(traj_of([hold], [Event(0.1, "magnet_on", "s1,1", 0.0)]), work, lim).ok


def test_magnet_rest_through_the_dwell(work, lim):
    # The magnet switches at rest on c5, but during its 0.2 s dwell the tool goes up 20 mm
    # and back down, at rest again when the dwell ends (docs/models.md: at rest while it switches).
    q = work.q_pick["c5"]
    up = trapezoid_line(q, work.q_clear["c5"], lim)
    down = trapezoid_line(work.q_clear["c5"], q, lim)
    rest = PolySegment.hold(q, 0.2 - up.duration_s - down.duration_s)
    traj = traj_of([up, down, rest], [Event(0.0, "magnet_off", "c5", 0.2)])
    assert traj.duration_s == pytest.approx(0.2)
    report = validate(traj, work, lim)
    assert rules(report) & {"magnet-rest", "magnet-position"}


def test_vertical_rule(work, lim):
    # From s1,1 to s1,2 at pick height: the tool slides 35 mm below clearance.
    seg = trapezoid_line(work.q_pick["s1,1"], work.q_pick["s1,2"], lim)
    report = validate(traj_of([seg]), work, lim)
    assert rules(report) == {"vertical"}
    v = report.violations[0]
    assert v.value == pytest.approx(0.0175, abs=1e-3)  # half way between the slots
    assert v.bound == work.cell.vertical_drift_m
    # The same move at clearance height is fine.
    seg = trapezoid_line(work.q_clear["s1,1"], work.q_clear["s1,2"], lim)
    assert validate(traj_of([seg]), work, lim).ok


def test_vertical_rule_tolerates_small_drift(work, lim):
    # 0.3 mm of x/y drift below clearance is within the 0.5 mm bound.
    x, y = work.robot_xy("c5")
    q0 = work.q_pick["c5"]
    q1 = inverse(work.robot.geometry, np.array([x + 0.0003, y, work.cell.pick_z_m + 0.005, 0.0]))
    q1[3] = q0[3]
    seg = trapezoid_line(q0, q1, lim)
    assert validate(traj_of([seg]), work, lim).ok
    q2 = inverse(work.robot.geometry, np.array([x + 0.002, y, work.cell.pick_z_m + 0.005, 0.0]))
    q2[3] = q0[3]
    report = validate(traj_of([trapezoid_line(q0, q2, lim)]), work, lim)
    assert rules(report) == {"vertical"}


def _carry_via(work, lim, src, via, dst, via_j3):
    """Carry a pawn src → dst with a dip to tool J3 ``via_j3`` above ``via`` on the way."""
    q_via = with_j3(work.q_clear[via], via_j3)
    points = [
        work.q_pick[src],
        work.q_clear[src],
        work.q_clear[via],
        q_via,
        work.q_clear[via],
        work.q_clear[dst],
        work.q_pick[dst],
    ]
    segs = [trapezoid_line(a, b, lim) for a, b in zip(points[:-1], points[1:], strict=True)]
    end = sum(s.duration_s for s in segs)
    events = [Event(0.0, "magnet_on", src, 0.0), Event(end, "magnet_off", dst, 0.0)]
    return traj_of(segs, events)


def test_pawn_clearance_rule_over_another_location(work):
    """A carried pawn dipped over c1 on its way from s1,1 to c5: vertically over a place
    (so the vertical rule holds), but low enough to hit the pawn standing on c1."""
    lim = limit_set(work, 0.25)  # slow enough for the payload-retention limit
    h2 = work.robot.geometry.h2_m
    low_z = 0.018  # pawn bottom 0.010 m: 0.002 m above a pawn top, less than the gap
    traj = _carry_via(work, lim, "s1,1", "c1", "c5", h2 - low_z)
    report = validate(traj, work, lim)
    assert rules(report) == {"pawn-clearance"}
    (v,) = report.violations
    assert low_z - 2 * work.cell.pawn_height_m - 1e-9 <= v.value < work.cell.pawn_gap_m
    assert v.bound == work.cell.pawn_gap_m
    starts = traj.segment_times()
    assert starts[2] <= v.time_s <= starts[4]  # during the dip over c1
    # A shallower dip (pawn bottom 0.006 m above the pawn top) is fine.
    ok_z = 2 * work.cell.pawn_height_m + work.cell.pawn_gap_m + 0.001
    assert validate(_carry_via(work, lim, "s1,1", "c1", "c5", h2 - ok_z), work, lim).ok
    # The same dip with the magnet off breaks nothing.
    empty = replace(traj, events=())
    assert validate(empty, work, lim).ok


def test_pawn_clearance_rule_low_clearance_cell(robot, cell):
    """A cell whose clearance height (0.018 m) is below the pawn's need (0.021 m): a carry at
    0.019 m tool height keeps the vertical rule but breaks the pawn clearance."""
    low = Workcell.build(robot, replace(cell, clearance_m=0.010))
    assert low.cell.clear_z_m == pytest.approx(0.018)
    lim = limit_set(low, 0.25)
    h2 = robot.geometry.h2_m
    z = 0.019
    src, dst = "s1,1", "c5"
    points = [
        low.q_pick[src],
        with_j3(low.q_pick[src], h2 - z),
        with_j3(low.q_pick[dst], h2 - z),
        low.q_pick[dst],
    ]
    segs = [trapezoid_line(a, b, lim) for a, b in zip(points[:-1], points[1:], strict=True)]
    end = sum(s.duration_s for s in segs)
    events = [Event(0.0, "magnet_on", src, 0.0), Event(end, "magnet_off", dst, 0.0)]
    pose = forward(robot.geometry, segs[1].sample(np.linspace(0, segs[1].duration_s, 9))[0])
    np.testing.assert_allclose(pose[:, 2], z, atol=1e-12)
    report = validate(traj_of(segs, events), low, lim)
    assert rules(report) == {"pawn-clearance"}
    assert report.violations[0].value == pytest.approx(z - 2 * cell.pawn_height_m, abs=1e-9)


# --------------------------------------------------------------------------------------------
# messages and limit sets


def test_violation_message_names_rule_joint_time_value(work, lim):
    q0 = work.q_clear["c5"]
    q1 = np.array(q0)
    q1[3] += 6.0
    seg = trapezoid_line(q0, q1, scaled_limits(lim, "velocity", 3, 1.5))
    report = validate(traj_of([seg]), work, lim)
    (v,) = report.violations
    assert isinstance(v, LimitViolation)
    msg = str(v)
    assert "velocity" in msg
    assert "J4" in msg
    assert f"t={v.time_s:.4f}" in msg
    assert f"{v.value:.6g}" in msg
    assert f"{v.bound:.6g}" in msg
    assert "rad/s" in msg
    with pytest.raises(LimitViolation, match="velocity J4"):
        report.raise_if_invalid()
    with pytest.raises(LimitViolation):
        require_valid(traj_of([seg]), work, lim)


def test_cartesian_violation_message_has_no_joint(work, lim):
    seg = trapezoid_line(work.q_pick["s1,1"], work.q_pick["s1,2"], lim)
    (v,) = validate(traj_of([seg]), work, lim).violations
    assert v.joint is None
    assert str(v).startswith("vertical limit broken at t=")


def test_limit_set_scales_rates_not_physics(work):
    full = limit_set(work)
    half = limit_set(work, 0.5, payload_kg=2.0)
    np.testing.assert_allclose(half.joints.velocity, 0.5 * full.joints.velocity)
    np.testing.assert_allclose(half.joints.acceleration, 0.5 * full.joints.acceleration)
    np.testing.assert_allclose(half.joints.jerk, 0.5 * full.joints.jerk)
    np.testing.assert_allclose(half.joints.effort, full.joints.effort)
    assert half.retention_accel_m_s2 == full.retention_accel_m_s2
    assert half.speed == 0.5
    assert half.payload_kg == 2.0
    assert full.payload_kg == work.cell.pawn_mass_kg
    assert limit_set(work, payload_kg=work.robot.payload_max_kg).payload_kg == 5.0
    assert limit_set(work, payload_kg=0.0).payload_kg == 0.0


@pytest.mark.parametrize("speed", [0.0, 1.5, -0.2, float("nan")])
def test_limit_set_rejects_bad_speed(work, speed):
    with pytest.raises(ConfigError):
        limit_set(work, speed)


@pytest.mark.parametrize("payload", [-1.0, 5.0001, 100.0, float("inf")])
def test_limit_set_rejects_bad_payload(work, payload):
    with pytest.raises(ConfigError, match="payload"):
        limit_set(work, payload_kg=payload)


def test_pawn_clearance_uses_the_pawn_radius_of_the_cell(work, robot, cell):
    """A carry set down on c5 is valid with 10 mm pawns; with 30 mm pawns its disc overlaps
    those of c5's neighbours 50 mm away, and the descent breaks the gap."""
    lim = limit_set(work)
    plan = plan_pairs(
        [(station_of(work, "s1,1"), station_of(work, "c5"))], station_of(work, "c5"), cell.dwell_s
    )
    traj = replace(time_plan(plan, work, "seed", lim), places=())  # every cell location
    assert validate(traj, work, lim).ok
    wide = Workcell.build(robot, replace(cell, pawn_radius_m=0.03))
    report = validate(traj, wide, lim)
    assert rules(report) == {"pawn-clearance"}
    (v,) = report.violations
    assert v.value == pytest.approx(-cell.pawn_height_m, abs=1e-9)
