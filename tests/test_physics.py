"""The model against physics derived by hand (the swing equation of the island, Sec. 6.1 and
Table 6.1; the load damping; the pitch rate limit of Fig. 3.6), not against another path
through the same kernels.

Island bus (``wtcontrol.models.plants.island``)::

    2 E_k f df/dt = sum P_h + P_wind - P_load (1 + D (f - 1))       [MW, f in pu]

so right after a load step dP, with every other power still where it was and f = 1,
df/dt = -dP / (2 E_k) [pu/s] = -50 dP / (2 E_k) [Hz/s]:

* 22 %: E_k = sum H_i S_i = 2 (25 + 26 + 27 + 27) + 3 (90 + 90) = 750 MWs; 5 MW -> -0.1667 Hz/s;
* 36 % (G2, G5 out): 2 (25 + 27 + 27) + 3 x 90 = 428 MWs; 5 MW -> -0.2921 Hz/s.

A tripped unit takes its kinetic energy with it: losing G5 (90 MVA, H = 3 s) leaves 480 MWs.
With frequency-dependent load and the governors off, dP_load -> f is the first-order lag
df/dP = -1 / (2 E_k s + D P_load) and the frequency settles at df = -dP / (D P_load).
"""

from __future__ import annotations

import numpy as np
import pytest

from wtcontrol.core.params import PitchParams
from wtcontrol.models.island import TABLE_6_1, build_island, island_case, island_inputs
from wtcontrol.simulation import SolverPolicy, simulate

TIGHT = SolverPolicy(rtol=1e-9, atol=1e-11)
V = 8.0  # [m/s] partial load: the MPPT farm's power does not see the frequency
DP = 5.0  # [MW]
T_STEP = 10.0  # [s]
#: every governor off: no proportional, derivative or (shared) integral action
NO_GOVERNORS = {"isl_ki": 0.0, **{f"h{i}_{k}": 0.0 for i in range(1, 7) for k in ("kp", "kd")}}


def _step(asm, dp=DP, t_end=T_STEP + 0.2, dt=1e-3, params=None, **inputs):
    p0 = asm.meta["p_load_MW"]
    t_out = np.concatenate([np.arange(0.0, T_STEP, 0.5), T_STEP + np.arange(0.0, t_end - T_STEP
                                                                            + 1e-9, dt)])
    ins = island_inputs(asm, V, {"steps": [(0.0, p0), (T_STEP, p0 + dp)]}, **inputs)
    res = simulate(asm, ins, t_end, t_out=t_out, policy=TIGHT, params=params)
    assert res.ok, res.summary_line()
    return res


def _initial_rocof(res, window=1e-3):
    """[Hz/s] the mean slope over the first ``window`` seconds after the step."""
    k = int(np.searchsorted(res.t, T_STEP - 1e-12))
    j = int(np.searchsorted(res.t, T_STEP + window - 1e-12))
    return (res["f_Hz"][j] - res["f_Hz"][k]) / (res.t[j] - res.t[k])


def test_kinetic_energy_of_the_two_cases_from_the_unit_data():
    assert sum(h * s for s, h in TABLE_6_1.values()) == pytest.approx(750.0)
    assert sum(TABLE_6_1[i][0] * TABLE_6_1[i][1] for i in (1, 3, 4, 6)) == pytest.approx(428.0)
    assert island_case("36%").kinetic_energy_MWs == pytest.approx(428.0)


@pytest.mark.parametrize("case, ek, rocof", [("22%", 750.0, -0.1667), ("36%", 428.0, -0.2921)])
def test_initial_rocof_after_a_load_step_is_dp_over_2ek(case, ek, rocof):
    """-50 dP / (2 E_k) Hz/s over the first millisecond (measured within 3e-6 relative;
    1e-4 allowed: the governors' derivative part and the water column act from the first
    instant, but on a frequency that has moved by only 0.2 mHz)."""
    assert -50.0 * DP / (2.0 * ek) == pytest.approx(rocof, abs=5e-5)
    res = _step(build_island(regulator="mppt", case=case))
    assert _initial_rocof(res) == pytest.approx(-50.0 * DP / (2.0 * ek), rel=1e-4)


