"""The layout search: the optimised cell loads, reaches, keeps its pawns apart and plays a
valid game; the parameterisations and constraints; bad requests are one-line errors."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import yaml
from independent import assert_valid

from scara_traj import Workcell, load_cell, load_robot
from scara_traj.config import cell_from_dict
from scara_traj.config.cell import PAWN_MARGIN_M, build_locations
from scara_traj.cycle import time_cycle
from scara_traj.data import bundled_path
from scara_traj.errors import ParameterError
from scara_traj.executor import SerialExecutor
from scara_traj.layout import (
    ARRANGEMENTS,
    LayoutError,
    LayoutSpec,
    Table,
    build_space,
    cell_yaml,
    layout_cell,
    layout_of,
    optimise_layout,
    reach_table,
    violation,
)
from scara_traj.layout.objective import game_cycles, game_matrix, seed_sorts_estimate
from scara_traj.timing import LegCache
from scara_traj.validation import limit_set

ROBOT = load_robot(bundled_path("cobra_s350.yaml"))
CELL = load_cell(bundled_path("tictactoe.yaml"))


def _min_distance(cell) -> float:
    xy = np.array([(loc.x_m, loc.y_m) for loc in build_locations(cell)])
    return min(math.dist(a, b) for a, b in itertools.combinations(xy, 2))


def _reload(cell):
    return cell_from_dict(yaml.safe_load(cell_yaml(cell)), "opt.yaml")


@pytest.mark.parametrize("storage", ARRANGEMENTS)
def test_the_seed_decodes_to_the_same_board_and_a_loadable_cell(storage):
    spec = LayoutSpec(storage, reach_table(ROBOT, CELL))
    space = build_space(CELL, spec)
    lay = space.decode(space.seed)
    seed = layout_of(CELL)
    assert (lay.board_x_m, lay.board_y_m, lay.board_yaw_rad) == pytest.approx(
        (seed.board_x_m, seed.board_y_m, seed.board_yaw_rad)
    )
    if storage in ("rows", "free"):  # the report's rows are representable exactly
        assert np.allclose(lay.slots, seed.slots)
        assert violation(ROBOT, CELL, spec, lay).feasible
        back = _reload(layout_cell(CELL, lay))
        # The same cell in the board frame: same distances from the robot base.
        w0, w1 = Workcell.build(ROBOT, CELL), Workcell.build(ROBOT, back)
        for name in w0.locations:
            assert np.hypot(*w1.robot_xy(name)) == pytest.approx(np.hypot(*w0.robot_xy(name)))
            assert np.allclose(w1.q_pick[name], w0.q_pick[name], atol=1e-9)


def test_yawing_the_board_keeps_the_robot_frame_geometry():
    spec = LayoutSpec("rows", reach_table(ROBOT, CELL))
    space = build_space(CELL, spec)
    x = space.seed.copy()
    x[2] = 0.05  # board yaw [rad]
    lay = space.decode(x)
    cell = _reload(layout_cell(CELL, lay))
    work = Workcell.build(ROBOT, cell)
    # c1 seen from the base: the table-frame point rotated by the base yaw (0 here).
    from scara_traj.layout.space import circles_xy

    c1 = circles_xy(CELL, lay)[0]
    assert work.robot_xy("c1") == pytest.approx((c1[0] - CELL.base_x_m, c1[1] - CELL.base_y_m))


def test_constraints_catch_each_fault():
    spec = LayoutSpec("free", reach_table(ROBOT, CELL))
    space = build_space(CELL, spec)
    lay = space.decode(space.seed)
    slots = list(lay.slots)
    slots[1] = (slots[0][0] + 0.015, slots[0][1])  # two pawns 15 mm apart
    from dataclasses import replace

    v = violation(ROBOT, CELL, spec, replace(lay, slots=tuple(slots)))
    assert not v.feasible and "s1,1 and s1,2" in v.reason
    slots = list(lay.slots)
    slots[0] = (lay.board_x_m, lay.board_y_m - 0.07)  # inside the board's square
    assert "on the board" in violation(ROBOT, CELL, spec, replace(lay, slots=tuple(slots))).reason
    far = replace(lay, board_x_m=lay.board_x_m + 0.3)
    assert "reach" in violation(ROBOT, CELL, spec, far).reason
    small = LayoutSpec("free", Table(-0.1, -0.1, 0.1, 0.3))
    assert "table" in violation(ROBOT, CELL, small, lay).reason


@pytest.mark.deep
@pytest.mark.slow
def test_the_search_estimate_of_the_sort_matches_the_exact_report_order():
    from scara_traj.game import Board
    from scara_traj.layout.objective import terminal_board_texts
    from scara_traj.sequencing import move_times, seed_sort_time

    work = Workcell.build(ROBOT, CELL)
    cache = LegCache(work, "seed", limit_set(work, 1.0))
    m = game_matrix(work, cache)
    est = seed_sorts_estimate(m)
    slots = [f"s{p},{k}" for p in (1, 2) for k in range(1, 6)]
    times = move_times(cache, CELL.start, range(1, 10), slots)
    boards = terminal_board_texts(5)
    for i in (0, 321, 957):
        exact = seed_sort_time(work, Board.parse(boards[i]), times)
        assert est[i] == pytest.approx(exact, rel=1e-3)
    # The game part equals bench --all-games's optimal-slot distribution.
    from scara_traj.bench_games import optimal_slot_distribution

    assert game_cycles(m).mean() == pytest.approx(optimal_slot_distribution(work, cache)["mean_s"])


@pytest.mark.deep
@pytest.mark.slow
def test_an_optimised_cell_loads_reaches_and_plays_a_valid_game(tmp_path):
    spec = LayoutSpec("rows", reach_table(ROBOT, CELL))
    with SerialExecutor() as ex:
        res = optimise_layout(
            ROBOT, CELL, spec, "seed", evaluations=20, seed=3, executor=ex, exact=False
        )
    assert res.evaluations == 20  # two generations of 10 (the seed evaluated besides)
    path = tmp_path / "cell_opt.yaml"
    path.write_text(cell_yaml(res.cell))
    cell = load_cell(path)  # the loader's own spacing check passes
    work = Workcell.build(ROBOT, cell)  # every location reachable
    assert _min_distance(cell) >= 2 * cell.pawn_radius_m + max(spec.gap_m, PAWN_MARGIN_M) - 1e-9
    m = spec.joint_margin_rad
    lim = ROBOT.limits
    for q in work.q_pick.values():
        assert lim.position_min[0] + m <= q[0] <= lim.position_max[0] - m
        assert m <= abs(q[1]) and q[1] <= lim.position_max[1] - m
    assert res.after.mean_s <= res.before.mean_s + 1e-9
    limits = limit_set(work, 1.0)
    timed = time_cycle(work, [5, 1, 9, 3, 7], "toppra", limits, "optimal", "optimal")
    assert_valid(timed.part("both"), work, limits)
    assert timed.sort is not None and len(timed.plan.sort_jobs) == 5


def _stub_search(monkeypatch) -> list[tuple[float, ...]]:
    """Cheap stand-ins for the leg timing of every evaluation and of the figures (what is
    tested is the counting); returns the list of the vectors evaluated, in order."""
    from scara_traj.layout import optimise
    from scara_traj.layout.evaluate import Evaluation, Figures

    fig = Figures(10.0, 11.0, 5.0, 5.0, 0.6, 0.25, 0.1, 0.25, False)
    seen: list[tuple[float, ...]] = []

    def evaluate(x: tuple[float, ...]) -> Evaluation:
        seen.append(x)
        return Evaluation(10.0 + 1e-3 * float(np.sum(np.square(x))), True, "", fig)

    monkeypatch.setattr(optimise, "evaluate_vector", evaluate)
    monkeypatch.setattr(optimise, "init_search", lambda *args: None)
    monkeypatch.setattr(optimise, "estimate_figures", lambda *args, **kw: fig)
    monkeypatch.setattr(optimise, "exact_figures", lambda cells, *args, **kw: [fig] * len(cells))
    return seen


@pytest.mark.parametrize(("budget", "generations"), [(10, 1), (13, 2), (20, 2)])
def test_the_evaluations_reported_are_the_budget(monkeypatch, budget, generations):
    """``--evaluations N`` evaluates N candidates and says N (it said N + 1: the input cell's
    evaluation was counted); the input cell is evaluated once besides, with the first
    generation; a budget that is not whole generations cuts the last one."""
    seen = _stub_search(monkeypatch)
    spec = LayoutSpec("rows", reach_table(ROBOT, CELL))
    calls: list[tuple[int, int]] = []
    with SerialExecutor() as ex:
        res = optimise_layout(
            ROBOT,
            CELL,
            spec,
            "seed",
            evaluations=budget,
            executor=ex,
            exact=False,
            progress=lambda done, total, best: calls.append((done, total)),
        )
    assert res.evaluations == budget and res.generations == generations
    assert calls[0] == (10, budget) and calls[-1] == (budget, budget) and len(calls) == generations
    assert len(seen) == budget + 1  # the candidates, and the input cell's layout
    np.testing.assert_array_equal(seen[10], build_space(CELL, spec).seed)


def test_the_cli_reports_the_evaluations_asked_for(monkeypatch, cli, tmp_path):
    import json

    _stub_search(monkeypatch)
    doc = tmp_path / "layout.json"
    args = ["layout", "--method", "seed", "--evaluations", "10", "--workers", "1"]
    code, out, err = cli(*args, "--json", str(doc))
    assert code == 0
    assert "cobra_s350: 10 evaluations (1 generations) and the input cell's, " in out
    assert "layout cobra_s350: 10/10 evaluations" in err
    assert json.loads(doc.read_text())["evaluations"] == 10


@pytest.mark.slow
def test_bad_requests_are_one_line_exit_2(cli):
    cases = [
        (["--table", "0.2,0,0.1,0.3"], "empty"),
        (["--table", "0,0,0.1,0.1"], "cannot fit"),
        (["--table", "a,b"], "XMIN,YMIN,XMAX,YMAX"),
        (["--storage", "spiral"], "storage"),
        (["--scheduler", "tcp://127.0.0.1:9"], "127.0.0.1:9"),
    ]
    for extra, text in cases:
        if extra[0] == "--scheduler":
            pytest.importorskip("distributed")
        code, _, err = cli("layout", "--evaluations", "10", *extra)
        assert code == 2, extra
        assert err.count("\n") == 1 and text in err, err


@pytest.mark.deep
@pytest.mark.slow
def test_the_latency_objective_writes_a_cell_no_slower_to_answer(tmp_path, cli):
    import json

    from scara_traj.layout.evaluate import EXACT_LEVELS, latency_of
    from scara_traj.layout.objective import build_cache

    out, doc = tmp_path / "cell_lat.yaml", tmp_path / "lat.json"
    args = ["layout", "--objective", "latency", "--method", "seed", "--evaluations", "10"]
    assert cli(*args, "--workers", "2", "-o", str(out), "--json", str(doc)).code == 0
    res = json.loads(doc.read_text())
    before, after = res["before"], res["after"]
    assert res["objective"] == "latency"
    # Seeded with the input layout and keeping the best: never slower than the start.
    assert after["latency_mean_s"] <= before["latency_mean_s"]
    assert after["latency_worst_s"] > after["latency_mean_s"] > 0
    assert res["gain_pct"] == pytest.approx(
        100 * (1 - after["latency_mean_s"] / before["latency_mean_s"])
    )
    # The written cell is the one measured: its latency, recomputed here, is the figure.
    cache = build_cache(ROBOT, load_cell(out), "seed", 1.0, None)
    mean_s, worst_s = latency_of(cache, EXACT_LEVELS)
    assert (mean_s, worst_s) == pytest.approx(
        (after["latency_mean_s"], after["latency_worst_s"]), abs=1e-9
    )


def test_library_refusals():
    from scara_traj.layout import Figures

    with pytest.raises(ValueError, match="latency"):  # a cycle figure carries no latency
        Figures(10.0, 12.0, 5.0, 5.0, 0.6, 0.25, 0.1, 0.25, True).value("latency")
    with pytest.raises(ParameterError, match="storage arrangement"):
        LayoutSpec("spiral", reach_table(ROBOT, CELL))
    with pytest.raises(LayoutError, match="empty"):
        Table(0, 0, 0, 1)
    with pytest.raises(LayoutError, match="cannot fit"):
        build_space(CELL, LayoutSpec("rows", Table(0, 0, 0.12, 1)))


def _stub_objective(monkeypatch, after_worse: bool = False) -> np.ndarray:
    """A search on a synthetic objective (distance of the board's first circle to a target
    point of the table, in seconds) with figures that follow it: real CMA-ES, decoding and
    cell building, no leg timing. Returns the target. ``after_worse``: the figures rank the
    found cell worse than the input (the search's estimate misled)."""
    from scara_traj.cell import cell_to_robot
    from scara_traj.layout import optimise
    from scara_traj.layout.evaluate import Evaluation, Figures
    from scara_traj.layout.space import layout_cell

    spec = LayoutSpec("rows", reach_table(ROBOT, CELL))
    space = build_space(CELL, spec)

    def c1(cell) -> np.ndarray:  # the first circle in the robot frame [m]
        loc = next(loc for loc in build_locations(cell) if loc.name == "c1")
        return np.array(cell_to_robot(cell, loc.x_m, loc.y_m))

    target = c1(CELL) + np.array([0.03, -0.02])

    def score(cell) -> float:
        return 10.0 + float(np.hypot(*(c1(cell) - target)))

    def fig(value: float) -> Figures:
        return Figures(value, value + 1, value / 2, value / 2, 0.6, 0.25, 0.1, 0.25, False)

    def evaluate(x: tuple[float, ...]) -> Evaluation:
        s = score(layout_cell(CELL, space.decode(np.asarray(x))))
        return Evaluation(s, True, "", fig(s))

    def estimate(robot, cell, *args, **kw) -> Figures:
        s = score(cell)
        return fig(s + (1.0 if after_worse and cell is not CELL else 0.0))

    monkeypatch.setattr(optimise, "evaluate_vector", evaluate)
    monkeypatch.setattr(optimise, "init_search", lambda *args: None)
    monkeypatch.setattr(optimise, "estimate_figures", estimate)
    return target


def _optimise_stubbed(generations: int = 3):
    spec = LayoutSpec("rows", reach_table(ROBOT, CELL))
    popsize = 4 + int(3 * np.log(len(build_space(CELL, spec).seed)))
    with SerialExecutor() as ex:
        return optimise_layout(
            ROBOT, CELL, spec, "seed", evaluations=generations * popsize, executor=ex, exact=False
        )


def test_the_layout_improves_on_the_input_cell_where_it_can(monkeypatch):
    """A search that finds a better layout returns it (not the input cell) with its figures."""
    _stub_objective(monkeypatch)
    res = _optimise_stubbed()
    assert res.after.mean_s < res.before.mean_s - 1e-4, (res.before.mean_s, res.after.mean_s)
    assert res.cell != CELL and res.layout != res.seed_layout
    assert res.search_best_s == pytest.approx(res.after.mean_s)


def test_a_cell_ranked_worse_than_the_input_is_not_returned(monkeypatch):
    """When the figures rank the found cell worse than the input, the input cell comes back."""
    _stub_objective(monkeypatch, after_worse=True)
    res = _optimise_stubbed()
    assert res.cell == CELL and res.layout == res.seed_layout
    assert res.after == res.before
