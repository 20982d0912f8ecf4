"""Chains of ruckig state-to-state segments along a leg's via-points: the via-point speeds
(golden section), one joint's motion with the others synchronised, the J3 acceleration that
the torque and retention bounds leave, the overlap of the rise and the transit.
(:mod:`scara_traj.timing.ruckig_` builds the candidates of a leg from them.)"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import ruckig

from scara_traj.cell import Workcell
from scara_traj.dynamics import closed_form_torques
from scara_traj.errors import InfeasibleError
from scara_traj.planner import Leg
from scara_traj.timing.common import (
    poly_from_ruckig,
)
from scara_traj.trajectory import PolySegment
from scara_traj.validation import LimitSet

GRID = 7
"""Symmetric via speeds tried before refinement."""
REFINE_STEPS = 6
"""Golden-section steps per via speed."""
ARM_SCALE_STEPS = 4
"""Rounds of lowering the arm joints' bounds for torque and payload retention."""
TORQUE_MARGIN = 1.0 - 1e-4
"""Fraction of J3's force limit its acceleration bounds are derived for (rounding room)."""
_GOLD = (math.sqrt(5.0) - 1.0) / 2.0
_TOL = 1e-9


@dataclass(frozen=True)
class _Solved:
    duration: float
    traj: ruckig.Trajectory
    dofs: tuple


