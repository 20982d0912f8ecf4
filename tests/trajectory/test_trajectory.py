"""Trajectory types: PolySegment / PathSegment sampling, time scaling, Trajectory assembly,
and the geometric leg path of the toppra method."""

from __future__ import annotations

import numpy as np
import pytest
from hyp import examples
from hypothesis import given, settings
from hypothesis import strategies as st

from scara_traj.planner import make_leg, plan_pairs, station_of
from scara_traj.timing import time_leg, time_plan
from scara_traj.timing.common import scurve_line, trapezoid_line
from scara_traj.timing.paths import leg_path
from scara_traj.timing.registry import method_names
from scara_traj.timing.toppra_ import parametrize
from scara_traj.trajectory import (
    DOF,
    SEGMENT_KINDS,
    Event,
    PathSegment,
    PolySegment,
    SegmentInfo,
    Trajectory,
    concatenate,
)
from scara_traj.validation import limit_set

# --------------------------------------------------------------------------------------------
# helpers


def random_c2_poly(rng: np.random.Generator, pieces: int = 6) -> PolySegment:
    """A random piecewise cubic, C² continuous: random jerks integrated piece by piece."""
    durations = rng.uniform(0.02, 0.2, pieces)
    breaks = np.concatenate([[0.0], np.cumsum(durations)])
    coeffs = np.zeros((pieces, DOF, 4))
    p = rng.uniform(-1, 1, DOF)
    v = rng.uniform(-2, 2, DOF)
    a = rng.uniform(-10, 10, DOF)
    for k, d in enumerate(durations):
        j = rng.uniform(-200, 200, DOF)
        coeffs[k] = np.stack([p, v, a, j], axis=1)
        p, v, a = (
            p + d * (v + d * (a / 2 + d * j / 6)),
            v + d * (a + d * j / 2),
            a + d * j,
        )
    return PolySegment(breaks, coeffs)


def interior_times(breaks: np.ndarray, per_piece: int, margin: float) -> np.ndarray:
    """Times strictly inside each piece, at least ``margin`` from its ends."""
    out = []
    for t0, t1 in zip(breaks[:-1], breaks[1:], strict=True):
        if t1 - t0 > 2.5 * margin:
            out.append(np.linspace(t0 + margin, t1 - margin, per_piece))
    return np.concatenate(out)


def central_fd(sample, t: np.ndarray, h: float, order_in: int) -> tuple[np.ndarray, np.ndarray]:
    """Central difference of the ``order_in``-th output of ``sample`` and the next one."""
    plus = sample(t + h)[order_in]
    minus = sample(t - h)[order_in]
    return (plus - minus) / (2 * h), sample(t)[order_in + 1]


def assert_derivatives_match(sample, t: np.ndarray, h: float, rtol: float = 1e-5) -> None:
    for order in range(3):
        fd, exact = central_fd(sample, t, h, order)
        scale = max(1.0, float(np.max(np.abs(exact))))
        np.testing.assert_allclose(fd, exact, atol=rtol * scale, err_msg=f"order {order}")


HOLD = SegmentInfo("rest", "s1,1", "s1,1")


def hold_traj(q, duration, events=(), method="seed", jerk=False, info=HOLD) -> Trajectory:
    return Trajectory((PolySegment.hold(q, duration),), (info,), tuple(events), method, jerk)


# --------------------------------------------------------------------------------------------
# PolySegment


@pytest.mark.parametrize("seed", range(5))
def test_random_c2_poly_derivatives_match_finite_differences(seed):
    seg = random_c2_poly(np.random.default_rng(seed))
    h = 1e-6
    # Inside pieces: every order, jerk included.
    t = interior_times(seg.breaks, 7, 1e-4)
    assert_derivatives_match(seg.sample, t, h)
    # Across the breaks position, velocity and acceleration are continuous (C²), so the
    # differences of q and qd still match there.
    tb = seg.breaks[1:-1]
    for order in range(2):
        fd, exact = central_fd(seg.sample, tb, h, order)
        np.testing.assert_allclose(fd, exact, atol=1e-4 * max(1, np.max(np.abs(exact))))


