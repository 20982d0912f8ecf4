"""The registry of timing methods (scara_traj.timing.registry) and what reads it: time_leg,
LegCache, time_plan, the CLI's ``--method``, ``bench`` and docs/timing.md; the TimingContext
each LegCache owns; ParameterError for unknown names."""

from __future__ import annotations

import contextlib
import io
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

import scara_traj.timing as timing
from scara_traj.cli import build_parser, main
from scara_traj.cycle import plan_cycle
from scara_traj.errors import ConfigError, InvalidMoveError, ParameterError, ScaraTrajError
from scara_traj.planner import make_leg, station_of
from scara_traj.timing import (
    REGISTRY,
    LegCache,
    TimingContext,
    TimingMethod,
    get_method,
    method_names,
    methods,
    register,
    time_leg,
    time_plan,
    unregister,
)
from scara_traj.timing import toppra_ as toppra_mod
from scara_traj.timing.baseline import time_leg_seed_scurve
from scara_traj.timing.registry import BUILT_IN, methods_table
from scara_traj.validation import limit_set

DOCS = Path(__file__).resolve().parents[2] / "docs"
TOY = "toy-scurve"
TOY_TEXT = "test-only: seed-scurve under another name"


@pytest.fixture(scope="module")
def limits(work):
    return limit_set(work)


@pytest.fixture
def carrying_leg(work):
    return make_leg(
        station_of(work, "s1,1"),
        station_of(work, "c5"),
        src_down=True,
        dst_down=True,
        carrying=True,
    )


def _toy_time_leg(leg, work, limits, context):
    """seed-scurve's timing, labelled with the toy's name."""
    return replace(time_leg_seed_scurve(leg, work, limits, context), method=TOY)


@pytest.fixture
def toy():
    """A method added at run time (one function, one entry) and removed afterwards."""
    entry = register(TimingMethod(TOY, _toy_time_leg, True, "seed-scurve", TOY_TEXT))
    try:
        yield entry
    finally:
        unregister(TOY)
    assert TOY not in REGISTRY


# --------------------------------------------------------------------------- the table


def test_built_in_methods_and_their_families():
    assert method_names() == ("seed", "seed-scurve", "toppra", "ruckig", "ocp", "ocp-jerk")
    assert {m.name: m.baseline for m in methods()} == {
        "seed": "seed",
        "seed-scurve": "seed-scurve",
        "toppra": "seed",
        "ruckig": "seed-scurve",
        "ocp": "seed",
        "ocp-jerk": "seed-scurve",
    }
    assert [m.name for m in methods() if m.is_baseline] == ["seed", "seed-scurve"]
    # Every built-in method keeps its legs on disk: a store hit costs less than validating.
    assert all(m.persist for m in methods())
    for m in methods():
        # A family's baseline is itself a baseline, of the same jerk class.
        base = get_method(m.baseline)
        assert base.is_baseline
        assert base.jerk_limited == m.jerk_limited


def test_the_names_follow_the_registry(toy):
    assert method_names() == (*(m.name for m in BUILT_IN), TOY)
    assert get_method(TOY).jerk_limited is True
    with pytest.raises(TypeError):
        REGISTRY["x"] = toy  # type: ignore[index]
    with pytest.raises(AttributeError):
        timing.METHODS  # noqa: B018  (no module-level views: the registry is the one table)


def test_unknown_method_is_a_parameter_error(work, limits, carrying_leg):
    with pytest.raises(ParameterError) as err:
        get_method("fast")
    assert err.value.name == "timing method" and err.value.value == "fast"
    assert err.value.choices == method_names()
    assert str(err.value) == (
        "timing method must be one of seed, seed-scurve, toppra, ruckig, ocp, ocp-jerk (got 'fast')"
    )
    with pytest.raises(ParameterError, match="timing method"):
        time_leg(carrying_leg, work, "fast", limits)
    with pytest.raises(ParameterError, match="timing method"):
        LegCache(work, "Seed", limits)
    with pytest.raises(ParameterError):
        get_method(["seed"])  # type: ignore[arg-type]


