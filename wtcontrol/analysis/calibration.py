"""The island's one declared calibration: T_w against the Sec. 6.3.1 nadir.

Knob
    The water starting time T_w of every hydro unit, with the governor gains recomputed by the
    rule they come from (:func:`wtcontrol.models.plants.hydro.kundur_gains`, M = 5.26 s).  Nothing else
    is tuned to the thesis's island results: the wind is fixed from its sources first
    (:data:`wtcontrol.models.wind.NORMAL_TURBULENCE`, the farm-scale field of
    :mod:`wtcontrol.models.wind.farm_scale`).
Anchor
    MPPT at the thesis's "0 deg" (beta0 = -1 deg, :data:`wtcontrol.runs.scenario.THESIS_OFFSETS`) in
    normal wind, 22 % island, 600 s, dips to about 49.6 Hz (thesis Sec. 6.3.1): here the
    *median* nadir over the 50 seeds 0-49 of the normal kind.
Method
    Brent's method on median_nadir(T_w) - 49.6 Hz over T_w in [1, 3] s, to 1 ms in T_w; each
    evaluation is 50 island runs on the fast path (~0.05 s each).
Result
    :data:`wtcontrol.models.plants.hydro.T_W_CALIBRATED` (the default T_w) and :data:`RESULT`.

The reference series are then chosen to be representative, not for their events: the seed
whose MPPT "0 deg" nadir at the calibrated T_w is the 50-seed median (of the two middle seeds
of 50, the one with the higher nadir)
(:func:`reference_seeds`; normal among 0-49, extreme among 100-149).

Run ``python -m wtcontrol.analysis.calibration`` to redo it (a few minutes: ~450 island runs; the
farm-scale field of a seed takes ~4 ms).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

__all__ = ["ANCHOR", "KNOB", "RESULT", "CALIBRATION_SEEDS", "mppt_nadirs", "median_nadir",
           "calibrate", "reference_seeds", "describe"]

ANCHOR: dict[str, Any] = {
    "target_Hz": 49.6,
    "what": 'MPPT at "0 deg" (beta0 = -1 deg), normal wind, 22 % island, 600 s: median nadir',
    "source": "thesis Sec. 6.3.1 (the MPPT frequency dips to about 49.6 Hz)",
}
KNOB = "T_w of every hydro unit [s], governor K_p and K_i by kundur_gains (M = 5.26 s)"
CALIBRATION_SEEDS = range(0, 50)
"""Seeds of the normal kind over which the median is taken (the reference-seed candidates)."""

RESULT: dict[str, Any] = {
    "t_w_s": 2.2762,
    "median_nadir_Hz": 49.600,
    "n_seeds": 50,
    "nadir_5_95_Hz": [49.437, 49.705],
    "bracket_median_Hz": {"1.0": 49.853, "3.0": 49.395},
}
"""What :func:`calibrate` found (``python -m wtcontrol.analysis.calibration``) on the farm-scale wind
(:mod:`wtcontrol.models.wind.farm_scale`, compact layout); the default
:data:`~wtcontrol.models.plants.hydro.T_W_CALIBRATED` is this T_w rounded to 2.28 s.  The median moves
~0.23 Hz per second of T_w near the solution."""


def _island(t_w: float):
    from ..models.island import build_island, tuned_case

    case, ip = tuned_case("22%", t_w=t_w)
    return build_island(None, "mppt", case, ip)


def mppt_nadirs(t_w: float | None = None, seeds: Iterable[int] = CALIBRATION_SEEDS,
                kind: str = "normal", duration: float = 600.0,
                method: str = "coherent") -> dict[int, float]:
    """Frequency nadir of MPPT at "0 deg" in the 22 % island, per wind seed.

    Each run is 600 s (by default) of the island with the unregulated farm at the thesis's
    "0 deg" offset (beta0 = -1 deg) on the seed's synthetic wind, on the fast path.

    Parameters
    ----------
    t_w : float, optional
        The water starting time of every hydro unit [s], with the governor gains by
        :func:`~wtcontrol.models.plants.hydro.kundur_gains`; default: the island's defaults.
    seeds : iterable of int
        The wind seeds (default :data:`CALIBRATION_SEEDS`, 0-49).
    kind : str
        The wind kind, ``"normal"`` or ``"extreme"``.
    duration : float
        The length of each run and wind series [s].
    method : str
        The wind synthesis method of :func:`~wtcontrol.models.wind.synthesise`
        (``"coherent"``, the farm's field, or ``"filter"``).

    Returns
    -------
    dict of int to float
        The nadir [Hz] of each seed's run.

    Raises
    ------
    RuntimeError
        If a run does not end with status ``"ok"``.
    """
    from ..core.names import THESIS_OFFSETS
    from ..models.island import build_island, island_inputs
    from ..models.wind import synthesise
    from ..simulation.run import simulate
    from . import metrics

    asm = build_island(None, "mppt") if t_w is None else _island(t_w)
    out = {}
    for s in seeds:
        w = synthesise(kind, int(s), duration=duration, method=method, band=None)
        res = simulate(asm, island_inputs(asm, w), duration,
                       params={"pitch_beta0": THESIS_OFFSETS["0°"]})
        if res.status != "ok":
            raise RuntimeError(f"calibration run T_w = {t_w} s, seed {s}: {res.status}")
        out[int(s)] = metrics.nadir(res.t, res["f_Hz"])[0]
    return out


def median_nadir(t_w: float | None = None, seeds: Iterable[int] = CALIBRATION_SEEDS,
                 **kw: Any) -> float:
    """Median over the seeds of the MPPT "0 deg" island nadir of :func:`mppt_nadirs`.

    Parameters
    ----------
    t_w : float, optional
        The water starting time of every hydro unit [s]; default: the island's defaults.
    seeds : iterable of int
        The wind seeds (default :data:`CALIBRATION_SEEDS`).
    **kw : Any
        Further arguments of :func:`mppt_nadirs` (``kind``, ``duration``, ``method``).

    Returns
    -------
    float
        The median nadir [Hz].

    Raises
    ------
    RuntimeError
        If a run does not end with status ``"ok"``.
    """
    return float(np.median(list(mppt_nadirs(t_w, seeds, **kw).values())))


def calibrate(seeds: Sequence[int] = CALIBRATION_SEEDS, target: float = ANCHOR["target_Hz"],
              bracket: tuple[float, float] = (1.0, 3.0), xtol: float = 1e-3) -> dict[str, Any]:
    """The water starting time at which the median MPPT "0 deg" nadir is the anchor's.

    Brent's method on ``median_nadir(T_w) - target`` over the bracket (see the module's
    Method).

    Parameters
    ----------
    seeds : sequence of int
        The wind seeds of the median (default :data:`CALIBRATION_SEEDS`).
    target : float
        The median nadir to reach [Hz] (default 49.6 Hz, thesis Sec. 6.3.1: :data:`ANCHOR`).
    bracket : tuple of float
        The T_w interval searched [s].
    xtol : float
        The tolerance on T_w [s].

    Returns
    -------
    dict
        ``t_w_s`` the water starting time found [s], ``median_nadir_Hz`` and
        ``nadir_5_95_Hz`` (the 5th and 95th percentiles) of the seeds' nadirs there,
        ``n_seeds``, ``target_Hz``, ``evaluations`` (the (T_w, median nadir) pairs tried) and
        ``nadirs`` (seed to nadir [Hz] at the T_w found).

    Raises
    ------
    ValueError
        If the median nadir minus ``target`` has the same sign at both ends of ``bracket``.
    RuntimeError
        If a run does not end with status ``"ok"``.
    """
    from scipy.optimize import brentq

    seeds = list(seeds)
    log: list[tuple[float, float]] = []

    def g(tw: float) -> float:
        m = median_nadir(tw, seeds)
        log.append((tw, m))
        return m - target

    tw = brentq(g, *bracket, xtol=xtol)
    nad = mppt_nadirs(tw, seeds)
    vals = np.array(list(nad.values()))
    return {"t_w_s": float(tw), "median_nadir_Hz": float(np.median(vals)),
            "nadir_5_95_Hz": [float(np.percentile(vals, 5)), float(np.percentile(vals, 95))],
            "n_seeds": len(seeds), "target_Hz": target, "evaluations": log, "nadirs": nad}


def reference_seeds(t_w: float | None = None) -> dict[str, Any]:
    """The representative reference seeds: per wind kind, the median seed of the MPPT nadir.

    Per kind, the median seed (:func:`~wtcontrol.models.wind.median_seed`) of the MPPT
    "0 deg" island nadir over the 50 candidates (normal 0-49, extreme 100-149).  A normal seed
    qualifies only if its single-turbine series (``farm=False``) stays in the normal band;
    otherwise the qualifying seed nearest the median is taken.

    Parameters
    ----------
    t_w : float, optional
        The water starting time of every hydro unit [s]; default: the island's defaults.

    Returns
    -------
    dict
        Per kind (``"normal"``, ``"extreme"``): ``seed`` the seed chosen, ``nadir_Hz`` its
        nadir, ``median_Hz`` the median nadir and ``median_seed_all`` the median seed before
        the band check.

    Raises
    ------
    RuntimeError
        If a run does not end with status ``"ok"``.
    """
    from ..models.wind import SEED_CANDIDATES, WindBandError, median_seed, synthesise

    out: dict[str, Any] = {}
    for kind in ("normal", "extreme"):
        nad = mppt_nadirs(t_w, SEED_CANDIDATES[kind], kind=kind)
        cand = dict(nad)
        if kind == "normal":
            for s in list(cand):
                try:
                    synthesise("normal", s, farm=False)
                except WindBandError:
                    del cand[s]
        med = float(np.median(list(nad.values())))
        pick = median_seed(nad)
        if pick not in cand:  # its single-turbine series leaves the band: the nearest other
            pick = min(sorted(cand), key=lambda s: abs(cand[s] - med))
        out[kind] = {"seed": pick, "nadir_Hz": nad[pick], "median_Hz": med,
                     "median_seed_all": median_seed(nad)}
    return out


def describe() -> str:
    """One paragraph for reports: the calibration's knob, anchor and the value found.

    Returns
    -------
    str
        The paragraph, with the calibrated T_w [s] and its governor gains.
    """
    from ..models.plants.hydro import M_22 as m22
    from ..models.plants.hydro import T_W_CALIBRATED, kundur_gains

    kp, ki = kundur_gains(T_W_CALIBRATED, m22)
    med = RESULT.get("median_nadir_Hz")
    found = f"; median nadir {med:.3f} Hz over {RESULT['n_seeds']} seeds" if med else ""
    return (f"Calibration (one knob): {KNOB}.  Anchor: {ANCHOR['what']} = "
            f"{ANCHOR['target_Hz']:g} Hz ({ANCHOR['source']}).  Found: T_w = "
            f"{T_W_CALIBRATED:g} s (K_p {kp:.3f}, K_i {ki:.4f} /s){found}.")


def main(argv: Sequence[str] = ()) -> int:
    res = calibrate()
    refs = reference_seeds(res["t_w_s"])
    res = {**res, "nadirs": {str(k): v for k, v in res["nadirs"].items()}, "references": refs}
    sys.stdout.write(json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
