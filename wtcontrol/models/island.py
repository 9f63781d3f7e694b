"""The island grid of Ch. 6 (Sec. 6.1, Table 6.1): six hydro units, the 60 MW wind farm,
constant-power loads, one frequency.

::

    v --> [wind farm: build_turbine's blocks, cfg.farm] -- P_g [pu] --> [x 61.5 MVA] -- P_wind [MW] --+
             ^ f (f-reg, c-reg)                                                                      |
             |                                                                                       v
    f <------+------------------------------------------------------------------- [bus: 2 E_k f df/dt = sum P]
    |                                                                                  ^        ^
    +--> [gov: shared integral K_i/s] -- z_gov --> [h1 ... h6: PD + servo + water] -- P_h{i}   P_load [MW]

Cases (Sec. 6.1, 6.5):

* ``"22%"``: G1-G6, 285 MVA, E_k = 750 MWs, load 203 MW (+ 99 Mvar, not part of the
  active-power balance); 60 MW of wind is 22 % of the installed capacity.
* ``"36%"``: G2 and G5 out, 169 MVA, E_k = 428 MWs, load 143 MW (+ 70 Mvar).

Initial state (the thesis's ``optpow`` step; docs/model.md, Island grid): the turbine's analytic equilibrium
at v(0), P_wind(0) = S_farm P_g(0); the hydro units share P_load(0) - P_wind(0) in proportion
to rating (gates, water columns and the shared integral at the common per-unit loading);
f = 1.  Every block starts in equilibrium: a run with constant inputs stays flat.

Load sharing (our rule; the frequency does not depend on it): one shared governor
integral, see :mod:`wtcontrol.models.plants.island`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import control as ct
import numpy as np

from ..core.params import ParameterError
from .plants.hydro import GovernorTuningWarning, HydroParams, hydro_unit, kundur_gains
from .plants.island import IslandParams, farm_power, governor_integral, island_bus
from .turbine import (
    TURBINE_OUTPUTS,
    Assembly,
    Monitor,
    TurbineConfig,
    UserRegulator,
    _extra_outputs,
    plug_check,
    regulator_label,
    resolve_regulator,
    turbine_blocks,
    turbine_equilibrium,
    turbine_monitors,
)

__all__ = [
    "HydroParams",
    "IslandParams",
    "IslandCase",
    "TABLE_6_1",
    "island_case",
    "tuned_case",
    "build_island",
    "island_inputs",
    "island_equilibrium",
    "linearize_island",
    "FARM_MODELS",
]

#: wind-farm models of :func:`build_island`: the aggregated turbine of Sec. 3.3 (the thesis's)
#: or every turbine with its own controllers and wind (Ch. 8's future work)
FARM_MODELS = ("aggregated", "individual")


#: Table 6.1: unit number -> (rated power [MVA], inertia constant H [s]); rated voltages
#: 6.6, 11, 11, 11, 16, 16 kV are not needed by the one-bus model
TABLE_6_1: dict[int, tuple[float, float]] = {
    1: (25.0, 2.0),
    2: (26.0, 2.0),
    3: (27.0, 2.0),
    4: (27.0, 2.0),
    5: (90.0, 3.0),
    6: (90.0, 3.0),
}


@dataclass(frozen=True)
class IslandCase:
    """Which hydro units run, with their data, and the load of one island case.

    Parameters
    ----------
    name : str
        The case's name (``"22%"``, ``"36%"``).
    description : str
        One line on the case, with its thesis section.
    units : tuple of (int, HydroParams)
        The running units: number (1-6, distinct) and data.
    p_load_MW : float
        The island load [MW], not negative.
    q_load_Mvar : float
        The reactive load [Mvar] (recorded; voltage and reactive power are not modelled).

    Raises
    ------
    ParameterError
        For unit numbers that are not distinct numbers 1-6, or a negative load.
    """

    name: str
    description: str
    units: tuple[tuple[int, HydroParams], ...]
    p_load_MW: float
    q_load_Mvar: float

    def __post_init__(self) -> None:
        nums = [i for i, _ in self.units]
        if not nums or len(set(nums)) != len(nums) or not all(1 <= i <= 6 for i in nums):
            raise ParameterError(f"island case {self.name!r}: units must be distinct numbers "
                                 f"1-6, got {nums}")
        if not (math.isfinite(self.p_load_MW) and self.p_load_MW >= 0):
            raise ParameterError(f"island case {self.name!r}: load {self.p_load_MW!r} MW")

    @property
    def unit_numbers(self) -> tuple[int, ...]:
        """The running units' numbers, in order."""
        return tuple(i for i, _ in self.units)

    @property
    def capacity_MVA(self) -> float:
        """Installed hydro capacity sum S_i [MVA] (285 / 169)."""
        return sum(hp.rating for _, hp in self.units)

    @property
    def kinetic_energy_MWs(self) -> float:
        """E_k = sum H_i S_i [MWs] (750 / 428)."""
        return sum(hp.kinetic_energy_MWs for _, hp in self.units)

    def with_hydro(self, **changes: Any) -> IslandCase:
        """The same case with ``changes`` applied to every unit.

        Parameters
        ----------
        **changes : float
            Fields of :class:`~wtcontrol.models.plants.hydro.HydroParams` (e.g. ``kp=2.0``,
            ``t_w=2.0``).

        Returns
        -------
        IslandCase
            The new case.
        """
        units = tuple((i, hp.replace(**changes)) for i, hp in self.units)
        return replace(self, units=units)


