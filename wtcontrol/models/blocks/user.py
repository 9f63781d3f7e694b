"""A regulator of the user's own: any python-control system plugged in where f-reg and P-reg
sit (Figs. 4.1-4.4), at the two injection points ``P_aux`` (the speed controller's power
order, Fig. 4.1) and ``beta_aux`` (the pitch command, Fig. 4.2).

::

    published signals (f, dfdt, P_g, omega, P_set, v, ...)
        |  u - u_ref   (deviation from the operating point at t = 0)
        v
    [ the user's system: StateSpace / TransferFunction / NonlinearIOSystem ]
        |  x user_gain
        +--> P_aux [pu]    (to the speed controller's power order)
        +--> beta_aux [deg] (to the pitch command)

Rules (checked when the regulator is made and when it is plugged in; each error names
the signal):

* **Names.**  Input names are signals of :mod:`wtcontrol.core.signals`; output names are the
  injection points :data:`INJECTIONS`.  A name may carry its unit in brackets,
  ``"f [pu]"``; a unit that differs from the table's is an error.  An input that is not a
  published signal, an output that is not an injection point (it would be unused), an
  injection point used twice, or an input that depends algebraically on the regulator's
  own output while the regulator has direct feedthrough (an algebraic loop) is an error.
* **Deviations.**  The regulator sees each input as its deviation from the operating
  point at t = 0, ``u - u_ref``: ``f - 1`` for the frequency, ``P_g - P_g(0)`` for the
  power, and so on.  The references ``user_ref_<signal>`` are parameters set by every
  study from the equilibrium it starts from (a value given by hand is an error).
* **Equilibrium.**  At zero input deviation the regulator must rest with zero outputs, so
  that the turbine's analytic equilibrium (Sec. 3.6, ``P_aux = beta_aux = 0``) holds.  LTI:
  ``x = 0`` solves ``A x + B 0 = 0`` whatever A is (also with integrators: A singular), and
  gives ``y = 0``.  Nonlinear: ``x`` is the root of ``f(x, 0) = 0`` nearest the guess ``x0``
  (default zeros); nonzero outputs there are an error naming the output.
* **Parameters.**  Every parameter gets the prefix ``user_`` (python-control would merge
  it silently with ours): an nlsys's ``params={"k": 2}`` is ``user_k``; an LTI regulator
  named by a factory (``"module:factory"``) gets one parameter per keyword argument with a
  numeric default (``def factory(k=10.0, t_w=0.5)`` -> ``user_k``, ``user_t_w``), and a new
  value rebuilds its matrices (same signals and order required).  ``user_gain``
  (default 1, [-]) scales the outputs, for root loci over the regulator's loop gain.  An LTI
  system's matrices are ``user_A``, ``user_B``, ``user_C``, ``user_D`` (flattened).
* **Paths.**  An LTI system (``StateSpace``, ``TransferFunction``) runs in the compiled
  state-space kernels :func:`lti_update`/:func:`lti_output`, so the fast path keeps its
  speed.  A general ``nlsys`` runs its Python functions on the fused and interconnect
  paths; the fast path is not available for it (numba cannot compile arbitrary Python
  callables) and :func:`~wtcontrol.simulation.simulate` falls back to the fused path with a
  note.  The user's update and output functions are called with t = 0: a regulator must be
  time-invariant (time enters through its inputs).
"""

from __future__ import annotations

import importlib
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np
from scipy.optimize import root

from ...core.params import ParameterError
from ...core.signals import SIGNALS
from ...engine.spec import BlockSpec, make_block
from ...runtime.jit import kernel

__all__ = [
    "INJECTIONS",
    "PREFIX",
    "UserRegulator",
    "user_regulator",
    "load_factory",
    "lti_update",
    "lti_output",
]

#: the injection points a user's regulator may drive (Figs. 4.1, 4.2), in kernel order
INJECTIONS = ("P_aux", "beta_aux")
#: prefix of every parameter of a user's regulator (and its block name)
PREFIX = "user"
#: signals a regulator may not read: its own outputs
_FORBIDDEN_INPUTS = INJECTIONS

_NAME_UNIT = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[\s*([^\]]*?)\s*\])?\s*$")


class RegulatorError(ParameterError):
    """A user's regulator that cannot be plugged in (the message names the signal)."""


__all__.append("RegulatorError")


