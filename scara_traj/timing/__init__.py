"""Timing methods behind one interface: every one returns a validated Trajectory.

The methods are the entries of :mod:`scara_traj.timing.registry`, the one table the API, the
CLI, ``bench`` and the docs read (built in: ``seed``, ``seed-scurve``, ``toppra``,
``ruckig``, ``ocp``, ``ocp-jerk``). Use :func:`time_plan` for a whole cycle and
:func:`time_leg` for one rest-to-rest leg. A :class:`LegCache` shares leg timings between
cycles (a leg's timing depends only on its via-points, the limits and whether it carries),
owns the :class:`TimingContext` its method reuses across legs, keeps the legs of a slow method
(``persist`` in the registry) in the persistent :class:`LegStore` of
:mod:`scara_traj.timing.store`, and times many legs at once in worker processes
(:func:`fill_cache`, :func:`fill_caches`).

Modules: :mod:`~scara_traj.timing.registry` (the methods), :mod:`~scara_traj.timing.legs`
(:func:`time_leg`, :class:`LegCache`), :mod:`~scara_traj.timing.fill` (:func:`fill_caches`),
:mod:`~scara_traj.timing.plan` (:func:`time_plan`), :mod:`~scara_traj.timing.store`.
"""

from scara_traj.errors import StoreError
from scara_traj.timing.context import TimingContext
from scara_traj.timing.fill import fill_cache, fill_caches
from scara_traj.timing.legs import LegCache, StoreChoice, resolve_store, time_leg
from scara_traj.timing.plan import time_plan
from scara_traj.timing.registry import (
    REGISTRY,
    TimingMethod,
    get_method,
    method_names,
    methods,
    register,
    unregister,
)
from scara_traj.timing.store import LegStore

__all__ = [
    "REGISTRY",
    "LegCache",
    "LegStore",
    "StoreChoice",
    "StoreError",
    "TimingContext",
    "TimingMethod",
    "fill_cache",
    "fill_caches",
    "get_method",
    "method_names",
    "methods",
    "register",
    "resolve_store",
    "time_leg",
    "time_plan",
    "unregister",
]
