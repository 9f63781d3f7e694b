"""The whole reproduction: every study, one report.

Runs the Sec. 5.2 demonstration, the Chapter 6 studies, the stability report (if the
linear-analysis module is installed), the Chapter 7 black start and the statistical
Chapter 6 (if present), and writes ``<out>/report.md``: each thesis table beside ours, each
claim with holds / does not hold, and every figure the studies write beside the table or
claim it supports, with a caption; and ``<out>/report.html``, the same page with the figures
inlined (one self-contained file, :mod:`wtcontrol.report`).  Each study also has its folder with a
``summary.json``.  The robustness map runs in its quick version, unless a full map made by
this code is in ``<out>/robustness/`` (:func:`wtcontrol.studies.robustness.for_reproduce`).
"""

from __future__ import annotations

import importlib
import os
import time
from pathlib import Path
from typing import Any

from wtcontrol.report import figure_md, write_report
from wtcontrol.runtime.files import provenance_line, write_json_atomic
from wtcontrol.runtime.progress import stage

HEADER = """# wtcontrol reproduction report

Reproduction of *A New Wind Turbine Control Method to Smooth Power Generation* (Chalmers
MSc thesis, 2012) with {provenance}.

Our wind series are synthetic (IEC 61400-1 turbulence, pyconturb coherent farm field, seeded;
see "Wind and calibration"), not the thesis's measured series, and several parameters the
thesis leaves open (regulator gains, filters, inertia) are our choices, each with its source
in `wtcontrol/core/params.py` and `wtcontrol/models/island.py`.  So the numbers differ from the thesis's;
each claim is judged by the stated rule and reported as it comes out.  One number is
calibrated to the thesis (below); claims that follow from it are calibrations, not results.

"""


#: the Sec. 5.2 figures and what each supports in the table above it
SEC5_2_FIGURES = {
    "fig_3_5_default_speed_curve.png":
        "Fig. 3.5 — the default speed curve ω_ref(P_g) of Sec. 3.6.1 (the second row's "
        "coefficients A).",
    "fig_5_1_modified_speed_curve.png":
        "Fig. 5.1 — the modified speed curve of Sec. 5.1 (first row): ω_ref reaches 1.0 pu "
        "from about 0.5 pu power (fifth row).",
    "fig_6_2_cp_curves.png":
        "Fig. 6.2 — the c_p(λ, β) surface; its maximum at β = 0 is the c_p held up to about "
        "9 m/s and the 0.42 at 12 m/s (third and fourth rows).",
    "fig_5_2_demonstration.png":
        "Fig. 5.2 — the demonstration run: wind, rotor speed, power and pitch; the return to "
        "rated speed and the shutdown below cut-in are the timing rows.",
}


def calibration_section() -> str:
    """The report's section on the wind's source and turbulence and the one calibration.

    Returns
    -------
    str
        The section's Markdown: the wind model and its TI, and the calibration's knob,
        anchor and value found (:mod:`wtcontrol.analysis.calibration`).
    """
    from wtcontrol.analysis import calibration
    from wtcontrol.models import wind
    from wtcontrol.models.wind import farm_scale

    lines = [
        "## Wind and calibration",
        "",
        f"- Normal wind: {wind.NORMAL_TURBULENCE.describe(8.5)}.",
        f"- Extreme wind: {wind.EXTREME_TURBULENCE.describe(10.25)}.",
        f"- Field: {farm_scale.describe()}; reference series: the seed whose MPPT 0° nadir is "
        "the 50-seed "
        f"median, the upper of the two middle seeds (normal {wind.REFERENCE_SEEDS['normal']}, "
        f"extreme {wind.REFERENCE_SEEDS['extreme']}).",
        f"- {calibration.describe()}",
        f"- {zero_offset_note()}",
        "",
    ]
    return "\n".join(lines)


