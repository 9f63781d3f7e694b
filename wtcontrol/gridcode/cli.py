"""``wtcontrol gridcode``: one product's prequalification test of a farm, and the capacity
table.  The command line's logic lives here; ``wtcontrol/cli.py`` only registers it.

Exit codes: 0 when the test ran (whether or not the farm passes: that is the result, in
the table), 2 for bad input (unknown product, capacity above the headroom, wind below
cut-in, a regulator that does not read the frequency, a bad scenario key), 3 when a
simulation of the test failed (a stall, a solver failure).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

__all__ = ["add_arguments", "main", "load_gridcode_scenario", "SCENARIO_KEYS"]

PRODUCT_NAMES = ("fcr-d-up", "fcr-d-down", "fcr-n", "ffr", "lfsm-o", "lfsm-u", "fsm")

#: keys of a gridcode scenario file (TOML), with what each is
SCENARIO_KEYS = {
    "name": "a title for the report",
    "product": f"one of {', '.join(PRODUCT_NAMES)}",
    "regulator": "f-reg, c-reg or module:factory (a user's regulator reading f)",
    "wind": "a speed [m/s], 'turbulent:V[:SEED]' or a wind CSV file (the farm average)",
    "deload": "pitch offset beta0 [deg]",
    "capacity": "capacity to test [MW] (default: the largest that passes)",
    "turbine": "a turbine TOML file or a shipped turbine's name (default: the thesis farm)",
    "ffr_option": "FFR activation frequency: 49.7, 49.6 or 49.5 Hz",
    "endurance": "true: the endurance variant of the FCR-N / FCR-D test",
    "table": "true, or a table {winds = [...], deloads = [...], regulators = [...], "
             "products = [...]}: also the capacity table",
    "fcr": "a table of FcrEdition fields to change (e.g. t_fme = 0.5)",
    "rfg": "a table of RfgParams fields: the national RfG parameters",
    "params": "a table of model parameter overrides by prefixed name (reg_k_fp = 300)",
    "description": "free text",
}


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``wtcontrol gridcode`` to a parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The parser (the ``gridcode`` subcommand's).
    """
    p.add_argument("--product", choices=PRODUCT_NAMES, default=None,
                   help="the product to test (required here or in --scenario)")
    p.add_argument("--scenario", metavar="FILE", default=None,
                   help="a TOML file with the keys of wtcontrol.gridcode.cli.SCENARIO_KEYS; "
                        "the options below override it")
    p.add_argument("--regulator", default=None, help="f-reg (default), c-reg or "
                   "module:factory; P-reg and MPPT do not read the frequency (an error)")
    p.add_argument("--wind", default=None, help="wind speed [m/s] (default 12), "
                   "turbulent:V[:SEED], or a wind CSV file")
    p.add_argument("--deload", type=float, default=None,
                   help="pitch offset beta0 [deg] (default 3.3)")
    p.add_argument("--capacity", type=float, default=None, help="capacity to test [MW] "
                   "(default: the largest that passes every requirement; above the "
                   "headroom is an error)")
    p.add_argument("--turbine", default=None, help="turbine TOML file or shipped name "
                   "(e.g. IEA-15-240-RWT); default the thesis's 60 MW farm")
    p.add_argument("--ffr-option", type=float, default=None,
                   help="FFR activation frequency 49.7 (default), 49.6 or 49.5 Hz")
    p.add_argument("--rfg", action="append", default=None, metavar="KEY=VALUE",
                   help="a national RfG parameter (wtcontrol.gridcode.RfgParams), "
                        "repeatable: --rfg lfsm_o_droop=0.04")
    p.add_argument("--t-fme", type=float, default=None,
                   help="T_FME of the frequency-measurement model [s] (default 1)")
    p.add_argument("--endurance", action="store_true", default=None,
                   help="the endurance variant of the FCR-N / FCR-D test")
    p.add_argument("--table", action="store_true", default=None,
                   help="also the capacity table over wind 6-16 m/s x deloading 0-8 deg "
                        "for f-reg and c-reg (and a user's --regulator)")
    p.add_argument("--quick", action="store_true",
                   help="four sine periods, the main test condition, a coarse table")
    p.add_argument("--format", choices=("csv", "parquet"), default="csv",
                   help="time-series file format (default csv)")
    p.add_argument("--workers", type=int, default=None,
                   help="processes for the capacity table (default: all cores)")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar and no per-stage lines")
    p.add_argument("--out", default="results/gridcode", help="output folder")


