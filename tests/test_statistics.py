"""The statistical Chapter 6 (issue 7, points 4-5): quick mode, verdicts, Pareto, resume."""

from __future__ import annotations

import json

import pytest

from wtcontrol.studies import ch6_statistics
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
    assert sum(res["verdict_counts"].values()) == len(texts)


def test_verdict_rule():
    assert verdict(45, 50)[0] == "holds with confidence"
    assert verdict(44, 50) == ("depends on the series",
                               "holds more often than not (sign test p = 1.6e-08)")
    assert verdict(5, 50)[0] == "does not hold"
    assert verdict(25, 50) == ("depends on the series", "no significant lean")
    assert verdict(0, 0)[0] == "not evaluated"


def test_pareto_and_least_deloading(quick):
    _, res = quick
    par = res["pareto"]
    # 4 regulators x 8 offsets + 2 regulators x 2 gain scales x 4 offsets
    assert len(par["designs"]) == 4 * 8 + 2 * 2 * 4
    assert par["front"] and all(r["on_front"] for r in par["front"])
    e = [r["energy_yield_median"] for r in par["front"]]
    assert e == sorted(e, reverse=True)
    # along the front, more energy means a rougher frequency
    fs = [r["f_std_median_Hz"] for r in par["front"]]
    assert fs == sorted(fs, reverse=True)
    for name in ("A", "B"):
        entry = par["least_deloading"][name]
        assert ("best" in entry) == entry["met"] and ("best_achievable" in entry) != entry["met"]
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
    monkeypatch.setattr(ch6_statistics, "QUICK", {"n_seeds": 1, "duration": 30.0})
    first = main(quick=True, out=tmp_path, progress=False)
    # one normal and one extreme series: 54 normal-wind designs and 5 extreme-wind ones
    assert first["ran_now"] == first["cases"] == 54 + 5
    again = main(quick=True, out=tmp_path, progress=False)
    assert again["ran_now"] == 0
    monkeypatch.setattr(ch6_statistics, "_fingerprint", lambda: "changed sources")
    third = main(quick=True, out=tmp_path, progress=False)
    assert third["ran_now"] == 59
