"""The blended geometric path of a leg: vertical below clearance, lifted transit above.

A leg ``rise → transit → descent`` becomes one C¹ path q(s) in joint space:

* rise and descent are straight J3-only lines (exactly vertical below clearance height);
* the transit leaves clearance height vertically and returns to it vertically: J1, J2 follow
  the straight joint-space line from above the source to above the target with the smoothstep
  ``h(σ) = 3σ² − 2σ³`` (zero slope at both ends), while J3 rises by ``lift_m`` and comes back,
  ``J3(σ) = J3_clear − 4·lift·σ(1 − σ)``; J4 stays still.

The lines' parameter lengths are chosen so that dq/ds is continuous at the junctions, so a
time parametrisation with continuous ṡ has continuous joint velocities. The corner is thereby
rounded only above the clearance height, as the cell's vertical rule requires (docs/models.md).
"""

from __future__ import annotations

import math

import numpy as np

from scara_traj.config import Geometry
from scara_traj.planner import Leg
from scara_traj.trajectory.paths import LegPath, PathPiece

TRANSIT_LENGTH = 1.0
"""Parameter length of the transit piece."""


def _drift_sigma(
    geometry: Geometry, a: np.ndarray, d: np.ndarray, drift_m: float, at_start: bool
) -> float:
    """Largest σ of a smoothstep transit whose tool drift from its end is ≤ drift_m.

    A bisection on scalars (``math``, not numpy: 80 forward kinematics per leg)."""
    l1, l2 = geometry.l1_m, geometry.l2_m
    a1, a2, d1, d2 = float(a[0]), float(a[1]), float(d[0]), float(d[1])
    e1, e2 = (a1, a2) if at_start else (a1 + d1, a2 + d2)
    x0 = l1 * math.cos(e1) + l2 * math.cos(e1 + e2)
    y0 = l1 * math.sin(e1) + l2 * math.sin(e1 + e2)
    lo, hi = 0.0, 0.5
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        hh = mid * mid * (3 - 2 * mid)
        f = hh if at_start else 1.0 - hh
        q1, q2 = a1 + d1 * f, a2 + d2 * f
        x = l1 * math.cos(q1) + l2 * math.cos(q1 + q2)
        y = l1 * math.sin(q1) + l2 * math.sin(q1 + q2)
        if math.hypot(x - x0, y - y0) <= drift_m:
            lo = mid
        else:
            hi = mid
    return lo


def drift_sigmas(
    leg: Leg, geometry: Geometry | None, drift_m: float
) -> tuple[float | None, float | None]:
    """The σ at which a blended transit of ``leg`` crosses clearance height after its rise and
    before its descent (None where it does not: no rise, no descent, no blend): what
    :func:`leg_path` computes for a ``drift_m`` > 0, the same for every lift — give it to
    :func:`leg_path` as ``sigmas`` when building one leg's path for several lifts."""
    kinds = leg.kinds
    if "transit" not in kinds or geometry is None or drift_m <= 0:
        return None, None
    wp = np.array(leg.waypoints, dtype=float)
    i = kinds.index("transit")
    d = wp[i + 1] - wp[i]
    start = _drift_sigma(geometry, wp[i], d, drift_m, True) if i > 0 else None
    end = _drift_sigma(geometry, wp[i], d, drift_m, False) if i + 2 < len(wp) else None
    return start, end


