"""The step loop's shared pieces of ``wtcontrol.engine.integrators.common``.

* the step-size controller gives, bit for bit, the formulas the methods' loops use:
  Hairer's dopri5 PI factor (exponent -0.2 + 0.75 beta) and BS23's (-1/3 + 0.75 beta),
  which those loops write out, and SciPy's elementary factor of ROS34PW2 (0.9 err^-1/3,
  0.2-5), which calls it -- the golden traces rest on that;
* the error norm's term and the retried step after a rejection;
* steps end on the input samples: cut at the sample;
* the monitor bisection and the output samples on a dense output that is exact for the
  test's trajectory (the cubic Hermite interpolant of a cubic), with the compiled kernels;
* BS23's stage inputs from the transposed record: held at the first and last samples
  outside the record, linear between samples, whichever interval the search starts at.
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


def test_reject_factor_retries_smaller():
    for err in (1.0, 1.5, 40.0, 1e30):
        for order, expo in ((4.0, -0.2), (2.0, -1.0 / 3.0)):
            f = common.reject_factor(err, order)
            assert f == max(0.2, 0.9 * err ** expo) and 0.2 <= f < 1.0


def test_scaled_square_is_scipys_norm_term():
    rng = np.random.default_rng(3)
    for e, a, b in rng.normal(size=(500, 3)).tolist():
        q = e / (1e-6 + max(abs(a), abs(b)) * 1e-5)
        # compiled, ``** 2`` is a product (the loops it serves are compiled too)
        assert common.scaled_square(e, a, b, 1e-5, 1e-6) == pytest.approx(q * q, rel=1e-15)


def test_steps_end_on_the_input_samples():
    tu = np.array([0.0, 1.0, 2.0, 3.0])
    # the step across the sample 1.0 ends on it; one before it is left as it is
    assert common.end_on_sample(0.3, 0.5, 3.0, tu, 1) == 0.8
    assert common.end_on_sample(0.7, 0.5, 3.0, tu, 1) == 1.0
    assert common.end_on_sample(2.9, 0.5, 3.0, tu, 4) == 3.0  # t1
    assert common.next_sample(1, 1.0, 1e-15, tu) == 2
    assert common.next_sample(0, 0.5, 1e-15, tu) == 1


def test_step_end_locates_the_crossing_and_fills_the_outputs():
    # x(t) = (t^3 - 0.5, 2 t) over a step [0, 1]: the cubic Hermite interpolant of the
    # step's ends is exact, so the falling-to-rising crossing of x0 = 0 is at 0.5^(1/3)
    x = np.array([-0.5, 0.0])
    xn = np.array([0.5, 2.0])
    f0 = np.array([0.0, 2.0])
    f1 = np.array([3.0, 2.0])
    t_eval = np.array([0.25, 0.5, 0.75, 0.9])
    X_out = np.zeros((2, t_eval.size))
    tu = np.array([0.0, 1.0])
    U = np.zeros((1, 2))
    u = np.zeros(1)
    kind = np.array([0], dtype=np.int64)
    idx = np.array([0], dtype=np.int64)
    thr = np.array([0.0])
    g_old = np.array([-0.5])
    for direction, fires in ((1.0, True), (-1.0, False)):
        g_old[0] = -0.5
        ev, th_ev, t_stop, k_out = common.hermite_step_end(
            0.0, 1.0, 1.0, x, xn, f0, f1, tu, U, u, kind, idx, thr, np.array([direction]),
            g_old, t_eval, 0, X_out)
        assert g_old[0] == 0.5
        if fires:
            t_cross = 0.5 ** (1.0 / 3.0)
            assert ev == 0 and abs(t_stop - t_cross) < 1e-15 and t_stop == th_ev
            assert abs(common.hermite(0, th_ev, 1.0, x, xn, f0, f1)) < 1e-14
            assert k_out == 3  # 0.25, 0.5, 0.75 before the event at 0.794 s
        else:
            assert ev == -1 and th_ev == 2.0 and t_stop == 1.0 and k_out == 4
        tt = t_eval[:k_out]
        np.testing.assert_allclose(X_out[:, :k_out], [tt ** 3 - 0.5, 2 * tt], rtol=0,
                                   atol=1e-15)


def test_interp_rows_interpolate_the_record():
    """The input interpolation of the output grid and of DP5, ROS34PW2 and scipy's methods
    (:func:`wtcontrol.engine.interp.interp_rows`, and from a hint ``interp_rows_from``) is
    numpy's linear interpolation, held outside the record."""
    from wtcontrol.engine.interp import interp_rows, interp_rows_from

    tu = np.array([0.0, 1.0, 2.5, 4.0])
    U = np.array([[1.0, 3.0, -2.0, 5.0], [0.5, 0.25, 8.0, -1.0], [7.0, 7.0, 0.0, 2.0]])
    out = np.empty(3)
    for t in (-1.0, 0.0, 0.4, 1.0, 1.7, 2.5, 3.9, 4.0, 6.0):
        want = np.array([np.interp(t, tu, row) for row in U])
        interp_rows(t, tu, U, out)
        np.testing.assert_allclose(out, want, rtol=0, atol=1e-15, err_msg=f"t={t}")
        for lo in (0, 1, 2, 3):
            interp_rows_from(lo, t, tu, U, out)
            np.testing.assert_allclose(out, want, rtol=0, atol=1e-15, err_msg=f"t={t}, lo={lo}")


def test_bs23_stage_inputs_interpolate_the_record():
    import numba

    from wtcontrol.engine.integrators import bs23

    @numba.njit
    def copy_inputs(x, u, p, w, dx):
        for i in range(dx.size):
            dx[i] = u[i]

    tu = np.array([0.0, 1.0, 2.5, 4.0])
    U = np.array([[1.0, 3.0, -2.0, 5.0], [0.5, 0.25, 8.0, -1.0], [7.0, 7.0, 0.0, 2.0]])
    UT = np.ascontiguousarray(U.T)
    x, p, w = np.zeros(3), np.zeros(1), np.zeros(1)
    u, dx = np.empty(3), np.empty(3)
    for t in (-1.0, 0.0, 0.4, 1.0, 1.7, 2.5, 3.9, 4.0, 6.0):
        want = np.array([np.interp(t, tu, row) for row in U])  # held outside the record
        for lo in (0, 1, 2, 3):  # the previous stage's interval, searched on from there
            bs23._rhs_at(lo, copy_inputs, t, x, tu, UT, p, w, u, dx)
            np.testing.assert_allclose(dx, want, rtol=0, atol=1e-15, err_msg=f"t={t}, lo={lo}")
