"""Linearised analysis of the assembled loops: operating points, named linear models, loop
gains opened at a named signal, margins, modes and root loci (thesis Ch. 3-4, 6).

Operating points
    :func:`operating_point` starts ``control.find_operating_point`` from the assembly's
    analytic equilibrium (``asm.equilibrium``; a crude guess lands on a wrong branch:
    docs/model.md, Linear analysis) and checks the branch it found
    (:func:`check_turbine_branch`: partial load, speed limit, full load).  *Neutral modes*
    -- directions along which the model has a continuum of equilibria, seen as zero
    eigenvalues -- are detected from the null space of the Jacobian and handled by holding
    one state per mode at its conventional value (the variable set point ``pset_P_set`` =
    P_g, Sec. 4.2.1; the pitch integral ``pitch_x_int`` = 0 when the pitch integral does not
    leak, t_leak = 0) and dropping one dependent equation (``find_operating_point``'s
    ``ix``/``idx``).  They are reported, never hidden: :attr:`OperatingPoint.neutral` names
    them and :func:`modes` flags their eigenvalues.

Linear models
    :func:`linearize` linearises the fused ``nlsys`` (``asm.fused_nlsys``, same names as
    ``asm.ios``, about ten times cheaper) with ``copy_names=True``.  python-control's
    ``linearize`` uses forward differences; where a state sits exactly on a limit (the pitch
    at beta_min with beta0 = 0) the two one-sided Jacobians differ -- :attr:`OperatingPoint.kinks`
    lists those states and ``sides={"pitch_beta_f": -1}`` takes the other side.

Loops (why this way)
    A loop is opened at a named signal: :func:`open_loop` linearises every block at its own
    operating values (the block's inputs gathered from the fused output evaluation), gives
    the chosen consumers of the signal a fresh input name in those *linear copies* and
    reconnects them by name with ``control.interconnect``.  The nonlinear blocks and the
    assemblies stay untouched (no break blocks in the thesis diagrams), any signal -- a
    state output or a static one such as the regulator's output -- can be opened, and a
    consumer-specific break (the frequency into the regulator but not into the hydro
    governors) is one argument.  Closing the broken loop again reproduces the fused
    linearisation's eigenvalues (a test).  Sign convention: negative feedback,
    ``L = -(signal produced)/(signal consumed)``, S = 1/(1 + L), T = L/(1 + L).

Margins
    From the frequency response on a dense logarithmic grid, crossings bracketed on the
    grid and refined on the exact response (:func:`margins`); python-control's
    ``stability_margins`` goes through transfer-function polynomials and is wrong on
    systems of 30+ states (docs/model.md, Linear analysis), so it is only a cross-check (:func:`ct_margins`).

Modes and root loci
    Eigenvalues of the closed state-space matrix with damping, frequency and participation
    factors from right and left eigenvectors (:func:`modes`); root loci by re-linearising at
    each gain (the equilibrium may move with the gain) and taking ``eig(A(k))``
    (:func:`gain_locus`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np
import scipy.linalg
from scipy.optimize import brentq, minimize_scalar

from ..core.errors import EXIT_MODEL, WtcontrolError
from ..core.params import ParameterError
from ..engine.jacobian import fd_partials, linearize_fd
from ..runtime.files import to_jsonable
from ..runtime.jit import kernel

__all__ = [
    "NEUTRAL_TOL",
    "NEUTRAL_CONVENTIONS",
    "OperatingPointError",
    "OperatingPoint",
    "operating_point",
    "check_turbine_branch",
    "linearize",
    "jacobian_sides",
    "linear_blocks",
    "closed_loop",
    "Loop",
    "open_loop",
    "standard_loops",
    "freqresp",
    "Margins",
    "margins",
    "phase_margin",
    "ct_margins",
    "Mode",
    "modes",
    "worst_damping",
    "gain_locus",
    "StepComparison",
    "step_compare",
    "PointAnalysis",
    "analyse_point",
]

#: eigenvalues with |lambda| below this [rad/s] are neutral (a continuum of equilibria)
NEUTRAL_TOL = 1e-5

#: states held at a conventional value when the model has a neutral mode along them, in
#: order of preference, with the rule that sets the held value (Sec. 4.2.1: P_set(0) = P_g(0);
#: Sec. 3.7: the pitch PI starts at 0 below rated)
NEUTRAL_CONVENTIONS = {
    "pset_P_set": "P_set = P_g (Sec. 4.2.1: P_set(0) = P_g(0))",
    "pitch_x_int": "pitch integral held at its analytic value (0 below rated, Sec. 3.7)",
}

_EPS = 1e-6  # finite-difference step of python-control's linearize


class OperatingPointError(WtcontrolError, RuntimeError):
    """find_operating_point failed, or landed on another branch than the analytic one."""

    exit_code = EXIT_MODEL


# ------------------------------------------------------------------------------------------
# Operating points
# ------------------------------------------------------------------------------------------
@dataclass
class OperatingPoint:
    """An equilibrium of an assembly, found and checked.

    Attributes
    ----------
    asm : Assembly
    inputs : dict
        External inputs by name (``{"v": 8.0, "f": 1.0}``).
    x : ndarray
        State vector in ``asm.state_names`` order.
    params : dict
        The full parameter dict (defaults merged with ``overrides``).
    overrides : dict
        The parameters changed from the assembly's defaults.
    info : dict
        The analytic operating point (``omega``, ``beta``, ``P_g``, ``branch``, ...).
    neutral : list of dict
        One entry per neutral mode: the held state, its rule, the dropped equation.
    residual : float
        max |dx/dt| over all state equations at ``x`` [state units / s].
    kinks : dict
        States on a limit where forward and backward Jacobian columns differ, with the
        relative difference (python-control's ``linearize`` takes the forward side).
    """

    asm: Any
    inputs: dict[str, float]
    x: np.ndarray
    params: dict[str, Any]
    overrides: dict[str, Any]
    info: dict[str, Any]
    neutral: list[dict[str, Any]] = field(default_factory=list)
    residual: float = 0.0
    kinks: dict[str, float] = field(default_factory=dict)
    result: Any = None

    @property
    def u(self) -> np.ndarray:
        """Input vector in ``asm.inputs`` order."""
        return np.array([self.inputs[n] for n in self.asm.inputs], dtype=float)

    @property
    def branch(self) -> str:
        return str(self.info.get("branch", ""))

    def state(self, name: str) -> float:
        return float(self.x[self.asm.state_index(name)])

    def signals(self) -> dict[str, float]:
        """Every named signal of the assembly at this point (compiled output evaluation)."""
        w = _signals(self.asm, self.x, self.u, self.params)
        return {n: float(w[i]) for i, n in enumerate(self.asm.layout.signal_names) if n}

    def label(self) -> str:
        ins = ", ".join(f"{k} = {v:g}" for k, v in self.inputs.items())
        b0 = self.params.get("pitch_beta0")
        extra = f", beta0 = {b0:g} deg" if b0 is not None else ""
        return f"{self.asm.name} ({ins}{extra}; {self.branch})"


def _signals(asm, x, u, params) -> np.ndarray:
    p = asm.layout.pack_params(params)
    w = np.zeros(asm.layout.nw)
    asm.eval_outputs(x, u, p, w)
    return w


def _rhs(asm, x, u, params, packed: np.ndarray | None = None) -> np.ndarray:
    p = asm.layout.pack_params(params) if packed is None else packed
    dx = np.empty(asm.layout.nx)
    asm.eval_rhs(x, u, p, np.zeros(asm.layout.nw), dx)
    return dx


def _fd(asm, x, u, p, out_idx=None, ncol: int | None = None, eps: float = _EPS) -> np.ndarray:
    """``[[A, B], [C, D]]`` of the fused system at (x, u), packed parameters ``p``, outputs
    the signals ``out_idx``, first ``ncol`` columns (default the states), by the package's
    one finite-difference Jacobian :func:`wtcontrol.engine.jacobian.fd_partials_into` with
    python-control's absolute step ``eps`` (negative: backward differences): compiled on
    the assembly's generated right-hand side, or its plain-Python form where a block runs
    Python functions (a user's nlsys)."""
    x = np.ascontiguousarray(x, dtype=float)
    u = np.ascontiguousarray(u, dtype=float)
    out_idx = np.zeros(0, np.int64) if out_idx is None else np.asarray(out_idx, np.int64)
    ncol = x.size if ncol is None else int(ncol)
    w = np.zeros(asm.layout.nw)
    if asm.layout.compilable:
        return linearize_fd(asm.fast.rhs_c, x, u, p, w, out_idx, ncol, float(eps))
    return fd_partials(asm.layout.rhs_into, x, u, p, w, out_idx, ncol, eps)


def _jacobian(asm, x, u, params, eps=_EPS) -> np.ndarray:
    """State Jacobian of the fused right-hand side by one-sided differences (step ``eps``)."""
    return _fd(asm, x, u, asm.layout.pack_params(params), eps=eps)


def jacobian_sides(asm, x, u, params, tol: float = 1e-3) -> dict[str, float]:
    """States whose forward and backward Jacobian columns differ (a limit is active exactly
    at the point): ``{state: relative difference}``."""
    p = asm.layout.pack_params(params)
    Jf = _fd(asm, x, u, p, eps=_EPS)
    Jb = _fd(asm, x, u, p, eps=-_EPS)
    out = {}
    diff = np.abs(Jf - Jb)
    scale = np.maximum(np.abs(Jf), np.abs(Jb))
    for i, name in enumerate(asm.state_names):
        bad = (diff[:, i] > tol * scale[:, i]) & (diff[:, i] > 1e-7)
        if np.any(bad):
            out[name] = float(np.max(diff[bad, i] / scale[bad, i]))
    return out


def _null_spaces(J: np.ndarray, tol: float):
    """Right and left null spaces of J (columns) for its eigenvalues with |lambda| < tol:
    counted on the eigenvalues (singular values of a non-normal J are no guide: a slow but
    real mode can have a tiny singular value), vectors from the SVD."""
    k = int(np.sum(np.abs(np.linalg.eigvals(J)) < tol))
    U, s, Vh = np.linalg.svd(J)
    if k == 0:
        return np.zeros((J.shape[0], 0)), np.zeros((J.shape[0], 0))
    return Vh[-k:].conj().T, U[:, -k:]


def _pick(rows: np.ndarray, order: Sequence[int], k: int) -> list[int]:
    """k indices from ``order`` (preference order) whose rows of ``rows`` are independent."""
    chosen: list[int] = []
    for i in order:
        trial = chosen + [i]
        sv = np.linalg.svd(rows[trial], compute_uv=False)
        if sv[-1] > 1e-3 * max(1.0, sv[0]):
            chosen = trial
            if len(chosen) == k:
                break
    return chosen


def operating_point(asm, inputs: Mapping[str, float], params: Mapping[str, Any] | None = None,
                    *, check: bool = True, tol: float = 1e-9,
                    root_method: str = "hybr") -> OperatingPoint:
    """The equilibrium of ``asm`` at constant ``inputs``, by ``control.find_operating_point``.

    Parameters
    ----------
    asm : Assembly
        From :func:`wtcontrol.models.turbine.build_turbine` or another builder.
    inputs : dict
        A value for every external input, e.g. ``{"v": 8.0}`` or ``{"v": 8.0, "f": 1.0}``.
    params : dict, optional
        Parameter overrides (``{"pitch_beta0": 3.3}``); unknown keys are an error.
    check : bool
        Raise :class:`OperatingPointError` if the solver fails or the branch differs from
        the analytic one (:func:`check_turbine_branch` for turbines).
    tol : float
        Largest accepted residual max |dx/dt|.

    Returns
    -------
    OperatingPoint

    Notes
    -----
    The start is the analytic equilibrium ``asm.equilibrium(inputs, params)``.  Neutral
    modes (eigenvalues of the Jacobian there with |lambda| < ``NEUTRAL_TOL``) are handled
    by holding one state per mode (``ix``; preference :data:`NEUTRAL_CONVENTIONS`, then the
    state with the largest share of the null vector) and dropping one dependent equation
    (``idx``; preferably the held state's own).
    """
    overrides = dict(params or {})
    prm = asm.check_params(overrides)
    missing = [n for n in asm.inputs if n not in inputs]
    unknown = sorted(set(inputs) - set(asm.inputs))
    if missing or unknown:
        raise ParameterError(f"{asm.name}: operating point needs inputs {asm.inputs}; "
                             f"missing {missing}, unknown {unknown}")
    u = np.array([float(inputs[n]) for n in asm.inputs])
    x0, info, prm = asm.start(dict(inputs), prm, given=overrides)
    x0 = np.asarray(x0, dtype=float)
    names = asm.state_names

    # neutral modes at the analytic point
    J = _jacobian(asm, x0, u, prm)
    V, W = _null_spaces(J, NEUTRAL_TOL)
    k = V.shape[1]
    neutral: list[dict[str, Any]] = []
    ix: list[int] = []
    idx_drop: list[int] = []
    if k:
        pref = [names.index(n) for n in NEUTRAL_CONVENTIONS if n in names]
        rest = [int(i) for i in np.argsort(-np.linalg.norm(V, axis=1)) if i not in pref]
        ix = _pick(V, pref + rest, k)
        eq_pref = ix + [int(i) for i in np.argsort(-np.linalg.norm(W, axis=1)) if i not in ix]
        idx_drop = _pick(W, eq_pref, k)
        if len(ix) < k or len(idx_drop) < k:
            raise OperatingPointError(f"{asm.name}: cannot resolve {k} neutral mode(s)")
        for i, j in zip(ix, idx_drop, strict=True):
            neutral.append({"held": names[i], "value": float(x0[i]),
                            "rule": NEUTRAL_CONVENTIONS.get(names[i],
                                                            "held at the analytic value"),
                            "dropped_equation": f"d{names[j]}/dt"})
    keep_eq = [i for i in range(len(names)) if i not in idx_drop]

    sys = asm.fused_nlsys
    kw: dict[str, Any] = {}
    if k:
        kw.update(iu=list(range(len(u))), ix=[int(i) for i in ix],
                  idx=[int(i) for i in keep_eq])
    with warnings.catch_warnings():
        # control 0.10.2 counts every output as a constraint even without y0 (the root
        # function then uses only the derivative equations, which is square here), and
        # iy=[] fails on min() of an empty array: silence that one spurious warning
        warnings.filterwarnings("ignore", message="number of constraints",
                                category=UserWarning)
        opres = ct.find_operating_point(sys, x0, u, params=prm, return_result=True,
                                        root_method=root_method, **kw)
    x = np.asarray(opres.states if opres.states is not None else opres.result.x, float)
    if x.shape != x0.shape:
        x = x0.copy()
    res = float(np.max(np.abs(_rhs(asm, x, u, prm))))
    if check and (not opres.result.success or not res <= tol):
        raise OperatingPointError(
            f"{asm.name} at {dict(inputs)}: find_operating_point did not converge "
            f"(success={opres.result.success}, residual {res:.2e}): {opres.result.message}")
    opp = OperatingPoint(asm, dict(inputs), x, prm, overrides, dict(info), neutral, res,
                         {}, opres.result)
    if check and asm.meta.get("kind") == "turbine":
        check_turbine_branch(opp)
    elif check:
        dev = _state_deviation(asm, x, x0)
        if dev > 1e-6:
            raise OperatingPointError(f"{asm.name}: find_operating_point moved {dev:.2e} "
                                      "away from the analytic equilibrium")
    opp.kinks = jacobian_sides(asm, x, u, prm)
    return opp


def _state_deviation(asm, x, x0) -> float:
    return float(np.max(np.abs(x - x0) / np.maximum(1.0, np.abs(x0))))


def check_turbine_branch(opp: OperatingPoint, tol: float = 1e-6) -> None:
    """Raise :class:`OperatingPointError` unless the found turbine point lies on the analytic
    branch (Fig. 3.4): partial load omega_min < omega < omega_max and beta = max(beta0,
    beta_min); speed limit omega = omega_max, P_g < p_max; full load P_g = p_max, omega >=
    omega_max, beta above the offset; minimum speed omega = omega_min."""
    p = opp.params
    s = opp.signals()
    omega, beta, p_g = s["omega"], s["beta"], s["P_g"]
    w_min, w_max = p["speed_omega_min"], p["speed_omega_max"]
    p_max = p["speed_p_max"]
    beta_part = min(max(p["pitch_beta0"], p["pitch_beta_min"]), p["pitch_beta_max"])
    branch = opp.branch
    conds = {
        "partial load": [w_min + tol < omega < w_max - tol, abs(beta - beta_part) < tol,
                         p_g < p_max - tol],
        "speed limit": [abs(omega - w_max) < tol, abs(beta - beta_part) < tol,
                        p_g < p_max - tol],
        "full load": [omega >= w_max - tol, abs(p_g - p_max) < tol, beta > beta_part + tol],
        "minimum speed": [abs(omega - w_min) < tol, abs(beta - beta_part) < tol],
    }
    if branch not in conds:
        raise OperatingPointError(f"unknown branch {branch!r}")
    ok = all(conds[branch])
    dev = abs(omega - opp.info["omega"]) + abs(beta - opp.info["beta"]) + abs(
        p_g - opp.info["P_g"])
    if not ok or dev > 1e-6:
        raise OperatingPointError(
            f"{opp.asm.name} at {opp.inputs}: found omega = {omega:.6f} pu, beta = "
            f"{beta:.4f} deg, P_g = {p_g:.6f} pu, not on the analytic {branch} branch "
            f"(omega {opp.info['omega']:.6f}, beta {opp.info['beta']:.4f}, "
            f"P_g {opp.info['P_g']:.6f})")


# ------------------------------------------------------------------------------------------
# Linear models
# ------------------------------------------------------------------------------------------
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
    control.StateSpace with the assembly's state, input and output names.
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
    """
    return [b.ss() for b in _linear_blocks(opp, sides=sides, setpoint_mode=setpoint_mode)]


def _linear_blocks(opp: OperatingPoint, *, sides: Mapping[str, int] | None = None,
                   setpoint_mode: str = "surface") -> list[_LinearBlock]:
    """:func:`linear_blocks` as :class:`_LinearBlock` (no python-control objects)."""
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
    """The linear blocks reconnected by name (:func:`_connect`, as the loops are; equals
    :func:`linearize`: a check)."""
    asm = opp.asm
    blocks = linear_blocks(opp, **kw)
    A, B, C, D = _connect(blocks, asm.inputs, asm.outputs)
    return ct.ss(A, B, C, D, states=[n for b in blocks for n in b.state_labels],
                 inputs=list(asm.inputs), outputs=list(asm.outputs),
                 name=f"{asm.name}_blocks")


def _feedback(L: ct.StateSpace) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) of T = L / (1 + L) for a SISO state-space L (negative feedback)."""
    A, B, C, D = (np.asarray(m, float) for m in (L.A, L.B, L.C, L.D))
    g = 1.0 / (1.0 + D[0, 0])
    return A - g * (B @ C), g * B, g * C, g * D


@dataclass
class Loop:
    """A loop opened at a named signal.

    ``L`` is the loop gain with negative-feedback sign (input ``<signal>_brk``, the signal as
    its consumers receive it; output ``<signal>``, as its producer makes it); ``S`` and ``T``
    the sensitivity and complementary sensitivity as state-space systems (made on first
    use).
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
        """False if the loop gain is numerically zero over 1e-3-1e2 rad/s (e.g. the pitch
        sitting on its limit, or the power reference on its ceiling): max |L| <=
        :data:`INACTIVE_GAIN`."""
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

    Parameters
    ----------
    signal : str
        A signal produced by a block of the assembly (``"P_ref"``, ``"beta"``, ``"f"``,
        ``"P_aux"``...).
    consumers : list of block names, optional
        The blocks whose input ``signal`` is cut (default: all consumers).  E.g. the
        frequency into the regulator only (``["freg"]``), not into the hydro governors.
    blocks : list, optional
        Precomputed :func:`linear_blocks` (saves re-linearising for several loops).
    **kw
        ``sides``, ``setpoint_mode`` for :func:`linear_blocks`.

    The chosen consumers read ``<signal>_brk`` instead of ``signal``; the blocks are
    connected by :func:`_connect` (numpy, exact; python-control's ``interconnect`` gives
    the same system by numerical linearisation, ~20 ms a loop -- a test compares them).
    """
    asm = opp.asm
    if signal not in asm.layout.sig_index or signal in asm.inputs:
        raise ParameterError(f"{asm.name}: {signal!r} is not produced by a block; "
                             f"external inputs are {asm.inputs}")
    lin = blocks if blocks is not None else _linear_blocks(opp, **kw)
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
    """The loops that matter for an assembly: ``{loop name: (signal, consumers)}``.

    speed (open at the power order P_ref, Fig. 3.3); pitch (open at beta, Fig. 3.6); the
    regulator's own loop, opened at its measurement: f-reg/c-reg at the frequency into the
    regulator (only where the frequency is produced by the model, i.e. on the island),
    P-reg/c-reg at the power measurement P_g into the regulator and the set point; on the
    island, the frequency loop opened at f for every consumer (hydro governors and
    regulator) and the hydro loop (f into the governors only).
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


# ------------------------------------------------------------------------------------------
# Frequency response and margins
# ------------------------------------------------------------------------------------------
@kernel
def _schur_response(T, d, Bt, Ct, D, s, G):
    """G[k] = Ct (s_k I - T)^-1 Bt + D for upper-triangular T (diagonal ``d``), by back
    substitution at each s_k: (nw, ny, nu) into ``G`` (compiled: no BLAS threads).

    The loops run over all the frequencies at once, innermost (one row of the triangular
    solve for every s_k, contiguous in memory, which the compiler vectorises): 3x faster
    than one frequency after another on the island's 30-state loops, and the same
    arithmetic in the same order for each s_k -- the same bits."""
    n = T.shape[0]
    nw = s.size
    X = np.empty((n, nw), dtype=np.complex128)
    acc = np.empty(nw, dtype=np.complex128)
    for c in range(Bt.shape[1]):
        for i in range(n - 1, -1, -1):
            b = Bt[i, c]
            for k in range(nw):
                acc[k] = b
            for j in range(i + 1, n):
                tij = T[i, j]
                for k in range(nw):
                    acc[k] += tij * X[j, k]
            di = d[i]
            for k in range(nw):
                X[i, k] = acc[k] / (s[k] - di)
        for r in range(Ct.shape[0]):
            dd = D[r, c] + 0j
            for k in range(nw):
                acc[k] = dd
            for j in range(n):
                crj = Ct[r, j]
                for k in range(nw):
                    acc[k] += crj * X[j, k]
            for k in range(nw):
                G[k, r, c] = acc[k]


class _Response:
    """G(j omega) of a state-space system from its complex Schur form A = Z T Z^H (T upper
    triangular): G = C Z (j omega I - T)^-1 Z^H B + D by back substitution, O(n^2) a
    frequency, backward stable whatever the eigenvectors' conditioning (the hydro units'
    near-repeated modes make the eigenvector matrix singular); never transfer-function
    polynomials.  ``self.eig``: the eigenvalues (diagonal of T).

    Equal to ``control.frequency_response`` (Laub's method, slycot's tb05ad) to ~1e-10
    relative on the island's loops (a test), and ~20 times cheaper on the margins' 3000-point
    grid, which is evaluated for every loop of every operating point of the stability study.
    """

    def __init__(self, sys: ct.StateSpace):
        A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
        self.n = A.shape[0]
        self.D = np.ascontiguousarray(D, dtype=complex)
        if self.n:
            T, Z = scipy.linalg.schur(A, output="complex")
            self.T, self.eig = np.ascontiguousarray(T), np.diag(T).copy()
            self.Bt = np.ascontiguousarray(Z.conj().T @ B.reshape(self.n, -1))
            self.Ct = np.ascontiguousarray(C.reshape(-1, self.n) @ Z)
        else:
            self.eig = np.zeros(0, complex)
        self._one = np.empty((1, *D.shape), complex)

    def __call__(self, omega) -> np.ndarray:
        """G at each of ``omega`` [rad/s]: (nw, ny, nu) complex."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        if not self.n:
            return np.broadcast_to(self.D, (w.size, *self.D.shape)).copy()
        G = np.empty((w.size, *self.D.shape), complex)
        _schur_response(self.T, self.eig, self.Bt, self.Ct, self.D, 1j * w, G)
        return G

    def at(self, omega: float) -> complex:
        """G(j omega) of a SISO system at one frequency."""
        if not self.n:
            return complex(self.D[0, 0])
        _schur_response(self.T, self.eig, self.Bt, self.Ct, self.D,
                        np.array([1j * omega]), self._one)
        return complex(self._one[0, 0, 0])


def _evaluator(sys: ct.StateSpace) -> _Response:
    """A function omega -> G(j omega) (nw, ny, nu) for a state-space system (:class:`_Response`)."""
    return _Response(sys)


def freqresp(sys: ct.StateSpace, omega: np.ndarray) -> np.ndarray:
    """Frequency response of a state-space system at ``omega`` [rad/s]: (ny, nu, nw) complex
    for MIMO, (nw,) for SISO -- ``control.frequency_response``, which evaluates the state
    space (Laub's method), not polynomials.  The margins use :class:`_Response`, the same
    numbers at a twentieth of the cost."""
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    G = np.asarray(ct.frequency_response(sys, w, squeeze=False).complex)
    if G.shape[0] == 1 and G.shape[1] == 1:
        return G[0, 0]
    return G


@dataclass
class Margins:
    """Stability margins of a loop gain L (negative feedback).

    * gm: upper gain margin, the factor by which L may grow (inf if the phase never
      crosses -180 deg where |L| < 1); gm_low: lower gain margin, the factor < 1 by which
      L may shrink (0 if none; conditionally stable loops).
    * pm [deg]: phase margin, the angle between L(j w_gc) and -1, the smallest over the
      gain crossovers (nan if |L| never crosses 1); pm_signed: the same in python-control's
      convention 180 + arg L wrapped to [-180, 180) (negative when phase *lead* would reach
      -1 first, e.g. a crossover at +90 deg gives -90).
    * dm [s]: delay margin, the smallest phase lag (arg L + 180) mod 360 that would reach
      -1, divided by its crossover frequency.
    * ms = max |S| = 1/min|1 + L|; mt = max |T|.  Frequencies in rad/s.
    * closed_stable: the eigenvalues of the closed loop (neutral ones excluded) lie in the
      open left half plane -- the margins mean what they say only then.
    """

    gm: float
    gm_low: float
    w_pc: float
    pm: float
    pm_signed: float
    w_gc: float
    dm: float
    ms: float
    w_ms: float
    mt: float
    w_mt: float
    closed_stable: bool
    gain_crossovers: list[float] = field(default_factory=list)
    phase_crossovers: list[tuple[float, float]] = field(default_factory=list)

    @property
    def gm_db(self) -> float:
        return 20 * math.log10(self.gm) if self.gm > 0 else -math.inf

    def as_dict(self) -> dict[str, Any]:
        d = {k: _jsonable(getattr(self, k)) for k in (
            "gm", "gm_low", "w_pc", "pm", "pm_signed", "w_gc", "dm", "ms", "w_ms", "mt", "w_mt",
            "closed_stable")}
        d["gm_db"] = _jsonable(self.gm_db)
        d["gain_crossovers"] = [float(x) for x in self.gain_crossovers]
        d["phase_crossovers"] = [[float(a), float(b)] for a, b in self.phase_crossovers]
        return d


def _jsonable(v):
    # a number as a float, written by the project's one encoder (an infinity as "inf")
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, float, np.floating)):
        return to_jsonable(float(v))
    return v


