"""The performance goals in one run, each with its goal and a baseline beside it.

Rows:

1. ``island``: a 600-s island case (f-reg, 22 %, reference normal wind, +5 MW at 300 s) on
   the fast path (default policy, compiled BS23): wall time (median of ``--repeat``), ratio
   to real time and to the best python-control run *of this same run* (the interconnect
   with ``--ic-solvers``, default BDF, the fastest in ``bench_island.py``) and to the
   compiled DP5 (the default before), and the largest frequency deviation from a DOP853
   reference (rtol 1e-10).  Goal: >= 50 000x real time, within 1 mHz.
2. ``map_case``: the cost of one robustness-map run against the island run of row 1: the
   cases of a small map (``--map-points``, ``--map-seeds``, 600 s; every regulator, wind
   kind, offset and share of the full map) run in this process as a worker runs them
   (:func:`wtcontrol.runs.sweep.run_case`, its wind synthesised, metrics, the result file
   of its batch written as the sweep's client writes it), CPU time per case (median of
   ``--map-passes`` passes) over the island run's CPU time measured between the passes.
   Baseline in the same run: the same cases each making its own wind (the pipeline before
   a worker kept its winds).  Goal: <= 1.5x.
3. ``map_full``: the full map (:data:`wtcontrol.studies.robustness.FULL`: 200 points x 20
   seed pairs, 228 000 600-s runs) *estimated* from a sampled real map, ``wtcontrol
   robustness --points P --seeds 20 --duration 600 --workers 2`` (``--map-full-points``,
   default 4: 4 560 cases; all 20 seed pairs, so that each point's systems, equilibria and
   coherence factorings are shared by as many cases as in the full map): its wall time
   scaled by 228 000 / its cases.  Baseline in the same run: row 2's warm map case times
   228 000 / 2 cores (what this row was before: it missed the per-point costs and came out
   ~1.7x low against a full map run).  Goal: <= 10 min.
4. ``reproduce_cold``: ``wtcontrol reproduce`` on an empty cache (``WTCONTROL_CACHE`` a new
   folder: every kernel compiled; the install excluded).  Goal: <= 120 s.  Baseline: 231 s
   before this work.  ``--skip-reproduce`` skips rows 4 and 5.
5. ``reproduce``: ``wtcontrol reproduce`` again on the cache row 4 filled (warm).  Goal:
   <= 15 s.  Baseline: 29 s on a quiet machine before this work (35 s in an earlier run).
6. ``stability``: ``wtcontrol stability`` (96 operating points).  Goal: <= 15 s.  Baseline:
   the wall time before the performance work (109 s).
7. ``sweep``: ``--sweep-cases`` (default 1000) 600-s island cases through
   :func:`wtcontrol.runs.sweep.run_sweep` on 2 local worker processes (``bench_sweep.py``'s
   cases), scaled to 1000 cases; baseline in the same run: the same cases handed to the
   workers one at a time (``BATCH_MAX = 1``).  Goal: <= 8 s.  The wind fields of the seeds
   are made first and the kernels compiled (both cached on disk), so that neither run pays
   for them.
8. ``farm20``: the island with 20 individual turbines, 600 s on the fast path, each turbine
   driven by its own rotor-effective wind of the coherent field, with the default
   integrator (BS23, SolverPolicy); the baselines are the aggregated farm on the same
   field's mean, and the other compiled explicit pair (DP5).  The row's figure is the
   median of the process's first ``--repeat`` runs (no warm-up: the first ones pay for the
   fresh memory of their results); beside it the first run alone and the median of three
   runs after them (the steady run of a process that runs many farm cases).
   Goal: >= 20 000x real time (5 900x before).
9. ``dask``: ``--dask-cases`` island cases (``bench_sweep.py``'s) on a Dask cluster whose
   scheduler and workers are processes of their own over TCP (``benchmarks/_cluster.py``:
   the ``dask scheduler`` and ``dask worker`` commands, each worker under its nanny), with
   1 and then 2 single-threaded workers (``--dask-repeat`` pairs, alternated; the median
   of each), the ratio of the two wall times.  Timed: :func:`run_sweep` from its call to
   its table (sending the batches, the cases, the result files, the table) on a cluster
   started and warmed before -- every worker has run one case of each system of the sweep
   (its imports and kernel loads not timed), and the client has imported its table
   libraries; the kernels are on disk from earlier runs.
   Also printed: the CPU milliseconds per case of the workers, the scheduler, the client
   (this process) and the nannies, summed over the processes of each kind (psutil): on 2
   cores every CPU second of the scheduler and the client is taken from the workers.
   Goal: >= 1.8x.

Every command runs on this machine as it is: on a shared machine the wall times carry the
other load (printed at the start and the end); the ratios of rows 2, 7 and 9 compare runs of
the same sitting.

    python benchmarks/bench_goals.py [--skip-reproduce] [--skip-stability] [--sweep-cases N]
                                     [--map-points 2] [--map-seeds 1] [--map-full-points 4]
                                     [--dask-cases 400] [--dask-repeat 1]
                                     [--only island map_case dask ...] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from _timing import timed

from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.models.wind import REFERENCE_SEEDS, reference_series, turbine_winds
from wtcontrol.simulation import SolverPolicy, simulate

T_END = 600.0
REFERENCE = SolverPolicy(method="DOP853", rtol=1e-10, atol=1e-12)
#: each goal and the wall time measured before the performance work
GOALS = {
    "island": {"goal": ">= 50 000x real time, <= 1 mHz from DOP853", "x_real": 50_000.0},
    "map_case": {"goal": "<= 1.5x the island run", "limit": 1.5},
    "map_full": {"goal": "<= 10 min on 2 cores", "limit_s": 600.0, "before_s": 1.7 * 3600},
    "reproduce_cold": {"goal": "<= 120 s (empty cache)", "limit_s": 120.0, "before_s": 231.0},
    "reproduce": {"goal": "<= 15 s (warm)", "limit_s": 15.0, "before_s": 29.0},
    "stability": {"goal": "<= 15 s", "limit_s": 15.0, "before_s": 109.0},
    "sweep": {"goal": "<= 8 s per 1000 cases", "limit_s": 8.0, "before_s": 26.0},
    "farm20": {"goal": ">= 20 000x real time", "x_real": 20_000.0},
    "dask": {"goal": ">= 1.8x from 1 to 2 workers", "limit": 1.8},
}


def _cli() -> str:
    return os.path.join(os.path.dirname(sys.executable), "wtcontrol")


def _island_case(**kw):
    asm = build_island(regulator="f-reg", case="22%", **kw)
    p0 = asm.meta["p_load_MW"]
    inputs = island_inputs(asm, reference_series("normal"),
                           {"steps": [(0.0, p0), (300.0, p0 + 5.0)]})
    simulate(asm, {**inputs, "P_load": p0}, 10.0)  # compile (cached on disk)
    return asm, inputs


def row_island(repeat: int, ic_solvers) -> dict:
    asm, inputs = _island_case()
    ref = simulate(asm, inputs, T_END, policy=REFERENCE)
    wall, res = timed(lambda: simulate(asm, inputs, T_END), repeat)
    df = float(np.max(np.abs(res["f_Hz"] - ref["f_Hz"]))) * 1e3
    dp5 = SolverPolicy(method="DP5")
    wall_dp5, res_dp5 = timed(lambda: simulate(asm, inputs, T_END, policy=dp5), repeat)
    df_dp5 = float(np.max(np.abs(res_dp5["f_Hz"] - ref["f_Hz"]))) * 1e3
    ic = {}
    for m in ic_solvers:
        t0 = time.perf_counter()
        r = simulate(asm, inputs, T_END, path="interconnect", policy=SolverPolicy(method=m))
        ic[m] = (time.perf_counter() - t0, r.ok)
    best_m, (best_s, _) = min(((m, v) for m, v in ic.items() if v[1]),
                              key=lambda kv: kv[1][0], default=("none", (math.nan, False)))
    x_real = T_END / wall
    return {"row": "island", "now": f"{wall:.3f} s, {x_real:,.0f}x real time, "
                                    f"{best_s / wall:,.0f}x python-control, df {df:.4f} mHz",
            "baseline": f"interconnect {best_m} {best_s:.1f} s ({T_END / best_s:.0f}x); "
                        f"compiled DP5 {wall_dp5:.3f} s ({T_END / wall_dp5:,.0f}x, "
                        f"{df_dp5:.4f} mHz)",
            "met": bool(x_real >= GOALS["island"]["x_real"] and df <= 1.0 and res.ok),
            "wall_s": wall, "x_real_time": x_real, "x_python_control": best_s / wall,
            "df_mHz": df, "interconnect_s": {m: v[0] for m, v in ic.items()},
            "method": res.meta["solver"]["method"], "dp5_wall_s": wall_dp5,
            "dp5_df_mHz": df_dp5}


def _timed_cli(args: list[str], env: dict | None = None) -> tuple[float, dict]:
    """The command's wall time [s] and its ``reproduce.json`` (empty for other commands)."""
    with tempfile.TemporaryDirectory(prefix="wtcontrol_goals_") as tmp:
        t0 = time.perf_counter()
        subprocess.run([_cli(), *args, "--out", os.path.join(tmp, "out")], cwd=tmp,
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                       env=None if env is None else {**os.environ, **env})
        wall = time.perf_counter() - t0
        try:
            with open(os.path.join(tmp, "out", "reproduce.json")) as fh:
                record = json.load(fh)
        except (OSError, ValueError):
            record = {}
        return wall, record