def load_gridcode_scenario(path: str | Path) -> dict[str, Any]:
    """Read a gridcode scenario file (TOML), its keys checked against :data:`SCENARIO_KEYS`.

    Relative paths of ``turbine`` and ``wind`` are taken from the file's folder.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.

    Returns
    -------
    dict
        The scenario's keys and values.

    Raises
    ------
    GridcodeError
        If a key is unknown (the message names it and the file), ``fcr``, ``rfg`` or
        ``params`` is not a table, ``table`` has an unknown key, or the product is unknown.
    ParameterError
        If the file cannot be read as TOML.
    """
    from ..core.params import read_toml
    from ..models.turbine import shipped_turbines
    from .editions import GridcodeError

    p = Path(path)
    data = read_toml(p)
    unknown = sorted(set(data) - set(SCENARIO_KEYS))
    if unknown:
        raise GridcodeError(f"{p}: unknown key(s) {unknown}; allowed: "
                            f"{', '.join(sorted(SCENARIO_KEYS))}")
    for key in ("fcr", "rfg", "params"):
        if key in data and not isinstance(data[key], dict):
            raise GridcodeError(f"{p}: {key} must be a table ([{key}])")
    if isinstance(data.get("table"), dict):
        bad = sorted(set(data["table"]) - {"winds", "deloads", "regulators", "products"})
        if bad:
            raise GridcodeError(f"{p} [table]: unknown key(s) {bad}; allowed winds, "
                                "deloads, regulators, products")
    for key in ("turbine", "wind"):
        v = data.get(key)
        if isinstance(v, str) and not Path(v).is_absolute():
            cand = p.parent / v
            if cand.exists() and not (key == "turbine" and v in shipped_turbines()):
                data[key] = str(cand)
    if "product" in data and data["product"] not in PRODUCT_NAMES:
        raise GridcodeError(f"{p}: product = {data['product']!r}; choose one of "
                            f"{', '.join(PRODUCT_NAMES)}")
    return data


def _rfg_pairs(items) -> dict[str, float]:
    from .editions import GridcodeError

    out = {}
    for it in items or ():
        if "=" not in it:
            raise GridcodeError(f"--rfg {it!r}: write KEY=VALUE, e.g. lfsm_o_droop=0.04")
        k, v = it.split("=", 1)
        try:
            out[k.strip()] = float(v)
        except ValueError:
            raise GridcodeError(f"--rfg {it!r}: {v!r} is not a number") from None
    return out


def _text_table(q) -> str:
    import textwrap

    rows = [("condition", "requirement", "what", "value", "limit", "unit", "verdict")]
    for r in q.requirements:
        verdict = "(shown)" if r.informative else ("pass" if r.passed else "FAIL")
        rows.append((r.condition, r.key, textwrap.shorten(r.what, 64, placeholder=" ..."),
                     f"{r.value:.4g}", f"{r.relation} {r.limit:.4g}", r.unit, verdict))
    widths = [max(len(x[i]) for x in rows) for i in range(len(rows[0]))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True))
                     for row in rows)