def default_grid(sys: ct.StateSpace | None = None, n: int = 3000) -> np.ndarray:
    """Dense log grid [rad/s]: 1e-4 .. 1e3, widened to a decade beyond the system's poles."""
    lo, hi = 1e-4, 1e3
    if sys is not None and np.asarray(sys.A).size:
        ev = np.abs(np.linalg.eigvals(np.asarray(sys.A, float)))
        ev = ev[ev > NEUTRAL_TOL]
        if ev.size:
            lo = min(lo, ev.min() / 10)
            hi = max(hi, ev.max() * 10)
    return np.logspace(math.log10(lo), math.log10(hi), n)


def _grid(resp: _Response, n: int = 3000) -> np.ndarray:
    """:func:`default_grid` from the eigenvalues ``resp.eig``."""
    lo, hi = 1e-4, 1e3
    ev = np.abs(resp.eig)
    ev = ev[ev > NEUTRAL_TOL]
    if ev.size:
        lo = min(lo, ev.min() / 10)
        hi = max(hi, ev.max() * 10)
    return np.logspace(math.log10(lo), math.log10(hi), n)


def _gain_crossovers(resp: _Response, w: np.ndarray, g: np.ndarray):
    """|L| = 1 crossings bracketed on the grid and refined on log|L|, with 180 + arg L
    (wrapped to [-180, 180)) and the phase lag that would reach -1 at each."""
    logm = np.log(np.maximum(np.abs(g), 1e-300))
    gcs: list[float] = []
    for i in np.flatnonzero(np.sign(logm[:-1]) * np.sign(logm[1:]) < 0):
        gcs.append(_refine(lambda lw: math.log(abs(resp.at(math.exp(lw)))), w[i], w[i + 1]))
    pms, lags = [], []
    for wc in gcs:
        ph = math.degrees(np.angle(resp.at(wc)))
        pms.append(ph % 360.0 - 180.0)  # 180 + phase wrapped to [-180, 180)
        lags.append((ph + 180.0) % 360.0)  # phase lag that would reach -1 [deg]
    return gcs, pms, lags


