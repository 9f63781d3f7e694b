"""Several map cases per compiled call in lockstep: how alike the cases are, what an ensemble
right-hand side costs per case, and what a lockstep BS23 gives per case.

The cases are those of a small robustness map (``bench_goals._map_batches``; every regulator,
wind kind, offset and share), each case's BS23 call captured as ``simulate`` makes it.  Cases
of one system (the same generated module) and the same input sample times form groups; a
lockstep ensemble of K of them steps together: each step the smallest of the K proposals,
the step rejected if any case rejects it (the BS23 arithmetic of
``wtcontrol.engine.integrators.bs23`` per case; no monitors, no stiffness test -- the map's
captured calls are compared without monitors too).

    python benchmarks/bench_lockstep.py steps [--k 2 4 8]
        accepted / rejected steps of each case alone and in lockstep ensembles of K cases
        (grouped in map order, and sorted by the stability cap first)
    python benchmarks/bench_lockstep.py rhs [--k 1 4 8]
        ns per case-evaluation of the generated right-hand side: the scalar ``rhs_c`` called
        K times, the body in a ``for k`` loop over [case, state] arrays and over [state,
        case] arrays (the case innermost); whether LLVM used packed ymm arithmetic
    python benchmarks/bench_lockstep.py cpu [--k 1 2 4 8] [--seconds 30]
        CPU per case of the lockstep BS23 against the project's BS23 on the same captured
        calls (alternated), and the largest deviation of the frequency and of its nadir
        on the 0.1-s output grid between the two
    python benchmarks/bench_lockstep.py all
        the three above on the first 8 cases (one system; most of its time the compiles
        of the generated kernels, ~3 min CPU on a loaded machine)

``--cases N`` limits the captured cases (the first N of the map in a worker's order; 0: all
114); ``--points`` / ``--seeds`` choose the small map.
"""

from __future__ import annotations

import argparse
import collections
import hashlib
import importlib.util
import os
import re
import sys
import tempfile
import time

import numba
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import bench_map_case as bmc  # noqa: E402

from wtcontrol.engine import fused  # noqa: E402
from wtcontrol.engine.integrators.bs23 import BS_A, BS_B, BS_C, BS_E, bs23  # noqa: E402
from wtcontrol.engine.integrators.common import PI_BETA  # noqa: E402
from wtcontrol.runtime import files  # noqa: E402
from wtcontrol.runtime.jit import OPTIONS, borrow  # noqa: E402
from wtcontrol.simulation import run as srun  # noqa: E402

_NJIT = {k: v for k, v in OPTIONS.items() if k != "cache"}
_GEN = tempfile.mkdtemp(prefix="wtcontrol_lockstep_")


# -- the captured calls ---------------------------------------------------------------------
class Case:
    """One map case's BS23 call: its generated module, arguments and labels."""

    def __init__(self, job, asm, rhs, args):
        self.job, self.asm, self.rhs, self.args = job, asm, rhs, args
        f = job["factors"]
        self.label = f"{f['regulator']} {f['case']} {f.get('kind')} beta0 {f['beta0']:.1f}"
        tu, t_eval = args[3], args[7]
        # the cases a lockstep group may hold: one system, the same inputs' and outputs' times
        self.key = (asm.layout.source(), args[0], args[1],
                    hashlib.sha1(tu.tobytes() + t_eval.tobytes()).hexdigest(), args[8], args[9])
        self.cap = float(args[10])
        self.h0 = self.mod = None

    def call(self, monitors: bool = False):
        """The arguments (the inputs shared: BS23 reads them, ``w`` is rewritten at each
        evaluation), fresh outputs as the lockstep kernel's, the monitors left out unless
        ``monitors``."""
        a = list(self.args)
        if not monitors:
            a[12:16] = [np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0),
                        np.zeros(0)]
        a[16:19] = [np.empty_like(a[16]), np.empty_like(a[17]), np.empty_like(a[18])]
        return a


