"""The benchmark report generator runs end to end in its smoke mode; the report is rendered
from plain data alone."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"
SECTIONS = (
    "# Benchmarks",
    "## (a) Move times against the minimum-time bound",
    "## (b) Reference game and sort per strategy",
    "## (c) Distributions: every game, every terminal board",
    "## (d) Compute times",
    "## (e) Growth: sort MILP and DP on larger boards",
)

pytestmark = pytest.mark.deep  # the quick report of benchmarks/run_all.py: tens of seconds


@pytest.fixture(scope="module")
def run_all():
    # Importable by name, so that worker processes (fork or spawn) can find its tasks.
    sys.path.insert(0, str(BENCHMARKS))
    try:
        import run_all

        yield run_all
    finally:
        sys.path.remove(str(BENCHMARKS))


@pytest.fixture(scope="module")
def report(run_all, tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "benchmarks.md"
    json_out = out.with_suffix(".json")
    code = run_all.main(["--smoke", "--workers", "2", "--out", str(out), "--json", str(json_out)])
    assert code == 0
    return out, json_out


def test_report_has_every_section(report):
    out, _ = report
    text = out.read_text(encoding="utf-8")
    for header in SECTIONS:
        assert f"\n{header}\n" in f"\n{text}", header
    # the machine is stated at the top
    head = text.split("## (a)")[0]
    assert "Machine:" in head and "CPUs" in head
    # every method is compared with its bound
    section_a = text.split("## (a)")[1].split("## (b)")[0]
    for method in ("seed", "seed-scurve", "toppra", "ruckig"):
        assert f"| {method} |" in section_a


def test_report_figures_exist(report):
    out, _ = report
    text = out.read_text(encoding="utf-8")
    figures = [line.split("](")[1].rstrip(")") for line in text.splitlines() if "![" in line]
    assert len(figures) == 3
    for rel in figures:
        png = out.parent / rel
        assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_results_are_consistent(report):
    import json

    _, json_out = report
    res = json.loads(json_out.read_text(encoding="utf-8"))
    assert res["mode"] == "smoke"
    for move in res["moves"]:
        acc, jerk = move["bounds"]["acc"], move["bounds"]["jerk"]
        assert acc["valid"] and jerk["valid"]
        assert acc["raw_s"] <= jerk["raw_s"] + 1e-9
        for method, t in move["methods"].items():
            bound = jerk if method in ("seed-scurve", "ruckig") else acc
            assert bound["raw_s"] <= t["leg_s"] + 1e-9, (move["name"], method)
    assert all(b["agree"] for b in res["games"]["boards"])
    assert all(r["optimal_s"] <= r["seed_s"] + 1e-9 for r in res["games"]["boards"])
    assert all(r.get("agree", True) for r in res["growth"])


def test_report_renders_from_the_json_alone(run_all, report):
    out, json_out = report
    again = out.with_name("again.md")
    code = run_all.main(["--from-json", str(json_out), "--out", str(again)])
    assert code == 0
    assert again.read_text(encoding="utf-8") == out.read_text(encoding="utf-8")


def test_results_are_plain_data(report):
    import json

    _, json_out = report
    res = json.loads(json_out.read_text(encoding="utf-8"))
    settings = res["settings"]
    assert settings["name"] == "smoke" and settings["methods"] == list(settings["bound_of"])
    assert settings["dwell_s"] > 0
    # matrices are not kept in the results (they cross processes as MoveTimes.to_dict)
    assert all("matrix" not in g for g in res["games"]["methods"])
    assert all("matrix" not in r for r in res["growth"])


def test_from_json_errors(run_all, tmp_path, capsys):
    missing = tmp_path / "missing.json"
    assert run_all.main(["--from-json", str(missing), "--out", str(tmp_path / "x.md")]) == 2
    assert "cannot read results" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        run_all.main(["--smoke", "--from-json", str(missing)])


def test_modes_and_arguments(run_all, tmp_path):
    assert set(run_all.MODES) == {"full", "quick", "smoke"}
    assert run_all.MODES["quick"].random_moves == 20 and run_all.MODES["full"].random_moves == 200
    assert run_all.MODES["quick"].boards == 50 and run_all.MODES["full"].boards is None
    with pytest.raises(SystemExit):
        run_all.main(["--smoke", "--quick"])
    with pytest.raises(SystemExit):
        run_all.main(["--smoke", "--workers", "0", "--out", str(tmp_path / "x.md")])
