"""Dense validation of a trajectory against every limit and rule (docs/timing.md, "The
validator").

A trajectory is valid when, sampled at 1 kHz or finer (both sides of every segment junction
and knot included), no joint leaves its range and no velocity, acceleration, jerk (for
jerk-limited methods), torque or payload-retention value exceeds its bound by more than 1e-6
relative; the tool rests within 0.1 mm of the slot or circle whenever the magnet switches;
below the clearance height the tool moves vertically only; a carried pawn's body stays
``pawn_gap_m`` above every other pawn it overlaps; and the samples agree with each other:
no jump of position or velocity (nor of acceleration, jerk-limited) and every derivative the
rate of change of the one below it (:mod:`scara_traj.validate_rules`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from scara_traj.cell import Workcell, cell_to_robot
from scara_traj.config import JOINT_NAMES, JointLimits
from scara_traj.dynamics import closed_form_torques
from scara_traj.errors import ConfigError, LimitViolation
from scara_traj.kinematics import forward, tool_xy_acceleration
from scara_traj.trajectory import MAGNET_ON_KINDS, Samples, Trajectory
from scara_traj.validate_rules import (
    JUMP_S,
    REL_TOL,
    other_places,
    pair_violations,
    pawn_body_violation,
)

EVENT_POS_TOL_M = 1e-4
"""The tool is within 0.1 mm of the location at every magnet event."""
REST_TOL = 1e-9
"""Joint speed below which the tool is at rest, per second."""
RATE_HZ = 1000.0
"""Default validation sampling rate in [Hz]."""

UNITS = {
    "velocity": ("rad/s", "m/s"),
    "acceleration": ("rad/s^2", "m/s^2"),
    "jerk": ("rad/s^3", "m/s^3"),
    "torque": ("N*m", "N"),
    "position": ("rad", "m"),
}


@dataclass(frozen=True)
class LimitSet:
    """Everything a trajectory is timed for and checked against.

    Attributes:
        joints: Joint limits, already scaled by the speed factor.
        speed: The speed factor k that scaled them.
        payload_kg: Mass carried while the magnet is on [kg].
        retention_accel_m_s2: Bound on the horizontal tool acceleration while carrying
            [m/s²]; never scaled.
    """

    joints: JointLimits
    speed: float
    payload_kg: float
    retention_accel_m_s2: float


def limit_set(work: Workcell, speed: float = 1.0, payload_kg: float | None = None) -> LimitSet:
    """The limits of ``work`` at speed factor ``speed``, carrying ``payload_kg``.

    Args:
        work: Robot and cell.
        speed: Speed factor in [0.01, 1] (config.MIN_SPEED … 1).
        payload_kg: Carried mass; defaults to the cell's pawn mass.

    Raises:
        ConfigError: for a speed outside [0.01, 1] or a payload outside [0, robot max].
    """
    pay = work.cell.pawn_mass_kg if payload_kg is None else payload_kg
    if not (np.isfinite(pay) and 0 <= pay <= work.robot.payload_max_kg):
        raise ConfigError(
            "payload", "", f"must be in 0..{work.robot.payload_max_kg:g} kg (got {pay!r})"
        )
    return LimitSet(
        work.robot.limits.scaled(speed), float(speed), float(pay), work.cell.retention_accel_m_s2
    )


@dataclass(frozen=True)
class Ratio:
    """Worst use of one bound: value / bound at its worst sample.

    Attributes:
        ratio: max |value| / bound (1.0 = exactly at the bound).
        time_s: When the worst sample occurs [s].
        value: The worst value (signed).
        bound: The bound.
    """

    ratio: float
    time_s: float
    value: float
    bound: float


def joint_torques(work: Workcell, samples: Samples, payload_kg: float) -> np.ndarray:
    """Joint torques/forces at samples, payload added while the magnet is on, (n, 4)."""
    tau = closed_form_torques(work.robot, samples.q, samples.qd, samples.qdd, 0.0)
    if np.any(samples.magnet) and payload_kg > 0:
        m = samples.magnet
        tau[m] = closed_form_torques(
            work.robot, samples.q[m], samples.qd[m], samples.qdd[m], payload_kg
        )
    return tau


def dynamic_ratios(
    work: Workcell, limits: LimitSet, samples: Samples, jerk: bool
) -> dict[str, Ratio]:
    """Worst ratio of every rate, torque and retention bound over ``samples``.

    Keys are ``velocity J1`` … ``torque J4`` and ``retention``.
    """
    out: dict[str, Ratio] = {}
    checks = [("velocity", samples.qd, limits.joints.velocity)]
    checks.append(("acceleration", samples.qdd, limits.joints.acceleration))
    if jerk:
        checks.append(("jerk", samples.qddd, limits.joints.jerk))
    checks.append(("torque", joint_torques(work, samples, limits.payload_kg), limits.joints.effort))
    for rule, values, bound in checks:
        r = np.abs(values) / bound
        for j, name in enumerate(JOINT_NAMES):
            i = int(np.argmax(r[:, j]))
            out[f"{rule} {name}"] = Ratio(
                float(r[i, j]), float(samples.t[i]), float(values[i, j]), float(bound[j])
            )
    if np.any(samples.magnet):
        m = samples.magnet
        ax, ay = tool_xy_acceleration(
            work.robot.geometry, samples.q[m], samples.qd[m], samples.qdd[m]
        )
        a = np.hypot(ax, ay)
        i = int(np.argmax(a))
        out["retention"] = Ratio(
            float(a[i] / limits.retention_accel_m_s2),
            float(samples.t[m][i]),
            float(a[i]),
            limits.retention_accel_m_s2,
        )
    else:
        out["retention"] = Ratio(0.0, 0.0, 0.0, limits.retention_accel_m_s2)
    return out


@dataclass(frozen=True)
class ValidationReport:
    """The outcome of :func:`validate`.

    Attributes:
        violations: Every broken rule (empty when valid), worst sample of each.
        ratios: Worst value/bound of every rate, torque and retention bound.
        samples: How many samples were checked.
    """

    violations: tuple[LimitViolation, ...]
    ratios: Mapping[str, Ratio] = field(default_factory=lambda: MappingProxyType({}))
    samples: int = 0

    @property
    def ok(self) -> bool:
        """True when no rule is broken."""
        return not self.violations

    def raise_if_invalid(self) -> None:
        """Raise the first violation."""
        if self.violations:
            raise self.violations[0]

    def active(self, threshold: float = 0.98) -> tuple[str, ...]:
        """Kinds of bound used at ``threshold`` or more (``velocity``, ``torque`` ...)."""
        kinds = {k.split()[0] for k, r in self.ratios.items() if r.ratio >= threshold}
        order = ("velocity", "acceleration", "jerk", "torque", "retention")
        return tuple(k for k in order if k in kinds)


def _unit(rule: str, j: int) -> str:
    return UNITS[rule][1 if j == 2 else 0]


def _place_xy(traj: Trajectory, work: Workcell, name: str) -> tuple[float, float]:
    xy = traj.place_xy(name)
    return xy if xy is not None else work.robot_xy(name)


def _places(traj: Trajectory, work: Workcell) -> np.ndarray:
    if traj.places:
        return np.array([(x, y) for _, x, y in traj.places])
    return np.array([work.robot_xy(name) for name in work.locations])


def _pawn_places(traj: Trajectory, work: Workcell) -> tuple[tuple[str, float, float], ...]:
    """(name, x, y) in the robot frame [m] of every place a pawn may stand on: the places the
    trajectory goes down to, or every location of the cell when it names none."""
    if traj.places:
        return traj.places
    return tuple((name, *work.robot_xy(name)) for name in work.locations)


REFINE_FROM = 0.95
"""Sampled use of a bound (value / bound) from which :func:`peak_times` looks for the
continuous maximum next to a sample."""
PEAK_ITERATIONS = 14
"""Golden-section steps per maximum (a 1 ms step narrowed to ~1e-6 s), then one parabolic
step through the bracket's best three points (exact for a quadratic)."""
_GOLDEN = 0.5 * (np.sqrt(5.0) - 1.0)


