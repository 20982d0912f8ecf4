"""The speed sweep of ``scara-traj sort`` and ``plot --kind speed`` (scara_traj.cli.sweep)."""

from __future__ import annotations

import pytest

from scara_traj.cli.sweep import sort_speed_sweep
from scara_traj.errors import InvalidMoveError, ParameterError
from scara_traj.game import Board

METHOD = "seed"


def test_speed_sweep_times_and_validates(work):
    board = Board.parse("XXXOO....")
    rows = sort_speed_sweep(work, board, METHOD, [0.5, 1.0])
    assert [r.speed for r in rows] == [0.5, 1.0]
    for r in rows:
        assert r.cycle_s == pytest.approx(r.result.cycle_s, abs=1e-9)
        assert r.seed_cycle_s == pytest.approx(r.seed.cycle_s, abs=1e-12)
        assert r.cycle_s <= r.seed_cycle_s + 1e-9 and r.gain_pct >= -1e-9
        assert set(r.active) <= {"velocity", "acceleration", "jerk", "torque", "retention"}
        assert r.active
        assert r.times.method == METHOD and r.result.start == work.cell.start
    assert rows[0].cycle_s > rows[1].cycle_s
    seed_rows = sort_speed_sweep(work, board, METHOD, [1.0], order="seed")
    assert seed_rows[0].result.order == (1, 2, 3, 4, 5)
    assert seed_rows[0].gain_pct == pytest.approx(0.0, abs=1e-9)


def test_speed_sweep_errors(work):
    board = Board.parse("XXXOO....")
    with pytest.raises(ParameterError, match="order"):
        sort_speed_sweep(work, board, METHOD, [1.0], order="random")
    with pytest.raises(InvalidMoveError, match="unknown location"):
        sort_speed_sweep(work, board, METHOD, [1.0], start="c12")
    with pytest.raises(InvalidMoveError, match="player 1 has 3 pawn"):
        sort_speed_sweep(work, board, METHOD, [1.0], empty_slots=["s1,1", "s2,1", "s2,2"])
