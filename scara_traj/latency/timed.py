"""A whole game with the players' think times as one validated trajectory (docs/latency.md).

Each move starts when the previous placement ends (its magnet-off dwell; the game start for
the first move) and the player answers ``think_s`` later. Reactive, the robot waits on the
circle it has just placed on (a ``wait`` hold at pick height, magnet off), then does the job.
Pre-positioned, it fetches the pawn at once: if the answer comes before it leaves the slot it
goes straight to the circle; otherwise it carries the pawn up to the waiting point, holds it
there (a ``wait`` hold at clearance height, magnet on) until the answer and, once it is at the
point, carries it down onto the circle. The game ends with the rise from the last circle.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from scara_traj.cell import Workcell
from scara_traj.config.cell import circle_name
from scara_traj.errors import InvalidMoveError, ParameterError
from scara_traj.latency.moves import GameLatency, game_latency
from scara_traj.latency.waiting import WAIT_PLACE, WaitingPointSearch
from scara_traj.planner import Station, make_leg, station_of
from scara_traj.tasks import SlotPolicy
from scara_traj.timing import LegCache
from scara_traj.trajectory import PolySegment, SegmentInfo, Trajectory, concatenate
from scara_traj.validation import LimitSet, require_valid


@dataclass(frozen=True)
class WaitedGame:
    """A game timed with think times.

    Attributes:
        trajectory: The whole game, densely validated.
        latency: The moves' latencies (the model of :mod:`scara_traj.latency.moves`).
        think_s: Each move's think time [s].
        prepositioned: Whether the robot pre-positions.
        input_s: When each answer comes, from the trajectory start [s].
        release_s: When each pawn's magnet-off dwell ends [s].
    """

    trajectory: Trajectory
    latency: GameLatency
    think_s: tuple[float, ...]
    prepositioned: bool
    input_s: tuple[float, ...]
    release_s: tuple[float, ...]

    @property
    def latencies_s(self) -> tuple[float, ...]:
        """Each move's latency as measured on the trajectory [s]."""
        return tuple(r - i for r, i in zip(self.release_s, self.input_s, strict=True))


class _Builder:
    """Appends legs, dwells and holds; keeps the running time."""

    def __init__(self, work: Workcell, cache: LegCache) -> None:
        self.work, self.cache = work, cache
        self.parts: list[Trajectory] = []
        self.t = 0.0
        self.jerk = cache.timing_method.jerk_limited

    def leg(
        self, src: Station, dst: Station, src_down: bool, dst_down: bool, carrying: bool
    ) -> None:
        leg = make_leg(src, dst, src_down=src_down, dst_down=dst_down, carrying=carrying)
        self._add(replace(self.cache.leg(leg), events=()))

    def dwell(self, kind: str, place: Station) -> None:
        d = self.work.cell.dwell_s
        at = (place.name, place.x_m, place.y_m)
        self._add(Trajectory.dwell(place.q_pick, kind, at, d, self.cache.method, self.jerk))

    def hold(self, q: np.ndarray, name: str, duration_s: float, carrying: bool) -> None:
        if duration_s > 0:
            info = SegmentInfo("wait", name, name, carrying)
            seg = PolySegment.hold(q, duration_s)
            self._add(Trajectory((seg,), (info,), (), self.cache.method, self.jerk))

    def _add(self, part: Trajectory) -> None:
        self.parts.append(part)
        self.t += part.duration_s


def game_trajectory(
    work: Workcell,
    moves: Sequence[int],
    cache: LegCache,
    limits: LimitSet,
    think_s: float | Sequence[float],
    prepositioned: bool = True,
    policy: str | SlotPolicy = "seed",
    search: WaitingPointSearch | None = None,
) -> WaitedGame:
    """Time a game with think times, with or without pre-positioning, as one trajectory.

    Args:
        work: Robot and cell.
        moves: Circle numbers in play order.
        cache: Leg timings of the method and limits (``limits`` must be the cache's).
        limits: The limits the game is validated against.
        think_s: Think time before each move [s], one for all or one per move; finite.
        prepositioned: Pre-position (else the report's reactive behaviour).
        policy: Slot policy (its choice must not depend on the circle).
        search: Waiting-point search to reuse.

    Raises:
        InvalidMoveError: for an illegal transcript or bad think times.
        LatencyError: for a slot policy that needs the circle.
        LimitViolation: should the assembled game fail validation.
    """
    if cache.limits is not limits or cache.work is not work:
        raise ValueError("game_trajectory: the cache belongs to other limits or another cell")
    latency = game_latency(work, moves, cache, policy, search)
    n = len(latency.moves)
    if n == 0:
        raise InvalidMoveError("a game trajectory needs at least one move")
    if isinstance(think_s, int | float):
        think = (float(think_s),) * n
    else:
        think = tuple(float(t) for t in think_s)
    if len(think) != n or not all(math.isfinite(t) and t >= 0 for t in think):
        raise ParameterError(
            "think_s",
            think_s,
            problem=f"think times must be {n} finite values >= 0 s, one per move (got {think_s!r})",
        )
    b = _Builder(work, cache)
    cur, down = station_of(work, work.cell.start), False
    inputs: list[float] = []
    releases: list[float] = []
    for m, tau in zip(latency.moves, think, strict=True):
        t0 = b.t
        inputs.append(t0 + tau)
        spot, target = station_of(work, m.slot), station_of(work, circle_name(m.circle))
        if not prepositioned:
            b.hold(cur.q_pick if down else cur.q_clear, cur.name, tau, False)
        b.leg(cur, spot, down, True, False)
        b.dwell("magnet_on", spot)
        if prepositioned and tau > m.leave_s:
            b.leg(spot, m.wait.place, True, False, True)
            b.hold(m.wait.place.q_clear, WAIT_PLACE, t0 + tau - b.t, True)
            b.leg(m.wait.place, target, False, True, True)
        else:
            b.leg(spot, target, True, True, True)
        b.dwell("magnet_off", target)
        releases.append(b.t)
        cur, down = target, True
    b.leg(cur, cur, True, False, False)
    whole = concatenate(b.parts)
    # The waiting point is where the tool holds, not where it goes down: it is no place a
    # pawn may stand on (Trajectory.places), so it is left out.
    traj = replace(whole, places=tuple(p for p in whole.places if p[0] != WAIT_PLACE))
    require_valid(traj, work, limits)
    return WaitedGame(traj, latency, think, prepositioned, tuple(inputs), tuple(releases))
