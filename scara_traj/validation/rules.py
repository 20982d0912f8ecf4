"""Rules of the validator that hold for any trajectory, whatever its segments compute.

Sampling each segment through its own formulas cannot see a jump between two segments, nor a
segment whose velocity is not the derivative of its position. These rules compare the samples
with each other (docs/timing.md, "The validator"):

* **continuity** — two samples less than :data:`JUMP_S` apart (both sides of a segment junction
  or of a knot, which the dense samples always include) are one instant seen from two sides:
  position and velocity, and acceleration for jerk-limited methods, must agree to what the
  next derivative's bound allows in :data:`JUMP_S`;
* **consistency** — over every other pair of consecutive samples, the change of position must
  be the trapezoid integral of the velocity, the change of velocity that of the acceleration
  (and, jerk-limited, the change of acceleration that of the jerk), within the trapezoid
  rule's error bound for a motion inside the limits.

The pawn rule checks the carried pawn's body: a disc of ``pawn_radius_m`` hanging below the
tool, against the disc of a pawn that may stand on any other place.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from scara_traj.config import JOINT_NAMES, Cell, JointLimits
from scara_traj.errors import LimitViolation
from scara_traj.trajectory import Samples

JUMP_S = 1e-6
"""Two samples closer than this in time [s] are one instant seen from both sides."""
ROUND_TOL = 1e-9
"""Absolute floor of every continuity and consistency tolerance (floating-point rounding),
in the joint's unit (rad or m, per s, per s²)."""
REL_TOL = 1e-6
"""Relative tolerance on every bound: the limits and the tolerances derived from them."""

_UNITS = (
    ("rad", "m"),
    ("rad/s", "m/s"),
    ("rad/s^2", "m/s^2"),
)


def _unit(order: int, joint: int) -> str:
    return _UNITS[order][1 if joint == 2 else 0]


def _worst(
    rule: str, ratio: np.ndarray, err: np.ndarray, tol: np.ndarray, t: np.ndarray
) -> list[LimitViolation]:
    """The worst sample of every row where ``err`` exceeds ``tol``, from their ratio (each
    (4 k, n), ``tol`` maybe one column for every sample; row 4 o + j: derivative order o of
    joint j)."""
    out: list[LimitViolation] = []
    if ratio.size == 0:
        return out
    at = ratio.argmax(axis=1)  # per row: its first worst sample
    rows = np.arange(ratio.shape[0])
    broken = ratio[rows, at] > 1.0
    if not broken.any():
        return out
    tol = np.broadcast_to(tol, err.shape)
    for c in np.flatnonzero(broken).tolist():
        i = at[c]
        order, j = divmod(c, 4)
        out.append(
            LimitViolation(
                rule,
                JOINT_NAMES[j],
                float(t[i]),
                float(err[c, i]),
                float(tol[c, i]),
                _unit(order, j),
            )
        )
    return out


