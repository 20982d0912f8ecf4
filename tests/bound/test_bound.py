"""The minimum-time bound: below every timing method, valid, its build/solve pieces, and its
error paths."""

from __future__ import annotations

import numpy as np
import pytest

from scara_traj.bound import (
    CONSTRAINTS,
    BoundResult,
    MoveBound,
    WarmStart,
    build_bound_problem,
    carry_leg,
    corrected_controls,
    default_restarts,
    end_map,
    minimum_time_bound,
    move_time_bound,
    propagate,
    solve_bound,
    start_from,
    stop_and_go,
    validate_solution,
)
from scara_traj.bound.constraints import drift
from scara_traj.errors import InfeasibleError, InvalidMoveError, ParameterError
from scara_traj.kinematics import forward
from scara_traj.planner import make_leg, station_of
from scara_traj.timing import time_leg
from scara_traj.timing.registry import get_method, method_names
from scara_traj.validation import limit_set, validate

pytestmark = pytest.mark.slow  # the minimum-time bound: ipopt on every leg


MOVES = (("s1,1", "c5"), ("s2,5", "c9"))


@pytest.fixture(scope="module")
def limits(work):
    return limit_set(work)


@pytest.fixture(scope="module")
def cases(work, limits):
    """Per move: the leg, every method's trajectory, and both bounds."""
    out = {}
    for pick, place in MOVES:
        leg = carry_leg(work, pick, place)
        timed = {m: time_leg(leg, work, m, limits) for m in method_names()}
        bounds = {
            jerk: minimum_time_bound(leg, work, limits, jerk=jerk, initial=timed["ruckig"])
            for jerk in (False, True)
        }
        out[(pick, place)] = (leg, timed, bounds)
    return out


@pytest.mark.parametrize("move", MOVES, ids=lambda m: "→".join(m))
def test_bound_below_every_method(cases, move):
    _, timed, bounds = cases[move]
    for method, traj in timed.items():
        bound = bounds[get_method(method).jerk_limited]
        assert bound.duration_s <= traj.duration_s + 1e-9, method
    assert bounds[False].duration_s <= bounds[True].duration_s + 1e-9


@pytest.mark.parametrize("move", MOVES, ids=lambda m: "→".join(m))
@pytest.mark.parametrize("jerk", [False, True], ids=["acc", "jerk"])
def test_bound_trajectory_is_valid(cases, work, limits, move, jerk):
    leg, _, bounds = cases[move]
    b = bounds[jerk]
    assert isinstance(b, BoundResult)
    assert b.valid and b.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert b.jerk is jerk and b.trajectory.jerk_limited is jerk
    assert b.trajectory.method == "bound"
    assert validate(b.trajectory, work, limits).ok
    # T_valid is T_raw up to a small slow-down for what lies between the knots
    assert b.duration_s <= b.duration_valid_s <= b.duration_s * 1.01
    assert b.duration_valid_s == pytest.approx(b.trajectory.duration_s)
    assert b.worst_ratio <= 1.01
    assert sum(b.phase_s) == pytest.approx(b.duration_s)
    assert b.solve_s > 0 and b.iterations > 0
    # the motion starts and ends at rest on the leg's waypoints
    s = b.trajectory.sample([0.0, b.trajectory.duration_s])
    np.testing.assert_allclose(s.q, leg.waypoints[[0, -1]], atol=1e-9)
    np.testing.assert_allclose(s.qd, 0.0, atol=1e-9)


def test_bound_uses_the_drift_circle_and_clearance(cases, work):
    """Below clearance the tool stays within the drift radius; in the transit above it."""
    leg, _, bounds = cases[MOVES[0]]
    traj = bounds[False].trajectory
    s = traj.dense_samples(2000.0)
    pose = forward(work.robot.geometry, s.q)
    low = pose[:, 2] < work.cell.clear_z_m - 1e-9
    ends = np.array([[leg.src.x_m, leg.src.y_m], [leg.dst.x_m, leg.dst.y_m]])
    d = np.hypot(pose[low, None, 0] - ends[:, 0], pose[low, None, 1] - ends[:, 1]).min(axis=1)
    assert np.max(d) <= work.cell.vertical_drift_m * (1 + 1e-6)


