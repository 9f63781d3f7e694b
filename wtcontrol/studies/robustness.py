"""The robustness map: which of the thesis's conclusions survive the parameters it
left open, the wind share at which f-reg overtakes P-reg, and the least deloading with its
uncertainty.

Design: the map parameters of :data:`wtcontrol.analysis.uncertainty.MAP_PARAMETERS` (T_w with the
governor gains by Kundur's rule, the governor gain scale, the normal-wind TI, the farm's
spacing, the island inertia, the load damping; the farm-scale wind's layout, coherence decay
and low-frequency level; the speed PI's two gains and the regulators' four, +/- 50 %),
sampled by a Latin hypercube (full: 200
points; first-order sensitivity indices by RBD-FAST) or SALib's Saltelli scheme
(``design="saltelli"``: n (d + 2) points, Sobol first-order and total indices).
Every point runs on ``seeds`` pairs of wind series (normal seeds from 1000 that stay in the
normal band at the nominal TI, extreme seeds from 2000), through
:func:`wtcontrol.runs.sweep.run_sweep` (resumable: one file per batch of cases; local cores or Dask). Runs
per point and seed pair, shared between the three questions:

* every case :func:`wtcontrol.studies.ch6_island.evaluate` needs (the claims of Secs.
  6.3-6.6 and Ch. 8): 21 runs;
* MPPT, f-reg, P-reg, c-reg at every offset of :data:`OFFSETS` (least deloading);
* f-reg and P-reg at 3.3° at every wind share of :data:`SHARES` (crossover), the farm
  rating scaled in the 22 % island (:func:`wtcontrol.analysis.uncertainty.farm_rating_MVA`).

Per claim and point: the share of seed pairs in which it holds (a pair whose series left
the normal band at that point's TI, or whose run failed, is left out and counted); the
verdict by :func:`wtcontrol.analysis.uncertainty.verdict`; the Sobol indices of the share.

Crossover (Ch. 8: "frequency control is superior when the wind power penetration exceeds
approximately 25 %"): the report's rule for "f-reg beats P-reg" (Sec. 6.5 claim: lower
frequency std, max |Δf|, peaks and dips, each beyond the resolution of
:mod:`wtcontrol.studies.judgement`, at 3.3°); margin = min of the four relative margins;
crossover by :func:`wtcontrol.analysis.uncertainty.crossover_share` per point and seed pair.

Least deloading: per point and regulator, the least offset of :data:`OFFSETS` at which a
criterion holds in >= 95 % of the seed pairs (normal wind, 22 % island); its energy yield
(median over the seeds, relative to MPPT 0° at the same point and seed).  Criteria
(:data:`CRITERIA`): the Ch. 2 limit -- the frequency never below 49.5 Hz -- and the Nordic
normal band -- at least 99 % of the time within 49.9-50.1 Hz (thesis Ch. 2, Nordic grid
code [16]).  Reported as a band (5 / 50 / 95 % over the points).

Writes ``<out>/robustness/summary.json`` and the figures; runs in ``<out>/robustness/runs``.
"""

from __future__ import annotations

import math
import os
import sys
import textwrap
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from wtcontrol.analysis import uncertainty as rb
from wtcontrol.core.names import REGULATORS
from wtcontrol.runtime.files import write_json_atomic
from wtcontrol.studies import ch6_island
from wtcontrol.studies.criteria import CRITERIA as _CRIT

REGS = REGULATORS
LAB = ch6_island.REG_LABEL
OFF = ch6_island.OFFSETS  # "0°" -> -1, "3.3°", "6.0°"
FULL: dict[str, Any] = {"design": "lhs", "n": 200, "seeds": 20, "duration": 600.0}
"""The full map: a Latin hypercube of 200 points, 20 seed pairs, 600-s runs (at least
200 points x 20 seeds; 228 000 runs).  Chosen over the Saltelli design with 32 base
samples (256 points, 291 840 runs, ~25 % longer) to fit about 3 hours on 2 cores;
its cost is first-order indices only (RBD-FAST), where Saltelli N = 32 would add total
indices -- with bootstrap half-widths of the order of the indices at that N.  ``design=
"saltelli"`` (``wtcontrol robustness --design saltelli --points 32``) runs that design."""
QUICK: dict[str, Any] = {"design": "lhs", "n": 4, "seeds": 2, "duration": 120.0}
"""Quick: 4 points, 2 seed pairs of 120 s (every parameter varied: the farm-scale wind's
coherence roots take ~40 ms per geometry and worker process)."""
OFFSETS = (-1.0, 0.0, 1.0, 2.0, 3.3, 4.5, 6.0, 8.0)
QUICK_OFFSETS = (-1.0, 3.3, 6.0)
SHARES = (0.15, 0.20, 0.25, 0.30, 0.35, 0.40, 0.45)
QUICK_SHARES = (0.15, 0.25, 0.35, 0.45)
THESIS_CROSSOVER = 0.25
SEED_SHARE = 0.95
CRITERIA: dict[str, dict[str, Any]] = {k: _CRIT[k] for k in ("limit", "band")}
DESIGN_SEED = 14
NORMAL_SEED0, EXTREME_SEED0 = 1000, 2000


# ------------------------------------------------------------------------------------------
# The cases
# ------------------------------------------------------------------------------------------
def settings(quick: bool = False, points: int | None = None, seeds: int | None = None,
             duration: float | None = None, design: str | None = None) -> dict[str, Any]:
    """The run's settings: quick or full, with the given entries overriding.

    Parameters
    ----------
    quick : bool
        Start from the quick settings instead of :data:`FULL`.
    points : int, optional
        Design points: a Latin hypercube of that many unless ``design`` says otherwise (for
        ``"saltelli"`` the number of base samples).
    seeds : int, optional
        Seed pairs (normal, extreme) per point.
    duration : float, optional
        The length of every run [s], 10-3600 s.
    design : str, optional
        The design method (:data:`~wtcontrol.analysis.uncertainty.DESIGN_METHODS`).

    Returns
    -------
    dict
        ``n``, ``design``, ``seeds``, ``duration``, ``hold``, ``offsets`` [deg] and ``shares``.

    Raises
    ------
    ParameterError
        If points or seeds are below 1 or the duration is outside 10-3600 s.
    """
    base = dict(QUICK if quick else FULL)
    if points is not None:
        base["n"] = int(points)
        base["design"] = design or "lhs"
    elif design is not None:
        base["design"] = design
    if seeds is not None:
        base["seeds"] = int(seeds)
    if duration is not None:
        base["duration"] = float(duration)
    from wtcontrol.core.params import ParameterError

    if base["n"] < 1 or base["seeds"] < 1 or not 10.0 <= base["duration"] <= 3600.0:
        raise ParameterError(f"robustness: points {base['n']}, seeds {base['seeds']}, "
                             f"duration {base['duration']} s: need >= 1, >= 1, 10-3600 s")
    base.setdefault("hold", ())
    base["offsets"] = QUICK_OFFSETS if quick else OFFSETS
    base["shares"] = QUICK_SHARES if quick else SHARES
    return base


def _point(x: np.ndarray) -> dict[str, float]:
    return {p.name: float(v) for p, v in zip(rb.MAP_PARAMETERS, x, strict=True)}


