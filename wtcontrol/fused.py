"""The fused fast path: one right-hand side that evaluates every block once, in order.

python-control's interconnected system resolves the static connections on every
right-hand-side call (each output function runs several times per call; PERFORMANCE.md:
~150 of ~210 us).  Here the connection structure is resolved once, when the system is
assembled: blocks without feedthrough give their outputs from their states, blocks with
feedthrough follow in dependency order (an algebraic loop is an error), then every block's
update runs on its gathered inputs.  The same compiled kernels as the blocks are called.

Two forms:

* :func:`fused_nlsys` -- a ``control.nlsys`` with the interconnected system's states,
  inputs, outputs and params: simulation, ``find_operating_point`` and ``linearize``
  work on it unchanged.
* :class:`FusedSystem` -- the compiled right-hand side, input interpolation and output
  evaluation generated as a real module (so numba can cache it on disk) for
  :func:`wtcontrol.simulation.simulate`'s fast path.

The fast path's integrators -- :func:`dp5` (Dormand-Prince 5(4) with dense output,
terminal monitors and a stiffness test), the default Bogacki-Shampine 3(2) of
:mod:`wtcontrol.bs23` and the Rosenbrock-W of :mod:`wtcontrol.rosenbrock`, all with this
signature -- and the finite-difference Jacobian :func:`jac_fd` are compiled once for every
assembly: they take the generated module's ``rhs_c`` as a numba
first-class function (a plain dispatcher argument would make numba compile, and not cache,
a copy per assembly).
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys as _sys
from dataclasses import dataclass, replace

import control as ct
import numpy as np

from ._jit import JIT, kernel
from .aero import _locate
from .blocks._base import BlockSpec, pack, spec_of
from .cache import cache_dir

__all__ = ["Layout", "FusedSystem", "fused_nlsys", "AssemblyError"]


class AssemblyError(ValueError):
    """Blocks that cannot be connected: unconnected input, duplicate output, algebraic loop."""


@dataclass(frozen=True)
class _Slot:
    spec: BlockSpec
    x0: int  # first state index
    nx: int
    so: int  # first output signal index
    ib: int  # first input-buffer index in the work array
    srcs: tuple[int, ...]  # signal index feeding each input
    p0: int  # first parameter index
    p1: int
    #: a block with scratch (BlockSpec.scratch) writes its outputs and scratch into
    #: w[sc : sc + len(outputs) + scratch] (after the input buffers), and the outputs are
    #: copied from there to their signal slots w[so : so + len(outputs)]
    sc: int = -1


class Layout:
    """Resolved structure of a set of blocks with named external inputs.

    Signals: external inputs first, then each block's outputs in block order.  The work
    array ``w`` holds the signals followed by each block's input buffer.
    """

    def __init__(self, blocks, inputs, params):
        self.inputs = list(inputs)
        specs = [spec_of(b) for b in blocks]
        self.block_names = [s.name for s in specs]
        if len(set(self.block_names)) != len(specs):
            raise AssemblyError(f"duplicate block names: {self.block_names}")
        sig_index = {name: i for i, name in enumerate(self.inputs)}
        producer = {name: "external input" for name in self.inputs}
        nsig = len(self.inputs)
        out_start = []
        for s in specs:
            out_start.append(nsig)
            for j, name in enumerate(s.outputs):
                if name in sig_index:
                    raise AssemblyError(
                        f"signal {name!r} is produced by both {producer[name]} and block "
                        f"{s.name!r}")
                sig_index[name] = nsig + j
                producer[name] = f"block {s.name!r}"
            nsig += len(s.outputs)
        self.signal_names = [None] * nsig
        for name, i in sig_index.items():
            self.signal_names[i] = name
        self.sig_index = sig_index
        self.nsig = nsig
        # parameter vector: each block's keys in order
        self.param_keys: list[str] = []
        slots = []
        x0 = 0
        ib = nsig
        p0 = 0
        for s, so in zip(specs, out_start, strict=True):
            srcs = []
            for name in s.inputs:
                if name not in sig_index:
                    raise AssemblyError(
                        f"input {name!r} of block {s.name!r} is not connected: no block "
                        f"produces it and it is not an external input")
                srcs.append(sig_index[name])
            plen = len(pack(params, s.param_keys))
            slots.append(_Slot(s, x0, len(s.states), so, ib, tuple(srcs), p0, p0 + plen))
            self.param_keys.extend(s.param_keys)
            x0 += len(s.states)
            ib += len(s.inputs)
            p0 += plen
        for k, sl in enumerate(slots):  # the scratch regions, after the input buffers
            if sl.spec.scratch:
                slots[k] = replace(sl, sc=ib)
                ib += len(sl.spec.outputs) + sl.spec.scratch
        self.nx = x0
        self.nw = ib
        self.np = p0
        self.slots = slots
        self.state_names = [f"{s.name}_{st}" for s in specs for st in s.states]
        # evaluation order: non-feedthrough outputs, then feedthrough in dependency order
        ft = [sl for sl in slots if sl.spec.feedthrough]
        ready = set(range(len(self.inputs)))
        for sl in slots:
            if not sl.spec.feedthrough:
                ready.update(range(sl.so, sl.so + len(sl.spec.outputs)))
        order = []
        pending = list(ft)
        while pending:
            progressed = False
            for sl in list(pending):
                if all(src in ready for src in sl.srcs):
                    order.append(sl)
                    ready.update(range(sl.so, sl.so + len(sl.spec.outputs)))
                    pending.remove(sl)
                    progressed = True
            if not progressed:
                names = [sl.spec.name for sl in pending]
                raise AssemblyError(f"algebraic loop through blocks {names}")
        self.ft_order = order
        self.nft = [sl for sl in slots if not sl.spec.feedthrough]
        #: blocks whose kernels are plain Python (a user's nlsys): no generated module
        self.python_blocks = [s.name for s in specs if not s.compiled]

    @property
    def compilable(self) -> bool:
        """True if every block has compiled kernels (the generated fast path exists)."""
        return not self.python_blocks

    def pack_params(self, params) -> np.ndarray:
        """Global parameter vector from a python-control params dict."""
        return pack(params, self.param_keys)

    # -- plain-Python evaluation (used by fused_nlsys when JIT is off, and for checks) --
    def outputs_into(self, x, u, p, w):
        w[: len(self.inputs)] = u

        def output(sl):
            no = len(sl.spec.outputs)
            if sl.spec.scratch:
                sl.spec.output(x[sl.x0:sl.x0 + sl.nx], w[sl.ib:sl.ib + len(sl.srcs)],
                               p[sl.p0:sl.p1], w[sl.sc:sl.sc + no + sl.spec.scratch])
                w[sl.so:sl.so + no] = w[sl.sc:sl.sc + no]
            else:
                sl.spec.output(x[sl.x0:sl.x0 + sl.nx], w[sl.ib:sl.ib + len(sl.srcs)],
                               p[sl.p0:sl.p1], w[sl.so:sl.so + no])

        for sl in self.nft:
            output(sl)
        for sl in self.ft_order:
            for j, src in enumerate(sl.srcs):
                w[sl.ib + j] = w[src]
            output(sl)

    def rhs_into(self, x, u, p, w, dx):
        self.outputs_into(x, u, p, w)
        for sl in self.slots:
            if sl.nx == 0:
                continue
            if sl.spec.scratch:
                a = sl.sc + len(sl.spec.outputs)
                sl.spec.update(x[sl.x0:sl.x0 + sl.nx], w[a:a + sl.spec.scratch],
                               p[sl.p0:sl.p1], dx[sl.x0:sl.x0 + sl.nx])
                continue
            for j, src in enumerate(sl.srcs):
                w[sl.ib + j] = w[src]
            sl.spec.update(x[sl.x0:sl.x0 + sl.nx], w[sl.ib:sl.ib + len(sl.srcs)],
                           p[sl.p0:sl.p1], dx[sl.x0:sl.x0 + sl.nx])

    # -- code generation ------------------------------------------------------------------
    def source(self) -> str:
        """Python source of the fused module (compiled by numba when JIT is on)."""
        lines = [
            "# Generated by wtcontrol.fused -- do not edit.",
            "import numpy as np",
            "from wtcontrol._jit import borrow, inline_kernel, kernel",
            "from wtcontrol.fused import interp_rows, typed_rhs",
        ]
        imported = {}
        for sl in self.slots:
            for role in ("update", "output"):
                fn = getattr(sl.spec, role)
                if fn is None:
                    continue
                py = getattr(fn, "py_func", fn)
                alias = f"_{py.__module__.replace('.', '_')}_{py.__name__}"
                if alias not in imported:
                    imported[alias] = (py.__module__, py.__name__)
                    # inlined into rhs/outputs: no call and no reference counting per
                    # slice (inline_kernel)
                    lines.append(f"from {py.__module__} import {py.__name__} as _k{alias}")
                    lines.append(f"{alias} = inline_kernel(_k{alias})")

        def alias_of(fn):
            py = getattr(fn, "py_func", fn)
            return f"_{py.__module__.replace('.', '_')}_{py.__name__}"

        def call(sl, role, target):
            fn = getattr(sl.spec, role)
            ni = len(sl.srcs)
            u = f"w[{sl.ib}:{sl.ib + ni}]"
            no, ns = len(sl.spec.outputs), sl.spec.scratch
            if ns and role == "update":  # the scratch its output left, for the inputs
                u = f"w[{sl.sc + no}:{sl.sc + no + ns}]"
            return f"    {alias_of(fn)}(x[{sl.x0}:{sl.x0 + sl.nx}], {u}, p[{sl.p0}:{sl.p1}], {target})"

        def output(sl):
            no, ns = len(sl.spec.outputs), sl.spec.scratch
            if not ns:
                return [call(sl, "output", f"w[{sl.so}:{sl.so + no}]")]
            return [call(sl, "output", f"w[{sl.sc}:{sl.sc + no + ns}]"),
                    f"    for j in range({no}):",
                    f"        w[{sl.so} + j] = w[{sl.sc} + j]"]

        def gather(sl):
            return [f"    w[{sl.ib + j}] = w[{src}]" for j, src in enumerate(sl.srcs)]

        # The block kernels are inlined (inline_kernel) into two compiled functions only:
        # ``outputs`` and ``rhs_c`` (which repeats the output statements, so that no call
        # and no slice reference count separates them); everything else calls these two.
        # ``outputs_i`` and ``updates_i`` (rhs_c without the output statements) are
        # inlinable forms for a module that calls this one in a loop (wtcontrol.farm),
        # compiled only there.
        out_body = [f"    w[{i}] = u[{i}]" for i in range(len(self.inputs))]
        for sl in self.nft:
            out_body += output(sl)
        for sl in self.ft_order:
            out_body += gather(sl)
            out_body += output(sl)
        upd_body = []
        for sl in self.slots:
            if sl.nx == 0:
                continue
            if not sl.spec.feedthrough and not sl.spec.scratch:
                upd_body += gather(sl)
            upd_body.append(call(sl, "update", f"dx[{sl.x0}:{sl.x0 + sl.nx}]"))
        # every slice below is of a borrowed array (wtcontrol._jit.borrow): no reference
        # counting per slice
        brw = "    x, u, p, w = borrow(x), borrow(u), borrow(p), borrow(w)"
        body = ["@kernel", "def outputs(x, u, p, w):", brw, *out_body, "    return 0"]
        body += ["", "", "@typed_rhs", "def rhs_c(x, u, p, w, dx):", brw,
                 "    dx = borrow(dx)", *out_body, *upd_body,
                 "    return 0",
                 "", "", "rhs = rhs_c",
                 "outputs_i = inline_kernel(outputs)",
                 "", "",
                 "def updates(x, w, p, dx):",
                 "    # dx/dt from the signals that outputs(x, u, p, w) left in w",
                 "    x, w, p, dx = borrow(x), borrow(w), borrow(p), borrow(dx)",
                 *upd_body, "    return 0",
                 "", "",
                 "updates_i = inline_kernel(updates)"]
        nu = len(self.inputs)
        body += [
            "", "",
            "@kernel",
            "def rhs_t(t, x, tu, U, p, w):",
            f"    u = np.empty({nu})",
            "    interp_rows(t, tu, U, u)",
            f"    dx = np.empty({self.nx})",
            "    rhs(x, u, p, w, dx)",
            "    return dx",
            "", "",
            "@kernel",
            "def jac_t(t, x, tu, U, p, w):",
            "    # fd_partials_into's relative-step rule spelled out (see FusedSystem.jac_t)",
            f"    u = np.empty({nu})",
            "    interp_rows(t, tu, U, u)",
            f"    f0 = np.empty({self.nx})",
            "    rhs(x, u, p, w, f0)",
            f"    fj = np.empty({self.nx})",
            "    xj = x.copy()",
            f"    J = np.empty(({self.nx}, {self.nx}))",
            f"    for j in range({self.nx}):",
            "        h = 1.4901161193847656e-08 * max(1.0, abs(x[j]))",
            "        xj[j] = x[j] + h",
            "        h = xj[j] - x[j]",
            "        rhs(xj, u, p, w, fj)",
            "        J[:, j] = (fj - f0) / h",
            "        xj[j] = x[j]",
            "    return J",
            "", "",
            "@kernel",
            "def outputs_grid(T, X, tu, U, p, w, sig_idx):",
            "    Y = np.empty((sig_idx.size, T.size))",
            f"    u = np.empty({nu})",
            f"    xk = np.empty({self.nx})",
            "    for k in range(T.size):",
            "        interp_rows(T[k], tu, U, u)",
            f"        for i in range({self.nx}):",
            "            xk[i] = X[i, k]",
            "        outputs(xk, u, p, w)",
            "        for j in range(sig_idx.size):",
            "            Y[j, k] = w[sig_idx[j]]",
            "    return Y",
        ]
        return "\n".join(lines + ["", ""] + body) + "\n"


@kernel
def _rows_at(lo, t, tu, U, out):
    """Each row of ``U`` at time ``t``: linear on the interval ``lo`` (tu[lo] <= t <
    tu[lo + 1]), held constant outside [tu[0], tu[-1]]."""
    n = tu.size
    if t <= tu[0]:
        for i in range(U.shape[0]):
            out[i] = U[i, 0]
    elif t >= tu[n - 1]:
        for i in range(U.shape[0]):
            out[i] = U[i, n - 1]
    else:
        hi = lo + 1
        a = (t - tu[lo]) / (tu[hi] - tu[lo])
        for i in range(U.shape[0]):
            out[i] = U[i, lo] + a * (U[i, hi] - U[i, lo])


@kernel
def interp_rows(t, tu, U, out):
    """Linear interpolation of each row of ``U`` (sampled at ``tu``) at time ``t``;
    held constant outside [tu[0], tu[-1]]."""
    _rows_at(_locate(tu, tu.size, t), t, tu, U, out)


@kernel
def interp_rows_from(lo, t, tu, U, out):
    """:func:`interp_rows` with the search started at ``lo`` (the interval of the previous
    call): returns the interval used, for the next call.  An integrator's stages move
    forward a fraction of a sample at a time, so the interval is found in a step or two
    instead of a bisection of the whole record (which also mispredicts its branches); the
    interval, hence the value, is the one :func:`interp_rows` finds."""
    n = tu.size
    if t <= tu[0]:
        lo = 0
    elif t < tu[n - 1]:
        if lo > n - 2:
            lo = n - 2
        while lo > 0 and tu[lo] > t:
            lo -= 1
        while tu[lo + 1] <= t:
            lo += 1
    _rows_at(lo, t, tu, U, out)
    return lo


@kernel
def interp_row(t, tu, U, i):
    """Row ``i`` of ``U`` at time ``t``, as :func:`interp_rows` computes it."""
    n = tu.size
    if t <= tu[0]:
        return U[i, 0]
    if t >= tu[n - 1]:
        return U[i, n - 1]
    lo = _locate(tu, n, t)
    hi = lo + 1
    a = (t - tu[lo]) / (tu[hi] - tu[lo])
    return U[i, lo] + a * (U[i, hi] - U[i, lo])


# ------------------------------------------------------------------------------------------
# The compiled integrator (one for every assembly: it calls the assembly's right-hand side
# through a first-class function, so numba compiles and caches it once per machine)
# ------------------------------------------------------------------------------------------
if JIT:
    import numba
    from numba import types as _nt

    _F1, _F2, _I1 = _nt.float64[::1], _nt.float64[:, ::1], _nt.int64[::1]
    #: signature of a generated module's ``rhs_c(x, u, p, w, dx)``
    RHS_SIG = _nt.int64(_F1, _F1, _F1, _F1, _F1)
    _RHS = _nt.FunctionType(RHS_SIG)
    _SIGS = {
        "jac": _F2(_RHS, _nt.float64, _F1, _F1, _F2, _F1, _F1),
        "lin": _F2(_RHS, _F1, _F1, _F1, _F1, _I1, _nt.int64, _nt.float64),
        "dp5": _nt.Tuple((_nt.int64, _nt.int64, _nt.float64, _nt.int64, _nt.float64,
                          _nt.int64, _nt.int64, _nt.int64))(
            _RHS, _nt.float64, _nt.float64, _F1, _F1, _F2, _F1, _F1, _F1, _nt.float64,
            _nt.float64, _nt.float64, _nt.float64, _I1, _I1, _F1, _F1, _F2, _F1, _F1),
    }

    class _Lazy:
        """A kernel with an explicit signature, compiled (or loaded from numba's disk
        cache) on its first call rather than when wtcontrol is imported: a command that
        never runs it -- the Rosenbrock integrator when DP5 is used, the integrators in
        ``wtcontrol stability`` -- does not pay for it (issue 13, item 4)."""

        def __init__(self, sig, func):
            self.sig = sig
            self.py_func = func
            self.__doc__ = func.__doc__
            self.__name__ = func.__name__
            self._disp = None

        #: the name under which a helper process may compile it (:mod:`wtcontrol._precompile`)
        precompiled_as: str | None = None

        @property
        def dispatcher(self):
            if self._disp is None:
                name = self.precompiled_as
                if name:  # a helper compiling it into the cache: load its work
                    from . import _precompile

                    _precompile.wait(name)
                self._disp = numba.njit(self.sig, cache=True, nogil=True)(self.py_func)
                if name:
                    _precompile.mark(name)
            return self._disp

        def __call__(self, *args):
            return self.dispatcher(*args)

    def _typed(name):
        return lambda func: _Lazy(_SIGS[name], func)

    def typed_rhs(func):
        """Compile a generated ``rhs_c`` with :data:`RHS_SIG` (eagerly, cached)."""
        return numba.njit(RHS_SIG, cache=True, nogil=True)(func)
else:  # pragma: no cover - WTCONTROL_NO_JIT=1
    RHS_SIG = None

    def _typed(name):
        return lambda func: func

    def typed_rhs(func):
        return func


# Dormand-Prince 5(4) with FSAL, the 4th-order continuous extension, SciPy's error norm
# (RMS of err / (atol + rtol max(|x|, |x_new|))) with Gustafsson's PI step control (Hairer's
# dopri5, beta 0.04; factors 0.2-10, safety 0.9), terminal monitors located by bisection on
# the continuous extension, and Hairer's stiffness test (h |lambda| estimated from the last
# two stages: 15 hits in a row with steps below ``stiff_step`` mean the problem is stiff
# and the caller hands the rest of the segment to an implicit method).
# dp5 returns (status, n_out, t, event, t_event, nfev, naccept, nreject): status 0 reached
# t1, 1 terminal monitor ``event`` at ``t_event``, 2 stiff at ``t``, -1 step size too small
# (or the state not finite).  X_out[:, :n_out] holds the state at t_eval[:n_out]; x_end the
# state at t, x_event the state at the event.

#: Gustafsson PI step control exponent (Hairer's dopri5 default)
PI_BETA = 0.04
DP_C = np.array([0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0])
DP_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0],
])
DP_B = np.array([35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0,
                 11.0 / 84.0])
DP_E = np.array([-71.0 / 57600.0, 0.0, 71.0 / 16695.0, -71.0 / 1920.0, 17253.0 / 339200.0,
                 -22.0 / 525.0, 1.0 / 40.0])
DP_P = np.array([
    [1.0, -8048581381.0 / 2820520608.0, 8663915743.0 / 2820520608.0,
     -12715105075.0 / 11282082432.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200.0 / 32700410799.0, -68118460800.0 / 10900136933.0,
     87487479700.0 / 32700410799.0],
    [0.0, -1754552775.0 / 470086768.0, 14199869525.0 / 1410260304.0,
     -10690763975.0 / 1880347072.0],
    [0.0, 127303824393.0 / 49829197408.0, -318862633887.0 / 49829197408.0,
     701980252875.0 / 199316789632.0],
    [0.0, -282668133.0 / 205662961.0, 2019193451.0 / 616988883.0,
     -1453857185.0 / 822651844.0],
    [0.0, 40617522.0 / 29380423.0, -110615467.0 / 29380423.0, 69997945.0 / 29380423.0],
])


@kernel
def _rhs_at(rhs, t, x, tu, U, p, w, u, dx):
    interp_rows(t, tu, U, u)
    rhs(x, u, p, w, dx)


@kernel
def fd_partials_into(rhs, x, u, p, w, f0, y0, out_idx, ncol, h_abs, J, xj, uj, fj):
    """The package's one finite-difference Jacobian: one-sided differences of the fused
    right-hand side ``rhs(x, u, p, w, dx)`` and of the signals it leaves in ``w``.

    Column k < ``ncol`` differentiates with respect to z_k, z = (x, u); rows are dx/dt
    (``x.size``) then the signals ``w[out_idx]``: ``J = [[A, B], [C, D]]`` cut to ``ncol``
    columns.  ``f0``, ``y0`` are dx/dt and ``w[out_idx]`` at (x, u).  Step: ``h_abs`` if it
    is not 0 (python-control's ``linearize`` convention: an absolute step, negative for
    backward differences, the quotient divided by ``h_abs``), else sqrt(eps) max(1, |z_k|)
    divided by the step actually taken (scipy's rule).  ``xj``, ``uj``, ``fj`` are work
    buffers (``uj`` may be ``u`` itself when ``ncol <= x.size``).  Used by
    :func:`fd_jacobian_into` (the Rosenbrock integrator, :func:`jac_fd`), by
    :func:`linearize_fd` (:mod:`wtcontrol.linear`) and, as plain Python, for blocks
    that run Python functions."""
    nx = x.size
    ny = out_idx.size
    for i in range(nx):
        xj[i] = x[i]
    for i in range(u.size):
        uj[i] = u[i]
    for k in range(ncol):
        z = x[k] if k < nx else u[k - nx]
        if h_abs != 0.0:
            h = h_abs
            zp = z + h
        else:
            h = 1.4901161193847656e-08 * max(1.0, abs(z))
            zp = z + h
            h = zp - z
        if k < nx:
            xj[k] = zp
        else:
            uj[k - nx] = zp
        rhs(xj, uj, p, w, fj)
        for i in range(nx):
            J[i, k] = (fj[i] - f0[i]) / h
        for i in range(ny):
            J[nx + i, k] = (w[out_idx[i]] - y0[i]) / h
        if k < nx:
            xj[k] = x[k]
        else:
            uj[k - nx] = u[k - nx]


@kernel
def fd_jacobian_into(rhs, t, x, f0, tu, U, p, w, u, J, xj, fj):
    """Forward-difference Jacobian d rhs/dx at (t, x) into ``J``, given f0 = rhs(t, x); one
    right-hand side per state (``u``, ``xj``, ``fj`` are work buffers): the inputs
    interpolated at ``t``, then :func:`fd_partials_into` on the states.  Shared by
    :func:`jac_fd` and the Rosenbrock integrator (:mod:`wtcontrol.rosenbrock`)."""
    interp_rows(t, tu, U, u)
    fd_partials_into(rhs, x, u, p, w, f0, f0, np.empty(0, np.int64), x.size, 0.0, J, xj, u,
                     fj)


@_typed("jac")
def jac_fd(rhs, t, x, tu, U, p, w):
    u = np.empty(U.shape[0])
    n = x.size
    f0 = np.empty(n)
    _rhs_at(rhs, t, x, tu, U, p, w, u, f0)
    J = np.empty((n, n))
    fd_jacobian_into(rhs, t, x, f0, tu, U, p, w, u, J, np.empty(n), np.empty(n))
    return J


@_typed("lin")
def linearize_fd(rhs, x, u, p, w, out_idx, ncol, h_abs):
    """``[[A, B], [C, D]]`` (first ``ncol`` columns) of the fused system at (x, u) with the
    outputs ``w[out_idx]``, by :func:`fd_partials_into` (step ``h_abs``, 0 for the relative
    rule); compiled once for every assembly, called once per linearisation."""
    nx = x.size
    f0 = np.empty(nx)
    rhs(x, u, p, w, f0)
    y0 = np.empty(out_idx.size)
    for i in range(out_idx.size):
        y0[i] = w[out_idx[i]]
    J = np.empty((nx + out_idx.size, ncol))
    fd_partials_into(rhs, x, u, p, w, f0, y0, out_idx, ncol, h_abs, J, np.empty(nx),
                     np.empty(u.size), np.empty(nx))
    return J


@kernel
def _dense(i, theta, hh, x, K):
    # component i of the continuous extension at t + theta hh
    s = 0.0
    th = theta
    for m in range(4):
        c = 0.0
        for j in range(7):
            c += K[j, i] * DP_P[j, m]
        s += c * th
        th *= theta
    return x[i] + hh * s


@kernel
def _monitor(m, t, x, tu, U, u, mon_kind, mon_idx, mon_thr):
    if mon_kind[m] == 0:
        return x[mon_idx[m]] - mon_thr[m]
    # an input monitor interpolates its own row only (the individual farm has one per
    # turbine: all rows for each cost a quarter of its integration time)
    return interp_row(t, tu, U, mon_idx[m]) - mon_thr[m]


@kernel
def _initial_step(rhs, t0, t1, x, f0, tu, U, p, w, u, xs, f1, rtol, atol, max_step,
                  err_order):
    """The first step of an explicit embedded pair whose error estimate has order
    ``err_order`` (DP5 4, BS23 2): Hairer, Norsett & Wanner's rule, as SciPy's
    select_initial_step, from f0 = f(t0, x); one evaluation of f (into ``f1``, ``xs``
    scratch)."""
    n = x.size
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        sc = atol + abs(x[i]) * rtol
        d0 += (x[i] / sc) ** 2
        d1 += (f0[i] / sc) ** 2
    d0 = np.sqrt(d0 / n)
    d1 = np.sqrt(d1 / n)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, t1 - t0)
    for i in range(n):
        xs[i] = x[i] + h0 * f0[i]
    _rhs_at(rhs, t0 + h0, xs, tu, U, p, w, u, f1)
    d2 = 0.0
    for i in range(n):
        sc = atol + abs(x[i]) * rtol
        d2 += ((f1[i] - f0[i]) / sc) ** 2
    d2 = np.sqrt(d2 / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (err_order + 1.0))
    return min(100.0 * h0, h1, max_step)


@_typed("dp5")
def dp5(rhs, t0, t1, x0, tu, U, p, w, t_eval, rtol, atol, max_step, stiff_step, mon_kind,
        mon_idx, mon_thr, mon_dir, X_out, x_end, x_event):
    n = x0.size
    nmon = mon_kind.size
    u = np.empty(U.shape[0])
    K = np.empty((7, n))
    x = x0.copy()
    xs = np.empty(n)
    xn = np.empty(n)
    nfev = 0
    naccept = 0
    nreject = 0
    _rhs_at(rhs, t0, x, tu, U, p, w, u, K[0])
    nfev += 1
    h = _initial_step(rhs, t0, t1, x, K[0], tu, U, p, w, u, xs, K[1], rtol, atol, max_step,
                      4)
    nfev += 1
    g_old = np.empty(nmon)
    for m in range(nmon):
        g_old[m] = _monitor(m, t0, x, tu, U, u, mon_kind, mon_idx, mon_thr)
    k_out = 0
    while k_out < t_eval.size and t_eval[k_out] <= t0:
        for i in range(n):
            X_out[i, k_out] = x[i]
        k_out += 1
    t = t0
    err_old = 1e-4
    n_stiff = 0
    n_nonstiff = 0
    while t < t1:
        min_step = 10.0 * (np.nextafter(t, np.inf) - t)
        h = min(h, max_step)
        if h < min_step:
            h = min_step
        rejected = False
        while True:
            if h < min_step:
                for i in range(n):
                    x_end[i] = x[i]
                return -1, k_out, t, -1, t, nfev, naccept, nreject
            t_new = t + h
            if t_new > t1:
                t_new = t1
            hh = t_new - t
            for s in range(1, 6):
                for i in range(n):
                    acc = 0.0
                    for j in range(s):
                        acc += DP_A[s, j] * K[j, i]
                    xs[i] = x[i] + hh * acc
                _rhs_at(rhs, t + DP_C[s] * hh, xs, tu, U, p, w, u, K[s])
            for i in range(n):
                acc = 0.0
                for j in range(6):
                    acc += DP_B[j] * K[j, i]
                xn[i] = x[i] + hh * acc
            _rhs_at(rhs, t_new, xn, tu, U, p, w, u, K[6])
            nfev += 6
            err = 0.0
            for i in range(n):
                e = 0.0
                for j in range(7):
                    e += DP_E[j] * K[j, i]
                sc = atol + max(abs(x[i]), abs(xn[i])) * rtol
                err += (hh * e / sc) ** 2
            err = np.sqrt(err / n)
            if not np.isfinite(err):
                nreject += 1
                rejected = True
                h = 0.2 * hh
                continue
            if err < 1.0:
                # PI step-size control (Gustafsson; Hairer's dopri5 with beta = PI_BETA)
                if err == 0.0:
                    factor = 10.0
                else:
                    factor = 0.9 * err ** (-0.2 + 0.75 * PI_BETA) * err_old ** PI_BETA
                    factor = min(10.0, max(0.2, factor))
                if rejected:
                    factor = min(1.0, factor)
                err_old = max(err, 1e-4)
                h = hh * factor
                break
            nreject += 1
            rejected = True
            h = hh * max(0.2, 0.9 * err ** -0.2)
        naccept += 1
        # terminal monitors: the earliest crossing in the requested direction
        ev = -1
        th_ev = 2.0
        for m in range(nmon):
            g_new = _monitor(m, t_new, xn, tu, U, u, mon_kind, mon_idx, mon_thr)
            go = g_old[m]
            d = mon_dir[m]
            hit = ((d <= 0 and go > 0.0 and g_new <= 0.0)
                   or (d >= 0 and go < 0.0 and g_new >= 0.0))
            if hit:
                lo = 0.0
                hi = 1.0
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    if mon_kind[m] == 0:
                        gm = _dense(mon_idx[m], mid, hh, x, K) - mon_thr[m]
                    else:
                        gm = _monitor(m, t + mid * hh, x, tu, U, u, mon_kind, mon_idx,
                                      mon_thr)
                    if (gm > 0.0) == (go > 0.0) and gm != 0.0:
                        lo = mid
                    else:
                        hi = mid
                if hi < th_ev:
                    th_ev = hi
                    ev = m
            g_old[m] = g_new
        t_stop = t_new if ev < 0 else t + th_ev * hh
        while k_out < t_eval.size and t_eval[k_out] <= t_stop:
            theta = (t_eval[k_out] - t) / hh
            for i in range(n):
                X_out[i, k_out] = _dense(i, theta, hh, x, K)
            k_out += 1
        if ev >= 0:
            for i in range(n):
                x_event[i] = _dense(i, th_ev, hh, x, K)
                x_end[i] = x_event[i]
            return 1, k_out, t_stop, ev, t_stop, nfev, naccept, nreject
        # stiffness test (Hairer's dopri5): h |lambda| from the last two stages
        num = 0.0
        den = 0.0
        for i in range(n):
            num += (K[6, i] - K[5, i]) ** 2
            den += (xn[i] - xs[i]) ** 2
        hlam = hh * np.sqrt(num / den) if den > 0.0 else 0.0
        if hh < stiff_step and hlam > 3.25:
            n_nonstiff = 0
            n_stiff += 1
            if n_stiff == 15:
                for i in range(n):
                    x_end[i] = xn[i]
                return 2, k_out, t_new, -1, t_new, nfev, naccept, nreject
        else:
            n_nonstiff += 1
            if n_nonstiff == 6:
                n_stiff = 0
        for i in range(n):
            x[i] = xn[i]
            K[0, i] = K[6, i]
        t = t_new
    for i in range(n):
        x_end[i] = x[i]
    return 0, k_out, t, -1, t, nfev, naccept, nreject


def _load_generated(source: str):
    digest = hashlib.sha1(source.encode()).hexdigest()[:16]
    modname = f"wtcontrol_fused_{digest}"
    if modname in _sys.modules:
        return _sys.modules[modname]
    path = cache_dir("fused") / f"{modname}.py"
    if not path.exists() or path.read_text() != source:
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(source)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(modname, path)
    mod = importlib.util.module_from_spec(spec)
    _sys.modules[modname] = mod
    spec.loader.exec_module(mod)
    return mod


class FusedSystem:
    """Compiled fused right-hand side of an assembly (see module docstring)."""

    def __init__(self, layout: Layout):
        if not layout.compilable:
            raise AssemblyError(f"no compiled fast path: block(s) {layout.python_blocks} run "
                                "plain Python functions")
        self.layout = layout
        if JIT:
            # on a cold cache, BS23 compiles in a helper process while this one compiles
            # the generated right-hand side below (wtcontrol._precompile)
            from . import _precompile

            _precompile.start("bs23")
        self.module = _load_generated(layout.source())
        self.rhs = self.module.rhs
        self.outputs = self.module.outputs
        self.rhs_t = self.module.rhs_t
        self.outputs_grid = self.module.outputs_grid
        self.rhs_c = self.module.rhs_c

    def jac_t(self, t, x, tu, U, p, w) -> np.ndarray:
        """Finite-difference Jacobian d rhs / dx at time ``t`` (compiled in the generated
        module: cheap to call, for scipy's implicit methods).

        The one place the difference loop of :func:`fd_partials_into` is written out again
        (the same step rule and quotient, equal to the last bit: a test), because it must be:
        a generated function that passes its own right-hand side to the shared kernel
        cannot be cached by numba ("uses dynamic globals": every process would recompile
        it), and calling the shared kernel from Python (:meth:`jacobian`) costs ~90 us more
        per call for converting the right-hand side to a first-class function, while scipy's
        LSODA asks for ~2900 Jacobians in one 600-s island run (measured: +0.26 s on ~1 s).
        """
        return self.module.jac_t(float(t), np.ascontiguousarray(x, dtype=float), tu, U, p, w)

    def jacobian(self, t, x, tu, U, p, w) -> np.ndarray:
        """The same forward-difference Jacobian as :func:`jac_fd` (the same steps, the same
        numbers), as a loop in Python over the compiled right-hand side: ~0.1 ms, for
        one-off uses such as the step cap at each segment start -- and it compiles nothing
        beyond the right-hand side (the first run of a new user does not wait for
        :func:`jac_fd`'s compilation, issue 13, item 4)."""
        x = np.array(x, dtype=float)
        n = x.size
        u = np.empty(U.shape[0])
        interp_rows(float(t), tu, U, u)
        f0 = np.empty(n)
        fj = np.empty(n)
        self.rhs(x, u, p, w, f0)
        J = np.empty((n, n))
        xj = x.copy()
        for j in range(n):
            h = 1.4901161193847656e-08 * max(1.0, abs(x[j]))
            xj[j] = x[j] + h
            h = xj[j] - x[j]
            self.rhs(xj, u, p, w, fj)
            J[:, j] = (fj - f0) / h
            xj[j] = x[j]
        return J

    def dp5(self, *args):
        """The compiled integrator :func:`dp5` on this system's right-hand side."""
        return dp5(self.rhs_c, *args)

    def ros34pw2(self, *args):
        """The compiled Rosenbrock-W integrator (:mod:`wtcontrol.rosenbrock`) on this
        system's right-hand side (same arguments as :meth:`dp5`, ``stiff_step`` being the
        number of steps a Jacobian is reused)."""
        from .rosenbrock import ros34pw2

        return ros34pw2(self.rhs_c, *args)

    def bs23(self, *args):
        """The compiled Bogacki-Shampine 3(2) integrator (:mod:`wtcontrol.bs23`) on this
        system's right-hand side (same arguments as :meth:`dp5`)."""
        from .bs23 import bs23

        return bs23(self.rhs_c, *args)

    def work(self) -> np.ndarray:
        return np.zeros(self.layout.nw)


def fused_nlsys(layout: Layout, ios: ct.InterconnectedSystem, params: dict,
                compiled: FusedSystem | None = None, name: str | None = None):
    """A ``control.nlsys`` equal to ``ios`` but evaluated by the fused right-hand side.

    Same states, inputs, outputs and params as the interconnected system ``ios``; outputs
    are the named signals that ``ios`` exposes.
    """
    out_idx = np.array([layout.sig_index[n] for n in ios.output_labels], dtype=np.int64)
    nx, nw = layout.nx, layout.nw
    if compiled is None and JIT and layout.compilable:
        compiled = FusedSystem(layout)
    cache = {"id": None, "p": None, "ref": None}

    def _p(params):
        if cache["id"] != id(params):
            cache["p"] = layout.pack_params(params)
            cache["id"] = id(params)
            cache["ref"] = params  # keep alive so the id stays unique
        return cache["p"]

    if compiled is not None:
        rhs_c, out_c = compiled.rhs, compiled.outputs

        def updfcn(t, x, u, params):
            dx = np.empty(nx)
            # rhs_c is compiled for contiguous arrays only (solve_ivp's finite-difference
            # Jacobians pass columns of a matrix)
            rhs_c(np.ascontiguousarray(x, float), np.ascontiguousarray(u, float), _p(params),
                  np.zeros(nw), dx)
            return dx

        def outfcn(t, x, u, params):
            w = np.zeros(nw)
            out_c(np.asarray(x, float), np.asarray(u, float), _p(params), w)
            return w[out_idx]
    else:  # plain Python: WTCONTROL_NO_JIT=1, or a block without kernels (a user's nlsys)

        def updfcn(t, x, u, params):
            dx = np.empty(nx)
            layout.rhs_into(np.asarray(x, float), np.asarray(u, float), _p(params),
                            np.zeros(nw), dx)
            return dx

        def outfcn(t, x, u, params):
            w = np.zeros(nw)
            layout.outputs_into(np.asarray(x, float), np.asarray(u, float), _p(params), w)
            return w[out_idx]

    return ct.nlsys(updfcn, outfcn, name=name or f"{ios.name}_fused",
                    inputs=list(ios.input_labels), outputs=list(ios.output_labels),
                    states=list(ios.state_labels), params=dict(params))
