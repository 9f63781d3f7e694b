"""The published robustness map (``wtcontrol/data/robustness_full.json``) tied to the code:
runs of it recomputed with the installed code, its summaries recomputed from its own
records, and the report's warning when it was made by other code.

The map stores, for every design point and normal seed, f-reg's margin over P-reg at 3.3°
at each wind share of the crossover grid (min of the relative std and max |Δf| differences,
:func:`wtcontrol.studies.robustness._margin`).  Recomputed here for two points (the first
two of the design whose load damping and turbulence intensity both lie in the upper half of
their ranges, so that a point's value not applied shows) -- 14 runs of 600 s each.

Tolerance: the same code gives the same margins to the last digit (the published file keeps
six significant digits); 5e-4 is allowed, so that a change of the integrator's tolerances
inside its accuracy bounds does not fail it, and the crossover share within 0.002.  A
change of the model that matters for the map (the load damping's sign, a governor gain, the
farm rating's base, the TI) moves them by 1e-2 and more.
"""

from __future__ import annotations

import numpy as np
import pytest

from wtcontrol.analysis import uncertainty as rb
from wtcontrol.studies import robustness as study

#: which design points are recomputed: the first and second of :func:`_points`
POINTS = ("first", "second")
MARGIN_TOL = 5e-4
SHARE_TOL = 2e-3


@pytest.fixture(scope="module")
def pub():
    p = study.published()
    assert p is not None, "wtcontrol/data/robustness_full.json is missing"
    return p


def _points(pub) -> tuple[int, int]:
    """The first two design points whose load damping and TI are both in the upper half of
    their ranges (values far from the nominal ones: zero damping, the expected TI)."""
    X = np.asarray(pub["design"], float)
    names = [p["name"] for p in pub["parameters"] if p["used_in"] == "map"]
    i_d, i_ti = names.index("d_load"), names.index("ti")
    mid = {n: 0.5 * (rb.parameter(n).lo + rb.parameter(n).hi) for n in ("d_load", "ti")}
    pts = [k for k in range(len(X)) if X[k][i_d] > mid["d_load"] and X[k][i_ti] > mid["ti"]]
    assert len(pts) >= 2, "the design has no two points with high load damping and TI"
    return pts[0], pts[1]


def _recompute(pub, point: int, seed: int) -> list[float]:
    from wtcontrol.runs.sweep import run_case, sweep_from_mapping

    X = np.asarray(pub["design"], float)
    shares = pub["crossover"]["shares"]
    m = study.sweep_mapping(X[[point]], [seed], [pub["seeds"]["extreme"][0]],
                            pub["settings"]["duration"], [3.3], shares)
    m["factors"] = [g for g in m["factors"] if "wf_s_base" in g]  # the crossover group
    rec = {}
    for c in sweep_from_mapping(m).cases:
        r = run_case(c.to_dict())
        assert r["status"] == "ok", r.get("message")
        rec[(c.factors["regulator"], c.factors["wf_s_base"])] = r["metrics"]
    return [study._margin(rec[("f-reg", rb.farm_rating_MVA(s))],
                          rec[("p-reg", rb.farm_rating_MVA(s))]) for s in shares]


@pytest.mark.parametrize("which", POINTS)
def test_published_crossover_runs_recomputed_with_the_installed_code(pub, which):
    X = np.asarray(pub["design"], float)
    point = _points(pub)[POINTS.index(which)]
    seed = pub["seeds"]["normal"][0]
    stored = next(v for v in pub["crossover"]["values"]
                  if v["point"] == point and v["seed"] == seed)
    now = _recompute(pub, point, seed)
    diff = np.abs(np.asarray(now) - np.asarray(stored["margins"]))
    assert diff.max() < MARGIN_TOL, (
        f"point {point} ({dict(zip([p.name for p in rb.MAP_PARAMETERS], X[point], strict=True))}), "
        f"seed {seed}: margins now {np.round(now, 6).tolist()}, published "
        f"{stored['margins']} (the map was made by commit {pub['publication']['commit']})")
    c = rb.crossover_share(pub["crossover"]["shares"], now)
    assert c["censored"] == stored["censored"]
    assert c["share"] == pytest.approx(stored["share"], abs=SHARE_TOL)


def test_published_summaries_follow_from_its_records(pub):
    """What the report quotes is computed from the records the map carries: the crossover
    statistics from its per-run values, each claim's mean share from its per-point shares,
    the run count from the design."""
    cr = pub["crossover"]
    v = np.array([c["share"] for c in cr["values"]])
    assert cr["n"] == v.size
    assert cr["median"] == pytest.approx(float(np.median(v)), abs=1e-6)
    assert cr["p5"] == pytest.approx(float(np.percentile(v, 5)), abs=1e-6)
    assert cr["p95"] == pytest.approx(float(np.percentile(v, 95)), abs=1e-6)
    assert cr["share_below_thesis"] == pytest.approx(float(np.mean(v < cr["thesis"])), abs=1e-9)
    cens = [c["censored"] for c in cr["values"]]
    assert (cr["below"], cr["above"]) == (cens.count("below"), cens.count("above"))
    for p, med in enumerate(cr["per_point_median"]):
        mine = [c["share"] for c in cr["values"] if c["point"] == p]
        assert med == pytest.approx(float(np.median(mine)), abs=1e-6), p
    for c in cr["values"][::97]:  # each stored share is the crossover of its margins
        again = rb.crossover_share(cr["shares"], c["margins"])
        assert again["censored"] == c["censored"]
        assert again["share"] == pytest.approx(c["share"], abs=1e-5)
    for c in pub["claims"]:
        s = np.array([np.nan if x is None else x for x in c["shares"]], float)
        assert c["mean_share"] == pytest.approx(float(np.nanmean(s)), abs=1e-9), c["claim"]
    assert pub["cases"] == study.full_cases_estimate() == sum(pub["status_counts"].values())
    # the design over the map's own parameters (the installed map may span more)
    from dataclasses import fields

    names = [f.name for f in fields(rb.UncertainParameter)]
    params = [rb.UncertainParameter(**{k: p[k] for k in names if k in p})
              for p in pub["parameters"] if p["used_in"] == "map"]
    assert np.asarray(pub["design"]).tolist() == rb.design(
        "lhs", pub["settings"]["n"], seed=study.DESIGN_SEED, params=params).tolist()


def test_report_says_prominently_when_the_map_was_made_by_other_code(pub):
    from wtcontrol.runtime.cache import fingerprint

    md = study.report_section(pub)
    head = md.split("\n\n")[:3]
    if study.published_is_current(pub):  # pragma: no cover - only right after publishing
        assert "Made by other code" not in md
        return
    assert head[1].startswith("> **Made by other code.**"), head
    assert pub["provenance"]["fingerprint"] in head[1] and fingerprint() in head[1]
    assert f"commit {pub['publication']['commit']}" in head[1]
    same = dict(pub, provenance=dict(pub["provenance"], fingerprint=fingerprint()))
    assert "Made by other code" not in study.report_section(same)
