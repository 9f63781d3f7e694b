"""The robustness map: design generator, verdict rule, crossover finder, least
deloading, sensitivity indices and a resumed tiny map."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from wtcontrol.analysis import uncertainty as rb
from wtcontrol.core.params import ParameterError
from wtcontrol.runs import sweep


# ------------------------------------------------------------------------------------------
# The parameter table and the design generator
# ------------------------------------------------------------------------------------------
def test_parameter_table_has_range_unit_source():
    names = [p.name for p in rb.PARAMETERS]
    assert names == ["t_w", "gov_scale", "ti", "spacing_d", "inertia_scale", "d_load",
                     "wind_share", "layout", "decay_scale", "lf_level", "speed_kp_scale",
                     "speed_ki_scale", "k_fs_scale", "k_fp_scale", "k_ps_scale", "k_pp_scale"]
    for p in rb.PARAMETERS:
        assert p.lo < p.hi and p.unit and len(p.source) > 20
        assert p.lo <= p.nominal <= p.hi
    # the TI range is IEC's NTM at 8.5 m/s: class C expected to class A 90 % quantile
    ti = rb.parameter("ti")
    assert ti.lo == pytest.approx(0.12 * (0.75 * 8.5 + 3.8) / 8.5, abs=1e-4)
    assert ti.hi == pytest.approx(0.16 * (0.75 * 8.5 + 5.6) / 8.5, abs=1e-4)
    assert rb.parameter("wind_share").used_in == "crossover"
    with pytest.raises(ParameterError, match="unknown uncertain parameter"):
        rb.parameter("nope")


@pytest.mark.parametrize("method,n,size", [("lhs", 7, 7), ("sobol", 8, 8),
                                           ("saltelli", 4, 4 * (15 + 2))])
def test_design_ranges_size_reproducible(method, n, size):
    X = rb.design(method, n, seed=3)
    assert X.shape == (size, len(rb.MAP_PARAMETERS))
    for j, p in enumerate(rb.MAP_PARAMETERS):
        assert np.all(X[:, j] >= p.lo) and np.all(X[:, j] <= p.hi), p.name
        # on the parameter's grid (so that cases and wind fields are shared)
        k = X[:, j] / p.step
        on_grid = np.isclose(k, np.round(k), atol=1e-6) | np.isin(X[:, j], [p.lo, p.hi])
        assert on_grid.all(), p.name
    assert np.array_equal(X, rb.design(method, n, seed=3))
    assert not np.array_equal(X, rb.design(method, n, seed=4))


def test_lhs_is_stratified():
    """A Latin hypercube puts the k-th smallest value of every column in the k-th of n equal
    slices of the range; rounding to the parameter grid is monotone, so after it the k-th
    value is within half a grid step of its slice."""
    n = 10
    X = rb.design("lhs", n, seed=0)
    k = np.arange(n)
    for j, p in enumerate(rb.MAP_PARAMETERS):
        w = (p.hi - p.lo) / n
        xs = np.sort(X[:, j])
        assert np.all(xs >= p.lo + k * w - p.step / 2 - 1e-9), p.name
        assert np.all(xs <= p.lo + (k + 1) * w + p.step / 2 + 1e-9), p.name


def test_design_bad_input():
    with pytest.raises(ParameterError, match="design method"):
        rb.design("grid", 4)
    with pytest.raises(ParameterError, match="positive integer"):
        rb.design("lhs", 0)


def test_nominal_point_is_the_default_model():
    """model_overrides at the nominal point reproduce the default governor (Kundur's rule at
    the calibrated T_w, M = 5.26 s) and inertia of Table 6.1; the 36 % case keeps the 22 %
    gains."""
    from wtcontrol.models.plants.hydro import HydroParams
    from wtcontrol.models.plants.island import IslandParams

    hp, ip = HydroParams(), IslandParams()
    for case, units in (("22%", (1, 2, 3, 4, 5, 6)), ("36%", (1, 3, 4, 6))):
        o = rb.model_overrides({}, case)
        assert sorted(k for k in o if k.endswith("_kp") and k.startswith("h")) == \
            sorted(f"h{i}_kp" for i in units)
        for i in units:
            assert o[f"h{i}_kp"] == pytest.approx(hp.kp, rel=1e-9)
            assert o[f"h{i}_t_w"] == hp.t_w
        assert o["h1_h_inertia"] == 2.0 and o["h6_h_inertia"] == 3.0
        assert o["isl_ki"] == pytest.approx(ip.ki, rel=1e-9)
        assert o["isl_d_load"] == 0.0
    farm = {"model": "farm-scale", "layout": "compact", "decay_scale": 1.0, "lf_level": 1.0}
    assert rb.wind_overrides({}) == {**farm, "ti": rb.parameter("ti").nominal}
    assert rb.wind_overrides({}, "extreme") == farm
    assert rb.wind_overrides({"layout": 1.0, "spacing_d": 5.0}, "extreme")["layout"] == "row"
    assert "spacing_m" not in rb.wind_overrides({"layout": 1.0, "spacing_d": 5.0})  # its 5 D
    from wtcontrol.models.wind import rotor_radius

    assert rb.wind_overrides({"spacing_d": 5.0})["spacing_m"] == pytest.approx(
        10.0 * rotor_radius())
    # the speed PI's and the regulators' gains at their defaults, +/- 50 % by their scales
    from wtcontrol.core.params import RegulatorParams, SpeedParams

    o = rb.model_overrides({}, "22%", "c-reg")
    assert (o["speed_kp"], o["speed_ki"]) == (SpeedParams().kp, SpeedParams().ki)
    rp = RegulatorParams()
    assert [o[k] for k in ("reg_k_fs", "reg_k_fp", "reg_k_ps", "reg_k_pp")] == \
        [rp.k_fs, rp.k_fp, rp.k_ps, rp.k_pp]
    assert "reg_k_fs" not in rb.model_overrides({})  # MPPT has no regulator gains
    o = rb.model_overrides({"k_fp_scale": 0.5, "speed_kp_scale": 1.5}, "22%", "f-reg")
    assert o["reg_k_fp"] == pytest.approx(0.5 * rp.k_fp)
    assert o["speed_kp"] == pytest.approx(1.5 * SpeedParams().kp)
    o = rb.model_overrides({"gov_scale": 1.2, "inertia_scale": 1.5})
    assert o["h5_h_inertia"] == pytest.approx(4.5)
    from wtcontrol.models.plants.hydro import M_22, T_W_CALIBRATED, kundur_gains

    kp, ki = kundur_gains(T_W_CALIBRATED, 1.5 * M_22)
    assert o["h2_kp"] == pytest.approx(1.2 * kp) and o["isl_ki"] == pytest.approx(1.2 * ki)
    assert rb.farm_rating_MVA(0.3) == pytest.approx(0.3 * 285.0)


# ------------------------------------------------------------------------------------------
# The verdict rule on hand-made cases
# ------------------------------------------------------------------------------------------
def _X(n=40, seed=0):
    return rb.design("lhs", n, seed=seed)


def test_verdict_robust_and_does_not_hold():
    X = _X()
    s = np.ones(len(X))
    s[:3] = 0.5  # 3 of 40 points below 0.9: still >= 90 % of the points hold
    assert rb.verdict(s, X)["verdict"] == "robust"
    s[:5] = 0.5  # 5 of 40: no longer
    assert rb.verdict(s, X)["verdict"] != "robust"
    assert rb.verdict(np.zeros(len(X)) + 0.05, X)["verdict"] == "does not hold"
    assert rb.verdict([math.nan] * 3, None)["verdict"] == "not evaluated"


def test_verdict_depends_on_t_w_with_its_boundary():
    X = _X()
    j = [p.name for p in rb.MAP_PARAMETERS].index("t_w")
    s = np.where(X[:, j] < 1.7, 1.0, 0.0)
    v = rb.verdict(s, X)
    assert v["verdict"] == "depends on t_w"
    assert v["holds_below"] is True and v["accuracy"] == 1.0
    below, above = X[X[:, j] < 1.7, j].max(), X[X[:, j] >= 1.7, j].min()
    assert below < v["boundary"] < above
    assert "holds for t_w < 1." in v["text"]
    # the other direction, and on another parameter
    k = [p.name for p in rb.MAP_PARAMETERS].index("d_load")
    v = rb.verdict(np.where(X[:, k] > 1.2, 0.95, 0.2), X)
    assert v["verdict"] == "depends on d_load" and v["holds_below"] is False
    assert "holds for d_load >" in v["text"]


def test_verdict_depends_on_the_series():
    X = _X()
    rng = np.random.default_rng(1)
    v = rb.verdict(rng.uniform(0.3, 0.8, len(X)), X)
    assert v["verdict"] == "depends on the series"
    # a boundary through too few points is not sought
    v = rb.verdict([1.0, 0.0, 1.0, 0.0], X[:4])
    assert v["verdict"] == "depends on the series" and "too few points" in v["text"]


# ------------------------------------------------------------------------------------------
# Crossover and least deloading
# ------------------------------------------------------------------------------------------
def test_crossover_on_a_synthetic_monotone_case():
    shares = np.array([0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45])
    for x0 in (0.17, 0.27, 0.33, 0.44):
        c = rb.crossover_share(shares, 2.0 * (shares - x0))  # linear: exact
        assert c["censored"] == "" and c["share"] == pytest.approx(x0)
    # monotone but non-linear: within the grid cell that brackets the root
    c = rb.crossover_share(shares, np.tanh(8 * (shares - 0.31)))
    assert 0.30 < c["share"] < 0.35
    assert rb.crossover_share(shares, shares + 1.0) == {"share": 0.15, "censored": "below"}
    assert rb.crossover_share(shares, shares - 1.0) == {"share": 0.45, "censored": "above"}
    # positive, then negative again at the top: it does not stay superior
    m = np.array([-1, -1, 1, 1, 1, 1, -1.0])
    assert rb.crossover_share(shares, m)["censored"] == "above"
    # a dip inside: the crossover is after the last non-positive share
    m = np.array([-1, 1, -1, 1, 1, 1, 1.0])
    assert rb.crossover_share(shares, m)["share"] == pytest.approx(0.275)
    with pytest.raises(ParameterError):
        rb.crossover_share([0.3, 0.2], [1, 2])


def test_least_offset_and_band():
    offs = [-1.0, 0.0, 1.0, 3.3, 6.0]
    assert rb.least_offset(offs, [False, False, True, True, True]) == 1.0
    assert rb.least_offset(offs, [False] * 5) is None
    b = rb.band([1.0] * 18 + [None, None], upper=6.0)
    assert b["p50"] == 1.0 and b["p95"] is None and b["not_met"] == 2
    b = rb.band([0.0, 1.0, 2.0, 3.0], upper=6.0)
    assert (b["p5"], b["p95"]) == (0.0, 3.0)


# ------------------------------------------------------------------------------------------
# Sensitivity indices (SALib)
# ------------------------------------------------------------------------------------------
def test_sobol_indices_of_an_additive_function():
    """Y = a1 u1 + a2 u2 with u uniform on [0, 1]: S_i = a_i^2 / (a1^2 + a2^2), the other
    parameters 0.  With the Saltelli design's 64 x 8 points the estimates are within ~0.1."""
    X = rb.design("saltelli", 64, seed=0)
    u = (X - [p.lo for p in rb.MAP_PARAMETERS]) / [p.hi - p.lo for p in rb.MAP_PARAMETERS]
    y = 2.0 * u[:, 0] + 1.0 * u[:, 4]
    s = rb.sensitivity(X, y, "saltelli")
    assert s["names"][0] == "t_w"
    assert s["ST"][0] == pytest.approx(0.8, abs=0.12)
    assert s["ST"][4] == pytest.approx(0.2, abs=0.1)
    assert max(abs(s["ST"][j]) for j in (1, 2, 3, 5)) < 0.05
    r = rb.sensitivity(rb.design("lhs", 64, seed=0), y[:64] * 0 + np.arange(64), "lhs")
    assert r["ST"] is None and len(r["S1"]) == len(rb.MAP_PARAMETERS)
    assert rb.sensitivity(X, np.ones(len(X)), "saltelli") is None  # constant: nothing


