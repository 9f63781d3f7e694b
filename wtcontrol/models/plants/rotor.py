"""Turbine aerodynamics (Sec. 3.2, eqs. 2.4, 2.5) and the one-mass rotor (eq. 2.1).

Aerodynamics (static)::

    lambda = omega * omega_n R / v          (eq. 2.5; omega in pu, omega_n R = tip speed at 1 pu)
    P_aero = 0.5 rho A c_p(lambda, beta) v^3 / S_n   [pu]   (eq. 2.4)
    T_m    = P_aero / omega                  [pu]   (Sec. 3.2)

For the aggregated farm (Sec. 3.3) R_farm = a R and omega_n,farm = omega_n / a, so the tip
speed omega_n R and, on the farm base, P_aero in pu are those of one turbine: the
aggregation is exact in per unit for identical turbines in identical wind.

Rotor (one mass, pu on the turbine base)::

    2 H d(omega)/dt = T_m - T_e,   T_e = P_g / omega
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...core.params import TurbineParams
from ...engine.spec import BlockSpec, make_block
from ...runtime.jit import inline_kernel, kernel
from ..aero import CpSurface, analytic_surface, cp_eval
from ..blocks.common import floor

__all__ = ["aerodynamics", "rotor", "AERO_SPEC", "ROTOR_SPEC", "aero_params"]

_V_FLOOR = 0.1  # [m/s] guard of lambda = omega R / v
_OMEGA_FLOOR = 0.05  # [pu] guard of T = P / omega
# c_p inlined into the aerodynamics kernel (no call, no reference count of its slice of p)
_cp_eval = inline_kernel(cp_eval)


@kernel
def aero_output(x, u, p, y):
    # u: [v (m/s), omega (pu), beta (deg)];  p: [tip_speed_1pu (m/s), k_power, cp packed...]
    # the parameters, named in their BlockSpec.param_keys order (aero_cp: the packed surface)
    tip_speed, k_power, cp_surface = p[0], p[1], p[2:]
    v = floor(u[0], _V_FLOOR)
    omega = u[1]
    lam = tip_speed * omega / v
    cp = _cp_eval(lam, u[2], cp_surface)
    p_aero = k_power * cp * v * v * v
    y[0] = p_aero / floor(omega, _OMEGA_FLOOR)
    y[1] = p_aero
    y[2] = cp
    y[3] = lam


AERO_SPEC = BlockSpec(
    name="aero",
    update=None,
    output=aero_output,
    states=(),
    inputs=("v", "omega", "beta"),
    outputs=("T_m", "P_aero", "c_p", "lam"),
    param_keys=("aero_tip_speed", "aero_k_power", "aero_cp"),
    feedthrough=True,
)


def aero_params(tp: TurbineParams, surface: CpSurface, farm: bool = True) -> dict:
    """Parameters of the aerodynamics block from the turbine data (Sec. 3.3 aggregation).

    Parameters
    ----------
    tp : TurbineParams
        The turbine (and the farm's number of turbines).
    surface : CpSurface
        The c_p(lambda, beta) surface.
    farm : bool, optional
        The aggregated farm's rotor (Sec. 3.3) rather than one turbine's.

    Returns
    -------
    dict
        ``aero_tip_speed`` = omega_n R [m/s] (farm: (omega_n/a)(a R), the same);
        ``aero_k_power`` = 0.5 rho A / S_n [pu per (m/s)^3] (farm: a^2 A / (a^2 S_n), the
        same); ``aero_cp`` the packed surface (numpy.ndarray).
    """
    if farm:
        tip = tp.farm_omega_n * tp.farm_radius
        k_power = 0.5 * tp.rho * np.pi * tp.farm_radius**2 / (tp.rated_power_W * tp.n_turbines)
    else:
        tip = tp.omega_n * tp.radius
        k_power = tp.k_power()
    return {"aero_tip_speed": float(tip), "aero_k_power": float(k_power),
            "aero_cp": np.array(surface.packed, dtype=float)}


def aerodynamics(tp: TurbineParams | None = None, surface: CpSurface | None = None,
                 farm: bool = True, name: str = "aero"):
    """Turbine aerodynamics of Sec. 3.2 as a static ``control.nlsys``.

    Inputs: ``v`` [m/s], ``omega`` [pu], ``beta`` [deg].
    Outputs: ``T_m`` [pu], ``P_aero`` [pu], ``c_p`` [-], ``lam`` [-].

    Parameters
    ----------
    tp : TurbineParams, optional
        The turbine; default ``TurbineParams()``.
    surface : CpSurface, optional
        The c_p(lambda, beta) surface; default :func:`~wtcontrol.models.aero.analytic_surface`.
    farm : bool, optional
        The aggregated farm's rotor (Sec. 3.3) rather than one turbine's.
    name : str, optional
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The block, its parameters (:func:`aero_params`) as default ``params``.
    """
    tp = tp or TurbineParams()
    surface = surface or analytic_surface()
    spec = AERO_SPEC if name == "aero" else replace(AERO_SPEC, name=name)
    return make_block(spec, aero_params(tp, surface, farm))


@kernel
def rotor_update(x, u, p, dx):
    # x: [omega];  u: [T_m, P_g];  p: [H]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    h_inertia = p[0]
    omega = x[0]
    dx[0] = (u[0] - u[1] / floor(omega, _OMEGA_FLOOR)) / (2.0 * h_inertia)


@kernel
def rotor_output(x, u, p, y):
    y[0] = x[0]


ROTOR_SPEC = BlockSpec(
    name="rotor",
    update=rotor_update,
    output=rotor_output,
    states=("omega",),
    inputs=("T_m", "P_g"),
    outputs=("omega",),
    param_keys=("turb_h_inertia",),
    feedthrough=False,
)


def rotor(tp: TurbineParams | None = None, name: str = "rotor"):
    """One-mass rotor (eq. 2.1 in pu): 2H d(omega)/dt = T_m - P_g/omega.

    Inputs: ``T_m`` [pu], ``P_g`` [pu].  Output/state: ``omega`` [pu].
    Equilibrium: T_m omega = P_g.

    Parameters
    ----------
    tp : TurbineParams, optional
        The turbine's inertia constant H; default ``TurbineParams()``.
    name : str, optional
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The block, its parameter ``turb_h_inertia`` [s] as default ``params``.
    """
    tp = tp or TurbineParams()
    spec = ROTOR_SPEC if name == "rotor" else replace(ROTOR_SPEC, name=name)
    return make_block(spec, {"turb_h_inertia": tp.h_inertia})
