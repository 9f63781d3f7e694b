"""Linearised analysis of every regulator (thesis Ch. 3-4 and 6; Figs. 3.3, 3.6, 4.1-4.8).

For the island of Sec. 6.1 (22 % wind; the 36 % case of Sec. 6.5 as a check) with the wind
farm under MPPT, f-reg, P-reg and c-reg, over wind speed (partial load 6, 8 m/s; speed limit
9.6, 11 m/s; full load 13, 16 m/s) and pitch offset (-1, 0, 3.3, 6.0 deg, Sec. 6.3):

* operating points by ``control.find_operating_point`` from the analytic point, branch
  checked, neutral modes and limit kinks reported (:mod:`wtcontrol.analysis.linear`);
* the loops that matter, opened at a named signal: speed (at the power order P_ref,
  Fig. 3.3), pitch (at beta, Fig. 3.6), the regulator's own loop (f-reg/c-reg at the
  frequency into the regulator, P-reg/c-reg at the power measurement into the regulator and
  set point, Figs. 4.1-4.8) and the island frequency loop (f into every consumer);
* gain, phase and delay margins and peak sensitivity from the frequency response,
  cross-checked against ``control.stability_margins`` (disagreements listed);
* closed-loop modes with damping, frequency and participation; how they move with wind
  speed and pitch offset (dP/dbeta changes strongly along the power curve);
* root loci over k_fs, k_fp, k_ps, k_pp, the set-point gain and the speed and pitch PI
  gains from eig(A(k)), the chosen gains marked;
* linear against nonlinear: a wind step of +0.2 m/s and a load step of +2 MW at every point;
* tuning: the gains the thesis leaves open against the targets (phase margin >= 45 deg on
  the speed, pitch and regulator loops, worst damping >= 0.3 over the 22 % grid) and the
  trade-off with frequency performance (std of f in the normal wind at 3.3 deg, Sec. 6.4).

``main(quick=False, out="results/stability")`` writes ``<out>/stability.md``,
``<out>/stability.json`` and PNG figures into ``out`` directly.  ``regulators=[...]`` adds
users' own regulators (python-control systems or ``"module:factory"``) to the
grid, the margins tables, the Bode figures, the targets table and the 36 % check; the
root loci and trade-off sweeps stay on the thesis's gains.

Modules: :mod:`~wtcontrol.studies.stability.compute` (the grid, margins, cross-check, steps,
tuning, the worker processes' tasks), :mod:`~wtcontrol.studies.stability.figures` (Bode,
root loci, trends, steps, trade-off) and :mod:`~wtcontrol.studies.stability.report`
(``stability.md`` and the reproduction report's section); every public name is also
imported here.

Run: ``wtcontrol stability [--quick] [--out DIR]``; ``wtcontrol reproduce``
runs it with the other studies.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from wtcontrol.analysis import linear as wl
from wtcontrol.core.names import REGULATORS
from wtcontrol.core.params import PitchParams, RegulatorParams, SetPointParams, SpeedParams
from wtcontrol.plotting import save_figure
from wtcontrol.runtime.files import provenance, write_json_atomic, write_text_atomic

from .compute import (  # noqa: F401 - the study's names, re-exported
    CROSS_CHECK_POINTS,
    DC_W,
    DISAGREEMENT_KINDS,
    GRID_BETA0,
    GRID_V,
    GRID_W_MIN,
    LOCI,
    PREVIOUS_DEFAULTS,
    QUICK_BETA0,
    QUICK_V,
    STEP_MIN_PEAK,
    STEP_OUTPUTS,
    SWEEPS,
    TARGET_LOOPS,
    TARGETS,
    TUNED_KEYS,
    GridJobs,
    analyse_grid,
    disagreement_counts,
    disagreement_kind,
    file_label,
    frequency_stats,
    grid_row,
    island36,
    islands,
    job_task,
    locus_summary,
    operating_inputs,
    override_key,
    point_summary,
    rows_task,
    tuning_jobs,
    tuning_study,
)
from .figures import (  # noqa: F401
    BETA0_STYLE,
    GAIN_NAMES,
    LOOP_COLOURS,
    LOOP_STYLES,
    REG_COLOURS,
    STEP_PLOT,
    bode_figure,
    gain_label,
    locus_figure,
    step_figure,
    tradeoff_figure,
    trend_figure,
)
from .report import FIGURE_CAPTIONS, FINDINGS, markdown_report, report_section  # noqa: F401

__all__ = ["main", "default_workers", "report_section", "DISAGREEMENT_KINDS", "GRID_V",
           "GRID_BETA0", "REGULATORS", "TARGETS", "PREVIOUS_DEFAULTS", "TUNED_KEYS"]


def _specs(regulators) -> dict[str, Any]:
    """The regulator argument of ``build_island`` for each label a worker process can build
    (the thesis's four and ``"module:factory"`` names; a python-control object given here
    stays in this process)."""
    out = {reg: reg for reg in REGULATORS}
    for reg in regulators:
        if isinstance(reg, str):
            out[reg] = reg
    return out


def default_workers(quick: bool) -> int:
    """Worker processes for :func:`main`.

    Up to two for the full study (its operating points are independent), none for the quick
    one, where starting a worker process costs more than it saves.

    Parameters
    ----------
    quick : bool
        The quick study.

    Returns
    -------
    int
        1 (everything in this process) for the quick study, else ``min(2, cores)``.
    """
    import os

    return 1 if quick else max(1, min(2, os.cpu_count() or 1))


def main(quick: bool = False, out: str | Path = "results/stability",
         regulators=(), workers: int | None = None) -> dict[str, Any]:
    """Run the study; write ``<out>/stability.md``, ``<out>/stability.json`` and figures.

    Every process runs with one BLAS thread: the linear models are small (~35 states),
    where BLAS's threads cost more than they save, and the worker processes share the cores.

    Parameters
    ----------
    quick : bool
        The quick grid (:data:`~wtcontrol.studies.stability.compute.QUICK_V` x
        :data:`~wtcontrol.studies.stability.compute.QUICK_BETA0`), 60-s normal-wind runs,
        one root locus and one trade-off sweep, no 36 % check.
    out : str or pathlib.Path
        Output folder (created): the report, its JSON and the PNG figures go into it.
    regulators : sequence
        Users' own regulators (python-control systems or ``"module:factory"`` names),
        analysed beside the thesis's four.
    workers : int, optional
        Processes for the independent operating points (default :func:`default_workers`;
        1 runs everything in this process).

    Returns
    -------
    dict
        The study's result, as written to ``stability.json``: ``grid`` (one row per
        regulator and point), ``disagreements`` (with python-control), ``tuning``,
        ``island36``, ``loci``, ``defaults``, ``provenance`` and run times.
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        return _main(quick, Path(out), tuple(regulators),
                     default_workers(quick) if workers is None else int(workers))


