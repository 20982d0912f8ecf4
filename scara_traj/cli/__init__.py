"""Command-line interface: ``scara-traj SUBCOMMAND ...`` (:mod:`scara_traj.cli.main`).

Every subcommand lives in its own module of this package with ``add_parser(subparsers)`` and
``run(args) -> int``; :mod:`~scara_traj.cli.args` is the parser, :mod:`~scara_traj.cli.common`
the arguments and output rules the subcommands share.
"""

from scara_traj.cli.args import HelpFormatter, given
from scara_traj.cli.main import SUBCOMMANDS, build_parser, main, preload, version
from scara_traj.errors import UsageError

__all__ = [
    "SUBCOMMANDS",
    "HelpFormatter",
    "UsageError",
    "build_parser",
    "given",
    "main",
    "preload",
    "version",
]
