"""Cell locations, frames and reachability (docs/models.md)."""

from __future__ import annotations

import copy
import math
from dataclasses import replace

import numpy as np
import pytest
from hyp import examples
from hypothesis import given, settings
from hypothesis import strategies as st

from scara_traj.cell import TOOL_J4_RAD, Workcell, cell_to_robot, location_table, robot_to_cell
from scara_traj.config.cell import (
    build_locations,
    circle_name,
    parse_circle_name,
    parse_slot_name,
    slot_name,
)
from scara_traj.errors import ConfigError, InvalidMoveError, ScaraTrajError, UnreachableError
from scara_traj.kinematics import forward

X0 = 0.020
ORDER = [f"c{n}" for n in range(1, 10)] + [f"s{p},{k}" for p in (1, 2) for k in range(1, 6)]


def all_q(work: Workcell) -> np.ndarray:
    return np.array(
        [work.q_pick[n] for n in work.locations] + [work.q_clear[n] for n in work.locations]
    )


# --------------------------------------------------------------------------- numbering


def test_names():
    assert circle_name(5) == "c5"
    assert slot_name(2, 3) == "s2,3"


def test_build_order(cell, work):
    assert [loc.name for loc in build_locations(cell)] == ORDER
    assert list(work.locations) == ORDER
    assert list(work.q_pick) == ORDER and list(work.q_clear) == ORDER


@pytest.mark.parametrize(
    ("name", "xy"),
    [
        ("c1", (X0, 0.0735)),
        ("c2", (X0, 0.1235)),
        ("c3", (X0, 0.1735)),
        ("c4", (X0 + 0.05, 0.0735)),
        ("c5", (X0 + 0.05, 0.1235)),
        ("c7", (X0 + 0.1, 0.0735)),
        ("c9", (X0 + 0.1, 0.1735)),
        ("s1,1", (0.0, 0.0)),
        ("s1,5", (0.14, 0.0)),
        ("s2,1", (0.0, 0.247)),
        ("s2,5", (0.14, 0.247)),
    ],
)
def test_report_numbering(work, name, xy):
    loc = work.location(name)
    assert (loc.x_m, loc.y_m) == pytest.approx(xy, abs=1e-12)


def test_every_circle_follows_table1(work):
    """c(3(i−1)+j) at (x0 + 0.05(i−1), 0.0735 + 0.05(j−1))."""
    for i in range(1, 4):
        for j in range(1, 4):
            n = 3 * (i - 1) + j
            loc = work.location(f"c{n}")
            assert loc.kind == "circle" and loc.index == n and loc.player == 0
            assert loc.x_m == pytest.approx(X0 + 0.05 * (i - 1), abs=1e-12)
            assert loc.y_m == pytest.approx(0.0735 + 0.05 * (j - 1), abs=1e-12)


def test_every_slot_follows_spec(work):
    for p, y in ((1, 0.0), (2, 0.247)):
        slots = work.slots(p)
        assert [s.name for s in slots] == [f"s{p},{k}" for k in range(1, 6)]
        for k, s in enumerate(slots, start=1):
            assert s.kind == "slot" and s.index == k and s.player == p
            assert (s.x_m, s.y_m) == pytest.approx((0.035 * (k - 1), y), abs=1e-12)


def test_circles_in_number_order(work):
    assert [c.name for c in work.circles()] == [f"c{n}" for n in range(1, 10)]
    assert [c.index for c in work.circles()] == list(range(1, 10))


def test_grid_size_follows_the_config(cell):
    big = replace(cell, grid_size=4, slots_per_player=8)
    names = [loc.name for loc in build_locations(big)]
    assert names[:16] == [f"c{n}" for n in range(1, 17)]
    assert len(names) == 16 + 16
    c8 = next(loc for loc in build_locations(big) if loc.name == "c8")  # row 2, column 4
    assert (c8.x_m, c8.y_m) == pytest.approx((X0 + 0.05, 0.0735 + 0.15))


# --------------------------------------------------------------------------- reachability


