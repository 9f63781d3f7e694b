"""Assembled closed loops: :func:`build_turbine` (and, in later modules, the island and the
black start) from the blocks, connected by signal name.

An :class:`Assembly` holds the blocks, the external inputs, the exposed outputs and the
merged parameters.  It gives the python-control interconnected system (``.ios``), the fused
``nlsys`` (``.fused_nlsys``) and the compiled fast path (``.fast``), and the equilibrium
from which every simulation starts.  Assembly checks what python-control only warns about
or ignores: duplicate parameter names across blocks, unconnected inputs, unknown keys.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import control as ct
import numpy as np
from scipy.optimize import brentq

from .aero import CpSurface, analytic_surface, cp_eval
from .blocks import (
    c_regulator,
    f_regulator,
    no_regulator,
    p_regulator,
    pitch_controller,
    set_point,
    speed_controller,
)
from .blocks.speed import SPEED_KEYS, _omega_ref
from .fused import AssemblyError, FusedSystem, Layout, fused_nlsys
from .params import (
    ConverterParams,
    ParameterError,
    PitchParams,
    RegulatorParams,
    SetPointParams,
    SpeedParams,
    TurbineParams,
    check_params,
)
from .plants import aerodynamics, converter, rotor

__all__ = [
    "Assembly",
    "TurbineConfig",
    "build_turbine",
    "turbine_equilibrium",
    "REGULATORS",
    "Monitor",
    "load_turbine_toml",
    "turbine_config_from_mapping",
    "turbine_monitors",
]

#: regulator names accepted everywhere: none = unregulated (MPPT), and the three of Ch. 4
REGULATORS = ("mppt", "f-reg", "p-reg", "c-reg")


@dataclass(frozen=True)
class Monitor:
    """A model failure to watch for: ``state`` falling below / rising above ``threshold``."""

    state: str
    threshold: float
    direction: int  # -1: report when the state falls below, +1: when it rises above
    kind: str  # "stall", "frequency collapse", ...
    message: str


@dataclass
class Assembly:
    """A closed loop made of wtcontrol blocks, connected by signal name."""

    name: str
    blocks: list
    inputs: list[str]
    outputs: list[str]
    equilibrium: Callable[..., tuple[np.ndarray, dict[str, float]]]
    meta: dict[str, Any] = field(default_factory=dict)
    monitors: list[Monitor] = field(default_factory=list)

    def __post_init__(self) -> None:
        owner: dict[str, str] = {}
        merged: dict[str, Any] = {}
        for b in self.blocks:
            for k, v in b.params.items():
                if k in owner:
                    raise AssemblyError(
                        f"{self.name}: parameter {k!r} is defined by both block {owner[k]!r} "
                        f"and block {b.name!r}; python-control would keep only the last")
                owner[k] = b.name
                merged[k] = v
        self.params = merged
        self.param_owner = owner
        self.layout = Layout(self.blocks, self.inputs, self.params)
        for name in self.outputs:
            if name not in self.layout.sig_index:
                raise AssemblyError(f"{self.name}: output {name!r} is not produced by any block")

    # -- python-control systems --------------------------------------------------------
    @cached_property
    def ios(self) -> ct.InterconnectedSystem:
        """The python-control interconnected system (connections by signal name)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sys = ct.interconnect(self.blocks, inputs=self.inputs, outputs=self.outputs,
                                  name=self.name, check_unused=False)
        unused_in, _ = sys.unused_signals()
        if unused_in:
            raise AssemblyError(f"{self.name}: unconnected block input(s): "
                                f"{sorted(unused_in.values())}")
        if list(sys.state_labels) != self.layout.state_names:
            raise AssemblyError(f"{self.name}: state order differs between python-control "
                                "and the fused layout")
        return sys

    @cached_property
    def fast(self) -> FusedSystem:
        """The compiled fused right-hand side (numba)."""
        return FusedSystem(self.layout)

    @cached_property
    def fused_nlsys(self) -> ct.NonlinearIOSystem:
        """One ``control.nlsys`` with the same states, inputs, outputs and params as ``ios``."""
        return fused_nlsys(self.layout, self.ios, self.params, compiled=self.fast)

    @property
    def state_names(self) -> list[str]:
        return self.layout.state_names

    def check_params(self, params: dict[str, Any] | None) -> dict[str, Any]:
        """Merged parameters; unknown keys are an error (python-control ignores them)."""
        params = dict(params or {})
        check_params(params, self.params, self.name)
        hook = self.meta.get("check_overrides")
        if hook is not None:
            hook(params)
        out = dict(self.params)
        out.update(params)
        return out

    def signal_index(self, name: str) -> int:
        try:
            return self.layout.sig_index[name]
        except KeyError:
            raise KeyError(f"{self.name}: no signal {name!r}; signals: "
                           f"{sorted(n for n in self.layout.signal_names if n)}") from None

    def state_index(self, name: str) -> int:
        try:
            return self.layout.state_names.index(name)
        except ValueError:
            raise KeyError(f"{self.name}: no state {name!r}; states: "
                           f"{self.layout.state_names}") from None