@settings(max_examples=examples(25), deadline=None)
@given(
    q0=st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4),
    dq=st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4),
)
def test_scurve_line_derivatives_and_continuity(work, q0, dq):
    q0 = np.array(q0)
    dq = np.array(dq)
    dq[2] *= 0.1  # J3 in metres
    if np.max(np.abs(dq)) < 1e-3:
        dq[0] = 0.5
    lim = limit_set(work)
    seg = scurve_line(q0, q0 + dq, lim)
    # Rest to rest, from q0 to q1.
    q, qd, qdd, _ = seg.sample(np.array([0.0, seg.duration_s]))
    np.testing.assert_allclose(q[0], q0, atol=1e-12)
    np.testing.assert_allclose(q[1], q0 + dq, atol=1e-9)
    np.testing.assert_allclose(qd, 0.0, atol=1e-9)
    np.testing.assert_allclose(qdd, 0.0, atol=1e-6)
    # C²: left and right limits agree at every break.
    eps = 1e-10
    for tb in seg.breaks[1:-1]:
        left = seg.sample(np.array([tb - eps]))
        right = seg.sample(np.array([tb + eps]))
        for order in range(3):
            # Over 2 eps a derivative changes by at most 2 eps times the next one.
            slope = np.maximum(np.abs(left[order + 1]), np.abs(right[order + 1]))
            assert np.all(np.abs(left[order] - right[order]) <= 2.5 * eps * slope + 1e-9)
    h = 1e-7
    t = interior_times(seg.breaks, 5, 20 * h)
    if len(t):
        assert_derivatives_match(seg.sample, t, h, rtol=1e-4)


def test_trapezoid_line_derivatives(work):
    lim = limit_set(work)
    q0 = work.q_clear["s1,1"]
    q1 = work.q_clear["c9"]
    seg = trapezoid_line(q0, q1, lim)
    assert len(seg.breaks) == 4  # accelerate, cruise, decelerate
    t = interior_times(seg.breaks, 9, 1e-5)
    assert_derivatives_match(seg.sample, t, 1e-7)
    # Velocity is continuous everywhere (acceleration jumps at the breaks).
    for tb in seg.breaks[1:-1]:
        left = seg.sample(np.array([tb - 1e-12]))[1]
        right = seg.sample(np.array([tb + 1e-12]))[1]
        np.testing.assert_allclose(left, right, atol=1e-9)
    q, qd, _, _ = seg.sample(np.array([0.0, seg.duration_s]))
    np.testing.assert_allclose(q, [q0, q1], atol=1e-12)
    np.testing.assert_allclose(qd, 0.0, atol=1e-12)


@pytest.mark.parametrize("lam", [1.0, 0.7, 0.31])
def test_poly_time_scaled(lam):
    seg = random_c2_poly(np.random.default_rng(42))
    slow = seg.time_scaled(lam)
    assert slow.duration_s == pytest.approx(seg.duration_s / lam, rel=1e-12)
    t = np.linspace(0.0, seg.duration_s, 301)
    q, qd, qdd, qddd = seg.sample(t)
    qs, qds, qdds, qddds = slow.sample(t / lam)
    np.testing.assert_allclose(qs, q, atol=1e-12)
    np.testing.assert_allclose(qds, qd * lam, atol=1e-9)
    np.testing.assert_allclose(qdds, qdd * lam**2, atol=1e-9)
    np.testing.assert_allclose(qddds, qddd * lam**3, atol=1e-9)


@pytest.mark.parametrize("bad", [0.0, -0.5, 1.5])
def test_time_scaled_rejects_bad_factor(bad):
    with pytest.raises(ValueError):
        PolySegment.hold(np.zeros(4), 1.0).time_scaled(bad)


def test_poly_sample_clips_and_validates_shapes():
    seg = PolySegment.hold(np.array([1.0, 2.0, 0.1, 0.0]), 0.5)
    q, qd, _, _ = seg.sample(np.array([-1.0, 0.25, 7.0]))
    np.testing.assert_allclose(q, [[1.0, 2.0, 0.1, 0.0]] * 3)
    np.testing.assert_allclose(qd, 0.0)
    with pytest.raises(ValueError):
        PolySegment(np.array([0.0, 1.0, 2.0]), np.zeros((1, 4, 4)))


# --------------------------------------------------------------------------------------------
# PathSegment (toppra)


@pytest.fixture(scope="module")
def carry_leg(work):
    return make_leg(
        station_of(work, "s1,1"),
        station_of(work, "c5"),
        src_down=True,
        dst_down=True,
        carrying=True,
    )


