"""The validator against deliberately broken trajectories: jumps at junctions, samples that
disagree with each other, a carried pawn brushing a neighbour (docs/timing.md, "The
validator"). Each break is rejected by the rule that names it, and every timing method's
output passes the same rules, checked here by an independent route too.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import independent
import numpy as np
import pytest

from scara_traj.planner import free_station, make_leg, plan_pairs, station_of
from scara_traj.timing import time_leg, time_plan
from scara_traj.timing.common import scurve_line, trapezoid_line
from scara_traj.timing.registry import method_names
from scara_traj.trajectory import DOF, Event, PolySegment, SegmentInfo, Trajectory
from scara_traj.validation import LimitSet, limit_set, validate
from scara_traj.validation.rules import JUMP_S, pair_violations

# --------------------------------------------------------------------------------------------
# helpers


def traj_of(segments, events=(), jerk=False, places=()) -> Trajectory:
    info = tuple(SegmentInfo("leg", "a", "b") for _ in segments)
    return Trajectory(tuple(segments), info, tuple(events), "test", jerk, tuple(places))


def rules(report) -> set[str]:
    return {v.rule for v in report.violations}


def of_rule(report, rule: str) -> list:
    return [v for v in report.violations if v.rule == rule]


def poly(q0, v0=None, a0=None, duration_s: float = 0.1) -> PolySegment:
    """One constant-acceleration piece from ``q0`` with velocity ``v0``, acceleration ``a0``."""
    c = np.zeros((1, DOF, 4))
    c[0, :, 0] = q0
    c[0, :, 1] = 0.0 if v0 is None else v0
    c[0, :, 2] = 0.0 if a0 is None else a0
    return PolySegment(np.array([0.0, duration_s]), c)


def j4(value: float) -> np.ndarray:
    out = np.zeros(DOF)
    out[3] = value
    return out


@dataclass(frozen=True)
class Scaled:
    """A segment whose velocity (``order`` 1) or acceleration (``order`` 2) is ``factor`` ×
    the derivative of what it reports one order below: a wrong segment formula."""

    inner: PolySegment
    order: int
    factor: float

    @property
    def duration_s(self) -> float:
        return self.inner.duration_s

    def sample(self, t):
        out = list(self.inner.sample(t))
        out[self.order] = out[self.order] * self.factor
        return tuple(out)

    def knot_times(self) -> np.ndarray:
        return self.inner.knot_times()

    def time_scaled(self, factor: float):
        return Scaled(self.inner.time_scaled(factor), self.order, self.factor)


@pytest.fixture(scope="module")
def lim(work) -> LimitSet:
    return limit_set(work)


# --------------------------------------------------------------------------------------------
# continuity: jumps at a junction


def test_velocity_jump_at_a_junction(work, lim):
    q = work.q_clear["c5"]
    # J4 turns from +1 to −1 rad/s at the junction, position continuous, no acceleration.
    first = poly(q - j4(0.1), j4(1.0))
    second = poly(q, j4(-1.0))
    report = validate(traj_of([first, second]), work, lim)
    assert rules(report) == {"continuity"}
    (v,) = report.violations
    assert v.joint == "J4"
    assert v.value == pytest.approx(2.0)
    assert v.time_s == pytest.approx(0.1)
    assert v.bound == pytest.approx(lim.joints.acceleration[3] * JUMP_S, rel=1e-3)
    assert "rad/s" in str(v)
    # Continuous (+1 into +1), the same junction passes.
    assert validate(traj_of([first, poly(q, j4(1.0))]), work, lim).ok


def test_j3_step_of_10_mm_between_two_segments(work, lim):
    q = np.array(work.q_clear["c5"])
    up = q.copy()
    up[2] -= 0.010  # 10 mm higher, still above clearance
    report = validate(traj_of([PolySegment.hold(q, 0.1), PolySegment.hold(up, 0.1)]), work, lim)
    assert rules(report) == {"continuity"}
    (v,) = report.violations
    assert v.joint == "J3"
    assert v.value == pytest.approx(0.010)
    assert v.time_s == pytest.approx(0.1)
    assert str(v).startswith("continuity J3 limit broken at t=0.1000 s: 0.01 m")
    # A step below what J3 can move in a microsecond is a rounding, not a jump.
    tiny = q.copy()
    tiny[2] -= 0.5 * lim.joints.velocity[2] * JUMP_S
    assert validate(traj_of([PolySegment.hold(q, 0.1), PolySegment.hold(tiny, 0.1)]), work, lim).ok


def test_jump_from_c1_to_c9_between_two_holds(work, lim):
    places = [(n, *work.robot_xy(n)) for n in ("c1", "c9")]
    holds = [PolySegment.hold(work.q_pick["c1"], 0.05), PolySegment.hold(work.q_pick["c9"], 0.05)]
    report = validate(traj_of(holds, places=places), work, lim)
    assert rules(report) == {"continuity"}
    assert {v.joint for v in report.violations} == {"J1", "J2"}
    for v in report.violations:
        j = int(v.joint[1]) - 1
        assert v.value == pytest.approx(abs(work.q_pick["c9"][j] - work.q_pick["c1"][j]))
        assert v.time_s == pytest.approx(0.05)
    # Each hold alone is valid: the rule is about the junction.
    for hold in holds:
        assert validate(traj_of([hold], places=places), work, lim).ok
    # As two dwells of a cycle (magnet off on c1, on at c9) the jump is still named.
    events = [Event(0.0, "magnet_off", "c1", 0.05), Event(0.05, "magnet_on", "c9", 0.05)]
    dwells = validate(traj_of(holds, events, places=places), work, lim)
    assert {v.joint for v in of_rule(dwells, "continuity")} == {"J1", "J2"}


def test_acceleration_jump_only_matters_when_jerk_limited(work, lim):
    q = work.q_clear["c5"]
    a = 10.0  # J4 [rad/s²], far inside its bound
    first = poly(q, None, j4(a), 0.05)
    q1, v1, _ = first.end_state()
    second = poly(q1, v1, j4(-a), 0.05)  # q and q̇ continuous, q̈ jumps by 2a
    jerky = validate(traj_of([first, second], jerk=True), work, lim)
    assert rules(jerky) == {"continuity"}
    (v,) = jerky.violations
    assert v.joint == "J4"
    assert v.value == pytest.approx(2 * a)
    assert v.time_s == pytest.approx(0.05)
    assert "rad/s^2" in str(v)
    # For an acceleration-limited method an acceleration jump is allowed.
    assert validate(traj_of([first, second], jerk=False), work, lim).ok


def test_velocity_jump_inside_one_segment_at_a_knot(work, lim):
    """A PolySegment whose two pieces disagree at their common break."""
    q = work.q_clear["c5"]
    c = np.zeros((2, DOF, 4))
    c[:, :, 0] = q
    c[0, 3, 1] = 0.5
    c[1, 3, 0] = q[3] + 0.05
    c[1, 3, 1] = -0.5
    seg = PolySegment(np.array([0.0, 0.1, 0.2]), c)
    report = validate(traj_of([seg]), work, lim)
    assert rules(report) == {"continuity"}
    assert report.violations[0].value == pytest.approx(1.0, rel=1e-6)


# --------------------------------------------------------------------------------------------
# consistency: samples that disagree with each other


def test_velocity_twice_the_derivative_of_position(work):
    slow = limit_set(work, 0.25)  # doubled, the velocity stays inside the full limit
    q0 = work.q_clear["c5"]
    seg = trapezoid_line(q0, q0 + j4(1.0), slow)
    lim = limit_set(work)
    assert validate(traj_of([seg]), work, lim).ok
    report = validate(traj_of([Scaled(seg, 1, 2.0)]), work, lim)
    assert rules(report) == {"consistency"}
    (v,) = report.violations
    assert v.joint == "J4"
    assert v.value > 100 * v.bound


def test_acceleration_inconsistent_with_velocity_jerk_limited(work):
    lim = limit_set(work)
    q0 = work.q_clear["c5"]
    seg = scurve_line(q0, q0 + j4(1.0), limit_set(work, 0.5))
    assert validate(traj_of([seg], jerk=True), work, lim).ok
    report = validate(traj_of([Scaled(seg, 2, 1.5)], jerk=True), work, lim)
    assert rules(report) == {"consistency"}
    assert {v.joint for v in report.violations} == {"J4"}


def test_toppra_style_reversal_without_rest_is_rejected(work, lim):
    """The shape of the toppra leg that once passed: J3 rising at 0.88 m/s straight into a
    descent at 0.88 m/s, one segment per direction and one segment for both."""
    q = work.q_pick["c5"]
    v = np.zeros(DOF)
    v[2] = -0.88  # up
    d = 0.02 / 0.88
    rise = poly(q, v, None, d)
    top, _, _ = rise.end_state()
    fall = poly(top, -v, None, d)
    report = validate(traj_of([rise, fall]), work, lim)
    assert "continuity" in rules(report)
    assert {x.joint for x in of_rule(report, "continuity")} == {"J3"}
    assert of_rule(report, "continuity")[0].value == pytest.approx(1.76)


def test_pair_rules_on_hand_made_samples(work, lim):
    """The tolerances on their own: a trapezoid sampled at 1 kHz is consistent; the same
    samples with one velocity nudged by more than A·h²/4 / h are not."""
    q0 = work.q_clear["c5"]
    seg = trapezoid_line(q0, q0 + j4(1.0), lim)
    s = traj_of([seg]).dense_samples(1000.0)
    assert pair_violations(s, lim.joints, False) == []
    qd = s.qd.copy()
    gaps = np.diff(s.t)
    i = next(k for k in range(len(gaps) // 3, len(gaps)) if min(gaps[k - 1], gaps[k]) > 1e-4)
    h = s.t[i + 1] - s.t[i]
    qd[i, 3] += lim.joints.acceleration[3] * h  # Δq off by A·h²/2: twice the bound
    broken = replace(s, qd=qd)
    found = pair_violations(broken, lim.joints, False)
    assert {(v.rule, v.joint) for v in found} == {("consistency", "J4")}


# --------------------------------------------------------------------------------------------
# pawn bodies


def _carry_with_pawn_near(work, lim, name: str, dx_m: float, dy_m: float = 0.0):
    """A seed carry s1,1 → c5, another pawn's place (dx, dy) from ``name`` [m]."""
    leg = make_leg(
        station_of(work, "s1,1"),
        station_of(work, "c5"),
        src_down=True,
        dst_down=True,
        carrying=True,
    )
    traj = time_leg(leg, work, "seed", lim)
    x, y = work.robot_xy(name)
    return replace(traj, places=(*traj.places, ("neighbour", x + dx_m, y + dy_m)))


