"""How fast the toolkit itself is on a first run: legs and cycles timed from scratch, a cold
and a warm ``scara-traj bench``, where a leg's time goes, and every move's ``ocp`` against its
minimum-time bound. Written to ``docs/data/speed.json`` and shown in docs/benchmarks.md,
section (d), "A first run".

    python benchmarks/bench_speed.py [--quick] [--json docs/data/speed.json]
                                     [--docs docs/benchmarks.md] [--from-json FILE]

Every measurement that should start cold runs in a fresh process (``spawn``), one at a time:

* *legs*: every (slot, circle) carrying leg timed by each method from scratch (no leg store;
  the first leg pays for building the ``ocp`` problem of its shape), median and worst;
* *profile*: cProfile over the first legs of each method, the cumulative time per leg of the
  functions that build the problem, solve it, validate and store;
* *cycles*: the reference game and its sort per strategy from a fresh ``LegCache`` (no store),
  as ``benchmarks/run_all.py`` (b) does, and again on an empty leg store with the legs shipped
  with the package (a new user's first run);
* *bench*: ``scara-traj bench --json`` with ``SCARA_TRAJ_CACHE`` on an empty folder (cold),
  then again (warm), wall time and totals against :data:`BEFORE`;
* *bound*: every move of docs/benchmarks.md (a) (90 jobs, 200 random moves) timed by ``ocp``
  and ``ocp-jerk`` against its bound (60 intervals, started from ``ruckig``), in worker
  processes.

``--from-json`` renders an earlier ``--json`` without running anything. ``--docs`` rewrites
the subsection in the report (the rest of the file is left as it is).
"""

from __future__ import annotations

import argparse
import cProfile
import json
import multiprocessing
import os
import platform
import pstats
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

ROOT = Path(__file__).resolve().parent.parent
HEADING = "### A first run (`benchmarks/bench_speed.py`)"
BEFORE = {
    "seed": 14.193,
    "seed-scurve": 16.5602,
    "toppra": 11.4479,
    "ruckig": 12.2514,
    "ocp": 10.7667,
    "ocp-jerk": 11.5852,
}
"""``scara-traj bench`` totals [s] before the minimum-time methods were made fast (0.2.0 as
its docs/benchmarks.md (b) shows them): the reference the new totals are compared with."""
PROFILED = {
    "build problem": "build_bound_problem",
    "ipopt": "casadi.py:solve",
    "warm start": "legs.py:timed_by",
    "toppra": "toppra_.py:parametrize",
    "ruckig": "ruckig_.py:ruckig_candidates",
    "validate": "validator.py:validate",
    "store": "store.py:save",
}
"""Profile rows: what each measures, and the function (``file:name``) whose cumulative time it
is. The rows overlap (the warm start validates too)."""


def _work():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_moves import bundled_work

    return bundled_work()


def _carrying_legs(work):
    from bench_moves import carrying_legs

    return carrying_legs(work)


def legs_task(item: tuple[str, int]) -> dict:
    """Every carrying leg by one method from scratch (a fresh process: nothing built yet)."""
    from scara_traj.timing import LegCache
    from scara_traj.validation import limit_set

    method, count = item
    work = _work()
    limits = limit_set(work)
    legs = _carrying_legs(work)[:count]
    cache = LegCache(work, method, limits, store=False)
    cache.leg(_carrying_legs(work)[-1])  # imports (toppra, CasADi, Pinocchio) not counted
    times, cpu = [], []
    for leg in legs:
        t0, c0 = time.perf_counter(), time.process_time()
        cache.leg(leg)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return {"method": method, "legs": len(times), "times_s": times, "cpu_s": cpu}


