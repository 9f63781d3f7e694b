"""One way to run an assembled system: :func:`simulate`, returning a :class:`Result`.

* Checks parameters (unknown keys are errors) and inputs (every external input given,
  finite, sampled on increasing times).
* Starts from the assembly's computed equilibrium at the initial inputs (or a given full
  state vector -- a short one is an error, not zero padding).
* Picks the solver settings in one place (:class:`SolverPolicy`): max step no longer than
  the shortest input sample interval, integration restarted at every input discontinuity
  (a generator trip, a load step) so that no event is stepped over.
* Watches the assembly's monitors (a stalled rotor, a frequency collapse, the wind falling
  below cut-in) as terminal solver events and reports them with their time; a solver that
  gives up is reported with its time.  A trace is never cut without saying so.

Paths: ``"fast"`` (default) -- the compiled fused right-hand side integrated by the
compiled DP5 integrator (or by SciPy's ``solve_ivp`` with the compiled Jacobian, for a named
SciPy method); ``"fused"`` -- the fused ``control.nlsys`` through
``control.input_output_response``; ``"interconnect"`` -- python-control's interconnected
system, the reference the others are tested against and by far the slowest
(``benchmarks/bench_island.py`` times the paths; its figures are in ``benchmarks/README.md``).
"""

from __future__ import annotations

import math
import sys
import threading
import warnings
from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np
from scipy.integrate import solve_ivp

from ..core.errors import EXIT_INPUT, WtcontrolError
from ..core.params import ParameterError, with_close_names
from ..core.signals import F_NOMINAL_HZ
from ..engine.interp import interp_rows
from ..runtime.files import provenance

__all__ = ["simulate", "Result", "SolverPolicy", "SimulationError", "prepare_inputs"]


class SimulationError(WtcontrolError, RuntimeError):
    """The run could not be started (bad inputs, bad initial state)."""

    exit_code = EXIT_INPUT


#: the compiled Dormand-Prince 5(4) (:mod:`wtcontrol.engine.integrators.dp5`)
DP5_METHOD = "DP5"
#: the compiled Bogacki-Shampine 3(2) (:mod:`wtcontrol.engine.integrators.bs23`)
BS23_METHOD = "BS23"
#: the compiled integrator of the fast path (see :class:`SolverPolicy`)
COMPILED_METHOD = BS23_METHOD
#: the compiled linearly implicit integrator (Rosenbrock-W, :mod:`wtcontrol.engine.integrators.rosenbrock`)
ROSENBROCK_METHOD = "ROS34PW2"
COMPILED_METHODS = (DP5_METHOD, BS23_METHOD, ROSENBROCK_METHOD)
#: scipy methods that get the compiled finite-difference Jacobian on the fast path
_IMPLICIT = ("LSODA", "BDF", "Radau")
#: default relative tolerance by method (``SolverPolicy.rtol`` None); every other method
#: 1e-6.  BS23 1e-5: with its steps ending on the input samples its frequency error over
#: the 16 cases of ``bench_accuracy.py`` is 0.05 mHz at 1e-5 (bound 1 mHz; the step cap at
#: :data:`CAP_SAFETY`), below the 0.092 mHz it had at 1e-6 when it stepped across the
#: samples, for 2/3 of the evaluations in extreme wind (see :class:`SolverPolicy`)
DEFAULT_RTOL = {BS23_METHOD: 1e-5}


@dataclass(frozen=True)
class SolverPolicy:
    """Solver settings, chosen in one place.

    The island is not stiff (its fastest eigenvalues, about -12 +- 24j /s, are the pitch
    actuator, the speed filter and the converter), so on the fast path an explicit method
    whose step is held by its stability region beats an implicit method's Jacobians and
    solves, and what counts is the stability region per right-hand-side evaluation: the
    compiled Bogacki-Shampine 3(2) method needs about two thirds of the evaluations of
    Dormand-Prince 5(4).  Each segment starts with the step capped inside the stability
    region for the Jacobian there (systems of 64 states or more, the individual farm: from
    the eigenvalues of its weakly coupled diagonal blocks, a heuristic the error control
    backs), and a segment is handed to ``stiff_method`` where that cap, or Hairer's
    stiffness test, puts the step below ``stiff_step``.  Every input
    discontinuity (a ``{"steps": ...}`` input: trips, load steps) ends an integration
    segment, and inside a segment the inputs are taken from that side of the jump, so no
    event is stepped over or smeared.  ``benchmarks/bench_accuracy.py`` measures each method
    against DOP853 at rtol 1e-10 on the island's cases (frequency within 1 mHz, powers within
    0.1 % are the bounds the defaults meet).

    Parameters
    ----------
    method : str
        ``"auto"`` (default): on the fast path the compiled ``"BS23"`` (also for the
        individual farm of any size: with its steps ending on the input samples it takes
        fewer evaluations than DP5 there, and is nearer the reference), on the
        python-control paths ``reference_method``.
        ``"DP5"`` is the compiled Dormand-Prince 5(4), ``"ROS34PW2"`` the compiled
        Rosenbrock-W method; the compiled methods run on the fast path only.  Any
        ``scipy.integrate.solve_ivp`` method name runs that method on every path; on the
        fast path the implicit ones (LSODA, BDF, Radau) get the compiled finite-difference
        Jacobian.
    rtol : float, optional
        Relative tolerance, in (0, 1).  Default: by method, :data:`DEFAULT_RTOL` (1e-5 for
        the compiled BS23, whose steps end on the input samples) and 1e-6 for every other.
    atol : float, optional
        Absolute tolerance, positive.  Default: rtol / 100.
    max_step : float, optional
        Largest step [s].  Default: the shortest input sample interval (1 s for the
        reference wind series).
    dt_out : float
        Output sample time [s]; the segments' break times are added to the output grid.
    reference_method : str
        The ``solve_ivp`` method of ``"auto"`` on the python-control paths (``"fused"``,
        ``"interconnect"``).
    stiff_method : str
        The ``solve_ivp`` method a segment is handed to where the explicit step would fall
        below ``stiff_step``.
    stiff_step : float
        The step [s] below which a segment counts as stiff.
    jac_age : int
        Steps a Jacobian of the Rosenbrock-W method is reused for.

    Raises
    ------
    ParameterError
        If a tolerance, ``max_step`` or ``dt_out`` is out of range, or ``reference_method``
        or ``stiff_method`` is not a ``solve_ivp`` method.

    Examples
    --------
    >>> import wtcontrol as wt
    >>> policy = wt.SolverPolicy()
    >>> policy.method_for("fast"), policy.tolerances("BS23")
    ('BS23', (1e-05, 1e-07))
    >>> policy.method_for("interconnect"), policy.tolerances("LSODA")
    ('LSODA', (1e-06, 1e-08))
    """

    method: str = "auto"
    rtol: float | None = None  # None: DEFAULT_RTOL of the method, else 1e-6
    atol: float | None = None  # None: rtol / 100
    max_step: float | None = None
    dt_out: float = 0.1  # output sample time [s]
    reference_method: str = "LSODA"
    stiff_method: str = "LSODA"
    stiff_step: float = 5e-3
    jac_age: int = 10

    def __post_init__(self) -> None:
        if not ((self.rtol is None or 0 < self.rtol < 1)
                and (self.atol is None or self.atol > 0)):
            raise ParameterError(f"SolverPolicy: rtol must be in (0, 1) and atol positive, "
                                 f"got rtol={self.rtol!r}, atol={self.atol!r}")
        if self.max_step is not None and not self.max_step > 0:
            raise ParameterError(f"SolverPolicy: max_step must be positive, got "
                                 f"{self.max_step!r}")
        if not self.dt_out > 0:
            raise ParameterError(f"SolverPolicy: dt_out must be positive, got {self.dt_out!r}")
        for name in ("reference_method", "stiff_method"):
            if getattr(self, name) in ("auto", *COMPILED_METHODS):
                raise ParameterError(f"SolverPolicy: {name} must be a scipy solve_ivp "
                                     f"method, got {getattr(self, name)!r}")

    def method_for(self, path: str, asm=None) -> str:
        """The integration method that a simulation path uses.

        Parameters
        ----------
        path : {"fast", "fused", "interconnect"}
            The simulation path.
        asm : Assembly, optional
            The system (unused: every system runs the same method).

        Returns
        -------
        str
            ``method``, or for ``"auto"`` the compiled BS23 on the fast path and
            ``reference_method`` on the python-control paths.

        Raises
        ------
        ParameterError
            If a compiled method is asked for on a python-control path.
        """
        if self.method == "auto":
            return COMPILED_METHOD if path == "fast" else self.reference_method
        if self.method in COMPILED_METHODS and path != "fast":
            raise ParameterError(f"method {self.method!r} (compiled) runs on the fast path "
                                 f"only, not on path {path!r}")
        return self.method

    def kwargs(self, input_dt: float, path: str = "fast", asm=None) -> dict[str, Any]:
        """The integrator settings of a run, in ``scipy.integrate.solve_ivp``'s names.

        Parameters
        ----------
        input_dt : float
            The shortest input sample interval [s], the default of ``max_step``.
        path : {"fast", "fused", "interconnect"}
            The simulation path.
        asm : Assembly, optional
            The system (for ``"auto"``, see :meth:`method_for`).

        Returns
        -------
        dict
            ``method``, ``rtol``, ``atol`` and ``max_step``.
        """
        ms = self.max_step if self.max_step is not None else input_dt
        method = self.method_for(path, asm)
        rtol, atol = self.tolerances(method)
        return {"method": method, "rtol": rtol, "atol": atol, "max_step": ms}

    def tolerances(self, method: str) -> tuple[float, float]:
        """The relative and absolute tolerances of a method.

        Parameters
        ----------
        method : str
            The integration method (as returned by :meth:`method_for`).

        Returns
        -------
        tuple of float
            ``(rtol, atol)``: the given values, else :data:`DEFAULT_RTOL` of the method
            (1e-6 for any other) and rtol / 100.
        """
        rtol = self.rtol if self.rtol is not None else DEFAULT_RTOL.get(method, 1e-6)
        # rtol / 100 to 12 digits: 1e-7 for 1e-5, not 1.0000000000000001e-07
        atol = self.atol if self.atol is not None else float(f"{rtol / 100.0:.12g}")
        return float(rtol), float(atol)


