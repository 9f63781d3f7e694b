"""Sweeps: the product of named factors, run locally on all cores or on a Dask cluster,
resumable, with one tidy table of metrics.

The thesis drew each Chapter 6 conclusion from one 10-minute wind series.  A sweep runs
the same cases over many wind realisations, turbulence levels, wind shares, gains and pitch
offsets: every combination of the listed factor values becomes one
:class:`~wtcontrol.runs.scenario.Scenario` (so a case means what it means everywhere else) and
is run by :func:`~wtcontrol.runs.scenario.run_scenario` on the compiled fast path.

Sweep file (TOML; every key is checked, unknown keys and bad values are errors naming the
file and the key)::

    name = "deloading"                 # optional; default: the file name
    description = "..."                # optional

    [base]                             # settings shared by every case (all optional)
    system = "island"                  # island | turbine
    regulator = "f-reg"                # mppt | f-reg | p-reg | c-reg | "my_module:factory"
    case = "22%"                       # wind share: island case "22%" or "36%" (Sec. 6.5)
    beta0 = -1.0                       # pitch offset [deg]; the thesis's "0°" is -1
    duration = 600.0                   # [s]
    pitch_regulated = true             # false: regulator on the speed side only (Sec. 6.6)
    [base.wind]                        # synthetic wind, wtcontrol.models.wind.synthesise arguments
    kind = "normal"                    # normal (NTM) | extreme (ETM)
    seed = 0
    turb_class = "B"                   # IEC class (A+, A, B, C); percentile = "expected"|"90%";
                                       # or ti = 0.15 directly; also i_ref, v_mean, v_ave, c,
                                       # farm, method = "coherent"|"filter"|"direct",
                                       # spacing_m, model = "farm-scale"|"iec" (the wind
                                       # model, wtcontrol.models.wind.farm_scale), layout = "compact"|
                                       # "row", decay_scale, lf_level
    band = false                       # optional: do not enforce the normal-wind band
    [base.params]                      # parameter overrides by prefixed name
    reg_k_fs = 5.0

    [factors]                          # the product of these is run
    seed = { start = 0, stop = 50 }    # a list, or a range {start, stop[, step]}
    kind = ["normal", "extreme"]
    regulator = ["f-reg", "p-reg"]
    beta0 = [-1.0, 3.3, 6.0]
    reg_k_fs = [2.0, 5.0, 10.0]        # any prefixed parameter name (reg_k_fs, pitch_kp, ...)

Several products can be run together as ``[[factors]]`` tables (an array of tables); a
case that two of them produce is run once.  Factor names: the scenario's ``system``,
``regulator``, ``case`` (alias ``wind_share``), ``beta0``, ``duration``,
``pitch_regulated``; the wind's ``seed``, ``kind``, ``v_mean``, ``i_ref``, ``v_ave``, ``c``,
``farm``, ``ti``, ``turb_class``, ``percentile``, ``method``, ``spacing_m`` (the farm's
turbine spacing), ``model`` (the wind model, ``"farm-scale"`` or ``"iec"``:
:mod:`wtcontrol.models.wind.farm_scale`; resolved to the default into every case), ``layout``
(``"compact"`` or ``"row"``), ``decay_scale`` and ``lf_level`` (the farm-scale model's
coherence decay and low-frequency level); and any parameter of the assembled system.

Results: ``<out>/cases/batch-<hash>.json`` -- one file per batch of cases
(``{"records": [...]}``), written atomically when the batch comes back, with each case's
record: its id, factors, status, events and metrics
(:func:`wtcontrol.analysis.metrics.summary` plus the wind statistics); not its scenario,
which its factors give (:func:`sweep_from_mapping`).  The case id is a
hash of the case's resolved settings, so a sweep run again -- after being killed, or with
more seeds added -- skips every case with a finished record and loses nothing but the
batches that had not come back; a case recorded twice (run again after it raised) takes
the record of the newer file.  Single-case files ``<out>/cases/<case-id>.json`` (one
record each) are read as well.  At the end ``<out>/results.parquet`` and
``<out>/results.csv`` hold the tidy table (one row per case of the sweep: factors, status,
metrics) and ``<out>/sweep.json`` a summary.  A normal-wind seed whose series leaves the
normal band (4-12 m/s, below rated: Sec. 6.4.1) is recorded with status
``"wind rejected"``; a case that raised is recorded with status ``"error"`` and run again
on the next resume.

Where it runs: locally in worker processes (all cores by default; numba's on-disk cache
makes a worker's start cheap), or given a Dask scheduler address (``tcp://host:8786``) or a
``distributed.Client`` on that cluster (``submit`` / ``as_completed``).  Workers are handed
batches of cases (:func:`run_cases`, at most :data:`BATCH_MAX`, shrinking towards the end
so that the workers finish together; the cases of one wind together so that a worker makes
it once; a worker builds each system once), not single cases; a worker hands back each
record without the factors and scenario the client holds (:func:`_run_batch`); the client
writes every result file as its batch comes back, so the workers need no access to the
output folder, and a killed sweep loses at most the batches in flight.  The table at the
end is made from the records read at the start and those written since (not by reading
the folder again).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import platform
import time
import traceback
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, fields
from itertools import product
from pathlib import Path
from typing import Any

from ..core.names import REGULATORS
from ..core.params import ParameterError, read_toml
from ..runtime.files import json_number, provenance

__all__ = [
    "Case",
    "SweepSpec",
    "load_sweep",
    "sweep_from_mapping",
    "run_sweep",
    "run_case",
    "run_cases",
    "warm_workers",
    "results_table",
    "write_table_csv",
    "factor_column",
    "add_arguments",
    "main",
    "SCENARIO_FACTORS",
    "WIND_FACTORS",
]

SCENARIO_FACTORS = ("system", "regulator", "case", "beta0", "duration", "pitch_regulated")
WIND_FACTORS = ("seed", "kind", "v_mean", "i_ref", "v_ave", "c", "farm", "ti", "turb_class",
                "percentile", "method", "spacing_m", "model", "layout", "decay_scale",
                "lf_level")
_ALIASES = {"wind_share": "case"}
_TOP_KEYS = {"name", "description", "base", "factors"}
_BASE_KEYS = set(SCENARIO_FACTORS) | {"wind", "params", "turbine"}
_WIND_KEYS = set(WIND_FACTORS) | {"band", "reference", "file"}
_DEFAULTS: dict[str, Any] = {"system": "island", "regulator": "mppt", "case": "22%",
                             "beta0": -1.0, "duration": 600.0, "pitch_regulated": True}
#: the status of a case that raised: not finished, a resumed sweep runs it again (every
#: other status -- "ok", "wind rejected", or a model failure such as "frequency collapse",
#: "stall", "solver failed" -- is a finished result)
ERROR = "error"
#: the largest batch of cases handed to one worker at a time.  A 600-s island case takes
#: ~6-8 ms of a worker's CPU with its share of its wind: 64 are ~0.5 s of work, the most
#: a killed sweep loses per batch in flight, and hold a robustness-map wind's ~50 cases
#: (made once).  Each batch costs the cluster a round trip (on Dask ~2-3 ms of the
#: scheduler's CPU and ~3 ms of the client's, taken from the workers on a small machine),
#: so the first batches are this large; the last ones are small (:data:`BATCH_SHARE`)
BATCH_MAX = 64
#: guided batch sizes: a batch holds at most 1/BATCH_SHARE of one worker's share of the
#: cases still to hand out (guided self-scheduling, Polychronopoulos & Kuck, IEEE Trans.
#: Computers 36(12), 1987), so the batches shrink towards the end and the workers finish
#: within about one small batch of each other; 2 chosen: 400 cases on 2 Dask workers in
#: 23 batches (41 with 4, 100 with the earlier fixed 4-8), the last ones single cases,
#: measured as the scheduler's and the client's CPU per case (benchmarks/README.md)
BATCH_SHARE = 2


# ------------------------------------------------------------------------------------------
# The sweep description
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Case:
    """One case of a sweep.

    Parameters
    ----------
    id : str
        The case id: a hash of its resolved settings, the name of its result file.
    factors : dict of str to Any
        Its resolved settings, flat: scenario fields, wind settings and parameter
        overrides by name.
    scenario : Scenario
        The scenario that runs it.
    """

    id: str
    factors: dict[str, Any]
    scenario: Any  # wtcontrol.runs.scenario.Scenario

    def to_dict(self) -> dict[str, Any]:
        """The case as plain data, for a worker process or a result file.

        Returns
        -------
        dict of str to Any
            ``id``, ``factors`` and ``scenario`` (:meth:`Scenario.to_dict`).
        """
        return {"id": self.id, "factors": dict(self.factors),
                "scenario": self.scenario.to_dict()}


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep.

    Parameters
    ----------
    name : str
        The sweep's name (default output folder ``results/sweeps/<name>``).
    cases : tuple of Case
        The cases, in order.
    factor_names : tuple of str
        The names of the factors it varies.
    source : str, optional
        Where it was read from.
    description : str, optional
        The sweep file's description.
    meta : dict of str to Any, optional
        Free-form information a caller attaches to the sweep (kept by :meth:`subset`).
    """

    name: str
    cases: tuple[Case, ...]
    factor_names: tuple[str, ...]
    source: str = "<mapping>"
    description: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.cases)

    def subset(self, ids: Iterable[str]) -> SweepSpec:
        """The same sweep restricted to some cases.

        Parameters
        ----------
        ids : iterable of str
            The ids of the cases to keep.

        Returns
        -------
        SweepSpec
            The sweep with those cases, in sweep order.
        """
        keep = set(ids)
        return SweepSpec(self.name, tuple(c for c in self.cases if c.id in keep),
                         self.factor_names, self.source, self.description, dict(self.meta))


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and check a sweep TOML file (layout in the module docstring).

    Parameters
    ----------
    path : str or pathlib.Path
        The file; relative file names in it are resolved against its folder, and its name
        (without ``.toml``) is the sweep's name unless the file gives one.

    Returns
    -------
    SweepSpec
        The sweep.

    Raises
    ------
    ParameterError
        For a missing or malformed file, an unknown key or a value out of range; the
        message names the file.
    """
    p = Path(path)
    data = read_toml(p)
    data.setdefault("name", p.stem)
    return sweep_from_mapping(data, where=str(p), base_dir=p.parent)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _values(where: str, key: str, raw: Any) -> list[Any]:
    """A factor's list of values: a list, a scalar, or a range table {start, stop, step}."""
    if isinstance(raw, dict):
        unknown = sorted(set(raw) - {"start", "stop", "step"})
        if unknown or "stop" not in raw:
            raise ParameterError(f"{where}: [factors] {key}: a range is "
                                 "{start = a, stop = b, step = s} (start and step optional)"
                                 + (f"; unknown key(s) {unknown}" if unknown else ""))
        start, stop, step = raw.get("start", 0), raw["stop"], raw.get("step", 1)
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in (start, stop, step)):
            raise ParameterError(f"{where}: [factors] {key}: range bounds must be integers, "
                                 f"got {raw!r}")
        vals = list(range(start, stop, step)) if step else []
        if not vals:
            raise ParameterError(f"{where}: [factors] {key}: empty range {raw!r}")
        return vals
    vals = list(raw) if isinstance(raw, list) else [raw]
    if not vals:
        raise ParameterError(f"{where}: [factors] {key}: empty list")
    return vals


