"""c_p surfaces (docs/model.md, Turbine; thesis Sec. 5.1, 6.2) and the Cp_Ct_Cq reader."""

import numpy as np
import pytest

from wtcontrol.models.aero import CpTableError, analytic_surface, read_cp_ct_cq, write_cp_ct_cq


def test_analytic_anchors():
    s = analytic_surface()
    cp_max, lam_opt = s.maximum(0.0)
    assert cp_max == pytest.approx(0.50, abs=1e-3)  # Sec. 5.1: c_p,max = 0.50
    assert lam_opt == pytest.approx(9.0, abs=0.02)  # lambda_opt ~ 9
    assert s(80 / 12, 0.0) == pytest.approx(0.4254, abs=2e-4)  # c_p,n (Sec. 5.1)


def test_monotonic_in_pitch_and_never_negative():
    s = analytic_surface()
    lam = np.linspace(2, 18, 60)[:, None]
    beta = np.linspace(0, 30, 121)[None, :]
    cp = s(lam, beta)
    assert np.all(cp >= 0)
    assert np.all(np.diff(cp, axis=1) <= 1e-12)  # falls with pitch everywhere


def test_smooth_where_it_reaches_zero():
    # derivative continuous across the softplus floor: central differences agree
    s = analytic_surface()
    b = np.linspace(15, 30, 3001)
    d = np.gradient(s(7.0, b), b)
    assert np.max(np.abs(np.diff(d))) < 1e-3


def _grid():
    lam = np.linspace(2, 14, 25)
    beta = np.linspace(0, 20, 11)
    cp = analytic_surface()(lam[:, None], beta[None, :])
    return lam, beta, cp


def test_cp_ct_cq_reader_reproduces_nodes_and_is_c1(tmp_path):
    lam, beta, cp = _grid()
    f = tmp_path / "Cp_Ct_Cq.txt"
    write_cp_ct_cq(f, lam, beta, cp)
    s = read_cp_ct_cq(f)
    # at the nodes the table is reproduced to the file's 6 decimals (no floor on the values)
    np.testing.assert_allclose(s(lam[:, None], beta[None, :]), cp, atol=5.0e-7)
    # between nodes: close to the analytic surface it was sampled from
    lt = np.linspace(3, 13, 41)
    err = np.abs(s(lt, 2.5) - analytic_surface()(lt, 2.5))
    assert err.max() < 5e-3
    # C1: derivative along lambda has no jumps at the nodes
    x = np.linspace(5.0, 9.0, 4001)
    d = np.gradient(s(x, 3.0), x)
    assert np.max(np.abs(np.diff(d))) < 5e-3


def test_reader_errors(tmp_path):
    f = tmp_path / "bad.txt"
    f.write_text("# Pitch angle vector\n0 1 2\n# TSR vector\n4 5\n# Power coefficient\n"
                 "0.1 0.2\n0.3 0.4\n")
    with pytest.raises(CpTableError, match="2 rows of \\[2\\] values; expected 2 rows.*3"):
        read_cp_ct_cq(f)
    g = tmp_path / "nonnum.txt"
    g.write_text("# Pitch angle vector\n0 x\n")
    with pytest.raises(CpTableError, match="nonnum.txt:2: not a row of numbers"):
        read_cp_ct_cq(g)
    h = tmp_path / "missing.txt"
    h.write_text("# Pitch angle vector\n0 1\n# TSR vector\n4 5\n")
    with pytest.raises(CpTableError, match="missing section 'cp'"):
        read_cp_ct_cq(h)
    with pytest.raises(CpTableError, match="no such file"):
        read_cp_ct_cq(tmp_path / "nope.txt")


def test_rosco_style_header(tmp_path):
    # the layout ROSCO writes, with entry counts in the headers and thrust/torque tables
    f = tmp_path / "Cp_Ct_Cq.NREL.txt"
    f.write_text(
        "# ----- Rotor performance tables for the NREL-5MW wind turbine -----\n"
        "# ------------ Written on Jan-13-22 using the ROSCO toolbox ------------\n\n"
        "# Pitch angle vector, 2 entries - x axis (matrix columns) (deg)\n0.0  10.0\n"
        "# TSR vector, 2 entries - y axis (matrix rows) (-)\n4.0  8.0\n"
        "# Wind speed vector - z axis (m/s)\n10.0\n\n# Power coefficient\n\n"
        "0.1 0.2\n0.3 0.4\n\n#  Thrust coefficient\n\n0.5 0.6\n0.7 0.8\n\n"
        "#  Torque coefficient\n\n0.01 0.02\n0.03 0.04\n")
    s = read_cp_ct_cq(f)
    assert s(8.0, 0.0) == pytest.approx(0.3, abs=1e-9)
    assert s(4.0, 10.0) == pytest.approx(0.2, abs=1e-9)


def _raw_fit(lam, beta):
    """The analytic fit's formula without its softplus floor (the coefficients of docs/model.md, Turbine):
    negative at high pitch, like the braking region of public rotor-performance tables."""
    x = 1.0 / lam - 0.035
    return 0.2861 * (116.0 * x - 0.02 * beta - 0.015 * beta**2.5 - 2.204) * np.exp(-17.51 * x)


