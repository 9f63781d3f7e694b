"""The island's hydro units generated as one loop (``engine.layout._loops``) against the
same module written out, warm, in one process.

A is each island's module with every block written out (``_LOOP_MIN`` above any run: the
statements of the code before the loop), B the module with its runs of like blocks as
loops.  Each measurement of A is paired with one of B back to back, the order alternating
from pair to pair (the machine's speed drifts over seconds; a pair sees the same speed):
``rhs_c`` in a compiled loop through its first-class function, as BS23 calls it, on the 600-s
run's 6 001 states; the full output grid on them; whole 600-s island runs
(``simulate``); the small map's 114 cases (``bench_goals._map_jobs(2, 1)``, each case's wind
made first, untimed).  Printed: per-pair ratios B/A (median, quartiles), the ratio of the
sums with a bootstrap 95 % interval, and of the 10th percentiles.  CPU time
(``time.process_time``).

    python benchmarks/bench_hydro_loop.py [--reg f-reg] [--pairs 2000] [--run-pairs 400]
                                          [--map-rounds 3] [--parts rhs,grid,run,map]
    python benchmarks/bench_hydro_loop.py cold [--rounds 2]
        each island module compiled in a fresh process with its own empty WTCONTROL_CACHE
        and WTCONTROL_PRECOMPILE=0, A and B alternated: the CPU time of ``rhs_c`` (compiled
        as the module is imported), the output grid and the reduced grid of a map case's
        signals (their first calls)
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import bench_goals as bg  # noqa: E402
import numba  # noqa: E402
from numba import types as nt  # noqa: E402

from wtcontrol.engine import layout as L  # noqa: E402
from wtcontrol.engine.signatures import RHS_SIG  # noqa: E402
from wtcontrol.models.island import build_island, island_inputs  # noqa: E402
from wtcontrol.models.wind import reference_series  # noqa: E402
from wtcontrol.runs import sweep  # noqa: E402
from wtcontrol.runs.scenario import Scenario, wind_for  # noqa: E402
from wtcontrol.simulation import run as srun  # noqa: E402
from wtcontrol.simulation import simulate  # noqa: E402

FLAT = 10**9  # _LOOP_MIN above any run: every block written out

_COLD = """
import os, sys, time
pc = time.process_time
import numpy as np
from wtcontrol.engine import layout as L
L._LOOP_MIN = int(sys.argv[1])
from wtcontrol.models.island import build_island
from wtcontrol.runs.scenario import _READ
asm = build_island(regulator=sys.argv[2], case=sys.argv[3])
lay = asm.layout
p = lay.pack_params(asm.check_params(None))
c0 = pc(); fast = asm.fast; t_rhs = pc() - c0
nx, nu = lay.nx, len(lay.inputs)
T, X = np.linspace(0.0, 1.0, 3), np.zeros((nx, 3))
tu, U, w = np.array([0.0, 1.0]), np.ones((nu, 2)), np.zeros(lay.nw)
sig = np.arange(lay.nsig, dtype=np.int64)
c0 = pc(); fast.module.outputs_grid(T, X, tu, U, p, w, sig, np.empty((sig.size, 3))); t_grid = pc() - c0
some = np.array([i for i, n in enumerate(lay.signal_names) if n in set(_READ)], dtype=np.int64)
g = fast.grid_of(some)
c0 = pc(); g(T, X, tu, U, p, w, some, np.empty((some.size, 3))); t_red = pc() - c0
print(f"{'A' if int(sys.argv[1]) > 100 else 'B'} {sys.argv[2]} {sys.argv[3]}: rhs_c {t_rhs:.2f} s, "
      f"grid {t_grid:.2f} s, reduced grid {t_red:.2f} s, load {os.getloadavg()[0]:.1f}", flush=True)