def _check_value(where: str, name: str, v: Any) -> Any:
    """Check and normalise one value of a scenario or wind factor ``name`` (or an alias)."""
    key = _ALIASES.get(name, name)

    def bad(allowed: str):
        return ParameterError(f"{where}: {name} = {v!r}: {allowed}")

    if key == "system":
        if v not in ("island", "turbine"):
            raise bad("allowed 'island', 'turbine'")
    elif key == "regulator":
        if v not in REGULATORS and not (isinstance(v, str) and ":" in v):
            raise bad(f"allowed {list(REGULATORS)} or 'module:factory' (a user's regulator)")
    elif key == "case":
        if not isinstance(v, str) or v.replace(" ", "") not in ("22%", "36%"):
            raise bad("allowed '22%' (Sec. 6.1) or '36%' (Sec. 6.5)")
        v = v.replace(" ", "")
    elif key == "beta0":
        if not _is_number(v) or not -10.0 <= v <= 45.0:
            raise bad("a pitch offset in [-10, 45] deg")
        v = float(v)
    elif key == "duration":
        if not _is_number(v) or not 0.0 < v <= 86400.0:
            raise bad("a duration in (0, 86400] s")
        v = float(v)
    elif key in ("pitch_regulated", "farm"):
        if not isinstance(v, bool):
            raise bad("true or false")
    elif key == "seed":
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise bad("a non-negative integer")
    elif key == "kind":
        if v not in ("normal", "extreme"):
            raise bad("allowed 'normal' (NTM), 'extreme' (ETM)")
    elif key == "v_mean":
        if not _is_number(v) or not 2.0 < v <= 30.0:
            raise bad("a mean wind speed in (2, 30] m/s")
        v = float(v)
    elif key == "i_ref":
        if not _is_number(v) or not 0.0 < v <= 0.5:
            raise bad("a turbulence intensity I_ref in (0, 0.5]")
        v = float(v)
    elif key == "ti":
        if not _is_number(v) or not 0.0 < v <= 0.5:
            raise bad("a turbulence intensity TI = sigma / V in (0, 0.5]")
        v = float(v)
    elif key in ("turb_class", "percentile", "method"):
        from ..models.wind import METHODS
        from ..models.wind.turbulence import NTM_OFFSET, TURBULENCE_CLASSES

        allowed = {"turb_class": sorted(TURBULENCE_CLASSES), "percentile": sorted(NTM_OFFSET),
                   "method": list(METHODS)}[key]
        if v not in allowed:
            raise bad(f"allowed {allowed}")
    elif key in ("v_ave", "c"):
        if not _is_number(v) or not 0.0 < v <= 60.0:
            raise bad("a positive speed in (0, 60] m/s")
        v = float(v)
    elif key == "spacing_m":
        if not _is_number(v) or not 10.0 <= v <= 10000.0:
            raise bad("a turbine spacing of the farm's layout in [10, 10000] m")
        v = float(v)
    elif key in ("model", "layout"):
        from ..models.wind.farm_scale import LAYOUTS, WIND_MODELS

        allowed = list(WIND_MODELS if key == "model" else LAYOUTS)
        if v not in allowed:
            raise bad(f"allowed {allowed}")
    elif key == "decay_scale":
        if not _is_number(v) or not 0.0 < v <= 10.0:
            raise bad("a scale of the coherence decay factors in (0, 10] (> 0: a factor "
                      "<= 0 makes the coherence grow with distance)")
        v = float(v)
    elif key == "lf_level":
        if not _is_number(v) or not 0.0 <= v <= 10.0:
            raise bad("a low-frequency level in [0, 10]")
        v = float(v)
    return v


def _param_range(name: str) -> tuple[float, float, str] | None:
    """(lo, hi, unit) of a prefixed parameter from its ParamSet, if one declares it."""
    from ..core.params import ParamSet

    classes = []
    stack = list(ParamSet.__subclasses__())
    while stack:
        cls = stack.pop()
        stack.extend(cls.__subclasses__())
        classes.append(cls)
    key = tuple(classes)  # a ParamSet defined since (a user's) makes the table anew
    if _RANGES[0] != key:
        table: dict[str, tuple[float, float, str]] = {}
        for cls in classes:
            pre = getattr(cls, "prefix", "")
            if pre:
                for f in fields(cls):
                    lo, hi = f.metadata.get("range", (-math.inf, math.inf))
                    table.setdefault(f"{pre}_{f.name}", (lo, hi, f.metadata.get("unit", "")))
        _RANGES[:] = [key, table]
    return _RANGES[1].get(name)


#: the classes :func:`_param_range` last found and its table of their parameters' ranges
_RANGES: list[Any] = [None, {}]


def _check_param(where: str, key: str, v: Any) -> float:
    if not _is_number(v):
        raise ParameterError(f"{where}: {key} = {v!r}: a parameter value must be a number")
    rng = _param_range(key)
    if rng is not None and not rng[0] <= v <= rng[1]:
        raise ParameterError(f"{where}: {key} = {v!r} {rng[2]} is out of range "
                             f"[{rng[0]}, {rng[1]}]")
    return float(v)


def _case_id(resolved: Mapping[str, Any]) -> str:
    text = _ID_JSON.encode(resolved)  # json.dumps(resolved, sort_keys=True, separators=...)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


