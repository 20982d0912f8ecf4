"""ruckig under payload: never slower than seed-scurve on a leg, at any payload.

ruckig chooses among torque strategies (docs/timing.md, the ruckig section); the
``stop-and-go`` candidate is the seed-scurve timing itself, so ruckig can never lose to it,
and the chained strategies must still be what wins under a heavy payload. Every returned leg
is checked by the independent check of ``tests/independent.py``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from independent import assert_valid

from scara_traj.cycle import plan_cycle
from scara_traj.errors import InfeasibleError
from scara_traj.planner import Leg
from scara_traj.timing import LegCache, time_leg
from scara_traj.timing.ruckig_ import CANDIDATES, best_candidate, ruckig_candidates
from scara_traj.timing.ruckig_chain import TORQUE_MARGIN, j3_acceleration_bounds
from scara_traj.validation import LimitSet, limit_set

DRAW = (5, 1, 3, 7, 4, 6, 2, 8, 9)
TOL_S = 1e-9


def _draw_legs(work, limits: LimitSet) -> list[Leg]:
    """Every distinct leg of the draw game and its sort (report's slots and order)."""
    plan = plan_cycle(work, DRAW, LegCache(work, "seed-scurve", limits))
    legs: dict[tuple, Leg] = {}
    for part in (plan.game, plan.sort):
        for leg in part.legs:
            legs.setdefault((leg.label, leg.waypoints.tobytes()), leg)
    return list(legs.values())


@pytest.mark.parametrize("speed", [1.0, pytest.param(0.5, marks=pytest.mark.slow)])
@pytest.mark.parametrize(
    "payload_kg",
    [0.02, pytest.param(2.0, marks=pytest.mark.slow), pytest.param(5.0, marks=pytest.mark.slow)],
)
def test_ruckig_never_slower_than_seed_scurve_on_a_draw_leg(work, payload_kg, speed) -> None:
    limits = limit_set(work, speed, payload_kg)
    legs = _draw_legs(work, limits)
    assert len(legs) > 30
    slower = []
    for leg in legs:
        fast = time_leg(leg, work, "ruckig", limits)
        stop = time_leg(leg, work, "seed-scurve", limits)
        if fast.duration_s > stop.duration_s + TOL_S:
            slower.append((leg.label, fast.duration_s, stop.duration_s))
        assert_valid(fast, work, limits)
    assert slower == []


@pytest.mark.slow
def test_heavy_payload_is_won_by_chained_strategies(work) -> None:
    """At 5 kg the stop-and-go candidate never wins; the chained ones beat it on every
    carrying leg and are never slower than the former strategy (``global``)."""
    limits = limit_set(work, 1.0, 5.0)
    winners = []
    for leg in _draw_legs(work, limits):
        found = {c.name: c for c in ruckig_candidates(leg, work, limits)}
        assert set(found) <= set(CANDIDATES)
        best = best_candidate(tuple(found.values()))
        winners.append(best.name)
        assert best.duration_s == min(c.duration_s for c in found.values())
        assert time_leg(leg, work, "ruckig", limits).duration_s == pytest.approx(
            best.duration_s, abs=TOL_S
        )
        if leg.carrying and "transit" in leg.kinds:
            # J3's force limit binds with 5 kg: global is a different timing here.
            assert {"global", "stop-and-go"} <= set(found)
            assert best.duration_s <= found["global"].duration_s + TOL_S
            assert best.duration_s < found["stop-and-go"].duration_s - 1e-3
    assert "stop-and-go" not in winners


def test_j3_acceleration_range_is_its_force_limit(work) -> None:
    limits = limit_set(work, 1.0, 5.0)
    effort = float(limits.joints.effort[2])
    a_max = float(limits.joints.acceleration[2])
    g = work.robot.gravity_m_s2
    carried = 5.0 + work.robot.quill.mass_kg + work.robot.tool.mass_kg
    lo, hi = j3_acceleration_bounds(work, limits, carrying=True)
    # J3 positive down: accelerating upwards adds to the weight (docs/models.md).
    assert lo == pytest.approx(g - effort * TORQUE_MARGIN / carried, rel=1e-12)
    assert -a_max < lo < 0.0
    assert hi == a_max
    assert j3_acceleration_bounds(work, limits, carrying=False) == (-a_max, a_max)
    weak = replace(limits, joints=replace(limits.joints, effort=np.array([30.0, 18.0, 40.0, 1.5])))
    with pytest.raises(InfeasibleError, match="J3"):
        j3_acceleration_bounds(work, weak, carrying=True)


def test_heavy_rise_uses_j3_force_limit(work) -> None:
    """The J3 force limit is met, not undershot by a slow-down of the whole leg."""
    limits = limit_set(work, 1.0, 5.0)
    leg = next(leg for leg in _draw_legs(work, limits) if leg.carrying)
    traj = time_leg(leg, work, "ruckig", limits)
    s = traj.dense_samples(4000)
    carried = 5.0 + work.robot.quill.mass_kg + work.robot.tool.mass_kg
    force = carried * np.abs(s.qdd[:, 2] - work.robot.gravity_m_s2)
    assert force.max() <= limits.joints.effort[2] * (1 + 1e-6)
    assert force.max() >= 0.995 * limits.joints.effort[2]