def test_move_time_bound_adds_the_dwells(work, limits, cases):
    mb = move_time_bound("s1,1", "c5", work, limits, n=36)
    assert isinstance(mb, MoveBound)
    assert mb.move_s == pytest.approx(mb.leg.duration_s + 2 * work.cell.dwell_s)
    assert mb.move_valid_s >= mb.move_s
    # a coarser collocation gives nearly the same bound
    assert mb.leg.duration_s == pytest.approx(cases[MOVES[0]][2][False].duration_s, rel=0.02)


@pytest.mark.parametrize("jerk", [False, True], ids=["acc", "jerk"])
def test_bound_of_empty_legs(work, limits, jerk):
    """Legs that start or end at clearance height (the first leg of a cycle, the depart)."""
    start, slot = station_of(work, "c5"), station_of(work, "s1,2")
    first = make_leg(start, slot, src_down=False, dst_down=True, carrying=False)
    depart = make_leg(slot, slot, src_down=True, dst_down=False, carrying=False)
    back = make_leg(slot, start, src_down=True, dst_down=False, carrying=False)
    method = "ruckig" if jerk else "toppra"
    for leg in (first, depart, back):
        b = minimum_time_bound(leg, work, limits, jerk=jerk, n=36)
        assert b.valid, leg.label
        # The vertical depart is a 1-D rest-to-rest move that the methods time exactly
        # optimally; the collocation grid cannot place the switches exactly (≈1e-4 rel.).
        tol = 1e-3 if leg.kinds == ("rise",) else 1e-9
        assert b.duration_s <= time_leg(leg, work, method, limits).duration_s * (1 + tol)


def test_exact_integration_helpers():
    rng = np.random.default_rng(3)
    dt = rng.uniform(0.01, 0.02, 7)
    for order in (2, 3):
        x0 = rng.normal(size=order)
        u = rng.normal(size=7)
        end = propagate(x0, u, dt)[-1]
        # the end state is affine in the controls
        zero = propagate(x0, np.zeros(7), dt)[-1]
        np.testing.assert_allclose(end - zero, end_map(dt, order) @ u, atol=1e-12)
        target = rng.normal(size=order)
        fixed = corrected_controls(x0, target, u, dt, np.ones(7, dtype=bool))
        np.testing.assert_allclose(propagate(x0, fixed, dt)[-1], target, atol=1e-10)


def test_bound_errors(work, limits):
    leg = carry_leg(work, "s1,1", "c5")
    with pytest.raises(ParameterError, match="12 collocation"):
        minimum_time_bound(leg, work, limits, n=6)
    with pytest.raises(InvalidMoveError, match="same location"):
        carry_leg(work, "c5", "c5")
    with pytest.raises(InvalidMoveError, match="c42"):
        move_time_bound("s1,1", "c42", work, limits)
    # ipopt stopped before convergence: InfeasibleError, raised from the CasADi error
    with pytest.raises(InfeasibleError, match="no solution") as info:
        minimum_time_bound(leg, work, limits, n=12, max_iter=1)
    assert isinstance(info.value.__cause__, RuntimeError)


@pytest.fixture(scope="module")
def small(work, limits):
    """A carrying leg's acceleration-limited problem on 36 intervals, solved with the default
    restarts, and its checked result."""
    leg = carry_leg(work, "s1,1", "c5")
    problem = build_bound_problem(leg, work, limits, n=36)
    solution = solve_bound(problem, default_restarts(problem))
    return problem, solution, validate_solution(solution)


def test_build_solve_check_is_the_bound(work, limits, small):
    problem, sol, result = small
    # the same operations in the same order as minimum_time_bound: the same numbers
    same = minimum_time_bound(problem.leg, work, limits, n=36)
    assert result.duration_s == same.duration_s and result.phase_s == same.phase_s
    assert result.iterations == sol.iterations == same.iterations
    k = problem.intervals
    assert sol.q.shape == sol.qd.shape == (k + 1, 3) and sol.controls.shape == (k, 3)
    assert sol.qdd is None and len(sol.phase_s) == len(problem.nodes)
    assert sol.duration_s == pytest.approx(result.duration_s, rel=1e-12)
    # the exact polynomials pass through the collocated knots
    traj = sol.trajectory()
    t = np.concatenate([[0.0], np.cumsum(sol.interval_s)])
    s = traj.sample(np.minimum(t, traj.duration_s))
    np.testing.assert_allclose(s.q[:, :3], sol.q, atol=1e-9)
    np.testing.assert_allclose(s.qd[:, :3], sol.qd, atol=1e-9)
    amax = np.asarray(limits.joints.acceleration[:3])
    assert np.all(np.abs(sol.controls) <= amax * (1 + 1e-6))
    assert sol.trajectory("ocp").method == "ocp"


