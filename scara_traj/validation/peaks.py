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
PEAK_POINTS = 17
"""Points per bracket and stage of the peak search (ends included: 16 steps)."""
PEAK_STAGES = 2
"""Stages of the peak search: each narrows a bracket to the two steps beside its best point
(a 1 ms sample step to 1 ms x (2/16)^2, about 16 us), then one parabolic step through the best
three points: exact for a quadratic, off by about f''' h^3 (1e-8 of the bound for a use whose
third derivative is 1e6 per s^3), well inside the validator's 1e-6."""


def peak_times(traj: Trajectory, s: Samples, work: Workcell, limits: LimitSet) -> np.ndarray:
    """Times [s] of the continuous maxima of every limited quantity between dense samples.

    Sampling finds the largest value at the samples, not between them: a quantity at its bound
    (a minimum-time motion) can peak a little above it between two samples 1 ms apart. For
    every quantity (:func:`bound_use`) and every sample that is a local maximum of its use at
    :data:`REFINE_FROM` or more, the two sample steps beside it are searched on the
    trajectory's own formulas (:data:`PEAK_STAGES` stages of :data:`PEAK_POINTS` points, then a
    parabolic step) for the time where it is largest. A peak inside a step that is higher than
    both its ends makes one of the two ends a local maximum of the samples, so it is found;
    adding these times to the samples makes every rule see the maximum itself (docs/timing.md,
    "The validator").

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
    rows = np.arange(len(a_idx))
    frac = np.linspace(0.0, 1.0, PEAK_POINTS)

    def value(x: np.ndarray) -> np.ndarray:
        """Use of each row's quantity at times ``x`` (one row per peak)."""
        flat = bound_use(traj.sample(x.ravel()), work, limits, traj.jerk_limited)
        return flat[np.arange(x.size), np.repeat(c_idx, x.size // len(c_idx))].reshape(x.shape)

    for _ in range(PEAK_STAGES):
        xs = a[:, None] + (b - a)[:, None] * frac[None, :]
        fs = value(xs)
        i = np.argmax(fs, axis=1)
        a = xs[rows, np.maximum(i - 1, 0)]
        b = xs[rows, np.minimum(i + 1, PEAK_POINTS - 1)]
    best_x, best_f = xs[rows, i], fs[rows, i]
    # One parabolic step through the best point and its two neighbours.
    x0, x2 = a, b
    f0 = fs[rows, np.maximum(i - 1, 0)]
    f2 = fs[rows, np.minimum(i + 1, PEAK_POINTS - 1)]
    d1, d2 = best_x - x0, x2 - x0
    g1, g2 = best_f - f0, f2 - f0
    den = 2.0 * (d1 * g2 - d2 * g1)
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = x0 + (d1 * d1 * g2 - d2 * d2 * g1) / den
    inside = np.isfinite(vertex) & (vertex > x0) & (vertex < x2)
    x_par = np.where(inside, vertex, best_x)
    f_par = value(x_par[:, None])[:, 0]
    best = np.where(f_par > best_f, x_par, best_x)
    lo, hi = t[a_idx], t[a_idx + 1]
    return np.unique(best[(best > lo) & (best < hi)])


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


__all__ = ["PEAK_POINTS", "PEAK_STAGES", "REFINE_FROM", "peak_times", "with_peaks"]