def island_case(case: str | IslandCase = "22%", hydro: HydroParams | None = None) -> IslandCase:
    """The island of Sec. 6.1 (``"22%"``) or of Sec. 6.5 (``"36%"``, G2 and G5 out).

    Parameters
    ----------
    case : str or IslandCase, optional
        ``"22%"`` or ``"36%"``; an :class:`IslandCase` is returned as it is.
    hydro : HydroParams, optional
        The governor, servo and water-column data common to all units (default
        :class:`~wtcontrol.models.plants.hydro.HydroParams`); rating and inertia come from
        Table 6.1.

    Returns
    -------
    IslandCase
        The case: 22 %: G1-G6, 203 MW + 99 Mvar; 36 %: G1, G3, G4, G6, 143 MW + 70 Mvar.

    Raises
    ------
    ParameterError
        For another case name.
    """
    if isinstance(case, IslandCase):
        return case
    hydro = hydro or HydroParams()
    key = str(case).replace(" ", "")
    if key == "22%":
        nums, p, q = (1, 2, 3, 4, 5, 6), 203.0, 99.0
        desc = ("22 % wind: G1-G6 (285 MVA, E_k 750 MWs), load 203 MW + 99 Mvar, wind farm "
                "61.5 MVA (thesis Sec. 6.1, Table 6.1)")
    elif key == "36%":
        nums, p, q = (1, 3, 4, 6), 143.0, 70.0
        desc = ("36 % wind: G2 and G5 out (169 MVA, E_k 428 MWs), load 143 MW + 70 Mvar, wind "
                "farm 61.5 MVA (thesis Sec. 6.5)")
    else:
        raise ParameterError(f"unknown island case {case!r}; choose '22%' or '36%' or give an "
                             "IslandCase")
    units = tuple((i, hydro.replace(rating=TABLE_6_1[i][0], h_inertia=TABLE_6_1[i][1]))
                  for i in nums)
    return IslandCase(name=key, description=desc, units=units, p_load_MW=p, q_load_Mvar=q)


