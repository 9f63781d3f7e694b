"""Speed of a 600-s closed-turbine-loop run with a 1-s wind series (goal: >= 300x real time).

Prints, for each path, the wall time (median of repeats), the ratio to real time and the
ratio to the python-control interconnected baseline in the same run, and the largest
deviation from a tight-tolerance reference (rotor speed [pu], power [pu]).

    python benchmarks/bench_turbine.py [--repeat 5]
"""

from __future__ import annotations

import argparse

import numpy as np
from _timing import timed
from scipy.integrate import solve_ivp

from wtcontrol.models.turbine import build_turbine
from wtcontrol.models.wind import reference_series
from wtcontrol.simulation import SolverPolicy, simulate

T_END = 600.0



def main(repeat: int = 3) -> list[dict]:
    asm = build_turbine()
    wind = reference_series("normal")
    inputs = {"v": wind}
    simulate(asm, inputs, 10.0)  # compile the kernels (numba caches them on disk)
    ref = simulate(asm, inputs, T_END, policy=SolverPolicy(method="DOP853", rtol=1e-10,
                                                            atol=1e-12))
    rows = []

    def add(label, fn, n):
        wall, res = timed(fn, n)
        dev_w = float(np.max(np.abs(np.interp(ref.t, res.t, res["omega"]) - ref["omega"])))
        dev_p = float(np.max(np.abs(np.interp(ref.t, res.t, res["P_g"]) - ref["P_g"])))
        rows.append({"path": label, "wall_s": wall, "x_real_time": T_END / wall,
                     "dev_omega_pu": dev_w, "dev_P_pu": dev_p})

    add("interconnect, BDF (python-control)",
        lambda: simulate(asm, inputs, T_END, path="interconnect",
                         policy=SolverPolicy(method="BDF")), 1)
    add("interconnect, LSODA (python-control)",
        lambda: simulate(asm, inputs, T_END, path="interconnect"), 1)
    add("fused nlsys, LSODA (python-control)",
        lambda: simulate(asm, inputs, T_END, path="fused"), repeat)
    add("fast: compiled fused RHS + DP5 (default)",
        lambda: simulate(asm, inputs, T_END), repeat)

    # plain scipy.integrate.solve_ivp of the same equations, fused in plain Python
    lay = asm.layout
    p = lay.pack_params(asm.params)
    w = np.zeros(lay.nw)
    x0, _ = asm.equilibrium({"v": float(wind.v[0])}, asm.params)
    t_out = np.arange(0, T_END + 1e-9, 0.1)

    def plain():
        def f(t, x):
            dx = np.empty(lay.nx)
            lay.rhs_into(x, np.array([np.interp(t, wind.t, wind.v)]), p, w, dx)
            return dx

        sol = solve_ivp(f, (0, T_END), x0, method="LSODA", t_eval=t_out, rtol=1e-6,
                        atol=1e-8, max_step=1.0)

        class R:  # minimal result for the deviation check
            t = sol.t

            def __getitem__(self, k):
                return sol.y[lay.state_names.index({"omega": "rotor_omega",
                                                    "P_g": "conv_P_g"}[k])]
        return R()

    add("plain solve_ivp, Python-fused RHS, LSODA", plain, 1)
    base = rows[0]["wall_s"]
    print(f"600-s turbine run, 1-s wind ({wind.name}); reference DOP853 rtol 1e-10")
    print(f"{'path':44s} {'wall [s]':>9s} {'x real':>8s} {'x base':>7s} "
          f"{'|dω| [pu]':>10s} {'|dP| [pu]':>10s}")
    for r in rows:
        r["x_baseline"] = base / r["wall_s"]
        print(f"{r['path']:44s} {r['wall_s']:9.3f} {r['x_real_time']:8.0f} "
              f"{r['x_baseline']:7.1f} {r['dev_omega_pu']:10.2e} {r['dev_P_pu']:10.2e}")
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    main(ap.parse_args().repeat)
