"""Speed controller: Fig. 3.3 (Sec. 3.6), speed curve of eq. 3.4 (Figs. 3.5, 5.1).

::

                      omega_ref = clip(A0 + A1 Pc + A2 Pc^2, omega_min, omega_max)
    P_g --> [curve] --+                         Pc = min(P_g, P_vertex)
                      v  -
    omega ----------> (+) -- domega --> [PI] -- tau --> (x omega) --(+)--> [1/(1+sT)] --> [limit] --> P_ref
                                          ^                          ^ P_aux (f-reg, P-reg)
                                          +--- anti-windup <---------+ (P_ref - P_f)
                                                              P_head = P_max - p_f --> pitch

The PI output is a torque order; multiplied by omega it is the power order (Sec. 3.6).
The regulators of Ch. 4 add ``P_aux`` to the power order (Figs. 4.1, 4.3, 4.7: they
subtract K Delta f or K (P_g - P_set); the sign is in the regulator block).

The modified curve of Sec. 5.1 reaches 1.0 pu at P_g = 0.478 pu and its quadratic falls
again beyond its vertex (0.65 pu); the thesis says the reference is 1.0 pu "from 0.5 pu
power and upwards", so the curve is evaluated at min(P_g, P_vertex): monotonic, then
clipped to [omega_min, omega_max].
"""

from __future__ import annotations

import numpy as np

from ...core.params import SpeedParams
from ...engine.spec import BlockSpec, make_block
from ...runtime.jit import kernel
from .common import clip, floor, quotient

__all__ = ["speed_controller", "speed_reference", "reference_speed", "SPEED_SPEC",
           "speed_block_params"]

_OMEGA_FLOOR = 0.05  # [pu] guard of the anti-windup division


@kernel
def reference_speed(p_g, p):
    """The speed reference omega_ref of the generated power (eq. 3.4).

    The quadratic curve, held constant from its vertex on and clipped to [omega_min,
    omega_max].

    Parameters
    ----------
    p_g : float
        The generated power P_g [pu].
    p : numpy.ndarray
        The block's parameter vector in the order of ``SPEED_KEYS``: a0, a1, a2,
        p_vertex, omega_min, omega_max, ... (:func:`speed_block_params`).

    Returns
    -------
    float
        The reference omega_ref [pu].
    """
    # p: [a0, a1, a2, p_vertex, omega_min, omega_max, ...]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    a0, a1, a2, p_vertex, omega_min, omega_max = p[0], p[1], p[2], p[3], p[4], p[5]
    pc = p_g if p_g < p_vertex else p_vertex
    return clip(a0 + a1 * pc + a2 * pc * pc, omega_min, omega_max)


@kernel
def speed_update(x, u, p, dx):
    # x: [x_int (torque integral, pu), p_f (filtered power order, pu)]
    # u: [omega, P_g, P_aux];  p: [a0, a1, a2, p_vertex, w_min, w_max, kp, ki, t_f, p_min,
    #                               p_max, t_aw]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    kp, ki, t_filter, p_min, p_max, t_aw = p[6], p[7], p[8], p[9], p[10], p[11]
    x_int = x[0]
    p_f = x[1]
    omega = u[0]
    p_g = u[1]
    p_aux = u[2]
    domega = omega - reference_speed(p_g, p)
    tau = kp * domega + x_int
    p_order = tau * omega + p_aux
    p_ref = clip(p_f, p_min, p_max)
    # the anti-windup term is zero while p_f is inside its limits: quotient skips the
    # division, the same value
    dx[0] = ki * domega + quotient(p_ref - p_f, t_aw * floor(omega, _OMEGA_FLOOR))
    dx[1] = (p_order - p_f) / t_filter


@kernel
def speed_output(x, u, p, y):
    # y: [omega_ref, domega, P_ref, P_head]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    p_min, p_max = p[9], p[10]
    w_ref = reference_speed(u[1], p)
    y[0] = w_ref
    y[1] = u[0] - w_ref
    y[2] = clip(x[1], p_min, p_max)
    y[3] = p_max - x[1]


