"""Deloading calibration (Sec. 6.3): the pitch offset that yields a target share of the
MPPT energy on a given wind series.

The thesis's procedure: run the unregulated model on the normal wind with the default
pitch controller (the "0 deg", true-MPPT reference), then with positive offsets, and pick
the offsets whose energy is 95 % and 80 % of the reference (3.3 and 6.0 deg in the
thesis).  The unregulated turbine does not see the grid frequency, so the turbine alone
gives the same energies as the island.  The energy falls monotonically with the offset,
so a bracketing root finder applies.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from ..core.params import ParameterError
from .metrics import energy

__all__ = ["Calibration", "energy_at_offset", "calibrate_pitch_offset"]


@dataclass(frozen=True)
class Calibration:
    """The pitch offset found by :func:`calibrate_pitch_offset` and the runs that found it.

    Parameters
    ----------
    target : float
        The energy share asked for, 0-1 (thesis Sec. 6.3: 0.95 and 0.80).
    beta0_deg : float
        The pitch offset found [deg].
    energy_share : float
        The energy of the run at ``beta0_deg`` as a share of the reference run's (0-1).
    reference_beta0_deg : float
        The offset of the reference run [deg] (the thesis's "0 deg", beta0 = -1 deg).
    runs : list of tuple of float
        The (offset [deg], energy share) pairs tried, in the order tried.
    """
    target: float  # energy share 0-1
    beta0_deg: float
    energy_share: float
    reference_beta0_deg: float
    runs: list[tuple[float, float]] = field(default_factory=list)  # (beta0, share) tried


def energy_at_offset(asm, wind, beta0: float, params: dict | None = None) -> float:
    """Energy of an assembly's generator power over a wind series at one pitch offset.

    Parameters
    ----------
    asm : Assembly
        The system simulated (usually ``build_turbine()``); a frequency input, where it has
        one, is held at 1 pu.
    wind : WindSeries
        The wind of the run; the run lasts until its last sample.
    beta0 : float
        The pitch offset [deg] (parameter ``pitch_beta0``).
    params : dict, optional
        Further parameter overrides of the run.

    Returns
    -------
    float
        The trapezoidal integral of ``P_g`` [pu s].

    Raises
    ------
    RuntimeError
        If the run fails (other than the turbine shutting down below cut-in).
    """
    from ..simulation.run import simulate

    inputs = {"v": wind} | ({"f": 1.0} if "f" in asm.inputs else {})
    res = simulate(asm, inputs, float(wind.t[-1]), params={**(params or {}),
                                                          "pitch_beta0": float(beta0)})
    if not res.ok and res.status != "shutdown":
        raise RuntimeError(f"calibration run at beta0 = {beta0} deg failed: "
                           f"{res.summary_line()}")
    return energy(res.t, res["P_g"])


def calibrate_pitch_offset(asm, wind, target: float, *, reference_beta0: float = -1.0,
                           bracket: tuple[float, float] = (0.0, 20.0),
                           params: dict | None = None, xtol: float = 0.01) -> Calibration:
    """The pitch offset whose energy is a given share of the reference run's (Sec. 6.3).

    The thesis's procedure: run the unregulated model at the default offset (the true MPPT
    reference, "0 deg"), then with positive offsets, and pick the offset whose energy is
    95 % (3.3 deg in the thesis) or 80 % (6.0 deg) of the reference.  The energy falls
    monotonically with the offset, so Brent's method on the bracket finds it.

    Parameters
    ----------
    asm : Assembly
        Usually ``build_turbine()`` (the unregulated farm; it sees no grid frequency, so it
        gives the energies of the island).
    wind : WindSeries
        The wind of every run (the thesis: its normal series).
    target : float
        Energy share, 0 < target < 1 (thesis: 0.95 and 0.80).
    reference_beta0 : float
        The offset of the reference [deg] (thesis "0 deg" = default beta0 = -1 deg).
    bracket : tuple of float
        The offsets [deg] between which the answer lies.
    params : dict, optional
        Parameter overrides of every run.
    xtol : float
        Offset tolerance [deg].

    Returns
    -------
    Calibration
        ``beta0_deg`` the offset found, ``energy_share`` its share of the reference energy,
        ``target``, ``reference_beta0_deg`` and ``runs``, the (offset, share) pairs tried.

    Raises
    ------
    ParameterError
        If ``target`` is not in (0, 1) or no offset in ``bracket`` gives it.
    RuntimeError
        If a run fails (other than the turbine shutting down below cut-in).

    Examples
    --------
    >>> import wtcontrol as wt
    >>> wind = wt.reference_series("normal", duration=120.0)
    >>> cal = wt.calibrate_pitch_offset(wt.build_turbine(), wind, 0.95, xtol=0.05)
    >>> bool(1.0 < cal.beta0_deg < 6.0), round(cal.energy_share, 2)
    (True, 0.95)
    """
    if not 0 < target < 1:
        raise ParameterError(f"target energy share must be in (0, 1), got {target}")
    e_ref = energy_at_offset(asm, wind, reference_beta0, params)
    runs: list[tuple[float, float]] = []

    def share(b):
        s = energy_at_offset(asm, wind, b, params) / e_ref
        runs.append((float(b), float(s)))
        return s - target

    lo, hi = bracket
    f_lo, f_hi = share(lo), share(hi)
    if np.sign(f_lo) == np.sign(f_hi):
        raise ParameterError(f"no offset in {bracket} deg gives {target:.0%} of the energy "
                             f"(shares {f_lo + target:.3f} .. {f_hi + target:.3f})")
    b = brentq(share, lo, hi, xtol=xtol)
    return Calibration(target, float(b), float(share(b) + target), reference_beta0, runs)
