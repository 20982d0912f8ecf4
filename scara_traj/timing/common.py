"""Building blocks shared by the timing methods.

* exact rest-to-rest profiles along a straight joint-space line (trapezoid and S-curve),
* conversion of ruckig trajectories into :class:`~scara_traj.trajectory.PolySegment` s,
* the uniform slow-down that brings a motion inside the torque and payload-retention limits
  (which do not scale with the speed factor), and leg-level dense validation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import ruckig

from scara_traj.cell import Workcell
from scara_traj.errors import InfeasibleError
from scara_traj.planner import Leg
from scara_traj.trajectory import (
    DOF,
    Event,
    PolySegment,
    Samples,
    Segment,
    SegmentInfo,
    Trajectory,
    local_sample_times,
)
from scara_traj.validation import LimitSet, ValidationReport, joint_torques, validate
from scara_traj.validation.quantities import Quantities, by_joint

SCALE_MARGIN = 0.999
"""Safety factor on a computed slow-down, for what lies between dense samples."""
ROUNDING = 1e-9
"""Relative excess below which a bound counts as met (floating-point rounding)."""
FIT_RATE_HZ = 2000.0
"""Sampling rate used to compute slow-downs [Hz]; finer than validation."""


def trapezoid_profile(v_max: float, a_max: float) -> tuple[float, float, float]:
    """Rest-to-rest time-optimal trapezoid over a unit distance.

    Args:
        v_max: Velocity bound [1/s] along the unit path.
        a_max: Acceleration bound [1/s²].

    Returns:
        (t_acc, t_cruise, peak velocity) in [s], [s], [1/s]; the duration is
        ``2 t_acc + t_cruise``.
    """
    if v_max * v_max / a_max >= 1.0:
        t_acc = math.sqrt(1.0 / a_max)
        return t_acc, 0.0, a_max * t_acc
    return v_max / a_max, 1.0 / v_max - v_max / a_max, v_max


def line_bounds(delta: np.ndarray, limits: LimitSet, jerk: bool) -> tuple[float, float, float]:
    """Bounds on the unit path s ∈ [0, 1] of the line q0 + delta·s (time synchronisation).

    Returns:
        (v, a, j) bounds of ṡ, s̈, s⃛ so that every joint stays inside its own limit.
    """
    moving = np.abs(delta) > 1e-15
    d = np.abs(delta[moving])
    lim = limits.joints
    v = float(np.min(lim.velocity[moving] / d))
    a = float(np.min(lim.acceleration[moving] / d))
    j = float(np.min(lim.jerk[moving] / d)) if jerk else math.inf
    return v, a, j


def _line_segment(q0: np.ndarray, delta: np.ndarray, pieces: Sequence[tuple]) -> PolySegment:
    """A line q0 + delta·s(t) from unit-path pieces (duration, s, ṡ, s̈, s⃛)."""
    breaks = [0.0]
    coeffs = []
    for dur, s, sd, sdd, sddd in pieces:
        if dur <= 0:
            continue
        breaks.append(breaks[-1] + dur)
        c = np.zeros((DOF, 4))
        c[:, 0] = q0 + delta * s
        c[:, 1] = delta * sd
        c[:, 2] = delta * sdd
        c[:, 3] = delta * sddd
        coeffs.append(c)
    return PolySegment(np.array(breaks), np.array(coeffs))


def trapezoid_line(q0: np.ndarray, q1: np.ndarray, limits: LimitSet) -> PolySegment:
    """Joint-interpolated, time-synchronised trapezoid from rest at q0 to rest at q1.

    The V+ ``MOVE`` with ``ACCEL`` profile 0: every joint on one straight joint-space line,
    the slowest joint at its velocity or acceleration bound.
    """
    delta = np.asarray(q1, dtype=float) - np.asarray(q0, dtype=float)
    v, a, _ = line_bounds(delta, limits, jerk=False)
    t_acc, t_cruise, v_peak = trapezoid_profile(v, a)
    s1 = 0.5 * a * t_acc * t_acc
    s2 = s1 + v_peak * t_cruise
    return _line_segment(
        q0,
        delta,
        [
            (t_acc, 0.0, 0.0, a, 0.0),
            (t_cruise, s1, v_peak, 0.0, 0.0),
            (t_acc, s2, v_peak, -a, 0.0),
        ],
    )


def _ruckig_1dof(v: float, a: float, j: float) -> list[tuple]:
    inp = ruckig.InputParameter(1)
    inp.current_position = [0.0]
    inp.target_position = [1.0]
    inp.max_velocity = [v]
    inp.max_acceleration = [a]
    inp.max_jerk = [j]
    traj = ruckig.Trajectory(1)
    result = ruckig.Ruckig(1).calculate(inp, traj)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise InfeasibleError(f"ruckig found no S-curve for a unit line ({result})")
    prof = traj.profiles[0][0]
    pt, pp, pv, pa, pj = prof.t, prof.p, prof.v, prof.a, prof.j  # each read is a copy
    return [(pt[k], pp[k], pv[k], pa[k], pj[k]) for k in range(7)]


def scurve_line(q0: np.ndarray, q1: np.ndarray, limits: LimitSet) -> PolySegment:
    """Joint-interpolated, time-synchronised jerk-limited S-curve from rest to rest.

    The V+ ``MOVE`` with an S-curve ``ACCEL`` profile at the robot's jerk limits; the unit-path
    profile is ruckig's time-optimal 7-phase profile.
    """
    delta = np.asarray(q1, dtype=float) - np.asarray(q0, dtype=float)
    v, a, j = line_bounds(delta, limits, jerk=True)
    return _line_segment(q0, delta, _ruckig_1dof(v, a, j))


def _profile_pieces(prof: ruckig.Profile) -> list[tuple[float, float, float, float, float]]:
    """One degree of freedom's pieces of a ruckig profile: (start [s], p, v, a, j) of its
    brake phases and its 7 phases that last, then its end state (jerk 0)."""
    pieces = []
    t0 = 0.0
    brake = prof.brake
    if brake.duration > 0:
        bt, bp, bv, ba, bj = brake.t, brake.p, brake.v, brake.a, brake.j
        for k in range(2):
            if bt[k] > 0:
                pieces.append((t0, bp[k], bv[k], ba[k], bj[k]))
                t0 += bt[k]
    pt, pp, pv, pa, pj = prof.t, prof.p, prof.v, prof.a, prof.j  # each read is a copy
    for k in range(7):
        if pt[k] > 0:
            pieces.append((t0, pp[k], pv[k], pa[k], pj[k]))
            t0 += pt[k]
    pieces.append((t0, pp[7], pv[7], pa[7], 0.0))
    return pieces


def _states_at(pieces: list[tuple], times: np.ndarray) -> np.ndarray:
    """(p, v, a, j) at ``times`` [s] of the pieces (start, p, v, a, j) of one degree of
    freedom, each time in the last piece starting before it (1e-12 s of rounding), shape
    (len(times), 4): the cubic of that piece, Horner's form."""
    starts, p, v, a, j = (np.array(col) for col in zip(*pieces, strict=True))
    k = np.maximum(np.searchsorted(starts, times + 1e-12, side="right") - 1, 0)
    p, v, a, j = p.take(k), v.take(k), a.take(k), j.take(k)
    tau = times - starts.take(k)
    out = np.empty((len(times), 4))
    out[:, 0] = p + tau * (v + tau * (a / 2 + tau * j / 6))
    out[:, 1] = v + tau * (a + tau * j / 2)
    out[:, 2] = a + tau * j
    out[:, 3] = j
    return out


