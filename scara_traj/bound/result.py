"""The bound of a leg and of a move: build, solve, turn into a trajectory and validate.

:func:`minimum_time_bound` is :func:`~scara_traj.bound.problem.build_bound_problem`, then
:func:`~scara_traj.bound.solve.solve_bound` with the default restarts, then
:func:`validate_solution`, which validates the collocated motion densely and slows it down
uniformly (by the least amount) when torque or retention, enforced at the knots only, is
exceeded between them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from scara_traj.bound.build import build_bound_problem
from scara_traj.bound.problem import DEFAULT_NODES, DEFAULT_REGULARISATION
from scara_traj.bound.solve import DEFAULT_MAX_ITER, BoundSolution, default_restarts, solve_bound
from scara_traj.cell import Workcell
from scara_traj.errors import InfeasibleError, InvalidMoveError
from scara_traj.planner import Leg, Station, make_leg, station_of
from scara_traj.timing.common import fit_and_validate
from scara_traj.trajectory import Trajectory
from scara_traj.validation import LimitSet, validate

RATE_RULES = ("velocity", "acceleration", "jerk", "torque", "retention")
"""Validation rules whose value/bound ratio :attr:`BoundResult.worst_ratio` reports."""


@dataclass(frozen=True)
class BoundResult:
    """The minimum-time bound of one leg.

    Attributes:
        duration_s: T_raw, the optimal duration of the collocation problem [s] — the bound.
        valid: Whether :attr:`trajectory` passed dense validation.
        trajectory: The collocated motion, slowed down uniformly (by the least amount) when
            the raw one exceeds a torque or retention limit between knots; the raw motion if
            even that fails (then ``valid`` is False).
        solve_s: Wall time of the ipopt solve [s] (building the problem excluded).
        status: ipopt's return status (``Solve_Succeeded`` …).
        jerk: Whether this is the jerk-limited bound.
        duration_valid_s: T_valid, the duration of :attr:`trajectory` [s] (≥ T_raw).
        raw_valid: Whether the raw collocated motion passes validation unchanged.
        worst_ratio: Largest value/bound ratio of the raw motion over every velocity,
            acceleration, (jerk,) torque and retention bound, densely sampled (1.0 = at the
            bound; above 1 + 1e-6 it was slowed down).
        phase_s: Duration of each phase of the raw motion [s], in ``leg.kinds`` order.
        nodes: Number of collocation intervals per phase.
        iterations: ipopt iterations (over both starts when the first one failed).
        build_s: Wall time spent building the problem and the initial guess [s].
    """

    duration_s: float
    valid: bool
    trajectory: Trajectory
    solve_s: float
    status: str
    jerk: bool
    duration_valid_s: float
    raw_valid: bool
    worst_ratio: float
    phase_s: tuple[float, ...]
    nodes: tuple[int, ...]
    iterations: int = 0
    build_s: float = 0.0

    @property
    def duration_raw_s(self) -> float:
        """T_raw, the same as :attr:`duration_s` [s]."""
        return self.duration_s

    @property
    def margin(self) -> float:
        """Relative slow-down needed for validity, T_valid / T_raw − 1."""
        return self.duration_valid_s / self.duration_s - 1.0


@dataclass(frozen=True)
class MoveBound:
    """The bound of a whole move: magnet on (dwell), the carrying leg, magnet off (dwell).

    Attributes:
        leg: The bound of the carrying leg.
        dwell_s: One magnet dwell [s].
    """

    leg: BoundResult
    dwell_s: float

    @property
    def move_s(self) -> float:
        """dwell + T_raw + dwell [s], comparable with ``benchmarks/bench_moves.py``."""
        return 2.0 * self.dwell_s + self.leg.duration_s

    @property
    def move_valid_s(self) -> float:
        """dwell + T_valid + dwell [s]."""
        return 2.0 * self.dwell_s + self.leg.duration_valid_s


def validate_solution(
    solution: BoundSolution, build_s: float = 0.0, method: str = "bound"
) -> BoundResult:
    """Validate the solution's motion; slow it down uniformly if a rate limit is exceeded.

    Args:
        solution: From :func:`~scara_traj.bound.solve.solve_bound`.
        build_s: Wall time spent building the problem and its warm starts [s] (reported).
        method: The trajectory's method name.
    """
    p = solution.problem
    raw = solution.trajectory(method)
    report = validate(raw, p.work, p.limits)
    worst = max(
        (r.ratio for key, r in report.ratios.items() if key.split()[0] in RATE_RULES),
        default=0.0,
    )
    traj, valid = raw, report.ok
    if not report.ok:
        try:
            kinds = [i.kind for i in raw.info]
            traj, _ = fit_and_validate(p.leg, raw.segments, kinds, p.work, p.limits, method, p.jerk)
            valid = True
        except InfeasibleError:
            traj, valid = raw, False
    return BoundResult(
        duration_s=raw.duration_s,
        valid=valid,
        trajectory=traj,
        solve_s=solution.solve_s,
        status=solution.status,
        jerk=p.jerk,
        duration_valid_s=traj.duration_s if valid else math.inf,
        raw_valid=report.ok,
        worst_ratio=float(worst),
        phase_s=tuple(float(t) for t in solution.phase_s),
        nodes=p.nodes,
        iterations=solution.iterations,
        build_s=build_s,
    )


def minimum_time_bound(
    leg: Leg,
    work: Workcell,
    limits: LimitSet,
    jerk: bool = False,
    n: int = DEFAULT_NODES,
    initial: Trajectory | None = None,
    max_iter: int = DEFAULT_MAX_ITER,
    regularisation: float = DEFAULT_REGULARISATION,
) -> BoundResult:
    """The shortest time of ``leg`` over all paths, by direct collocation (see
    :mod:`scara_traj.bound`).

    Args:
        leg: A rest-to-rest leg from :func:`~scara_traj.planner.make_leg` (the carrying leg of
            a job, an empty leg, a depart).
        work: Robot and cell.
        limits: Limits at the chosen speed and payload (the payload counts while carrying).
        jerk: The jerk-limited bound (compare with ``seed-scurve`` and ``ruckig``) instead of
            the acceleration-limited one (compare with ``seed`` and ``toppra``).
        n: Collocation intervals over the whole leg (≥ 12), split over its phases.
        initial: A timed trajectory of the same leg to start from (default: its ``ruckig``
            timing, resampled onto the knots).
        max_iter: ipopt iteration limit (a warm start gets at most ``WARM_MAX_ITER``).
        regularisation: Weight of the relative control penalty that breaks ties between
            equally fast motions (0 for none); T_raw is at most this fraction above the
            unpenalised optimum.

    Returns:
        The bound, its validated trajectory and the solver's statistics.

    Raises:
        InvalidMoveError: for ``n`` < 12, a negative ``regularisation`` or ``max_iter`` < 1.
        InfeasibleError: when ipopt finds no solution (``from`` the CasADi error).
    """
    t_build = time.perf_counter()
    problem = build_bound_problem(leg, work, limits, jerk, n, regularisation)
    restarts = default_restarts(problem, initial)
    build_s = time.perf_counter() - t_build
    return validate_solution(solve_bound(problem, restarts, max_iter), build_s)


def carry_leg(work: Workcell, pick: str | Station, place: str | Station) -> Leg:
    """The carrying leg of a job: from the pick (down, at rest) to the place (down, at rest).

    Raises:
        InvalidMoveError: for an unknown location, or the same location twice.
    """
    src = station_of(work, pick) if isinstance(pick, str) else pick
    dst = station_of(work, place) if isinstance(place, str) else place
    if src.name == dst.name:
        raise InvalidMoveError(f"a job picks and places at the same location {src.name}")
    return make_leg(src, dst, src_down=True, dst_down=True, carrying=True)


def move_time_bound(
    pick: str | Station,
    place: str | Station,
    work: Workcell,
    limits: LimitSet,
    jerk: bool = False,
    n: int = DEFAULT_NODES,
    initial: Trajectory | None = None,
) -> MoveBound:
    """The bound of a whole move ``pick → place``: dwell_on + carrying leg + dwell_off.

    Comparable with the per-move times of ``benchmarks/bench_moves.py``.

    Raises:
        InvalidMoveError: for an unknown location or a move that does not move.
        InfeasibleError: when ipopt finds no solution.
    """
    leg = carry_leg(work, pick, place)
    return MoveBound(
        minimum_time_bound(leg, work, limits, jerk=jerk, n=n, initial=initial), work.cell.dwell_s
    )


__all__ = [
    "RATE_RULES",
    "BoundResult",
    "MoveBound",
    "carry_leg",
    "validate_solution",
    "minimum_time_bound",
    "move_time_bound",
]
