"""The individual farm's kernels with the turbines laid out by value (structure of arrays).

:func:`wtcontrol.models.farm.individual_farm` writes each turbine statement for all turbines
in one loop (:func:`wtcontrol.engine.soa.soa_body`), the loops vectorised across turbines by
the compiler; ``turbine_major=True`` keeps the loop over the turbines, each calling one
turbine's kernels.  The two run the same IEEE operations on the same values in the same
order for every turbine, so the checks here are exact (bit for bit, no tolerance): the
derivatives and signals at a state off the trajectory, and whole runs.
"""

from __future__ import annotations

import functools
import math
import sys

import numpy as np
import pytest

import wtcontrol.models.farm as farm
from wtcontrol.engine.soa import soa_body
from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.models.wind import CoherentWind
from wtcontrol.simulation import simulate


def _wind(n: int, t_end: float) -> CoherentWind:
    t = np.arange(0.0, t_end + 1.0)
    rot = np.column_stack([8.5 + 2.5 * np.sin(t / (2.0 + k)) + 0.4 * k for k in range(n)])
    return CoherentWind(t, rot, "test: different sine winds, some crossing rated")


_FARM = farm.individual_farm


def _build(monkeypatch, reg, n, turbine_major):
    monkeypatch.setattr(farm, "individual_farm",
                        functools.partial(_FARM, turbine_major=turbine_major))
    try:
        return build_island(regulator=reg, farm="individual", n_turbines=n)
    finally:
        monkeypatch.undo()


def _bits(a):
    return np.ascontiguousarray(a, dtype=float).view(np.int64)


# f-reg at the goal's 20 turbines (reads the island frequency); c-reg, the most
# statements, at 9 (the vector loops and their remainder)
@pytest.mark.parametrize(("reg", "n"), [("f-reg", 20), ("c-reg", 9)])
def test_by_value_equals_turbine_after_turbine(monkeypatch, reg, n):
    soa = _build(monkeypatch, reg, n, False)
    old = _build(monkeypatch, reg, n, True)
    src = soa.layout.source()
    farm_mod = next(sl.spec.update.py_func.__module__ for sl in soa.layout.slots
                    if sl.spec.name == "farm")
    with open(sys.modules[farm_mod].__file__) as f:
        assert "the turbines by value" in f.read()
    assert src != old.layout.source() or soa.layout.nw != old.layout.nw
    inputs = island_inputs(soa, _wind(n, 8.0))
    r_new, r_old = simulate(soa, inputs, 8.0), simulate(old, island_inputs(old, _wind(n, 8.0)),
                                                         8.0)
    assert r_new.ok and r_old.ok
    np.testing.assert_array_equal(_bits(r_new.t), _bits(r_old.t))
    np.testing.assert_array_equal(_bits(r_new.x), _bits(r_old.x))
    np.testing.assert_array_equal(_bits(r_new.y), _bits(r_old.y))
    assert r_new.meta["integration"]["nfev"] == r_old.meta["integration"]["nfev"]
    # the derivative and every signal at a state off the trajectory
    lay_n, lay_o = soa.layout, old.layout
    x = r_new.x[:, -1] * (1.0 + 1e-3 * np.sin(np.arange(lay_n.nx)))
    u = np.array([r_new[nm][-1] for nm in soa.inputs], dtype=float)
    p = lay_n.pack_params(r_new.params)
    np.testing.assert_array_equal(p, lay_o.pack_params(r_old.params))
    dx_n, dx_o = np.empty(lay_n.nx), np.empty(lay_o.nx)
    soa.fast.rhs_c(x, u, p, np.zeros(lay_n.nw), dx_n)
    old.fast.rhs_c(x, u, p, np.zeros(lay_o.nw), dx_o)
    np.testing.assert_array_equal(_bits(dx_n), _bits(dx_o))
    assert np.ptp(dx_n[[lay_n.state_names.index(f"farm_t{k}_rotor_omega")
                        for k in range(1, n + 1)]]) > 0  # the turbines differ
    w_n, w_o = np.zeros(lay_n.nw), np.zeros(lay_o.nw)
    soa.fast.outputs(x, u, p, w_n)
    old.fast.outputs(x, u, p, w_o)
    np.testing.assert_array_equal(_bits(w_n[:lay_n.nsig]), _bits(w_o[:lay_o.nsig]))
    # the plain-Python layout (the linearisation's) calls the same kernels
    dx_py = np.empty(lay_n.nx)
    lay_n.rhs_into(x, u, p, np.zeros(lay_n.nw), dx_py)
    np.testing.assert_array_equal(_bits(dx_py), _bits(dx_n))


def _kernel(x, u, p, w):
    a = p[0]
    xs = x[1:3]
    w[0] = xs[0] / u[0] + a
    if a > 0.0:  # on a parameter: one branch for every block
        w[1] = math.exp(-w[0]) * xs[1]
    else:
        w[1] = 0.0
    b = w[1] if w[1] > 0.5 else 0.5 * p[1]  # per block
    w[2] = b - xs[1] / p[1]
    return 0


def _strided(x, u, p, w):
    w[0] = x[0:x.size - 1][0]  # a slice of run-time bounds
    return 0


def _whole(x, u, p, w):
    w[0] = np.sum(x)  # a block's array passed whole
    return 0


@pytest.mark.parametrize("a", [0.3, -0.3])
def test_soa_body_runs_each_block_as_its_own_statements(a):
    """The rewrite of a small kernel, run in plain Python for 5 blocks on their rows, gives
    each block's values bit for bit as the kernel on that block's arrays (a branch on a
    parameter, a branch per block, a local living across loops, a view of the state)."""
    n = 5
    body = soa_body(_kernel, {"x": 0, "u": 3, "w": 4}, n, 7)
    assert body is not None and body.rows >= 1
    text = "\n".join(["def f(p, t_):", *body.lines, "    return 0"])
    scope = {"math": math}
    exec(text, scope)  # noqa: S102 - the test's own generated text
    rng = np.random.default_rng(3)
    X = rng.uniform(0.5, 2.0, (n, 3))
    U = rng.uniform(0.5, 2.0, (n, 1))
    p = np.array([a, 1.7])
    t = np.zeros((7 + body.rows) * n)
    t[0:3 * n] = X.T.ravel()
    t[3 * n:4 * n] = U[:, 0]
    scope["f"](p, t)
    for k in range(n):
        w = np.zeros(3)
        _kernel(X[k], U[k], p, w)
        np.testing.assert_array_equal(_bits(t[4 * n + k:7 * n:n]), _bits(w))


def test_soa_body_refuses_what_it_does_not_know():
    """A slice of run-time bounds or a block's array passed whole: None (the farm then
    keeps its loop over the turbines)."""
    assert soa_body(_strided, {"x": 0, "u": 1, "w": 2}, 4, 3) is None
    assert soa_body(_whole, {"x": 0, "u": 1, "w": 2}, 4, 3) is None
