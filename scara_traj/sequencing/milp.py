"""The sort as a MILP in ``casadi.Opti('conic')`` (HiGHS or CBC), two formulations.

``flow`` (the default) is a shortest Hamiltonian path start → pawn → slot → pawn … → slot
with multi-commodity flow connectivity, whose LP relaxation is within a fraction of a percent
of the optimum; ``positional`` is a positional assignment (docs/sequencing.md).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from scara_traj.cell import Workcell
from scara_traj.config.cell import circle_name, parse_slot_name
from scara_traj.errors import InfeasibleError, ParameterError
from scara_traj.game import Board
from scara_traj.sequencing.problem import (
    SortResult,
    pawns,
    require_board,
    require_empty_slots,
    require_work_slots,
    sort_result,
    sort_times,
)
from scara_traj.sequencing.times import MoveTimes, circle_of
from scara_traj.tasks import Job, sort_jobs_seed
from scara_traj.timing import LegCache

SOLVERS: tuple[str, ...] = ("highs", "cbc")
"""MILP solvers (CasADi conic plugins) :func:`optimise_sort` accepts."""
FORMULATIONS: tuple[str, ...] = ("flow", "positional")
"""MILP formulations of :func:`optimise_sort`: ``flow`` (default) and ``positional``."""


@dataclass(frozen=True)
class _Milp:
    """min cost·z + const  s.t.  A_eq z = b_eq, A_le z ≤ b_le, 0 ≤ z ≤ 1, z[:n_int] binary.

    Matrices as (rows, cols, vals) triplets. ``decode`` turns a solution into the (pawn, slot)
    sequence (None when it is not a single path); ``point`` maps such a sequence to z.
    """

    n_int: int
    n_var: int
    cost: np.ndarray
    eq: tuple[list[int], list[int], list[float], np.ndarray]
    le: tuple[list[int], list[int], list[float], np.ndarray]
    const: float
    decode: Callable[[np.ndarray], list[tuple[int, int]] | None]
    point: Callable[[Sequence[tuple[int, int]]], np.ndarray]


class _Rows:
    """Sparse rows accumulated as triplets."""

    def __init__(self) -> None:
        self.rows: list[int] = []
        self.cols: list[int] = []
        self.vals: list[float] = []
        self.rhs: list[float] = []

    def add(self, entries: Iterable[tuple[int, float]], rhs: float) -> None:
        r = len(self.rhs)
        self.rhs.append(rhs)
        for v, a in entries:
            self.rows.append(r)
            self.cols.append(v)
            self.vals.append(a)

    def triplets(self) -> tuple[list[int], list[int], list[float], np.ndarray]:
        return self.rows, self.cols, self.vals, np.array(self.rhs, dtype=float)


def _nodes(owner: Sequence[int], slots: Sequence[str]) -> list[tuple[int, int]]:
    """Every (pawn, slot) pair allowed: the slot belongs to the pawn's owner."""
    return [
        (i, j)
        for i in range(len(owner))
        for j in range(len(slots))
        if parse_slot_name(slots[j])[0] == owner[i]
    ]


