"""The answer that opens the reproduction report: which regulator, how much deloading, at
what cost.

For the thesis's island, per regulator and frequency criterion (:mod:`wtcontrol.studies.criteria`,
each named with its source and kind of limit): the least pitch offset that meets the
criterion in at least 95 % of the wind series and its energy cost against MPPT at 0°, with
the spread over the series (the statistics, :mod:`wtcontrol.studies.ch6_statistics`: 50
series at the nominal parameters, the thesis's gains) and over the uncertain parameters (the
robustness map, :mod:`wtcontrol.studies.robustness`: its 5-95 % band over the design
points).  When the two disagree -- the nominal value outside the map's band -- the answer
says so and which stands (:data:`WHICH_STANDS`).

Grid-code capacity per product: at the least offset of each row, the largest capacity of
FCR-N, FCR-D up/down and FFR that passes the prequalification
(:func:`wtcontrol.gridcode.answer_capacity`, found automatically).  Other providers can be
added: a callable ``provider(regulator: str, beta0_deg: float, case: str)`` returning per
product a capacity [MW] or ``{"MW": ..., "binding": ...}``, registered with
:func:`register_capacity`.

The numbers follow the wind model and the calibration: this module is the mechanism, the
values are whatever the studies give.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from wtcontrol.core.names import REGULATOR_LABELS, REGULATORS
from wtcontrol.studies.criteria import CRITERIA, KINDS

REGS = REGULATORS
LAB = REGULATOR_LABELS
#: the criteria of the answer, in its order
ANSWER_CRITERIA = ("limit", "band", "A", "B")
#: the island cases of the thesis (Sec. 6.1, 6.5); the map scans the offset at 22 % only
CASES = ("22%", "36%")
SEED_SHARE = 0.95
WHICH_STANDS = ("the map's band stands for the answer's uncertainty (it varies the "
                "parameters the thesis leaves open); the statistics stand for the nominal "
                "parameters (50 series, the finer offset grid).  A nominal value outside the "
                "band means the nominal parameters are not typical of the range: the band is "
                "the answer")
FIG = "fig_answer.png"

_PROVIDERS: list[Callable[..., dict[str, float] | None]] = []


def register_capacity(provider: Callable[..., dict[str, float] | None]) -> None:
    """Add a grid-code capacity provider, asked for the answer's capacity column.

    Parameters
    ----------
    provider : callable
        ``provider(regulator, beta0_deg, case)`` returning the prequalifiable capacity [MW]
        per product (``{"FCR-N": 1.2, "FCR-D up": 2.0}``) of the 60 MW farm at that offset,
        or None.
    """
    _PROVIDERS.append(provider)


def _providers() -> list[Callable[..., dict[str, float] | None]]:
    out = list(_PROVIDERS)
    try:
        import wtcontrol.gridcode as gc  # noqa: PLC0415 - optional, built elsewhere
    except ImportError:
        return out
    fn = getattr(gc, "answer_capacity", None)
    if callable(fn) and fn not in out:
        out.append(fn)
    return out


def capacity(regulator: str, beta0: float | None, case: str
             ) -> dict[str, dict[str, Any]] | None:
    """The grid-code capacity per product at an offset, from the registered providers.

    Parameters
    ----------
    regulator : str
        The regulator.
    beta0 : float or None
        The pitch offset [deg]; None (no offset meets the criterion) gives None.
    case : str
        The island case (``"22%"`` or ``"36%"``).

    Returns
    -------
    dict of str to dict or None
        Per product ``{"MW": capacity, "binding": what binds it}`` (a provider may give a
        bare number of MW), merged over the providers; None without a provider, an offset
        or an answer.
    """
    if beta0 is None:
        return None
    got: dict[str, dict[str, Any]] = {}
    for p in _providers():
        r = p(regulator, beta0, case)
        for name, v in (r or {}).items():
            got[name] = dict(v) if isinstance(v, dict) else {"MW": float(v), "binding": ""}
    return got or None


_PRODUCT_LABEL = {"fcr-n": "FCR-N", "fcr-d-up": "FCR-D up", "fcr-d-down": "FCR-D down",
                  "ffr": "FFR"}


def _cap_text(cap: dict[str, dict[str, Any]] | None) -> str:
    """A row's capacity in one cell: the MW per product, or 0 with what binds it."""
    if not cap:
        return "–"
    if all(v.get("binding") == "no frequency input" for v in cap.values()):
        return "none (no frequency input)"
    out = []
    for name, v in cap.items():
        lab = _PRODUCT_LABEL.get(name, name)
        mw = v["MW"]
        if not math.isfinite(mw):
            out.append(f"{lab} – ({v.get('binding') or 'not computed'})")
        elif mw > 0:
            out.append(f"{lab} {mw:.2f} MW")
        else:
            out.append(f"{lab} 0" + (f" ({v['binding']})" if v.get("binding") else ""))
    return "; ".join(out)


