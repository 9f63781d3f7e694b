"""What the fast path's integrators share: the step loop's pieces around each method's stages.

Each method file (:mod:`.dp5`, :mod:`.bs23`, :mod:`.rosenbrock`) holds its tableau, its
stage computation and its error estimate; the pieces of the step loop they have in common
are here, as small compiled kernels: the contract of their arguments and returns
(:func:`integrator_doc`), the initial step (:func:`initial_guess`, :func:`initial_step`),
terminal monitors and the output samples at the start (:func:`monitors_start`,
:func:`record_start`), the step-size controller (:func:`step_factor`,
:func:`reject_factor`) and error norm (:func:`scaled_square`), steps that end on the input
samples (:func:`next_sample`, :func:`end_on_sample`), and the cubic Hermite dense output
with its monitor bisection and output samples (:func:`hermite_step_end`).  The layout
follows SciPy's ``integrate/_ivp`` (``common.py`` beside one module per method) and
diffrax (the step-size controller apart from the methods).  Each kernel keeps the
floating-point operations of the loops it replaced, in their order.  The explicit pairs'
per-step arithmetic (DP5's and BS23's step-size factor, error norm, stiffness test, DP5's
monitor bisection on its continuous extension) stays written out in their loops: as
calls or inlined kernels they cost 5-10 % of the integrator's time on an island run.
"""

from __future__ import annotations

import numpy as np

from ...runtime.jit import kernel
from ..interp import interp_row, rhs_at

__all__ = ["PI_BETA", "integrator_doc", "initial_guess", "initial_step", "monitor_value",
           "monitors_start", "record_start", "step_factor", "scaled_square", "reject_factor",
           "next_sample", "end_on_sample", "hermite", "hermite_step_end", "copy_into"]

#: Gustafsson PI step control exponent (Hairer's dopri5 default)
PI_BETA = 0.04

# the contract of every integrator (the signature "dp5" of wtcontrol.engine.signatures):
# its arguments and returns, appended to each method's docstring by integrator_doc
_CONTRACT = """

    Parameters
    ----------
    rhs : numba first-class function
        The generated module's ``rhs_c(x, u, p, w, dx)``
        (:data:`wtcontrol.engine.signatures.RHS_SIG`).
    t0 : float
        Start time [s].
    t1 : float
        End time [s].
    x0 : numpy.ndarray
        State at ``t0``, float64, contiguous.
    tu : numpy.ndarray
        Sample times of the input record [s], increasing.
    U : numpy.ndarray
        Input record, one row per input, one column per sample of ``tu``.
    p : numpy.ndarray
        Parameter vector (:meth:`wtcontrol.engine.layout.Layout.pack_params`).
    w : numpy.ndarray
        Work array of the assembly (``Layout.nw`` values).
    t_eval : numpy.ndarray
        Output times [s], increasing.
    rtol : float
        Relative tolerance [-].
    atol : float
        Absolute tolerance [state units].
    max_step : float
        Largest step [s].
{step_arg}    mon_kind : numpy.ndarray
        Per terminal monitor: 0 a state, 1 an input row (int64).
    mon_idx : numpy.ndarray
        Per monitor the state index or input row (int64).
    mon_thr : numpy.ndarray
        Per monitor the threshold [the signal's unit].
    mon_dir : numpy.ndarray
        Per monitor the direction of the crossing that ends the run: < 0 falling, > 0
        rising, 0 either.
    X_out : numpy.ndarray
        Filled with the state at ``t_eval``, shape (n_states, len(t_eval)).
    x_end : numpy.ndarray
        Filled with the state at the returned time ``t``.
    x_event : numpy.ndarray
        Filled with the state at the event (status 1).

    Returns
    -------
{status}    n_out : int
        Columns of ``X_out`` filled (``t_eval[:n_out]``).
    t : float
        Time reached [s].
    event : int
        Index of the monitor that fired, else -1.
    t_event : float
        Time of the event [s] (``t`` without one).
{nfev}    naccept : int
        Accepted steps.
    nreject : int
        Rejected steps.
"""

