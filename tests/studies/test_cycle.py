"""A game and its sort, planned and timed end to end (scara_traj.cycle)."""

from __future__ import annotations

import numpy as np
import pytest
from independent import assert_valid

from scara_traj.cycle import ORDERS, POLICIES, plan_cycle, time_cycle
from scara_traj.errors import InvalidMoveError, ParameterError, ScaraTrajError
from scara_traj.tasks import SLOT_POLICIES
from scara_traj.timing import LegCache
from scara_traj.validation import limit_set

SHORT = (5, 1, 9, 3, 7)
DRAW = (5, 1, 9, 3, 2, 8, 4, 6, 7)
METHODS = ("seed", "ruckig")
CASES = [(m, mv) for mv in (SHORT, DRAW) for m in METHODS]
IDS = [f"{m}-{len(mv)}moves" for m, mv in CASES]


@pytest.fixture(scope="module")
def limits(work):
    return limit_set(work)


@pytest.fixture(scope="module")
def cycles(work, limits):
    """Each (method, moves) cycle timed once for the whole module."""
    cache: dict = {}

    def get(method: str, moves: tuple[int, ...]):
        key = (method, moves)
        if key not in cache:
            cache[key] = time_cycle(work, moves, method, limits)
        return cache[key]

    return get


@pytest.mark.parametrize(("method", "moves"), CASES, ids=IDS)
def test_game_and_sort_valid(cycles, work, limits, method, moves):
    c = cycles(method, moves)
    assert c.sort is not None
    assert c.game.method == c.sort.method == method
    assert_valid(c.part("both"), work, limits)
    assert len(c.plan.game_jobs) == len(moves)
    assert [j.place for j in c.plan.game_jobs] == [f"c{m}" for m in moves]


@pytest.mark.parametrize(("method", "moves"), CASES, ids=IDS)
def test_game_starts_at_start_pose_and_sort_where_game_ends(cycles, work, method, moves):
    c = cycles(method, moves)
    s0 = c.game.sample([0.0])
    np.testing.assert_allclose(s0.q[0], work.q_start, atol=1e-12)
    np.testing.assert_allclose(s0.qd[0], 0.0, atol=1e-12)
    g_end = c.game.sample([c.game_s])
    s_start = c.sort.sample([0.0])
    np.testing.assert_allclose(s_start.q[0], g_end.q[0], atol=1e-9)
    # The game ends after the final depart above the last circle played.
    np.testing.assert_allclose(g_end.q[0], work.q_clear[f"c{moves[-1]}"], atol=1e-9)
    both = c.part("both")
    tj = c.game_s
    around = both.sample([tj - 1e-6, tj, tj + 1e-6])
    assert np.max(np.abs(around.q - g_end.q[0])) < 1e-6
    assert np.max(np.abs(around.qd)) < 1e-3
    assert not around.magnet.any()


@pytest.mark.parametrize(("method", "moves"), CASES, ids=IDS)
def test_sort_refills_every_slot(cycles, work, method, moves):
    c = cycles(method, moves)
    pawns = sum(ch != "." for ch in c.plan.board)
    assert pawns == len(moves)
    assert len(c.plan.sort_jobs) == pawns
    slots = {loc for p in (1, 2) for loc in (s.name for s in work.slots(p))}
    game_picks = [e.location for e in c.game.events if e.kind == "magnet_on"]
    sort_offs = [e.location for e in c.sort.events if e.kind == "magnet_off"]
    sort_ons = [e.location for e in c.sort.events if e.kind == "magnet_on"]
    # The sort puts one pawn in a slot per pawn on the board, into exactly the emptied slots.
    assert sum(loc in slots for loc in sort_offs) == pawns
    assert len(sort_offs) == pawns
    assert sorted(sort_offs) == sorted(game_picks)
    assert len(set(sort_offs)) == pawns
    # ... taking each pawn off its circle once.
    occupied = {f"c{i}" for i, ch in enumerate(c.plan.board, 1) if ch != "."}
    assert sorted(sort_ons) == sorted(occupied)
    # Each pawn goes back to its owner's storage row (player 1 moves first).
    owner = {f"c{m}": 1 + i % 2 for i, m in enumerate(moves)}
    for job in c.plan.sort_jobs:
        assert job.place.startswith(f"s{owner[job.pick]},")


