"""``scara-traj layout``: the cell layout that minimises the all-games cycle (docs/layout.md).

Moves the board (position and yaw), the storage slots (``--storage rows|columns|arc|free``)
and optionally the robot base (``--move-base``) to minimise the mean (or worst) game + sort
cycle over all 255,168 games, or (``--objective latency``) the mean pre-positioned response
latency over them, with every location reachable with margin, pawns apart and
everything on the table. Prints the before/after table; ``-o`` writes the optimised cell
config (loadable by every command), ``--plot`` both layouts from above. Several ``--robot``
are optimised one after the other and printed side by side. ``--scheduler ADDRESS`` runs the
evaluations on a Dask cluster.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from scara_traj.cli.common import (
    DEFAULT_CELL,
    DEFAULT_ROBOT,
    add_method_arg,
    add_motion_args,
    config_file,
    refuse_stdout,
    write_atomic,
    write_output,
)
from scara_traj.config import load_cell, load_robot
from scara_traj.errors import LayoutError, UsageError
from scara_traj.layout.objective import OBJECTIVES
from scara_traj.layout.optimise import DEFAULT_EVALUATIONS
from scara_traj.layout.space import ARRANGEMENTS, DEFAULT_GAP_M, DEFAULT_JOINT_MARGIN_RAD, Table


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "layout",
        help="optimise the cell layout for the all-games cycle",
        description=__doc__.splitlines()[0],
    )
    p.add_argument(
        "--robot",
        type=config_file,
        action="append",
        default=None,
        help="robot config YAML or bundled name (repeat to compare robots; default cobra_s350)",
    )
    p.add_argument(
        "--cell",
        type=config_file,
        default=str(DEFAULT_CELL),
        help="cell to start from; its frame is the table frame (default tictactoe)",
    )
    add_method_arg(p, "toppra", "timing method of every leg")
    add_motion_args(p)
    p.add_argument("--storage", choices=ARRANGEMENTS, default="rows", help="slot arrangement")
    p.add_argument("--move-base", action="store_true", help="let the robot base's x, y move")
    p.add_argument(
        "--table",
        metavar="XMIN,YMIN,XMAX,YMAX",
        default=None,
        help="table rectangle in the cell frame [m] (default: the square around the reach)",
    )
    p.add_argument("--gap", type=float, default=DEFAULT_GAP_M, help="gap between pawn discs [m]")
    p.add_argument(
        "--joint-margin",
        type=float,
        default=DEFAULT_JOINT_MARGIN_RAD,
        help="margin of J1/J2 to their ranges and of J2 to 0 [rad]",
    )
    p.add_argument(
        "--objective",
        choices=OBJECTIVES,
        default="mean",
        help="what to minimise: mean or worst all-games cycle, or mean pre-positioned latency",
    )
    p.add_argument(
        "--evaluations",
        type=int,
        default=DEFAULT_EVALUATIONS,
        metavar="N",
        help=f"evaluation budget per robot: candidates evaluated, the input cell besides "
        f"(default {DEFAULT_EVALUATIONS})",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the search (default 0)")
    p.add_argument(
        "--scheduler", metavar="ADDRESS", default=None, help="Dask scheduler (tcp://host:8786)"
    )
    p.add_argument("--workers", type=int, default=None, metavar="N", help="local worker processes")
    p.add_argument("-o", "--output", default=None, metavar="FILE", help="optimised cell YAML")
    p.add_argument(
        "--plot", default=None, metavar="FILE", help="top view of both layouts (.png or .svg)"
    )
    p.add_argument("--json", default=None, metavar="FILE", help="results as JSON (- for stdout)")
    p.set_defaults(run=run)


def parse_table(text: str) -> Table:
    """``XMIN,YMIN,XMAX,YMAX`` in [m].

    Raises:
        LayoutError: for anything but four numbers, or an empty rectangle.
    """
    parts = text.split(",")
    try:
        vals = [float(v) for v in parts]
    except ValueError:
        vals = []
    if len(vals) != 4:
        raise LayoutError(f"--table must be XMIN,YMIN,XMAX,YMAX in metres (got {text!r})")
    return Table(*vals)


def _output_path(base: str, robot: str, many: bool) -> str:
    if not many:
        return base
    p = Path(base)
    return str(p.with_name(f"{p.stem}_{robot}{p.suffix or '.yaml'}"))


def run(args: argparse.Namespace) -> int:
    from scara_traj.cell import Workcell
    from scara_traj.executor import executor_from_args, executor_name
    from scara_traj.layout import LayoutSpec, cell_yaml, optimise_layout, require_objective
    from scara_traj.layout.space import reach_table

    refuse_stdout(args.output, "the cell YAML (it is loaded back to check it)")
    refuse_stdout(args.plot, "an image (.png, .svg)")
    if args.evaluations < 1:
        raise UsageError("layout: --evaluations must be >= 1")
    if args.workers is not None and args.workers < 1:
        raise UsageError("layout: --workers must be >= 1")
    require_objective(args.objective)
    robots = [load_robot(r) for r in (args.robot or [str(DEFAULT_ROBOT)])]
    cell = load_cell(args.cell)
    for robot in robots:
        Workcell.build(robot, cell)  # the starting cell must be valid for every robot
    table = parse_table(args.table) if args.table else None
    results = []
    with executor_from_args(args.scheduler, args.workers) as ex:
        where = executor_name(ex)
        for robot in robots:
            spec = LayoutSpec(
                args.storage,
                table or reach_table(robot, cell),
                args.move_base,
                args.gap,
                args.joint_margin,
            )
            t0 = time.perf_counter()

            def progress(done: int, budget: int, best: float, name=robot.name, t0=t0) -> None:
                if getattr(args, "quiet", False):
                    return
                end = "\r" if sys.stderr.isatty() else "\n"
                sys.stderr.write(
                    f"layout {name}: {done}/{budget} evaluations, best {best:.4f} s "
                    f"(estimate), {time.perf_counter() - t0:.0f} s{end}"
                )
                sys.stderr.flush()

            res = optimise_layout(
                robot,
                cell,
                spec,
                args.method,
                args.speed,
                args.payload,
                args.objective,
                args.evaluations,
                args.seed,
                ex,
                progress,
            )
            if sys.stderr.isatty():
                sys.stderr.write("\n")
            results.append((robot, spec, res))
    _print_table(cell.name, results, where)
    many = len(results) > 1
    if args.output:
        for robot, _, res in results:
            path = _output_path(args.output, robot.name, many)
            header = (
                f"Cell layout optimised by scara-traj layout for {robot.name}: {res.method} at "
                f"speed {res.speed:g}, storage {res.storage}, objective {res.objective}.\n"
                f"Mean all-games cycle {res.before.mean_s:.4f} s -> {res.after.mean_s:.4f} s"
                + _latency_note(res)
                + "; frame: origin at the board's centre, x along its rows."
            )
            text = cell_yaml(res.cell, header)
            write_atomic(path, lambda f, text=text: f.write(text))
            Workcell.build(robot, load_cell(path))  # what every command will load
    if args.plot:
        _plot(args.plot, cell, results)
    if args.json:
        doc = [_result_doc(res) for _, _, res in results]
        text = json.dumps(doc if many else doc[0], indent=2)
        write_output(args.json, lambda f: f.write(text + "\n"))
    return 0


def _latency_note(res) -> str:
    b, a = res.before, res.after
    if b.latency_mean_s is None or a.latency_mean_s is None:
        return ""
    return f", mean latency {b.latency_mean_s:.4f} s -> {a.latency_mean_s:.4f} s"


def _rows(res) -> list[tuple[str, float, float]]:
    b, a = res.before, res.after
    latency = []
    if b.latency_mean_s is not None and a.latency_mean_s is not None:
        latency = [
            ("mean latency [s]", b.latency_mean_s, a.latency_mean_s),
            ("worst latency [s]", b.latency_worst_s, a.latency_worst_s),
        ]
    return latency + [
        ("mean cycle [s]", b.mean_s, a.mean_s),
        ("worst cycle [s]", b.worst_s, a.worst_s),
        ("  game mean [s]", b.game_mean_s, a.game_mean_s),
        ("  sort mean [s]", b.sort_mean_s, a.sort_mean_s),
        ("per job [s]", b.per_job_s, a.per_job_s),
        ("  vertical [s]", b.vertical_s, a.vertical_s),
        ("  dwell [s]", b.dwell_s, a.dwell_s),
        ("  transit [s]", b.transit_s, a.transit_s),
    ]


def _print_table(cell_name: str, results, where: str) -> None:
    first = results[0][2]
    print(
        f"layout of {cell_name}: {first.method} at speed {first.speed:g}, storage "
        f"{first.storage}, objective {first.objective}, seed {first.seed}"
    )
    head = f"{'':18}" + "".join(
        f" {res.robot + ' before':>19} {'after':>8} {'change':>7}" for _, _, res in results
    )
    print(head)
    table = [_rows(res) for _, _, res in results]
    for i, (label, _, _) in enumerate(table[0]):
        line = f"{label:18}"
        for rows in table:
            _, b, a = rows[i]
            line += f" {b:19.4f} {a:8.4f} {100 * (a / b - 1):+6.1f}%"
        print(line)
    for _, _, res in results:
        print(
            f"{res.robot}: {res.evaluations} evaluations ({res.generations} generations) and "
            f"the input cell's, {res.wall_s:.0f} s on {where}; per-job vertical time estimated "
            "as 4 pure rises"
        )


def _plot(path: str, cell, results) -> None:
    from scara_traj.plotting.common import figure_bytes
    from scara_traj.plotting.layout import layout_figure

    panels = []
    for robot, spec, res in results:
        panels.append(
            (
                robot,
                cell,
                res.seed_layout,
                spec.table,
                f"{robot.name}: before, mean {res.before.mean_s:.3f} s",
            )
        )
        panels.append(
            (
                robot,
                cell,
                res.layout,
                spec.table,
                f"{robot.name}: after ({res.storage}), mean {res.after.mean_s:.3f} s",
            )
        )
    fmt = "svg" if path.lower().endswith(".svg") else "png"
    data = figure_bytes(layout_figure(panels), fmt, dpi=110)
    write_atomic(path, lambda f: f.write(data), binary=True)


def _result_doc(res) -> dict:
    from dataclasses import asdict

    return {
        "robot": res.robot,
        "method": res.method,
        "speed": res.speed,
        "payload_kg": res.payload_kg,
        "objective": res.objective,
        "storage": res.storage,
        "seed": res.seed,
        "evaluations": res.evaluations,
        "generations": res.generations,
        "wall_s": res.wall_s,
        "before": asdict(res.before),
        "after": asdict(res.after),
        "gain_pct": res.gain_pct,
        "parameters": dict(zip(res.names, res.vector, strict=True)),
        "cell": res.cell.to_dict(),
    }
