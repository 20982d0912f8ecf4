"""A lower bound on the duration of a move: minimum time over all paths (issue 7).

For one rest-to-rest :class:`~scara_traj.planner.Leg` (typically the carrying leg of a job:
pick at rest → place at rest), :func:`minimum_time_bound` solves a direct-collocation optimal
control problem in CasADi (``casadi.Opti`` with ipopt): the shortest time over *every* joint
path, not along one geometric path as the timing methods do.

The horizon is split into the leg's phases, each with its own duration variable and node
count — which models the vertical rule of SPEC §2 exactly:

* ``rise``: from the pick height up to clearance height, the tool's x/y within
  ``vertical_drift_m`` of the source (J1 and J2 may start moving inside that circle);
* ``transit``: anything inside the limits with the tool at or above clearance height
  (J3 ≤ J3_clear), which also keeps a carried pawn above every other pawn;
* ``descend``: from clearance height down to the place, x/y within the drift radius of it.

J4 stays still (pawns are round; moving it could only act as a reaction wheel of the quill's
and tool's spin inertia, about 1e-4 kg·m², on J1 — negligible). On each of the N intervals the
control is constant: the joint acceleration for the acceleration-limited bound (states q, q̇;
quadratic pieces) or the joint jerk for the jerk-limited bound (states q, q̇, q̈; cubic pieces),
integrated exactly between knots. Constraints:

* rest at ``waypoints[0]`` and ``waypoints[-1]`` (and zero acceleration there when jerk-limited);
* acceleration (and jerk) limits on the controls, velocity limits at the knots — exact for
  piecewise-linear velocities, and on the Bernstein control points of the quadratic velocity
  pieces of the jerk-limited bound (the convex-hull property makes that sufficient);
* joint ranges, "not below the pick height" and, in the transit, J3 ≤ J3_clear on the Bernstein
  control points of the position pieces (sufficient between knots too); in rise and descent the
  drift circle at the knots and at the control points mapped through the forward kinematics
  (sufficient to within the curvature of the map over 0.5 mm, about 1e-9 m);
* torques from :func:`~scara_traj.dynamics.closed_form_torques` (payload while carrying) and,
  while carrying, the payload-retention bound ``ẍ² + ÿ² ≤ a_max²`` at both ends of every
  interval (acceleration-limited) or at every knot (jerk-limited).

Torque and retention are enforced at the knots only, so between knots they can be exceeded
slightly. The result therefore reports both durations: ``duration_s`` (T_raw, the optimum of
the collocation problem — the bound) and ``duration_valid_s`` (T_valid, the same motion slowed
down uniformly until it passes :func:`~scara_traj.validate.validate`), with the worst
value/bound ratio of the raw motion. The collocated solution is turned into exact piecewise
polynomials (:class:`~scara_traj.trajectory.PolySegment`, after a least-norm correction of the
controls of the order of ipopt's tolerance so that the pieces end exactly at rest on the
target) and wrapped by :func:`~scara_traj.timing.common.leg_trajectory` as method ``bound``.

T_raw is a bound up to its discretisation: it is the optimum over piecewise-constant controls
on a uniform grid per phase, with torque and retention checked at the knots, and converges to
the continuous minimum time as N grows. On a carrying leg T_60 and T_120 differ by about 0.1 %
(jerk-limited; 0.05 % acceleration-limited); on a pure vertical depart, where the 1-D S-curve
of ruckig is exactly time-optimal, T_60 exceeds it by 1e-5 s because the grid cannot place the
jerk switches exactly. A tiny control penalty that breaks ties between equally fast motions
can raise T_raw by at most ``regularisation`` (1e-4 relative). The timing methods stay at
least 2 % above the bound on every carrying leg benchmarked (``docs/benchmarks.md``).

ipopt starts from a timed trajectory of the same leg (``ruckig`` by default, resampled onto
the knots) with a small barrier parameter (twice, with two bound pushes, up to 150 iterations each);
should that fail, it retries with its default start, then from the stop-and-go timing, before
raising
:class:`~scara_traj.errors.InfeasibleError`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from scara_traj.cell import Workcell
from scara_traj.dynamics import closed_form_torques
from scara_traj.errors import InfeasibleError, InvalidMoveError
from scara_traj.kinematics import forward_xy, tool_xy_acceleration
from scara_traj.planner import Leg, Place, make_leg, place_of
from scara_traj.timing import time_leg
from scara_traj.trajectory import DOF, PolySegment, Trajectory
from scara_traj.validate import LimitSet, validate

DEFAULT_NODES = 60
"""Default number of collocation intervals over the whole leg."""
CLEAR_MARGIN_M = 1e-7
"""The transit keeps J3 this far above the clearance height [m] (validation resolves 1e-9)."""
DRIFT_MARGIN = 1e-5
"""Rise and descent keep the drift this fraction inside ``vertical_drift_m``."""
MIN_PHASE_S = 1e-4
"""Lower bound on each phase duration [s]."""
WARM_MAX_ITER = 150
"""Iterations allowed to each warm start before the next start is tried."""
MAX_CPU_S = 60.0
"""CPU time allowed to each ipopt attempt [s]."""
MOVING = 3
"""Joints that move: J1, J2, J3 (J4 stays still)."""
_RATE_RULES = ("velocity", "acceleration", "jerk", "torque", "retention")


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


# --------------------------------------------------------------------------------------------
# Exact integration of piecewise-constant controls


def _propagate(x0: np.ndarray, u: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """Knot states of one joint from ``x0`` under constant controls per interval.

    Args:
        x0: (q, q̇) or (q, q̇, q̈) at the start.
        u: Control per interval (acceleration, or jerk when ``len(x0) == 3``), shape (K,).
        dt: Interval durations [s], shape (K,).

    Returns:
        Shape (K + 1, len(x0)).
    """
    out = np.empty((len(u) + 1, len(x0)))
    out[0] = x0
    for k, (c, h) in enumerate(zip(u, dt, strict=True)):
        x = out[k]
        if len(x0) == 2:
            out[k + 1] = (x[0] + h * x[1] + 0.5 * c * h * h, x[1] + c * h)
        else:
            out[k + 1] = (
                x[0] + h * (x[1] + h * (x[2] / 2 + h * c / 6)),
                x[1] + h * (x[2] + h * c / 2),
                x[2] + c * h,
            )
    return out


def _end_map(dt: np.ndarray, order: int) -> np.ndarray:
    """Effect of a unit control on each interval on the end state, shape (order, K)."""
    r = np.concatenate([np.cumsum(dt[::-1])[::-1][1:], [0.0]])  # time left after each
    if order == 2:
        return np.vstack([dt * (dt / 2 + r), dt])
    return np.vstack(
        [dt**3 / 6 + dt**2 / 2 * r + dt * r * r / 2, dt**2 / 2 + dt * r, dt],
    )


def _corrected_controls(
    x0: np.ndarray, x1: np.ndarray, u: np.ndarray, dt: np.ndarray, free: np.ndarray
) -> np.ndarray:
    """Least-norm change of the free controls so that the motion ends exactly at ``x1``."""
    end = _propagate(x0, u, dt)[-1]
    if not np.any(free):
        return u
    b = _end_map(dt, len(x0))[:, free]
    delta = np.linalg.lstsq(b, x1 - end, rcond=None)[0]
    out = np.array(u, dtype=float)
    out[free] += delta
    return out


# --------------------------------------------------------------------------------------------
# The optimal control problem


def _phase_nodes(kinds: tuple[str, ...], n: int) -> tuple[int, ...]:
    """Intervals per phase: rise and descent a sixth each (at least 3), the rest to transit."""
    if "transit" not in kinds:
        per = max(3, n // len(kinds))
        return tuple(per for _ in kinds)
    side = max(3, round(n / 6))
    rest = max(6, n - side * (len(kinds) - 1))
    return tuple(rest if k == "transit" else side for k in kinds)


def _guess(
    leg: Leg, work: Workcell, limits: LimitSet, jerk: bool, initial: Trajectory | None
) -> Trajectory | None:
    """A timed trajectory of the same leg to start from (ruckig), or None."""
    if initial is not None:
        return initial
    for method in ("ruckig", "seed-scurve" if jerk else "seed"):
        try:
            return time_leg(leg, work, method, limits)
        except InfeasibleError:
            continue
    return None


def _phase_split(traj: Trajectory, leg: Leg) -> list[float]:
    """Phase boundary times of a timed leg: first and last time at clearance height [s]."""
    t = np.linspace(0.0, traj.duration_s, 2001)
    j3 = traj.sample(t).q[:, 2]
    clear = leg.waypoints[1][2] if leg.src_down else leg.waypoints[0][2]
    up = np.flatnonzero(j3 <= clear + 1e-9)
    times = [0.0]
    if "rise" in leg.kinds and "transit" in leg.kinds:
        times.append(float(t[up[0]]) if len(up) else traj.duration_s / 6)
    if "descend" in leg.kinds and "transit" in leg.kinds:
        times.append(float(t[up[-1]]) if len(up) else traj.duration_s * 5 / 6)
    if "transit" not in leg.kinds:
        times.extend(traj.duration_s * (i + 1) / len(leg.kinds) for i in range(len(leg.kinds) - 1))
    times.append(traj.duration_s)
    # keep every phase a little positive
    for i in range(1, len(times)):
        times[i] = max(times[i], times[i - 1] + 2 * MIN_PHASE_S)
    return times


def _guess_arrays(
    leg: Leg, guess: Trajectory | None, nodes: tuple[int, ...], jerk: bool, limits: LimitSet
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(phase durations, q, q̇, q̈ at the knots, control per interval) from the guess."""
    if guess is None:
        total = 0.5
        bounds = np.linspace(0.0, total, len(nodes) + 1)
    else:
        bounds = np.array(_phase_split(guess, leg))
    t = np.concatenate(
        [np.linspace(bounds[i], bounds[i + 1], nodes[i] + 1)[:-1] for i in range(len(nodes))]
        + [[bounds[-1]]]
    )
    if guess is None:
        s = t / t[-1]
        h = 3 * s * s - 2 * s**3
        w = leg.waypoints
        q = w[0] + np.outer(h, w[-1] - w[0])
        qd = np.gradient(q, t, axis=0)
        qdd = np.gradient(qd, t, axis=0)
    else:
        smp = guess.sample(t)
        q, qd, qdd = smp.q, smp.qd, smp.qdd
    dt = np.diff(t)
    if jerk:
        u = np.diff(qdd, axis=0) / dt[:, None]
        u = np.clip(u, -limits.joints.jerk, limits.joints.jerk)
    else:
        u = np.diff(qd, axis=0) / dt[:, None]
        u = np.clip(u, -limits.joints.acceleration, limits.joints.acceleration)
    return np.diff(bounds), q, qd, qdd, u


