"""Tests for the user's own regulator: wtcontrol.models.blocks.user and its plug into
build_turbine, build_island and build_black_start.

The strongest check: f-reg written by hand as a ``control.ss`` (Figs. 4.1, 4.2: P_aux =
-K_fs/(1 + s t_fm) (f - 1), beta_aux = +K_fp/(1 + s t_fm) (f - 1)) must reproduce the
built-in f-reg to solver rounding on every path.  Accuracy bound of the paths against each
other: 1 mHz on the frequency (SolverPolicy, benchmarks/bench_accuracy.py).
"""

from __future__ import annotations

import math
import sys
import textwrap

import control as ct
import numpy as np
import pytest

from wtcontrol.core.params import ParameterError, RegulatorParams
from wtcontrol.models.blackstart import black_start_inputs, build_black_start, matched_load_torque
from wtcontrol.models.blocks.user import RegulatorError, user_regulator
from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.models.turbine import build_turbine
from wtcontrol.simulation import SolverPolicy, simulate

RP = RegulatorParams()
STEP = {"steps": [(0.0, 203.0), (5.0, 213.0)]}  # +10 MW load step on the 22 % island [MW]
T_END = 25.0  # [s]: past the nadir (~4 s after the step)
F_BOUND_PU = 1e-3 / 50.0  # 1 mHz, the paths' accuracy bound (SolverPolicy docstring)
TIGHT = SolverPolicy(rtol=1e-9, atol=1e-11)


def freg_as_ss(name="freg_ss"):
    """f-reg of Figs. 4.1/4.2 as a StateSpace on the frequency deviation."""
    t = RP.t_fm
    return ct.ss([[-1 / t]], [[1 / t]], [[-RP.k_fs], [RP.k_fp]], [[0.0], [0.0]],
                 inputs=["f [pu]"], outputs=["P_aux", "beta_aux [deg]"], name=name)


def inertia_tf(k=8.0, t=0.5):
    """Synthetic inertia with a first-order washout on the derivative: -k s/(1 + s t) f."""
    return ct.tf([-k, 0.0], [t, 1.0], inputs="f", outputs="P_aux", name="inertia")


def nl_droop():
    """A saturated droop as a Python nlsys: P_aux = -sat(k f_m) with a measurement lag."""
    def upd(t, x, u, p):
        return np.array([(u[0] - x[0]) / p["t_m"]])

    def out(t, x, u, p):
        return np.array([-p["p_lim"] * np.tanh(p["k"] * x[0] / p["p_lim"])])

    return ct.nlsys(upd, out, inputs=["f"], outputs=["P_aux"], states=["f_m"],
                    params={"k": 4.0, "t_m": 0.05, "p_lim": 0.05}, name="nl_droop")


@pytest.fixture(scope="module")
def isl_ss():
    return build_island(regulator=freg_as_ss())


@pytest.fixture(scope="module")
def isl_freg():
    return build_island(regulator="f-reg")


@pytest.fixture(scope="module")
def isl_nl():
    return build_island(regulator=nl_droop())


def _run(asm, path="fast", **kw):
    return simulate(asm, island_inputs(asm, 9.0, STEP), T_END, path=path, **kw)


# ------------------------------------------------------------------------ the LTI plug
def test_lti_block_names_and_prefixed_params(isl_ss):
    assert isl_ss.name == "island22_freg_ss"
    assert isl_ss.meta["regulator"] == "freg_ss"
    assert "user_x0" in isl_ss.state_names
    user = sorted(k for k in isl_ss.params if k.startswith("user_"))
    assert user == ["user_A", "user_B", "user_C", "user_D", "user_dims", "user_gain",
                    "user_ref_f"]
    assert isl_ss.fast_note is None


def test_ss_copy_of_freg_reproduces_freg(isl_ss, isl_freg):
    # the same equations in another arithmetic order: on the fast path at a tight
    # tolerance they agree to the integration error (~1e-9); at the default tolerance the
    # step sizes diverge by rounding and the runs agree to ~1e-7 pu (0.005 mHz); the
    # interconnect path (LSODA) to within the paths' 1-mHz bound
    ref_t, ref = _run(isl_freg, policy=TIGHT), _run(isl_freg)
    for path, r, pol, tol in (("fast", ref_t, TIGHT, 1e-8), ("fast", ref, None, 1e-6),
                              ("interconnect", ref, None, F_BOUND_PU)):
        res = _run(isl_ss, path=path, policy=pol)
        assert res.ok and res.meta["path"] == path
        assert np.max(np.abs(res["f"] - r["f"])) < tol, path
        assert np.max(np.abs(res["P_aux"] - r["P_aux"])) < RP.k_fs * tol, path
        assert np.max(np.abs(res["beta_aux"] - r["beta_aux"])) < RP.k_fp * tol, path
    # the load step really moves the regulator (the comparison is not between zeros)
    assert ref["P_aux"].max() > 0.05


