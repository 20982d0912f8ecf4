"""Validation of a sampled trajectory file, by the validator's own rules (``scara-traj check``).

A file holds samples — time, joint positions, velocities, accelerations and the magnet state
(the CSV and JSON exports of :mod:`scara_traj.export`, or the same columns from any other
tool) — not segments. :func:`check_samples` hands those samples, as they are, to
:func:`scara_traj.validation.validate_samples`, the rules every timed trajectory passes
(docs/timing.md, "The validator"); what a file cannot say is derived from it
(docs/errors.md, "Checking a trajectory file"):

* **jerk** (jerk-limited methods only): the rate of change of the acceleration between
  consecutive samples, ``(q̈ᵢ₊₁ − q̈ᵢ) / h`` — exact for a piecewise-cubic motion, the mean jerk
  over the step otherwise, so it never exceeds the true jerk's bound;
* **continuity and consistency**: the file's own consecutive samples, so consistency is the
  finite-difference agreement of the ``q``, ``qd`` and ``qdd`` columns (within the trapezoid
  bounds of docs/models.md, which hold for any step), and two rows at the same time are one
  instant seen from both sides;
* **magnet events**: one per switch of the magnet column, at the first sample with the new
  state, on the cell location nearest to the tool there (a switch away from every location
  breaks ``magnet-position``); the tool must rest through the cell's dwell less one sample
  step (the true switch lies within the step before);
* **sample rate**: every rule is checked on the samples as given, at any step; a step longer
  than 1 ms (coarser than the validator's 1 kHz) leaves the motion between samples unverified,
  which :attr:`CheckReport.coarse` says (a note, not a violation: a coarse export of a valid
  trajectory is valid at its samples).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import yaml

from scara_traj.cell import Workcell
from scara_traj.config import readonly_array
from scara_traj.errors import ExportError, LimitViolation
from scara_traj.export import magnet_states
from scara_traj.kinematics import forward
from scara_traj.reading import BoundedFile, open_bounded, read_csv_rows
from scara_traj.trajectory import DOF, Event, Samples, SegmentInfo, Trajectory
from scara_traj.validation import RATE_HZ, LimitSet, validate_samples
from scara_traj.validation.rules import JUMP_S, REL_TOL

FORMATS: tuple[str, ...] = ("csv", "json", "ros", "rosbag")
"""The file formats :func:`read_trajectory_file` reads."""
EXTERNAL_METHOD = "unknown"
"""The method named for a file without metadata (made by another tool)."""
MAX_STEP_S = 1.0 / RATE_HZ
"""Longest sample step a valid file may have [s]: 1 ms, sampling at 1 kHz or finer."""


@dataclass(frozen=True)
class SampledFile:
    """A trajectory file read back.

    Attributes:
        source: The file's name, as given (for messages).
        format: ``csv`` or ``json``.
        samples: The samples in the file's own times [s] (``qddd`` zero: files hold no jerk).
        meta: The metadata the file carries (empty for a file without any).
        lines: The line number (1-based) of each sample's row, for a CSV (else None).
    """

    source: str
    format: str
    samples: Samples
    meta: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    lines: np.ndarray | None = None

    def line_at(self, time_s: float) -> int | None:
        """The CSV line of the sample nearest ``time_s`` [s] in the file's own times (a
        violation between two samples names the nearer one); None for other formats."""
        if self.lines is None or len(self.lines) == 0:
            return None
        return int(self.lines[int(np.argmin(np.abs(self.samples.t - time_s)))])

    def __post_init__(self) -> None:
        if self.format not in FORMATS:
            raise ValueError(f"format must be one of {', '.join(FORMATS)} (got {self.format!r})")
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))
        _check_samples(self.source, self.samples)


def _check_samples(name: str, s: Samples) -> None:
    """Refuse samples no rule can be applied to: fewer than two, non-finite values, time
    running backwards."""
    n = len(s.t)
    if n < 2:
        raise ExportError(name, f"holds {n} sample(s): a trajectory needs at least 2")
    for label, values in (("t", s.t), ("q", s.q), ("qd", s.qd), ("qdd", s.qdd)):
        bad = ~np.isfinite(values)
        if np.any(bad):
            row = int(np.argwhere(bad)[0][0])
            raise ExportError(name, f"sample {row + 1} has a {label} that is not a finite number")
    back = np.flatnonzero(np.diff(s.t) < 0)
    if back.size:
        i = int(back[0]) + 1
        raise ExportError(
            name,
            f"sample {i + 1} has t={float(s.t[i])!r} s, before the previous sample's "
            f"t={float(s.t[i - 1])!r} s (time must not decrease)",
        )


def _is_number(v: object, magnet: bool) -> bool:
    if isinstance(v, bool):
        return magnet
    return isinstance(v, int | float) and (not magnet or v in (0, 1))


def _json_array(name: str, doc: Mapping[str, Any], key: str, shape: tuple[int, ...]) -> np.ndarray:
    """``samples.key`` as an array of ``shape``: numbers only (JSON has no NaN but Python's
    reader takes it), the magnet's ``true``/``false`` or 0/1."""
    if key not in doc:
        raise ExportError(name, f"has no samples.{key}")
    raw = doc[key]
    want = "n" if len(shape) == 1 else "n rows of 4"
    rows = raw if isinstance(raw, list) else None
    if rows is None or len(rows) != shape[0]:
        raise ExportError(
            name, f"has samples.{key} that are not {want} values for the n = {shape[0]} times"
        )
    flat = (
        rows if len(shape) == 1 else [v for r in rows for v in (r if isinstance(r, list) else [r])]
    )
    if len(shape) == 2 and not all(isinstance(r, list) and len(r) == shape[1] for r in rows):
        raise ExportError(
            name, f"has samples.{key} that are not {want} values for the n = {shape[0]} times"
        )
    if not all(_is_number(v, key == "magnet") for v in flat):
        what = "true/false (or 0/1)" if key == "magnet" else "numbers"
        raise ExportError(name, f"has samples.{key} that are not all {what}")
    return np.array(rows, dtype=float).reshape(shape)


