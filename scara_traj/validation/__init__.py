"""Dense validation of a trajectory against every limit and rule (docs/timing.md, "The
validator").

A trajectory is valid when, sampled at 1 kHz or finer (both sides of every segment junction
and knot included, and the continuous maximum of every limited quantity between samples
added), no joint leaves its range and no velocity, acceleration, jerk (for jerk-limited
methods), torque or payload-retention value exceeds its bound by more than 1e-6 relative; the
tool rests within 0.1 mm of the slot or circle whenever the magnet switches; below the
clearance height the tool moves vertically only; a carried pawn's body stays ``pawn_gap_m``
above every other pawn it overlaps; and the samples agree with each other.

Every function takes the trajectory or its samples first, then the workcell, then the limits.

- :mod:`~scara_traj.validation.limits`: :class:`LimitSet` and :func:`limit_set`;
- :mod:`~scara_traj.validation.quantities`: torques, bound use, worst ratios;
- :mod:`~scara_traj.validation.peaks`: the maxima between samples;
- :mod:`~scara_traj.validation.rules`: the rules comparing samples with each other;
- :mod:`~scara_traj.validation.validator`: :func:`validate`, :func:`validate_samples`,
  :func:`require_valid` and the :class:`ValidationReport`.

Checking a file of samples (``scara-traj check``) is :mod:`scara_traj.check`.
"""

from scara_traj.validation.limits import LimitSet, limit_set
from scara_traj.validation.peaks import peak_times, with_peaks
from scara_traj.validation.quantities import Ratio, bound_use, dynamic_ratios, joint_torques
from scara_traj.validation.rules import JUMP_S, REL_TOL
from scara_traj.validation.validator import (
    RATE_HZ,
    ValidationReport,
    require_valid,
    validate,
    validate_samples,
)

__all__ = [
    "JUMP_S",
    "RATE_HZ",
    "REL_TOL",
    "LimitSet",
    "Ratio",
    "ValidationReport",
    "bound_use",
    "dynamic_ratios",
    "joint_torques",
    "limit_set",
    "peak_times",
    "require_valid",
    "validate",
    "validate_samples",
    "with_peaks",
]
