"""The two kinds of segment every timed trajectory is made of, and the samples they give.

* :class:`PolySegment` — piecewise cubic polynomials (constant jerk per piece) in every joint:
  holds, trapezoids, S-curves and ruckig profiles are exactly of this form;
* :class:`PathSegment` — a geometric path ``q(s)`` with a piecewise-constant path acceleration
  ``s̈`` between grid points (toppra's parametrisation), sampled through the chain rule.

Both can be sampled at any times (position, velocity, acceleration, jerk), and slowed down
uniformly by a time-scaling factor.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Protocol

import numpy as np

from scara_traj.budget import sample_count
from scara_traj.config import readonly_array

DOF = 4


@dataclass(frozen=True)
class Samples:
    """Joint states at sample times.

    Attributes:
        t: Times in [s], shape (n,).
        q: Positions, shape (n, 4), in [rad, rad, m, rad].
        qd: Velocities, shape (n, 4), per second.
        qdd: Accelerations, shape (n, 4), per second².
        qddd: Jerks, shape (n, 4), per second³.
        magnet: Whether the magnet is on, shape (n,).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    qddd: np.ndarray
    magnet: np.ndarray


class Segment(Protocol):
    """A piece of trajectory starting at local time 0."""

    @property
    def duration_s(self) -> float:
        """Duration in [s]."""
        ...

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd, qddd) at local times ``t`` in [s] (clipped to the segment)."""
        ...

    def time_scaled(self, factor: float) -> Segment:
        """The same motion slowed down: velocities × factor, accelerations × factor² ..."""
        ...

    def knot_times(self) -> np.ndarray:
        """Interior times in [s] where derivatives may jump (sampled from both sides)."""
        ...


@dataclass(frozen=True)
class PolySegment:
    """Piecewise cubic joint motion (constant jerk on each piece).

    On piece k, for local time τ = t − breaks[k] in [0, breaks[k+1] − breaks[k]]::

        q = p + v τ + a τ²/2 + j τ³/6

    Attributes:
        breaks: Piece boundaries in [s], shape (m + 1,), starting at 0.
        coeffs: Shape (m, 4, 4): per piece, per joint, (p, v, a, j).
    """

    breaks: np.ndarray
    coeffs: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "breaks", readonly_array(self.breaks))
        object.__setattr__(self, "coeffs", readonly_array(self.coeffs))
        if self.breaks.ndim != 1 or self.coeffs.shape != (len(self.breaks) - 1, DOF, 4):
            raise ValueError("PolySegment: breaks (m+1,) and coeffs (m, 4, 4) must agree")

    @property
    def duration_s(self) -> float:
        return float(self.breaks[-1])

    @staticmethod
    def hold(q: np.ndarray, duration_s: float) -> PolySegment:
        """Rest at ``q`` for ``duration_s``."""
        c = np.zeros((1, DOF, 4))
        c[0, :, 0] = q
        return PolySegment(np.array([0.0, duration_s]), c)

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        t = _clip_times(t, self.duration_s)
        k = np.searchsorted(self.breaks, t, side="right") - 1
        k = np.minimum(np.maximum(k, 0), len(self.breaks) - 2)
        return poly_states(self.planes, k, t - self.breaks[k])

    @cached_property
    def planes(self) -> tuple[np.ndarray, ...]:
        """The coefficients as contiguous (m, 4) arrays, one per piece and joint: p, v, a,
        a/2, j (what :func:`poly_states` takes)."""
        c = self.coeffs
        p, v, a, j = (np.ascontiguousarray(c[..., i]) for i in range(4))
        return p, v, a, a / 2, j

    def knot_times(self) -> np.ndarray:
        """Interior piece boundaries in [s] (where acceleration or jerk may jump)."""
        return self.breaks[1:-1]

    def end_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd) at the end."""
        q, qd, qdd, _ = self.sample(np.array([self.duration_s]))
        return q[0], qd[0], qdd[0]

    def time_scaled(self, factor: float) -> PolySegment:
        if not 0 < factor <= 1:
            raise ValueError(f"time-scaling factor must be in (0, 1] (got {factor})")
        powers = factor ** np.arange(4)
        return PolySegment(self.breaks / factor, self.coeffs * powers)


class GeometricPath(Protocol):
    """A path q(s) with derivatives: ``path(s, order)`` returns shape (n, 4)."""

    def __call__(self, s: np.ndarray, order: int = 0) -> np.ndarray: ...


