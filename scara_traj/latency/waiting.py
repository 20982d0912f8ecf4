"""The waiting point: where the robot holds the next pawn while the player thinks.

A waiting point W is a pose at clearance height that the arm can hold (inverse kinematics in
the cell's arm configuration, every joint in its range). Once the player answers with circle
c, the robot carries the pawn from W to c and releases it; the waiting point of a set of free
circles minimises the mean over them of that leg's time, timed by the chosen method
(docs/latency.md). The search runs on a lattice of the cell frame aligned with the circles,
of spacing :data:`LATTICE` × the grid pitch: candidates above every free circle and at the
lattice point nearest their centroid, then a compass search from the best one (steps of 4,
2 and 1 lattice spacings). Every leg is timed once per (point, circle) through a
:class:`~scara_traj.timing.LegCache`, so searches for different sets of free circles share
their timings.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

from scara_traj.cell import Workcell, cell_to_robot
from scara_traj.config.cell import circle_name
from scara_traj.errors import InfeasibleError, InvalidMoveError, UnreachableError
from scara_traj.game import circle_position
from scara_traj.planner import Station, free_station, make_leg, station_of
from scara_traj.timing import LegCache

WAIT_PLACE = "wait"
"""Name of the waiting point in plans and segment infos."""
LATTICE = 1 / 8
"""Lattice spacing of the search as a fraction of the grid pitch (6.25 mm on the tic-tac-toe
cell)."""
REFINE_LEVELS = 3
"""Step sizes of the compass search: 4, 2, 1 lattice spacings (25, 12.5, 6.25 mm on the
tic-tac-toe cell)."""

Node = tuple[int, int]
"""A lattice point: (i, j) spacings along the cell's x and y from circle c1."""


@dataclass(frozen=True)
class WaitingPoint:
    """A waiting point and the time of its leg to each free circle.

    Attributes:
        place: The point (robot-frame x/y, joints at clearance height), named ``wait``.
        circles: The free circles it serves, in number order.
        legs_s: Timed leg from the point (at rest, clearance height, carrying) down onto each
            circle, same order [s].
    """

    place: Station
    circles: tuple[int, ...]
    legs_s: tuple[float, ...]

    def __post_init__(self) -> None:
        if not self.circles or len(self.circles) != len(self.legs_s):
            raise ValueError("WaitingPoint: one leg time per free circle, at least one circle")
        if not all(math.isfinite(t) and t > 0 for t in self.legs_s):
            raise ValueError(f"WaitingPoint: leg times must be finite and > 0: {self.legs_s}")

    @property
    def mean_leg_s(self) -> float:
        """Mean leg time over the free circles [s] (each circle equally likely)."""
        return sum(self.legs_s) / len(self.legs_s)

    @property
    def worst_leg_s(self) -> float:
        """Longest leg time over the free circles [s]."""
        return max(self.legs_s)

    def leg_s(self, circle: int) -> float:
        """The leg time to ``circle`` [s].

        Raises:
            InvalidMoveError: for a circle the point does not serve (not free).
        """
        try:
            return self.legs_s[self.circles.index(circle)]
        except ValueError:
            raise InvalidMoveError(f"circle {circle} is not free for this waiting point") from None


