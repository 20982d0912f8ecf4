"""Time-optimal timing of a leg with toppra (TOPP-RA, reachability analysis).

The leg's blended path (:mod:`scara_traj.timing.paths`) is parametrised time-optimally under
joint velocity and acceleration limits, joint torque limits through the inverse dynamics
(the closed form, equal to Pinocchio's RNEA, evaluated vectorised over the grid; payload
included while carrying), and, while carrying, the payload-retention limit: the horizontal
tool acceleration ``J q̈ + J̇ q̇`` — a second-order constraint — kept inside a polygon inscribed
in the circle of radius ``retention_accel_m_s2``. toppra's ``seidel`` solver solves the stage
LPs; the passes over the stages are :func:`_rest_to_rest`, toppra's own step for step.

toppra enforces constraints at grid points only, and its piecewise-constant path acceleration
can overshoot between them; limits are tightened by a small margin and the result is checked
densely, slowed down uniformly where it still overshoots, and checked again. toppra returns
None for an infeasible problem: that becomes :class:`~scara_traj.errors.InfeasibleError`.
"""

from __future__ import annotations

import logging
import math
from dataclasses import replace

import numpy as np
import toppra
import toppra.constraint
from toppra.constants import MAX_TRIES as TOPPRA_MAX_TRIES
from toppra.constants import SMALL as TOPPRA_SMALL
from toppra.constants import TINY as TOPPRA_TINY
from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate
from toppra.interpolator import AbstractGeometricPath
from toppra.solverwrapper.cy_seidel_solverwrapper import seidelWrapper

from scara_traj.cell import Workcell
from scara_traj.config import JointFriction, Robot
from scara_traj.dynamics import closed_form_torques
from scara_traj.errors import InfeasibleError
from scara_traj.kinematics import tool_xy_acceleration
from scara_traj.planner import Leg
from scara_traj.timing.common import fit_and_validate
from scara_traj.timing.context import TimingContext
from scara_traj.timing.paths import drift_sigmas, leg_grid, leg_path
from scara_traj.trajectory import PathSegment, Trajectory
from scara_traj.trajectory.paths import LegPath
from scara_traj.validation import LimitSet

logging.getLogger("toppra").setLevel(logging.ERROR)

MARGIN = 0.995
"""Limits given to toppra are tightened by this factor (overshoot between grid points)."""
LIFT_M = 0.06
"""Default transit lift above clearance height [m]."""
BLEND_DRIFT = 0.9
"""Share of the cell's vertical drift bound a blended transit may use below clearance."""
LIFTS_M = (0.06, 0.02)
"""Transit lifts tried for each leg; the fastest is kept (short transits prefer low lifts)."""
N_TRANSIT = 60
N_LINE = 8
POLYGON_SIDES = 16
"""Sides of the polygon approximating the retention circle."""


class _Path(AbstractGeometricPath):
    """Adapter of a LegPath to toppra's AbstractGeometricPath interface.

    With ``grid``, q, q′ and q″ at the grid points are evaluated once, in one pass over the
    pieces, and served from there to every constraint that asks for them (each of toppra's
    constraints evaluates the path on the grid again).
    """

    def __init__(self, path: LegPath, grid: np.ndarray | None = None) -> None:
        self._path = path
        self._grid = grid
        self._at_grid = path.derivatives(grid, (0, 1, 2)) if grid is not None else ()

    def __call__(self, s, order: int = 0):
        grid = self._grid
        if (
            grid is not None
            and order <= 2
            and isinstance(s, np.ndarray)
            and s.shape == grid.shape
            and (s is grid or np.array_equal(s, grid))
        ):
            return self._at_grid[order].copy()
        out = self._path(np.atleast_1d(s), order)
        return out[0] if np.isscalar(s) else out

    @property
    def dof(self) -> int:
        return 4

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([0.0, self._path.length])

    @property
    def waypoints(self):
        return None

    @property
    def duration(self) -> float:
        return self._path.length


