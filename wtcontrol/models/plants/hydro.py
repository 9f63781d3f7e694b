"""Hydro unit of the island (Sec. 6.1, Table 6.1): PID governor, gate servo, water column.

One block per generator G{i}, with its own parameter prefix ``h{i}_`` (python-control
merges every block's parameters into one flat dict).  The hydro unit is modelled the way
the IEEE Working Group (1992) and PSS/E's PIDGOV/HYGOV do it: a PID speed governor with
0 % permanent droop (isochronous, Sec. 6.1), a first-order gate servo with rate and position
limits, and the linear water-column model of a turbine with one penstock::

                       island integral z_gov (shared, see island.governor_integral)
                                 |
    f --> (1 - f) --> [x on] -- e --+--> [K_p] ---------------------+
                                    +--> [K_d s/(1 + s T_d)] -------(+)--(+)-- c
                                                                         ^
                                                              on * z_gov +

    c --> [clip g_min..g_max] --> [1/(s T_g), rate limit +-r] -- g --> [(1 - T_w s)/(1 + 0.5 T_w s)]
                                                                  --> P_pu --> [x on x S] --> P_h{i} [MW]

The water column (1 - T_w s)/(1 + 0.5 T_w s) is realised with one state x_w::

    0.5 T_w dx_w/dt = g - x_w,     P_pu = 3 x_w - 2 g

(a gate step first drops the power by twice the step -- the water-hammer, non-minimum-phase
response -- then settles at P_pu = g).  T_w is the effective water starting time at the
operating point; the linear model is the IEEE WG 1992 small-signal model, adequate for the
thesis's +-1 Hz, +-10 % power variations.

Limits (no clamped state: docs/model.md, Simulation and numerical choices): the gate command
is clipped to [g_min, g_max] before the servo, so the gate state approaches a target inside
its limits and cannot leave them; the gate speed is a clipped derivative (+r_open,
-r_close); the output is clipped too.

Integral part: shared.  Six isochronous PI(D) governors in parallel have no unique load split
(docs/model.md, Island grid): the integral of the frequency error is one island state
``z_gov`` [pu of unit rating], computed by :func:`governor_integral` and added by every unit to
its gate command, so load is shared in proportion to rating.  The proportional and derivative
parts are local.  Why the frequency does not depend on this rule: every unit sees the same
frequency and has the same per-unit dynamics, so six local integrators started at the same
per-unit value stay equal for all time -- the shared integral *is* that solution; any other
split (integrators differing by amounts that cancel in MW) leaves the total hydro power, hence
the frequency, unchanged, and is the zero-eigenvalue direction that makes the split arbitrary.

Trip: with ``on_h{i}`` = 0 the unit delivers 0 MW, its kinetic energy leaves the island
(output ``E_h{i}`` = 0) and its governor input stops acting (error and shared integral
multiplied by ``on``: the gate closes at the rate limit).  ``on`` is an explicit input, so a
trip is an input event (``{"steps": [(0, 1), (t_trip, 0)]}``) at which integration restarts.

Base: the unit's per-unit quantities are on its rating S [MVA]; its active-power capability
is taken as S (the thesis gives MVA only, Table 6.1).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import ClassVar

from ...core.errors import WtcontrolWarning
from ...core.params import ParameterError, ParamSet, param
from ...engine.spec import BlockSpec, make_block
from ...runtime.jit import kernel
from ..blocks.common import clip

__all__ = ["HydroParams", "hydro_unit", "hydro_spec", "HYDRO_FIELDS", "unit_keys", "kundur_gains",
           "GovernorTuningWarning", "T_W_CALIBRATED", "M_22"]


class GovernorTuningWarning(WtcontrolWarning):
    """A water starting time T_w was set without the governor gains that go with it."""


def kundur_gains(t_w: float, m_s: float) -> tuple[float, float]:
    """Governor gains (K_p [pu/pu], K_i [pu/(pu s)]) from the water starting time and inertia.

    Kundur (1994), Ch. 9, hydraulic-turbine governors, tuning for stable isolated operation::

        R_T = [2.3 - 0.15 (T_w - 1)] T_w / M      temporary droop [pu]
        T_R = [5.0 - 0.50 (T_w - 1)] T_w          reset time [s]
        K_p = 1 / R_T,   K_i = 1 / (R_T T_R)

    Parameters
    ----------
    t_w : float
        Water starting time T_w [s], in (0, 10].
    m_s : float
        Mechanical starting time M = 2 H [s] of the machines the governors control (the
        island's 2 E_k / sum S).

    Returns
    -------
    kp : float
        K_p = 1 / R_T [pu/pu].
    ki : float
        K_i = 1 / (R_T T_R) [pu/(pu s)].

    Raises
    ------
    ParameterError
        If T_w or M is out of range, or T_w so large that the rule gives no positive
        droop or reset time.

    Examples
    --------
    T_w = 1.5 s and M = 5.26 s give R_T = 0.6345 and T_R = 7.125 s:

    >>> kp, ki = kundur_gains(1.5, 5.26)
    >>> round(kp, 3), round(ki, 4)
    (1.576, 0.2212)
    """
    if not (math.isfinite(t_w) and 0.0 < t_w <= 10.0):
        raise ParameterError(f"kundur_gains: T_w = {t_w!r} s; need 0 < T_w <= 10 s")
    if not (math.isfinite(m_s) and m_s > 0.0):
        raise ParameterError(f"kundur_gains: M = {m_s!r} s; need M > 0")
    r_t = (2.3 - 0.15 * (t_w - 1.0)) * t_w / m_s
    t_r = (5.0 - 0.5 * (t_w - 1.0)) * t_w
    if r_t <= 0.0 or t_r <= 0.0:
        raise ParameterError(f"kundur_gains: T_w = {t_w!r} s is outside the rule's range")
    return 1.0 / r_t, 1.0 / (r_t * t_r)


M_22 = 2.0 * 750.0 / 285.0
"""Mechanical starting time of the 22 % island [s]: M = 2 E_k / S = 2 x 750 MWs / 285 MVA
(Table 6.1), the inertia the default governor gains are tuned for."""

T_W_CALIBRATED = 2.28
"""Water starting time T_w [s] of every unit: the island's one calibrated knob.
Calibrated so that MPPT at "0 deg" (beta0 = -1 deg) in the 22 % island with the normal wind
(:data:`wtcontrol.models.wind.NORMAL_TURBULENCE`, the farm-scale wind on the compact layout,
:mod:`wtcontrol.models.wind.farm_scale`) dips to 49.6 Hz as the median nadir over 50 seeds (thesis
Sec. 6.3.1); governor gains from :func:`kundur_gains` at this T_w and M = :data:`M_22`
(K_p 1.095, K_i 0.1102 /s).  Found: 2.276 s (Brent's method), median nadir 49.600 Hz, 5-95 %
over the seeds 49.44-49.70 Hz; rounded to 2.28 s.  It lies above the 1-2 s often quoted as
typical (IEEE WG 1992) and inside the 0.5-4 s range Kundur (1994, Ch. 9) gives.  See
:mod:`wtcontrol.analysis.calibration`."""

_KP0, _KI0 = kundur_gains(T_W_CALIBRATED, M_22)


@dataclass(frozen=True)
class HydroParams(ParamSet):
    """One hydro unit of Table 6.1: rating, inertia, local PD governor, servo, water column.

    Keys in a system are per unit: ``h{i}_<field>`` (``h1_kp``, ``h5_t_w``), so that the
    six units' parameters never collide.  The governor's integral gain is an island
    parameter (``isl_ki``, :class:`~wtcontrol.models.plants.island.IslandParams`): the integral is
    shared (load-sharing rule).

    Gains are in pu of the unit's rating per pu of frequency.  Tuning (chosen, for the
    aggregate of the 22 % case, M = 2 E_k / S = 2 x 750 / 285 = 5.26 s, :data:`M_22`):
    Kundur's rule for isochronous hydro governors in isolated operation (Kundur 1994,
    Ch. 9, hydraulic-turbine governors; :func:`kundur_gains`) at the calibrated water
    starting time :data:`T_W_CALIBRATED` gives K_p and the island's K_i, and a filtered
    derivative K_d = 0.5 s, T_d = 0.2 s adds damping to the dominant governor mode (the
    water column's non-minimum phase caps the phase margin).
    """

    prefix: ClassVar[str] = "hydro"
    key_prefix: ClassVar[str] = r"h[1-9][0-9]*"  # unit i's keys: h{i}_<field> (unit_keys)

    rating: float = param(25.0, "MVA", "thesis Table 6.1 (G1 25, G2 26, G3/G4 27, G5/G6 90 MVA); "
                          "active-power capability taken equal to the MVA rating", 0.1, 5000.0)
    h_inertia: float = param(2.0, "s", "thesis Table 6.1 (H = 2 s for G1-G4, 3 s for G5/G6), on "
                             "the unit rating", 0.1, 20.0)
    kp: float = param(_KP0, "pu/pu", "Kundur 1994 Ch. 9 isolated-operation rule K_p = 1/R_T "
                      "at the calibrated T_w and M = 5.26 s (kundur_gains)", 0.0, 100.0)
    kd: float = param(0.5, "pu s/pu", "chosen: derivative gain; raises the dominant-mode "
                      "damping from 0.31 (PI) to 0.58, gain margin 2.0 (PIDGOV-type governor, "
                      "thesis Sec. 6.1 'PID based governors')", 0.0, 100.0)
    t_d: float = param(0.2, "s", "chosen: derivative filter time constant (limits the "
                       "high-frequency gain to K_d/T_d = 2.5 pu/pu)", 1e-3, 10.0)
    t_g: float = param(0.35, "s", "IEC 61970-302 GovHydroPID typical gate-servo time constant "
                       "Tp = 0.35 s (IEEE WG 1992 typical range 0.2-0.5 s)", 1e-3, 5.0)
    rate_open: float = param(0.1, "pu/s", "IEEE WG 1992 typical gate opening rate "
                             "0.1 pu/s (GovHydroPID typical Velop 0.09)", 1e-3, 10.0)
    rate_close: float = param(0.1, "pu/s", "IEEE WG 1992 typical gate closing rate 0.1 pu/s "
                              "(GovHydroPID typical Velcl 0.14)", 1e-3, 10.0)
    g_min: float = param(0.0, "pu", "IEEE WG 1992 / PSS/E HYGOV: gate position limits [0, 1]", 0.0, 1.0)
    g_max: float = param(1.0, "pu", "IEEE WG 1992 / PSS/E HYGOV: gate position limits [0, 1]", 0.0, 1.5)
    t_w: float = param(T_W_CALIBRATED, "s", "calibrated: MPPT 0 deg normal-wind median nadir "
                       "49.6 Hz over 50 seeds (thesis Sec. 6.3.1; wtcontrol.analysis.calibration); "
                       "typical range 0.5-4 s (Kundur 1994 Ch. 9)", 0.05, 10.0)

    def _check(self) -> None:
        if not self.g_min < self.g_max:
            raise ParameterError("hydro: need g_min < g_max")
        if self.t_w != T_W_CALIBRATED and self.kp == _KP0:
            warnings.warn(
                f"hydro: T_w = {self.t_w:g} s was set but K_p is still the default's "
                f"({_KP0:.4g}, tuned for T_w = {T_W_CALIBRATED:g} s): the governor is then "
                "mistuned (doubling T_w alone collapses the island).  Use "
                "wtcontrol.models.island.tuned_case(t_w=...) to recompute K_p and K_i "
                "(kundur_gains), or set kp explicitly.",
                GovernorTuningWarning, stacklevel=4)

    def to_unit_params(self, i: int) -> dict[str, float]:
        """The block's python-control params for unit ``i``.

        Parameters
        ----------
        i : int
            The unit number, 1-6.

        Returns
        -------
        dict of str to float
            ``{"h{i}_rating": ..., "h{i}_kp": ..., ...}`` in the order of
            :data:`HYDRO_FIELDS`.
        """
        return {k: getattr(self, f) for k, f in zip(unit_keys(i), HYDRO_FIELDS, strict=True)}

    @property
    def kinetic_energy_MWs(self) -> float:
        """H S [MWs]: the unit's rotating energy at rated speed."""
        return self.h_inertia * self.rating


#: field order of HydroParams = the kernel's parameter vector order
HYDRO_FIELDS = ("rating", "h_inertia", "kp", "kd", "t_d", "t_g", "rate_open", "rate_close",
                "g_min", "g_max", "t_w")


def unit_keys(i: int) -> tuple[str, ...]:
    """Prefixed parameter keys of unit ``i`` in kernel order.

    Parameters
    ----------
    i : int
        The unit number, 1-6.

    Returns
    -------
    tuple of str
        ``h{i}_<field>`` for the fields of :data:`HYDRO_FIELDS`.
    """
    return tuple(f"h{i}_{f}" for f in HYDRO_FIELDS)


@kernel
def hydro_update(x, u, p, dx):
    # x: [x_d (derivative filter, pu), g (gate, pu), x_w (water column, pu)]
    # u: [f (pu), z_gov (pu)] or [f, z_gov, on]
    # p: [rating, H, kp, kd, t_d, t_g, rate_open, rate_close, g_min, g_max, t_w]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    kp, kd, t_d, t_g, rate_open, rate_close, g_min = p[2], p[3], p[4], p[5], p[6], p[7], p[8]
    g_max, t_w = p[9], p[10]
    x_d = x[0]
    g = x[1]
    x_w = x[2]
    f = u[0]
    z = u[1]
    on = u[2] if u.size > 2 else 1.0
    e = on * (1.0 - f)
    de = (e - x_d) / t_d
    c = on * z + kp * e + kd * de
    dx[0] = de
    dx[1] = clip((clip(c, g_min, g_max) - g) / t_g, -rate_close, rate_open)
    dx[2] = (clip(g, g_min, g_max) - x_w) / (0.5 * t_w)


@kernel
def hydro_output(x, u, p, y):
    # y: [P_h (MW), E_h (MWs)]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    rating, h_inertia, g_min, g_max = p[0], p[1], p[8], p[9]
    on = u[2] if u.size > 2 else 1.0
    p_pu = 3.0 * x[2] - 2.0 * clip(x[1], g_min, g_max)
    y[0] = on * rating * p_pu
    y[1] = on * rating * h_inertia


def hydro_spec(i: int, trips: bool = False) -> BlockSpec:
    """The :class:`~wtcontrol.engine.spec.BlockSpec` of hydro unit ``i``.

    Parameters
    ----------
    i : int
        The unit number, 1-6 (Table 6.1).
    trips : bool, optional
        Add the input ``on_h{i}`` (1 connected, 0 tripped).

    Returns
    -------
    BlockSpec
        Block ``h{i}``: states ``x_d``, ``g``, ``x_w``; inputs ``f``, ``z_gov`` (and
        ``on_h{i}``); outputs ``P_h{i}``, ``E_h{i}``.

    Raises
    ------
    ParameterError
        If ``i`` is not 1-6.
    """
    if not 1 <= i <= 6:
        raise ParameterError(f"hydro unit number must be 1-6 (Table 6.1), got {i!r}")
    return BlockSpec(
        name=f"h{i}",
        update=hydro_update,
        output=hydro_output,
        states=("x_d", "g", "x_w"),
        inputs=("f", "z_gov", f"on_h{i}") if trips else ("f", "z_gov"),
        outputs=(f"P_h{i}", f"E_h{i}"),
        param_keys=unit_keys(i),
        feedthrough=trips,
    )


def hydro_unit(i: int, hp: HydroParams | None = None, trips: bool = False):
    """Hydro unit G{i} of Table 6.1 (PID governor, gate servo, water column) as ``control.nlsys``.

    Inputs: ``f`` island frequency [pu of 50 Hz], ``z_gov`` shared governor integral
    [pu of rating], (``on_h{i}`` [-]).
    Outputs: ``P_h{i}`` mechanical power [MW] = on S (3 x_w - 2 g); ``E_h{i}`` rotating
    energy on the island [MWs] = on H S.
    States: ``x_d`` derivative-filter state [pu], ``g`` gate position [pu], ``x_w``
    water-column state [pu].

    Equilibrium at nominal frequency with load P0 [pu of rating]: x_d = 0, g = x_w = z_gov = P0
    (tripped unit: g = x_w = g_min).  Sign: frequency below nominal opens the gate.

    Parameters
    ----------
    i : int
        Unit number 1-6; block name ``h{i}``, parameter keys ``h{i}_<field>``.
    hp : HydroParams, optional
        The unit's data (default: G1's rating and inertia with the common governor).
    trips : bool, optional
        Add the input ``on_h{i}`` (1 connected, 0 tripped).

    Returns
    -------
    control.NonlinearIOSystem
        The block, its parameters (``h{i}_*``) as default ``params``.
    """
    hp = hp or HydroParams()
    return make_block(hydro_spec(i, trips), hp.to_unit_params(i))
