"""``scara-traj check FILE``: validate a CSV or JSON trajectory file by the validator's rules.

Exit 0 when the file is a valid trajectory (one summary line, after a note on a step
coarser than 1 ms, whose motion between samples is not verified), 1 when it is not (one line per
violation), 2 when it cannot be read or is not a trajectory file (one line on stderr). The
file's metadata (robot, cell, method, speed, payload) is used unless overridden; a file without
any is checked with the defaults (docs/errors.md, "Checking a trajectory file").
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from scara_traj.cell import Workcell
from scara_traj.check import (
    EXTERNAL_METHOD,
    SampledFile,
    check_samples,
    read_trajectory_file,
    violation_line,
)
from scara_traj.cli.common import (
    DEFAULT_CELL,
    DEFAULT_ROBOT,
    config_file,
    file_sha256,
    speed_value,
)
from scara_traj.config import load_cell, load_robot
from scara_traj.data import BUNDLED
from scara_traj.errors import ExportError
from scara_traj.timing.registry import REGISTRY
from scara_traj.validation import limit_set

DEFAULT_MAX_VIOLATIONS = 20


def _count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 1")
    return n


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "check",
        help="validate a trajectory file: CSV, JSON, ROS YAML or rosbag (exit 0 valid, 1 "
        "invalid, 2 unreadable)",
    )
    p.add_argument(
        "file",
        metavar="FILE",
        help="trajectory file: CSV or JSON (scara-traj's columns), a ROS JointTrajectory YAML "
        "or FollowJointTrajectory goal (.yaml), or a rosbag folder",
    )
    p.add_argument(
        "--robot",
        type=config_file,
        default=None,
        help="robot config YAML or bundled name (default: the file's robot, else cobra_s350)",
    )
    p.add_argument(
        "--cell",
        type=config_file,
        default=None,
        help="cell config YAML or bundled name (default: the file's cell, else tictactoe)",
    )
    p.add_argument(
        "--speed",
        type=speed_value,
        default=None,
        metavar="K",
        help="speed factor in 0.01..1 the limits are scaled by (default: the file's, else 1)",
    )
    p.add_argument(
        "--payload",
        type=float,
        default=None,
        metavar="KG",
        help="mass carried while the magnet is on [kg] (default: the file's, else the pawn's)",
    )
    p.add_argument(
        "--jerk",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="check jerk (default: whether the file's method is jerk-limited, else no)",
    )
    p.add_argument(
        "--max-violations",
        type=_count,
        default=DEFAULT_MAX_VIOLATIONS,
        metavar="N",
        help=f"print at most N violations (default {DEFAULT_MAX_VIOLATIONS})",
    )
    p.set_defaults(run=run)


def _config(given: str | None, meta: Mapping[str, Any], key: str, default: str, f: str) -> str:
    """The config to load: as given; else the file the export was made with (its
    ``<key>_file``, when it is still there with the same ``<key>_sha256``); else the bundled one
    the file's metadata names; else the default."""
    if given is not None:
        return given
    path, digest = meta.get(f"{key}_file"), meta.get(f"{key}_sha256")
    if isinstance(path, str) and Path(path).is_file():
        if not isinstance(digest, str) or file_sha256(Path(path)) == digest:
            return path
        raise ExportError(
            f, f"was exported with the {key} {path}, which has changed since: give --{key} FILE"
        )
    name = meta.get(key)
    if name is None:
        return default
    if not isinstance(name, str) or f"{name}.yaml" not in BUNDLED:
        where = f" (exported with {path}, which is gone)" if isinstance(path, str) else ""
        raise ExportError(
            f, f"names {key} {name!r}, which is not a bundled config{where}: give --{key} FILE"
        )
    bundled = config_file(name)
    if isinstance(path, str) and isinstance(digest, str) and file_sha256(Path(bundled)) != digest:
        # The file is gone and the bundled config of that name is not what it held.
        raise ExportError(
            f, f"was exported with the {key} {path}, which is gone: give --{key} FILE"
        )
    return bundled


def _meta_number(sampled: SampledFile, key: str) -> float | None:
    value = sampled.meta.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ExportError(sampled.source, f"has a metadata {key} that is not a number: {value!r}")
    return float(value)


def _method(sampled: SampledFile, jerk: bool | None) -> tuple[str, bool]:
    """(method named, jerk checked): the file's method, its jerk from the timing registry
    (or the file's ``jerk_limited``), unless ``--jerk``/``--no-jerk`` says otherwise."""
    method = sampled.meta.get("method", EXTERNAL_METHOD)
    if not isinstance(method, str) or not method:
        raise ExportError(sampled.source, f"has a metadata method that is not a name: {method!r}")
    if jerk is not None:
        return method, jerk
    declared = sampled.meta.get("jerk_limited")
    if isinstance(declared, bool):
        return method, declared
    entry = REGISTRY.get(method)
    return method, bool(entry and entry.jerk_limited)


def run(args: argparse.Namespace) -> int:
    sampled = read_trajectory_file(args.file)
    meta = sampled.meta
    robot = load_robot(_config(args.robot, meta, "robot", str(DEFAULT_ROBOT), sampled.source))
    cell = load_cell(_config(args.cell, meta, "cell", str(DEFAULT_CELL), sampled.source))
    work = Workcell.build(robot, cell)
    speed = args.speed if args.speed is not None else _meta_number(sampled, "speed")
    payload = args.payload if args.payload is not None else _meta_number(sampled, "payload_kg")
    limits = limit_set(work, 1.0 if speed is None else speed, payload)
    method, jerk = _method(sampled, args.jerk)
    report = check_samples(sampled.samples, work, limits, method, jerk)
    if report.ok:
        if report.coarse:
            print(
                f"note: steps up to {report.max_step_s * 1e3:.4g} ms, coarser than the 1 kHz "
                "the validator samples at: the motion between samples is not verified (export "
                "at --rate 1000 or more to verify it)"
            )
        where = " at its samples" if report.coarse else ""
        print(
            f"valid{where}: {report.samples} samples, {report.duration_s:.4f} s, method {method} "
            f"(jerk {'checked' if jerk else 'not checked'}), speed {limits.speed:g}, payload "
            f"{limits.payload_kg:g} kg, robot {robot.name}, cell {cell.name}"
        )
        return 0
    shown = report.violations[: args.max_violations]
    for v in shown:
        print(violation_line(v, sampled.line_at(v.time_s)))
    more = len(report.violations) - len(shown)
    if more:
        print(f"... and {more} more violation(s)")
    print(
        f"invalid: {len(report.violations)} violation(s) in {report.samples} samples, "
        f"{report.duration_s:.4f} s, method {method}, speed {limits.speed:g}, payload "
        f"{limits.payload_kg:g} kg, robot {robot.name}, cell {cell.name}"
    )
    return 1


__all__ = ["DEFAULT_MAX_VIOLATIONS", "add_parser", "run"]
