"""The statistical Chapter 6: the thesis's comparisons over many wind series (thesis
Secs. 6.3-6.6, Tables 6.2-6.3, Ch. 8 and the open question of
Sec. 8.1).

The thesis drew every Chapter 6 conclusion from one normal and one extreme 10-minute wind
series.  Here each case runs on ``N_SEEDS`` (50) seeded synthetic series of each kind
(IEC 61400-1 Kaimal, NTM "normal" and ETM "extreme", rotor- and farm-filtered:
:func:`wtcontrol.models.wind.synthesise`), 600 s each, through :func:`wtcontrol.runs.sweep.run_sweep`
on all cores.  Seeds: normal 1000, 1001, ... (those whose series stays in the normal band,
4-12 m/s, below rated: Sec. 6.4.1), extreme 2000, 2001, ...; both ranges are disjoint from
the seeds scanned to pick the reference series (0-49, 100-149), so the sample is not
selected.  Pitch offsets: the thesis's "0°" is beta0 = -1 (its default controller,
:data:`wtcontrol.runs.scenario.THESIS_OFFSETS`).

For every case: median and 5-95 % range over the seeds of the energy yield (relative to
MPPT at 0° on the same series, same island), the frequency nadir, the time outside
49.9-50.1 Hz, the frequency standard deviation and the largest deviation.  For every
claim of :func:`wtcontrol.studies.ch6_island.evaluate` (the same rules, of
:mod:`wtcontrol.studies.judgement`) the fraction of series in which it holds, a one-sided sign test
(binomial, p0 = 1/2) of "holds more often than not" and a verdict:

* **holds with confidence** -- in >= 90 % of the series;
* **does not hold** -- in <= 10 % of the series;
* **depends on the series** -- otherwise; the sign test then says which way it leans.

(A claim that holds in, say, 70 % of the series is right on average -- the sign test is
significant -- but the thesis's one series could as well have shown the opposite: it is
reported as depending on the series, with the lean.)

Pareto front (Sec. 8.1: how much deloading is needed): energy yield against frequency
quality over the pitch offset (-1 ... 8° for every regulator) and the regulator gains (x0.5
and x2 of both f-reg gains, of both P-reg gains, at 2-6°), normal wind, 22 % island; and
the least deloading that
meets a frequency criterion in 95 % of the series, at 22 % and (the thesis's gains) at 36 %.
Criteria (:mod:`wtcontrol.studies.criteria`,
each with its source and kind of limit): A, nadir >= 49.5 Hz and at most 1 % of the time
outside 49.9-50.1 Hz; B (ours, looser), the frequency within 49.5-50.5 Hz for the whole 10
minutes; and the robustness map's two, "limit" (never below 49.5 Hz) and "band" (99 % of the
time within 49.9-50.1 Hz).

Writes ``<out>/stats/summary.json``, box plots and the Pareto figure in ``<out>/stats/``;
the runs are kept in ``<out>/stats/runs`` (a sweep: run again, only missing cases run;
a change to the wtcontrol sources invalidates them).  Quick mode: 4 seeds of 120 s.
Full mode: 4350 cases of 600 s.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from wtcontrol.core.names import REGULATORS
from wtcontrol.runtime.files import write_json_atomic
from wtcontrol.studies import ch6_island
from wtcontrol.studies.criteria import CRITERIA as _CRIT
from wtcontrol.studies.judgement import SEED_CONFIDENT

N_SEEDS = 50
DURATION = 600.0
QUICK = {"n_seeds": 4, "duration": 120.0}
NORMAL_SEED0, EXTREME_SEED0 = 1000, 2000
OFFSETS = ch6_island.OFFSETS  # "0°" -> -1, "3.3°", "6.0°"
OFFSET_GRID = (-1.0, 0.0, 1.0, 2.0, 3.3, 4.5, 6.0, 8.0)
GAIN_SCALES = (0.5, 1.0, 2.0)
GAIN_OFFSETS = (2.0, 3.3, 4.5, 6.0)  # offsets at which the scaled gains are tried
GAINS = {"f-reg": ("reg_k_fs", "reg_k_fp"), "p-reg": ("reg_k_ps", "reg_k_pp")}
REGS = REGULATORS
LAB = ch6_island.REG_LABEL
BAND_KEY = "fraction_outside_49_9_50_1"
CRITERIA = {k: _CRIT[k] for k in ("A", "B", "limit", "band")}  # studies.criteria
SEED_SHARE = 0.95  # a design meets a criterion if it holds in >= 95 % of the series
CONFIDENT = SEED_CONFIDENT.value  # "holds with confidence" (studies.judgement)
METRICS = {  # column -> (label, unit, scale)
    "energy_yield": ("energy yield", "%", 100.0),
    "nadir_Hz": ("nadir", "Hz", 1.0),
    BAND_KEY: ("time outside 49.9-50.1 Hz", "%", 100.0),
    "f_std_Hz": ("frequency std", "mHz", 1000.0),
    "max_abs_deviation_Hz": ("max \\|Δf\\|", "Hz", 1.0),
}


# ------------------------------------------------------------------------------------------
# The cases
# ------------------------------------------------------------------------------------------
def normal_seeds(n: int, duration: float) -> tuple[list[int], list[int]]:
    """The first seeds from 1000 whose normal series stays in the normal band, and those rejected.

    Parameters
    ----------
    n : int
        The number of seeds wanted.
    duration : float
        The series' length [s].

    Returns
    -------
    tuple of list of int
        The seeds kept and the seeds rejected on the way (their series leaves 4-12 m/s).
    """
    from wtcontrol.models.wind import WindBandError, synthesise

    ok, rejected = [], []
    s = NORMAL_SEED0
    while len(ok) < n:
        try:
            synthesise("normal", s, duration=duration)
            ok.append(s)
        except WindBandError:
            rejected.append(s)
        s += 1
    return ok, rejected


def gain_params(reg: str, scale: float) -> dict[str, float]:
    """The regulator's two gains scaled by a factor, as parameter overrides.

    Parameters
    ----------
    reg : str
        ``"f-reg"`` (``reg_k_fs``, ``reg_k_fp``) or ``"p-reg"`` (``reg_k_ps``, ``reg_k_pp``).
    scale : float
        The factor on both gains.

    Returns
    -------
    dict of str to float
        The scaled gains; empty at a scale of 1 (the defaults).
    """
    if scale == 1.0:
        return {}
    from wtcontrol.core.params import RegulatorParams

    d = RegulatorParams().to_params()
    return {k: d[k] * scale for k in GAINS[reg]}


def sweep_mapping(n_seeds: int, duration: float) -> tuple[dict[str, Any], dict[str, Any]]:
    """The study's sweep, as a mapping for :func:`wtcontrol.runs.sweep.sweep_from_mapping`, and its seeds.

    Parameters
    ----------
    n_seeds : int
        The series per case.
    duration : float
        The length of every run [s].

    Returns
    -------
    tuple of dict and dict
        The mapping, and the seeds: ``normal``, ``extreme`` and ``normal_rejected``.
    """
    seeds_n, rejected = normal_seeds(n_seeds, duration)
    seeds_x = list(range(EXTREME_SEED0, EXTREME_SEED0 + n_seeds))
    groups: list[dict[str, Any]] = [
        # Pareto grid and Secs. 6.3, 6.4 (normal): every regulator at every offset
        {"seed": seeds_n, "regulator": list(REGS), "beta0": list(OFFSET_GRID)},
    ]
    for reg in GAINS:
        for scale in GAIN_SCALES:
            if scale != 1.0:
                groups.append({"seed": seeds_n, "regulator": reg, "beta0": list(GAIN_OFFSETS),
                               **gain_params(reg, scale)})
    groups += [
        # Sec. 6.4 extreme wind
        {"seed": seeds_x, "kind": "extreme", "regulator": "mppt", "beta0": [-1.0, 3.3]},
        {"seed": seeds_x, "kind": "extreme", "regulator": ["f-reg", "p-reg", "c-reg"],
         "beta0": 3.3},
        # Sec. 6.5 36 % wind share (the thesis's MPPT 0° and regulators at 3.3°), and every
        # regulator at every offset there: the least deloading at 36 %
        {"seed": seeds_n, "case": "36%", "regulator": list(REGS), "beta0": list(OFFSET_GRID)},
        # Sec. 6.6 P-reg without the regulated pitch controller
        {"seed": seeds_n, "regulator": "p-reg", "pitch_regulated": False,
         "beta0": [-1.0, 3.3]},
    ]
    mapping = {"name": "ch6_statistics",
               "description": "Chapter 6 over many wind series (wtcontrol/studies/ch6_statistics.py)",
               "base": {"duration": duration, "case": "22%",
                        "wind": {"kind": "normal", "seed": seeds_n[0]}},
               "factors": groups}
    return mapping, {"normal": seeds_n, "extreme": seeds_x, "normal_rejected": rejected}


# ------------------------------------------------------------------------------------------
# Table handling
# ------------------------------------------------------------------------------------------
def _design_frame(frame):
    """The sweep table with design columns: wind kind, island case, regulator, beta0,
    regulated pitch, gain scale; and the energy yield against MPPT 0° on the same series."""
    import pandas as pd

    from wtcontrol.core.params import RegulatorParams

    # the factors by name (the sweep table carries their units: beta0_deg, ...)
    d = frame.rename(columns={col: name for name, col
                              in frame.attrs.get("factor_columns", {}).items()})
    defaults = RegulatorParams().to_params()
    scale = pd.Series(1.0, index=d.index)
    for reg, (k1, _) in GAINS.items():
        if k1 in d:
            sel = (d["regulator"] == reg) & d[k1].notna()
            scale[sel] = (d.loc[sel, k1] / defaults[k1]).round(6)
    d["gain_scale"] = scale
    d["pitch_regulated"] = d["pitch_regulated"].astype(bool)
    ok = d["status"] == "ok"
    ref = d[ok & (d["regulator"] == "mppt") & (d["beta0"] == -1.0) & (d["gain_scale"] == 1.0)
            & d["pitch_regulated"]]
    ref_e = ref.set_index(["kind", "case", "seed"])["energy_MWh"]
    idx = pd.MultiIndex.from_frame(d[["kind", "case", "seed"]])
    d["energy_yield"] = d["energy_MWh"].to_numpy() / ref_e.reindex(idx).to_numpy()
    d.loc[~ok, list(METRICS)] = np.nan
    # the sweep's metadata stays with the sweep table: pandas deep-copies attrs into every
    # derived frame, which made each of the ~1300 selections below cost ~4 ms
    d.attrs = {}
    return d


def _select(d, kind="normal", case="22%", regulator="mppt", beta0=-1.0, pitch=True,
            scale=1.0):
    return d[(d["kind"] == kind) & (d["case"] == case) & (d["regulator"] == regulator)
             & (d["beta0"] == beta0) & (d["pitch_regulated"] == pitch)
             & (d["gain_scale"] == scale)]


def _stats(values) -> dict[str, float]:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"n": 0}
    p5, med, p95 = np.percentile(v, [5, 50, 95])
    return {"n": int(v.size), "mean": float(v.mean()), "median": float(med),
            "p5": float(p5), "p95": float(p95), "min": float(v.min()), "max": float(v.max())}


def _case_stats(sel) -> dict[str, Any]:
    return {"status": sel["status"].value_counts().to_dict(),
            **{m: _stats(sel[m]) for m in METRICS}}


# comparisons of the thesis: label -> selection arguments
def comparisons() -> dict[str, dict[str, dict[str, Any]]]:
    """The thesis's comparisons: per comparison, the cases it shows and how to select their rows.

    Returns
    -------
    dict of str to dict
        Per comparison (``"deloading (Sec. 6.3, Table 6.2)"``, ...), case label to selection
        arguments (``kind``, ``case``, ``regulator``, ``beta0``, ``pitch``).
    """
    c: dict[str, dict[str, dict[str, Any]]] = {"deloading (Sec. 6.3, Table 6.2)": {}}
    for reg in ("mppt", "f-reg", "p-reg"):
        for off, b in OFFSETS.items():
            c["deloading (Sec. 6.3, Table 6.2)"][f"{LAB[reg]} {off}"] = {"regulator": reg,
                                                                       "beta0": b}
    for kind in ("normal", "extreme"):
        name = f"regulators at 3.3°, {kind} wind (Sec. 6.4, Table 6.3)"
        c[name] = {"MPPT 0°": {"kind": kind}, "MPPT 3.3°": {"kind": kind, "beta0": 3.3}}
        for reg in ("f-reg", "p-reg", "c-reg"):
            c[name][f"{LAB[reg]} 3.3°"] = {"kind": kind, "regulator": reg, "beta0": 3.3}
    name = "wind share 22 % vs 36 % (Sec. 6.5)"
    c[name] = {}
    for case in ("22%", "36%"):
        c[name][f"MPPT 0°, {case}"] = {"case": case}
        for reg in ("f-reg", "p-reg", "c-reg"):
            c[name][f"{LAB[reg]} 3.3°, {case}"] = {"case": case, "regulator": reg, "beta0": 3.3}
    name = "P-reg with / without regulated pitch (Sec. 6.6)"
    c[name] = {}
    for off in ("0°", "3.3°"):
        for pitch in (True, False):
            c[name][f"P-reg {off}, {'regulated' if pitch else 'unregulated'} pitch"] = {
                "regulator": "p-reg", "beta0": OFFSETS[off], "pitch": pitch}
    return c


# ------------------------------------------------------------------------------------------
# Claims over the seeds
# ------------------------------------------------------------------------------------------
#: :func:`_select`'s arguments and defaults, in the order of :func:`_row_index`'s keys
_SELECT_DEFAULTS = {"kind": "normal", "case": "22%", "regulator": "mppt", "beta0": -1.0,
                    "pitch": True, "scale": 1.0}
_INDEX_COLUMNS = ("seed", "kind", "case", "regulator", "beta0", "pitch_regulated",
                  "gain_scale")


def _row_index(d) -> dict[tuple, list[int]]:
    """The row positions of ``d`` by (seed, kind, case, regulator, beta0, regulated pitch,
    gain scale): the rows :func:`_select` on one seed finds, in one pass over the table
    instead of a boolean selection of the whole table per lookup (~1300 of them took ~2 s
    of the study's single-core tail).  The keys compare as ``==`` does there (equal
    numbers hash alike; a NaN matches nothing)."""
    index: dict[tuple, list[int]] = {}
    for i, key in enumerate(zip(*(d[c].tolist() for c in _INDEX_COLUMNS), strict=True)):
        index.setdefault(key, []).append(i)
    return index


def _claim_runs(d, i: int, seeds: dict[str, list[int]],
                index: dict[tuple, list[int]] | None = None) -> dict[str, dict] | None:
    """The runs of series pair i (normal seed i, extreme seed i) keyed as
    :func:`wtcontrol.studies.ch6_island.evaluate` expects; None if a case is missing or failed.
    ``index``: :func:`_row_index` of ``d`` (made here if not given)."""
    key = ch6_island.key
    sn, sx = seeds["normal"][i], seeds["extreme"][i]
    want = {}
    for reg in ("mppt", "f-reg", "p-reg"):
        for off in OFFSETS:
            want[key(reg, off)] = {"regulator": reg, "beta0": OFFSETS[off]}
    for kind in ("normal", "extreme"):
        want[key("mppt", "0°", kind)] = {"kind": kind}
        want[key("mppt", "3.3°", kind)] = {"kind": kind, "beta0": 3.3}
        for reg in ("f-reg", "p-reg", "c-reg"):
            want[key(reg, "3.3°", kind)] = {"kind": kind, "regulator": reg, "beta0": 3.3}
    want[key("mppt", "0°", case="36%")] = {"case": "36%"}
    for reg in ("f-reg", "p-reg", "c-reg"):
        want[key(reg, "3.3°", case="36%")] = {"case": "36%", "regulator": reg, "beta0": 3.3}
    for off in ("0°", "3.3°"):
        want[key("p-reg", off, pitch=False)] = {"regulator": "p-reg", "beta0": OFFSETS[off],
                                                "pitch": False}
    runs = {}
    index = _row_index(d) if index is None else index
    status = d["status"].to_numpy()
    for k, sel in want.items():
        seed = sx if sel.get("kind") == "extreme" else sn
        args = {**_SELECT_DEFAULTS, **sel}
        pos = index.get((seed, *(args[a] for a in _SELECT_DEFAULTS)), ())
        if len(pos) != 1 or status[pos[0]] != "ok":
            return None
        r = d.iloc[pos[0]]
        runs[k] = {"status": "ok", "metrics": {c: float(r[c]) for c in d.columns
                                               if isinstance(r[c], (int, float, np.floating))
                                               and c not in ("seed",)}}
    return runs


def _sign_test(k: int, n: int) -> tuple[float, float]:
    """One-sided binomial (sign) test p-values of k successes in n: (more than half, fewer
    than half)."""
    from scipy.stats import binomtest

    if n == 0:
        return math.nan, math.nan
    return (float(binomtest(k, n, 0.5, alternative="greater").pvalue),
            float(binomtest(k, n, 0.5, alternative="less").pvalue))


#: :func:`verdict`'s rule as an expression over k of n (the claim checker's form,
#: :mod:`wtcontrol.studies.claims`)
VERDICT_RULE = (f"'not evaluated' if n == 0 else 'holds with confidence' if k >= {CONFIDENT!r} * n "
                f"- 1e-9 else 'does not hold' if k <= {1.0 - CONFIDENT!r} * n + 1e-9 else "
                "'depends on the series'")


def verdict(k: int, n: int) -> tuple[str, str]:
    """The verdict and lean of a claim that holds in k of n series.

    The rule is the module's (holds with confidence, does not hold, depends on the series);
    the lean is a one-sided sign test (binomial, p0 = 1/2) at 5 %.

    Parameters
    ----------
    k : int
        The series in which the claim holds.
    n : int
        The series evaluated.

    Returns
    -------
    tuple of str
        The verdict (``"not evaluated"`` for n = 0) and the lean, in words.
    """
    if n == 0:
        return "not evaluated", ""
    p_hold, p_fail = _sign_test(k, n)
    lean = (f"holds more often than not (sign test p = {p_hold:.2g})" if p_hold < 0.05 else
            f"fails more often than not (sign test p = {p_fail:.2g})" if p_fail < 0.05 else
            "no significant lean")
    if k >= CONFIDENT * n - 1e-9:
        return "holds with confidence", lean
    if k <= (1.0 - CONFIDENT) * n + 1e-9:
        return "does not hold", lean
    return "depends on the series", lean


def claims_over_seeds(d, seeds: dict[str, list[int]]) -> dict[str, Any]:
    """Every claim of Chapter 6 judged over the series pairs, with its share, sign test and verdict.

    Pair i is the i-th normal and the i-th extreme series; a pair missing a run is skipped.

    Parameters
    ----------
    d : pandas.DataFrame
        The sweep's table with its design columns (wind kind, island case, regulator,
        beta0, regulated pitch, gain scale) and the energy yield against MPPT at 0° on the
        same series.
    seeds : dict of str to list of int
        The seeds, ``normal`` and ``extreme``.

    Returns
    -------
    dict
        ``claims`` (per claim: ``n``, ``holds`` (k), ``fraction``, ``p_holds``, ``p_fails``,
        ``verdict``, ``lean`` and the single-series row's text, kind and the rule of
        :func:`verdict`), ``verdict_counts`` (validation rows), ``series_pairs`` and
        ``skipped_pairs``.
    """
    per_seed = []
    skipped = []
    index = _row_index(d)
    for i in range(min(len(seeds["normal"]), len(seeds["extreme"]))):
        runs = _claim_runs(d, i, seeds, index)
        if runs is None:
            skipped.append(i)
            continue
        per_seed.append(ch6_island.evaluate(runs, None)["claims"])
    rows = []
    if per_seed:
        for j, c0 in enumerate(per_seed[0]):
            holds = [bool(s[j]["holds"]) for s in per_seed]
            k, n = sum(holds), len(holds)
            v, lean = verdict(k, n)
            p_hold, p_fail = _sign_test(k, n)
            # the claim's kind is the single-series claim's; the rule of the row is the
            # verdict rule over the series (``verdict``), on the shown k of n
            rows.append({"claim": c0["claim"], "thesis": c0["thesis"], "note": c0["note"],
                         "kind": c0.get("kind", "validation"),
                         "n": n, "holds": k, "fraction": k / n, "p_holds": p_hold,
                         "p_fails": p_fail, "verdict": v, "lean": lean,
                         "ours": f"{k}/{n}", "values": {"k": k, "n": n}, "rule": VERDICT_RULE})
    counts: dict[str, int] = {}  # validation rows only
    for r in rows:
        if r["kind"] == "validation":
            counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
    return {"claims": rows, "verdict_counts": counts, "series_pairs": len(per_seed),
            "skipped_pairs": skipped}


# ------------------------------------------------------------------------------------------
# Pareto front (Sec. 8.1)
# ------------------------------------------------------------------------------------------
def _passes(sel, crit: dict[str, Any]) -> np.ndarray:
    ok = (sel["status"] == "ok").to_numpy()
    m = ok.copy()
    if "nadir_min_Hz" in crit:
        m &= sel["nadir_Hz"].to_numpy() >= crit["nadir_min_Hz"]
    if "fraction_outside_max" in crit:
        m &= sel[BAND_KEY].to_numpy() <= crit["fraction_outside_max"]
    if "max_abs_deviation_max_Hz" in crit:
        m &= sel["max_abs_deviation_Hz"].to_numpy() <= crit["max_abs_deviation_max_Hz"]
    return m


def pareto(d, case: str = "22%") -> dict[str, Any]:
    """The Pareto front of energy yield against frequency quality, and the least deloading per criterion.

    The designs of island ``case`` in normal wind are every regulator at every offset of
    :data:`OFFSET_GRID` and, at 22 %, the scaled gains (at 36 % only the thesis's gains run);
    the front is non-dominated in (median energy yield up, median frequency standard
    deviation down).  A design meets a criterion if it holds in at least 95 % of the series
    (Sec. 8.1: how much deloading is needed).

    Parameters
    ----------
    d : pandas.DataFrame
        The sweep's table with its design columns (wind kind, island case, regulator,
        beta0, regulated pitch, gain scale) and the energy yield against MPPT at 0° on the
        same series.
    case : str
        The island case, ``"22%"`` or ``"36%"``.

    Returns
    -------
    dict
        ``designs`` (per design its medians, percentiles and the share of series meeting
        each criterion), ``front``, ``least_deloading`` (per criterion the best design that
        meets it, or the closest) and ``quality_measure``.
    """
    designs = []
    for reg in REGS:
        scales = GAIN_SCALES if reg in GAINS else (1.0,)
        for scale in scales:
            for b in OFFSET_GRID:
                sel = _select(d, case=case, regulator=reg, beta0=b, scale=scale)
                if not len(sel):
                    continue
                e = _stats(sel["energy_yield"])
                row = {"regulator": reg, "case": case, "beta0": b, "gain_scale": scale,
                       "n": int(len(sel)),
                       "failed": int((sel["status"] != "ok").sum()),
                       "energy_yield_median": e.get("median", math.nan),
                       "energy_yield_p5": e.get("p5", math.nan),
                       "energy_yield_p95": e.get("p95", math.nan),
                       "f_std_median_Hz": float(np.nanmedian(sel["f_std_Hz"])),
                       "outside_p95": float(np.nanpercentile(sel[BAND_KEY], 95)),
                       "nadir_p5_Hz": float(np.nanpercentile(sel["nadir_Hz"], 5)),
                       "max_dev_p95_Hz": float(np.nanpercentile(sel["max_abs_deviation_Hz"],
                                                                95))}
                for name, crit in CRITERIA.items():
                    row[f"share_{name}"] = float(_passes(sel, crit).mean())
                designs.append(row)
    # non-dominated in (energy yield up, median frequency std down)
    front = []
    for r in designs:
        dominated = any(o is not r and o["energy_yield_median"] >= r["energy_yield_median"]
                        and o["f_std_median_Hz"] <= r["f_std_median_Hz"]
                        and (o["energy_yield_median"] > r["energy_yield_median"]
                             or o["f_std_median_Hz"] < r["f_std_median_Hz"])
                        for o in designs)
        r["on_front"] = not dominated
        if not dominated:
            front.append(r)
    front.sort(key=lambda r: -r["energy_yield_median"])
    least = {}
    for name, crit in CRITERIA.items():
        meet = [r for r in designs if r[f"share_{name}"] >= SEED_SHARE]
        entry: dict[str, Any] = {"criterion": crit["text"], "seed_share": SEED_SHARE}
        if meet:
            best = max(meet, key=lambda r: r["energy_yield_median"])
            entry.update(met=True, best=best,
                         per_regulator={reg: max((r for r in meet if r["regulator"] == reg),
                                                 key=lambda r: r["energy_yield_median"],
                                                 default=None) for reg in REGS})
        else:
            # closest: the largest share of series meeting it; among equals the least time
            # outside the band in the 95th-percentile series, then the higher 5 % nadir
            top = max(designs, key=lambda r: (r[f"share_{name}"], -r["outside_p95"],
                                              r["nadir_p5_Hz"]))
            entry.update(met=False, best_achievable=top,
                         note=f"no offset/gain combination meets it in {SEED_SHARE:.0%} of the "
                              f"series; the best meets it in {top[f'share_{name}']:.0%}")
            if name == "A":
                lowest = min(designs, key=lambda r: r["outside_p95"])
                entry["least_time_outside"] = lowest
        least[name] = entry
    return {"designs": designs, "front": front, "least_deloading": least,
            "quality_measure": "median frequency std over the series (lower is better)"}


# ------------------------------------------------------------------------------------------
# Figures
# ------------------------------------------------------------------------------------------
def _boxes(ax, data: dict[str, np.ndarray], scale: float, ylabel: str, title: str = ""):
    labels = list(data)
    vals = [np.asarray(v, float)[np.isfinite(v)] * scale for v in data.values()]
    ax.boxplot(vals, whis=(5, 95), showfliers=True, flierprops={"markersize": 2})
    ax.set_xticks(range(1, len(labels) + 1), labels, rotation=40, ha="right", fontsize=7)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=9)
    ax.grid(axis="y", alpha=0.3)


#: the box-plot figure of each comparison (a table of the report)
COMPARISON_FIGURES = {
    "deloading (Sec. 6.3, Table 6.2)": "fig_stats_deloading.png",
    "regulators at 3.3°, normal wind (Sec. 6.4, Table 6.3)": "fig_stats_regulators_normal.png",
    "regulators at 3.3°, extreme wind (Sec. 6.4, Table 6.3)": "fig_stats_regulators_extreme.png",
    "wind share 22 % vs 36 % (Sec. 6.5)": "fig_stats_wind_share.png",
    "P-reg with / without regulated pitch (Sec. 6.6)": "fig_stats_pitch.png",
}
PARETO_FIGURE = "fig_stats_pareto.png"


#: the box plots' panels: column, axis label, scale
PANELS = (("energy_yield", "energy yield [%]", 100.0), ("nadir_Hz", "nadir [Hz]", 1.0),
          (BAND_KEY, "time outside 49.9-50.1 Hz [%]", 100.0),
          ("f_std_Hz", "frequency std [mHz]", 1000.0))


def _comparison_figure(comp: str, data: dict[str, dict[str, np.ndarray]], n_seeds: int,
                       path: Path) -> str:
    """One comparison's box plots (``data[case label][column]``), saved to ``path``."""
    import matplotlib.pyplot as plt

    from wtcontrol.plotting import save_figure

    fig, axes = plt.subplots(1, 4, figsize=(14, 4.2))
    for ax, (col, ylabel, sc) in zip(axes, PANELS, strict=True):
        _boxes(ax, {lab: cols[col] for lab, cols in data.items()}, sc, ylabel)
    fig.suptitle(f"{comp}: {n_seeds} wind series per case", fontsize=10)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    marks = [Patch(facecolor="none", edgecolor="k", label="box: quartiles (25-75 %)"),
             Line2D([], [], color="tab:orange", label="median"),
             Line2D([], [], color="k", marker="|", ms=8, label="whiskers: 5 % and 95 %"),
             Line2D([], [], color="k", marker="o", ms=3, mfc="none", ls="none",
                    label="a series outside 5-95 %")]
    fig.legend(handles=marks, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.wt_tight = False  # laid out: saved in one drawing pass (plotting.save_figure)
    return save_figure(fig, path).name


def _pareto_figure(pareto_res: dict[str, Any], path: Path) -> str:
    import matplotlib.pyplot as plt

    from wtcontrol.plotting import save_figure

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 4.8))
    markers = {0.5: "v", 1.0: "o", 2.0: "^"}
    colors = {"mppt": "0.3", "f-reg": "tab:blue", "p-reg": "tab:orange", "c-reg": "tab:green"}
    for r in pareto_res["designs"]:
        kw = {"color": colors[r["regulator"]], "marker": markers[r["gain_scale"]], "ms": 6,
              "ls": "none", "mfc": colors[r["regulator"]] if r["on_front"] else "none"}
        a1.plot(r["energy_yield_median"] * 100, r["f_std_median_Hz"] * 1000, **kw)
        a2.plot(r["energy_yield_median"] * 100, r["share_B"] * 100, **kw)
    fr = pareto_res["front"]
    a1.plot([r["energy_yield_median"] * 100 for r in fr],
            [r["f_std_median_Hz"] * 1000 for r in fr], color="k", lw=0.8)
    for reg, c in colors.items():
        a1.plot([], [], color=c, marker="o", ls="none", label=LAB[reg])
    for s, m in markers.items():
        a1.plot([], [], color="k", marker=m, mfc="none", ls="none", label=f"gains x{s:g}")
    a1.plot([], [], color="k", marker="o", ls="none", label="filled: non-dominated")
    a1.plot([], [], color="k", marker="o", mfc="none", ls="none", label="open: dominated")
    a1.plot([], [], color="k", lw=0.8, label="Pareto front")
    a1.legend(fontsize=7, ncol=2)
    a1.set_xlabel("energy yield, median over the series [% of MPPT 0°]")
    a1.set_ylabel("frequency std, median [mHz]")
    a1.set_title("Pareto front over pitch offset and gains (filled: non-dominated)",
                 fontsize=9)
    a2.axhline(SEED_SHARE * 100, color="0.5", ls=":",
               label=f"{SEED_SHARE:.0%} of the series: a design above it meets criterion B")
    a2.legend(fontsize=7, loc="lower left")
    a2.set_xlabel("energy yield, median [% of MPPT 0°]")
    a2.set_ylabel("series within 49.5-50.5 Hz throughout [%]")
    a2.set_title("criterion B; criterion A is met by no design (see report)"
                 if not pareto_res["least_deloading"]["A"]["met"] else "criterion B",
                 fontsize=9)
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.wt_tight = False
    return save_figure(fig, path).name


