"""A :class:`~scara_traj.config.Cell` written back as a cell config (YAML text).

The text reads back through :meth:`Cell.from_dict <scara_traj.config.Cell.from_dict>` to an
equal cell (the layout command checks it); the mapping is :meth:`Cell.to_dict
<scara_traj.config.Cell.to_dict>`.
"""

from __future__ import annotations

import yaml

from scara_traj.config import Cell


def cell_yaml(cell: Cell, header: str = "") -> str:
    """``cell`` as cell-config YAML text, after ``header`` (each line written as a comment)."""
    lines = "".join(f"# {ln}\n" if ln else "#\n" for ln in header.splitlines())
    return lines + yaml.safe_dump(cell.to_dict(), sort_keys=False, default_flow_style=None)
