"""Linear models at an operating point: :func:`linearize` (the fused system, named), the
blocks linearised one by one (:func:`linear_blocks`), reconnected by name
(:func:`closed_loop`) and opened at a named signal (:func:`open_loop`, :class:`Loop`,
:func:`standard_loops`).

Sign convention: negative feedback, ``L = -(signal produced)/(signal consumed)``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import control as ct
import numpy as np

from ...core.params import ParameterError
from ...engine.jacobian import fd_partials
from .operating import _EPS, OperatingPoint, _fd, _signals
from .response import _evaluator, _feedback

__all__ = [
    "linearize",
    "linear_blocks",
    "block_matrices",
    "closed_loop",
    "Loop",
    "open_loop",
    "standard_loops",
]


def _with_names(lin: ct.StateSpace, src) -> ct.StateSpace:
    return ct.ss(lin.A, lin.B, lin.C, lin.D, states=list(src.state_labels),
                 inputs=list(src.input_labels), outputs=list(src.output_labels),
                 name=lin.name)


def _setpoint_scale(A: np.ndarray, names: Sequence[str], mode: str) -> None:
    """Scale dP_set/d(d_f) for the set point's frozen modes (in place)."""
    if mode == "surface":
        return
    factor = {"track": 2.0, "hold": 0.0}.get(mode)
    if factor is None:
        raise ParameterError(f"setpoint_mode {mode!r}; choose 'surface', 'track' or 'hold'")
    names = list(names)
    for pre in ("pset_", ""):
        if f"{pre}P_set" in names and f"{pre}d_f" in names:
            A[names.index(f"{pre}P_set"), names.index(f"{pre}d_f")] *= factor


def linearize(opp: OperatingPoint, *, path: str = "fused",
              sides: Mapping[str, int] | None = None,
              setpoint_mode: str = "surface") -> ct.StateSpace:
    """Named linear model of the whole assembly at ``opp``.

    Parameters
    ----------
    opp : OperatingPoint
        The equilibrium (:func:`operating_point`).
    path : {"fused", "interconnect"}
        Linearise ``asm.fused_nlsys`` (default, cheap) or python-control's ``asm.ios``.
    sides : dict, optional
        ``{state: -1}`` takes backward differences in that state's column (the other side of
        a limit, see :attr:`OperatingPoint.kinks`); default forward (python-control).
    setpoint_mode : {"surface", "track", "hold"}
        The variable set point (Fig. 4.5) is a switch made smooth: at the equilibrium both
        gates are half open and the Jacobian gives dP_set/dt = k_slow/2 D ("surface").
        "track" uses the gate open (k_slow D, P_g moving away from P_set), "hold" closed (0).

    Returns
    -------
    control.StateSpace
        The linear model, with the assembly's state, input and output names.

    Raises
    ------
    ParameterError
        An unknown ``path`` or ``setpoint_mode``.
    """
    asm = opp.asm
    if path == "fused":
        # the fused right-hand side differentiated in compiled code (the same quotients
        # as python-control's linearize of asm.fused_nlsys, step _EPS, to the last bit)
        nx, nu = asm.layout.nx, len(asm.inputs)
        p = asm.layout.pack_params(opp.params)
        out_idx = [asm.layout.sig_index[n] for n in asm.outputs]
        J = _fd(asm, opp.x, opp.u, p, out_idx, nx + nu, _EPS)
        A, B, C, D = J[:nx, :nx], J[:nx, nx:], J[nx:, :nx], J[nx:, nx:]
        if sides:
            cols = [asm.state_index(n) for n, sgn in sides.items() if sgn < 0]
            if cols:
                Jb = _fd(asm, opp.x, opp.u, p, out_idx, nx, -_EPS)
                A[:, cols] = Jb[:nx, cols]
                C[:, cols] = Jb[nx:, cols]
        A, B, C, D = (np.array(m) for m in (A, B, C, D))
        _setpoint_scale(A, asm.state_names, setpoint_mode)
        return ct.ss(A, B, C, D, states=list(asm.state_names), inputs=list(asm.inputs),
                     outputs=list(asm.outputs), name=f"{asm.name}_lin")
    if path != "interconnect":
        raise ParameterError(f"path {path!r}; choose 'fused' or 'interconnect'")
    sys = asm.ios
    lin = ct.linearize(sys, opp.x, opp.u, params=opp.params, copy_names=True, eps=_EPS)
    A, B, C, D = (np.array(m, dtype=float) for m in (lin.A, lin.B, lin.C, lin.D))
    if sides:
        cols = [asm.state_index(n) for n, sgn in sides.items() if sgn < 0]
        if cols:
            lb = ct.linearize(sys, opp.x, opp.u, params=opp.params, eps=-_EPS)
            A[:, cols] = lb.A[:, cols]
            C[:, cols] = lb.C[:, cols]
    _setpoint_scale(A, asm.state_names, setpoint_mode)
    return ct.ss(A, B, C, D, states=list(sys.state_labels), inputs=list(sys.input_labels),
                 outputs=list(sys.output_labels), name=f"{asm.name}_lin")


