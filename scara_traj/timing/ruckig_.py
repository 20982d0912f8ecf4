"""Jerk-limited timing of a leg with ruckig, as chained state-to-state segments.

The PyPI ruckig computes no offline intermediate waypoints and ignores position limits, so a
leg ``rise → transit → descent`` is three ruckig problems chained by their boundary states:

* rise: J3 alone, from rest at the pick height to clearance height, arriving moving up at
  ``v_up``;
* transit: J1, J2 rest to rest while J3 leaves clearance height moving up at ``v_up``, turns
  above it, and comes back down through it at ``v_dn`` (time-synchronised);
* descent: J3 alone, from ``v_dn`` down to rest at the place.

J1 and J2 are at rest whenever the tool is below clearance height, so the vertical rule holds
by construction. The via speeds ``(v_up, v_dn)`` are chosen by a bounded search that
minimises the leg's duration; a candidate is rejected when a segment's position extrema
(from ruckig) leave the joint ranges, overshoot the pick height, or dip below clearance
height during the transit.

Torque and payload retention, which ruckig does not model, are handled by several strategies,
each a candidate; :func:`time_leg_ruckig` keeps the fastest that passes dense validation
(docs/timing.md):

* ``grouped``: J3's force depends on its own acceleration alone (docs/models.md), so its
  exact (asymmetric) acceleration bounds come from the torque model and ruckig enforces them
  on every piece; the arm joints' (J1, J2) bounds get one scale factor, the largest that
  keeps the transit inside its torque and retention limits (a short search);
* ``global``: J3 at its full bounds, the arm joints' bounds lowered until the transit is
  inside its limits, the rest cured by a uniform slow-down of the leg;
* ``grouped-blended``, ``global-blended``: either one with J1, J2 overlapping the rise and
  the descent (:func:`~scara_traj.timing.ruckig_chain.overlap_profiles`);
* ``stop-and-go``: the ``seed-scurve`` profile itself, every piece rest to rest (jerk-limited,
  the same family), which makes ruckig never slower than ``seed-scurve``.

At about 700 lines this module is longer than the others: the chain (``Chain``, the via-speed
search, the blended overlap) and the torque strategies built on it share its private state
(``_Runs`` caches chained timings per bound set), so they stay in one module rather than
exporting those internals.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property, partial

import numpy as np

from scara_traj.cell import Workcell
from scara_traj.errors import InfeasibleError
from scara_traj.planner import Leg
from scara_traj.timing.baseline import stop_and_go_pieces
from scara_traj.timing.common import (
    fit_and_validate,
    gravity_torques,
    segment_samples,
    slow_down_factor,
)
from scara_traj.timing.context import TimingContext
from scara_traj.timing.ruckig_chain import (
    ARM_SCALE_STEPS,
    Chain,
    check_pieces,
    choose_via_speeds,
    j3_acceleration_bounds,
    overlap_profiles,
    piece_segment,
)
from scara_traj.trajectory import PolySegment, Samples, Segment, Trajectory
from scara_traj.validation import LimitSet
from scara_traj.validation.quantities import Quantities

CANDIDATES: tuple[str, ...] = (
    "split",
    "split-blended",
    "grouped",
    "grouped-blended",
    "global",
    "global-blended",
    "stop-and-go",
)
"""The torque strategies :func:`time_leg_ruckig` chooses from, in order of preference on a
tie (docs/timing.md)."""


@dataclass(frozen=True)
class Candidate:
    """One torque strategy's timing of a leg.

    Attributes:
        name: The strategy, one of :data:`CANDIDATES`.
        trajectory: The leg, densely validated.
    """

    name: str
    trajectory: Trajectory

    def __post_init__(self) -> None:
        if self.name not in CANDIDATES:
            raise ValueError(f"unknown ruckig candidate {self.name!r}")

    @property
    def duration_s(self) -> float:
        """Duration of the leg [s]."""
        return self.trajectory.duration_s


_Bounds = tuple[float, tuple[float, float] | None, tuple[float, float]]
"""A chain's bounds: arm scale, J3 acceleration range (None: full), line acceleration scales."""


