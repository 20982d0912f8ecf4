"""Designing the cell: the layout that minimises the all-games cycle (docs/layout.md).

* :mod:`~scara_traj.layout.space`: the free parameters (board pose, storage arrangement,
  optionally the base) and how a parameter vector becomes a :class:`~scara_traj.config.Cell`;
* :mod:`~scara_traj.layout.constraints`: reach with joint margins, pawn spacing, the table;
* :mod:`~scara_traj.layout.objective`: the all-games cycle from a move-time matrix;
* :mod:`~scara_traj.layout.evaluate`: the picklable evaluations the sweeps map;
* :mod:`~scara_traj.layout.optimise`: the CMA-ES search and :class:`LayoutResult`;
* :mod:`~scara_traj.layout.cell_yaml`: the optimised cell as a cell config.
"""

from __future__ import annotations

from scara_traj.errors import LayoutError
from scara_traj.layout.cell_yaml import cell_yaml
from scara_traj.layout.constraints import Violation, violation
from scara_traj.layout.evaluate import Figures, exact_figures
from scara_traj.layout.objective import OBJECTIVES
from scara_traj.layout.optimise import (
    DEFAULT_EVALUATIONS,
    LayoutResult,
    optimise_layout,
    require_objective,
)
from scara_traj.layout.space import (
    ARRANGEMENTS,
    DEFAULT_GAP_M,
    DEFAULT_JOINT_MARGIN_RAD,
    Layout,
    LayoutSpec,
    Table,
    build_space,
    layout_cell,
    layout_of,
    reach_table,
)

__all__ = [
    "ARRANGEMENTS",
    "DEFAULT_EVALUATIONS",
    "DEFAULT_GAP_M",
    "DEFAULT_JOINT_MARGIN_RAD",
    "OBJECTIVES",
    "Figures",
    "Layout",
    "LayoutError",
    "LayoutResult",
    "LayoutSpec",
    "Table",
    "Violation",
    "build_space",
    "cell_yaml",
    "require_objective",
    "exact_figures",
    "layout_cell",
    "layout_of",
    "optimise_layout",
    "reach_table",
    "violation",
]
