"""How a block is made: a compiled kernel pair wrapped as a ``control.nlsys``.

A block is described once by a :class:`BlockSpec`: its kernels ``update(x, u, p, dx)`` and
``output(x, u, p, y)`` (pure functions of float arrays, compiled by
:func:`wtcontrol.runtime.jit.kernel`), its state, input and output names (from
:mod:`wtcontrol.core.signals`), the ordered parameter keys that make up the kernel's parameter
vector ``p`` and whether the outputs depend on the inputs directly (feedthrough).

:func:`make_block` turns the spec into a python-control nonlinear I/O system whose
``params`` are the prefixed keys; the spec stays attached as ``sys.wt_spec`` so that the
fused fast path (:mod:`wtcontrol.engine.fused`) can call the same kernels.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np

from ..core.errors import EXIT_MODEL, WtcontrolError
from ..core.signals import check_names

__all__ = ["BlockSpec", "make_block", "pack", "spec_of", "NonFiniteError", "check_finite"]


class NonFiniteError(WtcontrolError, ArithmeticError):
    """A compiled kernel gave a derivative that is not finite (a division by zero, an overflow).

    The kernels run under numba's numpy error model (:data:`wtcontrol.runtime.jit.OPTIONS`):
    a division by zero gives IEEE 754's infinity or NaN rather than raising
    ``ZeroDivisionError``.  The compiled integrators report such a state as a solver failure
    at its time; the paths through python-control (a block's ``updfcn``, the fused
    ``nlsys``) raise this error, naming the block and the time.
    """

    exit_code = EXIT_MODEL


def check_finite(dx, what: str, t) -> None:
    """Raise :class:`NonFiniteError` if the derivative ``dx`` of ``what`` at ``t`` is not finite.

    Parameters
    ----------
    dx : numpy.ndarray
        The derivative a kernel wrote.
    what : str
        The block or system, for the message.
    t : float
        Time [s].

    Raises
    ------
    NonFiniteError
        If a component of ``dx`` is infinite or NaN.
    """
    if not np.isfinite(dx).all():
        raise NonFiniteError(f"{what}: the derivative is not finite at t = {float(t):g} s "
                             f"({np.flatnonzero(~np.isfinite(dx)).tolist()} of its states; a "
                             "division by zero or an overflow in a compiled kernel)")


@dataclass(frozen=True)
class BlockSpec:
    """Everything the interconnected and the fused paths need to know about a block.

    Parameters
    ----------
    name : str
        The block's name (unique in an assembly).
    update : callable or None
        Kernel ``update(x, u, p, dx)`` writing dx/dt; None for a block without states.
    output : callable
        Kernel ``output(x, u, p, y)`` writing the outputs (and ``scratch`` work values).
    states : tuple of str
        State names.
    inputs : tuple of str
        Input signal names (:mod:`wtcontrol.core.signals`).
    outputs : tuple of str
        Output signal names.
    param_keys : tuple of str
        Keys of the parameter vector ``p``, in order (arrays flattened, :func:`pack`).
    feedthrough : bool
        Whether the outputs depend on the inputs directly.
    compiled : bool, optional
        False for plain-Python kernels (the fused module cannot call them).
    scratch : int, optional
        Work values the output kernel leaves for the update kernel [count].
    rhs_output : callable or None, optional
        For a block with ``scratch``: an output kernel with ``output``'s signature that
        writes the scratch and only the outputs ``rhs_outputs`` names, for the fused
        right-hand side when no other block reads the rest; None: ``output``.
    rhs_outputs : tuple of int, optional
        The indices (into ``outputs``) of the outputs ``rhs_output`` writes.
    rhs_output_at : tuple of int, optional
        Where ``rhs_output`` leaves each output's value in its ``y`` (one index per output,
        into the ``len(outputs) + scratch`` values; the same value, bit for bit, as
        ``output`` writes to the output itself): the output grid then calls
        ``rhs_output`` and reads the values there.  Empty: the output grid calls ``output``.

    Raises
    ------
    ValueError
        If ``scratch`` is not an integer >= 0, or is given to a block without an update
        kernel.
    """

    name: str
    update: Callable | None
    output: Callable
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    param_keys: tuple[str, ...]
    feedthrough: bool
    #: False for plain-Python functions (a user's nlsys): the fused module cannot call them
    compiled: bool = True
    #: work values the output kernel leaves for the update kernel [count]: the output
    #: kernel then writes ``len(outputs) + scratch`` values, and the update kernel is given
    #: the last ``scratch`` of them in place of the inputs -- for a block whose update needs
    #: what its output computed (the individual farm, :mod:`wtcontrol.models.farm`, which would
    #: otherwise evaluate every turbine's outputs twice per right-hand side)
    scratch: int = 0
    #: an output kernel for the right-hand side only: the scratch and the outputs
    #: ``rhs_outputs`` (the individual farm's ``P_wind``, without the copies of every
    #: turbine's signals into its outputs, which only the output grid reads); the fused
    #: module calls it in ``rhs_c`` when no block reads another of the outputs
    rhs_output: Callable | None = None
    rhs_outputs: tuple[int, ...] = ()
    #: where ``rhs_output`` leaves each output's value (an index into its y per output):
    #: the output grid reads them there, without ``output``'s copies (empty: it calls
    #: ``output``)
    rhs_output_at: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if isinstance(self.scratch, bool) or not isinstance(self.scratch, (int, np.integer)) \
                or self.scratch < 0:
            raise ValueError(f"BlockSpec {self.name!r}: scratch is a count of work values "
                             f"(an integer >= 0), got {self.scratch!r}")
        if self.scratch and self.update is None:
            raise ValueError(f"BlockSpec {self.name!r}: scratch ({self.scratch}) is for the "
                             "update kernel, and the block has none")
        if self.rhs_output is not None and not self.scratch:
            raise ValueError(f"BlockSpec {self.name!r}: rhs_output is for a block with "
                             "scratch (its update reads what the output kernel left)")
        if any(not 0 <= i < len(self.outputs) for i in self.rhs_outputs):
            raise ValueError(f"BlockSpec {self.name!r}: rhs_outputs {self.rhs_outputs} "
                             f"are not indices of its {len(self.outputs)} outputs")
        if self.rhs_output_at and (
                self.rhs_output is None or len(self.rhs_output_at) != len(self.outputs)
                or any(not 0 <= i < len(self.outputs) + self.scratch
                       for i in self.rhs_output_at)):
            raise ValueError(f"BlockSpec {self.name!r}: rhs_output_at needs rhs_output and "
                             f"one index per output ({len(self.outputs)}) into its "
                             f"{len(self.outputs) + self.scratch} output and scratch values")


def pack(params: Mapping[str, Any], keys: Sequence[str]) -> np.ndarray:
    """The kernel parameter vector: ``params[k]`` for ``k`` in ``keys``, arrays flattened.

    A missing key is a ``KeyError`` naming it (never a silent default).

    Parameters
    ----------
    params : Mapping
        Parameter name -> number or array.
    keys : sequence of str
        The keys, in order.

    Returns
    -------
    numpy.ndarray
        The values, float64, arrays flattened in place.

    Raises
    ------
    KeyError
        If a key is missing from ``params``.
    """
    # numbers straight into one list (an array per key cost ~2.5 us each, ~0.3 ms per
    # island run and 8 % of the stability report); arrays flattened into it
    vals: list[float] = []
    for k in keys:
        try:
            v = params[k]
        except KeyError:
            raise KeyError(f"parameter {k!r} missing") from None
        if isinstance(v, (float, int)):  # bool and numpy's float64 included
            vals.append(float(v))
        else:
            vals.extend(np.ravel(np.asarray(v, dtype=float)).tolist())
    return np.array(vals, dtype=float)


def spec_of(sys) -> BlockSpec:
    """The :class:`BlockSpec` of a block made by :func:`make_block`.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        The block.

    Returns
    -------
    BlockSpec
        Its ``wt_spec``.

    Raises
    ------
    TypeError
        If ``sys`` was not made by :func:`make_block`.
    """
    try:
        return sys.wt_spec
    except AttributeError:
        raise TypeError(f"{sys!r} was not made by wtcontrol.models.blocks.make_block") from None


def make_block(spec: BlockSpec, params: Mapping[str, Any]) -> ct.NonlinearIOSystem:
    """Wrap a :class:`BlockSpec` as ``control.nlsys`` with default ``params``.

    Parameters
    ----------
    spec : BlockSpec
        The block.
    params : Mapping
        Values of exactly the spec's ``param_keys``.

    Returns
    -------
    control.NonlinearIOSystem
        The block, with the spec attached as ``wt_spec``.

    Raises
    ------
    KeyError
        If an input or output name is not in :data:`wtcontrol.core.signals.SIGNALS`, a
        parameter is missing, or one is given that the block does not use.
    """
    check_names(spec.inputs, f"block {spec.name!r} inputs")
    check_names(spec.outputs, f"block {spec.name!r} outputs")
    missing = [k for k in spec.param_keys if k not in params]
    if missing:
        raise KeyError(f"block {spec.name!r}: parameters {missing} missing")
    extra = sorted(set(params) - set(spec.param_keys))
    if extra:
        raise KeyError(f"block {spec.name!r}: parameters {extra} are not used by it")
    keys = spec.param_keys
    nx, ny = len(spec.states), len(spec.outputs)
    upd_k, out_k = spec.update, spec.output

    ns = spec.scratch

    def updfcn(t, x, u, params):
        dx = np.empty(nx)
        x, u, p = np.asarray(x, dtype=float), np.asarray(u, dtype=float), pack(params, keys)
        if ns:
            y = np.empty(ny + ns)
            out_k(x, u, p, y)
            u = y[ny:]
        upd_k(x, u, p, dx)
        check_finite(dx, f"block {spec.name!r}", t)
        return dx

    def outfcn(t, x, u, params):
        y = np.empty(ny + ns)
        out_k(np.asarray(x, dtype=float), np.asarray(u, dtype=float), pack(params, keys), y)
        return y[:ny] if ns else y

    kwargs = {"states": list(spec.states)} if nx else {}
    sys = ct.nlsys(
        updfcn if nx else None,
        outfcn,
        name=spec.name,
        inputs=list(spec.inputs),
        outputs=list(spec.outputs),
        params=dict(params),
        **kwargs,
    )
    sys.wt_spec = spec
    return sys
