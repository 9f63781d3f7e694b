"""The fused fast path: one right-hand side that evaluates every block once, in order.

python-control's interconnected system resolves the static connections on every
right-hand-side call (each output function runs several times per call: most of the call's
time; docs/model.md, Simulation and numerical choices).  Here the connection structure is
resolved once, when the system is assembled: blocks without feedthrough give their outputs
from their states, blocks with feedthrough follow in dependency order (an algebraic loop is
an error), then every block's update runs on its gathered inputs.  The same compiled kernels
as the blocks are called.

Two forms:

* :func:`fused_nlsys` -- a ``control.nlsys`` with the interconnected system's states,
  inputs, outputs and params: simulation, ``find_operating_point`` and ``linearize``
  work on it unchanged.
* :class:`FusedSystem` -- the compiled right-hand side, input interpolation and output
  evaluation generated as a real module (so numba can cache it on disk) for
  :func:`wtcontrol.simulation.simulate`'s fast path.

The fast path's integrators -- :func:`dp5` (Dormand-Prince 5(4) with dense output,
terminal monitors and a stiffness test), the default Bogacki-Shampine 3(2) of
:mod:`wtcontrol.engine.integrators.bs23` and the Rosenbrock-W of
:mod:`wtcontrol.engine.integrators.rosenbrock`, all with this signature -- and the
finite-difference Jacobian :func:`jac_fd` are compiled once for every assembly: they take
the generated module's ``rhs_c`` as a numba first-class function (a plain dispatcher
argument would make numba compile, and not cache, a copy per assembly).
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys as _sys
from typing import Any

import control as ct
import numpy as np

from ..runtime.cache import cache_dir
from ..runtime.jit import JIT

# the names this module held before the engine was divided (``wtcontrol.fused``)
from .grid import grid_by_rhs
from .integrators.common import PI_BETA, initial_step, monitor_value  # noqa: F401
from .integrators.dp5 import DP_A, DP_B, DP_C, DP_E, DP_P, dp5  # noqa: F401
from .interp import interp_row, interp_rows, interp_rows_from, locate_interval, rhs_at  # noqa: F401
from .jacobian import fd_jacobian_into, fd_partials, fd_partials_into, jac_fd, linearize_fd  # noqa: F401
from .layout import AssemblyError, Layout  # noqa: F401
from .signatures import RHS_SIG, typed, typed_rhs  # noqa: F401
from .spec import check_finite

__all__ = ["Layout", "FusedSystem", "fused_nlsys", "AssemblyError", "load_generated"]


def load_generated(source: str):
    """The module of the generated ``source``, imported once per process.

    Written once into the user cache (so that numba can cache its functions), atomically.

    Parameters
    ----------
    source : str
        The module's source (:meth:`Layout.source`).

    Returns
    -------
    module
        The imported module, named ``wtcontrol_fused_<digest of source>``.
    """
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
    try:
        # its right-hand side compiles as it is imported: on a cold cache in one process at
        # a time, the others load its work (wtcontrol.runtime.precompile.once)
        with _once(modname):
            spec.loader.exec_module(mod)
    except BaseException:  # no half-initialised module for the next call to find
        del _sys.modules[modname]
        raise
    return mod


def _once(name: str):
    if not JIT:
        from contextlib import nullcontext

        return nullcontext()
    from ..runtime.precompile import once

    return once(name)


class _Once:
    """A generated kernel whose first call in this process compiles it (or loads it from
    numba's cache) in one process at a time (:func:`wtcontrol.runtime.precompile.once`);
    later calls go straight to it."""

    __slots__ = ("fn", "name", "done")

    def __init__(self, fn, name: str):
        self.fn, self.name, self.done = fn, name, False

    def __call__(self, *args):
        if self.done:
            return self.fn(*args)
        with _once(self.name):
            out = self.fn(*args)
        self.done = True
        return out


class _RhsGrid:
    """The full output grid of an assembly through its compiled right-hand side
    (:func:`wtcontrol.engine.grid.grid_by_rhs`): called as the generated module's
    ``outputs_grid(T, X, tu, U, p, w, sig_idx, Y=None)``, with the same values bit for bit
    (``tests/test_fused.py``)."""

    __slots__ = ("rhs", "src")

    def __init__(self, rhs, src: np.ndarray):
        self.rhs, self.src = rhs, src

    def __call__(self, T, X, tu, U, p, w, sig_idx, Y=None):
        if Y is None:
            Y = np.empty((sig_idx.size, T.size))
        grid_by_rhs(self.rhs, T, X, tu, U, p, w, self.src[sig_idx], Y)
        return Y


class FusedSystem:
    """Compiled fused right-hand side of an assembly (see module docstring).

    Parameters
    ----------
    layout : Layout
        The assembly's resolved structure.

    Raises
    ------
    AssemblyError
        If a block runs plain Python functions (no compiled fast path).
    """

    def __init__(self, layout: Layout):
        if not layout.compilable:
            raise AssemblyError(f"no compiled fast path: block(s) {layout.python_blocks} run "
                                "plain Python functions")
        self.layout = layout
        if JIT:
            # on a cold cache, BS23 compiles in a helper process while this one compiles
            # the generated right-hand side below (wtcontrol.runtime.precompile)
            from ..runtime import precompile as _precompile

            _precompile.start("bs23")
        self.module = load_generated(layout.source())
        self.rhs = self.module.rhs
        name = self.module.__name__
        self.rhs_t = self.module.rhs_t
        self.rhs_c = self.module.rhs_c
        self._grids: dict[tuple[int, ...], Any] = {}
        self._sig_all = np.arange(layout.nsig, dtype=np.int64)
        # where rhs_c's output statements leave every signal (outputs): w[s] for a layout
        # without scratch, w[GRID_SRC[s]] where the grid reads them so; None: the grid
        self._rhs_src = None
        if hasattr(self.module, "GRID_SRC"):
            self._rhs_src = np.asarray(self.module.GRID_SRC, dtype=np.int64)
        elif not any(sl.spec.scratch for sl in layout.slots):
            self._rhs_src = self._sig_all
        if JIT and self._rhs_src is not None:
            # every signal through rhs_c (wtcontrol.engine.grid): one kernel for every
            # assembly, so the module's own output grid is never compiled
            self.outputs_grid = _RhsGrid(self.rhs_c, self._rhs_src)
        else:
            # compiled on its first call: on a cold cache in one process at a time
            self.outputs_grid = _Once(self.module.outputs_grid, f"{name}.grid") if JIT \
                else self.module.outputs_grid

    def grid_of(self, signals):
        """The output grid of some signals only.

        ``outputs_grid``'s arguments; it evaluates the blocks those signals depend on
        (:meth:`Layout.grid_source`) and compiles on its first call (a module of its own
        per set of signals).

        Parameters
        ----------
        signals : iterable of int
            The signals' indices.

        Returns
        -------
        callable or None
            ``outputs_grid(T, X, tu, U, p, w, sig_idx, Y)``; None where the layout cannot
            give one (use :attr:`outputs_grid`).
        """
        key = tuple(sorted({int(i) for i in signals}))
        if key not in self._grids:
            src = self.layout.grid_source(key)
            if src is None:
                self._grids[key] = None
            else:
                mod = load_generated(src)
                self._grids[key] = _Once(mod.outputs_grid, f"{mod.__name__}.grid") \
                    if JIT else mod.outputs_grid
        return self._grids[key]

    def outputs(self, x, u, p, w) -> int:
        """Every signal at (x, u) into ``w[:nsig]``: the output grid at one time.

        The compiled right-hand side ``rhs_c`` (compiled with the module), whose output
        statements are the output grid's, read where they leave each signal (the
        grid's ``GRID_SRC``), rather than a kernel of its own or the full output grid: on a
        cold cache a process that evaluates signals at single points only (the stability
        study's operating points, python-control's path) compiles no output evaluation
        (the signals are the grid's and the generated ``outputs``'s, bit for bit: a test).
        A layout whose right-hand side leaves some signal nowhere uses the output grid.
        The rest of ``w`` (input buffers, scratch) is their work.

        Parameters
        ----------
        x : numpy.ndarray
            State of the assembly (``nx`` values).
        u : numpy.ndarray
            External inputs, in the order of the layout's inputs.
        p : numpy.ndarray
            Parameter vector.
        w : numpy.ndarray
            Work array (``nw`` values): its first ``nsig`` values are set to the signals.

        Returns
        -------
        int
            0.
        """
        if self._rhs_src is not None:
            x = np.ascontiguousarray(x, dtype=float)
            self.rhs_c(x, np.ascontiguousarray(u, dtype=float), p, w, np.empty(x.size))
            w[:self._sig_all.size] = w[self._rhs_src]
            return 0
        t0 = np.zeros(1)
        y = self.outputs_grid(t0, np.ascontiguousarray(x, dtype=float).reshape(-1, 1), t0,
                              np.ascontiguousarray(u, dtype=float).reshape(-1, 1), p, w,
                              self._sig_all, np.empty((self._sig_all.size, 1)))
        w[:self._sig_all.size] = y[:, 0]
        return 0

    def jac_t(self, t, x, tu, U, p, w) -> np.ndarray:
        """Finite-difference Jacobian d rhs / dx at time ``t``, compiled in the generated module.

        Cheap to call, for scipy's implicit methods.

        The one place the difference loop of :func:`fd_partials_into` is written out again
        (the same step rule and quotient, equal to the last bit: a test), because it must be:
        a generated function that passes its own right-hand side to the shared kernel
        cannot be cached by numba ("uses dynamic globals": every process would recompile
        it), and calling the shared kernel from Python (:meth:`jacobian`) costs ~90 us more
        per call for converting the right-hand side to a first-class function, while scipy's
        LSODA asks for ~2900 Jacobians in one 600-s island run (measured: +0.26 s on ~1 s).

        Parameters
        ----------
        t : float
            Time [s].
        x : array_like
            State.
        tu : numpy.ndarray
            Sample times of the input record [s].
        U : numpy.ndarray
            The input record, one row per input.
        p : numpy.ndarray
            Parameter vector.
        w : numpy.ndarray
            Work array of the assembly.

        Returns
        -------
        numpy.ndarray
            The Jacobian d rhs/dx, shape (nx, nx).
        """
        return self.module.jac_t(float(t), np.ascontiguousarray(x, dtype=float), tu, U, p, w)

    def jacobian(self, t, x, tu, U, p, w) -> np.ndarray:
        """The same forward-difference Jacobian as :func:`jac_fd`, as a loop in Python.

        The same steps, the same numbers, over the compiled right-hand side: ~0.1 ms, for
        one-off uses such as the step cap at each segment start -- and it compiles nothing
        beyond the right-hand side (the first run of a new user does not wait for
        :func:`jac_fd`'s compilation).

        Parameters
        ----------
        t : float
            Time [s].
        x : array_like
            State.
        tu : numpy.ndarray
            Sample times of the input record [s].
        U : numpy.ndarray
            The input record, one row per input.
        p : numpy.ndarray
            Parameter vector.
        w : numpy.ndarray
            Work array of the assembly.

        Returns
        -------
        numpy.ndarray
            The Jacobian d rhs/dx, shape (nx, nx).
        """
        x = np.array(x, dtype=float)
        u = np.empty(U.shape[0])
        interp_rows(float(t), tu, U, u)
        return fd_partials(self.rhs, x, u, p, w, np.empty(0, np.int64), x.size, 0.0)

    def dp5(self, *args):
        """The compiled integrator :func:`dp5` on this system's right-hand side.

        Parameters
        ----------
        *args
            The arguments of :func:`wtcontrol.engine.integrators.dp5.dp5` after ``rhs``,
            positionally: t0, t1, x0, tu, U, p, w, t_eval, rtol, atol, max_step, stiff_step,
            mon_kind, mon_idx, mon_thr, mon_dir, X_out, x_end, x_event.

        Returns
        -------
        tuple
            (status, n_out, t, event, t_event, nfev, naccept, nreject), as
            :func:`wtcontrol.engine.integrators.dp5.dp5`.
        """
        return dp5(self.rhs_c, *args)

    def ros34pw2(self, *args):
        """The compiled Rosenbrock-W integrator ROS34PW2 on this system's right-hand side.

        :mod:`wtcontrol.engine.integrators.rosenbrock`; the same arguments as :meth:`dp5`,
        ``stiff_step`` being the number of steps a Jacobian is reused.

        Parameters
        ----------
        *args
            The arguments of :func:`wtcontrol.engine.integrators.dp5.dp5` after ``rhs``,
            positionally: t0, t1, x0, tu, U, p, w, t_eval, rtol, atol, max_step, jac_age,
            mon_kind, mon_idx, mon_thr, mon_dir, X_out, x_end, x_event.

        Returns
        -------
        tuple
            (status, n_out, t, event, t_event, nfev, naccept, nreject), as
            :func:`wtcontrol.engine.integrators.dp5.dp5`.
        """
        from .integrators.rosenbrock import ros34pw2

        return ros34pw2(self.rhs_c, *args)

    def bs23(self, *args):
        """The compiled Bogacki-Shampine 3(2) integrator on this system's right-hand side.

        :mod:`wtcontrol.engine.integrators.bs23`; the same arguments as :meth:`dp5`.

        Parameters
        ----------
        *args
            The arguments of :func:`wtcontrol.engine.integrators.dp5.dp5` after ``rhs``,
            positionally: t0, t1, x0, tu, U, p, w, t_eval, rtol, atol, max_step, stiff_step,
            mon_kind, mon_idx, mon_thr, mon_dir, X_out, x_end, x_event.

        Returns
        -------
        tuple
            (status, n_out, t, event, t_event, nfev, naccept, nreject), as
            :func:`wtcontrol.engine.integrators.dp5.dp5`.
        """
        from .integrators.bs23 import bs23

        return bs23(self.rhs_c, *args)

    def work(self) -> np.ndarray:
        """A zeroed work array for the right-hand side.

        Returns
        -------
        numpy.ndarray
            ``layout.nw`` zeros.
        """
        return np.zeros(self.layout.nw)


def fused_nlsys(layout: Layout, ios: ct.InterconnectedSystem, params: dict,
                compiled: FusedSystem | None = None, name: str | None = None):
    """A ``control.nlsys`` equal to ``ios`` but evaluated by the fused right-hand side.

    Same states, inputs, outputs and params as the interconnected system ``ios``; outputs
    are the named signals that ``ios`` exposes.  Compiled (:class:`FusedSystem`) when JIT is
    on and every block has kernels, else the plain-Python :meth:`Layout.rhs_into`.

    Parameters
    ----------
    layout : Layout
        The resolved structure of ``ios``'s blocks.
    ios : control.InterconnectedSystem
        The interconnected system it replaces.
    params : dict
        Default parameter values.
    compiled : FusedSystem or None, optional
        An existing compiled system of ``layout``; None: made here if it can be.
    name : str or None, optional
        The system's name; None: ``"<ios.name>_fused"``.

    Returns
    -------
    control.NonlinearIOSystem
        The fused system.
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
            check_finite(dx, f"system {name or ios.name!r}", t)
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