class Result(ct.TimeResponseData):
    """A simulation result: a python-control ``TimeResponseData`` with signals by name.

    It *is* a ``control.TimeResponseData``: the system's external inputs
    are its ``inputs``, every other signal an ``output``, the states its ``states``
    (python-control's 2-D ``NamedSignal``: ``res.states["rotor_omega"]`` by name), so
    ``res.to_pandas()``, ``res.plot()`` / ``control.time_response_plot(res)`` and code
    written for python-control work on it; ``success`` is ``status == "ok"`` and
    ``message`` the failure with its time.

    ``res["omega"]`` gives any block output or input signal, ``res["rotor_omega"]`` a
    state; derived: ``res["f_Hz"]`` (frequency in Hz), ``res["P_g_MW"]`` (turbine/farm
    power in MW where the farm base is known) and, for a turbine with a generator
    efficiency, ``res["P_mech_MW"]`` and ``res["P_elec_MW"]``.  ``status`` is ``"ok"`` or
    the kind of failure (``"stall"``, ``"frequency collapse"``, ``"shutdown"``,
    ``"solver failed"``); ``events`` lists what happened when.  :meth:`to_dataframe` names
    each column with its unit (``f_pu``, ``f_Hz``, ``P_wind_MW``, ``beta_deg``).

    Results are made by :func:`simulate`; the parameters below are what it passes.

    Parameters
    ----------
    t : array_like
        Output times [s], increasing.
    signals : dict of str to ndarray
        Every input and output signal by name, one value per time.
    states : dict of str to ndarray
        Every state by name (``block_state``), one value per time.
    status : str
        ``"ok"`` or the kind of failure, which ended the run at the last time.
    events : list of dict
        What happened when: ``{"t": ..., "kind": ..., "message": ...}``.
    params : dict
        The parameters of the run (defaults with the overrides).
    meta : dict, optional
        The system's name, inputs and bases, the solver settings and the versions.
    _owned : tuple of ndarray, optional
        Internal to :func:`simulate`: its arrays of every signal and every state, one row
        each in the order of ``signals`` and ``states``, which the result takes over
        without a copy.  Not for callers.
    _later : tuple, optional
        Internal to :func:`simulate` (its ``signals``): every signal's name in order and a
        function giving every signal's row, ``signals`` holding only some of them; the
        others are evaluated on first use.  Not for callers.

    Examples
    --------
    >>> import wtcontrol as wt
    >>> asm = wt.build_island(regulator="f-reg")
    >>> res = wt.simulate(asm, wt.island_inputs(asm, 8.5), 20.0)
    >>> res.ok, res.t_end
    (True, 20.0)
    >>> float(res["f_Hz"][-1])  # constant wind: the island stays at 50 Hz
    50.0
    >>> res.column("P_wind"), "f_Hz" in res
    ('P_wind_MW', True)
    """

    def __init__(self, t, signals: dict[str, np.ndarray], states: dict[str, np.ndarray],
                 status: str, events: list[dict[str, Any]], params: dict[str, Any],
                 meta: dict[str, Any] | None = None, *, _owned=None, _later=None) -> None:
        t = np.asarray(t, dtype=float)
        self.t = t  # (set again below; summary_line reads it first)
        self.status = status
        self.events = list(events)
        self.meta = dict(meta or {})
        self._fill = None
        if _later is not None:
            # (order, fill) from simulate: every signal's name in order, ``signals`` only
            # some of them; fill() gives every signal's row (the same values for those)
            order, fill = _later
            inputs = [n for n in self.meta.get("inputs", []) if n in order]
            snames = list(states)
            Xo = _owned[1] if _owned is not None else None
            if order[:len(inputs)] == inputs and Xo is not None \
                    and Xo.shape == (len(snames), t.size):
                self._later_init(t, order, inputs, signals, snames, Xo, fill, status, params)
                return
            signals = dict(zip(order, fill(), strict=True))
            _owned = None
        inputs = [n for n in self.meta.get("inputs", []) if n in signals]
        outputs = [n for n in signals if n not in inputs]
        snames = list(states)

        # one array per kind, stacked as TimeResponseData stacks them (np.array of the
        # rows: a copy); the by-name dictionaries are views of its rows (no copy)
        def rows(names, d):
            return np.array([np.asarray(d[n], dtype=float) for n in names]) if names else \
                np.empty((0, t.size))

        Y = U = X = None
        if _owned is not None:
            # (S, X) handed over by simulate: every signal, one row each in the order of
            # ``signals``, and every state, in the order of ``states``, arrays no one else
            # holds -- the inputs and the outputs as row blocks of S, X itself (no copy)
            S, Xo = _owned
            order = list(signals)
            if order[:len(inputs)] == inputs and S.shape == (len(order), t.size) \
                    and Xo.shape == (len(snames), t.size):
                U, Y, X = S[:len(inputs)], S[len(inputs):], Xo
        if Y is None:
            Y, U, X = rows(outputs, signals), rows(inputs, signals), rows(snames, states)
        # TimeResponseData checks the shapes and sets the counts and labels on empty time
        # slices (its own np.array copies of nothing), then holds these arrays themselves
        super().__init__(
            t[:0], Y[:, :0], states=X[:, :0] if snames else None,
            inputs=U[:, :0] if inputs else None, issiso=False,
            output_labels=outputs, state_labels=snames, input_labels=inputs or None,
            sysname=self.meta.get("system"), params=params, success=status == "ok",
            message=None if status == "ok" else self.summary_line(),
            title=f"{self.meta.get('system', 'wtcontrol')}: {self.summary_line()}",
            plot_inputs=bool(inputs))
        self.t, self.y = t, Y
        self.x = X if snames else None
        self.u = U if inputs else None
        by_name = {n: self.u[i] for i, n in enumerate(inputs)}
        by_name.update({n: self.y[i] for i, n in enumerate(outputs)})
        self._signals: dict[str, np.ndarray] = {n: by_name[n] for n in signals}
        self._names = list(self._signals)
        self._states: dict[str, np.ndarray] = (
            {n: self.x[i] for i, n in enumerate(snames)} if snames else {})

    def _later_init(self, t, order, inputs, some, snames, X, fill, status, params) -> None:
        # some signals now, every signal's rows (y, u) on first use of any other
        outputs = order[len(inputs):]
        super().__init__(
            t[:0], np.empty((len(outputs), 0)), states=X[:, :0] if snames else None,
            inputs=np.empty((len(inputs), 0)) if inputs else None, issiso=False,
            output_labels=outputs, state_labels=snames, input_labels=inputs or None,
            sysname=self.meta.get("system"), params=params, success=status == "ok",
            message=None if status == "ok" else self.summary_line(),
            title=f"{self.meta.get('system', 'wtcontrol')}: {self.summary_line()}",
            plot_inputs=bool(inputs))
        self.t = t
        self.x = X if snames else None
        self._names = list(order)
        self._signals = dict(some)
        self._states = {n: self.x[i] for i, n in enumerate(snames)} if snames else {}
        self._fill = fill

    def _complete(self) -> None:
        """Every signal's rows: ``y``, ``u`` and the by-name views of them."""
        fill, self._fill = self._fill, None
        S = fill()
        nin = self.ninputs if self.input_labels else 0
        self._y, self._u = S[nin:], (S[:nin] if nin else None)
        self._signals = {n: S[i] for i, n in enumerate(self._names)}

    @property
    def y(self) -> np.ndarray:
        """The output signals, one row each (python-control's ``y``)."""
        if self._fill is not None:
            self._complete()
        return self._y

    @y.setter
    def y(self, value) -> None:
        self._y = value

    @property
    def u(self) -> np.ndarray | None:
        """The input signals, one row each (python-control's ``u``)."""
        if self._fill is not None:
            self._complete()
        return self._u

    @u.setter
    def u(self, value) -> None:
        self._u = value

    @property
    def signals(self) -> dict[str, np.ndarray]:
        """Every input and output signal by name (rows of ``u`` and ``y``)."""
        if self._fill is not None:
            self._complete()
        return self._signals

    def _signal(self, name: str) -> np.ndarray:
        if self._fill is not None and name not in self._signals:
            self._complete()
        return self._signals[name]

    def __getstate__(self) -> dict[str, Any]:
        # the by-name dictionaries are views of y, u, x: pickle the arrays once
        if self._fill is not None:
            self._complete()
        state = dict(self.__dict__)
        state.pop("_signals")
        state.pop("_states")
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        # (a result without input signals has no input labels)
        by_name = {n: self._u[i] for i, n in enumerate(self.input_labels or ())}
        by_name.update({n: self._y[i] for i, n in enumerate(self.output_labels)})
        self._signals = {n: by_name[n] for n in self._names}
        self._states = {n: self.x[i] for i, n in enumerate(self.state_labels)} \
            if self.x is not None else {}

    @property
    def ok(self) -> bool:
        """Whether the run reached its end time without a failure (``status == "ok"``)."""
        return self.status == "ok"

    @property
    def t_end(self) -> float:
        """The last output time [s]: the end time, or the time of the failure."""
        return float(self.t[-1])

    def names(self) -> list[str]:
        """The names that ``res[name]`` accepts: signals, states, then derived signals.

        Returns
        -------
        list of str
            The signal names, the state names and the derived names (``f_Hz`` ...), each
            group sorted.
        """
        return sorted(self._names) + sorted(self._states) + sorted(self._derived())

    def _derived(self) -> dict[str, Any]:
        def scaled(name, factors):
            x = self._signal(name)
            for k in factors:
                x = x * k
            return x

        return {d: (lambda s=s, k=k: scaled(s, k)) for d, (s, k) in
                _derived_signals(self._names, self.meta.get("base_MVA"),
                                 self.meta.get("gen_efficiency")).items()}

    def __getitem__(self, name):
        if not isinstance(name, str):  # python-control's legacy interface: res[0] = time
            return super().__getitem__(name)
        if name in self._signals:
            return self._signals[name]
        if self._fill is not None and name in self._names:
            return self._signal(name)
        if name in self._states:
            return self._states[name]
        der = self._derived()
        if name in der:
            return der[name]()
        by_column = {column_name(n): n for n in self.names()}
        if name in by_column:  # a column name of to_dataframe (``f_pu``, ``P_wind_MW``)
            return self[by_column[name]]
        raise KeyError(f"no signal {name!r} in the result; have {self.names()}")

    def __contains__(self, name: str) -> bool:
        return (name in self._names or name in self._states or name in self._derived()
                or name in {column_name(n) for n in self.names()})

    def column(self, name: str) -> str:
        """The column name of a signal in :meth:`to_dataframe`, with its unit.

        Parameters
        ----------
        name : str
            A signal or state name.

        Returns
        -------
        str
            The name with its unit from :mod:`wtcontrol.core.signals` (``f`` -> ``f_pu``,
            ``v`` -> ``v_m_per_s``); a state named ``block_signal`` takes the unit of that
            signal (``rotor_omega`` -> ``rotor_omega_pu``); dimensionless signals, derived
            names that carry a unit already (``f_Hz``) and internal states of no published
            signal (``pitch_x_int``) keep their name.
        """
        return column_name(name)

    def to_dataframe(self):
        """All signals, derived signals and states as a pandas DataFrame.

        Returns
        -------
        pandas.DataFrame
            One column per signal, derived signal and state, named with its unit
            (:meth:`column`), indexed by the time ``t_s`` [s].
        """
        import pandas as pd

        cols = {**self.signals, **{k: f() for k, f in self._derived().items()},
                **self._states}
        return pd.DataFrame({column_name(k): v for k, v in cols.items()},
                            index=pd.Index(self.t, name="t_s"))

    def to_control(self) -> ct.TimeResponseData:
        """The result as python-control's ``TimeResponseData``.

        Returns
        -------
        control.TimeResponseData
            The result itself, which is one.
        """
        return self

    def summary_line(self) -> str:
        """One line on how the run ended.

        Returns
        -------
        str
            ``"ok: 0.0-600.0 s"``, or the failure with its time and message.
        """
        if self.ok:
            return f"ok: {self.t[0]:.1f}-{self.t[-1]:.1f} s"
        ev = self.events[-1]
        return f"{self.status} at t = {ev['t']:.2f} s: {ev['message']}"