@pytest.mark.parametrize("n", [60, 40, 30])
def test_rbd_fast_indices_on_small_lhs_designs(n):
    """RBD-FAST on an n-point Latin hypercube (the medium maps): the harmonics stay below
    n/4, so the bias correction does not divide by zero (it did at n = 40 with SALib's
    M = 10), and a parameter the output depends on strongly ranks first."""
    X = rb.design("lhs", n, seed=1)
    u = (X - [p.lo for p in rb.MAP_PARAMETERS]) / [p.hi - p.lo for p in rb.MAP_PARAMETERS]
    r = rb.sensitivity(X, 3.0 * u[:, 0] + 0.1 * u[:, 1], "lhs")
    assert r is not None and len(r["S1"]) == len(rb.MAP_PARAMETERS)
    assert np.all(np.isfinite(r["S1"]))
    if n >= 40:
        assert int(np.argmax(r["S1"])) == 0, r["S1"]


def test_full_time_estimate():
    from wtcontrol.studies import robustness as study

    w = np.array([0.01] * 9 + [1.01])  # median 10 ms; one case with 1 s of wind generation
    e = study.full_time_estimate(w, 120.0, 2)
    per = (10 * 0.01 * 5 + 1.0) / 10
    assert e["per_case_s"] == pytest.approx(per)
    assert e["wall_s"] == pytest.approx(per * study.full_cases_estimate() / 2)
    assert study.full_time_estimate([], 120.0, 2) is None


