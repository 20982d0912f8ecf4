"""The validator finds a limit's maximum between its samples (docs/timing.md, "The validator").

A minimum-time motion sits at its bounds: a quantity sampled at 1 kHz can peak a little above
its bound between two samples, and a file sampled at other times then shows the excess. These
tests build motions whose peak lies between samples and compare the validator's worst value with
an independent reference: the analytic maximum of a polynomial, or sampling at 1 MHz.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hyp import examples
from hypothesis import given, settings
from hypothesis import strategies as st

from scara_traj.dynamics import closed_form_torques
from scara_traj.kinematics import tool_xy_acceleration
from scara_traj.planner import plan_pairs, station_of
from scara_traj.timing import time_plan
from scara_traj.trajectory import DOF, Event, PolySegment, SegmentInfo, Trajectory
from scara_traj.validation import bound_use, limit_set, peak_times, validate


def _traj(seg: PolySegment, jerk: bool = False, events=()) -> Trajectory:
    return Trajectory((seg,), (SegmentInfo("leg", "a", "b"),), tuple(events), "test", jerk)


def _velocity_bump(q0: np.ndarray, joint: int, peak: float, t_peak: float, curv: float):
    """One 10 ms piece whose ``joint`` velocity is ``peak − curv (t − t_peak)²``."""
    c = np.zeros((1, DOF, 4))
    c[0, :, 0] = q0
    c[0, joint, 1] = peak - curv * t_peak**2  # v(0)
    c[0, joint, 2] = 2.0 * curv * t_peak  # a(0)
    c[0, joint, 3] = -2.0 * curv  # j
    return PolySegment(np.array([0.0, 0.01]), c)


def test_a_velocity_peak_between_samples_is_a_violation(work) -> None:
    """J4's velocity is 1e-4 over its bound half-way between two 1 kHz samples and under it at
    every sample: the samples alone pass, the validator reports the peak itself."""
    lim = limit_set(work)
    v = float(lim.joints.velocity[3])
    peak = v * (1 + 1e-4)
    curv = 2.0 * (peak - v * (1 - 1e-5)) / 0.0005**2  # 1e-5 under the bound 0.5 ms away
    seg = _velocity_bump(work.q_clear["c5"], 3, peak, 0.0045, curv)
    traj = _traj(seg)
    dense = traj.dense_samples(1000.0)
    assert np.max(np.abs(dense.qd[:, 3])) < v  # the samples alone miss it
    report = validate(traj, work, lim)
    (viol,) = [x for x in report.violations if x.rule == "velocity"]
    assert viol.joint == "J4"
    assert viol.value == pytest.approx(peak, rel=1e-9)
    assert viol.time_s == pytest.approx(0.0045, abs=1e-6)


def test_a_peak_just_under_the_bound_is_valid(work) -> None:
    """The same bump peaking 1e-5 under the bound: valid (the search adds no false alarm)."""
    lim = limit_set(work)
    v = float(lim.joints.velocity[3])
    peak = v * (1 - 1e-5)
    seg = _velocity_bump(work.q_clear["c5"], 3, peak, 0.0045, 2.0 * v * 1e-4 / 0.0005**2)
    report = validate(_traj(seg), work, lim)
    assert report.ok
    assert report.ratios["velocity J4"].ratio == pytest.approx(1 - 1e-5, rel=1e-9)


def _analytic_max_abs_qd(seg: PolySegment) -> np.ndarray:
    """max |q̇| per joint over the segment: piece ends and stationary points τ = −a/j."""
    best = np.zeros(DOF)
    for k in range(len(seg.breaks) - 1):
        h = seg.breaks[k + 1] - seg.breaks[k]
        for j in range(DOF):
            _, v, a, jj = seg.coeffs[k, j]
            # a stationary point inside the piece: 0 < -a/j < h, tested without dividing
            # (a tiny jerk would overflow the quotient)
            inside = jj != 0 and 0 < -a * np.sign(jj) < h * abs(jj)
            taus = [0.0, h] + ([-a / jj] if inside else [])
            best[j] = max(best[j], max(abs(v + a * t + jj * t * t / 2) for t in taus))
    return best


@settings(max_examples=examples(40), deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(0.0003, 0.004),  # piece duration [s]
            st.floats(-1.0, 1.0),  # acceleration
            st.floats(-3000.0, 3000.0),  # jerk
        ),
        min_size=1,
        max_size=6,
    )
)
def test_the_worst_velocity_is_the_analytic_maximum(work, pieces) -> None:
    """Random piecewise-cubic J1 motions (velocity continuous): the validator's worst |q̇₁| is
    the exact maximum over every piece's ends and stationary points (to 1e-7 relative)."""
    breaks = np.concatenate([[0.0], np.cumsum([p[0] for p in pieces])])
    coeffs = np.zeros((len(pieces), DOF, 4))
    q, v = np.array(work.q_clear["c5"], dtype=float), 0.5
    for k, (h, a, j) in enumerate(pieces):
        a *= 40.0
        coeffs[k, :, 0] = q
        coeffs[k, 0, 1:] = (v, a, j)
        q = q.copy()
        q[0] += v * h + a * h * h / 2 + j * h**3 / 6
        v += a * h + j * h * h / 2
    seg = PolySegment(breaks, coeffs)
    lim = limit_set(work)
    # Every rate bound far away except J1's velocity, set just at the motion's analytic peak.
    exact = _analytic_max_abs_qd(seg)[0]
    joints = replace(
        lim.joints,
        velocity=np.array([exact, 1e3, 1e3, 1e3]),
        acceleration=lim.joints.acceleration * 1e6,
        jerk=lim.joints.jerk * 1e6,
    )
    report = validate(_traj(seg), work, replace(lim, joints=joints))
    # The parabola through three samples of a nearly flat peak loses some digits to rounding
    # (0.3 ms pieces: up to 2e-8 short of the exact maximum seen), kept under 1e-7.
    assert report.ratios["velocity J1"].ratio == pytest.approx(1.0, rel=1e-7)
    assert report.ratios["velocity J1"].ratio <= 1.0 + 1e-12


