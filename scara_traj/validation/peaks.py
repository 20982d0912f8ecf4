"""The continuous maxima of every limited quantity between a trajectory's dense samples
(docs/timing.md, "The validator")."""

from __future__ import annotations

import numpy as np

from scara_traj.cell import Workcell
from scara_traj.trajectory import Samples, Trajectory
from scara_traj.validation.limits import LimitSet
from scara_traj.validation.quantities import (
    Quantities,
    retention_at,
    torques_at,
    use_of,
)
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

_FRAC = np.linspace(0.0, 1.0, PEAK_POINTS)
"""Where each stage's points lie in its bracket."""


def peak_times(traj: Trajectory, s: Samples, work: Workcell, limits: LimitSet) -> np.ndarray:
    """Times [s] of the continuous maxima of every limited quantity between dense samples.

    Sampling finds the largest value at the samples, not between them: a quantity at its bound
    (a minimum-time motion) can peak a little above it between two samples 1 ms apart. For
    every quantity (:func:`~.bound_use`) and every sample that is a local maximum of its use
    at :data:`REFINE_FROM` or more, the two sample steps beside it are searched on the
    trajectory's own formulas (:data:`PEAK_STAGES` stages of :data:`PEAK_POINTS` points, then a
    parabolic step) for the time where it is largest. A peak inside a step that is higher than
    both its ends makes one of the two ends a local maximum of the samples, so it is found;
    adding these times to the samples makes every rule see the maximum itself (docs/timing.md,
    "The validator"). Each searched quantity alone is evaluated along its search (a torque row
    computes torques, a velocity row reads velocities), with the values :func:`~.bound_use`
    gives.

    Args:
        traj: The trajectory (its segments give the values between samples).
        s: Its dense samples, in time order (both sides of every junction and knot).
        work: Robot and cell.
        limits: The limits it is checked against.

    Returns:
        The peak times, shape (m,), strictly inside sample steps of at least ``JUMP_S``.
    """
    use = use_of(s, Quantities.of(s, work, limits), limits, traj.jerk_limited)
    return _search(traj, s, work, limits, use)[0]


def with_peaks(traj: Trajectory, s: Samples, work: Workcell, limits: LimitSet) -> Samples:
    """``s`` with the samples of :func:`peak_times` added, in time order."""
    return peaks_added(traj, s, Quantities.of(s, work, limits), work, limits)[0]


def peaks_added(
    traj: Trajectory, s: Samples, quantities: Quantities, work: Workcell, limits: LimitSet
) -> tuple[Samples, Quantities]:
    """:func:`with_peaks` of samples whose :class:`Quantities` are known, with the quantities
    of the result (the samples of the peaks are those the search evaluated)."""
    use = use_of(s, quantities, limits, traj.jerk_limited)
    extra, more = _search(traj, s, work, limits, use)
    if more is None:
        return s, quantities
    order = np.argsort(np.concatenate([s.t, extra]), kind="stable")
    merged = Samples(
        *(
            np.concatenate([getattr(s, f), getattr(more, f)]).take(order, axis=0)
            for f in Samples.__dataclass_fields__
        )
    )
    return merged, quantities.merged(Quantities.of(more, work, limits), order)


