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

``--cases N`` limits the captured cases (the first N of the map in a worker's order);
``--points`` / ``--seeds`` choose the small map.
"""

from __future__ import annotations

import argparse
import ast
import collections
import copy
import hashlib
import importlib.util
import os
import re
import sys
import tempfile
import time

import numba
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import bench_lockstep as bl  # noqa: E402

from wtcontrol.engine.soa import soa_body  # noqa: E402
from wtcontrol.runtime import files  # noqa: E402
from wtcontrol.runtime.jit import OPTIONS, borrow  # noqa: E402

_NJIT = {k: v for k, v in OPTIONS.items() if k != "cache"}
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
                vals = [_num(nd.left)] + [_num(c) for c in nd.comparators]
                if all(v is not None for v in vals) and len(nd.ops) == 1:
                    return ast.Constant(bool(eval(compile(_fix(ast.Expression(
                        ast.Compare(ast.Constant(vals[0]), nd.ops,
                                    [ast.Constant(vals[1])]))), "", "eval"))))
                return nd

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
                vals = [_const(nd.left)] + [_const(c) for c in nd.comparators]
                if all(v is not None for v in vals) and len(nd.ops) == 1:
                    return ast.Constant(bool(eval(compile(_fix(ast.Expression(
                        ast.Compare(ast.Constant(vals[0]), nd.ops,
                                    [ast.Constant(vals[1])]))), "", "eval"))))
                return nd

            def visit_IfExp(self, nd):
                self.generic_visit(nd)
                if isinstance(nd.test, ast.Constant) and isinstance(nd.test.value, bool):
                    return nd.body if nd.test.value else nd.orelse
                return nd

        return T().visit(node)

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
                for nm in set(v1) | set(v2):
                    if v1.get(nm) != v2.get(nm) or nm not in views:
                        if nm in v1 and nm in v2 and v1[nm] == v2[nm]:
                            views[nm] = v1[nm]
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
                                                                st.value.elts)]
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
    body = _Spec(sizes, shared, pvals).run(fdef)
    fdef.body = body or [ast.Pass()]
    fdef.args.args.insert(3, ast.arg("ps"))
    fdef.decorator_list = []
    fdef.name = "rhs_spec"
    spec_text = "\n".join(_head(src)) + "\n\n\n" + ast.unparse(ast.fix_missing_locations(
        fdef)) + "\n"
    key = hashlib.sha1(spec_text.encode()).hexdigest()[:12]
    path = os.path.join(_GEN, f"spec_{key}.py")
    files.write_text_atomic(path, spec_text)
    spec_mod = _load(path)
    soa = soa_body(spec_mod.rhs_spec, rows, K, r0, "n_")
    if soa is None:
        raise _Refused("soa_body refused the specialised text")
    text = "\n".join(_head(src) + [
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


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["rhs"])
    ap.add_argument("--k", type=int, nargs="+", default=[4, 8])
    ap.add_argument("--cases", type=int, default=16)
    ap.add_argument("--points", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--reps", type=int, default=20000)
    ap.add_argument("--rounds", type=int, default=7)
    a = ap.parse_args()
    cs = bl.capture(a.points, a.seeds, a.cases)
    rhs_costs(cs, a.k, a.reps, a.rounds)
