"""Local worker processes (issue 10, item 5): a safe start method, one BLAS thread each."""

from __future__ import annotations

import os

import pytest

from wtcontrol import _workers


def _blas_threads() -> list[int]:
    from threadpoolctl import threadpool_info

    _workers.in_worker()
    return [d["num_threads"] for d in threadpool_info() if d.get("user_api") == "blas"]


def test_start_method_is_not_fork() -> None:
    assert _workers.START_METHOD in ("forkserver", "spawn")
    with _workers.process_pool(1) as pool:
        assert pool._mp_context.get_start_method() == _workers.START_METHOD


def test_workers_run_one_blas_thread() -> None:
    with _workers.process_pool(2) as pool:
        counts = [pool.submit(_blas_threads).result() for _ in range(2)]
    for c in counts:
        assert c and all(n == 1 for n in c), counts


def _pid() -> int:
    import time

    time.sleep(0.05)
    return os.getpid()


def test_shared_pool_serves_every_study_from_one_set_of_workers() -> None:
    """Inside shared_pool (wtcontrol reproduce) each process_pool is a view of one pool: the
    same worker processes serve every view, a view's shutdown leaves the pool running, and
    outside the block process_pool starts its own workers again (issue 13)."""
    from concurrent.futures import ProcessPoolExecutor

    with _workers.shared_pool(2):
        with _workers.process_pool(2) as a:
            pids_a = {f.result() for f in [a.submit(_pid) for _ in range(6)]}
        b = _workers.process_pool(2)
        pids_b = {f.result() for f in [b.submit(_pid) for _ in range(6)]}
        b.shutdown(wait=True, cancel_futures=True)
        c = _workers.process_pool(2)  # still usable after both views shut down
        pids_c = {c.submit(_pid).result()}
        assert not isinstance(a, ProcessPoolExecutor)
        assert len(pids_a | pids_b | pids_c) <= 2  # the same two workers throughout
        larger = _workers.process_pool(3)  # more workers than the shared pool: its own
        assert isinstance(larger, ProcessPoolExecutor)
        larger.shutdown()
    fresh = _workers.process_pool(2)
    try:
        assert isinstance(fresh, ProcessPoolExecutor)
        assert fresh.submit(_pid).result() not in pids_a | pids_b | pids_c
    finally:
        fresh.shutdown()


def _die() -> None:
    os._exit(3)  # a worker killed mid-task (the OOM killer, a segfault)


def test_a_dead_worker_does_not_break_the_studies_after_it() -> None:
    """Inside shared_pool a worker that dies breaks the pool for the tasks in flight (they
    fail with BrokenProcessPool: that study's failure), and the next study's view gets a
    new pool instead of failing too."""
    from concurrent.futures.process import BrokenProcessPool

    with _workers.shared_pool(2):
        a = _workers.process_pool(2)
        with pytest.raises(BrokenProcessPool):
            a.submit(_die).result(timeout=120)
        b = _workers.process_pool(2)
        assert b.submit(_pid).result(timeout=120) != os.getpid()
        assert a.submit(_pid).result(timeout=120) > 0  # the broken view recovers too
        b.shutdown()
