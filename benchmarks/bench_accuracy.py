"""Accuracy of the solver settings on the 600-s island cases.

For each case -- the Sec. 6.4 set: MPPT at the thesis's 0° (beta0 = -1) and f-reg, P-reg,
c-reg at 3.3°, in the normal and the extreme reference wind, 22 % island (``--case 36%``
adds the Sec. 6.5 island) -- a tight-tolerance reference is computed on the fast path
(DOP853, rtol 1e-10, atol 1e-12; cross-checked against Radau at the same tolerance), and
every other run is compared with it on the 0.1-s output grid:

* ``df``   max |f - f_ref| [mHz]                       (bound: 1 mHz)
* ``dPw``  max |P_wind - P_wind,ref| / S_farm [%]      (bound: 0.1 % of rating, 61.5 MVA)
* ``dPh``  max over the hydro units of max |P_hi - P_hi,ref| / S_i [%]   (bound: 0.1 %)

Runs: the default policy on the fast path (compiled BS23, rtol 1e-5) and on the reference
path (python-control interconnect, LSODA, rtol 1e-6); then a tolerance scan rtol = 1e-3 ... 1e-6
(atol = rtol / 100) for BS23, DP5, LSODA and the compiled Rosenbrock-W ROS34PW2 on the fast path
(with ``--scan-interconnect`` also on the interconnect: slow, ~30 s per run).  The default tolerances of
:class:`wtcontrol.simulation.SolverPolicy` are chosen from this table.

    python benchmarks/bench_accuracy.py [--case 22% 36%] [--no-interconnect] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.models.wind import reference_series
from wtcontrol.simulation import SolverPolicy, simulate

T_END = 600.0
CASES = (("mppt", -1.0), ("f-reg", 3.3), ("p-reg", 3.3), ("c-reg", 3.3))
SCAN = (1e-3, 1e-4, 1e-5, 1e-6)
BOUNDS = {"df_mHz": 1.0, "dPw_pct": 0.1, "dPh_pct": 0.1}
REFERENCE = SolverPolicy(method="DOP853", rtol=1e-10, atol=1e-12)
CROSS_CHECK = SolverPolicy(method="Radau", rtol=1e-10, atol=1e-12)


def island_cases(cases=("22%",)):
    """The accuracy cases of the islands ``cases``, normal then extreme reference wind, each
    regulator at its offset (:data:`CASES`): (case, wind, regulator, beta0, assembly, inputs,
    parameters)."""
    for case in cases:
        for wind_name in ("normal", "extreme"):
            wind = reference_series(wind_name)
            for reg, beta0 in CASES:
                asm = build_island(regulator=reg, case=case)
                yield (case, wind_name, reg, beta0, asm, island_inputs(asm, wind),
                       {"pitch_beta0": beta0})


def deviations(asm, res, ref) -> dict[str, float]:
    """Largest deviations of ``res`` from ``ref`` (same output grid)."""
    if res.t.shape != ref.t.shape or not np.allclose(res.t, ref.t):
        raise RuntimeError(f"{asm.name}: runs on different grids ({res.status}, {ref.status})")
    base = asm.meta["base_MVA"]
    dph = max(float(np.max(np.abs(res[f"P_h{i}"] - ref[f"P_h{i}"]))) / res.params[f"h{i}_rating"]
              for i in asm.meta["units"])
    return {"df_mHz": float(np.max(np.abs(res["f_Hz"] - ref["f_Hz"]))) * 1e3,
            "dPw_pct": float(np.max(np.abs(res["P_wind"] - ref["P_wind"]))) / base * 100,
            "dPh_pct": dph * 100}


def main(cases=("22%",), interconnect: bool = True, scan_interconnect: bool = False,
         json_path: str | None = None, methods=("BS23", "DP5", "LSODA", "ROS34PW2")) -> list[dict]:
    runs = [("fast", "default (BS23)", SolverPolicy())]
    if interconnect:
        runs.append(("interconnect", "default (LSODA)", SolverPolicy()))
    for rtol in SCAN:
        for method in methods:
            runs.append(("fast", f"{method} rtol {rtol:.0e}",
                         SolverPolicy(method=method, rtol=rtol, atol=rtol / 100)))
        if scan_interconnect:
            runs.append(("interconnect", f"LSODA rtol {rtol:.0e}",
                         SolverPolicy(rtol=rtol, atol=rtol / 100)))
    default = SolverPolicy()
    tols = "; ".join(f"{m} rtol {r:g}, atol {a:g}" for m in ("BS23", "LSODA")
                     for r, a in [default.tolerances(m)])
    print(f"600-s island cases; reference {REFERENCE.method} rtol {REFERENCE.rtol:g}; "
          f"default policy {tols}; bounds: "
          f"{BOUNDS['df_mHz']} mHz, {BOUNDS['dPw_pct']} % of rating")
    rows = []
    for case, wind_name, reg, beta0, asm, inputs, prm in island_cases(cases):
        simulate(asm, inputs, 5.0, params=prm)  # compile (cached on disk)
        ref = simulate(asm, inputs, T_END, params=prm, policy=REFERENCE)
        chk = simulate(asm, inputs, T_END, params=prm, policy=CROSS_CHECK)
        cross = deviations(asm, chk, ref)
        label = f"{case} {wind_name:7s} {reg:5s} beta0 {beta0:+.1f}"
        print(f"\n{label}: reference {ref.status}; Radau vs DOP853 "
              f"{cross['df_mHz']:.1e} mHz, {cross['dPw_pct']:.1e} %")
        print(f"  {'path':13s} {'run':18s} {'wall [s]':>9s} {'df [mHz]':>9s} "
              f"{'dPw [%]':>9s} {'dPh [%]':>9s} {'f evals':>8s}")
        for path, name, pol in runs:
            t0 = time.perf_counter()
            res = simulate(asm, inputs, T_END, params=prm, path=path, policy=pol)
            wall = time.perf_counter() - t0
            d = deviations(asm, res, ref)
            ok = all(d[k] <= BOUNDS[k] for k in BOUNDS) and res.ok
            solver = res.meta["solver"]
            nfev = res.meta["integration"].get("nfev", 0)
            rows.append({"case": case, "wind": wind_name, "regulator": reg,
                         "beta0": beta0, "path": path, "run": name,
                         "rtol": solver["rtol"], "atol": solver["atol"],
                         "method": solver["method"], "nfev": nfev,
                         "wall_s": wall, **d, "within_bounds": ok,
                         "status": res.status})
            print(f"  {path:13s} {name:18s} {wall:9.3f} {d['df_mHz']:9.4f} "
                  f"{d['dPw_pct']:9.4f} {d['dPh_pct']:9.4f} {nfev or '':>8}"
                  + ("" if ok else "  ** outside the bounds **"))
    print("\nLargest deviation over all cases, per run (df [mHz], dPw [%], dPh [%]):")
    for path, name, _ in runs:
        sel = [r for r in rows if r["path"] == path and r["run"] == name]
        print(f"  {path:13s} {name:18s} " + "  ".join(
            f"{max(r[k] for r in sel):.4f}" for k in BOUNDS)
            + ("" if all(r["within_bounds"] for r in sel) else "  ** outside the bounds **"))
    if json_path:
        with open(json_path, "w") as fh:
            json.dump(rows, fh, indent=1)
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", nargs="+", default=["22%"], choices=["22%", "36%"])
    ap.add_argument("--no-interconnect", action="store_true",
                    help="skip the (slow) python-control reference path")
    ap.add_argument("--scan-interconnect", action="store_true",
                    help="also scan the tolerances on the interconnect (slow)")
    ap.add_argument("--json", default=None, help="write the rows to this JSON file")
    ap.add_argument("--methods", nargs="+", default=["BS23", "DP5", "LSODA", "ROS34PW2"],
                    help="fast-path methods of the tolerance scan")
    a = ap.parse_args()
    main(tuple(a.case), not a.no_interconnect, a.scan_interconnect, a.json, tuple(a.methods))