def figure_jobs(d, comps, pareto_res, out: Path, n_seeds: int) -> list[tuple]:
    """The study's figures as ``(function, *args)`` with plain data, to be drawn in other processes.

    Parameters
    ----------
    d : pandas.DataFrame
        The sweep's table with its design columns (wind kind, island case, regulator,
        beta0, regulated pitch, gain scale) and the energy yield against MPPT at 0° on the
        same series.
    comps : dict
        The comparisons (:func:`comparisons`).
    pareto_res : dict
        The Pareto front (:func:`pareto`).
    out : pathlib.Path
        The study's folder.
    n_seeds : int
        The series per case (for the titles).

    Returns
    -------
    list of tuple
        One ``(function, *args)`` per box-plot figure and one for the Pareto figure.
    """
    cols = [col for col, _, _ in PANELS]
    jobs: list[tuple] = []
    for comp, cases in comps.items():
        data = {}
        for lab, sel in cases.items():
            rows = _select(d, **sel)
            data[lab] = {col: rows[col].to_numpy() for col in cols}
        jobs.append((_comparison_figure, comp, data, n_seeds, out / COMPARISON_FIGURES[comp]))
    jobs.append((_pareto_figure, pareto_res, out / PARETO_FIGURE))
    return jobs


def figures(d, comps, pareto_res, out: Path, n_seeds: int, pool=None) -> list:
    """Draw the box plots of every comparison and the Pareto figure.

    Parameters
    ----------
    d : pandas.DataFrame
        The sweep's table with its design columns (wind kind, island case, regulator,
        beta0, regulated pitch, gain scale) and the energy yield against MPPT at 0° on the
        same series.
    comps : dict
        The comparisons (:func:`comparisons`).
    pareto_res : dict
        The Pareto front (:func:`pareto`).
    out : pathlib.Path
        The study's folder.
    n_seeds : int
        The series per case.
    pool : concurrent.futures.Executor, optional
        An executor to draw them in, one task a figure.

    Returns
    -------
    list
        The file names; with ``pool``, their futures in the same order.
    """
    from wtcontrol.plotting import figure_file

    # a figure this code drew from the same data is copied from the user cache
    return [figure_file(fn, *args, pool=pool) for fn, *args in
            figure_jobs(d, comps, pareto_res, out, n_seeds)]


