"""The one Trajectory type every timing method returns (its segments: :mod:`.segments`).

A :class:`Trajectory` is a sequence of segments laid end to end in time, plus the magnet
events. Two kinds of segment cover every method:

* :class:`PolySegment` — piecewise cubic polynomials (constant jerk per piece) in every joint:
  holds, trapezoids, S-curves and ruckig profiles are exactly of this form;
* :class:`PathSegment` — a geometric path ``q(s)`` with a piecewise-constant path acceleration
  ``s̈`` between grid points (toppra's parametrisation), sampled through the chain rule.

Both can be sampled at any times (position, velocity, acceleration, jerk), and slowed down
uniformly by a time-scaling factor. Each segment comes with a :class:`SegmentInfo`: its kind
and the places it goes from and to, as fields (its text label is derived from them).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from itertools import pairwise
from typing import Any

import numpy as np

from scara_traj.budget import sample_count
from scara_traj.config import readonly_array
from scara_traj.trajectory.codec import boolean, number, segment_from_dict, segment_to_dict
from scara_traj.trajectory.segments import (
    DOF,
    PolySegment,
    Samples,
    Segment,
    local_sample_times,
    poly_states,
)

MAGNET_ON_KINDS = frozenset({"magnet_on", "magnet_held"})
"""Event kinds after which the magnet is on (:meth:`Trajectory.magnet_on`)."""


@dataclass(frozen=True)
class Event:
    """A magnet switch.

    Attributes:
        time_s: When the magnet switches, in [s] from the trajectory start.
        kind: ``magnet_on`` or ``magnet_off``; or ``magnet_held``: no switch, the pawn held
            at rest at clearance height above ``location`` (a waiting point, docs/latency.md).
        location: Name of the slot or circle the tool rests on.
        dwell_s: Rest that follows the switch, in [s].
    """

    time_s: float
    kind: str
    location: str
    dwell_s: float

    def shifted(self, dt_s: float) -> Event:
        return Event(self.time_s + dt_s, self.kind, self.location, self.dwell_s)


SEGMENT_KINDS: tuple[str, ...] = (
    "rise",
    "transit",
    "descend",
    "leg",
    "blended",
    "settle",
    "dwell",
    "rest",
    "wait",
)
"""Kinds of :class:`SegmentInfo`: one piece of a leg (``rise``, ``transit``, ``descend``), a
whole leg as one segment (``leg``: toppra's path; ``blended``: ruckig's profile through the
clearance via-points), the hold after a stop-and-go piece (``settle``), the magnet switching
at rest (``dwell``), the zero-length hold of an empty cycle (``rest``) and the hold at a
waiting point, or at the last circle, while a player thinks (``wait``, docs/latency.md)."""
_LEG_KINDS = frozenset({"rise", "transit", "descend", "leg", "blended"})


@dataclass(frozen=True)
class SegmentInfo:
    """What one segment of a trajectory is.

    Attributes:
        kind: One of :data:`SEGMENT_KINDS`.
        src: Station the leg (or the dwell, or the rest) starts at, e.g. ``s1,1``.
        dst: Station it ends at (``src`` itself for a dwell and a rest).
        carrying: Whether the magnet is on throughout: a pawn is carried, or, for a dwell,
            the magnet switches on as it starts (off for a ``magnet_off`` dwell).

    Raises:
        ValueError: for an unknown kind, an empty place, or a dwell or rest that moves
            between two places.
    """

    kind: str
    src: str
    dst: str
    carrying: bool = False

    def __post_init__(self) -> None:
        if self.kind not in SEGMENT_KINDS:
            raise ValueError(
                f"segment kind must be one of {', '.join(SEGMENT_KINDS)} (got {self.kind!r})"
            )
        if not self.src or not self.dst:
            raise ValueError(f"{self.kind} segment: src and dst must name places")
        if self.kind in ("dwell", "rest", "wait") and self.src != self.dst:
            raise ValueError(f"a {self.kind} stays on one place (got {self.src}→{self.dst})")

    @property
    def is_leg(self) -> bool:
        """Whether the segment moves the tool along a leg (every kind but settle, dwell, rest)."""
        return self.kind in _LEG_KINDS

    @property
    def text(self) -> str:
        """The label: ``rise carry s1,1→c5``, ``carry s1,1→c5`` (a whole leg),
        ``dwell magnet_on s1,1``, ``settle``, ``rest``."""
        if self.kind == "dwell":
            return f"dwell magnet_{'on' if self.carrying else 'off'} {self.src}"
        if not self.is_leg:
            return self.kind
        leg = f"{'carry' if self.carrying else 'move'} {self.src}→{self.dst}"
        return leg if self.kind == "leg" else f"{self.kind} {leg}"

    @property
    def caption(self) -> str:
        """The label for people: an empty move on the spot (the final depart) reads
        ``depart c7``."""
        if self.is_leg and not self.carrying and self.src == self.dst:
            return f"depart {self.src}"
        return self.text


@dataclass(frozen=True)
class Trajectory:
    """A timed joint trajectory with its magnet events.

    Attributes:
        segments: Segments laid end to end.
        info: What each segment is (kind, from and to places), one per segment.
        events: Magnet events, in time order.
        method: Timing method that produced it (``seed``, ``seed-scurve``, ``toppra``,
            ``ruckig``, ``bound``).
        jerk_limited: Whether the method limits jerk (then validation checks jerk).
        places: (name, x, y) in the robot frame [m] of every place the tool goes down to;
            below clearance height it may only be above one of them.
    """

    segments: tuple[Segment, ...]
    info: tuple[SegmentInfo, ...]
    events: tuple[Event, ...]
    method: str
    jerk_limited: bool
    places: tuple[tuple[str, float, float], ...] = ()
    starts: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if len(self.info) != len(self.segments):
            raise ValueError("Trajectory: one SegmentInfo per segment")
        if not all(isinstance(i, SegmentInfo) for i in self.info):
            raise TypeError("Trajectory: info must hold SegmentInfo (kind, src, dst), not text")
        durations = [seg.duration_s for seg in self.segments]
        object.__setattr__(
            self, "starts", readonly_array(np.concatenate([[0.0], np.cumsum(durations)]))
        )

    @classmethod
    def dwell(
        cls,
        q: np.ndarray,
        kind: str,
        place: tuple[str, float, float],
        duration_s: float,
        method: str,
        jerk_limited: bool,
    ) -> Trajectory:
        """The tool at rest at ``q`` on a place for ``duration_s`` [s] as the magnet switches.

        Args:
            q: Joint positions of the rest (at pick height; clearance height for
                ``magnet_held``).
            kind: The event: ``magnet_on``, ``magnet_off`` or ``magnet_held``.
            place: (name, x, y) of the place in the robot frame [m].
            duration_s: The dwell [s].
            method: The method to name.
            jerk_limited: Whether the trajectory it joins limits jerk.
        """
        name = place[0]
        return cls(
            (PolySegment.hold(q, duration_s),),
            (SegmentInfo("dwell", name, name, kind == "magnet_on"),),
            (Event(0.0, kind, name, duration_s),),
            method,
            jerk_limited,
            (place,),
        )

    def to_dict(self) -> dict | None:
        """The trajectory as plain JSON values (floats exact, :meth:`from_dict` gives it back),
        or None if a segment cannot be written (:func:`~.codec.segment_to_dict`)."""
        segments = [segment_to_dict(s) for s in self.segments]
        if any(s is None for s in segments):
            return None
        return {
            "method": self.method,
            "jerk_limited": self.jerk_limited,
            "segments": segments,
            "info": [[i.kind, i.src, i.dst, i.carrying] for i in self.info],
            "events": [[e.time_s, e.kind, e.location, e.dwell_s] for e in self.events],
            "places": [[n, x, y] for n, x, y in self.places],
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Trajectory:
        """The trajectory of :meth:`to_dict`.

        Raises:
            ValueError, TypeError, KeyError: for anything that is not such a dict (wrong
                shapes, non-finite numbers, grids that do not start at 0 and increase, unknown
                segment kinds, …).
        """
        info = tuple(
            SegmentInfo(str(kind), str(src), str(dst), boolean(carrying))
            for kind, src, dst, carrying in data["info"]
        )
        events = tuple(
            Event(number(t), str(kind), str(loc), number(dwell))
            for t, kind, loc, dwell in data["events"]
        )
        return cls(
            tuple(segment_from_dict(s) for s in data["segments"]),
            info,
            events,
            str(data["method"]),
            boolean(data["jerk_limited"]),
            tuple((str(n), number(x), number(y)) for n, x, y in data["places"]),
        )

    @property
    def duration_s(self) -> float:
        """Total duration in [s]."""
        return float(self.starts[-1])

    @property
    def labels(self) -> tuple[str, ...]:
        """The text of every segment's info (``rise carry s1,1→c5``, ``dwell magnet_on c5`` …)."""
        return tuple(i.text for i in self.info)

    def segment_times(self) -> np.ndarray:
        """Start time of every segment and the end time, shape (len(segments) + 1,) [s]."""
        return self.starts

    def magnet_on(self, t: np.ndarray) -> np.ndarray:
        """Whether the magnet is on at times ``t`` [s] (on from a ``magnet_on`` or
        ``magnet_held`` event on, off from a ``magnet_off`` event on)."""
        t = np.asarray(t, dtype=float)
        events = self.events
        if len(events) > 2:
            times = np.array([ev.time_s for ev in events])
            if bool(np.all(times[1:] >= times[:-1])):  # in time order: the last event reached
                on = np.array([ev.kind in MAGNET_ON_KINDS for ev in events] + [False])
                idx = np.searchsorted(times, t, side="right") - 1
                return on[np.where(np.isnan(t), -1, idx)]  # NaN: no event reached
        state = np.zeros(t.shape, dtype=bool)
        for ev in events:
            state = np.where(t >= ev.time_s, ev.kind in MAGNET_ON_KINDS, state)
        return state

    def sample(self, t: Sequence[float] | np.ndarray) -> Samples:
        """Joint states at times ``t`` in [s] (clipped to [0, duration])."""
        t = np.asarray(t, dtype=float)
        if t.ndim != 1:
            t = np.atleast_1d(t)
        t = np.minimum(np.maximum(t, 0.0), self.duration_s)
        if len(self.segments) == 1:
            q, qd, qdd, qddd = self.segments[0].sample(t - self.starts[0])
            return Samples(t, q, qd, qdd, qddd, self.magnet_on(t))
        k = np.searchsorted(self.starts, t, side="right") - 1
        k = np.minimum(np.maximum(k, 0), len(self.segments) - 1)
        if self._poly is not None:  # all pieces at once, in any order
            q, qd, qdd, qddd = self._poly.sample(k, t - self.starts.take(k))
            return Samples(t, q, qd, qdd, qddd, self.magnet_on(t))
        if len(t) > 1 and not bool(np.all(k[1:] >= k[:-1])):
            # Out of time order: sampled in order, then put back (each time's state is the
            # same either way).
            order = np.argsort(t, kind="stable")
            back = np.empty_like(order)
            back[order] = np.arange(len(order))
            s = self.sample(t.take(order))
            return Samples(
                *(getattr(s, f).take(back, axis=0) for f in Samples.__dataclass_fields__)
            )
        # Each segment's times are a slice of them; the PolySegments' all in one pass.
        edges = np.searchsorted(k, np.arange(len(self.segments) + 1), side="left").tolist()
        local = t - self.starts.take(k)
        q, qd, qdd, qddd = (np.empty((len(t), DOF)) for _ in range(4))
        polys, among = self._polys
        if polys is not None:
            at = np.flatnonzero(among.take(k) >= 0)
            if at.size:
                vals = polys.sample(among.take(k.take(at)), local.take(at))
                q[at], qd[at], qdd[at], qddd[at] = vals
        for i, (lo, hi) in enumerate(pairwise(edges)):
            if hi > lo and (polys is None or among[i] < 0):
                part = slice(lo, hi)
                q[part], qd[part], qdd[part], qddd[part] = self.segments[i].sample(local[part])
        return Samples(t, q, qd, qdd, qddd, self.magnet_on(t))

    @cached_property
    def _polys(self) -> tuple[_PolyTable | None, np.ndarray]:
        """The :class:`PolySegment` s among other segments in one table (sampled in one
        pass), and each segment's index in it (−1 for the others); None without any."""
        among = np.full(len(self.segments), -1)
        polys = [i for i, seg in enumerate(self.segments) if isinstance(seg, PolySegment)]
        if not polys:
            return None, among
        among[polys] = np.arange(len(polys))
        return _PolyTable.of([self.segments[i] for i in polys]), among  # type: ignore[misc]

    @cached_property
    def _poly(self) -> _PolyTable | None:
        """:attr:`_polys`' table when every segment is a :class:`PolySegment` (its index in
        the table is its own: sampled in one pass), else None."""
        polys, among = self._polys
        return polys if polys is not None and bool(np.all(among >= 0)) else None

    def sample_uniform(self, rate_hz: float) -> Samples:
        """Samples on a uniform grid at ``rate_hz`` including both ends.

        Raises:
            BudgetError: when they would exceed the sample budget (:mod:`scara_traj.budget`).
        """
        n = sample_count(self.duration_s, rate_hz)
        return self.sample(np.linspace(0.0, self.duration_s, n))

    def dense_samples(self, rate_hz: float = 1000.0) -> Samples:
        """Samples at ``rate_hz`` or finer inside every segment, both ends of each included.

        Every junction is sampled from both sides, so jumps of acceleration at segment
        boundaries are seen.

        Raises:
            BudgetError: when they would exceed the sample budget (:mod:`scara_traj.budget`).
        """
        knots = sum(2 * len(seg.knot_times()) + 2 for seg in self.segments)
        sample_count(self.duration_s, rate_hz, knots)  # BudgetError before allocating
        # Events fall on segment boundaries: a segment's magnet state is that of its inside,
        # also at its end sample (a descent ends as the magnet switches on).
        mids = self.starts[:-1] + 0.5 * np.array([seg.duration_s for seg in self.segments])
        on = self.magnet_on(mids)
        locals_ = [local_sample_times(seg, rate_hz) for seg in self.segments]
        sizes = [len(x) for x in locals_]
        edges = np.cumsum([0, *sizes]).tolist()
        t = np.concatenate([local + self.starts[i] for i, local in enumerate(locals_)])
        if self._poly is not None:
            k = np.repeat(np.arange(len(self.segments)), sizes)
            q, qd, qdd, qddd = self._poly.sample(k, np.concatenate(locals_))
        else:
            q, qd, qdd, qddd = (np.empty((len(t), DOF)) for _ in range(4))
            polys, among = self._polys
            if polys is not None:  # the PolySegments' samples in one pass
                k = np.repeat(among, sizes)
                at = np.flatnonzero(k >= 0)
                vals = polys.sample(k.take(at), np.concatenate(locals_).take(at))
                q[at], qd[at], qdd[at], qddd[at] = vals
            for i, (seg, local) in enumerate(zip(self.segments, locals_, strict=True)):
                if polys is None or among[i] < 0:
                    part = slice(edges[i], edges[i + 1])
                    q[part], qd[part], qdd[part], qddd[part] = seg.sample(local)
        return Samples(t, q, qd, qdd, qddd, np.repeat(on, sizes))

    def place_xy(self, name: str) -> tuple[float, float] | None:
        """Robot-frame (x, y) [m] of a place this trajectory visits, or None."""
        for n, x, y in self.places:
            if n == name:
                return x, y
        return None

    def then(self, other: Trajectory) -> Trajectory:
        """This trajectory followed by ``other`` (events shifted)."""
        return concatenate([self, other])

    def segment_slice(self, start: int, stop: int) -> Trajectory:
        """Segments ``start:stop`` as a trajectory from time 0 (events inside kept)."""
        t0, t1 = self.starts[start], self.starts[stop]
        events = tuple(
            ev.shifted(-t0) for ev in self.events if t0 - 1e-12 <= ev.time_s < t1 - 1e-12
        )
        return Trajectory(
            self.segments[start:stop],
            self.info[start:stop],
            events,
            self.method,
            self.jerk_limited,
            self.places,
        )