def _main(quick: bool, out: Path, regulators: tuple, workers: int) -> dict[str, Any]:
    t0, c0 = time.perf_counter(), time.process_time()
    cpu_workers = 0.0
    out.mkdir(parents=True, exist_ok=True)
    asms = islands("22%", regulators)
    asms36 = None if quick else islands("36%", regulators)
    winds = QUICK_V if quick else GRID_V
    betas = QUICK_BETA0 if quick else GRID_BETA0
    dur = 60.0 if quick else 600.0
    sample = [(v, b) for v, b in CROSS_CHECK_POINTS if v in winds and b in betas]
    jobs = GridJobs(winds, betas, dur)
    specs = _specs(regulators) if workers > 1 else {}
    grid = [(reg, v, b0) for reg in asms for v in winds for b0 in betas]
    done: dict[tuple, tuple] = {}
    from wtcontrol.runtime.workers import process_pool, running

    futures: list = []
    pool = process_pool(workers) if specs else None
    # abandoned (an error, an interrupt): running() stops the workers at once
    with running(pool, cancel=True):
        if pool is not None:
            # the grid rows, one task per (regulator, wind speed), the cross-checked (slow)
            # ones first
            tasks = [(reg, v) for v in winds for reg in asms if reg in specs]
            tasks.sort(key=lambda t: not any(v == t[1] for v, _ in sample))
            for reg, v in tasks:
                pts = [(v, b0) for b0 in betas]
                futures.append(("rows", reg, pts, pool.submit(rows_task, specs[reg], reg, pts,
                                                              True, sample)))
            # the tuning and 36 % grids (the default 22 % grid is the rows' own)
            wanted = [(reg, "22%", prm) for reg, prm in tuning_jobs(asms, quick)]
            wanted += [(reg, "36%", {}) for reg in (asms36 or {})]
            seen = set()
            for reg, case, prm in wanted:
                a = asms[reg] if case == "22%" else asms36[reg]
                key = (reg, case, override_key(a, prm))
                if reg not in specs or key in seen:
                    continue
                seen.add(key)
                pts = [(v, b0) for v in winds for b0 in betas]
                if case == "22%" and not key[2]:
                    pts = []  # from the rows
                futures.append(("job", key, pts, pool.submit(job_task, specs[reg], case, prm,
                                                             pts, dur)))
        keep = {}
        for reg, v, b0 in grid:
            if reg not in specs:  # a user's python-control object: this process's
                done[(reg, v, b0)] = grid_row(asms[reg], reg, v, b0, True, (v, b0) in sample)
                keep[(reg, v, b0)] = done[(reg, v, b0)][3]
            elif (v, b0) in sample:  # for the Bode figures (the worker's row, to the bit)
                opp = wl.operating_point(asms[reg], operating_inputs(asms[reg], v),
                                         {"pitch_beta0": b0})
                keep[(reg, v, b0)] = wl.analyse_point(opp)
        res_figs = _figures_early(asms, keep, winds, betas, quick, out)
        for f in futures:
            kind, key, pts, fut = f
            val, cpu = fut.result()
            cpu_workers += cpu
            if kind == "rows":
                for (v, b0), r in zip(pts, val, strict=True):
                    done[(key, v, b0)] = (*r, None)
            else:
                jobs.points.setdefault(key, {}).update(val["points"])
                jobs.fstds[key] = val["fstd"]
    rows, disagreements = [], []
    for k in grid:
        row, dis, summ, _ = done[k]
        rows.append(row)
        disagreements += dis
        jobs.points.setdefault((k[0], "22%", ()), {})[(k[1], k[2])] = summ
    defaults = {**SpeedParams().to_params(), **PitchParams().to_params(),
                **RegulatorParams().to_params(), **SetPointParams().to_params()}
    res: dict[str, Any] = {
        "quick": quick, "grid": rows, "disagreements": disagreements,
        "n_loops_checked": sum(1 for r in rows if r["cross_checked"]
                               for v in r["loops"].values() if v),
        "cross_check_points": [list(p) for p in sample],
        "defaults": {k: defaults[k] for k in TUNED_KEYS},
        "provenance": provenance(),
        "regulators": list(asms),
        "workers": workers,
    }
    res["step_keys"] = sorted({k for r in rows for k in (r.get("steps") or {})})
    res["loci"] = res_figs["loci"]
    res["tuning"] = tuning_study(asms, quick, jobs)
    save_figure(tradeoff_figure(res["tuning"]), out / "tradeoff.png")
    save_figure(trend_figure(rows), out / "trends.png")
    res["island36"] = None if quick else island36(quick, regulators, jobs, asms36)
    res["runtime_s"] = time.perf_counter() - t0
    # CPU seconds of this process and of the workers' tasks (their start-up excluded)
    res["cpu_s"] = time.process_time() - c0 + cpu_workers
    write_text_atomic(out / "stability.md", markdown_report(res))
    write_json_atomic(out / "stability.json", res)
    return res


