"""What the timing functions of one :class:`~scara_traj.timing.LegCache` build once and reuse.

A :class:`TimingContext` belongs to one robot and is passed explicitly to every timing
function (see :mod:`scara_traj.timing.registry`); nothing is cached at module level, so two
caches never share state behind their callers' backs. It holds what a timing method builds
once per limit set (:meth:`TimingContext.reuse`: toppra's constraint objects), the Pinocchio
models (:class:`~scara_traj.dynamics.Dynamics`, one per payload) for a method that asks for
them (:meth:`TimingContext.dynamics`; toppra's torque constraint uses the closed form, equal to
Pinocchio's RNEA, and builds none); it may hold the persistent store of its cache, from which
:func:`~scara_traj.timing.legs.timed_by` serves the legs a method needs from another
(``ocp``'s warm start, a ``toppra`` leg).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypeVar

if TYPE_CHECKING:  # pinocchio is imported with the first model, not with the package
    from scara_traj.config import Robot
    from scara_traj.dynamics import Dynamics
    from scara_traj.timing.store import LegStore

T = TypeVar("T")


@dataclass(eq=False)
class TimingContext:
    """Objects built on first use and reused across the legs timed for one robot.

    Not thread-safe: a :class:`~scara_traj.dynamics.Dynamics` reuses one ``pinocchio.Data``.
    Give each thread (and each :class:`~scara_traj.timing.LegCache`) its own context.

    Attributes:
        robot: The robot every leg timed with this context belongs to.
        store: A persistent leg store (:mod:`scara_traj.timing.store`) that
            :func:`~scara_traj.timing.legs.timed_by` reads and fills, or None.
    """

    robot: Robot
    store: LegStore | None = None
    _dynamics: dict[float, Dynamics] = field(default_factory=dict, repr=False)
    _built: dict[Hashable, tuple[Any, Any]] = field(default_factory=dict, repr=False)

    def reuse(self, owner: object, key: Hashable, build: Callable[[], T]) -> T:
        """What ``build()`` returns, built once per ``owner`` (an object the result depends
        on, e.g. a limit set, held here so that its identity stays its own) and ``key``."""
        slot = (id(owner), key)
        found = self._built.get(slot)
        if found is None or found[0] is not owner:
            found = (owner, build())
            self._built[slot] = found
        return found[1]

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
