"""Evaluations of layouts, as picklable functions of one item for :func:`map_ordered`.

The search maps :func:`evaluate_vector` over a population of parameter vectors; its
per-process state (robot, cell, spec, method, limits; the game index arrays) is built once per
worker by :func:`init_search`. The exact figures map :func:`exact_legs` over layouts (one
matrix each) and :func:`exact_sort` over (layout, terminal board) pieces, and for the
``latency`` objective :func:`exact_latency` over layouts.

The ``latency`` objective is the mean pre-positioned response latency over all games (ample
think time, ``seed`` slot policy; :func:`scara_traj.latency.games.all_games_latency`). During
the search each free-circle set's waiting point is the best of its candidates (above each
free circle, at their centroid) without the compass refinement (:data:`SEARCH_LEVELS`), half
the legs of the exact figure and within a few microseconds of it on the report's cell
(docs/layout.md); the before and after figures refine it (:data:`EXACT_LEVELS`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from scara_traj.config import Cell, Robot
from scara_traj.errors import ScaraTrajError
from scara_traj.latency.waiting import REFINE_LEVELS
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
from scara_traj.timing import LegCache

SEARCH_LEVELS = 0
"""Compass-search levels of the waiting points during the search (0: the best candidate)."""
EXACT_LEVELS = REFINE_LEVELS
"""Compass-search levels of the waiting points of the before/after figures."""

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
        exact: Whether the sort (and the waiting points) are exact (else the search's
            estimates).
        latency_mean_s: Mean pre-positioned latency over all games, ample think time (the
            ``latency`` objective; None when not computed).
        latency_worst_s: Longest pre-positioned latency of any move of any game (None when
            not computed).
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
    latency_mean_s: float | None = None
    latency_worst_s: float | None = None

    def value(self, objective: str) -> float:
        """The figure ``objective`` minimises (``mean``, ``worst`` or ``latency``).

        Raises:
            ValueError: for ``latency`` when the latency was not computed.
        """
        if objective == "latency":
            if self.latency_mean_s is None:
                raise ValueError("Figures: the latency was not computed")
            return self.latency_mean_s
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
        figures: Its cycle figures (None when infeasible, and for the ``latency``
            objective, whose search times the latency only).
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
        if st["objective"] == "latency":
            mean_s, _ = latency_of(cache, SEARCH_LEVELS)
            return Evaluation(mean_s, True, "", None)
        m = game_matrix(cache.work, cache)
    except ScaraTrajError as err:
        return Evaluation(PENALTY_S, False, str(err), None)
    f = figures(m, seed_sorts_estimate(m), exact=False)
    return Evaluation(f.value(st["objective"]), True, "", f)


def latency_of(cache: LegCache, levels: int) -> tuple[float, float]:
    """Mean and worst pre-positioned latency over all games, ample think time, ``seed``
    slot policy, waiting points refined over ``levels`` compass steps [s].

    Raises:
        InfeasibleError: when a leg has no valid timing or no waiting point serves a set.
    """
    from scara_traj.latency.games import all_games_latency
    from scara_traj.latency.waiting import WaitingPointSearch

    search = WaitingPointSearch(cache.work, cache, levels=levels)
    stats = all_games_latency(cache.work, cache, search).prepositioned
    return stats.mean_s, stats.worst_s


def exact_latency(item: tuple) -> tuple[float, float]:
    """:func:`latency_of` with refined waiting points for
    ``item = (robot, cell, method, speed, payload_kg)``."""
    robot, cell, method, speed, payload = item
    return latency_of(build_cache(robot, cell, method, speed, payload), EXACT_LEVELS)


def estimate_figures(
    robot: Robot,
    cell: Cell,
    method: str,
    speed: float,
    payload_kg: float | None,
    latency: bool = False,
) -> Figures:
    """The search's figures of one cell (sort estimated; with ``latency``, the latency with
    unrefined waiting points too), in this process."""
    cache = build_cache(robot, cell, method, speed, payload_kg)
    m = game_matrix(cache.work, cache)
    f = figures(m, seed_sorts_estimate(m), exact=False)
    if latency:
        mean_s, worst_s = latency_of(cache, SEARCH_LEVELS)
        f = replace(f, latency_mean_s=mean_s, latency_worst_s=worst_s)
    return f


def exact_legs(item: tuple) -> tuple[GameMatrix, dict]:
    """The game matrix and the sort's :class:`~scara_traj.sequencing.MoveTimes` (as a
    dict) of ``item = (robot, cell, method, speed, payload_kg)``."""
    from scara_traj.config.cell import slot_name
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
    latency: bool = False,
) -> list[Figures]:
    """The exact figures of each (robot, cell), legs and sorts mapped on ``executor``; with
    ``latency``, the all-games latency too (:func:`exact_latency`, one piece per cell)."""
    from scara_traj.executor import map_ordered

    jobs = [(r, c, method, speed, payload_kg) for r, c in cells]
    legs = map_ordered(exact_legs, jobs, executor, chunksize=1)
    lat = map_ordered(exact_latency, jobs, executor, chunksize=1) if latency else None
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
        f = figures(m, s, exact=True)
        if lat is not None:
            f = replace(f, latency_mean_s=lat[i][0], latency_worst_s=lat[i][1])
        out.append(f)
    return out
