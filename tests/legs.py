"""``place_leg(work, "s1,1", "c5")``: a leg between two named places of a workcell, the shorthand
of the tests (down at both ends and carrying unless told)."""

from __future__ import annotations

from scara_traj.cell import Workcell
from scara_traj.planner import Leg, make_leg, station_of


def place_leg(
    work: Workcell,
    src: str = "s1,1",
    dst: str = "c5",
    carrying: bool = True,
    src_down: bool = True,
    dst_down: bool = True,
) -> Leg:
    """The leg from ``src`` to ``dst`` (names of ``work``'s places)."""
    return make_leg(
        station_of(work, src),
        station_of(work, dst),
        src_down=src_down,
        dst_down=dst_down,
        carrying=carrying,
    )
