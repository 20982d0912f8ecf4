"""The order of the sort (SPEC §3, issue 5): a CasADi MILP, its exact DP reference, game slots.

After a game the board holds pawns on some circles and each player has as many empty storage
slots as pawns on the grid. The robot starts at rest at clearance height above ``start`` and
moves every pawn to an empty slot of its owner. The sort cycle is

    Σ_pawns [empty leg to the circle + dwell + carrying leg to the slot + dwell] + final depart

where the first empty leg starts at clearance height above ``start`` and every later one at the
previous slot (down). Every duration is the real duration of the leg timed by the chosen
method through a :class:`~scara_traj.timing.LegCache`, tabulated once in :class:`MoveTimes`: the
leg from slot A (down) to circle B depends on (A, B) only, so the cycle of any order is a sum
of matrix entries.

* :func:`optimise_sort` chooses the order *and* the slot of every pawn with a MILP in
  ``casadi.Opti('conic')`` (HiGHS or CBC): a shortest Hamiltonian path start → pawn → slot →
  pawn … → slot with multi-commodity flow connectivity (``flow``, the default, whose LP
  relaxation is within a fraction of a percent of the optimum), or a positional assignment
  (``positional``);
* :func:`dp_sort` is an independent exact reference: dynamic programming over (circles
  cleared, slots filled, last slot);
* :func:`seed_sort_time` is the cycle of the report's order (circles c1 … c9, each player's empty
  slots filled in ascending order);
* :func:`optimise_game_slots` chooses, for a game transcript, which of the player's full slots
  every placed pawn is taken from, exactly (the circles are the players' choice);
* :func:`sort_speed_sweep` re-optimises at several speed factors and times each sort with
  :func:`~scara_traj.timing.time_plan` (dense validation included).
"""

from __future__ import annotations

import itertools
import re
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from types import MappingProxyType

import numpy as np

from scara_traj.cell import Workcell, circle_name, slot_name
from scara_traj.errors import InfeasibleError, InvalidMoveError
from scara_traj.game import EMPTY, PLAYER_1, PLAYER_2, Board, replay
from scara_traj.planner import Dwell, make_leg, place_of, plan_jobs
from scara_traj.tasks import Job
from scara_traj.timing import LegCache, time_plan
from scara_traj.validate import limit_set, validate

SOLVERS: tuple[str, ...] = ("highs", "cbc")
"""MILP solvers (CasADi conic plugins) :func:`optimise_sort` accepts."""
START = "start"
"""How the start pose is written in :meth:`MoveTimes.moves`."""
_SLOT = re.compile(r"s(\d+),(\d+)")


def _frozen(d: Mapping) -> Mapping:
    return MappingProxyType(dict(d))


def _parse_slot(name: object) -> tuple[int, int]:
    """(player, slot) of ``s<p>,<k>``, or (0, 0) for anything else."""
    match = _SLOT.fullmatch(name) if isinstance(name, str) else None
    return (int(match[1]), int(match[2])) if match else (0, 0)


def _slot_player(name: str) -> int:
    return _parse_slot(name)[0]


def _slot_key(name: str) -> tuple[int, int]:
    return _parse_slot(name)


# --------------------------------------------------------------------------------------------
# Move-time matrix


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
        return tuple(sorted(self.depart, key=_slot_key))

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
            c = _circle_number(job.pick)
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


def _move(src: str, dst: str, carrying: bool, kind: str, t: float) -> dict:
    return {"from": src, "to": dst, "carrying": carrying, "kind": kind, "time_s": float(t)}


def _circle_number(name: str) -> int:
    if not (name.startswith("c") and name[1:].isdigit()):
        raise InvalidMoveError(f"a sort job starts on a circle, not {name}")
    return int(name[1:])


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
    start_place = place_of(work, start)
    cp = {c: place_of(work, circle_name(c)) for c in circles}
    sp = {s: place_of(work, s) for s in slots}

    def dur(a, b, src_down, dst_down, carrying) -> float:
        return cache.leg_duration(
            make_leg(a, b, src_down=src_down, dst_down=dst_down, carrying=carrying)
        )

    start_to = {c: dur(start_place, cp[c], False, True, False) for c in circles}
    slot_to = {s: {c: dur(sp[s], cp[c], True, True, False) for c in circles} for s in slots}
    carry = {}
    for c in circles:
        ok = slots if owners is None else [s for s in slots if _slot_player(s) == owners[c]]
        carry[c] = {s: dur(cp[c], sp[s], True, True, True) for s in ok}
    depart = {s: dur(sp[s], sp[s], True, False, False) for s in slots}
    return MoveTimes(start, start_to, slot_to, carry, depart, work.cell.dwell_s, cache.method)


