"""Tests of the robot's jobs: game placements, slot policies, the seed sort and its checker."""

from __future__ import annotations

import dataclasses
import random
from dataclasses import replace

import pytest

from scara_traj.cell import Workcell
from scara_traj.errors import InvalidMoveError, ParameterError, ScaraTrajError, UnreachableError
from scara_traj.game import Board, replay
from scara_traj.game_search import terminal_boards
from scara_traj.tasks import (
    SEED_POLICY,
    SLOT_POLICIES,
    CellState,
    Job,
    SlotPolicy,
    game_jobs,
    game_with_jobs,
    place_job,
    require_sort,
    resolve_policy,
    sort_jobs_seed,
)

WIN_X = (5, 1, 9, 3, 7, 4, 8)  # X completes 7-8-9 with the seventh move
DRAW = (1, 2, 3, 5, 4, 6, 8, 7, 9)


def simulate(cell, board: Board, empty: set[str], jobs) -> dict[str, int]:
    """Plays jobs on a plain dict (location → owner), independently of CellState."""
    where = {f"c{i + 1}": owner for i, owner in enumerate(board.cells) if owner}
    for p in (1, 2):
        for k in range(1, cell.slots_per_player + 1):
            if f"s{p},{k}" not in empty:
                where[f"s{p},{k}"] = p
    for job in jobs:
        assert where.pop(job.pick) == job.player
        assert job.place not in where
        where[job.place] = job.player
    return where


def full_storage(cell) -> dict[str, int]:
    return {f"s{p},{k}": p for p in (1, 2) for k in range(1, cell.slots_per_player + 1)}


# --------------------------------------------------------------------------- Job and state


