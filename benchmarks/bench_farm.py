"""Cost of the individual-turbine farm on the fast path, against the number of states.

600-s runs of the 22 % island in normal wind (the coherent field of the normal reference
seed: each turbine its own rotor-effective wind, :func:`wtcontrol.models.wind.turbine_winds`) for
1, 5, 20 and 50 individual turbines, with the aggregated farm (the thesis's, fed the same
field's farm mean) as the baseline in the same run.  Prints, per row: states, right-hand
side evaluations and steps of the compiled default integrator (BS23), wall time of
``simulate`` (median of repeats, kernels compiled and the field cached beforehand), the
ratio to real time, the cost
per right-hand side evaluation and per state and evaluation (on the process's CPU time,
which a loaded machine disturbs less than the wall time), the system time and the minor
page faults of a run (fresh memory the kernel maps and zeroes; medians), and the goal line (the
20-turbine farm at >= 20 000x real time).
``--parts`` instead times ``simulate``'s parts on the 20-turbine run of ``bench_goals.py``'s
farm20 row (a 5-MW load step at 300 s: two segments), CPU time, the median of the repeats.
``--layouts`` instead pairs the farm's two kernel layouts on that run in one process
(``individual_farm(turbine_major=True)``: turbine after turbine; the default: the turbines
by value, each statement vectorised across them), alternated ``--repeat`` times: CPU time
of ``simulate`` and of one right-hand side at t = 300 s (a compiled loop of 20 000 calls),
and a SHA-1 of each run's times, states, signals and inputs (the same for both).
``--first-runs N`` instead times the farm20 row's first N runs of this process one by one
after its 10-s compile call (as ``bench_goals.py`` runs them, no warm-up): CPU and wall
time, minor page faults and the MB of fresh memory they stand for at 4 kB a page (run with
``NUMPY_MADVISE_HUGEPAGE=0`` for that figure to hold), and the median of the first five,
the row's figure.

    python benchmarks/bench_farm.py [--regulator f-reg] [--repeat 3] [--counts 1 5 20 50]
                                    [--parts] [--layouts] [--first-runs 8]
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np
from _timing import timed

from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.models.wind import REFERENCE_SEEDS, turbine_winds
from wtcontrol.simulation import run as _run
from wtcontrol.simulation import simulate

T_END = 600.0
GOAL_X_REAL_TIME = 20_000.0  # the performance goal: 20-turbine individual farm, 600 s


def main(regulator: str = "f-reg", repeat: int = 3, counts=(1, 5, 20, 50)) -> list[dict]:
    seed = REFERENCE_SEEDS["normal"]
    rows = []

    def run(label, asm, wind, n):
        inputs = island_inputs(asm, wind)
        t0 = time.perf_counter()
        simulate(asm, inputs, 5.0)  # compile (cached on disk after the first process)
        first = time.perf_counter() - t0
        cpu, sys_s, faults = [], [], []

        def one():
            c0, r0 = time.process_time(), resource.getrusage(resource.RUSAGE_SELF)
            r = simulate(asm, inputs, T_END)
            r1 = resource.getrusage(resource.RUSAGE_SELF)
            cpu.append(time.process_time() - c0)
            sys_s.append(r1.ru_stime - r0.ru_stime)
            faults.append(r1.ru_minflt - r0.ru_minflt)
            return r

        wall, res = timed(one, repeat)
        cpu_s = float(np.median(cpu))
        st = res.meta["integration"]
        nfev = st.get("nfev", 0)
        nx = asm.layout.nx
        rows.append({"farm": label, "turbines": n, "states": nx, "nfev": nfev,
                     "method": res.meta["solver"]["method"],
                     "steps": st.get("steps", 0), "wall_s": wall, "x_real_time": T_END / wall,
                     "cpu_s": cpu_s, "x_real_time_cpu": T_END / cpu_s,
                     "sys_ms": float(np.median(sys_s)) * 1e3,
                     "page_faults": float(np.median(faults)),
                     "us_per_rhs": cpu_s / max(nfev, 1) * 1e6,
                     "ns_per_state_rhs": cpu_s / max(nfev, 1) / nx * 1e9,
                     "first_call_s": first, "status": res.status,
                     "f_std_mHz": float(np.std(res["f_Hz"])) * 1e3,
                     "nadir_Hz": float(np.min(res["f_Hz"]))})

    field20 = turbine_winds("normal", seed, T_END)
    run("aggregated (baseline)", build_island(regulator=regulator), field20, 20)
    for n in counts:
        field = field20 if n == 20 else turbine_winds("normal", seed, T_END, n_turbines=n)
        run("individual", build_island(regulator=regulator, farm="individual", n_turbines=n),
            field, n)
    return rows


def parts(repeat: int = 10) -> None:
    """CPU time of ``simulate``'s parts on the farm20 row's run (timers around them)."""
    import collections


    field = turbine_winds("normal", REFERENCE_SEEDS["normal"], duration=T_END)
    asm = build_island(regulator="f-reg", case="22%", farm="individual", n_turbines=20)
    p0 = asm.meta["p_load_MW"]
    inputs = island_inputs(asm, field, {"steps": [(0.0, p0), (300.0, p0 + 5.0)]})
    acc: collections.Counter = collections.Counter()

    def wrap(obj, name, label):
        f = getattr(obj, name)

        def timed_part(*a, **k):
            c = time.process_time()
            try:
                return f(*a, **k)
            finally:
                acc[label] += time.process_time() - c

        setattr(obj, name, timed_part)

    wrap(_run, "prepare_inputs", "inputs")
    wrap(asm, "start", "equilibrium")
    wrap(asm.fast, "jacobian", "step cap: Jacobian")
    wrap(_run, "_stable_step", "step cap: eigenvalues")
    wrap(asm.fast, "bs23", "BS23 (compiled)")
    wrap(asm, "outputs_grid", "output grid")
    wrap(_run.Result, "__init__", "Result")
    for _ in range(3):
        simulate(asm, inputs, T_END)
    per: dict = collections.defaultdict(list)
    total = []
    for _ in range(repeat):
        acc.clear()
        c = time.process_time()
        simulate(asm, inputs, T_END)
        total.append(time.process_time() - c)
        for k in ("inputs", "equilibrium", "step cap: Jacobian", "step cap: eigenvalues",
                  "BS23 (compiled)", "output grid", "Result"):
            per[k].append(acc[k])
    tot = float(np.median(total))
    print(f"20-turbine farm, 600 s, f-reg, load step at 300 s: simulate's parts, CPU time, "
          f"median of {repeat} runs")
    for k, v in per.items():
        print(f"  {k:24s} {np.median(v) * 1e3:7.2f} ms")
    rest = tot - sum(float(np.median(v)) for v in per.values())
    print(f"  {'the rest':24s} {rest * 1e3:7.2f} ms")
    print(f"  {'simulate':24s} {tot * 1e3:7.2f} ms ({T_END / tot:,.0f}x real time on CPU time)")


def layouts(regulator: str = "f-reg", repeat: int = 20) -> None:
    """The farm20 row's run on the two kernel layouts, paired in one process."""
    import functools
    import hashlib

    import numba

    from wtcontrol.models import farm

    @numba.njit
    def calls(f, x, u, p, w, dx, m):
        for _ in range(m):
            f(x, u, p, w, dx)
        return 0

    field = turbine_winds("normal", REFERENCE_SEEDS["normal"], duration=T_END)
    runs = {}
    original = farm.individual_farm
    for name, major in (("turbine after turbine", True), ("by value (default)", False)):
        farm.individual_farm = functools.partial(original, turbine_major=major)
        try:
            asm = build_island(regulator=regulator, case="22%", farm="individual",
                               n_turbines=20)
        finally:
            farm.individual_farm = original
        p0 = asm.meta["p_load_MW"]
        inputs = island_inputs(asm, field, {"steps": [(0.0, p0), (300.0, p0 + 5.0)]})
        for _ in range(3):
            r = simulate(asm, inputs, T_END)
        h = hashlib.sha1()
        for a in (r.t, r.states, r.y, r.u):
            h.update(np.ascontiguousarray(a).tobytes())
        k = int(np.searchsorted(r.t, 300.0))
        args = (np.ascontiguousarray(r.states[:, k]), np.ascontiguousarray(r.u[:, k]),
                asm.layout.pack_params(r.params), np.zeros(asm.layout.nw),
                np.zeros(asm.layout.nx))
        calls(asm.fast.rhs_c, *args, 10)
        runs[name] = (asm, inputs, args, h.hexdigest()[:16], r.meta["integration"]["nfev"])
    cpu = {k: [] for k in runs}
    rhs = {k: [] for k in runs}
    m = 20_000
    for i in range(repeat):
        for name in (list(runs) if i % 2 == 0 else list(runs)[::-1]):
            asm, inputs, args, _, _ = runs[name]
            c = time.process_time()
            simulate(asm, inputs, T_END)
            cpu[name].append(time.process_time() - c)
            c = time.process_time()
            calls(asm.fast.rhs_c, *args, m)
            rhs[name].append((time.process_time() - c) / m * 1e9)
    base = list(runs)[0]
    print(f"20-turbine farm, 600 s, {regulator}, load step at 300 s: the two kernel layouts "
          f"alternated {repeat} times in one process, CPU time (medians)")
    for name, (_, _, _, digest, nfev) in runs.items():
        ratio = np.median(np.array(cpu[name]) / np.array(cpu[base]))
        print(f"  {name:22s} simulate {np.median(cpu[name]) * 1e3:6.2f} ms "
              f"({T_END / np.median(cpu[name]):,.0f}x real time), paired ratio {ratio:.3f}; "
              f"rhs {np.median(rhs[name]):4.0f} ns (min {min(rhs[name]):.0f}); nfev {nfev}; "
              f"sha1 {digest}")


