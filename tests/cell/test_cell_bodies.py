"""Pawns have bodies: the cell loader refuses locations closer than a pawn diameter plus margin.

Regressions for the cells the loader used to accept (a 15 mm pitch with 20 mm pawns, 50 mm
pawns on a 50 mm grid, a circle on a slot, overlapping storage rows), and property tests over
generated cells (yaw, mirrored rows, pitches, grid sizes, both arms, both robots): the loader
and ``Workcell.build`` either accept, and then every pair of locations is far enough apart and
every location is reached, or refuse with a one-line message naming the problem.
"""

from __future__ import annotations

import itertools
import math
import re
from typing import Any

import numpy as np
import pytest
from conftest import load_config_dict
from hyp import examples
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from scara_traj.cell import Workcell, cell_to_robot, mirrored_cell_config
from scara_traj.config import cell_from_dict, robot_from_dict
from scara_traj.config.cell import PAWN_MARGIN_M, require_pawn_spacing
from scara_traj.errors import ConfigError, ScaraTrajError, UnreachableError
from scara_traj.kinematics import forward

CELL = "tictactoe.yaml"
ROBOTS = {
    name: robot_from_dict(load_config_dict(name), name)
    for name in ("cobra_s350.yaml", "cobra_s600.yaml")
}
TEMPLATES = ("tictactoe.yaml", "grid4x4.yaml", "grid5x5.yaml")
SPACING = re.compile(
    r"^\S+: (grid\.pitch_m|storage\.pitch_m|storage\.rows|grid) places (\S+) and (\S+) "
    r"([0-9.]+) mm apart; pawns need ([0-9.]+) mm \(2 × [0-9.]+ mm radius \+ 2 mm margin\)$"
)


def _load(data: dict, source: str = CELL):
    return cell_from_dict(data, source)


def positions(data: dict) -> dict[str, tuple[float, float]]:
    """Every location of a cell dict, cell frame, computed here from the keys alone."""
    g, s = data["grid"], data["storage"]
    n = g["size"]
    out = {}
    for i, j in itertools.product(range(n), range(n)):
        out[f"c{n * i + j + 1}"] = (g["x0_m"] + g["pitch_m"] * i, g["y0_m"] + g["pitch_m"] * j)
    for p in (1, 2):
        row = s["rows"][str(p)]
        for k in range(s["slots"]):
            out[f"s{p},{k + 1}"] = (row["x_m"] + s["pitch_m"] * k, row["y_m"])
    return out


def closest_pair(data: dict) -> tuple[float, str, str]:
    """(distance [m], name, name) of the closest two locations, by plain loops."""
    pos = positions(data)
    return min((math.dist(pos[a], pos[b]), a, b) for a, b in itertools.combinations(list(pos), 2))


def need_m(data: dict) -> float:
    return 2 * data["pawn"]["radius_m"] + PAWN_MARGIN_M


def assert_one_line(err: BaseException) -> str:
    msg = str(err)
    assert msg and msg == msg.strip() and len(msg.splitlines()) == 1, repr(msg)
    return msg


# --------------------------------------------------------------------------- regressions


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            {"storage.pitch_m": 0.015},
            "storage.pitch_m places s1,1 and s1,2 15.0 mm apart; pawns need 22.0 mm "
            "(2 × 10 mm radius + 2 mm margin)",
        ),
        (
            {"grid.pitch_m": 0.015},
            "grid.pitch_m places c1 and c2 15.0 mm apart; pawns need 22.0 mm "
            "(2 × 10 mm radius + 2 mm margin)",
        ),
        (  # 50 mm pawns: the 35 mm storage pitch is the closest pair
            {"pawn.radius_m": 0.05},
            "storage.pitch_m places s1,1 and s1,2 35.0 mm apart; pawns need 102.0 mm "
            "(2 × 50 mm radius + 2 mm margin)",
        ),
        (  # 25 mm pawns: the 35 mm storage pitch again, though the 50 mm grid is fine
            {"pawn.radius_m": 0.025},
            "storage.pitch_m places s1,1 and s1,2 35.0 mm apart; pawns need 52.0 mm "
            "(2 × 25 mm radius + 2 mm margin)",
        ),
        (  # circle c1 exactly on slot s1,1
            {"grid.x0_m": 0.0, "grid.y0_m": 0.0},
            "grid places c1 and s1,1 0.0 mm apart; pawns need 22.0 mm "
            "(2 × 10 mm radius + 2 mm margin)",
        ),
        (  # a circle 4 mm beside a slot
            {"grid.x0_m": 0.074, "grid.y0_m": 0.0},
            "grid places c1 and s1,3 4.0 mm apart; pawns need 22.0 mm "
            "(2 × 10 mm radius + 2 mm margin)",
        ),
        (  # the two storage rows on top of each other
            {"storage.rows.2.y_m": 0.0},
            "storage.rows places s1,1 and s2,1 0.0 mm apart; pawns need 22.0 mm "
            "(2 × 10 mm radius + 2 mm margin)",
        ),
    ],
)
def test_touching_pawns_are_refused(config_dict, change: dict[str, Any], message: str) -> None:
    data = config_dict(CELL)
    for path, value in change.items():
        *parents, last = path.split(".")
        d = data
        for p in parents:
            d = d[p]
        d[last] = value
    with pytest.raises(ConfigError) as info:
        _load(data)
    assert str(info.value) == f"{CELL}: {message}"
    assert info.value.key == message.split(" ")[0]
    assert_one_line(info.value)


