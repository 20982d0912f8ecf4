"""``scara-traj config``: the bundled configs listed, shown and written out to copy and edit."""

from __future__ import annotations

import pytest

from scara_traj.cli.config import CONFIGS
from scara_traj.data import bundled_path


def test_list_names_every_bundled_config(cli) -> None:
    code, out, err = cli("config", "list")
    assert code == 0 and out.split() == list(CONFIGS) and not err
    assert {"cobra_s350", "cobra_s600", "tictactoe", "grid4x4", "grid5x5"} <= set(CONFIGS)


@pytest.mark.parametrize("name", ["tictactoe", "cobra_s600.yaml"])
def test_show_prints_the_file_as_it_ships(cli, name) -> None:
    code, out, _ = cli("config", "show", name)
    path = bundled_path(name if name.endswith(".yaml") else f"{name}.yaml")
    assert code == 0 and out == path.read_text(encoding="utf-8")


def test_a_written_robot_loads_with_robot_and_a_written_cell_with_cell(cli, tmp_path) -> None:
    robot, cell = tmp_path / "r.yaml", tmp_path / "c.yaml"
    code, out, _ = cli("config", "write", "cobra_s350", "-o", robot)
    assert code == 0 and f"wrote {robot}" in out and "--robot" in out
    assert robot.read_bytes() == bundled_path("cobra_s350.yaml").read_bytes()
    code, out, _ = cli("config", "write", "tictactoe", "-o", cell)
    assert code == 0 and "--cell" in out
    code, out, err = cli("info", "--robot", robot, "--cell", cell)
    assert code == 0, err
    assert "cobra_s350" in out and "tictactoe" in out


def test_write_to_stdout_keeps_stdout_for_the_file(cli) -> None:
    code, out, err = cli("config", "write", "grid4x4", "-o", "-")
    assert code == 0 and out == bundled_path("grid4x4.yaml").read_text(encoding="utf-8")
    assert "wrote -" in err


@pytest.mark.parametrize(
    "argv",
    [["config", "show", "cobra"], ["config", "write", "nope", "-o", "x.yaml"]],
)
def test_an_unknown_name_is_one_line_naming_the_bundled_ones(cli, tmp_path, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    code, out, err = cli(*argv)
    assert code == 2 and err.count("\n") == 1 and "bundled: cobra_s350" in err
    assert not list(tmp_path.iterdir())  # nothing written


def test_write_into_a_missing_folder_is_one_line(cli, tmp_path) -> None:
    code, _, err = cli("config", "write", "cobra_s350", "-o", tmp_path / "no" / "r.yaml")
    assert code == 2 and err.count("\n") == 1
    assert not (tmp_path / "no").exists()