def profile_task(item: tuple[str, int]) -> dict:
    """cProfile over ``count`` legs of one method, each cold leg stored in a fresh store."""
    from scara_traj.timing import LegCache, LegStore
    from scara_traj.validation import limit_set

    method, count = item
    work = _work()
    limits = limit_set(work)
    legs = _carrying_legs(work)
    with tempfile.TemporaryDirectory() as tmp:
        # every leg timed here: none read from the legs shipped with the package
        store = LegStore(Path(tmp), use_shipped=False)
        cache = LegCache(work, method, limits, store=store)
        cache.leg(legs[-1])  # imports
        prof = cProfile.Profile()
        t0 = time.perf_counter()
        prof.enable()
        for leg in legs[:count]:
            cache.leg(leg)
        prof.disable()
        wall = time.perf_counter() - t0
    stats = pstats.Stats(prof).stats  # type: ignore[attr-defined]
    rows = {}
    for what, where in PROFILED.items():
        file, _, name = where.rpartition(":")
        cum = sum(
            v[3]
            for (path, _line, func), v in stats.items()
            if func == name and (not file or path.endswith(file))
        )
        if cum > 0:
            rows[what] = 1e3 * cum / count
    return {"method": method, "legs": count, "per_leg_ms": 1e3 * wall / count, "rows": rows}


def cycle_task(strategy: str) -> dict:
    """The reference game and its sort by one strategy, from scratch (run_all's task)."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from run_all_compute import REFERENCE_GAME, S350, TICTACTOE
    from run_all_compute import cycle_task as run_all_cycle

    from scara_traj.game import parse_transcript

    moves = tuple(parse_transcript(REFERENCE_GAME.read_text(), 3))
    row = run_all_cycle((S350, TICTACTOE, strategy, 1.0, moves))
    return {k: row[k] for k in ("strategy", "total_s", "compute_s")}


def shipped_cycle_task(strategy: str) -> dict:
    """The reference game and its sort by one strategy on an empty leg store, the legs shipped
    with the package looked up as a new user's first run does (a fresh process)."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from run_all_compute import REFERENCE_GAME, S350, TICTACTOE, _limits
    from run_all_compute import _work as run_all_work

    from scara_traj.cli.bench import strategies
    from scara_traj.cycle import time_cycle
    from scara_traj.game import parse_transcript
    from scara_traj.timing import LegCache, LegStore

    moves = tuple(parse_transcript(REFERENCE_GAME.read_text(), 3))
    work, limits = run_all_work(S350, TICTACTOE), _limits(S350, TICTACTOE, 1.0)
    policy, order = strategies()[strategy]
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        legs = LegCache(work, strategy, limits, store=LegStore(Path(tmp), use_shipped=True))
        timed = time_cycle(work, moves, strategy, limits, policy, order, legs)
        compute = time.perf_counter() - t0
        stats = legs.leg_store.stats if legs.leg_store is not None else None
    return {
        "strategy": strategy,
        "total_s": timed.game_s + timed.sort_s,
        "compute_s": compute,
        "shipped": getattr(stats, "shipped", None),
        "timed": getattr(stats, "misses", None),
    }


def _fresh(fn, items: list) -> list:
    """``fn`` on each item, each in a fresh process, one after the other."""
    ctx = multiprocessing.get_context("spawn")
    out = []
    for item in items:
        with ctx.Pool(1) as pool:
            out.append(pool.apply(fn, (item,)))
    return out


def run_bench() -> dict:
    """``scara-traj bench --json``: on an empty store with nothing shipped (*from nothing*:
    every leg timed), again on the store it filled (*warm*), and on another empty store with
    the legs shipped with the package (*first*: a new user's first run); wall times, totals."""
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        runs = (("cold", "store", "0"), ("warm", "store", "0"), ("first", "first", "1"))
        for run, folder, shipped in runs:
            env = {
                **os.environ,
                "SCARA_TRAJ_CACHE": str(Path(tmp) / folder),
                "SCARA_TRAJ_SHIPPED_LEGS": shipped,
            }
            doc = Path(tmp) / f"{run}.json"
            t0 = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "scara_traj", "bench", "-q", "--json", str(doc)],
                env=env,
                check=True,
                stdout=subprocess.DEVNULL,
            )
            out[f"{run}_s"] = time.perf_counter() - t0
            rows = json.loads(doc.read_text(encoding="utf-8"))["strategies"]
            out[f"{run}_totals_s"] = {k: v["total_s"] for k, v in rows.items()}
            out[f"{run}_compute_s"] = {k: v["compute_s"] for k, v in rows.items()}
    return out


