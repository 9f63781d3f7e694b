"""Scenarios: one described run (system, regulator, pitch offset, wind, events, duration),
from a TOML file or built in code, and :func:`run_scenario` that simulates it and returns
its metrics.  The Chapter 6 studies, ``wtcontrol simulate`` and the sweeps all go through
here, so a case means the same thing everywhere.

Pitch offsets: the thesis's "0 deg" deloading is its default pitch controller with
beta0 = -1 deg (Sec. 3.7, 6.3: "the default value beta0 = -1 guarantees that the blades
will only pitch for wind speeds greater than the nominal wind"); :data:`THESIS_OFFSETS`
maps the thesis's labels to beta0.

Scenario TOML layout (every key checked; unknown keys are errors)::

    name = "f-reg at 3.3 deg, normal wind"
    system = "island"            # or "turbine"
    regulator = "f-reg"          # mppt | f-reg | p-reg | c-reg | "my_module:my_factory"
    beta0 = 3.3                  # pitch offset [deg]
    pitch_regulated = true       # false: regulator on the speed controller only (Sec. 6.6)
    case = "22%"                 # island case: "22%" or "36%"
    duration = 600.0             # [s]
    turbine = "my_turbine.toml"  # optional turbine/farm file (relative to this file), or a
                                 # shipped one by name: "IEA-15-240-RWT"
    [wind]
    reference = "normal"         # or: file = "wind.csv" with represents = "point" | "rotor" |
                                 # "farm" (what the file is: one anemometer, one rotor's
                                 # effective wind, the farm average; filtered into the wind of
                                 # the farm, or of the turbine, accordingly);
                                 # or: kind = "normal", seed = 7, with optional
                                 # model = "farm-scale" | "iec" (the wind model,
                                 # wtcontrol.models.wind.farm_scale; default DEFAULT_MODEL),
                                 # layout = "compact" | "row", decay_scale, lf_level
    [[load_steps]]               # optional island load events [s], [MW] (new total load)
    t = 100.0
    P_load = 208.0
    [params]                     # optional overrides by prefixed name
    reg_k_fs = 12.0
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..core.names import REGULATORS, THESIS_OFFSETS
from ..core.params import ParameterError, read_toml

__all__ = [
    "Scenario",
    "THESIS_OFFSETS",
    "load_scenario",
    "scenario_from_mapping",
    "run_scenario",
    "build_system",
    "wind_for",
]

_SYSTEMS = ("island", "turbine")


@dataclass(frozen=True)
class Scenario:
    """One run: the system, its regulator and deloading, the wind, the load and overrides.

    The fields are those of a scenario TOML file (:func:`load_scenario`); every value is
    checked on creation.

    Parameters
    ----------
    name : str
        The run's name in results and plots.
    system : {"island", "turbine"}
        The island of Ch. 6 or the turbine (farm) alone.
    regulator : {"mppt", "f-reg", "p-reg", "c-reg"} or str
        The regulator of Ch. 4, or a user's as ``"module:factory"``.
    beta0 : float
        Pitch offset [deg], in [-10, 45] (the thesis's "0°" is -1, Sec. 3.7, 6.3).
    pitch_regulated : bool
        False is the Sec. 6.6 switch: the regulator on the speed controller only.
    case : {"22%", "36%"}
        The island case (Sec. 6.1, 6.5).
    wind : str, dict or WindSeries
        A reference name ("normal", "extreme", "normal_turbine"), a CSV path (read as the
        farm average), ``{"file": path, "represents": "point" | "rotor" | "farm"}``, a dict
        for a synthetic series (``{"kind": "normal", "seed": 7, ...}``) or a series.
    duration : float
        Run length [s], in (0, 86400].
    load_steps : tuple of (float, float)
        ``(t [s], total load [MW])`` steps of the island's load.
    params : dict
        Parameter overrides by prefixed name (``{"reg_k_fs": 6.0}``).
    turbine : str, optional
        A turbine TOML file or the name of a shipped turbine (default: the thesis's farm).

    Raises
    ------
    ParameterError
        If a value is outside its allowed set or range, naming the scenario and the field.

    Examples
    --------
    >>> import wtcontrol as wt
    >>> sc = wt.Scenario(name="f-reg 3.3", regulator="f-reg", beta0=3.3, duration=60.0)
    >>> sc.to_dict()["wind"], sc.case
    ('normal', '22%')
    >>> try:
    ...     wt.Scenario(beta0=50.0)
    ... except Exception as exc:
    ...     print(type(exc).__name__, exc)
    ParameterError scenario 'scenario': beta0 = 50.0 deg out of range [-10, 45]
    """

    name: str = "scenario"
    system: str = "island"
    regulator: str = "mppt"
    beta0: float = -1.0
    pitch_regulated: bool = True
    case: str = "22%"
    wind: Any = "normal"
    duration: float = 600.0
    load_steps: tuple[tuple[float, float], ...] = ()
    params: dict[str, Any] = field(default_factory=dict)
    turbine: str | None = None

    def __post_init__(self) -> None:
        if self.system not in _SYSTEMS:
            raise ParameterError(f"scenario {self.name!r}: system = {self.system!r}; allowed "
                                 f"{_SYSTEMS}")
        if self.regulator not in REGULATORS:
            if not (isinstance(self.regulator, str) and ":" in self.regulator):
                raise ParameterError(f"scenario {self.name!r}: regulator = "
                                     f"{self.regulator!r}; allowed {REGULATORS} or "
                                     "'module:factory' (a user's regulator)")
            if not self.pitch_regulated:
                raise ParameterError(f"scenario {self.name!r}: pitch_regulated = false is the "
                                     "Sec. 6.6 switch of the thesis's regulators; a user's "
                                     f"regulator {self.regulator!r} drives beta_aux or not "
                                     "by its own outputs")
        if not -10.0 <= float(self.beta0) <= 45.0:
            raise ParameterError(f"scenario {self.name!r}: beta0 = {self.beta0} deg out of "
                                 "range [-10, 45]")
        if not (np.isfinite(self.duration) and 0 < self.duration <= 86400):
            raise ParameterError(f"scenario {self.name!r}: duration = {self.duration} s out "
                                 "of range (0, 86400]")
        if self.case not in ("22%", "36%"):
            raise ParameterError(f"scenario {self.name!r}: case = {self.case!r}; allowed "
                                 "'22%', '36%'")
        for t, p in self.load_steps:
            if not 0 <= t <= self.duration:
                raise ParameterError(f"scenario {self.name!r}: load step at t = {t} s is "
                                     f"outside the run [0, {self.duration}] s")
            if not 0 <= p <= 1000:
                raise ParameterError(f"scenario {self.name!r}: load step to {p} MW out of "
                                     "range [0, 1000]")
        if self.load_steps and self.system != "island":
            raise ParameterError(f"scenario {self.name!r}: load steps need system = 'island'")

    def to_dict(self) -> dict[str, Any]:
        """The scenario as plain data, for result files.

        Returns
        -------
        dict
            Every field by name; ``load_steps`` as a list of ``[t, P]`` lists.
        """
        # field by field, the wind and parameter dicts one level deep: what
        # dataclasses.asdict's recursive deep copy gives for plain values, ~10x faster (a
        # sweep makes one per case); anything else (a wind series, a nested value) through
        # asdict
        d: dict[str, Any] = {}
        for n in _FIELDS:
            v = getattr(self, n)
            if n == "wind" and isinstance(v, dict):
                w = {}
                for k, x in v.items():
                    if isinstance(x, list) and all(type(e) in _PLAIN for e in x):
                        x = list(x)
                    elif type(x) not in _PLAIN:
                        return self._to_dict_deep()
                    w[k] = x
                v = w
            elif n == "params" and isinstance(v, dict):
                if not all(type(x) in _PLAIN for x in v.values()):
                    return self._to_dict_deep()
                v = dict(v)
            elif n == "load_steps":
                v = [list(s) for s in v]
            elif type(v) not in _PLAIN:
                return self._to_dict_deep()
            d[n] = v
        return d

    def _to_dict_deep(self) -> dict[str, Any]:
        d = asdict(self)
        d["load_steps"] = [list(s) for s in self.load_steps]
        return d


#: the types of a scenario field or wind setting that :meth:`Scenario.to_dict` copies as is
_PLAIN = (str, int, float, bool, type(None))
_FIELDS = tuple(f.name for f in fields(Scenario))


_KEYS = {"name", "system", "regulator", "beta0", "pitch_regulated", "case", "wind",
         "duration", "load_steps", "params", "turbine", "description"}


def scenario_from_mapping(data: dict[str, Any], where: str = "<scenario>",
                          base_dir: Path | None = None) -> Scenario:
    """A :class:`Scenario` from a parsed TOML mapping; unknown keys are errors.

    Parameters
    ----------
    data : dict of str to Any
        The scenario file's tables: the fields of :class:`Scenario`, ``description``,
        ``[wind]`` (``reference``, ``file`` with ``represents``, or ``kind`` with ``seed``)
        and ``[[load_steps]]`` (``t`` [s], ``P_load`` [MW]).
    where : str, optional
        Where the mapping comes from, for the error messages.
    base_dir : pathlib.Path, optional
        The folder relative wind and turbine file names are resolved against (a shipped
        turbine's name is kept when no such file is there); None keeps them as given.

    Returns
    -------
    Scenario
        The scenario.

    Raises
    ------
    ParameterError
        For an unknown key, a malformed ``[wind]`` table or load step, or a value of the
        wrong type or out of range; the message names ``where``.
    """
    unknown = sorted(set(data) - _KEYS)
    if unknown:
        raise ParameterError(f"{where}: unknown key(s) {unknown}; allowed {sorted(_KEYS)}")
    d = {k: v for k, v in data.items() if k != "description"}
    wind = d.get("wind", "normal")
    if isinstance(wind, dict):
        wkeys = set(wind)
        if "file" in wkeys:
            from ..models.wind import REPRESENTS

            if wkeys != {"file", "represents"}:
                extra = sorted(wkeys - {"file", "represents"})
                raise ParameterError(
                    f"{where} [wind]: 'file' needs represents = 'point' | 'rotor' | 'farm' "
                    "(what the file's series is: one anemometer, one rotor's effective wind, "
                    "or the farm average)" + (f", and no other keys (got {extra})" if extra
                                               else ""))
            if wind["represents"] not in REPRESENTS:
                raise ParameterError(f"{where} [wind]: represents = {wind['represents']!r}; "
                                     f"allowed {list(REPRESENTS)}")
            p = Path(wind["file"])
            d["wind"] = {"file": str(p if p.is_absolute() or base_dir is None else base_dir / p),
                         "represents": wind["represents"]}
        elif "reference" in wkeys:
            if wkeys - {"reference"}:
                raise ParameterError(f"{where} [wind]: 'reference' takes no other keys")
            d["wind"] = wind["reference"]
        elif "kind" in wkeys:
            d["wind"] = dict(wind)
        else:
            raise ParameterError(f"{where} [wind]: give reference = 'normal'|'extreme', "
                                 "file = 'wind.csv', or kind = ... with seed = ...")
    steps = d.get("load_steps", [])
    try:
        d["load_steps"] = tuple((float(s["t"]), float(s["P_load"])) for s in steps)
    except (KeyError, TypeError, ValueError):
        raise ParameterError(f"{where}: each [[load_steps]] needs t [s] and P_load [MW]") \
            from None
    if d.get("turbine") and base_dir is not None and not Path(d["turbine"]).is_absolute():
        from ..models.turbine import shipped_turbines

        if not (d["turbine"] in shipped_turbines()
                and not (base_dir / d["turbine"]).exists()):  # else a shipped one by name
            d["turbine"] = str(base_dir / d["turbine"])
    for key, typ in (("beta0", float), ("duration", float)):
        if key in d:
            try:
                d[key] = typ(d[key])
            except (TypeError, ValueError):
                raise ParameterError(f"{where}: {key} must be a number, got {d[key]!r}") \
                    from None
    try:
        return Scenario(**d)
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from None


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario TOML file, checking every key.

    The top-level keys are the fields of :class:`Scenario` (and ``description``); a
    ``[wind]`` table gives the wind, ``[[load_steps]]`` tables (``t``, ``P_load``) the load
    steps, ``[params]`` the overrides, checked against the parameters of the system the
    scenario builds.

    Parameters
    ----------
    path : str or path-like
        The TOML file; a relative wind file in it is taken relative to this file.

    Returns
    -------
    Scenario
        The scenario the file describes.

    Raises
    ------
    ParameterError
        If the file is missing or not valid TOML, or has an unknown key or a value out of
        range; the message names the file and the key.

    See Also
    --------
    run_scenario : Run it.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import wtcontrol as wt
    >>> text = 'regulator = "f-reg"\\nbeta0 = 3.3\\n[params]\\nreg_k_fs = 6.0\\n'
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "run.toml"
    ...     _ = path.write_text(text)
    ...     sc = wt.load_scenario(path)
    >>> sc.regulator, sc.beta0, sc.params
    ('f-reg', 3.3, {'reg_k_fs': 6.0})
    """
    from ..core.params import check_params

    p = Path(path)
    sc = scenario_from_mapping(read_toml(p), where=str(p), base_dir=p.parent)
    if sc.params:
        asm, _ = build_system(sc)
        check_params(sc.params, asm.params, f"{p} [params]")
    return sc


# ------------------------------------------------------------------------------------------
def wind_for(sc: Scenario):
    """The wind series of a scenario.

    Parameters
    ----------
    sc : Scenario
        The run: its ``wind`` is a reference name, a CSV file (with what it
        ``represents``), a synthetic wind (``kind`` and ``seed``, with the rotor radius of
        the scenario's turbine file) or a series.

    Returns
    -------
    WindSeries
        The series, as the farm's wind for the island and as a rotor's for a turbine; it
        covers at least the scenario's duration.

    Raises
    ------
    ParameterError
        For a wind the scenario cannot use (unknown name, synthetic without kind or seed).
    WindDataError
        If the series is shorter than the scenario.
    """
    from ..models.wind import WindDataError, read_wind_csv, reference_series, synthesise

    w = sc.wind
    target = "farm" if sc.system == "island" else "rotor"
    if isinstance(w, dict) and "file" in w:
        series = read_wind_csv(w["file"], represents=w.get("represents", "farm"), target=target)
    elif isinstance(w, dict):
        kw = dict(w)
        try:
            kind, seed = kw.pop("kind"), int(kw.pop("seed"))
        except KeyError:
            raise ParameterError(f"scenario {sc.name!r}: a synthetic wind needs kind and "
                                 "seed") from None
        duration = float(kw.pop("duration", sc.duration))
        if sc.turbine and "radius_m" not in kw:
            # the rotor (and farm) averaging of the scenario's own rotor, not the thesis's
            from ..models.turbine import load_turbine_toml

            kw["radius_m"] = float(load_turbine_toml(sc.turbine).turbine.radius)
        try:
            series = synthesise(kind, seed, duration=duration, **kw)
        except TypeError as exc:
            raise ParameterError(f"scenario {sc.name!r} [wind]: {exc}") from None
    elif isinstance(w, str) and (w.endswith(".csv") or "/" in w):
        series = read_wind_csv(w)
    elif isinstance(w, str):
        try:
            series = reference_series(w)
        except (KeyError, ValueError) as exc:
            raise ParameterError(f"scenario {sc.name!r}: unknown wind {w!r} ({exc})") from None
    elif hasattr(w, "t") and hasattr(w, "v"):
        series = w
    else:
        raise ParameterError(f"scenario {sc.name!r}: cannot use wind {w!r}")
    if series.t[-1] < sc.duration - 1e-9:
        raise WindDataError(f"wind {series.name!r} covers {series.t[0]:g}-{series.t[-1]:g} s "
                            f"but scenario {sc.name!r} runs for {sc.duration:g} s")
    return series


def build_system(sc: Scenario, assemblies: dict | None = None):
    """The assembly and the parameter overrides for a scenario.

    Parameters
    ----------
    sc : Scenario
        The run.
    assemblies : dict, optional
        The assemblies built so far, by system, regulator, case and turbine file: reused
        and filled (a sweep's batch of cases reuses them: an assembly holds no run's
        state).

    Returns
    -------
    asm : Assembly
        The island (:func:`~wtcontrol.models.island.build_island`) or the single turbine
        (:func:`~wtcontrol.models.turbine.build_turbine`) with the scenario's regulator.
    params : dict of str to float
        ``pitch_beta0`` [deg], ``reg_pitch_on`` for a regulator, then the scenario's own
        ``params``.
    """
    from ..models.turbine import TurbineConfig, build_turbine, load_turbine_toml

    key = (sc.system, sc.regulator, sc.case, sc.turbine)
    asm = assemblies.get(key) if assemblies is not None else None
    if asm is None:
        cfg = load_turbine_toml(sc.turbine) if sc.turbine else TurbineConfig()
        if sc.system == "island":
            from ..models.island import build_island

            asm = build_island(cfg, regulator=sc.regulator, case=sc.case)
        else:
            asm = build_turbine(cfg, regulator=sc.regulator)
        if assemblies is not None:
            assemblies[key] = asm
    params = {"pitch_beta0": float(sc.beta0)}
    if sc.regulator in ("f-reg", "p-reg", "c-reg"):
        params["reg_pitch_on"] = 1.0 if sc.pitch_regulated else 0.0
    params.update(sc.params)
    return asm, params


def run_scenario(sc: Scenario, *, traces: bool = False, policy=None,
                 reference_energy_MWh: float | None = None,
                 assemblies: dict | None = None) -> dict[str, Any]:
    """Simulate a scenario and return its metrics.

    Parameters
    ----------
    sc : Scenario
        The run.
    traces : bool
        Also return the :class:`~wtcontrol.simulation.Result` (``"result"``).
    policy : SolverPolicy, optional
        Solver settings (default: ``SolverPolicy()``).
    reference_energy_MWh : float, optional
        The energy [MWh] the yield is relative to (MPPT at 0° on the same wind); with it
        the metrics include ``energy_yield``.
    assemblies : dict, optional
        A cache of built systems, reused and filled (:func:`build_system`).

    Returns
    -------
    dict
        ``name``, ``scenario``, ``status``, ``events``, ``t_end_s`` and ``metrics`` (energy,
        frequency nadir and zenith, standard deviation, time outside 49.9-50.1 Hz, pitch
        travel and more: :func:`wtcontrol.analysis.metrics.summary`); with ``traces`` also
        ``result``.

    Raises
    ------
    ParameterError
        If the scenario's wind, turbine file or parameters cannot be used.
    WindDataError
        If its wind file cannot be read.

    Examples
    --------
    >>> import wtcontrol as wt
    >>> sc = wt.Scenario(regulator="f-reg", beta0=3.3, duration=120.0)
    >>> r = wt.run_scenario(sc)
    >>> r["status"], r["t_end_s"]
    ('ok', 120.0)
    >>> bool(49.5 < r["metrics"]["nadir_Hz"] < 50.0)
    True
    """
    from ..analysis import metrics
    from ..simulation.run import simulate

    asm, params = build_system(sc, assemblies)
    wind = wind_for(sc)
    if sc.system == "island":
        from ..models.island import island_inputs

        load = asm.meta["p_load_MW"]
        p_load = ({"steps": [(0.0, load), *sc.load_steps]} if sc.load_steps else load)
        inputs = island_inputs(asm, wind, P_load=p_load)
    else:
        inputs = {"v": wind} | ({"f": 1.0} if "f" in asm.inputs else {})
    # without traces only the signals read below (the blocks they need) at the output
    # times; the Result would give any other one when asked, the same values.  With
    # traces every signal at once: one output grid compiled, not two
    res = simulate(asm, inputs, sc.duration, params=params, policy=policy,
                   signals=None if traces else
                   [n for n in _READ if n in asm.layout.sig_index])
    base = asm.meta.get("base_MVA") or res.meta.get("base_MVA")
    # the electrical power delivered (a datasheet's generator efficiency; 1 for the thesis's)
    p_mw = (res["P_wind"] if "P_wind" in res
            else res["P_elec_MW"] if "P_elec_MW" in res else res["P_g"] * base)
    f_hz = res["f_Hz"] if "f" in res else np.full(res.t.shape, 50.0)
    m = metrics.summary(res.t, f_hz, p_mw, res["beta"])
    if reference_energy_MWh:
        m["energy_yield"] = m["energy_MWh"] / reference_energy_MWh
    m["omega_min_pu"] = float(np.min(res["omega"]))
    m["omega_max_pu"] = float(np.max(res["omega"]))
    out = {"name": sc.name, "scenario": sc.to_dict() if not hasattr(sc.wind, "t") else None,
           "status": res.status, "events": res.events, "t_end_s": res.t_end, "metrics": m}
    ds = getattr(asm.meta.get("config"), "datasheet", None)
    if ds is not None:  # a datasheet turbine: its bases, shaft and electrical power apart
        p_mech = res["P_g"] * base
        m.update({"P_mech_mean_MW": float(np.mean(p_mech)),
                  "P_elec_mean_MW": float(np.mean(p_mech) * ds.generator_efficiency),
                  "P_mech_max_MW": float(np.max(p_mech)),
                  "P_elec_max_MW": float(np.max(p_mech) * ds.generator_efficiency),
                  "omega_mean_rpm": float(np.mean(res["omega"]) * ds.rated_rotor_speed
                                          * 30.0 / np.pi)})
        out["turbine"] = ds.summary()
    if traces:
        out["result"] = res
    return out


#: the signals :func:`run_scenario` reads from its run (those of them a system has)
_READ = ("P_wind", "P_elec_MW", "P_g", "f", "beta", "omega")


def _run_one(args):
    from ..runtime.workers import in_worker

    sc, traces = args
    in_worker()  # one BLAS thread per worker process (wtcontrol.runtime.workers)
    return run_scenario(sc, traces=traces)


def _system_of(sc: Scenario) -> tuple:
    """What a scenario's compiled system depends on (the structure, not the values)."""
    return (sc.system, str(sc.regulator), sc.case, bool(sc.pitch_regulated), str(sc.turbine))


def _spread_systems(todo: list[int], scenarios: list[Scenario]) -> list[int]:
    """The cases in an order that starts each system's first case before any system's
    second: on a cold cache the workers' first cases then compile different systems side
    by side, instead of two workers compiling the same one (the cases of one system follow
    in their given order)."""
    groups: dict[tuple, list[int]] = {}
    for i in todo:
        groups.setdefault(_system_of(scenarios[i]), []).append(i)
    firsts = [g[0] for g in groups.values()]
    rest = sorted(i for g in groups.values() for i in g[1:])
    return firsts + rest


def run_many(scenarios: list[Scenario], *, workers: int | None = None, traces: bool = False,
             progress: bool = True, desc: str = "cases", cache: bool = False,
             meanwhile: Callable[[], None] | None = None) -> list[dict[str, Any]]:
    """Run independent scenarios in parallel processes (all cores by default), with a
    progress bar on a terminal (none when the output is piped:
    :func:`wtcontrol.runtime.progress.bar`); results in the order given.

    With ``cache``, a scenario this code ran before with the same inputs (the scenario and
    ``traces``) takes its result from the user cache (:mod:`wtcontrol.runtime.results`, kind
    ``"scenario"``) and a new result is kept there; scenarios that read a user's file (a
    turbine or wind given by path) always run.  The result is the same either way (the
    cache is per source fingerprint).

    ``meanwhile`` (no arguments) runs in this process once the scenarios are queued on the
    workers, while they run (after them without workers): work of the caller's that does
    not need their results."""
    import os
    from concurrent.futures import as_completed

    from ..runtime import results as stored
    from ..runtime.progress import bar as progress_bar

    workers = workers or os.cpu_count() or 1
    jobs = [(sc, traces) for sc in scenarios]
    out: list[dict[str, Any] | None] = [None] * len(jobs)
    keys: list[str | None] = [None] * len(jobs)
    if cache:  # (with the cache off, load finds nothing and store only counts)
        for i, (sc, _) in enumerate(jobs):
            if stored.cacheable_paths(sc.turbine, sc.wind):
                keys[i] = stored.key("run_scenario", sc, traces)
                got = stored.load("scenario", keys[i])
                if got is not stored.MISSING:
                    out[i] = got
    todo = [i for i in range(len(jobs)) if out[i] is None]
    todo = _spread_systems(todo, scenarios)
    parallel = workers > 1 and len(todo) > 1
    bar = progress_bar(len(jobs), desc, unit="case", enabled=progress,
                       initial=len(jobs) - len(todo))

    def done(i: int, res: dict[str, Any]) -> None:
        out[i] = res
        if keys[i] is not None:
            stored.store("scenario", keys[i], res)
        bar.update()

    if not parallel:
        for i in todo:
            done(i, _run_one(jobs[i]))
        if meanwhile is not None:
            meanwhile()
    else:
        from ..runtime.workers import process_pool, running

        # running(): an interrupt stops the workers (the pool's own exit would first run
        # every queued case)
        with running(process_pool(workers)) as pool:
            futs = {pool.submit(_run_one, jobs[i]): i for i in todo}
            if meanwhile is not None:
                meanwhile()
            for fut in as_completed(futs):
                done(futs[fut], fut.result())
    bar.close()
    return out  # type: ignore[return-value]