# ------------------------------------------------------------------------------------------
# The compiled state-space kernels
# ------------------------------------------------------------------------------------------
# p = [nx, nu, ny, gain, ref_0 .. ref_{nu-1}, A (nx*nx), B (nx*nu), C (ny*nx), D (ny*nu)],
# matrices row-major; parameter keys user_dims, user_gain, user_ref_<signal>..., user_A,
# user_B, user_C, user_D.


@kernel
def lti_update(x, u, p, dx):
    """The state derivative of an LTI regulator: dx = A x + B (u - u_ref).

    Parameters
    ----------
    x : numpy.ndarray
        The regulator's states.
    u : numpy.ndarray
        Its inputs (published signals, in their units).
    p : numpy.ndarray
        ``[nx, nu, ny, gain, u_ref (nu), A (nx*nx), B (nx*nu), C (ny*nx), D (ny*nu)]``,
        the matrices row-major (the keys ``user_dims``, ``user_gain``,
        ``user_ref_<signal>``, ``user_A`` ... ``user_D``).
    dx : numpy.ndarray
        Output buffer: the state derivative, written in place.
    """
    nx = int(p[0])
    nu = int(p[1])
    r = 4
    a = r + nu
    b = a + nx * nx
    for i in range(nx):
        s = 0.0
        for j in range(nx):
            s += p[a + i * nx + j] * x[j]
        for j in range(nu):
            s += p[b + i * nu + j] * (u[j] - p[r + j])
        dx[i] = s


@kernel
def lti_output(x, u, p, y):
    """The outputs of an LTI regulator: y = gain (C x + D (u - u_ref)).

    Parameters
    ----------
    x : numpy.ndarray
        The regulator's states.
    u : numpy.ndarray
        Its inputs (published signals, in their units).
    p : numpy.ndarray
        The parameter vector, as for :func:`lti_update`.
    y : numpy.ndarray
        Output buffer: the injections (C, D padded to both injection points), written in
        place.
    """
    nx = int(p[0])
    nu = int(p[1])
    ny = int(p[2])
    g = p[3]
    r = 4
    c = r + nu + nx * nx + nx * nu
    d = c + ny * nx
    for i in range(ny):
        s = 0.0
        for j in range(nx):
            s += p[c + i * nx + j] * x[j]
        for j in range(nu):
            s += p[d + i * nu + j] * (u[j] - p[r + j])
        y[i] = g * s


# ------------------------------------------------------------------------------------------
# Names and units
# ------------------------------------------------------------------------------------------
def _split(label: str, role: str, who: str) -> str:
    """``"f [pu]"`` -> ``"f"``, checking the unit against the signal table."""
    m = _NAME_UNIT.match(str(label))
    if not m:
        raise RegulatorError(f"regulator {who!r}: {role} name {label!r} is not a signal name "
                             "(write 'f' or 'f [pu]')")
    name, unit = m.group(1), m.group(2)
    if role == "output":
        if name not in INJECTIONS:
            known = f" (a published signal [{SIGNALS[name].unit}], but not an injection " \
                    "point)" if name in SIGNALS else ""
            raise RegulatorError(
                f"regulator {who!r}: output {name!r}{known} would be unused: a regulator "
                f"drives only the injection points {', '.join(_fmt(n) for n in INJECTIONS)}")
    elif name not in SIGNALS:
        raise RegulatorError(f"regulator {who!r}: input {name!r} is not a published signal; "
                             f"see wtcontrol.core.signals.SIGNALS (e.g. {_examples()})")
    elif name in _FORBIDDEN_INPUTS:
        raise RegulatorError(f"regulator {who!r}: input {name!r} is the regulator's own "
                             "injection point (an algebraic loop); read the signals it acts "
                             "on instead (P_ref, beta, P_g, ...)")
    if unit is not None and unit != SIGNALS[name].unit:
        raise RegulatorError(f"regulator {who!r}: {role} {name!r} is given in [{unit}], but "
                             f"the signal is in [{SIGNALS[name].unit}] "
                             f"({SIGNALS[name].description}); convert inside the regulator")
    return name


def _fmt(name: str) -> str:
    return f"{name} [{SIGNALS[name].unit}]"


def _examples() -> str:
    return ", ".join(_fmt(n) for n in ("f", "dfdt", "P_g", "omega", "P_set", "v", "beta"))


