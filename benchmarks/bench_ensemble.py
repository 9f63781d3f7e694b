"""An ensemble right-hand side for several map cases of one system: the generated ``rhs_c``'s
statements for K cases at once, laid out by value (structure of arrays), against the scalar
``rhs_c`` called for each case.

The cases are those of a small robustness map (``bench_goals._map_batches``), each case's
BS23 call captured as ``simulate`` makes it (``bench_lockstep.capture``).  For the cases of
one system (the same generated module), ``rhs_c``'s text is specialised (the constant
loops over the hydro units unrolled, every view of the state, inputs, parameters and work
vector resolved to constant indices, the sizes and the conditions on them folded) and the
parameters split in two: those equal in every case of the group are read from one shared
vector (the Cp surface's form and coefficients, the structural switches), the others per
case.  ``wtcontrol.engine.soa.soa_body`` then writes each statement as a loop over the K
cases, each value a row of K (case ``k``'s value ``j`` at ``t_[j * K + k]``), the loop's
count hidden from the optimiser (``models.farm._opaque``) so that LLVM vectorises the runs
of plain arithmetic across the cases.  A lane that takes the same statements on the same
values gives the same dx bit for bit (checked in every run).

    python benchmarks/bench_ensemble.py rhs [--k 4 8] [--reps 20000] [--rounds 7]
        ns per lane-evaluation of the ensemble kernel against ``rhs_c`` called K times (both
        in a compiled loop; CPU time, the two alternated, medians), the dx bit for bit, and
        the share of packed (ymm) double-precision arithmetic in the ensemble's assembly

    python benchmarks/bench_ensemble.py bs23 [--k 4 8] [--groups 3] [--limit N] [--rounds 5]
        an ensemble BS23 (``ensemble_bs23``, in this script): K lanes, each stepping its own
        case with bs23's arithmetic and control (its own t, step, accept / reject, step
        cap, stiffness test, monitors and dense output, its start by the scalar
        ``rhs_c`` as bs23's), the three stages of all lanes in one call of the ensemble
        kernel, a lane whose case ends given the next case of the group; every case's
        outputs, end state and returns checked equal (np.array_equal) to bs23 alone, and
        CPU per case against bs23 alone on the same captured calls (alternated)

``--cases N`` limits the captured cases (the first N of the map in a worker's order);
``--points`` / ``--seeds`` choose the small map.
"""

from __future__ import annotations

import argparse
import ast
import builtins
import collections
import copy
import hashlib
import importlib.util
import inspect
import os
import re
import sys
import tempfile
import textwrap
import time

import numba
import numpy as np
from numba.core.caching import NullCache

sys.path.insert(0, os.path.dirname(__file__))
import bench_lockstep as bl  # noqa: E402

from wtcontrol.engine.integrators.bs23 import (  # noqa: E402
    BS_A,
    BS_B,
    BS_C,
    BS_E,
    _capped_next,
    _hermite_step_end,
    _rhs_at,
    bs23,
)
from wtcontrol.engine.integrators.common import (  # noqa: E402
    PI_BETA,
    hermite,
    initial_step,
    monitors_start,
    record_start,
)
from wtcontrol.engine.interp import rhs_at  # noqa: E402
from wtcontrol.engine.soa import soa_body  # noqa: E402
from wtcontrol.runtime import files  # noqa: E402
from wtcontrol.runtime.jit import OPTIONS, borrow  # noqa: E402

_NJIT = {k: v for k, v in OPTIONS.items() if k != "cache"}
# the start's step rule and its input interpolation compiled in this process only: cached,
# they would keep an entry per right-hand side handed to them by value (a dispatcher, not
# the first-class function bs23 is typed on), which a later process cannot write back
_initial_step = initial_step
for _k in (initial_step, rhs_at):
    _k._cache = NullCache()
_GEN = tempfile.mkdtemp(prefix="wtcontrol_ensemble_")
_PER = ("x", "u", "p", "w", "dx")


# -- the specialised text of rhs_c ----------------------------------------------------------
class _Refused(Exception):
    pass


