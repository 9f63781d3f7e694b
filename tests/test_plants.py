"""Plant blocks of the island and the black start, block by block:
static maps, limits, the equilibrium formula, and the linearisation against the transfer
function derived by hand from the docstring's equations."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from wtcontrol.models.plants.hydro import HydroParams, hydro_unit
from wtcontrol.models.plants.island import IslandParams, governor_integral
from wtcontrol.models.plants.syncgen import SyncGenParams, synchronous_generator

W = np.logspace(-2, 1.5, 25)  # [rad/s] from slower than any governor to past the servo


def _dx(sys, x, u):
    return np.asarray(sys.dynamics(0.0, np.asarray(x, float), np.asarray(u, float)))


def _y(sys, x, u):
    return np.asarray(sys.output(0.0, np.asarray(x, float), np.asarray(u, float)))


def _response(lin: ct.StateSpace, i_out: int, i_in: int, w: np.ndarray) -> np.ndarray:
    A, B, C, D = lin.A, lin.B, lin.C, lin.D
    n = A.shape[0]
    return np.array([(C[i_out] @ np.linalg.solve(1j * wk * np.eye(n) - A, B[:, i_in])
                      + D[i_out, i_in]) for wk in w])


# ------------------------------------------------------------------------------------------
# Hydro unit (Sec. 6.1): PD governor part, gate servo, water column
# ------------------------------------------------------------------------------------------
HP = HydroParams(rating=90.0, h_inertia=3.0)


def test_hydro_equilibrium_and_static_map() -> None:
    sys = hydro_unit(5, HP)
    p0 = 0.6
    x0, u0 = [0.0, p0, p0], [1.0, p0]
    np.testing.assert_allclose(_dx(sys, x0, u0), 0.0, atol=1e-15)
    # output: P = S (3 x_w - 2 g); E = H S
    np.testing.assert_allclose(_y(sys, x0, u0), [90.0 * p0, 3.0 * 90.0])
    np.testing.assert_allclose(_y(sys, [0.0, 0.5, 0.7], u0), [90.0 * (2.1 - 1.0), 270.0])


def test_hydro_gate_limits_rate_and_position() -> None:
    sys = hydro_unit(5, HP)
    # a large frequency drop: the gate opens at the rate limit, not faster
    dx = _dx(sys, [0.0, 0.5, 0.5], [0.9, 0.5])
    assert dx[1] == pytest.approx(HP.rate_open)
    dx = _dx(sys, [0.0, 0.5, 0.5], [1.1, 0.5])
    assert dx[1] == pytest.approx(-HP.rate_close)
    # at the position limit a command beyond it leaves the gate where it is (the command is
    # clipped before the servo), and the gate moves back as soon as the command does
    assert _dx(sys, [0.0, HP.g_max, HP.g_max], [0.9, 1.5])[1] == pytest.approx(0.0)
    assert _dx(sys, [0.0, HP.g_max, HP.g_max], [1.0, 0.5])[1] < 0.0
    # the water column is fed by the clipped gate
    assert _dx(sys, [0.0, 1.2, 1.0], [1.0, 1.0])[2] == pytest.approx(0.0)


def test_hydro_linearisation_matches_the_hand_transfer_function() -> None:
    """Delta P_h / Delta f = -S (K_p + K_d s/(1 + s T_d)) / (1 + s T_g)
    x (1 - T_w s)/(1 + 0.5 T_w s), and Delta P_h / Delta z_gov = S / (1 + s T_g) x the same
    water column (docstring of wtcontrol.models.plants.hydro)."""
    sys = hydro_unit(5, HP)
    p0 = 0.6
    lin = ct.linearize(sys, [0.0, p0, p0], [1.0, p0])
    s = 1j * W
    water = (1 - HP.t_w * s) / (1 + 0.5 * HP.t_w * s)
    servo = 1 / (1 + s * HP.t_g)
    pd = HP.kp + HP.kd * s / (1 + s * HP.t_d)
    np.testing.assert_allclose(_response(lin, 0, 0, W), -HP.rating * pd * servo * water,
                               rtol=1e-6)
    np.testing.assert_allclose(_response(lin, 0, 1, W), HP.rating * servo * water, rtol=1e-6)


def test_hydro_trip_input() -> None:
    sys = hydro_unit(2, HP, trips=True)
    # tripped: no power, no inertia on the island, the gate closes at the rate limit
    y = _y(sys, [0.0, 0.6, 0.6], [0.95, 0.6, 0.0])
    np.testing.assert_allclose(y, [0.0, 0.0])
    assert _dx(sys, [0.0, 0.6, 0.6], [0.95, 0.6, 0.0])[1] == pytest.approx(-HP.rate_close)


# ------------------------------------------------------------------------------------------
# Shared governor integral (the load-sharing rule)
# ------------------------------------------------------------------------------------------
IP = IslandParams()


def test_governor_integral_rate_limits_and_transfer_function() -> None:
    sys = governor_integral(IP)
    assert _dx(sys, [0.4], [1.0])[0] == pytest.approx(0.0)  # equilibrium at any z inside
    assert _dx(sys, [0.4], [0.99])[0] == pytest.approx(IP.ki * 0.01)
    # above z_max it is pulled back with t_aw (back-calculation, not a clamp)
    over = IP.z_max + 0.1
    assert _dx(sys, [over], [1.0])[0] == pytest.approx(-0.1 / IP.t_aw)
    assert _dx(sys, [over], [0.9])[0] == pytest.approx(IP.ki * 0.1 - 0.1 / IP.t_aw)
    # inside the limits: Delta z / Delta f = -K_i / s
    lin = ct.linearize(sys, [0.4], [1.0])
    np.testing.assert_allclose(_response(lin, 0, 0, W), -IP.ki / (1j * W), rtol=1e-9)


# ------------------------------------------------------------------------------------------
# Synchronous generator of the black start (Ch. 7)
# ------------------------------------------------------------------------------------------
SP = SyncGenParams()


def test_syncgen_equilibrium_and_limits() -> None:
    sys = synchronous_generator(SP)
    p0 = 0.4
    np.testing.assert_allclose(_dx(sys, [1.0, p0, p0], [p0]), 0.0, atol=1e-15)
    np.testing.assert_allclose(_y(sys, [1.0, p0, p0], [p0]), [1.0, p0])
    # governor output limited to p_max: the servo heads for p_max, not beyond
    dx = _dx(sys, [0.9, 1.5, 0.5], [0.5])
    assert dx[2] == pytest.approx((SP.p_max - 0.5) / SP.t_servo)
    # ... and the integral is pulled back towards the limit (back-calculation)
    p_gv = SP.kp * 0.1 + 1.5
    assert dx[1] == pytest.approx(SP.ki * 0.1 + (SP.p_max - p_gv) / SP.t_aw)


def test_syncgen_linearisation_matches_the_hand_transfer_function() -> None:
    """Delta omega / Delta P_e = -s (1 + s T) / (2 H T s^3 + 2 H s^2 + K_p s + K_i)."""
    sys = synchronous_generator(SP)
    p0 = 0.4
    lin = ct.linearize(sys, [1.0, p0, p0], [p0])
    s = 1j * W
    H, T, kp, ki = SP.h, SP.t_servo, SP.kp, SP.ki
    hand = -s * (1 + s * T) / (2 * H * T * s**3 + 2 * H * s**2 + kp * s + ki)
    np.testing.assert_allclose(_response(lin, 0, 0, W), hand, rtol=1e-6)
    # the closed governor loop is stable with the chosen gains (Routh: ki < kp / T)
    assert np.all(np.linalg.eigvals(lin.A).real < 0)
