"""A compiled Bogacki-Shampine 3(2) integrator for the fast path.

Why: on the island the explicit step is held by stability, not accuracy -- the -12 +- 24j /s
pair of the pitch actuator, speed filter and converter caps DP5 at ~0.12 s -- so what
counts is the stability region per right-hand-side evaluation.  Along the island's
eigenvalues (600-s normal-wind run, Jacobians every 30 s) the largest stable steps are
DP5 0.128 s for 6 evaluations, RK4 0.100 s for 4, Tsit5 0.133 s for 6, BS23 0.096 s for 3
(FSAL): BS23 needs 0.67 of DP5's evaluations per second simulated
(``benchmarks/bench_accuracy.py`` decides whether its third order meets the bounds).

Bogacki & Shampine 1989 (Appl. Math. Lett. 2, 321-325): c = (0, 1/2, 3/4, 1), FSAL, third
order with an embedded second-order solution; error norm as SciPy's (RMS of err / (atol +
rtol max(|x|, |x_new|))), Gustafsson PI step control as :func:`wtcontrol.engine.integrators.dp5.dp5` with
the order-3 exponents; dense output the cubic Hermite interpolant of x and f at both ends
(BS23's own continuous extension); monitors located by bisection on it.  Steps end on the
input samples (as ROS34PW2's): the linearly interpolated inputs have a kink at each sample,
and a step across one is only first order there -- ending the steps on them cut the
frequency error 3-8x over the 16 cases of ``bench_accuracy.py`` (0.092 -> 0.015 mHz at rtol
1e-6), which let the default rtol go to 1e-5 (0.05 mHz) and extreme-wind runs take 2/3 of
the evaluations.  The steps left to the next sample are made equal (the
proposal h gives ceil(d / h) of them), so no sliver step is left before a sample.  Hairer's
stiffness test as in DP5 (h |lambda| from the last two stages, near the stability
boundary with steps below ``stiff_step``, 15 times in a row): the caller hands the rest of
the segment to an implicit method (status 2).

Same signature and returns as :func:`wtcontrol.engine.integrators.dp5.dp5`.
"""

from __future__ import annotations

import numpy as np

from ...runtime.jit import JIT, borrow, inline_kernel, kernel
from .common import (
    PI_BETA,
    copy_into,
    hermite,
    initial_step,
    integrator_doc,
    monitors_start,
    record_start,
)
from .common import hermite_step_end as _hermite_step_end_k

# the default integrator inlines its per-stage and per-step helpers (the right-hand side
# call with the input interpolation, monitors and output samples): ~7 % of an island
# run, for ~1-2 s more compile on a new user's first run; DP5 and ROS34PW2 call them
_hermite_step_end = inline_kernel(_hermite_step_end_k)


@inline_kernel
def _rhs_at(lo, rhs, t, x, tu, UT, p, w, u, dx):
    # rhs_at with the input search started at the interval ``lo`` of the previous stage
    # (returned for the next): interp_rows_from written out, the same interval and the
    # same floats.  Inlined with the stage, not a call: the call of interp_rows_from and
    # its call of _rows_at (each with some twenty arguments of the arrays' fields on the
    # stack, and their reference-count calls) were ~15 % of a map case's step.  The
    # record comes transposed (UT: a row of every input per sample): a sample's inputs are
    # contiguous and their interpolation one vectorised loop, the same floats (on the
    # individual farm, 21 inputs, ~4 % of the integrator's time)
    n = tu.size
    if t <= tu[0]:
        lo = 0
        for i in range(UT.shape[1]):
            u[i] = UT[0, i]
    elif t >= tu[n - 1]:
        for i in range(UT.shape[1]):
            u[i] = UT[n - 1, i]
    else:
        if lo > n - 2:
            lo = n - 2
        while lo > 0 and tu[lo] > t:
            lo -= 1
        while tu[lo + 1] <= t:
            lo += 1
        hi = lo + 1
        a = (t - tu[lo]) / (tu[hi] - tu[lo])
        for i in range(UT.shape[1]):
            u[i] = UT[lo, i] + a * (UT[hi, i] - UT[lo, i])
    rhs(x, u, p, w, dx)
    return lo


@inline_kernel
def _capped_next(err, hh, max_step):
    """True when the next step is max_step whatever err_old: PI's factor (with err_old >=
    1e-4) is then at least max_step / hh <= 10.  Decided without the two pow calls of the
    factor (~2.5 % of an island run): err_old ** PI_BETA >= 1e-4 ** 0.04 = 0.6918 > 0.69,
    and for 0 < err < 1, err ** -(1/3 - 0.75 PI_BETA) >= err ** -0.25, as 1/3 - 0.75
    PI_BETA = 0.303 >= 0.25 -- so the step sizes are those of the factor, bit for bit."""
    return err > 0.0 and 10.0 * hh >= max_step and 0.9 * 0.69 * hh >= max_step * np.sqrt(
        np.sqrt(err))