def _flow_model(
    circles: Sequence[int], owner: Sequence[int], slots: Sequence[str], times: MoveTimes
) -> _Milp:
    """The sort as a shortest Hamiltonian path with multi-commodity flow connectivity.

    Graph: start → pawn (the first empty leg), pawn → slot of its owner (carrying), slot →
    pawn (empty leg), slot → end (the final depart). Binary arc variables with in- and
    out-degree 1 at every pawn and slot make an assignment; a unit of flow f[t, a] ≤ z[a] from
    the start to every pawn t rules out sub-tours. Every cycle of this graph passes through a
    pawn, so one commodity per pawn gives the full strength of every sub-tour cut: the LP
    relaxation is within a fraction of a percent of the optimum on most boards.
    """
    n, m = len(circles), len(slots)
    start, end = ("start",), ("end",)
    arcs: list[tuple[tuple, tuple]] = []
    cost: list[float] = []
    for i in range(n):
        arcs.append((start, ("p", i)))
        cost.append(times.empty(None, circles[i]))
    for i, j in _nodes(owner, slots):
        arcs.append((("p", i), ("s", j)))
        cost.append(times.carry(circles[i], slots[j]))
    for j in range(m):
        for i in range(n):
            arcs.append((("s", j), ("p", i)))
            cost.append(times.empty(slots[j], circles[i]))
        arcs.append((("s", j), end))
        cost.append(times.depart[slots[j]])
    na = len(arcs)
    index = {a: q for q, a in enumerate(arcs)}
    pawn_nodes = [("p", i) for i in range(n)]
    slot_nodes = [("s", j) for j in range(m)]
    eq, le = _Rows(), _Rows()
    for v in [*pawn_nodes, *slot_nodes, end]:
        eq.add(((q, 1.0) for q, a in enumerate(arcs) if a[1] == v), 1.0)
    for v in [start, *pawn_nodes, *slot_nodes]:
        eq.add(((q, 1.0) for q, a in enumerate(arcs) if a[0] == v), 1.0)
    # commodity t: arcs not into the end and not out of t
    flow: dict[tuple[int, int], int] = {}  # (commodity pawn, arc) → variable
    for t in range(n):
        target = ("p", t)
        usable = [q for q, a in enumerate(arcs) if a[1] != end and a[0] != target]
        var = {q: na + len(flow) + k for k, q in enumerate(usable)}
        flow.update(((t, q), v) for q, v in var.items())
        for v in [start, *pawn_nodes, *slot_nodes]:
            out = [(var[q], 1.0) for q in usable if arcs[q][0] == v]
            into = [(var[q], -1.0) for q in usable if arcs[q][1] == v]
            rhs = 1.0 if v == start else -1.0 if v == target else 0.0
            if out or into:
                eq.add(out + into, rhs)
        for q in usable:
            le.add(((var[q], 1.0), (q, -1.0)), 0.0)
    n_var = na + len(flow)

    def decode(z: np.ndarray) -> list[tuple[int, int]] | None:
        on = {arcs[q][0]: arcs[q][1] for q in range(na) if z[q] > 0.5}
        seq, node = [], on.get(start)
        while node is not None and node[0] == "p":
            slot = on.get(node)
            if slot is None or slot[0] != "s":
                return None
            seq.append((node[1], slot[1]))
            node = on.get(slot)
        return seq if node == end and len(seq) == n else None

    def point(seq: Sequence[tuple[int, int]]) -> np.ndarray:
        path = [start]
        for i, j in seq:
            path += [("p", i), ("s", j)]
        path.append(end)
        used = [index[a, b] for a, b in itertools.pairwise(path)]
        z = np.zeros(n_var)
        z[used] = 1.0
        for t in range(n):
            stop = path.index(("p", t))
            for a, b in itertools.pairwise(path[: stop + 1]):
                z[flow[t, index[a, b]]] = 1.0
        return z

    return _Milp(
        na,
        n_var,
        np.concatenate([cost, np.zeros(len(flow))]),
        eq.triplets(),
        le.triplets(),
        2.0 * times.dwell_s * n,
        decode,
        point,
    )