def tuned_case(case: str | IslandCase = "22%", t_w: float | None = None,
               inertia_scale: float = 1.0, island_params: IslandParams | None = None,
               ) -> tuple[IslandCase, IslandParams]:
    """The island case with a new water starting time and/or inertia, governor gains retuned.

    Every unit gets ``t_w`` and its inertia constant H multiplied by ``inertia_scale``;
    then K_p (every unit) and the shared K_i (``isl_ki``) are recomputed by
    :func:`~wtcontrol.models.plants.hydro.kundur_gains` for that T_w and the case's
    mechanical starting time M = 2 E_k / sum S (5.26 s for "22%" at the default inertia;
    5.07 s for "36%").  K_d and T_d are kept.  (Setting ``t_w`` alone, without the gains,
    warns: the island is then mistuned.)

    Parameters
    ----------
    case : str or IslandCase, optional
        The island case (:func:`island_case`).
    t_w : float, optional
        The water starting time of every unit [s]; default unchanged.
    inertia_scale : float, optional
        The factor on every unit's H [-], positive.
    island_params : IslandParams, optional
        The island parameters to retune K_i in; default ``IslandParams()``.

    Returns
    -------
    case : IslandCase
        The retuned case.
    island_params : IslandParams
        The island parameters with the new K_i; pass both to :func:`build_island`.

    Raises
    ------
    ParameterError
        If ``inertia_scale`` is not positive or T_w is outside the tuning rule's range.
    """
    ic = island_case(case)
    if not (math.isfinite(inertia_scale) and inertia_scale > 0):
        raise ParameterError(f"tuned_case: inertia_scale = {inertia_scale!r}; need > 0")
    tw = ic.units[0][1].t_w if t_w is None else float(t_w)
    units = tuple((i, hp.replace(h_inertia=hp.h_inertia * inertia_scale)) for i, hp in ic.units)
    scaled = replace(ic, units=units)
    m = 2.0 * scaled.kinetic_energy_MWs / scaled.capacity_MVA
    kp, ki = kundur_gains(tw, m)
    units = tuple((i, hp.replace(t_w=tw, kp=kp)) for i, hp in scaled.units)
    ip = (island_params or IslandParams()).replace(ki=ki)
    return replace(scaled, units=units), ip


def _warn_t_w_alone(params: Mapping[str, Any]) -> None:
    """Warn when a simulation overrides a unit's T_w (``h{i}_t_w``) without its K_p."""
    alone = sorted(k for k in params if k.startswith("h") and k.endswith("_t_w")
                   and f"{k[:-len('_t_w')]}_kp" not in params)
    if alone:
        import warnings

        warnings.warn(f"parameter override {alone} sets T_w without the governor gains "
                      "(h{i}_kp, isl_ki) that go with it: the governor is then mistuned.  Use "
                      "wtcontrol.models.island.tuned_case(t_w=...) to build the island instead.",
                      GovernorTuningWarning, stacklevel=4)


def _farm_base(cfg: TurbineConfig) -> float:
    return cfg.turbine.farm_MVA if cfg.farm else cfg.turbine.s_base_MVA


