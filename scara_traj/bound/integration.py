"""Exact integration of piecewise-constant controls, one joint at a time (numpy only).

A joint whose control is constant on each interval — its acceleration (state q, q̇: quadratic
position pieces) or its jerk (state q, q̇, q̈: cubic pieces) — has knot states that follow in
closed form, and an end state that is affine in the controls. :func:`corrected_controls` uses
that to make a collocated motion end exactly on its target.
"""

from __future__ import annotations

import numpy as np


def propagate(x0: np.ndarray, u: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """Knot states of one joint from ``x0`` under constant controls per interval.

    Args:
        x0: (q, q̇) or (q, q̇, q̈) at the start, in [rad] or [m] and their rates.
        u: Control per interval (acceleration, or jerk when ``len(x0) == 3``), shape (K,).
        dt: Interval durations [s], shape (K,).

    Returns:
        The states at the K + 1 knots, shape (K + 1, len(x0)).
    """
    out = np.empty((len(u) + 1, len(x0)))
    out[0] = x0
    for k, (c, h) in enumerate(zip(u, dt, strict=True)):
        x = out[k]
        if len(x0) == 2:
            out[k + 1] = (x[0] + h * x[1] + 0.5 * c * h * h, x[1] + c * h)
        else:
            out[k + 1] = (
                x[0] + h * (x[1] + h * (x[2] / 2 + h * c / 6)),
                x[1] + h * (x[2] + h * c / 2),
                x[2] + c * h,
            )
    return out


def end_map(dt: np.ndarray, order: int) -> np.ndarray:
    """Effect of a unit control on each interval on the end state.

    Args:
        dt: Interval durations [s], shape (K,).
        order: State size: 2 for (q, q̇) under accelerations, 3 for (q, q̇, q̈) under jerks.

    Returns:
        B of shape (order, K): the end state is ``propagate(x0, 0, dt)[-1] + B @ u``.
    """
    r = np.concatenate([np.cumsum(dt[::-1])[::-1][1:], [0.0]])  # time left after each
    if order == 2:
        return np.vstack([dt * (dt / 2 + r), dt])
    return np.vstack(
        [dt**3 / 6 + dt**2 / 2 * r + dt * r * r / 2, dt**2 / 2 + dt * r, dt],
    )


def corrected_controls(
    x0: np.ndarray, x1: np.ndarray, u: np.ndarray, dt: np.ndarray, free: np.ndarray
) -> np.ndarray:
    """Least-norm change of the free controls so that the motion ends exactly at ``x1``.

    Args:
        x0: Start state, as for :func:`propagate`.
        x1: Target end state, the same size.
        u: Controls per interval, shape (K,).
        dt: Interval durations [s], shape (K,).
        free: Which controls may change, boolean of shape (K,).

    Returns:
        The corrected controls, shape (K,) (``u`` itself when none is free).
    """
    end = propagate(x0, u, dt)[-1]
    if not np.any(free):
        return u
    b = end_map(dt, len(x0))[:, free]
    delta = np.linalg.lstsq(b, x1 - end, rcond=None)[0]
    out = np.array(u, dtype=float)
    out[free] += delta
    return out


__all__ = ["corrected_controls", "end_map", "propagate"]