class _Spec:
    """``rhs_c``'s statements with constant loops unrolled and views resolved (module
    docstring); ``shared`` the parameter indices read from ``ps``."""

    def __init__(self, sizes: dict[str, int], shared: set[int], pvals):
        self.sizes, self.shared, self.pvals = sizes, shared, pvals
        self.nv = 0
        self.glb: dict = {}
        self.imports: set[str] = set()

    def test(self, node, env, views):
        """A condition with the shared parameters' values put in and folded: the branches
        on the structure (the Cp surface's form, a switch) taken once for the group."""
        node = self.expr(node, env, views)
        sp = self

        class T(ast.NodeTransformer):
            def visit_Subscript(self, nd):
                self.generic_visit(nd)
                if isinstance(nd.value, ast.Name) and nd.value.id == "ps":
                    c = _const(nd.slice)
                    if c is not None:
                        return ast.Constant(float(sp.pvals[c]))
                return nd

            def visit_Compare(self, nd):
                self.generic_visit(nd)
                return _folded_compare(nd, _num)

            def visit_BoolOp(self, nd):
                self.generic_visit(nd)
                stop = isinstance(nd.op, ast.Or)
                rest = []
                for v in nd.values:
                    if isinstance(v, ast.Constant) and isinstance(v.value, bool):
                        if v.value == stop:
                            return ast.Constant(stop)
                        continue
                    rest.append(v)
                if not rest:
                    return ast.Constant(not stop)
                return rest[0] if len(rest) == 1 else ast.BoolOp(nd.op, rest)

        return T().visit(node)

    def run(self, fdef: ast.FunctionDef) -> list[ast.stmt]:
        body = [st for st in fdef.body if not bl_borrow(st)]
        if isinstance(body[-1], ast.Return):
            body = body[:-1]
        return _ssa(self.block(body, {}, {}))

    # expressions
    def expr(self, node, env, views):
        sp = self

        class T(ast.NodeTransformer):
            def visit_Name(self, nd):
                if isinstance(nd.ctx, ast.Load) and nd.id in env:
                    return ast.Constant(env[nd.id])
                if isinstance(nd.ctx, ast.Load) and nd.id in views:
                    if len(views[nd.id]) == 4:  # shared parameters: their own local
                        return ast.Name(views[nd.id][3], ast.Load())
                    raise _Refused(f"view {nd.id} used whole")
                return nd

            def visit_Attribute(self, nd):
                if isinstance(nd.value, ast.Name) and nd.attr == "size":
                    if nd.value.id in views:
                        return ast.Constant(views[nd.value.id][2])
                    if nd.value.id in sp.sizes:
                        return ast.Constant(sp.sizes[nd.value.id])
                self.generic_visit(nd)
                return nd

            def visit_Subscript(self, nd):
                nd.slice = self.visit(nd.slice)
                if isinstance(nd.value, ast.Name) and nd.value.id in views:
                    base, lo = views[nd.value.id][:2]
                    if isinstance(nd.slice, ast.Slice):
                        raise _Refused("slice of a view in an expression")
                    c = _const(nd.slice)
                    if c is None:
                        if base == "ps":
                            return ast.Subscript(ast.Name("ps", ast.Load()),
                                                 _add(lo, nd.slice), nd.ctx)
                        raise _Refused(f"run-time index of {nd.value.id}")
                    return sp.ref(base, lo + c, nd.ctx)
                if isinstance(nd.value, ast.Name) and nd.value.id in _PER:
                    c = _const(nd.slice)
                    if c is None:
                        raise _Refused(f"run-time index of {nd.value.id}")
                    return sp.ref(nd.value.id, c, nd.ctx)
                nd.value = self.visit(nd.value)
                return nd

            def visit_BinOp(self, nd):
                self.generic_visit(nd)
                a, b = _const(nd.left), _const(nd.right)
                if a is not None and b is not None:
                    return ast.Constant(eval(compile(_fix(ast.Expression(
                        ast.BinOp(ast.Constant(a), nd.op, ast.Constant(b)))), "", "eval")))
                return nd

            def visit_Compare(self, nd):
                self.generic_visit(nd)
                return _folded_compare(nd, _const)

            def visit_IfExp(self, nd):
                self.generic_visit(nd)
                if isinstance(nd.test, ast.Constant) and isinstance(nd.test.value, bool):
                    return nd.body if nd.test.value else nd.orelse
                return nd

        return T().visit(node)

    def inline(self, st, views):
        """``st`` with each call of a helper given a per-case parameter view whole written
        out: (the helper's statements, ``st`` with the call its returned expression), or
        (None, st)."""
        sp = self
        pre: list[ast.stmt] = []

        class T(ast.NodeTransformer):
            def visit_Call(self, nd):
                self.generic_visit(nd)
                if not (isinstance(nd.func, ast.Name) and nd.func.id in sp.glb
                        and any(isinstance(a, ast.Name) and a.id in views
                                and len(views[a.id]) == 3 for a in nd.args)):
                    return nd
                return sp.written_out(sp.glb[nd.func.id], nd.args, pre, views)

        st = T().visit(st)
        return (pre, st) if pre else (None, st)

    def written_out(self, helper, args, pre, views):
        py = getattr(helper, "py_func", helper)
        fdef = ast.parse(textwrap.dedent(inspect.getsource(py))).body[0]
        body = list(fdef.body)
        if isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
            body = body[1:]
        if not isinstance(body[-1], ast.Return) or any(
                not isinstance(b, ast.Assign) for b in body[:-1]) or any(
                isinstance(nd, (ast.Return, ast.For, ast.While, ast.If))
                for b in body[:-1] for nd in ast.walk(b)):
            raise _Refused(f"helper {py.__name__} not straight-line")
        self.nv += 1
        sfx = f"__i{self.nv}"
        params = [a.arg for a in fdef.args.args]
        local = {nd.id for b in body for nd in ast.walk(b)
                 if isinstance(nd, ast.Name) and isinstance(nd.ctx, ast.Store)}
        ren = {}
        for nm, a in zip(params, args, strict=True):
            ren[nm] = nm + sfx
            # the argument bound to the parameter's name (a view: an alias of it)
            pre.append(ast.Assign([ast.Name(nm + sfx, ast.Store())], a, lineno=0))
        for nm in local:
            ren[nm] = nm + sfx
        glb = py.__globals__
        sp = self

        class R(ast.NodeTransformer):
            def visit_Name(self, nd):
                if nd.id in ren:
                    return ast.Name(ren[nd.id], nd.ctx)
                if nd.id in glb and not hasattr(builtins, nd.id):
                    alias = f"_i_{py.__module__.replace('.', '_')}_{nd.id}"
                    sp.imports.add(f"from {py.__module__} import {nd.id} as {alias}")
                    sp.glb[alias] = glb[nd.id]
                    return ast.Name(alias, nd.ctx)
                return nd

        body = [R().visit(b) for b in body]
        pre += body[:-1]
        return body[-1].value

    def ref(self, base, i, ctx):
        if base == "p" and i in self.shared:
            base = "ps"
        return ast.Subscript(ast.Name(base, ast.Load()), ast.Constant(i), ctx)

    def view_of(self, value, env, views):
        """(base, lo, size) if ``value`` is a slice of constant bounds of a per-case array
        or a view; None otherwise."""
        if not (isinstance(value, ast.Subscript) and isinstance(value.value, ast.Name)
                and isinstance(value.slice, ast.Slice) and value.slice.step is None):
            return None
        nm = value.value.id
        if nm in views:
            base, off, size = views[nm][:3]
        elif nm in _PER:
            base, off, size = nm, 0, self.sizes[nm]
        else:
            return None
        sl = value.slice
        lo = 0 if sl.lower is None else _const(self.expr(copy.deepcopy(sl.lower), env, views))
        hi = size if sl.upper is None else _const(self.expr(copy.deepcopy(sl.upper), env,
                                                            views))
        if lo is None or hi is None:
            if base == "ps":
                return None  # a run-time slice of shared parameters: an ordinary local
            raise _Refused(f"run-time slice of {nm}")
        if base == "p" and all(i in self.shared for i in range(off + lo, off + hi)):
            base = "ps"
        return base, off + lo, hi - lo

    # statements
    def block(self, stmts, env, views) -> list[ast.stmt]:
        out = []
        stmts = [x for st in stmts for x in _untuple(st)]
        for st in stmts:
            if not isinstance(st, (ast.For, ast.If)):
                pre, st2 = self.inline(st, views)
                if pre is not None:
                    out += self.block(pre + [st2], env, views)
                    continue
            if isinstance(st, ast.For) and isinstance(st.target, ast.Name) \
                    and isinstance(st.iter, ast.Call) and isinstance(st.iter.func, ast.Name) \
                    and st.iter.func.id == "range" and len(st.iter.args) == 1 \
                    and not st.orelse:
                n = _const(self.expr(copy.deepcopy(st.iter.args[0]), env, views))
                if n is None:
                    raise _Refused("a loop of run-time count")
                if any(isinstance(x, (ast.Break, ast.Continue)) for x in ast.walk(st)):
                    raise _Refused("break / continue")
                for i in range(n):
                    out += self.block(copy.deepcopy(st.body), {**env, st.target.id: i},
                                      views)
                continue
            if isinstance(st, ast.Assign) and len(st.targets) == 1 \
                    and isinstance(st.targets[0], ast.Name):
                nm = st.targets[0].id
                if isinstance(st.value, ast.Name) and st.value.id in views:
                    views[nm] = views[st.value.id]  # an alias of a view
                    env.pop(nm, None)
                    continue
                v = self.view_of(st.value, env, views)
                if v is not None:
                    env.pop(nm, None)
                    if v[0] == "ps":
                        self.nv += 1
                        local = f"{nm}_s{self.nv}"
                        v = (*v, local)
                        out.append(ast.Assign([ast.Name(local, ast.Store())], ast.Subscript(
                            ast.Name("ps", ast.Load()), ast.Slice(ast.Constant(v[1]),
                                                                  ast.Constant(v[1] + v[2])),
                            ast.Load()), lineno=0))
                    views[nm] = v
                    continue
                if isinstance(st.value, ast.Subscript) and isinstance(st.value.value,
                                                                      ast.Name) \
                        and st.value.value.id in views \
                        and views[st.value.value.id][0] == "ps" \
                        and isinstance(st.value.slice, ast.Slice):
                    base, lo = views[st.value.value.id][:2]
                    sl = st.value.slice
                    st.value = ast.Subscript(ast.Name("ps", ast.Load()), ast.Slice(
                        _add(lo, self.expr(sl.lower, env, views)),
                        _add(lo, self.expr(sl.upper, env, views))), ast.Load())
                    views.pop(nm, None)
                    env.pop(nm, None)
                    out.append(st)
                    continue
                val = self.expr(st.value, env, views)
                c = _const(val)
                views.pop(nm, None)
                if c is not None and type(c) is int:
                    env[nm] = c
                    continue
                env.pop(nm, None)
                st.value = val
                out.append(st)
                continue
            if isinstance(st, ast.If):
                test = self.test(st.test, env, views)
                if isinstance(test, ast.Constant):
                    out += self.block(st.body if test.value else st.orelse, env, views)
                    continue
                e1, v1 = dict(env), dict(views)
                e2, v2 = dict(env), dict(views)
                st.test = test
                st.body = self.block(st.body, e1, v1) or [ast.Pass()]
                st.orelse = self.block(st.orelse, e2, v2)
                stored = {n.id for b in (st.body, st.orelse) for x in b for n in ast.walk(x)
                          if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)}
                for nm in stored:
                    env.pop(nm, None)
                    views.pop(nm, None)
                for nm in set(e1) ^ set(e2):  # a constant of one branch only
                    env.pop(nm, None)
                # a view made alike in both branches stays known after them
                views.update({nm: v for nm, v in v1.items() if v2.get(nm) == v})
                out.append(st)
                continue
            if isinstance(st, (ast.Assign, ast.AugAssign)):
                for nm in {n.id for n in ast.walk(st) if isinstance(n, ast.Name)
                           and isinstance(n.ctx, ast.Store)}:
                    env.pop(nm, None)
                    views.pop(nm, None)
                st = self.expr(st, env, views)
                out.append(st)
                continue
            if isinstance(st, ast.Pass):
                continue
            raise _Refused(f"statement {type(st).__name__}")
        return out


