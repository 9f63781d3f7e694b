"""How far any explicit Runge-Kutta method of third order could cut BS23's evaluations.

On the island the compiled BS23's step is held by stability, not accuracy: its cap
(``simulation.run._stable_step``, 0.9 of the largest stable step for the Jacobian's
eigenvalues) is what sets the step count.  A method with more stages can have a larger
stability region, and what counts is the region per right-hand-side evaluation.  This script
asks how much that could give at best on the systems this project runs: along each 600-s run
(the 16 accuracy cases of ``bench_accuracy.py``: MPPT at -1 deg, f-reg, P-reg and c-reg at
3.3 deg, normal and extreme reference wind, 22 % and 36 % island; ``--farm`` adds the
20-turbine individual farm in its coherent normal field) it takes the Jacobian every
``--every`` seconds on the run's own trajectory and computes, for each stability polynomial,
the step the same 0.9 safety allows on those eigenvalues, and from it the evaluations a
600-s run would take: each Jacobian stands for ``--every`` seconds, each 1-s input interval
split into ceil(1 / h) equal steps (BS23's steps end on the input samples), ``s`` evaluations
a step (FSAL methods: ``s`` stages after the first).

The polynomials: BS23's (the cubic Taylor polynomial, 3 evaluations), the classic RK4
(4), and for s = 4 and 5 stages of third order, and 5 stages of fourth order, the free
coefficients chosen to minimise the evaluations over all the cases (a grid search: the best
any s-stage method of that order could do on linear stability alone; whether a tableau with
an error estimator realises it, and whether accuracy then holds the step, is not asked).
The column ``BS23 run`` is the evaluations BS23 took (``simulate``'s count, its rejected
steps included): the consistency check that the cap model explains the step count.

    python benchmarks/bench_step_bound.py [--every 20] [--farm] [--case 22% 36%]
"""

from __future__ import annotations

import argparse
from math import factorial

import numpy as np
from bench_accuracy import T_END, island_cases

from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.models.wind import REFERENCE_SEEDS, turbine_winds
from wtcontrol.simulation import run as _run
from wtcontrol.simulation import simulate

SAFETY = _run.CAP_SAFETY  # the step cap's safety factor (simulation.run._stable_step)
TAYLOR3 = [1.0 / factorial(k) for k in range(4)]
TAYLOR4 = [1.0 / factorial(k) for k in range(5)]


def _captured(asm, inputs, params):
    """The run, and the packed parameters and input record its fast path used."""
    got = {}
    orig = _run._run_fast

    def spy(asm_, p, tu, U, *a, **k):
        got.update(p=p, tu=tu, U=U)
        return orig(asm_, p, tu, U, *a, **k)

    _run._run_fast = spy
    try:
        res = simulate(asm, inputs, T_END, params=params)
    finally:
        _run._run_fast = orig
    return res, got


def spectra(asm, inputs, params, every: float):
    """The decaying eigenvalues of the Jacobian every ``every`` s along the run, and the run."""
    res, got = _captured(asm, inputs, params)
    w = np.zeros(asm.layout.nw)
    out = []
    for tt in np.arange(0.0, T_END, every):
        i = int(np.searchsorted(res.t, tt))
        J = asm.fast.jacobian(float(res.t[i]), np.ascontiguousarray(res.x[:, i]), got["tu"],
                              got["U"], got["p"], w)
        ev = np.linalg.eigvals(J)
        out.append(ev[(ev.real < 0) & (np.abs(ev) > 1e-9)])
    return out, res


_H = np.linspace(1e-3, 0.6, 2400)


def stable_step(coef, ev) -> float:
    """The largest h on the grid ``_H`` below which |P(h lambda)| <= 1 for every lambda."""
    z = _H[:, None] * ev[None, :]
    bad = (np.abs(np.polyval(coef[::-1], z)) > 1.0 + 1e-12).any(axis=1)
    return float(_H[np.argmax(bad) - 1] if bad.any() else _H[-1])


def evaluations(coef, stages: int, spec, every: float) -> float:
    """Evaluations of a 600-s run: each Jacobian's capped step for ``every`` s of 1-s intervals."""
    total = 0.0
    for ev in spec:
        h = SAFETY * stable_step(coef, ev)
        total += every * stages * np.ceil(1.0 / h)
    return total


def main(cases=("22%", "36%"), every: float = 20.0, farm: bool = False) -> None:
    runs = []
    for case, wind_name, reg, _, asm, inputs, prm in island_cases(cases):
        spec, res = spectra(asm, inputs, prm, every)
        runs.append((f"{case} {wind_name} {reg}", spec, res.meta["integration"]))
    if farm:
        field = turbine_winds("normal", REFERENCE_SEEDS["normal"], T_END)
        asm = build_island(regulator="f-reg", farm="individual", n_turbines=20)
        spec, res = spectra(asm, island_inputs(asm, field), None, every)
        runs.append(("22% normal f-reg, 20 turbines", spec, res.meta["integration"]))

    island = [spec for label, spec, _ in runs if not label.endswith("turbines")]

    def total(coef, s):
        return sum(evaluations(coef, s, spec, every) for spec in island)

    best43 = min((total(TAYLOR3 + [a], 4), a) for a in np.linspace(0.0, 1 / 24, 43))
    best53 = min((total(TAYLOR3 + [a, b], 5), a, b)
                 for a in np.linspace(0.0, 1 / 24, 22) for b in np.linspace(0.0, 0.008, 17))
    best54 = min((total(TAYLOR4 + [a], 5), a) for a in np.linspace(0.0, 1 / 120, 43))
    methods = [("BS23", TAYLOR3, 3), ("RK4", TAYLOR4, 4),
               (f"s4 p3 a4={best43[1]:.4f}", TAYLOR3 + [best43[1]], 4),
               (f"s5 p3 a4={best53[1]:.4f} a5={best53[2]:.4f}",
                TAYLOR3 + [best53[1], best53[2]], 5),
               (f"s5 p4 a5={best54[1]:.5f}", TAYLOR4 + [best54[1]], 5)]
    print(f"Evaluations of a 600-s run predicted from the step cap (safety {SAFETY}, Jacobians "
          f"every {every:g} s, 1-s input intervals split evenly), the free coefficients chosen "
          "over the island cases")
    head = f"{'case':32s} {'BS23 run':>9s} " + " ".join(f"{m[0].split()[0]:>8s}" for m in methods)
    print(head)
    sums = np.zeros(len(methods))
    for label, spec, stats in runs:
        ev = [evaluations(c, s, spec, every) for _, c, s in methods]
        if not label.endswith("turbines"):
            sums += ev
        print(f"{label:32s} {stats['nfev']:9d} " + " ".join(
            f"{e / ev[0]:8.3f}" for e in ev) + f"   (BS23 predicted {ev[0]:.0f})")
    print("\nover the island cases, against BS23's predicted evaluations:")
    for (name, _, _), s in zip(methods, sums, strict=True):
        print(f"  {name:36s} {s / sums[0]:.3f}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", nargs="+", default=["22%", "36%"])
    ap.add_argument("--every", type=float, default=20.0)
    ap.add_argument("--farm", action="store_true")
    a = ap.parse_args()
    if not 0.0 < a.every < T_END:
        ap.error(f"--every {a.every:g}: the Jacobians' spacing must be in (0, {T_END:g}) s")
    main(tuple(a.case), a.every, a.farm)