def phase_margin(L: ct.StateSpace, omega: np.ndarray | None = None) -> float:
    """The phase margin [deg] of :func:`margins` alone (nan without a gain crossover): the
    same grid and refinement, without the gain margins and peaks."""
    resp = _Response(L)
    w = _grid(resp) if omega is None else np.asarray(omega, float)
    gcs, pms, _ = _gain_crossovers(resp, w, resp(w)[:, 0, 0])
    return abs(pms[int(np.argmin(np.abs(pms)))]) if pms else math.nan


def margins(L: ct.StateSpace, omega: np.ndarray | None = None) -> Margins:
    """Gain, phase and delay margins and peak sensitivities of the loop gain ``L``.

    Computed from the frequency response on a dense log grid (``omega``, default
    :func:`default_grid`): |L| = 1 crossings are bracketed on the grid and refined with
    ``brentq`` on log|L(j w)| of the exact response; phase crossovers (L on the negative real
    axis) likewise on Im L; the minima of |1 + L| and maxima of |T| refined with a bounded
    scalar search around the best grid point.  The response is the state space's, from its
    Schur form (:class:`_Response`).
    """
    resp = _Response(L)
    w = _grid(resp) if omega is None else np.asarray(omega, float)
    g = resp(w)[:, 0, 0]
    Lw = resp.at
    mag = np.abs(g)
    gcs, pms, lags = _gain_crossovers(resp, w, g)
    # phase crossovers: L crosses the negative real axis
    im = g.imag
    pcs: list[tuple[float, float]] = []
    for i in np.flatnonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0):
        if g.real[i] >= 0 and g.real[i + 1] >= 0:
            continue
        wp = _refine(lambda lw: Lw(math.exp(lw)).imag, w[i], w[i + 1])
        val = Lw(wp)
        if val.real < 0:
            pcs.append((wp, abs(val)))
    ups = [(1 / m, wp) for wp, m in pcs if m < 1]
    downs = [(1 / m, wp) for wp, m in pcs if m > 1]
    gm, w_pc = min(ups) if ups else (math.inf, math.nan)
    gm_low = max(downs)[0] if downs else 0.0
    if pms:
        j = int(np.argmin(np.abs(pms)))
        pm_signed, w_gc = pms[j], gcs[j]
        pm = abs(pm_signed)
        dm = min(math.radians(lag) / wc for lag, wc in zip(lags, gcs, strict=True))
    else:
        pm = pm_signed = w_gc = math.nan
        dm = math.inf
    ms, w_ms = _peak(lambda x: 1.0 / abs(1.0 + Lw(x)), w, 1.0 / np.abs(1.0 + g))
    mt, w_mt = _peak(lambda x: abs(Lw(x)) / abs(1.0 + Lw(x)), w, mag / np.abs(1.0 + g))
    At = _feedback(L)[0]
    ev = np.linalg.eigvals(At) if At.size else np.array([])
    ev = ev[np.abs(ev) > NEUTRAL_TOL]
    stable = bool(np.all(ev.real < 0))
    return Margins(gm, gm_low, w_pc, pm, pm_signed, w_gc, dm, ms, w_ms, mt, w_mt, stable,
                   gcs, pcs)


