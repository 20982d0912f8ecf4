"""The fast parts of the toppra method equal what they replace: the vectorised torque
constraint toppra's own (Pinocchio's RNEA per grid point), the lean stage passes toppra's
``TOPPRA.compute_parameterization``, the retention polygon given once its per-point copies,
and the drift of a blended transit computed once per leg the one computed per lift."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio
import pytest
import toppra
import toppra.algorithm
import toppra.constraint
from legs import place_leg
from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

from scara_traj.config import JointFriction
from scara_traj.dynamics import Dynamics
from scara_traj.timing import toppra_ as tp
from scara_traj.timing.context import TimingContext
from scara_traj.timing.paths import drift_sigmas, leg_grid, leg_path
from scara_traj.validation import limit_set

INTERP = toppra.constraint.DiscretizationType.Interpolation


@pytest.fixture(scope="module")
def limits(work):
    return limit_set(work)


def _path(work, limits, leg, lift: float = 0.06):
    drift = tp.BLEND_DRIFT * work.cell.vertical_drift_m
    path = leg_path(leg, lift, float(limits.joints.position_min[2]), work.robot.geometry, drift)
    return path, leg_grid(path, tp.N_TRANSIT, tp.N_LINE)


def _rnea(dyn: Dynamics):
    def inv_dyn(q, v, a):
        return pinocchio.rnea(dyn.model, dyn.data, q, v, a).copy()

    return inv_dyn


@pytest.mark.parametrize("payload", [0.0, 2.0])
@pytest.mark.parametrize("friction", [False, True])
def test_torque_params_equal_toppras_own_with_pinocchio(work, limits, payload, friction):
    robot = work.robot
    if friction:  # Pinocchio's RNEA has none; neither has the constraint
        robot = replace(robot, friction=JointFriction([0.5, 0.3, 20.0, 0.1], [1.0, 0.5, 5, 0.2]))
    path, grid = _path(work, limits, place_leg(work, "s1,1", "c5"))
    tau_lim = np.stack([-limits.joints.effort, limits.joints.effort], axis=1)
    ours = tp._TorqueConstraint(robot, payload, tau_lim)
    theirs = toppra.constraint.JointTorqueConstraint(
        _rnea(Dynamics(work.robot, payload)), tau_lim, np.zeros(4), discretization_scheme=INTERP
    )
    got = ours.compute_constraint_params(tp._Path(path, grid), grid)
    want = theirs.compute_constraint_params(tp._Path(path), grid)
    for x, y in zip(got, want, strict=True):
        if y is None:
            assert x is None
        else:
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-9)
    assert ours.identical and ours.get_dof() == 4


def test_path_on_its_grid_equals_the_path(work, limits):
    path, grid = _path(work, limits, place_leg(work, "s2,3", "c1"))
    cached = tp._Path(path, grid)
    for order in (0, 1, 2):
        np.testing.assert_array_equal(cached(grid, order), path(grid, order))
        np.testing.assert_array_equal(cached(grid[::3], order), path(grid[::3], order))
    np.testing.assert_array_equal(cached(0.3), path(np.array([0.3]))[0])
    cached(grid)[:] = 0.0  # callers get copies
    np.testing.assert_array_equal(cached(grid), path(grid))


@pytest.mark.parametrize(("src", "dst", "carrying"), [("s1,1", "c5", True), ("s2,5", "c9", False)])
def test_rest_to_rest_equals_toppras_parameterization(work, limits, src, dst, carrying):
    leg = place_leg(work, src, dst, carrying)
    path, grid = _path(work, limits, leg)
    constraints = tp._constraints(leg, work, limits, tp.MARGIN, TimingContext(work.robot))
    got = tp._rest_to_rest(tp._stages(constraints, tp._Path(path, grid), grid))
    instance = toppra.algorithm.TOPPRA(
        constraints, tp._Path(path), gridpoints=grid, solver_wrapper="seidel"
    )
    _, want, _ = instance.compute_parameterization(0.0, 0.0)
    np.testing.assert_array_equal(got, want)


def test_rest_to_rest_is_none_where_toppra_finds_nothing(work, limits):
    leg = place_leg(work, "s1,1", "c5")
    path, grid = _path(work, limits, leg)
    heavy = replace(limits, payload_kg=1e3)  # gravity alone breaks J3's force limit
    constraints = tp._constraints(leg, work, heavy, tp.MARGIN, TimingContext(work.robot))
    instance = toppra.algorithm.TOPPRA(
        constraints, tp._Path(path), gridpoints=grid, solver_wrapper="seidel"
    )
    assert instance.compute_parameterization(0.0, 0.0)[1] is None
    assert tp._rest_to_rest(tp._stages(constraints, tp._Path(path, grid), grid)) is None


def test_retention_polygon_once_equals_its_copy_per_grid_point(work, limits):
    leg = place_leg(work, "s1,4", "c3")
    path, grid = _path(work, limits, leg)
    retention = tp._RetentionConstraint(work, limits.retention_accel_m_s2)

    class PerPoint(tp._RetentionConstraint):  # the polygon copied to every grid point
        def compute_constraint_params(self, path, gridpoints):
            a, b, c, *_ = super().compute_constraint_params(path, gridpoints)
            n, half = len(gridpoints), a.shape[1] // 2
            F = np.broadcast_to(self._F, (n, *self._F.shape)).copy()
            g = np.broadcast_to(self._g, (n, len(self._g))).copy()
            return canlinear_colloc_to_interpolate(
                a[:, :half], b[:, :half], c[:, :half], F, g, None, None, gridpoints
            )

    per_point = PerPoint(work, limits.retention_accel_m_s2)
    per_point.identical = False
    base = tp._constraints(
        replace(leg, carrying=False), work, limits, 1.0, TimingContext(work.robot)
    )
    sds = [
        tp._rest_to_rest(tp._stages([*base, c], tp._Path(path, grid), grid))
        for c in (retention, per_point)
    ]
    np.testing.assert_allclose(sds[0], sds[1], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(("src", "dst"), [("s1,1", "c5"), ("s2,2", "c7"), ("c4", "c4")])
def test_drift_sigmas_once_give_the_same_paths(work, limits, src, dst):
    leg = place_leg(work, src, dst)
    drift = tp.BLEND_DRIFT * work.cell.vertical_drift_m
    geo, j3_min = work.robot.geometry, float(limits.joints.position_min[2])
    sigmas = drift_sigmas(leg, geo, drift)
    for lift in tp.LIFTS_M:
        a = leg_path(leg, lift, j3_min, geo, drift)
        b = leg_path(leg, lift, j3_min, geo, drift, sigmas)
        s = np.linspace(0.0, a.length, 101)
        np.testing.assert_array_equal(a(s), b(s))
    if "transit" in leg.kinds:
        start, end = sigmas
        assert 0.0 < start < 0.5 and 0.0 < end < 0.5
    else:
        assert sigmas == (None, None)
