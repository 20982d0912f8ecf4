"""The exact sort against brute force, and the MILP's objective against its own order.

The references here share no code with what they check: the cost of an order is summed from
the plain entries of the move-time matrix (``MoveTimes.to_dict``), never through
``MoveTimes.cycle``, and the optimum is found by enumerating every order of the pawns times
every assignment of pawns to their owner's empty slots.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from scara_traj.errors import InvalidMoveError
from scara_traj.game import Board
from scara_traj.sequencing import MoveTimes, dp_sort, optimise_sort
from scara_traj.tasks import default_empty_slots

CIRCLES = tuple(range(1, 10))
SLOTS = tuple(f"s{p},{k}" for p in (1, 2) for k in range(1, 6))
DWELL_S = 0.05


def random_times(seed: int) -> MoveTimes:
    """An asymmetric matrix of distinct random durations (no ties between orders)."""
    rng = np.random.default_rng(seed)
    return MoveTimes(
        "c5",
        {c: float(rng.uniform(0.2, 1.0)) for c in CIRCLES},
        {s: {c: float(rng.uniform(0.2, 1.0)) for c in CIRCLES} for s in SLOTS},
        {c: {s: float(rng.uniform(0.2, 1.0)) for s in SLOTS} for c in CIRCLES},
        {s: float(rng.uniform(0.05, 0.2)) for s in SLOTS},
        DWELL_S,
        "random",
    )


def boards_up_to(pawns: int) -> list[Board]:
    """Every legal 3×3 board with at most ``pawns`` pawns (X moves first)."""
    out = []
    for n in range(pawns + 1):
        for cells in itertools.combinations(range(9), n):
            nx = (n + 1) // 2
            for xs in itertools.combinations(cells, nx):
                values = [0] * 9
                for c in cells:
                    values[c] = 1 if c in xs else 2
                try:
                    out.append(Board(tuple(values)))
                except InvalidMoveError:
                    continue
    return out


def order_cost(plain: dict, pairs: list[tuple[int, str]]) -> float:
    """Cycle of visiting ``(circle, slot)`` pairs in order, from the plain matrix entries."""
    if not pairs:
        return 0.0
    total = plain["start_to_circle"][pairs[0][0]]
    for i, (c, s) in enumerate(pairs):
        if i:
            total += plain["slot_to_circle"][pairs[i - 1][1]][c]
        total += plain["circle_to_slot"][c][s] + 2 * plain["dwell_s"]
    return total + plain["depart"][pairs[-1][1]]


def brute_force(board: Board, plain: dict, empty: tuple[str, ...]) -> float:
    """Minimum over every order × every owner-respecting slot assignment."""
    pawns = [(i + 1, v) for i, v in enumerate(board.cells) if v]
    if not pawns:
        return 0.0
    free = {p: [s for s in empty if s.startswith(f"s{p},")] for p in (1, 2)}
    best = math.inf
    mine = {p: [c for c, v in pawns if v == p] for p in (1, 2)}
    for s1 in itertools.permutations(free[1], len(mine[1])):
        for s2 in itertools.permutations(free[2], len(mine[2])):
            slot = dict(zip(mine[1], s1, strict=True)) | dict(zip(mine[2], s2, strict=True))
            for order in itertools.permutations([c for c, _ in pawns]):
                best = min(best, order_cost(plain, [(c, slot[c]) for c in order]))
    return best


BOARDS = boards_up_to(5)


def test_every_small_board_is_enumerated():
    """1 + 9 + 72 + 252 + 756 + 1260 boards, less those with a line of three for both."""
    assert len(BOARDS) > 2000
    assert {sum(1 for v in b.cells if v) for b in BOARDS} == set(range(6))


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, pytest.param(1, marks=pytest.mark.deep)])
def test_dp_sort_equals_brute_force_on_every_board_up_to_five_pawns(seed):
    times = random_times(seed)
    plain = times.to_dict()
    for board in BOARDS:
        empty = default_empty_slots(board)
        result = dp_sort(board, times, empty)
        want = brute_force(board, plain, empty)
        assert result.cycle_s == pytest.approx(want, rel=0, abs=1e-12), board
        pairs = [(int(j.pick[1:]), j.place) for j in result.jobs]
        assert order_cost(plain, pairs) == pytest.approx(want, rel=0, abs=1e-12), board


def test_dp_sort_with_other_empty_slots_equals_brute_force():
    """Empty slots other than the default ones (each player's last k): same optimum."""
    times = random_times(7)
    plain = times.to_dict()
    for board in BOARDS[:: len(BOARDS) // 150]:
        empty = tuple(f"s{p},{6 - k}" for p in (1, 2) for k in range(1, board.count(p) + 1))
        assert dp_sort(board, times, empty).cycle_s == pytest.approx(
            brute_force(board, plain, empty), rel=0, abs=1e-12
        )


@pytest.mark.parametrize("index", [40, 300, 900, 1500, 2100])
def test_milp_objective_is_the_sum_of_its_moves_and_the_optimum(index, work):
    """The MILP's order, re-costed entry by entry, equals its objective and brute force."""
    from scara_traj.timing import LegCache
    from scara_traj.validation import limit_set

    times = random_times(3)
    plain = times.to_dict()
    board = BOARDS[index % len(BOARDS)]
    empty = default_empty_slots(board)
    cache = LegCache(work, "seed", limit_set(work))
    result = optimise_sort(work, board, cache, empty_slots=empty, times=times)
    pairs = [(int(j.pick[1:]), j.place) for j in result.jobs]
    assert sorted(c for c, _ in pairs) == [i + 1 for i, v in enumerate(board.cells) if v]
    assert order_cost(plain, pairs) == pytest.approx(result.objective, rel=1e-7, abs=1e-9)
    assert order_cost(plain, pairs) == pytest.approx(
        brute_force(board, plain, empty), rel=0, abs=1e-9
    )
