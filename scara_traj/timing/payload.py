"""A timed leg as plain JSON values and back (the leg store's entries): every segment type
of the timing methods, checked on the way back in (finite, increasing, the right shapes)."""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from scara_traj.timing.paths import LegPath, PathPiece
from scara_traj.trajectory import (
    DOF,
    Event,
    PathSegment,
    PolySegment,
    Segment,
    SegmentInfo,
    Trajectory,
)


def _segment_payload(seg: Segment) -> dict | None:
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


def to_payload(traj: Trajectory) -> dict | None:
    """A trajectory as plain JSON values (floats exact), or None if a segment is neither a
    :class:`~scara_traj.trajectory.PolySegment` nor a
    :class:`~scara_traj.trajectory.PathSegment` along a
    :class:`~scara_traj.timing.paths.LegPath`."""
    segments = [_segment_payload(s) for s in traj.segments]
    if any(s is None for s in segments):
        return None
    return {
        "method": traj.method,
        "jerk_limited": traj.jerk_limited,
        "segments": segments,
        "info": [[i.kind, i.src, i.dst, i.carrying] for i in traj.info],
        "events": [[e.time_s, e.kind, e.location, e.dwell_s] for e in traj.events],
        "places": [[n, x, y] for n, x, y in traj.places],
    }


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


def _segment(s: Mapping) -> Segment:
    if s["type"] == "poly":
        breaks = _increasing(s["breaks"])
        return PolySegment(breaks, _finite(s["coeffs"], (len(breaks) - 1, DOF, 4)))
    if s["type"] != "path":
        raise ValueError(f"unknown segment type {s['type']!r}")
    pieces = []
    for s0, s1, kind, a, b, lift, ease in s["pieces"]:
        if kind not in ("line", "transit") or ease not in ("none", "out", "in"):
            raise ValueError(f"unknown path piece {kind!r}/{ease!r}")
        s0, s1 = _number(s0), _number(s1)
        if not s1 > s0:
            raise ValueError("a path piece must have a positive length")
        pieces.append(
            PathPiece(s0, s1, kind, _finite(a, (DOF,)), _finite(b, (DOF,)), _number(lift), ease)
        )
    if not pieces:
        raise ValueError("a path needs a piece")
    path = LegPath(tuple(pieces), _number(s["length"]), tuple(_number(j) for j in s["junctions"]))
    grid = _increasing(s["grid"])
    n = len(grid)
    sd = _finite(s["sd"], (n,))
    if np.any(sd < 0):
        raise ValueError("path velocities must be ≥ 0")
    times = _increasing(s["times"])
    return PathSegment(path, grid, sd, _finite(times, (n,)), _finite(s["sdd"], (n - 1,)))


def from_payload(payload: Mapping) -> Trajectory:
    """The trajectory of :func:`to_payload`.

    Raises:
        ValueError, TypeError, KeyError: for anything that is not such a payload (wrong
            shapes, non-finite numbers, grids that do not start at 0 and increase, unknown
            segment kinds, …).
    """
    segments = tuple(_segment(s) for s in payload["segments"])
    info = tuple(
        SegmentInfo(str(kind), str(src), str(dst), _bool(carrying))
        for kind, src, dst, carrying in payload["info"]
    )
    events = tuple(
        Event(_number(t), str(kind), str(loc), _number(dwell))
        for t, kind, loc, dwell in payload["events"]
    )
    places = tuple((str(n), _number(x), _number(y)) for n, x, y in payload["places"])
    return Trajectory(
        segments,
        info,
        events,
        str(payload["method"]),
        _bool(payload["jerk_limited"]),
        places,
    )


def _number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{value!r} is not a finite number")
    return float(value)


def _bool(value: Any) -> bool:
    if not isinstance(value, bool):
        raise TypeError(f"{value!r} is not a boolean")
    return value


def payload_checksum(payload_text: str | bytes) -> str:
    """SHA-256 (hex) of an entry's payload line, as written."""
    data = payload_text.encode() if isinstance(payload_text, str) else payload_text
    return hashlib.sha256(data).hexdigest()