_STIFF_STEP = """    stiff_step : float
        Steps [s] below which Hairer's stiffness test counts (status 2 after 15
        hits in a row).
"""
_STATUS = """    status : int
        0 reached ``t1``, 1 a terminal monitor fired, 2 stiff (the caller
        hands the rest to an implicit method), -1 step too small or the state
        not finite.
"""
_NFEV = """    nfev : int
        Right-hand-side evaluations.
"""


def integrator_doc(step_arg=_STIFF_STEP, status=_STATUS, nfev=_NFEV):
    """Decorator: append the integrators' common Parameters and Returns to a docstring.

    Every integrator has the signature and returns of
    :func:`wtcontrol.engine.integrators.dp5.dp5`, documented once here; a method
    documents its own 13th argument, status codes or evaluation count when they differ.

    Parameters
    ----------
    step_arg : str
        The entry of the 13th argument (DP5's and BS23's ``stiff_step``).
    status : str
        The entry of the returned ``status``.
    nfev : str
        The entry of the returned ``nfev``.

    Returns
    -------
    callable
        The decorator: it returns the function with the sections appended to its
        docstring.
    """
    def decorate(func):
        func.__doc__ = (func.__doc__.rstrip() + _CONTRACT.format(
            step_arg=step_arg, status=status, nfev=nfev).rstrip() + "\n    ")
        return func

    return decorate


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
def initial_guess(x, f0, rtol, atol):
    """The first guess of the initial step, ``0.01 |x| / |f0|`` in the error norm.

    The first stage of Hairer, Norsett & Wanner's rule (Solving ODEs I, Sec. II.4) as
    SciPy's select_initial_step: 1e-6 s when either norm is below 1e-5.

    Parameters
    ----------
    x : numpy.ndarray
        State at the start.
    f0 : numpy.ndarray
        The derivative dx/dt there.
    rtol : float
        Relative tolerance [-].
    atol : float
        Absolute tolerance [state units].

    Returns
    -------
    h0 : float
        The guess [s].
    d1 : float
        The RMS norm of ``f0`` scaled by ``atol + rtol |x|`` [1/s].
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
    return h0, d1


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
    h0, d1 = initial_guess(x, f0, rtol, atol)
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
def copy_into(dst, src):
    """Copy ``src`` into ``dst`` element by element.

    Parameters
    ----------
    dst : numpy.ndarray
        Filled with ``src``.
    src : numpy.ndarray
        The values, as many as ``dst`` has.
    """
    for i in range(dst.size):
        dst[i] = src[i]


@kernel
def monitors_start(t0, x, tu, U, u, mon_kind, mon_idx, mon_thr):
    """The terminal monitors' values at the start of the run (:func:`monitor_value`).

    Parameters
    ----------
    t0 : float
        Start time [s].
    x : numpy.ndarray
        State at ``t0``.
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

    Returns
    -------
    numpy.ndarray
        Per monitor the signal minus its threshold at ``t0`` (updated by
        :func:`hermite_step_end` and the loops).
    """
    nmon = mon_kind.size
    g_old = np.empty(nmon)
    for m in range(nmon):
        g_old[m] = monitor_value(m, t0, x, tu, U, u, mon_kind, mon_idx, mon_thr)
    return g_old


@kernel
def record_start(t0, x, t_eval, X_out):
    """The output samples at or before the start time: the initial state.

    Parameters
    ----------
    t0 : float
        Start time [s].
    x : numpy.ndarray
        State at ``t0``.
    t_eval : numpy.ndarray
        Output times [s], increasing.
    X_out : numpy.ndarray
        Output states, one column per output time; filled for ``t_eval <= t0``.

    Returns
    -------
    int
        Output samples filled.
    """
    k_out = 0
    while k_out < t_eval.size and t_eval[k_out] <= t0:
        for i in range(x.size):
            X_out[i, k_out] = x[i]
        k_out += 1
    return k_out


@kernel
def step_factor(err, err_old, rejected, err_order, beta, fmax):
    """Factor of the next step after an accepted one: Gustafsson's PI controller.

    ``0.9 err^(-1/(q + 1) + 0.75 beta) err_old^beta`` within [0.2, ``fmax``], at most 1
    right after a rejection (Hairer, Norsett & Wanner, Solving ODEs I, Sec. II.4, and
    Hairer's dopri5 with ``beta`` = :data:`PI_BETA`); ``beta`` = 0 is SciPy's
    elementary controller ``0.9 err^(-1/(q + 1))``.

    Parameters
    ----------
    err : float
        Error norm of the accepted step [-], below 1.
    err_old : float
        Error norm of the previous accepted step [-], at least 1e-4 (1.0 with ``beta`` 0).
    rejected : bool
        Whether a rejection preceded the step.
    err_order : float
        Order q of the error estimate [-]: DP5 4, BS23 and ROS34PW2 2.
    beta : float
        The PI exponent [-] (:data:`PI_BETA`, or 0).
    fmax : float
        Largest factor [-] (also the factor after an error of zero).

    Returns
    -------
    float
        The next step over the accepted one [-].
    """
    if err == 0.0:
        factor = fmax
    else:
        factor = (0.9 * err ** (-1.0 / (err_order + 1.0) + 0.75 * beta)
                  * err_old ** beta)
        factor = min(fmax, max(0.2, factor))
    if rejected:
        factor = min(1.0, factor)
    return factor


@kernel
def scaled_square(e, a, b, rtol, atol):
    """A component's term of SciPy's RMS error norm: ``(e / (atol + rtol max(|a|, |b|)))^2``.

    Parameters
    ----------
    e : float
        The component of the error estimate [its unit].
    a : float
        The component at the start of the step.
    b : float
        The component at its end.
    rtol : float
        Relative tolerance [-].
    atol : float
        Absolute tolerance [state units].

    Returns
    -------
    float
        The squared scaled error [-].
    """
    sc = atol + max(abs(a), abs(b)) * rtol
    return (e / sc) ** 2


@kernel
def reject_factor(err, err_order):
    """Factor of the retried step after a rejected one, ``0.9 err^(-1/(q + 1))``, at least 0.2.

    Parameters
    ----------
    err : float
        Error norm of the rejected step [-], at least 1 and finite.
    err_order : float
        Order q of the error estimate [-].

    Returns
    -------
    float
        The retried step over the rejected one [-].
    """
    return max(0.2, 0.9 * err ** (-1.0 / (err_order + 1.0)))


@kernel
def next_sample(k_in, t, min_step, tu):
    """The first input sample after ``t`` (by more than ``min_step``), searched from ``k_in``.

    Parameters
    ----------
    k_in : int
        The sample found for the previous step.
    t : float
        Time [s].
    min_step : float
        The smallest step at ``t`` [s].
    tu : numpy.ndarray
        Sample times of the input record [s], increasing.

    Returns
    -------
    int
        Index of that sample in ``tu`` (``tu.size`` after the last).
    """
    while k_in < tu.size and tu[k_in] <= t + min_step:
        k_in += 1
    return k_in


@kernel
def end_on_sample(t, h, t1, tu, k_in):
    """End of a step of ``h`` from ``t``, cut at ``t1`` and at the input sample ``k_in``.

    The linearly interpolated inputs have a kink at each sample: a step across one is only
    first order there.

    Parameters
    ----------
    t : float
        Start of the step [s].
    h : float
        The proposed step [s].
    t1 : float
        End of the run [s].
    tu : numpy.ndarray
        Sample times of the input record [s].
    k_in : int
        The next input sample (:func:`next_sample`).

    Returns
    -------
    float
        End of the step [s].
    """
    t_new = t + h
    if t_new > t1:
        t_new = t1
    if k_in < tu.size and tu[k_in] < t_new:
        t_new = tu[k_in]
    return t_new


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
        if mon_kind[m] == 0:
            # a state monitor read in place: as a call, monitor_value's array arguments
            # cost their reference counts (~50 ns a monitor a step on the island)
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