def capture(points: int, seeds: int, limit: int) -> list[Case]:
    orig = fused.FusedSystem.bs23
    got: list = []

    def grab(self, *args):
        got.append((self.rhs_c, [a.copy() if isinstance(a, np.ndarray) else a for a in args]))
        return orig(self, *args)

    out = []
    fused.FusedSystem.bs23 = grab
    try:
        for n, (j, asm, params, inputs, sc) in enumerate(bmc._cases(points, seeds)):
            if limit and n >= limit:
                break
            got.clear()
            srun.simulate(asm, inputs, sc.duration, params=params)
            if len(got) == 1:  # one segment (no load step splits it): the map's cases
                out.append(Case(j, asm, *got[0]))
    finally:
        fused.FusedSystem.bs23 = orig
    return out


def groups(cases: list[Case]) -> list[list[Case]]:
    g = collections.defaultdict(list)
    for c in cases:
        g[c.key].append(c)
    return list(g.values())


# -- the ensemble right-hand sides, generated from the module's text --------------------------
_MODULES: dict = {}


def ensemble_module(asm):
    """A module holding the generated ``rhs_c``'s statements inside a loop over the cases:
    ``rhs_cs(X, U, P, W, DX)`` with flat arrays [case, state] (each case's views contiguous:
    the statements as ``rhs_c``'s, the same floats) and ``rhs_sc`` with arrays [state, case]
    (the case the innermost index, the views strided)."""
    if id(asm) in _MODULES:
        return _MODULES[id(asm)]
    src = asm.layout.source()
    lines = src.split("\n")
    head = []
    for ln in lines:
        if ln.startswith("@"):
            break
        head.append(ln)
    start = lines.index("def rhs_c(x, u, p, w, dx):")
    assert lines[start + 1].startswith("    x, u, p, w = borrow(")
    assert lines[start + 2] == "    dx = borrow(dx)"
    end = lines.index("    return 0", start)
    body = ["    " + ln for ln in lines[start + 3:end]]

    L = asm.layout
    nx, nu, npar, nw = L.nx, len(L.inputs), L.np, L.nw

    def func(name, views, n_of):
        return [
            "", "",
            f"@numba.njit(**{_NJIT!r})",
            f"def {name}(X, U, P, W, DX):",
            "    X, U, P, W, DX = borrow(X), borrow(U), borrow(P), borrow(W), borrow(DX)",
            f"    for k in range({n_of}):",
            *("        " + v for v in views),
            *body,
            "    return 0",
        ]

    text = "\n".join(
        head + ["# the ensemble forms of rhs_c (benchmarks/bench_lockstep.py)",
                "import numba"]
        + func("rhs_cs", [f"x = X[k * {nx}:k * {nx} + {nx}]", f"u = U[k * {nu}:k * {nu} + {nu}]",
                          f"p = P[k * {npar}:k * {npar} + {npar}]",
                          f"w = W[k * {nw}:k * {nw} + {nw}]",
                          f"dx = DX[k * {nx}:k * {nx} + {nx}]"], f"X.size // {nx}")
        + func("rhs_sc", ["x = X[:, k]", "u = U[:, k]", "p = P[:, k]", "w = W[:, k]",
                          "dx = DX[:, k]"], "X.shape[1]")) + "\n"
    # a file of its own per text (compiled in each run, not cached)
    path = os.path.join(_GEN, f"ens_{hashlib.sha1(text.encode()).hexdigest()[:12]}.py")
    if not os.path.exists(path):
        files.write_text_atomic(path, text)
    name = os.path.basename(path)[:-3]
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    _MODULES[id(asm)] = mod
    return mod


@numba.njit(**_NJIT)
def _scalar_loop(rhs, X, U, P, W, DX, reps):
    X, U, P, W, DX = borrow(X), borrow(U), borrow(P), borrow(W), borrow(DX)
    for _ in range(reps):
        for k in range(X.shape[0]):
            rhs(X[k], U[k], P[k], W[k], DX[k])
    return 0