# ------------------------------------------------------------------------------------------
# A tiny map, interrupted and resumed
# ------------------------------------------------------------------------------------------
class _Stop(Exception):
    pass


def test_tiny_map_resumes_after_interruption(tmp_path):
    """Two points, one seed pair, 30-s runs: stopped after 5 cases, then resumed -- only
    the missing cases run; the report section names every claim's verdict, the crossover
    beside 25 % and the deloading bands."""
    from wtcontrol.studies import robustness as study

    kw = dict(quick=True, out=tmp_path, workers=1, progress=False, points=2, seeds=1,
              duration=30.0)
    seen = []

    def stop(rec):
        seen.append(rec["case_id"])
        if len(seen) == 5:
            raise _Stop

    with pytest.raises(_Stop):
        study.main(**kw, on_result=stop)
    # the hook runs after its batch's file is written: the first batch is on disk
    saved = sweep._read_records(tmp_path / "robustness" / "runs")
    assert set(seen) <= set(saved) and 5 <= len(saved) <= sweep.BATCH_MAX
    r = study.main(**kw)
    assert r["ran_now"] == r["cases"] - len(saved)
    assert r["cases"] == 2 * (4 * 3 + 5 + 4 + 2 + 2 * len(study.QUICK_SHARES))
    assert len(r["claims"]) >= 29
    assert all(c["v_verdict"] for c in r["claims"])
    md = study.report_section(r)
    assert "### The crossover wind share" in md and "thesis's 25%" in md
    assert "Nordic normal band" in md and "| c-reg |" in md
    for c in r["claims"]:
        assert c["claim"] in md
    # true by construction (monotone c_p): energy falls with deloading at every point.  It
    # failed at every point while the analysis read the sweep table's unit-named columns
    # (beta0_deg) by their bare names and lost the offset from the run key.
    energy = [c for c in r["claims"] if c["kind"] == "consistency"
              and c["claim"].startswith("Energy yield falls with deloading")]
    assert len(energy) == 1 and energy[0]["mean_share"] == 1.0, energy
    assert set(r["figures"]) == set(study.FIGS.values()) - {study.FIGS["sobol"]} or \
        set(r["figures"]) == set(study.FIGS.values())
    # the table's CSV, written in a thread beside the analysis, is the table's Parquet
    runs = tmp_path / "robustness" / "runs"
    csv = pd.read_csv(runs / "results.csv", index_col="case_id")
    pq = pd.read_parquet(runs / "results.parquet")
    assert list(csv.index) == list(pq.index) and len(csv) == r["cases"]
    assert np.allclose(csv["energy_MWh"], pq["energy_MWh"], rtol=0, atol=0, equal_nan=True)
    assert not list(runs.glob(".*.tmp"))  # no temporary file left
    # a third call runs nothing
    assert study.main(**kw, make_figures=False)["ran_now"] == 0
    # with a published full map, the report gives that map first and this run after it
    pub = dict(r, quick=False, full=True,
               publication={"command": "wtcontrol robustness --out m", "commit": "0000000",
                            "date": "2026-12-15", "machine": "test", "workers": 1,
                            "wall_s": 3600.0})
    md2 = study.report_section(dict(r, published_full=pub))
    assert (md2.index("## Robustness map: the conclusions")
            < md2.index("### Robustness map, quick version") > 0)
    assert "commit 0000000" in md2 and "**1.00 h**" in md2
    assert "(robustness/full/fig_robust_deloading.png)" in md2
    assert "#### The crossover wind share" in md2  # the quick run's, one level down


