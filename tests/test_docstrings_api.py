"""numpydoc's validation of every public function and class of the listed packages.

``tests/test_docstrings.py`` checks the top-level names of ``wtcontrol.__all__`` (with an
Examples section each); this file walks the packages of :data:`PACKAGES` and checks, with
the same codes (:data:`test_docstrings.CHECKS` without EX01), every public function and
class of every module in them (numba kernels and cached functions included) and the public
methods and properties each class defines itself. A public name is one in the module's
``__all__``, or, in a module without ``__all__``, one defined there at module level whose
name does not start with ``_``. An object is checked once, under the module that defines it
(a package's ``__init__`` that re-exports a name adds nothing), so a public function added
later without a proper docstring fails here.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import sys

import pytest

validate = pytest.importorskip("numpydoc.validate")

from test_docstrings import CHECKS, MEMBER_EXEMPT  # noqa: E402

#: the packages whose public functions and classes are validated (each with its subpackages)
PACKAGES = [
    "wtcontrol.core",
    "wtcontrol.runtime",
    "wtcontrol.engine",
    "wtcontrol.models",
    "wtcontrol.simulation",
    "wtcontrol.runs",
]

#: modules (with their submodules) inside :data:`PACKAGES` not validated yet: remove an entry
#: when its module's public docstrings pass
EXCLUDED_MODULES = frozenset({
    # deprecated aliases of wtcontrol.models.wind's modules (wtcontrol/_moved.py; importing
    # them warns): their objects are checked under wtcontrol.models.wind
    "wtcontrol.models.turbulence",
    "wtcontrol.models.farm_wind",
})

#: codes checked: the Examples section is required only of the top-level names
API_CHECKS = CHECKS - MEMBER_EXEMPT


def _excluded(module_name: str) -> bool:
    return any(module_name == m or module_name.startswith(m + ".") for m in EXCLUDED_MODULES)


def _modules(package_name: str) -> list[str]:
    """The package and every module below it, outside :data:`EXCLUDED_MODULES`."""
    package = importlib.import_module(package_name)
    names = [package_name]
    if hasattr(package, "__path__"):
        names += [m.name for m in pkgutil.walk_packages(package.__path__, package_name + ".")]
    return [n for n in names if not _excluded(n)]


def _public_names(module) -> list[str]:
    if hasattr(module, "__all__"):
        return list(module.__all__)
    return [n for n, v in vars(module).items()
            if not n.startswith("_") and getattr(v, "__module__", None) == module.__name__]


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


def _is_function_or_class(obj) -> bool:
    """A function, a class, or a function wrapped by a decorator that keeps it reachable:
    a numba kernel or intrinsic (``py_func``, ``__wrapped__``) or ``functools.lru_cache``
    (``__wrapped__``)."""
    if inspect.isfunction(obj) or inspect.isclass(obj):
        return True
    return inspect.isfunction(getattr(obj, "py_func", None) or getattr(obj, "__wrapped__", None))


def public_objects(package_name: str) -> list[str]:
    """Import paths of the public functions and classes of ``package_name`` and its
    submodules, and of the public methods and properties those classes define.

    Each object is listed once, under the module that defines it; an object defined
    outside the package (a re-export) is not listed, and one whose ``__module__`` does not
    hold it (a wrapper that copied it) under the deepest module that makes it public.
    """
    wanted = set(_modules(package_name))
    found: dict[int, tuple[object, str, list[str]]] = {}
    for module_name in sorted(wanted):
        module = importlib.import_module(module_name)
        for name in _public_names(module):
            obj = getattr(module, name, None)
            if _is_function_or_class(obj) and getattr(obj, "__qualname__", name) == name:
                found.setdefault(id(obj), (obj, name, []))[2].append(module_name)
    out: list[str] = []
    for obj, name, where in found.values():
        defining = sys.modules.get(getattr(obj, "__module__", None) or "")
        if defining is not None and getattr(defining, name, None) is obj:
            if defining.__name__ not in wanted:
                continue  # re-exported from outside the package
            home = defining.__name__
        else:
            home = max(where, key=lambda m: m.count("."))
        out.append(f"{home}.{name}")
        if inspect.isclass(obj):
            out += [m.replace(f"{obj.__module__}.", f"{home}.", 1) for m in _members(obj)]
    return out


OBJECTS = sorted({p for package in PACKAGES for p in public_objects(package)})


def test_the_walk_finds_the_public_api():
    assert {"wtcontrol.core.params.ParamSet", "wtcontrol.runtime.files.write_json_atomic",
            "wtcontrol.models.turbine.build_turbine", "wtcontrol.models.plants.rotor.rotor",
            "wtcontrol.simulation.run.simulate", "wtcontrol.simulation.run.Result.to_dataframe",
            "wtcontrol.runs.sweep.load_sweep"} <= set(OBJECTS)
    # a re-export is listed once, under the module that defines it: from outside the
    # package not at all, from inside under its home
    assert not any(p.startswith("wtcontrol.engine.") for p in public_objects("wtcontrol.models"))
    assert "wtcontrol.engine.integrators.dp5.dp5" in OBJECTS
    assert "wtcontrol.engine.fused.dp5" not in OBJECTS
    assert len(OBJECTS) >= 150


def _validated(path: str) -> dict:
    """numpydoc's result for ``path``; an object that compiles a Python function (``py_func``:
    a numba dispatcher, or a kernel compiled on its first call, whose own signature is
    ``(*args)``) is validated as that function, whose signature is the call's."""
    obj = validate.Validator._load_obj(path)
    inner = getattr(obj, "py_func", None)
    if not inspect.isfunction(obj) and inspect.isfunction(inner):
        return validate.validate(validate.get_doc_object(inner))
    return validate.validate(path)


@pytest.mark.parametrize("path", OBJECTS)
def test_public_docstring(path):
    result = _validated(path)
    failures = [f"{code}: {message}" for code, message in result["errors"] if code in API_CHECKS]
    assert not failures, f"{path}:\n  " + "\n  ".join(failures)


def test_the_walk_and_the_checks_catch_an_undocumented_function(tmp_path, monkeypatch):
    # a package as a helper would add it: a documented function, an undocumented one, a
    # class with an undocumented method, a private function and a re-export
    pkg = tmp_path / "walked_pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text('"""A package."""\n\nfrom .mod import good\n')
    (pkg / "mod.py").write_text(
        '"""A module."""\n\n'
        'from math import sqrt\n\n\n'
        'def good(x):\n'
        '    """Twice a number.\n\n    Parameters\n    ----------\n    x : float\n'
        '        The number.\n\n    Returns\n    -------\n    float\n        Twice it.\n    """\n'
        '    return 2 * x\n\n\n'
        'def bad(x):\n    return x\n\n\n'
        'def _private(x):\n    return x\n\n\n'
        'class Thing:\n    """A thing."""\n\n    def method(self, y):\n        return y\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    found = public_objects("walked_pkg")
    # each once, under its own module; the private function and the imported sqrt are not
    assert found == ["walked_pkg.mod.good", "walked_pkg.mod.bad", "walked_pkg.mod.Thing",
                     "walked_pkg.mod.Thing.method"]
    codes = {p: {c for c, _ in validate.validate(p)["errors"] if c in API_CHECKS}
             for p in found}
    assert codes["walked_pkg.mod.good"] == set()
    assert "GL08" in codes["walked_pkg.mod.bad"]
    assert "GL08" in codes["walked_pkg.mod.Thing.method"]