#: the case ids' encoder, made once (json.dumps makes one per call with these options)
_ID_JSON = json.JSONEncoder(sort_keys=True, separators=(",", ":"))


class _GroupIds:
    """:func:`_case_id` of the cases of one factor group, the same ids, made faster.

    The id's text is the JSON object of a case's resolved settings with sorted keys and no
    spaces.  In one group every case has the same keys, and only the entries of the
    ``varying`` keys (the factors given more than one value, and what is derived from
    them) differ from case to case: the text of the others is encoded once, from the
    group's first case, and each varying entry's text (``"key":value``) once per key and
    value, rather than each case's ~35 settings anew.

    Parameters
    ----------
    varying : set of str
        The keys whose values may differ between the group's cases; every other key must
        have the same value in all of them.
    """

    def __init__(self, varying: set[str]) -> None:
        self._varying = varying
        self._keys: tuple | None = None
        self._parts: list[str] = []
        self._slots: list[tuple[int, str]] = []
        self._entries: dict[tuple, str] = {}

    def _template(self, keys: tuple, resolved: Mapping[str, Any]) -> None:
        parts: list[str] = []
        slots: list[tuple[int, str]] = []
        for k in sorted(keys):
            if k in self._varying:
                slots.append((len(parts), k))
                parts.append("")
            else:
                parts.append(_ID_JSON.encode({k: resolved[k]})[1:-1])
        self._keys, self._parts, self._slots = keys, parts, slots

    def __call__(self, resolved: Mapping[str, Any]) -> str:
        keys = tuple(resolved)
        if keys != self._keys:
            self._template(keys, resolved)
        parts = self._parts.copy()
        entries = self._entries
        for i, k in self._slots:
            v = resolved[k]
            t = type(v)
            # equal values of these exact types encode alike, but for the zeros (0.0 == -0.0)
            if t is str or t is int or t is bool or (t is float and v != 0.0):
                text = entries.get((k, t, v))
                if text is None:
                    text = entries[(k, t, v)] = _ID_JSON.encode({k: v})[1:-1]
            else:
                text = _ID_JSON.encode({k: v})[1:-1]
            parts[i] = text
        return hashlib.sha1(("{" + ",".join(parts) + "}").encode()).hexdigest()[:12]


def sweep_from_mapping(data: Mapping[str, Any], where: str = "<sweep>",
                       base_dir: Path | None = None) -> SweepSpec:
    """A :class:`SweepSpec` from a parsed TOML mapping or an equivalent dict built in code.

    Parameters
    ----------
    data : mapping of str to Any
        The sweep file's tables (layout in the module docstring); ``factors`` may be a
        dict or a list of dicts.
    where : str, optional
        Where the mapping comes from, for the error messages.
    base_dir : pathlib.Path, optional
        The folder relative file names are resolved against; None keeps them as given.

    Returns
    -------
    SweepSpec
        The sweep, its cases the product of the factors over the base settings.

    Raises
    ------
    ParameterError
        For an unknown key, a factor or value of the wrong type or out of range; the
        message names ``where``.
    """
    from .scenario import Scenario

    unknown = sorted(set(data) - _TOP_KEYS)
    if unknown:
        raise ParameterError(f"{where}: unknown key(s) {unknown}; allowed {sorted(_TOP_KEYS)}")
    name = data.get("name", "sweep")
    if not isinstance(name, str) or not name:
        raise ParameterError(f"{where}: name must be a non-empty string, got {name!r}")
    base = data.get("base", {})
    if not isinstance(base, dict):
        raise ParameterError(f"{where}: [base] must be a table")
    unknown = sorted(set(base) - _BASE_KEYS)
    if unknown:
        raise ParameterError(f"{where}: [base]: unknown key(s) {unknown}; allowed "
                             f"{sorted(_BASE_KEYS)}")
    fixed: dict[str, Any] = dict(_DEFAULTS)
    for k in SCENARIO_FACTORS:
        if k in base:
            fixed[k] = _check_value(f"{where} [base]", k, base[k])
    turbine = base.get("turbine")
    if turbine is not None:
        if not isinstance(turbine, str):
            raise ParameterError(f"{where} [base]: turbine must be a file name")
        tp = Path(turbine)
        turbine = str(tp if tp.is_absolute() or base_dir is None else base_dir / tp)
    wind_base = base.get("wind", {"kind": "normal", "seed": 0})
    if isinstance(wind_base, str):  # a reference series name or a CSV file: no wind factors
        wind_base = {"reference": wind_base}
    if not isinstance(wind_base, dict):
        raise ParameterError(f"{where}: [base.wind] must be a table or a reference name")
    unknown = sorted(set(wind_base) - _WIND_KEYS)
    if unknown:
        raise ParameterError(f"{where}: [base.wind]: unknown key(s) {unknown}; allowed "
                             f"{sorted(_WIND_KEYS)}")
    wind_fixed: dict[str, Any] = {}
    fixed_wind_ref = None
    if "reference" in wind_base or "file" in wind_base:
        if len(wind_base) != 1:
            raise ParameterError(f"{where}: [base.wind]: 'reference' / 'file' take no other "
                                 "keys")
        fixed_wind_ref = wind_base.get("reference") or wind_base["file"]
        if "file" in wind_base and base_dir is not None and not Path(fixed_wind_ref).is_absolute():
            fixed_wind_ref = str(base_dir / fixed_wind_ref)
    else:
        wind_fixed = {"kind": "normal", "seed": 0}
        for k, v in wind_base.items():
            if k == "band":
                if v is not False and not (isinstance(v, list) and len(v) == 2
                                           and all(_is_number(x) for x in v)):
                    raise ParameterError(f"{where} [base.wind]: band = {v!r}: false (no band) "
                                         "or [lo, hi] in m/s")
                wind_fixed["band"] = None if v is False else [float(x) for x in v]
            else:
                wind_fixed[k] = _check_value(f"{where} [base.wind]", k, v)
    params = base.get("params", {})
    if not isinstance(params, dict):
        raise ParameterError(f"{where}: [base.params] must be a table")
    params_fixed = {k: _check_param(f"{where} [base.params]", k, v) for k, v in params.items()}

    groups = data.get("factors", {})
    if isinstance(groups, dict):
        groups = [groups]
    if not isinstance(groups, list) or not all(isinstance(g, dict) for g in groups):
        raise ParameterError(f"{where}: [factors] must be a table or an array of tables")
    from ..models.wind.farm_scale import default_model

    cases: dict[str, Case] = {}
    names: list[str] = []
    systems: dict[tuple, Any] = {}
    for gi, group in enumerate(groups or [{}]):
        gwhere = f"{where} [factors]" + (f" #{gi + 1}" if len(groups) > 1 else "")
        keys = []
        lists = []
        for raw_key, raw in group.items():
            key = _ALIASES.get(raw_key, raw_key)
            if key in keys:
                raise ParameterError(f"{gwhere}: {raw_key} given twice (alias of {key})")
            vals = _values(gwhere, raw_key, raw)
            if key in SCENARIO_FACTORS or key in WIND_FACTORS:
                if key in WIND_FACTORS and fixed_wind_ref is not None:
                    raise ParameterError(f"{gwhere}: {raw_key}: a wind factor needs a "
                                         "synthetic wind, but [base.wind] names a fixed "
                                         f"series {fixed_wind_ref!r}")
                vals = [_check_value(gwhere, raw_key, v) for v in vals]
            elif key == "turbine" or key in ("wind", "params", "band"):
                raise ParameterError(f"{gwhere}: {raw_key} cannot be a factor")
            else:
                vals = [_check_param(gwhere, raw_key, v) for v in vals]
            keys.append(key)
            lists.append(vals)
            if key not in names:
                names.append(key)
        # a derived entry ("model") varies with the factors it is derived from
        case_id = _GroupIds({k for k, vals in zip(keys, lists, strict=True) if len(vals) > 1}
                            | {"model"})
        # the group's settings with every factor in place (a factor of several values at
        # its first, overwritten for each case: the keys keep the order they had), so that
        # a case sets only the factors that vary
        sc_g, wind_g, prm_g = dict(fixed), dict(wind_fixed), dict(params_fixed)
        varies = []
        for j, (k, vals) in enumerate(zip(keys, lists, strict=True)):
            into = sc_g if k in SCENARIO_FACTORS else wind_g if k in WIND_FACTORS else prm_g
            into[k] = vals[0] if vals else None
            if len(vals) > 1:
                varies.append((j, k, into is sc_g, into is wind_g))
        checked: set[tuple] = set()
        for combo in product(*lists):
            sc_kw = dict(sc_g)
            wind = dict(wind_g)
            prm = dict(prm_g)
            for j, k, is_sc, is_wind in varies:
                (sc_kw if is_sc else wind if is_wind else prm)[k] = combo[j]
            if fixed_wind_ref is None:
                # the wind model resolved into the case (its id): a changed default is a
                # new case, not the old case's result
                wind.setdefault("model", default_model(wind.get("method")))
                if wind["kind"] == "normal" and ("v_ave" in wind or "c" in wind):
                    raise ParameterError(f"{gwhere}: v_ave and c belong to the extreme (ETM) "
                                         "wind, not kind = 'normal'")
            resolved = {**sc_kw, **({"wind": fixed_wind_ref} if fixed_wind_ref else wind),
                        **({"turbine": turbine} if turbine else {}), **prm}
            cid = case_id(resolved)
            if cid in cases:
                continue
            sys_key = (sc_kw["system"], sc_kw["regulator"], sc_kw["case"], turbine)
            if sys_key not in checked:  # the group's parameter keys, once for each system
                if sys_key not in systems:
                    systems[sys_key] = _system_params(sc_kw, turbine)
                known = systems[sys_key]
                missing = sorted(k for k in prm if k not in known)
                if missing:
                    raise ParameterError(
                        f"{gwhere}: {', '.join(missing)}: not a parameter of the "
                        f"{sc_kw['system']} with regulator {sc_kw['regulator']!r} (case "
                        f"{sc_kw['case']}); sweep such gains in a [[factors]] group of "
                        "their own")
                checked.add(sys_key)
            try:
                sc = Scenario(name=cid, wind=fixed_wind_ref if fixed_wind_ref else wind,
                              params=prm, turbine=turbine, **sc_kw)
            except ParameterError as exc:
                raise ParameterError(f"{gwhere}: {exc}") from None
            cases[cid] = Case(cid, resolved, sc)
    return SweepSpec(name=name, cases=tuple(cases.values()), factor_names=tuple(names),
                     source=where, description=str(data.get("description", "")))