@dataclass
class WaitingPointSearch:
    """Waiting points of one (workcell, method, limits), with every leg time cached.

    Attributes:
        work: Robot and cell.
        cache: Leg timings of the method and limits (shared with the rest of the game).
        levels: Step sizes of the compass search (2^(levels−1) … 1 lattice spacings);
            0 keeps the best candidate.
    """

    work: Workcell
    cache: LegCache
    levels: int = REFINE_LEVELS
    _places: dict[Node, Station | None] = field(default_factory=dict, repr=False)
    _legs: dict[tuple[Node, int], float] = field(default_factory=dict, repr=False)
    _best: dict[frozenset[int], WaitingPoint] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if self.cache.work is not self.work:
            raise ValueError("WaitingPointSearch: the cache belongs to another workcell")
        if self.levels < 0:
            raise ValueError(f"WaitingPointSearch: levels must be >= 0 (got {self.levels})")

    @property
    def timed_points(self) -> int:
        """How many distinct lattice points have been tried."""
        return len(self._places)

    @property
    def spacing_m(self) -> float:
        """Lattice spacing [m]."""
        return self.work.cell.grid_pitch_m * LATTICE

    def xy(self, node: Node) -> tuple[float, float]:
        """Robot-frame (x, y) of a lattice point [m]."""
        cell = self.work.cell
        h = self.spacing_m
        return cell_to_robot(cell, cell.grid_x0_m + node[0] * h, cell.grid_y0_m + node[1] * h)

    def node_of(self, circle: int) -> Node:
        """The lattice point above ``circle``."""
        row, col = circle_position(circle, self.work.cell.grid_size)
        k = round(1 / LATTICE)
        return ((row - 1) * k, (col - 1) * k)

    def place(self, node: Node) -> Station | None:
        """The waiting place at a lattice point, or None when the arm cannot hold it."""
        if node not in self._places:
            x, y = self.xy(node)
            try:
                self._places[node] = free_station(self.work, x, y, WAIT_PLACE)
            except UnreachableError:
                self._places[node] = None
        return self._places[node]

    def leg_s(self, node: Node, circle: int) -> float:
        """Timed leg from a lattice point at clearance height down onto ``circle``, carrying
        [s]; infinite when the point cannot be held or the leg has no valid timing."""
        key = (node, circle)
        t = self._legs.get(key)
        if t is None:
            src = self.place(node)
            t = math.inf
            if src is not None:
                dst = station_of(self.work, circle_name(circle))
                leg = make_leg(src, dst, src_down=False, dst_down=True, carrying=True)
                try:
                    t = self.cache.leg_duration(leg)
                except InfeasibleError:
                    t = math.inf
            self._legs[key] = t
        return t

    def mean_leg_s(self, node: Node, circles: Iterable[int]) -> float:
        """Mean of :meth:`leg_s` over ``circles`` [s]."""
        times = [self.leg_s(node, c) for c in circles]
        return sum(times) / len(times)

    def best(self, free: Iterable[int]) -> WaitingPoint:
        """The waiting point for the free circles ``free`` (computed once per set).

        Raises:
            InvalidMoveError: for an empty set or a circle not on the grid.
            InfeasibleError: when no candidate point serves every free circle.
        """
        circles = tuple(sorted(set(free)))
        n = self.work.cell.grid_size**2
        if not circles or not all(1 <= c <= n for c in circles):
            raise InvalidMoveError(f"free circles must be a non-empty subset of 1..{n}: {circles}")
        key = frozenset(circles)
        if key not in self._best:
            self._best[key] = self._search(circles)
        return self._best[key]

    def _search(self, circles: tuple[int, ...]) -> WaitingPoint:
        nodes = [self.node_of(c) for c in circles]
        centroid = (
            round(sum(n[0] for n in nodes) / len(nodes)),
            round(sum(n[1] for n in nodes) / len(nodes)),
        )
        candidates = list(dict.fromkeys([*nodes, centroid]))
        value, point = min((self.mean_leg_s(n, circles), n) for n in candidates)
        if not math.isfinite(value):
            raise InfeasibleError(f"no waiting point serves circles {circles}")
        for level in reversed(range(self.levels)):
            step = 2**level
            moved = True
            while moved:
                moved = False
                around = [
                    (point[0] + di * step, point[1] + dj * step)
                    for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
                ]
                v, n = min((self.mean_leg_s(q, circles), q) for q in around)
                if v < value - 1e-9:
                    value, point, moved = v, n, True
        place = self.place(point)
        if place is None:  # cannot happen: a finite mean needs a point the arm holds
            raise InfeasibleError(f"no waiting point serves circles {circles}")
        return WaitingPoint(place, circles, tuple(self.leg_s(point, c) for c in circles))