# --------------------------------------------------------------------------------------------
# The sort problem


def default_empty_slots(board: Board) -> tuple[str, ...]:
    """The slots a game leaves empty under the seed slot policy: each player's first k slots,
    k = that player's pawns on the board."""
    return tuple(
        slot_name(p, k) for p in (PLAYER_1, PLAYER_2) for k in range(1, board.count(p) + 1)
    )


def _pawns(board: Board) -> tuple[tuple[int, int], ...]:
    """(circle number, owner) of every pawn, by circle number."""
    return tuple((i + 1, v) for i, v in enumerate(board.cells) if v != EMPTY)


def _check_slots(board: Board, empty_slots: Iterable[str] | None) -> tuple[str, ...]:
    """The empty slots, checked: slot names, one per pawn of each player."""
    if isinstance(empty_slots, str):
        raise InvalidMoveError(f"empty slots must be a collection of names, not {empty_slots!r}")
    slots = default_empty_slots(board) if empty_slots is None else tuple(empty_slots)
    for name in slots:
        if _slot_player(name) not in (PLAYER_1, PLAYER_2) or _slot_key(name)[1] < 1:
            raise InvalidMoveError(f"{name!r} is not a storage slot (s1,1, s2,3 …)")
    if len(set(slots)) != len(slots):
        raise InvalidMoveError(f"empty slots listed twice: {', '.join(slots)}")
    for p in (PLAYER_1, PLAYER_2):
        mine = [name for name in slots if _slot_player(name) == p]
        if len(mine) != board.count(p):
            raise InvalidMoveError(
                f"player {p} has {board.count(p)} pawn(s) on the board but {len(mine)} empty "
                "slot(s): a sort puts each pawn on an empty slot of its owner and fills them all"
            )
    return tuple(sorted(slots, key=_slot_key))


def _check_work_slots(work: Workcell, slots: Sequence[str]) -> None:
    for s in slots:
        if work.location(s).kind != "slot":
            raise InvalidMoveError(f"{s} is not a storage slot")


def _check_board(work: Workcell, board: Board) -> None:
    if board.size != work.cell.grid_size:
        raise InvalidMoveError(
            f"a {board.size}x{board.size} board does not fit the {work.cell.grid_size}x"
            f"{work.cell.grid_size} grid of cell {work.cell.name}"
        )


def sort_times(
    work: Workcell,
    board: Board,
    cache: LegCache,
    start: str | None = None,
    empty_slots: Iterable[str] | None = None,
) -> MoveTimes:
    """The move-time matrix of one board's sort (only the moves it can use)."""
    _check_board(work, board)
    slots = _check_slots(board, empty_slots)
    _check_work_slots(work, slots)
    pawns = _pawns(board)
    return move_times(cache, start or work.cell.start, [c for c, _ in pawns], slots, dict(pawns))


def seed_sort_jobs(board: Board, empty_slots: Iterable[str] | None = None) -> tuple[Job, ...]:
    """The report's sort: circles c1 … c9 in order, each pawn to its owner's lowest empty slot."""
    slots = _check_slots(board, empty_slots)
    free = {p: [s for s in slots if _slot_player(s) == p] for p in (PLAYER_1, PLAYER_2)}
    return tuple(Job(circle_name(c), free[p].pop(0), p) for c, p in _pawns(board))


def seed_sort_time(
    board: Board, times: MoveTimes, empty_slots: Iterable[str] | None = None
) -> float:
    """Cycle time of the report's sort order (:func:`seed_sort_jobs`) from ``times`` [s]."""
    return times.cycle(seed_sort_jobs(board, empty_slots))