def _from_statistics(stats: dict[str, Any] | None, crit: str, reg: str,
                     case: str = "22%") -> dict[str, Any]:
    """The least offset at the thesis's gains meeting ``crit`` in >= 95 % of the series of
    island ``case``."""
    key = "pareto" if case == "22%" else "pareto_36"
    if not stats or key not in stats:
        return {"available": False}
    designs = [d for d in stats[key]["designs"] if d["regulator"] == reg
               and d["gain_scale"] == 1.0 and f"share_{crit}" in d]
    if not designs:
        return {"available": False}
    meet = sorted((d for d in designs if d[f"share_{crit}"] >= SEED_SHARE - 1e-12),
                  key=lambda d: d["beta0"])
    top = max(d["beta0"] for d in designs)
    if not meet:
        return {"available": True, "met": False, "beta0": None, "up_to": top,
                "n_series": stats.get("n_seeds")}
    d = meet[0]
    return {"available": True, "met": True, "beta0": d["beta0"], "up_to": top,
            "cost": 1.0 - d["energy_yield_median"],
            "cost_p5": 1.0 - d.get("energy_yield_p95", d["energy_yield_median"]),
            "cost_p95": 1.0 - d["energy_yield_p5"], "share": d[f"share_{crit}"],
            "n_series": stats.get("n_seeds")}


def _from_map(rmap: dict[str, Any] | None, crit: str, reg: str) -> dict[str, Any]:
    if not rmap or crit not in rmap.get("deloading", {}):
        return {"available": False}
    e = rmap["deloading"][crit]["per_regulator"].get(reg)
    if not e or not e["offset_band"].get("n"):
        return {"available": False}
    return {"available": True, "offset": e["offset_band"], "cost": e["cost_band"],
            "points": len(rmap["design"]), "pairs": rmap.get("pairs")}


def _agree(s: dict[str, Any], m: dict[str, Any]) -> str:
    if not (s.get("available") and m.get("available")):
        return "–"
    b = m["offset"]
    top = b.get("upper", math.inf)
    lo = b["p5"] if b["p5"] is not None else top + 1
    hi = b["p95"] if b["p95"] is not None else top + 1
    x = s["beta0"] if s["met"] else s["up_to"] + 1
    return "agree" if lo - 1e-9 <= x <= hi + 1e-9 else "disagree"


