"""The ``wtcontrol`` command line.  No logic of its own: each subcommand calls a study or a
library function and turns input errors into a message and a non-zero exit code."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["main"]

from .core.errors import EXIT_INPUT, EXIT_MODEL, WtcontrolError

#: a file that is not there, not a folder, already there or not allowed: bad input too
_FILE_ERRORS = (FileNotFoundError, NotADirectoryError, FileExistsError, IsADirectoryError,
                PermissionError)


def _cmd_demo(args) -> int:
    from wtcontrol.studies.sec5_2_demo import main as demo

    s = demo(quick=args.quick, out=args.out)
    out = Path(args.out) / "sec5_2"
    print(f"Sec. 5.2 demonstration written to {out}/ (summary.json, figures)")
    print(f"  modified speed curve A = {[round(a, 6) for a in s['speed_curve_modified_A']]}")
    print(f"  c_p within 1 % of max up to {s['cp_within_1pct_of_max_up_to_wind_ms']:.2f} m/s; "
          f"c_p at 12 m/s {s['cp_steady_at_12_ms']:.4f}")
    print(f"  omega_ref = 1 pu from P_g = {s['omega_ref_reaches_1pu_at_power_pu']:.3f} pu; "
          f"9.6 m/s gives {s['steady_power_at_9_6_ms_MW']:.3f} MW")
    if s["shutdown_time_s"] is not None:
        print(f"  turbine shut down at t = {s['shutdown_time_s']:.1f} s (wind below cut-in)")
    return 0


def _cmd_reproduce(args) -> int:
    from wtcontrol.studies.reproduce import main as reproduce

    s = reproduce(quick=args.quick, out=args.out, workers=args.workers,
                  progress=not args.no_progress, fresh=args.fresh)
    c = s["claims_ch6"]
    print(f"report written to {Path(args.out) / 'report.md'} ({s['total_s']:.0f} s); "
          f"Chapter 6 validation claims holding in our model: {c['hold']} of {c['total']} "
          f"(and {c['calibrated']} calibrated, {c['consistency']} consistency rows, not counted)")
    return 0


def _cmd_simulate(args) -> int:
    import numpy as np

    from . import plotting
    from .runs.scenario import load_scenario, run_scenario
    from .runtime.files import write_frame_atomic, write_json_atomic

    sc = load_scenario(args.scenario)
    out = Path(args.out)
    r = run_scenario(sc, traces=True)
    res = r.pop("result")
    ext = "parquet" if args.format == "parquet" else "csv"
    write_frame_atomic(out / f"timeseries.{ext}", res.to_dataframe())
    r["scenario_file"] = str(args.scenario)
    r["versions"] = res.meta["versions"]
    write_json_atomic(out / "summary.json", r)
    for sig, label, name in (("f_Hz", "frequency [Hz]", "frequency.png"),
                             ("P_wind" if "P_wind" in res else "P_g", "wind power",
                              "power.png"),
                             ("beta", "pitch [deg]", "pitch.png")):
        if sig in res:
            plotting.save_figure(plotting.traces_figure({sc.name: res}, sig, label, sc.name),
                                 out / name)
    m = r["metrics"]
    if sc.system == "turbine":  # a lone turbine sees a fixed 50 Hz: no frequency to report
        grid = (f"rotor speed {np.min(res['omega']):.3f}-{np.max(res['omega']):.3f} pu, "
                f"pitch up to {np.max(res['beta']):.1f} deg")
    else:
        grid = (f"nadir {m['nadir_Hz']:.3f} Hz, {m['time_outside_49_9_50_1_s']:.0f} s outside "
                "49.9-50.1 Hz")
    print(f"{sc.name}: {res.summary_line()}; energy {m['energy_MWh']:.2f} MWh, {grid} "
          f"-> {out}/")
    return 0 if res.ok else EXIT_MODEL


def _cmd_stability(args) -> int:
    from wtcontrol.studies.stability import main as stability

    stability(quick=args.quick, out=args.out, regulators=args.regulator or ())
    print(f"stability report written to {Path(args.out) / 'stability.md'}")
    return 0


def _claims_line(claims) -> str:
    from .studies.claims import claim_counts

    c = claim_counts(claims)
    return (f"validation claims holding in our model: {c['hold']} of {c['total']} (and "
            f"{c['calibrated']} calibrated, {c['consistency']} consistency rows, not counted)")


def _write_section(out: str | Path, name: str, markdown: str) -> Path:
    """The study's section of the reproduction report as ``<out>/<name>`` (its figure links
    are relative to ``out``)."""
    from .runtime.files import write_text_atomic

    return write_text_atomic(Path(out) / name, markdown)


def _cmd_island(args) -> int:
    from wtcontrol.studies import ch6_island

    ev = ch6_island.main(quick=args.quick, out=args.out, workers=args.workers,
                         progress=not args.no_progress)
    md = _write_section(args.out, "island.md", ch6_island.report_section(ev))
    print(f"Chapter 6 studies written to {args.out}/ ({', '.join(sorted(ev['files']))}, "
          f"ch6_claims.json); the report section {md}")
    print(f"  {_claims_line(ev['claims'])}")
    return 0


def _cmd_statistics(args) -> int:
    from wtcontrol.studies import ch6_statistics

    s = ch6_statistics.main(quick=args.quick, out=args.out, workers=args.workers,
                            progress=not args.no_progress)
    md = _write_section(args.out, "statistics.md", ch6_statistics.report_section(s))
    print(f"Chapter 6 over {s['n_seeds']} wind series of each kind: {s['cases']} runs "
          f"({s['ran_now']} run now) in {s['wall_s']:.0f} s -> "
          f"{Path(args.out) / 'stats'}/summary.json; the report section {md}")
    print(f"  claims over the series: {s['verdict_counts']}")
    return 0


def _cmd_blackstart(args) -> int:
    from wtcontrol.studies import ch7_black_start

    s = ch7_black_start.main(quick=args.quick, out=args.out, load=args.load)["summary"]
    out = Path(args.out) / "ch7"
    print(f"Chapter 7 black start ({s['load']} load) written to {out}/ (summary.json, "
          f"report_section.md, {len(s['figures'])} figures)")
    print(f"  {_claims_line(s['claims'])}")
    return 0


def _cmd_wind_model(args) -> int:
    from wtcontrol.studies import wind_model

    s = wind_model.main(quick=args.quick, out=args.out)
    std = ", ".join(f"{k} {v:.3f}" for k, v in s["std_ms"].items())
    print(f"wind-model spectra written to {Path(args.out) / 'wind_model'}/ (spectra.png, "
          f"summary.json); standard deviations [m/s]: {std}")
    return 0


def _cmd_farm_wind(args) -> int:
    from wtcontrol.studies import farm_wind

    s = farm_wind.main(quick=args.quick, out=args.out)
    md = _write_section(args.out, "farm-wind.md", farm_wind.report_section(s))
    sl, (lo, hi) = s["slopes"], s["published_slope"]
    print(f"farm-scale wind validation ({s['n_seeds']} seeds) written to "
          f"{Path(args.out) / 'farm_wind'}/ (summary.json, {', '.join(s['figures'])}); the "
          f"report section {md}")
    print(f"  farm-average spectrum slope, compact farm {sl['farm_compact']:.2f} (published "
          f"{lo:.2f} to {hi:.2f}), IEC row {sl['farm_iec_row']:.2f}")
    return 0


#: the studies whose command only runs them and writes their report section: command ->
#: (module, what it is, its folder under --out, whether it runs on several processes)
_PLAIN_STUDIES = {
    "aggregation": ("wtcontrol.studies.ch6_farm", "aggregated against individual turbines",
                    "farm", False),
    "statements": ("wtcontrol.studies.ch8_statements", "the Chapter 8 statements", "ch8",
                   True),
    "effort": ("wtcontrol.studies.equal_effort", "the regulators at equal control effort",
               "effort", True),
}


def _cmd_plain_study(args) -> int:
    import importlib

    modname, what, folder, parallel = _PLAIN_STUDIES[args.command]
    mod = importlib.import_module(modname)
    kw = {"workers": args.workers, "progress": not args.no_progress} if parallel else {}
    res = mod.main(quick=args.quick, out=args.out, **kw)
    md = _write_section(args.out, f"{args.command}.md", mod.report_section(res))
    figs = f", {len(res['figures'])} figures" if res.get("figures") else ""
    print(f"{what} written to {Path(args.out) / folder}/ (summary.json{figs}); the report "
          f"section {md}")
    if "claims" in res:
        print(f"  {_claims_line(res['claims'])}")
    return 0


def _cmd_diagrams(args) -> int:
    from .diagrams import write_all

    files = write_all(args.out)
    print(f"{len(files) if files else 'all'} diagrams written to {args.out}/")
    return 0


def _cmd_sweep(args) -> int:
    from .runs.sweep import main as sweep_main

    return int(sweep_main(args) or 0)


def _cmd_robustness(args) -> int:
    from wtcontrol.studies.robustness import main as robustness

    r = robustness(quick=args.quick, out=args.out, workers=args.workers,
                   progress=not args.no_progress, scheduler=args.scheduler,
                   points=args.points, seeds=args.seeds, duration=args.duration,
                   design=args.design)
    out = Path(args.out) / "robustness"
    counts: dict[str, int] = {}
    for c in r["claims"]:
        v = c["v_verdict"]
        v = v if v in ("robust", "does not hold", "depends on the series") else "depends on X"
        counts[v] = counts.get(v, 0) + 1
    print(f"robustness map: {len(r['design'])} points x {r['pairs']} seed pairs, {r['cases']} "
          f"runs ({r['ran_now']} run now) in {r['wall_s']:.0f} s -> {out}/summary.json, "
          f"{out}/robustness.md, {out}/robustness.html")
    print(f"  claims: {counts}")
    cr = r["crossover"]
    if cr["n"]:
        print(f"  crossover wind share (f-reg beats P-reg above it): median {cr['median']:.1%} "
              f"[5-95 %: {cr['p5']:.1%}-{cr['p95']:.1%}], thesis ~{cr['thesis']:.0%}")
    est, comp = r["full_estimate"], r["full_estimate_components"]
    from wtcontrol.studies.robustness import duration_text

    print(f"  the full map would take about {duration_text(comp['wall_s'])} on "
          f"{comp['cores']} cores from the measured costs "
          "(wtcontrol.studies.robustness.MEASURED_COSTS; python benchmarks/bench_robustness.py "
          "measures them)"
          + (f"; scaled from this run's wall times: {duration_text(est['wall_s'])}" if est
             else ""))
    return 0


def _cmd_gridcode(args) -> int:
    from .gridcode.cli import main as gridcode

    return gridcode(args)


def _version() -> str:
    from . import __version__
    from .runtime.cache import fingerprint

    return f"wtcontrol {__version__} (source fingerprint {fingerprint()})"


def _check_out(args) -> None:
    """``--out`` must name a folder (or nothing yet): a file there is an input error."""
    out = getattr(args, "out", None)
    if out is None:
        return
    p = Path(out)
    for q in (p, *p.parents):
        if q.exists() and not q.is_dir():
            raise NotADirectoryError(f"--out {out}: {q} is a file, not a folder; give a folder "
                                     "for the results")
        if q.exists():
            break


def _positive_int(text: str) -> int:
    """An argparse type: an integer of at least 1 (a bad value exits 2 with its message)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{n} is not a positive number of processes")
    return n


