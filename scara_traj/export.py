"""Exports of timed trajectories: CSV, JSON, a ROS JointTrajectory-shaped YAML, a V+ program.

Every function returns text; the CLI writes it atomically. Sampled formats are uniform in
time at ``rate_hz`` with the last sample exactly at the duration. SI units: s, rad, m.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import yaml

from scara_traj.cell import Workcell
from scara_traj.config import JOINT_NAMES
from scara_traj.errors import InvalidMoveError
from scara_traj.planner import Dwell, Leg, Plan
from scara_traj.trajectory import Samples, Trajectory
from scara_traj.validate import LimitSet

CSV_COLUMNS: tuple[str, ...] = (
    "t",
    "q1",
    "q2",
    "q3",
    "q4",
    "qd1",
    "qd2",
    "qd3",
    "qd4",
    "qdd1",
    "qdd2",
    "qdd3",
    "qdd4",
    "magnet",
)


def _samples(traj: Trajectory, rate_hz: float) -> Samples:
    if not (math.isfinite(rate_hz) and 1.0 <= rate_hz <= 1e5):
        raise InvalidMoveError(f"rate must be in 1..100000 Hz (got {rate_hz!r})")
    if traj.duration_s <= 0.0:
        raise InvalidMoveError("nothing to export: the trajectory has zero duration")
    return traj.sample_uniform(rate_hz)


def metadata(traj: Trajectory, work: Workcell, limits: LimitSet) -> dict[str, Any]:
    """What a reader needs to interpret an export: robot, cell, method, limits, events."""
    lim = limits.joints
    return {
        "robot": work.robot.name,
        "cell": work.cell.name,
        "method": traj.method,
        "speed": limits.speed,
        "payload_kg": limits.payload_kg,
        "duration_s": traj.duration_s,
        "joint_names": list(JOINT_NAMES),
        "units": {"t": "s", "q": ["rad", "rad", "m", "rad"]},
        "limits": {
            "position_min": lim.position_min.tolist(),
            "position_max": lim.position_max.tolist(),
            "velocity": lim.velocity.tolist(),
            "acceleration": lim.acceleration.tolist(),
            "jerk": lim.jerk.tolist(),
            "effort": lim.effort.tolist(),
            "retention_accel_m_s2": limits.retention_accel_m_s2,
        },
        "events": [
            {"time_s": e.time_s, "kind": e.kind, "location": e.location, "dwell_s": e.dwell_s}
            for e in traj.events
        ],
    }


def to_csv(traj: Trajectory, rate_hz: float = 1000.0, meta: Mapping[str, Any] | None = None) -> str:
    """Uniformly sampled CSV with the columns of :data:`CSV_COLUMNS`.

    ``#`` comment lines with metadata (JSON values) come first when ``meta`` is given.
    """
    s = _samples(traj, rate_hz)
    buf = io.StringIO()
    for key, value in (meta or {}).items():
        if key != "events":
            buf.write(f"# {key}: {json.dumps(value)}\n")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    data = np.column_stack([s.t, s.q, s.qd, s.qdd, s.magnet.astype(float)])
    for row in data:
        w.writerow([repr(float(x)) for x in row[:-1]] + [int(row[-1])])
    return buf.getvalue()


def read_csv(text: str) -> Samples:
    """Read back a CSV written by :func:`to_csv` (comment lines skipped).

    Raises:
        InvalidMoveError: when the header is not the expected one.
    """
    lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    rows = list(csv.reader(lines))
    if not rows or tuple(rows[0]) != CSV_COLUMNS:
        raise InvalidMoveError(f"not a scara-traj CSV: header must be {','.join(CSV_COLUMNS)}")
    a = np.array(rows[1:], dtype=float)
    return Samples(a[:, 0], a[:, 1:5], a[:, 5:9], a[:, 9:13], np.zeros((len(a), 4)), a[:, 13] > 0.5)


def to_json(traj: Trajectory, meta: Mapping[str, Any], rate_hz: float = 1000.0) -> str:
    """JSON with the metadata and uniformly sampled ``samples`` (t, q, qd, qdd, magnet)."""
    s = _samples(traj, rate_hz)
    doc = dict(meta)
    doc["rate_hz"] = rate_hz
    doc["samples"] = {
        "t": s.t.tolist(),
        "q": s.q.tolist(),
        "qd": s.qd.tolist(),
        "qdd": s.qdd.tolist(),
        "magnet": [bool(m) for m in s.magnet],
    }
    return json.dumps(doc, indent=1)


def to_ros(traj: Trajectory, rate_hz: float = 100.0) -> str:
    """A ``trajectory_msgs/JointTrajectory``-shaped YAML document.

    ``points`` carry positions, velocities, accelerations and ``time_from_start`` as
    ``{sec, nanosec}``; the last point is at the duration.
    """
    s = _samples(traj, rate_hz)
    points = []
    for i, t in enumerate(s.t):
        sec = int(math.floor(t))
        nsec = int(round((t - sec) * 1e9))
        if nsec >= 1_000_000_000:
            sec, nsec = sec + 1, nsec - 1_000_000_000
        points.append(
            {
                "positions": [float(v) for v in s.q[i]],
                "velocities": [float(v) for v in s.qd[i]],
                "accelerations": [float(v) for v in s.qdd[i]],
                "effort": [],
                "time_from_start": {"sec": sec, "nanosec": nsec},
            }
        )
    doc = {"header": {"frame_id": "base_link"}, "joint_names": list(JOINT_NAMES), "points": points}
    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    return yaml.dump(doc, Dumper=dumper, sort_keys=False)


def _vplus_name(name: str) -> str:
    """V+ location variable for a place: ``c5`` → ``c5``, ``s1,3`` → ``s1.3``."""
    return name.replace(",", ".")


def to_vplus(plan: Plan, work: Workcell, limits: LimitSet, program: str = "tictactoe") -> str:
    """A V+ program performing ``plan`` as the report's stop-and-go program does.

    Locations are computed from the cell config (cell frame, in mm, relative to the frame
    ``origin`` at ``s1,1``); ``APPRO``/``DEPART`` by the clearance, ``BREAK`` before every
    magnet switch (the plan stops there), ``SIGNAL 97`` / ``SIGNAL -97`` for the magnet.
    """
    cell = work.cell
    out = io.StringIO()
    w = out.write
    mm = 1000.0
    depart_mm = cell.clearance_m * mm
    w(f".PROGRAM {program}()\n")
    w(f"    ; Generated by scara-traj for robot {work.robot.name} in cell {cell.name}.\n")
    w(f"    ; Stop-and-go (BREAK after every motion), speed factor {limits.speed:g}: V+'s own\n")
    w("    ; blending of DEPART/APPRO corners is not bound to keep motion below the clearance\n")
    w("    ; height vertical, so the program keeps the BREAKs whatever method timed the plan.\n")
    w(
        "    ; 'origin': the taught pick location of s1,1 (tool tip on the pawn top, cell frame"
        " axes); offsets in mm.\n"
    )
    used: list[str] = []
    for step in plan.steps:
        names = [step.place.name] if isinstance(step, Dwell) else [step.src.name, step.dst.name]
        for n in names:
            if n not in used:
                used.append(n)
    for n in used:
        loc = work.location(n)
        w(
            f"    SET {_vplus_name(n)} = SHIFT(origin BY {loc.x_m * mm:.2f}, {loc.y_m * mm:.2f}, "
            "0.00)\n"
        )
    w(f"    {cell.arm.upper()}\n")
    w(f"    SPEED {limits.speed * 100:.0f} ALWAYS\n")
    w("    ACCEL (0) 100, 100\n")
    w(f"    SIGNAL -{cell.magnet_output}\n")
    w(f"    APPRO {_vplus_name(plan.start.name)}, {depart_mm:.2f}  ; start pose\n")
    w("    BREAK\n")
    for step in plan.steps:
        if isinstance(step, Leg):
            if step.src_down:
                w(f"    DEPART {depart_mm:.2f}\n")
                w("    BREAK\n")
            if "transit" in step.kinds or step.dst_down:
                if step.dst_down:
                    w(f"    APPRO {_vplus_name(step.dst.name)}, {depart_mm:.2f}\n")
                    w("    BREAK\n")
                    w(f"    MOVE {_vplus_name(step.dst.name)}\n")
                    w("    BREAK\n")
        else:
            sign = "" if step.kind == "magnet_on" else "-"
            w(
                f"    SIGNAL {sign}{cell.magnet_output}  ; magnet "
                f"{'on' if sign == '' else 'off'} at {step.place.name}\n"
            )
            w(f"    WAIT.EVENT , {step.duration_s:.3f}\n")
    w(".END\n")
    return out.getvalue()