def test_a_unit_trip_removes_its_kinetic_energy():
    """Tripping G5 loses its power P_h5 and its 270 MWs: df/dt = -50 P_h5 / (2 x 480) Hz/s,
    not / (2 x 750)."""
    asm = build_island(regulator="mppt", trips=True)
    t_out = np.concatenate([np.arange(0.0, T_STEP, 0.5), T_STEP + np.arange(0.0, 0.0201, 1e-3)])
    ins = island_inputs(asm, V, on_h5={"steps": [(0.0, 1.0), (T_STEP, 0.0)]})
    res = simulate(asm, ins, T_STEP + 0.02, t_out=t_out, policy=TIGHT)
    assert res.ok
    k = int(np.searchsorted(res.t, T_STEP - 1e-12))
    p5 = float(res["P_h5"][k - 1])
    assert 50.0 < p5 < 90.0  # G5 was carrying its share
    ek = 750.0 - TABLE_6_1[5][0] * TABLE_6_1[5][1]
    assert ek == pytest.approx(480.0)
    assert _initial_rocof(res) == pytest.approx(-50.0 * p5 / (2.0 * ek), rel=1e-3)


@pytest.mark.parametrize("d", [1.0, 2.0])
def test_load_damping_without_governors_is_a_first_order_lag(d):
    """Governors off, D > 0: f(t) - 1 = -dP/(D P1) (1 - exp(-t D P1 / (2 E_k))) to first
    order (P1 = 208 MW the load after the step, E_k = 750 MWs), settling at -dP/(D P1):
    49.399 Hz for D = 2, 48.798 Hz for D = 1.  The f on the left of the swing equation
    stretches the time constant by the dip (1.2-2.4 %), so the trace is compared with the
    exact solution of the one-state equation (scipy, rtol 1e-11) within 1e-6 pu and with
    the first-order formula within 3 % of the final deviation."""
    from scipy.integrate import solve_ivp

    asm = build_island(regulator="mppt")
    p0, ek = 203.0, 750.0
    p1 = p0 + DP
    res = _step(asm, t_end=T_STEP + 100.0, dt=0.1, params={"isl_d_load": d, **NO_GOVERNORS})
    after = res.t >= T_STEP
    tau = 2.0 * ek / (d * p1)
    df_ss = -DP / (d * p1)
    assert res["f"][-1] - 1.0 == pytest.approx(df_ss, rel=1e-5)
    sol = solve_ivp(lambda t, f: [(p0 - p1 * (1.0 + d * (f[0] - 1.0))) / (2.0 * ek * f[0])],
                    (0.0, 100.0), [1.0], t_eval=res.t[after] - T_STEP, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(res["f"][after], sol.y[0], atol=1e-6)
    lin = df_ss * (1.0 - np.exp(-(res.t[after] - T_STEP) / tau))
    assert np.abs(res["f"][after] - 1.0 - lin).max() < 0.03 * abs(df_ss)


def test_linearised_load_path_is_the_hand_transfer_function():
    """Governors off, D = 2: the linearised island's P_load -> f is -1/(2 E_k s + D P_load)
    [pu/MW] at every frequency (1e-5 relative: python-control linearises by finite
    differences, measured 1e-6)."""
    from wtcontrol.models.island import linearize_island

    asm = build_island(regulator="mppt")
    d = 2.0
    lin, _, _ = linearize_island(asm, {"v": V, "P_load": 203.0},
                                 params={"isl_d_load": d, **NO_GOVERNORS})
    i, o = lin.input_labels.index("P_load"), lin.output_labels.index("f")
    for w in (1e-3, 0.05, 0.27, 1.0, 10.0):
        s = 1j * w
        g = lin.C[o] @ np.linalg.solve(s * np.eye(lin.nstates) - lin.A, lin.B[:, i]) + lin.D[o, i]
        assert g == pytest.approx(-1.0 / (2.0 * 750.0 * s + d * 203.0), rel=1e-5), w


def test_load_damping_softens_the_dip_with_governors_on():
    """The 5 MW step with the governors at work: D = 2 lifts the nadir from 49.07 Hz
    (D = 0) to 49.59 Hz (measured 49.072 / 49.590 at the calibrated T_w = 2.28 s; +-0.02 Hz)
    -- frequency-dependent load
    gives back D P_load df, it never takes more."""
    asm = build_island(regulator="mppt")
    nadir = {}
    for d in (0.0, 2.0):
        res = _step(asm, t_end=T_STEP + 60.0, dt=0.05, params={"isl_d_load": d})
        nadir[d] = float(res["f_Hz"].min())
    assert nadir[0.0] == pytest.approx(49.07, abs=0.02)
    assert nadir[2.0] == pytest.approx(49.59, abs=0.02)


def test_pitch_rate_limit_in_closed_loop():
    """A wind step 12 -> 20 m/s on the farm: the pitch speed reaches the 8 deg/s rate limit
    (PitchParams.rate_max, the NREL 5-MW value) and rides it for about a second (measured
    0.95 s at the 0.01-s grid), never exceeding it (tight tolerances: within 1e-9 deg/s);
    without the limit the same step would pitch at 9.2 deg/s."""
    from wtcontrol.models.turbine import build_turbine

    rate = PitchParams().rate_max
    assert rate == 8.0
    asm = build_turbine()
    t_out = np.arange(0.0, 30.0 + 1e-9, 0.01)
    wind = {"v": {"steps": [(0.0, 12.0), (10.0, 20.0)]}}
    res = simulate(asm, wind, 30.0, t_out=t_out, policy=TIGHT)
    assert res.ok
    r = np.abs(np.diff(res["beta"]) / np.diff(res.t))
    assert r.max() <= rate + 1e-9
    at_limit = np.sum(r > rate - 1e-6) * 0.01
    assert 0.5 <= at_limit <= 1.5
    free = simulate(asm, wind, 30.0, t_out=t_out, policy=TIGHT, params={"pitch_rate_max": 50.0})
    assert np.abs(np.diff(free["beta"]) / np.diff(free.t)).max() > rate + 1.0


@pytest.mark.parametrize("f", [0.9, 1.0, 1.11])
def test_motor_torque_from_the_equivalent_circuit_at_off_nominal_frequency(f):
    """The induction motor of Ch. 7 (Krause's 2250-hp machine) against its equivalent circuit
    solved by hand in complex numbers, every reactance scaled with the frequency f [pu] and
    the terminal voltage held: Z = r_s + j f x_ls + (j f x_m || (r_r / s + j f x_lr)),
    I_r = I_s (j f x_m) / (j f x_m + r_r / s + j f x_lr), T_e = |I_r|^2 r_r / (s f), from
    small slip to standstill, and the pull-out slip where dT_e/ds = 0 (1e-9 relative; the
    kernel uses the Thevenin form).  At 1.11 pu the black start of Sec. 7.2 settles there
    with a 10 % lighter load (tests/golden: black_start_mppt_off_nominal)."""
    from wtcontrol.models.plants.motor import MotorParams, pullout_slip, thevenin_torque

    mp = MotorParams()
    p = mp.circuit
    for s in (0.002, 0.0045, 0.02, 0.05, 0.2, 1.0):
        zr = mp.r_r / s + 1j * f * mp.x_lr
        zm = 1j * f * mp.x_m
        i_s = mp.v / (mp.r_s + 1j * f * mp.x_ls + zm * zr / (zm + zr))
        i_r = i_s * zm / (zm + zr)
        assert thevenin_torque(s, f, p) == pytest.approx(abs(i_r) ** 2 * mp.r_r / (s * f),
                                                          rel=1e-9), s
    s_pk = pullout_slip(f, p)
    ds = 1e-6 * s_pk
    assert abs(thevenin_torque(s_pk + ds, f, p) - thevenin_torque(s_pk - ds, f, p)) < 1e-9
