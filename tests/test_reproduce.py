"""The reproduction (`wtcontrol reproduce --quick`): every table and claim row filled."""

import json

import numpy as np
import pytest

from wtcontrol.cli import main
from wtcontrol.models.plants.hydro import T_W_CALIBRATED
from wtcontrol.studies.ch6_island import OFFSETS, THESIS_TABLE_6_2, THESIS_TABLE_6_3


@pytest.fixture(scope="module")
def cases_cache():
    """A folder of the user cache of finished cases for this module alone
    (:mod:`wtcontrol.runtime.results`): its first reproduction computes every case, the
    second (:func:`rerun`) takes them from the cache."""
    import shutil
    import uuid

    from wtcontrol.runtime import results

    kind = f"cases-test-{uuid.uuid4().hex[:8]}"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(results, "KIND_DIR", kind)
        yield kind
        where = results.folder()
    shutil.rmtree(where, ignore_errors=True)


@pytest.fixture(scope="module")
def run(tmp_path_factory, cases_cache):
    """The quick reproduction with its progress output captured as piped (not a TTY)."""
    import contextlib
    import io

    d = tmp_path_factory.mktemp("results")
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        assert main(["reproduce", "--quick", "--out", str(d)]) == 0
    return d, err.getvalue()


@pytest.fixture(scope="module")
def rerun(run, tmp_path_factory, cases_cache):
    """The same quick reproduction again into another folder: its cases from the cache."""
    from wtcontrol.studies import reproduce

    d = tmp_path_factory.mktemp("results_again")
    reproduce.main(quick=True, out=d, progress=False)
    return d


@pytest.fixture(scope="module")
def out(run):
    return run[0]


def test_piped_progress_is_one_line_per_stage(run):
    """Piped, ``wtcontrol reproduce`` logs one line per stage and draws no bar."""
    lines = run[1].splitlines()
    assert "\r" not in run[1]  # no tqdm redraws in a log
    stages = [ln for ln in lines if ln.startswith("wtcontrol: ")]
    ran = json.loads((run[0] / "reproduce.json").read_text())["ran"]  # in the run's order
    assert [ln.split(":")[1].split()[0] for ln in stages] == [k for k, v in ran.items() if v]
    assert [ln.split(":")[1].split()[0] for ln in stages][:2] == ["sec5_2", "ch6"]
    assert all(": done in " in ln and ln.rstrip().endswith((" s", ")")) for ln in stages)
    assert "validation claims hold" in stages[1]


def test_report_has_every_table_and_claim(out):
    report = (out / "report.md").read_text()
    assert "Table 6.2" in report and "Table 6.3" in report
    # the calibration (one knob, one anchor, the value) and the wind's source and TI
    assert "Calibration (one knob)" in report and f"T_w = {T_W_CALIBRATED:g} s" in report
    assert "49.6 Hz" in report and "TI 16.8 %" in report and "farm-scale" in report
    for study in ("sec5_2", "sec6_3", "sec6_4", "sec6_5", "sec6_6", "fig4_6"):
        s = json.loads((out / study / "summary.json").read_text())
        assert s, study
    s63 = json.loads((out / "sec6_3" / "summary.json").read_text())
    for reg, row in THESIS_TABLE_6_2.items():
        assert set(s63["table_6_2"][reg]) == set(row)
    s64 = json.loads((out / "sec6_4" / "summary.json").read_text())
    assert set(s64["table_6_3"]) == set(THESIS_TABLE_6_3)
    # every claim row is judged
    rows = [ln for ln in report.splitlines()
            if ln.startswith("| ") and ("| holds |" in ln or "does not hold" in ln)]
    s = json.loads((out / "reproduce.json").read_text())
    c = s["claims_ch6"]
    # only validation rows are counted; calibrated (the 49.6 Hz anchor, the two deloading
    # targets) and consistency rows (energy falls with deloading) are shown apart
    assert c["calibrated"] == 3 and c["consistency"] == 1
    assert c["total"] + c["calibrated"] + c["consistency"] >= 30
    assert len(rows) >= c["total"] + c["calibrated"] + c["consistency"] + 8  # + Sec. 5.2
    assert f"({c['hold']} of {c['total']} validation claims hold in our model)" in report
    # the tables hold the runs' energy ratios, and each claim row shows its JSON verdict
    _assert_tables_are_the_energies_of_the_runs(out, report)
    ch6 = json.loads((out / "ch6_claims.json").read_text())["claims"]
    for cl in ch6:
        row = next(ln for ln in rows if ln.startswith(f"| {cl['claim']} |"))
        assert ("| holds |" in row) == cl["holds"], cl["claim"]
        assert f"| {cl['ours']} |" in row, cl["claim"]


