"""An individual-turbine wind farm as one block (thesis Sec. 3.3, Ch. 8).

The thesis aggregates the 20 turbines of its farm into one scaled turbine (Sec. 3.3) and
names individual turbines as future work (Ch. 8).  :func:`individual_farm` is that farm: ``n``
copies of the closed turbine loop of :func:`wtcontrol.models.turbine.turbine_blocks`
(aerodynamics, rotor, converter, speed and pitch controllers and the regulator), each with
its own states and its own wind input ``t{k}_v``, summed into ``P_wind``::

    t1_v --> [turbine 1: aero, rotor, converter, speed, pitch, regulator] -- P_g,1 --+
    ...                                                                             +--> [x S_t] --> P_wind
    tn_v --> [turbine n: ...                                              ] -- P_g,n --+
              ^ f (f-reg, c-reg: the island frequency, the same at every turbine)

What each turbine measures (our reading of Secs. 3.3, 4.1-4.3, where the regulators are
designed for one turbine and the aggregated farm is that turbine scaled): its own
rotor-effective wind, rotor speed and power; the f-reg and the c-reg read the island
frequency ``f`` (one bus); the P-reg's variable set point (Fig. 4.5) follows the turbine's
own power.  Every turbine is the thesis turbine in per unit, on the base S_farm / n
(3.075 MVA for n = 20), so the farm is 61.5 MVA for any n and, with one wind at every
turbine, behaves exactly as the aggregated farm.

Compiled form: the n turbines are one block whose kernels run the statements of the
generated fused module of one turbine (:class:`wtcontrol.engine.layout.Layout`) for all
turbines at once, each statement in a loop over the turbines on their values laid out by
value (structure of arrays, :func:`wtcontrol.engine.soa.soa_body`), so that the compiler
vectorises the turbines' divisions across turbines; or, with ``turbine_major=True``, loop
over the turbines and call that module's kernels on each slice of the state.  The same
results bit for bit either way.  The code, and numba's compile time, do not grow with n (the
fully unrolled assembly of 20 x 7 blocks took ~60 s to compile, this takes a few seconds
once per regulator and machine).  All turbines share one parameter set (the aggregated turbine's
keys, ``pitch_kp`` ...); per-turbine parameters are not offered.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..core.params import ParameterError
from ..engine.fused import load_generated
from ..engine.layout import Layout
from ..engine.spec import BlockSpec, make_block
from ..runtime.jit import JIT
from .turbine import TurbineConfig, UserRegulator, _external_inputs, turbine_blocks

__all__ = ["individual_farm", "FarmBlock", "MAX_TURBINES"]

MAX_TURBINES = 200  #: a bound on n (chosen: far beyond any study here; guards typos)

if JIT:
    from llvmlite import ir as _ir
    from numba import types as _types
    from numba.core import cgutils as _cgutils
    from numba.extending import intrinsic as _intrinsic

    @_intrinsic
    def _window(typingctx, arr, start, size):
        """``arr[start:start + size]`` as a view of ``size`` values, unchecked (compiled
        code only).

        The farm's kernels hand each turbine its slices of the farm's state, input, work
        and parameter vectors.  A numpy slice clamps its bounds to the array's length at
        run time, and so does every slice the turbine's inlined kernels take of it; a view
        whose length is a constant of the generated code (``size``, a literal there) lets
        the compiler fold all of them.  The view, like :func:`wtcontrol.runtime.jit.borrow`'s,
        carries no memory-info pointer (no reference counts): valid while the caller keeps
        ``arr`` alive, never returned or stored, and only for ``0 <= start`` and
        ``start + size <= arr.size``, which the generated kernels check once per call.

        Parameters
        ----------
        typingctx : numba.core.typing.Context
            The typing context of numba (passed by numba, not by the caller).
        arr : numba.types.Array
            A one-dimensional array's type (contiguous or strided).
        start : numba.types.Integer
            The first value's index.
        size : numba.types.Integer
            The view's length.

        Returns
        -------
        tuple
            The signature and the code generator of the intrinsic (numba's protocol).
        """
        if not (isinstance(arr, _types.Array) and arr.ndim == 1
                and isinstance(start, _types.Integer) and isinstance(size, _types.Integer)):
            return None
        contiguous = arr.layout == "C"

        def codegen(context, builder, signature, args):
            a, i0, m = args
            src = context.make_array(arr)(context, builder, value=a)
            out = context.make_array(arr)(context, builder)
            intp = context.get_value_type(_types.intp)
            i0 = context.cast(builder, i0, signature.args[1], _types.intp)
            m = context.cast(builder, m, signature.args[2], _types.intp)
            out.meminfo = context.get_constant_null(_types.MemInfoPointer(arr.dtype))
            out.parent = context.get_constant_null(_types.pyobject)
            out.nitems = m
            out.itemsize = src.itemsize
            out.shape = _cgutils.pack_array(builder, [m], ty=intp)
            if contiguous:  # a constant stride, the element pointer advanced
                out.data = builder.gep(src.data, [i0])
                out.strides = _cgutils.pack_array(builder, [src.itemsize], ty=intp)
            else:  # the source's stride (a column of a matrix handed in by a caller)
                stride = _cgutils.unpack_tuple(builder, src.strides, 1)[0]
                offset = builder.mul(i0, stride)
                byte = _cgutils.voidptr_t
                out.data = builder.bitcast(
                    builder.gep(builder.bitcast(src.data, byte), [offset]), src.data.type)
                out.strides = src.strides
            return out._getvalue()

        return arr(arr, start, size), codegen

    @_intrinsic
    def _opaque(typingctx, value):
        """``value``, hidden from the compiler's optimiser (compiled code only).

        The structure-of-arrays kernels loop over the turbines (:func:`_soa_module_source`).
        A loop of a count known at compile time is unrolled in full before the compiler's
        loop vectoriser runs (and numba leaves the straight-line vectoriser off), so its
        statements stay scalar; a count the optimiser cannot see keeps the loop, which it
        then vectorises across the turbines.  An empty inline assembly statement returns
        the value unchanged.

        Parameters
        ----------
        typingctx : numba.core.typing.Context
            The typing context of numba (passed by numba, not by the caller).
        value : numba.types.Integer
            The value (a loop count).

        Returns
        -------
        tuple
            The signature and the code generator of the intrinsic (numba's protocol).
        """
        if not isinstance(value, _types.Integer):
            return None

        def codegen(context, builder, signature, args):
            v = context.cast(builder, args[0], signature.args[0], _types.intp)
            ty = context.get_value_type(_types.intp)
            return builder.asm(_ir.FunctionType(ty, [ty]), "", "=r,0", [v], False)

        return _types.intp(value), codegen

else:  # pragma: no cover - exercised only with WTCONTROL_NO_JIT=1

    def _opaque(value):
        """``value`` (JIT disabled).

        Parameters
        ----------
        value : int
            The value.

        Returns
        -------
        int
            ``value``.
        """
        return value

    def _window(arr, start, size):
        """``arr[start:start + size]`` (JIT disabled).

        Parameters
        ----------
        arr : numpy.ndarray
            A one-dimensional array.
        start : int
            The first value's index.
        size : int
            The view's length.

        Returns
        -------
        numpy.ndarray
            The view.
        """
        return arr[start:start + size]


@dataclass(frozen=True)
class FarmBlock:
    """The farm block and what the builder needs to know about it.

    Made by :func:`individual_farm`; :func:`wtcontrol.models.island.build_island` connects
    ``block`` and names the farm's states and monitors with :meth:`state_name`.

    Parameters
    ----------
    block : control.NonlinearIOSystem
        The farm as one wtcontrol block (:func:`wtcontrol.engine.spec.make_block`): inputs
        ``t1_v`` ... ``t{n}_v`` [m/s] (and ``f`` [pu]), outputs ``t{k}_<signal>`` and
        ``P_wind`` [MW].
    n : int
        Number of turbines [-].
    turbine_layout : Layout
        One turbine's layout (:class:`wtcontrol.engine.layout.Layout`): the order of its
        states and signals inside its slice of the farm's state and work vectors.
    turbine_states : tuple of str
        One turbine's state names (``rotor_omega`` ...).
    turbine_signals : tuple of str
        One turbine's output signals (``omega``, ``P_g`` ...).
    reads_f : bool
        True if the regulator reads the island frequency ``f``.
    """

    block: Any  #: the control.nlsys (a wtcontrol block)
    n: int  #: number of turbines
    turbine_layout: Layout  #: one turbine's layout (state and signal order inside a slice)
    turbine_states: tuple[str, ...]  #: one turbine's state names (``rotor_omega`` ...)
    turbine_signals: tuple[str, ...]  #: one turbine's output signals (``omega`` ...)
    reads_f: bool  #: the regulator reads the island frequency

    def state_name(self, k: int, name: str) -> str:
        """The assembly's name of turbine ``k``'s state ``name``.

        Parameters
        ----------
        k : int
            The turbine, 1-based (1 ... ``n``).
        name : str
            One of :attr:`turbine_states` (``rotor_omega``).

        Returns
        -------
        str
            ``farm_t{k}_{name}`` (``farm_t3_rotor_omega``).
        """
        return f"farm_t{k}_{name}"


def _sizes(*names_sizes) -> list[str]:
    """Source lines of a farm kernel's size check of its arrays ``(name, size)`` (an
    :class:`AssemblyError` on any other size), then each array as a view of its size
    (``window``): the turbines' slices of them are then of constant extent, their bounds
    folded at compile time."""
    checks = " or ".join(f"{a}.size != {m}" for a, m in names_sizes)
    return [f"    if {checks}:",
            "        raise AssemblyError(\"the farm's kernel was given an array of "
            "another size than its layout's\")",
            *(f"    {a} = window({a}, 0, {m})" for a, m in names_sizes)]


def _header(kind: str, imports: list[str], sig_idx: list[int]) -> list[str]:
    """Source lines opening a generated farm module: its title (``kind`` after the
    generator's name), the imports every farm module has, ``imports``, then ``SIG``
    (the turbine's signals the farm outputs, ``sig_idx``)."""
    return [
        f"# Generated by wtcontrol.models.farm{kind} -- do not edit.",
        "import numpy as np",
        "from wtcontrol.runtime.jit import kernel",
        "from wtcontrol.engine.layout import AssemblyError",
        "from wtcontrol.models.farm import _window as window",
        *imports,
        "",
        f"SIG = np.array({sig_idx!r}, dtype=np.int64)",
        "",
        "",
    ]


def _module_source(sub_modname: str, nx: int, nu: int, nw: int, sig_idx: list[int],
                   i_pg: int, reads_f: bool, n: int, n_params: int) -> str:
    """The farm's kernels.  The output kernel evaluates each turbine's signals into that
    turbine's work vector, kept in the block's scratch (``BlockSpec.scratch``: n x ``nw``
    values after the ``n * ny + 1`` outputs); the update kernel takes the work vectors from
    there and runs only the turbines' update statements (``updates_i``), so every turbine's
    outputs are evaluated once per right-hand side, not twice.  ``farm_output_rhs`` is the
    output kernel the right-hand side calls (``BlockSpec.rhs_output``): the work vectors and
    ``P_wind`` only, without copying each turbine's signals into the block's outputs, which
    no other block reads; the output grid calls it too and reads each turbine's signals in
    its work vector (``BlockSpec.rhs_output_at``).  The two are one generator's
    (``copy_signals``): the same statements in the same order, less the copies.

    Each kernel checks its arrays' sizes once (an :class:`AssemblyError` otherwise) and
    takes them, and each turbine's parts of them, as views of those sizes (``_window``):
    every slice the turbine's inlined kernels take of a view is then of constant bounds,
    folded by the compiler, where numpy slices of run-time length clamp each bound on
    every call (one right-hand side of the 20-turbine farm ~0.75x the time,
    ``benchmarks/README.md``; the same arithmetic, bit for bit)."""
    ny = len(sig_idx)
    s0 = n * ny + 1  # first scratch value in the output kernel's y

    nuf = n + (1 if reads_f else 0)  # the farm's inputs
    npf = n_params + 1  # the turbine's packed parameters and wf_s_turbine
    nyf = s0 + n * nw + nu  # the outputs, the work vectors, the turbine's inputs

    def output_kernel(name: str, copy_signals: bool) -> list[str]:
        # copy_signals: each turbine's signals also into the block's outputs (farm_output);
        # without (farm_output_rhs) the same statements in the same order, less the copies
        return [
            "@kernel",
            f"def {name}(x, u, p, y):",
            *(["    # farm_output for the right-hand side and the output grid: the work",
               "    # vectors and P_wind only (no block reads the turbines' signals as",
               "    # outputs; the output grid reads them in the work vectors,",
               "    # BlockSpec.rhs_output_at)"] if not copy_signals else []),
            *_sizes(("x", n * nx), ("u", nuf), ("p", npf), ("y", nyf)),
            # the turbine's inputs (its wind, the island frequency) in the scratch's last
            # values: a view of y, not an array allocated per call
            f"    ut = window(y, {nyf - nu}, {nu})",
            *([f"    ut[1] = u[{n}]"] if reads_f else []),
            "    total = 0.0",
            f"    for k in range({n}):",
            "        ut[0] = u[k]",
            f"        w = window(y, {s0} + k * {nw}, {nw})",
            f"        _turbine_outputs(window(x, k * {nx}, {nx}), ut, p, w)",
            *([f"        for j in range({ny}):",
               f"            y[k * {ny} + j] = w[SIG[j]]"] if copy_signals else []),
            f"        total += w[{sig_idx[i_pg]}]",
            f"    y[{n * ny}] = p[{npf - 1}] * total",
            "",
            "",
        ]

    lines = [
        *_header("", [
            # the turbine's kernels inlined into the loops (inline_kernel)
            f"from {sub_modname} import outputs_i as _turbine_outputs",
            f"from {sub_modname} import updates_i as _turbine_updates"], sig_idx),
        *output_kernel("farm_output", True),
        *output_kernel("farm_output_rhs", False),
        "@kernel",
        "def farm_update(x, s, p, dx):",
        "    # s: the turbines' work vectors, as farm_output left them",
        *_sizes(("x", n * nx), ("s", n * nw + nu), ("p", npf), ("dx", n * nx)),
        f"    for k in range({n}):",
        f"        _turbine_updates(window(x, k * {nx}, {nx}), window(s, k * {nw}, {nw}), "
        f"p, window(dx, k * {nx}, {nx}))",
    ]
    return "\n".join(lines) + "\n"


def _soa_rows(nx: int, nu: int, nw: int) -> tuple[int, int, int, int, int]:
    """The rows of the farm's structure-of-arrays scratch (:func:`_soa_module_source`): each
    turbine's work vector's values, then its state's, its inputs', its derivative's, then
    the locals that live across the loops: (W0, X0, U0, DX0, L0)."""
    return 0, nw, nw + nx, nw + nx + nu, nw + nx + nu + nx


def _soa_module_source(sub_mod, nx: int, nu: int, nw: int, sig_idx: list[int], i_pg: int,
                       reads_f: bool, n: int, n_params: int):
    """The farm's kernels with the turbines laid out by value (structure of arrays), or
    None where the turbine's statements are not of the form that takes
    (:func:`wtcontrol.engine.soa.soa_body`).

    The kernels' contract is :func:`_module_source`'s (the output kernel leaves the work
    vectors and ``P_wind``, the update kernel reads them), with another scratch: ``n`` x
    (``nw + nx + nu + nx`` + the locals) values, turbine ``k``'s value ``j`` of its work
    vector at ``j * n + k`` (then the state, the inputs and the derivative, copied in and
    out once a call, and the locals that live from one loop to the next).  Each of the
    turbine's statements runs for all ``n`` turbines in a loop over them, the loops of
    plain arithmetic vectorised across turbines by the compiler; the same statements on
    the same values in the same order for each turbine, so the same results bit for bit
    (``tests/test_farm.py``).  Returns (source, scratch size)."""
    from ..engine.soa import soa_body

    W0, X0, U0, DX0, L0 = _soa_rows(nx, nu, nw)
    outs = soa_body(sub_mod.outputs, {"x": X0, "u": U0, "w": W0}, n, L0, "n_")
    upds = soa_body(sub_mod.updates, {"x": X0, "w": W0, "dx": DX0}, n, L0, "n_")
    if outs is None or upds is None:
        return None
    ny = len(sig_idx)
    s0 = n * ny + 1
    ns = (L0 + max(outs.rows, upds.rows)) * n  # the scratch
    nuf = n + (1 if reads_f else 0)
    npf = n_params + 1
    nyf = s0 + ns
    sub = sub_mod.__name__

    def state_in() -> list[str]:
        return [f"    for i_ in range({nx}):",
                f"        for k_ in range({n}):",
                f"            t_[{X0 * n} + i_ * {n} + k_] = x[k_ * {nx} + i_]"]

    def output_kernel(name: str, copy_signals: bool) -> list[str]:
        return [
            "@kernel",
            f"def {name}(x, u, p, y):",
            *_sizes(("x", n * nx), ("u", nuf), ("p", npf), ("y", nyf)),
            f"    t_ = window(y, {s0}, {ns})",
            f"    n_ = opaque({n})",
            *state_in(),
            f"    for k_ in range({n}):",
            f"        t_[{U0 * n} + k_] = u[k_]",
            *([f"        t_[{(U0 + 1) * n} + k_] = u[{n}]"] if reads_f else []),
            *outs.lines,
            *([f"    for k_ in range({n}):",
               f"        for j_ in range({ny}):",
               f"            y[k_ * {ny} + j_] = t_[({W0} + SIG[j_]) * {n} + k_]"]
              if copy_signals else []),
            "    total = 0.0",  # in the turbines' order, as the turbine-by-turbine loop
            f"    for k_ in range({n}):",
            f"        total += t_[{(W0 + sig_idx[i_pg]) * n} + k_]",
            f"    y[{n * ny}] = p[{npf - 1}] * total",
            "    return 0",
            "",
            "",
        ]

    imports = sorted(set(outs.imports) | set(upds.imports))
    lines = [
        *_header(" (the turbines by value)", [
            "from wtcontrol.models.farm import _opaque as opaque",
            *(f"from {sub} import {g}" for g in imports)], sig_idx),
        *output_kernel("farm_output", True),
        *output_kernel("farm_output_rhs", False),
        "@kernel",
        "def farm_update(x, s, p, dx):",
        "    # s: the scratch as farm_output left it at the same x (the turbines' work",
        "    # vectors and states by value)",
        *_sizes(("x", n * nx), ("s", ns), ("p", npf), ("dx", n * nx)),
        "    t_ = s",
        f"    n_ = opaque({n})",
        *upds.lines,
        f"    for i_ in range({nx}):",
        f"        for k_ in range({n}):",
        f"            dx[k_ * {nx} + i_] = t_[{DX0 * n} + i_ * {n} + k_]",
        "    return 0",
    ]
    return "\n".join(lines) + "\n", ns


def _rhs_output_at(n: int, ny: int, nw: int, sig_idx: list[int]) -> tuple[int, ...]:
    """Where ``farm_output_rhs`` leaves each of the farm's outputs in its ``y``: turbine
    ``k``'s signal ``j`` in turbine ``k``'s work vector (from ``n * ny + 1``, ``nw`` values
    each), at the signal's index there; ``P_wind`` at its own index ``n * ny``."""
    s0 = n * ny + 1
    return (*(s0 + k * nw + sig_idx[j] for k in range(n) for j in range(ny)), n * ny)


def individual_farm(cfg: TurbineConfig, regulator, n: int, s_farm_MVA: float, *,
                    turbine_major: bool = False) -> FarmBlock:
    """``n`` turbines under ``regulator`` as one block (thesis Sec. 3.3, Ch. 8; the module docstring).

    Inputs ``t1_v`` ... ``t{n}_v`` [m/s] (and ``f`` [pu] if the regulator reads it);
    outputs every signal of each turbine as ``t{k}_<signal>`` (``t3_omega``, ``t3_P_g`` on the
    turbine base, ``t3_beta`` ...) and ``P_wind`` = (S_farm / n) sum_k P_g,k [MW]; states
    ``farm_t{k}_<state>`` (``farm_t3_rotor_omega``); parameters the turbine's
    (``pitch_kp`` ..., shared) and ``wf_s_turbine`` [MVA] = S_farm / n.

    Parameters
    ----------
    cfg : TurbineConfig
        The turbine, controllers and regulator settings
        (:class:`wtcontrol.models.turbine.TurbineConfig`); every turbine is built from it as
        one turbine (its ``farm`` flag is ignored).
    regulator : str or control.InputOutputSystem
        The regulator as :func:`wtcontrol.models.turbine.turbine_blocks` takes it
        (:func:`wtcontrol.models.turbine.resolve_regulator`): one of ``"mppt"``,
        ``"f-reg"``, ``"p-reg"``, ``"c-reg"``; a user's regulator is refused.
    n : int
        Number of turbines, 1 to :data:`MAX_TURBINES`.
    s_farm_MVA : float
        The factor from the summed per-unit power to MW [MVA], positive: the builder passes
        the farm base times the generator efficiency (electrical power to the bus, as the
        aggregated farm's ``wf_s_base``).
    turbine_major : bool, optional
        True: the kernels run one turbine after another on its slices of the state
        (:func:`_module_source`); False (default): each statement for all turbines at once,
        laid out by value (:func:`_soa_module_source`), where the turbine's statements take
        that form.  The same results bit for bit either way.

    Returns
    -------
    FarmBlock
        The block and its layout facts.

    Raises
    ------
    ParameterError
        If ``regulator`` is a user's regulator, ``n`` is not an integer in 1 to
        :data:`MAX_TURBINES`, or ``s_farm_MVA`` is not positive.
    """
    if isinstance(regulator, UserRegulator):
        raise ParameterError("farm='individual' takes one of the regulators 'mppt', 'f-reg', "
                             "'p-reg', 'c-reg', not a user's regulator")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_TURBINES:
        raise ParameterError(f"n_turbines = {n!r}; need an integer 1-{MAX_TURBINES}")
    n = int(n)
    if not s_farm_MVA > 0:
        raise ParameterError(f"farm base must be positive, got {s_farm_MVA!r} MVA")
    one = turbine_blocks(replace(cfg, farm=False), regulator)
    sub_inputs = _external_inputs(["v"], regulator, ("f",))
    reads_f = "f" in sub_inputs
    params: dict[str, Any] = {}
    for b in one:
        params.update(b.params)
    lay = Layout(one, sub_inputs, params)
    from ..engine.fused import FusedSystem

    sub_mod = FusedSystem(lay).module  # one turbine's generated module (cached per regulator)
    signals = [s for s in lay.signal_names[len(sub_inputs):]]
    sig_idx = [lay.sig_index[s] for s in signals]
    ny = len(signals)
    soa = None if turbine_major else _soa_module_source(
        sub_mod, lay.nx, len(sub_inputs), lay.nw, sig_idx, signals.index("P_g"), reads_f, n,
        lay.np)
    if soa is not None:  # the turbines by value (structure of arrays)
        src, scratch = soa
        at = (*(n * ny + 1 + sig_idx[j] * n + k for k in range(n) for j in range(ny)), n * ny)
    else:  # turbine after turbine
        src = _module_source(sub_mod.__name__, lay.nx, len(sub_inputs), lay.nw, sig_idx,
                             signals.index("P_g"), reads_f, n, lay.np)
        scratch = n * lay.nw + len(sub_inputs)
        at = _rhs_output_at(n, ny, lay.nw, sig_idx)
    mod = load_generated(src)
    spec = BlockSpec(
        name="farm",
        update=mod.farm_update,
        output=mod.farm_output,
        states=tuple(f"t{k}_{s}" for k in range(1, n + 1) for s in lay.state_names),
        inputs=tuple(f"t{k}_v" for k in range(1, n + 1)) + (("f",) if reads_f else ()),
        outputs=tuple(f"t{k}_{s}" for k in range(1, n + 1) for s in signals) + ("P_wind",),
        param_keys=(*lay.param_keys, "wf_s_turbine"),
        feedthrough=True,
        scratch=scratch,
        rhs_output=mod.farm_output_rhs,
        rhs_outputs=(n * len(signals),),  # P_wind
        # farm_output_rhs leaves turbine k's signal j in turbine k's work vector, P_wind
        # in its place
        rhs_output_at=at,
    )
    block = make_block(spec, {**params, "wf_s_turbine": float(s_farm_MVA) / n})
    return FarmBlock(block, n, lay, tuple(lay.state_names), tuple(signals), reads_f)
