"""A GIF of the top view through a trajectory: arm, tool path, pawns moving with the tool
(``scara-traj animate``)."""

from __future__ import annotations

import io
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch
from matplotlib.text import Text

from scara_traj.cell import Workcell
from scara_traj.pawns import PawnTrack, pawn_tracks
from scara_traj.plotting.common import (
    MAX_FRAMES,
    PLAYER_COLORS,
    arm_points,
    new_figure,
    tool_motion,
)
from scara_traj.plotting.top import cell_limits, draw_cell
from scara_traj.trajectory import Trajectory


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


@dataclass(frozen=True)
class _Artists:
    """What changes from frame to frame (drawn over the static background)."""

    trail: Line2D
    arm: Line2D
    tool: Line2D
    discs: tuple[Circle, ...]
    clock: Text
    label: Text

    def moving(self) -> list[Artist]:
        """The axes' moving artists, bottom to top."""
        return sorted([self.trail, self.arm, self.tool, *self.discs], key=lambda a: a.get_zorder())


def _setup(
    ax: Axes, work: Workcell, tracks: tuple[PawnTrack, ...], arms: np.ndarray, label_text: str
) -> _Artists:
    """Draw the cell and the legend on ``ax``; create the animated artists.

    ``label_text`` is the segment label the layout is computed with.
    """
    draw_cell(ax, work)
    (xl, yl) = cell_limits(work, arms.reshape(-1, 2))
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
    clock = ax.set_title("t = 0.00 s", loc="left", fontsize=9, family="monospace")
    label = ax.set_title(label_text, loc="right", fontsize=9)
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
    return _Artists(trail, arm, tool, tuple(discs), clock, label)


def _place_pawns(
    art: _Artists, tracks: tuple[PawnTrack, ...], work: Workcell, t: float, tool_xy: tuple
) -> None:
    """Each pawn on its location at ``t`` [s], or on the tool (above the others) if carried."""
    for disc, track in zip(art.discs, tracks, strict=True):
        loc = track.location(t)
        if loc is None:
            disc.center = tool_xy
            disc.set_zorder(8)
        else:
            where = work.location(loc)
            disc.center = (where.x_m, where.y_m)
            disc.set_zorder(5)


def _gif_bytes(frames: list, interval_s: float, hold_s: float) -> bytes:
    """PIL frames as a looping GIF, ``interval_s`` [s] apart, the last held ``hold_s`` [s]."""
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

    Every frame shows a clock and the caption of the current segment (``carry s1,1→c5`` …,
    see :attr:`scara_traj.trajectory.SegmentInfo.caption`). Frames are rendered with Agg
    (static background drawn once) and assembled with PIL, sharing one palette.

    Args:
        traj: The timed trajectory.
        work: Robot and cell.
        pawns: Location name → owner (1 or 2) at time 0, e.g.
            :meth:`scara_traj.tasks.CellState.pawns`.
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
    arms = np.array([arm_points(work, q) for q in s.q])
    fig = new_figure(6.4, 5.6, dpi)
    ax = fig.subplots()
    art = _setup(ax, work, tracks, arms, traj.info[0].text)
    fig.suptitle(f"{traj.method} — {what or 'cycle'}: {traj.duration_s:.2f} s", fontsize=10)
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)  # type: ignore[attr-defined]
    frames: list[Image.Image] = []
    palette: Image.Image | None = None
    last = len(traj.segments) - 1
    for i, t in enumerate(times):
        art.arm.set_data(arms[i][:, 0], arms[i][:, 1])
        art.tool.set_data([x[i]], [y[i]])
        art.tool.set_markerfacecolor("gold" if s.magnet[i] else "none")
        n = int(np.searchsorted(dense.t, t, side="right"))
        art.trail.set_data(np.append(px[:n], x[i]), np.append(py[:n], y[i]))
        _place_pawns(art, tracks, work, float(t), (float(x[i]), float(y[i])))
        k = int(np.clip(np.searchsorted(starts, t, side="right") - 1, 0, last))
        art.clock.set_text(f"t = {t:5.2f} s")
        art.label.set_text(traj.info[k].caption)
        canvas.restore_region(background)  # type: ignore[attr-defined]
        for artist in art.moving():
            ax.draw_artist(artist)
        fig.draw_artist(art.clock)
        fig.draw_artist(art.label)
        rgb = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3])  # type: ignore[attr-defined]
        if palette is None:
            palette = rgb.quantize(colors=128, method=Image.Quantize.MEDIANCUT)
        frames.append(rgb.quantize(palette=palette, dither=Image.Dither.NONE))
    return _gif_bytes(frames, interval_s, hold_s)


__all__ = ["animation_gif", "frame_times"]