def answer(stats: dict[str, Any] | None, rmap: dict[str, Any] | None,
           workers: int | None = 1) -> dict[str, Any]:
    """The answer's rows from the statistics' summary and the robustness map's summary.

    Per island case, criterion (:data:`ANSWER_CRITERIA`) and regulator: the statistics' least
    offset and energy cost, the map's 5-95 % bands (22 % island), the capacity and whether
    the two agree.  The published full map is used when ``rmap`` carries it
    (``"published_full"``).  Capacity providers with a ``prefetch(pairs, workers)``
    attribute first compute every row's (regulator, offset).

    Parameters
    ----------
    stats : dict or None
        The summary of :mod:`wtcontrol.studies.ch6_statistics`.
    rmap : dict or None
        The summary of :mod:`wtcontrol.studies.robustness`.
    workers : int or None, optional
        Processes for the providers' prefetch (None: all cores).

    Returns
    -------
    dict
        ``rows`` (``case``, ``criterion``, ``regulator``, ``statistics``, ``map``,
        ``capacity``, ``agreement``), ``criteria``, ``map`` (points, pairs, whether quick,
        full, published and current), ``n_series`` and ``providers``.
    """
    used_map = (rmap or {}).get("published_full") or rmap
    found = {(case, crit, reg): _from_statistics(stats, crit, reg, case)
             for case in CASES for crit in ANSWER_CRITERIA for reg in REGS}
    pairs = {(k[2], s["beta0"]) for k, s in found.items() if s.get("met")}
    for p in _providers():
        pre = getattr(p, "prefetch", None)
        if callable(pre) and pairs:
            pre(pairs, workers)
    rows = []
    for case in CASES:
        for crit in ANSWER_CRITERIA:
            for reg in REGS:
                s = found[(case, crit, reg)]
                # the map scans the offset in the 22 % island only
                m = _from_map(used_map, crit, reg) if case == "22%" else {"available": False}
                cap = capacity(reg, s.get("beta0"), case) if s.get("met") else None
                rows.append({"case": case, "criterion": crit, "regulator": reg,
                             "statistics": s, "map": m, "capacity": cap, "agreement": _agree(s, m)})
    mp = {}
    if used_map:
        from wtcontrol.studies.robustness import published_is_current

        mp = {"points": len(used_map.get("design", [])), "pairs": used_map.get("pairs"),
              "quick": used_map.get("quick"), "full": used_map.get("full"),
              "published": used_map is not rmap,
              "current": used_map is rmap or published_is_current(used_map)}
    return {"rows": rows, "criteria": {k: CRITERIA[k] for k in ANSWER_CRITERIA},
            "map": mp, "n_series": (stats or {}).get("n_seeds"),
            "providers": len(_providers())}


def _pct(x):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    return f"{0.0 if abs(x) < 5e-4 else x:.1%}"  # no "-0.0%" for a cost of rounding size


def _off(s):
    if not s.get("available"):
        return "not computed"
    return f"{s['beta0']:g}°" if s["met"] else f"not met up to {s['up_to']:g}°"


def _band(b, fmt, upper_txt):
    def one(v):
        return upper_txt if v is None else fmt(v)
    return f"{one(b['p50'])} [{one(b['p5'])}, {one(b['p95'])}]"


def figure(ans: dict[str, Any], path: Path) -> str:
    """The answer's figure: one panel per criterion.

    Per regulator the least offset: the statistics' value in the 22 % island (diamond, its
    energy cost beside it) and in the 36 % island (square), and the map's 5-95 % band over
    the uncertain parameters in the 22 % island (bar) with its median (dot).

    Parameters
    ----------
    ans : dict
        The answer (:func:`answer`).
    path : pathlib.Path
        The image file written.

    Returns
    -------
    str
        The file's name.
    """
    from wtcontrol.plotting import figure_file

    # copied from the user cache when this code drew it from the same data
    return figure_file(_draw_figure, ans, path)