def test_job_is_a_frozen_triple():
    job = Job("s1,1", "c5", 1)
    assert [f.name for f in dataclasses.fields(Job)] == ["pick", "place", "player"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        job.pick = "s1,2"  # type: ignore[misc]


def test_start_state_is_full_storage_and_empty_grid(work, cell):
    state = CellState.start(work)
    assert state == CellState.start(cell)
    assert state.grid == (0,) * 9 and state.size == 3 and state.slots_per_player == 5
    assert state.full_slots(1) == tuple(f"s1,{k}" for k in range(1, 6))
    assert state.full_slots(2) == tuple(f"s2,{k}" for k in range(1, 6))
    assert state.empty_slots() == ()
    assert state.is_sorted and state.to_play == 1
    assert state.owner("s2,3") == 2 and state.owner("c5") == 0


def test_state_apply_moves_one_pawn(cell):
    state = CellState.start(cell)
    after = state.apply(Job("s1,2", "c5", 1))
    assert after.grid[4] == 1 and after.owner("s1,2") == 0
    assert after.empty_slots() == ("s1,2",) and after.to_play == 2
    assert state.owner("s1,2") == 1  # unchanged


@pytest.mark.parametrize(
    ("job", "match"),
    [
        (Job("s1,1", "c5", 2), "holds a pawn of player 1, not of player 2"),
        (Job("c1", "c5", 1), "c1 holds no pawn"),
        (Job("s1,1", "s1,2", 1), "s1,2 is already full"),
        (Job("s1,9", "c5", 1), "unknown location 's1,9'"),
        (Job("s1,1", "c10", 1), "unknown location 'c10'"),
        (Job("s3,1", "c1", 1), "unknown location 's3,1'"),
        (Job("x", "c1", 1), "unknown location 'x'"),
    ],
)
def test_state_apply_rejects_impossible_jobs(cell, job, match):
    with pytest.raises(InvalidMoveError, match=match):
        CellState.start(cell).apply(job)


def test_state_rejects_a_pawn_on_the_other_players_slot(cell):
    state = CellState.start(cell).apply(Job("s1,1", "c5", 1))
    with pytest.raises(InvalidMoveError, match="s1,1 is a slot of player 1, the pawn belongs"):
        state.apply(Job("s2,1", "s1,1", 2))


@pytest.mark.parametrize(
    ("grid", "slots", "match"),
    [
        ((0,) * 8, ((True,) * 5, (True,) * 5), "not square"),
        ((), ((True,) * 5, (True,) * 5), "non-empty"),
        ((3,) + (0,) * 8, ((True,) * 5, (True,) * 5), "circle c1 must be 0, 1 or 2"),
        ((0,) * 9, ((True,) * 5, (True,) * 4), "as many slots"),
        ((0,) * 9, ((True,) * 5,), "pair of tuples"),
        ((1,) + (0,) * 8, ((True,) * 5, (True,) * 5), "player 1 has 1 pawn"),
        ((0,) * 9, ((False,) + (True,) * 4, (True,) * 5), r"0 pawn\(s\) on the grid but 1 empty"),
    ],
)
def test_state_validation(grid, slots, match):
    with pytest.raises(InvalidMoveError, match=match):
        CellState(grid, slots)


def test_after_game_default_and_explicit_slots(cell):
    board = replay(WIN_X).final
    state = CellState.after_game(cell, board)
    assert state.grid == board.cells
    assert state.empty_slots() == ("s1,1", "s1,2", "s1,3", "s1,4", "s2,1", "s2,2", "s2,3")
    empty = {"s1,5", "s1,2", "s1,3", "s1,4", "s2,1", "s2,4", "s2,5"}
    explicit = CellState.after_game(cell, board, empty)
    assert explicit.empty_slots(1) == ("s1,2", "s1,3", "s1,4", "s1,5")
    assert explicit.empty_slots(2) == ("s2,1", "s2,4", "s2,5")


@pytest.mark.parametrize(
    ("empty", "match"),
    [
        ({"s1,1", "s1,2", "s1,3", "s2,1", "s2,2", "s2,3"}, "player 1 has 4 pawn"),
        ({"s1,1", "s1,2", "s1,3", "s1,6", "s2,1", "s2,2", "s2,3"}, "'s1,6' is not a storage slot"),
        ({"c1"}, "'c1' is not a storage slot"),
        ("s1,1", "not the string"),
    ],
)
def test_after_game_rejects_slots_that_do_not_fit(cell, empty, match):
    with pytest.raises(InvalidMoveError, match=match):
        CellState.after_game(cell, replay(WIN_X).final, empty)


def test_after_game_rejects_a_board_of_another_size(cell):
    with pytest.raises(InvalidMoveError, match="4x4 board does not fit the 3x3 grid"):
        CellState.after_game(cell, Board.empty(4))


def test_after_game_rejects_a_board_too_big_for_the_storage(cell):
    small = replace(cell, slots_per_player=3)
    with pytest.raises(InvalidMoveError, match="player 1 has 4 pawns on the board but only 3"):
        CellState.after_game(small, replay(WIN_X).final)


# --------------------------------------------------------------------------- game jobs


def test_game_jobs_of_the_report_transcript(work):
    assert game_jobs(work, [5, 1, 9, 3, 7]) == (
        Job("s1,1", "c5", 1),
        Job("s2,1", "c1", 2),
        Job("s1,2", "c9", 1),
        Job("s2,2", "c3", 2),
        Job("s1,3", "c7", 1),
    )


def test_game_jobs_accept_a_cell_and_a_policy_object(work, cell):
    assert game_jobs(cell, WIN_X) == game_jobs(work, WIN_X, SEED_POLICY) == game_jobs(work, WIN_X)


def test_plan_game_final_state(cell):
    plan = game_with_jobs(cell, DRAW)
    assert plan.game.is_draw and len(plan.jobs) == 9
    assert plan.state.grid == plan.game.final.cells
    assert plan.state.full_slots(1) == () and plan.state.full_slots(2) == ("s2,5",)
    assert plan.state == CellState.after_game(cell, plan.game.final)
    assert [job.place for job in plan.jobs] == [f"c{m}" for m in DRAW]
    assert [job.player for job in plan.jobs] == [1, 2] * 4 + [1]


def test_game_jobs_of_an_empty_transcript(cell):
    assert game_jobs(cell, []) == ()


@pytest.mark.parametrize(
    ("moves", "match"),
    [
        ((5, 5), "move 2: circle 5 is already taken"),
        ((5, 10), "move 2: circle 10 is outside 1-9"),
        ((1, 4, 2, 5, 3, 6), "move 6: the game was already won"),
    ],
)
def test_game_jobs_reject_illegal_moves(cell, moves, match):
    with pytest.raises(InvalidMoveError, match=match):
        game_jobs(cell, moves)


def test_game_jobs_with_too_small_a_storage(cell):
    with pytest.raises(InvalidMoveError, match="player 1 has no pawn left in storage for c8"):
        game_jobs(replace(cell, slots_per_player=3), WIN_X)


@dataclasses.dataclass(frozen=True)
class LastSlotPolicy:
    """Takes pawns from the far end of the storage row (a stand-in for an optimised policy)."""

    name: str = "last"

    def choose(self, full_slots, circle, player, state):
        return full_slots[-1]


@dataclasses.dataclass(frozen=True)
class RecordingPolicy:
    name: str = "recording"
    calls: list = dataclasses.field(default_factory=list)

    def choose(self, full_slots, circle, player, state):
        self.calls.append((full_slots, circle, player, state))
        return full_slots[0]


def test_a_policy_object_plugs_in(cell):
    plan = game_with_jobs(cell, WIN_X, LastSlotPolicy())
    assert [job.pick for job in plan.jobs] == [
        "s1,5", "s2,5", "s1,4", "s2,4", "s1,3", "s2,3", "s1,2",
    ]  # fmt: skip
    assert plan.state.empty_slots() == ("s1,2", "s1,3", "s1,4", "s1,5", "s2,3", "s2,4", "s2,5")
    sort = sort_jobs_seed(cell, plan.game.final, plan.state.empty_slots())
    assert [job.place for job in sort] == ["s2,3", "s2,4", "s2,5", "s1,2", "s1,3", "s1,4", "s1,5"]
    assert require_sort(cell, plan.game.final, sort, plan.state.empty_slots()).is_sorted
    assert isinstance(LastSlotPolicy(), SlotPolicy)


def test_a_policy_sees_the_slots_the_circle_the_player_and_the_state(cell):
    policy = RecordingPolicy()
    game_jobs(cell, [5, 1], policy)
    (full1, c1, p1, s1), (full2, c2, p2, s2) = policy.calls
    assert (full1, c1, p1, s1) == (
        tuple(f"s1,{k}" for k in range(1, 6)),
        "c5",
        1,
        CellState.start(cell),
    )
    assert (full2, c2, p2) == (tuple(f"s2,{k}" for k in range(1, 6)), "c1", 2)
    assert s2.grid[4] == 1 and s2.empty_slots() == ("s1,1",)


def test_a_policy_choosing_an_empty_slot_is_an_error(cell):
    @dataclasses.dataclass(frozen=True)
    class Bad:
        name: str = "bad"

        def choose(self, full_slots, circle, player, state):
            return "s1,1"

    with pytest.raises(InvalidMoveError, match="slot policy 'bad' chose 's1,1' for c1, not one"):
        game_jobs(cell, [5, 1], Bad())


def test_unknown_policy(cell):
    with pytest.raises(ParameterError, match=r"slot policy must be one of seed \(got 'optimal'\)"):
        game_jobs(cell, WIN_X, "optimal")
    with pytest.raises(ScaraTrajError, match="needs a name and a choose"):
        resolve_policy(42)  # type: ignore[arg-type]
    assert resolve_policy("seed") is SEED_POLICY
    with pytest.raises(TypeError):
        SLOT_POLICIES["other"] = SEED_POLICY  # type: ignore[index]


def test_place_job_one_move_at_a_time(cell):
    state = CellState.start(cell)
    job, state = place_job(state, 5)
    assert job == Job("s1,1", "c5", 1)
    job, state = place_job(state, 1, "seed")
    assert job == Job("s2,1", "c1", 2)
    with pytest.raises(InvalidMoveError, match="c5 is already full"):
        place_job(state, 5)


# --------------------------------------------------------------------------- seed sort


def test_seed_sort_of_a_won_game(work, cell):
    board = replay(WIN_X).final
    jobs = sort_jobs_seed(work, board)
    assert jobs == (
        Job("c1", "s2,1", 2),
        Job("c3", "s2,2", 2),
        Job("c4", "s2,3", 2),
        Job("c5", "s1,1", 1),
        Job("c7", "s1,2", 1),
        Job("c8", "s1,3", 1),
        Job("c9", "s1,4", 1),
    )
    picks = [int(job.pick[1:]) for job in jobs]
    assert picks == sorted(picks)
    for player in (1, 2):
        slots = [int(job.place.split(",")[1]) for job in jobs if job.player == player]
        assert slots == list(range(1, len(slots) + 1))
    empty = set(CellState.after_game(cell, board).empty_slots())
    assert simulate(cell, board, empty, jobs) == full_storage(cell)


def test_seed_sort_with_explicit_empty_slots(cell):
    board = replay(WIN_X).final
    empty = {"s1,2", "s1,3", "s1,4", "s1,5", "s2,1", "s2,3", "s2,5"}
    jobs = sort_jobs_seed(cell, board, empty)
    assert [job.place for job in jobs] == ["s2,1", "s2,3", "s2,5", "s1,2", "s1,3", "s1,4", "s1,5"]
    assert simulate(cell, board, empty, jobs) == full_storage(cell)


def test_seed_sort_of_an_empty_board_is_empty(cell):
    assert sort_jobs_seed(cell, Board.empty()) == ()
    assert require_sort(cell, Board.empty(), []).is_sorted


def test_seed_sort_is_feasible_for_every_terminal_board(cell):
    boards = terminal_boards()
    assert len(boards) == 958
    rng = random.Random(958)
    for board in boards:
        jobs = sort_jobs_seed(cell, board)
        assert len(jobs) == 9 - board.count(0)
        final = require_sort(cell, board, jobs)
        assert final.is_sorted and final.empty_slots() == ()
        empty = set(CellState.after_game(cell, board).empty_slots())
        assert simulate(cell, board, empty, jobs) == full_storage(cell)
        # any empty slots that fit the counts work too
        other = {f"s{p},{k}" for p in (1, 2) for k in rng.sample(range(1, 6), board.count(p))}
        jobs = sort_jobs_seed(cell, board, other)
        assert require_sort(cell, board, jobs, other).is_sorted
        assert simulate(cell, board, other, jobs) == full_storage(cell)


# --------------------------------------------------------------------------- require_sort


@pytest.fixture
def won():
    return replay(WIN_X).final


def test_check_sort_accepts_another_order(cell, won):
    jobs = list(reversed(sort_jobs_seed(cell, won)))
    assert require_sort(cell, won, jobs).is_sorted


@pytest.mark.parametrize(
    ("change", "match"),
    [
        # wrong owner's slot: player 2's pawn on player 1's (empty) slot
        (lambda j: [Job("c1", "s1,1", 2)] + j[1:], "s1,1 is a slot of player 1, the pawn belongs"),
        # occupied slot
        (lambda j: [Job("c1", "s2,5", 2)] + j[1:], "sort job 1 .*: s2,5 is already full"),
        # a circle left
        (lambda j: j[:-1], r"leaves 1 pawn\(s\) on the grid: c9 \(player 1\)"),
        # a circle twice
        (lambda j: j[:1] + [Job("c1", "s2,2", 2)] + j[1:], "circle c1 was already cleared by"),
        # the wrong player named
        (lambda j: [Job("c1", "s1,1", 1)] + j[1:], "c1 holds a pawn of player 2, not of player 1"),
        # an empty circle
        (lambda j: [Job("c2", "s1,1", 1)] + j, "c2 holds no pawn"),
        # a pick from storage, a place on the grid
        (lambda j: [Job("s2,5", "s2,1", 2)] + j, "s2,5 is not a circle of the grid"),
        (lambda j: [Job("c1", "c2", 2)] + j, "c2 is not a storage slot"),
        (lambda j: [Job("c1", "s9,1", 2)] + j, "unknown location 's9,1'"),
        (lambda j: [Job("c99", "s2,1", 2)] + j, "unknown location 'c99'"),
    ],
)
def test_check_sort_catches_each_broken_rule(cell, won, change, match):
    jobs = change(list(sort_jobs_seed(cell, won)))
    with pytest.raises(InvalidMoveError, match=match):
        require_sort(cell, won, jobs)


def test_check_sort_names_the_job(cell, won):
    jobs = list(sort_jobs_seed(cell, won))
    assert jobs[3] == Job("c5", "s1,1", 1)
    jobs.append(Job("c5", "s1,1", 1))
    with pytest.raises(
        InvalidMoveError,
        match=r"^sort job 8 \(c5 → s1,1 \(player 1\)\): circle c5 was already cleared by "
        r"sort job 4$",
    ):
        require_sort(cell, won, jobs)


# --------------------------------------------------------------------------- other grids


def test_a_4x4_cell(robot, cell):
    big = replace(cell, grid_size=4, slots_per_player=8)
    try:
        Workcell.build(robot, big)
    except UnreachableError:
        pass  # the default base cannot reach the far slots; the jobs need no IK
    moves = (1, 2, 6, 3, 11, 4, 16)  # X completes the diagonal 1-6-11-16
    plan = game_with_jobs(big, moves)
    assert plan.game.winner == 1
    assert plan.jobs == (
        Job("s1,1", "c1", 1),
        Job("s2,1", "c2", 2),
        Job("s1,2", "c6", 1),
        Job("s2,2", "c3", 2),
        Job("s1,3", "c11", 1),
        Job("s2,3", "c4", 2),
        Job("s1,4", "c16", 1),
    )
    sort = sort_jobs_seed(big, plan.game.final)
    assert [job.pick for job in sort] == ["c1", "c2", "c3", "c4", "c6", "c11", "c16"]
    assert require_sort(big, plan.game.final, sort).is_sorted
    with pytest.raises(InvalidMoveError, match="circle 17 is outside 1-16"):
        game_jobs(big, (17,))


def test_a_full_4x4_game_uses_every_slot(cell):
    big = replace(cell, grid_size=4, slots_per_player=8)
    # a drawn 4x4 game (no row, column or diagonal), rows: XXOO / OOXX / XXOO / OOXX
    # X: 1 2 7 8 9 10 15 16, O: 3 4 5 6 11 12 13 14
    xs, os_ = (1, 2, 7, 8, 9, 10, 15, 16), (3, 4, 5, 6, 11, 12, 13, 14)
    moves = [m for pair in zip(xs, os_, strict=True) for m in pair]
    plan = game_with_jobs(big, moves)
    assert plan.game.is_draw
    assert plan.state.full_slots(1) == plan.state.full_slots(2) == ()
    sort = sort_jobs_seed(big, plan.game.final)
    assert len(sort) == 16
    assert require_sort(big, plan.game.final, sort).is_sorted
    assert simulate(big, plan.game.final, set(plan.state.empty_slots()), sort) == full_storage(big)


def test_a_5x5_cell(cell):
    five = replace(cell, grid_size=5, slots_per_player=13)
    plan = game_with_jobs(five, [13, 1, 7])
    assert plan.jobs[-1] == Job("s1,2", "c7", 1)
    assert plan.state.to_play == 2
    assert sort_jobs_seed(five, plan.game.final)[0] == Job("c1", "s2,1", 2)