def _ipopt_options(max_iter: int, push: float | None) -> dict:
    """ipopt's options; a warm start (``push`` given) begins close to the initial guess."""
    opts = {
        "expand": True,
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": max_iter,
        "ipopt.tol": 1e-9,
        "ipopt.constr_viol_tol": 1e-10,
        "ipopt.max_cpu_time": MAX_CPU_S,
    }
    if push is not None:
        # The guess (a timed trajectory of the same leg) is nearly feasible with many
        # constraints almost active: ipopt's default start (mu = 0.1, bounds pushed 1e-2
        # inwards) walks far away from it and spends hundreds of iterations coming back.
        # Most warm starts converge in well under 100 iterations; the few that do not tend
        # to stall with a tiny barrier far from the optimum, so they are cut short and the
        # next start is tried.
        opts.update(
            {
                "ipopt.mu_init": 1e-4,
                "ipopt.bound_push": push,
                "ipopt.bound_frac": push,
                "ipopt.max_iter": min(max_iter, WARM_MAX_ITER),
            }
        )
    return opts


def minimum_time_bound(
    leg: Leg,
    work: Workcell,
    limits: LimitSet,
    jerk: bool = False,
    n: int = DEFAULT_NODES,
    initial: Trajectory | None = None,
    max_iter: int = 3000,
    regularisation: float = 1e-4,
) -> BoundResult:
    """The shortest time of ``leg`` over all paths, by direct collocation (see the module).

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
        max_iter: ipopt iteration limit (the warm start gets at most ``WARM_MAX_ITER``).
        regularisation: Weight of the relative control penalty that breaks ties between
            equally fast motions (0 for none); T_raw is at most this fraction above the
            unpenalised optimum.

    Returns:
        The bound, its validated trajectory and the solver's statistics.

    Raises:
        InvalidMoveError: for ``n`` < 12.
        InfeasibleError: when ipopt finds no solution (``from`` the CasADi error).
    """
    import casadi as ca

    if n < 12:
        raise InvalidMoveError(f"the bound needs at least 12 collocation intervals (got {n})")
    t_build = time.perf_counter()
    lim = limits.joints
    robot = work.robot
    geo = robot.geometry
    payload = limits.payload_kg if leg.carrying else 0.0
    kinds = leg.kinds
    nodes = _phase_nodes(kinds, n)
    k_total = sum(nodes)
    phase_of = np.repeat(np.arange(len(kinds)), nodes)
    w = leg.waypoints
    q_start, q_end = np.array(w[0], dtype=float), np.array(w[-1], dtype=float)
    j4 = float(q_start[3])
    j3_clear = float(max(leg.src.q_clear[2], leg.dst.q_clear[2])) - CLEAR_MARGIN_M
    j3_low = float(max(leg.src.q_pick[2], leg.dst.q_pick[2]))  # not below the pick height
    pmin = np.array(lim.position_min[:MOVING], dtype=float)
    pmax = np.array(lim.position_max[:MOVING], dtype=float)
    pmax[2] = min(pmax[2], j3_low)
    vmax = np.array(lim.velocity[:MOVING], dtype=float)
    amax = np.array(lim.acceleration[:MOVING], dtype=float)
    jmax = np.array(lim.jerk[:MOVING], dtype=float)
    umax = jmax if jerk else amax
    tau_max = np.array(lim.effort, dtype=float)
    ret2 = limits.retention_accel_m_s2**2
    drift2 = (work.cell.vertical_drift_m * (1.0 - DRIFT_MARGIN)) ** 2
    xy_src = [float(c) for c in forward_xy(geo, q_start[0], q_start[1])]
    xy_dst = [float(c) for c in forward_xy(geo, q_end[0], q_end[1])]

    guess = _guess_arrays(leg, _guess(leg, work, limits, jerk, initial), nodes, jerk, limits)

    opti = ca.Opti()
    tp = opti.variable(len(kinds))
    q = opti.variable(MOVING, k_total + 1)
    vs = opti.variable(MOVING, k_total + 1)  # velocity / vmax
    as_ = opti.variable(MOVING, k_total + 1) if jerk else None  # acceleration / amax
    us = opti.variable(MOVING, k_total)  # control / umax

    def rep(col, n_cols: int):
        return ca.repmat(ca.DM(col), 1, n_cols)

    v = vs * rep(vmax, k_total + 1)
    u = us * rep(umax, k_total)
    # interval durations: phase duration / its node count, as one row
    share = np.zeros((k_total, len(kinds)))
    share[np.arange(k_total), phase_of] = 1.0 / np.asarray(nodes, dtype=float)[phase_of]
    h = ca.repmat(ca.mtimes(ca.DM(share), tp).T, MOVING, 1)
    q0, q1, v0, v1 = q[:, :-1], q[:, 1:], v[:, :-1], v[:, 1:]
    ps = rep([1.0, 1.0, 0.1], k_total)  # position scale of the defects: [rad], [rad], [dm]

    # A tiny penalty on the controls picks one of the many equally fast motions (J3 above
    # clearance, singular arcs of the jerk-limited problem) and speeds ipopt up; it cannot
    # raise T by more than ``regularisation`` × T (the penalty's bound).
    opti.minimize(ca.sum1(tp) * (1.0 + regularisation * ca.sumsqr(us) / us.numel()))
    opti.subject_to(tp >= MIN_PHASE_S)
    opti.subject_to(opti.bounded(-1, ca.vec(us), 1))
    opti.subject_to(opti.bounded(-1, ca.vec(vs), 1))
    opti.subject_to(q[:, 0] == q_start[:MOVING])
    opti.subject_to(q[:, -1] == q_end[:MOVING])
    opti.subject_to(vs[:, 0] == 0)
    opti.subject_to(vs[:, -1] == 0)
    # exact integration of the constant control over each interval (defects in scaled units)
    if jerk:
        a = as_ * rep(amax, k_total + 1)
        a0 = a[:, :-1]
        opti.subject_to(opti.bounded(-1, ca.vec(as_), 1))
        opti.subject_to(as_[:, 0] == 0)
        opti.subject_to(as_[:, -1] == 0)
        opti.subject_to(ca.vec((q1 - q0 - h * (v0 + h * (a0 / 2 + h * u / 6))) / ps) == 0)
        opti.subject_to(
            ca.vec(vs[:, 1:] - vs[:, :-1] - h * (a0 + h * u / 2) / rep(vmax, k_total)) == 0
        )
        opti.subject_to(ca.vec(as_[:, 1:] - as_[:, :-1] - h * u / rep(amax, k_total)) == 0)
        # Bernstein points of the quadratic velocity and of the cubic position pieces
        opti.subject_to(opti.bounded(-1, ca.vec((v0 + h * a0 / 2) / rep(vmax, k_total)), 1))
        ctrl = [q0 + h * v0 / 3, q1 - h * v1 / 3]
    else:
        opti.subject_to(ca.vec((q1 - q0 - h * v0 - h * h * u / 2) / ps) == 0)
        opti.subject_to(ca.vec(vs[:, 1:] - vs[:, :-1] - h * u / rep(vmax, k_total)) == 0)
        ctrl = [q0 + h * v0 / 2]
    points = [q, *ctrl]
    for pts in points:
        n_cols = pts.shape[1]
        opti.subject_to(opti.bounded(rep(pmin, n_cols), pts, rep(pmax, n_cols)))

    # Transit: J3 at or above clearance height on every knot and control point, except those
    # fixed by a rest state exactly at clearance height (a leg starting or ending there).
    transit = [k for k in range(k_total) if kinds[int(phase_of[k])] == "transit"]
    if transit:
        knots = sorted({*transit, *(k + 1 for k in transit)})
        if kinds[0] == "transit":
            knots.remove(0)
        if kinds[-1] == "transit":
            knots.remove(k_total)
        opti.subject_to(q[2, knots] <= j3_clear)
        # From or to rest (and zero acceleration when jerk-limited) every control point of
        # the first or last interval equals the rest point.
        cols = [k for k in transit if not (k == 0 and kinds[0] == "transit")]
        cols = [k for k in cols if not (k == k_total - 1 and kinds[-1] == "transit")]
        if cols:
            for pts in ctrl:
                opti.subject_to(pts[2, cols] <= j3_clear)

    # Below clearance height: the tool within the drift radius of its place, on the knots
    # and on the control points mapped through the forward kinematics.
    qsym = ca.SX.sym("q", MOVING)
    xy = forward_xy(geo, qsym[0], qsym[1])
    for kind, centre in (("rise", xy_src), ("descend", xy_dst)):
        ks = [k for k in range(k_total) if kinds[int(phase_of[k])] == kind]
        if not ks:
            continue
        off = ((xy[0] - centre[0]) ** 2 + (xy[1] - centre[1]) ** 2) / drift2
        pts = ca.horzcat(q[:, ks], q[:, [k + 1 for k in ks]], *(c[:, ks] for c in ctrl))
        drift = ca.Function("drift", [qsym], [off]).map(pts.shape[1])
        opti.subject_to(drift(pts) <= 1)

    # Torques (payload while carrying) and payload retention: at both ends of every interval
    # with its constant acceleration, or at every knot when the acceleration is continuous.
    vsym, asym = ca.SX.sym("v", MOVING), ca.SX.sym("a", MOVING)
    fq, fv, fa = ca.vertcat(qsym, j4), ca.vertcat(vsym, 0), ca.vertcat(asym, 0)
    out = [closed_form_torques(robot, fq, fv, fa, payload) / ca.DM(tau_max)]
    if leg.carrying:
        ax, ay = tool_xy_acceleration(geo, fq, fv, fa)
        out.append((ax * ax + ay * ay) / ret2)
    dyn_sx = ca.Function("dynamic", [qsym, vsym, asym], [ca.vertcat(*out)])
    if jerk:
        args = [(q, v, a)]
    else:
        args = [(q0, v0, u), (q1, v1, u)]
    for aq, av, aa in args:
        g = dyn_sx.map(aq.shape[1])(aq, av, aa)
        opti.subject_to(opti.bounded(-1, ca.vec(g[:DOF, :]), 1))
        if leg.carrying:
            opti.subject_to(g[DOF, :] <= 1)

    def start_from(arrays) -> None:
        g_phase, g_q, g_qd, g_qdd, g_u = arrays
        opti.set_initial(tp, np.maximum(g_phase, 2 * MIN_PHASE_S))
        opti.set_initial(q, g_q[:, :MOVING].T)
        opti.set_initial(vs, np.clip(g_qd[:, :MOVING] / vmax, -1, 1).T)
        if jerk:
            opti.set_initial(as_, np.clip(g_qdd[:, :MOVING] / amax, -1, 1).T)
        opti.set_initial(us, (g_u[:, :MOVING] / umax).T)

    build_s = time.perf_counter() - t_build
    t0 = time.perf_counter()
    iterations = 0
    # ipopt from the guess with a small barrier (bounds pushed in by two amounts: which one
    # converges depends on the leg), then with its default start, then from the stop-and-go
    # timing of the leg (another way into the same problem).
    attempts = [(guess, 1e-8), (guess, 1e-6), (guess, None), ("seed", 1e-6)]
    for k, (start, push) in enumerate(attempts):
        if start == "seed":
            try:
                alt = time_leg(leg, work, "seed-scurve" if jerk else "seed", limits)
            except InfeasibleError:
                alt = None
            start = _guess_arrays(leg, alt, nodes, jerk, limits)
        start_from(start)
        opti.solver("ipopt", _ipopt_options(max_iter, push))
        try:
            sol = opti.solve()
            break
        except RuntimeError as err:
            stats = opti.stats()
            iterations += int(stats.get("iter_count", 0))
            if k == len(attempts) - 1:
                status = str(stats.get("return_status", "failed"))
                raise InfeasibleError(
                    f"the minimum-time bound of {leg.label} has no solution (ipopt: {status})"
                ) from err
    solve_s = time.perf_counter() - t0
    stats = sol.stats()
    iterations += int(stats.get("iter_count", 0))
    phase = np.atleast_1d(np.asarray(sol.value(tp), dtype=float))
    controls = np.asarray(sol.value(u), dtype=float).reshape(MOVING, k_total)
    traj = _trajectory(leg, phase, nodes, controls, q_start, q_end, jerk)
    return _checked(
        leg,
        work,
        limits,
        traj,
        jerk,
        solve_s,
        str(stats.get("return_status", "")),
        tuple(float(p) for p in phase),
        nodes,
        iterations,
        build_s,
    )


