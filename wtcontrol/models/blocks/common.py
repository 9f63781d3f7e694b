"""Small compiled pieces shared by the blocks: limits, gates, floors."""

from __future__ import annotations

import math

from ...runtime.jit import kernel

__all__ = ["clip", "sigmoid", "sigmoid_pair", "floor", "quotient"]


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
def quotient(num, den):
    """``num / den``, skipping the division where its value is known.

    A zero ``num`` over a positive ``den`` (or +inf) is that zero, with its sign (IEEE
    754), so ``num`` itself.

    The same value bit for bit for every ``num`` and ``den`` (NaN, infinities, signed
    zeros, a zero or negative ``den`` all divide).  For the terms that are zero most of the
    time -- a limiter's excess ``clip(x, lo, hi) - x`` while ``x`` is inside its limits, a
    term switched off by a zero gain -- it saves a division (a turbine of the individual
    farm evaluates ~15 a right-hand side).

    Parameters
    ----------
    num : float
        The numerator.
    den : float
        The denominator.

    Returns
    -------
    float
        ``num / den``.
    """
    if num == 0.0 and den > 0.0:
        return num
    return num / den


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


@kernel
def sigmoid_pair(z):
    """``(sigmoid(z), sigmoid(-z))`` with one ``exp``, equal to the two calls bit for bit.

    Both branches of :func:`sigmoid` use ``e = exp(-|z|)``: for ``z >= 0`` the pair is
    ``1 / (1 + e)`` and ``e / (1 + e)`` (at ``z = 0``, ``e = 1`` and both forms give 0.5
    exactly), for ``z < 0`` (and NaN) ``e / (1 + e)`` and ``1 / (1 + e)``.  The set
    point's gates come in such pairs (a condition and its negation).

    Parameters
    ----------
    z : float
        The argument; a switch's condition divided by its gate width.

    Returns
    -------
    tuple of float
        ``sigmoid(z)`` and ``sigmoid(-z)``, each in [0, 1].
    """
    if z >= 0.0:
        e = math.exp(-z)
        return 1.0 / (1.0 + e), e / (1.0 + e)
    e = math.exp(z)
    return e / (1.0 + e), 1.0 / (1.0 + e)