#: derived signals whose name carries its unit already
_DERIVED_UNITS = {"f_Hz": "Hz", "P_g_MW": "MW", "P_mech_MW": "MW", "P_elec_MW": "MW"}


def _unit_token(unit: str) -> str:
    """A unit as a column-name suffix: ``m/s`` -> ``m_per_s``, ``-`` -> ``""``."""
    if unit in ("-", ""):
        return ""
    return unit.replace("/", "_per_").replace(" ", "_").replace("^", "")


def column_name(name: str) -> str:
    """``name`` with its unit (see :meth:`Result.column`)."""
    from ..core.signals import SIGNALS

    if name in _DERIVED_UNITS:
        return name
    sig = SIGNALS.get(name)
    if sig is None and "_" in name:  # a state "block_signal": the unit of the signal
        sig = SIGNALS.get(name.split("_", 1)[1])
    token = _unit_token(sig.unit) if sig is not None else ""
    if not token or name.endswith(f"_{token}"):  # P_sg_pu, P_motor_pu: named with it already
        return name
    return f"{name}_{token}"


# ------------------------------------------------------------------------------------------
def prepare_inputs(asm, inputs: dict[str, Any], t_end: float):
    """Sample every external input of an assembly on one time grid.

    Parameters
    ----------
    asm : Assembly
        The system; every one of its ``inputs`` must be given, no other.
    inputs : dict of str to Any
        Each input by name: a number (constant), a :class:`wtcontrol.models.wind.WindSeries`,
        a pair ``(t, values)`` of arrays [s, input's unit], or ``{"steps": [(t0, value0),
        (t1, value1), ...]}`` (piecewise constant from ``t0``, the first value from 0 s).
    t_end : float
        End of the run [s]; every input must cover 0 to ``t_end``.

    Returns
    -------
    tu : numpy.ndarray
        The union of the inputs' sample times in [0, ``t_end``] [s], a time of a jump
        (a step, or a time given twice) twice: the left and the right limit.
    U : numpy.ndarray
        The inputs on ``tu``, one row per input in the order of ``asm.inputs``.
    breaks : list of float
        The jump times strictly inside (0, ``t_end``) [s], sorted.

    Raises
    ------
    ParameterError
        For an unknown or missing input, a ``t_end`` that is not positive, an input that is
        not one of the forms above, has non-finite values, decreasing times or does not
        cover the run.

    Notes
    -----
    Inputs made only of numbers and read-only series (a ``WindSeries``: its arrays cannot
    change) are sampled once per process for the next calls with the same series
    objects, numbers and ``t_end`` (a sweep's cases of one wind): each call gets copies of
    the same arrays.
    """
    key = _prepared_key(asm, inputs, t_end)
    if key is None:
        return _prepare_inputs(asm, inputs, t_end)
    with _PREPARED_LOCK:
        hit = _PREPARED.get(key)
    if hit is None or any(a is not b for a, b in zip(hit[0], _held(asm, inputs),
                                                     strict=True)):
        tu, U, breaks = _prepare_inputs(asm, inputs, t_end)
        if U.nbytes <= _PREPARED_MAX_BYTES:
            with _PREPARED_LOCK:
                if len(_PREPARED) >= _PREPARED_SIZE:
                    _PREPARED.pop(next(iter(_PREPARED)))
                _PREPARED[key] = (_held(asm, inputs), tu, U, breaks)
        return tu.copy(), U.copy(), list(breaks)
    return hit[1].copy(), hit[2].copy(), list(hit[3])


#: the sampled inputs of this process's latest runs (:func:`prepare_inputs`), by input
#: names, end time and each input's number or series object; each entry holds the series
#: it was made from (so that their ids stay theirs while it is kept)
_PREPARED: dict[tuple, tuple] = {}
_PREPARED_LOCK = threading.Lock()
#: entries kept (chosen: a sweep batch's cases come wind by wind, several systems a wind)
_PREPARED_SIZE = 8
#: the largest input record kept [bytes] (chosen: a 600-s record of 20 turbines' winds at
#: 0.1 s is 1 MB; a longer one is sampled anew each time, not held)
_PREPARED_MAX_BYTES = 4 * 2**20


def _read_only_series(spec) -> bool:
    """Whether ``spec`` is a series whose samples cannot change under a kept sampling: a
    frozen object (a ``WindSeries``) whose ``t`` and ``v`` are read-only arrays owning
    their memory."""
    params = getattr(type(spec), "__dataclass_params__", None)
    if params is None or not params.frozen:
        return False
    t, v = getattr(spec, "t", None), getattr(spec, "v", None)
    return (type(t) is np.ndarray and type(v) is np.ndarray and not t.flags.writeable
            and not v.flags.writeable and t.flags.owndata and v.flags.owndata)


