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
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import control as ct
import numpy as np
from scipy.optimize import brentq

from ..core.names import REGULATORS
from ..core.params import (
    ConverterParams,
    ParameterError,
    PitchParams,
    RegulatorParams,
    RocofParams,
    SetPointParams,
    SpeedParams,
    TurbineDatasheet,
    TurbineParams,
    check_params,
)
from ..core.signals import unit as signal_unit
from ..engine.fused import FusedSystem, fused_nlsys
from ..engine.layout import AssemblyError, Layout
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
from .blocks.freq import rocof_meter
from .blocks.speed import SPEED_KEYS, reference_speed
from .blocks.user import INJECTIONS, RegulatorError, UserRegulator, load_factory, user_regulator
from .blocks.user import PREFIX as USER_PREFIX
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
    "turbine_file",
    "shipped_turbines",
    "optimum_speed_curve",
    "turbine_monitors",
    "resolve_regulator",
    "regulator_label",
    "RegulatorError",
    "UserRegulator",
]



def resolve_regulator(regulator) -> str | UserRegulator:
    """The regulator a ``regulator=`` argument names.

    Parameters
    ----------
    regulator : str, control.InputOutputSystem or UserRegulator
        One of :data:`REGULATORS`, a python-control system (``StateSpace``,
        ``TransferFunction``, ``NonlinearIOSystem``), a :class:`UserRegulator`, or
        ``"module:factory"`` naming an importable factory that returns one.

    Returns
    -------
    str or UserRegulator
        The name of a built-in regulator, or the user's regulator block.

    Raises
    ------
    ParameterError
        For an unknown name; :class:`RegulatorError` for a system that cannot be plugged
        in.
    """
    if isinstance(regulator, str):
        if regulator in REGULATORS:
            return regulator
        if ":" in regulator:
            return load_factory(regulator)
        raise ParameterError(f"unknown regulator {regulator!r}; choose one of {REGULATORS}, "
                             "a python-control system or 'module:factory'")
    return user_regulator(regulator)


def regulator_label(regulator) -> str:
    """The regulator's name in system names and results tables.

    Parameters
    ----------
    regulator : str or UserRegulator
        A resolved regulator (:func:`resolve_regulator`).

    Returns
    -------
    str
        The name, or the user's regulator's label.
    """
    return regulator.label if isinstance(regulator, UserRegulator) else str(regulator)


def _reads(regulator, signal: str) -> bool:
    if isinstance(regulator, UserRegulator):
        return signal in regulator.inputs
    return {"f": regulator in ("f-reg", "c-reg"),
            "P_set": regulator in ("p-reg", "c-reg")}.get(signal, False)


@dataclass(frozen=True)
class Monitor:
    """A model failure to watch for: ``state`` falling below / rising above ``threshold``.

    Parameters
    ----------
    state : str
        What is watched: an assembly state (e.g. ``"rotor_omega"``) or an external input
        (``"v"``).
    threshold : float or str
        The threshold in the watched quantity's unit, or the key of the parameter that
        holds it.
    direction : int
        -1: report when the state falls below the threshold, +1: when it rises above.
    kind : str
        The failure's status in results (``"stall"``, ``"frequency collapse"``, ...).
    message : str
        What it means, for the event's message.
    """

    state: str
    threshold: float
    direction: int  # -1: report when the state falls below, +1: when it rises above
    kind: str  # "stall", "frequency collapse", ...
    message: str


