"""Linearised analysis of every regulator (thesis Ch. 3-4 and 6; Figs. 3.3, 3.6, 4.1-4.8).

For the island of Sec. 6.1 (22 % wind; the 36 % case of Sec. 6.5 as a check) with the wind
farm under MPPT, f-reg, P-reg and c-reg, over wind speed (partial load 6, 8 m/s; speed limit
9.6, 11 m/s; full load 13, 16 m/s) and pitch offset (0, 3.3, 6.0 deg, Sec. 6.3):

* operating points by ``control.find_operating_point`` from the analytic point, branch
  checked, neutral modes and limit kinks reported (:mod:`wtcontrol.linear`);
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
``<out>/stability.json`` and PNG figures into ``out`` directly.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import control as ct
import numpy as np

from wtcontrol import __version__
from wtcontrol import linear as wl
from wtcontrol.io import write_json_atomic, write_text_atomic
from wtcontrol.island import build_island, island_inputs
from wtcontrol.params import PitchParams, RegulatorParams, SetPointParams, SpeedParams
from wtcontrol.plotting import save_figure
from wtcontrol.simulation import simulate
from wtcontrol.wind import reference_series

__all__ = ["main", "report_section", "GRID_V", "GRID_BETA0", "REGULATORS", "TARGETS",
           "PREVIOUS_DEFAULTS", "TUNED_KEYS"]

REGULATORS = ("mppt", "f-reg", "p-reg", "c-reg")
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
def _islands(case: str = "22%") -> dict[str, Any]:
    return {reg: build_island(regulator=reg, case=case) for reg in REGULATORS}


def _inputs(asm, v: float) -> dict[str, float]:
    return {"v": float(v), "P_load": float(asm.meta["p_load_MW"])}


def _fmt(x: Any, nd: int = 3) -> str:
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "NO"
    if isinstance(x, (int, float, np.floating)):
        x = float(x)
        if math.isnan(x):
            return "–"
        if math.isinf(x):
            return "∞" if x > 0 else "−∞"
        if x != 0 and (abs(x) >= 1e4 or abs(x) < 10 ** (-nd)):
            return f"{x:.{nd - 1}e}"
        return f"{x:.{nd}g}"
    return str(x)


def _ct_disagreements(name: str, label: str, mine: wl.Margins, ctm: dict[str, Any]) -> list:
    """Compare python-control's margins with ours (its rule: gm closest to 1, pm smallest)."""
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


def _dp_dbeta(opp: wl.OperatingPoint) -> float:
    """dP_aero/dbeta [pu/deg] of the aerodynamics block at the point."""
    blk = next(b for b in wl.linear_blocks(opp) if b.name == "aero")
    return float(np.asarray(blk.D)[list(blk.output_labels).index("P_aero"),
                                   list(blk.input_labels).index("beta")])


def analyse_grid(asms: dict[str, Any], winds, betas, steps: bool = True,
                 cross_check: bool = True) -> tuple[list[dict], list[dict], dict]:
    """Every regulator at every (v, beta0): operating point, modes, loop margins, steps."""
    import sys

    from tqdm import tqdm

    rows, disagreements, keep = [], [], {}
    bar = tqdm(total=len(asms) * len(winds) * len(betas), desc="operating points",
               unit="point", disable=not sys.stderr.isatty())
    for reg, asm in asms.items():
        for v in winds:
            for b0 in betas:
                bar.update()
                opp = wl.operating_point(asm, _inputs(asm, v), {"pitch_beta0": b0})
                pa = wl.analyse_point(opp, cross_check=cross_check)
                label = f"{reg} {v:g} m/s {b0:g} deg"
                keep[(reg, v, b0)] = pa
                loops = {}
                for name, mg in pa.margins.items():
                    loops[name] = None if mg is None else mg.as_dict()
                    if mg is not None and cross_check:
                        disagreements += _ct_disagreements(name, label, mg, pa.ct[name])
                w, s, n = pa.worst, pa.slowest, pa.neutral
                sig = opp.signals()
                row = {
                    "regulator": reg, "v": v, "beta0": b0, "branch": opp.branch,
                    "omega": sig["omega"], "beta": sig["beta"], "P_g": sig["P_g"],
                    "dP_dbeta": _dp_dbeta(opp), "residual": opp.residual,
                    "neutral_held": [x["held"] for x in opp.neutral],
                    "neutral_mode": None if n is None else n.as_dict(),
                    "kinks": sorted(opp.kinks), "stable": pa.stable,
                    "worst": None if w is None else w.as_dict(),
                    "worst_text": None if w is None else w.describe(),
                    "slowest": None if s is None else s.as_dict(),
                    "slowest_text": None if s is None else s.describe(),
                    "loops": loops,
                }
                if steps:
                    row["steps"] = _steps(opp)
                rows.append(row)
    bar.close()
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


