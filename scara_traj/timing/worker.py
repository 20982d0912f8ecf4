"""The worker side of :func:`scara_traj.timing.fill_caches`: per-process leg caches.

:func:`init` runs once in every worker process of the pool (and once in the calling process
when the pool is a single worker): it builds the workcell from the robot and cell configs,
which pickle (a :class:`~scara_traj.cell.Workcell` does not), and one
:class:`~scara_traj.timing.LegCache` per (method, limits, store folder). :func:`time_item`
times one leg and returns it as plain values (:meth:`~scara_traj.trajectory.Trajectory.to_dict`),
which are exact and pickle; the cache stores it as it goes.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from scara_traj.cell import Workcell
from scara_traj.config import Cell, Robot
from scara_traj.errors import ScaraTrajError
from scara_traj.planner import Leg
from scara_traj.validation import LimitSet

_CACHES: list = []
"""This process's caches, one per spec of :func:`init` (per-process state of the pool)."""


def init(robot: Robot, cell: Cell, specs: Sequence[tuple[str, LimitSet, Path | None]]) -> None:
    """Build this process's workcell and one cache per (method, limits, store folder)."""
    from scara_traj.timing.legs import LegCache

    work = Workcell.build(robot, cell)
    _CACHES[:] = [
        LegCache(work, method, limits, store=root if root is not None else False)
        for method, limits, root in specs
    ]


def time_item(item: tuple[int, Leg]) -> dict | None:
    """Time leg ``item[1]`` with cache ``item[0]``: its payload, or None when the leg has no
    valid timing or its trajectory cannot be turned into a payload."""
    index, leg = item
    try:
        traj = _CACHES[index].leg(leg)
    except ScaraTrajError:
        return None
    return traj.to_dict()


__all__ = ["init", "time_item"]
