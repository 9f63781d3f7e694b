"""The closed turbine loop (Figs. 3.1, 3.3, 3.6), its equilibrium and the simulation path."""

import control as ct
import numpy as np
import pytest

from wtcontrol.core.params import ParameterError
from wtcontrol.engine.layout import AssemblyError
from wtcontrol.models.turbine import REGULATORS, TurbineConfig, build_turbine
from wtcontrol.simulation import SimulationError, SolverPolicy, simulate


@pytest.fixture(scope="module")
def asm():
    return build_turbine()


P_CAP = 60.0 / 61.5  # [pu] the farm's 60 MW on its 61.5 MVA base (Sec. 6.1, 6.2)


def test_steady_state_at_rated_wind(asm):
    # the rotor gives P = 1 pu at omega = 1 pu at rated wind: the fit's c_p(6.67, 0) =
    # 0.42533 against the thesis's 0.4254 used for the radius leaves 2e-4 pu ...
    _, op1 = asm.equilibrium({"v": 12.0}, asm.check_params({"speed_p_max": 1.0}))
    assert op1["P_g"] == pytest.approx(1.0, abs=5e-4)
    assert op1["omega"] == pytest.approx(1.0)
    assert op1["beta"] == 0.0
    # ... but the farm is capped at 60 MW of its 61.5 MVA (Sec. 6.1: "the wind power
    # production level is set to 60 MW, assuming at least nominal wind conditions"): at
    # rated wind the turbine is in full load and pitches
    x0, op = asm.equilibrium({"v": 12.0}, asm.params)
    assert asm.params["speed_p_max"] == pytest.approx(P_CAP)
    assert op["branch"] == "full load"
    assert op["P_g"] * 61.5 == pytest.approx(60.0, abs=1e-9)
    assert op["omega"] == 1.0 and 0.5 < op["beta"] < 5.0
    res = simulate(asm, {"v": 12.0}, 100.0)
    assert res.ok
    assert np.ptp(res["P_g"]) < 1e-6 and np.ptp(res["omega"]) < 1e-6


def test_farm_capped_at_60_MW_in_wind_above_rated():
    """A gust above rated wind gives the farm 60 MW, never 61.5 MW."""
    from wtcontrol.models.island import build_island, island_inputs

    isl = build_island()
    t = np.arange(0.0, 201.0)
    v = np.where(t < 20, 10.0, np.where(t < 60, 10.0 + 0.15 * (t - 20), 16.0))
    res = simulate(isl, island_inputs(isl, (t, v)), 200.0)
    assert res.ok
    # the power order's 60-MW cap holds through the ramp (measured 60.0003 MW at most; the
    # pitch moves at most 1.4 deg/s here, below its rate limit)
    assert res["P_wind"].max() <= 60.003
    assert res["P_wind"][-1] == pytest.approx(60.0, abs=1e-3)
    assert res["omega"][-1] == pytest.approx(1.0, rel=1e-3)


@pytest.mark.parametrize("v", [5.0, 8.0, 9.6, 11.0, 13.0, 18.0])
def test_equilibrium_is_stationary(asm, v):
    x0, op = asm.equilibrium({"v": v}, asm.params)
    dx = asm.ios._rhs(0.0, x0, np.array([v]))
    np.testing.assert_allclose(dx, 0.0, atol=1e-10)
    assert op["branch"] == {5.0: "minimum speed", 8.0: "partial load", 9.6: "speed limit",
                            11.0: "speed limit", 13.0: "full load", 18.0: "full load"}[v]
    if v > 12:
        assert op["P_g"] == pytest.approx(P_CAP, abs=1e-9) and op["beta"] > 0


def test_steady_power_at_9_6_ms_single_turbine():
    asm1 = build_turbine(TurbineConfig(farm=False))
    _, op = asm1.equilibrium({"v": 9.6}, asm1.params)
    assert op["P_g"] * 3.075 == pytest.approx(1.83, abs=0.005)  # thesis Sec. 7.2


def test_closed_loop_at_8_ms_is_stable(asm):
    x0, _ = asm.equilibrium({"v": 8.0}, asm.params)
    lin = ct.linearize(asm.ios, x0, [8.0])
    assert np.all(np.linalg.eigvals(lin.A).real < 0)


def test_fused_and_interconnected_agree(asm):
    t = np.arange(0, 61.0)
    v = 8 + 1.5 * np.sin(t / 7.0)
    a = simulate(asm, {"v": (t, v)}, 60.0, path="interconnect",
                 policy=SolverPolicy(method="BDF", rtol=1e-8, atol=1e-10))
    b = simulate(asm, {"v": (t, v)}, 60.0, path="fast",
                 policy=SolverPolicy(rtol=1e-8, atol=1e-10))
    c = simulate(asm, {"v": (t, v)}, 60.0, path="fused",
                 policy=SolverPolicy(method="BDF", rtol=1e-8, atol=1e-10))
    for name in asm.state_names:
        # tolerance: a few times the solvers' rtol on O(1) states
        np.testing.assert_allclose(b[name], a[name], atol=5e-6, err_msg=name)
        np.testing.assert_allclose(c[name], a[name], atol=5e-6, err_msg=name)