class _Timed:
    """One chain's timing of the leg: its via speeds chosen (every piece has a profile), its
    pieces converted to joint-space segments when first asked for (the search rounds of the
    strategies look at the transit alone)."""

    def __init__(self, chain: Chain, leg: Leg, v_max: float) -> None:
        self.chain, self.leg = chain, leg
        self.vias = choose_via_speeds(chain, v_max)
        check_pieces(chain, leg, *self.vias)
        self.kinds = list(leg.kinds)
        self._segments: dict[str, PolySegment] = {}

    def segment(self, kind: str) -> PolySegment:
        if kind not in self._segments:
            self._segments[kind] = piece_segment(self.chain, self.leg, kind, *self.vias)
        return self._segments[kind]

    def segments(self) -> list[PolySegment]:
        return [self.segment(kind) for kind in self.kinds]

    @property
    def duration_s(self) -> float:
        """The duration [s] of :meth:`segments`, from the pieces' profiles (nothing converted)."""
        return sum(self.chain.piece(kind, *self.vias).duration for kind in self.kinds)


class _Runs:
    """Chained timings of one leg by their bounds, each computed once (strategies share), and
    what the strategies ask of each (the transit's samples and slow-downs), also once."""

    def __init__(self, leg: Leg, work: Workcell, limits: LimitSet) -> None:
        self.leg, self.work, self.limits = leg, work, limits
        self._done: dict[_Bounds, _Timed] = {}
        self._j3_pieces: dict = {}  # the J3-only pieces, shared by every chain of the leg
        self._samples: dict[int, tuple[Samples, Quantities]] = {}
        self._factors: dict[tuple[int, str], float | tuple[float, float]] = {}

    def timed(self, bounds: _Bounds) -> _Timed:
        if bounds not in self._done:
            chain = Chain(self.leg, self.limits, *bounds, j3_pieces=self._j3_pieces)
            v_max = float(self.limits.joints.velocity[2])
            self._done[bounds] = _Timed(chain, self.leg, v_max)
        return self._done[bounds]

    def transit_samples(self, timed: _Timed) -> tuple[Samples, Quantities]:
        """The dense samples of the transit of ``timed`` and their torques and retention
        accelerations (computed once: every slow-down of the transit or of a part of it
        reads them)."""
        # Keyed by identity: every _Timed stays alive in self._done.
        if id(timed) not in self._samples:
            samples = segment_samples(timed.segment("transit"), self.leg.carrying)
            self._samples[id(timed)] = (samples, Quantities.of(samples, self.work, self.limits))
        return self._samples[id(timed)]

    def factor(self, samples: Samples, quantities: Quantities | None = None) -> float:
        """Uniform slow-down ``samples`` need (1 when inside every limit); ``quantities``:
        their torques and retention accelerations, if known."""
        return slow_down_factor(
            self.work, self.limits, samples, True, quantities=quantities, gravity=self.gravity
        )

    @cached_property
    def gravity(self) -> np.ndarray:
        """:func:`gravity_torques` of the leg's limits (the same at every pose: once a leg)."""
        return gravity_torques(self.work, self.limits, np.asarray(self.leg.waypoints[0], float))

    def transit_factor(self, timed: _Timed) -> float:
        """Uniform slow-down the transit of ``timed`` needs (computed once)."""
        key = (id(timed), "all")
        if key not in self._factors:
            self._factors[key] = self.factor(*self.transit_samples(timed))
        return self._factors[key]  # type: ignore[return-value]

    def phase_factors(self, timed: _Timed) -> tuple[float, float]:
        """:func:`_phase_factors` of ``timed`` (computed once)."""
        key = (id(timed), "phases")
        if key not in self._factors:
            self._factors[key] = _phase_factors(self, timed)
        return self._factors[key]  # type: ignore[return-value]


def _lowered(runs: _Runs, j3_acc: tuple[float, float] | None) -> _Timed:
    """The arm joints' bounds lowered as a slow-down of their motion alone would (velocity
    × λ, acceleration × λ², jerk × λ³) until the transit is inside its limits, for at most
    :data:`ARM_SCALE_STEPS` rounds; J3 within ``j3_acc`` (None: its full bounds)."""
    scale = 1.0
    timed = runs.timed((scale, j3_acc, (1.0, 1.0)))
    if "transit" in runs.leg.kinds:
        for _ in range(ARM_SCALE_STEPS):
            lam = runs.transit_factor(timed)
            if lam >= 1.0:
                break
            scale *= lam
            timed = runs.timed((scale, j3_acc, (1.0, 1.0)))
    return timed


