"""The regulators compared at equal control effort, besides the thesis's gains.

c-reg adds f-reg's droop terms to P-reg's (Sec. 4.3, Figs. 4.7, 4.8): with the gains of
both it is the higher-gain controller, so "c-reg gives the smoothest frequency" (Sec.
6.4.1) may say no more than "more gain is better".  Here f-reg, P-reg and c-reg are also
compared at equal effort, 22 % island, normal reference series:

* **equal pitch travel** -- each regulator's gains (all of them, speed and pitch side) scaled
  by one factor g so that its total pitch travel (integral of |dβ/dt|, the actuator's duty)
  equals f-reg's at the thesis's gains (f-reg: the reference method of the thesis, ÅF's),
  at β0 = 3.3°;
* **equal energy cost** -- each regulator, at the thesis's gains, at the pitch offset that
  gives 95 % of the MPPT 0° energy (the thesis's definition of its 3.3° level, Sec. 6.3).

Both from scans (gain factors :data:`GAIN_SCALES`, offsets :data:`OFFSETS`) interpolated
linearly to the target.  Each comparison is judged by the rules of
:mod:`wtcontrol.studies.judgement`.  Writes ``<out>/effort/summary.json`` and a figure.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from wtcontrol.core.names import REGULATOR_LABELS
from wtcontrol.runtime.files import write_json_atomic
from wtcontrol.studies import judgement as J

REGS = ("f-reg", "p-reg", "c-reg")
LAB = REGULATOR_LABELS
#: the gains each regulator uses (RegulatorParams): c-reg all four (Sec. 4.3)
GAINS = {"f-reg": ("reg_k_fs", "reg_k_fp"), "p-reg": ("reg_k_ps", "reg_k_pp"),
         "c-reg": ("reg_k_fs", "reg_k_fp", "reg_k_ps", "reg_k_pp")}
#: the factors on a regulator's gains scanned at 3.3° (chosen: a decade around 1)
GAIN_SCALES = (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0)
#: the pitch offsets scanned at the thesis's gains [deg] (chosen: around 3.3°)
OFFSETS = (2.0, 2.5, 3.0, 3.3, 3.6, 4.0, 4.5)
#: the energy target of the equal-cost comparison: the thesis's 3.3° level (Sec. 6.3)
ENERGY_TARGET = 0.95
BETA0 = 3.3
FIG = "fig_effort.png"


def key(reg: str, scale: float = 1.0, beta0: float = BETA0) -> str:
    """The key of one run: regulator, gain factor and pitch offset.

    Parameters
    ----------
    reg : str
        The regulator.
    scale : float
        The factor on its gains.
    beta0 : float
        The pitch offset [deg].

    Returns
    -------
    str
        ``"effort|reg|x<scale>|<beta0>"``.
    """
    return f"effort|{reg}|x{scale:g}|{beta0:g}"


def gain_params(reg: str, scale: float) -> dict[str, float]:
    """A regulator's gains scaled by one factor, as parameter overrides.

    Parameters
    ----------
    reg : str
        The regulator (its gains: :data:`GAINS`; c-reg all four).
    scale : float
        The factor.

    Returns
    -------
    dict of str to float
        The scaled gains; empty at a factor of 1.
    """
    from wtcontrol.core.params import RegulatorParams

    d = RegulatorParams().to_params()
    return {k: d[k] * scale for k in GAINS[reg]} if scale != 1.0 else {}


def all_cases(duration: float) -> dict[str, Any]:
    """Every run of the study: MPPT at 0°, the gain scans at 3.3° and the offset scans.

    Parameters
    ----------
    duration : float
        The length of every run [s].

    Returns
    -------
    dict of str to Scenario
        The scenarios by :func:`key`.
    """
    from wtcontrol.runs.scenario import Scenario

    c: dict[str, Any] = {}

    def add(k, reg, beta0, params=None):
        c[k] = Scenario(name=k, system="island", case="22%", regulator=reg, beta0=beta0,
                        wind="normal", duration=duration, params=params or {})

    add(key("mppt", beta0=-1.0), "mppt", -1.0)
    for reg in REGS:
        for s in GAIN_SCALES:
            add(key(reg, s), reg, BETA0, gain_params(reg, s))
        for b in OFFSETS:
            if b != BETA0:
                add(key(reg, beta0=b), reg, b)
    return c


def at_target(x, y, target: float) -> float | None:
    """The value of ``y`` where ``x`` first reaches a target along the scan, interpolated linearly.

    Parameters
    ----------
    x : sequence of float
        The scanned measure (pitch travel, energy yield), in scan order.
    y : sequence of float
        The value read off (gain factor, offset, frequency measure).
    target : float
        The target of ``x``.

    Returns
    -------
    float or None
        ``y`` at the first crossing, or None if ``x`` never reaches the target.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    for i in range(len(x) - 1):
        a, b = x[i], x[i + 1]
        if (a - target) * (b - target) <= 0 and a != b:
            return float(y[i] + (target - a) / (b - a) * (y[i + 1] - y[i]))
        if a == target:
            return float(y[i])
    return float(y[-1]) if x[-1] == target else None


