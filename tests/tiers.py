"""The tiers of the suite: what `make test-fast` skips (`slow`) and what only `make test-deep`
runs (`deep`), by method, folder and speed (conftest.py marks the cases)."""

from __future__ import annotations

SLOW_METHODS = frozenset({"ocp", "ocp-jerk"})
"""Minimum-time methods (ipopt, about 0.2 s a leg): their parametrised cases are `slow`."""


SLOW_FOLDERS = frozenset({"e2e", "fuzz", "cli"})
"""Folders of tests that are `slow` as a whole: end to end (wheel, signals, docs, soak), the
fuzz tests (hypothesis through the loaders and the command line) and the command line's own
(each runs a whole command: configs, a timed cycle, an output)."""
REDUCED_SPEEDS = (0.25, 0.5)
"""Speed factors below 1: a case at one of them is `slow`, and `deep` for a minimum-time method
(its cases at full speed stay in `make test`)."""