class _TorqueConstraint(toppra.constraint.JointTorqueConstraint):
    """toppra's joint torque constraint with its parameters computed vectorised over the grid.

    toppra's :class:`~toppra.constraint.JointTorqueConstraint` calls the inverse dynamics
    three times per grid point; here ``τ = a(s) s̈ + b(s) ṡ² + c(s)`` comes from three
    vectorised calls of the closed form (:func:`~scara_traj.dynamics.closed_form_torques`,
    equal to Pinocchio's RNEA) on the whole grid: ``c = τ(q, 0, 0)``, ``a = τ(q, 0, q′) − c``,
    ``b = τ(q, q′, q″) − c``. Like Pinocchio's RNEA, it has no friction (the dense validation
    that follows counts it), so the robot's friction is left out.
    """

    def __init__(self, robot: Robot, payload_kg: float, tau_lim: np.ndarray) -> None:
        self._robot = replace(robot, friction=JointFriction())
        self._payload_kg = float(payload_kg)
        super().__init__(
            self._inv_dyn,
            tau_lim,
            np.zeros(4),
            discretization_scheme=toppra.constraint.DiscretizationType.Interpolation,
        )

    def _inv_dyn(self, q, v, a):
        return closed_form_torques(self._robot, q, v, a, self._payload_kg)

    def compute_constraint_params(self, path, gridpoints):
        p, ps, pss = path(gridpoints), path(gridpoints, 1), path(gridpoints, 2)
        zero = np.zeros_like(p)
        # One call on the three states of every grid point: (q, 0, 0), (q, 0, q′), (q, q′, q″).
        tau = self._inv_dyn(
            np.concatenate([p, p, p]),
            np.concatenate([zero, zero, ps]),
            np.concatenate([zero, ps, pss]),
        ).reshape(3, len(p), 4)
        c = tau[0]
        a = tau[1] - c
        b = tau[2] - c
        dof = 4
        F = np.concatenate([np.eye(dof), -np.eye(dof)])
        g = np.concatenate([self.tau_lim[:, 1], -self.tau_lim[:, 0]])
        return canlinear_colloc_to_interpolate(
            a, b, c, F, g, None, None, gridpoints, identical=True
        )


class _RetentionConstraint(toppra.constraint.SecondOrderConstraint):
    """Payload retention as a toppra second-order constraint, evaluated vectorised.

    The horizontal tool acceleration along the path is ``a(s) s̈ + b(s) ṡ²`` with
    ``a = J p'`` and ``b = J p'' + p'ᵀ H p'``; it is kept inside a polygon of
    :data:`POLYGON_SIDES` sides inscribed in the circle of radius ``limit_m_s2``.
    """

    def __init__(self, work: Workcell, limit_m_s2: float) -> None:
        angles = np.linspace(0.0, 2 * np.pi, POLYGON_SIDES, endpoint=False)
        self._F = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        self._g = np.full(POLYGON_SIDES, limit_m_s2 * np.cos(np.pi / POLYGON_SIDES))
        self._geo = work.robot.geometry
        super().__init__(
            self._acc,
            lambda _q: self._F,
            lambda _q: self._g,
            4,
            discretization_scheme=toppra.constraint.DiscretizationType.Interpolation,
        )
        self.identical = True

    def _acc(self, q, qd, qdd):
        return np.array(tool_xy_acceleration(self._geo, q, qd, qdd))

    def compute_constraint_params(self, path, gridpoints):
        p, ps, pss = path(gridpoints), path(gridpoints, 1), path(gridpoints, 2)
        a = np.stack(tool_xy_acceleration(self._geo, p, np.zeros_like(p), ps), axis=1)
        b = np.stack(tool_xy_acceleration(self._geo, p, ps, pss), axis=1)
        # The polygon is the same at every grid point: toppra's seidel wrapper then builds the
        # stage LPs with one product over the grid instead of one per grid point.
        return canlinear_colloc_to_interpolate(
            a, b, np.zeros_like(a), self._F, self._g, None, None, gridpoints, identical=True
        )


def _stages(constraints: list, path: _Path, grid: np.ndarray) -> seidelWrapper:
    """toppra's ``seidel`` solver wrapper of the stage LPs, built as ``toppra.algorithm.TOPPRA``
    builds it (without its look-up of the installed solver back-ends, a module search on
    every call)."""
    return seidelWrapper(constraints, path, grid, solve_lp1d=True)


def _rest_to_rest(stages: seidelWrapper) -> np.ndarray | None:
    """Path velocities ṡ at the grid points of the time-optimal parametrisation from rest to
    rest, or None when there is none: ``TOPPRA.compute_parameterization(0, 0)`` of toppra
    0.6 step for step (its backward pass of controllable sets, then its greedy forward pass,
    the same stage LPs in the same order with the same retries), without its per-stage
    Python overhead."""
    if stages.get_no_vars() != 2:
        raise ValueError("only canonical linear constraints without extra variables")
    solve = stages.solve_stagewise_optim
    n = stages.get_no_stages()
    nan = math.nan
    # Backward pass: K[i] = the squared velocities at s_i from which rest at the end is reached.
    up, down = np.array([1e-9, -1.0]), np.array([-1e-9, 1.0])
    k_lo, k_hi = [0.0] * (n + 1), [0.0] * (n + 1)
    for i in range(n - 1, -1, -1):
        x_hi = solve(i, None, up, nan, nan, k_lo[i + 1], k_hi[i + 1])[1]
        x_lo = solve(i, None, down, nan, nan, k_lo[i + 1], k_hi[i + 1])[1]
        if x_lo < 0:
            x_lo = 0.0
        if math.isnan(x_lo) or math.isnan(x_hi):
            return None
        k_lo[i], k_hi[i] = x_lo, x_hi
    if TOPPRA_SMALL < k_lo[0] or k_hi[0] + TOPPRA_SMALL < 0.0:
        return None  # rest at the start is not controllable
    # Forward pass: the largest controllable velocity stage by stage.
    deltas = stages.get_deltas()
    objectives = np.stack([-2.0 * deltas, -np.ones(n)], axis=1)
    xs = np.zeros(n + 1)
    x = 0.0
    tries = 0
    i = 0
    while i < n:
        u = solve(i, None, objectives[i], x, x, k_lo[i + 1], k_hi[i + 1])[0]
        if math.isnan(u):
            if tries >= TOPPRA_MAX_TRIES:
                return None
            x = max(x - TOPPRA_TINY, 0.999 * x)
            xs[i] = x
            tries += 1
            continue
        tries = 0
        x_next = x + 2 * float(deltas[i]) * u
        x_next = max(x_next - TOPPRA_TINY, 0.9999 * x_next)
        x = min(k_hi[i + 1], max(k_lo[i + 1], x_next))
        xs[i + 1] = x
        i += 1
    return np.sqrt(xs)


