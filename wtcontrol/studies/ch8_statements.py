"""Four statements of Ch. 8 that no Chapter 6 run judges, each as a study and a judged claim.

* **The wrong-way push of P-reg** -- "It may, for example, happen that the frequency falls
  below 50 Hz and that the power set point remains below the actual generation level for a
  certain time. In such a case, the power feedback regulation will drive the turbine
  production in a direction contrary to what is desired" (Ch. 8).  P-reg at 0° and 3.3° in
  the normal and the extreme reference series: the events where f < 50 Hz and P_g > P_set
  (then P-reg's terms -K_ps (P_g - P_set) on the power order and +K_pp (P_g - P_set) on the
  pitch lower the power), counted and sized (:func:`wrong_way_events`).
* **Load steps** -- P-reg "does not sense frequency variations arising from load changes"
  (Sec. 4.3); "it becomes more dependent on other generating units ... to make the generation
  follow the load changes" (Ch. 8).  The 22 % island at a constant 8.5 m/s (the normal
  series' mean), every regulator at 3.3°, load steps of +5, +10, -5, -10 MW.
* **f-reg without its pitch input** -- "the same conclusion is likely to hold for the
  frequency based method as well" (Ch. 8, of Sec. 6.6's P-reg result): f-reg at 0° and 3.3°,
  normal wind, with the regulated pitch controller and without (``reg_pitch_on = 0``).
* **The pitch system's share** -- "the main component in a successful turbine control is to
  utilize the pitch control system" (Ch. 8): for f-reg, P-reg and c-reg at 3.3° and 0°, the
  reduction of the frequency std against MPPT at the same offset with the pitch input on,
  and the part of it lost when the pitch input is off.

Every claim is judged by the rules of :mod:`wtcontrol.studies.judgement`.  Writes
``<out>/ch8/summary.json`` and three figures.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from wtcontrol.core.names import REGULATOR_LABELS, REGULATORS
from wtcontrol.runtime.files import write_json_atomic
from wtcontrol.studies import judgement as J

#: the constant wind of the load-step study [m/s]: the normal reference series' mean
LOAD_STEP_WIND_MS = 8.5
#: the load steps [MW] (the 22 % island's load is 203 MW, Sec. 6.1)
LOAD_STEPS_MW = (5.0, 10.0, -5.0, -10.0)
#: when the load steps [s] and how long a load-step run lasts [s]: the hydro governors
#: (T_w 2.2 s, Kundur's PI) settle within about a minute
T_STEP_S, LOAD_STEP_RUN_S = 30.0, 150.0
REGS = REGULATORS
LAB = REGULATOR_LABELS
OFFSETS = {"0°": -1.0, "3.3°": 3.3}
FIGS = {"wrong_way": "ch8_wrong_way.png", "load_steps": "ch8_load_steps.png",
        "pitch_share": "ch8_pitch_share.png"}


def _step_name(dp: float) -> str:
    return f"{'u' if dp > 0 else 'd'}{abs(dp):g}"


def key(study: str, reg: str, off: str = "3.3°", wind: str = "normal", pitch: bool = True,
        step: float = 0.0) -> str:
    """The key of one run of the four studies.

    Parameters
    ----------
    study : str
        The study: ``"wrong"`` (the wrong-way push), ``"step"`` (load steps) or
        ``"pitch"`` (with and without the pitch input).
    reg : str
        The regulator.
    off : str
        The thesis offset's name (``"0°"``, ``"3.3°"``).
    wind : str
        The wind kind (``"normal"``, ``"extreme"``).
    pitch : bool
        The regulated pitch controller on or off.
    step : float
        The load step [MW] (0 for none).

    Returns
    -------
    str
        ``"ch8|study|reg|off|wind|pitch|step"``.
    """
    return f"ch8|{study}|{reg}|{off}|{wind}|{'pitch' if pitch else 'nopitch'}|{step:+g}"


def all_cases(duration: float) -> dict[str, Any]:
    """Every run of the four studies.

    Parameters
    ----------
    duration : float
        The length of the runs in the wind series [s] (the load-step runs have their own,
        :data:`LOAD_STEP_RUN_S`).

    Returns
    -------
    dict of str to Scenario
        The scenarios by :func:`key`.
    """
    from wtcontrol.models.wind import constant_series
    from wtcontrol.runs.scenario import Scenario

    c: dict[str, Any] = {}

    def add(k, **kw):
        c[k] = Scenario(name=k, system="island", case="22%", **kw)

    for off in OFFSETS:
        for wind in ("normal", "extreme"):
            add(key("wrong", "p-reg", off, wind), regulator="p-reg", beta0=OFFSETS[off],
                wind=wind, duration=duration)
    w = constant_series(LOAD_STEP_WIND_MS, LOAD_STEP_RUN_S, name="constant 8.5 m/s")
    for reg in REGS:
        for dp in LOAD_STEPS_MW:
            add(key("step", reg, step=dp), regulator=reg, beta0=3.3, wind=w,
                duration=LOAD_STEP_RUN_S, load_steps=((T_STEP_S, 203.0 + dp),))
    for off in OFFSETS:
        add(key("pitch", "mppt", off), regulator="mppt", beta0=OFFSETS[off], wind="normal",
            duration=duration)
        for reg in ("f-reg", "p-reg", "c-reg"):
            for pitch in (True, False):
                add(key("pitch", reg, off, pitch=pitch), regulator=reg, beta0=OFFSETS[off],
                    pitch_regulated=pitch, wind="normal", duration=duration)
    return c


# ------------------------------------------------------------------------------------------
# Wrong-way events
# ------------------------------------------------------------------------------------------
def wrong_way_events(t, f_Hz, p_g_MW, p_set_MW, push_MW, beta_aux_deg, rated_MW: float
                     ) -> dict[str, Any]:
    """The events where P-reg pushes the power the wrong way, and their totals.

    An event: the frequency below 50 Hz by more than
    :data:`~wtcontrol.studies.judgement.F_RESOLUTION` while the generated power exceeds the set
    point by more than :data:`~wtcontrol.studies.judgement.P_RESOLUTION` of ``rated_MW``, for at
    least :data:`~wtcontrol.studies.judgement.EVENT_MIN_S`.

    Parameters
    ----------
    t : array_like
        Times [s].
    f_Hz : array_like
        The island frequency [Hz].
    p_g_MW : array_like
        The generated power [MW].
    p_set_MW : array_like
        P-reg's power set point [MW].
    push_MW : array_like
        The regulator's term on the power order, -K_ps (P_g - P_set) [MW] (negative while it
        lowers the power).
    beta_aux_deg : array_like
        Its term on the pitch [deg].
    rated_MW : float
        The farm's rating [MW].

    Returns
    -------
    dict
        ``n``, ``total_s``, ``under_frequency_s``, ``share_of_under_frequency``,
        ``push_max_MW``, ``excess_max_MW``, ``beta_aux_max_deg``, ``withheld_MWs`` (the power
        order withheld [MW s]), ``f_min_Hz`` and ``events`` (each with its start, duration,
        lowest frequency and the same maxima).
    """
    t = np.asarray(t, float)
    f = np.asarray(f_Hz, float)
    e = np.asarray(p_g_MW, float) - np.asarray(p_set_MW, float)
    push = np.asarray(push_MW, float)
    ba = np.asarray(beta_aux_deg, float)
    mask = (f < 50.0 - J.F_RESOLUTION.value) & (e > J.P_RESOLUTION.value * rated_MW)
    events = []
    i, n = 0, len(t)
    while i < n:
        if not mask[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and mask[j + 1]:
            j += 1
        dur = float(t[j] - t[i])
        if dur >= J.EVENT_MIN_S.value:
            sl = slice(i, j + 1)
            events.append({"start_s": float(t[i]), "duration_s": dur,
                           "f_min_Hz": float(f[sl].min()),
                           "excess_max_MW": float(e[sl].max()),
                           "push_max_MW": float(max(0.0, -push[sl].min())),
                           "beta_aux_max_deg": float(ba[sl].max()),
                           "withheld_MWs": float(np.trapezoid(np.maximum(-push[sl], 0.0),
                                                              t[sl]))})
        i = j + 1
    under = f < 50.0 - J.F_RESOLUTION.value
    dt = np.diff(t, append=t[-1])
    t_under = float(dt[under].sum())
    total = sum(ev["duration_s"] for ev in events)
    return {"n": len(events), "total_s": total, "under_frequency_s": t_under,
            "share_of_under_frequency": total / t_under if t_under > 0 else 0.0,
            "push_max_MW": max((ev["push_max_MW"] for ev in events), default=0.0),
            "excess_max_MW": max((ev["excess_max_MW"] for ev in events), default=0.0),
            "beta_aux_max_deg": max((ev["beta_aux_max_deg"] for ev in events), default=0.0),
            "withheld_MWs": sum(ev["withheld_MWs"] for ev in events),
            "f_min_Hz": min((ev["f_min_Hz"] for ev in events), default=float("nan")),
            "events": events}


def _wrong_way(res) -> dict[str, Any]:
    base = res.meta["base_MVA"]
    return wrong_way_events(res.t, res["f_Hz"], res["P_g"] * base, res["P_set"] * base,
                            res["P_aux"] * base, res["beta_aux"], rated_MW=60.0)


# ------------------------------------------------------------------------------------------
# Load steps
# ------------------------------------------------------------------------------------------
def load_step_metrics(t, f_Hz, p_farm_MW, dp_MW: float, t_step: float = T_STEP_S
                      ) -> dict[str, float]:
    """The frequency's extreme after a load step and the farm's power change.

    The extreme is in the step's direction: the dip after a load increase, the peak after a
    decrease.

    Parameters
    ----------
    t : array_like
        Times [s].
    f_Hz : array_like
        The island frequency [Hz].
    p_farm_MW : array_like
        The farm's power [MW].
    dp_MW : float
        The load step [MW] (positive: more load).
    t_step : float
        The time of the step [s].

    Returns
    -------
    dict of str to float
        ``deviation_Hz`` (the extreme's distance from 50 Hz), ``t_extreme_s``,
        ``dP_at_extreme_MW`` and ``dP_max_abs_MW`` (the farm's power change since the step,
        positive: more power) and ``f_end_Hz``.
    """
    t = np.asarray(t, float)
    f = np.asarray(f_Hz, float)
    p = np.asarray(p_farm_MW, float)
    i0 = int(np.searchsorted(t, t_step))
    p0 = float(np.interp(t_step - 1e-6, t, p))
    after = slice(i0, len(t))
    fa, pa = f[after], p[after] - p0
    k = int(np.argmin(fa) if dp_MW > 0 else np.argmax(fa))
    return {"deviation_Hz": float(abs(fa[k] - 50.0)), "t_extreme_s": float(t[i0 + k]),
            "dP_at_extreme_MW": float(pa[k]), "dP_max_abs_MW": float(np.abs(pa).max()),
            "f_end_Hz": float(f[-1])}


# ------------------------------------------------------------------------------------------
# Claims
# ------------------------------------------------------------------------------------------
def claims(ww: dict[str, dict], steps: dict[str, dict[str, dict]],
           pitch: dict[str, dict[str, float]]) -> list[dict[str, Any]]:
    """The four studies' judged claims from their numbers.

    Parameters
    ----------
    ww : dict of str to dict
        :func:`wrong_way_events` per ``"off|wind"`` (``"3.3°|normal"``, ...).
    steps : dict of str to dict
        Per regulator, per load step, :func:`load_step_metrics`.
    pitch : dict of str to dict
        The frequency's standard deviation [mHz] and largest deviation [Hz] per
        ``"reg|off|on"``, ``"reg|off|off"`` (pitch input on or off) and ``"mppt|off"``.

    Returns
    -------
    list of dict
        The claim rows (:func:`wtcontrol.studies.ch6_island.claim`).
    """
    from wtcontrol.studies.ch6_island import claim

    rows: list[dict[str, Any]] = []

    def add(text, thesis, rule, values, ours, note, base=None):
        values = {k: round(x, 6) if isinstance(x, float) else x for k, x in values.items()}
        holds = bool(J.evaluate(rule, values))
        d = J.decimals(rule, values, {**{k: 2 for k in values}, **(base or {})})
        rows.append(claim(text, thesis, ours(d), holds, note, values=values, rule=rule))

    rated = 60.0
    p_res = J.P_RESOLUTION.value * rated
    # ---- the wrong-way push -------------------------------------------------------------
    v = {}
    for k, w in ww.items():
        off, wind = k.split("|")
        p = f"{wind[0]}{off.replace('°', '').replace('.', '')}"  # n33, x0, ...
        v[f"{p}_n"] = w["n"]
        v[f"{p}_push"] = w["push_max_MW"]
    names = sorted({k.rsplit("_", 1)[0] for k in v})
    rule = " + ".join(f"{p}_n" for p in names) + " >= 1"
    add("P-reg drives the power the wrong way while f < 50 Hz and P_set < P_g (Ch. 8)",
        "it may happen", rule, {k: x for k, x in v.items() if k.endswith("_n")},
        lambda d: "; ".join(
            f"{_ww_label(k)}: {ww[k]['n']} events, {ww[k]['total_s']:.0f} s "
            f"({ww[k]['share_of_under_frequency']:.0%} of the time below 50 Hz), power order "
            f"lowered by up to {ww[k]['push_max_MW']:.2f} MW" for k in ww),
        f"an event: f below 50 Hz by more than {J.F_RESOLUTION.value * 1000:g} mHz while P_g "
        f"exceeds P_set by more than {p_res:g} MW ({J.P_RESOLUTION.value:.1%} of rated), for "
        f"≥ {J.EVENT_MIN_S.value:g} s; holds if at least one occurs")
    # ---- load steps ---------------------------------------------------------------------
    st_names = [_step_name(dp) for dp in LOAD_STEPS_MW]
    vp = {f"{s}_preg": steps["p-reg"][s]["dP_max_abs_MW"] for s in st_names}
    rule = " and ".join(f"{k} <= {p_res:g}" for k in vp)
    add("P-reg does not respond to load changes (Sec. 4.3; Ch. 8)", "yes", rule, vp,
        lambda d: "P-reg's largest farm-power change after the step: " + ", ".join(
            f"{_step_label(s)} {vp[f'{s}_preg']:.{d[f'{s}_preg']}f} MW" for s in st_names),
        f"every step: the farm's power moves by at most {p_res:g} MW (the power resolution)",
        base={k: 3 for k in vp})
    vf = {f"{s}_freg": steps["f-reg"][s]["dP_at_extreme_MW"] for s in st_names}
    rule = " and ".join(f"{s}_freg {'>' if dp > 0 else '<'} {p_res if dp > 0 else -p_res:g}"
                        for s, dp in zip(st_names, LOAD_STEPS_MW, strict=True))
    add("f-reg responds to load changes in the right direction (Sec. 4.1; Ch. 8: 'natural "
        "and immediate')", "yes", rule, vf,
        lambda d: "f-reg's farm-power change at the frequency's extreme: " + ", ".join(
            f"{_step_label(s)} {vf[f'{s}_freg']:+.{d[f'{s}_freg']}f} MW" for s in st_names),
        f"every step: more power after a load increase, less after a decrease, by more than "
        f"{p_res:g} MW")
    vd = {f"{s}_{r.replace('-', '')}": steps[r][s]["deviation_Hz"] for s in st_names
          for r in ("f-reg", "p-reg", "c-reg")}
    rule = " and ".join(f"{s}_{r} + {J.F_RESOLUTION.value:g} < {s}_preg" for s in st_names
                        for r in ("freg", "creg"))
    add("P-reg leaves load steps to the hydro units: larger frequency excursions than f-reg "
        "and c-reg (Ch. 8)", "yes", rule, vd,
        lambda d: "; ".join(f"{_step_label(s)}: " + ", ".join(
            f"{LAB[r]} {vd[f'{s}_{r.replace(chr(45), str())}']:.{d[f'{s}_{r.replace(chr(45), str())}']}f}"
            for r in ("f-reg", "p-reg", "c-reg")) + " Hz" for s in st_names),
        f"every step: the dip (load up) or peak (load down) of f-reg and of c-reg smaller than "
        f"P-reg's by more than {J.F_RESOLUTION.value * 1000:g} mHz")
    # ---- f-reg without its pitch input --------------------------------------------------
    for off in OFFSETS:
        clearly = off == "0°"
        on, no = pitch[f"f-reg|{off}|on"], pitch[f"f-reg|{off}|off"]
        va = {"a_std": on["std"], "a_max": on["max"], "b_std": no["std"], "b_max": no["max"]}
        add(f"f-reg at {off}: frequency worse without the regulated pitch controller (Ch. 8: "
            "'the same conclusion is likely to hold for the frequency based method')", "yes",
            J.smoother("a", "b", clearly=clearly), va,
            lambda d, va=va: f"with std {va['a_std']:.{d['a_std']}f} mHz, max |Δf| "
                             f"{va['a_max']:.{d['a_max']}f} Hz; without std "
                             f"{va['b_std']:.{d['b_std']}f} mHz, max |Δf| "
                             f"{va['b_max']:.{d['b_max']}f} Hz",
            ("'obvious' (as Sec. 6.6.1 at 0°): " if clearly else "'preferable' (as Sec. 6.6.2): ")
            + "with the regulated pitch, " + J.smoother_note(clearly=clearly),
            base={"a_std": 1, "b_std": 1, "a_max": 3, "b_max": 3})
    # ---- the pitch system's share -------------------------------------------------------
    off = "3.3°"
    vs = {"mppt": pitch[f"mppt|{off}"]["std"]}
    for r in ("f-reg", "p-reg", "c-reg"):
        p = r.replace("-", "")
        vs[f"{p}_on"] = pitch[f"{r}|{off}|on"]["std"]
        vs[f"{p}_off"] = pitch[f"{r}|{off}|off"]["std"]
    rs, ms = J.STD_RESOLUTION.value, J.MAIN_SHARE.value
    rule = " and ".join(f"mppt - {p}_on > {rs:g} and {p}_off - {p}_on > {ms:g} * (mppt - {p}_on)"
                        for p in ("freg", "preg", "creg"))
    add("The regulators' smoothing is owed mainly to their pitch input (Ch. 8: 'the main "
        "component ... is to utilize the pitch control system')", "yes", rule, vs,
        lambda d: f"3.3°, std [mHz]: MPPT {vs['mppt']:.{d['mppt']}f}; " + "; ".join(
            f"{LAB[r]} on {vs[r.replace('-', '') + '_on']:.{d[r.replace('-', '') + '_on']}f}, "
            f"off {vs[r.replace('-', '') + '_off']:.{d[r.replace('-', '') + '_off']}f} "
            f"(share {_share(vs, r.replace('-', '')):.0%})" for r in ("f-reg", "p-reg", "c-reg")),
        f"each regulator at 3.3°: its std reduction against MPPT at 3.3° beyond {rs:g} mHz, and "
        f"more than {ms:.0%} of it lost with the pitch input off (share = (off − on) / (MPPT − "
        "on))", base={k: 1 for k in vs})
    return rows


def _share(v: dict[str, float], p: str) -> float:
    den = v["mppt"] - v[f"{p}_on"]
    return (v[f"{p}_off"] - v[f"{p}_on"]) / den if abs(den) > 1e-12 else float("nan")


def _ww_label(k: str) -> str:
    off, wind = k.split("|")
    return f"{wind} {off}"


def _step_label(s: str) -> str:
    return f"{'+' if s[0] == 'u' else '−'}{s[1:]} MW"


# ------------------------------------------------------------------------------------------
# Figures
# ------------------------------------------------------------------------------------------
def _wrong_way_figure(R: dict[str, Any], ww: dict[str, dict], path: Path) -> str:
    from wtcontrol.plotting import figure_file

    # copied from the user cache when this code drew it from the same data
    return figure_file(_draw_wrong_way_figure, R, ww, path)


def _draw_wrong_way_figure(R: dict[str, Any], ww: dict[str, dict], path: Path) -> str:
    import matplotlib.pyplot as plt

    from wtcontrol.plotting import save_figure

    fig, axes = plt.subplots(2, 2, figsize=(12, 6.2), sharex="col")
    for c, wind in enumerate(("normal", "extreme")):
        k = f"3.3°|{wind}"
        r = R[key("wrong", "p-reg", "3.3°", wind)]
        base = r.meta["base_MVA"]
        a1, a2 = axes[0, c], axes[1, c]
        a1.plot(r.t, r["f_Hz"], color="C0", lw=0.9, label="frequency f")
        a1.axhline(50.0, color="0.4", lw=0.8, ls=":", label="50 Hz")
        a2.plot(r.t, r["P_g"] * base, color="C2", lw=0.9, label="generated power P_g")
        a2.plot(r.t, r["P_set"] * base, color="C1", lw=1.2, ls="--", label="set point P_set")
        for ev in ww[k]["events"]:
            for ax in (a1, a2):
                ax.axvspan(ev["start_s"], ev["start_s"] + ev["duration_s"], color="tab:red",
                           alpha=0.25, lw=0)
        a1.set_title(f"P-reg 3.3°, {wind} wind: {ww[k]['n']} wrong-way events, "
                     f"{ww[k]['total_s']:.0f} s", fontsize=9)
        a1.set_ylabel("frequency [Hz]")
        a2.set_ylabel("power [MW]")
        a2.set_xlabel("time [s]")
        for ax in (a1, a2):
            ax.grid(alpha=0.3)
    from matplotlib.patches import Patch

    h1, l1 = axes[0, 0].get_legend_handles_labels()
    h2, l2 = axes[1, 0].get_legend_handles_labels()
    shade = Patch(color="tab:red", alpha=0.25,
                  label="wrong-way push: f < 49.99 Hz and P_g − P_set > 0.3 MW for ≥ 1 s")
    fig.legend(h1 + h2 + [shade], l1 + l2 + [shade.get_label()], loc="lower center", ncol=5,
               fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.wt_tight = False
    return save_figure(fig, path).name


def _load_step_figure(R: dict[str, Any], path: Path) -> str:
    from wtcontrol.plotting import figure_file

    # copied from the user cache when this code drew it from the same data
    return figure_file(_draw_load_step_figure, R, path)


def _draw_load_step_figure(R: dict[str, Any], path: Path) -> str:
    import matplotlib.pyplot as plt

    from wtcontrol.plotting import save_figure

    fig, axes = plt.subplots(2, 2, figsize=(12, 6.2), sharex=True)
    for c, dp in enumerate((10.0, -10.0)):
        for i, reg in enumerate(REGS):
            r = R[key("step", reg, step=dp)]
            p = r["P_wind"]
            p0 = float(np.interp(T_STEP_S - 1e-6, r.t, p))
            # MPPT wide and pale beneath: P-reg (dashed) lies on it
            kw = ({"lw": 3.0, "alpha": 0.45} if reg == "mppt" else
                  {"lw": 1.2, "ls": "--" if reg == "p-reg" else "-"})
            axes[0, c].plot(r.t, r["f_Hz"], color=f"C{i}", label=LAB[reg], **kw)
            axes[1, c].plot(r.t, p - p0, color=f"C{i}", label=LAB[reg], **kw)
        for ax in axes[:, c]:
            ax.axvline(T_STEP_S, color="0.5", ls=":", lw=0.8, label="load step")
            ax.grid(alpha=0.3)
        axes[0, c].set_title(f"load step {dp:+g} MW at {T_STEP_S:g} s (22 % island, "
                             f"{LOAD_STEP_WIND_MS:g} m/s constant, β0 = 3.3°)", fontsize=9)
        axes[0, c].set_ylabel("frequency [Hz]")
        axes[1, c].set_ylabel("farm power change [MW]")
        axes[1, c].set_xlabel("time [s]")
    h, lab = axes[0, 0].get_legend_handles_labels()
    fig.legend(h, lab, loc="lower center", ncol=5, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.wt_tight = False
    return save_figure(fig, path).name


def _pitch_share_figure(pitch: dict[str, dict[str, float]], path: Path) -> str:
    from wtcontrol.plotting import figure_file

    # copied from the user cache when this code drew it from the same data
    return figure_file(_draw_pitch_share_figure, pitch, path)


def _draw_pitch_share_figure(pitch: dict[str, dict[str, float]], path: Path) -> str:
    import matplotlib.pyplot as plt

    from wtcontrol.plotting import save_figure

    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    regs = ("f-reg", "p-reg", "c-reg")
    x = np.arange(len(regs))
    for ax, off in zip(axes, OFFSETS, strict=True):
        on = [pitch[f"{r}|{off}|on"]["std"] for r in regs]
        no = [pitch[f"{r}|{off}|off"]["std"] for r in regs]
        ax.bar(x - 0.2, no, 0.4, color="0.7", label="regulator, pitch input off")
        ax.bar(x + 0.2, on, 0.4, color="tab:blue", label="regulator, pitch input on")
        mp = pitch[f"mppt|{off}"]["std"]
        ax.axhline(mp, color="k", ls="--", lw=1, label="MPPT at the same offset")
        for xi, a, b in zip(x, on, no, strict=True):
            share = (b - a) / (mp - a) if mp - a > J.STD_RESOLUTION.value else None
            ax.annotate("no reduction" if share is None else f"pitch share {share:.0%}",
                        (xi, max(a, b, mp)), xytext=(0, 3), textcoords="offset points",
                        ha="center", fontsize=7)
        ax.set_xticks(x, [LAB[r] for r in regs])
        ax.set_title(f"β0 = {off}, normal wind", fontsize=9)
        ax.set_ylim(0, 1.15 * max(max(no), max(on), mp))
        ax.grid(axis="y", alpha=0.3)
        ax.set_ylabel("frequency std [mHz]")
    h, lab = axes[0].get_legend_handles_labels()
    fig.legend(h, lab, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.wt_tight = False
    return save_figure(fig, path).name


# ------------------------------------------------------------------------------------------
# Main and report
# ------------------------------------------------------------------------------------------
def main(quick: bool = False, out: str | Path = "results", workers: int | None = None,
         progress: bool = False) -> dict[str, Any]:
    """Run the four studies, write ``<out>/ch8/summary.json`` and the figures.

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
        ``study``, ``quick``, ``duration_s``, ``wrong_way``, ``load_steps``, ``pitch``,
        ``claims``, ``figures`` and ``status`` (runs not ``"ok"``).
    """
    from wtcontrol.runs.scenario import run_many

    out = Path(out) / "ch8"
    duration = 150.0 if quick else 600.0
    cases = all_cases(duration)
    results = run_many(list(cases.values()), workers=workers, traces=True, progress=progress,
                       cache=True, desc="Ch. 8 cases")
    runs = dict(zip(cases, results, strict=True))
    R = {k: r["result"] for k, r in runs.items()}
    ww = {f"{off}|{wind}": _wrong_way(R[key("wrong", "p-reg", off, wind)])
          for off in OFFSETS for wind in ("normal", "extreme")}
    steps = {reg: {_step_name(dp): load_step_metrics(R[key("step", reg, step=dp)].t,
                                                     R[key("step", reg, step=dp)]["f_Hz"],
                                                     R[key("step", reg, step=dp)]["P_wind"], dp)
                   for dp in LOAD_STEPS_MW} for reg in REGS}
    pitch: dict[str, dict[str, float]] = {}
    for off in OFFSETS:
        m = runs[key("pitch", "mppt", off)]["metrics"]
        pitch[f"mppt|{off}"] = {"std": m["f_std_Hz"] * 1000, "max": m["max_abs_deviation_Hz"]}
        for reg in ("f-reg", "p-reg", "c-reg"):
            for on in (True, False):
                m = runs[key("pitch", reg, off, pitch=on)]["metrics"]
                pitch[f"{reg}|{off}|{'on' if on else 'off'}"] = {
                    "std": m["f_std_Hz"] * 1000, "max": m["max_abs_deviation_Hz"]}
    rows = claims(ww, steps, pitch)
    files = [_wrong_way_figure(R, ww, out / FIGS["wrong_way"]),
             _load_step_figure(R, out / FIGS["load_steps"]),
             _pitch_share_figure(pitch, out / FIGS["pitch_share"])]
    summary = {"study": "Ch. 8 statements judged nowhere else", "quick": quick,
               "duration_s": duration, "wrong_way": ww, "load_steps": steps, "pitch": pitch,
               "claims": rows, "figures": files,
               "status": {k: r["status"] for k, r in runs.items() if r["status"] != "ok"}}
    write_json_atomic(out / "summary.json", summary)
    return summary


def report_section(res: dict[str, Any], prefix: str = "ch8/") -> str:
    """The Ch. 8 statements' section of the reproduction report, as Markdown.

    Parameters
    ----------
    res : dict
        The summary of :func:`main`.
    prefix : str
        Put before each figure's file name in the links (relative to the results folder).

    Returns
    -------
    str
        The section's Markdown.
    """
    from wtcontrol.report import figure_md
    from wtcontrol.studies.ch6_island import claim_counts

    cnt = claim_counts(res["claims"])
    L = ["## Chapter 8: the statements no Chapter 6 run judges", ""]
    if res["quick"]:
        L += [f"*Quick mode: {res['duration_s']:.0f}-s runs in the reference series.*", ""]
    L += [f"{cnt['hold']} of {cnt['total']} claims hold in our model.  Thresholds: "
          "`wtcontrol/studies/judgement.py` (the table in the Chapter 6 section).", "",
          "### P-reg's wrong-way push (Ch. 8)", "",
          "Events where the frequency is below 50 Hz while P_g > P_set, so that P-reg lowers "
          "the power order (−K_ps (P_g − P_set)) and raises the pitch (+K_pp (P_g − P_set)) "
          "when the island needs more power; reference series, 22 % island.", "",
          "| series | events | time [s] | share of the time below 50 Hz | lowest f [Hz] | "
          "largest P_g − P_set [MW] | largest lowering of the power order [MW] | "
          "largest pitch term [°] | power order withheld [MWs] |",
          "|---|---|---|---|---|---|---|---|---|"]
    for k, w in res["wrong_way"].items():
        fmin = "–" if w["n"] == 0 else f"{w['f_min_Hz']:.3f}"
        L.append(f"| {_ww_label(k)} | {w['n']} | {w['total_s']:.0f} | "
                 f"{w['share_of_under_frequency']:.0%} | {fmin} | {w['excess_max_MW']:.2f} | "
                 f"{w['push_max_MW']:.2f} | {w['beta_aux_max_deg']:.2f} | "
                 f"{w['withheld_MWs']:.0f} |")
    L += ["", "### Load steps on the 22 % island", "",
          f"Constant wind {LOAD_STEP_WIND_MS:g} m/s, β0 = 3.3°, load 203 MW stepped at "
          f"{T_STEP_S:g} s.  Deviation: the dip after a load increase, the peak after a "
          "decrease; ΔP: the farm's power change at that moment.", "",
          "| regulator | " + " | ".join(f"{_step_label(_step_name(dp))}: deviation [Hz] / "
                                       "ΔP [MW]" for dp in LOAD_STEPS_MW) + " |",
          "|---|" + "---|" * len(LOAD_STEPS_MW)]
    for reg in REGS:
        L.append(f"| {LAB[reg]} | " + " | ".join(
            f"{res['load_steps'][reg][_step_name(dp)]['deviation_Hz']:.3f} / "
            f"{res['load_steps'][reg][_step_name(dp)]['dP_at_extreme_MW']:+.2f}"
            for dp in LOAD_STEPS_MW) + " |")
    L += ["", "### The pitch input (f-reg without it; the pitch system's share)", "",
          "Frequency std [mHz], normal reference series.  Share = the part of the regulator's "
          "reduction against MPPT at the same offset that is lost with its pitch input off.",
          "", "| offset | MPPT | " + " | ".join(f"{LAB[r]} on / off (share)"
                                             for r in ("f-reg", "p-reg", "c-reg")) + " |",
          "|---|---|---|---|---|"]
    for off in OFFSETS:
        P = res["pitch"]
        mp = P[f"mppt|{off}"]["std"]
        cells = []
        for r in ("f-reg", "p-reg", "c-reg"):
            on, no = P[f"{r}|{off}|on"]["std"], P[f"{r}|{off}|off"]["std"]
            share = (no - on) / (mp - on) if abs(mp - on) > J.STD_RESOLUTION.value else None
            cells.append(f"{on:.1f} / {no:.1f} ("
                         + ("no reduction to share" if share is None else f"{share:.0%}") + ")")
        L.append(f"| {off} | {mp:.1f} | " + " | ".join(cells) + " |")
    L += ["", "### Claims", "", "| claim | kind | thesis | ours | holds | rule |",
          "|---|---|---|---|---|---|"]
    for c in res["claims"]:
        L.append(f"| {c['claim']} | {c['kind']} | {c['thesis']} | {c['ours']} | "
                 f"{'holds' if c['holds'] else '**does not hold**'} | {c['note']} |")
    caps = {
        FIGS["wrong_way"]: "P-reg at 3.3° in the normal (left) and extreme (right) reference "
        "series: frequency (top) and generated power with its set point (bottom); red bands: "
        "the wrong-way events, where P-reg lowers the power while the frequency is low.",
        FIGS["load_steps"]: "Load steps of +10 MW (left) and −10 MW (right) on the 22 % island "
        "at constant wind: frequency (top) and the farm's power change (bottom) per regulator; "
        "P-reg (dashed) lies on MPPT (wide pale line): it does not see the load change.",
        FIGS["pitch_share"]: "Frequency std of each regulator with its pitch input off (grey) "
        "and on (blue), against MPPT at the same offset (dashed line), at 0° (left) and 3.3° "
        "(right): the gap grey − blue is the pitch input's part of the regulator's smoothing, "
        "labelled as its share of the reduction below the dashed line.",
    }
    L.append("")
    for f in res["figures"]:
        L.append(figure_md(f"{prefix}{f}", caps[f]))
    return "\n".join(L) + "\n"