def row_command(name: str, args: list[str], env: dict | None = None, note: str = "") -> dict:
    wall, record = _timed_cli(args, env)
    g = GOALS[name]
    cached = record.get("from_cache") or {}
    n_cached = sum(v.get("cached", 0) for v in cached.values())
    n_all = n_cached + sum(v.get("computed", 0) for v in cached.values())
    if n_all:  # a reproduction: how many of its case results came from the cache
        note += f" ({n_cached} of {n_all} case results from the cache)"
    return {"row": name, "now": f"{wall:.0f} s{note}",
            "baseline": f"{g['before_s']:.0f} s before this work",
            "met": bool(wall <= g["limit_s"]), "wall_s": wall,
            "stages_s": record.get("timings_s", {}), "from_cache": cached}


def rows_reproduce() -> list[dict]:
    """Rows 4 and 5: the first ``wtcontrol reproduce`` on an empty cache, then again warm."""
    with tempfile.TemporaryDirectory(prefix="wtcontrol_goals_cache_") as cache:
        env = {"WTCONTROL_CACHE": cache}
        cold = row_command("reproduce_cold", ["reproduce", "--no-progress"], env)
        warm = row_command("reproduce", ["reproduce", "--no-progress"], env)
    return [cold, warm]


def _map_batches(points: int, seeds: int) -> list[list[dict]]:
    """The cases of a small robustness map in the batches a worker gets (``BATCH_MAX``
    cases, whole winds while they fit, as most batches of the full map)."""
    import wtcontrol.analysis.uncertainty as rb
    from wtcontrol.runs import sweep
    from wtcontrol.studies import robustness as rob

    st = rob.settings(False, points, seeds, T_END)
    X = rb.design(st["design"], st["n"], seed=rob.DESIGN_SEED)
    sd = rob.seeds_for(st["seeds"], st["duration"])
    spec = sweep.sweep_from_mapping(rob.sweep_mapping(X, sd["normal"], sd["extreme"], T_END,
                                                      st["offsets"], st["shares"]))
    return [[sweep._as_job(c) for c in b]
            for b in sweep._batches(list(spec.cases), 1, sweep.BATCH_MAX)]


