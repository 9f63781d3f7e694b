"""Where a robustness-map case's time goes, and what limits BS23's step on it.

The cases of a small map (``--points``, ``--seeds``, 600 s: every regulator, wind kind,
offset and share of the full map, :func:`bench_goals._map_batches`) run in one warm process
as a worker runs them, the result files written per batch as the sweep's client writes them.

    python benchmarks/bench_map_case.py profile [--points 2] [--seeds 1]
        cProfile of a second pass (the first loads the kernels), by cumulative time
    python benchmarks/bench_map_case.py parts [--passes 3]
        CPU time per case by part, without the profiler (timers around a few functions),
        beside the island benchmark run in the same process
    python benchmarks/bench_map_case.py steps
        per case: the Jacobian's eigenvalue that sets BS23's stability cap at the start
        (and the states taking part in its mode), the cap along the run, the steps taken;
        the extra steps of a lockstep ensemble (the cases of one wind and one system
        stepping at the smallest cap of the group)
    python benchmarks/bench_map_case.py passes [--seconds 150]
        map passes and island runs alternated for that long, CPU time: start it in two
        checkouts (each with its own WTCONTROL_CACHE) at the same time, so that both see
        the same machine load, and compare the medians
    python benchmarks/bench_map_case.py evaluations [--points 8]
        the evaluations, steps and rejected steps summed over the small map's cases (one
        pass): deterministic counts, to compare two versions of the code in two checkouts
    python benchmarks/bench_map_case.py integrator
        BS23 on three cases with their right-hand side and with a trivial one (dx = 0: the
        same steps, held by the same cap), with and without the monitors and the dense
        output: the integrator's own work per step against the model's
"""

from __future__ import annotations

import argparse
import collections
import cProfile
import functools
import math
import os
import pstats
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import bench_goals as bg  # noqa: E402

from wtcontrol.runs import sweep  # noqa: E402
from wtcontrol.simulation import run as srun  # noqa: E402


def _long_sweep() -> None:
    """The metrics' compiled pass ready now, as in a long sweep's workers (which compile it
    after ``COMPILE_AFTER`` summaries: the full map's ~100 000 cases a worker run nearly
    all with it; these passes are shorter)."""
    from wtcontrol.analysis import _metrics_kernel

    _metrics_kernel.ready(compile_now=True)


def _pass(batches, tmp) -> float:
    sweep._WINDS.clear()
    c0 = time.process_time()
    for b in batches:
        sweep._write_batch(Path(tmp), [sweep.run_case(j, sweep._ASSEMBLIES) for j in b])
    return (time.process_time() - c0) / sum(len(b) for b in batches)


def profile(points: int, seeds: int, top: int = 45) -> None:
    _long_sweep()
    batches = bg._map_batches(points, seeds)
    with tempfile.TemporaryDirectory(prefix="wtcontrol_mapcase_") as tmp:
        _pass(batches, tmp)
        pr = cProfile.Profile()
        pr.enable()
        per = _pass(batches, tmp)
        pr.disable()
    print(f"{sum(map(len, batches))} cases, {per * 1e3:.1f} ms CPU a case under the "
          f"profiler; load average {os.getloadavg()[0]:.1f}")
    pstats.Stats(pr).sort_stats("cumulative").print_stats(top)


def parts(points: int, seeds: int, passes: int) -> None:
    _long_sweep()
    from wtcontrol.analysis import metrics
    from wtcontrol.engine import fused
    from wtcontrol.models import turbine
    from wtcontrol.runtime import files

    acc: collections.Counter = collections.Counter()

    def wrap(mod, name, label):
        f = getattr(mod, name)

        @functools.wraps(f)
        def g(*a, **k):
            c0 = time.process_time()
            try:
                return f(*a, **k)
            finally:
                acc[label] += time.process_time() - c0
        setattr(mod, name, g)

    batches = bg._map_batches(points, seeds)
    asm, inputs = bg._island_case()
    tot, isl = [], []
    with tempfile.TemporaryDirectory(prefix="wtcontrol_mapcase_") as tmp:
        _pass(batches, tmp)
        wrap(files, "write_json_atomic", "result files")
        wrap(metrics, "summary", "metrics")
        # both output grids (every signal, or the signals a scenario reads) are _Once
        wrap(fused._Once, "__call__", "output grid")
        wrap(srun, "Result", "Result")
        wrap(srun, "_stable_step", "step cap (eigenvalues)")
        wrap(turbine.Assembly, "start", "equilibrium")
        wrap(srun, "_run_fast", "integration (_run_fast)")
        wrap(sweep, "_case_wind", "wind")
        wrap(srun, "prepare_inputs", "input preparation")
        for _ in range(passes):
            for _ in range(5):
                c0 = time.process_time()
                srun.simulate(asm, inputs, 600.0)
                isl.append(time.process_time() - c0)
            tot.append(_pass(batches, tmp))
    n = passes * sum(map(len, batches))
    case, island = float(np.median(tot)), float(np.median(isl))
    print(f"load average {os.getloadavg()[0]:.1f}: {case * 1e3:.2f} ms CPU a case (passes "
          f"{', '.join(f'{t * 1e3:.2f}' for t in tot)}), island run {island * 1e3:.2f} ms, "
          f"{case / island:.2f}x")
    for k, v in acc.most_common():
        print(f"  {k:28s} {v / n * 1e3:6.2f} ms")


