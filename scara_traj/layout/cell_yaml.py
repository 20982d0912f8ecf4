"""A :class:`~scara_traj.config.Cell` written back as a cell config (YAML text).

The text reads back through :func:`~scara_traj.config.cell_from_dict` to an equal cell (the
layout command checks it): two rows along the cell's x axis as ``storage.rows`` and a pitch,
any other arrangement slot by slot as ``storage.positions``.
"""

from __future__ import annotations

import yaml

from scara_traj.config import Cell


def _r(v: float) -> float:
    return round(float(v), 9)


def cell_dict(cell: Cell) -> dict:
    """The config mapping of ``cell`` (keys as :func:`~scara_traj.config.cell_from_dict` reads)."""
    if cell.storage_xy:
        storage: dict = {
            "slots": cell.slots_per_player,
            "positions": {
                str(p + 1): [{"x_m": _r(x), "y_m": _r(y)} for x, y in cell.storage_xy[p]]
                for p in (0, 1)
            },
        }
    else:
        storage = {
            "slots": cell.slots_per_player,
            "pitch_m": _r(cell.storage_pitch_m),
            "rows": {
                str(p + 1): {"x_m": _r(cell.storage_rows[p][0]), "y_m": _r(cell.storage_rows[p][1])}
                for p in (0, 1)
            },
        }
    return {
        "name": cell.name,
        "base": {
            "x_m": _r(cell.base_x_m),
            "y_m": _r(cell.base_y_m),
            "yaw_rad": _r(cell.base_yaw_rad),
        },
        "arm": cell.arm,
        "storage": storage,
        "grid": {
            "size": cell.grid_size,
            "pitch_m": cell.grid_pitch_m,
            "x0_m": _r(cell.grid_x0_m),
            "y0_m": _r(cell.grid_y0_m),
        },
        "pawn": {
            "height_m": cell.pawn_height_m,
            "radius_m": cell.pawn_radius_m,
            "mass_kg": cell.pawn_mass_kg,
        },
        "clearance_m": cell.clearance_m,
        "pawn_gap_m": cell.pawn_gap_m,
        "vertical_drift_m": cell.vertical_drift_m,
        "magnet": {"output": cell.magnet_output, "dwell_s": cell.dwell_s},
        "retention_accel_m_s2": cell.retention_accel_m_s2,
        "settle_s": cell.settle_s,
        "start": cell.start,
    }


def cell_yaml(cell: Cell, header: str = "") -> str:
    """``cell`` as cell-config YAML text, after ``header`` (each line written as a comment)."""
    lines = "".join(f"# {ln}\n" if ln else "#\n" for ln in header.splitlines())
    return lines + yaml.safe_dump(cell_dict(cell), sort_keys=False, default_flow_style=None)