def first_runs(count: int = 8, regulator: str = "f-reg") -> None:
    """The farm20 row's first ``count`` 600-s runs of this process, one by one."""
    field = turbine_winds("normal", REFERENCE_SEEDS["normal"], duration=T_END)
    asm = build_island(regulator=regulator, case="22%", farm="individual", n_turbines=20)
    p0 = asm.meta["p_load_MW"]
    inputs = island_inputs(asm, field, {"steps": [(0.0, p0), (300.0, p0 + 5.0)]})
    simulate(asm, {**inputs, "P_load": p0}, 10.0)  # compile (cached on disk), as the row
    cpu, wall = [], []
    print(f"20-turbine farm, 600 s, {regulator}, load step at 300 s: this process's first "
          f"{count} runs (the previous run's result held while the next runs)")
    res = None
    for i in range(count):
        c, w = time.process_time(), time.perf_counter()
        r0 = resource.getrusage(resource.RUSAGE_SELF)
        res = simulate(asm, inputs, T_END)
        r1 = resource.getrusage(resource.RUSAGE_SELF)
        cpu.append(time.process_time() - c)
        wall.append(time.perf_counter() - w)
        faults = r1.ru_minflt - r0.ru_minflt
        print(f"  run {i + 1}: CPU {cpu[-1] * 1e3:6.1f} ms, wall {wall[-1] * 1e3:6.1f} ms, "
              f"sys {(r1.ru_stime - r0.ru_stime) * 1e3:5.1f} ms, {faults:5d} page faults "
              f"({faults * 4096 / 1e6:5.1f} MB at 4 kB)")
    print(f"  median of the first five: CPU {np.median(cpu[:5]) * 1e3:.1f} ms, wall "
          f"{np.median(wall[:5]) * 1e3:.1f} ms ({T_END / np.median(wall[:5]):,.0f}x real time)"
          f"; status {res.status}")


