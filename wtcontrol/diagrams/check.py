"""The drift check: a controller figure's description against its blocks' ``BlockSpec`` and
the ``ParamSet`` dataclasses (units and sources of every parameter), and the signature -- what
the picture shows, as plain data -- derived from it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields
from typing import Any

import numpy as np

from ..core.params import ParamSet
from ..core.signals import unit
from ..engine.spec import spec_of
from .model import BlockFigure, DiagramError

# ==========================================================================================
# Parameters: unit, source and value of every prefixed key
# ==========================================================================================
#: keys that are computed from a ParamSet rather than being one of its fields
_DERIVED: dict[str, tuple[str, str]] = {
    "speed_a0": ("pu", "eq. 3.10 from speed_k1, speed_k2, speed_v1..v3 (SpeedParams)"),
    "speed_a1": ("pu/pu", "eq. 3.10 from speed_k1, speed_k2, speed_v1..v3 (SpeedParams)"),
    "speed_a2": ("pu/pu^2", "eq. 3.10 from speed_k1, speed_k2, speed_v1..v3 (SpeedParams)"),
    "speed_p_vertex": ("pu", "vertex -A1/(2 A2) of the speed curve (Sec. 5.1, speed.py)"),
    "turb_h_inertia": ("s", "TurbineParams.h_inertia"),
    "aero_tip_speed": ("m/s", "omega_n R from TurbineParams (eq. 2.5, Sec. 3.3)"),
    "aero_k_power": ("pu/(m/s)^3", "0.5 rho A / S_n from TurbineParams (eq. 2.4)"),
    "aero_cp": ("-", "packed c_p surface (wtcontrol.models.aero)"),
}


def _paramset_classes() -> list[type[ParamSet]]:
    out: list[type[ParamSet]] = []
    stack = list(ParamSet.__subclasses__())
    while stack:
        c = stack.pop()
        out.append(c)
        stack.extend(c.__subclasses__())
    return out


def _param_info(key: str) -> dict[str, Any]:
    """``{"unit", "source"}`` of a prefixed parameter key (``KeyError`` if unknown)."""
    for cls in _paramset_classes():
        for f in fields(cls):
            if f"{cls.prefix}_{f.name}" == key:
                return {"unit": f.metadata["unit"], "source": f.metadata["source"],
                        "set": cls.__name__}
    if key in _DERIVED:
        u, src = _DERIVED[key]
        return {"unit": u, "source": src, "set": "derived"}
    raise KeyError(f"parameter {key!r}: no ParamSet field and no derived-unit entry in "
                   "wtcontrol.diagrams.check._DERIVED")


def _fmt_value(v: Any) -> str:
    a = np.asarray(v)
    if a.ndim:
        return f"array[{a.size}]"
    return f"{float(a):.4g}"


def _sig(name: str) -> str:
    return f"{name} [{unit(name)}]"


def _qualname(fn: Callable) -> str:
    return f"{fn.__module__}.{fn.__qualname__}"


def check_block_figure(bf: BlockFigure) -> dict[str, Any]:
    """Check a controller figure's description against its blocks' specs.

    Parameters
    ----------
    bf : BlockFigure
        The figure's description.

    Returns
    -------
    dict
        ``specs`` and ``systems``, the blocks' specs and python-control systems by block name.

    Raises
    ------
    DiagramError
        Naming every mismatch: an element using a parameter or state its block does not have,
        a port or wire naming a signal the block does not have, an input, output, state or
        parameter of a drawn block that appears nowhere in the figure.
    """
    systems = bf.systems()
    specs = {n: spec_of(s) for n, s in systems.items()}
    errors: list[str] = []
    keys = [e.key for e in bf.elements]
    if len(set(keys)) != len(keys):
        errors.append(f"duplicate element keys {sorted(k for k in keys if keys.count(k) > 1)}")
    el = {e.key: e for e in bf.elements}
    used_params: dict[str, set[str]] = {n: set() for n in specs}
    used_states: dict[str, list[str]] = {n: [] for n in specs}
    ins: dict[str, set[str]] = {n: set() for n in specs}
    outs: dict[str, set[str]] = {n: set() for n in specs}
    for e in bf.elements:
        if e.block not in specs:
            errors.append(f"element {e.key!r}: block {e.block!r} is not drawn ({sorted(specs)})")
            continue
        sp = specs[e.block]
        for p in e.params:
            if p not in sp.param_keys:
                errors.append(f"element {e.key!r}: parameter {p!r} is not in block "
                              f"{e.block!r}'s param_keys")
            used_params[e.block].add(p)
        for st in e.states:
            if st not in sp.states:
                errors.append(f"element {e.key!r}: state {st!r} is not a state of block "
                              f"{e.block!r} {sp.states}")
            used_states[e.block].append(st)
        if e.kind == "in":
            if e.signal not in sp.inputs:
                errors.append(f"input port {e.key!r}: {e.signal!r} is not an input of block "
                              f"{e.block!r} {sp.inputs}")
            ins[e.block].add(e.signal)
        elif e.kind == "out":
            if e.signal not in sp.outputs:
                errors.append(f"output port {e.key!r}: {e.signal!r} is not an output of block "
                              f"{e.block!r} {sp.outputs}")
            outs[e.block].add(e.signal)
    for w in bf.wires:
        if w.src not in el or w.dst not in el:
            errors.append(f"wire {w.src!r} -> {w.dst!r}: unknown element")
            continue
        a, z = el[w.src], el[w.dst]
        if w.signal:
            if a.block in specs and w.signal not in specs[a.block].outputs:
                errors.append(f"wire {w.src!r} -> {w.dst!r}: {w.signal!r} is not an output of "
                              f"block {a.block!r}")
            if z.block in specs and w.signal not in specs[z.block].inputs:
                errors.append(f"wire {w.src!r} -> {w.dst!r}: {w.signal!r} is not an input of "
                              f"block {z.block!r}")
            outs.setdefault(a.block, set()).add(w.signal)
            ins.setdefault(z.block, set()).add(w.signal)
        elif a.block != z.block:
            errors.append(f"wire {w.src!r} -> {w.dst!r} joins blocks {a.block!r} and "
                          f"{z.block!r} without naming the signal")
    for blk, sig, _ in bf.elsewhere:
        if blk not in specs or sig not in specs[blk].outputs:
            errors.append(f"elsewhere: {sig!r} is not an output of block {blk!r}")
        outs.setdefault(blk, set()).add(sig)
    for n, sp in specs.items():
        for s in sp.inputs:
            if s not in ins[n]:
                errors.append(f"block {n!r}: input {s!r} appears nowhere in Fig. {bf.id}")
        for s in sp.outputs:
            if s not in outs[n]:
                errors.append(f"block {n!r}: output {s!r} appears nowhere in Fig. {bf.id}")
        for st in sp.states:
            c = used_states[n].count(st)
            if c != 1:
                errors.append(f"block {n!r}: state {st!r} is held by {c} elements (need 1)")
        for p in sp.param_keys:
            if p not in used_params[n] and p not in bf.not_shown:
                errors.append(f"block {n!r}: parameter {p!r} is used by no element of Fig. "
                              f"{bf.id} and not declared in not_shown")
    all_keys = {p for sp in specs.values() for p in sp.param_keys}
    for p in bf.not_shown:
        if p not in all_keys:
            errors.append(f"not_shown: {p!r} is not a parameter of {sorted(specs)}")
        elif any(p in used_params[n] for n in specs):
            errors.append(f"not_shown: {p!r} is used by an element")
    for n in specs:
        for p in used_params[n]:
            try:
                _param_info(p)
            except KeyError as exc:
                errors.append(str(exc))
    if errors:
        raise DiagramError(f"Fig. {bf.id} ({bf.title}) no longer matches the code:\n  "
                           + "\n  ".join(errors))
    return {"specs": specs, "systems": systems}


def _block_signature(bf: BlockFigure) -> dict[str, Any]:
    chk = check_block_figure(bf)
    specs, systems = chk["specs"], chk["systems"]
    el = {e.key: e for e in bf.elements}
    inputs: list[str] = []
    outputs: list[str] = []
    for e in bf.elements:
        if e.kind == "in" and e.signal not in inputs:
            inputs.append(e.signal)
        if e.kind == "out" and e.signal not in outputs:
            outputs.append(e.signal)
    conns = [{"signal": w.signal, "unit": unit(w.signal), "from": el[w.src].block,
              "to": el[w.dst].block} for w in bf.wires if w.signal]
    shown = [p for n, sp in specs.items() for p in sp.param_keys if p not in bf.not_shown]
    return {
        "figure": f"Fig. {bf.id}",
        "title": bf.title,
        "kind": "block",
        "factories": [_qualname(f) for f in bf.factories],
        "blocks": {n: {"inputs": [_sig(s) for s in sp.inputs],
                       "outputs": [_sig(s) for s in sp.outputs],
                       "states": [f"{n}_{s}" for s in sp.states],
                       "param_keys": list(sp.param_keys)} for n, sp in specs.items()},
        "inputs": [_sig(s) for s in inputs],
        "outputs": [_sig(s) for s in outputs],
        "elsewhere": [f"{b}.{_sig(s)} goes {where}" for b, s, where in bf.elsewhere],
        "connections": conns,
        "parameters": [f"{p} [{_param_info(p)['unit']}]" for p in shown],
        "not_shown": sorted(bf.not_shown),
        "elements": [{"key": e.key, "block": e.block, "params": list(e.params),
                      "states": list(e.states)} for e in bf.elements if e.params or e.states],
        "_values": {p: _fmt_value(systems[n].params[p]) for n, sp in specs.items()
                    for p in sp.param_keys if p not in bf.not_shown},
    }
