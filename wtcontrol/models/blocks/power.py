"""Active-power feedback: P-reg (Figs. 4.3, 4.4), its variable set point (Fig. 4.5,
Sec. 4.2.1) and the combined c-reg (Figs. 4.7, 4.8, Sec. 4.3).

Set point (Fig. 4.5)::

    P_g --> [s/(1+s t_d)] --> [1/(1+s t_lp)] --> [limit d_min..d_max] -- D --+
                                                                            v
    P_set' = k(|D|) D       if P_g > P_set and D > 0  (rising side)
    P_set' = k_fall(|D|) D  if P_g < P_set and D < 0  (falling side), else 0

P_set follows P_g only while P_g moves away from it, with a gain k that falls with |D|
(three levels): slow changes are followed, fast peaks ignored.  The falling side has its
own levels (Sec. 4.2.1: with decreasing wind P_set "has to follow P_g adequately fast").
The thesis's switches are smooth gates here (logistic of width eps_p in P_g - P_set and
eps_d in D) so that the right-hand side has continuous derivatives; far from the switching
surfaces the rules hold to the gate error exp(-distance/width).

P-reg::

    e = P_g - P_set --> [-K_ps] --> P_aux ;  e --> [+K_pp] --> beta_aux

c-reg adds f-reg's droop terms to P-reg's.
"""

from __future__ import annotations

from dataclasses import replace

from ...core.params import RegulatorParams, SetPointParams
from ...engine.spec import BlockSpec, make_block
from ...runtime.jit import kernel
from .common import clip, sigmoid, sigmoid_pair
from .freq import REG_KEYS

__all__ = [
    "set_point",
    "p_regulator",
    "c_regulator",
    "no_regulator",
    "SETPOINT_SPEC",
    "PREG_SPEC",
    "CREG_SPEC",
    "NOREG_SPEC",
    "setpoint_rate",
]

PSET_KEYS = tuple(SetPointParams.keys())


@kernel
def setpoint_rate(p_g, p_set, d, p):
    """The rate dP_set/dt of the variable set point (Fig. 4.5, Sec. 4.2.1).

    dP_set/dt = k(|D|) D while P_g moves away from P_set, with the rising side's gain
    levels while P_g is above P_set and rising and the falling side's while it is below and
    falling, each switch a smooth gate (:func:`~wtcontrol.models.blocks.common.sigmoid`).

    Parameters
    ----------
    p_g : float
        The generated power P_g [pu].
    p_set : float
        The set point P_set [pu].
    d : float
        The limited, filtered derivative D of P_g [pu/s].
    p : numpy.ndarray
        The block's parameter vector in the order of :class:`SetPointParams`: t_d, t_lp,
        d_min, d_max, d_1, d_2, k_slow, k_mid, k_fast, k_fall_slow, k_fall_mid,
        k_fall_fast, eps_p, eps_d.

    Returns
    -------
    float
        The rate dP_set/dt [pu/s].
    """
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    d_1, d_2, k_slow, k_mid, k_fast, k_fall_slow = p[4], p[5], p[6], p[7], p[8], p[9]
    k_fall_mid, k_fall_fast, eps_p, eps_d = p[10], p[11], p[12], p[13]
    ad = abs(d)
    s1 = sigmoid((ad - d_1) / eps_d)
    s2 = sigmoid((ad - d_2) / eps_d)
    k_up = k_slow + (k_mid - k_slow) * s1 + (k_fast - k_mid) * s2
    k_dn = k_fall_slow + (k_fall_mid - k_fall_slow) * s1 + (k_fall_fast - k_fall_mid) * s2
    # the gates of P_g above / below P_set and of D rising / falling, each pair from one
    # exp (sigmoid_pair: the same values as sigmoid(z) and sigmoid(-z), as p_set - p_g
    # and -d are the exact negations of p_g - p_set and d)
    g_above, g_below = sigmoid_pair((p_g - p_set) / eps_p)
    d_rise, d_fall = sigmoid_pair(d / eps_d)
    up = g_above * d_rise
    down = g_below * d_fall
    return d * (k_up * up + k_dn * down)


@kernel
def setpoint_update(x, u, p, dx):
    # x: [x_w (washout state, pu), d_f (filtered dP/dt, pu/s), P_set (pu)];  u: [P_g]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    t_d, t_lp, d_min, d_max = p[0], p[1], p[2], p[3]
    x_w = x[0]
    d_f = x[1]
    p_set = x[2]
    p_g = u[0]
    d_raw = (p_g - x_w) / t_d
    dx[0] = d_raw
    dx[1] = (d_raw - d_f) / t_lp
    dx[2] = setpoint_rate(p_g, p_set, clip(d_f, d_min, d_max), p)


@kernel
def setpoint_output(x, u, p, y):
    y[0] = x[2]


SETPOINT_SPEC = BlockSpec(
    name="pset",
    update=setpoint_update,
    output=setpoint_output,
    states=("x_w", "d_f", "P_set"),
    inputs=("P_g",),
    outputs=("P_set",),
    param_keys=PSET_KEYS,
    feedthrough=False,
)