def _prepared_key(asm, inputs: dict[str, Any], t_end: float) -> tuple | None:
    """The key of :data:`_PREPARED` for these inputs, None for inputs not kept (a pair of
    arrays, steps, a series that is not read-only, an unknown or missing input)."""
    if type(t_end) not in (float, int) or len(inputs) != len(asm.inputs):
        return None
    parts = []
    for name in asm.inputs:
        spec = inputs.get(name)
        if type(spec) in (float, int):
            x = float(spec)
            if not math.isfinite(x):
                return None
            parts.append((x, math.copysign(1.0, x)))  # -0.0 and 0.0 sample differently
        elif _read_only_series(spec):
            parts.append(id(spec))
        else:
            return None
    return (tuple(asm.inputs), float(t_end), tuple(parts))


def _held(asm, inputs: dict[str, Any]) -> tuple:
    """The series objects of a kept sampling's inputs, in the order of ``asm.inputs``."""
    return tuple(inputs[n] for n in asm.inputs if type(inputs[n]) not in (float, int))


def _prepare_inputs(asm, inputs: dict[str, Any], t_end: float):
    """:func:`prepare_inputs` itself (without the kept samplings)."""
    unknown = sorted(set(inputs) - set(asm.inputs))
    if unknown:
        raise ParameterError(f"{asm.name}: unknown input(s) {unknown}; inputs are {asm.inputs}")
    missing = [n for n in asm.inputs if n not in inputs]
    if missing:
        raise ParameterError(f"{asm.name}: input(s) {missing} not given")
    if not np.isfinite(t_end) or t_end <= 0:
        raise ParameterError(f"t_end must be a positive number of seconds, got {t_end!r}")
    series = []
    breaks: set[float] = set()
    for name in asm.inputs:
        spec = inputs[name]
        if hasattr(spec, "t") and hasattr(spec, "v"):  # WindSeries
            t, v = np.asarray(spec.t, float), np.asarray(spec.v, float)
        elif isinstance(spec, dict) and "steps" in spec:
            steps = sorted((float(a), float(b)) for a, b in spec["steps"])
            t_list, v_list = [], []
            for i, (ts, val) in enumerate(steps):
                if not (0.0 <= ts <= t_end) and i > 0:
                    raise ParameterError(f"input {name!r}: step time {ts} s outside "
                                         f"[0, {t_end}] s")
                if i == 0:
                    t_list.append(0.0)
                    v_list.append(val)
                    continue
                t_list += [ts, ts]
                v_list += [v_list[-1], val]
                breaks.add(ts)
            t_list.append(t_end)
            v_list.append(v_list[-1])
            t, v = np.array(t_list), np.array(v_list)
        elif np.isscalar(spec):
            val = float(spec)
            if not math.isfinite(val):
                raise ParameterError(f"input {name!r}: non-finite value at sample 0")
            # 0 < t_end (checked above): two increasing finite times covering the run
            series.append((np.array([0.0, t_end]), np.array([val] * 2)))
            continue
        else:
            try:
                t, v = (np.asarray(a, float) for a in spec)
            except (TypeError, ValueError):
                raise ParameterError(f"input {name!r}: give a number, a WindSeries, a pair "
                                     "(t, values) or {'steps': [(t, value), ...]}") from None
        if t.shape != v.shape or t.ndim != 1 or t.size < 2:
            raise ParameterError(f"input {name!r}: times and values must be 1-D arrays of "
                                 "the same length >= 2")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            bad = int(np.flatnonzero(~(np.isfinite(t) & np.isfinite(v)))[0])
            raise ParameterError(f"input {name!r}: non-finite value at sample {bad}")
        dt = np.diff(t)
        if np.any(dt < 0):
            bad = int(np.flatnonzero(dt < 0)[0])
            raise ParameterError(f"input {name!r}: time decreases at sample {bad + 1}")
        if t[0] > 0 or t[-1] < t_end - 1e-9:
            raise ParameterError(f"input {name!r} covers {t[0]}-{t[-1]} s but the run needs "
                                 f"0-{t_end} s")
        dup = t[1:][dt == 0]
        breaks.update(float(x) for x in dup)
        series.append((t, v))
    grid = np.unique(np.concatenate([s[0] for s in series]))
    grid = grid[(grid >= 0) & (grid <= t_end)]
    if grid[-1] < t_end:
        grid = np.append(grid, t_end)
    if breaks:  # duplicate the break times so that jumps stay sharp
        tu = np.sort(np.concatenate([grid, np.array(sorted(breaks))]))
        first_dup = np.r_[np.diff(tu) == 0, False]
    else:  # the sorted union itself, no time twice
        tu, first_dup = grid, np.zeros(grid.size, dtype=bool)
    U = np.empty((len(series), tu.size))
    where = None  # the sample positions of the last times (the turbines' winds share them)
    for i, (t, v) in enumerate(series):
        if where is None or where[0] is not t and not np.array_equal(where[0], t):
            where = (t, *_sample_at(t, tu, first_dup))
        U[i] = _sample(t, v, tu, where[1:])
    return tu, U, sorted(b for b in breaks if 0 < b < t_end)


def _sample_at(t, tu, first_dup):
    """Where :func:`_sample` takes each time of ``tu`` in ``t``: the index, whether the
    time is one of ``t``'s, and whether every one is."""
    # vectorised: one searchsorted per side for the whole grid, not a Python loop over samples
    i = np.where(first_dup, np.searchsorted(t, tu, side="left"),
                 np.searchsorted(t, tu, side="right") - 1)
    ic = np.clip(i, 0, t.size - 1)
    exact = (i >= 0) & (i < t.size) & (t[ic] == tu)
    return ic, exact, bool(exact.all())


def _sample(t, v, tu, at=None):
    """Sample (t, v) -- which may hold duplicated times at jumps -- at ``tu``.  Where ``tu``
    holds a time twice, the first takes the left limit and the second the right limit.
    ``at``: :func:`_sample_at` of these times (computed if not given)."""
    ic, exact, all_exact = at if at is not None else \
        _sample_at(t, tu, np.r_[np.diff(tu) == 0, False])
    if all_exact:  # every time one of t's: its sample (what np.where would take)
        return v[ic]
    return np.where(exact, v[ic], np.interp(tu, t, v))


def _min_dt(tu: np.ndarray) -> float:
    d = np.diff(tu)
    d = d[d > 0]
    return float(d.min()) if d.size else 1.0


