"""The bundled configs (``scara_traj/data``) and ``--robot`` / ``--cell`` by name."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import pytest

from scara_traj.cli import main
from scara_traj.cli.common import DEFAULT_CELL, DEFAULT_ROBOT, config_file
from scara_traj.config import CONFIG_DIR, load_cell, load_robot
from scara_traj.data import BUNDLED, bundled_dir, bundled_path

ROBOTS = [n for n in BUNDLED if n.startswith("cobra_")]
CELLS = [n for n in BUNDLED if n.endswith(".yaml") and n not in ROBOTS]


def test_the_bundled_files_are_in_the_package_folder() -> None:
    import scara_traj

    assert bundled_dir() == CONFIG_DIR == Path(scara_traj.__file__).parent / "data"
    assert sorted(
        p.name for p in bundled_dir().iterdir() if p.is_file() and p.suffix != ".py"
    ) == sorted(BUNDLED)
    assert DEFAULT_ROBOT == bundled_path("cobra_s350.yaml")
    assert DEFAULT_CELL == bundled_path("tictactoe.yaml")


@pytest.mark.parametrize("name", ROBOTS)
def test_bundled_robots_load(name: str) -> None:
    assert load_robot(bundled_path(name)).name == name.removesuffix(".yaml")


@pytest.mark.parametrize("name", CELLS)
def test_bundled_cells_load(name: str) -> None:
    assert load_cell(bundled_path(name)).name


def test_an_unknown_bundled_name() -> None:
    with pytest.raises(FileNotFoundError, match="not a bundled file"):
        bundled_path("cobra_s999.yaml")


@pytest.mark.parametrize("text", ["cobra_s600", "cobra_s600.yaml"])
def test_a_bundled_name_names_the_bundled_file(text: str, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert config_file(text) == str(bundled_path("cobra_s600.yaml"))


def test_a_local_file_wins_over_a_bundled_name(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "grid4x4.yaml").write_text("name: mine\n")
    assert config_file("grid4x4.yaml") == "grid4x4.yaml"


@pytest.mark.parametrize("text", ["nope", "./cobra_s600", "sub/cobra_s600.yaml", "", "--"])
def test_other_arguments_pass_unchanged(text: str, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert config_file(text) == text


def test_info_with_a_bundled_robot_by_name() -> None:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["info", "--robot", "cobra_s600"]) == 0
    assert out.getvalue().startswith("robot  cobra_s600:")


def test_an_unknown_name_is_still_a_missing_file() -> None:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        assert main(["info", "--cell", "tictactoe5"]) == 2
    assert err.getvalue() == "scara-traj: error: tictactoe5 does not exist\n"