# ------------------------------------------------------------------------------------------
# The turbine (Ch. 3, 5)
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class TurbineConfig:
    """Everything that defines one turbine/farm: data, c_p surface and controllers."""

    turbine: TurbineParams = field(default_factory=TurbineParams)
    surface: CpSurface = field(default_factory=analytic_surface)
    speed: SpeedParams = field(default_factory=SpeedParams)
    pitch: PitchParams = field(default_factory=PitchParams)
    converter: ConverterParams = field(default_factory=ConverterParams)
    regulator: RegulatorParams = field(default_factory=RegulatorParams)
    setpoint: SetPointParams = field(default_factory=SetPointParams)
    farm: bool = True

    @classmethod
    def from_toml(cls, path) -> TurbineConfig:
        """Read a turbine/farm description from a TOML file (see ``load_turbine_toml``)."""
        return load_turbine_toml(path)

    def with_pitch_offset(self, beta0: float) -> TurbineConfig:
        """The same turbine deloaded by a pitch offset ``beta0`` [deg] (Sec. 6.3)."""
        return _replace(self, pitch=self.pitch.replace(beta0=beta0))


_TOML_SECTIONS = {
    "turbine": TurbineParams,
    "speed": SpeedParams,
    "pitch": PitchParams,
    "converter": ConverterParams,
    "regulator": RegulatorParams,
    "setpoint": SetPointParams,
}


def turbine_config_from_mapping(data: dict[str, Any], where: str = "<mapping>",
                                base_dir=None) -> TurbineConfig:
    """Build a :class:`TurbineConfig` from a parsed TOML mapping (see
    :func:`load_turbine_toml` for the layout); every unknown key is an error."""
    from pathlib import Path

    from .aero import read_cp_ct_cq

    allowed = set(_TOML_SECTIONS) | {"aero", "farm", "name", "description"}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ParameterError(f"{where}: unknown key(s)/section(s) {unknown}; allowed: "
                             f"{sorted(allowed)}")
    kw: dict[str, Any] = {}
    for sec, cls_ in _TOML_SECTIONS.items():
        table = data.get(sec, {})
        if not isinstance(table, dict):
            raise ParameterError(f"{where}: [{sec}] must be a table")
        table = dict(table)
        if sec == "speed":
            curve = table.pop("curve", "modified")
            if curve == "default":
                table = {**{"k1": 1 / 12, "k2": 1 / 12**3, "v1": 6.0, "v2": 9.0, "v3": 12.0},
                         **table}
            elif curve != "modified":
                raise ParameterError(f"{where} [speed]: curve = {curve!r}; allowed 'modified' "
                                     "(Sec. 5.1) or 'default' (Sec. 3.6.1)")
        kw[sec if sec != "converter" else "converter"] = cls_.from_mapping(
            table, where=f"{where} [{sec}]")
    aero = data.get("aero", {})
    if not isinstance(aero, dict):
        raise ParameterError(f"{where}: [aero] must be a table")
    aero = dict(aero)
    table_path = aero.pop("table", None)
    model = aero.pop("model", "table" if table_path else "analytic")
    if model == "analytic":
        if table_path:
            raise ParameterError(f"{where} [aero]: 'table' given with model = 'analytic'")
        try:
            surface = analytic_surface(**aero)
        except KeyError as exc:
            raise ParameterError(f"{where} [aero]: {exc.args[0]}") from None
    elif model == "table":
        if not table_path:
            raise ParameterError(f"{where} [aero]: model = 'table' needs table = 'file'")
        if aero:
            raise ParameterError(f"{where} [aero]: unknown key(s) {sorted(aero)} with a table")
        p = Path(table_path)
        if base_dir is not None and not p.is_absolute():
            p = Path(base_dir) / p
        surface = read_cp_ct_cq(p)
    else:
        raise ParameterError(f"{where} [aero]: model = {model!r}; allowed 'analytic', 'table'")
    farm = data.get("farm", True)
    if not isinstance(farm, bool):
        raise ParameterError(f"{where}: farm must be true or false, got {farm!r}")
    return TurbineConfig(turbine=kw["turbine"], surface=surface, speed=kw["speed"],
                         pitch=kw["pitch"], converter=kw["converter"],
                         regulator=kw["regulator"], setpoint=kw["setpoint"], farm=farm)


