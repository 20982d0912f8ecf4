"""What the timing functions of one :class:`~scara_traj.timing.LegCache` build once and reuse.

A :class:`TimingContext` belongs to one robot and is passed explicitly to every timing
function (see :mod:`scara_traj.timing.registry`); nothing is cached at module level, so two
caches never share state behind their callers' backs. Today it holds the Pinocchio models
(:class:`~scara_traj.dynamics.Dynamics`) toppra's torque constraint needs, one per payload.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pinocchio is imported with the first model, not with the package
    from scara_traj.config import Robot
    from scara_traj.dynamics import Dynamics


@dataclass(eq=False)
class TimingContext:
    """Objects built on first use and reused across the legs timed for one robot.

    Not thread-safe: a :class:`~scara_traj.dynamics.Dynamics` reuses one ``pinocchio.Data``.
    Give each thread (and each :class:`~scara_traj.timing.LegCache`) its own context.

    Attributes:
        robot: The robot every leg timed with this context belongs to.
    """

    robot: Robot
    _dynamics: dict[float, Dynamics] = field(default_factory=dict, repr=False)

    def dynamics(self, robot: Robot, payload_kg: float) -> Dynamics:
        """The Pinocchio model of ``robot`` with ``payload_kg`` [kg] at the tool, built once.

        Raises:
            ValueError: if ``robot`` is not the context's robot (a context serves one robot).
        """
        if robot is not self.robot:
            raise ValueError(
                f"this TimingContext serves robot {self.robot.name!r}, not {robot.name!r}"
            )
        key = float(payload_kg)
        dyn = self._dynamics.get(key)
        if dyn is None:
            from scara_traj.dynamics import Dynamics

            dyn = Dynamics(robot, key)
            self._dynamics[key] = dyn
        return dyn

    @property
    def payloads_kg(self) -> tuple[float, ...]:
        """Payloads [kg] whose models this context has built so far, ascending."""
        return tuple(sorted(self._dynamics))


__all__ = ["TimingContext"]
