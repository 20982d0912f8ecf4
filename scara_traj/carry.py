"""Moves: one job's carrying part, pick at rest to place at rest, as a trajectory.

A move is what ``scara-traj plot --part move`` and ``--kind compare`` show and what
``benchmarks/bench_moves.py`` times: the magnet-on dwell on the pawn, the carrying leg,
the magnet-off dwell on the place (docs/timing.md, "Benchmark"). :func:`job_carry` cuts one out of a
timed cycle; :func:`with_dwells` frames a leg timed alone by its two dwells.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from scara_traj.errors import ParameterError
from scara_traj.planner import Leg, Station
from scara_traj.trajectory import Trajectory, concatenate


def job_carry(traj: Trajectory, job: int) -> Trajectory:
    """One job's carrying move out of a cycle: magnet-on dwell, carry, magnet-off dwell.

    The move starts as the magnet switches on with the tool at rest on the pawn and ends
    with the tool at rest on the place after the magnet-off dwell.

    Args:
        traj: A timed cycle (game, sort or both).
        job: 1-based job number, counted through the cycle.

    Raises:
        ParameterError: when the cycle has no such job.
    """
    ons = [ev for ev in traj.events if ev.kind == "magnet_on"]
    offs = [ev for ev in traj.events if ev.kind == "magnet_off"]
    jobs = min(len(ons), len(offs))
    if not 1 <= job <= jobs:
        raise ParameterError(
            "job", job, problem=f"job {job} does not exist: the cycle has {jobs} job(s) (1-based)"
        )
    starts = traj.segment_times()
    on, off = ons[job - 1], offs[job - 1]
    i = int(np.searchsorted(starts, on.time_s + 1e-9, side="right") - 1)
    k = int(np.searchsorted(starts, off.time_s + 1e-9, side="right") - 1)
    return traj.segment_slice(i, k + 1)


def with_dwells(leg_traj: Trajectory, leg: Leg, dwell_s: float) -> Trajectory:
    """A timed carrying leg framed by its magnet dwells (on at the pick, off at the place).

    Args:
        leg_traj: The leg timed by :func:`scara_traj.timing.time_leg`.
        leg: The leg (for its places and rest poses).
        dwell_s: Magnet dwell [s].
    """
    bare = replace(leg_traj, events=())
    return concatenate(
        [
            _dwell(leg.waypoints[0], "magnet_on", leg.src, dwell_s, bare),
            bare,
            _dwell(leg.waypoints[-1], "magnet_off", leg.dst, dwell_s, bare),
        ]
    )


def _dwell(q: np.ndarray, kind: str, at: Station, dwell_s: float, traj: Trajectory) -> Trajectory:
    return Trajectory.dwell(
        q, kind, (at.name, at.x_m, at.y_m), dwell_s, traj.method, traj.jerk_limited
    )


__all__ = ["job_carry", "with_dwells"]