def _refine(fun, a, b) -> float:
    la, lb = math.log(a), math.log(b)
    try:
        return math.exp(brentq(fun, la, lb, xtol=1e-12))
    except ValueError:
        return math.sqrt(a * b)


def _peak(fun, w, vals) -> tuple[float, float]:
    i = int(np.argmax(vals))
    lo, hi = w[max(i - 1, 0)], w[min(i + 1, w.size - 1)]
    if hi <= lo:
        return float(vals[i]), float(w[i])
    r = minimize_scalar(lambda lw: -fun(math.exp(lw)), bounds=(math.log(lo), math.log(hi)),
                        method="bounded", options={"xatol": 1e-10})
    if -r.fun >= vals[i]:
        return float(-r.fun), float(math.exp(r.x))
    return float(vals[i]), float(w[i])


def ct_margins(L: ct.StateSpace, omega: np.ndarray | None = None) -> dict[str, Any]:
    """python-control's ``stability_margins`` on L, by its polynomial path (``ss``) and by
    its frequency-response path (``frd`` on a log grid, 800 points by default: its spline
    evaluation is slow), for cross-checking :func:`margins`.

    Returns ``{"ss": (gm, pm, sm, wpc, wgc, wms), "frd": (...)}``; errors are reported as
    strings rather than raised.
    """
    w = default_grid(L, 800) if omega is None else np.asarray(omega, float)
    out: dict[str, Any] = {}
    # python-control's warnings reach the caller (none was seen over the stability grid;
    # a warning here is information about the cross-check, not noise)
    try:
        out["ss"] = tuple(float(v) for v in ct.stability_margins(L))
    except Exception as exc:  # noqa: BLE001 - reported, not hidden
        out["ss"] = f"{type(exc).__name__}: {exc}"
    try:
        frd = ct.frd(freqresp(L, w), w)
        out["frd"] = tuple(float(v) for v in ct.stability_margins(frd))
    except Exception as exc:  # noqa: BLE001
        out["frd"] = f"{type(exc).__name__}: {exc}"
    return out


