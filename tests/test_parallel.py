"""The process-pool map: equal to the serial map, in input order, errors propagated."""

from __future__ import annotations

import os

import pytest

from scara_traj.parallel import chunk_size, default_workers, parallel_map

_STATE: dict[str, int] = {}


def _square(x: int) -> int:
    return x * x


def _init(offset: int) -> None:
    _STATE["offset"] = offset


def _shifted(x: int) -> tuple[int, int]:
    return x + _STATE["offset"], os.getpid()


def _fail_on_seven(x: int) -> int:
    if x == 7:
        raise ValueError("seven")
    return x


def test_parallel_equals_serial():
    items = list(range(57))
    serial = [_square(x) for x in items]
    assert parallel_map(_square, items, workers=1) == serial
    assert parallel_map(_square, items, workers=2) == serial
    assert parallel_map(_square, iter(items), workers=2, chunksize=5) == serial
    assert parallel_map(_square, [], workers=2) == []


def test_initializer_runs_in_every_worker_and_serially():
    items = list(range(20))
    par = parallel_map(_shifted, items, workers=2, chunksize=1, initializer=_init, initargs=(3,))
    assert [v for v, _ in par] == [x + 3 for x in items]
    _STATE.clear()
    ser = parallel_map(_shifted, items, workers=1, initializer=_init, initargs=(5,))
    assert [v for v, _ in ser] == [x + 5 for x in items]
    assert {pid for _, pid in ser} == {os.getpid()}


def test_errors_propagate():
    for workers in (1, 2):
        with pytest.raises(ValueError, match="seven"):
            parallel_map(_fail_on_seven, range(12), workers=workers)
    with pytest.raises(ValueError, match="workers"):
        parallel_map(_square, [1], workers=0)
    with pytest.raises(ValueError, match="chunksize"):
        parallel_map(_square, [1], workers=2, chunksize=0)


def test_sizes():
    assert default_workers() == (os.cpu_count() or 1)
    assert chunk_size(100, 2) == 13
    assert chunk_size(0, 2) == 1
    assert chunk_size(3, 8) == 1
