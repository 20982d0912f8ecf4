"""Timing methods behind one interface: every one returns a validated Trajectory.

The methods are the entries of :mod:`scara_traj.timing.registry`, the one table the API, the
CLI, ``bench`` and the docs read (built in: ``seed``, ``seed-scurve``, ``toppra``,
``ruckig``). Use :func:`time_plan` for a whole cycle and :func:`time_leg` for one
rest-to-rest leg. A :class:`LegCache` shares leg timings between cycles (a leg's timing
depends only on its via-points, the limits and whether it carries) and owns the
:class:`TimingContext` its method reuses across legs.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

from scara_traj.cell import Workcell
from scara_traj.planner import Dwell, Leg, Plan
from scara_traj.timing.context import TimingContext
from scara_traj.timing.registry import (
    REGISTRY,
    TimingMethod,
    get_method,
    method_names,
    methods,
    register,
    unregister,
)
from scara_traj.trajectory import Event, PolySegment, SegmentInfo, Trajectory, concatenate
from scara_traj.validate import LimitSet, check


def __getattr__(name: str) -> object:
    # Read-only views derived from the registry, rebuilt on each access so they follow it.
    if name == "METHODS":
        return method_names()
    if name == "JERK_LIMITED":
        return MappingProxyType({m.name: m.jerk_limited for m in methods()})
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


METHODS: tuple[str, ...]
"""Every timing method's name, in registry order (derived from the registry)."""
JERK_LIMITED: Mapping[str, bool]
"""Whether each method is jerk-limited (derived from the registry)."""


def time_leg(
    leg: Leg,
    work: Workcell,
    method: str,
    limits: LimitSet,
    context: TimingContext | None = None,
) -> Trajectory:
    """Time one leg with ``method``; the result has passed dense validation.

    The returned trajectory carries check events (magnet on at its start and off at its end
    when carrying), so that validation sees the pawn held throughout.

    Args:
        leg: The leg.
        work: Robot and cell.
        method: A registered method's name (:func:`method_names`).
        limits: Limits at the chosen speed and payload.
        context: What the method may reuse across legs of ``work.robot`` (default: a fresh
            one, used for this leg only).

    Raises:
        ParameterError: for an unknown method.
        InfeasibleError: when no valid timing exists under these limits.
    """
    entry = get_method(method)
    if context is None:
        context = TimingContext(work.robot)
    return entry.time_leg(leg, work, limits, context)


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
        method: Timing method (a registered name).
        limits: Limits at the chosen speed and payload.
        context: What the method reuses across this cache's legs (its own, never shared
            with another cache).

    Raises:
        ParameterError: for an unknown method.
    """

    work: Workcell
    method: str
    limits: LimitSet
    context: TimingContext = field(init=False, repr=False)
    _entry: TimingMethod = field(init=False, repr=False)
    _legs: dict[tuple, Trajectory] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        self._entry = get_method(self.method)
        self.context = TimingContext(self.work.robot)

    @property
    def timing_method(self) -> TimingMethod:
        """The registry entry of :attr:`method`."""
        return self._entry

    def leg(self, leg: Leg) -> Trajectory:
        """The timed leg, computed once."""
        key = _leg_key(leg)
        traj = self._legs.get(key)
        if traj is None:
            traj = self._entry.time_leg(leg, self.work, self.limits, self.context)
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
            parts.append(_dwell(step, step.place.q_pick, method, jerk))
    if not parts:
        rest = SegmentInfo("rest", plan.start.name, plan.start.name)
        return Trajectory((PolySegment.hold(plan.start.q_clear, 0.0),), (rest,), (), method, jerk)
    traj = concatenate(parts)
    if validate:
        check(traj, work, limits)
    return traj


__all__ = [
    "JERK_LIMITED",
    "METHODS",
    "REGISTRY",
    "LegCache",
    "TimingContext",
    "TimingMethod",
    "get_method",
    "method_names",
    "methods",
    "register",
    "time_leg",
    "time_plan",
    "unregister",
]
