"""Where numba's compile time goes on an empty cache, by function and by compiler stage.

Each sample is a fresh Python process with its own empty ``WTCONTROL_CACHE`` and
``WTCONTROL_PRECOMPILE=0`` (every kernel compiles in that process, BS23 included) that
builds the systems of the cold reproduce's kinds -- the turbine alone, the 22 % and the
36 % islands, the 20-turbine individual farm, the black-start system -- and runs each
once on the fast path (its ``rhs_c``, the integrator and the full output grid
compile).  numba's event API (``numba.core.event``: ``numba:compile``, ``numba:run_pass``,
``numba:llvm_lock``) and timers on the code library's LLVM steps give each outermost
compile's CPU time split into

* ``typing``: numba's type inference passes;
* ``lowering``: numba's lowering to LLVM IR (Python: ``native_lowering`` without LLVM);
* ``numba other``: numba's other passes (bytecode, SSA, rewrites, inlining, ...);
* ``llvm fn``, ``llvm module``, ``llvm machine``: LLVM's function passes, its module
  passes (the cheap and the full pipeline) and the machine code (``finalize_object``);
* ``llvm other``: the rest of LLVM's calls (parsing, linking, verifying).

Variants are numba's process-wide settings, set in the environment of the sample's
process (``--variant NAME=ENV,...``, e.g. ``opt2=NUMBA_OPT=2``); ``--rounds`` samples of
each, alternated.  ``--warm`` also times, in each sample's process after its compiles, the
20-turbine farm's and the 22 % island's 600-s runs (median of 5, CPU time) on the kernels
just compiled under that variant.

    python benchmarks/bench_compile.py [--rounds 1] [--variant opt2=NUMBA_OPT=2] [--warm]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

CHILD = r'''
import json, os, sys, time
from collections import defaultdict
from numba.core import event as ev, codegen as cg

T = time.process_time
rec = defaultdict(lambda: defaultdict(float))   # outermost compile -> stage -> CPU s
count = defaultdict(int)
passes = defaultdict(float)                     # numba pass -> CPU s (all compiles)
stack = []                                      # [kind, label, start, children]
top = [None]

def _stage(kind, label):
    if kind == "pass":
        name = label.split(" [")[0]
        if "type_inference" in name:
            return "typing"
        if name == "native_lowering":
            return "lowering"
        return "numba other"
    return label

def _push(kind, label):
    stack.append([kind, label, T(), 0.0])

def _pop():
    kind, label, t0, child = stack.pop()
    incl = T() - t0
    if stack:
        stack[-1][3] += incl
    if top[0] is None:
        return incl
    if kind == "llvm":   # LLVM's own calls: to the enclosing LLVM step if any
        owner = next((f[1] for f in reversed(stack) if f[0] == "cg"), "llvm other")
        rec[top[0]][owner] += incl - child
    elif kind in ("pass", "cg"):
        rec[top[0]][_stage(kind, label)] += incl - child
        if kind == "pass":
            passes[label.split(" [")[0]] += incl - child
    elif kind == "compile":
        rec[top[0]]["numba other"] += incl - child
    return incl

class L(ev.Listener):
    def on_start(self, e):
        if e.kind == "numba:compile":
            d = e.data["dispatcher"]
            if top[0] is None:
                f = d.py_func
                mod = f.__module__
                kind = "generated" if mod.startswith("wtcontrol_fused_") else mod
                top[0] = f"{kind}.{f.__qualname__}|{mod}"
            count[top[0]] += 1
            _push("compile", "")
        elif e.kind == "numba:run_pass":
            _push("pass", e.data["name"])
        else:
            _push("llvm", "")
    def on_end(self, e):
        if not stack:
            return
        _pop()
        if e.kind == "numba:compile" and not any(f[0] == "compile" for f in stack):
            top[0] = None

lst = L()
for k in ("numba:compile", "numba:run_pass", "numba:llvm_lock"):
    ev.register(k, lst)

def _wrap(cls, meth, label):
    orig = getattr(cls, meth)
    def w(self, *a, **k):
        _push("cg", label)
        try:
            return orig(self, *a, **k)
        finally:
            _pop()
    setattr(cls, meth, w)

_wrap(cg.CPUCodeLibrary, "_optimize_functions", "llvm fn")
_wrap(cg.CPUCodeLibrary, "_optimize_final_module", "llvm module")
_wrap(cg.JITCodeLibrary, "_finalize_specific", "llvm machine")

if os.environ.get("BENCH_NO_REFRESH_MISS") == "1":
    # measurement only: a lowering lookup of numba's that missed once (an array's
    # ``static_getitem``/``static_setitem``, a plain array's ``__array__``) misses again
    # without numba's context refresh before its retry
    from numba.core import base as _base
    _gf, _missed = _base.BaseContext.get_function, set()
    def _get_function(self, fn, sig, _firstcall=True):
        key = (fn, sig) if isinstance(fn, str) else None
        if key is not None and key in _missed:
            raise NotImplementedError(fn)
        try:
            return _gf(self, fn, sig, _firstcall)
        except NotImplementedError:
            if key is not None and _firstcall:
                _missed.add(key)
            raise
    _base.BaseContext.get_function = _get_function
from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.models.turbine import build_turbine
from wtcontrol.models.blackstart import build_black_start, black_start_inputs, V_CONSTANT
from wtcontrol.models.wind import REFERENCE_SEEDS, reference_series, turbine_winds
from wtcontrol.simulation import simulate
from wtcontrol.models.turbine import TurbineConfig

c0 = T()
def isl(**kw):
    asm = build_island(**kw)
    p0 = asm.meta["p_load_MW"]
    wind = turbine_winds("normal", REFERENCE_SEEDS["normal"], duration=600.0) \
        if kw.get("farm") == "individual" else reference_series("normal")
    return asm, island_inputs(asm, wind, {"steps": [(0.0, p0), (300.0, p0 + 5.0)]})
cases = {
    "turbine": lambda: (build_turbine(regulator="f-reg"), {"v": reference_series("normal"), "f": 1.0}),
    "island22": lambda: isl(regulator="f-reg", case="22%"),
    "island36": lambda: isl(regulator="c-reg", case="36%"),
    "farm20": lambda: isl(regulator="f-reg", case="22%", farm="individual", n_turbines=20),
    "blackstart": lambda: (build_black_start(TurbineConfig(farm=False), regulator="f-reg"),
                           black_start_inputs(V_CONSTANT, 0.5, 130.0)),
}
sysname = {}
built = {}
for name, mk in cases.items():
    asm, inputs = mk()
    built[name] = (asm, inputs)
    before = set(rec)
    r = simulate(asm, inputs, 130.0 if name == "blackstart" else 600.0)
    for k in set(rec) - before:
        sysname[k] = name
total = T() - c0
warm = {}
if os.environ.get("BENCH_WARM") == "1":
    import numpy as np
    for name in ("farm20", "island22"):
        asm, inputs = built[name]
        ts = []
        for _ in range(5):
            t0 = T(); simulate(asm, inputs, 600.0); ts.append(T() - t0)
        warm[name] = float(np.median(ts))
out = {"total": total, "warm": warm,
       "rec": {k: dict(v) for k, v in rec.items()}, "count": dict(count), "sys": sysname,
       "passes": dict(passes)}
print("JSON" + json.dumps(out))
'''

STAGES = ["typing", "lowering", "numba other", "llvm fn", "llvm module", "llvm machine",
          "llvm other"]


def sample(env: dict, warm: bool) -> dict:
    """One fresh process on an empty cache; its record."""
    with tempfile.TemporaryDirectory(prefix="wtcontrol_compile_") as d:
        e = {**os.environ, **env, "WTCONTROL_CACHE": d, "WTCONTROL_PRECOMPILE": "0",
             "WTCONTROL_RESULT_CACHE": "0", "BENCH_WARM": "1" if warm else "0"}
        # run in the empty folder: ``python -c`` puts its working directory first on
        # sys.path, so a checkout there would shadow the variant's PYTHONPATH
        p = subprocess.run([sys.executable, "-c", CHILD], env=e, capture_output=True,
                           text=True, cwd=d)
    if p.returncode:
        raise RuntimeError(p.stderr[-3000:])
    return json.loads(p.stdout.split("JSON", 1)[1])


def _kind(key: str) -> str:
    name, mod = key.split("|")
    if name.startswith("generated."):
        return "generated " + name.split(".", 1)[1]
    return name.replace("wtcontrol.", "")


def table(rs: list[dict]) -> None:
    """The stages of every kind of compile, summed over the systems, mean over samples."""
    agg: dict = {}
    for r in rs:
        for k, st in r["rec"].items():
            kind = _kind(k)
            if kind.startswith("generated"):
                kind += f" [{r['sys'].get(k, '?')}]"
            a = agg.setdefault(kind, dict.fromkeys(STAGES, 0.0))
            for s, v in st.items():
                a[s] = a.get(s, 0.0) + v / len(rs)
    rows = sorted(agg.items(), key=lambda kv: -sum(kv[1].values()))
    print("| compile | " + " | ".join(STAGES) + " | all |")
    print("|---" * (len(STAGES) + 2) + "|")
    tot = dict.fromkeys(STAGES, 0.0)
    for kind, a in rows:
        if sum(a.values()) < 0.05:
            continue
        print(f"| {kind} | " + " | ".join(f"{a[s]:.2f}" for s in STAGES)
              + f" | {sum(a.values()):.2f} |")
    for a in agg.values():
        for s in STAGES:
            tot[s] += a[s]
    print("| **all compiles** | " + " | ".join(f"{tot[s]:.2f}" for s in STAGES)
          + f" | {sum(tot.values()):.2f} |")
    ps: dict = {}
    for r in rs:
        for k, v in r.get("passes", {}).items():
            ps[k] = ps.get(k, 0.0) + v / len(rs)
    top = sorted(ps.items(), key=lambda kv: -kv[1])[:12]
    print("numba's passes (CPU s, less nested passes and LLVM): "
          + ", ".join(f"{k} {v:.2f}" for k, v in top))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--variant", action="append", default=[],
                    help="NAME=VAR=VALUE[,VAR=VALUE]: numba's settings of one variant")
    ap.add_argument("--warm", action="store_true")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    variants = {"default": {}}
    for v in a.variant:
        name, rest = v.split("=", 1)
        variants[name] = dict(kv.split("=", 1) for kv in rest.split(","))
    res: dict = {n: [] for n in variants}
    for i in range(a.rounds):
        order = list(variants) if i % 2 == 0 else list(variants)[::-1]
        for n in order:
            r = sample(variants[n], a.warm)
            res[n].append(r)
            comp = sum(sum(st.values()) for st in r["rec"].values())
            print(f"round {i} {n}: process CPU {r['total']:.1f} s, compiles {comp:.1f} s, "
                  f"warm {r['warm']} load {os.getloadavg()[0]:.1f}", flush=True)
    for n, rs in res.items():
        print(f"\n{n} ({variants[n] or 'numba defaults'}), mean of {len(rs)}:")
        table(rs)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh)


if __name__ == "__main__":
    main()