def test_lti_starts_in_equilibrium(isl_ss):
    asm = isl_ss
    res = simulate(asm, island_inputs(asm, 9.0), 20.0, policy=TIGHT)
    assert np.max(np.abs(res["f"] - 1.0)) < 1e-9
    assert np.max(np.abs(res["user_x0"])) < 1e-9
    assert res.meta["operating_point"]["regulator_refs"] == {"user_ref_f": 1.0}


def test_refs_come_from_the_operating_point_not_by_hand(isl_ss):
    with pytest.raises(RegulatorError, match="user_ref_f"):
        simulate(isl_ss, island_inputs(isl_ss, 9.0), 5.0, params={"user_ref_f": 0.99})


def test_power_input_reference_is_the_initial_power():
    # a proportional power feedback on P_g - P_g(0): flat at constant wind, whatever P_g(0)
    reg = ct.ss([], [], [], [[-0.3]], inputs=["P_g"], outputs=["P_aux"], name="pfb")
    asm = build_turbine(regulator=reg)
    for v in (7.0, 10.0):
        res = simulate(asm, {"v": v}, 10.0)
        assert res.meta["operating_point"]["regulator_refs"]["user_ref_P_g"] == pytest.approx(
            res["P_g"][0])
        assert np.max(np.abs(res["P_aux"])) < 1e-8


def test_gain_parameter_scales_outputs(isl_ss):
    r1 = _run(isl_ss)
    r2 = _run(isl_ss, params={"user_gain": 0.0})
    assert np.max(np.abs(r2["P_aux"])) == 0.0
    assert r1["f"].min() > r2["f"].min() + 1e-4  # the droop lifts the nadir


def test_dfdt_input_adds_the_rocof_meter():
    assert "rocof" not in [b.name for b in build_island(regulator=inertia_tf()).blocks]
    reg = ct.tf([-8.0], [1.0, 1.0], inputs="dfdt [pu/s]", outputs="P_aux")
    asm2 = build_island(regulator=reg)
    assert "rocof" in [b.name for b in asm2.blocks]
    res = _run(asm2)
    assert res.ok
    # dfdt is the filtered derivative of f: check against the finite difference of f
    dfdt_fd = np.gradient(res["f"], res.t)
    k = res.t > 8.0  # after the step transient of the 0.1-s filter
    assert np.max(np.abs(res["dfdt"][k] - dfdt_fd[k])) < 0.2 * np.max(np.abs(dfdt_fd))


def test_turbine_with_frequency_regulator_gets_f_input():
    asm = build_turbine(regulator=freg_as_ss())
    assert asm.inputs == ["v", "f"]
    res = simulate(asm, {"v": 9.0, "f": {"steps": [(0.0, 1.0), (2.0, 0.99)]}}, 10.0)
    assert res["P_aux"][-1] == pytest.approx(RP.k_fs * 0.01, rel=1e-3)


def test_black_start_with_lti_regulator():
    asm = build_black_start(regulator=freg_as_ss())
    ref = build_black_start(regulator="f-reg")
    tl = matched_load_torque(ref)
    inp = black_start_inputs(9.6, tl, 60.0, ramp=None)
    a, b = simulate(asm, inp, 60.0), simulate(ref, inp, 60.0)
    assert a.ok and b.ok
    assert np.max(np.abs(a["f"] - b["f"])) < 1e-8


# ------------------------------------------------------------------------ the nlsys plug
def test_nlsys_falls_back_to_fused_with_a_note(isl_nl):
    assert "Python nlsys" in isl_nl.fast_note
    res = _run(isl_nl)
    assert res.meta["path"] == "fused"
    assert "fast path not used" in res.meta["note"]
    ref = _run(isl_nl, path="interconnect")
    assert np.max(np.abs(res["f"] - ref["f"])) < F_BOUND_PU
    assert 0.0 < res["P_aux"].max() <= 0.05  # the saturation holds


