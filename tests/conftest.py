"""Shared fixtures: the default configs, and a way to load one as a mutable dict."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # toppra imports matplotlib; never open a window in tests

from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import hyp  # noqa: E402  (tests/ is on pytest's pythonpath: pyproject.toml)
import pytest  # noqa: E402
import yaml  # noqa: E402

from scara_traj.cell import Workcell  # noqa: E402
from scara_traj.config import Cell, Robot, load_cell, load_robot  # noqa: E402

HYPOTHESIS_PROFILE = hyp.load()


def pytest_report_header(config: pytest.Config) -> str:
    """Name the hypothesis profile in the run's header (reproducible runs say so)."""
    return f"hypothesis profile: {HYPOTHESIS_PROFILE} (set {hyp.PROFILE_ENV}=deep to explore)"


SLOW_METHODS = frozenset({"ocp", "ocp-jerk"})
"""Minimum-time methods (ipopt, about 0.2 s a leg): their parametrised cases are `slow`."""


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark `slow` every test case parametrised with a minimum-time method, so that
    `make test-fast` skips them (`make test` runs everything)."""
    slow = pytest.mark.slow
    for item in items:
        params = getattr(getattr(item, "callspec", None), "params", {})
        if any(isinstance(v, str) and v in SLOW_METHODS for v in params.values()):
            item.add_marker(slow)


CONFIGS = Path(__file__).parent.parent / "scara_traj" / "data"
"""The bundled default configuration files (package data)."""


def load_config_dict(name: str) -> dict[str, Any]:
    """A fresh, mutable dict parsed from ``scara_traj/data/<name>`` (e.g. ``cobra_s350.yaml``)."""
    with open(CONFIGS / name, encoding="utf-8") as fh:
        return yaml.safe_load(fh)


@pytest.fixture(scope="session", autouse=True)
def leg_store_dir(tmp_path_factory):
    """The persistent leg store (``ocp``, ``ocp-jerk``) of this test session: a folder of its
    own (shared by its tests, so each leg is solved once), never the user's cache."""
    import os

    from scara_traj.timing.store import ENV_VAR

    folder = tmp_path_factory.mktemp("leg-store")
    before = os.environ.get(ENV_VAR)
    os.environ[ENV_VAR] = str(folder)
    yield folder
    if before is None:
        os.environ.pop(ENV_VAR, None)
    else:
        os.environ[ENV_VAR] = before


@pytest.fixture
def config_dict():
    """The :func:`load_config_dict` helper as a fixture."""
    return load_config_dict


@pytest.fixture(scope="session")
def robot() -> Robot:
    return load_robot(CONFIGS / "cobra_s350.yaml")


@pytest.fixture(scope="session")
def robot600() -> Robot:
    return load_robot(CONFIGS / "cobra_s600.yaml")


@pytest.fixture(scope="session")
def cell() -> Cell:
    return load_cell(CONFIGS / "tictactoe.yaml")


@pytest.fixture(scope="session")
def work(robot: Robot, cell: Cell) -> Workcell:
    return Workcell.build(robot, cell)