def sweep_mapping(X: np.ndarray, seeds_n: list[int], seeds_x: list[int], duration: float,
                  offsets=OFFSETS, shares=SHARES) -> dict[str, Any]:
    """The sweep of every design point, as a mapping for :func:`wtcontrol.runs.sweep.sweep_from_mapping`.

    Parameters
    ----------
    X : numpy.ndarray
        The design points, shape (points, parameters): the map's parameters
        (:data:`~wtcontrol.analysis.uncertainty.MAP_PARAMETERS`).
    seeds_n : list of int
        The normal-wind seeds.
    seeds_x : list of int
        The extreme-wind seeds.
    duration : float
        The length of every run [s].
    offsets : sequence of float
        The pitch offsets of the deloading scan [deg].
    shares : sequence of float
        The wind shares of the crossover search (0-1).

    Returns
    -------
    dict
        The sweep's mapping (``name``, ``description``, ``base``, ``factors``).
    """
    groups: list[dict[str, Any]] = []
    ratings = [rb.farm_rating_MVA(s) for s in shares]
    for x in X:
        pt = _point(x)
        # MPPT has no regulator gains: its runs in groups of their own
        m22, m36 = rb.model_overrides(pt, "22%"), rb.model_overrides(pt, "36%")
        p22, p36 = (rb.model_overrides(pt, "22%", "f-reg"),
                    rb.model_overrides(pt, "36%", "f-reg"))
        wn, wx = rb.wind_overrides(pt, "normal"), rb.wind_overrides(pt, "extreme")
        offs = sorted(set(offsets) | {-1.0, 3.3, 6.0})
        n22 = {"seed": seeds_n, **p22, **wn}
        x22 = {"seed": seeds_x, "kind": "extreme", **p22, **wx}
        n36 = {"seed": seeds_n, "case": "36%", **p36, **wn}
        groups += [
            {"seed": seeds_n, **m22, **wn, "regulator": "mppt", "beta0": offs},
            {**n22, "regulator": ["f-reg", "p-reg", "c-reg"], "beta0": offs},
            {"seed": seeds_x, "kind": "extreme", **m22, **wx, "regulator": "mppt",
             "beta0": [-1.0, 3.3]},
            {**x22, "regulator": ["f-reg", "p-reg", "c-reg"], "beta0": 3.3},
            {"seed": seeds_n, "case": "36%", **m36, **wn, "regulator": "mppt", "beta0": -1.0},
            {**n36, "regulator": ["f-reg", "p-reg", "c-reg"], "beta0": 3.3},
            {**n22, "regulator": "p-reg", "pitch_regulated": False, "beta0": [-1.0, 3.3]},
            {**n22, "regulator": ["f-reg", "p-reg"], "beta0": 3.3, "wf_s_base": ratings},
        ]
    return {"name": "robustness", "description": "robustness map (wtcontrol/studies/"
            "robustness.py)", "base": {"duration": float(duration), "case": "22%",
                                        "wind": {"kind": "normal", "seed": seeds_n[0]}},
            "factors": groups}


def seeds_for(n: int, duration: float) -> dict[str, list[int]]:
    """The wind seeds of the map: normal seeds that stay in the band, and extreme seeds.

    Parameters
    ----------
    n : int
        Seeds of each kind.
    duration : float
        The series' length [s].

    Returns
    -------
    dict of str to list of int
        ``normal`` (:func:`~wtcontrol.studies.ch6_statistics.normal_seeds`), ``extreme``
        (from 2000) and ``normal_rejected``.
    """
    from wtcontrol.studies.ch6_statistics import normal_seeds

    ok, rejected = normal_seeds(n, duration)
    return {"normal": ok, "extreme": list(range(EXTREME_SEED0, EXTREME_SEED0 + n)),
            "normal_rejected": rejected}


# ------------------------------------------------------------------------------------------
# From the table to the three answers
# ------------------------------------------------------------------------------------------
_PARAM_COLS = ("h1_t_w", "h1_kp", "h1_h_inertia", "isl_ki", "isl_d_load", "speed_kp",
               "speed_ki", "reg_k_fs", "reg_k_fp", "reg_k_ps", "reg_k_pp")
_KEY_COLS = ("kind", "case", "regulator", "beta0", "pitch_regulated", "wf_s_base", "seed",
             *_PARAM_COLS, "spacing_m", "ti", "model", "layout", "decay_scale", "lf_level")


def _keys(pt: dict[str, float], reg: str, kind: str = "normal", case: str = "22%"
          ) -> dict[str, Any]:
    """The table's key columns of a point's run of ``reg`` (its model and wind overrides;
    MPPT's regulator gains None, as in the table)."""
    prm = rb.model_overrides(pt, case, reg)
    return {**{c: prm.get(c) for c in _PARAM_COLS}, **rb.wind_overrides(pt, kind)}


def _norm(v):
    if v is None:
        return None
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, float, np.integer, np.floating)):
        f = float(v)
        return None if math.isnan(f) else f
    return v


#: the key columns that tell a point's runs apart (the rest of :data:`_KEY_COLS`, the
#: model and wind overrides, is the point's: :func:`_keys`)
_RUN_COLS = ("kind", "case", "regulator", "beta0", "pitch_regulated", "wf_s_base", "seed")


def _norm_column(col) -> list:
    """:func:`_norm` of every value of a table column, vectorised for numeric columns."""
    v = col.to_numpy()
    if v.dtype.kind == "b":
        return v.tolist()
    if v.dtype.kind in "iuf":
        f = v.astype(float)
        out = f.astype(object)
        out[np.isnan(f)] = None
        return out.tolist()
    return [_norm(x) for x in v.tolist()]


#: what a run's metrics count as a number (as ``frame.to_dict("records")`` boxes them)
_NUMBER = (int, float, np.integer, np.floating)


class _Metrics(Mapping):
    """One row's numbers by column (every int or float value of the row that is not a
    bool, as float): the ``metrics`` of a run for :func:`wtcontrol.studies.ch6_island.evaluate`,
    read from the table's columns when asked for."""

    __slots__ = ("_tab", "_i")

    def __init__(self, tab: _Table, i: int):
        self._tab, self._i = tab, i

    def __getitem__(self, c: str) -> float:
        vals = self._tab.values.get(c)
        if vals is None:
            raise KeyError(c)
        v = vals[self._i]
        if isinstance(v, _NUMBER) and not isinstance(v, bool):
            return float(v)
        raise KeyError(c)

    def __iter__(self):
        i = self._i
        return (c for c, vals in self._tab.values.items()
                if isinstance(vals[i], _NUMBER) and not isinstance(vals[i], bool))

    def __len__(self) -> int:
        return sum(1 for _ in self)


class _Table:
    """The sweep table indexed once by the settings that identify a run: by the point's
    model and wind overrides, then by the run's own settings (:data:`_RUN_COLS`); a run
    is a row number, its values read from the table's columns."""

    def __init__(self, frame):
        # the factors by name: the sweep table names its columns with their units
        # (beta0_deg, ...); without this rename the offset would drop out of the key
        frame = frame.rename(columns={col: name for name, col
                                      in frame.attrs.get("factor_columns", {}).items()})
        cols = [c for c in _KEY_COLS if c in frame.columns]
        self.cols = cols
        self.pt_cols = [c for c in cols if c not in _RUN_COLS]
        self.run_cols = [c for c in cols if c in _RUN_COLS]
        n = len(frame)
        pt = (zip(*(_norm_column(frame[c]) for c in self.pt_cols), strict=True)
              if self.pt_cols else iter([()] * n))
        run = (zip(*(_norm_column(frame[c]) for c in self.run_cols), strict=True)
               if self.run_cols else iter([()] * n))
        self.index: dict[tuple, dict[tuple, int]] = {}
        for i, (a, b) in enumerate(zip(pt, run, strict=True)):
            self.index.setdefault(a, {})[b] = i  # a key given twice: the later row
        #: every column's values (the row's as frame.to_dict("records") gives them)
        self.values: dict[str, list] = {str(c): frame[c].tolist() for c in frame.columns}
        self.status = self.values.get("status", [None] * n)

    def point_key(self, keys: Mapping[str, Any]) -> tuple:
        """The point part of a run's key from its model and wind overrides (:func:`_keys`)."""
        return tuple(_norm(keys.get(c)) for c in self.pt_cols)

    def find(self, pt: tuple, **kw) -> int | None:
        """The row of the run of point key ``pt`` with the run settings ``kw``, or None."""
        rows = self.index.get(pt)
        if rows is None:
            return None
        return rows.get(tuple(_norm(kw.get(c)) for c in self.run_cols))

    def row(self, i: int) -> dict[str, Any]:
        """Row ``i`` as a dict (column to value)."""
        return {c: vals[i] for c, vals in self.values.items()}

    def get(self, **kw) -> dict[str, Any] | None:
        """The row of the run with the settings ``kw`` (point and run columns), or None."""
        i = self.find(self.point_key(kw), **kw)
        return None if i is None else self.row(i)


