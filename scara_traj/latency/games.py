"""Latency distribution over all 255,168 games of the 3×3 grid (``bench --latency --all-games``).

A move's latency depends only on what the robot knows and does: reactive, on the previous
circle (or the start pose), the slot and the circle; pre-positioned with ample think time,
on the free circles (their waiting point) and the circle. With the ``seed`` slot policy the
slot follows from the move number, so every latency is looked up in tables built once — one
waiting-point search per set of free circles (511 sets) — and aggregated with numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scara_traj.cell import Workcell
from scara_traj.config.cell import circle_name, slot_name
from scara_traj.game_search import all_games
from scara_traj.latency.moves import leg_s
from scara_traj.latency.waiting import WaitingPointSearch
from scara_traj.planner import station_of
from scara_traj.timing import LegCache


@dataclass(frozen=True)
class LatencyStats:
    """Latency over many games [s].

    Attributes:
        games: How many games.
        moves: How many moves in all.
        mean_s: Mean over the games of each game's mean latency per move.
        worst_s: Longest latency of any move of any game.
        game_min_s: Smallest per-game mean.
        game_max_s: Largest per-game mean.
        move_mean_s: Mean over all moves of all games.
        move_p95_s: 95th percentile over all moves.
    """

    games: int
    moves: int
    mean_s: float
    worst_s: float
    game_min_s: float
    game_max_s: float
    move_mean_s: float
    move_p95_s: float

    @staticmethod
    def of(lat: np.ndarray, played: np.ndarray) -> LatencyStats:
        """Statistics of ``lat`` (games × moves) where ``played`` is True."""
        counts = played.sum(axis=1)
        per_game = np.where(played, lat, 0.0).sum(axis=1) / counts
        moves = lat[played]
        return LatencyStats(
            int(len(per_game)),
            int(moves.size),
            float(per_game.mean()),
            float(moves.max()),
            float(per_game.min()),
            float(per_game.max()),
            float(moves.mean()),
            float(np.percentile(moves, 95)),
        )

    def as_dict(self) -> dict[str, float | int]:
        """The fields by name (for JSON)."""
        return dict(self.__dict__)


@dataclass(frozen=True)
class AllGamesLatency:
    """Reactive and pre-positioned (ample think time) latency over all games.

    At zero think time the pre-positioned robot goes straight from the slot, so its latency
    equals the reactive one (docs/latency.md).

    Attributes:
        reactive: Fetching after the input.
        prepositioned: Holding the pawn at the waiting point, ample think time.
        wait_sets: How many sets of free circles got a waiting point.
    """

    reactive: LatencyStats
    prepositioned: LatencyStats
    wait_sets: int


@dataclass(frozen=True)
class LatencyTable:
    """Every move's latency in every game.

    Attributes:
        moves: Circle numbers, shape (games, 9), 0 after a game's last move.
        reactive_s: Reactive latency of each move [s] (0 where no move), same shape.
        prepositioned_s: Pre-positioned latency, ample think time [s], same shape.
        wait_sets: How many sets of free circles got a waiting point.
    """

    moves: np.ndarray
    reactive_s: np.ndarray
    prepositioned_s: np.ndarray
    wait_sets: int

    @property
    def played(self) -> np.ndarray:
        """Where a move was played, shape (games, 9)."""
        return self.moves > 0


def latency_table(
    work: Workcell, cache: LegCache, search: WaitingPointSearch | None = None
) -> LatencyTable:
    """Every move's latency in all 3×3 games, ``seed`` slot policy.

    Raises:
        ValueError: for a grid other than 3×3.
        InfeasibleError: when a leg has no valid timing.
    """
    if work.cell.grid_size != 3:
        raise ValueError("the all-games latency is for the 3x3 game")
    search = search or WaitingPointSearch(work, cache)
    dwell = work.cell.dwell_s
    games = list(all_games())
    moves = np.zeros((len(games), 9), dtype=np.int64)
    for g, m in enumerate(games):
        moves[g, : len(m)] = m
    played = moves > 0
    start = station_of(work, work.cell.start)
    circles = [station_of(work, circle_name(c)) for c in range(1, 10)]
    # reactive[j, prev, c]: move j (0-based) from above the start (prev 0) or down on circle
    # prev, through the seed policy's slot of move j, onto circle c.
    reactive = np.zeros((9, 10, 10))
    for j in range(9):
        slot = station_of(work, slot_name(1 + j % 2, j // 2 + 1))
        direct = np.array(
            [leg_s(cache, slot, circles[c - 1], True, True, True) for c in range(1, 10)]
        )
        for prev in [0] if j == 0 else range(1, 10):
            src, down = (start, False) if prev == 0 else (circles[prev - 1], True)
            leave = leg_s(cache, src, slot, down, True, False) + dwell
            reactive[j, prev, 1:] = leave + direct + dwell
    first = np.zeros((len(games), 1), dtype=np.int64)
    prev = np.concatenate([first, moves[:, :-1]], axis=1)
    j = np.broadcast_to(np.arange(9), moves.shape)
    react = np.where(played, reactive[j, prev, moves], 0.0)
    # Free-circle bit masks before each move; one waiting point per distinct mask.
    bits = np.where(played, 1 << np.maximum(moves - 1, 0), 0)
    before = 511 - np.concatenate([first, np.cumsum(bits, axis=1)[:, :-1]], axis=1)
    masks = np.unique(before[played])
    respond = np.zeros((512, 10))
    for mask in masks:
        wait = search.best(c for c in range(1, 10) if mask >> (c - 1) & 1)
        for c, t in zip(wait.circles, wait.legs_s, strict=True):
            respond[mask, c] = t + dwell
    pre = np.where(played, respond[before, moves], 0.0)
    return LatencyTable(moves, react, pre, int(len(masks)))


def all_games_latency(
    work: Workcell, cache: LegCache, search: WaitingPointSearch | None = None
) -> AllGamesLatency:
    """Latency statistics over all 3×3 games, ``seed`` slot policy (see :func:`latency_table`).

    Raises:
        ValueError: for a grid other than 3×3.
        InfeasibleError: when a leg has no valid timing.
    """
    table = latency_table(work, cache, search)
    return AllGamesLatency(
        LatencyStats.of(table.reactive_s, table.played),
        LatencyStats.of(table.prepositioned_s, table.played),
        table.wait_sets,
    )
