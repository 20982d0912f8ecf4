"""A lower bound on the duration of a move: minimum time over all paths.

For one rest-to-rest :class:`~scara_traj.planner.Leg` (typically the carrying leg of a job:
pick at rest → place at rest), :func:`minimum_time_bound` solves a direct-collocation optimal
control problem in CasADi (``casadi.Opti`` with ipopt): the shortest time over *every* joint
path, not along one geometric path as the timing methods do.

The horizon is split into the leg's phases, each with its own duration variable and node
count — which models the vertical rule of ``docs/timing.md`` (validation) exactly:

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
down uniformly until it passes :func:`~scara_traj.validation.validate`), with the worst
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

The package is split as pink's and mink's ``build_ik`` / ``solve_ik`` are:

* :mod:`~scara_traj.bound.problem` and :mod:`~scara_traj.bound.build` —
  :func:`build_bound_problem` returns a :class:`BoundProblem` (the ``Opti``, its variables,
  the leg's numbers) and resamples any timed trajectory of the
  leg into a :class:`WarmStart`;
* :mod:`~scara_traj.bound.constraints` — one function per constraint family (rates and rest,
  integration, joint ranges, transit, drift, dynamics, retention), :data:`CONSTRAINTS` in order;
* :mod:`~scara_traj.bound.solve` — :func:`solve_bound` tries a sequence of restarts (callables
  returning a warm start) and returns a :class:`BoundSolution` whose
  :meth:`~BoundSolution.trajectory` is the exact polynomial motion;
* :mod:`~scara_traj.bound.result` — :func:`minimum_time_bound` chains them and validates
  (:func:`validate_solution`); :mod:`~scara_traj.bound.integration` integrates the controls.

The default restarts (:func:`default_restarts`) start ipopt from a timed trajectory of the same
leg (``ruckig`` by default, resampled onto the knots) with a small barrier parameter (twice,
with two bound pushes, up to 150 iterations each); should that fail, from the same guess with
ipopt's default start, then from the stop-and-go timing, before raising
:class:`~scara_traj.errors.InfeasibleError`.
"""

from scara_traj.bound.build import build_bound_problem
from scara_traj.bound.constraints import CONSTRAINTS
from scara_traj.bound.integration import corrected_controls, end_map, propagate
from scara_traj.bound.problem import (
    DEFAULT_NODES,
    BoundData,
    BoundProblem,
    BoundVariables,
    Constraint,
    WarmStart,
    phase_nodes,
    phase_split,
)
from scara_traj.bound.result import (
    BoundResult,
    MoveBound,
    carry_leg,
    minimum_time_bound,
    move_time_bound,
    validate_solution,
)
from scara_traj.bound.solve import (
    BoundSolution,
    Restart,
    default_restarts,
    initial_trajectory,
    solve_bound,
    start_from,
    stop_and_go,
)

__all__ = [
    "CONSTRAINTS",
    "DEFAULT_NODES",
    "BoundData",
    "BoundProblem",
    "BoundResult",
    "BoundSolution",
    "BoundVariables",
    "Constraint",
    "MoveBound",
    "Restart",
    "WarmStart",
    "build_bound_problem",
    "carry_leg",
    "validate_solution",
    "corrected_controls",
    "default_restarts",
    "end_map",
    "initial_trajectory",
    "minimum_time_bound",
    "move_time_bound",
    "phase_nodes",
    "phase_split",
    "propagate",
    "solve_bound",
    "start_from",
    "stop_and_go",
]
