"""Chapter 7: black start with an induction-motor load (Sec. 7.1-7.2.4, Figs. 7.2-7.7).

Reproduces the three cases of Sec. 7.2 on the system of Fig. 7.1 (one 3 MW turbine, an SG
that trips at 45 s, a 3 MVA induction motor whose load torque is ramped down 10 % between
100 and 125 s):

* 7.2.1 -- unregulated turbine (MPPT), constant 9.6 m/s (1.83 MW): Figs. 7.3, 7.4, 7.5;
* 7.2.2 -- with f-reg, constant 9.6 m/s: Fig. 7.6;
* 7.2.3 -- with f-reg, fluctuating wind, pitch offset beta0 = 6.0 deg, the motor loading
  "adjusted to correspond to the declined power generation of the wind turbine": matched to
  the deloaded turbine's steady power at 9.6 m/s (1.49 MW instead of 1.83 MW): Fig. 7.7;
  the ride-through claim is judged over an ensemble of seeded wind series
  (:func:`ride_through_ensemble`: the share that reaches 160 s without a monitor firing);

and, beyond the thesis, the least pitch offset that keeps the frequency within +-1 %
(49.5-50.5 Hz) and within the 47.5-51.5 Hz survival band under the fluctuating wind
(:func:`least_pitch_offset`).  Writes PNG figures and ``summary.json`` to
``<out>/ch7/``; :func:`report_section` renders the summary as a markdown section.

Fluctuating wind: the thesis uses its normal series "not filtered according to the
aggregated wind farm model" (Sec. 7.2.3), i.e. with the rotor filter only.  The figure
trace: ``wtcontrol.models.wind.reference_series("normal_turbine")`` (or the CSV
``wtcontrol/data/wind_normal_turbine.csv``; rotor filter, no farm filter), the first 300 s
multiplied by one constant (1.117) so that their mean is 9.6 m/s, the operating level of
the constant-wind cases; the report states the factor.  The ensemble: the same synthesis
(NTM class A, rotor filter only) at mean 9.6 m/s, one series per seed, not scaled.  Quick
runs use the first 200 s of the scaled series and a few seeds.  A seeded stand-in
(:func:`stand_in_wind`) can be passed instead of the reference series.

Motor load: constant torque as in the thesis (Sec. 7.2.1), or a fan-type load T ~ omega^2
(``load="fan"``, beyond the thesis; :data:`wtcontrol.models.blackstart.LOAD_TYPES`).

Run: ``python wtcontrol/studies/ch7_black_start.py [--quick] [--out results]``.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from wtcontrol.core.params import ParameterError
from wtcontrol.core.signals import F_NOMINAL_HZ
from wtcontrol.models.blackstart import (
    LOAD_TYPES,
    RAMP,
    RAMP_FRACTION,
    T_TRIP,
    V_CONSTANT,
    black_start_inputs,
    build_black_start,
    load_params,
    matched_load_torque,
    torque_for_power,
)
from wtcontrol.models.plants.motor import MotorParams, slip_for_torque, torque_speed_curve
from wtcontrol.models.plants.syncgen import RelayParams, SyncGenParams
from wtcontrol.models.turbine import Assembly, TurbineConfig
from wtcontrol.plotting import save_figure
from wtcontrol.runtime.files import to_jsonable, write_json_atomic, write_text_atomic
from wtcontrol.simulation.run import Result, simulate
from wtcontrol.studies.claims import CLAIM_KINDS
from wtcontrol.studies.formatting import fixed

__all__ = [
    "main",
    "report_section",
    "least_pitch_offset",
    "match_load_at_trip",
    "fluctuating_wind",
    "stand_in_wind",
    "run_case",
    "ride_through_ensemble",
    "case_metrics",
    "CASES",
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
    """A seeded stand-in for the normal turbine series: random-phase synthesis from a Kaimal
    spectrum (L = 340 m, IEC 61400-1), mean ``mean`` [m/s], turbulence intensity ``ti``."""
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
    """The Sec. 7.2.3 wind: ``wind`` (a WindSeries or ``(t, v)``; default the reference
    normal turbine series) on [0, ``window``] s, multiplied so that its mean there is
    ``mean`` [m/s].  Returns ``((t, v), info)``."""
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
    the torque at which the motor draws it (:func:`~wtcontrol.models.blackstart.torque_for_power`)
    and repeat until |P_sg(t_trip)| < ``tol_MW``.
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
    """The turbine's steady power [MW] at constant wind ``v`` with its pitch offset."""
    from wtcontrol.models.turbine import turbine_equilibrium

    prm = asm.check_params(params)
    _, op = turbine_equilibrium(v, prm, asm.meta["regulator"], f=1.0, as_dict=True)
    return float(op["P_g"] * prm["base_wt_MVA"])


