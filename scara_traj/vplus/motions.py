"""What the controller does on each motion: V+'s own profiles, slowed where the seed timing is.

V+ executes its own motion profiles, so a V+ program can run one of the two stop-and-go
timings of the report (:mod:`scara_traj.timing.baseline`), never toppra's or ruckig's:

* ``seed``: every piece a joint-interpolated motion with a trapezoidal velocity
  (``ACCEL`` profile 0);
* ``seed-scurve``: the same with an S-curve (``ACCEL`` profile 1, configured at the robot's
  jerk limits).

A method runs as its family's baseline (the registry's ``baseline`` field). Where the seed
timing slows a piece down uniformly by a factor λ (for a torque or payload-retention limit,
which do not scale with the speed factor K), the program writes ``SPEED 100·K·λ`` for that
motion and ``ACCEL (p) 100·λ, 100·λ``: with ``SCALE.ACCEL`` enabled the controller scales
acceleration by the program speed, so velocity becomes K·λ and acceleration K·λ² of the
maximum — exactly the slowed trapezoid (docs/vplus.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scara_traj.errors import ParameterError
from scara_traj.planner import Leg
from scara_traj.timing import LegCache
from scara_traj.timing.common import scurve_line, trapezoid_line
from scara_traj.timing.registry import get_method

FAMILIES: dict[str, int] = {"seed": 0, "seed-scurve": 1}
"""The V+-expressible timings and their ``ACCEL`` profile number."""
PROFILE_TEXT: dict[str, str] = {"seed": "trapezoidal", "seed-scurve": "S-curve"}
"""How the docs and messages name each family's profile."""
PIECES: tuple[str, ...] = ("rise", "transit", "descend")
"""The pieces of a leg, in order; V+ ``DEPART``, ``APPRO`` and ``MOVE``."""
DIGITS = 4
"""Decimals of the SPEED and ACCEL percentages the programs write."""
UNSLOWED = 1.0 - 1e-9
"""A factor at or above this is written as no slow-down."""


def family_of(method: str) -> str:
    """The V+-expressible timing a method runs as: its registry baseline.

    Raises:
        ParameterError: for an unknown method, or one whose baseline V+ cannot run.
    """
    family = get_method(method).baseline
    if family not in FAMILIES:
        raise ParameterError(f"V+ timing (baseline of {method})", family, FAMILIES)
    return family


def floor_percent(value: float) -> float:
    """``value`` [%] rounded down to :data:`DIGITS` decimals (a slower motion stays inside
    every limit the seed timing respects)."""
    scale = 10.0**DIGITS
    return math.floor(value * scale + 1e-7) / scale


@dataclass(frozen=True)
class Motion:
    """One V+ motion of a leg, as the seed timing has it.

    Attributes:
        kind: ``rise`` (``DEPART``), ``transit`` (``APPRO``) or ``descend`` (``MOVE``).
        factor: Uniform time-scaling factor λ in (0, 1] the seed timing applied.
        duration_s: Duration of the timed piece [s].
    """

    kind: str
    factor: float
    duration_s: float

    def __post_init__(self) -> None:
        if self.kind not in PIECES:
            raise ValueError(f"motion kind must be one of {', '.join(PIECES)} ({self.kind!r})")
        if not (0.0 < self.factor <= 1.0 + 1e-9):
            raise ValueError(f"motion factor must be in (0, 1] (got {self.factor!r})")

    @property
    def slowed(self) -> bool:
        """Whether the program slows this motion down."""
        return self.factor < UNSLOWED


def leg_motions(leg: Leg, cache: LegCache) -> tuple[Motion, ...]:
    """The motions of ``leg`` timed by ``cache`` (a ``seed`` or ``seed-scurve`` cache).

    Each piece's factor is the duration of the unslowed piece (at the cache's limits) over
    the timed piece's: the seed timing only ever scales a piece uniformly.

    Raises:
        ParameterError: for a cache of a method V+ cannot run.
        InfeasibleError: when the leg has no valid timing.
    """
    if cache.method not in FAMILIES:
        raise ParameterError("V+ timing", cache.method, FAMILIES)
    traj = cache.leg(leg)
    timed = [s for s, i in zip(traj.segments, traj.info, strict=True) if i.kind in PIECES]
    if len(timed) != len(leg.kinds):
        raise ValueError(f"{leg.label}: the seed timing has {len(timed)} pieces")
    line = scurve_line if cache.method == "seed-scurve" else trapezoid_line
    out = []
    for i, (kind, seg) in enumerate(zip(leg.kinds, timed, strict=True)):
        base = line(leg.waypoints[i], leg.waypoints[i + 1], cache.limits)
        factor = min(1.0, base.duration_s / seg.duration_s)
        out.append(Motion(kind, factor, seg.duration_s))
    return tuple(out)


def speed_lines(factor: float, speed: float, family: str) -> list[str]:
    """The V+ lines slowing the next motion down by ``factor`` (none when not slowed).

    Args:
        factor: Time-scaling factor λ in (0, 1].
        speed: The program's speed factor K in (0, 1].
        family: ``seed`` or ``seed-scurve``.
    """
    if factor >= UNSLOWED:
        return []
    pct = floor_percent(100.0 * factor)
    return [
        f"SPEED {floor_percent(100.0 * speed * factor):.{DIGITS}f}  ; this motion only",
        f"ACCEL ({FAMILIES[family]}) {pct:.{DIGITS}f}, {pct:.{DIGITS}f}",
    ]


def reset_line(family: str) -> str:
    """The ``ACCEL`` line restoring full acceleration after a slowed motion."""
    return f"ACCEL ({FAMILIES[family]}) 100, 100"


__all__ = [
    "DIGITS",
    "FAMILIES",
    "PIECES",
    "PROFILE_TEXT",
    "Motion",
    "family_of",
    "floor_percent",
    "leg_motions",
    "reset_line",
    "speed_lines",
]
