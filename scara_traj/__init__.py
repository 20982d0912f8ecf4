"""scara-traj: plan, time, check and export SCARA pick-and-place motions.

The public API: configs and the workcell, kinematics, the game and its jobs, planning, the
timing methods, the Trajectory type and its validation, and the game+sort cycle. The sort
optimiser lives in :mod:`scara_traj.sequencing` (it imports CasADi), plotting in
:mod:`scara_traj.plotting` (matplotlib), exports in :mod:`scara_traj.export`.
"""

from scara_traj.cell import Location, Workcell
from scara_traj.config import Cell, JointLimits, Robot, load_cell, load_robot
from scara_traj.cycle import CycleTiming, plan_cycle, time_cycle
from scara_traj.errors import (
    BudgetError,
    ConfigError,
    ExportError,
    InfeasibleError,
    InvalidMoveError,
    LatencyError,
    LimitViolation,
    ParameterError,
    ScaraTrajError,
    UnreachableError,
)
from scara_traj.game import Board, Game, best_move, parse_transcript, replay
from scara_traj.kinematics import forward, inverse
from scara_traj.planner import Leg, Plan, make_leg, place_of, plan_jobs, plan_moves
from scara_traj.tasks import Job, game_jobs, sort_jobs_seed
from scara_traj.timing import METHODS, LegCache, time_leg, time_plan
from scara_traj.trajectory import SegmentInfo, Trajectory, concatenate
from scara_traj.validate import LimitSet, ValidationReport, limit_set, validate

__version__ = "0.2.0"

__all__ = [
    "METHODS",
    "Board",
    "BudgetError",
    "Cell",
    "ConfigError",
    "CycleTiming",
    "ExportError",
    "Game",
    "InfeasibleError",
    "InvalidMoveError",
    "Job",
    "JointLimits",
    "LatencyError",
    "Leg",
    "LegCache",
    "LimitSet",
    "LimitViolation",
    "Location",
    "ParameterError",
    "Plan",
    "Robot",
    "ScaraTrajError",
    "SegmentInfo",
    "Trajectory",
    "UnreachableError",
    "ValidationReport",
    "Workcell",
    "__version__",
    "best_move",
    "concatenate",
    "forward",
    "game_jobs",
    "inverse",
    "limit_set",
    "load_cell",
    "load_robot",
    "make_leg",
    "parse_transcript",
    "place_of",
    "plan_cycle",
    "plan_jobs",
    "plan_moves",
    "replay",
    "sort_jobs_seed",
    "time_cycle",
    "time_leg",
    "time_plan",
    "validate",
]
