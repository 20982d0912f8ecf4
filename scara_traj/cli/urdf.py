"""``scara-traj urdf -o FILE``: the robot's URDF, loadable by Pinocchio."""

from __future__ import annotations

import argparse

from scara_traj.cli.common import DEFAULT_ROBOT, config_file, write_atomic
from scara_traj.config import load_robot
from scara_traj.dynamics import model_from_urdf, to_urdf


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("urdf", help="write the robot's URDF")
    p.add_argument(
        "--robot",
        type=config_file,
        default=str(DEFAULT_ROBOT),
        help="robot config YAML, or a bundled one: cobra_s350 (default), cobra_s600",
    )
    p.add_argument(
        "--payload", type=float, default=0.0, metavar="KG", help="payload at the tool tip [kg]"
    )
    p.add_argument("-o", "--output", required=True, help="URDF file to write")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args.robot)
    text = to_urdf(robot, args.payload)
    model = model_from_urdf(text, robot.gravity_m_s2)  # prove it loads before writing
    write_atomic(args.output, lambda f: f.write(text))
    print(f"wrote {args.output}: {model.nq} joints ({', '.join(model.names[1:])})")
    return 0
