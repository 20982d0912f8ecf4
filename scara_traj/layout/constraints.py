"""The constraints of a layout, as one violation measure (0 when every one holds).

A layout is feasible when (docs/layout.md):

* every location is reachable in the cell's arm configuration, with J1 and J2 at least
  ``joint_margin_rad`` inside their ranges and J2 at least that far from 0 (the stretched
  arm);
* no two locations are closer than a pawn diameter plus ``gap_m`` (centre to centre), and no
  slot's pawn comes within ``gap_m`` of the board's square;
* every pawn disc and the board's square lie inside the table rectangle.

The measure adds up the shortfalls in [m] (and [rad] for the joint margins); the optimiser
ranks infeasible layouts by it, so it needs no leg timings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from scara_traj.config import Cell, Robot
from scara_traj.kinematics import inverse
from scara_traj.layout.space import (
    Layout,
    LayoutSpec,
    board_corners,
    board_half_m,
    circles_xy,
    to_board,
)


@dataclass(frozen=True)
class Violation:
    """How far a layout is from feasible.

    Attributes:
        total: Sum of every shortfall ([m], joint margins in [rad]); 0 when feasible.
        reason: The largest shortfall in words (empty when feasible).
    """

    total: float
    reason: str

    @property
    def feasible(self) -> bool:
        """Whether every constraint holds."""
        return self.total <= 0.0


def locations_xy(cell: Cell, layout: Layout) -> tuple[tuple[str, ...], np.ndarray]:
    """Names and table-frame (x, y) of every circle then slot of ``layout`` [m]."""
    from scara_traj.config.cell import circle_name, slot_name

    k = cell.slots_per_player
    names = [circle_name(i + 1) for i in range(cell.grid_size**2)]
    names += [slot_name(p, j) for p in (1, 2) for j in range(1, k + 1)]
    xy = np.vstack([circles_xy(cell, layout), np.array(layout.slots)])
    return tuple(names), xy


def violation(robot: Robot, cell: Cell, spec: LayoutSpec, layout: Layout) -> Violation:
    """The shortfalls of ``layout`` from the constraints of ``spec``."""
    names, xy = locations_xy(cell, layout)
    r = cell.pawn_radius_m
    parts: list[tuple[float, str]] = []
    t = spec.table
    # Inside the table: every disc and the board's corners.
    pts_r = [(xy, r), (board_corners(cell, layout), 0.0)]
    for pts, rad in pts_r:
        out = (
            np.maximum(t.x_min_m + rad - pts[:, 0], 0)
            + np.maximum(pts[:, 0] + rad - t.x_max_m, 0)
            + np.maximum(t.y_min_m + rad - pts[:, 1], 0)
            + np.maximum(pts[:, 1] + rad - t.y_max_m, 0)
        )
        if out.max() > 0:
            parts.append((float(out.sum()), f"outside the table {t.text()}"))
    # Pawn spacing.
    need = 2 * r + spec.gap_m
    d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    iu = np.triu_indices(len(xy), 1)
    short = np.maximum(need - d[iu], 0)
    if short.max() > 0:
        w = int(np.argmax(short))
        a, b = names[iu[0][w]], names[iu[1][w]]
        parts.append((float(short.sum()), f"{a} and {b} {d[iu][w] * 1e3:.1f} mm apart"))
    # Slots off the board's square.
    n_c = cell.grid_size**2
    local = np.abs(to_board(layout, xy[n_c:]))
    h = board_half_m(cell)
    dist = np.hypot(np.maximum(local[:, 0] - h, 0), np.maximum(local[:, 1] - h, 0))
    over = np.maximum(r + spec.gap_m - dist, 0)
    if over.max() > 0:
        parts.append((float(over.sum()), f"{names[n_c + int(np.argmax(over))]} on the board"))
    # Reach and joint margins, in the robot frame.
    c, s = math.cos(cell.base_yaw_rad), math.sin(cell.base_yaw_rad)
    dx, dy = xy[:, 0] - layout.base_x_m, xy[:, 1] - layout.base_y_m
    xr, yr = c * dx + s * dy, -s * dx + c * dy
    g = robot.geometry
    rad_ = np.hypot(xr, yr)
    far = np.maximum(rad_ - (g.l1_m + g.l2_m), 0) + np.maximum(abs(g.l1_m - g.l2_m) - rad_, 0)
    if far.max() > 0:
        parts.append((float(far.sum()) + 1.0, f"{names[int(np.argmax(far))]} out of reach"))
    else:
        pose = np.column_stack([xr, yr, np.full_like(xr, cell.pick_z_m), np.zeros_like(xr)])
        q = inverse(g, pose, cell.arm)
        m = spec.joint_margin_rad
        lim = robot.limits
        short_j = np.zeros(len(xy))
        for j in (0, 1):
            short_j += np.maximum(lim.position_min[j] + m - q[:, j], 0)
            short_j += np.maximum(q[:, j] - (lim.position_max[j] - m), 0)
        short_j += np.maximum(m - np.abs(q[:, 1]), 0)
        if short_j.max() > 0:
            parts.append(
                (float(short_j.sum()), f"{names[int(np.argmax(short_j))]} near a joint limit")
            )
    if not parts:
        return Violation(0.0, "")
    total = sum(v for v, _ in parts)
    return Violation(total, max(parts)[1])
