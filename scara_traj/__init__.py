"""scara-traj: plan, time, check and export SCARA pick-and-place motions.

The public API is what a user needs to run the main job and extend it — load the configs,
build the workcell, plan and time a game and its sort, validate and export the trajectory,
register a timing method of one's own (docs/user-guide.md, "As a library"). Everything else is
reached through its module: the game rules in :mod:`scara_traj.game`, planning in
:mod:`scara_traj.planner`, the sort optimiser in :mod:`scara_traj.sequencing` (CasADi),
plotting in :mod:`scara_traj.plotting` (matplotlib), every export format in
:mod:`scara_traj.export`, the errors in :mod:`scara_traj.errors`.
"""

from scara_traj._version import __version__
from scara_traj.cell import Workcell
from scara_traj.config import Cell, Robot, load_cell, load_robot
from scara_traj.cycle import CycleTiming, plan_cycle, time_cycle
from scara_traj.errors import ScaraTrajError
from scara_traj.export import to_csv, to_json
from scara_traj.timing import LegCache, time_leg, time_plan
from scara_traj.timing.registry import TimingMethod, method_names, register
from scara_traj.trajectory import Trajectory
from scara_traj.validation import LimitSet, ValidationReport, limit_set, validate

__all__ = [
    "Cell",
    "CycleTiming",
    "LegCache",
    "LimitSet",
    "Robot",
    "ScaraTrajError",
    "TimingMethod",
    "Trajectory",
    "ValidationReport",
    "Workcell",
    "__version__",
    "limit_set",
    "load_cell",
    "load_robot",
    "method_names",
    "plan_cycle",
    "register",
    "time_cycle",
    "time_leg",
    "time_plan",
    "to_csv",
    "to_json",
    "validate",
]