class _RowUse:
    """The use of one quantity per row of a peak search (one :func:`~.bound_use` column a
    row) at any times, each kind of quantity evaluated on its own rows only (the values
    :func:`~.bound_use` gives, operation for operation)."""

    def __init__(self, traj: Trajectory, work: Workcell, limits: LimitSet, cols: np.ndarray):
        self.traj, self.work, self.limits = traj, work, limits
        lim = limits.joints
        blocks = 5 if traj.jerk_limited else 4
        kinds = np.where(cols == 4 * blocks, blocks, cols // 4)  # column block; retention last
        names = ["position", "velocity", "acceleration"]
        names += ["jerk", "torque"] if traj.jerk_limited else ["torque"]
        names.append("retention")
        mid = 0.5 * (lim.position_max + lim.position_min)
        half = np.maximum(0.5 * (lim.position_max - lim.position_min), 1e-300)
        scale = {
            "velocity": lim.velocity,
            "acceleration": lim.acceleration,
            "jerk": lim.jerk,
            "torque": lim.effort,
        }
        # Per kind present: its rows, their joints, and per row (offset, divisor) [(g, 1)].
        self.groups: list[tuple[str, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
        of_kind: dict[int, list[int]] = {}
        for r, kind in enumerate(kinds.tolist()):
            of_kind.setdefault(kind, []).append(r)
        for b, name in enumerate(names):
            if b in of_kind:
                rows = np.array(of_kind[b])
                joints = cols.take(rows) % 4
                if name == "position":
                    off, div = mid[joints][:, None], half[joints][:, None]
                elif name == "retention":
                    off, div = np.zeros((0, 1)), np.full((1, 1), limits.retention_accel_m_s2)
                else:
                    off, div = np.zeros((0, 1)), scale[name][joints][:, None]
                self.groups.append((name, rows, joints, off, div))

    def __call__(self, x: np.ndarray, at: np.ndarray | None) -> tuple[np.ndarray, Samples]:
        """Use of each row's quantity along times ``x`` (U, P), row r along ``x[at[r]]``
        (``at`` None: along ``x[r]``); and the samples at ``x.ravel()``."""
        n_x, n_pts = x.shape
        smp = self.traj.sample(x.ravel())
        out = np.empty((n_x if at is None else len(at), n_pts))
        states = {"position": smp.q, "velocity": smp.qd, "acceleration": smp.qdd}
        states["jerk"] = smp.qddd
        for name, rows, joints, off, div in self.groups:
            src = rows if at is None else at.take(rows)
            if name in states:
                vals = states[name].reshape(n_x, n_pts, 4)[src, :, joints]
                out[rows] = (np.abs(vals - off) if name == "position" else np.abs(vals)) / div
                continue
            # Torque and retention: once per distinct time sequence their rows follow.
            if at is None:
                used, which = rows, np.arange(len(rows))
            else:
                used, which = _runs(src)  # src does not decrease
            if len(used) == n_x:  # every sequence (used is 0 … n_x − 1): all the samples
                q, qd, qdd, magnet = smp.q, smp.qd, smp.qdd, smp.magnet
            else:
                idx = (used[:, None] * n_pts + np.arange(n_pts)).ravel()
                q, qd, qdd = (a.take(idx, axis=0) for a in (smp.q, smp.qd, smp.qdd))
                magnet = smp.magnet.take(idx)
            if name == "torque":
                tau = torques_at(self.work, q, qd, qdd, magnet, self.limits.payload_kg)
                vals = tau.reshape(-1, n_pts, 4)[which, :, joints]
                out[rows] = np.abs(vals) / div
            else:
                acc = retention_at(self.work, q, qd, qdd, magnet).reshape(-1, n_pts)
                out[rows] = acc.take(which, axis=0) / div
        return out, smp


def _first_of_runs(x: np.ndarray) -> np.ndarray:
    """Where each run of equal values of ``x`` (non-decreasing) starts, as a mask."""
    first = np.empty(len(x), dtype=bool)
    first[:1] = True
    np.not_equal(x[1:], x[:-1], out=first[1:])
    return first


def _runs(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(x, return_inverse=True)`` of a non-decreasing ``x``."""
    first = _first_of_runs(x)
    return x[first], np.cumsum(first) - 1


def _search(
    traj: Trajectory, s: Samples, work: Workcell, limits: LimitSet, use: np.ndarray
) -> tuple[np.ndarray, Samples | None]:
    """:func:`peak_times` from the use of every bound at the samples (:func:`use_of`: one
    row per quantity), and the samples at those times (None when there are none)."""
    t = s.t
    none = np.zeros(0), None
    if len(t) < 3:
        return none
    steps = (t[1:] - t[:-1]) >= JUMP_S
    # Local maxima at REFINE_FROM or more: above the sample before, not below the one after
    # (the first and last samples have no neighbour on that side).
    peak = use >= REFINE_FROM
    peak[:, 1:] &= use[:, 1:] > use[:, :-1]
    peak[:, :-1] &= use[:, :-1] >= use[:, 1:]
    cols, rows = np.divmod(np.flatnonzero(peak), len(t))
    before = rows >= 1  # the step before the sample
    after = rows < len(t) - 1  # the step after it
    a_idx = np.concatenate([rows[before] - 1, rows[after]])
    c_idx = np.concatenate([cols[before], cols[after]])
    ok = steps.take(a_idx)
    if not ok.any():
        return none
    # A step searched twice for one quantity (beside two of its peaks) is searched once.
    n_col = use.shape[0]
    pair = np.sort((a_idx * n_col + c_idx)[ok])
    pair = pair[_first_of_runs(pair)]
    a_idx, c_idx = pair // n_col, pair % n_col
    rows = np.arange(len(a_idx))
    value = _RowUse(traj, work, limits, c_idx)
    # The first stage's points depend on the step alone: sampled once per step.
    steps_used, at = _runs(a_idx)
    a, b = t.take(steps_used), t.take(steps_used + 1)

    for stage in range(PEAK_STAGES):
        xs = a[:, None] + (b - a)[:, None] * _FRAC[None, :]
        along = at if stage == 0 and len(steps_used) < len(rows) else None
        fs, at_xs = value(xs, along)
        if along is not None:
            xs = xs.take(along, axis=0)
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
    f_vals, at_par = value(x_par[:, None], None)
    f_par = f_vals[:, 0]
    take_par = f_par > best_f
    best = np.where(take_par, x_par, best_x)
    lo, hi = t[a_idx], t[a_idx + 1]
    found = (best > lo) & (best < hi)
    times, first = np.unique(best[found], return_index=True)
    if times.size == 0:
        return none
    # The samples at those times, from the evaluations that found them.
    n_last = len(at_xs.t)  # the last stage's samples: row r's along[r]
    last_rows = rows if along is None else along
    flat = np.where(take_par, n_last + rows, last_rows * PEAK_POINTS + i)[found][first]
    pick = [
        np.concatenate([getattr(at_xs, f), getattr(at_par, f)]).take(flat, axis=0)
        for f in Samples.__dataclass_fields__
    ]
    return times, Samples(*pick)


__all__ = ["PEAK_POINTS", "PEAK_STAGES", "REFINE_FROM", "peak_times", "peaks_added", "with_peaks"]
