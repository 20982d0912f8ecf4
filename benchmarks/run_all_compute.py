"""The computing half of ``benchmarks/run_all.py``: every benchmark, as plain data.

:func:`run` returns one dict of plain values (str, int, float, bool, lists, dicts; JSON as it
stands), which ``run_all_render.py`` turns into ``docs/benchmarks.md`` without computing
anything. Move-time matrices cross process boundaries as :meth:`MoveTimes.to_dict` and come
back with :meth:`MoveTimes.from_dict`.

The long sweeps run in worker processes, or on a Dask cluster (``--scheduler ADDRESS``),
through :func:`scara_traj.executor.map_ordered`; results are identical to a serial run
(``--workers 1``) except for the measured compute times. The
worker tasks are module-level functions of plain arguments, so that a worker process finds
them by importing this module.
"""

from __future__ import annotations

import dataclasses
import datetime
import math
import os
import platform
import sys
import time
from dataclasses import dataclass
from functools import cache
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402

from scara_traj.bound import minimum_time_bound  # noqa: E402
from scara_traj.cell import Workcell  # noqa: E402
from scara_traj.config import CONFIG_DIR, load_cell, load_robot  # noqa: E402
from scara_traj.config.cell import slot_name  # noqa: E402
from scara_traj.errors import InfeasibleError, UnreachableError  # noqa: E402
from scara_traj.executor import executor_from_args, map_ordered  # noqa: E402
from scara_traj.game import Board, parse_transcript  # noqa: E402
from scara_traj.game_search import terminal_boards  # noqa: E402
from scara_traj.planner import Dwell, Station, free_station, make_leg, station_of  # noqa: E402
from scara_traj.progress import Progress  # noqa: E402
from scara_traj.sequencing import (  # noqa: E402
    MoveTimes,
    dp_sort,
    move_times,
    optimise_sort,
    seed_sort_time,
    sort_times,
)
from scara_traj.timing import LegCache, time_leg  # noqa: E402
from scara_traj.timing.registry import get_method, method_names  # noqa: E402
from scara_traj.validation import limit_set, validate  # noqa: E402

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
BOUND_OF = {m: "jerk" if get_method(m).jerk_limited else "acc" for m in method_names()}
"""Which bound each method is compared with."""
FAST_METHODS = tuple(m for m in method_names() if not m.startswith("ocp"))
"""The methods without the minimum-time `ocp` ones (ipopt, about 0.2 s a leg), for the smoke
run."""


@dataclass(frozen=True)
class Mode:
    """How much of every benchmark a run does."""

    name: str
    methods: tuple[str, ...]  # timing methods of the moves and strategies of the cycles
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
        methods=method_names(),
        jobs=None,
        random_moves=200,
        bound_nodes=60,
        speeds=(0.25, 0.5, 0.75, 1.0),
        cycle_bound=True,
        game_methods=method_names(),
        boards=None,
        growth={4: tuple(range(2, 15)), 5: (*range(2, 15), 16, 18, 20)},
        growth_boards=3,
        dp_cap_s=40.0,
    ),
    "quick": Mode(
        name="quick",
        methods=method_names(),
        jobs=None,
        random_moves=20,
        bound_nodes=60,
        speeds=(0.5, 1.0),
        cycle_bound=False,
        game_methods=method_names(),
        boards=50,
        growth={4: (2, 4, 6, 8, 10), 5: (2, 4, 6, 8, 10, 12)},
        growth_boards=1,
        dp_cap_s=5.0,
    ),
    "smoke": Mode(
        name="smoke",
        methods=FAST_METHODS,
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
    # From scratch: the persistent leg store of ocp/ocp-jerk would turn compute times into
    # load times.
    return LegCache(_work(robot, cell), method, _limits(robot, cell, speed), store=False)


def warm_up() -> None:
    """Import the solvers once per worker, so that no first task pays for it."""
    import casadi  # noqa: F401
    import ruckig  # noqa: F401

    import scara_traj.timing.ruckig_  # noqa: F401
    import scara_traj.timing.toppra_  # noqa: F401


_EXECUTOR: list = [None]
"""Where :func:`_pmap` runs its sweeps: None (a local pool of ``workers`` per sweep) or the
executor :func:`run` opened for ``--scheduler``."""


def _pmap(fn, items, workers: int, chunksize: int | None = None) -> list:
    items = list(items)
    # A live bar on a terminal, else a few plain lines on stderr (scara_traj.progress).
    with Progress(len(items), f"run_all {fn.__name__}") as bar:
        seen = [0]

        def progress(done: int, _total: int) -> None:
            bar.update(done - seen[0])
            seen[0] = done

        return map_ordered(
            fn,
            items,
            _EXECUTOR[0],
            workers=workers,
            chunksize=chunksize,
            initializer=warm_up,
            progress=progress,
        )


def _place(work: Workcell, spec) -> Station:
    """A cell location by name, or a free point (name, x, y) in the robot frame [m]."""
    if isinstance(spec, str):
        return station_of(work, spec)
    name, x, y = spec
    return free_station(work, x, y, name)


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
    robot, cell, n, group, name, pick, place, methods = item
    work, limits = _work(robot, cell), _limits(robot, cell, 1.0)
    leg = make_leg(
        _place(work, pick), _place(work, place), src_down=True, dst_down=True, carrying=True
    )
    out: dict = {"group": group, "name": name, "methods": {}, "bounds": {}}
    guess = None
    for method in methods:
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
    from scara_traj.cli.bench import strategies
    from scara_traj.cycle import time_cycle

    robot, cell, strategy, speed, moves = item
    work, limits = _work(robot, cell), _limits(robot, cell, speed)
    policy, order = strategies()[strategy]
    t0 = time.perf_counter()
    legs = LegCache(work, strategy, limits, store=False)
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
        station_of(work, src),
        station_of(work, dst),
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
        "matrix": times.to_dict(),
    }