def bound_use(work: Workcell, limits: LimitSet, s: Samples, jerk: bool) -> np.ndarray:
    """Use of every limited quantity at every sample, shape (n, 17 or 21), 1.0 = at the bound.

    Columns, per joint J1…J4: position (distance from the range's middle over half the range),
    velocity, acceleration, jerk (``jerk`` only), torque; then retention (the horizontal tool
    acceleration while the magnet is on, over the magnet's bound; 0 while it is off).
    """
    lim = limits.joints
    mid = 0.5 * (lim.position_max + lim.position_min)
    half = np.maximum(0.5 * (lim.position_max - lim.position_min), 1e-300)
    cols = [np.abs(s.q - mid) / half, np.abs(s.qd) / lim.velocity, np.abs(s.qdd) / lim.acceleration]
    if jerk:
        cols.append(np.abs(s.qddd) / lim.jerk)
    cols.append(np.abs(joint_torques(work, s, limits.payload_kg)) / lim.effort)
    ret = np.zeros((len(s.t), 1))
    if np.any(s.magnet):
        m = s.magnet
        ax, ay = tool_xy_acceleration(work.robot.geometry, s.q[m], s.qd[m], s.qdd[m])
        ret[m, 0] = np.hypot(ax, ay) / limits.retention_accel_m_s2
    return np.hstack(cols + [ret])


