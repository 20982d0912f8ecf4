"""The live game program: the report's program, for the controller's terminal.

``ttt()`` asks the players for circle numbers (``PROMPT``), rejects what is not a free circle,
places each pawn with ``go_and_pic(src, dst)`` from its player's next storage slot (the
``seed`` slot policy), detects a win or a draw for the cell's grid size, then clears the board
(``ttt.sort``): on a 3 × 3 grid in the order of a table of every terminal board and last
circle (:mod:`scara_traj.vplus.sorttable`), never longer than the report's order; on other
grids in the report's order. Every motion is slowed down where the program's timing (seed or
seed-scurve) slows that leg down, through factor tables (``fs``, ``fe``, ``fc``, ``fd``).

Programs: ``ttt`` (main), ``ttt.setup`` (locations and tables), ``ttt.game``, ``ttt.win``,
``go_and_pic``, ``ttt.leg``, ``ttt.spd``, ``ttt.depart``, ``ttt.sort``.
"""

from __future__ import annotations

import io
from collections.abc import Iterable

from scara_traj.cell import Workcell
from scara_traj.config.cell import circle_name, slot_name
from scara_traj.game import win_lines
from scara_traj.planner import make_leg, station_of
from scara_traj.timing import LegCache
from scara_traj.validation import LimitSet
from scara_traj.vplus.frames import MM_PER_M, location_number
from scara_traj.vplus.motions import (
    DIGITS,
    FAMILIES,
    PIECES,
    family_of,
    floor_percent,
    leg_motions,
    reset_line,
)
from scara_traj.vplus.program import INDENT, VplusProgram, header_lines, setup_lines
from scara_traj.vplus.sorttable import SortEntry, sort_table

TABLES = ("fs", "fe", "fc")
"""Factor tables of legs: from clearance (``fs``), empty from down (``fe``), carrying
(``fc``); indexed [from, to, piece] with piece 1 rise, 2 transit, 3 descent."""


class _Writer:
    def __init__(self) -> None:
        self.buf = io.StringIO()
        self.depth = 0

    def __call__(self, line: str = "") -> None:
        self.buf.write(f"{INDENT * (self.depth + 1)}{line}\n" if line else "\n")

    def open(self, line: str) -> None:
        self(line)
        self.depth += 1

    def close(self, line: str = "END") -> None:
        self.depth -= 1
        self(line)

    def program(self, header: str) -> None:
        self.buf.write(f".PROGRAM {header}\n")

    def end(self) -> None:
        self.buf.write(".END\n")


def _factor_entries(work: Workcell, cache: LegCache) -> dict[str, dict[tuple[int, ...], float]]:
    """Slowed pieces of every leg the live program can drive: table → index → factor."""
    cell = work.cell
    circles = [circle_name(c) for c in range(1, cell.grid_size**2 + 1)]
    slots = [slot_name(p, k) for p in (1, 2) for k in range(1, cell.slots_per_player + 1)]
    pairs: dict[str, Iterable[tuple[str, str]]] = {
        "fs": [(cell.start, s) for s in slots] + [(a, b) for a in circles for b in circles],
        "fe": [(a, b) for a in circles for b in slots] + [(a, b) for a in slots for b in circles],
        "fc": [(a, b) for a in slots for b in circles] + [(a, b) for a in circles for b in slots],
    }
    out: dict[str, dict[tuple[int, ...], float]] = {t: {} for t in (*TABLES, "fd")}
    for table, legs in pairs.items():
        for a, b in dict.fromkeys(legs):
            if a == b and table != "fs":
                continue
            leg = make_leg(
                station_of(work, a),
                station_of(work, b),
                src_down=table != "fs",
                dst_down=True,
                carrying=table == "fc",
            )
            for m in leg_motions(leg, cache):
                if m.slowed:
                    key = (location_number(work, a), location_number(work, b))
                    out[table][(*key, PIECES.index(m.kind) + 1)] = m.factor
    for a in circles + slots:
        pa = station_of(work, a)
        leg = make_leg(pa, pa, src_down=True, dst_down=False, carrying=False)
        (m,) = leg_motions(leg, cache)
        if m.slowed:
            out["fd"][(location_number(work, a),)] = m.factor
    return out


