"""The answer section (wtcontrol.studies.answer) on made-up study summaries: the least
offset and its cost per criterion and regulator, the map's band beside it, a disagreement
said with which stands, every criterion with its source and kind, and the grid-code hook."""

from __future__ import annotations

import pytest

from wtcontrol.studies import answer as A
from wtcontrol.studies.criteria import CRITERIA, KINDS


def stats_summary():
    """Designs at the thesis's gains: f-reg meets every criterion from 3.3° (energy 94 %),
    the others nowhere up to 8°; gain-scaled designs that would meet it earlier are ignored."""
    designs = []
    for reg in A.REGS:
        for b in (-1.0, 1.0, 3.3, 6.0, 8.0):
            ok = reg == "f-reg" and b >= 3.3
            designs.append({"regulator": reg, "beta0": b, "gain_scale": 1.0,
                            "energy_yield_median": 1.0 - 0.018 * (b + 1),
                            "energy_yield_p5": 1.0 - 0.02 * (b + 1),
                            "energy_yield_p95": 1.0 - 0.016 * (b + 1),
                            **{f"share_{c}": 1.0 if ok else 0.5 for c in A.ANSWER_CRITERIA}})
    designs.append({"regulator": "p-reg", "beta0": -1.0, "gain_scale": 2.0,
                    "energy_yield_median": 1.0, "energy_yield_p5": 1.0, "energy_yield_p95": 1.0,
                    **{f"share_{c}": 1.0 for c in A.ANSWER_CRITERIA}})
    return {"n_seeds": 50, "pareto": {"designs": designs}}


def map_summary(f_band=(2.0, 3.3, 4.5)):
    def band(p5, p50, p95):
        return {"n": 10, "p5": p5, "p50": p50, "p95": p95, "upper": 8.0}
    per = {reg: {"offset_band": band(*f_band) if reg == "f-reg" else band(None, None, None),
                 "cost_band": {"n": 10, "p5": 0.05, "p50": 0.08, "p95": 0.10, "upper": 1.0}}
           for reg in A.REGS}
    return {"design": [[0.0]] * 10, "pairs": 20, "quick": False, "full": True,
            "deloading": {c: {"per_regulator": per} for c in ("limit", "band")}}


def _row(ans, crit, reg, case="22%"):
    return next(r for r in ans["rows"] if r["criterion"] == crit and r["regulator"] == reg
                and r["case"] == case)


def test_least_offset_and_cost_from_the_statistics():
    ans = A.answer(stats_summary(), None)
    s = _row(ans, "A", "f-reg")["statistics"]
    assert s["met"] and s["beta0"] == 3.3
    assert s["cost"] == pytest.approx(0.018 * 4.3)
    assert s["cost_p5"] == pytest.approx(0.016 * 4.3) and s["cost_p95"] == pytest.approx(0.086)
    # P-reg meets it only with doubled gains: not at the thesis's gains
    s = _row(ans, "A", "p-reg")["statistics"]
    assert not s["met"] and s["up_to"] == 8.0
    md = A.section(ans)
    assert md.startswith("## The answer\n")
    assert "| 22% | A | f-reg | 3.3° | 7.7% [6.9%, 8.6%] |" in md
    assert "| 22% | A | P-reg | not met up to 8° |" in md


def test_every_criterion_is_named_with_source_and_kind():
    md = A.section(A.answer(stats_summary(), map_summary()))
    for k in A.ANSWER_CRITERIA:
        c = CRITERIA[k]
        assert c["kind"] in KINDS and len(c["source"]) > 20
        assert f"| {k} | {c['text']} | {c['kind']} (" in md
    assert "grid-code requirement" in KINDS  # the kind G's prequalification will add


def test_statistics_and_map_agree_or_disagree_and_which_stands():
    ans = A.answer(stats_summary(), map_summary((2.0, 3.3, 4.5)))
    assert _row(ans, "limit", "f-reg")["agreement"] == "agree"
    assert "Statistics and map agree" in A.section(ans)
    ans = A.answer(stats_summary(), map_summary((5.0, 6.0, 8.0)))  # nominal 3.3° below it
    assert _row(ans, "limit", "f-reg")["agreement"] == "disagree"
    md = A.section(ans)
    assert "**Statistics and map disagree**" in md and A.WHICH_STANDS in md
    # "not met" on both sides agrees
    assert _row(ans, "limit", "p-reg")["agreement"] == "agree"


def _no_gridcode(monkeypatch, *providers):
    """The answer with only ``providers`` (not the grid-code one found automatically)."""
    monkeypatch.setattr(A, "_providers", lambda: list(providers))


