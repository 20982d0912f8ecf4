"""Every benchmark of scara-traj in one run, written to ``docs/benchmarks.md`` (issue 7).

Sections of the report:

(a) per move, each timing method's move time divided by the minimum-time bound
    (:mod:`scara_traj.bound`: acceleration-limited for ``seed`` and ``toppra``, jerk-limited
    for ``seed-scurve`` and ``ruckig``), over all 90 (slot, circle) jobs and a seeded sample
    of random workspace moves;
(b) the reference game (``configs/reference_game.txt``) and its sort per strategy (the
    ``scara-traj bench`` strategies), with a sweep over speed factors;
(c) the distribution over all 255,168 games, and the sort of all 958 terminal boards
    (report's order against the MILP's, per timing method);
(d) compute times: per move and method, a whole game plus sort planned from scratch, the
    MILP per board;
(e) growth: the sort MILP and the exact DP on random 4×4 and 5×5 boards
    (``configs/grid4x4.yaml``, ``configs/grid5x5.yaml``) with more and more pawns.

The long sweeps run in worker processes (:func:`scara_traj.parallel.parallel_map`); results
are identical to a serial run (``--workers 1``) except for the measured compute times.

    python benchmarks/run_all.py [--quick | --smoke] [--workers N] [--out docs/benchmarks.md]
                                 [--json FILE]

``--quick`` takes about two minutes on two cores; ``--smoke`` (for the tests) well under one.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402

from scara_traj.bound import minimum_time_bound  # noqa: E402
from scara_traj.cell import Workcell, slot_name  # noqa: E402
from scara_traj.config import CONFIG_DIR, load_cell, load_robot  # noqa: E402
from scara_traj.errors import InfeasibleError, ScaraTrajError, UnreachableError  # noqa: E402
from scara_traj.game import Board, parse_transcript, terminal_boards  # noqa: E402
from scara_traj.parallel import default_workers, parallel_map  # noqa: E402
from scara_traj.planner import Dwell, Place, free_place, make_leg, place_of  # noqa: E402
from scara_traj.sequencing import (  # noqa: E402
    MoveTimes,
    dp_sort,
    move_times,
    optimise_sort,
    seed_sort_time,
    sort_times,
)
from scara_traj.timing import JERK_LIMITED, METHODS, LegCache, time_leg  # noqa: E402
from scara_traj.validate import limit_set, validate  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
S350 = str(CONFIG_DIR / "cobra_s350.yaml")
TICTACTOE = str(CONFIG_DIR / "tictactoe.yaml")
GRIDS = {4: str(CONFIG_DIR / "grid4x4.yaml"), 5: str(CONFIG_DIR / "grid5x5.yaml")}
REFERENCE_GAME = CONFIG_DIR / "reference_game.txt"
RANDOM_SEED = 20_240_707
GROWTH_SEED = 7
GROWTH_METHOD = "seed"
"""Timing method of the growth boards' move-time matrices (the solve time does not depend
on it; the seed's trapezoids are the cheapest to time)."""
AGREE_S = 1e-6
DP_MAX_STATES = 2_000_000
"""The DP memoises every state (some hundred bytes each): above this many, it is skipped."""
BOUND_OF = {m: "jerk" if JERK_LIMITED[m] else "acc" for m in METHODS}
"""Which bound each method is compared with."""


@dataclass(frozen=True)
class Mode:
    """How much of every benchmark a run does."""

    name: str
    jobs: int | None  # (slot, circle) jobs, None = all 90
    random_moves: int
    bound_nodes: int
    speeds: tuple[float, ...]
    cycle_bound: bool  # the bound of the reference cycle (every leg)
    game_methods: tuple[str, ...]  # all-games distribution and board sweep
    boards: int | None  # terminal boards, None = all 958
    growth: dict[int, tuple[int, ...]]  # grid size → pawn counts of the random boards
    growth_boards: int  # random boards per (size, pawns)
    dp_cap_s: float  # the DP is skipped where its predicted time exceeds this


MODES = {
    "full": Mode(
        name="full",
        jobs=None,
        random_moves=200,
        bound_nodes=60,
        speeds=(0.25, 0.5, 0.75, 1.0),
        cycle_bound=True,
        game_methods=METHODS,
        boards=None,
        growth={4: tuple(range(2, 15)), 5: (*range(2, 15), 16, 18, 20)},
        growth_boards=3,
        dp_cap_s=40.0,
    ),
    "quick": Mode(
        name="quick",
        jobs=None,
        random_moves=20,
        bound_nodes=60,
        speeds=(0.5, 1.0),
        cycle_bound=False,
        game_methods=METHODS,
        boards=50,
        growth={4: (2, 4, 6, 8, 10), 5: (2, 4, 6, 8, 10, 12)},
        growth_boards=1,
        dp_cap_s=5.0,
    ),
    "smoke": Mode(
        name="smoke",
        jobs=3,
        random_moves=2,
        bound_nodes=24,
        speeds=(1.0,),
        cycle_bound=False,
        game_methods=("seed",),
        boards=6,
        growth={4: (2, 4)},
        growth_boards=1,
        dp_cap_s=2.0,
    ),
}


# --------------------------------------------------------------------------------------------
# Per-process state (each worker builds its own; nothing unpicklable crosses a process)