# ------------------------------------------------------------------------------------------
# Modes
# ------------------------------------------------------------------------------------------
@dataclass
class Mode:
    """One eigenvalue (complex pairs once, Im >= 0) with damping, frequency and the states
    that take part in it (participation factors |w_k v_k| normalised to sum 1).

    Neutral modes (|lambda| < ``NEUTRAL_TOL``) are reported together as one entry with their
    ``multiplicity`` and the participation of the neutral subspace.
    """

    eig: complex
    zeta: float
    wn: float
    neutral: bool
    participation: dict[str, float]
    multiplicity: int = 1

    @property
    def f_hz(self) -> float:
        return abs(self.eig.imag) / (2 * math.pi)

    @property
    def tau(self) -> float:
        """Time constant 1/|Re| [s] (inf for neutral modes)."""
        return math.inf if self.eig.real == 0 else -1.0 / self.eig.real

    def top(self, n: int = 3, min_share: float = 0.05) -> list[tuple[str, float]]:
        items = sorted(self.participation.items(), key=lambda kv: -kv[1])
        return [(k, v) for k, v in items[:n] if v >= min_share] or items[:1]

    def describe(self) -> str:
        parts = ", ".join(f"{k} {v:.2f}" for k, v in self.top())
        if self.neutral:
            k = f" x{self.multiplicity}" if self.multiplicity > 1 else ""
            return f"neutral{k} (|lambda| <= {abs(self.eig):.0e}): {parts}"
        im = f" +/- {abs(self.eig.imag):.3g}j" if self.eig.imag else ""
        return f"{self.eig.real:.3g}{im} (zeta {self.zeta:.2f}): {parts}"

    def as_dict(self) -> dict[str, Any]:
        return {"re": float(self.eig.real), "im": float(self.eig.imag),
                "zeta": _jsonable(self.zeta), "wn": float(self.wn), "f_hz": self.f_hz,
                "neutral": bool(self.neutral), "multiplicity": int(self.multiplicity),
                "participation": {k: float(v) for k, v in self.top(5, 0.01)}}


