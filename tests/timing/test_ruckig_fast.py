"""The shortcuts of the ruckig chains change nothing: J3-only pieces shared by the chains of a
leg equal each chain's own, pieces converted on demand equal ``chained``'s, the scalar drift
bisection equals the numpy one, and the strategies' memoised slow-downs equal fresh ones."""

from __future__ import annotations

import numpy as np
import pytest
from legs import place_leg

from scara_traj.kinematics import forward_xy
from scara_traj.timing import ruckig_ as rk
from scara_traj.timing import ruckig_chain as rc
from scara_traj.validation import limit_set


@pytest.fixture(scope="module")
def limits(work):
    return limit_set(work)


def _same_piece(a, b) -> None:
    assert (a is None) == (b is None)
    if a is not None:
        assert a.duration == b.duration and a.dofs == b.dofs


def test_shared_j3_pieces_equal_each_chains_own(work, limits):
    leg = place_leg(work)
    shared: dict = {}
    j3_acc = rc.j3_acceleration_bounds(work, limits, True, leg.waypoints[0])
    for bounds in [(1.0, None, (1.0, 1.0)), (0.8, j3_acc, (1.0, 1.0)), (1.0, j3_acc, (0.7, 0.9))]:
        chain = rc.Chain(leg, limits, *bounds, j3_pieces=shared)
        alone = rc.Chain(leg, limits, *bounds)
        for v in np.linspace(0.0, float(limits.joints.velocity[2]), 5):
            for kind in leg.kinds:
                _same_piece(chain.piece(kind, v, v / 2), alone.piece(kind, v, v / 2))
    a3 = float(limits.joints.acceleration[2])
    assert {key[1] for key in shared} == {(-a3, a3), j3_acc}  # one set of pieces per J3 range


def test_pieces_on_demand_equal_chained(work, limits):
    leg = place_leg(work, "s2,4", "c1")
    v_max = float(limits.joints.velocity[2])
    segments, kinds, vias = rc.chained(rc.Chain(leg, limits), leg, v_max)
    timed = rk._Timed(rc.Chain(leg, limits), leg, v_max)
    assert timed.vias == vias and timed.kinds == kinds
    for a, b in zip(timed.segments(), segments, strict=True):
        np.testing.assert_array_equal(a.breaks, b.breaks)
        np.testing.assert_array_equal(a.coeffs, b.coeffs)


@pytest.mark.parametrize("at_start", [True, False])
def test_scalar_drift_bisection_equals_numpy(work, limits, at_start):
    leg = place_leg(work, "s1,3", "c7")
    chain = rc.Chain(leg, limits)
    i = leg.kinds.index("transit")
    drift = 0.9 * work.cell.vertical_drift_m
    a = chain.wp[i]
    end = a if at_start else a + chain.line
    p0 = np.array(forward_xy(work.robot.geometry, end[0], end[1]))
    lo, hi = 0.0, 0.5
    for _ in range(24):  # the numpy form it replaced
        mid = 0.5 * (lo + hi)
        q = a + chain.line * (mid if at_start else 1.0 - mid)
        if np.hypot(*(np.array(forward_xy(work.robot.geometry, q[0], q[1])) - p0)) <= drift:
            lo = mid
        else:
            hi = mid
    assert rc._drift_fraction(chain, work, i, at_start, drift) == lo


def test_memoised_slow_downs_equal_fresh_ones(work, limits):
    runs = rk._Runs(place_leg(work), work, limits)
    timed = runs.timed((1.0, None, (1.0, 1.0)))
    assert runs.timed((1.0, None, (1.0, 1.0))) is timed
    fresh = runs.factor(rk.segment_samples(timed.segment("transit"), True))
    assert runs.transit_factor(timed) == fresh == runs.transit_factor(timed)
    assert runs.phase_factors(timed) == rk._phase_factors(runs, timed)


def test_blended_from_converted_pieces_equals_its_own(work, limits):
    leg = place_leg(work, "s2,1", "c9")
    timed = rk._Timed(rc.Chain(leg, limits), leg, float(limits.joints.velocity[2]))
    own = rc.overlapped(timed.chain, leg, work, *timed.vias)
    reused = rc.overlapped(timed.chain, leg, work, *timed.vias, converted=timed.segment)
    assert own is not None and reused is not None and own[1] == reused[1] == ["blended"]
    np.testing.assert_array_equal(own[0][0].breaks, reused[0][0].breaks)
    np.testing.assert_array_equal(own[0][0].coeffs, reused[0][0].coeffs)


@pytest.mark.parametrize("speed", [1.0, 0.5])
def test_no_phase_needs_a_slow_down_when_the_transit_needs_none(work, speed):
    # What lets ``_split`` stop at the whole transit's slow-down (which ``grouped`` needs).
    limits = limit_set(work, speed)
    seen = set()
    for src, dst in [("s1,1", "c5"), ("s1,5", "c3"), ("s2,2", "c7"), ("s2,5", "c1")]:
        runs = rk._Runs(place_leg(work, src, dst), work, limits)
        timed = runs.timed((1.0, None, (1.0, 1.0)))
        whole = runs.transit_factor(timed)
        phases = rk._phase_factors(runs, timed)
        assert min(phases) >= whole
        seen.add(whole >= 1.0)
        if whole >= 1.0:
            assert phases == (1.0, 1.0)
    assert seen == {True, False}  # both cases on these legs