def _factor(value: float) -> str:
    return f"{floor_percent(100.0 * value) / 100.0:.{DIGITS + 2}f}"


def _setup(w: _Writer, work: Workcell, limits: LimitSet, family: str, cache, table) -> None:
    cell = work.cell
    n = cell.grid_size**2
    nloc = n + 2 * cell.slots_per_player
    w.program("ttt.setup()")
    w("; Locations, arm, speed, magnet off; winning lines; factor tables; sort table.")
    for line in setup_lines(work, limits, family):
        w(line)
    w(f"spd.all = {limits.speed * 100:g}")
    w("; Winning lines: wl[l, 1..n] circles of line l.")
    for li, line in enumerate(win_lines(cell.grid_size), start=1):
        for k, c in enumerate(line, start=1):
            w(f"wl[{li}, {k}] = {c}")
    w("; Slow-down factors of the program's timing (1 = full SPEED/ACCEL).")
    w(f"FOR a = 1 TO {nloc}")
    w.depth += 1
    w("fd[a] = 1")
    w.open(f"FOR b = 1 TO {nloc}")
    w.open("FOR m = 1 TO 3")
    for t in TABLES:
        w(f"{t}[a, b, m] = 1")
    w.close()
    w.close()
    w.close()
    entries = _factor_entries(work, cache)
    for t in (*TABLES, "fd"):
        for key, value in sorted(entries[t].items()):
            w(f"{t}[{', '.join(str(i) for i in key)}] = {_factor(value)}")
    if table:
        w(f"; Sort table: {len(table)} (board, last circle) keys, ascending; the order of a")
        w("; key: two letters per pawn, circle then slot of its owner (A = 1, B = 2 ...).")
        w(f"srt.n = {len(table)}")
        for r, e in enumerate(table, start=1):
            w(f"srt.key[{r}] = {e.key}")
            w(f'$srt.ord[{r}] = "{e.text}"')
    else:
        w("srt.n = 0")
    w.end()


def _game(w: _Writer, work: Workcell) -> None:
    cell = work.cell
    n, s = cell.grid_size**2, cell.slots_per_player
    out = cell.magnet_output
    w.program("ttt.game()")
    w("; The game: players alternate, player 1 first; pawns from s<p>,1, s<p>,2 ... in turn.")
    w.open(f"FOR i = 1 TO {n}")
    w("board[i] = 0")
    w.close()
    for line in ("nxt[1] = 1", "nxt[2] = 1", "player = 1", "played = 0", "winner = 0", "last = 0"):
        w(line)
    w(f"SIGNAL -{out}")
    w(f"at.i = {location_number(work, cell.start)}")
    w("at.dn = 0")
    w(f"APPRO loc[at.i], {cell.clearance_m * MM_PER_M:.3f}  ; start pose, above {cell.start}")
    w("BREAK")
    w.open(f"WHILE (winner == 0) AND (played < {n}) DO")
    w(f'TYPE "Player ", player, ": which circle (1 to {n})?"')
    w('PROMPT "Circle: ", $ans')
    w("circ = VAL($ans)")
    w("ok = 0")
    w.open(f"IF (circ >= 1) AND (circ <= {n}) THEN")
    w.open("IF circ == INT(circ) THEN")
    w.open("IF board[circ] == 0 THEN")
    w("ok = 1")
    w.close()
    w.close()
    w.close()
    w.open("IF ok THEN")
    w(f"CALL go_and_pic({n} + (player - 1) * {s} + nxt[player], circ)")
    w("nxt[player] = nxt[player] + 1")
    w("board[circ] = player")
    w("played = played + 1")
    w("last = circ")
    w("CALL ttt.win(player)")
    w("player = 3 - player")
    w.close("ELSE")
    w.depth += 1
    w(f'TYPE "Illegal move: ", $ans, " is not a free circle 1 to {n}."')
    w.close()
    w.close()
    w("CALL ttt.depart()")
    w.open("IF winner > 0 THEN")
    w('TYPE "Player ", winner, " wins."')
    w.close("ELSE")
    w.depth += 1
    w('TYPE "Draw."')
    w.close()
    w.end()
    w.program("ttt.win(p)")
    w("; winner = p when p owns a whole line.")
    w.open(f"FOR wl.l = 1 TO {len(win_lines(cell.grid_size))}")
    w("wl.c = 0")
    w.open(f"FOR wl.k = 1 TO {cell.grid_size}")
    w.open("IF board[wl[wl.l, wl.k]] == p THEN")
    w("wl.c = wl.c + 1")
    w.close()
    w.close()
    w.open(f"IF wl.c == {cell.grid_size} THEN")
    w("winner = p")
    w.close()
    w.close()
    w.end()