def _figures_early(asms, keep, winds, betas, quick: bool, out: Path) -> dict[str, Any]:
    """The figures that need no worker's result (Bode, steps, root loci), drawn while the
    workers run; the loci's summaries."""
    pts = [(v, b) for v, b in CROSS_CHECK_POINTS if v in winds and b in betas]
    pts = pts or [(winds[0], betas[-1])]
    for reg in asms:
        save_figure(bode_figure(keep, reg, [p for p in pts if (reg, *p) in keep],
                                f"Loop gains, {asms[reg].name}"),
                    out / f"bode_{file_label(reg)}.png")
    cases = [("f-reg", winds[0], betas[-1], "v", 0.2), ("f-reg", winds[0], betas[-1],
                                                         "P_load", 2.0)]
    save_figure(step_figure(asms, cases), out / "steps.png")
    loci = []
    for reg, key, point in (LOCI[1:2] if quick else LOCI):
        asm = asms[reg]
        chosen = float(asm.params[key])
        base = chosen if chosen > 0 else 1.0
        gains = base * np.logspace(-1.3, 1.0, 10 if quick else 60)
        fig, ev = locus_figure(asm, key, point, gains, chosen, PREVIOUS_DEFAULTS.get(key))
        save_figure(fig, out / f"locus_{key}.png")
        loci.append(locus_summary(asm, reg, key, point, gains, ev))
    return {"loci": loci}
