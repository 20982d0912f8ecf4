"""The all-games cycle of a layout, from its move-time matrix (docs/layout.md).

The cycle of one game is its game part with the ``optimal`` slot policy (each player's
placements assigned to distinct slots, exactly, by a bit-mask dynamic program over all games
at once with numpy) plus the optimal sort of its terminal board as ``scara-traj sort``
defines it (from above the cell's start, into the slots a ``seed`` game empties; exact DP,
:func:`~scara_traj.sequencing.dp_sort`). The mean is over the 255,168 games, the worst the
largest.

Every leg is timed once, through a :class:`~scara_traj.timing.LegCache` (so every leg is
validated). During the search the sort is estimated instead, so that an evaluation costs one
matrix and no DP: the report's sort order, its empty and carrying legs taken as the reverses
of the game's (same places, same carrying state). The before and after figures are exact.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from scara_traj.cell import Workcell
from scara_traj.config import Cell, Robot
from scara_traj.config.cell import circle_name, slot_name
from scara_traj.game import Board
from scara_traj.game_search import all_games, terminal_boards
from scara_traj.planner import make_leg, station_of
from scara_traj.timing import LegCache
from scara_traj.validation import limit_set

OBJECTIVES: tuple[str, ...] = ("mean", "worst", "latency")
"""What ``layout --objective`` minimises: the mean or the worst all-games cycle, or the
mean latency with pre-positioning (when :mod:`scara_traj.latency` is installed)."""


@dataclass(frozen=True)
class GameMatrix:
    """The legs a game and its sort use, by index, in [s].

    Attributes:
        empty: (2, n²+1, k): player p's slot k from circle c (down; row 0: the start pose).
        carry: (2, k, n²+1): player p's slot k to circle c (carrying; column 0 unused).
        depart: (n²+1,): the final rise at circle c (entry 0 unused).
        sort_start: (n²+1,): from above the start location down to circle c (the sort's
            first leg).
        slot_depart: (2, k): the final rise at a slot.
        dwell_s: Magnet dwell at every pick and place.
    """

    empty: np.ndarray
    carry: np.ndarray
    depart: np.ndarray
    sort_start: np.ndarray
    slot_depart: np.ndarray
    dwell_s: float


def game_matrix(work: Workcell, cache: LegCache) -> GameMatrix:
    """Time every leg of :class:`GameMatrix` once through ``cache``.

    Raises:
        InfeasibleError: when a leg has no valid timing.
    """
    cell = work.cell
    n, k = cell.grid_size**2, cell.slots_per_player
    places = {name: station_of(work, name) for name in work.locations}
    start = places[cell.start]

    def leg(a, b, a_down, b_down, carrying) -> float:
        return cache.leg_duration(
            make_leg(a, b, src_down=a_down, dst_down=b_down, carrying=carrying)
        )

    empty = np.zeros((2, n + 1, k))
    carry = np.zeros((2, k, n + 1))
    slot_depart = np.zeros((2, k))
    for p in (0, 1):
        for j in range(k):
            s = places[slot_name(p + 1, j + 1)]
            empty[p, 0, j] = leg(start, s, False, True, False)
            slot_depart[p, j] = leg(s, s, True, False, False)
            for c in range(1, n + 1):
                circ = places[circle_name(c)]
                empty[p, c, j] = leg(circ, s, True, True, False)
                carry[p, j, c] = leg(s, circ, True, True, True)
    depart = np.zeros(n + 1)
    sort_start = np.zeros(n + 1)
    for c in range(1, n + 1):
        circ = places[circle_name(c)]
        depart[c] = leg(circ, circ, True, False, False)
        sort_start[c] = leg(start, circ, False, True, False)
    return GameMatrix(empty, carry, depart, sort_start, slot_depart, cell.dwell_s)


@dataclass(frozen=True)
class _Games:
    """Every 3×3 game by index arrays (built once per process)."""

    n_moves: np.ndarray
    last: np.ndarray
    board_of: np.ndarray
    boards: tuple[str, ...]
    groups: tuple[tuple[int, np.ndarray, np.ndarray, np.ndarray], ...]
    seed_jobs: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


@cache
def _games(k: int) -> _Games:
    games = list(all_games())
    boards = tuple(str(b) for b in terminal_boards())
    index = {b: i for i, b in enumerate(boards)}
    board_of = np.empty(len(games), dtype=int)
    for g, moves in enumerate(games):
        cells = [0] * 9
        for i, c in enumerate(moves):
            cells[c - 1] = 1 if i % 2 == 0 else 2
        board_of[g] = index[str(Board(tuple(cells)))]
    groups = []
    for p in (1, 2):
        by_len: dict[int, list[int]] = {}
        for g, moves in enumerate(games):
            by_len.setdefault(len(moves[p - 1 :: 2]), []).append(g)
        for m, idx in by_len.items():
            if m == 0:
                continue
            prev = np.array(
                [[games[g][i - 1] if i else 0 for i in range(p - 1, len(games[g]), 2)] for g in idx]
            )
            circ = np.array([list(games[g][p - 1 :: 2]) for g in idx])
            groups.append((p, np.array(idx), prev, circ))
    # The report's sort of each terminal board (circles in order, each pawn to its owner's
    # first empty slot of a seed game): (board, previous slot or -1, circle, slot) per job.
    jb, jprev, jc, js = [], [], [], []
    for b, text in enumerate(boards):
        cells = Board.parse(text).cells
        used = {1: 0, 2: 0}
        prev = -1
        for c, owner in enumerate(cells, start=1):
            if owner:
                slot = (owner - 1) * k + used[owner]
                used[owner] += 1
                jb.append(b)
                jprev.append(prev)
                jc.append(c)
                js.append(slot)
                prev = slot
    seed_jobs = (np.array(jb), np.array(jprev), np.array(jc), np.array(js))
    n_moves = np.array([len(m) for m in games])
    last = np.array([m[-1] for m in games])
    return _Games(n_moves, last, board_of, boards, tuple(groups), seed_jobs)


def game_cycles(m: GameMatrix) -> np.ndarray:
    """Game part of every 3×3 game with the ``optimal`` slot policy [s], game order."""
    k = m.empty.shape[2]
    gm = _games(k)
    totals = np.zeros(len(gm.n_moves))
    full = 1 << k
    popcount = np.array([bin(s).count("1") for s in range(full)])
    for p, idx, prev, circ in gm.groups:
        e, c = m.empty[p - 1], m.carry[p - 1]
        n_m = prev.shape[1]
        dp = np.full((full, len(idx)), np.inf)  # dp[slots used, game]
        dp[0] = 0.0
        for j in range(n_m):
            cost = np.ascontiguousarray((e[prev[:, j]] + c[:, circ[:, j]].T).T)  # (slots, games)
            for mask in np.flatnonzero(popcount == j):
                base = dp[mask]
                for s in range(k):
                    if not mask >> s & 1:
                        t = mask | 1 << s
                        np.minimum(dp[t], base + cost[s], out=dp[t])
        totals[idx] += dp[popcount == n_m].min(axis=0)
    return totals + gm.n_moves * 2 * m.dwell_s + m.depart[gm.last]


def seed_sorts_estimate(m: GameMatrix) -> np.ndarray:
    """The report's sort of every terminal board, legs as reverses of the game's [s].

    The estimate the search uses (docs/layout.md): empty slot → circle is taken as the game's
    circle → slot, carrying circle → slot as the game's slot → circle.
    """
    k = m.empty.shape[2]
    gm = _games(k)
    b, prev, c, s = gm.seed_jobs
    pl, sl = s // k, s % k
    pp, ps = np.maximum(prev, 0) // k, np.maximum(prev, 0) % k
    empty = np.where(prev < 0, m.sort_start[c], m.empty[pp, c, ps])
    cost = empty + m.carry[pl, sl, c] + 2 * m.dwell_s
    out = np.zeros(len(gm.boards))
    np.add.at(out, b, cost)
    last = np.full(len(gm.boards), -1)
    last[b] = s  # the last job of each board wins (jobs in order)
    out += m.slot_depart[last // k, last % k]
    return out


def terminal_board_texts(k: int) -> tuple[str, ...]:
    """The 958 terminal boards, in :func:`~scara_traj.game.terminal_boards` order."""
    return _games(k).boards


def board_of_games(k: int) -> np.ndarray:
    """Terminal-board index of every game (in :func:`~scara_traj.game.all_games` order)."""
    return _games(k).board_of


def build_cache(
    robot: Robot, cell: Cell, method: str, speed: float, payload_kg: float | None
) -> LegCache:
    """A leg cache of a fresh workcell (reachability checked).

    Raises:
        UnreachableError: for a location out of reach.
        ConfigError: for a bad speed or payload.
    """
    work = Workcell.build(robot, cell)
    return LegCache(work, method, limit_set(work, speed, payload_kg))


def sort_cycle(board: Board, times) -> float:
    """The optimal sort cycle of ``board`` from ``times`` (a
    :class:`~scara_traj.sequencing.MoveTimes`), into the slots a ``seed`` game empties [s].

    The same dynamic program as :func:`~scara_traj.sequencing.dp_sort` (over circles
    cleared, slots filled, last slot), run forward one job at a time with numpy over every
    reachable state: the value only, about ten times faster.
    """
    from scara_traj.tasks import default_empty_slots

    on = [(i + 1, v) for i, v in enumerate(board.cells) if v]
    n = len(on)
    if n == 0:
        return 0.0
    slots = list(default_empty_slots(board))
    m = len(slots)
    owner_s = [int(s[1]) for s in slots]
    big = np.inf
    e = np.full((m + 1, n), big)
    for i, (c, _) in enumerate(on):
        e[m, i] = times.empty(None, c)
        for j, s in enumerate(slots):
            e[j, i] = times.empty(s, c)
    carry = np.array(
        [
            [times.carry(c, s) if owner_s[j] == p else big for j, s in enumerate(slots)]
            for c, p in on
        ]
    )
    dep = np.array([times.depart[s] for s in slots])
    keys = np.array([0], dtype=np.int64)
    val = np.full((1, m + 1), big)
    val[0, m] = 0.0
    smask = (1 << m) - 1
    for _ in range(n):
        w = (val[:, :, None] + e[None, :, :]).min(axis=1)  # (states, pawn i)
        cm, sm = keys >> m, keys & smask
        nk, nv, nl = [], [], []
        for i in range(n):
            free = (cm >> i & 1) == 0
            for j in np.flatnonzero(np.isfinite(carry[i])):
                idx = np.flatnonzero(free & ((sm >> j & 1) == 0))
                nk.append(keys[idx] | (1 << (m + i)) | (1 << int(j)))
                nv.append(w[idx, i] + carry[i, j])
                nl.append(np.full(len(idx), j))
        uk, inv = np.unique(np.concatenate(nk), return_inverse=True)
        val = np.full((len(uk), m + 1), big)
        np.minimum.at(val, (inv, np.concatenate(nl)), np.concatenate(nv))
        keys = uk
    return float((val[0, :m] + dep).min() + 2 * n * times.dwell_s)
