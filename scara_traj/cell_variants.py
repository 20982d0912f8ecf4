"""Variants of a cell config: turned, re-spaced, shifted, the other arm, mirrored.

One generator of the cells the toolkit has never seen, shared by the soak
(``benchmarks/soak.py``) and the tests of generated cells: a :class:`CellVariant` says how a
template cell config (a YAML mapping) changes, :meth:`CellVariant.apply` returns the changed
mapping (the loader then accepts or refuses it), :func:`apply_mirror` mirrors one in the ways
of :data:`MIRRORS`.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from scara_traj.cell import mirrored_cell_config

MIRRORS: tuple[str, ...] = ("none", "mirror", "swap rows", "reversed slots", "negative pitch")
"""Ways to mirror a cell's rows: not at all; the whole cell in its x axis (the other arm); the two
storage rows swapped; each row's slots read right to left; the grid's pitch negated."""


def apply_mirror(data: Mapping[str, Any], how: str) -> dict:
    """A copy of the cell config ``data`` (storage ``rows``) mirrored as ``how`` says.

    Raises:
        ValueError: for ``how`` not in :data:`MIRRORS`.
    """
    if how not in MIRRORS:
        raise ValueError(f"mirror must be one of {', '.join(MIRRORS)} (got {how!r})")
    if how == "mirror":
        return mirrored_cell_config(data)
    out = copy.deepcopy(dict(data))
    s = out["storage"]
    rows = s["rows"]
    if how == "swap rows":
        rows["1"], rows["2"] = rows["2"], rows["1"]
    elif how == "reversed slots":
        # slot k of each row where slot slots+1-k was: the row read right to left
        s["positions"] = {
            p: [
                {"x_m": rows[p]["x_m"] + s["pitch_m"] * (s["slots"] - k), "y_m": rows[p]["y_m"]}
                for k in range(1, s["slots"] + 1)
            ]
            for p in ("1", "2")
        }
        del s["rows"], s["pitch_m"]
    elif how == "negative pitch":
        out["grid"]["pitch_m"] = -out["grid"]["pitch_m"]
    return out


@dataclass(frozen=True)
class CellVariant:
    """How a template cell config changes (None: the template's value).

    Attributes:
        yaw_rad: The base yaw [rad].
        grid_pitch_m: The grid's pitch [m].
        storage_pitch_m: The storage rows' pitch [m].
        grid_offset_m: Added to the grid's origin (x, y) [m].
        arm: ``lefty`` or ``righty``.
        mirror: One of :data:`MIRRORS`, applied last.
    """

    yaw_rad: float | None = None
    grid_pitch_m: float | None = None
    storage_pitch_m: float | None = None
    grid_offset_m: tuple[float, float] = (0.0, 0.0)
    arm: str | None = None
    mirror: str = "none"

    def apply(self, template: Mapping[str, Any]) -> dict:
        """A new cell config: ``template`` (not changed) with this variant's changes."""
        data = copy.deepcopy(dict(template))
        if self.yaw_rad is not None:
            data["base"]["yaw_rad"] = self.yaw_rad
        if self.grid_pitch_m is not None:
            data["grid"]["pitch_m"] = self.grid_pitch_m
        if self.storage_pitch_m is not None:
            data["storage"]["pitch_m"] = self.storage_pitch_m
        data["grid"]["x0_m"] += self.grid_offset_m[0]
        data["grid"]["y0_m"] += self.grid_offset_m[1]
        if self.arm is not None:
            data["arm"] = self.arm
        return apply_mirror(data, self.mirror)


__all__ = ["MIRRORS", "CellVariant", "apply_mirror"]
