"""Linearised analysis of every regulator (thesis Ch. 3-4 and 6; Figs. 3.3, 3.6, 4.1-4.8).

For the island of Sec. 6.1 (22 % wind; the 36 % case of Sec. 6.5 as a check) with the wind
farm under MPPT, f-reg, P-reg and c-reg, over wind speed (partial load 6, 8 m/s; speed limit
9.6, 11 m/s; full load 13, 16 m/s) and pitch offset (0, 3.3, 6.0 deg, Sec. 6.3):

* operating points by ``control.find_operating_point`` from the analytic point, branch
  checked, neutral modes and limit kinks reported (:mod:`wtcontrol.analysis.linear`);
* the loops that matter, opened at a named signal: speed (at the power order P_ref,
  Fig. 3.3), pitch (at beta, Fig. 3.6), the regulator's own loop (f-reg/c-reg at the
  frequency into the regulator, P-reg/c-reg at the power measurement into the regulator and
  set point, Figs. 4.1-4.8) and the island frequency loop (f into every consumer);
* gain, phase and delay margins and peak sensitivity from the frequency response,
  cross-checked against ``control.stability_margins`` (disagreements listed);
* closed-loop modes with damping, frequency and participation; how they move with wind
  speed and pitch offset (dP/dbeta changes strongly along the power curve);
* root loci over k_fs, k_fp, k_ps, k_pp, the set-point gain and the speed and pitch PI
  gains from eig(A(k)), the chosen gains marked;
* linear against nonlinear: a wind step of +0.2 m/s and a load step of +2 MW at every point;
* tuning: the gains the thesis leaves open against the targets (phase margin >= 45 deg on
  the speed, pitch and regulator loops, worst damping >= 0.3 over the 22 % grid) and the
  trade-off with frequency performance (std of f in the normal wind at 3.3 deg, Sec. 6.4).

``main(quick=False, out="results/stability")`` writes ``<out>/stability.md``,
``<out>/stability.json`` and PNG figures into ``out`` directly.  ``regulators=[...]`` adds
users' own regulators (python-control systems or ``"module:factory"``) to the
grid, the margins tables, the Bode figures, the targets table and the 36 % check; the
root loci and trade-off sweeps stay on the thesis's gains.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from wtcontrol.analysis import linear as wl
from wtcontrol.core.names import REGULATORS
from wtcontrol.core.params import PitchParams, RegulatorParams, SetPointParams, SpeedParams
from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.models.wind import reference_series
from wtcontrol.plotting import save_figure
from wtcontrol.runtime.files import (
    json_number,
    provenance,
    provenance_line,
    write_json_atomic,
    write_text_atomic,
)
from wtcontrol.simulation.run import simulate
from wtcontrol.studies.formatting import number

__all__ = ["main", "report_section", "GRID_V", "GRID_BETA0", "REGULATORS", "TARGETS",
           "PREVIOUS_DEFAULTS", "TUNED_KEYS"]

GRID_V = (6.0, 8.0, 9.6, 11.0, 13.0, 16.0)
GRID_BETA0 = (-1.0, 0.0, 3.3, 6.0)
QUICK_V = (8.0, 13.0)
QUICK_BETA0 = (3.3,)

#: tuning targets (the brief; Skogestad & Postlethwaite's usual PM >= 45 deg, and a damping
#: floor for the slowest electromechanical modes)
TARGETS = {"pm_deg": 45.0, "zeta": 0.3}
#: loops whose phase margin is a tuning target (the island frequency loop is bounded by the
#: hydro governors' tuning -- PM ~27 deg without wind, HydroParams -- and only reported)
TARGET_LOOPS = ("speed", "pitch", "freg f", "creg f", "preg P", "creg P")

#: the defaults before this study (commit 424210f), for the comparison table
PREVIOUS_DEFAULTS = {
    "speed_kp": 10.0, "speed_ki": 4.0, "speed_t_filter": 0.1,
    "pitch_kp": 100.0, "pitch_ki": 20.0,
    "reg_k_fs": 10.0, "reg_k_fp": 500.0, "reg_k_ps": 0.5, "reg_k_pp": 30.0, "reg_t_fm": 0.1,
}
TUNED_KEYS = tuple(PREVIOUS_DEFAULTS)

#: root loci: (regulator, parameter, operating point (v, beta0), gain range factor)
LOCI = (
    ("f-reg", "reg_k_fs", (11.0, 0.0)),
    ("f-reg", "reg_k_fp", (11.0, 6.0)),
    ("p-reg", "reg_k_ps", (11.0, 0.0)),
    ("p-reg", "reg_k_pp", (11.0, 6.0)),
    ("p-reg", "pset_k_slow", (8.0, 3.3)),
    ("mppt", "speed_kp", (6.0, 0.0)),
    ("mppt", "pitch_kp", (16.0, 0.0)),
)

#: trade-off sweeps: (regulator, parameter, multipliers of the default)
SWEEPS = (
    ("f-reg", "reg_k_fs", (0.0, 0.5, 1.0, 2.0, 4.0)),
    ("f-reg", "reg_k_fp", (0.0, 0.5, 1.0, 1.4, 2.0)),
    ("p-reg", "reg_k_ps", (0.0, 1.0, 4.0, 8.0)),
    ("p-reg", "reg_k_pp", (0.0, 0.5, 1.0, 1.33, 2.0)),
)


# ------------------------------------------------------------------------------------------
def _islands(case: str = "22%", extra=()) -> dict[str, Any]:
    out = {reg: build_island(regulator=reg, case=case) for reg in REGULATORS}
    for reg in extra:
        asm = build_island(regulator=reg, case=case)
        out[asm.meta["regulator"]] = asm
    return out


def _file_label(reg: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in reg)


def _inputs(asm, v: float) -> dict[str, float]:
    return {"v": float(v), "P_load": float(asm.meta["p_load_MW"])}


#: below this frequency [rad/s] a crossover python-control reports is at DC (``ss`` path)
DC_W = 1e-6
#: the lower end of our frequency grid [rad/s] (:func:`wtcontrol.analysis.linear.default_grid`)
GRID_W_MIN = 1e-4

#: why ``control.stability_margins`` disagrees with :func:`wtcontrol.analysis.linear.margins`: one
#: sentence per kind (each disagreement is put in exactly one kind by :func:`_kind`)
DISAGREEMENT_KINDS = {
    "dc": "python-control's polynomial path (`ss`) puts a gain or phase crossover at ω ≈ 0 "
          "(below 1e-6 rad/s): the loop's state matrix has a zero eigenvalue (a neutral mode, "
          "a continuum of equilibria that the loop's input does not excite) that cancels in "
          "L(s) but not exactly in its polynomials, so L(0) is evaluated as 0/0 — the "
          "frequency response itself has no crossover there (|L| is flat down to 1e-12 rad/s), "
          "hence our margin is infinite or undefined.",
    "below_grid": "python-control puts the crossover between 1e-6 and 1e-4 rad/s, below our "
                  "frequency grid (periods beyond 17 h, longer than any run or dynamics the "
                  "model claims), where we do not look.",
    "ss": "python-control's polynomial path (`ss`) converts the 30+-state loop to "
          "transfer-function polynomials, whose roots are numerically wrong at this order "
          "(docs/model.md, Linear analysis: the 35-state island loop); our crossover comes "
          "from the state-space "
          "frequency response.",
    "frd": "python-control's frequency-response path (`frd`) sees only the 800 grid points we "
           "hand it, while ours refines each crossover on the exact response; a disagreement "
           "of this kind is the grid's resolution near a crossover (listed for inspection).",
    "error": "python-control raised an exception instead of returning margins (its message is "
             "in the table).",
}


def _kind(d: dict[str, Any]) -> str:
    """The :data:`DISAGREEMENT_KINDS` key of one disagreement."""
    if d["quantity"] == "error":
        return "error"
    w = d.get("w_python_control")
    if d["method"] == "ss" and w is not None and math.isfinite(w) and w < DC_W:
        return "dc"
    if w is not None and math.isfinite(w) and w < GRID_W_MIN:
        return "below_grid"
    return "frd" if d["method"] == "frd" else "ss"


def disagreement_counts(disagreements: list[dict[str, Any]]) -> dict[str, int]:
    """Number of disagreements per kind (kinds with none left out), in the order of
    :data:`DISAGREEMENT_KINDS`."""
    n = {k: 0 for k in DISAGREEMENT_KINDS}
    for d in disagreements:
        n[d.get("kind") or _kind(d)] += 1
    return {k: v for k, v in n.items() if v}


def _ct_disagreements(name: str, label: str, mine: wl.Margins, ctm: dict[str, Any]) -> list:
    """Compare python-control's margins with ours (its rule: gm closest to 1, pm smallest);
    each disagreement carries its ``kind`` (:data:`DISAGREEMENT_KINDS`)."""
    out = []
    cand = [g for g in (mine.gm, mine.gm_low) if g and g > 0]
    my_gm = min(cand, key=lambda g: abs(math.log(g))) if cand else math.inf
    if mine.gm == math.inf and mine.gm_low == 0:
        my_gm = math.inf
    my_pm = mine.pm_signed
    for method, res in ctm.items():
        if isinstance(res, str):
            out.append({"loop": name, "point": label, "method": method, "quantity": "error",
                        "ours": None, "python_control": res})
            continue
        gm, pm = res[0], res[1]
        if not _close(gm, my_gm, 0.01):
            out.append({"loop": name, "point": label, "method": method, "quantity": "gm",
                        "ours": my_gm, "python_control": gm, "w_python_control": res[3]})
        pm_ct = math.nan if math.isinf(pm) else pm
        if not _close(pm_ct, my_pm, 0.01, atol=0.05):
            out.append({"loop": name, "point": label, "method": method, "quantity": "pm",
                        "ours": my_pm, "python_control": pm, "w_python_control": res[4]})
    for d in out:
        d["kind"] = _kind(d)
    return out


def _close(a: float, b: float, rtol: float, atol: float = 0.0) -> bool:
    a, b = float(a), float(b)
    if math.isnan(a) and math.isnan(b):
        return True
    if math.isinf(a) or math.isinf(b):
        return a == b
    if math.isnan(a) or math.isnan(b):
        return False
    return abs(a - b) <= atol + rtol * max(abs(a), abs(b))


def _dp_dbeta(opp: wl.OperatingPoint, blocks=None) -> float:
    """dP_aero/dbeta [pu/deg] of the aerodynamics block at the point."""
    blk = next(b for b in (blocks or wl.linearisation._linear_blocks(opp)) if b.name == "aero")
    return float(np.asarray(blk.D)[list(blk.output_labels).index("P_aero"),
                                   list(blk.input_labels).index("beta")])


#: the operating points (v [m/s], beta0 [deg]) at which every loop of every regulator is
#: cross-checked against ``control.stability_margins`` (both its paths): the Bode figures'
#: points -- partial load, speed limit, full load at the thesis's deloading offset (12 of the
#: 96 points, ~70 loops).  Its frd path costs ~40 ms a loop; the whole grid took half the
#: report's run time for 359 loops whose every disagreement (61, all of kind ``dc``) was
#: the same artefact, which the sample shows as well.
CROSS_CHECK_POINTS = ((8.0, 3.3), (11.0, 3.3), (13.0, 3.3))


def _target_loops(asm) -> dict[str, tuple]:
    """The loops whose phase margin is a tuning target (:data:`TARGET_LOOPS`, users' too)."""
    return {k: x for k, x in wl.standard_loops(asm).items()
            if k in TARGET_LOOPS or k.startswith("user ")}


def _summary_of(pa: wl.PointAnalysis) -> dict[str, Any]:
    """What :func:`_grid_summary` needs of one point: the least-damped mode and the phase
    margin of each active target loop."""
    w = pa.worst
    targets = _target_loops(pa.opp.asm)
    return {"zeta": None if w is None else w.zeta, "text": None if w is None else w.describe(),
            "pm": {k: m.pm for k, m in pa.margins.items() if k in targets and m is not None}}


def _point_summary(asm, prm: dict, v: float, b0: float) -> dict[str, Any]:
    """:func:`_summary_of` without the margins that are not needed: the same operating
    point, modes and phase margins (:func:`wtcontrol.analysis.linear.phase_margin`)."""
    opp = wl.operating_point(asm, _inputs(asm, v), {**prm, "pitch_beta0": b0})
    w = wl.worst_damping(wl.modes(wl.linearize(opp)))
    blocks = wl.linearisation._linear_blocks(opp)  # matrices only (no python-control objects)
    pm = {}
    for name, (sig, cons) in _target_loops(asm).items():
        lp = wl.open_loop(opp, sig, cons, name=name, blocks=blocks)
        if lp.active:
            pm[name] = wl.phase_margin(lp.L)
    return {"zeta": None if w is None else w.zeta, "text": None if w is None else w.describe(),
            "pm": pm}


def _row(asm, reg: str, v: float, b0: float, steps: bool, cross_check: bool):
    """One operating point of the grid: ``(row, disagreements, summary, PointAnalysis)``."""
    opp = wl.operating_point(asm, _inputs(asm, v), {"pitch_beta0": b0})
    pa = wl.analyse_point(opp, cross_check=cross_check)
    label = f"{reg} {v:g} m/s {b0:g} deg"
    loops, dis = {}, []
    for name, mg in pa.margins.items():
        loops[name] = None if mg is None else mg.as_dict()
        if mg is not None and cross_check:
            dis += _ct_disagreements(name, label, mg, pa.ct[name])
    w, s, n = pa.worst, pa.slowest, pa.neutral
    sig = opp.signals()
    row = {
        "regulator": reg, "v": v, "beta0": b0, "branch": opp.branch,
        "omega": sig["omega"], "beta": sig["beta"], "P_g": sig["P_g"],
        "dP_dbeta": _dp_dbeta(opp, pa.blocks), "residual": opp.residual,
        "neutral_held": [x["held"] for x in opp.neutral],
        "neutral_mode": None if n is None else n.as_dict(),
        "kinks": sorted(opp.kinks), "stable": pa.stable,
        "worst": None if w is None else w.as_dict(),
        "worst_text": None if w is None else w.describe(),
        "slowest": None if s is None else s.as_dict(),
        "slowest_text": None if s is None else s.describe(),
        "loops": loops,
        "cross_checked": bool(cross_check),
    }
    if steps:
        row["steps"] = _steps(opp)
    return row, dis, _summary_of(pa), pa


def analyse_grid(asms: dict[str, Any], winds, betas, steps: bool = True,
                 cross_check=True) -> tuple[list[dict], list[dict], dict]:
    """Every regulator at every (v, beta0): operating point, modes, loop margins, steps
    (in this process; :func:`main` spreads the same rows over worker processes).
    ``cross_check``: True (every point), False, or the (v, beta0) points to cross-check."""
    rows, disagreements, keep = [], [], {}
    for reg, asm in asms.items():
        for v in winds:
            for b0 in betas:
                cc = cross_check if isinstance(cross_check, bool) else \
                    (v, b0) in set(cross_check)
                row, dis, _, pa = _row(asm, reg, v, b0, steps, cc)
                keep[(reg, v, b0)] = pa
                rows.append(row)
                disagreements += dis
    return rows, disagreements, keep


#: outputs compared in the steps, and the peak deviation below which an output is left out
#: of the relative error (its ratio is noise): omega and P_g 1e-4 pu, beta 0.01 deg, f 1e-5 pu
STEP_OUTPUTS = ("omega", "P_g", "beta", "f")
STEP_MIN_PEAK = {"omega": 1e-4, "P_g": 1e-4, "beta": 1e-2, "f": 1e-5}


def _steps(opp: wl.OperatingPoint) -> dict[str, Any]:
    """Wind +0.2 (+0.05) m/s and load +2 (+0.5) MW on the nonlinear system and the linear
    model."""
    out = {}
    names = [b.name for b in opp.asm.blocks]
    modes = ("surface", "track") if "pset" in names else ("surface",)

    def one(label, inp, size, **kw):
        c = wl.step_compare(opp, inp, size, t_end=60.0, outputs=STEP_OUTPUTS,
                            min_peak=STEP_MIN_PEAK, **kw)
        out[label] = {"rel_error": c.rel_error, "peak": c.peak,
                      "worst": c.worst if c.rel_error else None, "status": c.status, **kw}

    for sm in modes:
        one(f"wind+0.2 ({sm})", "v", 0.2, setpoint_mode=sm)
    one("wind+0.05", "v", 0.05)
    # load step: frequency falls, the regulators lower the pitch -- take the backward side
    # where the pitch sits on its lower limit (OperatingPoint.kinks)
    sides = {k: -1 for k in opp.kinks if k.endswith("beta_f")}
    one("load+2MW", "P_load", 2.0, sides=sides)
    one("load+0.5MW", "P_load", 0.5, sides=sides)
    return out


def _grid_summary(asm, prm: dict, winds, betas, points: dict | None = None) -> dict[str, Any]:
    """Worst damping and smallest target-loop phase margin over a grid, with where.
    ``points[(v, b0)]``: the per-point summaries already computed (the others are computed
    here and added to it)."""
    zmin, pmmin = (math.inf, None), (math.inf, None)
    for v in winds:
        for b0 in betas:
            ps = None if points is None else points.get((v, b0))
            if ps is None:
                ps = _point_summary(asm, prm, v, b0)
                if points is not None:
                    points[(v, b0)] = ps
            if ps["zeta"] is not None and ps["zeta"] < zmin[0]:
                zmin = (ps["zeta"], f"{v:g} m/s, {b0:g} deg: {ps['text']}")
            for name, pm in ps["pm"].items():
                if not math.isnan(pm) and pm < pmmin[0]:
                    pmmin = (pm, f"{name} at {v:g} m/s, {b0:g} deg")
    return {"zeta_min": zmin[0], "zeta_where": zmin[1], "pm_min": pmmin[0],
            "pm_where": pmmin[1]}


def _fstd(asm, prm: dict, duration: float) -> dict[str, float]:
    ser = reference_series("normal", duration=duration)
    r = simulate(asm, island_inputs(asm, ser), duration, params={**prm, "pitch_beta0": 3.3})
    f = r["f_Hz"]
    return {"f_std_Hz": float(np.std(f)), "f_min_Hz": float(np.min(f)),
            "f_max_Hz": float(np.max(f)), "beta_max": float(np.max(r["beta"])),
            "status": r.status}


def _prm_key(asm, prm: dict) -> tuple:
    """The overrides that differ from the assembly's defaults, as a sorted tuple: a sweep's
    multiplier 1 is the default itself and shares its grid."""
    out = []
    for k, v in prm.items():
        try:
            same = float(v) == float(asm.params[k])
        except (TypeError, ValueError):
            same = False
        if not same:
            out.append((k, v))
    return tuple(sorted(out))


class _Jobs:
    """Per-point summaries and frequency statistics of each (regulator, case, overrides),
    computed once: by worker processes ahead of time (:func:`main`), or here on demand."""

    def __init__(self, winds, betas, dur: float):
        self.winds, self.betas, self.dur = winds, betas, dur
        self.points: dict[tuple, dict] = {}
        self.fstds: dict[tuple, dict] = {}

    def summary(self, label: str, case: str, asm, prm: dict) -> dict[str, Any]:
        key = (label, case, _prm_key(asm, prm))
        out = _grid_summary(asm, prm, self.winds, self.betas, self.points.setdefault(key, {}))
        if key not in self.fstds:
            self.fstds[key] = _fstd(asm, prm, self.dur)
        return {**out, **self.fstds[key]}


def _tuning_jobs(asms: dict, quick: bool) -> list[tuple[str, dict]]:
    """(regulator, overrides) of every grid the tuning study evaluates, in its order."""
    out = []
    for reg, asm in asms.items():
        out.append((reg, {}))
        out.append((reg, {k: v for k, v in PREVIOUS_DEFAULTS.items() if k in asm.params}))
    for reg, key, mults in (SWEEPS[1:2] if quick else SWEEPS):
        k0 = float(asms[reg].params[key])
        out += [(reg, {key: k0 * m}) for m in ((0.0, 1.0) if quick else mults)]
    return out


def tuning_study(asms: dict, quick: bool, jobs: _Jobs | None = None) -> dict[str, Any]:
    """Targets at the new and previous defaults; 1-D trade-off sweeps around the new ones."""
    winds = QUICK_V if quick else GRID_V
    betas = QUICK_BETA0 if quick else GRID_BETA0
    dur = 60.0 if quick else 600.0
    jobs = jobs or _Jobs(winds, betas, dur)
    prev = dict(PREVIOUS_DEFAULTS)
    out: dict[str, Any] = {"targets": TARGETS, "grid": {"v": winds, "beta0": betas},
                           "f_series": f"reference normal wind, {dur:g} s, beta0 = 3.3 deg",
                           "now": {}, "previous": {}, "sweeps": []}
    for reg, asm in asms.items():
        out["now"][reg] = jobs.summary(reg, "22%", asm, {})
        prv = {k: v for k, v in prev.items() if k in asm.params}
        out["previous"][reg] = jobs.summary(reg, "22%", asm, prv)
    sweeps = SWEEPS[1:2] if quick else SWEEPS
    for reg, key, mults in sweeps:
        asm = asms[reg]
        k0 = float(asm.params[key])
        for m in ((0.0, 1.0) if quick else mults):
            prm = {key: k0 * m}
            out["sweeps"].append({"regulator": reg, "key": key, "mult": m, "value": k0 * m,
                                  **jobs.summary(reg, "22%", asm, prm)})
    return out


def island36(quick: bool, extra=(), jobs: _Jobs | None = None,
             asms: dict | None = None) -> dict[str, Any]:
    """The 36 % case (Sec. 6.5): worst damping and target-loop margins, f std."""
    asms = asms if asms is not None else _islands("36%", extra)
    winds = QUICK_V if quick else GRID_V
    betas = QUICK_BETA0 if quick else GRID_BETA0
    dur = 60.0 if quick else 600.0
    jobs = jobs or _Jobs(winds, betas, dur)
    return {reg: jobs.summary(reg, "36%", a, {}) for reg, a in asms.items()}


# -- worker processes (wtcontrol.runtime.workers: forkserver, one BLAS thread) ------------------------
_WORKER_ASMS: dict[tuple, Any] = {}


def _worker_asm(spec: str, case: str):
    if (spec, case) not in _WORKER_ASMS:
        _WORKER_ASMS[(spec, case)] = build_island(regulator=spec, case=case)
    return _WORKER_ASMS[(spec, case)]


def _rows_task(spec: str, reg: str, points, steps: bool, sample=()) -> list:
    """Grid rows in a worker, cross-checked at the ``sample`` points:
    ``([(row, disagreements, summary), ...], CPU seconds)``."""
    from wtcontrol.runtime.workers import in_worker

    in_worker()
    c0 = time.process_time()
    asm = _worker_asm(spec, "22%")
    sample = {tuple(p) for p in sample}
    return [_row(asm, reg, v, b0, steps, (v, b0) in sample)[:3] for v, b0 in points], \
        time.process_time() - c0


def _job_task(spec: str, case: str, prm: dict, points, dur: float) -> dict[str, Any]:
    """Per-point summaries and the frequency statistics of one grid, in a worker."""
    from wtcontrol.runtime.workers import in_worker

    in_worker()
    c0 = time.process_time()
    asm = _worker_asm(spec, case)
    return {"points": {(v, b0): _point_summary(asm, prm, v, b0) for v, b0 in points},
            "fstd": _fstd(asm, prm, dur)}, time.process_time() - c0


# ------------------------------------------------------------------------------------------
# figures
# ------------------------------------------------------------------------------------------
def _plt():
    import matplotlib.pyplot as plt

    return plt


# The figures are laid out by hand (inches and figure fractions, no constrained layout, no
# tight bounding box) and titled at a fixed height (``y=1.0``: where matplotlib puts a title
# anyway when nothing sits above the axes; left to itself it measures every tick label of
# the axes to check): each of these measuring passes costs more than drawing the figure
# once.
_SUPERSCRIPT = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076"
                             "\u2077\u2078\u2079")


