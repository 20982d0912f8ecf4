"""V+ programs for the controller: one planned cycle, or the live game.

V+ runs its own motion profiles, so these programs run the stop-and-go timing of the report
(``seed``, trapezoids, or ``seed-scurve``, S-curves) with the per-motion slow-downs that
timing needs, in the slot and sort order asked for (docs/vplus.md):

* :mod:`~scara_traj.vplus.frames`: location numbers and world-frame offsets from the taught
  ``origin``;
* :mod:`~scara_traj.vplus.motions`: each motion's slow-down factor and its SPEED/ACCEL;
* :mod:`~scara_traj.vplus.program`: :func:`to_vplus` (one plan) and :func:`cycle_program`
  (a transcript's game and sort, with the predicted duration);
* :mod:`~scara_traj.vplus.sorttable`: the sort order of every terminal board;
* :mod:`~scara_traj.vplus.live`: :func:`live_program`, the interactive game ``ttt()``.
"""

from __future__ import annotations

from scara_traj.vplus.frames import location_name, location_number, program_locations
from scara_traj.vplus.live import live_program
from scara_traj.vplus.motions import FAMILIES, Motion, family_of, leg_motions
from scara_traj.vplus.program import VplusProgram, cycle_program, to_vplus

__all__ = [
    "FAMILIES",
    "Motion",
    "VplusProgram",
    "cycle_program",
    "family_of",
    "leg_motions",
    "live_program",
    "location_name",
    "location_number",
    "program_locations",
    "to_vplus",
]
