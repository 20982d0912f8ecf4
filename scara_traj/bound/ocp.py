"""``ocp`` and ``ocp-jerk``: a leg timed by its minimum-time collocation problem.

The minimum-time bound of :mod:`scara_traj.bound` is the shortest motion of a leg over every
joint path; its collocated motion, turned into exact polynomial pieces and slowed down by a
fraction of a percent where torque or retention (enforced at the knots only) is exceeded
between knots, is a valid trajectory. These two methods export it:

1. the warm start: the leg timed by ``toppra`` (``ocp``, acceleration-limited) or ``ruckig``
   (``ocp-jerk``, jerk-limited), with the same :class:`~scara_traj.timing.TimingContext` (read
   from its leg store when that holds it, :func:`~scara_traj.timing.legs.timed_by`);
2. :func:`~scara_traj.bound.build_bound_problem` with :data:`OCP_NODES` intervals — the
   problem of the leg's shape, built once per process and reused with the leg's numbers as
   parameters — solved by :func:`~scara_traj.bound.solve_bound` from the warm start (a small
   barrier, bounds pushed in by 1e-8 then 1e-6; see :mod:`scara_traj.bound.solve`; with
   :func:`solver_options`);
3. :meth:`~scara_traj.bound.BoundSolution.trajectory`: the exact piecewise polynomials, one
   :class:`~scara_traj.trajectory.PolySegment` per phase (``rise``, ``transit``,
   ``descend``), validated densely by :func:`~scara_traj.validation.validate`; if invalid, slowed
   down uniformly by the exact factor that its dense samples and their continuous maxima need
   (:func:`exact_slow_down`); should that not validate, first by
   :func:`~scara_traj.bound.validate_solution` (the computed factor with its 0.999 safety
   margin), then bisected back up towards 1 while it still validates;
4. the fastest valid candidate among the collocated motion, the warm start and the family's
   stop-and-go (``seed`` / ``seed-scurve``, exact optimum of the pure vertical depart), renamed
   to the method. The stop-and-go leg is timed only when it could be the fastest: not when
   a candidate is already at most its floor (its pieces at full speed,
   :func:`~scara_traj.timing.baseline.stop_and_go_floor_s`): on 208 of the 231 legs of the
   reference ``bench`` for ``ocp`` (a carrying transit that retention slows down has a low
   floor), on all of them for ``ocp-jerk``.

So ``ocp`` is never slower than ``toppra`` on the same leg, nor ``ocp-jerk`` than ``ruckig``.
A solver failure falls back to the warm start; a leg whose warm start is infeasible is solved
from a smooth guess and from the stop-and-go timing, and is :class:`InfeasibleError` only if
that fails too. A leg takes a few tens of milliseconds of ipopt once its shape's problem is
built (docs/benchmarks.md, section (d)); :class:`~scara_traj.timing.LegCache` persists these
legs all the same (:mod:`scara_traj.timing.store`).
"""

from __future__ import annotations

from dataclasses import replace

from scara_traj.bound.build import build_bound_problem
from scara_traj.bound.result import validate_solution
from scara_traj.bound.solve import solve_bound, start_from, stop_and_go
from scara_traj.cell import Workcell
from scara_traj.errors import InfeasibleError, ScaraTrajError
from scara_traj.planner import Leg
from scara_traj.timing.baseline import stop_and_go_floor_s
from scara_traj.timing.common import leg_trajectory, slow_down_factor
from scara_traj.timing.context import TimingContext
from scara_traj.timing.legs import timed_by
from scara_traj.trajectory import Trajectory
from scara_traj.validation import RATE_HZ, LimitSet, validate, with_peaks