@numba.njit(**_NJIT)
def _ens_loop(rhs_e, X, U, P, W, DX, reps):
    for _ in range(reps):
        rhs_e(X, U, P, W, DX)
    return 0


def _packed_share(asm_text: str) -> tuple[int, int]:
    """(packed ymm double-precision arithmetic instructions, all double arithmetic) in an
    assembly listing."""
    ops = re.findall(r"\bv(add|sub|mul|div|max|min|sqrt|fmadd\w*|fmsub\w*)([ps])d\s+([^\n]*)",
                     asm_text)
    packed = sum(1 for _, kind, a in ops if kind == "p" and "ymm" in a)
    return packed, len(ops)


def rhs_costs(cases: list[Case], ks, reps: int = 20000) -> None:
    g = max(groups(cases), key=len)
    asm = g[0].asm
    mod = ensemble_module(asm)
    rhs = g[0].rhs
    print(f"right-hand side of {g[0].label.split(' beta0')[0]} ({asm.layout.nx} states), "
          f"{len(g)} cases of it; load average {os.getloadavg()[0]:.1f}")
    for K in ks:
        sel = [g[i % len(g)] for i in range(K)]
        X = np.array([c.args[2] for c in sel])
        U = np.array([c.args[4][:, 0] for c in sel])
        P = np.array([c.args[5] for c in sel])
        W = np.array([c.args[6] for c in sel])
        DX = np.zeros_like(X)
        Xt, Ut, Pt, Wt = (np.ascontiguousarray(a.T) for a in (X, U, P, W))
        DXt = np.zeros_like(Xt)
        ref = np.empty_like(X)
        for k in range(K):
            rhs(X[k], U[k], P[k], W[k].copy(), ref[k])
        mod.rhs_cs(X.ravel(), U.ravel(), P.ravel(), W.copy().ravel(), DX.ravel())
        mod.rhs_sc(Xt, Ut, Pt, Wt.copy(), DXt)
        same = np.array_equal(DX, ref) and np.array_equal(DXt.T, ref)
        runs = {"scalar rhs_c x K": (_scalar_loop, (rhs, X, U, P, W, DX, reps)),
                "for k, [case, state]": (_ens_loop, (mod.rhs_cs, X.ravel(), U.ravel(),
                                                     P.ravel(), W.ravel(), DX.ravel(), reps)),
                "for k, [state, case]": (_ens_loop, (mod.rhs_sc, Xt, Ut, Pt, Wt, DXt, reps))}
        for f, args in runs.values():
            f(*args)
        ts = collections.defaultdict(list)
        for _ in range(5):  # alternated, CPU time
            for name, (f, args) in runs.items():
                c0 = time.process_time()
                f(*args)
                ts[name].append((time.process_time() - c0) / (reps * K) * 1e9)
        print(f"  K = {K}: " + "; ".join(f"{n} {np.median(v):.0f} ns (min {min(v):.0f})"
                                         for n, v in ts.items())
              + f" a case-evaluation; the same dx bit for bit: {same}")
    for name in ("rhs_cs", "rhs_sc"):
        f = getattr(mod, name)
        text = "".join(f.inspect_asm().values())
        packed, total = _packed_share(text)
        calls = len(re.findall(r"\bexp\b", text))
        print(f"  {name}: {packed} packed ymm of {total} double-precision arithmetic "
              f"instructions; exp named {calls} times (scalar libm calls)")