def load_turbine_toml(path) -> TurbineConfig:
    """Read a turbine/farm TOML file.

    Layout (every section optional; unknown keys are errors naming key and file)::

        farm = true                       # aggregated farm (Sec. 3.3) or one turbine
        [turbine]  s_base_MVA = 3.075 ... # TurbineParams fields
        [aero]     model = "analytic"     # or: table = "Cp_Ct_Cq.NREL5MW.txt"
        [speed]    curve = "modified"     # or "default"; SpeedParams fields
        [pitch]    beta0 = 3.3 ...        # PitchParams fields
        [converter] [regulator] [setpoint]

    A relative ``table`` path is taken relative to the TOML file.
    """
    from pathlib import Path

    from .params import read_toml

    p = Path(path)
    return turbine_config_from_mapping(read_toml(p), where=str(p), base_dir=p.parent)


def _replace(obj, **kw):
    from dataclasses import replace

    return replace(obj, **kw)


def regulator_blocks(regulator: str, cfg: TurbineConfig) -> list:
    """The regulator blocks for ``regulator`` in :data:`REGULATORS`."""
    if regulator == "mppt":
        return [no_regulator()]
    if regulator == "f-reg":
        return [f_regulator(cfg.regulator)]
    if regulator == "p-reg":
        return [p_regulator(cfg.regulator), set_point(cfg.setpoint)]
    if regulator == "c-reg":
        return [c_regulator(cfg.regulator), set_point(cfg.setpoint)]
    raise ParameterError(f"unknown regulator {regulator!r}; choose one of {REGULATORS}")


def turbine_blocks(cfg: TurbineConfig, regulator: str) -> list:
    """The turbine's blocks in a fixed order (states follow this order)."""
    return [
        aerodynamics(cfg.turbine, cfg.surface, farm=cfg.farm),
        rotor(cfg.turbine),
        converter(cfg.converter),
        speed_controller(cfg.speed),
        pitch_controller(cfg.pitch),
        *regulator_blocks(regulator, cfg),
    ]


TURBINE_OUTPUTS = ["omega", "omega_ref", "domega", "beta", "P_g", "P_ref", "P_aero", "T_m",
                   "c_p", "lam", "P_aux", "beta_aux"]


def build_turbine(cfg: TurbineConfig | None = None, regulator: str = "mppt") -> Assembly:
    """The closed turbine loop of Figs. 3.1, 3.3, 3.6 with a wind-speed input.

    Parameters
    ----------
    cfg : TurbineConfig
        Turbine data, c_p surface and controller parameters (defaults: the thesis's).
    regulator : {"mppt", "f-reg", "p-reg", "c-reg"}
        The regulator of Ch. 4 plugged into the speed and pitch controllers.  With f-reg
        or c-reg the grid frequency ``f`` [pu] is a second input.

    Returns
    -------
    Assembly
        Inputs ``v`` [m/s] (and ``f`` [pu]); outputs :data:`TURBINE_OUTPUTS` (+ ``P_set``).
    """
    cfg = cfg or TurbineConfig()
    if regulator not in REGULATORS:
        raise ParameterError(f"unknown regulator {regulator!r}; choose one of {REGULATORS}")
    blocks = turbine_blocks(cfg, regulator)
    inputs = ["v"] + (["f"] if regulator in ("f-reg", "c-reg") else [])
    outputs = list(TURBINE_OUTPUTS) + (["P_set"] if regulator in ("p-reg", "c-reg") else [])

    def equilibrium(u0: dict[str, float], params: dict[str, Any]):
        return turbine_equilibrium(u0["v"], params, regulator,
                                   f=u0.get("f", 1.0), state_names=asm.state_names)

    asm = Assembly(
        name=f"turbine_{regulator}",
        blocks=blocks,
        inputs=inputs,
        outputs=outputs,
        equilibrium=equilibrium,
        meta={"config": cfg, "regulator": regulator, "kind": "turbine"},
        monitors=turbine_monitors(cfg),
    )
    return asm


def turbine_monitors(cfg: TurbineConfig) -> list[Monitor]:
    """A stalled rotor, and the wind falling below cut-in (the turbine shuts down, Sec. 5.2)."""
    return [
        Monitor("rotor_omega", cfg.turbine.omega_stall, -1, "stall",
                "rotor speed collapsed below the stall threshold"),
        Monitor("v", cfg.turbine.v_cut_in, -1, "shutdown",
                "wind speed fell below cut-in: the turbine shuts down"),
    ]


def _p_aero(v: float, omega: float, beta: float, params: dict[str, Any]) -> float:
    lam = params["aero_tip_speed"] * omega / max(v, 0.1)
    return params["aero_k_power"] * cp_eval(lam, beta, np.asarray(params["aero_cp"])) * v**3


