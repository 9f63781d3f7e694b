"""The import paths from before the layers: each old module name imports the module at its
new place (the same object) with a DeprecationWarning naming the new path; the package's
attributes (``wt.wind``) do not warn."""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import warnings

import pytest

import wtcontrol as wt
from wtcontrol._moved import MOVED, new_name

#: a name each old module must still give
NAMES = {
    "wtcontrol.params": "ParamSet", "wtcontrol.signals": "SIGNALS", "wtcontrol._jit": "kernel",
    "wtcontrol.cache": "fingerprint", "wtcontrol.io": "write_json_atomic",
    "wtcontrol.progress": "bar", "wtcontrol._workers": "process_pool",
    "wtcontrol._precompile": "start", "wtcontrol.blocks._base": "BlockSpec",
    "wtcontrol.fused": "FusedSystem", "wtcontrol.bs23": "bs23",
    "wtcontrol.rosenbrock": "ros34pw2", "wtcontrol.aero": "analytic_surface",
    "wtcontrol.wind": "turbine_winds", "wtcontrol.blocks": "speed_controller",
    "wtcontrol.plants": "hydro_unit", "wtcontrol.systems": "build_turbine",
    "wtcontrol.island": "build_island", "wtcontrol.blackstart": "build_black_start",
    "wtcontrol.farm": "individual_farm", "wtcontrol.linear": "linearize",
    "wtcontrol.metrics": "summary", "wtcontrol.deload": "calibrate_pitch_offset",
    "wtcontrol.calibration": "calibrate", "wtcontrol.robustness": "PARAMETERS",
    "wtcontrol.scenario": "Scenario", "wtcontrol.sweep": "run_sweep",
    # submodules of the moved packages
    "wtcontrol.blocks.user": "user_regulator", "wtcontrol.blocks.speed": "speed_controller",
    "wtcontrol.plants.hydro": "kundur_gains", "wtcontrol.plants.motor": "induction_motor",
    # the wind model's modules before its subpackage
    "wtcontrol.models.farm_wind": "farm_field", "wtcontrol.models.turbulence": "kaimal_psd",
}
OLD_FUSED_NAMES = ("Layout", "AssemblyError", "interp_rows", "dp5", "jac_fd", "linearize_fd",
                   "fd_partials_into", "typed_rhs", "PI_BETA", "fused_nlsys")


def test_every_moved_module_is_listed() -> None:
    assert set(MOVED) <= set(NAMES)


@pytest.mark.parametrize("old", sorted(NAMES))
def test_old_path_warns_and_gives_the_new_module(old: str) -> None:
    new = new_name(old)
    assert new is not None and new != old
    target = importlib.import_module(new)
    parent = old.rsplit(".", 1)[0]
    if parent != "wtcontrol":  # a moved package's submodule: its package warns on its own
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            importlib.import_module(parent)
    saved = sys.modules.pop(old, None)
    try:
        with pytest.warns(DeprecationWarning, match=rf"{old} is deprecated: import {new}"):
            mod = importlib.import_module(old)
        assert mod is target
        assert mod.__name__ == new and mod.__spec__.name == new
        assert hasattr(mod, NAMES[old])
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            exec(f"from {old} import {NAMES[old]}", {})  # already imported: no second warning
    finally:
        sys.modules.pop(old, None)
        if saved is not None:
            sys.modules[old] = saved


def test_old_fused_path_keeps_its_names() -> None:
    sys.modules.pop("wtcontrol.fused", None)
    with pytest.warns(DeprecationWarning):
        import wtcontrol.fused as old
    for name in OLD_FUSED_NAMES:
        assert hasattr(old, name), name
    sys.modules.pop("wtcontrol.fused", None)


def test_package_attributes_do_not_warn() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for short in ("wind", "island", "systems", "params", "io", "fused", "scenario", "sweep",
                      "linear", "metrics", "blocks", "plants", "cache", "simulation"):
            assert getattr(wt, short).__name__.startswith("wtcontrol.")
        assert wt.wind.turbine_winds is importlib.import_module(
            "wtcontrol.models.wind").turbine_winds
        assert wt.blocks.user.user_regulator is wt.user_regulator
        from wtcontrol import wind  # noqa: F401 - the attribute, not the old module path


def test_python_m_with_an_old_name_runs_the_new_module() -> None:
    env = dict(os.environ, PYTHONWARNINGS="default")
    r = subprocess.run([sys.executable, "-m", "wtcontrol.wind"], capture_output=True,
                       text=True, env=env, timeout=300)
    assert r.returncode == 2, r.stderr
    assert "usage: python -m wtcontrol.models.wind regenerate" in r.stdout + r.stderr
    assert "wtcontrol.wind is deprecated: run wtcontrol.models.wind" in r.stderr
