"""The order of the sort and the game's slots, optimised on real leg durations.

After a game the board holds pawns on some circles and each player has as many empty storage
slots as pawns on the grid. The robot starts at rest at clearance height above ``start`` and
moves every pawn to an empty slot of its owner. The sort cycle is

    Σ_pawns [empty leg to the circle + dwell + carrying leg to the slot + dwell] + final depart

where the first empty leg starts at clearance height above ``start`` and every later one at the
previous slot (down). Every duration is the real duration of the leg timed by the chosen
method through a :class:`~scara_traj.timing.LegCache` (docs/sequencing.md). By concern:

* :mod:`~scara_traj.sequencing.times`: the move-time matrix :class:`MoveTimes`, tabulated
  once by :func:`move_times`;
* :mod:`~scara_traj.sequencing.problem`: one board's sort problem (:func:`sort_times`, the
  checked empty slots), :class:`SortResult` and the report's order (:func:`seed_sort`);
* :mod:`~scara_traj.sequencing.milp`: :func:`optimise_sort`, the MILP in
  ``casadi.Opti('conic')`` (HiGHS or CBC) in its ``flow`` or ``positional`` formulation;
* :mod:`~scara_traj.sequencing.dp`: :func:`dp_sort`, the independent exact reference;
* :mod:`~scara_traj.sequencing.slots`: :func:`optimise_game_slots`, which full slot every
  placed pawn of a game is taken from, exactly.

The speed sweep of ``scara-traj sort`` lives with the CLI (:mod:`scara_traj.cli.sweep`).
"""

from __future__ import annotations

from scara_traj.sequencing.dp import dp_sort
from scara_traj.sequencing.milp import FORMULATIONS, SOLVERS, optimise_sort
from scara_traj.sequencing.problem import (
    SortResult,
    require_empty_slots,
    seed_sort,
    seed_sort_time,
    sort_times,
)
from scara_traj.sequencing.slots import (
    GameSlots,
    PlannedSlots,
    game_cycle_time,
    game_slot_jobs,
    optimise_game_slots,
)
from scara_traj.sequencing.times import START, MoveTimes, move_times

__all__ = [
    "FORMULATIONS",
    "SOLVERS",
    "START",
    "GameSlots",
    "MoveTimes",
    "PlannedSlots",
    "SortResult",
    "require_empty_slots",
    "dp_sort",
    "game_cycle_time",
    "game_slot_jobs",
    "move_times",
    "optimise_game_slots",
    "optimise_sort",
    "seed_sort",
    "seed_sort_time",
    "sort_times",
]