class Chain:
    """Evaluates candidate via speeds of one leg, remembering every ruckig solution."""

    def __init__(
        self,
        leg: Leg,
        limits: LimitSet,
        arm_scale: float = 1.0,
        j3_acc: tuple[float, float] | None = None,
        u_acc: tuple[float, float] = (1.0, 1.0),
        j3_pieces: dict[tuple, _Solved | None] | None = None,
    ) -> None:
        """``j3_pieces``: where the J3-only pieces (rise, descent) are remembered, shared by
        the chains of one leg and limit set (they depend on J3's bounds alone, which are part
        of the key); default: this chain's own."""
        self.leg = leg
        self.lim = limits.joints
        self.arm_scale = arm_scale
        scale = np.array([arm_scale, arm_scale, 1.0, 1.0])
        self.vel = self.lim.velocity * scale
        self.acc = self.lim.acceleration * scale**2
        self.jerk = self.lim.jerk * scale**3
        a3 = float(self.lim.acceleration[2])
        self.j3_acc = (-a3, a3) if j3_acc is None else (float(j3_acc[0]), float(j3_acc[1]))
        self.kinds = leg.kinds
        self.wp = leg.waypoints
        self._cache: dict[tuple, _Solved | None] = {}
        self._j3_pieces = {} if j3_pieces is None else j3_pieces
        self._otg = {n: ruckig.Ruckig(n) for n in (1, 2)}
        self._inputs: dict[tuple, ruckig.InputParameter] = {}
        # J3 at each piece's ends (its first piece of a kind, as kinds.index finds it) and
        # every joint's range with the tolerance, as floats: read on every ruckig solution.
        self._j3_ends: dict[str, tuple[float, float]] = {}
        for i, kind in enumerate(self.kinds):
            self._j3_ends.setdefault(kind, (float(self.wp[i, 2]), float(self.wp[i + 1, 2])))
        self._ranges = [
            (float(lo) - _TOL, float(hi) + _TOL)
            for lo, hi in zip(self.lim.position_min, self.lim.position_max, strict=True)
        ]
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
            # Accelerating and braking along the line may get different bounds.
            self.u_acc = (-self.u_bounds[1] * u_acc[1], self.u_bounds[1] * u_acc[0])

    def _bounds(self, dofs: tuple) -> tuple[list[float], list[float], list[float], list[float]]:
        """(velocity, max acceleration, min acceleration, jerk) bounds of ``dofs``."""
        v, a, a_min, j = [], [], [], []
        for d in dofs:
            if d == "u":
                v.append(self.u_bounds[0])
                a.append(self.u_acc[1])
                a_min.append(self.u_acc[0])
                j.append(self.u_bounds[2])
            elif d == 2:
                v.append(float(self.lim.velocity[d]))
                a.append(self.j3_acc[1])
                a_min.append(self.j3_acc[0])
                j.append(float(self.lim.jerk[d]))
            else:
                v.append(float(self.lim.velocity[d]))
                a.append(float(self.lim.acceleration[d]))
                a_min.append(-float(self.lim.acceleration[d]))
                j.append(float(self.lim.jerk[d]))
        return v, a, a_min, j

    def _input(self, dofs: tuple) -> ruckig.InputParameter:
        """ruckig's input of ``dofs`` with their bounds and the zero boundary accelerations
        set (once: every problem of these dofs shares them); a problem sets its boundary
        positions and velocities, the only fields that change (ruckig's profiles depend on
        the input's values alone, not on its history)."""
        inp = self._inputs.get(dofs)
        if inp is None:
            n = len(dofs)
            inp = self._inputs[dofs] = ruckig.InputParameter(n)
            inp.current_acceleration = [0.0] * n
            inp.target_acceleration = [0.0] * n
            bounds = self._bounds(dofs)
            inp.max_velocity, inp.max_acceleration, inp.min_acceleration, inp.max_jerk = bounds
        return inp

    def _solve(self, key: tuple, dofs: tuple, p0, v0, p1, v1) -> _Solved | None:
        if key in self._cache:
            return self._cache[key]
        if dofs == (2,):  # J3 alone: the same for every chain with J3's bounds
            shared = (key, self.j3_acc)
            if shared in self._j3_pieces:
                solved = self._j3_pieces[shared]
                self._cache[key] = solved
                return solved
        n = len(dofs)
        inp = self._input(dofs)
        inp.current_position = list(p0)
        inp.current_velocity = list(v0)
        inp.target_position = list(p1)
        inp.target_velocity = list(v1)
        traj = ruckig.Trajectory(n)
        try:
            result = self._otg[n].calculate(inp, traj)
        except RuntimeError:
            result = None
        solved = None
        if result in (ruckig.Result.Working, ruckig.Result.Finished) and self._ok(traj, dofs, key):
            solved = _Solved(traj.duration, traj, dofs)
        self._cache[key] = solved
        if dofs == (2,):
            self._j3_pieces[(key, self.j3_acc)] = solved
        return solved

    def _ok(self, traj: ruckig.Trajectory, dofs: tuple, key: tuple) -> bool:
        """Position rules from the segment's extrema (ruckig ignores position limits)."""
        kind = key[0]
        extrema = traj.position_extrema  # each read builds the list anew
        for k, j in enumerate(dofs):
            ext = extrema[k]
            if j == "u":  # the J1-J2 line must not overshoot its ends
                if ext.min < -_TOL or ext.max > 1.0 + _TOL:
                    return False
            else:
                lo, hi = self._ranges[j]
                if ext.min < lo or ext.max > hi:
                    return False
        j3 = extrema[dofs.index(2)]
        a3, b3 = self._j3_ends[kind]
        if kind == "rise":  # from the pick height (larger J3) up to clearance
            return j3.max <= a3 + _TOL and j3.min >= b3 - _TOL
        if kind == "descend":
            return j3.min >= a3 - _TOL and j3.max <= b3 + _TOL
        return j3.max <= a3 + _TOL  # transit: never below clearance height

    def piece(self, kind: str, v_up: float, v_dn: float) -> _Solved | None:
        if kind == "rise":
            key: tuple = ("rise", v_up)
        elif kind == "descend":
            key = ("descend", v_dn)
        else:
            key = ("transit", v_up, v_dn)
        if key in self._cache:  # the via-speed search asks for most pieces many times
            return self._cache[key]
        a3, b3 = self._j3_ends[kind]
        if kind == "rise":
            return self._solve(key, (2,), [a3], [0.0], [b3], [-v_up])
        if kind == "descend":
            return self._solve(key, (2,), [a3], [v_dn], [b3], [0.0])
        return self._solve(key, ("u", 2), [0.0, a3], [0.0, -v_up], [1.0, b3], [0.0, v_dn])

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


def choose_via_speeds(chain: Chain, v_max: float) -> tuple[float, float]:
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


def check_pieces(chain: Chain, leg: Leg, v_up: float, v_dn: float) -> None:
    """Raise :class:`InfeasibleError` when a piece of the chain at these via speeds has no
    profile (before any piece is converted, :func:`piece_segment`)."""
    for kind in leg.kinds:
        if chain.piece(kind, v_up, v_dn) is None:
            raise InfeasibleError(f"ruckig: no profile for the {kind} of {leg.label}")


