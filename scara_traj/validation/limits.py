"""The limits a trajectory is timed for and validated against: the robot's joint limits scaled
by the speed factor, the payload and the cell's payload-retention bound."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scara_traj.cell import Workcell
from scara_traj.config import JointLimits
from scara_traj.errors import ConfigError


@dataclass(frozen=True)
class LimitSet:
    """Everything a trajectory is timed for and checked against.

    Attributes:
        joints: Joint limits, already scaled by the speed factor.
        speed: The speed factor k that scaled them.
        payload_kg: Mass carried while the magnet is on [kg].
        retention_accel_m_s2: Bound on the horizontal tool acceleration while carrying
            [m/s²]; never scaled.
    """

    joints: JointLimits
    speed: float
    payload_kg: float
    retention_accel_m_s2: float


def limit_set(work: Workcell, speed: float = 1.0, payload_kg: float | None = None) -> LimitSet:
    """The limits of ``work`` at speed factor ``speed``, carrying ``payload_kg``.

    Args:
        work: Robot and cell.
        speed: Speed factor in [0.01, 1] (config.MIN_SPEED … 1).
        payload_kg: Carried mass; defaults to the cell's pawn mass.

    Raises:
        ConfigError: for a speed outside [0.01, 1] or a payload outside [0, robot max].
    """
    pay = work.cell.pawn_mass_kg if payload_kg is None else payload_kg
    if not (np.isfinite(pay) and 0 <= pay <= work.robot.payload_max_kg):
        raise ConfigError(
            "payload", "", f"must be in 0..{work.robot.payload_max_kg:g} kg (got {pay!r})"
        )
    return LimitSet(
        work.robot.limits.scaled(speed), float(speed), float(pay), work.cell.retention_accel_m_s2
    )


__all__ = ["LimitSet", "limit_set"]