def _runs_for(tab: _Table, pt: dict[str, float], sn: int, sx: int,
              keys=None) -> dict[str, dict] | None:
    """The runs of one point and seed pair keyed as ch6_island.evaluate expects; None if one
    is missing or not ok.  ``keys(reg, kind, case)``: the point key of a run
    (:meth:`_Table.point_key` of :func:`_keys`), default computed here."""
    key = ch6_island.key
    if keys is None:
        def keys(reg, kind, case):
            return tab.point_key(_keys(pt, reg, kind, case))

    def spec(reg, off, kind="normal", case="22%", pitch=True):
        return keys(reg, kind, case), dict(kind=kind, case=case, regulator=reg,
                                           beta0=OFF[off], pitch_regulated=pitch,
                                           seed=sx if kind == "extreme" else sn)

    want = {}
    for reg in ("mppt", "f-reg", "p-reg"):
        for off in OFF:
            want[key(reg, off)] = spec(reg, off)
    for kind in ("normal", "extreme"):
        want[key("mppt", "0°", kind)] = spec("mppt", "0°", kind)
        want[key("mppt", "3.3°", kind)] = spec("mppt", "3.3°", kind)
        for reg in ("f-reg", "p-reg", "c-reg"):
            want[key(reg, "3.3°", kind)] = spec(reg, "3.3°", kind)
    want[key("mppt", "0°", case="36%")] = spec("mppt", "0°", case="36%")
    for reg in ("f-reg", "p-reg", "c-reg"):
        want[key(reg, "3.3°", case="36%")] = spec(reg, "3.3°", case="36%")
    for off in ("0°", "3.3°"):
        want[key("p-reg", off, pitch=False)] = spec("p-reg", off, pitch=False)
    runs = {}
    for k, (ptk, sel) in want.items():
        i = tab.find(ptk, **sel)
        if i is None or tab.status[i] != "ok":
            return None
        runs[k] = {"status": "ok", "metrics": _Metrics(tab, i)}
    return runs


def _margin(f, p) -> float:
    """f-reg's margin over P-reg: > 0 iff the Sec. 6.5 claim's rule holds (lower std, max
    |Δf|, peaks and dips, each beyond the resolution of :mod:`wtcontrol.studies.judgement`);
    the smallest of the four relative margins."""
    from wtcontrol.studies.judgement import F_RESOLUTION, STD_RESOLUTION

    rf, rs = F_RESOLUTION.value, STD_RESOLUTION.value * 1e-3
    return min((p["f_std_Hz"] - f["f_std_Hz"] - rs) / p["f_std_Hz"],
               (p["max_abs_deviation_Hz"] - f["max_abs_deviation_Hz"] - rf)
               / p["max_abs_deviation_Hz"],
               (p["zenith_Hz"] - f["zenith_Hz"] - rf) / max(p["zenith_Hz"] - 50.0, rf),
               (f["nadir_Hz"] - p["nadir_Hz"] - rf) / max(50.0 - p["nadir_Hz"], rf))


def _meets(r, crit, status: str | None = None) -> bool:
    """Whether run ``r`` (its metrics; its status ``status``, else ``r["status"]``) meets a
    criterion of :data:`CRITERIA`."""
    if r is None or (r["status"] if status is None else status) != "ok":
        return False
    if "nadir_min_Hz" in crit and not r["nadir_Hz"] >= crit["nadir_min_Hz"]:
        return False
    return not ("fraction_outside_max" in crit
                and not r["fraction_outside_49_9_50_1"] <= crit["fraction_outside_max"])


class _Now:
    """A result computed here, with the ``result()`` of a future."""

    def __init__(self, value):
        self.value = value

    def result(self):
        return self.value


class _Later:
    """A sensitivity computed in a pool, or here if the pool cannot (a worker lost)."""

    def __init__(self, fut, args):
        self.fut, self.args = fut, args

    def result(self):
        try:
            return self.fut.result()
        except Exception:  # noqa: BLE001 - a broken pool: the same computation here
            return rb.sensitivity(*self.args, seed=DESIGN_SEED)


def _sensitivities(X: np.ndarray, ys: list, method: str, pool=None) -> list:
    """:func:`~wtcontrol.analysis.uncertainty.sensitivity` of each output in ``ys`` (None:
    no indices), as futures: submitted to ``pool`` when one is given (the same seeded
    computation, so the same indices), else computed here."""
    out = []
    for y in ys:
        if y is None:
            out.append(_Now(None))
        elif pool is None:
            out.append(_Now(rb.sensitivity(X, y, method, seed=DESIGN_SEED)))
        else:
            try:
                out.append(_Later(pool.submit(rb.sensitivity, X, y, method,
                                              seed=DESIGN_SEED), (X, y, method)))
            except Exception:  # noqa: BLE001 - a pool that takes no more work
                out.append(_Now(rb.sensitivity(X, y, method, seed=DESIGN_SEED)))
    return out


