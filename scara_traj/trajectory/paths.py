"""A leg's blended geometric path q(s) as data: its pieces (straight lines and lifted
transits) and their derivatives up to order 3. How a leg's path is built is
:mod:`scara_traj.timing.paths`."""

from __future__ import annotations

from dataclasses import dataclass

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
