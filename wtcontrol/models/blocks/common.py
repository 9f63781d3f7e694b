"""Small compiled pieces shared by the blocks: limits, gates, floors."""

from __future__ import annotations

import math

from ...runtime.jit import kernel

__all__ = ["clip", "sigmoid", "floor"]


@kernel
def clip(x, lo, hi):
    """x limited to [lo, hi]."""
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


@kernel
def floor(x, lo):
    """max(x, lo): a floor that guards divisions (python-control evaluates blocks with zero
    inputs while resolving connections; docs/model.md, Simulation and numerical choices)."""
    return x if x > lo else lo


@kernel
def sigmoid(z):
    """Logistic function 1/(1 + exp(-z)), overflow-safe: the smooth gate of the switches."""
    if z >= 0.0:
        return 1.0 / (1.0 + math.exp(-z))
    e = math.exp(z)
    return e / (1.0 + e)
