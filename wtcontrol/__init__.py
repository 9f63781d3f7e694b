"""wtcontrol: wind-turbine frequency control and power smoothing, built on python-control.

Implements the system of "A New Wind Turbine Control Method to Smooth Power Generation"
(Chalmers MSc thesis, 2012): a full-converter wind turbine aggregated to a 60 MW farm, its
speed and pitch controllers, the f-reg / P-reg / c-reg regulators, an island of six hydro
units, and a black start with an induction motor.

The most used names are available from the top level (imported on first use):

>>> import wtcontrol as wt
>>> asm = wt.build_island(regulator="f-reg")
>>> res = wt.simulate(asm, wt.island_inputs(asm, wt.reference_series("normal")), 600.0)
>>> res.status
'ok'
>>> bool(49.0 < res["f_Hz"].min() < 50.0 < res["f_Hz"].max() < 51.0)
True
"""

from importlib import import_module
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("wtcontrol")
except PackageNotFoundError:  # pragma: no cover - running from a source tree not installed
    __version__ = "0.1.0"

_LAZY = {
    "TurbineConfig": "wtcontrol.systems",
    "build_turbine": "wtcontrol.systems",
    "load_turbine_toml": "wtcontrol.systems",
    "REGULATORS": "wtcontrol.systems",
    "build_island": "wtcontrol.island",
    "island_inputs": "wtcontrol.island",
    "build_black_start": "wtcontrol.blackstart",
    "simulate": "wtcontrol.simulation",
    "SolverPolicy": "wtcontrol.simulation",
    "Result": "wtcontrol.simulation",
    "Scenario": "wtcontrol.scenario",
    "run_scenario": "wtcontrol.scenario",
    "load_scenario": "wtcontrol.scenario",
    "reference_series": "wtcontrol.wind",
    "read_wind_csv": "wtcontrol.wind",
    "synthesise": "wtcontrol.wind",
    "demo_series": "wtcontrol.wind",
    "analytic_surface": "wtcontrol.aero",
    "read_cp_ct_cq": "wtcontrol.aero",
    "calibrate_pitch_offset": "wtcontrol.deload",
    "user_regulator": "wtcontrol.blocks.user",
}

#: submodules reachable as attributes (``wt.scenario.THESIS_OFFSETS``) without an import
_SUBMODULES = (
    "aero", "blackstart", "deload", "fused", "io", "island", "linear", "metrics", "params",
    "plotting", "scenario", "signals", "simulation", "sweep", "systems", "wind", "blocks",
    "plants", "studies", "cache", "testing", "examples",
)

__all__ = ["__version__", *_LAZY, *_SUBMODULES]


def __getattr__(name):
    # A lazy name is resolved once and then bound in the module namespace, so later lookups
    # never reach this function (and importing a submodule can never rebind a public name:
    # no submodule shares a public function's name).
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name]), name)
    elif name in _SUBMODULES:
        value = import_module(f"wtcontrol.{name}")
    else:
        raise AttributeError(f"module 'wtcontrol' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(__all__)