def _draw_figure(ans: dict[str, Any], path: Path) -> str:
    import matplotlib.pyplot as plt

    from wtcontrol.plotting import save_figure

    crits = list(ans["criteria"])
    import textwrap

    nc = 2
    nr = math.ceil(len(crits) / nc)
    fig, axs = plt.subplots(nr, nc, figsize=(11, 3.9 * nr + 0.6), sharey=True, squeeze=False)
    axes = list(axs.flat)[:len(crits)]
    for ax in list(axs.flat)[len(crits):]:
        ax.axis("off")
    rows = [r for r in ans["rows"] if r["case"] == "22%"]
    rows36 = [r for r in ans["rows"] if r["case"] == "36%"]
    ups = [r["statistics"]["up_to"] for r in rows + rows36 if r["statistics"].get("available")]
    ups += [r["map"]["offset"].get("upper", 0) for r in rows if r["map"].get("available")]
    top = (max(ups) if ups else 8.0) + 1.0
    for ax, crit in zip(axes, crits, strict=True):
        for k, reg in enumerate(REGS):
            r = next(x for x in rows if x["criterion"] == crit and x["regulator"] == reg)
            m, s = r["map"], r["statistics"]
            if m.get("available"):
                b = m["offset"]
                lo, hi, med = (top if v is None else v for v in (b["p5"], b["p95"], b["p50"]))
                ax.plot([k + 0.12] * 2, [lo, hi], color="tab:blue", lw=7, alpha=0.4,
                        label="22 % island over the uncertain parameters: 5–95 % (map)")
                ax.plot(k + 0.12, med, "o", color="tab:blue", label="… its median")
            if s.get("available"):
                y = s["beta0"] if s["met"] else top
                ax.plot(k - 0.12, y, "D", color="k", ms=6,
                        label="22 % island, nominal parameters, ≥ 95 % of the series (statistics)")
                if s["met"]:
                    ax.annotate(f"cost {s['cost']:.1%}", (k - 0.12, y), xytext=(-4, 6),
                                textcoords="offset points", fontsize=7, ha="right")
            s36 = next((x["statistics"] for x in rows36 if x["criterion"] == crit
                        and x["regulator"] == reg), {})
            if s36.get("available"):
                y = s36["beta0"] if s36["met"] else top
                ax.plot(k + 0.32, y, "s", color="tab:orange", ms=6,
                        label="36 % island, nominal parameters (statistics)")
                if s36["met"]:
                    ax.annotate(f"{s36['cost']:.1%}", (k + 0.32, y), xytext=(4, 6),
                                textcoords="offset points", fontsize=7, ha="left",
                                color="tab:orange")
        ax.axhline(-1.0, color="tab:green", ls="--", lw=0.8,
                   label="β0 = −1°: the thesis's 0°, no deloading")
        ticks = [t for t in range(-1, int(top))] + [top]
        ax.set_yticks(ticks, [f"{t:g}" for t in ticks[:-1]] + ["not met"])
        ax.set_ylim(-1.6, top + 0.6)
        ax.set_xticks(range(len(REGS)), [LAB[r] for r in REGS])
        ax.set_xlim(-0.6, len(REGS) - 0.4)
        ax.set_xlabel("regulator")
        c = ans["criteria"][crit]
        ax.set_title(textwrap.fill(f"{crit}: {c['text']}", 70), fontsize=8)
        ax.set_ylabel("least pitch offset β0 [deg]")
        ax.grid(alpha=0.3)
    h, lab = [], []
    for ax in axes:
        for hh, ll in zip(*ax.get_legend_handles_labels(), strict=True):
            if ll not in lab:
                h.append(hh)
                lab.append(ll)
    fig.legend(h, lab, loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.9 / (3.9 * nr + 0.6), 1, 1))
    fig.wt_tight = False
    return save_figure(fig, path).name


def best(ans: dict[str, Any], case: str, crit: str) -> dict[str, Any] | None:
    """The row of the cheapest regulator that meets a criterion in an island case.

    By the statistics: the least energy cost, among equal costs the lower offset.

    Parameters
    ----------
    ans : dict
        The answer (:func:`answer`).
    case : str
        The island case, ``"22%"`` or ``"36%"``.
    crit : str
        The criterion, a key of :data:`ANSWER_CRITERIA`.

    Returns
    -------
    dict or None
        The row, or None if no regulator meets it at any offset tried.
    """
    rows = [r for r in ans["rows"] if r["case"] == case and r["criterion"] == crit
            and r["statistics"].get("met")]
    if not rows:
        return None
    return min(rows, key=lambda r: (round(r["statistics"]["cost"], 6), r["statistics"]["beta0"]))