def _grid_summary(asm, prm: dict, winds, betas) -> dict[str, Any]:
    """Worst damping and smallest target-loop phase margin over a grid, with where."""
    zmin, pmmin = (math.inf, None), (math.inf, None)
    for v in winds:
        for b0 in betas:
            opp = wl.operating_point(asm, _inputs(asm, v), {**prm, "pitch_beta0": b0})
            loops = {k: x for k, x in wl.standard_loops(asm).items() if k in TARGET_LOOPS}
            pa = wl.analyse_point(opp, loops)
            w = pa.worst
            if w is not None and w.zeta < zmin[0]:
                zmin = (w.zeta, f"{v:g} m/s, {b0:g} deg: {w.describe()}")
            for name, mg in pa.margins.items():
                if mg is not None and not math.isnan(mg.pm) and mg.pm < pmmin[0]:
                    pmmin = (mg.pm, f"{name} at {v:g} m/s, {b0:g} deg")
    return {"zeta_min": zmin[0], "zeta_where": zmin[1], "pm_min": pmmin[0],
            "pm_where": pmmin[1]}


def _fstd(asm, prm: dict, duration: float) -> dict[str, float]:
    ser = reference_series("normal", duration=duration)
    r = simulate(asm, island_inputs(asm, ser), duration, params={**prm, "pitch_beta0": 3.3})
    f = r["f_Hz"]
    return {"f_std_Hz": float(np.std(f)), "f_min_Hz": float(np.min(f)),
            "f_max_Hz": float(np.max(f)), "beta_max": float(np.max(r["beta"])),
            "status": r.status}


def tuning_study(asms: dict, quick: bool) -> dict[str, Any]:
    """Targets at the new and previous defaults; 1-D trade-off sweeps around the new ones."""
    winds = QUICK_V if quick else GRID_V
    betas = QUICK_BETA0 if quick else GRID_BETA0
    dur = 60.0 if quick else 600.0
    prev = dict(PREVIOUS_DEFAULTS)
    out: dict[str, Any] = {"targets": TARGETS, "grid": {"v": winds, "beta0": betas},
                           "f_series": f"reference normal wind, {dur:g} s, beta0 = 3.3 deg",
                           "now": {}, "previous": {}, "sweeps": []}
    for reg, asm in asms.items():
        out["now"][reg] = {**_grid_summary(asm, {}, winds, betas), **_fstd(asm, {}, dur)}
        prv = {k: v for k, v in prev.items() if k in asm.params}
        out["previous"][reg] = {**_grid_summary(asm, prv, winds, betas),
                                **_fstd(asm, prv, dur)}
    sweeps = SWEEPS[1:2] if quick else SWEEPS
    for reg, key, mults in sweeps:
        asm = asms[reg]
        k0 = float(asm.params[key])
        for m in ((0.0, 1.0) if quick else mults):
            prm = {key: k0 * m}
            out["sweeps"].append({"regulator": reg, "key": key, "mult": m, "value": k0 * m,
                                  **_grid_summary(asm, prm, winds, betas),
                                  **_fstd(asm, prm, dur)})
    return out