def test_carried_pawn_brushing_a_neighbour(work, lim):
    r = work.cell.pawn_radius_m
    h = work.cell.pawn_height_m
    # 15 mm apart: the discs (radius 10 mm) overlap; set down on c5, the carried pawn's
    # bottom reaches the table, 8 mm below the neighbour's top.
    traj = _carry_with_pawn_near(work, lim, "c5", 0.015)
    report = validate(traj, work, lim)
    assert rules(report) == {"pawn-clearance"}
    (v,) = report.violations
    assert v.value == pytest.approx(-h, abs=1e-9)  # 8 mm below the neighbour's top
    assert v.bound == work.cell.pawn_gap_m
    assert v.time_s == pytest.approx(traj.duration_s, abs=0.05)
    # The discs just apart (centres 2 r + 1 mm), or the pawn not carried: valid.
    assert validate(_carry_with_pawn_near(work, lim, "c5", 2 * r + 0.001), work, lim).ok
    assert validate(replace(traj, events=()), work, lim).ok


def test_neighbour_overlapping_the_source(work, lim):
    """Lifted off s1,1 next to a pawn 12 mm away: the rise breaks the gap at its start."""
    traj = _carry_with_pawn_near(work, lim, "s1,1", 0.0, 0.012)
    report = validate(traj, work, lim)
    assert rules(report) == {"pawn-clearance"}
    (v,) = report.violations
    assert v.value == pytest.approx(-work.cell.pawn_height_m, abs=1e-9)
    assert v.time_s < 0.01  # at the start of the rise