def headline(ans: dict[str, Any]) -> list[str]:
    """The answer in sentences, one per island case.

    Per criterion the cheapest regulator meeting it (:func:`best`), its offset and cost,
    the map's band beside it, and the grid-code capacity there.

    Parameters
    ----------
    ans : dict
        The answer (:func:`answer`).

    Returns
    -------
    list of str
        One Markdown list item per island case that the statistics cover.
    """
    L = []
    for case in CASES:
        items = []
        for crit in ans["criteria"]:
            c = ans["criteria"][crit]
            b = best(ans, case, crit)
            rows = [r for r in ans["rows"] if r["case"] == case and r["criterion"] == crit]
            if not any(r["statistics"].get("available") for r in rows):
                continue
            if b is None:
                up = max(r["statistics"]["up_to"] for r in rows if r["statistics"].get("available"))
                items.append(f"**{crit}** ({c['text']}): met by **no regulator** up to β0 = "
                             f"{up:g}°")
                continue
            s, m = b["statistics"], b["map"]
            txt = (f"**{crit}** ({c['text']}): **{LAB[b['regulator']]} at β0 = "
                   f"{s['beta0']:g}°**, energy cost {_pct(s['cost'])}")
            if m.get("available"):
                o = m["offset"]
                txt += (f" (over the uncertain parameters: β0 "
                        f"{_band(o, lambda v: f'{v:g}°', 'not met')})")
            if b["capacity"]:
                txt += f"; prequalifiable there: {_cap_text(b['capacity'])}"
            items.append(txt)
        if items:
            L += [f"- **{case} island**: " + "; ".join(items) + "."]
    return L


