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
    """Modes and loop margins at one operating point (see :func:`analyse_point`).

    Parameters
    ----------
    opp : OperatingPoint
        The equilibrium analysed.
    lin : control.StateSpace
        The fused system linearised at ``opp`` (:func:`linearize`).
    modes : list of Mode
        The modes of ``lin``, slowest first (:func:`modes`).
    loops : dict of str to Loop
        The loops opened, by loop name.
    margins : dict of str to Margins or None
        The margins of each loop (None for a loop that is not active, :attr:`Loop.active`).
    ct : dict of str to dict
        The python-control margins of each active loop (:func:`ct_margins`), empty unless
        ``cross_check`` was asked of :func:`analyse_point`.
    blocks : list of control.StateSpace
        The :func:`linear_blocks` the loops were opened in.
    """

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
        """The least-damped non-neutral mode (:func:`worst_damping`), None if there is none."""
        return worst_damping(self.modes)

    @property
    def slowest(self) -> Mode | None:
        """The non-neutral mode with the largest real part, None if there is none."""
        live = [m for m in self.modes if not m.neutral]
        return max(live, key=lambda m: m.eig.real) if live else None

    @property
    def neutral(self) -> Mode | None:
        """The entry of the neutral modes (:class:`Mode` with ``neutral``), None if none."""
        return next((m for m in self.modes if m.neutral), None)

    @property
    def stable(self) -> bool:
        """All non-neutral eigenvalues in the open left half plane."""
        return all(m.eig.real < 0 for m in self.modes if not m.neutral)

    def min_pm(self, names: Iterable[str] | None = None) -> float:
        """Smallest phase margin [deg] over the active loops ``names`` (default all).

        Parameters
        ----------
        names : iterable of str, optional
            Loop names to take the minimum over (default every loop); inactive loops and
            loops without a gain crossover (phase margin nan) are left out.

        Returns
        -------
        float
            The smallest phase margin [deg]; inf if no loop named has one.
        """
        vals = [m.pm for n, m in self.margins.items()
                if m is not None and (names is None or n in names) and not math.isnan(m.pm)]
        return min(vals) if vals else math.inf


def analyse_point(opp: OperatingPoint, loops: Mapping[str, tuple] | None = None, *,
                  omega: np.ndarray | None = None, cross_check: bool = False,
                  **lin_kw) -> PointAnalysis:
    """Linear model, modes and loop margins at one operating point.

    Linearises at ``opp`` (:func:`linearize`), takes the modes of the closed loop
    (:func:`modes`), opens each loop of ``loops`` in the linearised blocks
    (:func:`open_loop`) and computes the margins of the active ones (:func:`margins`).

    Parameters
    ----------
    opp : OperatingPoint
        The equilibrium (:func:`operating_point`).
    loops : dict of str to tuple, optional
        ``{loop name: (signal, consumers)}`` as :func:`standard_loops` returns it (the
        default: the standard loops of ``opp.asm``); ``consumers`` None cuts the signal
        into every block that reads it.
    omega : ndarray, optional
        Frequency grid [rad/s] of the margins (default :func:`default_grid`).
    cross_check : bool
        Also compute python-control's margins of each active loop (:func:`ct_margins`).
    **lin_kw
        ``sides``, ``setpoint_mode`` for :func:`linearize` and :func:`linear_blocks`.

    Returns
    -------
    PointAnalysis
        The linear model, its modes, the loops, their margins (None for an inactive loop)
        and the blocks.

    Raises
    ------
    ParameterError
        A loop's signal is not produced by a block, or its consumers do not read it
        (:func:`open_loop`); an unknown ``setpoint_mode``.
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