def piece_segment(chain: Chain, leg: Leg, kind: str, v_up: float, v_dn: float) -> PolySegment:
    """The ``kind`` piece of the chain at these via speeds as a joint-space segment.

    Raises:
        InfeasibleError: when the piece has no profile.
    """
    solved = chain.piece(kind, v_up, v_dn)
    if solved is None:
        raise InfeasibleError(f"ruckig: no profile for the {kind} of {leg.label}")
    offset = np.array(leg.waypoints[leg.kinds.index(kind)], dtype=float)
    basis = np.zeros((4, len(solved.dofs)))
    for k, d in enumerate(solved.dofs):
        if d == "u":
            basis[:, k] = chain.line
        else:
            basis[d, k] = 1.0
            offset[d] = 0.0
    return poly_from_ruckig(solved.traj, offset, basis)


def _concat(segments: list[PolySegment]) -> PolySegment:
    """Pieces laid end to end in time (each keeps its local polynomial)."""
    breaks = [0.0]
    coeffs = []
    for seg in segments:
        breaks.extend(breaks[-1] + seg.breaks[1:])
        coeffs.append(seg.coeffs)
    return PolySegment(np.array(breaks), np.concatenate(coeffs))


def _merge(a: PolySegment, b: PolySegment, from_b: np.ndarray) -> PolySegment:
    """Joints ``from_b`` (bool mask) from ``b``, the others from ``a``, on merged pieces."""
    t = np.unique(np.concatenate([a.breaks, b.breaks]))
    t = t[np.concatenate([[True], np.diff(t) > 1e-12])]
    t[-1] = min(a.duration_s, b.duration_s)
    starts = t[:-1]
    qa, va, aa, ja = a.sample(starts)
    qb, vb, ab, jb = b.sample(starts)
    pick = np.asarray(from_b)[None, :]
    coeffs = np.stack(
        [np.where(pick, x, y) for x, y in ((qb, qa), (vb, va), (ab, aa), (jb, ja))], axis=-1
    )
    return PolySegment(t, coeffs)


def _drift_fraction(chain: Chain, work: Workcell, i: int, at_start: bool, drift_m: float) -> float:
    """Largest fraction u of the J1-J2 line whose tool drift from its end stays ≤ drift_m.

    A bisection on scalars (``math``, not numpy: it runs for every blended candidate)."""
    geo = work.robot.geometry
    l1, l2 = geo.l1_m, geo.l2_m
    a1, a2 = float(chain.wp[i][0]), float(chain.wp[i][1])
    d1, d2 = float(chain.line[0]), float(chain.line[1])
    e1, e2 = (a1, a2) if at_start else (a1 + d1, a2 + d2)
    x0 = l1 * math.cos(e1) + l2 * math.cos(e1 + e2)
    y0 = l1 * math.sin(e1) + l2 * math.sin(e1 + e2)
    lo, hi = 0.0, 0.5
    for _ in range(24):
        mid = 0.5 * (lo + hi)
        f = mid if at_start else 1.0 - mid
        q1, q2 = a1 + d1 * f, a2 + d2 * f
        x = l1 * math.cos(q1) + l2 * math.cos(q1 + q2)
        y = l1 * math.sin(q1) + l2 * math.sin(q1 + q2)
        if math.hypot(x - x0, y - y0) <= drift_m:
            lo = mid
        else:
            hi = mid
    return lo


def _ruckig_1dof(
    p0, v0, p1, v1, bounds, minimum_duration=None, min_acceleration=None
) -> ruckig.Trajectory | None:
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.current_velocity = [p0], [v0]
    inp.target_position, inp.target_velocity = [p1], [v1]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = ([b] for b in bounds)
    if min_acceleration is not None:
        inp.min_acceleration = [min_acceleration]
    if minimum_duration is not None:
        inp.minimum_duration = minimum_duration
    traj = ruckig.Trajectory(1)
    try:
        result = ruckig.Ruckig(1).calculate(inp, traj)
    except RuntimeError:
        return None
    return traj if result in (ruckig.Result.Working, ruckig.Result.Finished) else None


