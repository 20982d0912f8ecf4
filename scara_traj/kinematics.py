"""Closed-form SCARA kinematics of the report (eq. 5–7), vectorised.

Joint vectors are ``q = (J1, J2, J3, J4)`` in [rad, rad, m, rad]; tool poses are
``(x, y, z, theta)`` in [m, m, m, rad] in the robot frame (origin on the J1 axis at table
height, z up). With ``c12 = cos(J1 + J2)``::

    x = l1 c1 + l2 c12,   y = l1 s1 + l2 s12,   z = h2 - J3,   theta = J1 + J2 + J4

Every function accepts arrays of shape (..., 4) and broadcasts over the leading axes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scara_traj.config import ARM_CONFIGS, JOINT_NAMES, Geometry, JointLimits
from scara_traj.errors import UnreachableError

BRANCH_SNAP_RAD = 1e-12
"""J1 values within this of −π are reported as +π [rad], so that J1 stays in (−π, π].

Rounding can put the computed J1 of a pose whose true J1 is just below +π at −π (the same arm
pose, the other branch): this snap keeps J1 on the +π side and J4 = θ − J1 − J2 as given."""


def _math(*xs: Any) -> Any:
    """numpy for arrays, casadi for symbols (so the formulas serve optimisation too)."""
    if any(type(x).__module__.startswith("casadi") for x in xs):
        import casadi

        return casadi
    return np


def _columns(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """J1 and J2 of joint arrays of shape (..., 4) (``np.moveaxis(a, -1, 0)[:2]``)."""
    if a.ndim < 1:
        raise ValueError(f"joint arrays must have shape (..., 4) (got {a.shape})")
    return a[..., 0], a[..., 1]


def forward(geometry: Geometry, q: Any) -> np.ndarray:
    """Tool pose from joint values (report eq. 6).

    Args:
        geometry: Link lengths and tool height.
        q: Joint values, shape (..., 4), in [rad, rad, m, rad].

    Returns:
        Poses (x, y, z, theta), shape (..., 4), in [m, m, m, rad].
    """
    q = np.asarray(q, dtype=float)
    j1, j2, j3, j4 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    l1, l2 = geometry.l1_m, geometry.l2_m
    j12 = j1 + j2
    out = np.empty(q.shape[:-1] + (4,))
    out[..., 0] = l1 * np.cos(j1) + l2 * np.cos(j12)
    out[..., 1] = l1 * np.sin(j1) + l2 * np.sin(j12)
    out[..., 2] = geometry.h2_m - j3
    out[..., 3] = j12 + j4
    return out


def forward_xy(geometry: Geometry, j1: Any, j2: Any) -> tuple[Any, Any]:
    """Tool (x, y) in [m] from J1, J2 in [rad]; numpy arrays or CasADi symbols."""
    m = _math(j1, j2)
    l1, l2 = geometry.l1_m, geometry.l2_m
    return (
        l1 * m.cos(j1) + l2 * m.cos(j1 + j2),
        l1 * m.sin(j1) + l2 * m.sin(j1 + j2),
    )


def tool_xy_acceleration(geometry: Geometry, q: Any, qd: Any, qdd: Any) -> tuple[Any, Any]:
    """Horizontal tool acceleration (ẍ, ÿ) in [m/s²] (payload-retention quantity).

    Args:
        geometry: Link lengths.
        q, qd, qdd: Joint positions, velocities and accelerations, shape (..., 4) for numpy,
            or indexable CasADi vectors of length 4.
    """
    if isinstance(q, np.ndarray) or isinstance(q, list | tuple):
        q, qd, qdd = (_columns(np.asarray(a, dtype=float)) for a in (q, qd, qdd))
    m = _math(q[0], q[1])
    l1, l2 = geometry.l1_m, geometry.l2_m
    a12 = q[0] + q[1]
    w1, w12 = qd[0], qd[0] + qd[1]
    al1, al12 = qdd[0], qdd[0] + qdd[1]
    c1, s1, c12, s12 = m.cos(q[0]), m.sin(q[0]), m.cos(a12), m.sin(a12)
    w1_sq, w12_sq = w1**2, w12**2
    ax = -l1 * (s1 * al1 + c1 * w1_sq) - l2 * (s12 * al12 + c12 * w12_sq)
    ay = l1 * (c1 * al1 - s1 * w1_sq) + l2 * (c12 * al12 - s12 * w12_sq)
    return ax, ay


def inverse(geometry: Geometry, pose: Any, arm: str = "lefty") -> np.ndarray:
    """Joint values from tool poses (report eq. 7), for one arm configuration.

    Args:
        geometry: Link lengths and tool height.
        pose: (x, y, z, theta), shape (..., 4), in [m, m, m, rad].
        arm: ``lefty`` (J2 > 0) or ``righty`` (J2 < 0).

    Returns:
        Joint values, shape (..., 4). J1 is wrapped to (−π, π] (a J1 within
        :data:`BRANCH_SNAP_RAD` of −π is returned as π); J4 = θ − J1 − J2.

    Raises:
        UnreachableError: when a pose lies outside the annulus the arm reaches.
    """
    if arm not in ARM_CONFIGS:
        raise ValueError(f"arm must be one of {ARM_CONFIGS} (got {arm!r})")
    pose = np.asarray(pose, dtype=float)
    x, y, z, theta = np.moveaxis(pose, -1, 0)
    l1, l2 = geometry.l1_m, geometry.l2_m
    r2 = x * x + y * y
    c2 = (r2 - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    bad = np.abs(c2) > 1 + 1e-12
    if np.any(bad):
        r = float(np.sqrt(np.atleast_1d(r2)[np.atleast_1d(bad)][0]))
        far = r - (l1 + l2) if r > l1 + l2 else abs(l1 - l2) - r
        raise UnreachableError(
            f"({np.atleast_1d(x)[np.atleast_1d(bad)][0]:.4f}, "
            f"{np.atleast_1d(y)[np.atleast_1d(bad)][0]:.4f}) m",
            f"{r:.4f} m from J1, out of the arm's reach by {far:.4f} m "
            f"(reach {abs(l1 - l2):.4f}..{l1 + l2:.4f} m)",
        )
    c2 = np.clip(c2, -1.0, 1.0)
    sign = 1.0 if arm == "lefty" else -1.0
    s2 = sign * np.sqrt(1.0 - c2 * c2)
    j2 = np.arctan2(s2, c2)
    j1 = np.arctan2(y, x) - np.arctan2(l2 * s2, l1 + l2 * c2)
    j1 = np.arctan2(np.sin(j1), np.cos(j1))  # [−π, π]
    j1 = np.where(j1 <= -np.pi + BRANCH_SNAP_RAD, np.minimum(j1 + 2 * np.pi, np.pi), j1)
    j3 = geometry.h2_m - z
    j4 = theta - j1 - j2
    return np.stack([j1, j2, j3, j4], axis=-1)


def joint_margins(limits: JointLimits, q: Any) -> tuple[np.ndarray, np.ndarray]:
    """Distances to the lower and upper position bounds, shape (..., 4), in [rad]/[m].

    Negative entries are violations.
    """
    q = np.asarray(q, dtype=float)
    return q - limits.position_min, limits.position_max - q


def require_joint_ranges(limits: JointLimits, q: Any, location: str) -> None:
    """Raise :class:`UnreachableError` if ``q`` (shape (4,)) leaves a joint range.

    Args:
        limits: Joint limits (positions used).
        q: One joint vector.
        location: Name used in the message (``c5``, ``s1,3`` ...).
    """
    lower, upper = joint_margins(limits, q)
    for i, name in enumerate(JOINT_NAMES):
        if lower[i] < -1e-12:
            raise UnreachableError(
                location,
                f"{name} = {q[i]:.4f} is below its range by {-lower[i]:.4f} "
                f"(min {limits.position_min[i]:.4f})",
            )
        if upper[i] < -1e-12:
            raise UnreachableError(
                location,
                f"{name} = {q[i]:.4f} is above its range by {-upper[i]:.4f} "
                f"(max {limits.position_max[i]:.4f})",
            )
