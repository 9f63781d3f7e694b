"""The least deloading per regulator under the IEC and the farm-scale wind models, side by
side (how much the answer of Sec. 8.1 depends on the farm's wind model).

Runs the statistical Chapter 6 (:mod:`wtcontrol.studies.ch6_statistics`: 50 normal and 50
extreme series, every regulator at -1 ... 8 deg, gains x0.5 / x1 / x2) once per wind model
on the same island (the installed defaults, calibrated T_w), and prints per criterion and
regulator the least-deloading design (the highest median energy yield among the designs
that meet the criterion in >= 95 % of the series).  ``--before DIR`` adds a column from an
earlier ``wtcontrol reproduce --out DIR`` (its ``stats/summary.json``: e.g. the IEC model
with its own calibrated T_w).

    python analyses/wind_model_deloading.py --out results/wind_models [--before DIR]

Writes ``<out>/wind_model_deloading.json`` and ``<out>/wind_model_deloading.md``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from wtcontrol.models.wind import farm_scale as farm_wind
from wtcontrol.runtime.files import write_json_atomic, write_text_atomic


def least(summary: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Per criterion and regulator: the least-deloading design of a stats summary."""
    out: dict[str, dict[str, Any]] = {}
    for name, e in summary["pareto"]["least_deloading"].items():
        row: dict[str, Any] = {"criterion": e["criterion"], "met": e.get("met", False)}
        if e.get("met"):
            row["per_regulator"] = {
                reg: None if r is None else {
                    "beta0": r["beta0"], "gain_scale": r["gain_scale"],
                    "energy_yield": r["energy_yield_median"], "share": r[f"share_{name}"]}
                for reg, r in e["per_regulator"].items()}
        else:
            top = e["best_achievable"]
            row["best_achievable"] = {"regulator": top["regulator"], "beta0": top["beta0"],
                                      "share": top[f"share_{name}"]}
        out[name] = row
    return out


def _cell(row: dict[str, Any], reg: str) -> str:
    if not row["met"]:
        b = row["best_achievable"]
        return f"not met (best: {b['regulator']} {b['beta0']:g}°, {b['share']:.0%})"
    r = row["per_regulator"].get(reg)
    if r is None:
        return "not met"
    gain = "" if r["gain_scale"] == 1.0 else f", gains x{r['gain_scale']:g}"
    return f"{r['beta0']:g}°{gain} ({r['energy_yield']:.1%})"


def table(columns: dict[str, dict[str, dict[str, Any]]]) -> str:
    names = list(columns)
    first = next(iter(columns.values()))
    lines = ["| criterion | regulator | " + " | ".join(names) + " |",
             "|---|---|" + "---|" * len(names)]
    for crit, row0 in first.items():
        for reg in ("mppt", "f-reg", "p-reg", "c-reg"):
            cells = [_cell(columns[n][crit], reg) for n in names]
            lines.append(f"| {crit}: {row0['criterion']} | {reg} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    from wtcontrol.models.plants.hydro import T_W_CALIBRATED
    from wtcontrol.studies import ch6_statistics

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/wind_models")
    ap.add_argument("--before", default=None, help="an earlier reproduce folder")
    ap.add_argument("--models", default="iec,farm-scale",
                    help="the wind models to run, comma-separated (default: both)")
    ap.add_argument("--workers", type=int, default=None)
    a = ap.parse_args(argv)
    out = Path(a.out)
    columns: dict[str, dict[str, dict[str, Any]]] = {}
    if a.before:
        prev = json.loads((Path(a.before) / "stats" / "summary.json").read_text())
        columns[f"before ({a.before})"] = least(prev)
    default = farm_wind.DEFAULT_MODEL
    try:
        for model in a.models.split(","):
            farm_wind.check_model(model, "--models")
            farm_wind.DEFAULT_MODEL = model  # the sweep resolves it into every case
            s = ch6_statistics.main(out=out / model, workers=a.workers, progress=False)
            columns[f"{model}, T_w {T_W_CALIBRATED:g} s"] = least(s)
    finally:
        farm_wind.DEFAULT_MODEL = default
    write_json_atomic(out / "wind_model_deloading.json", columns)
    md = table(columns)
    write_text_atomic(out / "wind_model_deloading.md", md)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