def analyse(frame, X: np.ndarray, seeds: dict[str, list[int]], st: dict[str, Any],
            pool=None) -> dict[str, Any]:
    """The claims map, crossover and deloading bands from the sweep's table.

    Parameters
    ----------
    frame : pandas.DataFrame
        The sweep's table (:func:`~wtcontrol.runs.sweep.run_sweep`).
    X : numpy.ndarray
        The design points, shape (points, parameters): the map's parameters
        (:data:`~wtcontrol.analysis.uncertainty.MAP_PARAMETERS`).
    seeds : dict of str to list of int
        The seeds (:func:`seeds_for`).
    st : dict
        The settings (:func:`settings`).
    pool : concurrent.futures.Executor, optional
        Worker processes for the sensitivity indices (the same indices as without).

    Returns
    -------
    dict
        ``claims`` (per claim its seed share at each point and its verdict,
        :func:`~wtcontrol.analysis.uncertainty.verdict`), ``skipped_pairs``, ``pairs``,
        ``crossover``, ``deloading`` and ``offsets``.
    """
    tab = _Table(frame)
    npts = len(X)
    pairs = min(len(seeds["normal"]), len(seeds["extreme"]))
    pts = [_point(X[p]) for p in range(npts)]
    pkeys: dict[tuple, tuple] = {}  # (point, regulator, wind kind, island case): its key

    def pkey(p: int, reg: str, kind: str = "normal", case: str = "22%") -> tuple:
        k = (p, reg, kind, case)
        got = pkeys.get(k)
        if got is None:
            got = pkeys[k] = tab.point_key(_keys(pts[p], reg, kind, case))
        return got

    claims0 = None
    holds = []  # per point: array (pairs_ok, claims)
    skipped = np.zeros(npts, int)
    for p in range(npts):
        rows = []
        for i in range(pairs):
            runs = _runs_for(tab, pts[p], seeds["normal"][i], seeds["extreme"][i],
                             keys=lambda reg, kind, case, p=p: pkey(p, reg, kind, case))
            if runs is None:
                skipped[p] += 1
                continue
            cl = ch6_island.evaluate(runs, None)["claims"]
            claims0 = claims0 or cl
            rows.append([c["holds"] for c in cl])
        holds.append(np.array(rows, bool) if rows else np.zeros((0, 0), bool))
    method = st["design"]
    # the claims' shares and verdicts; their sensitivity indices (RBD-FAST's bootstrap:
    # most of the analysis's CPU) in the pool's workers, while the crossover and the
    # deloading are worked out here
    claim_parts = []
    if claims0 is not None:
        for j, c0 in enumerate(claims0):
            shares = np.array([h[:, j].mean() if h.shape[0] else math.nan for h in holds])
            claim_parts.append((c0, shares, rb.verdict(shares, X)))
    sens_claims = _sensitivities(X, [sh if np.isfinite(sh).all() else None
                                     for _, sh, _ in claim_parts], method, pool)
    col = tab.values
    status = tab.status
    # crossover
    shares_grid = list(st["shares"])
    ratings = [rb.farm_rating_MVA(s) for s in shares_grid]
    cross = []
    cross_point = []
    for p in range(npts):
        kp = pkey(p, "f-reg")
        vals = []
        for sn in seeds["normal"][:pairs]:
            m = []
            for w in ratings:
                f = tab.find(kp, kind="normal", case="22%", beta0=3.3, pitch_regulated=True,
                             regulator="f-reg", seed=sn, wf_s_base=w)
                q = tab.find(kp, kind="normal", case="22%", beta0=3.3, pitch_regulated=True,
                             regulator="p-reg", seed=sn, wf_s_base=w)
                m.append(_margin(_Metrics(tab, f), _Metrics(tab, q))
                         if f is not None and q is not None
                         and status[f] == status[q] == "ok" else math.nan)
            c = rb.crossover_share(shares_grid, m)
            if c["censored"] != "not evaluated":
                cross.append({"point": p, "seed": sn, **c, "margins": m})
                vals.append(c["share"])
        cross_point.append(float(np.median(vals)) if vals else math.nan)
    cp = np.array(cross_point)
    sens_cross = _sensitivities(X, [cp if cross and np.all(np.isfinite(cp)) else None],
                                method, pool)
    cv = np.array([c["share"] for c in cross])
    cens = [c["censored"] for c in cross]
    crossover: dict[str, Any] = {
        "shares": shares_grid, "n": len(cross),
        "below": cens.count("below"), "above": cens.count("above"),
        "thesis": THESIS_CROSSOVER,
        "rule": "f-reg beats P-reg at 3.3°: lower frequency std, max |Δf|, peaks and dips, "
                "each beyond the resolution (the Sec. 6.5 claim's rule); crossover = the "
                "lowest share above which it holds at every share of the grid (linear "
                "interpolation of the margin)",
        "realised_by": "farm rating scaled in the 22 % island: share = S_farm / 285 MVA "
                       "(load 203 MW and the six units unchanged)",
        "per_point_median": cross_point, "values": cross}
    if cv.size:
        crossover.update({"median": float(np.median(cv)), "p5": float(np.percentile(cv, 5)),
                          "p95": float(np.percentile(cv, 95)),
                          "share_below_thesis": float(np.mean(cv < THESIS_CROSSOVER))})
    # least deloading: each run and its MPPT 0° reference looked up once for both criteria
    offs = sorted(set(st["offsets"]) | {-1.0, 3.3, 6.0})
    seeds_n = seeds["normal"][:pairs]
    run = dict(kind="normal", case="22%", pitch_regulated=True)
    found: dict[str, list] = {}  # per regulator, per point, per offset: (met counts, yields)
    for reg in REGS:
        per_point = []
        for p in range(npts):
            k_reg, k_mppt = pkey(p, reg), pkey(p, "mppt")
            refs = [tab.find(k_mppt, regulator="mppt", beta0=-1.0, seed=sn, **run)
                    for sn in seeds_n]
            per_off = []
            for b in offs:
                counted, y = [], []
                for sn, ref in zip(seeds_n, refs, strict=True):
                    r = tab.find(k_reg, regulator=reg, beta0=b, seed=sn, **run)
                    if r is None or status[r] == "wind rejected":
                        continue
                    counted.append(r)
                    if status[r] == "ok" and ref is not None and status[ref] == "ok":
                        y.append(col["energy_MWh"][r] / col["energy_MWh"][ref])
                per_off.append((counted, float(np.median(y)) if y else math.nan))
            per_point.append(per_off)
        found[reg] = per_point
    deload: dict[str, Any] = {}
    for cname, crit in CRITERIA.items():
        per_reg = {}
        for reg in REGS:
            least, cost = [], []
            for p in range(npts):
                met, yields = [], []
                for counted, y in found[reg][p]:
                    n = len(counted)
                    ok_n = sum(_meets(_Metrics(tab, r), crit, status[r]) for r in counted)
                    met.append(n > 0 and ok_n >= SEED_SHARE * n - 1e-9)
                    yields.append(y)
                lo = rb.least_offset(offs, met)
                least.append(lo)
                cost.append(None if lo is None else 1.0 - yields[offs.index(lo)])
            per_reg[reg] = {"least_offset": least, "energy_cost": cost,
                            "offset_band": rb.band(least, max(offs)),
                            "cost_band": rb.band(cost, 1.0)}
        deload[cname] = {"criterion": crit["text"], "per_regulator": per_reg}
    if cv.size and np.all(np.isfinite(cp)):
        crossover["sensitivity"] = sens_cross[0].result()
    claim_rows = []
    for (c0, shares, v), fut in zip(claim_parts, sens_claims, strict=True):
        sens = fut.result()
        dom = None
        if sens is not None:
            idx = sens["ST"] if sens["ST"] is not None else sens["S1"]
            dom = sens["names"][int(np.nanargmax(idx))]
        claim_rows.append({"claim": c0["claim"], "thesis": c0["thesis"], "kind": c0["kind"],
                           "rule": c0["note"], "shares": [None if not math.isfinite(s)
                                                          else float(s) for s in shares],
                           "mean_share": v["mean_share"], **{f"v_{k}": v[k] for k in v},
                           "sensitivity": sens,
                           "dominant": dom or v.get("parameter")})
    return {"claims": claim_rows, "skipped_pairs": skipped.tolist(), "pairs": pairs,
            "crossover": crossover, "deloading": deload, "offsets": offs}


# ------------------------------------------------------------------------------------------
# Figures
# ------------------------------------------------------------------------------------------
FIGS = {"claims": "fig_robust_claims.png", "sobol": "fig_robust_sobol.png",
        "crossover": "fig_robust_crossover.png", "deloading": "fig_robust_deloading.png"}
_COL = {"robust": "tab:green", "does not hold": "tab:red"}


def _map_params(res_params: list[dict[str, Any]] | None) -> list[dict[str, Any]]:
    """The map's parameters of a result (its ``parameters`` record: a published map may
    have been made over other parameters than the installed code's), else the installed
    ones."""
    if res_params:
        return [p for p in res_params if p.get("used_in", "map") == "map"]
    return [{"name": p.name, "label": p.label, "unit": p.unit} for p in rb.MAP_PARAMETERS]


def _claims_figure(cl: list[dict[str, Any]], X: np.ndarray, path: Path,
                   res_params: list[dict[str, Any]] | None = None) -> str:
    """Each claim's seed share against its dominant parameter (one panel a claim)."""
    import matplotlib.pyplot as plt

    from wtcontrol.plotting import save_figure

    params = _map_params(res_params)
    names = [p["name"] for p in params]
    nc = 4
    nr = math.ceil(len(cl) / nc)
    fig, axes = plt.subplots(nr, nc, figsize=(15, 2.7 * nr), squeeze=False)
    for k, (ax, c) in enumerate(zip(axes.flat, cl, strict=False), start=1):
        j = names.index(c["dominant"]) if c["dominant"] in names else 0
        s = np.array([np.nan if v is None else v for v in c["shares"]], float)
        ax.plot(X[:, j], s * 100, "o", ms=3,
                color=_COL.get(c["v_verdict"], "tab:blue"))
        if c["v_boundary"] is not None and c["v_parameter"] == names[j]:
            ax.axvline(c["v_boundary"], color="0.4", ls="--", lw=0.8)
        ax.set_ylim(-5, 105)
        ax.set_xlabel(f"{params[j]['label']} [{params[j]['unit']}]", fontsize=7)
        ax.set_ylabel("series holding [%]", fontsize=7)
        ax.set_title(textwrap.fill(f"C{k}. {c['claim']}", 62) + f"\n[{c['v_verdict']}]",
                     fontsize=6.5)
        ax.tick_params(labelsize=6)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(cl):]:
        ax.axis("off")
    from matplotlib.lines import Line2D

    marks = [Line2D([], [], ls="none", marker="o", ms=4, color=_COL["robust"],
                    label="one design point: share of its seed pairs in which the claim holds "
                          "(claim robust)"),
             Line2D([], [], ls="none", marker="o", ms=4, color=_COL["does not hold"],
                    label="… (claim does not hold)"),
             Line2D([], [], ls="none", marker="o", ms=4, color="tab:blue",
                    label="… (claim depends on a parameter or on the series)"),
             Line2D([], [], color="0.4", ls="--", lw=0.8,
                    label="boundary of a 'depends on X' verdict")]
    top = 0.97 - 0.4 / (2.7 * nr)  # the titles' room, and 0.4 inch for the legend
    fig.legend(handles=marks, loc="upper center", ncol=4, fontsize=7, frameon=False)
    fig.subplots_adjust(left=0.05, right=0.99, bottom=0.04, top=top, wspace=0.3,
                        hspace=1.25)  # fixed: tight_layout over 30 panels takes seconds
    # laid out: saved in one drawing pass (no tight bounding box, ~1 s less)
    fig.wt_tight = False
    return save_figure(fig, path, dpi=80).name


