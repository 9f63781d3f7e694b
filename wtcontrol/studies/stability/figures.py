"""Linearised analysis of every regulator, the figures: Bode diagrams of the loops with their
margins (Figs. 3.3, 3.6, 4.1-4.8), root loci, how the modes move with wind speed and pitch
offset, linear against nonlinear steps, and the tuning's trade-off.

The figures are laid out by hand (inches and figure fractions, no constrained layout, no
tight bounding box) and titled at a fixed height (``y=1.0``: where matplotlib puts a title
anyway when nothing sits above the axes; left to itself it measures every tick label of
the axes to check): each of these measuring passes costs more than drawing the figure once.
The study's overview is in :mod:`wtcontrol.studies.stability`.
"""

from __future__ import annotations

import math

import numpy as np

from wtcontrol.analysis import linear as wl
from wtcontrol.core.names import REGULATORS
from wtcontrol.core.params import PitchParams, RegulatorParams, SetPointParams, SpeedParams

from .compute import TARGETS, operating_inputs

__all__ = [
    "GAIN_NAMES", "LOOP_COLOURS", "LOOP_STYLES", "BETA0_STYLE", "REG_COLOURS", "STEP_PLOT",
    "gain_label", "bode_figure", "locus_figure", "trend_figure", "step_figure",
    "tradeoff_figure",
]


def _plt():
    import matplotlib.pyplot as plt

    return plt


_SUPERSCRIPT = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076"
                             "\u2077\u2078\u2079")


def _decade_label(x: float, pos=None) -> str:
    """A log axis's major tick label as plain text, 10⁻³ (matplotlib's default is mathtext,
    whose parser is built in each process and run for each label)."""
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
    """Axis label of a controller gain: its meaning and its unit.

    Parameters
    ----------
    key : str
        The gain's parameter name (``"reg_k_fs"``); its unit is the one the ParamSet
        declares (RegulatorParams, SpeedParams, PitchParams, SetPointParams).

    Returns
    -------
    str
        ``"<meaning> [<unit>]"``: the meaning of :data:`GAIN_NAMES` (the key itself if it is
        not there), the unit ``-`` if no ParamSet declares the key.
    """
    from dataclasses import fields

    unit = "-"
    for cls in (RegulatorParams, SpeedParams, PitchParams, SetPointParams):
        for f in fields(cls):
            if f"{cls.prefix}_{f.name}" == key:
                unit = f.metadata.get("unit", "-")
    return f"{GAIN_NAMES.get(key, key)} [{unit}]"


def bode_figure(keep: dict, reg: str, points, title: str):
    """Bode diagram of every active loop of one regulator at each point (Figs. 3.3, 3.6, 4.1-4.8).

    Three rows per point: |L|, arg L and the sensitivities |S|, |T|; the margins marked: the
    gain margin at the phase crossover (on |L|), the phase margin at the gain crossover (on
    arg L).

    Parameters
    ----------
    keep : dict
        The PointAnalysis of each ``(regulator, v, beta0)``
        (:func:`wtcontrol.analysis.linear.analyse_point`); a point without one is left blank.
    reg : str
        The regulator's label.
    points : sequence of (float, float)
        The (v [m/s], beta0 [deg]) points, one column each.
    title : str
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure, laid out (``wt_tight = False``).
    """
    from matplotlib.lines import Line2D
    from matplotlib.ticker import LogLocator, NullLocator

    plt = _plt()
    # a fixed layout (inches), not matplotlib's constrained one: laying out 9 log axes
    # measures every tick label several times, most of the figure's cost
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
    # would be a large share of the figure's cost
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
    """Root locus over one gain: eig(A(k)) of the closed linear model, re-linearised at each gain.

    Parameters
    ----------
    asm : Assembly
        The island.
    key : str
        The parameter varied (a key of :data:`GAIN_NAMES`).
    point : tuple of float
        The operating point (v [m/s], beta0 [deg]).
    gains : array_like
        The gains, the eigenvalues coloured by them (a log scale if all are positive).
    chosen : float
        The chosen gain (the default), marked with ×.
    ref_gain : float, optional
        The previous default, marked with +.

    Returns
    -------
    fig : matplotlib.figure.Figure
        The locus with the damping target's lines (ζ = :data:`TARGETS` ``["zeta"]``).
    ev : numpy.ndarray
        The closed-loop eigenvalues, one row per gain
        (:func:`wtcontrol.analysis.linear.gain_locus`).
    """
    plt = _plt()
    opp = wl.operating_point(asm, operating_inputs(asm, point[0]), {"pitch_beta0": point[1]})
    ev = wl.gain_locus(opp, key, gains)
    mark = wl.gain_locus(opp, key, [chosen])[0]
    # a fixed layout (the constrained one measures the tick labels several times); the
    # colour bar takes its share of the axes' width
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
    """How the modes move with wind speed and pitch offset.

    Three panels against wind speed: the worst damping ratio, the pitch loop's phase margin
    and dP_aero/dbeta; colour = regulator, line style and marker = pitch offset; the legends
    below the panels.

    Parameters
    ----------
    rows : list of dict
        The grid's rows (:func:`~wtcontrol.studies.stability.compute.grid_row`).

    Returns
    -------
    matplotlib.figure.Figure
        The figure, laid out (``wt_tight = False``).
    """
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
    """Linear against nonlinear: deviations of rotor speed, pitch and frequency after a step.

    Parameters
    ----------
    asms : dict of str to Assembly
        The island of each regulator.
    cases : sequence of tuple
        ``(regulator, v [m/s], beta0 [deg], input, size)``: a step of ``size`` in the input
        ``"v"`` [m/s] or ``"P_load"`` [MW] (a load step takes the backward side of the pitch
        on its lower limit), one row of panels each.

    Returns
    -------
    matplotlib.figure.Figure
        The nonlinear and linearised responses over 60 s
        (:func:`wtcontrol.analysis.linear.step_compare`).
    """
    plt = _plt()
    height = 2.9 * len(cases) + 0.6
    fig, axes = plt.subplots(len(cases), 3, figsize=(12, height), squeeze=False)
    fig.subplots_adjust(left=0.075, right=0.99, bottom=0.75 / height, top=1 - 0.3 / height,
                        wspace=0.3, hspace=0.36)
    what = {"v": ("wind step", "m/s"), "P_load": ("load step", "MW")}
    for i, (reg, v, b0, inp, size) in enumerate(cases):
        asm = asms[reg]
        opp = wl.operating_point(asm, operating_inputs(asm, v), {"pitch_beta0": b0})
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
    """The trade-off of each swept gain: frequency std in the normal wind against worst damping.

    Parameters
    ----------
    tuning : dict
        The tuning study (:func:`~wtcontrol.studies.stability.compute.tuning_study`); its
        ``sweeps`` alone are drawn, one panel per (regulator, gain).

    Returns
    -------
    matplotlib.figure.Figure
        The figure, laid out (``wt_tight = False``); the chosen gain (multiplier 1) dotted.
    """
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
