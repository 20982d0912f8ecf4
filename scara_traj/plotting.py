"""Figures of timed trajectories, the cell seen from above, and the sort's speed sweep.

This is the only module of the package that imports matplotlib. Every figure is built on its
own :class:`matplotlib.figure.Figure` with an Agg canvas (no pyplot, no global state), so the
functions are safe in threads, tests and headless runs. Functions return the figure;
:func:`figure_bytes` renders it to PNG or SVG and :func:`animation_gif` renders a GIF of the
top view. Nothing here reads or writes files: the CLI does.

Units: times in [s], positions in the cell frame in [m], tool speeds in [m/s]; joint
quantities are plotted as a ratio of their limit (J1, J2, J4 in rad, J3 in m, torques in
N·m, the J3 force in N), so all four joints share one axis and the limit is ±1.
"""

from __future__ import annotations

import io
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Rectangle

from scara_traj.cell import Workcell, robot_to_cell
from scara_traj.config import JOINT_NAMES
from scara_traj.errors import InvalidMoveError
from scara_traj.kinematics import forward, tool_xy_acceleration
from scara_traj.planner import Leg
from scara_traj.trajectory import Event, PolySegment, Samples, Trajectory, concatenate
from scara_traj.validate import LimitSet, joint_torques

FORMATS: tuple[str, ...] = ("png", "svg")
"""Image formats :func:`figure_bytes` writes."""
KINDS: tuple[str, ...] = ("joints", "top", "compare", "speed")
"""Figure kinds of ``scara-traj plot``."""
JOINT_COLORS: tuple[str, ...] = ("tab:blue", "tab:orange", "tab:green", "tab:purple")
"""Line colour of J1 … J4."""
METHOD_COLORS: Mapping[str, str] = {
    "seed": "tab:gray",
    "seed-scurve": "tab:brown",
    "toppra": "tab:red",
    "ruckig": "tab:blue",
}
"""Line colour of each timing method."""
PLAYER_COLORS: tuple[str, str] = ("tab:red", "tab:blue")
"""Pawn colour of player 1 (X) and player 2 (O)."""
COMBO_COLORS: tuple[str, ...] = (
    "#c6dbef",
    "#fdd0a2",
    "#dadaeb",
    "#c7e9c0",
    "#fcbba1",
    "#fff7bc",
    "#d9d9d9",
    "#f1b6da",
)
"""Background colours of the speed sweep, one per distinct set of active limit classes."""
MAX_FRAMES = 300
"""Default cap on the number of GIF frames."""

_CARRY_COLOR = "#fff2b3"
_LIMIT_COLOR = "tab:red"
_BEYOND_COLOR = "#fbe3e3"


# ------------------------------------------------------------------------------ helpers


