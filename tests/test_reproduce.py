"""The reproduction (`wtcontrol reproduce --quick`): every table and claim row filled."""

import json

import pytest

from wtcontrol.cli import main
from wtcontrol.studies.ch6_island import OFFSETS, THESIS_TABLE_6_2, THESIS_TABLE_6_3


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    d = tmp_path_factory.mktemp("results")
    assert main(["reproduce", "--quick", "--no-progress", "--out", str(d)]) == 0
    return d


def test_report_has_every_table_and_claim(out):
    report = (out / "report.md").read_text()
    assert "Table 6.2" in report and "Table 6.3" in report
    # the calibration (one knob, one anchor, the value) and the wind's source and TI
    assert "Calibration (one knob)" in report and "T_w = 2.2 s" in report
    assert "49.6 Hz" in report and "TI 16.8 %" in report and "pyconturb" in report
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
    assert s["claims_ch6"]["total"] >= 30
    assert len(rows) >= s["claims_ch6"]["total"] + 8  # + the eight Sec. 5.2 rows


def test_energy_ordering_with_deloading(out):
    # issue test: energy yield MPPT 0° > 3.3° > 6.0° (Table 6.2)
    t = json.loads((out / "sec6_3" / "summary.json").read_text())["table_6_2"]["MPPT"]
    e = [t[o] for o in OFFSETS]
    assert e[0] > e[1] > e[2]


def test_figures_written(out):
    for study, n in (("sec6_3", 4), ("sec6_4", 6), ("sec6_5", 1), ("sec6_6", 4)):
        assert len(list((out / study).glob("fig_*.png"))) >= n, study
    assert not list(out.rglob(".*.tmp"))