@cache
def _work(robot: str, cell: str) -> Workcell:
    return Workcell.build(load_robot(robot), load_cell(cell))


@cache
def _limits(robot: str, cell: str, speed: float):
    return limit_set(_work(robot, cell), speed)


@cache
def _cache(robot: str, cell: str, method: str, speed: float) -> LegCache:
    return LegCache(_work(robot, cell), method, _limits(robot, cell, speed))


def warm_up() -> None:
    """Import the solvers once per worker, so that no first task pays for it."""
    import casadi  # noqa: F401
    import ruckig  # noqa: F401

    import scara_traj.timing.ruckig_  # noqa: F401
    import scara_traj.timing.toppra_  # noqa: F401


def _pmap(fn, items, workers: int, chunksize: int | None = None) -> list:
    return parallel_map(fn, items, workers=workers, chunksize=chunksize, initializer=warm_up)


def _place(work: Workcell, spec) -> Place:
    """A cell location by name, or a free point (name, x, y) in the robot frame [m]."""
    if isinstance(spec, str):
        return place_of(work, spec)
    name, x, y = spec
    return free_place(work, x, y, name)


def _plain(times: MoveTimes) -> dict:
    """A move-time matrix as plain dicts (picklable)."""
    return {
        "start": times.start,
        "start_to_circle": dict(times.start_to_circle),
        "slot_to_circle": {s: dict(r) for s, r in times.slot_to_circle.items()},
        "circle_to_slot": {c: dict(r) for c, r in times.circle_to_slot.items()},
        "depart": dict(times.depart),
        "dwell_s": times.dwell_s,
        "method": times.method,
    }


def _times(plain: dict) -> MoveTimes:
    return MoveTimes(**plain)


# --------------------------------------------------------------------------------------------
# Worker tasks (module-level, plain arguments and results)


def _bound_row(leg, work, limits, jerk: bool, n: int, initial) -> dict:
    t0 = time.perf_counter()
    try:
        b = minimum_time_bound(leg, work, limits, jerk=jerk, n=n, initial=initial)
    except InfeasibleError as err:
        return {"error": str(err), "total_s": time.perf_counter() - t0}
    return {
        "raw_s": b.duration_s,
        "valid_s": b.duration_valid_s,
        "valid": b.valid,
        "raw_valid": b.raw_valid,
        "worst_ratio": b.worst_ratio,
        "solve_s": b.solve_s,
        "total_s": time.perf_counter() - t0,
        "iterations": b.iterations,
        "status": b.status,
    }


def move_task(item: tuple) -> dict:
    """One move: every method's carrying leg, then both bounds (started from ruckig's)."""
    robot, cell, n, group, name, pick, place = item
    work, limits = _work(robot, cell), _limits(robot, cell, 1.0)
    leg = make_leg(
        _place(work, pick), _place(work, place), src_down=True, dst_down=True, carrying=True
    )
    out: dict = {"group": group, "name": name, "methods": {}, "bounds": {}}
    guess = None
    for method in METHODS:
        t0 = time.perf_counter()
        try:
            traj = time_leg(leg, work, method, limits)
        except InfeasibleError as err:
            out["methods"][method] = {"error": str(err)}
            continue
        out["methods"][method] = {"leg_s": traj.duration_s, "compute_s": time.perf_counter() - t0}
        if method == "ruckig":
            guess = traj
    for kind in ("acc", "jerk"):
        out["bounds"][kind] = _bound_row(leg, work, limits, kind == "jerk", n, guess)
    return out


def cycle_task(item: tuple) -> dict:
    """The reference game and its sort by one strategy at one speed, from a fresh LegCache."""
    from scara_traj.cli.bench import STRATEGIES
    from scara_traj.cycle import time_cycle

    robot, cell, strategy, speed, moves = item
    work, limits = _work(robot, cell), _limits(robot, cell, speed)
    policy, order = STRATEGIES[strategy]
    t0 = time.perf_counter()
    legs = LegCache(work, strategy, limits)
    timed = time_cycle(work, moves, strategy, limits, policy, order, legs)
    compute = time.perf_counter() - t0
    active = validate(timed.part("both"), work, limits).active() if timed.sort else ()
    plans = [p for p in (timed.plan.game, timed.plan.sort) if p is not None]
    return {
        "strategy": strategy,
        "speed": speed,
        "policy": policy,
        "order": order,
        "game_s": timed.game_s,
        "sort_s": timed.sort_s,
        "total_s": timed.game_s + timed.sort_s,
        "active": list(active),
        "sort_order": [j.pick for j in timed.plan.sort_jobs],
        "compute_s": compute,
        "legs": [
            (leg.src.name, leg.dst.name, leg.src_down, leg.dst_down, leg.carrying)
            for p in plans
            for leg in p.legs
        ],
        "dwell_s": sum(s.duration_s for p in plans for s in p.steps if isinstance(s, Dwell)),
    }


def leg_bound_task(item: tuple) -> dict:
    """The bound of one leg given by (src, dst, src_down, dst_down, carrying)."""
    robot, cell, speed, spec, jerk, n = item
    work, limits = _work(robot, cell), _limits(robot, cell, speed)
    src, dst, src_down, dst_down, carrying = spec
    leg = make_leg(
        place_of(work, src),
        place_of(work, dst),
        src_down=src_down,
        dst_down=dst_down,
        carrying=carrying,
    )
    return _bound_row(leg, work, limits, jerk, n, None)


