"""The statistical Chapter 6: quick mode, verdicts, Pareto, resume."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wtcontrol.studies import ch6_island, ch6_statistics
from wtcontrol.studies.ch6_statistics import main, report_section, verdict

VERDICTS = {"holds with confidence", "depends on the series", "does not hold"}


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    return out, main(quick=True, out=out, progress=False)


def test_summary_and_figures(quick):
    out, res = quick
    s = json.loads((out / "stats" / "summary.json").read_text())
    assert s["quick"] and s["n_seeds"] == 4 and s["duration_s"] == 120.0
    assert s["status_counts"] == {"ok": s["cases"]}
    for comp, cases in ch6_statistics.comparisons().items():
        assert set(s["comparisons"][comp]) == set(cases), comp
        for st in s["comparisons"][comp].values():
            assert st["energy_yield"]["n"] == 4 and st["nadir_Hz"]["n"] == 4
    # energy yield is relative to MPPT 0° on the same series
    ref = s["comparisons"]["deloading (Sec. 6.3, Table 6.2)"]["MPPT 0°"]["energy_yield"]
    assert ref["min"] == ref["max"] == pytest.approx(1.0)
    dl = s["comparisons"]["deloading (Sec. 6.3, Table 6.2)"]
    assert dl["MPPT 6.0°"]["energy_yield"]["max"] < dl["MPPT 3.3°"]["energy_yield"]["min"] < 1
    for f in s["figures"]:
        assert (out / "stats" / f).stat().st_size > 10_000, f
    assert len(s["figures"]) == 6
    assert not list(out.rglob(".*.tmp"))


def test_every_claim_of_the_single_series_study_is_judged(quick):
    _, res = quick
    texts = [c["claim"] for c in res["claims"]]
    assert len(texts) >= 30 and len(set(texts)) == len(texts)
    for c in res["claims"]:
        assert c["n"] == 4 and 0 <= c["holds"] <= 4 and c["verdict"] in VERDICTS
        assert c["fraction"] == pytest.approx(c["holds"] / 4)
    # the verdict counts cover the validation rows only
    val = [c for c in res["claims"] if c["kind"] == "validation"]
    assert 0 < len(val) < len(texts)
    assert sum(res["verdict_counts"].values()) == len(val)
    # each count recounted: the single-series judgement (ch6_island.evaluate) on the runs
    # of each series pair picked from the raw sweep table here, normal seed i with extreme
    # seed i -- what the study counts is that, pair by pair
    k = np.zeros(len(texts), int)
    for sn, sx in zip(res["seeds"]["normal"], res["seeds"]["extreme"], strict=True):
        cl = ch6_island.evaluate(_pair_runs(quick, sn, sx), None)["claims"]
        assert [c["claim"] for c in cl] == texts
        k += [c["holds"] for c in cl]
    assert [c["holds"] for c in res["claims"]] == k.tolist()
    for c in res["claims"]:
        assert c["verdict"] == verdict(c["holds"], c["n"])[0], c["claim"]


def _pair_runs(quick, sn: int, sx: int) -> dict[str, dict]:
    """The runs of one series pair from the sweep's result files, keyed for evaluate."""
    from wtcontrol.runs.sweep import results_table, sweep_from_mapping
    from wtcontrol.studies.ch6_island import all_cases

    out, res = quick
    if not hasattr(_pair_runs, "frame"):
        mapping, _ = ch6_statistics.sweep_mapping(res["n_seeds"], res["duration_s"])
        f = results_table(sweep_from_mapping(mapping), out / "stats" / "runs")
        _pair_runs.frame = f.rename(columns={c: n for n, c in f.attrs["factor_columns"].items()})
    f = _pair_runs.frame
    gains = [c for c in f.columns if c.startswith("reg_k_")]
    plain = f[f[gains].isna().all(axis=1)] if gains else f
    runs = {}
    for name, sc in all_cases(res["duration_s"]).items():
        if sc.params:  # the Fig. 4.6 set-point runs: not in the sweep, not judged
            continue
        sel = plain[(plain["kind"] == sc.wind) & (plain["case"] == sc.case)
                    & (plain["regulator"] == sc.regulator) & (plain["beta0"] == sc.beta0)
                    & (plain["pitch_regulated"].astype(bool) == sc.pitch_regulated)
                    & (plain["seed"] == (sx if sc.wind == "extreme" else sn))]
        assert len(sel) == 1, (name, len(sel))
        r = sel.iloc[0]
        runs[name] = {"status": r["status"], "metrics": {  # every number of the row
            m: float(v) for m, v in r.items()
            if isinstance(v, (int, float, np.number)) and not isinstance(v, (bool, np.bool_))}}
    return runs


