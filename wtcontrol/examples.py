"""Worked examples of a user's own regulator, as importable factories:
a scenario or sweep file names them ``regulator = "wtcontrol.examples:synthetic_inertia"``.

* :func:`synthetic_inertia` -- the textbook fast-frequency response the thesis does not
  have: dP = -K_i df/dt, the derivative taken by a washout s/(1 + s T_w), on the speed side
  (P_aux).  A ``control.tf``.
* :func:`loopshaped_droop` -- a frequency droop with a lead-lag, shaped with python-control
  on the linearised 22 % island (9 m/s, partial load) so that the regulator's own loop has a
  stated gain margin; a ``control.StateSpace`` on both injection points.
* :func:`saturated_droop` -- a droop whose power order saturates (tanh), as a Python
  ``control.nlsys``: runs on the fused and interconnect paths.

Every number below is "chosen" (none is in the thesis); the reason is given where it is set.
"""

from __future__ import annotations

import math
from functools import lru_cache

import control as ct
import numpy as np

__all__ = [
    "synthetic_inertia",
    "loopshaped_droop",
    "loopshaped_design",
    "saturated_droop",
    "SI_K",
    "SI_T_W",
    "LS_GM_TARGET",
]

#: synthetic-inertia gain K_i [pu power / (pu frequency / s)]: chosen so that on the 61.5-MVA
#: farm it adds H_syn = K_i / 2 = 5 s of inertia on the farm base, 2 x 5 x 61.5 = 615 MWs, a
#: large share of the island's 750 MWs (22 %) -- a strong response that still leaves the
#: rotor ~20 % above its minimum speed at 9 m/s
SI_K = 10.0
#: washout (derivative filter) time constant T_w [s]: chosen 0.5 s, so that the response
#: covers the first seconds of a load step (the 22 % island's nadir comes after ~3 s) and
#: measurement noise above 2 rad/s is not differentiated
SI_T_W = 0.5
#: gain margin [-] the loop-shaped droop is designed to on its own loop (8 dB): chosen as a
#: classical robustness target above the usual 6 dB
LS_GM_TARGET = 2.5


def synthetic_inertia(k: float = SI_K, t_w: float = SI_T_W, name: str = "synthetic_inertia"):
    """Synthetic inertia dP = -k s/(1 + s t_w) f [pu], on the speed side (``P_aux``).

    Input ``f`` [pu]; output ``P_aux`` [pu on the farm base].  Below nominal and falling,
    the farm's power order rises (the rotor's kinetic energy is released); the speed
    controller takes it back as the rotor slows.  Equilibrium: x = 0 at zero deviation.
    """
    if not (math.isfinite(k) and math.isfinite(t_w) and t_w > 0):
        raise ValueError(f"synthetic_inertia: k = {k!r}, t_w = {t_w!r} s (t_w > 0)")
    return ct.tf([-k, 0.0], [t_w, 1.0], inputs="f [pu]", outputs="P_aux [pu]", name=name)


def _lead_lag(k: float, t_m: float, w_c: float, a: float) -> ct.StateSpace:
    # K(s) = -k (1 + s a T)/(1 + s T)/(1 + s t_m), T = 1/(w_c sqrt(a)): lead centred at w_c
    t = 1.0 / (w_c * math.sqrt(a))
    return ct.tf([-k * a * t, -k], np.polymul([t, 1.0], [t_m, 1.0]))


@lru_cache(maxsize=4)
def loopshaped_design(gm_target: float = LS_GM_TARGET, case: str = "22%",
                      v: float = 9.0) -> tuple[float, float, float, float]:
    """The design of :func:`loopshaped_droop`: ``(k [pu/pu], t_m [s], w_c [rad/s], a [-])``,
    the lead centred on the island's least-damped mode, the gain set for the gain margin
    ``gm_target`` of the loop opened at the frequency into the regulator (cached)."""
    from .analysis.linear import (
        linearize,
        margins,
        modes,
        open_loop,
        operating_point,
        worst_damping,
    )
    from .models.island import build_island

    t_m, a = 0.05, 4.0  # measurement lag as f-reg's t_fm [s]; lead ratio 4 (+37 deg)
    base = build_island(regulator="mppt", case=case)
    opp0 = operating_point(base, {"v": v, "P_load": base.meta["p_load_MW"]})
    w_c = worst_damping(modes(linearize(opp0))).wn  # the governor mode [rad/s]
    trial = _as_ss(_lead_lag(1.0, t_m, w_c, a))
    asm = build_island(regulator=trial, case=case)
    opp = operating_point(asm, {"v": v, "P_load": asm.meta["p_load_MW"]})
    gm1 = margins(open_loop(opp, "f", ["user"]).L).gm  # at k = 1
    return gm1 / gm_target, t_m, w_c, a


def _as_ss(g, name="loopshaped_droop") -> ct.StateSpace:
    s = ct.ss(g)
    return ct.ss(s.A, s.B, np.vstack([s.C, -50.0 * s.C]), np.vstack([s.D, -50.0 * s.D]),
                 inputs=["f [pu]"], outputs=["P_aux [pu]", "beta_aux [deg]"], name=name)


def loopshaped_droop(gm_target: float = LS_GM_TARGET, case: str = "22%", v: float = 9.0,
                     name: str = "loopshaped_droop") -> ct.StateSpace:
    """A lead-lag frequency droop shaped on the linearised island, as a StateSpace.

    K(s) = -k (1 + s a T)/((1 + s T)(1 + s t_m)) on the frequency deviation: the lead
    (ratio a = 4, +37 deg) is centred on the frequency of the island's least-damped mode
    (the hydro governor mode, ~0.3 rad/s at 9 m/s on the 22 % island), t_m = 0.05 s is the
    measurement lag, and k is set so that the loop opened at the frequency into the
    regulator has the gain margin ``gm_target`` (default 2.5, 8 dB) -- margins from
    :func:`wtcontrol.analysis.linear.margins` (frequency response, not polynomials).  The pitch side
    gets the same shape scaled by 50 deg/pu (f-reg's K_fp/K_fs ratio is 62.5: chosen
    smaller, the pitch side is the stronger one near rated).

    Outputs ``P_aux`` [pu], ``beta_aux`` [deg]; input ``f`` [pu].
    """
    k, t_m, w_c, a = loopshaped_design(float(gm_target), case, float(v))
    return _as_ss(_lead_lag(k, t_m, w_c, a), name=name)


def saturated_droop(k: float = 4.0, p_lim: float = 0.05, t_m: float = 0.05,
                    name: str = "saturated_droop") -> ct.NonlinearIOSystem:
    """A droop -k (f_m - 1) whose output saturates smoothly at +-p_lim [pu] (tanh), with a
    measurement lag t_m [s], as a Python ``control.nlsys`` (parameters k, p_lim, t_m; in
    wtcontrol ``user_k``, ``user_p_lim``, ``user_t_m``).

    k = 4 pu/pu is f-reg's K_fs; p_lim = 0.05 pu (5 % of rating, chosen: a reserve a
    deloaded farm can hold); t_m as f-reg's t_fm.
    """

    def upd(t, x, u, p):
        return np.array([(u[0] - x[0]) / p["t_m"]])

    def out(t, x, u, p):
        return np.array([-p["p_lim"] * np.tanh(p["k"] * x[0] / p["p_lim"])])

    return ct.nlsys(upd, out, inputs=["f"], outputs=["P_aux"], states=["f_m"],
                    params={"k": k, "p_lim": p_lim, "t_m": t_m}, name=name)
