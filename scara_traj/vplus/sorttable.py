"""The sort order of every terminal board, for the live V+ game program.

The live program cannot optimise at run time, so it looks its sort up in a table: for every
terminal 3 × 3 board reachable by legal play (:func:`scara_traj.game.terminal_boards`) and
every circle the game can have ended on (the sort starts above it), the order of the circles
and the slot of each pawn, among the slots a ``seed`` game leaves empty.

Costs are leg durations of the program's own timing (a ``seed`` or ``seed-scurve``
:class:`~scara_traj.timing.LegCache`). Exact dynamic programming (:func:`scara_traj.
sequencing.dp_sort`) over the ~3000 (board, last circle) pairs takes minutes, so each entry
is a local search (swap, move and slot-exchange steps until none helps) started from the
report's order and from a greedy one: never longer than the report's order by construction
(docs/vplus.md gives its distance from the optimum).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from scara_traj.cell import Workcell
from scara_traj.config.cell import circle_name, slot_name
from scara_traj.errors import ParameterError
from scara_traj.game import Board, win_lines
from scara_traj.game_search import terminal_boards
from scara_traj.planner import make_leg, station_of
from scara_traj.timing import LegCache

EPS_S = 1e-12
"""Improvement below which the local search stops [s]."""


@dataclass(frozen=True)
class SortCosts:
    """Leg durations of the sort, by circle index (0-based) and slot (player, k) [s].

    Attributes:
        from_clear: from_clear[L][c]: empty leg from clearance above circle L down to c.
        slot_to_circle: [(p, k)][c]: empty leg from slot (down) to circle c (down).
        circle_to_slot: [c][(p, k)]: carrying leg.
        depart: [(p, k)]: final depart at the slot.
        dwell_s: Magnet dwell [s].
    """

    from_clear: tuple[tuple[float, ...], ...]
    slot_to_circle: dict[tuple[int, int], tuple[float, ...]]
    circle_to_slot: tuple[dict[tuple[int, int], float], ...]
    depart: dict[tuple[int, int], float]
    dwell_s: float

    def cycle(self, last: int, jobs: Sequence[tuple[int, tuple[int, int]]]) -> float:
        """Sort cycle [s] from above circle index ``last``: jobs are (circle, (player, k))."""
        if not jobs:
            return 0.0
        total = self.from_clear[last][jobs[0][0]]
        for i, (c, s) in enumerate(jobs):
            total += self.circle_to_slot[c][s] + 2.0 * self.dwell_s
            if i + 1 < len(jobs):
                total += self.slot_to_circle[s][jobs[i + 1][0]]
        return total + self.depart[jobs[-1][1]]


def sort_costs(work: Workcell, cache: LegCache) -> SortCosts:
    """Time every leg a sort can use once (circles × slots of both players)."""
    cell = work.cell
    n = cell.grid_size**2
    cp = [station_of(work, circle_name(c + 1)) for c in range(n)]
    slots = [(p, k) for p in (1, 2) for k in range(1, cell.slots_per_player + 1)]
    sp = {s: station_of(work, slot_name(*s)) for s in slots}

    def dur(a, b, down, carrying) -> float:
        leg = make_leg(a, b, src_down=down, dst_down=True, carrying=carrying)
        return cache.leg_duration(leg)

    from_clear = tuple(tuple(dur(cp[a], cp[c], False, False) for c in range(n)) for a in range(n))
    s2c = {s: tuple(dur(sp[s], cp[c], True, False) for c in range(n)) for s in slots}
    c2s = tuple({s: dur(cp[c], sp[s], True, True) for s in slots} for c in range(n))
    depart = {
        s: cache.leg_duration(make_leg(sp[s], sp[s], src_down=True, dst_down=False, carrying=False))
        for s in slots
    }
    return SortCosts(from_clear, s2c, c2s, depart, cell.dwell_s)


def report_jobs(board: Board) -> list[tuple[int, tuple[int, int]]]:
    """The report's sort: circles in order, each pawn to its owner's next empty slot."""
    fill = {1: 0, 2: 0}
    out = []
    for c, owner in enumerate(board.cells):
        if owner:
            fill[owner] += 1
            out.append((c, (owner, fill[owner])))
    return out


def _greedy(board: Board, costs: SortCosts, last: int) -> list[tuple[int, tuple[int, int]]]:
    left = [c for c, o in enumerate(board.cells) if o]
    free = {p: list(range(1, board.count(p) + 1)) for p in (1, 2)}
    out: list[tuple[int, tuple[int, int]]] = []
    while left:
        best = None
        for c in left:
            p = board.cells[c]
            lead = costs.from_clear[last][c] if not out else costs.slot_to_circle[out[-1][1]][c]
            for k in free[p]:
                t = lead + costs.circle_to_slot[c][(p, k)]
                if best is None or t < best[0]:
                    best = (t, c, k)
        _, c, k = best
        p = board.cells[c]
        out.append((c, (p, k)))
        left.remove(c)
        free[p].remove(k)
    return out


def _neighbours(jobs: list) -> list[list]:
    n = len(jobs)
    out = []
    for i in range(n):
        for j in range(i + 1, n):
            swapped = list(jobs)
            swapped[i], swapped[j] = swapped[j], swapped[i]
            out.append(swapped)
            if jobs[i][1][0] == jobs[j][1][0]:
                slots = list(jobs)
                slots[i], slots[j] = (jobs[i][0], jobs[j][1]), (jobs[j][0], jobs[i][1])
                out.append(slots)
        for j in range(n):
            if j not in (i, i + 1):
                moved = list(jobs)
                job = moved.pop(i)
                moved.insert(j if j < i else j - 1, job)
                out.append(moved)
    return out


def improve(
    board: Board, costs: SortCosts, last: int
) -> tuple[list[tuple[int, tuple[int, int]]], float]:
    """The best local optimum from the report's and the greedy order, and its cycle [s].

    Never longer than the report's order (it is one of the starts)."""
    best_jobs, best_t = None, float("inf")
    for jobs in (report_jobs(board), _greedy(board, costs, last)):
        t = costs.cycle(last, jobs)
        better = True
        while better:
            better = False
            for cand in _neighbours(jobs):
                tc = costs.cycle(last, cand)
                if tc < t - EPS_S:
                    jobs, t, better = cand, tc, True
                    break
        if t < best_t:
            best_jobs, best_t = jobs, t
    return best_jobs, best_t