@dataclass(frozen=True)
class _LinearBlock:
    """A linearised block as numpy matrices and names -- what :func:`_connect` and
    :func:`open_loop` read of it.  python-control's ``StateSpace`` takes ~0.1 ms to build
    (checks and named signals); an operating point has ~13 blocks and the stability
    report's grid summaries ~550 points, which need the matrices only."""

    name: str
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_labels: list[str]
    input_labels: list[str]
    output_labels: list[str]

    def ss(self) -> ct.StateSpace:
        return ct.ss(self.A, self.B, self.C, self.D, states=self.state_labels,
                     inputs=self.input_labels, outputs=self.output_labels, name=self.name)


def linear_blocks(opp: OperatingPoint, *, sides: Mapping[str, int] | None = None,
                  setpoint_mode: str = "surface") -> list[ct.StateSpace]:
    """Every block of the assembly linearised at its own operating values (named).

    The block's inputs at ``opp`` are gathered from the fused output evaluation; each block's
    kernels are differentiated by the package's one finite-difference Jacobian
    (:func:`wtcontrol.engine.jacobian.fd_partials_into`, as plain Python on the block's kernels) with
    python-control's step: the same quotients as ``control.linearize`` of the block.
    ``sides`` and ``setpoint_mode`` as in :func:`linearize` (state names with the block
    prefix).

    Parameters
    ----------
    opp : OperatingPoint
        The equilibrium (:func:`operating_point`).
    sides : dict of str to int, optional
        ``{state: -1}`` takes backward differences in that state's column (state names with
        the block prefix, ``"pitch_x_int"``); default forward.
    setpoint_mode : {"surface", "track", "hold"}
        The set point's gate, as in :func:`linearize`.

    Returns
    -------
    list of control.StateSpace
        One linear system per block, in the assembly's block order, named after the block,
        its states ``<block>_<state>``, its inputs and outputs the signal names.

    Raises
    ------
    ParameterError
        An unknown ``setpoint_mode``.
    """
    return [b.ss() for b in block_matrices(opp, sides=sides, setpoint_mode=setpoint_mode)]


def block_matrices(opp: OperatingPoint, *, sides: Mapping[str, int] | None = None,
                   setpoint_mode: str = "surface") -> list[_LinearBlock]:
    """:func:`linear_blocks` as numpy matrices and names (no python-control objects).

    Parameters
    ----------
    opp : OperatingPoint
        The equilibrium (:func:`operating_point`).
    sides : dict of str to int, optional
        ``{state: -1}`` takes backward differences in that state's column; default forward.
    setpoint_mode : {"surface", "track", "hold"}
        The set point's gate, as in :func:`linearize`.

    Returns
    -------
    list
        One linearised block per block of the assembly, in its order: ``name``, ``A``,
        ``B``, ``C``, ``D`` and the state, input and output names -- what
        :func:`open_loop` reads, without the cost of building python-control systems.

    Raises
    ------
    ParameterError
        An unknown ``setpoint_mode``.
    """
    asm = opp.asm
    w = _signals(asm, opp.x, opp.u, opp.params)
    p = asm.layout.pack_params(opp.params)
    out = []
    for blk, sl in zip(asm.blocks, asm.layout.slots, strict=True):
        spec = sl.spec
        nx, ny = sl.nx, len(spec.outputs)
        xb = np.array(opp.x[sl.x0:sl.x0 + nx], dtype=float)
        ub = np.array([w[s] for s in sl.srcs], dtype=float)
        pb = np.ascontiguousarray(p[sl.p0:sl.p1])
        rhs = _block_rhs(spec)
        J = fd_partials(rhs, xb, ub, pb, np.zeros(ny), np.arange(ny), nx + ub.size, _EPS)
        A, B, C, D = J[:nx, :nx], J[:nx, nx:], J[nx:, :nx], J[nx:, nx:]
        snames = [f"{blk.name}_{st}" for st in blk.state_labels]
        if sides and nx:
            cols = [i for i, n in enumerate(snames) if sides.get(n, 1) < 0]
            if cols:
                Jb = fd_partials(rhs, xb, ub, pb, np.zeros(ny), np.arange(ny), nx, -_EPS)
                A[:, cols] = Jb[:nx, cols]
                C[:, cols] = Jb[nx:, cols]
        A, B, C, D = (np.array(m) for m in (A, B, C, D))
        _setpoint_scale(A, list(blk.state_labels), setpoint_mode)
        out.append(_LinearBlock(blk.name, A, B, C, D, snames, list(blk.input_labels),
                                list(blk.output_labels)))
    return out


