"""Aggregated against individual turbines (thesis Sec. 3.3, Ch. 8).

The thesis runs its 60 MW farm as one aggregated turbine (Sec. 3.3) and names individual
turbines as future work (Ch. 8).  This study runs both on the same coherent wind fields:
the individual farm (``build_island(farm="individual")``, 20 turbines) gets each turbine's
rotor-effective wind, the aggregated farm their mean (the series the rest of Chapter 6
uses).  Cases: MPPT at "0°" and f-reg, P-reg, c-reg at 3.3° (the set-up of Sec. 6.4,
Table 6.3), 22 % island, normal wind, 600 s; seeds :func:`seeds` (the normal reference
seed and the first two other candidates: 3 seeds, 24 runs, ~1-2.5 s per individual run on
this 2-core machine).  Quick mode: the reference seed only, the first 120 s of its field.

Per run: frequency std [mHz], nadir [Hz], wind energy [MWh] and pitch travel [deg per
turbine: the aggregated turbine's sum |Δβ|, the individual farm's mean over its turbines].
Shown as the median over the seeds of each farm, and the largest individual − aggregated
difference over the seeds.  No verdict: the thesis makes no claim about it; this is a test
of its modelling choice.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from wtcontrol.core.names import REGULATOR_LABELS
from wtcontrol.runtime.files import write_json_atomic

DURATION = 600.0  #: [s] as the rest of Chapter 6
QUICK_DURATION = 120.0  #: [s]
CASES = (("mppt", "0°"), ("f-reg", "3.3°"), ("p-reg", "3.3°"), ("c-reg", "3.3°"))
LABEL = REGULATOR_LABELS
METRICS = {  # key: (column, unit, format)
    "f_std_mHz": ("f std", "mHz", "{:.0f}"),
    "nadir_Hz": ("nadir", "Hz", "{:.3f}"),
    "energy_MWh": ("energy", "MWh", "{:.3f}"),
    "pitch_travel_deg": ("pitch travel", "deg/turbine", "{:.1f}"),
}


def seeds(quick: bool = False) -> list[int]:
    """The wind seeds of the comparison: the normal reference seed and two other candidates.

    Parameters
    ----------
    quick : bool
        The reference seed only.

    Returns
    -------
    list of int
        The seeds, the reference first.
    """
    from wtcontrol.models.wind import REFERENCE_SEEDS, SEED_CANDIDATES

    ref = REFERENCE_SEEDS["normal"]
    if quick:
        return [ref]
    return [ref] + [s for s in SEED_CANDIDATES["normal"] if s != ref][:2]


def _metrics(res, betas: list[str]) -> dict[str, float]:
    from wtcontrol.analysis import metrics

    t = res.t
    f = res["f_Hz"]
    return {"f_std_mHz": metrics.std(f) * 1e3, "nadir_Hz": metrics.nadir(t, f)[0],
            "energy_MWh": metrics.energy_mwh(t, res["P_wind"]),
            "pitch_travel_deg": float(np.mean([metrics.pitch_travel(t, res[b])
                                               for b in betas]))}


def run_case(reg: str, offset: str, seed: int, duration: float) -> dict[str, dict]:
    """Both farms, aggregated and individual, under one regulator on one seed's coherent field.

    Parameters
    ----------
    reg : str
        The regulator (``"mppt"``, ``"f-reg"``, ``"p-reg"``, ``"c-reg"``).
    offset : str
        The thesis offset's name (``"0°"``, ``"3.3°"``: :data:`~wtcontrol.runs.scenario.THESIS_OFFSETS`).
    seed : int
        The wind seed of the farm's 600-s coherent field.
    duration : float
        The run's length [s].

    Returns
    -------
    dict of str to dict
        Per farm (``"aggregated"``, ``"individual"``): ``status``, ``events``,
        ``f_std_mHz``, ``nadir_Hz``, ``energy_MWh`` and ``pitch_travel_deg`` (per turbine).
    """
    from wtcontrol.models.island import build_island, island_inputs
    from wtcontrol.models.wind import turbine_winds
    from wtcontrol.runs.scenario import THESIS_OFFSETS
    from wtcontrol.simulation.run import simulate

    field = turbine_winds("normal", seed, DURATION)  # the 600-s field (cached), run shorter
    params = {"pitch_beta0": float(THESIS_OFFSETS[offset])}
    out = {}
    for farm in ("aggregated", "individual"):
        asm = build_island(regulator=reg, farm=farm)
        res = simulate(asm, island_inputs(asm, field), duration, params=params)
        n = asm.meta["n_turbines"]
        betas = ["beta"] if farm == "aggregated" else [f"t{k}_beta" for k in range(1, n + 1)]
        out[farm] = {"status": res.status, "events": res.events, **_metrics(res, betas)}
    return out


def _key(reg: str, offset: str, seed: int, duration: float) -> str:
    from wtcontrol.runtime import results as stored

    return stored.key("ch6_farm.run_case", reg, offset, int(seed), float(duration))


def _stored_case(reg: str, offset: str, seed: int, duration: float,
                 started: dict | None = None) -> dict[str, dict]:
    """:func:`run_case`, or its result this code computed before (the user cache of
    finished results, :mod:`wtcontrol.runtime.results`: the inputs are these four), or
    the one :func:`start` began."""
    from wtcontrol.runtime import results as stored

    k = _key(reg, offset, seed, duration)
    got = (started or {}).get((reg, offset, int(seed)), stored.MISSING)
    if got is not stored.MISSING and not hasattr(got, "result"):
        stored.tally("ch6_farm", cached=1)  # read from the cache by start()
        return got
    if got is not stored.MISSING:  # running in a worker since start()
        got = got.result()
    else:
        got = stored.load("ch6_farm", k)
        if got is not stored.MISSING:
            return got
        got = run_case(reg, offset, seed, duration)
    stored.store("ch6_farm", k, got)
    return got


def start(pool, quick: bool = False, which: str = "all") -> dict[tuple, Any]:
    """The comparison's runs begun in ``pool``, before :func:`main` needs them.

    For ``wtcontrol reproduce``'s shared workers: 12 runs of one core each (with the
    individual farm) that would otherwise run one after the other.

    Each regulator's first seed goes before any second seed (on a cold cache two workers
    compile two systems, not one twice).  The runs in the user cache are read here (and
    counted by :func:`main`).  On a cold cache nearly all of a first seed's run is the
    compile of its two systems and a later seed's a fraction of a second, so
    ``wtcontrol reproduce`` begins the first seed (``which="first"``) with its first tasks
    and the others (``which="rest"``) once the first seed's systems are compiled: a later
    seed started beside the first of its regulator would only wait for that compile.

    Parameters
    ----------
    pool : concurrent.futures.Executor
        Where the runs go.
    quick : bool
        The quick comparison.
    which : {"all", "first", "rest"}
        Every seed's runs, the first seed's, or the other seeds'.

    Returns
    -------
    dict
        ``(regulator, offset, seed)`` to the kept result or the future of the run; pass it
        to :func:`main` as ``started`` (the dicts of ``"first"`` and ``"rest"`` merged).

    Raises
    ------
    ValueError
        If ``which`` is none of the three.
    """
    from wtcontrol.runtime import results as stored

    if which not in ("all", "first", "rest"):
        raise ValueError(f"which must be 'all', 'first' or 'rest', got {which!r}")
    dur = QUICK_DURATION if quick else DURATION
    out: dict[tuple, Any] = {}
    sd = seeds(quick)
    for s in {"all": sd, "first": sd[:1], "rest": sd[1:]}[which]:
        for reg, off in CASES:
            got = stored.load("ch6_farm", _key(reg, off, s, dur), count=False)
            out[(reg, off, int(s))] = (pool.submit(run_case, reg, off, s, dur)
                                       if got is stored.MISSING else got)
    return out


def main(quick: bool = False, out: str | Path = "results", started: dict | None = None,
         **_: Any) -> dict[str, Any]:
    """Run the comparison and write ``<out>/farm/summary.json``.

    Parameters
    ----------
    quick : bool
        The reference seed only, 120 s.
    out : str or pathlib.Path
        The results folder.
    started : dict, optional
        The runs :func:`start` began (the same ``quick``); the others run here.
    **_ : Any
        Options of other studies, ignored.

    Returns
    -------
    dict
        ``quick``, ``seeds``, ``duration_s``, ``n_turbines``, ``table`` (per case and metric
        the median of each farm over the seeds and the largest individual - aggregated
        difference), ``runs``, ``failures`` and ``wall_s``.
    """
    t0 = time.perf_counter()
    sd = seeds(quick)
    dur = QUICK_DURATION if quick else DURATION
    runs: dict[str, dict[int, dict]] = {}
    for reg, off in CASES:
        lab = f"{LABEL[reg]} {off}"
        runs[lab] = {s: _stored_case(reg, off, s, dur, started) for s in sd}
    table = {}
    for lab, by_seed in runs.items():
        row = {}
        for m in METRICS:
            a = [by_seed[s]["aggregated"][m] for s in sd]
            i = [by_seed[s]["individual"][m] for s in sd]
            d = [y - x for x, y in zip(a, i, strict=True)]
            row[m] = {"aggregated": float(np.median(a)), "individual": float(np.median(i)),
                      "largest_difference": float(d[int(np.argmax(np.abs(d)))])}
        table[lab] = row
    status = {f"{lab} seed {s} {farm}": r[farm]["status"] for lab, by_seed in runs.items()
              for s, r in by_seed.items() for farm in r if r[farm]["status"] != "ok"}
    res = {"quick": quick, "seeds": sd, "duration_s": dur, "n_turbines": 20, "table": table,
           "runs": {lab: {str(s): r for s, r in by.items()} for lab, by in runs.items()},
           "failures": status, "wall_s": time.perf_counter() - t0}
    write_json_atomic(Path(out) / "farm" / "summary.json", res)
    return res


def report_section(res: dict[str, Any]) -> str:
    """The comparison's section of the reproduction report, as Markdown.

    Parameters
    ----------
    res : dict
        The summary of :func:`main`.

    Returns
    -------
    str
        The section's Markdown.
    """
    n, sd = res["n_turbines"], res["seeds"]
    L = ["## Aggregated against individual turbines (Sec. 3.3, Ch. 8)", ""]
    if res["quick"]:
        L += [f"*Quick mode: {len(sd)} seed of {res['duration_s']:.0f} s; the full study uses "
              f"3 seeds of {DURATION:.0f} s.*", ""]
    L += [f"The same coherent wind fields drive both farms: {n} individual turbines "
          "(`build_island(farm=\"individual\")`, each with its own speed and pitch "
          "controllers and regulator; f-reg and c-reg read the island frequency, the P-reg "
          "set point follows each turbine's own power), each on its own rotor-effective wind, "
          "and the aggregated turbine of Sec. 3.3 on their mean.  22 % island, normal wind, "
          f"{len(sd)} seed(s) ({', '.join(map(str, sd))}), {res['duration_s']:.0f} s, "
          f"{res['wall_s']:.0f} s of runs.  Entries: median over the seeds, aggregated / "
          "individual, and the largest individual − aggregated difference over the seeds.  "
          "Pitch travel is per turbine (sum of |Δβ|; the individual farm's mean over its "
          "turbines).  No thesis claim is judged here: the thesis did not run individual "
          "turbines.", ""]
    L += ["| case | " + " | ".join(f"{c} [{u}]" for c, u, _ in METRICS.values()) + " |",
          "|---|" + "---|" * len(METRICS)]
    for lab, row in res["table"].items():
        cells = []
        for m, (_, _, fmt) in METRICS.items():
            r = row[m]
            cells.append(f"{fmt.format(r['aggregated'])} / {fmt.format(r['individual'])} "
                         f"({r['largest_difference']:+.3g})")
        L.append(f"| {lab} | " + " | ".join(cells) + " |")
    if res["failures"]:
        L += ["", "Runs that failed: " + ", ".join(f"{k}: {v}" for k, v in
                                                   res["failures"].items())]
    return "\n".join(L) + "\n"