"""


def cold(rounds: int) -> None:
    for r in range(rounds):
        for rc in (("f-reg", "22%"), ("c-reg", "36%"), ("c-reg", "22%")):
            for v in ((FLAT, 3) if r % 2 == 0 else (3, FLAT)):
                d = tempfile.mkdtemp(prefix="wtcontrol_cold_")
                env = {**os.environ, "WTCONTROL_CACHE": d, "WTCONTROL_PRECOMPILE": "0"}
                subprocess.run([sys.executable, "-c", _COLD, str(v), *rc], env=env, check=True)
                shutil.rmtree(d, ignore_errors=True)


if len(sys.argv) > 1 and sys.argv[1] == "cold":
    ap = argparse.ArgumentParser()
    ap.add_argument("cmd")
    ap.add_argument("--rounds", type=int, default=2)
    cold(ap.parse_args().rounds)
    sys.exit(0)

pc = time.process_time
F1, F2 = nt.float64[::1], nt.float64[:, ::1]


@numba.njit(nt.int64(nt.FunctionType(RHS_SIG), F2, F1, F1, F1, F1, nt.int64))
def _many(f, X, u, p, w, dx, reps):
    """``f`` (a generated ``rhs_c`` as a first-class function, as BS23 calls it) at each
    column of ``X``, ``reps`` times."""
    xk = np.empty(X.shape[0])
    s = 0
    for _ in range(reps):
        for k in range(X.shape[1]):
            for i in range(X.shape[0]):
                xk[i] = X[i, k]
            s += f(xk, u, p, w, dx)
    return s


def _build(loop_min: int, reg: str, case: str) -> dict:
    L._LOOP_MIN = loop_min
    asm = build_island(regulator=reg, case=case)
    asm.fast  # noqa: B018 (generated now, with this _LOOP_MIN)
    p0 = asm.meta["p_load_MW"]
    inputs = island_inputs(asm, reference_series("normal"),
                           {"steps": [(0.0, p0), (300.0, p0 + 5.0)]})
    res = simulate(asm, inputs, 600.0)
    tu, U, _ = srun.prepare_inputs(asm, inputs, 600.0)
    u0 = {n: float(U[i, 0]) for i, n in enumerate(asm.inputs)}
    _, _, prm = asm.start(u0, asm.check_params(None))
    p = asm.layout.pack_params(prm)
    X = np.ascontiguousarray(res.states)
    T = np.ascontiguousarray(res.t)
    d = dict(asm=asm, inputs=inputs, X=X, T=T, tu=tu, U=U, p=p, w=np.zeros(asm.layout.nw),
             u=np.ascontiguousarray(U[:, 100]), dx=np.zeros(asm.layout.nx),
             sig=np.arange(asm.layout.nsig, dtype=np.int64),
             Y=np.empty((asm.layout.nsig, T.size)))
    _many(asm.fast.rhs_c, X, d["u"], p, d["w"], d["dx"], 1)
    asm.fast.module.outputs_grid_into(T, X, tu, U, p, d["w"], d["sig"], d["Y"])
    return d


def _report(label, a, b, unit) -> None:
    a, b = np.asarray(a), np.asarray(b)
    q = np.percentile(b / a, [25, 50, 75])
    idx = np.random.default_rng(0).integers(0, len(a), (2000, len(a)))
    lo, hi = np.percentile(b[idx].sum(1) / a[idx].sum(1), [2.5, 97.5])
    print(f"{label:14s} n={len(a):5d} A p10 {np.percentile(a, 10):9.3f} med "
          f"{np.median(a):9.3f} {unit} | B p10 {np.percentile(b, 10):9.3f} med "
          f"{np.median(b):9.3f} | pair B/A med {q[1]:.4f} IQR {q[0]:.4f}-{q[2]:.4f} | sums "
          f"{b.sum() / a.sum():.4f} [95% {lo:.4f}-{hi:.4f}] | p10s "
          f"{np.percentile(b, 10) / np.percentile(a, 10):.4f} | load {os.getloadavg()[0]:.1f}",
          flush=True)


def _pairs(fa, fb, n):
    A, B = np.empty(n), np.empty(n)
    for i in range(n):
        if i % 2:
            t0 = pc(); fa(); t1 = pc(); fb(); t2 = pc()  # noqa: E702
            A[i], B[i] = t1 - t0, t2 - t1
        else:
            t0 = pc(); fb(); t1 = pc(); fa(); t2 = pc()  # noqa: E702
            B[i], A[i] = t1 - t0, t2 - t1
    return A, B


def main(reg: str, cases, parts, pairs: int, run_pairs: int, map_rounds: int,
         loop_min: int) -> None:
    S = {(c, v): _build(FLAT if v == "A" else loop_min, reg, c) for c in cases for v in "AB"}
    for c in cases:
        a, b = S[(c, "A")]["asm"].fast.module, S[(c, "B")]["asm"].fast.module
        with open(a.__file__) as fa, open(b.__file__) as fb:
            la, lb = "for r_" in fa.read(), "for r_" in fb.read()
        print(f"{reg} {c}: A {a.__name__} (loops: {la}), B {b.__name__} (loops: {lb}), the "
              f"grids' signals equal: {np.array_equal(S[(c, 'A')]['Y'], S[(c, 'B')]['Y'])}")
    for c in cases:
        da, db = S[(c, "A")], S[(c, "B")]
        n = da["X"].shape[1]
        if "rhs" in parts:
            def rhs(d):
                f = d["asm"].fast.rhs_c
                return lambda: _many(f, d["X"], d["u"], d["p"], d["w"], d["dx"], 1)
            A, B = _pairs(rhs(da), rhs(db), pairs)
            _report(f"{c} rhs_c", A / n * 1e9, B / n * 1e9, "ns")
        if "grid" in parts:
            def grid(d):
                m = d["asm"].fast.module.outputs_grid_into
                return lambda: m(d["T"], d["X"], d["tu"], d["U"], d["p"], d["w"], d["sig"],
                                 d["Y"])
            A, B = _pairs(grid(da), grid(db), pairs)
            _report(f"{c} grid", A * 1e3, B * 1e3, "ms")
        if "run" in parts:
            def run(d):
                return lambda: simulate(d["asm"], d["inputs"], 600.0)
            A, B = _pairs(run(da), run(db), run_pairs)
            _report(f"{c} run", A * 1e3, B * 1e3, "ms")
    if "map" in parts:
        jobs = bg._map_jobs(2, 1)
        MA, MB = {}, {}
        for lm, asms in ((FLAT, MA), (loop_min, MB)):
            L._LOOP_MIN = lm  # each set of systems generated with its own
            for j in jobs:
                sweep.run_case(j, asms)
        A, B = [], []
        for _ in range(map_rounds):
            for j in jobs:
                sc = Scenario(**{**j["scenario"], "load_steps": tuple(
                    tuple(s) for s in j["scenario"]["load_steps"])})
                sweep._case_wind(sc, wind_for)  # the wind made once, untimed
                a, b = _pairs(lambda j=j: sweep.run_case(j, MA),
                              lambda j=j: sweep.run_case(j, MB), 2)
                A += list(a)
                B += list(b)
        _report("map case", np.array(A) * 1e3, np.array(B) * 1e3, "ms")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reg", default="f-reg")
    ap.add_argument("--cases", default="22%,36%")
    ap.add_argument("--parts", default="rhs,grid,run,map")
    ap.add_argument("--pairs", type=int, default=2000)
    ap.add_argument("--run-pairs", type=int, default=400)
    ap.add_argument("--map-rounds", type=int, default=3)
    ap.add_argument("--loop-min", type=int, default=L._LOOP_MIN, help="B's _LOOP_MIN")
    a = ap.parse_args()
    main(a.reg, a.cases.split(","), a.parts.split(","), a.pairs, a.run_pairs, a.map_rounds,
         a.loop_min)
