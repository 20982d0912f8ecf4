"""scara-traj: plan, time, check and export SCARA pick-and-place motions."""

from scara_traj.cell import Location, Workcell
from scara_traj.config import Cell, JointLimits, Robot, load_cell, load_robot
from scara_traj.errors import (
    ConfigError,
    InfeasibleError,
    InvalidMoveError,
    LimitViolation,
    ScaraTrajError,
    UnreachableError,
)
from scara_traj.kinematics import forward, inverse

__version__ = "0.1.0"

__all__ = [
    "Cell",
    "ConfigError",
    "InfeasibleError",
    "InvalidMoveError",
    "JointLimits",
    "LimitViolation",
    "Location",
    "Robot",
    "ScaraTrajError",
    "UnreachableError",
    "Workcell",
    "__version__",
    "forward",
    "inverse",
    "load_cell",
    "load_robot",
]