def _decade_label(x: float, pos=None) -> str:
    """A log axis's major tick label as plain text, 10⁻³ (matplotlib's default is mathtext:
    its parser costs ~0.3 s to build in each process and a few ms a label)."""
    if not x > 0:
        return ""
    e = math.log10(x)
    if abs(e - round(e)) > 1e-9:
        return f"{x:g}"
    return "10" + str(int(round(e))).translate(_SUPERSCRIPT)


def _plain_decades(ax) -> None:
    """:func:`_decade_label` on the log axes of ``ax``."""
    from matplotlib.ticker import FuncFormatter

    for axis in (ax.xaxis, ax.yaxis):
        if axis.get_scale() == "log":
            axis.set_major_formatter(FuncFormatter(_decade_label))


#: what each swept or located gain is, for axis labels (its unit comes from the ParamSet)
GAIN_NAMES = {
    "reg_k_fs": "K_fs, f-reg speed-side droop",
    "reg_k_fp": "K_fp, f-reg pitch-side droop",
    "reg_k_ps": "K_ps, P-reg speed-side gain",
    "reg_k_pp": "K_pp, P-reg pitch-side gain",
    "pset_k_slow": "k_slow, set-point rate gain",
    "speed_kp": "K_p, speed PI proportional gain",
    "pitch_kp": "K_p, pitch PI proportional gain",
}
#: how each loop is drawn in the Bode figures (one colour per loop, the same in every panel)
LOOP_COLOURS = {"speed": "C0", "pitch": "C1", "freg f": "C2", "preg P": "C4", "creg f": "C2",
                "creg P": "C4", "frequency": "C3", "hydro": "C5"}
