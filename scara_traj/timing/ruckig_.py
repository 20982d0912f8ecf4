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
height during the transit. Torque and payload retention, which ruckig does not model, are
enforced afterwards by a uniform slow-down of the leg, and the result is densely validated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import ruckig

from scara_traj.cell import Workcell
from scara_traj.errors import InfeasibleError
from scara_traj.planner import Leg
from scara_traj.timing.common import (
    fit_and_validate,
    poly_from_ruckig,
    segment_samples,
    slow_down_factor,
)
from scara_traj.trajectory import PolySegment, Trajectory
from scara_traj.validate import LimitSet

GRID = 7
"""Symmetric via speeds tried before refinement."""
REFINE_STEPS = 6
"""Golden-section steps per via speed."""
ARM_SCALE_STEPS = 4
"""Rounds of lowering the arm joints' bounds for torque and payload retention."""
_GOLD = (math.sqrt(5.0) - 1.0) / 2.0
_TOL = 1e-9


@dataclass(frozen=True)
class _Solved:
    duration: float
    traj: ruckig.Trajectory
    dofs: tuple


class _Chain:
    """Evaluates candidate via speeds of one leg, remembering every ruckig solution."""

    def __init__(self, leg: Leg, limits: LimitSet, arm_scale: float = 1.0) -> None:
        self.leg = leg
        self.lim = limits.joints
        self.arm_scale = arm_scale
        scale = np.array([arm_scale, arm_scale, 1.0, 1.0])
        self.vel = self.lim.velocity * scale
        self.acc = self.lim.acceleration * scale**2
        self.jerk = self.lim.jerk * scale**3
        self.kinds = leg.kinds
        self.wp = leg.waypoints
        self._cache: dict[tuple, _Solved | None] = {}
        self._otg = {n: ruckig.Ruckig(n) for n in (1, 2)}
        if "transit" in self.kinds:
            i = self.kinds.index("transit")
            delta = self.wp[i + 1] - self.wp[i]
            delta[2:] = 0.0
            self.line = delta
            moving = np.abs(delta) > 1e-15
            d = np.abs(delta[moving])
            # Bounds of the line coordinate u in [0, 1] so that J1, J2 keep theirs.
            self.u_bounds = (
                float(np.min(self.vel[moving] / d)),
                float(np.min(self.acc[moving] / d)),
                float(np.min(self.jerk[moving] / d)),
            )

    def _bounds(self, dofs: tuple) -> tuple[list[float], list[float], list[float]]:
        v, a, j = [], [], []
        for d in dofs:
            if d == "u":
                bu = self.u_bounds
                v.append(bu[0])
                a.append(bu[1])
                j.append(bu[2])
            else:
                v.append(float(self.lim.velocity[d]))
                a.append(float(self.lim.acceleration[d]))
                j.append(float(self.lim.jerk[d]))
        return v, a, j

    def _solve(self, key: tuple, dofs: tuple, p0, v0, p1, v1) -> _Solved | None:
        if key in self._cache:
            return self._cache[key]
        n = len(dofs)
        inp = ruckig.InputParameter(n)
        inp.current_position = list(p0)
        inp.current_velocity = list(v0)
        inp.current_acceleration = [0.0] * n
        inp.target_position = list(p1)
        inp.target_velocity = list(v1)
        inp.target_acceleration = [0.0] * n
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = self._bounds(dofs)
        traj = ruckig.Trajectory(n)
        try:
            result = self._otg[n].calculate(inp, traj)
        except RuntimeError:
            result = None
        solved = None
        if result in (ruckig.Result.Working, ruckig.Result.Finished) and self._ok(traj, dofs, key):
            solved = _Solved(traj.duration, traj, dofs)
        self._cache[key] = solved
        return solved

    def _ok(self, traj: ruckig.Trajectory, dofs: tuple, key: tuple) -> bool:
        """Position rules from the segment's extrema (ruckig ignores position limits)."""
        kind = key[0]
        for k, j in enumerate(dofs):
            ext = traj.position_extrema[k]
            if j == "u":  # the J1-J2 line must not overshoot its ends
                if ext.min < -_TOL or ext.max > 1.0 + _TOL:
                    return False
            elif (
                ext.min < self.lim.position_min[j] - _TOL
                or ext.max > self.lim.position_max[j] + _TOL
            ):
                return False
        j3 = traj.position_extrema[dofs.index(2)]
        i = self.kinds.index(kind)
        a3, b3 = self.wp[i, 2], self.wp[i + 1, 2]
        if kind == "rise":  # from the pick height (larger J3) up to clearance
            return j3.max <= a3 + _TOL and j3.min >= b3 - _TOL
        if kind == "descend":
            return j3.min >= a3 - _TOL and j3.max <= b3 + _TOL
        return j3.max <= a3 + _TOL  # transit: never below clearance height

    def piece(self, kind: str, v_up: float, v_dn: float) -> _Solved | None:
        i = self.kinds.index(kind)
        a, b = self.wp[i], self.wp[i + 1]
        if kind == "rise":
            return self._solve(("rise", v_up), (2,), [a[2]], [0.0], [b[2]], [-v_up])
        if kind == "descend":
            return self._solve(("descend", v_dn), (2,), [a[2]], [v_dn], [b[2]], [0.0])
        return self._solve(
            ("transit", v_up, v_dn),
            ("u", 2),
            [0.0, a[2]],
            [0.0, -v_up],
            [1.0, b[2]],
            [0.0, v_dn],
        )

    def total(self, v_up: float, v_dn: float) -> float:
        t = 0.0
        for kind in self.kinds:
            s = self.piece(kind, v_up, v_dn)
            if s is None:
                return math.inf
            t += s.duration
        return t