def build_island(turbine_cfg: TurbineConfig | None = None, regulator="mppt",
                 case: str | IslandCase = "22%", island_params: IslandParams | None = None,
                 *, trips: bool = False, farm: str = "aggregated",
                 n_turbines: int | None = None) -> Assembly:
    """The island of Ch. 6 with the wind farm under ``regulator``.

    Parameters
    ----------
    turbine_cfg : TurbineConfig, optional
        Wind farm (default: the thesis's, ``farm=True``, 20 x 3.075 MVA = 61.5 MVA).
    regulator : {"mppt", "f-reg", "p-reg", "c-reg"}, control system or str
        Regulator of Ch. 4; f-reg and c-reg read the island frequency ``f``.  A user's own
        regulator (a python-control system or ``"module:factory"``, see
        :func:`wtcontrol.user_regulator`) may read any signal of the island.
    case : {"22%", "36%"} or IslandCase
        The island of Sec. 6.1 (six units, 285 MVA, 203 MW load) or of Sec. 6.5 (G2 and G5
        out, 169 MVA, 143 MW), or an :class:`IslandCase` of one's own.
    island_params : IslandParams, optional
        Shared governor integral, load model, monitor thresholds.
    trips : bool
        Give each unit an input ``on_h{i}`` (1 connected, 0 tripped).
    farm : {"aggregated", "individual"}
        ``"aggregated"`` (the thesis's, Sec. 3.3): one turbine scaled to the farm.
        ``"individual"``: ``n_turbines`` turbines (default the farm's 20), each with its own
        controllers, regulator and wind input ``t{k}_v`` (see
        :mod:`wtcontrol.models.farm` for what each measures); every turbine is the
        thesis turbine in per unit on the base farm MVA / n (3.075 MVA for 20), so the farm
        stays 61.5 MVA for any count.  Signals, states and parameters of turbine k carry
        the prefix ``t{k}_`` (``t3_omega``, ``t3_pitch_kp``); ``P_wind`` is the sum.
    n_turbines : int, optional
        Turbines of the individual farm (default :data:`wtcontrol.models.wind.N_TURBINES`, 20).

    Returns
    -------
    Assembly
        Inputs ``v`` [m/s], ``P_load`` [MW] (and ``on_h{i}``); outputs ``f`` [pu],
        ``P_wind``, ``P_h{i}`` [MW], ``z_gov`` [pu] and the turbine's outputs
        (every signal, ``P_load`` included, is in the simulation result).
        ``meta``: ``base_MVA`` (farm), ``case``, ``case_description``, ``p_load_MW``,
        ``q_load_Mvar``, ``units``.  Monitors: island frequency outside
        [f_low, f_high] (frequency collapse), rotor stall, wind below cut-in.

    Raises
    ------
    ParameterError
        If ``regulator``, ``case`` or ``farm`` is unknown, or ``n_turbines`` is given for the
        aggregated farm.

    See Also
    --------
    island_inputs : The inputs of a simulation of the island.

    Examples
    --------
    >>> import wtcontrol as wt
    >>> asm = wt.build_island(regulator="f-reg", case="36%")
    >>> asm.inputs
    ['v', 'P_load']
    >>> asm.meta["p_load_MW"], asm.meta["units"]
    (143.0, (1, 3, 4, 6))
    """
    cfg = turbine_cfg or TurbineConfig()
    reg = resolve_regulator(regulator)
    label = regulator_label(reg)
    ic = island_case(case)
    ip = island_params or IslandParams()
    nums = ic.unit_numbers
    if farm not in FARM_MODELS:
        raise ParameterError(f"farm = {farm!r}; choose one of {FARM_MODELS}")
    if farm == "aggregated":
        if n_turbines is not None:
            raise ParameterError("n_turbines belongs to farm='individual'")
        base = _farm_base(cfg)
        n = 1
        # electrical power to the bus
        farm_blocks = [*turbine_blocks(cfg, reg),
                       farm_power(base * cfg.turbine.generator_efficiency)]
        v_inputs = ["v"]
    else:
        from .farm import individual_farm
        from .wind import N_TURBINES

        base = cfg.turbine.farm_MVA  # the farm's 61.5 MVA, shared by the n turbines
        fb = individual_farm(cfg, reg, N_TURBINES if n_turbines is None else n_turbines,
                             base * cfg.turbine.generator_efficiency)  # electrical, to the bus
        n = fb.n
        farm_blocks = [fb.block]
        v_inputs = [f"t{k}_v" for k in range(1, n + 1)]
    blocks = [
        *farm_blocks,
        *[hydro_unit(i, hp, trips=trips) for i, hp in ic.units],
        governor_integral(ip),
        island_bus(nums, ip),
    ]
    inputs = v_inputs + ["P_load"] + ([f"on_h{i}" for i in nums] if trips else [])
    name = f"island{ic.name.replace('%', '')}_{label.replace('.', '_')}"
    if farm == "individual":
        name += f"_{n}turbines"
    plug_check(name, blocks, inputs, reg)
    if farm == "aggregated":
        t_out = list(TURBINE_OUTPUTS) + _extra_outputs(blocks)
    else:
        t_out = [f"t{k}_{s}" for k in range(1, n + 1) for s in TURBINE_OUTPUTS]
    outputs = ["f", "P_wind", "z_gov", *[f"P_h{i}" for i in nums]] + t_out
    if farm == "aggregated":
        monitors = turbine_monitors(cfg)
    else:
        monitors = [replace(m, state=(f"t{k}_v" if m.state == "v" else fb.state_name(k, m.state)),
                            message=f"turbine {k}: {m.message}")
                    for k in range(1, n + 1) for m in turbine_monitors(cfg)]

    def equilibrium(u0: dict[str, float], params: dict[str, Any]):
        return island_equilibrium(asm, u0, params)

    asm = Assembly(
        name=name,
        blocks=blocks,
        inputs=inputs,
        outputs=outputs,
        equilibrium=equilibrium,
        meta={"config": cfg, "regulator": label, "kind": "island", "base_MVA": base,
              **({"user_regulator": reg} if isinstance(reg, UserRegulator) else {}),
              "case": ic.name, "case_description": ic.description, "island_case": ic,
              "island_params": ip, "p_load_MW": ic.p_load_MW, "q_load_Mvar": ic.q_load_Mvar,
              "units": nums, "trips": trips, "check_overrides": _warn_t_w_alone,
              "farm": farm, "n_turbines": n,
              **({"farm_block": fb} if farm == "individual" else {})},
        monitors=[
            Monitor("bus_f", ip.f_low, -1, "frequency collapse",
                    f"island frequency fell below {ip.f_low:g} pu"),
            Monitor("bus_f", ip.f_high, +1, "frequency collapse",
                    f"island frequency rose above {ip.f_high:g} pu"),
            *monitors,
        ],
    )
    return asm