def _ssa(stmts: list[ast.stmt]) -> list[ast.stmt]:
    """Each top-level assignment of a name assigned before given a name of its own (the
    unrolled loops assign their locals once per unit); the reads after it renamed."""
    ren: dict[str, str] = {}
    seen: set[str] = set()
    n = 0

    class Sub(ast.NodeTransformer):
        def visit_Name(self, nd):
            if nd.id in ren:
                return ast.Name(ren[nd.id], nd.ctx)
            return nd

    out = []
    for st in stmts:
        if isinstance(st, ast.Assign) and all(isinstance(t, ast.Name) for t in st.targets):
            st.value = Sub().visit(st.value)
            for t in st.targets:
                if t.id in seen:
                    n += 1
                    new = f"{t.id}_r{n}"
                    ren[t.id] = new
                    t.id = new
                else:
                    seen.add(t.id)
            out.append(st)
            continue
        st = Sub().visit(st)
        seen |= {x.id for x in ast.walk(st) if isinstance(x, ast.Name)
                 and isinstance(x.ctx, ast.Store)}
        out.append(st)
    return out


def _untuple(st) -> list[ast.stmt]:
    """``a, b = (e1, e2)`` as ``a = e1; b = e2`` where no ``e`` reads a target."""
    if isinstance(st, ast.Assign) and len(st.targets) == 1 \
            and isinstance(st.targets[0], ast.Tuple) and isinstance(st.value, ast.Tuple) \
            and len(st.targets[0].elts) == len(st.value.elts) \
            and all(isinstance(t, ast.Name) for t in st.targets[0].elts):
        names = {t.id for t in st.targets[0].elts}
        if not any(isinstance(n, ast.Name) and n.id in names for v in st.value.elts
                   for n in ast.walk(v)):
            return [ast.Assign([t], v, lineno=0) for t, v in zip(st.targets[0].elts,
                                                                st.value.elts, strict=True)]
    return [st]


