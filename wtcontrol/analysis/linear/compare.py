"""The linear model against the nonlinear one: a step of an input simulated both ways
(:func:`step_compare`, :class:`StepComparison`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ...core.params import ParameterError
from .linearisation import linearize
from .operating import OperatingPoint

__all__ = [
    "StepComparison",
    "step_compare",
]


_DISCRETE: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}


def _discretise(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation (Ad, Bd) of dx' = A x + B u over ``dt`` from the
    exponential of [[A, B], [0, 0]] dt; remembered for the last few (A, B, dt): the steps of
    one operating point share their linear model."""
    key = (A.shape, B.shape, A.tobytes(), B.tobytes(), float(dt))
    hit = _DISCRETE.get(key)
    if hit is None:
        n, m = B.shape
        M = np.zeros((n + m, n + m))
        M[:n, :n] = A * dt
        M[:n, n:] = B * dt
        E = scipy.linalg.expm(M)
        hit = (E[:n, :n].copy(), E[:n, n:].copy())
        if len(_DISCRETE) >= 16:
            _DISCRETE.clear()
        _DISCRETE[key] = hit
    return hit


@dataclass
class StepComparison:
    """A step simulated on the nonlinear system and on its linearisation.

    ``rel_error[name]`` = max |dy_nl - dy_lin| / max |dy_nl| for each compared output.

    Parameters
    ----------
    input : str
        The external input stepped (a name of ``asm.inputs``).
    size : float
        The step of the input [the input's unit, e.g. m/s for ``"v"``, pu for ``"f"``].
    t : ndarray
        Sample times [s] from the step at t = 0.
    y_nl : dict of str to ndarray
        Deviation of each compared output from its equilibrium value on the nonlinear
        system, at ``t`` [the output's unit].
    y_lin : dict of str to ndarray
        The same deviations on the linear model.
    y0 : dict of str to float
        The equilibrium value of each compared output [the output's unit].
    rel_error : dict of str to float
        The relative error max |y_nl - y_lin| / max |y_nl| [-] of each output whose nonlinear peak deviation
        exceeds its floor (the others are left out).
    peak : dict of str to float
        The peak deviation max |y_nl| of each compared output [the output's unit].
    status : str
        The nonlinear simulation's solver status.
    """

    input: str
    size: float
    t: np.ndarray
    y_nl: dict[str, np.ndarray]
    y_lin: dict[str, np.ndarray]
    y0: dict[str, float]
    rel_error: dict[str, float]
    peak: dict[str, float]
    status: str

    @property
    def worst(self) -> tuple[str, float]:
        """The output with the largest relative error and that error [-]: ``(name, error)``."""
        k = max(self.rel_error, key=self.rel_error.get)
        return k, self.rel_error[k]


def _step_states(Ad: np.ndarray, bd: np.ndarray, n_t: int) -> np.ndarray:
    """The states x_0 .. x_{n_t - 1} of x_{k+1} = Ad x_k + bd from x_0 = 0, as columns.

    By doubling: with x_k = sum_{i<k} Ad^i bd, x_{m+j} = Ad^m x_j + x_m, so the first m
    columns give the next m in one matrix product (log2(n_t) products of the n x n power by
    an n x m block, instead of n_t matrix-vector products in Python: ~2.5 ms a step
    comparison at 1201 samples).  The same sums in another order: equal to the recursion
    to rounding (tested)."""
    n = Ad.shape[0]
    X = np.zeros((n, n_t))
    if n_t < 2:
        return X
    X[:, 1] = bd
    m, P = 2, Ad @ Ad  # columns 0 .. m-1 known; P = Ad^m
    while m < n_t:
        k = min(m, n_t - m)
        xm = Ad @ X[:, m - 1] + bd
        X[:, m:m + k] = P @ X[:, :k] + xm[:, None]
        m *= 2
        if m < n_t:
            P = P @ P
    return X


def step_compare(opp: OperatingPoint, input: str, size: float, t_end: float = 60.0,
                 outputs: Sequence[str] = ("omega", "P_g", "beta"), dt: float = 0.05,
                 min_peak: Mapping[str, float] | None = None,
                 **lin_kw) -> StepComparison:
    """A step of one input simulated on the nonlinear assembly and on its linearisation.

    Steps ``input`` by ``size`` at t = 0 from the equilibrium ``opp``; simulates it on the
    nonlinear assembly (:func:`wtcontrol.simulation.simulate`, fast path, rtol 1e-8, atol
    1e-10) and on :func:`linearize` (exact zero-order-hold discretisation of the constant
    input); compares ``outputs``.  Outputs whose nonlinear peak deviation is below
    ``min_peak`` (default 1e-9) are left out of the relative errors (their ratio is noise).

    Parameters
    ----------
    opp : OperatingPoint
        The equilibrium stepped from (:func:`operating_point`).
    input : str
        The external input stepped (a name of ``opp.asm.inputs``).
    size : float
        The step [the input's unit, e.g. m/s for ``"v"``, pu for ``"f"``].
    t_end : float
        Simulated time after the step [s].
    outputs : sequence of str
        The outputs compared (names of ``opp.asm.outputs``).
    dt : float
        Sample interval of the comparison and of the discretisation [s].
    min_peak : dict of str to float, optional
        Per output, the nonlinear peak deviation [the output's unit] below which it is left
        out of the relative errors (default 1e-9 for each).
    **lin_kw
        ``path``, ``sides``, ``setpoint_mode`` for :func:`linearize`.

    Returns
    -------
    StepComparison
        Both responses, the equilibrium values, the peaks and the relative errors.

    Raises
    ------
    ParameterError
        ``input`` is not an input of the assembly.
    """
    from ...simulation.run import SolverPolicy, simulate

    asm = opp.asm
    if input not in asm.inputs:
        raise ParameterError(f"{asm.name}: no input {input!r}; inputs {asm.inputs}")
    ins = dict(opp.inputs)
    ins[input] = ins[input] + size
    t = np.arange(0.0, t_end + 1e-9, dt)
    refs = {k: v for k, v in opp.params.items() if k.startswith("user_ref_")}
    res = simulate(asm, ins, t_end, params={**opp.overrides, **refs}, x0=opp.x, t_out=t,
                   policy=SolverPolicy(rtol=1e-8, atol=1e-10))
    sig0 = opp.signals()
    lin = linearize(opp, **lin_kw)
    A, B, C, D = (np.asarray(m, float) for m in (lin.A, lin.B, lin.C, lin.D))
    j = asm.inputs.index(input)
    # exact discretisation of dx' = A dx + B du (du constant)
    Ad, Bd = _discretise(A, B, dt)
    X = _step_states(Ad, Bd[:, j] * size, t.size)
    y_nl, y_lin, rel, peak = {}, {}, {}, {}
    floor = dict(min_peak or {})
    tt = res.t
    for name in outputs:
        iy = list(lin.output_labels).index(name)
        ylin = C[iy] @ X + D[iy, j] * size
        ynl = np.interp(t, tt, res[name]) - sig0[name]
        y_nl[name], y_lin[name] = ynl, ylin
        pk = float(np.max(np.abs(ynl)))
        peak[name] = pk
        if pk > floor.get(name, 1e-9):
            rel[name] = float(np.max(np.abs(ynl - ylin)) / pk)
    return StepComparison(input, size, t, y_nl, y_lin, {k: sig0[k] for k in outputs}, rel,
                          peak, res.status)