def test_cli_bad_input_exits_2(tmp_path, capsys):
    from wtcontrol.cli import main

    assert main(["robustness", "--out", str(tmp_path), "--points", "0"]) == 2
    err = capsys.readouterr().err
    assert "wtcontrol robustness: error" in err and "points 0" in err
    assert not (tmp_path / "robustness").exists()


def test_sweep_takes_the_farm_spacing_as_a_wind_factor():
    from wtcontrol.runs.sweep import WIND_FACTORS, sweep_from_mapping

    assert "spacing_m" in WIND_FACTORS
    with pytest.raises(ParameterError, match=r"spacing_m = 1\.0: a turbine spacing"):
        sweep_from_mapping({"factors": {"spacing_m": [1.0]}})


def test_publish_script_refuses_a_reduced_map_and_records_the_publication(tmp_path):
    import importlib.util
    import json
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "publish_robustness", Path(__file__).parents[1] / "analyses" / "publish_robustness.py")
    pub = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(pub)
    (tmp_path / "robustness").mkdir()
    summary = {"full": False, "settings": {"n": 2}, "wall_s": 12.5, "runs": "/local/path",
               "status_counts": {"ok": 3}, "x": 0.123456789}
    (tmp_path / "robustness" / "summary.json").write_text(json.dumps(summary))
    with pytest.raises(pub.PublishError, match="not a full map"):
        pub.publish(tmp_path, "abc", 2, "test", target=tmp_path / "out.json")
    assert not (tmp_path / "out.json").exists()
    summary["full"] = True
    (tmp_path / "robustness" / "summary.json").write_text(json.dumps(summary))
    out = json.loads(pub.publish(tmp_path, "abc", 2, "test",
                                 target=tmp_path / "out.json").read_text())
    assert out["runs"] is None and out["x"] == 0.123457
    assert out["publication"]["commit"] == "abc" and out["publication"]["wall_s"] == 12.5