@dataclass(frozen=True)
class _PolyTable:
    """The pieces of a trajectory's :class:`PolySegment` s laid end to end, for sampling
    them all in one pass with the arithmetic of :meth:`PolySegment.sample` (equal results).

    Attributes:
        planes: The segments' :attr:`PolySegment.planes`, concatenated, each (M, 4).
        first: Index of each segment's first piece in ``planes``, shape (segments,).
        last: Index of each segment's last piece, shape (segments,).
        starts: Local start time of every piece [s], shape (M,).
        durations: Each segment's duration [s], shape (segments,).
        breaks: (segment, break) of every break of every segment, as complex numbers
            (numpy orders them lexicographically: by segment, then by break).
        shift: Per segment, what turns a count of ``breaks`` into its piece index.
    """

    planes: tuple[np.ndarray, ...]
    first: np.ndarray
    last: np.ndarray
    starts: np.ndarray
    durations: np.ndarray
    breaks: np.ndarray
    shift: np.ndarray

    @staticmethod
    def of(segments: Sequence[PolySegment]) -> _PolyTable:
        counts = np.array([len(seg.breaks) - 1 for seg in segments])
        first = np.concatenate([[0], np.cumsum(counts)[:-1]])
        planes = tuple(np.concatenate([seg.planes[i] for seg in segments]) for i in range(5))
        breaks = np.concatenate([seg.breaks for seg in segments]).astype(complex)
        breaks.real = np.repeat(np.arange(len(segments)), counts + 1)
        breaks.imag = np.concatenate([seg.breaks for seg in segments])
        before = np.concatenate([[0], np.cumsum(counts + 1)[:-1]])  # breaks of earlier segments
        return _PolyTable(
            planes,
            first,
            first + counts - 1,
            np.concatenate([seg.breaks[:-1] for seg in segments]),
            np.array([seg.duration_s for seg in segments]),
            breaks,
            before - first + 1,
        )

    def sample(
        self, k: np.ndarray, local: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd, qddd) at local times ``local`` [s] of segments ``k`` (each point's
        segment, any order)."""
        local = np.minimum(np.maximum(local, 0.0), self.durations.take(k))
        # Per point, how many breaks of its segment it has reached (PolySegment.sample's
        # search), from one search of (segment, local time) among all (segment, break).
        key = np.empty(len(local), dtype=complex)
        key.real = k
        key.imag = local
        count = np.searchsorted(self.breaks, key, side="right")
        piece = np.minimum(
            np.maximum(count - self.shift.take(k), self.first.take(k)), self.last.take(k)
        )
        return poly_states(self.planes, piece, local - self.starts.take(piece))


def concatenate(parts: Sequence[Trajectory]) -> Trajectory:
    """Lay trajectories end to end (a game cycle, then a sort cycle ...).

    Raises:
        ValueError: on an empty list or mixed methods.
    """
    if not parts:
        raise ValueError("concatenate needs at least one trajectory")
    methods = {p.method for p in parts}
    if len(methods) != 1:
        raise ValueError(f"cannot concatenate trajectories of methods {sorted(methods)}")
    segments: list[Segment] = []
    info: list[SegmentInfo] = []
    events: list[Event] = []
    places: dict[str, tuple[str, float, float]] = {}
    offset = 0.0
    for p in parts:
        places.update((pl[0], pl) for pl in p.places)
        segments.extend(p.segments)
        info.extend(p.info)
        events.extend(ev.shifted(offset) for ev in p.events)
        offset += p.duration_s
    return Trajectory(
        tuple(segments),
        tuple(info),
        tuple(events),
        parts[0].method,
        all(p.jerk_limited for p in parts),
        tuple(places.values()),
    )


__all__ = ["MAGNET_ON_KINDS", "SEGMENT_KINDS", "Event", "SegmentInfo", "Trajectory", "concatenate"]
