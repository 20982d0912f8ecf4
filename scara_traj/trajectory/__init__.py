"""The one Trajectory type every timing method returns, its segments and their samples.

- :mod:`~scara_traj.trajectory.segments`: :class:`PolySegment`, :class:`PathSegment`,
  :class:`Samples`;
- :mod:`~scara_traj.trajectory.paths`: a leg's blended geometric path as data (:class:`LegPath`);
- :mod:`~scara_traj.trajectory.codec`: segments as JSON values and back;
- :mod:`~scara_traj.trajectory.core`: :class:`Trajectory` (with ``to_dict``/``from_dict`` and
  the one dwell constructor, :meth:`Trajectory.dwell`), :class:`SegmentInfo`, :class:`Event`,
  :func:`concatenate`.
"""

from scara_traj.trajectory.core import (
    MAGNET_ON_KINDS,
    SEGMENT_KINDS,
    Event,
    SegmentInfo,
    Trajectory,
    concatenate,
)
from scara_traj.trajectory.segments import (
    DOF,
    GeometricPath,
    PathSegment,
    PolySegment,
    Samples,
    Segment,
    local_sample_times,
)

__all__ = [
    "DOF",
    "MAGNET_ON_KINDS",
    "SEGMENT_KINDS",
    "Event",
    "GeometricPath",
    "PathSegment",
    "PolySegment",
    "Samples",
    "Segment",
    "SegmentInfo",
    "Trajectory",
    "concatenate",
    "local_sample_times",
]
