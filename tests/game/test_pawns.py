"""Pawns followed through a timed cycle's magnet events, and CellState.pawns."""

from __future__ import annotations

import pytest

from scara_traj.cycle import time_cycle
from scara_traj.errors import InvalidMoveError
from scara_traj.game import Board
from scara_traj.pawns import PawnTrack, pawn_tracks, pawns_after
from scara_traj.tasks import CellState, game_with_jobs
from scara_traj.validation import limit_set

MOVES = [5, 1, 9, 3, 7]


@pytest.fixture(scope="module")
def timed(work):
    return time_cycle(work, MOVES, "seed", limit_set(work))


@pytest.fixture(scope="module")
def start(work):
    return CellState.start(work).pawns()


def test_start_pawns_fill_every_storage_slot(work, start):
    slots = {loc.name: loc.player for p in (1, 2) for loc in work.slots(p)}
    assert start == slots
    assert list(start)[0] == "s1,1"


def test_cell_state_pawns_after_a_game_are_its_board_and_full_slots(work):
    board = Board.parse("XO.X.O...", 3)
    state = CellState.after_game(work, board, ["s1,2", "s1,4", "s2,1", "s2,3"])
    pawns = state.pawns()
    assert {k: v for k, v in pawns.items() if k.startswith("c")} == {
        "c1": 1,
        "c2": 2,
        "c4": 1,
        "c6": 2,
    }
    assert "s1,2" not in pawns and "s2,3" not in pawns
    assert sum(1 for v in pawns.values() if v == 1) == sum(1 for v in pawns.values() if v == 2) == 5


def test_pawns_after_the_game_stand_where_the_board_says(work, timed, start):
    after = pawns_after(timed.game, start)
    assert after == game_with_jobs(work, MOVES).state.pawns()
    on_grid = {k: v for k, v in after.items() if k.startswith("c")}
    board = timed.plan.board
    assert on_grid == {f"c{i + 1}": "XO".index(ch) + 1 for i, ch in enumerate(board) if ch != "."}
    assert len(after) == len(start)  # no pawn lost or doubled


def test_the_sort_refills_storage(timed, start):
    assert pawns_after(timed.part("both"), start) == start
    game_end = pawns_after(timed.game, start)
    assert pawns_after(timed.sort, game_end) == start


def test_a_track_follows_one_pawn_through_its_carries(timed, start):
    tracks = pawn_tracks(timed.part("both"), start)
    assert [(t.start, t.player) for t in tracks] == list(start.items())
    first = tracks[0]  # s1,1: the first pawn placed (on c5), stored again by the sort
    assert len(first.carries) == 2
    (on, off, dst), (on2, off2, dst2) = first.carries
    assert dst == "c5" and dst2.startswith("s1,")
    assert off < on2
    assert first.location(on - 1e-6) == "s1,1"
    assert first.location(0.5 * (on + off)) is None
    assert first.location(off + 1e-6) == "c5"
    assert first.location(off2 + 1e-6) == dst2
    untouched = [t for t in tracks if not t.carries]
    assert untouched and all(t.location(1e9) == t.start for t in untouched)


def test_pawn_track_held_at_the_end():
    track = PawnTrack(2, "s2,1", ((1.0, float("inf"), ""),))
    assert track.location(0.5) == "s2,1"
    assert track.location(5.0) is None


def test_magnet_on_where_no_pawn_stands(timed):
    with pytest.raises(InvalidMoveError, match=r"no pawn at s1,1 at t = "):
        pawn_tracks(timed.game, {})


def test_pawns_after_a_cut_inside_a_carry(timed, start):
    game = timed.game
    on = next(i for i, info in enumerate(game.info) if info.kind == "dwell" and info.carrying)
    cut = game.segment_slice(0, on + 2)  # magnet on, then the carrying leg's first piece
    with pytest.raises(InvalidMoveError, match="player 1 is still carried at the end"):
        pawns_after(cut, start)
