"""Black start with an induction-motor load (Ch. 7): motor, SG/bus, builder, analysis."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from wtcontrol.core.params import ParameterError
from wtcontrol.models.blackstart import (
    black_start_inputs,
    build_black_start,
    check_event_times,
    matched_load_torque,
)
from wtcontrol.models.plants.motor import (
    MotorParams,
    _stator_current_sq,
    bus_slip,
    motor_power,
    pullout_slip,
    slip_for_power,
    slip_for_torque,
    thevenin_torque,
)
from wtcontrol.models.turbine import TurbineConfig
from wtcontrol.simulation import simulate

ROOT = Path(__file__).resolve().parents[1]
CIRCUIT = MotorParams().circuit


def _load_analysis():
    from wtcontrol.studies import ch7_black_start

    return ch7_black_start


# ------------------------------------------------------------------------------------------
# Motor equivalent circuit
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("f", [0.8, 1.0, 1.1])
@pytest.mark.parametrize("s", [-0.03, -0.001, 0.0, 0.002, 0.0045, 0.02, 0.2, 1.0])
def test_thevenin_torque_equals_air_gap_power_over_f(s, f):
    # air-gap power from the full circuit: P_in - r_s |I_s|^2 = f T_e (Thevenin is exact)
    rs, xls, xm, xlr, rr, v = CIRCUIT
    zr = complex(rr / s, f * xlr) if s != 0 else complex(math.inf, 0)
    zp = 1 / (1 / complex(0, f * xm) + (1 / zr if s != 0 else 0))
    z = complex(rs, f * xls) + zp
    i = v / z
    p_ag = abs(i) ** 2 * zp.real
    assert thevenin_torque(s, f, CIRCUIT) * f == pytest.approx(p_ag, rel=1e-10, abs=1e-14)
    t_e, p_in = motor_power(s, f, CIRCUIT)
    assert p_in == pytest.approx((v * i.conjugate()).real, rel=1e-10, abs=1e-14)
    assert _stator_current_sq(s, f, CIRCUIT) == pytest.approx(abs(i) ** 2, rel=1e-10)


def test_krause_machine_rated_slip_and_pullout():
    # 2250 hp, 1786 rpm of 1800: ~0.8 % slip at rated (1 pu) shaft power
    s = slip_for_power(1.0, 1.0, CIRCUIT)
    assert 0.006 < s < 0.01
    s_pk = pullout_slip(1.0, CIRCUIT)
    t_max = motor_power(s_pk, 1.0, CIRCUIT)[0]
    assert 0.04 < s_pk < 0.06 and 2.5 < t_max < 4.0
    for ds in (-1e-4, 1e-4):  # it is the maximum
        assert motor_power(s_pk + ds, 1.0, CIRCUIT)[0] < t_max
    with pytest.raises(ParameterError, match="pull-out"):
        slip_for_torque(1.1 * t_max, 1.0, CIRCUIT)


@pytest.mark.parametrize("omega_m", [0.7, 0.99, 1.05])
@pytest.mark.parametrize("p_inj", [0.0, 0.0005, 0.3, 0.61, 1.025])
def test_bus_slip_solves_the_power_balance(omega_m, p_inj):
    s = bus_slip(p_inj, omega_m, CIRCUIT)
    f = omega_m / (1 - s)
    assert abs(s) < pullout_slip(omega_m, CIRCUIT)
    assert motor_power(s, f, CIRCUIT)[1] == pytest.approx(p_inj, abs=1e-13)


# ------------------------------------------------------------------------------------------
# Builder, equilibrium, event checks
# ------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def systems():
    out = {}
    for reg in ("mppt", "f-reg"):
        asm = build_black_start(regulator=reg)
        out[reg] = (asm, matched_load_torque(asm))
    return out


@pytest.fixture(scope="module")
def runs(systems):
    """The thesis's constant-wind cases (7.2.1, 7.2.2), 160 s."""
    out = {}
    for reg, (asm, t0) in systems.items():
        out[reg] = simulate(asm, black_start_inputs(9.6, t0, 160.0), 160.0)
    return out


def test_equilibrium_matches_thesis_operating_point(systems):
    asm, t_load = systems["f-reg"]
    prm = asm.check_params(None)
    x0, op = asm.equilibrium({"v": 9.6, "breaker": 1.0, "T_load": t_load}, prm)
    assert op["P_wind"] == pytest.approx(1.83, abs=0.005)  # Sec. 7.2: 1.83 MW at 9.6 m/s
    assert op["P_motor"] == pytest.approx(op["P_wind"], abs=1e-9)
    assert op["P_sg"] == pytest.approx(0.0, abs=1e-9)
    assert 0 < op["slip"] < 0.01  # subsynchronous, motoring (Sec. 7.2.1)
    dx = np.empty(x0.size)
    asm.fast.rhs(x0, np.array([9.6, 1.0, t_load]), asm.layout.pack_params(prm),
                 np.zeros(asm.layout.nw), dx)
    assert np.max(np.abs(dx)) < 1e-12


