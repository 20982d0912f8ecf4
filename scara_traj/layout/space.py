"""The free parameters of a cell layout and how a parameter vector becomes a cell.

Everything is placed in the **table frame**: the frame of the cell the optimisation starts
from (its x/y axes and origin), in which the table rectangle is given and the robot base
stands. The board keeps its pitch and size; its pose is its centre (x, y) and yaw. The
storage slots follow one arrangement (docs/layout.md):

* ``rows``: two rows parallel to the board's rows, player 1's on the board's −y side and
  player 2's on its +y side: per row the offset along the board of its first slot and its
  gap to the board's edge, one pitch for both;
* ``columns``: the same with the rows turned along the board's columns (−x, +x sides);
* ``arc``: each player's slots on a circle around the robot base: radius, angle of the first
  slot and a signed pitch along the arc;
* ``free``: every slot's (x, y).

Optionally the robot base's (x, y) is free too (its yaw stays). The cell written out has its
frame on the board: origin at the board's centre, x along its rows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from scara_traj.config import Cell, Robot
from scara_traj.errors import LayoutError, ParameterError

ARRANGEMENTS: tuple[str, ...] = ("rows", "columns", "arc", "free")
"""Storage arrangements ``--storage`` takes."""

DEFAULT_GAP_M = 0.005
"""Default gap between two pawn discs, and between a slot's pawn and the board [m]."""

DEFAULT_JOINT_MARGIN_RAD = 0.05
"""Default distance every location keeps from the J1/J2 range ends and from J2 = 0 (the
stretched arm) [rad] (about 3°)."""


@dataclass(frozen=True)
class Table:
    """The table rectangle in the table frame [m].

    Raises:
        LayoutError: for an empty rectangle (max not above min).
    """

    x_min_m: float
    y_min_m: float
    x_max_m: float
    y_max_m: float

    def __post_init__(self) -> None:
        vals = (self.x_min_m, self.y_min_m, self.x_max_m, self.y_max_m)
        if not all(math.isfinite(v) for v in vals):
            raise LayoutError(f"table rectangle {self.text()} must be four finite numbers")
        if self.x_max_m <= self.x_min_m or self.y_max_m <= self.y_min_m:
            raise LayoutError(
                f"table rectangle {self.text()} is empty: XMAX must exceed XMIN and YMAX YMIN"
            )

    def text(self) -> str:
        """``XMIN,YMIN,XMAX,YMAX`` in [m]."""
        return f"{self.x_min_m:g},{self.y_min_m:g},{self.x_max_m:g},{self.y_max_m:g}"

    @property
    def width_m(self) -> float:
        """Extent along x [m]."""
        return self.x_max_m - self.x_min_m

    @property
    def height_m(self) -> float:
        """Extent along y [m]."""
        return self.y_max_m - self.y_min_m


def reach_table(robot: Robot, cell: Cell) -> Table:
    """The default table: the square around the robot base circumscribing its reach."""
    r = robot.geometry.l1_m + robot.geometry.l2_m
    return Table(cell.base_x_m - r, cell.base_y_m - r, cell.base_x_m + r, cell.base_y_m + r)


@dataclass(frozen=True)
class LayoutSpec:
    """What may move and within which constraints.

    Attributes:
        storage: One of :data:`ARRANGEMENTS`.
        table: The table rectangle (table frame).
        move_base: Whether the robot base's (x, y) is free.
        gap_m: Smallest gap between two pawn discs, and between a slot's disc and the board
            (added to a pawn diameter for the centre distance) [m].
        joint_margin_rad: Smallest distance of J1 and J2 to their range ends and of J2 to 0
            at every location [rad].

    Raises:
        ParameterError: for an unknown arrangement.
        LayoutError: for a negative gap or margin.
    """

    storage: str
    table: Table
    move_base: bool = False
    gap_m: float = DEFAULT_GAP_M
    joint_margin_rad: float = DEFAULT_JOINT_MARGIN_RAD

    def __post_init__(self) -> None:
        if self.storage not in ARRANGEMENTS:
            raise ParameterError("storage arrangement", self.storage, ARRANGEMENTS)
        if not (self.gap_m >= 0 and math.isfinite(self.gap_m)):
            raise LayoutError(f"the gap between pawns must be >= 0 m (got {self.gap_m!r})")
        if not (0 <= self.joint_margin_rad < 1):
            raise LayoutError(
                f"the joint margin must be in 0..1 rad (got {self.joint_margin_rad!r})"
            )


@dataclass(frozen=True)
class Layout:
    """Where everything stands, in the table frame [m], [rad].

    Attributes:
        board_x_m: Board centre x.
        board_y_m: Board centre y.
        board_yaw_rad: Direction of the board's rows (its x axis) from the table's x axis.
        slots: (x, y) of every slot, player 1's then player 2's, in slot order.
        base_x_m: Robot base (J1 axis) x.
        base_y_m: Robot base y.
        rows_pitch_m: The rows' pitch when the slots are two rows along the board's x axis
            (written as ``storage.rows``), else 0 (written as ``storage.positions``).
    """

    board_x_m: float
    board_y_m: float
    board_yaw_rad: float
    slots: tuple[tuple[float, float], ...]
    base_x_m: float
    base_y_m: float
    rows_pitch_m: float = 0.0


