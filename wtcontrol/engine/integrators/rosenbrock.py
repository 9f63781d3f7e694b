"""A compiled linearly implicit integrator for the fast path: the Rosenbrock-W method
ROS34PW2 (Rang & Angermann 2005, BIT Numer. Math. 45, 761-787: 4 stages, order 3 with an
embedded order-2 solution, L-stable, stiffly accurate, a W-method).

Why: the explicit DP5 of :mod:`wtcontrol.engine.fused` is held to steps of a few hundredths of a
second by the converter and speed-filter modes (~25-45 rad/s), while the wind is sampled at
1 s and the frequency needs 1 mHz.  A linearly implicit step is stable for any step on
those decaying modes, so its step is set by accuracy alone.  As a W-method it keeps its
order with an approximate Jacobian, so the compiled finite-difference Jacobian is reused
for several steps (``jac_age`` steps; refreshed at once after a rejected step).

Form (Hairer & Wanner, Solving ODEs II, Sec. IV.7, transformed variables u = Gamma k, which
avoids products with the Jacobian)::

    (I / (h gamma) - J) u_i = f(t + alpha_i h, x + sum_j a_ij u_j) + sum_j (c_ij / h) u_j
                              + gamma_i h df/dt
    x_new = x + sum_j m_j u_j,   error = sum_j (m_j - m^_j) u_j

with a = alpha Gamma^-1, c = diag(1/gamma) - Gamma^-1, m = b Gamma^-1, m^ = b^ Gamma^-1
computed below from the method's tableau; df/dt (the inputs are interpolated in time) is a
forward difference.  Dense output between steps is the cubic Hermite interpolant of x and
f at both ends (third order, like the method); f at the new point is the next step's first
stage.  Monitors are located by bisection on it, as in DP5.  The error norm and step
control are SciPy's (RMS of err / (atol + rtol max(|x|, |x_new|)), factors 0.2-5, safety
0.9, exponent -1/3).

Returns, like :func:`wtcontrol.engine.integrators.dp5.dp5`, (status, n_out, t, event, t_event, nfev,
naccept, nreject) with status 0 reached t1, 1 terminal monitor, -1 failure (step too small,
singular iteration matrix or a state that is not finite).
"""

from __future__ import annotations

import numpy as np

from ...runtime.jit import JIT, kernel
from ..interp import rhs_at
from ..jacobian import fd_jacobian_into as _jacobian
from .common import (
    copy_into,
    end_on_sample,
    hermite,
    hermite_step_end,
    initial_guess,
    integrator_doc,
    monitors_start,
    next_sample,
    record_start,
    reject_factor,
    scaled_square,
    step_factor,
)

__all__ = ["ros34pw2", "ROS_GAMMA", "ROS_ALPHA", "ROS_GAMMA_MATRIX", "ROS_B", "ROS_BHAT",
           "transformed_tableau"]

