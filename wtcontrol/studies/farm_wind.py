"""Validation of the farm-scale wind model (:mod:`wtcontrol.models.wind.farm_scale`) against what the
sources publish, beside the IEC model it replaces as the farm's default.

Normal wind, 8.5 m/s, :data:`wtcontrol.models.wind.NORMAL_TURBULENCE`.  Three farms: the IEC model
on its row (theory: :func:`wtcontrol.models.wind.farm_admittance`, which the pyconturb field
matches, tests/test_wind.py), the farm-scale model on the same row and on the compact
layout (theory :func:`wtcontrol.models.wind.farm_scale.farm_average_psd`, and the seeds' 600-s windows).

What is checked (each number in ``<out>/farm_wind/summary.json`` and the report section):

* the farm-average spectrum's slope over 1e-3-1e-2 Hz -- between the advection frequencies
  of the compact farm's extent (V / 2.6 km) and of its spacing (V / 653 m), where the farm
  averages -- against Bossuyt, Meneveau & Meyers (J. Fluid Mech. 823, 2017): a farm's power
  spectrum falls with a slope between -5/3 and -2 (one turbine's is flatter there);
* the ratio of the farm average's to one rotor's 10-min standard deviation (IEC: 1/sqrt(20),
  the turbines as if independent);
* the low-frequency level: the low-frequency term's share of the point wind's 10-min
  variance and its ratio to Kaimal's at 10 min and 1 h;
* the correlation of neighbouring rotors (1-s values, 30-s and 2-min means), the figures the
  farm-average problem was measured with.

Writes ``<out>/farm_wind/summary.json`` and ``fig_farm_wind_spectra.png``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy import signal

from wtcontrol.models import wind
from wtcontrol.models.wind import farm_scale as fw
from wtcontrol.runtime.files import write_json_atomic

V = 8.5  #: [m/s] the normal kind's mean
BAND = (1e-3, 1e-2)  #: [Hz] the band of the slope (module docstring)
PUBLISHED_SLOPE = (-2.0, -5.0 / 3.0)  #: Bossuyt, Meneveau & Meyers (2017)
SEEDS, QUICK_SEEDS = 200, 40
FIG = "fig_farm_wind_spectra.png"


def _means(u: np.ndarray, n: int) -> np.ndarray:
    m = (u.shape[0] // n) * n
    return u[:m].reshape(-1, n, *u.shape[1:]).mean(axis=1)


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.corrcoef(a, b)[0, 1])


def _neighbours(rotor: np.ndarray, i: int, j: int) -> dict[str, float]:
    return {"1 s": _corr(rotor[:, i], rotor[:, j]),
            "30 s": _corr(_means(rotor[:, i], 30), _means(rotor[:, j], 30)),
            "2 min": _corr(_means(rotor[:, i], 120), _means(rotor[:, j], 120))}


def analyse(n_seeds: int = SEEDS) -> dict[str, Any]:
    """The farm-scale wind model's validation numbers over seeds.

    Spectra, slopes, standard-deviation ratios, the low-frequency level and the correlations
    of neighbouring rotors, for the IEC row and the farm-scale model's row and compact
    layouts.

    Parameters
    ----------
    n_seeds : int
        The seeds of the 600-s windows.

    Returns
    -------
    dict
        ``theory_f`` [Hz], ``theory``, ``slopes``, ``per_layout``, ``iec_row``,
        ``low_frequency``, ``decay_factors`` (``A_long``, ``A_lat``), ``n_seeds`` and
        ``sigma_ms`` [m/s].
    """
    sig = wind.NORMAL_TURBULENCE.sigma(V)
    n_out, n_rec, k, df = fw._record(600.0, 1.0)
    lines = k * df
    ks = fw._kaimal_scale(V, wind.HUB_HEIGHT, lines, df)  # point: 10-min std sigma
    w = 1.0 - np.sinc(lines * fw.WINDOW_S) ** 2
    f = np.logspace(-4, np.log10(0.5), 300)
    lu = wind.kaimal_length_scale(wind.HUB_HEIGHT)
    # the IEC model over its 600-s periodic record: the sample std of every point is sigma
    n_i = 601
    li = np.arange(1, n_i // 2 + 1) / n_i
    iec_scale = 1.0 / float(np.sum(wind.kaimal_psd(li, 1.0, V, lu)) / n_i)
    theory = {
        "point": fw.point_psd(f, V, sig, kaimal_scale=ks),
        "kaimal": ks * wind.kaimal_psd(f, sig, V, lu),  # its Kaimal part
        "rotor": fw.rotor_psd(f, V, sig, kaimal_scale=ks),
        "farm_iec_row": (wind.farm_admittance(f, V) ** 2 * iec_scale
                         * wind.kaimal_psd(f, sig, V, lu)),
        "farm_row": fw.farm_average_psd(f, V, sig, layout="row", kaimal_scale=ks),
        "farm_compact": fw.farm_average_psd(f, V, sig, layout="compact", kaimal_scale=ks),
    }
    slopes = {key: fw.spectral_slope(f, s, BAND) for key, s in theory.items()}
    # the seeds' 600-s windows
    per: dict[str, Any] = {}
    for layout in ("compact", "row"):
        fa, ro, pgram, nb_along, nb_across = [], [], 0.0, [], []
        for s in range(n_seeds):
            fld = fw.farm_field(V, sig, 600.0, 1.0, s, layout=layout)
            fa.append(fld.farm.var())
            ro.append(fld.rotor.var(axis=0).mean())
            # Hann window: the rectangular one leaks the windows' trends over the band
            fp, p1 = signal.periodogram(fld.farm, fs=1.0, window="hann")
            pgram = pgram + p1
            if layout == "compact":
                nb_along.append(_neighbours(fld.rotor, 0, 5))
                nb_across.append(_neighbours(fld.rotor, 0, 1))
            else:
                nb_across.append(_neighbours(fld.rotor, 0, 1))
        pg = pgram / n_seeds
        per[layout] = {
            "farm_std_ms": float(np.sqrt(np.mean(fa))), "rotor_std_ms": float(np.sqrt(np.mean(ro))),
            "ratio": float(np.sqrt(np.mean(fa) / np.mean(ro))),
            "slope_seeds": fw.spectral_slope(fp[1:], pg[1:], BAND),
            "periodogram": (fp[1:], pg[1:]),
            "neighbours_across": {k_: float(np.mean([d[k_] for d in nb_across]))
                                  for k_ in nb_across[0]},
        }
        if nb_along:
            per[layout]["neighbours_along"] = {k_: float(np.mean([d[k_] for d in nb_along]))
                                               for k_ in nb_along[0]}
    # IEC on the row from theory over its record
    s_iec = wind.kaimal_psd(li, sig, V, lu) * iec_scale
    iec_ratio = float(np.sqrt(np.sum(wind.farm_admittance(li, V) ** 2 * s_iec)
                              / np.sum(wind.rotor_admittance(li, V) ** 2 * s_iec)))
    iec_rotor = float(np.sqrt(np.sum(wind.rotor_admittance(li, V) ** 2 * s_iec) / n_i))
    # the low-frequency level
    s_lf = ks * fw.lf_psd(lines, V, sig)
    s_k = ks * wind.kaimal_psd(lines, sig, V, lu)
    lf = {"A_LF_ms": fw.lf_amplitude(V, sig), "z_i_m": fw.Z_I, "level": fw.LF_LEVEL,
          "lf_share_of_point_10min_variance": float(np.sum(s_lf * w) / np.sum((s_lf + s_k) * w)),
          "point_10min_std_ms": float(np.sqrt(np.sum((s_lf + s_k) * w) * df)),
          "kaimal_part_10min_std_ms": float(np.sqrt(np.sum(s_k * w) * df)),
          "S_LF_over_S_Kaimal": {
              f"1/{int(round(1 / fq))} Hz": float(fw.lf_psd(fq, V, sig)
                                                  / wind.kaimal_psd(fq, sig, V, lu))
              for fq in (1 / 3600, 1 / 1000, 1 / 600, 1 / 60)}}
    a_long, a_lat = fw.decay_factors(V, sig)
    return {"theory_f": f, "theory": theory, "slopes": slopes, "per_layout": per,
            "iec_row": {"ratio": iec_ratio, "rotor_std_ms": iec_rotor,
                        "farm_std_ms": iec_ratio * iec_rotor},
            "low_frequency": lf, "decay_factors": {"A_long": a_long, "A_lat": a_lat},
            "n_seeds": n_seeds, "sigma_ms": sig}


def figure(res: dict[str, Any], path: Path) -> str:
    """The validation's figure: the farm-average spectra against their theory and the published slopes.

    Parameters
    ----------
    res : dict
        The numbers of :func:`analyse`.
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

    f, th = res["theory_f"], res["theory"]
    fig, ax = plt.subplots(figsize=(8.0, 5.4))
    ax.loglog(f, th["point"], "k-", lw=1.0, label="point: Kaimal + low-frequency term")
    ax.loglog(f, th["kaimal"], "k:", lw=1.0, label="point: its Kaimal part")
    ax.loglog(f, th["rotor"], color="0.45", lw=1.2, label="one rotor (disc admittance)")
    sl = res["slopes"]
    ax.loglog(f, th["farm_iec_row"], color="C0", lw=1.6,
              label=f"farm, IEC coherence, row (slope {sl['farm_iec_row']:.2f})")
    ax.loglog(f, th["farm_row"], color="C1", lw=1.4, ls="--",
              label=f"farm, farm-scale coherence, row (slope {sl['farm_row']:.2f})")
    ax.loglog(f, th["farm_compact"], color="C3", lw=1.8,
              label=f"farm, farm-scale coherence, compact (slope {sl['farm_compact']:.2f})")
    fp, pg = res["per_layout"]["compact"]["periodogram"]
    ax.loglog(fp, pg, color="C3", lw=0.6, alpha=0.5,
              label=f"  its {res['n_seeds']} seeds' 600-s windows (Hann periodogram)")
    # the published shape: slopes -5/3 and -2 over the band, from the compact farm at 1e-3
    f0, f1 = BAND
    s0 = float(np.interp(np.log(f0), np.log(f), th["farm_compact"]))
    fb = np.array([f0, f1])
    ax.fill_between(fb, s0 * (fb / f0) ** PUBLISHED_SLOPE[1], s0 * (fb / f0) ** PUBLISHED_SLOPE[0],
                    color="C2", alpha=0.25,
                    label="published farm shape: slope -5/3 to -2 (Bossuyt et al. 2017)")
    ax.axvspan(f0, f1, color="0.9", zorder=0)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("PSD [(m/s)²/Hz]")
    ax.set_ylim(1e-3, None)
    ax.set_title("Normal wind, 8.5 m/s: the 20-turbine farm average, IEC against farm-scale "
                 "coherence", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return save_figure(fig, path).name


def _jsonable(res: dict[str, Any]) -> dict[str, Any]:
    out = {k: v for k, v in res.items() if k not in ("theory_f", "theory")}
    out["per_layout"] = {k: {kk: vv for kk, vv in v.items() if kk != "periodogram"}
                         for k, v in res["per_layout"].items()}
    return out


def main(quick: bool = False, out: str | Path = "results") -> dict[str, Any]:
    """Run the validation and write ``<out>/farm_wind/summary.json`` and the figure.

    Parameters
    ----------
    quick : bool
        Fewer seeds (:data:`QUICK_SEEDS`).
    out : str or pathlib.Path
        The results folder.

    Returns
    -------
    dict
        The summary: the model's description, the band and published slope, the numbers of
        :func:`analyse`, ``figures`` and ``seconds``.
    """
    t0 = time.perf_counter()
    out = Path(out) / "farm_wind"
    out.mkdir(parents=True, exist_ok=True)
    # the fields' synthesis and spectra depend on the seeds and the code alone: this code's
    # earlier result is taken from the user cache of finished results
    from wtcontrol.runtime import results as stored

    seeds = QUICK_SEEDS if quick else SEEDS
    k = stored.key("farm_wind.analyse", seeds)
    res = stored.load("farm_wind", k)
    if res is stored.MISSING:
        res = analyse(seeds)
        stored.store("farm_wind", k, res)
    fig = figure(res, out / FIG)
    summary = {"study": "farm-scale wind model: validation", "quick": quick,
               "model": fw.describe("farm-scale"), "band_Hz": list(BAND),
               "published_slope": list(PUBLISHED_SLOPE), **_jsonable(res), "figures": [fig],
               "seconds": time.perf_counter() - t0}
    write_json_atomic(out / "summary.json", summary)
    return summary


def report_section(s: dict[str, Any]) -> str:
    """The farm wind's section of the reproduction report: the validation table and the figure.

    Parameters
    ----------
    s : dict
        The summary of :func:`main`.

    Returns
    -------
    str
        The section's Markdown.
    """
    from wtcontrol.report import figure_md

    sl, per, iec = s["slopes"], s["per_layout"], s["iec_row"]
    lo, hi = s["published_slope"]
    lf = s["low_frequency"]

    def inside(x: float) -> str:
        return "inside" if lo <= x <= hi else "outside"

    rows = [
        ("farm-average spectrum slope, 1e-3-1e-2 Hz", "-5/3 to -2 (Bossuyt et al. 2017)",
         f"compact {sl['farm_compact']:.2f} ({inside(sl['farm_compact'])}; seeds "
         f"{per['compact']['slope_seeds']:.2f}), row {sl['farm_row']:.2f}, IEC row "
         f"{sl['farm_iec_row']:.2f}, one rotor {sl['rotor']:.2f}"),
        ("farm-average / one-rotor std over 10 min", "1/sqrt(20) = 0.22 if independent",
         f"compact {per['compact']['ratio']:.2f} ({per['compact']['farm_std_ms']:.2f} of "
         f"{per['compact']['rotor_std_ms']:.2f} m/s), row {per['row']['ratio']:.2f}, IEC row "
         f"{iec['ratio']:.2f} ({iec['farm_std_ms']:.2f} of {iec['rotor_std_ms']:.2f} m/s)"),
        ("low-frequency level", "a term added to Kaimal for minutes to hours (Sørensen "
         "et al. 2008)",
         f"A_LF {lf['A_LF_ms']:.2f} m/s; S_LF/S_Kaimal "
         + ", ".join(f"{v:.2f} at {k}" for k, v in lf["S_LF_over_S_Kaimal"].items())
         + f"; {100 * lf['lf_share_of_point_10min_variance']:.0f} % of the point's 10-min "
           f"variance ({lf['point_10min_std_ms']:.2f} m/s = sigma_1; its Kaimal part "
           f"{lf['kaimal_part_10min_std_ms']:.2f})"),
        ("neighbours' correlation, compact, along the wind (7 D)", "→ 1 at low frequency",
         ", ".join(f"{v:.2f} ({k})" for k, v in per["compact"]["neighbours_along"].items())),
        ("neighbours' correlation, compact, across the wind (7 D)", "",
         ", ".join(f"{v:.2f} ({k})" for k, v in per["compact"]["neighbours_across"].items())),
        ("neighbours' correlation, row (5 D)", "",
         ", ".join(f"{v:.2f} ({k})" for k, v in per["row"]["neighbours_across"].items())),
    ]
    out = ["## The farm's wind: farm-scale model, validation", "",
           f"{s['model']}.  Decay factors at 8.5 m/s: A_long {s['decay_factors']['A_long']:.2f}, "
           f"A_lat {s['decay_factors']['A_lat']:.1f}.  {s['n_seeds']} seeds of 600 s.", "",
           "| quantity | published | ours |", "|---|---|---|"]
    out += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    out += ["", figure_md(f"farm_wind/{s['figures'][0]}",
                          "The farm-average spectrum: IEC coherence on the row against the "
                          "farm-scale coherence on the row and the compact layout, beside the "
                          "published slope range (shaded, over the band where the farm "
                          "averages)"), ""]
    return "\n".join(out)
