"""A leg's blended geometric path q(s) as data: its pieces (straight lines and lifted
transits) and their derivatives up to order 3. How a leg's path is built is
:mod:`scara_traj.timing.paths`."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class PathPiece:
    """One piece of a leg's path over path parameter s in [s0, s1]: a straight joint-space
    line or a transit (a lifted arc between the clearance via-points)."""

    s0: float
    s1: float
    kind: str  # "line" or "transit"
    a: np.ndarray  # start joint vector
    b: np.ndarray  # end joint vector
    lift: float  # J3 lift of a transit [m] (J3 decreases by it)
    ease: str = "none"  # line only: "out" = dq/ds falls to 0 at its end, "in" = rises from 0


@dataclass(frozen=True)
class LegPath:
    """A leg's blended path q(s), s ∈ [0, length]; call it as ``path(s, order)``.

    Attributes:
        pieces: The pieces in order.
        length: End of the parameter interval.
        junctions: Parameter values where pieces meet (grid points must include them).
    """

    pieces: tuple[PathPiece, ...]
    length: float
    junctions: tuple[float, ...]

    def __call__(self, s: np.ndarray, order: int = 0) -> np.ndarray:
        """Derivative ``order`` (0..3) of q with respect to s at ``s``, shape (n, 4)."""
        return self.derivatives(s, (order,))[0]

    def derivatives(
        self, s: np.ndarray, orders: tuple[int, ...] = (0, 1, 2, 3)
    ) -> tuple[np.ndarray, ...]:
        """The derivatives ``orders`` of q with respect to s at ``s``, each shape (n, 4), from
        one pass over the pieces."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        table = self._table
        if table is None:
            return self._derivatives_by_piece(s, orders)
        return _table_derivatives(table, s, orders)

    @cached_property
    def _table(self) -> _PieceTable | None:
        """The pieces as arrays, for :func:`_table_derivatives`; None unless they are laid end
        to end, each of positive length (every point is then evaluated piece by piece)."""
        pieces = self.pieces
        if not pieces or any(not p.s1 > p.s0 for p in pieces):
            return None
        if any(p.s1 != n.s0 for p, n in zip(pieces, pieces[1:], strict=False)):
            return None
        return _PieceTable.of(pieces)

    def _derivatives_by_piece(
        self, s: np.ndarray, orders: tuple[int, ...]
    ) -> tuple[np.ndarray, ...]:
        """:meth:`derivatives`, one masked pass per piece (any layout of the pieces)."""
        outs = tuple(np.zeros((len(s), 4)) for _ in orders)
        for idx, p in enumerate(self.pieces):
            last = idx == len(self.pieces) - 1
            m = (s >= p.s0) & ((s < p.s1) if not last else (s <= p.s1 + 1e-12))
            if idx == 0:
                m |= s < p.s0
            if not np.any(m):
                continue
            L = p.s1 - p.s0
            sig = np.clip((s[m] - p.s0) / L, 0.0, 1.0)
            d = p.b - p.a
            for out, order in zip(outs, orders, strict=True):
                out[m] = _piece(p, sig, order, d, L)
        return outs


_EASE = {"none": 0, "out": 1, "in": 2}


@dataclass(frozen=True)
class _PieceTable:
    """A path's pieces as arrays, one row per piece (:func:`_table_derivatives`).

    Attributes:
        s0, s1: Parameter interval of each piece, shape (k,).
        a: Start joint vectors, shape (k, 4).
        d: End minus start, shape (k, 4).
        length: s1 − s0, shape (k,).
        powers: length**order for order 0..3, shape (k, 4) (Python's float power, as
            :func:`_piece` takes it).
        lift4: 4 × lift of each piece (0 for a line), shape (k,).
        form: 0, 1, 2 for a line eased none, out, in; 3 for a transit, shape (k,).
    """

    s0: np.ndarray
    s1: np.ndarray
    a: np.ndarray
    d: np.ndarray
    length: np.ndarray
    powers: np.ndarray
    lift4: np.ndarray
    form: np.ndarray

    @staticmethod
    def of(pieces: tuple[PathPiece, ...]) -> _PieceTable:
        lengths = [p.s1 - p.s0 for p in pieces]
        return _PieceTable(
            np.array([p.s0 for p in pieces], dtype=float),
            np.array([p.s1 for p in pieces], dtype=float),
            np.array([p.a for p in pieces], dtype=float),
            np.array([p.b - p.a for p in pieces], dtype=float),
            np.array(lengths, dtype=float),
            np.array([[L**o for o in range(4)] for L in lengths], dtype=float),
            np.array([4.0 * p.lift if p.kind != "line" else 0.0 for p in pieces]),
            np.array([3 if p.kind != "line" else _EASE.get(p.ease, 2) for p in pieces]),
        )