def figures(res: dict[str, Any], X: np.ndarray, out: Path, pool=None) -> list[str]:
    """Draw the map's figures into a folder, or copy them from the user cache.

    Copied when this code drew them from the same data
    (:func:`wtcontrol.plotting.cached_drawing`).

    Parameters
    ----------
    res : dict
        The analysis (:func:`analyse`) with the map's parameters.
    X : numpy.ndarray
        The design points, shape (points, parameters): the map's parameters
        (:data:`~wtcontrol.analysis.uncertainty.MAP_PARAMETERS`).
    out : pathlib.Path
        The folder.
    pool : concurrent.futures.Executor, optional
        An executor (the shared workers of ``wtcontrol reproduce``) for the claims figure.

    Returns
    -------
    list of str
        The figures' file names.
    """
    from wtcontrol.plotting import cached_drawing

    return cached_drawing(out, _draw_figures, res, X, executor=pool)


def _draw_figures(res: dict[str, Any], X: np.ndarray, out: Path, pool=None) -> list[str]:
    import matplotlib.pyplot as plt

    from wtcontrol.plotting import save_figure

    files = []
    params = _map_params(res.get("parameters"))
    names = [p["name"] for p in params]
    cl = res["claims"]
    if cl:
        # the largest figure (~2 s): in a worker of the shared pool when one is given,
        # beside the others drawn here
        rp = res.get("parameters")
        claims = (pool.submit(_claims_figure, cl, X, out / FIGS["claims"], rp)
                  if pool is not None else _claims_figure(cl, X, out / FIGS["claims"], rp))
        files.append(claims)
        # Sobol
        mat = np.full((len(cl), len(names)), np.nan)
        for i, c in enumerate(cl):
            s = c["sensitivity"]
            if s is not None:
                mat[i] = s["ST"] if s["ST"] is not None else s["S1"]
        fig, ax = plt.subplots(figsize=(8, 0.28 * len(cl) + 1.5))
        im = ax.imshow(np.clip(mat, 0, 1), aspect="auto", cmap="viridis", vmin=0, vmax=1)
        ax.set_xticks(range(len(names)),
                      [textwrap.fill(p["label"], 12) for p in params], fontsize=6)
        ax.set_yticks(range(len(cl)), [f"C{k}. " + textwrap.shorten(c["claim"], 66,
                                                                   placeholder="…")
                                       for k, c in enumerate(cl, start=1)], fontsize=6)
        ax.set_xlabel("uncertain parameter", fontsize=7)
        ax.set_ylabel("claim", fontsize=7)
        kind = next((c["sensitivity"]["method"] for c in cl if c["sensitivity"]), "none")
        ax.set_title(f"sensitivity of each claim's seed share ({kind}; blank: constant "
                     "share)", fontsize=8)
        idx = "total index S_T" if "Sobol" in kind else "first-order index S_1"
        fig.colorbar(im, ax=ax, fraction=0.03).set_label(f"{idx} [-]", fontsize=7)
        fig.tight_layout()  # and the tight bounding box: tight_layout clips the long labels
        files.append(save_figure(fig, out / FIGS["sobol"]).name)
    cr = res["crossover"]
    if cr["n"]:
        fig, ax = plt.subplots(figsize=(6.5, 3.6))
        v = np.array([c["share"] for c in cr["values"]]) * 100
        edges = np.arange(12.5, 50.0, 2.5)
        ax.hist(v, bins=edges, color="tab:blue", alpha=0.8,
                label="crossovers, one per design point × seed pair")
        ax.axvline(THESIS_CROSSOVER * 100, color="k", ls="--", label="thesis: ~25 %")
        for k, (s, lab) in enumerate(((61.5 / 285 * 100, "22 % island"),
                                      (61.5 / 169 * 100, "36 % island"))):
            ax.axvline(s, color="0.5", ls=":", lw=0.8,
                       label="our two island cases (22 %, 36 %)" if k == 0 else None)
            ax.text(s, ax.get_ylim()[1] * 0.9, lab, fontsize=7, rotation=90, va="top")
        ax.set_xlabel("crossover wind share: f-reg beats P-reg above it [%]")
        ax.set_ylabel("number of point × seed pairs")
        ax.set_title(f"{cr['n']} crossovers; at/below {min(cr['shares']):.0%}: {cr['below']}, "
                     f"above {max(cr['shares']):.0%}: {cr['above']}", fontsize=8)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.wt_tight = False
        files.append(save_figure(fig, out / FIGS["crossover"]).name)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, d in zip(axes, res["deloading"].values(), strict=True):
        for k, reg in enumerate(REGS):
            b = d["per_regulator"][reg]["offset_band"]
            if not b.get("n"):
                continue
            hi = b["p95"] if b["p95"] is not None else max(res["offsets"]) + 1
            lo = b["p5"] if b["p5"] is not None else max(res["offsets"]) + 1
            med = b["p50"] if b["p50"] is not None else max(res["offsets"]) + 1
            ax.plot([k, k], [lo, hi], color="tab:blue", lw=6, alpha=0.4,
                    label="5–95 % of the design points" if k == 0 else None)
            ax.plot(k, med, "ko", label="median over the design points" if k == 0 else None)
        ax.axhline(max(res["offsets"]), color="0.5", ls=":",
                   label=f"largest offset tried ({max(res['offsets']):g}°): above it, not met")
        ax.axhline(-1.0, color="tab:green", ls="--", lw=0.8,
                   label="β0 = −1°: the thesis's 0°, no deloading")
        top = max(res["offsets"]) + 1
        ticks = [t for t in ax.get_yticks() if -1.5 <= t < top - 0.5] + [top]
        ax.set_yticks(ticks, [f"{t:g}" for t in ticks[:-1]] + ["not met"])
        ax.set_ylim(-1.5, top + 0.5)
        ax.set_xticks(range(len(REGS)), [LAB[r] for r in REGS])
        ax.set_xlabel("regulator")
        ax.set_ylabel("least pitch offset β0 [deg]")
        ax.set_title(textwrap.fill(d["criterion"], 62), fontsize=8)
        ax.grid(alpha=0.3)
    h, lab = axes[0].get_legend_handles_labels()
    fig.legend(h, lab, loc="lower center", ncol=2, fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.09, 1, 1))  # and the tight bounding box (long labels)
    files.append(save_figure(fig, out / FIGS["deloading"]).name)
    return [f if isinstance(f, str) else f.result() for f in files]


# ------------------------------------------------------------------------------------------
# Main
# ------------------------------------------------------------------------------------------
MEASURED_COSTS: dict[str, Any] = {
    "sim_cpu_s": 0.0054,
    "field_cpu_s": 0.0049,
    "coherence_cpu_s": 0.116,
    "client_cpu_s": 0.0002,
    "geometry_levels": 200,
    "how": "CPU per case of a sampled map (python benchmarks/bench_robustness.py)",
}
"""Measured costs the full map's run time is estimated from (:func:`full_time_components`),
in CPU seconds: a case's run with its wind made (``sim_cpu_s``), one wind field
(``field_cpu_s``), one factoring of the coherence per geometry, wind kind and worker process
(``coherence_cpu_s``), the controlling process's share of a case (``client_cpu_s``:
collecting its record, the batch files, the table); ``geometry_levels`` geometries (one per
design point).  ``python benchmarks/bench_robustness.py`` measures them; their history is in
benchmarks/README.md."""


def duration_text(seconds: float) -> str:
    """A run time as read: ``"12 min"`` below 1.5 h, else ``"1.7 h"``.

    Parameters
    ----------
    seconds : float
        The time [s].

    Returns
    -------
    str
        The time in minutes (whole) or hours (one decimal).
    """
    return f"{seconds / 60:.0f} min" if seconds < 5400 else f"{seconds / 3600:.1f} h"


