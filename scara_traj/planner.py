"""Via-points of every move (docs/models.md, the jobs) and the joint-space legs between rests.

A job ``pick → place`` becomes: from the current pose to above the pick place at clearance
height, vertical descent, magnet on with its dwell, vertical rise, transit, vertical descent,
magnet off with its dwell; the cycle ends with a vertical rise (the final depart). The tool is
at rest at every magnet switch, so a cycle is a sequence of rest-to-rest :class:`Leg` s and
:class:`Dwell` s. A leg's via-points are the rest poses and the poses at clearance height
above them; how a leg is shaped between them (stops, blends, lifts) is the timing method's.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from scara_traj.cell import TOOL_J4_RAD, Workcell
from scara_traj.config import readonly_array
from scara_traj.errors import InvalidMoveError, UnreachableError
from scara_traj.kinematics import inverse, require_joint_ranges


@dataclass(frozen=True)
class Station:
    """A point the tool goes down to (slot, circle, or any reachable point).

    Attributes:
        name: ``c5``, ``s1,3`` or a free name for an arbitrary point.
        x_m: Robot-frame x of the tool tip [m].
        y_m: Robot-frame y of the tool tip [m].
        q_pick: Joint values at the pick height.
        q_clear: Joint values at the clearance height above.
    """

    name: str
    x_m: float
    y_m: float
    q_pick: np.ndarray
    q_clear: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "q_pick", readonly_array(self.q_pick))
        object.__setattr__(self, "q_clear", readonly_array(self.q_clear))


def station_of(work: Workcell, name: str) -> Station:
    """The :class:`Station` of a slot or circle of the cell."""
    work.location(name)
    x, y = work.robot_xy(name)
    return Station(name, x, y, work.q_pick[name], work.q_clear[name])


def free_station(
    work: Workcell, x_m: float, y_m: float, name: str, arm: str | None = None
) -> Station:
    """A :class:`Station` at robot-frame (x, y), e.g. for random workspace moves.

    Raises:
        UnreachableError: naming ``name`` when out of reach or out of a joint range.
    """
    arm = arm or work.cell.arm
    qs = []
    for z in (work.cell.pick_z_m, work.cell.clear_z_m):
        try:
            q = inverse(work.robot.geometry, np.array([x_m, y_m, z, 0.0]), arm)
        except UnreachableError as err:
            raise UnreachableError(name, err.detail) from None
        q = np.array(q)
        q[3] = TOOL_J4_RAD
        require_joint_ranges(work.robot.limits, q, name)
        qs.append(q)
    return Station(name, x_m, y_m, qs[0], qs[1])


@dataclass(frozen=True)
class Leg:
    """A rest-to-rest motion through clearance height.

    Attributes:
        src: Where it starts.
        dst: Where it ends.
        src_down: Starts at the pick height (else at clearance height above ``src``).
        dst_down: Ends at the pick height (else at clearance height above ``dst``).
        carrying: A pawn is held (magnet on) throughout.
        waypoints: Joint via-points, shape (k, 4): the rest poses and the clearance poses.
        kinds: Kind of each of the k − 1 pieces: ``rise``, ``transit`` or ``descend``.
    """

    src: Station
    dst: Station
    src_down: bool
    dst_down: bool
    carrying: bool
    waypoints: np.ndarray
    kinds: tuple[str, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "waypoints", readonly_array(self.waypoints))
        if len(self.kinds) != len(self.waypoints) - 1:
            raise ValueError("Leg: one kind per piece between waypoints")

    @property
    def label(self) -> str:
        what = "carry" if self.carrying else "move"
        return f"{what} {self.src.name}→{self.dst.name}"


def make_leg(src: Station, dst: Station, *, src_down: bool, dst_down: bool, carrying: bool) -> Leg:
    """The leg from ``src`` to ``dst``: rise, transit and descent as needed.

    Raises:
        InvalidMoveError: for a leg that does not move at all.
    """
    points = [src.q_pick if src_down else src.q_clear]
    kinds: list[str] = []
    if src_down:
        points.append(src.q_clear)
        kinds.append("rise")
    if np.max(np.abs(dst.q_clear - points[-1])) > 1e-12:
        points.append(dst.q_clear)
        kinds.append("transit")
    if dst_down:
        points.append(dst.q_pick)
        kinds.append("descend")
    if not kinds:
        raise InvalidMoveError(f"the move {src.name}→{dst.name} does not move")
    return Leg(src, dst, src_down, dst_down, carrying, np.array(points), tuple(kinds))


@dataclass(frozen=True)
class Dwell:
    """The magnet switching with the tool at rest on a place.

    Attributes:
        kind: ``magnet_on`` or ``magnet_off``.
        place: Where the tool rests.
        duration_s: Dwell time [s].
    """

    kind: str
    place: Station
    duration_s: float


Step = Leg | Dwell


class JobLike(Protocol):
    """What the planner needs of a job: where to pick and where to place."""

    @property
    def pick(self) -> str: ...

    @property
    def place(self) -> str: ...


@dataclass(frozen=True)
class Plan:
    """A cycle: legs and dwells in order, from a rest pose at clearance height.

    Attributes:
        steps: The legs and dwells.
        start: Station above which (at clearance height) the cycle starts.
        end: Station above which (at clearance height) it ends, after the final depart.
    """

    steps: tuple[Step, ...]
    start: Station
    end: Station

    @property
    def legs(self) -> tuple[Leg, ...]:
        return tuple(s for s in self.steps if isinstance(s, Leg))


def plan_pairs(places: Sequence[tuple[Station, Station]], start: Station, dwell_s: float) -> Plan:
    """Plan pick-and-place moves between places, from above ``start`` at clearance.

    Args:
        places: (pick, place) pairs in order.
        start: The cycle starts at rest at clearance height above it.
        dwell_s: Magnet dwell [s].
    """
    steps: list[Step] = []
    cur, down = start, False
    for pick, put in places:
        if pick.name == put.name:
            raise InvalidMoveError(f"a job picks and places at the same location {pick.name}")
        steps.append(make_leg(cur, pick, src_down=down, dst_down=True, carrying=False))
        steps.append(Dwell("magnet_on", pick, dwell_s))
        steps.append(make_leg(pick, put, src_down=True, dst_down=True, carrying=True))
        steps.append(Dwell("magnet_off", put, dwell_s))
        cur, down = put, True
    if down:
        steps.append(make_leg(cur, cur, src_down=True, dst_down=False, carrying=False))
    return Plan(tuple(steps), start, cur)


def plan_jobs(work: Workcell, jobs: Iterable[JobLike], start: str | None = None) -> Plan:
    """Plan a cycle of jobs in the cell, from above ``start`` (default: the cell's start).

    Raises:
        InvalidMoveError: for an unknown location.
    """
    start_place = station_of(work, start or work.cell.start)
    pairs = [(station_of(work, j.pick), station_of(work, j.place)) for j in jobs]
    return plan_pairs(pairs, start_place, work.cell.dwell_s)
