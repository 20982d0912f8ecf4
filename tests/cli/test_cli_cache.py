"""``scara-traj cache``: the leg store shown, filled and emptied."""

from __future__ import annotations

import re


def _entries(out: str) -> int:
    return int(re.search(r": (\d+) entries", out).group(1))


def test_info_of_a_store_not_made_yet(cli, tmp_path) -> None:
    code, out, _ = cli("cache", "info", "--cache", tmp_path / "none")
    assert code == 0 and "empty (not created yet)" in out


def test_prefill_fills_once_info_counts_and_clear_removes_only_entries(
    cli, tmp_path, monkeypatch
) -> None:
    monkeypatch.setenv("SCARA_TRAJ_SHIPPED_LEGS", "0")  # every leg timed here
    store = tmp_path / "store"
    fill = ["cache", "prefill", "--cache", store, "--methods", "toppra,ruckig", "--moves", "5 1"]
    code, out, err = cli(*fill)
    assert code == 0, err
    n = int(re.search(r": (\d+) legs of toppra, ruckig, (\d+) timed now", out).group(1))
    assert re.search(rf": {n} legs of toppra, ruckig, {n} timed now, 0 there already", out)
    code, out, _ = cli("cache", "info", "--cache", store)
    assert code == 0 and _entries(out) == n
    assert f"ruckig {n // 2}, toppra {n // 2}" in out
    code, out, _ = cli(*fill)  # a second fill finds every leg
    assert code == 0 and f"0 timed now, {n} there already" in out
    (store / "notes.txt").write_text("mine")
    code, out, _ = cli("cache", "clear", "--cache", store)
    assert code == 0 and f"removed {n} entries" in out
    assert [p.name for p in store.iterdir()] == ["notes.txt"]  # only entries are removed
    assert _entries(cli("cache", "info", "--cache", store).out) == 0


def test_prefill_refusals_are_one_line(cli, tmp_path) -> None:
    from scara_traj.timing import TimingMethod, register, time_leg, unregister

    def volatile_leg(leg, work, limits, context):
        return time_leg(leg, work, "seed", limits, context)

    register(TimingMethod("toy-volatile", volatile_leg, False, "seed", "test-only"))
    try:
        for argv, text in (
            (["--methods", "toy-volatile"], "persists"),
            (["--no-cache"], "nothing to fill"),
            (["--methods", "ocpp"], "did you mean ocp?"),
        ):
            code, out, err = cli("cache", "prefill", *argv)
            assert code == 2 and err.count("\n") == 1 and text in err, (argv, err)
    finally:
        unregister("toy-volatile")


def test_a_fill_says_once_what_it_fills_and_that_it_is_a_one_off(
    cli, tmp_path, monkeypatch
) -> None:
    monkeypatch.setenv("SCARA_TRAJ_SHIPPED_LEGS", "0")  # a first run with nothing shipped
    store = tmp_path / "store"
    run = ["export", "--method", "ruckig", "--moves", "5 1", "--cache", store, "-o", "-"]

    def notes(err: str) -> list[str]:
        return [line for line in err.splitlines() if "kept for every later run" in line]

    code, _, err = cli(*run)
    assert code == 0, err
    [note] = notes(err)  # once, before the legs' progress with its estimate
    assert note.startswith("ruckig legs: a first run: timing ") and str(store) in note
    assert "ruckig legs: 100 % " in err and "elapsed" in err
    code, _, err = cli(*run, "--speed", "0.5")  # the store is no longer empty
    assert code == 0 and len(notes(err)) == 1 and "new to the leg store" in notes(err)[0]
    code, _, err = cli(*run)  # nothing to time: nothing said
    assert code == 0 and notes(err) == [] and "ruckig legs" not in err
    code, _, err = cli(*run, "--speed", "0.25", "-q")
    assert code == 0 and err.startswith("wrote -") and len(err.splitlines()) == 1


def test_prefill_counts_the_shipped_legs_and_info_names_them(cli, tmp_path) -> None:
    store = tmp_path / "store"
    code, out, err = cli("cache", "prefill", "--cache", store, "--methods", "ocp", "-q")
    assert code == 0, err
    m = re.search(r": (\d+) legs of ocp, 0 timed now, (\d+) there already \((\d+) of them", out)
    assert m and m.group(1) == m.group(2) == m.group(3), out
    code, out, _ = cli("cache", "info", "--cache", store)
    assert "empty (not created yet)" in out
    assert re.search(r"shipped legs: \d+ \(ocp \d+, ocp-jerk \d+, ruckig \d+, seed \d+, ", out)
    assert "used for a leg the store does not hold" in out
