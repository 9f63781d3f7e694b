"""Linearised analysis of every regulator, the report: ``stability.md`` (the tuned gains,
operating points, margins per regulator and point, modes, root loci, the python-control
cross-check, linear against nonlinear) and the reproduction report's section.

The study's overview is in :mod:`wtcontrol.studies.stability`.
"""

from __future__ import annotations

from typing import Any

from wtcontrol.core.names import REGULATORS
from wtcontrol.runtime.files import json_number, provenance_line
from wtcontrol.studies.formatting import number

from .compute import (
    DISAGREEMENT_KINDS,
    PREVIOUS_DEFAULTS,
    TARGETS,
    TUNED_KEYS,
    disagreement_counts,
    disagreement_kind,
    file_label,
)

__all__ = ["FINDINGS", "FIGURE_CAPTIONS", "markdown_report", "report_section"]

#: what the tuning found limits each gain: the opening of the report's "Tuned gains"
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


def markdown_report(res: dict[str, Any]) -> str:
    """The study's report, ``stability.md``.

    Sections: the tuned gains (targets, findings, previous and new defaults, the 36 % check,
    the trade-off), the operating points, the margins per regulator and point with the Bode
    figures, the modes against wind speed and pitch offset, the root loci, the python-control
    cross-check and linear against nonlinear.

    Parameters
    ----------
    res : dict
        The study's result, as :func:`~wtcontrol.studies.stability.main` writes it to
        ``stability.json``.

    Returns
    -------
    str
        The Markdown text; the figures are linked by their file names (in the same folder).
    """
    L = []
    L.append("# Linearised analysis of every regulator (thesis Ch. 3–4, 6)\n")
    L.append(f"{provenance_line()}{' — quick mode' if res['quick'] else ''}. "
             "Island of Sec. 6.1 (22 % wind), wind farm under each regulator; the loops "
             "are opened at a named signal of the linearised blocks (see "
             "`wtcontrol.analysis.linear`).\n")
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
        L.append(f"\n![bode {reg}](bode_{file_label(reg)}.png)\n")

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
                     f"{x.get('kind') or disagreement_kind(x)} | {number(x['ours'])} | "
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
    """A short section for the reproduction report, with the study's figures.

    The worst damping, smallest target-loop phase margin and frequency std of each of the
    thesis's regulators with the tuned defaults, every figure with its caption, and the
    python-control disagreements by kind (:mod:`wtcontrol.studies.reproduce`).

    Parameters
    ----------
    res : dict
        The study's result (:func:`~wtcontrol.studies.stability.main`).
    prefix : str
        Prefix of the links to ``stability.md`` and the figures (relative to the report).

    Returns
    -------
    str
        The Markdown section.
    """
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