def _constraints(
    leg: Leg, work: Workcell, limits: LimitSet, margin: float, context: TimingContext
) -> list:
    c = toppra.constraint
    lim = limits.joints
    vlim = np.stack([-lim.velocity, lim.velocity], axis=1) * margin
    alim = np.stack([-lim.acceleration, lim.acceleration], axis=1) * margin
    interp = c.DiscretizationType.Interpolation
    out = [
        c.JointVelocityConstraint(vlim),
        c.JointAccelerationConstraint(alim, discretization_scheme=interp),
    ]
    out.append(
        _TorqueConstraint(
            work.robot,
            limits.payload_kg if leg.carrying else 0.0,
            np.stack([-lim.effort, lim.effort], axis=1) * margin,
        )
    )
    if leg.carrying:
        out.append(_RetentionConstraint(work, limits.retention_accel_m_s2 * margin))
    return out


def parametrize(
    leg: Leg,
    work: Workcell,
    limits: LimitSet,
    lift_m: float = LIFT_M,
    n_transit: int = N_TRANSIT,
    margin: float = MARGIN,
    blend: bool = True,
    context: TimingContext | None = None,
    sigmas: tuple[float | None, float | None] | None = None,
) -> PathSegment:
    """toppra's time-optimal parametrisation of the leg's blended path (not yet checked).

    ``context`` holds the constraints built for ``limits`` (default: a fresh one);
    ``sigmas``: :func:`~scara_traj.timing.paths.drift_sigmas` of the blended path when the
    caller has them (they are the same for every lift).

    Raises:
        InfeasibleError: when toppra finds no parametrisation.
    """
    drift = BLEND_DRIFT * work.cell.vertical_drift_m if blend else 0.0
    j3_min = float(limits.joints.position_min[2])
    path = leg_path(leg, lift_m, j3_min, work.robot.geometry, drift, sigmas)
    grid = leg_grid(path, n_transit, N_LINE)
    context = context if context is not None else TimingContext(work.robot)
    constraints = context.reuse(
        limits,
        ("toppra", work.robot, leg.carrying, margin),
        lambda: _constraints(leg, work, limits, margin, context),
    )
    try:
        sd_vec = _rest_to_rest(_stages(constraints, _Path(path, grid), grid))
    except Exception as err:  # toppra raises bare exceptions from its solvers
        raise InfeasibleError(f"toppra failed on {leg.label}: {err}") from err
    if sd_vec is None or not np.all(np.isfinite(sd_vec)):
        raise InfeasibleError(
            f"toppra found no feasible parametrisation of {leg.label} under these limits"
        )
    sd = np.maximum(np.asarray(sd_vec, dtype=float), 0.0)
    return PathSegment.from_velocities(path, grid, sd)


def time_leg_toppra(
    leg: Leg, work: Workcell, limits: LimitSet, context: TimingContext | None = None
) -> Trajectory:
    """Time-optimal timing of ``leg``, densely validated.

    The blended path is parametrised for each lift of :data:`LIFTS_M`; the fastest one is
    checked densely (and slowed down where toppra overshoots between grid points).
    ``context`` holds the Pinocchio models reused across legs (default: a fresh one).

    Raises:
        InfeasibleError: when toppra finds nothing or no slowed-down result is valid.
    """
    error: InfeasibleError | None = None
    context = context if context is not None else TimingContext(work.robot)
    for blend in (True, False):
        best: PathSegment | None = None
        drift = BLEND_DRIFT * work.cell.vertical_drift_m if blend else 0.0
        sigmas = drift_sigmas(leg, work.robot.geometry, drift)
        for lift in LIFTS_M:
            try:
                seg = parametrize(
                    leg, work, limits, lift, blend=blend, context=context, sigmas=sigmas
                )
            except InfeasibleError as err:
                error = err
                continue
            if best is None or seg.duration_s < best.duration_s:
                best = seg
        if best is None:
            continue
        try:
            traj, _ = fit_and_validate(leg, [best], ["leg"], work, limits, "toppra", False)
        except InfeasibleError as err:
            error = err
            continue
        return traj
    raise error if error else InfeasibleError(f"toppra: no parametrisation of {leg.label}")
