"""The resolved structure of a set of blocks and the code generation of the fused module."""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

import numpy as np

from ..core.errors import EXIT_INPUT, WtcontrolError
from .kernel_text import bound_lines, kernel_body
from .spec import BlockSpec, pack, spec_of

__all__ = ["Layout", "AssemblyError"]

#: an integer literal of a generated statement (an index or a count; never part of a name)
_INT = re.compile(r"\b\d+\b")
#: the fewest consecutive blocks with the same statements that become a loop (chosen: the
#: island's four or six hydro units; two calls cost little to compile twice)
_LOOP_MIN = 3


class AssemblyError(WtcontrolError, ValueError):
    """Blocks that cannot be connected: unconnected input, duplicate output, algebraic loop."""

    exit_code = EXIT_INPUT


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


class _Kernels:
    """The block kernels of one generated module: each call written out as the kernel's
    statements (:func:`wtcontrol.engine.kernel_text.kernel_body`: numba then compiles one
    flat function, without inlining a copy of the kernel at each call site), or, for a
    kernel whose statements cannot be taken from its source, a call of it inlined by numba
    (:func:`wtcontrol.runtime.jit.inline_kernel`).  ``header`` are the module's lines that
    import what the calls need."""

    def __init__(self):
        self.bodies: dict[str, object] = {}
        self.header: list[str] = []
        self._imported: set[str] = set()

    def call(self, fn, args) -> list[str]:
        """The statements of ``fn(*args)``, indented for a generated function's body."""
        py = getattr(fn, "py_func", fn)
        name = f"{py.__module__}.{py.__name__}"
        alias = f"_{py.__module__.replace('.', '_')}_{py.__name__}"
        if alias not in self.bodies:
            # each kernel's locals get a suffix of their own (the same at every call of
            # the kernel, so like blocks keep the same statements: _loops)
            body = self.bodies[alias] = kernel_body(py, f"k{len(self.bodies)}")
            if body is None:
                # no call and no reference counting per slice (inline_kernel)
                self.header += [f"from {py.__module__} import {py.__name__} as _k{alias}",
                                f"{alias} = inline_kernel(_k{alias})"]
            else:
                for mod, glob, al in body.imports:
                    if al not in self._imported:
                        self._imported.add(al)
                        self.header.append(f"from {mod} import {glob} as {al}")
        body = self.bodies[alias]
        if body is None:
            return [f"    {alias}({', '.join(args)})"]
        return [f"    # {name}", *("    " + ln for ln in bound_lines(body, args))]


def _grid_lines(nu: int, nx: int, evaluate: list[str], remap=()) -> list[str]:
    """Source lines of a generated module's output grid (``outputs_grid_into`` and its
    allocating wrapper ``outputs_grid``): at each output time the inputs interpolated from
    the previous time's interval (``interp_rows_from``: the same interval as
    ``interp_rows``'s bisection, so the same values bit for bit), the state copied, the
    output statements ``evaluate`` (a generated function's body on ``x``, ``u``, ``p``,
    ``w``, borrowed views) run and the signals ``sig_idx`` read from ``w``; ``remap`` are
    lines put before the loop.  ``Y`` (signals x times) is allocated by the caller: numpy's
    allocator backs a large array with huge pages, a fraction of the page faults."""
    return [
        "@kernel",
        "def outputs_grid_into(T, X, tu, U, p, w, sig_idx, Y):",
        f"    ua = np.empty({nu})",
        f"    xa = np.empty({nx})",
        "    Yb, u, x = borrow(Y), borrow(ua), borrow(xa)",
        "    T, X, tu, U = borrow(T), borrow(X), borrow(tu), borrow(U)",
        *remap,
        "    p, w, sig_idx = borrow(p), borrow(w), borrow(sig_idx)",
        "    lo = 0",
        "    for k in range(T.size):",
        "        lo = interp_rows_from(lo, T[k], tu, U, u)",
        f"        for i in range({nx}):",
        "            x[i] = X[i, k]",
        *("    " + ln for ln in evaluate),
        "        for j in range(sig_idx.size):",
        "            Yb[j, k] = w[sig_idx[j]]",
        "    return 0",
        "", "",
        "def outputs_grid(T, X, tu, U, p, w, sig_idx, Y=None):",
        "    if Y is None:",
        "        Y = np.empty((sig_idx.size, T.size))",
        "    outputs_grid_into(T, X, tu, U, p, w, sig_idx, Y)",
        "    return Y",
    ]


