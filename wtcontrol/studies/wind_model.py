"""The wind model's spectra: coherent field against the cheap filters.

Compares, for the normal kind (8.5 m/s, :data:`wtcontrol.models.wind.NORMAL_TURBULENCE`), the power
spectra of

* the point wind (Kaimal, IEC 61400-1),
* one turbine's rotor-effective wind: the coherent field (pyconturb, mean over 12 disc points)
  and the cheap path (point Kaimal through the fitted rotor filter),
* the farm-average wind: the coherent field (mean of 20 rotors) and the cheap path (through
  the fitted rotor and farm filters),

with the theory lines |F|^2 S(f) of :func:`wtcontrol.models.wind.rotor_admittance` and
:func:`wtcontrol.models.wind.farm_admittance`.  Writes ``<out>/wind_model/spectra.png`` and
``summary.json`` (standard deviations and the fitted filter parameters).  Quick mode: 3 seeds.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from scipy import signal

from wtcontrol.models import wind
from wtcontrol.plotting import save_figure
from wtcontrol.runtime.files import write_json_atomic


def spectra(n_seeds: int = 10, v: float = 8.5, nperseg: int = 128) -> dict[str, Any]:
    """Welch spectra of the point, rotor and farm winds averaged over seeds, and the theory lines.

    Parameters
    ----------
    n_seeds : int
        Seeds 0 to n_seeds - 1.
    v : float
        The mean wind [m/s] (default 8.5, the normal kind's).
    nperseg : int
        Welch's segment length [samples at 1 Hz].

    Returns
    -------
    dict
        ``f`` [Hz]; the spectra [m^2/s^2/Hz] ``point``, ``rotor_theory``, ``farm_theory``,
        ``rotor_coherent``, ``farm_coherent``, ``rotor_filter`` and ``farm_filter``; and
        ``std``, the standard deviations [m/s].
    """
    sig = wind.NORMAL_TURBULENCE.sigma(v)
    flds = [wind.coherent_field(v, sig, 600.0, 1.0, s) for s in range(n_seeds)]
    cheap_r = [wind.synthesise("normal", s, farm=False, method="filter", band=None,
                               model="iec") for s in range(n_seeds)]
    cheap_f = [wind.synthesise("normal", s, method="filter", band=None, model="iec")
               for s in range(n_seeds)]

    def w(x):
        return signal.welch(x, fs=1.0, nperseg=nperseg)

    f = w(flds[0].farm)[0]
    n = 601
    lines = np.arange(1, n // 2 + 1) / n
    lu = wind.kaimal_length_scale(wind.HUB_HEIGHT)
    scale = 1.0 / float(np.sum(wind.kaimal_psd(lines, 1.0, v, lu)) / n)
    s_pt = wind.kaimal_psd(f, sig, v, lu) * scale
    return {
        "f": f,
        "point": s_pt,
        "rotor_theory": wind.rotor_admittance(f, v) ** 2 * s_pt,
        "farm_theory": wind.farm_admittance(f, v) ** 2 * s_pt,
        "rotor_coherent": np.mean([w(fl.rotor[:, i])[1] for fl in flds for i in range(20)], 0),
        "farm_coherent": np.mean([w(fl.farm)[1] for fl in flds], 0),
        "rotor_filter": np.mean([w(s.v)[1] for s in cheap_r], 0),
        "farm_filter": np.mean([w(s.v)[1] for s in cheap_f], 0),
        "std": {
            "point": sig,
            "rotor_coherent": float(np.mean([fl.rotor.std(axis=0).mean() for fl in flds])),
            "rotor_filter": float(np.mean([s.std for s in cheap_r])),
            "farm_coherent": float(np.mean([fl.farm.std() for fl in flds])),
            "farm_filter": float(np.mean([s.std for s in cheap_f])),
        },
    }


def spectra_figure(sp: dict[str, Any]):
    """The figure of :func:`spectra`: rotor and farm spectra against their theory lines.

    Parameters
    ----------
    sp : dict
        The spectra (:func:`spectra`).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    f = sp["f"][1:]
    ax.loglog(f, sp["point"][1:], "k-", lw=1, label="point: Kaimal (IEC 61400-1)")
    for key, col in (("rotor", "C0"), ("farm", "C3")):
        ax.loglog(f, sp[f"{key}_theory"][1:], color=col, ls=":", lw=1.5,
                  label=f"{key}: |F|² S, IEC coherence")
        ax.loglog(f, sp[f"{key}_coherent"][1:], color=col, lw=1.8,
                  label=f"{key}: coherent field (pyconturb)")
        ax.loglog(f, sp[f"{key}_filter"][1:], color=col, ls="--", lw=1.2,
                  label=f"{key}: fitted filter (cheap path)")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("PSD [(m/s)²/Hz]")
    ax.set_title("Normal wind, 8.5 m/s: one rotor and the 20-turbine farm")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def main(quick: bool = False, out: str | Path = "results") -> dict[str, Any]:
    """Write the spectra figure and summary into ``<out>/wind_model/``.

    Parameters
    ----------
    quick : bool
        3 seeds instead of 10.
    out : str or pathlib.Path
        The results folder.

    Returns
    -------
    dict
        ``quick``, ``turbulence``, ``std_ms``, the fitted ``rotor_filter`` and
        ``farm_filter`` parameters and ``figures``.
    """
    out = Path(out) / "wind_model"
    out.mkdir(parents=True, exist_ok=True)
    sp = spectra(3 if quick else 10)
    save_figure(spectra_figure(sp), out / "spectra.png")
    summary = {
        "quick": quick,
        "turbulence": wind.NORMAL_TURBULENCE.describe(8.5),
        "std_ms": sp["std"],
        "rotor_filter": dict(zip(("k_r", "tau_s"), wind.rotor_filter_params(8.5), strict=True)),
        "farm_filter": dict(zip(("k_0", "g", "tau_s"), wind.farm_filter_params(8.5),
                                strict=True)),
        "figures": ["spectra.png"],
    }
    write_json_atomic(out / "summary.json", summary)
    return summary