def _cells(report: str, heading: str) -> dict[str, list[str]]:
    """The rows of the report's table under ``heading``: control -> its cells."""
    part = report[report.index(heading):]
    part = part[:part.index("\n\n", part.index("|---"))]
    rows = [ln.strip("|").split("|") for ln in part.splitlines() if ln.startswith("| ")]
    return {r[0].strip(): [x.strip() for x in r[1:]] for r in rows[1:]}


def _assert_tables_are_the_energies_of_the_runs(out, report):
    """Tables 6.2 and 6.3 in report.md, recomputed from the runs' energies in the studies'
    summaries (not from the evaluation that made the tables): each entry is the run's
    energy over the MPPT 0° energy of the same wind, printed beside the thesis's."""
    from wtcontrol.studies.ch6_island import key

    e3 = {k: c["metrics"]["energy_MWh"] for k, c in
          json.loads((out / "sec6_3" / "summary.json").read_text())["cases"].items()}
    e4 = {k: c["metrics"]["energy_MWh"] for k, c in
          json.loads((out / "sec6_4" / "summary.json").read_text())["cases"].items()}
    t62 = _cells(report, "### Table 6.2")
    for reg, lab in (("mppt", "MPPT"), ("f-reg", "f-reg"), ("p-reg", "P-reg")):
        for j, off in enumerate(OFFSETS):
            y = e3[key(reg, off)] / e3[key("mppt", "0°")]
            assert t62[lab][j] == f"{y:.1%} / {THESIS_TABLE_6_2[lab][off]:.0%}", (lab, off)
    t63 = _cells(report, "### Table 6.3")
    for reg, lab in (("f-reg", "f-reg"), ("p-reg", "P-reg"), ("c-reg", "c-reg")):
        for j, wind in enumerate(("normal", "extreme")):
            y = e4[key(reg, "3.3°", wind)] / e4[key("mppt", "0°", wind)]
            assert 0.0 < y <= 1.05, (lab, wind, y)  # deloaded: below the MPPT energy
            assert t63[lab][j] == f"{y:.1%} / {THESIS_TABLE_6_3[lab][wind]:.0%}", (lab, wind)
    assert t63["MPPT"] == ["100.0% / 100%", "100.0% / 100%"]


def test_claim_counts_exclude_calibrations():
    from wtcontrol.studies.ch6_island import claim, claim_counts

    cs = [claim("a", "", "", True), claim("b", "", "", False),
          claim("anchor", "", "", True, kind="calibrated"),
          claim("by construction", "", "", True, kind="consistency")]
    assert claim_counts(cs) == {"hold": 1, "total": 2, "calibrated": 1, "consistency": 1}
    with pytest.raises(ValueError, match="claim kind"):
        claim("x", "", "", True, kind="result")


