"""Figures from results.  Every function takes data and returns a matplotlib Figure; saving
is the caller's (see :func:`save_figure`, which writes atomically)."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = [
    "speed_curve_figure",
    "cp_surface_figure",
    "demo_figure",
    "traces_figure",
    "save_figure",
]


def save_figure(fig, path: str | Path, dpi: int = 110) -> Path:
    """Save a figure atomically (a temporary file, then a rename) and close it.

    The bounding box is made tight unless the figure says it is laid out already
    (``fig.wt_tight = False``: one drawing pass instead of two).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or pathlib.Path
        The image file; its folder is made if missing.
    dpi : int
        The resolution [dots per inch].

    Returns
    -------
    pathlib.Path
        The file written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    tight = getattr(fig, "wt_tight", True)
    fig.savefig(tmp, dpi=dpi, bbox_inches="tight" if tight else None)
    plt.close(fig)
    os.replace(tmp, path)
    return path


def speed_curve_figure(p_g, omega_ref, title: str, knee: float | None = None):
    """The speed reference against the generated power, as in Figs. 3.5 and 5.1.

    Parameters
    ----------
    p_g : array_like
        Generated power [pu].
    omega_ref : array_like
        Speed reference [pu].
    title : str
        The title.
    knee : float, optional
        The power [pu] from which the reference is 1.0 pu, marked.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    ax.plot(p_g, omega_ref, lw=2)
    if knee is not None:
        ax.axvline(knee, color="0.6", ls="--", lw=1)
        ax.annotate(f"1.0 pu from P_g = {knee:.3f} pu", (knee, 1.0), xytext=(10, -30),
                    textcoords="offset points", arrowprops={"arrowstyle": "->"})
    ax.set_xlabel("generated power P_g [pu]")
    ax.set_ylabel("speed reference ω_ref [pu]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.set_xlim(0, 1)
    return fig


def cp_surface_figure(surface, betas=(0, 2, 3.3, 4, 6, 8, 10, 15), lam=None):
    """Power-coefficient curves c_p(lambda) at fixed pitch angles, as in Fig. 6.2.

    Parameters
    ----------
    surface : callable
        The c_p surface, ``surface(lam, beta)`` (:func:`~wtcontrol.models.aero.analytic_surface`).
    betas : sequence of float
        The pitch angles of the curves [deg].
    lam : array_like, optional
        The tip-speed ratios [-] (default 1-16).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    lam = np.linspace(1.0, 16.0, 300) if lam is None else lam
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for b in betas:
        ax.plot(lam, surface(lam, b), label=f"β = {b:g}°")
    ax.set_xlabel("tip-speed ratio λ [-]")
    ax.set_ylabel("power coefficient c_p [-]")
    ax.set_ylim(0, 0.55)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(f"c_p(λ, β): {surface.name}")
    return fig


def demo_figure(res, wind_t, wind_v, title: str = "Sec. 5.2 demonstration (cf. Fig. 5.2)"):
    """The Sec. 5.2 demonstration as in Fig. 5.2: wind, c_p and pitch; speed, reference and power.

    Parameters
    ----------
    res : Result
        The run (signals ``beta``, ``c_p``, ``omega``, ``omega_ref``, ``P_g``).
    wind_t : array_like
        The wind's times [s].
    wind_v : array_like
        The wind speed [m/s].
    title : str
        The title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure, two panels.
    """
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    ax = axes[0]
    ax.plot(wind_t, wind_v, color="tab:blue", label="wind speed [m/s]")
    ax.plot(res.t, res["beta"], color="tab:red", label="pitch β [deg]")
    ax.set_ylabel("m/s, deg")
    ax2 = ax.twinx()
    ax2.plot(res.t, res["c_p"], color="tab:green", label="c_p [-]")
    ax2.set_ylabel("c_p [-]")
    ax2.set_ylim(0, 0.6)
    lines = ax.get_lines() + ax2.get_lines()
    ax.legend(lines, [ln.get_label() for ln in lines], loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title(title)
    ax = axes[1]
    ax.plot(res.t, res["omega"], label="rotor speed ω [pu]")
    ax.plot(res.t, res["omega_ref"], ls="--", label="reference ω_ref [pu]")
    ax.plot(res.t, res["P_g"], label="power P_g [pu]")
    for ev in res.events:
        ax.axvline(ev["t"], color="k", lw=0.8, ls=":")
        ax.annotate(ev["kind"], (ev["t"], 0.1), rotation=90, fontsize=8, ha="right")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("pu")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_xlim(wind_t[0], wind_t[-1])
    return fig


def traces_figure(results: dict, signal: str, ylabel: str, title: str = "",
                  scale: float = 1.0, reference: dict | None = None):
    """One signal from several labelled results, for instance the frequency under each regulator.

    Parameters
    ----------
    results : dict
        Label to :class:`~wtcontrol.simulation.Result`.
    signal : str
        The signal plotted.
    ylabel : str
        The axis label, with the unit.
    title : str
        The title.
    scale : float
        A factor on the signal (a unit change).
    reference : dict, optional
        Label to (level, line style) of horizontal reference lines.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for label, res in results.items():
        ax.plot(res.t, res[signal] * scale, lw=1.1, label=label)
    for label, (y, style) in (reference or {}).items():
        ax.axhline(y, ls=style, color="0.5", lw=0.8)
        ax.annotate(label, (0, y), fontsize=7, color="0.4")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=3)
    return fig