# -- the lockstep BS23 ----------------------------------------------------------------------
@numba.njit(**_NJIT)
def _interp_all(lo, t, tu, U, Uk):
    # each case's inputs at t into the flat Uk [case, input] (the interval searched once:
    # the cases share tu); the arithmetic of bs23._rhs_at
    n = tu.size
    K, nu = U.shape[0], U.shape[1]
    if t <= tu[0]:
        lo = 0
        for k in range(K):
            for i in range(nu):
                Uk[k * nu + i] = U[k, i, 0]
    elif t >= tu[n - 1]:
        for k in range(K):
            for i in range(nu):
                Uk[k * nu + i] = U[k, i, n - 1]
    else:
        if lo > n - 2:
            lo = n - 2
        while lo > 0 and tu[lo] > t:
            lo -= 1
        while tu[lo + 1] <= t:
            lo += 1
        hi = lo + 1
        a = (t - tu[lo]) / (tu[hi] - tu[lo])
        for k in range(K):
            for i in range(nu):
                Uk[k * nu + i] = U[k, i, lo] + a * (U[k, i, hi] - U[k, i, lo])
    return lo


@numba.njit(**_NJIT)
def lockstep_bs23(rhs_e, t0, t1, X0, tu, U, P, W, t_eval, rtol, atol, max_step,
                  X_out, H0):
    """K cases stepped together by BS23 (bs23._bs23_steps' arithmetic per case): each step
    the smallest proposal, rejected if any case rejects it.  X0 (K * n) and X_out (K * n,
    outputs) flat [case, state], U (K, inputs, samples) on the shared ``tu``, P and W flat
    [case, value]; H0 each case's first step (common.initial_step).  Returns (status,
    n_out, t, nfev per case, naccept, nreject).  ``rhs_e``: a generated ``rhs_cs``
    (:func:`ensemble_module`)."""
    K = H0.size
    n = X0.size // K
    Uk0 = np.empty(K * U.shape[1])
    kk0, kk1, kk2, kk3 = np.empty(K * n), np.empty(K * n), np.empty(K * n), np.empty(K * n)
    xx, xxs, xxn = X0.copy(), np.empty(K * n), np.empty(K * n)
    qq, eerrs, eerr_old = np.empty(n), np.empty(K), np.full(K, 1e-4)
    tu, U, P, W, t_eval, X_out = (borrow(tu), borrow(U), borrow(P), borrow(W),
                                  borrow(t_eval), borrow(X_out))
    Uk, k0, k1, k2, k3 = borrow(Uk0), borrow(kk0), borrow(kk1), borrow(kk2), borrow(kk3)
    x, xs, xn, q, errs, err_old = (borrow(xx), borrow(xxs), borrow(xxn), borrow(qq),
                                   borrow(eerrs), borrow(eerr_old))
    N = K * n
    lo = _interp_all(0, t0, tu, U, Uk)
    rhs_e(x, Uk, P, W, k0)
    h = H0[0]
    for k in range(K):
        h = min(h, H0[k])
    k_out = 0
    while k_out < t_eval.size and t_eval[k_out] <= t0:
        for j in range(N):
            X_out[j, k_out] = x[j]
        k_out += 1
    nfev = 2
    naccept = 0
    nreject = 0
    t = t0
    ntu = tu.size
    k_in = 0
    while t < t1:
        min_step = 10.0 * (np.nextafter(t, np.inf) - t)
        h = min(h, max_step)
        if h < min_step:
            h = min_step
        while k_in < ntu and tu[k_in] <= t + min_step:
            k_in += 1
        rejected = False
        while True:
            if not h >= min_step:
                return -1, k_out, t, nfev, naccept, nreject
            t_new = t + h
            if t_new > t1:
                t_new = t1
            if k_in < ntu and tu[k_in] < t1:
                d = tu[k_in] - t
                if t_new >= tu[k_in] - 1e-9 * h:
                    t_new = tu[k_in]
                else:
                    t_new = t + d / np.ceil(d / h)
            hh = t_new - t
            for j in range(N):
                xs[j] = x[j] + hh * (BS_A[1, 0] * k0[j])
            lo = _interp_all(lo, t + BS_C[1] * hh, tu, U, Uk)
            rhs_e(xs, Uk, P, W, k1)
            for j in range(N):
                xs[j] = x[j] + hh * (BS_A[2, 0] * k0[j] + BS_A[2, 1] * k1[j])
            lo = _interp_all(lo, t + BS_C[2] * hh, tu, U, Uk)
            rhs_e(xs, Uk, P, W, k2)
            for j in range(N):
                xn[j] = x[j] + hh * (BS_B[0] * k0[j] + BS_B[1] * k1[j] + BS_B[2] * k2[j])
            lo = _interp_all(lo, t_new, tu, U, Uk)
            rhs_e(xn, Uk, P, W, k3)
            nfev += 3
            emax = 0.0
            finite = True
            for k in range(K):
                for i in range(n):
                    j = k * n + i
                    e = BS_E[0] * k0[j] + BS_E[1] * k1[j] + BS_E[2] * k2[j] + BS_E[3] * k3[j]
                    sc = atol + max(abs(x[j]), abs(xn[j])) * rtol
                    q[i] = hh * e / sc
                err = 0.0
                for i in range(n):
                    err += q[i] ** 2
                err = np.sqrt(err / n)
                errs[k] = err
                if not np.isfinite(err):
                    finite = False
                elif err > emax:
                    emax = err
            if not finite:
                nreject += 1
                rejected = True
                h = 0.2 * hh
                continue
            if emax < 1.0:
                h = np.inf
                for k in range(K):
                    err = errs[k]
                    capped = (err > 0.0 and 10.0 * hh >= max_step
                              and 0.9 * 0.69 * hh >= max_step * np.sqrt(np.sqrt(err)))
                    if not rejected and capped:
                        err_old[k] = max(err, 1e-4)
                        hk = max_step
                    else:
                        if err == 0.0:
                            factor = 10.0
                        else:
                            factor = (0.9 * err ** (-1.0 / 3.0 + 0.75 * PI_BETA)
                                      * err_old[k] ** PI_BETA)
                            factor = min(10.0, max(0.2, factor))
                        if rejected:
                            factor = min(1.0, factor)
                        err_old[k] = max(err, 1e-4)
                        hk = hh * factor
                    h = min(h, hk)
                break
            nreject += 1
            rejected = True
            h = hh * max(0.2, 0.9 * emax ** (-1.0 / 3.0))
        naccept += 1
        while k_out < t_eval.size and t_eval[k_out] <= t_new:
            theta = (t_eval[k_out] - t) / hh
            t2 = theta * theta
            t3 = t2 * theta
            for j in range(N):
                X_out[j, k_out] = ((2.0 * t3 - 3.0 * t2 + 1.0) * x[j]
                                   + (t3 - 2.0 * t2 + theta) * hh * k0[j]
                                   + (-2.0 * t3 + 3.0 * t2) * xn[j]
                                   + (t3 - t2) * hh * k3[j])
            k_out += 1
        for j in range(N):
            x[j] = xn[j]
            k0[j] = k3[j]
        t = t_new
    return 0, k_out, t, nfev, naccept, nreject