def test_mismatched_loading_is_carried_by_the_sg(systems):
    asm, t_load = systems["mppt"]
    _, op = asm.equilibrium({"v": 9.6, "breaker": 1.0, "T_load": 1.1 * t_load},
                            asm.check_params(None))
    assert op["P_sg"] == pytest.approx(op["P_motor"] - op["P_wind"], abs=1e-12)
    assert op["P_sg"] > 0.1
    with pytest.raises(ParameterError, match="breaker closed"):
        asm.equilibrium({"v": 9.6, "breaker": 0.0, "T_load": t_load}, asm.params)


def test_steady_state_before_the_trip_is_flat(systems):
    asm, t_load = systems["f-reg"]
    x0, _ = asm.equilibrium({"v": 9.6, "breaker": 1.0, "T_load": t_load}, asm.params)
    res = simulate(asm, black_start_inputs(9.6, t_load, 45.0, t_trip=None, ramp=None), 45.0)
    assert res.ok
    keep = res.t <= 40.0
    for name, x in zip(asm.state_names, x0, strict=True):
        # LSODA noise at the solver tolerance (rtol 1e-6, atol 1e-8) only
        assert np.max(np.abs(res[name][keep] - x)) < 1e-6, name
    assert np.max(np.abs(res["f_Hz"][keep] - 50.0)) < 1e-6


def test_power_balance_holds_after_the_trip(runs):
    for reg, res in runs.items():
        assert res.ok, (reg, res.summary_line())
        after = res.t >= 45.0
        # the converter is the only source: P_motor(f, omega_m) = P_wind (Newton in the bus)
        assert np.max(np.abs(res["P_motor"][after] - res["P_wind"][after])) < 1e-9
        assert np.all(res["P_sg"][after] == 0.0)
        # always: P_wind + P_sg = P_motor
        assert np.max(np.abs(res["P_wind"] + res["P_sg"] - res["P_motor"])) < 1e-9
        # and the motor stays subsynchronous (Sec. 7.2.1)
        assert np.all(res["omega_m"][after] < res["f"][after])


def test_torque_ramp_raises_frequency_and_freg_limits_it(runs):
    dev = {}
    for reg, res in runs.items():
        f0 = float(np.interp(100.0, res.t, res["f_Hz"]))
        assert f0 == pytest.approx(50.0, abs=1e-4)  # smooth trip
        dev[reg] = float(np.max(np.abs(res["f_Hz"][res.t >= 100.0] - f0)))
        assert res["f_Hz"][-1] > f0 + 0.1  # the torque decrease raises f (Sec. 7.2.1)
    # constant power into a constant-torque load: omega_m rises by ~1/0.9 without control
    assert runs["mppt"]["f"][-1] == pytest.approx(1 / 0.9, rel=0.01)
    assert dev["f-reg"] < 0.2 * dev["mppt"]  # Sec. 7.2.2
    res = runs["f-reg"]
    assert res["beta"][-1] > 2.0 and res["P_wind"][-1] < 0.95 * res["P_wind"][0]


def test_interconnect_reference_agrees_with_the_fast_path(systems):
    asm, t_load = systems["f-reg"]
    inp = black_start_inputs(9.6, t_load, 6.0, t_trip=2.0, ramp=(3.0, 5.0))
    fast = simulate(asm, inp, 6.0)
    ref = simulate(asm, inp, 6.0, path="interconnect")
    assert fast.ok and ref.ok
    for name, tol in (("f", 1e-5), ("omega_m", 1e-5), ("P_wind", 1e-4), ("beta", 1e-3)):
        np.testing.assert_allclose(np.interp(fast.t, ref.t, ref[name]), fast[name], atol=tol)