def _positional_model(
    circles: Sequence[int], owner: Sequence[int], slots: Sequence[str], times: MoveTimes
) -> _Milp:
    """The sort as a positional assignment.

    Binary x[i, j, k] = 1 when pawn i goes to slot j (of its owner) at position k; continuous
    y[i, j, i', k] ≥ 0 links position k to k + 1: pawn i went to slot j, then pawn i' ≠ i
    is fetched (the empty leg j → circle of i'). Rows:

    * each pawn once, each slot once, each position once (Σ x = 1);
    * out of position k: Σ_i' y[i, j, i', k] = x[i, j, k];
    * into position k + 1: Σ_(i, j), i ≠ i' y[i, j, i', k] = Σ_j' x[i', j', k + 1],

    which for binary x forces y to the product of consecutive positions (keeping the pawn of
    position k in y, not only its slot, forbids the same pawn at two consecutive positions
    already in the relaxation). Cost: carrying legs, the start leg at position 0, the depart at
    position n − 1, the empty legs on y, and the 2n dwells as a constant.
    """
    n = len(circles)
    nodes = _nodes(owner, slots)
    xs = [(i, j, k) for k in range(n) for i, j in nodes]
    ys = [(i, j, i2, k) for k in range(n - 1) for i, j in nodes for i2 in range(n) if i2 != i]
    nx = len(xs)
    x_of = {t: v for v, t in enumerate(xs)}
    y_of = {t: nx + q for q, t in enumerate(ys)}
    cost = np.zeros(nx + len(ys))
    eq = _Rows()
    for v, (i, j, k) in enumerate(xs):
        c = times.carry(circles[i], slots[j])
        if k == 0:
            c += times.empty(None, circles[i])
        if k == n - 1:
            c += times.depart[slots[j]]
        cost[v] = c
    for (_, j, i2, _), v in y_of.items():
        cost[v] = times.empty(slots[j], circles[i2])
    for i in range(n):
        eq.add(((v, 1.0) for v, t in enumerate(xs) if t[0] == i), 1.0)
    for j in range(len(slots)):
        eq.add(((v, 1.0) for v, t in enumerate(xs) if t[1] == j), 1.0)
    for k in range(n):
        eq.add(((v, 1.0) for v, t in enumerate(xs) if t[2] == k), 1.0)
    for k in range(n - 1):
        for i, j in nodes:
            out = [(y_of[i, j, i2, k], 1.0) for i2 in range(n) if i2 != i]
            eq.add([*out, (x_of[i, j, k], -1.0)], 0.0)
        for i2 in range(n):
            into = [(y_of[i, j, i2, k], 1.0) for i, j in nodes if i != i2]
            nxt = [(x_of[i2, j2, k + 1], -1.0) for i, j2 in nodes if i == i2]
            eq.add(into + nxt, 0.0)

    def decode(z: np.ndarray) -> list[tuple[int, int]] | None:
        chosen = sorted((xs[v] for v in np.flatnonzero(z[:nx] > 0.5)), key=lambda t: t[2])
        if [k for _, _, k in chosen] != list(range(n)):
            return None
        return [(i, j) for i, j, _ in chosen]

    def point(seq: Sequence[tuple[int, int]]) -> np.ndarray:
        z = np.zeros(nx + len(ys))
        for k, (i, j) in enumerate(seq):
            z[x_of[i, j, k]] = 1.0
            if k + 1 < len(seq):
                z[y_of[i, j, seq[k + 1][0], k]] = 1.0
        return z

    return _Milp(
        nx,
        nx + len(ys),
        cost,
        eq.triplets(),
        _Rows().triplets(),
        2.0 * times.dwell_s * n,
        decode,
        point,
    )


def _solver_options(solver: str, n_int: int, n_var: int) -> dict:
    discrete = [True] * n_int + [False] * (n_var - n_int)
    if solver == "highs":
        inner = {
            "output_flag": False,
            "log_to_console": False,
            "mip_rel_gap": 1e-9,
            "mip_abs_gap": 1e-9,
        }
        return {"discrete": discrete, "print_time": False, "highs": inner}
    inner = {"AllowableGap": 1e-9, "AllowableFractionGap": 1e-10, "logLevel": 0}
    return {"discrete": discrete, "print_time": False, "cbc": inner}


