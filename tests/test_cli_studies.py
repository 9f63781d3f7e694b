"""One command per study: ``wtcontrol island``, ``statistics``, ``blackstart``, ``wind-model``,
``farm-wind``, ``aggregation``, ``statements``, ``effort`` -- their options, what they pass
to the study, a quick run of the cheapest and bad input (exit 2, nothing written)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from wtcontrol import cli
from wtcontrol.core.errors import EXIT_INPUT

ROOT = Path(__file__).resolve().parents[1]

#: command -> (study module, its options besides --out and --quick)
STUDIES = {
    "island": ("wtcontrol.studies.ch6_island", ("--workers", "--no-progress")),
    "statistics": ("wtcontrol.studies.ch6_statistics", ("--workers", "--no-progress")),
    "blackstart": ("wtcontrol.studies.ch7_black_start", ("--load",)),
    "wind-model": ("wtcontrol.studies.wind_model", ()),
    "farm-wind": ("wtcontrol.studies.farm_wind", ()),
    "aggregation": ("wtcontrol.studies.ch6_farm", ()),
    "statements": ("wtcontrol.studies.ch8_statements", ("--workers", "--no-progress")),
    "effort": ("wtcontrol.studies.equal_effort", ("--workers", "--no-progress")),
}


@pytest.mark.parametrize("command", sorted(STUDIES))
def test_help_lists_the_study_options(command, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main([command, "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert text.startswith(f"usage: wtcontrol {command}")
    for opt in ("--out", "--quick", *STUDIES[command][1]):
        assert opt in text, f"wtcontrol {command} --help does not show {opt}"


def test_top_level_help_names_every_study(capsys) -> None:
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    text = capsys.readouterr().out
    for command in STUDIES:
        assert f"    {command}" in text


@pytest.mark.parametrize(("argv", "expected"), [
    (["island", "--quick", "--out", "R", "--workers", "3", "--no-progress"],
     {"quick": True, "out": "R", "workers": 3, "progress": False}),
    (["island"], {"quick": False, "out": "results", "workers": None, "progress": True}),
    (["statistics", "--quick", "--workers", "1", "--out", "R"],
     {"quick": True, "out": "R", "workers": 1, "progress": True}),
    (["blackstart", "--load", "fan", "--out", "R"],
     {"quick": False, "out": "R", "load": "fan"}),
    (["wind-model", "--quick"], {"quick": True, "out": "results"}),
    (["farm-wind", "--out", "R"], {"quick": False, "out": "R"}),
    (["aggregation", "--quick"], {"quick": True, "out": "results"}),
    (["statements", "--workers", "2", "--no-progress"],
     {"quick": False, "out": "results", "workers": 2, "progress": False}),
    (["effort", "--quick", "--out", "R"],
     {"quick": True, "out": "R", "workers": None, "progress": True}),
])
def test_the_command_passes_its_options_to_the_study(argv, expected, monkeypatch,
                                                      tmp_path) -> None:
    import importlib

    monkeypatch.chdir(tmp_path)
    mod = importlib.import_module(STUDIES[argv[0]][0])
    seen: dict = {}

    class Stop(Exception):
        pass

    def fake_main(**kwargs):
        seen.update(kwargs)
        raise Stop  # the study's main was reached with these arguments

    monkeypatch.setattr(mod, "main", fake_main)
    with pytest.raises(Stop):
        cli.main(argv)
    assert seen == expected


def test_farm_wind_quick_writes_summary_figure_and_section(tmp_path, capsys) -> None:
    assert cli.main(["farm-wind", "--quick", "--out", str(tmp_path)]) == 0
    s = json.loads((tmp_path / "farm_wind" / "summary.json").read_text())
    assert s["quick"] is True
    fig = tmp_path / "farm_wind" / s["figures"][0]
    assert fig.stat().st_size > 10_000
    section = (tmp_path / "farm-wind.md").read_text()
    assert section.startswith("## The farm's wind")
    assert f"farm_wind/{s['figures'][0]}" in section  # the figure link resolves from DIR
    assert (tmp_path / "farm_wind" / s["figures"][0]).is_file()
    out = capsys.readouterr().out
    assert f"compact farm {s['slopes']['farm_compact']:.2f}" in out
    assert not list(tmp_path.rglob(".*"))  # no temporary file left


@pytest.mark.parametrize("argv", [
    ["island", "--workers", "0"],
    ["statistics", "--workers", "two"],
    ["blackstart", "--no-such-option"],
    ["wind-model", "stray-argument"],
    ["farm-wind", "--quick=yes"],
    ["effort", "--workers", "-1"],
])
def test_bad_option_exits_2(argv, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == EXIT_INPUT
    err = capsys.readouterr().err
    assert "error:" in err and argv[-1].split("=")[0] in err  # names the bad option or value


def test_unknown_motor_load_is_an_input_error_before_anything_is_written(tmp_path,
                                                                        capsys) -> None:
    out = tmp_path / "r"
    assert cli.main(["blackstart", "--quick", "--load", "wind", "--out", str(out)]) == EXIT_INPUT
    err = capsys.readouterr().err
    assert "wtcontrol blackstart: error:" in err and "'wind'" in err and "fan" in err
    assert not out.exists()


def test_out_that_is_a_file_is_an_input_error(tmp_path, capsys) -> None:
    f = tmp_path / "file"
    f.write_text("")
    assert cli.main(["farm-wind", "--quick", "--out", str(f)]) == EXIT_INPUT
    assert "is a file, not a folder" in capsys.readouterr().err


def test_analyses_holds_no_copy_of_a_command() -> None:
    """The studies run as ``wtcontrol <study>``; analyses/ keeps the scripts that are not
    commands, and its README names the commands."""
    scripts = sorted(p.name for p in (ROOT / "analyses").glob("*.py"))
    assert scripts, "analyses/ has no script"
    for name in scripts:
        assert "runpy" not in (ROOT / "analyses" / name).read_text(), name
    readme = (ROOT / "analyses" / "README.md").read_text()
    for name in scripts:
        assert name in readme, f"analyses/README.md does not describe {name}"
    for command in STUDIES:
        assert f"wtcontrol {command}" in readme


@pytest.mark.parametrize(("argv", "fresh"), [(["reproduce"], False),
                                             (["reproduce", "--fresh"], True)])
def test_reproduce_fresh_ignores_the_cache_of_finished_cases(argv, fresh, monkeypatch,
                                                             tmp_path) -> None:
    """``wtcontrol reproduce --fresh`` asks the study to compute every case again."""
    from wtcontrol.studies import reproduce

    seen = {}

    def stand_in(**kw):
        seen.update(kw)
        return {"claims_ch6": {"hold": 0, "total": 0, "calibrated": 0, "consistency": 0},
                "total_s": 0.0}

    monkeypatch.setattr(reproduce, "main", stand_in)
    assert cli.main([*argv, "--out", str(tmp_path)]) == 0
    assert seen["fresh"] is fresh