def _motions(w: _Writer, work: Workcell, family: str) -> None:
    cell = work.cell
    d = f"{cell.clearance_m * MM_PER_M:.3f}"
    out = cell.magnet_output
    w.program("go_and_pic(src, dst)")
    w("; The pawn on loc[src] to loc[dst]: down to it, magnet on, up, across, down, magnet")
    w(f"; off; DEPART/APPRO {d} mm, BREAK after every motion (the tool at rest).")
    w("CALL ttt.leg(src, 0)")
    w(f"SIGNAL {out}")
    if cell.dwell_s > 0:
        w(f"WAIT.EVENT , {cell.dwell_s:.3f}")
    w("CALL ttt.leg(dst, 1)")
    w(f"SIGNAL -{out}")
    if cell.dwell_s > 0:
        w(f"WAIT.EVENT , {cell.dwell_s:.3f}")
    w.end()
    w.program("ttt.leg(dst, carry)")
    w("; From loc[at.i] (down if at.dn, else at the clearance) down onto loc[dst].")
    w.open("IF carry THEN")
    for m in (1, 2, 3):
        w(f"lg.f{m} = fc[at.i, dst, {m}]")
    w.close("ELSE")
    w.depth += 1
    w.open("IF at.dn THEN")
    for m in (1, 2, 3):
        w(f"lg.f{m} = fe[at.i, dst, {m}]")
    w.close("ELSE")
    w.depth += 1
    w("lg.f1 = 1")
    for m in (2, 3):
        w(f"lg.f{m} = fs[at.i, dst, {m}]")
    w.close()
    w.close()
    w.open("IF at.dn THEN")
    w("CALL ttt.spd(lg.f1)")
    w(f"DEPART {d}")
    w("BREAK")
    w.close()
    w.open("IF dst <> at.i THEN")
    w("CALL ttt.spd(lg.f2)")
    w(f"APPRO loc[dst], {d}")
    w("BREAK")
    w.close()
    w("CALL ttt.spd(lg.f3)")
    w("MOVE loc[dst]")
    w("BREAK")
    w("at.i = dst")
    w("at.dn = 1")
    w.end()
    w.program("ttt.spd(f)")
    w("; The next motion at f times the speed (accelerations f^2, SCALE.ACCEL on).")
    w.open("IF f < 1 THEN")
    w("SPEED spd.all * f")
    w(f"ACCEL ({FAMILIES[family]}) 100 * f, 100 * f")
    w.close("ELSE")
    w.depth += 1
    w(reset_line(family))
    w.close()
    w.end()
    w.program("ttt.depart()")
    w("; Up to the clearance (the final depart of a cycle).")
    w("CALL ttt.spd(fd[at.i])")
    w(f"DEPART {d}")
    w("BREAK")
    w("at.dn = 0")
    w.end()