class Layout:
    """Resolved structure of a set of blocks with named external inputs.

    Signals: external inputs first, then each block's outputs in block order.  The work
    array ``w`` holds the signals followed by each block's input buffer.

    Parameters
    ----------
    blocks : sequence of control.NonlinearIOSystem
        Blocks made by :func:`wtcontrol.engine.spec.make_block`.
    inputs : sequence of str
        Names of the external input signals.
    params : Mapping
        Parameter values (sizes the parameter vector).

    Raises
    ------
    AssemblyError
        If two blocks share a name, a signal has two producers, an input is not connected,
        or the feedthrough blocks form an algebraic loop.
    KeyError
        If a block's parameter is missing from ``params``.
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
        """Global parameter vector from a python-control params dict.

        Parameters
        ----------
        params : Mapping
            Parameter name -> value.

        Returns
        -------
        numpy.ndarray
            Every block's keys in block order (:func:`wtcontrol.engine.spec.pack`).
        """
        return pack(params, self.param_keys)

    # -- plain-Python evaluation (used by fused_nlsys when JIT is off, and for checks) --
    def outputs_into(self, x, u, p, w):
        """Every signal at (x, u) into ``w``, in plain Python: the same order as the fused module.

        Parameters
        ----------
        x : numpy.ndarray
            State of the assembly (``nx`` values).
        u : numpy.ndarray
            External inputs, in the order of ``inputs``.
        p : numpy.ndarray
            Parameter vector (:meth:`pack_params`).
        w : numpy.ndarray
            Work array (``nw`` values): filled with the signals and the input buffers.
        """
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
        """The derivative dx/dt at (x, u) into ``dx``, in plain Python (outputs, then updates).

        Parameters
        ----------
        x : numpy.ndarray
            State of the assembly (``nx`` values).
        u : numpy.ndarray
            External inputs, in the order of ``inputs``.
        p : numpy.ndarray
            Parameter vector (:meth:`pack_params`).
        w : numpy.ndarray
            Work array (``nw`` values): filled with the signals and the input buffers.
        dx : numpy.ndarray
            Filled with dx/dt (``nx`` values).
        """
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
    def grid_source(self, signals) -> str | None:
        """Python source of an output grid that evaluates only what some signals need.

        The statements of :meth:`source`'s ``outputs`` that the signals depend on (the
        blocks producing them and, through their inputs, the blocks before), in the same
        order and with the same arguments, so the same values bit for bit; its
        ``outputs_grid(T, X, tu, U, p, w, sig_idx, Y=None)`` is that of :meth:`source`.
        A caller that reads a few signals of a run (a sweep's metrics) skips the other
        blocks' evaluations at every output time.

        Parameters
        ----------
        signals : iterable of int
            The signals' indices (:attr:`sig_index`).

        Returns
        -------
        str or None
            The module's source; None where a block with scratch outputs (a farm's
            turbines) takes part (:meth:`source`'s grid then reads them where the
            right-hand side leaves them: use that).
        """
        need = set(int(i) for i in signals)
        used = []
        for sl in reversed(self.ft_order):
            if need & set(range(sl.so, sl.so + len(sl.spec.outputs))):
                used.append(sl)
                need.update(sl.srcs)
        used += [sl for sl in self.nft
                 if need & set(range(sl.so, sl.so + len(sl.spec.outputs)))]
        if any(sl.spec.scratch for sl in used):
            return None
        keep = {id(sl) for sl in used}
        lines = [
            "# Generated by wtcontrol.engine.layout (Layout.grid_source) -- do not edit.",
            "import numpy as np",
            "from wtcontrol.runtime.jit import borrow, inline_kernel, kernel",
            "from wtcontrol.engine.interp import interp_rows_from",
        ]
        kernels = _Kernels()
        body = [f"    w[{i}] = u[{i}]" for i in range(len(self.inputs))]
        for sl in [*self.nft, *self.ft_order]:
            if id(sl) not in keep:
                continue
            if sl.spec.feedthrough:
                body += [f"    w[{sl.ib + j}] = w[{src}]" for j, src in enumerate(sl.srcs)]
            no = len(sl.spec.outputs)
            body += kernels.call(sl.spec.output, [
                f"x[{sl.x0}:{sl.x0 + sl.nx}]", f"w[{sl.ib}:{sl.ib + len(sl.srcs)}]",
                f"p[{sl.p0}:{sl.p1}]", f"w[{sl.so}:{sl.so + no}]"])
        nu = len(self.inputs)
        lines += [*kernels.header, "", "", *_grid_lines(nu, self.nx, body)]
        return "\n".join(lines) + "\n"

    def source(self) -> str:
        """Python source of the fused module (compiled by numba when JIT is on).

        Returns
        -------
        str
            The module: ``outputs``, ``rhs_c`` (= ``rhs``), ``updates``, ``rhs_t``,
            ``jac_t`` and ``outputs_grid``, with their inlinable forms.
        """
        lines = [
            "# Generated by wtcontrol.engine.layout -- do not edit.",
            "import numpy as np",
            "from wtcontrol.runtime.jit import borrow, inline_kernel, kernel",
            "from wtcontrol.engine.interp import interp_rows, interp_rows_from",
            "from wtcontrol.engine.signatures import typed_rhs",
        ]
        kernels = _Kernels()

        def call(sl, role, target):
            fn = getattr(sl.spec, role)
            ni = len(sl.srcs)
            u = f"w[{sl.ib}:{sl.ib + ni}]"
            no, ns = len(sl.spec.outputs), sl.spec.scratch
            if ns and role == "update":  # the scratch its output left, for the inputs
                u = f"w[{sl.sc + no}:{sl.sc + no + ns}]"
            return kernels.call(fn, [f"x[{sl.x0}:{sl.x0 + sl.nx}]", u, f"p[{sl.p0}:{sl.p1}]",
                                     target])

        # the signals some block reads: in the right-hand side a block with scratch copies
        # only those of its outputs to their signal slots (the others are read by no
        # update, only by ``outputs``), and calls its ``rhs_output`` if that writes them all
        read = {src for sl in self.slots for src in sl.srcs}

        def output(sl, for_rhs=False):
            no, ns = len(sl.spec.outputs), sl.spec.scratch
            if not ns:
                return call(sl, "output", f"w[{sl.so}:{sl.so + no}]")
            if not for_rhs:
                return [*call(sl, "output", f"w[{sl.sc}:{sl.sc + no + ns}]"),
                        f"    for j in range({no}):",
                        f"        w[{sl.so} + j] = w[{sl.sc} + j]"]
            role, used = rhs_role(sl)
            return [*call(sl, role, f"w[{sl.sc}:{sl.sc + no + ns}]"),
                    *(f"    w[{sl.so + j}] = w[{sl.sc + j}]" for j in used)]

        def rhs_role(sl):
            # the output kernel of a block with scratch in the right-hand side, and the
            # outputs it copies to their signal slots (those some block reads)
            used = [j for j in range(len(sl.spec.outputs)) if sl.so + j in read]
            if sl.spec.rhs_output is not None and set(used) <= set(sl.spec.rhs_outputs):
                return "rhs_output", used
            return "output", used

        # the output grid runs the right-hand side's output statements where every block
        # with scratch says where they leave its outputs (BlockSpec.rhs_output_at), and
        # reads each signal from there (grid_src): the same values, without the copies of
        # the outputs into the block's outputs and its signal slots
        def grid_sources():
            src = list(range(self.nsig))
            for sl in self.slots:
                if not sl.spec.scratch:
                    continue
                role, used = rhs_role(sl)
                for j in range(len(sl.spec.outputs)):
                    if j in used:
                        continue
                    if role == "output":
                        src[sl.so + j] = sl.sc + j
                    elif sl.spec.rhs_output_at:
                        src[sl.so + j] = sl.sc + sl.spec.rhs_output_at[j]
                    else:  # rhs_output leaves this output nowhere: the full outputs
                        return list(range(self.nsig))
            return src

        grid_src = grid_sources()
        grid_rhs = grid_src != list(range(self.nsig))

        def gather(sl):
            return [f"    w[{sl.ib + j}] = w[{src}]" for j, src in enumerate(sl.srcs)]

        # The block kernels' statements are written into three compiled functions only
        # (_Kernels: one flat function each for numba, no inlined copy per call site):
        # ``outputs``, ``rhs_c`` (which repeats the output statements, so that no call
        # and no slice reference count separates them) and the output grid (the output
        # statements in its loop over the times); everything else calls these.
        # ``outputs_i`` and ``updates_i`` (rhs_c without the output statements) are
        # inlinable forms for a module that calls this one in a loop (wtcontrol.models.farm),
        # compiled only there.
        # Each block's statements are one item; a run of blocks with the same statements
        # at evenly spaced indices (the island's hydro units) becomes one loop over them
        # (_loops): the statements compiled once, not once per unit; the loop runs the
        # same statements in the same order.
        inputs = [f"    w[{i}] = u[{i}]" for i in range(len(self.inputs))]
        out_items = [output(sl) for sl in self.nft]
        rhs_items = [output(sl, True) for sl in self.nft]
        out_items += [gather(sl) + output(sl) for sl in self.ft_order]
        rhs_items += [gather(sl) + output(sl, True) for sl in self.ft_order]
        upd_items = [(gather(sl) if not sl.spec.feedthrough and not sl.spec.scratch else [])
                     + call(sl, "update", f"dx[{sl.x0}:{sl.x0 + sl.nx}]")
                     for sl in self.slots if sl.nx]
        out_body = inputs + _loops(out_items)
        rhs_body = inputs + _loops(rhs_items)
        upd_body = _loops(upd_items)
        # every slice below is of a borrowed array (wtcontrol.runtime.jit.borrow): no reference
        # counting per slice
        brw = "    x, u, p, w = borrow(x), borrow(u), borrow(p), borrow(w)"
        body = ["@kernel", "def outputs(x, u, p, w):", brw, *out_body, "    return 0"]
        body += ["", "", "@typed_rhs", "def rhs_c(x, u, p, w, dx):", brw,
                 "    dx = borrow(dx)", *rhs_body,
                 "    if dx.size == 0:  # the signals only (wtcontrol.engine.grid)",
                 "        return 0",
                 *upd_body,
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
        if grid_rhs:  # the grid runs rhs_c's output statements: signal s at w[GRID_SRC[s]]
            body += ["", "", f"GRID_SRC = np.array({grid_src!r}, dtype=np.int64)"]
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
            *_grid_lines(nu, self.nx, rhs_body if grid_rhs else out_body,
                         remap=[
                             "    # each signal where the right-hand side's output "
                             "statements leave it",
                             "    src = np.empty(sig_idx.size, dtype=np.int64)",
                             "    for j in range(sig_idx.size):",
                             "        src[j] = GRID_SRC[sig_idx[j]]",
                             "    sig_idx = src"] if grid_rhs else ()),
        ]
        return "\n".join(lines + kernels.header + ["", ""] + body) + "\n"


def _loops(items: list[list[str]]) -> list[str]:
    """The statements of ``items`` (each block's lines, in order), each run of at least
    :data:`_LOOP_MIN` consecutive items that differ only in integer literals spaced evenly
    from one item to the next written as one ``for`` loop over the run.

    The loop executes the same statements with the same indices in the same order as the
    items written out, so the compiled results are the same bit for bit.
    """
    def form(item):
        text = "\n".join(item)
        return _INT.sub("{}", text.replace("{", "{{").replace("}", "}}")), \
            [int(m) for m in _INT.findall(text)]

    forms = [form(item) for item in items]
    out: list[str] = []
    i = 0
    while i < len(items):
        tmpl, a = forms[i]
        n = 1
        if i + 1 < len(items) and forms[i + 1][0] == tmpl:
            step = [b - c for b, c in zip(forms[i + 1][1], a, strict=True)]
            while (i + n < len(items) and forms[i + n][0] == tmpl
                   and all(b == c + n * d for b, c, d in
                           zip(forms[i + n][1], a, step, strict=True))):
                n += 1
        if n < _LOOP_MIN:
            out += items[i]
            i += 1
            continue
        args = [str(c) if d == 0 else f"{c} + {d} * r_" for c, d in zip(a, step, strict=True)]
        out.append(f"    for r_ in range({n}):")
        out += ["    " + line for line in tmpl.format(*args).split("\n")]
        i += n
    return out