__all__ = ["bs23", "BS_A", "BS_B", "BS_C", "BS_E"]

BS_C = np.array([0.0, 0.5, 0.75, 1.0])
BS_A = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.75, 0.0]])
BS_B = np.array([2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0])
# b - b^ over the four stages (b^ = 7/24, 1/4, 1/3, 1/8; the fourth stage is f(x_new))
BS_E = np.array([-5.0 / 72.0, 1.0 / 12.0, 1.0 / 9.0, -1.0 / 8.0])


@integrator_doc()
def _bs23_impl(rhs, t0, t1, x0, tu, U, p, w, t_eval, rtol, atol, max_step, stiff_step,
               mon_kind, mon_idx, mon_thr, mon_dir, X_out, x_end, x_event):
    """Integrate ``rhs`` from ``t0`` to ``t1`` by Bogacki-Shampine 3(2) (module docstring).

    Steps end on the input samples; dense output and monitors on the cubic Hermite
    interpolant.  Under JIT (:data:`bs23`) compiled on its first call and called with these
    arguments positionally; the same signature and returns as
    :func:`wtcontrol.engine.integrators.dp5.dp5`.
    """
    n = x0.size
    u = np.empty(U.shape[0])
    k0 = np.empty(n)
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    x = x0.copy()
    xs = np.empty(n)
    xn = np.empty(n)
    q = np.empty(n)  # each state's scaled error of a step
    UT = np.ascontiguousarray(U.T)  # the stages' inputs by sample (_rhs_at)
    lo = _rhs_at(0, rhs, t0, x, tu, UT, p, w, u, k0)
    h = initial_step(rhs, t0, t1, x, k0, tu, U, p, w, u, xs, k1, rtol, atol, max_step,
                      2)
    g_old = monitors_start(t0, x, tu, U, u, mon_kind, mon_idx, mon_thr)
    k_out = record_start(t0, x, t_eval, X_out)
    # the step loop in a call of its own: this frame keeps the work arrays alive while
    # the loop works on borrowed views of them (_bs23_steps)
    return _bs23_steps(rhs, t0, t1, tu, U, p, w, t_eval, rtol, atol, max_step,
                       stiff_step, mon_kind, mon_idx, mon_thr, mon_dir, X_out, x_end,
                       x_event, u, k0, k1, k2, k3, x, xs, xn, q, g_old, lo, h, k_out, UT)


