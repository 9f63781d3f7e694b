"""Chapter 7 black start, the figures (Figs. 7.2-7.7 and the least offset's).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from wtcontrol.models.blackstart import (
    RAMP,
    RAMP_FRACTION,
    T_TRIP,
)
from wtcontrol.models.plants.motor import MotorParams, slip_for_torque, torque_speed_curve
from wtcontrol.simulation.run import Result

from .compute import BAND_SURVIVAL, BAND_TIGHT

__all__ = [
    "fig_compare",
    "fig_grid",
    "fig_least_offset",
    "fig_motor",
    "fig_powers",
    "fig_torque_speed",
]

# ------------------------------------------------------------------------------------------
# Figures
# ------------------------------------------------------------------------------------------
def _tidy(ax, min_span: float) -> None:
    """No offset notation, and at least ``min_span`` of y range (flat traces stay flat)."""
    ax.ticklabel_format(axis="y", useOffset=False)
    lo, hi = ax.get_ylim()
    if hi - lo < min_span:
        c = 0.5 * (lo + hi)
        ax.set_ylim(c - 0.5 * min_span, c + 0.5 * min_span)


def _mark_events(ax, res: Result) -> list:
    """The SG trip, the load-torque ramp and a failure, each a labelled line, drawn only
    inside the run; the time axis ends where the run ends.  Returns the lines (legend)."""
    from matplotlib.lines import Line2D

    t0, t1 = float(res.t[0]), float(res.t[-1])
    handles = []
    if t0 <= T_TRIP <= t1:
        ax.axvline(T_TRIP, color="0.45", lw=0.9, ls="--")
        handles.append(Line2D([], [], color="0.45", lw=0.9, ls="--",
                              label=f"SG trip ({T_TRIP:g} s)"))
    ramp = [tt for tt in RAMP if t0 <= tt <= t1]
    for tt in ramp:
        ax.axvline(tt, color="tab:purple", lw=0.9, ls=":")
    if ramp:
        handles.append(Line2D([], [], color="tab:purple", lw=0.9, ls=":",
                              label=f"load torque ramp −{RAMP_FRACTION:.0%} "
                                    f"({RAMP[0]:g}–{RAMP[1]:g} s)"))
    if not res.ok and res.events:
        te = res.events[-1]["t"]
        ax.axvline(te, color="tab:red", lw=0.9)
        handles.append(Line2D([], [], color="tab:red", lw=0.9,
                              label=f"{res.status} at {te:.1f} s"))
    ax.set_xlim(t0, t1)
    return handles


def _event_legend(fig, handles) -> None:
    if handles:
        fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8,
                   frameon=False)


def fig_grid(res: Result, title: str) -> Figure:
    """Figs. 7.3, 7.6, 7.7: grid frequency, wind-turbine power and pitch angle.

    Parameters
    ----------
    res : Result
        A black-start run (:func:`run_case`).
    title : str
        The panel's title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (saved by :func:`~wtcontrol.studies.ch7_black_start.main`).
    """
    fig = Figure(figsize=(7, 7.4), layout="constrained")
    ax = fig.subplots(3, 1, sharex=True)
    ax[0].plot(res.t, res["f_Hz"])
    ax[0].set_ylabel("grid frequency f [Hz]")
    ax[1].plot(res.t, res["P_wind"])
    ax[1].set_ylabel("turbine power P_wind [MW]")
    ax[2].plot(res.t, res["beta"])
    ax[2].set_ylabel("pitch angle β [deg]")
    ax[2].set_xlabel("time [s]")
    handles = []
    for a, span in zip(ax, (0.2, 0.1, 1.0), strict=True):
        handles = _mark_events(a, res)
        _tidy(a, span)
        a.grid(alpha=0.3)
    _event_legend(fig, handles)
    note = "" if res.ok else f" -- {res.status} at {res.events[-1]['t']:.1f} s"
    fig.suptitle(title + note)
    return fig


def fig_motor(res: Result, title: str) -> Figure:
    """Fig. 7.4: induction-machine power (absorbed, plotted negative), speed and torque.

    Parameters
    ----------
    res : Result
        A black-start run (:func:`run_case`).
    title : str
        The panel's title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (saved by :func:`~wtcontrol.studies.ch7_black_start.main`).
    """
    fig = Figure(figsize=(7, 7.6), layout="constrained")
    ax = fig.subplots(3, 1, sharex=True)
    ax[0].plot(res.t, -res["P_motor"])
    ax[0].set_ylabel("motor power [MW]\n(absorbed < 0)")
    ax[1].plot(res.t, res["omega_m"], color="C0", label="motor speed ω_m")
    ax[1].plot(res.t, res["f"], color="C1", ls="--", label="grid frequency f", lw=0.9)
    ax[1].set_ylabel("speed, frequency [pu]")
    ax[1].legend(loc="lower left", fontsize=8, ncol=2, framealpha=0.9)
    ax[2].plot(res.t, res["T_motor"], color="C0", label="electrical torque T_e")
    ax[2].plot(res.t, res["T_load"], color="C2", ls="--", label="load torque T_load", lw=0.9)
    ax[2].set_ylabel("torque [pu]")
    ax[2].legend(loc="lower left", fontsize=8, ncol=2, framealpha=0.9)
    ax[2].set_xlabel("time [s]")
    handles = []
    for a, span in zip(ax, (0.1, 0.01, 0.02), strict=True):
        handles = _mark_events(a, res)
        _tidy(a, span)
        a.grid(alpha=0.3)
    for a in ax[1:]:  # room below the traces for the legend
        lo, hi = a.get_ylim()
        a.set_ylim(lo - 0.35 * (hi - lo), hi)
    _event_legend(fig, handles)
    fig.suptitle(title + " (|V| held at 1 pu: voltage not modelled)")
    return fig


def fig_powers(res: Result, title: str) -> Figure:
    """Fig. 7.5: active power of the SG and of the wind turbine (reactive not modelled).

    Parameters
    ----------
    res : Result
        A black-start run (:func:`run_case`).
    title : str
        The panel's title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (saved by :func:`~wtcontrol.studies.ch7_black_start.main`).
    """
    fig = Figure(figsize=(7, 4.4), layout="constrained")
    ax = fig.subplots()
    ax.plot(res.t, res["P_sg"], color="C0", label="synchronous generator P_sg")
    ax.plot(res.t, res["P_wind"], color="C1", ls="--", label="wind turbine P_wind")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("active power [MW]")
    handles = _mark_events(ax, res)
    _tidy(ax, 0.1)
    ax.grid(alpha=0.3)
    h, _ = ax.get_legend_handles_labels()
    _event_legend(fig, h + handles)
    fig.suptitle(title)
    return fig


def fig_compare(results: dict[str, Result]) -> Figure:
    """Frequency of 7.2.1 against 7.2.2 (cf. Figs. 7.3 and 7.6).

    Parameters
    ----------
    results : dict of str to Result
        The runs by case key (``"7.2.1"``, ``"7.2.2"``).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (saved by :func:`~wtcontrol.studies.ch7_black_start.main`).
    """
    fig = Figure(figsize=(7, 4.4), layout="constrained")
    ax = fig.subplots()
    for (key, label), ls in zip((("7.2.1", "MPPT (7.2.1)"), ("7.2.2", "f-reg (7.2.2)")),
                                ("-", "--"), strict=True):
        ax.plot(results[key].t, results[key]["f_Hz"], ls=ls, label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("grid frequency f [Hz]")
    handles = _mark_events(ax, results["7.2.1"])
    ax.set_xlim(0.0, max(float(r.t[-1]) for k, r in results.items() if k in ("7.2.1", "7.2.2")))
    ax.grid(alpha=0.3)
    h, _ = ax.get_legend_handles_labels()
    _event_legend(fig, h + handles)
    return fig


#: markers of the operating points in Fig. 7.2 (distinct, so coinciding points stay visible)
_OP_MARKERS = (("o", 9, "none"), ("s", 6, None), ("^", 7, None), ("D", 5, None))


def fig_torque_speed(mp: MotorParams, ops: list[tuple[str, float]]) -> Figure:
    """Fig. 7.2: torque-speed curve of the motor, and a zoom on the operating points.

    The operating points lie within a few per cent of synchronous speed.

    Parameters
    ----------
    mp : MotorParams
        The motor.
    ops : list of tuple
        ``(label, load torque [pu])`` of each operating point marked.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (saved by :func:`~wtcontrol.studies.ch7_black_start.main`).
    """
    c = torque_speed_curve(mp)
    fig = Figure(figsize=(10, 4.4), layout="constrained")
    ax, az = fig.subplots(1, 2, width_ratios=(1.5, 1))
    pts = []
    for label, t_load in ops:
        s = slip_for_torque(t_load, 1.0, mp.circuit, mp.load_exp)
        pts.append((label, 1 - s, t_load))
    for a in (ax, az):
        a.plot(c["omega_m"], c["T_e"], color="0.2", label="electrical torque T_e "
               "(f = 1 pu, |V| = 1 pu)")
        for (label, w_m, t_load), (mk, ms, fc), col in zip(pts, _OP_MARKERS,
                                                           ("C0", "C1", "C2", "C3"),
                                                           strict=False):
            a.plot([w_m], [t_load], mk, ms=ms, color=col, mfc=fc or col, mew=1.5, ls="",
                   label=f"{label}: T_load = {t_load:.3f} pu at ω_m = {w_m:.4f} pu")
        a.set_xlabel("motor speed ω_m [pu]")
        a.set_ylabel("torque [pu]")
        a.grid(alpha=0.3)
    w_all = [p[1] for p in pts]
    w_lo, w_hi = min(w_all) - 0.002, max(w_all) + 0.002
    t_all = [p[2] for p in pts]
    az.set_xlim(w_lo, w_hi)
    az.set_ylim(min(t_all) - 0.15, max(t_all) + 0.15)
    az.set_title("operating points (zoom)", fontsize=9)
    ax.set_title("torque-speed curve", fontsize=9)
    ax.axvspan(w_lo, w_hi, color="0.85", lw=0)
    h, lab = ax.get_legend_handles_labels()
    fig.legend(h, lab, loc="outside lower center", ncol=2, fontsize=8, frameon=False)
    return fig


def fig_least_offset(offsets: dict[str, Any]) -> Figure:
    """Post-trip frequency extremes against the pitch offset (the least-offset search).

    Parameters
    ----------
    offsets : dict
        ``{"tight": ..., "survival": ...}``, results of :func:`least_pitch_offset`.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (saved by :func:`~wtcontrol.studies.ch7_black_start.main`).
    """
    rows = [r for r in offsets["tight"]["evaluations"] if r.get("f_min_Hz") is not None]
    b = np.array([r["beta0_deg"] for r in rows])
    fig = Figure(figsize=(7, 4), layout="constrained")
    ax = fig.subplots()
    ax.plot(b, [r["f_min_Hz"] for r in rows], "v-", label="min f after the trip")
    ax.plot(b, [r["f_max_Hz"] for r in rows], "^-", label="max f after the trip")
    for band, ls in ((BAND_TIGHT, "--"), (BAND_SURVIVAL, ":")):
        for y in band:
            ax.axhline(y, color="0.5", ls=ls, lw=0.8)
    for key in ("tight", "survival"):
        if offsets[key]["found"]:
            ax.axvline(offsets[key]["beta0_deg"], color="tab:green", lw=0.8)
    ax.set_xlabel("pitch offset β0 [deg]")
    ax.set_ylabel("grid frequency after the trip [Hz]")
    ax.set_ylim(38, 64)
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    return fig