def _wind_inputs(asm: Assembly, v) -> dict[str, Any]:
    if asm.meta.get("farm", "aggregated") == "aggregated":
        if hasattr(v, "rotor") and hasattr(v, "farm"):  # a CoherentWind: its farm mean
            return {"v": (np.asarray(v.t, float), np.asarray(v.farm, float))}
        return {"v": v}
    n = asm.meta["n_turbines"]
    names = [f"t{k}_v" for k in range(1, n + 1)]
    if hasattr(v, "rotor") and hasattr(v, "t"):  # a CoherentWind: one column per turbine
        rot = np.asarray(v.rotor, float)
        if rot.ndim != 2 or rot.shape[1] != n:
            raise ParameterError(f"{asm.name}: the coherent field has "
                                 f"{rot.shape[1] if rot.ndim == 2 else '?'} turbines, the farm "
                                 f"{n}")
        t = np.asarray(v.t, float)
        return {nm: (t, np.ascontiguousarray(rot[:, k])) for k, nm in enumerate(names)}
    if isinstance(v, list):  # one wind per turbine (a tuple is a (t, values) pair)
        if len(v) != n:
            raise ParameterError(f"{asm.name}: {len(v)} wind inputs for {n} turbines")
        return dict(zip(names, v, strict=True))
    return {nm: v for nm in names}  # the same wind at every turbine