def read_json(text: str, name: str = "<JSON text>") -> SampledFile:
    """Read a JSON export (:func:`scara_traj.export.to_json`): ``samples`` holds lists ``t``,
    ``q``, ``qd``, ``qdd`` (rows of 4) and ``magnet``; every other key is metadata.

    Raises:
        ExportError: naming the file and the first key that is missing or malformed.
    """
    try:
        doc = json.loads(text)
    except ValueError as err:
        raise ExportError(name, f"is not valid JSON ({str(err).splitlines()[0]})") from None
    except RecursionError:
        raise ExportError(name, "is not valid JSON (nested too deeply)") from None
    if not isinstance(doc, dict):
        raise ExportError(name, "is JSON but not an object with a samples key")
    raw = doc.get("samples")
    if not isinstance(raw, dict):
        raise ExportError(name, "has no samples object (of t, q, qd, qdd, magnet)")
    t = raw.get("t")
    if not isinstance(t, list):
        raise ExportError(name, "has no samples.t list of times")
    n = len(t)
    t_s = _json_array(name, raw, "t", (n,))
    q, qd, qdd = (_json_array(name, raw, k, (n, DOF)) for k in ("q", "qd", "qdd"))
    magnet = _json_array(name, raw, "magnet", (n,))
    meta = {k: v for k, v in doc.items() if k != "samples"}
    samples = Samples(t_s, q, qd, qdd, np.zeros((n, DOF)), magnet > 0.5)
    return SampledFile(name, "json", samples, meta)


def _ros_time(name: str, value: Any) -> float:
    if not (isinstance(value, Mapping) and {"sec", "nanosec"} <= set(value)):
        raise ExportError(name, f"has a time_from_start that is not {{sec, nanosec}}: {value!r}")
    sec, nsec = value["sec"], value["nanosec"]
    if not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in (sec, nsec)):
        raise ExportError(name, f"has a time_from_start that is not whole numbers >= 0: {value!r}")
    return sec + nsec * 1e-9