def peak_times(traj: Trajectory, s: Samples, work: Workcell, limits: LimitSet) -> np.ndarray:
    """Times [s] of the continuous maxima of every limited quantity between dense samples.

    Sampling finds the largest value at the samples, not between them: a quantity at its bound
    (a minimum-time motion) can peak a little above it between two samples 1 ms apart. For
    every quantity (:func:`bound_use`) and every sample that is a local maximum of its use at
    :data:`REFINE_FROM` or more, the two sample steps beside it are searched (golden section on
    the trajectory's own formulas, :data:`PEAK_ITERATIONS` steps) for the time where it is
    largest. A peak inside a step that is higher than both its ends makes one of the two ends
    a local maximum of the samples, so it is found; adding these times to the samples makes
    every rule see the maximum itself (docs/timing.md, "The validator").

    Args:
        traj: The trajectory (its segments give the values between samples).
        s: Its dense samples, in time order (both sides of every junction and knot).
        work: Robot and cell.
        limits: The limits it is checked against.

    Returns:
        The peak times, shape (m,), strictly inside sample steps of at least ``JUMP_S``.
    """
    t = s.t
    if len(t) < 3:
        return np.zeros(0)
    use = bound_use(work, limits, s, traj.jerk_limited)
    steps = np.diff(t) >= JUMP_S
    edge = np.full((1, use.shape[1]), -np.inf)
    prev = np.concatenate([edge, use[:-1]])
    nxt = np.concatenate([use[1:], edge])
    peak = (use >= REFINE_FROM) & (use > prev) & (use >= nxt)
    rows, cols = np.nonzero(peak)
    lo_a, lo_c = rows - 1, cols  # the step before the sample
    keep = lo_a >= 0
    lo_a, lo_c = lo_a[keep], lo_c[keep]
    a_idx = np.concatenate([lo_a, rows[rows < len(t) - 1]])
    c_idx = np.concatenate([lo_c, cols[rows < len(t) - 1]])
    ok = steps[a_idx]
    a_idx, c_idx = a_idx[ok], c_idx[ok]
    if a_idx.size == 0:
        return np.zeros(0)
    a, b = t[a_idx].astype(float), t[a_idx + 1].astype(float)
    pick = np.arange(len(a_idx))

    def value(x: np.ndarray) -> np.ndarray:
        return bound_use(work, limits, traj.sample(x), traj.jerk_limited)[pick, c_idx]

    x1, x2 = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    f1, f2 = value(x1), value(x2)
    for _ in range(PEAK_ITERATIONS):
        left = f1 >= f2  # the maximum lies in [a, x2]
        b = np.where(left, x2, b)
        a = np.where(left, a, x1)
        x_new = np.where(left, b - _GOLDEN * (b - a), a + _GOLDEN * (b - a))
        f_new = value(x_new)
        x1, x2 = np.where(left, x_new, x2), np.where(left, x1, x_new)
        f1, f2 = np.where(left, f_new, f2), np.where(left, f1, f_new)
    # One parabolic step through (x1, f1), (x2, f2) and the better end of the bracket.
    fa, fb = value(a), value(b)
    xe, fe = np.where(fa >= fb, a, b), np.maximum(fa, fb)
    xs = np.stack([x1, x2, xe])
    fs = np.stack([f1, f2, fe])
    d1, d2 = xs[1] - xs[0], xs[2] - xs[0]
    g1, g2 = fs[1] - fs[0], fs[2] - fs[0]
    den = 2.0 * (d1 * g2 - d2 * g1)
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = xs[0] + (d1 * d1 * g2 - d2 * d2 * g1) / den
    inside = np.isfinite(vertex) & (vertex > a) & (vertex < b)
    x_par = np.where(inside, vertex, x1)
    f_par = value(x_par)
    cand_x = np.stack([x1, x2, x_par])
    cand_f = np.stack([f1, f2, f_par])
    best = cand_x[np.argmax(cand_f, axis=0), np.arange(len(pick))]
    return np.unique(best)


