"""Shared fixtures: the default configs, and a way to load one as a mutable dict."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # toppra imports matplotlib; never open a window in tests

import sys  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

# Let `pytest` (not only `python -m pytest`) import the package from a checkout that has not
# been `pip install -e`'d yet.
_ROOT = Path(__file__).resolve().parent.parent
if str(_ROOT) not in sys.path:
    sys.path.insert(0, str(_ROOT))

import pytest  # noqa: E402
import yaml  # noqa: E402

from scara_traj.cell import Workcell  # noqa: E402
from scara_traj.config import Cell, Robot, load_cell, load_robot  # noqa: E402

CONFIGS = Path(__file__).parent.parent / "configs"
"""The repository's default configuration files."""


def load_config_dict(name: str) -> dict[str, Any]:
    """A fresh, mutable dict parsed from ``configs/<name>`` (e.g. ``cobra_s350.yaml``)."""
    with open(CONFIGS / name, encoding="utf-8") as fh:
        return yaml.safe_load(fh)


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
