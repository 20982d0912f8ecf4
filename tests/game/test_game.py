"""Tests of the tic-tac-toe rules, transcripts, computer opponent and enumeration."""

from __future__ import annotations

import itertools
from collections import Counter

import pytest
from hypothesis import given
from hypothesis import strategies as st

from scara_traj.errors import InvalidMoveError, ScaraTrajError
from scara_traj.game import (
    Board,
    Game,
    circle_at,
    circle_position,
    parse_transcript,
    replay,
    win_lines,
)
from scara_traj.game_search import all_games, best_move, terminal_boards

DRAW = "XOXXOOOXX"
DRAW_MOVES = (1, 2, 3, 5, 4, 6, 8, 7, 9)


def brute_winners(cells: tuple[int, ...], size: int) -> set[int]:
    """Players with a complete line, found on a 2-D grid independently of game.py."""
    grid = [[cells[size * r + c] for c in range(size)] for r in range(size)]
    candidates = [row[:] for row in grid]
    candidates += [[grid[r][c] for r in range(size)] for c in range(size)]
    candidates.append([grid[i][i] for i in range(size)])
    candidates.append([grid[i][size - 1 - i] for i in range(size)])
    return {line[0] for line in candidates if line[0] != 0 and len(set(line)) == 1}


def brute_winner(cells: tuple[int, ...], size: int = 3) -> int:
    winners = brute_winners(cells, size)
    assert len(winners) <= 1
    return winners.pop() if winners else 0


# The eight 3x3 lines written out by hand (0-based), for the fast checks.
LINES_3 = ((0, 1, 2), (3, 4, 5), (6, 7, 8), (0, 3, 6), (1, 4, 7), (2, 5, 8), (0, 4, 8), (2, 4, 6))


def winner_3(cells: tuple[int, ...]) -> int:
    """Fast hand-written 3x3 winner check (0 if none)."""
    for a, b, c in LINES_3:
        if cells[a] and cells[a] == cells[b] == cells[c]:
            return cells[a]
    return 0


def cells_after(moves: tuple[int, ...], size: int = 3) -> tuple[int, ...]:
    cells = [0] * (size * size)
    for k, circle in enumerate(moves):
        cells[circle - 1] = 1 + k % 2
    return tuple(cells)


def legal_prefix(order: tuple[int, ...], size: int) -> tuple[int, ...]:
    """The moves of ``order`` up to and including the one that ends the game."""
    for k in range(1, len(order) + 1):
        if brute_winner(cells_after(order[:k], size), size):
            return order[:k]
    return order


# --------------------------------------------------------------------- numbering


def test_hand_written_lines_agree_with_brute_force() -> None:
    for chars in itertools.product((0, 1, 2), repeat=9):
        winners = brute_winners(chars, 3)
        if len(winners) <= 1:
            assert winner_3(chars) == (winners.pop() if winners else 0)


def test_circle_numbering_matches_table_1() -> None:
    assert win_lines(3)[:3] == ((1, 2, 3), (4, 5, 6), (7, 8, 9))
    assert win_lines(3)[3:6] == ((1, 4, 7), (2, 5, 8), (3, 6, 9))
    assert win_lines(3)[6:] == ((1, 5, 9), (3, 5, 7))
    assert circle_position(6) == (2, 3)
    assert circle_at(3, 1) == 7
    for size in (3, 4, 5):
        assert len(win_lines(size)) == 2 * size + 2
        for circle in range(1, size * size + 1):
            row, column = circle_position(circle, size)
            assert circle == size * (row - 1) + column == circle_at(row, column, size)
    assert win_lines(4)[-1] == (4, 7, 10, 13)


def test_numbering_errors() -> None:
    with pytest.raises(InvalidMoveError, match="circle 10 is outside 1-9"):
        circle_position(10)
    with pytest.raises(InvalidMoveError, match="column must be an int in 1-3, got 4"):
        circle_at(1, 4)
    with pytest.raises(InvalidMoveError, match="board size must be one of 3, 4, 5, got 6"):
        win_lines(6)


# ------------------------------------------------------------------------- rules

