"""The step loop's shared pieces of ``wtcontrol.engine.integrators.common``.

* the step-size controller gives, bit for bit, the formulas each method wrote in its own
  loop before they were shared: Hairer's dopri5 PI factor (exponent -0.2 + 0.75 beta),
  BS23's (-1/3 + 0.75 beta), SciPy's elementary factor of ROS34PW2 (0.9 err^-1/3, 0.2-5)
  and the factors after a rejection -- the golden traces rest on that;
* steps end on the input samples: cut at the sample, or equal steps that land on it;
* the monitor bisection and the output samples on a dense output that is exact for the
  test's trajectory (the cubic Hermite interpolant of a cubic), with the compiled kernels.
"""

from __future__ import annotations

import numpy as np
import pytest

from wtcontrol.engine.integrators import common
from wtcontrol.engine.integrators.common import PI_BETA


def _errs():
    rng = np.random.default_rng(5)
    return np.r_[0.0, 1e-300, rng.uniform(0.0, 1.0, 2000), 10.0 ** rng.uniform(-14, 0, 2000),
                 np.nextafter(1.0, 0.0)]


@pytest.mark.parametrize("rejected", [False, True])
def test_step_factor_is_each_methods_own_formula(rejected):
    step_factor = common.step_factor
    for err in _errs():
        for err_old in (1e-4, 3e-3, 0.5, np.nextafter(1.0, 0.0)):
            for order, expo in ((4.0, -0.2), (2.0, -1.0 / 3.0)):
                if err == 0.0:
                    want = 10.0
                else:
                    want = min(10.0, max(0.2, 0.9 * err ** (expo + 0.75 * PI_BETA)
                                         * err_old ** PI_BETA))
                if rejected:
                    want = min(1.0, want)
                got = step_factor(err, err_old, rejected, order, PI_BETA, 10.0)
                assert got == want, (err, err_old, order)
        # ROS34PW2: SciPy's elementary controller, factors 0.2-5
        want = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err ** (-1.0 / 3.0)))
        if rejected:
            want = min(1.0, want)
        assert step_factor(err, 1.0, rejected, 2.0, 0.0, 5.0) == want, err


def test_pi_control_accepts_below_one_and_retries_smaller():
    hh = 0.07
    for err in _errs()[1:]:
        ok, h, err_old = common.pi_control(err, 0.01, hh, False, 4.0, 10.0)
        assert ok and h == hh * common.step_factor(err, 0.01, False, 4.0, PI_BETA, 10.0)
        assert err_old == max(err, 1e-4)
    for err in (1.0, 1.5, 40.0, 1e30):
        ok, h, err_old = common.pi_control(err, 0.01, hh, False, 4.0, 10.0)
        assert not ok and err_old == 0.01
        assert h == hh * max(0.2, 0.9 * err ** -0.2) and h < hh
    for err in (np.inf, np.nan):
        ok, h, _ = common.pi_control(err, 0.01, hh, False, 2.0, 10.0)
        assert not ok and h == 0.2 * hh


def test_steps_end_on_the_input_samples():
    tu = np.array([0.0, 1.0, 2.0, 3.0])
    # cut: the step across the sample 1.0 ends on it; one before it is left as it is
    assert common.end_on_sample(0.3, 0.5, 3.0, tu, 1, False) == 0.8
    assert common.end_on_sample(0.7, 0.5, 3.0, tu, 1, False) == 1.0
    assert common.end_on_sample(2.9, 0.5, 3.0, tu, 4, False) == 3.0  # t1
    # equal: the steps from 0.3 to the sample are made equal and the last lands on it
    t, n = 0.3, 0
    while t < 1.0:
        t_new = common.end_on_sample(t, 0.3, 3.0, tu, 1, True)
        assert t_new - t <= 0.3
        assert t_new - t == pytest.approx(0.7 / 3.0, rel=1e-12)
        t, n = t_new, n + 1
    assert t == 1.0 and n == 3
    assert common.next_sample(1, 1.0, 1e-15, tu) == 2


def test_step_end_locates_the_crossing_and_fills_the_outputs():
    # x(t) = (t^3 - 0.5, 2 t) over a step [0, 1]: the cubic Hermite interpolant of the
    # step's ends is exact, so the falling-to-rising crossing of x0 = 0 is at 0.5^(1/3)
    x = np.array([-0.5, 0.0])
    xn = np.array([0.5, 2.0])
    f0 = np.array([0.0, 2.0])
    f1 = np.array([3.0, 2.0])
    t_eval = np.array([0.25, 0.5, 0.75, 0.9])
    X_out = np.zeros((2, t_eval.size))
    x_event = np.zeros(2)
    x_end = np.zeros(2)
    tu = np.array([0.0, 1.0])
    U = np.zeros((1, 2))
    u = np.zeros(1)
    kind = np.array([0], dtype=np.int64)
    idx = np.array([0], dtype=np.int64)
    thr = np.array([0.0])
    g_old = np.array([-0.5])
    for direction, fires in ((1.0, True), (-1.0, False)):
        g_old[0] = -0.5
        ev, t_stop, k_out = common.step_end(
            common.hermite_dense, (xn, f0, f1), 0.0, 1.0, 1.0, x, xn, tu, U, u, kind, idx,
            thr, np.array([direction]), g_old, t_eval, 0, X_out, x_event, x_end)
        assert g_old[0] == 0.5
        if fires:
            t_cross = 0.5 ** (1.0 / 3.0)
            assert ev == 0 and abs(t_stop - t_cross) < 1e-15
            assert abs(x_event[0]) < 1e-14 and x_event[1] == pytest.approx(2 * t_cross)
            assert np.array_equal(x_end, x_event)
            assert k_out == 3  # 0.25, 0.5, 0.75 before the event at 0.794 s
        else:
            assert ev == -1 and t_stop == 1.0 and k_out == 4
        tt = t_eval[:k_out]
        np.testing.assert_allclose(X_out[:, :k_out], [tt ** 3 - 0.5, 2 * tt], rtol=0,
                                   atol=1e-15)