def simulate(asm, inputs: dict[str, Any], t_end: float, *, params: dict | None = None,
             x0: np.ndarray | None = None, path: str = "fast",
             policy: SolverPolicy | None = None, t_out: np.ndarray | None = None,
             monitors: bool = True, signals=None) -> Result:
    """Simulate an :class:`~wtcontrol.models.turbine.Assembly` from ``t = 0`` to ``t_end`` [s].

    Parameters
    ----------
    asm : Assembly
        From :func:`wtcontrol.build_turbine`, :func:`wtcontrol.build_island` or
        :func:`wtcontrol.build_black_start`.
    inputs : dict
        One entry per external input: a number, a ``WindSeries``, a ``(t, values)`` pair or
        ``{"steps": [(t0, v0), (t1, v1), ...]}`` (piecewise constant; the integration
        restarts at each step).
    t_end : float
        End time [s].
    params : dict, optional
        Parameter overrides by prefixed name (``{"pitch_kp": 80.0}``); unknown keys are
        an error.
    x0 : array, optional
        Full initial state; default: the equilibrium at the inputs' values at t = 0.
    path : {"fast", "fused", "interconnect"}
        ``"fast"``: the compiled fused right-hand side and a compiled integrator;
        ``"fused"``: one python-control ``nlsys``; ``"interconnect"``: python-control's
        interconnected system, the reference.
    policy : SolverPolicy, optional
        Solver settings (default: ``SolverPolicy()``).
    t_out : array, optional
        Output times; default every ``policy.dt_out`` seconds.
    monitors : bool
        Watch the assembly's monitors (stall, collapse, shutdown) as terminal events.
    signals : sequence of str, optional
        The signals the caller reads (a sweep's metrics: ``("P_wind", "f", "beta",
        "omega")``): on the compiled path only those and the blocks they depend on are
        evaluated at the output times at once, every other signal when first asked for
        (``res.y``, ``res.signals``, ``res["P_g"]``), the same values either way.  A state
        name (always there) or a derived name (``f_Hz``: the signal it is made from) may be
        given too; a single name may be given as a string.  Default: every signal at once.

    Returns
    -------
    Result
        The signals, states and derived signals by name, ``status`` ``"ok"`` or the
        failure that ended the run (with its time in ``events``), the parameters and the
        versions that produced it.

    Raises
    ------
    ParameterError
        If a parameter name is unknown or a value out of range, an input is missing,
        unknown, not finite or does not cover the run, ``path`` is unknown, or a name in
        ``signals`` is none of the system's signals, states or derived signals.
    SimulationError
        If ``x0`` does not have one value per state.

    Examples
    --------
    >>> import wtcontrol as wt
    >>> asm = wt.build_island(regulator="f-reg")
    >>> wind = wt.reference_series("normal", duration=120.0)
    >>> res = wt.simulate(asm, wt.island_inputs(asm, wind), 120.0, params={"pitch_beta0": 3.3})
    >>> res.summary_line()
    'ok: 0.0-120.0 s'
    >>> bool(49.5 < res["f_Hz"].min() < 50.0 < res["f_Hz"].max() < 50.5)
    True
    """
    policy = policy or SolverPolicy()
    cfg = asm.meta.get("config")
    base = None
    if cfg is not None and hasattr(cfg, "turbine"):
        base = cfg.turbine.farm_MVA if cfg.farm else cfg.turbine.s_base_MVA
    base = asm.meta.get("base_MVA", base)
    eta = cfg.turbine.generator_efficiency if cfg is not None and hasattr(cfg, "turbine") \
        else None
    if signals is not None:  # before the run: a misspelt name fails at once
        signals = _signals_read(asm, signals, base, eta)
    prm = asm.check_params(params)
    tu, U, breaks = prepare_inputs(asm, inputs, t_end)
    u0 = {name: float(U[i, 0]) for i, name in enumerate(asm.inputs)}
    if x0 is None:
        x0, op, prm = asm.start(u0, prm, given=params)
    else:
        x0 = np.asarray(x0, dtype=float)
        op = {}
        if x0.shape != (asm.layout.nx,):
            raise SimulationError(f"{asm.name}: x0 has shape {x0.shape}, the system has "
                                  f"{asm.layout.nx} states {asm.state_names}")
        # a user's regulator: references from the given state (unless given with it)
        prm = asm.bind_refs(x0, u0, prm, given=params)
    if t_out is None:
        t_out = np.arange(0.0, t_end + 1e-9, policy.dt_out)
        if t_out[-1] < t_end - 1e-9:
            t_out = np.append(t_out, t_end)
    t_out = np.asarray(t_out, float)
    kw = policy.kwargs(_min_dt(tu), path, asm)

    events_fns, ev_meta = ([], []) if not monitors else _monitor_events(asm, tu, U, prm)
    note = None
    if path == "fast" and asm.fast_note:
        # a user's Python nlsys regulator: no compiled kernels, the fused path runs it
        note = f"fast path not used: {asm.fast_note}"
        path = "fused"
        kw = policy.kwargs(_min_dt(tu), path, asm)
    if path == "fast":
        p = asm.layout.pack_params(prm)
        sig_idx = np.arange(len(asm.layout.signal_names), dtype=np.int64)
        from ..runtime import precompile as _precompile

        if _precompile.running("bs23"):
            # a cold cache: while the helper process compiles BS23, compile the output
            # evaluation here (the same argument types as below) instead of after the run
            # (for most assemblies the kernel shared by all, wtcontrol.engine.grid)
            asm.outputs_grid(t_out[:1].copy(), x0[:, None].copy(), tu, U, p, sig_idx)
        T, X, status, events, stats = _run_fast(asm, p, tu, U, breaks, x0, t_out, kw,
                                                events_fns, ev_meta, policy)
        names = asm.layout.signal_names
        some = None if signals is None else \
            [i for i, n in enumerate(names) if n in signals]
        grid = asm.fast.grid_of(some) if some and asm.layout.compilable else None
        if grid is not None:
            # the signals asked for now (the blocks they need only), every signal when
            # the Result is first asked for another: the same values bit for bit
            def fill(T=T, X=X):
                return asm.outputs_grid(T, X, tu, U, p, sig_idx,
                                        out=_run_array(sig_idx.size * T.size).reshape(
                                            sig_idx.size, T.size))

            sel = np.array(some, dtype=np.int64)
            Ys = grid(T, np.ascontiguousarray(X), tu, U, p, np.zeros(asm.layout.nw), sel,
                      _run_array(sel.size * T.size).reshape(sel.size, T.size))
            sig_rows = {names[i]: Ys[j] for j, i in enumerate(some)}
            later = (list(names), fill)
        else:
            # every signal from the compiled output evaluation of the fused kernels, into
            # an array the Result keeps as it is (as it keeps X: no copy of either)
            Y = asm.outputs_grid(T, X, tu, U, p, sig_idx,
                                 out=_run_array(sig_idx.size * T.size).reshape(
                                     sig_idx.size, T.size))
            sig_rows = {n: Y[i] for i, n in enumerate(names)}
            later = None
        owned = (Y if later is None else None, X)
    elif path in ("fused", "interconnect"):
        # python-control's own outputs: every block output is an output of the system
        sys = asm.ios_all if path == "interconnect" else asm.fused_nlsys_all
        T, X, Yu, Yy, status, events = _run_ct(sys, asm, prm, tu, U, breaks, x0, t_out, kw,
                                               ev_meta, events_fns)
        stats, owned, later = {}, None, None
        sig_rows = {n: Yu[i] for i, n in enumerate(asm.inputs)}
        sig_rows.update({n: Yy[i] for i, n in enumerate(sys.output_labels)})
    else:
        raise ParameterError(f"unknown path {path!r}; choose 'fast', 'fused' or 'interconnect'")
    states = {n: X[i] for i, n in enumerate(asm.state_names)}
    meta = {
        "system": asm.name, "inputs": list(asm.inputs), "path": path, "solver": kw,
        "integration": stats,
        **({"note": note} if note else {}),
        "operating_point": op,
        "base_MVA": base,
        **({"gen_efficiency": eta} if eta is not None else {}),
        "versions": provenance(),  # wtcontrol version and source fingerprint, libraries
    }
    return Result(T, sig_rows, states, status, events,
                  dict(prm), meta, _owned=owned, _later=later)


def _derived_signals(names, base, eta) -> dict[str, tuple[str, tuple[float, ...]]]:
    # the derived signals of a result with these signals: each one's signal and the
    # factors it is multiplied by in turn (per unit -> Hz, MW; a datasheet turbine's
    # shaft and electrical power apart by its generator efficiency)
    d = {}
    if "f" in names:
        d["f_Hz"] = ("f", (F_NOMINAL_HZ,))
    if base and "P_g" in names:
        d["P_g_MW"] = ("P_g", (base,))
        if eta is not None:
            d["P_mech_MW"] = ("P_g", (base,))
            d["P_elec_MW"] = ("P_g", (base, eta))
    return d


def _signals_read(asm, signals, base, eta) -> set[str]:
    """The system's signals that :func:`simulate`'s ``signals`` names: each signal itself,
    a state nothing (the states are always there), a derived name (:meth:`Result.names`:
    ``f_Hz``, ``P_g_MW``, ...) the signal it is made from.

    Raises
    ------
    ParameterError
        Naming every name that is none of these, with the closest known names.
    """
    if isinstance(signals, str):
        signals = (signals,)
    index = asm.layout.sig_index
    derived = {d: src for d, (src, _) in _derived_signals(index, base, eta).items()}
    out, unknown = set(), []
    for n in signals:
        if n in index:
            out.add(n)
        elif n in derived:
            out.add(derived[n])
        elif not (isinstance(n, str) and n in asm.state_names):
            unknown.append(n)
    if unknown:
        known = [*asm.layout.signal_names, *asm.state_names, *derived]
        names = sorted(asm.layout.signal_names)
        raise ParameterError(
            f"simulate: unknown signal(s) {with_close_names(unknown, known)} in signals= "
            f"for system "
            f"{asm.name!r}; it has {len(names)} signals ({', '.join(names[:12])}"
            f"{', ...' if len(names) > 12 else ''}; all: asm.layout.signal_names), "
            f"{len(asm.state_names)} states and the derived signals "
            f"{', '.join(derived) or 'none'}")
    return out


def _monitor_events(asm, tu, U, prm):
    fns, meta = [], []
    for m in asm.monitors:
        thr = prm.get(m.threshold, m.threshold) if isinstance(m.threshold, str) else m.threshold
        if m.state in asm.state_names:
            i = asm.state_index(m.state)

            def fn(t, x, i=i, thr=thr):
                return x[i] - thr
        elif m.state in asm.inputs:
            row = U[asm.inputs.index(m.state)]
            if _never_crosses(row, thr):
                continue  # the input is known in advance: this monitor cannot fire

            def fn(t, x, row=row, thr=thr):
                return float(np.interp(t, tu, row)) - thr
        else:
            raise KeyError(f"monitor on unknown state/input {m.state!r}")
        fn.terminal = True
        fn.direction = m.direction
        fns.append(fn)
        meta.append((m, thr))
    return fns, meta


def _never_crosses(row: np.ndarray, thr: float) -> bool:
    """True when an input row, interpolated linearly between its samples, stays on one
    side of a monitor's threshold over the whole record -- by more than rounding
    (1e-9 relative): the monitor's function never changes sign, in either direction, so
    watching it (an interpolation per step and monitor) changes nothing."""
    if row.size == 0 or not np.all(np.isfinite(row)):
        return False
    margin = 1e-9 * max(1.0, abs(float(thr)))
    return bool(row.min() - thr > margin or thr - row.max() > margin)


_SPARE = threading.local()
#: the memory a thread keeps of its runs' sample arrays for its later runs [bytes] (chosen:
#: two 600-s runs of a 50-turbine farm, states and output grid, ~110 MB)
_SPARE_MAX_BYTES = 128 * 2**20
#: the arrays of one size a thread keeps (chosen: a loop ``res = simulate(...)`` holds the
#: last result while the next run makes its arrays, so a run's arrays are free two runs on)
_SPARE_PER_SIZE = 2