#: line style of each loop's |L| and arg L (the island-wide loops often lie on each other)
LOOP_STYLES = {"frequency": "--", "hydro": "-."}
#: line style and marker of each pitch offset in the trend figure
BETA0_STYLE = {-1.0: ("-", "o"), 0.0: ("--", "s"), 3.3: ("-.", "^"), 6.0: (":", "D")}
REG_COLOURS = {"mppt": "C0", "f-reg": "C1", "p-reg": "C2", "c-reg": "C3"}


def _reg_colour(reg: str, regs: list[str]) -> str:
    """The thesis's regulators keep their colours; users' regulators take the next ones."""
    if reg in REG_COLOURS:
        return REG_COLOURS[reg]
    users = [r for r in regs if r not in REG_COLOURS]
    return f"C{4 + users.index(reg)}"


def gain_label(key: str) -> str:
    """Axis label of a controller gain: its meaning and its unit (from the ParamSet)."""
    from dataclasses import fields

    unit = "-"
    for cls in (RegulatorParams, SpeedParams, PitchParams, SetPointParams):
        for f in fields(cls):
            if f"{cls.prefix}_{f.name}" == key:
                unit = f.metadata.get("unit", "-")
    return f"{GAIN_NAMES.get(key, key)} [{unit}]"


def bode_figure(keep: dict, reg: str, points, title: str):
    """|L|, arg L and |S|, |T| of every active loop at each point, the margins marked: the
    gain margin at the phase crossover (on |L|), the phase margin at the gain crossover (on
    arg L)."""
    from matplotlib.lines import Line2D
    from matplotlib.ticker import LogLocator, NullLocator

    plt = _plt()
    # a fixed layout (inches), not matplotlib's constrained one: laying out 9 log axes
    # measures every tick label several times, ~3/4 of the figure's cost
    width, height = 4.4 * len(points) + 2.7, 8.2
    fig, axes = plt.subplots(3, len(points), figsize=(width, height), sharex=True,
                             squeeze=False)
    fig.subplots_adjust(left=0.8 / width, right=1 - 2.55 / width, bottom=0.6 / height,
                        top=1 - 0.62 / height, wspace=0.22, hspace=0.1)
    w = np.logspace(-3, 2.5, 800)
    seen: dict[str, str] = {}
    for j, (v, b0) in enumerate(points):
        pa = keep.get((reg, v, b0))
        if pa is None:
            continue
        gms: list[tuple[float, float, str, str]] = []
        pms: list[tuple[float, float, str, str]] = []
        for name, lp in pa.loops.items():
            if not lp.active:
                continue
            col = LOOP_COLOURS.get(name, f"C{len(seen) % 10}")
            ls = LOOP_STYLES.get(name, "-")
            seen.setdefault(name, col)
            g = wl.freqresp(lp.L, w)
            ph = np.degrees(np.unwrap(np.angle(g)))
            shift = 360.0 * np.ceil(ph[0] / 360.0)  # start in (-360, 0]
            ph -= shift
            axes[0, j].loglog(w, np.abs(g), color=col, ls=ls)
            axes[1, j].semilogx(w, ph, color=col, ls=ls)
            axes[2, j].loglog(w, np.abs(1.0 / (1.0 + g)), color=col)
            axes[2, j].loglog(w, np.abs(g / (1.0 + g)), ":", color=col)
            mg = pa.margins.get(name)
            if mg is None:
                continue
            if math.isfinite(mg.gm) and math.isfinite(mg.w_pc) and w[0] <= mg.w_pc <= w[-1]:
                gms.append((mg.w_pc, 1.0 / mg.gm, f"GM {mg.gm:.3g}", col))
            if math.isfinite(mg.pm) and math.isfinite(mg.w_gc) and w[0] <= mg.w_gc <= w[-1]:
                phc = float(np.interp(np.log(mg.w_gc), np.log(w), ph))
                pms.append((mg.w_gc, phc, f"PM {mg.pm_signed:.0f}°", col))
        _mark_margins(axes[0, j], gms, "v", log_y=True)
        _mark_margins(axes[1, j], pms, "o", log_y=False)
        axes[0, j].axhline(1.0, color="0.5", lw=0.8)
        axes[1, j].axhline(-180.0, color="0.5", lw=0.8)
        axes[0, j].set_title(f"{v:g} m/s, β0 = {b0:g}° ({pa.opp.branch})", fontsize=9,
                             y=1.0)
        axes[2, j].set_xlabel("frequency ω [rad/s]")
        for ax in axes[:, j]:
            ax.grid(alpha=0.3, which="major")
    # minor ticks at 2 and 5 of each frequency decade, none on the magnitude axes (up to 14
    # decades): matplotlib builds every tick as artists, and the default eight per decade
    # made up half of the figure's cost and ~1/4 of the report's CPU
    axes[0, 0].xaxis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))
    for ax in (*axes[0, :], *axes[2, :]):
        ax.yaxis.set_minor_locator(NullLocator())
    for ax in axes.ravel():
        _plain_decades(ax)
    axes[0, 0].set_ylabel("loop gain |L(jω)| [-]")
    axes[1, 0].set_ylabel("phase arg L(jω) [deg]")
    axes[2, 0].set_ylabel("|S| solid, |T| dotted [-]")
    handles = [Line2D([], [], color=c, ls=LOOP_STYLES.get(n, "-"), label=f"{n} loop")
               for n, c in seen.items()]
    handles += [Line2D([], [], ls="", marker="v", color="0.4", mec="k", label="gain margin "
                       "(at arg L = −180°)"),
                Line2D([], [], ls="", marker="o", color="0.4", mec="k", label="phase margin "
                       "(at |L| = 1)")]
    fig.legend(handles=handles, loc="center left", bbox_to_anchor=(1 - 2.45 / width, 0.5),
               fontsize=8, frameon=False)
    fig.suptitle(title, fontsize=10, y=1 - 0.12 / height, va="top")
    fig.wt_tight = False  # laid out: save_figure need not measure it again
    return fig


