"""Evaluations of layouts, as picklable functions of one item for :func:`map_ordered`.

The search maps :func:`evaluate_vector` over a population of parameter vectors; its
per-process state (robot, cell, spec, method, limits; the game index arrays) is built once per
worker by :func:`init_search`. The exact figures map :func:`exact_legs` over layouts (one
matrix each) and :func:`exact_sort` over (layout, terminal board) pieces.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from scara_traj.config import Cell, Robot
from scara_traj.errors import ScaraTrajError
from scara_traj.layout.constraints import violation
from scara_traj.layout.objective import (
    GameMatrix,
    _games,
    board_of_games,
    build_cache,
    game_cycles,
    game_matrix,
    seed_sorts_estimate,
    terminal_board_texts,
)
from scara_traj.layout.space import LayoutSpec, build_space, layout_cell

PENALTY_S = 1000.0
"""Objective of an infeasible layout: this plus 100 s per metre (or radian) of shortfall."""


@dataclass(frozen=True)
class Figures:
    """The all-games cycle of one layout [s].

    Attributes:
        mean_s: Mean game + sort cycle over all games.
        worst_s: Largest game + sort cycle.
        game_mean_s: Mean game part.
        sort_mean_s: Mean sort part.
        per_job_s: Mean time per job (a pawn placed or stored).
        vertical_s: Of which vertical strokes (estimate: 4 pure rises per job).
        dwell_s: Of which magnet dwells (2 per job).
        transit_s: Of which the rest: the transits.
        exact: Whether the sort is the exact DP (else the search's estimate).
    """

    mean_s: float
    worst_s: float
    game_mean_s: float
    sort_mean_s: float
    per_job_s: float
    vertical_s: float
    dwell_s: float
    transit_s: float
    exact: bool

    def value(self, objective: str) -> float:
        """The figure ``objective`` minimises (``mean`` or ``worst``)."""
        return self.worst_s if objective == "worst" else self.mean_s


def figures(m: GameMatrix, sorts: np.ndarray, exact: bool) -> Figures:
    """Combine the game cycles of ``m`` with per-board sort cycles ``sorts``."""
    k = m.empty.shape[2]
    games = game_cycles(m)
    board_of = board_of_games(k)
    sort_g = sorts[board_of]
    total = games + sort_g
    jobs = 2.0 * float(_games(k).n_moves.mean())
    per_job = float(total.mean()) / jobs
    rises = np.concatenate([m.depart[1:], m.slot_depart.ravel()])
    vertical = 4.0 * float(rises.mean())
    dwell = 2.0 * m.dwell_s
    return Figures(
        float(total.mean()),
        float(total.max()),
        float(games.mean()),
        float(sort_g.mean()),
        per_job,
        vertical,
        dwell,
        per_job - vertical - dwell,
        exact,
    )


@dataclass(frozen=True)
class Evaluation:
    """One candidate of the search.

    Attributes:
        objective_s: What the search minimises (a penalty above :data:`PENALTY_S` when
            infeasible).
        feasible: Whether the layout met every constraint and every leg timed.
        reason: Why not (empty when feasible).
        figures: Its figures (None when infeasible).
    """

    objective_s: float
    feasible: bool
    reason: str
    figures: Figures | None


_STATE: dict[str, Any] = {}


def init_search(
    robot: Robot,
    cell: Cell,
    spec: LayoutSpec,
    method: str,
    speed: float,
    payload_kg: float | None,
    objective: str,
) -> None:
    """Per-process state of :func:`evaluate_vector` (an ``initializer``)."""
    _STATE.update(
        robot=robot,
        cell=cell,
        spec=spec,
        space=build_space(cell, spec),
        method=method,
        speed=speed,
        payload=payload_kg,
        objective=objective,
    )
    _games(cell.slots_per_player)


def evaluate_vector(x: tuple[float, ...]) -> Evaluation:
    """The search's evaluation of parameter vector ``x`` (state from :func:`init_search`)."""
    st = _STATE
    lay = st["space"].decode(np.asarray(x, float))
    v = violation(st["robot"], st["cell"], st["spec"], lay)
    if not v.feasible:
        return Evaluation(PENALTY_S + 100.0 * v.total, False, v.reason, None)
    cell = layout_cell(st["cell"], lay)
    try:
        cache = build_cache(st["robot"], cell, st["method"], st["speed"], st["payload"])
        m = game_matrix(cache.work, cache)
    except ScaraTrajError as err:
        return Evaluation(PENALTY_S, False, str(err), None)
    f = figures(m, seed_sorts_estimate(m), exact=False)
    return Evaluation(f.value(st["objective"]), True, "", f)


def estimate_figures(
    robot: Robot, cell: Cell, method: str, speed: float, payload_kg: float | None
) -> Figures:
    """The search's figures of one cell (sort estimated), in this process."""
    cache = build_cache(robot, cell, method, speed, payload_kg)
    m = game_matrix(cache.work, cache)
    return figures(m, seed_sorts_estimate(m), exact=False)


def exact_legs(item: tuple) -> tuple[GameMatrix, dict]:
    """The game matrix and the sort's :class:`~scara_traj.sequencing.MoveTimes` (as a
    dict) of ``item = (robot, cell, method, speed, payload_kg)``."""
    from scara_traj.cell import slot_name
    from scara_traj.sequencing import move_times

    robot, cell, method, speed, payload = item
    cache = build_cache(robot, cell, method, speed, payload)
    m = game_matrix(cache.work, cache)
    k = cell.slots_per_player
    slots = [slot_name(p, j) for p in (1, 2) for j in range(1, k + 1)]
    times = move_times(cache, cell.start, range(1, cell.grid_size**2 + 1), slots)
    return m, times.to_dict()


_TIMES: dict[int, Any] = {}


def init_sorts(times: tuple[dict, ...]) -> None:
    """Per-process move-time matrices of :func:`exact_sort` (an ``initializer``)."""
    from scara_traj.sequencing import MoveTimes

    _TIMES.clear()
    _TIMES.update({i: MoveTimes.from_dict(t) for i, t in enumerate(times)})


def exact_sort(item: tuple[int, str]) -> float:
    """Optimal sort cycle (exact DP, :func:`~scara_traj.layout.objective.sort_cycle`) of
    board ``item[1]`` with matrix ``item[0]`` [s]."""
    from scara_traj.game import Board
    from scara_traj.layout.objective import sort_cycle

    i, board = item
    return sort_cycle(Board.parse(board), _TIMES[i])


def exact_figures(
    cells: list[tuple[Robot, Cell]],
    method: str,
    speed: float,
    payload_kg: float | None,
    executor: Any = None,
    progress: Any = None,
) -> list[Figures]:
    """The exact figures of each (robot, cell), legs and sorts mapped on ``executor``."""
    from scara_traj.executor import map_ordered

    legs = map_ordered(
        exact_legs,
        [(r, c, method, speed, payload_kg) for r, c in cells],
        executor,
        chunksize=1,
    )
    k = cells[0][1].slots_per_player
    boards = terminal_board_texts(k)
    items = [(i, b) for i in range(len(cells)) for b in boards]
    sorts = map_ordered(
        exact_sort,
        items,
        executor,
        initializer=init_sorts,
        initargs=(tuple(t for _, t in legs),),
        progress=progress,
    )
    out = []
    for i, (m, _) in enumerate(legs):
        s = np.array(sorts[i * len(boards) : (i + 1) * len(boards)])
        out.append(figures(m, s, exact=True))
    return out