def _trajectory(
    leg: Leg,
    phase: np.ndarray,
    nodes: tuple[int, ...],
    controls: np.ndarray,
    q_start: np.ndarray,
    q_end: np.ndarray,
    jerk: bool,
) -> Trajectory:
    """Exact piecewise polynomials of the collocated motion, one segment per phase."""
    dt = np.concatenate([np.full(m, phase[i] / m) for i, m in enumerate(nodes)])
    order = 3 if jerk else 2
    k_total = len(dt)
    coeffs = np.zeros((k_total, DOF, 4))
    coeffs[:, 3, 0] = q_start[3]
    for j in range(MOVING):
        free = np.ones(k_total, dtype=bool)
        x0 = np.zeros(order)
        x1 = np.zeros(order)
        x0[0], x1[0] = q_start[j], q_end[j]
        uj = _corrected_controls(x0, x1, controls[j], dt, free)
        states = _propagate(x0, uj, dt)
        coeffs[:, j, 0] = states[:-1, 0]
        coeffs[:, j, 1] = states[:-1, 1]
        if jerk:
            coeffs[:, j, 2] = states[:-1, 2]
            coeffs[:, j, 3] = uj
        else:
            coeffs[:, j, 2] = uj
    segments = []
    labels = []
    start = 0
    for i, m in enumerate(nodes):
        breaks = np.concatenate([[0.0], np.cumsum(dt[start : start + m])])
        segments.append(PolySegment(breaks, coeffs[start : start + m]))
        labels.append(leg.kinds[i])
        start += m
    from scara_traj.timing.common import leg_trajectory

    return leg_trajectory(leg, segments, labels, "bound", jerk)


