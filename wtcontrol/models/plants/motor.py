"""Induction-motor load of the black start (Ch. 7, Sec. 7.2, Figs. 7.1, 7.2).

A 3 MVA induction motor with the per-unit data of Krause's 2250 hp machine (Krause,
Wasynczuk & Sudhoff, *Analysis of Electric Machinery*): r_s 0.0092, X_ls 0.0717,
X_m 4.136, X_lr 0.0717, r_r 0.0070 pu, taken here on the 3 MVA motor rating.  Its
electrical side is the steady-state equivalent circuit (Fig. 7.2's torque-speed curve);
its mechanical side a one-mass rotor::

          r_s     jf X_ls            jf X_lr
    V o--[===]--[~~~~~]----+----[~~~~~]----+
                           |               |
                        jf X_m          r_r / s          s = (f - omega_m) / f
                           |               |
    o----------------------+---------------+

    Thevenin seen by the rotor branch (reactances scaled with the frequency f):
      V_th = V jfX_m / (r_s + jf(X_ls + X_m)),  Z_th = jfX_m (r_s + jfX_ls) / (r_s + jf(X_ls + X_m))
      T_e  = |V_th|^2 (r_r/s) / (f [(R_th + r_r/s)^2 + (X_th + fX_lr)^2])      [pu, motor base]
      P_in = f T_e + r_s |I_s|^2     (air-gap power + stator copper loss)        [pu, motor base]

    rotor:   2 H d(omega_m)/dt = T_e - T_load omega_m^k     (k = 0: constant torque)

All quantities are per unit of the motor rating (power on 3 MVA, torque on 3 MVA /
synchronous speed at 50 Hz, speed and frequency on 50 Hz).  The conversion to MW is an
explicit gain in the builder (:mod:`wtcontrol.models.blackstart`), not here.

The circuit is the *steady-state* one: the stator and rotor flux transients (rotor open-
circuit time constant ~1.6 s for these data) are not modelled, as usual for load models in
frequency studies.  The terminal voltage |V| is a parameter (1 pu): this active-power
toolbox models no reactive power or voltage (the thesis's voltage drops to ~0.9 pu at the
trip, Fig. 7.4).  With |V| fixed and the reactances growing with f, the flux falls as V/f.

The two roles of the circuit are split so that the fused layout has no algebraic loop:
:func:`induction_motor` is the rotor (state omega_m, input the electrical torque
``T_motor``); the circuit is evaluated by the black-start bus
(:func:`wtcontrol.models.plants.syncgen.black_start_bus`), which after the generator trip also
solves the power balance for the network frequency with :func:`bus_slip`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np
from scipy.optimize import brentq

from ...core.params import ParameterError, ParamSet, param
from ...engine.spec import BlockSpec, make_block
from ...runtime.jit import kernel

__all__ = [
    "MotorParams",
    "induction_motor",
    "MOTOR_SPEC",
    "MOTOR_CIRCUIT_KEYS",
    "motor_circuit_params",
    "thevenin_torque",
    "motor_power",
    "bus_slip",
    "pullout_slip",
    "torque_speed_curve",
    "slip_for_power",
    "slip_for_torque",
]

_F_FLOOR = 0.05  # [pu] guard of the 1/f in the torque (python-control evaluates with zeros)
_W_FLOOR = 0.05  # [pu] guard of f = omega_m / (1 - s) when solving the bus balance


#: the source of the motor data: P. C. Krause, O. Wasynczuk, S. D. Sudhoff, *Analysis of
#: Electric Machinery*, the 2250 hp machine in per unit
_KRAUSE = "Krause 2250 hp machine (Krause, Wasynczuk & Sudhoff, Analysis of Electric Machinery)"


@dataclass(frozen=True)
class MotorParams(ParamSet):
    """The 3 MVA induction motor of Sec. 7.2 (data of Krause's 2250 hp machine)."""

    prefix: ClassVar[str] = "motor"

    s_base_MVA: float = param(3.0, "MVA", "thesis Sec. 7.2: rated power 3 MVA", 0.01, 1000.0)
    r_s: float = param(0.0092, "pu", _KRAUSE, 1e-5, 1.0)
    x_ls: float = param(0.0717, "pu", _KRAUSE, 1e-4, 2.0)
    x_m: float = param(4.136, "pu", _KRAUSE, 0.1, 50.0)
    x_lr: float = param(0.0717, "pu", _KRAUSE, 1e-4, 2.0)
    r_r: float = param(0.0070, "pu", _KRAUSE, 1e-5, 1.0)
    h: float = param(0.7, "s", "chosen: 0.7 s, middle of the 0.5-1 s usual for the motor "
                     "and its driven machine (pump/fan) on the 3 MVA rating", 0.05, 10.0)
    v: float = param(1.0, "pu", "chosen: terminal voltage held at 1 pu; voltage and reactive "
                     "power are not modelled (the thesis's drops to ~0.9 pu at the trip, "
                     "Fig. 7.4)", 0.5, 1.2)
    load_exp: float = param(0.0, "-", "chosen: load torque T_load omega_m^k, k = 0 constant "
                            "torque (Sec. 7.2.1: torque x speed = power stays constant); "
                            "k = 2 would be a pump/fan", 0.0, 3.0)
    omega_stall: float = param(0.5, "pu", "chosen: motor speed below which the run is "
                               "reported as a motor stall", 0.0, 0.95)

    def _check(self) -> None:
        if not self.x_m > 10 * max(self.x_ls, self.x_lr):
            raise ParameterError("motor: need x_m >> x_ls, x_lr (an induction machine)")

    @property
    def circuit(self) -> np.ndarray:
        """Kernel vector [r_s, x_ls, x_m, x_lr, r_r, v] of the equivalent circuit."""
        return np.array([self.r_s, self.x_ls, self.x_m, self.x_lr, self.r_r, self.v])


#: parameter keys of the equivalent circuit, in kernel order (owned by the bus block)
MOTOR_CIRCUIT_KEYS = ("motor_r_s", "motor_x_ls", "motor_x_m", "motor_x_lr", "motor_r_r",
                      "motor_v")


def motor_circuit_params(mp: MotorParams) -> dict[str, float]:
    """The equivalent circuit's python-control params.

    Used by the block that evaluates the circuit (the black-start bus).

    Parameters
    ----------
    mp : MotorParams
        The motor.

    Returns
    -------
    dict of str to float
        The keys of :data:`MOTOR_CIRCUIT_KEYS`.
    """
    d = mp.to_params()
    return {k: d[k] for k in MOTOR_CIRCUIT_KEYS}


# ------------------------------------------------------------------------------------------
# Equivalent circuit (compiled; p = [r_s, x_ls, x_m, x_lr, r_r, v])
# ------------------------------------------------------------------------------------------
@kernel
def _thevenin(f, p):
    """(|V_th|^2, R_th, X_th) at frequency f [pu] (reactances scale with f)."""
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    r_s, x_ls, x_m, v = p[0], p[1], p[2], p[5]
    xls = f * x_ls
    xm = f * x_m
    d = xls + xm
    den = r_s * r_s + d * d
    vth2 = v * v * xm * xm / den
    # Z_th = (a + jb) / (c + jd) with a + jb = jxm (r_s + jxls), c + jd = r_s + j(xls + xm)
    a = -xm * xls
    b = xm * r_s
    rth = (a * r_s + b * d) / den
    xth = (b * r_s - a * d) / den
    return vth2, rth, xth


@kernel
def thevenin_torque(s, f, p):
    """Electrical torque T_e [pu, motor base] at slip s and frequency f [pu] (Thevenin form).

    Written with s in the numerator so that it is smooth through s = 0 (and negative in
    generating mode, s < 0).

    Parameters
    ----------
    s : float
        The slip [-].
    f : float
        The network frequency [pu] (floored at 0.05 pu); the reactances scale with it.
    p : numpy.ndarray
        The circuit [r_s, x_ls, x_m, x_lr, r_r, v] [pu] (:attr:`MotorParams.circuit`).

    Returns
    -------
    float
        T_e [pu, motor base].
    """
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    x_lr, r_r = p[3], p[4]
    f = f if f > _F_FLOOR else _F_FLOOR
    vth2, rth, xth = _thevenin(f, p)
    x = xth + f * x_lr
    a = rth * s + r_r
    return vth2 * r_r * s / (f * (a * a + s * s * x * x))


@kernel
def _stator_current_sq(s, f, p):
    """|I_s|^2 [pu] from the full circuit, rotor branch as admittance s/(r_r + j s f X_lr)."""
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    r_s, x_ls, x_m, x_lr, r_r, v = p[0], p[1], p[2], p[3], p[4], p[5]
    xls = f * x_ls
    xm = f * x_m
    xlr = f * x_lr
    d = r_r * r_r + s * s * xlr * xlr
    g = s * r_r / d
    b = -s * s * xlr / d - 1.0 / xm
    dd = g * g + b * b
    r_in = r_s + g / dd
    x_in = xls - b / dd
    return v * v / (r_in * r_in + x_in * x_in)


@kernel
def motor_power(s, f, p):
    """Torque and active power drawn by the motor at slip s and frequency f.

    Parameters
    ----------
    s : float
        The slip [-].
    f : float
        The network frequency [pu] (floored at 0.05 pu).
    p : numpy.ndarray
        The circuit [r_s, x_ls, x_m, x_lr, r_r, v] [pu] (:attr:`MotorParams.circuit`).

    Returns
    -------
    t_e : float
        The electrical torque [pu, motor base] (:func:`thevenin_torque`).
    p_in : float
        The active power drawn [pu, motor base]: air-gap power f T_e plus the stator
        copper loss r_s abs(I_s)^2.
    """
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    r_s = p[0]
    f = f if f > _F_FLOOR else _F_FLOOR
    t_e = thevenin_torque(s, f, p)
    return t_e, f * t_e + r_s * _stator_current_sq(s, f, p)


@kernel
def pullout_slip(f, p):
    """Slip of maximum torque r_r / sqrt(R_th^2 + (X_th + f X_lr)^2) at frequency f.

    Parameters
    ----------
    f : float
        The network frequency [pu] (floored at 0.05 pu).
    p : numpy.ndarray
        The circuit [r_s, x_ls, x_m, x_lr, r_r, v] [pu] (:attr:`MotorParams.circuit`).

    Returns
    -------
    float
        The pull-out slip [-].
    """
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    x_lr, r_r = p[3], p[4]
    f = f if f > _F_FLOOR else _F_FLOOR
    vth2, rth, xth = _thevenin(f, p)
    x = xth + f * x_lr
    return r_r / math.sqrt(rth * rth + x * x)


@kernel
def _p_along(s, omega_m, p):
    # P_in at slip s when the network frequency follows the motor: f = omega_m / (1 - s)
    f = omega_m / (1.0 - s)
    return motor_power(s, f, p)[1]


@kernel
def bus_slip(p_inj, omega_m, p):
    """Slip s at which the motor at speed ``omega_m`` draws exactly ``p_inj``.

    The network frequency is then f = omega_m / (1 - s).

    Solves P_in(s, omega_m / (1 - s)) = p_inj on the stable (normal motor/generator)
    branch |s| < 0.9 s_pullout by Newton's method with a numerical derivative, kept
    inside a bisection bracket; converges to machine precision in a few steps.  If
    ``p_inj`` exceeds what the motor can absorb on that branch, the bracket edge is
    returned (the balance then fails visibly: P_motor < P_inj).

    Parameters
    ----------
    p_inj : float
        The power injected into the bus [pu, motor base].
    omega_m : float
        The motor speed [pu] (floored at 0.05 pu).
    p : numpy.ndarray
        The circuit [r_s, x_ls, x_m, x_lr, r_r, v] [pu] (:attr:`MotorParams.circuit`).

    Returns
    -------
    float
        The slip [-], within +-0.9 of the pull-out slip at f = omega_m.
    """
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    r_r, v = p[4], p[5]
    w = omega_m if omega_m > _W_FLOOR else _W_FLOOR
    s_hi = 0.9 * pullout_slip(w, p)
    lo = -s_hi
    hi = s_hi
    g_hi = _p_along(hi, w, p) - p_inj
    if g_hi <= 0.0:
        return hi
    g_lo = _p_along(lo, w, p) - p_inj
    if g_lo >= 0.0:
        return lo
    # start from the small-slip approximation P ~ V^2 s / r_r
    s = p_inj * r_r / (v * v)
    if s <= lo or s >= hi:
        s = 0.5 * (lo + hi)
    h = 1e-7 * s_hi
    for _ in range(60):
        g = _p_along(s, w, p) - p_inj
        if g > 0.0:
            hi = s
        else:
            lo = s
        dg = (_p_along(s + h, w, p) - _p_along(s - h, w, p)) / (2.0 * h)
        s_new = s - g / dg if dg > 0.0 else 0.5 * (lo + hi)
        if s_new <= lo or s_new >= hi:
            s_new = 0.5 * (lo + hi)
        if abs(s_new - s) <= 1e-16 + 1e-15 * abs(s):
            return s_new
        s = s_new
    return s


# ------------------------------------------------------------------------------------------
# Rotor block
# ------------------------------------------------------------------------------------------
@kernel
def motor_update(x, u, p, dx):
    # x: [omega_m];  u: [T_motor, T_load];  p: [h, load_exp]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    h, load_exp = p[0], p[1]
    omega_m = x[0]
    t_e = u[0]
    t_load = u[1]
    w = omega_m if omega_m > 0.0 else 0.0
    dx[0] = (t_e - t_load * w ** load_exp) / (2.0 * h)


@kernel
def motor_output(x, u, p, y):
    y[0] = x[0]


MOTOR_SPEC = BlockSpec(
    name="motor",
    update=motor_update,
    output=motor_output,
    states=("omega_m",),
    inputs=("T_motor", "T_load"),
    outputs=("omega_m",),
    param_keys=("motor_h", "motor_load_exp"),
    feedthrough=False,
)


def induction_motor(mp: MotorParams | None = None, name: str = "motor"):
    """Induction-motor rotor (Sec. 7.2, eq. 2.1 in pu) as ``control.nlsys``.

    ::

        T_motor --(+)--> [1/(2Hs)] --> omega_m
        T_load omega_m^k --(-)--^

    Inputs: ``T_motor`` electrical torque [pu, motor base] (from the equivalent circuit at
    the bus, :func:`thevenin_torque`), ``T_load`` load torque at nominal speed [pu].
    Output/state: ``omega_m`` [pu of synchronous speed at 50 Hz].

    Equilibrium: T_e(s) = T_load omega_m^k with s = 1 - omega_m / f on the motoring
    branch 0 < s < s_pullout (:func:`slip_for_torque`).
    Sign: motoring torque and load torque positive; the motor draws P_motor > 0.

    Parameters
    ----------
    mp : MotorParams, optional
        The motor; default ``MotorParams()``.
    name : str, optional
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The block, its parameters ``motor_h`` and ``motor_load_exp`` as default
        ``params``.
    """
    mp = mp or MotorParams()
    spec = MOTOR_SPEC if name == "motor" else replace(MOTOR_SPEC, name=name)
    d = mp.to_params()
    return make_block(spec, {k: d[k] for k in MOTOR_SPEC.param_keys})


# ------------------------------------------------------------------------------------------
# Steady-state helpers (numpy / scipy; for equilibria, tests and Fig. 7.2)
# ------------------------------------------------------------------------------------------
def torque_speed_curve(mp: MotorParams | None = None, f: float = 1.0,
                       n: int = 400) -> dict[str, np.ndarray]:
    """Fig. 7.2: torque, power drawn and current against speed at frequency ``f`` [pu].

    Parameters
    ----------
    mp : MotorParams, optional
        The motor; default ``MotorParams()``.
    f : float, optional
        The network frequency [pu].
    n : int, optional
        The number of speeds.

    Returns
    -------
    dict of str to numpy.ndarray
        ``omega_m`` [pu], ``slip`` [-], ``T_e`` [pu], ``P_in`` [pu], ``I_s`` [pu] for
        ``n`` speeds from standstill to 1.2 f (motor and generator regions).
    """
    mp = mp or MotorParams()
    p = mp.circuit
    w = np.linspace(0.0, 1.2 * f, n)
    s = 1.0 - w / f
    te = np.array([motor_power(si, f, p)[0] for si in s])
    pin = np.array([motor_power(si, f, p)[1] for si in s])
    cur = np.sqrt([_stator_current_sq(si, f, p) for si in s])
    return {"omega_m": w, "slip": s, "T_e": te, "P_in": pin, "I_s": cur}


def slip_for_power(p_in: float, f: float, circuit: np.ndarray) -> float:
    """Slip on the motoring branch (0 < s < s_pullout) at which the motor draws ``p_in``.

    Parameters
    ----------
    p_in : float
        The active power drawn [pu, motor base].
    f : float
        The network frequency [pu].
    circuit : numpy.ndarray
        The circuit [r_s, x_ls, x_m, x_lr, r_r, v] [pu] (:attr:`MotorParams.circuit`).

    Returns
    -------
    float
        The slip [-].

    Raises
    ------
    ParameterError
        If the motor cannot draw ``p_in`` on the motoring branch at ``f``.
    """
    s_pk = pullout_slip(f, circuit)
    p_max = motor_power(s_pk, f, circuit)[1]
    p0 = motor_power(0.0, f, circuit)[1]
    if not p0 < p_in < p_max:
        raise ParameterError(f"motor: cannot draw {p_in:.4g} pu at f = {f:.4g} pu on the "
                             f"motoring branch (range {p0:.3g} to {p_max:.3g} pu)")
    return brentq(lambda s: motor_power(s, f, circuit)[1] - p_in, 0.0, s_pk, xtol=1e-15,
                  rtol=1e-14)


def slip_for_torque(t_load: float, f: float, circuit: np.ndarray,
                    load_exp: float = 0.0) -> float:
    """Slip on the motoring branch at which T_e(s, f) = t_load omega_m^k, omega_m = f (1 - s).

    Parameters
    ----------
    t_load : float
        The load torque at nominal speed [pu, motor base], positive.
    f : float
        The network frequency [pu].
    circuit : numpy.ndarray
        The circuit [r_s, x_ls, x_m, x_lr, r_r, v] [pu] (:attr:`MotorParams.circuit`).
    load_exp : float, optional
        The load's speed exponent k (0: constant torque).

    Returns
    -------
    float
        The slip [-].

    Raises
    ------
    ParameterError
        If ``t_load`` is not positive or exceeds the pull-out torque.
    """
    s_pk = pullout_slip(f, circuit)

    def g(s):
        return motor_power(s, f, circuit)[0] - t_load * (f * (1.0 - s)) ** load_exp

    if t_load <= 0:
        raise ParameterError(f"motor: load torque must be positive, got {t_load!r} pu")
    if g(s_pk) <= 0:
        t_max = motor_power(s_pk, f, circuit)[0]
        raise ParameterError(f"motor: load torque {t_load:.4g} pu exceeds the pull-out "
                             f"torque {t_max:.4g} pu at f = {f:.4g} pu")
    return brentq(g, 0.0, s_pk, xtol=1e-15, rtol=1e-14)
