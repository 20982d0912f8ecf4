"""A perfect tic-tac-toe opponent (negamax, :func:`best_move`) and the enumeration of every
game and terminal board of the 3 × 3 game (:func:`all_games`, :func:`terminal_boards`)."""

from __future__ import annotations

from collections.abc import Iterator
from functools import cache

from scara_traj.errors import InvalidMoveError, ScaraTrajError
from scara_traj.game import EMPTY, PLAYER_1, PLAYER_2, Board, line_indices

_NO_SCORE = -(10**6)


def _winner3(cells: tuple[int, ...]) -> int:
    """Winner of a 3 x 3 cells tuple (0 if none)."""
    for a, b, c in _LINES3:
        if cells[a] != EMPTY and cells[a] == cells[b] == cells[c]:
            return cells[a]
    return EMPTY


@cache
def _negamax(cells: tuple[int, ...]) -> int:
    """Value of a 3 x 3 position for the player to move under perfect play.

    A win scores 1 + the number of empty circles left when it happens
    (so sooner is better), a loss the negative of that, a draw 0.
    """
    empties = cells.count(EMPTY)
    if _winner3(cells) != EMPTY:
        return -(empties + 1)
    if empties == 0:
        return 0
    player = PLAYER_1 if cells.count(PLAYER_1) == cells.count(PLAYER_2) else PLAYER_2
    best = _NO_SCORE
    for index, value in enumerate(cells):
        if value == EMPTY:
            best = max(best, -_negamax(cells[:index] + (player,) + cells[index + 1 :]))
    return best


def best_move(board: Board) -> int:
    """Chooses a move by perfect (negamax) play on a 3 x 3 board.

    Winning sooner is preferred to winning later, and losing later to losing
    sooner; among equally good moves the lowest circle number is chosen.

    Args:
        board: A non-terminal 3 x 3 board.

    Returns:
        The chosen circle number.

    Raises:
        ScaraTrajError: If the board is not 3 x 3.
        InvalidMoveError: If the game is already over.
    """
    if board.size != 3:
        raise ScaraTrajError(f"the computer only plays 3x3, not {board.size}x{board.size}")
    if board.is_terminal:
        raise InvalidMoveError(f"no move to choose: the game is over, {board.outcome_text()}")
    cells = board.cells
    player = board.to_play
    best_circle, best_score = 0, _NO_SCORE
    for index, value in enumerate(cells):
        if value == EMPTY:
            score = -_negamax(cells[:index] + (player,) + cells[index + 1 :])
            if score > best_score:
                best_circle, best_score = index + 1, score
    return best_circle


_LINES3 = line_indices(3)
# For each cell, the pairs of other cells completing a line through it.
_PAIRS3 = tuple(
    tuple(tuple(other for other in line if other != cell) for line in _LINES3 if cell in line)
    for cell in range(9)
)


def _extend(cells: list[int], moves: tuple[int, ...], player: int) -> Iterator[tuple[int, ...]]:
    """Yields every complete continuation of a non-terminal 3 x 3 position.

    ``cells`` is a private scratch list, restored before returning.
    """
    other = PLAYER_2 if player == PLAYER_1 else PLAYER_1
    last = len(moves) == 8
    for cell in range(9):
        if cells[cell] == EMPTY:
            cells[cell] = player
            sequence = moves + (cell + 1,)
            if last or any(cells[a] == player and cells[b] == player for a, b in _PAIRS3[cell]):
                yield sequence
            else:
                yield from _extend(cells, sequence, other)
            cells[cell] = EMPTY


def all_games() -> Iterator[tuple[int, ...]]:
    """Every complete 3 x 3 game, stopping at a win or a full board.

    Yields:
        Move sequences (circle numbers) in lexicographic order: 255,168 in
        all, 131,184 won by player 1, 77,904 by player 2 and 46,080 drawn.
    """
    yield from _extend([EMPTY] * 9, (), PLAYER_1)


def terminal_boards() -> tuple[Board, ...]:
    """Every distinct terminal 3 x 3 board reachable by legal play.

    Returns:
        958 boards (626 won by player 1, 316 by player 2, 16 drawn) sorted
        by their string form.
    """
    seen: set[tuple[int, ...]] = set()
    terminal: list[tuple[int, ...]] = []
    stack = [(EMPTY,) * 9]
    while stack:
        cells = stack.pop()
        if cells in seen:
            continue
        seen.add(cells)
        if _winner3(cells) != EMPTY or EMPTY not in cells:
            terminal.append(cells)
            continue
        player = PLAYER_1 if cells.count(PLAYER_1) == cells.count(PLAYER_2) else PLAYER_2
        stack.extend(
            cells[:index] + (player,) + cells[index + 1 :]
            for index, value in enumerate(cells)
            if value == EMPTY
        )
    return tuple(sorted((Board(cells) for cells in terminal), key=str))