WINS = [
    # (board, winner, winning line)
    ("XXXOO....", 1, (1, 2, 3)),
    ("OO.XXX...", 1, (4, 5, 6)),
    ("OO....XXX", 1, (7, 8, 9)),
    ("XO.XO.X..", 1, (1, 4, 7)),
    ("OX..X.OX.", 1, (2, 5, 8)),
    ("O.XO.X..X", 1, (3, 6, 9)),
    ("XO.OX...X", 1, (1, 5, 9)),
    ("O.XOX.X..", 1, (3, 5, 7)),
    ("OOOXX.X..", 2, (1, 2, 3)),
    ("XX.OOO..X", 2, (4, 5, 6)),
    ("XX..X.OOO", 2, (7, 8, 9)),
    ("OXXOX.O..", 2, (1, 4, 7)),
    ("XOX.O.XO.", 2, (2, 5, 8)),
    ("XXOX.O..O", 2, (3, 6, 9)),
    ("OXXXO...O", 2, (1, 5, 9)),
    ("XXOXO.O..", 2, (3, 5, 7)),
]


@pytest.mark.parametrize(("text", "winner", "line"), WINS)
def test_every_line_wins_for_each_player(text: str, winner: int, line: tuple[int, ...]) -> None:
    board = Board.parse(text)
    assert board.winner == winner
    assert board.is_terminal
    assert not board.is_draw
    assert {text[c - 1] for c in line} == {"X" if winner == 1 else "O"}
    assert line in win_lines(3)


def test_win_table_covers_every_line_for_both_players() -> None:
    for player in (1, 2):
        assert {line for _, w, line in WINS if w == player} == set(win_lines(3))


def test_draw() -> None:
    board = Board.parse(DRAW)
    assert board.winner == 0
    assert board.is_draw
    assert board.is_terminal
    assert board.is_full
    assert board.free_circles() == ()
    assert board.outcome_text() == "it is a draw"


def test_to_play_free_circles_and_counts() -> None:
    empty = Board()
    assert empty == Board.empty(3)
    assert empty.to_play == 1
    assert empty.free_circles() == tuple(range(1, 10))
    assert not empty.is_terminal
    assert empty.outcome_text() == "player 1 (X) to play"
    one = empty.play(5)
    assert one.to_play == 2
    assert one.cells[4] == 1
    assert empty.cells == (0,) * 9  # unchanged
    two = one.play(1)
    assert two.to_play == 1
    assert str(two) == "O...X...."
    board = Board.parse("XOX.O.X..")
    assert board.to_play == 2
    assert board.count(1) == 3
    assert board.count(2) == 2
    assert board.count(0) == 4
    assert board.free_circles() == (4, 6, 8, 9)
    assert board.winner == 0
    assert not board.is_terminal
    assert not board.is_draw


def test_larger_boards() -> None:
    board = Board.empty(4)
    assert board.size == 4
    assert len(board.cells) == 16
    for circle in (1, 5, 2, 6, 3, 7):
        board = board.play(circle)
    assert board.winner == 0
    assert board.play(4).winner == 1
    diagonal = replay((5, 1, 9, 2, 13, 3, 17, 4, 21), size=5)
    assert diagonal.winner == 1
    assert diagonal.is_over
    five = Board.parse("X....O...................")
    assert five.size == 5
    assert five.to_play == 1


def test_render_shows_numbers_and_pawns() -> None:
    assert Board.parse("XOX.O.X..").render() == (
        " X | O | X\n---+---+---\n 4 | O | 6\n---+---+---\n X | 8 | 9"
    )
    empty = Board().render()
    for circle in range(1, 10):
        assert str(circle) in empty
    assert "X" not in empty
    assert "1" not in Board.parse("X........").render()
    big = Board.empty(5).render()
    assert big.splitlines()[0] == "  1 |  2 |  3 |  4 |  5"
    assert "25" in big


# ------------------------------------------------------------- play errors


@pytest.mark.parametrize(
    ("circle", "message"),
    [
        ("5", r"circle must be an int, got '5' \(str\)"),
        (True, r"circle must be an int, got True \(bool\)"),
        (2.0, r"circle must be an int, got 2.0 \(float\)"),
        (None, r"circle must be an int, got None"),
        (0, "circle 0 is outside 1-9"),
        (10, "circle 10 is outside 1-9"),
        (-1, "circle -1 is outside 1-9"),
    ],
)
def test_play_rejects_bad_circles(circle: object, message: str) -> None:
    with pytest.raises(InvalidMoveError, match=message):
        Board().play(circle)  # type: ignore[arg-type]


def test_play_rejects_occupied_circle() -> None:
    board = Board.parse("X...O....")
    with pytest.raises(InvalidMoveError, match=r"circle 1 is already taken by player 1 \(X\)"):
        board.play(1)
    with pytest.raises(InvalidMoveError, match=r"circle 5 is already taken by player 2 \(O\)"):
        board.play(5)