def test_frequency_collapse_is_reported(systems):
    asm, t_load = systems["mppt"]
    inp = black_start_inputs(9.6, t_load, 120.0, ramp=None)
    inp["T_load"] = {"steps": [(0.0, t_load), (50.0, 1.5 * t_load)]}
    res = simulate(asm, inp, 120.0)
    assert res.status == "frequency collapse"
    assert 50.0 < res.events[-1]["t"] < 60.0
    assert res.t[-1] == pytest.approx(res.events[-1]["t"])
    # Fig. 7.7 style: the time axis ends with the run, every event line is named
    from wtcontrol.studies.ch7_black_start import fig_grid

    fig = fig_grid(res, "collapse")
    for ax in fig.axes:
        assert ax.get_xlim() == pytest.approx((0.0, res.t[-1]))
        assert "[" in ax.get_ylabel() and ax.get_ylabel().endswith("]")
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["SG trip (45 s)", f"frequency collapse at {res.t[-1]:.1f} s"]
    assert not any(ax.get_legend() for ax in fig.axes)  # the legend is off the data


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"t_trip": -1.0}, "negative"),
        ({"t_trip": 250.0}, "outside the run"),
        ({"t_trip": 200.0}, "outside the run"),
        ({"t_trip": 0.0}, "outside the run"),
        ({"t_trip": math.nan}, "not finite"),
        ({"ramp": (125.0, 100.0)}, "ends .* before it starts"),
        ({"ramp": (100.0, 100.0)}, "ends .* before it starts"),
        ({"ramp": (-5.0, 10.0)}, "negative"),
        ({"ramp": (100.0, 201.0)}, "after the run"),
        ({"ramp": (100.0,)}, "start, end"),
    ],
)
def test_bad_event_times_are_rejected(kw, match):
    with pytest.raises(ParameterError, match=match):
        black_start_inputs(9.6, 0.6, 200.0, **kw)
    with pytest.raises(ParameterError, match=match):
        check_event_times(200.0, **{"t_trip": 45.0, "ramp": (100.0, 125.0), **kw})


def test_bad_runs_and_configs_are_rejected():
    with pytest.raises(ParameterError, match="t_end"):
        black_start_inputs(9.6, 0.6, -10.0)
    with pytest.raises(ParameterError, match="ramp_fraction"):
        black_start_inputs(9.6, 0.6, 200.0, ramp_fraction=1.5)
    with pytest.raises(ParameterError, match="one turbine"):
        build_black_start(TurbineConfig(farm=True))
    with pytest.raises(ParameterError, match="unknown regulator"):
        build_black_start(regulator="pid")


def test_ramp_shape():
    inp = black_start_inputs(9.6, 0.6, 200.0)
    t, v = inp["T_load"]
    assert np.interp([50.0, 100.0, 112.5, 125.0, 200.0], t, v) == pytest.approx(
        [0.6, 0.6, 0.57, 0.54, 0.54])
    assert inp["breaker"] == {"steps": [(0.0, 1.0), (45.0, 0.0)]}


# ------------------------------------------------------------------------------------------
# Analysis (quick mode, seeded stand-in wind)
# ------------------------------------------------------------------------------------------
def test_analysis_quick_writes_summary(tmp_path):
    mod = _load_analysis()
    wind = mod.stand_in_wind(300.0, seed=3)
    out = mod.main(quick=True, out=tmp_path, wind=wind)
    path = tmp_path / "ch7" / "summary.json"
    summary = json.loads(path.read_text())
    assert set(summary["cases"]) == {"7.2.1", "7.2.2", "7.2.3"}
    assert summary["wind"]["mean_ms"] == pytest.approx(9.6)
    for row in summary["claims"]:
        assert set(row) == {"claim", "thesis", "ours", "holds", "note", "kind", "values", "rule"}
        assert isinstance(row["holds"], bool)
    lo = summary["least_pitch_offset"]
    assert {"tight", "survival"} <= set(lo)
    assert all(p.suffix == ".png" and (tmp_path / "ch7" / p).is_file()
               for p in map(Path, summary["figures"]))
    c1, c2 = summary["cases"]["7.2.1"], summary["cases"]["7.2.2"]
    assert c2["ramp_excursion_max_Hz"] < c1["ramp_excursion_max_Hz"]
    assert out["report"].startswith("## Black start") and "| claim |" in out["report"]
    assert mod.report_section(out) == mod.report_section(summary) == out["report"]
    # the numbers by hand (constant 9.6 m/s; after the trip the turbine alone feeds the
    # motor; a constant-torque load ramped down by RAMP_FRACTION):
    from wtcontrol.models.blackstart import RAMP_FRACTION

    for c in (c1, c2):
        assert c["status"] == "ok" and c["settled_after_s"] is not None
        # settled: the motor's torque is the load's, 0.9 of the initial
        assert c["T_motor_at_end_pu"] == pytest.approx((1 - RAMP_FRACTION) * c["T_load0_pu"],
                                                       rel=1e-4)
        # and the motor draws what the turbine gives (the SG has gone)
        assert c["P_motor_at_end_MW"] == pytest.approx(c["P_wind_at_end_MW"], abs=1e-6)
        # the bus frequency is the motor's synchronous speed: omega_m / (1 - s)
        lo, hi = (50.0 * c["omega_m_at_end_pu"] / (1.0 - s)
                  for s in (c["slip_after_trip_min"], c["slip_after_trip_max"]))
        assert lo - 1e-6 <= c["f_at_end_Hz"] <= hi + 1e-6
    # MPPT does not see the frequency: the same 1.83 MW throughout (Sec. 7.2), so the
    # motor's speed rises as the torque falls, omega_m ~ P / T: by 1/0.9 (0.5 %, the losses)
    assert c1["P_wind_after_trip_max_MW"] - c1["P_wind_after_trip_min_MW"] < 1e-9
    assert c1["P_wind_at_end_MW"] == pytest.approx(1.83, abs=0.005)
    assert c1["omega_m_at_end_pu"] / c1["omega_m_at_ramp_start_pu"] == pytest.approx(
        1 / (1 - RAMP_FRACTION), rel=5e-3)
    # f-reg: the high frequency pitches the blades and lowers the turbine power
    assert c2["beta_at_end_deg"] > 1.0 and c2["P_wind_at_end_MW"] < c1["P_wind_at_end_MW"] - 0.05


