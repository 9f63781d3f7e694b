"""The package's contracts: its layers (import-linter, ``.importlinter``), no private name
imported from another package, and one base class for every error it raises."""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
import shutil
import subprocess
from pathlib import Path

import pytest

import wtcontrol
from wtcontrol.core.errors import EXIT_INPUT, WtcontrolError, WtcontrolWarning

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "wtcontrol"


def _modules() -> list[tuple[str, Path]]:
    out = []
    for path in sorted(PKG.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out.append((".".join(parts), path))
    return out


def _package_of(module: str) -> str:
    """The package a module belongs to (a package belongs to itself)."""
    return module if (ROOT / module.replace(".", "/")).is_dir() else module.rsplit(".", 1)[0]


def private_imports() -> list[str]:
    """Every ``from <module> import _name`` whose module lies in another package."""
    found = []
    for module, path in _modules():
        pkg = _package_of(module)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.ImportFrom):
                continue
            if node.level:
                base = pkg.split(".")[:len(pkg.split(".")) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            if not source.startswith("wtcontrol"):
                continue
            for alias in node.names:
                name = alias.name
                if name.startswith("_") and not name.startswith("__") \
                        and _package_of(source) != pkg:
                    found.append(f"{module}:{node.lineno}: from {source} import {name}")
    return found


def test_no_private_name_is_imported_from_another_package() -> None:
    assert private_imports() == []


def test_the_private_import_check_sees_one(tmp_path, monkeypatch) -> None:
    # the check itself: a module of another package importing a private name is reported
    fake = tmp_path / "wtcontrol" / "models"
    fake.mkdir(parents=True)
    (tmp_path / "wtcontrol" / "__init__.py").write_text("")
    (fake / "__init__.py").write_text("")
    (fake / "x.py").write_text("from ..engine.fused import _secret\nfrom .y import _ok\n")
    (tmp_path / "wtcontrol" / "engine").mkdir()
    monkeypatch.setattr(f"{__name__}.ROOT", tmp_path)
    monkeypatch.setattr(f"{__name__}.PKG", tmp_path / "wtcontrol")
    assert private_imports() == [
        "wtcontrol.models.x:1: from wtcontrol.engine.fused import _secret"]


def test_layers_and_no_cycles() -> None:
    pytest.importorskip("importlinter")
    exe = shutil.which("lint-imports")
    if exe is None:
        pytest.skip("lint-imports is not on PATH")
    r = subprocess.run([exe, "--no-cache"], cwd=ROOT, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "0 broken" in r.stdout


def _classes(base: type) -> list[type]:
    out = []
    for m in pkgutil.walk_packages(wtcontrol.__path__, "wtcontrol."):
        if m.name.startswith("wtcontrol._"):
            continue
        mod = importlib.import_module(m.name)
        for _, obj in inspect.getmembers(mod, inspect.isclass):
            if obj.__module__ == m.name and issubclass(obj, base):
                out.append(obj)
    return out


def test_every_error_is_a_wtcontrol_error() -> None:
    errors = [c for c in _classes(Exception) if not issubclass(c, Warning)
              and not issubclass(c, KeyboardInterrupt)]
    assert len(errors) >= 12
    assert [c.__qualname__ for c in errors if not issubclass(c, WtcontrolError)] == []
    warns = _classes(Warning)
    assert warns and all(issubclass(c, WtcontrolWarning) for c in warns)


def test_errors_keep_their_standard_bases() -> None:
    from wtcontrol.analysis.linear import OperatingPointError
    from wtcontrol.core.params import ParameterError
    from wtcontrol.models.blocks.user import RegulatorError
    from wtcontrol.models.wind import WindBandError, WindDataError
    from wtcontrol.simulation import SimulationError
    from wtcontrol.studies.claims import ClaimError

    assert issubclass(ParameterError, ValueError) and issubclass(RegulatorError, ParameterError)
    assert issubclass(WindBandError, WindDataError) and issubclass(WindDataError, ValueError)
    assert issubclass(SimulationError, RuntimeError)
    assert issubclass(OperatingPointError, RuntimeError)
    assert issubclass(ClaimError, AssertionError)
    assert ParameterError.exit_code == WindDataError.exit_code == EXIT_INPUT


def test_cli_exits_with_the_error_class_status(monkeypatch, capsys, tmp_path) -> None:
    from wtcontrol import cli
    from wtcontrol.analysis.linear import OperatingPointError
    from wtcontrol.studies.claims import ClaimError

    for exc, status in ((OperatingPointError("no equilibrium"), 3),
                        (ClaimError("rule and verdict disagree"), 1)):
        def boom(args, exc=exc):
            raise exc

        parser = cli.build_parser()
        args = parser.parse_args(["demo", "--quick", "--out", str(tmp_path)])
        args.func = boom
        monkeypatch.setattr(parser, "parse_args", lambda argv=None, a=args: a)
        monkeypatch.setattr(cli, "build_parser", lambda p=parser: p)
        assert cli.main(["demo"]) == status
        assert f"wtcontrol demo: error: {exc}" in capsys.readouterr().err


# -- one of each -----------------------------------------------------------------------------
def _source_hits(pattern: str) -> list[str]:
    import re

    rx = re.compile(pattern)
    return [f"{m}:{i}" for m, path in _modules()
            for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
            if rx.search(line)]


def test_one_definition_of_the_regulator_names_and_the_dp5_tableau() -> None:
    assert _source_hits(r"\(\s*\"mppt\",\s*\"f-reg\",\s*\"p-reg\",\s*\"c-reg\"\s*\)") == [
        "wtcontrol.core.names:10"]
    assert _source_hits(r"\"mppt\": \"MPPT\"") == ["wtcontrol.core.names:13"]
    assert len(_source_hits(r"35(\.0)? / 384")) == 1  # DP5's b_1, in integrators/dp5.py


def test_one_json_treatment_of_infinity() -> None:
    import json
    import math

    import numpy as np

    from wtcontrol.analysis.linear.response import _jsonable
    from wtcontrol.runtime.files import json_number, to_jsonable

    data = to_jsonable({"a": math.inf, "b": -np.inf, "c": math.nan, "d": [np.float64(2.5)]})
    assert data == {"a": "inf", "b": "-inf", "c": None, "d": [2.5]}
    back = json.loads(json.dumps(data, allow_nan=False))
    assert json_number(back["a"]) == math.inf and json_number(back["b"]) == -math.inf
    assert math.isnan(json_number(back["c"])) and json_number(back["d"][0]) == 2.5
    # a loop's margins (an infinite gain margin: no phase crossover) go through the same
    assert [_jsonable(v) for v in (math.inf, -math.inf, math.nan, 3, True)] == [
        "inf", "-inf", None, 3.0, True]


def test_sweep_table_reads_an_infinite_metric_back_as_a_number() -> None:
    import math

    from wtcontrol.runs import sweep

    case = sweep.Case(id="c0", factors={}, scenario=None)
    row = sweep._row(case, {"status": "ok", "metrics": {"x": "inf", "y": None, "z": 1.5}})
    assert row["x"] == math.inf and math.isnan(row["y"]) and row["z"] == 1.5


# -- the code speaks of the project alone ------------------------------------------------------
def test_no_tracker_numbers_and_no_files_outside_the_repository() -> None:
    import re

    rx = re.compile(r"[Ii]ssues? \d|issue#|\b(?:DESIGN|STYLE|PERFORMANCE|GRIDCODE)\.md\b")
    paths = [p for p in PKG.rglob("*") if p.suffix in (".py", ".md", ".toml", ".json", ".csv",
                                                       ".txt") and "__pycache__" not in p.parts]
    for folder in ("analyses", "benchmarks", "notebooks", "tests"):
        paths += [p for p in (ROOT / folder).rglob("*") if p.suffix in (".py", ".md", ".ipynb")]
    paths += [ROOT / "README.md", ROOT / "ARCHITECTURE.md"]
    found = []
    for path in paths:
        if path.resolve() == Path(__file__).resolve():
            continue
        for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if rx.search(line):
                found.append(f"{path.relative_to(ROOT)}:{i}: {line.strip()[:80]}")
    assert found == []