def zero_offset_note() -> str:
    """Why the thesis's "0°" runs as beta0 = -1°, as a note for the report.

    Its default controller (Sec. 3.7) with the pitch floored at beta_min = 0°, so the blades
    stay at the c_p optimum (beta = 0 on our surface, which falls monotonically with beta)
    until the speed PI asks for more than +1° (above rated wind).

    Returns
    -------
    str
        The note's Markdown, with the surface's c_p maxima at 0, 0.5 and 1°.
    """
    from wtcontrol.core.params import PitchParams
    from wtcontrol.models.aero import analytic_surface

    surf = analytic_surface()
    cp = {b: surf.maximum(b)[0] for b in (0.0, 0.5, 1.0)}
    return ("\"0°\" is β0 = −1°: the thesis's default pitch controller (Sec. 3.7: \"β0 is set "
            "to -1.  However, ... this does not mean that the blades have an actual pitch angle "
            "of -1°, since the pitch angle minimum limit β_min = 0°\"); ours has β_min = "
            f"{PitchParams().beta_min:g}°.  The c_p "
            "surface's optimum is at β = 0 (it falls monotonically with β: c_p,max "
            + ", ".join(f"{v:.4f} at {b:g}°" for b, v in cp.items())
            + "), so the −1° is not an optimum but a margin: the blades stay at 0° until the "
            "speed PI asks for more than +1° (above rated wind).")


def _sec5_2_section(s: dict[str, Any]) -> str:
    th = s["thesis"]
    rows = [
        ("modified speed-curve coefficients A (Sec. 5.1)", str(th["modified_A"]),
         str([round(a, 6) for a in s["speed_curve_modified_A"]]),
         all(abs(a - b) < 1e-5 for a, b in zip(s["speed_curve_modified_A"], th["modified_A"],
                                               strict=True))),
        ("default speed-curve coefficients A (Sec. 3.6.1)", str(th["default_A"]),
         str([round(a, 6) for a in s["speed_curve_default_A"]]),
         all(abs(a - b) < 1e-5 for a, b in zip(s["speed_curve_default_A"], th["default_A"],
                                               strict=True))),
        ("c_p held at its maximum up to about 9 m/s", "≈ 9 m/s",
         f"within 1 % up to {s['cp_within_1pct_of_max_up_to_wind_ms']:.2f} m/s",
         8.5 <= s["cp_within_1pct_of_max_up_to_wind_ms"] <= 10.0),
        ("c_p at 12 m/s about 0.42", "≈ 0.42", f"{s['cp_steady_at_12_ms']:.4f}",
         abs(s["cp_steady_at_12_ms"] - 0.42) < 0.01),
        ("reference speed 1.0 pu from about 0.5 pu power", "≈ 0.5 pu",
         f"{s['omega_ref_reaches_1pu_at_power_pu']:.3f} pu",
         abs(s["omega_ref_reaches_1pu_at_power_pu"] - 0.5) < 0.05),
        ("rated speed reached at about 220 s with about 0.5 pu power", "≈ 220 s, 0.5 pu",
         (f"{s['rated_speed_regained_time_s']:.0f} s, "
          f"{s['power_when_rated_speed_regained_pu']:.2f} pu")
         if s["rated_speed_regained_time_s"] else "not reached",
         bool(s["rated_speed_regained_time_s"])
         and abs(s["rated_speed_regained_time_s"] - 220) < 30),
        ("turbine shuts down before 1200 s at cut-in 2 m/s", "< 1200 s",
         f"{s['shutdown_time_s']:.0f} s" if s["shutdown_time_s"] else "no shutdown",
         s["shutdown_time_s"] is not None and s["shutdown_time_s"] < 1200),
        ("1.83 MW at a constant 9.6 m/s, one turbine (Sec. 7.2)", "1.83 MW",
         f"{s['steady_power_at_9_6_ms_MW']:.3f} MW",
         abs(s["steady_power_at_9_6_ms_MW"] - 1.83) < 0.005),
    ]
    out = ["## Sec. 5.2: the modified speed controller", ""]
    if s.get("quick"):
        out += ["*Quick mode: the demonstration run is cut at 400 s.*", ""]
    out += ["The demonstration wind series (`wtcontrol.models.wind.demo_series`) was designed from "
            "the thesis's description of Fig. 5.2 (13 m/s, dip, rise through 9 m/s at about "
            "220 s, 11 → 12 m/s at about 370 s, steps down to below cut-in), so the timing "
            "rows below check the controller, not an independent prediction.", "",
            "| claim | thesis | ours | holds |", "|---|---|---|---|"]
    out += [f"| {a} | {b} | {c} | {'holds' if d else '**does not hold**'} |"
            for a, b, c, d in rows]
    out += [""]
    for name, caption in SEC5_2_FIGURES.items():
        if name in s.get("figures", ()):
            out.append(figure_md(f"sec5_2/{name}", caption))
    return "\n".join(out) + "\n"


