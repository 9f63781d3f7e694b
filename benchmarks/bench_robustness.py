"""The robustness map's cost model: the figures of ``MEASURED_COSTS`` from a sampled real map.

Runs :func:`wtcontrol.studies.robustness.main` on a Latin hypercube of ``--points`` points x
``--seeds`` seed pairs of 600-s runs on ``--workers`` local worker processes (default 4 x 20
on 2, every point with all the full map's seed pairs, as the full map runs) into a fresh
temporary folder (or ``--out``), with the result cache off, and prints

* the wall time and the controlling process's CPU time: in all, and over the runs
  (``run_sweep``: the jobs sent, the records collected, the batch files, the table) per case
  (``client_cpu_s``);
* from the CPU time of every case inside the workers (``cpu_s`` of its record, in the order
  the workers ran them): the mean of the cases that found their wind made (``sim_cpu_s``),
  the extra of a case that made its wind (``field_cpu_s``), and of one that made the first
  wind of its geometry in its process (``coherence_cpu_s``: the coherence's factoring);
* the ``MEASURED_COSTS`` these give and the full map's estimate from them
  (:func:`wtcontrol.studies.robustness.full_time_components`), beside the one of the code's
  figures.

    python benchmarks/bench_robustness.py [--points 4] [--seeds 20] [--workers 2] [--json F]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np


def case_costs(runs: str | Path) -> dict:
    """The costs of the cases in a sweep folder's batch files (module docstring)."""
    from wtcontrol.runs.sweep import WIND_FACTORS

    folder = Path(runs) / "cases"
    files = sorted((e.stat().st_mtime_ns, e.path) for e in os.scandir(folder)
                   if e.name.endswith(".json"))
    seen_wind, seen_geo = set(), set()
    sim, field, coh = [], [], []
    for _, f in files:
        for r in json.loads(Path(f).read_text())["records"]:
            if r.get("cpu_s") is None:
                continue
            wind = {k: r["factors"].get(k) for k in WIND_FACTORS}
            geo = {k: v for k, v in wind.items() if k != "seed"}
            wk = (r["pid"], json.dumps(wind, sort_keys=True))
            gk = (r["pid"], json.dumps(geo, sort_keys=True))
            (sim if wk in seen_wind else field if gk in seen_geo else coh).append(r["cpu_s"])
            seen_wind.add(wk)
            seen_geo.add(gk)
    every = sim + field + coh
    s = float(np.mean(sim))
    f = float(np.mean(field)) - s if field else float("nan")
    c = float(np.mean(coh)) - s - (f if field else 0.0) if coh else float("nan")
    return {"cases": len(every), "mean_cpu_s": float(np.mean(every)),
            "median_cpu_s": float(np.median(every)), "sim_cpu_s": s, "field_cpu_s": f,
            "coherence_cpu_s": c, "with_wind_made": len(field), "with_coherence": len(coh)}


def main(points: int = 4, seeds: int = 20, workers: int = 2, out: str | None = None) -> dict:
    from wtcontrol.runtime import results
    from wtcontrol.studies import robustness as study

    tmp = None if out else tempfile.TemporaryDirectory(prefix="wtcontrol_bench_robust_")
    out_dir = out or tmp.name
    from wtcontrol.runs import sweep

    spent = {}
    real = sweep.run_sweep

    def timed(*a, **kw):  # the controlling process's CPU over the runs (not the analysis)
        c = time.process_time()
        try:
            return real(*a, **kw)
        finally:
            spent["sweep_cpu_s"] = time.process_time() - c

    c0, t0 = time.process_time(), time.perf_counter()
    sweep.run_sweep = timed
    try:
        with results.disabled():
            r = study.main(out=out_dir, points=points, seeds=seeds, duration=600.0,
                           workers=workers, progress=False)
    finally:
        sweep.run_sweep = real
    total, wall = time.process_time() - c0, time.perf_counter() - t0
    n = max(r["ran_now"], 1)
    client = spent["sweep_cpu_s"]
    costs = case_costs(Path(out_dir) / "robustness" / "runs")
    measured = {k: round(costs[k], 4) for k in ("sim_cpu_s", "field_cpu_s")}
    measured["coherence_cpu_s"] = round(costs["coherence_cpu_s"], 3)
    measured["client_cpu_s"] = round(client / n, 4)
    code = dict(study.MEASURED_COSTS)
    est_code = study.full_time_components(workers)
    study.MEASURED_COSTS.update(measured)
    try:
        est_now = study.full_time_components(workers)
    finally:
        study.MEASURED_COSTS.clear()
        study.MEASURED_COSTS.update(code)
    res = {"points": points, "seeds": seeds, "workers": workers, "cases": r["cases"],
           "ran": r["ran_now"], "wall_s": wall, "client_cpu_s": total,
           "client_sweep_cpu_s": client, "client_cpu_per_case_s": client / n,
           "case_costs": costs, "measured": measured,
           "code": {k: v for k, v in code.items() if k != "how"},
           "full_estimate_measured_s": est_now["wall_s"],
           "full_estimate_code_s": est_code["wall_s"], "load_average": os.getloadavg()}
    if tmp is not None:
        tmp.cleanup()
    return res


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=4)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=None)
    ap.add_argument("--json", default=None, help="also write the result to this file")
    a = ap.parse_args()
    res = main(a.points, a.seeds, a.workers, a.out)
    print(json.dumps(res, indent=2))
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=2) + "\n")
    cc = res["case_costs"]
    print(f"sampled map: {res['ran']} runs in {res['wall_s']:.1f} s on {res['workers']} workers "
          f"(load {res['load_average'][0]:.1f}); per case inside the workers mean "
          f"{cc['mean_cpu_s'] * 1e3:.2f} ms CPU, median {cc['median_cpu_s'] * 1e3:.2f} ms; "
          f"the client {res['client_cpu_per_case_s'] * 1e3:.2f} ms a case over the runs, "
          f"{res['client_cpu_s']:.1f} s CPU in all")
    print(f"measured costs {res['measured']} (the code's: {res['code']}); full map "
          f"(228 000 runs) on {res['workers']} cores: ~{res['full_estimate_measured_s'] / 60:.1f} "
          f"min from these, ~{res['full_estimate_code_s'] / 60:.1f} min from the code's")
