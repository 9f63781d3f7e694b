"""Would treating the fast controller modes implicitly lift BS23's step? Steps and errors.

The compiled BS23's step on the island is held by its stability region: the speed filter and
converter pair (about -12 +- 25j 1/s) and the regulator's frequency filter (-20 1/s) cap it at
~0.08 s, so a 600-s run takes ~7 800 steps in normal wind.  A linearly implicit method that
treats only those few states implicitly would be stable for longer steps while each step
stays cheap (a solve of a few states, no full Jacobian).  This script measures whether the
steps it could take are in fact longer, before any compiled kernel is written for it.

The method: the Rosenbrock-W method ROS34PW2 (Rang & Angermann 2005, BIT 45: order 3 with
any W matrix, embedded order 2) with a *partial* W: the rows of the Jacobian J for the set S
of fast states (all columns), zero elsewhere, the time column zero (a W-method keeps its
order with any W).  The iteration matrix I/(h gamma) - W is then block triangular: the
other states' stage values are explicit, S's a solve of |S| unknowns.  S is taken from the
Jacobian at the start: the states with participation factor > 0.1 in the modes faster than
``--cut`` (1/s); the step cap is 2 / (the fastest remaining mode's modulus), s.  The error
control is SciPy's (RMS norm, factors 0.2-5, safety 0.9, exponent -1/3); steps end on the
wind's 1-s samples; W's rows are refreshed from a new Jacobian after each rejected step.
Python stepping over the compiled right-hand side: counts, not speed.

Printed per case: the fast set, BS23's steps and frequency error, and the partial-W method's
accepted + rejected steps, right-hand-side evaluations (the Jacobians' not counted: they
would be fewer in a kernel) and frequency error, at each ``--rtol``, all against DOP853 at
rtol 1e-10.  ``--stability`` prints instead the largest step for which the linearised step
map of the method (its amplification matrix on dx/dt = J x) has spectral radius <= 1, for
several choices of S, at the start of three 22 % cases.  ``--farm`` runs the 20-turbine
individual farm (each turbine its own rotor-effective wind) instead of the island cases.

    python benchmarks/bench_partitioned_w.py [--case 22% 36%] [--rtol 1e-4 1e-5] [--cut 10]
                                             [--stability] [--farm]
"""

from __future__ import annotations

import argparse
import re

import numpy as np

from wtcontrol.engine.integrators.rosenbrock import (
    ROS_ALPHA,
    ROS_B,
    ROS_GAMMA,
    ROS_GAMMA_MATRIX,
    transformed_tableau,
)
from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.models.wind import REFERENCE_SEEDS, reference_series, turbine_winds
from wtcontrol.simulation import SolverPolicy, simulate
from wtcontrol.simulation import run as srun

T_END = 600.0
REFERENCE = SolverPolicy(method="DOP853", rtol=1e-10, atol=1e-12)
CASES = (("mppt", -1.0), ("f-reg", 3.3), ("p-reg", 3.3), ("c-reg", 3.3))
RA, RC, RM, RE, R_ALPHA, _ = transformed_tableau()
F_BASE_MHZ = 50e3  # bus_f is in per unit of 50 Hz: 1 pu = 50 000 mHz


def _start(asm, inputs, params):
    prm = asm.check_params(params)
    tu, U, _ = srun.prepare_inputs(asm, inputs, T_END)
    u0 = {n: float(U[i, 0]) for i, n in enumerate(asm.inputs)}
    x0, _, prm = asm.start(u0, prm, given=params)
    p, w = asm.layout.pack_params(prm), np.zeros(asm.layout.nw)
    return x0, tu, U, p, w


def fast_set(J: np.ndarray, cut: float) -> tuple[np.ndarray, float]:
    """The states taking part (participation > 0.1) in the modes faster than ``cut`` [1/s],
    and the step cap 2 / |lambda| [s] of the fastest other mode (at most 1 s)."""
    ev, vec = np.linalg.eig(J)
    part = np.abs(vec) * np.abs(np.linalg.inv(vec)).T  # part[i, k]: state i in mode k
    fast = np.abs(ev) > cut
    S = np.flatnonzero((part[:, fast] > 0.1).any(axis=1)) if fast.any() else np.array([], int)
    slow = np.abs(ev[~fast])
    return S, min(1.0, 2.0 / slow.max()) if slow.size else 1.0


