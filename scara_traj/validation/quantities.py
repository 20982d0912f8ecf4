"""The limited quantities of a trajectory at its samples: joint torques (payload added while
the magnet is on), the worst use of every bound (:class:`Ratio`) and the use of every bound at
every sample (:func:`bound_use`, what the peak search of :mod:`scara_traj.validation.peaks`
maximises)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scara_traj.cell import Workcell
from scara_traj.config import JOINT_NAMES
from scara_traj.dynamics import closed_form_torques
from scara_traj.kinematics import tool_xy_acceleration
from scara_traj.trajectory import Samples
from scara_traj.validation.limits import LimitSet

UNITS = {
    "velocity": ("rad/s", "m/s"),
    "acceleration": ("rad/s^2", "m/s^2"),
    "jerk": ("rad/s^3", "m/s^3"),
    "torque": ("N*m", "N"),
    "position": ("rad", "m"),
}
"""Units of each rule's values: (revolute joints, J3)."""


def unit(rule: str, j: int) -> str:
    """The unit of ``rule``'s values on joint index ``j`` (J3, index 2, is prismatic)."""
    return UNITS[rule][1 if j == 2 else 0]


@dataclass(frozen=True)
class Ratio:
    """Worst use of one bound: value / bound at its worst sample.

    Attributes:
        ratio: max |value| / bound (1.0 = exactly at the bound).
        time_s: When the worst sample occurs [s].
        value: The worst value (signed).
        bound: The bound.
    """

    ratio: float
    time_s: float
    value: float
    bound: float


def joint_torques(samples: Samples, work: Workcell, payload_kg: float) -> np.ndarray:
    """Joint torques/forces at samples, payload added while the magnet is on, (n, 4)."""
    tau = closed_form_torques(work.robot, samples.q, samples.qd, samples.qdd, 0.0)
    if np.any(samples.magnet) and payload_kg > 0:
        m = samples.magnet
        tau[m] = closed_form_torques(
            work.robot, samples.q[m], samples.qd[m], samples.qdd[m], payload_kg
        )
    return tau


def dynamic_ratios(
    samples: Samples, work: Workcell, limits: LimitSet, jerk: bool
) -> dict[str, Ratio]:
    """Worst ratio of every rate, torque and retention bound over ``samples``.

    Keys are ``velocity J1`` … ``torque J4`` and ``retention``.
    """
    out: dict[str, Ratio] = {}
    checks = [("velocity", samples.qd, limits.joints.velocity)]
    checks.append(("acceleration", samples.qdd, limits.joints.acceleration))
    if jerk:
        checks.append(("jerk", samples.qddd, limits.joints.jerk))
    checks.append(("torque", joint_torques(samples, work, limits.payload_kg), limits.joints.effort))
    for rule, values, bound in checks:
        r = np.abs(values) / bound
        for j, name in enumerate(JOINT_NAMES):
            i = int(np.argmax(r[:, j]))
            out[f"{rule} {name}"] = Ratio(
                float(r[i, j]), float(samples.t[i]), float(values[i, j]), float(bound[j])
            )
    if np.any(samples.magnet):
        m = samples.magnet
        ax, ay = tool_xy_acceleration(
            work.robot.geometry, samples.q[m], samples.qd[m], samples.qdd[m]
        )
        a = np.hypot(ax, ay)
        i = int(np.argmax(a))
        out["retention"] = Ratio(
            float(a[i] / limits.retention_accel_m_s2),
            float(samples.t[m][i]),
            float(a[i]),
            limits.retention_accel_m_s2,
        )
    else:
        out["retention"] = Ratio(0.0, 0.0, 0.0, limits.retention_accel_m_s2)
    return out


def bound_use(s: Samples, work: Workcell, limits: LimitSet, jerk: bool) -> np.ndarray:
    """Use of every limited quantity at every sample, shape (n, 17 or 21), 1.0 = at the bound.

    Columns, per joint J1…J4: position (distance from the range's middle over half the range),
    velocity, acceleration, jerk (``jerk`` only), torque; then retention (the horizontal tool
    acceleration while the magnet is on, over the magnet's bound; 0 while it is off).
    """
    lim = limits.joints
    mid = 0.5 * (lim.position_max + lim.position_min)
    half = np.maximum(0.5 * (lim.position_max - lim.position_min), 1e-300)
    cols = [np.abs(s.q - mid) / half, np.abs(s.qd) / lim.velocity, np.abs(s.qdd) / lim.acceleration]
    if jerk:
        cols.append(np.abs(s.qddd) / lim.jerk)
    cols.append(np.abs(joint_torques(s, work, limits.payload_kg)) / lim.effort)
    ret = np.zeros((len(s.t), 1))
    if np.any(s.magnet):
        m = s.magnet
        ax, ay = tool_xy_acceleration(work.robot.geometry, s.q[m], s.qd[m], s.qdd[m])
        ret[m, 0] = np.hypot(ax, ay) / limits.retention_accel_m_s2
    return np.hstack(cols + [ret])


__all__ = ["UNITS", "Ratio", "bound_use", "dynamic_ratios", "joint_torques", "unit"]