SPEED_KEYS = ("speed_a0", "speed_a1", "speed_a2", "speed_p_vertex", "speed_omega_min",
              "speed_omega_max", "speed_kp", "speed_ki", "speed_t_filter", "speed_p_min",
              "speed_p_max", "speed_t_aw")

SPEED_SPEC = BlockSpec(
    name="speed",
    update=speed_update,
    output=speed_output,
    states=("x_int", "p_f"),
    inputs=("omega", "P_g", "P_aux"),
    outputs=("omega_ref", "domega", "P_ref", "P_head"),
    param_keys=SPEED_KEYS,
    feedthrough=True,
)


def speed_block_params(sp: SpeedParams) -> dict[str, float]:
    """The block's python-control params, the curve coefficients computed from eq. 3.10.

    Parameters
    ----------
    sp : SpeedParams
        The speed controller's parameters.

    Returns
    -------
    dict of str to float
        The keys of ``SPEED_KEYS``: the coefficients ``speed_a0``, ``speed_a1``,
        ``speed_a2`` of eq. 3.4, the power ``speed_p_vertex`` [pu] from which the curve is
        held (the vertex of a downward parabola, else none), and the parameters of ``sp``.
    """
    a0, a1, a2 = sp.coefficients
    p_vertex = -a1 / (2 * a2) if a2 < 0 else np.inf
    return {
        "speed_a0": float(a0), "speed_a1": float(a1), "speed_a2": float(a2),
        "speed_p_vertex": float(min(p_vertex, 1e6)),
        "speed_omega_min": sp.omega_min, "speed_omega_max": sp.omega_max,
        "speed_kp": sp.kp, "speed_ki": sp.ki, "speed_t_filter": sp.t_filter,
        "speed_p_min": sp.p_min, "speed_p_max": sp.p_max, "speed_t_aw": sp.t_aw,
    }


def speed_reference(p_g, sp: SpeedParams | None = None):
    """The speed reference omega_ref of eq. 3.4 at generated power ``p_g`` (for plots).

    Parameters
    ----------
    p_g : float or array_like
        The generated power [pu].
    sp : SpeedParams, optional
        The speed curve; default ``SpeedParams()``.

    Returns
    -------
    float or numpy.ndarray
        The reference [pu], of the shape of ``p_g`` (a float for a scalar).
    """
    sp = sp or SpeedParams()
    p = np.array([speed_block_params(sp)[k] for k in SPEED_KEYS])
    pg = np.asarray(p_g, dtype=float)
    out = np.vectorize(lambda v: reference_speed(float(v), p))(pg)
    return out if out.ndim else float(out)


def speed_controller(sp: SpeedParams | None = None, name: str = "speed"):
    """Speed controller of Fig. 3.3 as ``control.nlsys``.

    Inputs: ``omega`` [pu], ``P_g`` [pu], ``P_aux`` [pu] (regulator addition).
    Outputs: ``omega_ref`` [pu], ``domega`` = omega - omega_ref [pu], ``P_ref`` [pu],
    ``P_head`` = p_max - p_f [pu] (headroom of the power order; <= 0 at full load, where
    the order sits on its limit; it tells the pitch controller when to hand over).
    States: ``x_int`` torque-order integral [pu], ``p_f`` filtered power order [pu].

    Equilibrium: domega = 0 and, with P_aux = 0 at nominal frequency and P_set = P_g,
    x_int = P_g/omega, p_f = P_g; at full load p_f = p_max exactly (P_head = 0: the speed
    integral is held by the anti-windup, the pitch integral takes domega, Fig. 3.6).
    Sign: omega above its reference raises the torque, hence the power order.

    Parameters
    ----------
    sp : SpeedParams, optional
        The controller's parameters; default ``SpeedParams()``.
    name : str, optional
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The block, its parameters (:func:`speed_block_params`) as default ``params``.
    """
    sp = sp or SpeedParams()
    spec = SPEED_SPEC if name == "speed" else _renamed(SPEED_SPEC, name)
    return make_block(spec, speed_block_params(sp))


def _renamed(spec: BlockSpec, name: str) -> BlockSpec:
    from dataclasses import replace

    return replace(spec, name=name)