def _first_step(c: Case) -> float:
    """A case's first BS23 step (common.initial_step, as the project's BS23 takes it):
    computed once a case and kept (a few evaluations against a run's ~20 000)."""
    if getattr(c, "h0", None) is None:
        from wtcontrol.engine.integrators.common import initial_step

        a = c.args
        n = a[2].size
        f0, xs, f1 = np.empty(n), np.empty(n), np.empty(n)
        ww = a[6].copy()
        c.rhs(a[2], a[4][:, 0].copy(), a[5], ww, f0)
        c.h0 = initial_step(c.rhs, a[0], a[1], a[2], f0, a[3], a[4], a[5], ww,
                            np.empty(a[4].shape[0]), xs, f1, a[8], a[9], a[10], 2)
    return c.h0


def _ensemble_args(g: list[Case], mod):
    """The lockstep kernel's arguments for the cases ``g`` (all of one group)."""
    a0 = g[0].args
    X0 = np.concatenate([c.args[2] for c in g])
    U = np.array([c.args[4] for c in g])
    P = np.concatenate([c.args[5] for c in g])
    W = np.concatenate([c.args[6] for c in g])
    H0 = np.array([_first_step(c) for c in g])
    cap = min(c.cap for c in g)
    X_out = np.empty((X0.size, a0[7].size))
    return (mod.rhs_cs, a0[0], a0[1], X0, a0[3], U, P, W, a0[7], a0[8], a0[9],
            cap, X_out, H0)