def _system_params(sc_kw: Mapping[str, Any], turbine: str | None) -> set[str]:
    from .scenario import Scenario, build_system

    asm, _ = build_system(Scenario(system=sc_kw["system"], regulator=sc_kw["regulator"],
                                   case=sc_kw["case"], turbine=turbine, duration=1.0))
    return set(asm.params)


# ------------------------------------------------------------------------------------------
# One case
# ------------------------------------------------------------------------------------------
def run_case(case: Mapping[str, Any], assemblies: dict | None = None) -> dict[str, Any]:
    """Run one case and return its result record.

    Never raises: a wind series that leaves its band gives status ``"wind rejected"``, any
    other exception status ``"error"`` with the traceback (such a case runs again on
    resume).

    Parameters
    ----------
    case : mapping of str to Any
        The case as :meth:`Case.to_dict` gives it.
    assemblies : dict, optional
        The systems built for earlier cases of the same batch (:func:`run_cases`), reused
        and filled.

    Returns
    -------
    dict of str to Any
        ``case_id``, ``factors``, ``scenario``, ``status``, ``message`` (when not ok),
        ``events``, ``metrics``, the wind statistics (``wind``), ``t_end_s``, ``wall_s``
        and ``cpu_s`` [s], ``host``, ``pid`` and ``provenance``.
    """
    from dataclasses import replace

    from ..models.wind import WindBandError
    from ..runtime.workers import in_worker
    from . import scenario as _scenario
    from .scenario import Scenario, wind_for

    in_worker()  # one BLAS thread per worker (also for the libraries the case loads)
    t0 = time.perf_counter()
    c0 = time.process_time()
    sc = Scenario(**{**case["scenario"],
                     "load_steps": tuple(tuple(s) for s in case["scenario"]["load_steps"])})
    out: dict[str, Any] = {"case_id": case["id"], "factors": dict(case["factors"]),
                           "scenario": case["scenario"], "host": platform.node(),
                           "pid": os.getpid()}
    try:
        wind = _case_wind(sc, wind_for)
    except WindBandError as exc:
        out.update(status="wind rejected", message=str(exc), events=[], metrics={},
                   wind={}, wall_s=time.perf_counter() - t0, provenance=provenance())
        return out
    except Exception:  # noqa: BLE001 - recorded, re-run on resume
        out.update(status=ERROR, message=traceback.format_exc(), events=[], metrics={},
                   wind={}, wall_s=time.perf_counter() - t0, provenance=provenance())
        return out
    try:
        kw = {} if assemblies is None else {"assemblies": _fresh(assemblies, sc.turbine)}
        r = _scenario.run_scenario(replace(sc, wind=wind), **kw)
    except Exception:  # noqa: BLE001
        out.update(status=ERROR, message=traceback.format_exc(), events=[], metrics={},
                   wind={}, wall_s=time.perf_counter() - t0, provenance=provenance())
        return out
    out.update(status=r["status"], events=r["events"], t_end_s=r["t_end_s"],
               metrics=r["metrics"],
               wind=_wind_stats(wind),
               wall_s=time.perf_counter() - t0, cpu_s=time.process_time() - c0,
               provenance=provenance())
    if r["status"] != "ok" and r["events"]:
        ev = r["events"][-1]
        out["message"] = f"{r['status']} at t = {ev['t']:.2f} s: {ev['message']}"
    return out


#: the systems built by this process's cases, by system, regulator, island case and turbine
#: file (:func:`wtcontrol.runs.scenario.build_system`): an Assembly holds no run's state, so
#: a worker builds each system once for all its batches, not once a batch
_ASSEMBLIES: dict = {}
#: the synthetic wind series of this process's latest cases, by the case's wind settings
#: (:func:`_case_wind`): the cases of one design point and seed share their wind
_WINDS: dict[str, Any] = {}
#: how many wind series a process keeps (a 600-s series is ~5 kB; the cases of one wind
#: come together, :func:`_batches`)
WIND_CACHE_SIZE = 32


#: the statistics of this process's latest wind series (:func:`_wind_stats`), by the
#: series' id, each with its series (so that the id stays its own while it is kept)
_WIND_STATS: dict[int, tuple[Any, dict[str, Any]]] = {}


def _wind_stats(wind) -> dict[str, Any]:
    """A case record's ``wind``: the series' name, mean, standard deviation, minimum and
    maximum [m/s] -- computed once per read-only series (the cases of one wind share it,
    :func:`_case_wind`), a new dict for each record."""
    hit = _WIND_STATS.get(id(wind))
    if hit is not None and hit[0] is wind:
        return dict(hit[1])
    stats = {"name": wind.name, "mean_ms": wind.mean, "std_ms": wind.std,
             "min_ms": float(wind.v.min()), "max_ms": float(wind.v.max())}
    ft, fv = getattr(wind.t, "flags", None), getattr(wind.v, "flags", None)
    frozen = getattr(getattr(type(wind), "__dataclass_params__", None), "frozen", False)
    if frozen and ft is not None and fv is not None and not (ft.writeable or fv.writeable):
        # a WindSeries: a frozen object with read-only samples
        if len(_WIND_STATS) >= WIND_CACHE_SIZE:
            _WIND_STATS.pop(next(iter(_WIND_STATS)))
        _WIND_STATS[id(wind)] = (wind, stats)
    return dict(stats)


_TURBINE_STAMPS: dict[str, Any] = {}


def _stamp(path: str | None) -> Any:
    """A turbine file's modification time and size (None without a file)."""
    if not path:
        return None
    try:
        st = os.stat(path)
    except OSError:
        return None
    return [st.st_mtime_ns, st.st_size]


def _fresh(assemblies: dict, turbine: str | None) -> dict:
    """``assemblies`` without the systems built from an older version of the turbine file
    ``turbine`` (a file edited between two sweeps of one process)."""
    if turbine:
        stamp = _stamp(turbine)
        if _TURBINE_STAMPS.get(turbine) != stamp:
            for k in [k for k in assemblies if k[3] == turbine]:
                del assemblies[k]
            _TURBINE_STAMPS[turbine] = stamp
    return assemblies


