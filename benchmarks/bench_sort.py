"""Sort benchmark over every terminal 3×3 board (docs/sequencing.md): report's order vs the MILP's.

For each board: the cycle of the report's sort (c1 … c9, each storage row refilled in slot
order) and of the optimal one (order and slots by the CasADi MILP), both from one move-time
matrix of the chosen timing method; the MILP's solve time; the exact DP reference and whether
it agrees with the MILP (1e-6 s). Prints a table by pawn count and writes JSON.

    python benchmarks/bench_sort.py [--method toppra] [--quick] [--solver highs]
        [--formulation flow] [--speed 1.0] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

os.environ.setdefault("MPLBACKEND", "Agg")

from scara_traj.cell import Workcell  # noqa: E402
from scara_traj.config import CONFIG_DIR, load_cell, load_robot  # noqa: E402
from scara_traj.config.cell import slot_name  # noqa: E402
from scara_traj.game_search import terminal_boards  # noqa: E402
from scara_traj.progress import progress  # noqa: E402
from scara_traj.sequencing import (  # noqa: E402
    FORMULATIONS,
    SOLVERS,
    dp_sort,
    move_times,
    optimise_sort,
    seed_sort_time,
)
from scara_traj.timing import LegCache  # noqa: E402
from scara_traj.timing.registry import method_names  # noqa: E402
from scara_traj.validation import limit_set  # noqa: E402

AGREE_S = 1e-6


def run(method: str, quick: bool, solver: str, speed: float, formulation: str = "flow") -> dict:
    work = Workcell.build(
        load_robot(CONFIG_DIR / "cobra_s350.yaml"), load_cell(CONFIG_DIR / "tictactoe.yaml")
    )
    cache = LegCache(work, method, limit_set(work, speed))
    t0 = time.perf_counter()
    slots = [slot_name(p, k) for p in (1, 2) for k in range(1, work.cell.slots_per_player + 1)]
    circles = [c.index for c in work.circles()]
    times = move_times(cache, work.cell.start, circles, slots)
    matrix_s = time.perf_counter() - t0
    boards = terminal_boards()[:50] if quick else terminal_boards()
    rows = []
    for board in progress(boards, desc=f"bench_sort {method}"):
        milp = optimise_sort(
            work, board, cache, times=times, solver=solver, formulation=formulation
        )
        dp = dp_sort(board, times)
        seed = seed_sort_time(work, board, times)
        rows.append(
            {
                "board": str(board),
                "pawns": sum(1 for v in board.cells if v),
                "seed_s": seed,
                "optimal_s": milp.cycle_s,
                "gain_pct": 100.0 * (seed - milp.cycle_s) / seed,
                "order": list(milp.order),
                "slots": list(milp.slots),
                "status": milp.status,
                "solve_s": milp.solve_s,
                "dp_s": dp.solve_s,
                "dp_cycle_s": dp.cycle_s,
                "agree": abs(milp.cycle_s - dp.cycle_s) <= AGREE_S
                and abs(milp.objective - dp.cycle_s) <= AGREE_S,
            }
        )
    return {
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "method": method,
        "solver": solver,
        "formulation": formulation,
        "speed": speed,
        "start": work.cell.start,
        "matrix_legs": len(times.moves()),
        "matrix_s": matrix_s,
        "boards": rows,
        "summary": {str(k): _summary(g) for k, g in _groups(rows).items()},
    }


def _groups(rows: list[dict]) -> dict:
    groups: dict = {
        n: [r for r in rows if r["pawns"] == n] for n in sorted({r["pawns"] for r in rows})
    }
    groups["all"] = rows
    return groups


def _summary(rows: list[dict]) -> dict:
    def col(key):
        return [r[key] for r in rows]

    return {
        "boards": len(rows),
        "seed_mean_s": statistics.fmean(col("seed_s")),
        "seed_best_s": min(col("seed_s")),
        "seed_worst_s": max(col("seed_s")),
        "optimal_mean_s": statistics.fmean(col("optimal_s")),
        "optimal_best_s": min(col("optimal_s")),
        "optimal_worst_s": max(col("optimal_s")),
        "gain_mean_pct": statistics.fmean(col("gain_pct")),
        "gain_min_pct": min(col("gain_pct")),
        "gain_max_pct": max(col("gain_pct")),
        "solve_median_s": statistics.median(col("solve_s")),
        "solve_worst_s": max(col("solve_s")),
        "dp_mean_s": statistics.fmean(col("dp_s")),
        "dp_worst_s": max(col("dp_s")),
        "agree": sum(col("agree")),
        "never_longer": all(r["optimal_s"] <= r["seed_s"] + 1e-9 for r in rows),
    }


def print_table(out: dict) -> None:
    print(
        f"sort benchmark: {len(out['boards'])} terminal boards, method {out['method']}, "
        f"speed {out['speed']:g}, solver {out['solver']} ({out['formulation']} MILP), "
        f"start above {out['start']}; "
        f"matrix of {out['matrix_legs']} moves timed in {out['matrix_s']:.2f} s"
    )
    print(
        f"{'pawns':>5} {'boards':>6} | {'seed cycle [s]':^22} | {'optimal cycle [s]':^22} | "
        f"{'gain [%]':^20} | {'MILP solve [s]':^15} | {'DP [s]':^13} | agree"
    )
    print(
        f"{'':>5} {'':>6} | {'mean':>6} {'best':>7} {'worst':>7} | {'mean':>6} {'best':>7} "
        f"{'worst':>7} | {'mean':>6} {'min':>6} {'max':>6} | {'median':>7} {'worst':>7} | "
        f"{'mean':>6} {'worst':>6} |"
    )
    for key, s in out["summary"].items():
        print(
            f"{key:>5} {s['boards']:6d} | {s['seed_mean_s']:6.3f} {s['seed_best_s']:7.3f} "
            f"{s['seed_worst_s']:7.3f} | {s['optimal_mean_s']:6.3f} {s['optimal_best_s']:7.3f} "
            f"{s['optimal_worst_s']:7.3f} | {s['gain_mean_pct']:6.2f} {s['gain_min_pct']:6.2f} "
            f"{s['gain_max_pct']:6.2f} | {s['solve_median_s']:7.3f} {s['solve_worst_s']:7.3f} | "
            f"{s['dp_mean_s']:6.3f} {s['dp_worst_s']:6.3f} | {s['agree']}/{s['boards']}"
        )
    s = out["summary"]["all"]
    print(
        f"optimal never longer than the report's order: {s['never_longer']}; "
        f"MILP = DP on {s['agree']} of {s['boards']} boards"
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--method", choices=method_names(), default="toppra", help="timing method")
    p.add_argument("--quick", action="store_true", help="only the first 50 boards")
    p.add_argument("--solver", choices=SOLVERS, default="highs", help="MILP solver")
    p.add_argument("--formulation", choices=FORMULATIONS, default="flow", help="MILP formulation")
    p.add_argument("--speed", type=float, default=1.0, help="speed factor in [0.01, 1]")
    p.add_argument("--json", metavar="FILE", help="write every board's result as JSON")
    args = p.parse_args(argv)
    out = run(args.method, args.quick, args.solver, args.speed, args.formulation)
    print_table(out)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=2)
        print(f"wrote {args.json}")
    return 0 if out["summary"]["all"]["agree"] == len(out["boards"]) else 1


if __name__ == "__main__":
    raise SystemExit(main())
