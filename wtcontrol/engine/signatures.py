"""Compiled signatures of the fast path's shared kernels: the generated right-hand side
``rhs_c(x, u, p, w, dx)`` as a numba first-class function type, and lazily compiled
kernels with an explicit signature (the integrators, the Jacobians)."""

from __future__ import annotations

import warnings

from ..runtime.jit import JIT, OPTIONS

__all__ = ["RHS_SIG", "typed_rhs", "typed"]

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
        "grid": _nt.int64(_RHS, _F1, _F2, _F1, _F2, _F1, _F1, _I1, _F2),
        "dp5": _nt.Tuple((_nt.int64, _nt.int64, _nt.float64, _nt.int64, _nt.float64,
                          _nt.int64, _nt.int64, _nt.int64))(
            _RHS, _nt.float64, _nt.float64, _F1, _F1, _F2, _F1, _F1, _F1, _nt.float64,
            _nt.float64, _nt.float64, _nt.float64, _I1, _I1, _F1, _F1, _F2, _F1, _F1),
    }

    class _Lazy:
        """A kernel with an explicit signature, compiled (or loaded from numba's disk
        cache) on its first call rather than when wtcontrol is imported: a command that
        never runs it -- the Rosenbrock integrator when DP5 is used, the integrators in
        ``wtcontrol stability`` -- does not pay for it."""

        def __init__(self, sig, func):
            self.sig = sig
            self.py_func = func
            self.__doc__ = func.__doc__
            self.__name__ = func.__name__
            self._disp = None

        #: the name under which a helper process may compile it (:mod:`wtcontrol.runtime.precompile`)
        precompiled_as: str | None = None

        @property
        def dispatcher(self):
            if self._disp is None:
                from contextlib import nullcontext

                from ..runtime import precompile as _precompile

                name = self.precompiled_as
                if name:  # a helper compiling it into the cache: load its work
                    _precompile.wait(name)
                # on a cold cache compiled by one process at a time, the others load its
                # work (a kernel with a helper of its own waited for it above)
                with warnings.catch_warnings(), (
                        nullcontext() if name else _precompile.once(
                            f"{self.py_func.__module__}.{self.__name__}")):
                    # numba flags a first-class function handed on to a kernel compiled
                    # by type inference (BS23's step loop) as experimental: the
                    # right-hand side is one by design (RHS_SIG)
                    warnings.simplefilter("ignore", numba.core.errors
                                          .NumbaExperimentalFeatureWarning)
                    self._disp = numba.njit(self.sig, **OPTIONS)(
                        self.py_func)
                if name:
                    _precompile.mark(name)
            return self._disp

        def __call__(self, *args):
            return self.dispatcher(*args)

    def typed(name):
        """Decorator: compile the function with the signature ``name`` on its first call.

        Parameters
        ----------
        name : {"dp5", "jac", "lin", "grid"}
            The signature: ``"dp5"`` for every integrator, ``"jac"`` for
            :func:`wtcontrol.engine.jacobian.jac_fd`, ``"lin"`` for
            :func:`wtcontrol.engine.jacobian.linearize_fd`, ``"grid"`` for
            :func:`wtcontrol.engine.grid.grid_by_rhs`.

        Returns
        -------
        callable
            The decorator: a function to a lazily compiled kernel (called with its
            arguments positionally).
        """
        return lambda func: _Lazy(_SIGS[name], func)

    def typed_rhs(func):
        """Compile a generated ``rhs_c`` with :data:`RHS_SIG` (eagerly, cached).

        Parameters
        ----------
        func : callable
            The generated ``rhs_c(x, u, p, w, dx)``.

        Returns
        -------
        numba.core.registry.CPUDispatcher
            The compiled function.
        """
        disp = numba.njit(RHS_SIG, **OPTIONS)(func)
        disp._wtcontrol_addresses = _Addresses(disp)
        return disp

    from numba.experimental import function_type as _ft

    # numba's own lookups (the unboxing code of a first-class function argument calls
    # these two by name from their module on every call).  They are numba's private
    # functions: where a numba lacks them, nothing is replaced and every lookup is
    # numba's own (the same calls, only slower to start).
    _PATCH = callable(getattr(_ft, "_get_wrapper_address", None)) and \
        callable(getattr(_ft, "_get_jit_address", None))
    _numba_wrapper_address = getattr(_ft, "_get_wrapper_address", None)
    _numba_jit_address = getattr(_ft, "_get_jit_address", None)

    class _Addresses:
        """A compiled ``rhs_c``'s two addresses for :data:`RHS_SIG`, looked up once.

        A kernel taking the right-hand side as a first-class function (BS23, DP5, the
        Jacobians), called from Python, unboxes it on every call: numba looks up the
        address of its C wrapper (``_get_wrapper_address``) and of the compiled function
        (``_get_jit_address``), each a compile result and a search of LLVM's symbols --
        ~0.4 ms a call in a process that has loaded a few systems (``benchmarks/README.md``).
        Both are fixed once compiled: numba's lookups, made once here, answer for a
        generated ``rhs_c`` and its one signature (:func:`_get_wrapper_address`,
        :func:`_get_jit_address`); the calls go through the same compiled function.
        """

        __slots__ = ("disp", "c_addr", "jit_addr")

        def __init__(self, disp):
            self.disp, self.c_addr, self.jit_addr = disp, 0, 0

        def get(self) -> tuple[int, int]:
            if not self.jit_addr:
                self.c_addr = _numba_wrapper_address(self.disp, RHS_SIG)
                self.jit_addr = _numba_jit_address(self.disp, RHS_SIG)
            return self.c_addr, self.jit_addr

    def _get_wrapper_address(func, sig):
        """numba's ``_get_wrapper_address``: from :class:`_Addresses` for a generated
        ``rhs_c`` as :data:`RHS_SIG`, numba's own lookup for anything else."""
        a = getattr(func, "_wtcontrol_addresses", None)
        if type(a) is _Addresses and sig == RHS_SIG:
            return a.get()[0]
        return _numba_wrapper_address(func, sig)

    def _get_jit_address(func, sig):
        """numba's ``_get_jit_address``, as :func:`_get_wrapper_address`."""
        a = getattr(func, "_wtcontrol_addresses", None)
        if type(a) is _Addresses and sig == RHS_SIG:
            return a.get()[1]
        return _numba_jit_address(func, sig)

    if _PATCH:
        _ft._get_wrapper_address = _get_wrapper_address
        _ft._get_jit_address = _get_jit_address
else:  # pragma: no cover - WTCONTROL_NO_JIT=1
    RHS_SIG = None

    def typed(name):
        return lambda func: func

    def typed_rhs(func):
        return func
