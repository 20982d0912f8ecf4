"""The layout search: CMA-ES (the ``cma`` package) over a :class:`~scara_traj.layout.space.Space`.

The objective is a sum of validated leg times, not smooth in the parameters, so the search is
derivative-free and population-based: each generation's candidates are evaluated in parallel
through :func:`~scara_traj.executor.map_ordered` (any executor, results in order, so a run is
the same on one process, a pool or a Dask cluster). It starts from the input cell's layout
(injected as the first candidate) with a fixed seed; infeasible candidates cost no leg timing
(:mod:`scara_traj.layout.constraints`). The before and after figures are exact
(:func:`~scara_traj.layout.evaluate.exact_figures`); should the search's best be worse than
the input cell by the exact figure (the search ranks by estimates), the input cell is
returned.
"""

from __future__ import annotations

import importlib.util
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from scara_traj.config import Cell, Robot
from scara_traj.errors import LayoutError, ParameterError
from scara_traj.layout.evaluate import (
    Evaluation,
    Figures,
    estimate_figures,
    evaluate_vector,
    exact_figures,
    init_search,
)
from scara_traj.layout.objective import OBJECTIVES
from scara_traj.layout.space import Layout, LayoutSpec, build_space, layout_cell

DEFAULT_EVALUATIONS = 200
"""Default evaluation budget of the search (20 generations of 10 for the rows)."""

Progress = Callable[[int, int, float], None]
"""``progress(evaluations_done, budget, best_objective_s)`` after each generation; the
evaluations done are the search's candidates, as the budget counts them (the input cell's
evaluation is not one of them)."""


@dataclass(frozen=True)
class LayoutResult:
    """An optimised layout and what it gains.

    Attributes:
        robot: Robot name.
        cell: The optimised cell (board frame; write it with
            :func:`~scara_traj.layout.cell_yaml.cell_yaml`).
        layout: The optimised layout (table frame).
        seed_layout: The input cell's layout (table frame).
        names: Parameter names.
        vector: The optimised parameters.
        before: Exact figures of the input cell.
        after: Exact figures of the optimised cell.
        search_best_s: The search's estimate of the optimum's objective.
        evaluations: Candidates of the search evaluated: the budget asked for, exactly. The
            input cell's layout is evaluated besides, once, and is not counted.
        generations: CMA-ES generations (the last one cut to the budget when the budget is
            not a whole number of generations).
        wall_s: Wall time of the whole run [s].
        method: Timing method.
        speed: Speed factor.
        payload_kg: Carried mass (None: the pawn's).
        objective: ``mean``, ``worst`` or ``latency``.
        storage: The storage arrangement.
        seed: Random seed of the search.
    """

    robot: str
    cell: Cell
    layout: Layout
    seed_layout: Layout
    names: tuple[str, ...]
    vector: tuple[float, ...]
    before: Figures
    after: Figures
    search_best_s: float
    evaluations: int
    generations: int
    wall_s: float
    method: str
    speed: float
    payload_kg: float | None
    objective: str
    storage: str
    seed: int

    @property
    def gain_pct(self) -> float:
        """Reduction of the objective, before to after, in [%]."""
        b, a = self.before.value(self.objective), self.after.value(self.objective)
        return 100.0 * (1.0 - a / b)


def require_objective(objective: str) -> None:
    """Refuse an unknown objective, and ``latency`` without :mod:`scara_traj.latency`.

    Raises:
        ParameterError: for an unknown objective or an unavailable one.
    """
    if objective not in OBJECTIVES:
        raise ParameterError("layout objective", objective, OBJECTIVES)
    if objective == "latency" and importlib.util.find_spec("scara_traj.latency") is None:
        raise ParameterError(
            "layout objective (latency needs scara_traj.latency, not installed)",
            objective,
            ("mean", "worst"),
        )


def _search(
    es: Any,
    space: Any,
    popsize: int,
    evaluations: int,
    executor: Any,
    initargs: tuple,
    progress: Progress | None,
) -> tuple[tuple[float, np.ndarray, Evaluation] | None, int, int, list[Evaluation]]:
    """Run CMA-ES ``es`` over ``space`` for ``evaluations`` candidates (the input cell rides
    along with the first generation, outside the budget): (best (objective [s], vector,
    evaluation) or None, candidates evaluated, generations, the last generation's evaluations).
    """
    from scara_traj.executor import map_ordered

    best: tuple[float, np.ndarray, Evaluation] | None = None
    done = generations = 0  # done: the search's candidates, which the budget counts
    while done < evaluations:
        xs = es.ask()
        # The last generation may be cut to the budget: evaluated, never told (the search
        # ends with it), so a budget of whole generations runs as it always did.
        xs = xs[: evaluations - done]
        # The seed itself rides along with the first generation (cma's bound handling moves
        # an injected point slightly): the search never returns worse than where it started.
        # It is the input cell, not a candidate: outside the budget and the count.
        extra = [space.seed] if generations == 0 else []
        evals: list[Evaluation] = map_ordered(
            evaluate_vector,
            [tuple(map(float, x)) for x in [*xs, *extra]],
            executor,
            chunksize=1,
            initializer=init_search,
            initargs=initargs,
        )
        if len(xs) == popsize:
            es.tell(xs, [e.objective_s for e in evals[: len(xs)]])
        for x, e in zip([*xs, *extra], evals, strict=True):
            if e.feasible and (best is None or e.objective_s < best[0]):
                best = (e.objective_s, np.array(x, float), e)
        done += len(xs)
        generations += 1
        if progress is not None:
            progress(done, evaluations, best[0] if best else float("nan"))
    return best, done, generations, evals