def bl_borrow(st) -> bool:
    return isinstance(st, ast.Assign) and isinstance(st.value, (ast.Call, ast.Tuple)) \
        and "borrow" in ast.unparse(st.value)


def _const(node):
    if isinstance(node, ast.Constant) and type(node.value) in (int, bool):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        c = _const(node.operand)
        return None if c is None else -c
    return None


def _fix(node):
    return ast.fix_missing_locations(node)


def _folded_compare(nd, value):
    """A one-operator comparison of two operands that ``value`` turns into numbers, as the
    constant it evaluates to; else the node unchanged."""
    vals = [value(nd.left)] + [value(c) for c in nd.comparators]
    if all(v is not None for v in vals) and len(nd.ops) == 1:
        return ast.Constant(bool(eval(compile(_fix(ast.Expression(
            ast.Compare(ast.Constant(vals[0]), nd.ops, [ast.Constant(vals[1])]))), "", "eval"))))
    return nd


def _num(node):
    if isinstance(node, ast.Constant) and type(node.value) in (int, float, bool):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        c = _num(node.operand)
        return None if c is None else -c
    return None


def _add(lo, node):
    if node is None:
        return None
    c = _const(node)
    if c is not None:
        return ast.Constant(lo + c)
    return ast.BinOp(ast.Constant(lo), ast.Add(), node) if lo else node


def _head(src: str) -> list[str]:
    head = []
    for ln in src.split("\n"):
        if ln.startswith("@"):
            break
        head.append(ln)
    return head


def _rows(layout):
    """The rows of each per-case array in ``t_`` (x, u, p, w, dx, then the locals)."""
    sizes = {"x": layout.nx, "u": len(layout.inputs), "p": layout.np, "w": layout.nw,
             "dx": layout.nx}
    rows, r = {}, 0
    for a in _PER:
        rows[a] = r
        r += sizes[a]
    return sizes, rows, r


def ensemble_module(asm, shared: set[int], pvals, K: int):
    """A module with ``rhs_e(t_, ps)``: ``rhs_c``'s statements for K cases by value (module
    docstring); returns (module, rows, total rows) or raises _Refused."""
    L = asm.layout
    src = L.source()
    lines = src.split("\n")
    start = lines.index("def rhs_c(x, u, p, w, dx):")
    end = lines.index("    return 0", start)
    fdef = ast.parse("\n".join(lines[start:end + 1])).body[0]
    sizes, rows, r0 = _rows(L)
    sp = _Spec(sizes, shared, pvals)
    sp.glb = dict(vars(_load_text(src)))
    body = sp.run(fdef)
    fdef.body = body or [ast.Pass()]
    fdef.args.args.insert(3, ast.arg("ps"))
    fdef.decorator_list = []
    fdef.name = "rhs_spec"
    spec_text = "\n".join(_head(src) + sorted(sp.imports)) + "\n\n\n" + ast.unparse(ast.fix_missing_locations(
        fdef)) + "\n"
    key = hashlib.sha1(spec_text.encode()).hexdigest()[:12]
    path = os.path.join(_GEN, f"spec_{key}.py")
    files.write_text_atomic(path, spec_text)
    spec_mod = _load(path)
    soa = soa_body(spec_mod.rhs_spec, rows, K, r0, "n_")
    if soa is None:
        raise _Refused("soa_body refused the specialised text")
    text = "\n".join(_head(src) + sorted(sp.imports) + [
        "from wtcontrol.models.farm import _opaque as opaque",
        "import numba",
        "from wtcontrol.runtime.jit import borrow",
        "", "",
        f"@numba.njit(**{_NJIT!r})",
        "def rhs_e(t_, ps):",
        "    t_, ps = borrow(t_), borrow(ps)",
        f"    n_ = opaque({K})",
        *soa.lines,
        "    return 0",
        "", "",
        f"@numba.njit(**{_NJIT!r})",
        "def loop_e(t_, ps, reps):",
        "    for _ in range(reps):",
        "        rhs_e(t_, ps)",
        "    return 0",
    ]) + "\n"
    path = os.path.join(_GEN, f"ens_{hashlib.sha1(text.encode()).hexdigest()[:12]}.py")
    files.write_text_atomic(path, text)
    return _load(path), rows, r0 + soa.rows, soa


def _load_text(src: str):
    path = os.path.join(_GEN, f"src_{hashlib.sha1(src.encode()).hexdigest()[:12]}.py")
    files.write_text_atomic(path, "\n".join(_head(src)) + "\n")
    return _load(path)


def _load(path):
    name = os.path.basename(path)[:-3]
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


@numba.njit(**_NJIT)
def _scalar_loop(rhs, X, U, P, W, DX, reps):
    X, U, P, W, DX = borrow(X), borrow(U), borrow(P), borrow(W), borrow(DX)
    for _ in range(reps):
        for k in range(X.shape[0]):
            rhs(X[k], U[k], P[k], W[k], DX[k])
    return 0


def _packed(text: str) -> tuple[int, int]:
    ops = re.findall(r"\bv(add|sub|mul|div|max|min|sqrt|cmp\w*)([ps])d\s+([^\n]*)", text)
    return sum(1 for _, kind, a in ops if kind == "p" and ("ymm" in a or "xmm" in a)), \
        len(ops)