def _optional(modname: str):
    try:
        return importlib.import_module(modname)
    except ModuleNotFoundError as exc:
        if exc.name != modname:
            raise
        return None


#: the optional studies, in the report's order
OPTIONAL = (("farm_wind", "wtcontrol.studies.farm_wind"),
            ("farm", "wtcontrol.studies.ch6_farm"),
            ("ch8", "wtcontrol.studies.ch8_statements"),
            ("effort", "wtcontrol.studies.equal_effort"),
            ("stats", "wtcontrol.studies.ch6_statistics"),
            ("stability", "wtcontrol.studies.stability"),
            ("ch7", "wtcontrol.studies.ch7_black_start"),
            ("robustness", "wtcontrol.studies.robustness"))
#: single-core studies that run as one task each on the shared workers (beside the other
#: studies, from the start of the run), when more than one worker may run; their progress
#: lines and report sections keep the order above.  The aggregation study's runs go to the
#: shared workers one by one instead (:func:`wtcontrol.studies.ch6_farm.start`).
SIDE = ("ch7",)


def _cache_use(before: dict[str, dict[str, int]]) -> dict[str, int]:
    """The results taken from the cache and computed since ``before``
    (:func:`wtcontrol.runtime.results.counts`), summed over their kinds."""
    from wtcontrol.plotting import FIGURE_KIND
    from wtcontrol.runtime import results as stored

    now = stored.counts()
    return {what: sum(v[what] - before.get(k, {}).get(what, 0) for k, v in now.items()
                      if k != FIGURE_KIND)
            for what in ("cached", "computed")}


def cache_note(use: dict[str, int]) -> str:
    """The stage line's words for its results reused from the cache ("" if none counted).

    Parameters
    ----------
    use : dict of str to int
        ``cached`` and ``computed`` (:func:`_cache_use`).

    Returns
    -------
    str
        ``"27 of 27 results from the cache"``, or ``""`` when the stage counted none.
    """
    total = use["cached"] + use["computed"]
    return f"{use['cached']} of {total} results from the cache" if total else ""


#: the optional studies whose whole result -- their return value and the files in their own
#: folder -- is kept in the user cache of finished results
#: (:func:`wtcontrol.runtime.results.cached_folder`; the Sec. 5.2 demonstration and the
#: grid-code section too), with the inputs of their key besides ``quick`` (the stability
#: study records its number of worker processes)
WHOLE = {"stability": lambda mod, quick: (mod.default_workers(quick),),
         "ch7": lambda mod, quick: ()}


def _study(name: str, mod, quick: bool, out: Path) -> dict[str, Any]:
    """One optional study's result: run, or with its files from the cache (:data:`WHOLE`)."""
    if name not in WHOLE:
        return mod.main(quick=quick, out=out)
    from wtcontrol.runtime import results as stored

    root = out / name
    call = (lambda: mod.main(quick=quick, out=root)) if name == "stability" else \
        (lambda: mod.main(quick=quick, out=out))
    return stored.cached_folder(name, stored.key(name, quick, *WHOLE[name](mod, quick)), root,
                                call)


def _side_study(modname: str, quick: bool, out: Path, fresh: bool = False
                ) -> tuple[dict[str, Any], float, dict[str, int]]:
    from contextlib import nullcontext

    from wtcontrol.runtime import results as stored

    mod = importlib.import_module(modname)
    name = next(n for n, m in OPTIONAL if m == modname)
    t = time.perf_counter()
    before = stored.counts()
    with stored.disabled() if fresh else nullcontext():
        res = _study(name, mod, quick, out)
    return res, time.perf_counter() - t, _cache_use(before)