# ------------------------------------------------------------------------------------------
# Sec. 7.2.3 as the thesis describes it
# ------------------------------------------------------------------------------------------
def test_load_types_and_errors():
    from wtcontrol.models.blackstart import LOAD_TYPES, load_params

    assert LOAD_TYPES == {"constant-torque": 0.0, "fan": 2.0}
    assert load_params("fan") == {"motor_load_exp": 2.0}
    with pytest.raises(ParameterError, match="unknown motor load 'pump'"):
        load_params("pump")


def test_ride_through_ensemble_setup():
    """The motor is matched to the deloaded turbine's steady power at 9.6 m/s (beta0 = 6 deg:
    1.49 MW, not the undeloaded 1.83 MW nor the 1.97 MW the trip-matching gave); the wind
    is the normal synthesis with the rotor filter only, at mean 9.6 m/s, not rescaled; the
    share counts runs that reach 160 s without a monitor firing."""
    from wtcontrol.models.wind import synthesise

    mod = _load_analysis()
    e = mod.ride_through_ensemble((0, 1), load="constant-torque")
    assert e["P_matched_MW"] == pytest.approx(1.485, abs=0.005)
    assert e["n"] == 2 and e["t_end_s"] == 160.0
    assert e["share"] == pytest.approx(e["ride_through"] / 2)
    for r in e["rows"]:
        w = synthesise("normal", r["seed"], duration=160.0, farm=False, v_mean=9.6, band=None)
        assert r["wind_mean_ms"] == pytest.approx(float(np.mean(w.v)))
        assert r["rides_through"] == (r["status"] == "ok" and r["t_end_s"] >= 160.0 - 1e-6)
    # seed 1 (the farm-scale model's single-rotor wind): the wind is at 8.5 m/s at the trip,
    # below what the deloaded turbine needs to supply 1.49 MW; the constant-torque motor
    # collapses the frequency
    r1 = e["rows"][1]
    assert r1["wind_at_trip_ms"] < 9.0 and r1["status"] == "frequency collapse"
    fan = mod.ride_through_ensemble((1,), load="fan")
    assert fan["P_matched_MW"] == pytest.approx(e["P_matched_MW"])
    assert fan["T_load0_pu"] != pytest.approx(e["T_load0_pu"], abs=1e-4)  # T(1-s)^2 = T_e
    # a fan-type load sheds power as the frequency falls: the same seed rides through
    assert fan["rows"][0]["rides_through"]


def test_7_2_3_report_states_scaling_and_judges_on_the_ensemble(tmp_path):
    mod = _load_analysis()
    out = mod.main(quick=True, out=tmp_path, seeds=(0, 3))
    s = out["summary"]
    c3 = s["cases"]["7.2.3"]
    assert c3["load_matching"]["P_matched_MW"] == pytest.approx(1.485, abs=0.005)
    assert c3["beta0_deg"] == 6.0
    assert f"scaled by {s['wind']['scale_factor']:.4f}" in out["report"]
    assert "rotor filter only" in out["report"]
    assert set(s["ride_through"]) == {"constant-torque", "fan"}
    row = next(r for r in s["claims"] if r["claim"].startswith("With beta0 = 6 deg the system "
                                                               "rides through"))
    k = s["ride_through"]["constant-torque"]["ride_through"]
    assert row["ours"].startswith(f"{k}/2 seeds ride through to 160 s")
    assert row["holds"] == (k / 2 >= 0.5)
