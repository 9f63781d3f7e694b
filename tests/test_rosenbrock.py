"""The compiled Rosenbrock-W integrator ROS34PW2 of the fast path."""

from __future__ import annotations

import numpy as np
import pytest

import wtcontrol as wt
from wtcontrol.engine.integrators.rosenbrock import (
    ROS_ALPHA,
    ROS_B,
    ROS_BHAT,
    ROS_GAMMA,
    ROS_GAMMA_MATRIX,
)
from wtcontrol.simulation import SolverPolicy

ROS = SolverPolicy(method="ROS34PW2", rtol=1e-5, atol=1e-7)
REF = SolverPolicy(method="DOP853", rtol=1e-10, atol=1e-12)


def test_tableau_order_conditions() -> None:
    """Consistency check of the typed-in coefficients: the Rosenbrock order conditions up to
    order 3 for b and order 2 for the embedded b^ (Hairer & Wanner II, Table IV.7.1)."""
    g = ROS_GAMMA
    beta = ROS_ALPHA + ROS_GAMMA_MATRIX - np.diag(np.diag(ROS_GAMMA_MATRIX))
    alpha_i, beta_i = ROS_ALPHA.sum(axis=1), beta.sum(axis=1)
    for b, order in ((ROS_B, 3), (ROS_BHAT, 2)):
        assert b.sum() == pytest.approx(1.0, abs=1e-14)
        assert b @ beta_i == pytest.approx(0.5 - g, abs=1e-14)
        if order == 3:
            assert b @ alpha_i**2 == pytest.approx(1 / 3, abs=1e-14)
            assert b @ (beta @ beta_i) == pytest.approx(1 / 6 - g + g * g, abs=1e-14)
    assert b @ alpha_i**2 != pytest.approx(1 / 3, abs=1e-3)  # the embedded one is order 2


def test_island_with_wind_within_the_accuracy_bound() -> None:
    """600-s island in the normal reference wind with a load step: frequency within 1 mHz
    of DOP853 at rtol 1e-10 (bench_accuracy.py measured 0.006-0.013 mHz at rtol 1e-5; the
    assertion keeps the issue's bound with room for other platforms)."""
    asm = wt.build_island(regulator="f-reg")
    p0 = asm.meta["p_load_MW"]
    inputs = wt.island_inputs(asm, wt.reference_series("normal"),
                              {"steps": [(0.0, p0), (300.0, p0 + 5.0)]})
    prm = {"pitch_beta0": 3.3}
    ref = wt.simulate(asm, inputs, 600.0, params=prm, policy=REF)
    ros = wt.simulate(asm, inputs, 600.0, params=prm, policy=ROS)
    assert ros.ok
    assert np.max(np.abs(ros["f_Hz"] - ref["f_Hz"])) < 1e-3
    assert np.max(np.abs(ros["P_wind"] - ref["P_wind"])) < 0.001 * 61.5


def test_step_not_limited_by_stability() -> None:
    """The point of a linearly implicit step: where nothing changes the step is set by
    accuracy, not by the ~25-45 rad/s converter and filter modes that hold DP5 to ~0.1 s
    even at rest.  (During transients ROS34PW2 at rtol 1e-5 takes steps of a few
    hundredths of a second -- measured, see bench_accuracy.py -- which is why it is not
    the default.)"""
    asm = wt.build_turbine()
    res = wt.simulate(asm, {"v": 8.0}, 600.0, policy=ROS)
    dp5 = wt.simulate(asm, {"v": 8.0}, 600.0)
    assert res.meta["integration"]["steps"] < 100 < 3000 < dp5.meta["integration"]["steps"]
    np.testing.assert_allclose(res["omega"], dp5["omega"], atol=1e-9)


def test_monitor_located_like_dp5() -> None:
    asm = wt.build_turbine()
    prm = {"speed_p_min": 0.8}  # a power order the wind cannot give: the rotor stalls
    dp5 = wt.simulate(asm, {"v": 8.0}, 120.0, params=prm)
    ros = wt.simulate(asm, {"v": 8.0}, 120.0, params=prm, policy=ROS)
    assert ros.status == dp5.status == "stall"
    assert ros.events[0]["t"] == pytest.approx(dp5.events[0]["t"], abs=0.01)
    assert ros.t[-1] == pytest.approx(ros.events[0]["t"])
