"""The shortcuts of the ruckig chains change nothing: J3-only pieces shared by the chains of a
leg equal each chain's own, pieces converted on demand equal those converted at once, the
scalar drift bisection equals the numpy one, the strategies' memoised slow-downs equal fresh
ones (also from torques computed once for the whole transit, and gravity once a leg), a reused
ruckig input equals a fresh one, and the vectorised conversion of ruckig profiles equals the
piece-by-piece one."""

from __future__ import annotations

import numpy as np
import pytest
from legs import place_leg

from scara_traj.kinematics import forward_xy
from scara_traj.timing import common
from scara_traj.timing import ruckig_ as rk
from scara_traj.timing import ruckig_chain as rc
from scara_traj.trajectory import PolySegment, Samples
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


def test_pieces_on_demand_equal_converted_at_once(work, limits):
    leg = place_leg(work, "s2,4", "c1")
    v_max = float(limits.joints.velocity[2])
    chain = rc.Chain(leg, limits)
    vias = rc.choose_via_speeds(chain, v_max)
    segments = [rc.piece_segment(chain, leg, kind, *vias) for kind in leg.kinds]
    timed = rk._Timed(rc.Chain(leg, limits), leg, v_max)
    assert timed.vias == vias and timed.kinds == list(leg.kinds)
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
    plan = rc.overlap_profiles(timed.chain, leg, work, *timed.vias)
    assert plan is not None
    own = plan.segments(timed.chain)
    reused = plan.segments(timed.chain, timed.segment)
    assert own[1] == reused[1] == ["blended"]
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


@pytest.mark.parametrize(("src", "dst", "payload"), [("s1,1", "c5", None), ("s2,5", "c1", 1.5)])
def test_phase_factors_from_shared_torques_equal_fresh_ones(work, src, dst, payload):
    limits = limit_set(work, 1.0, payload)
    runs = rk._Runs(place_leg(work, src, dst), work, limits)
    timed = runs.timed((1.0, None, (1.0, 1.0)))
    samples = rk.segment_samples(timed.segment("transit"), True)
    along = samples.qdd @ timed.chain.line
    fresh = []
    for mask in (along > 0.0, along < 0.0):
        part = Samples(*(getattr(samples, f)[mask] for f in Samples.__dataclass_fields__))
        fresh.append(common.slow_down_factor(work, limits, part, True))
    assert rk._phase_factors(runs, timed) == tuple(fresh)
    assert runs.transit_factor(timed) == common.slow_down_factor(work, limits, samples, True)


def test_gravity_torques_are_the_same_at_every_pose(work, limits):
    poses = [np.asarray(q, dtype=float) for q in list(work.q_pick.values())[:5]]
    first = common.gravity_torques(work, limits, poses[0])
    for q in poses[1:]:
        np.testing.assert_array_equal(common.gravity_torques(work, limits, q), first)
    assert first[0, 2] != first[1, 2]  # the payload weighs on J3


def test_reused_ruckig_input_equals_a_fresh_one(work, limits):
    leg = place_leg(work, "s1,2", "c6")
    reused = rc.Chain(leg, limits)
    v = float(limits.joints.velocity[2])
    for v_up, v_dn in [(0.1 * v, 0.3 * v), (0.5 * v, 0.0), (0.9 * v, 0.7 * v)]:
        fresh = rc.Chain(leg, limits)  # its inputs set once, for this one problem
        for kind in leg.kinds:
            _same_piece(reused.piece(kind, v_up, v_dn), fresh.piece(kind, v_up, v_dn))


def _poly_piece_by_piece(traj, offset, basis) -> PolySegment:
    """:func:`common.poly_from_ruckig` as it was written before, one break at a time."""
    duration = traj.duration
    edges = {0.0, duration}
    per_dof = []
    for prof in traj.profiles[0]:
        pieces = []
        t0 = 0.0
        brake = prof.brake
        if brake.duration > 0:
            for k in range(2):
                if brake.t[k] > 0:
                    pieces.append((t0, brake.p[k], brake.v[k], brake.a[k], brake.j[k]))
                    t0 += brake.t[k]
        for k in range(7):
            if prof.t[k] > 0:
                pieces.append((t0, prof.p[k], prof.v[k], prof.a[k], prof.j[k]))
                t0 += prof.t[k]
        pieces.append((t0, prof.p[7], prof.v[7], prof.a[7], 0.0))
        per_dof.append(pieces)
        edges.update(p[0] for p in pieces if p[0] < duration)
    breaks = np.array(sorted(e for e in edges if e <= duration))
    breaks = breaks[np.concatenate([[True], np.diff(breaks) > 1e-12])]
    breaks[-1] = duration
    x = np.zeros((len(breaks) - 1, len(per_dof), 4))
    for d, pieces in enumerate(per_dof):
        starts = np.array([p[0] for p in pieces])
        for i, tb in enumerate(breaks[:-1]):
            k = max(int(np.searchsorted(starts, tb + 1e-12, side="right")) - 1, 0)
            t_k, p, v, a, j = pieces[k]
            tau = tb - t_k
            x[i, d] = (
                p + tau * (v + tau * (a / 2 + tau * j / 6)),
                v + tau * (a + tau * j / 2),
                a + tau * j,
                j,
            )
    coeffs = np.einsum("jd,idc->ijc", basis, x)
    coeffs[:, :, 0] += offset
    return PolySegment(breaks, coeffs)


@pytest.mark.parametrize(("src", "dst"), [("s1,1", "c5"), ("s2,3", "c9"), ("s1,4", "c2")])
def test_vectorised_ruckig_conversion_equals_piece_by_piece(work, limits, src, dst):
    leg = place_leg(work, src, dst)
    chain = rc.Chain(leg, limits, 0.9)
    v = float(limits.joints.velocity[2])
    for v_up, v_dn in [(0.0, 0.0), (0.4 * v, 0.6 * v)]:
        for kind in leg.kinds:
            solved = chain.piece(kind, v_up, v_dn)
            if solved is None:
                continue
            basis = np.zeros((4, len(solved.dofs)))
            for k, d in enumerate(solved.dofs):
                basis[:, k] = chain.line if d == "u" else np.eye(4)[d]
            offset = np.asarray(leg.waypoints[0], dtype=float)
            ours = common.poly_from_ruckig(solved.traj, offset, basis)
            theirs = _poly_piece_by_piece(solved.traj, offset, basis)
            np.testing.assert_array_equal(ours.breaks, theirs.breaks)
            np.testing.assert_array_equal(ours.coeffs, theirs.coeffs)


@pytest.mark.parametrize("payload", [None, 1.5])
def test_build_durations_equal_their_segments(work, payload):
    # What lets ruckig_candidates sort and skip builds before converting their profiles.
    limits = limit_set(work, 1.0, payload)
    names = set()
    for src, dst in [("s1,1", "c5"), ("s2,4", "c1"), ("s1,5", "c9"), ("s2,2", "c3")]:
        builds, _ = rk._builds(rk._Runs(place_leg(work, src, dst), work, limits))
        for build in builds:
            segments, _ = build.make()
            assert build.duration_s == rk._total_s(segments), build.name
            names.add(build.name)
    assert {"split", "split-blended"} <= names