@dataclass(frozen=True)
class PathSegment:
    """A geometric path timed by a piecewise-constant path acceleration (toppra's output).

    Attributes:
        path: The geometric path q(s) with derivatives up to order 3.
        grid: Path parameters of the grid points, shape (N + 1,).
        sd: Path velocity ṡ at each grid point, shape (N + 1,).
        times: Time at each grid point in [s], shape (N + 1,), from 0.
        sdd: Constant path acceleration on each interval, shape (N,).
    """

    path: GeometricPath = field(compare=False)
    grid: np.ndarray
    sd: np.ndarray
    times: np.ndarray
    sdd: np.ndarray

    def __post_init__(self) -> None:
        for name in ("grid", "sd", "times", "sdd"):
            object.__setattr__(self, name, readonly_array(getattr(self, name)))

    @staticmethod
    def from_velocities(path: GeometricPath, grid: np.ndarray, sd: np.ndarray) -> PathSegment:
        """Time a path from ṡ at its grid points (constant s̈ on each interval)."""
        grid = np.asarray(grid, dtype=float)
        sd = np.maximum(np.asarray(sd, dtype=float), 0.0)
        ds = np.diff(grid)
        dt = 2.0 * ds / np.maximum(sd[:-1] + sd[1:], 1e-300)
        sdd = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * ds)
        return PathSegment(path, grid, sd, np.concatenate([[0.0], np.cumsum(dt)]), sdd)

    @property
    def duration_s(self) -> float:
        return float(self.times[-1])

    def knot_times(self) -> np.ndarray:
        """Interior grid-point times in [s] (where the path acceleration may jump)."""
        return self.times[1:-1]

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        t = _clip_times(t, self.duration_s)
        # Interval k of each time: how many interior grid times lie at or before it (the
        # clipped times lie in [0, duration], NaN in the last interval).
        k = np.searchsorted(self._inner_times, t, side="right")
        t0, u, sd_k, s0, s1 = self._intervals.take(k, axis=1)
        tau = t - t0
        sd = sd_k + u * tau
        s = np.minimum(s0 + sd_k * tau + 0.5 * u * tau * tau, s1)
        by_joint = getattr(self.path, "derivatives_by_joint", None)
        if by_joint is not None:  # one pass over the path's pieces, one row per joint
            q, p1, p2, p3 = by_joint(s)
            qd = p1 * sd
            qdd = p2 * (sd * sd) + p1 * u
            qddd = p3 * (sd**3) + 3.0 * p2 * (sd * u)
            return tuple(np.ascontiguousarray(x.T) for x in (q, qd, qdd, qddd))  # type: ignore[return-value]
        derivatives = getattr(self.path, "derivatives", None)
        if derivatives is not None:  # one pass over the path's pieces for all four
            q, p1, p2, p3 = derivatives(s)
        else:
            p1, p2, p3 = (self.path(s, order) for order in (1, 2, 3))
            q = self.path(s, 0)
        qd = p1 * sd[:, None]
        qdd = p2 * (sd * sd)[:, None] + p1 * u[:, None]
        qddd = p3 * (sd**3)[:, None] + 3.0 * p2 * (sd * u)[:, None]
        return q, qd, qdd, qddd

    @cached_property
    def _inner_times(self) -> np.ndarray:
        """The interior grid times [s], contiguous (what :meth:`sample` searches)."""
        return np.ascontiguousarray(self.times[1:-1])

    @cached_property
    def _intervals(self) -> np.ndarray:
        """Per interval, as one (5, N) array gathered for all times at once: start time [s],
        s̈, ṡ at its start, s at its start and at its end."""
        return np.vstack([self.times[:-1], self.sdd, self.sd[:-1], self.grid[:-1], self.grid[1:]])

    def time_scaled(self, factor: float) -> PathSegment:
        if not 0 < factor <= 1:
            raise ValueError(f"time-scaling factor must be in (0, 1] (got {factor})")
        return PathSegment(
            self.path, self.grid, self.sd * factor, self.times / factor, self.sdd * factor**2
        )


def poly_states(
    planes: tuple[np.ndarray, ...], k: np.ndarray, tau: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(q, qd, qdd, qddd) of cubic pieces: piece ``k[i]`` of ``planes`` (p, v, a, a/2, j,
    each (m, 4)) at ``tau[i]`` [s] from its start, each shape (n, 4).

    ``q = p + τ (v + τ (a/2 + τ j / 6))``, ``q̇ = v + τ (a + τ j / 2)``, ``q̈ = a + τ j``.
    """
    p, v, a, a2, j = (plane.take(k, axis=0) for plane in planes)  # take: no fancy-index cost
    tau = tau[:, None]
    tj = tau * j
    q = p + tau * (v + tau * (a2 + tj / 6))
    qd = v + tau * (a + tj / 2)
    qdd = a + tj
    return q, qd, qdd, j


def _clip_times(t: np.ndarray, duration_s: float) -> np.ndarray:
    """``t`` as a 1-D float array clipped to [0, ``duration_s``] (np.clip, without its
    per-call overhead)."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1:
        t = np.atleast_1d(t)
    return np.minimum(np.maximum(t, 0.0), duration_s)


def local_sample_times(seg: Segment, rate_hz: float) -> np.ndarray:
    """Sample times of one segment: uniform at ``rate_hz`` or finer, both ends, and both
    sides of every interior knot (a peak at an acceleration jump is not missed)."""
    d = seg.duration_s
    knots = seg.knot_times()
    n = sample_count(d, rate_hz, 2 * len(knots))  # BudgetError before allocating
    if not len(knots) and d / (n - 1) >= np.finfo(float).tiny:
        return _grid(d, n)  # a normal step: already increasing, np.unique would keep it all
    left = np.minimum(np.maximum(knots - 1e-12, 0.0), d)
    times = np.concatenate([_grid(d, n), knots, left])
    times.sort()  # np.unique's own steps (its sort, its mask), without its overhead
    keep = np.empty(len(times), dtype=bool)
    keep[:1] = True
    np.not_equal(times[1:], times[:-1], out=keep[1:])
    return times[keep]


def _grid(d: float, n: int) -> np.ndarray:
    """``np.linspace(0.0, d, n)`` for n >= 2 (its arithmetic, without its overhead)."""
    y = np.arange(n, dtype=float)
    step = d / (n - 1)
    if step == 0:  # linspace's handling of denormal steps
        y /= n - 1
        y *= d
    else:
        y *= step
    y[-1] = d
    return y


__all__ = [
    "DOF",
    "GeometricPath",
    "PathSegment",
    "PolySegment",
    "Samples",
    "Segment",
    "local_sample_times",
    "poly_states",
]
