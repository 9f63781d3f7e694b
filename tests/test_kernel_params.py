"""Kernels read their parameters by name: each kernel that reads ``p`` first binds the slots it
uses to locals named after its block's ``BlockSpec.param_keys`` (the key without its block
prefix), in slot order, and reads no ``p[i]`` besides.  A reordered key or a kernel reading
the wrong slot fails here instead of silently using another parameter.  (Only the slots a
kernel uses are bound: the generated right-hand side inlines every kernel, and unpacking the
whole vector would cost the fast path ~10 %.)"""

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


def _unpack(fn) -> tuple[list[str], list[int], list[int]]:
    """(names bound from slots of p, their slots, the p[i] read anywhere else)."""
    py = getattr(fn, "py_func", fn)
    tree = ast.parse(textwrap.dedent(inspect.getsource(py)))
    names, slots, bound = [], [], set()
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Assign) and len(node.targets) == 1):
            continue
        tgt, val = node.targets[0], node.value
        elts_t = tgt.elts if isinstance(tgt, ast.Tuple) else [tgt]
        elts_v = val.elts if isinstance(val, ast.Tuple) else [val]
        if len(elts_t) != len(elts_v) or not all(isinstance(t, ast.Name) for t in elts_t):
            continue
        if all(isinstance(v, ast.Subscript) and isinstance(v.value, ast.Name) and v.value.id == "p"
               for v in elts_v):  # a = p[0], or a, b, c = p[0], p[1], p[2:]
            for t, v in zip(elts_t, elts_v, strict=True):
                bound.add(id(v))
                sl = v.slice
                names.append(t.id)
                slots.append(sl.value if isinstance(sl, ast.Constant) else
                             sl.lower.value if isinstance(sl, ast.Slice) else -1)
    other = [n.slice.value for n in ast.walk(tree)
             if isinstance(n, ast.Subscript) and isinstance(n.value, ast.Name)
             and n.value.id == "p" and isinstance(n.slice, ast.Constant) and id(n) not in bound]
    return names, slots, other


def _check(names, slots, other, keys) -> None:
    expected = _expected(keys)
    assert other == [], f"reads p{other} by position"
    assert [expected[s] if 0 <= s < len(expected) else None for s in slots] == names, \
        f"slots {slots} hold {[expected[s] for s in slots if 0 <= s < len(expected)]}, named {names}"
    assert slots == sorted(set(slots)), "bound in slot order, each slot once"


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
    _check(*_unpack(fn), keys)


@pytest.mark.parametrize("helper, keys", [
    (speed.reference_speed, speed.SPEED_KEYS),
    (power.setpoint_rate, power.PSET_KEYS),
    *[(getattr(motor, n), motor.MOTOR_CIRCUIT_KEYS)
      for n in ("_thevenin", "thevenin_torque", "_stator_current_sq", "motor_power",
                "pullout_slip", "bus_slip")],
], ids=lambda v: getattr(getattr(v, "py_func", v), "__name__", ""))
def test_helper_kernel_unpacks_its_blocks_keys(helper, keys) -> None:
    names, slots, other = _unpack(helper)
    assert names, "reads no parameter by name"
    _check(names, slots, other, keys)


def test_the_check_sees_a_swapped_name(monkeypatch) -> None:
    import linecache

    src = "def k(x, u, p, y):\n    kp, ki = p[1], p[0]\n    y[0] = p[1] * x[0]\n"
    ns: dict = {}
    exec(compile(src, "<k>", "exec"), ns)
    linecache.cache["<k>"] = (len(src), None, src.splitlines(True), "<k>")
    names, slots, other = _unpack(ns["k"])
    assert names == ["kp", "ki"] and slots == [1, 0] and other == [1]
    with pytest.raises(AssertionError):
        _check(names, slots, [], ("pitch_kp", "pitch_ki"))
    _check(["ki"], [1], [], ("pitch_kp", "pitch_ki"))