@dataclass(frozen=True)
class SortResult:
    """An order of the sort and its predicted cycle.

    Attributes:
        jobs: The moves in order (circle → slot).
        order: Circle numbers in the order they are cleared.
        slots: The slot each of them goes to (``s1,3`` …).
        cycle_s: Predicted sort cycle from the move-time matrix [s].
        status: Solver return status (``Optimal`` …; ``dp`` for :func:`dp_sort`, ``seed``,
            ``empty`` for a board without pawns).
        solve_s: Wall time of the solve [s].
        objective: Optimal objective value [s] (equals ``cycle_s`` up to solver tolerance).
        gap: Relative MIP gap reported by the solver, when available.
        start: Location above which the sort starts.
    """

    jobs: tuple[Job, ...]
    order: tuple[int, ...]
    slots: tuple[str, ...]
    cycle_s: float
    status: str
    solve_s: float
    objective: float
    gap: float | None = None
    start: str = ""


def _result(
    jobs: Sequence[Job],
    times: MoveTimes,
    status: str,
    solve_s: float,
    objective: float | None = None,
    gap: float | None = None,
) -> SortResult:
    jobs = tuple(jobs)
    cycle = times.cycle(jobs)
    return SortResult(
        jobs,
        tuple(_circle_number(j.pick) for j in jobs),
        tuple(j.place for j in jobs),
        cycle,
        status,
        solve_s,
        cycle if objective is None else float(objective),
        gap,
        times.start,
    )


def seed_sort(
    board: Board, times: MoveTimes, empty_slots: Iterable[str] | None = None
) -> SortResult:
    """The report's sort as a :class:`SortResult` (status ``seed``)."""
    return _result(seed_sort_jobs(board, empty_slots), times, "seed", 0.0)


# --------------------------------------------------------------------------------------------
# Exact reference: dynamic programming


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
    slots = _check_slots(board, empty_slots)
    pawns = _pawns(board)
    n = len(pawns)
    if n == 0:
        return _result((), times, "empty", time.perf_counter() - t0)
    m = len(slots)
    owner = [p for _, p in pawns]
    circles = [c for c, _ in pawns]
    slot_owner = [_slot_player(s) for s in slots]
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
    return _result(jobs, times, "dp", time.perf_counter() - t0, total, 0.0)


# --------------------------------------------------------------------------------------------
# The MILP

FORMULATIONS: tuple[str, ...] = ("flow", "positional")
"""MILP formulations of :func:`optimise_sort`: ``flow`` (default) and ``positional``."""


@dataclass(frozen=True)
class _Milp:
    """min cost·z + const  s.t.  A_eq z = b_eq, A_le z ≤ b_le, 0 ≤ z ≤ 1, z[:n_int] binary.

    Matrices as (rows, cols, vals) triplets. ``decode`` turns a solution into the (pawn, slot)
    sequence (None when it is not a single path); ``point`` maps such a sequence to z.
    """

    n_int: int
    n_var: int
    cost: np.ndarray
    eq: tuple[list[int], list[int], list[float], np.ndarray]
    le: tuple[list[int], list[int], list[float], np.ndarray]
    const: float
    decode: Callable[[np.ndarray], list[tuple[int, int]] | None]
    point: Callable[[Sequence[tuple[int, int]]], np.ndarray]


class _Rows:
    """Sparse rows accumulated as triplets."""

    def __init__(self) -> None:
        self.rows: list[int] = []
        self.cols: list[int] = []
        self.vals: list[float] = []
        self.rhs: list[float] = []

    def add(self, entries: Iterable[tuple[int, float]], rhs: float) -> None:
        r = len(self.rhs)
        self.rhs.append(rhs)
        for v, a in entries:
            self.rows.append(r)
            self.cols.append(v)
            self.vals.append(a)

    def triplets(self) -> tuple[list[int], list[int], list[float], np.ndarray]:
        return self.rows, self.cols, self.vals, np.array(self.rhs, dtype=float)


def _nodes(owner: Sequence[int], slots: Sequence[str]) -> list[tuple[int, int]]:
    """Every (pawn, slot) pair allowed: the slot belongs to the pawn's owner."""
    return [
        (i, j)
        for i in range(len(owner))
        for j in range(len(slots))
        if _slot_player(slots[j]) == owner[i]
    ]