def test_negative_cp_entries_are_kept(tmp_path):
    """Negative c_p (aerodynamic braking) in a Cp_Ct_Cq table is kept,
    not floored to ~0: the nodes come back exactly, negative ones included, and the
    interpolant is negative between negative nodes."""
    lam = np.array([2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0])
    beta = np.array([0.0, 5.0, 10.0, 15.0, 20.0, 30.0])
    cp = np.round(_raw_fit(lam[:, None], beta[None, :]), 6)
    assert (cp < 0).sum() >= 10  # a third of the table brakes, as in the NREL tables
    f = tmp_path / "Cp_Ct_Cq.braking.txt"
    write_cp_ct_cq(f, lam, beta, cp)
    s = read_cp_ct_cq(f)
    np.testing.assert_allclose(s(lam[:, None], beta[None, :]), cp, atol=1e-12)
    assert s(12.0, 30.0) == pytest.approx(cp[5, 5]) and cp[5, 5] < -0.5
    assert s(13.0, 25.0) < 0  # between four negative nodes
    # and the rotor brakes there: negative aerodynamic torque
    from wtcontrol.models.plants import aerodynamics
    from wtcontrol.models.turbine import TurbineConfig

    cfg = TurbineConfig(surface=s, farm=False)
    aero = aerodynamics(cfg.turbine, s, farm=False)
    v = cfg.turbine.v_tip_max / 12.0  # lambda = 12 at omega = 1 pu
    y = aero._out(0.0, np.zeros(0), np.array([v, 1.0, 30.0]))
    names = list(aero.output_labels)
    assert y[names.index("c_p")] == pytest.approx(cp[5, 5])
    assert y[names.index("T_m")] < 0 and y[names.index("P_aero")] < 0


def test_closed_loop_copes_with_braking_torque(tmp_path):
    """A turbine on a table with negative entries: the equilibrium solver and the closed loop
    run through a gust to 24 m/s and back (the pitch passes regions where neighbouring
    nodes brake), settling at the table's own full-load and partial-load points."""
    from wtcontrol.models.turbine import TurbineConfig, build_turbine
    from wtcontrol.simulation import simulate

    lam = np.arange(2.0, 14.01, 1.0)
    beta = np.arange(0.0, 30.01, 2.5)
    cp = _raw_fit(lam[:, None], beta[None, :])
    assert (cp < 0).mean() > 0.3
    f = tmp_path / "Cp_Ct_Cq.braking.txt"
    write_cp_ct_cq(f, lam, beta, cp)
    asm = build_turbine(TurbineConfig(surface=read_cp_ct_cq(f)))
    _, op = asm.equilibrium({"v": 24.0}, asm.params)
    assert op["branch"] == "full load"
    t = np.array([0.0, 10.0, 40.0, 140.0, 170.0, 600.0])
    v = np.array([9.0, 9.0, 24.0, 24.0, 9.0, 9.0])
    res = simulate(asm, {"v": (t, v)}, 600.0)
    assert res.ok
    i = np.searchsorted(res.t, 140.0)
    assert res["beta"][i] == pytest.approx(op["beta"], abs=0.05)
    _, op9 = asm.equilibrium({"v": 9.0}, asm.params)
    assert res["P_g"][-1] == pytest.approx(op9["P_g"], abs=2e-3)


def test_softplus_shortcut_is_the_full_formula_bit_for_bit():
    """Far above the floor the compiled softplus returns x without exp and log1p:
    the term it drops is below half an ulp of x, so the value is the full formula's."""
    import math

    from wtcontrol.models.aero import _softplus

    s = 0.005
    rng = np.random.default_rng(3)
    xs = np.r_[np.linspace(-0.1, 0.6, 2001), rng.uniform(0.0, 2.0, 2000), 40 * s,
               np.nextafter(40 * s, 1.0)]
    for x in xs:
        full = (x + s * math.log1p(math.exp(-x / s)) if x > 0.0
                else s * math.log1p(math.exp(x / s)))
        assert _softplus(x, s) == full, x


def test_cp_at_zero_pitch_skips_the_power_term_exactly():
    # b ** 2.5 is not evaluated at b = 0 (below rated): the same value as with it
    from wtcontrol.models.aero import cp_eval

    cpv = analytic_surface().packed
    for lam in np.linspace(2.0, 14.0, 121):
        with_term = cp_eval(lam, 1e-300, cpv)  # b > 0: the pow branch, b**2.5 underflows
        assert cp_eval(lam, 0.0, cpv) == cp_eval(lam, -1.0, cpv)
        assert cp_eval(lam, 0.0, cpv) == pytest.approx(with_term, rel=0, abs=1e-15)


def test_cp_power_term_without_pow_matches_pow():
    # the usual exponent 2.5 is evaluated as b b sqrt(b) (no pow call in a deloaded
    # turbine's right-hand side): within 3 ulp of b ** 2.5, and c_p within 1e-14 relative
    # (1e-15 absolute where the bracket cancels towards c_p = 0) of the formula with pow
    import math

    from wtcontrol.models.aero import _softplus, cp_eval

    bs = np.r_[np.linspace(0.0, 45.0, 4501), np.geomspace(1e-12, 1.0, 200)]
    exact = bs ** 2.5
    fast = bs * bs * np.sqrt(bs)
    assert np.all(np.abs(fast - exact) <= 3 * np.spacing(exact))
    surf = analytic_surface()
    cpv = np.asarray(surf.packed, float)
    assert cpv[0] == 0.0 and cpv[8] == 2.5
    for lam in np.linspace(2.0, 14.0, 25):
        for b in np.linspace(0.5, 30.0, 60):
            x = 1.0 / lam - cpv[7]
            raw = cpv[1] * (cpv[2] * x - cpv[3] * b - cpv[4] * b ** 2.5 - cpv[5]) * math.exp(
                -cpv[6] * x)
            ref = _softplus.py_func(raw, cpv[9])
            assert cp_eval(lam, b, cpv) == pytest.approx(ref, rel=1e-14, abs=1e-15)