def run_lockstep(g: list[Case]):
    c = g[0]
    if getattr(c, "mod", None) is None:
        for o in g:
            o.mod = ensemble_module(c.asm)
    args = _ensemble_args(g, c.mod)
    out = lockstep_bs23(*args)
    return out, args[12].reshape(len(g), -1, args[12].shape[1])


def run_alone(c: Case):
    a = c.call()
    out = bs23(c.rhs, *a)
    return out, a[16]


def _point(c: Case) -> str:
    """The case's design point and wind kind: its factors without the wind's seed."""
    return repr(sorted((k, v) for k, v in c.job["factors"].items() if k != "seed"))


def _ensembles(g: list[Case], K: int, order: str) -> list[list[Case]]:
    """The group ``g`` cut into ensembles of K: in map order, sorted by the step cap, or
    one design point's seeds together (then by cap)."""
    if order == "cap":
        g = sorted(g, key=lambda c: c.cap)
    elif order == "point":
        g = sorted(g, key=lambda c: (_point(c), c.cap))
    return [g[i:i + K] for i in range(0, len(g), K)]


_ORDERS = {"map": "map order", "cap": "sorted by cap", "point": "a design point's seeds"}


def steps(cases: list[Case], ks) -> None:
    gs = groups(cases)
    sizes = sorted(collections.Counter(len(g) for g in gs).items())
    alone = {id(c): run_alone(c)[0] for c in cases}
    acc = sum(alone[id(c)][6] for c in cases)
    rej = sum(alone[id(c)][7] for c in cases)
    print(f"{len(cases)} cases in {len(gs)} groups of one system and the same input "
          f"times (sizes {sizes}); each case alone: {acc} accepted + {rej} rejected steps "
          f"(per case {acc / len(cases):.0f} + {rej / len(cases):.1f})")
    caps = np.array([c.cap for c in cases])
    print(f"  step caps {caps.min() * 1e3:.1f} / {np.median(caps) * 1e3:.1f} / "
          f"{caps.max() * 1e3:.1f} ms (min / median / max)")
    # K = 1 through the lockstep kernel: the same steps as the project's BS23?
    same = True
    for c in cases[:6]:
        (st, n_out, t, nfev, na, nr), X = run_lockstep([c])
        o, Xa = run_alone(c)
        same &= (na, nr) == (o[6], o[7]) and np.array_equal(X[0], Xa)
    print(f"  the lockstep kernel with K = 1 on 6 cases: the same steps and outputs bit "
          f"for bit as the project's BS23: {same}")
    for K in ks:
        for order, what in _ORDERS.items():
            tot_a = tot_r = own = 0
            for g in gs:
                for e in _ensembles(g, K, order):
                    (st, n_out, t, nfev, na, nr), _ = run_lockstep(e)
                    tot_a += na * len(e)
                    tot_r += nr * len(e)
                    own += sum(alone[id(c)][6] + alone[id(c)][7] for c in e)
            print(f"  K = {K} ({what}): "
                  f"case-steps {tot_a} accepted + {tot_r} rejected, "
                  f"{(tot_a + tot_r) / own - 1:+.1%} against each alone")


