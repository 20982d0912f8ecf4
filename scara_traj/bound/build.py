"""Assembling a leg's minimum-time problem: its decision variables and every constraint family
(:mod:`scara_traj.bound.constraints`) on a :class:`~scara_traj.bound.problem.BoundProblem`."""

from __future__ import annotations

import math
from collections.abc import Sequence

import casadi as ca
import numpy as np

from scara_traj.bound.constraints import CONSTRAINTS
from scara_traj.bound.problem import (
    DEFAULT_NODES,
    DEFAULT_REGULARISATION,
    MIN_NODES,
    MOVING,
    BoundData,
    BoundProblem,
    BoundVariables,
    Constraint,
    phase_nodes,
    tile,
)
from scara_traj.cell import Workcell
from scara_traj.errors import ParameterError
from scara_traj.planner import Leg
from scara_traj.validation import LimitSet


def bound_variables(
    opti: ca.Opti, data: BoundData, nodes: tuple[int, ...], jerk: bool
) -> BoundVariables:
    """The decision variables, in this order (which fixes ipopt's problem layout)."""
    k_total = sum(nodes)
    tp = opti.variable(len(nodes))
    q = opti.variable(MOVING, k_total + 1)
    vs = opti.variable(MOVING, k_total + 1)
    as_ = opti.variable(MOVING, k_total + 1) if jerk else None
    us = opti.variable(MOVING, k_total)
    v = vs * tile(data.velocity, k_total + 1)
    u = us * tile(data.control, k_total)
    # interval durations: phase duration / its node count, as one row
    share = np.zeros((k_total, len(nodes)))
    share[np.arange(k_total), data.phase_of] = 1.0 / np.asarray(nodes, dtype=float)[data.phase_of]
    h = ca.repmat(ca.mtimes(ca.DM(share), tp).T, MOVING, 1)
    q0, q1, v0, v1 = q[:, :-1], q[:, 1:], v[:, :-1], v[:, 1:]
    if jerk:
        a = as_ * tile(data.acceleration, k_total + 1)
        ctrl = (q0 + h * v0 / 3, q1 - h * v1 / 3)
    else:
        a = None
        ctrl = (q0 + h * v0 / 2,)
    return BoundVariables(tp, q, vs, as_, us, v, a, u, h, ctrl)


def build_bound_problem(
    leg: Leg,
    work: Workcell,
    limits: LimitSet,
    jerk: bool = False,
    n: int = DEFAULT_NODES,
    regularisation: float = DEFAULT_REGULARISATION,
    constraints: Sequence[Constraint] | None = None,
) -> BoundProblem:
    """The minimum-time collocation problem of ``leg``, ready for warm starts and ipopt.

    Args:
        leg: A rest-to-rest leg from :func:`~scara_traj.planner.make_leg`.
        work: Robot and cell.
        limits: Limits at the chosen speed and payload (the payload counts while carrying).
        jerk: Jerks as controls (the jerk-limited problem) instead of accelerations.
        n: Collocation intervals over the whole leg (≥ 12), split over its phases.
        regularisation: Weight of the relative control penalty that breaks ties between
            equally fast motions (0 for none); the optimum is at most this fraction slower.
        constraints: The constraint families, added in this order (default:
            :data:`scara_traj.bound.constraints.CONSTRAINTS`, every rule of the leg).

    Raises:
        ParameterError: for ``n`` < 12 or a negative or non-finite ``regularisation``.
    """
    if n < MIN_NODES:
        raise ParameterError(
            "n", n, problem=f"the bound needs at least {MIN_NODES} collocation intervals (got {n})"
        )
    if not (math.isfinite(regularisation) and regularisation >= 0.0):
        raise ParameterError(
            "regularisation",
            regularisation,
            problem=f"the bound's regularisation must be ≥ 0 (got {regularisation})",
        )
    nodes = phase_nodes(leg.kinds, n)
    data = BoundData.of(leg, work, limits, jerk, nodes)
    opti = ca.Opti()
    x = bound_variables(opti, data, nodes, jerk)
    problem = BoundProblem(leg, work, limits, jerk, nodes, regularisation, data, opti, x)
    # A tiny penalty on the controls picks one of the many equally fast motions (J3 above
    # clearance, singular arcs of the jerk-limited problem) and speeds ipopt up; it cannot
    # raise T by more than ``regularisation`` × T (the penalty's bound).
    us = x.u_scaled
    opti.minimize(ca.sum1(x.phase_s) * (1.0 + regularisation * ca.sumsqr(us) / us.numel()))
    for family in CONSTRAINTS if constraints is None else constraints:
        family(problem)
    return problem


__all__ = ["bound_variables", "build_bound_problem"]
