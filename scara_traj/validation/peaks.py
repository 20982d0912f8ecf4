"""The continuous maxima of every limited quantity between a trajectory's dense samples
(docs/timing.md, "The validator")."""

from __future__ import annotations

import numpy as np

from scara_traj.cell import Workcell
from scara_traj.trajectory import Samples, Trajectory
from scara_traj.validation.limits import LimitSet
from scara_traj.validation.quantities import bound_use
from scara_traj.validation.rules import JUMP_S

REFINE_FROM = 0.95
"""Sampled use of a bound (value / bound) from which :func:`peak_times` looks for the
continuous maximum next to a sample."""
PEAK_ITERATIONS = 14
"""Golden-section steps per maximum (a 1 ms step narrowed to ~1e-6 s), then one parabolic
step through the bracket's best three points (exact for a quadratic)."""
_GOLDEN = 0.5 * (np.sqrt(5.0) - 1.0)


def peak_times(traj: Trajectory, s: Samples, work: Workcell, limits: LimitSet) -> np.ndarray:
    """Times [s] of the continuous maxima of every limited quantity between dense samples.

    Sampling finds the largest value at the samples, not between them: a quantity at its bound
    (a minimum-time motion) can peak a little above it between two samples 1 ms apart. For
    every quantity (:func:`bound_use`) and every sample that is a local maximum of its use at
    :data:`REFINE_FROM` or more, the two sample steps beside it are searched (golden section on
    the trajectory's own formulas, :data:`PEAK_ITERATIONS` steps) for the time where it is
    largest. A peak inside a step that is higher than both its ends makes one of the two ends
    a local maximum of the samples, so it is found; adding these times to the samples makes
    every rule see the maximum itself (docs/timing.md, "The validator").

    Args:
        traj: The trajectory (its segments give the values between samples).
        s: Its dense samples, in time order (both sides of every junction and knot).
        work: Robot and cell.
        limits: The limits it is checked against.

    Returns:
        The peak times, shape (m,), strictly inside sample steps of at least ``JUMP_S``.
    """
    t = s.t
    if len(t) < 3:
        return np.zeros(0)
    use = bound_use(s, work, limits, traj.jerk_limited)
    steps = np.diff(t) >= JUMP_S
    edge = np.full((1, use.shape[1]), -np.inf)
    prev = np.concatenate([edge, use[:-1]])
    nxt = np.concatenate([use[1:], edge])
    peak = (use >= REFINE_FROM) & (use > prev) & (use >= nxt)
    rows, cols = np.nonzero(peak)
    lo_a, lo_c = rows - 1, cols  # the step before the sample
    keep = lo_a >= 0
    lo_a, lo_c = lo_a[keep], lo_c[keep]
    a_idx = np.concatenate([lo_a, rows[rows < len(t) - 1]])
    c_idx = np.concatenate([lo_c, cols[rows < len(t) - 1]])
    ok = steps[a_idx]
    a_idx, c_idx = a_idx[ok], c_idx[ok]
    if a_idx.size == 0:
        return np.zeros(0)
    a, b = t[a_idx].astype(float), t[a_idx + 1].astype(float)
    pick = np.arange(len(a_idx))

    def value(x: np.ndarray) -> np.ndarray:
        return bound_use(traj.sample(x), work, limits, traj.jerk_limited)[pick, c_idx]

    x1, x2 = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    f1, f2 = value(x1), value(x2)
    for _ in range(PEAK_ITERATIONS):
        left = f1 >= f2  # the maximum lies in [a, x2]
        b = np.where(left, x2, b)
        a = np.where(left, a, x1)
        x_new = np.where(left, b - _GOLDEN * (b - a), a + _GOLDEN * (b - a))
        f_new = value(x_new)
        x1, x2 = np.where(left, x_new, x2), np.where(left, x1, x_new)
        f1, f2 = np.where(left, f_new, f2), np.where(left, f1, f_new)
    # One parabolic step through (x1, f1), (x2, f2) and the better end of the bracket.
    fa, fb = value(a), value(b)
    xe, fe = np.where(fa >= fb, a, b), np.maximum(fa, fb)
    xs = np.stack([x1, x2, xe])
    fs = np.stack([f1, f2, fe])
    d1, d2 = xs[1] - xs[0], xs[2] - xs[0]
    g1, g2 = fs[1] - fs[0], fs[2] - fs[0]
    den = 2.0 * (d1 * g2 - d2 * g1)
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = xs[0] + (d1 * d1 * g2 - d2 * d2 * g1) / den
    inside = np.isfinite(vertex) & (vertex > a) & (vertex < b)
    x_par = np.where(inside, vertex, x1)
    f_par = value(x_par)
    cand_x = np.stack([x1, x2, x_par])
    cand_f = np.stack([f1, f2, f_par])
    best = cand_x[np.argmax(cand_f, axis=0), np.arange(len(pick))]
    return np.unique(best)


def with_peaks(traj: Trajectory, s: Samples, work: Workcell, limits: LimitSet) -> Samples:
    """``s`` with the samples of :func:`peak_times` added, in time order."""
    extra = peak_times(traj, s, work, limits)
    if extra.size == 0:
        return s
    more = traj.sample(extra)
    order = np.argsort(np.concatenate([s.t, extra]), kind="stable")
    return Samples(
        *(
            np.concatenate([getattr(s, f), getattr(more, f)])[order]
            for f in Samples.__dataclass_fields__
        )
    )


__all__ = ["PEAK_ITERATIONS", "REFINE_FROM", "peak_times", "with_peaks"]
