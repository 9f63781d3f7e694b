"""numba's numpy error model in every compiled function (``wtcontrol.runtime.jit.OPTIONS``).

A float division by zero inside compiled code gives the IEEE 754 infinity or NaN instead of
raising ``ZeroDivisionError``: the compiled integrators then reject the step, shrink it and
report a solver failure at the time they reached, in their status and the run's events --
never an exception without a time, and never a loop without end (a step gone NaN is a
failure too).  For a non-zero divisor the floats are those of Python's division.
"""

from __future__ import annotations

import numpy as np
import pytest

from wtcontrol.runtime.jit import JIT, OPTIONS

pytestmark = pytest.mark.skipif(not JIT, reason="the error model is numba's (JIT on)")


def test_every_compiled_function_uses_numpys_error_model():
    from wtcontrol.engine.integrators.bs23 import bs23
    from wtcontrol.models.blocks.common import quotient

    assert OPTIONS["error_model"] == "numpy"
    assert quotient.targetoptions["error_model"] == "numpy"
    assert bs23.dispatcher.targetoptions["error_model"] == "numpy"


def _zero_over_zero_at(t_zero):
    """A right-hand side dx = (u - u) / max(u, 0): zero while the input u = 1 - t / t_zero
    is positive, 0 / 0 = NaN from t_zero on."""
    import numba

    from wtcontrol.engine.signatures import RHS_SIG

    @numba.njit(RHS_SIG, **{**OPTIONS, "cache": False})
    def rhs(x, u, p, w, dx):
        dx[0] = (u[0] - u[0]) / max(u[0], 0.0)
        return 0

    tu = np.arange(0.0, 2.0 * t_zero + 1.0)
    U = (1.0 - tu / t_zero)[None, :].copy()
    return rhs, tu, U


@pytest.mark.parametrize("method", ["bs23", "dp5", "ros34pw2"])
def test_a_division_by_zero_is_a_solver_failure_at_its_time(method):
    from wtcontrol.engine.integrators.bs23 import bs23
    from wtcontrol.engine.integrators.dp5 import dp5
    from wtcontrol.engine.integrators.rosenbrock import ros34pw2

    integ = {"bs23": bs23, "dp5": dp5, "ros34pw2": ros34pw2}[method]
    t_zero = 3.0  # [s]: u = 0 from here on
    rhs, tu, U = _zero_over_zero_at(t_zero)
    t_eval = np.linspace(0.0, 6.0, 7)
    X_out = np.zeros((1, t_eval.size))
    x_end, x_ev = np.zeros(1), np.zeros(1)
    none_i, none_f = np.zeros(0, np.int64), np.zeros(0)
    status, n_out, t, ev, t_ev, *_ = integ(
        rhs, 0.0, 6.0, np.zeros(1), tu, U, np.zeros(0), np.zeros(0), t_eval, 1e-5, 1e-6,
        0.5, 10.0 if method == "ros34pw2" else 1e-3, none_i, none_i, none_f, none_f, X_out,
        x_end, x_ev)
    # stopped at (or a few rounding steps of t before) t_zero: a NaN state was never
    # accepted
    assert status == -1 and ev == -1
    assert t_zero - 1e-6 < t <= t_zero
    assert x_end[0] == 0.0 and n_out == 3 and not X_out[0, :n_out].any()


def _unchecked(asm, monkeypatch):
    """The system with its parameter check bypassed: a zero converter time constant is
    out of its declared range (test_a_zero_time_constant_is_rejected_up_front), so only
    this way does it reach the kernels, standing for a value no declared range rules out
    (a user regulator's own division, say)."""
    monkeypatch.setattr(asm, "check_params", lambda p: {**asm.params, **(p or {})})
    return asm


def test_a_zero_time_constant_is_rejected_up_front():
    from wtcontrol.core.params import ParameterError
    from wtcontrol.models.island import build_island, island_inputs
    from wtcontrol.simulation import simulate

    asm = build_island(regulator="f-reg")
    with pytest.raises(ParameterError, match=r"conv_t_conv = 0\.0 s is out of range \[0\.001, 5\]"):
        simulate(asm, island_inputs(asm, 9.0), 10.0, params={"conv_t_conv": 0.0})


def test_simulate_reports_it_with_the_time_and_the_reason(monkeypatch):
    from wtcontrol.models.island import build_island, island_inputs
    from wtcontrol.simulation import simulate

    asm = _unchecked(build_island(regulator="f-reg"), monkeypatch)
    # a zero converter time constant: its update divides by zero (the python error model
    # raised ZeroDivisionError out of simulate, with no time and no status)
    res = simulate(asm, island_inputs(asm, 9.0), 10.0, params={"conv_t_conv": 0.0})
    assert res.status == "solver failed" and not res.success
    (event,) = res.events
    assert event["kind"] == "solver failed" and event["t"] == 0.0
    assert "BS23" in event["message"] and "not finite" in event["message"]


@pytest.mark.parametrize("path", ["fused", "interconnect"])
def test_the_python_control_paths_raise_it_with_the_block_and_time(path, monkeypatch):
    from wtcontrol.engine.spec import NonFiniteError
    from wtcontrol.models.island import build_island, island_inputs
    from wtcontrol.simulation import simulate

    asm = _unchecked(build_island(regulator="f-reg"), monkeypatch)
    with pytest.raises(NonFiniteError, match=r"not finite at t = 0 s .*division by zero"):
        simulate(asm, island_inputs(asm, 9.0), 10.0, path=path, params={"conv_t_conv": 0.0})
    # an ArithmeticError, as the ZeroDivisionError of Python's division
    assert issubclass(NonFiniteError, ArithmeticError)
