"""Fuzzing the game inputs: transcripts, move lists and boards.

Whatever the text, :func:`parse_transcript` and :func:`replay` either succeed or raise
InvalidMoveError; :meth:`Board.parse` likewise. What succeeds is checked for consistency:
parsed moves are circle numbers, a replayed game follows the rules, a parsed board prints
back as its input.
"""

from __future__ import annotations

import sys

import pytest
from hyp import examples
from hypothesis import example, given, settings
from hypothesis import strategies as st

from scara_traj.errors import InvalidMoveError
from scara_traj.game import (
    MAX_CIRCLE_DIGITS,
    SIZES,
    Board,
    circle_token,
    parse_transcript,
    replay,
)

FUZZ = settings(max_examples=examples(300), deadline=None)

TRANSCRIPT_ALPHABET = "0123456789 ,\n\t#-+.xXoO;:\r\x0b\x0c\u00a0\u2028\u00b2\u0663"
TRANSCRIPTS = st.one_of(
    st.text(max_size=80),
    st.text(alphabet=TRANSCRIPT_ALPHABET, max_size=80),
    st.binary(max_size=80).map(lambda b: b.decode("utf-8", errors="replace")),
    st.lists(st.integers(-3, 30), max_size=30).map(lambda xs: " ".join(map(str, xs))),
    st.lists(st.integers(1, 9), max_size=12).map(lambda xs: ",".join(map(str, xs))),
)
SIZE = st.sampled_from(SIZES)


def _check_game(moves: tuple[int, ...], size: int) -> None:
    """Replay ``moves``; on success the game obeys the rules, else InvalidMoveError."""
    try:
        game = replay(moves, size)
    except InvalidMoveError:
        return
    assert game.moves == tuple(int(m) for m in moves)
    assert len(game.boards) == len(moves) + 1
    assert len(set(game.moves)) == len(game.moves)
    assert all(1 <= m <= size * size for m in game.moves)
    # No move after the end.
    assert not any(b.is_terminal for b in game.boards[:-1])
    for before, after, move in zip(game.boards[:-1], game.boards[1:], game.moves, strict=True):
        assert after.cells[move - 1] == before.to_play
        assert after.count(0) == before.count(0) - 1


@FUZZ
@given(TRANSCRIPTS, SIZE)
@example("5 1 9 3 7 2 4 6 8", 3)
@example("# only a comment\n\n", 3)
@example("5,,1\n#9\n 3", 3)
@example("\u0663", 3)  # an Arabic-Indic digit three: isdigit() but not ASCII
@example("\u00b2", 3)  # superscript two
@example("0", 3)
@example("10", 3)
@example("16", 4)
@example("26", 5)
@example("007", 3)
@example("5 5", 3)
@example("1 2 3 4 5 6 7 8 9 1", 3)
@example("1 4 2 5 3 6", 3)
def test_transcript_parses_and_replays_or_invalid_move(text: str, size: int) -> None:
    try:
        moves = parse_transcript(text, size)
    except InvalidMoveError as err:
        assert "\n" not in str(err) or "line" in str(err)
        return
    assert isinstance(moves, tuple)
    assert all(type(m) is int and 1 <= m <= size * size for m in moves)
    _check_game(moves, size)


@FUZZ
@given(st.lists(st.integers(-(2**70), 2**70) | st.integers(-2, 27), max_size=30), SIZE)
@example([5, 1, 9, 3, 7, 2, 4, 6, 8], 3)
@example([1, 4, 2, 5, 3, 6], 3)
@example([0], 3)
@example([10], 3)
@example([1, 1], 3)
def test_integer_move_lists_replay_or_invalid_move(moves: list[int], size: int) -> None:
    _check_game(tuple(moves), size)


@FUZZ
@given(
    st.lists(
        st.one_of(
            st.integers(1, 9),
            st.booleans(),
            st.floats(allow_nan=True),
            st.text(max_size=2),
            st.none(),
        ),
        max_size=12,
    )
)
@example([True])
@example([5.0])
@example(["5"])
@example([None])
def test_non_integer_moves_are_invalid_move(moves: list) -> None:
    try:
        replay(moves)
    except InvalidMoveError:
        return
    assert all(type(m) is int for m in moves)


@FUZZ
@given(st.permutations(range(1, 10)), st.integers(0, 9))
def test_illegal_sequences(order: list[int], cut: int) -> None:
    """Full permutations: legal up to the end of the game, then 'already won/drawn'."""
    try:
        game = replay(order)
    except InvalidMoveError as err:
        # Only a move after the end can be wrong in a permutation.
        assert "already" in str(err)
        n = int(str(err).split(":")[0].split()[1])
        game = replay(order[: n - 1])
        assert game.is_over
    else:
        assert game.is_over and len(game.moves) == 9
    # Repeating any earlier move right after is always illegal.
    prefix = list(game.moves[: max(cut, 1)])
    with pytest.raises(InvalidMoveError):
        replay(prefix + [prefix[-1]])


BOARD_ALPHABET = "XO.xo#1 0\t-_|"
BOARDS = st.one_of(
    st.text(alphabet=BOARD_ALPHABET, max_size=12),
    st.text(alphabet="XO.", min_size=9, max_size=9),
    st.text(alphabet="XO.", min_size=16, max_size=16),
    st.text(alphabet="XOxo.", min_size=25, max_size=25),
    st.text(max_size=30),
)


@FUZZ
@given(BOARDS, st.sampled_from([None, 3, 4, 5]))
@example("", None)
@example("XOX.O.X..", None)
@example(" XOX.O.X.. ", 3)
@example("XXX......", None)  # X won but O never moved: impossible counts
@example("XXXOOO...", None)  # both have a line
@example("XXXOO.OO.", None)  # O moved after X had won?
@example("XOX.O.X..", 4)
def test_board_parse_or_invalid_move(text: str, size: int | None) -> None:
    try:
        board = Board.parse(text, size)
    except InvalidMoveError:
        return
    assert str(board) == text.strip().upper()
    assert Board.parse(str(board)) == board
    assert board.size * board.size == len(text.strip())


@FUZZ
@given(st.integers(-3, 9) | st.booleans() | st.none() | st.text(max_size=2))
def test_board_parse_bad_sizes(size) -> None:
    try:
        Board.parse("." * 9, size)
    except InvalidMoveError:
        return
    assert size is None or (type(size) is int and size == 3)


def test_huge_digit_token_is_invalid_move() -> None:
    digits = sys.int_info.default_max_str_digits + 1
    with pytest.raises(InvalidMoveError, match="move 2"):
        parse_transcript("5 " + "1" * digits)


@FUZZ
@given(st.integers(0, 2 * sys.int_info.default_max_str_digits), st.sampled_from("0159"))
@example(sys.int_info.default_max_str_digits + 1, "5")
def test_a_run_of_digits_of_any_length_is_a_circle_or_refused_in_short(n: int, digit: str):
    """``circle_token`` never hands more than 4 digits to ``int`` (which refuses 4300+), and
    the message shows a long token cut, so it stays one short line."""
    token = digit * n
    number = circle_token(token)
    assert number == (int(token) if 1 <= n <= MAX_CIRCLE_DIGITS else None)
    try:
        moves = parse_transcript(f"5 {token}")
    except InvalidMoveError as err:
        assert "\n" not in str(err) and len(str(err)) < 120, str(err)
        assert f"({n} characters)" in str(err) or n <= 40
        return
    assert moves == ((5, number) if n else (5,))