OCP_NODES = {False: 30, True: 40}
"""Collocation intervals over a leg, acceleration- and jerk-limited (the bound uses 60): half
the solve time, for a reference cycle 0.2–0.3 % above the 60-interval bound of its legs."""
SOLVER_OPTIONS: dict[str, object] = {
    "detect_simple_bounds": True,
    "ipopt.tol": 1e-6,
    "ipopt.constr_viol_tol": 1e-8,
    "ipopt.mu_superlinear_decrease_power": 1.9,
}
"""Over the bound's ipopt options, for both problems: the variable bounds (controls, knot
rates, phase durations) handed to ipopt as bounds rather than constraint rows (a smaller
system per iteration); a looser tolerance than the bound's 1e-9; and the barrier driven down
faster once it is small (μ ← μ^1.9 instead of μ^1.5). The motion is corrected to end exactly
at rest and validated densely anyway."""
FAMILY_OPTIONS: dict[bool, dict[str, object]] = {
    False: {"ipopt.constr_mult_init_max": 0.0},
    True: {},
}
"""Over :data:`SOLVER_OPTIONS`, by problem (jerk-limited or not). The acceleration-limited one
starts with zero constraint multipliers rather than ipopt's least-squares estimate (one
factorisation less, and fewer iterations from the warm start); the jerk-limited one needs more
iterations that way, so it keeps the estimate."""
BISECTION_STEPS = 8
"""Bisection steps on the slow-down factor between ``validate_solution``'s and 1 (when the
exact factor, :func:`exact_slow_down`, does not validate)."""
EXACT_MARGIN = 1.0 - 1e-9
"""The exact slow-down factor's margin: rounding, far inside the validator's tolerance."""
WARM_PUSHES = (1e-8, 1e-6)
"""ipopt's bound pushes of the warm-started attempts, in order."""


def time_leg_ocp(
    leg: Leg, work: Workcell, limits: LimitSet, context: TimingContext | None = None
) -> Trajectory:
    """Time a leg by its acceleration-limited minimum-time problem (``ocp``).

    Args:
        leg: The leg, rest to rest.
        work: Robot and cell.
        limits: Limits at the chosen speed and payload.
        context: Reused across legs (toppra's Pinocchio models for the warm start).

    Returns:
        A densely validated trajectory of method ``ocp``, never longer than the leg's
        ``toppra`` and ``seed`` timings.

    Raises:
        InfeasibleError: when no valid timing exists under these limits.
    """
    return _time_leg(leg, work, limits, context, "ocp", jerk=False, warm="toppra", base="seed")


def time_leg_ocp_jerk(
    leg: Leg, work: Workcell, limits: LimitSet, context: TimingContext | None = None
) -> Trajectory:
    """Time a leg by its jerk-limited minimum-time problem (``ocp-jerk``).

    Returns:
        A densely validated, jerk-limited trajectory of method ``ocp-jerk``, never longer
        than the leg's ``ruckig`` and ``seed-scurve`` timings.

    Raises:
        InfeasibleError: when no valid timing exists under these limits.
    """
    return _time_leg(
        leg, work, limits, context, "ocp-jerk", jerk=True, warm="ruckig", base="seed-scurve"
    )


def _time_leg(
    leg: Leg,
    work: Workcell,
    limits: LimitSet,
    context: TimingContext | None,
    name: str,
    *,
    jerk: bool,
    warm: str,
    base: str,
) -> Trajectory:
    if context is None:
        context = TimingContext(work.robot)
    candidates: list[Trajectory] = []
    first_error: InfeasibleError | None = None

    def add(method: str) -> None:
        nonlocal first_error
        try:
            candidates.append(timed_by(method, leg, work, limits, context))
        except InfeasibleError as err:
            first_error = first_error or err

    add(warm)
    if not candidates:
        add(base)  # the stop-and-go timing is the start instead
    solved = collocated(leg, work, limits, jerk, name, candidates[0] if candidates else None)
    if solved is not None:
        candidates.insert(0, solved)
    timed = {t.method for t in candidates}
    if base not in timed and not (
        candidates
        and min(t.duration_s for t in candidates)
        <= stop_and_go_floor_s(leg, work, limits, scurve=jerk)
    ):
        add(base)  # it may be the fastest (a pure vertical leg): time it
    if not candidates:
        raise first_error or InfeasibleError(f"{name}: {leg.label} has no valid timing")
    best = min(candidates, key=lambda t: t.duration_s)  # the first of equals: the collocated
    return best if best.method == name else replace(best, method=name)


def solver_options(jerk: bool) -> dict[str, object]:
    """ipopt's options of the acceleration-limited (``jerk`` False) or jerk-limited problem:
    :data:`SOLVER_OPTIONS` with :data:`FAMILY_OPTIONS` over them. From the warm start, 32 %
    (acceleration-limited) and 16 % (jerk-limited) fewer iterations than with a tolerance of
    1e-7 and ipopt's own barrier decrease and multipliers, for optima 1e-5 to 4e-5 relative
    longer
    (``benchmarks/bench_ocp_options.py``, docs/benchmarks.md (d))."""
    return {**SOLVER_OPTIONS, **FAMILY_OPTIONS[jerk]}


