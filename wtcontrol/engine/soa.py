"""A generated kernel's statements for ``n`` like blocks at once, laid out by value (structure
of arrays).

The individual farm (:mod:`wtcontrol.models.farm`) runs one turbine's generated ``outputs``
and ``updates`` (:meth:`wtcontrol.engine.layout.Layout.source`) for each of its ``n``
turbines.  Called turbine after turbine, every turbine's arithmetic is one chain of scalar
operations (the tip-speed ratio's division, its reciprocal, c_p's ``exp``, the torque's
division).  :func:`soa_body` writes the same statements for all ``n`` turbines at once: each
value of a turbine's state, inputs and work vector, and each local that lives across
statements, is a row of ``n`` values (turbine ``k`` at ``t_[row * n + k]``), and each run of
consecutive statements becomes one loop over the turbines, which the compiler vectorises
across them where the run is plain arithmetic (divisions, square roots, comparisons: one
instruction for several turbines); a run that calls ``exp`` or a helper that does stays a
scalar loop.  Statements that read only the parameters (shared by all turbines) run once,
before the loops; an ``if`` on parameters only (the c_p surface's form, a leak's switch)
stays one ``if`` around its branches' loops.

Every turbine runs the same statements on the same values in the same order as the
turbine-by-turbine code (the turbines share nothing but the parameters, which no statement
writes), and element-wise IEEE operations give the same value in a vector lane as in a
scalar register (no reassociation, no contraction into fused multiply-adds): the same
results bit for bit.  Statements the rewrite does not know (a slice of the state of run-time
bounds, an array passed whole to a helper, a name assigned twice outside the per-turbine
statements) give None: the caller keeps the turbine-by-turbine loop.
"""

from __future__ import annotations

import ast
import builtins
import copy
import inspect
import textwrap
from dataclasses import dataclass

from ..core.errors import WtcontrolError

__all__ = ["SoaBody", "soa_body"]

#: the loop variable and the rows' array in the written statements
K, T = "k_", "t_"
#: calls a vectorised run may hold: IEEE operations the compiler has as vector instructions
_VEC_BUILTINS = {"min", "max", "abs", "float"}
_VEC_MATH = {"sqrt", "fabs"}


@dataclass(frozen=True)
class SoaBody:
    """The statements of one kernel for ``n`` blocks at once.

    Parameters
    ----------
    lines : tuple of str
        The statements, indented for a function's body (four spaces).
    rows : int
        The rows of locals it keeps in ``t_`` from its ``row0`` on.
    imports : tuple of str
        The module globals it reads (import them from the kernel's module by these names).
    """

    lines: tuple[str, ...]
    rows: int
    imports: tuple[str, ...]


class _Refused(WtcontrolError):
    """A statement the rewrite does not know (internal: :func:`soa_body` gives None)."""


def _names(node) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


def _stored(node) -> set[str]:
    return {n.id for n in ast.walk(node)
            if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)}


def _const_int(node):
    if isinstance(node, ast.Constant) and type(node.value) is int:
        return node.value
    return None


def soa_body(fn, arrays: dict[str, int], n: int, row0: int,
             count: str | None = None) -> SoaBody | None:
    """The statements of kernel ``fn`` for ``n`` blocks at once, on rows of ``t_``.

    ``fn`` is a generated module's ``outputs`` or ``updates``; its per-block arrays become
    rows of ``t_`` (the module docstring).

    Parameters
    ----------
    fn : callable
        The kernel (a numba dispatcher or its Python function) whose arguments are arrays.
    arrays : dict of str to int
        The arguments indexed per block (the state, inputs, work vector, derivative) and the
        row of ``t_`` where each one's value 0 is; the other arguments (the parameters) are
        shared by all blocks and read as they are.
    n : int
        The number of blocks (the rows' length).
    row0 : int
        The first row free for the locals that live across loops.
    count : str, optional
        The loops' count as the written statements name it (a name the caller binds to
        ``n``; default the literal ``n``).

    Returns
    -------
    SoaBody or None
        None if the statements are not of the form the rewrite knows (module docstring).
    """
    py = getattr(fn, "py_func", fn)
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(py)))
    except (OSError, TypeError, SyntaxError):
        return None
    try:
        return _Rewrite(py, tree, arrays, n, row0, count or str(n)).run()
    except _Refused:
        return None


