"""A turbine described as its datasheet describes it: the shipped
IEA-15-240-RWT file (ROSCO turbine_params names, physical units) reaches the steady
operating points it must, and bad files are refused naming the file and the key."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator
from scipy.optimize import brentq

import wtcontrol as wt
from wtcontrol.core.params import ParameterError
from wtcontrol.models.turbine import (
    RATED_SPEED_AT,
    load_turbine_toml,
    shipped_turbines,
    turbine_file,
)

DATA = Path(wt.__file__).parent / "data" / "turbines"
# the datasheet values of the shipped file (ROSCO IEA15MW.yaml, OpenFAST ElastoDyn/ServoDyn)
P_RATED, ETA, R, OMEGA_N, RHO = 15.0e6, 0.95756, 120.97, 0.7916813478, 1.225
J = 310619488.0 + 1836784.0


@pytest.fixture(scope="module")
def cfg():
    return load_turbine_toml("IEA-15-240-RWT")


@pytest.fixture(scope="module")
def asm(cfg):
    return wt.build_turbine(cfg)


def _table():
    """The raw Cp table of the shipped file, read here without wtcontrol's reader."""
    lines = (DATA / "Cp_Ct_Cq.IEA15MW.txt").read_text().splitlines()
    head = {k: i for i, line in enumerate(lines) for k in ("Pitch", "TSR", "Power")
            if line.startswith("#") and k in line}
    pitch = np.array(lines[head["Pitch"] + 1].split(), float)
    tsr = np.array(lines[head["TSR"] + 1].split(), float)
    rows = [ln.split() for ln in lines[head["Power"] + 1:] if ln.strip()][:tsr.size]
    return tsr, pitch, np.array(rows, float)


def test_shipped_and_bases(cfg) -> None:
    assert "IEA-15-240-RWT" in shipped_turbines()
    assert turbine_file("IEA-15-240-RWT") == DATA / "IEA-15-240-RWT.toml"
    t = cfg.turbine
    assert not cfg.farm and cfg.datasheet is not None
    # the per-unit bases reproduce the physical quantities
    assert t.s_base_MVA == pytest.approx(P_RATED / ETA / 1e6, rel=1e-12)
    assert t.radius == pytest.approx(R, rel=1e-12)
    assert t.omega_n == pytest.approx(OMEGA_N, rel=1e-12)
    assert t.h_inertia == pytest.approx(0.5 * J * OMEGA_N**2 / (P_RATED / ETA), rel=1e-12)
    assert t.generator_efficiency == ETA
    assert cfg.pitch.rate_max == pytest.approx(math.degrees(0.0349), rel=1e-12)  # 2.0 deg/s
    assert cfg.speed.omega_min == pytest.approx(0.523598775 / OMEGA_N, rel=1e-12)  # 5 rpm
    assert cfg.speed.p_max == 1.0


@pytest.mark.parametrize("v", [12.0, 16.0, 20.0, 24.0])
def test_rated_power_at_rated_speed_and_table_pitch(asm, v) -> None:
    """Above rated wind the closed loop settles (from a step out of 12 / 14 m/s) at rated
    rotor speed and rated *electrical* power, with the pitch that solves
    c_p(lambda_rated, beta) = P_mech / (0.5 rho A v^3), lambda_rated = omega_n R / v, found
    here from the datasheet values alone."""
    v0 = 14.0 if v == 12.0 else 12.0
    res = wt.simulate(asm, {"v": {"steps": [(0.0, v0), (10.0, v)]}}, 200.0)
    assert res.ok
    last = slice(-100, None)  # the last 10 s
    assert np.ptp(res["beta"][last]) < 1e-6  # settled
    assert res["omega"][-1] == pytest.approx(1.0, abs=1e-9)
    assert res["omega"][-1] * res.params["aero_tip_speed"] / R == pytest.approx(OMEGA_N,
                                                                                 rel=1e-9)
    assert res["P_elec_MW"][-1] == pytest.approx(P_RATED / 1e6, rel=1e-9)
    assert res["P_mech_MW"][-1] == pytest.approx(P_RATED / ETA / 1e6, rel=1e-9)
    lam = OMEGA_N * R / v
    need = (P_RATED / ETA) / (0.5 * RHO * math.pi * R**2 * v**3)
    surface = asm.meta["config"].surface
    beta = brentq(lambda b: surface(lam, b) - need, 0.0, 30.0, xtol=1e-12)
    # same c_p surface, settled loop: only the solver tolerances remain
    assert res["beta"][-1] == pytest.approx(beta, abs=1e-6)
    # against the raw table interpolated linearly (not wtcontrol's bicubic patches):
    # the two interpolants of a 1 deg x 0.5 grid differ by up to 0.05 deg here
    tsr, pitch, cp = _table()
    lin = RegularGridInterpolator((tsr, pitch), cp)
    beta_lin = brentq(lambda b: float(lin([[lam, b]])[0]) - need, 0.0, 30.0, xtol=1e-12)
    assert res["beta"][-1] == pytest.approx(beta_lin, abs=0.1)


