"""The one table of timing methods.

Every consumer reads this table: :func:`scara_traj.timing.time_leg` and
:class:`~scara_traj.timing.LegCache` dispatch through it, the CLI's ``--method`` takes its
choices and help from it, ``scara-traj bench`` benchmarks each entry against its family's
baseline, and ``docs/timing.md`` lists it (``tests/timing/test_registry.py`` checks the list).

A method flagged ``persist`` has its legs kept in the persistent leg store of
:mod:`scara_traj.timing.store` by every :class:`~scara_traj.timing.LegCache`: the minimum-time
``ocp`` and ``ocp-jerk`` (about 0.2 s a leg), and toppra and ruckig (5–15 ms a leg, which a
warm ``bench`` would otherwise spend recomputing); the stop-and-go baselines take well under
a millisecond of timing a leg and stay in memory.

Adding a method is one module with a timing function of the signature
``(leg, work, limits, context) -> Trajectory`` (the result densely validated, or
:class:`~scara_traj.errors.InfeasibleError`) plus one :class:`TimingMethod` entry, built in
below or added at run time with :func:`register`. Functions are named by a
``"module:function"`` path and imported on first use, so that importing :mod:`scara_traj`
stays free of toppra, ruckig and Pinocchio.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

from scara_traj.errors import ParameterError

if TYPE_CHECKING:
    from scara_traj.cell import Workcell
    from scara_traj.planner import Leg
    from scara_traj.timing.context import TimingContext
    from scara_traj.trajectory import Trajectory
    from scara_traj.validation import LimitSet

TimeLegFunction = Callable[["Leg", "Workcell", "LimitSet", "TimingContext"], "Trajectory"]
"""The signature of a timing function: one rest-to-rest leg, densely validated."""


def _load(path: str) -> TimeLegFunction:
    module, _, name = path.partition(":")
    return getattr(importlib.import_module(module), name)


@dataclass(frozen=True)
class TimingMethod:
    """One timing method.

    Attributes:
        name: The name the API and the CLI use (``--method NAME``).
        function: The timing function, or its ``"module:function"`` path (imported on first
            use): ``(leg, work, limits, context) -> Trajectory``.
        jerk_limited: Whether its trajectories bound jerk (validation then checks jerk, and
            the minimum-time bound it is compared with is the jerk-limited one).
        baseline: The method its gains are measured against, the stop-and-go of its family
            (``seed`` for trapezoids, ``seed-scurve`` for S-curves); a baseline names itself.
        description: One line for the CLI help and the docs.
        persist: Whether a :class:`~scara_traj.timing.LegCache` keeps its legs in the
            persistent leg store (:mod:`scara_traj.timing.store`): a leg is then timed and
            validated once per machine, and read back (its integrity checked, about half a
            millisecond) on every later run. Every built-in method persists — even a
            stop-and-go leg costs a few milliseconds of dense validation (a trajectory is
            stored when the store knows its segments,
            :meth:`~scara_traj.trajectory.Trajectory.to_dict`).
    """

    name: str
    function: str | TimeLegFunction
    jerk_limited: bool
    baseline: str
    description: str
    persist: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or self.name != self.name.strip():
            raise ValueError(f"a timing method needs a non-empty name, got {self.name!r}")
        if isinstance(self.function, str):
            module, sep, attr = self.function.partition(":")
            if not (module and sep and attr):
                raise ValueError(
                    f"timing method {self.name}: function must be 'module:function' or a "
                    f"callable, got {self.function!r}"
                )
        elif not callable(self.function):
            raise ValueError(f"timing method {self.name}: function is not callable")
        if not isinstance(self.jerk_limited, bool):
            raise ValueError(f"timing method {self.name}: jerk_limited must be a bool")
        if not isinstance(self.baseline, str) or not self.baseline:
            raise ValueError(f"timing method {self.name}: baseline must name a method")
        text = self.description
        if not isinstance(text, str) or not text.strip() or "\n" in text:
            raise ValueError(f"timing method {self.name}: description must be one line")
        if not isinstance(self.persist, bool):
            raise ValueError(f"timing method {self.name}: persist must be a bool")

    @property
    def is_baseline(self) -> bool:
        """Whether the method is its family's baseline (the report's stop-and-go)."""
        return self.baseline == self.name

    @property
    def prefilled(self) -> bool:
        """Whether commands time this method's legs beforehand in worker processes (and show
        their progress): a method that persists and is not a stop-and-go baseline. A
        baseline's leg takes milliseconds, less than starting a pool of workers: its legs
        are read from the store, or timed and stored, as they are asked for."""
        return self.persist and not self.is_baseline

    def resolve(self) -> TimeLegFunction:
        """The timing function (imported now if given by its path)."""
        return _load(self.function) if isinstance(self.function, str) else self.function

    def time_leg(
        self, leg: Leg, work: Workcell, limits: LimitSet, context: TimingContext
    ) -> Trajectory:
        """Time ``leg`` with this method (see :func:`scara_traj.timing.time_leg`)."""
        return self.resolve()(leg, work, limits, context)


BUILT_IN: tuple[TimingMethod, ...] = (
    TimingMethod(
        "seed",
        "scara_traj.timing.baseline:time_leg_seed",
        False,
        "seed",
        "the report's stop-and-go V+ program: every piece rest to rest, trapezoidal velocity",
        persist=True,
    ),
    TimingMethod(
        "seed-scurve",
        "scara_traj.timing.baseline:time_leg_seed_scurve",
        True,
        "seed-scurve",
        "the same stop-and-go with jerk-limited S-curves at the robot's jerk limits",
        persist=True,
    ),
    TimingMethod(
        "toppra",
        "scara_traj.timing.toppra_:time_leg_toppra",
        False,
        "seed",
        "time-optimal along a blended path: velocity, acceleration, torque, retention",
        persist=True,
    ),
    TimingMethod(
        "ruckig",
        "scara_traj.timing.ruckig_:time_leg_ruckig",
        True,
        "seed-scurve",
        "jerk-limited, chained state-to-state segments with optimised via velocities",
        persist=True,
    ),
    TimingMethod(
        "ocp",
        "scara_traj.bound.ocp:time_leg_ocp",
        False,
        "seed",
        "minimum time over all paths (collocation warm-started from toppra), exact "
        "polynomials, slowed down only as validation requires",
        persist=True,
    ),
    TimingMethod(
        "ocp-jerk",
        "scara_traj.bound.ocp:time_leg_ocp_jerk",
        True,
        "seed-scurve",
        "jerk-limited minimum time over all paths (collocation warm-started from ruckig), "
        "exact polynomials, slowed down only as validation requires",
        persist=True,
    ),
)
"""The built-in methods, each family's baseline first."""