def with_peaks(traj: Trajectory, s: Samples, work: Workcell, limits: LimitSet) -> Samples:
    """``s`` with the samples of :func:`peak_times` added, in time order."""
    extra = peak_times(traj, s, work, limits)
    if extra.size == 0:
        return s
    more = traj.sample(extra)
    order = np.argsort(np.concatenate([s.t, extra]), kind="stable")
    return Samples(
        *(
            np.concatenate([getattr(s, f), getattr(more, f)])[order]
            for f in Samples.__dataclass_fields__
        )
    )


def validate(
    traj: Trajectory, work: Workcell, limits: LimitSet, rate_hz: float = RATE_HZ
) -> ValidationReport:
    """Check ``traj`` densely against every limit and rule (docs/timing.md).

    Args:
        traj: The trajectory.
        work: Robot and cell.
        limits: The limits it was timed for (speed, payload).
        rate_hz: Sampling rate, at least 1 kHz.

    Returns:
        A report; ``report.ok`` tells whether the trajectory is valid.
    """
    dense = traj.dense_samples(max(rate_hz, RATE_HZ))
    return validate_samples(traj, with_peaks(traj, dense, work, limits), work, limits)


def _position_violations(s: Samples, limits: LimitSet) -> list[LimitViolation]:
    """The worst sample of every joint outside its range by more than REL_TOL of its span."""
    violations: list[LimitViolation] = []
    span = limits.joints.position_max - limits.joints.position_min
    for j, name in enumerate(JOINT_NAMES):
        below = limits.joints.position_min[j] - s.q[:, j]
        above = s.q[:, j] - limits.joints.position_max[j]
        worst = np.maximum(below, above)
        i = int(np.argmax(worst))
        if worst[i] > REL_TOL * span[j]:
            bound = (
                limits.joints.position_min[j]
                if below[i] > above[i]
                else limits.joints.position_max[j]
            )
            violations.append(
                LimitViolation(
                    "position",
                    name,
                    float(s.t[i]),
                    float(s.q[i, j]),
                    float(bound),
                    _unit("position", j),
                )
            )

    return violations


def _event_violations(traj: Trajectory, s: Samples, work: Workcell) -> list[LimitViolation]:
    """Magnet events: at rest, on the location, at pick height (clearance height for a pawn
    held above it), through the dwell."""
    cell = work.cell
    geo = work.robot.geometry
    violations: list[LimitViolation] = []
    for ev in traj.events:
        xr, yr = _place_xy(traj, work, ev.location)
        inside = (s.t >= ev.time_s - 1e-12) & (s.t <= ev.time_s + ev.dwell_s + 1e-12)
        at = traj.sample(np.concatenate([[ev.time_s, ev.time_s + ev.dwell_s], s.t[inside]]))
        p = forward(geo, at.q)
        off = np.hypot(p[:, 0] - xr, p[:, 1] - yr)
        z = cell.clear_z_m if ev.kind == "magnet_held" else cell.pick_z_m
        dz = np.abs(p[:, 2] - z)
        err = np.maximum(off, dz)
        if np.max(err) > EVENT_POS_TOL_M:
            violations.append(
                LimitViolation(
                    "magnet-position", None, ev.time_s, float(np.max(err)), EVENT_POS_TOL_M, "m"
                )
            )
        speed = float(np.max(np.abs(at.qd)))
        if speed > REST_TOL:
            violations.append(
                LimitViolation("magnet-rest", None, ev.time_s, speed, REST_TOL, "(joint speed)")
            )

    return violations


