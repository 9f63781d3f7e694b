"""Scenario files and runs (shared by the studies, `wtcontrol simulate` and sweeps)."""

import numpy as np
import pytest

from wtcontrol.core.params import ParameterError
from wtcontrol.models.wind import WindDataError
from wtcontrol.runs.scenario import Scenario, load_scenario, run_scenario, wind_for


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_scenario_file_roundtrip(tmp_path):
    p = write(tmp_path, 'name = "a"\nregulator = "p-reg"\nbeta0 = 3.3\nduration = 60\n'
              '[wind]\nreference = "normal"\n[[load_steps]]\nt = 30\nP_load = 210\n'
              '[params]\nreg_k_ps = 0.4\n')
    sc = load_scenario(p)
    assert sc.regulator == "p-reg" and sc.load_steps == ((30.0, 210.0),)
    r = run_scenario(sc, traces=True)
    assert r["status"] == "ok"
    res = r["result"]
    # the load step is applied at 30 s and the frequency falls after it
    i = np.searchsorted(res.t, 30.0)
    assert res["P_load"][i - 1] == pytest.approx(203.0) and res["P_load"][i + 1] == 210.0
    assert res.params["reg_k_ps"] == 0.4


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('regulatr = "f-reg"\n', "unknown key.*'regulatr'"),
        ('regulator = "q-reg"\n', "regulator = 'q-reg'"),
        ("beta0 = 99\n", "beta0 = 99.0 deg out of range"),
        ("duration = -5\n", "duration = -5.0 s out of range"),
        ('case = "50%"\n', "case = '50%'"),
        ("duration = 60\n[[load_steps]]\nt = 100\nP_load = 200\n", "outside the run"),
        ("[[load_steps]]\nt = 10\n", "needs t .s. and P_load"),
        ('[wind]\nfoo = "x"\n', r"\[wind\]: give reference"),
        ('beta0 = "high"\n', "beta0 must be a number"),
    ],
)
def test_bad_scenarios(tmp_path, text, match):
    with pytest.raises(ParameterError, match=match):
        load_scenario(write(tmp_path, text))


def test_unknown_parameter_in_scenario(tmp_path):
    # caught when the file is read, naming the file and the [params] table
    with pytest.raises(ParameterError, match=r"s\.toml \[params\]: unknown parameter.*'reg_kfs'"):
        load_scenario(write(tmp_path, "duration = 10\n[params]\nreg_kfs = 1\n"))


def test_wind_file_too_short_and_bad(tmp_path):
    (tmp_path / "w.csv").write_text("time_s,wind_ms\n0,8\n1,8\n2,8\n")
    sc = load_scenario(write(tmp_path, 'duration = 60\n[wind]\nfile = "w.csv"\nrepresents = "farm"\n'))
    with pytest.raises(WindDataError, match="covers 0-2 s but scenario"):
        run_scenario(sc)
    (tmp_path / "n.csv").write_text("time_s,wind_ms\n0,8\n1,nan\n2,8\n")
    sc = load_scenario(write(tmp_path, 'duration = 2\n[wind]\nfile = "n.csv"\nrepresents = "farm"\n',
                             "n.toml"))
    with pytest.raises(WindDataError, match="n.csv"):
        run_scenario(sc)


def test_synthetic_wind_scenario():
    sc = Scenario(system="turbine", wind={"kind": "normal", "seed": 3}, duration=60.0)
    r = run_scenario(sc)
    assert r["status"] == "ok" and r["metrics"]["energy_MWh"] > 0


def test_wind_file_says_what_it_represents(tmp_path):
    t = np.arange(121.0)
    v = np.full(121, 8.0)
    v[60:63] = 5.0  # one anemometer's 3-s dip
    (tmp_path / "mast.csv").write_text("time_s,wind_ms\n" + "".join(
        f"{a},{b}\n" for a, b in zip(t, v, strict=True)))
    with pytest.raises(ParameterError, match="needs represents"):
        load_scenario(write(tmp_path, 'duration = 120\n[wind]\nfile = "mast.csv"\n'))
    with pytest.raises(ParameterError, match="represents = 'mast'"):
        load_scenario(write(tmp_path, '[wind]\nfile = "mast.csv"\nrepresents = "mast"\n'))
    text = 'duration = 120\n[wind]\nfile = "mast.csv"\nrepresents = "{}"\n'
    farm = wind_for(load_scenario(write(tmp_path, text.format("point"))))
    raw = wind_for(load_scenario(write(tmp_path, text.format("farm"))))
    assert raw.v.min() == 5.0
    # the dip reaches the aggregated farm attenuated by the rotor and farm filters
    assert 8.0 - farm.v.min() < 0.25 * 3.0
    turb = load_scenario(write(tmp_path, 'system = "turbine"\n' + text.format("point")))
    rotor = wind_for(turb)
    assert farm.v.min() > rotor.v.min() > 5.0
