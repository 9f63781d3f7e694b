"""Operating points of an assembly: :func:`operating_point` from the analytic equilibrium,
the neutral modes held at their conventions, the turbine's branch checked
(:func:`check_turbine_branch`), and the one-sided Jacobians at a limit (:func:`jacobian_sides`).

The overview of the method is in :mod:`wtcontrol.analysis.linear`.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from ...core.errors import EXIT_MODEL, WtcontrolError
from ...core.params import ParameterError
from ...engine.jacobian import fd_partials, linearize_fd

__all__ = [
    "NEUTRAL_TOL",
    "NEUTRAL_CONVENTIONS",
    "OperatingPointError",
    "OperatingPoint",
    "operating_point",
    "check_turbine_branch",
    "jacobian_sides",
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
    """The equilibrium search failed, or landed on another branch than the analytic one.

    Raised by :func:`operating_point` (``control.find_operating_point`` did not converge,
    a neutral mode could not be resolved, or the point moved away from the analytic
    equilibrium) and by :func:`check_turbine_branch`; the command line exits with
    ``EXIT_MODEL``.
    """

    exit_code = EXIT_MODEL


@dataclass
class OperatingPoint:
    """An equilibrium of an assembly, found and checked.

    Parameters
    ----------
    asm : Assembly
        The assembly (:func:`wtcontrol.models.turbine.build_turbine` or another builder).
    inputs : dict of str to float
        External inputs by name (``{"v": 8.0, "f": 1.0}``: wind speed [m/s], frequency
        [pu]).
    x : ndarray
        State vector in ``asm.state_names`` order.
    params : dict of str to Any
        The full parameter dict (defaults merged with ``overrides``).
    overrides : dict of str to Any
        The parameters changed from the assembly's defaults.
    info : dict of str to Any
        The analytic operating point (``omega`` [pu], ``beta`` [deg], ``P_g`` [pu],
        ``branch``, ...).
    neutral : list of dict
        One entry per neutral mode: the held state and its value, its rule, the dropped
        equation.
    residual : float
        The largest |dx/dt| over all state equations at ``x`` [state units / s].
    kinks : dict of str to float
        States on a limit where forward and backward Jacobian columns differ, with the
        relative difference [-] (python-control's ``linearize`` takes the forward side).
    result : scipy.optimize.OptimizeResult, optional
        The root finder's result (None for a point not found by
        :func:`operating_point`).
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
        """The analytic branch of a turbine (Fig. 3.4: ``"partial load"``, ``"full load"``...).

        Empty if the assembly's operating point names none.
        """
        return str(self.info.get("branch", ""))

    def state(self, name: str) -> float:
        """The value of one state at this point.

        Parameters
        ----------
        name : str
            A state name of ``asm.state_names`` (``"rotor_omega"``, ``"pitch_x_int"``...).

        Returns
        -------
        float
            The state's value [its unit].
        """
        return float(self.x[self.asm.state_index(name)])

    def signals(self) -> dict[str, float]:
        """Every named signal of the assembly at this point (compiled output evaluation).

        Returns
        -------
        dict of str to float
            The value of each named signal (``omega`` [pu], ``beta`` [deg], ``P_g`` [pu],
            ...).
        """
        w = _signals(self.asm, self.x, self.u, self.params)
        return {n: float(w[i]) for i, n in enumerate(self.asm.layout.signal_names) if n}

    def label(self) -> str:
        """A one-line label: the assembly, the inputs, the pitch offset beta0 and the branch.

        Returns
        -------
        str
            E.g. ``"turbine_mppt (v = 8, beta0 = -1 deg; partial load)"`` (beta0 only
            where the assembly has a pitch offset).
        """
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
    """States whose forward and backward Jacobian columns differ (a limit active at the point).

    Parameters
    ----------
    asm : Assembly
        The assembly.
    x : array_like
        State vector in ``asm.state_names`` order.
    u : array_like
        Input vector in ``asm.inputs`` order.
    params : dict of str to Any
        The full parameter dict.
    tol : float
        Relative difference [-] of a Jacobian entry above which its column counts as a kink
        (entries differing by at most 1e-7 absolute are ignored).

    Returns
    -------
    dict of str to float
        ``{state: largest relative difference [-]}`` of the states with a kink.
    """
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
        Largest accepted residual max |dx/dt| [state units / s].
    root_method : str
        The root finder of ``scipy.optimize.root`` that ``control.find_operating_point``
        uses (``"hybr"``, ``"lm"``...).

    Returns
    -------
    OperatingPoint
        The equilibrium, its neutral modes, residual and kinks (:func:`jacobian_sides`).

    Raises
    ------
    ParameterError
        An input missing or unknown, or an unknown parameter override.
    OperatingPointError
        A neutral mode cannot be resolved; with ``check``, the solver failed, the residual
        exceeds ``tol``, or the point is off the analytic branch or equilibrium.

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
    """Check that a turbine's found operating point lies on the analytic branch (Fig. 3.4).

    Partial load: omega_min < omega < omega_max, beta = max(beta0, beta_min) and P_g <
    p_max; speed limit: omega = omega_max, the same beta, P_g < p_max; full load: P_g =
    p_max, omega >= omega_max, beta above the offset; minimum speed: omega = omega_min, the
    same beta.  The found omega, beta and P_g must also match the analytic ones within
    1e-6 in sum.

    Parameters
    ----------
    opp : OperatingPoint
        A turbine's operating point (its ``info`` the analytic one).
    tol : float
        Tolerance of each branch condition [the signal's unit: pu, deg].

    Raises
    ------
    OperatingPointError
        The branch is unknown, or the point is not on it.
    """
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