def test_published_full_map_is_complete():
    """The full map shipped with wtcontrol (wtcontrol/data/robustness_full.json): at least
    200 points x 20 seed pairs, every claim judged at every point, the
    crossover from nearly every point x pair, both deloading bands over every point, and a
    publication record the report quotes."""
    import re

    from wtcontrol.studies import robustness as study

    pub = study.published()
    assert pub is not None and pub["full"] is True and pub["quick"] is False
    # it loads under the study's own name, and speaks of the project alone
    assert pub["study"] == "robustness map"
    text = (Path(study.__file__).parents[1] / "data" / study.PUBLISHED_NAME).read_text()
    assert not re.search(r"[Ii]ssue \d|[Ss]ession", text)
    npts = len(pub["design"])
    assert npts >= 200 and pub["pairs"] >= 20
    assert {k: pub["settings"][k] for k in study.FULL} == study.FULL
    assert set(pub["status_counts"]) == {"ok"}, pub["status_counts"]
    assert len(pub["claims"]) >= 29
    for c in pub["claims"]:
        assert c["v_verdict"] and len(c["shares"]) == npts, c["claim"]
    cr = pub["crossover"]
    assert cr["n"] >= 0.9 * npts * pub["pairs"] and 0.15 <= cr["median"] <= 0.45
    assert set(pub["deloading"]) == set(study.CRITERIA)
    for d in pub["deloading"].values():
        for reg in study.REGS:
            assert d["per_regulator"][reg]["offset_band"]["n"] == npts
    pb = pub["publication"]
    assert re.fullmatch(r"[0-9a-f]{7,40}", pb["commit"]) and pb["wall_s"] > 0
    md = study.report_section(pub)
    assert f"commit {pb['commit']}" in md and "The crossover wind share" in md


def test_claims_figure_drawn_by_a_shared_worker_is_the_same_file(tmp_path):
    """Inside `wtcontrol reproduce` the map's largest figure (the claims) is drawn by a
    worker of the shared pool beside the others: the same files, byte for byte, as drawn
    in this process (the published full map's figures)."""
    from wtcontrol.runtime.workers import shared_pool, shared_view
    from wtcontrol.studies import robustness as study

    pub = study.published()
    X = np.asarray(pub["design"], float)
    here = study.figures(pub, X, tmp_path / "here")
    with shared_pool(2):
        there = study.figures(pub, X, tmp_path / "pool", pool=shared_view())
    assert here == there and study.FIGS["claims"] in here
    for n in here:
        assert (tmp_path / "here" / n).read_bytes() == (tmp_path / "pool" / n).read_bytes(), n