def island_inputs(asm: Assembly, v, P_load=None, **on) -> dict[str, Any]:
    """The inputs of a simulation of the island, for :func:`wtcontrol.simulate`.

    Parameters
    ----------
    asm : Assembly
        The island, from :func:`build_island`.
    v : float, WindSeries, tuple of arrays, dict, CoherentWind or list
        Wind speed [m/s]: a constant, a series, a ``(t, values)`` pair or
        ``{"steps": [(t0, v0), ...]}``.  For an individual farm (``farm="individual"``) also
        a :class:`~wtcontrol.models.wind.CoherentWind` (turbine k gets its column
        ``rotor[:, k-1]``) or a list (not a tuple: that is a ``(t, values)`` pair) of one
        wind per turbine; one wind is then seen by every turbine.  For the aggregated farm a
        ``CoherentWind`` gives its farm mean.
    P_load : float, tuple of arrays or dict, optional
        Total load [MW], in the same forms as ``v`` (default: the case's load, constant).
    **on
        With ``trips=True``: ``on_h{i}`` per unit, 1 connected (the default) and 0 tripped,
        e.g. ``on_h5={"steps": [(0, 1), (300, 0)]}``.

    Returns
    -------
    dict
        One entry per external input of ``asm``: ``v`` (or ``t{k}_v``), ``P_load`` and the
        ``on_h{i}``.

    Raises
    ------
    ParameterError
        If ``on`` names a unit the island has no trip input for, or an individual farm gets
        a list of the wrong length.

    Examples
    --------
    >>> import wtcontrol as wt
    >>> asm = wt.build_island(trips=True)
    >>> inputs = wt.island_inputs(asm, 8.5, on_h5={"steps": [(0.0, 1.0), (300.0, 0.0)]})
    >>> sorted(inputs)
    ['P_load', 'on_h1', 'on_h2', 'on_h3', 'on_h4', 'on_h5', 'on_h6', 'v']
    >>> inputs["P_load"], inputs["on_h1"]
    (203.0, 1.0)
    """
    unknown = sorted(set(on) - {n for n in asm.inputs if n.startswith("on_h")})
    if unknown:
        raise ParameterError(f"{asm.name}: unknown trip input(s) {unknown}")
    out: dict[str, Any] = {"P_load": asm.meta["p_load_MW"] if P_load is None else P_load}
    out.update(_wind_inputs(asm, v))
    for n in asm.inputs:
        if n.startswith("on_h"):
            out[n] = on.get(n, 1.0)
    return out