@kernel
def _bs23_steps(rhs, t0, t1, tu, U, p, w, t_eval, rtol, atol, max_step, stiff_step,
                mon_kind, mon_idx, mon_thr, mon_dir, X_out, x_end, x_event, u, k0, k1, k2,
                k3, x, xs, xn, q, g_old, lo, h, k_out, UT):
    """The step loop of :func:`_bs23_impl` from (t0, x, k0 = f(t0, x)) with the first
    step ``h``, the input interval ``lo``, the monitors' values ``g_old`` and ``k_out``
    output samples filled, and the input record also transposed (``UT``, one row per
    sample: the stages' inputs, :func:`_rhs_at`); the same returns.

    Every array is used through a borrowed view (:func:`wtcontrol.runtime.jit.borrow`):
    the caller holds the arrays for the whole call, and the views' null memory-info
    pointers make the atomic reference counts of each call in the loop (the right-hand
    side's arguments, the input interpolation's) no-ops: ~0.4 of the ~0.6 us of a step's
    own work on the island, with the same arithmetic, bit for bit.
    """
    tu, U, p, w, t_eval = borrow(tu), borrow(U), borrow(p), borrow(w), borrow(t_eval)
    UT = borrow(UT)
    mon_kind, mon_idx = borrow(mon_kind), borrow(mon_idx)
    mon_thr, mon_dir = borrow(mon_thr), borrow(mon_dir)
    X_out, x_end, x_event = borrow(X_out), borrow(x_end), borrow(x_event)
    u, k0, k1, k2, k3 = borrow(u), borrow(k0), borrow(k1), borrow(k2), borrow(k3)
    x, xs, xn, g_old, q = borrow(x), borrow(xs), borrow(xn), borrow(g_old), borrow(q)
    n = x.size
    nfev = 2
    naccept = 0
    nreject = 0
    t = t0
    err_old = 1e-4
    n_stiff = 0
    n_nonstiff = 0
    ntu = tu.size
    k_in = 0  # the next input sample after t
    while t < t1:
        min_step = 10.0 * (np.nextafter(t, np.inf) - t)
        h = min(h, max_step)
        if h < min_step:
            h = min_step
        while k_in < ntu and tu[k_in] <= t + min_step:
            k_in += 1
        rejected = False
        while True:
            if not h >= min_step:  # also a step gone NaN (a state not finite)
                copy_into(x_end, x)
                return -1, k_out, t, -1, t, nfev, naccept, nreject
            t_new = t + h
            if t_new > t1:
                t_new = t1
            if k_in < ntu and tu[k_in] < t1:
                # steps end on the input samples, where the linearly interpolated inputs
                # have their kinks: the steps left to the next sample are made equal (a
                # step across a kink is first order there: 3-8x the frequency error)
                d = tu[k_in] - t
                if t_new >= tu[k_in] - 1e-9 * h:
                    t_new = tu[k_in]
                else:
                    t_new = t + d / np.ceil(d / h)
            hh = t_new - t
            # the stages in separate vectors (views K[s] of one array would cost a
            # reference count each) -- the same arithmetic as the tableau BS_A, BS_B
            for i in range(n):
                xs[i] = x[i] + hh * (BS_A[1, 0] * k0[i])
            lo = _rhs_at(lo, rhs, t + BS_C[1] * hh, xs, tu, UT, p, w, u, k1)
            for i in range(n):
                xs[i] = x[i] + hh * (BS_A[2, 0] * k0[i] + BS_A[2, 1] * k1[i])
            lo = _rhs_at(lo, rhs, t + BS_C[2] * hh, xs, tu, UT, p, w, u, k2)
            for i in range(n):
                xn[i] = x[i] + hh * (BS_B[0] * k0[i] + BS_B[1] * k1[i] + BS_B[2] * k2[i])
            lo = _rhs_at(lo, rhs, t_new, xn, tu, UT, p, w, u, k3)
            nfev += 3
            # the scaled errors first (a loop without a sum: vectorised, its divisions
            # four at a time), then their squares summed in order -- the same value
            for i in range(n):
                e = BS_E[0] * k0[i] + BS_E[1] * k1[i] + BS_E[2] * k2[i] + BS_E[3] * k3[i]
                sc = atol + max(abs(x[i]), abs(xn[i])) * rtol
                q[i] = hh * e / sc
            err = 0.0
            for i in range(n):
                err += q[i] ** 2
            err = np.sqrt(err / n)
            if not np.isfinite(err):
                nreject += 1
                rejected = True
                h = 0.2 * hh
                continue
            if err < 1.0:
                if not rejected and _capped_next(err, hh, max_step):
                    # held by the step cap (stability), as the island's steps mostly are
                    err_old = max(err, 1e-4)
                    h = max_step
                    break
                if err == 0.0:
                    factor = 10.0
                else:
                    factor = (0.9 * err ** (-1.0 / 3.0 + 0.75 * PI_BETA)
                              * err_old ** PI_BETA)
                    factor = min(10.0, max(0.2, factor))
                if rejected:
                    factor = min(1.0, factor)
                err_old = max(err, 1e-4)
                h = hh * factor
                break
            nreject += 1
            rejected = True
            h = hh * max(0.2, 0.9 * err ** (-1.0 / 3.0))
        naccept += 1
        ev, th_ev, t_stop, k_out = _hermite_step_end(
            t, hh, t_new, x, xn, k0, k3, tu, U, u, mon_kind, mon_idx, mon_thr, mon_dir,
            g_old, t_eval, k_out, X_out)
        if ev >= 0:
            for i in range(n):
                x_event[i] = hermite(i, th_ev, hh, x, xn, k0, k3)
                x_end[i] = x_event[i]
            return 1, k_out, t_stop, ev, t_stop, nfev, naccept, nreject
        # stiffness test (as Hairer's for dopri5): h |lambda| estimated from the last two
        # stages (f at X_3 and at x_new); near the stability boundary (2.51 on the real
        # axis) with steps below stiff_step 15 times in a row: stiff.  The estimate is
        # made for the short steps only (the only ones it can flag)
        hlam = 0.0
        if hh < stiff_step:
            num = 0.0
            den = 0.0
            for i in range(n):
                num += (k3[i] - k2[i]) ** 2
                den += (xn[i] - xs[i]) ** 2
            hlam = hh * np.sqrt(num / den) if den > 0.0 else 0.0
        if hlam > 2.4:
            n_nonstiff = 0
            n_stiff += 1
            if n_stiff == 15:
                copy_into(x_end, xn)
                return 2, k_out, t_new, -1, t_new, nfev, naccept, nreject
        else:
            n_nonstiff += 1
            if n_nonstiff == 6:
                n_stiff = 0
        for i in range(n):
            x[i] = xn[i]
            k0[i] = k3[i]
        t = t_new
    copy_into(x_end, x)
    return 0, k_out, t, -1, t, nfev, naccept, nreject


if JIT:
    from ..signatures import typed

    # the same signature as the compiled DP5; compiled on its first call (fused._Lazy)
    bs23 = typed("dp5")(_bs23_impl)
    # on a cold cache compiled by a helper process beside the first system's right-hand
    # side (wtcontrol.runtime.precompile)
    bs23.precompiled_as = "bs23"
else:  # pragma: no cover - WTCONTROL_NO_JIT=1
    bs23 = _bs23_impl