def _flow_model(
    circles: Sequence[int], owner: Sequence[int], slots: Sequence[str], times: MoveTimes
) -> _Milp:
    """The sort as a shortest Hamiltonian path with multi-commodity flow connectivity.

    Graph: start → pawn (the first empty leg), pawn → slot of its owner (carrying), slot →
    pawn (empty leg), slot → end (the final depart). Binary arc variables with in- and
    out-degree 1 at every pawn and slot make an assignment; a unit of flow f[t, a] ≤ z[a] from
    the start to every pawn t rules out sub-tours. Every cycle of this graph passes through a
    pawn, so one commodity per pawn gives the full strength of every sub-tour cut: the LP
    relaxation is within a fraction of a percent of the optimum on most boards.
    """
    n, m = len(circles), len(slots)
    start, end = ("start",), ("end",)
    arcs: list[tuple[tuple, tuple]] = []
    cost: list[float] = []
    for i in range(n):
        arcs.append((start, ("p", i)))
        cost.append(times.empty(None, circles[i]))
    for i, j in _nodes(owner, slots):
        arcs.append((("p", i), ("s", j)))
        cost.append(times.carry(circles[i], slots[j]))
    for j in range(m):
        for i in range(n):
            arcs.append((("s", j), ("p", i)))
            cost.append(times.empty(slots[j], circles[i]))
        arcs.append((("s", j), end))
        cost.append(times.depart[slots[j]])
    na = len(arcs)
    index = {a: q for q, a in enumerate(arcs)}
    pawn_nodes = [("p", i) for i in range(n)]
    slot_nodes = [("s", j) for j in range(m)]
    eq, le = _Rows(), _Rows()
    for v in [*pawn_nodes, *slot_nodes, end]:
        eq.add(((q, 1.0) for q, a in enumerate(arcs) if a[1] == v), 1.0)
    for v in [start, *pawn_nodes, *slot_nodes]:
        eq.add(((q, 1.0) for q, a in enumerate(arcs) if a[0] == v), 1.0)
    # commodity t: arcs not into the end and not out of t
    flow: dict[tuple[int, int], int] = {}  # (commodity pawn, arc) → variable
    for t in range(n):
        target = ("p", t)
        usable = [q for q, a in enumerate(arcs) if a[1] != end and a[0] != target]
        var = {q: na + len(flow) + k for k, q in enumerate(usable)}
        flow.update(((t, q), v) for q, v in var.items())
        for v in [start, *pawn_nodes, *slot_nodes]:
            out = [(var[q], 1.0) for q in usable if arcs[q][0] == v]
            into = [(var[q], -1.0) for q in usable if arcs[q][1] == v]
            rhs = 1.0 if v == start else -1.0 if v == target else 0.0
            if out or into:
                eq.add(out + into, rhs)
        for q in usable:
            le.add(((var[q], 1.0), (q, -1.0)), 0.0)
    n_var = na + len(flow)

    def decode(z: np.ndarray) -> list[tuple[int, int]] | None:
        on = {arcs[q][0]: arcs[q][1] for q in range(na) if z[q] > 0.5}
        seq, node = [], on.get(start)
        while node is not None and node[0] == "p":
            slot = on.get(node)
            if slot is None or slot[0] != "s":
                return None
            seq.append((node[1], slot[1]))
            node = on.get(slot)
        return seq if node == end and len(seq) == n else None

    def point(seq: Sequence[tuple[int, int]]) -> np.ndarray:
        path = [start]
        for i, j in seq:
            path += [("p", i), ("s", j)]
        path.append(end)
        used = [index[a, b] for a, b in itertools.pairwise(path)]
        z = np.zeros(n_var)
        z[used] = 1.0
        for t in range(n):
            stop = path.index(("p", t))
            for a, b in itertools.pairwise(path[: stop + 1]):
                z[flow[t, index[a, b]]] = 1.0
        return z

    return _Milp(
        na,
        n_var,
        np.concatenate([cost, np.zeros(len(flow))]),
        eq.triplets(),
        le.triplets(),
        2.0 * times.dwell_s * n,
        decode,
        point,
    )