@dataclass
class Assembly:
    """A closed loop made of wtcontrol blocks, connected by signal name.

    Made by the builders (:func:`build_turbine`,
    :func:`~wtcontrol.models.island.build_island`,
    :func:`~wtcontrol.models.blackstart.build_black_start`).  On creation the blocks'
    parameters are merged into ``params`` (each key owned by one block) and the signal
    layout is built.

    Parameters
    ----------
    name : str
        The system's name.
    blocks : list of control.NonlinearIOSystem
        The blocks.
    inputs : list of str
        The external inputs (signal names), in order.
    outputs : list of str
        The signals reported as outputs.
    equilibrium : callable
        ``equilibrium(u0, params) -> (x0, op)``: the state at the inputs ``u0`` and the
        operating point's values by name.
    meta : dict of str to Any, optional
        What the builder records (configuration, regulator, case, hooks).
    monitors : list of Monitor, optional
        The model failures watched during a simulation.

    Raises
    ------
    AssemblyError
        If two blocks define the same parameter or an output is produced by no block.
    """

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
        return self._interconnect(self.outputs, self.name)

    @cached_property
    def signal_outputs(self) -> list[str]:
        """Every signal a block produces, in layout order (the external inputs excluded)."""
        n_in = len(self.inputs)
        return [n for n in self.layout.signal_names[n_in:]]

    @cached_property
    def ios_all(self) -> ct.InterconnectedSystem:
        """The python-control interconnected system with every block output as an output:
        the reference path reports python-control's own evaluation of each signal."""
        return self._interconnect(self.signal_outputs, f"{self.name}_all")

    @cached_property
    def fused_nlsys_all(self) -> ct.NonlinearIOSystem:
        """The fused ``nlsys`` with every block output as an output (for the fused path)."""
        return fused_nlsys(self.layout, self.ios_all, self.params,
                           compiled=self.fast if self.layout.compilable else None,
                           name=f"{self.name}_fused_all")

    def _interconnect(self, outputs: list[str], name: str) -> ct.InterconnectedSystem:
        # check_unused=False: unused signals are checked here, as an error, not a warning
        sys = ct.interconnect(self.blocks, inputs=self.inputs, outputs=outputs, name=name,
                              check_unused=False)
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
        """The compiled fused right-hand side (numba); an :class:`AssemblyError` saying why
        if a block runs plain Python (a user's nlsys regulator)."""
        if self.fast_note:
            raise AssemblyError(f"{self.name}: {self.fast_note}")
        return FusedSystem(self.layout)

    @property
    def fast_note(self) -> str | None:
        """None if the compiled fast path exists, else one line saying why not."""
        if self.layout.compilable:
            return None
        reg = self.meta.get("user_regulator")
        if reg is not None and not reg.compiled:
            return reg.fast_path_note()
        return (f"block(s) {self.layout.python_blocks} run plain Python functions: no "
                "compiled fast path")

    @cached_property
    def fused_nlsys(self) -> ct.NonlinearIOSystem:
        """One ``control.nlsys`` with the same states, inputs, outputs and params as ``ios``."""
        return fused_nlsys(self.layout, self.ios, self.params,
                           compiled=self.fast if self.layout.compilable else None)

    # -- evaluation on either form (compiled, or plain Python for a user's nlsys) ----------
    def eval_outputs(self, x, u, p, w) -> None:
        """Fill the work array ``w`` with every signal, compiled where possible.

        Parameters
        ----------
        x : array_like
            The state, in the order of :attr:`state_names`.
        u : array_like
            The external inputs, in the order of ``inputs``.
        p : numpy.ndarray
            The packed parameters (``layout.pack_params``).
        w : numpy.ndarray
            Output buffer: every signal, in layout order (:meth:`signal_index`), written in
            place.
        """
        x, u = np.asarray(x, float), np.asarray(u, float)
        if self.layout.compilable:
            self.fast.outputs(x, u, p, w)
        else:
            self.layout.outputs_into(x, u, p, w)

    def eval_rhs(self, x, u, p, w, dx) -> None:
        """The state derivative dx/dt, compiled where possible.

        Parameters
        ----------
        x : array_like
            The state, in the order of :attr:`state_names`.
        u : array_like
            The external inputs, in the order of ``inputs``.
        p : numpy.ndarray
            The packed parameters (``layout.pack_params``).
        w : numpy.ndarray
            Work array of every signal, overwritten.
        dx : numpy.ndarray
            Output buffer: the derivative, written in place.
        """
        # the compiled rhs takes contiguous arrays only (FusedSystem.rhs is rhs_c)
        x, u = np.ascontiguousarray(x, float), np.ascontiguousarray(u, float)
        if self.layout.compilable:
            self.fast.rhs(x, u, p, w, dx)
        else:
            self.layout.rhs_into(x, u, p, w, dx)

    def outputs_grid(self, T, X, tu, U, p, sig_idx, out=None) -> np.ndarray:
        """Some signals at every time of a solution, the inputs interpolated linearly.

        Parameters
        ----------
        T : numpy.ndarray
            The times [s].
        X : numpy.ndarray
            The states, one column per time.
        tu : numpy.ndarray
            The input grid's times [s] (:func:`~wtcontrol.simulation.prepare_inputs`).
        U : numpy.ndarray
            The inputs on ``tu``, one row per input.
        p : numpy.ndarray
            The packed parameters.
        sig_idx : numpy.ndarray
            The signals' indices (:meth:`signal_index`).
        out : numpy.ndarray or None, optional
            An array of shape (signals, times) to fill; None: a new one.

        Returns
        -------
        numpy.ndarray
            One row per signal, one column per time (``out`` if given).
        """
        w = np.zeros(self.layout.nw)
        if self.layout.compilable:
            args = (T, np.ascontiguousarray(X), tu, U, p, w, sig_idx)
            return self.fast.outputs_grid(*args) if out is None else \
                self.fast.outputs_grid(*args, out)
        Y = np.empty((len(sig_idx), len(T))) if out is None else out
        u = np.empty(U.shape[0])
        for k, t in enumerate(T):
            for i in range(U.shape[0]):
                u[i] = np.interp(t, tu, U[i])
            self.layout.outputs_into(np.asarray(X[:, k], float), u, p, w)
            Y[:, k] = w[sig_idx]
        return Y

    def start(self, u0: dict[str, float], params: dict[str, Any],
              given: dict[str, Any] | None = None):
        """The equilibrium at the inputs ``u0`` and the parameters to run from it.

        With a user's regulator its references ``user_ref_<signal>`` are set to the
        signals' values at the equilibrium (the regulator acts on deviations from the
        operating point at t = 0); giving one in ``given`` is an error.

        Parameters
        ----------
        u0 : dict of str to float
            The inputs at t = 0, by name.
        params : dict of str to Any
            The merged parameters (:meth:`check_params`).
        given : dict of str to Any, optional
            The parameters the caller set.

        Returns
        -------
        x0 : numpy.ndarray
            The equilibrium state.
        op : dict of str to Any
            The operating point's values by name (and ``regulator_refs``).
        params : dict of str to Any
            The parameters with the regulator's references set.

        Raises
        ------
        RegulatorError
            If ``given`` sets a regulator reference.
        """
        reg = self.meta.get("user_regulator")
        x0, op = self.equilibrium(u0, params)
        if reg is None:
            return x0, op, params
        bad = sorted(set(given or {}) & set(reg.ref_keys))
        if bad:
            raise RegulatorError(f"{self.name}: {bad} are set from the operating point at "
                                 "t = 0 (the regulator acts on deviations); do not give them")
        prm = self.bind_refs(x0, u0, params)
        op = {**op, "regulator_refs": {k: prm[k] for k in reg.ref_keys}}
        return x0, op, prm

    def bind_refs(self, x0, u0: dict[str, float], params: dict[str, Any],
                  given: dict[str, Any] | None = None) -> dict[str, Any]:
        """Set a user's regulator's references to the signals' values at a state.

        Parameters
        ----------
        x0 : array_like
            The state.
        u0 : dict of str to float
            The inputs, by name.
        params : dict of str to Any
            The merged parameters.
        given : dict of str to Any, optional
            Parameters whose references are kept as they are (a run from a given state may
            carry the references of the point it left).

        Returns
        -------
        dict of str to Any
            ``params`` with ``user_ref_<signal>`` set; ``params`` itself without a user's
            regulator.

        Raises
        ------
        RegulatorError
            If the references do not settle (a signal that depends on the regulator's
            output).
        """
        reg = self.meta.get("user_regulator")
        if reg is None:
            return params
        keys = [k for k in reg.ref_keys if k not in (given or {})]
        prm = dict(params)
        u = np.array([float(u0[n]) for n in self.inputs])
        w = np.zeros(self.layout.nw)
        idx = {k: self.layout.sig_index[n] for k, n in zip(reg.ref_keys, reg.inputs,
                                                           strict=True)}
        for _ in range(5):  # a signal may depend on the regulator's output (P_ref)
            self.eval_outputs(x0, u, self.layout.pack_params(prm), w)
            new = {k: float(w[idx[k]]) for k in keys}
            done = all(abs(new[k] - prm[k]) <= 1e-12 * max(1.0, abs(new[k])) for k in keys)
            prm.update(new)
            if done:
                return prm
        raise RegulatorError(f"{self.name}: the operating point of the regulator's inputs "
                             f"{list(reg.inputs)} does not settle")

    @property
    def state_names(self) -> list[str]:
        """The state names in the order of the state vector (``<block>_<state>``)."""
        return self.layout.state_names

    def check_params(self, params: dict[str, Any] | None) -> dict[str, Any]:
        """The blocks' parameters with the overrides; unknown keys are an error.

        Parameters
        ----------
        params : dict of str to Any or None
            Overrides by key (python-control would ignore unknown ones silently).

        Returns
        -------
        dict of str to Any
            Every parameter of the system, with a user regulator's factory matrices
            rebuilt for its arguments.

        Raises
        ------
        ParameterError
            For an unknown key (naming the closest known keys) or an override the builder
            rejects.
        """
        params = dict(params or {})
        check_params(params, self.params, self.name)
        hook = self.meta.get("check_overrides")
        if hook is not None:
            hook(params)
        out = dict(self.params)
        out.update(params)
        reg = self.meta.get("user_regulator")
        if reg is not None:  # a factory's arguments (user_k ...) rebuild its matrices
            out = reg.expand(out)
        return out

    def signal_index(self, name: str) -> int:
        """The index of a signal in the work array.

        Parameters
        ----------
        name : str
            The signal's name.

        Returns
        -------
        int
            Its index in the layout's signal vector.

        Raises
        ------
        KeyError
            Naming the signals, if there is no such signal.
        """
        try:
            return self.layout.sig_index[name]
        except KeyError:
            raise KeyError(f"{self.name}: no signal {name!r}; signals: "
                           f"{sorted(n for n in self.layout.signal_names if n)}") from None

    def state_index(self, name: str) -> int:
        """The index of a state in the state vector.

        Parameters
        ----------
        name : str
            The state's name (``<block>_<state>``).

        Returns
        -------
        int
            Its index.

        Raises
        ------
        KeyError
            Naming the states, if there is no such state.
        """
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
    """Everything that defines one turbine or aggregated farm: data, c_p surface, controllers.

    Each field is a frozen parameter set whose values carry unit, source and allowed range
    (:doc:`/parameters`); the defaults are the thesis's turbine and controllers (Ch. 3, 5)
    with the values it leaves open chosen and sourced.

    Parameters
    ----------
    turbine : TurbineParams
        Rating, rated and cut-in wind, tip-speed limit, inertia (Sec. 3.2, 3.3, 5.1).
    surface : CpSurface
        The power-coefficient surface c_p(lambda, beta) (default: the analytic fit, see
        :func:`wtcontrol.analytic_surface`).
    speed : SpeedParams
        Speed controller of Fig. 3.3 with the modified speed curve of Sec. 5.1.
    pitch : PitchParams
        Pitch controller of Fig. 3.6 (offset beta0, limits, integrator limits).
    converter : ConverterParams
        Generator and full converter (Sec. 3.5).
    regulator : RegulatorParams
        Gains of f-reg, P-reg and c-reg (Ch. 4).
    setpoint : SetPointParams
        Variable power set point of Fig. 4.5.
    farm : bool
        True: the turbine aggregated to the farm (Sec. 3.3, 6.2); False: one turbine.
    rocof : RocofParams
        The rate-of-change-of-frequency measurement offered to a user's regulator.
    datasheet : TurbineDatasheet or None
        The datasheet the per-unit data were derived from, if the turbine was read from one.

    See Also
    --------
    load_turbine_toml : Read a configuration from a TOML file.

    Examples
    --------
    >>> import wtcontrol as wt
    >>> cfg = wt.TurbineConfig()
    >>> cfg.farm, cfg.turbine.s_base_MVA, cfg.pitch.beta0
    (True, 3.075, -1.0)
    >>> round(cfg.turbine.radius, 2)  # rotor radius of one turbine [m], from eq. 2.4
    46.63
    """

    turbine: TurbineParams = field(default_factory=TurbineParams)
    surface: CpSurface = field(default_factory=analytic_surface)
    speed: SpeedParams = field(default_factory=SpeedParams)
    pitch: PitchParams = field(default_factory=PitchParams)
    converter: ConverterParams = field(default_factory=ConverterParams)
    regulator: RegulatorParams = field(default_factory=RegulatorParams)
    setpoint: SetPointParams = field(default_factory=SetPointParams)
    farm: bool = True
    rocof: RocofParams = field(default_factory=RocofParams)
    #: the datasheet the per-unit data were derived from, if any
    datasheet: TurbineDatasheet | None = None

    @classmethod
    def from_toml(cls, path) -> TurbineConfig:
        """Read a turbine or farm description from a TOML file.

        Parameters
        ----------
        path : str or path-like
            The TOML file, or the name of a shipped turbine; see :func:`load_turbine_toml`.

        Returns
        -------
        TurbineConfig
            The configuration the file describes.
        """
        return load_turbine_toml(path)

    def with_pitch_offset(self, beta0: float) -> TurbineConfig:
        """The same turbine deloaded by a pitch offset (Sec. 6.3).

        Parameters
        ----------
        beta0 : float
            Pitch offset [deg] of the pitch controller (Fig. 3.6; 3.3 and 6.0 in the thesis).

        Returns
        -------
        TurbineConfig
            A copy with ``pitch.beta0`` replaced (checked against its range).
        """
        return _replace(self, pitch=self.pitch.replace(beta0=beta0))


