"""The answer: how many MW of each product the farm can sell, and what that costs.

* :func:`largest_capacity` -- the largest capacity [MW] of a product that passes every
  requirement, bounded by the headroom (available - baseline power; FCR-TR v1.1 eq. 30:
  the maintained capacity cannot exceed it) and the single-point-of-failure limit; with
  the requirement that binds (``"headroom"`` when the bound itself passes).
* :func:`least_deloading` -- the least pitch offset [deg] at which a wanted capacity
  passes.
* :func:`capacity_table` -- the largest capacity over wind speed x deloading for a
  regulator, with the energy cost beside it (1 - baseline / available power: the share of
  the available energy the deloading gives up).

The search (chosen; the requirements are judged in their normalised form, so inside the
farm's linear range they pass or fail whatever the capacity, and what changes with the
capacity are the limits -- headroom, pitch, power ceiling): the bound first, then a ladder
of shares of it (:data:`LADDER`) down to the first that passes, then :data:`REFINE`
bisections between it and the share above.  Each step runs the main condition (high load,
low droop; FCR-N both droops) with Req. 8 (and 9 for FCR-N) from the linearised farm, not
the sine tests (:data:`SEARCH_SINE`); the CLI's product test runs everything at the found
capacity.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .editions import FcrEdition, GridcodeError, product
from .farm import Farm
from .qualify import capacity_bound, qualify

__all__ = ["largest_capacity", "choose_capacity", "least_deloading", "capacity_table", "table_markdown",
           "LADDER", "REFINE", "WINDS", "DELOADS", "binding_summary", "answer_capacity",
           "ANSWER_PRODUCTS", "ANSWER_WIND_MS", "prefetch_answer_capacity"]

#: shares of the bound tried, largest first (chosen)
LADDER = (1.0, 0.75, 0.5, 0.25, 0.1, 0.03)
#: bisections between the first passing share and the one above it (chosen: 1/4 of a step)
REFINE = 2
#: the search judges Req. 8/9 on the linearised farm (the sine tests at the found capacity)
SEARCH_SINE = False
#: the table's wind speeds [m/s] and pitch offsets [deg]: 6-16 m/s (well below to well above
#: rated, 12 m/s) x 0-8 deg (the thesis studies 0-6 deg, Sec. 6.3)
WINDS = tuple(float(v) for v in range(6, 17))
DELOADS = tuple(float(b) for b in range(0, 9))


def _sides(name: str) -> str:
    d = product(name).direction
    return "up" if d > 0 else "down" if d < 0 else "both"


def largest_capacity(farm: Farm, name: str, ed: FcrEdition | None = None, *,
                     sine: bool = SEARCH_SINE) -> dict[str, Any]:
    """The largest capacity of a product that passes every requirement on a farm.

    The search tries the shares :data:`LADDER` of the farm's bound (:func:`capacity_bound`),
    largest first, and bisects :data:`REFINE` times between the first share that passes and
    the one above it, on the main test condition.

    Parameters
    ----------
    farm : Farm
        The farm, its regulator, deloading and wind.
    name : str
        An FCR product or ``"ffr"``.
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).
    sine : bool
        Judge Req. 8-10 on simulated sine tests (default: Req. 8 and 9 on the linearised
        farm, faster).

    Returns
    -------
    dict
        ``capacity_MW`` the capacity found [MW] (0 when even the smallest share fails),
        ``binding`` (``"headroom"`` when the farm's bound -- headroom, the steady response its
        regulator reaches or the 70-MW limit -- passes; else the key of the first requirement
        that fails just above the capacity found), ``why``, ``product``, ``bound_MW``,
        ``headroom_MW``, ``baseline_MW``, ``available_MW``, ``energy_cost`` and ``steps`` (the
        capacities tried and their verdicts).

    Raises
    ------
    GridcodeError
        If ``name`` is not an FCR product or FFR (an RfG mode is a connection requirement).
    """
    ed = ed or FcrEdition()
    prod = product(name)
    if prod.family != "fcr" and prod.name != "ffr":
        raise GridcodeError(f"a capacity is sold for FCR and FFR products, not {name!r} "
                            "(an RfG mode is a connection requirement: run its test)")
    b = capacity_bound(farm, name, ed)
    out: dict[str, Any] = {"product": name, "bound_MW": b["capacity_MW"],
                           "headroom_MW": b["min_MW"], "baseline_MW": b["baseline_MW"],
                           "available_MW": b["available_MW"],
                           "energy_cost": b["energy_cost"], "steps": []}
    c_max = b["capacity_MW"]
    if c_max <= 1e-6:
        out.update(capacity_MW=0.0, binding="headroom", why="no headroom")
        return out
    if prod.name == "ffr":
        q = qualify(farm, "ffr", None, ed=ed)
        d = float(q.meta.get("deliverable_MW", 0.0))
        out.update(capacity_MW=d if q.passed else 0.0,
                   binding="activation speed" if d < c_max * 0.99 else "headroom",
                   why=q.meta.get("note", ""))
        return out

    def passes(c):
        q = qualify(farm, name, c, ed=ed, conditions="main", sine=sine)
        out["steps"].append({"capacity_MW": c, "passed": q.passed, "failed": [
            r.key for r in q.failed]})
        return q

    q = passes(c_max)
    if q.passed:
        which = ("the single-point-of-failure limit" if c_max >= ed.max_capacity - 1e-9
                 else "the headroom" if prod.direction >= 0 else "the baseline power")
        out.update(capacity_MW=c_max, binding="headroom",
                   why=f"the bound ({which}) passes")
        return out
    hi, hi_fail = c_max, q.failed
    lo = 0.0
    for share in LADDER[1:]:
        c = share * c_max
        q = passes(c)
        if q.passed:
            lo = c
            break
        hi, hi_fail = c, q.failed
    if lo == 0.0:
        out.update(capacity_MW=0.0, binding=hi_fail[0].key if hi_fail else "?",
                   why=f"fails even at {hi:.3g} MW: " + "; ".join(
                       f"{r.key} {r.value:.3g} {r.relation} {r.limit:.3g}" for r in hi_fail))
        return out
    for _ in range(REFINE):
        mid = 0.5 * (lo + hi)
        q = passes(mid)
        if q.passed:
            lo = mid
        else:
            hi, hi_fail = mid, q.failed
    out.update(capacity_MW=lo, binding=hi_fail[0].key, why="above it: " + "; ".join(
        f"{r.key} {r.value:.3g} {r.relation} {r.limit:.3g}" for r in hi_fail))
    return out


def choose_capacity(farm: Farm, name: str, ed: FcrEdition | None = None
                    ) -> tuple[float | None, str]:
    """The capacity to show a product test at, and why.

    The largest that passes (:func:`largest_capacity`); if none passes, half the bound
    (inside the farm's linear range, where the failing requirement shows).

    Parameters
    ----------
    farm : Farm
        The farm.
    name : str
        An FCR product or ``"ffr"``.
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).

    Returns
    -------
    tuple of float or None and str
        The capacity [MW] (None without headroom) and the reason, in words.
    """
    found = largest_capacity(farm, name, ed)
    c = found["capacity_MW"]
    if c > 0:
        return c, f"the largest capacity that passes ({found['binding']} binds)"
    bound = found["bound_MW"]
    if bound <= 0:
        return None, "no headroom"
    return 0.5 * bound, (f"no capacity passes ({found['binding']}: {found.get('why', '')});"
                         f" tested at half the bound, {0.5 * bound:.4g} MW")


def least_deloading(wanted_MW: float, name: str, *, turbine=None, regulator="f-reg",
                    wind=12.0, deloads=tuple(0.5 * i for i in range(17)),
                    ed: FcrEdition | None = None) -> dict[str, Any]:
    """The least pitch offset at which a wanted capacity of a product passes every requirement.

    The offsets are tried in increasing order; the search stops at the first that passes.

    Parameters
    ----------
    wanted_MW : float
        The capacity wanted [MW], positive.
    name : str
        The product.
    turbine : TurbineConfig or str, optional
        The turbine/farm (default the thesis's 60 MW farm).
    regulator : str
        The regulator (``"f-reg"``, ``"c-reg"`` or a user's).
    wind : float or str
        The wind (see :func:`~wtcontrol.gridcode.farm.wind_spec`).
    deloads : sequence of float
        The pitch offsets tried [deg] (default 0-8 deg in steps of 0.5 deg).
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).

    Returns
    -------
    dict
        ``wanted_MW``, ``product``, ``beta0_deg`` (the least offset that passes [deg], None
        if none does), its ``energy_cost`` and ``tried``: per offset tried ``beta0_deg``,
        ``bound_MW``, ``energy_cost``, ``passed`` and ``why``.

    Raises
    ------
    GridcodeError
        If ``wanted_MW`` is not positive, or a farm cannot be built as asked.
    """
    if not wanted_MW > 0:
        raise GridcodeError(f"wanted capacity {wanted_MW!r} MW: must be positive")
    rows = []
    for b0 in sorted(float(b) for b in deloads):
        fm = Farm(turbine, regulator, b0, wind, static_sides=_sides(name), ed=ed)
        bound = capacity_bound(fm, name, ed)
        row = {"beta0_deg": b0, "bound_MW": bound["capacity_MW"],
               "energy_cost": bound["energy_cost"]}
        if bound["capacity_MW"] + 1e-9 < wanted_MW:
            row.update(passed=False, why="above the bound")
        else:
            q = qualify(fm, name, wanted_MW, ed=ed, conditions="main", sine=SEARCH_SINE)
            row.update(passed=q.passed, why=", ".join(r.key for r in q.failed))
        rows.append(row)
        if row["passed"]:
            return {"wanted_MW": wanted_MW, "product": name, "beta0_deg": b0,
                    "energy_cost": row["energy_cost"], "tried": rows}
    return {"wanted_MW": wanted_MW, "product": name, "beta0_deg": None,
            "energy_cost": None, "tried": rows}


def _cell(args) -> dict[str, Any]:
    turbine, regulator, v, b0, names, ed = args
    row: dict[str, Any] = {"regulator": regulator if isinstance(regulator, str) else
                           str(regulator), "wind_m_s": v, "beta0_deg": b0}
    for name in names:
        try:
            fm = Farm(turbine, regulator, b0, v, static_sides=_sides(name), ed=ed)
            r = largest_capacity(fm, name, ed)
        except GridcodeError as exc:
            r = {"capacity_MW": float("nan"), "binding": "error", "why": str(exc),
                 "energy_cost": float("nan"), "headroom_MW": float("nan")}
        row[f"{name}_MW"] = r["capacity_MW"]
        row[f"{name}_binding"] = r["binding"]
        row[f"{name}_why"] = r.get("why", "")
        row["energy_cost"] = r.get("energy_cost", float("nan"))
        row["headroom_MW"] = r.get("headroom_MW", float("nan"))
        row["baseline_MW"] = r.get("baseline_MW", float("nan"))
    return row


def capacity_table(*, turbine=None, regulators=("f-reg", "c-reg"), winds=WINDS,
                   deloads=DELOADS, products=("fcr-d-up",), ed: FcrEdition | None = None,
                   workers: int | None = None, progress: bool = True):
    """The largest capacity per product over winds and deloadings for each regulator.

    Constant wind, the main test condition, with the energy cost and the headroom beside each
    capacity.

    Parameters
    ----------
    turbine : TurbineConfig or str, optional
        The turbine/farm (default the thesis's 60 MW farm).
    regulators : sequence
        The regulators (names or a user's).
    winds : sequence of float
        The wind speeds [m/s] (default :data:`WINDS`, 6-16 m/s).
    deloads : sequence of float
        The pitch offsets [deg] (default :data:`DELOADS`, 0-8 deg).
    products : sequence of str
        FCR products or ``"ffr"``.
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).
    workers : int, optional
        Processes the cells run on (default all cores; 1: in this process).
    progress : bool
        Show a progress bar.

    Returns
    -------
    pandas.DataFrame
        One row per (regulator, wind, deloading): ``regulator``, ``wind_m_s``, ``beta0_deg``,
        per product ``<name>_MW``, ``<name>_binding`` and ``<name>_why``, and
        ``energy_cost``, ``headroom_MW`` and ``baseline_MW``.

    Raises
    ------
    GridcodeError
        If a product is not an FCR product or FFR.
    """
    import os

    import pandas as pd

    from ..runtime import progress as prog

    for name in products:
        if product(name).family not in ("fcr",) and name != "ffr":
            raise GridcodeError(f"the capacity table is for FCR and FFR products, not "
                                f"{name!r}")
    cells = [(turbine, reg, float(v), float(b), tuple(products), ed)
             for reg in regulators for v in winds for b in deloads]
    n = workers if workers is not None else (os.cpu_count() or 1)
    rows = []
    with prog.bar(len(cells), "gridcode capacity table", "cells", enabled=progress) as bar:
        if n <= 1:
            for c in cells:
                rows.append(_cell(c))
                bar.update(1)
        else:
            from ..runtime.workers import process_pool, running

            with running(process_pool(n)) as pool:
                futs = [pool.submit(_cell, c) for c in cells]
                for f in futs:
                    rows.append(f.result())
                    bar.update(1)
    return pd.DataFrame(rows)


def table_markdown(df, name: str = "fcr-d-up", regulator: str = "f-reg") -> str:
    """One regulator's capacity table for one product as Markdown.

    Rows wind speed, columns deloading, each cell "MW (binding) / energy cost".

    Parameters
    ----------
    df : pandas.DataFrame
        A table of :func:`capacity_table`.
    name : str
        The product.
    regulator : str
        The regulator.

    Returns
    -------
    str
        The Markdown table (a note when the regulator has no rows).
    """
    sub = df[df["regulator"] == regulator]
    if sub.empty:
        return f"*(no rows for {regulator})*\n"
    betas = sorted(sub["beta0_deg"].unique())
    head = "| wind [m/s] | " + " | ".join(f"β0 {b:g}°" for b in betas) + " |"
    rows = [head, "|---" * (len(betas) + 1) + "|"]
    short = {"headroom": "h", "no fall": "nf", "Req. 1": "R1", "Req. 2": "R2",
             "Req. 3": "R3", "Req. 4": "R4", "Req. 8": "R8", "Req. 9": "R9",
             "Req. 10": "R10", "error": "err", "run": "run",
             "activation speed": "act"}
    for v in sorted(sub["wind_m_s"].unique()):
        cells = []
        for b in betas:
            r = sub[(sub["wind_m_s"] == v) & (sub["beta0_deg"] == b)].iloc[0]
            mw = r[f"{name}_MW"]
            bind = short.get(r[f"{name}_binding"], r[f"{name}_binding"])
            cost = max(float(r["energy_cost"]), 0.0)  # a rounding -0 is no cost
            cells.append(f"{mw:.2f} ({bind}) / {100 * cost:.1f} %"
                         if np.isfinite(mw) else "err")
        rows.append(f"| {v:g} | " + " | ".join(cells) + " |")
    return "\n".join(rows) + "\n"


def binding_summary(df, name: str = "fcr-d-up", regulator: str = "f-reg") -> dict:
    """For each wind speed, the binding requirement from the largest deloading to the smallest.

    Which requirement binds first as the deloading shrinks.

    Parameters
    ----------
    df : pandas.DataFrame
        A table of :func:`capacity_table`.
    name : str
        The product.
    regulator : str
        The regulator.

    Returns
    -------
    dict of float to list of tuple
        Per wind speed [m/s], the (offset [deg], binding requirement, capacity [MW]) of each
        deloading, largest offset first.
    """
    sub = df[df["regulator"] == regulator]
    out = {}
    for v in sorted(sub["wind_m_s"].unique()):
        s = sub[sub["wind_m_s"] == v].sort_values("beta0_deg", ascending=False)
        out[float(v)] = [(float(b), str(k), float(c)) for b, k, c in
                         zip(s["beta0_deg"], s[f"{name}_binding"], s[f"{name}_MW"],
                             strict=True)]
    return out


# ------------------------------------------------------------------------------------------
# The capacity beside the island's answer (wtcontrol.studies.answer)
# ------------------------------------------------------------------------------------------
ANSWER_PRODUCTS = ("fcr-n", "fcr-d-up", "fcr-d-down", "ffr")
"""The products whose capacity the answer of ``wtcontrol reproduce`` states."""

ANSWER_WIND_MS = 8.5
"""Wind speed [m/s] at which the answer's capacity is computed: the mean of the normal wind
series the island's answer is judged on (:func:`wtcontrol.models.wind.synthesise`, kind
``"normal"``), held constant as the prequalification tests are (FCR-TP: tests at a steady
operating point)."""

_ANSWER_CACHE: dict[tuple[str, float], dict[str, dict[str, Any]]] = {}


def answer_capacity(regulator: str, beta0_deg: float, case: str = "22%"
                    ) -> dict[str, dict[str, Any]]:
    """The largest prequalifiable capacity per product at an offset, for the answer.

    The 60 MW farm with ``regulator`` at pitch offset ``beta0_deg``, in a steady
    :data:`ANSWER_WIND_MS`, for each product of :data:`ANSWER_PRODUCTS`: the capacity
    provider of :mod:`wtcontrol.studies.answer`.

    Parameters
    ----------
    regulator : str
        ``"mppt"``, ``"f-reg"``, ``"p-reg"`` or ``"c-reg"``.
    beta0_deg : float
        The pitch offset [deg] (the thesis's "0°" is -1).
    case : str
        The island case of the answer's row (``"22%"`` or ``"36%"``).  The tests run the
        farm alone on a stiff bus with a test frequency, so the capacity does not depend
        on the island; the argument is accepted for the provider's signature.

    Returns
    -------
    dict
        Per product: ``{"MW": capacity, "binding": what limits it, "why": its numbers}``.
        MPPT and P-reg do not read the frequency (Sec. 4.2): 0 MW, binding ``"no frequency
        input"``.  Computed once per (regulator, offset) in a process.
    """
    key = (str(regulator), float(beta0_deg))
    if key in _ANSWER_CACHE:
        return _ANSWER_CACHE[key]
    if regulator in ("mppt", "p-reg"):
        out = {p: {"MW": 0.0, "binding": "no frequency input",
                   "why": "the regulator does not read the frequency (Sec. 4.2)"}
               for p in ANSWER_PRODUCTS}
    else:
        out = _stored(key)
        if out is None:
            out = _answer_cell(key)
            _store(key, out)
    _ANSWER_CACHE[key] = out
    return out


def _answer_cell(key: tuple[str, float]) -> dict[str, dict[str, Any]]:
    row = _cell((None, key[0], ANSWER_WIND_MS, key[1], ANSWER_PRODUCTS, None))
    return {p: {"MW": float(row[f"{p}_MW"]), "binding": row[f"{p}_binding"],
                "why": row[f"{p}_why"]} for p in ANSWER_PRODUCTS}


def _stored_path(key: tuple[str, float]):
    from ..runtime.cache import cache_dir

    return cache_dir("gridcode") / f"answer_{key[0]}_{key[1]:g}_{ANSWER_WIND_MS:g}.json"


def _stored(key: tuple[str, float]) -> dict[str, dict[str, Any]] | None:
    """The capacities computed before by this code (the cache folder of its fingerprint)."""
    import json

    from ..runtime import results

    if not results.enabled():  # reproduce --fresh, WTCONTROL_RESULT_CACHE=0
        return None
    try:
        got = json.loads(_stored_path(key).read_text())["capacities"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return got if isinstance(got, dict) else None


def _store(key: tuple[str, float], out: dict[str, dict[str, Any]]) -> None:
    from ..runtime import results
    from ..runtime.files import write_json_atomic

    if not results.enabled():
        return
    try:
        write_json_atomic(_stored_path(key), {"capacities": out,
                                              "regulator": key[0], "beta0_deg": key[1],
                                              "wind_m_s": ANSWER_WIND_MS})
    except OSError:  # pragma: no cover - a read-only cache: computed again next time
        pass


def prefetch_answer_capacity(pairs, workers: int | None = None) -> None:
    """Compute :func:`answer_capacity` ahead for several (regulator, offset) pairs.

    The pairs not known yet (in this process or the cache folder) run on ``workers``
    processes, so that the calls after it find them.  A regulator that does not read the
    frequency needs no run.

    Parameters
    ----------
    pairs : iterable of (str, float)
        The (regulator, beta0 [deg]) pairs.
    workers : int or None, optional
        Processes (None: all cores; 1: this process).
    """
    import os

    todo = sorted({(str(r), float(b)) for r, b in pairs if r not in ("mppt", "p-reg")}
                  - set(_ANSWER_CACHE))
    todo = [k for k in todo if _stored(k) is None]
    n = min(workers if workers is not None else (os.cpu_count() or 1), len(todo))
    if n <= 1:
        for k in todo:
            answer_capacity(*k)
        return
    from ..runtime.workers import process_pool, running

    with running(process_pool(n)) as pool:
        futs = {k: pool.submit(_answer_cell, k) for k in todo}
        for k, f in futs.items():
            out = f.result()
            _store(k, out)
            _ANSWER_CACHE[k] = out


answer_capacity.prefetch = prefetch_answer_capacity  # type: ignore[attr-defined]