def run_bound(workers: int, random_moves: int) -> list[dict]:
    """Every move of docs/benchmarks.md (a): ``ocp``, ``ocp-jerk`` and both bounds."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import numpy as np
    from run_all_compute import RANDOM_SEED, S350, TICTACTOE, _pmap, _random_places, move_task

    work = _work()
    methods = ("ruckig", "ocp", "ocp-jerk")
    items = [
        (S350, TICTACTOE, 60, "jobs", f"{s.name}→{c.name}", s.name, c.name, methods)
        for s in work.slots(1) + work.slots(2)
        for c in work.circles()
    ]
    rng = np.random.default_rng(RANDOM_SEED)
    for pick, place in _random_places(work, random_moves, rng):
        name = f"{pick[0]}→{place[0]}"
        items.append((S350, TICTACTOE, 60, "random", name, pick, place, methods))
    rows = _pmap(move_task, items, workers, chunksize=1)
    dwell2 = 2 * work.cell.dwell_s
    out = []
    for r in rows:
        row = {"group": r["group"], "name": r["name"]}
        for method, kind in (("ocp", "acc"), ("ocp-jerk", "jerk")):
            m, b = r["methods"].get(method, {}), r["bounds"][kind]
            ok = "leg_s" in m and "raw_s" in b
            row[method] = (m["leg_s"] + dwell2) / (b["raw_s"] + dwell2) if ok else None
        out.append(row)
    return out


def run(quick: bool, workers: int) -> dict:
    from scara_traj.timing.registry import method_names

    methods = list(method_names())
    n_legs = 12 if quick else 90
    t0 = time.perf_counter()
    print(f"legs from scratch ({n_legs} per method)", file=sys.stderr)
    legs = _fresh(legs_task, [(m, n_legs) for m in methods])
    print("profile", file=sys.stderr)
    profile = _fresh(profile_task, [(m, 6 if quick else 20) for m in methods])
    print("reference game + sort from scratch", file=sys.stderr)
    cycles = _fresh(cycle_task, methods)
    print("reference game + sort on an empty store, the shipped legs looked up", file=sys.stderr)
    shipped = _fresh(shipped_cycle_task, methods)
    print(
        "scara-traj bench: from nothing, warm, a first run with the shipped legs", file=sys.stderr
    )
    bench = run_bench()
    print("every move's ocp against its bound", file=sys.stderr)
    bound = run_bound(workers, 10 if quick else 200)
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {
        "mode": "quick" if quick else "full",
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "cpus": os.cpu_count(),
        "load_average": list(load) if load else None,
        "date": time.strftime("%Y-%m-%d"),
        "wall_s": time.perf_counter() - t0,
        "legs": legs,
        "profile": profile,
        "cycles": cycles,
        "shipped_cycles": shipped,
        "bench": bench,
        "before": BEFORE,
        "bound": bound,
    }


def _ms(x: float) -> str:
    return f"{1e3 * x:.1f}"


def render(res: dict) -> list[str]:
    """The report's subsection (Markdown lines) from :func:`run`'s results."""
    load = res.get("load_average")
    lines = [
        HEADING,
        "",
        f"`python benchmarks/bench_speed.py --json docs/data/speed.json --docs "
        f"docs/benchmarks.md` ({res['mode']} run of {res['date']}, {res['cpus']} CPUs"
        + (f", load average {load[0]:.1f} at the end" if load else "")
        + "; the machine is shared, so wall times are upper estimates"
        + "".join(
            f"; the {part} part run again on {day}" for part, day in res.get("again", {}).items()
        )
        + "). Each cold measurement runs in a fresh process, one at a time.",
        "",
        "One carrying leg from scratch (every (slot, circle) job, no leg store; the first leg "
        "builds the `ocp` problem of its shape; wall time, and the process's CPU time, which "
        "the other loads of a shared machine inflate less):",
        "",
        "| method | legs | median [ms] | worst [ms] | worst / median | median CPU [ms] "
        "| worst CPU [ms] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in res["legs"]:
        t, c = r["times_s"], r.get("cpu_s") or [float("nan")]
        med, worst = statistics.median(t), max(t)
        lines.append(
            f"| {r['method']} | {r['legs']} | {_ms(med)} | {_ms(worst)} | {worst / med:.1f} "
            f"| {_ms(statistics.median(c))} | {_ms(max(c))} |"
        )
    rows = [p["rows"] for p in res["profile"]]
    cols = [k for k in PROFILED if any(k in r for r in rows)]
    lines += [
        "",
        "Where a leg's time goes (cProfile, cumulative [ms] per leg over the first legs of the "
        "jobs, each cold leg stored; the rows overlap: the warm start validates too):",
        "",
        "| method | legs | per leg [ms] | " + " | ".join(cols) + " |",
        "|---|---|---|" + "---|" * len(cols),
    ]
    for p in res["profile"]:
        cells = [f"{p['rows'][c]:.1f}" if c in p["rows"] else "—" for c in cols]
        lines.append(
            f"| {p['method']} | {p['legs']} | {p['per_leg_ms']:.1f} | " + " | ".join(cells) + " |"
        )
    b = res["bench"]
    lines += [
        "",
        "The reference game and its sort from scratch (fresh `LegCache`, no store: every leg "
        "timed in one process), the same on an empty leg store with the legs shipped with the "
        "package looked up (a new user's first run), and `scara-traj bench` on an empty leg "
        "store with nothing shipped (cold: its worker processes time every leg):",
        "",
        "| strategy | game + sort from scratch [s] | empty store, shipped legs [s] "
        "| cold bench, its row [s] | total [s] | before [s] | change |",
        "|---|---|---|---|---|---|---|",
    ]
    shipped = {c["strategy"]: c for c in res.get("shipped_cycles", [])}
    for c in res["cycles"]:
        name = c["strategy"]
        total, before = b["cold_totals_s"][name], res["before"][name]
        first = f"{shipped[name]['compute_s']:.2f}" if name in shipped else "—"
        lines.append(
            f"| {name} | {c['compute_s']:.2f} | {first} | {b['cold_compute_s'][name]:.2f} "
            f"| {total:.4f} | {before:.4f} | {100 * (total / before - 1):+.3f} % |"
        )
    same = b["cold_totals_s"] == b["warm_totals_s"] == b.get("first_totals_s", b["warm_totals_s"])
    lines += [
        "",
        f"`scara-traj bench`: cold {b['cold_s']:.1f} s (an empty store, nothing shipped: every "
        f"leg timed), warm {b['warm_s']:.1f} s wall"
        + (
            f"; a first run with the legs shipped with the package (an empty store) "
            f"{b['first_s']:.1f} s"
            if "first_s" in b
            else ""
        )
        + f" (totals {'identical' if same else 'DIFFERENT'}).",
        "",
    ]
    bound = res["bound"]
    lines += [
        f"Every move of (a) ({sum(r['group'] == 'jobs' for r in bound)} jobs, "
        f"{sum(r['group'] == 'random' for r in bound)} random moves) against its bound:",
        "",
        "| method | moves | mean move ratio | worst move ratio | worst move | failed |",
        "|---|---|---|---|---|---|",
    ]
    for method in ("ocp", "ocp-jerk"):
        ok = [r for r in bound if r[method] is not None]
        worst = max(ok, key=lambda r: r[method])
        mean = statistics.fmean(r[method] for r in ok)
        lines.append(
            f"| {method} | {len(ok)} | {mean:.4f} | {worst[method]:.4f} | {worst['name']} "
            f"| {len(bound) - len(ok)} |"
        )
    return lines + [""] + targets(res)


def targets(res: dict) -> list[str]:
    """The issue's targets against the measurements of ``res``, one row each."""
    legs = {r["method"]: r["times_s"] for r in res["legs"]}
    med = {m: statistics.median(t) for m, t in legs.items()}
    spread = max(max(t) / med[m] for m, t in legs.items())
    cycles = {c["strategy"]: c["compute_s"] for c in res["cycles"]}
    slowest = max(cycles, key=cycles.get)
    shipped_cycles = [c["compute_s"] for c in res.get("shipped_cycles", [])]
    shipped_max = max(shipped_cycles) if shipped_cycles else None
    b = res["bench"]
    change = max(abs(b["cold_totals_s"][m] / res["before"][m] - 1) for m in b["cold_totals_s"])
    worst_move = max(r["ocp"] for r in res["bound"] if r["ocp"] is not None)
    first = b.get("first_s")
    rows = [
        (
            "median carrying leg, `ocp` / `ocp-jerk` ≤ 30 ms",
            f"{_ms(med['ocp'])} / {_ms(med['ocp-jerk'])} ms",
            max(med["ocp"], med["ocp-jerk"]) <= 0.030,
        ),
        (
            "median carrying leg, `toppra` / `ruckig` ≤ 5 ms",
            f"{_ms(med['toppra'])} / {_ms(med['ruckig'])} ms",
            max(med["toppra"], med["ruckig"]) <= 0.005,
        ),
        ("worst leg ≤ 10 × median, every method", f"{spread:.1f} ×", spread <= 10),
        (
            "game + sort from scratch ≤ 1 s, every method",
            f"slowest {slowest} {cycles[slowest]:.2f} s with nothing stored"
            + (
                f"; {shipped_max:.2f} s at most on an empty store with the shipped legs"
                if shipped_max is not None
                else ""
            ),
            cycles[slowest] <= 1.0,
        ),
        (
            "cold `scara-traj bench` ≤ 15 s",
            f"{b['cold_s']:.1f} s from nothing"
            + (f"; {first:.1f} s a first run with the shipped legs" if first else ""),
            min(b["cold_s"], first or b["cold_s"]) <= 15.0,
        ),
        ("warm `scara-traj bench` ≤ 2 s", f"{b['warm_s']:.1f} s", b["warm_s"] <= 2.0),
        ("totals within 0.1 % of before", f"{100 * change:.4f} % at most", change <= 1e-3),
        ("every move's `ocp` ≤ 1.02 × its bound", f"{worst_move:.4f} ×", worst_move <= 1.02),
    ]
    out = [
        "The targets of this work against these measurements:",
        "",
        "| target | measured | met |",
        "|---|---|---|",
    ]
    out += [f"| {t} | {m} | {'yes' if ok else 'no'} |" for t, m, ok in rows]
    return out + [""]


