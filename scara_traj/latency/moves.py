"""Response latency of every move of a game, reactive and pre-positioned (docs/latency.md).

The latency of a move is the time from the player's input to the end of the magnet-off dwell
on the circle. After each placement the robot rests on the circle at pick height (where the
planner leaves it, :mod:`scara_traj.planner`); the first move starts from the cell's start
pose. The next pawn is known before the input: the player to move alternates and the slot
policy names the slot (it must not depend on the circle, which is not known yet).

* **reactive** (the report's program): fetch after the input — empty leg to the slot,
  magnet-on dwell, carried leg to the circle, magnet-off dwell;
* **pre-positioned**: fetch at once, carry the pawn up to the waiting point of the free
  circles (:mod:`scara_traj.latency.waiting`) and hold it there. With a think time τ, the
  latency is ``leave − τ + direct`` when the input comes before the robot leaves the slot
  (it then goes straight to the circle, so never later than reactive), else
  ``max(0, prep − τ) + respond``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from scara_traj.cell import Workcell
from scara_traj.config.cell import circle_name
from scara_traj.errors import InvalidMoveError, LatencyError, ParameterError
from scara_traj.game import replay
from scara_traj.latency.waiting import WaitingPoint, WaitingPointSearch
from scara_traj.planner import Station, make_leg, station_of
from scara_traj.tasks import CellState, Job, SlotPolicy, resolve_policy
from scara_traj.timing import LegCache

AMPLE = math.inf
"""A think time long enough for the robot to be ready (hold at the waiting point) [s]."""


@dataclass(frozen=True)
class MoveLatency:
    """One move's latencies and the times they are made of.

    Attributes:
        move: Move number, from 1.
        circle: The circle played.
        slot: The slot the pawn comes from.
        player: The player moving (1 or 2).
        reactive_s: Input to release when fetching after the input [s].
        leave_s: From the end of the previous placement (or the game start) to leaving the
            slot with the pawn: empty leg plus magnet-on dwell [s].
        prep_s: From the same instant to holding the pawn at the waiting point [s].
        direct_s: Carried leg slot → circle plus magnet-off dwell [s].
        respond_s: Carried leg waiting point → circle plus magnet-off dwell [s].
        wait: The waiting point of the free circles before the move.
        dwell_s: The magnet dwell [s].
    """

    move: int
    circle: int
    slot: str
    player: int
    reactive_s: float
    leave_s: float
    prep_s: float
    direct_s: float
    respond_s: float
    wait: WaitingPoint
    dwell_s: float

    def prepositioned_s(self, think_s: float = AMPLE) -> float:
        """Latency with pre-positioning after ``think_s`` of thinking [s] (≥ 0, inf: ample).

        Raises:
            InvalidMoveError: for a negative or NaN think time.
        """
        if not think_s >= 0:
            raise ParameterError(
                "think_s", think_s, problem=f"think time must be >= 0 s (got {think_s!r})"
            )
        if think_s <= self.leave_s:
            return self.leave_s - think_s + self.direct_s
        return max(0.0, self.prep_s - think_s) + self.respond_s

    @property
    def expected_s(self) -> float:
        """Mean over the free circles of the ample-think latency [s]."""
        return self.wait.mean_leg_s + self.dwell_s

    @property
    def worst_case_s(self) -> float:
        """Worst over the free circles of the ample-think latency [s]."""
        return self.wait.worst_leg_s + self.dwell_s


@dataclass(frozen=True)
class GameLatency:
    """The latencies of a game's moves.

    Attributes:
        moves: One entry per move.
        method: The timing method.
    """

    moves: tuple[MoveLatency, ...]
    method: str

    def prepositioned(self, think_s: float = AMPLE) -> tuple[float, ...]:
        """Every move's pre-positioned latency at think time ``think_s`` [s]."""
        return tuple(m.prepositioned_s(think_s) for m in self.moves)

    @property
    def reactive(self) -> tuple[float, ...]:
        """Every move's reactive latency [s]."""
        return tuple(m.reactive_s for m in self.moves)


def next_slot(state: CellState, policy: SlotPolicy) -> str:
    """The slot the next pawn comes from, whatever circle the player chooses.

    Raises:
        LatencyError: when the policy's choice depends on the circle.
        InvalidMoveError: when the player to move has no pawn left in storage.
    """
    player = state.to_play
    full = state.full_slots(player)
    if not full:
        raise InvalidMoveError(f"player {player} has no pawn left in storage")
    free = [i for i, owner in enumerate(state.grid, 1) if owner == 0]
    chosen = {policy.choose(full, circle_name(c), player, state) for c in free}
    if len(chosen) != 1:
        raise LatencyError(
            f"slot policy {policy.name!r} chooses the slot from the circle "
            f"({', '.join(sorted(chosen))}): pre-positioning needs it before the input"
        )
    return chosen.pop()


def leg_s(
    cache: LegCache, src: Station, dst: Station, src_down: bool, dst_down: bool, carrying: bool
) -> float:
    """Duration of one timed leg [s]."""
    leg = make_leg(src, dst, src_down=src_down, dst_down=dst_down, carrying=carrying)
    return cache.leg_duration(leg)


def game_latency(
    work: Workcell,
    moves: Sequence[int],
    cache: LegCache,
    policy: str | SlotPolicy = "seed",
    search: WaitingPointSearch | None = None,
) -> GameLatency:
    """Latencies of every move of a transcript (docs/latency.md).

    Args:
        work: Robot and cell.
        moves: Circle numbers in play order.
        cache: Leg timings of the method and limits.
        policy: Slot policy, by name or as an object; its choice must not depend on the
            circle.
        search: Waiting-point search to reuse (default: a new one on ``cache``).

    Raises:
        InvalidMoveError: for an illegal transcript.
        LatencyError: for a slot policy that needs the circle.
        InfeasibleError: when a leg has no valid timing.
    """
    chooser = resolve_policy(policy)
    search = search or WaitingPointSearch(work, cache)
    game = replay(moves, work.cell.grid_size)
    dwell = work.cell.dwell_s
    state = CellState.start(work)
    cur, down = station_of(work, work.cell.start), False
    out: list[MoveLatency] = []
    for index, circle in enumerate(game.moves, 1):
        slot = next_slot(state, chooser)
        spot, target = station_of(work, slot), station_of(work, circle_name(circle))
        free = [i for i, owner in enumerate(state.grid, 1) if owner == 0]
        wait = search.best(free)
        leave = leg_s(cache, cur, spot, down, True, False) + dwell
        direct = leg_s(cache, spot, target, True, True, True) + dwell
        prep = leave + leg_s(cache, spot, wait.place, True, False, True)
        respond = wait.leg_s(circle) + dwell
        out.append(
            MoveLatency(
                index,
                circle,
                slot,
                state.to_play,
                leave + direct,
                leave,
                prep,
                direct,
                respond,
                wait,
                dwell,
            )
        )
        state = state.apply(Job(slot, target.name, state.to_play))
        cur, down = target, True
    return GameLatency(tuple(out), cache.method)
