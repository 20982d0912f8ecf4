"""Timing a whole :class:`~scara_traj.planner.Plan`: its legs through a
:class:`~scara_traj.timing.legs.LegCache`, its dwells at rest with their magnet events, the
whole densely validated (:func:`time_plan`)."""

from __future__ import annotations

from dataclasses import replace

from scara_traj.cell import Workcell
from scara_traj.planner import Leg, Plan
from scara_traj.timing.legs import LegCache
from scara_traj.trajectory import PolySegment, SegmentInfo, Trajectory, concatenate
from scara_traj.validation import LimitSet, require_valid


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
        method: A registered method's name (:func:`method_names`).
        limits: Limits at the chosen speed and payload.
        cache: Leg timings to reuse (must be for the same work, method and limits).
        validate: Check the whole cycle densely (every leg has been checked already).

    Raises:
        ParameterError: for an unknown method.
        InfeasibleError: when a leg has no valid timing.
        LimitViolation: should the assembled cycle fail validation.
    """
    if cache is None:
        cache = LegCache(work, method, limits)
    elif cache.method != method or cache.limits is not limits or cache.work is not work:
        raise ValueError("time_plan: the cache belongs to another method, limits or workcell")
    jerk = cache.timing_method.jerk_limited
    parts: list[Trajectory] = []
    for step in plan.steps:
        if isinstance(step, Leg):
            parts.append(replace(cache.leg(step), events=()))
        else:
            place = (step.place.name, step.place.x_m, step.place.y_m)
            dwell = Trajectory.dwell(
                step.place.q_pick, step.kind, place, step.duration_s, method, jerk
            )
            parts.append(dwell)
    if not parts:
        rest = SegmentInfo("rest", plan.start.name, plan.start.name)
        return Trajectory((PolySegment.hold(plan.start.q_clear, 0.0),), (rest,), (), method, jerk)
    traj = concatenate(parts)
    if validate:
        require_valid(traj, work, limits)
    return traj