@pytest.mark.parametrize(("method", "moves"), CASES, ids=IDS)
def test_both_is_game_then_sort(cycles, method, moves):
    c = cycles(method, moves)
    both = c.part("both")
    assert c.part("game") is c.game
    assert c.part("sort") is c.sort
    assert both.duration_s == pytest.approx(c.game_s + c.sort_s, rel=1e-12)
    assert c.game_s > 0 and c.sort_s > 0
    assert len(both.events) == len(c.game.events) + len(c.sort.events) == 4 * len(moves)
    shifted = [e.time_s - c.game_s for e in both.events[len(c.game.events) :]]
    np.testing.assert_allclose(shifted, [e.time_s for e in c.sort.events], atol=1e-9)


def test_seed_plan_does_not_depend_on_method(cycles):
    """With the seed policy and order, the jobs are the same whatever the timing method."""
    for moves in (SHORT, DRAW):
        seed, ruck = cycles("seed", moves), cycles("ruckig", moves)
        assert seed.plan.board == ruck.plan.board
        assert seed.plan.game_jobs == ruck.plan.game_jobs
        assert seed.plan.sort_jobs == ruck.plan.sort_jobs


@pytest.mark.slow
def test_optimal_not_slower_than_seed_toppra_draw(work, limits):
    cache = LegCache(work, "toppra", limits)
    seed = time_cycle(work, DRAW, "toppra", limits, "seed", "seed", cache)
    opt = time_cycle(work, DRAW, "toppra", limits, "optimal", "optimal", cache)
    sort_only = time_cycle(work, DRAW, "toppra", limits, "seed", "optimal", cache)
    tol = 1e-9
    assert opt.game_s + opt.sort_s <= seed.game_s + seed.sort_s + tol
    assert opt.game_s <= seed.game_s + tol
    assert sort_only.game_s == pytest.approx(seed.game_s, rel=1e-12)
    assert sort_only.sort_s <= seed.sort_s + tol
    assert_valid(opt.part("both"), work, limits)
    # Optimal choices still place each move's pawn of the right player on the right circle.
    assert [j.place for j in opt.plan.game_jobs] == [f"c{m}" for m in DRAW]
    for i, job in enumerate(opt.plan.game_jobs):
        assert job.pick.startswith(f"s{1 + i % 2},")
    assert len({j.pick for j in opt.plan.game_jobs}) == len(DRAW)


def test_unknown_part_raises(cycles):
    c = cycles("seed", SHORT)
    for bad in ("all", "", "Game"):
        with pytest.raises(ParameterError, match="part must be one of game, sort, both") as err:
            c.part(bad)
        assert err.value.value == bad and err.value.choices == ("game", "sort", "both")


def test_unknown_order_raises(work, limits):
    with pytest.raises(ParameterError, match="sort order"):
        time_cycle(work, SHORT, "seed", limits, order="random")
    with pytest.raises(ParameterError, match="sort order") as err:
        plan_cycle(work, SHORT, LegCache(work, "seed", limits), order="best")
    assert err.value.choices == ORDERS


def test_unknown_policy_is_a_parameter_error(work, limits):
    with pytest.raises(ParameterError, match="slot policy") as err:
        time_cycle(work, SHORT, "seed", limits, policy="random")
    assert isinstance(err.value, ScaraTrajError)
    assert not isinstance(err.value, InvalidMoveError)
    assert err.value.choices == POLICIES


def test_policies_are_the_slot_policies_and_optimal():
    """The policy check uses the slot policies of tasks (plus ``optimal``), not the orders."""
    assert POLICIES == (*SLOT_POLICIES, "optimal")
    assert set(SLOT_POLICIES) <= set(POLICIES)


def test_unknown_method_is_a_parameter_error(work, limits):
    with pytest.raises(ParameterError, match="timing method must be one of seed, seed-scurve"):
        time_cycle(work, SHORT, "fast", limits)


def test_illegal_transcript_raises(work, limits):
    with pytest.raises(InvalidMoveError):
        time_cycle(work, (5, 5), "seed", limits)


def test_empty_transcript_has_no_sort(work, limits):
    c = time_cycle(work, (), "seed", limits)
    assert c.sort is None
    assert c.plan.sort_jobs == ()
    assert c.plan.board == "." * 9
    assert c.sort_s == 0.0
    assert c.game_s == 0.0
    with pytest.raises(InvalidMoveError):
        c.part("sort")
    with pytest.raises(InvalidMoveError):
        c.part("both")
    np.testing.assert_allclose(c.part("game").sample([0.0]).q[0], work.q_start, atol=1e-12)