def _map_jobs(points: int, seeds: int) -> list[dict]:
    """The cases of a small robustness map, in the order a worker gets them."""
    return [j for b in _map_batches(points, seeds) for j in b]


def row_map(points: int, seeds: int, passes: int) -> list[dict]:
    """Rows 2 and 3: CPU per robustness-map case against the island run, and the full map
    estimated from it."""
    from pathlib import Path

    from wtcontrol.runs import sweep
    from wtcontrol.studies.robustness import full_cases_estimate

    batches = _map_batches(points, seeds)
    jobs = [j for b in batches for j in b]
    asm, inputs = _island_case()

    def island_cpu() -> float:
        c0 = time.process_time()
        simulate(asm, inputs, T_END)
        return time.process_time() - c0

    def one_pass(tmp: str, own_wind: bool) -> float:
        sweep._WINDS.clear()
        c0 = time.process_time()
        for b in batches:
            recs = []
            for j in b:
                if own_wind:
                    sweep._WINDS.clear()
                recs.append(sweep.run_case(j, sweep._ASSEMBLIES))
            sweep._write_batch(Path(tmp), recs)  # the client's one file per batch
        return (time.process_time() - c0) / len(jobs)

    new, old, isl = [], [], []
    with tempfile.TemporaryDirectory(prefix="wtcontrol_goals_map_") as tmp:
        one_pass(tmp, False)  # kernels loaded, systems built
        for _ in range(passes):
            isl += [island_cpu() for _ in range(10)]
            new.append(one_pass(tmp, False))
            old.append(one_pass(tmp, True))
    isl_s, new_s, old_s = (float(np.median(x)) for x in (isl, new, old))
    n_full = full_cases_estimate()
    full_s, full_old_s = n_full * new_s / 2, n_full * old_s / 2
    g = GOALS["map_full"]
    return [
        {"row": "map_case", "now": f"{new_s * 1e3:.1f} ms CPU a case, {new_s / isl_s:.2f}x "
                                   f"the island run ({isl_s * 1e3:.1f} ms; {len(jobs)} cases)",
         "baseline": f"each case making its own wind {old_s * 1e3:.1f} ms, "
                     f"{old_s / isl_s:.2f}x (~4x before this work)",
         "met": bool(new_s / isl_s <= GOALS["map_case"]["limit"]), "case_cpu_s": new_s,
         "island_cpu_s": isl_s, "baseline_case_cpu_s": old_s, "cases": len(jobs)},
        {"row": "map_full", "now": f"~{full_s / 60:.0f} min estimated ({n_full:,} cases x "
                                   f"{new_s * 1e3:.1f} ms / 2 cores)",
         "baseline": f"~{full_old_s / 60:.0f} min the same way with a wind per case; "
                     f"{g['before_s'] / 3600:.1f} h before this work",
         "met": bool(full_s <= g["limit_s"]), "estimate_s": full_s,
         "baseline_estimate_s": full_old_s, "cases": n_full},
    ]