@pytest.fixture(scope="module")
def path_segment(work, carry_leg) -> PathSegment:
    return parametrize(carry_leg, work, limit_set(work))


def test_path_segment_duration_and_ends(path_segment, carry_leg):
    seg = path_segment
    assert seg.duration_s == seg.times[-1]
    assert seg.duration_s > 0
    assert np.all(np.diff(seg.times) > 0)
    q, qd, _, _ = seg.sample(np.array([0.0, seg.duration_s]))
    np.testing.assert_allclose(q[0], carry_leg.waypoints[0], atol=1e-12)
    np.testing.assert_allclose(q[1], carry_leg.waypoints[-1], atol=1e-9)
    np.testing.assert_allclose(qd, 0.0, atol=1e-9)


def test_path_segment_derivatives_inside_intervals(path_segment):
    seg = path_segment
    h = 1e-7
    t = interior_times(seg.times, 3, 20 * h)
    assert len(t) > 100
    assert_derivatives_match(seg.sample, t, h, rtol=1e-4)


def test_path_segment_time_scaled(path_segment):
    lam = 0.6
    slow = path_segment.time_scaled(lam)
    assert slow.duration_s == pytest.approx(path_segment.duration_s / lam, rel=1e-12)
    t = np.linspace(0, path_segment.duration_s, 200)
    a = path_segment.sample(t)
    b = slow.sample(t / lam)
    for order in range(4):
        np.testing.assert_allclose(b[order], a[order] * lam**order, atol=1e-9, rtol=1e-9)


def test_path_segment_from_velocities_constant_speed():
    """ṡ = 1 everywhere on a straight path: s = t, q linear in t."""

    def line(s, order=0):
        s = np.atleast_1d(s)
        d = np.array([1.0, -2.0, 0.1, 0.0])
        if order == 0:
            return np.outer(s, d)
        if order == 1:
            return np.tile(d, (len(s), 1))
        return np.zeros((len(s), 4))

    grid = np.linspace(0, 2, 11)
    seg = PathSegment.from_velocities(line, grid, np.ones(11))
    assert seg.duration_s == pytest.approx(2.0)
    np.testing.assert_allclose(seg.sdd, 0.0)
    q, qd, qdd, _ = seg.sample(np.array([0.5, 1.3]))
    np.testing.assert_allclose(q, np.outer([0.5, 1.3], [1.0, -2.0, 0.1, 0.0]), atol=1e-12)
    np.testing.assert_allclose(qd, [[1.0, -2.0, 0.1, 0.0]] * 2, atol=1e-12)
    np.testing.assert_allclose(qdd, 0.0, atol=1e-12)


# --------------------------------------------------------------------------------------------
# Trajectory


@pytest.fixture(scope="module")
def plan_traj(work) -> Trajectory:
    plan = plan_pairs(
        [
            (station_of(work, "s1,1"), station_of(work, "c1")),
            (station_of(work, "s2,1"), station_of(work, "c9")),
        ],
        station_of(work, "c5"),
        work.cell.dwell_s,
    )
    return time_plan(plan, work, "seed", limit_set(work))


def test_concatenate_shifts_events_and_sums_durations(work):
    q = work.q_pick["s1,1"]
    a = hold_traj(q, 0.3, [Event(0.1, "magnet_on", "s1,1", 0.05)])
    b = hold_traj(q, 0.7, [Event(0.2, "magnet_off", "s1,1", 0.05)])
    c = hold_traj(q, 0.25)
    cat = concatenate([a, b, c])
    assert cat.duration_s == pytest.approx(1.25)
    assert [e.time_s for e in cat.events] == pytest.approx([0.1, 0.5])
    assert [e.kind for e in cat.events] == ["magnet_on", "magnet_off"]
    np.testing.assert_allclose(cat.segment_times(), [0.0, 0.3, 1.0, 1.25])
    assert a.then(b).duration_s == pytest.approx(1.0)
    assert a.then(b).events[1].time_s == pytest.approx(0.5)
    with pytest.raises(ValueError):
        concatenate([])
    with pytest.raises(ValueError):
        concatenate([a, hold_traj(q, 1.0, method="toppra")])