def test_island_mppt_yields_equal_the_turbine_deloading_calibration(out):
    """Table 6.2's MPPT row, from the island runs, against the deloading calibration on the
    farm alone (Sec. 6.3; wtcontrol.analysis.deload on build_turbine with the same wind): MPPT does
    not see the island frequency, so the energy share at each offset is the same in both
    systems -- two computations of one number, through different assemblies, integrator
    steps and energy integrals (measured 2e-9 apart; 1e-6 allowed)."""
    from wtcontrol.analysis.deload import energy_at_offset
    from wtcontrol.models.turbine import build_turbine
    from wtcontrol.models.wind import reference_series

    s = json.loads((out / "sec6_3" / "summary.json").read_text())
    t = s["table_6_2"]["MPPT"]
    assert t["0°"] == 1.0 and t["0°"] > t["3.3°"] > t["6.0°"]
    wind = reference_series("normal", duration=s["duration_s"])
    asm = build_turbine()
    e0 = energy_at_offset(asm, wind, OFFSETS["0°"])
    for off in ("3.3°", "6.0°"):
        share = energy_at_offset(asm, wind, OFFSETS[off]) / e0
        assert t[off] == pytest.approx(share, abs=1e-6), off


#: the Chapter 6 figures, by study folder (Figs. 4.6, 6.3-6.15 and the extreme-wind panels)
CH6_FIGURES = {
    "sec6_3": {"fig_6_3_frequency_mppt.png", "fig_6_4_power_mppt.png",
               "fig_6_5_frequency_f-reg.png", "fig_6_6_frequency_p-reg.png"},
    "sec6_4": {"fig_6_7_frequency_normal.png", "fig_6_8_power_normal.png",
               "fig_6_9_pitch_normal.png", "fig_6_10_frequency_extreme.png",
               "fig_power_extreme.png", "fig_pitch_extreme.png"},
    "sec6_5": {"fig_6_11_frequency_36pct.png"},
    "sec6_6": {"fig_6_12_frequency_0deg.png", "fig_6_13_power_0deg.png",
               "fig_6_14_pitch_0deg.png", "fig_6_15_frequency_3_3deg.png"},
    "fig4_6": {"fig_4_6_set_point.png"},
}


def test_figures_written(out):
    """Exactly the Chapter 6 figures, each a picture with something drawn on it (not a
    blank or a one-colour canvas), no two alike, and no temporary file left."""
    from PIL import Image

    seen = {}
    for study, names in CH6_FIGURES.items():
        assert {p.name for p in (out / study).glob("*.png")} == names, study
        for name in names:
            with Image.open(out / study / name) as im:
                g = np.asarray(im.convert("L"), float)
            assert g.shape[0] > 300 and g.shape[1] > 400, name
            assert (g < 128).mean() > 0.01 and (g > 250).mean() > 0.3, name  # ink on white
            seen[name] = g.tobytes()
    assert len(set(seen.values())) == len(seen)
    assert not list(out.rglob(".*.tmp"))


def test_report_embeds_every_figure_with_a_caption(out):
    from wtcontrol.report import image_links

    report = (out / "report.md").read_text()
    links = image_links(report)
    pngs = sorted(p.relative_to(out).as_posix() for p in out.rglob("*.png"))
    # every figure any study wrote is shown, once, and every link resolves
    assert sorted(links) == pngs
    for study in ("sec5_2/", "sec6_3/", "sec6_4/", "sec6_5/", "sec6_6/", "fig4_6/",
                  "stability/", "ch7/"):
        assert any(ln.startswith(study) for ln in links), study
    lines = report.splitlines()
    for i, ln in enumerate(lines):
        if ln.startswith("!["):
            cap = lines[i + 2]
            assert cap.startswith("*") and cap.endswith("*") and len(cap) > 20, (ln, cap)
    # each caption is its figure's: a file fig_<a>_<b>_... cites Fig. <a>.<b> first, and a
    # Sec. 6.3 frequency figure names its regulator
    import re

    for i, ln in enumerate(lines):
        if not ln.startswith("!["):
            continue
        name = links[[j for j, x in enumerate(lines) if x.startswith("![")].index(i)]
        cap = lines[i + 2]
        m = re.match(r"fig_(\d+)_(\d+)_", name.rsplit("/", 1)[-1])
        if m:
            cited = re.findall(r"Fig\. (\d+\.\d+)", cap)
            assert cited and cited[0] == f"{m.group(1)}.{m.group(2)}", (name, cap)
        if name.startswith("sec6_3/") and "frequency" in name:
            reg = {"mppt": "MPPT", "f-reg": "f-reg", "p-reg": "P-reg"}[
                name.rsplit("_", 1)[-1].removesuffix(".png")]
            assert f", {reg}, " in cap, (name, cap)
    # beside what it supports: Fig. 6.3 follows the Sec. 6.3 claims, before Sec. 6.4's
    assert (report.index("#### Sec. 6.3") < report.index("sec6_3/fig_6_3_frequency_mppt.png")
            < report.index("#### Sec. 6.4"))
    assert "DESIGN" not in report  # no citation of a file outside the repository


