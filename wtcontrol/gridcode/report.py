"""gridcode.md / gridcode.html, the figures, summary.json and the time series of a product
test and of a capacity table; and the section of ``wtcontrol reproduce``'s report.

Figures (each written atomically by :func:`wtcontrol.plotting.save_figure`):

* ``response.png`` -- the test's response against the baseline, normalised by the capacity,
  with the required levels (FCR-D: the 7.5-s mark after ramp 5 and 0.86, the Req. 1 band;
  FCR-N: the +-1 levels and their band; FFR: the deadline and the capacity; RfG: the droop
  law), beside the test frequency;
* ``nyquist.png`` -- F(j w) G(j w) from the simulated sine tests and from the linearised
  farm, the circle of radius 0.43 about -1 (and 0.43 x 0.95);
* ``F.png`` -- the gain and phase of F both ways at the tested periods;
* ``performance.png`` -- 0.95 |G/(1 + F G)| against |1/D(j w)|;
* ``capacity_<regulator>.png`` -- the capacity table as a map over wind and deloading.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from ..runtime.files import provenance_line, write_frame_atomic, write_json_atomic
from .editions import DOCUMENTS, FcrEdition, grid_models, product

__all__ = ["write_product", "write_table", "product_markdown", "table_section",
           "reproduce_section", "figures_for"]


def _plt():
    import matplotlib

    matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> str:
    from ..plotting import save_figure

    save_figure(fig, path)
    return path.name


# ------------------------------------------------------------------------------------------
# figures
# ------------------------------------------------------------------------------------------
def response_figure(q, ed: FcrEdition | None = None):
    """The time-domain response(s) of a qualification (see the module docstring)."""
    ed = ed or FcrEdition()
    plt = _plt()
    prod = product(q.product)
    main = next(iter(q.responses.values()))
    sig = main.signal
    if prod.family == "fcr" and prod.direction != 0:
        fig, axes = plt.subplots(3, 1, figsize=(9, 8.2),
                                 gridspec_kw={"height_ratios": [1.0, 1.6, 1.6]})
        ax0, ax1, ax2 = axes
        ax0.plot(sig.t, sig.f, color="k", lw=1, label="test frequency")
        ax0.plot(main.t, main.f_meas, color="0.5", lw=0.8, ls="--",
                 label="after F_FME (measured)")
        ax0.set_ylabel("f [Hz]")
        ax0.legend(fontsize=7, loc="lower right")
        ax0.set_title(f"{q.product}: ramp programme (FCR-TP 2025), {q.farm}", fontsize=9)
        for label, r in q.responses.items():
            c = r.capacity
            ax1.plot(r.t, prod.direction * r.dp / c, lw=1, label=f"{label} ({c:.3g} MW)")
        ax1.axhspan(ed.req1_lo, ed.req1_hi, color="tab:green", alpha=0.12,
                    label="Req. 1 band (-5 %/+20 %)")
        ax1.set_ylabel("dP / capacity [-]")
        ax1.set_xlim(0, sig.duration)
        ax1.legend(fontsize=7, ncol=2, loc="center right")
        t5 = sig.marks["ramp5_start"]
        for ax in (ax0, ax1):
            for k in range(1, 7):
                ax.axvline(sig.marks[f"ramp{k}_start"], color="0.85", lw=0.6, zorder=0)
        t6 = sig.windows["ramp5"][1]
        for label, r in q.responses.items():
            m = (r.t >= t5 - 5) & (r.t <= t6)
            ax2.plot(r.t[m] - t5, prod.direction * r.dp[m] / r.capacity, lw=1.2,
                     label=label)
        r0 = main
        y75 = prod.direction * (np.interp(t5 + ed.t_req, r0.t, r0.dp)
                                - np.interp(t5, r0.t, r0.dp)) / r0.capacity
        ax2.hlines(y75, ed.t_req, sig.windows["ramp5"][1] - t5, color="0.3", lw=0.9,
                   ls="--", label="dP(7.5 s): must not fall below it (main condition)")
        nf = [x for x in q.requirements if x.key == "no fall"]
        if nf:
            ax2.annotate(f"largest fall after 7.5 s: {100 * nf[0].value:.1f} % of the "
                         f"capacity (counted above {100 * nf[0].limit:g} %)",
                         (0.98, 0.55), xycoords="axes fraction", ha="right", fontsize=7,
                         color="0.25")
        ax2.axvline(ed.t_req, color="tab:red", lw=1, ls="--")
        ax2.axhline(ed.req2_share, color="tab:red", lw=1, ls=":")
        ax2.annotate(f"7.5 s: Req. 2 needs {ed.req2_share:g}", (ed.t_req, ed.req2_share),
                     xytext=(8, -14), textcoords="offset points", fontsize=7,
                     color="tab:red")
        ax2.axhline(1.0, color="0.5", lw=0.8)
        ax2.set_xlabel("time after the start of ramp 5 [s]")
        ax2.set_ylabel("dP / capacity [-]")
        ax2.legend(fontsize=7, loc="lower right")
        ax1.set_xlabel("time [s]")
        for ax in axes:
            ax.grid(alpha=0.3)
        fig.tight_layout()
        return fig
    if prod.family == "fcr":  # FCR-N steps
        fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(9, 5.8), sharex=True,
                                       gridspec_kw={"height_ratios": [1, 1.8]})
        ax0.plot(sig.t, sig.f, color="k", lw=1)
        ax0.set_ylabel("f [Hz]")
        ax0.set_title(f"fcr-n: step test (FCR-TP 2025), {q.farm}", fontsize=9)
        for label, r in q.responses.items():
            ax1.plot(r.t, r.dp / r.capacity, lw=1, label=f"{label} ({r.capacity:.3g} MW)")
        for lev in (1.0, -1.0):
            ax1.axhspan(lev * ed.req1_lo, lev * ed.req1_hi, color="tab:green", alpha=0.12)
        ax1.set_ylabel("dP / capacity [-]")
        ax1.set_xlabel("time [s]")
        ax1.legend(fontsize=7, loc="lower left")
        for ax in (ax0, ax1):
            ax.grid(alpha=0.3)
        fig.tight_layout()
        return fig
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(9, 5.8), sharex=True,
                                   gridspec_kw={"height_ratios": [1, 1.8]})
    ax0.plot(sig.t, sig.f, color="k", lw=1, label="test frequency")
    ax0.plot(main.t, main.f_meas, color="0.5", lw=0.8, ls="--", label="measured")
    ax0.set_ylabel("f [Hz]")
    ax0.legend(fontsize=7)
    ax1.plot(main.t, main.dp, lw=1.2, label="delivered dP")
    if prod.family == "ffr":
        ax0.set_title(f"FFR step test (chosen profile), {q.farm}", fontsize=9)
        ax1.plot(main.t, main.dp_req, lw=0.8, ls="--", color="0.4", label="requested")
        dl = sig.marks["deadline"]
        ax1.axvline(dl, color="tab:red", ls="--", lw=1)
        ax1.annotate(f"deadline {sig.meta['t_act']:g} s", (dl, 0), xytext=(4, 6),
                     textcoords="offset points", fontsize=7, color="tab:red")
        c = q.meta.get("deliverable_MW", q.capacity)
        ax1.axhline(c, color="tab:green", ls=":", lw=1,
                    label=f"FFR capacity delivered {c:.3g} MW")
        ax1.set_xlim(0, min(sig.duration, sig.marks["deadline"] + 40))
    else:
        ax0.set_title(f"{q.product}: steps and ramps (RfG, national parameters), {q.farm}",
                      fontsize=9)
        theo = q.capacity * prod.activation(main.f_test, None,
                                            _rfg_from(q.meta.get("rfg")))
        ax1.plot(main.t, theo, lw=0.9, ls="--", color="0.3", label="droop law")
    ax1.set_ylabel("dP [MW]")
    ax1.set_xlabel("time [s]")
    ax1.legend(fontsize=7)
    for ax in (ax0, ax1):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def _rfg_from(d):
    from .editions import RfgParams

    return RfgParams.from_mapping(d) if d else RfgParams()


def nyquist_figure(q, ed: FcrEdition | None = None):
    """F G both ways with the 0.43 circle about -1: the whole curve (left) and the region
    about -1 (right)."""
    ed = ed or FcrEdition()
    plt = _plt()
    prod = product(q.product)
    g = grid_models()[prod.stability]
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2))
    lin = q.linear
    w_f, F_f = lin["omega_full"], lin["F_full"]
    L_f = F_f * g(1j * w_f, ed)
    w, F = lin["omega"], lin["F"]
    L = F * g(1j * w, ed)
    Ls = pts = None
    if q.sine:
        Ls = lin["F_sim_dense"] * g(1j * w, ed)
        pts = np.array([p.F * g(1j * p.omega, ed) for p in q.sine])
    th = np.linspace(0, 2 * np.pi, 300)
    r = ed.stab_radius
    for k, ax in enumerate(axes):
        ax.plot(L_f.real, L_f.imag, color="tab:blue", lw=0.8, ls=":",
                label="linearised farm, 0.001-10 rad/s")
        ax.plot(L.real, L.imag, color="tab:blue", lw=1.6,
                label="linearised farm, tested periods")
        if Ls is not None:
            ax.plot(Ls.real, Ls.imag, color="tab:orange", lw=1.2, ls="--",
                    label="simulated sine tests (interpolated)")
            ax.plot(pts.real, pts.imag, "o", color="tab:orange", ms=5,
                    label="sine test points")
            for p, z in zip(q.sine, pts, strict=True):
                if k == 0 or (abs(z.real + 1) < 2.5 and abs(z.imag) < 2.5):
                    ax.annotate(f"{p.period:g} s", (z.real, z.imag), fontsize=6,
                                xytext=(4, 2), textcoords="offset points")
        ax.plot(-1 + r * np.cos(th), r * np.sin(th), color="tab:red", lw=1.3,
                label=f"circle r = {r:g} about -1 (Req. 8)")
        ax.plot(-1 + r * ed.stab_accept * np.cos(th), r * ed.stab_accept * np.sin(th),
                color="tab:red", lw=0.8, ls="--", label=f"r = {r:g} x {ed.stab_accept:g}")
        ax.plot([-1], [0], "+", color="tab:red", ms=10)
        ax.axhline(0, color="0.6", lw=0.6)
        ax.axvline(0, color="0.6", lw=0.6)
        ax.set_xlabel("Re F G")
        ax.set_ylabel("Im F G")
        ax.grid(alpha=0.3)
    tested = np.concatenate([L, Ls]) if Ls is not None else L
    x_hi = max(1.0, float(np.max(tested.real)) * 1.1)
    y_lo = min(-1.0, float(np.min(tested.imag)) * 1.15)
    y_hi = max(1.0, float(np.max(tested.imag)) * 1.15)
    axes[0].set_xlim(-2.5, x_hi)
    axes[0].set_ylim(y_lo, y_hi)
    axes[0].set_aspect("equal", adjustable="box")
    axes[0].set_title("the tested range", fontsize=9)
    axes[1].set_xlim(-2.5, 1.0)
    axes[1].set_ylim(-2.5, 1.0)
    axes[1].set_aspect("equal", adjustable="box")
    axes[1].set_title("about -1 (where Req. 8 is decided)", fontsize=9)
    axes[1].legend(fontsize=7, loc="lower right")
    d = [x for x in q.requirements if x.key == "Req. 8"]
    dist = f"; smallest distance {d[0].value:.3f}" if d else ""
    fig.suptitle(f"Req. 8: Nyquist of F·G ({prod.stability}, Table 7){dist}\n{q.farm}",
                 fontsize=10)
    fig.tight_layout()
    return fig


def _log_ticks(ax) -> None:
    from matplotlib.ticker import NullFormatter

    ax.xaxis.set_minor_formatter(NullFormatter())


def f_figure(q):
    """|F| and arg F at the tested periods, simulated and linear."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 5.2), sharex=True)
    w, F = q.linear["omega"], q.linear["F"]
    a1.semilogx(w, np.abs(F), color="tab:blue", label="linearised farm x F_FME")
    a2.semilogx(w, np.rad2deg(np.unwrap(np.angle(F))), color="tab:blue")
    if q.sine:
        ws = [p.omega for p in q.sine]
        a1.semilogx(ws, [p.gain for p in q.sine], "o", color="tab:orange",
                    label="simulated sine tests (eq. 7, 8)")
        a2.semilogx(ws, [p.phase_deg for p in q.sine], "o", color="tab:orange")
    a1.set_ylabel("|F| [-]")
    a2.set_ylabel("arg F [deg]")
    a2.set_xlabel("ω [rad/s]")
    a1.set_title(f"F(jω) two ways: {q.product}, {q.farm}", fontsize=9)
    a1.legend(fontsize=7)
    for a in (a1, a2):
        a.grid(alpha=0.3, which="both")
        _log_ticks(a)
    fig.tight_layout()
    return fig


