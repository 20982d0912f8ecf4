"""The sort MILP against its exact DP reference, the seed order, time_plan, and the game slots."""

from __future__ import annotations

import itertools
import json
import math
import pickle
import random

import pytest

from scara_traj import sequencing as sq
from scara_traj import tasks
from scara_traj.cell import Workcell
from scara_traj.config.cell import circle_name, slot_name
from scara_traj.errors import InfeasibleError, InvalidMoveError, ParameterError
from scara_traj.game import Board, replay
from scara_traj.game_search import all_games, terminal_boards
from scara_traj.planner import make_leg, plan_jobs, station_of
from scara_traj.tasks import Job
from scara_traj.timing import LegCache, time_plan
from scara_traj.validation import limit_set

METHOD = "seed"  # the fastest to tabulate; the optimisation is the same for every method
ALL_SLOTS = tuple(slot_name(p, k) for p in (1, 2) for k in range(1, 6))
PER_SIZE = 10


def _sample_boards() -> list[Board]:
    """A seeded sample of terminal boards, PER_SIZE of each pawn count 5 … 9."""
    rng = random.Random(20240505)
    by_count: dict[int, list[Board]] = {}
    for b in terminal_boards():
        by_count.setdefault(9 - b.count(0), []).append(b)
    assert sorted(by_count) == [5, 6, 7, 8, 9]
    return [b for n in sorted(by_count) for b in rng.sample(by_count[n], PER_SIZE)]


BOARDS = _sample_boards()
QUICK_BOARDS = [
    pytest.param(b, id=str(b), marks=() if i % PER_SIZE == 0 else pytest.mark.slow)
    for i, b in enumerate(BOARDS)
]
"""The sample, one board of each pawn count in the quick set (the rest `slow`)."""


@pytest.fixture(scope="module")
def cache(work: Workcell) -> LegCache:
    return LegCache(work, METHOD, limit_set(work))


@pytest.fixture(scope="module")
def times(cache: LegCache) -> sq.MoveTimes:
    """Every candidate move of any sort from the cell's start: 9 circles × 10 slots."""
    return sq.move_times(cache, cache.work.cell.start, range(1, 10), ALL_SLOTS)


def _plan_duration(work, cache, jobs, start=None) -> float:
    traj = time_plan(plan_jobs(work, jobs, start), work, METHOD, cache.limits, cache)
    return traj.duration_s


# -------------------------------------------------------------------------- move times


def test_move_times_lists_every_candidate_move(work, cache, times):
    moves = times.moves()
    assert len(moves) == 9 + 10 * 9 + 9 * 10 + 10
    assert all(set(m) == {"from", "to", "carrying", "kind", "time_s"} for m in moves)
    assert all(m["time_s"] > 0 for m in moves)
    kinds = {k: [m for m in moves if m["kind"] == k] for k in ("approach", "empty", "carry")}
    assert all(m["from"] == "start" and not m["carrying"] for m in kinds["approach"])
    assert all(m["carrying"] for m in kinds["carry"])
    assert not any(m["carrying"] for m in kinds["empty"])
    # entries are the real leg durations of the timing method
    s, c = station_of(work, "s2,4"), station_of(work, "c7")
    leg = make_leg(s, c, src_down=True, dst_down=True, carrying=False)
    assert times.slot_to_circle["s2,4"][7] == cache.leg_duration(leg)
    leg = make_leg(c, s, src_down=True, dst_down=True, carrying=True)
    assert times.carry(7, "s2,4") == cache.leg_duration(leg)
    start = station_of(work, work.cell.start)
    leg = make_leg(start, c, src_down=False, dst_down=True, carrying=False)
    assert times.start_to_circle[7] == cache.leg_duration(leg)
    leg = make_leg(s, s, src_down=True, dst_down=False, carrying=False)
    assert times.depart["s2,4"] == cache.leg_duration(leg)
    assert times.dwell_s == work.cell.dwell_s
    assert times.circles == tuple(range(1, 10)) and times.slots == ALL_SLOTS


def test_sort_times_only_carries_to_the_owners_slots(work, cache):
    board = Board.parse("XOX.O.X..")
    t = sq.sort_times(work, board, cache)
    assert t.circles == (1, 2, 3, 5, 7)
    assert set(t.slots) == {"s1,1", "s1,2", "s1,3", "s2,1", "s2,2"}
    assert set(t.circle_to_slot[2]) == {"s2,1", "s2,2"}
    assert set(t.circle_to_slot[7]) == {"s1,1", "s1,2", "s1,3"}
    with pytest.raises(InvalidMoveError, match="no carrying move"):
        t.carry(2, "s1,1")
    with pytest.raises(InvalidMoveError, match="no empty move"):
        t.empty("s2,5", 2)


