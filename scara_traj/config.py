"""YAML configuration files → frozen, validated dataclasses.

Two kinds of file: a robot (``cobra_s350.yaml``) and a cell (``tictactoe.yaml``), both bundled in
``scara_traj/data/``.
Every value is checked for presence, type, sign and range, unknown keys are rejected, and a
failure raises :class:`~scara_traj.errors.ConfigError` naming the file and the dotted key path,
e.g. ``cobra_s350.yaml: joints.J2.velocity must be >= 0.001 (got -1)``.

All quantities are SI: lengths in [m], angles in [rad], times in [s], masses in [kg]. Joint
quantities are ordered J1..J4; J3 (the quill) is prismatic, so its entries are in [m], [m/s],
[m/s²], [m/s³] and [N], the others in [rad], [rad/s], [rad/s²], [rad/s³] and [N·m].

At about 600 lines this module is one of the longest on purpose: each dataclass sits next to
the checks of the keys that fill it, so a field and its validation are read (and changed)
together.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from scara_traj.data import bundled_dir
from scara_traj.errors import ConfigError

JOINT_NAMES: tuple[str, ...] = ("J1", "J2", "J3", "J4")
"""Joint names in the order of every joint-space array."""

ARM_CONFIGS: tuple[str, ...] = ("lefty", "righty")
"""Arm configurations: ``lefty`` has J2 > 0, ``righty`` J2 < 0 (V+ LEFTY/RIGHTY)."""

MIN_SPEED = 0.01
"""Smallest speed factor (V+ ``SPEED 1``, 1 %; docs/models.md, speed factor). Below it a game
lasts over a hundred times its full-speed time and only costs samples."""

MIN_RATE_LIMIT = 1e-3
"""Smallest velocity, acceleration, jerk, effort and payload-retention limit a config may give,
in the quantity's SI unit (rad/s, m/s², N·m, N ...; docs/models.md, limits). No real robot is
that slow or weak; a smaller value is a unit mistake, and would make one move last hours."""


class ConfigLoader(yaml.SafeLoader):
    """PyYAML's safe loader, reading numbers as people write them (YAML 1.2's core schema).

    PyYAML follows YAML 1.1, where ``1e-6``, ``1E300`` and ``2.5e3`` (an exponent without a
    dot or without a sign) are strings; here they are floats. ``1e400`` overflows to
    infinity, which the loader then refuses as not finite.
    """


ConfigLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def readonly_array(values: Any) -> np.ndarray:
    """A float copy of ``values`` that cannot be written to (for frozen dataclasses)."""
    arr = np.array(values, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Geometry:
    """Kinematic parameters of a SCARA.

    Attributes:
        l1_m: Inner link length (J1 axis to J2 axis) in [m].
        l2_m: Outer link length (J2 axis to the quill axis) in [m].
        h2_m: Tool-tip height above the table at J3 = 0 in [m].
    """

    l1_m: float
    l2_m: float
    h2_m: float


_LIMIT_FIELDS = ("position_min", "position_max", "velocity", "acceleration", "jerk", "effort")


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits, arrays of shape (4,) ordered J1..J4 (read-only).

    Attributes:
        position_min: Lower position bound in [rad] (J3: [m]).
        position_max: Upper position bound in [rad] (J3: [m]).
        velocity: Maximum |velocity| in [rad/s] (J3: [m/s]).
        acceleration: Maximum |acceleration| in [rad/s²] (J3: [m/s²]).
        jerk: Maximum |jerk| in [rad/s³] (J3: [m/s³]).
        effort: Maximum |torque| in [N·m] (J3: force in [N]).
    """

    position_min: np.ndarray
    position_max: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    effort: np.ndarray

    def __post_init__(self) -> None:
        for name in ("position_min", "position_max", "velocity", "acceleration", "jerk", "effort"):
            arr = readonly_array(getattr(self, name))
            if arr.shape != (4,) or not np.all(np.isfinite(arr)):
                raise ConfigError("limits", name, f"must be 4 finite numbers (got {arr})")
            object.__setattr__(self, name, arr)
        for name in ("velocity", "acceleration", "jerk", "effort"):
            if np.any(getattr(self, name) <= 0):
                raise ConfigError("limits", name, "must be > 0 for every joint")
        if np.any(self.position_max <= self.position_min):
            raise ConfigError("limits", "position_max", "must exceed position_min for every joint")

    # The generated dataclass __eq__/__hash__ would compare/hash numpy arrays (ValueError /
    # TypeError), which also broke ``Robot == Robot`` for two separately loaded robots.
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, JointLimits):
            return NotImplemented
        return all(np.array_equal(getattr(self, f), getattr(other, f)) for f in _LIMIT_FIELDS)

    def __hash__(self) -> int:
        return hash(tuple(tuple(getattr(self, f).tolist()) for f in _LIMIT_FIELDS))

    def scaled(self, speed: float) -> JointLimits:
        """The limits under the speed factor ``speed`` (V+ ``SPEED`` with ``SCALE.ACCEL``).

        Velocity, acceleration and jerk are multiplied by ``speed``; positions and efforts
        are physics and stay as they are.

        Args:
            speed: Speed factor in [MIN_SPEED, 1] (1 % to 100 %).

        Raises:
            ConfigError: for a speed that is not a number in [MIN_SPEED, 1].
        """
        if not (
            isinstance(speed, int | float)
            and not isinstance(speed, bool)
            and math.isfinite(speed)
            and MIN_SPEED <= speed <= 1
        ):
            raise ConfigError("speed", "", f"factor must be in {MIN_SPEED:g}..1 (got {speed!r})")
        return replace(
            self,
            velocity=self.velocity * speed,
            acceleration=self.acceleration * speed,
            jerk=self.jerk * speed,
        )