def test_stability_disagreements_explained(out):
    from wtcontrol.studies.stability import DISAGREEMENT_KINDS

    report = (out / "report.md").read_text()
    res = json.loads((out / "stability" / "stability.json").read_text())
    d = res["disagreements"]
    assert f"python-control disagreements: {len(d)} over " in report
    kinds = {x["kind"] for x in d}
    assert kinds <= set(DISAGREEMENT_KINDS)
    for k in kinds:
        n = sum(x["kind"] == k for x in d)
        assert f"- **{k}** ({n}): {DISAGREEMENT_KINDS[k]}" in report


def test_report_html_is_self_contained(out):
    import base64
    import re

    from wtcontrol.report import image_links

    page = (out / "report.html").read_text()
    links = image_links((out / "report.md").read_text())
    n = len(links)
    assert page.startswith("<!DOCTYPE html>")
    assert page.count("<img ") == n == page.count('src="data:image/png;base64,')
    assert page.count("<figcaption>") == n
    assert "<table>" in page and "Table 6.2" in page
    # each inlined picture is the file its Markdown link names, in the report's order
    data = re.findall(r'src="data:image/png;base64,([^"]+)"', page)
    for link, b64 in zip(links, data, strict=True):
        assert base64.b64decode(b64) == (out / link).read_bytes(), link
    # and the tables carry the Markdown's numbers: Table 6.3's rows, cell by cell
    md63 = _cells((out / "report.md").read_text(), "### Table 6.3")
    part = page[page.index("Table 6.3"):]
    part = part[:part.index("</table>")]
    for reg, cells in md63.items():
        assert f"<td>{reg}</td>\n" + "\n".join(f"<td>{c}</td>" for c in cells) in part, reg


CHROMIUM = "/usr/bin/chromium"
PROBE = """<script>
window.addEventListener("load", function () {
  var imgs = Array.from(document.images);
  var bad = imgs.filter(function (i) { return !i.complete || i.naturalWidth === 0; });
  document.body.setAttribute("data-images", String(imgs.length));
  document.body.setAttribute("data-broken", String(bad.length));
});
</script>"""


def _chromium(tmp_path, *args: str) -> str:
    import subprocess

    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--no-first-run", f"--user-data-dir={tmp_path / 'profile'}", *args]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=180, check=True)
    return r.stdout


def _images_in_browser(tmp_path, page: str, name: str) -> tuple[int, int]:
    import re

    probe = tmp_path / name
    probe.write_text(page.replace("</body>", PROBE + "</body>"))
    dom = _chromium(tmp_path, "--virtual-time-budget=10000", "--dump-dom", probe.as_uri())
    m = re.search(r'<body data-images="(\d+)" data-broken="(\d+)"', dom)
    assert m, dom[:500]
    return int(m.group(1)), int(m.group(2))


@pytest.mark.skipif(not __import__("os").access(CHROMIUM, __import__("os").X_OK),
                    reason="Debian's chromium is not installed (.ci/run installs it: "
                           "apt-get install chromium)")