def passes(points: int, seeds: int, seconds: float) -> None:
    _long_sweep()
    batches = bg._map_batches(points, seeds)
    asm, inputs = bg._island_case()
    case, isl = [], []
    with tempfile.TemporaryDirectory(prefix="wtcontrol_mapcase_") as tmp:
        _pass(batches, tmp)
        srun.simulate(asm, inputs, 600.0)
        t0 = time.time()
        while time.time() - t0 < seconds:
            case.append(_pass(batches, tmp))
            c0 = time.process_time()
            for _ in range(10):
                srun.simulate(asm, inputs, 600.0)
            isl.append((time.process_time() - c0) / 10)
    print(f"{len(case)} passes of {sum(map(len, batches))} cases, load average "
          f"{os.getloadavg()[0]:.1f}: a map case {np.median(case) * 1e3:.2f} ms CPU (min "
          f"{min(case) * 1e3:.2f}), the island run {np.median(isl) * 1e3:.2f} ms (min "
          f"{min(isl) * 1e3:.2f}), {np.median(case) / np.median(isl):.2f}x")


def _cases(points: int, seeds: int):
    """(job, assembly, params, inputs, wind) of each case of the small map."""
    from wtcontrol.models.island import island_inputs
    from wtcontrol.runs.scenario import Scenario, build_system, wind_for

    for j in bg._map_jobs(points, seeds):
        scd = j["scenario"]
        sc = Scenario(**{**scd, "load_steps": tuple(tuple(s) for s in scd["load_steps"])})
        wind = sweep._case_wind(sc, wind_for)
        sc = replace(sc, wind=wind)
        asm, params = build_system(sc, sweep._ASSEMBLIES)
        yield j, asm, params, island_inputs(asm, wind, P_load=asm.meta["p_load_MW"]), sc


def steps(points: int, seeds: int) -> None:
    rows, groups = [], collections.defaultdict(list)
    for j, asm, params, inputs, sc in _cases(points, seeds):
        res = srun.simulate(asm, inputs, sc.duration, params=params)
        prm = asm.check_params(params)
        tu, U, _ = srun.prepare_inputs(asm, inputs, sc.duration)
        u0 = {n: float(U[i, 0]) for i, n in enumerate(asm.inputs)}
        x0, _, prm = asm.start(u0, prm, given=params)
        p, w = asm.layout.pack_params(prm), np.zeros(asm.layout.nw)
        J = asm.fast.jacobian(0.0, x0, tu, U, p, w)
        h = srun._stable_step(J, method="BS23")
        ev, vec = np.linalg.eig(J)
        ang, rad = srun._BOUNDARIES["BS23"]
        phi = np.degrees(np.arctan2(np.abs(ev.imag), -ev.real))
        r = np.where((ev.real < 0) & (np.abs(ev) > 1e-9), np.interp(phi, ang, rad) / np.abs(ev),
                     np.inf)
        k = int(np.argmin(r))
        part = np.abs(vec[:, k]) * np.abs(np.linalg.inv(vec)[k, :])
        top = [asm.state_names[i] for i in np.argsort(part)[::-1][:3]]
        along = []
        for tt in np.linspace(0.0, sc.duration, 13)[1:-1]:
            i = int(np.searchsorted(res.t, tt))
            xi = np.array([res.states[n][i] for n in asm.state_names])
            along.append(srun._stable_step(asm.fast.jacobian(tt, xi, tu, U, p, w),
                                           method="BS23"))
        f = j["factors"]
        row = dict(reg=f["regulator"], beta0=f["beta0"], kind=f.get("kind"), case=f["case"],
                   lam=ev[k], h=h, along=(min(along), max(along)),
                   steps=res.meta["integration"]["steps"], top=top)
        rows.append(row)
        groups[(sweep._group_key(j), sweep._system_key(j))].append(row)
    for r in rows[::8]:
        print(f"{r['reg']:6s} {r['beta0']:5.1f} deg {r['kind']:8s} {r['case']}: lambda "
              f"{r['lam']:.1f}/s, cap {r['h'] * 1e3:.1f} ms (along the run "
              f"{r['along'][0] * 1e3:.1f}-{r['along'][1] * 1e3:.1f}), {r['steps']} steps, "
              f"mode {', '.join(r['top'])}")
    hs = np.array([r["h"] for r in rows])
    st = np.array([r["steps"] for r in rows])
    print(f"{len(rows)} cases: cap {hs.min() * 1e3:.1f} / {np.median(hs) * 1e3:.1f} / "
          f"{hs.max() * 1e3:.1f} ms (min / median / max); steps {st.min()} / "
          f"{int(np.median(st))} / {st.max()}, 600 ceil(1 s / cap) "
          f"{int(np.median(600 * np.ceil(1.0 / hs)))} (median)")
    print("modes setting the cap:", collections.Counter(tuple(r["top"][:2]) for r in rows)
          .most_common(4))
    own = sum(r["steps"] for r in rows)
    lock = sum(600 * max(math.ceil(1.0 / r["h"]) for r in g) * len(g) for g in groups.values())
    sizes = sorted(collections.Counter(len(g) for g in groups.values()).items())
    print(f"lockstep groups (one wind, one system): {len(groups)}, sizes {sizes}; steps "
          f"{own} each case its own, {lock} in lockstep at the group's smallest cap "
          f"({lock / own - 1:+.1%})")


