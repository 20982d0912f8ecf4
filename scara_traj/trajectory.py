"""The one Trajectory type every timing method returns.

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

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from scara_traj.budget import sample_count
from scara_traj.config import readonly_array

DOF = 4


@dataclass(frozen=True)
class Samples:
    """Joint states at sample times.

    Attributes:
        t: Times in [s], shape (n,).
        q: Positions, shape (n, 4), in [rad, rad, m, rad].
        qd: Velocities, shape (n, 4), per second.
        qdd: Accelerations, shape (n, 4), per second².
        qddd: Jerks, shape (n, 4), per second³.
        magnet: Whether the magnet is on, shape (n,).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    qddd: np.ndarray
    magnet: np.ndarray


class Segment(Protocol):
    """A piece of trajectory starting at local time 0."""

    @property
    def duration_s(self) -> float:
        """Duration in [s]."""
        ...

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd, qddd) at local times ``t`` in [s] (clipped to the segment)."""
        ...

    def time_scaled(self, factor: float) -> Segment:
        """The same motion slowed down: velocities × factor, accelerations × factor² ..."""
        ...

    def knot_times(self) -> np.ndarray:
        """Interior times in [s] where derivatives may jump (sampled from both sides)."""
        ...


@dataclass(frozen=True)
class PolySegment:
    """Piecewise cubic joint motion (constant jerk on each piece).

    On piece k, for local time τ = t − breaks[k] in [0, breaks[k+1] − breaks[k]]::

        q = p + v τ + a τ²/2 + j τ³/6

    Attributes:
        breaks: Piece boundaries in [s], shape (m + 1,), starting at 0.
        coeffs: Shape (m, 4, 4): per piece, per joint, (p, v, a, j).
    """

    breaks: np.ndarray
    coeffs: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "breaks", readonly_array(self.breaks))
        object.__setattr__(self, "coeffs", readonly_array(self.coeffs))
        if self.breaks.ndim != 1 or self.coeffs.shape != (len(self.breaks) - 1, DOF, 4):
            raise ValueError("PolySegment: breaks (m+1,) and coeffs (m, 4, 4) must agree")

    @property
    def duration_s(self) -> float:
        return float(self.breaks[-1])

    @staticmethod
    def hold(q: np.ndarray, duration_s: float) -> PolySegment:
        """Rest at ``q`` for ``duration_s``."""
        c = np.zeros((1, DOF, 4))
        c[0, :, 0] = q
        return PolySegment(np.array([0.0, duration_s]), c)

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration_s)
        k = np.clip(np.searchsorted(self.breaks, t, side="right") - 1, 0, len(self.breaks) - 2)
        tau = (t - self.breaks[k])[:, None]
        c = self.coeffs[k]
        p, v, a, j = c[..., 0], c[..., 1], c[..., 2], c[..., 3]
        q = p + tau * (v + tau * (a / 2 + tau * j / 6))
        qd = v + tau * (a + tau * j / 2)
        qdd = a + tau * j
        return q, qd, qdd, j.copy()

    def knot_times(self) -> np.ndarray:
        """Interior piece boundaries in [s] (where acceleration or jerk may jump)."""
        return self.breaks[1:-1]

    def end_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd) at the end."""
        q, qd, qdd, _ = self.sample(np.array([self.duration_s]))
        return q[0], qd[0], qdd[0]

    def time_scaled(self, factor: float) -> PolySegment:
        if not 0 < factor <= 1:
            raise ValueError(f"time-scaling factor must be in (0, 1] (got {factor})")
        powers = factor ** np.arange(4)
        return PolySegment(self.breaks / factor, self.coeffs * powers)


class GeometricPath(Protocol):
    """A path q(s) with derivatives: ``path(s, order)`` returns shape (n, 4)."""

    def __call__(self, s: np.ndarray, order: int = 0) -> np.ndarray: ...


