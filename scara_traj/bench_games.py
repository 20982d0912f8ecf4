"""Game-cycle distribution over every possible tic-tac-toe game (``bench --all-games``).

Walks the game tree depth-first so that the cost of every prefix is computed once: 549,945
positions for the 255,168 games. Each game's cycle is the sum of its legs' timed durations
(from a :class:`~scara_traj.timing.LegCache`) and dwells, with the ``seed`` slot policy
(player p's k-th pawn comes from slot s_p,k); every distinct leg is timed, and validated,
once. Its ``progress`` callback (the CLI's bar or plain lines, :mod:`scara_traj.progress`) is
told the games done; this module prints nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from scara_traj.cell import Workcell
from scara_traj.config.cell import circle_name, slot_name
from scara_traj.game import win_lines
from scara_traj.planner import Leg, make_leg, station_of
from scara_traj.timing import LegCache
from scara_traj.validation import LimitSet


def game_distribution(
    work: Workcell,
    limits: LimitSet,
    caches: Mapping[str, LegCache],
    progress: Callable[[int], None] | None = None,
) -> dict[str, dict]:
    """Mean, min and max game cycle over all 3×3 games for each cache's method [s].

    Args:
        work: Robot and 3×3 cell.
        limits: The limits the caches time at.
        caches: Leg timings per method name.
        progress: Called with the number of games finished since its last call (every
            :data:`PROGRESS_STEP` games, and at the end of each method's walk), so that the
            calls of a method add up to :data:`GAMES`.
    """
    if work.cell.grid_size != 3:
        raise ValueError("the all-games distribution is for the 3x3 game")
    return {
        method: _distribution(work, cache, method, progress) for method, cache in caches.items()
    }


GAMES = 255_168
"""Number of possible tic-tac-toe games (3×3)."""
PROGRESS_STEP = 5_000
"""Games between two calls of :func:`game_distribution`'s ``progress``."""


def _distribution(
    work: Workcell, cache: LegCache, method: str, progress: Callable[[int], None] | None
) -> dict[str, float | int | str]:
    lines = [ln for ln in win_lines(3)]
    dwell2 = 2 * work.cell.dwell_s
    places = {n: station_of(work, n) for n in work.locations}
    start = station_of(work, work.cell.start)

    def leg(a: str | None, b: str, a_down: bool, b_down: bool, carrying: bool) -> float:
        src = places[a] if a else start
        return cache.leg_duration(
            make_leg(src, places[b], src_down=a_down, dst_down=b_down, carrying=carrying)
        )

    depart = {c: leg(circle_name(c), circle_name(c), True, False, False) for c in range(1, 10)}
    job_cost: dict[tuple[int, str, int], float] = {}

    def job(prev: int, slot: str, circle: int) -> float:
        key = (prev, slot, circle)
        v = job_cost.get(key)
        if v is None:
            a = circle_name(prev) if prev else None
            v = leg(a, slot, prev != 0, True, False)
            v += leg(slot, circle_name(circle), True, True, True) + dwell2
            job_cost[key] = v
        return v

    stats = [0, 0.0, float("inf"), 0.0]  # count, sum, min, max
    cells = [0] * 10

    def walk(depth: int, prev: int, cost: float) -> None:
        player = 1 if depth % 2 == 0 else 2
        slot = slot_name(player, depth // 2 + 1)
        for c in range(1, 10):
            if cells[c]:
                continue
            total = cost + job(prev, slot, c)
            cells[c] = player
            won = any(c in ln and all(cells[x] == player for x in ln) for ln in lines)
            if won or depth == 8:
                cyc = total + depart[c]
                stats[0] += 1
                stats[1] += cyc
                stats[2] = min(stats[2], cyc)
                stats[3] = max(stats[3], cyc)
                if progress is not None and stats[0] % PROGRESS_STEP == 0:
                    progress(PROGRESS_STEP)
            else:
                walk(depth + 1, c, total)
            cells[c] = 0

    walk(0, 0, 0.0)
    if progress is not None and stats[0] % PROGRESS_STEP:
        progress(stats[0] % PROGRESS_STEP)
    return {
        "games": stats[0],
        "mean_s": stats[1] / stats[0],
        "min_s": stats[2],
        "max_s": stats[3],
        "slot_policy": "seed",
    }


def all_games_legs(work: Workcell) -> tuple[Leg, ...]:
    """Every leg :func:`game_distribution` and :func:`optimal_slot_distribution` time: from
    the start pose and from every circle to every slot, from every slot to every circle
    (carrying), and the final depart at every circle (the seed policy's legs are among them).

    Raises:
        ValueError: for a cell that is not 3×3.
    """
    if work.cell.grid_size != 3:
        raise ValueError("the all-games distribution is for the 3x3 game")
    places = {n: station_of(work, n) for n in work.locations}
    start = station_of(work, work.cell.start)
    circles = [places[circle_name(c)] for c in range(1, 10)]
    legs: list[Leg] = []
    for p in (1, 2):
        for k in range(work.cell.slots_per_player):
            slot = places[slot_name(p, k + 1)]
            legs.append(make_leg(start, slot, src_down=False, dst_down=True, carrying=False))
            for circ in circles:
                legs.append(make_leg(circ, slot, src_down=True, dst_down=True, carrying=False))
                legs.append(make_leg(slot, circ, src_down=True, dst_down=True, carrying=True))
    legs.extend(
        make_leg(circ, circ, src_down=True, dst_down=False, carrying=False) for circ in circles
    )
    return tuple(legs)


def optimal_slot_distribution(work: Workcell, cache: LegCache) -> dict[str, float | int | str]:
    """Game cycle over all 3×3 games with the ``optimal`` slot policy, exactly [s].

    The transcript fixes every circle, so a pawn taken from slot s for move j costs
    ``empty(previous circle → s) + carry(s → circle_j)`` whatever the other choices: each
    player's choice is an assignment of its moves to its slots. All games are solved at once
    by evaluating every injective assignment (at most 5!/0! = 120) with numpy.
    """
    from itertools import permutations

    import numpy as np

    from scara_traj.game_search import all_games

    if work.cell.grid_size != 3:
        raise ValueError("the all-games distribution is for the 3x3 game")
    places = {n: station_of(work, n) for n in work.locations}
    start = station_of(work, work.cell.start)
    n_slots = work.cell.slots_per_player
    dwell2 = 2 * work.cell.dwell_s

    def leg(src, dst, src_down, dst_down, carrying) -> float:
        return cache.leg_duration(
            make_leg(src, dst, src_down=src_down, dst_down=dst_down, carrying=carrying)
        )

    # empty[p][prev, k]: previous circle prev (0 = the start pose) to slot k of player p;
    # carry[p][k, c]: slot k of player p to circle c (1-based columns).
    empty = np.zeros((3, 10, n_slots))
    carry = np.zeros((3, n_slots, 10))
    for p in (1, 2):
        for k in range(n_slots):
            slot = places[slot_name(p, k + 1)]
            empty[p, 0, k] = leg(start, slot, False, True, False)
            for c in range(1, 10):
                circ = places[circle_name(c)]
                empty[p, c, k] = leg(circ, slot, True, True, False)
                carry[p, k, c] = leg(slot, circ, True, True, True)
    depart = np.array(
        [0.0]
        + [
            leg(places[circle_name(c)], places[circle_name(c)], True, False, False)
            for c in range(1, 10)
        ]
    )
    games = list(all_games())
    totals = np.zeros(len(games))
    seed_totals = np.zeros(len(games))
    for p in (1, 2):
        by_len: dict[int, list[tuple[int, list[int], list[int]]]] = {}
        for g, moves in enumerate(games):
            circles = list(moves[p - 1 :: 2])
            prevs = [moves[i - 1] if i else 0 for i in range(p - 1, len(moves), 2)]
            by_len.setdefault(len(circles), []).append((g, prevs, circles))
        for k, rows in by_len.items():
            idx = np.array([r[0] for r in rows])
            prev = np.array([r[1] for r in rows])
            circ = np.array([r[2] for r in rows])
            # cost[g, j, s]: move j of game g from slot s.
            cost = empty[p][prev] + np.transpose(carry[p][:, circ], (1, 2, 0))
            perms = np.array(list(permutations(range(n_slots), k)))
            j = np.arange(k)
            best = cost[:, j[None, :], perms].sum(axis=2).min(axis=1)
            totals[idx] += best
            seed_totals[idx] += cost[:, j, j].sum(axis=1)
    n_moves = np.array([len(m) for m in games])
    last = np.array([m[-1] for m in games])
    extra = n_moves * dwell2 + depart[last]
    totals += extra
    seed_totals += extra
    return {
        "games": len(games),
        "mean_s": float(totals.mean()),
        "min_s": float(totals.min()),
        "max_s": float(totals.max()),
        "slot_policy": "optimal",
        "seed_policy_mean_s": float(seed_totals.mean()),
        "mean_gain_pct": float(100 * np.mean(1 - totals / seed_totals)),
    }
