"""Synchronous generator, its breaker and the black-start bus (Ch. 7, Fig. 7.1, Sec. 7.1).

The small grid of Fig. 7.1: one wind turbine (full converter), transformers and lossless
lines, a synchronous generator (SG) at bus N_G1 and an induction-motor load.  Lossless
lines and an active-power model make it one bus with one frequency.  Three blocks:

:func:`synchronous_generator`
    Swing-equation machine with an isochronous governor (PI on its speed) and a servo
    lag.  The thesis gives no SG data (Sec. 3.4 lists SIMPOW's machine models); the values
    are chosen and only matter before the trip, where the SG holds 50 Hz::

        1 - omega_sg --> [kp + ki/s] --> [limit] --> [1/(1+sT_servo)] -- P_m_sg
                           ^ back-calculation anti-windup
        2 H_sg d(omega_sg)/dt = (P_m_sg - P_sg_pu) / omega_sg

:func:`black_start_bus`
    The network with the SG breaker (input ``breaker``: 1 closed, 0 open).  It evaluates
    the motor's equivalent circuit (:mod:`wtcontrol.models.plants.motor`) at the bus frequency:

    * breaker closed: the SG is the only synchronous source, f = omega_sg (lossless, stiff
      connection); the SG takes up the imbalance P_sg = P_motor(f, omega_m) - P_inj;
    * breaker open (after the trip, 45 s in the thesis): the turbine's converter is the only
      source and the motor's rotor the only rotating mass.  The converter injects P_inj
      whatever the frequency, so the frequency is the one at which the motor, at its
      present speed, absorbs exactly that power: P_motor(f, omega_m) = P_inj, solved for
      the slip by Newton's method inside the kernel (:func:`~wtcontrol.models.plants.motor.bus_slip`),
      f = omega_m / (1 - s).  No fictitious inertia: the relation is algebraic and exact.

    The breaker is a switch on an input: give it as ``{"steps": [(0, 1), (45, 0)]}`` so
    that the integration restarts at the trip (never ``if t > 45`` in a function).  Values
    >= 0.5 count as closed.

:func:`frequency_relay`
    The under-frequency relay's measurement, a first-order lag of the bus frequency.  After
    the trip the frequency is an algebraic signal, not a state; the relay's state is what
    the frequency-collapse monitor watches (protection relays measure over a few cycles).

Powers on the bus are in pu of the motor rating (the bus's base); the SG block works on
its own rating.  Base changes are explicit gains in :mod:`wtcontrol.models.blackstart`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

from ...core.params import ParameterError, ParamSet, param
from ...engine.spec import BlockSpec, make_block
from ...runtime.jit import kernel
from ..blocks.common import clip, floor
from .motor import MOTOR_CIRCUIT_KEYS, MotorParams, bus_slip, motor_circuit_params, motor_power

__all__ = [
    "SyncGenParams",
    "RelayParams",
    "synchronous_generator",
    "black_start_bus",
    "frequency_relay",
    "SG_SPEC",
    "BUS_SPEC",
    "RELAY_SPEC",
]

_OMEGA_FLOOR = 0.05  # [pu] guard of P/omega and of the bus frequency


@dataclass(frozen=True)
class SyncGenParams(ParamSet):
    """Synchronous generator of Fig. 7.1 with an isochronous governor (values chosen)."""

    prefix: ClassVar[str] = "sg"

    s_base_MVA: float = param(5.0, "MVA", "chosen: the thesis gives no SG rating; a unit "
                              "somewhat larger than the 3 MVA motor", 0.1, 1000.0)
    h: float = param(3.0, "s", "chosen: typical hydro/diesel set, 2-4 s", 0.1, 20.0)
    kp: float = param(10.0, "pu/pu", "chosen: governor proportional gain (10 % power per "
                      "1 % speed, transient)", 0.0, 1000.0)
    ki: float = param(2.0, "pu/(pu s)", "chosen: integral gain, 0 % droop (isochronous); "
                      "Routh 2H T_servo s^3 + 2H s^2 + kp s + ki stable for ki < kp/T_servo",
                      0.0, 1000.0)
    t_servo: float = param(0.5, "s", "chosen: servo and turbine lag (IEEE WG 1992 range "
                           "0.2-0.5 s)", 0.01, 10.0)
    p_min: float = param(-0.2, "pu", "chosen: a little reverse power allowed, so that a "
                         "mismatched motor loading is still an equilibrium", -1.0, 0.0)
    p_max: float = param(1.0, "pu", "chosen: rated power", 0.1, 2.0)
    t_aw: float = param(1.0, "s", "chosen: back-calculation anti-windup of the governor "
                        "integral (a clamp wrecks the solvers: docs/model.md, Simulation and "
                        "numerical choices)", 1e-3, 100.0)

    def _check(self) -> None:
        if not self.p_min < self.p_max:
            raise ParameterError("sg: need p_min < p_max")


@dataclass(frozen=True)
class RelayParams(ParamSet):
    """Under-frequency relay of the black-start bus: measurement lag and collapse level."""

    prefix: ClassVar[str] = "relay"

    t_meas: float = param(0.1, "s", "chosen: frequency measurement over ~5 cycles", 1e-3, 5.0)
    f_collapse: float = param(0.8, "pu", "chosen: frequency below which the run is reported "
                              "as a frequency collapse (40 Hz; far below any UF protection)",
                              0.1, 0.99)


# ------------------------------------------------------------------------------------------
# Synchronous generator
# ------------------------------------------------------------------------------------------
@kernel
def sg_update(x, u, p, dx):
    # x: [omega_sg, x_gov, p_m];  u: [P_sg_pu];  p: [h, kp, ki, t_servo, p_min, p_max, t_aw]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    h, kp, ki, t_servo, p_min, p_max, t_aw = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
    omega = x[0]
    x_gov = x[1]
    p_m = x[2]
    p_e = u[0]
    e = 1.0 - omega
    p_gv = kp * e + x_gov
    p_c = clip(p_gv, p_min, p_max)
    dx[0] = (p_m - p_e) / (2.0 * h * floor(omega, _OMEGA_FLOOR))
    dx[1] = ki * e + (p_c - p_gv) / t_aw
    dx[2] = (p_c - p_m) / t_servo


@kernel
def sg_output(x, u, p, y):
    y[0] = x[0]
    y[1] = x[2]


SG_KEYS = ("sg_h", "sg_kp", "sg_ki", "sg_t_servo", "sg_p_min", "sg_p_max", "sg_t_aw")

SG_SPEC = BlockSpec(
    name="sg",
    update=sg_update,
    output=sg_output,
    states=("omega_sg", "x_gov", "p_m"),
    inputs=("P_sg_pu",),
    outputs=("omega_sg", "P_m_sg"),
    param_keys=SG_KEYS,
    feedthrough=False,
)


def synchronous_generator(sp: SyncGenParams | None = None, name: str = "sg"):
    """Synchronous generator with an isochronous governor as ``control.nlsys``.

    Input: ``P_sg_pu`` electrical power drawn from the SG [pu, SG base] (0 with the
    breaker open).  Outputs: ``omega_sg`` rotor speed [pu], ``P_m_sg`` mechanical power
    [pu].  States: ``omega_sg``, ``x_gov`` governor integral [pu], ``p_m`` servo [pu].

    Equilibrium: omega_sg = 1, x_gov = p_m = P_sg_pu (inside [p_min, p_max]).
    Sign: generation positive; the governor raises P_m when the speed falls.

    Parameters
    ----------
    sp : SyncGenParams, optional
        The generator and its governor; default ``SyncGenParams()``.
    name : str, optional
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The block, its parameters (``sg_*``) as default ``params``.
    """
    sp = sp or SyncGenParams()
    spec = SG_SPEC if name == "sg" else replace(SG_SPEC, name=name)
    d = sp.to_params()
    return make_block(spec, {k: d[k] for k in SG_KEYS})


# ------------------------------------------------------------------------------------------
# Bus with the SG breaker
# ------------------------------------------------------------------------------------------
@kernel
def bus_output(x, u, p, y):
    # u: [omega_sg, omega_m, P_inj (pu motor base), breaker];  p: motor circuit
    # y: [f, T_motor, P_motor_pu, P_sg_m]
    omega_sg = u[0]
    omega_m = u[1]
    p_inj = u[2]
    breaker = u[3]
    if breaker >= 0.5:
        f = floor(omega_sg, _OMEGA_FLOOR)
        s = (f - omega_m) / f
        t_e, p_in = motor_power(s, f, p)
        p_sg = p_in - p_inj
    else:
        s = bus_slip(p_inj, omega_m, p)
        f = floor(omega_m, _OMEGA_FLOOR) / (1.0 - s)
        t_e, p_in = motor_power(s, f, p)
        p_sg = 0.0
    y[0] = f
    y[1] = t_e
    y[2] = p_in
    y[3] = p_sg


BUS_SPEC = BlockSpec(
    name="bus",
    update=None,
    output=bus_output,
    states=(),
    inputs=("omega_sg", "omega_m", "P_inj", "breaker"),
    outputs=("f", "T_motor", "P_motor_pu", "P_sg_m"),
    param_keys=MOTOR_CIRCUIT_KEYS,
    feedthrough=True,
)


def black_start_bus(mp: MotorParams | None = None, name: str = "bus"):
    """The black-start bus of Fig. 7.1 with the SG breaker, as a static ``control.nlsys``.

    ::

        breaker = 1:  f = omega_sg,              P_sg_m = P_motor(f, omega_m) - P_inj
        breaker = 0:  P_motor(f, omega_m) = P_inj  solved for f (Newton),  P_sg_m = 0

    Inputs: ``omega_sg`` [pu], ``omega_m`` [pu], ``P_inj`` turbine injection [pu, motor
    base], ``breaker`` [-] (1 closed, 0 open).  Outputs: ``f`` bus frequency [pu of
    50 Hz], ``T_motor`` motor electrical torque [pu], ``P_motor_pu`` motor power drawn
    [pu, motor base], ``P_sg_m`` SG electrical power [pu, motor base].

    The block's parameters are the motor's equivalent circuit (``motor_r_s`` ...
    ``motor_v``): the bus is where the circuit is evaluated, so it owns those keys; the
    motor's rotor block owns ``motor_h`` and ``motor_load_exp``.
    Equilibrium: static.  Sign: generation (P_inj, P_sg) and consumption (P_motor)
    positive; P_inj + P_sg = P_motor always.

    Parameters
    ----------
    mp : MotorParams, optional
        The motor whose circuit the bus evaluates; default ``MotorParams()``.
    name : str, optional
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The static block, the circuit's parameters (:func:`motor_circuit_params`) as
        default ``params``.
    """
    mp = mp or MotorParams()
    spec = BUS_SPEC if name == "bus" else replace(BUS_SPEC, name=name)
    return make_block(spec, motor_circuit_params(mp))


# ------------------------------------------------------------------------------------------
# Under-frequency relay measurement
# ------------------------------------------------------------------------------------------
@kernel
def relay_update(x, u, p, dx):
    # x: [f_meter];  u: [f];  p: [t_meas]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    t_meas = p[0]
    dx[0] = (u[0] - x[0]) / t_meas


@kernel
def relay_output(x, u, p, y):
    y[0] = x[0]


RELAY_SPEC = BlockSpec(
    name="relay",
    update=relay_update,
    output=relay_output,
    states=("f_meter",),
    inputs=("f",),
    outputs=("f_relay",),
    param_keys=("relay_t_meas",),
    feedthrough=False,
)


def frequency_relay(rp: RelayParams | None = None, name: str = "relay"):
    """Frequency measurement of the under-frequency relay as ``control.nlsys``.

    Input ``f`` [pu]; output/state ``f_relay`` / ``f_meter`` [pu], a lag of ``t_meas``.
    Equilibrium: f_meter = f.

    Parameters
    ----------
    rp : RelayParams, optional
        The measurement lag ``t_meas``; default ``RelayParams()``.
    name : str, optional
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The block, its parameter ``relay_t_meas`` [s] as default ``params``.
    """
    rp = rp or RelayParams()
    spec = RELAY_SPEC if name == "relay" else replace(RELAY_SPEC, name=name)
    return make_block(spec, {"relay_t_meas": rp.t_meas})