def evaluate(M: dict[str, dict[str, float]]) -> dict[str, Any]:
    """The scans, the equal-effort points and the claims from the run metrics.

    Parameters
    ----------
    M : dict of str to dict
        The run metrics by :func:`key`.

    Returns
    -------
    dict
        ``thesis_gains``, ``gain_scan``, ``offset_scan``, ``travel_target_deg``,
        ``energy_target``, ``equal_travel``, ``equal_energy`` (per regulator the
        interpolated frequency standard deviation [mHz], largest deviation [Hz], travel and
        yield) and ``claims``.
    """
    e_ref = M[key("mppt", beta0=-1.0)]["energy_MWh"]

    def row(m):
        return {"std_mHz": m["f_std_Hz"] * 1000, "max_Hz": m["max_abs_deviation_Hz"],
                "travel_deg": m["pitch_travel_deg"], "energy_yield": m["energy_MWh"] / e_ref}

    gains = {r: [{"scale": s, **row(M[key(r, s)])} for s in GAIN_SCALES] for r in REGS}
    offs = {r: [{"beta0": b, **row(M[key(r, beta0=b)] if b != BETA0 else M[key(r, 1.0)])}
                for b in OFFSETS] for r in REGS}
    thesis = {r: next(g for g in gains[r] if g["scale"] == 1.0) for r in REGS}
    travel_target = thesis["f-reg"]["travel_deg"]
    travel, energy = {}, {}
    for r in REGS:
        g = gains[r]
        x = [v["travel_deg"] for v in g]
        travel[r] = {k: at_target(x, [v[k] for v in g], travel_target)
                     for k in ("scale", "std_mHz", "max_Hz", "energy_yield")}
        o = offs[r]
        x = [v["energy_yield"] for v in o]
        energy[r] = {k: at_target(x, [v[k] for v in o], ENERGY_TARGET)
                     for k in ("beta0", "std_mHz", "max_Hz", "travel_deg")}
    res = {"thesis_gains": thesis, "gain_scan": gains, "offset_scan": offs,
           "travel_target_deg": travel_target, "energy_target": ENERGY_TARGET,
           "equal_travel": travel, "equal_energy": energy}
    res["claims"] = claims(res)
    return res


def claims(res: dict[str, Any]) -> list[dict[str, Any]]:
    """Which result survives at equal effort: c-reg the smoothest, f-reg smoother than P-reg.

    The claims of Sec. 6.4.1 (c-reg) and Sec. 6.4.3 (f-reg against P-reg), judged at the
    thesis's gains, at equal pitch travel and at equal energy cost.

    Parameters
    ----------
    res : dict
        The scans and equal-effort points (:func:`evaluate`).

    Returns
    -------
    list of dict
        The claim rows (:func:`wtcontrol.studies.ch6_island.claim`).
    """
    from wtcontrol.studies.ch6_island import claim

    rows = []
    rs = J.STD_RESOLUTION.value
    for what, pts in (("the thesis's gains", res["thesis_gains"]),
                      ("equal pitch travel", res["equal_travel"]),
                      ("equal energy cost", res["equal_energy"])):
        v = {r.replace("-", ""): (None if pts[r]["std_mHz"] is None else pts[r]["std_mHz"])
             for r in REGS}
        v = {k: (round(x, 6) if x is not None else None) for k, x in v.items()}
        ok = all(x is not None for x in v.values())
        rule_c = ("freg is not None and preg is not None and creg is not None and "
                  f"creg + {rs:g} < freg and creg + {rs:g} < preg")
        rule_f = f"freg is not None and preg is not None and freg + {rs:g} < preg"
        for text, thesis, rule, note in (
                (f"c-reg gives the smoothest frequency at {what} (Sec. 6.4.1)",
                 "c-reg marginally smoother", rule_c,
                 f"c-reg's std lower than f-reg's and P-reg's by more than {rs:g} mHz"),
                (f"f-reg gives a smoother frequency than P-reg at {what} (Sec. 6.4.3)",
                 "f-reg slightly better", rule_f,
                 f"f-reg's std lower than P-reg's by more than {rs:g} mHz")):
            shown = {k: x for k, x in v.items() if k in rule}
            holds = bool(J.evaluate(rule, shown))
            d = J.decimals(rule, {k: x for k, x in shown.items() if x is not None},
                           {k: 1 for k in shown})
            ours = ", ".join(f"{LAB[r]} " + ("n/a" if v[r.replace('-', '')] is None else
                                             f"{v[r.replace('-', '')]:.{d.get(r.replace('-', ''), 1)}f}"
                                             " mHz")
                             for r in REGS if r.replace("-", "") in shown)
            if not ok:
                note += "; n/a: the target is outside that regulator's scan"
            rows.append(claim(text, thesis, ours, holds, note, values=shown, rule=rule))
    return rows