_TOML_SECTIONS = {
    "turbine": TurbineParams,
    "speed": SpeedParams,
    "pitch": PitchParams,
    "converter": ConverterParams,
    "regulator": RegulatorParams,
    "setpoint": SetPointParams,
    "rocof": RocofParams,
}


#: keys of a [turbine] table that only the datasheet description has
DATASHEET_KEYS = ("rated_power", "rated_rotor_speed", "rated_rotor_speed_rpm", "rotor_radius",
                  "v_min", "v_max", "rotor_inertia", "generator_inertia", "gearbox_ratio",
                  "max_pitch_rate", "min_rotor_speed", "min_rotor_speed_rpm")


def turbine_config_from_mapping(data: dict[str, Any], where: str = "<mapping>",
                                base_dir=None) -> TurbineConfig:
    """Build a :class:`TurbineConfig` from a parsed TOML mapping; unknown keys are errors.

    Parameters
    ----------
    data : dict of str to Any
        The turbine file's tables (layout in :func:`load_turbine_toml`).
    where : str, optional
        Where the mapping comes from, for the error messages.
    base_dir : pathlib.Path, optional
        The folder a c_p table's file name is resolved against.

    Returns
    -------
    TurbineConfig
        The configuration.

    Raises
    ------
    ParameterError
        For an unknown key or section, a section that is not a table, an unknown speed
        curve, a pitch rate given twice, or a value of the wrong type or out of range; the
        message names ``where``.
    """
    allowed = set(_TOML_SECTIONS) | {"aero", "farm", "name", "description"}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ParameterError(f"{where}: unknown key(s)/section(s) {unknown}; allowed: "
                             f"{sorted(allowed)}")
    tables: dict[str, dict[str, Any]] = {}
    for sec in _TOML_SECTIONS:
        table = data.get(sec, {})
        if not isinstance(table, dict):
            raise ParameterError(f"{where}: [{sec}] must be a table")
        tables[sec] = dict(table)
    surface = _surface_from_mapping(data.get("aero", {}), where, base_dir)
    datasheet = None
    if set(tables["turbine"]) & set(DATASHEET_KEYS):
        datasheet = TurbineDatasheet.from_mapping(tables["turbine"], where=f"{where} [turbine]")
    kw: dict[str, Any] = {}
    # the pitch before the speed controller: the optimum curve is taken at its offset
    order = ["turbine", "pitch", *[k for k in _TOML_SECTIONS if k not in ("turbine", "pitch")]]
    for sec in order:
        cls_ = _TOML_SECTIONS[sec]
        table = tables[sec]
        if sec == "turbine" and datasheet is not None:
            kw[sec] = datasheet.turbine_params()
            continue
        if sec == "speed":
            curve = table.pop("curve", "modified" if datasheet is None else "optimum")
            if curve not in ("modified", "default", "optimum"):
                raise ParameterError(f"{where} [speed]: curve = {curve!r}; allowed 'modified' "
                                     "(Sec. 5.1), 'default' (Sec. 3.6.1) or 'optimum' (from "
                                     "the c_p surface)")
            if curve == "default":
                table = {**{"k1": 1 / 12, "k2": 1 / 12**3, "v1": 6.0, "v2": 9.0, "v3": 12.0},
                         **table}
            table = _datasheet_speed(datasheet, kw, surface, table, curve, where)
        if sec == "pitch" and datasheet is not None and datasheet.max_pitch_rate > 0:
            if "rate_max" in table:
                raise ParameterError(f"{where}: [pitch] rate_max and [turbine] max_pitch_rate "
                                     "both given; give one")
            table["rate_max"] = math.degrees(datasheet.max_pitch_rate)
        kw[sec] = cls_.from_mapping(table, where=f"{where} [{sec}]")
    farm = data.get("farm", True)
    if not isinstance(farm, bool):
        raise ParameterError(f"{where}: farm must be true or false, got {farm!r}")
    return TurbineConfig(turbine=kw["turbine"], surface=surface, speed=kw["speed"],
                         pitch=kw["pitch"], converter=kw["converter"],
                         regulator=kw["regulator"], setpoint=kw["setpoint"], farm=farm,
                         rocof=kw["rocof"], datasheet=datasheet)


