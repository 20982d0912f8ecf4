"""``scara-traj info``: the robot, the cell and every location with its joint values (``--json``:
the same as JSON, SI units)."""

from __future__ import annotations

import argparse
import json
import math

from scara_traj.cell import Workcell, cell_to_robot, location_table
from scara_traj.cli.common import add_setup_args, load_work, write_output
from scara_traj.config import JOINT_NAMES


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("info", help="print the robot, the cell and every location")
    add_setup_args(p)
    p.add_argument(
        "--json",
        default=None,
        metavar="FILE",
        help="write the robot, the cell and every location as JSON (- for stdout) instead of "
        "the table",
    )
    p.set_defaults(run=run)


def _floats(values) -> list[float]:
    return [float(v) for v in values]


def info_document(work: Workcell) -> dict:
    """What ``info`` prints, as a JSON document: SI units ([m], [rad], J3 in [m]), the joint
    limits per joint, every location with its cell-frame and robot-frame xy, its joint values
    at pick and clearance heights and its smallest margin to the joint ranges."""
    r, c = work.robot, work.cell
    g, lim = r.geometry, r.limits
    joints = [
        {
            "name": name,
            "unit": "m" if j == 2 else "rad",
            "position_min": float(lim.position_min[j]),
            "position_max": float(lim.position_max[j]),
            "velocity": float(lim.velocity[j]),
            "acceleration": float(lim.acceleration[j]),
            "jerk": float(lim.jerk[j]),
            "effort": float(lim.effort[j]),
        }
        for j, name in enumerate(JOINT_NAMES)
    ]
    locations = []
    for row in location_table(work):
        xr, yr = cell_to_robot(c, row.x_m, row.y_m)
        locations.append(
            {
                "name": row.name,
                "cell_xy_m": [row.x_m, row.y_m],
                "robot_xy_m": [float(xr), float(yr)],
                "radius_m": row.radius_m,
                "q_pick": _floats(row.q_pick),
                "q_clear": _floats(work.q_clear[row.name]),
                "margin": _floats(row.margin),
            }
        )
    return {
        "robot": {
            "name": r.name,
            "description": r.description,
            "l1_m": g.l1_m,
            "l2_m": g.l2_m,
            "h2_m": g.h2_m,
            "payload_rated_kg": r.payload_rated_kg,
            "payload_max_kg": r.payload_max_kg,
            "joints": joints,
        },
        "cell": {
            "name": c.name,
            "grid_size": c.grid_size,
            "slots_per_player": c.slots_per_player,
            "arm": c.arm,
            "base_xy_m": [c.base_x_m, c.base_y_m],
            "base_yaw_rad": c.base_yaw_rad,
            "start": c.start,
            "pick_z_m": c.pick_z_m,
            "clear_z_m": c.clear_z_m,
            "dwell_s": c.dwell_s,
            "retention_accel_m_s2": c.retention_accel_m_s2,
        },
        "locations": locations,
    }


def _fmt_joint(j: int, value: float) -> str:
    return f"{value:8.4f} m " if j == 2 else f"{math.degrees(value):7.2f} deg"


def run(args: argparse.Namespace) -> int:
    work = load_work(args)
    if args.json is not None:
        doc = info_document(work)
        path = write_output(args.json, lambda f: f.write(json.dumps(doc, indent=1) + "\n"))
        print(f"wrote {path}: {len(doc['locations'])} locations of {work.cell.name}")
        return 0
    r, c = work.robot, work.cell
    g, lim = r.geometry, r.limits
    print(f"robot  {r.name}: {r.description}")
    print(
        f"       l1 = {g.l1_m:.4f} m, l2 = {g.l2_m:.4f} m, h2 = {g.h2_m:.4f} m; "
        f"payload rated {r.payload_rated_kg:g} kg, max {r.payload_max_kg:g} kg"
    )
    print(
        f"       {'joint':5} {'range':>25} {'velocity':>11} {'accel':>10} {'jerk':>10} "
        f"{'effort':>9}"
    )
    for j, name in enumerate(JOINT_NAMES):
        unit = ("m", "m/s", "N") if j == 2 else ("deg", "rad/s", "N*m")
        lo, hi = lim.position_min[j], lim.position_max[j]
        if j != 2:
            lo, hi = math.degrees(lo), math.degrees(hi)
        print(
            f"       {name:5} {lo:10.3f} .. {hi:8.3f} {unit[0]:3} {lim.velocity[j]:7.3f} "
            f"{unit[1]:5}{lim.acceleration[j]:8.1f} {lim.jerk[j]:10.1f} {lim.effort[j]:7.2f} "
            f"{unit[2]}"
        )
    print(
        f"cell   {c.name}: {c.grid_size}x{c.grid_size} grid, {c.slots_per_player} slots per "
        f"player, arm {c.arm}, base at ({c.base_x_m:.4f}, {c.base_y_m:.4f}) m, yaw "
        f"{math.degrees(c.base_yaw_rad):.2f} deg, start above {c.start}"
    )
    print(
        f"       pick height {c.pick_z_m:.3f} m, clearance height {c.clear_z_m:.3f} m, "
        f"dwell {c.dwell_s:g} s, retention {c.retention_accel_m_s2:g} m/s^2"
    )
    print()
    head = "  ".join(f"{n:>11}" for n in JOINT_NAMES)
    marg = "  ".join(f"{'m' + n[1:]:>10}" for n in JOINT_NAMES)
    print(f"{'loc':5} {'x [m]':>7} {'y [m]':>7} {'r [m]':>6}  {head}   margin to range: {marg}")
    for row in location_table(work):
        qs = "  ".join(_fmt_joint(j, v) for j, v in enumerate(row.q_pick))
        ms = "  ".join(_fmt_joint(j, v) for j, v in enumerate(row.margin))
        print(f"{row.name:5} {row.x_m:7.4f} {row.y_m:7.4f} {row.radius_m:6.3f}  {qs}   {ms}")
    print("every location reachable at pick and clearance heights")
    return 0