# --------------------------------------------------------------------------------------------
# every method's output passes the rules, by an independent route


def _legs(work):
    s13 = station_of(work, "s1,3")
    specs = [
        (station_of(work, "s1,1"), station_of(work, "c5"), True),
        (station_of(work, "c9"), station_of(work, "s2,5"), False),
        (s13, free_station(work, s13.x_m, s13.y_m, "on s1,3"), True),  # same x/y
        (s13, free_station(work, s13.x_m + 0.001, s13.y_m, "near s1,3"), True),
    ]
    return [make_leg(a, b, src_down=True, dst_down=True, carrying=c) for a, b, c in specs]


def _finite_difference_problems(traj: Trajectory, limits: LimitSet) -> list[str]:
    """np.gradient of positions (and velocities, jerk-limited) resampled at 4 kHz against
    the reported derivative: a central difference is off by at most A·h/2 (J·h/2) when the
    derivative it estimates changes at most at rate A (J)."""
    s = traj.sample_uniform(4000.0)
    h = float(s.t[1] - s.t[0])
    lim = limits.joints
    out = []
    checks = [("velocity", s.q, s.qd, lim.acceleration)]
    if traj.jerk_limited:
        checks.append(("acceleration", s.qd, s.qdd, lim.jerk))
    for name, x, dx, rate in checks:
        err = np.abs(np.gradient(x, s.t, axis=0) - dx)
        if np.any(err > rate * h / 2 * (1 + 1e-6) + 1e-9):
            out.append(f"{name}: np.gradient off by {err.max():.3g}")
    # Velocity changes at most A·h per step (no jump hides between samples).
    if np.any(np.abs(np.diff(s.qd, axis=0)) > lim.acceleration * h * (1 + 1e-6) + 1e-9):
        out.append("velocity jumps")
    return out


@pytest.mark.parametrize("method", method_names())
def test_every_method_passes_the_new_rules_independently(work, lim, method):
    for leg in _legs(work):
        traj = time_leg(leg, work, method, lim)
        assert _finite_difference_problems(traj, lim) == [], leg.label
        if leg.dst.name in work.locations:  # it checks events against cell locations
            assert independent.problems(traj, work, lim, torque=False) == [], leg.label


@pytest.mark.parametrize("method", method_names())
def test_every_method_cycle_is_continuous_at_its_dwells(work, lim, method):
    plan = plan_pairs(
        [
            (station_of(work, "s1,1"), station_of(work, "c1")),
            (station_of(work, "s2,1"), station_of(work, "c9")),
        ],
        station_of(work, "c5"),
        work.cell.dwell_s,
    )
    traj = time_plan(plan, work, method, lim)
    assert _finite_difference_problems(traj, lim) == []
    # The junctions the new rules look at are there: legs into dwells and back.
    assert sum(i.kind == "dwell" for i in traj.info) == 4
