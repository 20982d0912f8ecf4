"""Figures of timed trajectories, the cell seen from above, and the sort's speed sweep.

This package is the only part of scara-traj that imports matplotlib, one module per figure:
:mod:`~scara_traj.plotting.joints` (joint quantities vs time), :mod:`~scara_traj.plotting.top`
(top view and tool path), :mod:`~scara_traj.plotting.compare` (one move by every method),
:mod:`~scara_traj.plotting.speed` (sort cycle vs speed factor),
:mod:`~scara_traj.plotting.animation` (GIF of the top view), and what they share in
:mod:`~scara_traj.plotting.common`. Every figure is built on its own
:class:`matplotlib.figure.Figure` with an Agg canvas (no pyplot, no global state), so the
functions are safe in threads, tests and headless runs. Functions return the figure;
:func:`figure_bytes` renders it to PNG or SVG and :func:`animation_gif` renders a GIF of the
top view. Nothing here reads or writes files: the CLI does. What is drawn — moves cut out of a
cycle, pawn positions — is computed outside, in :mod:`scara_traj.carry` and
:mod:`scara_traj.pawns`.

Units: times in [s], positions in the cell frame in [m], tool speeds in [m/s]; joint
quantities are plotted as a ratio of their limit (J1, J2, J4 in rad, J3 in m, torques in
N·m, the J3 force in N), so all four joints share one axis and the limit is ±1.
"""

from __future__ import annotations

from scara_traj.plotting.animation import animation_gif, frame_times
from scara_traj.plotting.common import (
    COMBO_COLORS,
    FORMATS,
    JOINT_COLORS,
    KINDS,
    MAX_FRAMES,
    METHOD_COLORS,
    PLAYER_COLORS,
    figure_bytes,
    tool_motion,
)
from scara_traj.plotting.compare import compare_figure
from scara_traj.plotting.joints import joints_figure
from scara_traj.plotting.speed import SweepPoint, speed_figure, sweep_points
from scara_traj.plotting.top import draw_cell, top_figure

__all__ = [
    "COMBO_COLORS",
    "FORMATS",
    "JOINT_COLORS",
    "KINDS",
    "MAX_FRAMES",
    "METHOD_COLORS",
    "PLAYER_COLORS",
    "SweepPoint",
    "animation_gif",
    "compare_figure",
    "draw_cell",
    "figure_bytes",
    "frame_times",
    "joints_figure",
    "speed_figure",
    "sweep_points",
    "tool_motion",
    "top_figure",
]
