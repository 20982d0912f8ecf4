"""The move-time matrix of a sort: every candidate leg timed once (docs/sequencing.md).

The leg from slot A (down) to circle B depends on (A, B) only, so the cycle of any order of
the sort is a sum of entries of one :class:`MoveTimes`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

from scara_traj.config.cell import circle_name, parse_circle_name, parse_slot_name
from scara_traj.errors import InvalidMoveError, ParameterError
from scara_traj.planner import make_leg, station_of
from scara_traj.tasks import Job
from scara_traj.timing import LegCache

START = "start"
"""How the start pose is written in :meth:`MoveTimes.moves`."""


def _frozen(d: Mapping) -> Mapping:
    return MappingProxyType(dict(d))


@dataclass(frozen=True)
class MoveTimes:
    """Durations of every candidate move of a sort, from one timing method, in [s].

    Attributes:
        start: Location above which (at clearance height) the robot starts.
        start_to_circle: Circle number → empty leg from above ``start`` down to the circle.
        slot_to_circle: Slot name → circle number → empty leg from the slot (down) to the
            circle (down).
        circle_to_slot: Circle number → slot name → carrying leg from the circle (down) to the
            slot (down); only the slots a pawn of that circle may go to when owners were given.
        depart: Slot name → final depart (vertical rise to clearance height) at that slot.
        dwell_s: Magnet dwell at every pick and every place [s].
        method: Timing method of the legs.
    """

    start: str
    start_to_circle: Mapping[int, float]
    slot_to_circle: Mapping[str, Mapping[int, float]]
    circle_to_slot: Mapping[int, Mapping[str, float]]
    depart: Mapping[str, float]
    dwell_s: float
    method: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_to_circle", _frozen(self.start_to_circle))
        object.__setattr__(
            self, "slot_to_circle", _frozen({s: _frozen(r) for s, r in self.slot_to_circle.items()})
        )
        object.__setattr__(
            self, "circle_to_slot", _frozen({c: _frozen(r) for c, r in self.circle_to_slot.items()})
        )
        object.__setattr__(self, "depart", _frozen(self.depart))

    @property
    def circles(self) -> tuple[int, ...]:
        """Circle numbers covered, ascending."""
        return tuple(sorted(self.start_to_circle))

    @property
    def slots(self) -> tuple[str, ...]:
        """Slot names covered (player, then slot order)."""
        return tuple(sorted(self.depart, key=parse_slot_name))

    def carry(self, circle: int, slot: str) -> float:
        """Carrying leg circle → slot [s].

        Raises:
            InvalidMoveError: when that move was not tabulated.
        """
        try:
            return self.circle_to_slot[circle][slot]
        except KeyError:
            raise InvalidMoveError(f"no carrying move c{circle}→{slot} in the matrix") from None

    def empty(self, src: str | None, circle: int) -> float:
        """Empty leg to ``circle`` from slot ``src`` (down), or from the start when ``None`` [s].

        Raises:
            InvalidMoveError: when that move was not tabulated.
        """
        try:
            if src is None:
                return self.start_to_circle[circle]
            return self.slot_to_circle[src][circle]
        except KeyError:
            where = self.start if src is None else src
            raise InvalidMoveError(f"no empty move {where}→c{circle} in the matrix") from None

    def cycle(self, jobs: Sequence[Job]) -> float:
        """Sort cycle of ``jobs`` (circle → slot, in order) from the matrix [s].

        Raises:
            InvalidMoveError: for a job that is not circle → slot or a move not tabulated.
        """
        total, prev = 0.0, None
        for job in jobs:
            c = circle_of(job.pick)
            if not job.place.startswith("s"):
                raise InvalidMoveError(f"a sort job ends on a slot, not {job.place}")
            total += self.empty(prev, c) + self.carry(c, job.place) + 2.0 * self.dwell_s
            prev = job.place
        if prev is not None:
            try:
                total += self.depart[prev]
            except KeyError:
                raise InvalidMoveError(f"no depart at {prev} in the matrix") from None
        return total

    def moves(self) -> list[dict]:
        """Every candidate move as ``{"from", "to", "carrying", "kind", "time_s"}``.

        Locations are written ``c5``, ``s2,1`` or ``start``; ``kind`` is ``approach`` (from
        the start), ``empty`` (slot → circle), ``carry`` (circle → slot) or ``depart``.
        """
        out: list[dict] = []
        for c in self.circles:
            out.append(_move(START, circle_name(c), False, "approach", self.start_to_circle[c]))
        for s in self.slots:
            for c, t in sorted(self.slot_to_circle.get(s, {}).items()):
                out.append(_move(s, circle_name(c), False, "empty", t))
        for c in self.circles:
            row = self.circle_to_slot.get(c, {})
            for s in self.slots:
                if s in row:
                    out.append(_move(circle_name(c), s, True, "carry", row[s]))
        for s in self.slots:
            out.append(_move(s, s, False, "depart", self.depart[s]))
        return out

    def to_dict(self) -> dict:
        """The matrix as plain dicts of floats (picklable; the inverse of :meth:`from_dict`).

        Keys keep their types (circle numbers are ints); written as JSON they become
        strings, which :meth:`from_dict` reads back too.
        """
        return {
            "start": self.start,
            "start_to_circle": dict(self.start_to_circle),
            "slot_to_circle": {s: dict(row) for s, row in self.slot_to_circle.items()},
            "circle_to_slot": {c: dict(row) for c, row in self.circle_to_slot.items()},
            "depart": dict(self.depart),
            "dwell_s": self.dwell_s,
            "method": self.method,
        }

    @classmethod
    def from_dict(cls, data: Mapping) -> MoveTimes:
        """The matrix written by :meth:`to_dict` (or by JSON of it: circle keys as strings).

        Raises:
            InvalidMoveError: naming a missing key, or for an entry that is not a number.
        """
        try:
            return cls(
                str(data["start"]),
                {int(c): float(t) for c, t in data["start_to_circle"].items()},
                {
                    str(s): {int(c): float(t) for c, t in row.items()}
                    for s, row in data["slot_to_circle"].items()
                },
                {
                    int(c): {str(s): float(t) for s, t in row.items()}
                    for c, row in data["circle_to_slot"].items()
                },
                {str(s): float(t) for s, t in data["depart"].items()},
                float(data["dwell_s"]),
                str(data.get("method", "")),
            )
        except KeyError as err:
            raise ParameterError(
                "move times", data, problem=f"the move times have no {err.args[0]!r} entry"
            ) from None
        except (AttributeError, TypeError, ValueError) as err:
            raise ParameterError(
                "move times", data, problem=f"the move times are not a matrix of numbers: {err}"
            ) from None


def _move(src: str, dst: str, carrying: bool, kind: str, t: float) -> dict:
    return {"from": src, "to": dst, "carrying": carrying, "kind": kind, "time_s": float(t)}


def circle_of(name: str) -> int:
    """Circle number of the pick of a sort job (``c5`` → 5).

    Raises:
        InvalidMoveError: when ``name`` is not a circle name.
    """
    number = parse_circle_name(name)
    if not number:
        raise InvalidMoveError(f"a sort job starts on a circle, not {name}")
    return number


def move_times(
    cache: LegCache,
    start: str,
    circles: Iterable[int],
    slots: Iterable[str],
    owners: Mapping[int, int] | None = None,
) -> MoveTimes:
    """Time every candidate move of a sort once, through ``cache``.

    Args:
        cache: Leg timings of one (workcell, method, limits).
        start: Location above which (at clearance height) the robot starts.
        circles: Circle numbers that may hold a pawn.
        slots: Slot names that may receive one.
        owners: Circle number → owner (1 or 2); when given, only the carrying legs to the
            owner's slots are timed (else every circle × slot).

    Raises:
        InvalidMoveError: for an unknown location.
        InfeasibleError: when a leg has no valid timing.
    """
    work = cache.work
    circles = tuple(dict.fromkeys(int(c) for c in circles))
    slots = tuple(dict.fromkeys(slots))
    for s in slots:
        if work.location(s).kind != "slot":
            raise InvalidMoveError(f"{s} is not a storage slot")
    start_place = station_of(work, start)
    cp = {c: station_of(work, circle_name(c)) for c in circles}
    sp = {s: station_of(work, s) for s in slots}

    def dur(a, b, src_down, dst_down, carrying) -> float:
        return cache.leg_duration(
            make_leg(a, b, src_down=src_down, dst_down=dst_down, carrying=carrying)
        )

    start_to = {c: dur(start_place, cp[c], False, True, False) for c in circles}
    slot_to = {s: {c: dur(sp[s], cp[c], True, True, False) for c in circles} for s in slots}
    carry = {}
    for c in circles:
        ok = slots if owners is None else [s for s in slots if parse_slot_name(s)[0] == owners[c]]
        carry[c] = {s: dur(cp[c], sp[s], True, True, True) for s in ok}
    depart = {s: dur(sp[s], sp[s], True, False, False) for s in slots}
    return MoveTimes(start, start_to, slot_to, carry, depart, work.cell.dwell_s, cache.method)