def performance_figure(q, ed: FcrEdition | None = None):
    """0.95 |G/(1 + F G)| against |1/D|."""
    ed = ed or FcrEdition()
    plt = _plt()
    prod = product(q.product)
    g = grid_models()[prod.performance]
    w = q.linear["omega_perf"]
    s = 1j * w
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    one_over_d = np.abs(ed.t_d * s + 1.0)
    for F, label, st in ((q.linear["F_perf_lin"], "linearised farm", "-"),
                         (q.linear.get("F_perf_sim"), "simulated sine tests (held below "
                          "the longest period)", "--")):
        if F is None:
            continue
        G = g(s, ed)
        ax.loglog(w, ed.perf_margin * np.abs(G / (1 + F * G)), ls=st,
                  label=f"0.95 |G/(1+FG)|, {label}")
    ax.loglog(w, one_over_d, color="k", lw=1.2, label="|1/D(jω)|, D = 1/(70 s + 1)")
    ax.set_xlabel("ω [rad/s]")
    ax.set_ylabel("[-]")
    req = "required" if prod.performance_required else "shown; FCR-D's is Req. 2-3"
    ax.set_title(f"Req. 9 ({prod.performance}, Table 7; {req})\n{q.farm}", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    _log_ticks(ax)
    fig.tight_layout()
    return fig


def capacity_figure(df, name: str, regulator: str):
    """The capacity map over wind and deloading for one regulator, energy cost in the
    cells."""
    plt = _plt()
    sub = df[df["regulator"] == regulator]
    winds = sorted(sub["wind_m_s"].unique())
    betas = sorted(sub["beta0_deg"].unique())
    M = np.full((len(winds), len(betas)), np.nan)
    C = np.full_like(M, np.nan)
    for i, v in enumerate(winds):
        for j, b in enumerate(betas):
            r = sub[(sub["wind_m_s"] == v) & (sub["beta0_deg"] == b)]
            if len(r):
                M[i, j] = r.iloc[0][f"{name}_MW"]
                C[i, j] = r.iloc[0]["energy_cost"]
    fig, ax = plt.subplots(figsize=(7.6, 5.2))
    im = ax.imshow(M, origin="lower", aspect="auto", cmap="viridis",
                   extent=(-0.5, len(betas) - 0.5, -0.5, len(winds) - 0.5))
    for i in range(len(winds)):
        for j in range(len(betas)):
            if np.isfinite(M[i, j]):
                ax.text(j, i, f"{M[i, j]:.1f}\n{max(100 * C[i, j], 0.0):.0f}%",
                        ha="center", va="center", fontsize=7,
                        color="w" if M[i, j] < 0.6 * np.nanmax(M) else "k")
    ax.set_xticks(range(len(betas)), [f"{b:g}" for b in betas])
    ax.set_yticks(range(len(winds)), [f"{v:g}" for v in winds])
    ax.set_xlabel("deloading β0 [deg]")
    ax.set_ylabel("wind speed [m/s]")
    ax.set_title(f"largest {name} capacity [MW] (top) and energy cost (bottom), "
                 f"{regulator}", fontsize=9)
    fig.colorbar(im, ax=ax, label="capacity [MW]")
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------------------
# markdown
# ------------------------------------------------------------------------------------------
def _fmt(x, nd=4):
    return "n/a" if x is None or (isinstance(x, float) and not np.isfinite(x)) else \
        f"{x:.{nd}g}"


def figures_for(q) -> dict[str, str]:
    """The figure files of a qualification's report and their captions.

    Parameters
    ----------
    q : Qualification
        The qualification.

    Returns
    -------
    dict of str to str
        File name (``response.png`` and, for an FCR product with a linear F, ``nyquist.png``,
        ``F.png``, ``performance.png``) to caption.
    """
    prod = product(q.product)
    figs = {"response.png": _caption_response(q)} if q.responses else {}
    if prod.family == "fcr" and q.linear:
        figs["nyquist.png"] = (
            "Req. 8 — the Nyquist curve of F·G with Table 7's grid model: the simulated sine "
            "tests (points, interpolated between them) and the linearised farm (the tested "
            "periods solid, 0.001–10 rad/s dotted), with the circle of radius 0.43 about −1 "
            "that it must stay outside.")
        figs["F.png"] = ("F(jω) two ways — gain (eq. 7) and phase (eq. 8) of the simulated "
                         "sine tests against the linearised farm's frequency response times "
                         "F_FME.")
        figs["performance.png"] = (
            "Req. 9 — 0.95 |G/(1+FG)| against |1/D(jω)|: the curve must stay below the "
            "black line (FCR-N; shown for FCR-D, whose performance requirement is Req. 2-3).")
    return figs


def _caption_response(q) -> str:
    prod = product(q.product)
    if prod.family == "fcr" and prod.direction != 0:
        return ("The ramp programme — test frequency and its F_FME-filtered measurement "
                "(top); response against the baseline over capacity at each test condition "
                "with the Req. 1 band (middle); ramp 5 with the 7.5-s mark and the 0.86 Req. 2 "
                "must reach (bottom).")
    if prod.family == "fcr":
        return ("The FCR-N step test — the frequency (top) and the response over capacity "
                "with the Req. 1 bands about +-1 (bottom).")
    if prod.family == "ffr":
        return ("FFR — the frequency step below the activation frequency and the delivered "
                "power against the request, with the deadline and the deliverable capacity.")
    return "RfG — the test frequency and the response against the droop law."


def product_markdown(q, farm, ed: FcrEdition | None = None, figdir: str = "",
                     level: int = 1) -> str:
    """The Markdown report of one product test.

    Parameters
    ----------
    q : Qualification
        The qualification.
    farm : Farm
        The farm tested.
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).
    figdir : str
        The figures' folder relative to the report (a prefix of the links).
    level : int
        The heading level of its title.

    Returns
    -------
    str
        The report's Markdown.
    """
    ed = ed or FcrEdition()
    h = "#" * level
    prod = product(q.product)
    lines = [f"{h} {q.product}: does {q.farm} qualify?", ""]
    verdict = "**passes every requirement**" if q.passed else (
        f"**fails** {', '.join(sorted({r.key for r in q.failed}))}")
    hr = q.headroom
    lines += [f"{prod.description}.  Capacity tested: **{q.capacity:.4g} MW** — {verdict}.",
              ""]
    if q.meta.get("capacity_choice"):
        lines.append(f"- capacity: {q.meta['capacity_choice']}")
    if hr:
        lines += [f"- baseline {hr.get('baseline_MW', float('nan')):.4g} MW, available "
                  f"{hr.get('available_MW', float('nan')):.4g} MW, headroom "
                  f"{hr.get('min_MW', float('nan')):.4g} MW; energy cost of the deloading "
                  f"{100 * hr.get('energy_cost', float('nan')):.2f} % of the available "
                  "energy"]
        if "capacity_MW" in hr:
            lines.append(f"- the largest capacity the farm can hold (headroom, the "
                         f"regulator's reach, 70 MW): {hr['capacity_MW']:.4g} MW")
    if "k_red" in q.meta and np.isfinite(q.meta["k_red"]) and q.meta["k_red"] < 1:
        lines.append(f"- Req. 9's capacity reduction K_red = {q.meta['k_red']:.3f}: "
                     f"{q.meta.get('qualified_MW', 0):.4g} MW qualify")
    if q.meta.get("note"):
        lines.append(f"- {q.meta['note']}")
    for c in q.meta.get("conditions", []):
        if not c.get("run", True):
            lines.append(f"- {c['condition']}: not run ({c['why']})")
    lines += ["", f"{h}# Requirements", "", q.table(), ""]
    if q.meta.get("F_agreement"):
        lines += [f"{h}# F(s) two ways", "",
                  "The simulated sine tests (gain eq. 7, phase eq. 8 from the peak times) "
                  "beside the linearised farm (python-control's frequency response of the "
                  "linear model from the regulator's frequency to the delivered power, times "
                  "the adapter's and the product law's slopes and F_FME): largest relative "
                  f"difference |F_sim − F_lin| / |F_lin| = **{q.meta['F_max_rel_diff']:.3%}** "
                  f"(the package's stated tolerance where the farm is linear: "
                  f"{_tol():.0%}).", "",
                  "| period [s] | gain sim | gain lin | phase sim (eq. 8) [°] | phase sim "
                  "(fit) [°] | phase lin [°] | rel. diff |", "|---|---|---|---|---|---|---|"]
        for a in q.meta["F_agreement"]:
            lines.append(f"| {a['period_s']:g} | {a['gain_sim']:.4f} | {a['gain_lin']:.4f} | "
                         f"{a['phase_sim_deg']:.2f} | {a['phase_lsq_deg']:.2f} | "
                         f"{a['phase_lin_deg']:.2f} | {a['rel_diff']:.2%} |")
        info = q.linear
        lines += ["", f"Linearised at the sine test's centre ({info['centre_request_MW']:.4g} "
                  f"MW requested, regulator frequency {info['f_reg_pu']:.6f} pu, settled by "
                  f"a {900:g}-s run: largest |dx/dt| {info['residual']:.1e}); "
                  f"{info['states']} states, slowest eigenvalue real part "
                  f"{info['max_real_eig']:.3g} /s.", ""]
    for name, cap in figures_for(q).items():
        from ..report import figure_md

        lines.append(figure_md(f"{figdir}{name}" if figdir else name, cap))
    lines += [f"{h}# How the farm was tested", "",
              "The farm alone on a stiff bus: the turbine/farm model of the thesis (Ch. 3-5) "
              "with its regulator, the test frequency passed through "
              f"F_FME(s) = 1/({ed.t_fme:g} s + 1) (FCR-TR v1.1 §4.4) and the product's law "
              "into a requested power, which an adapter (chosen: a plant controller's "
              "mapping) turns into the regulator's frequency input through the inverse of "
              "the farm's own steady-state response, so that a held request is met in "
              "steady state and the dynamics are the regulator's.  Every response is the "
              "test run minus the baseline (the same farm, same wind, at 50 Hz); the "
              "headroom is the available power (undeloaded, β0 = −1°, the thesis's \"0°\") "
              "minus the baseline.", ""]
    return "\n".join(lines)


def _tol() -> float:
    from .qualify import F_AGREEMENT

    return F_AGREEMENT


def edition_markdown(ed: FcrEdition | None = None, level: int = 2) -> str:
    ed = ed or FcrEdition()
    h = "#" * level
    lines = [f"{h} The edition's numbers", "",
             "| name | value | unit | source |", "|---|---|---|---|"]
    for r in ed.rows():
        lines.append(f"| `{r['name']}` | {r['value']:g} | {r['unit']} | {r['source']} |")
    lines += ["", "| Table 7 | ΔP_X [MW] | Δf_X [Hz] | S_n [MW] | E_k [MWs] | H [s] | G(0) |",
              "|---|---|---|---|---|---|---|"]
    for k, g in grid_models().items():
        num, a, b = g.coefficients(ed)
        lines.append(f"| {k} | {g.dp_x_MW:g} | {g.df_x_Hz:g} | {g.s_n_MW:g} | "
                     f"{g.e_k_MWs:g} | {g.h_s:.3f} | {num / b:.3f} |")
    lines += ["", "Documents: " + "; ".join(f"*{k}*: {v}" for k, v in DOCUMENTS.items()),
              ""]
    return "\n".join(lines)


# ------------------------------------------------------------------------------------------
# writers
# ------------------------------------------------------------------------------------------
def write_product(q, farm, out: str | Path, ed: FcrEdition | None = None,
                  fmt: str = "csv") -> dict[str, Any]:
    """Write the report, summary, figures and time series of one product test.

    Writes ``gridcode.md``, ``gridcode.html``, ``summary.json``, the figures and one
    time-series file per test run (``timeseries_<run>.csv`` or ``.parquet``) into ``out``.

    Parameters
    ----------
    q : Qualification
        The qualification.
    farm : Farm
        The farm tested.
    out : str or pathlib.Path
        The folder (made if missing).
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).
    fmt : str
        The time series' format, ``"csv"`` or ``"parquet"``.

    Returns
    -------
    dict
        What ``summary.json`` holds: :meth:`Qualification.summary`, ``edition``,
        ``timeseries`` (run to file name) and ``figures``.
    """
    from ..report import write_report

    ed = ed or FcrEdition()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    prod = product(q.product)
    figs = {"response.png": response_figure(q, ed)} if q.responses else {}
    if prod.family == "fcr" and q.linear:
        figs["nyquist.png"] = nyquist_figure(q, ed)
        figs["F.png"] = f_figure(q)
        figs["performance.png"] = performance_figure(q, ed)
    for name, fig in figs.items():
        _save(fig, out / name)
    series = {}
    ext = "parquet" if fmt == "parquet" else "csv"
    for label, r in {**q.responses,
                     **{f"sine {p:g} s": r for p, r in q.sine_responses.items()}}.items():
        fn = "timeseries_" + "".join(ch if ch.isalnum() else "_" for ch in label).strip("_")
        fn = f"{fn}.{ext}"
        write_frame_atomic(out / fn, r.to_frame())
        series[label] = fn
    md = ("# wtcontrol grid-code test\n\n" + f"{provenance_line()}\n\n"
          + product_markdown(q, farm, ed, level=2) + "\n" + edition_markdown(ed))
    write_report(out, md, stem="gridcode", title=f"wtcontrol gridcode: {q.product}")
    summary = {**q.summary(), "edition": ed.as_dict(), "timeseries": series,
               "figures": list(figs)}
    write_json_atomic(out / "summary.json", summary)
    return summary


def table_section(df, products=("fcr-d-up",), level: int = 2, figdir: str = "") -> str:
    """The capacity tables as Markdown, with their figures (``capacity_<product>_<reg>.png``).

    Parameters
    ----------
    df : pandas.DataFrame
        A table of :func:`~wtcontrol.gridcode.capacity.capacity_table`.
    products : sequence of str
        The products shown.
    level : int
        The heading level.
    figdir : str
        The figures' folder relative to the report (a prefix of the links).

    Returns
    -------
    str
        The section's Markdown.
    """
    from ..report import figure_md
    from .capacity import table_markdown

    h = "#" * level
    lines = [f"{h} Capacity over wind and deloading", "",
             "The largest capacity [MW] that passes every requirement (main test condition, "
             "Req. 8 on the linearised farm) in constant wind, with the binding requirement "
             "(h = the headroom or the farm's reach itself passes; R1-R10 = Req. 1-10; nf = "
             "no fall after 7.5 s) and the energy cost of the deloading (1 − baseline / "
             "available power).", ""]
    for name in products:
        for reg in df["regulator"].unique():
            lines += [f"**{name}, {reg}**", "", table_markdown(df, name, reg)]
            fig = f"capacity_{name}_{reg}.png".replace(":", "_")
            lines.append(figure_md(f"{figdir}{fig}", f"The {name} capacity map for {reg}: "
                                   "capacity [MW] and energy cost in each cell."))
    return "\n".join(lines)


def write_table(df, out: str | Path, products=("fcr-d-up",), title: str = "") -> Path:
    """Write a capacity table's report, CSV file and maps into a folder.

    Writes ``capacity.md``, ``capacity.html``, ``capacity.csv`` and one map per product and
    regulator.

    Parameters
    ----------
    df : pandas.DataFrame
        A table of :func:`~wtcontrol.gridcode.capacity.capacity_table`.
    out : str or pathlib.Path
        The folder (made if missing).
    products : sequence of str
        The products shown.
    title : str
        The report's title (default "wtcontrol grid-code capacity table").

    Returns
    -------
    pathlib.Path
        The path of ``capacity.md``.
    """
    from ..report import write_report

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for name in products:
        for reg in df["regulator"].unique():
            fig = f"capacity_{name}_{reg}.png".replace(":", "_")
            _save(capacity_figure(df, name, reg), out / fig)
    write_frame_atomic(out / "capacity.csv", df)
    md = (f"# {title or 'wtcontrol grid-code capacity table'}\n\n{provenance_line()}\n\n"
          + table_section(df, products) + "\n" + binding_text(df, products))
    write_report(out, md, stem="capacity", title="wtcontrol gridcode: capacity")
    return out / "capacity.md"


def binding_text(df, products=("fcr-d-up",)) -> str:
    """What binds first as the deloading shrinks, per regulator and wind (prose)."""
    from .capacity import binding_summary

    lines = ["", "**What binds as the deloading shrinks** (from the largest offset down):",
             ""]
    for name in products:
        for reg in df["regulator"].unique():
            bs = binding_summary(df, name, reg)
            parts = []
            for v, seq in bs.items():
                chain = []
                for b, k, c in seq:
                    if not chain or chain[-1][0] != k:
                        chain.append((k, b, c))
                parts.append(f"{v:g} m/s: " + " → ".join(
                    f"{k} (from {b:g}°)" for k, b, _ in chain))
            lines.append(f"- {name}, {reg}: " + "; ".join(parts))
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------------
# reproduce
# ------------------------------------------------------------------------------------------
#: the thesis's farm tested in ``wtcontrol reproduce``: FCR-D up with f-reg at 3.3 deg in
#: 12 m/s (the thesis's 3.3-deg deloading, Sec. 6.3, at its rated wind), and a coarse
#: capacity table
REPRODUCE_CASE = {"product": "fcr-d-up", "regulator": "f-reg", "beta0": 3.3, "wind": 12.0}
REPRODUCE_WINDS = (8.0, 10.0, 12.0)
REPRODUCE_DELOADS = (0.0, 3.3, 6.0)


def reproduce_section(out: str | Path, quick: bool = False,
                      workers: int | None = None) -> tuple[str, list[str]]:
    """The grid-code section of ``wtcontrol reproduce``'s report, and its files.

    The FCR-D up test of the thesis's farm with f-reg at 3.3 deg and 12 m/s (all four test
    conditions and the ten sine periods), and a coarse FCR-D up capacity table for f-reg
    (8-12 m/s x 0/3.3/6 deg; ``wtcontrol gridcode --table`` gives the full one for f-reg and
    c-reg).  Its files go into ``<out>/gridcode/`` (time series as Parquet).

    Parameters
    ----------
    out : str or pathlib.Path
        The report's folder.
    quick : bool
        The main test condition only, four sine periods, a 2 x 2 table.
    workers : int, optional
        Processes the table's cells run on (default 1: this process).

    Returns
    -------
    tuple of str and list of str
        The Markdown (figure links relative to ``out``) and the figure paths.
    """
    from .capacity import capacity_table, choose_capacity
    from .farm import Farm
    from .qualify import qualify

    out = Path(out)
    sub = out / "gridcode"
    c = REPRODUCE_CASE
    farm = Farm(None, c["regulator"], c["beta0"], c["wind"])
    kw: dict[str, Any] = {"periods": (10.0, 25.0, 60.0, 150.0), "conditions": "main"} \
        if quick else {}
    capacity, how = choose_capacity(farm, c["product"])
    q = qualify(farm, c["product"], capacity, **kw)
    q.meta["capacity_choice"] = how
    write_product(q, farm, sub, fmt="parquet")
    winds = REPRODUCE_WINDS[1:] if quick else REPRODUCE_WINDS
    deloads = REPRODUCE_DELOADS[1:] if quick else REPRODUCE_DELOADS
    df = capacity_table(regulators=("f-reg",), winds=winds, deloads=deloads,
                        workers=workers or 1, progress=False)
    write_table(df, sub, title="FCR-D up capacity of the thesis's farm (coarse)")
    md = ["## Grid-code prequalification (FCR-D up, the thesis's farm)", "",
          "Does the thesis's 60 MW farm qualify for the Nordic FCR-D up product with f-reg "
          "at the 3.3° deloading in 12 m/s?  The test programme of FCR-TP 2025 and the "
          "requirements of FCR-TR v1.1 run on the farm alone on a stiff bus "
          "(`wtcontrol gridcode`; every number's source in `gridcode/gridcode.md`).  "
          f"Capacity tested: {how}.", "",
          product_markdown(q, farm, figdir="gridcode/", level=3), "",
          table_section(df, level=3, figdir="gridcode/"), binding_text(df)]
    figs = [f"gridcode/{n}" for n in figures_for(q)] + ["gridcode/capacity_fcr-d-up_f-reg.png"]
    return "\n".join(md), figs
