"""The identification loop on the MuJoCo twin, end to end on the command line: a robot the
toolkit never saw is the twin (inertia up to ±30 % off, friction on every joint); ``excite`` →
``simulate --twin --record`` → ``identify`` → ``export --robot`` the identified config →
``simulate --twin`` (docs/identification.md, "The loop on the twin")."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from cli_run import run_cli

from scara_traj.cell import Workcell
from scara_traj.config import load_robot
from scara_traj.cycle import time_cycle
from scara_traj.data.bundled import bundled_path
from scara_traj.game import parse_transcript
from scara_traj.identification import perturbed_robot, robot_yaml
from scara_traj.sim.controller import feed_forward
from scara_traj.validation import limit_set

REFERENCE = parse_transcript(bundled_path("reference_game.txt").read_text(encoding="utf-8"), 3)
SHORT = ("--starts", "1", "--iterations", "30", "--periods", "3")
"""A quick excitation (one start, 30 SLSQP iterations, 3 periods of 5 s): the make-test loop."""


def _loop(folder: Path, excite: tuple[str, ...]) -> dict[str, Path]:
    """Run the loop's commands in ``folder``; the paths of what they wrote."""
    prior = load_robot(bundled_path("cobra_s350.yaml"))
    paths = {k: folder / f"{k}.{e}" for k, e in (("true", "yaml"), ("ex", "csv"), ("rec", "csv"))}
    paths["ident"] = folder / "ident.yaml"
    paths["true"].write_text(
        robot_yaml(perturbed_robot(prior, 0.3, seed=11), prior, "perturbed (seed 11)"),
        encoding="utf-8",
    )
    steps = [
        ("excite", *excite, "-o", paths["ex"]),
        ("simulate", paths["ex"], "--twin", paths["true"], "--record", paths["rec"])
        + ("--torque-noise", "0.5%"),
        ("identify", paths["rec"], "--min-speed", "0.01", "-o", paths["ident"]),
    ]
    for argv in steps:
        r = run_cli(*argv)
        assert r.code == 0, (argv, r.err)
    return paths


@pytest.fixture(scope="module")
def loop(tmp_path_factory) -> dict[str, Path]:
    return _loop(tmp_path_factory.mktemp("twin_loop"), SHORT)


def _errors(paths: dict[str, Path], cell, method: str) -> tuple[np.ndarray, np.ndarray]:
    """(bundled, identified) torque RMS error along the reference game timed by ``method``
    against the twin's robot, relative to each joint's peak, (4,) each."""
    truth = load_robot(paths["true"])
    prior = load_robot(bundled_path("cobra_s350.yaml"))
    work = Workcell.build(prior, cell)
    s = time_cycle(work, REFERENCE, method, limit_set(work)).part("game").dense_samples(1000.0)

    def torques(robot) -> np.ndarray:
        return feed_forward(robot, s.q, s.qd, s.qdd, s.magnet, cell.pawn_mass_kg)

    true = torques(truth)
    peak = np.abs(true).max(axis=0)
    rms = [
        np.sqrt(np.mean((torques(r) - true) ** 2, axis=0)) / peak
        for r in (prior, load_robot(paths["ident"]))
    ]
    return rms[0], rms[1]


def _replan_and_run(paths: dict[str, Path], folder: Path) -> None:
    """The identified config re-plans the reference game; the twin lands every pawn of it."""
    plan = folder / "replanned.csv"
    moves = bundled_path("reference_game.txt")
    r = run_cli("export", "--robot", paths["ident"], "--method", "seed", "--moves-file", moves,
                "--part", "game", "-o", plan)  # fmt: skip
    assert r.code == 0, r.err
    r = run_cli("simulate", plan, "--twin", paths["true"])
    assert r.code == 0 and "verdict: pass" in r.out, r.out + r.err


@pytest.mark.slow  # the twin's record and identification: make test runs it, not test-fast
def test_the_loop_identifies_the_twin(loop, cell, tmp_path) -> None:
    """The must-show on the twin (the seed's timing of the reference game here, ocp in the deep
    tier): the identified config's torques are within 3 % RMS of the twin robot's (relative to
    each joint's peak), the bundled estimates' at least three times further off; the
    identified config re-plans the game and the twin lands it."""
    before, after = _errors(loop, cell, "seed")
    assert np.all(after < 0.03), after
    assert np.all(before > 3 * after), (before, after)
    header = loop["ident"].read_text(encoding="utf-8")
    assert "identified from rec.csv" in header
    _replan_and_run(loop, tmp_path)


@pytest.mark.deep
def test_the_loop_with_the_default_excitation_and_ocp(tmp_path, cell) -> None:
    paths = _loop(tmp_path, ())
    before, after = _errors(paths, cell, "ocp")
    assert np.all(after < 0.03), after
    assert np.all(before > 3 * after), (before, after)