def validate_samples(
    traj: Trajectory, s: Samples, work: Workcell, limits: LimitSet
) -> ValidationReport:
    """Check the samples ``s`` of ``traj`` against every rule of :func:`validate`.

    :func:`validate` passes the dense samples of ``traj``; a sampled file's own samples are
    passed as they are (:mod:`scara_traj.check`). ``traj`` gives the magnet events (sampled
    through :meth:`Trajectory.sample` over their dwells), the places and whether jerk is
    limited.

    Args:
        traj: The trajectory the samples are of.
        s: Samples in time order; both sides of every junction and knot included.
        work: Robot and cell.
        limits: The limits it was timed for (speed, payload).

    Returns:
        A report; ``report.ok`` tells whether the samples are valid.
    """
    cell = work.cell
    geo = work.robot.geometry
    violations: list[LimitViolation] = []

    violations += _position_violations(s, limits)

    ratios = dynamic_ratios(work, limits, s, traj.jerk_limited)
    for key, r in ratios.items():
        if r.ratio > 1 + REL_TOL:
            rule, _, joint = key.partition(" ")
            unit = "m/s^2" if rule == "retention" else _unit(rule, JOINT_NAMES.index(joint))
            violations.append(LimitViolation(rule, joint or None, r.time_s, r.value, r.bound, unit))

    pose = forward(geo, s.q)
    violations += _event_violations(traj, s, work)

    # Vertical rule: below clearance, within the drift radius of some location.
    locs = _places(traj, work)
    low = pose[:, 2] < cell.clear_z_m - 1e-9
    if np.any(low):
        d = np.hypot(pose[low, 0, None] - locs[None, :, 0], pose[low, 1, None] - locs[None, :, 1])
        drift = d.min(axis=1)
        i = int(np.argmax(drift))
        if drift[i] > cell.vertical_drift_m * (1 + REL_TOL):
            violations.append(
                LimitViolation(
                    "vertical",
                    None,
                    float(s.t[low][i]),
                    float(drift[i]),
                    cell.vertical_drift_m,
                    "m",
                )
            )

    # Pawn clearance: the carried pawn's disc against the disc of a pawn that may stand on
    # any other place (every place but its own source and target).
    ons = [ev for ev in traj.events if ev.kind in MAGNET_ON_KINDS]
    offs = [ev for ev in traj.events if ev.kind == "magnet_off"]
    candidates = _pawn_places(traj, work) if ons else ()
    for on in ons:
        off_ev = next((e for e in offs if e.time_s > on.time_s), None)
        t_end = off_ev.time_s if off_ev else traj.duration_s
        m = (s.t >= on.time_s) & (s.t <= t_end)
        ends = [on.location] + ([off_ev.location] if off_ev else [])
        hit = pawn_body_violation(cell, s.t[m], pose[m, :3], other_places(candidates, ends))
        if hit is not None:
            violations.append(hit)

    # Continuity and consistency of the samples themselves.
    violations += pair_violations(s, limits.joints, traj.jerk_limited)
    return ValidationReport(tuple(violations), MappingProxyType(ratios), len(s.t))


def check(traj: Trajectory, work: Workcell, limits: LimitSet) -> ValidationReport:
    """Validate and raise :class:`LimitViolation` on the first broken rule."""
    report = validate(traj, work, limits)
    report.raise_if_invalid()
    return report


__all__ = [
    "LimitSet",
    "Ratio",
    "ValidationReport",
    "cell_to_robot",
    "check",
    "dynamic_ratios",
    "bound_use",
    "limit_set",
    "peak_times",
    "validate",
    "with_peaks",
    "validate_samples",
]
