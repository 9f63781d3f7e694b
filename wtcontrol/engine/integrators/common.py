"""What the fast path's integrators share: the PI step-control exponent, the initial step
of an explicit embedded pair, terminal monitors and the cubic Hermite dense output with
its monitor bisection."""

from __future__ import annotations

import numpy as np

from ...runtime.jit import kernel
from ..interp import interp_row, rhs_at

__all__ = ["PI_BETA", "initial_step", "monitor_value", "hermite", "hermite_step_end"]

#: Gustafsson PI step control exponent (Hairer's dopri5 default)
PI_BETA = 0.04


@kernel
def monitor_value(m, t, x, tu, U, u, mon_kind, mon_idx, mon_thr):
    """Value of terminal monitor ``m`` at (t, x): the monitored signal minus its threshold.

    The signal is a state (kind 0) or an input row (kind 1); a crossing of zero is the event.

    Parameters
    ----------
    m : int
        Index of the monitor.
    t : float
        Time [s].
    x : numpy.ndarray
        State at ``t``.
    tu : numpy.ndarray
        Sample times of the input record [s].
    U : numpy.ndarray
        Input record, one row per input.
    u : numpy.ndarray
        Work buffer of the inputs (unused: an input monitor interpolates its row only).
    mon_kind : numpy.ndarray
        Per monitor: 0 a state, 1 an input row.
    mon_idx : numpy.ndarray
        Per monitor the state index or input row.
    mon_thr : numpy.ndarray
        Per monitor the threshold [the signal's unit].

    Returns
    -------
    float
        The signal minus the threshold [the signal's unit].
    """
    if mon_kind[m] == 0:
        return x[mon_idx[m]] - mon_thr[m]
    # an input monitor interpolates its own row only (the individual farm has one per
    # turbine: all rows for each cost a quarter of its integration time)
    return interp_row(t, tu, U, mon_idx[m]) - mon_thr[m]


@kernel
def initial_step(rhs, t0, t1, x, f0, tu, U, p, w, u, xs, f1, rtol, atol, max_step,
                  err_order):
    """The first step [s] of an explicit embedded pair whose error estimate has order ``err_order``.

    DP5 4, BS23 2: Hairer, Norsett & Wanner's rule (Solving ODEs I, Sec. II.4), as SciPy's
    select_initial_step, from f0 = f(t0, x); one evaluation of f (into ``f1``, ``xs``
    scratch).

    Parameters
    ----------
    rhs : numba first-class function
        The right-hand side ``rhs(x, u, p, w, dx)``.
    t0 : float
        Start time [s].
    t1 : float
        End time [s] (the step is at most t1 - t0 before the rule).
    x : numpy.ndarray
        State at ``t0``.
    f0 : numpy.ndarray
        The derivative dx/dt at (t0, x).
    tu : numpy.ndarray
        Sample times of the input record [s].
    U : numpy.ndarray
        Input record, one row per input.
    p : numpy.ndarray
        Parameter vector.
    w : numpy.ndarray
        Work array of the assembly.
    u : numpy.ndarray
        Work buffer of the inputs.
    xs : numpy.ndarray
        Work buffer of a state.
    f1 : numpy.ndarray
        Work buffer: dx/dt after the trial step.
    rtol : float
        Relative tolerance [-].
    atol : float
        Absolute tolerance [state units].
    max_step : float
        Largest step [s].
    err_order : int
        Order of the error estimate [-].

    Returns
    -------
    float
        The initial step [s], at most ``max_step``.
    """
    n = x.size
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol + abs(x[i]) * rtol
        d0 += (x[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0 = np.sqrt(d0 / n)
    d1 = np.sqrt(d1 / n)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, t1 - t0)
    for i in range(n):
        xs[i] = x[i] + h0 * f0[i]
    rhs_at(rhs, t0 + h0, xs, tu, U, p, w, u, f1)
    d2 = 0.0
    for i in range(n):
        sc = atol + abs(x[i]) * rtol
        d2 += ((f1[i] - f0[i]) / sc) ** 2
    d2 = np.sqrt(d2 / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (err_order + 1.0))
    return min(100.0 * h0, h1, max_step)


@kernel
def hermite(i, theta, hh, x0, x1, f0, f1):
    """Component ``i`` of the cubic Hermite interpolant of (x0, f0) and (x1, f1) over a step.

    Parameters
    ----------
    i : int
        Component.
    theta : float
        Fraction of the step [-], 0 at x0, 1 at x1.
    hh : float
        Step [s].
    x0 : numpy.ndarray
        State at the start of the step.
    x1 : numpy.ndarray
        State at its end.
    f0 : numpy.ndarray
        The derivative dx/dt at the start.
    f1 : numpy.ndarray
        The derivative dx/dt at the end.

    Returns
    -------
    float
        The interpolated component [its unit].
    """
    t2 = theta * theta
    t3 = t2 * theta
    return ((2.0 * t3 - 3.0 * t2 + 1.0) * x0[i] + (t3 - 2.0 * t2 + theta) * hh * f0[i]
            + (-2.0 * t3 + 3.0 * t2) * x1[i] + (t3 - t2) * hh * f1[i])


@kernel
def hermite_step_end(t, hh, t_new, x, xn, f0, f1, tu, U, u, mon_kind, mon_idx, mon_thr,
                      mon_dir, g_old, t_eval, k_out, X_out):
    """Monitors and output samples after an accepted step with cubic Hermite dense output.

    After an accepted step from (t, x, f0) to (t_new, xn, f1) with the cubic Hermite
    interpolant as dense output (ROS34PW2, BS23): the earliest terminal monitor crossing in
    its direction, located by bisection (``g_old`` updated), and the output samples up to
    it.

    Parameters
    ----------
    t : float
        Start of the step [s].
    hh : float
        The step [s].
    t_new : float
        End of the step [s].
    x : numpy.ndarray
        State at ``t``.
    xn : numpy.ndarray
        State at ``t_new``.
    f0 : numpy.ndarray
        The derivative dx/dt at ``t``.
    f1 : numpy.ndarray
        The derivative dx/dt at ``t_new``.
    tu : numpy.ndarray
        Sample times of the input record [s].
    U : numpy.ndarray
        Input record, one row per input.
    u : numpy.ndarray
        Work buffer of the inputs.
    mon_kind : numpy.ndarray
        Per monitor: 0 a state, 1 an input row.
    mon_idx : numpy.ndarray
        Per monitor the state index or input row.
    mon_thr : numpy.ndarray
        Per monitor the threshold.
    mon_dir : numpy.ndarray
        Per monitor the direction: < 0 falling, > 0 rising, 0 either.
    g_old : numpy.ndarray
        The monitors' values at ``t``; updated to those at ``t_new``.
    t_eval : numpy.ndarray
        Output times [s].
    k_out : int
        Output samples filled so far.
    X_out : numpy.ndarray
        Output states, filled up to the stop time.

    Returns
    -------
    event : int
        The monitor that fired first, or -1.
    theta : float
        Its fraction of the step [-] (2.0 without an event).
    t_stop : float
        ``t_new``, or the time of the event [s].
    k_out : int
        Output samples filled now.
    """
    n = x.size
    ev = -1
    th_ev = 2.0
    for m in range(mon_kind.size):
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
                    gm = hermite(mon_idx[m], mid, hh, x, xn, f0, f1) - mon_thr[m]
                else:
                    gm = monitor_value(m, t + mid * hh, x, tu, U, u, mon_kind, mon_idx, mon_thr)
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
            X_out[i, k_out] = hermite(i, theta, hh, x, xn, f0, f1)
        k_out += 1
    return ev, th_ev, t_stop, k_out
