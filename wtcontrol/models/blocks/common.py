"""Small compiled pieces shared by the blocks: limits, gates, floors."""

from __future__ import annotations

import math

from ...runtime.jit import kernel

__all__ = ["clip", "sigmoid", "floor"]


@kernel
def clip(x, lo, hi):
    """The value ``x`` limited to ``[lo, hi]``.

    Parameters
    ----------
    x : float
        The value.
    lo : float
        The lower limit.
    hi : float
        The upper limit (not below ``lo``).

    Returns
    -------
    float
        ``lo`` if ``x < lo``, ``hi`` if ``x > hi``, else ``x``.
    """
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


@kernel
def floor(x, lo):
    """The value ``x`` floored at ``lo``: a guard of divisions.

    python-control evaluates blocks with zero inputs while resolving connections
    (docs/model.md, Simulation and numerical choices).

    Parameters
    ----------
    x : float
        The value.
    lo : float
        The floor.

    Returns
    -------
    float
        The larger of x and lo.
    """
    return x if x > lo else lo


@kernel
def sigmoid(z):
    """Logistic function 1/(1 + exp(-z)), overflow-safe: the smooth gate of the switches.

    Parameters
    ----------
    z : float
        The argument; a switch's condition divided by its gate width.

    Returns
    -------
    float
        A value in [0, 1]: 0.5 at ``z = 0``, towards 1 for large positive ``z``.
    """
    if z >= 0.0:
        return 1.0 / (1.0 + math.exp(-z))
    e = math.exp(z)
    return e / (1.0 + e)