def test_fused_linearisation_equals_interconnected(asm):
    x0, _ = asm.equilibrium({"v": 8.0}, asm.params)
    la = ct.linearize(asm.ios, x0, [8.0])
    lb = ct.linearize(asm.fused_nlsys, x0, [8.0])
    for m in "ABCD":
        np.testing.assert_allclose(getattr(lb, m), getattr(la, m), atol=1e-9)


@pytest.mark.parametrize("reg", REGULATORS)
def test_each_regulator_starts_flat(reg):
    asm = build_turbine(regulator=reg)
    inputs = {"v": 8.0} | ({"f": 1.0} if "f" in asm.inputs else {})
    res = simulate(asm, inputs, 50.0)
    assert res.ok
    for name in asm.state_names:
        assert np.ptp(res[name]) < 1e-7, name


def test_unknown_parameter_and_input_rejected(asm):
    with pytest.raises(ParameterError, match="unknown parameter.*'pitch_kpp'"):
        simulate(asm, {"v": 8.0}, 10.0, params={"pitch_kpp": 1.0})
    with pytest.raises(ParameterError, match="unknown input"):
        simulate(asm, {"v": 8.0, "f": 1.0}, 10.0)
    with pytest.raises(ParameterError, match="not given"):
        simulate(asm, {}, 10.0)
    with pytest.raises(SimulationError, match="x0 has shape"):
        simulate(asm, {"v": 8.0}, 10.0, x0=np.zeros(3))
    with pytest.raises(ParameterError, match="unknown regulator"):
        build_turbine(regulator="q-reg")


def test_unconnected_input_is_an_error():
    from wtcontrol.models.blocks import pitch_controller
    from wtcontrol.models.turbine import Assembly

    with pytest.raises(AssemblyError, match="input 'domega' of block 'pitch' is not connected"):
        Assembly("bad", [pitch_controller()], inputs=[], outputs=["beta"],
                 equilibrium=lambda u, p: None)


def test_duplicate_parameter_is_an_error():
    from wtcontrol.models.blocks import pitch_controller
    from wtcontrol.models.turbine import Assembly

    with pytest.raises(AssemblyError, match="parameter 'pitch_kp' is defined by both"):
        Assembly("bad", [pitch_controller(), pitch_controller(name="pitch2")],
                 inputs=["domega", "beta_aux"], outputs=["beta"],
                 equilibrium=lambda u, p: None)


def test_stall_reported_with_its_time(asm):
    # a minimum power order of 0.8 pu where the wind gives 0.35 pu brakes the rotor
    prm = {"speed_p_min": 0.8}
    res = simulate(asm, {"v": 8.0}, 120.0, params=prm)
    assert res.status == "stall"
    t_stall = res.events[0]["t"]
    assert 0 < t_stall < 120
    assert res.t[-1] == pytest.approx(t_stall)  # the trace ends at the event, and says so
    assert res["omega"][-1] == pytest.approx(asm.meta["config"].turbine.omega_stall, abs=1e-3)
    # the reference path reports the same stall
    ref = simulate(asm, {"v": 8.0}, 120.0, params=prm, path="interconnect",
                   policy=SolverPolicy(method="BDF"))
    assert ref.status == "stall"
    assert ref.events[0]["t"] == pytest.approx(t_stall, abs=0.2)  # output step 0.1 s


def test_shutdown_below_cut_in(asm):
    t = np.array([0.0, 50.0, 100.0])
    res = simulate(asm, {"v": (t, np.array([6.0, 6.0, 1.0]))}, 100.0)
    assert res.status == "shutdown"
    # wind crosses 2 m/s at t = 50 + 50 * 4/5 = 90 s
    assert res.events[0]["t"] == pytest.approx(90.0, abs=1e-6)


def test_an_input_monitor_that_cannot_fire_is_not_watched(asm, monkeypatch):
    """The wind is known before the run: a cut-in monitor it never reaches is dropped, and
    the run is the same, bit for bit, as with the monitor watched at every step."""
    from wtcontrol.simulation import run as srun

    real = srun._never_crosses
    t = np.array([0.0, 50.0, 100.0])
    wind = {"v": (t, np.array([6.0, 9.0, 2.5]))}  # above the 2-m/s cut-in throughout
    res = simulate(asm, wind, 100.0)
    assert real(np.array([6.0, 9.0, 2.5]), 2.0)
    monkeypatch.setattr(srun, "_never_crosses", lambda row, thr: False)  # watched
    ref = simulate(asm, wind, 100.0)
    assert res.status == ref.status == "ok" and np.array_equal(res.t, ref.t)
    for name in ref.signals:
        assert np.array_equal(res[name], ref[name]), name
    # kept when the interpolated input can reach the threshold: a sample on it, a
    # crossing, a value that is not finite
    assert not real(np.array([6.0, 2.0, 6.0]), 2.0)
    assert not real(np.array([6.0, 1.0]), 2.0)
    assert not real(np.array([6.0, np.nan]), 2.0)
    assert real(np.array([1.0, 1.5]), 2.0)  # below throughout: no crossing either way