def partial_w(asm, inputs, params, S, rtol, h_cap, t_out):
    """Integrate by ROS34PW2 with the partial W of the fast states ``S``; the states on
    ``t_out`` (cubic Hermite between steps) and the counts."""
    x, tu, U, p, w = _start(asm, inputs, params)
    n = x.size
    N = np.setdiff1d(np.arange(n), S)

    def f(t, x):
        return asm.fast.rhs_t(t, x, tu, U, p, w)

    def w_rows(t, x):
        J = asm.fast.jacobian(t, x, tu, U, p, w)
        return J[np.ix_(S, S)], J[np.ix_(S, N)]

    atol = rtol / 100
    t, h = 0.0, 0.05
    JSS, JSN = w_rows(t, x)
    f0 = f(t, x)
    X = np.empty((n, t_out.size))
    X[:, 0] = x
    k = 1
    steps = rejected = nfev = 0
    while t < t_out[-1] - 1e-12:
        h = min(h, h_cap)
        i_next = np.searchsorted(tu, t * (1 + 1e-12) + 1e-12, side="right")
        t_next = min(tu[i_next] if i_next < tu.size else np.inf, t_out[-1])
        t_new = t_next if t + h >= t_next else t + h
        hh = t_new - t
        M_inv = np.linalg.inv(np.eye(S.size) / (hh * ROS_GAMMA) - JSS)
        Us = []
        for s in range(4):
            if s == 0:
                fs = f0
            else:
                fs = f(t + R_ALPHA[s] * hh, x + sum(RA[s, j] * Us[j] for j in range(s)))
                nfev += 1
            b = fs + sum(RC[s, j] / hh * Us[j] for j in range(s))
            u = np.empty(n)
            u[N] = hh * ROS_GAMMA * b[N]
            u[S] = M_inv @ (b[S] + JSN @ u[N])
            Us.append(u)
        xn = x + sum(RM[j] * Us[j] for j in range(4))
        e = sum(RE[j] * Us[j] for j in range(4))
        err = np.sqrt(np.mean((e / (atol + rtol * np.maximum(abs(x), abs(xn)))) ** 2))
        if not (np.isfinite(err) and err <= 1.0):
            rejected += 1
            h = hh * max(0.2, 0.9 * err ** (-1 / 3)) if np.isfinite(err) else 0.2 * hh
            JSS, JSN = w_rows(t, x)
            continue
        steps += 1
        f1 = f(t_new, xn)
        nfev += 1
        while k < t_out.size and t_out[k] <= t_new + 1e-12:
            th = (t_out[k] - t) / hh
            X[:, k] = ((2 * th**3 - 3 * th**2 + 1) * x + (th**3 - 2 * th**2 + th) * hh * f0
                       + (3 * th**2 - 2 * th**3) * xn + (th**3 - th**2) * hh * f1)
            k += 1
        if hh >= h * (1 - 1e-9):  # a step cut short by a sample keeps the proposal
            h = hh * (5.0 if err == 0 else min(5.0, 0.9 * err ** (-1 / 3)))
        x, f0, t = xn, f1, t_new
    return X, {"steps": steps, "rejected": rejected, "nfev": nfev}


