"""Timing methods behind one interface: every one returns a validated Trajectory.

The methods are the entries of :mod:`scara_traj.timing.registry`, the one table the API, the
CLI, ``bench`` and the docs read (built in: ``seed``, ``seed-scurve``, ``toppra``,
``ruckig``, ``ocp``, ``ocp-jerk``). Use :func:`time_plan` for a whole cycle and
:func:`time_leg` for one rest-to-rest leg. A :class:`LegCache` shares leg timings between
cycles (a leg's timing depends only on its via-points, the limits and whether it carries),
owns the :class:`TimingContext` its method reuses across legs, keeps the legs of a slow method
(``persist`` in the registry) in the persistent :class:`LegStore` of
:mod:`scara_traj.timing.store`, and times many legs at once in worker processes
(:meth:`LegCache.prefill`, :func:`prefill`).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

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
from scara_traj.timing.store import LegStore, StoreError, from_payload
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


StoreChoice = LegStore | str | os.PathLike | bool | None
"""What :class:`LegCache` takes as ``store``: True for the default store (``--cache``,
``$SCARA_TRAJ_CACHE`` or the user's cache folder), a :class:`LegStore` or its folder, or
False / None for none."""


def resolve_store(store: StoreChoice) -> LegStore | None:
    """The :class:`LegStore` that ``store`` names (see :data:`StoreChoice`)."""
    if store is None or store is False:
        return None
    if store is True:
        return LegStore.default()
    if isinstance(store, LegStore):
        return store
    return LegStore(Path(store))


@dataclass
class LegCache:
    """Leg timings of one (workcell, method, limits), reused across cycles.

    A method flagged ``persist`` in the registry (every one but the stop-and-go baselines)
    also keeps its legs in a persistent :class:`~scara_traj.timing.store.LegStore`: a leg is
    looked up there before it is timed (trusted only after its checks and dense validation)
    and stored once timed, so that it is solved once per machine. :meth:`prefill` times many
    legs at once in worker processes.

    Attributes:
        work: Robot and cell.
        method: Timing method (a registered name).
        limits: Limits at the chosen speed and payload.
        store: The persistent store for a ``persist`` method (see :data:`StoreChoice`;
            default: the user's, ``$SCARA_TRAJ_CACHE`` moves it); ignored for other methods.
        context: What the method reuses across this cache's legs (its own, never shared
            with another cache).
        computed: Legs timed by this cache (not served from memory or the store).

    Raises:
        ParameterError: for an unknown method.
        StoreError: for a store folder that is a file.
    """

    work: Workcell
    method: str
    limits: LimitSet
    store: StoreChoice = True
    context: TimingContext = field(init=False, repr=False)
    computed: int = field(init=False, default=0)
    _entry: TimingMethod = field(init=False, repr=False)
    _store: LegStore | None = field(init=False, repr=False, default=None)
    _legs: dict[tuple, tuple[Leg, Trajectory]] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        self._entry = get_method(self.method)
        self.context = TimingContext(self.work.robot)
        self._store = resolve_store(self.store) if self._entry.persist else None

    @property
    def timing_method(self) -> TimingMethod:
        """The registry entry of :attr:`method`."""
        return self._entry

    @property
    def leg_store(self) -> LegStore | None:
        """The persistent store this cache reads and fills (None: memory only)."""
        return self._store

    def leg(self, leg: Leg) -> Trajectory:
        """The timed leg, computed once (or read from the persistent store)."""
        key = _leg_key(leg)
        hit = self._legs.get(key)
        if hit is not None:
            return hit[1]
        traj = None
        if self._store is not None:
            traj = self._store.load(leg, self.work, self.limits, self.method)
        if traj is None:
            traj = self._entry.time_leg(leg, self.work, self.limits, self.context)
            self.computed += 1
            if self._store is not None:
                self._store.save(leg, self.work, self.limits, self.method, traj)
        self._legs[key] = (leg, traj)
        return traj

    def leg_duration(self, leg: Leg) -> float:
        """Duration of the timed leg in [s]."""
        return self.leg(leg).duration_s

    def legs(self) -> tuple[Leg, ...]:
        """Every leg timed so far, in the order first asked for."""
        return tuple(leg for leg, _ in self._legs.values())

    def missing(self, legs: Iterable[Leg]) -> list[Leg]:
        """Those of ``legs`` (without repeats) neither in memory nor in the store; the ones
        found in the store are loaded into memory."""
        todo: dict[tuple, Leg] = {}
        for leg in legs:
            key = _leg_key(leg)
            if key in self._legs or key in todo:
                continue
            traj = None
            if self._store is not None:
                traj = self._store.load(leg, self.work, self.limits, self.method)
            if traj is None:
                todo[key] = leg
            else:
                self._legs[key] = (leg, traj)
        return list(todo.values())

    def add(self, leg: Leg, traj: Trajectory, save: bool = True) -> None:
        """Keep ``traj``, timed elsewhere by this cache's method, as the timing of ``leg``
        (and, with ``save``, store it when the method persists).

        Raises:
            ValueError: for a trajectory of another method.
        """
        if traj.method != self.method:
            raise ValueError(f"LegCache of {self.method}: got a {traj.method} trajectory")
        self._legs[_leg_key(leg)] = (leg, traj)
        self.computed += 1
        if save and self._store is not None:
            self._store.save(leg, self.work, self.limits, self.method, traj)

    def prefill(
        self,
        legs: Iterable[Leg],
        workers: int | None = None,
        executor: Any | None = None,
        progress: Any | None = None,
    ) -> int:
        """Time every leg of ``legs`` not known yet, in ``workers`` processes (or on
        ``executor``).

        See :func:`prefill`. Returns the number of legs timed.
        """
        return prefill([(self, legs)], workers, executor, progress)


def prefill(
    jobs: Iterable[tuple[LegCache, Iterable[Leg]]],
    workers: int | None = None,
    executor: Any | None = None,
    progress: Any | None = None,
) -> int:
    """Time the legs of several caches at once in one pool of worker processes.

    For each (cache, legs): the legs in memory are skipped, those in its store are loaded
    (:meth:`LegCache.missing`), and the rest are timed by worker processes
    (:func:`scara_traj.parallel.parallel_map`, one leg at a time, ``workers`` default: the CPU
    count), each worker storing what it times as it goes (an interrupted prefill keeps what
    was done), then added to the cache. A leg a worker cannot time (infeasible) is left
    for :meth:`LegCache.leg` to time, and report, in this process. The caches must share one
    workcell (robot and cell). ``executor`` (any :class:`~concurrent.futures.Executor` or a
    Dask ``distributed.Client``, :func:`scara_traj.executor.map_ordered`) runs the legs
    there instead of a new pool, with the same results. ``progress`` (a
    :class:`~scara_traj.progress.Progress`, or anything with ``start(total)`` and
    ``update(steps)``) is told how many legs are to be timed and counts each one done.

    Returns:
        The number of legs timed by the workers.

    Raises:
        ValueError: for caches of different robots or cells.
    """
    from scara_traj.parallel import parallel_map
    from scara_traj.timing import worker

    jobs = list(jobs)
    if not jobs:
        return 0
    work = jobs[0][0].work
    if any(c.work.robot != work.robot or c.work.cell != work.cell for c, _ in jobs):
        raise ValueError("prefill: the caches belong to different robots or cells")
    todo = [(i, leg) for i, (cache, legs) in enumerate(jobs) for leg in cache.missing(legs)]
    if not todo:
        return 0
    specs = [(c.method, c.limits, c.leg_store.root if c.leg_store else None) for c, _ in jobs]
    if progress is not None:
        progress.start(len(todo))
    results = parallel_map(
        worker.time_item,
        todo,
        workers=workers,
        chunksize=1,
        initializer=worker.init,
        initargs=(work.robot, work.cell, specs),
        executor=executor,
        progress=None if progress is None else progress.update,
    )
    done = 0
    for (i, leg), payload in zip(todo, results, strict=True):
        if payload is not None:
            jobs[i][0].add(leg, from_payload(payload), save=False)
            done += 1
    return done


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
    "LegStore",
    "StoreChoice",
    "StoreError",
    "TimingContext",
    "TimingMethod",
    "get_method",
    "method_names",
    "methods",
    "prefill",
    "register",
    "resolve_store",
    "time_leg",
    "time_plan",
    "unregister",
]
