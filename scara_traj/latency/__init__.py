"""Response latency of the robot in a game, and pre-positioning (docs/latency.md).

:mod:`~scara_traj.latency.waiting` finds the waiting point of a set of free circles,
:mod:`~scara_traj.latency.moves` gives every move's latency (reactive, and pre-positioned as
a function of the think time), :mod:`~scara_traj.latency.timed` times a whole game with think
times as one validated trajectory, :mod:`~scara_traj.latency.games` aggregates over all
255,168 games.
"""

from __future__ import annotations

from scara_traj.latency.moves import (
    AMPLE,
    GameLatency,
    LatencyError,
    MoveLatency,
    game_latency,
    next_slot,
)
from scara_traj.latency.timed import WaitedGame, game_trajectory
from scara_traj.latency.waiting import WAIT_PLACE, WaitingPoint, WaitingPointSearch

__all__ = [
    "AMPLE",
    "WAIT_PLACE",
    "GameLatency",
    "LatencyError",
    "MoveLatency",
    "WaitedGame",
    "WaitingPoint",
    "WaitingPointSearch",
    "game_latency",
    "game_trajectory",
    "next_slot",
]