def modes(sys_or_A, state_names: Sequence[str] | None = None,
          neutral_tol: float = NEUTRAL_TOL) -> list[Mode]:
    """Modes of a state matrix (or state-space system), slowest first.

    Participation factor of state k in mode i: p_ki = w_ki v_ki with right eigenvector v_i
    and left eigenvector w_i normalised so that w_i^T v_i = 1 (Kundur, Power System
    Stability and Control, Sec. 12.2); reported as |p_ki| / sum_k |p_ki|.
    """
    if isinstance(sys_or_A, ct.StateSpace):
        A = np.asarray(sys_or_A.A, float)
        names = list(state_names or sys_or_A.state_labels)
    else:
        A = np.asarray(sys_or_A, float)
        names = list(state_names or [f"x{i}" for i in range(A.shape[0])])
    if A.size == 0:
        return []
    lam, vl, vr = scipy.linalg.eig(A, left=True, right=True)
    out = []
    k0 = int(np.sum(np.abs(lam) < neutral_tol))
    if k0:
        # a repeated zero eigenvalue has no unique eigenvectors: participation in the neutral
        # subspace from its spectral projector P = V (W^H V)^-1 W^H (null spaces by SVD)
        U, _, Vh = np.linalg.svd(A)
        V, W = Vh[-k0:].conj().T, U[:, -k0:]
        P = V @ np.linalg.solve(W.conj().T @ V, W.conj().T)
        p = np.abs(np.diag(P))
        p = p / p.sum() if p.sum() > 0 else p
        z = complex(np.max(np.abs(lam[np.abs(lam) < neutral_tol])))
        out.append(Mode(z, 1.0, float(abs(z)), True,
                        {n: float(v) for n, v in zip(names, p, strict=True)}, k0))
    for i, ev in enumerate(lam):
        if abs(ev) < neutral_tol:
            continue
        if ev.imag < -1e-12 * max(1.0, abs(ev)):
            continue
        p = vl[:, i].conj() * vr[:, i]
        c = np.sum(p)
        p = np.abs(p / c) if abs(c) > 1e-300 else np.abs(p)
        p = p / p.sum() if p.sum() > 0 else p
        wn = abs(ev)
        out.append(Mode(complex(ev.real, abs(ev.imag) if abs(ev.imag) > 1e-12 else 0.0),
                        float(-ev.real / wn), float(wn), False,
                        {n: float(v) for n, v in zip(names, p, strict=True)}))
    out.sort(key=lambda m: (not m.neutral, -m.eig.real))
    return out