def cpu(cases: list[Case], ks, seconds: float, order: str = "cap") -> None:
    gs = groups(cases)
    print(f"{len(cases)} cases in {len(gs)} groups; CPU per case over all of them, alone and "
          f"in lockstep ensembles of K ({_ORDERS[order]} in each group), alternated for "
          f"{seconds:.0f} s; load average {os.getloadavg()[0]:.1f}")
    ens = {K: [e for g in gs for e in _ensembles(g, K, order)] for K in ks}
    for K in ks:  # warm (compile)
        for g in gs:
            run_lockstep(g[:K])
    for c in cases:
        _first_step(c)
        run_alone(c)
    ts = collections.defaultdict(list)
    t0 = time.time()
    while time.time() - t0 < seconds or not ts:
        c0 = time.process_time()
        for c in cases:
            run_alone(c)
        ts["alone"].append((time.process_time() - c0) / len(cases))
        c0 = time.process_time()
        for c in cases:
            bs23(c.rhs, *c.call(monitors=True))
        ts["alone, with monitors"].append((time.process_time() - c0) / len(cases))
        for K in ks:
            c0 = time.process_time()
            for e in ens[K]:
                run_lockstep(e)
            ts[f"lockstep K = {K}"].append((time.process_time() - c0) / len(cases))
    base = np.array(ts["alone"])
    for name, v in ts.items():
        r = np.array(v) / base
        print(f"  {name:22s} {np.median(v) * 1e3:6.3f} ms a case (min {min(v) * 1e3:.3f}); "
              f"per round against alone: median {np.median(r):.3f}x (quartiles "
              f"{np.quantile(r, 0.25):.3f}, {np.quantile(r, 0.75):.3f}); {len(v)} rounds")
    # accuracy: each case's frequency on the output grid, lockstep against alone
    alone = {id(c): run_alone(c) for c in cases}
    for K in ks:
        dmax = dnad = dpeak = 0.0
        st = 0
        for e in ens[K]:
            (status, *_), X = run_lockstep(e)
            st = min(st, status)
            i_f = e[0].asm.state_names.index("bus_f")  # the island's frequency [pu]
            for k, c in enumerate(e):
                fa, fl = alone[id(c)][1][i_f], X[k, i_f]
                dmax = max(dmax, float(np.max(np.abs(fl - fa))))
                dnad = max(dnad, abs(float(np.min(fl) - np.min(fa))))
                dpeak = max(dpeak, abs(float(np.max(np.abs(fl - 1.0))
                                             - np.max(np.abs(fa - 1.0)))))
        print(f"  K = {K}: {'all ok' if st == 0 else 'a FAILED run'}; the frequency on the "
              f"0.1-s output grid against the case alone: largest deviation "
              f"{dmax * 50e3:.5f} mHz, of its minimum {dnad * 50e3:.5f} mHz, of its largest "
              f"deviation from 50 Hz {dpeak * 50e3:.5f} mHz")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["steps", "rhs", "cpu", "all"], nargs="?", default="all")
    ap.add_argument("--points", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--cases", type=int, default=0, help="first N cases of the map (0: all)")
    ap.add_argument("--k", type=int, nargs="+", default=None)
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--order", choices=sorted(_ORDERS), default="cap",
                    help="cpu: the cases of an ensemble (default: sorted by cap)")
    a = ap.parse_args(argv)
    if a.what == "all" and not a.cases:
        a.cases = 8  # one system's cases: a short run (each system compiles its own kernels)
    c0 = time.process_time()
    cases = capture(a.points, a.seeds, a.cases)
    print(f"{len(cases)} cases captured ({time.process_time() - c0:.1f} s CPU)")
    if a.what in ("steps", "all"):
        steps(cases, a.k or [2, 4, 8])
    if a.what in ("rhs", "all"):
        rhs_costs(cases, a.k or [1, 4, 8])
    if a.what in ("cpu", "all"):
        cpu(cases, a.k or [1, 2, 4, 8], a.seconds if a.what == "cpu" else 8.0, a.order)


if __name__ == "__main__":
    main()