def splice(report: Path, lines: list[str], heading: str = HEADING) -> None:
    """Put ``lines`` into ``report`` as its subsection ``heading`` (replacing the old one,
    else at the end of section (d)), written atomically."""
    from scara_traj.atomic import write_file

    text = report.read_text(encoding="utf-8").split("\n")
    if heading in text:
        start = text.index(heading)
        stop = next(
            (i for i in range(start + 1, len(text)) if text[i].startswith(("## ", "### "))),
            len(text),
        )
    else:
        start = stop = next(i for i, x in enumerate(text) if x.startswith("## (e)"))
    text[start:stop] = lines
    write_file(report, lambda f: f.write("\n".join(text)))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer legs and moves (a few minutes)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--json", metavar="FILE", help="write the results")
    ap.add_argument("--docs", metavar="FILE", help="rewrite the report's subsection")
    ap.add_argument("--from-json", metavar="FILE", help="render earlier results, run nothing")
    ap.add_argument(
        "--again",
        default="",
        metavar="PART,...",
        help="with --from-json: run these parts again (profile, bench), keep the rest",
    )
    args = ap.parse_args(argv)
    if args.from_json:
        res = json.loads(Path(args.from_json).read_text(encoding="utf-8"))
        again = {p for p in args.again.split(",") if p}
        if again - {"profile", "bench"}:
            ap.error(f"--again: unknown parts {sorted(again - {'profile', 'bench'})}")
        if "profile" in again:
            from scara_traj.timing.registry import method_names

            count = 6 if res["mode"] == "quick" else 20
            res["profile"] = _fresh(profile_task, [(m, count) for m in method_names()])
        if "bench" in again:
            res["bench"] = run_bench()
        if again:
            res["again"] = {
                **res.get("again", {}),
                **dict.fromkeys(again, time.strftime("%Y-%m-%d")),
            }
    else:
        res = run(args.quick, args.workers)
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1) + "\n", encoding="utf-8")
    lines = render(res)
    print("\n".join(lines))
    if args.docs:
        splice(Path(args.docs), lines)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