def _wind_key(sc_dict: Mapping[str, Any]) -> str | None:
    """The settings a case's wind depends on (:func:`wtcontrol.runs.scenario.wind_for`:
    the wind, system, duration and turbine file, with the file's stamp) as a string; None
    for a wind read from a file (the file may change) or given as a series object."""
    w = sc_dict.get("wind")
    if isinstance(w, dict):
        if "file" in w:
            return None
    elif not isinstance(w, str) or w.endswith(".csv") or "/" in w:
        return None  # a file, or a series given as an object: not kept
    tb = sc_dict.get("turbine")
    return json.dumps([sc_dict.get("system"), w, sc_dict.get("duration"), tb, _stamp(tb)],
                      sort_keys=True, default=str)


def _case_wind(sc, make):
    """``make(sc)`` (the scenario's wind series), kept for the next cases of this process
    that ask for the same wind (:data:`WIND_CACHE_SIZE` series; a series is read-only).  A
    wind that raises (a seed out of its band) is made again each time."""
    key = _wind_key({"system": sc.system, "wind": sc.wind, "duration": sc.duration,
                     "turbine": sc.turbine})
    if key is None:
        return make(sc)
    hit = _WINDS.get(key)
    if hit is None:
        hit = make(sc)
        if len(_WINDS) >= WIND_CACHE_SIZE:
            _WINDS.pop(next(iter(_WINDS)))
        _WINDS[key] = hit
    return hit