def _positional_model(
    circles: Sequence[int], owner: Sequence[int], slots: Sequence[str], times: MoveTimes
) -> _Milp:
    """The sort as a positional assignment.

    Binary x[i, j, k] = 1 when pawn i goes to slot j (of its owner) at position k; continuous
    y[i, j, i', k] ≥ 0 links position k to k + 1: pawn i went to slot j, then pawn i' ≠ i
    is fetched (the empty leg j → circle of i'). Rows:

    * each pawn once, each slot once, each position once (Σ x = 1);
    * out of position k: Σ_i' y[i, j, i', k] = x[i, j, k];
    * into position k + 1: Σ_(i, j), i ≠ i' y[i, j, i', k] = Σ_j' x[i', j', k + 1],

    which for binary x forces y to the product of consecutive positions (keeping the pawn of
    position k in y, not only its slot, forbids the same pawn at two consecutive positions
    already in the relaxation). Cost: carrying legs, the start leg at position 0, the depart at
    position n − 1, the empty legs on y, and the 2n dwells as a constant.
    """
    n = len(circles)
    nodes = _nodes(owner, slots)
    xs = [(i, j, k) for k in range(n) for i, j in nodes]
    ys = [(i, j, i2, k) for k in range(n - 1) for i, j in nodes for i2 in range(n) if i2 != i]
    nx = len(xs)
    x_of = {t: v for v, t in enumerate(xs)}
    y_of = {t: nx + q for q, t in enumerate(ys)}
    cost = np.zeros(nx + len(ys))
    eq = _Rows()
    for v, (i, j, k) in enumerate(xs):
        c = times.carry(circles[i], slots[j])
        if k == 0:
            c += times.empty(None, circles[i])
        if k == n - 1:
            c += times.depart[slots[j]]
        cost[v] = c
    for (_, j, i2, _), v in y_of.items():
        cost[v] = times.empty(slots[j], circles[i2])
    for i in range(n):
        eq.add(((v, 1.0) for v, t in enumerate(xs) if t[0] == i), 1.0)
    for j in range(len(slots)):
        eq.add(((v, 1.0) for v, t in enumerate(xs) if t[1] == j), 1.0)
    for k in range(n):
        eq.add(((v, 1.0) for v, t in enumerate(xs) if t[2] == k), 1.0)
    for k in range(n - 1):
        for i, j in nodes:
            out = [(y_of[i, j, i2, k], 1.0) for i2 in range(n) if i2 != i]
            eq.add([*out, (x_of[i, j, k], -1.0)], 0.0)
        for i2 in range(n):
            into = [(y_of[i, j, i2, k], 1.0) for i, j in nodes if i != i2]
            nxt = [(x_of[i2, j2, k + 1], -1.0) for i, j2 in nodes if i == i2]
            eq.add(into + nxt, 0.0)

    def decode(z: np.ndarray) -> list[tuple[int, int]] | None:
        chosen = sorted((xs[v] for v in np.flatnonzero(z[:nx] > 0.5)), key=lambda t: t[2])
        if [k for _, _, k in chosen] != list(range(n)):
            return None
        return [(i, j) for i, j, _ in chosen]

    def point(seq: Sequence[tuple[int, int]]) -> np.ndarray:
        z = np.zeros(nx + len(ys))
        for k, (i, j) in enumerate(seq):
            z[x_of[i, j, k]] = 1.0
            if k + 1 < len(seq):
                z[y_of[i, j, seq[k + 1][0], k]] = 1.0
        return z

    return _Milp(
        nx,
        nx + len(ys),
        cost,
        eq.triplets(),
        _Rows().triplets(),
        2.0 * times.dwell_s * n,
        decode,
        point,
    )


def _solver_options(solver: str, n_int: int, n_var: int) -> dict:
    discrete = [True] * n_int + [False] * (n_var - n_int)
    if solver == "highs":
        inner = {
            "output_flag": False,
            "log_to_console": False,
            "mip_rel_gap": 1e-9,
            "mip_abs_gap": 1e-9,
        }
        return {"discrete": discrete, "print_time": False, "highs": inner}
    inner = {"AllowableGap": 1e-9, "AllowableFractionGap": 1e-10, "logLevel": 0}
    return {"discrete": discrete, "print_time": False, "cbc": inner}