def set_point(sp: SetPointParams | None = None, name: str = "pset"):
    """Variable power set point of Fig. 4.5 as ``control.nlsys``.

    Input ``P_g`` [pu]; output ``P_set`` [pu].  States: ``x_w`` washout [pu], ``d_f``
    filtered dP_g/dt [pu/s], ``P_set`` [pu].  Equilibrium: x_w = P_g, d_f = 0,
    P_set = P_g(0) (Sec. 4.2.1) -- any P_set is stationary while P_g is constant.

    Parameters
    ----------
    sp : SetPointParams, optional
        The set point's parameters; default ``SetPointParams()``.
    name : str, optional
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The block, its parameters (``pset_*``) as default ``params``.
    """
    sp = sp or SetPointParams()
    spec = SETPOINT_SPEC if name == "pset" else replace(SETPOINT_SPEC, name=name)
    return make_block(spec, sp.to_params())


@kernel
def preg_output(x, u, p, y):
    # u: [P_g, P_set];  p = REG_KEYS: [k_fs, k_fp, k_ps, k_pp, t_fm, pitch_on]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    k_ps, k_pp, pitch_on = p[2], p[3], p[5]
    e = u[0] - u[1]
    y[0] = -k_ps * e
    y[1] = pitch_on * k_pp * e


PREG_SPEC = BlockSpec(
    name="preg",
    update=None,
    output=preg_output,
    states=(),
    inputs=("P_g", "P_set"),
    outputs=("P_aux", "beta_aux"),
    param_keys=REG_KEYS,
    feedthrough=True,
)


def p_regulator(rp: RegulatorParams | None = None, name: str = "preg"):
    """P-reg of Figs. 4.3/4.4 as a static ``control.nlsys``.

    Inputs ``P_g``, ``P_set`` [pu].  Outputs ``P_aux`` = -K_ps (P_g - P_set) [pu],
    ``beta_aux`` = +K_pp (P_g - P_set) [deg]: more power than the set point lowers the
    power order and raises the pitch (Sec. 4.2).  ``beta_aux`` is multiplied by
    ``reg_pitch_on``.

    Parameters
    ----------
    rp : RegulatorParams, optional
        The gains K_ps and K_pp; default ``RegulatorParams()``.
    name : str, optional
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The block, its parameters (``reg_*``) as default ``params``.
    """
    rp = rp or RegulatorParams()
    spec = PREG_SPEC if name == "preg" else replace(PREG_SPEC, name=name)
    return make_block(spec, rp.to_params())


@kernel
def creg_update(x, u, p, dx):
    # x: [f_m];  u: [f, P_g, P_set]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    t_fm = p[4]
    dx[0] = (u[0] - x[0]) / t_fm


@kernel
def creg_output(x, u, p, y):
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    k_fs, k_fp, k_ps, k_pp, pitch_on = p[0], p[1], p[2], p[3], p[5]
    df = x[0] - 1.0
    e = u[1] - u[2]
    y[0] = -k_fs * df - k_ps * e
    y[1] = pitch_on * (k_fp * df + k_pp * e)


CREG_SPEC = BlockSpec(
    name="creg",
    update=creg_update,
    output=creg_output,
    states=("f_m",),
    inputs=("f", "P_g", "P_set"),
    outputs=("P_aux", "beta_aux"),
    param_keys=REG_KEYS,
    feedthrough=True,
)


def c_regulator(rp: RegulatorParams | None = None, name: str = "creg"):
    """The combined regulator c-reg of Figs. 4.7/4.8: f-reg's droop plus P-reg's feedback.

    Inputs ``f`` [pu], ``P_g``, ``P_set`` [pu]; outputs ``P_aux`` = -K_fs (f_m - 1) -
    K_ps (P_g - P_set) [pu], ``beta_aux`` = K_fp (f_m - 1) + K_pp (P_g - P_set) [deg]
    (times ``reg_pitch_on``); state ``f_m`` measured frequency [pu].

    Parameters
    ----------
    rp : RegulatorParams, optional
        The gains and the measurement lag t_fm; default ``RegulatorParams()``.
    name : str, optional
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The block, its parameters (``reg_*``) as default ``params``.
    """
    rp = rp or RegulatorParams()
    spec = CREG_SPEC if name == "creg" else replace(CREG_SPEC, name=name)
    return make_block(spec, rp.to_params())


@kernel
def noreg_output(x, u, p, y):
    y[0] = 0.0
    y[1] = 0.0


NOREG_SPEC = BlockSpec(
    name="mppt",
    update=None,
    output=noreg_output,
    states=(),
    inputs=(),
    outputs=("P_aux", "beta_aux"),
    param_keys=(),
    feedthrough=False,
)


def no_regulator(name: str = "mppt"):
    """The unregulated turbine (MPPT): ``P_aux`` = 0, ``beta_aux`` = 0.

    Parameters
    ----------
    name : str, optional
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        A block without inputs, states or parameters.
    """
    spec = NOREG_SPEC if name == "mppt" else replace(NOREG_SPEC, name=name)
    return make_block(spec, {})
