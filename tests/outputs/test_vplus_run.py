"""V+ programs run with V+ motion semantics (scara_traj.vplus.execute), checked and on the twin.

* a cycle program's run is the seed trajectory of its plan: the same magnet events at the same
  locations, the same duration but for the untimed approach from the start pose, and valid;
* the live program ``ttt()``, fed seeded games, lands every pawn on the MuJoCo twin (two games
  here, twenty in the deep tier);
* ``simulate prog.v2`` / ``check prog.v2`` on the command line, and their bad input.
"""

from __future__ import annotations

import random

import numpy as np
import pytest
from cli_run import run_cli

from scara_traj.check import check_samples, magnet_events
from scara_traj.cycle import time_cycle
from scara_traj.errors import VplusError
from scara_traj.game import Board
from scara_traj.sim import simulate
from scara_traj.validation import limit_set
from scara_traj.vplus import cycle_program
from scara_traj.vplus.execute import run_program

DRAW = (5, 1, 3, 7, 4, 6, 2, 8, 9)


@pytest.fixture(scope="module")
def cycle_text(work) -> str:
    return cycle_program(work, DRAW, "seed", limit_set(work), "seed", "seed", "both").text


@pytest.fixture(scope="module")
def ttt_text(live) -> str:
    """The live program of test_vplus.py's ``live`` fixture (built once per module)."""
    return live[0].text


def _random_game(rng: random.Random) -> list[int]:
    board, moves = Board.empty(3), []
    while not board.is_terminal:
        moves.append(rng.choice(board.free_circles()))
        board = board.play(moves[-1])
    return moves


def test_a_cycle_program_runs_its_plan(work, cycle_text) -> None:
    limits = limit_set(work)
    run = run_program(cycle_text, work, limits)
    traj = time_cycle(work, DRAW, "seed", limits).part("both")
    s = run.samples
    events = magnet_events(work, s.t, s.q, np.asarray(s.magnet, dtype=bool))
    assert [(e.kind, e.location) for e in events] == [(e.kind, e.location) for e in traj.events]
    # The plan's duration, plus the approach from the start pose the plan does not time (J4
    # turning to the taught orientation), a fraction of a second.
    assert 0 <= run.samples.t[-1] - traj.duration_s < 0.3
    assert run.programs == ("game", "sort") and run.blended == 0 and not run.waiting
    assert check_samples(s, work, limits, "vplus", run.jerk_limited).ok


def _lands(work, text: str, moves: list[int]) -> None:
    run = run_program(text, work, limit_set(work), [str(m) for m in moves])
    result = simulate(run.samples, work)
    pawns = len(moves) + len(moves)  # each placed pawn is sorted back
    assert len(result.places) == pawns and result.ok, result.verdict()


@pytest.mark.slow  # fifteen seconds of MuJoCo: make test runs it, make test-fast does not
def test_the_live_program_plays_two_seeded_games_on_the_twin(work, ttt_text) -> None:
    rng = random.Random(23)
    for _ in range(2):
        _lands(work, ttt_text, _random_game(rng))


@pytest.mark.deep
def test_the_live_program_plays_twenty_seeded_games_on_the_twin(work, ttt_text) -> None:
    rng = random.Random(2023)
    for _ in range(20):
        _lands(work, ttt_text, _random_game(rng))


def test_a_game_the_moves_do_not_finish_stops_at_the_prompt(work, ttt_text) -> None:
    run = run_program(ttt_text, work, limit_set(work), ["5", "1", "9", "3", "7"])
    assert run.waiting and len(run.prompts) == 5  # and a sixth, unanswered, waits
    assert simulate(run.samples, work).landed == 5


def test_a_program_outside_the_subset_names_its_line(work) -> None:
    text = ".PROGRAM game()\n  MOVES origin\n.END\n"
    with pytest.raises(VplusError, match=r"line 2 \(MOVES origin\): outside the subset"):
        run_program(text, work, limit_set(work))
    with pytest.raises(VplusError, match="no program to run"):
        run_program(".PROGRAM other()\n.END\n", work, limit_set(work))


def test_cli_simulate_and_check_a_program(tmp_path, work, cycle_text, ttt_text) -> None:
    game, ttt = tmp_path / "game.v2", tmp_path / "ttt.v2"
    game.write_text(cycle_text, encoding="utf-8")
    ttt.write_text(ttt_text, encoding="utf-8")
    code, out, err = run_cli("check", game)
    assert code == 0 and out.startswith("valid V+ game(), sort(): "), out + err
    code, out, err = run_cli("simulate", ttt, "--moves", "5 1 9 3 7")
    assert code == 0, out + err
    assert "V+ ttt()" in out and "verdict: pass: 5 of 5 pawns landed" in out
    assert "waits at a PROMPT" in out
    code, out, err = run_cli("check", ttt)
    assert code == 2 and "asks for the players' moves (PROMPT): give them with --moves" in err
    code, out, err = run_cli("simulate", game, "--method", "ruckig")
    assert code == 2 and "--method has no effect with a V+ program" in err
