"""Pitch controller: Fig. 3.6 (Sec. 3.7), integrator limits of Sec. 6.3.1.

::

    domega --> [PI: kp + x_int] --(+)--(+)--> [lag 1/(1+sT), rate limit] -- beta_f --> [limit] --> beta
                  ^ int limits      ^     ^ beta_aux (f-reg +K_fp Delta f, P-reg +K_pp (P_g - P_set))
                  |                 beta0
                  +-- (optional) tracking anti-windup from the command limiter
                  +-- leak -x_int/T_leak, gated by P_head (speed controller's headroom)

The integrator has limits of its own, [int_min, int_max], enforced by back-calculation
(the state is pulled back with time constant ``t_int`` when outside); the output limiter
acts after the sum and the lag.  So with beta sitting at 0 the PI output may be negative
and must first integrate back up before the blades pitch -- the effect Sec. 6.3.1 uses to
explain why beta0 > 0 smooths the frequency.  ``pitch_antiwindup = 1`` adds tracking
anti-windup from the command limiter (not in the thesis).

Hand-over between the speed and the pitch controller (chosen, not in the thesis; see
:class:`~wtcontrol.core.params.PitchParams`): both PIs integrate the same domega, so a pure PI
leaves a continuum of equilibria (any pitch with the power order below its limit).  The
pitch integral therefore leaks towards 0 with time constant ``t_leak``, but only while the
speed controller's power order has headroom ``P_head = p_max - p_f`` > 0 (partial load),
faded in over ``leak_band``::

    dx_int/dt = ki domega + (integrator limits) - x_int / t_leak * clip(P_head / leak_band, 0, 1)

At full load the order sits on its limit (P_head = 0), the leak is off and the pitch PI is
a pure PI: omega = omega_max and P = p_max exactly, no steady error.  Below rated the leak
brings beta back to beta0.  The leak pulls x_int towards 0, never towards -beta0, so the
Sec. 6.3.1 behaviour stays: with beta0 = -1 (or after an underspeed) the integral may sit
below -beta0 while beta = 0, and domega > 0 must first integrate it up.
"""

from __future__ import annotations

from dataclasses import replace

from ...core.params import PitchParams
from ...engine.spec import BlockSpec, make_block
from ...runtime.jit import kernel
from .common import clip, quotient

__all__ = ["pitch_controller", "PITCH_SPEC"]


@kernel
def pitch_update(x, u, p, dx):
    # x: [x_int (deg), beta_f (deg)];  u: [domega (pu), beta_aux (deg), P_head (pu)]
    # p: [kp, ki, beta0, t_f, beta_min, beta_max, rate_max, int_min, int_max, t_int,
    #     antiwindup, t_aw, t_leak, leak_band]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    kp, ki, beta0, t_filter, beta_min, beta_max, rate_max = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
    int_min, int_max, t_int, antiwindup, t_aw, t_leak = p[7], p[8], p[9], p[10], p[11], p[12]
    leak_band = p[13]
    x_int = x[0]
    beta_f = x[1]
    domega = u[0]
    beta_aux = u[1]
    p_head = u[2]
    cmd = kp * domega + x_int + beta0 + beta_aux
    # the integrator limits' and the anti-windup terms are zero while x_int and cmd are
    # inside their limits (and the second always with antiwindup = 0): quotient skips
    # those divisions, the same value
    dx[0] = (ki * domega + quotient(clip(x_int, int_min, int_max) - x_int, t_int)
             + quotient(antiwindup * (clip(cmd, beta_min, beta_max) - cmd), t_aw))
    if t_leak > 0.0:
        dx[0] -= x_int / t_leak * clip(p_head / leak_band, 0.0, 1.0)
    dx[1] = clip((cmd - beta_f) / t_filter, -rate_max, rate_max)


@kernel
def pitch_output(x, u, p, y):
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    beta_min, beta_max = p[4], p[5]
    y[0] = clip(x[1], beta_min, beta_max)


PITCH_KEYS = tuple(PitchParams.keys())

PITCH_SPEC = BlockSpec(
    name="pitch",
    update=pitch_update,
    output=pitch_output,
    states=("x_int", "beta_f"),
    inputs=("domega", "beta_aux", "P_head"),
    outputs=("beta",),
    param_keys=PITCH_KEYS,
    feedthrough=False,
)


def pitch_controller(pp: PitchParams | None = None, name: str = "pitch"):
    """Pitch controller of Fig. 3.6 as ``control.nlsys``.

    Inputs: ``domega`` [pu] and ``P_head`` [pu] (from the speed controller), ``beta_aux``
    [deg] (regulator).  Output: ``beta`` [deg].  States: ``x_int`` PI integral [deg],
    ``beta_f`` lag [deg].

    Equilibrium: domega = 0 everywhere.  Below rated (P_head > 0) x_int = 0 and beta_f =
    beta0 (beta = max(beta0, beta_min)); at full load (P_head = 0, leak off) x_int = beta -
    beta0 with beta the pitch at which P_aero(v, omega_max, beta) = p_max.
    Sign: overspeed (domega > 0) raises the pitch.

    Parameters
    ----------
    pp : PitchParams, optional
        The controller's parameters; default ``PitchParams()``.
    name : str, optional
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The block, its parameters (``pitch_*``) as default ``params``.
    """
    pp = pp or PitchParams()
    spec = PITCH_SPEC if name == "pitch" else replace(PITCH_SPEC, name=name)
    return make_block(spec, pp.to_params())
