"""Soak test: seeded random carrying moves across the workspace, timed by toppra and ruckig.

Each move is one carrying leg, pick (down) → place (down), in one random arm configuration
(both places ``lefty`` or both ``righty``), with a random payload in [0, payload_max_kg] and a
random speed factor in [0.05, 1]. Three kinds of move:

* ``joint`` (70 %): both places drawn uniformly in the arm's joint box (J1 over its range,
  J2 over the arm's half of its range), so they are reachable by construction — this covers
  the whole reachable workspace of the arm, singular stretch and range limits included;
* ``cartesian`` (20 %): both places drawn uniformly in area over the annulus
  ``|l1 − l2| … l1 + l2`` at any angle; ``free_station`` decides whether they are reachable;
* ``hop`` (10 %): a ``joint`` pick and a place 10 µm … 10 mm away from it.

Every outcome must be a trajectory that passes ``validate(...).ok`` or a typed error
(:class:`InfeasibleError`, :class:`UnreachableError`). A trajectory failing validation (or a
:class:`LimitViolation` raised by the timing) counts as INVALID, any other exception as
UNCAUGHT; the exit code is 1 if there is any. Each move has its own seed ``(seed, index)``,
so results do not depend on the number of workers.

``--cells N`` adds N generated cells (seeded ``(seed, index, 1)``): a bundled cell (3×3, 4×4
or 5×5) with a new base yaw (up to ±π), grid and storage pitches of 30–80 mm, a grid offset,
either arm, either robot, and mirrored rows (the whole cell mirrored, the storage rows
swapped, each row's slots listed in reverse, or a negative pitch). A cell the loader or
``Workcell.build`` refuses with a one-line :class:`ConfigError` or :class:`UnreachableError`
counts as ``refused`` (cleanly); an accepted one times one job (a random slot to a random
circle, random speed and payload) with each method, validates it, exports it as CSV and checks
the CSV's samples as ``scara-traj check`` does (:func:`scara_traj.check.check_samples`): a
failure of either is INVALID, a refusal in more than one line or any other exception UNCAUGHT.

    python benchmarks/soak.py [--moves 100000] [--seed 0] [--quick] [--workers N] [--json FILE]
                              [--cells N]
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

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402
import yaml  # noqa: E402

from scara_traj.cell import Workcell  # noqa: E402
from scara_traj.cell_variants import MIRRORS, CellVariant  # noqa: E402
from scara_traj.check import check_samples  # noqa: E402
from scara_traj.config import (  # noqa: E402
    ARM_CONFIGS,
    CONFIG_DIR,
    cell_from_dict,
    load_cell,
    load_robot,
)
from scara_traj.errors import (  # noqa: E402
    ConfigError,
    InfeasibleError,
    LimitViolation,
    ScaraTrajError,
    UnreachableError,
)
from scara_traj.export import metadata, to_csv  # noqa: E402
from scara_traj.planner import Station, free_station, make_leg, plan_pairs, station_of  # noqa: E402
from scara_traj.progress import Progress  # noqa: E402
from scara_traj.reading import read_csv_with_metadata  # noqa: E402
from scara_traj.timing import time_leg, time_plan  # noqa: E402
from scara_traj.timing.registry import get_method  # noqa: E402
from scara_traj.validation import limit_set, validate  # noqa: E402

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


def _places(work: Workcell, move: dict) -> tuple[Station, Station]:
    pick = free_station(work, *move["pick_xy_m"], "pick", arm=move["arm"])
    put = free_station(work, *move["place_xy_m"], "place", arm=move["arm"])
    return pick, put


def _failure(err: BaseException, what: str, unreachable: bool = True) -> dict:
    """The soak's record of an exception from ``what`` (``time_leg`` …): a typed refusal
    (infeasible, or unreachable where ``unreachable``), INVALID for a LimitViolation, UNCAUGHT
    with the end of the traceback for anything else. Call it inside the ``except`` block."""
    if isinstance(err, InfeasibleError):
        return {"outcome": "infeasible", "error": str(err)}
    if unreachable and isinstance(err, UnreachableError):
        return {"outcome": "unreachable", "error": str(err)}
    if isinstance(err, LimitViolation):
        return {"outcome": "INVALID", "error": f"{what} raised LimitViolation: {err}"}
    return {
        "outcome": "UNCAUGHT",
        "error": f"{type(err).__name__}: {err}",
        "tb": traceback.format_exc(limit=-3),
    }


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
        except Exception as err:  # noqa: BLE001 - the soak counts, it does not crash
            res.update(_failure(err, "time_leg"))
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


# --------------------------------------------------------------------------- generated cells

CELL_OUTCOMES: tuple[str, ...] = ("valid", "infeasible", "refused", "INVALID", "UNCAUGHT")
CELL_TEMPLATES: tuple[str, ...] = ("tictactoe.yaml", "grid4x4.yaml", "grid5x5.yaml")
CELL_ROBOTS: tuple[str, ...] = ("cobra_s350.yaml", "cobra_s600.yaml")
PITCH_RANGE_M = (0.03, 0.08)
OFFSET_M = 0.05
CHECK_RATE_HZ = 1000.0
_ROBOTS: dict[str, object] = {}


def draw_cell(seed: int, index: int) -> dict:
    """The inputs of generated cell ``index`` of a soak with ``seed`` (deterministic)."""
    rng = np.random.default_rng([seed, index, 1])
    template = CELL_TEMPLATES[int(rng.integers(len(CELL_TEMPLATES)))]
    yaw_kind = int(rng.integers(3))  # the template's yaw, within ±0.3 rad of it, anywhere
    return {
        "index": index,
        "template": template,
        "robot": CELL_ROBOTS[int(rng.integers(len(CELL_ROBOTS)))],
        "yaw": ("template", "near", "any")[yaw_kind],
        "yaw_u": float(rng.uniform(-1.0, 1.0)),
        "grid_pitch_m": float(rng.uniform(*PITCH_RANGE_M)),
        "storage_pitch_m": float(rng.uniform(*PITCH_RANGE_M)),
        "grid_offset_m": [float(v) for v in rng.uniform(-OFFSET_M, OFFSET_M, 2)],
        "arm": ARM_CONFIGS[int(rng.integers(len(ARM_CONFIGS)))],
        "mirror": MIRRORS[int(rng.integers(len(MIRRORS)))],
        "job_u": [float(v) for v in rng.uniform(0.0, 1.0, 2)],
        "payload_u": float(rng.uniform()),
        "speed": float(rng.uniform(*SPEED_RANGE)),
    }


def cell_dict(case: dict) -> dict:
    """The cell config (a YAML mapping) of a :func:`draw_cell` case."""
    with open(CONFIG_DIR / case["template"], encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    yaw0 = data["base"]["yaw_rad"]
    yaw = {
        "template": yaw0,
        "near": yaw0 + 0.3 * case["yaw_u"],
        "any": math.pi * case["yaw_u"],
    }[case["yaw"]]
    variant = CellVariant(
        yaw_rad=yaw,
        grid_pitch_m=case["grid_pitch_m"],
        storage_pitch_m=case["storage_pitch_m"],
        grid_offset_m=tuple(case["grid_offset_m"]),
        arm=case["arm"],
        mirror=case["mirror"],
    )
    return variant.apply(data)


def _robot(name: str):  # noqa: ANN202 - a Robot, loaded once per process
    if name not in _ROBOTS:
        _ROBOTS[name] = load_robot(CONFIG_DIR / name)
    return _ROBOTS[name]


def _refusal(err: BaseException) -> str:
    """``refused`` for a clean refusal: a ConfigError or UnreachableError in one line."""
    msg = str(err)
    one_line = bool(msg) and len(msg.splitlines()) == 1
    return "refused" if one_line and isinstance(err, ConfigError | UnreachableError) else "UNCAUGHT"


def run_cell(case: dict) -> tuple[dict, list[dict]]:
    """Build one generated cell and, if accepted, time, validate, export and check one job
    with every method. Returns (what the cell was, one result per method); never raises."""
    info: dict = {"accepted": False}
    try:
        data = cell_dict(case)
        work = Workcell.build(_robot(case["robot"]), cell_from_dict(data, "generated.yaml"))
    except ScaraTrajError as err:
        outcome = _refusal(err)
        info["refusal"] = f"{type(err).__name__} {getattr(err, 'key', '') or ''}".strip()
        res = {"outcome": outcome, "error": f"{type(err).__name__}: {err}"}
        return info, [{"method": m, **res} for m in METHODS]
    except Exception as err:  # noqa: BLE001 - the soak counts, it does not crash
        tb = traceback.format_exc(limit=-3)
        res = {"outcome": "UNCAUGHT", "error": f"{type(err).__name__}: {err}", "tb": tb}
        return info, [{"method": m, **res} for m in METHODS]
    info.update(accepted=True, grid=work.cell.grid_size)
    slots, circles = work.slots(1), work.circles()
    pick = slots[min(int(case["job_u"][0] * len(slots)), len(slots) - 1)]
    put = circles[min(int(case["job_u"][1] * len(circles)), len(circles) - 1)]
    out = []
    for method in METHODS:
        res: dict = {"method": method, "job": f"{pick.name}→{put.name}"}
        try:
            limits = limit_set(work, case["speed"], case["payload_u"] * work.robot.payload_max_kg)
            plan = plan_pairs(
                [(station_of(work, pick.name), station_of(work, put.name))],
                station_of(work, work.cell.start),
                work.cell.dwell_s,
            )
            traj = time_plan(plan, work, method, limits)
        except Exception as err:  # noqa: BLE001 - the soak counts, it does not crash
            res.update(_failure(err, "time_plan", unreachable=False))
        else:
            res.update(_validate_and_check(work, traj, limits, method))
        out.append(res)
    return info, out


def _validate_and_check(work: Workcell, traj, limits, method: str) -> dict:  # noqa: ANN001
    """The outcome of validating ``traj`` and checking its CSV export's samples."""
    try:
        report = validate(traj, work, limits)
        if not report.ok:
            return {"outcome": "INVALID", "error": "; ".join(map(str, report.violations))}
        text = to_csv(traj, CHECK_RATE_HZ, metadata(traj, work, limits))
        samples, _ = read_csv_with_metadata(text)
        checked = check_samples(samples, work, limits, method, get_method(method).jerk_limited)
    except Exception as err:  # noqa: BLE001
        return {
            "outcome": "UNCAUGHT",
            "error": f"{type(err).__name__}: {err}",
            "tb": traceback.format_exc(limit=-3),
        }
    if not checked.ok:
        return {"outcome": "INVALID", "error": "check: " + "; ".join(map(str, checked.violations))}
    return {"outcome": "valid", "checked_samples": checked.samples}