def _side_published(out: Path, fresh: bool = False) -> dict[str, Any] | None:
    # the published robustness map's figures (single-core drawing, ~4 s)
    from contextlib import nullcontext

    from wtcontrol.runtime import results as stored
    from wtcontrol.studies.robustness import published_for_report

    with stored.disabled() if fresh else nullcontext():
        return published_for_report(out)


def main(quick: bool = False, out: str | Path = "results", workers: int | None = None,
         progress: bool = True, fresh: bool = False) -> dict[str, Any]:
    """Run all studies and write ``<out>/report.md``, ``<out>/report.html`` and ``reproduce.json``.

    Parameters
    ----------
    quick : bool
        Every study in its quick mode.
    out : str or pathlib.Path
        The results folder.
    workers : int, optional
        Processes the studies use (default: all cores).
    progress : bool
        Show per-stage lines and progress bars.
    fresh : bool
        Compute every case again: no result is taken from the user cache of finished
        cases (:mod:`wtcontrol.runtime.results`) and none is kept there.  Without it, the
        cases this code ran before (the same inputs, the same source fingerprint) take
        their results from it -- the same results -- and the report says how many.

    Returns
    -------
    dict
        What ran: ``quick``, ``timings_s`` per study, ``total_s``, ``ran`` (study to whether
        it ran), ``from_cache`` (study to its results taken from the cache and computed),
        ``claims_ch6`` (:func:`~wtcontrol.studies.ch6_island.claim_counts`) and the
        studies' further entries.
    """
    from contextlib import nullcontext

    from wtcontrol.runtime import results as stored

    with stored.disabled() if fresh else nullcontext():
        return _run(quick, Path(out), workers, progress, fresh)


def _run(quick: bool, out: Path, workers: int | None, progress: bool,
         fresh: bool) -> dict[str, Any]:
    from wtcontrol.runtime.workers import running, shared_pool, shared_view

    n_workers = workers if workers is not None else (os.cpu_count() or 1)
    side: dict[str, Any] = {}
    if n_workers > 1:
        # on a cold cache: the shared integrator compiled once, by a helper started before
        # the workers, which wait for it (not compiled by each worker that starts a study
        # before this process's first simulation: wtcontrol.runtime.precompile)
        from wtcontrol.runtime import precompile

        precompile.start("bs23")
    # the studies share one pool of workers (not one each: ~2 s per start); the single-core
    # studies and the aggregation study's runs are its first tasks, so both cores are busy
    # from the start of the run; the view is stopped at once if the run fails or is
    # interrupted (its tasks would go on writing into ``out``)
    with shared_pool(n_workers):
        view = shared_view()
        with running(view, wait=False, cancel=True) as pool:
            if pool is not None:
                side = {name: pool.submit(_side_study, modname, quick, out, fresh)
                        for name, modname in OPTIONAL
                        if name in SIDE and _optional(modname) is not None}
                farm = _optional("wtcontrol.studies.ch6_farm")
                if farm is not None:  # its other seeds after the Ch. 6 stage (_main)
                    side["farm_started"] = farm.start(pool, quick, which="first")
                    side["farm_rest"] = lambda: side["farm_started"].update(
                        farm.start(pool, quick, which="rest"))
                if _optional("wtcontrol.studies.robustness") is not None:
                    side["robustness_published"] = pool.submit(_side_published, out, fresh)
                side["ahead"] = lambda: _ahead(pool, side, quick, out, fresh)
            return _main(quick, out, workers, progress, side)