def _ratio(err: np.ndarray, tol: np.ndarray) -> np.ndarray:
    """err / tol, infinite where tol is not positive."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(tol > 0, err / tol, np.inf)


def pair_violations(samples: Samples, joints: JointLimits, jerk: bool) -> list[LimitViolation]:
    """Continuity and consistency of consecutive samples (time-ordered, both sides of every
    junction and knot included).

    For a pair ``i, i+1`` with ``h = t[i+1] − t[i]``, per joint with velocity, acceleration
    and jerk bounds V, A, J:

    * ``h < JUMP_S`` (continuity): ``|Δq| ≤ V·JUMP_S``, ``|Δq̇| ≤ A·JUMP_S`` and, when
      ``jerk``, ``|Δq̈| ≤ J·JUMP_S`` — what a motion inside the limits changes in that time;
    * otherwise (consistency): ``|Δq − h (q̇ᵢ + q̇ᵢ₊₁)/2| ≤ A h²/4``, the trapezoid rule's
      error bound for a velocity whose derivative is bounded by A (sharp: a velocity kink
      mid-step reaches it). The velocity against the acceleration: ``≤ J h²/4`` when
      ``jerk``, else ``≤ 2 A h`` (the acceleration may jump anywhere inside the step). The
      acceleration against the jerk (``jerk`` only): ``≤ 2 J h``.

    Every tolerance gets :data:`REL_TOL` relative and :data:`ROUND_TOL` absolute slack.

    Args:
        samples: Dense samples in time order.
        joints: The joint limits the trajectory is checked against (speed-scaled).
        jerk: Whether the method limits jerk (acceleration continuous, jerk bounded).

    Returns:
        One violation per broken (rule, joint, derivative): its worst pair, timed at the
        pair's end.
    """
    t = samples.t
    if len(t) < 2:
        return []
    h = t[1:] - t[:-1]
    v_max, a_max, j_max = joints.velocity, joints.acceleration, joints.jerk
    k = 3 if jerk else 2  # derivative orders checked against the next
    # Row 4 o + j: derivative o of joint j at every sample, o = 0 … k (positions …).
    states = (samples.q, samples.qd, samples.qdd, samples.qddd)[: k + 1]
    x = np.concatenate([s.T for s in states])
    deltas = x[: 4 * k, 1:] - x[: 4 * k, :-1]
    jump = h < JUMP_S
    at_jump = np.flatnonzero(jump)
    slack = 1.0 + REL_TOL
    out: list[LimitViolation] = []

    # Continuity: one instant seen from both sides.
    cont_bounds: list[np.ndarray] = [v_max, a_max] + ([j_max] if jerk else [])
    tol = np.concatenate([rate * JUMP_S * slack + ROUND_TOL for rate in cont_bounds])[:, None]
    err = np.abs(deltas[:, at_jump])
    out += _worst("continuity", _ratio(err, tol), err, tol, t[1:].take(at_jump))

    # Consistency: each derivative integrates to the change of the one below it, over every
    # other pair (computed over all pairs, the instants seen from both sides left out).
    if len(at_jump) == len(h):
        return out
    if jerk:  # position vs velocity, velocity vs acceleration; acceleration vs jerk
        quad = np.concatenate([a_max, j_max])[:, None]
        bound = np.concatenate([quad * h * h / 4.0, (2.0 * j_max)[:, None] * h])
    else:  # position vs velocity; velocity vs acceleration
        bound = np.concatenate([a_max[:, None] * h * h / 4.0, (2.0 * a_max)[:, None] * h])
    rate = x[4:]
    mean_rate = 0.5 * (rate[:, :-1] + rate[:, 1:])
    err = np.abs(deltas - mean_rate * h)
    tol = bound * slack + ROUND_TOL
    ratio = _ratio(err, tol)
    ratio[:, at_jump] = -np.inf
    out += _worst("consistency", ratio, err, tol, t[1:])
    return out


def pawn_body_violation(
    cell: Cell,
    t: np.ndarray,
    tool: np.ndarray,
    others: np.ndarray,
) -> LimitViolation | None:
    """A carried pawn's body against the pawns that may stand on ``others``.

    The carried pawn hangs below the tool tip: a disc of ``pawn_radius_m`` whose bottom is
    ``pawn_height_m`` below the tip. Wherever that disc overlaps the disc of a pawn standing on
    one of ``others`` (centres closer than two radii), its bottom must stay ``pawn_gap_m``
    above that pawn's top.

    Args:
        cell: The cell (pawn size, gap).
        t: Sample times while carrying [s], shape (n,).
        tool: Tool-tip (x, y, z) in the robot frame [m], shape (n, 3).
        others: Robot-frame (x, y) [m] of every place another pawn may stand on, shape (m, 2).

    Returns:
        The worst sample as a ``pawn-clearance`` violation (value: the gap [m]), or None.
    """
    if len(t) == 0 or len(others) == 0:
        return None
    gap = tool[:, 2] - 2.0 * cell.pawn_height_m  # carried bottom above a standing pawn's top
    low = gap < cell.pawn_gap_m - 1e-9
    if not np.any(low):
        return None
    d = np.hypot(tool[low, 0, None] - others[None, :, 0], tool[low, 1, None] - others[None, :, 1])
    overlap = np.any(d < 2.0 * cell.pawn_radius_m, axis=1)
    if not np.any(overlap):
        return None
    g = np.where(overlap, gap[low], np.inf)
    i = int(np.argmin(g))
    return LimitViolation(
        "pawn-clearance", None, float(t[low][i]), float(g[i]), cell.pawn_gap_m, "m (gap)"
    )


def other_places(places: Sequence[tuple[str, float, float]], exclude: Sequence[str]) -> np.ndarray:
    """Robot-frame (x, y) of the ``places`` (name, x, y) not named in ``exclude``, (m, 2)."""
    xy = [(x, y) for name, x, y in places if name not in exclude]
    return np.array(xy, dtype=float).reshape(-1, 2)


__all__ = [
    "JUMP_S",
    "REL_TOL",
    "ROUND_TOL",
    "other_places",
    "pair_violations",
    "pawn_body_violation",
]
