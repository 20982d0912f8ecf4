"""Timing one rest-to-rest leg (:func:`time_leg`) by a method of the registry, and the
:class:`LegCache` that shares leg timings between cycles (a leg's timing depends only on its
via-points, the limits and whether it carries), owns the :class:`TimingContext` its method
reuses across legs, and keeps the legs of a slow method (``persist`` in the registry) in the
persistent :class:`~scara_traj.timing.store.LegStore`.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from scara_traj.cell import Workcell
from scara_traj.planner import Leg
from scara_traj.timing.context import TimingContext
from scara_traj.timing.registry import (
    TimingMethod,
    get_method,
)
from scara_traj.timing.store import LegStore
from scara_traj.trajectory import Trajectory
from scara_traj.validation import LimitSet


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


def timed_by(
    method: str, leg: Leg, work: Workcell, limits: LimitSet, context: TimingContext
) -> Trajectory:
    """``leg`` timed by ``method`` with ``context`` (densely validated): read from the
    context's store when the method persists and the store holds it, else timed now (and
    stored). Bit-identical to timing it now, either way: how a method uses another's legs
    (``ocp``'s warm start from ``toppra``).

    Raises:
        ParameterError: for an unknown method.
        InfeasibleError: when ``method`` finds no valid timing.
    """
    entry = get_method(method)
    store = context.store if entry.persist else None
    traj = None if store is None else store.load(leg, work, limits, method)
    if traj is None:
        traj = entry.time_leg(leg, work, limits, context)
        if store is not None:
            store.save(leg, work, limits, method, traj)
    return traj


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

    A method flagged ``persist`` in the registry (every built-in one)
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
        self._store = resolve_store(self.store) if self._entry.persist else None
        # the context reads the legs its method needs from another method (a warm start)
        # from the same folder, through a store of its own (this cache's counts stay its own)
        other = (
            None
            if self._store is None
            else LegStore(self._store.root, use_shipped=self._store.use_shipped)
        )
        self.context = TimingContext(self.work.robot, store=other)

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