def _run_array(size: int) -> np.ndarray:
    """A float array of ``size`` values (uninitialised) for a run's state samples or
    output grid, which the :class:`Result` takes over: one of this thread's earlier runs'
    when nothing refers to it any more -- its result and every view of it gone (a view's
    ``base`` is this array, so its reference count counts them) -- else a new one, kept
    for the runs after (at most :data:`_SPARE_PER_SIZE` of a size and
    :data:`_SPARE_MAX_BYTES` in all).  A new array of the individual farm's size is fresh
    memory the kernel maps and zeroes page by page on first touch, the first runs of a
    process paying it until the C allocator's heap settles (``benchmarks/README.md``); a
    free earlier one is not."""
    held = getattr(_SPARE, "arrays", None)
    if held is None:
        held = _SPARE.arrays = []
    for i in range(len(held)):
        # 2: the list's reference and the argument's -- nothing else holds it or a view
        if held[i].size == size and sys.getrefcount(held[i]) == 2:
            a = held.pop(i)
            held.append(a)  # the most recently used last
            return a
    a = np.empty(size)
    if a.nbytes > _SPARE_MAX_BYTES:
        return a
    same = [i for i in range(len(held)) if held[i].size == size]
    if len(same) >= _SPARE_PER_SIZE:
        del held[same[0]]  # the least recently used of the size
    held.append(a)
    while sum(b.nbytes for b in held) > _SPARE_MAX_BYTES:
        held.pop(0)
    return a


def _run_columns(nx: int, n: int, direct: bool):
    """The state samples of a run on ``n`` output times, and the column view maker: with
    ``direct`` (several segments of the compiled integrator) one array of shape
    ``(nx, n)`` (:func:`_run_array`'s) -- the run's samples, handed to the :class:`Result`
    as they are -- whose columns from ``k`` on each segment fills through ``view(k)``, a
    C-contiguous ``(nx, n)`` array over the same memory shifted by ``k`` values (its
    column ``j`` is the run's column ``k + j`` for ``j < n - k``, the only ones the
    integrator writes: one per output time of its segment).  The segments' samples land
    where they belong: no work array per segment and no copy joining them (on the
    20-turbine farm a fresh 7.7 MB a run).  Without ``direct``: None."""
    if not direct:
        return None, None
    flat = _run_array(nx * n + n)  # the shifted views reach n values past the last row
    X = flat[:nx * n].reshape(nx, n)

    def view(k: int) -> np.ndarray:
        return flat[k:k + nx * n].reshape(nx, n)

    return X, view


def _segments(t_end, breaks):
    edges = [0.0, *[b for b in breaks if 0 < b < t_end], t_end]
    return list(zip(edges[:-1], edges[1:], strict=True))


def _run_fast(asm, p, tu, U, breaks, x0, t_out, kw, events_fns, ev_meta, policy):
    """The compiled fused right-hand side, segment by segment (restarting at each input
    discontinuity): the compiled DP5 integrator, or scipy's ``solve_ivp`` (implicit methods
    get the compiled Jacobian).  DP5 hands a segment over to ``policy.stiff_method`` from
    the time its steps become stability-limited below ``policy.stiff_step``."""
    fast = asm.fast  # p: the packed parameters (Layout.pack_params)
    w = np.zeros(asm.layout.nw)
    rhs_t, jac_t = fast.rhs_t, fast.jac_t
    seg = {"tu": tu, "U": U}  # the inputs as seen from inside the current segment

    def fun(t, x):
        return rhs_t(t, x, seg["tu"], seg["U"], p, w)

    def jac(t, x):
        return jac_t(t, x, seg["tu"], seg["U"], p, w)

    compiled = kw["method"] in COMPILED_METHODS
    rosenbrock = kw["method"] == ROSENBROCK_METHOD
    bs23 = kw["method"] == BS23_METHOD
    if compiled:  # the stiff hand-over: stiff_method with its own default tolerances
        rtol, atol = policy.tolerances(policy.stiff_method)
        scipy_kw = {**kw, "method": policy.stiff_method, "rtol": rtol, "atol": atol}
    else:
        scipy_kw = dict(kw)
    if scipy_kw["method"] in _IMPLICIT:
        scipy_kw["jac"] = jac
    mon = _monitor_arrays(asm, ev_meta)
    nx = asm.layout.nx
    Ts, Xs = [], []
    status, events = "ok", []
    stats = {"nfev": 0, "steps": 0, "rejected": 0, "stiff_from_s": []}
    x = np.array(x0, dtype=float)
    last = float(t_out[-1])
    segments = _segments(last, breaks)
    # the run's samples written in place by each segment while every segment is the
    # compiled integrator's and ends where the next output time belongs (_run_columns)
    X_run, at = _run_columns(nx, t_out.size, compiled and len(segments) > 1)
    filled = 0  # the run's columns filled in place so far (X_run[:, :filled])
    for a, b in segments:
        seg["tu"], seg["U"] = _segment_inputs(tu, U, a, b)
        inside = (t_out >= a) & ((t_out < b) | (b == last))
        te = t_out[inside]
        if te.size == 0 or te[0] > a:
            te = np.r_[a, te]
            X_run = None  # a sample not on the run's grid: each segment's own array
        elif X_run is not None and np.flatnonzero(inside)[0] != filled:
            X_run = None
        t_from = a
        h_stab = (_stable_step(fast.jacobian(a, x, seg["tu"], seg["U"], p, w),
                               method=kw["method"])
                  if compiled and not rosenbrock else np.inf)
        if h_stab < policy.stiff_step:
            stats["stiff_from_s"].append(a)  # stiff from the start: the implicit method
        elif compiled:
            # one segment: its samples are the run's, handed to the Result as they are
            # (a new array); several: written in place into the run's (_run_columns),
            # else each segment's own array, then joined
            X_out = at(filled) if X_run is not None else \
                _run_array(nx * te.size).reshape(nx, te.size)
            x_end, x_ev = np.empty(nx), np.empty(nx)
            h_max = min(kw["max_step"], h_stab)
            integrate = fast.ros34pw2 if rosenbrock else fast.bs23 if bs23 else fast.dp5
            keep = _monitors_that_can_fire(mon, seg["U"])
            code, n_out, t_stop, ev, _, nfev, nacc, nrej = integrate(
                a, b, x, seg["tu"], seg["U"], p, w, te, kw["rtol"], kw["atol"], h_max,
                float(policy.jac_age) if rosenbrock else policy.stiff_step,
                *(arr[keep] for arr in mon), X_out, x_end, x_ev)
            ev = int(keep[ev]) if ev >= 0 else ev
            Ts.append(te[:n_out])
            Xs.append(X_out[:, :n_out])
            x = x_end
            stats["nfev"] += nfev
            stats["steps"] += nacc
            stats["rejected"] += nrej
            if code == 0:
                filled += n_out
                continue
            X_run = None  # an event, a failure or the stiff hand-over: the samples joined
            if code == 1:
                m, thr = ev_meta[ev]
                status = m.kind
                events.append({"t": float(t_stop), "kind": m.kind,
                               "message": f"{m.message} ({m.state} crossed {thr:g})"})
                Ts.append(np.array([t_stop]))
                Xs.append(x_ev[:, None])
                break
            if code == -1:
                status = "solver failed"
                events.append({"t": float(t_stop), "kind": status,
                               "message": f"{kw['method']}: step size fell below the "
                                          "resolution of t (or the state is not finite)"})
                break
            # code 2: stiff -- the rest of the segment with the implicit method
            t_from = float(t_stop)
            stats["stiff_from_s"].append(t_from)
            te = te[n_out:]
            if te.size == 0 or te[0] > t_from:
                te = np.r_[t_from, te]
        X_run = None  # a segment of scipy's: the samples joined
        with warnings.catch_warnings():
            # LSODA's "excess work" warning: the same failure is reported as the run's
            # status "solver failed" with its time (below), so the warning adds nothing
            warnings.filterwarnings("ignore", message=r"lsoda: Excess work done",
                                    category=UserWarning)
            sol = solve_ivp(fun, (t_from, b), x, t_eval=te, events=events_fns or None,
                            **scipy_kw)
        Ts.append(sol.t)
        Xs.append(sol.y)
        stats["nfev"] += sol.nfev
        if sol.status == -1:
            t_fail = float(sol.t[-1]) if sol.t.size else t_from
            status = "solver failed"
            events.append({"t": t_fail, "kind": status, "message": sol.message})
            break
        if sol.status == 1:
            for (m, thr), te_, ye_ in zip(ev_meta, sol.t_events, sol.y_events, strict=True):
                if te_.size:
                    status = m.kind
                    events.append({"t": float(te_[0]), "kind": m.kind,
                                   "message": f"{m.message} ({m.state} crossed {thr:g})"})
                    Ts.append(te_[:1])
                    Xs.append(ye_[:1].T)
                    break
            break
        x = np.ascontiguousarray(sol.y[:, -1]) if sol.y.shape[1] else x
        if sol.t.size and sol.t[-1] < b - 1e-9:
            # make the next segment start exactly at b
            x = _advance(fun, sol.t[-1], b, x, scipy_kw)
    if X_run is not None and filled == t_out.size:
        # every segment's samples written in place: the run's array as it is
        return np.concatenate(Ts), X_run, status, events, stats
    if len(Ts) == 1:  # one segment (no input steps, no event): its samples as they are
        X = Xs[0]
        if len(segments) > 1 or not X.flags.c_contiguous:
            X = X.copy()  # columns of the run's array (the run failed in its first segment)
        return Ts[0], X, status, events, stats
    T = np.concatenate(Ts)
    # the segments' samples in order: drop the repeated segment ends (np.unique's result,
    # without its sort, when T does not decrease)
    dT = np.diff(T)
    if np.all(dT >= 0.0):
        keep = np.flatnonzero(np.r_[True, dT > 0.0])
    else:  # pragma: no cover - the segments come in order
        keep = np.unique(T, return_index=True)[1]
    X = np.concatenate(Xs, axis=1)
    if keep.size == T.size:  # nothing repeated: the segments joined, one copy
        return T, X, status, events, stats
    return T[keep], X[:, keep], status, events, stats


