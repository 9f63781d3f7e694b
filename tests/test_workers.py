"""Local worker processes (issue 10, item 5): a safe start method, one BLAS thread each."""

from __future__ import annotations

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
