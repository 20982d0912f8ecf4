"""Jobs for the robot: the placements of a game and the clearing of the board (sort).

A :class:`Job` moves one pawn from ``pick`` to ``place`` (location names such as ``s1,3`` or
``c5``); the planner turns a list of jobs into a cycle.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Job:
    """One pawn moved by the robot.

    Attributes:
        pick: Location the pawn is picked from (``s1,3``, ``c5``).
        place: Location it is placed on.
        player: Owner of the pawn (1 or 2).
    """

    pick: str
    place: str
    player: int