def test_step_inputs_restart_integration():
    asm = build_turbine(regulator="f-reg")
    res = simulate(asm, {"v": 8.0, "f": {"steps": [(0.0, 1.0), (20.0, 0.99)]}}, 40.0)
    i = np.searchsorted(res.t, 20.0)
    assert res["f"][i - 1] == 1.0 and res["f"][i + 1] == 0.99
    # f-reg raises the power order when the frequency drops (Fig. 4.1 sign)
    assert res["P_aux"][-1] > 0 and res["beta_aux"][-1] < 0


def test_result_dataframe_and_names(asm):
    res = simulate(asm, {"v": 8.0}, 5.0)
    df = res.to_dataframe()
    assert {"omega_pu", "P_g_pu", "beta_deg", "rotor_omega_pu", "P_g_MW"} <= set(df.columns)
    assert df.index.name == "t_s"
    with pytest.raises(KeyError, match="no signal 'nope'"):
        res["nope"]
    assert res.meta["versions"]["control"] == ct.__version__


# -- full-load equilibrium and the pitch hand-over -------------------------
def _table_config(tmp_path):
    """A Cp_Ct_Cq turbine: a table sampled from another c_p shape (stronger pitch terms) on
    a coarse grid, read back through the Cp_Ct_Cq reader."""
    from wtcontrol.models.aero import analytic_surface, read_cp_ct_cq, write_cp_ct_cq

    lam = np.arange(2.0, 14.01, 0.5)
    beta = np.arange(0.0, 30.01, 2.0)
    cp = analytic_surface(c3=0.03, k=0.012)(lam[:, None], beta[None, :])
    f = tmp_path / "Cp_Ct_Cq.synthetic.txt"
    write_cp_ct_cq(f, lam, beta, cp)
    return TurbineConfig(surface=read_cp_ct_cq(f))


def _rated_pitch(cfg, v):
    """The pitch at which the surface gives the capped power at rated speed: P = k c_p v^3 =
    p_max (60/61.5 pu) with lambda = v_tip_max / v (omega = omega_n), solved on the surface
    itself."""
    from scipy.optimize import brentq

    tp = cfg.turbine
    k = tp.k_power()
    return brentq(lambda b: k * cfg.surface(tp.v_tip_max / v, b) * v**3 - P_CAP, 0.0, 30.0,
                  xtol=1e-10)


@pytest.mark.parametrize("which", ["thesis", "table"])
def test_full_load_has_no_steady_error(which, tmp_path):
    """After a step into full load the pitch settles at
    the c_p surface's own rated-speed, rated-power pitch within 0.02 deg and omega within
    0.1 % of rated.  (The always-on leak of before left 0.8-1.3 % overspeed and up to
    0.13 deg pitch error, because x_int/t_leak had to be balanced by ki domega.)"""
    cfg = TurbineConfig() if which == "thesis" else _table_config(tmp_path)
    asm = build_turbine(cfg)
    for v in (13.0, 15.0, 18.0):
        t = np.array([0.0, 5.0, 6.0, 300.0])
        res = simulate(asm, {"v": (t, np.array([11.0, 11.0, v, v]))}, 300.0)
        assert res.ok
        want = _rated_pitch(cfg, v)
        assert res["beta"][-1] == pytest.approx(want, abs=0.02), v
        assert res["omega"][-1] == pytest.approx(1.0, rel=1e-3), v
        assert res["P_g"][-1] == pytest.approx(P_CAP, rel=1e-3), v
        # the analytic equilibrium is the same point
        _, op = asm.equilibrium({"v": v}, asm.params)
        assert op["beta"] == pytest.approx(want, abs=1e-6) and op["omega"] == 1.0


def test_pitch_returns_to_beta0_after_a_gust_at_partial_load(asm):
    """After a gust into full load and back to 10.5 m/s (speed-limit branch, power order
    below its limit) the gated leak brings the pitch back to beta0 = 3.3 deg with time
    constant t_leak = 60 s; a pure PI (t_leak = 0) stays pitched (the neutral mode)."""
    t = np.array([0.0, 10.0, 12.0, 30.0, 32.0, 900.0])
    v = np.array([10.5, 10.5, 14.0, 14.0, 10.5, 10.5])
    res = simulate(asm, {"v": (t, v)}, 900.0, params={"pitch_beta0": 3.3})
    assert res.ok
    i30 = np.searchsorted(res.t, 30.0)
    assert res["beta"][i30] > 7.0  # the gust did pitch the blades
    assert res["beta"][-1] == pytest.approx(3.3, abs=0.005)
    _, op = asm.equilibrium({"v": 10.5}, asm.check_params({"pitch_beta0": 3.3}))
    assert res["P_g"][-1] == pytest.approx(op["P_g"], abs=1e-3)
    pure = simulate(asm, {"v": (t, v)}, 900.0, params={"pitch_beta0": 3.3,
                                                        "pitch_t_leak": 0.0})
    assert pure["beta"][-1] > 3.3 + 1.0
