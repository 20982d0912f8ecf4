"""``scara-traj config``: the bundled configs, to read or to copy and edit.

``config show NAME`` prints a bundled robot or cell config (``cobra_s350``, ``cobra_s600``,
``tictactoe``, ``grid4x4``, ``grid5x5``; ``.yaml`` optional) as it ships; ``config write NAME
-o FILE`` writes it to a file (atomically) to edit and pass back with ``--robot FILE`` or
``--cell FILE``; ``config list`` names them.
"""

from __future__ import annotations

import argparse
import sys

from scara_traj.cli.common import write_output
from scara_traj.data import BUNDLED, bundled_path
from scara_traj.errors import UsageError

CONFIGS: tuple[str, ...] = tuple(n.removesuffix(".yaml") for n in BUNDLED if n.endswith(".yaml"))
"""The bundled configs, by name (robots first)."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("config", help="list, show or write out a bundled robot or cell config")
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    actions.add_parser("list", help="name the bundled configs")
    show = actions.add_parser("show", help="print a bundled config")
    show.add_argument("name", metavar="NAME", help=f"one of {', '.join(CONFIGS)}")
    write = actions.add_parser("write", help="write a bundled config to a file, to edit")
    write.add_argument("name", metavar="NAME", help=f"one of {', '.join(CONFIGS)}")
    write.add_argument(
        "-o", "--output", required=True, metavar="FILE", help="the file to write (- for stdout)"
    )
    p.set_defaults(run=run)


def config_name(name: str) -> str:
    """The bundled config ``name`` names (``.yaml`` optional).

    Raises:
        UsageError: naming the bundled configs, for any other name.
    """
    stem = name.removesuffix(".yaml")
    if stem not in CONFIGS:
        raise UsageError(
            f"config: no bundled config {name!r} (bundled: {', '.join(CONFIGS)}; "
            "a config of your own is passed with --robot FILE or --cell FILE)"
        )
    return stem


def _top_keys(text: str) -> set[str]:
    """The top-level keys of a config's text (``geometry`` for a robot config)."""
    return {line.split(":", 1)[0] for line in text.splitlines() if line[:1].isalpha()}


def run(args: argparse.Namespace) -> int:
    if args.action == "list":
        for name in CONFIGS:
            print(name)
        return 0
    stem = config_name(args.name)
    text = bundled_path(f"{stem}.yaml").read_text(encoding="utf-8")
    if args.action == "show":
        sys.stdout.write(text)
        return 0
    write_output(args.output, lambda f: f.write(text))
    kind = "--robot" if "geometry" in _top_keys(text) else "--cell"
    print(f"wrote {args.output} ({stem}.yaml): edit it, then pass it with {kind} FILE")
    return 0


__all__ = ["CONFIGS", "add_parser", "config_name", "run"]