def test_play_rejects_moves_after_the_end() -> None:
    with pytest.raises(
        InvalidMoveError, match=r"circle 6: the game is over, player 1 \(X\) has won"
    ):
        Board.parse("XXXOO....").play(6)
    with pytest.raises(InvalidMoveError, match=r"the game is over, player 2 \(O\) has won"):
        Board.parse("OOOXX.X..").play(9)
    with pytest.raises(InvalidMoveError, match="the game is over, it is a draw"):
        Board.parse(DRAW).play(1)


def test_board_constructor_validates() -> None:
    with pytest.raises(InvalidMoveError, match="needs 9 cells, got 8"):
        Board((0,) * 8)
    with pytest.raises(InvalidMoveError, match="board size must be one of 3, 4, 5, got 6"):
        Board((0,) * 36, 6)
    with pytest.raises(InvalidMoveError, match="cells must be a tuple, got list"):
        Board([0] * 9)  # type: ignore[arg-type]
    with pytest.raises(InvalidMoveError, match="cell of circle 2 must be 0, 1 or 2, got 3"):
        Board((0, 3) + (0,) * 7)
    with pytest.raises(InvalidMoveError, match="cell of circle 1 must be 0, 1 or 2, got True"):
        Board((True,) + (0,) * 8)  # type: ignore[arg-type]
    with pytest.raises(InvalidMoveError, match="impossible counts"):
        Board((2,) + (0,) * 8)


# ----------------------------------------------------------------- parsing


def test_parse_accepts_lowercase_and_whitespace() -> None:
    assert Board.parse(" xox.o.x..\n") == Board.parse("XOX.O.X..")
    assert str(Board.parse("xox.o.x..")) == "XOX.O.X.."
    assert Board.parse("." * 16).size == 4
    assert Board.parse("." * 9, size=3) == Board()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("XOX", "board 'XOX' has 3 characters, expected 9, 16, 25"),
        ("", "board '' has 0 characters"),
        ("." * 16 + "..", "has 18 characters"),
        ("XOXZ.....", r"unknown character 'Z' at position 4 \(use X, O or \.\)"),
        ("X.......0", "unknown character '0' at position 9"),
        ("XX.......", r"impossible counts: 2 X and 0 O \(O must equal X or X - 1\)"),
        ("O........", "impossible counts: 0 X and 1 O"),
        ("XXXXOO...", "impossible counts: 4 X and 2 O"),
        ("XXXOOO...", "both X and O have a complete line"),
        ("XXXOO.O..", "O has as many pawns as X \\(3\\), so O moved after X had won"),
        ("OOOXX.XX.", r"X has more pawns than O \(4 > 3\), so X moved after O had won"),
        ("XOOXOXXOOXXOXO.X", "X has lines with no common circle"),
    ],
)
def test_parse_errors_name_the_culprit(text: str, message: str) -> None:
    with pytest.raises(InvalidMoveError, match=message) as info:
        Board.parse(text)
    assert "\n" not in str(info.value)


def test_parse_size_mismatch() -> None:
    with pytest.raises(InvalidMoveError, match="has 9 characters, expected 16"):
        Board.parse("." * 9, size=4)


def test_parse_accepts_exactly_the_reachable_positions() -> None:
    accepted = []
    for chars in itertools.product(".XO", repeat=9):
        try:
            accepted.append(Board.parse("".join(chars)))
        except InvalidMoveError:
            pass
    assert len(accepted) == 5478  # the known number of legal 3x3 positions
    assert {b for b in accepted if b.is_terminal} == set(terminal_boards())


def test_round_trip_of_every_terminal_board() -> None:
    boards = terminal_boards()
    assert len(boards) == 958
    for board in boards:
        assert Board.parse(str(board)) == board
        assert Board.parse(str(board).lower()) == board
        assert board.winner == brute_winner(board.cells)


# ------------------------------------------------------------- transcripts


def test_parse_transcript_formats() -> None:
    text = "# opening\n5, 1 9\n\n  # a comment line\n3,7   # trailing comment\n,2,,"
    assert parse_transcript(text) == (5, 1, 9, 3, 7, 2)
    assert parse_transcript("") == ()
    assert parse_transcript("16 1", size=4) == (16, 1)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("5 1\n# c\n9, x", r"move 4: 'x' is not a circle number 1-9 \(line 3\)"),
        ("5 1 x", "move 3: 'x' is not a circle number 1-9"),
        ("0", "move 1: '0' is not a circle number 1-9"),
        ("1 10", "move 2: '10' is not a circle number 1-9"),
        ("-3", "move 1: '-3' is not a circle number"),
        ("2.5", "move 1: '2.5' is not a circle number"),
        ("5;1", "move 1: '5;1' is not a circle number"),
    ],
)
def test_parse_transcript_errors(text: str, message: str) -> None:
    with pytest.raises(InvalidMoveError, match=message):
        parse_transcript(text)