def _figures(
    robot: Robot,
    cell: Cell,
    out_cell: Cell,
    method: str,
    speed: float,
    payload_kg: float | None,
    objective: str,
    executor: Any,
    exact: bool,
) -> tuple[Any, Any]:
    """The before/after figures of the input and the found cell: exact (the DP sort over the
    958 terminal boards, on ``executor``) or the search's estimate."""
    latency = objective == "latency"
    if exact:
        before, after = exact_figures(
            [(robot, cell), (robot, out_cell)],
            method,
            speed,
            payload_kg,
            executor,
            latency=latency,
        )
    else:
        before, after = (
            estimate_figures(robot, c, method, speed, payload_kg, latency) for c in (cell, out_cell)
        )
    return before, after


def _strategy(space: Any, popsize: int, seed: int) -> Any:
    """CMA-ES over ``space`` (its scales and bounds) from its seed vector, which is injected
    so that the first generation evaluates it."""
    import cma

    opts = {
        "CMA_stds": space.scale.tolist(),
        "bounds": [space.lower.tolist(), space.upper.tolist()],
        "seed": int(seed) + 1,  # cma takes 0 as "seed from the clock"
        "popsize": popsize,
        "verbose": -9,
    }
    es = cma.CMAEvolutionStrategy(space.seed.tolist(), 1.0, opts)
    es.inject([space.seed.tolist()], force=True)
    return es


def optimise_layout(
    robot: Robot,
    cell: Cell,
    spec: LayoutSpec,
    method: str = "toppra",
    speed: float = 1.0,
    payload_kg: float | None = None,
    objective: str = "mean",
    evaluations: int = DEFAULT_EVALUATIONS,
    seed: int = 0,
    executor: Any = None,
    progress: Progress | None = None,
    exact: bool = True,
) -> LayoutResult:
    """Search the layout of ``cell`` minimising the all-games cycle for ``robot``.

    Args:
        robot: The robot.
        cell: The cell to start from (its frame is the table frame).
        spec: What may move, and the constraints.
        method: Timing method of every leg.
        speed: Speed factor.
        payload_kg: Carried mass (default the pawn's).
        objective: ``mean``, ``worst`` or ``latency`` (the mean pre-positioned latency,
            :data:`~scara_traj.layout.objective.OBJECTIVES`).
        evaluations: Budget of candidates, evaluated exactly (at least one generation; a
            last generation is cut to what remains of it, and not told to CMA-ES); the seed
            layout is evaluated once more, with the first generation, outside the budget.
        seed: Seed of the search (the same seed gives the same run on any executor).
        executor: Where the evaluations run (:func:`~scara_traj.executor.map_ordered`).
        progress: Called after every generation.
        exact: Whether the before/after figures use the exact sort (DP over the 958
            terminal boards, mapped on ``executor``); else the search's estimate.

    Raises:
        ParameterError: for an unknown objective, arrangement or method.
        LayoutError: for a 3×3-only request on another grid, a board that cannot fit, or
            no feasible layout within the budget.
    """

    from scara_traj.timing import get_method

    t0 = time.perf_counter()
    require_objective(objective)
    get_method(method)
    if cell.grid_size != 3:
        raise LayoutError(
            f"the all-games cycle is for the 3x3 game (cell {cell.name} is "
            f"{cell.grid_size}x{cell.grid_size})"
        )
    space = build_space(cell, spec)
    popsize = 4 + int(3 * np.log(len(space.seed)))
    if evaluations < popsize:
        raise LayoutError(
            f"--evaluations must be at least one generation of {popsize} (got {evaluations})"
        )
    es = _strategy(space, popsize, seed)
    initargs = (robot, cell, spec, method, speed, payload_kg, objective)
    best, done, generations, evals = _search(
        es, space, popsize, evaluations, executor, initargs, progress
    )
    if best is None:
        reason = min(evals, key=lambda e: e.objective_s).reason
        raise LayoutError(f"no feasible layout in {done} evaluations (closest: {reason})")
    from scara_traj.layout.space import layout_of

    layout = space.decode(best[1])
    out_cell = layout_cell(cell, layout)
    before, after = _figures(
        robot, cell, out_cell, method, speed, payload_kg, objective, executor, exact
    )
    vector = best[1]
    if after.value(objective) > before.value(objective):
        # The estimates ranked a worse cell first: the input cell is the best one known.
        out_cell, layout, vector, after = cell, layout_of(cell), space.seed, before

    return LayoutResult(
        robot.name,
        out_cell,
        layout,
        layout_of(cell),
        space.names,
        tuple(map(float, vector)),
        before,
        after,
        best[0],
        done,
        generations,
        time.perf_counter() - t0,
        method,
        speed,
        payload_kg,
        objective,
        spec.storage,
        seed,
    )