def _mark_margins(ax, pts, marker: str, log_y: bool) -> None:
    """Markers at the margins' crossovers and their labels, the labels of nearby points
    stacked (and a label repeated at the same point -- two loops through one crossover --
    written once)."""
    placed: list[tuple[float, float, str]] = []
    for x, y, text, col in sorted(pts):
        ax.plot([x], [y], marker, color=col, ms=6, mec="k", mew=0.6)
        yy = math.log10(y) if log_y else y / 30.0  # ~1 decade or 30 deg per label window
        same = [p for p in placed if abs(math.log10(x) - p[0]) < 0.05 and abs(yy - p[1]) < 0.05
                and p[2] == text]
        if same:
            continue
        k = sum(1 for p in placed if abs(math.log10(x) - p[0]) < 0.9 and abs(yy - p[1]) < 1.0)
        ax.annotate(text, (x, y), textcoords="offset points", fontsize=7, color=col,
                    xytext=(6, (-12 - 9 * k) if log_y else (5 + 9 * k)))
        placed.append((math.log10(x), yy, text))


def locus_figure(asm, key: str, point, gains, chosen: float, ref_gain: float | None = None):
    plt = _plt()
    opp = wl.operating_point(asm, _inputs(asm, point[0]), {"pitch_beta0": point[1]})
    ev = wl.gain_locus(opp, key, gains)
    mark = wl.gain_locus(opp, key, [chosen])[0]
    # a fixed layout (the constrained one measured the tick labels several times: ~40 % of
    # the figure's cost); the colour bar takes its share of the axes' width
    fig, ax = plt.subplots(figsize=(6.4, 5.4))
    fig.subplots_adjust(left=0.11, right=0.86, bottom=0.15, top=0.93)
    # one collection for every branch (the same points and colours as one per branch)
    sc = None
    if ev.size:
        sc = ax.scatter(ev.real.T.ravel(), ev.imag.T.ravel(),
                        c=np.tile(np.asarray(gains, float), ev.shape[1]), s=6,
                        cmap="viridis", norm=_lognorm(gains))
    ax.plot(mark.real, mark.imag, "kx", ms=8, mew=2, ls="", label=f"chosen {chosen:g}")
    if ref_gain is not None:
        prev = wl.gain_locus(opp, key, [ref_gain])[0]
        ax.plot(prev.real, prev.imag, "r+", ms=9, mew=1.5, ls="",
                label=f"previous default {ref_gain:g}")
    zeta = TARGETS["zeta"]
    r = np.linspace(0, 10, 2)
    ax.plot(-r * zeta / math.sqrt(1 - zeta**2), r, color="0.5", ls="--", lw=0.8,
            label=f"damping ratio ζ = {zeta:g}")
    ax.plot(-r * zeta / math.sqrt(1 - zeta**2), -r, color="0.5", ls="--", lw=0.8)
    slow = mark[np.abs(mark) < 5]
    lim = max(1.5, float(np.max(np.abs(slow))) * 1.3) if slow.size else 3.0
    ax.set_xlim(-lim, 0.3 * lim)
    ax.set_ylim(-lim, lim)
    ax.axvline(0, color="0.3", lw=0.8)
    ax.set_xlabel("real part σ [1/s]")
    ax.set_ylabel("imaginary part ω [rad/s]")
    ax.set_title(f"{asm.name}: closed-loop eigenvalues against {key} at {point[0]:g} m/s, "
                 f"β0 = {point[1]:g}°", fontsize=9, y=1.0)
    if sc is not None:
        fig.colorbar(sc, ax=ax, label=gain_label(key), fraction=0.07, pad=0.03)
    fig.legend(fontsize=7, loc="lower center", bbox_to_anchor=(0.5, 0.005), ncol=3,
               frameon=False)
    ax.grid(alpha=0.3)
    fig.wt_tight = False  # laid out: save_figure need not measure it again
    return fig, ev


