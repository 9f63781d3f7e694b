"""The finite-difference Jacobians of the fused right-hand side (compiled)."""

from __future__ import annotations

import numpy as np

from ..runtime.jit import kernel
from .interp import interp_rows, rhs_at
from .signatures import typed

__all__ = ["fd_partials_into", "fd_partials", "fd_jacobian_into", "jac_fd", "linearize_fd"]


@kernel
def fd_partials_into(rhs, x, u, p, w, f0, y0, out_idx, ncol, h_abs, J, xj, uj, fj):
    """The package's one finite-difference Jacobian: one-sided differences of the fused
    right-hand side ``rhs(x, u, p, w, dx)`` and of the signals it leaves in ``w``.

    Column k < ``ncol`` differentiates with respect to z_k, z = (x, u); rows are dx/dt
    (``x.size``) then the signals ``w[out_idx]``: ``J = [[A, B], [C, D]]`` cut to ``ncol``
    columns.  ``f0``, ``y0`` are dx/dt and ``w[out_idx]`` at (x, u).  Step: ``h_abs`` if it
    is not 0 (python-control's ``linearize`` convention: an absolute step, negative for
    backward differences, the quotient divided by ``h_abs``), else sqrt(eps) max(1, |z_k|)
    divided by the step actually taken (scipy's rule).  ``xj``, ``uj``, ``fj`` are work
    buffers (``uj`` may be ``u`` itself when ``ncol <= x.size``).  Used by
    :func:`fd_jacobian_into` (the Rosenbrock integrator, :func:`jac_fd`), by
    :func:`linearize_fd` (:mod:`wtcontrol.analysis.linear`) and, as plain Python, for blocks
    that run Python functions."""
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
    """Forward-difference Jacobian d rhs/dx at (t, x) into ``J``, given f0 = rhs(t, x); one
    right-hand side per state (``u``, ``xj``, ``fj`` are work buffers): the inputs
    interpolated at ``t``, then :func:`fd_partials_into` on the states.  Shared by
    :func:`jac_fd` and the Rosenbrock integrator (:mod:`wtcontrol.engine.integrators.rosenbrock`)."""
    interp_rows(t, tu, U, u)
    fd_partials_into(rhs, x, u, p, w, f0, f0, np.empty(0, np.int64), x.size, 0.0, J, xj, u,
                     fj)


@typed("jac")
def jac_fd(rhs, t, x, tu, U, p, w):
    u = np.empty(U.shape[0])
    n = x.size
    f0 = np.empty(n)
    rhs_at(rhs, t, x, tu, U, p, w, u, f0)
    J = np.empty((n, n))
    fd_jacobian_into(rhs, t, x, f0, tu, U, p, w, u, J, np.empty(n), np.empty(n))
    return J


@typed("lin")
def linearize_fd(rhs, x, u, p, w, out_idx, ncol, h_abs):
    """``[[A, B], [C, D]]`` (first ``ncol`` columns) of the fused system at (x, u) with the
    outputs ``w[out_idx]``, by :func:`fd_partials_into` (step ``h_abs``, 0 for the relative
    rule); compiled once for every assembly, called once per linearisation."""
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
    """:func:`fd_partials_into` run as plain Python on any ``rhs(x, u, p, w, dx)`` (a Python
    function, or a compiled one called from Python, which then compiles nothing more):
    ``[[A, B], [C, D]]`` cut to ``ncol`` columns, step ``h_abs`` (0: the relative rule)."""
    nx = x.size
    f0 = np.empty(nx)
    rhs(x, u, p, w, f0)
    y0 = np.array(w[out_idx], dtype=float)
    J = np.empty((nx + out_idx.size, ncol))
    getattr(fd_partials_into, "py_func", fd_partials_into)(
        rhs, x, u, p, w, f0, y0, out_idx, ncol, float(h_abs), J, np.empty(nx), np.empty(u.size),
        np.empty(nx))
    return J