def main(args) -> int:
    """Run ``wtcontrol gridcode``: one product's tests, their report and, if asked, the capacity table.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of :func:`add_arguments`.

    Returns
    -------
    int
        The exit code: 0, or 3 if a test run failed.

    Raises
    ------
    GridcodeError
        If no product is given, or an option or scenario value cannot be used.
    """
    from ..runtime import progress as prog
    from .capacity import DELOADS, WINDS, capacity_table, choose_capacity
    from .editions import FcrEdition, GridcodeError, RfgParams, product
    from .farm import Farm
    from .qualify import qualify
    from .report import write_product, write_table

    sc: dict[str, Any] = load_gridcode_scenario(args.scenario) if args.scenario else {}
    name = args.product or sc.get("product")
    if name is None:
        raise GridcodeError("no product: give --product (one of "
                            f"{', '.join(PRODUCT_NAMES)}) or product = ... in --scenario")
    prod = product(name)
    regulator = args.regulator or sc.get("regulator", "f-reg")
    wind = args.wind if args.wind is not None else sc.get("wind", 12.0)
    beta0 = args.deload if args.deload is not None else float(sc.get("deload", 3.3))
    capacity = args.capacity if args.capacity is not None else sc.get("capacity")
    turbine = args.turbine or sc.get("turbine")
    endurance = bool(args.endurance if args.endurance is not None else
                     sc.get("endurance", False))
    fcr_kw = dict(sc.get("fcr", {}))
    if args.t_fme is not None:
        fcr_kw["t_fme"] = args.t_fme
    ed = FcrEdition.from_mapping({**FcrEdition().as_dict(), **fcr_kw}, where="[fcr]")
    rfg = RfgParams.from_mapping({**RfgParams().as_dict(), **sc.get("rfg", {}),
                                  **_rfg_pairs(args.rfg)}, where="[rfg]")
    ffr_opt = args.ffr_option if args.ffr_option is not None else float(
        sc.get("ffr_option", 49.7))
    table = args.table if args.table is not None else sc.get("table", False)
    progress = not args.no_progress
    out = Path(args.out)

    with prog.stage(f"gridcode: the farm ({regulator}, beta0 = {beta0:g} deg, wind "
                    f"{wind})", progress):
        farm = Farm(turbine, regulator, beta0, wind, sc.get("params"), ed)
        if capacity is None and prod.family == "fcr":
            capacity, how = choose_capacity(farm, name, ed)
        elif prod.family == "ffr" and capacity is None:
            how = "what the farm delivers by the deadline, requesting all it can hold"
        elif prod.family == "rfg":
            how = "P_ref: the farm's maximum capacity; the droop law's reference"
        else:
            how = "the capacity given"
    n_runs = (2 if args.quick else 4) + (4 if args.quick else 10) if prod.family == "fcr" \
        else 1
    kw: dict[str, Any] = {"ed": ed, "rfg": rfg, "ffr_option": ffr_opt,
                          "endurance": endurance}
    if args.quick:
        kw.update(conditions="main", periods=(10.0, 25.0, 60.0, 150.0))
    with prog.stage(f"gridcode: {name} test", progress) as st, \
            prog.bar(n_runs, f"gridcode {name}", "runs", enabled=progress) as bar:
        q = qualify(farm, name, capacity, progress=lambda note: bar.update(1), **kw)
        st.note = "passes" if q.passed else f"fails {q.binding}"
    q.meta["capacity_choice"] = how
    summary = write_product(q, farm, out, ed, args.format)
    print(f"wtcontrol gridcode: {name} on {q.farm}: capacity {q.capacity:.4g} MW ({how})")
    print(_text_table(q))
    if q.meta.get("F_max_rel_diff") is not None:
        print(f"F(s) simulated vs linearised: largest relative difference "
              f"{q.meta['F_max_rel_diff']:.2%} over the tested periods")
    print(("PASSES every requirement" if q.passed else
           f"does NOT qualify: fails {', '.join(sorted({r.key for r in q.failed}))}")
          + f" -> {out}/gridcode.md, gridcode.html, summary.json")
    if table:
        tab = table if isinstance(table, dict) else {}
        regs = list(tab.get("regulators", ["f-reg", "c-reg"]))
        if regulator not in regs and ":" in str(regulator):
            regs.append(regulator)
        winds = tuple(tab.get("winds", (8.0, 10.0, 12.0) if args.quick else WINDS))
        deloads = tuple(tab.get("deloads", (0.0, 3.3, 6.0) if args.quick else DELOADS))
        products = tuple(tab.get("products", [name if prod.family == "fcr" else
                                              "fcr-d-up"]))
        with prog.stage("gridcode: capacity table", progress) as st:
            df = capacity_table(turbine=turbine, regulators=regs, winds=winds,
                                deloads=deloads, products=products, ed=ed,
                                workers=args.workers, progress=progress)
            st.note = f"{len(df)} cells"
        path = write_table(df, out, products)
        print(f"capacity table ({', '.join(regs)}; {len(winds)} winds x {len(deloads)} "
              f"deloadings) -> {path} and capacity.csv")
        summary["table"] = str(path)
    if any(r.key == "run" for r in q.requirements):
        return 3
    return 0
