"""``scara-traj export``: a timed game and/or sort as CSV, JSON, ROS YAML (a JointTrajectory or
a FollowJointTrajectory goal), a ROS 2 bag or a V+ program."""

from __future__ import annotations

import argparse
import os
import sys

from scara_traj.cli.common import (
    add_cycle_args,
    add_method_arg,
    add_moves_args,
    config_provenance,
    cycle_cache,
    cycle_plan,
    given,
    load_work,
    rate_value,
    read_moves,
    refuse_ignored,
    refuse_stdout,
    require_output,
    write_output,
)
from scara_traj.config.cell import circle_name
from scara_traj.cycle import PARTS, time_cycle
from scara_traj.errors import UsageError
from scara_traj.export import metadata, to_csv, to_json, to_ros, to_ros_goal
from scara_traj.game import parse_transcript
from scara_traj.trajectory import Trajectory, concatenate
from scara_traj.validation import limit_set

FORMATS = ("csv", "json", "ros", "ros-goal", "rosbag", "vplus")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("export", help="export the timed trajectory of a game and its sort")
    add_method_arg(p)
    add_moves_args(p)
    p.add_argument("--part", choices=PARTS, default="both", help="game, sort or both")
    p.add_argument(
        "--format",
        choices=FORMATS,
        default=None,
        help="output format (default: from the file extension; a name ending in / is a rosbag "
        "folder; else csv)",
    )
    p.add_argument(
        "--rate", type=rate_value, default=1000.0, metavar="HZ", help="sampling rate [Hz]"
    )
    p.add_argument(
        "--live",
        action="store_true",
        help="V+ only: the live game program (players type circle numbers; no --moves)",
    )
    add_cycle_args(p, "file to write")
    p.set_defaults(run=run)


NOT_EXPORTS = {
    "png": "an image (scara-traj plot)",
    "svg": "an image (scara-traj plot)",
    "pdf": "a document",
    "jpg": "an image",
    "jpeg": "an image",
    "gif": "an animation (scara-traj animate)",
    "urdf": "a robot model (scara-traj urdf)",
    "html": "a web page",
}
"""Extensions ``-o`` refuses without ``--format`` (they were written as CSV): what they are."""


def output_format(args: argparse.Namespace) -> str:
    """``--format``, or the format ``-o``'s name implies (a folder/: rosbag; .json; .yaml/.yml:
    ros; .v2/.pg: vplus; else csv); refuses an image's or a document's name."""
    if args.format:
        return args.format
    if args.output.endswith(("/", os.sep)):
        return "rosbag"
    ext = args.output.rsplit(".", 1)[-1].lower() if "." in args.output else ""
    if ext in NOT_EXPORTS:
        raise UsageError(
            f"export: -o {args.output}: .{ext} is {NOT_EXPORTS[ext]}, not an export (CSV, JSON, "
            "ROS YAML, V+ or a rosbag folder/): give another name or --format"
        )
    return {"json": "json", "yaml": "ros", "yml": "ros", "v2": "vplus", "pg": "vplus"}.get(
        ext, "csv"
    )


def run(args: argparse.Namespace) -> int:
    args.policy, args.order = cycle_plan(args)
    work = load_work(args)
    limits = limit_set(work, args.speed, args.payload)
    if args.live or output_format(args) == "vplus":
        return _run_vplus(args, work, limits)
    if output_format(args) == "rosbag":
        refuse_stdout(args.output, "a rosbag (a folder)")
    else:
        require_output(args.output)  # a bad -o is refused before the timing, not after
    text = read_moves(args)
    if text is None:
        raise UsageError('export needs --moves (a transcript, e.g. "5 1 9 3 7")')
    moves = parse_transcript(text, work.cell.grid_size)
    cache = cycle_cache(args, work, moves, args.method, limits, args.policy, args.order)
    timed = time_cycle(work, moves, args.method, limits, args.policy, args.order, cache)
    traj = timed.part(args.part)
    meta = metadata(traj, work, limits)
    meta.update(moves=[circle_name(m) for m in moves], part=args.part, board=timed.plan.board)
    meta.update(config_provenance(args))
    fmt = output_format(args)
    write_trajectory(traj, fmt, args.output, args.rate, meta)
    print(
        f"wrote {args.output} ({fmt}): {args.method} {args.part}, {traj.duration_s:.4f} s, "
        f"{len(traj.events)} magnet events"
    )
    return 0


def write_trajectory(traj: Trajectory, fmt: str, output: str, rate_hz: float, meta: dict) -> None:
    """Write a validated trajectory in one of :data:`FORMATS` but ``vplus`` (atomically; a
    rosbag as a folder)."""
    if fmt == "rosbag":
        from scara_traj.rosbag import write_rosbag  # rosbags only when a bag is written

        write_rosbag(traj, output, rate_hz, meta=meta)
        return
    writers = {
        "csv": lambda: to_csv(traj, rate_hz, meta),
        "json": lambda: to_json(traj, meta, rate_hz),
        "ros": lambda: to_ros(traj, rate_hz, meta),
        "ros-goal": lambda: to_ros_goal(traj, rate_hz, meta=meta),
    }
    text = writers[fmt]()
    write_output(output, lambda f: f.write(text))


def _run_vplus(args: argparse.Namespace, work, limits) -> int:
    """The V+ branch: a program of the transcript's cycle, or the live game (docs/vplus.md)."""
    from scara_traj.vplus import cycle_program, live_program

    if output_format(args) != "vplus":
        raise UsageError("--live writes a V+ program: use --format vplus or a .v2 file")
    refuse_ignored(args, ["--rate"], "with a V+ program: V+ interpolates the motions itself")
    if args.live:
        if args.moves is not None or args.moves_file is not None:
            raise UsageError("--live takes no --moves: the players type them")
        refuse_ignored(
            args,
            ["--part", "--plan", "--policy", "--order"],
            "with --live: the players choose the moves",
        )
        prog = live_program(work, args.method, limits)
        what = "live game program ttt()"
    else:
        text = read_moves(args)
        if text is None:
            raise UsageError('export needs --moves (a transcript, e.g. "5 1 9 3 7")')
        moves = parse_transcript(text, work.cell.grid_size)
        prog = cycle_program(work, moves, args.method, limits, args.policy, args.order, args.part)
        what = (
            f"{args.part}, {prog.duration_s:.4f} s, {prog.slowed} of {prog.motions} motions slowed"
        )
    write_output(args.output, lambda f: f.write(prog.text))
    print(f"wrote {args.output} (vplus): {prog.family} {what}")
    note = prog.note(args.order)
    if note and given(args, "method") and not getattr(args, "quiet", False):
        print(note, file=sys.stderr)  # a note on what was asked: stderr, as every note
    return 0


__all__ = ["FORMATS", "add_parser", "concatenate", "output_format", "run", "write_trajectory"]