@dataclass(frozen=True)
class Overlap:
    """The ruckig profiles of a leg with J1, J2 overlapping its rise and descent
    (:func:`overlap_profiles`), before their conversion to a segment (:meth:`segments`).

    Attributes:
        transit: Index of the transit among the leg's pieces.
        rise, descend: The chain's J3-only pieces (None where the leg has none).
        u: The J1-J2 line's profile, rest to rest.
        j3: J3's profile between clearance heights, while J1, J2 move.
        lead_s: How long J1, J2 start before the rise ends [s].
    """

    transit: int
    rise: _Solved | None
    descend: _Solved | None
    u: ruckig.Trajectory
    j3: ruckig.Trajectory
    lead_s: float

    @property
    def _wait_s(self) -> float:
        """How long J1, J2 wait at the start [s]: the rise's part before they move."""
        return (self.rise.duration if self.rise else 0.0) - self.lead_s

    @property
    def _j3_s(self) -> float:
        """J3's whole motion [s]: rise, the part below the moving arm, descent, laid end to
        end as :func:`_concat` adds them."""
        ends = 0.0
        for part in (self.rise, self.j3, self.descend):
            if part is not None:
                ends += part.duration
        return ends

    @property
    def duration_s(self) -> float:
        """The blended leg's duration [s], equal to that of its segment (:meth:`segments`),
        known without converting anything."""
        j3_s = self._j3_s
        wait = self._wait_s
        arm = 0.0  # the arm's hold, its line and its hold at the end, as _concat adds them
        if wait > 0:
            arm += wait
        arm += self.u.duration
        rest = j3_s - wait - self.u.duration
        if rest > 1e-12:
            arm += rest
        return min(arm, j3_s)

    def segments(
        self, chain: Chain, converted: Callable[[str], PolySegment] | None = None
    ) -> tuple[list[PolySegment], list[str]]:
        """The blended leg as one segment, its kinds (``["blended"]``).

        ``converted``: the chain's pieces as segments (:func:`piece_segment` by kind), when
        the caller has them: their J3 is the rise's and the descent's here."""
        rise, desc, j3, u = self.rise, self.descend, self.j3, self.u
        q0 = np.array(chain.wp[0], dtype=float)
        e3 = np.zeros((4, 1))
        e3[2, 0] = 1.0
        off3 = q0.copy()
        off3[2] = 0.0
        if converted is not None:  # only J3 is taken from these (the merge below)
            pairs = (("rise", rise), ("descend", desc))
            j3_parts = [converted(k) for k, t in pairs if t is not None]
        else:
            j3_parts = [poly_from_ruckig(t.traj, off3, e3) for t in (rise, desc) if t is not None]
        j3_mid = poly_from_ruckig(j3, off3, e3)
        j3_seq = ([j3_parts[0]] if rise else []) + [j3_mid] + ([j3_parts[-1]] if desc else [])
        j3_seg = _concat(j3_seq)
        line = chain.line.reshape(4, 1)
        start = np.array(chain.wp[self.transit], dtype=float)
        u_seg = poly_from_ruckig(u, start, line)
        u_parts = []
        wait = self._wait_s
        if wait > 0:
            u_parts.append(PolySegment.hold(start, wait))
        u_parts.append(u_seg)
        rest = j3_seg.duration_s - wait - u_seg.duration_s
        if rest > 1e-12:
            u_parts.append(PolySegment.hold(start + chain.line, rest))
        merged = _merge(_concat(u_parts), j3_seg, np.array([False, False, True, False]))
        return [merged], ["blended"]


