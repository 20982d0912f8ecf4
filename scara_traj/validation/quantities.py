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
    return torques_at(work, samples.q, samples.qd, samples.qdd, samples.magnet, payload_kg)


def torques_at(
    work: Workcell,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    magnet: np.ndarray,
    payload_kg: float,
) -> np.ndarray:
    """:func:`joint_torques` of joint states (n, 4) and magnet states (n,)."""
    payload: float | np.ndarray = 0.0
    if payload_kg > 0 and magnet.any():
        # One closed form, each state with its own payload (the same torques as one call per
        # payload).
        payload = payload_kg if magnet.all() else np.where(magnet, payload_kg, 0.0)
    return closed_form_torques(work.robot, q, qd, qdd, payload)


def retention_accelerations(samples: Samples, work: Workcell) -> np.ndarray:
    """The horizontal tool acceleration |(ẍ, ÿ)| [m/s²] at the samples where the magnet is
    on, 0 where it is off, shape (n,)."""
    return retention_at(work, samples.q, samples.qd, samples.qdd, samples.magnet)


def retention_at(
    work: Workcell, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, magnet: np.ndarray
) -> np.ndarray:
    """:func:`retention_accelerations` of joint states (n, 4) and magnet states (n,)."""
    geo = work.robot.geometry
    if magnet.all():
        return np.hypot(*tool_xy_acceleration(geo, q, qd, qdd))
    out = np.zeros(len(magnet))
    on = np.flatnonzero(magnet)
    if on.size:
        ax, ay = tool_xy_acceleration(geo, *(x.take(on, axis=0) for x in (q, qd, qdd)))
        out[on] = np.hypot(ax, ay)
    return out


@dataclass(frozen=True)
class Quantities:
    """The limited quantities at samples that are not joint states.

    Attributes:
        torque: :func:`joint_torques` [N·m, N·m, N, N·m], shape (n, 4).
        retention: :func:`retention_accelerations` [m/s²], shape (n,).
    """

    torque: np.ndarray
    retention: np.ndarray

    @staticmethod
    def of(samples: Samples, work: Workcell, limits: LimitSet) -> Quantities:
        """The quantities of ``samples`` under ``limits`` (its payload)."""
        return Quantities(
            joint_torques(samples, work, limits.payload_kg),
            retention_accelerations(samples, work),
        )

    def merged(self, other: Quantities, order: np.ndarray) -> Quantities:
        """Both sets of samples' quantities, rows ``order`` of this then ``other``."""
        return Quantities(
            np.concatenate([self.torque, other.torque]).take(order, axis=0),
            np.concatenate([self.retention, other.retention]).take(order),
        )


def dynamic_ratios(
    samples: Samples, work: Workcell, limits: LimitSet, jerk: bool
) -> dict[str, Ratio]:
    """Worst ratio of every rate, torque and retention bound over ``samples``.

    Keys are ``velocity J1`` … ``torque J4`` and ``retention``.
    """
    return ratios_of(samples, Quantities.of(samples, work, limits), limits, jerk)


def ratios_of(
    samples: Samples, quantities: Quantities, limits: LimitSet, jerk: bool
) -> dict[str, Ratio]:
    """:func:`dynamic_ratios` of samples whose :class:`Quantities` are known."""
    lim = limits.joints
    rules = ["velocity", "acceleration"] + (["jerk"] if jerk else []) + ["torque"]
    states = [samples.qd, samples.qdd] + ([samples.qddd] if jerk else [])
    # Row 4 rule + joint: that joint's values of that rule, at every sample.
    values = np.concatenate([x.T for x in (*states, quantities.torque)])
    bound = np.concatenate([lim.velocity, lim.acceleration] + ([lim.jerk] if jerk else []))
    bound = np.concatenate([bound, lim.effort])
    r = np.abs(values) / bound[:, None]
    at = r.argmax(axis=1)  # per row: its first worst sample
    rows = np.arange(len(bound))
    t = samples.t
    worst = zip(
        r[rows, at].tolist(),
        t.take(at).tolist(),
        values[rows, at].tolist(),
        bound.tolist(),
        strict=True,
    )
    out: dict[str, Ratio] = {}
    for c, (ratio, time_s, value, bound_c) in enumerate(worst):
        out[f"{rules[c // 4]} {JOINT_NAMES[c % 4]}"] = Ratio(ratio, time_s, value, bound_c)
    on = np.flatnonzero(samples.magnet)
    if on.size:
        a = quantities.retention.take(on)
        i = int(np.argmax(a))
        out["retention"] = Ratio(
            float(a[i] / limits.retention_accel_m_s2),
            float(t[on[i]]),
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
    return np.ascontiguousarray(use_of(s, Quantities.of(s, work, limits), limits, jerk).T)


def use_of(s: Samples, quantities: Quantities, limits: LimitSet, jerk: bool) -> np.ndarray:
    """:func:`bound_use` of samples whose :class:`Quantities` are known, transposed: shape
    (17 or 21, n), one row per quantity (numpy's fast layout; the same values)."""
    lim = limits.joints
    n = len(s.t)
    blocks = 5 if jerk else 4
    out = np.empty((4 * blocks + 1, n))
    mid = 0.5 * (lim.position_max + lim.position_min)
    half = np.maximum(0.5 * (lim.position_max - lim.position_min), 1e-300)
    out[0:4] = np.abs(by_joint(s.q) - mid[:, None]) / half[:, None]
    out[4:8] = np.abs(by_joint(s.qd)) / lim.velocity[:, None]
    out[8:12] = np.abs(by_joint(s.qdd)) / lim.acceleration[:, None]
    if jerk:
        out[12:16] = np.abs(by_joint(s.qddd)) / lim.jerk[:, None]
    out[4 * blocks - 4 : 4 * blocks] = np.abs(by_joint(quantities.torque)) / lim.effort[:, None]
    out[-1] = quantities.retention / limits.retention_accel_m_s2
    return out


def by_joint(x: np.ndarray) -> np.ndarray:
    """Per-sample joint values (n, 4) as one row per joint, (4, n) contiguous."""
    return np.ascontiguousarray(x.T)


__all__ = [
    "UNITS",
    "Quantities",
    "Ratio",
    "bound_use",
    "by_joint",
    "dynamic_ratios",
    "joint_torques",
    "ratios_of",
    "retention_accelerations",
    "retention_at",
    "torques_at",
    "unit",
    "use_of",
]