def section(ans: dict[str, Any], fig: str | None = None) -> str:
    """The ``## The answer`` section of the reproduction report, as Markdown.

    Parameters
    ----------
    ans : dict
        The answer (:func:`answer`).
    fig : str, optional
        The figure's link, relative to the report.

    Returns
    -------
    str
        The section's Markdown.
    """
    from wtcontrol.report import figure_md

    n = ans.get("n_series")
    mp = ans["map"]
    L = ["## The answer", "",
         "Which regulator, how much deloading, at what cost — for the thesis's island.  For "
         "each frequency criterion and regulator: the least pitch offset β0 that meets the "
         f"criterion in ≥ {SEED_SHARE:.0%} of the wind series, and its energy cost against "
         "MPPT at 0° (β0 = −1°, the thesis's 0°).  *Statistics*: "
         f"{n if n else '–'} normal-wind series at the nominal parameters and the thesis's "
         "gains (the cost's spread: 5–95 % over the series).  *Map*: the robustness map "
         + (f"({mp['points']} design points × {mp['pairs']} seed pairs"
            + (", the published full map" if mp.get("published") else "")
            + ("" if mp.get("current", True) else ", made by other wtcontrol code: its "
               "numbers may differ from this code's")
            + (", quick: a smoke test" if mp.get("quick") else "") + ")" if mp else "(none)")
         + ", median [5 %, 95 %] over the uncertain parameters.  Our wind is synthetic; "
         "the numbers follow the wind model and its calibration.", ""]
    head = headline(ans)
    if head:
        L += ["**The least deloading that meets each criterion, and the regulator that needs "
              "the least energy for it** (statistics; the map's band in brackets):", "", *head,
              ""]
        if ans["providers"]:
            from wtcontrol.gridcode.capacity import ANSWER_WIND_MS

            L += [f"Grid-code capacity: the largest capacity per product that passes every "
                  f"requirement of the Nordic FCR-N/FCR-D and FFR prequalification "
                  f"(`wtcontrol.gridcode`), the 60 MW farm at that offset in a steady "
                  f"{ANSWER_WIND_MS:g} m/s wind (the normal series' mean) on a stiff bus — it "
                  "does not depend on the island; in brackets what binds it (the headroom, "
                  "or the first requirement that fails above it).", ""]
    L += ["| criterion | what | kind of limit | source |", "|---|---|---|---|"]
    for k, c in ans["criteria"].items():
        L.append(f"| {k} | {c['text']} | {c['kind']} ({KINDS[c['kind']]}) | {c['source']} |")
    L += ["", "| island | criterion | regulator | least β0 (statistics) | energy cost "
          "[5–95 %] | least β0 over the parameters (map) | energy cost (map) | grid-code "
          "capacity | statistics vs map |", "|---|---|---|---|---|---|---|---|---|"]
    notes = []
    for r in ans["rows"]:
        s, m = r["statistics"], r["map"]
        cost = (f"{_pct(s['cost'])} [{_pct(s['cost_p5'])}, {_pct(s['cost_p95'])}]"
                if s.get("met") else "–")
        if m.get("available"):
            upper = f"> {m['offset'].get('upper', 0):g}°"
            moff = _band(m["offset"], lambda v: f"{v:g}°", upper)
            mcost = _band(m["cost"], _pct, "not met")
        else:
            moff = mcost = "not computed"
        cap = (_cap_text(r["capacity"]) if r["capacity"]
               else ("no provider yet" if not ans["providers"] else "–"))
        if r["case"] == "36%" and not (s.get("available") or m.get("available")):
            continue  # one line says it below
        if r["case"] == "36%" and not m.get("available"):
            moff = mcost = "22 % only"
        L.append(f"| {r['case']} | {r['criterion']} | {LAB[r['regulator']]} | {_off(s)} | "
                 f"{cost} | {moff} | {mcost} | {cap} | {r['agreement']} |")
        if r["agreement"] == "disagree":
            notes.append(f"{r['criterion']}, {LAB[r['regulator']]}: the nominal value "
                         f"({_off(s)}) lies outside the map's band ({moff})")
    if not any(r["case"] == "36%" and r["statistics"].get("available") for r in ans["rows"]):
        L += ["", "At 36 %: the statistics carry no offset scan at 36 % here: not computed."]
    else:
        L += ["", "At 36 % the statistics scan the offset at the thesis's gains; the map "
              "scans it in the 22 % island only (\"22 % only\")."]
    if notes:
        L += ["", "**Statistics and map disagree** — " + "; ".join(notes) + ".  Which stands: "
              + WHICH_STANDS + "."]
    elif any(r["agreement"] == "agree" for r in ans["rows"]):
        L += ["", "Statistics and map agree wherever both exist (the nominal value inside the "
              "map's 5–95 % band)."]
    else:
        L += ["", "No criterion is judged by both the statistics and the map here."]
    if not ans["providers"]:
        L += ["", "Grid-code capacity per product (FCR-N, FCR-D): no prequalification "
              "provider yet (`wtcontrol.studies.answer.register_capacity`, or "
              "`wtcontrol.gridcode.answer_capacity`)."]
    if fig:
        L += ["", figure_md(fig, "The answer — the least pitch offset per regulator for each "
                            "criterion: black diamonds the 22 % island at the nominal "
                            "parameters over the wind series (its energy cost beside it), "
                            "orange squares the same at 36 %, "
                            "blue bars the 5–95 % band over the uncertain parameters (22 %) "
                            "with its median.  Read: the lower the mark, the less energy is given up; "
                            "a mark at 'not met' meets the criterion at no offset tried.")]
    return "\n".join(L) + "\n"


def for_report(results: dict[str, Any], out: str | Path, workers: int | None = None) -> str:
    """The answer section from the reproduction's results, its figure drawn into ``<out>/answer/``.

    Parameters
    ----------
    results : dict
        The reproduction's results (``stats``, ``robustness``).
    out : str or pathlib.Path
        The report's folder.
    workers : int or None, optional
        Processes for the grid-code capacities (None: all cores).

    Returns
    -------
    str
        The section's Markdown (without a figure when neither study is available).
    """
    ans = answer(results.get("stats"), results.get("robustness"), workers=workers)
    fig = None
    if any(r["statistics"].get("available") or r["map"].get("available")
           for r in ans["rows"]):
        fig = f"answer/{figure(ans, Path(out) / 'answer' / FIG)}"
    return section(ans, fig)