def games_task(item: tuple) -> dict:
    """All-games distribution of one method, and its full sort move-time matrix."""
    from scara_traj.bench_games import game_distribution

    robot, cell, method = item
    work, limits = _work(robot, cell), _limits(robot, cell, 1.0)
    legs = _cache(robot, cell, method, 1.0)
    t0 = time.perf_counter()
    dist = game_distribution(work, limits, {method: legs})[method]
    t1 = time.perf_counter()
    slots = [slot_name(p, k) for p in (1, 2) for k in range(1, work.cell.slots_per_player + 1)]
    times = move_times(legs, work.cell.start, [c.index for c in work.circles()], slots)
    return {
        "method": method,
        "distribution": dist,
        "games_s": t1 - t0,
        "matrix_s": time.perf_counter() - t1,
        "matrix": _plain(times),
    }


def boards_task(item: tuple) -> list[dict]:
    """Report's order, MILP and DP for a chunk of boards, from one move-time matrix."""
    robot, cell, method, plain, boards = item
    work = _work(robot, cell)
    times = _times(plain)
    legs = _cache(robot, cell, method, 1.0)
    rows = []
    for text in boards:
        board = Board.parse(text)
        milp = optimise_sort(work, board, legs, times=times)
        dp = dp_sort(board, times)
        seed = seed_sort_time(board, times)
        rows.append(
            {
                "method": method,
                "board": text,
                "pawns": sum(1 for v in board.cells if v),
                "seed_s": seed,
                "optimal_s": milp.cycle_s,
                "milp_solve_s": milp.solve_s,
                "status": milp.status,
                "dp_cycle_s": dp.cycle_s,
                "dp_solve_s": dp.solve_s,
                "agree": abs(milp.cycle_s - dp.cycle_s) <= AGREE_S,
            }
        )
    return rows


def growth_task(item: tuple) -> dict:
    """One random board of a larger grid: its move-time matrix and the MILP's solve."""
    robot, cell, size, pawns, text = item
    work = _work(robot, cell)
    legs = _cache(robot, cell, GROWTH_METHOD, 1.0)
    board = Board.parse(text, size)
    t0 = time.perf_counter()
    times = sort_times(work, board, legs)
    matrix_s = time.perf_counter() - t0
    milp = optimise_sort(work, board, legs, times=times)
    return {
        "size": size,
        "pawns": pawns,
        "board": text,
        "matrix_s": matrix_s,
        "milp_solve_s": milp.solve_s,
        "milp_cycle_s": milp.cycle_s,
        "status": milp.status,
        "matrix": _plain(times),
    }


# --------------------------------------------------------------------------------------------
# The sweeps


def _progress(msg: str) -> None:
    sys.stderr.write(f"[run_all {time.strftime('%H:%M:%S')}] {msg}\n")
    sys.stderr.flush()


def _random_places(work: Workcell, n: int, rng: np.random.Generator) -> list[tuple]:
    """n (pick, place) pairs of reachable random points, uniform in radius and J1 angle."""
    geo, lim = work.robot.geometry, work.robot.limits
    r_lo, r_hi = abs(geo.l1_m - geo.l2_m) + 0.05, geo.l1_m + geo.l2_m - 0.01

    def draw(name: str) -> tuple:
        while True:
            r = rng.uniform(r_lo, r_hi)
            a = rng.uniform(lim.position_min[0], lim.position_max[0])
            x, y = float(r * np.cos(a)), float(r * np.sin(a))
            try:
                free_place(work, x, y, name)
            except UnreachableError:
                continue
            return (name, x, y)

    return [(draw(f"pick{i}"), draw(f"place{i}")) for i in range(n)]