def poly_from_ruckig(traj: ruckig.Trajectory, offset: np.ndarray, basis: np.ndarray) -> PolySegment:
    """Convert a ruckig trajectory over n degrees of freedom x to a :class:`PolySegment`.

    Joint values are ``q = offset + basis @ x``: a unit column drives one joint directly, a
    column (Δ1, Δ2, 0, 0) moves J1 and J2 along a straight joint-space line.

    Args:
        traj: A computed ruckig trajectory.
        offset: Joint values at x = 0, shape (4,).
        basis: Shape (4, n).
    """
    duration = traj.duration
    edges = {0.0, duration}
    per_dof = []
    for prof in traj.profiles[0]:
        pieces = _profile_pieces(prof)
        per_dof.append(pieces)
        edges.update(p[0] for p in pieces if p[0] < duration)
    breaks = np.array(sorted(e for e in edges if e <= duration))
    breaks = breaks[np.concatenate([[True], np.diff(breaks) > 1e-12])]
    breaks[-1] = duration
    x = np.stack([_states_at(pieces, breaks[:-1]) for pieces in per_dof], axis=1)
    coeffs = np.einsum("jd,idc->ijc", np.asarray(basis, dtype=float), x)
    coeffs[:, :, 0] += np.asarray(offset, dtype=float)
    return PolySegment(breaks, coeffs)