def island36(quick: bool) -> dict[str, Any]:
    """The 36 % case (Sec. 6.5): worst damping and target-loop margins, f std."""
    asms = _islands("36%")
    winds = QUICK_V if quick else GRID_V
    betas = QUICK_BETA0 if quick else GRID_BETA0
    dur = 60.0 if quick else 600.0
    return {reg: {**_grid_summary(a, {}, winds, betas), **_fstd(a, {}, dur)}
            for reg, a in asms.items()}


# ------------------------------------------------------------------------------------------
# figures
# ------------------------------------------------------------------------------------------
def _plt():
    import matplotlib.pyplot as plt

    return plt


def bode_figure(keep: dict, reg: str, points, title: str):
    plt = _plt()
    fig, axes = plt.subplots(3, len(points), figsize=(4.2 * len(points), 7.6), sharex=True,
                             squeeze=False)
    w = np.logspace(-3, 2.5, 800)
    for j, (v, b0) in enumerate(points):
        pa = keep.get((reg, v, b0))
        if pa is None:
            continue
        for name, lp in pa.loops.items():
            if not lp.active:
                continue
            g = wl.freqresp(lp.L, w)
            ph = np.degrees(np.unwrap(np.angle(g)))
            ph -= 360.0 * np.ceil(ph[0] / 360.0)  # start in (-360, 0]
            line, = axes[0, j].loglog(w, np.abs(g), label=name)
            axes[1, j].semilogx(w, ph, label=name)
            axes[2, j].loglog(w, np.abs(1.0 / (1.0 + g)), color=line.get_color())
            axes[2, j].loglog(w, np.abs(g / (1.0 + g)), ":", color=line.get_color())
        axes[0, j].axhline(1.0, color="0.5", lw=0.8)
        axes[1, j].axhline(-180.0, color="0.5", lw=0.8)
        axes[0, j].set_title(f"{v:g} m/s, beta0 {b0:g} deg ({pa.opp.branch})", fontsize=9)
        axes[2, j].set_xlabel("omega [rad/s]")
    axes[0, 0].set_ylabel("|L|")
    axes[1, 0].set_ylabel("arg L [deg]")
    axes[2, 0].set_ylabel("|S| (solid), |T| (dotted)")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def locus_figure(asm, key: str, point, gains, chosen: float, ref_gain: float | None = None):
    plt = _plt()
    opp = wl.operating_point(asm, _inputs(asm, point[0]), {"pitch_beta0": point[1]})
    ev = wl.gain_locus(opp, key, gains)
    mark = wl.gain_locus(opp, key, [chosen])[0]
    fig, ax = plt.subplots(figsize=(6.0, 4.6))
    sc = None
    for i in range(ev.shape[1]):
        sc = ax.scatter(ev[:, i].real, ev[:, i].imag, c=gains, s=6, cmap="viridis",
                        norm=_lognorm(gains))
    ax.plot(mark.real, mark.imag, "kx", ms=8, mew=2, label=f"chosen {key} = {chosen:g}")
    if ref_gain is not None:
        prev = wl.gain_locus(opp, key, [ref_gain])[0]
        ax.plot(prev.real, prev.imag, "r+", ms=9, mew=1.5, label=f"previous {ref_gain:g}")
    zeta = TARGETS["zeta"]
    r = np.linspace(0, 10, 2)
    ax.plot(-r * zeta / math.sqrt(1 - zeta**2), r, color="0.5", ls="--", lw=0.8,
            label=f"zeta = {zeta:g}")
    ax.plot(-r * zeta / math.sqrt(1 - zeta**2), -r, color="0.5", ls="--", lw=0.8)
    slow = mark[np.abs(mark) < 5]
    lim = max(1.5, float(np.max(np.abs(slow))) * 1.3) if slow.size else 3.0
    ax.set_xlim(-lim, 0.3 * lim)
    ax.set_ylim(-lim, lim)
    ax.axvline(0, color="0.3", lw=0.8)
    ax.set_xlabel("Re [1/s]")
    ax.set_ylabel("Im [rad/s]")
    ax.set_title(f"{asm.name}: eig(A({key})) at {point[0]:g} m/s, beta0 {point[1]:g} deg",
                 fontsize=9)
    if sc is not None:
        fig.colorbar(sc, ax=ax, label=key)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return fig, ev


