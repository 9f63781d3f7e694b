"""Tests for the island grid of Ch. 6 (Sec. 6.1, Table 6.1): wtcontrol.models.island and the hydro
and bus blocks of wtcontrol.models.plants.

Solver tolerances: the default policy integrates with rtol = 1e-6, atol = 1e-8 (LSODA).  A
run started at an exact equilibrium (right-hand side ~1e-17) moves only by what the error
control admits, at most ~rtol |x| + atol per state; tests that ask for less use a tight
policy (rtol = 1e-9, atol = 1e-11).
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

from wtcontrol.core.params import ParameterError, RegulatorParams
from wtcontrol.models.blocks.freq import freg_output
from wtcontrol.models.island import (
    TABLE_6_1,
    HydroParams,
    build_island,
    island_case,
    island_inputs,
    linearize_island,
    tuned_case,
)
from wtcontrol.models.plants.hydro import M_22, T_W_CALIBRATED, GovernorTuningWarning, kundur_gains
from wtcontrol.models.plants.island import IslandParams
from wtcontrol.models.wind import reference_series
from wtcontrol.simulation import SolverPolicy, simulate
from wtcontrol.testing import assert_nadir_above, check_nadir_above

TIGHT = SolverPolicy(rtol=1e-9, atol=1e-11)
V_PART = 8.0  # [m/s] partial load (MPPT branch of the speed curve)


@pytest.fixture(scope="module")
def isl22():
    return build_island(regulator="mppt", case="22%")


@pytest.fixture(scope="module")
def isl22_freg():
    return build_island(regulator="f-reg", case="22%")


def _hydro_total(res, asm):
    return sum(res[f"P_h{i}"] for i in asm.meta["units"])


# ------------------------------------------------------------------------------ the cases
def test_cases_match_table_6_1():
    c22, c36 = island_case("22%"), island_case("36%")
    assert c22.unit_numbers == (1, 2, 3, 4, 5, 6)
    assert c22.capacity_MVA == pytest.approx(285.0)
    assert c22.kinetic_energy_MWs == pytest.approx(750.0)
    assert (c22.p_load_MW, c22.q_load_Mvar) == (203.0, 99.0)
    assert c36.unit_numbers == (1, 3, 4, 6)  # G2 and G5 out (Sec. 6.1, 6.5)
    assert c36.capacity_MVA == pytest.approx(169.0)
    assert c36.kinetic_energy_MWs == pytest.approx(428.0)
    assert (c36.p_load_MW, c36.q_load_Mvar) == (143.0, 70.0)
    for i, hp in c22.units:
        assert (hp.rating, hp.h_inertia) == TABLE_6_1[i]
    with pytest.raises(ParameterError, match="unknown island case"):
        island_case("50%")


def test_assembly_structure(isl22):
    assert isl22.inputs == ["v", "P_load"]
    for name in ("f", "P_wind", "z_gov", "omega", "beta", "P_g", "P_ref", "c_p",
                 *[f"P_h{i}" for i in range(1, 7)]):
        assert name in isl22.outputs
    assert isl22.meta["base_MVA"] == pytest.approx(61.5)  # 20 x 3.075 MVA
    assert "22 %" in isl22.meta["case_description"]
    # every unit has its own parameter prefix; the flat params never collide
    assert isl22.param_owner["h5_kp"] == "h5"
    assert isl22.params["h5_rating"] == 90.0
    kinds = {(m.state, m.kind) for m in isl22.monitors}
    assert ("bus_f", "frequency collapse") in kinds and ("rotor_omega", "stall") in kinds


# ------------------------------------------------------------------------------ equilibrium
@pytest.mark.parametrize("v", [V_PART, 13.0])
def test_power_balance_and_proportional_split(isl22, v):
    x0, op = isl22.equilibrium({"v": v, "P_load": 203.0}, isl22.params)
    hydro = sum(op[f"P_h{i}"] for i in range(1, 7))
    assert hydro + op["P_wind"] == pytest.approx(203.0, abs=1e-9)
    share = [op[f"P_h{i}"] / TABLE_6_1[i][0] for i in range(1, 7)]
    assert_allclose(share, share[0], rtol=1e-12)  # proportional to rating
    if v > 12.0:
        # full load: the farm's 60 MW (Sec. 6.1: "61.5 MVA or 60 MW", production set to
        # 60 MW), not 1 pu of the 61.5 MVA base
        assert op["P_wind"] == pytest.approx(60.0, rel=1e-9)


@pytest.mark.parametrize("regulator", ["mppt", "f-reg"])
@pytest.mark.parametrize("v", [V_PART, 13.0])
def test_flat_start_tight(regulator, v, isl22, isl22_freg):
    """300 s at constant wind and load: f within 1e-6 pu, every power within 1e-6 MW.

    With rtol = 1e-9, atol = 1e-11 the per-step error admitted for a state of size <= 1 pu is
    ~1e-9 pu, i.e. <= 1e-9 x 90 MVA ~ 1e-7 MW on the largest unit: 1e-6 leaves a margin of 10.
    """
    asm = isl22 if regulator == "mppt" else isl22_freg
    res = simulate(asm, island_inputs(asm, v), 300.0, policy=TIGHT)
    assert res.ok
    assert np.ptp(res["f"]) < 1e-6
    for name in ("P_wind", *[f"P_h{i}" for i in range(1, 7)]):
        assert np.ptp(res[name]) < 1e-6, name
    assert_allclose(_hydro_total(res, asm) + res["P_wind"], 203.0, atol=1e-6)


def test_flat_start_default_policy(isl22):
    """Default tolerances: every state stays within rtol |x| + atol of its initial value
    (what the error control admits; observed ~10x smaller)."""
    res = simulate(isl22, island_inputs(isl22, V_PART), 300.0)
    assert res.ok
    rtol, atol = SolverPolicy().tolerances(res.meta["solver"]["method"])
    assert (rtol, atol) == (res.meta["solver"]["rtol"], res.meta["solver"]["atol"])
    for name in isl22.state_names:
        x = res[name]
        assert np.abs(x - x[0]).max() <= rtol * np.abs(x).max() + atol, name


def test_36_percent_case_builds_and_starts_flat():
    asm = build_island(regulator="f-reg", case="36%")
    assert asm.meta["units"] == (1, 3, 4, 6)
    assert "P_h2" not in asm.outputs and "P_h5" not in asm.outputs
    x0, op = asm.equilibrium({"v": V_PART, "P_load": 143.0}, asm.params)
    assert sum(op[f"P_h{i}"] for i in (1, 3, 4, 6)) + op["P_wind"] == pytest.approx(143.0)
    res = simulate(asm, island_inputs(asm, V_PART), 300.0, policy=TIGHT)
    assert res.ok
    assert np.ptp(res["f"]) < 1e-6
    assert max(np.ptp(res[f"P_h{i}"]) for i in (1, 3, 4, 6)) < 1e-6


def test_equilibrium_rejects_impossible_loading(isl22):
    with pytest.raises(ParameterError, match="gate range"):
        isl22.equilibrium({"v": V_PART, "P_load": 400.0}, isl22.params)  # > 285 MVA + wind


# ------------------------------------------------------------------------------ small signal
def _modes(asm, v=V_PART):
    lin, x0, op = linearize_island(asm, {"v": v, "P_load": asm.meta["p_load_MW"]})
    return lin, np.linalg.eigvals(lin.A)


def test_eigenvalues_stable_and_damped(isl22, isl22_freg):
    for asm in (isl22, isl22_freg):
        _, ev = _modes(asm)
        assert ev.real.max() < -1e-3, asm.name  # no neutral mode: the load split is unique
        # island modes (governors, turbine speed loop, |lambda| < 5 rad/s) well damped; the
        # turbine's converter/power-order mode near -14.8 +- 39.9j (zeta 0.35) is not ours
        osc = ev[(np.abs(ev.imag) > 1e-6) & (np.abs(ev) < 5.0)]
        assert osc.size >= 2
        assert (-osc.real / np.abs(osc)).min() > 0.45, asm.name
    # the hydro governor mode of the 22 % island at the calibrated T_w = 2.28 s with the Kundur
    # gains: -0.1350 +- 0.2372j, zeta 0.49 (at T_w = 1.5 s, K_p 1.5, K_i 0.2 it was
    # -0.209 +- 0.298j, zeta 0.58: a longer water column is a slower, less damped governor)
    _, ev = _modes(isl22)
    gov = ev[np.argmin(np.abs(ev - (-0.1350 + 0.2372j)))]
    assert gov == pytest.approx(-0.1350 + 0.2372j, abs=2e-3)


def test_p_reg_has_the_set_point_neutral_mode():
    asm = build_island(regulator="p-reg")
    _, ev = _modes(asm)
    assert np.sum(np.abs(ev) < 1e-8) == 1  # P_set: any set point is stationary (Sec. 4.2.1)
    assert np.sort(ev.real)[-2] < -1e-3


def test_fused_and_interconnect_linearise_alike(isl22):
    """The two linearisations agree (the same kernels: this checks the fused assembly), and
    the bus rows are the swing equation's by hand: d(df/dt)/dP_load = -1/(2 E_k), and
    d(df/dt)/df = -D P_load / (2 E_k) -- 0 at the default D = 0, -2 x 203 / 1500 at D = 2
    (the wind farm under MPPT and the hydro powers do not feed f through)."""
    u0 = {"v": V_PART, "P_load": 203.0}
    a, _, _ = linearize_island(isl22, u0, fused=True)
    b, _, _ = linearize_island(isl22, u0, fused=False)
    assert_allclose(a.A, b.A, atol=1e-8)
    assert_allclose(a.B, b.B, atol=1e-8)
    f, pl = a.state_labels.index("bus_f"), a.input_labels.index("P_load")
    # (python-control linearises by finite differences: 1e-5 relative)
    assert a.B[f, pl] == pytest.approx(-1.0 / 1500.0, rel=1e-5)
    assert a.A[f, f] == pytest.approx(0.0, abs=1e-9)
    d, _, _ = linearize_island(isl22, u0, params={"isl_d_load": 2.0})
    assert d.A[f, f] == pytest.approx(-2.0 * 203.0 / 1500.0, rel=1e-5)


# ------------------------------------------------------------------------------ load step
T_STEP, DP = 10.0, 5.0  # +5 MW at 10 s


def _step_inputs(asm, t_step=T_STEP, dp=DP):
    p0 = asm.meta["p_load_MW"]
    return island_inputs(asm, V_PART, {"steps": [(0.0, p0), (t_step, p0 + dp)]})


def test_load_step_matches_linearised_island(isl22):
    """Nonlinear and linearised island agree within 2 % of the peak deviation (measured
    0.75 %: the bus's 1/f and the turbine's curvature over a 1.3 % dip)."""
    t_out = np.arange(0.0, 90.0 + 1e-9, 0.05)
    res = simulate(isl22, _step_inputs(isl22), 90.0, t_out=t_out, policy=TIGHT)
    assert res.ok
    lin, _, _ = linearize_island(isl22, {"v": V_PART, "P_load": 203.0})
    after = t_out >= T_STEP
    tl = t_out[after] - T_STEP
    u = np.zeros((2, tl.size))
    u[lin.input_labels.index("P_load")] = DP
    resp = ct.forced_response(lin, tl, u)
    df_lin = resp.outputs[lin.output_labels.index("f")]
    df_nl = res["f"][after] - 1.0
    peak = np.abs(df_nl).max()
    # the dip of the default island (measured 0.018560 pu, 49.072 Hz at the calibrated
    # T_w = 2.28 s; 1 %: a change of the governors or the water column moves it by more)
    assert peak == pytest.approx(0.018560, rel=0.01)
    assert np.abs(df_nl - df_lin).max() < 0.02 * peak
    assert np.all(res["f"][~after] == pytest.approx(1.0, abs=1e-9))
    # both start as the swing equation says by hand: df/dt = -dP / (2 E_k), E_k = 750 MWs
    # (over the first output step, 0.05 s, the governors have moved the slope by 0.6 %)
    k = int(np.searchsorted(t_out, T_STEP))
    hand = -DP / (2.0 * 750.0)
    assert (res["f"][k + 1] - res["f"][k]) / 0.05 == pytest.approx(hand, rel=0.01)
    assert (df_lin[1] - df_lin[0]) / 0.05 == pytest.approx(hand, rel=0.01)


def test_isochronous_return_and_sharing(isl22):
    res = simulate(isl22, _step_inputs(isl22), 300.0)
    assert res.ok
    assert not check_nadir_above(res, 0.995 * 50.0)  # the step makes a real dip
    assert res["f"][-1] == pytest.approx(1.0, abs=1e-6)  # 0 % droop: back to 50 Hz
    # MPPT wind does not respond: the hydro units take the whole step, by rating
    assert res["P_wind"][-1] == pytest.approx(res["P_wind"][0], abs=1e-5)
    dh = _hydro_total(res, isl22)[-1] - _hydro_total(res, isl22)[0]
    assert dh == pytest.approx(DP, abs=1e-4)
    share = [res[f"P_h{i}"][-1] / TABLE_6_1[i][0] for i in range(1, 7)]
    assert_allclose(share, share[0], rtol=1e-6)


def test_f_reg_droop_signs(isl22_freg):
    # on the block: below nominal frequency the power order rises and the pitch falls
    rp = RegulatorParams()
    p = np.array([rp.to_params()[k] for k in RegulatorParams.keys()])
    y = np.empty(2)
    freg_output(np.array([0.99]), np.array([0.99]), p, y)
    assert y[0] == pytest.approx(rp.k_fs * 0.01) and y[0] > 0
    assert y[1] == pytest.approx(-rp.k_fp * 0.01) and y[1] < 0
    # in the island after a load step
    res = simulate(isl22_freg, _step_inputs(isl22_freg), 60.0)
    k = int(np.argmin(res["f"]))
    assert res["f"][k] < 0.995
    assert res["P_aux"][k] > 0 and res["beta_aux"][k] < 0
    # and the wind farm helps: a shallower dip than with MPPT
    mppt = simulate(build_island(regulator="mppt"), _step_inputs(isl22_freg), 60.0)
    assert_nadir_above(res, check_nadir_above(mppt, 0.0).value + 1e-6)


def test_fast_fused_interconnect_agree(isl22_freg):
    """Short island run on the three paths.

    fused and interconnect make the same python-control solver call on right-hand sides
    that evaluate the same kernels in the same order: they agree to rounding (1e-12).  The
    fast path calls solve_ivp directly and takes other steps; with the tight policy
    (rtol 1e-9) the global error of either run is ~1e-8 (measured: 2.4e-8 on the pitch lag
    state, whose rate limit is a kink), so states agree within 1e-6.  (At the default
    rtol 1e-6 that unobservable pitch state, below the 0-deg limit, differs by ~1e-3 deg.)
    """
    asm = isl22_freg
    inputs = _step_inputs(asm, t_step=2.0)
    t_end = 12.0
    fast = simulate(asm, inputs, t_end, path="fast", policy=TIGHT)
    fused = simulate(asm, inputs, t_end, path="fused", policy=TIGHT)
    ref = simulate(asm, inputs, t_end, path="interconnect", policy=TIGHT)
    assert fast.ok and fused.ok and ref.ok
    assert_allclose(fast.t, ref.t)
    for name in asm.state_names:
        assert_allclose(fused[name], ref[name], rtol=0, atol=1e-12, err_msg=name)
        assert_allclose(fast[name], ref[name], rtol=0, atol=1e-6, err_msg=name)
    assert_allclose(fast["P_h5"], ref["P_h5"], rtol=0, atol=1e-6 * 90)  # [MW]
    assert ref["f"].min() < 0.999  # the step did happen
    # and what the three agree on is the swing equation of Sec. 6.1 (not a check of one
    # path against another): 2 E_k f df/dt = sum P_h + P_wind - P_load, E_k = 750 MWs, at
    # the midpoints of the output grid (central differences: within 0.5 % of the largest
    # imbalance, the 5 MW step)
    t, fr = ref.t, ref["f"]
    mid = 0.5 * (t[1:] + t[:-1])
    lhs = 2.0 * 750.0 * 0.5 * (fr[1:] + fr[:-1]) * np.diff(fr) / np.diff(t)
    p_load = np.where(mid < 2.0, 203.0, 203.0 + DP)
    bal = sum(ref[f"P_h{i}"] for i in range(1, 7)) + ref["P_wind"]
    rhs = 0.5 * (bal[1:] + bal[:-1]) - p_load
    keep = np.abs(mid - 2.0) > np.diff(t).max()  # not across the step
    assert np.abs(lhs - rhs)[keep].max() < 0.005 * DP


# ------------------------------------------------------------------------------ trips, collapse
def test_trip_is_an_input_event():
    asm = build_island(regulator="mppt", trips=True)
    assert asm.inputs == ["v", "P_load", *[f"on_h{i}" for i in range(1, 7)]]
    t_trip = 5.0
    res = simulate(asm, island_inputs(asm, V_PART, on_h1={"steps": [(0, 1), (t_trip, 0)]}),
                   300.0)
    assert res.ok
    after = res.t > t_trip
    assert np.all(res["P_h1"][after] == 0.0)
    assert np.all(res["E_h1"][after] == 0.0) and res["E_h2"][-1] == pytest.approx(52.0)
    assert res["f"].min() < 0.99
    assert res["f"][-1] == pytest.approx(1.0, abs=1e-6)
    others = (2, 3, 4, 5, 6)
    share = [res[f"P_h{i}"][-1] / TABLE_6_1[i][0] for i in others]
    assert_allclose(share, share[0], rtol=1e-6)
    total = sum(res[f"P_h{i}"][-1] for i in others) + res["P_wind"][-1]
    assert total == pytest.approx(203.0, abs=1e-4)
    assert res["h1_g"][-1] < 1e-6  # its governor stopped acting: the gate closed


def test_frequency_collapse_is_reported(isl22):
    res = simulate(isl22, _step_inputs(isl22, t_step=5.0, dp=90.0), 60.0)
    assert res.status == "frequency collapse"
    ev = res.events[-1]
    assert 5.0 < ev["t"] < 10.0 and "below 0.9" in ev["message"]
    assert res["f"][-1] == pytest.approx(0.9, abs=1e-6)


# ------------------------------------------------------------------------------ parameters
def test_hydro_parameter_override_and_typos(isl22):
    res = simulate(isl22, island_inputs(isl22, V_PART), 10.0, params={"h3_kp": 2.0})
    assert res.ok and res.params["h3_kp"] == 2.0
    with pytest.raises(ParameterError):
        simulate(isl22, island_inputs(isl22, V_PART), 10.0, params={"h3_Kp": 2.0})
    with pytest.raises(ParameterError):
        HydroParams(g_min=0.5, g_max=0.4)
    with pytest.warns(GovernorTuningWarning, match="tuned_case"):
        case = island_case("22%").with_hydro(t_w=2.0)
    assert all(hp.t_w == 2.0 for _, hp in case.units)
    assert build_island(case=case).params["h6_t_w"] == 2.0


def test_set_point_follows_power_drops_in_the_normal_series():
    """Sec. 4.2.1: "P_set also has to follow P_g adequately fast" when
    the wind falls.  P-reg, beta0 = 3.3 deg, on both reference series.  Default model:
    normal, P_set more than 0.01 pu above P_g for 38.1 s and at most 0.0149 pu above; extreme
    (larger, faster drops), more than 0.02 pu above for 30.8 s of 600 and at most 0.056 pu.
    With the rising side's gains on drops (the falling side of Sec. 4.2.1 not modelled,
    ``pset_k_fall_*`` = 1, 0.6, 0.3): 61.6 s and 0.0209 pu (normal), 135.7 s and 0.138 pu
    (extreme).  The limits sit between the two; the rotor stays above its minimum-speed
    reference less 0.1 pu."""
    from wtcontrol.models.wind import reference_series
    from wtcontrol.simulation import simulate

    isl = build_island(regulator="p-reg")
    for name, (level, t_max, exc_max) in {"normal": (0.01, 50.0, 0.018),
                                          "extreme": (0.02, 120.0, 0.1)}.items():
        w = reference_series(name)
        res = simulate(isl, island_inputs(isl, w), float(w.t[-1]),
                       params={"pitch_beta0": 3.3})
        assert res.ok, name
        exc = res["P_set"] - res["P_g"]
        dt = float(np.mean(np.diff(res.t)))
        assert (exc > level).sum() * dt < t_max, name
        assert exc.max() < exc_max, name
        assert res["omega"].min() > 0.6 - 0.1, name


def test_preg_pitch_gain_checked_on_the_nonlinear_model():
    """The P-reg gains checked on the nonlinear island, and the linear
    model kept where it agrees.  Doubling the pitch-side gain (k_pp 45 -> 90 deg/pu at
    k_ps 0.3) drops the worst damping at 11 m/s, beta0 6 deg below 0.2 in every set-point
    linearisation (measured 0.19; 0.37 at the default), and the nonlinear pitch moves more
    on both reference series: with the sourced wind (farm std 0.2-0.4 m/s, the
    extreme series below rated) travel 193 -> 240 deg (extreme, seed 115) and 25 -> 40 deg
    (normal) per 600 s -- 10 % is asked for (the runs are deterministic; the margin covers
    platform rounding); with the earlier, stronger series it hunted (107 -> 481 deg)."""
    from wtcontrol.analysis import linear as wl
    from wtcontrol.models.wind import reference_series
    from wtcontrol.simulation import simulate

    isl = build_island(regulator="p-reg")
    ins = {"v": 11.0, "P_load": isl.meta["p_load_MW"]}
    zeta = {}
    for k_pp in (45.0, 90.0):
        opp = wl.operating_point(isl, ins, {"pitch_beta0": 6.0, "reg_k_pp": k_pp})
        zeta[k_pp] = [wl.worst_damping(wl.modes(wl.linearize(opp, setpoint_mode=m))).zeta
                      for m in ("track", "hold", "surface")]
    assert min(zeta[45.0]) > 0.3 and max(zeta[90.0]) < 0.2
    for name in ("extreme", "normal"):
        w = reference_series(name)
        travel = {}
        for k_pp in (45.0, 90.0):
            res = simulate(isl, island_inputs(isl, w), float(w.t[-1]),
                           params={"pitch_beta0": 3.3, "reg_k_pp": k_pp})
            assert res.ok
            travel[k_pp] = float(np.abs(np.diff(res["beta"])).sum())
        assert travel[90.0] > 1.1 * travel[45.0], (name, travel)


def test_t_w_override_alone_at_simulation_warns(isl22):
    with pytest.warns(GovernorTuningWarning, match="h2_t_w"):
        simulate(isl22, island_inputs(isl22, V_PART), 2.0, params={"h2_t_w": 3.0})
    # with the unit's gain given too, no warning (filterwarnings = error would raise)
    res = simulate(isl22, island_inputs(isl22, V_PART), 2.0,
                   params={"h2_t_w": 3.0, "h2_kp": kundur_gains(3.0, M_22)[0]})
    assert res.ok


def test_kundur_gains_by_hand():
    # Kundur 1994 Ch. 9 at T_w = 1.5 s, M = 2 x 750 / 285 = 5.2632 s:
    # R_T = (2.3 - 0.15 x 0.5) x 1.5 / 5.2632 = 3.3375 / 5.2632 = 0.634125
    # T_R = (5 - 0.5 x 0.5) x 1.5 = 7.125 s;  K_p = 1 / 0.634125 = 1.57698
    # K_i = 1 / (0.634125 x 7.125) = 0.221330 /s
    kp, ki = kundur_gains(1.5, 2 * 750 / 285)
    assert kp == pytest.approx(1.57698, rel=1e-5)
    assert ki == pytest.approx(0.221330, rel=1e-5)
    # T_w = 2 s, M = 5 s: R_T = 2.15 x 2 / 5 = 0.86, T_R = 4.5 x 2 = 9 s
    assert kundur_gains(2.0, 5.0) == pytest.approx((1 / 0.86, 1 / (0.86 * 9.0)))
    with pytest.raises(ParameterError):
        kundur_gains(0.0, 5.0)
    with pytest.raises(ParameterError):
        kundur_gains(1.5, -1.0)


def test_default_gains_follow_the_rule_at_the_calibrated_t_w():
    kp, ki = kundur_gains(T_W_CALIBRATED, M_22)
    assert HydroParams().t_w == T_W_CALIBRATED
    assert HydroParams().kp == pytest.approx(kp, rel=1e-12)
    assert IslandParams().ki == pytest.approx(ki, rel=1e-12)
    assert island_case("22%").kinetic_energy_MWs * 2 / 285.0 == pytest.approx(M_22)


def test_tuned_case_recomputes_gains_for_t_w_and_inertia():
    case, ip = tuned_case("22%", t_w=2.0)
    kp, ki = kundur_gains(2.0, M_22)
    assert all(hp.t_w == 2.0 and hp.kp == pytest.approx(kp) for _, hp in case.units)
    assert ip.ki == pytest.approx(ki)
    # doubling the inertia doubles M: K_p doubles, K_i doubles (both ~ M at fixed T_w)
    case2, ip2 = tuned_case("22%", inertia_scale=2.0)
    assert case2.kinetic_energy_MWs == pytest.approx(1500.0)
    kp0, ki0 = kundur_gains(T_W_CALIBRATED, M_22)
    assert case2.units[0][1].kp == pytest.approx(2 * kp0)
    assert ip2.ki == pytest.approx(2 * ki0)
    # 36 %: M = 2 x 428 / 169
    case3, _ = tuned_case("36%", t_w=1.2)
    assert case3.units[0][1].kp == pytest.approx(kundur_gains(1.2, 2 * 428 / 169)[0])
    with pytest.raises(ParameterError):
        tuned_case("22%", inertia_scale=0.0)


def test_t_w_doubled_alone_is_worse_than_retuned():
    # the warning's reason: with T_w doubled and the gains kept, the island swings much more
    # than with the gains retuned by the rule (a 120-s normal-wind MPPT run)
    w = reference_series("normal", duration=120.0)
    tw2 = 2.0 * T_W_CALIBRATED
    with pytest.warns(GovernorTuningWarning):
        alone = island_case("22%").with_hydro(t_w=tw2)
    retuned, ip = tuned_case("22%", t_w=tw2)
    stds = []
    for case, isl in ((alone, None), (retuned, ip)):
        asm = build_island(case=case, island_params=isl)
        res = simulate(asm, island_inputs(asm, w), 120.0)
        stds.append(float(np.std(res["f_Hz"])) if res.ok else np.inf)
    assert stds[0] > 1.5 * stds[1]