def run_cases(batch: list[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Run a batch of cases in this process, in order.

    The cases share the process's assemblies (each system is built once per process) and
    its latest wind series (the cases of one wind make it once).

    Parameters
    ----------
    batch : list of mapping of str to Any
        The cases as :meth:`Case.to_dict` gives them.

    Returns
    -------
    list of dict of str to Any
        One record per case, as :func:`run_case`.
    """
    return [run_case(c, _ASSEMBLIES) for c in batch]


#: what a worker leaves out of the records it hands back to the client
#: (:func:`_run_batch`): the client holds each case's factors and scenario itself
_CLIENT_HAS = ("factors", "scenario")


def _warm(batch: list[Mapping[str, Any]]) -> int:
    """:func:`run_cases` for its side effects only (the systems built, their kernels
    loaded or compiled, in this process); the number of cases."""
    return len(run_cases(batch))


def warm_workers(spec: SweepSpec, pool, workers: int) -> list:
    """Start ``pool``'s workers on one case of each of ``spec``'s systems, before a sweep.

    Each worker builds every system and loads (on a cold cache, compiles) its kernels while
    the caller prepares the sweep itself (a large sweep's cases take seconds to build), so
    that its first batches find them ready.  Every other worker takes the systems in reverse
    order: on a cold cache the workers compile different systems first (one process
    compiles a generated module while the others wait for it,
    :mod:`wtcontrol.runtime.precompile`).  The records are not kept.

    Parameters
    ----------
    spec : SweepSpec
        A sweep with the systems to come (a short one: one case of each system is taken).
    pool : concurrent.futures.Executor
        The workers (:func:`wtcontrol.runtime.workers.shared_view`).
    workers : int
        How many workers the pool has.

    Returns
    -------
    list of concurrent.futures.Future
        One task per worker (each returns the number of cases it ran).
    """
    first: dict[tuple, Case] = {}
    for c in spec.cases:
        first.setdefault(_system_key(c), c)
    batch = [c.to_dict() for c in first.values()]
    return [pool.submit(_warm, batch if k % 2 == 0 else batch[::-1]) for k in range(workers)]


def _run_batch(batch: list[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """:func:`run_cases` in a worker, each record handed back without its ``factors`` and
    ``scenario`` (the client has them: its :class:`Case`), so that half the record is not
    pickled, sent and unpickled for nothing."""
    return [{k: v for k, v in r.items() if k not in _CLIENT_HAS} for r in run_cases(batch)]


def _with_factors(cases: list, recs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """A batch's records from :func:`_run_batch` with each case's ``factors`` put back
    (the case of each record by its id; the record as the worker made it otherwise)."""
    by_id = {c.id: c for c in cases if isinstance(c, Case)}
    out = []
    for r in recs:
        c = by_id.get(r.get("case_id"))
        out.append(r if c is None or "factors" in r else {"case_id": r["case_id"],
                                                          "factors": c.factors, **r})
    return out


def _as_job(job: Case | Mapping[str, Any]) -> Mapping[str, Any]:
    """A case as :func:`run_case` takes it (a :class:`Case`'s :meth:`Case.to_dict`)."""
    return job.to_dict() if isinstance(job, Case) else job


def _scenario_fields(job: Case | Mapping[str, Any]) -> Mapping[str, Any]:
    if isinstance(job, Case):
        sc = job.scenario
        return {"system": sc.system, "regulator": sc.regulator, "case": sc.case,
                "turbine": sc.turbine, "wind": sc.wind, "duration": sc.duration}
    return job["scenario"]


def _system_key(job: Case | Mapping[str, Any]) -> tuple:
    sc = _scenario_fields(job)
    return (sc["system"], str(sc["regulator"]), sc["case"], str(sc.get("turbine")))


def _group_key(job: Case | Mapping[str, Any]) -> str:
    """The settings of a case's wind as a string (cheaper than :func:`_wind_key`: only
    for grouping the cases of one wind)."""
    sc = _scenario_fields(job)
    w = sc.get("wind")
    w = repr(sorted(w.items())) if isinstance(w, dict) else repr(w)
    return f"{sc.get('system')}|{sc.get('duration')!r}|{sc.get('turbine')}|{w}"


def _batches(jobs: list, slots: int, size: int | None = None) -> list[list]:
    """The jobs in batches for ``slots`` parallel workers.

    The cases of one wind together (a batch makes its wind once, :func:`_case_wind`), by
    system within it; a batch holds whole winds while they fit, and splits a wind only
    when that wind alone is larger than the batch.  Sizes: ``size`` each if given, else
    guided -- at most :data:`BATCH_MAX`, and at most 1/:data:`BATCH_SHARE` of a worker's
    share of the cases not yet in a batch -- so that the first batches are large (few
    round trips) and the last ones small (the workers finish together).  Every other batch
    runs its cases in reverse order (its systems backwards): on a cold cache the workers'
    first batches then compile different systems first."""
    slots = max(1, slots)
    group: dict[str, int] = {}  # the winds in the order of their first case
    keys = [(group.setdefault(_group_key(j), len(group)), _system_key(j)) for j in jobs]
    order = sorted(range(len(jobs)), key=lambda i: (keys[i], i))
    winds: list[list] = []
    for i in order:
        if not winds or keys[i][0] != keys[winds[-1][-1]][0]:
            winds.append([])
        winds[-1].append(i)
    out: list[list] = []
    left = len(jobs)

    def cap() -> int:
        if size is not None:
            return max(1, size)
        return max(1, min(BATCH_MAX, math.ceil(left / (BATCH_SHARE * slots))))

    batch: list = []
    limit = cap()
    for w in winds:
        if batch and len(batch) + len(w) > limit:  # this wind does not fit: next batch
            out.append(batch)
            left -= len(batch)
            batch, limit = [], cap()
        while len(w) > limit - len(batch):  # a wind larger than a batch: split
            take = limit - len(batch)
            batch += [jobs[i] for i in w[:take]]
            w = w[take:]
            out.append(batch)
            left -= len(batch)
            batch, limit = [], cap()
        batch += [jobs[i] for i in w]
    if batch:
        out.append(batch)
    # every other batch in reverse (its winds, and the systems within each, backwards): the
    # first batches go to different workers, so that on a cold kernel cache two workers
    # start by compiling different systems (each loads the other's from numba's disk cache
    # when it gets there) instead of the same ones side by side
    return [b[::-1] if n % 2 else b for n, b in enumerate(out)]


# ------------------------------------------------------------------------------------------
# Running
# ------------------------------------------------------------------------------------------
def _case_path(out_dir: Path, cid: str) -> Path:
    """The file of one case's record (the layout of sweeps before the batch files; still
    read)."""
    return out_dir / "cases" / f"{cid}.json"


def _batch_path(out_dir: Path, ids: list[str]) -> Path:
    """The file of a batch's records: named by a hash of its case ids."""
    h = hashlib.sha1(",".join(ids).encode()).hexdigest()[:12]
    return out_dir / "cases" / f"batch-{h}.json"


def _write_batch(out_dir: Path, recs: list[dict[str, Any]],
                 keep: dict[str, dict[str, Any]] | None = None) -> Path:
    """A batch's records in one file, written atomically (each record with its
    provenance, as a single-case file had it; without the ``scenario``, which the case's
    factors determine: :func:`sweep_from_mapping`).

    Each record is encoded as it is when it is plain JSON already (the standard library's
    compiled encoder), else through :func:`wtcontrol.runtime.files.to_jsonable` (numpy
    values, infinities, NaN); the file is the one ``write_json_atomic(..., indent=None)``
    writes of those records.  ``keep``, if given, receives each record as the file holds it
    (what :func:`_read_records` would read back), by case id, so that the table after the
    sweep need not read the files again."""
    from ..runtime.files import to_jsonable, write_text_atomic

    prov = None
    parts = []
    ids = []
    for r in recs:
        if "scenario" in r or "provenance" not in r:
            r = {k: v for k, v in r.items() if k != "scenario"}
            if "provenance" not in r:
                r["provenance"] = prov = prov or provenance()
        # the flat dicts of floats with their NaN and infinities replaced first (a run's
        # NaN energy_yield: nearly every record), which changes nothing in a record
        # without them, so that the encoder runs once, not once to fail and once again
        try:
            r2 = _finite_floats(r)
            text = json.dumps(r2, allow_nan=False)
            r = r2
        except (TypeError, ValueError):  # numpy values, inf / nan: the project's encoder
            r = to_jsonable(r)
            text = json.dumps(r, allow_nan=False)
        parts.append(text)
        ids.append(r["case_id"])
        if keep is not None:
            keep[r["case_id"]] = r
    head = json.dumps(to_jsonable(prov or provenance()), allow_nan=False)
    return write_text_atomic(_batch_path(out_dir, ids),
                             '{"records": [' + ", ".join(parts) + '], "provenance": '
                             + head + "}\n")


def _finite_floats(rec: dict[str, Any]) -> dict[str, Any]:
    """``rec`` with each of its values that is a flat dict of floats by name (the metrics,
    the wind's statistics) as :func:`wtcontrol.runtime.files.to_jsonable` gives it
    (NaN ``None``, an infinity ``"inf"`` / ``"-inf"``), without walking the rest."""
    out = {}
    for k, v in rec.items():
        if type(v) is dict and all(type(n) is str and type(x) is float for n, x in v.items()):
            v = {n: x if math.isfinite(x) else None if x != x else "inf" if x > 0 else "-inf"
                 for n, x in v.items()}
        out[k] = v
    return out


def _read_records(out_dir: Path) -> dict[str, dict[str, Any]]:
    """Every case record in ``<out_dir>/cases``, by case id: the batch files
    (``batch-<hash>.json``, ``{"records": [...]}``) and single-case files
    (``<case-id>.json``).  A case recorded in several files (run again after it raised, or
    recomputed as stale) takes the record of the newest file; an unreadable file is
    skipped (its cases are run again)."""
    folder = Path(out_dir) / "cases"
    try:
        entries = [(e.stat().st_mtime_ns, e.name, Path(e.path)) for e in os.scandir(folder)
                   if e.name.endswith(".json") and not e.name.startswith(".")]
    except OSError:
        return {}
    recs: dict[str, dict[str, Any]] = {}
    for _, _, path in sorted(entries):
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        rows = data.get("records") if isinstance(data, dict) else None
        for rec in rows if isinstance(rows, list) else [data]:
            if isinstance(rec, dict) and isinstance(rec.get("case_id"), str):
                recs[rec["case_id"]] = rec
    return recs


def _record_state(rec: Mapping[str, Any] | None, fingerprint: str) -> str:
    """``"todo"`` (no record, or a case that raised), ``"done"``, or ``"stale"`` (finished,
    but by wtcontrol code with another source fingerprint)."""
    if not isinstance(rec, dict) or rec.get("status") in (None, ERROR):
        return "todo"
    made_by = (rec.get("provenance") or {}).get("fingerprint")
    return "done" if made_by == fingerprint else "stale"


def _as_spec(spec: SweepSpec | str | Path | Mapping[str, Any]) -> SweepSpec:
    if isinstance(spec, SweepSpec):
        return spec
    if isinstance(spec, (str, Path)):
        return load_sweep(spec)
    return sweep_from_mapping(spec)


def run_sweep(spec: SweepSpec | str | Path | Mapping[str, Any], out_dir: str | Path,
              scheduler: Any = None, workers: int | None = None, progress: bool = True,
              on_result: Callable[[dict[str, Any]], None] | None = None,
              keep_stale: bool = False, csv: bool = True):
    """Run every unfinished case of ``spec`` and return the tidy table of all its cases.

    Parameters
    ----------
    spec : SweepSpec, str, pathlib.Path or mapping
        The sweep, the path of a sweep TOML file, or an equivalent mapping.
    out_dir : str or pathlib.Path
        The folder for ``cases/<case-id>.json``, ``results.parquet``, ``results.csv`` and
        ``sweep.json``.
    scheduler : str or distributed.Client, optional
        None runs local processes; a Dask scheduler address ``"tcp://host:port"`` or a
        ``distributed.Client`` runs on that cluster.
    workers : int, optional
        Local worker processes (default: all cores); ignored with a scheduler.
    progress : bool, optional
        Show a progress bar (tqdm).
    on_result : callable, optional
        Called with each new result record after its file is written (a progress hook;
        an exception raised there stops the sweep, as a kill would).  The record is
        :func:`run_case`'s; from worker processes without its ``scenario`` (the case's:
        ``spec.cases``).
    keep_stale : bool, optional
        Keep finished cases computed by wtcontrol code with another source fingerprint
        (default: recompute them; their count is reported).
    csv : bool, optional
        Write ``results.csv`` (default); False leaves it to the caller
        (:func:`write_table_csv`), which ``wtcontrol robustness`` writes while it
        analyses the table.

    Returns
    -------
    pandas.DataFrame
        One row per case (index ``case_id``): the resolved factors with their units
        (``beta0_deg``, ``duration_s``, ...), ``status`` and ``message``, the metrics
        (``energy_MWh``, ``energy_yield``, ``nadir_Hz``, ``f_std_Hz``, ...) and the wind
        statistics (see :func:`results_table`).
        ``attrs``: ``ran`` (cases run now), ``skipped`` (finished before), ``stale``
        (finished by other code: recomputed, or kept with ``keep_stale``), ``errors``.
    """
    import sys

    from tqdm import tqdm

    from ..runtime.cache import fingerprint
    from ..runtime.files import write_json_atomic

    spec = _as_spec(spec)
    out = Path(out_dir)
    (out / "cases").mkdir(parents=True, exist_ok=True)
    fp = fingerprint()
    done = _read_records(out)
    state = {c.id: _record_state(done.get(c.id), fp) for c in spec.cases}
    stale = sum(1 for v in state.values() if v == "stale")
    redo = ("todo",) if keep_stale else ("todo", "stale")
    pending = [c for c in spec.cases if state[c.id] in redo]
    skipped = len(spec.cases) - len(pending)
    if stale:
        what = "kept (--keep-stale)" if keep_stale else "recomputed"
        print(f"{spec.name}: {stale} finished case(s) were computed by other wtcontrol code "
              f"(source fingerprint differs from {fp}); {what}", file=sys.stderr)
    t0 = time.perf_counter()
    bar = tqdm(total=len(spec.cases), initial=skipped, desc=spec.name, unit="case",
               disable=not progress, smoothing=0.05)
    errors: list[str] = []
    ran = 0

    def record(recs: list[dict[str, Any]]) -> None:
        """A batch's records: one file, written atomically, then the hooks; each record
        kept as the file holds it, for the table (:func:`results_table`'s ``_records``)."""
        nonlocal ran
        _write_batch(out, recs, keep=done)
        ran += len(recs)
        bar.update(len(recs))
        for rec in recs:
            if rec["status"] == ERROR:
                errors.append(rec["case_id"])
            if on_result is not None:
                on_result(rec)

    jobs = pending  # each case turned into its dict as its batch is sent (_feed)
    try:
        if not jobs:
            pass
        elif scheduler is not None:
            _run_dask(jobs, scheduler, record, errors)
        else:
            _run_local(jobs, workers, record)
    finally:
        bar.close()
    # the records read above and those written since: the folder's (not read again)
    frame = results_table(spec, out, _records=done, csv=csv)
    done.clear()
    wall = time.perf_counter() - t0
    write_json_atomic(out / "sweep.json", {
        "name": spec.name, "source": spec.source, "description": spec.description,
        "factors": list(spec.factor_names), "cases": len(spec.cases), "ran": ran,
        "skipped": skipped, "stale": stale, "kept_stale": keep_stale, "errors": errors,
        "wall_s": wall,
        "where": str(scheduler) if scheduler is not None else f"local, "
                 f"{workers or os.cpu_count() or 1} processes",
        "status_counts": frame["status"].value_counts().to_dict() if len(frame) else {},
        "provenance": provenance(), "table": ["results.parquet", "results.csv"]})
    frame.attrs.update({"ran": ran, "skipped": skipped, "stale": stale, "errors": errors,
                        "wall_s": wall,
                        "out_dir": str(out)})
    return frame


#: batches in flight per worker slot: enough that no worker waits for the next, few
#: enough that the client holds little (a full map is ~28 000 batches) and turns the cases
#: into their dicts while the workers compute (not all of them before the first is sent)
IN_FLIGHT = 4


def _feed(batches: Iterable[list], slots: int, submit: Callable[[list], Any]):
    """Submit the first batches (:data:`IN_FLIGHT` per slot) and return a function that
    submits the next one (None when there is none left).  ``submit`` is given the batch's
    cases as they are (it turns them into their dicts, :func:`_jobs`)."""
    it = iter(batches)

    def more():
        b = next(it, None)
        return None if b is None else submit(b)

    first = [f for f in (more() for _ in range(IN_FLIGHT * max(1, slots))) if f is not None]
    return first, more


def _jobs(batch: list) -> list[Mapping[str, Any]]:
    """A batch's cases as :func:`run_case` takes them."""
    return [_as_job(c) for c in batch]


def _run_local(jobs: list, workers: int | None, record) -> None:
    """Local worker processes (:func:`wtcontrol.runtime.workers.process_pool`), each given
    batches of cases (:func:`_run_batch`), a few in flight per worker (:func:`_feed`); one
    process runs the cases itself, recording each as it finishes."""
    from concurrent.futures import FIRST_COMPLETED, wait

    from ..runtime.workers import process_pool, running

    workers = max(1, workers or os.cpu_count() or 1)
    if workers == 1 or len(jobs) == 1:
        for batch in _batches(jobs, 1):
            record([run_case(_as_job(j), _ASSEMBLIES) for j in batch])
        return
    # on an error or interrupt the batches in flight are lost anyway: running() stops them
    with running(process_pool(min(workers, len(jobs)))) as pool:
        cases: dict = {}

        def submit(batch):
            fut = pool.submit(_run_batch, _jobs(batch))
            cases[fut] = batch
            return fut

        pending, more = _feed(_batches(jobs, workers), workers, submit)
        pending = set(pending)
        _import_table_libraries()  # while the workers start
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                pending.discard(fut)
                nxt = more()  # the next batch first: the worker is fed before the writing
                if nxt is not None:
                    pending.add(nxt)
                record(_with_factors(cases.pop(fut), fut.result()))


def _import_table_libraries() -> None:
    """Import what :func:`results_table` needs (pandas, and pyarrow for the Parquet file:
    ~0.6 s) while the workers compute, rather than after the last case, when the workers
    are done and the table is all that is left to wait for."""
    import pandas  # noqa: F401
    import pyarrow.parquet  # noqa: F401


def _run_dask(jobs: list, scheduler: Any, record, errors: list[str]) -> None:
    """The same cases on a Dask distributed cluster, a few batches in flight per worker
    thread (:func:`_feed`); the client writes the results."""
    from distributed import Client, as_completed

    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else scheduler
    ids: dict = {}

    def submit(batch):
        fut = client.submit(_run_batch, _jobs(batch), pure=False)
        ids[fut] = batch
        return fut

    try:
        slots = sum(client.nthreads().values()) or 1
        first, more = _feed(_batches(jobs, slots), slots, submit)
        _import_table_libraries()
        try:
            queue = as_completed(first)
            for fut in queue:
                nxt = more()
                if nxt is not None:
                    queue.add(nxt)
                try:
                    recs = fut.result()
                except Exception:  # noqa: BLE001 - a lost worker: its cases stay pending
                    errors.extend(c.id if isinstance(c, Case) else c["id"]
                                  for c in ids.pop(fut))
                    continue
                record(_with_factors(ids.pop(fut), recs))
        except BaseException:
            client.cancel(list(ids))
            raise
    finally:
        if own:
            client.close()


# ------------------------------------------------------------------------------------------
# The table
# ------------------------------------------------------------------------------------------
#: units of the scenario and wind factors (parameters take theirs from their ParamSet)
FACTOR_UNITS = {"beta0": "deg", "duration": "s", "v_mean": "m/s", "v_ave": "m/s",
                "c": "m/s"}
#: the energy reference of a case: MPPT at the thesis's 0° on the same wind, island case
#: and duration, with no parameter override (Sec. 6.3)
ENERGY_REFERENCE = {"regulator": "mppt", "beta0": -1.0, "pitch_regulated": True}


def _unit_suffix(unit: str) -> str:
    """A column-name suffix for a unit, in the style of the metrics (``_Hz``, ``_MW``,
    ``_ms`` for m/s, ``_pu_per_s``); empty for a dimensionless quantity."""
    u = unit.strip()
    if u in ("", "-", "1"):
        return ""
    u = u.replace("m/s", "ms").replace("°", "deg").replace("/", "_per_")
    return "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in u).strip("_")


def factor_column(name: str) -> str:
    """The table column of a factor: its name with its unit.

    Parameters
    ----------
    name : str
        A factor: a scenario field, a wind setting or a parameter key.

    Returns
    -------
    str
        E.g. ``beta0_deg``, ``duration_s``, ``v_mean_ms``, ``reg_k_fs_pu_per_pu``; names
        without a unit (seed, kind, regulator, case, a dimensionless ``ti``) stay as they
        are.
    """
    if name in FACTOR_UNITS:
        unit = FACTOR_UNITS[name]
    elif name in SCENARIO_FACTORS or name in WIND_FACTORS or name in ("wind", "turbine",
                                                                      "band"):
        unit = ""
    else:
        rng = _param_range(name)
        unit = rng[2] if rng is not None else ""
    suffix = _unit_suffix(unit)
    return f"{name}_{suffix}" if suffix else name


#: the factors a case shares with its energy reference (the rest are the regulator's)
_REFERENCE_KEEP = frozenset(SCENARIO_FACTORS) | frozenset(WIND_FACTORS) | {"wind", "turbine",
                                                                          "band"}


def _reference_id(case: Case, memo: dict | None = None) -> str:
    """The case id of ``case``'s energy reference (:data:`ENERGY_REFERENCE`).

    ``memo``: the ids found so far, by the reference's settings (a table's cases share a
    few references: those of the map's 228 000 cases, one per wind and island)."""
    ref = {k: v for k, v in case.factors.items() if k in _REFERENCE_KEEP}
    ref.update(ENERGY_REFERENCE)
    if memo is None:
        return _case_id(ref)
    # the settings as a key: each value with its type (1, 1.0 and True are equal keys
    # but not the same JSON), a dict or list by its repr (equal reprs, equal values;
    # equal values in another order only miss the memo)
    key = tuple((k, type(v), repr(v) if isinstance(v, (dict, list)) else v)
                for k, v in ref.items())
    cid = memo.get(key)
    if cid is None:
        cid = memo[key] = _case_id(ref)
    return cid


def _message(rec: Mapping[str, Any]) -> str:
    """One line on a case's status: empty for "ok"; the reason for a rejected wind; the
    event (kind, time, message) for a model failure; the exception for a case that
    raised."""
    status = rec["status"]
    if status == "ok":
        return ""
    msg = str(rec.get("message") or "")
    if status == ERROR:
        lines = [ln for ln in msg.strip().splitlines() if ln.strip()]
        msg = lines[-1].strip() if lines else msg
    elif not msg and rec.get("events"):
        ev = rec["events"][-1]
        msg = f"at t = {ev['t']:.2f} s: {ev['message']}"
    return f"{status}: {msg}" if msg else status


def _row(case: Case, rec: Mapping[str, Any] | None,
         columns: Callable[[tuple], list[str]] | None = None) -> dict[str, Any]:
    """A case's table row; ``columns`` gives the columns of a tuple of factor names (the
    cases of a sweep share a few such tuples), default :func:`factor_column` of each."""
    row: dict[str, Any] = {"case_id": case.id}
    names = tuple(case.factors)
    cols = columns(names) if columns is not None else [factor_column(k) for k in names]
    for (k, v), col in zip(case.factors.items(), cols, strict=True):
        if k == "wind" and isinstance(v, dict):
            continue
        row[col] = v if not isinstance(v, (list, dict)) else json.dumps(v)
    if rec is None:
        row["status"] = "pending"
        row["message"] = "pending: not run yet"
        return row
    row["status"] = rec["status"]
    row["message"] = _message(rec)
    for k, v in (rec.get("metrics") or {}).items():
        row[k] = json_number(v) if v is None or v in ("inf", "-inf") else v
    for k, v in (rec.get("wind") or {}).items():
        if k != "name":
            row[f"wind_{k}"] = v
    row["t_end_s"] = rec.get("t_end_s", math.nan)
    row["wall_s"] = rec.get("wall_s", math.nan)
    return row


def results_table(spec: SweepSpec | str | Path | Mapping[str, Any], out_dir: str | Path,
                  _records: dict[str, dict[str, Any]] | None = None, csv: bool = True):
    """The tidy table of a sweep's cases from the result files.

    Written atomically to ``results.parquet`` and ``results.csv`` in ``out_dir``.

    Parameters
    ----------
    spec : SweepSpec, str, pathlib.Path or mapping
        The sweep, the path of a sweep TOML file, or an equivalent mapping.
    out_dir : str or pathlib.Path
        The sweep's output folder (``cases/<case-id>.json``).
    _records : dict, optional
        The folder's records by case id, when the caller has just read them (internal:
        :func:`run_sweep` after a sweep that ran nothing).
    csv : bool, optional
        Write ``results.csv`` too (default); False leaves it to the caller
        (:func:`write_table_csv`).

    Returns
    -------
    pandas.DataFrame
        One row per case (index ``case_id``; a case without a result file has status
        ``"pending"``).  Columns: the factors with their units (:func:`factor_column`:
        ``beta0_deg``, ``duration_s``, ...), ``status`` and ``message`` (why a case is not
        "ok": "wind rejected: <reason>", "frequency collapse: at t = ... s: ...", the
        exception of a case that raised), the metrics (units in their names), the wind
        statistics, ``t_end_s``, ``wall_s``.  ``energy_yield`` is the case's energy over
        that of its reference -- MPPT at 0° (beta0 = -1) on the same wind series, island
        case and duration, without parameter overrides (Sec. 6.3) -- when the sweep holds
        that reference and it ran "ok" (``energy_reference`` names its case id); NaN
        otherwise.  ``attrs["factor_columns"]`` maps each factor name to its column.
    """
    import pandas as pd

    from ..runtime.files import write_frame_atomic

    spec = _as_spec(spec)
    out = Path(out_dir)
    found = _read_records(out) if _records is None else _records
    recs: dict[str, Any] = {c.id: found.get(c.id) for c in spec.cases}
    del found
    columns: dict[str, str] = {}  # factor_column of each factor name, once per table

    def column(k: str) -> str:
        col = columns.get(k)
        if col is None:
            col = columns[k] = factor_column(k)
        return col

    by_names: dict[tuple, list[str]] = {}  # the columns of each tuple of factor names

    def columns_of(names: tuple) -> list[str]:
        cols = by_names.get(names)
        if cols is None:
            cols = by_names[names] = [column(k) for k in names]
        return cols

    rows = [_row(c, recs[c.id], columns_of) for c in spec.cases]
    # the energy yield against the reference case of the same wind (when in the sweep)
    memo: dict = {}
    for c, row in zip(spec.cases, rows, strict=True):
        ref_id = _reference_id(c, memo)
        ref = recs.get(ref_id)
        e = row.get("energy_MWh", math.nan)
        ok = ref is not None and ref.get("status") == "ok" and row["status"] == "ok"
        e_ref = (ref.get("metrics") or {}).get("energy_MWh") if ok else None
        if e_ref:
            row["energy_yield"] = e / e_ref
            row["energy_reference"] = ref_id
        else:
            row["energy_yield"] = math.nan
            row["energy_reference"] = ""
    frame = pd.DataFrame(rows)
    if len(frame):
        frame = frame.set_index("case_id")
    write_frame_atomic(out / "results.parquet", frame)
    if csv:
        write_table_csv(frame, out)
    names = dict.fromkeys(k for c in spec.cases for k in c.factors if k != "wind"
                          or not isinstance(c.factors[k], dict))
    frame.attrs["factor_columns"] = {k: column(k) for k in names}
    return frame


def write_table_csv(frame, out_dir: str | Path) -> Path:
    """Write ``results.csv`` of a sweep's table (:func:`results_table`'s frame) atomically.

    Parameters
    ----------
    frame : pandas.DataFrame
        The table.
    out_dir : str or pathlib.Path
        The sweep's output folder.

    Returns
    -------
    pathlib.Path
        The file.
    """
    from ..runtime.files import write_frame_atomic

    return write_frame_atomic(Path(out_dir) / "results.csv", frame)


# ------------------------------------------------------------------------------------------
# Command line (wired in wtcontrol/cli.py as `wtcontrol sweep`)
# ------------------------------------------------------------------------------------------
def add_run_arguments(parser) -> None:
    """Add the options of where and how a batch of cases runs to a parser.

    ``--scheduler``, ``--workers``, ``--no-progress`` (``wtcontrol sweep`` and
    ``wtcontrol robustness``).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    """
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="Dask scheduler address, e.g. tcp://10.0.0.5:8786 (default: "
                             "local processes)")
    parser.add_argument("--workers", type=int, default=None,
                        help="local worker processes (default: all cores)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def add_arguments(parser) -> None:
    """Add the arguments of ``wtcontrol sweep`` to a parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    """
    parser.add_argument("sweep", help="sweep TOML file (see wtcontrol.runs.sweep)")
    parser.add_argument("--out", default=None,
                        help="output folder (default: results/sweeps/<sweep name>)")
    add_run_arguments(parser)
    parser.add_argument("--keep-stale", action="store_true",
                        help="keep finished cases computed by another wtcontrol version or "
                             "source (default: recompute them)")
    parser.add_argument("--list", action="store_true",
                        help="list the cases (id and factors) and which are done; run nothing")


def main(args) -> int:
    """``wtcontrol sweep``: run (or resume) a sweep file, or list its cases.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of :func:`add_arguments`.

    Returns
    -------
    int
        The exit status: 0 on success, 3 if cases raised (their result files hold the
        traceback; running the sweep again retries them).
    """
    spec = load_sweep(args.sweep)
    out = Path(args.out) if args.out else Path("results") / "sweeps" / spec.name
    if args.list:
        from ..runtime.cache import fingerprint

        fp, found = fingerprint(), _read_records(out)
        for c in spec.cases:
            done = "done" if _record_state(found.get(c.id), fp) == "done" else "todo"
            shown = {k: c.factors[k] for k in spec.factor_names if k in c.factors}
            print(f"{c.id}  {done}  {shown}")
        print(f"{len(spec)} cases in {spec.source}; output folder {out}")
        return 0
    frame = run_sweep(spec, out, scheduler=args.scheduler, workers=args.workers,
                      progress=not args.no_progress, keep_stale=args.keep_stale)
    counts = frame["status"].value_counts().to_dict() if len(frame) else {}
    print(f"{spec.name}: {len(frame)} cases ({frame.attrs['ran']} run now, "
          f"{frame.attrs['skipped']} finished before) in {frame.attrs['wall_s']:.1f} s; "
          f"status {counts} -> {out}/results.parquet, results.csv")
    if frame.attrs["errors"]:
        print(f"{len(frame.attrs['errors'])} case(s) raised (see cases/<id>.json); run the "
              "sweep again to retry them")
        return 3
    return 0