@dataclass(frozen=True)
class LinkInertia:
    """Inertia of a rotating link.

    Attributes:
        mass_kg: Mass in [kg].
        com_m: Centre of mass along the link from its proximal joint axis in [m].
        com_z_m: Height of the centre of mass above the joint frame in [m] (no effect on the
            planar dynamics; kept for the URDF).
        izz_kgm2: Moment of inertia about the vertical axis through the centre of mass [kg·m²].
    """

    mass_kg: float
    com_m: float
    com_z_m: float
    izz_kgm2: float


@dataclass(frozen=True)
class BodyInertia:
    """A body on the quill axis (quill, tool): mass and vertical moment of inertia.

    Attributes:
        mass_kg: Mass in [kg].
        izz_kgm2: Moment of inertia about the quill axis in [kg·m²].
    """

    mass_kg: float
    izz_kgm2: float


@dataclass(frozen=True)
class Robot:
    """A SCARA robot: geometry, limits and inertia, all from its config file.

    Attributes:
        name: Short identifier (``cobra_s350``).
        description: Human-readable description.
        geometry: Link lengths and tool height.
        limits: Joint limits at full speed.
        link1: Inner link inertia.
        link2: Outer link inertia.
        quill: Quill (moves with J3 and J4).
        tool: Tool (electromagnet) at the end of the quill.
        payload_rated_kg: Rated payload in [kg].
        payload_max_kg: Maximum payload in [kg].
        gravity_m_s2: Gravity magnitude in [m/s²], acting along −z.
    """

    name: str
    description: str
    geometry: Geometry
    limits: JointLimits
    link1: LinkInertia
    link2: LinkInertia
    quill: BodyInertia
    tool: BodyInertia
    payload_rated_kg: float
    payload_max_kg: float
    gravity_m_s2: float
    source: str = field(default="", compare=False)


