"""Every code block of README.md and every docstring example runs -- twice in one process,
as a notebook cell that is run again would."""

from __future__ import annotations

import doctest
import importlib
import pkgutil
import re
import shutil
from importlib import resources
from pathlib import Path

import pytest

import wtcontrol
from wtcontrol.runs.scenario import load_scenario, run_scenario
from wtcontrol.runs.sweep import load_sweep

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCK = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)


def _blocks(lang: str) -> list[str]:
    return [body for kind, body in BLOCK.findall(README.read_text()) if kind == lang]


def _toml_block(marker: str) -> str:
    found = [b for b in _blocks("toml") if marker in b]
    assert len(found) == 1, f"README: expected one TOML block containing {marker!r}"
    return found[0]


@pytest.fixture
def readme_dir(tmp_path: Path, monkeypatch) -> Path:
    """A folder with the files the README's snippets name: my_turbine.toml (the README's
    turbine block), the table it names, my_wind.csv."""
    monkeypatch.chdir(tmp_path)
    turbine = _toml_block("[aero]")
    (tmp_path / "my_turbine.toml").write_text(turbine)
    table = re.search(r'table = "([^"]+)"', turbine).group(1)
    shipped = resources.files("wtcontrol") / "data" / "turbines" / table
    assert shipped.is_file(), f"README names {table}, which wtcontrol does not ship"
    shutil.copy(shipped, tmp_path / table)
    wtcontrol.reference_series("normal").to_csv(tmp_path / "my_wind.csv")
    return tmp_path


def test_readme_python_blocks_run_twice(readme_dir: Path) -> None:
    blocks = _blocks("python")
    assert len(blocks) >= 2
    ns: dict = {}
    for _ in range(2):
        for code in blocks:
            exec(compile(code, str(README), "exec"), ns)  # noqa: S102 - the README's own code
    # what the first block promises
    assert ns["res"].status == "ok"
    assert ns["res"]["f_Hz"].shape == ns["res"].t.shape
    assert ns["cfg"].surface.name.endswith("Cp_Ct_Cq.IEA15MW.txt")
    assert ns["wind"].duration == pytest.approx(600.0)


def test_readme_scenario_file_runs(tmp_path: Path) -> None:
    f = tmp_path / "scenario.toml"
    f.write_text(_toml_block("[[load_steps]]"))
    for _ in range(2):
        sc = load_scenario(f)
        r = run_scenario(sc)
        assert r["status"] == "ok"
        assert sc.regulator == "f-reg" and sc.params == {"reg_k_fs": 6.0}


def test_readme_sweep_file_loads(tmp_path: Path) -> None:
    f = tmp_path / "sweep.toml"
    f.write_text(_toml_block("[factors]"))
    spec = load_sweep(f)
    assert len(spec.cases) == 50 * 3 * 3  # seeds x regulators x offsets, as the README says


def _modules() -> list[str]:
    names = ["wtcontrol"]
    for m in pkgutil.walk_packages(wtcontrol.__path__, "wtcontrol."):
        names.append(m.name)
    return names


def test_docstring_examples_run_twice() -> None:
    ran = 0
    for name in _modules():
        mod = importlib.import_module(name)
        for _ in range(2):
            res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
            assert res.failed == 0, f"docstring example in {name} failed"
            ran += res.attempted
    assert ran >= 2 * 5  # at least the package docstring's example, twice