def read_ros_yaml(text: str, name: str = "<ROS YAML>") -> SampledFile:
    """Read a ROS export: a ``trajectory_msgs/JointTrajectory`` YAML with ``magnet_events``
    (:func:`scara_traj.export.to_ros`) or a ``FollowJointTrajectory`` goal with its ``#
    magnet:`` lines (:func:`~scara_traj.export.to_ros_goal`); the metadata is ``scara_traj``
    (a key, or a ``# scara_traj:`` line of the goal).

    Raises:
        ExportError: naming the file and what is missing or malformed.
    """
    try:
        doc = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError as err:
        raise ExportError(name, f"is not valid YAML ({str(err).splitlines()[0]})") from None
    except RecursionError:
        raise ExportError(name, "is not valid YAML (nested too deeply)") from None
    if not isinstance(doc, dict):
        raise ExportError(name, "is YAML but not a JointTrajectory (no points)")
    switches: list[tuple[float, bool]] = []
    meta: dict[str, Any] = {}
    if "trajectory" in doc:  # a FollowJointTrajectory goal: its magnet in comment lines
        for line in text.splitlines():
            key, _, value = line.removeprefix("# ").partition(": ")
            if line.startswith("# ") and key in ("magnet", "scara_traj"):
                try:
                    item = json.loads(value)
                except ValueError:
                    raise ExportError(name, f"has a # {key}: line that is not JSON") from None
                if key == "magnet":
                    switches.append((float(item["time_s"]), bool(item["magnet_on"])))
                else:
                    meta = dict(item)
        doc = doc["trajectory"]
    if not isinstance(doc, dict) or not isinstance(doc.get("points"), list) or not doc["points"]:
        raise ExportError(name, "is YAML but not a JointTrajectory (no points)")
    if isinstance(doc.get("scara_traj"), dict):
        meta = dict(doc["scara_traj"])
    for ev in doc.get("magnet_events") or []:
        if not isinstance(ev, dict) or not isinstance(ev.get("magnet_on"), bool):
            raise ExportError(name, "has a magnet event that is not {time_from_start, magnet_on}")
        switches.append((_ros_time(name, ev.get("time_from_start")), ev["magnet_on"]))
    n = len(doc["points"])
    t = np.array([_ros_time(name, p.get("time_from_start")) for p in doc["points"]])
    arrays = {
        key: _json_array(name, {key: [p.get(key) for p in doc["points"]]}, key, (n, DOF))
        for key in ("positions", "velocities", "accelerations")
    }
    samples = Samples(
        t,
        arrays["positions"],
        arrays["velocities"],
        arrays["accelerations"],
        np.zeros((n, DOF)),
        magnet_states(t, switches),
    )
    return SampledFile(name, "ros", samples, meta)


def _file_format(path: Path, f: BoundedFile) -> str:
    """``json``, ``ros`` (``.yaml``/``.yml``) or ``csv``: by the extension, else JSON when the
    text starts with ``{`` (after whitespace, within the first
    :data:`~scara_traj.reading.MAX_LINE_CHARS` bytes)."""
    if path.suffix.lower() == ".json":
        return "json"
    if path.suffix.lower() in (".yaml", ".yml"):
        return "ros"
    if path.suffix.lower() == ".csv":
        return "csv"
    return "json" if f.head().lstrip().startswith("{") else "csv"


def read_trajectory_file(path: str | os.PathLike[str]) -> SampledFile:
    """Read a CSV or JSON trajectory file (by its extension; else ``{`` starts a JSON one).

    What is read is bounded before reading (:func:`scara_traj.reading.open_bounded`): a device
    (``/dev/zero``), a folder or a file over :data:`scara_traj.budget.MAX_FILE_BYTES` is refused
    unread, a pipe is read up to that many bytes; a CSV is read a line at a time, at most
    :data:`scara_traj.budget.MAX_SAMPLES` rows.

    Raises:
        ExportError: naming the file, when it cannot be read or is not a trajectory file of
            either format (too large, a missing column, a row that is not numbers, a magnet
            that is not 0/1, no samples, a non-finite value, time running backwards).
    """
    name = os.fspath(path)
    p = Path(name)
    if p.is_dir():  # a rosbag (export --format rosbag) is a folder
        from scara_traj.rosbag import read_rosbag

        samples, meta = read_rosbag(name)
        return SampledFile(name, "rosbag", samples, meta)
    with open_bounded(name) as f:
        fmt = _file_format(p, f)
        if fmt in ("json", "ros"):
            text = f.text()
            if not text.strip():
                raise ExportError(name, "is empty")
            return read_json(text, name) if fmt == "json" else read_ros_yaml(text, name)
        samples, meta, lines = read_csv_rows(f)  # "is empty" for blank lines only
    return SampledFile(name, "csv", samples, meta, lines)


