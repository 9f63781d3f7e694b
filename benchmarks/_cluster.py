"""A Dask cluster as on a real machine room, on this host: a scheduler and workers as
processes of their own (the ``dask scheduler`` and ``dask worker`` commands), talking over
TCP -- what :func:`wtcontrol.runs.sweep.run_sweep` reaches with ``--scheduler``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager


@contextmanager
def tcp_cluster(n_workers: int, timeout: float = 120.0, processes: dict | None = None):
    """``with tcp_cluster(2) as address:`` -- a scheduler on 127.0.0.1 and ``n_workers``
    single-threaded worker processes, each under its nanny (as ``dask worker`` and
    dask-jobqueue start them); stopped on leaving the block.

    ``processes``, if given, is filled with the cluster's processes as ``psutil.Process``
    lists by role -- ``"scheduler"``, ``"nanny"``, ``"worker"`` -- for their CPU times."""
    from distributed import Client

    tmp = tempfile.mkdtemp(prefix="wtcontrol_cluster_")
    sfile = os.path.join(tmp, "scheduler.json")
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler",
                               "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--dashboard-address", ":0",
                               "--scheduler-file", sfile], **quiet)]
    try:
        t0 = time.monotonic()
        while not os.path.exists(sfile):
            if time.monotonic() - t0 > timeout:
                raise RuntimeError("the Dask scheduler did not start")
            time.sleep(0.2)
        time.sleep(0.2)
        with open(sfile) as fh:
            address = json.load(fh)["address"]
        for _ in range(n_workers):
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads",
                 "1", "--nworkers", "1", "--no-dashboard", "--memory-limit", "0"], **quiet))
        with Client(address, timeout=timeout) as client:
            client.wait_for_workers(n_workers, timeout=timeout)
        if processes is not None:
            import psutil

            nannies = [psutil.Process(p.pid) for p in procs[1:]]
            processes.update(scheduler=[psutil.Process(procs[0].pid)], nanny=nannies,
                             worker=[c for n in nannies for c in n.children(recursive=True)])
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
