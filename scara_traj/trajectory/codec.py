"""Segments as plain JSON values and back, checked on the way in (finite numbers, grids that
start at 0 and increase, the right shapes): what :meth:`Trajectory.to_dict
<scara_traj.trajectory.Trajectory.to_dict>` and ``from_dict`` are made of."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from scara_traj.trajectory.paths import LegPath, PathPiece
from scara_traj.trajectory.segments import DOF, PathSegment, PolySegment, Segment


def segment_to_dict(seg: Segment) -> dict | None:
    """A segment as JSON values (floats exact), or None for a :class:`PathSegment` along a path
    other than a :class:`~scara_traj.trajectory.paths.LegPath` (or any other segment type)."""
    if isinstance(seg, PolySegment):
        return {"type": "poly", "breaks": seg.breaks.tolist(), "coeffs": seg.coeffs.tolist()}
    if isinstance(seg, PathSegment) and isinstance(seg.path, LegPath):
        path = seg.path
        return {
            "type": "path",
            "pieces": [
                [p.s0, p.s1, p.kind, p.a.tolist(), p.b.tolist(), p.lift, p.ease]
                for p in path.pieces
            ],
            "length": path.length,
            "junctions": list(path.junctions),
            "grid": seg.grid.tolist(),
            "sd": seg.sd.tolist(),
            "times": seg.times.tolist(),
            "sdd": seg.sdd.tolist(),
        }
    return None


def segment_from_dict(s: Mapping) -> Segment:
    """The segment of :func:`segment_to_dict`.

    Raises:
        ValueError, TypeError, KeyError: for anything else.
    """
    if s["type"] == "poly":
        breaks = _increasing(s["breaks"])
        return PolySegment(breaks, _finite(s["coeffs"], (len(breaks) - 1, DOF, 4)))
    if s["type"] != "path":
        raise ValueError(f"unknown segment type {s['type']!r}")
    pieces = []
    for s0, s1, kind, a, b, lift, ease in s["pieces"]:
        if kind not in ("line", "transit") or ease not in ("none", "out", "in"):
            raise ValueError(f"unknown path piece {kind!r}/{ease!r}")
        s0, s1 = number(s0), number(s1)
        if not s1 > s0:
            raise ValueError("a path piece must have a positive length")
        pieces.append(
            PathPiece(s0, s1, kind, _finite(a, (DOF,)), _finite(b, (DOF,)), number(lift), ease)
        )
    if not pieces:
        raise ValueError("a path needs a piece")
    path = LegPath(tuple(pieces), number(s["length"]), tuple(number(j) for j in s["junctions"]))
    grid = _increasing(s["grid"])
    n = len(grid)
    sd = _finite(s["sd"], (n,))
    if np.any(sd < 0):
        raise ValueError("path velocities must be ≥ 0")
    times = _increasing(s["times"])
    return PathSegment(path, grid, sd, _finite(times, (n,)), _finite(s["sdd"], (n - 1,)))


def number(value: Any) -> float:
    """``value`` as a float if it is a finite JSON number (not a boolean), else ValueError."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{value!r} is not a finite number")
    return float(value)


def boolean(value: Any) -> bool:
    """``value`` if it is a boolean, else TypeError."""
    if not isinstance(value, bool):
        raise TypeError(f"{value!r} is not a boolean")
    return value


def _finite(values: Any, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.array(values, dtype=float)
    if arr.shape != shape or not np.all(np.isfinite(arr)):
        raise ValueError(f"an array of shape {arr.shape} where {shape} finite values belong")
    return arr


def _increasing(values: Any, strict: bool = True) -> np.ndarray:
    arr = np.array(values, dtype=float)
    if arr.ndim != 1 or len(arr) < 2 or arr[0] != 0.0 or not np.all(np.isfinite(arr)):
        raise ValueError("a grid must be finite and start at 0")
    steps = np.diff(arr)
    if np.any(steps <= 0) if strict else np.any(steps < 0):
        raise ValueError("a grid must increase")
    return arr


__all__ = ["boolean", "number", "segment_from_dict", "segment_to_dict"]