def _surface_from_mapping(aero, where: str, base_dir) -> CpSurface:
    from pathlib import Path

    from .aero import read_cp_ct_cq

    if not isinstance(aero, dict):
        raise ParameterError(f"{where}: [aero] must be a table")
    aero = dict(aero)
    table_path = aero.pop("table", None)
    model = aero.pop("model", "table" if table_path else "analytic")
    if model == "analytic":
        if table_path:
            raise ParameterError(f"{where} [aero]: 'table' given with model = 'analytic'")
        try:
            return analytic_surface(**aero)
        except KeyError as exc:
            raise ParameterError(f"{where} [aero]: {exc.args[0]}") from None
    if model == "table":
        if not table_path:
            raise ParameterError(f"{where} [aero]: model = 'table' needs table = 'file'")
        if aero:
            raise ParameterError(f"{where} [aero]: unknown key(s) {sorted(aero)} with a table")
        p = Path(table_path)
        if base_dir is not None and not p.is_absolute():
            p = Path(base_dir) / p
        return read_cp_ct_cq(p)
    raise ParameterError(f"{where} [aero]: model = {model!r}; allowed 'analytic', 'table'")


#: chosen: where the optimum reaches rated power before rated speed (IEA-15), the speed
#: curve reaches omega_max at this fraction of the power limit p_max (a region 2.5, as
#: ROSCO's TSR_operational 9.0 > the table's lambda_opt 8.7 for the IEA-15 does), so that
#: above rated wind the pitch holds rated speed and the power order its limit
RATED_SPEED_AT = 0.95