def figure(res: dict[str, Any], path: Path) -> str:
    """The study's figure: frequency smoothness against pitch travel and against energy yield.

    Parameters
    ----------
    res : dict
        The study's result (:func:`evaluate`).
    path : pathlib.Path
        The image file written.

    Returns
    -------
    str
        The file's name.
    """
    from wtcontrol.plotting import figure_file

    # copied from the user cache when this code drew it from the same data
    return figure_file(_draw_figure, res, path)


def _draw_figure(res: dict[str, Any], path: Path) -> str:
    import matplotlib.pyplot as plt

    from wtcontrol.plotting import save_figure

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.4))
    for i, r in enumerate(REGS):
        g = res["gain_scan"][r]
        a1.plot([v["travel_deg"] for v in g], [v["std_mHz"] for v in g], "-o", ms=4,
                color=f"C{i}", label=f"{LAB[r]}: gains × {GAIN_SCALES[0]:g} … "
                                     f"{GAIN_SCALES[-1]:g}")
        th = res["thesis_gains"][r]
        a1.plot(th["travel_deg"], th["std_mHz"], "*", ms=12, color=f"C{i}", mec="k",
                label=f"{LAB[r]} at the thesis's gains")
        o = res["offset_scan"][r]
        a2.plot([v["energy_yield"] * 100 for v in o], [v["std_mHz"] for v in o], "-o", ms=4,
                color=f"C{i}", label=f"{LAB[r]}: β0 = {OFFSETS[0]:g} … {OFFSETS[-1]:g}°")
    a1.axvline(res["travel_target_deg"], color="0.4", ls="--", lw=0.9,
               label="equal pitch travel: f-reg's at the thesis's gains")
    a2.axvline(res["energy_target"] * 100, color="0.4", ls="--", lw=0.9,
               label=f"equal energy: {res['energy_target']:.0%} of MPPT 0°")
    a1.set_xlabel("pitch travel over the run [deg]")
    a2.set_xlabel("energy yield [% of MPPT 0°]")
    for ax, t in ((a1, f"gain scan at β0 = {BETA0:g}°"),
                  (a2, "offset scan at the thesis's gains")):
        ax.set_ylabel("frequency std [mHz]")
        ax.set_title(t + ", 22 % island, normal wind", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.wt_tight = False
    return save_figure(fig, path).name


def main(quick: bool = False, out: str | Path = "results", workers: int | None = None,
         progress: bool = False) -> dict[str, Any]:
    """Run the study, write ``<out>/effort/summary.json`` and the figure.

    Parameters
    ----------
    quick : bool
        150-s runs instead of 600 s.
    out : str or pathlib.Path
        The results folder.
    workers : int, optional
        Processes the runs use.
    progress : bool
        Show a progress bar.

    Returns
    -------
    dict
        :func:`evaluate`'s result and ``quick``, ``duration_s``, ``figures`` and ``status``
        (runs not ``"ok"``).
    """
    from wtcontrol.runs.scenario import run_many

    out = Path(out) / "effort"
    duration = 150.0 if quick else 600.0
    cases = all_cases(duration)
    results = run_many(list(cases.values()), workers=workers, progress=progress,
                       cache=True, desc="equal-effort cases")
    M = {k: r["metrics"] for k, r in zip(cases, results, strict=True)}
    res = evaluate(M)
    res.update(quick=quick, duration_s=duration, figures=[figure(res, out / FIG)],
               status={k: r["status"] for k, r in zip(cases, results, strict=True)
                       if r["status"] != "ok"})
    write_json_atomic(out / "summary.json", res)
    return res


def _f(x, fmt):
    return "n/a" if x is None else format(x, fmt)


def report_section(res: dict[str, Any], prefix: str = "effort/") -> str:
    """The equal-effort section of the reproduction report, as Markdown.

    Parameters
    ----------
    res : dict
        The summary of :func:`main`.
    prefix : str
        Put before the figure's file name in the link (relative to the results folder).

    Returns
    -------
    str
        The section's Markdown.
    """
    from wtcontrol.report import figure_md

    L = ["## The regulators at equal control effort", ""]
    if res["quick"]:
        L += [f"*Quick mode: {res['duration_s']:.0f}-s runs.*", ""]
    L += ["c-reg carries the gains of f-reg and of P-reg together (Sec. 4.3), so its lead "
          "at the thesis's gains may be more gain, not a better structure.  Here each "
          "regulator is also compared at f-reg's pitch travel (all its gains scaled by one "
          f"factor, β0 = {BETA0:g}°) and at {res['energy_target']:.0%} of the MPPT 0° energy "
          "(its pitch offset moved, the thesis's gains); 22 % island, normal reference series.  "
          "Equal pitch travel is the test of 'more gain': the equal-energy comparison keeps "
          "each regulator's gains.",
          "", "| regulator | thesis's gains: std [mHz] / travel [°] / energy | equal travel "
          f"({res['travel_target_deg']:.0f}°): gain factor / std [mHz] / energy | equal energy "
          f"({res['energy_target']:.0%}): β0 [°] / std [mHz] / travel [°] |",
          "|---|---|---|---|"]
    for r in REGS:
        th, tr, en = (res["thesis_gains"][r], res["equal_travel"][r], res["equal_energy"][r])
        L.append(f"| {LAB[r]} | {th['std_mHz']:.1f} / {th['travel_deg']:.0f} / "
                 f"{th['energy_yield']:.1%} | {_f(tr['scale'], '.2f')} / "
                 f"{_f(tr['std_mHz'], '.1f')} / "
                 f"{_f(tr['energy_yield'] and tr['energy_yield'] * 100, '.1f')} % | "
                 f"{_f(en['beta0'], '.2f')} / {_f(en['std_mHz'], '.1f')} / "
                 f"{_f(en['travel_deg'], '.0f')} |")
    L += ["", "| claim | kind | thesis | ours | holds | rule |", "|---|---|---|---|---|---|"]
    for c in res["claims"]:
        L.append(f"| {c['claim']} | {c['kind']} | {c['thesis']} | {c['ours']} | "
                 f"{'holds' if c['holds'] else '**does not hold**'} | {c['note']} |")
    surv = _survives(res["claims"])
    L += ["", surv, ""]
    if FIG in res.get("figures", ()):
        L.append(figure_md(f"{prefix}{FIG}", "The regulators at equal effort: frequency std "
                           "against pitch travel as each "
                           "regulator's gains are scaled (left; stars: the thesis's gains) and "
                           "against the energy yield as its pitch offset moves (right); dashed "
                           "lines: the equal-effort targets.  Read: at a dashed line the lowest "
                           "curve is the smoothest regulator for that effort."))
    return "\n".join(L) + "\n"


def _survives(rows: list[dict[str, Any]]) -> str:
    by = {c["claim"]: c["holds"] for c in rows}
    out = []
    for name, tmpl in (("c-reg the smoothest", "c-reg gives the smoothest frequency at {}"),
                       ("f-reg smoother than P-reg",
                        "f-reg gives a smoother frequency than P-reg at {}")):
        h = [next(v for k, v in by.items() if k.startswith(tmpl.format(w)))
             for w in ("the thesis's gains", "equal pitch travel", "equal energy cost")]
        word = {True: "holds", False: "does not hold"}
        out.append(f"**{name}**: {word[h[0]]} at the thesis's gains; at equal pitch travel "
                   f"{word[h[1]]}" + (" (the lead is more gain)" if h[0] and not h[1] else "")
                   + f"; at equal energy cost {word[h[2]]} (the thesis's gains kept, so more "
                   "gain still counts there).")
    return "  ".join(out)