def worst_damping(ms: Sequence[Mode]) -> Mode | None:
    """The least-damped non-neutral mode (ties: the slower)."""
    live = [m for m in ms if not m.neutral]
    if not live:
        return None
    return min(live, key=lambda m: (round(m.zeta, 9), -m.eig.real))


# ------------------------------------------------------------------------------------------
# Root loci over a gain
# ------------------------------------------------------------------------------------------
def gain_locus(opp: OperatingPoint, key: str, gains: Sequence[float],
               **lin_kw) -> np.ndarray:
    """Closed-loop eigenvalues for each value of parameter ``key``: (len(gains), nx) complex.

    For each gain the analytic equilibrium is recomputed (it may depend on the gain, e.g.
    a regulator's or the set point's) and the fused system re-linearised; the eigenvalues
    are those of A(k), sorted by real part.
    """
    asm = opp.asm
    out = np.empty((len(gains), asm.layout.nx), dtype=complex)
    for j, k in enumerate(gains):
        prm = dict(opp.overrides)
        prm[key] = float(k)
        full = asm.check_params(prm)
        x0, info, full = asm.start(dict(opp.inputs), full, given=prm)
        o = OperatingPoint(asm, dict(opp.inputs), np.asarray(x0, float), full, prm, info)
        A = np.asarray(linearize(o, **lin_kw).A)
        ev = np.linalg.eigvals(A)
        out[j] = ev[np.argsort(ev.real)]
    return out


# ------------------------------------------------------------------------------------------
# Linear against nonlinear
# ------------------------------------------------------------------------------------------
_DISCRETE: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}


