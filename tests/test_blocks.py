"""Static maps, equilibria, limits and anti-windup of each block (Figs. 3.3, 3.6, 4.1-4.8)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wtcontrol.core.params import PitchParams, RegulatorParams, SetPointParams, SpeedParams
from wtcontrol.models.blocks import (
    c_regulator,
    f_regulator,
    p_regulator,
    pitch_controller,
    set_point,
    speed_controller,
    speed_reference,
)
from wtcontrol.models.plants import aerodynamics, converter, rotor


def upd(sys, x, u):
    return sys._rhs(0.0, np.asarray(x, float), np.asarray(u, float))


def out(sys, x, u):
    return sys._out(0.0, np.asarray(x, float), np.asarray(u, float))


# -- speed controller (Fig. 3.3, eq. 3.4) ----------------------------------------------------
def test_speed_reference_curve():
    a0, a1, a2 = SpeedParams().coefficients
    p = 0.3
    assert speed_reference(p) == pytest.approx(a0 + a1 * p + a2 * p * p)
    # reaches 1.0 pu at 0.478 pu (Sec. 5.1: "1.0 pu already from 0.5 pu power") and stays
    assert speed_reference(0.4779) < 1.0
    assert speed_reference(0.4781) == pytest.approx(1.0)
    assert np.all(speed_reference(np.linspace(0.48, 1.0, 50)) == 1.0)
    # lower limit omega_min at zero power (eq. 3.4 alone would give A0 = 0.42)
    assert speed_reference(0.0) == SpeedParams().omega_min
    # default curve (Sec. 3.6.1) reaches exactly 1 pu at 1 pu power
    assert speed_reference(1.0, SpeedParams.default_curve()) == pytest.approx(1.0, abs=1e-6)


def test_speed_controller_equilibrium_and_sign():
    s = speed_controller()
    p_g = 0.3
    w = speed_reference(p_g)
    x = [p_g / w, p_g]  # x_int = P/omega, p_f = P
    np.testing.assert_allclose(upd(s, x, [w, p_g, 0.0]), 0.0, atol=1e-12)
    y = out(s, x, [w, p_g, 0.0])
    assert y[1] == pytest.approx(0.0) and y[2] == pytest.approx(p_g)
    # overspeed raises the torque integral and the power order
    d = upd(s, x, [w + 0.01, p_g, 0.0])
    assert d[0] > 0 and d[1] > 0
    # P_aux adds to the power order
    assert upd(s, x, [w, p_g, 0.1])[1] == pytest.approx(0.1 / SpeedParams().t_filter)


@settings(max_examples=200, deadline=None)
@given(st.floats(-5, 5), st.floats(-5, 5), st.floats(0.3, 1.3), st.floats(0, 1.2))
def test_speed_power_order_limited_and_antiwindup(x_int, p_f, omega, p_g):
    s = speed_controller()
    sp = SpeedParams()
    y = out(s, [x_int, p_f], [omega, p_g, 0.0])
    assert sp.p_min <= y[2] <= sp.p_max
    # back-calculation pulls the integral back when the order is beyond the limit
    if p_f > sp.p_max + 1e-9 and abs(y[1]) < 1e-9:
        assert upd(s, [x_int, p_f], [omega, p_g, 0.0])[0] < 0


# -- pitch controller (Fig. 3.6, Sec. 6.3.1) --------------------------------------------------
HEAD = 0.5  # [pu] power-order headroom of a partial-load point (leak fully on)


def test_pitch_equilibrium_offset_and_sign():
    pp = PitchParams(beta0=3.3)
    s = pitch_controller(pp)
    np.testing.assert_allclose(upd(s, [0.0, 3.3], [0.0, 0.0, HEAD]), 0.0, atol=1e-12)
    assert out(s, [0.0, 3.3], [0.0, 0.0, HEAD])[0] == pytest.approx(3.3)
    # default beta0 = -1: the blades sit at beta_min = 0 (Sec. 3.7)
    assert out(pitch_controller(), [0.0, -1.0], [0.0, 0.0, HEAD])[0] == 0.0
    # overspeed raises the pitch command (and the integral)
    d = upd(s, [0.0, 3.3], [0.01, 0.0, HEAD])
    assert d[0] > 0 and d[1] > 0
    # beta_aux adds to the command
    assert upd(s, [0.0, 3.3], [0.0, 1.0, HEAD])[1] == pytest.approx(1.0 / pp.t_filter)


@settings(max_examples=200, deadline=None)
@given(st.floats(-40, 60), st.floats(-40, 60), st.floats(-0.5, 0.5), st.floats(-30, 30))
def test_pitch_limits_rate_and_integrator_limits(x_int, beta_f, domega, aux):
    pp = PitchParams(t_leak=0.0)
    s = pitch_controller(pp)
    beta = out(s, [x_int, beta_f], [domega, aux, HEAD])[0]
    assert pp.beta_min <= beta <= pp.beta_max
    d = upd(s, [x_int, beta_f], [domega, aux, HEAD])
    assert abs(d[1]) <= pp.rate_max + 1e-12  # rate limit
    # outside its own limits the integral is pulled back unless the input pushes harder
    if x_int > pp.int_max:
        assert d[0] == pytest.approx(pp.ki * domega - (x_int - pp.int_max) / pp.t_int)
    if x_int < pp.int_min:
        assert d[0] == pytest.approx(pp.ki * domega + (pp.int_min - x_int) / pp.t_int)


def test_pitch_integrator_may_go_negative_while_blades_sit_at_zero():
    # Sec. 6.3.1: with beta = 0 the PI output can be negative; inside [int_min, 0] the
    # integral is free and the blade stays at beta_min
    s = pitch_controller(PitchParams(t_leak=0.0))
    assert upd(s, [-3.0, -4.0], [0.0, 0.0, HEAD])[0] == 0.0
    assert out(s, [-3.0, -4.0], [0.0, 0.0, HEAD])[0] == 0.0


def test_sec_6_3_1_delay_kept_with_the_default_leak():
    """Sec. 6.3.1: with beta = 0 and the integral below -beta0, a positive domega must first
    integrate x_int up to -(beta0 + kp domega) before the blades pitch.  With the default
    leak (partial load, fully on) that delay is the solution of ki dw - x/t_leak = dx/dt:
    x(t) = x_inf + (x0 - x_inf) e^(-t/t_leak), x_inf = ki t_leak dw.  Simulated block vs
    that formula: the leak pulls x_int towards 0, not towards -beta0."""
    import control as ct

    pp = PitchParams(beta0=-1.0)
    s = pitch_controller(pp)
    x0, dw = -4.0, 0.002  # integral 3 deg below -beta0 = 1 deg; 0.2 % overspeed
    t = np.linspace(0.0, 200.0, 20001)
    u = np.vstack([np.full_like(t, dw), np.zeros_like(t), np.full_like(t, HEAD)])
    r = ct.input_output_response(s, t, u, X0=[x0, 0.0], solve_ivp_method="LSODA",
                                 solve_ivp_kwargs={"max_step": 0.01})
    beta, x_int = r.outputs[0], r.states[0]
    target = -(pp.beta0 + pp.kp * dw)  # 0.74 deg
    x_inf = pp.ki * pp.t_leak * dw
    t_cross = -pp.t_leak * np.log((target - x_inf) / (x0 - x_inf))  # 96.8 s
    assert 30.0 < t_cross < 200.0
    # the integral crosses -(beta0 + kp dw) when the formula says (the leak is towards 0)
    assert t[np.argmax(x_int >= target)] == pytest.approx(t_cross, abs=0.02)
    # until then the command is negative and the blades sit exactly at beta_min
    assert beta[t < t_cross].max() == 0.0
    assert beta[-1] > 0.0
    # without the leak (pure PI of Fig. 3.6) the delay is (target - x0) / (ki dw)
    r0 = ct.input_output_response(pitch_controller(pp.replace(t_leak=0.0)), t, u,
                                  X0=[x0, 0.0], solve_ivp_method="LSODA",
                                  solve_ivp_kwargs={"max_step": 0.01})
    t0_cross = t[np.argmax(r0.states[0] >= target)]
    assert t0_cross == pytest.approx((target - x0) / (pp.ki * dw), abs=0.02)
    # the leak pulls a negative integral up towards 0, so it shortens the delay (97 s
    # instead of 148 s here) but keeps it: beta stays at 0 until the integral crosses
    assert 0.5 * t0_cross < t_cross < t0_cross


def test_optional_antiwindup_tracks_command_limit():
    pp = PitchParams(antiwindup=1.0, t_leak=0.0)
    s = pitch_controller(pp)
    # command 40 deg > beta_max: tracking term pulls the integral down
    d = upd(s, [40.0 - pp.beta0, 30.0], [0.0, 0.0, HEAD])
    assert d[0] < 0


@pytest.mark.parametrize("head, share", [(0.5, 1.0), (0.02, 1.0), (0.01, 0.5), (0.0, 0.0),
                                         (-0.05, 0.0)])
def test_pitch_leak_gated_by_power_order_headroom(head, share):
    """The leak -x_int/t_leak acts only while the speed controller's power order has
    headroom P_head > 0, faded in over leak_band (0.02 pu): off at full load."""
    pp = PitchParams()
    assert pp.t_leak == 60.0 and pp.leak_band == 0.02
    d = upd(pitch_controller(pp), [6.0, 5.0], [0.0, 0.0, head])
    assert d[0] == pytest.approx(-6.0 / 60.0 * share, abs=1e-15)


# -- plants -----------------------------------------------------------------------------------
def test_aero_static_map_matches_eq_2_4():
    a = aerodynamics()
    y = out(a, [], [9.6, 1.0, 0.0])
    # 1.83 MW for one 3 MW turbine at 9.6 m/s (Sec. 7.2) = 0.595 pu of 3.075 MVA
    assert y[1] * 3.075 == pytest.approx(1.83, abs=0.005)
    assert y[3] == pytest.approx(80 / 9.6)
    assert y[0] == pytest.approx(y[1] / 1.0)
    # no NaN at zero inputs (python-control evaluates blocks with zero inputs)
    assert np.all(np.isfinite(out(a, [], [0.0, 0.0, 0.0])))


def test_rotor_and_converter_equilibria():
    r = rotor()
    assert upd(r, [0.9], [0.5 / 0.9, 0.5])[0] == pytest.approx(0.0, abs=1e-15)
    assert upd(r, [0.9], [1.0, 0.5])[0] > 0
    c = converter()
    assert upd(c, [0.4], [0.4])[0] == 0.0
    assert out(c, [0.4], [0.9])[0] == 0.4


# -- regulators (Figs. 4.1-4.8) -----------------------------------------------------------------
def test_freg_droop_signs():
    rp = RegulatorParams()
    f = f_regulator(rp)
    y = out(f, [0.99], [0.99])  # 49.5 Hz
    assert y[0] == pytest.approx(rp.k_fs * 0.01)  # power order raised
    assert y[1] == pytest.approx(-rp.k_fp * 0.01)  # pitch lowered
    off = out(f_regulator(RegulatorParams(pitch_on=0.0)), [0.99], [0.99])
    assert off[1] == 0.0 and off[0] == y[0]  # Sec. 6.6 switch


def test_preg_and_creg():
    rp = RegulatorParams()
    y = out(p_regulator(rp), [], [0.6, 0.5])  # P_g above the set point
    assert y[0] == pytest.approx(-rp.k_ps * 0.1) and y[1] == pytest.approx(rp.k_pp * 0.1)
    yc = out(c_regulator(rp), [0.99], [0.99, 0.6, 0.5])
    assert yc[0] == pytest.approx(rp.k_fs * 0.01 - rp.k_ps * 0.1)
    assert yc[1] == pytest.approx(-rp.k_fp * 0.01 + rp.k_pp * 0.1)


# -- variable set point (Fig. 4.5): the four rules ---------------------------------------------
@pytest.mark.parametrize(
    ("p_g", "p_set", "d", "moves"),
    [
        (0.60, 0.50, +0.005, "up"),  # P_g > P_set, dP/dt > 0: increased
        (0.60, 0.50, -0.005, "stay"),  # P_g > P_set, dP/dt < 0: unchanged
        (0.40, 0.50, -0.005, "down"),  # P_g < P_set, dP/dt < 0: decreased
        (0.40, 0.50, +0.005, "stay"),  # P_g < P_set, dP/dt > 0: unchanged
    ],
)
def test_set_point_rules(p_g, p_set, d, moves):
    sp = SetPointParams()
    s = set_point(sp)
    x = [p_g, d, p_set]  # washout state = P_g so the raw derivative is 0; d_f = d
    rate = upd(s, x, [p_g])[2]
    if moves == "stay":
        assert abs(rate) < 1e-6 * abs(d)
    else:
        # |D| = 0.005 lies between d_1 = 0.002 and d_2 = 0.006; each side has its level
        k = sp.k_mid if moves == "up" else sp.k_fall_mid
        assert rate == pytest.approx(k * d, rel=0.05)
        assert np.sign(rate) == (1 if moves == "up" else -1)


def test_set_point_gain_three_levels_and_limit():
    sp = SetPointParams()
    s = set_point(sp)
    slow = upd(s, [0.6, 0.0005, 0.5], [0.6])[2] / 0.0005
    fast = upd(s, [0.6, 0.5, 0.5], [0.6])[2] / sp.d_max  # D limited to d_max
    assert slow == pytest.approx(sp.k_slow, rel=0.02)
    assert fast == pytest.approx(sp.k_fast, rel=0.02)
    # equilibrium: constant P_g, any P_set stays (P_set(0) = P_g(0))
    np.testing.assert_allclose(upd(s, [0.5, 0.0, 0.5], [0.5]), 0.0, atol=1e-15)


def test_set_point_falling_side_follows_drops_fully():
    """Sec. 4.2.1: on a steep drop (D at d_min) P_set falls with P_g at
    k_fall_fast = 1, while a steep rise is still followed at k_fast = 0.3 only."""
    sp = SetPointParams()
    s = set_point(sp)
    assert (sp.k_fall_slow, sp.k_fall_mid, sp.k_fall_fast) == (1.0, 1.0, 1.0)
    fall = upd(s, [0.4, -0.5, 0.5], [0.4])[2] / sp.d_min  # D limited to d_min
    rise = upd(s, [0.6, 0.5, 0.5], [0.6])[2] / sp.d_max
    assert fall == pytest.approx(sp.k_fall_fast, rel=0.02)
    assert rise == pytest.approx(sp.k_fast, rel=0.02)


@pytest.mark.parametrize("scratch, match", [(-1, "integer >= 0"), (1.5, "integer >= 0"),
                                            (True, "integer >= 0"), (2, "has none")])
def test_block_spec_rejects_a_bad_scratch_count(scratch, match):
    """BlockSpec.scratch sizes a slice of the fused work vector: a negative or fractional
    count, or work values for an update kernel the block does not have, is an error naming
    the block (a negative count would otherwise shift every later block's slots)."""
    from wtcontrol.engine.spec import BlockSpec

    kw = dict(name="odd", output=lambda x, u, p, y: None, states=(), inputs=("f",),
              outputs=("P_ref",), param_keys=(), feedthrough=True)
    upd = None if match == "has none" else (lambda x, u, p, dx: None)
    with pytest.raises(ValueError, match=rf"'odd'.*{match}"):
        BlockSpec(update=upd, scratch=scratch, **kw)
    assert BlockSpec(update=upd, scratch=0, **kw).scratch == 0


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                 st.sampled_from([0.0, -0.0, 5e-324, -5e-324, 36.7, -36.7, 40.0, -40.0,
                                  745.2, -745.2])))