def test_claims_over_seeds_agree_with_their_shown_numbers(quick):
    from wtcontrol.studies.claims import check_claims

    check_claims(quick[1]["claims"])


def test_verdict_rule():
    assert verdict(45, 50)[0] == "holds with confidence"
    assert verdict(44, 50) == ("depends on the series",
                               "holds more often than not (sign test p = 1.6e-08)")
    assert verdict(5, 50)[0] == "does not hold"
    assert verdict(25, 50) == ("depends on the series", "no significant lean")
    assert verdict(0, 0)[0] == "not evaluated"


def _designs_frame(rows):
    """A results table with one series per (regulator, beta0): energy yield, std, nadir."""
    import pandas as pd

    recs = []
    for reg, b0, e, std, nadir in rows:
        recs.append({"kind": "normal", "case": "22%", "regulator": reg, "beta0": b0,
                     "pitch_regulated": True, "gain_scale": 1.0, "status": "ok",
                     "energy_yield": e, "f_std_Hz": std, "nadir_Hz": nadir,
                     "fraction_outside_49_9_50_1": 0.0 if nadir >= 49.9 else 0.2,
                     "max_abs_deviation_Hz": 50.0 - nadir})
    return pd.DataFrame(recs)


def test_pareto_front_and_least_deloading_on_a_hand_made_table():
    # (regulator, beta0, energy yield, f std [Hz], nadir [Hz])
    d = _designs_frame([
        ("mppt", -1.0, 1.00, 0.20, 49.30),   # on the front: most energy
        ("mppt", 3.3, 0.95, 0.21, 49.40),    # dominated by mppt -1 (less energy, rougher)
        ("f-reg", 3.3, 0.94, 0.08, 49.80),   # front
        ("p-reg", 3.3, 0.94, 0.09, 49.85),   # dominated by f-reg 3.3 (same energy, rougher)
        ("f-reg", 6.0, 0.80, 0.03, 49.95),   # front; meets criterion A (nadir >= 49.5, in band)
        ("c-reg", 6.0, 0.78, 0.03, 49.96),   # dominated (less energy, equal std); meets A
    ])
    par = ch6_statistics.pareto(d)
    on = {(r["regulator"], r["beta0"]) for r in par["designs"] if r["on_front"]}
    assert on == {("mppt", -1.0), ("f-reg", 3.3), ("f-reg", 6.0)}
    assert [(r["regulator"], r["beta0"]) for r in par["front"]] == [
        ("mppt", -1.0), ("f-reg", 3.3), ("f-reg", 6.0)]
    a = par["least_deloading"]["A"]
    # A: nadir >= 49.5 Hz and <= 1 % outside the band: f-reg 3.3 (0.94) has nadir 49.8 but
    # 20 % outside; f-reg 6.0 and c-reg 6.0 meet it, f-reg with more energy
    assert a["met"] and (a["best"]["regulator"], a["best"]["beta0"]) == ("f-reg", 6.0)
    assert a["per_regulator"]["c-reg"]["beta0"] == 6.0 and a["per_regulator"]["mppt"] is None
    b = par["least_deloading"]["B"]
    # B: max |df| <= 0.5 Hz: everything with a nadir >= 49.5 Hz; the most energy is f-reg 3.3
    assert b["met"] and (b["best"]["regulator"], b["best"]["beta0"]) == ("f-reg", 3.3)


def test_pareto_criterion_never_met_reports_the_closest():
    d = _designs_frame([("mppt", -1.0, 1.0, 0.2, 49.2), ("f-reg", 6.0, 0.8, 0.1, 49.45)])
    a = ch6_statistics.pareto(d)["least_deloading"]["A"]
    assert not a["met"] and "best" not in a
    assert (a["best_achievable"]["regulator"], a["best_achievable"]["beta0"]) == ("f-reg", 6.0)
    assert "meets it in 0%" in a["note"]