def _discretise(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation (Ad, Bd) of dx' = A x + B u over ``dt`` from the
    exponential of [[A, B], [0, 0]] dt; remembered for the last few (A, B, dt): the steps of
    one operating point share their linear model."""
    key = (A.shape, B.shape, A.tobytes(), B.tobytes(), float(dt))
    hit = _DISCRETE.get(key)
    if hit is None:
        n, m = B.shape
        M = np.zeros((n + m, n + m))
        M[:n, :n] = A * dt
        M[:n, n:] = B * dt
        E = scipy.linalg.expm(M)
        hit = (E[:n, :n].copy(), E[:n, n:].copy())
        if len(_DISCRETE) >= 16:
            _DISCRETE.clear()
        _DISCRETE[key] = hit
    return hit


@dataclass
class StepComparison:
    """A step simulated on the nonlinear system and on its linearisation.

    ``rel_error[name]`` = max |dy_nl - dy_lin| / max |dy_nl| for each compared output.
    """

    input: str
    size: float
    t: np.ndarray
    y_nl: dict[str, np.ndarray]
    y_lin: dict[str, np.ndarray]
    y0: dict[str, float]
    rel_error: dict[str, float]
    peak: dict[str, float]
    status: str

    @property
    def worst(self) -> tuple[str, float]:
        k = max(self.rel_error, key=self.rel_error.get)
        return k, self.rel_error[k]


def _step_states(Ad: np.ndarray, bd: np.ndarray, n_t: int) -> np.ndarray:
    """The states x_0 .. x_{n_t - 1} of x_{k+1} = Ad x_k + bd from x_0 = 0, as columns.

    By doubling: with x_k = sum_{i<k} Ad^i bd, x_{m+j} = Ad^m x_j + x_m, so the first m
    columns give the next m in one matrix product (log2(n_t) products of the n x n power by
    an n x m block, instead of n_t matrix-vector products in Python: ~2.5 ms a step
    comparison at 1201 samples).  The same sums in another order: equal to the recursion
    to rounding (tested)."""
    n = Ad.shape[0]
    X = np.zeros((n, n_t))
    if n_t < 2:
        return X
    X[:, 1] = bd
    m, P = 2, Ad @ Ad  # columns 0 .. m-1 known; P = Ad^m
    while m < n_t:
        k = min(m, n_t - m)
        xm = Ad @ X[:, m - 1] + bd
        X[:, m:m + k] = P @ X[:, :k] + xm[:, None]
        m *= 2
        if m < n_t:
            P = P @ P
    return X


def step_compare(opp: OperatingPoint, input: str, size: float, t_end: float = 60.0,
                 outputs: Sequence[str] = ("omega", "P_g", "beta"), dt: float = 0.05,
                 min_peak: Mapping[str, float] | None = None,
                 **lin_kw) -> StepComparison:
    """Step ``input`` by ``size`` at t = 0 from the equilibrium ``opp``; simulate it on the
    nonlinear assembly (:func:`wtcontrol.simulation.simulate`, fast path) and on
    :func:`linearize` (exact discretisation of the constant input); compare ``outputs``.

    Outputs whose nonlinear peak deviation is below ``min_peak`` (default 1e-9) are left out
    of the relative errors (their ratio is noise).
    """
    from ..simulation.run import SolverPolicy, simulate

    asm = opp.asm
    if input not in asm.inputs:
        raise ParameterError(f"{asm.name}: no input {input!r}; inputs {asm.inputs}")
    ins = dict(opp.inputs)
    ins[input] = ins[input] + size
    t = np.arange(0.0, t_end + 1e-9, dt)
    refs = {k: v for k, v in opp.params.items() if k.startswith("user_ref_")}
    res = simulate(asm, ins, t_end, params={**opp.overrides, **refs}, x0=opp.x, t_out=t,
                   policy=SolverPolicy(rtol=1e-8, atol=1e-10))
    sig0 = opp.signals()
    lin = linearize(opp, **lin_kw)
    A, B, C, D = (np.asarray(m, float) for m in (lin.A, lin.B, lin.C, lin.D))
    j = asm.inputs.index(input)
    # exact discretisation of dx' = A dx + B du (du constant)
    Ad, Bd = _discretise(A, B, dt)
    X = _step_states(Ad, Bd[:, j] * size, t.size)
    y_nl, y_lin, rel, peak = {}, {}, {}, {}
    floor = dict(min_peak or {})
    tt = res.t
    for name in outputs:
        iy = list(lin.output_labels).index(name)
        ylin = C[iy] @ X + D[iy, j] * size
        ynl = np.interp(t, tt, res[name]) - sig0[name]
        y_nl[name], y_lin[name] = ynl, ylin
        pk = float(np.max(np.abs(ynl)))
        peak[name] = pk
        if pk > floor.get(name, 1e-9):
            rel[name] = float(np.max(np.abs(ynl - ylin)) / pk)
    return StepComparison(input, size, t, y_nl, y_lin, {k: sig0[k] for k in outputs}, rel,
                          peak, res.status)


# ------------------------------------------------------------------------------------------
# Everything at one operating point
# ------------------------------------------------------------------------------------------
@dataclass
class PointAnalysis:
    """Modes and loop margins at one operating point (see :func:`analyse_point`)."""

    opp: OperatingPoint
    lin: ct.StateSpace
    modes: list[Mode]
    loops: dict[str, Loop]
    margins: dict[str, Margins | None]
    ct: dict[str, dict[str, Any]]
    #: the :func:`linear_blocks` the loops were opened in
    blocks: list = field(default_factory=list)

    @property
    def worst(self) -> Mode | None:
        return worst_damping(self.modes)

    @property
    def slowest(self) -> Mode | None:
        live = [m for m in self.modes if not m.neutral]
        return max(live, key=lambda m: m.eig.real) if live else None

    @property
    def neutral(self) -> Mode | None:
        return next((m for m in self.modes if m.neutral), None)

    @property
    def stable(self) -> bool:
        """All non-neutral eigenvalues in the open left half plane."""
        return all(m.eig.real < 0 for m in self.modes if not m.neutral)

    def min_pm(self, names: Iterable[str] | None = None) -> float:
        """Smallest phase margin [deg] over the active loops ``names`` (default all)."""
        vals = [m.pm for n, m in self.margins.items()
                if m is not None and (names is None or n in names) and not math.isnan(m.pm)]
        return min(vals) if vals else math.inf


def analyse_point(opp: OperatingPoint, loops: Mapping[str, tuple] | None = None, *,
                  omega: np.ndarray | None = None, cross_check: bool = False,
                  **lin_kw) -> PointAnalysis:
    """Linearise at ``opp``; modes of the closed loop; margins of each loop in ``loops``
    (default :func:`standard_loops`); with ``cross_check`` also python-control's margins."""
    lin = linearize(opp, **lin_kw)
    ms = modes(lin)
    loops = standard_loops(opp.asm) if loops is None else loops
    blocks = linear_blocks(opp, **lin_kw)
    lps: dict[str, Loop] = {}
    mg: dict[str, Margins | None] = {}
    cts: dict[str, dict[str, Any]] = {}
    for name, (sig, cons) in loops.items():
        lp = open_loop(opp, sig, cons, name=name, blocks=blocks)
        lps[name] = lp
        if lp.active:
            mg[name] = margins(lp.L, omega)
            if cross_check:
                cts[name] = ct_margins(lp.L, omega)
        else:
            mg[name] = None
    return PointAnalysis(opp, lin, ms, lps, mg, cts, blocks)
