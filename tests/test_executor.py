"""The one map of every sweep: equal results in input order on every executor, lost pieces
recomputed (a dead pool worker, a dead Dask worker), an unreachable scheduler refused."""

from __future__ import annotations

import functools
import os
from concurrent.futures import ThreadPoolExecutor

import pytest

from scara_traj.executor import (
    LocalPool,
    SchedulerError,
    SerialExecutor,
    SweepError,
    executor_from_args,
    map_ordered,
)
from scara_traj.parallel import parallel_map


def _square(x: int) -> int:
    return x * x


def _fail_on_seven(x: int) -> int:
    if x == 7:
        raise ValueError("seven")
    return x


def _die_once(item: tuple[int, str]) -> int:
    """Kills its worker process the first time it sees 3 (a marker file remembers)."""
    x, marker = item
    if x == 3 and not os.path.exists(marker):
        with open(marker, "w"):
            pass
        os._exit(1)
    return x * x


def _always_die(x: int) -> int:
    os._exit(1)


@functools.cache
def _cache():
    from scara_traj import Workcell, load_cell, load_robot
    from scara_traj.data import bundled_path
    from scara_traj.timing import LegCache
    from scara_traj.validate import limit_set

    work = Workcell.build(
        load_robot(bundled_path("cobra_s350.yaml")), load_cell(bundled_path("tictactoe.yaml"))
    )
    return LegCache(work, "toppra", limit_set(work, 1.0))


def _leg_time(pair: tuple[str, str]) -> float:
    """Duration of the carrying leg between two locations, toppra [s]."""
    from scara_traj.planner import make_leg, place_of

    cache = _cache()
    a, b = (place_of(cache.work, n) for n in pair)
    return cache.leg_duration(make_leg(a, b, src_down=True, dst_down=True, carrying=True))


PAIRS = [("s1,1", "c1"), ("s2,3", "c5"), ("c9", "s1,5"), ("s2,5", "c7"), ("c2", "s2,1")]


def test_every_executor_gives_the_serial_list():
    items = list(range(23))
    serial = [x * x for x in items]
    assert map_ordered(_square, items, workers=1) == serial
    assert map_ordered(_square, items, workers=2, chunksize=3) == serial
    with ThreadPoolExecutor(3) as ex:
        assert map_ordered(_square, items, ex, chunksize=2) == serial
    with SerialExecutor() as ex:
        assert map_ordered(_square, items, ex) == serial
    with LocalPool(2) as ex:
        assert map_ordered(_square, items, ex, chunksize=1) == serial
        assert parallel_map(_square, items, executor=ex) == serial
    assert map_ordered(_square, [], workers=2) == []


def test_progress_counts_every_item():
    seen: list[tuple[int, int]] = []
    with ThreadPoolExecutor(2) as ex:
        map_ordered(_square, range(10), ex, chunksize=3, progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (10, 10)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)


def test_the_first_failing_piece_raises():
    for ex in (SerialExecutor(), ThreadPoolExecutor(2)):
        with ex, pytest.raises(ValueError, match="seven"):
            map_ordered(_fail_on_seven, range(12), ex, chunksize=2)
    with pytest.raises(ValueError, match="workers"):
        map_ordered(_square, [1, 2], workers=0)


def test_a_dead_pool_worker_has_its_pieces_recomputed(tmp_path):
    marker = str(tmp_path / "died")
    items = [(x, marker) for x in range(8)]
    with LocalPool(2) as ex:
        out = map_ordered(_die_once, items, ex, chunksize=1)
    assert os.path.exists(marker)  # the worker did die once
    assert out == [x * x for x in range(8)]


def test_pieces_lost_on_every_retry_raise_a_sweep_error():
    with LocalPool(2) as ex, pytest.raises(SweepError, match="lost"):
        map_ordered(_always_die, [1, 2], ex, chunksize=1, retries=1)


def test_an_unreachable_scheduler_is_one_clear_error():
    pytest.importorskip("distributed")
    with (
        pytest.raises(SchedulerError, match="127.0.0.1:9"),
        executor_from_args("tcp://127.0.0.1:9", timeout_s=1.0),
    ):
        pass


@pytest.mark.slow
def test_dask_local_cluster_equals_the_process_pool(tmp_path):
    distributed = pytest.importorskip("distributed")
    pool = map_ordered(_leg_time, PAIRS, workers=2, chunksize=1)
    assert map_ordered(_leg_time, PAIRS, workers=1) == pool
    with (
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        assert map_ordered(_leg_time, PAIRS, client, chunksize=1) == pool
        with client.get_executor() as ex:
            assert map_ordered(_leg_time, PAIRS, ex, chunksize=2) == pool
        # A worker that dies mid-sweep: the scheduler reruns its pieces elsewhere.
        marker = str(tmp_path / "died")
        items = [(x, marker) for x in range(8)]
        out = map_ordered(_die_once, items, client, chunksize=1)
        assert os.path.exists(marker)
        assert out == [x * x for x in range(8)]


def _prefilled(executor) -> list[tuple[float, list[float]]]:
    """Twelve all-games legs timed by :func:`timing.prefill` (toppra, no store) on
    ``executor`` (None: the local pool): each leg's duration and its mid-leg joint state."""
    from scara_traj import Workcell, load_cell, load_robot
    from scara_traj.bench_games import all_games_legs
    from scara_traj.data import bundled_path
    from scara_traj.timing import LegCache, prefill
    from scara_traj.validate import limit_set

    work = Workcell.build(
        load_robot(bundled_path("cobra_s350.yaml")), load_cell(bundled_path("tictactoe.yaml"))
    )
    cache = LegCache(work, "toppra", limit_set(work, 1.0), store=False)
    legs = all_games_legs(work)[::17][:12]
    assert prefill([(cache, legs)], workers=2, executor=executor) == len(legs)
    assert cache.computed == len(legs)  # all timed by the workers: none left for this process
    out = []
    for leg in legs:
        traj = cache.leg(leg)
        mid = traj.sample([traj.duration_s / 2])
        out.append((traj.duration_s, [*mid.q[0].tolist(), *mid.qd[0].tolist()]))
    return out


def _worker_caches() -> int:
    from scara_traj.timing import worker

    return len(worker._CACHES)


@pytest.mark.slow
def test_prefill_gives_the_same_legs_on_the_pool_and_a_dask_cluster():
    distributed = pytest.importorskip("distributed")
    pool = _prefilled(None)
    with SerialExecutor() as ex:
        assert _prefilled(ex) == pool
    with (
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        assert _prefilled(client) == pool
        # The legs were timed on the cluster's workers (their per-process caches exist).
        assert any(client.run(_worker_caches).values())