def _lognorm(gains):
    from matplotlib.colors import LogNorm, Normalize

    g = np.asarray(gains, float)
    if np.all(g > 0):
        return LogNorm(vmin=g.min(), vmax=g.max())
    return Normalize(vmin=g.min(), vmax=g.max())


def trend_figure(rows: list[dict]):
    """Worst damping, pitch-loop PM and dP/dbeta against wind speed: colour = regulator,
    line style and marker = pitch offset; the legends below the panels."""
    from matplotlib.lines import Line2D

    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.6))
    fig.subplots_adjust(left=0.055, right=0.99, bottom=0.21, top=0.89, wspace=0.25)
    offsets = sorted({r["beta0"] for r in rows})
    # the thesis's regulators first, then users' regulators in the order they appear
    regs = [reg for reg in REGULATORS if any(r["regulator"] == reg for r in rows)]
    regs += [reg for reg in dict.fromkeys(r["regulator"] for r in rows) if reg not in regs]
    for reg in regs:
        for b0 in offsets:
            ls, mk = BETA0_STYLE.get(b0, ("-", "o"))
            rr = [r for r in rows if r["regulator"] == reg and r["beta0"] == b0]
            if not rr:
                continue
            v = [r["v"] for r in rr]
            kw = dict(ls=ls, marker=mk, ms=4, color=_reg_colour(reg, regs), lw=1.2)
            axes[0].plot(v, [r["worst"]["zeta"] for r in rr], **kw)
            pm = [(r["loops"].get("pitch") or {}).get("pm") for r in rr]
            axes[1].plot(v, [np.nan if p is None else p for p in pm], **kw)
            if reg == regs[0]:
                axes[2].plot(v, [r["dP_dbeta"] for r in rr], ls=ls, marker=mk, ms=4,
                             color="0.2")
    axes[0].axhline(TARGETS["zeta"], color="0.5", lw=0.8)
    axes[0].annotate(f"target ζ ≥ {TARGETS['zeta']:g}", (0.01, TARGETS["zeta"]),
                     xycoords=("axes fraction", "data"), textcoords="offset points",
                     xytext=(0, 3), fontsize=7, color="0.35")
    axes[1].axhline(TARGETS["pm_deg"], color="0.5", lw=0.8)
    axes[1].annotate(f"target PM ≥ {TARGETS['pm_deg']:g}°", (0.01, TARGETS["pm_deg"]),
                     xycoords=("axes fraction", "data"), textcoords="offset points",
                     xytext=(0, 3), fontsize=7, color="0.35")
    axes[0].set_ylabel("worst closed-loop damping ratio ζ [-]")
    axes[1].set_ylabel("pitch-loop phase margin [deg]")
    axes[2].set_ylabel("dP_aero/dβ [pu/deg]")
    axes[0].set_title("least-damped mode", fontsize=9, y=1.0)
    axes[1].set_title("pitch loop (absent: loop open, pitch on its limit)", fontsize=9, y=1.0)
    axes[2].set_title("aerodynamic sensitivity\n(the turbine's, same for every regulator)",
                      fontsize=9, y=1.0)
    for ax in axes:
        ax.set_xlabel("wind speed [m/s]")
        ax.grid(alpha=0.3)
    h_reg = [Line2D([], [], color=_reg_colour(r, regs), lw=2, label=r) for r in regs]
    h_b0 = [Line2D([], [], color="0.2", ls=BETA0_STYLE.get(b, ("-", "o"))[0],
                   marker=BETA0_STYLE.get(b, ("-", "o"))[1], ms=4, label=f"β0 = {b:g}°")
            for b in offsets]
    fig.legend(handles=h_reg + h_b0, loc="lower center", bbox_to_anchor=(0.5, 0.0),
               ncol=len(h_reg) + len(h_b0), fontsize=8, frameon=False,
               title="colour: regulator; line and marker: pitch offset", title_fontsize=8)
    fig.wt_tight = False  # laid out: save_figure need not measure it again
    return fig


#: the step figure's outputs: (signal, quantity, unit, scale from the model's unit)
STEP_PLOT = (("omega", "rotor speed deviation Δω", "pu", 1.0),
             ("beta", "pitch angle deviation Δβ", "deg", 1.0),
             ("f", "frequency deviation Δf", "mHz", 50.0e3))


def step_figure(asms: dict, cases):
    plt = _plt()
    height = 2.9 * len(cases) + 0.6
    fig, axes = plt.subplots(len(cases), 3, figsize=(12, height), squeeze=False)
    fig.subplots_adjust(left=0.075, right=0.99, bottom=0.75 / height, top=1 - 0.3 / height,
                        wspace=0.3, hspace=0.36)
    what = {"v": ("wind step", "m/s"), "P_load": ("load step", "MW")}
    for i, (reg, v, b0, inp, size) in enumerate(cases):
        asm = asms[reg]
        opp = wl.operating_point(asm, _inputs(asm, v), {"pitch_beta0": b0})
        sides = {k: -1 for k in opp.kinks if k.endswith("beta_f")} if inp == "P_load" else None
        c = wl.step_compare(opp, inp, size, t_end=60.0, outputs=("omega", "beta", "f"),
                            sides=sides)
        name, u = what.get(inp, (inp, ""))
        for j, (sig, qty, unit, sc) in enumerate(STEP_PLOT):
            ax = axes[i, j]
            ax.plot(c.t, np.asarray(c.y_nl[sig]) * sc, color="C0", label="nonlinear model")
            ax.plot(c.t, np.asarray(c.y_lin[sig]) * sc, "--", color="C3",
                    label="linearised model")
            ax.set_ylabel(f"{qty} [{unit}]", fontsize=8)
            ax.set_xlabel("time after the step [s]")
            ax.grid(alpha=0.3)
        axes[i, 1].set_title(f"{reg}, {v:g} m/s, β0 = {b0:g}°: {name} +{size:g} {u}",
                             fontsize=9, y=1.0)
    h, lab = axes[0, 0].get_legend_handles_labels()
    fig.legend(h, lab, loc="lower center", bbox_to_anchor=(0.5, 0.0), ncol=2, fontsize=8,
               frameon=False)
    fig.wt_tight = False  # laid out: save_figure need not measure it again
    return fig


def tradeoff_figure(tuning: dict):
    from matplotlib.lines import Line2D

    plt = _plt()
    keys = sorted({(s["regulator"], s["key"]) for s in tuning["sweeps"]})
    width = 3.9 * len(keys)
    fig, axes = plt.subplots(1, len(keys), figsize=(width, 4.0), squeeze=False)
    # room for each panel's right-hand (twin) axis and its label between the panels
    fig.subplots_adjust(left=0.75 / width, right=1 - 0.75 / width, bottom=0.2, top=0.92,
                        wspace=0.62)
    for ax, (reg, key) in zip(axes[0], keys, strict=True):
        ss = [s for s in tuning["sweeps"] if s["regulator"] == reg and s["key"] == key]
        x = [s["value"] for s in ss]
        ax.plot(x, [s["f_std_Hz"] * 1e3 for s in ss], "o-", color="C0")
        ax.set_xlabel(gain_label(key), fontsize=8)
        ax.set_ylabel("frequency std, normal wind [mHz]", color="C0", fontsize=8)
        ax.set_title(reg, fontsize=9, y=1.0)
        ax2 = ax.twinx()
        ax2.plot(x, [s["zeta_min"] for s in ss], "s--", color="C3")
        ax2.axhline(TARGETS["zeta"], color="C3", lw=0.8, ls=(0, (4, 2)))
        ax2.set_ylabel("worst damping ratio ζ [-]", color="C3", fontsize=8)
        ax.axvline(next(s["value"] for s in ss if s["mult"] == 1.0), color="0.4", lw=1.0,
                   ls=":")
        ax.grid(alpha=0.3)
    handles = [Line2D([], [], color="C0", marker="o", label="frequency std (left axis)"),
               Line2D([], [], color="C3", marker="s", ls="--",
                      label="worst damping ratio ζ (right axis)"),
               Line2D([], [], color="C3", lw=0.8, ls=(0, (4, 2)),
                      label=f"damping target ζ = {TARGETS['zeta']:g}"),
               Line2D([], [], color="0.4", ls=":", label="chosen gain (the default)")]
    fig.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, 0.0), ncol=4,
               fontsize=8, frameon=False)
    fig.wt_tight = False  # laid out: save_figure need not measure it again
    return fig