def full_time_components(cores: int = 2) -> dict[str, Any]:
    """The full map's run time from :data:`MEASURED_COSTS`, part by part.

    Every case's simulation, one normal-wind and one extreme field per design point and seed
    (a worker keeps the field for the cases of its point and seed,
    :func:`wtcontrol.runs.sweep.run_cases`), one factoring of the coherence per design
    point, wind kind and worker process, and the controlling process's share of every case
    (on the same cores).

    Parameters
    ----------
    cores : int
        The worker processes.

    Returns
    -------
    dict
        ``cpu_s``, ``wall_s``, ``cores``, ``parts_cpu_s`` and ``basis``.
    """
    c = MEASURED_COSTS
    n_cases = full_cases_estimate()
    n_fields = design_size(FULL["design"], FULL["n"]) * FULL["seeds"] * 2
    parts = {"simulation": n_cases * c["sim_cpu_s"],
             "fields": n_fields * c["field_cpu_s"],
             "coherence": c["geometry_levels"] * 2 * cores * c["coherence_cpu_s"],
             "client": n_cases * c["client_cpu_s"]}
    cpu = sum(parts.values())
    return {"cpu_s": cpu, "wall_s": cpu / cores, "cores": cores, "parts_cpu_s": parts,
            "basis": c["how"]}


def design_size(method: str, n: int) -> int:
    """The number of points of a design: n, or n (d + 2) for Saltelli's.

    Parameters
    ----------
    method : str
        The design method (:func:`~wtcontrol.analysis.uncertainty.design`).
    n : int
        Its points, or base samples for ``"saltelli"``.

    Returns
    -------
    int
        The design points.
    """
    return n * (len(rb.MAP_PARAMETERS) + 2) if method == "saltelli" else n


def is_full(st: dict[str, Any], quick: bool = False) -> bool:
    """Whether settings are those of the full map (:data:`FULL`).

    Parameters
    ----------
    st : dict
        The settings (:func:`settings`).
    quick : bool
        The run is quick (never full).

    Returns
    -------
    bool
        True for the full map's settings without held parameters.
    """
    return not quick and all(st.get(k) == v for k, v in FULL.items()) and not st.get("hold")


def full_cases_estimate(n_seeds: int = FULL["seeds"]) -> int:
    """The cases of the full map, counted from its sweep mapping without building it.

    Parameters
    ----------
    n_seeds : int
        Seed pairs per design point.

    Returns
    -------
    int
        The number of cases.
    """
    pts = design_size(FULL["design"], FULL["n"])
    per_pair = (len(REGS) * len(OFFSETS) + 5 + 4 + 2 + 2 * len(SHARES))
    return pts * n_seeds * per_pair


def full_time_estimate(wall_s, duration: float, cores: int) -> dict[str, Any] | None:
    """The full map's run time from the measured wall times per case of a shorter run.

    Each case's time up to the median is simulation (scaled to 600 s), the excess over the
    median is duration-independent overhead (wind field, compiled-code load; kept as is); the
    mean of that per case times the full map's cases over ``cores``.

    Parameters
    ----------
    wall_s : array_like
        The wall time of each case [s].
    duration : float
        The cases' length [s].
    cores : int
        The worker processes.

    Returns
    -------
    dict or None
        ``cases``, ``per_case_s``, ``cores``, ``wall_s`` and ``basis``; None without
        measured cases.
    """
    w = np.asarray(wall_s, float)
    w = w[np.isfinite(w)]
    if not w.size:
        return None
    med = float(np.median(w))
    per_case = float(np.mean(np.minimum(w, med) * FULL["duration"] / duration
                             + np.maximum(w - med, 0.0)))
    n = full_cases_estimate()
    return {"cases": n, "per_case_s": per_case, "cores": int(cores),
            "wall_s": per_case * n / cores,
            "basis": f"measured on {w.size} cases of {duration:.0f} s: the time up to the "
                     f"median per case ({med * 1000:.0f} ms) scaled to 600-s runs, the excess "
                     "(wind fields, start-up) kept; on "
                     f"{cores} cores"}


def main(quick: bool = False, out: str | Path = "results", workers: int | None = None,
         progress: bool | None = None, scheduler: Any = None, points: int | None = None,
         seeds: int | None = None, duration: float | None = None, design: str | None = None,
         on_result=None, make_figures: bool = True, reuse: bool = False) -> dict[str, Any]:
    """Run (or resume) the map, write ``<out>/robustness/summary.json``, the figures and its report.

    Parameters
    ----------
    quick : bool
        The quick settings.
    out : str or pathlib.Path
        The results folder.
    workers : int, optional
        Processes of the sweep (default all cores).
    progress : bool, optional
        Show a progress bar.
    scheduler : Any, optional
        The sweep's scheduler (:func:`~wtcontrol.runs.sweep.run_sweep`).
    points : int, optional
        Design points (:func:`settings`).
    seeds : int, optional
        Seed pairs per point.
    duration : float, optional
        The length of every run [s].
    design : str, optional
        The design method.
    on_result : callable, optional
        Passed to :func:`~wtcontrol.runs.sweep.run_sweep`, called with each finished case.
    make_figures : bool
        Draw the figures.
    reuse : bool
        Take the cases this code finished before, in another results folder, from the
        user cache of finished results (:mod:`wtcontrol.runs.stored`; ``wtcontrol
        reproduce``'s quick map); default: run every case not in ``out``.

    Returns
    -------
    dict
        The summary: ``settings``, ``parameters``, ``design``, ``seeds``, case counts, the
        ``verdict_rule``, :func:`analyse`'s entries, ``criteria``, ``figures``, the full
        map's time estimates and ``wall_s``.

    Raises
    ------
    ParameterError
        If the settings are out of range.
    """
    from concurrent.futures import ThreadPoolExecutor

    from wtcontrol.runs.sweep import run_sweep, sweep_from_mapping, write_table_csv

    t0 = time.perf_counter()
    st = settings(quick, points, seeds, duration, design)
    X = rb.design(st["design"], st["n"], seed=DESIGN_SEED)
    for name in st["hold"]:
        X[:, [p.name for p in rb.MAP_PARAMETERS].index(name)] = rb.parameter(name).nominal
    sd = seeds_for(st["seeds"], st["duration"])
    out = Path(out) / "robustness"
    if progress is None:
        progress = sys.stderr.isatty()
    from contextlib import nullcontext

    from wtcontrol.runs.stored import reused_cases
    from wtcontrol.runs.sweep import warm_workers
    from wtcontrol.runtime.workers import shared_pool, shared_view

    # local workers: one pool for the runs and then the analysis's sensitivity indices and
    # the claims figure (in parallel with the rest of the analysis and the other figures)
    n_workers = max(1, workers or os.cpu_count() or 1)
    with shared_pool(n_workers) if scheduler is None else nullcontext():
        view = shared_view()
        if view is not None and not reuse and not any((out / "runs" / "cases").glob("*.json")):
            # a new map: the workers build the systems (and compile them on a cold cache)
            # while the map's cases are made, from a short map of one point and seed pair
            warm_workers(sweep_from_mapping(
                sweep_mapping(X[:1], sd["normal"][:1], sd["extreme"][:1], 10.0,
                              st["offsets"][:1], st["shares"][:1]),
                where="wtcontrol/studies/robustness.py"), view, n_workers)
        mapping = sweep_mapping(X, sd["normal"], sd["extreme"], st["duration"],
                                st["offsets"], st["shares"])
        spec = sweep_from_mapping(mapping, where="wtcontrol/studies/robustness.py")
        with (reused_cases(out / "runs", (c.id for c in spec.cases), "robustness-quick"
                           if quick else "robustness") if reuse else nullcontext()):
            frame = run_sweep(spec, out / "runs", scheduler=scheduler, workers=workers,
                              progress=progress, on_result=on_result, csv=False)
        # the table's CSV (~10 s for the full map) written in a thread while the analysis
        # waits for its workers, from a copy of the table (the analysis reads the frame)
        with ThreadPoolExecutor(1, thread_name_prefix="results-csv") as writer:
            csv_done = writer.submit(write_table_csv, frame.copy(), out / "runs")
            res = analyse(frame, X, sd, st, pool=shared_view())
            files = figures(res, X, out, pool=shared_view()) if make_figures else []
            csv_done.result()
    ran = frame.attrs["ran"]
    wall_cases = frame["wall_s"].to_numpy(dtype=float) if "wall_s" in frame else np.array([])
    cores = workers or os.cpu_count() or 1
    est = full_time_estimate(wall_cases, st["duration"], cores)
    est_components = full_time_components(2)
    summary = {
        "study": "robustness map", "quick": quick, "full": is_full(st, quick),
        "settings": st,
        "parameters": [{"name": p.name, "label": p.label, "lo": p.lo, "hi": p.hi,
                        "unit": p.unit, "nominal": p.nominal, "source": p.source,
                        "step": p.step, "used_in": p.used_in} for p in rb.PARAMETERS],
        "design": X.tolist(), "seeds": sd, "cases": len(frame), "ran_now": ran,
        "status_counts": frame["status"].value_counts().to_dict(),
        "verdict_rule": {"hold_share": rb.HOLD_SHARE, "fail_share": rb.FAIL_SHARE,
                         "point_share": rb.POINT_SHARE, "stump_accuracy": rb.STUMP_ACCURACY,
                         "stump_min_side": rb.STUMP_MIN_SIDE},
        **res, "criteria": CRITERIA, "seed_share": SEED_SHARE, "figures": files,
        "full_estimate": est, "full_estimate_components": est_components, "runs": str(out / "runs"),
        "wall_s": time.perf_counter() - t0,
    }
    write_json_atomic(out / "summary.json", summary)
    # its own report beside it, readable alone (robustness.md, robustness.html)
    from wtcontrol.studies import robustness_report

    robustness_report.write(summary, out.parent, report_section(summary, prefix=""))
    return summary


