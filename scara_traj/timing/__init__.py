"""Timing methods behind one interface: every one returns a validated Trajectory.

* ``seed`` — the report's stop-and-go V+ program, trapezoidal velocity (the baseline);
* ``seed-scurve`` — the same with jerk-limited S-curves;
* ``toppra`` — time-optimal along a blended path (velocity, acceleration, torque through
  Pinocchio, payload retention);
* ``ruckig`` — jerk-limited, chained state-to-state segments with optimised via velocities.

Use :func:`time_plan` for a whole cycle and :func:`time_leg` for one rest-to-rest leg. A
:class:`LegCache` shares leg timings between cycles (a leg's timing depends only on its
via-points, the limits and whether it carries).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from scara_traj.cell import Workcell
from scara_traj.errors import ConfigError
from scara_traj.planner import Dwell, Leg, Plan
from scara_traj.trajectory import Event, PolySegment, SegmentInfo, Trajectory, concatenate
from scara_traj.validate import LimitSet, check

METHODS: tuple[str, ...] = ("seed", "seed-scurve", "toppra", "ruckig")
"""Every timing method, baseline first."""
JERK_LIMITED = {"seed": False, "seed-scurve": True, "toppra": False, "ruckig": True}


def _check_method(method: str) -> None:
    if method not in METHODS:
        raise ConfigError("method", "", f"must be one of {', '.join(METHODS)} (got {method!r})")


def time_leg(leg: Leg, work: Workcell, method: str, limits: LimitSet) -> Trajectory:
    """Time one leg with ``method``; the result has passed dense validation.

    The returned trajectory carries check events (magnet on at its start and off at its end
    when carrying), so that validation sees the pawn held throughout.

    Raises:
        ConfigError: for an unknown method.
        InfeasibleError: when no valid timing exists under these limits.
    """
    _check_method(method)
    if method in ("seed", "seed-scurve"):
        from scara_traj.timing.baseline import time_leg_seed

        return time_leg_seed(leg, work, limits, scurve=method == "seed-scurve")
    if method == "toppra":
        from scara_traj.timing.toppra_ import time_leg_toppra

        return time_leg_toppra(leg, work, limits)
    from scara_traj.timing.ruckig_ import time_leg_ruckig

    return time_leg_ruckig(leg, work, limits)


def _leg_key(leg: Leg) -> tuple:
    return (
        leg.src.name,
        leg.dst.name,
        leg.src_down,
        leg.dst_down,
        leg.carrying,
        leg.waypoints.tobytes(),
    )


@dataclass
class LegCache:
    """Leg timings of one (workcell, method, limits), reused across cycles.

    Attributes:
        work: Robot and cell.
        method: Timing method.
        limits: Limits at the chosen speed and payload.
    """

    work: Workcell
    method: str
    limits: LimitSet
    _legs: dict[tuple, Trajectory] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        _check_method(self.method)

    def leg(self, leg: Leg) -> Trajectory:
        """The timed leg, computed once."""
        key = _leg_key(leg)
        traj = self._legs.get(key)
        if traj is None:
            traj = time_leg(leg, self.work, self.method, self.limits)
            self._legs[key] = traj
        return traj

    def leg_duration(self, leg: Leg) -> float:
        """Duration of the timed leg in [s]."""
        return self.leg(leg).duration_s


def _dwell(step: Dwell, q, method: str, jerk: bool) -> Trajectory:
    return Trajectory(
        (PolySegment.hold(q, step.duration_s),),
        (SegmentInfo("dwell", step.place.name, step.place.name, step.kind == "magnet_on"),),
        (Event(0.0, step.kind, step.place.name, step.duration_s),),
        method,
        jerk,
        places=((step.place.name, step.place.x_m, step.place.y_m),),
    )


def time_plan(
    plan: Plan,
    work: Workcell,
    method: str,
    limits: LimitSet,
    cache: LegCache | None = None,
    validate: bool = True,
) -> Trajectory:
    """Time a whole cycle: legs by ``method``, dwells at rest with their magnet events.

    Args:
        plan: The cycle.
        work: Robot and cell.
        method: One of :data:`METHODS`.
        limits: Limits at the chosen speed and payload.
        cache: Leg timings to reuse (must be for the same work, method and limits).
        validate: Check the whole cycle densely (every leg has been checked already).

    Raises:
        InfeasibleError: when a leg has no valid timing.
        LimitViolation: should the assembled cycle fail validation.
    """
    if cache is None:
        cache = LegCache(work, method, limits)
    elif cache.method != method or cache.limits is not limits or cache.work is not work:
        raise ValueError("time_plan: the cache belongs to another method, limits or workcell")
    jerk = JERK_LIMITED[method]
    parts: list[Trajectory] = []
    for step in plan.steps:
        if isinstance(step, Leg):
            parts.append(replace(cache.leg(step), events=()))
        else:
            parts.append(_dwell(step, step.place.q_pick, method, jerk))
    if not parts:
        rest = SegmentInfo("rest", plan.start.name, plan.start.name)
        return Trajectory((PolySegment.hold(plan.start.q_clear, 0.0),), (rest,), (), method, jerk)
    traj = concatenate(parts)
    if validate:
        check(traj, work, limits)
    return traj


__all__ = ["JERK_LIMITED", "METHODS", "LegCache", "time_leg", "time_plan"]
