"""Parameter sets (docs/model.md, Simulation and numerical choices) and turbine TOML files."""

import numpy as np
import pytest

from wtcontrol.core.params import (
    ParameterError,
    PitchParams,
    SpeedParams,
    TurbineParams,
    speed_curve_coefficients,
)
from wtcontrol.models.turbine import load_turbine_toml


def test_speed_curve_coefficients_match_thesis():
    # Sec. 3.6.1 (default) and Sec. 5.1 (modified), printed to 6 decimals in the thesis
    np.testing.assert_allclose(SpeedParams.default_curve().coefficients,
                               [0.370047, 1.098151, -0.468198], atol=1e-5)
    np.testing.assert_allclose(SpeedParams().coefficients,
                               [0.420989, 1.912509, -1.466922], atol=1e-5)


def test_speed_curve_needs_three_distinct_speeds():
    with pytest.raises(ParameterError, match="three distinct"):
        speed_curve_coefficients(0.1, 1e-3, (5.0, 5.0, 7.0))


def test_turbine_geometry_from_rated_power_and_tip_speed():
    tp = TurbineParams()
    # eq. 2.4 at rated wind with c_p,n: P_n = 0.5 rho pi R^2 c_pn v^3
    p = 0.5 * tp.rho * np.pi * tp.radius**2 * tp.cp_rated * tp.v_rated**3
    assert p == pytest.approx(3.075e6, rel=1e-12)
    assert tp.omega_n * tp.radius == pytest.approx(80.0)
    assert tp.lambda_rated == pytest.approx(6.6667, abs=1e-4)
    # Sec. 3.3 aggregation: a = sqrt(20), tip speed unchanged
    assert tp.farm_radius == pytest.approx(tp.radius * np.sqrt(20))
    assert tp.farm_omega_n * tp.farm_radius == pytest.approx(80.0)
    assert tp.farm_MVA == pytest.approx(61.5)


def test_out_of_range_names_key_value_and_range():
    with pytest.raises(ParameterError, match=r"pitch\.beta0 = 99.*out of range \[-10.0, 45.0\]"):
        PitchParams(beta0=99.0)


def test_non_number_rejected():
    with pytest.raises(ParameterError, match="must be a number"):
        PitchParams(kp="fast")


def test_unknown_key_rejected_with_allowed_list():
    with pytest.raises(ParameterError, match="unknown key.*'kpp'.*allowed"):
        PitchParams.from_mapping({"kpp": 1.0})


def test_flat_overrides_are_checked_against_the_declared_fields():
    from wtcontrol.core.params import check_params, field_of
    from wtcontrol.models.plants.hydro import HydroParams

    # the keys of a system's flat dict resolve to their declarations, a hydro unit's by
    # its number; keys no parameter set declares resolve to nothing
    assert field_of("conv_t_conv")[1].name == "t_conv"
    cls, f = field_of("h6_t_w")
    assert cls is HydroParams and f.name == "t_w"
    assert field_of("h0_t_w") is None and field_of("aero_cp") is None
    known = {"conv_t_conv": 0.05, "h3_t_w": 1.0, "aero_cp": None}
    check_params({"conv_t_conv": 0.001, "h3_t_w": 10, "aero_cp": [1, 2]}, known, "sys")
    for given, msg in [({"conv_t_conv": 0.0}, r"sys: conv_t_conv = 0\.0 s is out of range"),
                       ({"h3_t_w": 10.5}, r"h3_t_w = 10\.5 s is out of range \[0\.05, 10\]"),
                       ({"h3_t_w": np.inf}, "h3_t_w = inf is not finite"),
                       ({"conv_t_conv": True}, r"conv_t_conv must be a number \[s\]")]:
        with pytest.raises(ParameterError, match=msg):
            check_params(given, known, "sys")


def test_unknown_names_get_the_closest_known_ones():
    from wtcontrol.core.params import check_params, with_close_names

    assert with_close_names(["pitch_kpp", "zz", 3], ["pitch_kp", "pitch_ki"]) == \
        "'pitch_kpp' (did you mean 'pitch_kp' or 'pitch_ki'?), 'zz', 3"
    with pytest.raises(ParameterError, match=r"sys: unknown parameter\(s\) 'pitch_kpp' "
                       r"\(did you mean 'pitch_kp'\?\); the system has 1 parameters"):
        check_params({"pitch_kpp": 1.0}, {"pitch_kp": 1.0}, "sys")


def test_every_field_has_unit_and_source():
    for cls in (TurbineParams, SpeedParams, PitchParams):
        for row in cls.describe():
            assert row["unit"], row
            assert len(row["source"]) > 5, row


def test_toml_roundtrip_and_errors(tmp_path):
    good = tmp_path / "t.toml"
    good.write_text('farm = false\n[pitch]\nbeta0 = 3.3\n[speed]\ncurve = "default"\n')
    cfg = load_turbine_toml(good)
    assert cfg.pitch.beta0 == 3.3 and cfg.farm is False
    np.testing.assert_allclose(cfg.speed.coefficients, [0.370047, 1.098151, -0.468198],
                               atol=1e-5)

    bad_key = tmp_path / "k.toml"
    bad_key.write_text("[pitch]\nbeta_zero = 3.3\n")
    with pytest.raises(ParameterError, match=r"k\.toml \[pitch\]: unknown key.*'beta_zero'"):
        load_turbine_toml(bad_key)

    bad_range = tmp_path / "r.toml"
    bad_range.write_text("[turbine]\nv_rated = 100\n")
    with pytest.raises(ParameterError, match=r"r\.toml \[turbine\].*v_rated = 100"):
        load_turbine_toml(bad_range)

    bad_section = tmp_path / "s.toml"
    bad_section.write_text("[pitchh]\nbeta0 = 1\n")
    with pytest.raises(ParameterError, match="unknown key.*'pitchh'"):
        load_turbine_toml(bad_section)

    not_toml = tmp_path / "n.toml"
    not_toml.write_text("[pitch\nbeta0 = \n")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_turbine_toml(not_toml)

    with pytest.raises(ParameterError, match="no such file"):
        load_turbine_toml(tmp_path / "missing.toml")


def test_toml_with_cp_table(tmp_path):
    from wtcontrol.models.aero import analytic_surface, write_cp_ct_cq

    lam = np.linspace(2, 14, 25)
    beta = np.linspace(0, 20, 11)
    s = analytic_surface()
    write_cp_ct_cq(tmp_path / "Cp_Ct_Cq.txt", lam, beta, s(lam[:, None], beta[None, :]))
    (tmp_path / "t.toml").write_text('[aero]\ntable = "Cp_Ct_Cq.txt"\n')
    cfg = load_turbine_toml(tmp_path / "t.toml")
    assert cfg.surface(9.0, 0.0) == pytest.approx(s(9.0, 0.0), abs=2e-3)