def test_replay_builds_every_board() -> None:
    game = replay(parse_transcript("1 4 2 5 3"))
    assert isinstance(game, Game)
    assert game.moves == (1, 4, 2, 5, 3)
    assert len(game.boards) == 6
    assert game.boards[0] == Board()
    assert str(game.boards[2]) == "X..O....."
    assert str(game.final) == "XXXOO...."
    assert game.winner == 1
    assert game.is_over
    assert not game.is_draw
    draw = replay(DRAW_MOVES)
    assert str(draw.final) == DRAW
    assert draw.is_draw
    assert draw.is_over
    assert draw.winner == 0
    partial = replay([5])
    assert not partial.is_over
    assert partial.winner == 0
    assert replay(()).final == Board()


@pytest.mark.parametrize(
    ("moves", "message"),
    [
        ((5, 1, 5), r"move 3: circle 5 is already taken by move 1 \(player 1 \(X\)\)"),
        ((5, 1, 9, 1), r"move 4: circle 1 is already taken by move 2 \(player 2 \(O\)\)"),
        ((1, 4, 2, 5, 3, 6), r"move 6: the game was already won by player 1 \(X\) after move 5"),
        ((1, 2, 4, 5, 9, 8, 7), r"move 7: the game was already won by player 2 \(O\) after move 6"),
        ((*DRAW_MOVES, 1), "move 10: the game was already drawn after move 9"),
        ((1, "2"), r"move 2: circle must be an int, got '2' \(str\)"),
        ((1, True), "move 2: circle must be an int, got True"),
        ((1, 2, 10), "move 3: circle 10 is outside 1-9"),
        ((0,), "move 1: circle 0 is outside 1-9"),
    ],
)
def test_replay_errors_name_the_move(moves: tuple[object, ...], message: str) -> None:
    with pytest.raises(InvalidMoveError, match=message):
        replay(moves)  # type: ignore[arg-type]


def test_game_checks_its_lengths() -> None:
    with pytest.raises(ScaraTrajError, match="a game of 1 moves needs 2 boards, got 1"):
        Game((5,), (Board(),))


# -------------------------------------------------------------- enumeration


def test_all_games_counts() -> None:
    games = list(all_games())
    assert len(games) == 255_168
    assert games == sorted(games)
    assert len(set(games)) == len(games)
    by_winner: Counter[int] = Counter()
    finals = set()
    for moves in games:
        assert len(set(moves)) == len(moves)
        cells = cells_after(moves)
        winner = winner_3(cells)
        # The game ends exactly at the first win or at a full board.
        assert winner_3(cells_after(moves[:-1])) == 0
        assert winner != 0 or len(moves) == 9
        by_winner[winner] += 1
        finals.add(cells)
    assert by_winner == {1: 131_184, 2: 77_904, 0: 46_080}
    assert finals == {board.cells for board in terminal_boards()}
    assert games[0] == (1, 2, 3, 4, 5, 6, 7)
    for moves in games[::5000]:
        assert replay(moves).is_over


def test_terminal_boards_counts_and_order() -> None:
    boards = terminal_boards()
    assert len(boards) == 958
    assert len(set(boards)) == 958
    assert [str(b) for b in boards] == sorted(str(b) for b in boards)
    assert all(b.is_terminal for b in boards)
    assert Counter(b.winner for b in boards) == {1: 626, 2: 316, 0: 16}
    assert sum(b.is_draw for b in boards) == 16
    assert terminal_boards() == boards


# --------------------------------------------------------- computer opponent


def _results_against_everything(board: Board, computer: int, results: Counter[int]) -> None:
    if board.is_terminal:
        assert board.winner != 3 - computer, f"computer {computer} lost on {board}"
        results[board.winner] += 1
        return
    if board.to_play == computer:
        move = best_move(board)
        assert move in board.free_circles()
        _results_against_everything(board.play(move), computer, results)
    else:
        for circle in board.free_circles():
            _results_against_everything(board.play(circle), computer, results)