def test_nlsys_params_are_prefixed(isl_nl):
    assert {"user_k", "user_t_m", "user_p_lim"} <= set(isl_nl.params)
    with pytest.raises(ParameterError, match="'k'"):
        _run(isl_nl, params={"k": 1.0})
    a, b = _run(isl_nl), _run(isl_nl, params={"user_p_lim": 0.01})
    assert b["P_aux"].max() <= 0.01 < a["P_aux"].max()


def test_nlsys_nonzero_output_at_rest_is_an_error():
    bad = ct.nlsys(None, lambda t, x, u, p: np.array([0.1 + u[0]]), inputs=["f"],
                   outputs=["P_aux"], name="offset")
    asm = build_turbine(regulator=bad)
    with pytest.raises(RegulatorError, match="output 'P_aux' is 0.1"):
        simulate(asm, {"v": 9.0, "f": 1.0}, 1.0)


# ------------------------------------------------------------------------ named errors
@pytest.mark.parametrize("sys_, match", [
    (ct.tf([1.0], [1.0, 1.0], inputs="freq", outputs="P_aux"), "input 'freq' is not a "
     "published signal"),
    (ct.tf([1.0], [1.0, 1.0], inputs="f [Hz]", outputs="P_aux"), r"'f' is given in \[Hz\], "
     r"but the signal is in \[pu\]"),
    (ct.tf([1.0], [1.0, 1.0], inputs="f", outputs="P_aux [MW]"), r"'P_aux' is given in "
     r"\[MW\]"),
    (ct.tf([1.0], [1.0, 1.0], inputs="f", outputs="P_ref"), "output 'P_ref'.*would be unused"),
    (ct.tf([1.0], [1.0, 1.0], inputs="P_aux", outputs="P_aux"), "input 'P_aux' is the "
     "regulator's own injection point"),
    (ct.ss([[-1.0]], [[1.0]], [[1.0], [1.0]], [[0.0], [0.0]], inputs=["f"],
           outputs=["P_aux", "P_aux"]), "output name appears twice"),
    (ct.tf([1.0], [1.0, 1.0], 0.1, inputs="f", outputs="P_aux"), "discrete-time"),
    ("not a system", "got str"),
])
def test_bad_plugs_name_the_signal(sys_, match):
    with pytest.raises(RegulatorError, match=match):
        user_regulator(sys_) if not isinstance(sys_, str) else user_regulator(sys_)


def test_unavailable_signal_is_named():
    reg = ct.tf([0.01], [1.0, 1.0], inputs="P_load", outputs="P_aux", name="load_ff")
    with pytest.raises(RegulatorError, match=r"reads 'P_load' \[MW\], which this system "
                                             "does not have"):
        build_turbine(regulator=reg)
    assert build_island(regulator=reg).inputs == ["v", "P_load"]  # the island has it


def test_algebraic_loop_is_named():
    # P_ref = speed PI + P_aux: reading it with feedthrough closes an algebraic loop
    reg = ct.ss([], [], [], [[0.5]], inputs=["P_ref"], outputs=["P_aux"], name="loop")
    with pytest.raises(RegulatorError, match=r"algebraic loop through 'P_ref'.*P_aux -> "
                                             r"speed -> P_ref"):
        build_turbine(regulator=reg)
    # strictly proper: no loop
    ok = ct.tf([0.5], [1.0, 1.0], inputs="P_ref", outputs="P_aux", name="lag")
    assert build_turbine(regulator=ok).fast_note is None


def test_unknown_regulator_name():
    with pytest.raises(ParameterError, match="unknown regulator 'x-reg'"):
        build_island(regulator="x-reg")