def shared_of(cases) -> set[int]:
    P = np.array([c.args[5] for c in cases])
    return {i for i in range(P.shape[1]) if np.all(P[:, i] == P[0, i])
            and np.all(np.signbit(P[:, i]) == np.signbit(P[0, i]))}


def rhs_costs(cases, ks, reps: int, rounds: int, ngroups: int = 3) -> None:
    for g in sorted(bl.groups(cases), key=len, reverse=True)[:ngroups]:
        asm, rhs = g[0].asm, g[0].rhs
        shared = shared_of(g)
        print(f"{g[0].label.split(' beta0')[0]}: {asm.layout.nx} states, {len(g)} cases, "
              f"{asm.layout.np - len(shared)} of {asm.layout.np} parameters vary; load "
              f"average {os.getloadavg()[0]:.1f}")
        for K in ks:
            sel = [g[i % len(g)] for i in range(K)]
            try:
                mod, rows, nrows, soa = ensemble_module(asm, shared, g[0].args[5], K)
            except _Refused as e:
                print(f"  K = {K}: refused ({e})")
                continue
            X = np.array([c.args[2] for c in sel])
            U = np.array([c.args[4][:, 0] for c in sel])
            P = np.array([c.args[5] for c in sel])
            W = np.zeros((K, asm.layout.nw))
            ref = np.empty_like(X)
            for k in range(K):
                rhs(X[k], U[k], P[k], W[k].copy(), ref[k])
            t_ = np.zeros(nrows * K)
            for a, A in (("x", X), ("u", U), ("p", P)):
                t_[rows[a] * K:(rows[a] + A.shape[1]) * K] = A.T.ravel()
            ps = P[0].copy()
            mod.rhs_e(t_, ps)
            got = t_[rows["dx"] * K:(rows["dx"] + X.shape[1]) * K].reshape(-1, K).T
            same = np.array_equal(got, ref)
            W2 = W.copy()
            DX = np.empty_like(X)
            _scalar_loop(rhs, X, U, P, W2, DX, 1)
            mod.loop_e(t_, ps, 1)
            ts = collections.defaultdict(list)
            for _ in range(rounds):
                c0 = time.process_time()
                _scalar_loop(rhs, X, U, P, W2, DX, reps)
                ts["scalar"].append((time.process_time() - c0) / (reps * K) * 1e9)
                c0 = time.process_time()
                mod.loop_e(t_, ps, reps)
                ts["ens"].append((time.process_time() - c0) / (reps * K) * 1e9)
            s, e = np.median(ts["scalar"]), np.median(ts["ens"])
            ratio = np.median(np.array(ts["scalar"]) / np.array(ts["ens"]))
            text = "".join(mod.rhs_e.inspect_asm().values())
            packed, total = _packed(text)
            nloop = sum(1 for ln in soa.lines if ln.strip().startswith("for k_"))
            nvec = sum(1 for ln in soa.lines if ln.strip().startswith("for k_")
                       and ln.endswith("# vec"))
            print(f"  K = {K}: rhs_c x K {s:.0f} ns, ensemble {e:.0f} ns a lane-evaluation "
                  f"(medians of {rounds}), {ratio:.2f}x per round; dx bit for bit: {same}; "
                  f"{nvec} of {nloop} loops plain arithmetic; {packed} packed of {total} "
                  f"double-precision instructions")


# -- the ensemble BS23: K lanes, each its own case, step, accept/reject and outputs ------------
@numba.njit(**_NJIT)
def _lane_start(rhs, c, k, K, t0, t1, X0, tu, U, P, W, t_eval, rtol, atol, max_step,
                mon_kind, mon_idx, mon_thr, X_out, x, k0, g_old, gx, gk0, gk1, gxs, ul,
                t_, rp, LI, LF):
    # bs23._bs23_impl's start for case c in lane k (the scalar rhs_c, the same calls)
    n = gx.size
    for i in range(n):
        gx[i] = X0[c, i]
    lo = _rhs_at(0, rhs, t0, gx, tu, U[c], P[c], W[c], ul[k], gk0)
    h = _initial_step(rhs, t0, t1, gx, gk0, tu, U[c], P[c], W[c], ul[k], gxs, gk1,
                     rtol, atol, max_step[c], 2)
    g = monitors_start(t0, gx, tu, U[c], ul[k], mon_kind, mon_idx, mon_thr[c])
    for m in range(g.size):
        g_old[k, m] = g[m]
    k_out = record_start(t0, gx, t_eval, X_out[c])
    for i in range(n):
        x[i * K + k] = gx[i]
        k0[i * K + k] = gk0[i]
    for i in range(P.shape[1]):
        t_[(rp + i) * K + k] = P[c, i]
    # LI rows: case, lo, k_in, n_stiff, n_nonstiff, nfev, naccept, nreject, k_out,
    # rejected, top; LF rows: t, h, err_old, min_step, t_new, hh
    LI[0, k], LI[1, k], LI[2, k], LI[3, k], LI[4, k] = c, lo, 0, 0, 0
    LI[5, k], LI[6, k], LI[7, k], LI[8, k], LI[9, k], LI[10, k] = 2, 0, 0, k_out, 0, 1
    LF[0, k], LF[1, k], LF[2, k] = t0, h, 1e-4


@numba.njit(inline="always", **_NJIT)
def _inputs_into(lo, t, tu, U, t_, row, K, k):
    # bs23._rhs_at's interpolation, the inputs written into lane k's rows of t_
    n = tu.size
    if t <= tu[0]:
        lo = 0
        for i in range(U.shape[0]):
            t_[(row + i) * K + k] = U[i, 0]
    elif t >= tu[n - 1]:
        for i in range(U.shape[0]):
            t_[(row + i) * K + k] = U[i, n - 1]
    else:
        if lo > n - 2:
            lo = n - 2
        while lo > 0 and tu[lo] > t:
            lo -= 1
        while tu[lo + 1] <= t:
            lo += 1
        hi = lo + 1
        a = (t - tu[lo]) / (tu[hi] - tu[lo])
        for i in range(U.shape[0]):
            t_[(row + i) * K + k] = U[i, lo] + a * (U[i, hi] - U[i, lo])
    return lo