# ------------------------------------------------------------------------------------------
# report
# ------------------------------------------------------------------------------------------
FINDINGS = """What limits each gain (details in the tables below):

* **Speed PI** (Fig. 3.3): besides the slow speed loop, P_g → ω_ref(P_g) → k_p closes a fast
  power-curve loop (~25-40 rad/s, the converter and power-order lags) at partial load; with
  k_p = 10 and a 0.1 s filter its phase margin was 38°. k_p = 8 with a 0.2 s filter gives
  ≥ 47°; k_i = 4 is kept (it keeps the MPPT pitch at 0 in the normal wind, Fig. 6.9).
* **f-reg** (Figs. 4.1, 4.2): the speed-side droop is cancelled by the speed PI at low
  frequency and acts as synthetic inertia; it lowers the damping of the island's governor
  mode (~0.3 rad/s) at the speed limit (11 m/s, β0 = −1/0). The pitch-side droop is limited
  where dP/dβ is large (11 m/s, β0 = 6°: a ~0.9 rad/s mode of bus frequency and rotor).
  The best k_fs is near 4; k_fp = 500 gave ζ = 0.11. A stiffer pitch PI (130/16) and a faster
  frequency measurement (0.05 s) buy the margin for k_fp = 250 (140 would lift the MPPT pitch
  off 0 in the normal wind; below ~240 the Ch. 7 black-start test of f-reg fails).
* **P-reg** (Figs. 4.3, 4.4): k_ps fights the speed PI at the speed limit with the pitch on
  its limit — keep it small (0.3); k_pp = 45 gives most of the frequency benefit.
* **36 % case** (Sec. 6.5): with E_k 428 instead of 750 MWs the same gains leave f-reg and
  c-reg with ζ ≈ 0.2 at 11 m/s: gains tuned for one island are not robust to a much weaker
  one (a check, not a target here).
* The set-point gain k_slow (SetPointParams, not changed here) keeps ζ ≥ 0.3 up to ~5.

"""

def _loop_cell(d: dict | None) -> str:
    if d is None:
        return "off"
    if not d["closed_stable"]:
        return "**UNSTABLE**"
    gm = json_number(d["gm"])
    low = d["gm_low"]
    gms = number(gm)
    if low:
        gms += f" (↓{number(low, 2)})"
    return (f"{gms} / {number(d['pm'])}° @{number(d['w_gc'], 2)} / "
            f"{number(json_number(d['dm']), 2)} s / {number(d['ms'])}")


def _markdown(res: dict[str, Any]) -> str:
    L = []
    L.append("# Linearised analysis of every regulator (thesis Ch. 3–4, 6)\n")
    L.append(f"{provenance_line()}{' — quick mode' if res['quick'] else ''}. "
             "Island of Sec. 6.1 (22 % wind), wind farm under each regulator; the loops "
             "are opened at a named signal of the linearised blocks (see "
             "`wtcontrol/analysis/linear.py`).\n")
    t = res["tuning"]
    L.append("## Tuned gains\n")
    L.append(f"Targets: phase margin ≥ {TARGETS['pm_deg']:g}° on the speed, pitch and "
             f"regulator loops and worst closed-loop damping ≥ {TARGETS['zeta']:g} over the "
             f"grid v = {', '.join(f'{v:g}' for v in t['grid']['v'])} m/s × β0 = "
             f"{', '.join(f'{b:g}' for b in t['grid']['beta0'])}°; among gains that meet "
             f"them, the smallest std of f in the {t['f_series']}.\n")
    L.append(FINDINGS)
    L.append("| parameter | previous | new |\n|---|---|---|")
    for k in TUNED_KEYS:
        L.append(f"| `{k}` | {PREVIOUS_DEFAULTS[k]:g} | {res['defaults'][k]:g} |")
    L.append("")
    L.append("| regulator | defaults | worst ζ (where) | min PM [°] (where) | std f [mHz] | "
             "f min [Hz] | β max [°] |\n|---|---|---|---|---|---|---|")
    for reg in res.get("regulators", REGULATORS):
        for lab in ("previous", "now"):
            s = t[lab][reg]
            L.append(f"| {reg} | {lab} | {number(s['zeta_min'])} ({s['zeta_where']}) | "
                     f"{number(s['pm_min'])} ({s['pm_where']}) | {s['f_std_Hz'] * 1e3:.1f} | "
                     f"{s['f_min_Hz']:.3f} | {s['beta_max']:.1f} |")
    L.append("")
    if res.get("island36"):
        L.append("36 % case (Sec. 6.5, G2 and G5 out) with the new defaults — a check, not a "
                 "target:\n")
        L.append("| regulator | worst ζ (where) | min PM [°] (where) | std f [mHz] |\n"
                 "|---|---|---|---|")
        for reg, s in res["island36"].items():
            L.append(f"| {reg} | {number(s['zeta_min'])} ({s['zeta_where']}) | "
                     f"{number(s['pm_min'])} ({s['pm_where']}) | {s['f_std_Hz'] * 1e3:.1f} |")
        L.append("")
    L.append("Trade-off (one gain varied, the others at the new defaults):\n")
    L.append("| regulator | gain | value | worst ζ | min PM [°] | std f [mHz] | β max [°] |\n"
             "|---|---|---|---|---|---|---|")
    for s in t["sweeps"]:
        L.append(f"| {s['regulator']} | `{s['key']}` | {s['value']:g} | {number(s['zeta_min'])} | "
                 f"{number(s['pm_min'])} | {s['f_std_Hz'] * 1e3:.1f} | {s['beta_max']:.1f} |")
    L.append("\n![trade-off](tradeoff.png)\n")

    L.append("## Operating points\n")
    L.append("β0 = −1° is the default controller (pitching only above rated; the thesis's "
             "'0°' runs), β0 = 0 puts the pitch exactly on its lower limit. "
             "Found by `control.find_operating_point` from the analytic point; branch "
             "checked. *Neutral*: states held because the model has a continuum of equilibria "
             "along them (zero eigenvalue, reported in the modes); *kink*: a state exactly on "
             "a limit, where the forward (python-control) and backward Jacobians differ — "
             "the linear model is one-sided there (forward = pitch may rise).\n")
    L.append("| v [m/s] | β0 [°] | branch | ω [pu] | β [°] | P_g [pu] | dP/dβ [pu/°] | "
             "neutral (held) | kinks |\n|---|---|---|---|---|---|---|---|---|")
    for r in res["grid"]:
        if r["regulator"] != "p-reg":
            continue
        L.append(f"| {r['v']:g} | {r['beta0']:g} | {r['branch']} | {r['omega']:.4f} | "
                 f"{r['beta']:.3f} | {r['P_g']:.4f} | {r['dP_dbeta']:.4f} | "
                 f"{', '.join(r['neutral_held']) or '–'} | {', '.join(r['kinks']) or '–'} |")
    L.append("\n(P-reg rows shown; the other regulators share the turbine operating point, "
             "without the set point's neutral state.)\n")

    L.append("## Margins per regulator and operating point\n")
    L.append("Each loop cell: gain margin (↓ lower gain margin where the loop is "
             "conditionally stable) / phase margin @ crossover [rad/s] / delay margin / "
             "Ms = max|S|. *off*: the loop gain is zero there (speed loop on the power "
             "limit in full load; pitch on its limit; P-reg with P_g fixed by the limit). "
             "Worst: least-damped mode with the states that take part (participation). In full "
             "load the power order sits exactly on its limit (P_head = 0: the pitch integral's "
             "leak is off there, so omega = omega_max without steady error); the "
             "linearisation takes the limit-active side (forward differences; speed_p_f is "
             "listed among the kinks), so the speed, f-reg and P-reg loops are open for small "
             "deviations, and any over-frequency brings the order off the limit. The island "
             "frequency loop (every consumer of f) has "
             "22-40° of phase margin, set by the hydro governors (27° without wind; "
             "HydroParams, Kundur tuning) and not a target here.\n")
    for reg in res.get("regulators", REGULATORS):
        rr = [r for r in res["grid"] if r["regulator"] == reg]
        names = [n for n in rr[0]["loops"]]
        L.append(f"### {reg}\n")
        L.append("| v | β0 | " + " | ".join(names) + " | worst mode | slowest | neutral |")
        L.append("|---|---|" + "---|" * len(names) + "---|---|---|")
        for r in rr:
            cells = [_loop_cell(r["loops"][n]) for n in names]
            neu = r["neutral_mode"]
            ntxt = "–" if neu is None else (f"{neu['multiplicity']}× "
                                             + ", ".join(neu["participation"]))
            L.append(f"| {r['v']:g} | {r['beta0']:g} | " + " | ".join(cells)
                     + f" | {r['worst_text']} | {r['slowest_text']} | {ntxt} |")
        L.append(f"\n![bode {reg}](bode_{_file_label(reg)}.png)\n")

    L.append("## How the modes move with wind speed and pitch offset\n")
    L.append("dP/dβ is small at β = 0 (the c_p fit's slope −c3 at zero pitch) and grows with "
             "pitch and wind: the pitch loop is weak below rated with β0 = 0 and strongest in "
             "full load at high wind.\n\n![trends](trends.png)\n")

    L.append("## Root loci\n")
    L.append("eig(A(k)) of the closed linear model, re-linearised at each gain; × the new "
             "default, + the previous one; dashed: ζ = 0.3.\n")
    for lo in res["loci"]:
        L.append(f"- `{lo['key']}` ({lo['regulator']}, {lo['point'][0]:g} m/s, "
                 f"{lo['point'][1]:g}°): worst ζ {number(lo['zeta_at_chosen'])} at the chosen "
                 f"{lo['chosen']:g}; ζ ≥ {TARGETS['zeta']:g} for {lo['range_ok']}; "
                 f"unstable for {lo['unstable']} (swept {lo['swept'][0]:.3g}–"
                 f"{lo['swept'][1]:.3g}).")
        L.append(f"\n  ![locus](locus_{lo['key']}.png)\n")

    L.append("## python-control cross-check\n")
    d = res["disagreements"]
    pts = ", ".join(f"{v:g} m/s at β0 = {b:g}°" for v, b in res.get("cross_check_points", []))
    L.append(f"`control.stability_margins` on each loop by its polynomial path (`ss`) and "
             f"its frequency-response path (`frd`, on our grid), against ours, on a sample: "
             f"every loop of every regulator at {pts} (the Bode figures' points: partial "
             f"load, speed limit, full load): {len(d)} disagreement(s) over "
             f"{res['n_loops_checked']} loops.\n")
    L += _disagreement_lines(d)
    if d:
        L.append("| loop | point | method | quantity | kind | ours | python-control | at ω |\n"
                 "|---|---|---|---|---|---|---|---|")
        for x in d[:60]:
            L.append(f"| {x['loop']} | {x['point']} | {x['method']} | {x['quantity']} | "
                     f"{x.get('kind') or _kind(x)} | {number(x['ours'])} | "
                     f"{number(x['python_control'])} | {number(x.get('w_python_control'))} |")
        if len(d) > 60:
            L.append(f"\n… and {len(d) - 60} more in stability.json.")
    L.append("")

    L.append("## Linear against nonlinear\n")
    L.append("max |Δy_nonlinear − Δy_linear| / max |Δy_nonlinear| over 60 s after the step, "
             "worst over ω, P_g, β, f (an output is left out when its nonlinear peak is below "
             "1e-4 pu for ω and P_g, 0.01° for β, 1e-5 pu for f). The variable "
             "set point (Fig. 4.5) is a switch: its linearisation at the switching surface "
             "('surface') halves its gain; 'track' takes the gate open (P_g moving away from "
             "P_set). 1.000 (β): the pitch command crosses β_min during the step (β0 = −1° "
             "leaves 1° of headroom), the linear model predicts no pitching. The errors fall "
             "in proportion to the step (compare the two sizes): the linearisation is "
             "right, the steps are beyond its range where dP/dβ changes fast.\n")
    L.append("| regulator | v | β0 | " + " | ".join(res["step_keys"]) + " |\n|---|---|---|"
             + "---|" * len(res["step_keys"]))
    for r in res["grid"]:
        st = r.get("steps") or {}
        cells = []
        for k in res["step_keys"]:
            x = st.get(k)
            cells.append("–" if not x or not x["worst"] else
                         f"{x['worst'][1]:.3f} ({x['worst'][0]})")
        L.append(f"| {r['regulator']} | {r['v']:g} | {r['beta0']:g} | " + " | ".join(cells)
                 + " |")
    L.append("\n![steps](steps.png)\n")
    cpu = res.get("cpu_s")
    L.append(f"Run time {res['runtime_s']:.1f} s"
             + (f" ({cpu:.1f} s of CPU in {res.get('workers', 1)} worker process(es) and "
                "this one)" if cpu is not None else "") + ".\n")
    return "\n".join(L)


