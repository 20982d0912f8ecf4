"""The game's pawn choice: which full slot every placed pawn is taken from, exactly.

The circles of a game are the players' choice; the slots are the robot's. With every empty
leg starting at the previous move's circle, each player's choice is an assignment of distinct
slots to that player's moves (docs/sequencing.md).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from types import MappingProxyType

from scara_traj.cell import Workcell
from scara_traj.config.cell import circle_name, slot_name
from scara_traj.errors import InvalidMoveError
from scara_traj.game import PLAYER_1, PLAYER_2, replay
from scara_traj.planner import Dwell, make_leg, plan_jobs, station_of
from scara_traj.tasks import Job
from scara_traj.timing import LegCache


@dataclass(frozen=True)
class GameSlots:
    """Slots of a game's placements and the game cycle.

    Attributes:
        moves: Circle numbers in play order.
        slots: Slot each placed pawn is taken from (one per move).
        cycle_s: Game cycle from the start pose to the final depart [s].
        seed_slots: The seed policy's slots (s·,1 … s·,5 in order).
        seed_cycle_s: Game cycle with the seed slots [s].
        start: Location above which the game starts.
    """

    moves: tuple[int, ...]
    slots: tuple[str, ...]
    cycle_s: float
    seed_slots: tuple[str, ...]
    seed_cycle_s: float
    start: str

    @property
    def jobs(self) -> tuple[Job, ...]:
        """The placements as jobs (slot → circle)."""
        return game_slot_jobs(self.moves, self.slots)

    def policy(self) -> PlannedSlots:
        """These slots as a slot policy (``name``, ``choose``) for :mod:`scara_traj.tasks`."""
        return PlannedSlots(
            MappingProxyType(
                {circle_name(c): s for c, s in zip(self.moves, self.slots, strict=True)}
            )
        )


@dataclass(frozen=True)
class PlannedSlots:
    """A slot policy replaying slots chosen in advance for a transcript (``optimal``).

    Attributes:
        by_circle: Circle name → slot its pawn is taken from.
        name: ``optimal``.
    """

    by_circle: Mapping[str, str]
    name: str = "optimal"

    def choose(self, full_slots: tuple[str, ...], circle: str, player: int, state: object) -> str:
        """The planned slot of the pawn going to ``circle``.

        Raises:
            InvalidMoveError: for a circle not in the plan, or a planned slot already emptied.
        """
        try:
            slot = self.by_circle[circle]
        except KeyError:
            raise InvalidMoveError(f"no slot was planned for a pawn on {circle}") from None
        if slot not in full_slots:
            raise InvalidMoveError(f"the planned slot {slot} for {circle} is not full")
        return slot


def game_slot_jobs(moves: Sequence[int], slots: Sequence[str]) -> tuple[Job, ...]:
    """Jobs slot → circle of a game, player 1 first, alternating."""
    if len(moves) != len(slots):
        raise InvalidMoveError(f"{len(moves)} moves but {len(slots)} slots")
    return tuple(
        Job(s, circle_name(c), PLAYER_1 if k % 2 == 0 else PLAYER_2)
        for k, (c, s) in enumerate(zip(moves, slots, strict=True))
    )


def optimise_game_slots(
    work: Workcell, moves: Iterable[int], cache: LegCache, start: str | None = None
) -> GameSlots:
    """The slots that make a game's placements fastest, exactly.

    The cycle is: from clearance height above ``start``, for each move an empty leg to the
    chosen slot (down), dwell, a carrying leg to the move's circle, dwell; the final depart at
    the last circle. Every empty leg starts at the previous move's circle (fixed by the
    transcript), so the cost of taking slot s at move k depends on (k, s) only and each
    player's choice is an assignment of distinct slots to that player's moves, solved exactly
    by a DP over (move, set of used slots).

    Raises:
        InvalidMoveError: for an illegal transcript or more placements than slots.
        InfeasibleError: when a leg cannot be timed.
    """
    moves = tuple(int(m) for m in moves)
    replay(moves, work.cell.grid_size)
    start = start or work.cell.start
    start_place = station_of(work, start)
    n_slots = work.cell.slots_per_player
    players = [PLAYER_1 if k % 2 == 0 else PLAYER_2 for k in range(len(moves))]
    for p in (PLAYER_1, PLAYER_2):
        if players.count(p) > n_slots:
            raise InvalidMoveError(
                f"player {p} places {players.count(p)} pawns but has {n_slots} slots"
            )
    if not moves:
        return GameSlots((), (), 0.0, (), 0.0, start)

    def dur(a, b, src_down, dst_down, carrying) -> float:
        return cache.leg_duration(
            make_leg(a, b, src_down=src_down, dst_down=dst_down, carrying=carrying)
        )

    circ = [station_of(work, circle_name(c)) for c in moves]
    two_dwell = 2.0 * work.cell.dwell_s
    # cost[k][slot index 1..n] of move k from its slot
    cost: list[dict[int, float]] = []
    for k, p in enumerate(players):
        src, down = (start_place, False) if k == 0 else (circ[k - 1], True)
        row = {}
        for si in range(1, n_slots + 1):
            sp = station_of(work, slot_name(p, si))
            row[si] = (
                dur(src, sp, down, True, False) + dur(sp, circ[k], True, True, True) + two_dwell
            )
        cost.append(row)
    depart = dur(circ[-1], circ[-1], True, False, False)
    chosen: dict[int, int] = {}
    for p in (PLAYER_1, PLAYER_2):
        ks = [k for k in range(len(moves)) if players[k] == p]
        chosen.update(_assign(ks, cost, n_slots))
    slots = tuple(slot_name(players[k], chosen[k]) for k in range(len(moves)))
    cycle = sum(cost[k][chosen[k]] for k in range(len(moves))) + depart
    seed_idx = {k: players[:k].count(players[k]) + 1 for k in range(len(moves))}
    seed_slots = tuple(slot_name(players[k], seed_idx[k]) for k in range(len(moves)))
    seed_cycle = sum(cost[k][seed_idx[k]] for k in range(len(moves))) + depart
    return GameSlots(moves, slots, cycle, seed_slots, seed_cycle, start)


def _assign(ks: Sequence[int], cost: Sequence[Mapping[int, float]], n: int) -> dict[int, int]:
    """Distinct slots 1..n for the moves ``ks`` minimising Σ cost[k][slot] (bit-mask DP)."""

    @cache
    def best(idx: int, used: int) -> tuple[float, int]:
        if idx == len(ks):
            return 0.0, -1
        top = (float("inf"), -1)
        for s in range(1, n + 1):
            if used >> s & 1:
                continue
            t = cost[ks[idx]][s] + best(idx + 1, used | 1 << s)[0]
            if t < top[0]:
                top = (t, s)
        return top

    out, used = {}, 0
    for idx, k in enumerate(ks):
        s = best(idx, used)[1]
        out[k] = s
        used |= 1 << s
    return out


def game_cycle_time(
    work: Workcell,
    moves: Sequence[int],
    slots: Sequence[str],
    cache: LegCache,
    start: str | None = None,
) -> float:
    """Game cycle of ``moves`` with pawns taken from ``slots``, from the leg timings [s]."""
    plan = plan_jobs(work, game_slot_jobs(moves, slots), start)
    dwell = sum(s.duration_s for s in plan.steps if isinstance(s, Dwell))
    return sum(cache.leg_duration(leg) for leg in plan.legs) + dwell