@pytest.mark.parametrize("v", [8.0, 9.0])
def test_below_rated_tracks_the_table_optimum(asm, v) -> None:
    """Below rated wind (between 5 rpm and rated speed) the pitch stays at 0 and c_p sits
    at the table's optimum: within 1 %, since the speed curve reaches rated speed at
    RATED_SPEED_AT = 95 % of rated power and so runs a few per cent above lambda_opt (the
    optimum is flat there: -0.5 % c_p at +6 % lambda)."""
    res = wt.simulate(asm, {"v": {"steps": [(0.0, 10.0), (10.0, v)]}}, 200.0)
    assert res.ok and RATED_SPEED_AT == 0.95
    tsr, pitch, cp = _table()
    cp_max_table = cp[:, pitch == 0.0].max()  # at the nodes
    cp_max, lam_opt = asm.meta["config"].surface.maximum(0.0)  # between them
    assert cp_max == pytest.approx(cp_max_table, rel=2e-3)
    assert res["beta"][-1] == pytest.approx(0.0, abs=1e-9)
    assert 0.99 * cp_max <= res["c_p"][-1] <= cp_max
    assert lam_opt < res["lam"][-1] < 1.07 * lam_opt
    assert 0.66 < res["omega"][-1] < 1.0  # on the curve, between the speed limits


def _write(tmp_path, turbine: str, extra: str = "") -> Path:
    p = tmp_path / "t.toml"
    p.write_text(f"farm = false\n[turbine]\n{turbine}\n{extra}")
    return p


_GOOD = ("rated_power = 15.0e6\nrated_rotor_speed = 0.7916813478\nrotor_radius = 120.97\n"
         "v_rated = 10.74\nrotor_inertia = 310619488.0\n")


def test_rpm_variant_and_defaults(tmp_path) -> None:
    a = load_turbine_toml(_write(tmp_path, _GOOD))
    b = load_turbine_toml(_write(tmp_path, _GOOD.replace("rated_rotor_speed = 0.7916813478",
                                                         "rated_rotor_speed_rpm = 7.56")))
    assert b.turbine.omega_n == pytest.approx(7.56 * math.pi / 30, rel=1e-12)
    assert b.turbine.omega_n == pytest.approx(a.turbine.omega_n, rel=1e-6)
    assert a.turbine.generator_efficiency == 1.0 and a.turbine.s_base_MVA == 15.0
    assert a.pitch.rate_max == wt.params.PitchParams().rate_max  # not given: the default