def _phase_factors(runs: _Runs, timed: _Timed) -> tuple[float, float]:
    """Slow-downs the accelerating and the braking part of the transit need, each alone
    (1 when inside every limit): the samples where J1, J2 accelerate along their line, and
    those where they brake."""
    samples, quantities = runs.transit_samples(timed)
    along = samples.qdd @ timed.chain.line
    factors = []
    for mask in (along > 0.0, along < 0.0):
        if not np.any(mask):
            factors.append(1.0)
            continue
        part = Samples(
            samples.t[mask],
            samples.q[mask],
            samples.qd[mask],
            samples.qdd[mask],
            samples.qddd[mask],
            samples.magnet[mask],
        )
        part_quantities = Quantities(quantities.torque[mask], quantities.retention[mask])
        factors.append(runs.factor(part, part_quantities))
    return factors[0], factors[1]


def _split(runs: _Runs, j3_acc: tuple[float, float] | None) -> _Timed:
    """The arm joints keep their velocity and jerk bounds; the line's acceleration bound is
    lowered separately for accelerating and for braking, each by what that part of the
    transit needs (torque and retention grow with the acceleration as a slow-down's square),
    for at most :data:`ARM_SCALE_STEPS` rounds; J3 within ``j3_acc``."""
    u_acc = (1.0, 1.0)
    timed = runs.timed((1.0, j3_acc, u_acc))
    if "transit" not in runs.leg.kinds:
        return timed
    # ``grouped`` starts from this chain and asks for its whole transit's slow-down: where
    # that is 1, so is each phase's (a part of the samples needs no more than all of them).
    if runs.transit_factor(timed) >= 1.0:
        return timed
    for _ in range(ARM_SCALE_STEPS):
        f_acc, f_brake = runs.phase_factors(timed)
        if f_acc >= 1.0 and f_brake >= 1.0:
            break
        u_acc = (u_acc[0] * f_acc**2, u_acc[1] * f_brake**2)
        timed = runs.timed((1.0, j3_acc, u_acc))
    return timed


def _stop_and_go(runs: _Runs, pieces: list[PolySegment]) -> list[Segment]:
    """The ``seed-scurve`` timing of ``pieces``: each slowed down alone where it breaks a
    torque or retention limit, as a lower V+ ``SPEED`` on that motion would (no settling)."""
    segments: list[Segment] = []
    for seg in pieces:
        lam = runs.factor(segment_samples(seg, runs.leg.carrying))
        segments.append(seg.time_scaled(lam) if lam < 1.0 else seg)
    return segments


@dataclass(frozen=True)
class _Build:
    """One strategy's timing before validation: its duration [s], known from the ruckig
    profiles, and ``make`` for its segments and their kinds (converted only for the builds
    that get validated)."""

    name: str
    duration_s: float
    make: Callable[[], tuple[list[Segment], list[str]]]


def _total_s(segments: list[Segment] | list[PolySegment]) -> float:
    return sum(seg.duration_s for seg in segments)


def _builds(runs: _Runs) -> tuple[list[_Build], list[Exception]]:
    """Every chained strategy's unvalidated pieces, in :data:`CANDIDATES` order, and the
    errors of those that found none. A strategy that arrives at the same bounds as an
    earlier one (no torque or retention limit binding) is the same timing and is listed
    once, under the earlier name."""
    leg, work, limits = runs.leg, runs.work, runs.limits
    builds: list[_Build] = []
    errors: list[Exception] = []
    strategies: list[tuple[str, Callable[[], _Timed]]] = []
    try:
        j3_acc = j3_acceleration_bounds(work, limits, leg.carrying, leg.waypoints[0])
    except InfeasibleError as err:
        errors.append(err)
    else:
        a3 = float(limits.joints.acceleration[2])
        if j3_acc == (-a3, a3):
            j3_acc_key = None  # the force limit does not bind: the same chains as global
        else:
            j3_acc_key = j3_acc
        strategies.append(("split", lambda: _split(runs, j3_acc_key)))
        strategies.append(("grouped", lambda: _lowered(runs, j3_acc_key)))
    strategies.append(("global", lambda: _lowered(runs, None)))
    seen: set[int] = set()
    for name, strategy in strategies:
        try:
            timed = strategy()
        except InfeasibleError as err:
            errors.append(err)
            continue
        if id(timed) in seen:
            continue
        seen.add(id(timed))
        builds.append(_Build(name, timed.duration_s, partial(_chained_build, timed)))
        plan = overlap_profiles(timed.chain, leg, work, *timed.vias)
        if plan is not None:
            make = partial(plan.segments, timed.chain, timed.segment)
            builds.append(_Build(f"{name}-blended", plan.duration_s, make))
    return builds, errors


