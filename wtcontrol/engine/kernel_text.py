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
imports; its early returns become the branches of its ``if``; the helpers it calls that
numba would inline (``inline="always"``) are written out as well.  A kernel whose statements
cannot be taken that way -- no source, a ``return`` in a loop, a nested function or
comprehension, a closure, a name neither local, global nor builtin -- gives None: the
caller then calls it as an inlined function.
"""

from __future__ import annotations

import ast
import builtins
import inspect
import re
import sys
import textwrap
from dataclasses import dataclass

__all__ = ["KernelBody", "kernel_body", "global_alias", "bound_lines"]

#: statements and expressions a kernel's text may not contain (each would change meaning
#: when written into another function: a nested scope binds names of its own)
_REFUSED = (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef,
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

    A ``return`` is allowed where the statements after it can be put in the other branch
    of its ``if`` (the same statements run on every path: the kernels' early returns); a
    call of a helper that numba inlines (``inline="always"``, such as the rotor's c_p) in
    a statement of its own, ``v = helper(...)`` or ``helper(...)``, is written out as the
    helper's statements too, its result assigned to ``v``.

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
    taken = _statements(fn, suffix, None, 0)
    if taken is None:
        return None
    args, body, imports = taken
    used = {n.id for stmt in body for n in ast.walk(stmt) if isinstance(n, ast.Name)}
    lines = tuple(ln for stmt in body
                  for ln in ast.unparse(ast.fix_missing_locations(stmt)).split("\n"))
    return KernelBody(args, lines, tuple(v for k, v in imports.items() if k in used))


#: how deep helpers inlined by numba are written out within one another (chosen: a block
#: kernel, a helper and its helper; deeper ones stay numba's inlined calls)
_DEPTH = 3


def _statements(fn, suffix: str, target: ast.expr | None, depth: int):
    """(renamed arguments, statements, imports) of ``fn``; each return assigns its value to
    ``target`` (None: discarded); None if they cannot be taken."""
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
    if not body or (target is not None and not _always_returns(body)):
        return None
    local = set(code.co_varnames)
    imports: dict[str, tuple[str, str, str]] = {}
    inlined: dict[str, object] = {}  # alias -> a helper numba inlines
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
                obj = py.__globals__[node.id]
                if getattr(obj, "targetoptions", {}).get("inline") == "always":
                    inlined[alias] = obj
                node.id = alias
            elif not hasattr(builtins, node.id):
                return None
    body = _tail(body, target)
    if body is None:
        return None
    if depth < _DEPTH and inlined:
        body = _expand(body, inlined, imports, suffix, depth, [0])
    return tuple(f"{arg.arg}__{suffix}" for arg in a.args), body, imports


def _always_returns(stmts) -> bool:
    """Whether every path through ``stmts`` ends at a return."""
    for st in stmts:
        if isinstance(st, ast.Return):
            return True
        if isinstance(st, ast.If) and _always_returns(st.body) and _always_returns(st.orelse):
            return True
    return False


def _returned(st: ast.Return, target) -> list[ast.stmt]:
    if target is not None:
        return [ast.Assign(targets=[target], value=st.value or ast.Constant(None))]
    if st.value is None or isinstance(st.value, ast.Constant):
        return []
    return [ast.Expr(st.value)]


def _tail(stmts, target):
    """``stmts`` with each return made an assignment to ``target`` and the statements after
    an ``if`` one of whose branches returns moved into its other branch; None if a return
    is inside a loop or follows an ``if`` whose neither branch always returns."""
    out: list[ast.stmt] = []
    for i, st in enumerate(stmts):
        if isinstance(st, ast.Return):
            return out + _returned(st, target)
        if not any(isinstance(n, ast.Return) for n in ast.walk(st)):
            out.append(st)
            continue
        if not isinstance(st, ast.If):
            return None
        rest = list(stmts[i + 1:])
        if not rest:
            body, orelse = _tail(st.body, target), _tail(st.orelse, target)
        elif _always_returns(st.body):
            body, orelse = _tail(st.body, target), _tail(st.orelse + rest, target)
        elif _always_returns(st.orelse):
            body, orelse = _tail(st.body + rest, target), _tail(st.orelse, target)
        else:
            return None
        if body is None or orelse is None:
            return None
        return out + [ast.If(test=st.test, body=body or [ast.Pass()], orelse=orelse)]
    return out


def _expand(stmts, inlined, imports, suffix, depth, count):
    """``stmts`` with each statement ``v = helper(...)`` or ``helper(...)`` of a helper in
    ``inlined`` written out as the helper's statements (its arguments bound first, in
    order); the statements within ``if``, ``for`` and ``while`` too."""
    out: list[ast.stmt] = []
    for st in stmts:
        for field in ("body", "orelse"):
            if isinstance(st, (ast.If, ast.For, ast.While)):
                setattr(st, field, _expand(getattr(st, field), inlined, imports, suffix,
                                           depth, count) or getattr(st, field))
        call, target = None, None
        if isinstance(st, ast.Assign) and len(st.targets) == 1 \
                and isinstance(st.targets[0], ast.Name) and isinstance(st.value, ast.Call):
            call, target = st.value, st.targets[0]
        elif isinstance(st, ast.Expr) and isinstance(st.value, ast.Call):
            call = st.value
        helper = None
        if call is not None and isinstance(call.func, ast.Name) and not call.keywords:
            helper = inlined.get(call.func.id)
        taken = None
        if helper is not None:
            taken = _statements(helper, f"{suffix}i{count[0]}", target, depth + 1)
            count[0] += 1
        if taken is None or len(taken[0]) != len(call.args):
            out.append(st)
            continue
        args, body, more = taken
        imports.update(more)
        out += [ast.Assign(targets=[ast.Name(arg, ast.Store())], value=val)
                for arg, val in zip(args, call.args, strict=True)]
        out += body
    return out


#: an argument the caller binds to a view of constant bounds, ``name[lo:hi]``
_VIEW = re.compile(r"^([A-Za-z_]\w*)\[(\d+):(\d+)\]$")


def bound_lines(body: KernelBody, values) -> list[str]:
    """``body``'s statements with its arguments bound to ``values`` (source expressions).

    An argument bound to a view of constant bounds, ``v[lo:hi]``, and never assigned to
    in the statements is read and written through ``v`` itself: each of its elements at a
    constant index ``a[c]`` becomes ``v[lo + c]`` (a negative ``c``: ``v[hi + c]``) and its
    ``a.size`` the constant ``hi - lo``; the view is bound (``a = v[lo:hi]``) only if the
    statements use it otherwise (a sub-view, a variable index, an argument of a helper).
    The same elements read and written in the same order, so the same results bit for bit;
    numba has fewer views to lower and LLVM fewer to fold away.

    Parameters
    ----------
    body : KernelBody
        A kernel's statements (:func:`kernel_body`).
    values : sequence of str
        The source expression of each argument, in order.

    Returns
    -------
    list of str
        The binding statements and the kernel's statements, unindented.
    """
    tree = ast.parse("\n".join(body.lines))
    stored = {n.id for n in ast.walk(tree)
              if isinstance(n, ast.Name) and not isinstance(n.ctx, ast.Load)}
    views = {}
    for arg, val in zip(body.args, values, strict=True):
        m = _VIEW.match(val)
        if m and arg not in stored:
            views[arg] = (m[1], int(m[2]), int(m[3]))
    if views:
        tree = _Fold(views).visit(tree)
        used = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    lines = [f"{a} = {v}" for a, v in zip(body.args, values, strict=True)
             if a not in views or a in used]
    if not views:
        return lines + list(body.lines)
    return lines + [ln for stmt in tree.body
                    for ln in ast.unparse(ast.fix_missing_locations(stmt)).split("\n")]


class _Fold(ast.NodeTransformer):
    """Constant-index elements and sizes of views read through the viewed array."""

    def __init__(self, views):
        self.views = views

    @staticmethod
    def _index(node):
        if isinstance(node, ast.Constant) and type(node.value) is int:
            return node.value
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub) \
                and isinstance(node.operand, ast.Constant) and type(node.operand.value) is int:
            return -node.operand.value
        return None

    def visit_Subscript(self, node):
        self.generic_visit(node)
        if isinstance(node.value, ast.Name) and node.value.id in self.views:
            base, lo, hi = self.views[node.value.id]
            c = self._index(node.slice)
            if c is not None:
                i = lo + c if c >= 0 else hi + c
                if lo <= i < hi:
                    return ast.copy_location(
                        ast.Subscript(ast.Name(base, ast.Load()), ast.Constant(i), node.ctx),
                        node)
        return node

    def visit_Attribute(self, node):
        self.generic_visit(node)
        if isinstance(node.value, ast.Name) and node.value.id in self.views \
                and node.attr == "size" and isinstance(node.ctx, ast.Load):
            _, lo, hi = self.views[node.value.id]
            return ast.copy_location(ast.Constant(hi - lo), node)
        return node
