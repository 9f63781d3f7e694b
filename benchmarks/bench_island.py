"""Speed of a 600-s island run (Sec. 6.1, 22 % case) with a 1-s wind series and a load step,
through the plain interconnected path and the fast path.

Prints, for each path and solver, the wall time (median of repeats), the ratio to real time
and to the fastest interconnected run that meets the accuracy bounds, and the largest
deviation from a tight-tolerance reference (DOP853, rtol 1e-10) of the island frequency
[mHz], of the wind power [% of the farm's 61.5 MVA] and of the hydro units' powers [% of
each unit's rating] -- bounds 1 mHz and 0.1 % (SolverPolicy).  Goal: the fast path at least
10x faster than the interconnected path with its best solver and at least 2000x real time.

    python benchmarks/bench_island.py [--regulator f-reg] [--wind normal] [--repeat 5]
                                      [--solvers BDF LSODA RK45]
"""

from __future__ import annotations

import argparse

import numpy as np
from _timing import timed

from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.models.wind import reference_series
from wtcontrol.simulation import SolverPolicy, simulate

T_END = 600.0
BOUNDS = {"df_mHz": 1.0, "dPw_pct": 0.1, "dPh_pct": 0.1}



def main(regulator: str = "f-reg", repeat: int = 5, wind_name: str = "normal",
         solvers=("BDF", "LSODA", "RK45")) -> list[dict]:
    asm = build_island(regulator=regulator, case="22%")
    wind = reference_series(wind_name)
    p0 = asm.meta["p_load_MW"]
    inputs = island_inputs(asm, wind, {"steps": [(0.0, p0), (300.0, p0 + 5.0)]})
    simulate(asm, {**inputs, "P_load": p0}, 10.0)  # compile the kernels (cached on disk)
    ref = simulate(asm, inputs, T_END, policy=SolverPolicy(method="DOP853", rtol=1e-10,
                                                            atol=1e-12))
    base = asm.meta["base_MVA"]
    units = asm.meta["units"]
    default = SolverPolicy()
    rows = []

    def add(label, path, policy, n):
        wall, res = timed(lambda: simulate(asm, inputs, T_END, path=path, policy=policy), n)
        dev = {"df_mHz": float(np.max(np.abs(res["f_Hz"] - ref["f_Hz"]))) * 1e3,
               "dPw_pct": float(np.max(np.abs(res["P_wind"] - ref["P_wind"]))) / base * 100,
               "dPh_pct": max(float(np.max(np.abs(res[f"P_h{i}"] - ref[f"P_h{i}"])))
                              / res.params[f"h{i}_rating"] for i in units) * 100}
        ok = res.ok and all(dev[k] <= BOUNDS[k] for k in BOUNDS)
        rows.append({"path": path, "label": label, "method": policy.method_for(path),
                     "wall_s": wall, "x_real_time": T_END / wall, **dev, "within": ok,
                     "status": res.status, "repeat": n})

    for m in solvers:
        add(f"interconnect, {m} (python-control)", "interconnect",
            SolverPolicy(method=m), 1)
    add("fused nlsys, LSODA (python-control)", "fused", default, max(1, repeat // 2))
    add("fast: compiled RHS + compiled BS23 (default)", "fast", default, repeat)
    add("fast: compiled RHS + compiled DP5", "fast", SolverPolicy(method="DP5"), repeat)
    add("fast: compiled RHS + Jacobian, LSODA (scipy)", "fast",
        SolverPolicy(method="LSODA"), repeat)
    add("fast: compiled RHS + Jacobian, BDF (scipy)", "fast", SolverPolicy(method="BDF"),
        repeat)

    ic = [r for r in rows if r["path"] == "interconnect" and r["within"]]
    best = min(ic, key=lambda r: r["wall_s"]) if ic else None
    rtol, atol = default.tolerances(default.method_for("fast", asm))
    print(f"600-s island run ({asm.name}, {asm.layout.nx} states), 1-s wind ({wind.name}), "
          f"+5 MW load at 300 s; default rtol {rtol:g}, atol {atol:g}; "
          "reference DOP853 rtol 1e-10")
    print(f"{'path':46s} {'wall [s]':>9s} {'x real':>8s} {'x best ic':>9s} "
          f"{'df [mHz]':>9s} {'dPw [%]':>8s} {'dPh [%]':>8s}")
    for r in rows:
        r["x_best_interconnect"] = best["wall_s"] / r["wall_s"] if best else float("nan")
        print(f"{r['label']:46s} {r['wall_s']:9.3f} {r['x_real_time']:8.0f} "
              f"{r['x_best_interconnect']:9.1f} {r['df_mHz']:9.4f} {r['dPw_pct']:8.4f} "
              f"{r['dPh_pct']:8.4f}" + ("" if r["within"] else "  ** outside the bounds **")
              + ("" if r["status"] == "ok" else f"  ({r['status']})"))
    fast = next(r for r in rows if r["label"].startswith("fast: compiled RHS + compiled BS23"))
    if best:
        met = fast["x_best_interconnect"] >= 10 and fast["x_real_time"] >= 2000 and fast["within"]
        print(f"fast path {fast['x_real_time']:.0f}x real time, "
              f"{fast['x_best_interconnect']:.0f}x the best interconnected run "
              f"({best['method']}, {best['wall_s']:.1f} s); goal >= 10x and >= 2000x: "
              f"{'met' if met else 'NOT met'}")
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--regulator", default="f-reg")
    ap.add_argument("--wind", default="normal", choices=["normal", "extreme"])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--solvers", nargs="+", default=["BDF", "LSODA", "RK45"],
                    help="solvers tried on the interconnected path")
    args = ap.parse_args()
    main(args.regulator, args.repeat, args.wind, tuple(args.solvers))