def compare(label, asm, inputs, params, rtols, cut):
    ref = simulate(asm, inputs, T_END, params=params, policy=REFERENCE)
    bs = simulate(asm, inputs, T_END, params=params)
    fr = ref.states["bus_f"]
    x0, tu, U, p, w = _start(asm, inputs, params)
    S, cap = fast_set(asm.fast.jacobian(0.0, x0, tu, U, p, w), cut)
    names = [re.sub(r"^farm_t\d+_", "", asm.state_names[i]) for i in S]
    ib = asm.state_names.index("bus_f")
    st = bs.meta["integration"]
    cells = [f"BS23 {st['steps']}+{st['rejected']} steps {st['nfev']} evals "
             f"{np.max(np.abs(bs.states['bus_f'] - fr)) * F_BASE_MHZ:.4f} mHz"]
    for rtol in rtols:
        X, c = partial_w(asm, inputs, params, S, rtol, cap, ref.t)
        cells.append(f"rtol {rtol:g}: {c['steps']}+{c['rejected']} steps {c['nfev']} evals "
                     f"{np.max(np.abs(X[ib] - fr)) * F_BASE_MHZ:.4f} mHz")
    print(f"{label}: S {len(S)} ({', '.join(sorted(set(names)))}), cap {cap:.2f} s\n    "
          + "\n    ".join(cells), flush=True)


def amplification(J: np.ndarray, W: np.ndarray, h: float) -> np.ndarray:
    """ROS34PW2's step map on dx/dt = J x with the matrix W (standard form, Hairer &
    Wanner II, Sec. IV.7)."""
    n = J.shape[0]
    eye = np.eye(n)
    M_inv = np.linalg.inv(eye - h * ROS_GAMMA * W)
    K = []
    for i in range(4):
        arg = eye + sum(ROS_ALPHA[i, j] * K[j] for j in range(i)) if i else eye
        acc = h * J @ arg
        if i:
            acc = acc + h * W @ sum(ROS_GAMMA_MATRIX[i, j] * K[j] for j in range(i))
        K.append(M_inv @ acc)
    return eye + sum(ROS_B[i] * K[i] for i in range(4))


def stability() -> None:
    for reg in ("f-reg", "p-reg", "c-reg"):
        asm = build_island(regulator=reg, case="22%")
        x0, tu, U, p, w = _start(asm, island_inputs(asm, reference_series("normal")),
                                 {"pitch_beta0": 3.3})
        J = asm.fast.jacobian(0.0, x0, tu, U, p, w)
        names = asm.state_names
        print(f"{reg} (22 %, normal wind, start): largest step with spectral radius <= 1")
        for label, ends in (("none (W = 0)", ()), ("speed filter + converter",
                                                   ("speed_p_f", "conv_P_g")),
                            ("... + frequency filter", ("speed_p_f", "conv_P_g", "_f_m")),
                            ("... + hydro PID filters", ("speed_p_f", "conv_P_g", "_f_m",
                                                         "_x_d")),
                            ("all (full W)", ("",))):
            S = [i for i, nm in enumerate(names) if ends and nm.endswith(ends)]
            W = np.zeros_like(J)
            W[S, :] = J[S, :]
            h_ok = 0.0
            for h in np.arange(0.01, 1.005, 0.01):
                if max(abs(np.linalg.eigvals(amplification(J, W, h)))) > 1 + 1e-9:
                    break
                h_ok = h
            print(f"  {label:28s} |S| {len(S):2d}: {h_ok:.2f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", nargs="+", default=["22%", "36%"])
    ap.add_argument("--rtol", nargs="+", type=float, default=[1e-4, 1e-5])
    ap.add_argument("--cut", type=float, default=10.0)
    ap.add_argument("--stability", action="store_true")
    ap.add_argument("--farm", action="store_true")
    a = ap.parse_args()
    if a.stability:
        stability()
        return
    if a.farm:
        asm = build_island(regulator="f-reg", case="22%", farm="individual", n_turbines=20)
        wind = turbine_winds("normal", REFERENCE_SEEDS["normal"], duration=T_END)
        compare("20-turbine farm, f-reg, normal wind", asm, island_inputs(asm, wind), {},
                a.rtol, a.cut)
        return
    for case in a.case:
        for kind in ("normal", "extreme"):
            for reg, beta0 in CASES:
                asm = build_island(regulator=reg, case=case)
                compare(f"{case} {kind} {reg} beta0 {beta0:+.1f}", asm,
                        island_inputs(asm, reference_series(kind)), {"pitch_beta0": beta0},
                        a.rtol, a.cut)


if __name__ == "__main__":
    main()
