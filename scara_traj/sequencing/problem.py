"""The sort problem of one board: its pawns, its empty slots, its matrix, the report's order.

After a game the board holds pawns on some circles and each player has as many empty storage
slots as pawns on the grid; a sort puts each pawn on an empty slot of its owner and fills them
all (docs/sequencing.md). The checks here are shared by the exact DP and the MILP.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from scara_traj.cell import Workcell
from scara_traj.config.cell import parse_slot_name
from scara_traj.errors import InvalidMoveError
from scara_traj.game import EMPTY, PLAYER_1, PLAYER_2, Board
from scara_traj.sequencing.times import MoveTimes, circle_of, move_times
from scara_traj.tasks import Job, default_empty_slots, sort_jobs_seed
from scara_traj.timing import LegCache


def pawns(board: Board) -> tuple[tuple[int, int], ...]:
    """(circle number, owner) of every pawn, by circle number."""
    return tuple((i + 1, v) for i, v in enumerate(board.cells) if v != EMPTY)


def require_empty_slots(board: Board, empty_slots: Iterable[str] | None = None) -> tuple[str, ...]:
    """The empty slots of a sort of ``board``, checked and in slot order.

    Args:
        board: The board after the game.
        empty_slots: Slot names (default: :func:`~scara_traj.tasks.default_empty_slots`).

    Returns:
        The slots, player 1's first, each player's in slot order.

    Raises:
        InvalidMoveError: for a name that is not a slot, a slot listed twice, or a player
            with not exactly as many empty slots as pawns on the board.
    """
    if isinstance(empty_slots, str):
        raise InvalidMoveError(f"empty slots must be a collection of names, not {empty_slots!r}")
    slots = default_empty_slots(board) if empty_slots is None else tuple(empty_slots)
    for name in slots:
        if not parse_slot_name(name)[0]:
            raise InvalidMoveError(f"{name!r} is not a storage slot (s1,1, s2,3 …)")
    if len(set(slots)) != len(slots):
        raise InvalidMoveError(f"empty slots listed twice: {', '.join(slots)}")
    for p in (PLAYER_1, PLAYER_2):
        mine = [name for name in slots if parse_slot_name(name)[0] == p]
        if len(mine) != board.count(p):
            raise InvalidMoveError(
                f"player {p} has {board.count(p)} pawn(s) on the board but {len(mine)} empty "
                "slot(s): a sort puts each pawn on an empty slot of its owner and fills them all"
            )
    return tuple(sorted(slots, key=parse_slot_name))


def require_work_slots(work: Workcell, slots: Sequence[str]) -> None:
    """Checks that every name of ``slots`` is a storage slot of the cell.

    Raises:
        InvalidMoveError: for an unknown location or one that is not a slot.
    """
    for s in slots:
        if work.location(s).kind != "slot":
            raise InvalidMoveError(f"{s} is not a storage slot")


def require_board(work: Workcell, board: Board) -> None:
    """Checks that ``board`` has the size of the cell's grid.

    Raises:
        InvalidMoveError: for a board of another size.
    """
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
    """The move-time matrix of one board's sort (only the moves it can use).

    Raises:
        InvalidMoveError: for a board that does not fit the cell, bad slots or start.
        InfeasibleError: when a leg has no valid timing.
    """
    require_board(work, board)
    slots = require_empty_slots(board, empty_slots)
    require_work_slots(work, slots)
    on_board = pawns(board)
    return move_times(
        cache, start or work.cell.start, [c for c, _ in on_board], slots, dict(on_board)
    )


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


def sort_result(
    jobs: Sequence[Job],
    times: MoveTimes,
    status: str,
    solve_s: float,
    objective: float | None = None,
    gap: float | None = None,
) -> SortResult:
    """The :class:`SortResult` of ``jobs``, its cycle from ``times`` (the objective too,
    unless the solver's is given).

    Raises:
        InvalidMoveError: for a job that is not circle → slot or a move not tabulated.
    """
    jobs = tuple(jobs)
    cycle = times.cycle(jobs)
    return SortResult(
        jobs,
        tuple(circle_of(j.pick) for j in jobs),
        tuple(j.place for j in jobs),
        cycle,
        status,
        solve_s,
        cycle if objective is None else float(objective),
        gap,
        times.start,
    )


def seed_sort(
    work: Workcell, board: Board, times: MoveTimes, empty_slots: Iterable[str] | None = None
) -> SortResult:
    """The report's sort (:func:`~scara_traj.tasks.sort_jobs_seed`) as a :class:`SortResult`
    (status ``seed``), its cycle from ``times``.

    Raises:
        InvalidMoveError: for inconsistent slots or a move missing from ``times``.
    """
    slots = require_empty_slots(board, empty_slots)
    return sort_result(sort_jobs_seed(work, board, slots), times, "seed", 0.0)


def seed_sort_time(
    work: Workcell, board: Board, times: MoveTimes, empty_slots: Iterable[str] | None = None
) -> float:
    """Cycle time of the report's sort order from ``times`` [s] (see :func:`seed_sort`)."""
    return seed_sort(work, board, times, empty_slots).cycle_s
