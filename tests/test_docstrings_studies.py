"""numpydoc's validation of the docstrings of the upper layers' public API.

Walks the modules of the analysis layer's metrics, deloading, calibration, uncertainty and
linear analysis (:mod:`wtcontrol.analysis.linear`: operating points, linearisation, margins,
modes, comparisons), the grid-code prequalification (:mod:`wtcontrol.gridcode`), the
studies, the plotting, report, testing and diagram modules and the command line, and
validates every public function and class (a name in the module's ``__all__``, or, in a module without one, a
function or class defined at module level whose name has no leading underscore) and the
public methods and properties those classes define themselves, with the checks of
``tests/test_docstrings.py`` (:data:`CHECKS`).  An Examples section (EX01) is required only
of the top-level names of ``wtcontrol.__all__``, as there; a public function added to one of
these modules without a proper docstring fails here.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest

validate = pytest.importorskip("numpydoc.validate")

from test_docstrings import CHECKS, MEMBER_EXEMPT  # noqa: E402  (tests/ is on sys.path)

import wtcontrol  # noqa: E402

#: the modules walked (a package stands for itself and every module under it); the
#: modules left out are another walk's (the lower layers) or are named in
#: :data:`SKIPPED_MODULES`
PACKAGES = (
    "wtcontrol.analysis.metrics",
    "wtcontrol.analysis.deload",
    "wtcontrol.analysis.calibration",
    "wtcontrol.analysis.uncertainty",
    "wtcontrol.analysis.linear",
    "wtcontrol.gridcode",
    "wtcontrol.studies",
    "wtcontrol.plotting",
    "wtcontrol.report",
    "wtcontrol.testing",
    "wtcontrol.diagrams",
    "wtcontrol.cli",
)
#: modules under :data:`PACKAGES` validated elsewhere (being restructured)
SKIPPED_MODULES: frozenset[str] = frozenset()


def modules() -> list[str]:
    """Names of the modules walked: :data:`PACKAGES` and their submodules, less the skipped."""
    out = []
    for name in PACKAGES:
        module = importlib.import_module(name)
        out.append(name)
        if hasattr(module, "__path__"):
            for info in pkgutil.walk_packages(module.__path__, prefix=f"{name}."):
                out.append(info.name)
    return [m for m in out if not any(m == s or m.startswith(f"{s}.") for s in SKIPPED_MODULES)]


def public_objects(module_name: str) -> list[tuple[str, object]]:
    """(import path, object) of the public functions and classes of one module.

    Public: named in ``__all__`` or, without an ``__all__``, defined at module level with a
    name that has no leading underscore.  The path is the defining module's, so a name
    re-exported by a package is validated once, where it is defined.
    """
    module = importlib.import_module(module_name)
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n, v in vars(module).items()
                 if not n.startswith("_") and getattr(v, "__module__", None) == module_name]
    out = []
    for name in names:
        obj = getattr(module, name)
        if inspect.isfunction(obj) or inspect.isclass(obj):
            out.append((f"{obj.__module__}.{obj.__qualname__}", obj))
    return out


def _members(cls: type) -> list[str]:
    """Import paths of the public methods and properties that ``cls`` defines itself."""
    out = []
    for name, value in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(value, (staticmethod, classmethod)):
            value = value.__func__
        if inspect.isfunction(value) or isinstance(value, property):
            out.append(f"{cls.__module__}.{cls.__qualname__}.{name}")
    return out


def _walked() -> tuple[list[tuple[str, object]], list[str]]:
    skipped = tuple(f"{s}." for s in SKIPPED_MODULES)
    seen: dict[str, object] = {}
    for module_name in modules():
        for path, obj in public_objects(module_name):
            if path.startswith("wtcontrol.") and not path.startswith(skipped):
                seen.setdefault(path, obj)
    objects = sorted(seen.items())
    members = [m for _, obj in objects if inspect.isclass(obj) for m in _members(obj)]
    return objects, members


OBJECTS, MEMBERS = _walked()
#: the objects of ``wtcontrol.__all__`` (an Examples section is required of them alone)
TOP_LEVEL = frozenset(id(getattr(wtcontrol, n)) for n in wtcontrol.__all__)


def _failures(path: str, checks: frozenset[str]) -> list[str]:
    result = validate.validate(path)
    return [f"{code}: {message}" for code, message in result["errors"] if code in checks]


def test_the_walk_finds_the_public_api():
    paths = {p for p, _ in OBJECTS}
    assert {"wtcontrol.gridcode.farm.Farm", "wtcontrol.gridcode.qualify.qualify",
            "wtcontrol.analysis.metrics.summary", "wtcontrol.cli.main",
            "wtcontrol.report.write_report", "wtcontrol.diagrams.output.write_all",
            "wtcontrol.analysis.linear.operating.operating_point",
            "wtcontrol.analysis.linear.response.margins",
            "wtcontrol.analysis.linear.point.analyse_point"} <= paths
    assert {"wtcontrol.studies.stability.main",
            "wtcontrol.studies.stability.compute.rows_task",
            "wtcontrol.studies.stability.figures.bode_figure",
            "wtcontrol.studies.stability.report.report_section"} <= paths
    assert "wtcontrol.studies.ch7_black_start.main" in paths
    assert not any(p.rsplit(".", 1)[-1].startswith("_") for p in paths)
    assert len(OBJECTS) >= 150
    assert "wtcontrol.gridcode.farm.Farm.respond" in MEMBERS
    assert "wtcontrol.analysis.linear.point.PointAnalysis.min_pm" in MEMBERS


@pytest.mark.parametrize(("path", "obj"), OBJECTS, ids=[p for p, _ in OBJECTS])
def test_public_docstring(path, obj):
    checks = CHECKS if id(obj) in TOP_LEVEL else CHECKS - MEMBER_EXEMPT
    failures = _failures(path, checks)
    assert not failures, f"{path}:\n  " + "\n  ".join(failures)


@pytest.mark.parametrize("path", MEMBERS)
def test_member_docstring(path):
    failures = _failures(path, CHECKS - MEMBER_EXEMPT)
    assert not failures, f"{path}:\n  " + "\n  ".join(failures)


@pytest.mark.parametrize("name", ["FcrEdition", "FfrEdition", "RfgParams"])
def test_edition_docstrings_follow_their_fields(name):
    """Each documented parameter of a grid-code edition states the field's default, unit,
    allowed range and source as the field declares them: a changed number fails here."""
    import dataclasses

    from numpydoc.docscrape import ClassDoc

    from wtcontrol.gridcode import editions

    cls = getattr(editions, name)
    documented = {p.name: " ".join(p.desc) for p in ClassDoc(cls)["Parameters"]}
    for f in dataclasses.fields(cls):
        unit = f.metadata["unit"]
        lo, hi = f.metadata["range"]
        want = (f"Default {f.default:g}{'' if unit in ('-', '') else f' [{unit}]'}, "
                f"allowed [{lo:g}, {hi:g}].")
        src = " ".join(f.metadata["source"].split())
        got = " ".join(documented[f.name].split())
        assert got.startswith(want), (name, f.name, got)
        assert src[1:].rstrip(".") in got, (name, f.name, "source differs", got)
