"""Generator and full-power converter (Sec. 3.4, 3.5): power-order tracking.

The converter's internal PI makes the active power at the AC bus follow the speed
controller's order (eq. 3.1, P_AC = P_ref).  The electrical dynamics are far faster than
the mechanics studied here, so the closed current loop is a first-order lag::

    T_conv dP_g/dt = P_ref - P_g,    P_grid = P_g - P_L

with no-load losses P_L (chosen 0).  The converter decouples the generator from the
grid: the farm adds no inertia to the island (docs/model.md, Turbine).
"""

from __future__ import annotations

from dataclasses import replace

from ...core.params import ConverterParams
from ...engine.spec import BlockSpec, make_block
from ...runtime.jit import kernel

__all__ = ["converter", "CONVERTER_SPEC"]


@kernel
def converter_update(x, u, p, dx):
    # x: [P_g];  u: [P_ref];  p: [t_conv, p_loss]
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    t_conv = p[0]
    dx[0] = (u[0] - x[0]) / t_conv


@kernel
def converter_output(x, u, p, y):
    # the parameters it reads, named after their BlockSpec.param_keys (in slot order)
    p_loss = p[1]
    y[0] = x[0] - p_loss


CONVERTER_SPEC = BlockSpec(
    name="conv",
    update=converter_update,
    output=converter_output,
    states=("P_g",),
    inputs=("P_ref",),
    outputs=("P_g",),
    param_keys=tuple(ConverterParams.keys()),
    feedthrough=False,
)


def converter(cp: ConverterParams | None = None, name: str = "conv"):
    """Generator and full converter (Sec. 3.5) as ``control.nlsys``.

    Input ``P_ref`` [pu]; output ``P_g`` = state - p_loss [pu]; state ``P_g`` [pu], a
    first-order lag t_conv behind ``P_ref``.  Equilibrium: state = P_ref.

    Parameters
    ----------
    cp : ConverterParams, optional
        The lag t_conv and the no-load loss p_loss; default ``ConverterParams()``.
    name : str, optional
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
        The block, its parameters (``conv_*``) as default ``params``.
    """
    cp = cp or ConverterParams()
    spec = CONVERTER_SPEC if name == "conv" else replace(CONVERTER_SPEC, name=name)
    return make_block(spec, cp.to_params())