def test_report_html_in_headless_chromium(out, tmp_path):
    from PIL import Image

    from wtcontrol.report import image_links

    html_path = out / "report.html"
    shot = tmp_path / "report.png"
    _chromium(tmp_path, "--window-size=1280,2400", f"--screenshot={shot}", html_path.as_uri())
    img = Image.open(shot).convert("L")
    assert img.size == (1280, 2400)
    lo, hi = img.getextrema()
    assert lo < 60 and hi > 240  # text and figures on a white page, not a blank screen
    n = len(image_links((out / "report.md").read_text()))
    assert _images_in_browser(tmp_path, html_path.read_text(), "probe.html") == (n, 0)
    # the probe sees a broken image when there is one
    broken = "<!DOCTYPE html><html><body><img src='missing.png'></body></html>"
    assert _images_in_browser(tmp_path, broken, "broken.html") == (1, 1)


def test_claims_are_grouped_with_the_section_they_cite():
    from wtcontrol.studies.ch6_island import CLAIM_GROUPS, _claim_group

    def folder(text):
        return CLAIM_GROUPS[_claim_group(text)][1]

    assert folder("excursions decrease with deloading (Secs. 6.3.1-6.3.4)") == "sec6_3"
    assert folder("energy falls with deloading (Table 6.2, Ch. 8)") == "sec6_3"
    assert folder("extreme wind: P-reg yields more (Table 6.3)") == "sec6_4"
    assert folder("f-reg beats P-reg (Sec. 6.5; Ch. 8: f-reg superior)") == "sec6_5"
    assert folder("worse without the regulated pitch (Secs. 6.6.1, 6.6.2)") == "sec6_6"
    assert folder("a claim citing no section") == "fig4_6"


def test_report_compares_aggregated_and_individual_farms(out):
    # both farms on the same seeds, for every regulator
    report = (out / "report.md").read_text()
    assert "## Aggregated against individual turbines" in report
    s = json.loads((out / "farm" / "summary.json").read_text())
    assert list(s["table"]) == ["MPPT 0°", "f-reg 3.3°", "P-reg 3.3°", "c-reg 3.3°"]
    for row in s["table"].values():
        assert set(row) == {"f_std_mHz", "nadir_Hz", "energy_MWh", "pitch_travel_deg"}
    assert not s["failures"]
    rows = _cells(report, "## Aggregated against individual turbines")
    assert list(rows) == list(s["table"])
    for case, row in s["table"].items():
        e = row["energy_MWh"]
        # one wind field for both farms (their mean is the aggregated turbine's wind): the
        # energies agree within 10 % -- on the farm-scale field the rotors' window means
        # differ (the slow fluctuations are not all coherent across the wind), so the
        # individual farm's cubic power exceeds the aggregated turbine's on the mean wind
        # (MPPT +6.5 % over the quick 120 s of the reference field, +4.4 % over 600 s; the
        # regulators' own power regulation moves P-reg and c-reg the other way, -6 %) --
        # and with one seed the largest difference is the difference of the two
        assert e["individual"] == pytest.approx(e["aggregated"], rel=0.10), case
        if s["quick"] and len(s["seeds"]) == 1:
            for m in row.values():
                assert m["largest_difference"] == pytest.approx(
                    m["individual"] - m["aggregated"], abs=1e-12), case
        # the report prints the summary's numbers (energy: aggregated / individual)
        assert rows[case][2].startswith(f"{e['aggregated']:.3f} / {e['individual']:.3f}"), case


