"""Micro-benchmark of the dense validator (docs/timing.md, "The validator").

Times the 90 carrying legs of the bundled cell (every (slot, circle) job, pick at rest to
place at rest) with each method, then validates every timed leg ``--repeat`` times and prints
the median time of one :func:`~scara_traj.validation.validate` call [ms] per method: over
the legs, the median of each leg's best (minimum) of its repeats; the worst leg beside it.
Wall-clock time, and the process's CPU time beside it (steadier on a shared machine).
Timing the legs is not measured.

    python benchmarks/bench_validate.py [--methods seed,toppra,ruckig] [--repeat 5]
        [--speed 1.0] [--json FILE]

Run it on two checkouts (``PYTHONPATH=...``) to compare the validator before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_moves import bundled_work, carrying_legs  # noqa: E402

from scara_traj.timing import TimingContext, time_leg  # noqa: E402
from scara_traj.validation import limit_set, validate  # noqa: E402

METHODS = ("seed", "toppra", "ruckig")


def run(methods: list[str], repeat: int, speed: float) -> dict:
    """Per method: the legs' validation times and report summaries."""
    work = bundled_work()
    limits = limit_set(work, speed)
    legs = carrying_legs(work)
    out: dict = {
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "python": platform.python_version(),
        "legs": len(legs),
        "repeat": repeat,
        "speed": speed,
        "methods": {},
    }
    for method in methods:
        context = TimingContext(work.robot)
        trajs = [time_leg(leg, work, method, limits, context) for leg in legs]
        best_ms, cpu_ms, samples, ok = [], [], [], 0
        for traj in trajs:
            runs, cpu = [], []
            for _ in range(repeat):
                t0, c0 = time.perf_counter(), time.process_time()
                report = validate(traj, work, limits)
                cpu.append(time.process_time() - c0)
                runs.append(time.perf_counter() - t0)
            best_ms.append(1e3 * min(runs))
            cpu_ms.append(1e3 * min(cpu))
            samples.append(report.samples)
            ok += report.ok
        out["methods"][method] = {
            "median_ms": statistics.median(best_ms),
            "max_ms": max(best_ms),
            "total_ms": sum(best_ms),
            "median_cpu_ms": statistics.median(cpu_ms),
            "median_samples": statistics.median(samples),
            "valid": ok,
        }
    return out


def table(result: dict) -> str:
    """The result as a text table."""
    lines = [
        f"validate() on {result['legs']} carrying legs, best of {result['repeat']} a leg "
        f"(speed {result['speed']:g})",
        f"{'method':<8} {'median ms':>10} {'worst ms':>9} {'sum ms':>8} {'cpu ms':>7} "
        f"{'samples':>8} {'valid':>6}",
    ]
    for name, m in result["methods"].items():
        lines.append(
            f"{name:<8} {m['median_ms']:>10.3f} {m['max_ms']:>9.3f} {m['total_ms']:>8.1f} "
            f"{m['median_cpu_ms']:>7.3f} {m['median_samples']:>8.0f} "
            f"{m['valid']:>3}/{result['legs']}"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--methods", default=",".join(METHODS), help="comma-separated methods")
    ap.add_argument("--repeat", type=int, default=5, help="validate calls per leg (min kept)")
    ap.add_argument("--speed", type=float, default=1.0)
    ap.add_argument("--json", help="also write the result to this file")
    args = ap.parse_args()
    result = run(args.methods.split(","), args.repeat, args.speed)
    print(table(result))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
