"""Local worker processes for the sweeps and the studies: a safe start method, one BLAS
thread per worker.

* Start method: ``forkserver`` where the platform has it, else ``spawn``.  ``fork`` copies
  a parent that may be running numba's or OpenBLAS's threads (a forked child inherits their
  locks but not the threads: it can deadlock), and is deprecated for multi-threaded
  parents since Python 3.12.
* Threads: two worker processes whose small linear-algebra calls (the eigenvalues for the
  step cap, the wind filters) each woke two OpenBLAS threads on two cores ran every case
  ~2x slower than one process alone (measured: 97 against 46 ms per 600-s island case).
  Every worker limits each loaded BLAS/OpenMP library to one thread with threadpoolctl,
  once at start and again after its first cases (libraries that load later, e.g.
  slycot's, are caught then).  Dask's nanny already sets ``OPENBLAS_NUM_THREADS=1``.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor

__all__ = ["process_pool", "limit_threads", "in_worker", "START_METHOD"]

#: the start method of wtcontrol's local worker processes
START_METHOD = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"

_STATE = {"worker": False, "limited_calls": 0}


def limit_threads(n: int = 1) -> None:
    """Limit every loaded BLAS and OpenMP library of this process to ``n`` threads."""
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
    """True in a worker process of :func:`process_pool`.  The first three calls in a worker
    also limit the libraries loaded since it started (the case code loads them)."""
    if _STATE["worker"] and _STATE["limited_calls"] < 3:
        _STATE["limited_calls"] += 1
        limit_threads(1)
    return _STATE["worker"]


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes started with :data:`START_METHOD`, each limited to
    one BLAS thread."""
    return ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context(START_METHOD),
                               initializer=_init)
