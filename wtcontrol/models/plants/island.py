"""The island bus (Sec. 6.1): one lumped inertia, the shared governor integral, the wind
farm's base change.

Bus (swing equation of the whole island, one frequency; docs/model.md, Island grid)::

    P_h1 ... P_h6 --+
    P_wind ---------(+)--> sum P [MW] --> [1 / (2 E_k f s)] --> f [pu of 50 Hz]
    P_load ---(-)---+       E_k = sum E_h{i} = sum on_i H_i S_i [MWs]

    2 E_k f df/dt = sum P_h + P_wind - P_load (1 + D_load (f - 1))

This is the energy balance d(E_k f^2)/dt = P_m - P_e of all synchronous rotors (eq. 2.1 with
T = P/omega on the system base), exact at any frequency; at f = 1 it is the familiar
2 E_k df/dt = Delta P.  E_k = 750 MWs in the 22 % case (Table 6.1), 428 MWs with G2 and G5
out (36 %).  Loads are constant power, without frequency dependence and without inertia
(Sec. 6.1: ``isl_d_load`` = 0 by default); the full-converter wind farm adds no inertia.
A tripped unit's kinetic energy leaves with it (its ``E_h{i}`` input drops to 0).

Shared governor integral (the load-sharing rule, ours; docs/model.md, Island grid)::

    f --> (1 - f) --> [K_i / s, limits z_min..z_max by back-calculation] --> z_gov [pu of rating]

Six isochronous PI(D) governors in parallel have no unique steady load split: each unit's
integrator settles wherever the others leave it (the linearisation has a zero eigenvalue and
``find_operating_point`` lands on an arbitrary split).  Here one integral of the frequency
error is shared: every unit adds ``z_gov`` to its gate command (participation by rating:
z_gov is in pu of each unit's rating), proportional and derivative parts stay local
(:mod:`wtcontrol.models.plants.hydro`).  The frequency behaviour does not depend on the rule: all
units see the same frequency and have the same per-unit dynamics, so individual integrators
started at the same per-unit value would stay equal -- the shared integral is that solution;
another split changes only which unit delivers the MW, not their sum.

Wind farm base change (explicit gain, ARCHITECTURE.md "Conventions")::

    P_g [pu of farm base] --> [S_farm] --> P_wind [MW]
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ...core.params import ParameterError, ParamSet, param
from ...engine.spec import BlockSpec, make_block
from ...runtime.jit import kernel
from ..blocks.common import clip, floor
from .hydro import _KI0

__all__ = ["IslandParams", "island_bus", "governor_integral", "farm_power", "BUS_KEYS",
           "GOV_KEYS", "bus_spec"]

_EK_FLOOR = 1.0  # [MWs] guard of the swing equation when every unit is tripped
_F_FLOOR = 0.05  # [pu] guard of the division by f


@dataclass(frozen=True)
class IslandParams(ParamSet):
    """Island-wide parameters: the shared governor integral, the load model, the monitors."""

    prefix: ClassVar[str] = "isl"

    ki: float = param(_KI0, "pu/(pu s)", "governor integral gain, Kundur 1994 Ch. 9 rule "
                      "1/(R_T T_R) at the calibrated T_w and M = 5.26 s (kundur_gains, "
                      "HydroParams)", 0.0, 100.0)
    z_min: float = param(0.0, "pu", "chosen: lower limit of the shared integral = gate limit",
                         -1.0, 1.0)
    z_max: float = param(1.0, "pu", "chosen: upper limit of the shared integral = gate limit",
                         0.0, 2.0)
    t_aw: float = param(1.0, "s", "chosen: back-calculation time of the integral limits (a "
                        "clamp wrecks the solvers: docs/model.md, Simulation and numerical "
                        "choices)", 1e-3, 100.0)
    d_load: float = param(0.0, "pu/pu", "thesis Sec. 6.1: loads not frequency dependent (D = 0); "
                          "dP_load/P_load per df", 0.0, 10.0)
    f_low: float = param(0.9, "pu", "chosen: frequency-collapse monitor, 45 Hz (well below "
                         "any under-frequency load shedding stage)", 0.5, 0.99)
    f_high: float = param(1.1, "pu", "chosen: over-frequency monitor, 55 Hz", 1.01, 1.5)

    def _check(self) -> None:
        if not self.z_min < self.z_max:
            raise ParameterError("isl: need z_min < z_max")

    def gov_params(self) -> dict[str, float]:
        """The shared governor integral's python-control params.

        Returns
        -------
        dict of str to float
            The keys of :data:`GOV_KEYS`.
        """
        return {k: getattr(self, k[len("isl_"):]) for k in GOV_KEYS}

    def bus_params(self) -> dict[str, float]:
        """The island bus's python-control params.

        Returns
        -------
        dict of str to float
            The keys of :data:`BUS_KEYS`.
        """
        return {k: getattr(self, k[len("isl_"):]) for k in BUS_KEYS}


GOV_KEYS = ("isl_ki", "isl_z_min", "isl_z_max", "isl_t_aw")
BUS_KEYS = ("isl_d_load",)


# ------------------------------------------------------------------------------------------
@kernel
def bus_update(x, u, p, dx):
    # x: [f (pu)];  u: [P_wind, P_load, P_h..., E_h...] (MW, MW, n x MW, n x MWs);  p: [d_load]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    d_load = p[0]
    f = x[0]
    n = (u.size - 2) // 2
    p_sum = u[0] - u[1] * (1.0 + d_load * (f - 1.0))
    ek = 0.0
    for k in range(n):
        p_sum += u[2 + k]
        ek += u[2 + n + k]
    dx[0] = p_sum / (2.0 * floor(ek, _EK_FLOOR) * floor(f, _F_FLOOR))


@kernel
def bus_output(x, u, p, y):
    y[0] = x[0]


def bus_spec(units: tuple[int, ...]) -> BlockSpec:
    """The island bus's :class:`~wtcontrol.engine.spec.BlockSpec` for some hydro units.

    Parameters
    ----------
    units : tuple of int
        The hydro units' numbers (1-6).

    Returns
    -------
    BlockSpec
        Block ``bus``: state ``f``; inputs ``P_wind``, ``P_load``, then ``P_h{i}`` and
        ``E_h{i}`` of each unit; output ``f``.
    """
    return BlockSpec(
        name="bus",
        update=bus_update,
        output=bus_output,
        states=("f",),
        inputs=("P_wind", "P_load", *[f"P_h{i}" for i in units], *[f"E_h{i}" for i in units]),
        outputs=("f",),
        param_keys=BUS_KEYS,
        feedthrough=False,
    )


def island_bus(units: tuple[int, ...], ip: IslandParams | None = None):
    """The island bus (lumped inertia) as ``control.nlsys``.

    Inputs: ``P_wind`` [MW], ``P_load`` [MW], ``P_h{i}`` [MW] and ``E_h{i}`` [MWs] for each
    unit in ``units``.  Output/state: ``f`` [pu of 50 Hz] (state name ``bus_f``).
    Equilibrium: sum P_h + P_wind = P_load at f = 1.  Sign: a power surplus raises f.

    Parameters
    ----------
    units : tuple of int
        The hydro units' numbers (1-6), distinct.
    ip : IslandParams, optional
        The load's frequency dependence ``d_load``; default ``IslandParams()``.

    Returns
    -------
    control.NonlinearIOSystem
        The block ``bus``, its parameter ``isl_d_load`` as default ``params``.

    Raises
    ------
    ParameterError
        If ``units`` is empty or repeats a unit.
    """
    ip = ip or IslandParams()
    units = tuple(units)
    if not units or len(set(units)) != len(units):
        raise ParameterError(f"island bus needs distinct hydro units, got {units!r}")
    return make_block(bus_spec(units), ip.bus_params())


# ------------------------------------------------------------------------------------------
@kernel
def gov_update(x, u, p, dx):
    # x: [z (pu)];  u: [f (pu)];  p: [ki, z_min, z_max, t_aw]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    ki, z_min, z_max, t_aw = p[0], p[1], p[2], p[3]
    z = x[0]
    dx[0] = ki * (1.0 - u[0]) + (clip(z, z_min, z_max) - z) / t_aw


@kernel
def gov_output(x, u, p, y):
    y[0] = x[0]


GOV_SPEC = BlockSpec(
    name="gov",
    update=gov_update,
    output=gov_output,
    states=("z",),
    inputs=("f",),
    outputs=("z_gov",),
    param_keys=GOV_KEYS,
    feedthrough=False,
)


def governor_integral(ip: IslandParams | None = None):
    """The shared integral part of the hydro governors (load-sharing rule) as ``control.nlsys``.

    Input ``f`` [pu]; output ``z_gov`` [pu of unit rating]; state ``z`` (``gov_z``).
    dz/dt = K_i (1 - f) + (clip(z, z_min, z_max) - z)/t_aw.
    Equilibrium: f = 1, z = the hydro units' common loading (P_load - P_wind) / sum S.
    Sign: frequency below nominal raises z (opens every gate).

    Parameters
    ----------
    ip : IslandParams, optional
        The gain K_i, the limits and the anti-windup time; default ``IslandParams()``.

    Returns
    -------
    control.NonlinearIOSystem
        The block ``gov``, its parameters (:data:`GOV_KEYS`) as default ``params``.
    """
    ip = ip or IslandParams()
    return make_block(GOV_SPEC, ip.gov_params())


# ------------------------------------------------------------------------------------------
@kernel
def farm_output(x, u, p, y):
    # u: [P_g (pu of farm base)];  p: [S_farm (MVA)]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    s_base = p[0]
    y[0] = s_base * u[0]


FARM_SPEC = BlockSpec(
    name="wf",
    update=None,
    output=farm_output,
    states=(),
    inputs=("P_g",),
    outputs=("P_wind",),
    param_keys=("wf_s_base",),
    feedthrough=True,
)


def farm_power(s_base_MVA: float):
    """Base change of the wind farm's power: P_wind [MW] = S_base [MVA] x P_g [pu].

    Parameters
    ----------
    s_base_MVA : float
        The farm's base S_base [MVA] (61.5 MVA for the farm of Sec. 6.1: 20 x 3.075 MVA).

    Returns
    -------
    control.NonlinearIOSystem
        The static block ``wf``, its parameter ``wf_s_base`` [MVA] as default ``params``.

    Raises
    ------
    ParameterError
        If ``s_base_MVA`` is not positive.
    """
    if not s_base_MVA > 0:
        raise ParameterError(f"farm base must be positive, got {s_base_MVA!r} MVA")
    return make_block(FARM_SPEC, {"wf_s_base": float(s_base_MVA)})