def _print(rows, regulator):
    print(f"600-s island (22 %), {regulator}, normal wind (coherent field, seed "
          f"{REFERENCE_SEEDS['normal']}), fast path (its default compiled integrator), median "
          "wall time")
    hdr = (f"{'farm':22s} {'n':>3s} {'states':>6s} {'method':>6s} {'nfev':>7s} {'steps':>6s} "
           f"{'wall [s]':>9s} "
           f"{'x real':>8s} {'cpu [s]':>8s} {'x real (cpu)':>12s} {'us/rhs':>7s} "
           f"{'ns/state/rhs':>12s} {'sys [ms]':>8s} {'faults':>6s} {'1st call [s]':>12s} "
           f"{'f std [mHz]':>11s} {'nadir [Hz]':>10s}")
    print(hdr)
    print("-" * len(hdr))
    for r in rows:
        print(f"{r['farm']:22s} {r['turbines']:3d} {r['states']:6d} {r['method']:>6s} "
              f"{r['nfev']:7d} "
              f"{r['steps']:6d} {r['wall_s']:9.3f} {r['x_real_time']:8.0f} {r['cpu_s']:8.3f} "
              f"{r['x_real_time_cpu']:12.0f} "
              f"{r['us_per_rhs']:7.2f} {r['ns_per_state_rhs']:12.1f} {r['sys_ms']:8.1f} "
              f"{r['page_faults']:6.0f} {r['first_call_s']:12.2f} "
              f"{r['f_std_mHz']:11.1f} {r['nadir_Hz']:10.3f}")
    ind = [r for r in rows if r["farm"] == "individual"]
    if len(ind) >= 2:
        x = np.log([r["states"] for r in ind])
        y = np.log([r["cpu_s"] for r in ind])
        slope = float(np.polyfit(x, y, 1)[0])
        print(f"cost ~ states^{slope:.2f} over the individual rows (log-log fit of CPU time)")
    for r in ind:
        if r["turbines"] == 20:
            ok = r["x_real_time"] >= GOAL_X_REAL_TIME
            print(f"goal: 20-turbine individual farm, 600 s, >= {GOAL_X_REAL_TIME:.0f}x real "
                  f"time: {r['x_real_time']:.0f}x wall ({r['x_real_time_cpu']:.0f}x on CPU "
                  f"time) -- {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--regulator", default="f-reg")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--counts", type=int, nargs="+", default=[1, 5, 20, 50])
    ap.add_argument("--parts", action="store_true",
                    help="time simulate's parts on the farm20 row's run instead")
    ap.add_argument("--layouts", action="store_true",
                    help="pair the farm's two kernel layouts on the farm20 row's run instead")
    ap.add_argument("--first-runs", type=int, default=0, metavar="N",
                    help="time the farm20 row's first N runs of this process instead")
    a = ap.parse_args()
    if a.first_runs:
        first_runs(a.first_runs, a.regulator)
    elif a.layouts:
        layouts(a.regulator, max(a.repeat, 2))
    elif a.parts:
        parts(max(a.repeat, 1))
    else:
        _print(main(a.regulator, a.repeat, tuple(a.counts)), a.regulator)