def run_case(spec: CaseSpec, wind: tuple[np.ndarray, np.ndarray] | None, t_end: float,
             asm: Assembly | None = None, load: str = "constant-torque",
             load_match: str = "deloaded") -> tuple[Result, dict[str, Any]]:
    """Simulate one case of Sec. 7.2 for ``t_end`` seconds; returns the result and its
    metrics (:func:`case_metrics`).

    ``load``: a key of :data:`~wtcontrol.models.blackstart.LOAD_TYPES`.  ``load_match`` (fluctuating
    case): ``"deloaded"`` (the thesis's: the motor draws the deloaded turbine's steady power
    at 9.6 m/s) or ``"trip"`` (the turbine's power at the trip, :func:`match_load_at_trip`).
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
    :func:`wtcontrol.models.wind.synthesise` with ``farm=False``: the rotor filter only, as the
    thesis's "not filtered according to the aggregated wind farm model"), at mean parameter
    ``v_mean`` [m/s], not rescaled.  Set-up of the thesis: f-reg, ``beta0`` [deg], the motor
    (``load``) matched to the deloaded steady power at ``v_mean``, SG trip at 45 s, 10 %
    torque ramp from 100 s.  A seed *rides through* when the run reaches ``t_end`` (160 s,
    Fig. 7.7) without a monitor firing (frequency collapse: relay below 0.8 pu; motor or
    turbine stall).  Before the trip the SG carries the difference (:data:`SWING_SG`); a
    seed that still has no initial operating point is listed and not counted.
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
    """Frequency excursions, motor speed, powers and pitch of one black-start run."""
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
    """Smallest pitch offset beta0 [deg] that keeps the frequency inside ``band`` [Hz].

    "Keeps" means: the run of the Sec. 7.2.3 case (f-reg, the fluctuating ``wind``, trip at
    45 s, 10 % load-torque ramp 100-125 s, motor loading re-matched for every beta0 to the
    deloaded turbine's steady power at 9.6 m/s) ends without a monitor firing, and every output sample
    (0.1 s) of the bus frequency from the trip to ``t_end`` lies inside ``band``.

    Search: the grid ``beta_range`` in steps of ``step``, then bisection between the last
    failing and the first passing grid point down to ``tol``.  Bisection assumes the pass/
    fail outcome is monotonic between those two points; ``monotone_above`` reports whether
    every grid point above the first passing one passes too.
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


# ------------------------------------------------------------------------------------------
# Claims (Sec. 7.2.1-7.2.4)
# ------------------------------------------------------------------------------------------
def claims(cases: dict[str, dict[str, Any]], offsets: dict[str, Any],
           ensemble: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """The Ch. 7 statements as rows {claim, thesis, ours, holds, note, kind, values, rule}
    (:mod:`wtcontrol.studies.claims`).  The 7.2.3
    statements are judged on the ride-through ``ensemble`` when given (else on the one
    reference trace)."""
    c1, c2, c3 = cases["7.2.1"], cases["7.2.2"], cases["7.2.3"]
    rows = []

    def row(claim, thesis, ours, holds, note="", kind="validation", values=None, rule=None):
        if kind not in CLAIM_KINDS:
            raise ValueError(f"claim kind {kind!r}; choose one of {sorted(CLAIM_KINDS)}")
        rows.append({"claim": claim, "thesis": thesis, "ours": ours, "holds": bool(holds),
                     "note": note, "kind": kind, "values": dict(values or {}), "rule": rule})

    at_ramp = c1["f_at_ramp_start_Hz"] is not None
    dev45 = abs(c1["f_at_ramp_start_Hz"] - 50) if at_ramp else \
        max(abs(c1["f_before_trip_max_Hz"] - 50), abs(c1["f_after_trip_min_Hz"] - 50))
    row("Matched motor loading makes the trip smooth: the SG carries ~0 MW before 45 s "
        "(Sec. 7.2)", "load torque matched to 1.83 MW; spikes at 45 s only from the "
        "electromagnetic trip transient",
        f"P_sg(45 s) = {fixed(c1['P_sg_at_trip_MW'], 4, 'MW')}; "
        + (f"f at 100 s = {fixed(c1['f_at_ramp_start_Hz'], 4, 'Hz')}" if at_ramp else
           f"largest |f - 50 Hz| around the trip {fixed(dev45, 4, 'Hz')}"),
        abs(c1["P_sg_at_trip_MW"]) < 0.01 and dev45 < 0.01,
        "no electromagnetic transients in this active-power model, so no spikes; true by "
        "construction: the load torque is matched to the turbine's power at the trip",
        kind="consistency",
        values={"p_sg": c1["P_sg_at_trip_MW"],
                **({"f100": c1["f_at_ramp_start_Hz"]} if at_ramp else {"dev": dev45})},
        rule=("abs(p_sg) < 0.01 and abs(f100 - 50) < 0.01" if at_ramp
              else "abs(p_sg) < 0.01 and dev < 0.01"))
    up = (c1["f_at_end_Hz"] or 0) - (c1["f_at_ramp_start_Hz"] or 0)
    row("Load-torque decrease raises the frequency without control (7.2.1)",
        "yes: 'an undesired increase in the system frequency' (Fig. 7.3)",
        f"{fixed(c1['f_at_ramp_start_Hz'], 3)} -> {fixed(c1['f_at_end_Hz'], 3)} Hz; run "
        f"{c1['status']}",
        c1["status"] == "ok" and up > 0.05,
        "constant turbine power, constant-torque load: omega_m rises by ~1/0.9; holds if the "
        "run ends ok and f rises by more than 0.05 Hz",
        values={"f0": c1["f_at_ramp_start_Hz"], "f1": c1["f_at_end_Hz"],
                "status": c1["status"]},
        rule="status == 'ok' and f0 is not None and f1 is not None and f1 - f0 > 0.05")
    p_chg = None
    if c1["P_motor_at_end_MW"] is not None and c1["P_motor_at_ramp_start_MW"]:
        p_chg = c1["P_motor_at_end_MW"] / c1["P_motor_at_ramp_start_MW"] - 1.0
    row("Without control the motor power stays constant while its speed rises and its "
        "torque falls (7.2.1)", "yes: 'the product of the torque and speed, being power, "
        "remains constant'",
        f"P_motor {fixed(c1['P_motor_at_ramp_start_MW'], 4)} -> "
        f"{fixed(c1['P_motor_at_end_MW'], 4)} MW ({fixed(None if p_chg is None else p_chg * 100, 3)}"
        f" %), omega_m {fixed(c1['omega_m_at_ramp_start_pu'], 4)} -> "
        f"{fixed(c1['omega_m_at_end_pu'], 4)} pu, T_e {fixed(c1['T_motor_at_ramp_start_pu'], 3)}"
        f" -> {fixed(c1['T_motor_at_end_pu'], 3)} pu",
        p_chg is not None and abs(p_chg) < 0.005
        and c1["omega_m_at_end_pu"] > c1["omega_m_at_ramp_start_pu"]
        and c1["T_motor_at_end_pu"] < c1["T_motor_at_ramp_start_pu"],
        "holds if P_motor changes by less than 0.5 %, omega_m rises and T_e falls; with the "
        "turbine's power constant the motor's follows by the power balance (consistency)",
        kind="consistency",
        values={"dp": None if p_chg is None else p_chg * 100,
                "w0": c1["omega_m_at_ramp_start_pu"], "w1": c1["omega_m_at_end_pu"],
                "t0": c1["T_motor_at_ramp_start_pu"], "t1": c1["T_motor_at_end_pu"]},
        rule="dp is not None and abs(dp) < 0.5 and w1 > w0 and t1 < t0")
    row("The motor stays subsynchronous (motoring) before and after the torque change "
        "(7.2.1)", "yes", f"slip after the trip {fixed(c1['slip_after_trip_min'], 4)} - "
        f"{fixed(c1['slip_after_trip_max'], 4)}", c1["slip_after_trip_min"] > 0,
        "smallest slip after the trip > 0", values={"s": c1["slip_after_trip_min"]},
        rule="s > 0")
    e1, e2 = c1["ramp_excursion_max_Hz"], c2["ramp_excursion_max_Hz"]
    row("f-reg limits the frequency excursion vs no control (7.2.2)",
        "yes: 'the system frequency deviation is less than in the unregulated case'",
        f"max abs(f - f(100 s)): MPPT {fixed(e1, 3)} Hz, f-reg {fixed(e2, 3)} Hz",
        e1 is not None and e2 is not None and e2 < e1, "smaller excursion with f-reg",
        values={"e1": e1, "e2": e2}, rule="e1 is not None and e2 is not None and e2 < e1")
    row("With f-reg the turbine power falls during the ramp, through the pitch rising "
        "(7.2.2)", "yes (Fig. 7.6)",
        f"P_wind {fixed(c2['P_wind_at_ramp_start_MW'], 3)} -> {fixed(c2['P_wind_at_end_MW'], 3)}"
        f" MW, pitch {fixed(c2['beta_at_ramp_start_deg'], 2)} -> "
        f"{fixed(c2['beta_at_end_deg'], 2)} deg; run {c2['status']}",
        c2["status"] == "ok" and c2["P_wind_at_end_MW"] < c2["P_wind_at_ramp_start_MW"]
        and c2["beta_at_end_deg"] > c2["beta_at_ramp_start_deg"] + 0.5,
        "holds if the run ends ok, P_wind falls and the pitch rises by more than 0.5 deg",
        values={"status": c2["status"], "p0": c2["P_wind_at_ramp_start_MW"],
                "p1": c2["P_wind_at_end_MW"], "b0": c2["beta_at_ramp_start_deg"],
                "b1": c2["beta_at_end_deg"]},
        rule="status == 'ok' and p1 < p0 and b1 > b0 + 0.5")
    ts = c2["settled_after_s"]
    row("With f-reg a new steady state is reached soon after the ramp ends (7.2.2)",
        "yes: 'after approximately 125 seconds'",
        f"within 0.05 Hz of the final value from {fixed(ts, 1)} s (ramp ends at "
        f"{RAMP[1]:g} s)", ts is not None and ts <= RAMP[1] + 25.0,
        "f-reg is a proportional droop: the frequency settles above 50 Hz; holds if settled "
        "within 25 s of the ramp's end", values={"ts": ts, "ramp_end": float(RAMP[1])},
        rule="ts is not None and ts <= ramp_end + 25.0")
    fmin3 = c3["f_after_trip_min_Hz"]
    p_m = c3["load_matching"].get("P_matched_MW")
    setup = (f"motor matched to the deloaded power {fixed(p_m, 2, 'MW')} at {V_CONSTANT:g} m/s; "
             f"P_sg at the trip {fixed(c3['P_sg_at_trip_MW'], 2, 'MW')} in the reference trace")
    ref = (f"reference trace: min f {fixed(fmin3, 2)} Hz, {c3['status']}"
           + (f" at {fixed(c3['events'][-1]['t'], 1)} s" if c3["events"] else "")
           + f" (wind {fixed(c3['wind_at_trip_ms'], 1)} -> "
           f"{fixed(c3['wind_min_15s_after_trip_ms'], 1)} m/s within 15 s of the trip)")
    if ensemble and ensemble["n"]:
        n = ensemble["n"]
        dip, k = ensemble["dips_below_0.9pu"], ensemble["ride_through"]
        row("Fluctuating wind with beta0 = 6 deg drives the frequency below 0.9 pu (7.2.3)",
            "yes: 'drop to less than 0.9 pu'",
            f"{dip}/{n} seeds dip below 0.9 pu; {ref}", dip / n >= RIDE_THROUGH_MAJORITY,
            f"judged over {n} seeded series ({ensemble['wind']}); holds if at least "
            f"{RIDE_THROUGH_MAJORITY:.0%} of them (chosen); {setup}",
            values={"dip": dip, "n": n},
            rule=f"dip / n >= {RIDE_THROUGH_MAJORITY!r}")
        row("With beta0 = 6 deg the system rides through the fluctuating wind without a "
            "collapse (7.2.3)", "yes, implicitly: Fig. 7.7 runs on past 160 s, with f below "
            "0.9 pu at times",
            f"{k}/{n} seeds ride through to {ensemble['t_end_s']:g} s "
            f"({k / n:.0%}; {ensemble['dip_and_ride_through']} of them after a dip below "
            f"0.9 pu); {ref}", k / n >= RIDE_THROUGH_MAJORITY,
            f"rides through = no monitor fired (relay below 0.8 pu, stalls) before "
            f"{ensemble['t_end_s']:g} s; holds if at least {RIDE_THROUGH_MAJORITY:.0%} of the "
            f"seeds (chosen); constant-torque load; {setup}"
            + (f"; {ensemble['excluded_no_operating_point']} seed(s) without an initial "
               "operating point not counted" if ensemble["excluded_no_operating_point"] else ""),
            values={"k": k, "n": n}, rule=f"k / n >= {RIDE_THROUGH_MAJORITY!r}")
    else:
        row("Fluctuating wind with beta0 = 6 deg drives the frequency below 0.9 pu (7.2.3)",
            "yes: 'drop to less than 0.9 pu'", f"{ref}; 0.9 pu = {0.9 * F_NOMINAL_HZ:g} Hz",
            fmin3 < 0.9 * F_NOMINAL_HZ, f"one trace only; {setup}",
            values={"fmin": fmin3}, rule=f"fmin < {0.9 * F_NOMINAL_HZ!r}")
        row("With beta0 = 6 deg the system rides through the fluctuating wind without a "
            "collapse (7.2.3)", "yes, implicitly: Fig. 7.7 runs on past 160 s, with f below "
            "0.9 pu at times", f"{c3['status']}, run ends at {fixed(c3['t_end_s'], 1)} s "
            f"(needs {RIDE_THROUGH_S:g} s)",
            c3["status"] == "ok" and c3["t_end_s"] >= RIDE_THROUGH_S,
            f"one trace only; holds if the run reaches {RIDE_THROUGH_S:g} s ok; {setup}",
            values={"status": c3["status"], "t_end": c3["t_end_s"],
                    "t_need": float(RIDE_THROUGH_S)},
            rule="status == 'ok' and t_end >= t_need")
    tz = c3["pitch_first_zero_after_trip_s"]
    row("The pitch decreases rapidly to zero after the trip under fluctuating wind (7.2.3)",
        "yes; down to zero between 85 and 160 s", f"first zero at {fixed(tz, 1)} s; zero "
        f"intervals {c3['pitch_zero_intervals_s'][:4]}", tz is not None,
        "different wind series: times differ; holds if the pitch reaches zero",
        values={"tz": tz}, rule="tz is not None")
    td = c3["f_first_below_0.98pu_s"]
    row("The large frequency drop starts when the blades are completely unpitched (7.2.3)",
        "yes: both at ~85 s", f"pitch zero at {fixed(tz, 1)} s, f < 0.98 pu at {fixed(td, 1)} s",
        tz is not None and td is not None and tz - 1.0 <= td <= tz + 10.0,
        "holds if the drop starts between 1 s before and 10 s after the pitch reaches zero",
        values={"tz": tz, "td": td},
        rule="tz is not None and td is not None and tz - 1.0 <= td <= tz + 10.0")
    surv, tight = offsets.get("survival"), offsets.get("tight")
    if surv is not None and tight is not None:
        row("A larger deloading could mitigate the frequency deviation (7.2.3)",
            "'possibly'", f"least beta0 for 47.5-51.5 Hz: "
            f"{fixed(surv['beta0_deg'] if surv['found'] else None, 2)} deg (the thesis's "
            f"{BETA0_FLUCT:g} deg); for 49.5-50.5 Hz: "
            f"{fixed(tight['beta0_deg'] if tight['found'] else None, 2)} deg",
            bool(surv["found"]) and (surv["beta0_deg"] or 0) > BETA0_FLUCT,
            "beyond the thesis: bisection over beta0 (least_pitch_offset); holds if an offset "
            f"above {BETA0_FLUCT:g} deg keeps 47.5-51.5 Hz",
            values={"b": surv["beta0_deg"] if surv["found"] else None,
                    "b_thesis": float(BETA0_FLUCT)},
            rule="b is not None and b > b_thesis")
        if tight["found"]:
            ours = (f"at the least offset for +-1 % ({fixed(tight['beta0_deg'], 2)} deg, the "
                    f"thesis's {BETA0_FLUCT:g} deg) the "
                    f"turbine gives {fixed(tight.get('P_matched_MW'), 2)} MW at {V_CONSTANT:g} "
                    f"m/s vs {fixed(c3['load_matching'].get('P_matched_MW'), 2)} MW at 6 deg")
            vals = {"b": tight["beta0_deg"], "b_thesis": float(BETA0_FLUCT)}
            rule = "b is not None and b > b_thesis"
        else:
            ours = (f"no offset up to {tight['beta_range_deg'][1]:g} deg keeps +-1 %; "
                    f"{fixed(c3['load_matching'].get('P_matched_MW'), 2)} MW at 6 deg")
            vals = {"none": "no offset"}
            rule = "none == 'no offset'"
        row("Fluctuating wind demands a large power reserve (7.2.4, Ch. 8)", "yes", ours,
            not tight["found"] or (tight["beta0_deg"] or 0) > BETA0_FLUCT,
            "holds when more than the thesis's 6 deg, or no offset at all, is needed",
            values=vals, rule=rule)
    return rows


# ------------------------------------------------------------------------------------------
# Figures
# ------------------------------------------------------------------------------------------
def _tidy(ax, min_span: float) -> None:
    """No offset notation, and at least ``min_span`` of y range (flat traces stay flat)."""
    ax.ticklabel_format(axis="y", useOffset=False)
    lo, hi = ax.get_ylim()
    if hi - lo < min_span:
        c = 0.5 * (lo + hi)
        ax.set_ylim(c - 0.5 * min_span, c + 0.5 * min_span)


def _mark_events(ax, res: Result) -> list:
    """The SG trip, the load-torque ramp and a failure, each a labelled line, drawn only
    inside the run; the time axis ends where the run ends.  Returns the lines (legend)."""
    from matplotlib.lines import Line2D

    t0, t1 = float(res.t[0]), float(res.t[-1])
    handles = []
    if t0 <= T_TRIP <= t1:
        ax.axvline(T_TRIP, color="0.45", lw=0.9, ls="--")
        handles.append(Line2D([], [], color="0.45", lw=0.9, ls="--",
                              label=f"SG trip ({T_TRIP:g} s)"))
    ramp = [tt for tt in RAMP if t0 <= tt <= t1]
    for tt in ramp:
        ax.axvline(tt, color="tab:purple", lw=0.9, ls=":")
    if ramp:
        handles.append(Line2D([], [], color="tab:purple", lw=0.9, ls=":",
                              label=f"load torque ramp −{RAMP_FRACTION:.0%} "
                                    f"({RAMP[0]:g}–{RAMP[1]:g} s)"))
    if not res.ok and res.events:
        te = res.events[-1]["t"]
        ax.axvline(te, color="tab:red", lw=0.9)
        handles.append(Line2D([], [], color="tab:red", lw=0.9,
                              label=f"{res.status} at {te:.1f} s"))
    ax.set_xlim(t0, t1)
    return handles


def _event_legend(fig, handles) -> None:
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8,
                   frameon=False)


def fig_grid(res: Result, title: str) -> Figure:
    """Figs. 7.3, 7.6, 7.7: grid frequency, wind-turbine power and pitch angle."""
    fig = Figure(figsize=(7, 7.4), layout="constrained")
    ax = fig.subplots(3, 1, sharex=True)
    ax[0].plot(res.t, res["f_Hz"])
    ax[0].set_ylabel("grid frequency f [Hz]")
    ax[1].plot(res.t, res["P_wind"])
    ax[1].set_ylabel("turbine power P_wind [MW]")
    ax[2].plot(res.t, res["beta"])
    ax[2].set_ylabel("pitch angle β [deg]")
    ax[2].set_xlabel("time [s]")
    handles = []
    for a, span in zip(ax, (0.2, 0.1, 1.0), strict=True):
        handles = _mark_events(a, res)
        _tidy(a, span)
        a.grid(alpha=0.3)
    _event_legend(fig, handles)
    note = "" if res.ok else f" -- {res.status} at {res.events[-1]['t']:.1f} s"
    fig.suptitle(title + note)
    return fig


def fig_motor(res: Result, title: str) -> Figure:
    """Fig. 7.4: induction-machine power (absorbed, plotted negative), speed and torque."""
    fig = Figure(figsize=(7, 7.6), layout="constrained")
    ax = fig.subplots(3, 1, sharex=True)
    ax[0].plot(res.t, -res["P_motor"])
    ax[0].set_ylabel("motor power [MW]\n(absorbed < 0)")
    ax[1].plot(res.t, res["omega_m"], color="C0", label="motor speed ω_m")
    ax[1].plot(res.t, res["f"], color="C1", ls="--", label="grid frequency f", lw=0.9)
    ax[1].set_ylabel("speed, frequency [pu]")
    ax[1].legend(loc="lower left", fontsize=8, ncol=2, framealpha=0.9)
    ax[2].plot(res.t, res["T_motor"], color="C0", label="electrical torque T_e")
    ax[2].plot(res.t, res["T_load"], color="C2", ls="--", label="load torque T_load", lw=0.9)
    ax[2].set_ylabel("torque [pu]")
    ax[2].legend(loc="lower left", fontsize=8, ncol=2, framealpha=0.9)
    ax[2].set_xlabel("time [s]")
    handles = []
    for a, span in zip(ax, (0.1, 0.01, 0.02), strict=True):
        handles = _mark_events(a, res)
        _tidy(a, span)
        a.grid(alpha=0.3)
    for a in ax[1:]:  # room below the traces for the legend
        lo, hi = a.get_ylim()
        a.set_ylim(lo - 0.35 * (hi - lo), hi)
    _event_legend(fig, handles)
    fig.suptitle(title + " (|V| held at 1 pu: voltage not modelled)")
    return fig


def fig_powers(res: Result, title: str) -> Figure:
    """Fig. 7.5: active power of the SG and of the wind turbine (reactive not modelled)."""
    fig = Figure(figsize=(7, 4.4), layout="constrained")
    ax = fig.subplots()
    ax.plot(res.t, res["P_sg"], color="C0", label="synchronous generator P_sg")
    ax.plot(res.t, res["P_wind"], color="C1", ls="--", label="wind turbine P_wind")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("active power [MW]")
    handles = _mark_events(ax, res)
    _tidy(ax, 0.1)
    ax.grid(alpha=0.3)
    h, _ = ax.get_legend_handles_labels()
    _event_legend(fig, h + handles)
    fig.suptitle(title)
    return fig


def fig_compare(results: dict[str, Result]) -> Figure:
    """Frequency of 7.2.1 against 7.2.2 (cf. Figs. 7.3 and 7.6)."""
    fig = Figure(figsize=(7, 4.4), layout="constrained")
    ax = fig.subplots()
    for (key, label), ls in zip((("7.2.1", "MPPT (7.2.1)"), ("7.2.2", "f-reg (7.2.2)")),
                                ("-", "--"), strict=True):
        ax.plot(results[key].t, results[key]["f_Hz"], ls=ls, label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("grid frequency f [Hz]")
    handles = _mark_events(ax, results["7.2.1"])
    ax.set_xlim(0.0, max(float(r.t[-1]) for k, r in results.items() if k in ("7.2.1", "7.2.2")))
    ax.grid(alpha=0.3)
    h, _ = ax.get_legend_handles_labels()
    _event_legend(fig, h + handles)
    return fig


#: markers of the operating points in Fig. 7.2 (distinct, so coinciding points stay visible)
_OP_MARKERS = (("o", 9, "none"), ("s", 6, None), ("^", 7, None), ("D", 5, None))


def fig_torque_speed(mp: MotorParams, ops: list[tuple[str, float]]) -> Figure:
    """Fig. 7.2: torque-speed curve of the motor, and a zoom on the operating points (they
    lie within a few per cent of synchronous speed)."""
    c = torque_speed_curve(mp)
    fig = Figure(figsize=(10, 4.4), layout="constrained")
    ax, az = fig.subplots(1, 2, width_ratios=(1.5, 1))
    pts = []
    for label, t_load in ops:
        s = slip_for_torque(t_load, 1.0, mp.circuit, mp.load_exp)
        pts.append((label, 1 - s, t_load))
    for a in (ax, az):
        a.plot(c["omega_m"], c["T_e"], color="0.2", label="electrical torque T_e "
               "(f = 1 pu, |V| = 1 pu)")
        for (label, w_m, t_load), (mk, ms, fc), col in zip(pts, _OP_MARKERS,
                                                           ("C0", "C1", "C2", "C3"),
                                                           strict=False):
            a.plot([w_m], [t_load], mk, ms=ms, color=col, mfc=fc or col, mew=1.5, ls="",
                   label=f"{label}: T_load = {t_load:.3f} pu at ω_m = {w_m:.4f} pu")
        a.set_xlabel("motor speed ω_m [pu]")
        a.set_ylabel("torque [pu]")
        a.grid(alpha=0.3)
    w_all = [p[1] for p in pts]
    w_lo, w_hi = min(w_all) - 0.002, max(w_all) + 0.002
    t_all = [p[2] for p in pts]
    az.set_xlim(w_lo, w_hi)
    az.set_ylim(min(t_all) - 0.15, max(t_all) + 0.15)
    az.set_title("operating points (zoom)", fontsize=9)
    ax.set_title("torque-speed curve", fontsize=9)
    ax.axvspan(w_lo, w_hi, color="0.85", lw=0)
    h, lab = ax.get_legend_handles_labels()
    fig.legend(h, lab, loc="outside lower center", ncol=2, fontsize=8, frameon=False)
    return fig


def fig_least_offset(offsets: dict[str, Any]) -> Figure:
    """Post-trip frequency extremes against the pitch offset (the least-offset search)."""
    rows = [r for r in offsets["tight"]["evaluations"] if r.get("f_min_Hz") is not None]
    b = np.array([r["beta0_deg"] for r in rows])
    fig = Figure(figsize=(7, 4), layout="constrained")
    ax = fig.subplots()
    ax.plot(b, [r["f_min_Hz"] for r in rows], "v-", label="min f after the trip")
    ax.plot(b, [r["f_max_Hz"] for r in rows], "^-", label="max f after the trip")
    for band, ls in ((BAND_TIGHT, "--"), (BAND_SURVIVAL, ":")):
        for y in band:
            ax.axhline(y, color="0.5", ls=ls, lw=0.8)
    for key in ("tight", "survival"):
        if offsets[key]["found"]:
            ax.axvline(offsets[key]["beta0_deg"], color="tab:green", lw=0.8)
    ax.set_xlabel("pitch offset β0 [deg]")
    ax.set_ylabel("grid frequency after the trip [Hz]")
    ax.set_ylim(38, 64)
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    return fig


# ------------------------------------------------------------------------------------------
# Summary, report, main
# ------------------------------------------------------------------------------------------
#: the figures of the report, with their captions, grouped by what they support
FIGURE_CAPTIONS = {
    "fig_7_2_torque_speed.png": "Fig. 7.2 — the induction motor's torque-speed curve with the "
                                "load torque before and after the ramp and in 7.2.3: the "
                                "operating points the cases settle to.",
    "fig_7_3_grid_unregulated.png": "Fig. 7.3 — 7.2.1, unregulated turbine: bus frequency, "
                                    "turbine power and pitch; dashed: the SG trip, dotted: "
                                    "the load-torque ramp.",
    "fig_7_4_motor_unregulated.png": "Fig. 7.4 — 7.2.1: motor speed and torques.",
    "fig_7_5_powers_unregulated.png": "Fig. 7.5 — 7.2.1: SG and turbine power around the trip.",
    "fig_7_6_grid_freg.png": "Fig. 7.6 — 7.2.2, f-reg: bus frequency, turbine power and pitch.",
    "fig_7_6_motor_freg.png": "Fig. 7.6 (motor) — 7.2.2: motor speed and torques.",
    "fig_7_7_grid_fluctuating.png": "Fig. 7.7 — 7.2.3, f-reg in the fluctuating wind: bus "
                                    "frequency, turbine power and pitch.",
    "fig_7_7_motor_fluctuating.png": "Fig. 7.7 (motor) — 7.2.3: motor speed and torques.",
    "fig_7_7_powers_fluctuating.png": "Fig. 7.7 (powers) — 7.2.3: SG and turbine power.",
    "fig_compare_frequency.png": "The bus frequency of the three cases on one axis.",
    "fig_least_offset.png": "Least pitch offset under the fluctuating wind: frequency extremes "
                            "against β0, with the two bands.",
}
_CASE_FIGURES = ("fig_7_2_torque_speed.png", "fig_7_3_grid_unregulated.png",
                 "fig_7_4_motor_unregulated.png", "fig_7_5_powers_unregulated.png",
                 "fig_7_6_grid_freg.png", "fig_7_6_motor_freg.png",
                 "fig_7_7_grid_fluctuating.png", "fig_7_7_motor_fluctuating.png",
                 "fig_7_7_powers_fluctuating.png", "fig_compare_frequency.png")


def report_section(summary: dict[str, Any], prefix: str = "ch7/") -> str:
    """The Ch. 7 results as a markdown section for the main report, each figure beside the
    table or claim it supports (links ``prefix`` + file, relative to the report).

    Takes the summary (``summary.json``'s content) or what :func:`main` returns.
    """
    from wtcontrol.report import figure_md

    if "cases" not in summary and "summary" in summary:
        summary = summary["summary"]
    cs = summary["cases"]
    written = set(summary["figures"])

    def figs(names) -> list[str]:
        return [figure_md(f"{prefix}{n}", FIGURE_CAPTIONS.get(n, n)) for n in names
                if n in written]

    lines = [
        "## Black start with an induction-motor load (Ch. 7)",
        "",
        "One 3 MW turbine (3.075 MVA base), an SG that trips at 45 s and a 3 MVA induction "
        "motor (Krause's 2250 hp data, H = "
        f"{summary['parameters']['motor']['h']:g} s, {summary.get('load', 'constant-torque')} "
        "load) whose load torque falls 10 % between 100 and 125 s.  After the trip the bus "
        "frequency is solved exactly from P_motor(f, omega_m) = P_turbine.  Voltage and "
        "reactive power are not modelled (|V| = 1 pu).  Runs of "
        f"{summary['t_end_s']:g} s{' (quick mode)' if summary['quick'] else ''}.",
        "",
        "| case | status | f after trip min/max [Hz] | f at 100 s -> end [Hz] | "
        "ramp excursion [Hz] | omega_m 100 s -> end [pu] | P_wind 100 s -> end [MW] | "
        "pitch min/max after trip [deg] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for key in ("7.2.1", "7.2.2", "7.2.3"):
        c = cs[key]
        st = c["status"] + (f" at {c['events'][-1]['t']:.1f} s" if c["events"] else "")
        lines.append(
            f"| {key} {c['title']} | {st} | {fixed(c['f_after_trip_min_Hz'], 2)} / "
            f"{fixed(c['f_after_trip_max_Hz'], 2)} | {fixed(c['f_at_ramp_start_Hz'], 2)} -> "
            f"{fixed(c['f_at_end_Hz'], 2)} | {fixed(c['ramp_excursion_max_Hz'], 3)} | "
            f"{fixed(c['omega_m_at_ramp_start_pu'], 4)} -> {fixed(c['omega_m_at_end_pu'], 4)} | "
            f"{fixed(c['P_wind_at_ramp_start_MW'], 3)} -> {fixed(c['P_wind_at_end_MW'], 3)} | "
            f"{fixed(c['beta_after_trip_min_deg'], 2)} / {fixed(c['beta_after_trip_max_deg'], 2)} |")
    lines += [""] + figs(_CASE_FIGURES)
    val = [r for r in summary["claims"] if r.get("kind", "validation") == "validation"]
    lines += ["", f"Claims of Sec. 7.2 / 7.2.4 ({sum(r['holds'] for r in val)} of {len(val)} "
              "validation claims hold; consistency rows are shown, marked in the kind column, "
              "and not counted):", "",
              "| claim | kind | thesis | ours | holds | note |", "|---|---|---|---|---|---|"]
    for r in summary["claims"]:
        lines.append(f"| {r['claim']} | {r.get('kind', 'validation')} | {r['thesis']} | "
                     f"{r['ours']} | {'yes' if r['holds'] else 'no'} | {r['note']} |")
    w = summary["wind"]
    c3 = cs["7.2.3"]
    lines += ["", "Set-up of 7.2.3 (as the thesis describes it): beta0 = "
              f"{c3['beta0_deg']:g} deg, f-reg; motor loading matched to the deloaded "
              f"turbine's steady power at {V_CONSTANT:g} m/s, "
              f"{fixed(c3['load_matching'].get('P_matched_MW'), 2, 'MW')} (undeloaded 1.83 MW); "
              f"wind: {w['source']}, rotor filter only (no farm filter), **scaled by "
              f"{w['scale_factor']:.4f}** so that its mean over 0-{w['window_s']:g} s is "
              f"{w['mean_ms']:.2f} m/s."]
    ens = summary.get("ride_through", {})
    if ens:
        lines += ["", "Ride-through of 7.2.3 over seeded wind series (rotor filter only, mean "
                  f"parameter {V_CONSTANT:g} m/s, not scaled; to "
                  f"{next(iter(ens.values()))['t_end_s']:g} s):", "",
                  "| motor load | seeds | ride through | share | dip below 0.9 pu | "
                  "matched power [MW] |", "|---|---|---|---|---|---|"]
        for load, e in ens.items():
            lines.append(f"| {load} | {e['n']} | {e['ride_through']} | "
                         f"{fixed(e['share'], 2)} | {e['dips_below_0.9pu']} | "
                         f"{fixed(e['P_matched_MW'], 3)} |")
    lo = summary["least_pitch_offset"]
    lines += ["", "Least pitch offset under the fluctuating wind (beyond the thesis): "
              + lo["tight"]["criterion"] + ".", ""]
    for key, name in (("tight", "49.5-50.5 Hz (+-1 %)"), ("survival", "47.5-51.5 Hz")):
        r = lo[key]
        if r["found"]:
            lines.append(f"- {name}: beta0 = {r['beta0_deg']:.2f} deg (f {fixed(r['f_min_Hz'], 2)}"
                         f"-{fixed(r['f_max_Hz'], 2)} Hz; deloaded power at {V_CONSTANT:g} "
                         f"m/s {fixed(r['P_matched_MW'], 2)} MW; every grid point above "
                         f"passes: {'yes' if r['monotone_above'] else 'no'})")
        else:
            lines.append(f"- {name}: not found up to {r['beta_range_deg'][1]:g} deg")
    lines += [""] + figs(["fig_least_offset.png"])
    shown = set(_CASE_FIGURES) | {"fig_least_offset.png"}
    lines += figs([n for n in summary["figures"] if n not in shown])
    lines += [f"Wind of 7.2.3: {w['source']}; {w['note']} (std {w['std_ms']:.2f} m/s, "
              f"{w['min_ms']:.1f}-{w['max_ms']:.1f} m/s)."]
    return "\n".join(lines) + "\n"


def main(quick: bool = False, out: str | Path = "results", wind=None,
         load: str = "constant-torque", seeds=None) -> dict[str, Any]:
    """Run the three cases of Sec. 7.2 and the least-offset search; write ``<out>/ch7/``.

    Parameters
    ----------
    quick : bool
        Shorter runs (200 s) and a coarser offset search (2 deg grid, 0.25 deg tolerance).
    out : path
        Results root; figures and ``summary.json`` go to ``<out>/ch7/``.
    wind : WindSeries or (t, v), optional
        The fluctuating wind of 7.2.3 before scaling (default: the reference normal
        series without the farm filter).
    load : str
        Motor load of every case, a key of :data:`~wtcontrol.models.blackstart.LOAD_TYPES`
        ("constant-torque", the thesis's, or "fan"); the ride-through ensemble is run for
        every load type.
    seeds : sequence of int, optional
        Seeds of the ride-through ensemble (default :data:`ENSEMBLE_SEEDS`, quick
        :data:`QUICK_ENSEMBLE_SEEDS`).

    Returns ``{"summary": dict, "figures": {file name: Figure}, "report": str}``.
    """
    load_params(load)  # unknown load type: an error before any run
    t_end = QUICK_T_END if quick else FULL_T_END
    if seeds is None:
        seeds = QUICK_ENSEMBLE_SEEDS if quick else ENSEMBLE_SEEDS
    outdir = Path(out) / "ch7"
    outdir.mkdir(parents=True, exist_ok=True)
    fluct, wind_info = fluctuating_wind(wind, window=FULL_T_END)
    results: dict[str, Result] = {}
    metrics: dict[str, dict[str, Any]] = {}
    for spec in CASES:
        res, m = run_case(spec, fluct, t_end, load=load)
        results[spec.key], metrics[spec.key] = res, m
    ensembles = {ld: ride_through_ensemble(seeds, load=ld) for ld in LOAD_TYPES}
    ev = _OffsetEvaluator(fluct, t_end, load=load)
    search = {"step": 2.0, "tol": 0.25} if quick else {"step": 1.0, "tol": 0.05}
    offsets = {
        "tight": least_pitch_offset(fluct, BAND_TIGHT, t_end=t_end, evaluator=ev, **search),
        "survival": least_pitch_offset(fluct, BAND_SURVIVAL, t_end=t_end, evaluator=ev,
                                       **search),
    }
    mp = MotorParams()
    figures = {
        "fig_7_2_torque_speed.png": fig_torque_speed(
            mp, [("7.2.1/7.2.2 before ramp", metrics["7.2.1"]["T_load0_pu"]),
                 ("after ramp", metrics["7.2.1"]["T_load0_pu"] * (1 - RAMP_FRACTION)),
                 ("7.2.3", metrics["7.2.3"]["T_load0_pu"])]),
        "fig_7_3_grid_unregulated.png": fig_grid(results["7.2.1"], "7.2.1 " + CASES[0].title),
        "fig_7_4_motor_unregulated.png": fig_motor(results["7.2.1"], "7.2.1 motor"),
        "fig_7_5_powers_unregulated.png": fig_powers(results["7.2.1"], "7.2.1 SG and WT power"),
        "fig_7_6_grid_freg.png": fig_grid(results["7.2.2"], "7.2.2 " + CASES[1].title),
        "fig_7_6_motor_freg.png": fig_motor(results["7.2.2"], "7.2.2 motor"),
        "fig_7_7_grid_fluctuating.png": fig_grid(results["7.2.3"], "7.2.3 " + CASES[2].title),
        "fig_7_7_motor_fluctuating.png": fig_motor(results["7.2.3"], "7.2.3 motor"),
        "fig_7_7_powers_fluctuating.png": fig_powers(results["7.2.3"], "7.2.3 SG and WT power"),
        "fig_compare_frequency.png": fig_compare(results),
        "fig_least_offset.png": fig_least_offset(offsets),
    }
    for name, fig in figures.items():
        save_figure(fig, outdir / name)
    summary = {
        "study": "Ch. 7 black start with an induction-motor load (Sec. 7.1-7.2.4)",
        "quick": quick,
        "t_end_s": t_end,
        "events": {"t_trip_s": T_TRIP, "ramp_s": list(RAMP), "ramp_fraction": RAMP_FRACTION},
        "wind": wind_info,
        "load": load,
        "ride_through": ensembles,
        "parameters": {"motor": mp.as_dict(), "sg": SyncGenParams().as_dict(),
                       "relay": RelayParams().as_dict(),
                       "turbine_base_MVA": TurbineConfig(farm=False).turbine.s_base_MVA},
        "cases": metrics,
        "claims": claims(metrics, offsets, ensembles[load]),
        "least_pitch_offset": offsets,
        "figures": list(figures),
        "not_modelled": ["voltage and reactive power (|V| = 1 pu; the thesis's voltage drops "
                         "to ~0.9 pu at the trip)", "electromagnetic transients of the trip",
                         "transformer/line energisation", "motor flux dynamics (steady-state "
                         "equivalent circuit)"],
    }
    summary = to_jsonable(summary)
    write_json_atomic(outdir / "summary.json", summary)
    section = report_section(summary)
    write_text_atomic(outdir / "report_section.md", report_section(summary, prefix=""))
    return {"summary": summary, "figures": figures, "report": section}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default="results")
    args = ap.parse_args()
    main(quick=args.quick, out=args.out)