@dataclass(frozen=True)
class SampledSegment:
    """A file's samples as a trajectory segment, from local time 0.

    At a sample time it gives that sample; between samples, the sample before (the rules are
    applied to the samples themselves, never between them: :func:`check_samples`).

    Attributes:
        t: Sample times from 0 [s], shape (n,), non-decreasing.
        q: Positions, shape (n, 4).
        qd: Velocities, shape (n, 4).
        qdd: Accelerations, shape (n, 4).
        qddd: Jerks, shape (n, 4).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    qddd: np.ndarray

    def __post_init__(self) -> None:
        for name in ("t", "q", "qd", "qdd", "qddd"):
            object.__setattr__(self, name, readonly_array(getattr(self, name)))
        n = len(self.t)
        if n < 1 or any(getattr(self, k).shape != (n, DOF) for k in ("q", "qd", "qdd", "qddd")):
            raise ValueError("SampledSegment: t (n,) and q, qd, qdd, qddd (n, 4) must agree")

    @property
    def duration_s(self) -> float:
        return float(self.t[-1])

    def _index(self, t: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.t) - 1)

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        k = self._index(t)
        return self.q[k], self.qd[k], self.qdd[k], self.qddd[k]

    def knot_times(self) -> np.ndarray:
        """Every interior sample time [s]."""
        return self.t[1:-1]

    def time_scaled(self, factor: float) -> SampledSegment:
        if not 0 < factor <= 1:
            raise ValueError(f"time-scaling factor must be in (0, 1] (got {factor})")
        return SampledSegment(
            self.t / factor, self.q, self.qd * factor, self.qdd * factor**2, self.qddd * factor**3
        )


def sampled_jerk(t: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Jerk at each sample: ``(q̈ᵢ₊₁ − q̈ᵢ) / h`` over the step that follows it (the step
    before, for the last sample); zero across two rows of one instant (``h < JUMP_S``)."""
    h = np.diff(t)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        fwd = np.where(h >= JUMP_S, np.diff(qdd, axis=0) / np.where(h > 0, h, 1.0), 0.0)
    if len(fwd) == 0:
        return np.zeros_like(qdd)
    return np.vstack([fwd, fwd[-1:]])


def nearest_location(work: Workcell, q: np.ndarray) -> tuple[str, float]:
    """(name, x/y distance [m]) of the cell location nearest to the tool at joints ``q``."""
    x, y = forward(work.robot.geometry, q[None, :])[0, :2]
    best = min(work.locations, key=lambda n: math.dist((x, y), work.robot_xy(n)))
    return best, math.dist((x, y), work.robot_xy(best))


def magnet_events(work: Workcell, t: np.ndarray, q: np.ndarray, magnet: np.ndarray) -> list[Event]:
    """One event per switch of the magnet column: at the first sample with the new state, on
    the nearest location, with the cell's dwell less that sample's step (docs/errors.md)."""
    out = []
    for i in np.flatnonzero(magnet[1:] != magnet[:-1]) + 1:
        name, _ = nearest_location(work, q[i])
        dwell = max(0.0, work.cell.dwell_s - float(t[i] - t[i - 1]))
        out.append(Event(float(t[i]), "magnet_on" if magnet[i] else "magnet_off", name, dwell))
    return out


