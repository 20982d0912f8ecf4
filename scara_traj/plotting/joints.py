"""Joint quantities against time, each as a ratio of its limit (``--kind joints``)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.artist import Artist
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from scara_traj.cell import Workcell
from scara_traj.config import JOINT_NAMES
from scara_traj.kinematics import tool_xy_acceleration
from scara_traj.plotting.common import (
    BEYOND_COLOR,
    CARRY_COLOR,
    JOINT_COLORS,
    LIMIT_COLOR,
    limit_band,
    mark_events,
    mark_instants,
    new_figure,
    note,
    title_text,
)
from scara_traj.trajectory import Samples, Trajectory
from scara_traj.validation import LimitSet, joint_torques


def _deg(rad: float) -> str:
    return f"{np.degrees(rad):.0f}°"


def _limit_text(rule: str, values: np.ndarray) -> str:
    """``J1 6.74 rad/s · J2 …`` for a rate/torque limit, J3 in its own unit."""
    units = {
        "velocity": ("rad/s", "m/s"),
        "acceleration": ("rad/s²", "m/s²"),
        "jerk": ("rad/s³", "m/s³"),
        "torque": ("N·m", "N"),
    }[rule]
    return "  ".join(
        f"{name} {v:.3g} {units[1] if j == 2 else units[0]}"
        for j, (name, v) in enumerate(zip(JOINT_NAMES, values, strict=True))
    )


def _panels(
    traj: Trajectory, s: Samples, work: Workcell, limits: LimitSet
) -> list[tuple[str, np.ndarray, str]]:
    """(y label, values as ratios of their limit (n, 4), note) of the five joint panels."""
    lim = limits.joints
    mid = 0.5 * (lim.position_max + lim.position_min)
    half = 0.5 * (lim.position_max - lim.position_min)
    tau = joint_torques(s, work, limits.payload_kg)
    ranges = "  ".join(
        f"{n} {_deg(lo)}…{_deg(hi)}" if j != 2 else f"{n} {1e3 * lo:.0f}…{1e3 * hi:.0f} mm"
        for j, (n, lo, hi) in enumerate(
            zip(JOINT_NAMES, lim.position_min, lim.position_max, strict=True)
        )
    )
    panels = [
        ("position\n(q−mid)/half-range", (s.q - mid) / half, f"ranges: {ranges}"),
        (
            "velocity / limit",
            s.qd / lim.velocity,
            "limits: " + _limit_text("velocity", lim.velocity),
        ),
        (
            "acceleration / limit",
            s.qdd / lim.acceleration,
            "limits: " + _limit_text("acceleration", lim.acceleration),
        ),
        ("jerk / limit", s.qddd / lim.jerk, "limits: " + _limit_text("jerk", lim.jerk)),
        (
            "torque / limit",
            tau / lim.effort,
            f"limits: {_limit_text('torque', lim.effort)}  (payload {limits.payload_kg:g} kg "
            "while carrying)",
        ),
    ]
    if not traj.jerk_limited:
        panels[3] = (
            panels[3][0],
            panels[3][1],
            panels[3][2]
            + f"  — {traj.method} does not limit jerk"
            + (" (its steps of acceleration are not drawn)" if np.all(s.qddd == 0) else ""),
        )
    return panels


def _legend_handles() -> list[Artist]:
    """The figure legend: one line per joint, retention, shading and event lines."""
    handles: list[Artist] = [
        Line2D([], [], color=c, lw=1.5, label=n)
        for c, n in zip(JOINT_COLORS, JOINT_NAMES, strict=True)
    ]
    return handles + [
        Line2D([], [], color="k", lw=1.5, label="retention"),
        Patch(color=BEYOND_COLOR, label="beyond the limit (|ratio| > 1)"),
        Patch(color=CARRY_COLOR, label="carrying"),
        Line2D([], [], color="0.25", lw=0.8, label="magnet on"),
        Line2D([], [], color="0.25", lw=0.8, ls="--", label="magnet off"),
    ]


def joints_figure(
    traj: Trajectory,
    work: Workcell,
    limits: LimitSet,
    what: str = "",
    rate_hz: float = 1000.0,
    marks: Sequence[tuple[float, str]] = (),
) -> Figure:
    """Joint position, velocity, acceleration, jerk, torque and retention against time.

    Each quantity is plotted as a ratio of its limit (position: (q − centre)/half-range, so
    ±1 are the range ends), one line per joint, the allowed band ±1 shaded; the limits
    themselves are written in each panel with their units. Magnet events are vertical lines
    (on solid, off dashed) and the carrying intervals are shaded.

    Args:
        traj: The timed trajectory.
        work: Robot and cell (for torques and the tool acceleration).
        limits: The limits it was timed for (speed factor applied).
        what: What the trajectory is (``game``, ``move 1: s1,1→c5`` …), for the title.
        rate_hz: Sampling rate in [Hz].
        marks: (time [s], text) of instants to mark, e.g. where the sort starts.

    For a method that does not limit jerk the jerk panel is for information only: its ±1
    lines are drawn but nothing beyond them is shaded.
    """
    s = traj.dense_samples(rate_hz)
    panels = _panels(traj, s, work, limits)
    ax_, ay_ = tool_xy_acceleration(work.robot.geometry, s.q, s.qd, s.qdd)
    retention = np.where(s.magnet, np.hypot(ax_, ay_) / limits.retention_accel_m_s2, np.nan)
    fig = new_figure(10.0, 12.0)
    axes = fig.subplots(len(panels) + 1, 1, sharex=True)
    for i, (ax, (label, values, text)) in enumerate(zip(axes, panels, strict=False)):
        if i == 3 and not traj.jerk_limited:
            for v in (-1.0, 1.0):
                ax.axhline(v, color=LIMIT_COLOR, lw=0.8, ls=":", zorder=1)
        else:
            limit_band(ax, -1.0, 1.0)
        mark_events(ax, traj)
        for j in range(values.shape[1]):
            ax.plot(s.t, values[:, j], color=JOINT_COLORS[j], lw=1.1, zorder=3)
        peak = float(np.nanmax(np.abs(values))) if values.size else 1.0
        top = max(1.25, 1.12 * peak)
        ax.set_ylim(-top, top * 1.18)
        ax.set_ylabel(label)
        note(ax, text)
    ax = axes[-1]
    limit_band(ax, None, 1.0)
    mark_events(ax, traj)
    ax.plot(s.t, retention, color="k", lw=1.1, zorder=3)
    peak = float(np.nanmax(retention)) if np.any(s.magnet) else 0.0
    ax.set_ylim(0, max(1.25, 1.12 * peak) * 1.18)
    ax.set_ylabel("retention\n|a_xy| / limit")
    note(
        ax,
        f"horizontal tool acceleration while carrying; limit {limits.retention_accel_m_s2:g} m/s² "
        "(never scaled by the speed factor)",
    )
    ax.set_xlabel("time [s]")
    pad = 0.006 * traj.duration_s
    ax.set_xlim(-pad, traj.duration_s + pad)
    mark_instants(axes, marks)
    fig.legend(
        handles=_legend_handles(), loc="outside lower center", ncol=9, fontsize=8, frameon=False
    )
    fig.suptitle(title_text(traj, limits, what or "trajectory"))
    return fig


__all__ = ["joints_figure"]