def test_move_times_is_immutable(times):
    with pytest.raises(TypeError):
        times.depart["s1,1"] = 0.0  # type: ignore[index]


def test_move_times_round_trip_through_plain_data_and_json(work, cache, times):
    plain = times.to_dict()
    assert sq.MoveTimes.from_dict(plain) == times
    assert sq.MoveTimes.from_dict(pickle.loads(pickle.dumps(plain))) == times
    # JSON turns the circle keys into strings; the floats come back bit for bit
    back = sq.MoveTimes.from_dict(json.loads(json.dumps(plain)))
    assert back == times and back.moves() == times.moves()
    assert back.circle_to_slot[7]["s2,4"] == times.carry(7, "s2,4")
    board = Board.parse("XOX.O.X..")
    small = sq.sort_times(work, board, cache)
    again = sq.MoveTimes.from_dict(json.loads(json.dumps(small.to_dict())))
    assert sq.dp_sort(board, again).cycle_s == sq.dp_sort(board, small).cycle_s
    # the plain copy is independent of the (read-only) matrix
    plain["depart"]["s1,1"] = 0.0
    assert times.depart["s1,1"] > 0.0


def test_move_times_from_bad_data(times):
    plain = times.to_dict()
    del plain["depart"]
    with pytest.raises(ParameterError, match="'depart'"):
        sq.MoveTimes.from_dict(plain)
    plain = times.to_dict()
    plain["start_to_circle"] = {"c1": 1.0}
    with pytest.raises(ParameterError, match="not a matrix of numbers"):
        sq.MoveTimes.from_dict(plain)


# -------------------------------------------------------------------------- MILP = DP


@pytest.mark.parametrize("board", QUICK_BOARDS)
def test_milp_equals_dp_and_beats_seed(work, cache, times, board):
    milp = sq.optimise_sort(work, board, cache, times=times)
    dp = sq.dp_sort(board, times)
    seed = sq.seed_sort_time(work, board, times)
    assert milp.status == "Optimal"
    assert milp.objective == pytest.approx(dp.cycle_s, abs=1e-6)
    assert milp.cycle_s == pytest.approx(dp.cycle_s, abs=1e-6)
    assert milp.cycle_s <= seed + 1e-9
    assert milp.gap is None or milp.gap <= 1e-6
    for res in (milp, dp):
        tasks.require_sort(work, board, res.jobs)
        assert res.order == tuple(int(j.pick[1:]) for j in res.jobs)
        assert res.slots == tuple(j.place for j in res.jobs)
        assert sorted(res.order) == [i + 1 for i, v in enumerate(board.cells) if v]
        assert res.start == work.cell.start