@dataclass(frozen=True)
class Cell:
    """The pick-and-place cell, positions in the cell frame (docs/models.md, the cell).

    Attributes:
        name: Short identifier.
        base_x_m: Robot base (J1 axis) x in the cell frame [m].
        base_y_m: Robot base y in the cell frame [m].
        base_yaw_rad: Robot base yaw about z [rad].
        arm: ``lefty`` or ``righty``.
        slots_per_player: Storage slots of each player.
        storage_pitch_m: Slot pitch along x [m].
        storage_rows: Position (x, y) of slot 1 of each player, player 1 first [m].
        storage_xy: Every slot's (x, y), player 1's then player 2's, in slot order [m], when
            the config lists them (``storage.positions``: columns, arcs, any arrangement);
            empty for rows, whose slots follow from ``storage_rows`` and the pitch.
        grid_size: Circles per grid side (3 for tic-tac-toe).
        grid_pitch_m: Circle pitch [m].
        grid_x0_m: x of the first grid row [m].
        grid_y0_m: y of the first grid column [m].
        pawn_height_m: Pawn height [m]; pawns are picked at their top.
        pawn_radius_m: Pawn radius [m].
        pawn_mass_kg: Pawn mass [kg].
        clearance_m: Height above the pick height below which motion is vertical only [m].
        pawn_gap_m: Minimum gap between a carried pawn and the top of any other pawn [m].
        vertical_drift_m: Maximum x/y drift below the clearance height [m].
        magnet_output: V+ digital output of the magnet.
        dwell_s: Magnet switching dwell, tool at rest [s].
        retention_accel_m_s2: Maximum horizontal tool acceleration while carrying [m/s²].
        settle_s: Settling wait at each BREAK of the seed strategy [s].
        start: Name of the location above which (at clearance height) the robot starts.
    """

    name: str
    base_x_m: float
    base_y_m: float
    base_yaw_rad: float
    arm: str
    slots_per_player: int
    storage_pitch_m: float
    storage_rows: tuple[tuple[float, float], tuple[float, float]]
    grid_size: int
    grid_pitch_m: float
    grid_x0_m: float
    grid_y0_m: float
    pawn_height_m: float
    pawn_radius_m: float
    pawn_mass_kg: float
    clearance_m: float
    pawn_gap_m: float
    vertical_drift_m: float
    magnet_output: int
    dwell_s: float
    retention_accel_m_s2: float
    settle_s: float
    start: str
    source: str = field(default="", compare=False)
    storage_xy: tuple[tuple[tuple[float, float], ...], ...] = ()

    @property
    def pick_z_m(self) -> float:
        """Tool-tip height when picking or placing a pawn (its top) in [m]."""
        return self.pawn_height_m

    @property
    def clear_z_m(self) -> float:
        """Clearance height of the tool tip in [m] (pick height + clearance)."""
        return self.pawn_height_m + self.clearance_m

    @property
    def pawns_per_player(self) -> tuple[int, int]:
        """Pawns of player 1 and player 2 in a full game (ceil and floor of size²/2)."""
        n = self.grid_size * self.grid_size
        return ((n + 1) // 2, n // 2)


class _Reader:
    """Walks a parsed YAML mapping, validating as it goes and naming the key path."""

    def __init__(self, source: str, data: Any, path: str = "") -> None:
        self.source = source
        self.path = path
        if not isinstance(data, Mapping):
            raise ConfigError(source, path or "(top level)", "must be a mapping of keys")
        self.data = data
        self.used: set[str] = set()

    def _key(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def _raw(self, key: str) -> Any:
        if key not in self.data:
            raise ConfigError(self.source, self._key(key), "is missing")
        self.used.add(key)
        return self.data[key]

    def number(
        self,
        key: str,
        *,
        gt: float | None = None,
        ge: float | None = None,
        le: float | None = None,
        lt: float | None = None,
    ) -> float:
        value = self._raw(key)
        name = self._key(key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(self.source, name, f"must be a number (got {value!r})")
        try:
            value = float(value)
        except OverflowError:
            raise ConfigError(self.source, name, "must be finite (got a huge integer)") from None
        if not math.isfinite(value):
            raise ConfigError(self.source, name, f"must be finite (got {value})")
        if gt is not None and not value > gt:
            raise ConfigError(self.source, name, f"must be > {gt:g} (got {value:g})")
        if ge is not None and not value >= ge:
            raise ConfigError(self.source, name, f"must be >= {ge:g} (got {value:g})")
        if le is not None and not value <= le:
            raise ConfigError(self.source, name, f"must be <= {le:g} (got {value:g})")
        if lt is not None and not value < lt:
            raise ConfigError(self.source, name, f"must be < {lt:g} (got {value:g})")
        return value

    def integer(self, key: str, *, ge: int, le: int) -> int:
        value = self._raw(key)
        name = self._key(key)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(self.source, name, f"must be an integer (got {value!r})")
        if not ge <= value <= le:
            raise ConfigError(self.source, name, f"must be in {ge}..{le} (got {value})")
        return value

    def string(self, key: str, *, choices: tuple[str, ...] | None = None) -> str:
        value = self._raw(key)
        name = self._key(key)
        if not isinstance(value, str) or not value.strip():
            raise ConfigError(self.source, name, f"must be a non-empty string (got {value!r})")
        if choices is not None and value not in choices:
            raise ConfigError(
                self.source, name, f"must be one of {', '.join(choices)} (got {value!r})"
            )
        return value

    def section(self, key: str) -> _Reader:
        return _Reader(self.source, self._raw(key), self._key(key))

    def finish(self) -> None:
        unknown = sorted(str(k) for k in self.data if k not in self.used)
        if unknown:
            raise ConfigError(self.source, self._key(unknown[0]), "is an unknown key")


def _read_yaml(path: str | Path) -> tuple[str, Any]:
    p = Path(path)
    source = p.name
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError as err:
        raise ConfigError(str(path), "", "does not exist") from err
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(str(path), "", f"cannot be read ({err.__class__.__name__})") from err
    try:
        data = yaml.load(text, Loader=ConfigLoader)  # noqa: S506 (a SafeLoader)
    except RecursionError:
        raise ConfigError(source, "", "is nested too deeply to be a config") from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        line = f" at line {mark.line + 1}" if mark is not None else ""
        raise ConfigError(source, "", f"is not valid YAML{line}") from err
    return source, data


def robot_from_dict(data: Any, source: str = "robot") -> Robot:
    """Build a validated :class:`Robot` from a parsed YAML mapping.

    Raises:
        ConfigError: naming ``source`` and the key path of the first invalid value.
    """
    top = _Reader(source, data)
    name = top.string("name")
    description = top.string("description")
    geo = top.section("geometry")
    geometry = Geometry(
        l1_m=geo.number("l1_m", gt=0, le=5),
        l2_m=geo.number("l2_m", gt=0, le=5),
        h2_m=geo.number("h2_m", gt=0, le=5),
    )
    geo.finish()
    joints = top.section("joints")
    columns: dict[str, list[float]] = {
        k: []
        for k in ("position_min", "position_max", "velocity", "acceleration", "jerk", "effort")
    }
    for jn in JOINT_NAMES:
        j = joints.section(jn)
        # Consistent units: revolute ranges in [rad] within one turn each way, J3 within the
        # geometry's  stroke of 2 m (a range in degrees or millimetres fails here).
        bound = 2.0 if jn == "J3" else 2 * math.pi + 1e-6
        lo = j.number("position_min", ge=-bound if jn != "J3" else 0.0, le=bound)
        hi = j.number("position_max", ge=-bound, le=bound)
        if hi <= lo:
            raise ConfigError(
                source, f"joints.{jn}.position_max", f"must be > position_min ({lo:g})"
            )
        columns["position_min"].append(lo)
        columns["position_max"].append(hi)
        for key in ("velocity", "acceleration", "jerk", "effort"):
            columns[key].append(j.number(key, ge=MIN_RATE_LIMIT, le=1e7))
        j.finish()
    joints.finish()
    limits = JointLimits(**{k: np.array(v) for k, v in columns.items()})

    inertia = top.section("inertia")
    links = []
    for key in ("link1", "link2"):
        s = inertia.section(key)
        length = geometry.l1_m if key == "link1" else geometry.l2_m
        links.append(
            LinkInertia(
                mass_kg=s.number("mass_kg", gt=0, le=1000),
                com_m=s.number("com_m", ge=0, le=length),
                com_z_m=s.number("com_z_m", ge=-1, le=1),
                izz_kgm2=s.number("izz_kgm2", gt=0, le=100),
            )
        )
        s.finish()
    bodies = []
    for key in ("quill", "tool"):
        s = inertia.section(key)
        bodies.append(
            BodyInertia(s.number("mass_kg", gt=0, le=100), s.number("izz_kgm2", ge=0, le=10))
        )
        s.finish()
    inertia.finish()
    pay = top.section("payload")
    rated = pay.number("rated_kg", ge=0, le=1000)
    maximum = pay.number("max_kg", ge=rated, le=1000)
    pay.finish()
    gravity = top.number("gravity_m_s2", ge=0, le=100)
    top.finish()
    return Robot(
        name=name,
        description=description,
        geometry=geometry,
        limits=limits,
        link1=links[0],
        link2=links[1],
        quill=bodies[0],
        tool=bodies[1],
        payload_rated_kg=rated,
        payload_max_kg=maximum,
        gravity_m_s2=gravity,
        source=source,
    )


def _slot_positions(
    source: str, reader: _Reader, slots: int
) -> tuple[tuple[tuple[float, float], ...], ...]:
    """``storage.positions``: player → list of ``{x_m, y_m}``, ``slots`` of them each."""
    out = []
    for player in ("1", "2"):
        key = player if player in reader.data else int(player)
        name = f"{reader.path}.{player}"
        if key not in reader.data:
            raise ConfigError(source, name, "is missing")
        reader.used.add(key)
        items = reader.data[key]
        if not isinstance(items, list) or len(items) != slots:
            raise ConfigError(source, name, f"must list {slots} slots as {{x_m, y_m}} mappings")
        row = []
        for k, item in enumerate(items, start=1):
            r = _Reader(source, item, f"{name}.{k}")
            row.append((r.number("x_m", ge=-10, le=10), r.number("y_m", ge=-10, le=10)))
            r.finish()
        out.append(tuple(row))
    reader.finish()
    return tuple(out)


def cell_from_dict(data: Any, source: str = "cell") -> Cell:
    """Build a validated :class:`Cell` from a parsed YAML mapping.

    Raises:
        ConfigError: naming ``source`` and the key path of the first invalid value.
    """
    top = _Reader(source, data)
    name = top.string("name")
    base = top.section("base")
    bx, by = base.number("x_m", ge=-10, le=10), base.number("y_m", ge=-10, le=10)
    yaw = base.number("yaw_rad", ge=-2 * math.pi, le=2 * math.pi)
    base.finish()
    arm = top.string("arm", choices=ARM_CONFIGS)
    storage = top.section("storage")
    slots = storage.integer("slots", ge=1, le=64)
    positions: tuple[tuple[tuple[float, float], ...], ...] = ()
    if "positions" in storage.data:
        positions = _slot_positions(source, storage.section("positions"), slots)
        pitch = 0.0
        rows = [positions[0][0], positions[1][0]]
    else:
        pitch = storage.number("pitch_m", gt=0, le=1)
        rows_reader = storage.section("rows")
        rows = []
        for player in ("1", "2"):
            key = player if player in rows_reader.data else int(player)
            if key not in rows_reader.data:
                raise ConfigError(source, f"storage.rows.{player}", "is missing")
            r = _Reader(source, rows_reader.data[key], f"storage.rows.{player}")
            rows_reader.used.add(key)
            rows.append((r.number("x_m", ge=-10, le=10), r.number("y_m", ge=-10, le=10)))
            r.finish()
        rows_reader.finish()
    storage.finish()
    grid = top.section("grid")
    size = grid.integer("size", ge=2, le=8)
    gpitch = grid.number("pitch_m", gt=0, le=1)
    x0, y0 = grid.number("x0_m", ge=-10, le=10), grid.number("y0_m", ge=-10, le=10)
    grid.finish()
    pawn = top.section("pawn")
    ph = pawn.number("height_m", gt=0, le=0.5)
    pr = pawn.number("radius_m", gt=0, le=0.5)
    pm = pawn.number("mass_kg", ge=0, le=100)
    pawn.finish()
    clearance = top.number("clearance_m", gt=0, le=1)
    gap = top.number("pawn_gap_m", ge=0, lt=clearance)
    drift = top.number("vertical_drift_m", gt=0, le=0.01)
    magnet = top.section("magnet")
    output = magnet.integer("output", ge=1, le=4096)
    dwell = magnet.number("dwell_s", ge=0, le=60)
    magnet.finish()
    retention = top.number("retention_accel_m_s2", ge=MIN_RATE_LIMIT, le=1000)
    settle = top.number("settle_s", ge=0, le=60)
    start = top.string("start")
    top.finish()
    cell = Cell(
        name=name,
        base_x_m=bx,
        base_y_m=by,
        base_yaw_rad=yaw,
        arm=arm,
        slots_per_player=slots,
        storage_pitch_m=pitch,
        storage_rows=(rows[0], rows[1]),
        grid_size=size,
        grid_pitch_m=gpitch,
        grid_x0_m=x0,
        grid_y0_m=y0,
        pawn_height_m=ph,
        pawn_radius_m=pr,
        pawn_mass_kg=pm,
        clearance_m=clearance,
        pawn_gap_m=gap,
        vertical_drift_m=drift,
        magnet_output=output,
        dwell_s=dwell,
        retention_accel_m_s2=retention,
        settle_s=settle,
        start=start,
        source=source,
        storage_xy=positions,
    )
    need = max(cell.pawns_per_player)
    if slots < need:
        raise ConfigError(
            source, "storage.slots", f"must be >= {need} for a {size}x{size} grid (got {slots})"
        )
    if clearance < gap + ph:
        raise ConfigError(
            source,
            "clearance_m",
            f"must leave a carried pawn {gap:g} m above the others (>= {gap + ph:g})",
        )
    from scara_traj.cell import check_pawn_spacing  # cell.py builds on this module

    check_pawn_spacing(cell)
    return cell


def load_robot(path: str | Path) -> Robot:
    """Load and validate a robot config file (see ``scara_traj/data/cobra_s350.yaml``)."""
    source, data = _read_yaml(path)
    return robot_from_dict(data, source)


def load_cell(path: str | Path) -> Cell:
    """Load and validate a cell config file (see ``scara_traj/data/tictactoe.yaml``)."""
    source, data = _read_yaml(path)
    return cell_from_dict(data, source)


CONFIG_DIR = bundled_dir()
"""The bundled configs (package data: :mod:`scara_traj.data`)."""