_REGISTRY: dict[str, TimingMethod] = {m.name: m for m in BUILT_IN}
REGISTRY: Mapping[str, TimingMethod] = MappingProxyType(_REGISTRY)
"""Every registered method by name, in registration order (a read-only, live view)."""


def methods() -> tuple[TimingMethod, ...]:
    """Every registered method, in registration order (the built-ins first)."""
    return tuple(_REGISTRY.values())


def method_names() -> tuple[str, ...]:
    """The names of :func:`methods`."""
    return tuple(_REGISTRY)


def get_method(name: str) -> TimingMethod:
    """The method called ``name``.

    Raises:
        ParameterError: for an unknown name (the message lists the known ones).
    """
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ParameterError("timing method", name, _REGISTRY) from None


def register(method: TimingMethod) -> TimingMethod:
    """Add a method to the table; every consumer sees it from now on.

    A CLI parser lists the methods known when it is built. Returns ``method``.

    Raises:
        ValueError: if the name is taken or the baseline is neither the method itself nor a
            registered method.
    """
    if not isinstance(method, TimingMethod):
        raise ValueError(f"register() takes a TimingMethod, got {type(method).__name__}")
    if method.name in _REGISTRY:
        raise ValueError(f"timing method {method.name!r} is already registered")
    if method.baseline != method.name and method.baseline not in _REGISTRY:
        raise ValueError(
            f"timing method {method.name}: baseline {method.baseline!r} is not registered"
        )
    _REGISTRY[method.name] = method
    return method


def unregister(name: str) -> TimingMethod:
    """Remove a method added with :func:`register`; returns it.

    Raises:
        ParameterError: for an unknown name.
        ValueError: for a built-in method, or one that is another method's baseline.
    """
    method = get_method(name)
    if any(m is method for m in BUILT_IN):
        raise ValueError(f"timing method {name!r} is built in and cannot be removed")
    users = [m.name for m in _REGISTRY.values() if m.baseline == name and m.name != name]
    if users:
        raise ValueError(f"timing method {name!r} is the baseline of {', '.join(users)}")
    del _REGISTRY[name]
    return method


def methods_table() -> str:
    """The registered methods as the Markdown table of ``docs/timing.md``."""
    rows = [
        "| method | jerk-limited | baseline | function | description |",
        "|---|---|---|---|---|",
    ]
    for m in _REGISTRY.values():
        where = m.function if isinstance(m.function, str) else m.function.__qualname__
        where = where.removeprefix("scara_traj.timing.").replace(":", ".")
        jerk = "yes" if m.jerk_limited else "no"
        rows.append(f"| `{m.name}` | {jerk} | `{m.baseline}` | `{where}` | {m.description} |")
    return "\n".join(rows) + "\n"


__all__ = [
    "BUILT_IN",
    "REGISTRY",
    "TimeLegFunction",
    "TimingMethod",
    "get_method",
    "method_names",
    "methods",
    "methods_table",
    "register",
    "unregister",
]
