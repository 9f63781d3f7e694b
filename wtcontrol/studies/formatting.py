"""How the studies write numbers in their reports: the one place the formats are defined."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["number", "fixed"]


def number(x: Any, nd: int = 3) -> str:
    """A value as shown in reports, with a given number of significant digits.

    Scientific notation below 10^-nd or from 10^4 on; "–" for None and NaN, "∞" / "−∞",
    "yes" / "NO" for a bool, anything else as ``str``.

    Parameters
    ----------
    x : Any
        The value.
    nd : int
        Significant digits.

    Returns
    -------
    str
        The value as text.

    Examples
    --------
    >>> number(0.012345), number(123456.0), number(math.inf), number(None), number(True)
    ('0.0123', '1.23e+05', '∞', '–', 'yes')
    """
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "NO"
    if isinstance(x, (int, float, np.floating)):
        x = float(x)
        if math.isnan(x):
            return "–"
        if math.isinf(x):
            return "∞" if x > 0 else "−∞"
        if x != 0 and (abs(x) >= 1e4 or abs(x) < 10 ** (-nd)):
            return f"{x:.{nd - 1}e}"
        return f"{x:.{nd}g}"
    return str(x)


def fixed(x: float | None, nd: int = 3, unit: str = "") -> str:
    """A number with a fixed number of decimals and its unit after a space; "n/a" for None.

    Parameters
    ----------
    x : float or None
        The value.
    nd : int
        Decimals.
    unit : str
        The unit, appended after a space when given.

    Returns
    -------
    str
        The value as text.

    Examples
    --------
    >>> fixed(49.61234, 2, "Hz"), fixed(None)
    ('49.61 Hz', 'n/a')
    """
    if x is None:
        return "n/a"
    return f"{x:.{nd}f}{(' ' + unit) if unit else ''}"
