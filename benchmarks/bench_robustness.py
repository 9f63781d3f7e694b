"""Run time of the robustness map: a medium map measured, the full map estimated.

Runs :func:`wtcontrol.studies.robustness.main` on a Latin hypercube of ``--points`` points x
``--seeds`` seed pairs of 600-s runs into a fresh temporary folder (or ``--out``), in this
process (``--workers 1``, the default, so that the CPU time of every case -- wind fields,
coherence factoring, simulation, metrics, result files -- is this process's own and can be
measured with ``time.process_time`` whatever else loads the machine), and prints

* the wall and CPU time, the cases, the CPU time per case;
* the full map's estimate: CPU per case x the full map's cases / cores (an idle machine;
  the full map shares a wind field between the ~57 runs of a point and seed pair as the
  medium map does, so the per-case cost carries over; the coherence factoring of a new farm
  spacing, ~3 s per geometry, is amortised here over few points, so the estimate is on the
  high side).  The kernels are compiled before the clock starts.

    python benchmarks/bench_robustness.py [--points 4] [--seeds 2] [--cores 2]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time

from wtcontrol.studies import robustness as study


def main(points: int = 4, seeds: int = 2, cores: int = 2, out: str | None = None,
         workers: int = 1) -> dict:
    tmp = None if out else tempfile.TemporaryDirectory(prefix="wtcontrol_bench_robust_")
    out_dir = out or tmp.name
    # compile (or load) the kernels first: a one-off cost of a new source fingerprint that
    # the full map pays once, not per case
    from wtcontrol import build_island, island_inputs, simulate

    for reg in ("mppt", "f-reg", "p-reg", "c-reg"):
        asm = build_island(regulator=reg)
        simulate(asm, island_inputs(asm, 8.5), 5.0)
    c0, t0 = time.process_time(), time.perf_counter()
    r = study.main(out=out_dir, points=points, seeds=seeds, duration=600.0, workers=workers,
                   progress=False, make_figures=False)
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    n = r["ran_now"]
    full = study.full_cases_estimate()
    res = {"points": points, "seeds": seeds, "cases": r["cases"], "ran": n, "wall_s": wall,
           "cpu_s": cpu, "cpu_per_case_s": cpu / max(n, 1), "full_cases": full,
           "full_estimate_s": cpu / max(n, 1) * full / cores, "cores": cores,
           "note": "CPU measured in this process (workers=1)" if workers == 1 else
                   "workers > 1: CPU of the worker processes not counted; use wall_s"}
    if tmp is not None:
        tmp.cleanup()
    return res


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=4)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--cores", type=int, default=2, help="cores of the machine to estimate for")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    res = main(a.points, a.seeds, a.cores, a.out)
    print(json.dumps(res, indent=2))
    print(f"medium map: {res['ran']} runs, {res['cpu_s']:.0f} s CPU ({res['cpu_per_case_s'] * 1000:.0f}"
          f" ms per run), {res['wall_s']:.0f} s wall; full map ({res['full_cases']} runs) on "
          f"{res['cores']} idle cores: about {res['full_estimate_s'] / 3600:.1f} h")