# ------------------------------------------------------------------------------------------
# Main
# ------------------------------------------------------------------------------------------
def main(quick: bool = False, out: str | Path = "results", workers: int | None = None,
         progress: bool | None = None) -> dict[str, Any]:
    """Run (or resume) the sweep, write ``<out>/stats/summary.json`` and the figures.

    Parameters
    ----------
    quick : bool
        4 series of 120 s per case instead of 50 of 600 s.
    out : str or pathlib.Path
        The results folder.
    workers : int, optional
        Processes of the sweep (default: :func:`~wtcontrol.runs.sweep.run_sweep`'s).
    progress : bool, optional
        Show a progress bar (default: when standard error is a terminal).

    Returns
    -------
    dict
        The summary: the seeds, case counts, the comparisons' statistics, the claims over
        the series and their verdict counts, the Pareto front, the criteria, the figures and
        ``wall_s``.
    """
    from wtcontrol.runs.sweep import run_sweep, sweep_from_mapping

    t0 = time.perf_counter()
    n_seeds = QUICK["n_seeds"] if quick else N_SEEDS
    duration = QUICK["duration"] if quick else DURATION
    out = Path(out) / "stats"
    # stored runs are reused only while the source fingerprint holds: run_sweep recomputes
    # every case made by other wtcontrol code (each case file records its fingerprint)
    runs_dir = out / "runs"
    mapping, seeds = sweep_mapping(n_seeds, duration)
    spec = sweep_from_mapping(mapping, where="wtcontrol/studies/ch6_statistics.py")
    if progress is None:
        progress = sys.stderr.isatty()
    # the cases this code finished in earlier runs (another results folder) come from the
    # user cache (wtcontrol.runs.stored): the sweep skips them
    from wtcontrol.runs.stored import reused_cases

    with reused_cases(runs_dir, (c.id for c in spec.cases), "ch6-statistics") as reused:
        frame = run_sweep(spec, runs_dir, workers=workers, progress=progress)
    d = _design_frame(frame)
    comps = comparisons()
    comp_stats = {name: {lab: _case_stats(_select(d, **sel)) for lab, sel in cases.items()}
                  for name, cases in comps.items()}
    par = pareto(d)
    par36 = pareto(d, case="36%")
    # inside `wtcontrol reproduce` the figures (~3 s of one core) are drawn by the shared
    # workers, idle at this point, while this process judges the claims over the seeds
    from wtcontrol.runtime.workers import shared_view

    pool = shared_view()
    files = figures(d, comps, par, out, n_seeds, pool=pool)
    claims = claims_over_seeds(d, seeds)
    if pool is not None:
        files = [f.result() for f in files]
    summary = {
        "study": "Chapter 6 over many wind series (Secs. 6.3-6.6, Tables 6.2-6.3, Ch. 8, "
                 "Sec. 8.1)",
        "quick": quick, "n_seeds": n_seeds, "duration_s": duration, "seeds": seeds,
        "cases": len(frame), "ran_now": frame.attrs["ran"], "from_cache": reused["cached"],
        "status_counts": d["status"].value_counts().to_dict(),
        "energy_reference": "MPPT at 0° (beta0 = -1) on the same series and island case",
        "comparisons": comp_stats, **claims,
        "verdict_rule": {"confident_share": CONFIDENT, "sign_test": "one-sided binomial, "
                         "p0 = 0.5, reported as the lean"},
        "pareto": par, "pareto_36": par36, "criteria": CRITERIA, "figures": files,
        "runs": str(runs_dir), "wall_s": time.perf_counter() - t0,
    }
    write_json_atomic(out / "summary.json", summary)
    return summary


