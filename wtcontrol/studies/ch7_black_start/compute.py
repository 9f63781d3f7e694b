"""Chapter 7 black start, the computation: the cases of Sec. 7.2, their wind, the runs and
their metrics, the ride-through ensemble and the least pitch offset (beyond the thesis).

The study's overview is in :mod:`wtcontrol.studies.ch7_black_start`.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from wtcontrol.core.params import ParameterError
from wtcontrol.models.blackstart import (
    RAMP,
    T_TRIP,
    V_CONSTANT,
    black_start_inputs,
    build_black_start,
    load_params,
    matched_load_torque,
    torque_for_power,
)
from wtcontrol.models.turbine import Assembly, TurbineConfig
from wtcontrol.simulation.run import Result, simulate

__all__ = [
    "CASES",
    "CaseSpec",
    "case_metrics",
    "deloaded_power_MW",
    "fluctuating_wind",
    "least_pitch_offset",
    "match_load_at_trip",
    "ride_through_ensemble",
    "run_case",
    "stand_in_wind",
]

FULL_T_END = 300.0  #: [s] full runs (the thesis's figures run past 160 s)
QUICK_T_END = 200.0  #: [s] quick runs (tests)
BETA0_FLUCT = 6.0  #: [deg] pitch offset of Sec. 7.2.3
BAND_TIGHT = (49.5, 50.5)  #: [Hz] +-1 %
BAND_SURVIVAL = (47.5, 51.5)  #: [Hz] survival band
PITCH_ZERO = 0.01  #: [deg] pitch counted as "down to zero" below this
RIDE_THROUGH_S = 160.0  #: [s] Fig. 7.7 runs past 160 s: "rides through" = reaches 160 s
ENSEMBLE_SEEDS = tuple(range(40))  #: seeds of the ride-through ensemble (full runs)
QUICK_ENSEMBLE_SEEDS = tuple(range(6))  #: seeds of the ensemble in quick mode (tests)
RIDE_THROUGH_MAJORITY = 0.5  #: chosen: the claim holds if at least half the seeds ride through
#: Fluctuating runs: before the trip the SG is the swing source (Sec. 7.1) and carries the
#: difference between the motor, matched to the deloaded power at 9.6 m/s, and the wind's
#: power at that moment, which may be a reverse flow of more than its default -0.2 pu
#: (1 MW): the reference series starts at 11.9 m/s (2.6 MW).  Chosen: -1 pu (5 MW).
SWING_SG = {"sg_p_min": -1.0}


@dataclass(frozen=True)
class CaseSpec:
    """One case of Sec. 7.2: its thesis section, title, regulator, wind and figure.

    Parameters
    ----------
    key : str
        The thesis section (``"7.2.1"``).
    title : str
        The case in words.
    regulator : str
        The turbine's regulator (``"mppt"``, ``"f-reg"``).
    fluctuating : bool
        Fluctuating wind (the scaled normal series) instead of a constant 9.6 m/s.
    beta0 : float or None
        The pitch offset [deg]; None: the turbine's default (-1 deg, Sec. 3.7).
    figure : str
        The thesis figure it reproduces (``"7.3"``).
    """

    key: str
    title: str
    regulator: str
    fluctuating: bool
    beta0: float | None  # None: the turbine's default offset (-1 deg, Sec. 3.7)
    figure: str


CASES = [
    CaseSpec("7.2.1", "unregulated (MPPT), constant 9.6 m/s", "mppt", False, None, "7.3"),
    CaseSpec("7.2.2", "f-reg, constant 9.6 m/s", "f-reg", False, None, "7.6"),
    CaseSpec("7.2.3", f"f-reg, fluctuating wind, beta0 = {BETA0_FLUCT} deg", "f-reg", True,
             BETA0_FLUCT, "7.7"),
]


# ------------------------------------------------------------------------------------------
# Wind
# ------------------------------------------------------------------------------------------
def stand_in_wind(duration: float = FULL_T_END, seed: int = 7, mean: float = V_CONSTANT,
                  ti: float = 0.12, dt: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """A seeded stand-in for the normal turbine series (random-phase Kaimal synthesis).

    Kaimal spectrum with L = 340 m (IEC 61400-1).

    Parameters
    ----------
    duration : float
        Length [s].
    seed : int
        The random seed.
    mean : float
        Mean wind speed [m/s].
    ti : float
        Turbulence intensity sigma / mean [-].
    dt : float
        Sample time [s].

    Returns
    -------
    t : numpy.ndarray
        Time [s] from 0.
    v : numpy.ndarray
        Wind speed [m/s].
    """
    rng = np.random.default_rng(seed)
    n = int(round(duration / dt)) + 1
    t = np.arange(n) * dt
    freqs = np.fft.rfftfreq(n, dt)[1:]
    length = 340.2
    psd = 4 * length / mean / (1 + 6 * freqs * length / mean) ** (5 / 3)
    amp = np.sqrt(2 * psd * (freqs[1] - freqs[0] if freqs.size > 1 else 1.0))
    phases = rng.uniform(0, 2 * np.pi, freqs.size)
    u = (amp[:, None] * np.cos(2 * np.pi * freqs[:, None] * t[None, :] + phases[:, None])).sum(0)
    u *= ti * mean / u.std()
    return t, mean + u


def _reference_normal_turbine() -> tuple[np.ndarray, np.ndarray, str]:
    """The shipped normal series without the farm filter, from wtcontrol.models.wind if it has
    it, else from the CSV."""
    try:
        from wtcontrol.models.wind import reference_series

        ser = reference_series("normal_turbine")
        return (np.asarray(ser.t, float), np.asarray(ser.v, float),
                "wtcontrol.models.wind.reference_series('normal_turbine')")
    except (ImportError, AttributeError):
        pass
    with resources.as_file(resources.files("wtcontrol") / "data"
                           / "wind_normal_turbine.csv") as path:
        rows = [line.split(",")[:2] for line in Path(path).read_text().splitlines()
                if line.strip() and not line.startswith("#") and line[0].isdigit()]
    data = np.array(rows, dtype=float)
    return data[:, 0], data[:, 1], "CSV wtcontrol/data/wind_normal_turbine.csv"


def fluctuating_wind(wind=None, mean: float = V_CONSTANT,
                     window: float = FULL_T_END) -> tuple[tuple[np.ndarray, np.ndarray],
                                                          dict[str, Any]]:
    """The Sec. 7.2.3 wind, scaled so that its mean over the window is ``mean``.

    Parameters
    ----------
    wind : WindSeries or tuple of numpy.ndarray, optional
        The series, or ``(t, v)`` [s, m/s] (default: the reference normal turbine series,
        rotor filter only).
    mean : float
        Mean wind speed [m/s] over [0, ``window``] after scaling.
    window : float
        The window's length [s].

    Returns
    -------
    wind : tuple of numpy.ndarray
        ``(t, v)`` on [0, ``window``] s, scaled.
    info : dict
        The source, the scaling factor and the series' statistics (for the report).

    Raises
    ------
    ParameterError
        If the series is shorter than ``window``.
    """
    if wind is None:
        t, v, source = _reference_normal_turbine()
    elif hasattr(wind, "t") and hasattr(wind, "v"):
        t, v = np.asarray(wind.t, float), np.asarray(wind.v, float)
        source = f"given WindSeries {getattr(wind, 'name', '')!r}"
    else:
        t, v = (np.asarray(a, float) for a in wind)
        source = "given (t, v) arrays"
    t = t - t[0]
    if t[-1] < window - 1e-9:
        raise ParameterError(f"fluctuating wind covers {t[-1]:g} s; the runs need {window:g} s")
    keep = t <= window + 1e-9
    t, v = t[keep], v[keep]
    raw_mean = float(np.mean(v))
    k = mean / raw_mean
    v = v * k
    info = {"source": source, "window_s": window, "raw_mean_ms": raw_mean,
            "scale_factor": k, "mean_ms": float(np.mean(v)), "std_ms": float(np.std(v)),
            "min_ms": float(v.min()), "max_ms": float(v.max()),
            "note": f"multiplied by {k:.4f} so that the mean over 0-{window:g} s is "
                    f"{mean:g} m/s (turbulence intensity kept)"}
    return (t, v), info


def _window(wind: tuple[np.ndarray, np.ndarray], t_end: float):
    t, v = wind
    keep = t <= t_end + 1e-9
    return t[keep], v[keep]


# ------------------------------------------------------------------------------------------
# Runs
# ------------------------------------------------------------------------------------------
def match_load_at_trip(asm: Assembly, wind, t_trip: float = T_TRIP,
                       params: dict[str, Any] | None = None, iterations: int = 4,
                       tol_MW: float = 1e-3) -> tuple[float, dict[str, Any]]:
    """Load torque that makes the SG carry ~0 MW at the trip under a varying wind.

    Sec. 7.2.3: "the initial loading of the induction machine has been adjusted to
    correspond to the declined power generation of the wind turbine", for "a smooth
    transition when disconnecting the synchronous generator".  Before the trip the SG
    holds the frequency, so the turbine's power at ``t_trip`` hardly depends on the load
    torque: run 0 - ``t_trip`` with the SG connected, take the turbine's power there, set
    the torque at which the motor draws it
    (:func:`~wtcontrol.models.blackstart.torque_for_power`) and repeat until
    |P_sg(t_trip)| < ``tol_MW``.

    Parameters
    ----------
    asm : Assembly
        The black-start system (:func:`~wtcontrol.models.blackstart.build_black_start`).
    wind : tuple of numpy.ndarray
        ``(t, v)`` [s, m/s].
    t_trip : float
        Time of the SG trip [s].
    params : dict, optional
        Parameter overrides.
    iterations : int
        Most runs to the trip.
    tol_MW : float
        Accepted SG power at the trip [MW].

    Returns
    -------
    t_load : float
        The motor's load torque [pu].
    info : dict
        How the load was matched, the SG's and the turbine's power at the trip [MW] of the
        last run, and the number of runs.

    Raises
    ------
    ParameterError
        If a run before the trip fails.
    """
    t0, v0 = wind if not np.isscalar(wind) else (np.array([0.0]), np.array([wind]))
    t_load = matched_load_torque(asm, float(np.interp(0.0, t0, v0)), params)
    info: dict[str, Any] = {}
    for it in range(1, iterations + 1):
        inputs = black_start_inputs(wind, t_load, t_trip, t_trip=None, ramp=None)
        res = simulate(asm, inputs, t_trip, params=params)
        if not res.ok:
            raise ParameterError(f"match_load_at_trip: the run before the trip failed: "
                                 f"{res.summary_line()}")
        p_sg, p_wind, f = (float(res[n][-1]) for n in ("P_sg", "P_wind", "f"))
        info = {"method": "turbine power at the trip (runs with the SG connected)",
                "P_sg_at_trip_MW": p_sg, "P_wind_at_trip_MW": p_wind, "iterations": it}
        if abs(p_sg) < tol_MW:
            break
        t_load = torque_for_power(asm, p_wind, f, params)
    return t_load, info


def deloaded_power_MW(asm: Assembly, v: float = V_CONSTANT,
                      params: dict[str, Any] | None = None) -> float:
    """The turbine's steady power at constant wind ``v`` with its pitch offset.

    Parameters
    ----------
    asm : Assembly
        The black-start system.
    v : float
        Wind speed [m/s].
    params : dict, optional
        Parameter overrides (the pitch offset ``pitch_beta0``).

    Returns
    -------
    float
        Power [MW].
    """
    from wtcontrol.models.turbine import turbine_equilibrium

    prm = asm.check_params(params)
    _, op = turbine_equilibrium(v, prm, asm.meta["regulator"], f=1.0, as_dict=True)
    return float(op["P_g"] * prm["base_wt_MVA"])


def run_case(spec: CaseSpec, wind: tuple[np.ndarray, np.ndarray] | None, t_end: float,
             asm: Assembly | None = None, load: str = "constant-torque",
             load_match: str = "deloaded") -> tuple[Result, dict[str, Any]]:
    """Simulate one case of Sec. 7.2 and compute its metrics (:func:`case_metrics`).

    Parameters
    ----------
    spec : CaseSpec
        The case (one of :data:`CASES`).
    wind : tuple of numpy.ndarray or None
        ``(t, v)`` [s, m/s] of a fluctuating case (None: constant 9.6 m/s).
    t_end : float
        Length of the run [s].
    asm : Assembly, optional
        The black-start system (default: built for the case's regulator and ``load``).
    load : str
        The motor's load, a key of :data:`~wtcontrol.models.blackstart.LOAD_TYPES`.
    load_match : {"deloaded", "trip"}
        Fluctuating case: the motor draws the deloaded turbine's steady power at 9.6 m/s
        (the thesis's) or the turbine's power at the trip (:func:`match_load_at_trip`).

    Returns
    -------
    res : Result
        The run.
    metrics : dict
        Its metrics (:func:`case_metrics`) with the case, regulator, pitch offset, initial
        load torque and how the load was matched.

    Raises
    ------
    ParameterError
        If ``load_match`` is unknown.
    """
    prm = load_params(load) | (SWING_SG if spec.fluctuating else {})
    cfg = TurbineConfig(farm=False)
    if spec.beta0 is not None:
        cfg = cfg.with_pitch_offset(spec.beta0)
    asm = asm or build_black_start(cfg, regulator=spec.regulator)
    if spec.fluctuating:
        w = _window(wind, t_end)
        if load_match == "deloaded":
            t_load0 = matched_load_torque(asm, V_CONSTANT, prm)
            p_match = deloaded_power_MW(asm, V_CONSTANT, prm)
            match = {"method": f"deloaded steady power at {V_CONSTANT} m/s (Sec. 7.2.3: "
                     "'adjusted to correspond to the declined power generation')",
                     "P_matched_MW": p_match}
        elif load_match == "trip":
            t_load0, match = match_load_at_trip(asm, w, params=prm)
            match["P_matched_MW"] = match["P_wind_at_trip_MW"]
        else:
            raise ParameterError(f"run_case: load_match = {load_match!r}; allowed "
                                 "'deloaded', 'trip'")
    else:
        w = V_CONSTANT
        t_load0 = matched_load_torque(asm, V_CONSTANT, prm)
        match = {"method": f"equilibrium at {V_CONSTANT} m/s (SG at 0 MW)",
                 "P_matched_MW": deloaded_power_MW(asm, V_CONSTANT, prm)}
    res = simulate(asm, black_start_inputs(w, t_load0, t_end), t_end, params=prm)
    m = case_metrics(res)
    m.update({"case": spec.key, "title": spec.title, "regulator": spec.regulator,
              "beta0_deg": float(asm.params["pitch_beta0"]), "T_load0_pu": t_load0,
              "load": load, "load_matching": match, "thesis_figure": spec.figure})
    return res, m


def ride_through_ensemble(seeds=ENSEMBLE_SEEDS, *, t_end: float = RIDE_THROUGH_S,
                          load: str = "constant-torque", beta0: float = BETA0_FLUCT,
                          v_mean: float = V_CONSTANT) -> dict[str, Any]:
    """The Sec. 7.2.3 case over many seeded wind series: the share that rides through.

    Each seed gives a normal-wind series synthesised as the reference one (NTM class A,
    :func:`wtcontrol.models.wind.synthesise` with ``farm=False``: the rotor filter only, as
    the thesis's "not filtered according to the aggregated wind farm model"), at mean
    parameter ``v_mean``, not rescaled.  Set-up of the thesis: f-reg, ``beta0``, the motor
    (``load``) matched to the deloaded steady power at ``v_mean``, SG trip at 45 s, 10 %
    torque ramp from 100 s.  A seed *rides through* when the run reaches ``t_end`` (160 s,
    Fig. 7.7) without a monitor firing (frequency collapse: relay below 0.8 pu; motor or
    turbine stall).  Before the trip the SG carries the difference (:data:`SWING_SG`); a
    seed that still has no initial operating point is listed and not counted.

    Parameters
    ----------
    seeds : sequence of int
        The wind seeds.
    t_end : float
        Length of each run [s].
    load : str
        The motor's load, a key of :data:`~wtcontrol.models.blackstart.LOAD_TYPES`.
    beta0 : float
        Pitch offset [deg].
    v_mean : float
        Mean wind speed parameter of the synthesis [m/s].

    Returns
    -------
    dict
        The set-up, the seeds, how many ride through and their share, the dips below
        0.9 pu, and one row per seed.
    """
    from wtcontrol.models.wind import synthesise

    prm = load_params(load) | SWING_SG
    cfg = TurbineConfig(farm=False).with_pitch_offset(beta0)
    asm = build_black_start(cfg, regulator="f-reg")
    t_load0 = matched_load_torque(asm, v_mean, prm)
    p_match = deloaded_power_MW(asm, v_mean, prm)
    ramp = RAMP if RAMP[1] <= t_end else None
    rows = []
    for seed in seeds:
        w = synthesise("normal", int(seed), duration=t_end, farm=False, v_mean=v_mean,
                       band=None)
        row: dict[str, Any] = {"seed": int(seed), "wind_mean_ms": float(np.mean(w.v)),
                               "wind_at_trip_ms": float(np.interp(T_TRIP, w.t, w.v))}
        try:
            res = simulate(asm, black_start_inputs((w.t, w.v), t_load0, t_end, ramp=ramp),
                           t_end, params=prm)
        except ParameterError as exc:
            row.update({"status": "no operating point", "message": str(exc),
                        "rides_through": None})
            rows.append(row)
            continue
        after = res.t >= T_TRIP
        row.update({"status": res.status, "t_end_s": float(res.t[-1]),
                    "rides_through": bool(res.ok and res.t[-1] >= t_end - 1e-6),
                    "f_min_Hz": float(res["f_Hz"][after].min()),
                    "dips_below_0.9pu": bool(np.any(res["f"][after] < 0.9)),
                    "event_t_s": float(res.events[-1]["t"]) if res.events else None})
        rows.append(row)
    counted = [r for r in rows if r["rides_through"] is not None]
    n = len(counted)
    k = sum(r["rides_through"] for r in counted)
    dip = sum(r["dips_below_0.9pu"] for r in counted)
    dip_ride = sum(r["dips_below_0.9pu"] and r["rides_through"] for r in counted)
    return {"load": load, "beta0_deg": beta0, "v_mean_ms": v_mean, "t_end_s": t_end,
            "seeds": [int(s_) for s_ in seeds], "n": n, "ride_through": k,
            "share": k / n if n else None, "dips_below_0.9pu": dip,
            "dip_and_ride_through": dip_ride,
            "excluded_no_operating_point": len(rows) - n,
            "T_load0_pu": t_load0, "P_matched_MW": p_match,
            "wind": f"wtcontrol.models.wind.synthesise('normal', seed, farm=False, v_mean={v_mean:g},"
                    " band=None): NTM class A, rotor filter only, no farm filter, not scaled",
            "rows": rows}


def _at(res: Result, name: str, t: float) -> float | None:
    if t > res.t[-1] + 1e-9:
        return None
    return float(np.interp(t, res.t, res[name]))


def _intervals(t: np.ndarray, mask: np.ndarray) -> list[list[float]]:
    out = []
    i = 0
    n = mask.size
    while i < n:
        if mask[i]:
            j = i
            while j + 1 < n and mask[j + 1]:
                j += 1
            out.append([round(float(t[i]), 2), round(float(t[j]), 2)])
            i = j + 1
        else:
            i += 1
    return out


def case_metrics(res: Result, t_trip: float = T_TRIP,
                 ramp: tuple[float, float] = RAMP) -> dict[str, Any]:
    """Frequency excursions, motor speed, powers and pitch of one black-start run.

    Parameters
    ----------
    res : Result
        The run.
    t_trip : float
        Time of the SG trip [s].
    ramp : tuple of float
        Start and end of the load-torque ramp [s].

    Returns
    -------
    dict
        The metrics by name: the run's status and events, the frequency extremes before
        and after the trip [Hz], the powers [MW], the motor's slip and speed, the pitch
        [deg] and the wind [m/s] at the trip, the ramp and the end.
    """
    t = res.t
    f_hz = res["f_Hz"]
    after = t >= t_trip
    before = t < t_trip
    r0, r1 = ramp
    m: dict[str, Any] = {
        "status": res.status,
        "events": res.events,
        "t_end_s": float(t[-1]),
        "P_wind_initial_MW": float(res["P_wind"][0]),
        "P_sg_initial_MW": float(res["P_sg"][0]),
        "P_sg_at_trip_MW": float(np.interp(t_trip - 1e-6, t[before], res["P_sg"][before])),
        "f_before_trip_min_Hz": float(f_hz[before].min()),
        "f_before_trip_max_Hz": float(f_hz[before].max()),
        "f_after_trip_max_Hz": float(f_hz[after].max()),
        "f_after_trip_min_Hz": float(f_hz[after].min()),
        "balance_residual_max_MW": float(np.max(np.abs(res["P_motor"][after]
                                                        - res["P_wind"][after]))),
        "slip_after_trip_min": float(np.min(1.0 - res["omega_m"][after] / res["f"][after])),
        "slip_after_trip_max": float(np.max(1.0 - res["omega_m"][after] / res["f"][after])),
        "beta_after_trip_min_deg": float(res["beta"][after].min()),
        "beta_after_trip_max_deg": float(res["beta"][after].max()),
        "P_wind_after_trip_min_MW": float(res["P_wind"][after].min()),
        "P_wind_after_trip_max_MW": float(res["P_wind"][after].max()),
        "wind_at_trip_ms": float(np.interp(t_trip, t, res["v"])),
        "wind_min_15s_after_trip_ms": float(res["v"][after & (t <= t_trip + 15.0)].min()),
    }
    for label, tt in (("trip", t_trip), ("ramp_start", r0), ("ramp_end", r1),
                      ("end", float(t[-1]))):
        m[f"f_at_{label}_Hz"] = _at(res, "f_Hz", tt)
        m[f"omega_m_at_{label}_pu"] = _at(res, "omega_m", tt)
        m[f"P_motor_at_{label}_MW"] = _at(res, "P_motor", tt)
        m[f"T_motor_at_{label}_pu"] = _at(res, "T_motor", tt)
        m[f"P_wind_at_{label}_MW"] = _at(res, "P_wind", tt)
        m[f"beta_at_{label}_deg"] = _at(res, "beta", tt)
    ramp_on = t >= r0
    if ramp_on.any() and m["f_at_ramp_start_Hz"] is not None:
        dev = f_hz[ramp_on] - m["f_at_ramp_start_Hz"]
        m["ramp_excursion_max_Hz"] = float(np.max(np.abs(dev)))
        m["f_after_ramp_max_Hz"] = float(f_hz[ramp_on].max())
        m["f_after_ramp_min_Hz"] = float(f_hz[ramp_on].min())
        f_final = float(f_hz[-1])
        outside = np.flatnonzero(np.abs(f_hz - f_final) > 0.05)
        m["settled_after_s"] = (float(t[outside[-1]]) if outside.size else float(t[0])) \
            if res.ok else None
    else:
        m["ramp_excursion_max_Hz"] = None
        m["f_after_ramp_max_Hz"] = None
        m["f_after_ramp_min_Hz"] = None
        m["settled_after_s"] = None
    zero = after & (res["beta"] < PITCH_ZERO)
    m["pitch_zero_intervals_s"] = _intervals(t, zero)[:20]
    m["pitch_first_zero_after_trip_s"] = float(t[zero][0]) if zero.any() else None
    drop = after & (res["f"] < 0.98)
    m["f_first_below_0.98pu_s"] = float(t[drop][0]) if drop.any() else None
    low = after & (res["f"] < 0.9)
    m["f_first_below_0.9pu_s"] = float(t[low][0]) if low.any() else None
    return m


# ------------------------------------------------------------------------------------------
# Least pitch offset (beyond the thesis)
# ------------------------------------------------------------------------------------------
class _OffsetEvaluator:
    """Runs the Sec. 7.2.3 case at a given beta0 (motor loading re-matched), memoised."""

    def __init__(self, wind, t_end: float, regulator: str = "f-reg",
                 load: str = "constant-torque"):
        self.wind = _window(wind, t_end)
        self.t_end = t_end
        self.asm = build_black_start(TurbineConfig(farm=False), regulator=regulator)
        self.load = load
        self.cache: dict[float, dict[str, Any]] = {}

    def __call__(self, beta0: float) -> dict[str, Any]:
        key = round(float(beta0), 9)
        if key in self.cache:
            return self.cache[key]
        prm = {"pitch_beta0": key, **load_params(self.load), **SWING_SG}
        row: dict[str, Any] = {"beta0_deg": key}
        try:
            t_load0 = matched_load_torque(self.asm, V_CONSTANT, prm)
            p_match = deloaded_power_MW(self.asm, V_CONSTANT, prm)
            res = simulate(self.asm, black_start_inputs(self.wind, t_load0, self.t_end),
                           self.t_end, params=prm)
        except ParameterError as exc:  # no operating point (e.g. no power left)
            row.update({"status": "no operating point", "message": str(exc), "f_min_Hz": None,
                        "f_max_Hz": None})
            self.cache[key] = row
            return row
        after = res.t >= T_TRIP
        f_hz = res["f_Hz"][after]
        row.update({"status": res.status, "t_end_s": float(res.t[-1]),
                    "f_min_Hz": float(f_hz.min()), "f_max_Hz": float(f_hz.max()),
                    "P_matched_MW": p_match, "T_load0_pu": t_load0})
        self.cache[key] = row
        return row

    @staticmethod
    def passes(row: dict[str, Any], band: tuple[float, float]) -> bool:
        return (row["status"] == "ok" and row["f_min_Hz"] is not None
                and band[0] <= row["f_min_Hz"] and row["f_max_Hz"] <= band[1])


def least_pitch_offset(wind, band: tuple[float, float] = BAND_TIGHT, *,
                       t_end: float = FULL_T_END, beta_range: tuple[float, float] = (0.0, 16.0),
                       step: float = 1.0, tol: float = 0.05,
                       evaluator: _OffsetEvaluator | None = None) -> dict[str, Any]:
    """Smallest pitch offset beta0 [deg] that keeps the frequency inside ``band``.

    "Keeps" means: the run of the Sec. 7.2.3 case (f-reg, the fluctuating ``wind``, trip at
    45 s, 10 % load-torque ramp 100-125 s, motor loading re-matched for every beta0 to the
    deloaded turbine's steady power at 9.6 m/s) ends without a monitor firing, and every
    output sample (0.1 s) of the bus frequency from the trip to ``t_end`` lies inside
    ``band``.

    Search: the grid ``beta_range`` in steps of ``step``, then bisection between the last
    failing and the first passing grid point down to ``tol``.  Bisection assumes the pass/
    fail outcome is monotonic between those two points; ``monotone_above`` reports whether
    every grid point above the first passing one passes too.

    Parameters
    ----------
    wind : tuple of numpy.ndarray
        ``(t, v)`` [s, m/s].
    band : tuple of float
        The frequency band [Hz].
    t_end : float
        Length of each run [s].
    beta_range : tuple of float
        The grid's first and last offset [deg].
    step : float
        The grid's step [deg].
    tol : float
        The bisection's tolerance [deg].
    evaluator : _OffsetEvaluator, optional
        Runs shared between bands (the same wind and load).

    Returns
    -------
    dict
        The criterion, ``found`` and the least offset ``beta0_deg`` [deg] (None if no
        offset in the range passes) with its frequency extremes [Hz], ``monotone_above``,
        and every evaluation.

    Raises
    ------
    ParameterError
        If the range, step or tolerance is not a positive interval.
    """
    ev = evaluator or _OffsetEvaluator(wind, t_end)
    lo_b, hi_b = beta_range
    if not (hi_b > lo_b and step > 0 and tol > 0):
        raise ParameterError(f"least_pitch_offset: bad range {beta_range!r}, step {step!r}, "
                             f"tol {tol!r}")
    grid = list(np.round(np.arange(lo_b, hi_b + 1e-9, step), 9))
    rows = [ev(b) for b in grid]
    ok = [ev.passes(r, band) for r in rows]
    out: dict[str, Any] = {
        "band_Hz": list(band), "criterion": "no monitor fired and the bus frequency inside the "
        f"band at every 0.1-s sample from the trip ({T_TRIP:g} s) to the end ({t_end:g} s); "
        "motor loading re-matched for every beta0 to the deloaded steady power at "
        f"{V_CONSTANT:g} m/s",
        "beta_range_deg": [lo_b, hi_b], "grid_step_deg": step, "tol_deg": tol,
    }
    if not any(ok):
        out.update({"found": False, "beta0_deg": None, "monotone_above": None})
    else:
        k = ok.index(True)
        out["monotone_above"] = all(ok[k:])
        if k == 0:
            out.update({"found": True, "beta0_deg": grid[0], "note": "passes at the lower "
                        "end of the range"})
        else:
            a, b = grid[k - 1], grid[k]
            while b - a > tol:
                mid = 0.5 * (a + b)
                if ev.passes(ev(mid), band):
                    b = mid
                else:
                    a = mid
            out.update({"found": True, "beta0_deg": float(b), "last_failing_deg": float(a)})
        best = ev(out["beta0_deg"])
        out.update({"f_min_Hz": best["f_min_Hz"], "f_max_Hz": best["f_max_Hz"],
                    "P_matched_MW": best.get("P_matched_MW")})
    out["evaluations"] = sorted(ev.cache.values(), key=lambda r: r["beta0_deg"])
    return out
