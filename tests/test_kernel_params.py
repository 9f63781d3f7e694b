"""Kernels read their parameters by name: each kernel that reads ``p`` unpacks it once into
locals named after its block's ``BlockSpec.param_keys`` (the key without its block prefix),
in that order, and reads no ``p[i]`` besides.  A reordered key or a kernel reading the wrong
slot fails here instead of silently using another parameter."""

from __future__ import annotations

import ast
import inspect
import textwrap

import pytest

import wtcontrol as wt
from wtcontrol.core.names import REGULATORS
from wtcontrol.models.blocks import power, speed
from wtcontrol.models.plants import motor

#: keys whose local name is not the key without its prefix
RENAMED = {"aero_cp": "cp_surface"}  # the packed c_p surface (``cp`` is the coefficient)
#: kernels whose ``p`` is data, not a parameter set: the base-change gain (one key whose name
#: says which bases), a user's linear regulator (its matrices), the generated farm kernels
GENERIC = {"gain_output", "lti_update", "lti_output", "farm_output_kernel"}


def _expected(keys) -> list[str]:
    return [RENAMED.get(k, k.split("_", 1)[1]) for k in keys]


def _unpack(fn) -> tuple[list[str] | None, list[int], list[int]]:
    """(names bound by the unpack of p or None, their slot indices, other p[i] reads)."""
    py = getattr(fn, "py_func", fn)
    tree = ast.parse(textwrap.dedent(inspect.getsource(py)))
    names, slots, unpack_nodes = None, [], set()
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Assign) and len(node.targets) == 1) or names is not None:
            continue
        tgt, val = node.targets[0], node.value
        elts_t = tgt.elts if isinstance(tgt, ast.Tuple) else [tgt]
        if not all(isinstance(t, ast.Name) for t in elts_t):
            continue
        if isinstance(val, ast.Name) and val.id == "p" and isinstance(tgt, ast.Tuple):
            names, slots = [t.id for t in elts_t], list(range(len(elts_t)))  # a, b = p
            continue
        elts_v = val.elts if isinstance(val, ast.Tuple) else [val]
        if elts_v and all(isinstance(v, ast.Subscript) and isinstance(v.value, ast.Name)
                          and v.value.id == "p" for v in elts_v):
            names = [t.id for t in elts_t]  # a = p[0], or a, b, c = p[0], p[1], p[2:]
            for v in elts_v:
                unpack_nodes.add(id(v))
                sl = v.slice
                slots.append(sl.value if isinstance(sl, ast.Constant) else
                             sl.lower.value if isinstance(sl, ast.Slice) else -1)
    other = [n.slice.value for n in ast.walk(tree)
             if isinstance(n, ast.Subscript) and isinstance(n.value, ast.Name)
             and n.value.id == "p" and isinstance(n.slice, ast.Constant)
             and id(n) not in unpack_nodes]
    return names, slots, other


def _specs():
    asms = ([wt.build_turbine(regulator=r) for r in REGULATORS]
            + [wt.build_island(regulator="c-reg"), wt.build_black_start()])
    seen = {}
    for asm in asms:
        for sl in asm.layout.slots:
            for role in ("update", "output"):
                fn = getattr(sl.spec, role)
                if fn is not None:
                    seen.setdefault((sl.spec.name, role), (fn, sl.spec.param_keys))
    return seen


SPECS = _specs()


@pytest.mark.parametrize("block_role", sorted(SPECS), ids=lambda k: f"{k[0]}.{k[1]}")
def test_block_kernel_unpacks_its_keys_in_order(block_role) -> None:
    fn, keys = SPECS[block_role]
    if getattr(fn, "py_func", fn).__name__ in GENERIC:
        pytest.skip("p holds data, not named parameters")
    names, slots, other = _unpack(fn)
    assert other == [], f"reads p{other} by position"
    if names is None:  # reads no parameter itself (or hands p to a helper, checked below)
        return
    assert names == _expected(keys)
    assert slots == list(range(len(keys)))


@pytest.mark.parametrize("helper, keys", [
    (speed.reference_speed, speed.SPEED_KEYS),
    (power.setpoint_rate, power.PSET_KEYS),
    *[(getattr(motor, n), motor.MOTOR_CIRCUIT_KEYS)
      for n in ("_thevenin", "thevenin_torque", "_stator_current_sq", "motor_power",
                "pullout_slip", "bus_slip")],
], ids=lambda v: getattr(getattr(v, "py_func", v), "__name__", ""))
def test_helper_kernel_unpacks_its_blocks_keys(helper, keys) -> None:
    names, slots, other = _unpack(helper)
    assert other == [] and names == _expected(keys) and slots == list(range(len(keys)))


def test_the_check_sees_a_swapped_name() -> None:
    src = "def k(x, u, p, y):\n    kp, ki = p\n    y[0] = p[1] * x[0]\n"
    ns: dict = {}
    exec(compile(src, "<k>", "exec"), ns)
    import linecache

    linecache.cache["<k>"] = (len(src), None, src.splitlines(True), "<k>")
    names, slots, other = _unpack(ns["k"])
    assert names == ["kp", "ki"] and slots == [0, 1] and other == [1]
    assert names != _expected(("pitch_ki", "pitch_kp"))