def test_every_claim_agrees_with_its_shown_numbers(out):
    # each claim row's rule, recomputed from the values it shows, gives its
    # verdict -- Ch. 6 (single series) and Ch. 7 (the rows over seeds: test_statistics.py)
    from wtcontrol.studies.claims import check_claims

    ch6 = json.loads((out / "ch6_claims.json").read_text())["claims"]
    ch7 = json.loads((out / "ch7" / "summary.json").read_text())["claims"]
    assert len(ch6) >= 30 and len(ch7) >= 10
    check_claims(ch6 + ch7)
    s = json.loads((out / "reproduce.json").read_text())
    val7 = [c for c in ch7 if c["kind"] == "validation"]
    assert s["claims_ch7"]["total"] == len(val7) < len(ch7)


def test_report_opens_with_the_answer_and_judges_ch8(out):
    """The answer section comes first (after the title), with its figure; the Ch. 8
    statements and the equal-effort comparison have their sections and judged claims."""
    from wtcontrol.studies.claims import check_claims

    report = (out / "report.md").read_text()
    heads = [ln for ln in report.splitlines() if ln.startswith("## ")]
    assert heads[0] == "## The answer"
    assert "(answer/fig_answer.png)" in report
    assert "## Chapter 8: the statements no Chapter 6 run judges" in report
    assert "## The regulators at equal control effort" in report
    for study in ("ch8", "effort"):
        check_claims(json.loads((out / study / "summary.json").read_text())["claims"])
    s = json.loads((out / "reproduce.json").read_text())
    assert s["claims_ch8"]["total"] == 7


#: what differs between two runs of the same code: times, the run's own record, paths
_RUN_KEYS = {"wall_s", "cpu_s", "ran_now", "from_cache", "runs", "timings_s", "total_s",
             "host", "pid", "seconds", "sim_cpu_s", "parts_cpu_s", "field_cpu_s",
             "coherence_cpu_s", "runtime_s", "full_estimate"}


def _same(a, b, where=""):
    if isinstance(a, dict) and isinstance(b, dict):
        assert set(a) == set(b), where
        for k in a:
            if k not in _RUN_KEYS:
                _same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list) and isinstance(b, list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{where}[{i}]")
    elif isinstance(a, str) and isinstance(b, str) and ("results" in a or "/" in a):
        assert a.replace(str(_same.dirs[0]), "OUT") == b.replace(str(_same.dirs[1]), "OUT"), where
    else:
        np.testing.assert_equal(a, b, err_msg=where)


def test_results_from_the_cache_equal_the_computed(out, rerun):
    """A second reproduction takes its cases from the cache of finished cases and writes
    the same summaries, claims and report (but for the run's times and cache counts)."""
    from wtcontrol.studies import reproduce

    got = json.loads((rerun / "reproduce.json").read_text())["from_cache"]
    first = json.loads((out / "reproduce.json").read_text())["from_cache"]
    for stage in ("ch6", "farm_wind", "farm", "ch8", "effort", "stats"):
        n = first[stage]["cached"] + first[stage]["computed"]
        if stage not in reproduce.SIDE:  # (a side process has the module's cache folder
            # patched only here: its first run may find earlier sessions' results)
            assert first[stage]["cached"] == 0, (stage, first)
        assert n > 0 and got[stage] == {"cached": n, "computed": 0}, (stage, got)
    _same.dirs = (out, rerun)
    names = sorted(p.relative_to(out) for p in out.rglob("*.json")
                   if "runs" not in p.relative_to(out).parts)
    assert names == sorted(p.relative_to(rerun) for p in rerun.rglob("*.json")
                           if "runs" not in p.relative_to(rerun).parts)
    for name in names:
        _same(json.loads((out / name).read_text()), json.loads((rerun / name).read_text()),
              str(name))
    import re

    # the sections quote their studies' wall times ("1134 s of runs"): masked
    report = [re.sub(r"\d+(\.\d+)? s\b", "N s",
                     (d / "report.md").read_text().split("## Run")[0].replace(str(d), "OUT"))
              for d in (out, rerun)]
    assert report[0] == report[1]
    run_section = (rerun / "report.md").read_text().split("## Run")[1]
    assert "results from the cache" in run_section and "wtcontrol reproduce --fresh" in run_section
