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

Modules: :mod:`~wtcontrol.studies.ch7_black_start.compute` (cases, wind, runs, metrics,
ensemble, least offset), :mod:`~wtcontrol.studies.ch7_black_start.figures` and
:mod:`~wtcontrol.studies.ch7_black_start.report` (claims, captions, report section); every
public name is also imported here.

Run: ``wtcontrol blackstart [--quick] [--out results]``;
``wtcontrol reproduce`` runs it with the other studies.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from wtcontrol.models.blackstart import LOAD_TYPES, RAMP, RAMP_FRACTION, T_TRIP, load_params
from wtcontrol.models.plants.motor import MotorParams
from wtcontrol.models.plants.syncgen import RelayParams, SyncGenParams
from wtcontrol.models.turbine import TurbineConfig
from wtcontrol.plotting import save_figure
from wtcontrol.runtime.files import to_jsonable, write_json_atomic, write_text_atomic
from wtcontrol.simulation.run import Result

from .compute import (  # noqa: F401 - the study's names, re-exported
    BAND_SURVIVAL,
    BAND_TIGHT,
    BETA0_FLUCT,
    CASES,
    ENSEMBLE_SEEDS,
    FULL_T_END,
    PITCH_ZERO,
    QUICK_ENSEMBLE_SEEDS,
    QUICK_T_END,
    RIDE_THROUGH_MAJORITY,
    RIDE_THROUGH_S,
    SWING_SG,
    CaseSpec,
    _OffsetEvaluator,
    case_metrics,
    deloaded_power_MW,
    fluctuating_wind,
    least_pitch_offset,
    match_load_at_trip,
    ride_through_ensemble,
    run_case,
    stand_in_wind,
)
from .figures import (  # noqa: F401
    fig_compare,
    fig_grid,
    fig_least_offset,
    fig_motor,
    fig_powers,
    fig_torque_speed,
)
from .report import FIGURE_CAPTIONS, claims, report_section  # noqa: F401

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

    Returns
    -------
    dict
        ``summary`` (the study's summary, as written to ``summary.json``), ``figures``
        (file name to matplotlib Figure) and ``report`` (its Markdown section).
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