def _chained_build(timed: _Timed) -> tuple[list[Segment], list[str]]:
    """The segments of a chained timing and their kinds."""
    return list(timed.segments()), list(timed.kinds)


def ruckig_candidates(
    leg: Leg, work: Workcell, limits: LimitSet, exhaustive: bool = True
) -> tuple[Candidate, ...]:
    """The valid timings of ``leg`` by the torque strategies of :data:`CANDIDATES`.

    Each strategy's pieces go through dense validation (``fit_and_validate``: a uniform
    slow-down where a limit is still broken); strategies that find no profile or stay
    invalid are left out.

    Args:
        leg: The leg.
        work: Robot and cell.
        limits: Limits at the chosen speed and payload.
        exhaustive: Validate every strategy. Without it, strategies are validated shortest
            first and one is skipped when its unvalidated duration already reaches the best
            valid one (validation only slows down), so only the fastest is sure to be there.

    Returns:
        The valid candidates, in :data:`CANDIDATES` order.

    Raises:
        InfeasibleError: when no strategy yields a valid timing (the first reason).
    """
    runs = _Runs(leg, work, limits)
    builds, errors = _builds(runs)
    order = {name: k for k, name in enumerate(CANDIDATES)}
    if not exhaustive:
        builds.sort(key=lambda b: (b.duration_s, order[b.name]))
    found: list[Candidate] = []
    best = math.inf

    def consider(build: _Build) -> None:
        nonlocal best
        if not exhaustive and build.duration_s >= best:
            return
        segments, kinds = build.make()
        name = build.name
        try:
            traj, _ = fit_and_validate(leg, segments, kinds, work, limits, "ruckig", True)
        except InfeasibleError as err:
            errors.append(err)
            return
        found.append(Candidate(name, traj))
        best = min(best, traj.duration_s)

    for build in builds:
        consider(build)
    # Last: its pieces before their slow-downs already bound its duration from below.
    pieces = stop_and_go_pieces(leg, limits, scurve=True)
    if exhaustive or _total_s(pieces) < best:
        try:
            segments = _stop_and_go(runs, pieces)
        except InfeasibleError as err:
            errors.append(err)
        else:
            kinds = list(leg.kinds)
            consider(_Build("stop-and-go", _total_s(segments), lambda: (segments, kinds)))
    if not found:
        raise errors[0] if errors else InfeasibleError(f"ruckig: no profile for {leg.label}")
    return tuple(sorted(found, key=lambda c: order[c.name]))


def best_candidate(candidates: tuple[Candidate, ...]) -> Candidate:
    """The fastest candidate; on a tie, the first in :data:`CANDIDATES` order."""
    return min(candidates, key=lambda c: (c.duration_s, CANDIDATES.index(c.name)))


def time_leg_ruckig(
    leg: Leg, work: Workcell, limits: LimitSet, context: TimingContext | None = None
) -> Trajectory:
    """Jerk-limited timing of ``leg``, densely validated: the fastest of the torque
    strategies (:data:`CANDIDATES`, :func:`ruckig_candidates`).

    The ``stop-and-go`` candidate is the ``seed-scurve`` timing of the leg, so the result is
    never slower than ``seed-scurve``. ``context`` is unused (the registry's signature).

    Raises:
        InfeasibleError: when no strategy yields a valid timing.
    """
    return best_candidate(ruckig_candidates(leg, work, limits, exhaustive=False)).trajectory