def _segment_inputs(tu, U, a, b):
    """The input samples of the segment [a, b] as seen from inside it: where a break time
    is held twice (left and right limit), keep the right limit at ``a`` and the left limit
    at ``b`` -- so that no stage evaluated at the end of a segment sees the next
    segment's step."""
    # tu is sorted: the samples in [a, b] are one run of them, taken as slices (the whole
    # record -- one segment -- as it is, no copy: nothing writes into a segment's inputs)
    i0 = int(np.searchsorted(tu, a, side="left"))
    i1 = int(np.searchsorted(tu, b, side="right"))
    if i1 - i0 > 2 and tu[i0] == tu[i0 + 1]:
        i0 += 1
    if i1 - i0 > 2 and tu[i1 - 1] == tu[i1 - 2]:
        i1 -= 1
    return np.ascontiguousarray(tu[i0:i1]), np.ascontiguousarray(U[:, i0:i1])


def _dp5_boundary(method: str = DP5_METHOD) -> tuple[np.ndarray, np.ndarray]:
    """Radius of the stability region |R(z)| <= 1 of the explicit ``method`` (Dormand-Prince
    5(4), or Bogacki-Shampine 3(2) for ``"BS23"``) along each direction of the left half
    plane (angle from the negative real axis 0 .. 90 deg)."""
    if method == BS23_METHOD:
        from ..engine.integrators.bs23 import BS_A, BS_B

        a, b = BS_A, BS_B
    else:
        from ..engine.integrators.dp5 import DP_A, DP_B

        a = np.zeros((6, 6))
        a[:, :5] = DP_A
        b = DP_B
    # R(z) = 1 + sum_k (b' A^(k-1) 1) z^k  (A strictly lower triangular: degree = stages)
    coef, v = [1.0], np.ones(b.size)
    for _ in range(b.size):
        coef.append(float(b @ v))
        v = a @ v
    ang = np.linspace(0.0, 90.0, 91)
    radii = np.linspace(1e-3, 4.0, 4000)
    z = -np.exp(-1j * np.deg2rad(ang))[:, None] * radii[None, :]
    stable = np.abs(np.polyval(coef[::-1], z)) <= 1 + 1e-12
    first_bad = np.argmin(stable, axis=1)  # first radius outside the region
    return ang, radii[first_bad]


_BOUNDARIES: dict[str, tuple[np.ndarray, np.ndarray]] = {}
_BLAS: list = []


def _blas_controller():
    """One ``threadpoolctl.ThreadpoolController``, made on first use and kept: made anew on
    each call (as ``threadpool_limits`` does) it scans the process's loaded libraries, which
    costs more than the 160-state eigenvalues it limits (``benchmarks/README.md``)."""
    if not _BLAS:
        from threadpoolctl import ThreadpoolController

        _BLAS.append(ThreadpoolController())
    return _BLAS[0]


#: the explicit integrators' step cap as a fraction of the largest stable step on the
#: Jacobian's eigenvalues at a segment's start (:func:`_stable_step`) [-].  Calibration,
#: chosen by ``benchmarks/bench_accuracy.py`` (its 16 cases, 600 s): the margin covers most
#: of the eigenvalues' drift along a segment (the 22 % island's stable step falls up to ~6 %
#: below its value at the start of a 600-s run) and the error control the rest (a step
#: outside the region grows the fast mode, and its error estimate rejects it); 0.95 against
#: 0.9 takes 6 % of BS23's evaluations off those cases (8 % in the normal-wind regulator
#: cases, where a 1-s input interval then takes 11 steps, not 12), their largest frequency
#: error 0.05 mHz against the 1-mHz bound; 0.99 takes 7 % off with five times the rejected
#: steps in normal wind
CAP_SAFETY = 0.95

# The step cap of large systems from their Jacobian's diagonal blocks (_block_eigvals):
# at most this many coupling states (chosen: the individual farm has one, the island's
# frequency; a system needing more is not of the block-and-hub shape the heuristic is for)
_MAX_HUBS = 4
# the largest coupling (its second-order eigenvalue shift's square root) relative to the
# cap-setting eigenvalue's modulus for which the blocks' eigenvalues are used (chosen: a
# shift of ~0.1^2 = 1 % of that eigenvalue, well inside the 5 % margin of CAP_SAFETY; the
# 20-turbine farm's is ~0.03, its caps 1e-5 off the full spectrum's)
_BLOCK_COUPLING_MAX = 0.1


def _cap_of(ev: np.ndarray, safety: float, method: str) -> tuple[float, complex]:
    """``safety`` times the largest stable step of ``method`` on the decaying modes ``ev``
    (inf if there is none), and the eigenvalue that sets it (0 if none)."""
    ang, rad = _BOUNDARIES[method]
    ev = ev[(ev.real < 0) & (np.abs(ev) > 1e-9)]
    if ev.size == 0:
        return np.inf, 0j
    phi = np.degrees(np.arctan2(np.abs(ev.imag), -ev.real))
    h = np.interp(phi, ang, rad) / np.abs(ev)
    i = int(np.argmin(h))
    return float(safety * h[i]), complex(ev[i])


_BLOCK_PATTERNS: dict[tuple[int, bytes], Any] = {}
_BLOCK_INDEX: dict[bytes, Any] = {}


def _split_at_hubs(nonzero: np.ndarray):
    """The coupling states, the other states, their components' labels and the number of
    components of the sparsity pattern ``nonzero`` (see :func:`_diagonal_blocks`), or None."""
    from scipy.sparse import csr_array
    from scipy.sparse.csgraph import connected_components

    n = nonzero.shape[0]
    A = nonzero | nonzero.T
    np.fill_diagonal(A, False)
    by_degree = np.argsort(-A.sum(axis=1), kind="stable")
    for m in range(1, _MAX_HUBS + 1):
        hubs = by_degree[:m]
        rest = np.setdiff1d(np.arange(n), hubs)
        nb, lab_rest = connected_components(csr_array(A[np.ix_(rest, rest)]),
                                            directed=False)
        if nb >= 2 and np.bincount(lab_rest).max() <= n // 2:
            return hubs, rest, lab_rest, nb
    return None


def _diagonal_blocks(J: np.ndarray) -> np.ndarray | None:
    """Each state's block of ``J``'s block-and-hub structure, or None if it has none: the
    few coupling states of highest degree in the sparsity graph (at most ``_MAX_HUBS``, as
    few as split the rest) removed, the connected components of the remaining graph are the
    blocks (none larger than half the states); each coupling state joins the block it is most
    strongly coupled to (``sqrt(sum|J[block, s]| * sum|J[s, block]|)``)."""
    n = J.shape[0]
    nonzero = J != 0
    key = (n, np.packbits(nonzero).tobytes())
    found = _BLOCK_PATTERNS.get(key, False)
    if found is False:
        found = _split_at_hubs(nonzero)
        if found is not None:  # the other states' block indicator, kept with the pattern
            hubs, rest, lab_rest, nb = found
            onehot = np.zeros((rest.size, nb))
            onehot[np.arange(rest.size), lab_rest] = 1.0
            found = (hubs, rest, lab_rest, onehot)
        if len(_BLOCK_PATTERNS) >= 16:  # a few patterns a system (saturations); kept small
            _BLOCK_PATTERNS.clear()
        _BLOCK_PATTERNS[key] = found
    if found is None:
        return None
    hubs, rest, lab_rest, onehot = found
    lab = np.empty(n, dtype=np.int64)
    lab[rest] = lab_rest
    for h in hubs:
        strength = (np.abs(J[rest, h]) @ onehot) * (np.abs(J[h, rest]) @ onehot)
        lab[h] = int(np.argmax(strength))
    return lab


def _block_index(lab: np.ndarray):
    """The block indicator (states x blocks) of the labels ``lab`` and, per block size in
    increasing order, the fancy indices of the blocks of that size in a stacked array (one
    set of labels a pattern and coupling-state assignment: kept, as the patterns are)."""
    key = lab.tobytes()
    idx = _BLOCK_INDEX.get(key)
    if idx is None:
        nb = int(lab.max()) + 1
        onehot = np.zeros((lab.size, nb))
        onehot[np.arange(lab.size), lab] = 1.0
        members = [np.flatnonzero(lab == k) for k in range(nb)]
        stacks = []
        for size in np.unique([m.size for m in members]):
            group = np.array([m for m in members if m.size == size])
            stacks.append((group[:, :, None], group[:, None, :]))
        if len(_BLOCK_INDEX) >= 16:
            _BLOCK_INDEX.clear()
        idx = _BLOCK_INDEX[key] = (onehot, stacks)
    return idx