def optimum_speed_curve(tp: TurbineParams, surface: CpSurface, beta: float,
                        omega_min: float, omega_max: float = 1.0,
                        p_max: float = 1.0) -> dict[str, float]:
    """The speed curve that tracks the c_p surface's optimum (eqs. 3.7, 3.9, 3.10).

    With (c_p,max, lambda_opt) of ``surface`` at pitch ``beta`` [deg], optimal operation
    is omega = K1 v and P = K2 v^3 with K1 = lambda_opt / (omega_n R) [1/(m/s)] and
    K2 = c_p,max 0.5 rho A / S_n [1/(m/s)^3]; the quadratic of eq. 3.4 is fitted (eq. 3.10)
    at the wind speeds where it reaches ``omega_min``, ``omega_max`` and midway, so that
    it is exact at both ends of the range in which the speed curve acts.

    If that optimum would reach ``p_max`` before ``omega_max`` (K2 / K1^3 > p_max omega_max^3,
    the IEA-15 with its table), the speed at full power would stay below rated.  K1 is then
    raised so that the curve reaches ``omega_max`` at :data:`RATED_SPEED_AT` x ``p_max``:
    the turbine runs at a tip-speed ratio a few per cent above lambda_opt (c_p within
    ~1 % of c_p,max on a flat optimum), and rated power comes at rated speed.

    Parameters
    ----------
    tp : TurbineParams
        The turbine.
    surface : CpSurface
        Its c_p surface.
    beta : float
        The pitch angle of partial load [deg].
    omega_min : float
        The speed curve's lower limit [pu].
    omega_max : float, optional
        Its upper limit [pu].
    p_max : float, optional
        The power order's limit [pu].

    Returns
    -------
    dict of str to float
        The fields ``k1`` [1/(m/s)], ``k2`` [1/(m/s)^3], ``v1``, ``v2``, ``v3`` [m/s] of
        :class:`~wtcontrol.core.params.SpeedParams`.
    """
    cp_max, lam_opt = surface.maximum(beta)
    tip = tp.omega_n * tp.radius
    k1 = lam_opt / tip
    k2 = cp_max * tp.k_power()
    if k2 / k1**3 > p_max * omega_max**3:
        k1 = omega_max * (k2 / (RATED_SPEED_AT * p_max)) ** (1.0 / 3.0)
    v1, v3 = omega_min / k1, omega_max / k1
    return {"k1": k1, "k2": k2, "v1": v1, "v2": 0.5 * (v1 + v3), "v3": v3}


def _datasheet_speed(ds, kw, surface, table, curve, where) -> dict[str, Any]:
    """The [speed] table of a datasheet turbine: omega_min from min_rotor_speed, p_max
    1 pu (rated electrical power at the mechanical base), the curve from the optimum of
    the c_p surface unless the file gives K1, K2 and the three speeds."""
    table = dict(table)
    if ds is not None and ds.min_rotor_speed > 0:
        if "omega_min" in table:
            raise ParameterError(f"{where}: [speed] omega_min and [turbine] min_rotor_speed "
                                 "both given; give one")
        table["omega_min"] = ds.min_rotor_speed / ds.rated_rotor_speed
    if ds is not None:
        table.setdefault("p_max", 1.0)
    if curve != "optimum":
        return table
    curve_keys = ("k1", "k2", "v1", "v2", "v3")
    given = [k for k in curve_keys if k in table]
    if given:
        raise ParameterError(f"{where} [speed]: {given} given with the curve from the c_p "
                             "optimum; set curve = 'modified' to give K1, K2, v1-v3 yourself")
    pitch = kw["pitch"]
    beta = min(max(pitch.beta0, pitch.beta_min), pitch.beta_max)
    sp_default = SpeedParams()
    w_min = table.get("omega_min", sp_default.omega_min)
    w_max = table.get("omega_max", sp_default.omega_max)
    p_max = table.get("p_max", sp_default.p_max)
    return {**table, **optimum_speed_curve(kw["turbine"], surface, beta, w_min, w_max, p_max)}