def boards_task(item: tuple) -> list[dict]:
    """Report's order, MILP and DP for a chunk of boards, from one move-time matrix."""
    robot, cell, method, plain, boards = item
    work = _work(robot, cell)
    times = MoveTimes.from_dict(plain)
    legs = _cache(robot, cell, method, 1.0)
    rows = []
    for text in boards:
        board = Board.parse(text)
        milp = optimise_sort(work, board, legs, times=times)
        dp = dp_sort(board, times)
        seed = seed_sort_time(work, board, times)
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
        "matrix": times.to_dict(),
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
                free_station(work, x, y, name)
            except UnreachableError:
                continue
            return (name, x, y)

    return [(draw(f"pick{i}"), draw(f"place{i}")) for i in range(n)]


def run_moves(mode: Mode, workers: int) -> list[dict]:
    work = _work(S350, TICTACTOE)
    jobs = [(s.name, c.name) for s in work.slots(1) + work.slots(2) for c in work.circles()]
    if mode.jobs is not None:
        jobs = jobs[:: max(1, len(jobs) // mode.jobs)][: mode.jobs]
    items = [
        (S350, TICTACTOE, mode.bound_nodes, "jobs", f"{s}→{c}", s, c, mode.methods) for s, c in jobs
    ]
    rng = np.random.default_rng(RANDOM_SEED)
    for pick, place in _random_places(work, mode.random_moves, rng):
        items.append(
            (
                S350,
                TICTACTOE,
                mode.bound_nodes,
                "random",
                f"{pick[0]}→{place[0]}",
                pick,
                place,
                mode.methods,
            )
        )
    n_methods = len(mode.methods)
    _progress(f"(a) {len(items)} moves × ({n_methods} methods + 2 bounds) on {workers} worker(s)")
    return _pmap(move_task, items, workers, chunksize=1)


def run_cycles(mode: Mode, workers: int) -> dict:
    from scara_traj.cli.bench import strategies

    moves = tuple(parse_transcript(REFERENCE_GAME.read_text(), 3))
    items = [
        (S350, TICTACTOE, s, k, moves)
        for k in sorted(mode.speeds, reverse=True)
        for s in strategies()
        if s in mode.methods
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
        dp = dp_sort(board, MoveTimes.from_dict(r["matrix"]))
        r["dp_solve_s"] = dp.solve_s
        r["dp_cycle_s"] = dp.cycle_s
        r["agree"] = abs(dp.cycle_s - r["milp_cycle_s"]) <= AGREE_S
        last[r["size"]] = (max(dp.solve_s, 1e-4), work_per)
    for r in rows:
        r.pop("matrix")
    return rows


# --------------------------------------------------------------------------------------------
# The whole run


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


def settings(mode: Mode) -> dict:
    """What the report states about a run besides its results: the mode, the seeds and
    constants, the methods and the bound each is compared with, the cell's dwell [s]."""
    return {
        **dataclasses.asdict(mode),
        "random_seed": RANDOM_SEED,
        "growth_seed": GROWTH_SEED,
        "growth_method": GROWTH_METHOD,
        "dp_max_states": DP_MAX_STATES,
        "methods": list(mode.methods),
        "bound_of": {m: BOUND_OF[m] for m in mode.methods},
        "dwell_s": _work(S350, TICTACTOE).cell.dwell_s,
    }


def run(mode: Mode, workers: int, scheduler: str | None = None) -> dict:
    """Every benchmark of ``mode`` on ``workers`` processes (or on the Dask scheduler at
    ``scheduler``), as plain data (see the module).

    Raises:
        SchedulerError: when the scheduler does not answer.
    """
    if scheduler is None:
        return _run(mode, workers)
    with executor_from_args(scheduler) as ex:
        _EXECUTOR[0] = ex
        try:
            return _run(mode, workers)
        finally:
            _EXECUTOR[0] = None


def _run(mode: Mode, workers: int) -> dict:
    t_all = time.perf_counter()
    section: dict[str, float] = {}
    res: dict = {"mode": mode.name, "workers": workers, "machine": _machine()}
    res["settings"] = settings(mode)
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
