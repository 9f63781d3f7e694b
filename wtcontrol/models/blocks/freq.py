"""Frequency regulator, f-reg: Figs. 4.1 (speed side) and 4.2 (pitch side), Sec. 4.1.

::

    f --> [1/(1+sT_fm)] -- f_m --> (-1) -- Delta f --+--> [-K_fs] --> P_aux    (to the power order)
                                                     +--> [+K_fp] --> beta_aux (to the pitch command)

Droop on the measured frequency deviation: below nominal frequency the power order is
raised and the pitch lowered, and vice versa (Sec. 4.1).  Both gains positive and
different; ``reg_pitch_on`` = 0 disconnects the pitch side (Sec. 6.6 switch).
"""

from __future__ import annotations

from dataclasses import replace

from ...core.params import RegulatorParams, RocofParams
from ...engine.spec import BlockSpec, make_block
from ...runtime.jit import kernel

__all__ = ["f_regulator", "FREG_SPEC", "REG_KEYS", "rocof_meter", "ROCOF_SPEC"]

REG_KEYS = tuple(RegulatorParams.keys())  # k_fs, k_fp, k_ps, k_pp, t_fm, pitch_on


@kernel
def freg_update(x, u, p, dx):
    # x: [f_m (pu)];  u: [f (pu)]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    t_fm = p[4]
    dx[0] = (u[0] - x[0]) / t_fm


@kernel
def freg_output(x, u, p, y):
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    k_fs, k_fp, pitch_on = p[0], p[1], p[5]
    df = x[0] - 1.0
    y[0] = -k_fs * df
    y[1] = pitch_on * k_fp * df


FREG_SPEC = BlockSpec(
    name="freg",
    update=freg_update,
    output=freg_output,
    states=("f_m",),
    inputs=("f",),
    outputs=("P_aux", "beta_aux"),
    param_keys=REG_KEYS,
    feedthrough=False,
)


def f_regulator(rp: RegulatorParams | None = None, name: str = "freg"):
    """The frequency regulator f-reg of Figs. 4.1 and 4.2 (Sec. 4.1) as ``control.nlsys``.

    Input: ``f`` [pu of 50 Hz].  Outputs: ``P_aux`` = -K_fs (f_m - 1) [pu],
    ``beta_aux`` = +K_fp (f_m - 1) [deg] (times ``reg_pitch_on``).  State: ``f_m``
    measured frequency [pu].  Equilibrium: f_m = f; at nominal frequency both outputs are
    zero.

    Parameters
    ----------
    rp : RegulatorParams, optional
        The gains K_fs, K_fp and the measurement lag t_fm; default ``RegulatorParams()``.
    name : str, optional
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The block, its parameters (``reg_*``) as default ``params``.
    """
    rp = rp or RegulatorParams()
    spec = FREG_SPEC if name == "freg" else replace(FREG_SPEC, name=name)
    return make_block(spec, rp.to_params())


@kernel
def rocof_update(x, u, p, dx):
    # x: [f_f (pu)];  u: [f (pu)];  p: [t_f]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    t_f = p[0]
    dx[0] = (u[0] - x[0]) / t_f


@kernel
def rocof_output(x, u, p, y):
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    t_f = p[0]
    y[0] = (u[0] - x[0]) / t_f


ROCOF_SPEC = BlockSpec(
    name="rocof",
    update=rocof_update,
    output=rocof_output,
    states=("f_f",),
    inputs=("f",),
    outputs=("dfdt",),
    param_keys=tuple(RocofParams.keys()),
    feedthrough=True,
)


def rocof_meter(rp: RocofParams | None = None):
    """Rate-of-change-of-frequency measurement for a user's regulator.

    ::

        f --> [s / (1 + s t_f)] --> dfdt

    Input ``f`` [pu]; output ``dfdt`` = (f - f_f) / t_f [pu/s]; state ``f_f`` the lagged
    frequency [pu].  Equilibrium: f_f = f, dfdt = 0.

    Parameters
    ----------
    rp : RocofParams, optional
        The filter time constant t_f; default ``RocofParams()``.

    Returns
    -------
    control.NonlinearIOSystem
        The block ``rocof``, its parameter ``rocof_t_f`` as default ``params``.
    """
    return make_block(ROCOF_SPEC, (rp or RocofParams()).to_params())
