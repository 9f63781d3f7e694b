"""The performance goals in one run, each with its goal and a baseline beside it.

Rows:

1. ``island``: a 600-s island case (f-reg, 22 %, reference normal wind, +5 MW at 300 s) on
   the fast path (default policy, compiled BS23): wall time (median of ``--repeat``), ratio
   to real time and to the best python-control run *of this same run* (the interconnect
   with ``--ic-solvers``, default BDF, the fastest in ``bench_island.py``) and to the
   compiled DP5 (the default before), and the largest frequency deviation from a DOP853
   reference (rtol 1e-10).  Goal: >= 50 000x
   real time, within 1 mHz.
2. ``reproduce``: ``wtcontrol reproduce`` from scratch into a temporary folder (minutes;
   ``--skip-reproduce``).  Goal: <= 60 s.  Baseline: the wall time before the performance work (214 s).
3. ``stability``: ``wtcontrol stability`` (96 operating points).  Goal: <= 15 s.  Baseline:
   the wall time before the performance work (109 s).
4. ``sweep``: ``--sweep-cases`` (default 1000) 600-s island cases through
   :func:`wtcontrol.runs.sweep.run_sweep` on 2 local worker processes (``bench_sweep.py``'s
   cases), scaled to 1000 cases; baseline in the same run: the same cases handed to the
   workers one at a time (``BATCH_MAX = 1``, the pipeline before the batches).  Goal:
   <= 8 s.  The wind fields of the seeds are made first and the kernels compiled (both
   cached on disk), so that neither run pays for them.
5. ``farm20``: the island with 20 individual turbines, 600 s on the fast path, each turbine
   driven by its own rotor-effective wind of the coherent field, with the default
   integrator (DP5 from 10 individual turbines, SolverPolicy); the baselines are the
   aggregated farm on the same field's mean, and the other compiled explicit pair (BS23).
   Goal: >= 2000x real time.

Every command runs on this machine as it is: on a shared machine the wall times carry the
other load (printed).

    python benchmarks/bench_goals.py [--skip-reproduce] [--skip-stability] [--sweep-cases N]
                                     [--only island sweep ...] [--json out.json]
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
    "reproduce": {"goal": "<= 60 s", "limit_s": 60.0, "before_s": 214.0},
    "stability": {"goal": "<= 15 s", "limit_s": 15.0, "before_s": 109.0},
    "sweep": {"goal": "<= 8 s per 1000 cases", "limit_s": 8.0, "before_s": 26.0},
    "farm20": {"goal": ">= 2000x real time", "x_real": 2000.0},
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


def _timed_cli(args: list[str]) -> float:
    with tempfile.TemporaryDirectory(prefix="wtcontrol_goals_") as tmp:
        t0 = time.perf_counter()
        subprocess.run([_cli(), *args, "--out", os.path.join(tmp, "out")], cwd=tmp,
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return time.perf_counter() - t0


def row_command(name: str, args: list[str]) -> dict:
    wall = _timed_cli(args)
    g = GOALS[name]
    return {"row": name, "now": f"{wall:.0f} s",
            "baseline": f"{g['before_s']:.0f} s before the performance work",
            "met": bool(wall <= g["limit_s"]), "wall_s": wall}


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
    wall, res = timed(lambda: simulate(asm, inputs, T_END), repeat)
    method = res.meta["solver"]["method"]  # the default for 20 turbines (SolverPolicy)
    other = "BS23" if method == "DP5" else "DP5"
    wall_o, _ = timed(lambda: simulate(asm, inputs, T_END,
                                       policy=SolverPolicy(method=other)), repeat)
    agg, ag_in = _island_case()
    wall_agg, _ = timed(lambda: simulate(agg, ag_in, T_END), repeat)
    x_real = T_END / wall
    return {"row": "farm20", "now": f"{wall:.3f} s, {x_real:,.0f}x real time "
                                    f"({asm.layout.nx} states, {method})",
            "baseline": f"compiled {other} {wall_o:.3f} s; aggregated farm {wall_agg:.3f} s "
                        f"({agg.layout.nx} states)",
            "met": bool(x_real >= GOALS["farm20"]["x_real"] and res.ok), "wall_s": wall,
            "x_real_time": x_real, "states": asm.layout.nx}


def main(repeat: int = 5, ic_solvers=("BDF",), skip_reproduce: bool = False,
         skip_stability: bool = False, sweep_cases: int = 1000, only=None,
         json_path: str | None = None) -> list[dict]:
    want = set(only or GOALS)
    rows = []
    load0 = os.getloadavg()[0]
    if "island" in want:
        rows.append(row_island(repeat, ic_solvers))
    if "reproduce" in want and not skip_reproduce:
        rows.append(row_command("reproduce", ["reproduce", "--no-progress"]))
    if "stability" in want and not skip_stability:
        rows.append(row_command("stability", ["stability"]))
    if "sweep" in want:
        rows.append(row_sweep(sweep_cases))
    if "farm20" in want:
        rows.append(row_farm20(repeat))
    print(f"performance goals (this machine, {os.cpu_count()} cores, load average "
          f"{load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end)")
    print(f"| {'what':9s} | {'now':70s} | {'baseline':48s} | {'goal':42s} | met |")
    print(f"|{'-' * 11}|{'-' * 72}|{'-' * 50}|{'-' * 44}|-----|")
    for r in rows:
        met = "-" if r["met"] is None else ("yes" if r["met"] else "no")
        print(f"| {r['row']:9s} | {r['now']:70s} | {r['baseline']:48s} | "
              f"{GOALS[r['row']]['goal']:42s} | {met:3s} |")
    if json_path:
        with open(json_path, "w") as fh:
            json.dump(rows, fh, indent=1)
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--ic-solvers", nargs="+", default=["BDF"],
                    help="python-control solvers of the island baseline (default BDF)")
    ap.add_argument("--skip-reproduce", action="store_true",
                    help="skip the full `wtcontrol reproduce` (minutes)")
    ap.add_argument("--skip-stability", action="store_true")
    ap.add_argument("--sweep-cases", type=int, default=1000)
    ap.add_argument("--only", nargs="+", choices=list(GOALS), default=None)
    ap.add_argument("--json", default=None, help="write the rows to this JSON file")
    a = ap.parse_args()
    main(a.repeat, tuple(a.ic_solvers), a.skip_reproduce, a.skip_stability, a.sweep_cases,
         a.only, a.json)