def _sort(w: _Writer, work: Workcell, tabled: bool) -> None:
    cell = work.cell
    n, s = cell.grid_size**2, cell.slots_per_player
    w.program("ttt.sort()")
    w("; Every pawn back to an empty slot of its owner, from above the last circle played.")
    w("srt.row = 0")
    if tabled:
        w("srt.code = 0")
        w("srt.w = 1")
        w.open(f"FOR i = 1 TO {n}")
        w("srt.code = srt.code + board[i] * srt.w")
        w("srt.w = srt.w * 3")
        w.close()
        w(f"srt.k = srt.code * {n + 1} + last")
        w("srt.lo = 1")
        w("srt.hi = srt.n")
        w.open("WHILE (srt.row == 0) AND (srt.lo <= srt.hi) DO")
        w("srt.mid = INT((srt.lo + srt.hi) / 2)")
        w.open("IF srt.key[srt.mid] == srt.k THEN")
        w("srt.row = srt.mid")
        w.close("ELSE")
        w.depth += 1
        w.open("IF srt.key[srt.mid] < srt.k THEN")
        w("srt.lo = srt.mid + 1")
        w.close("ELSE")
        w.depth += 1
        w("srt.hi = srt.mid - 1")
        w.close()
        w.close()
        w.close()
    w.open("IF srt.row > 0 THEN")
    w("$ord = $srt.ord[srt.row]")
    w.open("FOR j = 1 TO LEN($ord) / 2")
    w("circ = ASC($ord, 2 * j - 1) - 64")
    w("k = ASC($ord, 2 * j) - 64")
    w(f"CALL go_and_pic(circ, {n} + (board[circ] - 1) * {s} + k)")
    w("board[circ] = 0")
    w.close()
    w.close("ELSE")
    w.depth += 1
    w("; The report's order: circles 1, 2 ...; each owner's slots refilled 1, 2 ...")
    w("fill[1] = 1")
    w("fill[2] = 1")
    w.open(f"FOR circ = 1 TO {n}")
    w("p = board[circ]")
    w.open("IF p > 0 THEN")
    w(f"CALL go_and_pic(circ, {n} + (p - 1) * {s} + fill[p])")
    w("fill[p] = fill[p] + 1")
    w("board[circ] = 0")
    w.close()
    w.close()
    w.close()
    w.open("IF at.dn THEN")
    w("CALL ttt.depart()")
    w.close()
    w.end()


def live_sort_table(work: Workcell, cache: LegCache) -> tuple[SortEntry, ...]:
    """The live program's sort table (empty for grids other than 3 × 3)."""
    return sort_table(work, cache) if work.cell.grid_size == 3 else ()


def live_program(
    work: Workcell, method: str, limits: LimitSet, cache: LegCache | None = None
) -> VplusProgram:
    """The live game program ``ttt()`` for ``method``'s V+ family.

    Args:
        work: Robot and cell.
        method: The timing method asked for (the program runs its baseline family).
        limits: Limits at the program's speed and payload.
        cache: Leg timings of the family at ``limits`` to reuse.

    Raises:
        ParameterError: for an unknown method.
        InfeasibleError: when a leg has no valid timing.
    """
    family = family_of(method)
    cache = cache or LegCache(work, family, limits)
    table = live_sort_table(work, cache)
    w = _Writer()
    w.program("ttt()")
    for line in header_lines(work, limits, family, "live tic-tac-toe program ttt"):
        w(f"; {line}")
    if table:
        boards = len({e.board for e in table})
        w(f"; Sort: a table of {boards} terminal boards, {len(table)} (board, last circle) orders,")
        w(";   each never longer than the report's order.")
    else:
        w(
            f"; Sort: the report's order (no table of terminal boards for a "
            f"{work.cell.grid_size}x{work.cell.grid_size} grid)."
        )
    w("; Slots during the game: each player's s<p>,1, s<p>,2 ... in turn (the report's).")
    w("CALL ttt.setup()")
    w("CALL ttt.game()")
    w("CALL ttt.sort()")
    w.end()
    _setup(w, work, limits, family, cache, table)
    _game(w, work)
    _motions(w, work, family)
    _sort(w, work, bool(table))
    return VplusProgram(w.buf.getvalue(), method, family, 0.0)


__all__ = ["TABLES", "live_program", "live_sort_table"]
