"""Nothing leaves that fails its own check: every method's export of the reference game and of
a second draw, at 100 Hz to 10 kHz, passes ``scara-traj check`` (docs/errors.md, "Checking a
trajectory file") and its own validation.

The validator searches every limit's maximum between its samples (docs/timing.md, "The
validator"), so a file sampled at any other times shows no value above a bound.
"""

from __future__ import annotations

import pytest
from tiers import SLOW_METHODS

from scara_traj.cli import main
from scara_traj.cycle import time_cycle
from scara_traj.data import bundled_path
from scara_traj.export import metadata, to_csv
from scara_traj.game import parse_transcript
from scara_traj.timing.registry import method_names
from scara_traj.validation import limit_set, validate

RATES_HZ = (100.0, 250.0, 1000.0, 2000.0, 10000.0)
GAMES = {
    "reference": tuple(parse_transcript(bundled_path("reference_game.txt").read_text())),
    "draw": (5, 1, 3, 7, 4, 6, 2, 8, 9),
}


@pytest.fixture(scope="module")
def timed(work):
    """(method, game) → (game and sort, metadata), each timed once."""
    cache: dict[tuple[str, str], tuple] = {}
    limits = limit_set(work, 1.0)

    def get(method: str, game: str):
        if (method, game) not in cache:
            traj = time_cycle(work, GAMES[game], method, limits).part("both")
            assert validate(traj, work, limits).ok  # its own validation
            cache[method, game] = (traj, metadata(traj, work, limits))
        return cache[method, game]

    return get, limits


def _cases():
    """(method, game, rate): the draw at 100 Hz and 1 kHz in the quick set, both games at 100 Hz
    and 1 kHz in `make test` (`slow`; the draw only for the minimum-time methods), the rest
    `deep`."""
    for method in method_names():
        for game in sorted(GAMES):
            for rate in RATES_HZ:
                quick = game == "draw" and rate in (100.0, 1000.0)
                minimum_time = method in SLOW_METHODS
                if quick:
                    marks = ()
                elif rate in (100.0, 1000.0) and not (minimum_time and game != "draw"):
                    marks = (pytest.mark.slow,)
                else:  # other rates, and the minimum-time methods' reference game
                    marks = (pytest.mark.deep,)
                yield pytest.param(method, game, rate, marks=marks, id=f"{method}-{game}-{rate:g}")


@pytest.mark.parametrize(("method", "game", "rate"), list(_cases()))
def test_every_export_rate_passes_check(work, timed, method, game, rate, tmp_path, capsys) -> None:
    get, _ = timed
    traj, meta = get(method, game)
    path = tmp_path / f"{method}_{game}_{rate:g}.csv"
    path.write_text(to_csv(traj, rate, meta), encoding="utf-8")
    code = main(["check", str(path)])
    out, err = capsys.readouterr()
    assert code == 0, (out, err)
    assert out.splitlines()[-1].startswith("valid"), out
    assert ("note: steps up to" in out) == (rate < 1000.0), out