def row_map_full(points: int, warm_estimate_s: float | None) -> dict:
    """Row 3: the full map estimated from a sampled real map of ``points`` points and all
    20 seed pairs (its wall time scaled by the full map's cases over its own)."""
    from wtcontrol.studies.robustness import full_cases_estimate

    with tempfile.TemporaryDirectory(prefix="wtcontrol_goals_fullmap_") as tmp:
        out = os.path.join(tmp, "out")
        t0 = time.perf_counter()
        subprocess.run([_cli(), "robustness", "--points", str(points), "--seeds", "20",
                        "--duration", str(T_END), "--workers", "2", "--no-progress",
                        "--out", out], cwd=tmp, check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        with open(os.path.join(out, "robustness", "summary.json")) as fh:
            summary = json.load(fh)
    cases = int(summary["cases"])
    n_full = full_cases_estimate()
    full_s = wall * n_full / cases
    g = GOALS["map_full"]
    warm = ("" if warm_estimate_s is None else
            f"~{warm_estimate_s / 60:.0f} min from the warm map case (row 2 x cases / 2 "
            "cores); ")
    return {"row": "map_full",
            "now": f"~{full_s / 60:.1f} min estimated ({points} points x 20 seed pairs, "
                   f"{cases:,} cases, {wall:.1f} s, scaled to {n_full:,})",
            "baseline": f"{warm}{g['before_s'] / 3600:.1f} h before this work",
            "met": bool(full_s <= g["limit_s"]), "estimate_s": full_s,
            "sample_wall_s": wall, "sample_cases": cases, "cases": n_full,
            "warm_case_estimate_s": warm_estimate_s}


def _cpu_s(procs) -> float:
    """The CPU seconds (user + system) of some ``psutil.Process`` es."""
    return sum(sum(p.cpu_times()[:2]) for p in procs)


def _warm_dask(client, spec) -> None:
    """One case of each system of ``spec`` on every worker of ``client``'s cluster (each
    pinned to its worker), so that the timed sweep finds every worker with its imports
    done and every system's kernels loaded; and the client's table libraries imported
    (pandas, pyarrow: ~0.5 s of CPU, once per client process)."""
    import wtcontrol.runs.sweep as sweep

    sweep._import_table_libraries()

    first = {}
    for c in spec.cases:
        first.setdefault(sweep._system_key(c), c)
    batch = [c.to_dict() for c in first.values()]
    futs = [client.submit(sweep.run_cases, batch, workers=[w], pure=False)
            for w in client.scheduler_info()["workers"]]
    for recs in client.gather(futs):
        assert all(r["status"] == "ok" for r in recs), recs


def row_dask(n_cases: int, repeat: int = 1) -> dict:
    """Row 9: the same island cases on a Dask cluster over TCP with 1, then 2 workers
    (``repeat`` pairs, alternated; the median of each)."""
    import bench_sweep
    import psutil
    from _cluster import tcp_cluster
    from distributed import Client

    import wtcontrol.runs.sweep as sweep

    spec = bench_sweep.spec_for(n_cases)
    runs: dict[int, list[dict]] = {1: [], 2: []}
    for n in [1, 2] * max(1, repeat):
        procs: dict = {}
        with tcp_cluster(n, processes=procs) as address, Client(address) as client, \
                tempfile.TemporaryDirectory(prefix="wtcontrol_goals_dask_") as tmp:
            _warm_dask(client, spec)
            procs["client"] = [psutil.Process()]  # this process: the client
            c0 = {k: _cpu_s(v) for k, v in procs.items()}
            t0 = time.perf_counter()
            frame = sweep.run_sweep(spec, os.path.join(tmp, "run"), scheduler=client,
                                    progress=False)
            wall = time.perf_counter() - t0
            cpu = {k: _cpu_s(v) - c0[k] for k, v in procs.items()}
            assert frame.attrs["ran"] == len(spec) and not frame.attrs["errors"]
        runs[n].append({"wall_s": wall, "cpu_s": cpu})
    med = {n: sorted(r, key=lambda x: x["wall_s"])[len(r) // 2] for n, r in runs.items()}
    wall = {n: m["wall_s"] for n, m in med.items()}
    ratio = wall[1] / wall[2]
    # how much of a core each worker had: on a loaded machine, not 1
    busy = {n: med[n]["cpu_s"]["worker"] / (n * wall[n]) for n in wall}

    def per_case(n):
        c = med[n]["cpu_s"]
        return ", ".join(f"{k} {c[k] / len(spec) * 1e3:.2f}" for k in
                         ("worker", "scheduler", "client", "nanny"))

    return {"row": "dask", "now": f"{ratio:.2f}x: 2 workers {wall[2]:.1f} s for {len(spec)} "
                                  f"cases (TCP, processes of their own; each worker "
                                  f"{busy[2]:.0%} of a core; CPU ms a case: {per_case(2)})",
            "baseline": f"1 worker {wall[1]:.1f} s ({busy[1]:.0%} of a core; CPU ms a case: "
                        f"{per_case(1)}), this run",
            "met": bool(ratio >= GOALS["dask"]["limit"]), "wall_s": wall, "ratio": ratio,
            "cpu_s": {n: med[n]["cpu_s"] for n in med}, "busy": busy,
            "pairs": [[a["wall_s"], b["wall_s"]] for a, b in zip(runs[1], runs[2], strict=True)]}


def row_sweep(n_cases: int) -> dict:
    import bench_sweep

    import wtcontrol.runs.sweep as sweep
    from wtcontrol.runs.scenario import wind_for

    spec = bench_sweep.spec_for(n_cases)
    for c in spec.cases:  # the wind fields once (cached on disk), outside both timings
        if c.factors["regulator"] == "mppt":
            wind_for(c.scenario)
    first = {}  # and every kernel compiled (cached on disk) before the first timing
    for c in spec.cases:
        first.setdefault(c.factors["regulator"], c.to_dict())
    sweep.run_cases(list(first.values()))
    out = {}
    saved = sweep.BATCH_MAX
    try:
        for label, bmax in (("one case at a time", 1), ("batches", saved)):
            sweep.BATCH_MAX = bmax
            with tempfile.TemporaryDirectory(prefix="wtcontrol_goals_sweep_") as tmp:
                t0 = time.perf_counter()
                frame = sweep.run_sweep(spec, tmp, workers=2, progress=False)
                out[label] = (time.perf_counter() - t0, frame["status"].value_counts().to_dict())
    finally:
        sweep.BATCH_MAX = saved
    now = out["batches"][0] / n_cases * 1000
    base = out["one case at a time"][0] / n_cases * 1000
    return {"row": "sweep", "now": f"{now:.1f} s per 1000 cases (batches; {n_cases} run)",
            "baseline": f"{base:.1f} s one case at a time, this run "
                        f"({GOALS['sweep']['before_s']:.0f} s before the performance work)",
            "met": bool(now <= GOALS["sweep"]["limit_s"]), "per_1000_s": now,
            "baseline_per_1000_s": base, "status": out["batches"][1]}


def row_farm20(repeat: int) -> dict:
    """20 individual turbines, each driven by its own rotor-effective wind
    from the coherent field of the normal reference seed; the baseline is the aggregated farm
    on the same field's farm mean."""
    field = turbine_winds("normal", REFERENCE_SEEDS["normal"], duration=T_END)
    asm = build_island(regulator="f-reg", case="22%", farm="individual", n_turbines=20)
    p0 = asm.meta["p_load_MW"]
    inputs = island_inputs(asm, field, {"steps": [(0.0, p0), (300.0, p0 + 5.0)]})
    simulate(asm, {**inputs, "P_load": p0}, 10.0)  # compile (cached on disk)
    walls, res = [], None
    for _ in range(repeat + 3):
        t0 = time.perf_counter()
        res = simulate(asm, inputs, T_END)
        walls.append(time.perf_counter() - t0)
    wall = float(np.median(walls[:repeat]))
    steady = float(np.median(walls[repeat:]))
    method = res.meta["solver"]["method"]  # the default for 20 turbines (SolverPolicy)
    other = "BS23" if method == "DP5" else "DP5"
    wall_o, _ = timed(lambda: simulate(asm, inputs, T_END,
                                       policy=SolverPolicy(method=other)), repeat)
    agg, ag_in = _island_case()
    wall_agg, _ = timed(lambda: simulate(agg, ag_in, T_END), repeat)
    x_real = T_END / wall
    return {"row": "farm20", "now": f"{wall:.3f} s, {x_real:,.0f}x real time "
                                    f"({asm.layout.nx} states, {method}; first run "
                                    f"{walls[0]:.3f} s, steady {steady:.3f} s = "
                                    f"{T_END / steady:,.0f}x)",
            "baseline": f"compiled {other} {wall_o:.3f} s; aggregated farm {wall_agg:.3f} s "
                        f"({agg.layout.nx} states); 5 900x before this work",
            "met": bool(x_real >= GOALS["farm20"]["x_real"] and res.ok), "wall_s": wall,
            "x_real_time": x_real, "states": asm.layout.nx, "first_s": walls[0],
            "steady_s": steady, "x_real_time_steady": T_END / steady}


def main(repeat: int = 5, ic_solvers=("BDF",), skip_reproduce: bool = False,
         skip_stability: bool = False, sweep_cases: int = 1000, only=None,
         json_path: str | None = None, map_points: int = 2, map_seeds: int = 1,
         map_passes: int = 3, dask_cases: int = 400,
         dask_repeat: int = 1, map_full_points: int = 4) -> list[dict]:
    want = set(only or GOALS)
    rows = []
    load0 = os.getloadavg()
    if "island" in want:
        rows.append(row_island(repeat, ic_solvers))
    warm_full = None
    if want & {"map_case", "map_full"}:
        got = row_map(map_points, map_seeds, map_passes)
        rows += [r for r in got if r["row"] == "map_case" and "map_case" in want]
        warm_full = next(r["estimate_s"] for r in got if r["row"] == "map_full")
    if "map_full" in want:
        rows.append(row_map_full(map_full_points, warm_full))
    if want & {"reproduce_cold", "reproduce"} and not skip_reproduce:
        rows += [r for r in rows_reproduce() if r["row"] in want]
    if "stability" in want and not skip_stability:
        rows.append(row_command("stability", ["stability"]))
    if "sweep" in want:
        rows.append(row_sweep(sweep_cases))
    if "farm20" in want:
        rows.append(row_farm20(repeat))
    if "dask" in want:
        rows.append(row_dask(dask_cases, dask_repeat))
    load1 = os.getloadavg()
    print(f"performance goals (this machine, {os.cpu_count()} cores, load average "
          f"{load0[0]:.1f} / {load0[1]:.1f} (1 / 5 min) at the start, {load1[0]:.1f} / "
          f"{load1[1]:.1f} at the end)")
    print("| what | now | baseline (same run unless said) | goal | met |")
    print("|---|---|---|---|---|")
    for r in rows:
        met = "-" if r["met"] is None else ("yes" if r["met"] else "no")
        print(f"| {r['row']} | {r['now']} | {r['baseline']} | {GOALS[r['row']]['goal']} | "
              f"{met} |")
    if json_path:
        with open(json_path, "w") as fh:
            json.dump({"load_start": load0, "load_end": load1, "rows": rows}, fh, indent=1,
                      default=str)
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--ic-solvers", nargs="+", default=["BDF"],
                    help="python-control solvers of the island baseline (default BDF)")
    ap.add_argument("--skip-reproduce", action="store_true",
                    help="skip the two `wtcontrol reproduce` rows (minutes)")
    ap.add_argument("--skip-stability", action="store_true")
    ap.add_argument("--sweep-cases", type=int, default=1000)
    ap.add_argument("--map-points", type=int, default=2)
    ap.add_argument("--map-seeds", type=int, default=1)
    ap.add_argument("--map-passes", type=int, default=3)
    ap.add_argument("--map-full-points", type=int, default=4,
                    help="design points of the sampled map (x 20 seed pairs) the full "
                         "map's row is scaled from")
    ap.add_argument("--dask-cases", type=int, default=400)
    ap.add_argument("--dask-repeat", type=int, default=1,
                    help="pairs of Dask runs (1 then 2 workers, alternated; medians)")
    ap.add_argument("--only", nargs="+", choices=list(GOALS), default=None)
    ap.add_argument("--json", default=None, help="write the rows to this JSON file")
    a = ap.parse_args()
    main(a.repeat, tuple(a.ic_solvers), a.skip_reproduce, a.skip_stability, a.sweep_cases,
         a.only, a.json, a.map_points, a.map_seeds, a.map_passes, a.dask_cases,
         a.dask_repeat, a.map_full_points)