def load_turbine_toml(path) -> TurbineConfig:
    """Read a turbine or farm description from a TOML file.

    Layout (every section optional; unknown keys are errors naming key and file)::

        farm = true                       # aggregated farm (Sec. 3.3) or one turbine
        [turbine]  s_base_MVA = 3.075 ... # TurbineParams fields (per-unit description), or
        [turbine]  rated_power = 15e6 ... # the datasheet (TurbineDatasheet; not both)
        [aero]     model = "analytic"     # or: table = "Cp_Ct_Cq.IEA15MW.txt"
        [speed]    curve = "modified"     # or "default", "optimum" (a datasheet's default)
        [pitch]    beta0 = 3.3 ...        # PitchParams fields
        [converter] [regulator] [setpoint]

    A relative ``table`` path is taken relative to the TOML file.  ``path`` may be the
    name of a shipped turbine (:func:`shipped_turbines`: ``"IEA-15-240-RWT"``).

    A datasheet ``[turbine]`` (:class:`~wtcontrol.core.params.TurbineDatasheet`: ROSCO's
    ``rated_power`` [W], ``rated_rotor_speed`` [rad/s] or ``rated_rotor_speed_rpm``,
    ``v_rated``, ``v_min``, ``v_max`` [m/s], ``rotor_inertia`` [kg m^2],
    ``max_pitch_rate`` [rad/s], plus ``rotor_radius`` [m], ``gearbox_ratio``,
    ``generator_efficiency``, ...) derives the per-unit bases; its ``max_pitch_rate`` sets
    ``[pitch] rate_max`` and ``min_rotor_speed`` ``[speed] omega_min``, the power order is
    limited to 1 pu (rated electrical power) and the speed curve follows the c_p surface's
    optimum (:func:`optimum_speed_curve`) unless ``[speed] curve`` says otherwise.

    Parameters
    ----------
    path : str or path-like
        The TOML file, or the name of a shipped turbine (``"IEA-15-240-RWT"``).

    Returns
    -------
    TurbineConfig
        The turbine, its c_p surface and its controllers.

    Raises
    ------
    ParameterError
        If the file is missing or not valid TOML, has an unknown section or key, mixes the
        per-unit and the datasheet description, or gives a value outside its range; the
        message names the file and the key.
    CpTableError
        If the ``[aero] table`` file cannot be read.

    Examples
    --------
    >>> import wtcontrol as wt
    >>> cfg = wt.load_turbine_toml("IEA-15-240-RWT")
    >>> cfg.farm, round(cfg.datasheet.rotor_radius, 1)
    (False, 121.0)
    """
    from ..core.params import read_toml

    p = turbine_file(path)
    return turbine_config_from_mapping(read_toml(p), where=str(p), base_dir=p.parent)


def shipped_turbines() -> list[str]:
    """Names of the turbine files shipped with wtcontrol (``wtcontrol/data/turbines``).

    Returns
    -------
    list of str
        The file names without ``.toml``, sorted (e.g. ``"IEA-15-240-RWT"``).
    """
    from pathlib import Path

    return sorted(p.stem for p in (Path(__file__).parent.parent / "data" / "turbines").glob("*.toml"))


def turbine_file(path):
    """The turbine TOML file ``path``, or the shipped one of that name.

    Parameters
    ----------
    path : str or pathlib.Path
        A file, or the name of a shipped turbine (``"IEA-15-240-RWT"``, see
        :func:`shipped_turbines`): a bare name without suffix that names no file.

    Returns
    -------
    pathlib.Path
        The file (not checked to exist).
    """
    from pathlib import Path

    p = Path(path)
    if not p.exists() and p.suffix == "" and p.name == str(path) and str(path) in shipped_turbines():
        return Path(__file__).parent.parent / "data" / "turbines" / f"{path}.toml"
    return p


def _replace(obj, **kw):
    from dataclasses import replace

    return replace(obj, **kw)


def regulator_blocks(regulator, cfg: TurbineConfig) -> list:
    """The regulator blocks of a turbine, with the measurements the regulator reads.

    Parameters
    ----------
    regulator : str or UserRegulator
        One of :data:`REGULATORS` or a user's regulator.
    cfg : TurbineConfig
        The turbine, for the regulator's, set point's and RoCoF meter's parameters.

    Returns
    -------
    list of control.NonlinearIOSystem
        MPPT: the zero regulator; f-reg: f-reg; P-reg and c-reg: the regulator and the
        variable set point of Fig. 4.5; a user's regulator: its block, after the RoCoF
        meter if it reads ``dfdt`` and the set point if it reads ``P_set``.

    Raises
    ------
    ParameterError
        For an unknown regulator name.
    """
    if isinstance(regulator, UserRegulator):
        extra = []
        if "dfdt" in regulator.inputs:
            extra.append(rocof_meter(cfg.rocof))
        if "P_set" in regulator.inputs:
            extra.append(set_point(cfg.setpoint))
        return [*extra, regulator.block]
    if regulator == "mppt":
        return [no_regulator()]
    if regulator == "f-reg":
        return [f_regulator(cfg.regulator)]
    if regulator == "p-reg":
        return [p_regulator(cfg.regulator), set_point(cfg.setpoint)]
    if regulator == "c-reg":
        return [c_regulator(cfg.regulator), set_point(cfg.setpoint)]
    raise ParameterError(f"unknown regulator {regulator!r}; choose one of {REGULATORS}")