@dataclass(frozen=True)
class PathSegment:
    """A geometric path timed by a piecewise-constant path acceleration (toppra's output).

    Attributes:
        path: The geometric path q(s) with derivatives up to order 3.
        grid: Path parameters of the grid points, shape (N + 1,).
        sd: Path velocity ṡ at each grid point, shape (N + 1,).
        times: Time at each grid point in [s], shape (N + 1,), from 0.
        sdd: Constant path acceleration on each interval, shape (N,).
    """

    path: GeometricPath = field(compare=False)
    grid: np.ndarray
    sd: np.ndarray
    times: np.ndarray
    sdd: np.ndarray

    def __post_init__(self) -> None:
        for name in ("grid", "sd", "times", "sdd"):
            object.__setattr__(self, name, readonly_array(getattr(self, name)))

    @staticmethod
    def from_velocities(path: GeometricPath, grid: np.ndarray, sd: np.ndarray) -> PathSegment:
        """Time a path from ṡ at its grid points (constant s̈ on each interval)."""
        grid = np.asarray(grid, dtype=float)
        sd = np.maximum(np.asarray(sd, dtype=float), 0.0)
        ds = np.diff(grid)
        dt = 2.0 * ds / np.maximum(sd[:-1] + sd[1:], 1e-300)
        sdd = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * ds)
        return PathSegment(path, grid, sd, np.concatenate([[0.0], np.cumsum(dt)]), sdd)

    @property
    def duration_s(self) -> float:
        return float(self.times[-1])

    def knot_times(self) -> np.ndarray:
        """Interior grid-point times in [s] (where the path acceleration may jump)."""
        return self.times[1:-1]

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration_s)
        k = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        tau = t - self.times[k]
        u = self.sdd[k]
        sd = self.sd[k] + u * tau
        s = np.minimum(self.grid[k] + self.sd[k] * tau + 0.5 * u * tau * tau, self.grid[k + 1])
        derivatives = getattr(self.path, "derivatives", None)
        if derivatives is not None:  # one pass over the path's pieces for all four
            q, p1, p2, p3 = derivatives(s)
        else:
            p1, p2, p3 = (self.path(s, order) for order in (1, 2, 3))
            q = self.path(s, 0)
        qd = p1 * sd[:, None]
        qdd = p2 * (sd * sd)[:, None] + p1 * u[:, None]
        qddd = p3 * (sd**3)[:, None] + 3.0 * p2 * (sd * u)[:, None]
        return q, qd, qdd, qddd

    def time_scaled(self, factor: float) -> PathSegment:
        if not 0 < factor <= 1:
            raise ValueError(f"time-scaling factor must be in (0, 1] (got {factor})")
        return PathSegment(
            self.path, self.grid, self.sd * factor, self.times / factor, self.sdd * factor**2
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
        state = np.zeros(t.shape, dtype=bool)
        for ev in self.events:
            state = np.where(t >= ev.time_s, ev.kind in MAGNET_ON_KINDS, state)
        return state

    def sample(self, t: Sequence[float] | np.ndarray) -> Samples:
        """Joint states at times ``t`` in [s] (clipped to [0, duration])."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration_s)
        n = len(t)
        out = [np.zeros((n, DOF)) for _ in range(4)]
        k = np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, len(self.segments) - 1)
        for i in np.unique(k):
            mask = k == i
            vals = self.segments[i].sample(t[mask] - self.starts[i])
            for arr, val in zip(out, vals, strict=True):
                arr[mask] = val
        return Samples(t, out[0], out[1], out[2], out[3], self.magnet_on(t))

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
        parts: list[Samples] = []
        for i, seg in enumerate(self.segments):
            d = seg.duration_s
            local = local_sample_times(seg, rate_hz)
            q, qd, qdd, qddd = seg.sample(local)
            t = local + self.starts[i]
            # Events fall on segment boundaries: a segment's magnet state is that of its
            # inside, also at its end sample (a descent ends as the magnet switches on).
            on = bool(self.magnet_on(np.array(self.starts[i] + 0.5 * d)))
            parts.append(Samples(t, q, qd, qdd, qddd, np.full(len(t), on)))
        return Samples(
            *(np.concatenate([getattr(p, f) for p in parts]) for f in Samples.__dataclass_fields__)
        )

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


def local_sample_times(seg: Segment, rate_hz: float) -> np.ndarray:
    """Sample times of one segment: uniform at ``rate_hz`` or finer, both ends, and both
    sides of every interior knot (a peak at an acceleration jump is not missed)."""
    d = seg.duration_s
    knots = seg.knot_times()
    n = sample_count(d, rate_hz, 2 * len(knots))  # BudgetError before allocating
    left = np.clip(knots - 1e-12, 0.0, d)
    return np.unique(np.concatenate([np.linspace(0.0, d, n), knots, left]))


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
