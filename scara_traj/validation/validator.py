"""Dense validation of a trajectory against every limit and rule (docs/timing.md, "The
validator").

A trajectory is valid when, sampled at 1 kHz or finer (both sides of every segment junction
and knot included), no joint leaves its range and no velocity, acceleration, jerk (for
jerk-limited methods), torque or payload-retention value exceeds its bound by more than 1e-6
relative; the tool rests within 0.1 mm of the slot or circle whenever the magnet switches;
below the clearance height the tool moves vertically only; a carried pawn's body stays
``pawn_gap_m`` above every other pawn it overlaps; and the samples agree with each other:
no jump of position or velocity (nor of acceleration, jerk-limited) and every derivative the
rate of change of the one below it (:mod:`scara_traj.validation.rules`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from scara_traj.cell import Workcell
from scara_traj.config import JOINT_NAMES
from scara_traj.errors import LimitViolation
from scara_traj.kinematics import forward
from scara_traj.trajectory import MAGNET_ON_KINDS, Samples, Trajectory
from scara_traj.validation.limits import LimitSet
from scara_traj.validation.peaks import peaks_added
from scara_traj.validation.quantities import Quantities, Ratio, by_joint, ratios_of, unit
from scara_traj.validation.rules import REL_TOL, other_places, pair_violations, pawn_body_violation

EVENT_POS_TOL_M = 1e-4
"""The tool is within 0.1 mm of the location at every magnet event."""
REST_TOL = 1e-9
"""Joint speed below which the tool is at rest, per second."""
RATE_HZ = 1000.0
"""Default validation sampling rate in [Hz]."""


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

    def merged(self, other: ValidationReport) -> ValidationReport:
        """The report of two trajectories checked one after the other (a game and its sort):
        the violations of both, each bound's worse ratio (its time in its own trajectory),
        the samples of both."""
        ratios = dict(self.ratios)
        for key, r in other.ratios.items():
            if key not in ratios or r.ratio > ratios[key].ratio:
                ratios[key] = r
        return ValidationReport(
            self.violations + other.violations,
            MappingProxyType(ratios),
            self.samples + other.samples,
        )

    def active(self, threshold: float = 0.98) -> tuple[str, ...]:
        """Kinds of bound used at ``threshold`` or more (``velocity``, ``torque`` ...)."""
        kinds = {k.split()[0] for k, r in self.ratios.items() if r.ratio >= threshold}
        order = ("velocity", "acceleration", "jerk", "torque", "retention")
        return tuple(k for k in order if k in kinds)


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
    # The torques and retention accelerations of the dense samples serve the peak search and
    # the ratios alike; those of the peaks come from the search's own samples.
    s, quantities = peaks_added(traj, dense, Quantities.of(dense, work, limits), work, limits)
    return _check(traj, s, quantities, work, limits)


def _position_violations(s: Samples, limits: LimitSet) -> list[LimitViolation]:
    """The worst sample of every joint outside its range by more than REL_TOL of its span."""
    lo, hi = limits.joints.position_min, limits.joints.position_max
    q = by_joint(s.q)
    below = lo[:, None] - q
    above = q - hi[:, None]
    worst = np.maximum(below, above)
    at = worst.argmax(axis=1)  # per joint: its first worst sample
    joints = np.arange(4)
    out = worst[joints, at] > REL_TOL * (hi - lo)
    violations: list[LimitViolation] = []
    for j in np.flatnonzero(out):
        i = at[j]
        bound = lo[j] if below[j, i] > above[j, i] else hi[j]
        violations.append(
            LimitViolation(
                "position",
                JOINT_NAMES[j],
                float(s.t[i]),
                float(s.q[i, j]),
                float(bound),
                unit("position", int(j)),
            )
        )
    return violations


def _event_violations(traj: Trajectory, s: Samples, work: Workcell) -> list[LimitViolation]:
    """Magnet events: at rest, on the location, at pick height (clearance height for a pawn
    held above it), through the dwell."""
    if not traj.events:
        return []
    cell = work.cell
    # Every event's times (its switch, its dwell's end, the samples through its dwell) in one
    # sampling of the trajectory.
    times = []
    for ev in traj.events:
        inside = (s.t >= ev.time_s - 1e-12) & (s.t <= ev.time_s + ev.dwell_s + 1e-12)
        times.append(np.concatenate([[ev.time_s, ev.time_s + ev.dwell_s], s.t[inside]]))
    at_all = traj.sample(np.concatenate(times))
    p_all = forward(work.robot.geometry, at_all.q)
    violations: list[LimitViolation] = []
    start = 0
    for ev, ts in zip(traj.events, times, strict=True):
        part = slice(start, start + len(ts))
        start += len(ts)
        xr, yr = _place_xy(traj, work, ev.location)
        p = p_all[part]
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
        speed = float(np.max(np.abs(at_all.qd[part])))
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
    return _check(traj, s, Quantities.of(s, work, limits), work, limits)


def _check(
    traj: Trajectory, s: Samples, quantities: Quantities, work: Workcell, limits: LimitSet
) -> ValidationReport:
    """:func:`validate_samples` of samples whose :class:`Quantities` are known."""
    cell = work.cell
    geo = work.robot.geometry
    violations: list[LimitViolation] = []

    violations += _position_violations(s, limits)

    ratios = ratios_of(s, quantities, limits, traj.jerk_limited)
    for key, r in ratios.items():
        if r.ratio > 1 + REL_TOL:
            rule, _, joint = key.partition(" ")
            u = "m/s^2" if rule == "retention" else unit(rule, JOINT_NAMES.index(joint))
            violations.append(LimitViolation(rule, joint or None, r.time_s, r.value, r.bound, u))

    pose = forward(geo, s.q)
    violations += _event_violations(traj, s, work)

    # Vertical rule: below clearance, within the drift radius of some location.
    locs = _places(traj, work)
    low = np.flatnonzero(pose[:, 2] < cell.clear_z_m - 1e-9)
    if low.size:
        # Distance of every low sample (columns) from every place (rows).
        x, y = pose[:, 0].take(low), pose[:, 1].take(low)
        d = np.hypot(x - locs[:, 0, None], y - locs[:, 1, None])
        drift = d.min(axis=0)
        i = int(np.argmax(drift))
        if drift[i] > cell.vertical_drift_m * (1 + REL_TOL):
            violations.append(
                LimitViolation(
                    "vertical",
                    None,
                    float(s.t[low[i]]),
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
        m = np.flatnonzero((s.t >= on.time_s) & (s.t <= t_end))
        ends = [on.location] + ([off_ev.location] if off_ev else [])
        tool = pose.take(m, axis=0)[:, :3]
        hit = pawn_body_violation(cell, s.t.take(m), tool, other_places(candidates, ends))
        if hit is not None:
            violations.append(hit)

    # Continuity and consistency of the samples themselves.
    violations += pair_violations(s, limits.joints, traj.jerk_limited)
    return ValidationReport(tuple(violations), MappingProxyType(ratios), len(s.t))


def require_valid(traj: Trajectory, work: Workcell, limits: LimitSet) -> ValidationReport:
    """:func:`validate`, raising :class:`LimitViolation` on the first broken rule."""
    report = validate(traj, work, limits)
    report.raise_if_invalid()
    return report


__all__ = [
    "EVENT_POS_TOL_M",
    "RATE_HZ",
    "REST_TOL",
    "ValidationReport",
    "require_valid",
    "validate",
    "validate_samples",
]
