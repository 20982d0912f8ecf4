"""The exact reference of the sort: dynamic programming over (circles cleared, slots filled,
last slot), independent of the MILP (docs/sequencing.md)."""

from __future__ import annotations

import time
from collections.abc import Iterable
from functools import cache

from scara_traj.config.cell import circle_name, parse_slot_name
from scara_traj.game import Board
from scara_traj.sequencing.problem import SortResult, pawns, require_empty_slots, sort_result
from scara_traj.sequencing.times import MoveTimes
from scara_traj.tasks import Job


def dp_sort(board: Board, times: MoveTimes, empty_slots: Iterable[str] | None = None) -> SortResult:
    """The optimal sort by exact dynamic programming over (circles cleared, slots filled,
    last slot), from the start of ``times``.

    Costs come from ``times`` alone, so this is independent of the MILP. Each player's pawns
    and slots are tracked with bit masks; the state count is Σ_k C(n1,k)² · Σ_k C(n2,k)² · n
    at most (about 1.6e5 for a full 3×3 board).

    Raises:
        InvalidMoveError: for inconsistent slots or a move missing from ``times``.
    """
    t0 = time.perf_counter()
    slots = require_empty_slots(board, empty_slots)
    on_board = pawns(board)
    n = len(on_board)
    if n == 0:
        return sort_result((), times, "empty", time.perf_counter() - t0)
    m = len(slots)
    owner = [p for _, p in on_board]
    circles = [c for c, _ in on_board]
    slot_owner = [parse_slot_name(s)[0] for s in slots]
    # cost tables by index; slot index m stands for "the start"
    empty = [[times.empty(slots[j], circles[i]) for i in range(n)] for j in range(m)]
    empty.append([times.empty(None, circles[i]) for i in range(n)])
    carry = [
        [times.carry(circles[i], slots[j]) if slot_owner[j] == owner[i] else None for j in range(m)]
        for i in range(n)
    ]
    depart = [times.depart[s] for s in slots]
    options = [[j for j in range(m) if carry[i][j] is not None] for i in range(n)]
    full_c = (1 << n) - 1
    two_dwell = 2.0 * times.dwell_s

    @cache
    def best(cmask: int, smask: int, last: int) -> tuple[float, int, int]:
        """Least time to finish from here, and the first (pawn, slot) of it."""
        if cmask == full_c:
            return depart[last], -1, -1
        top = (float("inf"), -1, -1)
        row = empty[last]
        for i in range(n):
            if cmask >> i & 1:
                continue
            base = row[i] + two_dwell
            ci = cmask | 1 << i
            for j in options[i]:
                if smask >> j & 1:
                    continue
                t = base + carry[i][j] + best(ci, smask | 1 << j, j)[0]
                if t < top[0]:
                    top = (t, i, j)
        return top

    cmask, smask, last = 0, 0, m
    total, jobs = best(0, 0, m)[0], []
    while cmask != full_c:
        _, i, j = best(cmask, smask, last)
        jobs.append(Job(circle_name(circles[i]), slots[j], owner[i]))
        cmask, smask, last = cmask | 1 << i, smask | 1 << j, j
    best.cache_clear()
    return sort_result(jobs, times, "dp", time.perf_counter() - t0, total, 0.0)