def test_milp_solves_fast(work, cache, times):
    solve = [sq.optimise_sort(work, b, cache, times=times).solve_s for b in BOARDS[::5]]
    assert sorted(solve)[len(solve) // 2] < 0.5


@pytest.mark.parametrize("text", ["....X....", "X...O....", "XO..X....", "XOX.O.X.."])
def test_small_and_unfinished_boards(work, cache, times, text):
    board = Board.parse(text)
    milp = sq.optimise_sort(work, board, cache, times=times)
    assert milp.cycle_s == pytest.approx(sq.dp_sort(board, times).cycle_s, abs=1e-6)
    tasks.require_sort(work, board, milp.jobs)


def test_empty_board_needs_no_move(work, cache, times):
    res = sq.optimise_sort(work, Board.empty(), cache, times=times)
    assert res.jobs == () and res.cycle_s == 0.0 and res.status == "empty"
    assert sq.dp_sort(Board.empty(), times).cycle_s == 0.0


@pytest.mark.parametrize("board", BOARDS[1::7], ids=str)
def test_positional_formulation_agrees(work, cache, times, board):
    flow = sq.optimise_sort(work, board, cache, times=times)
    pos = sq.optimise_sort(work, board, cache, times=times, formulation="positional")
    assert pos.objective == pytest.approx(flow.objective, abs=1e-6)
    assert pos.cycle_s == pytest.approx(flow.cycle_s, abs=1e-6)
    tasks.require_sort(work, board, pos.jobs)


@pytest.mark.parametrize("board", BOARDS[::12], ids=str)
def test_cbc_agrees_with_highs(work, cache, times, board):
    highs = sq.optimise_sort(work, board, cache, times=times, solver="highs")
    cbc = sq.optimise_sort(work, board, cache, times=times, solver="cbc")
    assert cbc.objective == pytest.approx(highs.objective, abs=1e-6)
    assert cbc.cycle_s == pytest.approx(highs.cycle_s, abs=1e-6)
    tasks.require_sort(work, board, cbc.jobs)


def test_other_empty_slots_and_start(work, cache):
    board = Board.parse("XXXOO....")
    empty = ("s1,2", "s1,4", "s1,5", "s2,3", "s2,5")
    milp = sq.optimise_sort(work, board, cache, start="s2,1", empty_slots=empty)
    t = sq.sort_times(work, board, cache, "s2,1", empty)
    assert t.start == "s2,1" and milp.start == "s2,1"
    assert milp.cycle_s == pytest.approx(sq.dp_sort(board, t, empty).cycle_s, abs=1e-6)
    assert set(milp.slots) == set(empty)
    tasks.require_sort(work, board, milp.jobs, empty)
    assert milp.cycle_s == pytest.approx(_plan_duration(work, cache, milp.jobs, "s2,1"), abs=1e-9)
    assert milp.cycle_s <= sq.seed_sort_time(work, board, t, empty) + 1e-9


# -------------------------------------------------------------------------- against time_plan


@pytest.mark.parametrize("board", BOARDS[2::10], ids=str)
def test_predicted_cycles_equal_time_plan(work, cache, times, board):
    milp = sq.optimise_sort(work, board, cache, times=times)
    assert milp.cycle_s == pytest.approx(_plan_duration(work, cache, milp.jobs), abs=1e-9)
    seed_jobs = tasks.sort_jobs_seed(work, board)
    seed = sq.seed_sort(work, board, times)
    assert seed.jobs == seed_jobs and seed.status == "seed"
    assert sq.seed_sort_time(work, board, times) == pytest.approx(
        _plan_duration(work, cache, seed_jobs), abs=1e-9
    )
    assert seed.order == tuple(sorted(milp.order))


def test_cycle_counts_dwells_and_depart(times):
    jobs = [Job("c1", "s1,1", 1), Job("c2", "s2,1", 2)]
    expected = (
        times.start_to_circle[1]
        + times.carry(1, "s1,1")
        + times.slot_to_circle["s1,1"][2]
        + times.carry(2, "s2,1")
        + times.depart["s2,1"]
        + 4 * times.dwell_s
    )
    assert times.cycle(jobs) == pytest.approx(expected, abs=1e-12)
    assert times.cycle([]) == 0.0


# -------------------------------------------------------------------------- errors


def test_bad_empty_slots(work, cache, times):
    board = Board.parse("XXXOO....")
    with pytest.raises(InvalidMoveError, match="player 1 has 3 pawn"):
        sq.optimise_sort(work, board, cache, empty_slots=["s1,1", "s1,2", "s2,1", "s2,2"])
    with pytest.raises(InvalidMoveError, match="not a storage slot"):
        sq.dp_sort(board, times, ["s1,1", "s1,2", "c3", "s2,1", "s2,2"])
    with pytest.raises(InvalidMoveError, match="listed twice"):
        sq.dp_sort(board, times, ["s1,1", "s1,1", "s1,2", "s2,1", "s2,2"])
    with pytest.raises(InvalidMoveError, match="collection"):
        sq.seed_sort(work, board, times, "s1,1")
    with pytest.raises(InvalidMoveError, match="unknown location"):
        sq.optimise_sort(work, board, cache, empty_slots=["s1,1", "s1,2", "s1,9", "s2,1", "s2,2"])


def test_default_empty_slots_are_the_seed_games(work):
    board = Board.parse("XXXOO....")
    expected = ("s1,1", "s1,2", "s1,3", "s2,1", "s2,2")
    assert tasks.default_empty_slots(board) == expected
    assert sq.require_empty_slots(board) == expected
    assert tasks.CellState.after_game(work, board).empty_slots() == expected
    # any order in, slot order out
    assert sq.require_empty_slots(board, reversed(expected)) == expected


def test_bad_board_solver_and_start(work, cache, times):
    with pytest.raises(InvalidMoveError, match="does not fit"):
        sq.optimise_sort(work, Board.parse("X" + "." * 15), cache)
    with pytest.raises(ParameterError, match="solver must be one of"):
        sq.optimise_sort(work, Board.parse("XO......."), cache, solver="gurobi")
    with pytest.raises(ParameterError, match="formulation must be one of"):
        sq.optimise_sort(work, Board.parse("XO......."), cache, formulation="mtz")
    with pytest.raises(InvalidMoveError, match="unknown location"):
        sq.optimise_sort(work, Board.parse("XO......."), cache, start="c12")
    with pytest.raises(ParameterError, match="start at"):
        sq.optimise_sort(work, Board.parse("XO......."), cache, start="s1,1", times=times)


def test_solver_failure_is_infeasible_error(work, cache, times, monkeypatch):
    import casadi

    def fail(self):
        raise RuntimeError("Error in Opti::solve [OptiNode] at .../casadi/core/optistack.cpp")

    monkeypatch.setattr(casadi.Opti, "solve", fail)
    with pytest.raises(InfeasibleError, match="sort MILP") as info:
        sq.optimise_sort(work, Board.parse("XXXOO...."), cache, times=times)
    assert isinstance(info.value.__cause__, RuntimeError)


def test_matrix_without_a_move(work, cache):
    small = sq.move_times(cache, "c5", [1, 2], ["s1,1", "s2,1"], {1: 1, 2: 2})
    assert sq.dp_sort(Board.parse("XO......."), small, ["s1,1", "s2,1"]).cycle_s > 0
    with pytest.raises(InvalidMoveError, match="no carrying move"):
        small.cycle([Job("c1", "s2,1", 1)])
    with pytest.raises(InvalidMoveError, match="no empty move"):
        sq.dp_sort(Board.parse("XO......."), small, ["s1,2", "s2,1"])
    with pytest.raises(InvalidMoveError, match="not a storage slot"):
        sq.move_times(cache, "c5", [1], ["c2"])
    with pytest.raises(InvalidMoveError, match="a sort job starts on a circle"):
        small.cycle([Job("s1,1", "s1,1", 1)])


# -------------------------------------------------------------------------- the game


def _transcripts() -> list[tuple[int, ...]]:
    games = list(itertools.islice(all_games(), 3))
    draw = next(m for m in all_games() if len(m) == 9 and replay(m).is_draw)
    return [*games, draw, (5, 1, 9, 3, 7)]


@pytest.mark.parametrize("moves", _transcripts(), ids=str)
def test_game_slots_beat_the_seed_policy(work, cache, moves):
    res = sq.optimise_game_slots(work, moves, cache)
    assert res.cycle_s <= res.seed_cycle_s + 1e-12
    jobs = tasks.game_jobs(work, moves)
    assert res.seed_slots == tuple(j.pick for j in jobs)
    assert res.seed_cycle_s == pytest.approx(_plan_duration(work, cache, jobs), abs=1e-9)
    assert res.cycle_s == pytest.approx(_plan_duration(work, cache, res.jobs), abs=1e-9)
    assert res.cycle_s == pytest.approx(sq.game_cycle_time(work, moves, res.slots, cache), abs=1e-9)
    # each player's slots are distinct and the player's own
    for k, (s, job) in enumerate(zip(res.slots, res.jobs, strict=True)):
        assert s.startswith(f"s{1 + k % 2},") and job.place == circle_name(moves[k])
    assert len(set(res.slots)) == len(moves)
    # the slots plug into tasks as a slot policy
    assert tasks.game_with_jobs(work, moves, res.policy()).jobs == res.jobs


def test_game_slots_are_optimal_by_brute_force(work, cache):
    moves = (5, 1, 9, 3)
    res = sq.optimise_game_slots(work, moves, cache)
    p1 = [slot_name(1, k) for k in range(1, 6)]
    p2 = [slot_name(2, k) for k in range(1, 6)]
    best = math.inf
    for a, b in itertools.product(itertools.permutations(p1, 2), itertools.permutations(p2, 2)):
        slots = (a[0], b[0], a[1], b[1])
        best = min(best, sq.game_cycle_time(work, moves, slots, cache))
    assert res.cycle_s == pytest.approx(best, abs=1e-12)


def test_game_slot_errors(work, cache):
    with pytest.raises(InvalidMoveError, match="already taken"):
        sq.optimise_game_slots(work, (5, 5), cache)
    with pytest.raises(InvalidMoveError, match="2 moves but 1 slots"):
        sq.game_slot_jobs((5, 1), ("s1,1",))
    empty = sq.optimise_game_slots(work, (), cache)
    assert empty.slots == () and empty.cycle_s == 0.0
    policy = sq.optimise_game_slots(work, (5, 1), cache).policy()
    with pytest.raises(InvalidMoveError, match="no slot was planned"):
        policy.choose(("s1,1",), "c9", 1, None)


# -------------------------------------------------------------------------- the package


def test_package_exports_and_stays_light():
    import subprocess
    import sys

    for name in sq.__all__:
        obj = getattr(sq, name)
        assert obj is not None, name
        if callable(obj):
            assert obj.__module__.startswith("scara_traj.sequencing."), name
    code = "import sys, scara_traj.sequencing; print('casadi' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
