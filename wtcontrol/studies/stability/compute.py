"""Linearised analysis of every regulator, the computation: the grid of operating points,
margins and modes, the python-control cross-check, the linear-against-nonlinear steps, the
tuning targets and trade-off sweeps, and the tasks of the worker processes.

The study's overview is in :mod:`wtcontrol.studies.stability`.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from wtcontrol.analysis import linear as wl
from wtcontrol.core.names import REGULATORS
from wtcontrol.models.island import build_island, island_inputs
from wtcontrol.models.wind import reference_series
from wtcontrol.simulation.run import simulate

__all__ = [
    "GRID_V", "GRID_BETA0", "QUICK_V", "QUICK_BETA0", "TARGETS", "TARGET_LOOPS",
    "PREVIOUS_DEFAULTS", "TUNED_KEYS", "LOCI", "SWEEPS", "DC_W", "GRID_W_MIN",
    "DISAGREEMENT_KINDS", "CROSS_CHECK_POINTS", "STEP_OUTPUTS", "STEP_MIN_PEAK", "REGULATORS",
    "islands", "file_label", "operating_inputs", "disagreement_kind", "disagreement_counts",
    "point_summary", "grid_row", "analyse_grid", "frequency_stats", "override_key",
    "GridJobs", "tuning_jobs", "tuning_study", "island36", "locus_summary", "rows_task",
    "job_task", "warm_task",
]

#: wind speeds of the grid [m/s]: partial load (6, 8), speed limit (9.6, 11), full load
#: (13, 16)
GRID_V = (6.0, 8.0, 9.6, 11.0, 13.0, 16.0)
#: pitch offsets of the grid [deg]: the default controller (-1), the pitch on its lower
#: limit (0) and the deloading offsets of Sec. 6.3 (3.3, 6.0)
GRID_BETA0 = (-1.0, 0.0, 3.3, 6.0)
#: the quick grid's wind speeds [m/s] and pitch offsets [deg] (tests)
QUICK_V = (8.0, 13.0)
QUICK_BETA0 = (3.3,)

#: tuning targets (the brief; Skogestad & Postlethwaite's usual PM >= 45 deg, and a damping
#: floor for the slowest electromechanical modes)
TARGETS = {"pm_deg": 45.0, "zeta": 0.3}
#: loops whose phase margin is a tuning target (the island frequency loop is bounded by the
#: hydro governors' tuning -- PM ~27 deg without wind, HydroParams -- and only reported)
TARGET_LOOPS = ("speed", "pitch", "freg f", "creg f", "preg P", "creg P")

#: the controller gains the tuning replaced, for the comparison table ("previous")
PREVIOUS_DEFAULTS = {
    "speed_kp": 10.0, "speed_ki": 4.0, "speed_t_filter": 0.1,
    "pitch_kp": 100.0, "pitch_ki": 20.0,
    "reg_k_fs": 10.0, "reg_k_fp": 500.0, "reg_k_ps": 0.5, "reg_k_pp": 30.0, "reg_t_fm": 0.1,
}
TUNED_KEYS = tuple(PREVIOUS_DEFAULTS)

#: root loci: (regulator, parameter, operating point (v, beta0))
LOCI = (
    ("f-reg", "reg_k_fs", (11.0, 0.0)),
    ("f-reg", "reg_k_fp", (11.0, 6.0)),
    ("p-reg", "reg_k_ps", (11.0, 0.0)),
    ("p-reg", "reg_k_pp", (11.0, 6.0)),
    ("p-reg", "pset_k_slow", (8.0, 3.3)),
    ("mppt", "speed_kp", (6.0, 0.0)),
    ("mppt", "pitch_kp", (16.0, 0.0)),
)

#: trade-off sweeps: (regulator, parameter, multipliers of the default)
SWEEPS = (
    ("f-reg", "reg_k_fs", (0.0, 0.5, 1.0, 2.0, 4.0)),
    ("f-reg", "reg_k_fp", (0.0, 0.5, 1.0, 1.4, 2.0)),
    ("p-reg", "reg_k_ps", (0.0, 1.0, 4.0, 8.0)),
    ("p-reg", "reg_k_pp", (0.0, 0.5, 1.0, 1.33, 2.0)),
)


# ------------------------------------------------------------------------------------------
def islands(case: str = "22%", extra=()) -> dict[str, Any]:
    """The island of Sec. 6.1 with the wind farm under each regulator.

    Parameters
    ----------
    case : {"22%", "36%"}
        The wind share of the island: Sec. 6.1 (22 %) or Sec. 6.5 (36 %, G2 and G5 out).
    extra : sequence
        Users' regulators (python-control systems or ``"module:factory"`` names), built
        beside the thesis's four.

    Returns
    -------
    dict of str to Assembly
        The island of each regulator, keyed by its label (MPPT, f-reg, P-reg, c-reg first,
        then the users' in their order).
    """
    out = {reg: build_island(regulator=reg, case=case) for reg in REGULATORS}
    for reg in extra:
        asm = build_island(regulator=reg, case=case)
        out[asm.meta["regulator"]] = asm
    return out


def file_label(reg: str) -> str:
    """A regulator's label as it appears in file names.

    Parameters
    ----------
    reg : str
        The regulator's label (``"f-reg"``, ``"module:factory"``).

    Returns
    -------
    str
        The label with every character other than a letter, a digit, ``-`` or ``_`` replaced
        by ``_``.
    """
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in reg)


def operating_inputs(asm, v: float) -> dict[str, float]:
    """The island's constant inputs at one wind speed, its load at the nominal level.

    Parameters
    ----------
    asm : Assembly
        The island (:func:`islands`).
    v : float
        Wind speed [m/s].

    Returns
    -------
    dict of str to float
        ``{"v": v, "P_load": load [MW]}``, the load of the island's case.
    """
    return {"v": float(v), "P_load": float(asm.meta["p_load_MW"])}


#: below this frequency [rad/s] a crossover python-control reports is at DC (``ss`` path)
DC_W = 1e-6
#: the lower end of our frequency grid [rad/s] (:func:`wtcontrol.analysis.linear.default_grid`)
GRID_W_MIN = 1e-4

#: why ``control.stability_margins`` disagrees with :func:`wtcontrol.analysis.linear.margins`:
#: one sentence per kind (each disagreement is put in exactly one kind by
#: :func:`disagreement_kind`)
DISAGREEMENT_KINDS = {
    "dc": "python-control's polynomial path (`ss`) puts a gain or phase crossover at ω ≈ 0 "
          "(below 1e-6 rad/s): the loop's state matrix has a zero eigenvalue (a neutral mode, "
          "a continuum of equilibria that the loop's input does not excite) that cancels in "
          "L(s) but not exactly in its polynomials, so L(0) is evaluated as 0/0 — the "
          "frequency response itself has no crossover there (|L| is flat down to 1e-12 rad/s), "
          "hence our margin is infinite or undefined.",
    "below_grid": "python-control puts the crossover between 1e-6 and 1e-4 rad/s, below our "
                  "frequency grid (periods beyond 17 h, longer than any run or dynamics the "
                  "model claims), where we do not look.",
    "ss": "python-control's polynomial path (`ss`) converts the 30+-state loop to "
          "transfer-function polynomials, whose roots are numerically wrong at this order "
          "(docs/model.md, Linear analysis: the 35-state island loop); our crossover comes "
          "from the state-space "
          "frequency response.",
    "frd": "python-control's frequency-response path (`frd`) sees only the 800 grid points we "
           "hand it, while ours refines each crossover on the exact response; a disagreement "
           "of this kind is the grid's resolution near a crossover (listed for inspection).",
    "error": "python-control raised an exception instead of returning margins (its message is "
             "in the table).",
}


def disagreement_kind(d: dict[str, Any]) -> str:
    """The kind of one disagreement with python-control.

    Parameters
    ----------
    d : dict
        One disagreement (keys ``quantity``, ``method`` and, but for an error,
        ``w_python_control``: python-control's crossover [rad/s]).

    Returns
    -------
    str
        Its key of :data:`DISAGREEMENT_KINDS`: ``"error"``, ``"dc"`` (the ``ss`` path's
        crossover below :data:`DC_W`), ``"below_grid"`` (below :data:`GRID_W_MIN`), else the
        path, ``"frd"`` or ``"ss"``.
    """
    if d["quantity"] == "error":
        return "error"
    w = d.get("w_python_control")
    if d["method"] == "ss" and w is not None and math.isfinite(w) and w < DC_W:
        return "dc"
    if w is not None and math.isfinite(w) and w < GRID_W_MIN:
        return "below_grid"
    return "frd" if d["method"] == "frd" else "ss"


def disagreement_counts(disagreements: list[dict[str, Any]]) -> dict[str, int]:
    """Number of disagreements with python-control per kind.

    Parameters
    ----------
    disagreements : list of dict
        The disagreements (their ``kind``, or the kind :func:`disagreement_kind` gives).

    Returns
    -------
    dict of str to int
        The count of each kind that occurs, in the order of :data:`DISAGREEMENT_KINDS`
        (kinds with none left out).
    """
    n = {k: 0 for k in DISAGREEMENT_KINDS}
    for d in disagreements:
        n[d.get("kind") or disagreement_kind(d)] += 1
    return {k: v for k, v in n.items() if v}


def _ct_disagreements(name: str, label: str, mine: wl.Margins, ctm: dict[str, Any]) -> list:
    """Compare python-control's margins with ours (its rule: gm closest to 1, pm smallest);
    each disagreement carries its ``kind`` (:data:`DISAGREEMENT_KINDS`)."""
    out = []
    cand = [g for g in (mine.gm, mine.gm_low) if g and g > 0]
    my_gm = min(cand, key=lambda g: abs(math.log(g))) if cand else math.inf
    if mine.gm == math.inf and mine.gm_low == 0:
        my_gm = math.inf
    my_pm = mine.pm_signed
    for method, res in ctm.items():
        if isinstance(res, str):
            out.append({"loop": name, "point": label, "method": method, "quantity": "error",
                        "ours": None, "python_control": res})
            continue
        gm, pm = res[0], res[1]
        if not _close(gm, my_gm, 0.01):
            out.append({"loop": name, "point": label, "method": method, "quantity": "gm",
                        "ours": my_gm, "python_control": gm, "w_python_control": res[3]})
        pm_ct = math.nan if math.isinf(pm) else pm
        if not _close(pm_ct, my_pm, 0.01, atol=0.05):
            out.append({"loop": name, "point": label, "method": method, "quantity": "pm",
                        "ours": my_pm, "python_control": pm, "w_python_control": res[4]})
    for d in out:
        d["kind"] = disagreement_kind(d)
    return out


def _close(a: float, b: float, rtol: float, atol: float = 0.0) -> bool:
    a, b = float(a), float(b)
    if math.isnan(a) and math.isnan(b):
        return True
    if math.isinf(a) or math.isinf(b):
        return a == b
    if math.isnan(a) or math.isnan(b):
        return False
    return abs(a - b) <= atol + rtol * max(abs(a), abs(b))


def _dp_dbeta(opp: wl.OperatingPoint, blocks=None) -> float:
    """dP_aero/dbeta [pu/deg] of the aerodynamics block at the point."""
    blk = next(b for b in (blocks or wl.linearisation.block_matrices(opp)) if b.name == "aero")
    return float(np.asarray(blk.D)[list(blk.output_labels).index("P_aero"),
                                   list(blk.input_labels).index("beta")])


#: the operating points (v [m/s], beta0 [deg]) at which every loop of every regulator is
#: cross-checked against ``control.stability_margins`` (both its paths): the Bode figures'
#: points -- partial load, speed limit, full load at the thesis's deloading offset (12 of the
#: 96 points, ~70 loops).  A sample: the ``frd`` path costs a frequency response per loop,
#: and over the whole grid the disagreements are of the kind the sample shows (``dc``).
CROSS_CHECK_POINTS = ((8.0, 3.3), (11.0, 3.3), (13.0, 3.3))


def _target_loops(asm) -> dict[str, tuple]:
    """The loops whose phase margin is a tuning target (:data:`TARGET_LOOPS`, users' too)."""
    return {k: x for k, x in wl.standard_loops(asm).items()
            if k in TARGET_LOOPS or k.startswith("user ")}


def _summary_of(pa: wl.PointAnalysis) -> dict[str, Any]:
    """What :func:`_grid_summary` needs of one point: the least-damped mode and the phase
    margin of each active target loop."""
    w = pa.worst
    targets = _target_loops(pa.opp.asm)
    return {"zeta": None if w is None else w.zeta, "text": None if w is None else w.describe(),
            "pm": {k: m.pm for k, m in pa.margins.items() if k in targets and m is not None}}


def point_summary(asm, prm: dict, v: float, b0: float) -> dict[str, Any]:
    """The least-damped mode and the target loops' phase margins at one operating point.

    The same operating point, modes and phase margins as :func:`grid_row`'s summary, without
    the margins the tuning does not need (:func:`wtcontrol.analysis.linear.phase_margin`
    alone, on the blocks' matrices).

    Parameters
    ----------
    asm : Assembly
        The island (:func:`islands`).
    prm : dict
        Parameter overrides (a trade-off sweep's gain, the previous defaults).
    v : float
        Wind speed [m/s].
    b0 : float
        Pitch offset beta0 [deg].

    Returns
    -------
    dict
        ``zeta`` (the least-damped mode's damping ratio, None without modes), ``text`` (its
        description) and ``pm`` (phase margin [deg] of each active loop of
        :data:`TARGET_LOOPS` and of users' loops).
    """
    opp = wl.operating_point(asm, operating_inputs(asm, v), {**prm, "pitch_beta0": b0})
    w = wl.worst_damping(wl.modes(wl.linearize(opp)))
    blocks = wl.linearisation.block_matrices(opp)  # matrices only (no python-control objects)
    pm = {}
    for name, (sig, cons) in _target_loops(asm).items():
        lp = wl.open_loop(opp, sig, cons, name=name, blocks=blocks)
        if lp.active:
            pm[name] = wl.phase_margin(lp.L)
    return {"zeta": None if w is None else w.zeta, "text": None if w is None else w.describe(),
            "pm": pm}


def grid_row(asm, reg: str, v: float, b0: float, steps: bool, cross_check: bool):
    """One operating point of the grid: its point, modes, loop margins and steps.

    Parameters
    ----------
    asm : Assembly
        The island (:func:`islands`).
    reg : str
        The regulator's label.
    v : float
        Wind speed [m/s].
    b0 : float
        Pitch offset beta0 [deg].
    steps : bool
        Compare the linear and nonlinear responses to wind and load steps.
    cross_check : bool
        Cross-check every loop's margins against ``control.stability_margins``.

    Returns
    -------
    row : dict
        The point's entry of the report's grid (branch, signals, dP/dbeta, neutral states
        and kinks, least-damped and slowest modes, each loop's margins, the steps).
    disagreements : list of dict
        The cross-check's disagreements (each with its ``kind``).
    summary : dict
        What the tuning needs of the point, as :func:`point_summary` returns it.
    analysis : PointAnalysis
        The point's analysis (:func:`wtcontrol.analysis.linear.analyse_point`), for the
        figures.
    """
    opp = wl.operating_point(asm, operating_inputs(asm, v), {"pitch_beta0": b0})
    pa = wl.analyse_point(opp, cross_check=cross_check)
    label = f"{reg} {v:g} m/s {b0:g} deg"
    loops, dis = {}, []
    for name, mg in pa.margins.items():
        loops[name] = None if mg is None else mg.as_dict()
        if mg is not None and cross_check:
            dis += _ct_disagreements(name, label, mg, pa.ct[name])
    w, s, n = pa.worst, pa.slowest, pa.neutral
    sig = opp.signals()
    row = {
        "regulator": reg, "v": v, "beta0": b0, "branch": opp.branch,
        "omega": sig["omega"], "beta": sig["beta"], "P_g": sig["P_g"],
        "dP_dbeta": _dp_dbeta(opp, pa.blocks), "residual": opp.residual,
        "neutral_held": [x["held"] for x in opp.neutral],
        "neutral_mode": None if n is None else n.as_dict(),
        "kinks": sorted(opp.kinks), "stable": pa.stable,
        "worst": None if w is None else w.as_dict(),
        "worst_text": None if w is None else w.describe(),
        "slowest": None if s is None else s.as_dict(),
        "slowest_text": None if s is None else s.describe(),
        "loops": loops,
        "cross_checked": bool(cross_check),
    }
    if steps:
        row["steps"] = _steps(opp)
    return row, dis, _summary_of(pa), pa


def analyse_grid(asms: dict[str, Any], winds, betas, steps: bool = True,
                 cross_check=True) -> tuple[list[dict], list[dict], dict]:
    """Every regulator at every (v, beta0), in this process.

    The study's :func:`~wtcontrol.studies.stability.main` spreads the same rows
    (:func:`grid_row`) over worker processes (:func:`rows_task`).

    Parameters
    ----------
    asms : dict of str to Assembly
        The island of each regulator (:func:`islands`).
    winds : sequence of float
        Wind speeds [m/s].
    betas : sequence of float
        Pitch offsets beta0 [deg].
    steps : bool
        Compare the linear and nonlinear step responses at every point.
    cross_check : bool or sequence of (float, float)
        Cross-check against ``control.stability_margins``: at every point (True), nowhere
        (False), or at the (v, beta0) points given.

    Returns
    -------
    rows : list of dict
        One row per regulator and point (:func:`grid_row`).
    disagreements : list of dict
        The cross-check's disagreements.
    keep : dict
        The PointAnalysis of each ``(regulator, v, beta0)``.
    """
    rows, disagreements, keep = [], [], {}
    for reg, asm in asms.items():
        for v in winds:
            for b0 in betas:
                cc = cross_check if isinstance(cross_check, bool) else \
                    (v, b0) in set(cross_check)
                row, dis, _, pa = grid_row(asm, reg, v, b0, steps, cc)
                keep[(reg, v, b0)] = pa
                rows.append(row)
                disagreements += dis
    return rows, disagreements, keep


#: outputs compared in the steps, and the peak deviation below which an output is left out
#: of the relative error (its ratio is noise): omega and P_g 1e-4 pu, beta 0.01 deg, f 1e-5 pu
STEP_OUTPUTS = ("omega", "P_g", "beta", "f")
STEP_MIN_PEAK = {"omega": 1e-4, "P_g": 1e-4, "beta": 1e-2, "f": 1e-5}


def _steps(opp: wl.OperatingPoint) -> dict[str, Any]:
    """Wind +0.2 (+0.05) m/s and load +2 (+0.5) MW on the nonlinear system and the linear
    model."""
    out = {}
    names = [b.name for b in opp.asm.blocks]
    modes = ("surface", "track") if "pset" in names else ("surface",)

    def one(label, inp, size, **kw):
        c = wl.step_compare(opp, inp, size, t_end=60.0, outputs=STEP_OUTPUTS,
                            min_peak=STEP_MIN_PEAK, **kw)
        out[label] = {"rel_error": c.rel_error, "peak": c.peak,
                      "worst": c.worst if c.rel_error else None, "status": c.status, **kw}

    for sm in modes:
        one(f"wind+0.2 ({sm})", "v", 0.2, setpoint_mode=sm)
    one("wind+0.05", "v", 0.05)
    # load step: frequency falls, the regulators lower the pitch -- take the backward side
    # where the pitch sits on its lower limit (OperatingPoint.kinks)
    sides = {k: -1 for k in opp.kinks if k.endswith("beta_f")}
    one("load+2MW", "P_load", 2.0, sides=sides)
    one("load+0.5MW", "P_load", 0.5, sides=sides)
    return out


def _grid_summary(asm, prm: dict, winds, betas, points: dict | None = None) -> dict[str, Any]:
    """Worst damping and smallest target-loop phase margin over a grid, with where.
    ``points[(v, b0)]``: the per-point summaries already computed (the others are computed
    here and added to it)."""
    zmin, pmmin = (math.inf, None), (math.inf, None)
    for v in winds:
        for b0 in betas:
            ps = None if points is None else points.get((v, b0))
            if ps is None:
                ps = point_summary(asm, prm, v, b0)
                if points is not None:
                    points[(v, b0)] = ps
            if ps["zeta"] is not None and ps["zeta"] < zmin[0]:
                zmin = (ps["zeta"], f"{v:g} m/s, {b0:g} deg: {ps['text']}")
            for name, pm in ps["pm"].items():
                if not math.isnan(pm) and pm < pmmin[0]:
                    pmmin = (pm, f"{name} at {v:g} m/s, {b0:g} deg")
    return {"zeta_min": zmin[0], "zeta_where": zmin[1], "pm_min": pmmin[0],
            "pm_where": pmmin[1]}


def frequency_stats(asm, prm: dict, duration: float) -> dict[str, float]:
    """The island's frequency in the reference normal wind at beta0 = 3.3 deg (Sec. 6.4).

    Parameters
    ----------
    asm : Assembly
        The island (:func:`islands`).
    prm : dict
        Parameter overrides (the pitch offset is set to 3.3 deg).
    duration : float
        Length of the run [s], from the start of the reference normal series.

    Returns
    -------
    dict
        ``f_std_Hz``, ``f_min_Hz``, ``f_max_Hz`` (the frequency's standard deviation, minimum
        and maximum [Hz]), ``beta_max`` (the largest pitch angle [deg]) and ``status`` (the
        run's).
    """
    ser = reference_series("normal", duration=duration)
    r = simulate(asm, island_inputs(asm, ser), duration, params={**prm, "pitch_beta0": 3.3})
    f = r["f_Hz"]
    return {"f_std_Hz": float(np.std(f)), "f_min_Hz": float(np.min(f)),
            "f_max_Hz": float(np.max(f)), "beta_max": float(np.max(r["beta"])),
            "status": r.status}


def override_key(asm, prm: dict) -> tuple:
    """The parameter overrides that differ from the assembly's defaults.

    A sweep's multiplier 1 is the default itself: its key is the default grid's, ``()``,
    and it shares that grid's summaries.

    Parameters
    ----------
    asm : Assembly
        The island whose parameters are the defaults.
    prm : dict
        Parameter overrides.

    Returns
    -------
    tuple of (str, object)
        The ``(name, value)`` pairs whose value differs from the assembly's (or is not a
        number), sorted.
    """
    out = []
    for k, v in prm.items():
        try:
            same = float(v) == float(asm.params[k])
        except (TypeError, ValueError):
            same = False
        if not same:
            out.append((k, v))
    return tuple(sorted(out))


class GridJobs:
    """Per-point summaries and frequency statistics of each grid, computed once.

    A grid is a (regulator, case, overrides) over the same wind speeds and pitch offsets;
    its summaries are filled by worker processes ahead of time
    (:func:`~wtcontrol.studies.stability.main`, :func:`job_task`) or computed here on demand.

    Parameters
    ----------
    winds : sequence of float
        Wind speeds of every grid [m/s].
    betas : sequence of float
        Pitch offsets of every grid [deg].
    dur : float
        Length of the normal-wind run of :func:`frequency_stats` [s].

    Attributes
    ----------
    points : dict
        ``{(label, case, override key): {(v, beta0): point summary}}``
        (:func:`point_summary`).
    fstds : dict
        ``{(label, case, override key): frequency statistics}`` (:func:`frequency_stats`).
    """

    def __init__(self, winds, betas, dur: float):
        self.winds, self.betas, self.dur = winds, betas, dur
        self.points: dict[tuple, dict] = {}
        self.fstds: dict[tuple, dict] = {}

    def summary(self, label: str, case: str, asm, prm: dict) -> dict[str, Any]:
        """Worst damping, smallest target-loop phase margin and frequency statistics of a grid.

        Parameters
        ----------
        label : str
            The regulator's label.
        case : {"22%", "36%"}
            The island's case.
        asm : Assembly
            The island.
        prm : dict
            Parameter overrides.

        Returns
        -------
        dict
            ``zeta_min`` and ``zeta_where`` (the least damping ratio over the grid and
            where), ``pm_min`` and ``pm_where`` (the smallest target-loop phase margin
            [deg] and where), and the keys of :func:`frequency_stats`.
        """
        key = (label, case, override_key(asm, prm))
        out = _grid_summary(asm, prm, self.winds, self.betas, self.points.setdefault(key, {}))
        if key not in self.fstds:
            self.fstds[key] = frequency_stats(asm, prm, self.dur)
        return {**out, **self.fstds[key]}


def tuning_jobs(asms: dict, quick: bool) -> list[tuple[str, dict]]:
    """The grids the tuning study evaluates, in its order.

    Parameters
    ----------
    asms : dict of str to Assembly
        The 22 % island of each regulator.
    quick : bool
        The quick study's sweeps (one gain, multipliers 0 and 1).

    Returns
    -------
    list of (str, dict)
        ``(regulator, overrides)``: each regulator at the defaults and at the previous
        defaults, then every sweep's gain values.
    """
    out = []
    for reg, asm in asms.items():
        out.append((reg, {}))
        out.append((reg, {k: v for k, v in PREVIOUS_DEFAULTS.items() if k in asm.params}))
    for reg, key, mults in (SWEEPS[1:2] if quick else SWEEPS):
        k0 = float(asms[reg].params[key])
        out += [(reg, {key: k0 * m}) for m in ((0.0, 1.0) if quick else mults)]
    return out


def tuning_study(asms: dict, quick: bool, jobs: GridJobs | None = None) -> dict[str, Any]:
    """The tuning targets at the new and the previous defaults, and the trade-off sweeps.

    The targets (:data:`TARGETS`) over the 22 % grid against the frequency std in the normal
    wind at 3.3 deg (Sec. 6.4); 1-D sweeps of the gains of :data:`SWEEPS` around the new
    defaults.

    Parameters
    ----------
    asms : dict of str to Assembly
        The 22 % island of each regulator.
    quick : bool
        The quick grid (:data:`QUICK_V`, :data:`QUICK_BETA0`), 60-s runs and one sweep;
        else the full grid and 600-s runs.
    jobs : GridJobs, optional
        The summaries already computed (by worker processes); default: compute them here.

    Returns
    -------
    dict
        ``targets``, ``grid`` (its ``v`` and ``beta0``), ``f_series`` (the wind of the
        frequency statistics), ``now`` and ``previous`` (each regulator's
        :meth:`GridJobs.summary`) and ``sweeps`` (one entry per gain value: regulator,
        key, multiplier, value and the summary).
    """
    winds = QUICK_V if quick else GRID_V
    betas = QUICK_BETA0 if quick else GRID_BETA0
    dur = 60.0 if quick else 600.0
    jobs = jobs or GridJobs(winds, betas, dur)
    prev = dict(PREVIOUS_DEFAULTS)
    out: dict[str, Any] = {"targets": TARGETS, "grid": {"v": winds, "beta0": betas},
                           "f_series": f"reference normal wind, {dur:g} s, beta0 = 3.3 deg",
                           "now": {}, "previous": {}, "sweeps": []}
    for reg, asm in asms.items():
        out["now"][reg] = jobs.summary(reg, "22%", asm, {})
        prv = {k: v for k, v in prev.items() if k in asm.params}
        out["previous"][reg] = jobs.summary(reg, "22%", asm, prv)
    sweeps = SWEEPS[1:2] if quick else SWEEPS
    for reg, key, mults in sweeps:
        asm = asms[reg]
        k0 = float(asm.params[key])
        for m in ((0.0, 1.0) if quick else mults):
            prm = {key: k0 * m}
            out["sweeps"].append({"regulator": reg, "key": key, "mult": m, "value": k0 * m,
                                  **jobs.summary(reg, "22%", asm, prm)})
    return out


def island36(quick: bool, extra=(), jobs: GridJobs | None = None,
             asms: dict | None = None) -> dict[str, Any]:
    """The 36 % case (Sec. 6.5) with the new defaults: a check of the tuning, not a target.

    Parameters
    ----------
    quick : bool
        The quick grid and 60-s runs; else the full grid and 600-s runs.
    extra : sequence
        Users' regulators, analysed beside the thesis's four.
    jobs : GridJobs, optional
        The summaries already computed; default: compute them here.
    asms : dict of str to Assembly, optional
        The 36 % island of each regulator; default :func:`islands` ``("36%", extra)``.

    Returns
    -------
    dict of str to dict
        Each regulator's :meth:`GridJobs.summary`: worst damping and target-loop margins
        over the grid, frequency statistics.
    """
    asms = asms if asms is not None else islands("36%", extra)
    winds = QUICK_V if quick else GRID_V
    betas = QUICK_BETA0 if quick else GRID_BETA0
    dur = 60.0 if quick else 600.0
    jobs = jobs or GridJobs(winds, betas, dur)
    return {reg: jobs.summary(reg, "36%", a, {}) for reg, a in asms.items()}


def locus_summary(asm, reg: str, key: str, point, gains, ev) -> dict[str, Any]:
    """What a root locus shows: the worst damping at each gain and the ranges it implies.

    Parameters
    ----------
    asm : Assembly
        The island.
    reg : str
        The regulator's label.
    key : str
        The parameter varied.
    point : tuple of float
        The operating point (v [m/s], beta0 [deg]).
    gains : numpy.ndarray
        The gains of the locus.
    ev : numpy.ndarray
        The closed-loop eigenvalues at each gain, one row per gain
        (:func:`wtcontrol.analysis.linear.gain_locus`).

    Returns
    -------
    dict
        ``regulator``, ``key``, ``point``, ``chosen`` (the default gain), ``gains``,
        ``zeta_min`` (the least damping ratio at each gain, neutral modes left out),
        ``zeta_at_chosen``, ``range_ok`` (the gains swept that meet the damping target),
        ``unstable`` (those with a right-half-plane mode) and ``swept`` (the range).
    """
    chosen = float(asm.params[key])
    zeta = []
    for row in ev:
        live = row[np.abs(row) > wl.NEUTRAL_TOL]
        zeta.append(float(np.min(-live.real / np.abs(live))))
    zeta = np.array(zeta)
    ok = gains[zeta >= TARGETS["zeta"]]
    unstable = gains[zeta < 0]
    at = wl.gain_locus(wl.operating_point(asm, operating_inputs(asm, point[0]),
                                          {"pitch_beta0": point[1]}), key, [chosen])[0]
    live = at[np.abs(at) > wl.NEUTRAL_TOL]
    below = unstable[unstable < chosen]
    above = unstable[unstable > chosen]
    txt = []
    if below.size:
        txt.append(f"k ≤ {below.max():.3g}")
    if above.size:
        txt.append(f"k ≥ {above.min():.3g}")
    return {"regulator": reg, "key": key, "point": point, "chosen": chosen,
            "gains": gains, "zeta_min": zeta,
            "zeta_at_chosen": float(np.min(-live.real / np.abs(live))),
            "range_ok": (f"{ok.min():.3g} ≤ k ≤ {ok.max():.3g} (of the range swept)"
                         if ok.size else "no gain swept"),
            "unstable": " and ".join(txt) or "none in the range swept",
            "swept": [float(gains.min()), float(gains.max())]}


# -- worker processes (wtcontrol.runtime.workers: forkserver, one BLAS thread) -------------
_WORKER_ASMS: dict[tuple, Any] = {}


def _worker_asm(spec: str, case: str):
    if (spec, case) not in _WORKER_ASMS:
        _WORKER_ASMS[(spec, case)] = build_island(regulator=spec, case=case)
    return _WORKER_ASMS[(spec, case)]


def rows_task(spec: str, reg: str, points, steps: bool, sample=()) -> tuple[list, float]:
    """Grid rows in a worker process (:func:`grid_row`).

    Parameters
    ----------
    spec : str
        The regulator argument of ``build_island`` (a thesis regulator's name or
        ``"module:factory"``); the worker builds the 22 % island once.
    reg : str
        The regulator's label in the rows.
    points : sequence of (float, float)
        The (v [m/s], beta0 [deg]) points.
    steps : bool
        Compare the linear and nonlinear step responses.
    sample : sequence of (float, float)
        The points cross-checked against ``control.stability_margins``.

    Returns
    -------
    rows : list of tuple
        ``(row, disagreements, summary)`` of each point, as :func:`grid_row` returns them.
    cpu_s : float
        CPU time of the task [s].
    """
    from wtcontrol.runtime.workers import in_worker

    in_worker()
    c0 = time.process_time()
    asm = _worker_asm(spec, "22%")
    sample = {tuple(p) for p in sample}
    return [grid_row(asm, reg, v, b0, steps, (v, b0) in sample)[:3] for v, b0 in points], \
        time.process_time() - c0


def warm_task() -> float:
    """Compile the kernels of an operating point's analysis ahead of the study, in a worker.

    The first point a process analyses compiles the finite-difference linearisation
    (:func:`wtcontrol.engine.jacobian.linearize_fd`), the block kernels python-control's
    path calls and the frequency responses; on a cold cache each of the study's three
    processes would compile them (the kernels other than the linearisation in all three),
    the others waiting for the linearisation's.  One point of the first
    regulator, analysed and cross-checked as :func:`grid_row` does, puts them in numba's
    on-disk cache, from which the study's processes then load them (``wtcontrol
    reproduce`` queues this behind the Chapter 6 cases, while its own process draws their
    figures).  Nothing it computes is kept but this worker's island (:func:`rows_task`
    builds the same one).

    Returns
    -------
    float
        CPU time of the task [s].
    """
    from wtcontrol.runtime.workers import in_worker

    in_worker()
    c0 = time.process_time()
    reg = REGULATORS[0]
    v, b0 = CROSS_CHECK_POINTS[0]
    asm = _worker_asm(reg, "22%")
    opp = wl.operating_point(asm, operating_inputs(asm, v), {"pitch_beta0": b0})
    wl.analyse_point(opp, cross_check=True)
    return time.process_time() - c0


def job_task(spec: str, case: str, prm: dict, points, dur: float) -> tuple[dict, float]:
    """Per-point summaries and the frequency statistics of one grid, in a worker process.

    Parameters
    ----------
    spec : str
        The regulator argument of ``build_island``.
    case : {"22%", "36%"}
        The island's case.
    prm : dict
        Parameter overrides.
    points : sequence of (float, float)
        The (v [m/s], beta0 [deg]) points to summarise.
    dur : float
        Length of the normal-wind run [s].

    Returns
    -------
    result : dict
        ``points`` (:func:`point_summary` of each point) and ``fstd``
        (:func:`frequency_stats`).
    cpu_s : float
        CPU time of the task [s].
    """
    from wtcontrol.runtime.workers import in_worker

    in_worker()
    c0 = time.process_time()
    asm = _worker_asm(spec, case)
    return {"points": {(v, b0): point_summary(asm, prm, v, b0) for v, b0 in points},
            "fstd": frequency_stats(asm, prm, dur)}, time.process_time() - c0
