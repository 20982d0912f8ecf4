"""The continuous maxima of every limited quantity between a trajectory's dense samples
(docs/timing.md, "The validator")."""

from __future__ import annotations

import numpy as np

from scara_traj.cell import Workcell
from scara_traj.trajectory import Samples, Trajectory
from scara_traj.validation.limits import LimitSet
from scara_traj.validation.quantities import (
    Quantities,
    bound_use,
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
    every quantity (:func:`bound_use`) and every sample that is a local maximum of its use at
    :data:`REFINE_FROM` or more, the two sample steps beside it are searched on the
    trajectory's own formulas (:data:`PEAK_STAGES` stages of :data:`PEAK_POINTS` points, then a
    parabolic step) for the time where it is largest. A peak inside a step that is higher than
    both its ends makes one of the two ends a local maximum of the samples, so it is found;
    adding these times to the samples makes every rule see the maximum itself (docs/timing.md,
    "The validator"). Each searched quantity alone is evaluated along its search (a torque row
    computes torques, a velocity row reads velocities), with the values :func:`bound_use` gives.

    Args:
        traj: The trajectory (its segments give the values between samples).
        s: Its dense samples, in time order (both sides of every junction and knot).
        work: Robot and cell.
        limits: The limits it is checked against.

    Returns:
        The peak times, shape (m,), strictly inside sample steps of at least ``JUMP_S``.
    """
    use = bound_use(s, work, limits, traj.jerk_limited)
    return _search(traj, s, work, limits, use)[0]


def with_peaks(traj: Trajectory, s: Samples, work: Workcell, limits: LimitSet) -> Samples:
    """``s`` with the samples of :func:`peak_times` added, in time order."""
    return peaks_added(traj, s, Quantities.of(s, work, limits), work, limits)[0]


def peaks_added(
    traj: Trajectory, s: Samples, quantities: Quantities, work: Workcell, limits: LimitSet
) -> tuple[Samples, Quantities]:
    """:func:`with_peaks` of samples whose :class:`Quantities` are known, with the quantities
    of the result (the samples of the peaks, and their quantities, are those the search
    evaluated)."""
    use = use_of(s, quantities, limits, traj.jerk_limited)
    extra, found = _search(traj, s, work, limits, use)
    if found is None:
        return s, quantities
    more, more_q = found
    order = np.argsort(np.concatenate([s.t, extra]), kind="stable")
    merged = Samples(
        *(
            np.concatenate([getattr(s, f), getattr(more, f)]).take(order, axis=0)
            for f in Samples.__dataclass_fields__
        )
    )
    return merged, quantities.merged(more_q, order)


class _RowUse:
    """The use of one quantity per row of a peak search (one :func:`bound_use` column a row)
    at any times, each kind of quantity evaluated on its own rows only (the values
    :func:`bound_use` gives, operation for operation)."""

    def __init__(self, traj: Trajectory, work: Workcell, limits: LimitSet, cols: np.ndarray):
        self.traj, self.work, self.limits = traj, work, limits
        lim = limits.joints
        jerk = traj.jerk_limited
        blocks = 5 if jerk else 4
        kinds = np.where(cols == 4 * blocks, blocks, cols // 4)  # column block; retention last
        joints = cols % 4
        # Rows of a joint state (position, velocity, acceleration, jerk): the state's column
        # among q, q̇, q̈, q⃛ side by side, and use = |value − offset| / scale (the offset is
        # the range's middle for a position, 0 otherwise: x − 0.0 is x).
        state = np.flatnonzero(kinds < blocks - 1)
        self.state_rows = state
        self.state_cols = cols.take(state)
        mid = 0.5 * (lim.position_max + lim.position_min)
        half = np.maximum(0.5 * (lim.position_max - lim.position_min), 1e-300)
        offset = np.concatenate([mid, np.zeros(12)])
        scale = np.concatenate([half, lim.velocity, lim.acceleration, lim.jerk])
        self.state_off = offset.take(self.state_cols)[:, None]
        self.state_div = scale.take(self.state_cols)[:, None]
        self.torque_rows = np.flatnonzero(kinds == blocks - 1)
        self.torque_joints = joints.take(self.torque_rows)
        self.torque_div = lim.effort.take(self.torque_joints)[:, None]
        self.retention_rows = np.flatnonzero(kinds == blocks)

    def __call__(self, x: np.ndarray, at: np.ndarray | None) -> tuple[np.ndarray, Samples]:
        """Use of each row's quantity along times ``x`` (U, P), row r along ``x[at[r]]``
        (``at`` None: along ``x[r]``); and the samples at ``x.ravel()``."""
        smp = self.traj.sample(x.ravel())
        return self.values(smp, x.shape, at), smp

    def values(
        self,
        smp: Samples,
        shape: tuple[int, int],
        at: np.ndarray | None,
        known: Quantities | None = None,
    ) -> np.ndarray:
        """:meth:`__call__` of the samples ``smp`` of times of ``shape`` (U, P); ``known``:
        their quantities, if computed."""
        n_x, n_pts = shape
        out = np.empty((n_x if at is None else len(at), n_pts))
        rows = self.state_rows
        if rows.size:
            src = rows if at is None else at.take(rows)
            states = [smp.q, smp.qd, smp.qdd] + ([smp.qddd] if self.traj.jerk_limited else [])
            all_states = np.concatenate(states, axis=1).reshape(n_x, n_pts, -1)
            vals = all_states[src, :, self.state_cols]
            out[rows] = np.abs(vals - self.state_off) / self.state_div
        for rows in (self.torque_rows, self.retention_rows):
            if not rows.size:
                continue
            # Torque and retention: once per distinct time sequence their rows follow.
            if at is None:
                used, which = rows, np.arange(len(rows))
            else:
                used, which = np.unique(at.take(rows), return_inverse=True)
            if known is not None or len(used) == n_x:  # all the samples (used: 0 … n_x − 1)
                q, qd, qdd, magnet = smp.q, smp.qd, smp.qdd, smp.magnet
                idx = None
            else:
                idx = (used[:, None] * n_pts + np.arange(n_pts)).ravel()
                q, qd, qdd = (a.take(idx, axis=0) for a in (smp.q, smp.qd, smp.qdd))
                magnet = smp.magnet.take(idx)
            if known is not None:
                which = used.take(which)  # rows of all the samples
            if rows is self.torque_rows:
                if known is not None:
                    tau = known.torque[: n_x * n_pts]
                else:
                    tau = torques_at(self.work, q, qd, qdd, magnet, self.limits.payload_kg)
                vals = tau.reshape(-1, n_pts, 4)[which, :, self.torque_joints]
                out[rows] = np.abs(vals) / self.torque_div
            else:
                if known is not None:
                    acc = known.retention[: n_x * n_pts].reshape(-1, n_pts)
                else:
                    acc = retention_at(self.work, q, qd, qdd, magnet).reshape(-1, n_pts)
                out[rows] = acc.take(which, axis=0) / self.limits.retention_accel_m_s2
        return out


def _search(
    traj: Trajectory, s: Samples, work: Workcell, limits: LimitSet, use: np.ndarray
) -> tuple[np.ndarray, tuple[Samples, Quantities] | None]:
    """:func:`peak_times` from the use of every bound at the samples (:func:`bound_use`), and
    the samples at those times with their quantities (None when there are none)."""
    t = s.t
    none = np.zeros(0), None
    if len(t) < 3:
        return none
    steps = (t[1:] - t[:-1]) >= JUMP_S
    # Local maxima at REFINE_FROM or more: above the sample before, not below the one after
    # (the first and last samples have no neighbour on that side).
    peak = use >= REFINE_FROM
    peak[1:] &= use[1:] > use[:-1]
    peak[:-1] &= use[:-1] >= use[1:]
    rows, cols = np.nonzero(peak)
    before = rows >= 1  # the step before the sample
    after = rows < len(t) - 1  # the step after it
    a_idx = np.concatenate([rows[before] - 1, rows[after]])
    c_idx = np.concatenate([cols[before], cols[after]])
    ok = steps.take(a_idx)
    if not ok.any():
        return none
    # A step searched twice for one quantity (beside two of its peaks) is searched once.
    n_col = use.shape[1]
    pair = np.unique((a_idx * n_col + c_idx)[ok])
    a_idx, c_idx = pair // n_col, pair % n_col
    rows = np.arange(len(a_idx))
    value = _RowUse(traj, work, limits, c_idx)
    # The first stage's points depend on the step alone: sampled once per step.
    steps_used, at = np.unique(a_idx, return_inverse=True)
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
    # The candidates: each row's vertex, then its best point (from the last stage's samples),
    # with every quantity (the peaks found among them are added to the samples).
    last_rows = rows if along is None else along
    at_best = last_rows * PEAK_POINTS + i
    at_par = traj.sample(x_par)
    cand = Samples(
        *(
            np.concatenate([getattr(at_par, f), getattr(at_xs, f).take(at_best, axis=0)])
            for f in Samples.__dataclass_fields__
        )
    )
    cand_q = Quantities.of(cand, work, limits)
    f_par = value.values(at_par, (len(rows), 1), None, cand_q)[:, 0]
    take_par = f_par > best_f
    best = np.where(take_par, x_par, best_x)
    lo, hi = t.take(a_idx), t.take(a_idx + 1)
    found = (best > lo) & (best < hi)
    times, first = np.unique(best[found], return_index=True)
    if times.size == 0:
        return none
    pick = np.where(take_par, rows, len(rows) + rows)[found].take(first)
    more = Samples(*(getattr(cand, f).take(pick, axis=0) for f in Samples.__dataclass_fields__))
    return times, (more, Quantities(cand_q.torque.take(pick, axis=0), cand_q.retention.take(pick)))


__all__ = ["PEAK_POINTS", "PEAK_STAGES", "REFINE_FROM", "peak_times", "peaks_added", "with_peaks"]