def test_parameter_error_is_its_own_category():
    assert issubclass(ParameterError, ScaraTrajError)
    assert not issubclass(ParameterError, (ConfigError, InvalidMoveError))
    assert not issubclass(InvalidMoveError, ParameterError)
    assert not issubclass(ConfigError, ParameterError)


def test_register_rejects_bad_entries(toy):
    with pytest.raises(ValueError, match="already registered"):
        register(TimingMethod(TOY, _toy_time_leg, True, "seed-scurve", TOY_TEXT))
    with pytest.raises(ValueError, match="baseline 'nope' is not registered"):
        register(TimingMethod("other", _toy_time_leg, True, "nope", TOY_TEXT))
    with pytest.raises(ValueError, match="built in"):
        unregister("toppra")
    with pytest.raises(ParameterError):
        unregister("nope")
    assert "other" not in REGISTRY
    bad = [
        dict(name=""),
        dict(name=" x"),
        dict(function="no_colon"),
        dict(function=42),
        dict(jerk_limited=1),
        dict(baseline=""),
        dict(description="two\nlines"),
        dict(description="  "),
        dict(persist="yes"),
    ]
    good = dict(
        name="x", function="m:f", jerk_limited=False, baseline="seed", description="one line"
    )
    TimingMethod(**good)
    for change in bad:
        with pytest.raises(ValueError):
            TimingMethod(**{**good, **change})


def test_a_baseline_in_use_cannot_be_removed(toy):
    child = TimingMethod("toy-child", _toy_time_leg, True, TOY, TOY_TEXT)
    register(child)
    try:
        with pytest.raises(ValueError, match="baseline of toy-child"):
            unregister(TOY)
    finally:
        unregister("toy-child")