def _ahead(pool, side: dict[str, Any], quick: bool, out: Path, fresh: bool) -> None:
    """Queue later stages' work behind the Chapter 6 cases, for the workers while this
    process draws their figures and runs the calibration and the next stages: the
    stability study's compiles (its linearisation, block kernels and frequency responses,
    :func:`wtcontrol.studies.stability.compute.warm_task`), which its processes would
    otherwise each compile when it starts, one core waiting for the linearisation's; the
    grid-code section (:func:`_side_gridcode`), which needs no other study, so that it
    runs on a worker rather than in this process near the end with the workers idle; and
    the answer's capacity cells' c-reg turbine's output grid (:func:`_warm_turbine`).  The
    warm-ups' results are not needed: the stages load what they compiled, or compile it
    themselves."""
    if _optional("wtcontrol.studies.stability") is not None:
        from wtcontrol.studies.stability.compute import warm_task

        pool.submit(warm_task)
    side["gridcode"] = pool.submit(_side_gridcode, quick, out, fresh)
    pool.submit(_warm_turbine, "c-reg")


def _gridcode(quick: bool, out: Path, workers: int | None) -> str:
    from wtcontrol.gridcode.report import reproduce_section
    from wtcontrol.runtime import results as stored

    md, _ = stored.cached_folder("gridcode", stored.key("gridcode", quick), out / "gridcode",
                                 lambda: reproduce_section(out, quick=quick, workers=workers))
    return md


def _side_gridcode(quick: bool, out: Path, fresh: bool
                   ) -> tuple[str, float, dict[str, int]]:
    # the grid-code section on a shared worker (its capacity table's cells in that process)
    from contextlib import nullcontext

    from wtcontrol.runtime import results as stored
    from wtcontrol.runtime.workers import in_worker

    in_worker()
    t = time.perf_counter()
    before = stored.counts()
    with stored.disabled() if fresh else nullcontext():
        md = _gridcode(quick, out, None)
    return md, time.perf_counter() - t, _cache_use(before)


def _warm_turbine(regulator: str) -> None:
    # one short run of the grid-code farm's turbine compiles its output grid into the cache
    from wtcontrol.gridcode.farm import Farm
    from wtcontrol.runtime.workers import in_worker

    in_worker()
    Farm(None, regulator).simulate(1.0, 2.0)


def _note(*parts: str) -> str:
    return "; ".join(p for p in parts if p)