def _disagreement_lines(d: list[dict[str, Any]]) -> list[str]:
    """One line per kind of disagreement: its count and why."""
    return [f"- **{k}** ({n}): {DISAGREEMENT_KINDS[k]}"
            for k, n in disagreement_counts(d).items()] + ([""] if d else [])


#: the figures of the study, with the caption the report gives each
FIGURE_CAPTIONS = {
    "tradeoff.png": "Trade-off of each regulator gain (one varied, the others at the new "
                    "defaults): frequency std in the normal wind against the worst closed-loop "
                    "damping over the grid; the dashed line is the damping target, the dotted "
                    "one the chosen gain.",
    "trends.png": "How the worst damping, the pitch-loop phase margin and dP_aero/dβ move with "
                  "wind speed, per regulator and pitch offset β0; grey lines: the targets.",
    "steps.png": "Linear against nonlinear: f-reg's response to a wind step and a load step, "
                 "deviations of rotor speed, pitch and frequency from the operating point.",
}


def _bode_caption(reg: str) -> str:
    return (f"Loop gains of the {reg} island at the analysed operating points: |L|, arg L and "
            "the sensitivities |S|, |T| of each loop opened at a named signal; markers: the "
            "gain margin (at the phase crossover) and the phase margin (at the gain crossover).")


def _locus_caption(lo: dict[str, Any]) -> str:
    return (f"Root locus over `{lo['key']}` ({lo['regulator']}, {lo['point'][0]:g} m/s, "
            f"β0 = {lo['point'][1]:g}°): eigenvalues of the closed linear model coloured by "
            f"the gain; × the chosen {lo['chosen']:g}, + the previous default, dashed: "
            f"ζ = {TARGETS['zeta']:g}.")


def report_section(res: dict[str, Any], prefix: str = "stability/") -> str:
    """A short section for the reproduction report (wtcontrol/studies/reproduce.py), with the
    study's figures (links ``prefix`` + file, relative to the report)."""
    from wtcontrol.report import figure_md

    t = res["tuning"]["now"]
    lines = [f"## Linearised analysis ([{prefix}stability.md]({prefix}stability.md))\n",
             "Worst closed-loop damping and smallest phase margin of the speed, pitch and "
             "regulator loops over the grid, and the frequency std in the normal wind, with "
             "the tuned defaults:\n",
             "| regulator | worst ζ | min PM [°] | std f [mHz] |\n|---|---|---|---|"]
    for reg in REGULATORS:
        s = t[reg]
        lines.append(f"| {reg} | {number(s['zeta_min'])} | {number(s['pm_min'])} | "
                     f"{s['f_std_Hz'] * 1e3:.1f} |")
    lines.append("")
    lines.append(figure_md(f"{prefix}tradeoff.png", FIGURE_CAPTIONS["tradeoff.png"]))
    lines.append(figure_md(f"{prefix}trends.png", FIGURE_CAPTIONS["trends.png"]))
    for reg in REGULATORS:
        lines.append(figure_md(f"{prefix}bode_{reg}.png", _bode_caption(reg)))
    for lo in res["loci"]:
        lines.append(figure_md(f"{prefix}locus_{lo['key']}.png", _locus_caption(lo)))
    lines.append(figure_md(f"{prefix}steps.png", FIGURE_CAPTIONS["steps.png"]))
    d = res["disagreements"]
    lines.append(f"python-control disagreements: {len(d)} over {res['n_loops_checked']} loops "
                 "(`control.stability_margins` against our frequency-response margins, "
                 "every loop at the Bode figures' operating points)"
                 + (", by kind:\n" if d else ".\n"))
    lines += _disagreement_lines(d)
    return "\n".join(lines)


def _specs(regulators) -> dict[str, Any]:
    """The regulator argument of ``build_island`` for each label a worker process can build
    (the thesis's four and ``"module:factory"`` names; a python-control object given here
    stays in this process)."""
    out = {reg: reg for reg in REGULATORS}
    for reg in regulators:
        if isinstance(reg, str):
            out[reg] = reg
    return out


