"""The minimum-time bound (issue 7): below every timing method, valid, and its error paths."""

from __future__ import annotations

import numpy as np
import pytest

from scara_traj.bound import (
    BoundResult,
    MoveBound,
    _corrected_controls,
    _end_map,
    _propagate,
    carry_leg,
    minimum_time_bound,
    move_time_bound,
)
from scara_traj.errors import InfeasibleError, InvalidMoveError
from scara_traj.kinematics import forward
from scara_traj.planner import make_leg, place_of
from scara_traj.timing import JERK_LIMITED, METHODS, time_leg
from scara_traj.validate import limit_set, validate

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
        timed = {m: time_leg(leg, work, m, limits) for m in METHODS}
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
        bound = bounds[JERK_LIMITED[method]]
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
    start, slot = place_of(work, "c5"), place_of(work, "s1,2")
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
        end = _propagate(x0, u, dt)[-1]
        # the end state is affine in the controls
        zero = _propagate(x0, np.zeros(7), dt)[-1]
        np.testing.assert_allclose(end - zero, _end_map(dt, order) @ u, atol=1e-12)
        target = rng.normal(size=order)
        fixed = _corrected_controls(x0, target, u, dt, np.ones(7, dtype=bool))
        np.testing.assert_allclose(_propagate(x0, fixed, dt)[-1], target, atol=1e-10)


def test_bound_errors(work, limits):
    leg = carry_leg(work, "s1,1", "c5")
    with pytest.raises(InvalidMoveError, match="12 collocation"):
        minimum_time_bound(leg, work, limits, n=6)
    with pytest.raises(InvalidMoveError, match="same location"):
        carry_leg(work, "c5", "c5")
    with pytest.raises(InvalidMoveError, match="c42"):
        move_time_bound("s1,1", "c42", work, limits)
    # ipopt stopped before convergence: InfeasibleError, raised from the CasADi error
    with pytest.raises(InfeasibleError, match="no solution") as info:
        minimum_time_bound(leg, work, limits, n=12, max_iter=1)
    assert isinstance(info.value.__cause__, RuntimeError)
