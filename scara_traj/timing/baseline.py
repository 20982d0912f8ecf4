"""The report's stop-and-go strategy (the baseline of every comparison, docs/models.md).

Every piece of a leg — rise, transit, descent — is a separate V+ ``MOVE`` followed by
``BREAK``: rest to rest, joint-interpolated and time-synchronised, with a trapezoidal velocity
(``seed``, V+ ``ACCEL`` profile 0) or a jerk-limited S-curve at the robot's jerk limits
(``seed-scurve``). After each ``BREAK`` the controller settles for the cell's ``settle_s``.
A piece that would break a torque or payload-retention limit (neither scales with the speed
factor) is slowed down uniformly, as a lower ``SPEED`` on that one motion would.
"""

from __future__ import annotations

from scara_traj.cell import Workcell
from scara_traj.planner import Leg
from scara_traj.timing.common import (
    fit_and_validate,
    scurve_line,
    segment_samples,
    slow_down_factor,
    trapezoid_line,
)
from scara_traj.timing.context import TimingContext
from scara_traj.trajectory import PolySegment, Segment, Trajectory
from scara_traj.validation import LimitSet


def time_leg_seed(
    leg: Leg,
    work: Workcell,
    limits: LimitSet,
    context: TimingContext | None = None,
    *,
    scurve: bool = False,
) -> Trajectory:
    """Time a leg stop-and-go (``seed``, or ``seed-scurve`` with ``scurve``).

    Args:
        leg: The leg.
        work: Robot and cell.
        limits: Limits at the chosen speed and payload.
        context: Unused (the registry's signature).
        scurve: S-curve pieces (``seed-scurve``) instead of trapezoids (``seed``).
    """
    method = "seed-scurve" if scurve else "seed"
    segments: list[Segment] = []
    kinds: list[str] = []
    pieces = stop_and_go_pieces(leg, limits, scurve=scurve)
    for i, (kind, seg) in enumerate(zip(leg.kinds, pieces, strict=True)):
        lam = slow_down_factor(work, limits, segment_samples(seg, leg.carrying), scurve)
        if lam < 1.0:
            seg = seg.time_scaled(lam)
        segments.append(seg)
        kinds.append(kind)
        if work.cell.settle_s > 0:
            segments.append(PolySegment.hold(leg.waypoints[i + 1], work.cell.settle_s))
            kinds.append("settle")
    traj, _ = fit_and_validate(leg, segments, kinds, work, limits, method, scurve)
    return traj


def stop_and_go_floor_s(
    leg: Leg, work: Workcell, limits: LimitSet, *, scurve: bool = False
) -> float:
    """A lower bound on the stop-and-go timing's duration (:func:`time_leg_seed`) [s].

    Its pieces at full speed with their settles: the timing slows a piece down where it
    would break a torque or retention limit, and never speeds one up, so it is at least
    this long. Microseconds to compute where the timing takes milliseconds: a method that
    only needs the stop-and-go leg when it is the fastest (``ocp``) skips it when something
    valid is already at most this long.
    """
    pieces = sum(seg.duration_s for seg in stop_and_go_pieces(leg, limits, scurve=scurve))
    return pieces + len(leg.kinds) * max(work.cell.settle_s, 0.0)


def stop_and_go_pieces(leg: Leg, limits: LimitSet, *, scurve: bool = False) -> list[PolySegment]:
    """The stop-and-go pieces of ``leg`` before any slow-down, one per piece of the leg: each
    rest to rest along its joint-space line at full speed, a trapezoid (``seed``) or an S-curve
    at the jerk limits (``seed-scurve``)."""
    line = scurve_line if scurve else trapezoid_line
    w = leg.waypoints
    return [line(w[i], w[i + 1], limits) for i in range(len(leg.kinds))]


def time_leg_seed_scurve(
    leg: Leg, work: Workcell, limits: LimitSet, context: TimingContext | None = None
) -> Trajectory:
    """Time a leg stop-and-go with S-curve pieces (``seed-scurve``)."""
    return time_leg_seed(leg, work, limits, context, scurve=True)