def test_every_location_reachable_in_radius_band(work):
    radii = {n: math.hypot(*work.robot_xy(n)) for n in work.locations}
    assert all(0.185 - 1e-9 <= r <= 0.3291 for r in radii.values()), radii
    assert min(radii.values()) == pytest.approx(0.185, abs=1e-9)  # c2
    assert max(radii.values()) == pytest.approx(0.329, abs=1e-3)  # s1,5 and s2,5
    rows = location_table(work)
    assert [row.name for row in rows] == ORDER
    for row in rows:
        assert row.radius_m == pytest.approx(radii[row.name], abs=1e-15)
        assert np.all(row.margin >= 0)
        np.testing.assert_array_equal(row.q_pick, work.q_pick[row.name])


def test_joint_values_put_the_tool_on_the_location(work, cell):
    for name in work.locations:
        xr, yr = work.robot_xy(name)
        for q, z in ((work.q_pick[name], cell.pick_z_m), (work.q_clear[name], cell.clear_z_m)):
            np.testing.assert_allclose(forward(work.robot.geometry, q)[:3], [xr, yr, z], atol=1e-12)
            assert q[3] == TOOL_J4_RAD
            assert np.all(q >= work.robot.limits.position_min)
            assert np.all(q <= work.robot.limits.position_max)


def test_lefty_joint_spans_match_spec(work):
    q = np.degrees(all_q(work))
    assert np.all(q[:, 1] > 0)  # lefty: J2 > 0
    assert q[:, 0].min() == pytest.approx(-119, abs=1.5)
    assert q[:, 0].max() == pytest.approx(-5, abs=1.5)
    assert q[:, 1].min() == pytest.approx(42, abs=1.5)
    assert q[:, 1].max() == pytest.approx(125, abs=1.5)


def test_righty_reaches_every_location(robot, cell, work):
    righty = Workcell.build(robot, replace(cell, arm="righty"))
    assert list(righty.locations) == ORDER
    q = all_q(righty)
    assert np.all(q[:, 1] < 0)
    # mirror image of lefty: J2 negated, same tool positions
    np.testing.assert_allclose(q[:, 1], -all_q(work)[:, 1], atol=1e-12)
    for name in ORDER:
        np.testing.assert_allclose(
            forward(robot.geometry, righty.q_pick[name])[:2], righty.robot_xy(name), atol=1e-12
        )


def test_clearance_pose_is_above_pick_pose(work, cell):
    assert cell.clearance_m == 0.020
    for name in work.locations:
        qp, qc = work.q_pick[name], work.q_clear[name]
        assert qp[2] - qc[2] == pytest.approx(0.020, abs=1e-12)  # J3 positive down
        np.testing.assert_array_equal(qp[[0, 1, 3]], qc[[0, 1, 3]])
        assert qp[2] == pytest.approx(work.robot.geometry.h2_m - cell.pawn_height_m, abs=1e-12)


def test_start_pose(work):
    np.testing.assert_array_equal(work.q_start, work.q_clear["c5"])


def test_joint_tables_read_only(work):
    with pytest.raises(ValueError):
        work.q_pick["c1"][0] = 0.0
    with pytest.raises(ValueError):
        work.q_clear["s2,5"][2] = 0.0
    with pytest.raises(TypeError):
        work.q_pick["c1"] = np.zeros(4)  # type: ignore[index]
    with pytest.raises(TypeError):
        work.locations["zz"] = work.location("c1")  # type: ignore[index]


def test_base_far_away_names_first_location(robot, cell):
    far = replace(cell, base_x_m=-1.165)
    with pytest.raises(
        UnreachableError,
        match=r"^location c1 is unreachable: .*out of the arm's "
        r"reach by",
    ) as info:
        Workcell.build(robot, far)
    assert info.value.location == "c1"