def turbine_blocks(cfg: TurbineConfig, regulator) -> list:
    """The turbine's blocks in a fixed order (states follow this order).

    Parameters
    ----------
    cfg : TurbineConfig
        The turbine.
    regulator : str, control.InputOutputSystem or UserRegulator
        The regulator (:func:`resolve_regulator`).

    Returns
    -------
    list of control.NonlinearIOSystem
        Aerodynamics, rotor, converter, speed controller, pitch controller, then the
        regulator's blocks (:func:`regulator_blocks`).
    """
    regulator = resolve_regulator(regulator)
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


def plug_check(name: str, blocks: list, inputs: list[str], regulator) -> None:
    """Check a user's regulator against the blocks it is plugged into: every input it reads
    is produced by a block or is an external input, and none that it passes straight
    through (D != 0) depends algebraically on its own outputs.  Errors name the signal."""
    if not isinstance(regulator, UserRegulator):
        return
    from ..engine.spec import spec_of

    specs = [spec_of(b) for b in blocks]
    produced = set(inputs) | {o for s in specs for o in s.outputs}
    for sig in regulator.inputs:
        if sig not in produced:
            raise RegulatorError(
                f"{name}: regulator {regulator.label!r} reads {sig!r} "
                f"[{signal_unit(sig)}], which this system does not have; available: "
                f"{sorted(produced - set(INJECTIONS))}")
    # signals that depend on P_aux / beta_aux without a state in between
    reach = {n: n for n in INJECTIONS}
    changed = True
    while changed:
        changed = False
        for s in specs:
            if s.name == USER_PREFIX or not s.feedthrough:
                continue
            src = next((i for i in s.inputs if i in reach), None)
            if src is None:
                continue
            for o in s.outputs:
                if o not in reach:
                    reach[o] = f"{reach[src]} -> {s.name} -> {o}"
                    changed = True
    user_spec = spec_of(regulator.block)
    for sig in regulator.inputs:
        if sig in reach and sig not in INJECTIONS and user_spec.feedthrough:
            why = ("passes it straight through (D != 0)" if regulator.feedthrough[sig]
                   else "has direct feedthrough (D != 0) from other inputs, and blocks are "
                        "ordered as a whole")
            raise RegulatorError(
                f"{name}: algebraic loop through {sig!r}: the regulator's output drives it "
                f"without a state in between ({reach[sig]}) and the regulator {why}; read a "
                "signal behind a state, or make the regulator strictly proper")


def _external_inputs(base: list[str], regulator, optional: tuple[str, ...]) -> list[str]:
    """``base`` plus each signal of ``optional`` that the regulator (or its measurement
    blocks) reads and that no block of the assembly produces."""
    need = set()
    if _reads(regulator, "f") or _reads(regulator, "dfdt"):
        need.add("f")
    if isinstance(regulator, UserRegulator):
        need |= set(regulator.inputs) & set(optional)
    return list(base) + [n for n in optional if n in need and n not in base]


def _extra_outputs(blocks: list) -> list[str]:
    from ..engine.spec import spec_of

    made = {o for b in blocks for o in spec_of(b).outputs}
    return [n for n in ("P_set", "dfdt") if n in made]


def build_turbine(cfg: TurbineConfig | None = None, regulator="mppt") -> Assembly:
    """The closed turbine loop of Figs. 3.1, 3.3, 3.6 with a wind-speed input.

    Parameters
    ----------
    cfg : TurbineConfig, optional
        Turbine data, c_p surface and controller parameters (defaults: the thesis's).
    regulator : {"mppt", "f-reg", "p-reg", "c-reg"}, control system or str
        The regulator of Ch. 4 plugged into the speed and pitch controllers, or a user's
        own (:mod:`wtcontrol.models.blocks.user`).  With f-reg or c-reg (or a user's regulator
        reading ``f`` or ``dfdt``) the grid frequency ``f`` [pu] is a second input.

    Returns
    -------
    Assembly
        Inputs ``v`` [m/s] (and ``f`` [pu]); outputs :data:`TURBINE_OUTPUTS` (+ ``P_set``,
        ``dfdt`` where made).

    Raises
    ------
    ParameterError
        If ``regulator`` is not one of the names, a python-control system or an importable
        ``"module:factory"``.
    RegulatorError
        If a user's regulator reads an unknown signal or drives neither ``P_aux`` nor
        ``beta_aux``.

    Examples
    --------
    >>> import wtcontrol as wt
    >>> asm = wt.build_turbine(regulator="f-reg")
    >>> asm.inputs
    ['v', 'f']
    >>> x0, op = asm.equilibrium({"v": 9.6, "f": 1.0}, asm.params)
    >>> round(op["P_g"], 3)  # pu of the farm base at 9.6 m/s (Sec. 7.2: 1.83 MW of 3.075 MVA)
    0.595
    """
    cfg = cfg or TurbineConfig()
    reg = resolve_regulator(regulator)
    label = regulator_label(reg)
    blocks = turbine_blocks(cfg, reg)
    inputs = _external_inputs(["v"], reg, ("f",))
    name = f"turbine_{label.replace('.', '_')}"  # no "." in python-control names
    plug_check(name, blocks, inputs, reg)
    outputs = list(TURBINE_OUTPUTS) + _extra_outputs(blocks)

    def equilibrium(u0: dict[str, float], params: dict[str, Any]):
        return turbine_equilibrium(u0["v"], params, reg,
                                   f=u0.get("f", 1.0), state_names=asm.state_names)

    asm = Assembly(
        name=name,
        blocks=blocks,
        inputs=inputs,
        outputs=outputs,
        equilibrium=equilibrium,
        meta={"config": cfg, "regulator": label, "kind": "turbine",
              **({"user_regulator": reg} if isinstance(reg, UserRegulator) else {})},
        monitors=turbine_monitors(cfg),
    )
    return asm


