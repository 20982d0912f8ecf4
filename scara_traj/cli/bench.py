"""``scara-traj bench``: cycle times of a reference game and its sort, per strategy.

One strategy per timing method of the registry (:mod:`scara_traj.timing.registry`). A
family's baseline (``seed``: trapezoids, ``seed-scurve``: S-curves) keeps the report's slot
order and sort order; every other method gets the optimal pawn choice and the optimal sort,
and is compared with ``seed`` and with its family's baseline. ``--all-games`` adds the
distribution over every possible game; its minimum-time legs are timed in worker processes,
or on a Dask cluster with ``--scheduler ADDRESS`` (same numbers).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from scara_traj.cli.bench_standard import add_standard_args, refuse_variants
from scara_traj.cli.bench_standard import run as run_standard
from scara_traj.cli.common import (
    add_motion_args,
    add_moves_args,
    add_setup_args,
    leg_store,
    load_work,
    read_moves,
    write_output,
)
from scara_traj.cli.latency_bench import add_latency_args, method_list, run_latency
from scara_traj.cli.store_fill import StoreFill
from scara_traj.config import CONFIG_DIR
from scara_traj.config.cell import circle_name
from scara_traj.cycle import PLANS, own_plan, plan_choice, time_cycle
from scara_traj.cycle_legs import PROXY, cycle_legs
from scara_traj.game import parse_transcript
from scara_traj.progress import Progress
from scara_traj.timing import LegCache, fill_cache, fill_caches, methods
from scara_traj.validation import limit_set, require_valid

REFERENCE_GAME = CONFIG_DIR / "reference_game.txt"


def strategies() -> dict[str, tuple[str, str]]:
    """Every registered method's own (slot policy, sort order), in registry order."""
    return {m.name: own_plan(m.name) for m in methods()}


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="cycle-time benchmark of a reference game and its sort")
    add_moves_args(p, help=f"transcript (default: {REFERENCE_GAME.name}, a full draw)")
    p.add_argument(
        "--all-games", action="store_true", help="add the distribution over all 255,168 games"
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="time the --all-games legs on this Dask scheduler (tcp://host:8786)",
    )
    p.add_argument(
        "--plan",
        choices=PLANS,
        default=None,
        help="the slots and sort order of every row: seed (the report's) or optimal; default: "
        "each method's own (seed for the stop-and-go baselines, optimal for the others)",
    )
    p.add_argument(
        "--format",
        choices=TABLE_FORMATS,
        default="text",
        help="the table: aligned text, a Markdown table or CSV (to paste into a report)",
    )
    p.add_argument("--json", default=None, metavar="FILE", help="write the results as JSON")
    add_setup_args(p)
    add_motion_args(p)
    add_latency_args(p)
    add_standard_args(p)
    p.set_defaults(run=run)


def _all_games(work, limits, caches, quiet: bool = False, scheduler: str | None = None) -> dict:
    from scara_traj.bench_games import (
        GAMES,
        all_games_legs,
        game_distribution,
        optimal_slot_distribution,
    )
    from scara_traj.executor import executor_from_args

    slow = [cache for cache in caches.values() if cache.timing_method.prefilled]
    if slow:
        legs = all_games_legs(work)
        with Progress(0, "all-games legs", not quiet, sys.stderr) as bar:
            if scheduler is None:
                fill_caches([(cache, legs) for cache in slow], progress=bar)
            else:
                with executor_from_args(scheduler) as ex:
                    fill_caches([(cache, legs) for cache in slow], executor=ex, progress=bar)
    with Progress(GAMES * len(caches), "all games", not quiet, sys.stderr) as bar:
        seed = game_distribution(work, limits, caches, progress=bar.update)
    return {
        name: {"seed_slots": seed[name], "optimal_slots": optimal_slot_distribution(work, cache)}
        for name, cache in caches.items()
    }


TABLE_FORMATS = ("text", "md", "csv")
"""What ``--format`` takes: the aligned table, a Markdown table, or CSV, to paste in a report."""
COLUMNS = ("strategy", "slots/order", "game [s]", "sort [s]", "total [s]", "/seed", "active limits")


def _print_header(work, limits, moves, fmt: str = "text") -> None:
    setup = (
        f"robot {work.robot.name}, cell {work.cell.name}, speed {limits.speed:g}, payload "
        f"{limits.payload_kg:g} kg"
    )
    game = f"game {' '.join(map(str, moves))}; every trajectory densely validated"
    if fmt == "csv":
        print(",".join(COLUMNS), flush=True)
        return
    if fmt == "md":
        print(f"scara-traj bench: {setup}; {game}\n")
        print("| " + " | ".join(COLUMNS) + " |")
        print("|" + "|".join(["---"] + ["---"] + ["---:"] * 4 + ["---"]) + "|", flush=True)
        return
    print(f"scara-traj bench: {setup}")
    print(game)
    print(
        f"{'strategy':12} {'slots/order':17} {'game [s]':>9} {'sort [s]':>9} {'total [s]':>10} "
        f"{'/seed':>6}  active limits",
        flush=True,
    )