# ROS34PW2 in the standard (alpha, Gamma, b, b^) form (Rang & Angermann 2005, Table 4.1)
ROS_GAMMA = 4.3586652150845900e-01
ROS_ALPHA = np.array([
    [0.0, 0.0, 0.0, 0.0],
    [8.7173304301691801e-01, 0.0, 0.0, 0.0],
    [8.4457060015369423e-01, -1.1299064236484185e-01, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
])
ROS_GAMMA_MATRIX = np.array([
    [ROS_GAMMA, 0.0, 0.0, 0.0],
    [-8.7173304301691801e-01, ROS_GAMMA, 0.0, 0.0],
    [-9.0338057013044082e-01, 5.4180672388095326e-02, ROS_GAMMA, 0.0],
    [2.4212380706095346e-01, -1.2232505839045147e+00, 5.4526025533510214e-01, ROS_GAMMA],
])
ROS_B = np.array([2.4212380706095346e-01, -1.2232505839045147e+00, 1.5452602553351020e+00,
                  4.3586652150845900e-01])
ROS_BHAT = np.array([3.7810903145819369e-01, -9.6042292212423178e-02, 0.5,
                     2.1793326075422950e-01])


def transformed_tableau():
    """(a, c, m, e, alpha_i, gamma_i) of the transformed form (see the module docstring).

    Returns
    -------
    a : numpy.ndarray
        The matrix alpha Gamma^-1, 4 x 4.
    c : numpy.ndarray
        The matrix diag(1/gamma) - Gamma^-1, 4 x 4.
    m : numpy.ndarray
        The solution weights b Gamma^-1.
    e : numpy.ndarray
        The error weights (b - b^) Gamma^-1.
    alpha_i : numpy.ndarray
        Stage times as fractions of the step [-] (row sums of alpha).
    gamma_i : numpy.ndarray
        Row sums of Gamma [-] (the df/dt terms).
    """
    ginv = np.linalg.inv(ROS_GAMMA_MATRIX)
    a = ROS_ALPHA @ ginv
    c = np.diag(1.0 / np.diag(ROS_GAMMA_MATRIX)) - ginv
    m = ROS_B @ ginv
    mh = ROS_BHAT @ ginv
    return (np.ascontiguousarray(a), np.ascontiguousarray(c), m, m - mh,
            ROS_ALPHA.sum(axis=1), ROS_GAMMA_MATRIX.sum(axis=1))


RA, RC, RM, RE, R_ALPHA, R_GAMMA = transformed_tableau()


@kernel
def _lu(M, piv):
    # in-place LU with partial pivoting (rows swapped whole, LAPACK-style); False if singular
    n = M.shape[0]
    for k in range(n):
        m = k
        big = abs(M[k, k])
        for i in range(k + 1, n):
            if abs(M[i, k]) > big:
                big = abs(M[i, k])
                m = i
        piv[k] = m
        if big == 0.0 or not np.isfinite(big):
            return False
        if m != k:
            for j in range(n):
                tmp = M[k, j]
                M[k, j] = M[m, j]
                M[m, j] = tmp
        inv = 1.0 / M[k, k]
        for i in range(k + 1, n):
            M[i, k] *= inv
            f = M[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    M[i, j] -= f * M[k, j]
    return True


@kernel
def _lu_solve(M, piv, b):
    n = M.shape[0]
    for k in range(n):
        m = piv[k]
        if m != k:
            tmp = b[k]
            b[k] = b[m]
            b[m] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= M[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= M[i, j] * b[j]
        b[i] = s / M[i, i]



@integrator_doc(
    step_arg="""    jac_age : float
        Steps [-] a Jacobian is reused (in the place of DP5's ``stiff_step``).
""",
    status="""    status : int
        0 reached ``t1``, 1 a terminal monitor fired, -1 step too small, a
        singular iteration matrix or a state that is not finite.
""",
    nfev="""    nfev : int
        Right-hand-side evaluations (those of the Jacobians included).
""")
def _ros_impl(rhs, t0, t1, x0, tu, U, p, w, t_eval, rtol, atol, max_step, jac_age,
              mon_kind, mon_idx, mon_thr, mon_dir, X_out, x_end, x_event):
    """Integrate ``rhs`` from ``t0`` to ``t1`` by the Rosenbrock-W method ROS34PW2.

    Rang & Angermann 2005 (module docstring): the finite-difference Jacobian is reused for
    ``jac_age`` steps and refreshed after a rejected step.  Under JIT (:data:`ros34pw2`)
    compiled on its first call and called with these arguments positionally; the same
    signature as :func:`wtcontrol.engine.integrators.dp5.dp5`.
    """
    n = x0.size
    u = np.empty(U.shape[0])
    x = x0.copy()
    xn = np.empty(n)
    xs = np.empty(n)
    f0 = np.empty(n)
    f1 = np.empty(n)
    ft = np.empty(n)
    fs = np.empty(n)
    J = np.empty((n, n))
    M = np.empty((n, n))
    piv = np.empty(n, dtype=np.int64)
    Us = np.empty((4, n))
    xj = np.empty(n)
    fj = np.empty(n)
    nfev = 0
    naccept = 0
    nreject = 0
    rhs_at(rhs, t0, x, tu, U, p, w, u, f0)
    nfev += 1
    _jacobian(rhs, t0, x, f0, tu, U, p, w, u, J, xj, fj)
    nfev += n
    age = 0
    # initial step: the first guess of SciPy's select_initial_step
    h = min(initial_guess(x, f0, rtol, atol)[0], max_step, t1 - t0)
    g_old = monitors_start(t0, x, tu, U, u, mon_kind, mon_idx, mon_thr)
    k_out = record_start(t0, x, t_eval, X_out)
    t = t0
    k_in = 0  # the next input sample after t: steps end on input samples, where the
    # linearly interpolated inputs have their kinks
    while t < t1:
        min_step = 10.0 * (np.nextafter(t, np.inf) - t)
        h = min(h, max_step)
        k_in = next_sample(k_in, t, min_step, tu)
        # df/dt by a forward difference (the inputs are interpolated in time)
        dt_ = 1.4901161193847656e-08 * max(1.0, abs(t))
        rhs_at(rhs, t + dt_, x, tu, U, p, w, u, ft)
        nfev += 1
        for i in range(n):
            ft[i] = (ft[i] - f0[i]) / dt_
        rejected = 0
        while True:
            if not h >= min_step:  # also a step gone NaN (a state not finite)
                copy_into(x_end, x)
                return -1, k_out, t, -1, t, nfev, naccept, nreject
            t_new = end_on_sample(t, h, t1, tu, k_in)
            hh = t_new - t
            dg = 1.0 / (hh * ROS_GAMMA)
            for i in range(n):
                for j in range(n):
                    M[i, j] = -J[i, j]
                M[i, i] += dg
            if not _lu(M, piv):
                copy_into(x_end, x)
                return -1, k_out, t, -1, t, nfev, naccept, nreject
            for s in range(4):
                if s == 0:
                    for i in range(n):
                        fs[i] = f0[i]
                else:
                    for i in range(n):
                        acc = x[i]
                        for j in range(s):
                            acc += RA[s, j] * Us[j, i]
                        xs[i] = acc
                    rhs_at(rhs, t + R_ALPHA[s] * hh, xs, tu, U, p, w, u, fs)
                    nfev += 1
                for i in range(n):
                    acc = fs[i] + R_GAMMA[s] * hh * ft[i]
                    for j in range(s):
                        acc += RC[s, j] / hh * Us[j, i]
                    Us[s, i] = acc
                _lu_solve(M, piv, Us[s])
            err = 0.0
            for i in range(n):
                acc = x[i]
                e = 0.0
                for j in range(4):
                    acc += RM[j] * Us[j, i]
                    e += RE[j] * Us[j, i]
                xn[i] = acc
                err += scaled_square(e, x[i], acc, rtol, atol)
            err = np.sqrt(err / n)
            if np.isfinite(err) and err <= 1.0:
                break
            nreject += 1
            rejected += 1
            if np.isfinite(err):
                h = hh * reject_factor(err, 2.0)
            else:
                h = 0.2 * hh
            if age > 0:  # a rejected step with an old Jacobian: refresh it
                _jacobian(rhs, t, x, f0, tu, U, p, w, u, J, xj, fj)
                nfev += n
                age = 0
        naccept += 1
        rhs_at(rhs, t_new, xn, tu, U, p, w, u, f1)
        nfev += 1
        ev, th_ev, t_stop, k_out = hermite_step_end(
            t, hh, t_new, x, xn, f0, f1, tu, U, u, mon_kind, mon_idx, mon_thr, mon_dir,
            g_old, t_eval, k_out, X_out)
        if ev >= 0:
            for i in range(n):
                x_event[i] = hermite(i, th_ev, hh, x, xn, f0, f1)
                x_end[i] = x_event[i]
            return 1, k_out, t_stop, ev, t_stop, nfev, naccept, nreject
        if rejected or hh >= h:
            # SciPy's elementary controller (the PI one with beta 0), factors 0.2-5
            h = hh * step_factor(err, 1.0, rejected > 0, 2.0, 0.0, 5.0)
        # else: a step cut short by an input sample (or t1) leaves the proposal h as it was
        #       (it was not tried, so its error is not known to be too large)
        for i in range(n):
            x[i] = xn[i]
            f0[i] = f1[i]
        t = t_new
        age += 1
        if age >= jac_age and t < t1:
            _jacobian(rhs, t, x, f0, tu, U, p, w, u, J, xj, fj)
            nfev += n
            age = 0
    copy_into(x_end, x)
    return 0, k_out, t, -1, t, nfev, naccept, nreject


if JIT:
    from ..signatures import typed

    # the same signature as the compiled DP5 (its stiff_step argument is jac_age here);
    # compiled on its first call (fused._Lazy)
    ros34pw2 = typed("dp5")(_ros_impl)
else:  # pragma: no cover - WTCONTROL_NO_JIT=1
    ros34pw2 = _ros_impl