def _study_arguments(parser: argparse.ArgumentParser, quick: str, workers: bool = False) -> None:
    """A study's options: ``--out`` (default ``results/``), ``--quick`` and, for a study that
    runs on several processes, ``--workers`` and ``--no-progress`` (as ``reproduce``'s)."""
    parser.add_argument("--out", default="results", help="output folder (default: results/)")
    parser.add_argument("--quick", action="store_true", help=f"{quick} (for tests)")
    if workers:
        parser.add_argument("--workers", type=_positive_int, default=None,
                            help="parallel processes (default: all cores)")
        parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="wtcontrol",
        description="Wind-turbine frequency control and power smoothing in island grids "
                    "(reproduction and extension of a 2012 Chalmers MSc thesis).")
    p.add_argument("--version", action="version", version=_version())
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    d = sub.add_parser("demo", help="Sec. 5.2: the modified speed controller from above "
                       "rated wind down to cut-in (Figs. 3.5, 5.1, 5.2)")
    d.add_argument("--out", default="results", help="output folder (default: results/)")
    d.add_argument("--quick", action="store_true", help="a 400-s run (for tests)")
    d.set_defaults(func=_cmd_demo)

    r = sub.add_parser("reproduce", help="every study of the thesis; writes DIR/report.md "
                       "with each table beside ours and each claim judged")
    r.add_argument("--out", default="results", help="output folder (default: results/)")
    r.add_argument("--quick", action="store_true", help="short runs (for tests and CI)")
    r.add_argument("--workers", type=int, default=None, help="parallel processes "
                   "(default: all cores)")
    r.add_argument("--no-progress", action="store_true", help="no progress bar and no per-stage log lines")
    r.add_argument("--fresh", action="store_true", help="compute every case again (ignore the "
                   "user cache of finished case results)")
    r.set_defaults(func=_cmd_reproduce)

    s = sub.add_parser("simulate", help="run one scenario TOML file; writes the time series, "
                       "summary.json and plots")
    s.add_argument("scenario", help="scenario TOML file (see wtcontrol.runs.scenario)")
    s.add_argument("--out", default="results/simulate", help="output folder")
    s.add_argument("--format", choices=("csv", "parquet"), default="csv",
                   help="time-series file format (default csv)")
    s.set_defaults(func=_cmd_simulate)

    st = sub.add_parser("stability", help="linearised analysis of every regulator: margins, "
                        "root loci, Bode; writes DIR/stability.md and stability.json")
    st.add_argument("--out", default="results/stability", help="output folder")
    st.add_argument("--regulator", action="append", metavar="MODULE:FACTORY",
                    help="a user's regulator to analyse beside the thesis's four (repeatable)")
    st.add_argument("--quick", action="store_true", help="fewer operating points")
    st.set_defaults(func=_cmd_stability)

    rb = sub.add_parser("robustness", help="the robustness map: which thesis conclusions "
                        "hold over the parameters it left open, the crossover wind share, the "
                        "least deloading band; resumable")
    rb.add_argument("--out", default="results", help="output folder; writes "
                    "DIR/robustness/ (summary.json, robustness.md, robustness.html, the "
                    "figures; default: results/)")
    rb.add_argument("--quick", action="store_true", help="4 points x 2 seed pairs of 120 s")
    rb.add_argument("--points", type=int, default=None, metavar="N",
                    help="N design points (Latin hypercube unless --design) instead of "
                         "the full map's 200; with --design saltelli, N base samples "
                         "(N x 8 points)")
    rb.add_argument("--design", choices=("lhs", "sobol", "saltelli"), default=None,
                    help="design: Latin hypercube (default), scrambled Sobol sequence, or "
                         "SALib's Saltelli sample (Sobol total indices as well)")
    rb.add_argument("--seeds", type=int, default=None, metavar="M",
                    help="M seed pairs per point (default 20; quick 2)")
    rb.add_argument("--duration", type=float, default=None, metavar="S",
                    help="run length [s] (default 600; quick 120)")
    from .runs.sweep import add_run_arguments

    add_run_arguments(rb)
    rb.set_defaults(func=_cmd_robustness)
    i = sub.add_parser("island", help="Chapter 6: the farm in the island of six hydro units "
                       "(Secs. 6.3-6.6, Figs. 4.6, 6.3-6.15, Tables 6.2-6.3), each claim judged; "
                       "writes DIR/sec6_3/ ... DIR/fig4_6/, ch6_claims.json and island.md")
    _study_arguments(i, "150-s runs instead of 600 s", workers=True)
    i.set_defaults(func=_cmd_island)

    sa = sub.add_parser("statistics", help="Chapter 6 over many wind series: each claim's "
                        "share of series, the Pareto front and the least deloading (Sec. 8.1); "
                        "writes DIR/stats/ and statistics.md; resumable")
    _study_arguments(sa, "4 series of 120 s per case instead of 50 of 600 s", workers=True)
    sa.set_defaults(func=_cmd_statistics)

    b = sub.add_parser("blackstart", help="Chapter 7: black start with an induction-motor "
                       "load (Secs. 7.2.1-7.2.4, Figs. 7.2-7.7) and the least pitch offset; "
                       "writes DIR/ch7/")
    _study_arguments(b, "200-s runs, a coarser offset search and fewer ensemble seeds")
    b.add_argument("--load", default="constant-torque", metavar="TYPE",
                   help="motor load: constant-torque (the thesis's, default) or fan "
                        "(torque ~ speed squared)")
    b.set_defaults(func=_cmd_blackstart)

    wm = sub.add_parser("wind-model", help="the IEC wind model's spectra: the coherent field "
                        "against the cheap rotor and farm filters (Sec. 3.9); writes "
                        "DIR/wind_model/")
    _study_arguments(wm, "3 seeds instead of 10")
    wm.set_defaults(func=_cmd_wind_model)

    fw = sub.add_parser("farm-wind", help="the farm-scale wind model validated against the "
                        "published farm spectrum slope and low-frequency level; writes "
                        "DIR/farm_wind/ and farm-wind.md")
    _study_arguments(fw, "fewer seeds")
    fw.set_defaults(func=_cmd_farm_wind)

    for name, what in (
            ("aggregation", "Secs. 3.3, 8.1: the aggregated farm against its 20 individual "
             "turbines on the same coherent wind fields; writes DIR/farm/ and aggregation.md"),
            ("statements", "Ch. 8: four statements no Chapter 6 run judges (P-reg's "
             "wrong-way push, load steps, f-reg without its pitch input, the pitch system's "
             "share), each judged; writes DIR/ch8/ and statements.md"),
            ("effort", "the regulators compared at equal control effort beside the thesis's "
             "gains (Secs. 4.3, 6.4.1); writes DIR/effort/ and effort.md")):
        ps = sub.add_parser(name, help=what)
        _study_arguments(ps, "the reference seed only, 120 s" if name == "aggregation"
                         else "150-s runs instead of 600 s", workers=_PLAIN_STUDIES[name][3])
        ps.set_defaults(func=_cmd_plain_study)

    from .gridcode.cli import add_arguments as _gridcode_args

    gc = sub.add_parser("gridcode", help="does the farm qualify? Nordic FCR-N / FCR-D / FFR "
                        "prequalification and RfG frequency tests, simulated and linearised")
    _gridcode_args(gc)
    gc.set_defaults(func=_cmd_gridcode)
    g = sub.add_parser("diagrams", help="regenerate the block diagrams from the code")
    g.add_argument("--out", default="diagrams", help="output folder (default: diagrams/)")
    g.set_defaults(func=_cmd_diagrams)

    try:
        from .runs.sweep import add_arguments as _sweep_args
    except ModuleNotFoundError as exc:
        if exc.name != "wtcontrol.runs.sweep":
            raise
    else:
        w = sub.add_parser("sweep", help="run the product of the factors of a sweep TOML "
                           "file (locally on all cores, or on a Dask cluster); resumable")
        _sweep_args(w)
        w.set_defaults(func=_cmd_sweep)
    return p


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread (``kill``, a batch system's time limit), so that
    a command stops as on Ctrl-C: its worker processes are stopped
    (:func:`wtcontrol.runtime.workers.terminate`) and no partial result file is left."""


def _on_sigterm(signum, frame):
    raise Terminated()


def main(argv: list[str] | None = None) -> int:
    """Run the ``wtcontrol`` command line and return its exit status.

    An error of the project is printed and gives its class's exit code
    (:data:`~wtcontrol.core.errors.EXIT_INPUT` 2 for bad input,
    :data:`~wtcontrol.core.errors.EXIT_MODEL` 3 for a failed model); a missing or unwritable
    file gives 2; an interrupt stops every worker and gives 130 (143 on SIGTERM), leaving no
    partial result files.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 on success.
    """
    import signal
    import threading

    parser = build_parser()
    args = parser.parse_args(argv)
    main_thread = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGTERM, _on_sigterm) if main_thread else None
    try:
        _check_out(args)
        return int(args.func(args) or 0)
    except KeyboardInterrupt as exc:  # first: the next clause imports (an interrupted
        # import would turn into its error)
        from .runtime.workers import terminate_all

        if main_thread:  # a second SIGTERM does not cut the clean-up short
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
        terminate_all()  # wherever it arrived: no worker outlives the command
        how = "terminated" if isinstance(exc, Terminated) else "interrupted"
        print(f"wtcontrol {args.command}: {how}; no partial result files were left",
              file=sys.stderr)
        return 143 if isinstance(exc, Terminated) else 130
    except WtcontrolError as exc:  # every error of the project; its class says the status
        print(f"wtcontrol {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except _FILE_ERRORS as exc:
        print(f"wtcontrol {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, old)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
