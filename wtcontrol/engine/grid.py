"""The output grid through the compiled right-hand side: one kernel for every assembly.

A simulation's signals at its output times come from the generated module's output
statements at each time (:func:`wtcontrol.engine.layout._grid_lines`: a kernel of its own
per assembly, compiled on its first call).  The generated right-hand side ``rhs_c`` runs
the same output statements before its updates and leaves every signal in the work array
(at ``GRID_SRC`` where a block keeps its outputs in a scratch area: the individual farm),
with the same values bit for bit (``tests/test_fused.py``).  :func:`grid_by_rhs`
evaluates the grid through ``rhs_c`` taken as a numba first-class function, so it is
compiled once per machine for every assembly, as the integrators are: a new assembly's
first run compiles its right-hand side and no output kernel.  ``rhs_c`` is handed an empty
derivative, for which it returns after its output statements (no updates).
"""

from __future__ import annotations

import numpy as np

from ..runtime.jit import borrow
from .interp import interp_rows_from
from .signatures import typed

__all__ = ["grid_by_rhs"]


@typed("grid")
def grid_by_rhs(rhs, T, X, tu, U, p, w, src, Y):
    """Signals at the times ``T`` from the states ``X`` (one column per time), into ``Y``.

    At each time the inputs are interpolated linearly from the record (``interp_rows_from``
    from the previous time's interval: the intervals, hence the values, of
    ``interp_rows``), the right-hand side evaluated on the time's state, and row ``j`` of
    ``Y`` read from ``w[src[j]]``.  Under JIT compiled once, on its first call (a
    signature of its own, :func:`wtcontrol.engine.signatures.typed`), and called with
    these arguments positionally.

    Parameters
    ----------
    rhs : numba first-class function
        The generated module's ``rhs_c(x, u, p, w, dx)``.
    T : numpy.ndarray
        The output times [s].
    X : numpy.ndarray
        The states, shape (states, times), C-contiguous.
    tu : numpy.ndarray
        Sample times of the input record [s], increasing.
    U : numpy.ndarray
        The record: one row per input, one column per sample of ``tu``.
    p : numpy.ndarray
        Parameter vector.
    w : numpy.ndarray
        Work array of the assembly.
    src : numpy.ndarray
        For each row of ``Y``, the index in ``w`` where the right-hand side leaves that
        signal (int64).
    Y : numpy.ndarray
        Filled: shape (``src.size``, ``T.size``), C-contiguous.

    Returns
    -------
    int
        0.
    """
    nx = X.shape[0]
    ua = np.empty(U.shape[0])
    xa = np.empty(nx)
    dxa = np.empty(0)  # no derivative: rhs_c returns after its output statements
    # borrowed views (wtcontrol.runtime.jit.borrow): the right-hand side's calls in the
    # loop make no reference counts; every array here outlives the call
    u, x, dx = borrow(ua), borrow(xa), borrow(dxa)
    T, X, tu, U = borrow(T), borrow(X), borrow(tu), borrow(U)
    p, w, src, Yb = borrow(p), borrow(w), borrow(src), borrow(Y)
    lo = 0
    for k in range(T.size):
        lo = interp_rows_from(lo, T[k], tu, U, u)
        for i in range(nx):
            x[i] = X[i, k]
        rhs(x, u, p, w, dx)
        for j in range(src.size):
            Yb[j, k] = w[src[j]]
    return 0