def test_sigmoid_pair_is_the_two_sigmoids_bit_for_bit(z):
    """The set point's gates share one exp per pair (sigmoid_pair): the same floats as
    sigmoid(z) and sigmoid(-z), compiled and plain, NaN for NaN (its sign bit aside)."""
    from wtcontrol.models.blocks.common import sigmoid, sigmoid_pair

    for pair, sig in ((sigmoid_pair, sigmoid),
                      (sigmoid_pair.py_func, getattr(sigmoid, "py_func", sigmoid))):
        got, want = np.array(pair(z)), np.array([sig(z), sig(-z)])
        if np.isnan(z):  # a NaN's sign bit may differ: NaN both
            assert np.isnan(got).all() and np.isnan(want).all()
        else:
            assert got.tobytes() == want.tobytes()


_EDGES = [0.0, -0.0, 5e-324, -5e-324, 1e-300, -1e-300, 1.0, -1.0, 0.2, 40.0,
          np.inf, -np.inf, np.nan]


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(_EDGES)),
       st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(_EDGES)))
def test_quotient_is_the_division_bit_for_bit(num, den):
    """quotient skips only divisions whose value it knows (a zero over a positive): the
    same float as num / den, signed zeros included, compiled and plain."""
    from wtcontrol.models.blocks.common import quotient

    with np.errstate(all="ignore"):
        want = np.float64(num) / np.float64(den)
    plain = getattr(quotient, "py_func", quotient)
    for q in (quotient, plain):
        if den == 0.0 and q is plain:  # Python's division by zero
            with pytest.raises(ZeroDivisionError):
                q(num, den)
            continue
        # compiled: numba's numpy error model (wtcontrol.runtime.jit.OPTIONS), IEEE 754's
        # signed infinity or NaN for a zero divisor, as numpy's division gives
        got = np.float64(q(num, den))
        if np.isnan(want):  # a NaN's sign bit may differ: NaN both
            assert np.isnan(got)
        else:
            assert got.tobytes() == want.tobytes()