def _block_eigvals(J: np.ndarray, safety: float,
                   method: str) -> tuple[np.ndarray, float] | None:
    """The eigenvalues of ``J``'s diagonal blocks (:func:`_diagonal_blocks`) and the cap
    they give (:func:`_cap_of`) if their coupling is weak, else None (then the full
    eigenvalues are used).  The coupling's
    measure: for each block k, ``sum_l S_kl * S_lk`` over the other blocks l, with ``S_kl``
    the sum of ``|J|`` over block k's rows and block l's columns -- the size of the coupling's
    second-order eigenvalue shift (``E_kl (lambda - J_ll)^-1 E_lk``) times a distance, and,
    unlike a norm of the coupling entries, unchanged by scaling a state; its largest square
    root over the blocks must be below ``_BLOCK_COUPLING_MAX`` times the modulus of the
    eigenvalue that sets the blocks' cap."""
    lab = _diagonal_blocks(J)
    if lab is None:
        return None
    onehot, stacks = _block_index(lab)
    S = onehot.T @ np.abs(J) @ onehot
    np.fill_diagonal(S, 0.0)
    coupling = float(np.sqrt(np.max(np.sum(S * S.T, axis=1))))
    ev = np.concatenate([np.linalg.eigvals(J[rows, cols]).ravel() for rows, cols in stacks])
    cap, lead = _cap_of(ev, safety, method)
    if coupling > _BLOCK_COUPLING_MAX * abs(lead):
        return None
    return ev, cap


def _stable_step(J: np.ndarray, safety: float = CAP_SAFETY,
                 method: str = DP5_METHOD) -> float:
    """The largest step for which the explicit ``method`` (DP5, BS23) is stable on every
    decaying mode of the Jacobian ``J`` (times ``safety``); inf if there is none.  Used as
    a step cap at each segment start so that an explicit step never starts outside the
    stability region (which would make the step-size control chatter at its edge).

    Systems of 64 states or more (the individual farm) take, when they have that shape, the
    eigenvalues of the Jacobian's diagonal blocks instead of all of them
    (:func:`_block_eigvals`: the turbines' blocks and the island's, coupled only through the
    island frequency's row and column) -- a performance heuristic, not an exact spectrum:
    the coupling moves the eigenvalues a little either way (on the 20-turbine farm the cap
    comes out ~1e-5 below the full spectrum's).  It is safe because the cap is a guard
    against starting steps outside the stability region, not an accuracy bound: the
    integrator's error control keeps every step's accuracy whatever the cap, and a cap
    slightly off costs at most rejected steps.  When the coupling is not small against the
    cap-setting eigenvalue (``_BLOCK_COUPLING_MAX``), or no such structure is found, the full
    eigenvalues are used.  Smaller systems (the aggregated island) always use the full
    eigenvalues."""
    if method not in _BOUNDARIES:
        _BOUNDARIES[method] = _dp5_boundary(method)
    if not np.all(np.isfinite(J)):
        return np.inf
    if J.shape[0] >= 64:
        # one BLAS thread: on a busy 2-core machine a threaded 160x160 eigvals took 0.87 s
        # against 6 ms single-threaded (20-turbine farm); small systems skip the limit
        with _blas_controller().limit(limits=1, user_api="blas"):
            blocks = _block_eigvals(J, safety, method)
            if blocks is not None:
                return blocks[1]
            ev = np.linalg.eigvals(J)
    else:
        ev = np.linalg.eigvals(J)
    return _cap_of(ev, safety, method)[0]


def _monitor_arrays(asm, ev_meta):
    """The monitors as arrays for the compiled integrator: kind (0 state, 1 input), index,
    threshold, direction."""
    kind, idx, thr, dirn = [], [], [], []
    for m, th in ev_meta:
        if m.state in asm.state_names:
            kind.append(0)
            idx.append(asm.state_index(m.state))
        else:
            kind.append(1)
            idx.append(asm.inputs.index(m.state))
        thr.append(float(th))
        dirn.append(float(m.direction))
    return (np.array(kind, dtype=np.int64), np.array(idx, dtype=np.int64),
            np.array(thr, dtype=float), np.array(dirn, dtype=float))


def _monitors_that_can_fire(mon, U):
    """Indices of the monitors the compiled integrator watches over a segment: every state
    monitor, and the input monitors whose row can reach its threshold somewhere in the
    segment's record ``U`` (:func:`_never_crosses`, the test the whole record passed in
    :func:`_monitor_events`, on the segment's samples).  The integrator sees a linear
    interpolation of the samples, held outside them, so an input monitor whose samples all
    stay on one side cannot fire and is left out: the run is the same, without its per-step
    interpolation (the individual farm has one per turbine)."""
    kind, idx, thr, _ = mon
    keep = [m for m in range(kind.size)
            if kind[m] != 1 or not _never_crosses(U[idx[m]], thr[m])]
    return np.array(keep, dtype=np.int64)


def _advance(fun, a, b, x, kw):
    sol = solve_ivp(fun, (a, b), x, **kw)
    return sol.y[:, -1]


def _run_ct(sys, asm, prm, tu, U, breaks, x0, t_out, kw, ev_meta, events_fns):
    """Reference path through python-control; the monitors are passed to ``solve_ivp`` as
    terminal events and checked again on the trajectory.  Returns times, states, inputs and
    outputs as python-control computed them (no wtcontrol kernel evaluates the outputs)."""
    Ts, Xs, Us, Ys = [], [], [], []
    status, events = "ok", []
    x = np.array(x0, dtype=float)
    solver_kw = {k: v for k, v in kw.items() if k != "method"}
    if events_fns:
        solver_kw["events"] = events_fns
    for a, b in _segments(float(t_out[-1]), breaks):
        mask = (tu >= a) & (tu <= b)
        tseg = tu[mask]
        Useg = U[:, mask]
        # duplicates at the segment edges: keep the value valid inside the segment
        tseg, idx = np.unique(tseg, return_index=True)
        Useg = Useg[:, idx] if a == 0 else _inside_values(tu, U, tseg, a, b)
        te = t_out[(t_out >= a) & (t_out <= b)]
        if te.size == 0 or te[0] > a:
            te = np.r_[a, te]
        if te[-1] < b:
            te = np.r_[te, b]
        resp = ct.input_output_response(
            sys, timepts=tseg, inputs=Useg, initial_state=x, params=prm,
            evaluation_times=te, solve_ivp_method=kw["method"], solve_ivp_kwargs=solver_kw,
            return_states=True)
        tt = resp.time
        keep = tt <= (b if b == t_out[-1] else b - 1e-12)
        Ts.append(tt[keep])
        Xs.append(resp.states[:, keep])
        Us.append(np.atleast_2d(resp.inputs)[:, keep])
        Ys.append(np.atleast_2d(resp.outputs)[:, keep])
        x = resp.states[:, -1]
        if tt[-1] < b - 1e-9 and resp.success:  # a terminal event stopped the segment
            vals = [abs(fn(tt[-1], x)) for fn in events_fns]
            m, thr = ev_meta[int(np.argmin(vals))]
            status = m.kind
            events.append({"t": float(tt[-1]), "kind": m.kind,
                           "message": f"{m.message} ({m.state} crossed {thr:g}; the reference "
                                      "path reports the last output time before the event)"})
            break
        if not resp.success:
            status = "solver failed"
            events.append({"t": float(resp.time[-1]), "kind": status,
                           "message": str(resp.message)})
            break
    T = np.concatenate(Ts)
    X = np.concatenate(Xs, axis=1)
    Uo = np.concatenate(Us, axis=1)
    Yo = np.concatenate(Ys, axis=1)
    # monitors after the fact (python-control has no event interface)
    for m, thr in ev_meta:
        if m.state in asm.state_names:
            s = X[asm.state_index(m.state)]
        else:
            s = np.interp(T, tu, U[asm.inputs.index(m.state)])
        crossed = np.flatnonzero((s - thr) * m.direction > 0) if status == "ok" else []
        crossed = crossed if len(crossed) else []
        if len(crossed):
            k = int(crossed[0])
            status = m.kind
            events.append({"t": float(T[k]), "kind": m.kind,
                           "message": f"{m.message} ({m.state} crossed {thr:g})"})
            T, X, Uo, Yo = T[: k + 1], X[:, : k + 1], Uo[:, : k + 1], Yo[:, : k + 1]
    # a time held twice (the last point of one segment, the first of the next) keeps the
    # first, as on the fast path
    T, keep = np.unique(T, return_index=True)
    return T, X[:, keep], Uo[:, keep], Yo[:, keep], status, events


def _inside_values(tu, U, tseg, a, b):
    """Input values on ``tseg`` as seen from inside the segment (a, b): at a the right
    limit, at b the left limit."""
    out = np.empty((U.shape[0], tseg.size))
    buf = np.empty(U.shape[0])
    for k, t in enumerate(tseg):
        tt = t + 1e-12 if t == a else (t - 1e-12 if t == b else t)
        interp_rows(tt, tu, U, buf)
        out[:, k] = buf
    return out
