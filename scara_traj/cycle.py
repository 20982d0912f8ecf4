"""A game and its sort, planned and timed end to end (what the CLI exports, plots, benches).

Game cycle: from the start pose to the final depart after the last placement. Sort cycle:
from there to the final depart after the last pawn is stored (docs/timing.md). The slot
policy of the game (``seed`` or ``optimal``) and the order of the sort (``seed`` or
``optimal``) are parameters; ``optimal`` uses :mod:`scara_traj.sequencing`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from scara_traj.cell import Workcell
from scara_traj.errors import InvalidMoveError, ParameterError
from scara_traj.planner import Plan, plan_jobs
from scara_traj.tasks import SLOT_POLICIES, Job, game_with_jobs, sort_jobs_seed
from scara_traj.timing import LegCache, get_method, time_plan
from scara_traj.trajectory import Trajectory, concatenate
from scara_traj.validation import LimitSet

PARTS: tuple[str, ...] = ("game", "sort", "both")
"""What :meth:`CycleTiming.part` returns."""
ORDERS: tuple[str, ...] = ("seed", "optimal")
"""Sort orders: the report's, or the one :mod:`scara_traj.sequencing` optimises."""
POLICIES: tuple[str, ...] = tuple(dict.fromkeys((*SLOT_POLICIES, "optimal")))
"""Slot policies of the game by name: the named ones of :mod:`scara_traj.tasks`, and
``optimal`` (chosen per transcript by :mod:`scara_traj.sequencing`)."""


PLANS: tuple[str, ...] = ("seed", "optimal")
"""A plan by name: the slot policy and the sort order together, both the report's (``seed``) or
both optimised (``optimal``)."""


def own_plan(method: str) -> tuple[str, str]:
    """The (slot policy, sort order) a method is timed with when none is given: the report's
    slots and order for a stop-and-go baseline (the report's strategy whole), the optimal ones
    for every other method. ``bench``, ``export``, ``plot``, ``animate``, ``sort`` and ``cache
    prefill`` share this default (docs/user-guide.md).

    Raises:
        ParameterError: for an unknown method.
    """
    plan = "seed" if get_method(method).is_baseline else "optimal"
    return (plan, plan)


def plan_choice(
    method: str, plan: str | None = None, policy: str | None = None, order: str | None = None
) -> tuple[str, str]:
    """The (slot policy, sort order) of a timed command: ``policy`` and ``order`` where given,
    else ``plan``'s, else :func:`own_plan`'s.

    Raises:
        ParameterError: for an unknown method or plan.
    """
    if plan is not None and plan not in PLANS:
        raise ParameterError("plan", plan, PLANS)
    own = (plan, plan) if plan is not None else own_plan(method)
    return (policy or own[0], order or own[1])


@dataclass(frozen=True)
class CyclePlan:
    """The jobs and plans of a game and its sort.

    Attributes:
        game_jobs: One job per placement.
        sort_jobs: The sort's jobs (empty when the board is empty).
        game: The game's plan (from above the cell's start location).
        sort: The sort's plan (from above the last circle played), or None for an empty
            board.
        board: The final board as its 9-character string.
    """

    game_jobs: tuple[Job, ...]
    sort_jobs: tuple[Job, ...]
    game: Plan
    sort: Plan | None
    board: str