def optimise_sort(
    work: Workcell,
    board: Board,
    cache: LegCache,
    start: str | None = None,
    empty_slots: Iterable[str] | None = None,
    solver: str = "highs",
    times: MoveTimes | None = None,
    formulation: str = "flow",
) -> SortResult:
    """The fastest sort of ``board``: order and slots by a MILP in ``casadi.Opti('conic')``.

    Args:
        work: Robot and cell.
        board: The board after the game.
        cache: Leg timings of the chosen method and limits (shared across boards).
        start: Location above which (at clearance height) the robot starts (default: the
            cell's start).
        empty_slots: The empty slots (default: :func:`default_empty_slots`).
        solver: ``highs`` or ``cbc``.
        times: A move-time matrix covering this board (default: built from ``cache``).
        formulation: ``flow`` (multi-commodity flow, the tighter and faster) or
            ``positional`` (positional assignment), see :data:`FORMULATIONS`.

    Returns:
        The optimal order with its predicted cycle, solver status, solve time and gap.

    Raises:
        InvalidMoveError: for inconsistent slots, a board that does not fit the cell, or an
            unknown solver or formulation.
        InfeasibleError: when the solver fails or a leg cannot be timed.
    """
    import casadi as ca

    if solver not in SOLVERS:
        raise InvalidMoveError(f"solver must be one of {', '.join(SOLVERS)} (got {solver!r})")
    if formulation not in FORMULATIONS:
        raise InvalidMoveError(
            f"formulation must be one of {', '.join(FORMULATIONS)} (got {formulation!r})"
        )
    _check_board(work, board)
    slots = _check_slots(board, empty_slots)
    _check_work_slots(work, slots)
    if times is None:
        times = sort_times(work, board, cache, start, slots)
    elif start is not None and start != times.start:
        raise InvalidMoveError(f"the move times start at {times.start}, not {start}")
    pawns = _pawns(board)
    if not pawns:
        return _result((), times, "empty", 0.0)
    circles = [c for c, _ in pawns]
    owner = [p for _, p in pawns]
    build = _flow_model if formulation == "flow" else _positional_model
    model = build(circles, owner, slots, times)

    opti = ca.Opti("conic")
    z = opti.variable(model.n_var)
    opti.minimize(ca.dot(ca.DM(model.cost), z) + model.const)
    for (rows, cols, vals, rhs), sense in ((model.eq, "eq"), (model.le, "le")):
        if len(rhs):
            a = ca.DM.triplet(rows, cols, ca.DM(vals), len(rhs), model.n_var)
            az = ca.mtimes(a, z)
            opti.subject_to(az == ca.DM(rhs) if sense == "eq" else az <= ca.DM(rhs))
    opti.subject_to(opti.bounded(0, z, 1))
    # Start from the report's order, a feasible point.
    seed = [
        (circles.index(_circle_number(j.pick)), slots.index(j.place))
        for j in seed_sort_jobs(board, slots)
    ]
    opti.set_initial(z, model.point(seed))
    opti.solver(solver, _solver_options(solver, model.n_int, model.n_var))
    t0 = time.perf_counter()
    try:
        sol = opti.solve()
    except RuntimeError as err:
        raise InfeasibleError(f"the sort MILP ({solver}) failed: {_first_line(err)}") from err
    solve_s = time.perf_counter() - t0
    stats = sol.stats()
    zv = np.asarray(sol.value(z), dtype=float).reshape(-1)
    status = str(stats.get("return_status", ""))
    seq = model.decode(zv)
    if seq is None or np.max(np.minimum(zv[: model.n_int], 1.0 - zv[: model.n_int])) > 1e-4:
        raise InfeasibleError(f"the sort MILP ({solver}) returned no integral solution ({status})")
    objective = float(sol.value(opti.f))
    jobs = [Job(circle_name(circles[i]), slots[j], owner[i]) for i, j in seq]
    return _result(jobs, times, status, solve_s, objective, _gap(stats, objective))


def _first_line(err: Exception) -> str:
    lines = [ln.strip() for ln in str(err).splitlines() if ln.strip()]
    return lines[-1] if lines else type(err).__name__


def _gap(stats: Mapping, objective: float) -> float | None:
    for key in ("mip_gap", "gap"):
        if key in stats:
            try:
                return float(stats[key])
            except (TypeError, ValueError):
                return None
    bound = stats.get("mip_dual_bound")
    if bound is not None and objective:
        return abs(objective - float(bound)) / abs(objective)
    return None


