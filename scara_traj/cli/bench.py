"""``scara-traj bench``: cycle times of a reference game and its sort, per strategy.

Strategies: ``seed`` (trapezoids, the report's slot order and sort order), ``seed-scurve``
(the same with S-curves), ``toppra`` and ``ruckig`` (both with the optimal pawn choice and the
optimal sort). ``--all-games`` adds the distribution over every possible game.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from scara_traj.cli.common import add_motion_args, add_setup_args, load_work, write_atomic
from scara_traj.config import CONFIG_DIR
from scara_traj.cycle import time_cycle
from scara_traj.game import parse_transcript
from scara_traj.timing import LegCache
from scara_traj.validate import limit_set, validate

REFERENCE_GAME = CONFIG_DIR / "reference_game.txt"
STRATEGIES: dict[str, tuple[str, str]] = {
    # name: (slot policy, sort order); the timing method is the name.
    "seed": ("seed", "seed"),
    "seed-scurve": ("seed", "seed"),
    "toppra": ("optimal", "optimal"),
    "ruckig": ("optimal", "optimal"),
}


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="cycle-time benchmark of a reference game and its sort")
    p.add_argument(
        "--moves", default=None, help=f"transcript (default: {REFERENCE_GAME.name}, a full draw)"
    )
    p.add_argument(
        "--all-games", action="store_true", help="add the distribution over all 255,168 games"
    )
    p.add_argument("--json", default=None, metavar="FILE", help="write the results as JSON")
    add_setup_args(p)
    add_motion_args(p)
    p.set_defaults(run=run)


def _all_games(work, limits, caches) -> dict:
    from scara_traj.bench_games import game_distribution, optimal_slot_distribution

    seed = game_distribution(work, limits, caches, progress=sys.stderr)
    return {
        name: {"seed_slots": seed[name], "optimal_slots": optimal_slot_distribution(work, cache)}
        for name, cache in caches.items()
    }


def run(args: argparse.Namespace) -> int:
    work = load_work(args)
    limits = limit_set(work, args.speed, args.payload)
    text = args.moves if args.moves is not None else Path(REFERENCE_GAME).read_text()
    moves = parse_transcript(text, work.cell.grid_size)
    rows: dict[str, dict] = {}
    caches: dict[str, LegCache] = {}
    for name, (policy, order) in STRATEGIES.items():
        t0 = time.perf_counter()
        cache = LegCache(work, name, limits)
        caches[name] = cache
        timed = time_cycle(work, moves, name, limits, policy, order, cache)
        active = validate(timed.part("both"), work, limits).active() if timed.sort else ()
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
    base = rows["seed"]["total_s"]
    print(
        f"scara-traj bench: robot {work.robot.name}, cell {work.cell.name}, speed "
        f"{limits.speed:g}, payload {limits.payload_kg:g} kg"
    )
    print(f"game {' '.join(map(str, moves))}; every trajectory densely validated")
    print(
        f"{'strategy':12} {'slots/order':17} {'game [s]':>9} {'sort [s]':>9} {'total [s]':>10} "
        f"{'/seed':>6}  active limits"
    )
    for name, r in rows.items():
        r["ratio_to_seed"] = r["total_s"] / base
        print(
            f"{name:12} {r['policy'] + '/' + r['order']:17} {r['game_s']:9.3f} "
            f"{r['sort_s']:9.3f} {r['total_s']:10.3f} {r['ratio_to_seed']:6.3f}  "
            f"{', '.join(r['active_limits']) or '-'}"
        )
    ratio = rows["ruckig"]["total_s"] / rows["seed-scurve"]["total_s"]
    print(f"ruckig / seed-scurve: {ratio:.3f}")
    doc = {
        "strategies": rows,
        "robot": work.robot.name,
        "cell": work.cell.name,
        "speed": limits.speed,
        "payload_kg": limits.payload_kg,
        "moves": list(moves),
        "ruckig_to_seed_scurve": ratio,
    }
    if args.all_games:
        doc["all_games"] = _all_games(work, limits, caches)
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
        write_atomic(args.json, lambda f: json.dump(doc, f, indent=1))
        print(f"wrote {args.json}")
    return 0