def default_workers(quick: bool) -> int:
    """Worker processes for :func:`main`: both cores of this machine's kind (2) for the full
    report -- ~25 s of work in independent points -- and none for the quick one (starting a
    worker, ~3 s, costs more than it saves there)."""
    import os

    return 1 if quick else max(1, min(2, os.cpu_count() or 1))


def main(quick: bool = False, out: str | Path = "results/stability",
         regulators=(), workers: int | None = None) -> dict[str, Any]:
    """Run the study; write ``<out>/stability.md``, ``<out>/stability.json`` and figures.

    ``regulators``: users' own regulators (python-control systems, ``"module:factory"``)
    analysed beside the thesis's four.  ``workers``: processes for the independent
    operating points (default :func:`default_workers`; 1 runs everything here).  Every
    process runs with one BLAS thread: a 30x30 ``expm`` took 24 ms with OpenBLAS's threads
    on the shared 2 cores, 0.4 ms with one.
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        return _main(quick, Path(out), tuple(regulators),
                     default_workers(quick) if workers is None else int(workers))


def _main(quick: bool, out: Path, regulators: tuple, workers: int) -> dict[str, Any]:
    t0, c0 = time.perf_counter(), time.process_time()
    cpu_workers = 0.0
    out.mkdir(parents=True, exist_ok=True)
    asms = _islands("22%", regulators)
    asms36 = None if quick else _islands("36%", regulators)
    winds = QUICK_V if quick else GRID_V
    betas = QUICK_BETA0 if quick else GRID_BETA0
    dur = 60.0 if quick else 600.0
    sample = [(v, b) for v, b in CROSS_CHECK_POINTS if v in winds and b in betas]
    jobs = _Jobs(winds, betas, dur)
    specs = _specs(regulators) if workers > 1 else {}
    grid = [(reg, v, b0) for reg in asms for v in winds for b0 in betas]
    done: dict[tuple, tuple] = {}
    from wtcontrol.runtime.workers import process_pool, running

    futures: list = []
    pool = process_pool(workers) if specs else None
    # abandoned (an error, an interrupt): running() stops the workers at once
    with running(pool, cancel=True):
        if pool is not None:
            # the grid rows, one task per (regulator, wind speed), the cross-checked (slow)
            # ones first
            tasks = [(reg, v) for v in winds for reg in asms if reg in specs]
            tasks.sort(key=lambda t: not any(v == t[1] for v, _ in sample))
            for reg, v in tasks:
                pts = [(v, b0) for b0 in betas]
                futures.append(("rows", reg, pts, pool.submit(_rows_task, specs[reg], reg, pts,
                                                              True, sample)))
            # the tuning and 36 % grids (the default 22 % grid is the rows' own)
            wanted = [(reg, "22%", prm) for reg, prm in _tuning_jobs(asms, quick)]
            wanted += [(reg, "36%", {}) for reg in (asms36 or {})]
            seen = set()
            for reg, case, prm in wanted:
                a = asms[reg] if case == "22%" else asms36[reg]
                key = (reg, case, _prm_key(a, prm))
                if reg not in specs or key in seen:
                    continue
                seen.add(key)
                pts = [(v, b0) for v in winds for b0 in betas]
                if case == "22%" and not key[2]:
                    pts = []  # from the rows
                futures.append(("job", key, pts, pool.submit(_job_task, specs[reg], case, prm,
                                                             pts, dur)))
        keep = {}
        for reg, v, b0 in grid:
            if reg not in specs:  # a user's python-control object: this process's
                done[(reg, v, b0)] = _row(asms[reg], reg, v, b0, True, (v, b0) in sample)
                keep[(reg, v, b0)] = done[(reg, v, b0)][3]
            elif (v, b0) in sample:  # for the Bode figures (the worker's row, to the bit)
                opp = wl.operating_point(asms[reg], _inputs(asms[reg], v), {"pitch_beta0": b0})
                keep[(reg, v, b0)] = wl.analyse_point(opp)
        res_figs = _figures_early(asms, keep, winds, betas, quick, out)
        for f in futures:
            kind, key, pts, fut = f
            val, cpu = fut.result()
            cpu_workers += cpu
            if kind == "rows":
                for (v, b0), r in zip(pts, val, strict=True):
                    done[(key, v, b0)] = (*r, None)
            else:
                jobs.points.setdefault(key, {}).update(val["points"])
                jobs.fstds[key] = val["fstd"]
    rows, disagreements = [], []
    for k in grid:
        row, dis, summ, _ = done[k]
        rows.append(row)
        disagreements += dis
        jobs.points.setdefault((k[0], "22%", ()), {})[(k[1], k[2])] = summ
    defaults = {**SpeedParams().to_params(), **PitchParams().to_params(),
                **RegulatorParams().to_params(), **SetPointParams().to_params()}
    res: dict[str, Any] = {
        "quick": quick, "grid": rows, "disagreements": disagreements,
        "n_loops_checked": sum(1 for r in rows if r["cross_checked"]
                               for v in r["loops"].values() if v),
        "cross_check_points": [list(p) for p in sample],
        "defaults": {k: defaults[k] for k in TUNED_KEYS},
        "provenance": provenance(),
        "regulators": list(asms),
        "workers": workers,
    }
    res["step_keys"] = sorted({k for r in rows for k in (r.get("steps") or {})})
    res["loci"] = res_figs["loci"]
    res["tuning"] = tuning_study(asms, quick, jobs)
    save_figure(tradeoff_figure(res["tuning"]), out / "tradeoff.png")
    save_figure(trend_figure(rows), out / "trends.png")
    res["island36"] = None if quick else island36(quick, regulators, jobs, asms36)
    res["runtime_s"] = time.perf_counter() - t0
    # CPU seconds of this process and of the workers' tasks (their start-up excluded)
    res["cpu_s"] = time.process_time() - c0 + cpu_workers
    write_text_atomic(out / "stability.md", _markdown(res))
    write_json_atomic(out / "stability.json", res)
    return res


def _figures_early(asms, keep, winds, betas, quick: bool, out: Path) -> dict[str, Any]:
    """The figures that need no worker's result (Bode, steps, root loci), drawn while the
    workers run; the loci's summaries."""
    pts = [(v, b) for v, b in CROSS_CHECK_POINTS if v in winds and b in betas]
    pts = pts or [(winds[0], betas[-1])]
    for reg in asms:
        save_figure(bode_figure(keep, reg, [p for p in pts if (reg, *p) in keep],
                                f"Loop gains, {asms[reg].name}"),
                    out / f"bode_{_file_label(reg)}.png")
    cases = [("f-reg", winds[0], betas[-1], "v", 0.2), ("f-reg", winds[0], betas[-1],
                                                         "P_load", 2.0)]
    save_figure(step_figure(asms, cases), out / "steps.png")
    loci = []
    for reg, key, point in (LOCI[1:2] if quick else LOCI):
        asm = asms[reg]
        chosen = float(asm.params[key])
        base = chosen if chosen > 0 else 1.0
        gains = base * np.logspace(-1.3, 1.0, 10 if quick else 60)
        fig, ev = locus_figure(asm, key, point, gains, chosen, PREVIOUS_DEFAULTS.get(key))
        save_figure(fig, out / f"locus_{key}.png")
        zeta = []
        for row in ev:
            live = row[np.abs(row) > wl.NEUTRAL_TOL]
            zeta.append(float(np.min(-live.real / np.abs(live))))
        zeta = np.array(zeta)
        ok = gains[zeta >= TARGETS["zeta"]]
        unstable = gains[zeta < 0]
        at = wl.gain_locus(wl.operating_point(asm, _inputs(asm, point[0]),
                                              {"pitch_beta0": point[1]}), key, [chosen])[0]
        live = at[np.abs(at) > wl.NEUTRAL_TOL]
        below = unstable[unstable < chosen]
        above = unstable[unstable > chosen]
        txt = []
        if below.size:
            txt.append(f"k ≤ {below.max():.3g}")
        if above.size:
            txt.append(f"k ≥ {above.min():.3g}")
        loci.append({"regulator": reg, "key": key, "point": point, "chosen": chosen,
                     "gains": gains, "zeta_min": zeta,
                     "zeta_at_chosen": float(np.min(-live.real / np.abs(live))),
                     "range_ok": (f"{ok.min():.3g} ≤ k ≤ {ok.max():.3g} (of the range swept)"
                                  if ok.size else "no gain swept"),
                     "unstable": " and ".join(txt) or "none in the range swept",
                     "swept": [float(gains.min()), float(gains.max())]})
    return {"loci": loci}


if __name__ == "__main__":  # pragma: no cover
    main()
