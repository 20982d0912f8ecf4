"""The legs a cycle or a sort will ask for, timed beforehand in worker processes.

The ``optimal`` slot policy and the ``optimal`` sort compare every candidate leg (a full game
and its sort: about 230 legs), and the minimum-time methods (``ocp``, ``ocp-jerk``) spend
some 25–40 ms of ipopt on each. Timing them one by one as the planners ask
would leave all but one core idle, so the planners are first run on a cheap stand-in method
(``seed``, milliseconds a leg) to learn which legs they ask for; those are then timed at once
by :func:`scara_traj.timing.fill_caches` in a pool of worker processes, and stored. The real run
finds them in its :class:`~scara_traj.timing.LegCache`; the few legs only its own choices
lead to (other empty slots for the sort) are timed as it asks.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from scara_traj.cell import Workcell
from scara_traj.game import Board
from scara_traj.planner import Leg
from scara_traj.timing import LegCache
from scara_traj.timing.fill import fill_cache
from scara_traj.validation import LimitSet

PROXY = "seed"
"""The stand-in method whose planning shows which legs a cycle asks for."""


def cycle_legs(
    work: Workcell,
    moves: Sequence[int],
    limits: LimitSet,
    policy: str = "seed",
    order: str = "seed",
    proxy: str = PROXY,
    cache: LegCache | None = None,
) -> tuple[Leg, ...]:
    """Every leg that planning and timing a game and its sort asks for, with ``proxy``'s
    leg timings (the candidates of the optimal choices included).

    ``cache``: a cache of ``proxy``'s (under ``limits``) whose legs are reused and which keeps
    the ones timed here (default: a new one); the legs returned are those it holds after.

    Raises:
        InvalidMoveError: for an illegal transcript.
        ParameterError: for an unknown method, policy or order, or a cache of another method.
    """
    from scara_traj.cycle import plan_cycle
    from scara_traj.errors import ParameterError

    if cache is None:
        cache = LegCache(work, proxy, limits, store=False)
    elif cache.method != proxy or cache.limits is not limits:
        raise ParameterError(
            "cache", cache.method, problem=f"cycle_legs needs a cache of {proxy} at these limits"
        )
    plan = plan_cycle(work, moves, cache, policy, order)
    for part in (plan.game, plan.sort):
        for leg in part.legs if part is not None else ():
            cache.leg(leg)
    return cache.legs()


def sort_legs(
    work: Workcell,
    board: Board,
    limits: LimitSet,
    start: str,
    empty_slots: Iterable[str],
    proxy: str = PROXY,
) -> tuple[Leg, ...]:
    """Every leg of the move-time matrix of a sort (what the MILP and the report's order
    choose from), with ``proxy``'s timings.

    Raises:
        InvalidMoveError: for a bad board, start or slots.
    """
    from scara_traj.sequencing import sort_times

    cache = LegCache(work, proxy, limits, store=False)
    sort_times(work, board, cache, start, tuple(empty_slots))
    return cache.legs()


def fill_cycle(
    cache: LegCache,
    moves: Sequence[int],
    policy: str = "seed",
    order: str = "seed",
    workers: int | None = None,
    progress: Any | None = None,
) -> int:
    """Time, in worker processes, the legs a cycle will ask ``cache`` for — when its method
    is :attr:`~scara_traj.timing.TimingMethod.prefilled` (else nothing: the method is fast).
    Returns the number of legs timed; ``progress`` as :func:`~scara_traj.timing.fill_caches`
    takes it."""
    if not cache.timing_method.prefilled:
        return 0
    legs = cycle_legs(cache.work, moves, cache.limits, policy, order)
    return fill_cache(cache, legs, workers, progress=progress)


def fill_sort(
    cache: LegCache,
    board: Board,
    start: str,
    empty_slots: Iterable[str],
    workers: int | None = None,
    progress: Any | None = None,
) -> int:
    """Time, in worker processes, the legs of a sort's move-time matrix — when ``cache``'s
    method is :attr:`~scara_traj.timing.TimingMethod.prefilled`. Returns the number of legs
    timed; ``progress`` as :func:`~scara_traj.timing.fill_caches` takes it."""
    if not cache.timing_method.prefilled:
        return 0
    legs = sort_legs(cache.work, board, cache.limits, start, empty_slots)
    return fill_cache(cache, legs, workers, progress=progress)


__all__ = ["PROXY", "cycle_legs", "fill_cycle", "fill_sort", "sort_legs"]
