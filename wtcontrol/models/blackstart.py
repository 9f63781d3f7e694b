"""Black start with an induction-motor load (Ch. 7, Fig. 7.1, Sec. 7.1-7.2).

One 3 MW full-converter turbine (not the farm: :class:`~wtcontrol.models.turbine.TurbineConfig`
with ``farm=False``, base 3.075 MVA), lossless lines, a synchronous generator (SG) behind a
breaker and a 3 MVA induction motor.  The SG trips at 45 s; from then on the turbine is
the only source and the motor's rotor the only rotating mass, and the bus frequency follows
from the power balance between the converter's injection and the motor's absorption at its
slip (:func:`~wtcontrol.models.plants.syncgen.black_start_bus`, solved exactly, no fictitious
inertia)::

    v --> [turbine: aero, rotor, converter, speed, pitch, f-reg] --> P_g [pu on 3.075 MVA]
             ^ f (f-reg)                                                |
             |                                   [x 3.075 MW/pu] <------+
             |                                          | P_wind [MW]
             |                                   [x 1/3 pu/MW]
             |                                          | P_inj [pu on 3 MVA]
             |                                          v
             +---- f <-- [bus: breaker; motor circuit at f; open: Newton on
             |            P_motor(f, omega_m) = P_inj] <-- omega_sg, omega_m, breaker
             |                 | T_motor              | P_motor_pu, P_sg_m [pu on 3 MVA]
             |                 v                      v
             |  T_load --> [motor rotor] --> omega_m  [x 3 MW/pu] --> P_motor, P_sg [MW]
             |                                                              |
             |             [SG + governor] <-- P_sg_pu <-- [x 1/5 pu/MW] <--+
             |                   --> omega_sg
             +--> [UF relay lag] --> f_relay (frequency-collapse monitor)

Base changes are the explicit gain blocks drawn above (docs/model.md, Units and bases).

External inputs: ``v`` [m/s], ``breaker`` [-] (1 closed, 0 open; give it as steps so that
the integration restarts at the trip) and ``T_load`` [pu of the motor's torque base] (the
load torque at nominal speed; :func:`black_start_inputs` builds the thesis's 10 % ramp).

Equilibrium (Sec. 7.2): the turbine's analytic steady state at the initial wind, the SG
holding 1 pu frequency, the motor at the slip where T_e = T_load, the SG carrying the
difference P_motor - P_wind.  :func:`matched_load_torque` gives the load torque for which
that difference is zero -- "the induction machine load torque has been matched to this
power production in order to render a steady state operating point possible after the
disconnection" -- so that the trip is smooth.  Under fluctuating wind the analysis
(``wtcontrol/studies/ch7_black_start/compute.py``) matches it to the turbine's power at the trip with
:func:`torque_for_power` (a run up to the trip is above this layer).

Not modelled: voltage and reactive power (``|V|`` = ``motor_v``, 1 pu; the thesis's voltage
drops to ~0.9 pu at the trip), transformer and line energisation, electromagnetic
transients (the thesis's spikes at 45 s).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from ..core.params import ParameterError
from ..engine.spec import BlockSpec, make_block
from ..runtime.jit import kernel
from .plants.motor import (
    MOTOR_CIRCUIT_KEYS,
    MotorParams,
    induction_motor,
    motor_power,
    slip_for_power,
    slip_for_torque,
)
from .plants.syncgen import (
    RelayParams,
    SyncGenParams,
    black_start_bus,
    frequency_relay,
    synchronous_generator,
)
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
    "build_black_start",
    "black_start_equilibrium",
    "black_start_inputs",
    "check_event_times",
    "matched_load_torque",
    "torque_for_power",
    "base_change",
    "BLACK_START_OUTPUTS",
    "T_TRIP",
    "RAMP",
    "RAMP_FRACTION",
    "V_CONSTANT",
    "LOAD_TYPES",
    "load_params",
]

T_TRIP = 45.0  #: SG breaker opening [s] (Sec. 7.1)
RAMP = (100.0, 125.0)  #: load-torque ramp [s] (Sec. 7.2)
RAMP_FRACTION = 0.10  #: the load torque is ramped down by 10 % (Sec. 7.2)
V_CONSTANT = 9.6  #: constant wind [m/s] giving 1.83 MW (Sec. 7.2)

#: motor load characteristics: exponent k of T_load omega_m^k (``motor_load_exp``).
#: "constant-torque" is the thesis's (Sec. 7.2.1: torque x speed = power stays constant);
#: "fan" (k = 2, pumps and fans) is an option beyond the thesis.
LOAD_TYPES = {"constant-torque": 0.0, "fan": 2.0}


def load_params(load: str) -> dict[str, float]:
    """Parameter overrides for a motor load type of :data:`LOAD_TYPES`.

    Parameters
    ----------
    load : str
        ``"constant-torque"`` (the thesis's) or ``"fan"``.

    Returns
    -------
    dict of str to float
        ``{"motor_load_exp": k}``.

    Raises
    ------
    ParameterError
        For another load type.
    """
    try:
        return {"motor_load_exp": LOAD_TYPES[load]}
    except KeyError:
        raise ParameterError(f"black start: unknown motor load {load!r}; choose one of "
                             f"{sorted(LOAD_TYPES)}") from None

BLACK_START_OUTPUTS = ["P_wind", "P_inj", "f", "f_relay", "omega_m", "T_motor", "P_motor",
                       "P_motor_pu", "P_sg", "omega_sg", "P_m_sg"]


# ------------------------------------------------------------------------------------------
# Explicit base changes
# ------------------------------------------------------------------------------------------
@kernel
def gain_output(x, u, p, y):
    # y_i = k u_i;  p: [k] (the block's one key names the bases it changes between)
    k = p[0]
    for i in range(y.size):
        y[i] = k * u[i]


def base_change(name: str, inputs: tuple[str, ...], outputs: tuple[str, ...], key: str,
                value: float):
    """A static gain ``outputs = value * inputs`` (a base change) as ``control.nlsys``.

    Parameters
    ----------
    name : str
        The block's name.
    inputs : tuple of str
        The signals it reads.
    outputs : tuple of str
        The signals it produces, one per input.
    key : str
        Its parameter name (e.g. ``"base_wt_MVA"``).
    value : float
        Its unit-carrying factor (MW/pu or pu/MW).

    Returns
    -------
    control.NonlinearIOSystem
        The static block, ``{key: value}`` as default ``params``.

    Raises
    ------
    ParameterError
        If ``inputs`` and ``outputs`` differ in length.
    """
    if len(inputs) != len(outputs):
        raise ParameterError(f"base change {name!r}: {len(inputs)} inputs, "
                             f"{len(outputs)} outputs")
    spec = BlockSpec(name=name, update=None, output=gain_output, states=(), inputs=inputs,
                     outputs=outputs, param_keys=(key,), feedthrough=True)
    return make_block(spec, {key: float(value)})


# ------------------------------------------------------------------------------------------
# The builder
# ------------------------------------------------------------------------------------------
def build_black_start(turbine_cfg: TurbineConfig | None = None, regulator="mppt",
                      motor: MotorParams | None = None, sg: SyncGenParams | None = None,
                      relay: RelayParams | None = None) -> Assembly:
    """The black-start system of Fig. 7.1: one turbine, an SG behind a breaker, a motor.

    Parameters
    ----------
    turbine_cfg : TurbineConfig, optional
        One turbine (``farm=False``, the default here; a farm configuration is an error:
        Sec. 7.1 runs "a single wind turbine of 3 MW and not a whole wind farm").
    regulator : {"mppt", "f-reg", "p-reg", "c-reg"}, control system or str
        "mppt" (Sec. 7.2.1) or "f-reg" (Sec. 7.2.2, 7.2.3) as in the thesis; the other two
        are accepted, and a user's own (a python-control system or ``"module:factory"``,
        see :func:`wtcontrol.user_regulator`).  With f-reg/c-reg the bus frequency feeds
        the regulator.
    motor : MotorParams, optional
        The 3 MVA induction motor (Sec. 7.2; default: Krause's 2250 hp machine in pu).
    sg : SyncGenParams, optional
        The synchronous generator and its isochronous governor (values chosen).
    relay : RelayParams, optional
        The under-frequency relay's measurement lag and collapse level.

    Returns
    -------
    Assembly
        Inputs ``v`` [m/s], ``breaker`` [-], ``T_load`` [pu]; outputs the turbine's
        (:data:`~wtcontrol.models.turbine.TURBINE_OUTPUTS`) and :data:`BLACK_START_OUTPUTS`.
        Monitors: turbine stall, wind below cut-in, motor stall (``omega_m`` below
        ``motor.omega_stall``), frequency collapse (relay frequency below
        ``relay.f_collapse``).

    Raises
    ------
    ParameterError
        If ``turbine_cfg`` is a farm (``farm=True``) or ``regulator`` is unknown.

    See Also
    --------
    black_start_inputs : The inputs of the thesis's runs (trip at 45 s, 10 % load ramp).
    matched_load_torque : The load torque at which the SG carries nothing before the trip.

    Examples
    --------
    >>> import wtcontrol as wt
    >>> from wtcontrol.models.blackstart import black_start_inputs, matched_load_torque
    >>> asm = wt.build_black_start(regulator="f-reg")
    >>> asm.inputs
    ['v', 'breaker', 'T_load']
    >>> t_load = matched_load_torque(asm, 9.6)  # the motor draws the turbine's 1.83 MW
    >>> res = wt.simulate(asm, black_start_inputs(9.6, t_load, 150.0), 150.0)
    >>> res.status, round(float(res["P_wind"][0]), 2)
    ('ok', 1.83)
    """
    cfg = turbine_cfg if turbine_cfg is not None else TurbineConfig(farm=False)
    if cfg.farm:
        raise ParameterError("black start: use one turbine, TurbineConfig(farm=False) "
                             "(Sec. 7.1: a single 3 MW turbine, not the farm)")
    reg = resolve_regulator(regulator)
    label = regulator_label(reg)
    mp = motor or MotorParams()
    sp = sg or SyncGenParams()
    rp = relay or RelayParams()
    blocks = [
        *turbine_blocks(cfg, reg),
        base_change("wt_to_MW", ("P_g",), ("P_wind",), "base_wt_MVA",
                    cfg.turbine.s_base_MVA * cfg.turbine.generator_efficiency),  # electrical
        base_change("MW_to_bus", ("P_wind",), ("P_inj",), "base_bus_per_MW",
                    1.0 / mp.s_base_MVA),
        black_start_bus(mp),
        base_change("bus_to_MW", ("P_motor_pu", "P_sg_m"), ("P_motor", "P_sg"),
                    "base_motor_MVA", mp.s_base_MVA),
        base_change("MW_to_sg", ("P_sg",), ("P_sg_pu",), "base_sg_per_MW", 1.0 / sp.s_base_MVA),
        induction_motor(mp),
        synchronous_generator(sp),
        frequency_relay(rp),
    ]
    outputs = list(TURBINE_OUTPUTS) + _extra_outputs(blocks)
    outputs += BLACK_START_OUTPUTS
    name = f"black_start_{label.replace('.', '_')}"
    plug_check(name, blocks, ["v", "breaker", "T_load"], reg)
    monitors = [replace(m, kind="turbine stall", message="turbine " + m.message)
                if m.kind == "stall" else m for m in turbine_monitors(cfg)]
    monitors += [
        Monitor("motor_omega_m", mp.omega_stall, -1, "motor stall",
                "induction-motor speed fell below the stall threshold"),
        Monitor("relay_f_meter", rp.f_collapse, -1, "frequency collapse",
                "bus frequency (relay measurement) fell below the collapse threshold"),
    ]

    def equilibrium(u0: dict[str, float], params: dict[str, Any]):
        return black_start_equilibrium(u0, params, reg, state_names=asm.state_names)

    asm = Assembly(
        name=name,
        blocks=blocks,
        inputs=["v", "breaker", "T_load"],
        outputs=outputs,
        equilibrium=equilibrium,
        meta={"config": cfg, "regulator": label, "kind": "black_start", "motor": mp,
              **({"user_regulator": reg} if isinstance(reg, UserRegulator) else {}),
              "sg": sp, "relay": rp, "base_MVA": cfg.turbine.s_base_MVA},
        monitors=monitors,
    )
    return asm


def _circuit(params: dict[str, Any]) -> np.ndarray:
    return np.array([params[k] for k in MOTOR_CIRCUIT_KEYS], dtype=float)


def black_start_equilibrium(u0: dict[str, float], params: dict[str, Any],
                            regulator: str = "mppt", state_names: list[str] | None = None,
                            as_dict: bool = False):
    """Steady state before the trip at inputs ``u0`` (``v``, ``breaker`` = 1, ``T_load``).

    Turbine: :func:`~wtcontrol.models.turbine.turbine_equilibrium` at the wind ``v`` and
    nominal frequency.  SG: omega_sg = 1 (isochronous), governor and servo at P_sg =
    P_motor - P_wind.  Motor: the slip on the motoring branch where T_e(s, 1) = T_load
    (1 - s)^k.  Relay: f_meter = 1.

    Parameters
    ----------
    u0 : dict of str to float
        The inputs at t = 0: ``v`` [m/s], ``breaker`` (1: closed), ``T_load`` [pu].
    params : dict of str to Any
        The system's merged parameters.
    regulator : str or UserRegulator, optional
        The turbine's regulator.
    state_names : list of str, optional
        The order of the state vector; default every state.
    as_dict : bool, optional
        Return the states as a dict by name instead of a vector.

    Returns
    -------
    x : numpy.ndarray or dict of str to float
        The state vector in ``state_names`` order, or a dict by state name.
    op : dict of str to float
        The operating point: the turbine's quantities plus ``P_wind``, ``P_motor``,
        ``P_sg`` [MW], ``slip`` [-], ``omega_m`` [pu], ``T_motor``, ``T_load`` [pu].

    Raises
    ------
    ParameterError
        If the breaker is open at t = 0, the load torque exceeds the pull-out torque, the
        SG would leave its power limits, or a state in ``state_names`` has no value.
    """
    if u0["breaker"] < 0.5:
        raise ParameterError("black start: the run must begin with the SG breaker closed "
                             "(breaker = 1 at t = 0); the equilibrium is the SG-held one")
    values, op = turbine_equilibrium(u0["v"], params, regulator, f=1.0, as_dict=True)
    p_wind = op["P_g"] * params["base_wt_MVA"]
    p_inj = p_wind * params["base_bus_per_MW"]
    circuit = _circuit(params)
    k = params["motor_load_exp"]
    s = slip_for_torque(float(u0["T_load"]), 1.0, circuit, k)
    t_e, p_in = motor_power(s, 1.0, circuit)
    p_sg_m = p_in - p_inj
    p_sg = p_sg_m * params["base_motor_MVA"]
    p_sg_pu = p_sg * params["base_sg_per_MW"]
    if not params["sg_p_min"] < p_sg_pu < params["sg_p_max"]:
        raise ParameterError(
            f"black start: the SG would have to carry {p_sg:.3f} MW ({p_sg_pu:.3f} pu), "
            f"outside its limits [{params['sg_p_min']}, {params['sg_p_max']}] pu; match the "
            "load torque to the wind power (matched_load_torque)")
    values = dict(values)
    values.update({"motor_omega_m": 1.0 - s, "sg_omega_sg": 1.0, "sg_x_gov": p_sg_pu,
                   "sg_p_m": p_sg_pu, "relay_f_meter": 1.0})
    op = dict(op)
    op.update({"P_wind": p_wind, "P_motor": p_in * params["base_motor_MVA"], "P_sg": p_sg,
               "slip": s, "omega_m": 1.0 - s, "T_motor": t_e, "T_load": float(u0["T_load"])})
    if as_dict:
        return values, op
    names = state_names or list(values)
    missing = [n for n in names if n not in values]
    if missing:
        raise ParameterError(f"black start equilibrium: no value for state(s) {missing}")
    return np.array([values[n] for n in names]), op


def matched_load_torque(asm: Assembly, v: float = V_CONSTANT,
                        params: dict[str, Any] | None = None) -> float:
    """The load torque at which the SG carries 0 MW before the trip (Sec. 7.2).

    The motor, at 1 pu frequency, then draws exactly the turbine's steady power.

    Parameters
    ----------
    asm : Assembly
        The black start (:func:`build_black_start`).
    v : float, optional
        The constant wind [m/s]; default :data:`V_CONSTANT`.
    params : dict of str to Any, optional
        Parameter overrides.

    Returns
    -------
    float
        The load torque [pu, motor base].
    """
    prm = asm.check_params(params)
    reg = asm.meta.get("user_regulator") or asm.meta["regulator"]
    _, op = turbine_equilibrium(v, prm, reg, f=1.0, as_dict=True)
    return torque_for_power(asm, op["P_g"] * prm["base_wt_MVA"], 1.0, params)


def torque_for_power(asm: Assembly, p_wind_MW: float, f: float = 1.0,
                     params: dict[str, Any] | None = None) -> float:
    """The load torque at which the motor draws a given power in steady state.

    Parameters
    ----------
    asm : Assembly
        The black start (:func:`build_black_start`).
    p_wind_MW : float
        The power drawn [MW].
    f : float, optional
        The network frequency [pu].
    params : dict of str to Any, optional
        Parameter overrides.

    Returns
    -------
    float
        The load torque at nominal speed [pu, motor base], on the motoring branch.

    Raises
    ------
    ParameterError
        If the motor cannot draw that power (e.g. none).
    """
    prm = asm.check_params(params)
    circuit = _circuit(prm)
    s = slip_for_power(p_wind_MW * prm["base_bus_per_MW"], f, circuit)
    t_e, _ = motor_power(s, f, circuit)
    return float(t_e / (f * (1.0 - s)) ** prm["motor_load_exp"])


# ------------------------------------------------------------------------------------------
# Inputs: wind, breaker trip, load-torque ramp
# ------------------------------------------------------------------------------------------
def check_event_times(t_end: float, t_trip: float | None = T_TRIP,
                      ramp: tuple[float, float] | None = RAMP) -> None:
    """Reject event times that do not fit a run of ``t_end`` seconds.

    The breaker must open strictly inside the run (0 < t_trip < t_end); the ramp must start
    at a non-negative time, end after it starts and end within the run.

    Parameters
    ----------
    t_end : float
        The run's length [s], positive.
    t_trip : float or None, optional
        The SG breaker's opening [s]; None: no trip.
    ramp : tuple of float or None, optional
        The load-torque ramp's start and end [s]; None: no ramp.

    Raises
    ------
    ParameterError
        Naming the event time that does not fit.
    """
    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > 0):
        raise ParameterError(f"black start: t_end must be a positive number of seconds, "
                             f"got {t_end!r}")
    if t_trip is not None:
        if not math.isfinite(t_trip):
            raise ParameterError(f"black start: breaker time {t_trip!r} s is not finite")
        if t_trip < 0:
            raise ParameterError(f"black start: breaker time {t_trip:g} s is negative")
        if not 0 < t_trip < t_end:
            raise ParameterError(f"black start: breaker time {t_trip:g} s is outside the run "
                                 f"(0, {t_end:g}) s")
    if ramp is not None:
        try:
            r0, r1 = (float(r) for r in ramp)
        except (TypeError, ValueError):
            raise ParameterError(f"black start: ramp must be (start, end) in s, got "
                                 f"{ramp!r}") from None
        if not (math.isfinite(r0) and math.isfinite(r1)):
            raise ParameterError(f"black start: ramp times {ramp!r} are not finite")
        if r0 < 0 or r1 < 0:
            raise ParameterError(f"black start: ramp times ({r0:g}, {r1:g}) s: negative time")
        if r1 <= r0:
            raise ParameterError(f"black start: the load-torque ramp ends ({r1:g} s) before "
                                 f"it starts ({r0:g} s)")
        if r1 > t_end:
            raise ParameterError(f"black start: the load-torque ramp ({r0:g}-{r1:g} s) ends "
                                 f"after the run ({t_end:g} s)")


def black_start_inputs(wind, t_load0: float, t_end: float, *,
                       t_trip: float | None = T_TRIP,
                       ramp: tuple[float, float] | None = RAMP,
                       ramp_fraction: float = RAMP_FRACTION) -> dict[str, Any]:
    """The external inputs of :func:`build_black_start` for a run of ``t_end`` seconds.

    Parameters
    ----------
    wind : float, WindSeries or tuple of numpy.ndarray
        Wind speed [m/s] (9.6 m/s constant in Sec. 7.2.1-7.2.2), or ``(t, v)`` arrays.
    t_load0 : float
        Initial load torque [pu] (e.g. :func:`matched_load_torque`), positive.
    t_end : float
        The run's length [s].
    t_trip : float or None, optional
        SG breaker opening [s] (45 s, Sec. 7.1); None keeps it closed.
    ramp : tuple of float or None, optional
        ``(t0, t1)``: the load torque falls linearly by ``ramp_fraction`` between t0 and
        t1 [s] (10 % between 100 and 125 s, Sec. 7.2); None keeps it constant.
    ramp_fraction : float, optional
        The fraction the ramp takes off the load torque, in [0, 1).

    Returns
    -------
    dict of str to Any
        ``{"v": wind, "breaker": {"steps": ...}, "T_load": (t, values)}`` for
        :func:`~wtcontrol.simulation.simulate`.

    Raises
    ------
    ParameterError
        For event times that do not fit the run (:func:`check_event_times`), a ramp
        fraction outside [0, 1) or a load torque that is not positive.
    """
    check_event_times(t_end, t_trip, ramp)
    if not 0.0 <= ramp_fraction < 1.0:
        raise ParameterError(f"black start: ramp_fraction must be in [0, 1), got "
                             f"{ramp_fraction!r}")
    if not (math.isfinite(t_load0) and t_load0 > 0):
        raise ParameterError(f"black start: load torque must be positive, got {t_load0!r}")
    breaker = {"steps": [(0.0, 1.0)] + ([(float(t_trip), 0.0)] if t_trip is not None else [])}
    if ramp is None:
        t_load = (np.array([0.0, t_end]), np.array([t_load0, t_load0]))
    else:
        r0, r1 = (float(r) for r in ramp)
        t_pts = [0.0, r0, r1] + ([t_end] if r1 < t_end else [])
        vals = [t_load0, t_load0, t_load0 * (1.0 - ramp_fraction)]
        vals += [vals[-1]] if r1 < t_end else []
        if r0 == 0.0:
            t_pts, vals = t_pts[1:], vals[1:]
        t_load = (np.array(t_pts), np.array(vals))
    return {"v": wind, "breaker": breaker, "T_load": t_load}