def _print_row(name: str, r: dict, rows: dict[str, dict], fmt: str = "text") -> None:
    """Print one row as soon as it is timed (the fast methods' rows come first), with its
    ``ratio_to_seed`` added when ``seed`` was benchmarked (it is first in registry order)."""
    ratio = "-"
    if "seed" in rows:
        r["ratio_to_seed"] = r["total_s"] / rows["seed"]["total_s"]
        ratio = f"{r['ratio_to_seed']:.3f}"
    plan = r["policy"] + "/" + r["order"]
    times = (f"{r['game_s']:.3f}", f"{r['sort_s']:.3f}", f"{r['total_s']:.3f}")
    active = ", ".join(r["active_limits"]) or "-"
    if fmt == "csv":
        print(",".join([name, plan, *times, ratio, f'"{active}"']), flush=True)
    elif fmt == "md":
        print("| " + " | ".join([name, plan, *times, ratio, active]) + " |", flush=True)
    else:
        print(
            f"{name:12} {plan:17} {times[0]:>9} {times[1]:>9} {times[2]:>10} {ratio:>6}  {active}",
            flush=True,
        )


def _family_ratios(
    rows: dict[str, dict], entries, fmt: str = "text"
) -> dict[str, tuple[str, float]]:
    """Each method's (family baseline, ratio to it) when the baseline is not ``seed`` and was
    benchmarked too, printed (after the table; not in CSV, which holds the table alone)."""
    family = {
        m.name: (m.baseline, rows[m.name]["total_s"] / rows[m.baseline]["total_s"])
        for m in entries
        if not m.is_baseline and m.baseline != "seed" and m.baseline in rows
    }
    if fmt == "md" and family:
        print()
    for name, (baseline, ratio) in family.items():
        if fmt != "csv":
            print(f"{name} / {baseline}: {ratio:.3f}")
    return family


def run(args: argparse.Namespace) -> int:
    args.moves = read_moves(args)
    if args.standard_cycle:
        return run_standard(args)
    refuse_variants(args)
    if args.scheduler is not None:
        from scara_traj.errors import UsageError
        from scara_traj.executor import executor_from_args

        if not args.all_games or args.latency:
            raise UsageError("bench: --scheduler is for the --all-games legs (without --latency)")
        with executor_from_args(args.scheduler):  # refuse a dead address before any timing
            pass
    if args.latency:
        return run_latency(args, Path(REFERENCE_GAME))
    work = load_work(args)
    limits = limit_set(work, args.speed, args.payload)
    text = args.moves if args.moves is not None else Path(REFERENCE_GAME).read_text()
    moves = parse_transcript(text, work.cell.grid_size)
    rows: dict[str, dict] = {}
    caches: dict[str, LegCache] = {}
    planned: dict[tuple[str, str], tuple] = {}
    chosen = method_list(args.methods)
    entries = [m for m in methods() if m.name in chosen]
    store = leg_store(args)
    _print_header(work, limits, moves, args.format)
    for entry in entries:
        name, (policy, order) = entry.name, plan_choice(entry.name, args.plan)
        t0 = time.perf_counter()
        cache = LegCache(work, name, limits, store=store)
        if entry.prefilled:
            # The legs this strategy's planning will ask for (the candidates of its optimal
            # choices) and those the other strategies asked for: timed at once in worker
            # processes rather than one by one as the planner asks.
            known = [leg for other in caches.values() for leg in other.legs()]
            if (policy, order) not in planned:  # with the stand-in's legs when it ran
                proxy = caches.get(PROXY)
                planned[policy, order] = cycle_legs(work, moves, limits, policy, order, cache=proxy)
            legs = [*planned[policy, order], *known]
            with StoreFill(args, store, f"{name} legs") as bar:
                fill_cache(cache, legs, progress=bar)
        caches[name] = cache
        # the game and the sort validated here, once each: their reports give the limits
        # active over both (the worst use of a bound over both is the worse of the two)
        timed = time_cycle(work, moves, name, limits, policy, order, cache, validate=False)
        report = require_valid(timed.game, work, limits)
        if timed.sort is not None:
            report = report.merged(require_valid(timed.sort, work, limits))
        active = report.active() if timed.sort else ()
        rows[name] = {
            "game_s": timed.game_s,
            "sort_s": timed.sort_s,
            "total_s": timed.game_s + timed.sort_s,
            "policy": policy,
            "order": order,
            "active_limits": list(active),
            "sort_order": [j.pick for j in timed.plan.sort_jobs],
            "sort_slots": [j.place for j in timed.plan.sort_jobs],
            "game_slots": [j.pick for j in timed.plan.game_jobs],
            "compute_s": time.perf_counter() - t0,
        }
        _print_row(name, rows[name], rows, args.format)
    family = _family_ratios(rows, entries, args.format)
    doc = {
        "strategies": rows,
        "robot": work.robot.name,
        "cell": work.cell.name,
        "speed": limits.speed,
        "payload_kg": limits.payload_kg,
        "moves": [circle_name(m) for m in moves],
        "plan": args.plan or "own",
    }
    for name, (baseline, ratio) in family.items():
        doc[f"{name}_to_{baseline}".replace("-", "_")] = ratio
    if args.all_games:
        doc["all_games"] = _all_games(
            work, limits, caches, getattr(args, "quiet", False), getattr(args, "scheduler", None)
        )
        print(
            f"all games, game cycle [s]  {'seed slots: mean   min    max':>31}  "
            f"{'optimal slots: mean   min    max':>33}"
        )
        for name, d in doc["all_games"].items():
            a, b = d["seed_slots"], d["optimal_slots"]
            print(
                f"{name:12} {a['games']:7d} games {a['mean_s']:12.3f} {a['min_s']:6.3f} "
                f"{a['max_s']:6.3f} {b['mean_s']:19.3f} {b['min_s']:6.3f} {b['max_s']:6.3f}"
            )
    if args.json:
        write_output(args.json, lambda f: json.dump(doc, f, indent=1))
        print(f"wrote {args.json}", file=sys.stderr if args.format == "csv" else sys.stdout)
    return 0
