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
        return tuple(np.ascontiguousarray(x.T) for x in _table_derivatives(table, s, orders))

    def derivatives_by_joint(
        self, s: np.ndarray, orders: tuple[int, ...] = (0, 1, 2, 3)
    ) -> tuple[np.ndarray, ...]:
        """:meth:`derivatives`, each transposed: shape (4, n), one row per joint (the
        layout numpy computes fastest in; the same values)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        table = self._table
        if table is None:
            return tuple(x.T for x in self._derivatives_by_piece(s, orders))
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
    """A path's pieces as arrays, one column per piece (:func:`_table_derivatives`).

    Attributes:
        s0, s1: Parameter interval of each piece, shape (k,).
        a: Start joint vectors, shape (4, k).
        d: End minus start, shape (4, k).
        length: s1 − s0, shape (k,).
        powers: length**order for order 0..3, shape (4, k) (Python's float power, as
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

    @cached_property
    def forms(self) -> frozenset[int]:
        """The forms of the pieces."""
        return frozenset(self.form.tolist())

    @cached_property
    def inner_s0(self) -> np.ndarray:
        """Starts of the pieces after the first, contiguous: the piece of a point is how
        many of them lie at or before it."""
        return np.ascontiguousarray(self.s0[1:])

    @cached_property
    def columns(self) -> np.ndarray:
        """Every per-piece value as one (15, k) array, gathered for all points at once: s0,
        length, lift4, form, d (4 rows), a (4 rows), length**1..3."""
        rows = [self.s0, self.length, self.lift4, self.form, self.d, self.a, self.powers[1:]]
        return np.vstack(rows).astype(float)

    @cached_property
    def end(self) -> float:
        """Past this parameter a point lies beyond the last piece (1e-12 after its end)."""
        return float(self.s1[-1] + 1e-12)

    @staticmethod
    def of(pieces: tuple[PathPiece, ...]) -> _PieceTable:
        lengths = [p.s1 - p.s0 for p in pieces]
        return _PieceTable(
            np.array([p.s0 for p in pieces], dtype=float),
            np.array([p.s1 for p in pieces], dtype=float),
            np.ascontiguousarray(np.array([p.a for p in pieces], dtype=float).T),
            np.ascontiguousarray(np.array([p.b - p.a for p in pieces], dtype=float).T),
            np.array(lengths, dtype=float),
            np.array([[L**o for L in lengths] for o in range(4)], dtype=float),
            np.array([4.0 * p.lift if p.kind != "line" else 0.0 for p in pieces]),
            np.array([3 if p.kind != "line" else _EASE.get(p.ease, 2) for p in pieces]),
        )


def _table_derivatives(
    tab: _PieceTable, s: np.ndarray, orders: tuple[int, ...]
) -> tuple[np.ndarray, ...]:
    """:meth:`LegPath.derivatives_by_joint` for pieces laid end to end, all pieces in one
    vectorised pass, each result (4, n).

    The same formulas as :func:`_piece`, operation for operation (the results are equal to
    the last bit): each point takes the piece it lies in (the first piece also before its
    start, the last one up to 1e-12 past its end; zeros beyond).
    """
    k = np.searchsorted(tab.inner_s0, s, side="right")
    at = tab.columns.take(k, axis=1)  # every per-piece value of each point in one gather
    s0, length, c, form = at[:4]
    d, a, powers = at[_D_ROWS], at[_A_ROWS], at[_POWER_ROWS]
    sig = np.minimum(np.maximum((s - s0) / length, 0.0), 1.0)
    # The forms present among the pieces decide what the points need.
    forms = tab.forms
    any_transit = eased = False
    if 3 in forms:
        transit = form == 3
        any_transit = bool(transit.any())
    if 1 in forms or 2 in forms:
        eased_out, eased_in = form == 1, form == 2
        eased = bool(eased_out.any() or eased_in.any())
    beyond = s > tab.end
    any_beyond = bool(beyond.any())
    zero = np.zeros_like(sig)
    plain = (sig, np.ones_like(sig), zero, zero)  # u(σ) of a plain line and its derivatives
    outs = []
    for order in orders:
        u = _line_u(order, sig, eased_out, eased_in) if eased else plain[order]
        if any_transit:
            u = np.where(transit, _TRANSIT_H[order](sig), u)
        v = d * u
        if any_transit:
            col = v[2]
            lift = _LIFT[order](c, sig)
            v[2] = np.where(transit, col - lift if order == 0 else col + lift, col)
        out = a + v if order == 0 else v / powers[order - 1]
        if any_beyond:  # past the last piece: zeros
            out[:, beyond] = 0.0
        outs.append(out)
    return tuple(outs)


def _line_u(order: int, sig: np.ndarray, out: np.ndarray, into: np.ndarray) -> np.ndarray:
    """u(σ) of :func:`_line`, derivative ``order``, per point: eased ``out``, ``into``, else
    plain."""
    if order == 0:
        return np.select([out, into], [sig * (2 - sig), sig * sig], sig)
    if order == 1:
        return np.select([out, into], [2 - 2 * sig, 2 * sig], np.ones_like(sig))
    if order == 2:
        full = np.full_like
        return np.select([out, into], [full(sig, -2.0), full(sig, 2.0)], np.zeros_like(sig))
    return np.zeros_like(sig)


_D_ROWS = slice(4, 8)
_A_ROWS = slice(8, 12)
_POWER_ROWS = slice(12, 15)
"""Rows of :attr:`_PieceTable.columns` after s0, length, lift4 and form: d = b − a, the start
vector a, and length**1..3."""


_TRANSIT_H = (
    lambda sig: sig * sig * (3 - 2 * sig),
    lambda sig: 6 * sig * (1 - sig),
    lambda sig: 6 - 12 * sig,
    lambda sig: np.full_like(sig, -12.0),
)
"""h(σ) of a transit and its derivatives (:func:`_piece`)."""
_LIFT = (
    lambda c, sig: c * sig * (1 - sig),
    lambda c, sig: -c * (1 - 2 * sig),
    lambda c, sig: 2 * c,
    lambda c, sig: 0 * sig,
)
"""The J3 lift term of a transit and its derivatives (subtracted at order 0, else added)."""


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
