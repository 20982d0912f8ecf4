"""The vectorised path evaluation (all pieces and orders in one pass) and the chain rule of
:class:`PathSegment` agree to the last bit with their straightforward references: the path
evaluated piece by piece, and the path sampled through its (n, 4) derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from scara_traj.trajectory import PathSegment
from scara_traj.trajectory.paths import LegPath, PathPiece


def random_path(rng: np.random.Generator) -> LegPath:
    """Pieces laid end to end, of every kind and ease, each of random length and ends."""
    kinds = [("line", "none"), ("line", "out"), ("line", "in"), ("transit", "none")]
    n = int(rng.integers(1, 6))
    s0, q = 0.0, rng.uniform(-1, 1, 4)
    pieces = []
    for i in rng.integers(0, len(kinds), n):
        kind, ease = kinds[i]
        s1 = s0 + float(rng.uniform(0.05, 2.0))
        b = q + rng.uniform(-1, 1, 4)
        lift = float(rng.uniform(0.0, 0.05)) if kind == "transit" else 0.0
        pieces.append(PathPiece(s0, s1, kind, q, b, lift, ease))
        s0, q = s1, b
    return LegPath(tuple(pieces), s0, tuple(p.s0 for p in pieces[1:]))


def path_points(rng: np.random.Generator, path: LegPath, n: int) -> np.ndarray:
    """Random parameters along ``path``, its junctions and ends, and a few just outside."""
    end = path.length
    inside = rng.uniform(0.0, end, n)
    edges = [0.0, end, end + 1e-13, end + 1e-11, -0.1, end + 0.5, *path.junctions]
    return rng.permutation(np.concatenate([inside, edges]))


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal shape, dtype and bytes (signed zeros included)."""
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("seed", range(40))
def test_vectorised_path_equals_piece_by_piece(seed):
    rng = np.random.default_rng(seed)
    path = random_path(rng)
    assert path._table is not None
    for n in (0, 1, 7, 300):
        s = path_points(rng, path, n)
        reference = path._derivatives_by_piece(s, (0, 1, 2, 3))
        for order in range(4):
            assert same_bits(path.derivatives(s)[order], reference[order])
            assert same_bits(path(s, order), reference[order])
            assert same_bits(path.derivatives_by_joint(s)[order], reference[order].T.copy())
        assert same_bits(path.derivatives(s, (2, 0))[1], reference[0])


class _DerivativesOnly:
    """A path offering only :meth:`LegPath.derivatives` (the (n, 4) chain rule)."""

    def __init__(self, path: LegPath):
        self.path = path

    def __call__(self, s: np.ndarray, order: int = 0) -> np.ndarray:
        return self.path(s, order)

    def derivatives(self, s: np.ndarray) -> tuple[np.ndarray, ...]:
        return self.path.derivatives(s)


@pytest.mark.parametrize("seed", range(20))
def test_path_segment_sample_equals_its_n_by_4_chain_rule(seed):
    rng = np.random.default_rng(100 + seed)
    path = random_path(rng)
    grid = np.unique(np.concatenate([[0.0, path.length], rng.uniform(0, path.length, 30)]))
    sd = rng.uniform(0.0, 3.0, len(grid))
    fast = PathSegment.from_velocities(path, grid, sd)
    plain = PathSegment.from_velocities(_DerivativesOnly(path), grid, sd)
    d = fast.duration_s
    t = np.concatenate([rng.uniform(-0.1, d + 0.1, 200), fast.times, [0.0, d, np.nan]])
    for got, want in zip(fast.sample(t), plain.sample(t), strict=True):
        assert got.flags.c_contiguous
        assert same_bits(got, want)