def sampled_trajectory(
    samples: Samples, work: Workcell, method: str, jerk_limited: bool
) -> tuple[Trajectory, Samples]:
    """The trajectory of a file's samples, and the samples to validate, both from time 0.

    The samples get their jerk (:func:`sampled_jerk`); the trajectory is one
    :class:`SampledSegment` (a ``leg`` from the location nearest to the first sample to that
    nearest to the last), the magnet events of :func:`magnet_events` and no places of its
    own (so every cell location counts as one).
    """
    t = samples.t - samples.t[0]
    jerk = sampled_jerk(t, samples.qdd)
    seg = SampledSegment(t, samples.q, samples.qd, samples.qdd, jerk)
    src, _ = nearest_location(work, samples.q[0])
    dst, _ = nearest_location(work, samples.q[-1])
    info = SegmentInfo("leg", src, dst, carrying=bool(samples.magnet[0]))
    events = magnet_events(work, t, samples.q, samples.magnet)
    traj = Trajectory((seg,), (info,), tuple(events), method, jerk_limited)
    s = Samples(t, samples.q, samples.qd, samples.qdd, jerk, samples.magnet)
    return traj, s


@dataclass(frozen=True)
class CheckReport:
    """The outcome of :func:`check_samples`.

    Attributes:
        violations: Every broken rule, worst sample of each, times in the file's own times.
        samples: How many samples the file holds.
        start_s: The file's first time [s].
        duration_s: Last time less first time [s].
        max_step_s: Longest step between two samples [s].
        method: The method the file was checked as (its metadata's, or as overridden).
        jerk_limited: Whether jerk was checked.
        limits: The limits checked against.
    """

    violations: tuple[LimitViolation, ...]
    samples: int
    start_s: float
    duration_s: float
    max_step_s: float
    method: str
    jerk_limited: bool
    limits: LimitSet

    @property
    def ok(self) -> bool:
        """True when no rule is broken at the file's samples."""
        return not self.violations

    @property
    def coarse(self) -> bool:
        """True when a step is longer than :data:`MAX_STEP_S`: the rules hold at the samples,
        but the motion between them is not verified (the validator samples at 1 kHz)."""
        return self.max_step_s > MAX_STEP_S * (1 + REL_TOL)


def _shifted(v: LimitViolation, dt_s: float) -> LimitViolation:
    if dt_s == 0.0:
        return v
    return LimitViolation(v.rule, v.joint, v.time_s + dt_s, v.value, v.bound, v.unit)


def check_samples(
    samples: Samples, work: Workcell, limits: LimitSet, method: str, jerk_limited: bool
) -> CheckReport:
    """Check a file's samples against every rule of the validator (the step is reported).

    Args:
        samples: The file's samples (:class:`SampledFile`), time non-decreasing.
        work: Robot and cell the file is checked in.
        limits: Speed-scaled limits and payload to check against.
        method: The method to name (only reported).
        jerk_limited: Whether to check jerk (and acceleration continuity).

    Returns:
        The report; ``report.ok`` tells whether the file is a valid trajectory.
    """
    # Finite but absurd values (1e308 rad/s) overflow in the derived rules (torque, sums); their
    # own bound rule (position, velocity, acceleration) flags them all the same.
    with np.errstate(over="ignore", invalid="ignore"):
        traj, s = sampled_trajectory(samples, work, method, jerk_limited)
        report = validate_samples(traj, s, work, limits)
    t0 = float(samples.t[0])
    violations = [_shifted(v, t0) for v in report.violations]
    max_step = float(np.max(np.diff(s.t)))
    return CheckReport(
        tuple(violations),
        len(s.t),
        t0,
        float(s.t[-1]),
        max_step,
        method,
        jerk_limited,
        limits,
    )


def violation_line(v: LimitViolation, line: int | None = None) -> str:
    """One line per violation: ``rule joint t=… s value=… bound=… unit``, then ``(line N)``
    when the file's line of it is known (a CSV)."""
    where = f" (line {line})" if line is not None else ""
    return (
        f"{v.rule} {v.joint or '-'} t={v.time_s:.6f} s value={v.value:.6g} "
        f"bound={v.bound:.6g} {v.unit}{where}"
    )


__all__ = [
    "EXTERNAL_METHOD",
    "FORMATS",
    "MAX_STEP_S",
    "CheckReport",
    "SampledFile",
    "SampledSegment",
    "check_samples",
    "magnet_events",
    "nearest_location",
    "read_json",
    "read_trajectory_file",
    "sampled_jerk",
    "sampled_trajectory",
    "violation_line",
]