def board_half_m(cell: Cell) -> float:
    """Half the board's side: the outer circles plus half a pitch [m]."""
    return cell.grid_size * cell.grid_pitch_m / 2.0


def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def circles_xy(cell: Cell, layout: Layout) -> np.ndarray:
    """Table-frame (x, y) of every circle in number order, shape (n², 2) [m]."""
    n, p = cell.grid_size, cell.grid_pitch_m
    off = (n - 1) / 2.0
    local = np.array([(p * (i - off), p * (j - off)) for i in range(n) for j in range(n)])
    return local @ _rot(layout.board_yaw_rad).T + (layout.board_x_m, layout.board_y_m)


def board_corners(cell: Cell, layout: Layout) -> np.ndarray:
    """Table-frame corners of the board square, shape (4, 2) [m]."""
    h = board_half_m(cell)
    local = np.array([(-h, -h), (h, -h), (h, h), (-h, h)])
    return local @ _rot(layout.board_yaw_rad).T + (layout.board_x_m, layout.board_y_m)


def to_board(layout: Layout, xy: np.ndarray) -> np.ndarray:
    """Table-frame points (…, 2) in the board frame (origin at its centre, x along rows)."""
    return (np.asarray(xy, dtype=float) - (layout.board_x_m, layout.board_y_m)) @ _rot(
        layout.board_yaw_rad
    )


def layout_of(cell: Cell) -> Layout:
    """The layout of ``cell`` (whose frame is the table frame)."""
    from scara_traj.config.cell import build_locations

    n, p = cell.grid_size, cell.grid_pitch_m
    slots = tuple((loc.x_m, loc.y_m) for loc in build_locations(cell) if loc.kind == "slot")
    return Layout(
        cell.grid_x0_m + p * (n - 1) / 2.0,
        cell.grid_y0_m + p * (n - 1) / 2.0,
        0.0,
        slots,
        cell.base_x_m,
        cell.base_y_m,
        0.0 if cell.storage_xy else cell.storage_pitch_m,
    )


def layout_cell(cell: Cell, layout: Layout, name: str | None = None) -> Cell:
    """The cell of ``layout``: ``cell`` with everything moved, in the board's frame.

    The board's centre becomes the origin and its rows the x axis; the base pose, the grid
    origin and the slots are expressed in that frame. Two rows along the board's x axis are
    written with ``storage.rows`` and a pitch, any other arrangement slot by slot.
    """
    n, p = cell.grid_size, cell.grid_pitch_m
    base = to_board(layout, (layout.base_x_m, layout.base_y_m))
    slots = to_board(layout, np.array(layout.slots))
    k = cell.slots_per_player
    first = (tuple(map(float, slots[0])), tuple(map(float, slots[k])))
    fields = dict(
        name=name or f"{cell.name}_opt",
        base_x_m=float(base[0]),
        base_y_m=float(base[1]),
        base_yaw_rad=_wrap(cell.base_yaw_rad - layout.board_yaw_rad),
        grid_x0_m=-p * (n - 1) / 2.0,
        grid_y0_m=-p * (n - 1) / 2.0,
        storage_rows=first,
        source="",
    )
    if layout.rows_pitch_m > 0:
        fields.update(storage_pitch_m=layout.rows_pitch_m, storage_xy=())
    else:
        xy = tuple(
            tuple((float(x), float(y)) for x, y in slots[i * k : (i + 1) * k]) for i in (0, 1)
        )
        fields.update(storage_pitch_m=0.0, storage_xy=xy)
    return replace(cell, **fields)


def _wrap(angle: float) -> float:
    return float((angle + math.pi) % (2 * math.pi) - math.pi)


# ------------------------------------------------------------------ parameter vectors


@dataclass(frozen=True)
class Space:
    """The parameter vector of one (cell, spec): seed, bounds, search scale, decoding.

    Attributes:
        names: One name per coordinate (``board_x_m``, ``row1_gap_m`` …).
        seed: The starting point (the input cell's layout, as far as the arrangement
            represents it).
        lower: Lower bounds.
        upper: Upper bounds.
        scale: Initial search step per coordinate (m or rad).
    """

    cell: Cell
    spec: LayoutSpec
    names: tuple[str, ...]
    seed: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    scale: np.ndarray

    def decode(self, x: np.ndarray) -> Layout:
        """The layout of parameter vector ``x``."""
        return _decode(self.cell, self.spec, np.clip(np.asarray(x, float), self.lower, self.upper))