def _unique(names: Sequence[str], role: str, who: str) -> None:
    seen = set()
    for n in names:
        if n in seen:
            raise RegulatorError(f"regulator {who!r}: {role} {n!r} appears twice")
        seen.add(n)


def _state_name(label: str, i: int) -> str:
    s = re.sub(r"\[(\d+)\]", r"\1", str(label))  # python-control's x[0] -> x0
    s = re.sub(r"[^A-Za-z0-9_]", "_", s).strip("_")
    return s or f"x{i}"


# ------------------------------------------------------------------------------------------
# The plugged-in regulator
# ------------------------------------------------------------------------------------------
@dataclass
class UserRegulator:
    """A user's python-control system made into a wtcontrol regulator block.

    Made by :func:`user_regulator` (or :func:`load_factory`), not by hand.

    Parameters
    ----------
    label : str
        Name used in system names, tables and results (the factory's ``"module:name"`` or
        the system's name).
    kind : {"lti", "nonlinear"}
        Compiled state-space kernels, or the user's Python functions.
    inputs : tuple of str
        The published signals it reads (units from :mod:`wtcontrol.core.signals`).
    outputs : tuple of str
        The injection points it drives (the others are held at zero).
    block : control.NonlinearIOSystem
        The wtcontrol block (name ``"user"``, parameters ``user_*``).
    feedthrough : dict of str to bool
        Per input: whether an output depends on it directly (D column nonzero).
    source : control.InputOutputSystem
        The user's system.
    x_guess : numpy.ndarray, optional
        Guess for a nonlinear regulator's steady state.
    _nl : dict, optional
        Internal: the parameter names of a nonlinear regulator's functions.
    factory : callable, optional
        An LTI regulator's factory, whose keyword arguments are parameters: a changed
        value rebuilds the matrices (:meth:`expand`).
    factory_args : dict of str to str, optional
        The factory's arguments by parameter key (``user_<arg>``: ``<arg>``).
    _built : dict, optional
        Internal: the matrices built so far, by argument values.
    """

    label: str
    kind: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    block: Any
    feedthrough: dict[str, bool]
    source: Any
    x_guess: np.ndarray = field(default_factory=lambda: np.zeros(0))
    _nl: dict[str, Any] = field(default_factory=dict, repr=False)
    #: LTI from a factory: (factory, {user_<arg>: arg name}) -- its keyword arguments are
    #: parameters; a changed value rebuilds the matrices
    factory: Any = None
    factory_args: dict[str, str] = field(default_factory=dict)
    _built: dict[tuple, dict] = field(default_factory=dict, repr=False)

    def expand(self, params: dict[str, Any]) -> dict[str, Any]:
        """The parameters with the LTI matrices for the factory's arguments in them.

        Parameters
        ----------
        params : dict of str to Any
            A system's parameters, with the factory's arguments (``user_<arg>``).

        Returns
        -------
        dict of str to Any
            ``params`` and the matrices ``user_dims``, ``user_A`` ... ``user_D`` the
            factory gives for those arguments (built once per set of values); ``params``
            itself for a regulator without factory arguments.

        Raises
        ------
        RegulatorError
            If the factory returns no state-space system, other signals or another number
            of states for these arguments.
        """
        if self.factory is None or not self.factory_args:
            return params
        key = tuple(float(params[k]) for k in self.factory_args)
        if key not in self._built:
            kw = {a: v for a, v in zip(self.factory_args.values(), key, strict=True)}
            sys = self.factory(**kw)
            if isinstance(sys, ct.TransferFunction):
                sys = ct.ss(sys)
            if not isinstance(sys, ct.StateSpace):
                raise RegulatorError(f"regulator {self.label!r}: factory returned "
                                     f"{type(sys).__name__} for {kw}")
            ins = [_split(n, "input", self.label) for n in sys.input_labels]
            outs = [_split(n, "output", self.label) for n in sys.output_labels]
            if tuple(ins) != self.inputs or tuple(outs) != self.outputs:
                raise RegulatorError(f"regulator {self.label!r}: with {kw} the factory's "
                                     f"signals are {ins} -> {outs}, not {list(self.inputs)} "
                                     f"-> {list(self.outputs)}")
            mats = _lti_matrices(sys, ins, outs, self.label)
            if int(mats[f"{PREFIX}_dims"][0]) != len(self.state_names):
                raise RegulatorError(f"regulator {self.label!r}: with {kw} the factory "
                                     f"gives {int(mats[f'{PREFIX}_dims'][0])} states, not "
                                     f"{len(self.state_names)} (a zero gain can drop states: "
                                     f"set {PREFIX}_gain = 0 instead)")
            self._built[key] = mats
        return {**params, **self._built[key]}

    @property
    def compiled(self) -> bool:
        """True if the block runs in compiled kernels (the fast path is available)."""
        return self.kind == "lti"

    @property
    def ref_keys(self) -> tuple[str, ...]:
        """The parameter keys of the inputs' operating points (``user_ref_<signal>``)."""
        return tuple(f"{PREFIX}_ref_{n}" for n in self.inputs)

    @property
    def state_names(self) -> list[str]:
        """Assembly state names of the regulator (``user_<state>``)."""
        return [f"{PREFIX}_{s}" for s in self.block.state_labels]

    def fast_path_note(self) -> str:
        """Why a nonlinear regulator runs on the fused path, for warnings and reports.

        Returns
        -------
        str
            One sentence naming the regulator.
        """
        return (f"regulator {self.label!r} is a Python nlsys: the fast path needs compiled "
                "kernels (numba cannot compile its Python functions), so the fused path "
                "runs it")

    def state_values(self, params: Mapping[str, Any]) -> dict[str, float]:
        """The regulator's equilibrium at zero input deviation, by assembly state name.

        Parameters
        ----------
        params : mapping of str to Any
            The system's parameters (``user_*``).

        Returns
        -------
        dict of str to float
            Zeros for an LTI regulator; a nonlinear one's steady state, solved from
            ``x_guess``.

        Raises
        ------
        RegulatorError
            If a nonlinear regulator has no steady state near ``x_guess`` or a nonzero
            output there.
        """
        names = self.state_names
        if self.kind == "lti" or not names:
            x = np.zeros(len(names))
        else:
            x = self._nl_equilibrium(params)
        if self.kind == "nonlinear":
            y = self._nl_out(x, np.zeros(len(self.inputs)), params)
            for name, val in zip(INJECTIONS, y, strict=True):
                if not abs(val) <= 1e-9:
                    raise RegulatorError(
                        f"regulator {self.label!r}: output {name!r} is {val:.3g} "
                        f"[{SIGNALS[name].unit}] at its steady state for zero input "
                        "deviation; it must be 0 there (the turbine's equilibrium has "
                        "P_aux = beta_aux = 0)")
        return dict(zip(names, (float(v) for v in x), strict=True))

    # -- nonlinear helpers (plain Python) -------------------------------------------------
    def _user_params(self, params: Mapping[str, Any]) -> dict[str, Any]:
        return {k: params[f"{PREFIX}_{k}"] for k in self._nl["keys"]}

    def _nl_out(self, x, du, params) -> np.ndarray:
        y = np.asarray(self.source.outfcn(0.0, x, du, self._user_params(params)), float)
        out = np.zeros(len(INJECTIONS))
        for j, name in enumerate(self.outputs):
            out[INJECTIONS.index(name)] = params[f"{PREFIX}_gain"] * np.ravel(y)[j]
        return out

    def _nl_equilibrium(self, params) -> np.ndarray:
        up = self._user_params(params)
        du = np.zeros(len(self.inputs))

        def fun(x):
            return np.asarray(self.source.updfcn(0.0, x, du, up), float).ravel()

        guess = np.array(self.x_guess, float)
        f0 = fun(guess)
        if np.all(np.abs(f0) <= 1e-12):
            return guess
        sol = root(fun, guess, method="hybr", tol=1e-13)
        res = float(np.max(np.abs(fun(sol.x))))
        if not (sol.success and res <= 1e-9):
            raise RegulatorError(
                f"regulator {self.label!r}: no steady state for zero input deviation near "
                f"x0 = {guess.tolist()} (residual {res:.2e}); give user_regulator(..., x0=...)")
        return np.asarray(sol.x, float)