@pytest.mark.parametrize("computer", [1, 2])
def test_computer_never_loses(computer: int) -> None:
    results: Counter[int] = Counter()
    _results_against_everything(Board(), computer, results)
    assert results[3 - computer] == 0
    assert results[computer] > 0  # it punishes mistakes
    assert results[0] > 0


def test_computer_against_itself_draws() -> None:
    board = Board()
    while not board.is_terminal:
        board = board.play(best_move(board))
    assert board.is_draw


def _immediate_wins(board: Board, player: int) -> set[int]:
    wins = set()
    for circle in range(1, 10):
        if board.cells[circle - 1] == 0:
            cells = list(board.cells)
            cells[circle - 1] = player
            if brute_winner(tuple(cells)) == player:
                wins.add(circle)
    return wins


def test_computer_wins_sooner_and_loses_later() -> None:
    positions = [b for b in _reachable() if not b.is_terminal]
    assert len(positions) == 5478 - 958
    checked = 0
    for board in positions:
        me = board.to_play
        move = best_move(board)
        mine = _immediate_wins(board, me)
        threats = _immediate_wins(board, 3 - me)
        if mine:
            assert move == min(mine), str(board)
            checked += 1
        elif len(threats) == 1:
            assert move == threats.pop(), str(board)
            checked += 1
    assert checked > 1000


def test_computer_tie_break_and_known_replies() -> None:
    assert best_move(Board()) == 1  # every opening draws: lowest circle
    assert best_move(Board.parse("X........")) == 5  # only the centre holds a corner opening
    assert best_move(Board.parse("XX.OO....")) == 3
    assert best_move(Board.parse("XX.O.....")) == 3


def test_computer_refuses_other_boards() -> None:
    with pytest.raises(ScaraTrajError, match="only plays 3x3, not 4x4"):
        best_move(Board.empty(4))
    with pytest.raises(InvalidMoveError, match=r"game is over, player 1 \(X\) has won"):
        best_move(Board.parse("XXXOO...."))
    with pytest.raises(InvalidMoveError, match="it is a draw"):
        best_move(Board.parse(DRAW))


def _reachable() -> set[Board]:
    seen = {Board()}
    frontier = [Board()]
    while frontier:
        board = frontier.pop()
        if board.is_terminal:
            continue
        for circle in board.free_circles():
            child = board.play(circle)
            if child not in seen:
                seen.add(child)
                frontier.append(child)
    return seen


# ---------------------------------------------------------------- properties


@st.composite
def random_games(draw: st.DrawFn) -> tuple[int, tuple[int, ...]]:
    size = draw(st.sampled_from((3, 4, 5)))
    order = tuple(draw(st.permutations(range(1, size * size + 1))))
    moves = legal_prefix(order, size)
    length = draw(st.integers(0, len(moves)))
    return size, moves[:length]


@given(random_games())
def test_random_games_are_consistent(case: tuple[int, tuple[int, ...]]) -> None:
    size, moves = case
    game = replay(moves, size=size)
    assert len(game.boards) == len(moves) + 1
    for k, board in enumerate(game.boards):
        n_x, n_o = board.count(1), board.count(2)
        assert n_x == (k + 1) // 2
        assert n_o == k // 2
        assert n_x + n_o + board.count(0) == size * size
        assert board.to_play == (1 if k % 2 == 0 else 2)
        assert board.winner == brute_winner(board.cells, size)
        assert board.cells == cells_after(moves[:k], size)
        assert Board.parse(str(board)) == board
    assert game.winner == brute_winner(game.final.cells, size)
    assert game.is_over == (game.winner != 0 or len(moves) == size * size)


@given(random_games(), st.integers(1, 25))
def test_moves_after_the_end_are_rejected(case: tuple[int, tuple[int, ...]], extra: int) -> None:
    size, moves = case
    game = replay(moves, size=size)
    if not game.is_over:
        return
    with pytest.raises(InvalidMoveError, match=f"move {len(moves) + 1}: the game was already"):
        replay((*moves, 1 + extra % (size * size)), size=size)


@given(random_games(), st.lists(st.sampled_from([" ", ",", ", ", "\n", "\t", " # note\n"])))
def test_transcripts_round_trip(case: tuple[int, tuple[int, ...]], seps: list[str]) -> None:
    size, moves = case
    parts = []
    for k, move in enumerate(moves):
        parts.append(str(move))
        parts.append(seps[k % len(seps)] if seps else " ")
    assert parse_transcript("".join(parts), size=size) == moves