def test_concatenate_jerk_flag_and_places(work):
    q = work.q_pick["s1,1"]
    a = Trajectory((PolySegment.hold(q, 1),), (HOLD,), (), "x", True, (("s1,1", 0.1, 0.2),))
    b = Trajectory((PolySegment.hold(q, 1),), (HOLD,), (), "x", False, (("c5", 0.3, 0.4),))
    cat = concatenate([a, b])
    assert cat.jerk_limited is False
    assert cat.place_xy("s1,1") == (0.1, 0.2)
    assert cat.place_xy("c5") == (0.3, 0.4)
    assert cat.place_xy("c9") is None


def test_trajectory_rejects_info_mismatch():
    with pytest.raises(ValueError, match="one SegmentInfo per segment"):
        Trajectory((PolySegment.hold(np.zeros(4), 1.0),), (), (), "seed", False)
    with pytest.raises(TypeError, match="not text"):
        Trajectory((PolySegment.hold(np.zeros(4), 1.0),), ("rest",), (), "seed", False)


def test_sample_continuous_at_segment_boundaries(plan_traj):
    starts = plan_traj.segment_times()[1:-1]
    eps = 1e-9
    left = plan_traj.sample(starts - eps)
    right = plan_traj.sample(starts + eps)
    at = plan_traj.sample(starts)
    np.testing.assert_allclose(left.q, right.q, atol=1e-7)
    np.testing.assert_allclose(at.q, right.q, atol=1e-7)
    # Rest-to-rest pieces: at rest on both sides of every junction.
    np.testing.assert_allclose(left.qd, 0.0, atol=1e-6)
    np.testing.assert_allclose(right.qd, 0.0, atol=1e-6)
    # Each segment starts where the previous one ended.
    for i in range(1, len(plan_traj.segments)):
        end = plan_traj.segments[i - 1].sample(np.array([plan_traj.segments[i - 1].duration_s]))
        start = plan_traj.segments[i].sample(np.array([0.0]))
        np.testing.assert_allclose(end[0], start[0], atol=1e-9)


def test_magnet_on_between_events(plan_traj):
    ev = plan_traj.events
    assert [e.kind for e in ev] == ["magnet_on", "magnet_off"] * 2
    t = plan_traj.sample_uniform(2000.0).t
    expected = np.zeros(len(t), dtype=bool)
    for on, off in zip(ev[0::2], ev[1::2], strict=True):
        expected |= (t >= on.time_s) & (t < off.time_s)
    np.testing.assert_array_equal(plan_traj.magnet_on(t), expected)
    # Exactly at the switch times.
    assert plan_traj.magnet_on(np.array([ev[0].time_s]))[0]
    assert not plan_traj.magnet_on(np.array([ev[0].time_s - 1e-9]))[0]
    assert not plan_traj.magnet_on(np.array([ev[1].time_s]))[0]
    assert plan_traj.magnet_on(np.array([ev[1].time_s - 1e-9]))[0]
    assert plan_traj.sample(t).magnet.tolist() == expected.tolist()


def test_dense_samples_rate_and_segment_ends(plan_traj):
    rate = 1000.0
    s = plan_traj.dense_samples(rate)
    starts = plan_traj.segment_times()
    assert np.all(np.diff(s.t) >= -1e-12)
    assert s.t[0] == 0.0
    assert s.t[-1] == pytest.approx(plan_traj.duration_s, abs=1e-12)
    jumps = 0
    for i, seg in enumerate(plan_traj.segments):
        t0, t1 = starts[i], starts[i + 1]
        first, last = (seg.sample(np.array([x])) for x in (0.0, seg.duration_s))
        # Both ends of this segment are sampled from this segment itself (the acceleration
        # tells the two sides of a junction apart).
        for t_end, state in ((t0, first), (t1, last)):
            idx = np.flatnonzero(np.abs(s.t - t_end) < 1e-12)
            assert len(idx), f"segment {i}: no sample at t={t_end}"
            assert any(
                np.allclose(s.q[k], state[0][0], atol=1e-12)
                and np.allclose(s.qdd[k], state[2][0], atol=1e-9)
                for k in idx
            ), f"segment {i}: its own end state at t={t_end} is not sampled"
        if i and not np.allclose(
            first[2],
            plan_traj.segments[i - 1].sample(np.array([plan_traj.segments[i - 1].duration_s]))[2],
        ):
            jumps += 1
        inside = np.unique(s.t[(s.t >= t0 - 1e-12) & (s.t <= t1 + 1e-12)])
        assert np.max(np.diff(inside)) <= 1.0 / rate + 1e-12, f"segment {i} too coarse"
    assert jumps > 0  # the seed trajectory has acceleration jumps at junctions
    assert s.q.shape == (len(s.t), 4)
    assert s.magnet.shape == s.t.shape
    # Inside a segment the magnet state is the trajectory's; at a junction each side keeps
    # its own segment's state (a descent's last sample is still without the pawn).
    at_junction = np.isin(np.round(s.t, 12), np.round(starts, 12))
    np.testing.assert_array_equal(s.magnet[~at_junction], plan_traj.magnet_on(s.t[~at_junction]))
    for i in range(len(plan_traj.segments)):
        t0, t1 = starts[i], starts[i + 1]
        mid = plan_traj.magnet_on(np.array([0.5 * (t0 + t1)]))[0]
        k = np.flatnonzero((s.t >= t0 - 1e-12) & (s.t <= t1 + 1e-12))
        assert mid in s.magnet[k]
    # A finer rate gives more samples.
    assert len(plan_traj.dense_samples(4000.0).t) > len(s.t)


