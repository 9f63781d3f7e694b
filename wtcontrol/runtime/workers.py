"""Local worker processes for the sweeps and the studies: a safe start method, one BLAS
thread per worker.

* Start method: ``forkserver`` where the platform has it, else ``spawn``.  ``fork`` copies
  a parent that may be running numba's or OpenBLAS's threads (a forked child inherits their
  locks but not the threads: it can deadlock), and is deprecated for multi-threaded
  parents since Python 3.12.
* Threads: two worker processes whose small linear-algebra calls (the eigenvalues for the
  step cap, the wind filters) each woke two OpenBLAS threads on two cores ran every case
  about twice as slowly as one process alone.
  Every worker limits each loaded BLAS/OpenMP library to one thread with threadpoolctl,
  once at start and again after its first cases (libraries that load later, e.g.
  slycot's, are caught then).  Dask's nanny already sets ``OPENBLAS_NUM_THREADS=1``.
* Freed memory: Dask's nanny also starts every worker with ``MALLOC_TRIM_THRESHOLD_=65536``
  (its ``distributed.nanny.pre-spawn-environ``), which fixes glibc's malloc thresholds at
  64 KiB (trim) and 128 KiB (mmap): each array of a case's traces is then mapped from the
  kernel and handed back when freed, ~2 400 page faults and ~4 ms of system time per 600-s
  island case, more than half the case's own ~6 ms.  A case process whose environment sets
  a smaller trim threshold than :data:`MALLOC_TRIM_THRESHOLD` raises both thresholds again
  on its first case (:func:`keep_freed_memory`, glibc only).
* One pool for a run of studies: inside :func:`shared_pool` (``wtcontrol reproduce``) every
  :func:`process_pool` of at most its size is a view of one pool, so the studies do not each
  start their workers (~2 s of both cores per pool: importing python-control and wtcontrol,
  loading the kernels).  A view's ``shutdown`` waits for or cancels only its own tasks.
  A worker that dies (killed, out of memory) breaks the pool for the study it served --
  whose tasks fail with ``BrokenProcessPool``, reported as that study's failure -- and the
  next view to submit replaces it with a new pool, so later studies still run.
* Stopping: a run that is abandoned (an error, Ctrl-C, ``wtcontrol``'s SIGTERM handler)
  kills its workers (:func:`terminate`) instead of waiting for their tasks, so that no
  worker goes on computing or writing results after the command has exited.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import weakref
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import wait as _wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager

__all__ = ["process_pool", "shared_pool", "shared_view", "running", "terminate",
           "terminate_all", "limit_threads", "in_worker", "keep_freed_memory", "START_METHOD",
           "MALLOC_TRIM_THRESHOLD", "MALLOC_MMAP_THRESHOLD"]

#: the start method of wtcontrol's local worker processes
START_METHOD = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"

_STATE = {"worker": False, "limited_calls": 0, "malloc_checked": False}

#: glibc's trim threshold for a case process [bytes] (freed memory at the top of the heap
#: kept for the next case up to this size): 64 MiB, chosen as twice
#: :data:`MALLOC_MMAP_THRESHOLD`, the ratio glibc's own dynamic rule keeps (mallopt(3))
MALLOC_TRIM_THRESHOLD = 64 << 20
#: glibc's mmap threshold for a case process [bytes] (larger blocks are mapped from the
#: kernel one by one): 32 MiB, chosen as glibc's own upper limit of its dynamic threshold on
#: 64-bit systems (DEFAULT_MMAP_THRESHOLD_MAX, mallopt(3)); a 600-s case's largest arrays
#: are ~1-2 MB
MALLOC_MMAP_THRESHOLD = 32 << 20


def keep_freed_memory() -> bool:
    """Undo a small malloc trim threshold set by this process's environment.

    A ``MALLOC_TRIM_THRESHOLD_`` below :data:`MALLOC_TRIM_THRESHOLD` in the environment
    (Dask's nanny sets 65536 for every worker) switches off glibc's adaptive thresholds:
    every large array is then mapped and unmapped by the kernel.  This sets the trim and
    mmap thresholds to :data:`MALLOC_TRIM_THRESHOLD` and :data:`MALLOC_MMAP_THRESHOLD`
    (``mallopt``).  Nothing happens without such a variable, or outside glibc.

    Returns
    -------
    bool
        True if the thresholds were set.
    """
    import platform

    raw = os.environ.get("MALLOC_TRIM_THRESHOLD_", "").strip()
    try:
        if not raw or int(raw) >= MALLOC_TRIM_THRESHOLD:
            return False
    except ValueError:
        return False
    if platform.system() != "Linux" or platform.libc_ver()[0] != "glibc":
        return False
    import ctypes

    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    m_trim_threshold, m_mmap_threshold = -1, -3  # glibc's <malloc.h>
    ok = mallopt(m_trim_threshold, MALLOC_TRIM_THRESHOLD) == 1
    return bool(mallopt(m_mmap_threshold, MALLOC_MMAP_THRESHOLD) == 1 and ok)


def limit_threads(n: int = 1) -> None:
    """Limit every loaded BLAS and OpenMP library of this process to ``n`` threads.

    Parameters
    ----------
    n : int, optional
        The number of threads; default 1.
    """
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=n)


def _init() -> None:
    _STATE["worker"] = True
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"  # for libraries that load after this point
    import numpy  # noqa: F401 - load numpy's BLAS now, so that it is limited below
    import scipy.linalg  # noqa: F401 - and scipy's

    limit_threads(1)


def in_worker() -> bool:
    """Whether this is a worker process of :func:`process_pool`.

    The first three calls in a worker also limit the libraries loaded since it started (the
    case code loads them) to one thread.  The first call in any process (a Dask worker
    too) raises malloc thresholds its environment set low (:func:`keep_freed_memory`).

    Returns
    -------
    bool
        True in a worker process.
    """
    if not _STATE["malloc_checked"]:
        _STATE["malloc_checked"] = True
        keep_freed_memory()
    if _STATE["worker"] and _STATE["limited_calls"] < 3:
        _STATE["limited_calls"] += 1
        limit_threads(1)
    return _STATE["worker"]


_SHARED: dict = {}


class _PoolView:
    """A caller's share of the :func:`shared_pool`: ``submit`` as the pool's, ``shutdown``
    (and leaving a ``with`` block) waits for or cancels this view's tasks only."""

    def __init__(self, pool: ProcessPoolExecutor):
        self._pool = pool
        self._futures: list = []

    def submit(self, fn, /, *args, **kwargs):
        try:
            fut = self._pool.submit(fn, *args, **kwargs)
        except BrokenProcessPool:  # a worker died serving an earlier task
            shared = _SHARED.get("pool")
            if shared is None:  # the shared_pool block has ended: nothing to replace
                raise
            if shared is self._pool:  # the first view to notice starts the new pool
                shared = _SHARED["pool"] = _new_pool(_SHARED["workers"])
                self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = shared
            fut = shared.submit(fn, *args, **kwargs)
        self._futures.append(fut)
        return fut

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        if cancel_futures:
            for fut in self._futures:
                fut.cancel()
        if wait:
            _wait(self._futures)

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.shutdown(wait=True)


def process_pool(workers: int):
    """A pool of worker processes, each limited to one BLAS thread.

    Parameters
    ----------
    workers : int
        The number of processes.

    Returns
    -------
    concurrent.futures.ProcessPoolExecutor or view
        A new pool started with :data:`START_METHOD`; inside :func:`shared_pool` of at
        least ``workers`` processes, a view of that pool (``submit``, ``shutdown`` and
        ``with`` as the pool's, for its own tasks only).
    """
    shared = _SHARED.get("pool")
    if shared is not None and workers <= _SHARED["workers"]:
        return _PoolView(shared)
    return _new_pool(workers)


def terminate(pool) -> None:
    """Stop a pool now, for a run being abandoned (an error, Ctrl-C, SIGTERM).

    Its queued tasks are cancelled and its worker processes killed, so that none goes on
    computing -- or writing result files -- after the caller has stopped (a plain
    ``shutdown`` lets each worker finish its task: a whole side study in ``wtcontrol
    reproduce``).  A view of the shared pool cancels its own tasks only; the pool's owner
    (:func:`shared_pool`) stops the workers.

    Parameters
    ----------
    pool : concurrent.futures.ProcessPoolExecutor or view
        A pool or view from :func:`process_pool`.
    """
    if isinstance(pool, _PoolView):
        pool.shutdown(wait=False, cancel_futures=True)
        return
    _POOLS.discard(pool)
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(timeout=5.0)


@contextmanager
def running(pool, *, wait: bool = True, cancel: bool = False):
    """The pool's lifetime for one run, as a context manager: ``with running(pool):``.

    The pool is shut down on leaving the block, and stopped by :func:`terminate` if the
    block raises (an error, Ctrl-C, SIGTERM), so that no worker goes on with an abandoned
    run (an executor's own ``with`` waits for every queued task instead).

    Parameters
    ----------
    pool : concurrent.futures.ProcessPoolExecutor, view or None
        A pool or view from :func:`process_pool`; None (a run without workers): nothing to
        manage.
    wait : bool, optional
        Wait for the pool's tasks on leaving the block.
    cancel : bool, optional
        Cancel the queued tasks on leaving the block.

    Yields
    ------
    concurrent.futures.ProcessPoolExecutor, view or None
        ``pool``.
    """
    try:
        yield pool
    except BaseException:
        if pool is not None:
            terminate(pool)
        raise
    if pool is not None:
        pool.shutdown(wait=wait, cancel_futures=cancel)


def shared_view() -> _PoolView | None:
    """A view of the :func:`shared_pool` when one is running.

    For work that pays off in other processes only when their workers are already up.

    Returns
    -------
    view or None
        A view of the shared pool (``submit``, ``shutdown`` and ``with`` for its own tasks);
        None outside :func:`shared_pool`.
    """
    shared = _SHARED.get("pool")
    return None if shared is None else _PoolView(shared)


#: every pool started here and not yet stopped (see :func:`terminate_all`)
_POOLS: weakref.WeakSet = weakref.WeakSet()


def _new_pool(workers: int) -> ProcessPoolExecutor:
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context(START_METHOD),
                               initializer=_init)
    _POOLS.add(pool)
    return pool