def collocated(
    leg: Leg,
    work: Workcell,
    limits: LimitSet,
    jerk: bool,
    name: str,
    start: Trajectory | None,
    n: int | None = None,
) -> Trajectory | None:
    """The leg's collocated minimum-time motion, densely valid, or None if ipopt fails.

    Args:
        leg: The leg.
        work: Robot and cell.
        limits: Limits at the chosen speed and payload.
        jerk: The jerk-limited problem (cubic pieces) instead of the acceleration-limited one.
        name: The trajectory's method name.
        start: A timed trajectory of the leg to warm-start from; None: a smooth straight
            joint-space guess, then the stop-and-go timing.
        n: Collocation intervals over the leg (default :data:`OCP_NODES` of its family).
    """
    try:
        problem = build_bound_problem(leg, work, limits, jerk, n or OCP_NODES[jerk])
        if start is not None:
            restarts = [start_from(start, push) for push in WARM_PUSHES]
        else:
            restarts = [start_from(None, WARM_PUSHES[-1]), stop_and_go(WARM_PUSHES[-1])]
        solution = solve_bound(problem, restarts, options=solver_options(jerk))
        raw = solution.trajectory(name)
        if validate(raw, work, limits).ok:
            return raw
        exact = exact_slow_down(leg, raw, work, limits, name, jerk)
        if exact is not None:
            return exact
        result = validate_solution(solution, method=name)
    except (ScaraTrajError, RuntimeError, ValueError, ArithmeticError):
        return None  # ipopt failed or its motion could not be made valid: the warm start
    if not result.valid:
        return None
    return _least_slow_down(leg, raw, result.trajectory, work, limits, name, jerk)


def exact_slow_down(
    leg: Leg, raw: Trajectory, work: Workcell, limits: LimitSet, name: str, jerk: bool
) -> Trajectory | None:
    """``raw`` slowed down uniformly by the exact factor that brings its dense samples and
    their continuous maxima inside every rate, torque and retention limit
    (:func:`~scara_traj.timing.common.slow_down_factor` with margin :data:`EXACT_MARGIN`),
    if that validates; else None.

    One validation instead of the bisection's eight: where the collocated motion exceeds
    torque or retention between its knots, the uniform slow-down scales each of them by a
    known power of the factor.
    """
    samples = with_peaks(raw, raw.dense_samples(RATE_HZ), work, limits)
    try:
        lam = slow_down_factor(work, limits, samples, jerk, margin=EXACT_MARGIN)
    except InfeasibleError:
        return None
    if lam >= 1.0:
        return None
    kinds = [i.kind for i in raw.info]
    traj = leg_trajectory(leg, [s.time_scaled(lam) for s in raw.segments], kinds, name, jerk)
    return traj if validate(traj, work, limits).ok else None


def _least_slow_down(
    leg: Leg,
    raw: Trajectory,
    slowed: Trajectory,
    work: Workcell,
    limits: LimitSet,
    name: str,
    jerk: bool,
) -> Trajectory:
    """Bisect the time-scaling factor between that of ``slowed`` (valid) and 1 (``raw``,
    invalid): the fastest uniform slow-down of ``raw`` found valid."""
    kinds = [i.kind for i in raw.info]
    lo, hi = raw.duration_s / slowed.duration_s, 1.0
    best = slowed
    for _ in range(BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        traj = leg_trajectory(leg, [s.time_scaled(mid) for s in raw.segments], kinds, name, jerk)
        if validate(traj, work, limits).ok:
            lo, best = mid, traj
        else:
            hi = mid
    return best


__all__ = [
    "BISECTION_STEPS",
    "EXACT_MARGIN",
    "FAMILY_OPTIONS",
    "OCP_NODES",
    "SOLVER_OPTIONS",
    "WARM_PUSHES",
    "collocated",
    "exact_slow_down",
    "solver_options",
    "time_leg_ocp",
    "time_leg_ocp_jerk",
]