def overlap_profiles(
    chain: Chain, leg: Leg, work: Workcell, v_up: float, v_dn: float
) -> Overlap | None:
    """The ruckig profiles of the leg with J1, J2 starting before the rise ends and stopping
    after the descent begins, as far as the tool's x/y drift below clearance height stays
    inside its bound (docs/models.md: vertical below clearance, drift ≤ vertical_drift_m).
    None if not applicable."""
    kinds = leg.kinds
    if "transit" not in kinds:
        return None
    i = kinds.index("transit")
    j3c0, j3c1 = chain.wp[i, 2], chain.wp[i + 1, 2]
    drift = 0.9 * work.cell.vertical_drift_m
    rise = chain.piece("rise", v_up, v_dn) if "rise" in kinds else None
    desc = chain.piece("descend", v_up, v_dn) if "descend" in kinds else None
    t_r = rise.duration if rise else 0.0
    t_d = desc.duration if desc else 0.0
    u_bounds = (chain.u_bounds[0], chain.u_acc[1], chain.u_bounds[2])
    u = _ruckig_1dof(0.0, 0.0, 1.0, 0.0, u_bounds, None, chain.u_acc[0])
    if u is None:
        return None
    j3_bounds = (float(chain.lim.velocity[2]), chain.j3_acc[1], float(chain.lim.jerk[2]))
    # How far along the line J1, J2 may be when the quill crosses clearance height.
    u_start = _drift_fraction(chain, work, i, True, drift) if rise else 0.0
    u_end = 1.0 - _drift_fraction(chain, work, i, False, drift) if desc else 1.0
    for _ in range(3):
        t_u = u.duration
        d1 = 0.0
        if rise:
            t1 = u.get_first_time_at_position(0, u_start)
            d1 = min(t1 if t1 is not None else 0.0, t_r)
        d2 = 0.0
        if desc:
            t2 = u.get_first_time_at_position(0, u_end)
            d2 = min(t_u - t2 if t2 is not None else 0.0, t_d)
        j3 = _ruckig_1dof(
            j3c0, -v_up, j3c1, v_dn, j3_bounds, max(t_u - d1 - d2, 0.0), chain.j3_acc[0]
        )
        if j3 is None:
            return None
        ext = j3.position_extrema[0]
        if ext.max > max(j3c0, j3c1) + _TOL or ext.min < chain.lim.position_min[2] - _TOL:
            return None
        if j3.duration <= t_u - d1 - d2 + 1e-12:
            break
        u = _ruckig_1dof(0.0, 0.0, 1.0, 0.0, u_bounds, j3.duration + d1 + d2, chain.u_acc[0])
        if u is None:
            return None
    else:
        return None
    return Overlap(i, rise, desc, u, j3, d1)


def j3_acceleration_bounds(
    work: Workcell, limits: LimitSet, carrying: bool, q: np.ndarray | None = None
) -> tuple[float, float]:
    """J3's acceleration range [m/s²] inside both its acceleration and its force limit.

    J3's force depends on its own acceleration alone (``tau3 = m_t (q̈3 − g)``,
    docs/models.md), so the force limit is exactly an acceleration range, asymmetric because
    of gravity: with J3 positive down, an upward acceleration (q̈3 < 0) adds to the weight. It
    is read off the closed-form torque model at two accelerations, the payload included when
    ``carrying``, and kept at :data:`TORQUE_MARGIN` of the limit.

    Args:
        work: Robot and cell.
        limits: Limits at the chosen speed and payload.
        carrying: Whether the payload hangs on the tool.
        q: Pose at which the model is evaluated [rad, rad, m, rad] (default: all zero).

    Returns:
        (min, max) acceleration of J3 in [m/s²]; min < 0 < max.

    Raises:
        InfeasibleError: when gravity alone exceeds J3's force limit.
    """
    payload = limits.payload_kg if carrying else 0.0
    pose = np.zeros(4) if q is None else np.asarray(q, dtype=float)
    qs = np.stack([pose, pose])
    qdd = np.zeros((2, 4))
    qdd[1, 2] = 1.0
    tau = closed_form_torques(work.robot, qs, np.zeros((2, 4)), qdd, payload)[:, 2]
    tau_g, per_acc = float(tau[0]), float(tau[1] - tau[0])
    effort = float(limits.joints.effort[2])
    if abs(tau_g) >= effort * TORQUE_MARGIN or per_acc == 0.0:
        raise InfeasibleError(
            f"gravity alone needs {abs(tau_g):.3g} N on J3, over its limit {effort:.3g} N: "
            f"lower the payload ({payload:g} kg)"
        )
    room = effort * TORQUE_MARGIN
    lo, hi = sorted(((-room - tau_g) / per_acc, (room - tau_g) / per_acc))
    a_max = float(limits.joints.acceleration[2])
    return max(-a_max, lo), min(a_max, hi)