def integrator(points: int, seeds: int) -> None:
    import numba

    from wtcontrol.engine import fused
    from wtcontrol.engine.integrators.bs23 import bs23
    from wtcontrol.engine.signatures import RHS_SIG

    @numba.njit(RHS_SIG, nogil=True)
    def still(x, u, p, w, dx):
        for i in range(x.size):
            dx[i] = 0.0 * u[0]
        return 0

    def timed(f, args, n=7):
        ts, out = [], None
        for _ in range(n):
            a = [x.copy() if isinstance(x, np.ndarray) else x for x in args]
            c0 = time.process_time()
            out = bs23(f, *a)
            ts.append(time.process_time() - c0)
        return float(np.median(ts)), out

    orig = fused.FusedSystem.bs23
    cases = list(_cases(points, seeds))
    got: list = []

    def grab(self, *args):
        got.append((self.rhs_c, [a.copy() if isinstance(a, np.ndarray) else a for a in args]))
        return orig(self, *args)

    for j, asm, params, inputs, sc in (cases[0], cases[20], cases[40]):
        got.clear()
        fused.FusedSystem.bs23 = grab
        try:
            srun.simulate(asm, inputs, sc.duration, params=params)
        finally:
            fused.FusedSystem.bs23 = orig
        rhs, args = got[0]
        timed(still, args, 1)
        t_real, o_real = timed(rhs, args)
        t_still, o_still = timed(still, args)
        bare = list(args)  # no monitors, output at the two ends only
        bare[12:16] = [np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), np.zeros(0)]
        t_nomon, _ = timed(still, bare)
        bare[7], bare[16] = args[7][[0, -1]].copy(), np.empty((args[16].shape[0], 2))
        t_bare, _ = timed(still, bare)
        n = o_real[6]
        print(f"{j['factors']['regulator']:6s}: {n} steps (dx = 0: {o_still[6]}), "
              f"{len(args[12])} monitors; per step {t_real / n * 1e6:.2f} us with the model, "
              f"{t_still / n * 1e6:.2f} us with dx = 0 ({t_still / t_real:.0%}), "
              f"{t_nomon / n * 1e6:.2f} us without monitors, {t_bare / n * 1e6:.2f} us "
              f"without monitors and dense output; load average {os.getloadavg()[0]:.1f}")


def evaluations(points: int, seeds: int) -> None:
    """The right-hand-side evaluations, steps and rejected steps summed over the small map's
    cases (one pass, as a worker runs them): deterministic counts, to compare two versions
    of the code without the machine's speed in the figure."""
    acc = collections.Counter()
    orig = srun.simulate

    def counted(*args, **kwargs):
        res = orig(*args, **kwargs)
        acc.update({k: res.meta["integration"].get(k, 0)
                    for k in ("nfev", "steps", "rejected")})
        acc["cases"] += 1
        return res

    batches = bg._map_batches(points, seeds)
    srun.simulate = counted
    try:
        with tempfile.TemporaryDirectory(prefix="wtcontrol_mapcase_") as tmp:
            _pass(batches, tmp)
    finally:
        srun.simulate = orig
    print(f"{acc['cases']} map cases ({points} points x {seeds} seed pairs): "
          f"{acc['nfev']} evaluations, {acc['steps']} steps, {acc['rejected']} rejected")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["profile", "parts", "steps", "integrator", "passes",
                                       "evaluations"])
    ap.add_argument("--points", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--passes", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=150.0)
    a = ap.parse_args()
    if a.what == "profile":
        profile(a.points, a.seeds)
    elif a.what == "parts":
        parts(a.points, a.seeds, a.passes)
    elif a.what == "passes":
        passes(a.points, a.seeds, a.seconds)
    elif a.what == "steps":
        steps(a.points, a.seeds)
    elif a.what == "evaluations":
        evaluations(a.points, a.seeds)
    else:
        integrator(a.points, a.seeds)
