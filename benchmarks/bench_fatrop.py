"""fatrop against ipopt on ``ocp``'s problem: is CasADi's structure-exploiting solver faster?

    python benchmarks/bench_fatrop.py [--legs 12] [--json FILE]

``ocp``'s collocation problem (:mod:`scara_traj.bound`) has global phase durations, which
fatrop's structure detection cannot take. Here the same problem is written stage by stage, as
fatrop needs it: the state of stage k is (q, q̇ / q̇_max, the phase durations), the durations
carried from stage to stage by the gap-closing constraint ``x[k+1] == F(x[k], u[k])``; every
constraint of a stage is written in (x[k], u[k]) (the end of an interval through F), and the
objective is a sum of stage costs. Every carrying leg of the first ``--legs`` (slot, circle)
jobs is solved three ways from the same ``toppra`` warm start, after one solve that builds
each solver: the production problem by ipopt (:func:`~scara_traj.bound.solve_bound` with
``ocp``'s options), the stage-wise problem by ipopt, and by fatrop. Printed: the median solve
time [ms] (process CPU time, which a shared machine inflates less than wall time), the median
iterations, and the worst relative difference of the optimum from the production one.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
from bench_moves import bundled_work, carrying_legs  # noqa: E402

from scara_traj.bound.build import build_bound_problem  # noqa: E402
from scara_traj.bound.ocp import OCP_NODES, WARM_PUSHES, solver_options  # noqa: E402
from scara_traj.bound.problem import DEFAULT_REGULARISATION, MIN_PHASE_S, MOVING  # noqa: E402
from scara_traj.bound.solve import solve_bound, start_from  # noqa: E402
from scara_traj.dynamics import closed_form_torques  # noqa: E402
from scara_traj.kinematics import forward_xy, tool_xy_acceleration  # noqa: E402
from scara_traj.timing import TimingContext, time_leg  # noqa: E402
from scara_traj.validation import limit_set  # noqa: E402

TOL = 1e-7
"""Both solvers' tolerance (``ocp``'s ipopt tolerance)."""


def stagewise(p) -> tuple[ca.Opti, list, list]:
    """The acceleration-limited problem of ``p`` (a BoundProblem) written stage by stage."""
    d, nodes, kinds = p.data, p.nodes, p.leg.kinds
    k_total, phases, phase_of = sum(nodes), len(nodes), d.phase_of
    opti = ca.Opti()
    xs, us = [], []
    for k in range(k_total + 1):  # the variables in stage order: x0, u0, x1, u1, ...
        xs.append(opti.variable(2 * MOVING + phases))
        if k < k_total:
            us.append(opti.variable(MOVING))
    vmax, amax, effort = ca.DM(d.velocity), ca.DM(d.control), ca.DM(d.effort)
    j4, geo, robot = float(d.q_start[3]), p.work.robot.geometry, p.work.robot

    def full(q, v, a):
        return ca.vertcat(q, j4), ca.vertcat(v, 0), ca.vertcat(a, 0)

    per = np.asarray(nodes, dtype=float)
    lo, hi = ca.DM(d.position_min), ca.DM(d.position_max)
    cost = 0
    for k in range(k_total):
        x, u = xs[k], us[k]
        q, vs, t = x[:MOVING], x[MOVING : 2 * MOVING], x[2 * MOVING :]
        ph = int(phase_of[k])
        h = t[ph] / per[ph]
        v, a = vs * vmax, u * amax
        q1, v1 = q + h * v + h * h * a / 2, v + h * a
        opti.subject_to(xs[k + 1] == ca.vertcat(q1, v1 / vmax, t))  # gap closing first
        if k == 0:
            opti.subject_to(q == ca.DM(d.q_start[:MOVING]))
            opti.subject_to(vs == 0)
            opti.subject_to(t >= MIN_PHASE_S)
            cost += ca.sum1(t)
        opti.subject_to(opti.bounded(-1, u, 1))
        opti.subject_to(opti.bounded(-1, vs, 1))
        ctrl = q + h * v / 2
        opti.subject_to(opti.bounded(lo, q, hi))
        opti.subject_to(opti.bounded(lo, ctrl, hi))
        kind = kinds[ph]
        if kind == "transit":
            if not (k == 0 and kinds[0] == "transit"):
                opti.subject_to(q[2] <= d.j3_clear_m)
            if not (k == k_total - 1 and kinds[-1] == "transit"):
                opti.subject_to(ctrl[2] <= d.j3_clear_m)
        else:
            if kind == "descend" and k > 0 and kinds[int(phase_of[k - 1])] == "transit":
                opti.subject_to(q[2] <= d.j3_clear_m)  # the transit's last knot
            c = d.xy_src_m if kind == "rise" else d.xy_dst_m
            for pt in (q, ctrl, q1):
                xy = forward_xy(geo, pt[0], pt[1])
                opti.subject_to(((xy[0] - c[0]) ** 2 + (xy[1] - c[1]) ** 2) / d.drift2_m2 <= 1)
        for qq, vv in ((q, v), (q1, v1)):
            tau = closed_form_torques(robot, *full(qq, vv, a), d.payload_kg)
            opti.subject_to(opti.bounded(-1, tau / effort, 1))
            if p.leg.carrying:
                ax, ay = tool_xy_acceleration(geo, *full(qq, vv, a))
                opti.subject_to((ax * ax + ay * ay) / d.retention2_m2_s4 <= 1)
        cost += ca.sum1(t) * DEFAULT_REGULARISATION * ca.sumsqr(u) / (MOVING * k_total)
    opti.subject_to(xs[-1][:MOVING] == ca.DM(d.q_end[:MOVING]))
    opti.subject_to(xs[-1][MOVING : 2 * MOVING] == 0)
    opti.minimize(cost)
    return opti, xs, us


def start(opti, xs, us, warm, d) -> None:
    phases = np.maximum(warm.phase_s, 2 * MIN_PHASE_S)
    for k, x in enumerate(xs):
        vs = np.clip(warm.qd[k, :MOVING] / d.velocity, -1, 1)
        opti.set_initial(x, np.concatenate([warm.q[k, :MOVING], vs, phases]))
    for k, u in enumerate(us):
        opti.set_initial(u, warm.u[k, :MOVING] / d.control)


SOLVERS = {
    "ipopt": (
        "ipopt",
        {
            "expand": True,
            "print_time": False,
            "detect_simple_bounds": True,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.tol": TOL,
            "ipopt.mu_init": 1e-4,
            "ipopt.bound_push": 1e-8,
            "ipopt.bound_frac": 1e-8,
        },
    ),
    "fatrop": (
        "fatrop",
        {
            "expand": True,
            "print_time": False,
            "structure_detection": "auto",
            "fatrop": {
                "print_level": 0,
                "tol": TOL,
                "mu_init": 1e-4,
                "bound_push": 1e-8,
                "bound_frac": 1e-8,
                "max_iter": 300,
            },
        },
    ),
}


def _timed(opti, xs, us, warm, d) -> tuple[float, float, int]:
    start(opti, xs, us, warm, d)
    c0 = time.process_time()
    sol = opti.solve()
    cpu = time.process_time() - c0
    return float(ca.sum1(sol.value(xs[0])[2 * MOVING :])), cpu, int(sol.stats()["iter_count"])


def run(n_legs: int) -> dict:
    work = bundled_work()
    limits = limit_set(work)
    context = TimingContext(work.robot)
    rows: dict[str, dict[str, list]] = {
        k: {"cpu_s": [], "iterations": [], "rel_diff": [], "failed": []}
        for k in ("production ipopt", "stage-wise ipopt", "stage-wise fatrop")
    }
    for leg in carrying_legs(work)[:n_legs]:
        warm_traj = time_leg(leg, work, "toppra", limits, context)
        p = build_bound_problem(leg, work, limits, False, OCP_NODES[False])
        restarts = [start_from(warm_traj, push) for push in WARM_PUSHES]
        solve_bound(p, restarts, options=solver_options(False))  # builds its solver
        c0 = time.process_time()
        ref = solve_bound(p, restarts, options=solver_options(False))
        r = rows["production ipopt"]
        r["cpu_s"].append(time.process_time() - c0)
        r["iterations"].append(ref.iterations)
        r["rel_diff"].append(0.0)
        warm = p.warm_start(warm_traj, 1e-8)
        for name, (plugin, options) in SOLVERS.items():
            opti, xs, us = stagewise(p)
            opti.solver(plugin, options)
            r = rows[f"stage-wise {name}"]
            try:
                _timed(opti, xs, us, warm, p.data)  # builds it
                t, cpu, it = _timed(opti, xs, us, warm, p.data)
            except RuntimeError:
                r["failed"].append(leg.label)
                continue
            r["cpu_s"].append(cpu)
            r["iterations"].append(it)
            r["rel_diff"].append(abs(t / ref.duration_s - 1))
    return {"legs": n_legs, "rows": rows, "fatrop": ca.__version__}


def render(res: dict) -> list[str]:
    lines = [
        f"`python benchmarks/bench_fatrop.py --legs {res['legs']}` (CasADi {res['fatrop']}): "
        "the `ocp` problem of the first carrying legs solved from the same `toppra` warm start, "
        "the median over the legs:",
        "",
        "| problem, solver | solved | median CPU [ms] | median iterations | "
        "worst optimum difference |",
        "|---|---|---|---|---|",
    ]
    for name, r in res["rows"].items():
        ok = len(r["cpu_s"])
        med = 1e3 * statistics.median(r["cpu_s"]) if ok else float("nan")
        its = statistics.median(r["iterations"]) if ok else float("nan")
        diff = max(r["rel_diff"]) if ok else float("nan")
        lines.append(
            f"| {name} | {ok}/{ok + len(r['failed'])} | {med:.1f} | {its:.0f} | {diff:.1e} |"
        )
    return lines


HEADING = "### fatrop or ipopt (`benchmarks/bench_fatrop.py`)"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--legs", type=int, default=12)
    ap.add_argument("--json", metavar="FILE", help="write the results")
    ap.add_argument("--from-json", metavar="FILE", help="render earlier results, run nothing")
    ap.add_argument("--docs", metavar="FILE", help="rewrite the report's subsection")
    args = ap.parse_args(argv)
    if args.from_json:
        with open(args.from_json, encoding="utf-8") as f:
            res = json.load(f)
    else:
        res = run(args.legs)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(res, f, indent=1)
    lines = render(res)
    print("\n".join(lines))
    if args.docs:
        from bench_speed import splice

        splice(Path(args.docs), [HEADING, "", *lines, "", *conclusion(res), ""], HEADING)
    return 0


def conclusion(res: dict) -> list[str]:
    """What the table says, from its numbers."""
    prod, fat = res["rows"]["production ipopt"], res["rows"]["stage-wise fatrop"]
    n = len(fat["cpu_s"]) + len(fat["failed"])
    if not fat["cpu_s"]:
        return [f"fatrop converged on none of the {n} legs; `ocp` keeps ipopt."]
    ratio = statistics.median(prod["cpu_s"]) / statistics.median(fat["cpu_s"])
    if abs(ratio - 1.0) < 0.1:
        faster = f"about as fast ({100 * (ratio - 1):+.0f} %) as"
    else:
        faster = f"{ratio:.1f} × faster than" if ratio >= 1 else f"{1 / ratio:.1f} × slower than"
    if not fat["failed"]:
        return [f"fatrop converged on every leg, {faster} `ocp`'s ipopt (median)."]
    return [
        f"Where it converges fatrop is {faster} `ocp`'s ipopt (median), but it stopped "
        f"short of the tolerance on {len(fat['failed'])} of the {n} legs, where ipopt converged "
        "on every one (a fallback would pay both there); `ocp` keeps ipopt."
    ]


if __name__ == "__main__":
    raise SystemExit(main())
