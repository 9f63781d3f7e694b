"""Everything at one operating point: the linear model, its modes and the margins of the
standard loops (:func:`analyse_point`, :class:`PointAnalysis`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from .linearisation import Loop, linear_blocks, linearize, open_loop, standard_loops
from .modal import Mode, modes, worst_damping
from .operating import OperatingPoint
from .response import Margins, ct_margins, margins

__all__ = [
    "PointAnalysis",
    "analyse_point",
]


@dataclass
class PointAnalysis:
    """Modes and loop margins at one operating point (see :func:`analyse_point`)."""

    opp: OperatingPoint
    lin: ct.StateSpace
    modes: list[Mode]
    loops: dict[str, Loop]
    margins: dict[str, Margins | None]
    ct: dict[str, dict[str, Any]]
    #: the :func:`linear_blocks` the loops were opened in
    blocks: list = field(default_factory=list)

    @property
    def worst(self) -> Mode | None:
        return worst_damping(self.modes)

    @property
    def slowest(self) -> Mode | None:
        live = [m for m in self.modes if not m.neutral]
        return max(live, key=lambda m: m.eig.real) if live else None

    @property
    def neutral(self) -> Mode | None:
        return next((m for m in self.modes if m.neutral), None)

    @property
    def stable(self) -> bool:
        """All non-neutral eigenvalues in the open left half plane."""
        return all(m.eig.real < 0 for m in self.modes if not m.neutral)

    def min_pm(self, names: Iterable[str] | None = None) -> float:
        """Smallest phase margin [deg] over the active loops ``names`` (default all)."""
        vals = [m.pm for n, m in self.margins.items()
                if m is not None and (names is None or n in names) and not math.isnan(m.pm)]
        return min(vals) if vals else math.inf


def analyse_point(opp: OperatingPoint, loops: Mapping[str, tuple] | None = None, *,
                  omega: np.ndarray | None = None, cross_check: bool = False,
                  **lin_kw) -> PointAnalysis:
    """Everything at one operating point: the linear model, its modes and the loops' margins.

    Parameters
    ----------
    opp : OperatingPoint
        The operating point.
    loops : dict, optional
        ``{loop name: (signal, consumers)}`` (default :func:`standard_loops` of the
        assembly).
    omega : array_like, optional
        Frequency grid [rad/s] of the margins (default: each loop's :func:`default_grid`).
    cross_check : bool
        Also python-control's margins (:func:`ct_margins`).
    **lin_kw
        Passed to :func:`~wtcontrol.analysis.linear.linearisation.linearize` (``path``,
        ``sides``, ``setpoint_mode``).

    Returns
    -------
    PointAnalysis
        The linear model, its modes, the loops and their margins.
    """
    lin = linearize(opp, **lin_kw)
    ms = modes(lin)
    loops = standard_loops(opp.asm) if loops is None else loops
    blocks = linear_blocks(opp, **lin_kw)
    lps: dict[str, Loop] = {}
    mg: dict[str, Margins | None] = {}
    cts: dict[str, dict[str, Any]] = {}
    for name, (sig, cons) in loops.items():
        lp = open_loop(opp, sig, cons, name=name, blocks=blocks)
        lps[name] = lp
        if lp.active:
            mg[name] = margins(lp.L, omega)
            if cross_check:
                cts[name] = ct_margins(lp.L, omega)
        else:
            mg[name] = None
    return PointAnalysis(opp, lin, ms, lps, mg, cts, blocks)
