"""The finite-difference Jacobians of the fused right-hand side (compiled)."""

from __future__ import annotations

import numpy as np

from ..runtime.jit import kernel
from .interp import interp_rows, rhs_at
from .signatures import typed

__all__ = ["fd_partials_into", "fd_partials", "fd_jacobian_into", "jac_fd", "linearize_fd"]


@kernel
def fd_partials_into(rhs, x, u, p, w, f0, y0, out_idx, ncol, h_abs, J, xj, uj, fj):
    """The package's one finite-difference Jacobian, into ``J``.

    One-sided differences of the fused right-hand side ``rhs(x, u, p, w, dx)`` and of the
    signals it leaves in ``w``.

    Column k < ``ncol`` differentiates with respect to z_k, z = (x, u); rows are dx/dt
    (``x.size``) then the signals ``w[out_idx]``: ``J = [[A, B], [C, D]]`` cut to ``ncol``
    columns.  ``f0``, ``y0`` are dx/dt and ``w[out_idx]`` at (x, u).  Step: ``h_abs`` if it
    is not 0 (python-control's ``linearize`` convention: an absolute step, negative for
    backward differences, the quotient divided by ``h_abs``), else sqrt(eps) max(1, |z_k|)
    divided by the step actually taken (scipy's rule).  ``xj``, ``uj``, ``fj`` are work
    buffers (``uj`` may be ``u`` itself when ``ncol <= x.size``).  Used by
    :func:`fd_jacobian_into` (the Rosenbrock integrator, :func:`jac_fd`), by
    :func:`linearize_fd` (:mod:`wtcontrol.analysis.linear`) and, as plain Python, for blocks
    that run Python functions.

    Parameters
    ----------
    rhs : callable
        The fused right-hand side ``rhs(x, u, p, w, dx)``.
    x : numpy.ndarray
        State.
    u : numpy.ndarray
        Inputs.
    p : numpy.ndarray
        Parameter vector.
    w : numpy.ndarray
        Work array of the assembly (holds the signals after each call).
    f0 : numpy.ndarray
        The derivative dx/dt at (x, u).
    y0 : numpy.ndarray
        ``w[out_idx]`` at (x, u).
    out_idx : numpy.ndarray
        Indices into ``w`` of the output signals (int64; may be empty).
    ncol : int
        Columns to compute (``x.size`` for A only).
    h_abs : float
        Absolute step (0: the relative rule).
    J : numpy.ndarray
        Filled with the partials, shape (x.size + out_idx.size, >= ncol).
    xj : numpy.ndarray
        Work buffer of a state.
    uj : numpy.ndarray
        Work buffer of the inputs.
    fj : numpy.ndarray
        Work buffer of dx/dt.
    """
    nx = x.size
    ny = out_idx.size
    # whole-column array operations: the same numbers as element loops, and as plain Python
    # (fd_partials) one numpy operation per column instead of one per element
    xj[:] = x
    uj[:] = u
    for k in range(ncol):
        z = x[k] if k < nx else u[k - nx]
        if h_abs != 0.0:
            h = h_abs
            zp = z + h
        else:
            h = 1.4901161193847656e-08 * max(1.0, abs(z))
            zp = z + h
            h = zp - z
        if k < nx:
            xj[k] = zp
        else:
            uj[k - nx] = zp
        rhs(xj, uj, p, w, fj)
        J[:nx, k] = (fj - f0) / h
        if ny:
            J[nx:, k] = (w[out_idx] - y0[:ny]) / h
        if k < nx:
            xj[k] = x[k]
        else:
            uj[k - nx] = u[k - nx]


@kernel
def fd_jacobian_into(rhs, t, x, f0, tu, U, p, w, u, J, xj, fj):
    """Forward-difference Jacobian d rhs/dx at (t, x) into ``J``, given f0 = rhs(t, x).

    One right-hand side per state: the inputs interpolated at ``t``, then
    :func:`fd_partials_into` on the states with the relative step rule.  Shared by
    :func:`jac_fd` and the Rosenbrock integrator
    (:mod:`wtcontrol.engine.integrators.rosenbrock`).

    Parameters
    ----------
    rhs : callable
        The fused right-hand side ``rhs(x, u, p, w, dx)``.
    t : float
        Time [s].
    x : numpy.ndarray
        State.
    f0 : numpy.ndarray
        The derivative dx/dt at (t, x).
    tu : numpy.ndarray
        Sample times of the record [s], increasing.
    U : numpy.ndarray
        The record: one row per input, one column per sample of ``tu``.
    p : numpy.ndarray
        Parameter vector.
    w : numpy.ndarray
        Work array of the assembly.
    u : numpy.ndarray
        Work buffer: the inputs at ``t``.
    J : numpy.ndarray
        Filled with d rhs/dx, shape (x.size, x.size).
    xj : numpy.ndarray
        Work buffer of a state.
    fj : numpy.ndarray
        Work buffer of dx/dt.
    """
    interp_rows(t, tu, U, u)
    fd_partials_into(rhs, x, u, p, w, f0, f0, np.empty(0, np.int64), x.size, 0.0, J, xj, u,
                     fj)


