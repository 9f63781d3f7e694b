"""Wall and CPU time of the full stability report (`wtcontrol stability`,
96 operating points, goal <= 15 s; 109 s before, one quiet run, commit fa66a24).

Runs :func:`wtcontrol.studies.stability.main` into a temporary folder (or ``--out``) with
``--workers`` processes (default the study's own choice) and prints the wall time, the CPU
seconds the study counted (this process and the workers' tasks, their start-up excluded)
and the machine's load average: on a shared machine the CPU time is the comparable figure.
The first run after a source edit also compiles the kernels; run it twice.

    python benchmarks/bench_stability.py [--workers 2] [--out DIR]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

from wtcontrol.studies.stability import default_workers
from wtcontrol.studies.stability import main as stability

GOAL_S = 15.0  # the performance goal of the stability report
BASELINE_S = 109.0  # wall time before the performance work, one quiet run


def main(workers: int | None = None, out: str | None = None) -> dict:
    tmp = None if out else tempfile.TemporaryDirectory(prefix="wtcontrol_bench_stability_")
    try:
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        res = stability(out=out or tmp.name, workers=workers)
        wall = time.perf_counter() - t0
        load1 = os.getloadavg()[0]
    finally:
        if tmp is not None:
            tmp.cleanup()
    n = len(res["grid"])
    w = res["workers"]
    print(f"wtcontrol stability, {n} operating points, {w} worker process(es): {wall:.1f} s "
          f"wall, {res['cpu_s']:.1f} s CPU (load average {load0:.1f} -> {load1:.1f} on "
          f"{os.cpu_count()} cores)")
    print(f"-> goal <= {GOAL_S:g} s (baseline {BASELINE_S:g} s): "
          f"{'met' if wall <= GOAL_S else 'NOT met'} in wall time; CPU / cores "
          f"{res['cpu_s'] / max(1, min(w, os.cpu_count() or 1)):.1f} s")
    return {"wall_s": wall, "cpu_s": res["cpu_s"], "workers": w, "points": n}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=None,
                    help=f"worker processes (default {default_workers(False)})")
    ap.add_argument("--out", default=None, help="keep the report in this folder")
    a = ap.parse_args()
    main(a.workers, a.out)