def leg_trajectory(
    leg: Leg, segments: Sequence[Segment], kinds: Sequence[str], method: str, jerk: bool
) -> Trajectory:
    """A leg alone as a trajectory, the magnet on throughout when carrying.

    ``kinds`` gives each segment's :class:`~scara_traj.trajectory.SegmentInfo` kind (``rise``,
    ``settle``, ``leg`` …); its places and ``carrying`` are the leg's. The events check that
    the leg starts and ends at rest on its places; a carrying leg's end at clearance height
    (a waiting point, docs/latency.md) gets a ``magnet_held`` event instead.
    """
    duration = sum(s.duration_s for s in segments)
    events: tuple[Event, ...] = ()
    if leg.carrying:
        events = (
            Event(0.0, "magnet_on" if leg.src_down else "magnet_held", leg.src.name, 0.0),
            Event(duration, "magnet_off" if leg.dst_down else "magnet_held", leg.dst.name, 0.0),
        )
    places = {leg.src.name: (leg.src.x_m, leg.src.y_m), leg.dst.name: (leg.dst.x_m, leg.dst.y_m)}
    return Trajectory(
        tuple(segments),
        tuple(SegmentInfo(k, leg.src.name, leg.dst.name, leg.carrying) for k in kinds),
        events,
        method,
        jerk,
        places=tuple((k, x, y) for k, (x, y) in places.items()),
    )


def gravity_torques(work: Workcell, limits: LimitSet, q: np.ndarray) -> np.ndarray:
    """The torques [N·m, N·m, N, N·m] that hold the arm at rest at pose ``q`` (4,), magnet
    off (row 0) and on (row 1, ``limits.payload_kg`` at the tool), shape (2, 4).

    Gravity acts along the quill only, so these depend on the carried mass alone: the same
    at every pose, they stand for the gravity share of every sample's torque
    (:func:`slow_down_factor`), and a caller may compute them once per leg.
    """
    at_rest = np.zeros((2, DOF))
    ends = Samples(
        np.zeros(2), np.stack([q, q]), at_rest, at_rest, at_rest, np.array([False, True])
    )
    return joint_torques(ends, work, limits.payload_kg)


def _torque_room(
    limits: LimitSet, tau: np.ndarray, magnet: np.ndarray, gravity: np.ndarray
) -> float:
    """Largest λ² that keeps torques ``tau`` (4, n) inside their limits under a slow-down,
    ``gravity`` (:func:`gravity_torques`) not scaling with it.

    Raises:
        InfeasibleError: when gravity alone exceeds a torque limit (too heavy a payload).
    """
    lim = limits.joints
    g_off, g_on = gravity
    tau_g = np.where(magnet, g_on[:, None], g_off[:, None])
    effort = lim.effort[:, None]
    if np.any(np.abs(tau_g) > effort):
        j = int(np.argmax(np.max(np.abs(tau_g) / effort, axis=1)))
        i = int(np.argmax(np.abs(tau_g[j])))
        unit = "N" if j == 2 else "N·m"
        payload = limits.payload_kg if magnet[i] else 0.0
        raise InfeasibleError(
            f"gravity alone needs {abs(tau_g[j, i]):.3g} {unit} on J{j + 1}, over its "
            f"limit {lim.effort[j]:.3g} {unit}: lower the payload ({payload:g} kg)"
        )
    dyn = tau - tau_g
    same = np.sign(dyn) == np.sign(tau_g)
    room = np.where(same, effort - np.abs(tau_g), effort + np.abs(tau_g))
    lam2 = np.where(np.abs(dyn) > 0, room / np.abs(dyn), np.inf)
    return float(np.min(lam2))