# ------------------------------------------------------------------------------------------
# The analysis's index and its sensitivity indices in a pool
# ------------------------------------------------------------------------------------------
def test_table_index_finds_runs_as_the_table_names_them():
    """The table is indexed once: by the point's overrides, then the run's settings; a
    missing value (NaN, None) matches a setting not given, an integer seed its float; a key
    given twice takes the later row; a run's metrics are its numbers (not bools or text)."""
    import pandas as pd

    from wtcontrol.studies import robustness as study

    frame = pd.DataFrame({
        "case_id": ["a", "b", "c", "d"], "kind": ["normal"] * 4, "case": ["22%"] * 4,
        "regulator": ["mppt", "f-reg", "f-reg", "f-reg"], "beta0_deg": [-1.0, 3.3, 3.3, 3.3],
        "pitch_regulated": [True] * 4, "seed": [1000, 1000, 1001, 1001],
        "reg_k_fs": [np.nan, 5.0, 5.0, 5.0], "ti": [0.17] * 4,
        "status": ["ok", "ok", "stall", "ok"], "nadir_Hz": [49.6, 49.7, 49.1, 49.8],
        "energy_MWh": [4.0, 3.9, 3.8, 3.7]}).set_index("case_id")
    frame.attrs["factor_columns"] = {"beta0": "beta0_deg"}
    tab = study._Table(frame)
    assert tab.pt_cols == ["reg_k_fs", "ti"]
    ref = tab.get(kind="normal", case="22%", regulator="mppt", beta0=-1, pitch_regulated=True,
                  seed=1000, ti=0.17)
    assert ref is not None and ref["energy_MWh"] == 4.0 and ref["reg_k_fs"] != ref["reg_k_fs"]
    kp = tab.point_key({"reg_k_fs": 5, "ti": 0.17})
    run = dict(kind="normal", case="22%", regulator="f-reg", beta0=3.3, pitch_regulated=True)
    assert tab.find(kp, seed=1000, **run) == 1
    assert tab.find(kp, seed=1001.0, **run) == 3  # rows 2 and 3 share a key: the later one
    assert tab.find(kp, seed=1002, **run) is None
    assert tab.find(tab.point_key({"reg_k_fs": 6.0, "ti": 0.17}), seed=1000, **run) is None
    m = study._Metrics(tab, 1)
    assert m["nadir_Hz"] == 49.7 and m["beta0"] == 3.3 and m["seed"] == 1000.0
    for c in ("status", "pitch_regulated", "kind", "absent"):
        assert c not in m
    assert dict(m) == {"beta0": 3.3, "seed": 1000.0, "reg_k_fs": 5.0, "ti": 0.17,
                       "nadir_Hz": 49.7, "energy_MWh": 3.9}
    assert len(m) == 6


class _BrokenPool:
    """A pool whose tasks are lost (a worker killed)."""

    def submit(self, fn, *args, **kwargs):
        from concurrent.futures import Future
        from concurrent.futures.process import BrokenProcessPool

        fut = Future()
        fut.set_exception(BrokenProcessPool("a worker died"))
        return fut


def test_sensitivities_in_a_pool_are_the_same_indices():
    """The sensitivity indices computed in worker processes are those computed here (the
    same seeded computation); a lost worker's are computed here; None is no output."""
    from concurrent.futures import ProcessPoolExecutor

    from wtcontrol.studies import robustness as study

    X = rb.design("lhs", 40, seed=study.DESIGN_SEED)
    u = (X - X.min(0)) / np.ptp(X, 0)
    ys = [3.0 * u[:, 0] + 0.1 * u[:, 1], None, u[:, 2] ** 2]
    here = [f.result() for f in study._sensitivities(X, ys, "lhs")]
    assert here[1] is None and int(np.argmax(here[0]["S1"])) == 0
    assert int(np.argmax(here[2]["S1"])) == 2
    with ProcessPoolExecutor(2) as pool:
        there = [f.result() for f in study._sensitivities(X, ys, "lhs", pool)]
    assert there == here
    assert [f.result() for f in study._sensitivities(X, ys, "lhs", _BrokenPool())] == here
