"""Throughput of a sweep of 600-s island cases (1000 cases within 10 minutes on
2 cores).

The cases: wind seeds x {normal, extreme} x {mppt, f-reg, p-reg, c-reg} at beta0 3.3 deg
(MPPT at the thesis's 0 deg, -1), 22 % island, 600 s, synthetic wind with the band check
off (so that every case is simulated, none rejected).  The sweep is run from scratch into a
temporary folder (or ``--out``) with :func:`wtcontrol.runs.sweep.run_sweep`: local worker
processes (``--workers``, default all cores) or a Dask scheduler (``--scheduler``;
``--local-cluster N`` starts a ``distributed.LocalCluster`` of N worker processes).  The
wall time includes worker start-up, wind synthesis, simulation, metrics and writing every
result file and the table.

    python benchmarks/bench_sweep.py [--cases 1000] [--workers 2] [--local-cluster 2]
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time

from wtcontrol.core.names import REGULATORS
from wtcontrol.runs.sweep import run_sweep, sweep_from_mapping

LIMIT_S = 600.0  # the sweep requirement: 1000 cases within 10 minutes
GOAL_S = 8.0  # the performance goal: 1000 cases within 8 s on 2 cores


def spec_for(n_cases: int, duration: float = 600.0):
    n_seeds = max(1, math.ceil(n_cases / (2 * len(REGULATORS))))
    groups = [{"seed": {"start": 0, "stop": n_seeds}, "kind": ["normal", "extreme"],
               "regulator": [r], "beta0": [-1.0 if r == "mppt" else 3.3]}
              for r in REGULATORS]
    spec = sweep_from_mapping({"name": "bench_sweep",
                               "base": {"duration": duration, "case": "22%",
                                        "wind": {"kind": "normal", "band": False}},
                               "factors": groups})
    return spec.subset([c.id for c in spec.cases[:n_cases]])


def _cpu_s() -> float:
    """CPU seconds of this process (with ``--workers 1`` it runs every case itself: on a
    shared machine a steadier measure of the work than the wall time)."""
    t = os.times()
    return t.user + t.system


def main(n_cases: int = 100, workers: int | None = None, scheduler: str | None = None,
         local_cluster: int = 0, out: str | None = None, duration: float = 600.0) -> dict:
    spec = spec_for(n_cases, duration)
    tmp = None if out else tempfile.TemporaryDirectory(prefix="wtcontrol_bench_sweep_")
    out_dir = out or tmp.name
    cluster = None
    try:
        if local_cluster:
            from distributed import LocalCluster

            cluster = LocalCluster(n_workers=local_cluster, threads_per_worker=1,
                                   processes=True, dashboard_address=None,
                                   scheduler_kwargs={"dashboard_address": ":0"})
            scheduler = cluster.scheduler_address
        c0 = _cpu_s()
        t0 = time.perf_counter()
        frame = run_sweep(spec, out_dir, scheduler=scheduler, workers=workers)
        wall = time.perf_counter() - t0
        cpu = _cpu_s() - c0
    finally:
        if cluster is not None:
            cluster.close()
        if tmp is not None:
            tmp.cleanup()
    n = len(frame)
    where = (f"Dask LocalCluster, {local_cluster} worker processes" if local_cluster
             else f"Dask scheduler {scheduler}" if scheduler
             else f"local, {workers or os.cpu_count()} processes")
    per_1000 = wall / n * 1000
    status = frame["status"].value_counts().to_dict()
    print(f"{n} cases of {duration:g}-s island runs ({where}): {wall:.1f} s wall, "
          f"{n / wall:.1f} cases/s, {wall / n * 1e3:.0f} ms per case; "
          f"mean compute per case {frame['wall_s'].mean() * 1e3:.0f} ms; status {status}")
    if not scheduler and workers == 1:
        print(f"CPU time (one process runs every case): {cpu:.1f} s, "
              f"{cpu / n * 1e3:.0f} ms per case (load {os.getloadavg()[0]:.1f})")
    print(f"-> 1000 cases: {per_1000:.0f} s (limit {LIMIT_S:.0f} s on 2 cores: "
          f"{'met' if per_1000 <= LIMIT_S else 'NOT met'}; performance goal {GOAL_S:.0f} s: "
          f"{'met' if per_1000 <= GOAL_S else 'NOT met'})")
    return {"cases": n, "wall_s": wall, "per_1000_s": per_1000, "where": where,
            "status": status, "cpu_s": cpu if not scheduler else float("nan")}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=100, help="number of cases (default 100)")
    ap.add_argument("--workers", type=int, default=None, help="local processes (default: "
                    "all cores)")
    ap.add_argument("--scheduler", default=None, help="Dask scheduler address")
    ap.add_argument("--local-cluster", type=int, default=0, metavar="N",
                    help="start a Dask LocalCluster with N worker processes")
    ap.add_argument("--out", default=None, help="keep the results in this folder")
    ap.add_argument("--duration", type=float, default=600.0, help="[s] per case")
    a = ap.parse_args()
    main(a.cases, a.workers, a.scheduler, a.local_cluster, a.out, a.duration)
