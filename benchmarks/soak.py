"""Soak test: seeded random carrying moves across the workspace, timed by toppra and ruckig.

Each move is one carrying leg, pick (down) → place (down), in one random arm configuration
(both places ``lefty`` or both ``righty``), with a random payload in [0, payload_max_kg] and a
random speed factor in [0.05, 1]. Three kinds of move:

* ``joint`` (70 %): both places drawn uniformly in the arm's joint box (J1 over its range,
  J2 over the arm's half of its range), so they are reachable by construction — this covers
  the whole reachable workspace of the arm, singular stretch and range limits included;
* ``cartesian`` (20 %): both places drawn uniformly in area over the annulus
  ``|l1 − l2| … l1 + l2`` at any angle; ``free_place`` decides whether they are reachable;
* ``hop`` (10 %): a ``joint`` pick and a place 10 µm … 10 mm away from it.

Every outcome must be a trajectory that passes ``validate(...).ok`` or a typed error
(:class:`InfeasibleError`, :class:`UnreachableError`). A trajectory failing validation (or a
:class:`LimitViolation` raised by the timing) counts as INVALID, any other exception as
UNCAUGHT; the exit code is 1 if there is any. Each move has its own seed ``(seed, index)``,
so results do not depend on the number of workers.

    python benchmarks/soak.py [--moves 100000] [--seed 0] [--quick] [--workers N] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
import traceback
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402

from scara_traj.cell import Workcell  # noqa: E402
from scara_traj.config import ARM_CONFIGS, CONFIG_DIR, load_cell, load_robot  # noqa: E402
from scara_traj.errors import (  # noqa: E402
    InfeasibleError,
    LimitViolation,
    UnreachableError,
)
from scara_traj.planner import Place, free_place, make_leg  # noqa: E402
from scara_traj.timing import time_leg  # noqa: E402
from scara_traj.validate import limit_set, validate  # noqa: E402

METHODS: tuple[str, ...] = ("toppra", "ruckig")
OUTCOMES: tuple[str, ...] = ("valid", "infeasible", "unreachable", "INVALID", "UNCAUGHT")
BAD: tuple[str, ...] = ("INVALID", "UNCAUGHT")
KINDS: tuple[tuple[str, float], ...] = (("joint", 0.7), ("cartesian", 0.2), ("hop", 0.1))
SPEED_RANGE = (0.05, 1.0)
HOP_RANGE_M = (1e-5, 1e-2)
QUICK_MOVES = 150
CHUNK = 100
MAX_FAILURES = 20
"""Failures kept in full (inputs and message) in the report."""
HIST_EDGES_MS = (5, 10, 20, 50, 100, 200, 500, 1000, 2000)

_WORK: Workcell | None = None


def build_work(robot: str | None = None, cell: str | None = None) -> Workcell:
    """The default Cobra s350 in the tic-tac-toe cell (or the given config files)."""
    return Workcell.build(
        load_robot(robot or CONFIG_DIR / "cobra_s350.yaml"),
        load_cell(cell or CONFIG_DIR / "tictactoe.yaml"),
    )


def _fk_xy(work: Workcell, j1: float, j2: float) -> tuple[float, float]:
    g = work.robot.geometry
    return (
        g.l1_m * math.cos(j1) + g.l2_m * math.cos(j1 + j2),
        g.l1_m * math.sin(j1) + g.l2_m * math.sin(j1 + j2),
    )


def _joint_point(work: Workcell, rng: np.random.Generator, arm: str) -> tuple[float, float]:
    lim = work.robot.limits
    j1 = rng.uniform(lim.position_min[0], lim.position_max[0])
    if arm == "lefty":
        j2 = rng.uniform(0.0, lim.position_max[1])
    else:
        j2 = -rng.uniform(0.0, -lim.position_min[1])
    return _fk_xy(work, j1, j2)


def _cartesian_point(work: Workcell, rng: np.random.Generator) -> tuple[float, float]:
    g = work.robot.geometry
    r_lo, r_hi = abs(g.l1_m - g.l2_m), g.l1_m + g.l2_m
    r = math.sqrt(rng.uniform(r_lo**2, r_hi**2))
    a = rng.uniform(-math.pi, math.pi)
    return r * math.cos(a), r * math.sin(a)


def draw_move(work: Workcell, seed: int, index: int) -> dict:
    """The inputs of move ``index`` of a soak with ``seed`` (deterministic)."""
    rng = np.random.default_rng([seed, index])
    arm = ARM_CONFIGS[int(rng.integers(len(ARM_CONFIGS)))]
    u = rng.uniform()
    kind = KINDS[-1][0]
    acc = 0.0
    for name, p in KINDS:
        acc += p
        if u < acc:
            kind = name
            break
    if kind == "joint":
        pick, place = _joint_point(work, rng, arm), _joint_point(work, rng, arm)
    elif kind == "cartesian":
        pick, place = _cartesian_point(work, rng), _cartesian_point(work, rng)
    else:
        pick = _joint_point(work, rng, arm)
        d = math.exp(rng.uniform(math.log(HOP_RANGE_M[0]), math.log(HOP_RANGE_M[1])))
        a = rng.uniform(-math.pi, math.pi)
        place = (pick[0] + d * math.cos(a), pick[1] + d * math.sin(a))
    return {
        "index": index,
        "kind": kind,
        "arm": arm,
        "pick_xy_m": [float(pick[0]), float(pick[1])],
        "place_xy_m": [float(place[0]), float(place[1])],
        "payload_kg": float(rng.uniform(0.0, work.robot.payload_max_kg)),
        "speed": float(rng.uniform(*SPEED_RANGE)),
    }


def _places(work: Workcell, move: dict) -> tuple[Place, Place]:
    pick = free_place(work, *move["pick_xy_m"], "pick", arm=move["arm"])
    put = free_place(work, *move["place_xy_m"], "place", arm=move["arm"])
    return pick, put


def run_move(work: Workcell, move: dict) -> list[dict]:
    """Time one move with every method; one result per method (never raises)."""
    out = []
    try:
        pick, put = _places(work, move)
        leg = make_leg(pick, put, src_down=True, dst_down=True, carrying=True)
        limits = limit_set(work, move["speed"], move["payload_kg"])
    except UnreachableError as err:
        return [{"method": m, "outcome": "unreachable", "error": str(err)} for m in METHODS]
    except Exception as err:  # noqa: BLE001 - the soak counts, it does not crash
        tb = traceback.format_exc(limit=-3)
        return [
            {"method": m, "outcome": "UNCAUGHT", "error": f"{type(err).__name__}: {err}", "tb": tb}
            for m in METHODS
        ]
    for method in METHODS:
        res: dict = {"method": method}
        t0 = time.perf_counter()
        try:
            traj = time_leg(leg, work, method, limits)
        except InfeasibleError as err:
            res.update(outcome="infeasible", error=str(err))
        except UnreachableError as err:
            res.update(outcome="unreachable", error=str(err))
        except LimitViolation as err:
            res.update(outcome="INVALID", error=f"time_leg raised LimitViolation: {err}")
        except Exception as err:  # noqa: BLE001
            res.update(
                outcome="UNCAUGHT",
                error=f"{type(err).__name__}: {err}",
                tb=traceback.format_exc(limit=-3),
            )
        else:
            res["compute_s"] = time.perf_counter() - t0
            res["duration_s"] = traj.duration_s
            try:
                report = validate(traj, work, limits)
            except Exception as err:  # noqa: BLE001
                res.update(
                    outcome="UNCAUGHT",
                    error=f"validate raised {type(err).__name__}: {err}",
                    tb=traceback.format_exc(limit=-3),
                )
            else:
                if report.ok:
                    res["outcome"] = "valid"
                else:
                    res.update(outcome="INVALID", error="; ".join(map(str, report.violations)))
        res.setdefault("compute_s", time.perf_counter() - t0)
        out.append(res)
    return out


def _init_worker(robot: str | None, cell: str | None) -> None:
    global _WORK
    _WORK = build_work(robot, cell)
    _warm_up(_WORK)


def _warm_up(work: Workcell) -> None:
    """Time one leg per method, so first-call imports do not pose as the slowest plan."""
    move = {
        "arm": work.cell.arm,
        "pick_xy_m": list(work.robot_xy(work.slots(1)[0].name)),
        "place_xy_m": list(work.robot_xy(work.circles()[0].name)),
        "payload_kg": 0.0,
        "speed": 1.0,
    }
    run_move(work, move)


def _run_chunk(args: tuple[int, int, int]) -> list[tuple[dict, list[dict]]]:
    seed, start, stop = args
    work = _WORK
    if work is None:
        raise RuntimeError("soak worker not initialised")
    out = []
    for i in range(start, stop):
        move = draw_move(work, seed, i)
        out.append((move, run_move(work, move)))
    return out


def _chunks(seed: int, n: int, size: int) -> Iterator[tuple[int, int, int]]:
    for start in range(0, n, size):
        yield seed, start, min(n, start + size)


def _percentiles(values: Sequence[float]) -> dict:
    if not values:
        return {"n": 0}
    a = np.asarray(values) * 1e3
    counts = np.histogram(a, bins=(0, *HIST_EDGES_MS, np.inf))[0]
    labels = [f"<{e}" for e in HIST_EDGES_MS] + [f">={HIST_EDGES_MS[-1]}"]
    return {
        "n": int(a.size),
        "mean_ms": float(a.mean()),
        "p50_ms": float(np.percentile(a, 50)),
        "p90_ms": float(np.percentile(a, 90)),
        "p99_ms": float(np.percentile(a, 99)),
        "p999_ms": float(np.percentile(a, 99.9)),
        "max_ms": float(a.max()),
        "histogram_ms": dict(zip(labels, map(int, counts), strict=True)),
    }


def soak(
    moves: int,
    seed: int = 0,
    workers: int = 1,
    robot: str | None = None,
    cell: str | None = None,
    progress: bool = False,
) -> dict:
    """Run the soak; returns the report (see :func:`print_report`)."""
    counts = {m: dict.fromkeys(OUTCOMES, 0) for m in METHODS}
    by_kind = {m: {k: dict.fromkeys(OUTCOMES, 0) for k, _ in KINDS} for m in METHODS}
    compute: dict[str, list[float]] = {m: [] for m in METHODS}
    slowest: dict[str, dict] = {}
    longest: dict[str, dict] = {}
    failures: list[dict] = []
    t0 = time.perf_counter()
    done = 0

    def absorb(chunk: list[tuple[dict, list[dict]]]) -> None:
        nonlocal done
        for move, results in chunk:
            for r in results:
                m, o = r["method"], r["outcome"]
                counts[m][o] += 1
                by_kind[m][move["kind"]][o] += 1
                if "duration_s" in r:
                    compute[m].append(r["compute_s"])
                    if r["compute_s"] > slowest.get(m, {}).get("compute_s", -1):
                        slowest[m] = {"compute_s": r["compute_s"], "outcome": o, **move}
                    if r["duration_s"] > longest.get(m, {}).get("duration_s", -1):
                        longest[m] = {"duration_s": r["duration_s"], **move}
                if o in BAD and len(failures) < MAX_FAILURES:
                    failures.append({**move, **r})
            done += 1
        if progress:
            rate = done / max(time.perf_counter() - t0, 1e-9)
            print(
                f"\r{done}/{moves} moves, {rate:.1f} moves/s, bad "
                f"{sum(counts[m][b] for m in METHODS for b in BAD)}",
                end="",
                file=sys.stderr,
                flush=True,
            )

    if workers <= 1:
        _init_worker(robot, cell)
        for c in _chunks(seed, moves, CHUNK):
            absorb(_run_chunk(c))
    else:
        with ProcessPoolExecutor(
            max_workers=workers, initializer=_init_worker, initargs=(robot, cell)
        ) as pool:
            for chunk in pool.map(_run_chunk, _chunks(seed, moves, CHUNK)):
                absorb(chunk)
    if progress:
        print(file=sys.stderr)
    wall = time.perf_counter() - t0
    return {
        "moves": moves,
        "seed": seed,
        "workers": workers,
        "wall_s": wall,
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "kinds": dict(KINDS),
        "speed_range": list(SPEED_RANGE),
        "counts": counts,
        "counts_by_kind": by_kind,
        "compute": {m: _percentiles(compute[m]) for m in METHODS},
        "slowest_plan": slowest,
        "longest_trajectory": longest,
        "failures": failures,
        "bad": sum(counts[m][b] for m in METHODS for b in BAD),
    }


def _inputs(d: dict) -> str:
    return (
        f"move {d['index']} ({d['kind']}, {d['arm']}): pick ({d['pick_xy_m'][0]:.4f}, "
        f"{d['pick_xy_m'][1]:.4f}) m → place ({d['place_xy_m'][0]:.4f}, "
        f"{d['place_xy_m'][1]:.4f}) m, payload {d['payload_kg']:.3f} kg, speed {d['speed']:.3f}"
    )


def print_report(res: dict) -> None:
    """The outcome table, the compute-time distribution and the slowest plans."""
    print(
        f"soak: {res['moves']} random carrying moves, seed {res['seed']}, {res['workers']} "
        f"worker(s), {res['wall_s']:.1f} s wall, {res['machine']}, {res['cpus']} cpus"
    )
    print(f"{'method':8} " + " ".join(f"{o:>11}" for o in OUTCOMES))
    for m in METHODS:
        print(f"{m:8} " + " ".join(f"{res['counts'][m][o]:11d}" for o in OUTCOMES))
    print()
    print("by kind of move (valid/infeasible/unreachable/INVALID/UNCAUGHT):")
    for m in METHODS:
        parts = [
            f"{k} " + "/".join(str(v) for v in res["counts_by_kind"][m][k].values())
            for k in res["kinds"]
        ]
        print(f"  {m:8} " + ", ".join(parts))
    print()
    print(
        f"{'compute':8} {'n':>7} {'mean':>8} {'p50':>8} {'p90':>8} {'p99':>8} {'p99.9':>8} "
        f"{'max':>8}   [ms per plan, time_leg incl. its own validation]"
    )
    for m in METHODS:
        c = res["compute"][m]
        if not c["n"]:
            print(f"{m:8} {0:7d}")
            continue
        print(
            f"{m:8} {c['n']:7d} {c['mean_ms']:8.2f} {c['p50_ms']:8.2f} {c['p90_ms']:8.2f} "
            f"{c['p99_ms']:8.2f} {c['p999_ms']:8.2f} {c['max_ms']:8.2f}"
        )
    for m in METHODS:
        if res["compute"][m]["n"]:
            hist = ", ".join(f"{k}: {v}" for k, v in res["compute"][m]["histogram_ms"].items())
            print(f"  {m} histogram [ms]: {hist}")
    print()
    for m, s in res["slowest_plan"].items():
        print(f"slowest {m} plan: {1e3 * s['compute_s']:.1f} ms, {_inputs(s)}")
    for m, s in res["longest_trajectory"].items():
        print(f"longest {m} trajectory: {s['duration_s']:.4f} s, {_inputs(s)}")
    for f in res["failures"]:
        print(f"{f['outcome']} {f['method']}: {_inputs(f)}: {f['error']}")
        if "tb" in f:
            print(f["tb"])
    verdict = "PASS" if res["bad"] == 0 else "FAIL"
    print(f"{verdict}: {res['bad']} invalid or uncaught outcome(s)")


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--moves", type=int, default=None, help="moves (default 100000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--quick", action="store_true", help=f"{QUICK_MOVES} moves in-process (unless overridden)"
    )
    ap.add_argument(
        "--workers",
        type=int,
        default=None,
        help="worker processes (default: 1 with --quick, else the CPU count)",
    )
    ap.add_argument("--robot", default=None, help="robot config YAML")
    ap.add_argument("--cell", default=None, help="cell config YAML")
    ap.add_argument("--json", default=None, metavar="FILE", help="write the report as JSON")
    ap.add_argument("--progress", action="store_true", help="progress on stderr")
    args = ap.parse_args(argv)
    moves = args.moves if args.moves is not None else (QUICK_MOVES if args.quick else 100_000)
    workers = args.workers if args.workers is not None else (1 if args.quick else os.cpu_count())
    if moves < 1 or workers < 1:
        ap.error("--moves and --workers must be >= 1")
    res = soak(moves, args.seed, workers or 1, args.robot, args.cell, args.progress)
    print_report(res)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(res, f, indent=1)
    return 1 if res["bad"] else 0


if __name__ == "__main__":
    sys.exit(main())