def test_timing_functions_are_imported_on_first_use():
    code = (
        "import sys; from scara_traj.timing import get_method; "
        "m = get_method('toppra'); before = 'toppra' in sys.modules; m.resolve(); "
        "print(before, 'toppra' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "True"]


def test_docs_table_is_the_registry():
    text = (DOCS / "timing.md").read_text(encoding="utf-8")
    assert methods_table() in text
    for m in methods():
        assert f"| `{m.name}` |" in text and m.description in text


# --------------------------------------------------------------------------- one module + one entry


def test_toy_method_through_time_leg_cache_and_plan(work, limits, carrying_leg, toy):
    traj = time_leg(carrying_leg, work, TOY, limits)
    assert traj.method == TOY
    reference = time_leg(carrying_leg, work, "seed-scurve", limits)
    assert traj.duration_s == pytest.approx(reference.duration_s, abs=1e-12)
    cache = LegCache(work, TOY, limits)
    assert cache.timing_method is toy
    assert cache.leg(carrying_leg).duration_s == pytest.approx(traj.duration_s, abs=1e-12)
    plan = plan_cycle(work, (5, 1), cache).game
    cycle = time_plan(plan, work, TOY, limits, cache)
    assert cycle.method == TOY and cycle.jerk_limited
    assert cycle.duration_s == pytest.approx(
        time_plan(plan, work, "seed-scurve", limits).duration_s, abs=1e-9
    )


@pytest.mark.parametrize("command", ["plot", "export", "animate", "sort"])
def test_cli_parser_built_after_registering_accepts_the_toy(command, toy):
    parser = build_parser()
    sub = parser._subparsers._group_actions[0].choices[command]  # type: ignore[union-attr]
    method = next(a for a in sub._actions if "--method" in a.option_strings)
    assert tuple(method.choices) == method_names()
    for m in methods():
        assert f"{m.name}: {m.description}" in method.help
    extra = {"sort": ["--board", "XO......."]}.get(command, ["--moves", "5", "-o", "x.csv"])
    args = parser.parse_args([command, "--method", TOY, *extra])
    assert args.method == TOY


def test_cli_parser_without_the_toy_rejects_it(capsys):
    assert main(["export", "--method", TOY, "--moves", "5", "-o", "x.csv"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert f"invalid choice: '{TOY}'" in err


@pytest.mark.deep
@pytest.mark.slow  # bench times every registered method, the minimum-time ones included
def test_bench_measures_the_toy_against_its_family_baseline(tmp_path, toy):
    path = tmp_path / "b.json"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["bench", "--moves", "5 1 9", "--json", str(path)]) == 0
    doc = json.loads(path.read_text(encoding="utf-8"))
    rows = doc["strategies"]
    assert list(rows) == list(method_names())
    # Not a baseline: the optimal slots and sort, never slower than its baseline's choices.
    assert rows[TOY]["policy"] == rows[TOY]["order"] == "optimal"
    assert rows[TOY]["total_s"] <= rows["seed-scurve"]["total_s"] + 1e-9
    ratio = rows[TOY]["total_s"] / rows["seed-scurve"]["total_s"]
    assert doc["toy_scurve_to_seed_scurve"] == pytest.approx(ratio, rel=1e-12)
    assert doc["ruckig_to_seed_scurve"] == pytest.approx(
        rows["ruckig"]["total_s"] / rows["seed-scurve"]["total_s"], rel=1e-12
    )
    assert f"{TOY} / seed-scurve: {ratio:.3f}" in out.getvalue().splitlines()


def test_cli_turns_a_parameter_error_into_one_line(monkeypatch, capsys, tmp_path):
    import scara_traj.cli.export as export_cli

    def boom(*_args, **_kwargs):
        raise ParameterError("sort order", "best", ("seed", "optimal"))

    monkeypatch.setattr(export_cli, "time_cycle", boom)
    out = tmp_path / "x.csv"
    assert main(["-q", "export", "--moves", "5", "-o", str(out)]) == 2  # (no fill progress)
    err = capsys.readouterr().err.strip()
    assert err == "scara-traj: error: sort order must be one of seed, optimal (got 'best')"
    assert not out.exists()


# --------------------------------------------------------------------------- the context


def test_each_cache_owns_its_context(work, limits, carrying_leg):
    assert not hasattr(toppra_mod, "_DYNAMICS")
    a = LegCache(work, "toppra", limits, store=False)  # timed here, not loaded from a store
    b = LegCache(work, "toppra", limits, store=False)
    assert a.context is not b.context and a.context.robot is work.robot
    a.leg(carrying_leg)
    built = dict(a.context._built)  # toppra's constraints for these limits, while carrying
    assert len(built) == 1
    assert b.context._built == {}
    # Reused, not rebuilt: another leg of the same cache gets the same constraints.
    a.leg(
        make_leg(
            station_of(work, "s1,2"),
            station_of(work, "c1"),
            src_down=True,
            dst_down=True,
            carrying=True,
        )
    )
    assert a.context._built.keys() == built.keys()
    assert all(a.context._built[k][1] is v[1] for k, v in built.items())


def test_context_serves_one_robot(work, robot600):
    ctx = TimingContext(work.robot)
    dyn = ctx.dynamics(work.robot, 0.5)
    assert ctx.dynamics(work.robot, 0.5) is dyn and dyn.payload_kg == 0.5
    assert ctx.dynamics(work.robot, 0.0) is not dyn
    with pytest.raises(ValueError, match="serves robot"):
        ctx.dynamics(robot600, 0.5)


def test_time_leg_fills_a_given_context(work, limits, carrying_leg):
    ctx = TimingContext(work.robot)
    traj = time_leg(carrying_leg, work, "toppra", limits, ctx)
    assert len(ctx._built) == 1  # toppra's constraints, built in the given context
    again = time_leg(carrying_leg, work, "toppra", limits)
    assert traj.duration_s == pytest.approx(again.duration_s, abs=1e-12)
