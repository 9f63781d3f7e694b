"""Tests of wtcontrol.analysis.linear: operating points, named linearisation, loops, margins, modes,
root loci and linear-against-nonlinear steps (thesis Ch. 3-4, 6)."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from wtcontrol.analysis import linear as wl
from wtcontrol.core.params import ConverterParams, PitchParams, RegulatorParams
from wtcontrol.models.island import build_island
from wtcontrol.models.turbine import build_turbine

W = np.logspace(-3, 2, 41)


@pytest.fixture(scope="module")
def turbines():
    return {reg: build_turbine(regulator=reg) for reg in ("mppt", "f-reg", "p-reg", "c-reg")}


@pytest.fixture(scope="module")
def island_freg():
    return build_island(regulator="f-reg")


def _op(asm, v, beta0=3.3, **prm):
    ins = {"v": v}
    if "f" in asm.inputs:
        ins["f"] = 1.0
    if "P_load" in asm.inputs:
        ins["P_load"] = asm.meta["p_load_MW"]
    return wl.operating_point(asm, ins, {"pitch_beta0": beta0, **prm})


def _block(opp, name, **kw):
    return next(b for b in wl.linear_blocks(opp, **kw) if b.name == name)


def _resp(sys, inp, out):
    i = list(sys.input_labels).index(inp)
    o = list(sys.output_labels).index(out)
    sub = ct.ss(sys.A, sys.B[:, [i]], sys.C[[o], :], sys.D[[o]][:, [i]])
    return wl.freqresp(sub, W)


# ------------------------------------------------------------------------------------------
# blocks whose transfer function is known
# ------------------------------------------------------------------------------------------
def test_converter_linearises_to_its_lag(turbines):
    opp = _op(turbines["mppt"], 8.0)
    t = ConverterParams().t_conv
    g = _resp(_block(opp, "conv"), "P_ref", "P_g")
    np.testing.assert_allclose(g, 1.0 / (1.0 + 1j * W * t), rtol=1e-6)


def test_freg_linearises_to_its_droop(turbines):
    opp = _op(turbines["f-reg"], 8.0)
    rp = RegulatorParams()
    blk = _block(opp, "freg")
    lag = 1.0 / (1.0 + 1j * W * rp.t_fm)
    np.testing.assert_allclose(_resp(blk, "f", "P_aux"), -rp.k_fs * lag, rtol=1e-6)
    np.testing.assert_allclose(_resp(blk, "f", "beta_aux"), rp.k_fp * lag, rtol=1e-6)


def test_pitch_pi_and_lag_between_limits(turbines):
    """beta/domega = (kp + ki/(s + 1/t_leak)) / (1 + s t_f) while beta0 = 3.3 deg sits
    between the limits; on the lower limit (beta0 = 0) the backward side is zero."""
    pp = PitchParams()
    opp = _op(turbines["mppt"], 8.0, 3.3)
    s = 1j * W
    want = (pp.kp + pp.ki / (s + 1.0 / pp.t_leak)) / (1.0 + s * pp.t_filter)
    np.testing.assert_allclose(_resp(_block(opp, "pitch"), "domega", "beta"), want, rtol=1e-5)
    opp0 = _op(turbines["mppt"], 8.0, 0.0)
    assert "pitch_beta_f" in opp0.kinks
    fwd = _resp(_block(opp0, "pitch"), "domega", "beta")
    bwd = _resp(_block(opp0, "pitch", sides={"pitch_beta_f": -1}), "domega", "beta")
    np.testing.assert_allclose(fwd, want, rtol=1e-5)
    assert np.max(np.abs(bwd)) < 1e-9


def test_full_load_pitch_is_a_pure_pi_on_the_limit_side(turbines):
    """Full load: the power order sits exactly on its limit (P_head = 0),
    so the gated leak is off on the limit-active side that the forward Jacobian takes: the
    pitch block linearises to (kp + ki/s) / (1 + s t_f), with no neutral mode."""
    pp = PitchParams()
    opp = _op(turbines["mppt"], 16.0, 3.3)
    assert opp.branch == "full load" and opp.neutral == []
    assert opp.signals()["P_head"] == pytest.approx(0.0, abs=1e-12)
    assert "speed_p_f" in opp.kinks  # the two sides of the limit differ, and it is said
    s = 1j * W
    want = (pp.kp + pp.ki / s) / (1.0 + s * pp.t_filter)
    np.testing.assert_allclose(_resp(_block(opp, "pitch"), "domega", "beta"), want, rtol=1e-5)
    assert all(e.real < 0 for e in np.linalg.eigvals(np.asarray(wl.linearize(opp).A)))


# ------------------------------------------------------------------------------------------
# operating points
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("v, branch", [(6.0, "partial load"), (8.0, "partial load"),
                                       (9.6, "speed limit"), (11.0, "speed limit"),
                                       (13.0, "full load"), (16.0, "full load")])
def test_operating_point_branches(turbines, v, branch):
    for b0 in (0.0, 3.3, 6.0):
        opp = _op(turbines["p-reg"], v, b0)
        assert opp.branch == branch
        assert opp.residual < 1e-9
        s = opp.signals()
        assert s["P_set"] == pytest.approx(s["P_g"], abs=1e-12)  # Sec. 4.2.1 convention
        assert [n["held"] for n in opp.neutral] == ["pset_P_set"]


def test_neutral_modes_are_held_and_reported(turbines):
    """P_set is stationary for any value; with a pure pitch PI (t_leak = 0, Fig. 3.6) the
    pitch integral is free below rated too. Both are zero eigenvalues, uncontrollable from
    the wind, and reported by modes()."""
    opp = _op(turbines["p-reg"], 8.0, 3.3, pitch_t_leak=0.0)
    assert sorted(n["held"] for n in opp.neutral) == ["pitch_x_int", "pset_P_set"]
    lin = wl.linearize(opp)
    ms = wl.modes(lin)
    neutral = [m for m in ms if m.neutral]
    assert len(neutral) == 1 and neutral[0].multiplicity == 2
    assert {"pset_P_set", "pitch_x_int"} <= set(dict(neutral[0].top(3)))
    # uncontrollable from v: the left null vectors are orthogonal to B
    U, _, _ = np.linalg.svd(np.asarray(lin.A))
    assert np.max(np.abs(U[:, -2:].T @ np.asarray(lin.B))) < 1e-9
    # with the default leak the pitch mode is slow but not neutral
    opp2 = _op(turbines["mppt"], 8.0, 3.3)
    assert opp2.neutral == []


def test_branch_check_catches_a_crude_start(turbines):
    """docs/model.md, Linear analysis: from a crude guess find_operating_point lands off the branch."""
    asm = turbines["mppt"]
    prm = asm.check_params({"pitch_beta0": 3.3})
    x0, info = asm.equilibrium({"v": 13.0}, prm)
    guess = np.array([1.0, 1.0, 1.0, 1.0, 0.0, 0.0])
    r = ct.find_operating_point(asm.fused_nlsys, guess, [13.0], params=prm,
                                return_result=True)
    bad = wl.OperatingPoint(asm, {"v": 13.0}, np.asarray(r.result.x), prm,
                            {"pitch_beta0": 3.3}, info)
    with pytest.raises(wl.OperatingPointError, match="not on the analytic full load"):
        wl.check_turbine_branch(bad)


# ------------------------------------------------------------------------------------------
# linear models and loops
# ------------------------------------------------------------------------------------------
def test_fused_interconnect_and_blocks_agree(turbines):
    opp = _op(turbines["c-reg"], 11.0, 3.3)
    lf = wl.linearize(opp)
    li = wl.linearize(opp, path="interconnect")
    lb = wl.closed_loop(opp)
    assert list(lf.state_labels) == list(li.state_labels) == opp.asm.state_names
    assert list(lf.output_labels) == opp.asm.outputs
    for other in (li, lb):
        for m in ("A", "B", "C", "D"):
            np.testing.assert_allclose(getattr(lf, m), getattr(other, m), atol=1e-6)


def test_closed_turbine_loop_at_8_ms_has_no_rhp_poles(turbines):
    for reg, asm in turbines.items():
        for b0 in (0.0, 3.3, 6.0):
            ev = np.linalg.eigvals(np.asarray(wl.linearize(_op(asm, 8.0, b0)).A))
            live = ev[np.abs(ev) > wl.NEUTRAL_TOL]
            assert np.all(live.real < 0), (reg, b0, live[live.real >= 0])
            n_zero = int(np.sum(np.abs(ev) <= wl.NEUTRAL_TOL))
            assert n_zero == (1 if reg in ("p-reg", "c-reg") else 0)


def test_opened_loops_close_back_to_the_same_poles(turbines, island_freg):
    cases = [(turbines["mppt"], 8.0), (turbines["p-reg"], 11.0), (island_freg, 11.0)]
    for asm, v in cases:
        opp = _op(asm, v, 3.3)
        ev = np.linalg.eigvals(np.asarray(wl.linearize(opp).A))
        for name, (sig, cons) in wl.standard_loops(asm).items():
            lp = wl.open_loop(opp, sig, cons)
            evc = np.linalg.eigvals(np.asarray(lp.T.A))
            d = np.abs(evc[:, None] - ev[None, :]).min(axis=1)
            assert d.max() < 1e-6 * max(1.0, np.abs(ev).max()), (asm.name, name)
            np.testing.assert_allclose(wl.freqresp(lp.S, W) + wl.freqresp(lp.T, W), 1.0,
                                       atol=1e-9)


def test_island_loops_exist_and_regulator_break_is_consumer_specific(island_freg):
    loops = wl.standard_loops(island_freg)
    assert loops["freg f"] == ("f", ["freg"])
    assert set(loops) >= {"speed", "pitch", "freg f", "frequency", "hydro"}
    opp = _op(island_freg, 8.0, 3.3)
    lp = wl.open_loop(opp, "f", ["freg"])
    assert lp.consumers == ["freg"] and lp.producer == "bus" and lp.active


def test_one_finite_difference_jacobian(island_freg):
    """One finite-difference Jacobian.  The generated module's ``jac_t``
    (scipy's implicit methods), ``jac_fd`` / ``fd_jacobian_into`` (the Rosenbrock
    integrator) and ``linearize_fd`` (linear.py) give the same matrix to the last bit, and
    linear.py's models are python-control's ``linearize`` quotients to the last bit: the
    whole assembly's (fused nlsys) and each block's."""
    from wtcontrol.engine import fused
    from wtcontrol.engine.jacobian import fd_partials

    asm = island_freg
    opp = _op(asm, 11.0, 3.3)
    p = asm.layout.pack_params(opp.params)
    w = np.zeros(asm.layout.nw)
    tu = np.array([0.0, 1.0])
    U = np.repeat(opp.u[:, None], 2, axis=1)
    nx = asm.layout.nx
    J_gen = asm.fast.jac_t(0.5, opp.x, tu, U, p, w)
    J_fd = asm.fast.jacobian(0.5, opp.x, tu, U, p, w)
    J_lin = fused.linearize_fd(asm.fast.rhs_c, opp.x, opp.u, p, w, np.zeros(0, np.int64), nx,
                               0.0)
    assert np.array_equal(J_gen, J_fd) and np.array_equal(J_fd, J_lin)
    # python-control's step 1e-6 on the fused nlsys: the same quotients
    ref = ct.linearize(asm.fused_nlsys, opp.x, opp.u, params=opp.params, eps=1e-6)
    lin = wl.linearize(opp)
    for m in ("A", "B", "C", "D"):
        assert np.array_equal(np.asarray(getattr(lin, m)), np.asarray(getattr(ref, m))), m
    # and as plain Python on the layout's evaluation (a user's nlsys block takes this path)
    J_py = fd_partials(asm.layout.rhs_into, opp.x, opp.u, p, w, np.zeros(0, np.int64), nx,
                       1e-6)
    np.testing.assert_allclose(J_py, np.asarray(ref.A), rtol=1e-12, atol=1e-12)
    # each block against python-control's linearize of the block
    sig = opp.signals()
    for blk, sl, lb in zip(asm.blocks, asm.layout.slots, wl.linear_blocks(opp), strict=True):
        ub = [sig[n] for n in blk.input_labels]
        rb = ct.linearize(blk, opp.x[sl.x0:sl.x0 + sl.nx], ub,
                          params={k: opp.params[k] for k in blk.params}, eps=1e-6)
        for m in ("A", "B", "C", "D"):
            assert np.array_equal(np.asarray(getattr(lb, m)).reshape(np.shape(getattr(rb, m))),
                                  np.asarray(getattr(rb, m))), (blk.name, m)


def test_loops_equal_python_control_interconnect(island_freg):
    """The loops are connected in numpy (:func:`wl.linearisation._connect`); python-control's
    ``interconnect`` of the same linear blocks (the way it was done before, ~20 ms a loop)
    gives the same loop gain (its own numerical linearisation of the linear blocks: ~1e-9)."""
    opp = _op(island_freg, 11.0, 3.3)
    blocks = wl.linear_blocks(opp)
    for name, (sig, cons) in wl.standard_loops(island_freg).items():
        lp = wl.open_loop(opp, sig, cons, blocks=blocks)
        brk = f"{sig}_brk"
        new = [ct.ss(b.A, b.B, b.C, b.D, states=list(b.state_labels),
                     inputs=[brk if (n == sig and b.name in lp.consumers) else n
                             for n in b.input_labels],
                     outputs=list(b.output_labels), name=b.name) for b in blocks]
        G = ct.interconnect(new, inputs=[brk], outputs=[sig], check_unused=False)
        np.testing.assert_allclose(wl.freqresp(lp.L, W), -wl.freqresp(G, W), rtol=1e-7,
                                   err_msg=name)


def test_margin_response_is_python_control_frequency_response(island_freg):
    """The margins' Schur-form evaluation equals ``control.frequency_response`` (which
    ``freqresp`` is) on the island's loops, the ones whose eigenvector matrix is singular
    (near-repeated hydro modes: the former modal form could not be used) included."""
    opp = _op(island_freg, 11.0, 3.3)
    w = wl.default_grid(None, 400)
    conds = []
    for sig, cons in wl.standard_loops(island_freg).values():
        L = wl.open_loop(opp, sig, cons).L
        conds.append(np.linalg.cond(np.linalg.eig(np.asarray(L.A))[1]))
        ref = np.asarray(ct.frequency_response(L, w).complex).ravel()
        got = wl.response._Response(L)(w)[:, 0, 0]
        np.testing.assert_allclose(got, ref, rtol=1e-8)
        assert wl.response._Response(L).at(w[123]) == pytest.approx(ref[123], rel=1e-8)
    assert max(conds) > 1e12  # the ill-conditioned case is among them


def test_margin_response_on_a_grid_is_the_pointwise_one_to_the_bit(island_freg):
    """The grid evaluation (loops across the frequencies, innermost) does for each
    frequency the arithmetic of a one-frequency call in the same order: the margins bracket
    crossovers on the grid and refine them one frequency at a time, so the two must agree
    exactly, not within a tolerance."""
    opp = _op(island_freg, 11.0, 3.3)
    w = wl.default_grid(None, 300)
    for sig, cons in wl.standard_loops(island_freg).values():
        resp = wl.response._Response(wl.open_loop(opp, sig, cons).L)
        grid = resp(w)[:, 0, 0]
        assert all(resp.at(w[k]) == grid[k] for k in (0, 57, 150, 299))


# ------------------------------------------------------------------------------------------
# margins
# ------------------------------------------------------------------------------------------
def test_margins_of_a_known_loop():
    """L = K / (s (s+1) (s+2)): phase crossover at sqrt(2), gain margin 6/K."""
    K = 2.0
    L = ct.ss(ct.tf([K], [1, 3, 2, 0]))
    m = wl.margins(L)
    assert m.w_pc == pytest.approx(math.sqrt(2), rel=1e-8)
    assert m.gm == pytest.approx(6.0 / K, rel=1e-8)
    wc = m.w_gc
    assert abs(K / (wc * math.hypot(1, wc) * math.hypot(2, wc))) == pytest.approx(1, rel=1e-9)
    ph = -90 - math.degrees(math.atan(wc) + math.atan(wc / 2))
    assert m.pm == pytest.approx(180 + ph, abs=1e-6)
    assert m.dm == pytest.approx(math.radians(m.pm) / wc, rel=1e-9)
    s = np.logspace(-2, 2, 20001)
    g = K / ((1j * s) * (1j * s + 1) * (1j * s + 2))
    assert m.ms == pytest.approx(np.max(1 / np.abs(1 + g)), rel=1e-4)
    gm, pm, *_ = ct.stability_margins(ct.tf([K], [1, 3, 2, 0]))
    assert m.gm == pytest.approx(gm, rel=1e-6) and m.pm == pytest.approx(pm, rel=1e-6)


def test_margins_match_own_response_and_python_control_frd(island_freg):
    opp = _op(island_freg, 11.0, 3.3)
    for name in ("speed", "freg f", "frequency"):
        lp = wl.open_loop(opp, *wl.standard_loops(island_freg)[name])
        m = wl.margins(lp.L)
        g = complex(wl.freqresp(lp.L, np.array([m.w_gc]))[0])
        assert abs(g) == pytest.approx(1.0, abs=1e-9)
        assert m.pm == pytest.approx(180 - abs(math.degrees(np.angle(g))), abs=1e-6)
        if math.isfinite(m.gm):
            assert abs(complex(wl.freqresp(lp.L, np.array([m.w_pc]))[0])) == pytest.approx(
                1 / m.gm, rel=1e-9)
        frd = wl.ct_margins(lp.L)["frd"]
        assert frd[1] == pytest.approx(m.pm_signed, rel=1e-3)
        assert m.closed_stable
        # the stability report's tuning grids use the phase margin alone: the same number
        assert wl.phase_margin(lp.L) == m.pm


def test_python_control_disagreements_are_the_w0_artefact(turbines):
    """control 0.10.2's polynomial path counts w = 0 as a phase crossover whenever L(0) is
    real and <= 0: with L(0) ~ 0 (loops whose integrators cancel at DC) the sign is rounding
    noise and it reports gain margins of 1e13-1e15 instead of inf; with L(0) -> -inf it
    reports ~1e-14 (docs/model.md, Linear analysis: infinite gain margins reported as tiny numbers).  Every
    gain-margin disagreement with ours must be that artefact, and its frd path must agree."""
    for v in (6.0, 8.0, 11.0):
        opp = _op(turbines["mppt"], v, 3.3)
        for sig, cons in wl.standard_loops(turbines["mppt"]).values():
            lp = wl.open_loop(opp, sig, cons)
            if not lp.active:
                continue
            m = wl.margins(lp.L)
            res = wl.ct_margins(lp.L)
            assert res["frd"][0] == pytest.approx(m.gm, rel=1e-3) or (
                res["frd"][0] == math.inf and m.gm == math.inf)
            assert res["frd"][1] == pytest.approx(m.pm_signed, rel=1e-3) or (
                math.isnan(m.pm) and res["frd"][1] == math.inf)
            gm_ss, wpc_ss = res["ss"][0], res["ss"][3]
            if m.gm == math.inf and m.gm_low == 0.0 and gm_ss != math.inf:
                assert wpc_ss == 0.0 and (gm_ss < 1e-6 or gm_ss > 1e6)


# ------------------------------------------------------------------------------------------
# modes and root loci
# ------------------------------------------------------------------------------------------
def test_participation_factors(turbines):
    opp = _op(turbines["p-reg"], 8.0, 3.3)
    ms = wl.modes(wl.linearize(opp))
    for m in ms:
        assert sum(m.participation.values()) == pytest.approx(1.0)
    n = next(m for m in ms if m.neutral)
    assert n.top(1)[0][0] == "pset_P_set"
    conv = min((m for m in ms if not m.neutral), key=lambda m: m.eig.real)
    assert conv.eig.real < -5  # the fast converter / power-order pair


def test_gain_locus_at_the_default_gain_is_the_linear_model(island_freg):
    opp = _op(island_freg, 11.0, 6.0)
    k0 = opp.params["reg_k_fp"]
    ev = wl.gain_locus(opp, "reg_k_fp", [0.0, k0, 4 * k0])
    ref = np.linalg.eigvals(np.asarray(wl.linearize(opp).A))
    np.testing.assert_allclose(np.sort_complex(ev[1]), np.sort_complex(ref), atol=1e-8)
    zeta = [np.min(-e.real / np.abs(e)) for e in ev]
    assert zeta[1] >= 0.3 - 1e-9  # tuned: damping target met at the chosen gain
    assert zeta[2] < zeta[1]  # a larger pitch-side droop destabilises (large dP/dbeta)


# ------------------------------------------------------------------------------------------
# linear against nonlinear
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("reg, v, b0, bound", [("mppt", 8.0, 3.3, 0.05), ("mppt", 11.0, 3.3, 0.05),
                                               ("f-reg", 6.0, 0.0, 0.05),
                                               ("mppt", 13.0, 3.3, 0.15)])
def test_wind_step_linear_matches_nonlinear(turbines, reg, v, b0, bound):
    """Wind +0.2 m/s: max |dy_nl - dy_lin| / max |dy_nl| over omega, P_g, beta below
    ``bound`` (full load: c_p curvature in beta, 0.6 deg pitch swing, ~10 %)."""
    c = wl.step_compare(_op(turbines[reg], v, b0), "v", 0.2, t_end=40.0,
                        min_peak={"beta": 1e-3})
    assert c.status == "ok"
    assert c.worst[1] < bound, c.rel_error


def test_matrix_blocks_are_the_named_blocks(island_freg):
    """The grid summaries open their loops on block_matrices (numpy matrices, no
    python-control objects): the same matrices and names as linear_blocks' StateSpaces,
    and the same loop gain either way."""
    opp = _op(island_freg, 11.0, 3.3)
    plain, named = wl.linearisation.block_matrices(opp), wl.linear_blocks(opp)
    assert [b.name for b in plain] == [b.name for b in named]
    for p, n in zip(plain, named, strict=True):
        assert list(p.state_labels) == list(n.state_labels)
        assert list(p.input_labels) == list(n.input_labels)
        assert list(p.output_labels) == list(n.output_labels)
        for m in "ABCD":
            assert np.array_equal(np.asarray(getattr(p, m), float).reshape(
                np.shape(getattr(n, m))), np.asarray(getattr(n, m), float)), (p.name, m)
    a = wl.open_loop(opp, "beta", blocks=plain).L
    b = wl.open_loop(opp, "beta", blocks=named).L
    for m in "ABCD":
        assert np.array_equal(getattr(a, m), getattr(b, m))


@pytest.mark.parametrize("n_t", [1, 2, 3, 7, 64, 1201])
def test_step_states_by_doubling_equal_the_recursion(island_freg, n_t):
    """The linear step response is built by doubling (x_{m+j} = Ad^m x_j + x_m); it equals
    the recursion x_{k+1} = Ad x_k + bd to rounding, on the island's own discretised model
    at 8 m/s (30 states, a neutral mode and the -12 +- 24j pair) over 60 s at 0.05 s."""
    lin = wl.linearize(_op(island_freg, 8.0, 3.3))
    A, B = np.asarray(lin.A, float), np.asarray(lin.B, float)
    Ad, Bd = wl.compare._discretise(A, B, 0.05)
    bd = Bd[:, list(lin.input_labels).index("P_load")] * 2.0
    ref = np.zeros((A.shape[0], n_t))
    for k in range(1, n_t):
        ref[:, k] = Ad @ ref[:, k - 1] + bd
    X = wl.compare._step_states(Ad, bd, n_t)
    assert X.shape == ref.shape
    # per state, relative to its largest value (the states differ by orders of magnitude)
    scale = np.maximum(np.max(np.abs(ref), axis=1, keepdims=True), 1e-300)
    assert np.max(np.abs(X - ref) / scale) < 1e-10


def test_island_load_step_error_is_second_order(island_freg):
    """Load steps on the island with f-reg: the error relative to the peak falls in
    proportion to the step (first-order accurate linearisation); below 4 % at 0.25 MW (3.4 %
    with the calibrated T_w = 2.2 s, whose slower governor lets the pitch move further; it was
    under 3 % at T_w = 1.5 s)."""
    opp = _op(island_freg, 8.0, 3.3)
    e = [wl.step_compare(opp, "P_load", s, t_end=40.0, outputs=("omega", "beta", "f"),
                         min_peak={"beta": 1e-4}).worst[1] for s in (0.25, 1.0)]
    assert e[0] < 0.04
    assert e[0] < 0.4 * e[1]


def test_setpoint_linearisation_holds_only_inside_its_gates(turbines):
    """The variable set point (Fig. 4.5) is a smoothed switch: its Jacobian is exact for
    steps inside the gate widths, the 'track' mode is the better model for 0.2 m/s."""
    opp = _op(turbines["p-reg"], 8.0, 3.3)
    tiny = wl.step_compare(opp, "v", 0.002, t_end=40.0, min_peak={"beta": 1e-6})
    assert tiny.worst[1] < 0.01
    big = {m: wl.step_compare(opp, "v", 0.2, t_end=40.0, setpoint_mode=m,
                              min_peak={"beta": 1e-3}).worst[1] for m in ("surface", "track")}
    assert big["track"] < 0.3 < big["surface"]


# ------------------------------------------------------------------------------------------
def test_stability_report_quick(tmp_path):
    from wtcontrol.examples import saturated_droop
    from wtcontrol.studies import stability

    # with a user's control.tf (by factory name) and a user's control.nlsys
    res = stability.main(quick=True, out=tmp_path,
                         regulators=["wtcontrol.examples:synthetic_inertia",
                                     saturated_droop()])
    assert (tmp_path / "stability.md").is_file() and (tmp_path / "stability.json").is_file()
    assert (tmp_path / "trends.png").is_file()
    text = (tmp_path / "stability.md").read_text()
    assert "## Margins per regulator and operating point" in text
    for reg in ("wtcontrol.examples:synthetic_inertia", "saturated_droop"):
        assert f"### {reg}\n" in text
        rows = [r for r in res["grid"] if r["regulator"] == reg]
        assert rows and all(r["stable"] for r in rows)
        assert "user f" in rows[0]["loops"]
        assert math.isfinite(res["tuning"]["now"][reg]["zeta_min"])
    assert (tmp_path / "bode_wtcontrol_examples_synthetic_inertia.png").is_file()
    now = res["tuning"]["now"]
    assert now["f-reg"]["zeta_min"] >= stability.TARGETS["zeta"]
    assert now["f-reg"]["pm_min"] >= stability.TARGETS["pm_deg"]
    # the python-control cross-check ran on the documented sample, and only there
    assert res["cross_check_points"] == [[8.0, 3.3], [13.0, 3.3]]
    checked = [r for r in res["grid"] if r["cross_checked"]]
    assert {(r["v"], r["beta0"]) for r in checked} == {(8.0, 3.3), (13.0, 3.3)}
    assert res["n_loops_checked"] == sum(1 for r in checked for v in r["loops"].values() if v)
    assert all(d["kind"] in stability.DISAGREEMENT_KINDS for d in res["disagreements"])


def test_stability_worker_tasks_equal_this_process(tmp_path):
    """The full report spreads its points over worker processes (forkserver, one BLAS
    thread): a worker's row and grid summary are this process's, to the last bit; a sweep's
    multiplier 1 shares the default grid (its override is the default)."""
    from wtcontrol.runtime.workers import process_pool
    from wtcontrol.studies import stability

    asm = stability.islands()["f-reg"]
    k = float(asm.params["reg_k_fp"])
    assert stability.override_key(asm, {"reg_k_fp": k}) == ()
    assert stability.override_key(asm, {"reg_k_fp": 0.0}) == (("reg_k_fp", 0.0),)
    prm = {"reg_k_fp": 0.5 * k}
    with process_pool(1) as pool:
        rows = pool.submit(stability.rows_task, "f-reg", "f-reg", [(11.0, 3.3)], False)
        job = pool.submit(stability.job_task, "f-reg", "22%", prm, [(11.0, 3.3)], 20.0)
        (row, dis, summ), _ = rows.result()[0][0], rows.result()[1]
        jres, _ = job.result()
    here = stability.grid_row(asm, "f-reg", 11.0, 3.3, False, False)
    assert row == here[0] and summ == here[2] and dis == []
    assert jres["points"][(11.0, 3.3)] == stability.point_summary(asm, prm, 11.0, 3.3)
    assert jres["fstd"] == stability.frequency_stats(asm, prm, 20.0)


def test_loops_cut_by_a_limit_are_not_active(island_freg):
    """At full load (13 m/s, 3.3°) the power reference sits on its ceiling: the speed loop
    and the f-reg's frequency loop carry no gain, only the finite-difference Jacobian's
    round-off (max |L| ~ 1e-9, once reported with gain margins of 2e10).  They must count
    as open; the pitch loop, which regulates there, stays active (|L| of order 1)."""
    opp = _op(island_freg, 13.0, 3.3)
    loops = wl.standard_loops(island_freg)
    peak = {}
    for name in ("speed", "freg f", "pitch"):
        lp = wl.open_loop(opp, *loops[name])
        peak[name] = float(np.max(np.abs(wl.response._evaluator(lp.L)(np.logspace(-3, 2, 11)))))
        assert lp.active == (name == "pitch"), (name, peak)
    assert peak["speed"] < 1e-7 and peak["freg f"] < 1e-7 and peak["pitch"] > 1e-2