# ------------------------------------------------------------------------ module:factory
def test_module_factory_string(tmp_path, monkeypatch):
    (tmp_path / "my_regs16.py").write_text(textwrap.dedent("""
        import control as ct

        def droop():
            return ct.tf([-4.0], [0.05, 1.0], inputs="f", outputs="P_aux", name="droop")
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    asm = build_island(regulator="my_regs16:droop")
    assert asm.meta["regulator"] == "my_regs16:droop"
    assert asm.name == "island22_my_regs16:droop"
    assert _run(asm).ok
    with pytest.raises(RegulatorError, match="has no 'nope'"):
        build_island(regulator="my_regs16:nope")
    with pytest.raises(RegulatorError, match="cannot import module 'no_such_mod16'"):
        build_island(regulator="no_such_mod16:droop")
    sys.modules.pop("my_regs16", None)


# ------------------------------------------------------------------------ linear analysis
def test_linear_analysis_of_the_ss_copy_equals_freg(isl_ss, isl_freg):
    from wtcontrol.analysis.linear import analyse_point, operating_point

    u = {"v": 9.0, "P_load": 203.0}
    a = analyse_point(operating_point(isl_ss, u))
    b = analyse_point(operating_point(isl_freg, u))
    assert "user f" in a.margins and "freg f" in b.margins
    assert a.margins["user f"].gm == pytest.approx(b.margins["freg f"].gm, rel=1e-6)
    assert a.margins["frequency"].pm == pytest.approx(b.margins["frequency"].pm, rel=1e-6)
    ea = np.sort_complex(np.array([m.eig for m in a.modes]))
    eb = np.sort_complex(np.array([m.eig for m in b.modes]))
    assert np.max(np.abs(ea - eb)) < 1e-6


def test_linear_analysis_of_a_nlsys_regulator(isl_nl):
    from wtcontrol.analysis.linear import analyse_point, gain_locus, operating_point

    opp = operating_point(isl_nl, {"v": 9.0, "P_load": 203.0})
    pa = analyse_point(opp)
    # the tanh droop linearises to the plain droop k = 4 = f-reg's K_fs, speed side only:
    # its loop at 9 m/s (pitch on its limit: the pitch side of f-reg is inactive) is f-reg's
    ref = analyse_point(operating_point(build_island(regulator="f-reg"),
                                        {"v": 9.0, "P_load": 203.0}))
    assert pa.margins["user f"].gm == pytest.approx(ref.margins["freg f"].gm, rel=1e-5)
    # root locus over the user's parameter: k = 0 leaves the MPPT island's eigenvalues
    # plus the measurement pole -1/t_m
    loc = gain_locus(opp, "user_k", [0.0, 4.0])
    mppt = build_island(regulator="mppt")
    from wtcontrol.analysis.linear import linearize

    e0 = np.linalg.eigvals(np.asarray(linearize(operating_point(
        mppt, {"v": 9.0, "P_load": 203.0})).A))
    want = np.sort_complex(np.r_[e0, -1.0 / 0.05])
    assert np.max(np.abs(np.sort_complex(loc[0]) - want)) < 1e-4
    assert np.max(np.abs(loc[1] - loc[0])) > 1e-2  # the gain moves the poles


# ------------------------------------------------------------------------ scenario, sweep
def test_scenario_names_a_factory():
    from wtcontrol.runs.scenario import Scenario, run_scenario

    sc = Scenario(regulator="wtcontrol.examples:synthetic_inertia", wind="normal",
                  duration=60.0)
    out = run_scenario(sc)
    assert out["status"] == "ok"
    assert math.isfinite(out["metrics"]["nadir_Hz"])
    with pytest.raises(ParameterError, match="pitch_regulated"):
        Scenario(regulator="wtcontrol.examples:synthetic_inertia", pitch_regulated=False)
    with pytest.raises(ParameterError, match="'module:factory'"):
        Scenario(regulator="synthetic_inertia")


def test_sweep_over_user_regulators(tmp_path):
    from wtcontrol.runs.sweep import run_sweep

    spec = tmp_path / "s.toml"
    spec.write_text(textwrap.dedent("""
        [base]
        duration = 30.0
        [base.wind]
        kind = "normal"
        [factors]
        seed = [0, 1]
        regulator = ["f-reg", "wtcontrol.examples:synthetic_inertia",
                     "wtcontrol.examples:saturated_droop"]
    """))
    table = run_sweep(spec, tmp_path / "out", workers=1, progress=False)
    assert len(table) == 6
    assert set(table["status"]) <= {"ok", "wind rejected"}
    assert (table["status"] == "ok").sum() >= 3
    assert set(table["regulator"]) == {"f-reg", "wtcontrol.examples:synthetic_inertia",
                                       "wtcontrol.examples:saturated_droop"}


# ------------------------------------------------------------------------ worked examples
def test_loopshaped_droop_meets_its_margin():
    from wtcontrol.analysis.linear import operating_point
    from wtcontrol.examples import LS_GM_TARGET, loopshaped_droop
    from wtcontrol.testing import assert_stable, check_stable

    reg = loopshaped_droop()
    assert isinstance(reg, ct.StateSpace) and reg.noutputs == 2
    asm = build_island(regulator=reg)
    opp = operating_point(asm, {"v": 9.0, "P_load": 203.0})
    # designed to gain margin 2.5 on its own loop: met to the grid refinement (1e-6)
    c = assert_stable(opp, gm=LS_GM_TARGET * (1 - 1e-6), pm_deg=30.0, loops=["user f"])
    gm = c.details["analysis"].margins["user f"].gm
    assert gm == pytest.approx(LS_GM_TARGET, rel=1e-6)
    assert not check_stable(opp, gm=LS_GM_TARGET * 1.01, loops=["user f"])
    assert asm.fast_note is None  # a StateSpace: the fast path


def test_synthetic_inertia_releases_power_on_a_load_step():
    from wtcontrol.examples import SI_K, synthetic_inertia
    from wtcontrol.testing import assert_nadir_above, assert_rocof_below

    asm = build_island(regulator=synthetic_inertia())
    res = _run(asm)
    k = res.t > 5.0
    # P_aux = -K_i s/(1 + s T_w) f: positive while f falls; its peak is K_i times the
    # filtered RoCoF, bounded by K_i max|df/dt| [pu/s]
    dfdt = np.gradient(res["f"], res.t)
    assert 0.0 < res["P_aux"][k].max() <= SI_K * np.max(np.abs(dfdt)) * 1.05
    # what synthetic inertia is for: a lower RoCoF than the unregulated farm (measured at
    # T_w = 2.2 s: 0.39 against 0.44 Hz/s) -- but its recovery falls into the hydro units'
    # slow response and the nadir is deeper (48.05 against 48.19 Hz): kept within 0.3 Hz
    ref = _run(build_island(regulator="mppt"))
    rocof_ref = float(np.max(np.abs(np.gradient(ref["f_Hz"], ref.t))))
    assert_rocof_below(res, 0.95 * rocof_ref)
    assert_nadir_above(res, float(ref["f_Hz"].min()) - 0.3)
    assert res["f_Hz"].min() < ref["f_Hz"].min()


def test_black_start_with_nlsys_regulator():
    from wtcontrol.examples import saturated_droop

    asm = build_black_start(regulator=saturated_droop())
    tl = 1.01 * matched_load_torque(asm)  # 1 % more load than the wind: a real trip
    res = simulate(asm, black_start_inputs(9.6, tl, 60.0, ramp=None), 60.0)
    assert res.ok and res.meta["path"] == "fused"
    # after the trip at 45 s the turbine alone holds the bus: the frequency moves and the
    # droop answers it, within its saturation
    k = res.t > 46.0
    assert np.max(np.abs(res["P_aux"][k])) <= 0.05 + 1e-12
    assert np.max(np.abs(res["f"][k] - 1.0)) > 1e-3
    assert res["P_aux"][k].max() > 1e-3


def test_factory_arguments_are_parameters():
    from wtcontrol.analysis.linear import gain_locus, linearize, operating_point
    from wtcontrol.examples import SI_K, SI_T_W, synthetic_inertia

    asm = build_island(regulator="wtcontrol.examples:synthetic_inertia")
    assert asm.params["user_k"] == SI_K and asm.params["user_t_w"] == SI_T_W
    # a new value rebuilds the matrices: the same run as building with that value
    a = _run(asm, params={"user_k": 4.0})
    b = _run(build_island(regulator=synthetic_inertia(k=4.0)))
    assert np.max(np.abs(a["f"] - b["f"])) < 1e-12
    with pytest.raises(RegulatorError, match="set user_gain = 0 instead"):
        _run(asm, params={"user_k": 0.0})  # k = 0: python-control drops the state
    # root locus over the factory's argument equals the eigenvalues of the rebuilt systems
    u = {"v": 9.0, "P_load": 203.0}
    loc = gain_locus(operating_point(asm, u), "user_k", [2.0, 20.0])
    for row, k in zip(loc, (2.0, 20.0), strict=True):
        other = build_island(regulator=synthetic_inertia(k=k))
        ev = np.linalg.eigvals(np.asarray(linearize(operating_point(other, u)).A))
        assert np.max(np.abs(np.sort_complex(row) - np.sort_complex(ev))) < 1e-6
    assert np.max(np.abs(loc[1] - loc[0])) > 1e-2