def test_sample_uniform_covers_both_ends(plan_traj):
    s = plan_traj.sample_uniform(500.0)
    assert s.t[0] == 0.0
    assert s.t[-1] == pytest.approx(plan_traj.duration_s)
    assert np.max(np.diff(s.t)) <= 1 / 500.0 + 1e-12


def test_segment_slice(plan_traj):
    i = plan_traj.info.index(SegmentInfo("dwell", "s1,1", "s1,1", carrying=True))
    starts = plan_traj.segment_times()
    sl = plan_traj.segment_slice(i, i + 3)
    assert sl.info == plan_traj.info[i : i + 3]
    assert sl.labels == plan_traj.labels[i : i + 3]
    assert sl.duration_s == pytest.approx(starts[i + 3] - starts[i])
    assert len(sl.events) == 1
    assert sl.events[0].kind == "magnet_on"
    assert sl.events[0].time_s == pytest.approx(0.0)
    assert sl.method == plan_traj.method
    t = np.linspace(0, sl.duration_s, 50)
    np.testing.assert_allclose(sl.sample(t).q, plan_traj.sample(t + starts[i]).q, atol=1e-12)
    # A slice without a dwell has no events; the whole range gives the same trajectory back.
    assert plan_traj.segment_slice(0, 2).events == ()
    whole = plan_traj.segment_slice(0, len(plan_traj.segments))
    assert whole.duration_s == pytest.approx(plan_traj.duration_s)
    assert [e.time_s for e in whole.events] == pytest.approx([e.time_s for e in plan_traj.events])


# --------------------------------------------------------------------------------------------
# Geometric leg path


LEGS = [
    ("s1,1", "c5", True, True),
    ("c5", "s2,5", True, False),
    ("c9", "s1,3", False, True),
    ("c1", "c3", False, False),
]


def _path(work, src, dst, src_down, dst_down, lift=0.06):
    leg = make_leg(
        station_of(work, src),
        station_of(work, dst),
        src_down=src_down,
        dst_down=dst_down,
        carrying=False,
    )
    return leg, leg_path(leg, lift)


@pytest.mark.parametrize("spec", LEGS)
def test_leg_path_ends_and_junctions_c1(work, spec):
    leg, path = _path(work, *spec)
    np.testing.assert_allclose(path(np.array([0.0]))[0], leg.waypoints[0], atol=1e-12)
    np.testing.assert_allclose(path(np.array([path.length]))[0], leg.waypoints[-1], atol=1e-12)
    assert len(path.junctions) == len(leg.kinds) - 1
    for k, sj in enumerate(path.junctions):
        # Position passes through the via-point, the first derivative is continuous.
        np.testing.assert_allclose(path(np.array([sj]))[0], leg.waypoints[k + 1], atol=1e-12)
        eps = 1e-12
        for order in (0, 1):
            left = path(np.array([sj - eps]), order)[0]
            right = path(np.array([sj + eps]), order)[0]
            np.testing.assert_allclose(left, right, atol=1e-9, err_msg=f"order {order}")


