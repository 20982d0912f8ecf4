"""ipopt's options for ``ocp`` and ``ocp-jerk``: iterations against how much longer the legs get.

    python benchmarks/bench_ocp_options.py [--step 3] [--json FILE] [--docs docs/benchmarks.md]
                                           [--from-json FILE]

Every ``--step``-th carrying leg of the bundled cell is solved from its warm start (the
``toppra`` leg for ``ocp``, the ``ruckig`` leg for ``ocp-jerk``) with the problem and restarts
of :func:`scara_traj.bound.ocp.collocated`, once per option set: the reference (a tolerance of
1e-7 and ipopt's own barrier decrease and multipliers, what ``ocp`` used before), each change
of :func:`~scara_traj.bound.ocp.solver_options` alone, and all of them (the options ``ocp`` and
``ocp-jerk`` use now). Iterations are what the options change (the machine is noisy, so wall
time is reported but not compared); the durations are those of ipopt's optimum before the
motion is corrected and validated, relative to the reference on the same leg.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_moves import bundled_work, carrying_legs  # noqa: E402
from bench_speed import splice  # noqa: E402

HEADING = "### ipopt's options for `ocp` (`benchmarks/bench_ocp_options.py`)"
REFERENCE = {
    "detect_simple_bounds": True,
    "ipopt.tol": 1e-7,
    "ipopt.constr_viol_tol": 1e-8,
}
"""The options ``ocp`` used before: variable bounds as bounds, a tolerance of 1e-7, ipopt's
own barrier decrease and constraint multipliers."""


def option_sets(jerk: bool) -> dict[str, dict]:
    """Name → ipopt options: the reference, each of ``solver_options``'s changes alone, and
    ``solver_options(jerk)`` itself (what ``ocp`` / ``ocp-jerk`` use now)."""
    from scara_traj.bound.ocp import solver_options

    now = solver_options(jerk)
    sets = {"reference (tol 1e-7)": dict(REFERENCE)}
    for key, label in (
        ("ipopt.tol", "tol {:g}"),
        ("ipopt.mu_superlinear_decrease_power", "μ ← μ^{:g}"),
        ("ipopt.constr_mult_init_max", "multipliers start at 0 (max {:g})"),
    ):
        if key in now and now[key] != REFERENCE.get(key):
            sets[label.format(now[key])] = {**REFERENCE, key: now[key]}
    sets["`solver_options` (all)"] = now
    return sets


def run(step: int) -> dict:
    from scara_traj.bound.build import build_bound_problem
    from scara_traj.bound.ocp import OCP_NODES, WARM_PUSHES
    from scara_traj.bound.solve import solve_bound, start_from
    from scara_traj.timing import TimingContext, time_leg
    from scara_traj.validation import limit_set

    work = bundled_work()
    limits = limit_set(work)
    legs = carrying_legs(work)[::step]
    out: dict = {"legs": len(legs), "rows": []}
    for jerk, method, warm in ((False, "ocp", "toppra"), (True, "ocp-jerk", "ruckig")):
        context = TimingContext(work.robot)
        starts = [time_leg(leg, work, warm, limits, context) for leg in legs]
        reference: list[float] = []
        for name, options in option_sets(jerk).items():
            iterations, rel, failed, cpu = [], [], 0, []
            for k, (leg, start) in enumerate(zip(legs, starts, strict=True)):
                problem = build_bound_problem(leg, work, limits, jerk, OCP_NODES[jerk])
                c0 = time.process_time()
                try:
                    sol = solve_bound(
                        problem, [start_from(start, p) for p in WARM_PUSHES], options=options
                    )
                except Exception:  # noqa: BLE001 - a failed solve is counted, not raised
                    failed += 1
                    if not reference or len(reference) <= k:
                        reference.append(float("nan"))
                    continue
                cpu.append(time.process_time() - c0)
                iterations.append(sol.iterations)
                if len(reference) <= k:
                    reference.append(sol.duration_s)
                rel.append(sol.duration_s / reference[k] - 1.0)
            out["rows"].append(
                {
                    "method": method,
                    "options": name,
                    "failed": failed,
                    "iterations": sum(iterations),
                    "median_iterations": statistics.median(iterations),
                    "median_cpu_ms": 1e3 * statistics.median(cpu[1:] or cpu),
                    "rel_min": min(rel),
                    "rel_max": max(rel),
                }
            )
            print(out["rows"][-1], file=sys.stderr)
    return out


def render(res: dict) -> list[str]:
    lines = [
        HEADING,
        "",
        "`python benchmarks/bench_ocp_options.py --json docs/data/ocp_options.json` "
        f"({res['legs']} carrying legs, each solved from its warm start; iterations over all "
        "of them, and each leg's optimum relative to "
        "the reference options on the same leg; CPU time is noisy on a shared machine):",
        "",
        "| method | options | failed | iterations | vs reference | median iterations "
        "| median CPU [ms] | leg longer by |",
        "|---|---|---|---|---|---|---|---|",
    ]
    first: dict[str, int] = {}
    for r in res["rows"]:
        base = first.setdefault(r["method"], r["iterations"])
        lines.append(
            f"| {r['method']} | {r['options']} | {r['failed']} | {r['iterations']} | "
            f"{100.0 * (r['iterations'] / base - 1.0):+.0f} % | {r['median_iterations']:g} | "
            f"{r['median_cpu_ms']:.1f} | {r['rel_min']:.1e} … {r['rel_max']:.1e} |"
        )
    return [*lines, ""]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--step", type=int, default=3, help="every STEP-th carrying leg (default 3)")
    ap.add_argument("--json", metavar="FILE", help="write the results")
    ap.add_argument("--docs", metavar="FILE", help="rewrite the report's subsection")
    ap.add_argument("--from-json", metavar="FILE", help="render earlier results, run nothing")
    args = ap.parse_args(argv)
    if args.from_json:
        res = json.loads(Path(args.from_json).read_text(encoding="utf-8"))
    else:
        res = run(args.step)
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1) + "\n", encoding="utf-8")
    lines = render(res)
    print("\n".join(lines))
    if args.docs:
        splice(Path(args.docs), lines, HEADING)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