@numba.njit(**_NJIT)
def ensemble_bs23(rhs, rhs_e, t_, ps, rx, ru, rp, rdx, K, t0, t1, X0, tu, U, P, W, t_eval,
                  rtol, atol, max_step, stiff_step, mon_kind, mon_idx, mon_thr, mon_dir,
                  X_out, x_end, x_event, ret):
    """The M cases (X0, U, P, W, max_step, stiff_step, mon_thr, X_out, x_end, x_event, ret
    indexed by case first) by BS23 in K lanes: each lane steps its own case with
    bs23._bs23_steps' arithmetic and control, the three stages of all lanes evaluated by
    one call of ``rhs_e`` (lane k's values at t_[row * K + k]); a lane whose case ends
    takes the next.  ret[c] = bs23's eight returns.  The lanes' states by value as the
    rows of t_ (state i of lane k at i * K + k): the stages and the error norm one loop
    over the lanes for each state, each lane's sum in the state order of bs23."""
    M, n = X0.shape
    nu = U.shape[1]
    N = n * K
    x, xs, xn = np.empty(N), np.empty(N), np.empty(N)
    k0, k1, k2, k3 = np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    gx, gxn, gk0, gk3, gk1, gxs = (np.empty(n), np.empty(n), np.empty(n), np.empty(n),
                                   np.empty(n), np.empty(n))
    ul = np.empty((K, nu))
    g_old = np.empty((K, max(mon_kind.size, 1)))
    LI = np.zeros((11, K), np.int64)
    LF = np.zeros((6, K))
    errs = np.empty(K)
    act = np.zeros(K, np.bool_)
    hv, q = np.empty(N), np.empty(N)
    # the lanes' loop in a call of its own, on borrowed views (as bs23._bs23_steps)
    return _ens_steps(rhs, rhs_e, t_, ps, rx, ru, rp, rdx, K, t0, t1, X0, tu, U, P, W,
                      t_eval, rtol, atol, max_step, stiff_step, mon_kind, mon_idx, mon_thr,
                      mon_dir, X_out, x_end, x_event, ret, x, xs, xn, k0, k1, k2, k3, gx,
                      gxn, gk0, gk3, gk1, gxs, ul, g_old, LI, LF, errs, act, hv, q)