def turbine_monitors(cfg: TurbineConfig) -> list[Monitor]:
    """A stalled rotor, and the wind falling below cut-in (the turbine shuts down, Sec. 5.2).

    Parameters
    ----------
    cfg : TurbineConfig
        The turbine, for its stall speed and cut-in wind speed.

    Returns
    -------
    list of Monitor
        ``stall`` (rotor speed below ``omega_stall``) and ``shutdown`` (wind below
        ``v_cut_in``).
    """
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
    * full load: P_aero(v, omega_max, beta) = p_max (less converter losses) solved for
      beta >= beta0, pitch integral beta - beta0, power order exactly on its limit
      (P_head = 0: the gated pitch leak is off, so there is no steady speed error);
    * minimum speed: omega = omega_min where the curve asks for less.

    Parameters
    ----------
    v : float
        The wind speed [m/s], positive.
    params : dict of str to Any
        The system's merged parameters.
    regulator : str or UserRegulator, optional
        The regulator (its states are at rest).
    f : float, optional
        The grid frequency [pu]; 1 with a frequency-reading regulator.
    state_names : list of str, optional
        The order of the state vector; default every turbine-side state.
    as_dict : bool, optional
        Return the states as a dict by name instead of a vector.

    Returns
    -------
    x : numpy.ndarray or dict of str to float
        The state vector in ``state_names`` order, or with ``as_dict`` every turbine-side
        state value by state name.
    op : dict of str to Any
        The operating point: ``v`` [m/s], ``omega`` [pu], ``beta`` [deg], ``P_g`` [pu],
        ``lam`` [-], ``c_p`` [-], ``branch`` (``"partial load"``,
        ``"speed limit"``, ``"full load"`` or ``"minimum speed"``).

    Raises
    ------
    ParameterError
        For a wind speed that is not positive, below cut-in or too strong to limit, or a
        frequency-reading regulator off nominal frequency.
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
    if isinstance(regulator, str) and regulator in ("f-reg", "c-reg") and abs(f - 1.0) > 1e-12:
        raise ParameterError("equilibrium with a regulator needs nominal frequency f = 1 pu")

    def h(omega):
        return omega - reference_speed(_p_aero(v, omega, beta_part, params), sp)

    beta = beta_part
    x_pitch = 0.0
    loss = params["conv_p_loss"]
    p_rated = p_max - loss  # P_g when the power order P_ref = P_g + losses sits on p_max
    if h(w_max) > 1e-12 and h(w_min) < -1e-12:
        omega_part = brentq(h, w_min, w_max, xtol=1e-13)
    else:
        omega_part = w_max if h(w_max) <= 1e-12 else w_min
    # full load when the power order would exceed its limit: at the speed limit (the
    # thesis's turbine reaches omega_max first), or already on the curve below it (a
    # turbine whose optimum reaches rated power before rated speed, e.g. IEA-15: the
    # speed rises to omega_max and the pitch takes over)
    if _p_aero(v, w_max, beta_part, params) > p_rated and (
            h(w_max) <= 1e-12 or _p_aero(v, omega_part, beta_part, params) > p_rated):
        # full load: the power order sits on its limit (P_head = 0), the pitch integral's
        # leak is off and the pitch PI holds omega = omega_max exactly (no steady error):
        # P_aero(v, omega_max, beta) = P_g
        def g(b):
            return _p_aero(v, w_max, b, params) - p_rated

        if g(b_max) > 0:
            raise ParameterError(f"equilibrium: wind {v} m/s too strong: even beta_max = "
                                 f"{b_max} deg leaves more than p_max")
        beta = brentq(g, beta_part, b_max, xtol=1e-13)
        x_pitch = beta - beta0
        omega = w_max
        branch = "full load"
    elif h(w_max) <= 1e-12:
        omega, branch = w_max, "speed limit"
    elif h(w_min) >= -1e-12:
        omega, branch = w_min, "minimum speed"
    else:
        omega = omega_part
        branch = "partial load"
    p_g = _p_aero(v, omega, beta, params)
    if p_g <= 0:
        raise ParameterError(f"equilibrium: no power at {v} m/s (below cut-in)")
    p_conv = p_g + loss  # converter state: P_g before losses; p_ref = p_conv
    p_f = min(p_conv, p_max)  # = p_max at full load, exactly on the limit
    values = {
        "rotor_omega": omega,
        "conv_P_g": p_conv,
        "speed_x_int": (p_f - p_aux) / omega,
        "speed_p_f": p_f,
        "pitch_x_int": x_pitch,
        "pitch_beta_f": beta if branch == "full load" else beta0,
        "freg_f_m": f,
        "creg_f_m": f,
        "pset_x_w": p_g,
        "pset_d_f": 0.0,
        "pset_P_set": p_g,
        "rocof_f_f": f,
    }
    if isinstance(regulator, UserRegulator):
        # at zero input deviation (the references are the operating point, Assembly.start)
        values.update(regulator.state_values(params))
    lam = params["aero_tip_speed"] * omega / v
    op = {"v": v, "omega": omega, "beta": beta, "P_g": p_g, "lam": lam,
          "c_p": cp_eval(lam, beta, np.asarray(params["aero_cp"])), "branch": branch}
    if as_dict:
        return values, op
    names = state_names or list(values)
    return np.array([values[n] for n in names]), op


__all__ += ["regulator_blocks", "turbine_blocks", "TURBINE_OUTPUTS"]