def test_restarts_are_tried_in_order_until_one_converges(work, limits, small):
    problem = small[0]
    guess = time_leg(problem.leg, work, "toppra", limits)
    calls = []

    def recorded(i, restart):
        def run(p):
            calls.append(i)
            return restart(p)

        return run

    sol = solve_bound(problem, [recorded(0, start_from(guess, 1e-8)), recorded(1, stop_and_go())])
    assert calls == [0] and sol.status == "Solve_Succeeded"
    # the same optimum as from the default (ruckig) start
    assert sol.duration_s == pytest.approx(small[1].duration_s, rel=1e-6)
    calls.clear()
    restarts = [recorded(i, r) for i, r in enumerate((start_from(None, None), stop_and_go()))]
    with pytest.raises(InfeasibleError, match="no solution"):
        solve_bound(problem, restarts, max_iter=1)
    assert calls == [0, 1]
    # the stop-and-go start alone finds the same optimum
    alone = solve_bound(problem, [stop_and_go(1e-6)])
    assert alone.duration_s == pytest.approx(small[1].duration_s, rel=1e-6)


def test_warm_start_resamples_any_timing(work, limits, small):
    problem = small[0]
    traj = time_leg(problem.leg, work, "toppra", limits)
    ws = problem.warm_start(traj, bound_push=1e-8)
    k = problem.intervals
    assert ws.q.shape == (k + 1, 4) and ws.u.shape == (k, 4) and ws.bound_push == 1e-8
    assert np.sum(ws.phase_s) == pytest.approx(traj.duration_s)
    np.testing.assert_allclose(ws.q[[0, -1]], problem.leg.waypoints[[0, -1]], atol=1e-9)
    assert np.all(np.abs(ws.u) <= np.asarray(limits.joints.acceleration) + 1e-12)
    # without a trajectory: a smooth 0.5 s straight line between the rest points
    line = problem.warm_start(None)
    assert np.sum(line.phase_s) == pytest.approx(0.5)
    np.testing.assert_allclose(line.q[[0, -1]], problem.leg.waypoints[[0, -1]], atol=1e-12)


def test_dropping_the_drift_family_relaxes_the_bound(work, limits, small):
    problem, sol, _ = small
    families = tuple(c for c in CONSTRAINTS if c is not drift)
    assert len(families) == len(CONSTRAINTS) - 1
    relaxed = build_bound_problem(problem.leg, work, limits, n=36, constraints=families)
    free = solve_bound(relaxed, default_restarts(relaxed))
    # J1 and J2 may move freely below clearance height: strictly faster
    assert free.duration_s < sol.duration_s * (1 - 1e-3)


def test_problem_errors(work, limits, small):
    problem = small[0]
    leg = problem.leg
    with pytest.raises(ParameterError, match="regularisation"):
        build_bound_problem(leg, work, limits, regularisation=-1.0)
    with pytest.raises(ParameterError, match="at least one restart"):
        solve_bound(problem, [])
    with pytest.raises(ParameterError, match="iteration limit"):
        solve_bound(problem, [start_from(None)], max_iter=0)
    other = build_bound_problem(leg, work, limits, n=12)
    with pytest.raises(ParameterError, match="intervals"):
        problem.set_initial(other.warm_start(None))
    ws = problem.warm_start(None)
    with pytest.raises(ParameterError, match="bound_push"):
        WarmStart(ws.phase_s, ws.q, ws.qd, ws.qdd, ws.u, bound_push=0.0)
    with pytest.raises(ParameterError, match="qd must have shape"):
        WarmStart(ws.phase_s, ws.q, ws.qd[:-1], ws.qdd, ws.u)