def test_the_36_percent_island_from_the_statistics(monkeypatch):
    _no_gridcode(monkeypatch)
    # without a 36 % offset scan in the statistics: said not computed, no rows
    md = A.section(A.answer(stats_summary(), map_summary()))
    assert "| 36% |" not in md and "At 36 %: the statistics carry no offset scan" in md
    # with one (c-reg meets every criterion from 1°): rows, the map "22 % only"
    st = stats_summary()
    st["pareto_36"] = {"designs": [
        {"regulator": reg, "beta0": b, "gain_scale": 1.0,
         "energy_yield_median": 1.0 - 0.02 * (b + 1), "energy_yield_p5": 1.0 - 0.03 * (b + 1),
         "energy_yield_p95": 1.0 - 0.01 * (b + 1),
         **{f"share_{c}": 1.0 if (reg == "c-reg" and b >= 1.0) else 0.0
            for c in A.ANSWER_CRITERIA}}
        for reg in A.REGS for b in (-1.0, 1.0, 3.3)]}
    ans = A.answer(st, map_summary())
    r = _row(ans, "limit", "c-reg", "36%")
    assert r["statistics"]["met"] and r["statistics"]["beta0"] == 1.0
    assert not r["map"]["available"]
    md = A.section(ans)
    assert "| 36% | limit | c-reg | 1° | 4.0% [2.0%, 6.0%] | 22 % only | 22 % only |" in md
    assert "| 36% | limit | f-reg | not met up to 3.3° |" in md


def test_headline_names_the_cheapest_regulator_per_criterion(monkeypatch):
    _no_gridcode(monkeypatch)
    st = stats_summary()
    # c-reg also meets criterion A, at 1° and so cheaper than f-reg at 3.3°
    for d in st["pareto"]["designs"]:
        if d["regulator"] == "c-reg" and d["beta0"] >= 1.0:
            d["share_A"] = 1.0
    ans = A.answer(st, map_summary())
    assert A.best(ans, "22%", "A")["regulator"] == "c-reg"
    assert A.best(ans, "22%", "limit")["regulator"] == "f-reg"
    md = A.section(ans)
    assert "**A** (" in md and "**c-reg at β0 = 1°**, energy cost 3.6%" in md
    # the map's band beside the nominal value
    assert "**f-reg at β0 = 3.3°**, energy cost 7.7% (over the uncertain parameters: β0 3.3° " \
           "[2°, 4.5°])" in md
    # a criterion no regulator meets is said so
    for d in st["pareto"]["designs"]:
        d["share_B"] = 0.0
    assert "**B** (" in A.section(A.answer(st, None)) and "met by **no regulator** up to β0 = 8°" \
        in A.section(A.answer(st, None))


def test_grid_code_capacity_hook(monkeypatch):
    _no_gridcode(monkeypatch)
    md = A.section(A.answer(stats_summary(), None))
    assert "no prequalification provider yet" in md
    _no_gridcode(monkeypatch, lambda reg, b, case: {"fcr-n": 0.5 * b,
                                                    "fcr-d-up": {"MW": 0.0, "binding": "Req. 2"}})
    ans = A.answer(stats_summary(), None)
    assert _row(ans, "A", "f-reg")["capacity"] == {"fcr-n": {"MW": 1.65, "binding": ""},
                                                   "fcr-d-up": {"MW": 0.0, "binding": "Req. 2"}}
    assert _row(ans, "A", "p-reg")["capacity"] is None  # not met: no offset to qualify
    assert "FCR-N 1.65 MW; FCR-D up 0 (Req. 2)" in A.section(ans)


def test_the_grid_code_provider_is_found_and_qualifies_the_farm():
    """The provider of wtcontrol.gridcode, on the real farm: MPPT and P-reg read no
    frequency; f-reg's capacities are those of largest_capacity (a consistency check) and
    within the headroom; at no deloading (-1°) every product has a capacity (0 MW where
    there is no headroom), none an error."""
    from wtcontrol import gridcode as gc
    from wtcontrol.gridcode.capacity import ANSWER_PRODUCTS, ANSWER_WIND_MS

    assert gc.answer_capacity in A._providers()
    none = gc.answer_capacity("p-reg", 3.3)
    assert {v["binding"] for v in none.values()} == {"no frequency input"}
    cap = gc.answer_capacity("f-reg", 1.0)
    farm = gc.Farm(None, "f-reg", 1.0, ANSWER_WIND_MS)
    ref = gc.largest_capacity(farm, "fcr-n")
    assert cap["fcr-n"]["MW"] == pytest.approx(ref["capacity_MW"], rel=1e-9)
    for name in ANSWER_PRODUCTS:
        assert 0.0 <= cap[name]["MW"] <= ref["headroom_MW"] + 1e-6 or name == "fcr-d-down"
    # what the cache folder keeps is what was computed
    from wtcontrol.gridcode import capacity as gcap

    gcap._ANSWER_CACHE.clear()
    assert gc.answer_capacity("f-reg", 1.0) == cap
    zero = gc.answer_capacity("f-reg", -1.0)
    assert all(v["binding"] != "error" for v in zero.values()), zero
    assert zero["fcr-n"]["MW"] == 0.0 and zero["fcr-d-up"]["MW"] == 0.0


def test_figure_is_drawn(tmp_path):
    ans = A.answer(stats_summary(), map_summary())
    name = A.figure(ans, tmp_path / A.FIG)
    assert (tmp_path / name).stat().st_size > 10_000
