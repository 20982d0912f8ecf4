"""Where the V+ programs put the pawns: location numbers and world-frame offsets.

Every location of the cell is written as ``SET loc[i] = SHIFT(origin BY dx, dy, 0)``, with
``origin`` the one location the operator teaches (the pick pose of ``s1,1``) and (dx, dy) the
offset from ``s1,1`` to the location **in the robot's world frame** in [mm]: the cell-frame
offset rotated by the base yaw (:func:`scara_traj.cell.cell_to_robot`). V+ ``SHIFT`` adds its
offsets along the world axes, so the locations are right for any yaw, any storage rows, any
grid size and any robot the loader accepts (docs/vplus.md).

Location numbers: circles ``c1`` … ``cN`` are ``loc[1]`` … ``loc[N]`` (N = grid size²),
player p's slot k is ``loc[N + (p − 1)·S + k]`` (S slots per player).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scara_traj.cell import Workcell
from scara_traj.config.cell import circle_name, parse_circle_name, parse_slot_name, slot_name

MM_PER_M = 1000.0
"""Millimetres per metre (V+ lengths are in mm)."""
ORIGIN = "s1,1"
"""The location the operator teaches as ``origin``."""


def location_number(work: Workcell, name: str) -> int:
    """The index i of ``loc[i]`` for a circle or slot name (``c5`` → 5, ``s2,1`` → N + S + 1).

    Raises:
        ValueError: for a name that is neither a circle nor a slot of the cell.
    """
    n = work.cell.grid_size**2
    circle = parse_circle_name(name, n)
    if circle:
        return circle
    player, k = parse_slot_name(name, work.cell.slots_per_player)
    if player:
        return n + (player - 1) * work.cell.slots_per_player + k
    raise ValueError(f"{name!r} is not a circle or slot of cell {work.cell.name}")


def location_name(work: Workcell, number: int) -> str:
    """The name of ``loc[number]`` (the inverse of :func:`location_number`).

    Raises:
        ValueError: for a number outside 1 … N + 2S.
    """
    n, s = work.cell.grid_size**2, work.cell.slots_per_player
    if 1 <= number <= n:
        return circle_name(number)
    if n < number <= n + 2 * s:
        return slot_name(1 + (number - n - 1) // s, 1 + (number - n - 1) % s)
    raise ValueError(f"loc[{number}] is not a location of cell {work.cell.name}")


@dataclass(frozen=True)
class ProgramLocation:
    """One ``SET loc[i]`` line.

    Attributes:
        number: i.
        name: The cell's name of the location (``c5``).
        dx_mm: World-frame x offset from ``origin`` [mm].
        dy_mm: World-frame y offset from ``origin`` [mm].
    """

    number: int
    name: str
    dx_mm: float
    dy_mm: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.dx_mm) and np.isfinite(self.dy_mm)):
            raise ValueError(f"{self.name}: offsets must be finite")

    @property
    def line(self) -> str:
        """The V+ statement."""
        return (
            f"SET loc[{self.number}] = SHIFT(origin BY {self.dx_mm:.3f}, {self.dy_mm:.3f}, 0)"
            f"  ; {self.name}"
        )


def program_locations(work: Workcell) -> tuple[ProgramLocation, ...]:
    """Every location of the cell as an offset from ``origin`` in the world frame, by number."""
    x0, y0 = work.robot_xy(ORIGIN)
    out = []
    for name in work.locations:
        x, y = work.robot_xy(name)
        out.append(
            ProgramLocation(
                location_number(work, name), name, (x - x0) * MM_PER_M, (y - y0) * MM_PER_M
            )
        )
    return tuple(sorted(out, key=lambda p: p.number))


def j4_never_paces(work: Workcell) -> bool:
    """Whether J4, turning to hold ``origin``'s tool orientation, can never pace a motion.

    In a joint-interpolated motion V+ turns J4 by −(ΔJ1 + ΔJ2) to hold the tool's world
    orientation; that never lowers the motion's speed when J4's velocity, acceleration and
    jerk limits are each at least J1's plus J2's.
    """
    lim = work.robot.limits
    return all(
        float(v[3]) >= float(v[0] + v[1]) for v in (lim.velocity, lim.acceleration, lim.jerk)
    )


def frame_comments(work: Workcell) -> list[str]:
    """Header comment lines: what the operator teaches and how the locations are written."""
    cell = work.cell
    n, s = cell.grid_size**2, cell.slots_per_player
    x0, y0 = work.robot_xy(ORIGIN)
    lines = [
        "Locations: world-frame offsets from one taught location, 'origin'.",
        f"  Teach 'origin' = the pick pose of {ORIGIN} (player 1's first pawn): tool tip on",
        f"  the top of that pawn, arm {cell.arm.upper()}, J4 at 0 deg. The cell config puts it",
        f"  at x = {x0 * MM_PER_M:.3f} mm, y = {y0 * MM_PER_M:.3f} mm in the world frame.",
        "  Every location is SHIFT(origin BY dx, dy, 0): dx, dy in mm along the WORLD axes,",
        f"  the cell-frame offsets rotated by the base yaw ({cell.base_yaw_rad:.6f} rad). If the",
        "  cell is moved or turned, edit the cell config and export again (teaching 'origin'",
        "  anew corrects a shift, not a turn).",
        f"  loc[1..{n}] = circles c1..c{n}; loc[{n + 1}..{n + s}] = s1,1..s1,{s};"
        f" loc[{n + s + 1}..{n + 2 * s}] = s2,1..s2,{s}.",
        "  Every location keeps origin's tool orientation (pawns are round): V+ turns J4",
        "  on the way, which the timing model (J4 still) leaves out;",
        (
            "  J4 never paces a motion of this robot."
            if j4_never_paces(work)
            else "  on this robot J4 may pace a transit: the program may be slower than predicted."
        ),
    ]
    return lines


__all__ = [
    "MM_PER_M",
    "ORIGIN",
    "ProgramLocation",
    "frame_comments",
    "j4_never_paces",
    "location_name",
    "location_number",
    "program_locations",
]