def _lognorm(gains):
    from matplotlib.colors import LogNorm, Normalize

    g = np.asarray(gains, float)
    if np.all(g > 0):
        return LogNorm(vmin=g.min(), vmax=g.max())
    return Normalize(vmin=g.min(), vmax=g.max())


def trend_figure(rows: list[dict]):
    """Worst damping, pitch-loop PM and dP/dbeta against wind speed, per beta0."""
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for reg in REGULATORS:
        for b0, ls in zip(GRID_BETA0, ("-.", "-", "--", ":"), strict=True):
            rr = [r for r in rows if r["regulator"] == reg and r["beta0"] == b0]
            if not rr:
                continue
            v = [r["v"] for r in rr]
            axes[0].plot(v, [r["worst"]["zeta"] for r in rr], ls, marker="o", ms=3,
                         label=f"{reg} {b0:g}°")
            pm = [(r["loops"].get("pitch") or {}).get("pm") for r in rr]
            axes[1].plot(v, [np.nan if p is None else p for p in pm], ls, marker="o", ms=3)
            if reg == "mppt":
                axes[2].plot(v, [r["dP_dbeta"] for r in rr], ls, marker="o", ms=3,
                             label=f"beta0 {b0:g}°")
    axes[0].axhline(TARGETS["zeta"], color="0.5", lw=0.8)
    axes[1].axhline(TARGETS["pm_deg"], color="0.5", lw=0.8)
    axes[0].set_ylabel("worst damping zeta")
    axes[1].set_ylabel("pitch-loop phase margin [deg]")
    axes[2].set_ylabel("dP_aero/dbeta [pu/deg]")
    for ax in axes:
        ax.set_xlabel("wind speed [m/s]")
    axes[0].legend(fontsize=6, ncol=2)
    axes[2].legend(fontsize=7)
    fig.tight_layout()
    return fig