@typed("jac")
def jac_fd(rhs, t, x, tu, U, p, w):
    """Forward-difference Jacobian d rhs/dx at (t, x) (compiled once, on its first call).

    :func:`fd_jacobian_into` on a fresh matrix; under JIT called with these arguments
    positionally.

    Parameters
    ----------
    rhs : numba first-class function
        The generated module's ``rhs_c(x, u, p, w, dx)``.
    t : float
        Time [s].
    x : numpy.ndarray
        State.
    tu : numpy.ndarray
        Sample times of the record [s], increasing.
    U : numpy.ndarray
        The record: one row per input, one column per sample of ``tu``.
    p : numpy.ndarray
        Parameter vector.
    w : numpy.ndarray
        Work array of the assembly.

    Returns
    -------
    numpy.ndarray
        The Jacobian d rhs/dx, shape (x.size, x.size).
    """
    u = np.empty(U.shape[0])
    n = x.size
    f0 = np.empty(n)
    rhs_at(rhs, t, x, tu, U, p, w, u, f0)
    J = np.empty((n, n))
    fd_jacobian_into(rhs, t, x, f0, tu, U, p, w, u, J, np.empty(n), np.empty(n))
    return J


@typed("lin")
def linearize_fd(rhs, x, u, p, w, out_idx, ncol, h_abs):
    """``[[A, B], [C, D]]`` (first ``ncol`` columns) of the fused system at (x, u).

    The outputs are ``w[out_idx]``; by :func:`fd_partials_into` (step ``h_abs``, 0 for the
    relative rule); compiled once for every assembly, called once per linearisation (under
    JIT with these arguments positionally).

    Parameters
    ----------
    rhs : numba first-class function
        The generated module's ``rhs_c(x, u, p, w, dx)``.
    x : numpy.ndarray
        State.
    u : numpy.ndarray
        Inputs.
    p : numpy.ndarray
        Parameter vector.
    w : numpy.ndarray
        Work array of the assembly.
    out_idx : numpy.ndarray
        Indices into ``w`` of the output signals (int64).
    ncol : int
        Columns to compute.
    h_abs : float
        Absolute step (0: the relative rule).

    Returns
    -------
    numpy.ndarray
        The partials, shape (x.size + out_idx.size, ncol).
    """
    nx = x.size
    f0 = np.empty(nx)
    rhs(x, u, p, w, f0)
    y0 = np.empty(out_idx.size)
    for i in range(out_idx.size):
        y0[i] = w[out_idx[i]]
    J = np.empty((nx + out_idx.size, ncol))
    fd_partials_into(rhs, x, u, p, w, f0, y0, out_idx, ncol, h_abs, J, np.empty(nx),
                     np.empty(u.size), np.empty(nx))
    return J


def fd_partials(rhs, x, u, p, w, out_idx, ncol, h_abs) -> np.ndarray:
    """:func:`fd_partials_into` run as plain Python on any ``rhs(x, u, p, w, dx)``.

    ``rhs`` is a Python function, or a compiled one called from Python, which then compiles
    nothing more.

    Parameters
    ----------
    rhs : callable
        The right-hand side ``rhs(x, u, p, w, dx)``.
    x : numpy.ndarray
        State.
    u : numpy.ndarray
        Inputs.
    p : numpy.ndarray
        Parameter vector.
    w : numpy.ndarray
        Work array of the assembly.
    out_idx : numpy.ndarray
        Indices into ``w`` of the output signals (int64).
    ncol : int
        Columns to compute.
    h_abs : float
        Absolute step (0: the relative rule).

    Returns
    -------
    numpy.ndarray
        ``[[A, B], [C, D]]`` cut to ``ncol`` columns, shape (x.size + out_idx.size, ncol).
    """
    nx, ny = x.size, out_idx.size
    f0 = np.empty(nx)
    rhs(x, u, p, w, f0)
    y0 = np.array(w[out_idx], dtype=float)
    # fd_partials_into's steps, right-hand sides and quotients, element for element (the
    # same numbers): the steps of all columns at once, then one call per column into a
    # row of F (and the signals into a row of Y), then the differences and quotients of
    # all columns at once -- not a numpy operation per column
    z = np.concatenate((np.asarray(x, dtype=float), np.asarray(u, dtype=float)))[:ncol]
    h_abs = float(h_abs)
    if h_abs != 0.0:
        zp = z + h_abs
        h = np.full(ncol, h_abs)
    else:
        # fmax: Python's max(1.0, nan) is 1.0, as fd_partials_into takes it
        zp = z + 1.4901161193847656e-08 * np.fmax(1.0, np.abs(z))
        h = zp - z
    F = np.empty((ncol, nx))
    Y = np.empty((ncol, ny))
    xj = np.array(x, dtype=float)
    uj = np.array(u, dtype=float)
    for k in range(ncol):
        zj = xj if k < nx else uj
        i = k if k < nx else k - nx
        zj[i] = zp[k]
        rhs(xj, uj, p, w, F[k])
        if ny:
            Y[k] = w[out_idx]
        zj[i] = z[k]
    J = np.empty((nx + ny, ncol))
    J[:nx] = ((F - f0) / h[:, None]).T
    if ny:
        J[nx:] = ((Y - y0) / h[:, None]).T
    return J