def _checked(
    leg: Leg,
    work: Workcell,
    limits: LimitSet,
    raw: Trajectory,
    jerk: bool,
    solve_s: float,
    status: str,
    phase: tuple[float, ...],
    nodes: tuple[int, ...],
    iterations: int,
    build_s: float,
) -> BoundResult:
    """Validate the raw motion; slow it down uniformly if a rate limit is exceeded."""
    from scara_traj.timing.common import fit_and_validate

    report = validate(raw, work, limits)
    worst = max(
        (r.ratio for key, r in report.ratios.items() if key.split()[0] in _RATE_RULES),
        default=0.0,
    )
    traj, valid = raw, report.ok
    if not report.ok:
        try:
            kinds = [i.kind for i in raw.info]
            traj, _ = fit_and_validate(leg, raw.segments, kinds, work, limits, "bound", jerk)
            valid = True
        except InfeasibleError:
            traj, valid = raw, False
    return BoundResult(
        duration_s=raw.duration_s,
        valid=valid,
        trajectory=traj,
        solve_s=solve_s,
        status=status,
        jerk=jerk,
        duration_valid_s=traj.duration_s if valid else math.inf,
        raw_valid=report.ok,
        worst_ratio=float(worst),
        phase_s=phase,
        nodes=nodes,
        iterations=iterations,
        build_s=build_s,
    )


def carry_leg(work: Workcell, pick: str | Place, place: str | Place) -> Leg:
    """The carrying leg of a job: from the pick (down, at rest) to the place (down, at rest).

    Raises:
        InvalidMoveError: for an unknown location, or the same location twice.
    """
    src = place_of(work, pick) if isinstance(pick, str) else pick
    dst = place_of(work, place) if isinstance(place, str) else place
    if src.name == dst.name:
        raise InvalidMoveError(f"a job picks and places at the same location {src.name}")
    return make_leg(src, dst, src_down=True, dst_down=True, carrying=True)


def move_time_bound(
    pick: str | Place,
    place: str | Place,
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
    "DEFAULT_NODES",
    "BoundResult",
    "MoveBound",
    "carry_leg",
    "minimum_time_bound",
    "move_time_bound",
]
