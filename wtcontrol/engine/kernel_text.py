"""A block kernel's statements as source text, for the generated modules to inline.

The generated modules (:meth:`wtcontrol.engine.layout.Layout.source`) run every block's
kernels inside one compiled function.  Calling them as numba's inlined functions
(``inline="always"``, :func:`wtcontrol.runtime.jit.inline_kernel`) costs compile time at
each call site: numba copies and renames the callee's IR into the caller there.  Written
into the generated function as statements instead, numba compiles one flat function: the
same statements on the same values in the same order, so the same results bit for bit.

:func:`kernel_body` takes a kernel's statements from its source (:func:`inspect.getsource`,
:mod:`ast`), its arguments and locals renamed with a suffix of the caller's choosing and its
module's globals (the helpers it calls, such as ``clip``; constants) by aliases the caller
imports.  A kernel whose statements cannot be taken that way -- no source, a ``return``, a
nested function or comprehension, a closure, a name neither local, global nor builtin --
gives None: the caller then calls it as an inlined function.
"""

from __future__ import annotations

import ast
import builtins
import inspect
import sys
import textwrap
from dataclasses import dataclass

__all__ = ["KernelBody", "kernel_body", "global_alias"]

#: statements and expressions a kernel's text may not contain (each would change meaning
#: when written into another function: a return ends the caller, a nested scope binds
#: names of its own)
_REFUSED = (ast.Return, ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef,
            ast.Global, ast.Nonlocal, ast.comprehension, ast.Yield, ast.YieldFrom,
            ast.Await, ast.Try, ast.With, ast.AsyncWith, ast.AsyncFor, ast.Import,
            ast.ImportFrom, ast.NamedExpr, ast.Delete, ast.Starred)


@dataclass(frozen=True)
class KernelBody:
    """A kernel's statements, renamed for one generated function.

    Parameters
    ----------
    args : tuple of str
        The renamed names of its arguments, in order (the caller binds them first).
    lines : tuple of str
        Its statements, unindented (its docstring left out).
    imports : tuple of (str, str, str)
        ``(module, name, alias)`` of each global it reads: the caller writes
        ``from module import name as alias``.
    """

    args: tuple[str, ...]
    lines: tuple[str, ...]
    imports: tuple[tuple[str, str, str], ...]


def global_alias(module: str, name: str) -> str:
    """The generated module's name for ``name`` of ``module`` (one per pair).

    Parameters
    ----------
    module : str
        The module's dotted name.
    name : str
        The global's name in it.

    Returns
    -------
    str
        ``_g_<module with dots as underscores>_<name>``.
    """
    return f"_g_{module.replace('.', '_')}_{name}"


def kernel_body(fn, suffix: str) -> KernelBody | None:
    """The statements of kernel ``fn``, its arguments and locals renamed ``<name>__<suffix>``.

    Parameters
    ----------
    fn : callable
        A kernel (:func:`wtcontrol.runtime.jit.kernel`) or its Python function.
    suffix : str
        The renamed locals' suffix (an identifier; the caller keeps it unique per kernel
        in a generated function).

    Returns
    -------
    KernelBody or None
        None if the statements cannot be taken from the source (see the module's text).
    """
    py = getattr(fn, "py_func", fn)
    code = getattr(py, "__code__", None)
    module = sys.modules.get(getattr(py, "__module__", None) or "")
    if code is None or code.co_freevars or module is None \
            or getattr(module, "__dict__", None) is not py.__globals__:
        return None
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(py)))
    except (OSError, TypeError, SyntaxError):
        return None
    if len(tree.body) != 1 or not isinstance(tree.body[0], ast.FunctionDef) \
            or tree.body[0].name != py.__name__:
        return None
    fdef = tree.body[0]
    a = fdef.args
    if a.posonlyargs or a.vararg or a.kwonlyargs or a.kwarg or a.defaults:
        return None
    body = list(fdef.body)
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
            and isinstance(body[0].value.value, str):
        body = body[1:]  # the docstring
    if not body:
        return None
    local = set(code.co_varnames)
    imports: dict[str, tuple[str, str, str]] = {}
    for stmt in body:
        for node in ast.walk(stmt):
            if isinstance(node, _REFUSED):
                return None
            if not isinstance(node, ast.Name):
                continue
            if node.id in local:
                node.id = f"{node.id}__{suffix}"
            elif node.id in py.__globals__:
                alias = global_alias(module.__name__, node.id)
                imports[alias] = (module.__name__, node.id, alias)
                node.id = alias
            elif not hasattr(builtins, node.id):
                return None
    lines = tuple(ln for stmt in body for ln in ast.unparse(stmt).split("\n"))
    return KernelBody(tuple(f"{arg.arg}__{suffix}" for arg in a.args), lines,
                      tuple(imports.values()))