def _main(quick: bool, out: Path, workers: int | None, progress: bool,
          side: dict[str, Any]) -> dict[str, Any]:
    from wtcontrol.runtime import results as stored
    from wtcontrol.studies import ch6_island, sec5_2_demo

    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    cached: dict[str, dict[str, int]] = {}  # each stage's results from the cache / computed
    sections = [HEADER.format(provenance=provenance_line()), calibration_section()]

    with stage("sec5_2 (Sec. 5.2 demonstration)", progress) as st:
        before = stored.counts()
        s52 = stored.cached_folder("sec5_2", stored.key("sec5_2", quick), out / "sec5_2",
                                   lambda: sec5_2_demo.main(quick=quick, out=out))
        cached["sec5_2"] = _cache_use(before)
        st.note = cache_note(cached["sec5_2"])
    timings["sec5_2"] = st.seconds
    sections.append(_sec5_2_section(s52))

    with stage("ch6 (Ch. 6 island studies)", progress) as st:
        before = stored.counts()
        ev6 = ch6_island.main(quick=quick, out=out, workers=workers, progress=progress,
                              meanwhile=side.get("ahead"))
        counts = ch6_island.claim_counts(ev6["claims"])
        cached["ch6"] = _cache_use(before)
        st.note = _note(f"{counts['hold']} of {counts['total']} validation claims hold",
                        cache_note(cached["ch6"]))
    timings["ch6"] = st.seconds
    sections.append(ch6_island.report_section(ev6))
    if "farm_rest" in side:  # the first seed's systems are compiled by now
        side["farm_rest"]()

    ran = {"sec5_2": True, "ch6": True}
    results: dict[str, Any] = {}  # the optional studies' results, for the answer
    extra: dict[str, Any] = {}  # counts of the optional studies
    for name, modname in OPTIONAL:
        mod = _optional(modname)
        ran[name] = mod is not None
        if mod is None:
            continue
        t = time.perf_counter()
        with stage(f"{name} ({modname})", progress) as st:  # one line when piped
            before = stored.counts()
            if name in side:  # ran in the side process: collect it (its error is raised)
                res, st.ran_for, cached[name] = side[name].result()
                st.note = _note("beside the other studies", cache_note(cached[name]))
            else:
                if hasattr(mod, "for_reproduce"):  # the robustness map: its quick version
                    pub = side.get("robustness_published")
                    res = mod.for_reproduce(out=out, workers=workers,
                                            published_full=None if pub is None
                                            else pub.result())
                elif name == "farm":
                    res = mod.main(quick=quick, out=out, started=side.get("farm_started"))
                else:
                    res = _study(name, mod, quick, out)
                cached[name] = _cache_use(before)
                st.note = cache_note(cached[name])
        timings[name] = st.ran_for if name in side else time.perf_counter() - t
        results[name] = res
        if hasattr(mod, "report_section"):
            sections.append(mod.report_section(res))
        if name == "ch7":
            extra["claims_ch7"] = ch6_island.claim_counts(res["summary"]["claims"])
        if name == "ch8":
            extra["claims_ch8"] = ch6_island.claim_counts(res["claims"])
    # the grid-code prequalification of the thesis's farm (wtcontrol.gridcode)
    with stage("gridcode (FCR-D up prequalification, wtcontrol.gridcode)", progress) as st:
        if "gridcode" in side:  # on a shared worker since the Ch. 6 stage (_ahead)
            gc_md, st.ran_for, cached["gridcode"] = side["gridcode"].result()
            st.note = _note("beside the other studies", cache_note(cached["gridcode"]))
        else:
            before = stored.counts()
            gc_md = _gridcode(quick, out, workers)
            cached["gridcode"] = _cache_use(before)
            st.note = cache_note(cached["gridcode"])
    timings["gridcode"] = st.ran_for if "gridcode" in side else st.seconds
    ran["gridcode"] = True
    sections.append(gc_md)
    # the answer opens the report (after its header): least deloading per regulator and
    # criterion, from the statistics and the robustness map
    from wtcontrol.studies import answer

    with stage("answer (least deloading, cost and grid-code capacity)", progress) as st:
        before = stored.counts()
        sections.insert(1, answer.for_report(results, out, workers=workers))
        cached["answer"] = _cache_use(before)
        st.note = cache_note(cached["answer"])
    timings["answer"] = st.seconds
    ran["answer"] = True
    total = time.perf_counter() - t0
    sections.append(run_section(timings, cached, total, quick))
    write_report(out, "\n".join(sections))
    summary = {"quick": quick, "timings_s": timings, "total_s": total, "ran": ran,
               "from_cache": cached,
               "claims_ch6": ch6_island.claim_counts(ev6["claims"]), **extra}
    write_json_atomic(out / "reproduce.json", summary)
    return summary


def run_section(timings: dict[str, float], cached: dict[str, dict[str, int]], total: float,
                quick: bool) -> str:
    """The report's last section: each stage's wall time and its results from the cache.

    Parameters
    ----------
    timings : dict of str to float
        Wall time of each stage [s].
    cached : dict of str to dict of str to int
        Each stage's results taken from the user cache of finished cases and computed
        (``cached``, ``computed``).
    total : float
        Wall time of the whole run [s].
    quick : bool
        Whether every study ran in its quick mode.

    Returns
    -------
    str
        The section's Markdown.
    """
    lines = ["## Run", ""]
    for k, v in timings.items():
        note = cache_note(cached.get(k, {"cached": 0, "computed": 0}))
        lines.append(f"- {k}: {v:.1f} s" + (f" ({note})" if note else ""))
    lines.append(f"- total: {total:.1f} s{' (quick mode)' if quick else ''}")
    n_cached = sum(c["cached"] for c in cached.values())
    if n_cached:
        lines += ["", f"{n_cached} case results came from the user cache of finished cases: "
                  "computed before by this same code (source fingerprint above) with the same "
                  "inputs, so equal to a new run's (`wtcontrol reproduce --fresh` computes "
                  "every case again)."]
    return "\n".join(lines) + "\n"