def test_joint_range_failure_names_first_location_in_build_order(robot, cell, work):
    """Narrow J1 so that only some locations fall outside: the first in build order is named."""
    bound = -0.7  # J1 <= -40°: c9 (-37.7°) and the far end of storage row 2 fall out
    expected = next(n for n in ORDER if work.q_pick[n][0] > bound or work.q_clear[n][0] > bound)
    assert expected == "c9"
    pmax = robot.limits.position_max.copy()
    pmax[0] = bound
    narrow = replace(robot, limits=replace(robot.limits, position_max=pmax))
    with pytest.raises(
        UnreachableError,
        match=r"^location c9 is unreachable: J1 = -0\.6\d+ is "
        r"above its range",
    ) as e:
        Workcell.build(narrow, cell)
    assert e.value.location == expected
    # a J3 stroke too short for the pick height fails at the very first location
    pmax = robot.limits.position_max.copy()
    pmax[2] = 0.15  # pick needs J3 = h2 − 0.008 = 0.172
    short = replace(robot, limits=replace(robot.limits, position_max=pmax))
    with pytest.raises(
        UnreachableError,
        match=r"^location c1 is unreachable: J3 = 0\.1720 is "
        r"above its range by 0\.0220",
    ):
        Workcell.build(short, cell)


@pytest.mark.parametrize("arm", ["lefty", "righty"])
def test_cobra_s600_in_this_cell(robot600, cell, arm):
    """Whatever the s600 does here, it builds or names a location; nothing else escapes."""
    try:
        w = Workcell.build(robot600, replace(cell, arm=arm))
    except UnreachableError as err:
        assert err.location in ORDER
        assert str(err).startswith(f"location {err.location} is unreachable: ")
        return
    assert list(w.locations) == ORDER
    for name in ORDER:
        np.testing.assert_allclose(
            forward(robot600.geometry, w.q_pick[name])[:3],
            [*w.robot_xy(name), cell.pick_z_m],
            atol=1e-12,
        )
        assert np.all(w.q_pick[name] >= robot600.limits.position_min)
        assert np.all(w.q_pick[name] <= robot600.limits.position_max)


@pytest.mark.parametrize("start", ["c10", "c0", "s3,1", "s1,6", "C5", "home"])
def test_unknown_start(robot, cell, start):
    with pytest.raises(
        ConfigError,
        match=rf"^tictactoe\.yaml: start must name a circle or slot "
        rf"\(got '{start}'\)",
    ) as info:
        Workcell.build(robot, replace(cell, start=start))
    assert info.value.key == "start"


def test_unknown_start_checked_before_reachability(robot, cell):
    with pytest.raises(ConfigError, match="start"):
        Workcell.build(robot, replace(cell, start="nowhere", base_x_m=-1.165))


@pytest.mark.parametrize("start", ["s1,1", "c9", "s2,5"])
def test_other_start_locations(robot, cell, start):
    w = Workcell.build(robot, replace(cell, start=start))
    np.testing.assert_array_equal(w.q_start, w.q_clear[start])


@pytest.mark.parametrize("name", ["c12", "c0", "s1,6", "s3,1", "", "c 5"])
def test_unknown_location(work, name):
    with pytest.raises(InvalidMoveError, match=f"unknown location {name!r} in cell tictactoe"):
        work.location(name)
    with pytest.raises(InvalidMoveError):
        work.robot_xy(name)
    assert issubclass(InvalidMoveError, ScaraTrajError)


# --------------------------------------------------------------------------- frames


def test_cell_to_robot_default(cell, work):
    assert cell_to_robot(cell, -0.165, 0.1235) == pytest.approx((0.0, 0.0), abs=1e-15)
    assert work.robot_xy("c2") == pytest.approx((0.185, 0.0), abs=1e-12)
    assert work.robot_xy("s1,1") == pytest.approx((0.165, -0.1235), abs=1e-12)


def test_cell_to_robot_hand_computed_yaw(cell):
    # robot x axis along cell +y: a point 1 m along cell +y from the base is at robot (1, 0)
    c = replace(cell, base_x_m=0.0, base_y_m=0.0, base_yaw_rad=math.pi / 2)
    assert cell_to_robot(c, 0.0, 1.0) == pytest.approx((1.0, 0.0), abs=1e-15)
    assert cell_to_robot(c, 1.0, 0.0) == pytest.approx((0.0, -1.0), abs=1e-15)
    assert robot_to_cell(c, 1.0, 0.0) == pytest.approx((0.0, 1.0), abs=1e-15)


