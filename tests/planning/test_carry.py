"""One job's carrying move: cut out of a timed cycle, or a leg framed by its dwells."""

from __future__ import annotations

import numpy as np
import pytest

from scara_traj.carry import job_carry, with_dwells
from scara_traj.cycle import time_cycle
from scara_traj.errors import ParameterError
from scara_traj.planner import station_of
from scara_traj.timing import time_leg
from scara_traj.trajectory import SegmentInfo
from scara_traj.validation import limit_set

MOVES = [5, 1, 9, 3, 7]


@pytest.fixture(scope="module")
def limits(work):
    return limit_set(work)


@pytest.fixture(scope="module")
def timed(work, limits):
    return time_cycle(work, MOVES, "seed", limits)


def _jobs(timed):
    return list(timed.plan.game_jobs) + list(timed.plan.sort_jobs)


def _carrying_legs(timed):
    legs = [leg for leg in timed.plan.game.legs if leg.carrying]
    return legs + [leg for leg in timed.plan.sort.legs if leg.carrying]


def test_job_move_starts_and_ends_at_rest_on_the_jobs_places(timed, work):
    both = timed.part("both")
    jobs = _jobs(timed)
    assert len(jobs) == 10
    for k, job in enumerate(jobs, 1):
        move = job_carry(both, k)
        assert [(e.kind, e.location) for e in move.events] == [
            ("magnet_on", job.pick),
            ("magnet_off", job.place),
        ]
        assert move.events[0].time_s == pytest.approx(0.0, abs=1e-9)
        # the magnet-off dwell is the last segment: it ends the move
        assert move.events[1].time_s == pytest.approx(
            move.duration_s - move.events[1].dwell_s, abs=1e-9
        )
        ends = move.sample([0.0, move.duration_s])
        assert np.max(np.abs(ends.qd)) < 1e-9
        np.testing.assert_allclose(ends.q[0], station_of(work, job.pick).q_pick, atol=1e-9)
        np.testing.assert_allclose(ends.q[1], station_of(work, job.place).q_pick, atol=1e-9)
        assert move.info[0] == SegmentInfo("dwell", job.pick, job.pick, carrying=True)
        assert move.info[-1] == SegmentInfo("dwell", job.place, job.place, carrying=False)
        assert {(i.src, i.dst, i.carrying) for i in move.info[1:-1]} == {
            (job.pick, job.place, True)
        }


def test_job_move_equals_the_leg_timed_alone_with_its_dwells(timed, work, limits):
    both = timed.part("both")
    for k, leg in enumerate(_carrying_legs(timed), 1):
        cut = job_carry(both, k)
        alone = with_dwells(time_leg(leg, work, "seed", limits), leg, work.cell.dwell_s)
        assert cut.duration_s == pytest.approx(alone.duration_s, abs=1e-12)
        assert cut.info == alone.info
        t = np.linspace(0.0, cut.duration_s, 97)
        np.testing.assert_allclose(cut.sample(t).q, alone.sample(t).q, atol=1e-12)


@pytest.mark.parametrize("job", [0, -1, 11])
def test_job_carry_rejects_a_job_outside_the_cycle(timed, job):
    with pytest.raises(ParameterError, match=rf"job {job} does not exist: .* 10 job\(s\)"):
        job_carry(timed.part("both"), job)


def test_with_dwells_frames_the_leg(timed, work, limits):
    leg = _carrying_legs(timed)[0]
    bare = time_leg(leg, work, "seed", limits)
    assert len(bare.events) == 2  # the leg's own check events, replaced by the dwells'
    dwell = 0.125
    move = with_dwells(bare, leg, dwell)
    assert move.duration_s == pytest.approx(bare.duration_s + 2 * dwell)
    assert [(e.kind, e.location, e.dwell_s) for e in move.events] == [
        ("magnet_on", leg.src.name, dwell),
        ("magnet_off", leg.dst.name, dwell),
    ]
    assert [e.time_s for e in move.events] == pytest.approx([0.0, dwell + bare.duration_s])
    assert move.info[1:-1] == bare.info
    assert (move.method, move.jerk_limited) == (bare.method, bare.jerk_limited)
    t = np.linspace(0.0, bare.duration_s, 31)
    np.testing.assert_allclose(move.sample(t + dwell).q, bare.sample(t).q, atol=1e-12)