def terminate_all() -> None:
    """Stop every pool this process started (:func:`terminate`) and the compile helpers.

    The command line's last word on Ctrl-C or SIGTERM, which may arrive anywhere (also
    between starting a pool and the ``try`` that would stop it); it also stops the
    cold-start compile helper (:mod:`wtcontrol.runtime.precompile`) if one is running.
    """
    import sys

    for pool in list(_POOLS):
        terminate(pool)
    if "wtcontrol.runtime.precompile" in sys.modules:
        sys.modules["wtcontrol.runtime.precompile"]._stop_helpers()


@contextmanager
def shared_pool(workers: int):
    """One pool for a run of studies, as a context manager.

    Within the block every :func:`process_pool` of at most ``workers`` processes is a view
    of one pool, started on entry and shut down on exit (stopped if the block raises).
    Nested use keeps the outer pool; fewer than 2 workers start none.

    Parameters
    ----------
    workers : int
        The number of processes of the shared pool.

    Yields
    ------
    None
        Nothing: the block's :func:`process_pool` calls find the pool.
    """
    if _SHARED.get("pool") is not None or workers < 2:
        yield
        return
    _SHARED.update(pool=_new_pool(workers), workers=workers)
    try:
        yield
    except BaseException:
        pool = _SHARED["pool"]  # the one started here, or its replacement
        _SHARED.clear()
        terminate(pool)
        raise
    pool = _SHARED["pool"]
    _SHARED.clear()
    pool.shutdown(wait=True, cancel_futures=True)
