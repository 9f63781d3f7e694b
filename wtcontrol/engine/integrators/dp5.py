"""The compiled Dormand-Prince 5(4) integrator of the fast path."""

from __future__ import annotations

import numpy as np

from ...runtime.jit import kernel
from ..interp import rhs_at
from ..signatures import typed
from .common import (
    PI_BETA,
    copy_into,
    initial_step,
    integrator_doc,
    monitor_value,
    monitors_start,
    record_start,
)

__all__ = ["dp5", "DP_A", "DP_B", "DP_C", "DP_E", "DP_P"]

# Dormand-Prince 5(4) with FSAL, the 4th-order continuous extension, SciPy's error norm
# (RMS of err / (atol + rtol max(|x|, |x_new|))) with Gustafsson's PI step control (Hairer's
# dopri5, beta 0.04; factors 0.2-10, safety 0.9), terminal monitors located by bisection on
# the continuous extension, and Hairer's stiffness test (h |lambda| estimated from the last
# two stages: 15 hits in a row with steps below ``stiff_step`` mean the problem is stiff
# and the caller hands the rest of the segment to an implicit method).
# dp5 returns (status, n_out, t, event, t_event, nfev, naccept, nreject): status 0 reached
# t1, 1 terminal monitor ``event`` at ``t_event``, 2 stiff at ``t``, -1 step size too small
# (or the state not finite).  X_out[:, :n_out] holds the state at t_eval[:n_out]; x_end the
# state at t, x_event the state at the event.


DP_C = np.array([0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0])
DP_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0],
])
DP_B = np.array([35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0,
                 11.0 / 84.0])
DP_E = np.array([-71.0 / 57600.0, 0.0, 71.0 / 16695.0, -71.0 / 1920.0, 17253.0 / 339200.0,
                 -22.0 / 525.0, 1.0 / 40.0])
DP_P = np.array([
    [1.0, -8048581381.0 / 2820520608.0, 8663915743.0 / 2820520608.0,
     -12715105075.0 / 11282082432.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200.0 / 32700410799.0, -68118460800.0 / 10900136933.0,
     87487479700.0 / 32700410799.0],
    [0.0, -1754552775.0 / 470086768.0, 14199869525.0 / 1410260304.0,
     -10690763975.0 / 1880347072.0],
    [0.0, 127303824393.0 / 49829197408.0, -318862633887.0 / 49829197408.0,
     701980252875.0 / 199316789632.0],
    [0.0, -282668133.0 / 205662961.0, 2019193451.0 / 616988883.0,
     -1453857185.0 / 822651844.0],
    [0.0, 40617522.0 / 29380423.0, -110615467.0 / 29380423.0, 69997945.0 / 29380423.0],
])


@kernel
def _dense(i, theta, hh, x, K):
    # component i of the continuous extension at t + theta hh
    s = 0.0
    th = theta
    for m in range(4):
        c = 0.0
        for j in range(7):
            c += K[j, i] * DP_P[j, m]
        s += c * th
        th *= theta
    return x[i] + hh * s