def _block_rhs(spec):
    """A block's kernels as one ``rhs(x, u, p, w, dx)``: outputs into ``w``, then dx/dt."""
    update, output = spec.update, spec.output
    nx, ny, ns = len(spec.states), len(spec.outputs), spec.scratch

    def rhs(x, u, p, w, dx):
        if ns:  # the output kernel also leaves the update's scratch (BlockSpec.scratch)
            y = np.empty(ny + ns)
            output(x, u, p, y)
            w[:ny] = y[:ny]
            if nx:
                update(x, y[ny:], p, dx)
            return
        output(x, u, p, w)
        if nx:
            update(x, u, p, dx)

    return rhs


def _connect(blocks, inputs: Sequence[str], outputs: Sequence[str],
             rename: Mapping[str, Mapping[str, str]] | None = None):
    """Linear blocks connected by signal name, in numpy: ``(A, B, C, D)`` from ``inputs`` to
    ``outputs`` (names of external inputs and block outputs; an external input that no block
    reads contributes a zero column).  ``rename[block][signal]`` makes that block read
    another (external) name instead.

    The algebra python-control's ``interconnect`` does for linear blocks, exactly (it
    linearises the interconnection numerically): block outputs y = C x + D u_b with the
    block inputs u_b = K_y y + K_e e, so (I - D K_y) y = C x + D K_e e (no algebraic loops:
    the assembly rejected them), dx = A x + B u_b.
    """
    rename = rename or {}
    nxs = [np.asarray(b.A).shape[0] for b in blocks]
    out_names = [n for b in blocks for n in b.output_labels]
    out_pos = {n: i for i, n in enumerate(out_names)}
    in_pos = {n: i for i, n in enumerate(inputs)}
    nx, ny, ne = sum(nxs), len(out_names), len(inputs)
    nub = sum(len(b.input_labels) for b in blocks)
    A = np.zeros((nx, nx))
    B = np.zeros((nx, nub))
    C = np.zeros((ny, nx))
    D = np.zeros((ny, nub))
    Ky = np.zeros((nub, ny))
    Ke = np.zeros((nub, ne))
    i0 = j0 = k0 = 0
    for b, n in zip(blocks, nxs, strict=True):
        nu, no = len(b.input_labels), len(b.output_labels)
        A[i0:i0 + n, i0:i0 + n] = b.A
        B[i0:i0 + n, j0:j0 + nu] = np.asarray(b.B).reshape(n, nu)
        C[k0:k0 + no, i0:i0 + n] = np.asarray(b.C).reshape(no, n)
        D[k0:k0 + no, j0:j0 + nu] = np.asarray(b.D).reshape(no, nu)
        ren = rename.get(b.name, {})
        for j, sig in enumerate(b.input_labels):
            sig = ren.get(sig, sig)
            if sig in in_pos:
                Ke[j0 + j, in_pos[sig]] = 1.0
            elif sig in out_pos:
                Ky[j0 + j, out_pos[sig]] = 1.0
        i0, j0, k0 = i0 + n, j0 + nu, k0 + no
    M = np.eye(ny) - D @ Ky
    Yx = np.linalg.solve(M, C)        # y = Yx x + Ye e
    Ye = np.linalg.solve(M, D @ Ke)
    Ac = A + B @ Ky @ Yx
    Bc = B @ (Ky @ Ye + Ke)
    rows = [out_pos[n] if n in out_pos else None for n in outputs]
    Cc = np.vstack([Yx[r] if r is not None else np.zeros(nx) for r in rows]) if rows else \
        np.zeros((0, nx))
    Dc = np.vstack([Ye[r] if r is not None else np.eye(ne)[in_pos[n]]
                    for r, n in zip(rows, outputs, strict=True)]) if rows else np.zeros((0, ne))
    return Ac, Bc, Cc, Dc


