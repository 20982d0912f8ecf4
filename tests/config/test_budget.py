"""The smallest speed and limits, and the sample budget (docs/errors.md, docs/models.md).

Regressions: ``--speed 1e-300`` was a ``ValueError`` from ``np.linspace``, ``--speed 1e-6`` a
1.1 GiB allocation and a ``MemoryError``, a J1 effort limit of ``1.0e-9`` a ``MemoryError``
after a minute. Each is now refused up front with a one-line error naming the floor; what the
floors let through but would still sample too much is refused before allocating.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import load_config_dict

from scara_traj.budget import MAX_SAMPLES, sample_count
from scara_traj.cell import Workcell
from scara_traj.config import CONFIG_DIR, MIN_RATE_LIMIT, MIN_SPEED, load_cell, load_robot
from scara_traj.cycle import time_cycle
from scara_traj.errors import BudgetError, ConfigError, ScaraTrajError
from scara_traj.game import parse_transcript
from scara_traj.trajectory import PolySegment, SegmentInfo, Trajectory, local_sample_times
from scara_traj.validation import limit_set


def assert_one_line_exit_2(rc: int, err: str) -> str:
    assert rc == 2, err
    assert err.startswith("scara-traj: error: ") and err.count("\n") == 1, err
    return err.removeprefix("scara-traj: error: ").rstrip("\n")


def hold(duration_s: float) -> Trajectory:
    seg = PolySegment.hold(np.zeros(4), duration_s)
    return Trajectory((seg,), (SegmentInfo("dwell", "c5", "c5"),), (), "seed", False)


# --------------------------------------------------------------------------- the floors


def test_the_floors_are_what_the_docs_say() -> None:
    assert MIN_SPEED == 0.01
    assert MIN_RATE_LIMIT == 1e-3
    text = (Path(__file__).resolve().parents[2] / "docs" / "models.md").read_text(encoding="utf-8")
    assert "k ∈ [0.01, 1]" in text
    assert "0.001" in text and "2 mm" in text


@pytest.mark.parametrize(
    ("argv", "shown"),
    [
        (["bench", "--speed", "1e-300"], "bench: argument --speed: speed '1e-300'"),
        (["export", "--speed", "1e-6", "--moves", "5 1", "-o", "x.csv"], "export: argument"),
        (["export", "--speed", "0.0099", "--moves", "5", "-o", "x.csv"], "speed '0.0099'"),
        (["sort", "--speed", "0.5,1e-6", "--board", "XOX.O.X..", "-o", "x.json"], "'1e-6'"),
    ],
)
def test_a_speed_below_one_percent_is_refused_by_the_cli(
    tmp_path: Path, monkeypatch, cli, argv: list[str], shown: str
) -> None:
    monkeypatch.chdir(tmp_path)
    rc, _, err = cli(*argv)
    msg = assert_one_line_exit_2(rc, err)
    assert shown in msg
    assert msg.endswith("must be in 0.01..1 (1 % to 100 %, V+ SPEED 1 to 100)")
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("speed", [1e-300, 1e-6, 0.0099, 5e-324])
def test_a_speed_below_one_percent_is_refused_by_the_library(work, speed: float) -> None:
    with pytest.raises(ConfigError, match=r"^speed factor must be in 0\.01\.\.1 \(got "):
        limit_set(work, speed)


def test_one_percent_is_accepted(work) -> None:
    lim = limit_set(work, MIN_SPEED)
    np.testing.assert_allclose(lim.joints.velocity, work.robot.limits.velocity * 0.01)


def _weak_robot_file(tmp_path: Path, effort: float) -> Path:
    data = load_config_dict("cobra_s350.yaml")
    data["joints"]["J1"]["effort"] = effort
    path = tmp_path / "weak.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def test_a_j1_effort_of_1e_9_is_refused_at_load_naming_the_floor(tmp_path: Path, cli) -> None:
    """It used to load, and toppra's slow-down then ran out of memory after a minute."""
    path = _weak_robot_file(tmp_path, 1.0e-9)
    # written the way the issue wrote it, which PyYAML alone reads as a string
    path.write_text(path.read_text().replace("1.0e-09", "1.0e-9"), encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_robot(path)
    assert str(info.value) == "weak.yaml: joints.J1.effort must be >= 0.001 (got 1e-09)"
    rc, _, err = cli("export", "--robot", str(path), "--moves", "5", "-o", "x.csv")
    assert assert_one_line_exit_2(rc, err) == str(info.value)


def test_a_j1_effort_at_the_floor_times_within_the_budget(tmp_path: Path, cli) -> None:
    """1e-3 N·m on J1 loads; the seed timing of a game then takes long, but is computed."""
    path = _weak_robot_file(tmp_path, MIN_RATE_LIMIT)
    out = tmp_path / "x.csv"
    rc, _, err = cli(
        "export", "--method", "seed", "--robot", str(path), "--moves", "5", "-o", str(out)
    )
    assert rc == 0, err
    rows = out.read_text().count("\n")
    assert 30_000 < rows < MAX_SAMPLES  # tens of seconds at 1 kHz, not the 1.5 s at 30 N·m
    work = Workcell.build(load_robot(path), load_cell(CONFIG_DIR / "tictactoe.yaml"))
    timed = time_cycle(work, parse_transcript("5", 3), "seed", limit_set(work), "seed", "seed")
    assert timed.part("game").duration_s == pytest.approx(42.8, abs=0.05)  # docs/errors.md


# --------------------------------------------------------------------------- the budget


@pytest.mark.parametrize(
    ("duration_s", "rate_hz", "n"),
    [(0.0, 1000.0, 2), (1e-9, 1000.0, 2), (1.0, 1000.0, 1001), (0.0015, 1000.0, 3)],
)
def test_sample_count_is_the_uniform_grid(duration_s: float, rate_hz: float, n: int) -> None:
    assert sample_count(duration_s, rate_hz) == n


def test_sample_count_at_the_budget() -> None:
    assert sample_count((MAX_SAMPLES - 1) / 1000.0, 1000.0) == MAX_SAMPLES
    with pytest.raises(BudgetError):
        sample_count((MAX_SAMPLES - 1) / 1000.0, 1000.0, extra=1)
    with pytest.raises(BudgetError):
        sample_count(MAX_SAMPLES / 1000.0, 1000.0)


@pytest.mark.parametrize("duration_s", [1e6, 1e300, math.inf, math.nan])
def test_a_huge_duration_is_refused_in_one_line(duration_s: float) -> None:
    with pytest.raises(BudgetError) as info:
        sample_count(duration_s, 1000.0)
    msg = str(info.value)
    assert len(msg.splitlines()) == 1 and isinstance(info.value, ScaraTrajError)
    assert msg.endswith(
        f"over the budget of {MAX_SAMPLES:,}: raise the speed or the limits, or lower the rate"
    )
    assert info.value.budget == MAX_SAMPLES
    assert not info.value.samples <= MAX_SAMPLES


def test_the_message_names_duration_rate_and_count() -> None:
    with pytest.raises(
        BudgetError,
        match=r"^sampling a 3600 s trajectory at 1000 Hz needs "
        r"3,600,001 samples, over the budget of 2,000,000",
    ):
        sample_count(3600.0, 1000.0)


@pytest.mark.parametrize("duration_s", [3600.0, 1e300, math.inf])
def test_every_trajectory_sampling_refuses_before_allocating(duration_s: float) -> None:
    """dense_samples, sample_uniform and local_sample_times of an hour-long (or endless)
    hold: the old code asked np.linspace for the samples (ValueError or MemoryError)."""
    traj = hold(duration_s)
    with pytest.raises(BudgetError):
        traj.dense_samples(1000.0)
    with pytest.raises(BudgetError):
        traj.sample_uniform(1000.0)
    with pytest.raises(BudgetError):
        local_sample_times(traj.segments[0], 1000.0)


def test_a_trajectory_under_the_budget_is_sampled() -> None:
    traj = hold(100.0)
    assert len(traj.sample_uniform(1000.0).t) == 100_001
    assert len(traj.dense_samples(1000.0).t) == 100_001


def test_the_budget_counts_every_segment_together() -> None:
    """Two 1500 s holds: each is under the budget at 1 kHz, both together are not."""
    seg = PolySegment.hold(np.zeros(4), 1500.0)
    traj = Trajectory((seg, seg), (SegmentInfo("dwell", "c5", "c5"),) * 2, (), "seed", False)
    assert len(local_sample_times(seg, 1000.0)) == 1_500_001
    with pytest.raises(BudgetError, match=r"^sampling a 3000 s trajectory at 1000 Hz"):
        traj.dense_samples(1000.0)


def test_an_export_over_the_budget_is_exit_2(tmp_path: Path, cli) -> None:
    """A 1 % game of one move sampled at 100 kHz: over 10 million samples, refused."""
    out = tmp_path / "x.csv"
    argv = ["export", "--method", "seed", "--speed", "0.01", "--rate", "100000"]
    rc, _, err = cli(*argv, "--moves", "5", "-o", str(out))
    msg = assert_one_line_exit_2(rc, err)
    assert msg.startswith("sampling a ") and " s trajectory at 100000 Hz needs " in msg
    assert not out.exists()