def build_space(cell: Cell, spec: LayoutSpec) -> Space:
    """The parameters of ``spec``'s arrangement, seeded from ``cell``'s layout.

    Raises:
        LayoutError: when the board cannot fit the table at any yaw.
    """
    side = 2 * board_half_m(cell)
    t = spec.table
    if side > min(t.width_m, t.height_m):
        raise LayoutError(
            f"the {cell.grid_size}x{cell.grid_size} board ({side:.3f} m square) cannot fit the "
            f"table {t.text()} ({t.width_m:.3f} x {t.height_m:.3f} m)"
        )
    lay = layout_of(cell)
    k = cell.slots_per_player
    h = board_half_m(cell)
    need = 2 * cell.pawn_radius_m + spec.gap_m
    span = max(t.width_m, t.height_m)
    names: list[str] = ["board_x_m", "board_y_m", "board_yaw_rad"]
    seed = [lay.board_x_m, lay.board_y_m, lay.board_yaw_rad]
    lower = [t.x_min_m, t.y_min_m, -math.pi]
    upper = [t.x_max_m, t.y_max_m, math.pi]
    scale = [0.02, 0.02, 0.15]
    local = to_board(lay, np.array(lay.slots))
    if spec.storage in ("rows", "columns"):
        along, across = (0, 1) if spec.storage == "rows" else (1, 0)
        pitch = lay.rows_pitch_m or float(np.hypot(*(local[1] - local[0])))
        pitch = max(pitch, need)
        for p in (0, 1):
            first = local[p * k]
            off = first[along] if spec.storage == "rows" else -(k - 1) * pitch / 2
            gap = abs(first[across]) - h if spec.storage == "rows" else abs(local[p * k][1]) - h
            names += [f"row{p + 1}_offset_m", f"row{p + 1}_gap_m"]
            seed += [off, max(gap, 0.0)]
            lower += [-span, 0.0]
            upper += [span, span]
            scale += [0.01, 0.01]
        names.append("pitch_m")
        seed.append(pitch)
        lower.append(need)
        upper.append(max(0.1, 2 * need))
        scale.append(0.003)
    elif spec.storage == "arc":
        base = np.array((lay.base_x_m, lay.base_y_m))
        reach = max(span, 0.05)
        for p in (0, 1):
            pts = np.array(lay.slots[p * k : (p + 1) * k]) - base
            radius = float(np.hypot(*pts.mean(axis=0)))
            a0 = math.atan2(pts[0][1], pts[0][0])
            a1 = math.atan2(pts[-1][1], pts[-1][0])
            sign = 1.0 if _wrap(a1 - a0) >= 0 else -1.0
            names += [f"arc{p + 1}_radius_m", f"arc{p + 1}_angle_rad", f"arc{p + 1}_pitch_m"]
            seed += [radius, a0, sign * need * 1.2]
            lower += [0.01, -2 * math.pi, -0.1]
            upper += [reach, 2 * math.pi, 0.1]
            scale += [0.01, 0.05, 0.003]
    else:  # free
        for i, (x, y) in enumerate(lay.slots):
            p, j = divmod(i, k)
            names += [f"s{p + 1},{j + 1}_x_m", f"s{p + 1},{j + 1}_y_m"]
            seed += [x, y]
            lower += [t.x_min_m, t.y_min_m]
            upper += [t.x_max_m, t.y_max_m]
            scale += [0.01, 0.01]
    if spec.move_base:
        names += ["base_x_m", "base_y_m"]
        seed += [lay.base_x_m, lay.base_y_m]
        lower += [t.x_min_m - span, t.y_min_m - span]
        upper += [t.x_max_m + span, t.y_max_m + span]
        scale += [0.02, 0.02]
    lo, hi = np.array(lower), np.array(upper)
    return Space(
        cell,
        spec,
        tuple(names),
        np.clip(np.array(seed), lo, hi),
        lo,
        hi,
        np.array(scale),
    )


def _decode(cell: Cell, spec: LayoutSpec, x: np.ndarray) -> Layout:
    k = cell.slots_per_player
    h = board_half_m(cell)
    bx, by, yaw = float(x[0]), float(x[1]), float(x[2])
    base_x, base_y = cell.base_x_m, cell.base_y_m
    if spec.move_base:
        base_x, base_y = float(x[-2]), float(x[-1])
    board = Layout(bx, by, yaw, (), base_x, base_y)
    rows_pitch = 0.0
    if spec.storage in ("rows", "columns"):
        off1, gap1, off2, gap2, pitch = (float(v) for v in x[3:8])
        local = []
        for off, gap, side in ((off1, gap1, -1.0), (off2, gap2, 1.0)):
            for j in range(k):
                a, b = off + pitch * j, side * (h + gap)
                local.append((a, b) if spec.storage == "rows" else (b, a))
        slots = np.array(local) @ _rot(yaw).T + (bx, by)
        rows_pitch = pitch if spec.storage == "rows" else 0.0
    elif spec.storage == "arc":
        pts = []
        for p in (0, 1):
            radius, angle, pitch = (float(v) for v in x[3 + 3 * p : 6 + 3 * p])
            for j in range(k):
                a = angle + j * pitch / radius
                pts.append((base_x + radius * math.cos(a), base_y + radius * math.sin(a)))
        slots = np.array(pts)
    else:
        slots = np.asarray(x[3 : 3 + 4 * k], float).reshape(2 * k, 2)
    return Layout(
        board.board_x_m,
        board.board_y_m,
        board.board_yaw_rad,
        tuple((float(a), float(b)) for a, b in slots),
        base_x,
        base_y,
        rows_pitch,
    )