def optimise_sort(
    work: Workcell,
    board: Board,
    cache: LegCache,
    start: str | None = None,
    empty_slots: Iterable[str] | None = None,
    solver: str = "highs",
    times: MoveTimes | None = None,
    formulation: str = "flow",
) -> SortResult:
    """The fastest sort of ``board``: order and slots by a MILP in ``casadi.Opti('conic')``.

    Args:
        work: Robot and cell.
        board: The board after the game.
        cache: Leg timings of the chosen method and limits (shared across boards).
        start: Location above which (at clearance height) the robot starts (default: the
            cell's start).
        empty_slots: The empty slots (default: :func:`~scara_traj.tasks.default_empty_slots`).
        solver: ``highs`` or ``cbc``.
        times: A move-time matrix covering this board (default: built from ``cache``).
        formulation: ``flow`` (multi-commodity flow, the tighter and faster) or
            ``positional`` (positional assignment), see :data:`FORMULATIONS`.

    Returns:
        The optimal order with its predicted cycle, solver status, solve time and gap.

    Raises:
        InvalidMoveError: for inconsistent slots or a board that does not fit the cell.
        ParameterError: for an unknown solver or formulation.
        InfeasibleError: when the solver fails or a leg cannot be timed.
    """
    import casadi as ca

    if solver not in SOLVERS:
        raise ParameterError("solver", solver, SOLVERS)
    if formulation not in FORMULATIONS:
        raise ParameterError("formulation", formulation, FORMULATIONS)
    require_board(work, board)
    slots = require_empty_slots(board, empty_slots)
    require_work_slots(work, slots)
    if times is None:
        times = sort_times(work, board, cache, start, slots)
    elif start is not None and start != times.start:
        raise ParameterError(
            "move times", times.start, problem=f"the move times start at {times.start}, not {start}"
        )
    on_board = pawns(board)
    if not on_board:
        return sort_result((), times, "empty", 0.0)
    circles = [c for c, _ in on_board]
    owner = [p for _, p in on_board]
    build = _flow_model if formulation == "flow" else _positional_model
    model = build(circles, owner, slots, times)

    opti = ca.Opti("conic")
    z = opti.variable(model.n_var)
    opti.minimize(ca.dot(ca.DM(model.cost), z) + model.const)
    for (rows, cols, vals, rhs), sense in ((model.eq, "eq"), (model.le, "le")):
        if len(rhs):
            a = ca.DM.triplet(rows, cols, ca.DM(vals), len(rhs), model.n_var)
            az = ca.mtimes(a, z)
            opti.subject_to(az == ca.DM(rhs) if sense == "eq" else az <= ca.DM(rhs))
    opti.subject_to(opti.bounded(0, z, 1))
    # Start from the report's order, a feasible point.
    seed = [
        (circles.index(circle_of(j.pick)), slots.index(j.place))
        for j in sort_jobs_seed(work, board, slots)
    ]
    opti.set_initial(z, model.point(seed))
    opti.solver(solver, _solver_options(solver, model.n_int, model.n_var))
    t0 = time.perf_counter()
    try:
        sol = opti.solve()
    except RuntimeError as err:
        raise InfeasibleError(f"the sort MILP ({solver}) failed: {_first_line(err)}") from err
    solve_s = time.perf_counter() - t0
    stats = sol.stats()
    zv = np.asarray(sol.value(z), dtype=float).reshape(-1)
    status = str(stats.get("return_status", ""))
    seq = model.decode(zv)
    if seq is None or np.max(np.minimum(zv[: model.n_int], 1.0 - zv[: model.n_int])) > 1e-4:
        raise InfeasibleError(f"the sort MILP ({solver}) returned no integral solution ({status})")
    objective = float(sol.value(opti.f))
    jobs = [Job(circle_name(circles[i]), slots[j], owner[i]) for i, j in seq]
    return sort_result(jobs, times, status, solve_s, objective, _gap(stats, objective))


def _first_line(err: Exception) -> str:
    lines = [ln.strip() for ln in str(err).splitlines() if ln.strip()]
    return lines[-1] if lines else type(err).__name__


def _gap(stats: Mapping, objective: float) -> float | None:
    for key in ("mip_gap", "gap"):
        if key in stats:
            try:
                return float(stats[key])
            except (TypeError, ValueError):
                return None
    bound = stats.get("mip_dual_bound")
    if bound is not None and objective:
        return abs(objective - float(bound)) / abs(objective)
    return None