def run_moves(mode: Mode, workers: int) -> list[dict]:
    work = _work(S350, TICTACTOE)
    jobs = [(s.name, c.name) for s in work.slots(1) + work.slots(2) for c in work.circles()]
    if mode.jobs is not None:
        jobs = jobs[:: max(1, len(jobs) // mode.jobs)][: mode.jobs]
    items = [(S350, TICTACTOE, mode.bound_nodes, "jobs", f"{s}→{c}", s, c) for s, c in jobs]
    rng = np.random.default_rng(RANDOM_SEED)
    for pick, place in _random_places(work, mode.random_moves, rng):
        items.append(
            (S350, TICTACTOE, mode.bound_nodes, "random", f"{pick[0]}→{place[0]}", pick, place)
        )
    _progress(f"(a) {len(items)} moves × (4 methods + 2 bounds) on {workers} worker(s)")
    return _pmap(move_task, items, workers, chunksize=1)


def run_cycles(mode: Mode, workers: int) -> dict:
    from scara_traj.cli.bench import STRATEGIES

    moves = tuple(parse_transcript(REFERENCE_GAME.read_text(), 3))
    items = [
        (S350, TICTACTOE, s, k, moves)
        for k in sorted(mode.speeds, reverse=True)
        for s in STRATEGIES
    ]
    _progress(f"(b) reference game per strategy at speeds {mode.speeds}")
    rows = _pmap(cycle_task, items, workers, chunksize=1)
    out: dict = {"moves": list(moves), "rows": rows, "bound": {}}
    if mode.cycle_bound:
        at1 = [r for r in rows if r["speed"] == 1.0]
        need = sorted({(tuple(leg), BOUND_OF[r["strategy"]]) for r in at1 for leg in r["legs"]})
        _progress(f"(b) cycle bound: {len(need)} distinct (leg, bound) pairs")
        items = [
            (S350, TICTACTOE, 1.0, leg, kind == "jerk", mode.bound_nodes) for leg, kind in need
        ]
        res = dict(zip(need, _pmap(leg_bound_task, items, workers), strict=True))
        for r in at1:
            kind = BOUND_OF[r["strategy"]]
            parts = [res[(tuple(leg), kind)] for leg in r["legs"]]
            failed = [p for p in parts if "error" in p]
            out["bound"][r["strategy"]] = {
                "kind": kind,
                "raw_s": math.nan if failed else r["dwell_s"] + sum(p["raw_s"] for p in parts),
                "valid_s": math.nan if failed else r["dwell_s"] + sum(p["valid_s"] for p in parts),
                "legs": len(parts),
                "failed": len(failed),
            }
    return out


def run_games(mode: Mode, workers: int) -> dict:
    _progress(f"(c) all-games distribution and sort matrices for {', '.join(mode.game_methods)}")
    per_method = _pmap(games_task, [(S350, TICTACTOE, m) for m in mode.game_methods], workers, 1)
    boards = [str(b) for b in terminal_boards()]
    if mode.boards is not None:
        boards = boards[: mode.boards]
    chunk = 25
    items = [
        (S350, TICTACTOE, g["method"], g["matrix"], boards[i : i + chunk])
        for g in per_method
        for i in range(0, len(boards), chunk)
    ]
    _progress(f"(c) {len(boards)} boards × {len(per_method)} methods: report's order, MILP, DP")
    rows = [r for part in _pmap(boards_task, items, workers) for r in part]
    for g in per_method:
        g.pop("matrix")
    return {"methods": per_method, "boards": rows, "n_boards": len(boards)}


def _random_board(size: int, pawns: int, rng: np.random.Generator) -> Board:
    """A board reached by ``pawns`` random legal moves that does not end the game earlier."""
    while True:
        board = Board.empty(size)
        for _ in range(pawns):
            if board.is_terminal:
                break
            board = board.play(int(rng.choice(board.free_circles())))
        else:
            return board


def _dp_states(board: Board) -> int:
    """Upper bound on the DP's states: Σ_k C(n1,k)² · Σ_k C(n2,k)² · n."""
    n1, n2 = board.count(1), board.count(2)
    s1 = sum(math.comb(n1, k) ** 2 for k in range(n1 + 1))
    s2 = sum(math.comb(n2, k) ** 2 for k in range(n2 + 1))
    return s1 * s2 * (n1 + n2)


def run_growth(mode: Mode, workers: int) -> list[dict]:
    rng = np.random.default_rng(GROWTH_SEED)
    items = []
    for size, counts in mode.growth.items():
        cell = GRIDS[size]
        for pawns in counts:
            for _ in range(mode.growth_boards):
                items.append((S350, cell, size, pawns, str(_random_board(size, pawns, rng))))
    _progress(f"(e) {len(items)} random boards: move-time matrices and MILPs")
    rows = _pmap(growth_task, items, workers, chunksize=1)
    # The exact DP, here and serially (so that its times are not shared with other work),
    # skipped where its predicted time — scaled from the last one by the state count and
    # the work per state — exceeds the cap.
    _progress(f"(e) DP on the first board of each size and pawn count (cap {mode.dp_cap_s:g} s)")
    last: dict[int, tuple[float, float]] = {}
    for r in rows:
        r["dp_solve_s"] = r["dp_predicted_s"] = r["dp_skipped"] = None
        board = Board.parse(r["board"], r["size"])
        r["dp_states"] = states = _dp_states(board)
        first = all(
            o is r or o["size"] != r["size"] or o["pawns"] != r["pawns"]
            for o in rows[: rows.index(r)]
        )
        if not first:
            continue
        work_per = states * r["pawns"] ** 2
        if states > DP_MAX_STATES:
            r["dp_skipped"] = f"skipped (> {DP_MAX_STATES:.0e} states: memory)"
            continue
        if r["size"] in last:
            t_prev, w_prev = last[r["size"]]
            r["dp_predicted_s"] = t_prev * work_per / w_prev
            if r["dp_predicted_s"] > mode.dp_cap_s:
                r["dp_skipped"] = f"skipped (≈{r['dp_predicted_s']:.3g} s predicted)"
                continue
        dp = dp_sort(board, _times(r["matrix"]))
        r["dp_solve_s"] = dp.solve_s
        r["dp_cycle_s"] = dp.cycle_s
        r["agree"] = abs(dp.cycle_s - r["milp_cycle_s"]) <= AGREE_S
        last[r["size"]] = (max(dp.solve_s, 1e-4), work_per)
    for r in rows:
        r.pop("matrix")
    return rows


# --------------------------------------------------------------------------------------------
# Report


def _machine() -> dict:
    model = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import casadi

    return {
        "platform": platform.platform(),
        "cpu": model or platform.machine(),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "casadi": casadi.__version__,
    }


def _table(headers: Sequence[str], rows: Sequence[Sequence]) -> str:
    def cell(v) -> str:
        if isinstance(v, float):
            return "—" if math.isnan(v) else f"{v:.3g}" if abs(v) < 1e-3 and v else f"{v:.4f}"
        if isinstance(v, bool):
            return "yes" if v else "no"
        return "—" if v is None else str(v)

    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return "\n".join(lines)


def _f(x: float, digits: int = 3) -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def _ratios(moves: list[dict], dwell2: float) -> dict:
    """Per (group, method): move and leg ratios to the matching bound."""
    out: dict = {}
    for group in ("jobs", "random", "all"):
        sel = [m for m in moves if group == "all" or m["group"] == group]
        for method in METHODS:
            kind = BOUND_OF[method]
            mv, lg, failed = [], [], 0
            for m in sel:
                t, b = m["methods"][method], m["bounds"][kind]
                if "error" in t or "error" in b:
                    failed += 1
                    continue
                mv.append((t["leg_s"] + dwell2) / (b["raw_s"] + dwell2))
                lg.append(t["leg_s"] / b["raw_s"])
            out[(group, method)] = {"move": mv, "leg": lg, "failed": failed, "kind": kind}
    return out


def _figure_ratios(ratios: dict, path: Path) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.subplots()
    data = [ratios[("all", m)]["leg"] for m in METHODS]
    lo = min((min(d) for d in data if d), default=1.0)
    hi = max((max(d) for d in data if d), default=2.0)
    bins = np.linspace(min(1.0, lo), hi, 40)
    for m, d in zip(METHODS, data, strict=True):
        ax.hist(d, bins=bins, histtype="step", linewidth=1.6, label=f"{m} / {BOUND_OF[m]} bound")
    ax.axvline(1.0, color="k", linewidth=0.8)
    ax.set_xlabel("carrying-leg time / minimum-time bound")
    ax.set_ylabel("moves")
    ax.set_title("How far each method is from the bound (jobs and random moves)")
    ax.legend()
    fig.savefig(path, dpi=110)


def _figure_growth(growth: list[dict], path: Path) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.subplots()
    for size in sorted({r["size"] for r in growth}):
        rows = [r for r in growth if r["size"] == size]
        ks = sorted({r["pawns"] for r in rows})
        med = [statistics.median(r["milp_solve_s"] for r in rows if r["pawns"] == k) for k in ks]
        ax.semilogy(ks, med, "o-", label=f"MILP, {size}×{size}")
        dp = [(r["pawns"], r["dp_solve_s"]) for r in rows if r["dp_solve_s"] is not None]
        if dp:
            ax.semilogy(*zip(*dp, strict=True), "s--", label=f"DP, {size}×{size}")
    ax.set_xlabel("pawns on the board")
    ax.set_ylabel("solve time [s]")
    ax.set_title("Sort optimisation: MILP vs exact DP")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.savefig(path, dpi=110)


def _figure_gains(boards: list[dict], path: Path) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.subplots()
    for method in METHODS:
        g = [
            100 * (r["seed_s"] - r["optimal_s"]) / r["seed_s"]
            for r in boards
            if r["method"] == method
        ]
        if g:
            ax.hist(g, bins=30, histtype="step", linewidth=1.6, label=method)
    ax.set_xlabel("sort cycle saved by the MILP's order against the report's [%]")
    ax.set_ylabel("boards")
    ax.set_title("All terminal boards: optimised vs report's sort order")
    ax.legend()
    fig.savefig(path, dpi=110)


def _section_a(moves: list[dict], dwell2: float, mode: Mode, fig: str) -> list[str]:
    ratios = _ratios(moves, dwell2)
    n_jobs = sum(1 for m in moves if m["group"] == "jobs")
    n_rand = len(moves) - n_jobs
    lines = [
        "## (a) Move times against the minimum-time bound",
        "",
        f"{n_jobs} (slot, circle) jobs and {n_rand} seeded random workspace moves "
        f"(seed {RANDOM_SEED}, uniform in radius and J1 angle, reachable, carrying). A move is "
        "dwell + carrying leg + dwell, as in `benchmarks/bench_moves.py`. The bound "
        f"(`scara_traj.bound.minimum_time_bound`, {mode.bound_nodes} collocation intervals) is "
        "the shortest time over all paths under the same limits and rules: acceleration-"
        "limited for `seed` and `toppra`, jerk-limited for `seed-scurve` and `ruckig`. "
        "Ratios use the bound's T_raw; ratio 1 = time-optimal. T_raw carries the collocation's "
        "discretisation error, about 0.1 % on a carrying leg (T_60 against T_120).",
        "",
    ]
    rows = []
    for group, label in (
        ("jobs", "90 jobs" if n_jobs == 90 else f"{n_jobs} jobs"),
        ("random", f"{n_rand} random"),
        ("all", "all"),
    ):
        for method in METHODS:
            r = ratios[(group, method)]
            mv, lg = r["move"], r["leg"]
            if not mv:
                rows.append(
                    [label, method, r["kind"], 0, None, None, None, None, None, r["failed"]]
                )
                continue
            rows.append(
                [
                    label,
                    method,
                    r["kind"],
                    len(mv),
                    statistics.fmean(mv),
                    max(mv),
                    statistics.fmean(lg),
                    max(lg),
                    min(lg),
                    r["failed"],
                ]
            )
    lines.append(
        _table(
            [
                "moves",
                "method",
                "bound",
                "n",
                "mean move ratio",
                "worst move ratio",
                "mean leg ratio",
                "worst leg ratio",
                "best leg ratio",
                "failed",
            ],
            rows,
        )
    )
    lines += ["", "The bound itself:", ""]
    brow = []
    for kind in ("acc", "jerk"):
        b = [m["bounds"][kind] for m in moves]
        ok = [x for x in b if "error" not in x]
        if not ok:
            brow.append([kind, len(b), 0, 0, None, None, None, None, None, len(b)])
            continue
        margin = [x["valid_s"] / x["raw_s"] - 1 for x in ok if x["valid"]]
        brow.append(
            [
                kind,
                len(b),
                sum(x["raw_valid"] for x in ok),
                sum(x["valid"] for x in ok),
                statistics.fmean(
                    m["bounds"][kind]["raw_s"] + dwell2
                    for m in moves
                    if "error" not in m["bounds"][kind]
                ),
                max(x["worst_ratio"] for x in ok),
                100 * max(margin, default=math.nan),
                statistics.median(x["solve_s"] for x in ok),
                round(statistics.median(x["iterations"] for x in ok)),
                len(b) - len(ok),
            ]
        )
    lines.append(
        _table(
            [
                "bound",
                "moves",
                "raw valid",
                "valid after margin",
                "mean move bound [s]",
                "worst ratio (raw)",
                "max margin [%]",
                "median solve [s]",
                "median ipopt iter",
                "failed",
            ],
            brow,
        )
    )
    lines += [
        "",
        "*raw valid*: the collocated motion passes dense validation as it is; otherwise torque "
        "or retention, enforced at the knots only, is exceeded slightly between them and the "
        "motion is slowed down uniformly until it validates (*margin* = T_valid / T_raw − 1). "
        "The bound uses the 0.5 mm drift circle below clearance height exactly as the rule "
        "allows (J1/J2 may start inside it), as the blended `toppra` and `ruckig` legs do.",
        "",
        f"![ratios]({fig})",
        "",
    ]
    return lines


def _section_b(cycles: dict) -> list[str]:
    rows = cycles["rows"]
    at1 = [r for r in rows if r["speed"] == 1.0]
    base = next(r for r in at1 if r["strategy"] == "seed")["total_s"]
    lines = [
        "## (b) Reference game and sort per strategy",
        "",
        f"Game `{' '.join(map(str, cycles['moves']))}` (`configs/reference_game.txt`) and the "
        "sort of its board, per strategy of `scara-traj bench` (`scara_traj.cycle.time_cycle`, "
        "every trajectory densely validated), speed 1.",
        "",
    ]
    table = []
    for r in at1:
        b = cycles["bound"].get(r["strategy"])
        table.append(
            [
                r["strategy"],
                f"{r['policy']}/{r['order']}",
                r["game_s"],
                r["sort_s"],
                r["total_s"],
                r["total_s"] / base,
                b["raw_s"] if b else None,
                r["total_s"] / b["raw_s"] if b else None,
                ", ".join(r["active"]) or "-",
            ]
        )
    lines.append(
        _table(
            [
                "strategy",
                "slots/order",
                "game [s]",
                "sort [s]",
                "total [s]",
                "/seed",
                "bound of its jobs [s]",
                "/bound",
                "active limits",
            ],
            table,
        )
    )
    if cycles["bound"]:
        lines += [
            "",
            "*bound of its jobs*: the same legs (same slots and sort order) each at its "
            "minimum-time bound (acceleration-limited for seed/toppra, jerk-limited for "
            "seed-scurve/ruckig), plus the dwells: what any timing of these jobs could reach.",
        ]
    speeds = sorted({r["speed"] for r in rows})
    if len(speeds) > 1:
        lines += ["", "Cycle (game + sort) against the speed factor k (V+ `SPEED k%`):", ""]
        strategies = list(dict.fromkeys(r["strategy"] for r in rows))
        sweep = []
        for k in speeds:
            sel = {r["strategy"]: r for r in rows if r["speed"] == k}
            sweep.append([k] + [sel[s]["total_s"] for s in strategies])
        lines.append(_table(["k"] + [f"{s} [s]" for s in strategies], sweep))
    return lines + [""]


def _section_c(games: dict, fig: str) -> list[str]:
    lines = [
        "## (c) Distributions: every game, every terminal board",
        "",
        "Game cycle over all 255,168 tic-tac-toe games (`scara_traj.bench_games`, seed slot "
        "policy; every distinct leg timed and validated once):",
        "",
    ]
    rows = [
        [
            g["method"],
            g["distribution"]["games"],
            g["distribution"]["mean_s"],
            g["distribution"]["min_s"],
            g["distribution"]["max_s"],
            _f(g["games_s"], 1),
        ]
        for g in games["methods"]
    ]
    lines.append(_table(["method", "games", "mean [s]", "min [s]", "max [s]", "compute [s]"], rows))
    n = games["n_boards"]
    lines += [
        "",
        f"Sort cycle over {'all ' if n == 958 else 'the first '}{n} terminal boards "
        f"{'' if n == 958 else '(of 958) '}from above c5: the report's order (c1…c9, slots "
        "in order) against the MILP's (`scara_traj.sequencing.optimise_sort`), one move-time "
        "matrix per timing method; the exact DP checks the MILP.",
        "",
    ]
    rows = []
    for g in games["methods"]:
        sel = [r for r in games["boards"] if r["method"] == g["method"]]
        gain = [100 * (r["seed_s"] - r["optimal_s"]) / r["seed_s"] for r in sel]
        rows.append(
            [
                g["method"],
                len(sel),
                statistics.fmean(r["seed_s"] for r in sel),
                statistics.fmean(r["optimal_s"] for r in sel),
                statistics.fmean(gain),
                max(gain),
                all(r["optimal_s"] <= r["seed_s"] + 1e-9 for r in sel),
                f"{sum(r['agree'] for r in sel)}/{len(sel)}",
            ]
        )
    lines.append(
        _table(
            [
                "method",
                "boards",
                "report's order mean [s]",
                "optimal mean [s]",
                "mean gain [%]",
                "max gain [%]",
                "never longer",
                "MILP = DP",
            ],
            rows,
        )
    )
    return lines + ["", f"![gains]({fig})", ""]


def _section_d(moves: list[dict], cycles: dict, games: dict) -> list[str]:
    lines = [
        "## (d) Compute times",
        "",
        "Wall times measured inside the worker processes, so with the other workers running "
        "(and on a shared machine): treat them as upper estimates.",
        "",
        "Per move (one carrying leg timed from scratch, dense validation included); the "
        "bounds start from the `ruckig` leg (its time is not included):",
        "",
    ]
    rows = []
    for method in METHODS:
        c = [m["methods"][method].get("compute_s") for m in moves]
        c = [x for x in c if x is not None]
        rows.append([method, len(c), _f(1e3 * statistics.median(c), 1), _f(1e3 * max(c), 1)])
    for kind in ("acc", "jerk"):
        ok = [m["bounds"][kind] for m in moves if "error" not in m["bounds"][kind]]
        if ok:
            rows.append(
                [
                    f"bound ({kind}), ipopt",
                    len(ok),
                    _f(1e3 * statistics.median(b["solve_s"] for b in ok), 1),
                    _f(1e3 * max(b["solve_s"] for b in ok), 1),
                ]
            )
            rows.append(
                [
                    f"bound ({kind}), build + solve + check",
                    len(ok),
                    _f(1e3 * statistics.median(b["total_s"] for b in ok), 1),
                    _f(1e3 * max(b["total_s"] for b in ok), 1),
                ]
            )
    lines.append(_table(["what", "moves", "median [ms]", "worst [ms]"], rows))
    lines += [
        "",
        "A whole game plus its sort planned and timed from scratch (fresh `LegCache`,"
        " `time_cycle`, speed 1):",
        "",
    ]
    rows = [
        [r["strategy"], f"{r['policy']}/{r['order']}", _f(r["compute_s"], 2)]
        for r in cycles["rows"]
        if r["speed"] == 1.0
    ]
    lines.append(_table(["strategy", "slots/order", "wall [s]"], rows))
    lines += ["", "The sort optimisation per 3×3 terminal board (move-time matrix given):", ""]
    rows = []
    for g in games["methods"]:
        sel = [r for r in games["boards"] if r["method"] == g["method"]]
        m = [r["milp_solve_s"] for r in sel]
        d = [r["dp_solve_s"] for r in sel]
        rows.append(
            [
                g["method"],
                len(sel),
                _f(1e3 * statistics.median(m), 1),
                _f(1e3 * max(m), 1),
                _f(1e3 * statistics.median(d), 2),
                _f(1e3 * max(d), 2),
                _f(g["matrix_s"], 2),
            ]
        )
    lines.append(
        _table(
            [
                "method",
                "boards",
                "MILP median [ms]",
                "MILP worst [ms]",
                "DP median [ms]",
                "DP worst [ms]",
                "matrix [s]",
            ],
            rows,
        )
    )
    return lines + [
        "",
        "*matrix*: time to fill the rest of the 3×3 move-time matrix once the all-games legs "
        "are cached.",
        "",
    ]


def _section_e(growth: list[dict], mode: Mode, fig: str) -> list[str]:
    lines = [
        "## (e) Growth: sort MILP and DP on larger boards",
        "",
        "Random boards reached by legal random play (seed "
        f"{GROWTH_SEED}) on `configs/grid4x4.yaml` (8 slots per player) and "
        "`configs/grid5x5.yaml` (13 slots per player), both reachable by the Cobra s350 "
        "(checked by `Workcell.build`; see the configs for the layouts). Move times from the "
        f"`{GROWTH_METHOD}` method; each player's first slots are the empty ones. MILP: "
        "`optimise_sort` (HiGHS); DP: `dp_sort`, run on the first board of each pawn count, "
        f"skipped where its predicted time exceeds {mode.dp_cap_s:g} s (predicted from the "
        f"previous run × states × pawns²) or it would memoise more than {DP_MAX_STATES:.0e} "
        "states (*DP states ≤*: Σ_k C(n1,k)² · Σ_k C(n2,k)² · n for n1 + n2 = n pawns).",
        "",
    ]
    rows = []
    for size in sorted({r["size"] for r in growth}):
        for k in sorted({r["pawns"] for r in growth if r["size"] == size}):
            sel = [r for r in growth if r["size"] == size and r["pawns"] == k]
            m = [r["milp_solve_s"] for r in sel]
            dp = next((r for r in sel if r["dp_solve_s"] is not None or r["dp_skipped"]), None)
            if dp is None:
                dp_text, agree = "—", "—"
            elif dp["dp_solve_s"] is None:
                dp_text, agree = dp["dp_skipped"], "—"
            else:
                dp_text, agree = _f(dp["dp_solve_s"], 4), "yes" if dp["agree"] else "NO"
            rows.append(
                [
                    f"{size}×{size}",
                    k,
                    len(sel),
                    _f(statistics.median(m), 4),
                    _f(max(m), 4),
                    f"{sel[0]['dp_states']:.3g}",
                    dp_text,
                    agree,
                ]
            )
    lines.append(
        _table(
            [
                "grid",
                "pawns",
                "boards",
                "MILP median [s]",
                "MILP worst [s]",
                "DP states ≤",
                "DP [s]",
                "MILP = DP",
            ],
            rows,
        )
    )
    return lines + ["", f"![growth]({fig})", ""]


def write_report(res: dict, out: Path) -> None:
    figdir = out.parent / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    stem = "" if res["mode"] == "full" else f"_{res['mode']}"
    figs = {k: figdir / f"{k}{stem}.png" for k in ("bound_ratios", "sort_gains", "sort_growth")}
    dwell2 = 2 * _work(S350, TICTACTOE).cell.dwell_s
    _figure_ratios(_ratios(res["moves"], dwell2), figs["bound_ratios"])
    _figure_gains(res["games"]["boards"], figs["sort_gains"])
    _figure_growth(res["growth"], figs["sort_growth"])
    rel = {k: os.path.relpath(p, out.parent) for k, p in figs.items()}
    m = res["machine"]
    mode = MODES[res["mode"]]
    lines = [
        "<!-- generated by benchmarks/run_all.py; do not edit by hand -->",
        "# Benchmarks",
        "",
        f"Machine: {m['platform']}, {m['cpu']}, {m['cpus']} CPUs; Python {m['python']}, "
        f"numpy {m['numpy']}, CasADi {m['casadi']}.  ",
        f"Run: `python benchmarks/run_all.py{'' if mode.name == 'full' else ' --' + mode.name}"
        f" --workers {res['workers']}` ({mode.name} mode), {res['date']}, "
        f"{res['wall_s']:.0f} s wall in all "
        f"({', '.join(f'{k} {v:.0f} s' for k, v in res['section_s'].items())}).  ",
        "Robot `configs/cobra_s350.yaml`, cell `configs/tictactoe.yaml` unless stated; speed 1, "
        "payload the pawn (0.02 kg). Every limit besides the joint ranges is an estimate "
        "(SPEC §1), so read the numbers as a comparison of methods, not of robots.",
        "",
    ]
    lines += _section_a(res["moves"], dwell2, mode, rel["bound_ratios"])
    lines += _section_b(res["cycles"])
    lines += _section_c(res["games"], rel["sort_gains"])
    lines += _section_d(res["moves"], res["cycles"], res["games"])
    lines += _section_e(res["growth"], mode, rel["sort_growth"])
    out.write_text("\n".join(lines), encoding="utf-8")


def run(mode: Mode, workers: int) -> dict:
    t_all = time.perf_counter()
    section: dict[str, float] = {}
    res: dict = {"mode": mode.name, "workers": workers, "machine": _machine()}
    res["date"] = datetime.datetime.now().strftime("%Y-%m-%d %H:%M")
    for key, fn in (
        ("moves", run_moves),
        ("cycles", run_cycles),
        ("games", run_games),
        ("growth", run_growth),
    ):
        t0 = time.perf_counter()
        res[key] = fn(mode, workers)
        section[key] = time.perf_counter() - t0
        _progress(f"{key} done in {section[key]:.1f} s")
    res["section_s"] = section
    res["wall_s"] = time.perf_counter() - t_all
    return res


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = p.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true", help="reduced run (about two minutes)")
    g.add_argument("--smoke", action="store_true", help="tiny run for the tests (< 1 minute)")
    p.add_argument(
        "--workers", type=int, default=default_workers(), help="worker processes (1: serial)"
    )
    p.add_argument("--out", default=str(ROOT / "docs" / "benchmarks.md"), help="report file")
    p.add_argument("--json", default=None, metavar="FILE", help="also write the raw results")
    args = p.parse_args(argv)
    if args.workers < 1:
        p.error("--workers must be >= 1")
    mode = MODES["smoke" if args.smoke else "quick" if args.quick else "full"]
    try:
        res = run(mode, args.workers)
    except ScaraTrajError as err:
        print(f"run_all: {err}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_report(res, out)
    print(f"wrote {out} ({res['wall_s']:.0f} s)")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1, default=str), encoding="utf-8")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