PUBLISHED_NAME = "robustness_full.json"
"""The published full map, in ``wtcontrol/data/`` (:func:`published`)."""


def published() -> dict[str, Any] | None:
    """The full map published with wtcontrol (``wtcontrol/data/robustness_full.json``).

    The summary of a ``wtcontrol robustness`` run with :data:`FULL` settings, with a
    ``publication`` record (the commit that made it, machine, workers, wall time).  The
    map was made by the code at that commit; its ``provenance.fingerprint`` says whether the
    installed code is the same (:func:`published_is_current`).

    Returns
    -------
    dict or None
        The published summary, or None if the package carries none.
    """
    import json
    from importlib import resources

    f = resources.files("wtcontrol").joinpath("data").joinpath(PUBLISHED_NAME)
    try:
        return json.loads(f.read_text())
    except (OSError, ValueError):
        return None


def published_is_current(pub: dict[str, Any]) -> bool:
    """Whether a published map was made by the installed code (the same source fingerprint).

    Parameters
    ----------
    pub : dict
        The published map (:func:`published`).

    Returns
    -------
    bool
        True if its fingerprint is the installed code's.
    """
    from wtcontrol.runtime.cache import fingerprint

    return (pub.get("provenance") or {}).get("fingerprint") == fingerprint()


def other_code_warning(pub: dict[str, Any]) -> str:
    """The report's warning that a published map was made by other code than the installed one.

    Parameters
    ----------
    pub : dict
        The published map (:func:`published`).

    Returns
    -------
    str
        A Markdown block quote naming the commit that made it.
    """
    from wtcontrol.runtime.cache import fingerprint

    pb = pub.get("publication") or {}
    made = (pub.get("provenance") or {}).get("fingerprint", "unknown")
    return (f"> **Made by other code.** This map was computed by the code at commit "
            f"{pb.get('commit', '(unknown)')} (source fingerprint `{made}`), not by the "
            f"installed wtcontrol (`{fingerprint()}`): every number below is that code's.  "
            "Where the model changed since, ours may differ; `wtcontrol robustness --out DIR` "
            "remakes the map with the installed code.")


def _local_full_map(out: str | Path) -> dict[str, Any] | None:
    """The summary of a full map made by this code (same source fingerprint) in
    ``<out>/robustness/``, or None."""
    import json

    from wtcontrol.runtime.cache import fingerprint

    path = Path(out) / "robustness" / "summary.json"
    try:
        prev = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if (isinstance(prev, dict) and prev.get("full") is True
            and (prev.get("provenance") or {}).get("fingerprint") == fingerprint()):
        return prev
    return None


def published_for_report(out: str | Path = "results") -> dict[str, Any] | None:
    """The published full map with its figures drawn into ``<out>/robustness/full/``.

    Parameters
    ----------
    out : str or pathlib.Path
        The results folder.

    Returns
    -------
    dict or None
        The map (:func:`published`); None if there is none, or if a full map made by this
        code is in ``<out>/robustness/`` (the report shows that one instead).
    """
    if _local_full_map(out) is not None:
        return None
    pub = published()
    if pub is None:
        return None
    pub = dict(pub)
    pub["figures"] = figures(pub, np.asarray(pub["design"], float),
                             Path(out) / "robustness" / "full")
    return pub


def for_reproduce(out: str | Path = "results", workers: int | None = None,
                  published_full: Any = None) -> dict[str, Any]:
    """What ``wtcontrol reproduce`` reports of the robustness map.

    The full map's summary if one made by this code (same source fingerprint) is in
    ``<out>/robustness/``, else the quick version, run now, with the published full map
    (:func:`published_for_report`) under ``"published_full"``.

    Parameters
    ----------
    out : str or pathlib.Path
        The results folder.
    workers : int, optional
        Processes of the quick run.
    published_full : Any, optional
        The published map's result computed elsewhere (``reproduce`` draws it in a side
        process), or None to compute it here.

    Returns
    -------
    dict
        The map's summary.
    """
    prev = _local_full_map(out)
    if prev is not None:
        return prev
    res = main(quick=True, out=out, workers=workers, progress=False, reuse=True)
    pub = published_for_report(out) if published_full is None else published_full
    if pub is not None:
        res = dict(res, published_full=pub)
    return res


# ------------------------------------------------------------------------------------------
# Report
# ------------------------------------------------------------------------------------------
def _band_txt(b: dict[str, Any], fmt, none: str | None = None) -> str:
    if not b.get("n"):
        return "–"

    def one(v):
        return (none or f"> {fmt(b['upper'])}") if v is None else fmt(v)

    return f"{one(b['p50'])} [{one(b['p5'])}, {one(b['p95'])}]"


def _verdict_rule_text(vr: dict[str, Any]) -> list[str]:
    return [f"Verdict rule: a claim holds at a point if it holds in ≥ {vr['hold_share']:.0%} "
            f"of its series; **robust** if it holds at ≥ {vr['point_share']:.0%} of the "
            f"points; **does not hold** if it holds in ≤ {vr['fail_share']:.0%} of the series "
            f"at ≥ {vr['point_share']:.0%} of the points; **depends on X** if one threshold "
            "on one parameter separates the points where it holds more often than not from "
            f"the others for ≥ {vr['stump_accuracy']:.0%} of the points (≥ "
            f"{vr['stump_min_side']:.0%} on each side); otherwise **depends on the series**.  "
            "Sensitivity: of each claim's seed share per point, the parameter with the "
            "largest index is the dominant one."]


