"""Chapter 6 reproduction: the 60 MW farm in the island of six hydro units.

Studies (each writes ``<out>/<study>/summary.json`` and its figures):

* ``sec6_3`` -- deloading levels 0 / 3.3 / 6.0 deg under MPPT, f-reg and P-reg in normal
  wind (Figs. 6.3-6.6, Table 6.2), and the deloading calibration (Sec. 6.3: which offsets
  give 95 % and 80 % of the MPPT energy in our model);
* ``sec6_4`` -- the three regulators at 3.3 deg in normal and extreme wind (Figs. 6.7-6.10,
  Table 6.3);
* ``sec6_5`` -- the 36 % wind-share island (Fig. 6.11);
* ``sec6_6`` -- P-reg with and without the regulated pitch controller at 0 and 3.3 deg
  (Figs. 6.12-6.15);
* ``fig4_6`` -- the variable power set point on the unregulated turbine (Fig. 4.6).

Each claim of Secs. 6.3-6.6 and Ch. 8 is judged by a stated, quantitative rule and
reported as holds / does not hold, beside the thesis's figure.  Our wind series are
synthetic (IEC Kaimal; docs/model.md, Wind), not the thesis's measured ones, so numbers differ.

"Smoother frequency" is judged on the standard deviation of the frequency over the run
and on the largest deviation from 50 Hz, peaks and dips apart where the thesis names them;
every comparison counts only beyond a threshold of :mod:`wtcontrol.studies.judgement`
(the claims themselves: :mod:`wtcontrol.studies.ch6_claims`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from wtcontrol.runs.scenario import Scenario, run_many
from wtcontrol.runtime.files import write_json_atomic
from wtcontrol.studies.ch6_keys import OFFSETS, REG_LABEL, key  # noqa: F401 - re-exported
from wtcontrol.studies.claims import CLAIM_KINDS, claim, claim_counts  # noqa: F401 - re-exported

THESIS_TABLE_6_2 = {  # energy yield, normal wind (Sec. 6.3.4)
    "MPPT": {"0°": 1.00, "3.3°": 0.95, "6.0°": 0.80},
    "f-reg": {"0°": 0.99, "3.3°": 0.94, "6.0°": 0.80},
    "P-reg": {"0°": 0.98, "3.3°": 0.94, "6.0°": 0.82},
}
THESIS_TABLE_6_3 = {  # energy yield at 3.3 deg (Sec. 6.4.3); the MPPT row is the 0° reference
    "MPPT": {"normal": 1.00, "extreme": 1.00},
    "f-reg": {"normal": 0.94, "extreme": 0.90},
    "P-reg": {"normal": 0.94, "extreme": 0.92},
    "c-reg": {"normal": 0.94, "extreme": 0.90},
}


def all_cases(duration: float) -> dict[str, Scenario]:
    """Every simulation the chapter needs, deduplicated by key.

    Parameters
    ----------
    duration : float
        The length of every run [s].

    Returns
    -------
    dict of str to Scenario
        The scenarios by :func:`key`.
    """
    c: dict[str, Scenario] = {}

    def add(reg, off, wind="normal", case="22%", pitch=True, params=None, tag=""):
        k = key(reg, off, wind, case, pitch, tag)
        c[k] = Scenario(name=k, system="island", regulator=reg, beta0=OFFSETS[off],
                        pitch_regulated=pitch, case=case, wind=wind, duration=duration,
                        params=params or {})

    for reg in ("mppt", "f-reg", "p-reg"):
        for off in OFFSETS:
            add(reg, off)
    for wind in ("normal", "extreme"):
        add("mppt", "0°", wind)
        add("mppt", "3.3°", wind)
        for reg in ("f-reg", "p-reg", "c-reg"):
            add(reg, "3.3°", wind)
    add("mppt", "0°", case="36%")
    for reg in ("f-reg", "p-reg", "c-reg"):
        add(reg, "3.3°", case="36%")
    add("mppt", "0°", case="36%")
    for off in ("0°", "3.3°"):
        add("p-reg", off, pitch=False)
    # Fig. 4.6: the set point computed on the unregulated turbine (P-reg with zero gains)
    for wind in ("normal", "extreme"):
        add("p-reg", "0°", wind, params={"reg_k_ps": 0.0, "reg_k_pp": 0.0}, tag="|setpoint")
    return c


def evaluate(runs: dict[str, dict], calib: dict | None) -> dict[str, Any]:
    """Tables 6.2 and 6.3 and the claims from the run metrics.

    Parameters
    ----------
    runs : dict of str to dict
        The results of :func:`~wtcontrol.runs.scenario.run_scenario` by case key
        (:func:`all_cases`).
    calib : dict or None
        The deloading calibration (targets 0.95 and 0.80).

    Returns
    -------
    dict
        ``table_6_2`` and ``table_6_3`` (energy yields, 0-1), ``claims``,
        ``reference_energy_MWh``, ``failures`` (cases whose status is not ``"ok"``) and
        ``metrics``.
    """
    M = {k: r["metrics"] for k, r in runs.items()}
    status = {k: r["status"] for k, r in runs.items()}
    e = {k: m["energy_MWh"] for k, m in M.items()}
    ref = {w: e[key("mppt", "0°", w)] for w in ("normal", "extreme")}
    ref36 = e[key("mppt", "0°", case="36%")]

    t62 = {REG_LABEL[reg]: {off: e[key(reg, off)] / ref["normal"] for off in OFFSETS}
           for reg in ("mppt", "f-reg", "p-reg")}
    t63 = {"MPPT": {w: 1.0 for w in ("normal", "extreme")}}
    for reg in ("f-reg", "p-reg", "c-reg"):
        t63[REG_LABEL[reg]] = {w: e[key(reg, "3.3°", w)] / ref[w] for w in ("normal", "extreme")}

    # the claims of Secs. 6.3-6.6 and Ch. 8, judged by wtcontrol.studies.judgement's rules
    from wtcontrol.studies.ch6_claims import ch6_claims

    claims = ch6_claims(M, t62, t63, calib)
    failures = {k: s for k, s in status.items() if s != "ok"}
    return {"table_6_2": t62, "table_6_3": t63, "claims": claims,
            "reference_energy_MWh": {**ref, "36%": ref36}, "failures": failures,
            "metrics": M}


class _Signal:
    """One signal of a result for :func:`~wtcontrol.plotting.traces_figure` (``.t``, ``[name]``)."""

    def __init__(self, t, name: str, y):
        self.t, self.name, self.y = t, name, y

    def __getitem__(self, name: str):
        return self.y


def _traces_figure(series: dict, signal: str, ylabel: str, title: str, scale: float):
    """One signal of several runs; the frequency with the 49.9-50.1 Hz band dotted."""
    from wtcontrol.plotting import traces_figure

    f = traces_figure(series, signal, ylabel, title, scale=scale)
    if signal == "f_Hz":
        for y in (49.9, 50.1):
            f.axes[0].axhline(y, color="0.6", ls=":", lw=0.8)
    return f


def _fig_4_6(panels: dict):
    """Fig. 4.6: the set point and power of the unregulated turbine, per wind
    (``panels``: wind to time, P_g and P_set [pu], wind speed and base [MVA])."""
    import matplotlib.pyplot as plt

    f, axes = plt.subplots(2, 1, figsize=(8, 6.6), sharex=True, layout="constrained")
    handles = []
    for ax, wind in zip(axes, ("normal", "extreme"), strict=True):
        t, p_g, p_set, v, base = panels[wind]
        h1, = ax.plot(t, p_g * base, color="C0", label="generated power P_g")
        h2, = ax.plot(t, p_set * base, color="C1", ls="--", lw=1.6,
                      label="power set point P_set")
        ax.set_ylabel("power [MW]")
        ax2 = ax.twinx()
        h3, = ax2.plot(t, v, color="0.55", lw=0.8, ls=":",
                       label="wind speed v (right axis)")
        ax2.set_ylabel("wind speed v [m/s]")
        ax.set_title(f"Variable power set point, {wind} wind (Fig. 4.6; P_set not used)",
                     fontsize=10)
        ax.grid(alpha=0.3)
        ax.set_xlim(float(t[0]), float(t[-1]))
        handles = [h1, h2, h3]
    axes[-1].set_xlabel("time [s]")
    f.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    return f


def figures(runs: dict[str, dict], out: Path) -> tuple[dict[str, list[str]], dict[str, str]]:
    """Figs. 4.6 and 6.3-6.15 as PNG files, grouped by study folder.

    Parameters
    ----------
    runs : dict of str to dict
        The results with traces by case key.
    out : pathlib.Path
        The results folder (one subfolder per study).

    Returns
    -------
    tuple of dict and dict
        The file names per study folder, and a caption per ``folder/file``.
    """
    from wtcontrol.plotting import save_cached

    R = {k: r["result"] for k, r in runs.items()}
    files: dict[str, list[str]] = {}
    captions: dict[str, str] = {}

    def fig(study, name, series, signal, ylabel, title, scale=1.0):
        note = "  Dotted: the 49.9–50.1 Hz band." if signal == "f_Hz" else ""
        # only the plotted signal goes to the figure (and to its cache key)
        series = {lab: _Signal(r.t, signal, r[signal]) for lab, r in series.items()}
        p = save_cached(out / study / name, _traces_figure, series, signal, ylabel, title,
                        scale)
        files.setdefault(study, []).append(p.name)
        captions[f"{study}/{p.name}"] = title + "." + note

    lab = REG_LABEL
    for reg, fno in (("mppt", "6_3"), ("f-reg", "6_5"), ("p-reg", "6_6")):
        s = {f"{lab[reg]} {o}": R[key(reg, o)] for o in OFFSETS}
        fig("sec6_3", f"fig_{fno}_frequency_{reg}.png", s, "f_Hz", "frequency [Hz]",
            f"Frequency for deloading levels, {lab[reg]}, normal wind (Fig. {fno.replace('_', '.')})")
    s = {f"MPPT {o}": R[key("mppt", o)] for o in OFFSETS}
    fig("sec6_3", "fig_6_4_power_mppt.png", s, "P_wind", "wind power [MW]",
        "Generated power for deloading levels, MPPT, normal wind (Fig. 6.4)")
    for wind, fnos in (("normal", ("6_7", "6_8", "6_9")), ("extreme", ("6_10",))):
        s = {"MPPT 0°": R[key("mppt", "0°", wind)],
             **{f"{lab[r]} 3.3°": R[key(r, "3.3°", wind)] for r in ("f-reg", "p-reg", "c-reg")}}
        fig("sec6_4", f"fig_{fnos[0]}_frequency_{wind}.png", s, "f_Hz", "frequency [Hz]",
            f"Frequency, regulators at 3.3°, {wind} wind (Fig. {fnos[0].replace('_', '.')})")
        fig("sec6_4", f"fig_power_{wind}.png" if wind == "extreme" else "fig_6_8_power_normal.png",
            s, "P_wind", "wind power [MW]", f"Power, regulators at 3.3°, {wind} wind"
            + (" (Fig. 6.8)" if wind == "normal" else ""))
        fig("sec6_4", f"fig_pitch_{wind}.png" if wind == "extreme" else "fig_6_9_pitch_normal.png",
            s, "beta", "pitch [deg]", f"Pitch, regulators at 3.3°, {wind} wind"
            + (" (Fig. 6.9)" if wind == "normal" else ""))
    s = {"MPPT 0°": R[key("mppt", "0°", case="36%")],
         **{f"{lab[r]} 3.3°": R[key(r, "3.3°", case="36%")] for r in ("f-reg", "p-reg", "c-reg")}}
    fig("sec6_5", "fig_6_11_frequency_36pct.png", s, "f_Hz", "frequency [Hz]",
        "Frequency at 36 % wind share, 3.3°, normal wind (Fig. 6.11)")
    for off, fnos in (("0°", ("6_12", "6_13", "6_14")), ("3.3°", ("6_15",))):
        s = {f"P-reg {off}, regulated pitch": R[key("p-reg", off)],
             f"P-reg {off}, unregulated pitch": R[key("p-reg", off, pitch=False)]}
        tag = off.replace("°", "deg").replace(".", "_")
        fig("sec6_6", f"fig_{fnos[0]}_frequency_{tag}.png", s, "f_Hz", "frequency [Hz]",
            f"Frequency with/without regulated pitch, {off} (Fig. {fnos[0].replace('_', '.')})")
        if off == "0°":
            fig("sec6_6", "fig_6_13_power_0deg.png", s, "P_wind", "wind power [MW]",
                "Power with/without regulated pitch, 0° (Fig. 6.13)")
            fig("sec6_6", "fig_6_14_pitch_0deg.png", s, "beta", "pitch [deg]",
                "Pitch with/without regulated pitch, 0° (Fig. 6.14)")
    # Fig. 4.6: set point and power on the unregulated turbine
    panels = {}
    for wind in ("normal", "extreme"):
        r = R[key("p-reg", "0°", wind, tag="|setpoint")]
        panels[wind] = (r.t, r["P_g"], r["P_set"], r["v"], r.meta["base_MVA"])
    p = save_cached(out / "fig4_6" / "fig_4_6_set_point.png", _fig_4_6, panels)
    files.setdefault("fig4_6", []).append(p.name)
    captions[f"fig4_6/{p.name}"] = (
        "Fig. 4.6 — the variable power set point P_set tracking the generated power P_g of "
        "the unregulated turbine in normal and extreme wind (P_set computed, not fed back).")
    return files, captions


def main(quick: bool = False, out: str | Path = "results", workers: int | None = None,
         progress: bool = True, meanwhile: Callable[[], None] | None = None
         ) -> dict[str, Any]:
    """Run every Chapter 6 case, write the studies' summaries and figures, and evaluate the claims.

    Writes ``<out>/<study>/summary.json`` for ``sec6_3``, ``sec6_4``, ``sec6_5``, ``sec6_6``
    and ``fig4_6``, their figures and ``<out>/ch6_claims.json``.

    Parameters
    ----------
    quick : bool
        150-s runs instead of the thesis's 600 s.
    out : str or pathlib.Path
        The results folder.
    workers : int, optional
        Processes the cases run on (default: :func:`~wtcontrol.runs.scenario.run_many`'s).
    progress : bool
        Show a progress bar.
    meanwhile : callable, optional
        Called (without arguments) once the cases are queued on the workers, before the
        deloading calibration, which also runs while they do (it needs none of their
        results): the caller's own work for that time (``wtcontrol reproduce`` queues work
        of its later studies behind the cases).

    Returns
    -------
    dict
        :func:`evaluate`'s tables and claims (without ``metrics``), and ``quick``,
        ``duration_s``, ``files`` and ``captions``.
    """
    from wtcontrol.analysis.deload import calibrate_pitch_offset
    from wtcontrol.models.turbine import build_turbine
    from wtcontrol.models.wind import reference_series

    out = Path(out)
    duration = 150.0 if quick else 600.0
    cases = all_cases(duration)
    calib = {}

    def calibrate() -> None:  # while the cases run on the workers
        if meanwhile is not None:
            meanwhile()
        wind = reference_series("normal", duration=duration)
        asm = build_turbine()
        for tgt in (0.95, 0.80):
            c = calibrate_pitch_offset(asm, wind, tgt)
            calib[f"{tgt:.2f}"] = {"target": tgt, "beta0_deg": c.beta0_deg,
                                   "energy_share": c.energy_share, "runs": c.runs}

    results = run_many(list(cases.values()), workers=workers, traces=True, progress=progress,
                       cache=True, desc="Chapter 6 cases", meanwhile=calibrate)
    runs = dict(zip(cases, results, strict=True))
    ev = evaluate(runs, calib)
    files, captions = figures(runs, out)
    studies = {
        "sec6_3": {"title": "Sec. 6.3 deloading levels (Table 6.2, Figs. 6.3-6.6)",
                   "keys": [key(r, o) for r in ("mppt", "f-reg", "p-reg") for o in OFFSETS],
                   "table_6_2": ev["table_6_2"], "thesis_table_6_2": THESIS_TABLE_6_2,
                   "calibration": calib},
        "sec6_4": {"title": "Sec. 6.4 regulators at 3.3° (Table 6.3, Figs. 6.7-6.10)",
                   "keys": [key(r, o, w) for w in ("normal", "extreme")
                            for r, o in (("mppt", "0°"), ("f-reg", "3.3°"), ("p-reg", "3.3°"),
                                         ("c-reg", "3.3°"))],
                   "table_6_3": ev["table_6_3"], "thesis_table_6_3": THESIS_TABLE_6_3},
        "sec6_5": {"title": "Sec. 6.5 36 % wind share (Fig. 6.11)",
                   "keys": [key("mppt", "0°", case="36%")]
                   + [key(r, "3.3°", case="36%") for r in ("f-reg", "p-reg", "c-reg")]},
        "sec6_6": {"title": "Sec. 6.6 P-reg with and without regulated pitch (Figs. 6.12-6.15)",
                   "keys": [key("p-reg", o, pitch=p) for o in ("0°", "3.3°")
                            for p in (True, False)]},
        "fig4_6": {"title": "Fig. 4.6 variable power set point",
                   "keys": [key("p-reg", "0°", w, tag="|setpoint") for w in ("normal", "extreme")]},
    }
    for name, st in studies.items():
        summary = {
            "study": st["title"], "quick": quick, "duration_s": duration,
            "cases": {k: {"scenario": runs[k]["scenario"], "status": runs[k]["status"],
                          "events": runs[k]["events"], "metrics": runs[k]["metrics"]}
                      for k in st["keys"]},
            "figures": files.get(name, []),
            **{k: v for k, v in st.items() if k not in ("keys", "title")},
        }
        write_json_atomic(out / name / "summary.json", summary)
    # every claim row with its kind, values and rule (wtcontrol.studies.claims checks them)
    write_json_atomic(out / "ch6_claims.json", {"quick": quick, "claims": ev["claims"]})
    ev["quick"] = quick
    ev["duration_s"] = duration
    ev["files"] = files
    ev["captions"] = captions
    ev.pop("metrics")
    return ev


#: claim groups of the report: (heading, study folder whose figures support them, the
#: references (regular expressions) in a claim's text that put it in the group; the first
#: group whose reference appears first in the text wins)
CLAIM_GROUPS = (
    ("Sec. 6.3 — deloading levels", "sec6_3", (r"Secs?\. 6\.3", r"Table 6\.2")),
    ("Sec. 6.4 — the regulators at 3.3°", "sec6_4", (r"Secs?\. 6\.4", r"Table 6\.3",
                                                      r"Fig\. 6\.9")),
    ("Sec. 6.5 — 36 % wind share", "sec6_5", (r"Secs?\. 6\.5",)),
    ("Sec. 6.6 — P-reg with and without regulated pitch", "sec6_6", (r"Secs?\. 6\.6",)),
    ("Conclusions (Ch. 8), calibration and Fig. 4.6", "fig4_6", ()),
)


def _claim_group(text: str) -> int:
    """Index into :data:`CLAIM_GROUPS` of the section a claim cites first."""
    import re

    hits = [(m.start(), i) for i, (_, _, refs) in enumerate(CLAIM_GROUPS) for r in refs
            for m in [re.search(r, text)] if m]
    return min(hits)[1] if hits else len(CLAIM_GROUPS) - 1


def _figures_md(ev: dict[str, Any], study: str, prefix: str) -> list[str]:
    from wtcontrol.report import figure_md

    caps = ev.get("captions", {})
    return [figure_md(f"{prefix}{study}/{name}", caps.get(f"{study}/{name}", name))
            for name in ev.get("files", {}).get(study, [])]


def report_section(ev: dict[str, Any], prefix: str = "") -> str:
    """The Chapter 6 section of the reproduction report, as Markdown.

    The tables, the claims grouped by section, each group followed by the figures that
    support it.

    Parameters
    ----------
    ev : dict
        The result of :func:`main`.
    prefix : str
        Put before each study folder in the figure links (relative to the results folder).

    Returns
    -------
    str
        The section's Markdown.
    """
    lines = ["## Chapter 6: the island", ""]
    if ev.get("quick"):
        lines += [f"*Quick mode: {ev['duration_s']:.0f}-s runs; the thesis used 600 s.*", ""]
    lines += ["### Table 6.2 — energy yield, normal wind (ours / thesis)", "",
              "| control | 0° | 3.3° | 6.0° |", "|---|---|---|---|"]
    for reg, row in ev["table_6_2"].items():
        th = THESIS_TABLE_6_2[reg]
        lines.append(f"| {reg} | " + " | ".join(f"{row[o]:.1%} / {th[o]:.0%}" for o in OFFSETS)
                     + " |")
    lines += ["", "### Table 6.3 — energy yield at 3.3° (ours / thesis)", "",
              "| control | normal | extreme |", "|---|---|---|"]
    for reg, row in ev["table_6_3"].items():
        th = THESIS_TABLE_6_3[reg]
        lines.append(f"| {reg} | {row['normal']:.1%} / {th['normal']:.0%} | "
                     f"{row['extreme']:.1%} / {th['extreme']:.0%} |")
    cnt = claim_counts(ev["claims"])
    lines += ["", f"### Claims of Secs. 6.3–6.6 and Ch. 8 ({cnt['hold']} of {cnt['total']} "
              "validation claims hold in our model)", "",
              f"Besides these, {cnt['calibrated']} rows are *calibrated* (targets we fitted) and "
              f"{cnt['consistency']} *consistency* (true by construction); they are shown, "
              "marked in the kind column, and not counted.", ""]
    from wtcontrol.studies.judgement import rules_table

    lines += ["Each comparison counts only beyond a named threshold "
              "(`wtcontrol/studies/judgement.py`); peaks (max f − 50 Hz) and dips "
              "(50 Hz − min f) are judged apart where the thesis names them:", "",
              rules_table(), ""]
    groups: list[list[dict[str, Any]]] = [[] for _ in CLAIM_GROUPS]
    for c in ev["claims"]:
        groups[_claim_group(c["claim"])].append(c)
    for (heading, study, _), cs in zip(CLAIM_GROUPS, groups, strict=True):
        figs = _figures_md(ev, study, prefix)
        if not cs and not figs:
            continue
        lines += [f"#### {heading}", ""]
        if cs:
            lines += ["| claim | kind | thesis | ours | holds | rule |",
                      "|---|---|---|---|---|---|"]
            for c in cs:
                lines.append(f"| {c['claim']} | {c.get('kind', 'validation')} | "
                             f"{c['thesis']} | {c['ours']} | "
                             f"{'holds' if c['holds'] else '**does not hold**'} | "
                             f"{c['note']} |")
            lines.append("")
        lines += figs
    if ev["failures"]:
        lines += ["", "Model failures: " + ", ".join(f"{k}: {v}" for k, v in
                                                     ev["failures"].items())]
    return "\n".join(lines) + "\n"