def _table_derivatives(
    tab: _PieceTable, s: np.ndarray, orders: tuple[int, ...]
) -> tuple[np.ndarray, ...]:
    """:meth:`LegPath.derivatives` for pieces without gaps, all pieces in one vectorised pass.

    The same formulas as :func:`_piece`, operation for operation (the results are equal to
    the last bit): each point takes the piece it lies in (the first piece also before its
    start, the last one up to 1e-12 past its end; zeros beyond).
    """
    n = len(s)
    k = np.searchsorted(tab.s0[1:], s, side="right")
    L = tab.length[k]
    sig = np.minimum(np.maximum((s - tab.s0[k]) / L, 0.0), 1.0)
    form = tab.form[k]
    d = tab.d.take(k, axis=0)
    zero = np.zeros(n)
    # u(σ) and its derivatives, per form: line none/out/in, transit (h).
    eased_out, eased_in = form == 1, form == 2
    if eased_out.any() or eased_in.any():
        line_u = (
            np.select([eased_out, eased_in], [sig * (2 - sig), sig * sig], sig),
            np.select([eased_out, eased_in], [2 - 2 * sig, 2 * sig], np.ones(n)),
            np.select([eased_out, eased_in], [np.full(n, -2.0), np.full(n, 2.0)], zero),
            zero,
        )
    else:
        line_u = (sig, np.ones(n), zero, zero)
    transit = form == 3
    any_transit = bool(transit.any())
    if any_transit:
        c = tab.lift4[k]
        h = (
            sig * sig * (3 - 2 * sig),
            6 * sig * (1 - sig),
            6 - 12 * sig,
            np.full(n, -12.0),
        )
        lift_term = (c * sig * (1 - sig), -c * (1 - 2 * sig), 2 * c, 0 * sig)
    beyond = s > tab.s1[-1] + 1e-12
    any_beyond = bool(beyond.any())
    outs = []
    for order in orders:
        u = np.where(transit, h[order], line_u[order]) if any_transit else line_u[order]
        v = u[:, None] * d
        if any_transit:
            col = v[:, 2]
            if order == 0:
                col = np.where(transit, col - lift_term[0], col)
            else:
                col = np.where(transit, col + lift_term[order], col)
            v[:, 2] = col
        if order == 0:
            out = tab.a.take(k, axis=0) + v
        else:
            out = v / tab.powers[:, order].take(k)[:, None]
        if any_beyond:  # past the last piece: zeros
            out[beyond] = 0.0
        outs.append(out)
    return tuple(outs)


def _piece(p: PathPiece, sig: np.ndarray, order: int, d: np.ndarray, L: float) -> np.ndarray:
    """Derivative ``order`` of one piece at its unit parameters ``sig``."""
    if p.kind == "line":
        return _line(p, sig, order, d, L)
    c = 4.0 * p.lift
    if order == 0:
        h = sig * sig * (3 - 2 * sig)
        v = np.outer(h, d)
        v[:, 2] -= c * sig * (1 - sig)
        return p.a + v
    hs = {1: 6 * sig * (1 - sig), 2: 6 - 12 * sig, 3: np.full_like(sig, -12.0)}[order]
    v = np.outer(hs, d)
    v[:, 2] += {1: -c * (1 - 2 * sig), 2: np.full_like(sig, 2 * c), 3: 0 * sig}[order]
    return v / L**order


def _line(p: PathPiece, sig: np.ndarray, order: int, d: np.ndarray, L: float) -> np.ndarray:
    """Derivative ``order`` of a straight line at its unit parameters ``sig``.

    Plain lines have u(σ) = σ; an ``out`` line u = 2σ − σ² (dq/ds falls to 0 at its end), an
    ``in`` line u = σ² (dq/ds rises from 0): where the motion reverses along the same line
    (a rise straight into a descent), joint velocity q′ṡ then stays continuous at any ṡ.
    """
    if p.ease == "none":
        u = {0: sig, 1: np.ones_like(sig)}.get(order, np.zeros_like(sig))
    elif p.ease == "out":
        u = {0: sig * (2 - sig), 1: 2 - 2 * sig, 2: np.full_like(sig, -2.0)}.get(
            order, np.zeros_like(sig)
        )
    else:
        u = {0: sig * sig, 1: 2 * sig, 2: np.full_like(sig, 2.0)}.get(order, np.zeros_like(sig))
    v = np.outer(u, d) / L**order
    return p.a + v if order == 0 else v


__all__ = ["LegPath", "PathPiece"]