def step_figure(asms: dict, cases):
    plt = _plt()
    fig, axes = plt.subplots(len(cases), 3, figsize=(12, 2.8 * len(cases)), squeeze=False)
    for i, (reg, v, b0, inp, size) in enumerate(cases):
        asm = asms[reg]
        opp = wl.operating_point(asm, _inputs(asm, v), {"pitch_beta0": b0})
        sides = {k: -1 for k in opp.kinks if k.endswith("beta_f")} if inp == "P_load" else None
        c = wl.step_compare(opp, inp, size, t_end=60.0, outputs=("omega", "beta", "f"),
                            sides=sides)
        for j, name in enumerate(("omega", "beta", "f")):
            ax = axes[i, j]
            ax.plot(c.t, c.y_nl[name], label="nonlinear")
            ax.plot(c.t, c.y_lin[name], "--", label="linear")
            ax.set_title(f"{reg} {v:g} m/s {b0:g}°, {inp} +{size:g}: d{name}", fontsize=8)
            ax.set_xlabel("t [s]")
        axes[i, 0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def tradeoff_figure(tuning: dict):
    plt = _plt()
    keys = sorted({(s["regulator"], s["key"]) for s in tuning["sweeps"]})
    fig, axes = plt.subplots(1, len(keys), figsize=(3.6 * len(keys), 3.4), squeeze=False)
    for ax, (reg, key) in zip(axes[0], keys, strict=True):
        ss = [s for s in tuning["sweeps"] if s["regulator"] == reg and s["key"] == key]
        x = [s["value"] for s in ss]
        ax.plot(x, [s["f_std_Hz"] * 1e3 for s in ss], "o-", color="C0")
        ax.set_xlabel(f"{key} ({reg})")
        ax.set_ylabel("std f [mHz]", color="C0")
        ax2 = ax.twinx()
        ax2.plot(x, [s["zeta_min"] for s in ss], "s--", color="C3")
        ax2.axhline(TARGETS["zeta"], color="C3", lw=0.6)
        ax2.set_ylabel("worst zeta", color="C3")
        ax.axvline(next(s["value"] for s in ss if s["mult"] == 1.0), color="0.5", lw=0.8)
    fig.tight_layout()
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
    gm = d["gm"]
    gm = math.inf if gm == "inf" else gm
    low = d["gm_low"]
    gms = _fmt(gm)
    if low:
        gms += f" (↓{_fmt(low, 2)})"
    return (f"{gms} / {_fmt(d['pm'])}° @{_fmt(d['w_gc'], 2)} / "
            f"{_fmt(math.inf if d['dm'] == 'inf' else d['dm'], 2)} s / {_fmt(d['ms'])}")


def _markdown(res: dict[str, Any]) -> str:
    L = []
    L.append("# Linearised analysis of every regulator (thesis Ch. 3–4, 6)\n")
    L.append(f"wtcontrol {res['versions']['wtcontrol']}, python-control "
             f"{res['versions']['control']}{' — quick mode' if res['quick'] else ''}. "
             "Island of Sec. 6.1 (22 % wind), wind farm under each regulator; the loops "
             "are opened at a named signal of the linearised blocks (see "
             "`wtcontrol/linear.py`).\n")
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
    for reg in REGULATORS:
        for lab in ("previous", "now"):
            s = t[lab][reg]
            L.append(f"| {reg} | {lab} | {_fmt(s['zeta_min'])} ({s['zeta_where']}) | "
                     f"{_fmt(s['pm_min'])} ({s['pm_where']}) | {s['f_std_Hz'] * 1e3:.1f} | "
                     f"{s['f_min_Hz']:.3f} | {s['beta_max']:.1f} |")
    L.append("")
    if res.get("island36"):
        L.append("36 % case (Sec. 6.5, G2 and G5 out) with the new defaults — a check, not a "
                 "target:\n")
        L.append("| regulator | worst ζ (where) | min PM [°] (where) | std f [mHz] |\n"
                 "|---|---|---|---|")
        for reg, s in res["island36"].items():
            L.append(f"| {reg} | {_fmt(s['zeta_min'])} ({s['zeta_where']}) | "
                     f"{_fmt(s['pm_min'])} ({s['pm_where']}) | {s['f_std_Hz'] * 1e3:.1f} |")
        L.append("")
    L.append("Trade-off (one gain varied, the others at the new defaults):\n")
    L.append("| regulator | gain | value | worst ζ | min PM [°] | std f [mHz] | β max [°] |\n"
             "|---|---|---|---|---|---|---|")
    for s in t["sweeps"]:
        L.append(f"| {s['regulator']} | `{s['key']}` | {s['value']:g} | {_fmt(s['zeta_min'])} | "
                 f"{_fmt(s['pm_min'])} | {s['f_std_Hz'] * 1e3:.1f} | {s['beta_max']:.1f} |")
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
    for reg in REGULATORS:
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
        L.append(f"\n![bode {reg}](bode_{reg}.png)\n")

    L.append("## How the modes move with wind speed and pitch offset\n")
    L.append("dP/dβ is small at β = 0 (the c_p fit's slope −c3 at zero pitch) and grows with "
             "pitch and wind: the pitch loop is weak below rated with β0 = 0 and strongest in "
             "full load at high wind.\n\n![trends](trends.png)\n")

    L.append("## Root loci\n")
    L.append("eig(A(k)) of the closed linear model, re-linearised at each gain; × the new "
             "default, + the previous one; dashed: ζ = 0.3.\n")
    for lo in res["loci"]:
        L.append(f"- `{lo['key']}` ({lo['regulator']}, {lo['point'][0]:g} m/s, "
                 f"{lo['point'][1]:g}°): worst ζ {_fmt(lo['zeta_at_chosen'])} at the chosen "
                 f"{lo['chosen']:g}; ζ ≥ {TARGETS['zeta']:g} for {lo['range_ok']}; "
                 f"unstable for {lo['unstable']} (swept {lo['swept'][0]:.3g}–"
                 f"{lo['swept'][1]:.3g}).")
        L.append(f"\n  ![locus](locus_{lo['key']}.png)\n")

    L.append("## python-control cross-check\n")
    d = res["disagreements"]
    L.append(f"`control.stability_margins` on each loop by its polynomial path (`ss`) and "
             f"its frequency-response path (`frd`, on our grid), against ours: "
             f"{len(d)} disagreement(s) over {res['n_loops_checked']} loops.\n")
    if d:
        L.append("| loop | point | method | quantity | ours | python-control | at ω |\n"
                 "|---|---|---|---|---|---|---|")
        for x in d[:60]:
            L.append(f"| {x['loop']} | {x['point']} | {x['method']} | {x['quantity']} | "
                     f"{_fmt(x['ours'])} | {_fmt(x['python_control'])} | "
                     f"{_fmt(x.get('w_python_control'))} |")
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
    L.append(f"Run time {res['runtime_s']:.1f} s.\n")
    return "\n".join(L)


def report_section(res: dict[str, Any]) -> str:
    """A short section for the reproduction report (wtcontrol/studies/reproduce.py)."""
    t = res["tuning"]["now"]
    lines = ["## Linearised analysis (stability/stability.md)\n",
             "| regulator | worst ζ | min PM [°] | std f [mHz] |\n|---|---|---|---|"]
    for reg in REGULATORS:
        s = t[reg]
        lines.append(f"| {reg} | {_fmt(s['zeta_min'])} | {_fmt(s['pm_min'])} | "
                     f"{s['f_std_Hz'] * 1e3:.1f} |")
    lines.append(f"\npython-control disagreements: {len(res['disagreements'])}.\n")
    return "\n".join(lines)


def main(quick: bool = False, out: str | Path = "results/stability") -> dict[str, Any]:
    """Run the study; write ``<out>/stability.md``, ``<out>/stability.json`` and figures."""
    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    asms = _islands("22%")
    winds = QUICK_V if quick else GRID_V
    betas = QUICK_BETA0 if quick else GRID_BETA0
    rows, disagreements, keep = analyse_grid(asms, winds, betas, steps=True,
                                             cross_check=True)
    defaults = {**SpeedParams().to_params(), **PitchParams().to_params(),
                **RegulatorParams().to_params(), **SetPointParams().to_params()}
    res: dict[str, Any] = {
        "quick": quick, "grid": rows, "disagreements": disagreements,
        "n_loops_checked": sum(1 for r in rows for v in r["loops"].values() if v),
        "defaults": {k: defaults[k] for k in TUNED_KEYS},
        "versions": {"wtcontrol": __version__, "control": ct.__version__},
    }
    res["step_keys"] = sorted({k for r in rows for k in (r.get("steps") or {})})

    # figures
    pts = [(v, b) for v, b in ((8.0, 3.3), (11.0, 3.3), (13.0, 3.3)) if v in winds]
    pts = pts or [(winds[0], betas[-1])]
    for reg in REGULATORS:
        save_figure(bode_figure(keep, reg, [p for p in pts if (reg, *p) in keep],
                                f"Loop gains, {asms[reg].name}"), out / f"bode_{reg}.png")
    save_figure(trend_figure(rows), out / "trends.png")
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
    res["loci"] = loci
    res["tuning"] = tuning_study(asms, quick)
    save_figure(tradeoff_figure(res["tuning"]), out / "tradeoff.png")
    res["island36"] = None if quick else island36(quick)
    res["runtime_s"] = time.perf_counter() - t0
    write_text_atomic(out / "stability.md", _markdown(res))
    write_json_atomic(out / "stability.json", res)
    return res


if __name__ == "__main__":  # pragma: no cover
    main()