def _figure(width_in: float, height_in: float, dpi: float = 100.0) -> Figure:
    """A figure with its own Agg canvas and constrained layout (size in [in])."""
    fig = Figure(figsize=(width_in, height_in), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def figure_bytes(fig: Figure, fmt: str, dpi: float = 100.0) -> bytes:
    """Render ``fig`` as PNG or SVG.

    Args:
        fig: The figure.
        fmt: ``png`` or ``svg``.
        dpi: Resolution in [dots per inch] (the PNG is figure size × dpi pixels).

    Raises:
        ValueError: for another format.
    """
    if fmt not in FORMATS:
        raise ValueError(f"format must be one of {', '.join(FORMATS)} (got {fmt!r})")
    buf = io.BytesIO()
    fig.savefig(
        buf, format=fmt, dpi=dpi, metadata={"Software": "scara-traj"} if fmt == "png" else None
    )
    return buf.getvalue()


def tool_motion(work: Workcell, samples: Samples) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tool-tip position in the cell frame and its speed.

    Args:
        work: Robot and cell.
        samples: Joint states.

    Returns:
        (x, y, speed): x and y in the cell frame [m], shape (n,); the tool tip's 3-D speed
        [m/s], shape (n,).
    """
    geo = work.robot.geometry
    pose = forward(geo, samples.q)
    x, y = robot_to_cell(work.cell, pose[:, 0], pose[:, 1])
    j1, j12 = samples.q[:, 0], samples.q[:, 0] + samples.q[:, 1]
    w1, w12 = samples.qd[:, 0], samples.qd[:, 0] + samples.qd[:, 1]
    vx = -geo.l1_m * np.sin(j1) * w1 - geo.l2_m * np.sin(j12) * w12
    vy = geo.l1_m * np.cos(j1) * w1 + geo.l2_m * np.cos(j12) * w12
    return np.asarray(x), np.asarray(y), np.sqrt(vx**2 + vy**2 + samples.qd[:, 2] ** 2)


def _arm_points(work: Workcell, q: np.ndarray) -> np.ndarray:
    """J1 axis, elbow (J2 axis) and tool tip in the cell frame [m], shape (3, 2)."""
    geo = work.robot.geometry
    elbow = np.array([geo.l1_m * np.cos(q[0]), geo.l1_m * np.sin(q[0])])
    tip = forward(geo, q)[:2]
    pts = np.array([[0.0, 0.0], elbow, tip])
    x, y = robot_to_cell(work.cell, pts[:, 0], pts[:, 1])
    return np.column_stack([x, y])


def _carry_intervals(traj: Trajectory) -> list[tuple[float, float]]:
    """(on, off) times [s] of every interval the magnet is on."""
    out: list[tuple[float, float]] = []
    start: float | None = None
    for ev in traj.events:
        if ev.kind == "magnet_on" and start is None:
            start = ev.time_s
        elif ev.kind == "magnet_off" and start is not None:
            out.append((start, ev.time_s))
            start = None
    if start is not None:
        out.append((start, traj.duration_s))
    return out


def _mark_events(ax: Axes, traj: Trajectory, t0: float = 0.0) -> None:
    """Shade the carrying intervals and draw the magnet events (on solid, off dashed)."""
    for on, off in _carry_intervals(traj):
        ax.axvspan(on + t0, off + t0, color=_CARRY_COLOR, zorder=0.5, lw=0)
    for ev in traj.events:
        ax.axvline(
            ev.time_s + t0,
            color="0.25",
            lw=0.8,
            ls="-" if ev.kind == "magnet_on" else "--",
            zorder=1,
        )


def _limit_band(ax: Axes, lo: float | None, hi: float) -> None:
    """Shade what lies beyond the limits ``lo`` and ``hi`` and draw them as dotted lines."""
    big = 1e6
    for a, b in ((hi, big), (-big, lo)):
        if a is not None and b is not None:
            ax.axhspan(a, b, color=_BEYOND_COLOR, zorder=0.6, lw=0)
    for v in (lo, hi):
        if v is not None:
            ax.axhline(v, color=_LIMIT_COLOR, lw=0.8, ls=":", zorder=1)


def _mark_instants(axes: Sequence[Axes], marks: Sequence[tuple[float, str]]) -> None:
    """A thick grey line through every panel at each mark, its text atop the first panel."""
    for t, text in marks:
        for ax in axes:
            ax.axvline(t, color="0.45", lw=2.5, alpha=0.6, zorder=2)
        axes[0].annotate(
            text,
            (t, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(3, -3),
            textcoords="offset points",
            ha="left",
            va="top",
            fontsize=8,
            color="0.25",
            fontweight="bold",
        )


def _title(traj: Trajectory, limits: LimitSet, what: str) -> str:
    return (
        f"{traj.method} — {what}: speed {limits.speed:g}, payload {limits.payload_kg:g} kg, "
        f"duration {traj.duration_s:.3f} s"
    )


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


def _note(ax: Axes, text: str) -> None:
    ax.text(
        0.005,
        0.97,
        text,
        transform=ax.transAxes,
        ha="left",
        va="top",
        fontsize=7.5,
        color="0.2",
        bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.8", "alpha": 0.85},
        zorder=5,
    )


# ------------------------------------------------------------------------------ moves


def job_move(traj: Trajectory, job: int) -> Trajectory:
    """One job's carrying move out of a cycle: magnet-on dwell, carry, magnet-off dwell.

    The move starts as the magnet switches on with the tool at rest on the pawn and ends
    with the tool at rest on the place after the magnet-off dwell.

    Args:
        traj: A timed cycle (game, sort or both).
        job: 1-based job number, counted through the cycle.

    Raises:
        InvalidMoveError: when the cycle has no such job.
    """
    ons = [ev for ev in traj.events if ev.kind == "magnet_on"]
    offs = [ev for ev in traj.events if ev.kind == "magnet_off"]
    if not 1 <= job <= min(len(ons), len(offs)):
        raise InvalidMoveError(
            f"job {job} does not exist: the cycle has {min(len(ons), len(offs))} job(s) (1-based)"
        )
    starts = traj.segment_times()
    on, off = ons[job - 1], offs[job - 1]
    i = int(np.searchsorted(starts, on.time_s + 1e-9, side="right") - 1)
    k = int(np.searchsorted(starts, off.time_s + 1e-9, side="right") - 1)
    return traj.segment_slice(i, k + 1)


def _dwell(q: np.ndarray, kind: str, place: str, dwell_s: float, traj: Trajectory) -> Trajectory:
    return Trajectory(
        (PolySegment.hold(q, dwell_s),),
        (f"dwell {kind} {place}",),
        (Event(0.0, kind, place, dwell_s),),
        traj.method,
        traj.jerk_limited,
        traj.places,
    )


def with_dwells(leg_traj: Trajectory, leg: Leg, dwell_s: float) -> Trajectory:
    """A timed carrying leg framed by its magnet dwells (on at the pick, off at the place).

    Args:
        leg_traj: The leg timed by :func:`scara_traj.timing.time_leg`.
        leg: The leg (for its places and rest poses).
        dwell_s: Magnet dwell [s].
    """
    bare = replace(leg_traj, events=())
    q0 = leg.waypoints[0]
    q1 = leg.waypoints[-1]
    return concatenate(
        [
            _dwell(q0, "magnet_on", leg.src.name, dwell_s, bare),
            bare,
            _dwell(q1, "magnet_off", leg.dst.name, dwell_s, bare),
        ]
    )


# ------------------------------------------------------------------------------ joints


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
    lim = limits.joints
    mid = 0.5 * (lim.position_max + lim.position_min)
    half = 0.5 * (lim.position_max - lim.position_min)
    tau = joint_torques(work, s, limits.payload_kg)
    ax_, ay_ = tool_xy_acceleration(work.robot.geometry, s.q, s.qd, s.qdd)
    retention = np.where(s.magnet, np.hypot(ax_, ay_) / limits.retention_accel_m_s2, np.nan)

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
    fig = _figure(10.0, 12.0)
    axes = fig.subplots(len(panels) + 1, 1, sharex=True)
    for i, (ax, (label, values, note)) in enumerate(zip(axes, panels, strict=False)):
        if i == 3 and not traj.jerk_limited:
            for v in (-1.0, 1.0):
                ax.axhline(v, color=_LIMIT_COLOR, lw=0.8, ls=":", zorder=1)
        else:
            _limit_band(ax, -1.0, 1.0)
        _mark_events(ax, traj)
        for j in range(values.shape[1]):
            ax.plot(s.t, values[:, j], color=JOINT_COLORS[j], lw=1.1, zorder=3)
        peak = float(np.nanmax(np.abs(values))) if values.size else 1.0
        top = max(1.25, 1.12 * peak)
        ax.set_ylim(-top, top * 1.18)
        ax.set_ylabel(label)
        _note(ax, note)
    ax = axes[-1]
    _limit_band(ax, None, 1.0)
    _mark_events(ax, traj)
    ax.plot(s.t, retention, color="k", lw=1.1, zorder=3)
    peak = float(np.nanmax(retention)) if np.any(s.magnet) else 0.0
    ax.set_ylim(0, max(1.25, 1.12 * peak) * 1.18)
    ax.set_ylabel("retention\n|a_xy| / limit")
    _note(
        ax,
        f"horizontal tool acceleration while carrying; limit {limits.retention_accel_m_s2:g} m/s² "
        "(never scaled by the speed factor)",
    )
    ax.set_xlabel("time [s]")
    pad = 0.006 * traj.duration_s
    ax.set_xlim(-pad, traj.duration_s + pad)
    _mark_instants(axes, marks)
    handles = [
        Line2D([], [], color=c, lw=1.5, label=n)
        for c, n in zip(JOINT_COLORS, JOINT_NAMES, strict=True)
    ]
    handles += [
        Line2D([], [], color="k", lw=1.5, label="retention"),
        Patch(color=_BEYOND_COLOR, label="beyond the limit (|ratio| > 1)"),
        Patch(color=_CARRY_COLOR, label="carrying"),
        Line2D([], [], color="0.25", lw=0.8, label="magnet on"),
        Line2D([], [], color="0.25", lw=0.8, ls="--", label="magnet off"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=9, fontsize=8, frameon=False)
    fig.suptitle(_title(traj, limits, what or "trajectory"))
    return fig


# ------------------------------------------------------------------------------ top view


def draw_cell(ax: Axes, work: Workcell, labels: bool = True) -> None:
    """Draw the cell in the cell frame [m]: slots (squares), circles, the robot base.

    Args:
        ax: Axes to draw on (aspect set equal).
        work: Robot and cell.
        labels: Write slot names and circle numbers.
    """
    cell = work.cell
    r = cell.pawn_radius_m
    side = 2.4 * r
    for loc in work.locations.values():
        if loc.kind == "slot":
            ax.add_patch(
                Rectangle(
                    (loc.x_m - side / 2, loc.y_m - side / 2),
                    side,
                    side,
                    fc="none",
                    ec=PLAYER_COLORS[loc.player - 1],
                    lw=1.0,
                    zorder=1,
                )
            )
            if labels:
                dy = -1.0 if loc.player == 1 else 1.0
                ax.text(
                    loc.x_m,
                    loc.y_m + dy * (side / 2 + 0.004),
                    loc.name,
                    ha="center",
                    va="top" if dy < 0 else "bottom",
                    fontsize=7,
                    color="0.25",
                )
        else:
            ax.add_patch(
                Circle((loc.x_m, loc.y_m), 1.3 * r, fc="none", ec="0.35", lw=1.0, zorder=1)
            )
            if labels:
                ax.text(
                    loc.x_m + 1.3 * r,
                    loc.y_m + 1.3 * r,
                    str(loc.index),
                    ha="left",
                    va="bottom",
                    fontsize=7,
                    color="0.25",
                )
    ax.plot([cell.base_x_m], [cell.base_y_m], marker="o", ms=9, mfc="0.3", mec="k", zorder=4)
    ax.plot([cell.base_x_m], [cell.base_y_m], marker="+", ms=14, color="k", zorder=5)
    if labels:
        ax.annotate(
            "robot base\n(J1 axis)",
            (cell.base_x_m, cell.base_y_m),
            xytext=(0, -16),
            textcoords="offset points",
            ha="center",
            va="top",
            fontsize=7,
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x [m] (cell frame)")
    ax.set_ylabel("y [m] (cell frame)")


def _cell_limits(
    work: Workcell, extra: np.ndarray | None = None, margin_m: float = 0.03
) -> tuple[tuple[float, float], tuple[float, float]]:
    """x and y ranges [m] holding every location, the base and ``extra`` points (n, 2)."""
    cell = work.cell
    xs = [loc.x_m for loc in work.locations.values()] + [cell.base_x_m]
    ys = [loc.y_m for loc in work.locations.values()] + [cell.base_y_m]
    if extra is not None and len(extra):
        xs += list(extra[:, 0])
        ys += list(extra[:, 1])
    return (
        (min(xs) - margin_m, max(xs) + margin_m),
        (min(ys) - margin_m - 0.01, max(ys) + margin_m),
    )


def top_figure(
    traj: Trajectory, work: Workcell, limits: LimitSet, what: str = "", rate_hz: float = 200.0
) -> Figure:
    """Top view of the cell with the tool path coloured by tool speed and the arm at events.

    The arm (J1 axis → elbow → tool) is drawn at every magnet event; the tool path is a
    line coloured by the tool tip's 3-D speed with a colour bar in [m/s].

    Args:
        traj: The timed trajectory.
        work: Robot and cell.
        limits: The limits it was timed for (for the title).
        what: What the trajectory is, for the title.
        rate_hz: Sampling rate of the path in [Hz].
    """
    s = traj.sample_uniform(rate_hz)
    x, y, speed = tool_motion(work, s)
    fig = _figure(8.0, 7.2)
    ax = fig.subplots()
    draw_cell(ax, work)
    pts = np.column_stack([x, y])
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    lc = LineCollection(segs, cmap="viridis", lw=2.0, zorder=3)
    lc.set_array(0.5 * (speed[:-1] + speed[1:]))
    lc.set_clim(0.0, max(float(speed.max()), 1e-6))
    ax.add_collection(lc)
    cb = fig.colorbar(lc, ax=ax, shrink=0.8, pad=0.02)
    cb.set_label("tool speed [m/s]")
    arms = [pts]
    events = list(traj.events)
    if events:
        at = traj.sample([ev.time_s for ev in events])
        for ev, q in zip(events, at.q, strict=True):
            arm = _arm_points(work, q)
            arms.append(arm)
            on = ev.kind == "magnet_on"
            ax.plot(
                arm[:, 0],
                arm[:, 1],
                color="0.2",
                lw=1.2,
                ls="-" if on else "--",
                alpha=0.45,
                marker="o",
                ms=3,
                zorder=2,
            )
    ax.plot(x[:1], y[:1], marker="^", color="k", ms=7, ls="none", zorder=6)
    ax.plot(x[-1:], y[-1:], marker="s", color="k", ms=6, ls="none", zorder=6)
    (xl, yl) = _cell_limits(work, np.concatenate(arms))
    ax.set_xlim(*xl)
    ax.set_ylim(*yl)
    handles = [
        Line2D([], [], color="0.2", lw=1.2, alpha=0.6, marker="o", ms=3, label="arm at magnet on"),
        Line2D(
            [],
            [],
            color="0.2",
            lw=1.2,
            ls="--",
            alpha=0.6,
            marker="o",
            ms=3,
            label="arm at magnet off",
        ),
        Line2D([], [], marker="^", color="k", ls="none", label="start"),
        Line2D([], [], marker="s", color="k", ls="none", label="end"),
        Patch(fc="none", ec=PLAYER_COLORS[0], label="player 1 slots"),
        Patch(fc="none", ec=PLAYER_COLORS[1], label="player 2 slots"),
    ]
    ax.legend(handles=handles, loc="upper left", fontsize=7.5, framealpha=0.9)
    peak = float(speed.max())
    ax.set_title(
        f"{_title(traj, limits, what or 'trajectory')}\npeak tool speed {peak:.2f} m/s",
        fontsize=10,
    )
    return fig


# ------------------------------------------------------------------------------ compare


def compare_figure(
    moves: Mapping[str, Trajectory], work: Workcell, limits: LimitSet, what: str = ""
) -> Figure:
    """The same move timed by several methods: J1 and J3 velocity and path progress vs time.

    Args:
        moves: Method → timed move (e.g. :func:`with_dwells` of each method's leg).
        work: Robot and cell (for the tool path length).
        limits: The limits they were timed for.
        what: What the move is, for the title.
    """
    fig = _figure(9.0, 8.0)
    axes = fig.subplots(3, 1, sharex=True)
    lim = limits.joints
    longest = max((m.duration_s for m in moves.values()), default=1.0)
    for ax, j, unit in ((axes[0], 0, "rad/s"), (axes[1], 2, "m/s")):
        _limit_band(ax, -lim.velocity[j], lim.velocity[j])
        ax.set_ylabel(f"{JOINT_NAMES[j]} velocity [{unit}]")
    axes[2].set_ylabel("tool path progress [%]")
    for method, traj in moves.items():
        color = METHOD_COLORS.get(method, None)
        s = traj.dense_samples(1000.0)
        x, y, _ = tool_motion(work, s)
        z = forward(work.robot.geometry, s.q)[:, 2]
        d = np.concatenate(
            [[0.0], np.cumsum(np.sqrt(np.diff(x) ** 2 + np.diff(y) ** 2 + np.diff(z) ** 2))]
        )
        progress = 100.0 * d / d[-1] if d[-1] > 0 else np.zeros_like(d)
        label = f"{method}: {traj.duration_s:.3f} s"
        axes[0].plot(s.t, s.qd[:, 0], color=color, lw=1.4, label=label)
        axes[1].plot(s.t, s.qd[:, 2], color=color, lw=1.4, label=label)
        axes[2].plot(s.t, progress, color=color, lw=1.4, label=label)
        for ax in axes:
            ax.axvline(traj.duration_s, color=color, lw=0.8, ls="--")
    for ax, j in ((axes[0], 0), (axes[1], 2)):
        top = 1.15 * lim.velocity[j]
        ax.set_ylim(-top, 1.3 * top)
    axes[2].set_ylim(-5.0, 118.0)
    axes[0].legend(
        loc="upper right", fontsize=8, title="method: duration", title_fontsize=8, ncol=2
    )
    _note(
        axes[0],
        f"limit ±{lim.velocity[0]:.3g} rad/s (dotted); dashed: end of each move",
    )
    _note(axes[1], f"limit ±{lim.velocity[2]:.3g} m/s; J3 positive down (rise < 0, descent > 0)")
    _note(axes[2], "distance travelled by the tool tip / path length")
    axes[2].set_xlabel(
        f"time [s] from the magnet switching on (a {work.cell.dwell_s:g} s dwell at each end)"
    )
    axes[2].set_xlim(0, longest * 1.02)
    fig.suptitle(
        f"methods compared — {what or 'move'}: speed {limits.speed:g}, "
        f"payload {limits.payload_kg:g} kg, dwells {work.cell.dwell_s:g} s included"
    )
    return fig


# ------------------------------------------------------------------------------ speed sweep


@dataclass(frozen=True)
class SweepPoint:
    """One speed factor of a sort speed sweep, as the figure needs it.

    Attributes:
        speed: Speed factor k.
        cycle_s: Optimal sort cycle [s].
        seed_cycle_s: The report's (seed) order's cycle [s].
        active: Kinds of limit reached (``velocity``, ``acceleration`` …).
    """

    speed: float
    cycle_s: float
    seed_cycle_s: float
    active: tuple[str, ...]


def speed_figure(points: Sequence[SweepPoint], method: str, what: str = "") -> Figure:
    """Sort cycle time against the speed factor, seed order vs optimal, active limits shaded.

    Each speed factor gets a background band coloured by the set of limit classes that are
    active (reached to ≥ 98 %) in the optimal sort at that speed, one colour per set.

    Args:
        points: One per speed factor (e.g. from :func:`sweep_points`).
        method: Timing method (for the title).
        what: What is sorted (``board OXO…``), for the title.
    """
    pts = sorted(points, key=lambda p: p.speed)
    k = np.array([p.speed for p in pts])
    cyc = np.array([p.cycle_s for p in pts])
    seed = np.array([p.seed_cycle_s for p in pts])
    gain = np.where(seed > 0, 100.0 * (seed - cyc) / np.where(seed > 0, seed, 1.0), 0.0)
    fig = _figure(8.5, 7.0)
    ax, axg = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1.3))
    edges = _band_edges(k)
    combos: dict[str, str] = {}
    for (lo, hi), p in zip(edges, pts, strict=True):
        name = " + ".join(p.active) if p.active else "none ≥ 98 %"
        color = combos.setdefault(name, COMBO_COLORS[len(combos) % len(COMBO_COLORS)])
        for a in (ax, axg):
            a.axvspan(lo, hi, color=color, alpha=0.6, lw=0, zorder=0)
    ax.plot(k, seed, "o--", color="tab:gray", label="report's order (seed)")
    ax.plot(k, cyc, "o-", color="tab:red", label="optimal order (MILP)")
    ax.set_ylabel("sort cycle time [s]")
    ax.set_ylim(0, 1.08 * float(max(seed.max(), cyc.max())))
    leg1 = ax.legend(loc="upper right", fontsize=8.5)
    ax.add_artist(leg1)
    ax.legend(
        handles=[Patch(color=c, alpha=0.6, label=n) for n, c in combos.items()],
        loc="upper center",
        fontsize=8,
        title="active limits (optimal sort)",
        title_fontsize=8,
    )
    axg.plot(k, gain, "o-", color="k")
    axg.set_ylabel("gain [%]\n(seed − optimal)/seed")
    axg.set_ylim(min(0.0, 1.25 * float(gain.min())), max(1.0, 1.25 * float(gain.max())))
    axg.set_xlabel("speed factor k (velocity, acceleration, jerk limits × k)")
    axg.set_xlim(edges[0][0], edges[-1][1])
    axg.set_xticks(k)
    axg.set_xticklabels([f"{v:g}" for v in k])
    fig.suptitle(f"{method} — sort of {what or 'the board'}: cycle time vs speed factor")
    return fig


def _band_edges(k: np.ndarray) -> list[tuple[float, float]]:
    if len(k) == 1:
        return [(k[0] - 0.05, k[0] + 0.05)]
    mids = 0.5 * (k[1:] + k[:-1])
    lo = np.concatenate([[k[0] - (mids[0] - k[0])], mids])
    hi = np.concatenate([mids, [k[-1] + (k[-1] - mids[-1])]])
    return list(zip(lo.tolist(), hi.tolist(), strict=True))


def sweep_points(rows: Sequence[object]) -> list[SweepPoint]:
    """:class:`SweepPoint` s from :func:`scara_traj.sequencing.sort_speed_sweep` rows."""
    return [
        SweepPoint(
            float(r.speed),  # type: ignore[attr-defined]
            float(r.cycle_s),  # type: ignore[attr-defined]
            float(r.seed_cycle_s),  # type: ignore[attr-defined]
            tuple(r.active),  # type: ignore[attr-defined]
        )
        for r in rows
    ]


# ------------------------------------------------------------------------------ animation


@dataclass(frozen=True)
class PawnTrack:
    """Where one pawn is over a trajectory.

    Attributes:
        player: Owner (1 or 2).
        start: Location it stands on at time 0.
        carries: (on, off, destination) of every carry: times in [s], location name.
    """

    player: int
    start: str
    carries: tuple[tuple[float, float, str], ...]

    def location(self, t: float) -> str | None:
        """Location at time ``t`` [s], or None while carried."""
        loc = self.start
        for on, off, dst in self.carries:
            if t < on:
                return loc
            if t < off or not dst:
                return None
            loc = dst
        return loc


def pawn_tracks(traj: Trajectory, pawns: Mapping[str, int]) -> tuple[PawnTrack, ...]:
    """Follow the pawns through the magnet events of ``traj``.

    Args:
        traj: The timed trajectory.
        pawns: Location name → owner (1 or 2) at time 0.

    Raises:
        InvalidMoveError: when the magnet switches on where no pawn stands.
    """
    where = {loc: i for i, loc in enumerate(pawns)}
    carries: list[list[tuple[float, float, str]]] = [[] for _ in pawns]
    held: tuple[int, float] | None = None
    for ev in traj.events:
        if ev.kind == "magnet_on":
            if ev.location not in where:
                raise InvalidMoveError(f"no pawn at {ev.location} at t = {ev.time_s:.3f} s")
            held = (where.pop(ev.location), ev.time_s)
        elif held is not None:
            i, t_on = held
            carries[i].append((t_on, ev.time_s, ev.location))
            where[ev.location] = i
            held = None
    if held is not None:
        carries[held[0]].append((held[1], np.inf, ""))
    return tuple(
        PawnTrack(player, loc, tuple(c))
        for (loc, player), c in zip(pawns.items(), carries, strict=True)
    )


def pawns_after(traj: Trajectory, pawns: Mapping[str, int]) -> dict[str, int]:
    """Location → owner of every pawn at the end of ``traj``, from its state at the start."""
    out: dict[str, int] = {}
    for track in pawn_tracks(traj, pawns):
        loc = track.location(np.inf)
        if loc is None:
            raise InvalidMoveError(f"a pawn of player {track.player} is still carried at the end")
        out[loc] = track.player
    return out


def full_storage(work: Workcell) -> dict[str, int]:
    """Location → owner with every pawn in its owner's storage (the start of a game)."""
    return {loc.name: loc.player for p in (1, 2) for loc in work.slots(p)}


_SAME_PLACE = re.compile(r"(?:\w+ )?move (\S+)→(\S+)$")


def segment_text(label: str) -> str:
    """A segment label for people: the final ``move c7→c7`` (a rise on the spot) is a depart."""
    m = _SAME_PLACE.fullmatch(label)
    return f"depart {m[1]}" if m and m[1] == m[2] else label


def frame_times(
    duration_s: float, fps: float, speedup: float, max_frames: int = MAX_FRAMES
) -> tuple[np.ndarray, float]:
    """Trajectory times of the GIF frames and the playback interval between frames.

    GIF frame delays are whole centiseconds, so the interval is ``1/fps`` rounded to one
    (at least 0.02 s) and lengthened when needed to respect ``max_frames``; frames are that
    interval × ``speedup`` apart in trajectory time, the last one at the end.

    Args:
        duration_s: Trajectory duration [s].
        fps: Frames per second of playback.
        speedup: Playback speed (2 = twice real time).
        max_frames: Cap on the number of frames.

    Returns:
        (times [s], interval [s]).
    """
    play_s = duration_s / speedup
    cs = max(2, round(100.0 / fps))
    if play_s / (cs / 100.0) + 2 > max_frames:
        cs = max(cs, int(np.ceil(100.0 * play_s / max(max_frames - 2, 1))))
    step = cs / 100.0 * speedup
    times = np.arange(0.0, duration_s, step)
    if len(times) == 0 or duration_s - times[-1] > 1e-9:
        times = np.append(times, duration_s)
    if len(times) < 2:
        times = np.array([0.0, duration_s])
    return times, cs / 100.0


def animation_gif(
    traj: Trajectory,
    work: Workcell,
    pawns: Mapping[str, int],
    fps: float = 10.0,
    speedup: float = 1.0,
    max_frames: int = MAX_FRAMES,
    what: str = "",
    dpi: float = 100.0,
    hold_s: float = 1.0,
) -> bytes:
    """A GIF of the top view: arm, tool path, pawns (moving with the tool while carried).

    Every frame shows a clock and the label of the current segment (``carry s1,1→c5`` …).
    Frames are rendered with Agg (static background drawn once) and assembled with PIL,
    sharing one palette.

    Args:
        traj: The timed trajectory.
        work: Robot and cell.
        pawns: Location name → owner (1 or 2) at time 0.
        fps: Playback frames per second.
        speedup: Playback speed relative to real time.
        max_frames: Cap on the number of frames (see :func:`frame_times`).
        what: What is animated, for the title.
        dpi: Resolution of the frames [dots per inch] (frames are 6.4 × 5.6 in).
        hold_s: How long the last frame stays before the GIF loops [s].

    Raises:
        ValueError: for a non-positive fps or speedup, or fewer than 2 frames.
        InvalidMoveError: when the magnet switches on where no pawn stands.
    """
    from PIL import Image

    if not (fps > 0 and speedup > 0 and max_frames >= 2):
        raise ValueError("fps and speedup must be > 0 and max_frames ≥ 2")
    times, interval_s = frame_times(traj.duration_s, fps, speedup, max_frames)
    s = traj.sample(times)
    x, y, _ = tool_motion(work, s)
    dense = traj.sample_uniform(200.0)
    px, py, _ = tool_motion(work, dense)
    tracks = pawn_tracks(traj, pawns)
    starts = traj.segment_times()
    arms = np.array([_arm_points(work, q) for q in s.q])
    fig = _figure(6.4, 5.6, dpi)
    ax = fig.subplots()
    draw_cell(ax, work)
    (xl, yl) = _cell_limits(work, arms.reshape(-1, 2))
    ax.set_xlim(*xl)
    ax.set_ylim(*yl)
    (trail,) = ax.plot([], [], color="0.6", lw=1.0, zorder=2, animated=True)
    (arm,) = ax.plot(
        [],
        [],
        color="0.15",
        lw=3.0,
        marker="o",
        ms=5,
        zorder=6,
        solid_capstyle="round",
        animated=True,
    )
    (tool,) = ax.plot(
        [], [], marker="o", ms=8, mfc="none", mec="k", mew=1.5, zorder=9, animated=True
    )
    r = work.cell.pawn_radius_m
    discs = []
    for track in tracks:
        disc = Circle(
            (0, 0), r, fc=PLAYER_COLORS[track.player - 1], ec="k", lw=0.6, zorder=5, animated=True
        )
        ax.add_patch(disc)
        discs.append(disc)
    fig.suptitle(f"{traj.method} — {what or 'cycle'}: {traj.duration_s:.2f} s", fontsize=10)
    clock = ax.set_title("t = 0.00 s", loc="left", fontsize=9, family="monospace")
    label = ax.set_title(traj.labels[0], loc="right", fontsize=9)
    clock.set_animated(True)
    label.set_animated(True)
    ax.legend(
        handles=[
            Patch(color=PLAYER_COLORS[0], label="player 1 (X)"),
            Patch(color=PLAYER_COLORS[1], label="player 2 (O)"),
            Line2D([], [], marker="o", ms=8, mfc="gold", mec="k", ls="none", label="magnet on"),
            Line2D([], [], color="0.6", lw=1.0, label="tool path"),
        ],
        loc="upper left",
        fontsize=7.5,
    )
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)  # type: ignore[attr-defined]
    frames: list[Image.Image] = []
    palette: Image.Image | None = None
    for i, t in enumerate(times):
        pts = arms[i]
        arm.set_data(pts[:, 0], pts[:, 1])
        tool.set_data([x[i]], [y[i]])
        tool.set_markerfacecolor("gold" if s.magnet[i] else "none")
        n = int(np.searchsorted(dense.t, t, side="right"))
        trail.set_data(np.append(px[:n], x[i]), np.append(py[:n], y[i]))
        for disc, track in zip(discs, tracks, strict=True):
            loc = track.location(float(t))
            if loc is None:
                disc.center = (float(x[i]), float(y[i]))
                disc.set_zorder(8)
            else:
                where = work.location(loc)
                disc.center = (where.x_m, where.y_m)
                disc.set_zorder(5)
        k = int(np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(traj.labels) - 1))
        clock.set_text(f"t = {t:5.2f} s")
        label.set_text(segment_text(traj.labels[k]))
        canvas.restore_region(background)  # type: ignore[attr-defined]
        for artist in sorted([trail, arm, tool, *discs], key=lambda a: a.get_zorder()):
            ax.draw_artist(artist)
        fig.draw_artist(clock)
        fig.draw_artist(label)
        rgb = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3])  # type: ignore[attr-defined]
        if palette is None:
            palette = rgb.quantize(colors=128, method=Image.Quantize.MEDIANCUT)
        frames.append(rgb.quantize(palette=palette, dither=Image.Dither.NONE))
    ms = int(round(1000 * interval_s))
    durations = [ms] * (len(frames) - 1) + [max(ms, int(round(1000 * hold_s)))]
    buf = io.BytesIO()
    frames[0].save(
        buf,
        format="GIF",
        save_all=True,
        append_images=frames[1:],
        duration=durations,
        loop=0,
    )
    return buf.getvalue()


__all__ = [
    "COMBO_COLORS",
    "FORMATS",
    "JOINT_COLORS",
    "KINDS",
    "MAX_FRAMES",
    "METHOD_COLORS",
    "PLAYER_COLORS",
    "PawnTrack",
    "SweepPoint",
    "animation_gif",
    "compare_figure",
    "draw_cell",
    "figure_bytes",
    "frame_times",
    "full_storage",
    "job_move",
    "joints_figure",
    "pawn_tracks",
    "pawns_after",
    "segment_text",
    "speed_figure",
    "sweep_points",
    "tool_motion",
    "top_figure",
    "with_dwells",
]
