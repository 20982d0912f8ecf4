"""Per-leg compute time of ``toppra`` and ``ruckig`` over the bundled cell's carrying legs.

Every (slot, circle) carrying leg (90 of them) is timed from scratch by each method (no leg
store), ``--repeats`` times over; a leg's time is the least of its repeats (the machine is
noisy), and the script prints the median and the worst of those per method, once with the
dense validation (``fit_and_validate``) and once without it (the leg built, its first
validation skipped: what the method itself costs).

    python benchmarks/bench_legs_fast.py [--methods toppra ruckig] [--repeats 5] [--legs N]
                                         [--profile METHOD] [--json FILE]

``--profile`` runs cProfile over one pass of ``METHOD`` (validated) and prints the top rows.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_moves import bundled_work, carrying_legs  # noqa: E402

MODULES = {"toppra": "scara_traj.timing.toppra_", "ruckig": "scara_traj.timing.ruckig_"}


def _unvalidated(leg, segments, kinds, work, limits, method, jerk):
    """``fit_and_validate`` without the validation: the leg as built."""
    from scara_traj.timing.common import leg_trajectory

    return leg_trajectory(leg, segments, kinds, method, jerk), None


def _per_leg(method: str, legs, work, limits, repeats: int, validated: bool) -> list[float]:
    import importlib

    from scara_traj.timing import time_leg
    from scara_traj.timing.context import TimingContext

    module = importlib.import_module(MODULES[method])
    original = module.fit_and_validate
    if not validated:
        module.fit_and_validate = _unvalidated
    try:
        best = [float("inf")] * len(legs)
        for _ in range(repeats):
            context = TimingContext(work.robot)
            time_leg(legs[-1], work, method, limits, context=context)  # builds, imports
            for k, leg in enumerate(legs):
                t0 = time.perf_counter()
                time_leg(leg, work, method, limits, context=context)
                best[k] = min(best[k], time.perf_counter() - t0)
    finally:
        module.fit_and_validate = original
    return best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--methods", nargs="+", default=["toppra", "ruckig"])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--legs", type=int, default=0, help="only the first N legs (0: all)")
    parser.add_argument("--profile", default=None)
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)

    from scara_traj.validation import limit_set

    work = bundled_work()
    limits = limit_set(work)
    legs = carrying_legs(work)
    if args.legs:
        legs = legs[: args.legs]
    if args.profile:
        prof = cProfile.Profile()
        _per_leg(args.profile, legs[:1], work, limits, 1, True)
        prof.enable()
        _per_leg(args.profile, legs, work, limits, 1, True)
        prof.disable()
        pstats.Stats(prof).sort_stats("cumulative").print_stats(40)
        return 0
    out: dict = {"legs": len(legs), "repeats": args.repeats, "methods": {}}
    print(f"{len(legs)} carrying legs, min of {args.repeats} repeats per leg [ms]")
    print(f"{'method':8s} {'validation':>10s} {'median':>8s} {'worst':>8s} {'mean':>8s}")
    for method in args.methods:
        rows = {}
        for validated in (True, False):
            times = _per_leg(method, legs, work, limits, args.repeats, validated)
            ms = [1e3 * t for t in times]
            row = {
                "median_ms": statistics.median(ms),
                "worst_ms": max(ms),
                "mean_ms": statistics.fmean(ms),
            }
            rows["validated" if validated else "unvalidated"] = row
            print(
                f"{method:8s} {'with' if validated else 'without':>10s} "
                f"{row['median_ms']:8.2f} {row['worst_ms']:8.2f} {row['mean_ms']:8.2f}"
            )
        out["methods"][method] = rows
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