def _lti_matrices(sys: ct.StateSpace, ins, outs, who: str) -> dict[str, np.ndarray]:
    """The kernel's matrices of an LTI regulator (C, D padded to both injection points)."""
    A, B, C, D = (np.array(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    nx, nu = A.shape[0], B.shape[1] if B.ndim == 2 else len(ins)
    B = B.reshape(nx, nu)
    C = C.reshape(len(outs), nx)
    D = D.reshape(len(outs), nu)
    for name, m in (("A", A), ("B", B), ("C", C), ("D", D)):
        if not np.all(np.isfinite(m)):
            raise RegulatorError(f"regulator {who!r}: matrix {name} is not finite")
    C2 = np.zeros((len(INJECTIONS), nx))
    D2 = np.zeros((len(INJECTIONS), nu))
    for j, name in enumerate(outs):
        C2[INJECTIONS.index(name)] = C[j]
        D2[INJECTIONS.index(name)] = D[j]
    return {f"{PREFIX}_dims": np.array([nx, nu, len(INJECTIONS)], float),
            f"{PREFIX}_A": A.ravel(), f"{PREFIX}_B": B.ravel(), f"{PREFIX}_C": C2.ravel(),
            f"{PREFIX}_D": D2.ravel()}


def _lti_block(sys: ct.StateSpace, ins, outs, who: str,
               extra: Mapping[str, float] | None = None):
    extra = dict(extra or {})
    mats = _lti_matrices(sys, ins, outs, who)
    nx = int(mats[f"{PREFIX}_dims"][0])
    D2 = mats[f"{PREFIX}_D"].reshape(len(INJECTIONS), len(ins))
    states = tuple(_state_name(s, i) for i, s in enumerate(sys.state_labels))
    if len(set(states)) != len(states):
        states = tuple(f"x{i}" for i in range(nx))
    refs = tuple(f"{PREFIX}_ref_{n}" for n in ins)
    # the factory's own parameters (user_k ...) ride at the end of the vector, unread by
    # the kernels: changing one rebuilds the matrices (UserRegulator.expand)
    keys = (f"{PREFIX}_dims", f"{PREFIX}_gain", *refs, f"{PREFIX}_A", f"{PREFIX}_B",
            f"{PREFIX}_C", f"{PREFIX}_D", *extra)
    params = {f"{PREFIX}_gain": 1.0, **{k: 0.0 for k in refs}, **mats, **extra}
    ft = {n: bool(np.any(D2[:, i] != 0.0)) for i, n in enumerate(ins)}
    spec = BlockSpec(name=PREFIX, update=lti_update if nx else None, output=lti_output,
                     states=states, inputs=tuple(ins), outputs=INJECTIONS, param_keys=keys,
                     feedthrough=any(ft.values()))
    return make_block(spec, params), ft


def _nl_block(sys: ct.NonlinearIOSystem, ins, outs, who: str):
    user_params = dict(sys.params or {})
    keys = tuple(user_params)
    shapes = {}
    for k, v in user_params.items():
        a = np.asarray(v, dtype=float) if not isinstance(v, str) else None
        if a is None or not np.all(np.isfinite(a)):
            raise RegulatorError(f"regulator {who!r}: parameter {k!r} = {v!r} is not a "
                                 "finite number or array")
        shapes[k] = a.shape
    pkeys = tuple(f"{PREFIX}_{k}" for k in keys)
    refs = tuple(f"{PREFIX}_ref_{n}" for n in ins)
    clash = sorted(set(pkeys) & ({f"{PREFIX}_gain", f"{PREFIX}_dims"} | set(refs)))
    if clash:
        raise RegulatorError(f"regulator {who!r}: parameter name(s) {clash} are reserved "
                             "(user_gain, user_dims, user_ref_<signal>)")
    all_keys = (f"{PREFIX}_gain", *refs, *pkeys)
    nu, nx = len(ins), sys.nstates
    sizes = [int(np.prod(shapes[k])) if shapes[k] else 1 for k in keys]
    upd, out = sys.updfcn, sys.outfcn
    slots = [INJECTIONS.index(n) for n in outs]
    ny_user = len(outs)

    def unpack(p):
        d, i = {}, 1 + nu
        for k, n in zip(keys, sizes, strict=True):
            v = p[i:i + n]
            d[k] = float(v[0]) if not shapes[k] else v.reshape(shapes[k]).copy()
            i += n
        return d

    def update(x, u, p, dx):
        du = u - p[1:1 + nu]
        dx[:] = np.asarray(upd(0.0, x, du, unpack(p)), float).ravel()

    def output(x, u, p, y):
        du = u - p[1:1 + nu]
        yy = np.asarray(out(0.0, x, du, unpack(p)), float).ravel() if out else x[:ny_user]
        y[:] = 0.0
        for j, s in enumerate(slots):
            y[s] = p[0] * yy[j]

    params = {f"{PREFIX}_gain": 1.0, **{k: 0.0 for k in refs},
              **{f"{PREFIX}_{k}": v for k, v in user_params.items()}}
    states = tuple(_state_name(s, i) for i, s in enumerate(sys.state_labels))
    spec = BlockSpec(name=PREFIX, update=update if nx else None, output=output,
                     states=states, inputs=tuple(ins), outputs=INJECTIONS,
                     param_keys=all_keys, feedthrough=True, compiled=False)
    return make_block(spec, params), {n: True for n in ins}, keys


def user_regulator(sys, *, name: str | None = None, x0=None,
                   _factory: tuple | None = None) -> UserRegulator:
    """Make a python-control system into a regulator block, in place of f-reg or P-reg.

    The regulator sees each input as its deviation from the operating point at t = 0 and
    must rest at zero output there; its outputs are the two injection points of the
    thesis's regulators, ``P_aux`` (the correction of the speed controller's power order,
    Figs. 4.1, 4.3) and ``beta_aux`` (the correction of the pitch command, Figs. 4.2, 4.4).
    A ``StateSpace`` or ``TransferFunction`` runs in compiled kernels on the fast path; a
    Python ``NonlinearIOSystem`` makes the simulation fall back to the fused path.

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction or control.NonlinearIOSystem
        Continuous time.  Input names: published signals (``"f"``, ``"dfdt"``, ``"P_g"``,
        ``"omega"``, ``"P_set"``, ``"v"`` ...; optionally with the unit, ``"f [pu]"``).
        Output names: ``"P_aux"`` [pu] and/or ``"beta_aux"`` [deg].
    name : str, optional
        Label (default: the system's name).
    x0 : array, optional
        Guess for a nonlinear regulator's steady state (default zeros).
    _factory : tuple, optional
        Internal: the factory and its arguments a ``"module:factory"`` regulator was made
        by, so that worker processes can make it again.

    Returns
    -------
    UserRegulator
        The block, its inputs and outputs; pass it (or ``sys`` itself) as ``regulator=`` to
        :func:`wtcontrol.build_island`, :func:`wtcontrol.build_turbine` or
        :func:`wtcontrol.build_black_start`.

    Raises
    ------
    RegulatorError
        If ``sys`` is not a continuous-time python-control system, reads a name that is not
        a published signal, drives a name other than ``P_aux`` and ``beta_aux``, or has no
        input or no output.

    Examples
    --------
    A synthetic-inertia response, -K df/dt through a washout, on the island frequency:

    >>> import control as ct
    >>> import wtcontrol as wt
    >>> sys = ct.tf([-2.0, 0.0], [1.0, 1.0], inputs="f", outputs="P_aux", name="inertia")
    >>> reg = wt.user_regulator(sys)
    >>> reg.inputs, reg.outputs
    (('f',), ('P_aux',))
    >>> asm = wt.build_island(regulator=reg)
    >>> wt.simulate(asm, wt.island_inputs(asm, 8.5), 10.0).status
    'ok'
    """
    if isinstance(sys, UserRegulator):
        return sys
    who = name or getattr(sys, "name", None) or "user"
    if not isinstance(sys, ct.InputOutputSystem):
        raise RegulatorError(f"regulator {who!r}: got {type(sys).__name__}; give a "
                             "control.StateSpace, TransferFunction or NonlinearIOSystem, one "
                             "of the names mppt, f-reg, p-reg, c-reg, or 'module:factory'")
    if sys.dt not in (0, None):
        raise RegulatorError(f"regulator {who!r}: discrete-time system (dt = {sys.dt}); "
                             "give a continuous-time one")
    ins = [_split(n, "input", who) for n in sys.input_labels]
    outs = [_split(n, "output", who) for n in sys.output_labels]
    _unique(ins, "input", who)
    _unique(outs, "output", who)
    # python-control keeps one label for a name given twice
    for role, labels, n in (("input", ins, sys.ninputs), ("output", outs, sys.noutputs)):
        if len(labels) != n:
            raise RegulatorError(f"regulator {who!r}: {n} {role}s but {len(labels)} distinct "
                                 f"names {labels}: an {role} name appears twice")
    if not outs:
        raise RegulatorError(f"regulator {who!r} has no output; drive P_aux and/or beta_aux")
    if not ins:
        raise RegulatorError(f"regulator {who!r} has no input; read a published signal "
                             f"({_examples()})")
    if isinstance(sys, ct.TransferFunction):
        sys_ss = ct.ss(sys)
    else:
        sys_ss = sys
    if isinstance(sys_ss, ct.StateSpace):
        fac, args = _factory or (None, {})
        block, ft = _lti_block(sys_ss, ins, outs, who,
                               {f"{PREFIX}_{a}": float(v) for a, v in args.items()})
        reg = UserRegulator(who, "lti", tuple(ins), tuple(outs), block, ft, sys,
                            factory=fac, factory_args={f"{PREFIX}_{a}": a for a in args})
    elif isinstance(sys, ct.NonlinearIOSystem):
        if isinstance(sys, ct.InterconnectedSystem):
            raise RegulatorError(f"regulator {who!r}: an interconnected system; linearise "
                                 "it, or write it as one nlsys")
        block, ft, keys = _nl_block(sys, ins, outs, who)
        guess = np.zeros(sys.nstates) if x0 is None else np.asarray(x0, float).ravel()
        if guess.size != sys.nstates:
            raise RegulatorError(f"regulator {who!r}: x0 has {guess.size} values, the "
                                 f"system {sys.nstates} states")
        reg = UserRegulator(who, "nonlinear", tuple(ins), tuple(outs), block, ft, sys,
                            x_guess=guess, _nl={"keys": keys})
    else:  # pragma: no cover - other python-control classes (FRD ...)
        raise RegulatorError(f"regulator {who!r}: {type(sys).__name__} has no state-space "
                             "form; give a StateSpace, TransferFunction or nlsys")
    return reg


def load_factory(spec: str):
    """The regulator a ``"package.module:factory"`` names.

    Parameters
    ----------
    spec : str
        ``"package.module:factory"``: a python-control system, or a function without
        required arguments that returns one; an LTI factory's numeric keyword arguments
        become parameters ``user_<arg>``.

    Returns
    -------
    UserRegulator
        The regulator, labelled with ``spec``.

    Raises
    ------
    RegulatorError
        If the module cannot be imported, has no such name, or a factory argument clashes
        with wtcontrol's own ``user_*`` parameters.
    """
    mod_name, _, attr = spec.partition(":")
    if not mod_name or not attr:
        raise RegulatorError(f"regulator {spec!r}: write 'module:factory'")
    try:
        mod = importlib.import_module(mod_name)
    except ImportError as exc:
        raise RegulatorError(f"regulator {spec!r}: cannot import module {mod_name!r} "
                             f"({exc})") from None
    try:
        fac = getattr(mod, attr)
    except AttributeError:
        raise RegulatorError(f"regulator {spec!r}: module {mod_name!r} has no "
                             f"{attr!r}") from None
    if isinstance(fac, ct.InputOutputSystem) or not callable(fac):
        reg = user_regulator(fac, name=spec)
    else:
        sys = fac()
        args = _numeric_defaults(fac) if isinstance(sys, (ct.StateSpace,
                                                          ct.TransferFunction)) else {}
        reserved = sorted(set(args) & ({"gain", "dims", "A", "B", "C", "D"}
                                       | {f"ref_{n}" for n in SIGNALS}))
        if reserved:
            raise RegulatorError(f"regulator {spec!r}: factory argument(s) {reserved} clash "
                                 "with wtcontrol's user_* parameters; rename them")
        reg = user_regulator(sys, name=spec, _factory=(fac, args))
    reg.label = spec
    return reg


def _numeric_defaults(fac) -> dict[str, float]:
    """The factory's keyword arguments with a numeric default: they become parameters
    ``user_<name>`` of an LTI regulator (sweeps, root loci, ``params=``)."""
    import inspect

    try:
        sig = inspect.signature(fac)
    except (TypeError, ValueError):
        return {}
    out = {}
    for p in sig.parameters.values():
        d = p.default
        if (p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and not isinstance(d, bool)
                and isinstance(d, (int, float)) and math.isfinite(d)):
            out[p.name] = float(d)
    return out