def closed_loop(opp: OperatingPoint, **kw) -> ct.StateSpace:
    """The linear blocks reconnected by name: equal to :func:`linearize` (a check).

    The blocks of :func:`linear_blocks` connected by :func:`_connect`, as the loops are.

    Parameters
    ----------
    opp : OperatingPoint
        The equilibrium (:func:`operating_point`).
    **kw
        ``sides``, ``setpoint_mode`` for :func:`linear_blocks`.

    Returns
    -------
    control.StateSpace
        From the assembly's inputs to its outputs, its states the blocks' (named
        ``<block>_<state>``).

    Raises
    ------
    ParameterError
        An unknown ``setpoint_mode``.
    """
    asm = opp.asm
    blocks = linear_blocks(opp, **kw)
    A, B, C, D = _connect(blocks, asm.inputs, asm.outputs)
    return ct.ss(A, B, C, D, states=[n for b in blocks for n in b.state_labels],
                 inputs=list(asm.inputs), outputs=list(asm.outputs),
                 name=f"{asm.name}_blocks")


@dataclass
class Loop:
    """A loop opened at a named signal.

    ``L`` is the loop gain with negative-feedback sign (input ``<signal>_brk``, the signal as
    its consumers receive it; output ``<signal>``, as its producer makes it); ``S`` and ``T``
    the sensitivity and complementary sensitivity as state-space systems (made on each
    use).

    Parameters
    ----------
    name : str
        The loop's name (``"speed"``, ``"pitch"``, ``"freg f"``...: :func:`standard_loops`).
    signal : str
        The signal the loop is opened at.
    consumers : list of str
        The blocks whose input ``signal`` is cut.
    producer : str
        The block that produces ``signal``.
    L : control.StateSpace
        The loop gain, SISO, negative-feedback sign.
    """

    name: str
    signal: str
    consumers: list[str]
    producer: str
    L: ct.StateSpace

    @property
    def T(self) -> ct.StateSpace:
        """T = L / (1 + L)."""
        A, B, C, D = _feedback(self.L)
        return ct.ss(A, B, C, D, states=list(self.L.state_labels),
                     inputs=list(self.L.input_labels), outputs=list(self.L.output_labels),
                     name=f"T_{self.signal}")

    @property
    def S(self) -> ct.StateSpace:
        """S = 1 / (1 + L) = 1 - T."""
        A, B, C, D = _feedback(self.L)
        return ct.ss(A, B, -C, 1.0 - D, states=list(self.L.state_labels),
                     inputs=list(self.L.input_labels), outputs=list(self.L.output_labels),
                     name=f"S_{self.signal}")

    @property
    def active(self) -> bool:
        """False if the loop gain is numerically zero over 1e-3 .. 1e2 rad/s.

        E.g. the pitch sitting on its limit, or the power reference on its ceiling: max |L|
        over 11 log-spaced frequencies <= :data:`INACTIVE_GAIN`.
        """
        g = _evaluator(self.L)(np.logspace(-3, 2, 11))
        return bool(np.max(np.abs(g)) > INACTIVE_GAIN)


INACTIVE_GAIN = 1e-6
"""Largest |L| [-] of a loop counted as open (no loop).  Chosen in the gap measured over the
full stability report (359 loops at 96 operating points): loops cut by an active
limit keep |L| ~ 1e-9 from the finite-difference Jacobian's round-off (they were reported
with gain margins of 2e10), every other loop reaches max |T| >= 1.8e-3 -- three decades on
either side of this threshold."""