def _run_cell_chunk(args: tuple[int, int, int]) -> list[tuple[dict, dict, list[dict]]]:
    seed, start, stop = args
    out = []
    for i in range(start, stop):
        case = draw_cell(seed, i)
        info, results = run_cell(case)
        out.append((case, info, results))
    return out


def soak_cells(cells: int, seed: int = 0, workers: int = 1, scheduler: str | None = None) -> dict:
    """Run ``cells`` generated cells on ``workers`` processes (or the Dask scheduler at
    ``scheduler``, :func:`scara_traj.executor.map_ordered`); the ``cells`` section of the
    report, the same on any executor."""
    counts = {m: dict.fromkeys(CELL_OUTCOMES, 0) for m in METHODS}
    refusals: dict[str, int] = {}
    failures: list[dict] = []
    stats = {"accepted": 0, "refused": 0, "checked_samples": 0, "by_grid": {}}

    def absorb(chunk: list[tuple[dict, dict, list[dict]]]) -> None:
        for case, info, results in chunk:
            if info["accepted"]:
                stats["accepted"] += 1
                key = f"{info['grid']}x{info['grid']}"
                stats["by_grid"][key] = stats["by_grid"].get(key, 0) + 1
            elif "refusal" in info:
                refusals[info["refusal"]] = refusals.get(info["refusal"], 0) + 1
                stats["refused"] += int(results[0]["outcome"] == "refused")
            for r in results:
                counts[r["method"]][r["outcome"]] += 1
                stats["checked_samples"] += r.get("checked_samples", 0)
                if r["outcome"] in BAD and len(failures) < MAX_FAILURES:
                    failures.append({"cell": case, **r})

    chunk = max(1, CHUNK // 20)
    jobs = [(seed, a, min(cells, a + chunk)) for a in range(0, cells, chunk)]
    if workers <= 1 and scheduler is None:
        for job in jobs:
            absorb(_run_cell_chunk(job))
    else:
        from scara_traj.executor import executor_from_args, map_ordered

        with executor_from_args(scheduler, workers) as ex:
            for part in map_ordered(_run_cell_chunk, jobs, ex, chunksize=1):
                absorb(part)
    return {
        "cells": cells,
        "counts": counts,
        "refusals": dict(sorted(refusals.items(), key=lambda kv: -kv[1])),
        "failures": failures,
        "bad": sum(counts[m][b] for m in METHODS for b in BAD),
        **stats,
    }


def print_cells(res: dict) -> None:
    """The generated-cell section of the report."""
    c = res["cells"]
    print()
    print(
        f"generated cells: {c['cells']}, accepted {c['accepted']} "
        f"({', '.join(f'{k}: {v}' for k, v in sorted(c['by_grid'].items()))}), refused cleanly "
        f"{c['refused']}; {c['checked_samples']} exported samples checked"
    )
    print(f"{'method':8} " + " ".join(f"{o:>11}" for o in CELL_OUTCOMES))
    for m in METHODS:
        print(f"{m:8} " + " ".join(f"{c['counts'][m][o]:11d}" for o in CELL_OUTCOMES))
    if c["refusals"]:
        print("refused by: " + ", ".join(f"{k} {v}" for k, v in c["refusals"].items()))
    for f in c["failures"]:
        print(f"{f['outcome']} {f['method']}: cell {f['cell']}: {f['error']}")
        if "tb" in f:
            print(f["tb"])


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
    cells: int = 0,
    scheduler: str | None = None,
) -> dict:
    """Run the soak (and ``cells`` generated cells); returns the report (see
    :func:`print_report`)."""
    counts = {m: dict.fromkeys(OUTCOMES, 0) for m in METHODS}
    by_kind = {m: {k: dict.fromkeys(OUTCOMES, 0) for k, _ in KINDS} for m in METHODS}
    compute: dict[str, list[float]] = {m: [] for m in METHODS}
    slowest: dict[str, dict] = {}
    longest: dict[str, dict] = {}
    failures: list[dict] = []
    t0 = time.perf_counter()
    done = 0
    # A live bar on a terminal, else a few plain lines (scara_traj.progress).
    bar = Progress(moves, "soak moves", progress)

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
        bar.update(len(chunk))

    if workers <= 1 and scheduler is None:
        _init_worker(robot, cell)
        for c in _chunks(seed, moves, CHUNK):
            absorb(_run_chunk(c))
    else:
        # Batches of pieces through the one sweep map (any executor: the local pool, or a
        # Dask cluster with --scheduler), absorbed in input order as each batch returns.
        from scara_traj.executor import executor_from_args, map_ordered

        todo = list(_chunks(seed, moves, CHUNK))
        with executor_from_args(scheduler, workers) as ex:
            for i in range(0, len(todo), 4 * workers):
                for chunk in map_ordered(
                    _run_chunk,
                    todo[i : i + 4 * workers],
                    ex,
                    chunksize=1,
                    initializer=_init_worker,
                    initargs=(robot, cell),
                ):
                    absorb(chunk)
    bar.close()
    generated = soak_cells(cells, seed, workers, scheduler) if cells > 0 else None
    wall = time.perf_counter() - t0
    report = {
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
    if generated is not None:
        report["cells"] = generated
        report["bad"] += generated["bad"]
    return report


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
    if "cells" in res:
        print_cells(res)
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
    ap.add_argument(
        "--cells",
        type=int,
        default=0,
        metavar="N",
        help="also N generated cells: refused cleanly, or one job per method checked",
    )
    ap.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run the moves and cells on this Dask scheduler "
        "(pip install 'scara-traj[distributed]')",
    )
    args = ap.parse_args(argv)
    moves = args.moves if args.moves is not None else (QUICK_MOVES if args.quick else 100_000)
    workers = args.workers if args.workers is not None else (1 if args.quick else os.cpu_count())
    if moves < 1 or workers < 1:
        ap.error("--moves and --workers must be >= 1")
    if args.cells < 0:
        ap.error("--cells must be >= 0")
    res = soak(
        moves,
        args.seed,
        workers or 1,
        args.robot,
        args.cell,
        args.progress,
        args.cells,
        args.scheduler,
    )
    print_report(res)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(res, f, indent=1)
    return 1 if res["bad"] else 0


if __name__ == "__main__":
    sys.exit(main())