def report_section(res: dict[str, Any], prefix: str = "robustness/", level: int = 2) -> str:
    """The robustness map's section of the reproduction report, as Markdown.

    A result carrying the published full map (``"published_full"``, :func:`for_reproduce`)
    reports that map first and this run after it as a smoke test.

    Parameters
    ----------
    res : dict
        The map's summary.
    prefix : str
        Put before each figure's file name in the links (relative to the results folder).
    level : int
        The heading level.

    Returns
    -------
    str
        The section's Markdown.
    """
    from wtcontrol.report import figure_md

    pub = res.get("published_full")
    if pub is not None:  # the published full map first, then this run as a smoke test
        return (report_section(pub, prefix=f"{prefix}full/", level=2)
                + "\n" + report_section({k: v for k, v in res.items()
                                         if k != "published_full"}, prefix, level=3))
    st = res["settings"]
    npts = len(res["design"])
    h = "#" * level
    sub = "#" * (level + 1)
    full = res.get("full", not res["quick"])
    if full and "publication" in res:
        pb = res["publication"]
        title = "Robustness map: the conclusions over the parameters the thesis left open"
        cur = ("the installed code is the same (same source fingerprint)"
               if published_is_current(res) else
               "the installed code has changed since (another source fingerprint): "
               "its numbers may differ within the model's changes; `wtcontrol robustness "
               "--out DIR` remakes the map with this code")
        L = [f"{h} {title}", ""]
        if not published_is_current(res):
            L += [other_code_warning(res), ""]
        L += [f"*The full map published with wtcontrol (`wtcontrol/data/{PUBLISHED_NAME}`): "
             f"made by `{pb['command']}` at commit {pb['commit']}, "
             f"{pb['machine']}, {pb['workers']} workers, in **{pb['wall_s'] / 3600:.2f} h** "
             f"of wall time; {cur}.*"
             + (f"  {pb['note']}" if pb.get("note") else ""), ""]
    elif res["quick"] or not full:
        what = "Quick mode" if res["quick"] else "A reduced map"
        title = ("Robustness map, quick version run now (a smoke test of the machinery)"
                 if level > 2 else "Robustness map: the conclusions over the parameters "
                 "the thesis left open")
        L = [f"{h} {title}", "",
             f"*{what}: {npts} design points × {st['seeds']} seed pairs of "
             f"{st['duration']:.0f} s; the full map is a {FULL['design']} design of "
             f"{design_size(FULL['design'], FULL['n'])} points × {FULL['seeds']} seed "
             f"pairs of {FULL['duration']:.0f} s.  Verdicts and indices from so few points "
             "are a smoke test, not a result.*", ""]
    else:
        L = [f"{h} Robustness map: the conclusions over the parameters the thesis left open",
             "", f"*The full map, run in {res['wall_s'] / 3600:.2f} h of wall time.*", ""]
    est, comp = res.get("full_estimate"), res.get("full_estimate_components")
    if comp and not full and level == 2:
        parts = ", ".join(f"{k} {duration_text(v)}" for k, v in comp["parts_cpu_s"].items())
        L += [f"Run time of the full map: about **{duration_text(comp['wall_s'])} on "
              f"{comp['cores']} cores** (CPU time, summed over the cores: {parts}; measured "
              f"costs: {comp['basis']})."
              + (f"  Scaled from this run's wall times instead: {duration_text(est['wall_s'])} "
                 f"({est['basis']})." if est else ""), ""]
    params_table = ["Uncertain parameters (`wtcontrol.analysis.uncertainty.PARAMETERS`):", "",
                    "| parameter | range | unit | nominal | source of the range | used in |",
                    "|---|---|---|---|---|---|"]
    L += params_table if level == 2 else []
    for p in res["parameters"] if level == 2 else []:
        L.append(f"| {p['label']} (`{p['name']}`) | {p['lo']:g} – {p['hi']:g} | {p['unit']} | "
                 f"{p['nominal']:.4g} | {p['source']} | {p['used_in']} |")
    vr = res["verdict_rule"]
    sk = sum(res["skipped_pairs"])
    n_map = len(_map_params(res.get("parameters")))
    L += ["", f"Design: {st['design']} over the {n_map} map parameters, {npts} points × "
          f"{res['pairs']} seed pairs (normal seeds {res['seeds']['normal'][0]}–"
          f"{res['seeds']['normal'][-1]}, extreme {res['seeds']['extreme'][0]}–"
          f"{res['seeds']['extreme'][-1]}), {st['duration']:.0f}-s runs: {res['cases']} runs "
          f"(status {res['status_counts']}); {sk} point × pair combinations left out (a series "
          "left the normal band at that TI, or a run failed).", "",
          *(_verdict_rule_text(vr) if level == 2 else ["The verdict rule as above."]),
          "", "| # | claim | kind | mean share | verdict | dominant parameter (index) |",
          "|---|---|---|---|---|---|"]
    for k, c in enumerate(res["claims"], start=1):
        s = c["sensitivity"]
        dom = "–"
        if s is not None and c["dominant"] in s["names"]:
            j = s["names"].index(c["dominant"])
            idx = s["ST"] if s["ST"] is not None else s["S1"]
            dom = f"{c['dominant']} ({'S_T' if s['ST'] is not None else 'S_1'} = {idx[j]:.2f})"
        L.append(f"| C{k} | {c['claim']} | {c['kind']} | {c['mean_share']:.0%} | **{c['v_text']}** | "
                 f"{dom} |")
    counts: dict[str, int] = {}
    for c in res["claims"]:
        if c["kind"] == "validation":
            k = c["v_verdict"] if not c["v_verdict"].startswith("depends on ") or \
                c["v_verdict"] == "depends on the series" else "depends on a parameter"
            counts[k] = counts.get(k, 0) + 1
    L += ["", "Validation claims: " + ", ".join(f"{k}: {v}" for k, v in counts.items()) + ".",
          ""]
    if FIGS["claims"] in res["figures"]:
        L.append(figure_md(f"{prefix}{FIGS['claims']}", "Each claim's share of wind series "
                           "in which it holds, per design point (one panel per conclusion), "
                           "against its dominant "
                           "parameter (T_w where no index could be computed; green robust, red "
                           "does not hold; dashed: the boundary of a 'depends on' verdict).  "
                           "Read: points high on a panel are design points where the claim "
                           "holds in most series; a trend along the axis shows the parameter "
                           "it depends on."))
    if FIGS["sobol"] in res["figures"]:
        L.append(figure_md(f"{prefix}{FIGS['sobol']}", "Sensitivity indices of each claim's "
                           "seed share to the map's parameters (total Sobol indices with the "
                           "Saltelli design, first-order RBD-FAST otherwise).  Read: a bright "
                           "cell is a parameter that moves the claim's share; a blank row a "
                           "share that did not vary."))
    cr = res["crossover"]
    L += [f"{sub} The crossover wind share (Ch. 8: about 25 %)", "",
          f"Rule: {cr['rule']}.  Shares {', '.join(f'{s:.0%}' for s in cr['shares'])}, "
          f"{cr['realised_by']}."]
    if cr["n"]:
        L += ["", f"Over {cr['n']} point × seed pairs: median **{cr['median']:.1%}** "
              f"[5 %: {cr['p5']:.1%}, 95 %: {cr['p95']:.1%}] beside the thesis's "
              f"{cr['thesis']:.0%}; f-reg already beats P-reg at the lowest share "
              f"({min(cr['shares']):.0%}) in {cr['below']}, and not yet at the highest "
              f"({max(cr['shares']):.0%}) in {cr['above']} (those enter the statistics at the "
              f"grid's ends); {cr['share_below_thesis']:.0%} of the crossovers lie below 25 %.",
              ""]
        if FIGS["crossover"] in res["figures"]:
            L.append(figure_md(f"{prefix}{FIGS['crossover']}", "Distribution of the crossover "
                               "wind share over the design points and seeds, beside the "
                               "thesis's 25 % and our two island cases.  Read: f-reg beats "
                               "P-reg at wind shares right of a crossover; bars left of the "
                               "dashed line are crossovers below the thesis's 25 %."))
    L += [f"{sub} The least deloading with its uncertainty", "",
          f"The least pitch offset of {', '.join(f'{b:g}' for b in res['offsets'])}° at which "
          f"a criterion holds in ≥ {res['seed_share']:.0%} of the normal series (22 % "
          "island), per design point; median [5 %, 95 %] over the points; its energy cost "
          "against MPPT 0° at the same point and series.  '> β': not met up to the largest "
          "offset β at that share of the points.", "",
          "| criterion | regulator | least offset [deg] | energy cost |", "|---|---|---|---|"]
    for d in res["deloading"].values():
        for reg, e in d["per_regulator"].items():
            L.append(f"| {d['criterion']} | {LAB[reg]} | "
                     f"{_band_txt(e['offset_band'], lambda v: f'{v:g}°')} | "
                     f"{_band_txt(e['cost_band'], lambda v: f'{v:.1%}', 'not met')} |")
    if FIGS["deloading"] in res["figures"]:
        L += ["", figure_md(f"{prefix}{FIGS['deloading']}", "The least pitch offset per "
                            "regulator that meets each criterion: the band over the design "
                            "points (5–95 %) and its median.  Read: a regulator whose band "
                            "sits on the green line needs no deloading at most points; one "
                            "above the dotted line does not meet the criterion at any offset "
                            "tried.")]
    return "\n".join(L) + "\n"