class _Rewrite:
    def __init__(self, py, tree, arrays, n, row0, count):
        if len(tree.body) != 1 or not isinstance(tree.body[0], ast.FunctionDef):
            raise _Refused
        self.fdef = tree.body[0]
        self.glb = py.__globals__
        self.arrays = dict(arrays)
        self.args = [a.arg for a in self.fdef.args.args]
        self.shared = set(self.args) - set(arrays)
        self.n, self.row0, self.count = n, row0, count
        self._vec_cache: dict[str, bool] = {}

    # -- the statements, the views of the per-block arrays resolved ---------------------
    def run(self) -> SoaBody:
        body = list(self.fdef.body)
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
            body = body[1:]
        body = [st for st in body if not self._is_borrow(st)]
        if body and isinstance(body[-1], ast.Return) and isinstance(body[-1].value,
                                                                      (ast.Constant, type(None))):
            body = body[:-1]
        if any(isinstance(nd, (ast.Return, ast.FunctionDef, ast.Lambda, ast.ClassDef,
                               ast.Global, ast.Nonlocal, ast.comprehension, ast.Try,
                               ast.With, ast.Starred, ast.NamedExpr, ast.Delete,
                               ast.Import, ast.ImportFrom, ast.Yield))
               for st in body for nd in ast.walk(st)):
            raise _Refused
        if {K, T, self.count} & {nm for st in body for nm in _names(st)}:
            raise _Refused
        self.views: dict[str, tuple[str, int]] = {a: (a, 0) for a in self.arrays}
        body = self._views(body)
        body = [self._subscripts(st) for st in body]
        # a per-block array (or a view of one) anywhere but as name[constant]: refused
        if any(nm in self.views for st in body for nm in _names(st)):
            raise _Refused
        self.locals = {nm for st in body for nm in _stored(st)}
        if self.locals & (self.shared | set(self.arrays)):
            raise _Refused
        self.globals = sorted({nm for st in body for nm in _names(st)}
                              - self.locals - self.shared - {T}
                              - {b for b in dir(builtins)})
        if any(g not in self.glb for g in self.globals):
            raise _Refused
        self.per = self._per_block(body)
        self.runs: list[tuple[str, list[ast.stmt]]] = []
        self.hoisted = 0
        plan = self._plan(body)
        # the locals seen in one run only are that loop's own; the others get a row
        where: dict[str, set[int]] = {}
        for i, (_, stmts) in enumerate(self.runs):
            for st in stmts:
                for nm in _names(st):
                    if nm in self.per and nm != T:
                        where.setdefault(nm, set()).add(i)
        spilled = sorted(nm for nm, s in where.items() if len(s) > 1)
        self.row_of = {nm: self.row0 + i for i, nm in enumerate(spilled)}
        for nm in spilled:
            if self._int_like(nm):
                raise _Refused  # an index kept in a float row
        lines = self._emit(plan, 1)
        return SoaBody(tuple(lines), len(spilled), tuple(self.globals))

    @staticmethod
    def _is_borrow(st) -> bool:
        if not isinstance(st, ast.Assign):
            return False
        v = st.value
        calls = v.elts if isinstance(v, ast.Tuple) else [v]
        return all(isinstance(c, ast.Call) and isinstance(c.func, ast.Name)
                   and c.func.id == "borrow" for c in calls)

    def _views(self, stmts):
        out = []
        for st in stmts:
            if (isinstance(st, ast.Assign) and len(st.targets) == 1
                    and isinstance(st.targets[0], ast.Name)
                    and isinstance(st.value, ast.Subscript)
                    and isinstance(st.value.value, ast.Name)
                    and st.value.value.id in self.views
                    and isinstance(st.value.slice, ast.Slice)):
                sl = st.value.slice
                lo = _const_int(sl.lower)
                if sl.step is not None or lo is None or _const_int(sl.upper) is None:
                    raise _Refused
                name = st.targets[0].id
                if name in self.views:
                    raise _Refused
                base, off = self.views[st.value.value.id]
                self.views[name] = (base, off + lo)
                continue
            for field in ("body", "orelse"):
                if hasattr(st, field) and isinstance(getattr(st, field), list):
                    setattr(st, field, self._views(getattr(st, field)))
            out.append(st)
        return out

    def _subscripts(self, st):
        views, arrays = self.views, self.arrays

        class Sub(ast.NodeTransformer):
            def visit_Subscript(self, node):
                self.generic_visit(node)
                if isinstance(node.value, ast.Name) and node.value.id in views:
                    i = _const_int(node.slice)
                    if i is None:
                        raise _Refused
                    base, off = views[node.value.id]
                    return ast.Subscript(ast.Name(T, ast.Load()),
                                         ast.Constant(arrays[base] + off + i), node.ctx)
                return node

        return Sub().visit(st)

    # -- which values are the blocks' own ------------------------------------------------
    def _per_block(self, body) -> set[str]:
        per = {T}
        changed = True

        def walk(stmts, ctx):
            nonlocal changed
            for st in stmts:
                if isinstance(st, (ast.Assign, ast.AugAssign, ast.AnnAssign)):
                    reads = _names(st.value) if st.value is not None else set()
                    tg = st.targets if isinstance(st, ast.Assign) else [st.target]
                    for t in tg:  # a subscript's index and value are read too
                        reads |= _names(t) - _stored(t)
                    if isinstance(st, ast.AugAssign):
                        reads |= _names(st.target)
                    if ctx or reads & per:
                        new = {nm for t in tg for nm in _stored(t)} - per
                        if new:
                            per.update(new)
                            changed = True
                elif isinstance(st, (ast.If, ast.While)):
                    c = ctx or bool(_names(st.test) & per)
                    walk(st.body, c)
                    walk(st.orelse, c)
                elif isinstance(st, ast.For):
                    c = ctx or bool(_names(st.iter) & per)
                    if c and _stored(st.target) - per:
                        per.update(_stored(st.target))
                        changed = True
                    walk(st.body, c)
                    walk(st.orelse, c)

        while changed:
            changed = False
            walk(body, False)
        return per

    def _is_per(self, st) -> bool:
        return bool(_names(st) & self.per)

    def _is_vec(self, st) -> bool:
        if not isinstance(st, (ast.Assign, ast.AugAssign)):
            return False
        for nd in ast.walk(st):
            if isinstance(nd, ast.BinOp) and isinstance(nd.op, (ast.Pow, ast.FloorDiv, ast.Mod)):
                return False
            if isinstance(nd, ast.Call):
                f = nd.func
                if isinstance(f, ast.Name):
                    if f.id in _VEC_BUILTINS and f.id not in self.locals:
                        continue
                    if f.id in self.glb and self._helper_vec(self.glb[f.id], 0):
                        continue
                    return False
                if isinstance(f, ast.Attribute) and f.attr in _VEC_MATH:
                    continue
                return False
        return True

    def _helper_vec(self, obj, depth) -> bool:
        """Whether a helper is plain arithmetic (no loop, no call but such helpers)."""
        py = getattr(obj, "py_func", None)
        if py is None or depth > 3:
            return False
        key = f"{py.__module__}.{py.__qualname__}"
        if key in self._vec_cache:
            return self._vec_cache[key]
        self._vec_cache[key] = False
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(py)))
        except (OSError, TypeError, SyntaxError):
            return False
        ok = True
        for nd in ast.walk(tree.body[0]):
            if isinstance(nd, (ast.For, ast.While)):
                ok = False
            elif isinstance(nd, ast.BinOp) and isinstance(nd.op, (ast.Pow, ast.FloorDiv,
                                                                    ast.Mod)):
                ok = False
            elif isinstance(nd, ast.Call):
                f = nd.func
                if isinstance(f, ast.Name) and f.id in _VEC_BUILTINS:
                    continue
                if isinstance(f, ast.Attribute) and f.attr in _VEC_MATH:
                    continue
                if isinstance(f, ast.Name) and f.id in py.__globals__ \
                        and self._helper_vec(py.__globals__[f.id], depth + 1):
                    continue
                ok = False
        self._vec_cache[key] = ok
        return ok

    def _int_like(self, nm) -> bool:
        """A per-block local used as an index, or made by ``int``: not a float row."""
        for st in self.fdef.body:
            for nd in ast.walk(st):
                if isinstance(nd, ast.Subscript) and nm in _names(nd.slice):
                    return True
                if isinstance(nd, ast.Assign) and nm in {x for t in nd.targets
                                                         for x in _stored(t)}:
                    v = nd.value
                    if isinstance(v, ast.Call) and isinstance(v.func, ast.Name) \
                            and v.func.id in ("int", "len"):
                        return True
        return False

    # -- the plan: statements once, ``if``s on parameters, runs over the blocks ----------
    def _plan(self, stmts):
        """A list of ("once", stmt), ("if", test, plan, plan) and ("run", index)."""
        plan = []
        seg: list[ast.stmt] = []

        def flush():
            if not seg:
                return
            once = [st for st in seg if not self._is_per(st)]
            per = [st for st in seg if self._is_per(st)]
            # the statements on parameters first: they read no block's value, and the
            # blocks' statements write no name they read (each such name assigned once)
            assigned = [nm for st in once for nm in _stored(st)]
            if len(assigned) != len(set(assigned)):
                raise _Refused
            plan.extend(("once", st) for st in once)
            # the parameters the blocks' statements read, read once before their loops:
            # no load of the parameters among the rows' stores, which the compiler could
            # not move (it cannot tell the arrays apart), so it vectorises across blocks
            seen: dict[str, str] = {}
            per = [self._hoist(st, plan, seen) for st in per]
            ints = any(self._int_like(nm) for st in per for nm in _stored(st))
            if not ints:
                per = [x for st in per for x in self._split(st)]
            kinds = ["scalar" if ints else ("vec" if self._is_vec(st) else "scalar")
                     for st in per]
            i = 0
            while i < len(per):
                j = i
                while j < len(per) and kinds[j] == kinds[i]:
                    j += 1
                self.runs.append((kinds[i], per[i:j]))
                plan.append(("run", len(self.runs) - 1))
                i = j
            seg.clear()

        for st in stmts:
            if isinstance(st, ast.If) and not (_names(st.test) & self.per) and self._is_per(st):
                flush()
                plan.append(("if", st.test, self._plan(st.body), self._plan(st.orelse)))
            else:
                seg.append(st)
        flush()
        return plan

    def _split(self, st) -> list[ast.stmt]:
        """``st`` with each call that keeps a loop scalar (``exp``, a helper that calls
        it) made a statement of its own before it, its value a name: the rest of ``st``
        then vectorises.  The same operations on the same values (the calls are pure and
        are evaluated before the arithmetic that takes their values, as in ``st``); calls
        inside a conditional expression or a boolean operator stay where they are."""
        if not isinstance(st, (ast.Assign, ast.AugAssign)) or self._is_vec(st):
            return [st]
        rw, taken = self, []

        class Split(ast.NodeTransformer):
            def visit_IfExp(self, node):
                return node

            def visit_BoolOp(self, node):
                return node

            def visit_Call(self, node):
                probe = ast.Assign([ast.Name("_", ast.Store())], node, lineno=0)
                if rw._is_vec(probe) or not (_names(node) & rw.per):
                    self.generic_visit(node)
                    return node
                name = f"c{rw.hoisted}_"
                rw.hoisted += 1
                if name in rw.locals:
                    raise _Refused
                taken.append(ast.Assign([ast.Name(name, ast.Store())], node, lineno=0))
                rw.per.add(name)
                rw.locals.add(name)
                return ast.Name(name, ast.Load())

        st.value = Split().visit(st.value)
        return [*taken, st]

    def _hoist(self, st, plan, seen):
        """``st`` with each read ``a[i]`` of a parameter array at a parameter index made a
        name of its own, assigned in ``plan`` before the loop (the parameters are never
        written, and an index of constants and parameters is the same for every block)."""
        rw = self

        class Hoist(ast.NodeTransformer):
            def visit_Subscript(self, node):
                self.generic_visit(node)
                if (isinstance(node.ctx, ast.Load) and not (_names(node) & rw.per)
                        and isinstance(node.slice, (ast.Constant, ast.Name, ast.BinOp))):
                    key = ast.unparse(node)
                    if key not in seen:
                        seen[key] = name = f"h{rw.hoisted}_"
                        rw.hoisted += 1
                        if name in rw.locals:
                            raise _Refused
                        plan.append(("once", ast.Assign([ast.Name(name, ast.Store())],
                                                        node, lineno=0)))
                    return ast.Name(seen[key], ast.Load())
                return node

        return Hoist().visit(st)

    def _emit(self, plan, depth) -> list[str]:
        ind = "    " * depth
        out = []
        for item in plan:
            if item[0] == "once":
                out += [ind + ln for ln in ast.unparse(item[1]).split("\n")]
            elif item[0] == "if":
                out.append(f"{ind}if {ast.unparse(item[1])}:")
                out += self._emit(item[2], depth + 1) or [ind + "    pass"]
                if item[3]:
                    out.append(f"{ind}else:")
                    out += self._emit(item[3], depth + 1)
            else:
                kind, stmts = self.runs[item[1]]
                out.append(f"{ind}for {K} in range({self.count}):  # {kind}")
                for st in stmts:
                    st = self._rows(st)
                    out += [ind + "    " + ln for ln in ast.unparse(st).split("\n")]
        return out

    def _rows(self, st):
        n, row_of = self.n, self.row_of

        def at(row, ctx):
            idx = ast.BinOp(ast.Constant(row * n), ast.Add(), ast.Name(K, ast.Load())) \
                if row else ast.Name(K, ast.Load())
            return ast.Subscript(ast.Name(T, ast.Load()), idx, ctx)

        class Rows(ast.NodeTransformer):
            def visit_Subscript(self, node):
                self.generic_visit(node)
                if isinstance(node.value, ast.Name) and node.value.id == T \
                        and isinstance(node.slice, ast.Constant):
                    return at(node.slice.value, node.ctx)
                return node

            def visit_Name(self, node):
                if node.id in row_of:
                    return at(row_of[node.id], node.ctx)
                return node

        return ast.fix_missing_locations(Rows().visit(copy.deepcopy(st)))