@pytest.mark.parametrize("turbine, match", [
    (_GOOD + "tip_radius = 120.0", r"t\.toml \[turbine\]: unknown key\(s\) 'tip_radius'"),
    (_GOOD + "s_base_MVA = 15.0", r"t\.toml \[turbine\]: 's_base_MVA' \(the per-unit "
                                  r"description\) mixed with the datasheet"),
    (_GOOD.replace("rotor_radius = 120.97", "rotor_radius = -5.0"),
     r"t\.toml \[turbine\]: turbine\.rotor_radius = -5\.0 m is out of range"),
    (_GOOD.replace("rated_power = 15.0e6", "rated_power = 15.0"),
     r"t\.toml \[turbine\]: turbine\.rated_power = 15\.0 W is out of range"),
    (_GOOD + "generator_efficiency = 95.756", r"generator_efficiency = 95\.756 is a "
                                              r"fraction .* GenEff is in %"),
    (_GOOD.replace("rotor_inertia = 310619488.0\n", ""), r"t\.toml \[turbine\]: datasheet "
                                                         r"description needs rotor_inertia"),
    (_GOOD.replace("rotor_radius = 120.97", "rotor_radius = 60.0"), r"above the Betz limit"),
    (_GOOD + "rated_rotor_speed_rpm = 7.56", r"both 'rated_rotor_speed' \[rad/s\] and "
                                             r"'rated_rotor_speed_rpm' given"),
    (_GOOD + "max_pitch_rate = 0.0349\n[pitch]\nrate_max = 2.0",
     r"\[pitch\] rate_max and \[turbine\] max_pitch_rate both given"),
])
def test_bad_datasheet_is_refused(tmp_path, turbine, match) -> None:
    with pytest.raises(ParameterError, match=match):
        load_turbine_toml(_write(tmp_path, turbine))


def test_readme_shows_the_example_scenario() -> None:
    import re

    root = Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text()
    blocks = [b for b in re.findall(r"^```toml\n(.*?)^```", readme, re.S | re.M)
              if 'turbine = "IEA-15-240-RWT"' in b]
    example = (root / "examples" / "iea15_turbine.toml").read_text()
    assert blocks and example.endswith(blocks[0])
    assert "wtcontrol simulate examples/iea15_turbine.toml" in readme


def test_simulate_cli_runs_the_worked_example(tmp_path, capsys) -> None:
    """``wtcontrol simulate`` on the README's example scenario: electrical and mechanical
    power both in the summary and the time series; the printed line reports the rotor, not
    a grid frequency a lone turbine does not have."""
    import pandas as pd

    from wtcontrol.cli import main

    root = Path(__file__).resolve().parents[1]
    scen = tmp_path / "iea15.toml"
    text = (root / "examples" / "iea15_turbine.toml").read_text()
    scen.write_text(text.replace("duration = 300.0", "duration = 60.0"))
    assert main(["simulate", str(scen), "--out", str(tmp_path / "out")]) == 0
    line = capsys.readouterr().out
    assert "rotor speed" in line and "nadir" not in line, line
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    m = s["metrics"]
    assert m["P_elec_max_MW"] == pytest.approx(m["P_mech_max_MW"] * ETA, rel=1e-12)
    assert m["P_elec_max_MW"] == pytest.approx(15.0, rel=1e-3)  # above rated: at its limit
    assert s["turbine"]["rotor_radius"] == R
    df = pd.read_csv(tmp_path / "out" / "timeseries.csv", index_col="t_s")
    np.testing.assert_allclose(df["P_elec_MW"], df["P_g_pu"] * P_RATED / 1e6, rtol=1e-12)


def test_scenario_wind_follows_the_turbines_rotor(tmp_path) -> None:
    """A synthetic scenario wind is rotor-averaged over the scenario's own rotor (the
    IEA-15's 120.97 m), not the thesis's 46.6 m, unless ``radius_m`` says otherwise."""
    from wtcontrol.models.wind import synthesise
    from wtcontrol.runs.scenario import load_scenario, wind_for

    root = Path(__file__).resolve().parents[1]
    text = (root / "examples" / "iea15_turbine.toml").read_text()
    lines = [ln for ln in text.splitlines() if not ln.startswith("radius_m")]
    scen = tmp_path / "iea15.toml"
    scen.write_text("\n".join(lines).replace("duration = 300.0", "duration = 60.0") + "\n")
    got = wind_for(load_scenario(scen))
    kw = dict(duration=60.0, method="filter", farm=False, v_mean=13.0, band=(3.0, 25.0))
    own = synthesise("normal", 1, radius_m=R, **kw)
    thesis = synthesise("normal", 1, **kw)
    # the same series up to rounding (1e-6 m/s: the two paths' floating-point operations
    # may be ordered differently), four orders of magnitude below what tells the rotors apart
    np.testing.assert_allclose(got.v, own.v, rtol=0, atol=1e-6)
    assert np.max(np.abs(got.v - thesis.v)) > 0.01  # the two rotors average differently