def open_loop(opp: OperatingPoint, signal: str, consumers: Iterable[str] | None = None,
              name: str | None = None, blocks: list | None = None, **kw) -> Loop:
    """Open the loop at ``signal`` and return its loop gain L, S and T.

    The chosen consumers read ``<signal>_brk`` instead of ``signal``; the blocks are
    connected by :func:`_connect` (numpy, exact; python-control's ``interconnect`` gives
    the same system by numerical linearisation, ~20 ms a loop -- a test compares them).

    Parameters
    ----------
    opp : OperatingPoint
        The equilibrium (:func:`operating_point`).
    signal : str
        A signal produced by a block of the assembly (``"P_ref"``, ``"beta"``, ``"f"``,
        ``"P_aux"``...).
    consumers : list of block names, optional
        The blocks whose input ``signal`` is cut (default: all consumers).  E.g. the
        frequency into the regulator only (``["freg"]``), not into the hydro governors.
    name : str, optional
        The loop's name (default ``signal``; the loop gain is named ``L_<signal>`` then).
    blocks : list, optional
        Precomputed :func:`linear_blocks` (saves re-linearising for several loops).
    **kw
        ``sides``, ``setpoint_mode`` for :func:`linear_blocks` (unused with ``blocks``).

    Returns
    -------
    Loop
        The loop, its loop gain L from ``<signal>_brk`` to ``signal`` (S and T from it).

    Raises
    ------
    ParameterError
        ``signal`` is an external input or no block's output, or a consumer named does not
        read it (or none does).
    """
    asm = opp.asm
    if signal not in asm.layout.sig_index or signal in asm.inputs:
        raise ParameterError(f"{asm.name}: {signal!r} is not produced by a block; "
                             f"external inputs are {asm.inputs}")
    lin = blocks if blocks is not None else block_matrices(opp, **kw)
    all_cons = [b.name for b in lin if signal in b.input_labels]
    cons = list(all_cons) if consumers is None else list(consumers)
    bad = [c for c in cons if c not in all_cons]
    if bad or not cons:
        raise ParameterError(f"{asm.name}: {signal!r} is consumed by {all_cons}, not {bad}")
    producer = next(b.name for b in lin if signal in b.output_labels)
    brk = f"{signal}_brk"
    A, B, C, D = _connect(lin, [brk], [signal], {c: {signal: brk} for c in cons})
    L = ct.ss(A, B, -C, -D, states=[n for b in lin for n in b.state_labels], inputs=[brk],
              outputs=[signal], name=name or f"L_{signal}")
    return Loop(name or signal, signal, cons, producer, L)


def _block(asm, name: str):
    return next(b for b in asm.blocks if b.name == name)


def standard_loops(asm) -> dict[str, tuple[str, list[str] | None]]:
    """The loops that matter for an assembly.

    speed (open at the power order P_ref, Fig. 3.3); pitch (open at beta, Fig. 3.6); the
    regulator's own loop, opened at its measurement: f-reg/c-reg at the frequency into the
    regulator (only where the frequency is produced by the model, i.e. on the island),
    P-reg/c-reg at the power measurement P_g into the regulator and the set point; on the
    island, the frequency loop opened at f for every consumer (hydro governors and
    regulator) and the hydro loop (f into the governors only).  A user's regulator
    (:func:`wtcontrol.user_regulator`) is opened at each signal it reads that a block makes.

    Parameters
    ----------
    asm : Assembly
        The assembly (a turbine, a farm or the island).

    Returns
    -------
    dict of str to tuple of (str, list of str or None)
        ``{loop name: (signal, consumers)}``, for :func:`open_loop` (consumers None: every
        block that reads the signal).
    """
    names = [b.name for b in asm.blocks]
    sig = asm.layout.sig_index
    out: dict[str, tuple[str, list[str] | None]] = {}
    if "P_ref" in sig:
        out["speed"] = ("P_ref", None)
    if "beta" in sig:
        out["pitch"] = ("beta", None)
    f_internal = "f" in sig and "f" not in asm.inputs
    for reg in ("freg", "creg"):
        if reg in names and f_internal:
            out[f"{reg} f"] = ("f", [reg])
    for reg in ("preg", "creg"):
        if reg in names:
            out[f"{reg} P"] = ("P_g", [reg] + (["pset"] if "pset" in names else []))
    user = asm.meta.get("user_regulator")
    if user is not None:
        # a user's regulator: opened at each signal it reads that a block makes
        # (the frequency reaches it directly, or through the RoCoF meter)
        for sig in user.inputs:
            src = "f" if sig == "dfdt" else sig
            if src in asm.layout.sig_index and src not in asm.inputs:
                cons = ["user"] + (["rocof"] if "rocof" in names and src == "f" else [])
                cons = [c for c in cons if src in _block(asm, c).input_labels]
                out[f"user {sig}"] = (src, cons)
    if f_internal:
        cons = [b.name for b in asm.blocks if "f" in b.input_labels]
        out["frequency"] = ("f", None)
        hydro = [c for c in cons if c not in ("freg", "creg", "user", "rocof")]
        if hydro and len(hydro) < len(cons):
            out["hydro"] = ("f", hydro)
    return out
