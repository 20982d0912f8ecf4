"""The peak search against brute force (docs/timing.md, "The validator").

The validator searches the maximum of every limited quantity between its 1 kHz samples
(:func:`~scara_traj.validation.peak_times`). Here the same quantities are sampled by brute
force instead: at 100 kHz over the whole leg (both sides of every knot included), then at
10 MHz over ±10 µs around the best local maxima of that sampling. On timed carrying legs of
three methods (trapezoids, a toppra path, a jerk-limited ruckig profile), every worst ratio
the validator reports agrees with the brute-force maximum far inside the validator's 1e-6
tolerance: exactly where the search refines (uses from 0.95 of the bound), never above it
elsewhere.
"""

from __future__ import annotations

import numpy as np
import pytest
from legs import place_leg

from scara_traj.config import JOINT_NAMES
from scara_traj.timing import TimingContext, time_leg
from scara_traj.validation import bound_use, limit_set, validate

FINE_HZ = 1e5
"""The brute-force grid: 100 kHz."""
ZOOM_S = 1e-5
"""Half-width of the 10 MHz window around each candidate maximum [s]."""
ZOOM_POINTS = 201
"""Points of that window (a 0.1 µs step)."""
CANDIDATES = 8
"""Local maxima of the 100 kHz sampling zoomed in on, per quantity."""


def _brute_force_use(traj, work, lim) -> np.ndarray:
    """Max over time of every bound_use column, by brute-force sampling."""
    fine = traj.dense_samples(FINE_HZ)
    use = bound_use(fine, work, lim, traj.jerk_limited)
    best = use.max(axis=0)
    zoom = np.linspace(-ZOOM_S, ZOOM_S, ZOOM_POINTS)
    centres = []
    for col in range(use.shape[1]):
        u = use[:, col]
        local = np.flatnonzero((u[1:-1] >= u[:-2]) & (u[1:-1] >= u[2:])) + 1
        top = local[np.argsort(u[local])[-CANDIDATES:]]
        centres.append(fine.t[top])
    t = np.clip(np.concatenate(centres)[:, None] + zoom, 0.0, traj.duration_s).ravel()
    zoomed = bound_use(traj.sample(t), work, lim, traj.jerk_limited)
    return np.maximum(best, zoomed.max(axis=0))


@pytest.fixture(scope="module")
def legs(work):
    """The carrying leg s1,1 → c5 timed by seed, toppra and ruckig."""
    lim = limit_set(work)
    out = []
    for method in ("seed", "toppra", "ruckig"):
        out.append(
            (method, time_leg(place_leg(work), work, method, lim, TimingContext(work.robot)))
        )
    return lim, out


def test_worst_ratios_match_brute_force_sampling(work, legs) -> None:
    lim, timed = legs
    refined = 0
    for label, traj in timed:
        report = validate(traj, work, lim)
        assert report.ok, label
        ref = _brute_force_use(traj, work, lim)
        rules = ["velocity", "acceleration"] + (["jerk"] if traj.jerk_limited else [])
        columns = {
            f"{rule} {name}": 4 * (k + 1) + j
            for k, rule in enumerate(rules)
            for j, name in enumerate(JOINT_NAMES)
        }
        columns |= {
            f"torque {name}": 4 * (len(rules) + 1) + j for j, name in enumerate(JOINT_NAMES)
        }
        columns["retention"] = ref.size - 1
        assert set(columns) == set(report.ratios), label
        for key, col in columns.items():
            got, want = report.ratios[key].ratio, float(ref[col])
            if want >= 0.95:  # searched between samples: the continuous maximum itself
                refined += 1
                assert got == pytest.approx(want, rel=1e-8, abs=1e-12), (label, key)
            else:  # sampled at 1 kHz only: never above the true maximum
                assert got <= want * (1 + 1e-12), (label, key)
    assert refined >= 6  # each leg has bounds in use (a time-optimal leg, a trapezoid's peak)
