"""The import paths of the modules before the package was divided into layers (and before
the wind model became a subpackage).

``import wtcontrol.wind`` (or ``from wtcontrol.systems import build_turbine``) still works: a
finder on :data:`sys.meta_path` answers each old name with the module at its new place -- the
same module object, so an attribute set through either name is seen through both -- and emits
a :class:`DeprecationWarning` that names the new path.  Attribute access from the package
(``wt.wind``, ``wt.systems``) is not deprecated and does not warn.  ``python -m`` with an old
name (``python -m wtcontrol.wind regenerate``) runs the new module.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import warnings

#: old module -> new module (a package entry maps its submodules too)
MOVED = {
    "wtcontrol.params": "wtcontrol.core.params",
    "wtcontrol.signals": "wtcontrol.core.signals",
    "wtcontrol._jit": "wtcontrol.runtime.jit",
    "wtcontrol.cache": "wtcontrol.runtime.cache",
    "wtcontrol.io": "wtcontrol.runtime.files",
    "wtcontrol.progress": "wtcontrol.runtime.progress",
    "wtcontrol._workers": "wtcontrol.runtime.workers",
    "wtcontrol._precompile": "wtcontrol.runtime.precompile",
    "wtcontrol.blocks._base": "wtcontrol.engine.spec",
    "wtcontrol.fused": "wtcontrol.engine.fused",
    "wtcontrol.bs23": "wtcontrol.engine.integrators.bs23",
    "wtcontrol.rosenbrock": "wtcontrol.engine.integrators.rosenbrock",
    "wtcontrol.aero": "wtcontrol.models.aero",
    "wtcontrol.wind": "wtcontrol.models.wind",
    "wtcontrol.blocks": "wtcontrol.models.blocks",
    "wtcontrol.plants": "wtcontrol.models.plants",
    "wtcontrol.systems": "wtcontrol.models.turbine",
    "wtcontrol.island": "wtcontrol.models.island",
    "wtcontrol.blackstart": "wtcontrol.models.blackstart",
    "wtcontrol.farm": "wtcontrol.models.farm",
    "wtcontrol.linear": "wtcontrol.analysis.linear",
    "wtcontrol.metrics": "wtcontrol.analysis.metrics",
    "wtcontrol.deload": "wtcontrol.analysis.deload",
    "wtcontrol.calibration": "wtcontrol.analysis.calibration",
    "wtcontrol.robustness": "wtcontrol.analysis.uncertainty",
    "wtcontrol.scenario": "wtcontrol.runs.scenario",
    "wtcontrol.sweep": "wtcontrol.runs.sweep",
    # the wind model's modules, now in its subpackage
    "wtcontrol.models.farm_wind": "wtcontrol.models.wind.farm_scale",
    "wtcontrol.models.turbulence": "wtcontrol.models.wind.turbulence",
}
#: the packages whose submodules moved with them
_PACKAGES = ("wtcontrol.blocks", "wtcontrol.plants")


def new_name(old: str) -> str | None:
    """The module that ``old`` (an import path before the layers) now is, or None."""
    if old in MOVED:
        return MOVED[old]
    for pkg in _PACKAGES:
        if old.startswith(pkg + "."):
            return MOVED[pkg] + old[len(pkg):]
    return None


class _Loader(importlib.abc.Loader):
    def __init__(self, old: str, new: str):
        self.old, self.new = old, new

    def create_module(self, spec):
        warnings.warn(f"{self.old} is deprecated: import {self.new} instead",
                      DeprecationWarning, stacklevel=2)
        module = importlib.import_module(self.new)
        self._spec = module.__spec__
        return module

    def exec_module(self, module):
        # the import system has set __spec__ to the old name's spec; the module keeps its own
        module.__spec__ = self._spec

    def get_code(self, fullname):
        # python -m <old name>: run the new module as __main__
        src = (f"import runpy, warnings\n"
               f"warnings.warn({self.old!r} ' is deprecated: run ' {self.new!r} ' instead',"
               f" DeprecationWarning, stacklevel=1)\n"
               f"runpy.run_module({self.new!r}, run_name='__main__', alter_sys=True)\n")
        return compile(src, f"<{self.old}>", "exec")

    def is_package(self, fullname):
        return False


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname, path=None, target=None):
        new = new_name(fullname)
        if new is None:
            return None
        return importlib.machinery.ModuleSpec(fullname, _Loader(fullname, new))


def install() -> None:
    """Put the finder first on :data:`sys.meta_path` (once)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.insert(0, _Finder())