def last_circles(board: Board) -> tuple[int, ...]:
    """Circle indices (0-based) the game reaching ``board`` can have ended on: a pawn of the
    last mover whose removal leaves a board without a winner."""
    cells = board.cells
    mover = 1 if board.count(1) > board.count(2) else 2
    lines = win_lines(board.size)
    out = []
    for c, owner in enumerate(cells):
        if owner != mover:
            continue
        before = cells[:c] + (0,) + cells[c + 1 :]
        if not any(all(before[i - 1] == p for i in line) for line in lines for p in (1, 2)):
            out.append(c)
    return tuple(out)


@dataclass(frozen=True)
class SortEntry:
    """One row of the table.

    Attributes:
        board: The terminal board.
        last: Circle number (1-based) the game ended on; the sort starts above it.
        jobs: (circle number, slot k of its owner) in order.
        cycle_s: The sort's predicted cycle [s].
        report_s: The report's order's cycle from the same start [s].
    """

    board: Board
    last: int
    jobs: tuple[tuple[int, int], ...]
    cycle_s: float
    report_s: float

    @property
    def code(self) -> int:
        """The board as a base-3 number: Σ owner(c_i)·3^(i−1)."""
        return sum(v * 3**i for i, v in enumerate(self.board.cells))

    @property
    def key(self) -> int:
        """code·(N + 1) + last: what the program searches for."""
        return self.code * (len(self.board.cells) + 1) + self.last

    @property
    def text(self) -> str:
        """The order as the program's string: two letters per pawn, circle then slot."""
        return "".join(chr(64 + c) + chr(64 + k) for c, k in self.jobs)


def sort_table(work: Workcell, cache: LegCache) -> tuple[SortEntry, ...]:
    """An optimised sort for every terminal 3 × 3 board and last circle, sorted by key.

    Raises:
        ParameterError: for a cell whose grid is not 3 × 3 (the enumeration covers 3 × 3).
    """
    if work.cell.grid_size != 3:
        raise ParameterError("grid size of the sort table", work.cell.grid_size, ("3",))
    costs = sort_costs(work, cache)
    out = []
    for board in terminal_boards():
        for last in last_circles(board):
            jobs, t = improve(board, costs, last)
            out.append(
                SortEntry(
                    board,
                    last + 1,
                    tuple((c + 1, s[1]) for c, s in jobs),
                    t,
                    costs.cycle(last, report_jobs(board)),
                )
            )
    return tuple(sorted(out, key=lambda e: e.key))


__all__ = [
    "SortCosts",
    "SortEntry",
    "improve",
    "last_circles",
    "report_jobs",
    "sort_costs",
    "sort_table",
]
