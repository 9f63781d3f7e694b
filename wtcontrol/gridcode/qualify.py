"""One product's prequalification test on one farm: the signals, the runs, every requirement.

:func:`qualify` runs what the test programme asks for a product at a capacity and judges
each requirement (:mod:`wtcontrol.gridcode.evaluate`):

* FCR-D up / down: the ramp programme at the four test conditions (FCR-TP 2025: high/low
  load x high/low droop), the sine tests at low droop, F(s) from the sines and from the
  linearised farm, Req. 1-4, the no-fall rule, Req. 8 and 10 (Req. 9 shown);
* FCR-N: the step test at the four conditions, the sine tests at high droop, Req. 1, 8, 9
  (with K_red), 10;
* FFR: the step below the activation frequency; activation, support, deactivation;
* LFSM-O, LFSM-U, FSM: steps and ramps with the national parameters; threshold or
  deadband, droop, t1, t2.

Test conditions for a wind farm (chosen: how the programme's load and droop map onto a
farm): *high load* is the given wind, *low load* 0.8 of it (about half the power below
rated, P ~ v^3); *low droop* is the tested capacity, *high droop* half of it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from . import evaluate as ev
from . import signals as sg
from .editions import (
    SINE_PERIODS_S,
    FcrEdition,
    FfrEdition,
    GridcodeError,
    RfgParams,
    grid_models,
    product,
)
from .farm import Farm, Response

__all__ = ["Qualification", "qualify", "capacity_bound", "LOW_LOAD", "HIGH_DROOP",
           "F_AGREEMENT"]

#: low load: this share of the high-load wind (chosen; P ~ v^3 gives about half the power)
LOW_LOAD = 0.8
#: high droop: this share of the tested capacity (chosen)
HIGH_DROOP = 0.5
#: the linear and the simulated F agree within this relative difference at every tested
#: period where the farm is linear (a test asserts it on the thesis's farm)
F_AGREEMENT = 0.05


@dataclass
class Qualification:
    """The result of :func:`qualify`: the requirements judged and the runs they were judged on.

    Parameters
    ----------
    product : str
        The product.
    farm : str
        The farm's label.
    capacity : float
        The capacity tested [MW] (RfG: P_ref).
    requirements : list of Requirement
        The requirements judged, in order.
    responses : dict of str to Response
        The time-domain runs, by test condition.
    sine : list of SinePoint
        The evaluated sine tests.
    sine_responses : dict of float to Response
        The sine runs, by period [s].
    linear : dict
        F from the linearised farm and its comparison with the sine tests.
    headroom : dict of str to float
        The farm's bound (:func:`capacity_bound`).
    meta : dict
        Further results (test conditions run, K_red, the qualified capacity, notes).
    """

    product: str
    farm: str
    capacity: float
    requirements: list[ev.Requirement]
    responses: dict[str, Response] = field(default_factory=dict)
    sine: list[ev.SinePoint] = field(default_factory=list)
    sine_responses: dict[float, Response] = field(default_factory=dict)
    linear: dict[str, Any] = field(default_factory=dict)
    headroom: dict[str, float] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def counted(self) -> list[ev.Requirement]:
        """The requirements that count towards the verdict (the informative ones left out)."""
        return [r for r in self.requirements if not r.informative]

    @property
    def passed(self) -> bool:
        """Whether every counted requirement passes."""
        return all(r.passed for r in self.counted)

    @property
    def failed(self) -> list[ev.Requirement]:
        """The counted requirements that fail, in order."""
        return [r for r in self.counted if not r.passed]

    @property
    def binding(self) -> str | None:
        """The key of the first failed requirement (None if all pass)."""
        f = self.failed
        return f[0].key if f else None

    def table(self) -> str:
        """The per-requirement table as Markdown.

        Returns
        -------
        str
            A header and one row per requirement (:meth:`Requirement.row`).
        """
        rows = ["| condition | requirement | what | value | limit | unit | verdict |",
                "|---|---|---|---|---|---|---|"]
        rows += [r.row() for r in self.requirements]
        return "\n".join(rows)

    def summary(self) -> dict[str, Any]:
        """The qualification as plain data, for ``summary.json``.

        Returns
        -------
        dict
            ``product``, ``farm``, ``capacity_MW``, ``passed``, ``binding``, ``failed`` (keys),
            ``requirements`` (each as a dict), ``sine``, ``headroom``, ``linear`` (without its
            arrays) and the entries of ``meta``.
        """
        return {"product": self.product, "farm": self.farm, "capacity_MW": self.capacity,
                "passed": self.passed, "binding": self.binding,
                "failed": [r.key for r in self.failed],
                "requirements": [r.as_dict() for r in self.requirements],
                "sine": [vars(p) for p in self.sine], "headroom": self.headroom,
                "linear": {k: v for k, v in self.linear.items()
                           if not isinstance(v, np.ndarray)},
                **self.meta}


def capacity_bound(farm: Farm, name: str, ed: FcrEdition | None = None) -> dict[str, float]:
    """The largest capacity the farm can hold for a product.

    The steady response the regulator reaches (:attr:`StaticCurve.up_max` or ``down_max``),
    bounded by the headroom (available - baseline, its minimum over the run) for upward
    products and by the baseline for downward ones, and by the single-point-of-failure limit
    (:attr:`FcrEdition.max_capacity`).

    Parameters
    ----------
    farm : Farm
        The farm.
    name : str
        The product.
    ed : FcrEdition, optional
        The edition (default ``FcrEdition()``).

    Returns
    -------
    dict of str to float
        ``capacity_MW`` the bound [MW], ``up_MW`` and ``down_MW`` (each side's), and the
        farm's :meth:`~Farm.headroom` (``min_MW``, ``mean_MW``, ``baseline_MW``,
        ``available_MW``, ``energy_cost``).

    Raises
    ------
    GridcodeError
        If the product is unknown or a reference run fails.
    """
    ed = ed or FcrEdition()
    prod = product(name)
    h = farm.headroom()
    sc = farm.static_curve
    up = min(sc.up_max, h["min_MW"])
    t = np.arange(0.0, 1200.0 + 1e-9, 1.0)
    down = min(sc.down_max, float(np.min(farm.baseline(t))))
    lim = ed.max_capacity if prod.family == "fcr" else np.inf
    if prod.direction > 0:
        c = min(up, lim)
    elif prod.direction < 0:
        c = min(down, lim)
    else:
        c = min(up, down, lim)
    return {"capacity_MW": max(float(c), 0.0), "up_MW": float(up), "down_MW": float(down),
            **h}


def _check_capacity(farm: Farm, name: str, capacity: float, bound: dict, ed) -> None:
    if not np.isfinite(capacity) or capacity <= 0:
        raise GridcodeError(f"capacity {capacity!r} MW: must be a positive number")
    if capacity > bound["capacity_MW"] * (1 + 1e-9) + 1e-9:
        what = ("the headroom (available - baseline)" if product(name).direction >= 0
                else "the baseline power")
        raise GridcodeError(
            f"capacity {capacity:g} MW for {name} is above what {farm.label} can hold: "
            f"{bound['capacity_MW']:.4g} MW ({what}: up {bound['up_MW']:.4g} MW, down "
            f"{bound['down_MW']:.4g} MW; single point of failure {ed.max_capacity:g} MW)")


def _low_farm(farm: Farm) -> Farm:
    from ..models.wind import WindSeries

    w = farm._wind
    if isinstance(w, float):
        low = LOW_LOAD * w
    elif isinstance(w, tuple):
        low = f"turbulent:{LOW_LOAD * w[1]:g}:{w[2]}"
    else:
        low = WindSeries.scaled(w, LOW_LOAD * w.mean)
    return Farm(farm.cfg, farm.asm.meta.get("user_regulator") or farm.regulator, farm.beta0,
                low, {k: v for k, v in farm.params.items() if k != "pitch_beta0"}, farm.ed)


def qualify(farm: Farm, name: str, capacity: float | None = None, *,
            ed: FcrEdition | None = None, rfg: RfgParams | None = None,
            ffr: FfrEdition | None = None, ffr_option: float = 49.7,
            conditions: str = "all", sine: bool = True,
            periods: tuple[float, ...] = SINE_PERIODS_S, endurance: bool = False,
            progress=None) -> Qualification:
    """Run a product's tests on a farm at a capacity and judge them.

    Parameters
    ----------
    farm : Farm
        The farm, its regulator, deloading and wind.
    name : str
        The product (``"fcr-n"``, ``"fcr-d-up"``, ``"fcr-d-down"``, ``"ffr"``, ``"lfsm-o"``,
        ``"lfsm-u"``, ``"fsm"``).
    capacity : float, optional
        The capacity to test [MW]; None: the largest the farm can hold
        (:func:`capacity_bound`; FFR: what it delivers).  RfG modes test at P_ref.
    ed : FcrEdition, optional
        The FCR edition (default ``FcrEdition()``).
    rfg : RfgParams, optional
        The national RfG parameters (default ``RfgParams()``).
    ffr : FfrEdition, optional
        The FFR edition (default ``FfrEdition()``).
    ffr_option : float
        The FFR activation frequency [Hz] (49.7, 49.6 or 49.5).
    conditions : str
        ``"all"`` (the four test conditions of FCR-TP 2025), ``"high load"`` (its two
        droops) or ``"main"`` (FCR-D: high load, low droop; FCR-N needs both droops, as
        ``"high load"``).
    sine : bool
        Run the sine tests; False: Req. 8 and 9 from the linear F, Req. 10 not judged.
    periods : tuple of float
        The sine periods [s] (default the ten of FCR-TP 2025).
    endurance : bool
        The endurance variant of the FCR-N or FCR-D test.
    progress : callable, optional
        Called as ``progress(note)`` after each run.

    Returns
    -------
    Qualification
        The requirements judged, the runs and the capacity's bound.

    Raises
    ------
    GridcodeError
        If the product or ``conditions`` is unknown, or ``capacity`` is not positive or
        above what the farm can hold.
    """
    ed = ed or FcrEdition()
    rfg = rfg or RfgParams()
    ffr = ffr or FfrEdition()
    prod = product(name)
    if conditions not in ("all", "high load", "main"):
        raise GridcodeError(f"conditions {conditions!r}: choose 'all', 'high load' or 'main'")
    tick = progress or (lambda note: None)
    if prod.family == "rfg":
        return _qualify_rfg(farm, prod.name, rfg, tick)
    bound = capacity_bound(farm, prod.name, ed)
    if prod.family == "ffr":
        if capacity is not None:
            _check_capacity(farm, prod.name, float(capacity), bound, ed)
        return _qualify_ffr(farm, capacity, ffr_option, ed, ffr, bound, tick)
    if capacity is None:
        capacity = bound["capacity_MW"]
        if capacity <= 0:
            q = Qualification(prod.name, farm.label, 0.0, [], headroom=bound,
                              meta={"note": "no capacity: the farm has no headroom for "
                                            f"{prod.name} here (up {bound['up_MW']:.3g} MW, "
                                            f"down {bound['down_MW']:.3g} MW)"})
            q.requirements.append(ev.Requirement(
                "headroom", "capacity the farm can hold", 0.0, 1e-3, ">=", "MW",
                "FCR-TR v1.1 eq. 30 (maintained capacity bounded by available power - "
                "baseline; as stated, not re-verified)"))
            return q
    else:
        _check_capacity(farm, prod.name, float(capacity), bound, ed)
    capacity = float(capacity)
    return _qualify_fcr(farm, prod.name, capacity, ed, bound, conditions, sine, periods,
                        endurance, tick)


# ------------------------------------------------------------------------------------------
@lru_cache(maxsize=16)
def _time_signal(name: str, endurance: bool, ed: FcrEdition) -> sg.TestSignal:
    """The time-domain test of an FCR product, built once (and its F_FME output with it:
    a capacity search runs it many times)."""
    if product(name).direction != 0:
        return sg.ramp_programme(name, endurance, ed)
    return sg.fcrn_steps(endurance, ed)


def _qualify_fcr(farm, name, capacity, ed, bound, conditions, sine, periods, endurance,
                 tick) -> Qualification:
    prod = product(name)
    reqs: list[ev.Requirement] = []
    responses: dict[str, Response] = {}
    meta: dict[str, Any] = {"conditions": []}
    d_product = prod.direction != 0
    main_c = capacity if d_product else HIGH_DROOP * capacity  # the sine's condition
    conds = [("high load, low droop", farm, capacity)]
    if conditions != "main" or not d_product:
        conds.append(("high load, high droop", farm, HIGH_DROOP * capacity))
    if conditions == "all":
        try:
            low = _low_farm(farm)
        except GridcodeError as exc:
            low = None
            meta["conditions"].append({"condition": "low load", "run": False,
                                       "why": str(exc)})
        if low is not None:
            conds += [("low load, low droop", low, capacity),
                      ("low load, high droop", low, HIGH_DROOP * capacity)]
    norm = None
    sig = _time_signal(name, endurance, ed)
    for label, fm, c in conds:
        if fm is not farm:
            b = capacity_bound(fm, name, ed)
            if c > b["capacity_MW"] + 1e-9:
                meta["conditions"].append({"condition": label, "run": False, "why":
                                           f"{c:.4g} MW is above the low-load farm's "
                                           f"{b['capacity_MW']:.4g} MW"})
                continue
        r = fm.respond(sig, c, name)
        responses[label] = r
        meta["conditions"].append({"condition": label, "run": True, "capacity_MW": c,
                                   "wind": fm.label, "status": r.status})
        tick(f"{name}: {sig.name}, {label}")
        if r.status != "ok":
            reqs.append(ev.Requirement("run", f"the test run ({r.message})", 0.0, 1.0, ">=",
                                       "-", "the model", label))
            continue
        if d_product:
            rows = ev.fcr_d_requirements(r.t, r.dp, c, sig.marks, sig.windows,
                                         prod.direction, ed, label)
            lvl = prod.direction * ev._level(r.t, r.dp, sig.windows["ramp3"][1])
            e = lvl / ed.d_full
        else:
            rows, levels = ev.fcrn_requirements(r.t, r.dp, c, sig.windows, ed, label)
            e = (levels["up_MW"] + levels["down_MW"]) / (2 * ed.n_band)
        reqs += rows
        if fm is farm and abs(c - main_c) < 1e-12:
            norm = e
    q = Qualification(name, farm.label, capacity, reqs, responses, headroom=bound,
                      meta=meta)
    if norm is None or not norm > 0:
        q.meta["note"] = "no stationary response to normalise F by: frequency tests not run"
        return q
    _frequency_tests(q, farm, name, main_c, norm, ed, sine, periods, tick)
    return q


def _frequency_tests(q, farm, name, c, norm, ed, sine, periods, tick) -> None:
    prod = product(name)
    grids = grid_models()
    cond = "high load, " + ("low droop" if prod.direction != 0 else "high droop")
    centre_req = float(prod.activation(prod.sine_centre_Hz, ed)) * c
    span = ed.d_full if prod.direction != 0 else ed.n_band
    act_slope = c / span  # MW per Hz of (f_ref - f)
    w_test = np.array(sorted(2 * np.pi / np.asarray(periods, float)))
    w_dense = np.geomspace(w_test[0], w_test[-1], 400)
    w_full = np.geomspace(1e-3, 10.0, 600)
    # Req. 9 down to 0.001 rad/s: D(s)'s corner (1/70 rad/s) lies below the longest period
    w_perf = np.geomspace(1e-3, w_test[-1], 500)
    F_all, info = farm.linear_F(np.concatenate([w_test, w_dense, w_full, w_perf]),
                                centre_req, act_slope, norm)
    F_lin_t, F_lin_d, F_lin_f, F_lin_p = np.split(
        F_all, np.cumsum([w_test.size, w_dense.size, w_full.size]))
    q.linear = {"omega": w_dense, "F": F_lin_d, "omega_full": w_full, "F_full": F_lin_f,
                "omega_perf": w_perf, "F_perf_lin": F_lin_p,
                "at_periods": {f"{2 * np.pi / w:g}": [float(abs(f)),
                                                      float(np.rad2deg(np.angle(f)))]
                               for w, f in zip(w_test, F_lin_t, strict=True)},
                "norm_MW_per_Hz": norm, "centre_request_MW": centre_req, **info}
    stab = grids[prod.stability]
    perf = grids[prod.performance]
    if sine:
        for period in sorted(periods):
            sig = sg.sine_test(name, period, ed)
            r = farm.respond(sig, c, name)
            q.sine_responses[period] = r
            tick(f"{name}: sine {period:g} s")
            if r.status != "ok":
                q.requirements.append(ev.Requirement("run", f"sine {period:g} s "
                                                     f"({r.message})", 0.0, 1.0, ">=", "-",
                                                     "the model", cond))
                return
            x = prod.sine_centre_Hz - r.f_test
            q.sine.append(ev.sine_point(r.t, x, r.dp, period, sig.windows["stationary"],
                                        norm))
        F_sim = ev.interpolate_F(q.sine, w_dense)
        q.linear["F_sim_dense"] = F_sim
        # below the longest tested period F is held at its value there (chosen)
        q.linear["F_perf_sim"] = ev.interpolate_F(q.sine, np.maximum(w_perf, w_test[0]))
        q.requirements.append(ev.stability_requirement(F_sim, w_dense, stab, ed, cond,
                                                       "simulated sine tests"))
    q.requirements.append(ev.stability_requirement(
        F_lin_d, w_dense, stab, ed, cond, "linearised farm, tested periods"))
    if sine:
        q.requirements[-1].informative = True
    full = ev.stability_requirement(F_lin_f, w_full, stab, ed, cond,
                                    "linearised farm, 0.001-10 rad/s")
    full.informative = True
    q.requirements.append(full)
    k_min = ed.k_red_min_n if prod.direction == 0 else ed.k_red_min_d
    F_perf = q.linear.get("F_perf_sim", F_lin_p)
    req9, k_red = ev.performance_requirement(
        F_perf, w_perf, perf, k_min, ed, cond,
        "simulated sine tests, F held below the longest period" if sine
        else "linearised farm")
    req9.informative = not prod.performance_required
    if not prod.performance_required:
        req9.note += "; FCR-D's performance requirement is the time-domain Req. 2-3"
    elif req9.value >= 1.0 and np.isfinite(k_red):
        # FCR-N: the reduced capacity qualifies (FCR-TR v1.1 §3.3)
        req9.limit = req9.value
        req9.note += " (counted as a pass of the reduced capacity)"
    q.requirements.append(req9)
    q.meta["k_red"] = k_red
    q.meta["qualified_MW"] = q.capacity * (k_red if np.isfinite(k_red) else 0.0)
    if sine:
        q.requirements.append(ev.linearity_requirement(q.sine, ed, cond))
        # the two F's at the tested periods
        agree = []
        for p in q.sine:
            fl = F_lin_t[np.argmin(np.abs(w_test - p.omega))]
            agree.append({"period_s": p.period, "gain_sim": p.gain,
                          "gain_lin": float(abs(fl)), "phase_sim_deg": p.phase_deg,
                          "phase_lsq_deg": p.phase_lsq_deg,
                          "phase_lin_deg": float(np.rad2deg(np.angle(fl))),
                          "rel_diff": float(abs(p.F - fl) / abs(fl))})
        q.meta["F_agreement"] = agree
        q.meta["F_max_rel_diff"] = max(a["rel_diff"] for a in agree)


# ------------------------------------------------------------------------------------------
def _qualify_ffr(farm, capacity, option, ed, ffr, bound, tick) -> Qualification:
    """FFR: the unit requests all it can hold (the bound) when the frequency falls below
    the activation frequency; the FFR capacity it can sell is what it delivers from the
    deadline over the support duration.  The rows are judged against ``capacity`` if given,
    else against that deliverable capacity."""
    sig = sg.ffr_step(option, ffr, ed.f0)
    f_act, t_act = sig.meta["f_act"], sig.meta["t_act"]
    request = bound["capacity_MW"]
    q = Qualification("ffr", farm.label, 0.0, [], headroom=bound,
                      meta={"f_act_Hz": f_act, "t_act_s": t_act, "requested_MW": request})
    if request <= 0:
        q.requirements.append(ev.Requirement(
            "headroom", "capacity the farm can hold", 0.0, 1e-3, ">=", "MW",
            "FFR (Fingrid): the reserve is power the unit can add (as stated)"))
        q.meta["note"] = "no headroom for FFR"
        return q
    def run(ramp_s):
        r = farm.respond(sig, request, "ffr", f_act=f_act, ffr=ffr, t_fme=ffr.t_fme,
                         t_act=t_act, ramp_s=ramp_s)
        tick(f"ffr: {sig.name}")
        return r

    # the unit's ramp-down (chosen): at least FfrEdition.deactivation_s, lengthened until
    # the delivered power falls by at most 20 %/s of what it delivers (then the 5-s
    # support suffices); at most four runs
    ramp_s = ffr.deactivation_s
    for _ in range(4):
        r = run(ramp_s)
        if r.status != "ok":
            break
        _, info = ev.ffr_requirements(r.t, r.dp, request, sig.marks, f_act, t_act, ffr)
        d = info["deliverable_MW"]
        if d <= 0:
            break
        rate = info["deactivation_rate_per_s"] * request / d
        if rate <= ffr.deact_rate:
            break
        ramp_s *= 1.2 * rate / ffr.deact_rate
    q.meta["ramp_down_s"] = ramp_s
    q.responses["FFR step"] = r
    if r.status != "ok":
        q.requirements.append(ev.Requirement("run", f"the test run ({r.message})", 0.0, 1.0,
                                             ">=", "-", "the model"))
        return q
    _, info = ev.ffr_requirements(r.t, r.dp, request, sig.marks, f_act, t_act, ffr)
    judged = float(capacity) if capacity is not None else info["deliverable_MW"]
    q.capacity = judged
    if judged <= 0:
        q.requirements.append(ev.Requirement(
            "activation", f"dP at the deadline ({t_act:g} s after f < {f_act:g} Hz)",
            info["dp_deadline_MW"], 1e-3, ">=", "MW", "FFR (Fingrid; checked)",
            "high load"))
    else:
        rows, info2 = ev.ffr_requirements(r.t, r.dp, judged, sig.marks, f_act, t_act, ffr,
                                          "high load")
        q.requirements += rows
        info = {**info2, "deliverable_MW": info["deliverable_MW"]}
    q.meta.update(info)
    q.meta["note"] = (f"the unit requests {request:.4g} MW (all it can hold) below "
                      f"{f_act:g} Hz; it delivers {info['deliverable_MW']:.4g} MW from the "
                      f"{t_act:g}-s deadline over the {ffr.support_short:g}-s support: "
                      "its FFR capacity")
    return q


def _qualify_rfg(farm, name, rfg, tick) -> Qualification:
    sig = sg.rfg_test(name, rfg, farm.ed.f0)
    p_ref = farm.rated_MW
    r = farm.respond(sig, p_ref, name, rfg=rfg)
    tick(f"{name}: {sig.name}")
    theo = p_ref * product(name).activation(r.f_test, farm.ed, rfg)
    q = Qualification(name, farm.label, p_ref, [], {sig.name: r},
                      headroom=farm.headroom(), meta={"p_ref_MW": p_ref,
                                                      "rfg": rfg.as_dict()})
    if r.status != "ok":
        q.requirements.append(ev.Requirement("run", f"the test run ({r.message})", 0.0, 1.0,
                                             ">=", "-", "the model"))
        return q
    q.requirements += ev.rfg_requirements(name, r.t, r.dp, theo, sig.meta["levels"],
                                          sig.windows, p_ref, rfg, "high load")
    need = rfg.test_share * p_ref
    h = q.headroom
    if name in ("lfsm-u", "fsm") and h["min_MW"] < need:
        q.meta["note"] = (f"the test asks {need:.3g} MW more power; the farm's headroom is "
                          f"{h['min_MW']:.3g} MW")
    return q