def _golden(f, lo: float, hi: float, steps: int) -> float:
    a, b = lo, hi
    c, d = b - _GOLD * (b - a), a + _GOLD * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(steps):
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - _GOLD * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + _GOLD * (b - a)
            fd = f(d)
    return c if fc <= fd else d


def choose_via_speeds(chain: _Chain, v_max: float) -> tuple[float, float]:
    """Via speeds (v_up, v_dn) in [m/s] minimising the chained duration."""
    has_up = "rise" in chain.kinds and "transit" in chain.kinds
    has_dn = "descend" in chain.kinds and "transit" in chain.kinds
    if not (has_up or has_dn):
        return 0.0, 0.0
    grid = np.linspace(0.0, v_max, GRID)
    step = grid[1] - grid[0]
    vals = [chain.total(v if has_up else 0.0, v if has_dn else 0.0) for v in grid]
    k = int(np.argmin(vals))
    v_up = v_dn = float(grid[k])
    lo, hi = max(grid[k] - step, 0.0), min(grid[k] + step, v_max)
    if has_up:
        v_up = _golden(lambda v: chain.total(v, v_dn if has_dn else 0.0), lo, hi, REFINE_STEPS)
        if chain.total(v_up, v_dn if has_dn else 0.0) > chain.total(float(grid[k]), v_dn):
            v_up = float(grid[k])
    if has_dn:
        v_dn = _golden(lambda v: chain.total(v_up if has_up else 0.0, v), lo, hi, REFINE_STEPS)
        if chain.total(v_up, v_dn) > chain.total(v_up, float(grid[k])):
            v_dn = float(grid[k])
    return (v_up if has_up else 0.0), (v_dn if has_dn else 0.0)


def _chained(chain: _Chain, leg: Leg, v_max: float) -> tuple[list[PolySegment], list[str]]:
    v_up, v_dn = choose_via_speeds(chain, v_max)
    segments: list[PolySegment] = []
    labels: list[str] = []
    for i, kind in enumerate(leg.kinds):
        solved = chain.piece(kind, v_up, v_dn)
        if solved is None:
            raise InfeasibleError(f"ruckig: no profile for the {kind} of {leg.label}")
        offset = np.array(leg.waypoints[i], dtype=float)
        basis = np.zeros((4, len(solved.dofs)))
        for k, d in enumerate(solved.dofs):
            if d == "u":
                basis[:, k] = chain.line
            else:
                basis[d, k] = 1.0
                offset[d] = 0.0
        segments.append(poly_from_ruckig(solved.traj, offset, basis))
        labels.append(f"{kind} {leg.label}")
    return segments, labels


def time_leg_ruckig(leg: Leg, work: Workcell, limits: LimitSet) -> Trajectory:
    """Jerk-limited timing of ``leg``, densely validated.

    Where the transit breaks the torque or payload-retention limit, the arm joints' (J1, J2)
    bounds are lowered as a slow-down of their motion alone would (velocity × λ, acceleration
    × λ², jerk × λ³) until it does not; J3's vertical moves keep their full bounds. What
    remains is cured by a uniform slow-down of the leg.

    Raises:
        InfeasibleError: when no chained profile keeps the position rules, or none stays
            valid after slowing down.
    """
    v_max = float(limits.joints.velocity[2])
    scale = 1.0
    segments, labels = _chained(_Chain(leg, limits), leg, v_max)
    if "transit" in leg.kinds:
        k = leg.kinds.index("transit")
        for _ in range(ARM_SCALE_STEPS):
            samples = segment_samples(segments[k], leg.carrying)
            lam = slow_down_factor(work, limits, samples, True)
            if lam >= 1.0:
                break
            scale *= lam
            segments, labels = _chained(_Chain(leg, limits, scale), leg, v_max)
    traj, _ = fit_and_validate(leg, segments, labels, work, limits, "ruckig", True)
    return traj