def turbine_equilibrium(v: float, params: dict[str, Any], regulator: str = "mppt",
                        f: float = 1.0, state_names: list[str] | None = None,
                        as_dict: bool = False):
    """Analytic steady state of the closed turbine loop at constant wind ``v`` [m/s].

    Branches (Sec. 3.6, 5.1, Fig. 3.4):

    * partial load: omega solves omega = omega_ref(P_aero(v, omega, beta0)), beta =
      max(beta0, beta_min), pitch integral 0;
    * speed-limited: omega = omega_max where P_aero(v, omega_max, beta0) >= the power at
      which the curve reaches omega_max;
    * full load: P_aero(v, omega_max, beta) = p_max solved for beta >= beta0, pitch
      integral beta - beta0;
    * minimum speed: omega = omega_min where the curve asks for less.

    Returns the state vector (in ``state_names`` order; with ``as_dict`` a dict of every
    turbine-side state value by state name) and a dict of operating-point quantities
    (omega, beta, P_g, c_p, lam, branch).
    """
    if not math.isfinite(v) or v <= 0:
        raise ParameterError(f"equilibrium: wind speed must be positive, got {v!r} m/s")
    sp = np.array([params[k] for k in SPEED_KEYS])
    w_min, w_max = params["speed_omega_min"], params["speed_omega_max"]
    beta0 = params["pitch_beta0"]
    b_min, b_max = params["pitch_beta_min"], params["pitch_beta_max"]
    beta_part = min(max(beta0, b_min), b_max)
    p_max = params["speed_p_max"]
    p_aux = 0.0
    if regulator in ("f-reg", "c-reg") and abs(f - 1.0) > 1e-12:
        raise ParameterError("equilibrium with a regulator needs nominal frequency f = 1 pu")

    def h(omega):
        return omega - _omega_ref(_p_aero(v, omega, beta_part, params), sp)

    beta = beta_part
    dw = 0.0  # steady speed deviation (non-zero in full load with a leaking pitch integral)
    x_pitch = 0.0
    if h(w_max) <= 1e-12 and _p_aero(v, w_max, beta_part, params) > p_max:
        # full load: the pitch holds p_max; with a leaking pitch integral the speed settles
        # at omega_max + dw where ki dw = x_int / t_leak and beta = beta0 + x_int + kp dw
        kp, ki, t_leak = params["pitch_kp"], params["pitch_ki"], params["pitch_t_leak"]
        gain = kp + ki * t_leak if t_leak > 0 else None

        def g(b):
            d = (b - beta0) / gain if gain else 0.0
            return _p_aero(v, w_max + d, b, params) - p_max

        if g(b_max) > 0:
            raise ParameterError(f"equilibrium: wind {v} m/s too strong: even beta_max = "
                                 f"{b_max} deg leaves more than p_max")
        beta = brentq(g, beta_part, b_max, xtol=1e-13)
        dw = (beta - beta0) / gain if gain else 0.0
        x_pitch = ki * t_leak * dw if gain else beta - beta0
        omega = w_max + dw
        branch = "full load"
    elif h(w_max) <= 1e-12:
        omega, branch = w_max, "speed limit"
    elif h(w_min) >= -1e-12:
        omega, branch = w_min, "minimum speed"
    else:
        omega = brentq(h, w_min, w_max, xtol=1e-13)
        branch = "partial load"
    p_g = _p_aero(v, omega, beta, params)
    if p_g <= 0:
        raise ParameterError(f"equilibrium: no power at {v} m/s (below cut-in)")
    loss = params["conv_p_loss"]
    p_conv = p_g + loss  # converter state: P_g before losses; p_ref = p_conv
    # speed controller: in full load the power order sits above p_max by the amount that
    # balances the torque integrator's input (back-calculation anti-windup)
    p_f = p_conv + params["speed_ki"] * dw * params["speed_t_aw"] * omega
    values = {
        "rotor_omega": omega,
        "conv_P_g": p_conv,
        "speed_x_int": (p_f - p_aux) / omega - params["speed_kp"] * dw,
        "speed_p_f": p_f,
        "pitch_x_int": x_pitch,
        "pitch_beta_f": beta if branch == "full load" else beta0,
        "freg_f_m": f,
        "creg_f_m": f,
        "pset_x_w": p_g,
        "pset_d_f": 0.0,
        "pset_P_set": p_g,
    }
    lam = params["aero_tip_speed"] * omega / v
    op = {"v": v, "omega": omega, "beta": beta, "P_g": p_g, "lam": lam,
          "c_p": cp_eval(lam, beta, np.asarray(params["aero_cp"])), "branch": branch}
    if as_dict:
        return values, op
    names = state_names or list(values)
    return np.array([values[n] for n in names]), op


__all__ += ["regulator_blocks", "turbine_blocks", "TURBINE_OUTPUTS"]