@settings(max_examples=examples(200), deadline=None)
@given(
    x=st.floats(-1, 1),
    y=st.floats(-1, 1),
    yaw=st.floats(-2 * math.pi, 2 * math.pi),
    bx=st.floats(-1, 1),
    by=st.floats(-1, 1),
)
def test_frame_round_trip(cell, x, y, yaw, bx, by):
    c = replace(cell, base_x_m=bx, base_y_m=by, base_yaw_rad=yaw)
    xr, yr = cell_to_robot(c, x, y)
    # a rigid transform: the distance to the base is preserved
    assert math.hypot(xr, yr) == pytest.approx(math.hypot(x - bx, y - by), abs=1e-12)
    back = robot_to_cell(c, xr, yr)
    assert back == pytest.approx((x, y), abs=1e-12)
    xc, yc = robot_to_cell(c, x, y)
    assert cell_to_robot(c, xc, yc) == pytest.approx((x, y), abs=1e-12)


def test_robot_to_cell_broadcasts(cell):
    c = replace(cell, base_yaw_rad=0.6)
    xr = np.linspace(-0.3, 0.3, 7)
    yr = np.linspace(0.1, 0.2, 7)
    xc, yc = robot_to_cell(c, xr, yr)
    assert xc.shape == yc.shape == (7,)
    for i in range(7):
        assert cell_to_robot(c, xc[i], yc[i]) == pytest.approx((xr[i], yr[i]), abs=1e-12)


def test_yawed_base_keeps_radii_and_rotates_j1(robot, cell, work):
    """Rotating the cell about the base by yaw leaves every radius; J1 shifts by −yaw."""
    yaw = 0.3
    w = Workcell.build(robot, replace(cell, base_yaw_rad=yaw))
    for name in ORDER:
        assert math.hypot(*w.robot_xy(name)) == pytest.approx(
            math.hypot(*work.robot_xy(name)), abs=1e-12
        )
        assert w.q_pick[name][0] == pytest.approx(work.q_pick[name][0] - yaw, abs=1e-12)
        assert w.q_pick[name][1] == pytest.approx(work.q_pick[name][1], abs=1e-12)


def test_location_names_parse_back():
    for n in range(1, 26):
        assert parse_circle_name(circle_name(n)) == n
    for p in (1, 2):
        for k in range(1, 14):
            assert parse_slot_name(slot_name(p, k)) == (p, k)
    assert parse_circle_name("c9", 9) == 9 and parse_circle_name("c10", 9) == 0
    assert parse_slot_name("s2,5", 5) == (2, 5) and parse_slot_name("s2,6", 5) == (0, 0)
    for bad in ("c0", "c", "c1x", " c1", "s1,1", "start", "c²", 5, None):
        assert parse_circle_name(bad) == 0, bad
    for bad in ("s3,1", "s0,1", "s1,0", "s1", "s1,2,3", "c5", "s1, 2", "s١,1", 3, None):
        assert parse_slot_name(bad) == (0, 0), bad
    names = ["s2,1", "s1,10", "s1,2"]
    assert sorted(names, key=parse_slot_name) == ["s1,2", "s1,10", "s2,1"]


def test_mirrored_cell_config_mirrors_every_location_and_negates_j1_j2(config_dict, robot):
    """The mirror of a cell (y → −y, base yaw negated, the other arm) has a location at the
    mirrored robot-frame point of every location (a grid row reads the other way round:
    c1's mirror is c3), with J1 and J2 of opposite sign, J3 and J4 the same."""
    from scara_traj.cell import Workcell, mirrored_cell_config
    from scara_traj.config import cell_from_dict

    data = config_dict("tictactoe.yaml")
    data["base"]["yaw_rad"] = 0.3
    work = Workcell.build(robot, cell_from_dict(data))
    mirror = Workcell.build(robot, cell_from_dict(mirrored_cell_config(data)))
    assert data["base"]["yaw_rad"] == 0.3  # the input is left alone
    assert mirror.cell.arm != work.cell.arm
    points = {name: mirror.robot_xy(name) for name in mirror.locations}
    for name in work.locations:
        x, y = work.robot_xy(name)
        twin = min(points, key=lambda n: math.hypot(points[n][0] - x, points[n][1] + y))
        assert points[twin] == pytest.approx((x, -y), abs=1e-12)
        assert twin[0] == name[0]  # a circle's mirror is a circle, a slot's a slot
        q, qm = work.q_pick[name], mirror.q_pick[twin]
        np.testing.assert_allclose(qm, [-q[0], -q[1], q[2], q[3]], atol=1e-9)


