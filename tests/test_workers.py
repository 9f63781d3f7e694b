"""Local worker processes: a safe start method, one BLAS thread each."""

from __future__ import annotations

import os
import platform
import subprocess
import sys

import pytest

from wtcontrol.runtime import workers as _workers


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
    outside the block process_pool starts its own workers again."""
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


def _sleep(s: float) -> int:
    import time

    time.sleep(s)
    return os.getpid()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie (exited, not yet reaped) counts as gone
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return True


def _wait_gone(pids, timeout: float = 10.0) -> set[int]:
    import time

    end = time.monotonic() + timeout
    left = set(pids)
    while left and time.monotonic() < end:
        left = {p for p in left if _alive(p)}
        time.sleep(0.1)
    return left


def test_terminate_kills_workers_in_the_middle_of_a_task() -> None:
    """An abandoned run stops its workers at once; shutdown() would let each finish its
    task first (a whole side study of `wtcontrol reproduce`)."""
    import time

    pool = _workers.process_pool(2)
    pids = {pool.submit(_sleep, 0.2).result() for _ in range(4)}
    pool.submit(_sleep, 120.0)
    pool.submit(_sleep, 120.0)
    time.sleep(0.5)  # both tasks running
    pids |= set(pool._processes)  # every worker the pool started
    assert len(pids) == 2
    t0 = time.monotonic()
    _workers.terminate(pool)
    assert time.monotonic() - t0 < 10.0
    assert not _wait_gone(pids), "workers still running after terminate"


def test_shared_pool_left_by_an_error_stops_its_workers() -> None:
    import time

    with pytest.raises(RuntimeError, match="abandoned"):
        with _workers.shared_pool(2):
            view = _workers.process_pool(2)
            pids = {view.submit(_sleep, 0.2).result() for _ in range(4)}
            view.submit(_sleep, 120.0)
            view.submit(_sleep, 120.0)
            time.sleep(0.3)
            pids |= set(_workers._SHARED["pool"]._processes)
            assert len(pids) == 2
            raise RuntimeError("abandoned")
    assert not _wait_gone(pids), "the shared workers outlived the block"


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="finds the run's processes in /proc")
def test_sigterm_stops_reproduce_and_every_worker(tmp_path) -> None:
    """`kill` of a running `wtcontrol reproduce` (a batch system's time limit): the command
    exits with 143 and takes its worker processes with it -- before, the side study went on
    computing and writing into the output folder after the command had gone."""
    import signal
    import subprocess
    import sys
    import uuid

    tag = uuid.uuid4().hex

    def tagged() -> set[int]:
        found = set()
        for d in os.listdir("/proc"):
            if d.isdigit():
                try:
                    with open(f"/proc/{d}/environ", "rb") as fh:
                        if f"WTCONTROL_TEST_TAG={tag}".encode() in fh.read():
                            found.add(int(d))
                except OSError:
                    pass
        return found

    env = {**os.environ, "WTCONTROL_TEST_TAG": tag}
    proc = subprocess.Popen([sys.executable, "-m", "wtcontrol.cli", "reproduce", "--quick",
                             "--out", str(tmp_path / "out")], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        # mid-run, whatever the machine's speed: after the first study's line (the side
        # process has started its study by then); counting processes instead raced the
        # run's end on a slow machine
        first = proc.stdout.readline()
        assert b"sec5_2" in first, first
        workers = tagged() - {proc.pid}
        assert len(workers) >= 2, "the side process did not start"  # + the forkserver
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=60)
        workers |= tagged() - {proc.pid}
    finally:
        if proc.poll() is None:
            proc.kill()
    out = first + out
    assert proc.returncode == 143, out.decode()[-2000:]
    assert b"terminated" in out
    assert not _wait_gone(workers, 20.0), "worker processes outlived the command"


def test_running_without_a_pool_passes_errors_through():
    """``running(None)``: a run without workers (one core) has nothing to stop."""
    from wtcontrol.runtime.workers import running

    with running(None) as pool:
        assert pool is None
    with pytest.raises(KeyError), running(None):
        raise KeyError("x")


_FAULTS = """
import resource
import numpy as np
from wtcontrol.runtime.workers import in_worker
in_worker()
a = np.ones(200_000)  # 1.6 MB, as a 600-s case's traces
del a
r0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(50):
    a = np.ones(200_000)
    del a
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - r0)
"""


@pytest.mark.skipif(not (sys.platform.startswith("linux") and platform.libc_ver()[0] == "glibc"),
                    reason="glibc's malloc thresholds")
def test_a_worker_keeps_freed_memory_under_dasks_trim_threshold() -> None:
    """Dask's nanny starts its workers with MALLOC_TRIM_THRESHOLD_=65536: without
    keep_freed_memory every 1.6-MB array is mapped anew (~390 page faults each, 50 arrays);
    a case process's first in_worker() call raises the thresholds, and the arrays reuse
    the heap (a few faults at most)."""
    env = dict(os.environ, MALLOC_TRIM_THRESHOLD_="65536")
    code_off = _FAULTS.replace("from wtcontrol.runtime.workers import in_worker",
                               "in_worker = lambda: None")
    off = int(subprocess.run([sys.executable, "-c", code_off], env=env, check=True,
                             capture_output=True, text=True).stdout)
    on = int(subprocess.run([sys.executable, "-c", _FAULTS], env=env, check=True,
                            capture_output=True, text=True).stdout)
    assert off > 50 * 300  # each array mapped and its pages touched anew
    assert on < 100
    # without the variable nothing is changed
    from wtcontrol.runtime.workers import keep_freed_memory

    if "MALLOC_TRIM_THRESHOLD_" not in os.environ:
        assert keep_freed_memory() is False