# --------------------------------------------------------------------------------------------
# The game: which slot every placed pawn is taken from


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
    start_place = place_of(work, start)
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

    circ = [place_of(work, circle_name(c)) for c in moves]
    two_dwell = 2.0 * work.cell.dwell_s
    # cost[k][slot index 1..n] of move k from its slot
    cost: list[dict[int, float]] = []
    for k, p in enumerate(players):
        src, down = (start_place, False) if k == 0 else (circ[k - 1], True)
        row = {}
        for si in range(1, n_slots + 1):
            sp = place_of(work, slot_name(p, si))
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


# --------------------------------------------------------------------------------------------
# Speed sweep (for the CLI)


@dataclass(frozen=True)
class SweepRow:
    """One speed factor of :func:`sort_speed_sweep`.

    Attributes:
        speed: Speed factor k.
        result: The sort at this speed (optimal, or the report's for ``order="seed"``).
        seed: The report's sort at this speed.
        times: The move-time matrix at this speed.
        cycle_s: Duration of the timed, densely validated sort [s].
        seed_cycle_s: Cycle of the report's order at this speed [s].
        gain_pct: 100 · (seed − cycle) / seed.
        active: Kinds of bound used at ≥ 98 % somewhere in the sort.
    """

    speed: float
    result: SortResult
    seed: SortResult
    times: MoveTimes
    cycle_s: float
    seed_cycle_s: float
    gain_pct: float
    active: tuple[str, ...]


def sort_speed_sweep(
    work: Workcell,
    board: Board,
    method: str,
    speeds: Iterable[float],
    payload: float | None = None,
    start: str | None = None,
    empty_slots: Iterable[str] | None = None,
    order: str = "optimal",
    solver: str = "highs",
) -> tuple[SweepRow, ...]:
    """Optimise the sort at each speed factor (a new :class:`LegCache` per speed) and time it.

    Each sort is timed whole by :func:`~scara_traj.timing.time_plan` and validated densely.

    Args:
        work: Robot and cell.
        board: The board after the game.
        method: Timing method.
        speeds: Speed factors in (0, 1].
        payload: Carried mass [kg] (default: the pawn's).
        start: Location above which the sort starts (default: the cell's start).
        empty_slots: The empty slots (default: :func:`default_empty_slots`).
        order: ``optimal`` (the MILP) or ``seed`` (the report's order).
        solver: MILP solver.

    Raises:
        InvalidMoveError: for a bad board, start or slots.
        InfeasibleError: when a leg cannot be timed or the MILP fails.
        LimitViolation: should the timed sort fail validation.
    """
    if order not in ("optimal", "seed"):
        raise InvalidMoveError(f"order must be optimal or seed (got {order!r})")
    start = start or work.cell.start
    work.location(start)
    slots = _check_slots(board, empty_slots)
    rows = []
    for k in speeds:
        limits = limit_set(work, k, payload)
        cache = LegCache(work, method, limits)
        times = sort_times(work, board, cache, start, slots)
        seed = seed_sort(board, times, slots)
        if order == "seed":
            res = seed
        else:
            res = optimise_sort(work, board, cache, start, slots, solver, times)
        traj = time_plan(plan_jobs(work, res.jobs, start), work, method, limits, cache, False)
        report = validate(traj, work, limits)
        report.raise_if_invalid()
        gain = 100.0 * (seed.cycle_s - traj.duration_s) / seed.cycle_s if seed.cycle_s else 0.0
        rows.append(
            SweepRow(
                float(k), res, seed, times, traj.duration_s, seed.cycle_s, gain, report.active()
            )
        )
    return tuple(rows)


__all__ = [
    "FORMULATIONS",
    "SOLVERS",
    "GameSlots",
    "MoveTimes",
    "PlannedSlots",
    "SortResult",
    "SweepRow",
    "default_empty_slots",
    "dp_sort",
    "game_cycle_time",
    "game_slot_jobs",
    "move_times",
    "optimise_game_slots",
    "optimise_sort",
    "seed_sort",
    "seed_sort_jobs",
    "seed_sort_time",
    "sort_speed_sweep",
    "sort_times",
]