def test_cell_to_dict_reads_back_equal(cell, config_dict) -> None:
    """The bundled cell and a slot-by-slot variant come back equal from their mappings."""
    from scara_traj.cell_variants import CellVariant
    from scara_traj.config import Cell

    assert Cell.from_dict(cell.to_dict()) == cell
    data = CellVariant(yaw_rad=0.26, mirror="reversed slots").apply(config_dict("tictactoe.yaml"))
    odd = Cell.from_dict(data, "odd.yaml")
    back = Cell.from_dict(odd.to_dict())  # lengths rounded to 1e-9 m
    assert odd.storage_xy and back.to_dict() == odd.to_dict()
    assert np.allclose(back.storage_xy, odd.storage_xy, rtol=0, atol=1e-9)


@pytest.mark.parametrize("how", ["none", "mirror", "swap rows", "reversed slots", "negative pitch"])
def test_cell_variants_change_only_what_they_say(config_dict, how) -> None:
    from scara_traj.cell_variants import CellVariant

    template = config_dict("tictactoe.yaml")
    before = copy.deepcopy(template)
    out = CellVariant(grid_pitch_m=0.05, grid_offset_m=(0.01, -0.02), mirror=how).apply(template)
    assert template == before  # the template is not changed
    assert abs(out["grid"]["pitch_m"]) == 0.05
    assert out["grid"]["x0_m"] == pytest.approx(before["grid"]["x0_m"] + 0.01)
    assert (out["arm"] != before["arm"]) == (how == "mirror")
    with pytest.raises(ValueError, match="mirror must be one of"):
        CellVariant(mirror="sideways").apply(template)


def test_raising_the_base_yaw_turns_the_cell_clockwise_about_j1(config_dict) -> None:
    """docs/models.md, "Turning the board": +θ on ``base.yaw_rad`` turns every location, as the
    robot sees it, by θ clockwise about J1 (the pivot is the robot, distances stay)."""
    from scara_traj.cell import cell_to_robot
    from scara_traj.cell_variants import CellVariant
    from scara_traj.config import Cell
    from scara_traj.config.cell import build_locations

    data = config_dict("tictactoe.yaml")
    theta = math.radians(15)
    base = Cell.from_dict(data)
    turned = Cell.from_dict(CellVariant(yaw_rad=data["base"]["yaw_rad"] + theta).apply(data))
    for loc in build_locations(base):
        x0, y0 = cell_to_robot(base, loc.x_m, loc.y_m)
        x1, y1 = cell_to_robot(turned, loc.x_m, loc.y_m)
        assert math.hypot(x1, y1) == pytest.approx(math.hypot(x0, y0), abs=1e-12)
        turn = math.remainder(math.atan2(y1, x1) - math.atan2(y0, x0), 2 * math.pi)
        assert turn == pytest.approx(-theta, abs=1e-12), loc.name


def test_info_shows_the_yaw(cli, tmp_path) -> None:
    cell = tmp_path / "turned.yaml"
    assert cli("config", "write", "tictactoe", "-o", cell).code == 0
    cell.write_text(cell.read_text().replace("yaw_rad: 0.0}", "yaw_rad: 0.2617993877991494}"))
    code, out, err = cli("info", "--cell", cell)
    assert code == 0, err
    assert "arm lefty" in out and "yaw 15.00 deg" in out
    code, out, _ = cli("info", "--cell", cell, "--json", "-")
    import json

    assert json.loads(out)["cell"]["base_yaw_rad"] == pytest.approx(math.radians(15))