def test_pareto_section_in_the_report(quick):
    _, res = quick
    # 4 regulators x 8 offsets + 2 regulators x 2 gain scales x 4 offsets
    assert len(res["pareto"]["designs"]) == 4 * 8 + 2 * 2 * 4
    # the 36 % island: every regulator at every offset at the thesis's gains, its energy
    # against MPPT 0° at 36 % (so MPPT at -1° yields exactly 1 on every series)
    p36 = res["pareto_36"]["designs"]
    assert len(p36) == 4 * 8 and {d["case"] for d in p36} == {"36%"}
    ref = next(d for d in p36 if d["regulator"] == "mppt" and d["beta0"] == -1.0)
    assert ref["energy_yield_p5"] == ref["energy_yield_p95"] == pytest.approx(1.0)
    assert set(res["pareto_36"]["least_deloading"]) == set(ch6_statistics.CRITERIA)
    text = report_section(res)
    assert "### Pareto front and the least deloading (Sec. 8.1)" in text
    assert "Criterion A" in text and "Criterion B" in text


def test_report_section(quick):
    _, res = quick
    text = report_section(res)
    assert text.startswith("## Chapter 6 over many wind series (statistics)")
    assert "*Quick mode: 4 series of 120 s" in text
    for comp in ch6_statistics.comparisons():
        assert f"### {comp}" in text
    rows = [ln for ln in text.splitlines() if ln.startswith("| ") and "**" in ln
            and any(v in ln for v in VERDICTS)]
    assert len(rows) == len(res["claims"])
    # every table row has as many cells as its header
    for block in text.split("\n\n"):
        lines = [ln for ln in block.splitlines() if ln.startswith("|")]
        if lines:
            n = lines[0].count("|") - lines[0].count("\\|")
            assert all(ln.count("|") - ln.count("\\|") == n for ln in lines), lines[0]


def test_runs_are_resumed_and_invalidated(tmp_path, monkeypatch):
    from wtcontrol.runtime import results

    monkeypatch.setattr(ch6_statistics, "QUICK", {"n_seeds": 1, "duration": 30.0})
    # finished cases of another test's run of these designs are not in this test's folder
    monkeypatch.setattr(results, "KIND_DIR", "cases-resume-test")
    monkeypatch.setenv("WTCONTROL_RESULT_DIR", str(tmp_path / "results"))
    first = main(quick=True, out=tmp_path, progress=False)
    # one normal and one extreme series: 82 normal-wind designs (22 %: 32 at the thesis's
    # gains, 16 with scaled gains, 2 without the regulated pitch; 36 %: 32) and 5 extreme ones
    assert first["ran_now"] == first["cases"] == 82 + 5
    again = main(quick=True, out=tmp_path, progress=False)
    assert again["ran_now"] == 0
    import wtcontrol.runtime.cache

    monkeypatch.setattr(wtcontrol.runtime.cache, "fingerprint", lambda: "changed sources")
    third = main(quick=True, out=tmp_path, progress=False)
    assert third["ran_now"] == 87


def _quick_design(out):
    from wtcontrol.runs.sweep import results_table, sweep_from_mapping

    q = ch6_statistics.QUICK
    mapping, seeds = ch6_statistics.sweep_mapping(q["n_seeds"], q["duration"])
    frame = results_table(sweep_from_mapping(mapping), out / "stats" / "runs")
    return ch6_statistics._design_frame(frame), seeds


def test_row_index_finds_the_rows_of_the_selection(quick):
    # the claims over the seeds look their runs up in one index of the table (~1300
    # boolean selections took ~2 s); every key finds exactly _select's rows
    d, _ = _quick_design(quick[0])
    index = ch6_statistics._row_index(d)
    assert sum(len(v) for v in index.values()) == len(d)
    for (seed, kind, case, reg, b0, pitch, scale), pos in index.items():
        rows = ch6_statistics._select(d[d["seed"] == seed], kind=kind, case=case,
                                      regulator=reg, beta0=b0, pitch=pitch, scale=scale)
        assert list(rows.index) == list(d.index[pos])


def test_figures_drawn_by_the_shared_workers_are_the_same_files(quick, tmp_path):
    # inside `wtcontrol reproduce` the study's figures are drawn by the shared pool's
    # workers (beside the claims over the seeds); they are the same bytes as drawn here
    from wtcontrol.runtime.workers import shared_pool, shared_view

    out, res = quick
    d, _ = _quick_design(out)
    comps = ch6_statistics.comparisons()
    assert shared_view() is None  # no shared pool: the caller draws
    with shared_pool(2):
        futs = ch6_statistics.figures(d, comps, res["pareto"], tmp_path, 4, pool=shared_view())
        names = [f.result() for f in futs]
    assert names == res["figures"]
    for n in names:
        assert (tmp_path / n).read_bytes() == (out / "stats" / n).read_bytes(), n