# ------------------------------------------------------------------------------------------
# Report
# ------------------------------------------------------------------------------------------
def _band_text(st: dict[str, float], col: str) -> str:
    if not st.get("n"):
        return "–"
    _, unit, sc = METRICS[col]
    nd = 3 if unit == "Hz" else (1 if unit == "%" else 0)
    return f"{st['median'] * sc:.{nd}f} [{st['p5'] * sc:.{nd}f}, {st['p95'] * sc:.{nd}f}]"


def _design(r: dict[str, Any]) -> str:
    g = "" if r["regulator"] not in GAINS else f", gains x{r['gain_scale']:g}"
    return f"{LAB[r['regulator']]}, β0 = {r['beta0']:g}°{g}"


def report_section(res: dict[str, Any], prefix: str = "stats/") -> str:
    """The statistics' section of the reproduction report, as Markdown.

    Each comparison's box plots follow its table.

    Parameters
    ----------
    res : dict
        The summary of :func:`main`.
    prefix : str
        Put before each figure's file name in the links (relative to the results folder).

    Returns
    -------
    str
        The section's Markdown.
    """
    from wtcontrol.report import figure_md

    n, dur = res["n_seeds"], res["duration_s"]
    L = ["## Chapter 6 over many wind series (statistics)", ""]
    if res["quick"]:
        L += [f"*Quick mode: {n} series of {dur:.0f} s per case; the full study uses "
              f"{N_SEEDS} series of {DURATION:.0f} s.*", ""]
    rej = res["seeds"]["normal_rejected"]
    L += [f"Every case below ran on {n} synthetic normal-wind series (seeds "
          f"{res['seeds']['normal'][0]}-{res['seeds']['normal'][-1]}"
          + (f"; {len(rej)} seeds skipped: their series left the normal band" if rej else "")
          + f") or {n} extreme-wind series (seeds {res['seeds']['extreme'][0]}-"
          f"{res['seeds']['extreme'][-1]}), {dur:.0f} s each: {res['cases']} runs "
          f"({res['wall_s']:.0f} s, status {res['status_counts']}).  Energy yield is "
          "relative to MPPT at 0° (β0 = −1) on the same series and island.  Entries: median "
          "[5 %, 95 %] over the series.", ""]
    for comp, cases in res["comparisons"].items():
        L += [f"### {comp}", "", "| case | " + " | ".join(
            f"{METRICS[c][0]} [{METRICS[c][1]}]" for c in METRICS) + " |",
            "|---|" + "---|" * len(METRICS)]
        for lab, st in cases.items():
            L.append(f"| {lab} | " + " | ".join(_band_text(st[c], c) for c in METRICS) + " |")
        L.append("")
        fig = COMPARISON_FIGURES.get(comp)
        if fig in res["figures"]:
            L.append(figure_md(f"{prefix}{fig}", f"{comp[0].upper()}{comp[1:]} over {n} wind "
                               "series per case: energy yield, frequency nadir, time outside "
                               "49.9–50.1 Hz and frequency std (box: quartiles, whiskers: "
                               "5–95 %).  Read: boxes that do not overlap differ on most "
                               "series; the thesis's single series could lie anywhere in "
                               "its box."))
    vc = res["verdict_counts"]
    L += [f"### Thesis conclusions over {res['series_pairs']} series",
          "",
          "Each claim of the single-series reproduction above, with the same rule, judged on "
          "every series (a normal and an extreme series per pair).  Verdict: **holds with "
          f"confidence** in ≥ {CONFIDENT:.0%} of the series, **does not hold** in ≤ "
          f"{1 - CONFIDENT:.0%}, otherwise **depends on the series** (then the one-sided sign "
          "test says which way it leans).  Counts over the validation rows only (calibrated "
          "and consistency rows are shown, marked in the kind column, and not counted): "
          + ", ".join(f"{k}: {v}" for k, v in vc.items()) + ".", "",
          "| claim | kind | thesis | holds in | verdict | lean |", "|---|---|---|---|---|---|"]
    for c in res["claims"]:
        L.append(f"| {c['claim']} | {c.get('kind', 'validation')} | {c['thesis']} | "
                 f"{c['holds']}/{c['n']} ({c['fraction']:.0%}) | **{c['verdict']}** | "
                 f"{c['lean']} |")
    par = res["pareto"]
    L += ["", "### Pareto front and the least deloading (Sec. 8.1)", "",
          f"Designs: MPPT, f-reg, P-reg, c-reg at β0 = {', '.join(f'{b:g}' for b in OFFSET_GRID)}°, "
          "f-reg and P-reg also with both gains ×0.5 and ×2 at β0 = "
          f"{', '.join(f'{b:g}' for b in GAIN_OFFSETS)}°; normal wind, 22 % island.  "
          f"Frequency quality: {par['quality_measure']}.  A design meets a criterion if it "
          f"holds in ≥ {SEED_SHARE:.0%} of the series.", ""]
    for name, e in par["least_deloading"].items():
        if e["met"]:
            b = e["best"]
            per = "; ".join(f"{LAB[r]}: {_design(x)} ({x['energy_yield_median']:.1%})" if x
                            else f"{LAB[r]}: not met up to {max(OFFSET_GRID):g}°"
                            for r, x in e["per_regulator"].items())
            L.append(f"- Criterion {name} ({e['criterion']}): least deloading **{_design(b)}**, "
                     f"median energy yield {b['energy_yield_median']:.1%} (5 %: "
                     f"{b['energy_yield_p5']:.1%}), met in {b[f'share_{name}']:.0%} of the "
                     f"series.  Per regulator: {per}.")
        else:
            b = e["best_achievable"]
            extra = ""
            if "least_time_outside" in e and e["least_time_outside"] != b:
                lt = e["least_time_outside"]
                extra = (f"  The least time outside 49.9-50.1 Hz of any design: "
                         f"{_design(lt)}, {lt['outside_p95']:.0%} of the time in the 95th "
                         f"percentile series (energy {lt['energy_yield_median']:.1%}).")
            L.append(f"- Criterion {name} ({e['criterion']}): **cannot be met in our model at "
                     f"any offset or gain** — {e['note']}; closest: {_design(b)} (energy "
                     f"{b['energy_yield_median']:.1%}, nadir {b['nadir_p5_Hz']:.2f} Hz in the "
                     f"5 % series, {b['outside_p95']:.0%} of the time outside 49.9-50.1 Hz in "
                     f"the 95 % series).{extra}")
    p36 = res.get("pareto_36")
    if p36:
        L += ["", "At 36 % wind share (Sec. 6.5; the thesis's gains, β0 = "
              f"{', '.join(f'{b:g}' for b in OFFSET_GRID)}°, normal wind), the least "
              f"deloading that meets each criterion in ≥ {SEED_SHARE:.0%} of the series, per "
              "regulator (median energy yield against MPPT 0° at 36 %):", ""]
        for name, e in p36["least_deloading"].items():
            if e["met"]:
                per = "; ".join(f"{LAB[r]}: {_design(x)} ({x['energy_yield_median']:.1%})" if x
                                else f"{LAB[r]}: not met up to {max(OFFSET_GRID):g}°"
                                for r, x in e["per_regulator"].items())
                L.append(f"- Criterion {name} ({e['criterion']}): {per}.")
            else:
                b = e["best_achievable"]
                L.append(f"- Criterion {name} ({e['criterion']}): not met at any offset; "
                         f"closest {_design(b)}, in {b[f'share_{name}']:.0%} of the series.")
    L += ["", "Non-dominated designs (energy yield against median frequency std):", "",
          "| design | energy yield median [5 %] | f std median [mHz] | nadir 5 % [Hz] | "
          "time outside, 95 % [%] | meets A | meets B |", "|---|---|---|---|---|---|---|"]
    for r in par["front"]:
        L.append(f"| {_design(r)} | {r['energy_yield_median']:.1%} [{r['energy_yield_p5']:.1%}] "
                 f"| {r['f_std_median_Hz'] * 1000:.0f} | {r['nadir_p5_Hz']:.2f} | "
                 f"{r['outside_p95'] * 100:.0f} | {r['share_A']:.0%} | {r['share_B']:.0%} |")
    if PARETO_FIGURE in res["figures"]:
        L += ["", figure_md(f"{prefix}{PARETO_FIGURE}",
                            "Pareto front over pitch offset and gains: energy yield against "
                            "frequency quality, filled markers the non-dominated designs of the "
                            "table above (left); the share of series meeting criterion B "
                            "(right; markers as on the left).  Read: towards the lower "
                            "right is more energy and a smoother frequency; on the right, a "
                            "design above the dotted line meets criterion B.")]
    return "\n".join(L) + "\n"
