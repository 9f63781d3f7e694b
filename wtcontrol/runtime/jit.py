"""The ``kernel`` decorator: block arithmetic compiled once, shared by every path.

Every block's update and output arithmetic is a pure function of plain float arrays
``(x, u, p, out)`` -- states, inputs, parameter vector, output buffer -- decorated with
:func:`kernel`.  The python-control wrappers in :mod:`wtcontrol.models.blocks` and
:mod:`wtcontrol.models.plants` call the kernels; the fused fast path (:mod:`wtcontrol.engine.fused`)
calls the very same functions from one generated right-hand side.

numba compiles a kernel on its first call and caches the machine code on disk
(``cache=True``) in the user cache, under the fingerprint of every wtcontrol source file
and of the numba/numpy/Python versions (:mod:`wtcontrol.runtime.cache`): numba alone only notices
edits to the file that defines a function, not to the functions it calls elsewhere, and it
would write into the package tree.  A new process pays the compile once per fingerprint.
Set ``WTCONTROL_NO_JIT=1`` to run the plain Python functions (for debugging or
coverage; :mod:`wtcontrol.runtime.settings`); results are the same to rounding.
"""

from __future__ import annotations

from .settings import settings

__all__ = ["kernel", "inline_kernel", "borrow", "JIT", "OPTIONS"]

JIT = not settings().no_jit  # WTCONTROL_NO_JIT, read once (wtcontrol.runtime.settings)

#: numba's options for every compiled function of wtcontrol (the kernels here, the
#: integrators and generated right-hand sides of :mod:`wtcontrol.engine.signatures`):
#: cached on disk, without the GIL, and numpy's error model -- a float division by zero
#: gives the IEEE 754 infinity or NaN instead of raising ``ZeroDivisionError``, so that a
#: division is not a test and a branch to an exception (the same floats for every non-zero
#: divisor; a state gone non-finite ends an integration as a solver failure at its time)
OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy"}

if JIT:
    import numba

    from .cache import cache_dir

    # Every kernel is decorated after this line, so each one's cache locator sees it.
    numba.config.CACHE_DIR = str(cache_dir("numba"))

    def kernel(func):
        """Compile ``func`` with numba (nopython, cached on disk).

        Parameters
        ----------
        func : callable
            A pure function of floats and float arrays.

        Returns
        -------
        numba.core.registry.CPUDispatcher
            The compiled function (its Python function in ``py_func``).
        """
        return numba.njit(**OPTIONS)(func)

    def inline_kernel(func):
        """Compile ``func`` to be inlined into its callers at numba's IR level.

        A generated module writes each block kernel's statements into its functions
        (:mod:`wtcontrol.engine.kernel_text`); it calls a kernel whose statements cannot be
        taken from its source, and a module built on another (the individual farm's on its
        turbine's, :mod:`wtcontrol.models.farm`) calls that one's functions, inlined so:
        as separate calls every slice of the state, signal and parameter vectors costs an
        atomic reference count increment and decrement; inlined (``inline="always"``), the
        compiler drops them, with the same results bit for bit.

        Parameters
        ----------
        func : callable
            A :func:`kernel` or a plain function.

        Returns
        -------
        numba.core.registry.CPUDispatcher
            The function compiled for inlining.
        """
        return numba.njit(inline="always", **OPTIONS)(
            getattr(func, "py_func", func))

    from numba import types as _types
    from numba.extending import intrinsic

    @intrinsic
    def borrow(typingctx, arr):
        """``arr`` as a view without its memory-info pointer (compiled code only).

        The generated right-hand side (:mod:`wtcontrol.engine.fused`,
        :mod:`wtcontrol.models.farm`) hands each inlined block kernel slices of its state,
        signal and parameter vectors; a slice of a borrowed array carries a null
        memory-info pointer, so its reference count increments and decrements are no-ops
        the compiler removes (those numba cannot prune across the kernels' branches), with
        the same results bit for bit.  Safe only where the caller keeps ``arr`` alive for
        as long as the view is used and the view is never returned or stored: inside one
        generated function call.

        Parameters
        ----------
        typingctx : numba.core.typing.Context
            The typing context of numba (passed by numba, not by the caller).
        arr : numba.types.Array
            The array's type; the compiled call takes the array itself.

        Returns
        -------
        tuple
            The signature and the code generator of the intrinsic (numba's protocol).
        """
        if not isinstance(arr, _types.Array):
            return None

        def codegen(context, builder, signature, args):
            src = context.make_array(arr)(context, builder, value=args[0])
            out = context.make_array(arr)(context, builder)
            out.meminfo = context.get_constant_null(_types.MemInfoPointer(arr.dtype))
            out.parent = context.get_constant_null(_types.pyobject)
            out.nitems = src.nitems
            out.itemsize = src.itemsize
            out.data = src.data
            out.shape = src.shape
            out.strides = src.strides
            return out._getvalue()

        return arr(arr), codegen

else:  # pragma: no cover - exercised only with WTCONTROL_NO_JIT=1

    def borrow(arr):
        """Return ``arr`` (JIT disabled).

        Parameters
        ----------
        arr : numpy.ndarray
            An array.

        Returns
        -------
        numpy.ndarray
            ``arr``.
        """
        return arr

    def kernel(func):
        """Return ``func`` unchanged (JIT disabled).

        Parameters
        ----------
        func : callable
            A pure function of floats and float arrays.

        Returns
        -------
        callable
            ``func``.
        """
        return func

    def inline_kernel(func):
        """Return the plain function of ``func`` (JIT disabled).

        Parameters
        ----------
        func : callable
            A :func:`kernel` or a plain function.

        Returns
        -------
        callable
            The Python function.
        """
        return getattr(func, "py_func", func)