@pytest.fixture(scope="module")
def carry_leg(work):
    """A toppra-timed pick-and-place s1,1 → c5 (its carrying leg at its bounds), validated."""
    lim = limit_set(work)
    plan = plan_pairs(
        [(station_of(work, "s1,1"), station_of(work, "c5"))],
        station_of(work, "c1"),
        work.cell.dwell_s,
    )
    return time_plan(plan, work, "toppra", lim), lim


def test_retention_and_torque_peaks_match_a_1_mhz_reference(work, carry_leg) -> None:
    """The validator's worst retention and torque use of a timed move is at least the maximum
    found by sampling at 1 MHz (both sides of every knot included: toppra's acceleration jumps
    there), and no more than it (no false peak)."""
    traj, lim = carry_leg
    report = validate(traj, work, lim)
    assert report.ok
    fine = traj.dense_samples(1e6)
    m = fine.magnet
    ax, ay = tool_xy_acceleration(work.robot.geometry, fine.q[m], fine.qd[m], fine.qdd[m])
    ret = float(np.max(np.hypot(ax, ay))) / lim.retention_accel_m_s2
    assert report.ratios["retention"].ratio == pytest.approx(ret, rel=1e-6)
    tau = closed_form_torques(work.robot, fine.q, fine.qd, fine.qdd, 0.0)
    tau[m] = closed_form_torques(work.robot, fine.q[m], fine.qd[m], fine.qdd[m], lim.payload_kg)
    for j in range(DOF):
        ref = float(np.max(np.abs(tau[:, j]))) / lim.joints.effort[j]
        got = report.ratios[f"torque J{j + 1}"].ratio
        assert got >= ref * (1 - 1e-7), j
        assert got <= ref * (1 + 1e-6), j


def test_peak_times_lie_inside_sample_steps(work, carry_leg) -> None:
    """Every added time is strictly inside a step of the dense samples, and each raises the
    use of some quantity to at least that of its neighbouring samples."""
    traj, lim = carry_leg
    dense = traj.dense_samples(1000.0)
    extra = peak_times(traj, dense, work, lim)
    assert extra.size > 0
    i = np.searchsorted(dense.t, extra)
    assert np.all((i > 0) & (i < len(dense.t)))
    assert np.all(dense.t[i - 1] < extra) and np.all(extra < dense.t[i])
    at = bound_use(traj.sample(extra), work, lim, traj.jerk_limited)
    near = np.maximum(
        bound_use(traj.sample(dense.t[i - 1]), work, lim, traj.jerk_limited),
        bound_use(traj.sample(dense.t[i]), work, lim, traj.jerk_limited),
    )
    assert np.all(np.max(at - near, axis=1) >= -1e-12)


def test_retention_only_while_the_magnet_is_on(work) -> None:
    """A fast J1 swing with the magnet off has no retention use; the same with it on has."""
    lim = limit_set(work)
    seg = _velocity_bump(work.q_clear["c5"], 0, 1.0, 0.005, 100.0)
    off = bound_use(_traj(seg).dense_samples(1000.0), work, lim, False)
    assert np.all(off[:, -1] == 0.0)
    on_traj = _traj(seg, events=[Event(0.0, "magnet_held", "c5", 0.0)])
    on = bound_use(on_traj.dense_samples(1000.0), work, lim, False)
    assert np.all(on[:, -1] > 0.0)