def leg_path(
    leg: Leg,
    lift_m: float,
    j3_min: float = 0.0,
    geometry: Geometry | None = None,
    drift_m: float = 0.0,
    sigmas: tuple[float | None, float | None] | None = None,
) -> LegPath:
    """The blended path of ``leg`` with a transit lift of ``lift_m`` [m].

    With ``geometry`` and a ``drift_m`` > 0 the transit begins (and ends) below clearance
    height, as low as keeps the tool's x/y drift below clearance within ``drift_m``: J1 and
    J2 start moving while the quill is still rising (the cell's vertical-drift bound allows that).

    Args:
        leg: The leg (its kinds and via-points).
        lift_m: How far J3 rises above clearance height mid-transit [m]; clipped to what
            the J3 range leaves.
        j3_min: Lower bound of J3 [m] (the top of the quill stroke).
        geometry: Link lengths, for the drift of a blended start and end.
        drift_m: Allowed x/y drift below clearance height [m]; 0 keeps the transit at or
            above clearance height.
        sigmas: :func:`drift_sigmas` of ``leg``, ``geometry`` and ``drift_m`` if already
            computed (default: computed here).
    """
    wp = np.array(leg.waypoints, dtype=float)
    kinds = leg.kinds
    has_transit = "transit" in kinds
    if has_transit:
        i = kinds.index("transit")
        j3_clear = wp[i, 2]
        lift = float(max(min(lift_m, j3_clear - j3_min), 1e-4))
        c = 4.0 * lift
        if geometry is not None and drift_m > 0:
            if sigmas is None:
                sigmas = drift_sigmas(leg, geometry, drift_m)
            # A rise precedes: start the transit below clearance (a descent follows: end it).
            lows = [c * sg * (1 - sg) for sg in sigmas if sg is not None]
            if lows:
                room = [
                    abs(wp[k + 1, 2] - wp[k, 2]) for k, kd in enumerate(kinds) if kd != "transit"
                ]
                low = min(min(lows), 0.8 * min(room))
                if i > 0:
                    wp[i, 2] += low
                if i + 2 < len(wp):
                    wp[i + 1, 2] += low
    pieces: list[PathPiece] = []
    s = 0.0
    dists = [abs(float(wp[k + 1, 2] - wp[k, 2])) for k in range(len(kinds))]
    for i, kind in enumerate(kinds):
        a, b = wp[i], wp[i + 1]
        if kind == "transit":
            length = TRANSIT_LENGTH
            pieces.append(PathPiece(s, s + length, "transit", a, b, lift))
        elif has_transit:
            # dq3/ds matches the transit's ±c/L at the junction.
            length = dists[i] * TRANSIT_LENGTH / c
            pieces.append(PathPiece(s, s + length, "line", a, b, 0.0))
        else:
            # No transit (source and target at the same x/y): a rise straight into a
            # descent reverses J3, so dq/ds falls to 0 at the turn and rises again from 0.
            # Lengths ∝ √dist make d²q/ds² (2·dist/length²) equal on both sides.
            ease = "none"
            if i + 1 < len(kinds) and _reverses(wp, i):
                ease = "out"
            elif i > 0 and _reverses(wp, i - 1):
                ease = "in"
            length = 1.0 if ease == "none" else float(np.sqrt(dists[i] / max(dists)))
            pieces.append(PathPiece(s, s + length, "line", a, b, 0.0, ease))
        s += length
    return LegPath(tuple(pieces), s, tuple(p.s0 for p in pieces[1:]))


def _reverses(wp: np.ndarray, i: int) -> bool:
    """Whether the line from via-point i + 1 to i + 2 goes back along the line from i to i + 1."""
    d0, d1 = wp[i + 1] - wp[i], wp[i + 2] - wp[i + 1]
    return bool(np.dot(d0, d1) < 0)


def leg_grid(path: LegPath, n_transit: int, n_line: int) -> np.ndarray:
    """Grid points, every junction included: uniform on lines, and on a transit clustered
    towards its ends (Chebyshev spacing), where the joint motion changes fastest."""
    parts = []
    for p in path.pieces:
        if p.kind == "transit":
            u = 0.5 * (1.0 - np.cos(np.pi * np.arange(n_transit) / n_transit))
        else:
            u = np.arange(n_line) / n_line
        parts.append(p.s0 + (p.s1 - p.s0) * u)
    parts.append(np.array([path.length]))
    return np.concatenate(parts)