@pytest.mark.parametrize("spec", LEGS)
def test_leg_path_vertical_pieces_and_transit_above_clearance(work, spec):
    leg, path = _path(work, *spec)
    j3_clear = leg.src.q_clear[2]
    for p in path.pieces:
        s = np.linspace(p.s0, p.s1, 101)
        q = path(s)
        if p.kind == "line":
            # Rise/descend: J1, J2 (and J4) constant, J3 monotone between pick and clearance.
            np.testing.assert_allclose(q[:, [0, 1, 3]] - q[0, [0, 1, 3]], 0.0, atol=1e-12)
            assert np.all(np.diff(q[:, 2]) * np.sign(q[-1, 2] - q[0, 2]) >= -1e-15)
        else:
            # Transit: never below clearance height (J3 positive down).
            assert np.all(q[:, 2] <= j3_clear + 1e-12)
            assert np.min(q[:, 2]) == pytest.approx(j3_clear - 0.06, abs=1e-3)
            np.testing.assert_allclose(q[:, 3], q[0, 3], atol=1e-12)
            # J1, J2 stay on the straight line between the clearance poses.
            d = p.b[:2] - p.a[:2]
            rel = (q[:, :2] - p.a[:2]) @ d / (d @ d)
            np.testing.assert_allclose(q[:, :2], p.a[:2] + np.outer(rel, d), atol=1e-12)


def test_leg_path_lift_clipped_to_j3_range(work):
    leg, path = _path(work, "s1,1", "c5", True, True, lift=10.0)
    transit = next(p for p in path.pieces if p.kind == "transit")
    s = np.linspace(transit.s0, transit.s1, 201)
    j3 = path(s)[:, 2]
    assert np.min(j3) >= work.robot.limits.position_min[2] - 1e-12


@pytest.mark.parametrize("spec", LEGS)
def test_leg_path_derivatives_match_finite_differences(work, spec):
    _, path = _path(work, *spec)
    h = 1e-6
    for p in path.pieces:
        s = np.linspace(p.s0 + 20 * h, p.s1 - 20 * h, 25)
        for order in range(3):
            fd = (path(s + h, order) - path(s - h, order)) / (2 * h)
            exact = path(s, order + 1)
            scale = max(1.0, float(np.max(np.abs(exact))))
            np.testing.assert_allclose(fd, exact, atol=1e-5 * scale, err_msg=f"order {order}")


# --------------------------------------------------------------------------------------------
# SegmentInfo


@pytest.mark.parametrize(
    ("info", "text", "caption"),
    [
        (SegmentInfo("rise", "s1,1", "c5", True), "rise carry s1,1→c5", "rise carry s1,1→c5"),
        (SegmentInfo("transit", "c5", "s2,1"), "transit move c5→s2,1", "transit move c5→s2,1"),
        (SegmentInfo("leg", "s1,1", "c5", True), "carry s1,1→c5", "carry s1,1→c5"),
        (SegmentInfo("blended", "c1", "c1"), "blended move c1→c1", "depart c1"),
        (SegmentInfo("rise", "c7", "c7"), "rise move c7→c7", "depart c7"),
        (SegmentInfo("leg", "s1,5", "s1,5"), "move s1,5→s1,5", "depart s1,5"),
        (SegmentInfo("dwell", "c5", "c5", True), "dwell magnet_on c5", "dwell magnet_on c5"),
        (SegmentInfo("dwell", "c5", "c5"), "dwell magnet_off c5", "dwell magnet_off c5"),
        (SegmentInfo("settle", "s1,1", "c5", True), "settle", "settle"),
        (SegmentInfo("rest", "s2,1", "s2,1"), "rest", "rest"),
    ],
)
def test_segment_info_text_and_caption(info, text, caption):
    assert info.text == text
    assert info.caption == caption
    assert info.is_leg == (info.kind in ("rise", "transit", "descend", "leg", "blended"))


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (("descent", "s1,1", "c5"), "segment kind must be one of"),
        (("rise", "", "c5"), "must name places"),
        (("rise", "s1,1", ""), "must name places"),
        (("dwell", "s1,1", "c5"), "a dwell stays on one place"),
        (("rest", "c1", "c2"), "a rest stays on one place"),
    ],
)
def test_segment_info_rejects(args, match):
    with pytest.raises(ValueError, match=match):
        SegmentInfo(*args)