@numba.njit(**_NJIT)
def _ens_steps(rhs, rhs_e, t_, ps, rx, ru, rp, rdx, K, t0, t1, X0, tu, U, P, W, t_eval,
               rtol, atol, max_step, stiff_step, mon_kind, mon_idx, mon_thr, mon_dir,
               X_out, x_end, x_event, ret, x, xs, xn, k0, k1, k2, k3, gx, gxn, gk0, gk3,
               gk1, gxs, ul, g_old, LI, LF, errs, act, hv, q):
    t_, ps, X0, tu, U, P, W = (borrow(t_), borrow(ps), borrow(X0), borrow(tu), borrow(U),
                               borrow(P), borrow(W))
    t_eval, max_step, stiff_step = borrow(t_eval), borrow(max_step), borrow(stiff_step)
    mon_kind, mon_idx, mon_thr, mon_dir = (borrow(mon_kind), borrow(mon_idx),
                                           borrow(mon_thr), borrow(mon_dir))
    X_out, x_end, x_event, ret = borrow(X_out), borrow(x_end), borrow(x_event), borrow(ret)
    x, xs, xn, k0, k1, k2, k3 = (borrow(x), borrow(xs), borrow(xn), borrow(k0), borrow(k1),
                                 borrow(k2), borrow(k3))
    gx, gxn, gk0, gk3, gk1, gxs = (borrow(gx), borrow(gxn), borrow(gk0), borrow(gk3),
                                   borrow(gk1), borrow(gxs))
    ul, g_old, LI, LF, errs, act = (borrow(ul), borrow(g_old), borrow(LI), borrow(LF),
                                    borrow(errs), borrow(act))
    hv, q = borrow(hv), borrow(q)
    M, n = X0.shape
    N = n * K
    hh_ = LF[5]
    nxt = 0
    ntu = tu.size
    n_act = 0
    for k in range(K):
        if nxt < M:
            _lane_start(rhs, nxt, k, K, t0, t1, X0, tu, U, P, W, t_eval, rtol, atol,
                        max_step, mon_kind, mon_idx, mon_thr, X_out, x, k0, g_old, gx, gk0,
                        gk1, gxs, ul, t_, rp, LI, LF)
            act[k] = True
            nxt += 1
            n_act += 1
    while n_act > 0:
        # each lane to the start of its next attempt (a case ended: the next case in)
        for k in range(K):
            while act[k]:
                c = LI[0, k]
                t = LF[0, k]
                h = LF[1, k]
                status = 9
                if LI[10, k] == 1:  # the top of the step loop
                    if not t < t1:
                        status = 0
                    else:
                        min_step = 10.0 * (np.nextafter(t, np.inf) - t)
                        h = min(h, max_step[c])
                        if h < min_step:
                            h = min_step
                        k_in = LI[2, k]
                        while k_in < ntu and tu[k_in] <= t + min_step:
                            k_in += 1
                        LI[2, k] = k_in
                        LI[9, k] = 0
                        LI[10, k] = 0
                        LF[3, k] = min_step
                        LF[1, k] = h
                if status == 9 and not h >= LF[3, k]:
                    status = -1
                if status != 9:
                    for i in range(n):
                        x_end[c, i] = x[i * K + k]
                    ret[c, 0], ret[c, 1], ret[c, 2], ret[c, 3] = status, LI[8, k], t, -1
                    ret[c, 4], ret[c, 5], ret[c, 6], ret[c, 7] = t, LI[5, k], LI[6, k], \
                        LI[7, k]
                    hh_[k] = 0.0
                    if nxt < M:
                        _lane_start(rhs, nxt, k, K, t0, t1, X0, tu, U, P, W, t_eval, rtol,
                                    atol, max_step, mon_kind, mon_idx, mon_thr, X_out, x,
                                    k0, g_old, gx, gk0, gk1, gxs, ul, t_, rp, LI, LF)
                        nxt += 1
                    else:
                        act[k] = False
                        n_act -= 1
                    continue
                t_new = t + h
                if t_new > t1:
                    t_new = t1
                k_in = LI[2, k]
                if k_in < ntu and tu[k_in] < t1:
                    d = tu[k_in] - t
                    if t_new >= tu[k_in] - 1e-9 * h:
                        t_new = tu[k_in]
                    else:
                        t_new = t + d / np.ceil(d / h)
                LF[4, k] = t_new
                hh_[k] = t_new - t
                break
        if n_act == 0:
            break
        # each value's lane step, then the stages as flat loops (an idle lane's step is
        # 0: its values stay finite)
        for i in range(n):
            for k in range(K):
                hv[i * K + k] = hh_[k]
        for j in range(N):
            t_[rx * K + j] = x[j] + hv[j] * (BS_A[1, 0] * k0[j])
        for k in range(K):
            if act[k]:
                LI[1, k] = _inputs_into(LI[1, k], LF[0, k] + BS_C[1] * hh_[k], tu,
                                        U[LI[0, k]], t_, ru, K, k)
        rhs_e(t_, ps)
        for j in range(N):
            k1[j] = t_[rdx * K + j]
        for j in range(N):
            v = x[j] + hv[j] * (BS_A[2, 0] * k0[j] + BS_A[2, 1] * k1[j])
            xs[j] = v
            t_[rx * K + j] = v
        for k in range(K):
            if act[k]:
                LI[1, k] = _inputs_into(LI[1, k], LF[0, k] + BS_C[2] * hh_[k], tu,
                                        U[LI[0, k]], t_, ru, K, k)
        rhs_e(t_, ps)
        for j in range(N):
            k2[j] = t_[rdx * K + j]
        for j in range(N):
            v = x[j] + hv[j] * (BS_B[0] * k0[j] + BS_B[1] * k1[j] + BS_B[2] * k2[j])
            xn[j] = v
            t_[rx * K + j] = v
        for k in range(K):
            if act[k]:
                LI[1, k] = _inputs_into(LI[1, k], LF[4, k], tu, U[LI[0, k]], t_, ru, K, k)
        rhs_e(t_, ps)
        for j in range(N):
            k3[j] = t_[rdx * K + j]
        # the error norms: each lane's scaled errors squared and summed in state order
        for j in range(N):
            e = BS_E[0] * k0[j] + BS_E[1] * k1[j] + BS_E[2] * k2[j] + BS_E[3] * k3[j]
            sc = atol + max(abs(x[j]), abs(xn[j])) * rtol
            q[j] = hv[j] * e / sc
        for k in range(K):
            errs[k] = 0.0
        for i in range(n):
            for k in range(K):
                errs[k] += q[i * K + k] ** 2
        # each lane's control, dense output, monitors and stiffness test
        for k in range(K):
            if not act[k]:
                continue
            c = LI[0, k]
            t, hh, t_new = LF[0, k], hh_[k], LF[4, k]
            LI[5, k] += 3
            err = np.sqrt(errs[k] / n)
            rejected = LI[9, k] == 1
            if not np.isfinite(err):
                LI[7, k] += 1
                LI[9, k] = 1
                LF[1, k] = 0.2 * hh
                continue
            if not err < 1.0:
                LI[7, k] += 1
                LI[9, k] = 1
                LF[1, k] = hh * max(0.2, 0.9 * err ** (-1.0 / 3.0))
                continue
            err_old = LF[2, k]
            if not rejected and _capped_next(err, hh, max_step[c]):
                err_old = max(err, 1e-4)
                h = max_step[c]
            else:
                if err == 0.0:
                    factor = 10.0
                else:
                    factor = (0.9 * err ** (-1.0 / 3.0 + 0.75 * PI_BETA)
                              * err_old ** PI_BETA)
                    factor = min(10.0, max(0.2, factor))
                if rejected:
                    factor = min(1.0, factor)
                err_old = max(err, 1e-4)
                h = hh * factor
            LF[1, k], LF[2, k] = h, err_old
            LI[6, k] += 1
            for i in range(n):
                j = i * K + k
                gx[i] = x[j]
                gxn[i] = xn[j]
                gk0[i] = k0[j]
                gk3[i] = k3[j]
            ev, th_ev, t_stop, k_out = _hermite_step_end(
                t, hh, t_new, gx, gxn, gk0, gk3, tu, U[c], ul[k], mon_kind, mon_idx,
                mon_thr[c], mon_dir, g_old[k], t_eval, LI[8, k], X_out[c])
            LI[8, k] = k_out
            done = -9
            t_end = t_new
            if ev >= 0:
                for i in range(n):
                    x_event[c, i] = hermite(i, th_ev, hh, gx, gxn, gk0, gk3)
                    x_end[c, i] = x_event[c, i]
                done, t_end = 1, t_stop
            else:
                hlam = 0.0
                if hh < stiff_step[c]:
                    num = 0.0
                    den = 0.0
                    for i in range(n):
                        j = i * K + k
                        num += (k3[j] - k2[j]) ** 2
                        den += (xn[j] - xs[j]) ** 2
                    hlam = hh * np.sqrt(num / den) if den > 0.0 else 0.0
                if hlam > 2.4:
                    LI[4, k] = 0
                    LI[3, k] += 1
                    if LI[3, k] == 15:
                        for i in range(n):
                            x_end[c, i] = gxn[i]
                        done = 2
                else:
                    LI[4, k] += 1
                    if LI[4, k] == 6:
                        LI[3, k] = 0
            if done != -9:
                ret[c, 0], ret[c, 1], ret[c, 2], ret[c, 3] = done, k_out, t_end, ev
                ret[c, 4], ret[c, 5], ret[c, 6], ret[c, 7] = t_end, LI[5, k], LI[6, k], \
                    LI[7, k]
                hh_[k] = 0.0
                if nxt < M:
                    _lane_start(rhs, nxt, k, K, t0, t1, X0, tu, U, P, W, t_eval, rtol,
                                atol, max_step, mon_kind, mon_idx, mon_thr, X_out, x, k0,
                                g_old, gx, gk0, gk1, gxs, ul, t_, rp, LI, LF)
                    nxt += 1
                else:
                    act[k] = False
                    n_act -= 1
                continue
            for i in range(n):
                j = i * K + k
                x[j] = gxn[i]
                k0[j] = gk3[i]
            LF[0, k] = t_new
            LI[10, k] = 1
    return 0