def plan_cycle(
    work: Workcell,
    moves: Sequence[int],
    cache: LegCache,
    policy: str = "seed",
    order: str = "seed",
) -> CyclePlan:
    """Plan a game from ``moves`` and the sort that clears its board.

    The sort clears whatever the transcript leaves on the board, over or not (the ``sort``
    subcommand has ``--require-terminal`` for a strict check).

    Args:
        work: Robot and cell.
        moves: Circle numbers in play order.
        cache: Leg timings of the method and limits the cycle will be timed with (the
            ``optimal`` choices are optimised for them).
        policy: Slot policy of the game: one of :data:`POLICIES` (``seed`` or ``optimal``),
            or a :class:`~scara_traj.tasks.SlotPolicy` object.
        order: Sort order: ``seed`` (the report's) or ``optimal``.

    Raises:
        InvalidMoveError: for an illegal transcript.
        ParameterError: for an unknown policy or order.
    """
    if order not in ORDERS:
        raise ParameterError("sort order", order, ORDERS)
    if isinstance(policy, str) and policy not in POLICIES:
        raise ParameterError("slot policy", policy, POLICIES)
    if policy == "optimal":
        from scara_traj.sequencing import optimise_game_slots

        seed_plan = game_with_jobs(work, moves, "seed")
        slots = optimise_game_slots(work, seed_plan.game.moves, cache).slots
        jobs = tuple(
            Job(slot, job.place, job.player)
            for slot, job in zip(slots, seed_plan.jobs, strict=True)
        )
        state = seed_plan.state.__class__.start(work)
        for job in jobs:
            state = state.apply(job)
        game = seed_plan.game
    else:
        gp = game_with_jobs(work, moves, policy)
        jobs, state, game = gp.jobs, gp.state, gp.game
    game_plan = plan_jobs(work, jobs)
    board = game.final
    if not any(board.cells):
        return CyclePlan(jobs, (), game_plan, None, str(board))
    empty = [s for p in (1, 2) for s in state.empty_slots(p)]
    start = game_plan.end.name
    if order == "optimal":
        from scara_traj.sequencing import optimise_sort

        sort_jobs = optimise_sort(work, board, cache, start=start, empty_slots=empty).jobs
    else:
        sort_jobs = sort_jobs_seed(work, board, empty)
    return CyclePlan(
        jobs, tuple(sort_jobs), game_plan, plan_jobs(work, sort_jobs, start), str(board)
    )


@dataclass(frozen=True)
class CycleTiming:
    """A timed game and sort.

    Attributes:
        plan: What was timed.
        game: The game cycle's trajectory.
        sort: The sort cycle's trajectory, or None when the board is empty.
    """

    plan: CyclePlan
    game: Trajectory
    sort: Trajectory | None

    @property
    def game_s(self) -> float:
        """Game cycle time [s]."""
        return self.game.duration_s

    @property
    def sort_s(self) -> float:
        """Sort cycle time [s] (0 without a sort)."""
        return self.sort.duration_s if self.sort is not None else 0.0

    def part(self, part: str) -> Trajectory:
        """The trajectory of ``game``, ``sort`` or ``both``.

        Raises:
            InvalidMoveError: for the sort of an empty board.
            ParameterError: for an unknown part.
        """
        if part not in PARTS:
            raise ParameterError("part", part, PARTS)
        if part == "game":
            return self.game
        if self.sort is None:
            raise InvalidMoveError(f"the board {self.plan.board} is empty: there is no sort")
        return self.sort if part == "sort" else concatenate([self.game, self.sort])


def time_cycle(
    work: Workcell,
    moves: Sequence[int],
    method: str,
    limits: LimitSet,
    policy: str = "seed",
    order: str = "seed",
    cache: LegCache | None = None,
    validate: bool = True,
) -> CycleTiming:
    """Plan and time a game and its sort; every trajectory is densely validated.

    With ``validate`` False the game and the sort are not validated here (each leg was): for
    a caller that validates them itself and keeps the reports (``bench``'s active limits).

    Raises:
        InvalidMoveError: for an illegal transcript.
        ParameterError: for an unknown method, policy or order.
        InfeasibleError: when a leg has no valid timing under these limits.
    """
    cache = cache or LegCache(work, method, limits)
    plan = plan_cycle(work, moves, cache, policy, order)
    game = time_plan(plan.game, work, method, limits, cache, validate)
    sort = time_plan(plan.sort, work, method, limits, cache, validate) if plan.sort else None
    return CycleTiming(plan, game, sort)