@typed("dp5")
@integrator_doc()
def dp5(rhs, t0, t1, x0, tu, U, p, w, t_eval, rtol, atol, max_step, stiff_step, mon_kind,
        mon_idx, mon_thr, mon_dir, X_out, x_end, x_event):
    """Integrate ``rhs`` from ``t0`` to ``t1`` by Dormand-Prince 5(4) (compiled on first call).

    FSAL, the 4th-order continuous extension for the output and the monitors, SciPy's error
    norm, Gustafsson PI step control (:data:`wtcontrol.engine.integrators.common.PI_BETA`) and
    Hairer's stiffness test (Hairer, Norsett & Wanner, Solving ODEs I, Sec. II.5 and
    IV.2; the comment above the tableau).  Under JIT the call takes these arguments
    positionally.
    """
    n = x0.size
    nmon = mon_kind.size
    u = np.empty(U.shape[0])
    K = np.empty((7, n))
    x = x0.copy()
    xs = np.empty(n)
    xn = np.empty(n)
    nfev = 0
    naccept = 0
    nreject = 0
    rhs_at(rhs, t0, x, tu, U, p, w, u, K[0])
    nfev += 1
    h = initial_step(rhs, t0, t1, x, K[0], tu, U, p, w, u, xs, K[1], rtol, atol, max_step,
                      4)
    nfev += 1
    g_old = monitors_start(t0, x, tu, U, u, mon_kind, mon_idx, mon_thr)
    k_out = record_start(t0, x, t_eval, X_out)
    t = t0
    err_old = 1e-4
    n_stiff = 0
    n_nonstiff = 0
    while t < t1:
        min_step = 10.0 * (np.nextafter(t, np.inf) - t)
        h = min(h, max_step)
        if h < min_step:
            h = min_step
        rejected = False
        while True:
            if not h >= min_step:  # also a step gone NaN (a state not finite)
                copy_into(x_end, x)
                return -1, k_out, t, -1, t, nfev, naccept, nreject
            t_new = t + h
            if t_new > t1:
                t_new = t1
            hh = t_new - t
            for s in range(1, 6):
                for i in range(n):
                    acc = 0.0
                    for j in range(s):
                        acc += DP_A[s, j] * K[j, i]
                    xs[i] = x[i] + hh * acc
                rhs_at(rhs, t + DP_C[s] * hh, xs, tu, U, p, w, u, K[s])
            for i in range(n):
                acc = 0.0
                for j in range(6):
                    acc += DP_B[j] * K[j, i]
                xn[i] = x[i] + hh * acc
            rhs_at(rhs, t_new, xn, tu, U, p, w, u, K[6])
            nfev += 6
            err = 0.0
            for i in range(n):
                e = 0.0
                for j in range(7):
                    e += DP_E[j] * K[j, i]
                sc = atol + max(abs(x[i]), abs(xn[i])) * rtol
                err += (hh * e / sc) ** 2
            err = np.sqrt(err / n)
            if not np.isfinite(err):
                nreject += 1
                rejected = True
                h = 0.2 * hh
                continue
            if err < 1.0:
                # PI step-size control (Gustafsson; Hairer's dopri5 with beta = PI_BETA)
                if err == 0.0:
                    factor = 10.0
                else:
                    factor = 0.9 * err ** (-0.2 + 0.75 * PI_BETA) * err_old ** PI_BETA
                    factor = min(10.0, max(0.2, factor))
                if rejected:
                    factor = min(1.0, factor)
                err_old = max(err, 1e-4)
                h = hh * factor
                break
            nreject += 1
            rejected = True
            h = hh * max(0.2, 0.9 * err ** -0.2)
        naccept += 1
        # terminal monitors: the earliest crossing in the requested direction
        ev = -1
        th_ev = 2.0
        for m in range(nmon):
            if mon_kind[m] == 0:  # a state monitor read in place (hermite_step_end)
                g_new = xn[mon_idx[m]] - mon_thr[m]
            else:
                g_new = monitor_value(m, t_new, xn, tu, U, u, mon_kind, mon_idx, mon_thr)
            go = g_old[m]
            d = mon_dir[m]
            hit = ((d <= 0 and go > 0.0 and g_new <= 0.0)
                   or (d >= 0 and go < 0.0 and g_new >= 0.0))
            if hit:
                lo = 0.0
                hi = 1.0
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    if mon_kind[m] == 0:
                        gm = _dense(mon_idx[m], mid, hh, x, K) - mon_thr[m]
                    else:
                        gm = monitor_value(m, t + mid * hh, x, tu, U, u, mon_kind, mon_idx,
                                      mon_thr)
                    if (gm > 0.0) == (go > 0.0) and gm != 0.0:
                        lo = mid
                    else:
                        hi = mid
                if hi < th_ev:
                    th_ev = hi
                    ev = m
            g_old[m] = g_new
        t_stop = t_new if ev < 0 else t + th_ev * hh
        while k_out < t_eval.size and t_eval[k_out] <= t_stop:
            theta = (t_eval[k_out] - t) / hh
            for i in range(n):
                X_out[i, k_out] = _dense(i, theta, hh, x, K)
            k_out += 1
        if ev >= 0:
            for i in range(n):
                x_event[i] = _dense(i, th_ev, hh, x, K)
                x_end[i] = x_event[i]
            return 1, k_out, t_stop, ev, t_stop, nfev, naccept, nreject
        # stiffness test (Hairer's dopri5): h |lambda| from the last two stages
        num = 0.0
        den = 0.0
        for i in range(n):
            num += (K[6, i] - K[5, i]) ** 2
            den += (xn[i] - xs[i]) ** 2
        hlam = hh * np.sqrt(num / den) if den > 0.0 else 0.0
        if hh < stiff_step and hlam > 3.25:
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
            K[0, i] = K[6, i]
        t = t_new
    copy_into(x_end, x)
    return 0, k_out, t, -1, t, nfev, naccept, nreject