def _group_arrays(g):
    a0 = g[0].args
    for c in g:
        for i in (12, 13, 15):
            if not np.array_equal(c.args[i], a0[i]):
                raise _Refused("the cases' monitors differ")
    st = lambda i: np.ascontiguousarray(np.array([c.args[i] for c in g]))  # noqa: E731
    return dict(X0=st(2), U=st(4), P=st(5), W=st(6), max_step=np.array(
        [c.args[10] for c in g], float), stiff_step=np.array([c.args[11] for c in g], float),
        mon_thr=st(14).reshape(len(g), -1))


def run_ensemble(g, K, mod, rows, nrows, ps):
    """The group's cases by :func:`ensemble_bs23` in K lanes: (X_out, x_end, x_event, ret)
    per case."""
    a0 = g[0].args
    A = _group_arrays(g)
    M = len(g)
    X_out = np.zeros((M,) + a0[16].shape)
    x_end, x_event = np.zeros((M, a0[2].size)), np.zeros((M, a0[2].size))
    ret = np.zeros((M, 8))
    t_ = np.zeros(nrows * K)
    ensemble_bs23(g[0].rhs, mod.rhs_e, t_, ps, rows["x"], rows["u"], rows["p"], rows["dx"],
                  K, a0[0],
                  a0[1], A["X0"], a0[3], A["U"], A["P"], A["W"].copy(), a0[7], a0[8], a0[9],
                  A["max_step"], A["stiff_step"], a0[12], a0[13], A["mon_thr"], a0[15],
                  X_out, x_end, x_event, ret)
    return X_out, x_end, x_event, ret


def run_solo(g):
    out = []
    for c in g:
        a = [x.copy() if isinstance(x, np.ndarray) else x for x in c.args]
        r = bs23(c.rhs, *a)
        out.append((a[16], a[17], a[18], np.array(r, float)))
    return out


def same_as_solo(g, ens, solo) -> bool:
    X_out, x_end, x_event, ret = ens
    ok = True
    for i, (xo, xe, xv, r) in enumerate(solo):
        k = int(r[1])
        ok &= np.array_equal(X_out[i][:, :k], xo[:, :k]) and np.array_equal(ret[i], r) \
            and np.array_equal(x_end[i], xe)
        if r[0] == 1:
            ok &= np.array_equal(x_event[i], xv)
    return bool(ok)


def bs23_costs(cases, ks, rounds: int, ngroups: int = 3, limit: int = 0) -> None:
    total = collections.defaultdict(float)
    ncases = 0
    for g in sorted(bl.groups(cases), key=len, reverse=True)[:ngroups]:
        if limit:
            g = g[:limit]
        asm = g[0].asm
        shared = shared_of(g)
        print(f"{g[0].label.split(' beta0')[0]}: {len(g)} cases; load average "
              f"{os.getloadavg()[0]:.1f}")
        solo = run_solo(g)
        steps = sum(r[6] + r[7] for *_, r in solo)
        runs = {"solo": lambda g=g: run_solo(g)}
        for K in ks:
            mod, rows, nrows, _ = ensemble_module(asm, shared, g[0].args[5], K)
            ps = g[0].args[5].copy()
            ens = run_ensemble(g, K, mod, rows, nrows, ps)
            print(f"  K = {K}: every case's outputs, end state and returns as alone, bit "
                  f"for bit: {same_as_solo(g, ens, solo)}")
            runs[f"K = {K}"] = (lambda g=g, K=K, mod=mod, rows=rows, nrows=nrows, ps=ps:
                                run_ensemble(g, K, mod, rows, nrows, ps))
        ts = collections.defaultdict(list)
        for _ in range(rounds):
            for name, f in runs.items():
                c0 = time.process_time()
                f()
                ts[name].append((time.process_time() - c0) / len(g))
        base = np.array(ts["solo"])
        ncases += len(g)
        for name, v in ts.items():
            total[name] += float(np.median(v)) * len(g)
            v = np.array(v)
            print(f"  {name}: {np.median(v) * 1e3:.3f} ms a case (min {v.min() * 1e3:.3f}), "
                  f"{np.median(v / base):.3f}x alone per round; "
                  f"{np.median(v) / steps * len(g) * 1e6:.3f} us a step")
    print(f"these {ncases} cases: " + "; ".join(
        f"{name} {t / ncases * 1e3:.3f} ms a case ({t / total['solo']:.3f}x)"
        for name, t in total.items()))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["rhs", "bs23"])
    ap.add_argument("--groups", type=int, default=3)
    ap.add_argument("--limit", type=int, default=0)
    ap.add_argument("--k", type=int, nargs="+", default=[4, 8])
    ap.add_argument("--cases", type=int, default=16)
    ap.add_argument("--points", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--reps", type=int, default=20000)
    ap.add_argument("--rounds", type=int, default=7)
    a = ap.parse_args()
    cs = bl.capture(a.points, a.seeds, a.cases)
    if a.what == "rhs":
        rhs_costs(cs, a.k, a.reps, a.rounds, a.groups)
    else:
        bs23_costs(cs, a.k, a.rounds, a.groups, a.limit)