def test_concatenate_keeps_every_segments_info(work):
    q = work.q_pick["s1,1"]
    infos = [SegmentInfo("dwell", "s1,1", "s1,1", True), SegmentInfo("leg", "s1,1", "c5", True)]
    parts = [hold_traj(q, 0.1, info=infos[0]), hold_traj(q, 0.2, info=infos[1])]
    cat = concatenate(parts)
    assert cat.info == tuple(infos)
    assert cat.labels == ("dwell magnet_on s1,1", "carry s1,1→c5")
    assert cat.then(cat).info == tuple(infos) * 2


@pytest.mark.parametrize("method", method_names())
def test_every_method_sets_each_segments_places_and_kind(work, method):
    # Every method tags its segments with the leg's places and carrying flag; a piece kind
    # only where the leg has that piece, and whole-leg kinds only for a single segment.
    leg = make_leg(
        station_of(work, "s1,1"),
        station_of(work, "c5"),
        src_down=True,
        dst_down=True,
        carrying=True,
    )
    traj = time_leg(leg, work, method, limit_set(work))
    kinds = [i.kind for i in traj.info]
    assert {(i.src, i.dst, i.carrying) for i in traj.info} == {("s1,1", "c5", True)}
    assert set(kinds) <= set(leg.kinds) | {"settle", "leg", "blended"}
    assert set(kinds) <= set(SEGMENT_KINDS)
    if {"leg", "blended"} & set(kinds):
        assert len(kinds) == 1
    else:
        assert [k for k in kinds if k != "settle"] == list(leg.kinds)


def test_cycle_dwells_are_tagged_where_the_magnet_switches(plan_traj):
    dwells = [i for i, info in enumerate(plan_traj.info) if info.kind == "dwell"]
    assert len(dwells) == len(plan_traj.events)
    starts = plan_traj.segment_times()
    for k, ev in zip(dwells, plan_traj.events, strict=True):
        info = plan_traj.info[k]
        assert starts[k] == pytest.approx(ev.time_s, abs=1e-12)
        assert info.src == info.dst == ev.location
        assert info.carrying == (ev.kind == "magnet_on")


@pytest.mark.parametrize("method", ["seed", "toppra", "ruckig"])
def test_to_dict_round_trip_is_exact(work, carry_leg, method) -> None:
    """A timed leg (polynomial or path segments) survives JSON text exactly."""
    import json

    traj = time_leg(carry_leg, work, method, limit_set(work))
    back = Trajectory.from_dict(json.loads(json.dumps(traj.to_dict())))
    assert back.method == traj.method and back.jerk_limited == traj.jerk_limited
    assert back.info == traj.info and back.events == traj.events and back.places == traj.places
    t = np.linspace(0.0, traj.duration_s, 777)
    a, b = traj.sample(t), back.sample(t)
    for f in ("q", "qd", "qdd", "qddd"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f


def test_from_dict_refuses_what_is_not_a_trajectory(work, carry_leg) -> None:
    data = time_leg(carry_leg, work, "seed", limit_set(work)).to_dict()
    data["segments"][0]["breaks"][1] = float("nan")
    with pytest.raises(ValueError, match="finite"):
        Trajectory.from_dict(data)
    data = time_leg(carry_leg, work, "seed", limit_set(work)).to_dict()
    data["jerk_limited"] = 1
    with pytest.raises(TypeError, match="boolean"):
        Trajectory.from_dict(data)


def test_the_dwell_rests_on_its_place_with_its_event(work) -> None:
    q = work.q_pick["c5"]
    place = ("c5", *work.robot_xy("c5"))
    d = Trajectory.dwell(q, "magnet_on", place, 0.25, "seed", False)
    assert d.duration_s == 0.25 and d.places == (place,)
    assert d.events == (Event(0.0, "magnet_on", "c5", 0.25),)
    assert d.info[0].kind == "dwell" and d.info[0].carrying
    s = d.sample(np.linspace(0.0, 0.25, 11))
    assert np.all(s.q == q) and not np.any(s.qd) and np.all(s.magnet)
    off = Trajectory.dwell(q, "magnet_off", place, 0.25, "seed", False)
    assert not off.info[0].carrying and not np.any(off.sample([0.1]).magnet)