@pytest.mark.parametrize("template", TEMPLATES)
def test_bundled_cells_keep_their_pawns_apart(config_dict, template: str) -> None:
    data = config_dict(template)
    dist, a, b = closest_pair(data)
    assert dist >= need_m(data), (a, b, dist)
    cell = _load(data, template)
    require_pawn_spacing(cell)  # no error: the loader already ran it


def test_exactly_the_bound_is_accepted_and_just_below_is_refused(config_dict) -> None:
    """22 mm between 20 mm pawns with a 2 mm margin is enough; 21.9 mm is not."""
    data = config_dict(CELL)
    data["storage"]["pitch_m"] = 0.022
    assert _load(data).storage_pitch_m == 0.022
    data["storage"]["pitch_m"] = 0.0219
    with pytest.raises(ConfigError, match=r"s1,1 and s1,2 21\.9 mm apart; pawns need 22\.0"):
        _load(data)


def test_the_closest_pair_is_named(config_dict) -> None:
    """Storage at 21 mm and the grid at 15 mm: the grid pair (closer) is the one named."""
    data = config_dict(CELL)
    data["storage"]["pitch_m"] = 0.021
    data["grid"]["pitch_m"] = 0.015
    with pytest.raises(ConfigError, match=r"grid\.pitch_m places c1 and c2 15\.0 mm"):
        _load(data)


def test_larger_pawns_are_refused_on_the_default_grid(config_dict) -> None:
    """The default cell takes pawns up to 16.5 mm radius (35 mm pitch − 2 mm margin)."""
    data = config_dict(CELL)
    data["pawn"]["radius_m"] = 0.0165
    _load(data)
    data["pawn"]["radius_m"] = 0.0166
    with pytest.raises(ConfigError, match=r"^tictactoe\.yaml: storage\.pitch_m places s1,1"):
        _load(data)


# --------------------------------------------------------------------------- properties


@st.composite
def generated_cells(draw: st.DrawFn) -> tuple[str, dict]:
    """A bundled cell with other pitches, pawn size, grid offset, base yaw, arm, maybe
    mirrored, and a robot."""
    template = draw(st.sampled_from(TEMPLATES))
    data = load_config_dict(template)
    data["grid"]["pitch_m"] *= draw(st.floats(0.2, 1.6))
    data["storage"]["pitch_m"] *= draw(st.floats(0.2, 1.6))
    data["pawn"]["radius_m"] = draw(st.floats(0.002, 0.03))
    data["grid"]["x0_m"] += draw(st.floats(-0.06, 0.06))
    data["grid"]["y0_m"] += draw(st.floats(-0.06, 0.06))
    data["base"]["yaw_rad"] = draw(
        st.one_of(st.just(data["base"]["yaw_rad"]), st.floats(-math.pi, math.pi))
    )
    data["arm"] = draw(st.sampled_from(["lefty", "righty"]))
    if draw(st.booleans()):
        data = mirrored_cell_config(data)
    return draw(st.sampled_from(sorted(ROBOTS))), data


def _build(robot_name: str, data: dict) -> Workcell:
    return Workcell.build(ROBOTS[robot_name], _load(data, "gen.yaml"))


PROPERTY = settings(
    max_examples=examples(120),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
DEFAULTS = load_config_dict(CELL)


@PROPERTY
@given(generated_cells())
@example(("cobra_s350.yaml", DEFAULTS))
@example(("cobra_s600.yaml", mirrored_cell_config(DEFAULTS)))
def test_generated_cell_is_accepted_whole_or_refused_in_one_line(case) -> None:
    robot_name, data = case
    dist, _, _ = closest_pair(data)
    need = need_m(data)
    try:
        work = _build(robot_name, data)
    except ScaraTrajError as err:
        msg = assert_one_line(err)
        assert isinstance(err, ConfigError | UnreachableError), msg
        match = SPACING.match(msg)
        if dist < need - 1e-9:
            # the only thing wrong with these cells is spacing or reach; spacing comes first
            assert match, msg
            _, a, b, shown, needed = match.groups()
            pos = positions(data)
            assert math.dist(pos[a], pos[b]) == pytest.approx(dist, abs=1e-12)
            assert float(shown) == pytest.approx(dist * 1e3, abs=0.051)
            assert float(needed) == pytest.approx(need * 1e3, abs=0.051)
        else:
            assert isinstance(err, UnreachableError) and not match, msg
            assert re.match(r"^location (c\d+|s[12],\d+) is unreachable: ", msg), msg
        return
    assert dist >= need - 1e-9
    robot = work.robot
    for name, (x, y) in positions(data).items():
        xr, yr = cell_to_robot(work.cell, x, y)
        for q, z in ((work.q_pick[name], work.cell.pick_z_m), (work.q_clear[name], None)):
            assert np.all(q >= robot.limits.position_min - 1e-12), name
            assert np.all(q <= robot.limits.position_max + 1e-12), name
            tip = forward(robot.geometry, q)
            assert tip[0] == pytest.approx(xr, abs=1e-9) and tip[1] == pytest.approx(yr, abs=1e-9)
            if z is not None:
                assert tip[2] == pytest.approx(z, abs=1e-12)


@PROPERTY
@given(generated_cells())
def test_a_mirrored_cell_is_accepted_exactly_when_the_original_is(case) -> None:
    """Both robots' J1 and J2 ranges are symmetric: mirroring a cell (and its arm) cannot
    change whether it loads and reaches, only which location a message names."""
    robot_name, data = case

    def outcome(d: dict) -> type | None:
        try:
            _build(robot_name, d)
        except ScaraTrajError as err:
            assert_one_line(err)
            return type(err)
        return None

    assert outcome(data) == outcome(mirrored_cell_config(data))
