"""Input interpolation for the compiled fast path: the rows of a sampled input record at
a time, linear between samples and held outside the record."""

from __future__ import annotations

from ..runtime.jit import kernel

__all__ = ["interp_rows", "interp_rows_from", "interp_row", "locate_interval", "rhs_at"]


@kernel
def locate_interval(grid, n, x):
    """Index i with grid[i] <= x < grid[i+1] (clamped to [0, n-2]), by bisection.

    Parameters
    ----------
    grid : numpy.ndarray
        Increasing values.
    n : int
        Number of values of ``grid`` used.
    x : float
        The value to locate.

    Returns
    -------
    int
        The interval's index i.
    """
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if grid[mid] <= x:
            lo = mid
        else:
            hi = mid
    return lo


@kernel
def _rows_at(lo, t, tu, U, out):
    """Each row of ``U`` at time ``t``: linear on the interval ``lo`` (tu[lo] <= t <
    tu[lo + 1]), held constant outside [tu[0], tu[-1]]."""
    n = tu.size
    if t <= tu[0]:
        for i in range(U.shape[0]):
            out[i] = U[i, 0]
    elif t >= tu[n - 1]:
        for i in range(U.shape[0]):
            out[i] = U[i, n - 1]
    else:
        hi = lo + 1
        a = (t - tu[lo]) / (tu[hi] - tu[lo])
        for i in range(U.shape[0]):
            out[i] = U[i, lo] + a * (U[i, hi] - U[i, lo])


@kernel
def interp_rows(t, tu, U, out):
    """Linear interpolation of each row of ``U`` (sampled at ``tu``) at time ``t`` into ``out``.

    Held constant outside [tu[0], tu[-1]].

    Parameters
    ----------
    t : float
        Time [s].
    tu : numpy.ndarray
        Sample times of the record [s], increasing.
    U : numpy.ndarray
        The record: one row per input, one column per sample of ``tu``.
    out : numpy.ndarray
        Filled with the rows' values at ``t``.
    """
    _rows_at(locate_interval(tu, tu.size, t), t, tu, U, out)


@kernel
def interp_rows_from(lo, t, tu, U, out):
    """:func:`interp_rows` with the search started at ``lo``, the interval of the previous call.

    Returns the interval used, for the next call.  An integrator's stages move
    forward a fraction of a sample at a time, so the interval is found in a step or two
    instead of a bisection of the whole record (which also mispredicts its branches); the
    interval, hence the value, is the one :func:`interp_rows` finds.

    Parameters
    ----------
    lo : int
        The interval to start from.
    t : float
        Time [s].
    tu : numpy.ndarray
        Sample times of the record [s], increasing.
    U : numpy.ndarray
        The record: one row per input, one column per sample of ``tu``.
    out : numpy.ndarray
        Filled with the rows' values at ``t``.

    Returns
    -------
    int
        The interval used (0 before the record, unchanged after it).
    """
    n = tu.size
    if t <= tu[0]:
        lo = 0
    elif t < tu[n - 1]:
        if lo > n - 2:
            lo = n - 2
        while lo > 0 and tu[lo] > t:
            lo -= 1
        while tu[lo + 1] <= t:
            lo += 1
    _rows_at(lo, t, tu, U, out)
    return lo


@kernel
def interp_row(t, tu, U, i):
    """Row ``i`` of ``U`` at time ``t``, as :func:`interp_rows` computes it.

    Parameters
    ----------
    t : float
        Time [s].
    tu : numpy.ndarray
        Sample times of the record [s], increasing.
    U : numpy.ndarray
        The record: one row per input, one column per sample of ``tu``.
    i : int
        The row.

    Returns
    -------
    float
        The row's value at ``t`` [the input's unit].
    """
    n = tu.size
    if t <= tu[0]:
        return U[i, 0]
    if t >= tu[n - 1]:
        return U[i, n - 1]
    lo = locate_interval(tu, n, t)
    hi = lo + 1
    a = (t - tu[lo]) / (tu[hi] - tu[lo])
    return U[i, lo] + a * (U[i, hi] - U[i, lo])


@kernel
def rhs_at(rhs, t, x, tu, U, p, w, u, dx):
    """The right-hand side ``rhs(x, u, p, w, dx)`` at time ``t``, into ``dx``.

    The inputs ``u`` are interpolated from the record (``tu``, ``U``) first.

    Parameters
    ----------
    rhs : callable
        The fused right-hand side ``rhs(x, u, p, w, dx)``.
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
    u : numpy.ndarray
        Filled with the inputs at ``t``.
    dx : numpy.ndarray
        Filled with dx/dt.
    """
    interp_rows(t, tu, U, u)
    rhs(x, u, p, w, dx)
