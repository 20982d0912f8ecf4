"""``scara-traj play``: a game of tic-tac-toe, the robot's job for each move, then the sort.

Interactive by default (circle numbers read from stdin, ``q`` quits); ``--moves`` or
``--moves-file`` replays a transcript instead; ``--vs-computer`` lets the perfect player take
one side.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from scara_traj.cell import Workcell
from scara_traj.cli import UsageError
from scara_traj.cli.common import add_setup_args, load_work
from scara_traj.errors import InvalidMoveError, ScaraTrajError
from scara_traj.game import Board, best_move, parse_transcript
from scara_traj.tasks import (
    SLOT_POLICIES,
    CellState,
    Job,
    SlotPolicy,
    place_job,
    plan_game,
    resolve_policy,
    sort_jobs_seed,
)

_SYMBOL = {1: "X", 2: "O"}
_QUIT = ("q", "quit", "exit")


class TranscriptFileError(ScaraTrajError):
    """A transcript file cannot be read."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "play",
        help="play tic-tac-toe and print the robot's jobs",
        description="Play a game (interactively, or from a transcript) and print the robot's "
        "job for each move, then the sort that clears the board.",
    )
    add_setup_args(p)
    p.add_argument(
        "--policy",
        choices=sorted(SLOT_POLICIES),
        default="seed",
        help="slot policy: which storage slot each placed pawn comes from (default: seed)",
    )
    p.add_argument(
        "--vs-computer",
        type=int,
        choices=(1, 2),
        default=None,
        metavar="{1,2}",
        help="the computer (perfect play) takes this player's side",
    )
    source = p.add_mutually_exclusive_group()
    source.add_argument("--moves", metavar="TEXT", help='transcript, e.g. "5 1 9 3 7"')
    source.add_argument(
        "--moves-file", metavar="FILE", help="transcript file (circle numbers, # comments)"
    )
    p.set_defaults(run=run)


def _who(player: int) -> str:
    return f"player {player} ({_SYMBOL[player]})"


def _job_line(job: Job) -> str:
    return f"robot: {job.pick} → {job.place} (player {job.player})"


def _read_transcript(path: str) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except OSError as err:
        raise TranscriptFileError(f"cannot read moves file {path}: {err.strerror or err}") from None
    except UnicodeDecodeError:
        raise TranscriptFileError(f"cannot read moves file {path}: not UTF-8 text") from None


def _finish(work: Workcell, board: Board, state: CellState) -> None:
    """Prints the result and the sort of a finished game, or that it is not over."""
    if not board.is_terminal:
        print(f"game not over: {_who(board.to_play)} to play; no sort")
        return
    if board.winner:
        print(f"result: {_who(board.winner)} wins")
    else:
        print("result: draw")
    jobs = sort_jobs_seed(work, board, state.empty_slots())
    print(f"sort (seed order, {len(jobs)} pawns):")
    for job in jobs:
        print(_job_line(job))


def _replay(work: Workcell, text: str, policy: SlotPolicy) -> int:
    moves = parse_transcript(text, work.cell.grid_size)
    plan = plan_game(work, moves, policy)
    for index, (circle, job) in enumerate(zip(plan.game.moves, plan.jobs, strict=True), 1):
        print(f"move {index}: {_who(job.player)} plays circle {circle}")
        print(_job_line(job))
    print(plan.game.final.render())
    _finish(work, plan.game.final, plan.state)
    return 0


def _read_circle(board: Board) -> int | None:
    """Asks the player to move for a circle until the answer is legal; None to stop."""
    top = board.size * board.size
    while True:
        try:
            text = input(f"{_who(board.to_play)}, circle? ")
        except EOFError:
            print()
            print("input ended")
            return None
        if not sys.stdin.isatty():
            print(text)  # echo piped input, so the dialogue reads as on a terminal
        text = text.strip()
        if text.lower() in _QUIT:
            print("quit")
            return None
        if not (text.isascii() and text.isdigit()):
            shown = repr(text) if text else "an empty line"
            print(f"invalid move: {shown} is not a circle number 1-{top} (q quits); try again")
            continue
        try:
            board.play(int(text))
        except InvalidMoveError as err:
            print(f"invalid move: {err}; try again")
            continue
        return int(text)


def _interactive(work: Workcell, policy: SlotPolicy, computer: int | None) -> int:
    board = Board.empty(work.cell.grid_size)
    state = CellState.start(work)
    print(board.render())
    while not board.is_terminal:
        if board.to_play == computer:
            circle = best_move(board)
            print(f"computer, {_who(computer)}, plays circle {circle}")
        else:
            read = _read_circle(board)
            if read is None:
                return 0
            circle = read
        board = board.play(circle)
        job, state = place_job(state, circle, policy)
        print(_job_line(job))
        print(board.render())
    _finish(work, board, state)
    return 0


def run(args: argparse.Namespace) -> int:
    work = load_work(args)
    policy = resolve_policy(args.policy)
    scripted = args.moves is not None or args.moves_file is not None
    if args.vs_computer is not None:
        if scripted:
            raise UsageError("play: --vs-computer needs an interactive game, not --moves")
        if work.cell.grid_size != 3:
            raise UsageError(
                f"play: the computer only plays 3x3, this cell's grid is "
                f"{work.cell.grid_size}x{work.cell.grid_size}"
            )
    if scripted:
        text = args.moves if args.moves is not None else _read_transcript(args.moves_file)
        return _replay(work, text, policy)
    return _interactive(work, policy, args.vs_computer)