def _softplus_reference(x, s):
    # the c_p floor as written before its shortcut (wtcontrol.models.aero._softplus)
    r = x / s
    if r > 40.0:
        return x
    if x > 0.0:
        return x + s * math.log1p(math.exp(-r))
    return s * math.log1p(math.exp(r))


@settings(max_examples=300, deadline=None)
@given(st.floats(1e-6, 1.0), st.floats(-1.0, 2.0), st.integers(-4, 4))
def test_softplus_shortcut_is_the_quotient_test(s, x, ulps):
    """The c_p floor's shortcut (x > 40.000000001 s instead of x / s > 40) takes the same
    branch and gives the same float as the quotient test, also a few ulp around the
    threshold x = 40 s, compiled and plain."""
    from wtcontrol.models.aero import _softplus

    xs = [x, 40.0 * s]
    for _ in range(abs(ulps)):
        xs.append(np.nextafter(xs[-1], np.inf if ulps > 0 else -np.inf))
    xs.append(40.000000001 * s)
    for xv in map(float, xs):
        want = _softplus_reference(xv, s)
        for f in (_softplus, getattr(_softplus, "py_func", _softplus)):
            assert np.float64(f(xv, s)).tobytes() == np.float64(want).tobytes()


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 1.2), st.floats(0.0, 1.2), st.floats(-0.6, 0.6))
def test_set_point_rate_is_the_four_gate_formula(p_g, p_set, d):
    """setpoint_rate with its gates in pairs equals the rule written with four separate
    gates (Fig. 4.5, the P_g - P_set and D conditions and their negations), bit for bit."""
    from wtcontrol.models.blocks.common import sigmoid
    from wtcontrol.models.blocks.power import setpoint_rate

    sp = SetPointParams()
    p = np.array([float(v) for v in sp.to_params().values()])  # in field order
    sig = getattr(sigmoid, "py_func", sigmoid)
    d_1, d_2, k_slow, k_mid, k_fast, k_fall_slow = p[4], p[5], p[6], p[7], p[8], p[9]
    k_fall_mid, k_fall_fast, eps_p, eps_d = p[10], p[11], p[12], p[13]
    s1, s2 = sig((abs(d) - d_1) / eps_d), sig((abs(d) - d_2) / eps_d)
    k_up = k_slow + (k_mid - k_slow) * s1 + (k_fast - k_mid) * s2
    k_dn = k_fall_slow + (k_fall_mid - k_fall_slow) * s1 + (k_fall_fast - k_fall_mid) * s2
    up = sig((p_g - p_set) / eps_p) * sig(d / eps_d)
    down = sig((p_set - p_g) / eps_p) * sig(-d / eps_d)
    want = d * (k_up * up + k_dn * down)
    assert setpoint_rate(p_g, p_set, d, p) == want
