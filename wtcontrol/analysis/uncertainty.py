"""The robustness map's library: the uncertain parameters the thesis leaves open,
designs over them, the model overrides of a design point, the verdict rule, Sobol indices,
the crossover finder and the least-deloading search.

The study that runs it is :mod:`wtcontrol.studies.robustness`; nothing here simulates.

Uncertain parameters (:data:`PARAMETERS`, each with its range, unit and the source of the
range):

=================  ===============  ======  ===============================================
name               range            unit    what
=================  ===============  ======  ===============================================
``t_w``            1.0 - 3.0        s       water starting time of every hydro unit; governor
                                            K_p, K_i recomputed by Kundur's rule
``gov_scale``      0.6 - 1.4        -       both governor gains (K_p, K_i) times this factor
``ti``             0.144 - 0.225    -       normal-wind turbulence intensity at 8.5 m/s
``spacing_d``      3 - 10           D       turbine spacing of the farm's layout
``inertia_scale``  0.8 - 1.6        -       inertia constant H of every hydro unit times this
``d_load``         0 - 2            pu/pu   load damping (frequency dependence of the load)
``wind_share``     0.15 - 0.45      -       wind farm rating / hydro capacity (crossover only)
``layout``         0 - 1            -       0 the compact layout, 1 the row (wind.farm_scale)
``decay_scale``    0.67 - 1.33      -       both coherence decay factors times this
``lf_level``       0 - 1.5          -       level of the low-frequency spectrum
``speed_kp_scale`` 0.5 - 1.5        -       the torque PI's k_p times this (+/- 50 %)
``speed_ki_scale`` 0.5 - 1.5        -       the torque PI's k_i times this
``k_fs_scale`` ..  0.5 - 1.5        -       k_fs, k_fp, k_ps, k_pp times this (four scales)
=================  ===============  ======  ===============================================

All but the wind share span the robustness map; the claims of Secs. 6.3-6.6 are defined at the
thesis's two wind shares (22 % and 36 %), so the wind share is the axis of the crossover
search (:func:`crossover_share`) rather than a map parameter.

Verdict rule (:func:`verdict`), for a claim whose *seed share* -- the fraction of the wind
series in which it holds -- is s_p at design point p:

* **robust** -- s_p >= 0.9 at >= 90 % of the design points;
* **does not hold** -- s_p <= 0.1 at >= 90 % of the points;
* **depends on X** -- otherwise, with >= 10 design points, if one threshold on one
  parameter X separates the points where it holds more often than not (s_p >= 0.5) from
  those where it does not, for >= 85 % of the points, with >= 10 % of the points on each
  side (a decision stump; the boundary is the midpoint between the two design values it
  falls between): "holds for X < c";
* **depends on the series** -- otherwise (no single parameter boundary explains it; the
  mean share says which way it leans).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.params import ParameterError

__all__ = [
    "UncertainParameter",
    "PARAMETERS",
    "MAP_PARAMETERS",
    "REGULATOR_GAINS",
    "SPEED_GAINS",
    "parameter",
    "design",
    "DESIGN_METHODS",
    "model_overrides",
    "wind_overrides",
    "farm_rating_MVA",
    "HOLD_SHARE",
    "FAIL_SHARE",
    "POINT_SHARE",
    "STUMP_ACCURACY",
    "STUMP_MIN_SIDE",
    "verdict",
    "sensitivity",
    "crossover_share",
    "least_offset",
    "band",
]


@dataclass(frozen=True)
class UncertainParameter:
    """One parameter the thesis leaves open, with its range, unit, nominal value and source.

    Parameters
    ----------
    name : str
        The parameter's name in designs and points (``"t_w"``, ``"gov_scale"``, ...).
    label : str
        Its name in reports.
    lo : float
        The lower end of its range [unit].
    hi : float
        The upper end of its range [unit].
    unit : str
        Its unit (``"s"``, ``"D"``, ``"pu/pu"``; ``"-"`` for a factor).
    nominal : float
        Its value in the default model [unit], inside [lo, hi].
    source : str
        Where the range comes from (a public reference, thesis section, or "chosen: why").
    step : float
        The grid the design values are rounded to [unit], so that runs are shared between
        design points and wind fields between cases.
    used_in : str
        ``"map"`` (a parameter of the robustness map) or ``"crossover"`` (the axis of the
        crossover search).

    Raises
    ------
    ParameterError
        If not ``lo < hi``, ``step > 0`` and ``lo <= nominal <= hi``.
    """

    name: str
    label: str
    lo: float
    hi: float
    unit: str
    nominal: float
    source: str
    step: float
    used_in: str = "map"

    def __post_init__(self) -> None:
        if not (self.lo < self.hi and self.step > 0 and self.lo <= self.nominal <= self.hi):
            raise ParameterError(f"uncertain parameter {self.name}: need lo < hi, step > 0 and "
                                 f"lo <= nominal <= hi, got {self}")

    def round(self, x: np.ndarray) -> np.ndarray:
        """Values rounded to the parameter's grid and kept inside its range.

        Parameters
        ----------
        x : array_like
            Values [unit].

        Returns
        -------
        numpy.ndarray
            ``x`` rounded to multiples of :attr:`step` and clipped to [lo, hi].
        """
        r = np.round(np.asarray(x, float) / self.step) * self.step
        return np.clip(np.round(r, 10), self.lo, self.hi)


def _ti(turb_class: str, percentile: str) -> float:
    from ..models.wind import Turbulence

    return Turbulence("NTM", turb_class, percentile).sigma(8.5) / 8.5


PARAMETERS: tuple[UncertainParameter, ...] = (
    UncertainParameter(
        "t_w", "water starting time T_w", 1.0, 3.0, "s", 2.28,
        "IEEE WG 1992 typical 1-2 s to 3 s, inside Kundur (1994, Ch. 9) 0.5-4 s; nominal the "
        "calibration (wtcontrol.analysis.calibration); governor gains recomputed by kundur_gains", 0.01),
    UncertainParameter(
        "gov_scale", "governor gain scale", 0.6, 1.4, "-", 1.0,
        "chosen among stable settings: K_p and K_i by Kundur's rule times 0.6-1.4; the "
        "linearised 22 % and 36 % islands are stable at every corner of "
        "(T_w 1-3 s, scale 0.6-1.4, inertia x0.8-1.6, D 0-2) (checked with "
        "wtcontrol.models.island.linearize_island; x1.6 destabilises the 36 % island at "
        "T_w 3 s, inertia x1.6, D 0)", 0.01),
    UncertainParameter(
        "ti", "normal-wind turbulence intensity", round(_ti("C", "expected"), 4),
        round(_ti("A", "90%"), 4), "-", round(_ti("B", "expected"), 4),
        "IEC 61400-1 ed. 3 NTM at 8.5 m/s: class C expected sigma (14.4 %) to class A 90 % "
        "quantile (22.5 %); nominal class B expected (16.8 %, wind.NORMAL_TURBULENCE)", 0.005),
    UncertainParameter(
        "spacing_d", "farm spacing (coherence)", 3.0, 10.0, "D", 7.0,
        "turbine spacing of the farm's layout in rotor diameters: 3 D (tight rows) to 10 D; "
        "nominal 7 D (the compact layout, Horns Rev 1's grid: wind.farm_scale.COMPACT_SPACING_D).  "
        "Closer rotors are more coherent: the farm average keeps more of the fluctuation",
        0.5),
    UncertainParameter(
        "inertia_scale", "island inertia scale", 0.8, 1.6, "-", 1.0,
        "H of every unit times 0.8-1.6: thesis Table 6.1 (H = 2 and 3 s) against Kundur (1994) "
        "Table 3.2, hydraulic units H = 2-4 s; the governor gains follow by Kundur's rule "
        "(M = 2 E_k / S)", 0.01),
    UncertainParameter(
        "d_load", "load damping D", 0.0, 2.0, "pu/pu", 0.0,
        "thesis Sec. 6.1: D = 0 (constant-power loads); Kundur (1994, Sec. 11.1) typical "
        "D = 1-2 (% load per % frequency)", 0.05),
    UncertainParameter(
        "wind_share", "wind share", 0.15, 0.45, "-", 61.5 / 285.0,
        "chosen: 15-45 % around the thesis's 22 % and 36 % (Secs. 6.1, 6.5); realised by "
        "scaling the farm rating in the 22 % island (share = S_farm / 285 MVA; the load and "
        "the six units unchanged)", 0.05, used_in="crossover"),
    # the farm-scale wind model's own parameters (wtcontrol.models.wind.farm_scale)
    UncertainParameter(
        "layout", "farm layout (0 compact, 1 row)", 0.0, 1.0, "-", 0.0,
        "0: the compact layout, rows of 5 across the wind, 4 deep (wind.farm_scale.layout_xy, "
        "Horns Rev 1's grid); 1: one row of 20 across the wind (the layout the IEC model was "
        "used on); the design rounds to one or the other", 1.0),
    UncertainParameter(
        "decay_scale", "coherence decay scale", 2.0 / 3.0, 4.0 / 3.0, "-", 1.0,
        "both decay factors of the coherence between turbines times this: Schlez & Infield "
        "(1998)'s +/- 5 on A_long = 15 sigma_u / V (x0.67-1.33) and on A_lat = 17.5 sigma_u "
        "(x0.71-1.29) (wind.farm_scale.DECAY_SCALE_RANGE)", 0.01),
    UncertainParameter(
        "lf_level", "low-frequency level", 0.0, 1.5, "-", 1.0,
        "the low-frequency spectrum's level (wind.farm_scale.LF_LEVEL: 1 continues Kaimal's "
        "inertial-range law below ~3 h), from none (Kaimal only) to 1.5 (chosen around the "
        "nominal; the 10-min TI is held at the point's sigma_1)", 0.05),
    # the turbine's speed PI and the regulators' gains: +/- 50 % around the chosen values
    UncertainParameter(
        "speed_kp_scale", "speed-PI k_p scale", 0.5, 1.5, "-", 1.0,
        "the torque PI's k_p (params.SpeedParams.kp, 8 pu/pu, chosen in "
        "wtcontrol.studies.stability) times 0.5-1.5 (+/- 50 %)", 0.01),
    UncertainParameter(
        "speed_ki_scale", "speed-PI k_i scale", 0.5, 1.5, "-", 1.0,
        "the torque PI's k_i (params.SpeedParams.ki, 4 pu/(pu s), chosen) times 0.5-1.5", 0.01),
    UncertainParameter(
        "k_fs_scale", "f-reg speed-side gain scale", 0.5, 1.5, "-", 1.0,
        "k_fs (params.RegulatorParams, 4 pu/pu, chosen in wtcontrol.studies.stability) times "
        "0.5-1.5 (+/- 50 %); f-reg and c-reg", 0.01),
    UncertainParameter(
        "k_fp_scale", "f-reg pitch-side gain scale", 0.5, 1.5, "-", 1.0,
        "k_fp (250 deg/pu, chosen) times 0.5-1.5; f-reg and c-reg", 0.01),
    UncertainParameter(
        "k_ps_scale", "P-reg speed-side gain scale", 0.5, 1.5, "-", 1.0,
        "k_ps (0.3 pu/pu, chosen) times 0.5-1.5; P-reg and c-reg", 0.01),
    UncertainParameter(
        "k_pp_scale", "P-reg pitch-side gain scale", 0.5, 1.5, "-", 1.0,
        "k_pp (45 deg/pu, chosen) times 0.5-1.5; P-reg and c-reg", 0.01),
)
REGULATOR_GAINS = {"k_fs_scale": "reg_k_fs", "k_fp_scale": "reg_k_fp",
                   "k_ps_scale": "reg_k_ps", "k_pp_scale": "reg_k_pp"}
"""The regulator-gain scales and the parameters they multiply (every regulator's system has
all four; MPPT has none)."""
SPEED_GAINS = {"speed_kp_scale": "speed_kp", "speed_ki_scale": "speed_ki"}
MAP_PARAMETERS = tuple(p for p in PARAMETERS if p.used_in == "map")


def parameter(name: str) -> UncertainParameter:
    """The uncertain parameter of :data:`PARAMETERS` with a given name.

    Parameters
    ----------
    name : str
        Its name (``"t_w"``, ``"ti"``, ...).

    Returns
    -------
    UncertainParameter
        The parameter.

    Raises
    ------
    ParameterError
        If no parameter has that name.
    """
    for p in PARAMETERS:
        if p.name == name:
            return p
    raise ParameterError(f"unknown uncertain parameter {name!r}; known "
                         f"{[p.name for p in PARAMETERS]}")


DESIGN_METHODS = ("lhs", "sobol", "saltelli")


def design(method: str, n: int, seed: int = 0,
           params: Sequence[UncertainParameter] = MAP_PARAMETERS) -> np.ndarray:
    """Design points over the uncertain parameters, in physical units.

    Each column is rounded to its parameter's grid (:attr:`UncertainParameter.step`).  The
    same ``seed`` gives the same design.

    Parameters
    ----------
    method : str
        ``"lhs"`` (scipy.stats.qmc Latin hypercube, ``n`` points), ``"sobol"`` (scrambled
        Sobol sequence, ``n`` points; n a power of 2 keeps its balance) or ``"saltelli"``
        (SALib's Saltelli/Sobol sample for first-order and total Sobol indices, ``n`` base
        samples, n (d + 2) points for d parameters).
    n : int
        The number of points (or base samples), positive.
    seed : int
        The seed of the sequence.
    params : sequence of UncertainParameter
        The parameters spanned (default :data:`MAP_PARAMETERS`).

    Returns
    -------
    numpy.ndarray
        The points, shape (points, len(params)).

    Raises
    ------
    ParameterError
        If ``method`` is not one of :data:`DESIGN_METHODS` or ``n`` is not a positive
        integer.
    """
    if method not in DESIGN_METHODS:
        raise ParameterError(f"design method {method!r}; choose one of {DESIGN_METHODS}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ParameterError(f"design: number of points must be a positive integer, got {n!r}")
    d = len(params)
    lo = np.array([p.lo for p in params])
    hi = np.array([p.hi for p in params])
    if method == "saltelli":
        from SALib.sample import sobol as salib_sobol

        x = salib_sobol.sample(problem(params), int(n), calc_second_order=False, seed=seed)
    else:
        from scipy.stats import qmc

        if method == "lhs":
            u = qmc.LatinHypercube(d=d, seed=seed).random(int(n))
        else:
            u = qmc.Sobol(d=d, scramble=True, seed=seed).random(int(n))
        x = qmc.scale(u, lo, hi)
    return np.column_stack([p.round(x[:, j]) for j, p in enumerate(params)])


def problem(params: Sequence[UncertainParameter] = MAP_PARAMETERS) -> dict[str, Any]:
    """The SALib problem definition of ``params``."""
    return {"num_vars": len(params), "names": [p.name for p in params],
            "bounds": [[p.lo, p.hi] for p in params]}


# ------------------------------------------------------------------------------------------
# A design point as model and wind settings
# ------------------------------------------------------------------------------------------
def model_overrides(point: Mapping[str, float], case: str = "22%",
                    regulator: str = "mppt") -> dict[str, float]:
    """The island parameter overrides of a design point.

    The gains are Kundur's (:func:`~wtcontrol.models.plants.hydro.kundur_gains`) at the
    point's T_w and the 22 % island's mechanical starting time M = 5.26 s times
    ``inertia_scale`` -- the governors are tuned once for the full island, as the default
    model's are, also when units are out of service (the 36 % case) -- times ``gov_scale``.
    Missing entries take their nominal value, so ``model_overrides({})`` is the default model
    (up to rounding).

    Parameters
    ----------
    point : mapping of str to float
        The design point, parameter name to value (:data:`MAP_PARAMETERS`).
    case : str
        The island case (``"22%"`` or ``"36%"``), whose units in service are set.
    regulator : str
        The farm's regulator; for any but ``"mppt"`` the regulator gains are set too.

    Returns
    -------
    dict of str to float
        ``h{i}_t_w``, ``h{i}_kp``, ``h{i}_h_inertia`` per unit in service, ``isl_ki``,
        ``isl_d_load``, the speed PI's ``speed_kp`` and ``speed_ki`` and, for a regulator,
        ``reg_k_fs``, ``reg_k_fp``, ``reg_k_ps`` and ``reg_k_pp``.
    """
    from ..models.island import TABLE_6_1, island_case
    from ..models.plants.hydro import M_22, kundur_gains

    v = {p.name: float(point.get(p.name, p.nominal)) for p in MAP_PARAMETERS}
    kp, ki = kundur_gains(v["t_w"], M_22 * v["inertia_scale"])
    out: dict[str, float] = {}
    for i in island_case(case).unit_numbers:
        out[f"h{i}_t_w"] = v["t_w"]
        out[f"h{i}_kp"] = round(kp * v["gov_scale"], 10)
        out[f"h{i}_h_inertia"] = round(TABLE_6_1[i][1] * v["inertia_scale"], 10)
    out["isl_ki"] = round(ki * v["gov_scale"], 10)
    out["isl_d_load"] = v["d_load"]
    from ..core.params import RegulatorParams, SpeedParams

    sp, rg = SpeedParams(), RegulatorParams()
    for scale, name in SPEED_GAINS.items():
        out[name] = round(getattr(sp, name.split("_", 1)[1]) * v[scale], 10)
    if regulator != "mppt":
        for scale, name in REGULATOR_GAINS.items():
            out[name] = round(getattr(rg, name.split("_", 1)[1]) * v[scale], 10)
    return out


def wind_overrides(point: Mapping[str, float], kind: str = "normal") -> dict[str, Any]:
    """The synthetic-wind settings of a design point.

    The farm-scale wind model (:mod:`wtcontrol.models.wind.farm_scale`) with the point's layout,
    spacing (unless the layout's default), coherence decay scale and low-frequency level (both
    kinds) and, for the normal kind, the turbulence intensity.  The extreme kind keeps its ETM
    turbulence (the TI parameter is the normal wind's).

    Parameters
    ----------
    point : mapping of str to float
        The design point, parameter name to value; missing entries take their nominal value.
    kind : str
        The wind kind, ``"normal"`` or ``"extreme"``.

    Returns
    -------
    dict
        ``model`` (``"farm-scale"``), ``layout`` (``"compact"`` or ``"row"``),
        ``decay_scale``, ``lf_level``, ``spacing_m`` [m] where the spacing is not the
        layout's default, and ``ti`` for the normal kind.
    """
    from ..models.wind import rotor_radius
    from ..models.wind.farm_scale import COMPACT_SPACING_D, ROW_SPACING_D

    def val(name: str) -> float:
        return float(point.get(name, parameter(name).nominal))

    layout = "row" if val("layout") >= 0.5 else "compact"
    sp = val("spacing_d")
    out: dict[str, Any] = {"model": "farm-scale", "layout": layout,
                           "decay_scale": val("decay_scale"), "lf_level": val("lf_level")}
    if sp != (ROW_SPACING_D if layout == "row" else COMPACT_SPACING_D):
        out["spacing_m"] = round(sp * 2.0 * rotor_radius(), 6)
    if kind == "normal":
        out["ti"] = val("ti")
    return out


def farm_rating_MVA(share: float, case: str = "22%") -> float:
    """The farm rating that gives a wind share (S_farm / S_hydro) in an island case.

    Parameters
    ----------
    share : float
        The wind share, 0 < share < 2.
    case : str
        The island case (``"22%"``: 285 MVA of hydro).

    Returns
    -------
    float
        The farm rating [MVA].

    Raises
    ------
    ParameterError
        If ``share`` is not finite or not in (0, 2).
    """
    from ..models.island import island_case

    if not (math.isfinite(share) and 0.0 < share < 2.0):
        raise ParameterError(f"wind share {share!r}: need 0 < share < 2")
    return round(share * island_case(case).capacity_MVA, 6)


# ------------------------------------------------------------------------------------------
# Verdict
# ------------------------------------------------------------------------------------------
HOLD_SHARE = 0.9
"""A claim holds at a design point in >= this share of the wind series (ch6_statistics'
"holds with confidence")."""
FAIL_SHARE = 0.1
POINT_SHARE = 0.9
"""... at >= this share of the design points: robust (or does not hold)."""
STUMP_ACCURACY = 0.85
STUMP_MIN_SIDE = 0.10
STUMP_MIN_POINTS = 10
"""Fewer design points than this: no parameter boundary is sought (a threshold through a
handful of points explains anything)."""


def _fmt_value(p: UncertainParameter | None, c: float) -> str:
    if p is None:
        return f"{c:.3g}"
    if p.name in ("ti", "wind_share"):
        return f"{c:.1%}"
    return f"{c:.3g}{'' if p.unit in ('-', '') else ' ' + p.unit}"


def verdict(shares: Sequence[float], X: np.ndarray | None = None,
            params: Sequence[UncertainParameter] = MAP_PARAMETERS) -> dict[str, Any]:
    """The verdict of one claim from its seed share at each design point.

    The rule is the module's (robust, does not hold, depends on X, depends on the series).

    Parameters
    ----------
    shares : sequence of float
        The claim's seed share s_p (0-1) at each design point; NaN where not evaluated
        (ignored).
    X : numpy.ndarray, optional
        The points' parameter values, shape (points, len(params)); without it no parameter
        boundary is sought.
    params : sequence of UncertainParameter
        The parameters of the columns of ``X`` (default :data:`MAP_PARAMETERS`).

    Returns
    -------
    dict
        ``verdict`` (``"robust"``, ``"does not hold"``, ``"depends on <name>"``,
        ``"depends on the series"`` or ``"not evaluated"``), ``text`` (with the boundary),
        ``parameter``, ``boundary``, ``holds_below`` (True: holds for X < boundary),
        ``accuracy`` (of the boundary), ``mean_share`` and ``n_points``.
    """
    s = np.asarray(shares, float)
    ok = np.isfinite(s)
    out: dict[str, Any] = {"n_points": int(ok.sum()), "parameter": None, "boundary": None,
                           "holds_below": None, "accuracy": None,
                           "mean_share": float(s[ok].mean()) if ok.any() else math.nan}
    if not ok.any():
        return {**out, "verdict": "not evaluated", "text": "not evaluated"}
    s = s[ok]
    n = s.size
    if np.mean(s >= HOLD_SHARE - 1e-12) >= POINT_SHARE - 1e-12:
        return {**out, "verdict": "robust", "text": f"robust: holds in >= {HOLD_SHARE:.0%} of "
                f"the series at {np.mean(s >= HOLD_SHARE - 1e-12):.0%} of the points"}
    if np.mean(s <= FAIL_SHARE + 1e-12) >= POINT_SHARE - 1e-12:
        return {**out, "verdict": "does not hold", "text": f"does not hold: in <= "
                f"{FAIL_SHARE:.0%} of the series at {np.mean(s <= FAIL_SHARE + 1e-12):.0%} of "
                "the points"}
    best = None
    if X is not None and n >= STUMP_MIN_POINTS:
        Xo = np.asarray(X, float)[ok]
        h = s >= 0.5
        min_side = max(1, math.ceil(STUMP_MIN_SIDE * n))
        for j in range(len(params)):
            order = np.argsort(Xo[:, j], kind="stable")
            xs, hs = Xo[order, j], h[order]
            for k in range(min_side, n - min_side + 1):
                if xs[k - 1] == xs[k]:
                    continue  # no threshold between equal values
                below = np.concatenate([np.ones(k, bool), np.zeros(n - k, bool)])
                for holds_below in (True, False):
                    pred = below if holds_below else ~below
                    acc = float(np.mean(pred == hs))
                    if best is None or acc > best[0] + 1e-12:
                        best = (acc, j, 0.5 * (xs[k - 1] + xs[k]), holds_below)
    mean = float(s.mean())
    lean = ("holds more often than not" if mean > 0.5 else
            "fails more often than not" if mean < 0.5 else "no lean")
    if best is not None and best[0] >= STUMP_ACCURACY - 1e-12:
        acc, j, c, below = best
        p = params[j]
        rel = "<" if below else ">"
        return {**out, "verdict": f"depends on {p.name}", "parameter": p.name,
                "boundary": float(c), "holds_below": bool(below), "accuracy": acc,
                "text": f"depends on {p.label}: holds for {p.name} {rel} "
                        f"{_fmt_value(p, c)} (this boundary classifies {acc:.0%} of the "
                        "points)"}
    why = ("no single parameter boundary explains it" if n >= STUMP_MIN_POINTS else
           f"too few points ({n} < {STUMP_MIN_POINTS}) to seek a parameter boundary")
    return {**out, "verdict": "depends on the series", "accuracy": best[0] if best else None,
            "text": f"depends on the series: {why}; mean share {mean:.0%} ({lean})"}


# ------------------------------------------------------------------------------------------
# Sensitivity
# ------------------------------------------------------------------------------------------
def sensitivity(X: np.ndarray, Y: Sequence[float], method: str,
                params: Sequence[UncertainParameter] = MAP_PARAMETERS,
                seed: int = 0) -> dict[str, Any] | None:
    """Global sensitivity indices of an output to each parameter, by SALib.

    Parameters
    ----------
    X : numpy.ndarray
        The design points, shape (points, len(params)).
    Y : sequence of float
        The output, one value per design point.
    method : str
        ``"saltelli"`` (X is :func:`design`'s Saltelli sample, in its order): Sobol
        first-order ``S1`` and total ``ST`` indices (SALib's ``sobol.analyze``,
        ``calc_second_order=False``) with their 95 % bootstrap half-widths; any other design:
        first-order indices by RBD-FAST (SALib's ``rbd_fast.analyze``), no total indices.
    params : sequence of UncertainParameter
        The parameters of the columns of ``X`` (default :data:`MAP_PARAMETERS`).
    seed : int
        The seed of SALib's bootstrap.

    Returns
    -------
    dict or None
        ``method``, ``names``, ``S1``, ``S1_conf``, ``ST`` and ``ST_conf`` (None for
        RBD-FAST); None if ``Y`` has non-finite values, is constant (nothing to apportion),
        does not match ``X`` or has fewer than 2 d points.
    """
    y = np.asarray(Y, float)
    X = np.asarray(X, float)
    d = len(params)
    if y.size != X.shape[0] or not np.all(np.isfinite(y)) or np.ptp(y) == 0 or y.size < 2 * d:
        return None
    prob = problem(params)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SALib warns about sample sizes; reported as is
        if method == "saltelli":
            from SALib.analyze import sobol as salib_sobol

            r = salib_sobol.analyze(prob, y, calc_second_order=False, seed=seed)
            return {"method": "Sobol (Saltelli sample, SALib)", "names": prob["names"],
                    "S1": [float(v) for v in r["S1"]], "S1_conf": [float(v) for v in r["S1_conf"]],
                    "ST": [float(v) for v in r["ST"]], "ST_conf": [float(v) for v in r["ST_conf"]]}
        from SALib.analyze import rbd_fast

        # RBD-FAST's bias correction divides by 1 - 2M/n over bootstrap samples of n = N/2
        # points: M (harmonics, SALib's default 10) must stay below N/4, or a 40-point map
        # divides by zero
        m = int(min(10, max(1, y.size // 8)))
        r = rbd_fast.analyze(prob, X, y, M=m, seed=seed)
        return {"method": "RBD-FAST first-order (SALib)", "names": prob["names"],
                "S1": [float(v) for v in r["S1"]], "S1_conf": [float(v) for v in r["S1_conf"]],
                "ST": None, "ST_conf": None}


# ------------------------------------------------------------------------------------------
# Crossover and least deloading
# ------------------------------------------------------------------------------------------
def crossover_share(shares: Sequence[float], margin: Sequence[float]) -> dict[str, Any]:
    """The wind share at which a comparison turns in favour and stays so.

    The crossover is the lowest share above which the margin is positive at every grid share:
    linearly interpolated between the last share where it is <= 0 and the next.

    Parameters
    ----------
    shares : sequence of float
        The wind shares, ascending, at least two.
    margin : sequence of float
        The comparison's margin at each share, > 0 in favour (in the robustness study: f-reg
        over P-reg, > 0 when f-reg has both the lower frequency standard deviation and the
        lower largest frequency deviation).

    Returns
    -------
    dict
        ``share`` the crossover and ``censored``: ``"below"`` (positive at every share: the
        crossover is at or below the lowest), ``"above"`` (not positive at the highest share:
        above it), ``"not evaluated"`` (a margin is not finite; ``share`` NaN) or ``""``.

    Raises
    ------
    ParameterError
        If there are fewer than two shares, they are not ascending, or the margins do not
        match them.
    """
    s = np.asarray(shares, float)
    m = np.asarray(margin, float)
    if s.ndim != 1 or s.shape != m.shape or s.size < 2 or np.any(np.diff(s) <= 0):
        raise ParameterError("crossover_share: need >= 2 ascending shares and one margin each")
    if not np.all(np.isfinite(m)):
        return {"share": math.nan, "censored": "not evaluated"}
    pos = m > 0
    if pos.all():
        return {"share": float(s[0]), "censored": "below"}
    if not pos[-1]:
        return {"share": float(s[-1]), "censored": "above"}
    k = int(np.flatnonzero(~pos)[-1])  # last non-positive; k + 1 .. end positive
    m0, m1 = m[k], m[k + 1]
    x = s[k] + (s[k + 1] - s[k]) * (0.0 - m0) / (m1 - m0)
    return {"share": float(x), "censored": ""}


def least_offset(offsets: Sequence[float], met: Sequence[bool]) -> float | None:
    """The least pitch offset at which a criterion is met.

    Parameters
    ----------
    offsets : sequence of float
        The pitch offsets tried [deg].
    met : sequence of bool
        Whether the criterion is met at each offset.

    Returns
    -------
    float or None
        The least offset [deg] with ``met`` true, or None if it is met at none.

    Raises
    ------
    ParameterError
        If ``met`` does not have one entry per offset.
    """
    o = np.asarray(offsets, float)
    ok = np.asarray(met, bool)
    if o.shape != ok.shape:
        raise ParameterError("least_offset: one 'met' per offset")
    return float(o[ok].min()) if ok.any() else None


def band(values: Sequence[float | None], upper: float) -> dict[str, Any]:
    """The 5th, 50th and 95th percentiles of values over the design points.

    A None (not met up to ``upper``) counts as above every value; a percentile that falls on
    those is None.

    Parameters
    ----------
    values : sequence of float or None
        One value per design point, None where not met up to ``upper``.
    upper : float
        The largest value searched (reported with the band).

    Returns
    -------
    dict
        ``n``, ``not_met`` (the count of None), ``upper`` and ``p5``, ``p50``, ``p95``
        (inverted-CDF percentiles, None above every value); only ``n`` for no values.
    """
    v = np.array([np.inf if x is None else float(x) for x in values])
    if v.size == 0:
        return {"n": 0}
    out: dict[str, Any] = {"n": int(v.size), "not_met": int(np.isinf(v).sum()),
                           "upper": float(upper)}
    for q in (5, 50, 95):
        x = float(np.percentile(v, q, method="inverted_cdf"))
        out[f"p{q}"] = x if math.isfinite(x) else None
    return out