def slow_down_factor(
    work: Workcell,
    limits: LimitSet,
    samples: Samples,
    jerk: bool,
    margin: float = SCALE_MARGIN,
    quantities: Quantities | None = None,
    gravity: np.ndarray | None = None,
) -> float:
    """Largest time-scaling factor λ ≤ 1 that brings ``samples`` inside every rate limit,
    times ``margin`` (1 when no slow-down is needed).

    Under a uniform slow-down t → t/λ, velocities scale by λ, accelerations and the
    payload-retention acceleration by λ², jerks by λ³, and torques as λ² (τ − τ_g) + τ_g with
    τ_g the gravity torque, which does not scale. The scaled motion passes through the same
    states in the same order, so on samples that include the continuous maxima
    (:func:`~scara_traj.validation.with_peaks`) λ with ``margin`` 1 is the exact factor.

    ``quantities`` (the torques and retention accelerations of ``samples``, e.g. rows of
    those of a larger set of samples: each sample's values are its own) and ``gravity``
    (:func:`gravity_torques`) are computed here unless the caller has them.

    Raises:
        InfeasibleError: when gravity alone exceeds a torque limit (too heavy a payload).
    """
    lim = limits.joints
    bounds = [1.0]
    # Per joint rows (4, n): numpy's fast layout for the per-joint bounds (the same values).
    with np.errstate(divide="ignore", invalid="ignore"):
        bounds.append(float(np.min(lim.velocity / np.abs(by_joint(samples.qd)).max(axis=1))))
        bounds.append(
            math.sqrt(float(np.min(lim.acceleration / np.abs(by_joint(samples.qdd)).max(axis=1))))
        )
        if jerk:
            peak_jerk = np.abs(by_joint(samples.qddd)).max(axis=1)
            bounds.append(float(np.min(lim.jerk / peak_jerk)) ** (1 / 3))
        if quantities is None:
            quantities = Quantities.of(samples, work, limits)
        tau = by_joint(quantities.torque)
        if gravity is None:
            gravity = gravity_torques(work, limits, samples.q[0])
        bounds.append(math.sqrt(_torque_room(limits, tau, samples.magnet, gravity)))
        on = np.flatnonzero(samples.magnet)
        if on.size:
            peak = float(np.max(quantities.retention.take(on)))
            if peak > 0:
                bounds.append(math.sqrt(limits.retention_accel_m_s2 / peak))
    lam = min(bounds)
    # A bound met to rounding (a trapezoid exactly at its limits) needs no slow-down.
    return 1.0 if lam >= 1.0 - ROUNDING else lam * margin


_RATE_POWERS = {"velocity": 1.0, "acceleration": 2.0, "jerk": 3.0, "torque": 2.0, "retention": 2.0}


def _factor_from_violations(report: ValidationReport) -> float | None:
    """Slow-down that cures rate violations a validation found between fit samples."""
    factors = []
    for v in report.violations:
        if v.rule not in _RATE_POWERS:
            return None
        factors.append((abs(v.bound) / abs(v.value)) ** (1.0 / _RATE_POWERS[v.rule]))
    return min(factors) * SCALE_MARGIN if factors else None


def fit_and_validate(
    leg: Leg,
    segments: Sequence[Segment],
    kinds: Sequence[str],
    work: Workcell,
    limits: LimitSet,
    method: str,
    jerk: bool,
) -> tuple[Trajectory, ValidationReport]:
    """Validate the leg densely; if it breaks a rate, torque or retention bound, slow it
    down uniformly as far as needed and validate again (``kinds``: see :func:`leg_trajectory`).

    Raises:
        InfeasibleError: when the slowed-down leg is still invalid (with the broken rule).
    """
    traj = leg_trajectory(leg, segments, kinds, method, jerk)
    report = validate(traj, work, limits)
    if report.ok:
        return traj, report
    lam = slow_down_factor(work, limits, traj.dense_samples(FIT_RATE_HZ), jerk)
    for _ in range(4):
        if lam < 1.0:
            traj = leg_trajectory(
                leg, [s.time_scaled(lam) for s in traj.segments], kinds, method, jerk
            )
        report = validate(traj, work, limits)
        if report.ok:
            return traj, report
        lam = _factor_from_violations(report)
        if lam is None:
            break
    raise InfeasibleError(
        f"{method}: {leg.label} stays invalid after slowing down: {report.violations[0]}"
    )


def segment_samples(seg: Segment, carrying: bool, rate_hz: float = FIT_RATE_HZ) -> Samples:
    """Dense samples of one segment (local time), the magnet on when ``carrying``."""
    t = local_sample_times(seg, rate_hz)
    q, qd, qdd, qddd = seg.sample(t)
    return Samples(t, q, qd, qdd, qddd, np.full(len(t), carrying))