def island_equilibrium(asm: Assembly, u0: Mapping[str, float], params: Mapping[str, Any]):
    """Steady state of the island at the inputs ``u0`` (nominal frequency).

    The turbine's analytic equilibrium at ``u0["v"]`` gives P_wind = S_farm P_g; the
    connected hydro units carry P_load - P_wind in proportion to rating, at the common
    per-unit loading L = (P_load - P_wind) / sum(S_i on_i): gate g = x_w = z_gov = L, derivative
    filter 0.  A tripped unit (on = 0) sits with its gate at g_min.

    An individual farm: each turbine's equilibrium at its own ``t{k}_v(0)`` (quantities
    ``t{k}_omega`` ...), P_wind = S_turbine sum_k P_g,k.

    Parameters
    ----------
    asm : Assembly
        The island (:func:`build_island`).
    u0 : mapping of str to float
        The inputs at t = 0: ``v`` [m/s] (or each turbine's ``t{k}_v``), ``P_load`` [MW],
        and ``on_h{i}`` (0 or 1, default 1) where units can trip.
    params : mapping of str to Any
        The system's merged parameters.

    Returns
    -------
    x0 : numpy.ndarray
        The state vector in ``asm.state_names`` order.
    op : dict of str to float
        The operating point: the turbine quantities, ``P_wind`` [MW], ``P_load`` [MW],
        ``loading`` [pu of the connected rating], ``P_h{i}`` [MW].

    Raises
    ------
    ParameterError
        If ``on_h{i}`` is not 0 or 1, no unit is connected, or the hydro loading is
        outside a gate range or the shared integral's limits.
    """
    regulator = asm.meta.get("user_regulator") or asm.meta["regulator"]
    if asm.meta.get("farm", "aggregated") == "aggregated":
        tvals, op = turbine_equilibrium(u0["v"], dict(params), regulator, f=1.0, as_dict=True)
        p_wind = op["P_g"] * params["wf_s_base"]
    else:
        tvals, op, p_g = {}, {}, []
        fb = asm.meta["farm_block"]
        for k in range(1, fb.n + 1):
            vals, op_k = turbine_equilibrium(u0[f"t{k}_v"], dict(params), regulator, f=1.0,
                                             as_dict=True)
            tvals.update({fb.state_name(k, n): vals[n] for n in fb.turbine_states})
            op.update({f"t{k}_{n}": x for n, x in op_k.items()})
            p_g.append(op_k["P_g"])
        p_wind = float(np.sum(p_g)) * params["wf_s_turbine"]
    p_load = float(u0["P_load"])
    nums = asm.meta["units"]
    on = {}
    for i in nums:
        o = float(u0.get(f"on_h{i}", 1.0))
        if o not in (0.0, 1.0):
            raise ParameterError(f"{asm.name}: on_h{i}(0) must be 0 or 1, got {o!r}")
        on[i] = o
    cap = sum(on[i] * params[f"h{i}_rating"] for i in nums)
    if cap <= 0:
        raise ParameterError(f"{asm.name}: no hydro unit connected at t = 0")
    load = (p_load - p_wind) / cap
    for i in nums:
        lo, hi = params[f"h{i}_g_min"], params[f"h{i}_g_max"]
        if on[i] and not lo <= load <= hi:
            raise ParameterError(
                f"{asm.name}: hydro loading {load:.3f} pu (P_load {p_load:g} MW - P_wind "
                f"{p_wind:.2f} MW over {cap:g} MVA) is outside unit G{i}'s gate range "
                f"[{lo:g}, {hi:g}]")
    if not params["isl_z_min"] <= load <= params["isl_z_max"]:
        raise ParameterError(f"{asm.name}: hydro loading {load:.3f} pu is outside the shared "
                             f"integral's limits [{params['isl_z_min']:g}, "
                             f"{params['isl_z_max']:g}]")
    values = dict(tvals)
    values.update({"bus_f": 1.0, "gov_z": load})
    for i in nums:
        g = load if on[i] else params[f"h{i}_g_min"]
        values.update({f"h{i}_x_d": 0.0, f"h{i}_g": g, f"h{i}_x_w": g})
    x0 = np.array([values[n] for n in asm.state_names])
    op = {**op, "P_wind": p_wind, "P_load": p_load, "loading": load,
          **{f"P_h{i}": on[i] * params[f"h{i}_rating"] * load for i in nums}}
    return x0, op


def linearize_island(asm: Assembly, u0: Mapping[str, float], params: Mapping[str, Any] | None = None,
                     fused: bool = True):
    """Linearise the island at its equilibrium for inputs ``u0``.

    Parameters
    ----------
    asm : Assembly
        The island (:func:`build_island`).
    u0 : mapping of str to float
        The inputs at the operating point (``on_h{i}`` default 1; every other input must
        be given).
    params : mapping of str to Any, optional
        Parameter overrides.
    fused : bool, optional
        Linearise the fused ``nlsys`` (True) or python-control's interconnected system.

    Returns
    -------
    lin : control.StateSpace
        The linearisation, with the system's state, input and output names
        (``copy_names=True``).
    x0 : numpy.ndarray
        The equilibrium state.
    op : dict of str to Any
        The operating point (:func:`island_equilibrium`).

    Raises
    ------
    ParameterError
        For a missing input, an unknown parameter or an infeasible operating point.
    """
    prm = asm.check_params(dict(params or {}))
    u = {n: float(u0[n]) if n in u0 else (1.0 if n.startswith("on_h") else math.nan)
         for n in asm.inputs}
    if any(math.isnan(v) for v in u.values()):
        raise ParameterError(f"{asm.name}: linearize_island needs u0 for {asm.inputs}")
    x0, op, prm = asm.start(u, prm, given=params)
    sys = asm.fused_nlsys if fused else asm.ios
    lin = ct.linearize(sys, x0, [u[n] for n in asm.inputs], params=prm, copy_names=True)
    return lin, x0, op
